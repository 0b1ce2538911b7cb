// The rates of the extended relation along one increment with their exact
// derivatives, for the consistent tangent (tangent.hpp) of a model with the
// optional extensions on (docs/theory.md, "Extensions"; docs/implicit.md).
//
// With the extensions the flow depends on the point through the law
// L(sigma, slide) (Model::extended_law) and carries the accumulated sliding
// as a third integrated component: y = (tau', w, slide) of the oriented
// frame. Model::extended_law and oriented_moduli_of (moduli.hpp) are
// templates on their scalar type, evaluated here in forward-mode dual
// numbers (dual.hpp) over (tau', w, slide, dgamma, du); ModeFlow::flow_for /
// flow / h_of (flow.hpp, events.hpp) are restated below operation for
// operation, so that the values are the integrator's
// (tests/cpp/test_tangent_extended.cpp checks them bit for bit) and the
// partials their exact derivatives.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "dual.hpp"
#include "events.hpp"
#include "flow.hpp"

namespace infilljoint {
namespace detail {

// The law and the moduli of the extended relation in dual numbers: the
// templates of moduli.hpp, instantiated for Dual.
using DualLaw = LawOf<Dual>;
using DualModuli = ModuliOf<Dual>;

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
        const DualModuli P = oriented_moduli_of(m_, Zone::line, l.L.t, l.L);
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
    l.L = m_.extended_law(l.sigma, slide);
    // Model::ratio: clamp(tau'/sigma, 0, t), 0 at sigma = 0
    if (!(l.sigma.v > 0.0)) l.x = Dual(0.0);
    else {
      const Dual r = l.tau / l.sigma;
      l.x = r.v < 0.0 ? Dual(0.0) : (l.L.t.v < r.v ? l.L.t : r);
    }
    l.factor = m_.normal_factor(l.sigma);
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
    // ModeFlow::flow_for: a step back, the reversal extensions; at dgamma' = 0 (value unchanged:
    // wmg = 0) their derivative is the backward side's, as max0's is
    const Dual &G_minus = dg.v <= 0.0 ? P.G_back : P.minus[0][0];
    f.dtau = P.plus[0][0] * wpg + G_minus * wmg + P.plus[0][1] * wpu + P.minus[0][1] * wmu;
    Dual N_minus = P.minus[1][0];
    if (dg.v <= 0.0 && m_.p.reversal_contraction != 0.0)
      N_minus = N_minus + reversal_contraction_of(m_, md == Mode::contractant ? Zone::contractant : Zone::dilatant);
    const Dual ds_gamma = P.plus[1][0] * wpg + N_minus * wmg;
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
      const DualModuli Pd = oriented_moduli_of(m_, Zone::dilatant, Dual(m_.tc), l.L);
      const DualModuli Pc = oriented_moduli_of(m_, Zone::contractant, Dual(m_.tc), l.L);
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
    return flow_for(md, oriented_moduli_of(m_, z, md == Mode::line ? l.L.t : l.x, l.L), l);
  }

  Dual h_of(Mode md, const Point_ &l, const Dual &boundary) const {
    const DualFlow f = flow(md, l);
    return f.dtau - boundary * f.dsigma;
  }
};

}  // namespace detail
}  // namespace infilljoint
