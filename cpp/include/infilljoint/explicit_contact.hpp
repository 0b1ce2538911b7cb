// The explicit step of one contact, 2D or 3D: the body of every batch kernel
// loop (explicit.hpp) and of the single-contact calls, so that a contact
// gets the same bits whichever way it is stepped.
//
// One Heun-Euler step of the flow of eq. 13 (with ErrorEstimate; else one
// Euler step): the rate at the start, the Euler end point, the rate there;
// the difference is the error estimate of the Euler solution, tested
// against the integrator's norm; the Heun solution is propagated. In 3D
// (joint3d.hpp) the rate is the along/across split: along e = tau/|tau| the
// 2D relation for (|tau|, sigma) with the increment (dgamma . e, du), across
// it the rotation G_gamma0 (dgamma - (dgamma . e) e); both are evaluated at
// both ends, so the estimate covers the rotation too.
//
// All conditions are evaluated without short-circuit and all stores are
// selects, so that the loops calling this vectorize; a contact the step
// cannot take keeps its state and is reported (the caller hands it on).
#pragma once

#include <cfloat>
#include <cmath>
#include <cstdint>

#include "error_control.hpp"
#include "moduli.hpp"
#include "state.hpp"
#include "vmath.hpp"

namespace infilljoint {
namespace detail {

// The end-point series below are short: their relative error (< 3e-14)
// multiplies only the change of the moduli along an explicit-size increment,
// so it enters the result as ~1e-14 |dsigma|, far below any tolerance.
// The ranges of the series: |z| <= series_z_max for exp_small (|dx/t| and
// |dx/t| ln(base) of an explicit step), |y| <= series_y_max for pow1p_small
// and inv1p_small (the relative change of sigma); a step beyond them is split.
constexpr double series_z_max = 0.125;    // 1/8
constexpr double series_y_max = 0.03125;  // 1/32
// exp(z) for |z| <= 1/8 by its Taylor polynomial of degree 8 (error < 2.1e-14).
// (Estrin's scheme, as vmath::exp: the single-contact calls are bound by
// the latency of these chains.)
INFILLJOINT_INLINE double exp_small(double z) noexcept {
  const double z2 = z * z, z4 = z2 * z2;
  const double q = (0.5 + z * (1.0 / 6.0)) + z2 * (1.0 / 24.0 + z * (1.0 / 120.0)) +
                   z4 * ((1.0 / 720.0 + z * (1.0 / 5040.0)) + z2 * (1.0 / 40320.0));
  return 1.0 + (z + z2 * q);
}
// (1 + y)^n for |y| <= 1/32 by the binomial series to y^8 (error < 3e-14).
// (Written out: a loop here would be an inner loop, which keeps GCC from
// vectorizing the contact loop around it.)
INFILLJOINT_INLINE double pow1p_small(const ExplicitConstants &c, double y) noexcept {
  static_assert(ExplicitConstants::binomial_terms == 9, "the series below has 9 terms");
  const double *b = c.binom;
  const double y2 = y * y, y4 = y2 * y2;
  const double q = (b[2] + y * b[3]) + y2 * (b[4] + y * b[5]) + y4 * ((b[6] + y * b[7]) + y2 * b[8]);
  return b[0] + (y * b[1] + y2 * q);
}
// 1 / (1 + y) for |y| <= 1/32 to y^8 (error < 3e-14).
INFILLJOINT_INLINE double inv1p_small(double y) noexcept {
  double p = 1.0 - y;
  const double y2 = y * y, y4 = y2 * y2;
  p = p * (1.0 + y2);
  p = p * (1.0 + y4);
  return p + y4 * y4;
}

// Eq. 13 in the oriented frame, from E = exp(-x/t), L = exp(ln(base) x/t),
// K = (sigma/sigma_ref)^n, zone `dil` (x >= tan phi_c) and the weights w+-.
struct Eval {
  double dtau, dsigma;
  double Gp, Gm, Gup, Gum, Ngp, Ngm, Nup, Num;  // moduli (N_u including the sigma factor)
};

INFILLJOINT_INLINE void eval13(const ExplicitConstants &c, double E, double L, double K, bool dil, double wpg,
                               double wmg, double wpu, double wmu, Eval &e) noexcept {
  const double f = (1.0 - E) * c.inv_f_norm;
  const double Nx = c.N_a - c.N_b * L;
  e.Gp = c.G0 - c.dG * f;
  e.Gm = c.G0;
  e.Gup = c.Gup * f;
  e.Gum = c.Gum * f;
  e.Ngp = dil ? c.Ndil : -c.N0;
  e.Ngm = dil ? c.r_dil * c.Ndil : -c.N0;
  e.Nup = Nx * K * c.inv_sigma_ref_n;
  e.Num = c.r_n * e.Nup;
  // (the moduli above are for the tangent) The rates factored by 1 - E and
  // K, which come last in a contact's dependency chain: a product and a sum
  // after each, not the sum of four products of the moduli.
  e.dtau = c.G0 * (wpg + wmg) + (1.0 - E) * (c.Gup_f * wpu + c.Gum_f * wmu - c.dG_f * wpg);
  e.dsigma = (e.Ngp * wpg + e.Ngm * wmg) + K * ((c.Na_n - c.Nb_n * L) * (wpu + c.r_n * wmu));
}

// Weights w+- = (d +- d^2/|d|)/2 of eq. 13 for the increment (g, dn).
struct Weights {
  double pg, mg, pu, mu;
};
INFILLJOINT_INLINE Weights weights(double g, double dn, double inv_n) noexcept {
  const double g2 = g * g * inv_n, u2 = dn * dn * inv_n;
  return {0.5 * (g + g2), 0.5 * (g - g2), 0.5 * (dn + u2), 0.5 * (dn - u2)};
}

// What a step did to one contact. A refused contact whose only faults are
// the size of the step (the error estimate above tol, the end-point series
// or the turn of tau out of range) carries the number of equal substeps
// predicted to meet tol: the Euler estimate shrinks like 1/M^2, so M^2
// times the one-step ratio (powers of 2, up to 16; no margin: each substep
// checks its own estimate, and at 1e-3 mm increments a margin of 2 cost
// more substeps than the few failed predictions do). One whose start lies
// inside the explicit domain but whose step predicts more, or fails at its
// end point for another reason than crossing x = tan(phi_c) (tau = 0 or the
// line crossed by the Euler or Heun point, which a finer path may not
// cross; of the 3D fallbacks near x = tan(phi_c) at 1e-3 mm, 64 substeps
// took 23 of 246), carries contact_split64: 64 substeps are tried before the scalar
// step (and after a failed predicted split). (In
// 2D too, though its scalar step is cheaper: a fixed shear direction in 3D
// must take the 2D path.)
// (64-bit codes: a loop storing one beside its doubles vectorizes 8, not 64,
// contacts at a time, so that the few contacts of a substep pass still take
// the vector loop.)
using ContactCode = std::uint64_t;
enum : ContactCode {
  contact_done = 0, contact_refused = 1, contact_zero = 2,
  contact_split2 = 4, contact_split4 = 5, contact_split8 = 6, contact_split16 = 7, contact_split64 = 8,
};
constexpr int rescue_substeps = 64;  // of contact_split64
// The Euler estimate of M equal substeps is 1/M^2 of the one-step estimate:
// M substeps are predicted to meet tol when the one-step ratio is <= M^2.
constexpr double substep_error_ratio(int M) noexcept { return static_cast<double>(M) * M; }

// One explicit step of one contact; the state (tau1, tau2, sigma, u,
// gamma1, gamma2) changes only when it is taken (contact_done). 2D (D3
// false): tau1, gamma1, dg1 are tau, gamma, dgamma, and tau2, gamma2, dg2
// are not used. J (with Opts::tangent, 2D only) receives d(dtau,
// dsigma)/d(dgamma, du).
//
// Heun's end-point evaluation reuses the start's transcendentals: with
// x1 = x0 + dx and sigma1 = sigma0 (1 + y), exp(-x1/t) = exp(-x0/t) exp(-dx/t)
// and (sigma1)^n = sigma0^n (1+y)^n by short series, valid (and required:
// otherwise the contact is refused) for |dx/t| ln(base) <= 1/8, |y| <= 1/32.
//
// Why one ~200-line body: it is the loop body the batch kernels vectorise
// (omp simd, no branches, every test a mask), and its stages (frame, start
// evaluation, Euler end point, tangent weights, error estimate, commit) share
// some forty intermediate values; split into functions, those would travel in
// structs the vectoriser must take apart again, for no gain in reading. The
// stages are marked by comments instead; the scalar integrator is the
// reference it is tested against (test_explicit, test_dispatch).
template <class Opts, bool D3>
INFILLJOINT_INLINE ContactCode explicit_contact(const ExplicitConstants &c, double tol, double &tau1, double &tau2,
                                                  double &sigma, double &u, double &gamma1, double &gamma2,
                                                  double opening, double dg1, double dg2, double dn,
                                                  double (&J)[4]) noexcept {
  static_assert(!(D3 && Opts::tangent), "the 3D kernel has no tangent");
  const double ts1 = tau1, ts2 = D3 ? tau2 : 0.0, s = sigma;
  const bool zero = D3 ? (dg1 == 0.0) & (dg2 == 0.0) & (dn == 0.0) : (dg1 == 0.0) & (dn == 0.0);
  const bool s_ok = (s >= DBL_MIN) & (s <= DBL_MAX);
  const double s_safe = s_ok ? s : 1.0;  // keeps the evaluation finite; such contacts are refused
  double lm, le;
  vmath::log_split(s_safe, lm, le);
  // The along frame: T = |tau| along e, the along increment g. One division
  // for all reciprocals (a conditional one is not if-converted under
  // -ftrapping-math); a product outside the normal range is refused. It
  // divides by squared norms, 1/|v| as |v|/v^2, so that the square roots run
  // beside it: the log -> exp chain of (sigma/sigma_ref)^n that waits on it
  // bounds one contact per call. (Norms below ~1e-75 then leave the normal
  // range: such contacts take the scalar step.)
  double T, g, inv_n, inv_s, inv_m1, e1 = 1.0, e2 = 0.0, nrm;
  bool prod_ok, frame_ok = true;
  if constexpr (!D3) {
    const double o_sel = ts1 != 0.0 ? ts1 : dg1;  // orientation: sign of tau, or of dgamma at tau = 0
    e1 = o_sel < 0.0 ? -1.0 : 1.0;
    T = e1 * ts1;
    g = e1 * dg1;
    const double N2 = g * g + dn * dn;
    nrm = std::sqrt(N2);
    // at a zero increment g = dn = 0: the weights vanish
    const double N2_safe = zero ? 1.0 : N2, n_safe = zero ? 1.0 : nrm;
    const double sm = s_safe * (lm + 1.0), prod = N2_safe * sm;
    prod_ok = (prod >= DBL_MIN) & (prod <= DBL_MAX);
    const double r = 1.0 / (prod_ok ? prod : 1.0);
    inv_n = n_safe * (r * sm); inv_s = r * N2_safe * (lm + 1.0); inv_m1 = r * N2_safe * s_safe;
  } else {
    // e = v/|v| with v = tau, else the shear increment, else any axis
    const double T2 = ts1 * ts1 + ts2 * ts2, A2 = dg1 * dg1 + dg2 * dg2;
    frame_ok = (T2 > 0.0) | ((ts1 == 0.0) & (ts2 == 0.0));  // |tau| not below the normal range
    const bool by_tau = T2 > 0.0, by_a = A2 > 0.0;
    const double v1 = by_tau ? ts1 : (by_a ? dg1 : 1.0), v2 = by_tau ? ts2 : (by_a ? dg2 : 0.0);
    const double V2 = by_tau ? T2 : (by_a ? A2 : 1.0), V = std::sqrt(V2);
    T = by_tau ? V : 0.0;
    const double av = dg1 * v1 + dg2 * v2;  // g = av / V, |(g, dn)| = q / V
    const double Q2 = av * av + dn * dn * V2, q = std::sqrt(Q2);  // (V2, not V * V: the roots in parallel)
    nrm = q;
    const double Q2_safe = zero ? 1.0 : Q2, q_safe = zero ? 1.0 : q;
    const double QV2 = Q2_safe * V2, sm = s_safe * (lm + 1.0), prod = QV2 * sm;
    prod_ok = (prod >= DBL_MIN) & (prod <= DBL_MAX);
    const double r = 1.0 / (prod_ok ? prod : 1.0);
    const double inv_V = V * (r * Q2_safe * sm);  // V / V2
    inv_n = V * q_safe * (r * V2 * sm);  // V / q = V q / Q2
    inv_s = r * QV2 * (lm + 1.0); inv_m1 = r * QV2 * s_safe;
    e1 = v1 * inv_V; e2 = v2 * inv_V;
    g = av * inv_V;
  }
  const Weights w0 = weights(g, dn, inv_n);
  const double x0r = T * inv_s;
  const double x0 = x0r < c.t ? x0r : c.t;
  const bool dil = x0 >= c.tc;
  // (3D: T is a norm, and a NaN tau fails frame_ok) Clearly below the line:
  // a state within a few ulps of it takes the scalar step, whose test
  // decides whether it slides (T >= t sigma, in 3D T by hypot and within
  // norm_rounding: events.hpp select_mode, joint3d.hpp along). x0r, from a
  // reciprocal whose rounding depends on the increment, and T, a sqrt here,
  // can put a state on the line just inside it, which the explicit step
  // would harden inward instead of letting it slide.
  constexpr double inside = 1.0 - 2.0 * norm_rounding;
  bool ok = s_ok & prod_ok & frame_ok & (D3 || T >= 0.0) & (x0r < c.t) & (T < inside * c.t * s) &
            (nrm <= DBL_MAX);
  bool fit = true;                         // the checks a smaller step may pass
  ContactCode split = contact_refused;  // the predicted substeps if only those fail
  if constexpr (Opts::opening) ok = ok & (opening == 0.0);
  const bool start_ok = ok;  // the start state is one the explicit step can take
  const double E0 = vmath::exp(-x0 * c.inv_t), L0 = vmath::exp(c.lb_over_t * x0);
  const double K0 = vmath::exp(c.n_exp * vmath::log_join(lm, le, inv_m1));
  Eval ev0;
  eval13(c, E0, L0, K0, dil, w0.pg, w0.mg, w0.pu, w0.mu, ev0);
  // Euler end point: domain and switches checked without division. In 3D
  // the rate of tau is e dT + G_gamma0 (a - g e).
  const double s1 = ev0.dsigma + s;
  const double tp1 = T + ev0.dtau;  // the along part alone: must not pass tau = 0
  double T1 = tp1, T1sq = 0.0, r01 = 0.0, r02 = 0.0, t11 = 0.0, t12 = 0.0;
  if constexpr (D3) {
    const double ap1 = dg1 - g * e1, ap2 = dg2 - g * e2;
    r01 = e1 * ev0.dtau + c.G0 * ap1;
    r02 = e2 * ev0.dtau + c.G0 * ap2;
    t11 = ts1 + r01; t12 = ts2 + r02;
    T1sq = t11 * t11 + t12 * t12;
    T1 = std::sqrt(T1sq);
    // the turn of tau per step within a quarter radian (as advance3d's
    // substeps), where the estimate is in its asymptotic regime
    const double lim = 0.25 * (T > tol * c.stress_scale ? T : tol * c.stress_scale);
    fit = fit & (c.G0 * c.G0 * (ap1 * ap1 + ap2 * ap2) <= lim * lim);
  }
  bool same_zone = (T1 >= c.tc * s1) == dil;  // x = tan(phi_c) not crossed
  ok = ok & (s1 >= DBL_MIN) & (s1 <= DBL_MAX) & (tp1 >= 0.0) & (T1 < c.t * s1) & same_zone;
  double tpn = tp1, sn = s1, tn1 = t11, tn2 = t12;
  // Jacobian weights: d(w+-)/d(g, dn); w+- = (d +- d^2/|d|)/2
  double dpg_g = 0, dpg_u = 0, dmg_g = 0, dmg_u = 0, dpu_g = 0, dpu_u = 0, dmu_g = 0, dmu_u = 0;
  if constexpr (Opts::tangent) {
    // The a_* are scale-free, but |d|^-3 overflows below |d| ~ 1e-103 (NaN
    // tangents) and underflows above 1e103: there (g, dn) are scaled by a
    // power of two (exact) into the normal range; elsewhere k = 1, the same bits.
    const double mag = std::fabs(g) + std::fabs(dn);
    const double k = mag < 0x1p-300 ? 0x1p+300 : (mag > 0x1p+300 ? 0x1p-300 : 1.0);
    const double gk = g * k, dk = dn * k;
    const double ik = k == 1.0 ? inv_n : 1.0 / std::sqrt(gk * gk + dk * dk);
    const double in3 = ik * ik * ik;
    const double a_gg = gk * (gk * gk + 2.0 * dk * dk) * in3, a_gu = -gk * gk * dk * in3;
    const double a_uu = dk * (dk * dk + 2.0 * gk * gk) * in3, a_ug = -dk * dk * gk * in3;
    dpg_g = 0.5 * (1.0 + a_gg); dmg_g = 0.5 * (1.0 - a_gg); dpg_u = 0.5 * a_gu; dmg_u = -0.5 * a_gu;
    dpu_u = 0.5 * (1.0 + a_uu); dmu_u = 0.5 * (1.0 - a_uu); dpu_g = 0.5 * a_ug; dmu_g = -0.5 * a_ug;
    J[0] = J[1] = J[2] = J[3] = 0.0;
  }
  auto jac = [&](const Eval &e, double wgt) INFILLJOINT_LAMBDA_INLINE {
    J[0] += wgt * (e.Gp * dpg_g + e.Gm * dmg_g + e.Gup * dpu_g + e.Gum * dmu_g);
    J[1] += wgt * (e.Gp * dpg_u + e.Gm * dmg_u + e.Gup * dpu_u + e.Gum * dmu_u);
    J[2] += wgt * (e.Ngp * dpg_g + e.Ngm * dmg_g + e.Nup * dpu_g + e.Num * dmu_g);
    J[3] += wgt * (e.Ngp * dpg_u + e.Ngm * dmg_u + e.Nup * dpu_u + e.Num * dmu_u);
  };
  if constexpr (Opts::error_estimate) {
    const double y = ev0.dsigma * inv_s;  // sigma1 = sigma0 (1 + y)
    const bool y_ok = std::fabs(y) <= series_y_max;
    const double yc = y_ok ? y : 0.0;
    // x1 - x0 = (T1 - x0 sigma1) / sigma1, without a division
    const double dx = (T1 - x0 * s1) * inv_s * inv1p_small(yc);
    const double z = dx * c.inv_t, zl = c.lb_over_t * dx;
    fit = fit & y_ok & (std::fabs(z) <= series_z_max) & (std::fabs(zl) <= series_z_max);
    const double zc = std::fabs(z) <= series_z_max ? z : 0.0, zlc = std::fabs(zl) <= series_z_max ? zl : 0.0;
    const double E1 = E0 * exp_small(-zc), L1 = L0 * exp_small(zlc), K1 = K0 * pow1p_small(c, yc);
    Weights w1 = w0;
    double f1 = e1, f2 = e2, g1 = g;  // the frame at the end point
    if constexpr (D3) {
      // e1 = tau1/T1, g1 = a . e1, |(g1, dn)| = q1 / T1: one division, by
      // squares (as at the start: the roots beside it)
      const double av1 = dg1 * t11 + dg2 * t12;
      const double Q1 = av1 * av1 + dn * dn * T1sq, q1 = std::sqrt(Q1);
      const double Q1s = zero ? 1.0 : Q1, q1s = zero ? 1.0 : q1, p1 = T1sq * Q1s;
      const bool p1_ok = (p1 >= DBL_MIN) & (p1 <= DBL_MAX);
      ok = ok & p1_ok;
      const double r1 = 1.0 / (p1_ok ? p1 : 1.0);
      const double inv_T1 = T1 * (r1 * Q1s);  // T1 / T1sq
      f1 = t11 * inv_T1; f2 = t12 * inv_T1;
      g1 = av1 * inv_T1;
      w1 = weights(g1, dn, T1 * q1s * (r1 * T1sq));  // T1 / q1 = T1 q1 / Q1
    }
    Eval ev1;
    eval13(c, E1, L1, K1, dil, w1.pg, w1.mg, w1.pu, w1.mu, ev1);
    sn = s + 0.5 * (ev0.dsigma + ev1.dsigma);
    const double err_s = std::fabs(0.5 * (ev1.dsigma - ev0.dsigma));
    double err_t, Tn;
    if constexpr (!D3) {
      tpn = T + 0.5 * (ev0.dtau + ev1.dtau);
      Tn = tpn;
      err_t = std::fabs(0.5 * (ev1.dtau - ev0.dtau));
    } else {
      const double r11 = f1 * ev1.dtau + c.G0 * (dg1 - g1 * f1), r12 = f2 * ev1.dtau + c.G0 * (dg2 - g1 * f2);
      tn1 = ts1 + 0.5 * (r01 + r11);
      tn2 = ts2 + 0.5 * (r02 + r12);
      Tn = std::sqrt(tn1 * tn1 + tn2 * tn2);
      tpn = Tn;
      const double d1 = 0.5 * (r11 - r01), d2 = 0.5 * (r12 - r02);
      err_t = std::sqrt(d1 * d1 + d2 * d2);
    }
    // error of the embedded Euler solution, the integrator's mixed norm;
    // the floor sigma_ref shrinks like (sigma/sigma_ref)^n below it
    const double kmax = (K0 > K1 ? K0 : K1) * c.inv_sigma_ref_n;
    const double fl = c.stress_scale * (kmax < 1.0 ? kmax : 1.0);
    const double sc_t = tol_scale(tol, fl, T, Tn), sc_s = tol_scale(tol, fl, s, sn);
    same_zone = same_zone & ((Tn >= c.tc * sn) == dil);
    ok = ok & (sn >= DBL_MIN) & (sn <= DBL_MAX) & (tpn >= 0.0) & (Tn < c.t * sn) & same_zone;
    const bool e1_ok = (err_t <= sc_t) & (err_s <= sc_s);
    // the larger of the two ratios, without a division: w / (sc_t sc_s)
    const double wt = err_t * sc_s, ws = err_s * sc_t, w = wt > ws ? wt : ws, P = sc_t * sc_s;
    split = !fit ? contact_split16
                 : (w <= substep_error_ratio(2) * P ? contact_split2
                    : (w <= substep_error_ratio(4) * P ? contact_split4
                       : (w <= substep_error_ratio(8) * P ? contact_split8
                          : (w <= substep_error_ratio(16) * P ? contact_split16 : contact_split64))));
    fit = fit & e1_ok;
    if constexpr (Opts::tangent) { jac(ev0, 0.5); jac(ev1, 0.5); }
  } else {
    if constexpr (Opts::tangent) jac(ev0, 1.0);
  }
  const double un = u + dn, gn1 = gamma1 + dg1, gn2 = D3 ? gamma2 + dg2 : 0.0;
  const bool ok_but_size = ok;
  ok = ok & fit & (std::fabs(un) <= DBL_MAX) & (std::fabs(gn1) <= DBL_MAX) & (std::fabs(gn2) <= DBL_MAX) &
       (std::fabs(tpn) <= DBL_MAX);
  if constexpr (!D3) {
    tau1 = ok ? e1 * tpn : ts1;
  } else {
    tau1 = ok ? tn1 : ts1;
    tau2 = ok ? tn2 : ts2;
    gamma2 = ok ? gn2 : gamma2;
  }
  sigma = ok ? sn : s;
  u = ok ? un : u;
  gamma1 = ok ? gn1 : gamma1;
  if constexpr (Opts::tangent) {
    // physical frame: dtau = o dtau', dg' = o dg
    J[1] *= e1; J[2] *= e1;
  }
  const ContactCode refused = Opts::error_estimate && start_ok && same_zone ? contact_split64 : contact_refused;
  return zero ? contact_zero : (ok ? contact_done : (ok_but_size ? split : refused));
}

// M equal explicit substeps of one contact (M = 1: the one step), taken
// only if every one is: a larger increment in pieces the one-step estimate
// accepts, before the contact goes to the scalar integrator. u and gamma
// end at the start plus the increment (M a power of 2: d/M is exact).
template <class Opts, bool D3, int M>
INFILLJOINT_INLINE ContactCode explicit_substeps(const ExplicitConstants &c, double tol, double &tau1,
                                                   double &tau2, double &sigma, double &u, double &gamma1,
                                                   double &gamma2, double opening, double dg1, double dg2,
                                                   double dn, double (&J)[4]) noexcept {
  if constexpr (M == 1) {
    return explicit_contact<Opts, D3>(c, tol, tau1, tau2, sigma, u, gamma1, gamma2, opening, dg1, dg2, dn, J);
  } else {
    static_assert((M & (M - 1)) == 0, "M must be a power of 2");
    constexpr double h = 1.0 / M;
    double a = tau1, b = tau2, s = sigma, uu = u, g1 = gamma1, g2 = gamma2;
    ContactCode bad = 0;
    for (int k = 0; k < M; ++k)
      bad |= explicit_contact<Opts, D3>(c, tol, a, b, s, uu, g1, g2, opening, h * dg1, h * dg2, h * dn, J);
    const bool ok = bad == 0;
    tau1 = ok ? a : tau1;
    if constexpr (D3) {
      tau2 = ok ? b : tau2;
      gamma2 = ok ? gamma2 + dg2 : gamma2;
    }
    sigma = ok ? s : sigma;
    u = ok ? u + dn : u;
    gamma1 = ok ? gamma1 + dg1 : gamma1;
    return ok ? contact_done : contact_refused;
  }
}

}  // namespace detail
}  // namespace infilljoint
