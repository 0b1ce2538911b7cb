// Hash of many steps of the paper's relation (defaults and Table 2 variants):
// scalar 2D steps, mixed control, 3D steps, the batch kernel, driven paths
// and the consistent tangents (step_tangent, explicit_step_tangent,
// step3d_tangent, explicit_step3d_tangent). Built against two revisions of the headers by tools/paper_hash.sh,
// it shows that a change leaves the paper's relation bit for bit unchanged.
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "infilljoint/infilljoint.hpp"

using namespace infilljoint;

namespace {
std::uint64_t h = 1469598103934665603ull;
void mix(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, 8);
  for (int i = 0; i < 8; ++i) { h ^= (b >> (8 * i)) & 0xff; h *= 1099511628211ull; }
}
void mix(const State &s) { mix(s.tau); mix(s.sigma); mix(s.u); mix(s.gamma); mix(s.opening); mix(double(s.flags)); }
}  // namespace

int main() {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Parameters variants[3];
  variants[1].phi_deg = 41.9; variants[1].phi_c_deg = 25.75; variants[1].G_gamma0 = 13.8;
  variants[1].N_gamma_dil = 5.7; variants[1].G_u_max_plus = 12.5;
  variants[2] = variants[0].scaled(1e6, 1e-3);
  long n = 0;
  for (const Parameters &p : variants) {
    Model m;
    if (m.set(p) != Status::ok) return 2;
    const double S = p.sigma_ref, L = p.sigma_ref / p.N_u0;
    // random 2D walks, straight and CNS control
    for (int walk = 0; walk < 20; ++walk) {
      State s;
      s.sigma = 5.0 * S * (1 + U(rng));
      for (int k = 0; k < 300; ++k, ++n) {
        const double dg = 0.05 * L * U(rng) * 20, du = 0.02 * L * U(rng) * 20;
        if (k % 3 == 2) {
          StepOptions o;
          o.tol = 1e-8;
          advance(m, s, Control::condition(dg, 0, 1, 0, 3.0 * S / L * (walk % 4)), o);
        } else {
          step(m, s, dg, du, 1e-8);
        }
        mix(s);
      }
    }
    // 3D walks
    for (int walk = 0; walk < 10; ++walk) {
      State3D s;
      s.sigma = 5.0 * S * (1 + U(rng));
      for (int k = 0; k < 200; ++k, ++n) {
        step3d(m, s, L * U(rng), L * U(rng), 0.3 * L * U(rng), 1e-8);
        mix(s.tau1); mix(s.tau2); mix(s.sigma); mix(s.u); mix(s.opening);
      }
    }
    // batch kernel
    std::vector<State> st(2000);
    std::vector<double> dg(st.size()), du(st.size());
    for (auto &s : st) s.sigma = 5.0 * S * (1 + U(rng));
    for (int k = 0; k < 20; ++k) {
      for (std::size_t i = 0; i < st.size(); ++i) { dg[i] = 0.02 * L * U(rng); du[i] = 0.01 * L * U(rng); }
      step_batch(m, st.size(), st.data(), dg.data(), du.data(), 1e-6, nullptr);
      for (const auto &s : st) mix(s);
      n += static_cast<long>(st.size());
    }
    // consistent tangents: D and the state left, 2D and 3D, scalar and explicit paths
    for (int k = 0; k < 400; ++k, ++n) {
      State s;
      s.sigma = 5.0 * S * (1 + U(rng));
      s.tau = 0.55 * s.sigma * U(rng);
      const double dg = 0.05 * L * U(rng) * 20, du = 0.02 * L * U(rng) * 20;
      Matrix2 D = Matrix2::Zero();
      State a = s;
      step_tangent(m, a, dg, du, 1e-8, D);
      mix(a);
      for (int i = 0; i < 4; ++i) mix(D(i));
      explicit_step_tangent(m, s, dg, du, k % 2 ? 1e-8 : 1e-6, D);
      mix(s);
      for (int i = 0; i < 4; ++i) mix(D(i));
      if (k % 4 != 0) continue;
      State3D t;
      t.sigma = 5.0 * S * (1 + U(rng));
      t.tau1 = 0.4 * t.sigma * U(rng);
      t.tau2 = 0.3 * t.sigma * U(rng);
      State3D b = t;
      Matrix3 D3 = Matrix3::Zero();
      step3d_tangent(m, b, L * U(rng), L * U(rng), 0.3 * L * U(rng), 1e-8, D3);
      mix(b.tau1); mix(b.tau2); mix(b.sigma);
      for (int i = 0; i < 9; ++i) mix(D3(i));
      explicit_step3d_tangent(m, t, 0.1 * L * U(rng), 0.1 * L * U(rng), 0.03 * L * U(rng), 1e-8, D3);
      mix(t.tau1); mix(t.tau2); mix(t.sigma);
      for (int i = 0; i < 9; ++i) mix(D3(i));
    }
    // driven paths: CTD, CND, CNL, CNS, unloading
    const std::vector<Leg> legs = {Leg::ctd_sigma(5 * S), Leg::cnd(20 * L), Leg::ctd_u(0.0), Leg::ctd_sigma(10 * S),
                                   Leg::cnl(40 * L), Leg::cns(60 * L, 5 * S / L), Leg::ctd_sigma(1 * S)};
    State s;
    Path path;
    drive(m, s, legs, 50, 1e-8, path);
    for (std::size_t i = 0; i < path.tau.size(); ++i) { mix(path.tau[i]); mix(path.sigma[i]); mix(path.u[i]); mix(path.gamma[i]); }
    n += static_cast<long>(path.tau.size());
  }
  std::printf("%016llx %ld\n", static_cast<unsigned long long>(h), n);
  return 0;
}
