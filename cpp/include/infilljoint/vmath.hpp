// Vector math of the batch kernels: exp and log as branch-free polynomials
// (about 1 ulp), so that loops calling them vectorize without libmvec and
// without -ffast-math.
#pragma once

#include <cstdint>
#include <cstring>

#if defined(__GNUC__) || defined(__clang__)
#define INFILLJOINT_INLINE inline __attribute__((always_inline))
#define INFILLJOINT_LAMBDA_INLINE __attribute__((always_inline))
#define INFILLJOINT_NOINLINE __attribute__((noinline))
#else
#define INFILLJOINT_NOINLINE
#define INFILLJOINT_INLINE inline
#define INFILLJOINT_LAMBDA_INLINE
#endif

namespace infilljoint {

namespace vmath {

INFILLJOINT_INLINE double from_bits(std::uint64_t b) noexcept { double d; std::memcpy(&d, &b, sizeof d); return d; }
INFILLJOINT_INLINE std::uint64_t to_bits(double d) noexcept { std::uint64_t b; std::memcpy(&b, &d, sizeof b); return b; }

// exp(x) for x in [-708, 709] (clamped outside), about 1 ulp: x = k ln2 + r,
// |r| <= ln2/2, Taylor polynomial of degree 13 in r, 2^k from the bits.
// Branch-free so that loops calling it vectorize.
INFILLJOINT_INLINE double exp(double x) noexcept {
  x = x < -708.0 ? -708.0 : x;
  x = x > 709.0 ? 709.0 : x;
  constexpr double shifter = 6755399441055744.0;  // 1.5 * 2^52: adding it rounds to an integer
  constexpr double log2e = 1.4426950408889634074;
  constexpr double ln2_hi = 6.93147180369123816490e-01, ln2_lo = 1.90821492927058770002e-10;
  double kd = x * log2e + shifter;
  const std::uint64_t kb = to_bits(kd);
  kd -= shifter;
  const double r = (x - kd * ln2_hi) - kd * ln2_lo;
  // Taylor polynomial 1 + r + r^2 q(r), q with the coefficients 1/k!,
  // k = 2..13, in Estrin's scheme: pairs, then pairs of pairs in r^2, r^4,
  // r^8 -- a dependency chain of about 6 multiply-adds instead of Horner's
  // 13: one contact per call is bound by the latency of this chain, the
  // batch by its throughput (the same operation count). 1 + r last keeps
  // the rounding of Horner's form.
  const double r2 = r * r, r4 = r2 * r2, r8 = r4 * r4;
  const double c23 = 0.5 + r * (1.0 / 6.0), c45 = 1.0 / 24.0 + r * (1.0 / 120.0);
  const double c67 = 1.0 / 720.0 + r * (1.0 / 5040.0), c89 = 1.0 / 40320.0 + r * (1.0 / 362880.0);
  const double cab = 1.0 / 3628800.0 + r * (1.0 / 39916800.0), ccd = 1.0 / 479001600.0 + r * (1.0 / 6227020800.0);
  const double q = (c23 + r2 * c45) + r4 * (c67 + r2 * c89) + r8 * (cab + r2 * ccd);
  const double p = 1.0 + (r + r2 * q);
  // the low bits of kb hold k (two's complement); 2^k has biased exponent k + 1023
  const std::uint64_t scale = (kb - to_bits(shifter) + 1023u) << 52;
  return p * from_bits(scale);
}

// log(x) for finite normal x > 0, about 1 ulp: x = 2^e m with m in
// [sqrt(1/2), sqrt(2)), log m = 2 atanh(s), s = (m-1)/(m+1), |s| < 0.172.
// log in two parts so that a caller can share the one division with others:
// log_split gives m in [sqrt(1/2), sqrt(2)) and e with x = 2^e m;
// log_join(m, e, 1/(m+1)) finishes it.
INFILLJOINT_INLINE void log_split(double x, double &m, double &e) noexcept {
  const std::uint64_t b = to_bits(x);
  constexpr std::uint64_t sqrt_half_bits = 0x3fe6a09e667f3bcdull, off = std::uint64_t(1024) << 52;
  const std::uint64_t eo = (b - sqrt_half_bits + off) >> 52;
  m = from_bits(b + off - (eo << 52));
  constexpr double shifter = 6755399441055744.0;
  e = (from_bits(eo + to_bits(shifter)) - shifter) - 1024.0;
}
INFILLJOINT_INLINE double log_join(double m, double e, double inv_m_plus_1) noexcept {
  const double s = (m - 1.0) * inv_m_plus_1, s2 = s * s;
  // sum of s2^k / (2k + 3), k = 0..9, in Estrin's scheme (as exp above)
  const double s4 = s2 * s2, s8 = s4 * s4;
  const double p01 = 1.0 / 3.0 + s2 * (1.0 / 5.0), p23 = 1.0 / 7.0 + s2 * (1.0 / 9.0);
  const double p45 = 1.0 / 11.0 + s2 * (1.0 / 13.0), p67 = 1.0 / 15.0 + s2 * (1.0 / 17.0);
  const double p89 = 1.0 / 19.0 + s2 * (1.0 / 21.0);
  const double p = (p01 + s4 * p23) + s8 * ((p45 + s4 * p67) + s8 * p89);
  const double log_m = 2.0 * s + 2.0 * s * s2 * p;
  constexpr double ln2_hi = 6.93147180369123816490e-01, ln2_lo = 1.90821492927058770002e-10;
  return e * ln2_hi + (e * ln2_lo + log_m);
}

}  // namespace vmath

}  // namespace infilljoint
