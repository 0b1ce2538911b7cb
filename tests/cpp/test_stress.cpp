// Stability stress tests: long random and cyclic paths through step() and
// the explicit batch path, states near sigma = 0 and on the Mohr-Coulomb
// line. `test_stress` (short, ctest) or `test_stress long` (10^6
// increments per path, on request: ctest -L long with
// -DINFILLJOINT_LONG_TESTS=ON, or run the binary).
#include <infilljoint/infilljoint.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "check.hpp"

namespace ij = infilljoint;

namespace {

// The admissible domain of a state after a successful step.
bool admissible(const ij::Model &m, const ij::State &s, const char **why) {
  if (!std::isfinite(s.tau) || !std::isfinite(s.sigma) || !std::isfinite(s.u) || !std::isfinite(s.gamma) ||
      !std::isfinite(s.opening)) { *why = "non-finite"; return false; }
  if (s.sigma < 0.0) { *why = "sigma < 0"; return false; }
  if (s.opening < 0.0) { *why = "opening < 0"; return false; }
  if (s.opening > 0.0 && (s.tau != 0.0 || s.sigma != 0.0)) { *why = "stress while open"; return false; }
  if (std::fabs(s.tau) > m.t * s.sigma * (1.0 + 1e-12)) { *why = "|tau| > sigma tan(phi)"; return false; }
  return true;
}

int reported = 0;
void fail_once(const char *what, long step, const ij::State &s, double dg, double du, int code) {
  ++ijtest::failures();
  if (reported++ < 10)
    std::fprintf(stderr, "%s at increment %ld: tau %.17g sigma %.17g u %.17g opening %.3g, d = (%.3g, %.3g), code %d\n",
                 what, step, s.tau, s.sigma, s.u, s.opening, dg, du, code);
}

// Random increments: direction uniform on the circle, size log-uniform in
// [1e-12, 10] mm, the direction reversed every step; every 97th step the
// state is moved to a special one (virgin, tiny sigma, on the line either
// sign, exactly on x = tan(phi_c), open).
struct Walk {
  std::mt19937_64 rng;
  std::uniform_real_distribution<double> U{0.0, 1.0};
  double sign = 1.0;
  explicit Walk(unsigned seed) : rng(seed) {}
  void next(double &dg, double &du) {
    const double a = 2.0 * ij::pi * U(rng), r = std::pow(10.0, -12.0 + 13.0 * U(rng));
    sign = -sign;
    dg = sign * r * std::cos(a);
    du = sign * r * std::sin(a);
    // bias the size down half of the time so that the state wanders less
    if (U(rng) < 0.5) { dg *= 1e-3; du *= 1e-3; }
  }
  void special(const ij::Model &m, ij::State &s) {
    const int k = static_cast<int>(U(rng) * 7);
    const double sg = 0.1 + 10.0 * U(rng);
    s.opening = 0.0;
    switch (k) {
      case 0: s.tau = 0.0; s.sigma = 0.0; break;
      case 1: s.sigma = 1e-12 * U(rng); s.tau = 0.5 * m.t * s.sigma; break;
      case 2: s.sigma = sg; s.tau = m.t * sg; break;
      case 3: s.sigma = sg; s.tau = -m.t * sg; break;
      case 4: s.sigma = sg; s.tau = m.tc * sg; break;
      case 5: s.tau = 0.0; s.sigma = 0.0; s.opening = 0.01 * U(rng); break;
      default: s.sigma = sg; s.tau = (2.0 * U(rng) - 1.0) * 0.999 * m.t * sg; break;
    }
    // keep the state bounded: sigma from repeated 10 mm closures can grow large
  }
};

void random_path_scalar(const ij::Model &m, long n, unsigned seed) {
  Walk w(seed);
  ij::State s;
  s.sigma = 1.0;
  long failures_seen = 0;
  for (long i = 0; i < n; ++i) {
    if (i % 97 == 0 || s.sigma > 1e4) w.special(m, s);
    double dg, du;
    w.next(dg, du);
    const ij::State before = s;
    const int code = static_cast<int>(ij::step(m, s, dg, du, 1e-8));
    const char *why = "";
    if (code != 0) {
      if (failures_seen < 3)
        std::printf("  refused: tau %a sigma %a opening %a, d = (%a, %a), code %d\n", before.tau, before.sigma,
                    before.opening, dg, du, code);
      ++failures_seen;
      // a failure must be documented and leave the state unchanged
      if (code != static_cast<int>(ij::Status::too_many_substeps) || std::memcmp(&before, &s, sizeof s) != 0)
        fail_once("undocumented failure or state changed", i, before, dg, du, code);
    } else if (!admissible(m, s, &why)) {
      fail_once(why, i, before, dg, du, code);
    }
  }
  std::printf("random scalar path: %ld increments, %ld refused (too_many_substeps)\n", n, failures_seen);
  CHECK(failures_seen <= n / 10000);
}

// The same walk for many contacts through the explicit batch path, checked
// against the scalar step on every 50th contact.
void random_path_batch(const ij::Model &m, std::size_t contacts, long steps, unsigned seed) {
  std::vector<ij::State> s(contacts), ref;
  std::vector<Walk> walks;
  for (std::size_t c = 0; c < contacts; ++c) {
    walks.emplace_back(seed + static_cast<unsigned>(c));
    s[c].sigma = 1.0;
  }
  std::vector<double> dg(contacts), du(contacts);
  std::vector<int> st(contacts);
  double worst = 0.0;
  ij::BatchStats bs;
  for (long k = 0; k < steps; ++k) {
    for (std::size_t c = 0; c < contacts; ++c) {
      if (k % 97 == 0 || s[c].sigma > 1e4) walks[c].special(m, s[c]);
      walks[c].next(dg[c], du[c]);
      // explicit-size increments most of the time, so that the fast path runs
      if (walks[c].U(walks[c].rng) < 0.8) { dg[c] *= 1e-6; du[c] *= 1e-6; }
    }
    ref = s;
    ij::explicit_batch(m, contacts, s.data(), dg.data(), du.data(), 1e-6, st.data(), &bs);
    for (std::size_t c = 0; c < contacts; ++c) {
      const char *why = "";
      if (st[c] != 0) {
        if (st[c] != static_cast<int>(ij::Status::too_many_substeps) ||
            std::memcmp(&ref[c], &s[c], sizeof(ij::State)) != 0)
          fail_once("batch: undocumented failure or state changed", k, ref[c], dg[c], du[c], st[c]);
      } else if (!admissible(m, s[c], &why)) {
        fail_once(why, k, ref[c], dg[c], du[c], st[c]);
      }
      if (c % 50 == 0 && st[c] == 0) {
        ij::State q = ref[c];
        if (ij::step(m, q, dg[c], du[c], 1e-10) == ij::Status::ok) {
          const double e = std::max(std::fabs(q.tau - s[c].tau) / (m.stress_scale + std::fabs(q.tau)),
                                    std::fabs(q.sigma - s[c].sigma) / (m.stress_scale + std::fabs(q.sigma)));
          worst = std::max(worst, e);
        }
      }
    }
  }
  std::printf("random batch path: %zu contacts x %ld steps, explicit %zu, fallback %zu, skipped %zu; "
              "worst difference to step(tol 1e-10) %.2e\n",
              contacts, steps, bs.explicit_steps, bs.fallbacks, bs.skipped, worst);
  CHECK(bs.explicit_steps > 0);
  CHECK(worst <= 1e-5);  // tol 1e-6 on single increments (fallbacks to DP54 included)
}

// On the line, forward shear at constant u is perfectly plastic
// (N_gamma+ = G_gamma+ = 0): the state must not move at all;
// under normal unloading it follows the line downwards: |tau| = sigma
// tan(phi) to rounding at every step.
void line_no_drift(const ij::Model &m, long n) {
  for (double o : {1.0, -1.0}) {
    ij::State s;
    s.sigma = 5.0;
    s.tau = o * m.t * 5.0;
    const ij::State s0 = s;
    double worst = 0.0;
    for (long i = 0; i < n; ++i) {
      CHECK(ij::step(m, s, o * 1e-3, 0.0, 1e-8) == ij::Status::ok);
      worst = std::max(worst, std::fabs(s.sigma - s0.sigma) + std::fabs(s.tau - s0.tau));
    }
    std::printf("on the line, %ld forward CND steps: max |state change| %.2e\n", n, worst);
    CHECK(worst <= 1e-12);
    // normal unloading from the line (the paper's CTD unloading after CNL):
    // the state follows the line downwards while the interior flow points
    // outward, G_u^- > tan(phi) N_u^-, i.e. down to
    // sigma* = sigma_ref (G_u_max_minus / (tan(phi) 2.7 N_uf))^(1/n) = 3.12 MPa
    // (Table 2), on the line to rounding at every step; below sigma* it
    // leaves the line (the relation's prediction, not a drift).
    const ij::Parameters &p = m.p;
    const double sigma_star =
        p.sigma_ref * std::pow(p.G_u_max_minus / (m.t * p.normal_unload_ratio * p.N_uf), 1.0 / p.normal_exponent);
    double off = 0.0, left_at = -1.0;
    long k = 0;
    for (; k < n && s.sigma > 0.5 * sigma_star; ++k) {
      const double before = s.sigma;
      CHECK(ij::step(m, s, 0.0, -1e-4, 1e-8) == ij::Status::ok);
      const double d = std::fabs(std::fabs(s.tau) - m.t * s.sigma) / (m.t * s.sigma);
      if (s.sigma > sigma_star * (1 + 1e-6)) off = std::max(off, d);
      if (left_at < 0 && d > 1e-12) left_at = before;
    }
    std::printf("on the line, normal unloading: max relative distance to the line above sigma* = %.4f: %.2e; "
                "left the line at sigma = %.4f\n", sigma_star, off, left_at);
    CHECK_CLOSE(left_at, sigma_star, 2e-3, 0.0);
    CHECK(off <= 1e-12);
  }
}

// CNL on the line: sigma held exactly, tau = sigma tan(phi) exactly.
void cnl_on_line(const ij::Model &m) {
  ij::State s;
  s.sigma = 5.0;
  ij::Path p;
  CHECK(ij::drive(m, s, {ij::Leg::cnl(20.0)}, 400, 1e-8, p) == ij::Status::ok);
  CHECK_CLOSE(s.sigma, 5.0, 1e-12, 0.0);
  CHECK(std::fabs(s.tau) <= m.t * s.sigma * (1 + 1e-12));
  std::printf("CNL to 20 mm: x = %.15f of tan(phi) = %.15f, sigma = %.15f\n", s.tau / s.sigma, m.t, s.sigma);
}

// Cyclic CNL with small amplitude a: the relation ratchets (its moduli differ
// between loading and unloading); per cycle the state changes by
// P(a) + O(a^2), P the frozen-moduli prediction. The integrated drift over N
// cycles must match N P(a), and must not depend on how the cycles are cut
// into increments (numerical ratcheting would).
void cyclic_ratchet(const ij::Model &m, int cycles) {
  const double a = 1e-4;
  ij::State s0;
  s0.sigma = 5.0;
  s0.tau = 1.0;
  // frozen-moduli prediction of one cycle (+a then -a under dsigma = 0)
  auto solve_du = [&](double tau, double sigma, double dg) {
    double lo = -10 * std::fabs(dg), hi = 10 * std::fabs(dg);
    auto f = [&](double du) { return ij::increment(m, tau, sigma, dg, du)(1); };
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      if ((f(mid) > 0) == (f(hi) > 0)) hi = mid; else lo = mid;
    }
    return 0.5 * (lo + hi);
  };
  const double du1 = solve_du(s0.tau, s0.sigma, a);
  const ij::Vector2 r1 = ij::increment(m, s0.tau, s0.sigma, a, du1);
  const double du2 = solve_du(s0.tau + r1(0), s0.sigma, -a);
  const ij::Vector2 r2 = ij::increment(m, s0.tau + r1(0), s0.sigma, -a, du2);
  const double pred_u = du1 + du2, pred_tau = r1(0) + r2(0);
  double res_u[2], res_tau[2];
  for (int variant = 0; variant < 2; ++variant) {
    ij::State s = s0;
    std::vector<ij::Leg> legs;
    for (int c = 0; c < cycles; ++c) {
      legs.push_back(ij::Leg::cnl(a));
      legs.push_back(ij::Leg::cnl(0.0));
    }
    ij::Path p;
    CHECK(ij::drive(m, s, legs, variant == 0 ? 1 : 7, 1e-10, p) == ij::Status::ok);
    res_u[variant] = (s.u - s0.u) / cycles;
    res_tau[variant] = (s.tau - s0.tau) / cycles;
  }
  std::printf("cyclic CNL +-%.0e mm at sigma 5, tau 1: per cycle du = %.6e (predicted %.6e), dtau = %.6e "
              "(predicted %.6e); 7 increments per leg: du = %.6e, dtau = %.6e\n",
              a, res_u[0], pred_u, res_tau[0], pred_tau, res_u[1], res_tau[1]);
  CHECK_CLOSE(res_u[0], pred_u, 2e-2, 0.0);
  CHECK_CLOSE(res_tau[0], pred_tau, 2e-2, 0.0);
  CHECK_CLOSE(res_u[1], res_u[0], 1e-5, 1e-14);
  CHECK_CLOSE(res_tau[1], res_tau[0], 1e-5, 1e-14);
}

}  // namespace

int main(int argc, char **argv) {
  const bool long_run = argc > 1 && std::strcmp(argv[1], "long") == 0;
  const ij::Model m;
  const long n = long_run ? 1000000 : 20000;
  random_path_scalar(m, n, 1);
  random_path_batch(m, long_run ? 1000 : 100, long_run ? 1000 : 100, 7);
  line_no_drift(m, long_run ? 100000 : 2000);
  cnl_on_line(m);
  cyclic_ratchet(m, long_run ? 200 : 20);
  return CHECK_REPORT();
}
