// The flow of eq. 13 along one increment, mode by mode: the rates per unit p
// in the oriented state z = (tau', w, u) (w = sigma, or s = sigma^(1-n) for
// pure normal increments), with du solved for mixed control. Part of the
// finite-increment integrator (integrator.hpp).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "increment.hpp"
#include "moduli.hpp"
#include "roots.hpp"
#include "runge_kutta.hpp"

namespace infilljoint {

// The integrated point: (tau', w, u, slide); slide (the accumulated sliding
// on the line) moves only with the dilatancy extension.
using Point = Eigen::Vector4d;
using Vector3 = Eigen::Vector3d;  // the 3D tangent's (tau1, tau2, sigma) and (dgamma1, dgamma2, du)

namespace detail {

enum class Mode : unsigned char { contractant, dilatant, line, tc_slide };

// Rates in the oriented frame, per unit p.
struct Flow {
  double dtau = 0, dsigma = 0, ds = 0, du = 0, dslide = 0;
};

// Local quantities of a point z (L: the law there, see Model::law).
struct Local {
  double tau, sigma, x, factor, slide;
  Law L;
};

// The flow of one segment: model, control, orientation o and current mode.
// failed/no_root record a flow that could not be evaluated (non-finite rate,
// no admissible du); evaluations counts the moduli evaluations.
struct ModeFlow {
  const Model &m;
  Control ctl;
  StepOptions opt;
  double o;
  bool normal_only;
  double one_minus_n;
  Mode mode = Mode::contractant;
  bool failed = false, no_root = false;
  long evaluations = 0;
  long evaluation_limit = 0;  // evaluations this flow may reach within the step's work bound (set by Segment::run)
  double du_guess = 0.0;  // last root of the mixed-control condition (warm start)
  bool has_du_guess = false;

  ModeFlow(const Model &model, const Control &c, const StepOptions &options, double orientation)
      : m(model), ctl(c), opt(options), o(orientation), normal_only(!c.mixed && c.dgamma == 0.0),
        one_minus_n(1.0 - model.p.normal_exponent) {}

  double to_w(double sigma) const { return normal_only ? std::pow(sigma, one_minus_n) : sigma; }
  double to_sigma(double w) const {
    if (!(w > 0.0)) return 0.0;
    return normal_only ? std::pow(w, 1.0 / one_minus_n) : w;
  }

  Local local(const Point &z) const {
    Local l;
    l.tau = std::max(z(0), 0.0);
    l.sigma = to_sigma(z(1));
    l.slide = z(3);
    l.L = m.law(l.sigma, l.slide);
    l.x = m.ratio(l.tau, l.sigma, l.L);
    l.factor = m.normal_factor(l.sigma);
    return l;
  }

