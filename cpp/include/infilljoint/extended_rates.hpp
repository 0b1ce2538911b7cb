// The rates of the extended relation along one increment with their exact
// derivatives, for the consistent tangent (tangent.hpp) of a model with the
// optional extensions on (docs/theory.md, "Extensions"; docs/implicit.md).
//
// With the extensions the flow depends on the point through the law
// L(sigma, slide) (Model::extended_law) and carries the accumulated sliding
// as a third integrated component: y = (tau', w, slide) of the oriented
// frame. The formulas of Model::extended_law, oriented_moduli and
// ModeFlow::flow_for / flow / h_of (moduli.hpp, flow.hpp, events.hpp) are
// evaluated here in forward-mode dual numbers over (tau', w, slide, dgamma,
// du), operation for operation, so that the values are the integrator's
// (tests/cpp/test_tangent_extended.cpp checks them bit for bit) and the
// partials their exact derivatives.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "events.hpp"
#include "flow.hpp"

namespace infilljoint {
namespace detail {

// A value with its partials in the five inputs of one rate evaluation.
struct Dual {
  using Grad = Eigen::Matrix<double, 5, 1>;
  double v = 0.0;
  Grad d = Grad::Zero();
  Dual() = default;
  Dual(double value) : v(value) {}  // NOLINT: constants mix with duals in the formulas
  static Dual variable(double value, int slot) { Dual r(value); r.d(slot) = 1.0; return r; }
};
enum DualSlot { dual_tau = 0, dual_w = 1, dual_slide = 2, dual_dgamma = 3, dual_du = 4 };

inline Dual operator-(const Dual &a) { Dual r(-a.v); r.d = -a.d; return r; }
inline Dual operator+(const Dual &a, const Dual &b) { Dual r(a.v + b.v); r.d = a.d + b.d; return r; }
inline Dual operator-(const Dual &a, const Dual &b) { Dual r(a.v - b.v); r.d = a.d - b.d; return r; }
inline Dual operator*(const Dual &a, const Dual &b) { Dual r(a.v * b.v); r.d = b.v * a.d + a.v * b.d; return r; }
inline Dual operator/(const Dual &a, const Dual &b) {
  Dual r(a.v / b.v);
  r.d = (a.d - r.v * b.d) / b.v;
  return r;
}
inline Dual operator+(const Dual &a, double b) { Dual r(a.v + b); r.d = a.d; return r; }
inline Dual operator+(double a, const Dual &b) { Dual r(a + b.v); r.d = b.d; return r; }
inline Dual operator-(const Dual &a, double b) { Dual r(a.v - b); r.d = a.d; return r; }
inline Dual operator-(double a, const Dual &b) { Dual r(a - b.v); r.d = -b.d; return r; }
inline Dual operator*(const Dual &a, double b) { Dual r(a.v * b); r.d = b * a.d; return r; }
inline Dual operator*(double a, const Dual &b) { Dual r(a * b.v); r.d = a * b.d; return r; }
inline Dual operator/(const Dual &a, double b) { Dual r(a.v / b); r.d = a.d / b; return r; }
inline Dual operator/(double a, const Dual &b) { Dual r(a / b.v); r.d = (-r.v / b.v) * b.d; return r; }
inline Dual exp(const Dual &a) { Dual r(std::exp(a.v)); r.d = r.v * a.d; return r; }
inline Dual log10(const Dual &a) { Dual r(std::log10(a.v)); r.d = a.d / (a.v * std::log(10.0)); return r; }
inline Dual tan(const Dual &a) { Dual r(std::tan(a.v)); r.d = (1.0 + r.v * r.v) * a.d; return r; }
inline Dual pow(const Dual &a, double c) {
  Dual r(std::pow(a.v, c));
  r.d = a.v != 0.0 ? ((c * r.v / a.v) * a.d).eval() : Dual::Grad::Zero();
  return r;
}
inline Dual fabs(const Dual &a) { return a.v < 0.0 ? -a : a; }
inline Dual hypot(const Dual &a, const Dual &b) {
  Dual r(std::hypot(a.v, b.v));
  if (r.v > 0.0) r.d = (a.v / r.v) * a.d + (b.v / r.v) * b.d;
  return r;
}
// std::max(a, 0.0) (its value: a itself at a = +-0). At a = 0 the slope of
// a < 0: a pure normal increment (dgamma' = 0) follows the branch of
// dgamma' < 0 (the forward-shear terms and the rule that forward shear stays
// on the line act only for dgamma' > 0), so D is that side's derivative.
inline Dual max0(const Dual &a) {
  Dual r(a.v < 0.0 ? 0.0 : a.v);
  if (a.v > 0.0) r.d = a.d;
  return r;
}

// The law of Model::extended_law at (sigma, slide), in duals.
struct DualLaw {
  Dual t, G0, Gf, N_line, t_sigma, t_slide, t_cs;
  double D_slope = 0.0;
  Dual plastic_dilatancy(const Dual &x) const { return D_slope > 0.0 && x.v > t_cs.v ? D_slope * (x - t_cs) : Dual(0.0); }
};

inline Dual dual_normal_factor(const Model &m, const Dual &sigma) {
  return sigma.v > 0.0 ? pow(sigma, m.p.normal_exponent) * m.inv_sigma_ref_n : Dual(0.0);
}

inline DualLaw dual_law(const Model &m, const Dual &sigma, const Dual &slide) {
  const Parameters &p = m.p;
  const Dual s = sigma.v >= 0.0 ? sigma : Dual(0.0);
  const Dual y = s / p.sigma_ref;
  const bool capped = y.v >= phi_sigma_cap;
  const Dual phi = (p.phi_deg - p.dphi_deg * log10(1.0 + (capped ? Dual(phi_sigma_cap) : y))) * pi / 180.0;
  const Dual tphi = tan(phi);
  const Dual dtphi = capped ? Dual(0.0) : -(1.0 + tphi * tphi) * p.dphi_deg * pi / 180.0 /
                                              (std::log(10.0) * (p.sigma_ref + s));
  const Dual d = p.line_dilatancy > 0.0 ? p.line_dilatancy * exp(-slide / p.dilatancy_slide) : Dual(0.0);
  DualLaw L;
  L.t = tphi + p.stress_dilatancy * d;
  const Dual yg = y.v >= 1e-3 ? y : Dual(1e-3);
  L.G0 = p.G_gamma0_exponent != 0.0 ? p.G_gamma0 * pow(yg, p.G_gamma0_exponent) : Dual(p.G_gamma0);
  L.Gf = p.G_gammaf_exponent != 0.0 ? p.G_gammaf * pow(yg, p.G_gammaf_exponent) : Dual(p.G_gammaf);
  L.N_line = d * p.normal_unload_ratio * p.N_uf * dual_normal_factor(m, s);
  L.t_sigma = L.t + s * dtphi;
  L.t_slide = -s * p.stress_dilatancy * d / p.dilatancy_slide;
  L.t_cs = tphi;
  L.D_slope = p.dilatancy_below_line > 0.0 ? p.dilatancy_below_line / p.stress_dilatancy : 0.0;
  return L;
}

// oriented_moduli(m, z, x, L) in duals: [[G_gamma, G_u], [N_gamma, N_u]] of P+ and P-.
struct DualModuli {
  Dual plus[2][2], minus[2][2];
};
inline DualModuli dual_moduli(const Model &m, Zone z, const Dual &x, const DualLaw &L) {
  const Parameters &p = m.p;
  const Dual f = (1.0 - exp(-x / L.t)) * m.inv_f_norm;
  const double b = p.stiffness_decay_base;
  const Dual Nu = (b * p.N_u0 - p.N_uf) / (b - 1.0) - (p.N_u0 - p.N_uf) / (b - 1.0) * exp(m.log_base * x / L.t);
  Dual G_gamma_plus, N_gamma_plus, N_gamma_minus;
  switch (z) {
    case Zone::contractant:
      G_gamma_plus = L.G0 - (L.G0 - L.Gf) * f;
      N_gamma_plus = N_gamma_minus = Dual(-p.N_gamma0);
      break;
    case Zone::dilatant:
      G_gamma_plus = L.G0 - (L.G0 - L.Gf) * f;
      N_gamma_plus = Dual(p.N_gamma_dil);
      N_gamma_minus = Dual(p.dilatancy_unload_ratio * p.N_gamma_dil);
      break;
    default:
      G_gamma_plus = m.extended ? L.t_sigma * L.N_line + L.t_slide : Dual(0.0);
      N_gamma_plus = L.N_line;
      N_gamma_minus = Dual(p.dilatancy_unload_ratio * p.N_gamma_dil);
      break;
  }
  DualModuli P;
  P.plus[0][0] = G_gamma_plus; P.plus[0][1] = p.G_u_max_plus * f; P.plus[1][0] = N_gamma_plus; P.plus[1][1] = Nu;
  P.minus[0][0] = L.G0; P.minus[0][1] = p.G_u_max_minus * f; P.minus[1][0] = N_gamma_minus;
  P.minus[1][1] = p.normal_unload_ratio * Nu;
  return P;
}

// Flow (dtau', dsigma, ds, dslide) of ModeFlow::flow_for, in duals.
struct DualFlow {
  Dual dtau, dsigma, ds, dslide;
};

// The extended relation's rates in one segment (frame o, w = s iff normal_only)
// for the straight increment (dgamma, du), with the interface of ModeRates
// (tangent.hpp) that Sensitivity uses, three rows (tau', w, slide).
class ExtendedRates {
 public:
  static constexpr int rows = 3;
  using Vec = Eigen::Matrix<double, 3, 1>;
  struct Rate {
    Vec v;                            // (dtau'/dp, dw/dp, dslide/dp)
    Eigen::Matrix3d dz;               // d/d(tau', w, slide)
    Eigen::Matrix<double, 3, 2> dd;   // d/d(dgamma, du) (physical dgamma)
  };
  ExtendedRates(const Model &m, double dgamma, double du) : m_(m), dgamma_(dgamma), du_(du), n_(m.p.normal_exponent) {}
  void frame(double o, bool normal_only) { o_ = o; normal_only_ = normal_only; }
  double o() const { return o_; }
  double dgamma() const { return dgamma_; }
  bool normal_only() const { return normal_only_; }

