// The consistent tangent (tangent.hpp): the moduli slopes and the flow
// Jacobians against finite differences, the tangent of a finite increment
// against central differences of step() on random states and increments, the
// bit-identical state, the open joint, the zero increment.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>

#include "check.hpp"
#include "infilljoint/infilljoint.hpp"
#include "tangent_fd.hpp"

using namespace infilljoint;

namespace {

using tangent_fd::central_fd;
using tangent_fd::FdResult;
using tangent_fd::max_abs;

// eqs. 22-24: dP/dx against central differences, each zone, several x
void test_moduli_slopes() {
  Model m;
  double worst = 0.0;
  for (Zone z : {Zone::contractant, Zone::dilatant, Zone::line})
    for (double x : {0.0, 0.3 * m.tc, m.tc, 0.5 * (m.tc + m.t), 0.9 * m.t, m.t}) {
      const double h = 1e-6;
      const ModuliPair a = oriented_moduli(m, z, x + h), b = oriented_moduli(m, z, x - h);
      const ModuliPair d = oriented_moduli_dx(m, z, x);
      for (int i = 0; i < 4; ++i) {
        const double fp = (a.plus(i / 2, i % 2) - b.plus(i / 2, i % 2)) / (2 * h);
        const double fm = (a.minus(i / 2, i % 2) - b.minus(i / 2, i % 2)) / (2 * h);
        worst = std::max({worst, std::fabs(fp - d.plus(i / 2, i % 2)), std::fabs(fm - d.minus(i / 2, i % 2))});
      }
    }
  std::printf("moduli slopes: max |dP/dx - FD| = %.3g MPa/mm (FD rounding ~1e-9)\n", worst);
  CHECK(worst < 1e-7);
}

// The rate Jacobians of each mode against central differences of the rate itself.
void test_rate_jacobians() {
  Model m;
  double worst = 0.0;
  const double dirs[][2] = {{1e-3, 2e-4}, {-1e-3, 5e-4}, {3e-4, -1e-3}, {0.0, 1e-3}};
  for (const auto &dv : dirs)
    for (int mode = 0; mode < 4; ++mode)
      for (double xr : {0.1, 0.5, 0.8}) {
        const bool nonly = dv[0] == 0.0;
        const double sigma = 1.3, tau = xr * m.t * sigma;
        const double w = nonly ? std::pow(sigma, 2.0 / 3.0) : sigma;
        auto make = [&](double dg, double du) {
          detail::ModeRates f(m, dg, du);
          f.frame(1.0, nonly);
          return f;
        };
        const detail::Mode md = static_cast<detail::Mode>(mode);
        const detail::ModeRates f0 = make(dv[0], dv[1]);
        const auto r = f0.rate(md, Vector2(tau, w));
        for (int j = 0; j < 2; ++j) {
          const double h = 1e-6;
          Vector2 e = Vector2::Zero();
          e(j) = h;
          const auto rp = f0.rate(md, Vector2(tau, w) + e);
          const auto rm = f0.rate(md, Vector2(tau, w) - e);
          const Vector2 fd = (rp.v - rm.v) / (2 * h);
          worst = std::max(worst, (fd - r.dz.col(j)).cwiseAbs().maxCoeff() / (1e-3 + r.dz.cwiseAbs().maxCoeff()));
          if (nonly && j == 0) continue;  // perturbing dgamma leaves the s integration
          const double hd = 1e-9;
          const detail::ModeRates sp = make(dv[0] + (j == 0 ? hd : 0), dv[1] + (j == 1 ? hd : 0));
          const detail::ModeRates sm = make(dv[0] - (j == 0 ? hd : 0), dv[1] - (j == 1 ? hd : 0));
          const Vector2 fdd = (sp.rate(md, Vector2(tau, w)).v - sm.rate(md, Vector2(tau, w)).v) / (2 * hd);
          worst = std::max(worst, (fdd - r.dd.col(j)).cwiseAbs().maxCoeff() / (1e-3 + r.dd.cwiseAbs().maxCoeff()));
        }
      }
  std::printf("rate Jacobians: max rel error vs FD = %.3g\n", worst);
  CHECK(worst < 1e-6);
}

void test_random_fd(int cases, double mag_lo, double mag_hi) {
  Model m;
  std::mt19937_64 rng(20261215);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double tol = 1e-10;
  int clean = 0, sliding = 0, with_events = 0;
  double worst = 0.0;
  for (int c = 0; c < cases; ++c) {
    State s;
    s.sigma = std::exp(std::log(0.05) + U(rng) * std::log(100.0));  // 0.05 .. 5 MPa
    const double r = U(rng);
    const double x = r < 0.15 ? m.t : (r < 0.2 ? m.tc : U(rng) * m.t);
    s.tau = (U(rng) < 0.5 ? -1.0 : 1.0) * x * s.sigma;
    s.u = U(rng);
    s.gamma = U(rng);
    const double mag = std::exp(std::log(mag_lo) + U(rng) * std::log(mag_hi / mag_lo));
    const double q = U(rng);
    const double ang = q < 0.1 ? 0.0 : (q < 0.2 ? M_PI : (q < 0.25 ? 0.5 * M_PI : (q < 0.3 ? -0.5 * M_PI : 2 * M_PI * U(rng))));
    const double dg = q >= 0.2 && q < 0.3 ? 0.0 : mag * std::cos(ang);
    const double du = q < 0.2 ? 0.0 : mag * std::sin(ang);
    State a = s, b = s;
    Matrix2 D;
    StepStats st;
    const Status sa = step_tangent(m, a, dg, du, tol, D, &st);
    const Status sb = step(m, b, dg, du, tol);
    CHECK(sa == sb);
    CHECK(std::memcmp(&a, &b, sizeof a) == 0);
    if (sa != Status::ok) continue;
    const FdResult fd = central_fd(m, s, dg, du, tol);
    if (!fd.clean) continue;
    ++clean;
    if (a.flags & flag_sliding) ++sliding;
    if (st.events > 0) ++with_events;
    const double err = max_abs(D - fd.D) / std::max(max_abs(fd.D), 1e-300);
    if (err > worst) worst = err;
    if (err > 1e-4) {
      std::fprintf(stderr, "case %d: tau %.17g sigma %.17g dg %.17g du %.17g err %.3g events %ld\n", c, s.tau,
                   s.sigma, dg, du, err, st.events);
      std::fprintf(stderr, "  D  %.10g %.10g %.10g %.10g\n  FD %.10g %.10g %.10g %.10g\n", D(0, 0), D(0, 1), D(1, 0),
                   D(1, 1), fd.D(0, 0), fd.D(0, 1), fd.D(1, 0), fd.D(1, 1));
    }
    CHECK(err <= 1e-4);
  }
  std::printf("random tangents, |d| in [%g, %g] mm: %d cases, %d with a clean FD (%d ending on the line, %d crossing events); "
              "max rel error vs FD %.3g\n", mag_lo, mag_hi, cases, clean, sliding, with_events, worst);
  CHECK(clean >= cases / 2);
}

// Events inside the increment: the tangent must follow the located switch.
void test_event_cases() {
  Model m;
  const double tol = 1e-10;
  struct Case { double tau, sigma, dg, du; const char *what; };
  const Case cases[] = {
      {0.9 * 0.2126 * 1.0, 1.0, 5e-2, 0.0, "shear across tan(phi_c)"},
      {0.5, 1.0, 1.0, 0.0, "shear onto the line"},
      {0.5, 1.0, 1.0, 0.05, "shear onto the line with closure"},
      {0.554, 1.0, -0.05, 0.2, "closure leaving the line"},
      {0.05, 1.0, -0.2, 0.0, "reversal through tau = 0"},
      {0.3, 1.0, 0.01, -0.3, "opening towards the apex"},
      {0.1, 0.5, 0.0, 0.05, "closure (s integration)"},
      {0.0, 0.0, 0.0, 0.05, "closure from the apex (s integration)"},
  };
  for (const Case &c : cases) {
    State s;
    s.tau = c.tau;
    s.sigma = c.sigma;
    Matrix2 D;
    StepStats st;
    State a = s;
    CHECK(step_tangent(m, a, c.dg, c.du, tol, D, &st) == Status::ok);
    const FdResult fd = central_fd(m, s, c.dg, c.du, tol);
    const double err = max_abs(D - fd.D) / std::max(max_abs(fd.D), 1e-300);
    std::printf("  %-36s events %ld clean %d rel err %.3g |D| %.4g\n", c.what, st.events, fd.clean, err, max_abs(D));
    if (fd.clean && max_abs(fd.D) > 0) CHECK(err <= 1e-4);
  }
}

void test_open_and_zero() {
  Model m;
  State s;
  s.tau = 0.2;
  s.sigma = 0.5;
  Matrix2 D;
  // extension far past sigma = 0: open at the end, tangent exactly zero
  State a = s;
  CHECK(step_tangent(m, a, 0.01, -0.5, 1e-10, D) == Status::ok);
  CHECK((a.flags & flag_open) != 0);
  CHECK(D(0, 0) == 0.0 && D(0, 1) == 0.0 && D(1, 0) == 0.0 && D(1, 1) == 0.0);
  // an open joint staying open
  State o = a;
  CHECK(step_tangent(m, o, 0.01, -0.01, 1e-10, D) == Status::ok);
  CHECK(D.cwiseAbs().maxCoeff() == 0.0);
  // zero increment: the direction mean (P+ + P-)/2, state unchanged
  State z = s;
  CHECK(step_tangent(m, z, 0.0, 0.0, 1e-10, D) == Status::ok);
  const ModuliPair P = moduli(m, s.tau, s.sigma);
  CHECK(max_abs(D - 0.5 * (P.plus + P.minus)) == 0.0);
  State z2 = s;
  CHECK(step(m, z2, 0.0, 0.0, 1e-10) == Status::ok);
  CHECK(std::memcmp(&z, &z2, sizeof z) == 0);
  // the small-increment limit along a direction is eq. 13's Jacobian there
  State y = s;
  const double e = 1e-7;
  CHECK(step_tangent(m, y, e, 0.0, 1e-12, D) == Status::ok);
  CHECK_CLOSE(D(0, 0), P.plus(0, 0), 1e-5, 0);
  CHECK_CLOSE(D(1, 0), P.plus(1, 0), 1e-5, 0);
}


// 3D: against central differences of step3d, aligned and not.
void test_3d(int cases) {
  Model m;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double tol = 1e-10;
  double worst = 0.0, worst_aligned = 0.0;
  int clean = 0, aligned = 0;
  for (int c = 0; c < cases; ++c) {
    State3D s;
    s.sigma = std::exp(std::log(0.05) + U(rng) * std::log(100.0));
    const double x = U(rng) < 0.15 ? m.t : U(rng) * m.t, phi = 2 * M_PI * U(rng);
    s.tau1 = x * s.sigma * std::cos(phi);
    s.tau2 = x * s.sigma * std::sin(phi);
    const double mag = std::exp(std::log(1e-4) + U(rng) * std::log(100.0));
    const bool along_tau = U(rng) < 0.3;
    const double a = along_tau ? phi + (U(rng) < 0.5 ? 0.0 : M_PI) : 2 * M_PI * U(rng), b = M_PI * (U(rng) - 0.5);
    const double dg1 = mag * std::cos(b) * std::cos(a), dg2 = mag * std::cos(b) * std::sin(a), du = mag * std::sin(b);
    State3D t = s, r = s;
    Matrix3 D;
    StepStats st;
    const Status s1 = step3d_tangent(m, t, dg1, dg2, du, tol, D, &st);
    CHECK(s1 == step3d(m, r, dg1, dg2, du, tol));
    CHECK(std::memcmp(&t, &r, sizeof t) == 0);
    if (s1 != Status::ok) continue;
    Matrix3 F[2];
    bool ok = true;
    const double q[3] = {dg1, dg2, du};
    for (int k = 0; k < 2; ++k)
      for (int j = 0; j < 3; ++j) {
        const double h = (k == 0 ? 1e-4 : 2e-4) * mag;
        double qp[3] = {q[0], q[1], q[2]}, qm[3] = {q[0], q[1], q[2]};
        qp[j] += h;
        qm[j] -= h;
        State3D p = s, n = s;
        StepStats sp, sn;
        ok = ok && step3d(m, p, qp[0], qp[1], qp[2], tol, &sp) == Status::ok &&
             step3d(m, n, qm[0], qm[1], qm[2], tol, &sn) == Status::ok && sp.events == st.events &&
             sn.events == st.events && p.flags == t.flags && n.flags == t.flags;
        F[k].col(j) = Eigen::Vector3d(p.tau1 - n.tau1, p.tau2 - n.tau2, p.sigma - n.sigma) / (2 * h);
      }
    const double big = F[0].cwiseAbs().maxCoeff();
    ok = ok && (F[0] - F[1]).cwiseAbs().maxCoeff() <= 1e-6 * big;
    if (!ok) continue;
    ++clean;
    const double err = (D - F[0]).cwiseAbs().maxCoeff() / big;
    const bool al = along_tau;
    aligned += al;
    (al ? worst_aligned : worst) = std::max(al ? worst_aligned : worst, err);
    if (err > 1e-4) {
      std::fprintf(stderr, "3D case %d (aligned %d): err %.3g\n", c, int(al), err);
      for (int i = 0; i < 3; ++i)
        std::fprintf(stderr, "  D %12.6g %12.6g %12.6g   FD %12.6g %12.6g %12.6g\n", D(i, 0), D(i, 1), D(i, 2), F[0](i, 0),
                     F[0](i, 1), F[0](i, 2));
    }
    CHECK(err <= 1e-4);
  }
  std::printf("3D tangents: %d cases, %d with a clean FD (%d along tau); max rel error vs FD %.3g (across), %.3g (along tau)\n",
              cases, clean, aligned, worst, worst_aligned);
  CHECK(clean >= cases / 2);
  // an open 3D joint: exactly zero
  State3D o;
  o.sigma = 0.5;
  o.tau1 = 0.1;
  Matrix3 D;
  CHECK(step3d_tangent(m, o, 0.01, 0.002, -0.5, tol, D) == Status::ok);
  CHECK((o.flags & flag_open) != 0 && D.cwiseAbs().maxCoeff() == 0.0);
}

// The explicit path of ij_step / ij_step3d: the same bits as explicit_step,
// the tangent of the path taken against central differences of explicit_step
// where every stencil point took the same path.
void test_explicit(int cases, double tol) {
  Model m;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  int clean[2] = {0, 0}, by_path[2][65] = {{0}};  // by substeps taken (1 .. 64; 0: scalar)
  double worst[2] = {0.0, 0.0};
  for (int c = 0; c < cases; ++c) {
    const bool d3 = c % 2 == 1;
    const double sigma = 0.1 * std::exp(U(rng) * std::log(30.0)), x = 0.95 * m.t * U(rng), ph = 2 * M_PI * U(rng);
    const double mag = std::exp(std::log(1e-5) + U(rng) * std::log(1e3)), a = 2 * M_PI * U(rng), b = M_PI * (U(rng) - 0.5);
    const double q[3] = {mag * std::cos(b) * std::cos(a), d3 ? mag * std::cos(b) * std::sin(a) : 0.0, mag * std::sin(b)};
    const double q2[3] = {mag * std::cos(a), 0.0, mag * std::sin(a)};
    const double *qq = d3 ? q : q2;
    const int nq = d3 ? 3 : 2;
    // stepped state (tau..., sigma) and path for an increment
    auto run = [&](const double *d, Eigen::Matrix3d *D, int &taken, bool &ok) {
      Eigen::Vector3d out;
      if (!d3) {
        State s;
        s.sigma = sigma;
        s.tau = (ph < M_PI ? 1 : -1) * x * sigma;
        State r = s;
        Matrix2 D2 = Matrix2::Zero();
        ok = explicit_step_tangent(m, s, d[0], d[2], tol, D2, &taken) == Status::ok;
        CHECK(explicit_step(m, r, d[0], d[2], tol) == (ok ? Status::ok : explicit_step(m, r, d[0], d[2], tol)));
        CHECK(!ok || std::memcmp(&r, &s, sizeof r) == 0);
        if (D) { D->setZero(); D->block<2, 1>(0, 0) = D2.col(0); D->block<2, 1>(0, 1) = D2.col(1); }
        out << s.tau, s.sigma, 0.0;
      } else {
        State3D s;
        s.sigma = sigma;
        s.tau1 = x * sigma * std::cos(ph);
        s.tau2 = x * sigma * std::sin(ph);
        State3D r = s;
        Matrix3 D3 = Matrix3::Zero();
        ok = explicit_step3d_tangent(m, s, d[0], d[1], d[2], tol, D3, &taken) == Status::ok;
        CHECK(explicit_step3d(m, r, d[0], d[1], d[2], tol) == (ok ? Status::ok : Status::too_many_substeps) || !ok);
        CHECK(!ok || std::memcmp(&r, &s, sizeof r) == 0);
        if (D) *D = D3;
        out << s.tau1, s.tau2, s.sigma;
      }
      return out;
    };
    int taken;
    bool ok;
    Eigen::Matrix3d D;
    run(qq, &D, taken, ok);
    if (!ok) continue;
    ++by_path[d3][taken];
    if (taken == 0) continue;  // the scalar path: test_random_fd and test_3d
    Eigen::Matrix3d F[2];
    bool same = true;
    for (int k = 0; k < 2; ++k)
      for (int j = 0; j < 3; ++j) {
        F[k].col(j).setZero();
        const int col = d3 ? j : (j == 0 ? 0 : 1);
        if (!d3 && j == 1) continue;
        const int qi = d3 ? j : (j == 0 ? 0 : 2);
        const double h = (k == 0 ? 1e-4 : 2e-4) * mag;
        double p[3] = {qq[0], qq[1], qq[2]}, n[3] = {qq[0], qq[1], qq[2]};
        p[qi] += h;
        n[qi] -= h;
        int tp, tn;
        bool op, on;
        const Eigen::Vector3d a1 = run(p, nullptr, tp, op), a2 = run(n, nullptr, tn, on);
        same = same && op && on && tp == taken && tn == taken;
        F[k].col(col) = (a1 - a2) / (2 * h);
      }
    const int rows = d3 ? 3 : 2;
    const Eigen::MatrixXd Fa = F[0].topLeftCorner(rows, nq), Fb = F[1].topLeftCorner(rows, nq),
                          Da = D.topLeftCorner(rows, nq);
    const double big = Fa.cwiseAbs().maxCoeff();
    if (!same || (Fa - Fb).cwiseAbs().maxCoeff() > 1e-6 * big) continue;
    ++clean[d3];
    const double err = (Da - Fa).cwiseAbs().maxCoeff() / big;
    worst[d3] = std::max(worst[d3], err);
    if (err > 1e-4) std::fprintf(stderr, "explicit %s case %d (M = %d): err %.3g\n", d3 ? "3D" : "2D", c, taken, err);
    CHECK(err <= 1e-4);
  }
  for (int d = 0; d < 2; ++d)
    std::printf("explicit path %s, tol %g: substeps 1/2/4/8/16/64/scalar %d/%d/%d/%d/%d/%d/%d, %d clean explicit cases, "
                "max rel error vs FD %.3g\n", d ? "3D" : "2D", tol, by_path[d][1], by_path[d][2], by_path[d][4],
                by_path[d][8], by_path[d][16], by_path[d][64], by_path[d][0], clean[d], worst[d]);
  CHECK(clean[0] >= 5 && clean[1] >= 5);  // at tol 1e-10 most contacts take the integrator
}

}  // namespace

int main(int argc, char **argv) {
  const int cases = argc > 1 ? std::atoi(argv[1]) : 400;
  test_moduli_slopes();
  test_rate_jacobians();
  test_open_and_zero();
  test_event_cases();
  test_random_fd(cases, 1e-4, 1e-2);  // the range
  test_random_fd(cases / 4, 1e-2, 0.5);  // load steps of an implicit host: more events inside
  test_3d(cases / 4);
  test_explicit(cases / 2, 1e-10);
  test_explicit(cases / 2, 1e-8);  // where hosts run: mostly the explicit path
  return CHECK_REPORT();
}
