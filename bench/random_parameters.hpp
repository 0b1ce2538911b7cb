// The random parameter sets of the hostile benchmarks (bench_worst,
// bench_work): test_hostile.cpp's random models of the paper's relation, as
// Parameters. Moduli log-uniform over three decades, any friction angles and
// constants the relation accepts; not every draw is valid (callers skip the
// ones Model::set refuses).
#pragma once

#include <cmath>
#include <random>

#include "infilljoint/parameters.hpp"

namespace infilljoint_bench {

/// A random parameter set of the paper's relation (no extension on).
inline infilljoint::Parameters random_parameters(std::mt19937_64 &rng) {
  namespace ij = infilljoint;
  std::uniform_real_distribution<double> U(0.0, 1.0);
  auto lg = [&](double a, double b) { return a * std::pow(b / a, U(rng)); };
  ij::Parameters p;
  for (double ij::Parameters::*f : {&ij::Parameters::N_gamma0, &ij::Parameters::N_gamma_dil, &ij::Parameters::G_gamma0,
                                    &ij::Parameters::G_gammaf, &ij::Parameters::N_u0, &ij::Parameters::N_uf,
                                    &ij::Parameters::G_u_max_plus, &ij::Parameters::G_u_max_minus})
    p.*f = lg(0.05, 50.0);
  p.phi_deg = 10.0 + 50.0 * U(rng);
  p.phi_c_deg = (p.phi_deg - 1.0) * U(rng);
  p.dilatancy_unload_ratio = lg(0.2, 10.0);
  p.normal_unload_ratio = lg(0.5, 10.0);
  p.stiffness_decay_base = lg(1.5, 100.0);
  p.normal_exponent = 0.05 + 0.9 * U(rng);
  return p;
}

}  // namespace infilljoint_bench