  double to_sigma(double w) const {
    if (!(w > 0.0)) return 0.0;
    return normal_only_ ? std::pow(w, 1.0 / (1.0 - n_)) : w;
  }
  double sigma_per_w(double sigma) const {
    if (!normal_only_) return 1.0;
    return sigma > 0.0 ? std::pow(sigma, n_) / (1.0 - n_) : 0.0;
  }

  Rate rate(Mode mode, const Vec &y) const {
    const Point_ l = local(y);
    const DualFlow f = flow(mode, l);
    Rate r;
    const Dual dw = normal_only_ ? f.ds : f.dsigma;
    const Dual *c[3] = {&f.dtau, &dw, &f.dslide};
    for (int i = 0; i < 3; ++i) {
      r.v(i) = c[i]->v;
      r.dz.row(i) = c[i]->d.head<3>().transpose();
      r.dd.row(i) = c[i]->d.tail<2>().transpose();
    }
    return r;
  }

  // Gradient of the event function `which` (ModeEvents::value) at z in z and in (dgamma, du).
  void event_gradient(int which, const Vec &z, Vec &gz, Vector2 &gd) const {
    const Point_ l = local(z);
    const Dual sigma_pos = l.sigma;  // to_sigma is >= 0
    Dual g;
    switch (which) {
      case ev_up_tc: g = m_.tc * sigma_pos - l.tau_raw; break;
      case ev_down_tc: g = l.tau_raw - m_.tc * sigma_pos; break;
      case ev_line: g = l.L.t * sigma_pos - l.tau_raw; break;
      case ev_flip: g = l.tau_raw; break;
      case ev_apex: g = l.w; break;
      case ev_cs: g = l.tau_raw - l.L.t_cs * l.sigma; break;  // the side's sign cancels in the event's shift
      case ev_leave_line: {
        // ModeEvents::stays_on_line: the larger of h_line and h_in crosses 0
        // (with line dilatancy under forward shear it never fires).
        const DualModuli P = dual_moduli(m_, Zone::line, l.L.t, l.L);
        const DualFlow raw = flow_for(Mode::dilatant, P, l);
        Dual h_line = raw.dtau - l.L.t_sigma * raw.dsigma;
        if (m_.extended) h_line = h_line - l.L.t_slide * max0(l.dg);
        const Dual h_in = h_of(Mode::dilatant, l, l.L.t_sigma);
        g = h_line.v >= h_in.v ? h_line : h_in;
        break;
      }
      case ev_slide_to_c: g = h_of(Mode::contractant, l, Dual(m_.tc)); break;
      case ev_slide_to_d: g = -h_of(Mode::dilatant, l, Dual(m_.tc)); break;
      default: break;
    }
    gz = g.d.head<3>();
    gd = g.d.tail<2>();
  }

