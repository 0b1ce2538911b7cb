// The consistent tangent of the extended relation (extended_rates.hpp,
// tangent.hpp): the dual-number rates against the integrator's own rates (the
// same values, bit for bit; derivatives against central differences), and the
// tangent of a finite increment against central differences of step() for
// each extension alone and all together, on states below the curved line, on
// it, crossing onto it within the increment and after sliding has
// accumulated; the state the tangent call leaves against step()'s, and the
// explicit path (ij_step) against the scalar step it hands extended models to.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <vector>

#include "check.hpp"
#include "infilljoint/infilljoint.hpp"
#include "tangent_fd.hpp"

using namespace infilljoint;

namespace {

using tangent_fd::central_fd;
using tangent_fd::FdResult;
using tangent_fd::max_abs;

// DEM-like parameters (docs/calibration.md, as tests/cpp/test_extensions.cpp).
Parameters base_parameters() {
  Parameters p;
  p.phi_deg = 40.0; p.phi_c_deg = 25.0; p.G_gamma0 = 13.0; p.G_gammaf = 2.7; p.N_gamma0 = 8.0;
  p.N_gamma_dil = 5.7; p.G_u_max_plus = 12.5; p.G_u_max_minus = 24.0;
  return p;
}

struct Variant {
  const char *name;
  Parameters p;
};

std::vector<Variant> variants() {
  std::vector<Variant> v;
  Parameters p = base_parameters();
  p.dphi_deg = 4.0;
  v.push_back({"phi(log sigma)", p});
  p = base_parameters();
  p.G_gamma0_exponent = 0.4; p.G_gammaf_exponent = 0.2;
  v.push_back({"G power laws", p});
  p = base_parameters();
  p.line_dilatancy = 0.45; p.dilatancy_slide = 2.5; p.stress_dilatancy = 0.4;
  v.push_back({"line dilatancy", p});
  p = base_parameters();
  p.dilatancy_below_line = 0.8; p.stress_dilatancy = 0.4;
  v.push_back({"dilatancy below line", p});
  p = base_parameters();
  p.reversal_contraction = 0.7;
  v.push_back({"reversal contraction", p});
  p = base_parameters();
  p.reversal_stiffness_ratio = 0.3;
  v.push_back({"reversal stiffness", p});
  p = base_parameters();
  p.dphi_deg = 4.0; p.G_gamma0_exponent = 0.4; p.G_gammaf_exponent = 0.2;
  p.line_dilatancy = 0.45; p.dilatancy_slide = 2.5; p.stress_dilatancy = 0.4; p.dilatancy_below_line = 0.8;
  p.reversal_contraction = 0.7; p.reversal_stiffness_ratio = 0.3;
  v.push_back({"all together", p});
  return v;
}

Model model_of(const Parameters &p) {
  Model m;
  CHECK(m.set(p) == Status::ok);
  CHECK(m.extended);
  return m;
}

// The dual-number rates: values equal to ModeFlow::rate's bit for bit, the
// partials against central differences of ModeFlow::rate itself.
void test_rates(const Variant &v) {
  const Model m = model_of(v.p);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  long compared = 0, differing = 0;
  double worst = 0.0;
  for (int c = 0; c < 200; ++c) {
    const bool nonly = c % 5 == 4;
    const double dg = nonly ? 0.0 : (U(rng) < 0.3 ? -1.0 : 1.0) * (0.1 + U(rng)) * 1e-3;
    const double du = (U(rng) - 0.4) * 2e-3;
    const double sigma = 0.1 * std::exp(U(rng) * std::log(300.0)), slide = U(rng) < 0.5 ? 0.0 : 5.0 * U(rng);
    const Law L = m.law(sigma, slide);
    const int mode = c % 4;
    const double xr = mode == 2 ? 1.0 : (mode == 3 ? m.tc / L.t : U(rng));
    const double o = U(rng) < 0.5 ? 1.0 : -1.0;
    const double w = nonly ? std::pow(sigma, 1.0 - m.p.normal_exponent) : sigma;
    const Eigen::Vector3d y(xr * L.t * sigma, w, slide);
    const auto core = [&](const Eigen::Vector3d &yy, double g, double u) {
      detail::ModeFlow f(m, Control::straight(g, u), StepOptions{}, o);
      f.mode = static_cast<detail::Mode>(mode);
      Point z(yy(0), yy(1), 0.0, yy(2)), dz = Point::Zero();
      CHECK(f.rate(z, dz));
      return Eigen::Vector3d(dz(0), dz(1), dz(3));
    };
    detail::ExtendedRates r(m, dg, du);
    r.frame(o, nonly);
    const auto R = r.rate(static_cast<detail::Mode>(mode), y);
    const Eigen::Vector3d c0 = core(y, dg, du);
    for (int i = 0; i < 3; ++i) {
      ++compared;
      const bool differs = std::memcmp(&c0(i), &R.v(i), sizeof(double)) != 0;
      differing += differs;
      if (differs) std::fprintf(stderr, "  case %d mode %d row %d normal_only %d: %.17g vs %.17g\n", c, mode, i, int(nonly), c0(i), R.v(i));
    }
    // partials in (tau', w, slide); on the line tau' is not read (x = t there)
    const double big = std::max(R.dz.cwiseAbs().maxCoeff(), R.dd.cwiseAbs().maxCoeff()) + 1e-3;
    for (int j = 0; j < 3; ++j) {
      const double h = 1e-6 * (j == 2 ? 1.0 : std::max(std::fabs(y(j)), 1e-3));
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      e(j) = h;
      const Eigen::Vector3d fd = (core(y + e, dg, du) - core(y - e, dg, du)) / (2 * h);
      worst = std::max(worst, (fd - R.dz.col(j)).cwiseAbs().maxCoeff() / big);
    }
    for (int j = 0; j < 2; ++j) {
      if (nonly && j == 0) continue;  // perturbing dgamma leaves the s integration
      const double h = 1e-6 * std::hypot(dg, du);
      const Eigen::Vector3d fd =
          (core(y, dg + (j == 0 ? h : 0), du + (j == 1 ? h : 0)) - core(y, dg - (j == 0 ? h : 0), du - (j == 1 ? h : 0))) /
          (2 * h);
      worst = std::max(worst, (fd - R.dd.col(j)).cwiseAbs().maxCoeff() / big);
    }
  }
  std::printf("  %-22s rates: %ld values, %ld differing from ModeFlow::rate; partials max rel error vs FD %.3g\n",
              v.name, compared, differing, worst);
  CHECK(differing == 0);
  CHECK(worst < 1e-6);
}

// A pure normal increment (dgamma = 0) sits on a kink in dgamma (forward
// shear slides, dilates plastically and stays on the line): D is the
// derivative from dgamma < 0, the branch the step takes. Its dgamma column
// against second-order one-sided differences from that side, its du column
// against central ones; clean as central_fd.
FdResult backward_fd(const Model &m, const State &s0, double du, double tol) {
  auto run = [&](double a, double b, long &events, std::uint32_t &flags, bool &ok) {
    State s = s0;
    StepStats st;
    ok = step(m, s, a, b, tol, &st) == Status::ok;
    events = st.events;
    flags = s.flags;
    return Vector2(s.tau, s.sigma);
  };
  long e0, e1, e2;
  std::uint32_t f0, f1, f2;
  bool o0, o1, o2;
  const Vector2 z0 = run(0.0, du, e0, f0, o0);
  bool clean = o0;
  Matrix2 D[2];
  for (int k = 0; k < 2; ++k) {
    const double h = (k == 0 ? 1e-4 : 2e-4) * std::fabs(du);
    const Vector2 a = run(-h, du, e1, f1, o1), b = run(-2 * h, du, e2, f2, o2);
    clean = clean && o1 && o2 && e1 == e0 && e2 == e0 && f1 == f0 && f2 == f0;
    D[k].col(0) = (3.0 * z0 - 4.0 * a + b) / (2 * h);
    const Vector2 p = run(0.0, du + h, e1, f1, o1), q = run(0.0, du - h, e2, f2, o2);
    clean = clean && o1 && o2 && e1 == e0 && e2 == e0 && f1 == f0 && f2 == f0;
    D[k].col(1) = (p - q) / (2 * h);
  }
  clean = clean && max_abs(D[0] - D[1]) <= 1e-6 * max_abs(D[0]) + 1e-12;
  return {D[0], clean};
}

// Start classes of the random cases.
enum Start { below, on_line, onto_line, after_slide, start_count };
const char *start_names[start_count] = {"below the line", "on the line", "crossing onto it", "on it after sliding"};

void test_random_fd(const Variant &v, int cases, double &worst_all, double limit) {
  const Model m = model_of(v.p);
  std::mt19937_64 rng(20261220);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double tol = 1e-10;
  int clean[start_count] = {0}, total[start_count] = {0}, events[start_count] = {0}, sliding[start_count] = {0};
  double worst[start_count] = {0.0};
  for (int c = 0; c < cases; ++c) {
    const Start k = static_cast<Start>(c % start_count);
    State s;
    s.sigma = std::exp(std::log(0.05) + U(rng) * std::log(200.0));  // 0.05 .. 10 MPa
    s.slide = k == after_slide ? 0.2 + 5.0 * U(rng) : (U(rng) < 0.3 ? 2.0 * U(rng) : 0.0);
    const double t = m.law(s.sigma, s.slide).t;
    const double o = U(rng) < 0.5 ? -1.0 : 1.0;
    const double x = k == on_line || k == after_slide ? t : (k == onto_line ? (0.9 + 0.09 * U(rng)) * t : U(rng) * t);
    s.tau = o * x * s.sigma;
    s.u = U(rng);
    s.gamma = U(rng);
    // |d| 1e-4 .. 1e-2 mm, mostly forward shear (onto and along the line),
    // some reversals and closure/opening. Crossing onto the line: |d| of
    // 2e-3 .. 0.1 sigma mm, closure with shear (with these parameters shear
    // at constant u or stress draws x away from the line; closure, raising
    // tau by G_u+ and lowering tan(phi(sigma)), drives it there).
    const double mag = k == onto_line ? s.sigma * std::exp(std::log(2e-3) + U(rng) * std::log(50.0))
                                      : std::exp(std::log(1e-4) + U(rng) * std::log(1e2));
    const double ang = k == onto_line ? (0.2 + 0.6 * U(rng)) * M_PI
                                      : (U(rng) < 0.6 ? (U(rng) - 0.5) * 0.8 * M_PI : 2 * M_PI * U(rng));
    const double dg = o * mag * std::cos(ang), du = mag * std::sin(ang);
    State a = s, b = s;
    Matrix2 D;
    StepStats st;
    const Status sa = step_tangent(m, a, dg, du, tol, D, &st);
    const Status sb = step(m, b, dg, du, tol);
    CHECK(sa == sb);
    CHECK(std::memcmp(&a, &b, sizeof a) == 0);
    if (sa != Status::ok) continue;
    ++total[k];
    const FdResult fd = central_fd(m, s, dg, du, tol);
    if (!fd.clean) continue;
    ++clean[k];
    if (a.flags & flag_sliding) ++sliding[k];
    if (st.events > 0) ++events[k];
    const double err = max_abs(D - fd.D) / std::max(max_abs(fd.D), 1e-300);
    worst[k] = std::max(worst[k], err);
    if (err > limit || (getenv("IJ_SHOW") && err > 1e-6)) {
      std::fprintf(stderr, "%s case %d (%s): tau %.17g sigma %.17g slide %.17g dg %.17g du %.17g err %.3g events %ld\n",
                   v.name, c, start_names[k], s.tau, s.sigma, s.slide, dg, du, err, st.events);
      std::fprintf(stderr, "  D  %.10g %.10g %.10g %.10g\n  FD %.10g %.10g %.10g %.10g\n", D(0, 0), D(0, 1), D(1, 0),
                   D(1, 1), fd.D(0, 0), fd.D(0, 1), fd.D(1, 0), fd.D(1, 1));
    }
    CHECK(err <= limit);
  }
  for (int k = 0; k < start_count; ++k) {
    std::printf("  %-22s %-20s %3d cases, %3d clean (%3d with events, %3d ending on the line), max rel error %.3g\n",
                v.name, start_names[k], total[k], clean[k], events[k], sliding[k], worst[k]);
    worst_all = std::max(worst_all, worst[k]);
    CHECK(clean[k] >= total[k] / 3);
  }
  CHECK(events[onto_line] >= clean[onto_line] / 3);  // the crossing class does cross
}

// Named cases: a crossing onto the curved line within the increment, a long
// slide on it (sliding grows inside the increment), leaving it by reversal.
void test_named(const Variant &v) {
  const Model m = model_of(v.p);
  const double tol = 1e-10;
  struct Case { double x_of_t, sigma, slide, dg, du; const char *what; };
  const Case cases[] = {
      {0.8, 1.0, 0.0, 0.5, 0.0, "shear onto the line"},
      {0.8, 3.0, 0.0, 0.6, 0.02, "onto the line with closure"},
      {1.0, 1.0, 0.0, 0.5, 0.0, "slide on the line"},
      {1.0, 2.0, 3.0, 0.3, -0.01, "slide after 3 mm"},
      {1.0, 1.0, 1.0, -0.05, 0.0, "reversal off the line"},
      {0.5, 0.5, 0.0, 2.0, 0.0, "long shear from inside"},
      {0.5, 1.0, 0.0, 0.0, 0.05, "closure (s integration)"},  // dgamma = 0: one-sided FD
      {1.0, 2.0, 2.0, 0.0, 0.02, "closure on the line after sliding"},
      {1.0, 2.0, 2.0, 0.0, -0.02, "opening on the line after sliding"},
      {0.5, 0.3, 0.5, 0.01, -0.3, "opening towards the apex"},
  };
  for (const Case &c : cases) {
    State s;
    s.sigma = c.sigma;
    s.slide = c.slide;
    s.tau = c.x_of_t * m.law(c.sigma, c.slide).t * c.sigma;
    Matrix2 D;
    StepStats st;
    State a = s, b = s;
    CHECK(step_tangent(m, a, c.dg, c.du, tol, D, &st) == Status::ok);
    CHECK(step(m, b, c.dg, c.du, tol) == Status::ok);
    CHECK(std::memcmp(&a, &b, sizeof a) == 0);
    const FdResult fd = c.dg == 0.0 ? backward_fd(m, s, c.du, tol) : central_fd(m, s, c.dg, c.du, tol);
    const double err = max_abs(D - fd.D) / std::max(max_abs(fd.D), 1e-300);
    std::printf("  %-22s %-34s events %ld slide %.4g -> %.4g, clean %d, rel err %.3g\n", v.name, c.what, st.events,
                s.slide, a.slide, fd.clean, err);
    // one-sided differences: h^2 truncation and tol-level noise / h, 10x the central ones'
    if (fd.clean) CHECK(err <= (c.dg == 0.0 ? 1e-5 : 1e-6));
  }
}

// ij_step's path (explicit_step_tangent): extended models take the scalar
// step; the same state as explicit_step and the same D as step_tangent.
void test_explicit_path(const Variant &v) {
  const Model m = model_of(v.p);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  int n = 0;
  for (int c = 0; c < 50; ++c) {
    State s;
    s.sigma = 0.1 + 5 * U(rng);
    s.slide = U(rng) < 0.5 ? 0.0 : 3 * U(rng);
    s.tau = (U(rng) < 0.2 ? 1.0 : U(rng)) * m.law(s.sigma, s.slide).t * s.sigma;
    const double mag = std::exp(std::log(1e-5) + U(rng) * std::log(1e4)), ang = 2 * M_PI * U(rng);
    const double dg = mag * std::cos(ang), du = mag * std::sin(ang);
    State a = s, b = s, r = s;
    Matrix2 D1, D2;
    int taken = -1;
    const Status s1 = explicit_step_tangent(m, a, dg, du, 1e-8, D1, &taken);
    CHECK(s1 == explicit_step(m, r, dg, du, 1e-8));
    CHECK(s1 == step_tangent(m, b, dg, du, 1e-8, D2));
    if (s1 != Status::ok) continue;
    ++n;
    CHECK(taken == 0);
    CHECK(std::memcmp(&a, &r, sizeof a) == 0 && std::memcmp(&a, &b, sizeof a) == 0);
    CHECK(std::memcmp(D1.data(), D2.data(), sizeof(double) * 4) == 0);
  }
  CHECK(n >= 45);
}

// Zero increment: the mean (P+ + P-)/2 of the point's moduli (law at sigma, slide).
void test_zero(const Variant &v) {
  const Model m = model_of(v.p);
  State s;
  s.sigma = 2.0;
  s.slide = 1.5;
  s.tau = 0.7 * m.law(s.sigma, s.slide).t * s.sigma;
  State a = s, b = s;
  Matrix2 D;
  CHECK(step_tangent(m, a, 0.0, 0.0, 1e-10, D) == Status::ok);
  CHECK(step(m, b, 0.0, 0.0, 1e-10) == Status::ok);
  CHECK(std::memcmp(&a, &b, sizeof a) == 0);
  const ModuliPair P = moduli(m, s.tau, s.sigma, s.slide);
  CHECK(max_abs(D - 0.5 * (P.plus + P.minus)) == 0.0);
}

}  // namespace

int main(int argc, char **argv) {
  const int cases = argc > 1 ? std::atoi(argv[1]) : 200;
  std::printf("extended tangent: dual rates\n");
  for (const Variant &v : variants()) test_rates(v);
  std::printf("extended tangent: named increments (tol 1e-10)\n");
  for (const Variant &v : variants()) test_named(v);
  std::printf("extended tangent: random increments 1e-4..1e-2 mm (crossing: 2e-3..0.1 sigma mm, closure with shear), tol 1e-10, vs central differences\n");
  double worst = 0.0;
  for (const Variant &v : variants()) test_random_fd(v, cases, worst, 1e-5);
  std::printf("extended tangent: worst rel error of all clean cases %.3g\n", worst);
  for (const Variant &v : variants()) test_explicit_path(v);
  for (const Variant &v : variants()) test_zero(v);
  return CHECK_REPORT();
}
