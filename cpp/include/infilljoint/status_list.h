/* The status codes of infilljoint, written once. Each entry is
 *   X(C name, C++ name, value, message)
 * and is expanded into the C enum (infilljoint.h), the C++ enum class
 * (status.hpp), the messages (ij_status_message) and the Python module
 * (infilljoint._core.status_codes). 0 is success, every failure is negative.
 * The numbering is part of the ABI: append, never renumber. Plain C. */
#ifndef INFILLJOINT_STATUS_LIST_H
#define INFILLJOINT_STATUS_LIST_H

#define IJ_STATUS_LIST(X)                                                                                  \
  X(IJ_OK, ok, 0, "success")                                                                             \
  X(IJ_E_NULL, null_pointer, -1, "a required pointer argument is null")                                  \
  X(IJ_E_NONFINITE, non_finite_input, -2, "an increment, state value or tolerance is NaN or infinite")   \
  X(IJ_E_PARAMETER, invalid_parameter, -3,                                                               \
    "a parameter value is outside its admissible range (NaN and infinite values included)")              \
  X(IJ_E_UNKNOWN_PARAMETER, unknown_parameter, -4, "unknown parameter name")                             \
  X(IJ_E_STATE, invalid_state, -5,                                                                       \
    "invalid state: need sigma >= 0, |tau| <= sigma tan(phi), opening >= 0 (and tau = sigma = 0 while "  \
    "open)")                                                                                             \
  X(IJ_E_TOLERANCE, invalid_tolerance, -6, "tolerance must lie in (0, 1)")                               \
  X(IJ_E_SUBSTEPS, too_many_substeps, -7, "the adaptive integrator exceeded its substep budget; state unchanged") \
  X(IJ_E_ROOT, root_not_found, -8, "mixed control: no normal increment satisfies the leg's condition")   \
  X(IJ_E_LEG, invalid_leg, -9, "invalid path leg")                                                       \
  X(IJ_E_ABI, abi_mismatch, -10, "ABI mismatch: the caller's struct sizes differ from the library's (rebuild against this infilljoint.h)") \
  X(IJ_E_UNSUPPORTED, unsupported, -11,                                                                  \
    "not available with the relation's optional extensions on: the 3D consistent tangent covers the paper's relation only, " \
    "the structure-of-arrays tangent batch carries no slide (line_dilatancy)")

#endif /* INFILLJOINT_STATUS_LIST_H */
