// Forward-mode dual numbers over the five inputs of one rate evaluation of
// the extended relation (extended_rates.hpp): the scalar type in which the
// templates of moduli.hpp give their exact derivatives.
#pragma once

#include <Eigen/Core>
#include <cmath>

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

// The value of a dual number (moduli.hpp: primal(double)).
inline double primal(const Dual &a) { return a.v; }
// std::max(a, lo) (moduli.hpp: max_of(double, double)): lo where a < lo.
inline Dual max_of(const Dual &a, double lo) { return a.v < lo ? Dual(lo) : a; }

}  // namespace detail
}  // namespace infilljoint