  // Projection onto the boundary of a sliding mode (line: tau' = sigma t(sigma,
  // slide); else tau' = tan(phi_c) sigma) at z: its tau' and the tau' row of S.
  template <class M>
  double project(bool line, const Vec &z, M &S) const {
    const double sigma = to_sigma(z(1)), spw = sigma_per_w(sigma);
    if (!line) {
      S.row(0) = m_.tc * spw * S.row(1);
      return m_.tc * sigma;
    }
    const Law L = m_.law(sigma, z(2));
    S.row(0) = L.t_sigma * spw * S.row(1) + L.t_slide * S.row(2);
    return L.t * sigma;
  }

 private:
  struct Point_ {
    Dual tau_raw, w, tau, sigma, x, factor, dg, du;
    DualLaw L;
  };
  const Model &m_;
  double dgamma_, du_, n_;
  double o_ = 1.0;
  bool normal_only_ = false;

  // ModeFlow::local at y, with the increment as variables.
  Point_ local(const Vec &y) const {
    Point_ l;
    l.tau_raw = Dual::variable(y(0), dual_tau);
    l.w = Dual::variable(y(1), dual_w);
    const Dual slide = Dual::variable(y(2), dual_slide);
    l.dg = o_ * Dual::variable(dgamma_, dual_dgamma);
    l.du = Dual::variable(du_, dual_du);
    l.tau = l.tau_raw.v > 0.0 ? l.tau_raw : Dual(0.0);
    l.sigma = !(l.w.v > 0.0) ? Dual(0.0) : (normal_only_ ? pow(l.w, 1.0 / (1.0 - n_)) : l.w);
    l.L = dual_law(m_, l.sigma, slide);
    // Model::ratio: clamp(tau'/sigma, 0, t), 0 at sigma = 0
    if (!(l.sigma.v > 0.0)) l.x = Dual(0.0);
    else {
      const Dual r = l.tau / l.sigma;
      l.x = r.v < 0.0 ? Dual(0.0) : (l.L.t.v < r.v ? l.L.t : r);
    }
    l.factor = dual_normal_factor(m_, l.sigma);
    return l;
  }

