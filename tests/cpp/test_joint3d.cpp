// The 3D step (joint3d.hpp, and explicit_step3d, what ij_step3d takes) on a
// curved shear path against an independent converged reference: the 3D
// rate of joint3d.hpp (d tau = e dT + G_gamma0 (dgamma - (dgamma . e) e),
// dT and dsigma from eq. 13 along e) integrated unsplit by classical RK4 in
// fixed steps, the zone held within a step and the one switch of this path
// (x = tan phi_c, contractant to dilatant) located by bisection (a fixed
// step across the jump of N_gamma was off by ~1e-7). The rate's kink where
// dgamma . e changes sign is continuous and needs no location.
//
// Path: the bench's 3D work-precision circle (bench/host/bench_host.cpp):
// constant normal displacement from sigma = 5 MPa, tau = 0, a circle of
// radius 0.5 mm through the origin in 400 chords. The step once missed its
// tolerance here by 300-1700x at tol 1e-8..1e-10 (accepting the step
// doubling's finer solution, and a sign change of dgamma . e unseen early
// in a substep).
#include <algorithm>
#include <cstdio>
#include <vector>

#include "check.hpp"
#include "infilljoint/explicit.hpp"
#include "infilljoint/joint3d.hpp"

using namespace infilljoint;

namespace {

struct Y {
  double t1, t2, s;
};

// The 3D rate per unit of the increment (a1, a2, du = 0) in zone z.
Y rate(const Model &m, const Y &y, double a1, double a2, Zone z) {
  const double T = std::hypot(y.t1, y.t2), A = std::hypot(a1, a2);
  const double e1 = T > 0.0 ? y.t1 / T : a1 / A, e2 = T > 0.0 ? y.t2 / T : a2 / A;
  const double g = a1 * e1 + a2 * e2;
  ModuliPair P = oriented_moduli(m, z, T / y.s);
  P.plus(1, 1) *= m.normal_factor(y.s);
  P.minus(1, 1) *= m.normal_factor(y.s);
  const Vector2 r = eq13(P, g, 0.0);
  return {e1 * r(0) + m.p.G_gamma0 * (a1 - g * e1), e2 * r(0) + m.p.G_gamma0 * (a2 - g * e2), r(1)};
}

Y rk4(const Model &m, const Y &y, double a1, double a2, double h, Zone z) {
  auto at = [&](const Y &k, double c) { return Y{y.t1 + c * k.t1, y.t2 + c * k.t2, y.s + c * k.s}; };
  const Y k1 = rate(m, y, a1, a2, z), k2 = rate(m, at(k1, 0.5 * h), a1, a2, z);
  const Y k3 = rate(m, at(k2, 0.5 * h), a1, a2, z), k4 = rate(m, at(k3, h), a1, a2, z);
  return {y.t1 + h / 6 * (k1.t1 + 2 * k2.t1 + 2 * k3.t1 + k4.t1),
          y.t2 + h / 6 * (k1.t2 + 2 * k2.t2 + 2 * k3.t2 + k4.t2), y.s + h / 6 * (k1.s + 2 * k2.s + 2 * k3.s + k4.s)};
}

double ratio(const Y &y) { return std::hypot(y.t1, y.t2) / y.s; }

// One increment in n RK4 steps; false if the path meets an event other than
// the one located (the line, a switch back).
bool reference_increment(const Model &m, Y &y, Zone &z, double a1, double a2, int n) {
  const double h = 1.0 / n;
  bool ok = true;
  for (int i = 0; i < n; ++i) {
    Y y1 = rk4(m, y, a1, a2, h, z);
    ok = ok && ratio(y1) < m.t;
    if (z == Zone::contractant && ratio(y1) >= m.tc) {
      double lo = 0.0, hi = 1.0;  // fraction of the step where x = tan phi_c
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        (ratio(rk4(m, y, a1, a2, mid * h, z)) < m.tc ? lo : hi) = mid;
      }
      y = rk4(m, y, a1, a2, hi * h, z);
      z = Zone::dilatant;
      y1 = rk4(m, y, a1, a2, (1.0 - hi) * h, z);
    }
    ok = ok && (z == Zone::contractant || ratio(y1) >= m.tc);
    y = y1;
  }
  return ok;
}

struct Chords {
  std::vector<double> d1, d2;
};
Chords circle(int N) {
  Chords c;
  double x0 = 0.0, y0 = 0.0;
  for (int k = 1; k <= N; ++k) {
    const double th = 2.0 * pi * k / N, x = 0.5 * (1.0 - std::cos(th)), y = 0.5 * std::sin(th);
    c.d1.push_back(x - x0);
    c.d2.push_back(y - y0);
    x0 = x;
    y0 = y;
  }
  return c;
}

std::vector<Y> reference(const Model &m, const Chords &c, int n) {
  Y y{0.0, 0.0, 5.0};
  Zone z = Zone::contractant;
  std::vector<Y> out;
  for (std::size_t k = 0; k < c.d1.size(); ++k) {
    CHECK(reference_increment(m, y, z, c.d1[k], c.d2[k], n));
    out.push_back(y);
  }
  return out;
}

