// The consistent (algorithmic) tangent of a finite increment:
// D = d(tau, sigma)/d(dgamma, du) of the increment map as the integrator
// computes it (docs/implicit.md).
//
// Forward sensitivities are carried through exactly the steps the integrator
// took (StepObserver, increment.hpp): every Runge-Kutta stage with the
// accepted step sizes held fixed, every located event (its position moves with
// the increment: d(theta h) = -(grad g . dz/dq) / (grad g . dz/dh), and the
// last step of the increment absorbs the shift so that it still ends at p = 1),
// every projection (Mohr-Coulomb line, x = tan(phi_c), tau' = 0, the apex).
// Pure normal increments are integrated in s = sigma^(1-n); their
// sensitivities are carried in s and mapped back with dsigma/ds. With the
// extensions on, the accumulated sliding is a third row and the rates come
// from extended_rates.hpp (the projection follows the curved line).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "extended_rates.hpp"
#include "integrator.hpp"

namespace infilljoint {

// dP+/dx and dP-/dx of oriented_moduli(m, z, x): the derivatives of eqs. 22-24
// (f'(x) = e^(-x/t) / (t (1 - e^-1)), N'(x) = -(N_u0 - N_uf)/(b-1) ln(b)/t b^(x/t)),
// N_u entries reduced as in oriented_moduli.
inline ModuliPair oriented_moduli_dx(const Model &m, Zone z, double x) noexcept {
  const Parameters &p = m.p;
  const double df = std::exp(-x / m.t) / m.t * m.inv_f_norm;
  const double dN = -m.eq24.N_b * (m.log_base / m.t) * std::exp(m.log_base * x / m.t);
  const double dG_plus = z == Zone::line ? 0.0 : -(p.G_gamma0 - p.G_gammaf) * df;
  ModuliPair D;
  D.plus << dG_plus, p.G_u_max_plus * df, 0.0, dN;
  D.minus << 0.0, p.G_u_max_minus * df, 0.0, p.normal_unload_ratio * dN;
  return D;
}

namespace detail {

// A value with its partials in the inputs of a mode's flow: x, K = (sigma /
// sigma_ref)^n and the four weights (w+_gamma, w-_gamma, w+_u, w-_u) of eq. 13.
struct Lin {
  using Grad = Eigen::Matrix<double, 6, 1>;
  double v = 0.0;
  Grad d = Grad::Zero();
  static Lin constant(double v) { Lin l; l.v = v; return l; }
  static Lin variable(double v, int slot) { Lin l; l.v = v; l.d(slot) = 1.0; return l; }
};
inline Lin operator+(const Lin &a, const Lin &b) { Lin r; r.v = a.v + b.v; r.d = a.d + b.d; return r; }
inline Lin operator-(const Lin &a, const Lin &b) { Lin r; r.v = a.v - b.v; r.d = a.d - b.d; return r; }
inline Lin operator*(const Lin &a, const Lin &b) { Lin r; r.v = a.v * b.v; r.d = a.v * b.d + b.v * a.d; return r; }
inline Lin operator*(double c, const Lin &a) { Lin r; r.v = c * a.v; r.d = c * a.d; return r; }
inline Lin operator/(const Lin &a, const Lin &b) {
  Lin r; r.v = a.v / b.v; r.d = (a.d * b.v - a.v * b.d) / (b.v * b.v); return r;
}
enum LinSlot { slot_x = 0, slot_K = 1, slot_w = 2 };

// One mode's flow per unit p: tau rate T and sigma rate A + K B (A: the
// N_gamma part, B: the reduced N_u part), as in Segment::flow_for.
struct FlowParts {
  Lin T, A, B;
  Lin sigma_rate(const Lin &K) const { return A + K * B; }
};

inline FlowParts zone_parts(const ModuliPair &P, const ModuliPair &dP, const Lin &x, const Lin (&w)[4]) {
  const auto e = [&](const Matrix2 &M, const Matrix2 &dM, int i, int j) {
    Lin l; l.v = M(i, j); l.d = dM(i, j) * x.d; return l;
  };
  FlowParts f;
  f.T = e(P.plus, dP.plus, 0, 0) * w[0] + e(P.minus, dP.minus, 0, 0) * w[1] + e(P.plus, dP.plus, 0, 1) * w[2] +
        e(P.minus, dP.minus, 0, 1) * w[3];
  f.A = e(P.plus, dP.plus, 1, 0) * w[0] + e(P.minus, dP.minus, 1, 0) * w[1];
  f.B = e(P.plus, dP.plus, 1, 1) * w[2] + e(P.minus, dP.minus, 1, 1) * w[3];
  return f;
}

// The flow of `mode` (Mode as int). raw_line: the line moduli without the
// projection dtau' = tan(phi) dsigma (Segment::stays_on_line's h_line).
inline FlowParts mode_parts(const Model &m, Mode mode, const Lin &x, const Lin &K, const Lin (&w)[4],
                            bool raw_line = false) {
  const ModuliPair none{Matrix2::Zero(), Matrix2::Zero()};
  const Lin fixed = Lin::constant(0.0);
  switch (mode) {
    case Mode::contractant:
    case Mode::dilatant: {
      const Zone z = mode == Mode::dilatant ? Zone::dilatant : Zone::contractant;
      return zone_parts(oriented_moduli(m, z, x.v), oriented_moduli_dx(m, z, x.v), x, w);
    }
    case Mode::line: {
      FlowParts f = zone_parts(oriented_moduli(m, Zone::line, m.t), none, fixed, w);
      if (!raw_line) f.T = m.t * f.sigma_rate(K);
      return f;
    }
    default: {  // tc_slide: the Filippov combination of Segment::flow
      const FlowParts d = zone_parts(oriented_moduli(m, Zone::dilatant, m.tc), none, fixed, w);
      const FlowParts c = zone_parts(oriented_moduli(m, Zone::contractant, m.tc), none, fixed, w);
      const Lin hd = d.T - m.tc * d.sigma_rate(K), hc = c.T - m.tc * c.sigma_rate(K);
      const Lin alpha = (hd.v - hc.v) != 0.0 ? hd / (hd - hc) : Lin::constant(0.5);
      const Lin beta = Lin::constant(1.0) - alpha;
      FlowParts f;
      f.A = alpha * c.A + beta * d.A;
      f.B = alpha * c.B + beta * d.B;
      f.T = m.tc * f.sigma_rate(K);
      return f;
    }
  }
}

// The rates of eq. 13's flow in a mode with their derivatives: at y =
// (tau', w) of the oriented frame o, for the increment (dgamma, du).
class ModeRates {
 public:
  static constexpr int rows = 2;  // (tau', w): the paper's flow does not read the sliding
  using Vec = Vector2;
  struct Rate {
    Vector2 v;       // (dtau'/dp, dw/dp)
    Matrix2 dz, dd;  // d/d(tau', w), d/d(dgamma, du) (physical dgamma)
  };
  ModeRates(const Model &m, double dgamma, double du) : m_(m), dgamma_(dgamma), du_(du), n_(m.p.normal_exponent) {
    set_weights();
  }
  // The frame of a segment: orientation, and w = s = sigma^(1-n) iff normal_only.
  void frame(double o, bool normal_only) {
    o_ = o;
    normal_only_ = normal_only;
    set_weights();
  }
  // Another increment (the 3D explicit step's along-part turns with tau).
  void direction(double dgamma, double du) {
    dgamma_ = dgamma;
    du_ = du;
    set_weights();
  }
  double o() const { return o_; }
  double dgamma() const { return dgamma_; }
  bool normal_only() const { return normal_only_; }