  // Flow of mode `mode` at (tau', sigma) for direction (dgamma', du).
  Flow flow_for(Mode md, const ModuliPair &P, const Local &l, double dg, double du) const {
    const double x_sigma_factor = l.factor;
    // eq. 13 column by column: col_j (P+ w+_j + P- w-_j), w+- = (d_j +- d_j^2/|d|)/2.
    Flow f;
    f.du = du;
    // Below the line, forward shear dilates plastically at D(x) (the
    // dilatancy extension, docs/theory.md): eq. 13 acts on the elastic part
    // du_e = du + D dgamma' of the normal increment; du stays the total.
    if (md != Mode::line) du += l.L.plastic_dilatancy(l.x) * std::max(dg, 0.0);
    const double n = std::hypot(dg, du);
    if (n == 0.0) return f;
    // (d +- |d| (|d|/n))/2 rather than (d +- d^2/n)/2: exactly 0 on the
    // calibration directions (n = |d| exactly), so that e.g. the line flow
    // under pure forward shear is exactly tangent, not rounding noise.
    const double ag = std::fabs(dg), au = std::fabs(du);
    const double qg = ag * (ag / n), qu = au * (au / n);
    const double wpg = 0.5 * (dg + qg), wmg = 0.5 * (dg - qg);
    const double wpu = 0.5 * (du + qu), wmu = 0.5 * (du - qu);
    // a step back: the reversal extensions (moduli.hpp) change G_gamma^- and N_gamma^-
    const double G_minus = dg < 0.0 ? P.G_back : P.minus(0, 0);
    f.dtau = P.plus(0, 0) * wpg + G_minus * wmg + P.plus(0, 1) * wpu + P.minus(0, 1) * wmu;
    double N_minus = P.minus(1, 0);
    if (dg < 0.0 && m.p.reversal_contraction != 0.0)
      N_minus += reversal_contraction_of(m, md == Mode::contractant ? Zone::contractant : Zone::dilatant);
    const double ds_gamma = P.plus(1, 0) * wpg + N_minus * wmg;
    const double ds_u_reduced = P.plus(1, 1) * wpu + P.minus(1, 1) * wmu;
    f.dsigma = ds_gamma + x_sigma_factor * ds_u_reduced;
    // ds = (1-n) sigma^-n dsigma; only used for pure normal increments.
    f.ds = one_minus_n * m.inv_sigma_ref_n * ds_u_reduced;
    if (md == Mode::line) {
      // on the line: tau' = sigma t(sigma, slide), slide growing with forward shear
      f.dtau = l.L.t_sigma * f.dsigma;
      if (m.extended) {
        f.dslide = std::max(dg, 0.0);
        f.dtau += l.L.t_slide * f.dslide;
      }
    }
    return f;
  }

  // Zone formulas behind each mode, evaluated at the point's ratio (or at the
  // boundary ratio for the sliding modes).
  ModuliPair moduli_of(Mode md, const Local &l) {
    ++evaluations;
    switch (md) {
      case Mode::contractant: return oriented_moduli(m, Zone::contractant, l.x, l.L);
      case Mode::dilatant: return oriented_moduli(m, Zone::dilatant, l.x, l.L);
      case Mode::line: return oriented_moduli(m, Zone::line, l.L.t, l.L);
      default: return oriented_moduli(m, Zone::dilatant, m.tc, l.L);
    }
  }

  // Flow of a mode, with du solved for mixed control. The tc_slide mode is
  // the Filippov combination of the two sides that keeps x = tan(phi_c).
  bool flow(Mode md, const Local &l, Flow &f) {
    const double dg = o * ctl.dgamma;
    if (md == Mode::tc_slide) {
      const ModuliPair Pd = oriented_moduli(m, Zone::dilatant, m.tc, l.L);
      const ModuliPair Pc = oriented_moduli(m, Zone::contractant, m.tc, l.L);
      evaluations += 2;
      auto combine = [&](double du) {
        const Flow fd = flow_for(Mode::dilatant, Pd, l, dg, du);
        const Flow fc = flow_for(Mode::contractant, Pc, l, dg, du);
        const double hd = fd.dtau - m.tc * fd.dsigma, hc = fc.dtau - m.tc * fc.dsigma;
        const double alpha = (hd - hc) != 0.0 ? hd / (hd - hc) : 0.5;
        Flow r;
        r.du = du;
        r.dsigma = alpha * fc.dsigma + (1 - alpha) * fd.dsigma;
        r.ds = alpha * fc.ds + (1 - alpha) * fd.ds;
        r.dtau = m.tc * r.dsigma;
        return r;
      };
      return solve(combine, f);
    }
    const ModuliPair P = moduli_of(md, l);
    auto single = [&](double du) { return flow_for(md, P, l, dg, du); };
    return solve(single, f);
  }

