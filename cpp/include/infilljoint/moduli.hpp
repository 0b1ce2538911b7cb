// The moduli of eqs. 22-24 and the incremental law of eq. 13.
//
// Everything here works in the *oriented frame*: tau' = o tau >= 0 and
// dgamma' = o dgamma with o = +-1 (mirror symmetry about tau = 0, see
// docs/theory.md). moduli() at the bottom gives the physical matrices.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "increment.hpp"
#include "parameters.hpp"

namespace infilljoint {

using Matrix2 = Eigen::Matrix2d;
using Vector2 = Eigen::Vector2d;

// Which branch of eqs. 22-23 applies. `line` is the Mohr-Coulomb line
// tau/sigma = tan(phi), where N_gamma^+ = G_gamma^+ = 0.
enum class Zone : unsigned char { contractant, dilatant, line };

// The value of a scalar of the relation's formulas: the number itself, or
// the value of a dual number (detail::primal(const Dual &), dual.hpp). The
// formulas below are templates on their scalar type T (double for the
// integrator, detail::Dual for the exact derivatives of the consistent
// tangent, extended_rates.hpp): their branches test primal(x), so that both
// take the same branch and the double path is the one written here.
constexpr double primal(double x) noexcept { return x; }
// std::max(x, lo), for x of either scalar type (dual.hpp: the Dual overload).
inline double max_of(double x, double lo) noexcept { return std::max(x, lo); }

// Floor of sigma/sigma_ref in the power laws G_gamma0(sigma), G_gammaf(sigma)
// of the extensions: the shear stiffness must not vanish at the apex (the
// rotation of 3D shear and the elastic unloading need it > 0).
constexpr double law_power_floor = 1e-3;

// The constants of the moduli that the extensions make depend on the point
// (sigma and the accumulated sliding on the line); with the extensions off
// they are the model's constants (docs/theory.md, "Extensions").
template <class T>
struct LawOf {
  T t;        // tan of the Mohr-Coulomb line: tan(phi(sigma)) + beta d(slide)
  T G0, Gf;   // G_gamma0(sigma), G_gammaf(sigma)
  T N_line;   // N_gamma^+ on the line: d r_n N_uf (sigma/sigma_ref)^n
  T t_sigma;  // d(sigma t)/dsigma: slope of the line in the (sigma, tau) plane
  T t_slide;  // d(sigma t)/dslide (<= 0: softening with sliding)
  T t_cs;     // tan(phi(sigma)): the critical-state line (t at zero dilatancy)
  double D_slope;  // b / beta: plastic dilatancy rate per unit of x above t_cs, below the line (0: off)
  // Plastic dilatancy rate -du_p/dgamma' of forward shear at ratio x below
  // the line (Rowe/Taylor's rule inverted: x = t_cs + beta D), 0 when off.
  T plastic_dilatancy(const T &x) const noexcept {
    return D_slope > 0.0 && primal(x) > primal(t_cs) ? D_slope * (x - t_cs) : T(0.0);
  }
};
using Law = LawOf<double>;

// Eq. 24 as N(x) = N_a - N_b exp(ln(base) x / t): N(0) = N_u0, N(t) = N_uf.
// The one place its coefficients are written (Model::normal_stiffness and
// the explicit kernels' ExplicitConstants take them from here).
struct NormalStiffnessCoefficients {
  double N_a, N_b;
};
inline NormalStiffnessCoefficients eq24_coefficients(const Parameters &p) noexcept {
  const double b = p.stiffness_decay_base;
  return {(b * p.N_u0 - p.N_uf) / (b - 1.0), (p.N_u0 - p.N_uf) / (b - 1.0)};
}

// Constants of the explicit kernels (explicit.hpp), derived once when the
// parameters are set so that no call repeats them.
struct ExplicitConstants {
  static constexpr int binomial_terms = 9;  // (1+y)^n to y^8, |y| <= 1/32
  double t = 0, tc = 0, inv_t = 0, lb_over_t = 0, inv_f_norm = 0;
  double N_a = 0, N_b = 0;  // N(x) = N_a - N_b exp(ln(base) x / t)
  double n_exp = 0, inv_sigma_ref_n = 0, stress_scale = 0;
  double G0 = 0, dG = 0, Gup = 0, Gum = 0, N0 = 0, Ndil = 0, r_dil = 0, r_n = 0;
  double dG_f = 0, Gup_f = 0, Gum_f = 0;  // dG, Gup, Gum / (1 - e^-1): the factors of 1 - exp(-x/t)
  double Na_n = 0, Nb_n = 0;              // N_a, N_b sigma_ref^-n: the factors of (sigma)^n
  double binom[binomial_terms] = {};  // C(n, k)
  // |tau| < zero_line_factor t sigma: surely below the line for the scalar
  // step too, which sees sigma through s = sigma^(1-n) and back at a zero
  // increment (relative error about (1 + 1/(1-n)) ulps; a margin of 10^4
  // times that). <= 0: never.
  double zero_line_factor = 0;
  bool scalar_only = false;  // an extension of the relation is on: every contact takes the scalar step
  void set(const Parameters &p, double t_in, double tc_in, double inv_f_norm_in, double log_base,
           double inv_sigma_ref_n_in) {
    t = t_in; tc = tc_in; inv_t = 1.0 / t; lb_over_t = log_base / t; inv_f_norm = inv_f_norm_in;
    const NormalStiffnessCoefficients N = eq24_coefficients(p);
    N_a = N.N_a;
    N_b = N.N_b;
    n_exp = p.normal_exponent; inv_sigma_ref_n = inv_sigma_ref_n_in; stress_scale = p.sigma_ref;
    G0 = p.G_gamma0; dG = p.G_gamma0 - p.G_gammaf; Gup = p.G_u_max_plus; Gum = p.G_u_max_minus;
    N0 = p.N_gamma0; Ndil = p.N_gamma_dil; r_dil = p.dilatancy_unload_ratio; r_n = p.normal_unload_ratio;
    dG_f = dG * inv_f_norm; Gup_f = Gup * inv_f_norm; Gum_f = Gum * inv_f_norm;
    Na_n = N_a * inv_sigma_ref_n; Nb_n = N_b * inv_sigma_ref_n;
    binom[0] = 1.0;
    for (int k = 1; k < binomial_terms; ++k) binom[k] = binom[k - 1] * (n_exp - (k - 1)) / k;
    zero_line_factor = 1.0 - 1e-12 * (1.0 + 1.0 / (1.0 - n_exp));
  }
};

// Validated parameters with the derived constants the hot path needs.
struct Model {
  Parameters p;
  double t = 0, tc = 0;         // tan(phi), tan(phi_c)
  double inv_f_norm = 0;        // 1 / (1 - e^-1) of f(x)
  double log_base = 0;          // ln(stiffness_decay_base)
  double inv_sigma_ref_n = 0;   // sigma_ref^-n, n = normal_exponent
  double stress_scale = 0;      // sigma_ref: absolute scale of the error norm
  double length_scale = 0;      // sigma_ref / N_u0: length scale of the error norm
  NormalStiffnessCoefficients eq24{};  // N_a, N_b of N(x) (eq. 24)
  bool extended = false;        // an extension is on: law() depends on the point
  Law paper{};                  // the law of the paper's relation (constant)
  ExplicitConstants explicit_constants;  // of the batch and single-contact fast path