  struct Local {
    Lin x, K;
    double sigma, x_tau, x_w, K_w, sigma_w;
  };

  Rate rate(Mode mode, const Vector2 &y) const {
    Local l = local(y);
    const FlowParts f = mode_parts(m_, mode, l.x, l.K, w_);
    Rate r;
    r.v(0) = f.T.v;
    chain(f.T, l, r.dz(0, 0), r.dz(0, 1), r.dd(0, 0), r.dd(0, 1));
    if (!normal_only_) {
      const Lin sr = f.sigma_rate(l.K);
      r.v(1) = sr.v;
      chain(sr, l, r.dz(1, 0), r.dz(1, 1), r.dd(1, 0), r.dd(1, 1));
    } else {
      // ds/dp = (1-n) (sigma^-n A + sigma_ref^-n B)
      const double c = 1.0 - n_, sn = l.sigma > 0.0 ? std::pow(l.sigma, -n_) : 0.0, ir = m_.inv_sigma_ref_n;
      double At, As, Ag, Au, Bt, Bs, Bg, Bu;
      chain(f.A, l, At, As, Ag, Au);
      chain(f.B, l, Bt, Bs, Bg, Bu);
      const double dsn = l.sigma > 0.0 ? -n_ * sn / l.sigma * l.sigma_w : 0.0;  // d(sigma^-n)/dw
      r.v(1) = c * (sn * f.A.v + ir * f.B.v);
      r.dz(1, 0) = c * (sn * At + ir * Bt);
      r.dz(1, 1) = c * (dsn * f.A.v + sn * As + ir * Bs);
      r.dd(1, 0) = c * (sn * Ag + ir * Bg);
      r.dd(1, 1) = c * (sn * Au + ir * Bu);
    }
    return r;
  }

