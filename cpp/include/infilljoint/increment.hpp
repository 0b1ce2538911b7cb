// What one finite increment is (its control) and how it is integrated (its
// options and statistics): shared by the integrator's parts and the 3D step.
#pragma once

#include <Eigen/Core>

namespace infilljoint {

// How the increment direction is given, per unit of the parameter p.
// Straight: (dgamma, du) fixed. Mixed: dgamma fixed, du solves
//   a dtau + b dsigma + c dgamma + e du = 0.
struct Control {
  double dgamma = 0.0, du = 0.0;
  bool mixed = false;
  double a = 0.0, b = 0.0, c = 0.0, e = 0.0;
  static Control straight(double dgamma, double du) { return {dgamma, du, false, 0, 0, 0, 0}; }
  static Control condition(double dgamma, double a, double b, double c, double e) {
    return {dgamma, 0.0, true, a, b, c, e};
  }
};

struct StepStats {
  long substeps = 0;     // accepted Runge-Kutta steps
  long rejected = 0;     // rejected trial steps
  long events = 0;       // located mode switches
  long evaluations = 0;  // evaluations of the moduli
  void operator+=(const StepStats &o) {
    substeps += o.substeps; rejected += o.rejected; events += o.events; evaluations += o.evaluations;
  }
};

// Optional observer of an integration (tangent.hpp carries sensitivities
// through the same steps with it). Oriented frame: z = (tau', w, u, slide)
// (slide: the sliding accumulated on the line, moving with the dilatancy
// extension only); mode and event are detail::Mode and detail::Event. Null
// (the default): no calls.
struct StepObserver {
  virtual ~StepObserver() = default;
  // A segment starts at z with orientation o (w = s = sigma^(1-n) iff normal_only).
  virtual void segment(const Eigen::Vector4d &z, double o, bool normal_only, int mode) = 0;
  // An accepted Runge-Kutta step from z0 of length h in p (last: it ends the
  // segment, h = P - p); snapped: the end point was projected (ModeEvents::snap).
  virtual void accepted(int mode, const Eigen::Vector4d &z0, double h, bool last, bool snapped) = 0;
  // An accepted step from z0 cut at the event `which` at theta h; z, mode and
  // o are those after the event's projection and switch.
  virtual void event(int mode_before, const Eigen::Vector4d &z0, double h, double theta, int which,
                     const Eigen::Vector4d &z, int mode, double o) = 0;
};

// The work bound of one step (docs/stability.md, "Work bound"), counted in
// evaluations of the moduli (StepStats::evaluations). Every host step (the
// C ABI, the batch calls, the explicit path's fallbacks, ij_step and its
// tangent) takes at most host_step_evaluations in its integrator; the
// analysis calls (step(), step3d(), drive's rows; Python's Joint.step,
// Joint3D.step), which must meet tol on long increments, default to
// analysis_step_evaluations. When 90 % of the bound is spent,
// the rest of the increment is taken in forced_pieces steps accepted
// without the error test (the mode switches and domain checks still
// apply): the status is then tolerance_not_met, the state advanced and
// within the domain. Past the whole bound a straight increment finishes
// in detail::finish_pieces explicit steps brought back into the domain
// (integrator.hpp), a mixed one fails (too_many_substeps, state unchanged).
// The bounds keep the worst host step near 2-3 ms CPU (an evaluation costs
// 150-250 ns with the paper's relation, up to ~500 ns with an extension on,
// ~270 ns under mixed control) while ordinary host steps do not reach them
// (bench/bench_work.cpp measures both; the figures in docs/stability.md).
// What a lower bound gives up: tight tolerances on long increments, e.g. a
// 3D increment of 0.056 mm onto the line takes 8,595 evaluations at tol
// 1e-8 (below the forced part) but 36,658 at 1e-10, which the host path
// then finishes with tolerance_not_met.
constexpr long host_step_evaluations = 15000;
constexpr long host_extended_evaluations = 6000;
// Mixed control (ij_step3d_cns) solves du at every stage (2-3 evaluations
// each); its last resort is a failure (state unchanged), as there is no
// explicit finish for it.
constexpr long host_mixed_evaluations = 8000;
constexpr long analysis_step_evaluations = 4000000;
constexpr int forced_pieces = 4;

// The work of one step, shared by its segments (and the pieces of a 3D step).
struct Work {
  long budget = host_step_evaluations;  // evaluations allowed
  long used = 0;                        // evaluations so far
  bool forced = false;                  // the error test was given up (90 % of the budget spent)
  int forced_left = forced_pieces;      // forced steps still to split the rest into
  // Records n more evaluations; false past the budget (the step fails).
  bool spend(long n) {
    used += n;
    if (!forced && used >= budget - budget / 10) forced = true;
    return used <= budget;
  }
  // The step length of a forced step over the remaining interval rest.
  double forced_step(double rest) {
    const double h = rest / forced_left;
    if (forced_left > 1) --forced_left;
    return h;
  }
};

struct StepOptions {
  double tol = 1e-8;
  long max_substeps = 200000;  // the substep budget of one increment (2D and 3D)
  long max_evaluations = analysis_step_evaluations;  // the work bound (Work::budget) when work is null
  Work *work = nullptr;  // shared work of the enclosing step (null: advance() starts its own)
  // Stop early when sigma reaches sigma_stop (used by the CTD(sigma) legs).
  bool stop_at_sigma = false;
  double sigma_stop = 0.0;
  StepObserver *observer = nullptr;  // not owned; see StepObserver
};

}  // namespace infilljoint