  Model() { static_cast<void>(set(Parameters{})); }
  // Adopts p if valid; otherwise keeps the previous parameters.
  Status set(const Parameters &q, const char **bad_field = nullptr, const char **rule = nullptr) {
    const Status s = validate(q, bad_field, rule);
    if (s != Status::ok) return s;
    p = q;
    t = p.tan_phi();
    tc = p.tan_phi_c();
    inv_f_norm = 1.0 / (1.0 - std::exp(-1.0));
    log_base = std::log(p.stiffness_decay_base);
    inv_sigma_ref_n = std::pow(p.sigma_ref, -p.normal_exponent);
    stress_scale = p.sigma_ref;
    length_scale = p.sigma_ref / p.N_u0;
    eq24 = eq24_coefficients(p);
    extended = p.extended();
    paper = Law{t, p.G_gamma0, p.G_gammaf, 0.0, t, 0.0, t, 0.0};
    explicit_constants.set(p, t, tc, inv_f_norm, log_base, inv_sigma_ref_n);
    explicit_constants.scalar_only = extended;  // the kernels implement the paper's moduli only
    return Status::ok;
  }

  // The law at normal stress sigma after sliding `slide` on the line.
  Law law(double sigma, double slide) const noexcept { return extended ? extended_law(sigma, slide) : paper; }
  // The extended relation's law at (sigma, slide), in scalar T (double, or
  // detail::Dual for its derivatives).
  template <class T>
  LawOf<T> extended_law(const T &sigma, const T &slide) const noexcept {
    using std::exp;
    using std::log10;
    using std::pow;
    using std::tan;
    const T s = max_of(sigma, 0.0);
    const T y = s / p.sigma_ref;
    const bool capped = primal(y) >= phi_sigma_cap;
    const T phi = (p.phi_deg - p.dphi_deg * log10(1.0 + (capped ? T(phi_sigma_cap) : y))) * pi / 180.0;
    const T tphi = tan(phi);
    // d tan(phi)/d sigma = sec^2(phi) dphi/dsigma
    const T dtphi = capped ? T(0.0) : -(1.0 + tphi * tphi) * p.dphi_deg * pi / 180.0 /
                                          (std::log(10.0) * (p.sigma_ref + s));
    const T d = p.line_dilatancy > 0.0 ? p.line_dilatancy * exp(-slide / p.dilatancy_slide) : T(0.0);
    LawOf<T> L;
    L.t = tphi + p.stress_dilatancy * d;
    // Power laws of sigma/sigma_ref, floored at law_power_floor sigma_ref.
    const T yg = max_of(y, law_power_floor);
    L.G0 = p.G_gamma0_exponent != 0.0 ? p.G_gamma0 * pow(yg, p.G_gamma0_exponent) : T(p.G_gamma0);
    L.Gf = p.G_gammaf_exponent != 0.0 ? p.G_gammaf * pow(yg, p.G_gammaf_exponent) : T(p.G_gammaf);
    L.N_line = d * p.normal_unload_ratio * p.N_uf * normal_factor(s);
    L.t_sigma = L.t + s * dtphi;
    L.t_slide = -s * p.stress_dilatancy * d / p.dilatancy_slide;
    L.t_cs = tphi;
    L.D_slope = p.dilatancy_below_line > 0.0 ? p.dilatancy_below_line / p.stress_dilatancy : 0.0;
    return L;
  }