  double to_sigma(double w) const {
    if (!(w > 0.0)) return 0.0;
    return normal_only_ ? std::pow(w, 1.0 / (1.0 - n_)) : w;
  }
  // dsigma/dw at sigma: 1, or sigma^n/(1-n) for w = sigma^(1-n).
  double sigma_per_w(double sigma) const {
    if (!normal_only_) return 1.0;
    return sigma > 0.0 ? std::pow(sigma, n_) / (1.0 - n_) : 0.0;
  }

  Local local(const Vector2 &y) const {
    Local l;
    const double tau = std::max(y(0), 0.0);
    l.sigma = to_sigma(y(1));
    l.sigma_w = y(1) > 0.0 ? sigma_per_w(l.sigma) : 0.0;
    const double x = m_.ratio(tau, l.sigma);
    // x = tau'/sigma inside (0, tan phi); clamped (constant) outside
    const bool inside = l.sigma > 0.0 && y(0) > 0.0 && tau / l.sigma < m_.t;
    l.x_tau = inside ? 1.0 / l.sigma : 0.0;
    l.x_w = inside ? -x / l.sigma * l.sigma_w : 0.0;
    const double K = m_.normal_factor(l.sigma);
    l.K_w = l.sigma > 0.0 ? n_ * K / l.sigma * l.sigma_w : 0.0;
    l.x = Lin::variable(x, slot_x);
    l.K = Lin::variable(K, slot_K);
    return l;
  }
  void chain(const Lin &L, const Local &l, double &d_tau, double &d_w, double &d_dgamma, double &d_du) const {
    d_tau = L.d(slot_x) * l.x_tau;
    d_w = L.d(slot_x) * l.x_w + L.d(slot_K) * l.K_w;
    d_dgamma = L.d.template tail<4>().dot(dw_.col(0));
    d_du = L.d.template tail<4>().dot(dw_.col(1));
  }

