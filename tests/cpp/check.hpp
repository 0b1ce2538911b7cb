// Minimal check macros for the C++ tests (no external framework).
#pragma once

#include <cmath>
#include <cstdio>

namespace ijtest {
inline int &failures() { static int n = 0; return n; }
inline int &checks() { static int n = 0; return n; }
inline bool close(double a, double b, double rel, double abs_tol) {
  return std::fabs(a - b) <= abs_tol + rel * std::fabs(b);
}
}  // namespace ijtest

#define CHECK(cond)                                                                   \
  do {                                                                                \
    ++ijtest::checks();                                                               \
    if (!(cond)) {                                                                    \
      ++ijtest::failures();                                                           \
      std::fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond);   \
    }                                                                                 \
  } while (0)

// |a - b| <= abs_tol + rel |b|
#define CHECK_CLOSE(a, b, rel, abs_tol)                                                              \
  do {                                                                                               \
    ++ijtest::checks();                                                                              \
    const double a_ = (a), b_ = (b);                                                                 \
    if (!ijtest::close(a_, b_, (rel), (abs_tol))) {                                                  \
      ++ijtest::failures();                                                                          \
      std::fprintf(stderr, "%s:%d: CHECK_CLOSE failed: %s = %.17g vs %s = %.17g (rel %g, abs %g)\n", \
                   __FILE__, __LINE__, #a, a_, #b, b_, (double)(rel), (double)(abs_tol));            \
    }                                                                                                \
  } while (0)

#define CHECK_REPORT()                                                                      \
  (std::printf("%d checks, %d failures\n", ijtest::checks(), ijtest::failures()),           \
   ijtest::failures() == 0 ? 0 : 1)