  // x = tau'/sigma clamped to the admissible [0, t] of law L; 0 at sigma = 0
  // (the virgin convention: at zero stress the joint has no shear memory).
  double ratio(double tau_o, double sigma, const Law &L) const noexcept {
    if (!(sigma > 0.0)) return 0.0;
    return std::clamp(tau_o / sigma, 0.0, L.t);
  }
  double ratio(double tau_o, double sigma) const noexcept { return ratio(tau_o, sigma, paper); }
  // f(x) of eqs. 22-23: 0 at x = 0, 1 on the line x = t.
  template <class T>
  T hardening(const T &x, const T &tl) const noexcept {
    using std::exp;
    return (1.0 - exp(-x / tl)) * inv_f_norm;
  }
  double hardening(double x) const noexcept { return hardening(x, t); }
  // N(x) of eq. 24 with base b: N(0) = N_u0, N(t) = N_uf.
  template <class T>
  T normal_stiffness(const T &x, const T &tl) const noexcept {
    using std::exp;
    return eq24.N_a - eq24.N_b * exp(log_base * x / tl);
  }
  double normal_stiffness(double x) const noexcept { return normal_stiffness(x, t); }
  // (sigma/sigma_ref)^n, the factor that makes N_u vanish at sigma = 0.
  template <class T>
  T normal_factor(const T &sigma) const noexcept {
    using std::pow;
    return primal(sigma) > 0.0 ? pow(sigma, p.normal_exponent) * inv_sigma_ref_n : T(0.0);
  }
  Zone zone_of(double x, double tl) const noexcept {
    if (x >= tl) return Zone::line;
    return x >= tc ? Zone::dilatant : Zone::contractant;
  }
  Zone zone_of(double x) const noexcept { return zone_of(x, t); }
};

// P+ and P- of eq. 11, [[G_gamma, G_u], [N_gamma, N_u]], and G_back, the
// G_gamma^- that a step back (dgamma' < 0) reads: with the reversal
// extension (docs/reference/shear-reversal.md) G_gamma0(sigma) [rho + (1 -
// rho) f(x)], rho = reversal_stiffness_ratio, at G_gamma0 from the line (f =
// 1) and softer as tau/sigma falls, as the closure's share of the step back
// (G_u^+- = G_u_max^+- f) does; minus(0, 0) = G_gamma0 when off (rho = 1).
// As for reversal_contraction_of, only a step back reads it: eq. 13's blend
// of a forward step with du != 0 keeps G_gamma0, so that every forward path,
// the calibration's too, is unchanged by rho.
struct ModuliPair {
  Matrix2 plus, minus;
  double G_back = 0.0;
};
// The same in scalar T, entry by entry (Eigen's matrices are for double).
template <class T>
struct ModuliOf {
  T plus[2][2], minus[2][2];
  T G_back;
};

// Oriented moduli of zone z at ratio x. The N_u entries are *reduced*: the
// factor (sigma/sigma_ref)^n is left out, so that they stay finite and nonzero
// at sigma = 0 (the caller multiplies by normal_factor, or integrates in
// s = sigma^(1-n) where the factor cancels).
// With the extensions, law L carries the point's line, shear stiffnesses and
// line dilatancy; on the line forward shear then follows the moving line
// (G_gamma^+ = t_sigma N_line + t_slide, so that the flow is tangent to it).
template <class T>
inline ModuliOf<T> oriented_moduli_of(const Model &m, Zone z, const T &x, const LawOf<T> &L) noexcept {
  const Parameters &p = m.p;
  const T f = m.hardening(x, L.t);
  const T Nu = m.normal_stiffness(x, L.t);
  T G_gamma_plus, N_gamma_plus, N_gamma_minus;
  switch (z) {
    case Zone::contractant:
      G_gamma_plus = L.G0 - (L.G0 - L.Gf) * f;
      N_gamma_plus = N_gamma_minus = T(-p.N_gamma0);
      break;
    case Zone::dilatant:
      G_gamma_plus = L.G0 - (L.G0 - L.Gf) * f;
      N_gamma_plus = T(p.N_gamma_dil);
      N_gamma_minus = T(p.dilatancy_unload_ratio * p.N_gamma_dil);
      break;
    default:  // line: perfectly plastic in forward shear (paper: N_line = t_slide = 0)
      G_gamma_plus = m.extended ? L.t_sigma * L.N_line + L.t_slide : T(0.0);
      N_gamma_plus = L.N_line;
      N_gamma_minus = T(p.dilatancy_unload_ratio * p.N_gamma_dil);
      break;
  }
  ModuliOf<T> P;
  P.plus[0][0] = G_gamma_plus; P.plus[0][1] = p.G_u_max_plus * f; P.plus[1][0] = N_gamma_plus; P.plus[1][1] = Nu;
  P.minus[0][0] = L.G0; P.minus[0][1] = p.G_u_max_minus * f; P.minus[1][0] = N_gamma_minus;
  P.minus[1][1] = p.normal_unload_ratio * Nu;
  // what a step back reads (ModuliPair::G_back)
  P.G_back = m.p.reversal_stiffness_ratio != 1.0
                 ? L.G0 * (m.p.reversal_stiffness_ratio + (1.0 - m.p.reversal_stiffness_ratio) * f)
                 : P.minus[0][0];
  return P;
}
inline ModuliPair oriented_moduli(const Model &m, Zone z, double x, const Law &L) noexcept {
  const ModuliOf<double> e = oriented_moduli_of(m, z, x, L);
  ModuliPair P;
  P.plus << e.plus[0][0], e.plus[0][1], e.plus[1][0], e.plus[1][1];
  P.minus << e.minus[0][0], e.minus[0][1], e.minus[1][0], e.minus[1][1];
  P.G_back = e.G_back;
  return P;
}
inline ModuliPair oriented_moduli(const Model &m, Zone z, double x) noexcept {
  return oriented_moduli(m, z, x, m.paper);
}

// The reversal extension (docs/reference/shear-reversal.md): what a step back
// (dgamma' < 0) adds to N_gamma^- in zone z. The paper undoes the virgin
// contraction there (N_gamma^- = -N_gamma0: the joint dilates); with c_r =
// reversal_contraction it contracts, N_gamma^- = -N_gamma0 + c_r (N_gamma0 +
// r N_gamma_dil) (c_r = 1: the dilatant zone's r N_gamma_dil, no jump at
// tan(phi_c)). Only a step back reads it: eq. 13's blend of a forward step
// with du != 0 keeps the paper's N_gamma^- (else, near sigma = 0, the
// blend's N_gamma^- > 0 would hold an opening joint off the apex).
inline double reversal_contraction_of(const Model &m, Zone z) noexcept {
  const Parameters &p = m.p;
  return z == Zone::contractant ? p.reversal_contraction * (p.N_gamma0 + p.dilatancy_unload_ratio * p.N_gamma_dil)
                                : 0.0;
}

// Eq. 13 for moduli P+, P- and increment d:
//   (dtau, dsigma) = 1/2 (P+ + P-) d + 1/(2|d|) (P+ - P-) (dgamma^2, du^2).
inline Vector2 eq13(const ModuliPair &P, double dgamma, double du) noexcept {
  const double n = std::hypot(dgamma, du);
  if (n == 0.0) return Vector2::Zero();
  const Vector2 d(dgamma, du), d2(dgamma * dgamma / n, du * du / n);
  return 0.5 * ((P.plus + P.minus) * d + (P.plus - P.minus) * d2);
}

// Derivative of eq. 13 with respect to du (for the mixed-control root find).
inline Vector2 eq13_ddu(const ModuliPair &P, double dgamma, double du) noexcept {
  const double n2 = dgamma * dgamma + du * du;
  if (n2 == 0.0) return 0.5 * (P.plus.col(1) + P.minus.col(1));
  const double n3 = n2 * std::sqrt(n2);
  const double dg2 = -dgamma * dgamma * du / n3;             // d(dgamma^2/|d|)/d du
  const double du2 = du * (2.0 * dgamma * dgamma + du * du) / n3;  // d(du^2/|d|)/d du
  const Matrix2 half_diff = 0.5 * (P.plus - P.minus);
  return 0.5 * (P.plus.col(1) + P.minus.col(1)) + half_diff.col(0) * dg2 + half_diff.col(1) * du2;
}

// Orientation of a state: the sign of tau, or of dgamma at tau = 0 (so that
// shearing away from tau = 0 is loading in either direction).
inline double orientation(double tau, double dgamma) noexcept {
  if (tau != 0.0) return tau > 0.0 ? 1.0 : -1.0;
  return dgamma < 0.0 ? -1.0 : 1.0;
}

// Physical P+ and P- at (tau, sigma), N_u including (sigma/sigma_ref)^n.
// For tau < 0 the mirror image: dgamma > 0 there plays the role of dgamma < 0
// for tau > 0. At tau = 0 the positive orientation is returned.
// `slide`: the accumulated sliding on the line (the dilatancy extension).
// With the reversal extensions P- is that of a step back (its N_gamma^- in
// the contractant zone includes reversal_contraction_of, its G_gamma^- is
// G_back; G_back = minus(0, 0) in the result).
inline ModuliPair moduli(const Model &m, double tau, double sigma, double slide = 0.0) noexcept {
  const double o = tau < 0.0 ? -1.0 : 1.0;
  const Law L = m.law(sigma, slide);
  const double x = m.ratio(o * tau, sigma, L);
  const Zone z = m.zone_of(x, L.t);
  ModuliPair P = oriented_moduli(m, z, x, L);
  const double k = m.normal_factor(sigma);
  P.plus(1, 1) *= k;
  P.minus(1, 1) *= k;
  if (m.p.reversal_contraction != 0.0) P.minus(1, 0) += reversal_contraction_of(m, z);  // P- of a step back
  P.minus(0, 0) = P.G_back;
  if (o > 0) return P;
  // (dtau, dsigma) = diag(o,1) F(diag(o,1) d): swap the gamma columns and
  // flip the off-diagonal signs.
  ModuliPair Q;
  Q.plus << P.minus(0, 0), -P.plus(0, 1), -P.minus(1, 0), P.plus(1, 1);
  Q.minus << P.plus(0, 0), -P.minus(0, 1), -P.plus(1, 0), P.minus(1, 1);
  Q.G_back = Q.minus(0, 0);
  return Q;
}

// The host work bound of a straight step of model m (increment.hpp).
inline long host_evaluations(const Model &m) noexcept {
  return m.extended ? host_extended_evaluations : host_step_evaluations;
}
inline long host_mixed_evaluations_of(const Model &m) noexcept {
  return m.extended ? host_extended_evaluations : host_mixed_evaluations;
}

// Eq. 13 evaluated once at (tau, sigma): no substepping, no projection.
// With the dilatancy below the line, eq. 13 takes the elastic part
// du + D(x) dgamma' of the normal increment (docs/theory.md).
inline Vector2 increment(const Model &m, double tau, double sigma, double dgamma, double du,
                         double slide = 0.0) noexcept {
  const double o = orientation(tau, dgamma);
  const Law L = m.law(sigma, slide);
  const double x = m.ratio(o * tau, sigma, L);
  const Zone z = m.zone_of(x, L.t);
  ModuliPair P = oriented_moduli(m, z, x, L);
  const double k = m.normal_factor(sigma);
  P.plus(1, 1) *= k;
  P.minus(1, 1) *= k;
  const double dg = o * dgamma;
  if (dg < 0.0 && m.p.reversal_contraction != 0.0) P.minus(1, 0) += reversal_contraction_of(m, z);
  if (dg < 0.0) P.minus(0, 0) = P.G_back;
  // below the line, forward shear's plastic dilatancy leaves eq. 13 the elastic part du_e = du + D dgamma'
  const double du_e = z == Zone::line ? du : du + L.plastic_dilatancy(x) * std::max(dg, 0.0);
  const Vector2 r = eq13(P, dg, du_e);
  return {o * r(0), r(1)};
}

}  // namespace infilljoint
