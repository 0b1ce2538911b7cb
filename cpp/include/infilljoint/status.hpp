// Status codes shared by the C++ core, the C ABI and the Python bindings.
#pragma once

namespace infilljoint {

// 0 is success; every failure is negative. The numbering is part of the C ABI
// (infilljoint.h repeats it): append, never renumber.
enum class Status : int {
  ok = 0,
  null_pointer = -1,          // a required pointer argument was null
  non_finite_input = -2,      // NaN or infinite increment, state or tolerance
  invalid_parameter = -3,     // a parameter value outside its admissible range
  unknown_parameter = -4,     // no parameter of that name
  invalid_state = -5,         // sigma < 0, |tau| > sigma tan(phi), opening < 0 ...
  invalid_tolerance = -6,     // tol outside (0, 1)
  too_many_substeps = -7,     // the adaptive integrator could not meet tol
  root_not_found = -8,        // mixed control: no admissible normal increment
  invalid_leg = -9,           // a path leg that cannot be run
};

inline const char *status_message(Status s) noexcept {
  switch (s) {
    case Status::ok: return "success";
    case Status::null_pointer: return "a required pointer argument is null";
    case Status::non_finite_input: return "an increment, state value or tolerance is NaN or infinite";
    case Status::invalid_parameter: return "a parameter value is outside its admissible range";
    case Status::unknown_parameter: return "unknown parameter name";
    case Status::invalid_state:
      return "invalid state: need sigma >= 0, |tau| <= sigma tan(phi), opening >= 0 (and tau = sigma = 0 while open)";
    case Status::invalid_tolerance: return "tolerance must lie in (0, 1)";
    case Status::too_many_substeps: return "the adaptive integrator exceeded its substep budget; state unchanged";
    case Status::root_not_found: return "mixed control: no normal increment satisfies the leg's condition";
    case Status::invalid_leg: return "invalid path leg";
  }
  return "unknown status code";
}

inline const char *status_message(int code) noexcept {
  if (code > 0 || code < -9) return "unknown status code";
  return status_message(static_cast<Status>(code));
}

}  // namespace infilljoint
