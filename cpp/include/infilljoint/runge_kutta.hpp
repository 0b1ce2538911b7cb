// Embedded explicit Runge-Kutta pairs used by the finite-increment integrator.
// The coefficients are the published ones (Dormand & Prince 1980; Bogacki &
// Shampine 1989; Heun/Euler). Each pair propagates its higher-order solution
// (local extrapolation) and estimates the error from the lower-order one.
#pragma once

namespace infilljoint {

// Heun-Euler 2(1): two evaluations; the cheapest error-controlled step, the
// fast path of hosts with small increments.
struct HeunEuler21 {
  static constexpr int stages = 2;
  static constexpr int error_order = 1;  // order of the embedded estimate
  static constexpr bool fsal = false;
  static constexpr double c[stages] = {0.0, 1.0};
  static constexpr double a[stages][stages] = {{0, 0}, {1.0, 0}};
  static constexpr double b[stages] = {0.5, 0.5};
  static constexpr double e[stages] = {-0.5, 0.5};  // b - b_hat
};

// Bogacki-Shampine 3(2), first same as last: three new evaluations a step.
struct BogackiShampine32 {
  static constexpr int stages = 4;
  static constexpr int error_order = 2;
  static constexpr bool fsal = true;
  static constexpr double c[stages] = {0.0, 0.5, 0.75, 1.0};
  static constexpr double a[stages][stages] = {
      {0, 0, 0, 0}, {0.5, 0, 0, 0}, {0, 0.75, 0, 0}, {2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0, 0}};
  static constexpr double b[stages] = {2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0, 0.0};
  static constexpr double e[stages] = {-5.0 / 72.0, 1.0 / 12.0, 1.0 / 9.0, -1.0 / 8.0};
};

// Dormand-Prince 5(4), first same as last: six new evaluations a step.
struct DormandPrince54 {
  static constexpr int stages = 7;
  static constexpr int error_order = 4;
  static constexpr bool fsal = true;
  static constexpr double c[stages] = {0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0, 1.0};
  static constexpr double a[stages][stages] = {
      {0, 0, 0, 0, 0, 0, 0},
      {0.2, 0, 0, 0, 0, 0, 0},
      {3.0 / 40.0, 9.0 / 40.0, 0, 0, 0, 0, 0},
      {44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0, 0, 0, 0},
      {19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0, 0, 0},
      {9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0, 0},
      {35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0}};
  static constexpr double b[stages] = {35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0,
                                       -2187.0 / 6784.0, 11.0 / 84.0, 0.0};
  static constexpr double e[stages] = {71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0,
                                       -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0};
};

// One step of pair T for dz/dp = rate(z) from z0 with step h. k[0] must hold
// rate(z0). Writes the solution z1 and the error estimate err; with FSAL the
// last stage k[stages-1] is rate(z1). Returns false if a rate was non-finite.
template <class T, class Vec, class Rate>
bool rk_step(Rate &&rate, const Vec &z0, Vec (&k)[T::stages], double h, Vec &z1, Vec &err) {
  for (int i = 1; i < T::stages; ++i) {
    Vec zi = z0;
    for (int j = 0; j < i; ++j)
      if (T::a[i][j] != 0.0) zi += (h * T::a[i][j]) * k[j];
    if (!rate(zi, k[i])) return false;
  }
  z1 = z0;
  err.setZero();
  for (int j = 0; j < T::stages; ++j) {
    if (T::b[j] != 0.0) z1 += (h * T::b[j]) * k[j];
    if (T::e[j] != 0.0) err += (h * T::e[j]) * k[j];
  }
  return true;  // with FSAL a[stages-1] == b, so k[stages-1] is rate(z1)
}

}  // namespace infilljoint
