// Reference paths for the host checks, from the C++ path drivers
// (infilljoint::drive with Leg::cnl / Leg::cns), written in the contract's CSV
// layout gamma_mm,u_mm,tau_MPa,sigma_MPa (paper units: MPa, mm).
//
//   reference_path cnl SIGMA0_MPA GAMMA_MM OUT.csv [POINTS]
//   reference_path cns SIGMA0_MPA GAMMA_MM OUT.csv K_MPA_PER_MM [POINTS]
//
// The leg starts from the state (tau, sigma, u, gamma) = (0, sigma0, 0, 0),
// as the host's contacts do (ij_state_init at sigma0).
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "infilljoint/infilljoint.hpp"

int main(int argc, char **argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: %s cnl|cns SIGMA0_MPA GAMMA_MM OUT.csv [K_MPA_PER_MM] [POINTS]\n", argv[0]);
    return 2;
  }
  const bool cns = std::strcmp(argv[1], "cns") == 0;
  const double sigma0 = std::atof(argv[2]), gamma = std::atof(argv[3]);
  int arg = 5;
  const double K = cns ? std::atof(argv[arg++]) : 0.0;
  const int points = argc > arg ? std::atoi(argv[arg]) : 2000;
  namespace ij = infilljoint;
  ij::Model m;
  ij::State s;
  s.sigma = sigma0;
  ij::Path path;
  const ij::Leg leg = cns ? ij::Leg::cns(gamma, K) : ij::Leg::cnl(gamma);
  if (const ij::Status st = ij::drive(m, s, {leg}, points, 1e-10, path); st != ij::Status::ok) {
    std::fprintf(stderr, "drive: %s\n", ij::status_message(st));
    return 1;
  }
  std::FILE *f = std::fopen(argv[4], "w");
  if (!f) return 2;
  std::fprintf(f, "gamma_mm,u_mm,tau_MPa,sigma_MPa\n");
  for (std::size_t i = 0; i < path.size(); ++i)
    std::fprintf(f, "%.15g,%.15g,%.15g,%.15g\n", path.gamma[i], path.u[i], path.tau[i], path.sigma[i]);
  std::fclose(f);
  return 0;
}
