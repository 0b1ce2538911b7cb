// Many contacts at once: the update a block code makes every time step.
#pragma once

#include <cmath>
#include <cstddef>

#include "integrator.hpp"

namespace infilljoint {

// Array of states: states[i] takes the increment (dgamma[i], du[i]) with
// error control; status[i] (if not null) receives its code. A failing
// contact keeps its state, the others go on; a zero increment is skipped.
// Returns the first failure (ok if none).
template <class Tableau = DormandPrince54>
Status step_batch(const Model &m, std::size_t n, State *states, const double *dgamma, const double *du,
                  double tol, int *status) {
  if (!(tol > 0.0 && tol < 1.0)) return std::isfinite(tol) ? Status::invalid_tolerance : Status::non_finite_input;
  Status first = Status::ok;
  for (std::size_t i = 0; i < n; ++i) {
    Status st = Status::ok;
    if (dgamma[i] != 0.0 || du[i] != 0.0) st = step<Tableau>(m, states[i], dgamma[i], du[i], tol);
    if (status) status[i] = static_cast<int>(st);
    if (st != Status::ok && first == Status::ok) first = st;
  }
  return first;
}

// Structure of arrays: the same update on separate arrays (opening may be
// null: the opening of an open joint is then not kept between calls).
template <class Tableau = DormandPrince54>
Status step_batch(const Model &m, std::size_t n, double *tau, double *sigma, double *u, double *gamma,
                  double *opening, const double *dgamma, const double *du, double tol, int *status) {
  if (!(tol > 0.0 && tol < 1.0)) return std::isfinite(tol) ? Status::invalid_tolerance : Status::non_finite_input;
  Status first = Status::ok;
  for (std::size_t i = 0; i < n; ++i) {
    Status st = Status::ok;
    if (dgamma[i] != 0.0 || du[i] != 0.0) {
      State s;
      s.tau = tau[i]; s.sigma = sigma[i]; s.u = u[i]; s.gamma = gamma[i];
      s.opening = opening ? opening[i] : 0.0;
      st = step<Tableau>(m, s, dgamma[i], du[i], tol);
      if (st == Status::ok) {
        tau[i] = s.tau; sigma[i] = s.sigma; u[i] = s.u; gamma[i] = s.gamma;
        if (opening) opening[i] = s.opening;
      }
    }
    if (status) status[i] = static_cast<int>(st);
    if (st != Status::ok && first == Status::ok) first = st;
  }
  return first;
}

}  // namespace infilljoint
