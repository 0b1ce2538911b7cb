// The extensions beyond the paper (docs/theory.md, "Extensions"): off by
// default, each against a closed form of its own equations, the curved
// Mohr-Coulomb line held in random and cyclic walks, 2D/3D reduction and
// mirror symmetry with the extensions on, the batch kernel's scalar route.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "check.hpp"
#include "infilljoint/infilljoint.hpp"

using namespace infilljoint;

namespace {

// DEM-like parameters (docs/calibration.md) with every extension on.
Parameters extended_parameters() {
  Parameters p;
  p.phi_deg = 40.0; p.phi_c_deg = 25.0; p.G_gamma0 = 13.0; p.G_gammaf = 2.7; p.N_gamma0 = 8.0;
  p.N_gamma_dil = 5.7; p.G_u_max_plus = 12.5; p.G_u_max_minus = 24.0;
  p.dphi_deg = 4.0; p.G_gamma0_exponent = 0.4; p.G_gammaf_exponent = 0.2;
  p.line_dilatancy = 0.45; p.dilatancy_slide = 2.5; p.stress_dilatancy = 0.4; p.dilatancy_below_line = 0.8;
  return p;
}

double tan_phi_of(const Parameters &p, double sigma) {  // the log law, written out
  return std::tan((p.phi_deg - p.dphi_deg * std::log10(1.0 + sigma / p.sigma_ref)) * pi / 180.0);
}

void test_off_by_default() {
  const Parameters p;
  CHECK(!p.extended());
  Model m;
  CHECK(!m.extended);
  // each extension alone switches the model to the extended formulas
  const double Parameters::*fields[] = {&Parameters::dphi_deg, &Parameters::G_gamma0_exponent,
                                        &Parameters::G_gammaf_exponent, &Parameters::line_dilatancy,
                                        &Parameters::dilatancy_below_line, &Parameters::reversal_contraction,
                                        &Parameters::reversal_stiffness_ratio};
  for (auto f : fields) {
    Parameters q;
    q.*const_cast<double Parameters::*>(f) = 0.1;
    CHECK(q.extended());
    CHECK(m.set(q) == Status::ok && m.extended);
  }
  // the sliding scale and beta alone do nothing
  Parameters q;
  q.dilatancy_slide = 7.0;
  q.stress_dilatancy = 0.3;
  CHECK(!q.extended());
  // rules naming the field
  const struct { double Parameters::*f; double v; const char *name; } bad[] = {
      {&Parameters::dphi_deg, -1.0, "dphi_deg"}, {&Parameters::dphi_deg, 9.0, "dphi_deg"},  // 29 - 2.004*9 < 12
      {&Parameters::G_gamma0_exponent, 1.0, "G_gamma0_exponent"}, {&Parameters::G_gammaf_exponent, -0.1, "G_gammaf_exponent"},
      {&Parameters::line_dilatancy, 2.5, "line_dilatancy"}, {&Parameters::dilatancy_slide, 0.0, "dilatancy_slide"},
      {&Parameters::stress_dilatancy, -0.5, "stress_dilatancy"},
      {&Parameters::dilatancy_below_line, 1.5, "dilatancy_below_line"},
      {&Parameters::reversal_contraction, -0.1, "reversal_contraction"},
      {&Parameters::reversal_contraction, 1.5, "reversal_contraction"},
      {&Parameters::reversal_stiffness_ratio, 0.0, "reversal_stiffness_ratio"},
      {&Parameters::reversal_stiffness_ratio, 10.5, "reversal_stiffness_ratio"}};
  for (const auto &b : bad) {
    Parameters r;
    r.*(b.f) = b.v;
    const char *field = nullptr;
    CHECK(validate(r, &field) == Status::invalid_parameter && field && std::strcmp(field, b.name) == 0);
  }
  // SI scaling: the sliding scale is a length
  const Parameters s = extended_parameters().scaled(1e6, 1e-3);
  CHECK_CLOSE(s.dilatancy_slide, 2.5e-3, 1e-15, 0);
  CHECK(s.dphi_deg == 4.0 && s.G_gamma0_exponent == 0.4 && s.line_dilatancy == 0.45);
}

// The dilatancy below the line, in increment(): eq. 13 of the same state at
// the elastic part du + D dgamma' of the normal increment, D = b (x - tan
// phi(sigma)) / beta, in forward shear only; nothing on the line.
void test_dilatancy_below_line() {
  const Parameters p = extended_parameters();
  Parameters q = p;
  q.dilatancy_below_line = 0.0;
  Model m, m0;
  CHECK(m.set(p) == Status::ok && m0.set(q) == Status::ok);
  const double sigma = 5.0, t_cs = tan_phi_of(p, sigma);
  const double D_slope = p.dilatancy_below_line / p.stress_dilatancy;
  for (double x : {0.3, t_cs + 0.02, t_cs + 0.1}) {
    for (double o : {1.0, -1.0}) {  // mirror: tau < 0 with dgamma < 0 is forward shear too
      const double tau = o * x * sigma, D = std::max(x - t_cs, 0.0) * D_slope;
      for (double du : {-0.02, 0.0, 0.01}) {
        const Vector2 a = increment(m, tau, sigma, o * 0.1, du);
        const Vector2 b = increment(m0, tau, sigma, o * 0.1, du + D * 0.1);
        CHECK_CLOSE(a(0), b(0), 1e-14, 1e-14);
        CHECK_CLOSE(a(1), b(1), 1e-14, 1e-14);
        const Vector2 c = increment(m, tau, sigma, -o * 0.1, du);  // backward shear: elastic
        const Vector2 e = increment(m0, tau, sigma, -o * 0.1, du);
        CHECK(c(0) == e(0) && c(1) == e(1));
      }
    }
  }
  const double t_line = m.law(sigma, 0.0).t;  // on the line: the line's own rule, unchanged
  const Vector2 a = increment(m, t_line * sigma, sigma, 0.1, -0.01), b = increment(m0, t_line * sigma, sigma, 0.1, -0.01);
  CHECK(a(0) == b(0) && a(1) == b(1));
}

// Law against its formulas written out.
void test_law() {
  const Parameters p = extended_parameters();
  Model m;
  CHECK(m.set(p) == Status::ok);
  for (double sigma : {0.0, 0.3, 1.0, 7.0, 20.0, 2000.0})
    for (double slide : {0.0, 1.0, 6.0}) {
      const Law L = m.law(sigma, slide);
      const double sc = std::min(sigma, phi_sigma_cap * p.sigma_ref);
      const double d = p.line_dilatancy * std::exp(-slide / p.dilatancy_slide);
      CHECK_CLOSE(L.t, tan_phi_of(p, sc) + p.stress_dilatancy * d, 1e-14, 0);
      const double y = std::max(sigma / p.sigma_ref, 1e-3);
      CHECK_CLOSE(L.G0, p.G_gamma0 * std::pow(y, 0.4), 1e-14, 0);
      CHECK_CLOSE(L.Gf, p.G_gammaf * std::pow(y, 0.2), 1e-14, 0);
      CHECK_CLOSE(L.N_line, d * p.normal_unload_ratio * p.N_uf * std::pow(sigma, 1.0 / 3.0), 1e-14, 0);
      // slopes of the line sigma t(sigma, slide) by central differences
      const double hs = 1e-6 * std::max(sigma, 1.0), hg = 1e-6;
      if (sigma > 2 * hs && sigma < phi_sigma_cap * p.sigma_ref) {
        const double dn = ((sigma + hs) * m.law(sigma + hs, slide).t - (sigma - hs) * m.law(sigma - hs, slide).t) / (2 * hs);
        CHECK_CLOSE(L.t_sigma, dn, 1e-8, 1e-10);
      }
      const double ds = sigma * (m.law(sigma, slide + hg).t - m.law(sigma, slide - hg).t) / (2 * hg);
      CHECK_CLOSE(L.t_slide, ds, 1e-7, 1e-10);
    }
  // moduli: G at tau = 0 is the power law; on the line the forward-shear
  // flow is tangent to the moving line
  const ModuliPair P = moduli(m, 0.0, 5.0);
  CHECK_CLOSE(P.plus(0, 0), p.G_gamma0 * std::pow(5.0, 0.4), 1e-14, 0);
  CHECK_CLOSE(P.minus(0, 0), p.G_gamma0 * std::pow(5.0, 0.4), 1e-14, 0);
  const Law L = m.law(5.0, 1.0);
  const ModuliPair Q = moduli(m, L.t * 5.0, 5.0, 1.0);
  CHECK_CLOSE(Q.plus(1, 0), L.N_line, 1e-15, 0);
  CHECK_CLOSE(Q.plus(0, 0), L.t_sigma * L.N_line + L.t_slide, 1e-14, 0);
}

// Normal unloading on the curved line: the joint follows tau = sigma t(sigma)
// and, since N(x) = N_uf at x = t whatever t is, sigma(u) keeps the closed
// form s = sigma^(2/3) linear in u with slope (2/3) r_n N_uf sigma_ref^(-1/3).
void test_curved_line_unloading() {
  Parameters p = extended_parameters();
  p.line_dilatancy = 0.0;  // line fixed in slide
  p.G_u_max_minus = 5.0;   // below t N_u^- down to sigma ~ 0.03: the joint stays on the line
  Model m;
  CHECK(m.set(p) == Status::ok);
  State s;
  s.sigma = 20.0;
  s.tau = m.law(20.0, 0.0).t * 20.0;
  const double du = -0.05;
  double worst = 0.0;
  for (int k = 1; k <= 20; ++k) {
    CHECK(step(m, s, 0.0, du, 1e-10) == Status::ok);
    const double s23 = std::pow(20.0, 2.0 / 3.0) + (2.0 / 3.0) * p.normal_unload_ratio * p.N_uf * du * k;
    if (s23 <= 0) break;
    CHECK_CLOSE(s.sigma, std::pow(s23, 1.5), 1e-9, 1e-12);
    CHECK((s.flags & flag_sliding) != 0);
    worst = std::max(worst, std::fabs(s.tau / s.sigma - tan_phi_of(p, s.sigma)));
  }
  CHECK(worst <= 1e-13);
  std::printf("curved line, normal unloading: max |tau/sigma - tan phi(sigma)| = %.2e\n", worst);
}

// CNL on the line with dilatancy: sigma fixed, the sliding is the shear since
// the start, so tau(gamma) = sigma (tan phi(sigma) + beta d0 exp(-gamma/g_d)):
// a peak (at the start) and softening towards the critical state.
void test_cnl_softening() {
  const Parameters p = extended_parameters();
  Model m;
  CHECK(m.set(p) == Status::ok);
  const double sigma = 1.0;
  State s;
  s.sigma = sigma;
  s.tau = m.law(sigma, 0.0).t * sigma;
  double worst = 0.0, u_prev = s.u;
  for (int k = 1; k <= 50; ++k) {
    StepOptions o;
    o.tol = 1e-10;
    CHECK(advance(m, s, Control::condition(0.1, 0, 1, 0, 0), o) == Status::ok);
    const double g = 0.1 * k;
    const double expect = sigma * (tan_phi_of(p, sigma) + p.stress_dilatancy * p.line_dilatancy * std::exp(-g / p.dilatancy_slide));
    worst = std::max(worst, std::fabs(s.tau - expect));
    CHECK_CLOSE(s.slide, g, 1e-12, 1e-14);
    CHECK_CLOSE(s.sigma, sigma, 1e-12, 0);
    CHECK(s.u < u_prev);  // still dilating
    u_prev = s.u;
  }
  CHECK(worst <= 1e-9);
  std::printf("CNL on the line with dilatancy: max |tau - closed form| = %.2e MPa\n", worst);
}

bool admissible(const Model &m, const State &s) {
  return s.sigma >= 0.0 && std::fabs(s.tau) <= m.law(s.sigma, s.slide).t * s.sigma * (1.0 + 1e-12) + 1e-300 &&
         s.slide >= 0.0;
}

// Random and cyclic walks: every step succeeds, stays in the curved domain,
// the sliding never decreases.
void test_walks() {
  const Parameters p = extended_parameters();
  Model m;
  CHECK(m.set(p) == Status::ok);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  long fails = 0, outside = 0, back = 0, n = 0;
  for (int walk = 0; walk < 40; ++walk) {
    State s;
    s.sigma = 10.0 * (1 + U(rng));
    for (int k = 0; k < 400; ++k, ++n) {
      const double prev = s.slide;
      Status st;
      if (walk % 2 == 0) {
        st = step(m, s, 0.2 * U(rng), 0.03 * U(rng), 1e-8);
      } else {  // cyclic CNS shear
        StepOptions o;
        st = advance(m, s, Control::condition(((k / 20) % 2 ? -0.1 : 0.1), 0, 1, 0, 10.0 * (walk % 3)), o);
      }
      fails += st != Status::ok;
      outside += !admissible(m, s);
      back += s.slide < prev;
    }
  }
  CHECK(fails == 0 && outside == 0 && back == 0);
  std::printf("extended walks: %ld steps, %ld failed, %ld outside the curved line, %ld slide decreases\n", n, fails,
              outside, back);
}

// 3D aligned increments are exactly the 2D step; mirrored paths mirror.
void test_reduction_and_mirror() {
  const Parameters p = extended_parameters();
  Model m;
  CHECK(m.set(p) == Status::ok);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  State a, b;
  State3D c;
  a.sigma = b.sigma = c.sigma = 3.0;
  int mismatch = 0, mirror = 0;
  for (int k = 0; k < 600; ++k) {
    const double dg = 0.15 * U(rng) + 0.05, du = 0.02 * U(rng);
    CHECK(step(m, a, dg, du, 1e-8) == Status::ok);
    CHECK(step(m, b, -dg, du, 1e-8) == Status::ok);
    CHECK(step3d(m, c, dg, 0.0, du, 1e-8) == Status::ok);  // along axis 1: tau2 stays 0
    mismatch += !(c.tau1 == a.tau && c.tau2 == 0.0 && c.sigma == a.sigma && c.u == a.u && c.slide == a.slide);
    mirror += !(b.tau == -a.tau && b.sigma == a.sigma && b.u == a.u && b.slide == a.slide);
  }
  CHECK(mismatch == 0 && mirror == 0);
  CHECK(a.slide > 0.0);  // the walk did slide
  // a 3D state rotated in the plane gives the rotated response
  State3D r;
  const double cth = std::cos(0.7), sth = std::sin(0.7);
  r.sigma = 3.0;
  State e;
  e.sigma = 3.0;
  for (int k = 0; k < 100; ++k) {
    CHECK(step3d(m, r, 0.05 * cth, 0.05 * sth, -0.001, 1e-8) == Status::ok);
    CHECK(step(m, e, 0.05, -0.001, 1e-8) == Status::ok);
  }
  CHECK_CLOSE(std::hypot(r.tau1, r.tau2), e.tau, 1e-12, 1e-14);
  CHECK_CLOSE(r.slide, e.slide, 1e-12, 1e-14);
}

// With an extension on, the batch kernels give the scalar step exactly.
void test_batch_route() {
  const Parameters p = extended_parameters();
  Model m;
  CHECK(m.set(p) == Status::ok);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const std::size_t n = 300;
  std::vector<State> st(n), ref;
  std::vector<double> dg(n), du(n), tau(n), sig(n), u(n), g(n), sl(n), op(n, 0.0);
  for (auto &s : st) { s.sigma = 5.0 * (1 + U(rng)); s.tau = 0.5 * s.sigma * U(rng); }
  for (std::size_t i = 0; i < n; ++i) { tau[i] = st[i].tau; sig[i] = st[i].sigma; u[i] = g[i] = sl[i] = 0.0; }
  ref = st;
  int diff = 0;
  for (int k = 0; k < 10; ++k) {
    for (std::size_t i = 0; i < n; ++i) { dg[i] = 0.3 * U(rng); du[i] = 0.01 * U(rng); }
    CHECK(step_batch(m, n, st.data(), dg.data(), du.data(), 1e-8, nullptr) == Status::ok);
    CHECK(step_batch(m, n, tau.data(), sig.data(), u.data(), g.data(), op.data(), dg.data(), du.data(), 1e-8, nullptr,
                     sl.data()) == Status::ok);
    for (std::size_t i = 0; i < n; ++i) {
      CHECK(step(m, ref[i], dg[i], du[i], 1e-8) == Status::ok);
      diff += !(st[i].tau == ref[i].tau && st[i].sigma == ref[i].sigma && st[i].slide == ref[i].slide);
      diff += 1000 * !(tau[i] == ref[i].tau && sig[i] == ref[i].sigma && sl[i] == ref[i].slide && op[i] == ref[i].opening);
    }
  }
  CHECK(diff == 0);
  if (diff) std::printf("batch mismatches: AoS %d, SoA %d\n", diff % 1000, diff / 1000);
  // the SoA form needs the slide array when the dilatancy is on
  CHECK(step_batch(m, n, tau.data(), sig.data(), u.data(), g.data(), nullptr, dg.data(), du.data(), 1e-8, nullptr) ==
        Status::invalid_state);
}

// The plastic dilatancy below the line starts at x = tan(phi(sigma)), a kink
// of the flow inside the dilatant zone: the integrator locates it as an event
// (events.hpp, ev_cs). Without that an increment across it met tol only to
// ~100 tol (tau off by 4e-9 MPa at tol 1e-10, 1e-9 at tol 1e-12).
void test_kink_located() {
  Model m;
  CHECK(m.set(extended_parameters()) == Status::ok);
  State s;  // x = 0.868 above tan(phi(sigma)) = 0.826, falling below it within the increment
  s.tau = 0.259139714737181; s.sigma = 0.29846916016929242; s.slide = 0.95613727418310901;
  State ref = s;
  CHECK(step(m, ref, 0.0008915278129520848, -0.0017457839907141989, 1e-13) == Status::ok);
  double worst = 0.0;
  for (double tol : {1e-8, 1e-10, 1e-12}) {
    State a = s;
    StepStats st;
    CHECK(step(m, a, 0.0008915278129520848, -0.0017457839907141989, tol, &st) == Status::ok);
    CHECK(st.events >= 1);
    const double e = std::max(std::fabs(a.tau - ref.tau), std::fabs(a.sigma - ref.sigma)) / (tol * m.p.sigma_ref);
    worst = std::max(worst, e);
  }
  std::printf("across x = tan(phi(sigma)): max error / (tol sigma_ref) %.3g at tol 1e-8, 1e-10, 1e-12\n", worst);
  CHECK(worst <= 1.0);
}


// The reversal contraction: a step back (dgamma' < 0) in the contractant zone
// reads N_gamma^- = -N_gamma0 + c_r (N_gamma0 + r N_gamma_dil) instead of the
// paper's -N_gamma0; every other modulus, every forward step (eq. 13's blend
// of P- included) and every step in the dilatant zone or on the line are the
// paper's bit for bit. On CND
// (du = 0) eq. 13 reduces to the gamma column, so along a step back within
// the contractant zone tau and sigma move linearly: dtau = G_gamma0 dgamma',
// dsigma = N_gamma^- dgamma' (closed form, through the integrator too).
void test_reversal_contraction() {
  Parameters q;  // Table 2 with the extension
  q.reversal_contraction = 0.6;
  Model m, m0;
  CHECK(m.set(q) == Status::ok && m.extended && m0.set(Parameters{}) == Status::ok);
  const double c = q.reversal_contraction, N_minus = -q.N_gamma0 + c * (q.N_gamma0 + q.dilatancy_unload_ratio * q.N_gamma_dil);
  CHECK_CLOSE(N_minus, 6.18, 1e-12, 0);  // -2.4 + 0.6 (2.4 + 3.5 x 3.4): a contraction
  const double sigma = 5.0, tc = q.tan_phi_c(), t = q.tan_phi();
  for (double o : {1.0, -1.0}) {  // mirror: tau < 0 sheared back with dgamma > 0
    for (double x : {0.05, 0.5 * tc, 0.95 * tc}) {
      const double tau = o * x * sigma;
      const Vector2 a = increment(m, tau, sigma, -o * 0.01, 0.0);
      CHECK_CLOSE(a(0), -o * q.G_gamma0 * 0.01, 1e-14, 1e-16);
      CHECK_CLOSE(a(1), -N_minus * 0.01, 1e-14, 1e-16);
      for (double du : {-0.003, 0.0, 0.002}) {
        // forward steps (eq. 13's blend of P- included): the paper's
        const Vector2 f = increment(m, tau, sigma, o * 0.01, du), f0 = increment(m0, tau, sigma, o * 0.01, du);
        CHECK(f(0) == f0(0) && f(1) == f0(1));
      }
      // a step back with du != 0: eq. 13 with N_gamma^- of the extension in P-
      const double dgb = -o * 0.01, dub = 0.002, n = std::hypot(dgb, dub);
      const Vector2 b = increment(m, tau, sigma, dgb, dub), b0 = increment(m0, tau, sigma, dgb, dub);
      CHECK(b(0) == b0(0));
      CHECK_CLOSE(b(1) - b0(1), (N_minus + q.N_gamma0) * 0.5 * (-0.01 - 0.01 * 0.01 / n), 1e-9, 1e-17);
    }
    for (double x : {1.2 * tc, 0.9 * t, t}) {  // the dilatant zone and the line: the paper's
      const double tau = o * x * sigma;
      for (double du : {-0.003, 0.0, 0.002}) {
        const Vector2 b = increment(m, tau, sigma, -o * 0.01, du), b0 = increment(m0, tau, sigma, -o * 0.01, du);
        CHECK(b(0) == b0(0) && b(1) == b0(1));
      }
    }
    // the integrator on CND: x from 0.8 tan(phi_c) down, within the zone (tau stays > 0)
    State s;
    s.sigma = sigma;
    s.tau = o * 0.8 * tc * sigma;
    const State s0 = s;
    const double dg = -o * 0.1;  // 0.38 MPa of tau unloaded, x stays in (0, tan(phi_c))
    CHECK(step(m, s, dg, 0.0, 1e-10) == Status::ok);
    CHECK_CLOSE(s.tau - s0.tau, -o * q.G_gamma0 * 0.1, 1e-9, 1e-12);
    CHECK_CLOSE(s.sigma - s0.sigma, -N_minus * 0.1, 1e-9, 1e-12);
    CHECK(o * s.tau > 0.0 && o * s.tau / s.sigma < tc);
  }
  // opening near sigma = 0 with a little forward shear reaches the apex as the paper does
  for (double c : {0.6, 1.0}) {
    Parameters r = q;
    r.reversal_contraction = c;
    Model mc;
    CHECK(mc.set(r) == Status::ok);
    State s, s0;
    s.tau = s0.tau = -0.0235343;
    s.sigma = s0.sigma = 0.0424571;
    CHECK(step(mc, s, -0.000747655, -0.0121261, 1e-8) == Status::ok);
    CHECK(step(m0, s0, -0.000747655, -0.0121261, 1e-8) == Status::ok);
    CHECK(s.sigma == 0.0 && s.tau == 0.0 && s.opening == s0.opening && s.opening > 0.0);
  }
  // c_r = 1: no jump of N_gamma^- at tan(phi_c)
  Parameters r = q;
  r.reversal_contraction = 1.0;
  Model m1;
  CHECK(m1.set(r) == Status::ok);
  const ModuliPair below = moduli(m1, tc * (1.0 - 1e-12) * sigma, sigma), above = moduli(m1, tc * sigma, sigma);
  CHECK_CLOSE(below.minus(1, 0), above.minus(1, 0), 1e-15, 0);
  CHECK_CLOSE(above.minus(1, 0), r.dilatancy_unload_ratio * r.N_gamma_dil, 1e-15, 0);
  // 3D along one axis = 2D, and the mirror, on a cyclic walk with the extension:
  // 40 steps forward (dilating a little), 40 back closing (as under CNL: without
  // closure a step back slides down the line to sigma = 0, never below tan(phi_c))
  State a, b;
  State3D d;
  a.sigma = b.sigma = d.sigma = 3.0;
  std::mt19937_64 rng(26);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int mismatch = 0, mirror = 0, backs_below_tc = 0;
  for (int k = 0; k < 600; ++k) {
    const double sgn = (k / 40) % 2 ? -1.0 : 1.0, dg = sgn * 0.02 * (1.0 + 0.5 * U(rng));
    const double du = (sgn < 0 ? 0.4 : -0.05) * std::fabs(dg) + 0.001 * U(rng);
    backs_below_tc += a.tau * dg < 0.0 && std::fabs(a.tau) < tc * a.sigma;
    CHECK(step(m, a, dg, du, 1e-8) == Status::ok);
    CHECK(step(m, b, -dg, du, 1e-8) == Status::ok);
    CHECK(step3d(m, d, dg, 0.0, du, 1e-8) == Status::ok);
    mismatch += !(d.tau1 == a.tau && d.tau2 == 0.0 && d.sigma == a.sigma && d.u == a.u);
    mirror += !(b.tau == -a.tau && b.sigma == a.sigma && b.u == a.u);
  }
  CHECK(mismatch == 0 && mirror == 0);
  CHECK(backs_below_tc > 50);  // the walk did step back in the contractant zone
}

// The reversal stiffness: a step back (dgamma' < 0) unloads tau at
// G_back = G_gamma0 [rho + (1 - rho) f(x)] instead of the paper's G_gamma0;
// every other modulus and every forward step (eq. 13's blend of P- included)
// are the paper's bit for bit. On CND (du = 0) eq. 13 reduces to the gamma
// column: along a step back in the contractant zone dtau/ds = -G_back(tau /
// sigma) and dsigma/ds = N_gamma0 (s the distance back), which the
// integrator must follow to its tolerance (reference: RK4 in 2e4 steps).
void test_reversal_stiffness() {
  Parameters q;  // Table 2 with the extension
  q.reversal_stiffness_ratio = 0.4;
  Model m, m0;
  CHECK(m.set(q) == Status::ok && m.extended && m0.set(Parameters{}) == Status::ok);
  const double rho = q.reversal_stiffness_ratio, sigma = 5.0, t = q.tan_phi(), tc = q.tan_phi_c();
  const auto f = [&](double x) { return (1.0 - std::exp(-x / t)) / (1.0 - std::exp(-1.0)); };
  const auto G_back = [&](double x) { return q.G_gamma0 * (rho + (1.0 - rho) * f(x)); };
  CHECK_CLOSE(G_back(0.0), 1.52, 1e-15, 0);  // 0.4 x 3.8: the softest, at tau = 0
  for (double o : {1.0, -1.0}) {  // mirror: tau < 0 sheared back with dgamma > 0
    for (double x : {0.05, 0.5 * tc, 1.5 * tc, 0.9 * t, t}) {
      const double tau = o * x * sigma;
      const Vector2 a = increment(m, tau, sigma, -o * 0.01, 0.0), a0 = increment(m0, tau, sigma, -o * 0.01, 0.0);
      CHECK_CLOSE(a(0), -o * G_back(x) * 0.01, 1e-14, 1e-16);
      CHECK(a(1) == a0(1));  // the normal column is the paper's
      // moduli(): P- is a step back's (for tau < 0 the mirror: a step back is dgamma > 0, P+'s column)
      const ModuliPair P = moduli(m, tau, sigma);
      CHECK_CLOSE(o > 0 ? P.minus(0, 0) : P.plus(0, 0), G_back(x), 1e-14, 0);
      for (double du : {-0.003, 0.0, 0.002}) {
        // forward steps (eq. 13's blend of P- included): the paper's
        const Vector2 g = increment(m, tau, sigma, o * 0.01, du), g0 = increment(m0, tau, sigma, o * 0.01, du);
        CHECK(g(0) == g0(0) && g(1) == g0(1));
      }
    }
  }
  // on the line f = 1: a step back starts at G_gamma0, as the paper's
  CHECK_CLOSE(increment(m, t * sigma, sigma, -0.01, 0.0)(0), -q.G_gamma0 * 0.01, 1e-15, 0);
  // the integrator on CND from x = 0.8 tan(phi_c), 0.3 mm back, within the contractant zone
  for (double o : {1.0, -1.0}) {
    State s;
    s.sigma = sigma;
    s.tau = o * 0.8 * tc * sigma;
    double T = 0.8 * tc * sigma, S = sigma;  // the reference, oriented
    const int n = 20000;
    const double h = 0.3 / n;
    const auto rate = [&](double tt, double ss) { return -G_back(tt / ss); };
    for (int k = 0; k < n; ++k) {  // RK4 in s; sigma is linear in s (dsigma/ds = N_gamma0)
      const double k1 = rate(T, S), k2 = rate(T + 0.5 * h * k1, S + 0.5 * h * q.N_gamma0);
      const double k3 = rate(T + 0.5 * h * k2, S + 0.5 * h * q.N_gamma0), k4 = rate(T + h * k3, S + h * q.N_gamma0);
      T += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
      S += h * q.N_gamma0;
    }
    CHECK(T > 0.0 && T / S < tc);  // stayed in the zone
    CHECK(step(m, s, -o * 0.3, 0.0, 1e-10) == Status::ok);
    CHECK_CLOSE(o * s.tau, T, 1e-8, 1e-10);
    CHECK_CLOSE(s.sigma, S, 1e-9, 1e-12);
  }
  // a long step back crosses tau = 0 (rho > 0) and loads the other way at the paper's G_gamma^+
  State s;
  s.sigma = sigma;
  s.tau = 0.5 * sigma;
  CHECK(step(m, s, -3.0, 0.0, 1e-8) == Status::ok);
  CHECK(s.tau < 0.0);
}

}  // namespace

int main() {
  test_off_by_default();
  test_law();
  test_dilatancy_below_line();
  test_curved_line_unloading();
  test_cnl_softening();
  test_walks();
  test_reduction_and_mirror();
  test_batch_route();
  test_kink_located();
  test_reversal_contraction();
  test_reversal_stiffness();
  return CHECK_REPORT();
}