  // Straight control: evaluate. Mixed control: find du with a safeguarded
  // bracketing root find (the condition is not linear in du).
  template <class F>
  bool solve(F &&flow_of_du, Flow &out) {
    if (!ctl.mixed) {
      out = flow_of_du(ctl.du);
      return true;
    }
    const double dg = o * ctl.dgamma;
    auto phi = [&](double du) {
      const Flow f = flow_of_du(du);
      return ctl.a * o * f.dtau + ctl.b * f.dsigma + ctl.c * ctl.dgamma + ctl.e * du;
    };
    // Warm start (bench: a CNL path costs ~8x fewer evaluations): secant
    // iterations from the previous root of this segment, whose du varies
    // slowly along the increment; kept only when converged to rounding.
    // Otherwise (first solve, no convergence) the bracketing search below.
    if (has_du_guess) {
      double x0 = du_guess, f0s = phi(x0);
      double x1 = x0 + 1e-7 * (std::fabs(x0) + 1e-3 * std::fabs(dg)), f1s = phi(x1);
      for (int it = 0; it < 12 && std::isfinite(f0s) && std::isfinite(f1s); ++it) {
        if (f1s == 0.0) { du_guess = x1; out = flow_of_du(x1); return true; }
        if (f1s == f0s) break;
        const double x2 = x1 - f1s * (x1 - x0) / (f1s - f0s);
        if (!std::isfinite(x2)) break;
        if (std::fabs(x2 - x1) <= 1e-15 * std::fabs(x2) + 1e-300) {
          du_guess = x2;
          out = flow_of_du(x2);
          return true;
        }
        x0 = x1; f0s = f1s; x1 = x2; f1s = phi(x2);
      }
    }
    const double f0 = phi(0.0);
    if (f0 == 0.0) { du_guess = 0.0; has_du_guess = true; out = flow_of_du(0.0); return true; }
    // Expand symmetrically from du = 0 to the nearest sign change; before
    // it every probe had the sign of phi(0), so [previous, r] brackets.
    const double scale = std::fabs(dg) > 0 ? std::fabs(dg) : m.length_scale;
    Bracket b{0.0, f0, 0.0, 0.0};
    double prev[2] = {0.0, 0.0}, fprev[2] = {f0, f0};
    bool found = false;
    for (int k = -30; k < 60 && !found; ++k) {
      const double r = scale * std::ldexp(1.0, k);
      for (int side = 0; side < 2 && !found; ++side) {
        const double du = side == 0 ? r : -r;
        const double fr = phi(du);
        if (!std::isfinite(fr)) { no_root = true; return false; }
        if (fr == 0.0 || (fr > 0) != (f0 > 0)) {
          b = {prev[side], fprev[side], du, fr};
          found = true;
        }
        prev[side] = du; fprev[side] = fr;
      }
    }
    if (!found) { no_root = true; return false; }
    if (b.fhi != 0.0) {
      const bool hi_positive = b.fhi > 0;
      IllinoisOptions io;
      io.x_tol_rel = 1e-15;
      illinois(b, phi, [&](double v) { return (v > 0) == hi_positive; }, [](double v) { return v == 0.0; }, io);
    }
    du_guess = std::fabs(b.fhi) <= std::fabs(b.flo) ? b.hi : b.lo;
    has_du_guess = true;
    out = flow_of_du(du_guess);
    return true;
  }

  bool rate(const Point &z, Point &dz) {
    const Local l = local(z);
    Flow f;
    if (!flow(mode, l, f)) { failed = true; return false; }
    dz << f.dtau, normal_only ? f.ds : f.dsigma, f.du, f.dslide;
    return dz.allFinite();
  }

  // One step of pair Tableau of the current mode's flow (rk_step).
  template <class Tableau>
  bool step(const Point &z0, Point (&k)[Tableau::stages], double h, Point &z1, Point &err) {
    return rk_step<Tableau>([this](const Point &zi, Point &ki) { return rate(zi, ki); }, z0, k, h, z1, err);
  }

  // dtau' - k dsigma of a mode's flow at z: > 0 moves toward larger x.
  double h_of(Mode md, const Local &l, double boundary) {
    Flow f;
    if (!flow(md, l, f)) { failed = true; return 0.0; }
    return f.dtau - boundary * f.dsigma;
  }
};

}  // namespace detail
}  // namespace infilljoint