  // Weights of eq. 13 for the oriented increment and their derivatives.
  void set_weights() {
    const double g = o_ * dgamma_, u = du_;
    const double n = std::hypot(g, u);
    double wv[4] = {0, 0, 0, 0};
    dw_.setZero();
    if (n > 0.0) {
      const double qg = std::fabs(g) * (std::fabs(g) / n), qu = std::fabs(u) * (std::fabs(u) / n);
      wv[0] = 0.5 * (g + qg); wv[1] = 0.5 * (g - qg); wv[2] = 0.5 * (u + qu); wv[3] = 0.5 * (u - qu);
      // scale-free; (g, u) scaled by a power of two (exact) where n^3 would
      // under- or overflow (|d| below ~1e-103 gave NaN tangents)
      const double mag = std::fabs(g) + std::fabs(u);
      const double k = mag < 0x1p-300 ? 0x1p+300 : (mag > 0x1p+300 ? 0x1p-300 : 1.0);
      const double gk = g * k, uk = u * k, nk = k == 1.0 ? n : std::hypot(gk, uk);
      const double in3 = 1.0 / (nk * nk * nk);
      const double a_gg = gk * (gk * gk + 2.0 * uk * uk) * in3, a_gu = -gk * gk * uk * in3;  // d(g^2/n)/d(g, u)
      const double a_uu = uk * (uk * uk + 2.0 * gk * gk) * in3, a_ug = -uk * uk * gk * in3;  // d(u^2/n)/d(u, g)
      // columns: physical dgamma (dg/ddgamma = o), du
      dw_ << o_ * 0.5 * (1.0 + a_gg), 0.5 * a_gu,
             o_ * 0.5 * (1.0 - a_gg), -0.5 * a_gu,
             o_ * 0.5 * a_ug, 0.5 * (1.0 + a_uu),
             o_ * -0.5 * a_ug, 0.5 * (1.0 - a_uu);
    }
    for (int i = 0; i < 4; ++i) w_[i] = Lin::variable(wv[i], slot_w + i);
  }

  // Projection onto the boundary of a sliding mode (line: tau' = tan(phi)
  // sigma, else tau' = tan(phi_c) sigma) at z: its tau' and the tau' row of S.
  template <class M>
  double project(bool line, const Vec &z, M &S) const {
    const double k = line ? m_.t : m_.tc;
    S.row(0) = k * sigma_per_w(to_sigma(z(1))) * S.row(1);
    return k * to_sigma(z(1));
  }

  // Gradient of the event function `which` (Segment::event_value) at z in z and in (dgamma, du).
  void event_gradient(int which, const Vector2 &z, Vector2 &gz, Vector2 &gd) const {
    gd.setZero();
    const double sw = z(1) > 0.0 ? sigma_per_w(to_sigma(z(1))) : 0.0;
    switch (which) {
      case ev_up_tc: gz << -1.0, m_.tc * sw; return;
      case ev_down_tc: gz << 1.0, -m_.tc * sw; return;
      case ev_line: gz << -1.0, m_.t * sw; return;
      case ev_flip: gz << 1.0, 0.0; return;
      case ev_apex: gz << 0.0, 1.0; return;
      default: break;
    }
    // Flow events: g = dtau' - k dsigma of a mode's flow (the larger of the
    // two that keep the state on the line for ev_leave_line).
    const Local l = local(z);
    auto h_of = [&](Mode mode, double k, bool raw) {
      const FlowParts f = mode_parts(m_, mode, l.x, l.K, w_, raw);
      return f.T - k * f.sigma_rate(l.K);
    };
    Lin g;
    double sign = 1.0;
    if (which == ev_leave_line) {
      const Lin a = h_of(Mode::line, m_.t, true), b = h_of(Mode::dilatant, m_.t, false);
      g = a.v >= b.v ? a : b;
    } else if (which == ev_slide_to_c) {
      g = h_of(Mode::contractant, m_.tc, false);
    } else {
      g = h_of(Mode::dilatant, m_.tc, false);
      sign = -1.0;
    }
    chain(g, l, gz(0), gz(1), gd(0), gd(1));
    gz *= sign;
    gd *= sign;
  }