// The bench's error: max over the increments of the mixed norm.
double error(const Model &m, const std::vector<Y> &a, const std::vector<Y> &r) {
  double e = 0.0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    const double Tr = std::hypot(r[k].t1, r[k].t2);
    e = std::max({e, std::hypot(a[k].t1 - r[k].t1, a[k].t2 - r[k].t2) / (m.stress_scale + Tr),
                  std::fabs(a[k].s - r[k].s) / (m.stress_scale + r[k].s)});
  }
  return e;
}

template <class Step>
std::vector<Y> follow(const Chords &c, Step step) {
  State3D s;
  s.sigma = 5.0;
  std::vector<Y> out;
  for (std::size_t k = 0; k < c.d1.size(); ++k) {
    CHECK(step(s, c.d1[k], c.d2[k]) == Status::ok);
    out.push_back({s.tau1, s.tau2, s.sigma});
  }
  return out;
}

// A rotating increment (tau reversed, |dgamma| 0.056 mm) that brings tau
// onto the line, where it slides: the step converges with its tolerance to
// the same state as the increment cut into many steps. The line test once
// saw a state brought onto the line (tau1, tau2 scaled to t sigma) just
// inside by the rounding of its norm and hardened it inward: results 0.7 %
// apart at tol 1e-8 and 1e-12, none near the cut increment's.
void reaching_the_line(const Model &m) {
  State3D s0;
  s0.tau1 = 0.040822652867049718; s0.tau2 = -0.14544255978235673; s0.sigma = 0.32043093300611325;
  s0.u = -0.011507193825545905;
  const double d1 = -0.037159914140687755, d2 = 0.041373286660590605, dn = 0.0021539625974998523;
  auto cut = [&](int n) {
    State3D s = s0;
    for (int i = 0; i < n; ++i) CHECK(step3d(m, s, d1 / n, d2 / n, dn / n, 1e-12) == Status::ok);
    return s;
  };
  const State3D r = cut(1000), r2 = cut(4000);
  auto err = [&](const State3D &a, const State3D &b) {
    return std::max(std::hypot(a.tau1 - b.tau1, a.tau2 - b.tau2) / (m.stress_scale + std::hypot(b.tau1, b.tau2)),
                    std::fabs(a.sigma - b.sigma) / (m.stress_scale + b.sigma));
  };
  const double unc = err(r, r2);
  CHECK(unc <= 1e-11);
  CHECK((r.flags & flag_sliding) != 0);
  for (double tol : {1e-8, 1e-10}) {
    State3D a = s0, b = s0;
    StepStats work;
    CHECK(step3d(m, a, d1, d2, dn, tol, &work) == Status::ok);
    // the host path (the host work bound): at tol 1e-8 within it (8,595
    // evaluations); at 1e-10 the increment takes 36,658, past the bound's
    // forced part: done and flagged, its error that of the forced pieces
    // (2.6e-4 here), the state sliding on the line
    const Status host = explicit_step3d(m, b, d1, d2, dn, tol);
    std::printf("onto the line, tol %g: error / tol %.3f (step3d, %ld evaluations), %.3f (explicit_step3d, status %d)\n",
                tol, err(a, r) / tol, work.evaluations, err(b, r) / tol, static_cast<int>(host));
    CHECK(err(a, r) <= 10.0 * tol + unc && (a.flags & flag_sliding));
    CHECK((b.flags & flag_sliding) != 0);
    if (work.evaluations < host_step_evaluations - host_step_evaluations / 10) {
      CHECK(host == Status::ok);
      CHECK(err(b, r) <= 10.0 * tol + unc);
    } else {
      CHECK(host == Status::tolerance_not_met);
      CHECK(err(b, r) <= 5e-4);
    }
  }
  // the tol 1e-8 case is the one the bound must keep
  State3D a = s0;
  StepStats work;
  CHECK(step3d(m, a, d1, d2, dn, 1e-8, &work) == Status::ok);
  CHECK(work.evaluations < host_step_evaluations - host_step_evaluations / 10);
}

}  // namespace

int main() {
  const Model m;
  const Chords c = circle(400);
  const std::vector<Y> ref = reference(m, c, 2000), ref2 = reference(m, c, 4000);
  const double unc = error(m, ref, ref2);
  std::printf("reference: RK4 2000 vs 4000 steps per chord: %.2e\n", unc);
  CHECK(unc <= 1e-11);  // the reference is converged well below the tolerances tested
  CHECK(ratio(ref.back()) > m.tc && ratio(ref.front()) < m.tc);  // the path crosses the switch
  for (double tol : {1e-8, 1e-9, 1e-10}) {
    const double e = error(m, follow(c, [&](State3D &s, double a, double b) { return step3d(m, s, a, b, 0.0, tol); }), ref2);
    const double ex = error(
        m, follow(c, [&](State3D &s, double a, double b) { return explicit_step3d(m, s, a, b, 0.0, tol); }), ref2);
    std::printf("tol %g: error / tol %.3f (step3d), %.3f (explicit_step3d)\n", tol, e / tol, ex / tol);
    // the limit of the bench's work-precision panels (2D and 3D)
    CHECK(e <= 10.0 * tol + unc);
    CHECK(ex <= 10.0 * tol + unc);
  }
  reaching_the_line(m);
  return CHECK_REPORT();
}