  DualFlow flow_for(Mode md, const DualModuli &P, const Point_ &l) const {
    DualFlow f;
    const Dual &dg = l.dg;
    Dual du = l.du;
    if (md != Mode::line) du = du + l.L.plastic_dilatancy(l.x) * max0(dg);
    const Dual n = hypot(dg, du);
    if (n.v == 0.0) return f;
    const Dual ag = fabs(dg), au = fabs(du);
    const Dual qg = ag * (ag / n), qu = au * (au / n);
    const Dual wpg = 0.5 * (dg + qg), wmg = 0.5 * (dg - qg);
    const Dual wpu = 0.5 * (du + qu), wmu = 0.5 * (du - qu);
    f.dtau = P.plus[0][0] * wpg + P.minus[0][0] * wmg + P.plus[0][1] * wpu + P.minus[0][1] * wmu;
    const Dual ds_gamma = P.plus[1][0] * wpg + P.minus[1][0] * wmg;
    const Dual ds_u_reduced = P.plus[1][1] * wpu + P.minus[1][1] * wmu;
    f.dsigma = ds_gamma + l.factor * ds_u_reduced;
    // ds = (1-n) sigma^-n dsigma: ModeFlow's (1-n) sigma_ref^-n ds_u_reduced
    // (its value: ds_gamma = 0 at dgamma = 0) plus the N_gamma part, whose
    // derivative in dgamma does not vanish there.
    const double c = 1.0 - n_;
    const Dual sn = l.sigma.v > 0.0 ? pow(l.sigma, -n_) : Dual(0.0);
    f.ds = c * m_.inv_sigma_ref_n * ds_u_reduced + c * sn * ds_gamma;
    if (md == Mode::line) {
      f.dtau = l.L.t_sigma * f.dsigma;
      if (m_.extended) {
        f.dslide = max0(dg);
        f.dtau = f.dtau + l.L.t_slide * f.dslide;
      }
    }
    return f;
  }

  // ModeFlow::flow (straight control).
  DualFlow flow(Mode md, const Point_ &l) const {
    if (md == Mode::tc_slide) {
      const DualModuli Pd = dual_moduli(m_, Zone::dilatant, Dual(m_.tc), l.L);
      const DualModuli Pc = dual_moduli(m_, Zone::contractant, Dual(m_.tc), l.L);
      const DualFlow fd = flow_for(Mode::dilatant, Pd, l), fc = flow_for(Mode::contractant, Pc, l);
      const Dual hd = fd.dtau - m_.tc * fd.dsigma, hc = fc.dtau - m_.tc * fc.dsigma;
      const Dual alpha = (hd.v - hc.v) != 0.0 ? hd / (hd - hc) : Dual(0.5);
      DualFlow r;
      r.dsigma = alpha * fc.dsigma + (1 - alpha) * fd.dsigma;
      r.ds = alpha * fc.ds + (1 - alpha) * fd.ds;
      r.dtau = m_.tc * r.dsigma;
      return r;
    }
    const Zone z = md == Mode::contractant ? Zone::contractant : (md == Mode::dilatant ? Zone::dilatant : Zone::line);
    return flow_for(md, dual_moduli(m_, z, md == Mode::line ? l.L.t : l.x, l.L), l);
  }

  Dual h_of(Mode md, const Point_ &l, const Dual &boundary) const {
    const DualFlow f = flow(md, l);
    return f.dtau - boundary * f.dsigma;
  }
};

}  // namespace detail
}  // namespace infilljoint
