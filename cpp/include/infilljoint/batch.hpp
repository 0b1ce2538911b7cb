// Many contacts at once: the update a block code makes every time step.
//
// Both entry points take the explicit fast path of explicit.hpp: one
// Heun-Euler step (two evaluations of eq. 13) whose error estimate decides;
// contacts it cannot take (estimate above tol, open, sigma = 0, on the
// Mohr-Coulomb line, crossing a switch or tau = 0) take the full scalar
// step<Tableau>. Hosts wanting other compile-time options call
// explicit_batch<BatchOptions<...>> directly.
#pragma once

#include <cmath>
#include <cstddef>

#include "explicit.hpp"
#include "integrator.hpp"

namespace infilljoint {

// Array of states: states[i] takes the increment (dgamma[i], du[i]) with
// error control; status[i] (if not null) receives its code. A failing
// contact keeps its state, the others go on; a zero increment is skipped.
// Returns the first failure (ok if none).
template <class Tableau = DormandPrince54>
Status step_batch(const Model &m, std::size_t n, State *states, const double *dgamma, const double *du,
                  double tol, int *status) {
  return explicit_batch<DefaultBatch, Tableau>(m, n, states, dgamma, du, tol, status);
}

// Structure of arrays: the same update on separate arrays (opening may be
// null: the opening of an open joint is then not kept between calls).
template <class Tableau = DormandPrince54>
Status step_batch(const Model &m, std::size_t n, double *tau, double *sigma, double *u, double *gamma,
                  double *opening, const double *dgamma, const double *du, double tol, int *status) {
  BatchArrays a;
  a.tau = tau; a.sigma = sigma; a.u = u; a.gamma = gamma; a.opening = opening;
  a.dgamma = dgamma; a.du = du; a.status = status;
  return explicit_batch<DefaultBatch, Tableau>(m, n, a, tol);
}

// The scalar reference loop (every contact through step<Tableau>), kept for
// comparisons and benchmarks.
template <class Tableau = DormandPrince54>
Status step_batch_scalar(const Model &m, std::size_t n, State *states, const double *dgamma, const double *du,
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

}  // namespace infilljoint