 private:
  const Model &m_;
  double dgamma_, du_, n_;
  double o_ = 1.0;
  bool normal_only_ = false;
  Lin w_[4];
  Eigen::Matrix<double, 4, 2> dw_;  // d(weights)/d(dgamma, du), physical dgamma
};

// Sensitivities of one straight increment (dgamma, du) with NC parameters:
// columns 0, 1 are dgamma, du; columns 2, 3 (NC = 4) the start (tau, sigma).
// Rates: the flow with its derivatives, ModeRates (the paper's relation,
// rows tau', w) or ExtendedRates (extended_rates.hpp: rows tau', w, slide).
template <class Tableau, int NC, class Rates = ModeRates>
class Sensitivity final : public StepObserver {
 public:
  static constexpr int R = Rates::rows;
  using Mat = Eigen::Matrix<double, R, NC>;      // d(tau, sigma[, slide])/dq (physical) or d(tau', w[, slide])/dq
  using Row = Eigen::Matrix<double, 1, NC>;
  using MatH = Eigen::Matrix<double, R, NC + 1>;  // ... and d/dh of one step
  using Vec = typename Rates::Vec;
  using Out = Eigen::Matrix<double, 2, NC>;      // d(tau, sigma)/dq

  // S0: d(tau, sigma[, slide])/dq of the start state; pos0: d(p)/dq where the first
  // segment starts (nonzero when a closure first takes up an opening).
  Sensitivity(const Model &m, double dgamma, double du, const Mat &S0, const Row &pos0)
      : m_(m), f_(m, dgamma, du), phys_(S0), pos_(pos0) {}

  // d(tau, sigma)/dq of the state the integration ended in (s: that state).
  Out result(const State &s) const {
    if (s.opening > 0.0 || s.sigma == 0.0) return Out::Zero();
    if (!started_) return phys_.template topRows<2>();
    Out D;
    D.row(0) = f_.o() * S_.row(0);
    D.row(1) = sigma_per_w(s.sigma) * S_.row(1);
    return D;
  }

  // Also carry y = d(tau_perp)/d(dgamma_perp) of the 3D split for an increment
  // along tau (joint3d.hpp): the across flow G_gamma0 (dgamma_perp - dgamma_par
  // tau_perp/|tau|) plus the along flow's scaling of tau_perp, linearized:
  // dy/dp = G_gamma0 - (G_gamma0 dgamma_par - dtau'/dp) y / tau'.
  void carry_perpendicular(double G0) { perp_ = true; G0_ = G0; }
  double perpendicular() const { return y_; }

  void segment(const Eigen::Vector4d &z, double o, bool normal_only, int) override {
    if (started_) {  // back to physical with the previous segment's frame
      phys_.row(0) = f_.o() * S_.row(0);
      phys_.row(1) = sigma_per_w(sigma_end_) * S_.row(1);
      if constexpr (R == 3) phys_.row(2) = S_.row(2);
    }
    started_ = true;
    f_.frame(o, normal_only);
    const double sigma = to_sigma(z(1));
    if (!(sigma > 0.0)) phys_.template topRows<2>().setZero();  // the apex (or its seed) carries no sensitivity
    S_.row(0) = f_.o() * phys_.row(0);
    const double spw = sigma_per_w(sigma);
    S_.row(1) = spw > 0.0 ? (phys_.row(1) / spw).eval() : Row::Zero();
    if constexpr (R == 3) S_.row(2) = phys_.row(2);
    sigma_end_ = sigma;
  }

  void accepted(int mode, const Eigen::Vector4d &z0, double h, bool last, bool snapped) override {
    Vec z1;
    MatH S1;
    rk(static_cast<Mode>(mode), point(z0), h, z1, S1);
    S_ = S1.template leftCols<NC>();
    y_ = y1_;
    // The last step ends the increment at p = 1: its length moves with the events before it.
    if (last) S_ -= S1.col(NC) * pos_;
    if (snapped) {
      const Mode md = static_cast<Mode>(mode);
      if (md == Mode::line || md == Mode::tc_slide) {
        z1(0) = f_.project(md == Mode::line, z1, S_);
      } else {
        z1(0) = 0.0;
        S_.row(0).setZero();
      }
    }
    sigma_end_ = to_sigma(z1(1));
    z_end_ = z1;
  }
  // The end of the last accepted step (after its projection).
  const Vec &end_point() const { return z_end_; }

  void event(int mode_before, const Eigen::Vector4d &z0, double h, double theta, int which,
             const Eigen::Vector4d &z, int, double o) override {
    Vec z1;
    MatH S1;
    rk(static_cast<Mode>(mode_before), point(z0), theta * h, z1, S1);
    // The event point moves: g(z(theta h; q), q) = 0.
    Vec gz;
    Vector2 gd;
    f_.event_gradient(which, z1, gz, gd);
    const double denom = gz.dot(S1.col(NC));
    Row num = gz.transpose() * S1.template leftCols<NC>();
    num(0) += gd(0);
    num(1) += gd(1);
    const Row dth = denom != 0.0 ? (-num / denom).eval() : Row::Zero();
    S_ = S1.template leftCols<NC>() + S1.col(NC) * dth;
    pos_ += dth;
    switch (which) {
      case ev_up_tc:
      case ev_down_tc: f_.project(false, point(z), S_); break;
      case ev_line:
      case ev_leave_line: f_.project(true, point(z), S_); break;
      case ev_flip: S_.row(0).setZero(); break;
      default: break;
    }
    y_ = y1_;
    // the apex: tau and sigma are 0 whatever the increment (the sliding so far is kept)
    if (which == ev_apex || !(z(1) > 0.0)) { S_.template topRows<2>().setZero(); y_ = 0.0; }
    f_.frame(o, f_.normal_only());
    sigma_end_ = to_sigma(z(1));
  }

 private:
  const Model &m_;
  Rates f_;
  Mat phys_, S_ = Mat::Zero();
  Row pos_;
  double sigma_end_ = 0.0;
  Vec z_end_ = Vec::Zero();
  bool started_ = false;
  bool perp_ = false;
  double G0_ = 0.0, y_ = 0.0, y1_ = 0.0;  // the perpendicular sensitivity and its value after rk()

  double to_sigma(double w) const { return f_.to_sigma(w); }
  double sigma_per_w(double sigma) const { return f_.sigma_per_w(sigma); }
  // The rows of the integrator's point (tau', w, u, slide) that the rates read.
  static Vec point(const Eigen::Vector4d &z) {
    if constexpr (R == 3) return Vec(z(0), z(1), z(3));
    else return z.head<2>();
  }

  // One step of the pair from z0 with length h and the current S: the end
  // point and its derivatives in q (columns 0..NC-1) and h (column NC).
  void rk(Mode mode, const Vec &z0, double h, Vec &z1, MatH &S1) {
    constexpr int ns = Tableau::stages;
    Vec k[ns];
    MatH dk[ns];
    double ky[ns];
    MatH base = MatH::Zero();
    base.template leftCols<NC>() = S_;
    z1 = z0;
    S1 = base;
    y1_ = y_;
    for (int i = 0; i < ns; ++i) {
      if (Tableau::b[i] == 0.0 && i == ns - 1) break;  // FSAL's last stage is rate(z1): not needed
      Vec y = z0;
      MatH dy = base;
      double yp = y_;
      for (int j = 0; j < i; ++j)
        if (Tableau::a[i][j] != 0.0) {
          y += (h * Tableau::a[i][j]) * k[j];
          dy += (h * Tableau::a[i][j]) * dk[j];
          dy.col(NC) += Tableau::a[i][j] * k[j];
          yp += h * Tableau::a[i][j] * ky[j];
        }
      const typename Rates::Rate r = f_.rate(mode, y);
      k[i] = r.v;
      dk[i] = r.dz * dy;
      dk[i].template leftCols<2>() += r.dd;
      ky[i] = perp_ && y(0) > 0.0 ? G0_ - (G0_ * f_.o() * f_.dgamma() - r.v(0)) * yp / y(0) : 0.0;
      if (Tableau::b[i] != 0.0) {
        z1 += (h * Tableau::b[i]) * k[i];
        S1 += (h * Tableau::b[i]) * dk[i];
        S1.col(NC) += Tableau::b[i] * k[i];
        y1_ += h * Tableau::b[i] * ky[i];
      }
    }
  }
};

}  // namespace detail

// Tangent for a zero increment: the relation is incrementally nonlinear, D(d)
// depends on the direction of d; the mean over all directions of d of the
// tangent of eq. 13 is (P+ + P-)/2 (the direction-dependent part averages to
// zero), returned here. Zero at sigma = 0 or open: no stress builds at first order.
// With the extensions: the moduli of the point's law (sigma, slide); the
// plastic dilatancy below the line is left out of this mean (docs/implicit.md).
inline Matrix2 zero_increment_tangent(const Model &m, const State &s) {
  if (s.opening > 0.0 || !(s.sigma > 0.0)) return Matrix2::Zero();
  const ModuliPair P = moduli(m, s.tau, s.sigma, s.slide);
  return 0.5 * (P.plus + P.minus);
}

namespace detail {
// The last guard of every tangent: a D that is not finite (a path whose
// sensitivities overflowed) is replaced by the mean tangent at the end
// state, which is finite, and the status says the result is not the
// requested one (tolerance_not_met); st otherwise.
inline Status finite_tangent(const Model &m, const State &end, Matrix2 &D, Status st) {
  if (end.opening > 0.0 || !(end.sigma > 0.0)) {  // open or at sigma = 0: D = 0 (documented, exact)
    D.setZero();
    return st;
  }
  if (D.allFinite()) return st;
  D = zero_increment_tangent(m, end);
  return Status::tolerance_not_met;
}

// step_tangent with the sensitivities of Rates (the paper's or the extended flow).
template <class Tableau, class Rates>
Status step_tangent_with(const Model &m, State &s, double dgamma, double du, double tol, Matrix2 &D,
                         StepStats *stats, long max_evaluations) {
  using Sens = Sensitivity<Tableau, 2, Rates>;
  typename Sens::Row pos0 = Sens::Row::Zero();
  // a closure first takes up the opening: the contact starts at p = opening/du
  if (s.opening > 0.0 && du > s.opening) pos0(1) = -s.opening / (du * du);
  Sens sens(m, dgamma, du, Sens::Mat::Zero(), pos0);
  StepOptions opt;
  opt.tol = tol;
  opt.observer = &sens;
  opt.max_evaluations = max_evaluations;
  const State start = s;
  Status st = advance<Tableau>(m, s, Control::straight(dgamma, du), opt, stats);
  if (failed(st)) return st;
  D = (dgamma == 0.0 && du == 0.0) ? zero_increment_tangent(m, start) : sens.result(s);
  return finite_tangent(m, s, D, st);
}
}  // namespace detail

// One straight finite increment as step() (the state it leaves is the same,
// bit for bit) with its consistent tangent D = d(tau, sigma)/d(dgamma, du)
// (rows tau, sigma; columns dgamma, du). D is untouched on failure. With the
// extensions on, the sliding accumulated on the line is carried as a third
// component of the sensitivities (extended_rates.hpp).
template <class Tableau = DormandPrince54>
Status step_tangent(const Model &m, State &s, double dgamma, double du, double tol, Matrix2 &D,
                    StepStats *stats = nullptr, long max_evaluations = analysis_step_evaluations) {
  if (m.extended)
    return detail::step_tangent_with<Tableau, detail::ExtendedRates>(m, s, dgamma, du, tol, D, stats, max_evaluations);
  return detail::step_tangent_with<Tableau, detail::ModeRates>(m, s, dgamma, du, tol, D, stats, max_evaluations);
}

}  // namespace infilljoint
