// The explicit fast path of the batch update, 2D and 3D, over structure of
// arrays and over arrays of states (the C ABI layout), and the same path for
// one contact per call. Each contact takes one Heun-Euler step
// (explicit_contact.hpp) whose embedded error estimate decides; a contact
// refused only for the size of its step is taken in the 2, 4, 8 or 16 equal
// explicit substeps its estimate predicts; one that needs more, whose
// predicted substeps fail, or whose one step crosses the line or tau = 0
// at its end point tries 64 substeps; the contacts left -- the substeps
// fail too (a crossing inside the increment), a step crosses x =
// tan(phi_c), the joint is open, sigma = 0, or the state is on the
// Mohr-Coulomb line -- take the full scalar step (step, step3d;
// docs/performance.md).
//
// The work is done chunk by chunk (for_each_chunk): a chunk's contacts are
// seen as structure of arrays (in place, or gathered from the states into
// stack buffers and scattered back), stepped by one plain branch-free loop
// that the compiler vectorizes, and those to be substepped are gathered
// again by their predicted count. The kernels are header templates without global state:
// the same source is compiled for each instruction set.
//
// No -ffast-math is needed or wanted: the kernel uses its own polynomial
// exp/log (vmath.hpp) so that it vectorizes without libmvec, and every NaN or
// infinity fails a comparison and goes to the scalar path, which returns its
// documented code. To vectorize (GCC 12; check with -fopt-info-vec):
//   - an OpenMP simd loop: -fopenmp, or -fopenmp-simd -DINFILLJOINT_OPENMP_SIMD
//     (no runtime);
//   - -fno-math-errno (std::sqrt without the errno branch);
//   - AVX-512 (-march=native here), or AVX2 with -fno-trapping-math (the
//     selects then become blends; without it GCC keeps branches around
//     floating-point ops it may not speculate). Neither changes NaN/inf
//     semantics. Plain SSE2 (the x86-64 baseline) does not vectorize it.
// Without them the loop still works, 5-10x slower. With -ffp-contract=off
// (the library's flags) the vectorized loop and the single-contact call
// give the same bits.
#pragma once

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "batch.hpp"
#include "explicit_contact.hpp"
#include "integrator.hpp"
#include "joint3d.hpp"

namespace infilljoint {

namespace detail {

constexpr std::size_t explicit_chunk_size = 256;

// How many contacts GCC takes per vector iteration of explicit_chunk: the
// vector width of its narrowest store, the per-contact code (one vector of
// codes per iteration). Each double of a contact then takes
// (contacts per iteration) / (doubles per vector) registers, and the step
// has tens of live values: too many contacts per iteration and they spill.
// Measured (explicit_chunk alone, 4096 contacts in L2, CPU time, GCC 12):
//   AVX2 (16 ymm, Zen 3): 8-bit codes (32 contacts per iteration) 42 ns,
//     16-bit 27, 32-bit 20.3, 64-bit 29.5 ns per contact (2D; 3D 51 ->
//     29 ns from 8 to 32 bits): 32 bits, two ymm per double;
//   AVX-512 (32 zmm): 8-bit codes, 64 per iteration, were the fastest (an
//     earlier measurement on an AVX-512 machine), kept.
// The substep passes run a few gathered contacts padded to 8: their codes
// give 8 per iteration (64-bit with AVX-512, 32-bit with AVX2).
// INFILLJOINT_KERNEL_VECTOR_BITS: set by each build of cpp/src/batch_kernels.cpp
// (whose target pragma does not define __AVX512F__); else from the flags.
#if defined(INFILLJOINT_KERNEL_VECTOR_BITS)
constexpr int kernel_vector_bits = INFILLJOINT_KERNEL_VECTOR_BITS;
#elif defined(__AVX512F__)
constexpr int kernel_vector_bits = 512;
#else
constexpr int kernel_vector_bits = 256;
#endif
using ChunkCode = std::conditional_t<(kernel_vector_bits >= 512), unsigned char, std::uint32_t>;
using PassCode = std::conditional_t<(kernel_vector_bits >= 512), ContactCode, std::uint32_t>;

// The explicit step of n <= chunk contacts in place; need[i] receives
// contact_done, contact_zero, or (state unchanged) contact_refused or the
// predicted substeps contact_split*.
// 2D: tau2, gamma2, dgamma2 are not used (may be null). opening is read iff
// Opts::opening (null: no opening); t0..t3 written iff Opts::tangent.
// (Kept out of line: inlined into its caller, GCC no longer if-converts the
// loop for AVX2 and SSE; one call per 256 contacts costs nothing.)
//
// CodeT: ChunkCode for the one-step pass over a whole chunk, PassCode for
// the substep passes over a few gathered contacts (8 per iteration: fewer
// would be left to the scalar remainder loop); see ChunkCode above.
template <class Opts, bool D3, class CodeT>
INFILLJOINT_NOINLINE void explicit_chunk(const ExplicitConstants &c, double tol, std::size_t n,
                                         double *__restrict tau1, double *__restrict tau2, double *__restrict sigma,
                                         double *__restrict u, double *__restrict gamma1,
                                         double *__restrict gamma2, const double *__restrict opening,
                                         const double *__restrict dgamma1, const double *__restrict dgamma2,
                                         const double *__restrict du, double *__restrict t0,
                                         double *__restrict t1, double *__restrict t2, double *__restrict t3,
                                         CodeT *__restrict need) noexcept {
  static const double no_opening[explicit_chunk_size] = {};
  if (!opening) opening = no_opening;
#if defined(_OPENMP) || defined(INFILLJOINT_OPENMP_SIMD)
#pragma omp simd
#endif
  for (std::size_t i = 0; i < n; ++i) {
    double a = tau1[i], b = 0.0, s = sigma[i], uu = u[i], g1 = gamma1[i], g2 = 0.0, d2 = 0.0;
    if constexpr (D3) { b = tau2[i]; g2 = gamma2[i]; d2 = dgamma2[i]; }
    double J[4];
    const double op = Opts::opening ? opening[i] : 0.0;
    // flags only: reductions inside the simd loop keep GCC from vectorizing
    // it without AVX-512; they are counted by the caller
    need[i] = static_cast<CodeT>(explicit_contact<Opts, D3>(c, tol, a, b, s, uu, g1, g2, op, dgamma1[i], d2, du[i], J));
    tau1[i] = a; sigma[i] = s; u[i] = uu; gamma1[i] = g1;
    if constexpr (D3) { tau2[i] = b; gamma2[i] = g2; }
    if constexpr (Opts::tangent) { t0[i] = J[0]; t1[i] = J[1]; t2[i] = J[2]; t3[i] = J[3]; }
  }
}

// One chunk's contacts as structure of arrays (into the host's arrays, or
// into a chunk's stack buffers). 2D: tau2, gamma2, dgamma2 null.
struct ChunkView {
  double *tau1, *tau2, *sigma, *u, *gamma1, *gamma2, *opening;
  const double *dgamma1, *dgamma2, *du;
};

// Marks a contact the substeps took (its tangent and flags as a fallback's).
constexpr unsigned char contact_substepped = 3;

// The contacts of a chunk predicted to need M substeps (need == code)
// gathered and stepped M times on the increment / M (as explicit_substeps
// does it for one contact); those taken put back (need =
// contact_substepped), the others marked `failed`.
template <class Opts, bool D3, int M>
void substep_pass(const ExplicitConstants &c, double tol, std::size_t len, const ChunkView &v,
                  unsigned char *need, unsigned char code, unsigned char failed) noexcept {
  using O = BatchOptions<Opts::error_estimate, Opts::substepping, false, Opts::opening>;
  constexpr std::size_t C = explicit_chunk_size;
  constexpr double h = 1.0 / M;
  unsigned short idx[C];
  std::size_t k = 0;
  for (std::size_t j = 0; j < len; ++j)
    if (need[j] == code) idx[k++] = static_cast<unsigned short>(j);
  if (k == 0) return;
  double a[C], b[C], s[C], uu[C], g1[C], g2[C], op[C], d1[C], d2[C], dn[C];
  PassCode nd[C], bad[C];
  for (std::size_t q = 0; q < k; ++q) {
    const std::size_t j = idx[q];
    a[q] = v.tau1[j]; s[q] = v.sigma[j]; uu[q] = v.u[j]; g1[q] = v.gamma1[j];
    op[q] = v.opening ? v.opening[j] : 0.0;
    d1[q] = h * v.dgamma1[j]; dn[q] = h * v.du[j];
    if constexpr (D3) { b[q] = v.tau2[j]; g2[q] = v.gamma2[j]; d2[q] = h * v.dgamma2[j]; }
    bad[q] = 0;
  }
  // Copies of the last contact up to a multiple of the widest vector (8
  // doubles): the loop then runs no scalar remainder, which would cost more
  // than the vector iterations for the few contacts of a pass.
  constexpr std::size_t lanes = 8;
  const std::size_t kp = (k + lanes - 1) / lanes * lanes;
  for (std::size_t q = k; q < kp; ++q) {
    a[q] = a[k - 1]; s[q] = s[k - 1]; uu[q] = uu[k - 1]; g1[q] = g1[k - 1]; op[q] = op[k - 1];
    d1[q] = d1[k - 1]; dn[q] = dn[k - 1];
    if constexpr (D3) { b[q] = b[k - 1]; g2[q] = g2[k - 1]; d2[q] = d2[k - 1]; }
  }
  for (int step = 0; step < M; ++step) {
    explicit_chunk<O, D3, PassCode>(c, tol, kp, a, b, s, uu, g1, g2, op, d1, d2, dn, nullptr, nullptr, nullptr, nullptr, nd);
    for (std::size_t q = 0; q < k; ++q) bad[q] |= nd[q];
  }
  for (std::size_t q = 0; q < k; ++q) {
    const std::size_t j = idx[q];
    if (bad[q] != 0) { need[j] = failed; continue; }
    v.tau1[j] = a[q]; v.sigma[j] = s[q]; v.u[j] += v.du[j]; v.gamma1[j] += v.dgamma1[j];
    if constexpr (D3) { v.tau2[j] = b[q]; v.gamma2[j] += v.dgamma2[j]; }
    need[j] = contact_substepped;
  }
}

// Tangent of eq. 13 at a state for direction (dgamma, du) with the moduli
// frozen there (for the contacts that took the scalar path); the mean of
// P+ and P- for a zero increment.
inline void tangent_at(const Model &m, double tau, double sigma, double dgamma, double du, double J[4]) noexcept {
  const ModuliPair P = moduli(m, tau, sigma);
  const double n2 = dgamma * dgamma + du * du;
  if (!(n2 > 0.0)) {
    for (int k = 0; k < 4; ++k) J[k] = 0.5 * (P.plus(k / 2, k % 2) + P.minus(k / 2, k % 2));
    return;
  }
  // scaled by a power of two (exact) where |d|^3 would under- or overflow (as explicit_contact)
  const double mag = std::fabs(dgamma) + std::fabs(du);
  const double sk = mag < 0x1p-300 ? 0x1p+300 : (mag > 0x1p+300 ? 0x1p-300 : 1.0);
  const double g = dgamma * sk, v = du * sk, nk2 = sk == 1.0 ? n2 : g * g + v * v;
  const double n = std::sqrt(nk2), in3 = 1.0 / (nk2 * n);
  // d(d_j^2/|d|)/d d_k
  const double A[2][2] = {{g * (g * g + 2.0 * v * v) * in3, -g * g * v * in3},
                          {-v * v * g * in3, v * (v * v + 2.0 * g * g) * in3}};
  for (int r = 0; r < 2; ++r)
    for (int k = 0; k < 2; ++k) {
      double v = 0.5 * (P.plus(r, k) + P.minus(r, k));
      for (int j = 0; j < 2; ++j) v += 0.5 * (P.plus(r, j) - P.minus(r, j)) * A[j][k];
      J[2 * r + k] = v;
    }
}

using infilljoint::check_tolerance;

// A slide check_state accepts. The explicit kernel does not read the slide;
// a state whose slide is not admissible goes to the scalar step, which
// refuses it (NaN sigma in the gathered copy: every kernel test fails).
inline bool slide_ok(double slide) noexcept { return slide >= 0.0 && slide <= DBL_MAX; }

// A zero increment at a closed state strictly below the line (every field
// finite, the slide admissible, sigma normal, the paper's relation): what the scalar step does
// there without the integrator, which takes about ten explicit steps' time
// to find that nothing moves (5 % zero increments in bench_host made a
// third of the cost of ij_step3d). advance() checks such a state (it is inside the
// line: unchanged), selects a mode that is not the line's (zero_line_factor)
// and restores every field (gamma too), so the flags are cleared;
// advance3d() then adds the increment to gamma1, gamma2 (-0 + 0 is +0).
// False: not such a case, the scalar step decides.
inline bool zero_increment_inside(const Model &m, double T2, double sigma, double rest) noexcept {
  const ExplicitConstants &c = m.explicit_constants;
  const double lim = c.zero_line_factor * c.t * sigma;  // lim^2 may overflow: then T2 < it
  return !c.scalar_only && sigma >= DBL_MIN && sigma <= DBL_MAX && std::isfinite(rest) && T2 < lim * lim;
}
inline bool zero_increment(const Model &m, State &s, double dgamma, double du, double tol) noexcept {
  // rest: NaN if u or gamma is not finite
  const double rest = s.u * 0.0 + s.gamma * 0.0;
  if (!(dgamma == 0.0 && du == 0.0 && s.opening == 0.0 && slide_ok(s.slide) && check_tolerance(tol) == Status::ok &&
        zero_increment_inside(m, s.tau * s.tau, s.sigma, rest)))
    return false;
  s.flags = 0;
  return true;
}
inline bool zero_increment(const Model &m, State3D &s, double dgamma1, double dgamma2, double du,
                           double tol) noexcept {
  const double rest = s.u * 0.0 + s.gamma1 * 0.0 + s.gamma2 * 0.0;
  if (!(dgamma1 == 0.0 && dgamma2 == 0.0 && du == 0.0 && s.opening == 0.0 && slide_ok(s.slide) &&
        check_tolerance(tol) == Status::ok && zero_increment_inside(m, s.tau1 * s.tau1 + s.tau2 * s.tau2, s.sigma, rest)))
    return false;
  s.gamma1 += dgamma1;
  s.gamma2 += dgamma2;
  s.flags = 0;
  return true;
}

// The scalar path of one contact the explicit step left (s updated on
// success). Out of line, as explicit_retry: inlined into a single-contact
// call it took the registers of the explicit step.
template <class Opts, class Fallback>
INFILLJOINT_NOINLINE Status fallback_one(const Model &m, State &s, double dgamma, double du, double tol) {
  if constexpr (Opts::substepping) {
    if (zero_increment(m, s, dgamma, du, tol)) return Status::ok;
    return step<Fallback>(m, s, dgamma, du, tol, nullptr, host_evaluations(m));
  } else {
    // No substepping compiled in: the inputs are still checked so that a bad
    // contact gets its documented code; a good one is refused (budget of one).
    if (!std::isfinite(dgamma) || !std::isfinite(du)) return Status::non_finite_input;
    State chk = s;
    const Status cs = check_state(m, chk);
    return cs != Status::ok ? cs : Status::too_many_substeps;
  }
}

// First failure by contact index, merged across threads.
// Warnings (a positive code: the contact advanced) do not hide failures:
// the result is the first failure, else tolerance_not_met if any contact
// had it, else ok.
struct FirstFailure {
  std::size_t index = static_cast<std::size_t>(-1);
  Status code = Status::ok;
  bool warned = false;
  void offer(std::size_t i, Status st) {
    if (failed(st)) {
      if (i < index) { index = i; code = st; }
    } else if (st != Status::ok) {
      warned = true;
    }
  }
  Status result() const { return code != Status::ok ? code : (warned ? Status::tolerance_not_met : Status::ok); }
};

// A call refused as a whole (tolerance, missing array): every contact gets
// the code, so that no status is left unwritten.
inline Status refuse_all(std::size_t n, int *status, Status st) noexcept {
  if (status) std::fill(status, status + n, static_cast<int>(st));
  return st;
}

// The scalar 3D path of one contact (s updated on success).
template <class Opts>
INFILLJOINT_NOINLINE Status fallback_one(const Model &m, State3D &s, double dgamma1, double dgamma2, double du,
                                         double tol) {
  if constexpr (Opts::substepping) {
    if (zero_increment(m, s, dgamma1, dgamma2, du, tol)) return Status::ok;
    return step3d(m, s, dgamma1, dgamma2, du, tol, nullptr, host_evaluations(m));
  } else {
    if (!std::isfinite(dgamma1) || !std::isfinite(dgamma2) || !std::isfinite(du)) return Status::non_finite_input;
    State3D chk = s;
    const Status cs = check_state(m, chk);
    return cs != Status::ok ? cs : Status::too_many_substeps;
  }
}

// The one chunk driver: splits [0, n) into chunks (over OpenMP threads if
// threads > 1 and compiled with OpenMP) and calls body(i0, len, first) for
// each; body returns its (fallbacks, skipped) counts and offers its
// failures to `first`. Returns the first failure by contact index.
struct ChunkCounts {
  std::size_t fallbacks = 0, skipped = 0, substepped = 0;
};
template <class Body>
Status for_each_chunk(std::size_t n, int threads, BatchStats *stats, Body &&body) {
  constexpr std::size_t C = explicit_chunk_size;
  const std::ptrdiff_t chunks = static_cast<std::ptrdiff_t>((n + C - 1) / C);
  FirstFailure first;
  std::size_t n_fallback = 0, n_skipped = 0, n_sub = 0;
  static_cast<void>(threads);
#if defined(_OPENMP)
#pragma omp parallel for schedule(static) num_threads(threads > 0 ? threads : 1) if (threads > 1) \
    reduction(+ : n_fallback, n_skipped, n_sub)
#endif
  for (std::ptrdiff_t ch = 0; ch < chunks; ++ch) {
    const std::size_t i0 = static_cast<std::size_t>(ch) * C;
    const ChunkCounts k = body(i0, std::min(C, n - i0), first);
    n_fallback += k.fallbacks;
    n_skipped += k.skipped;
    n_sub += k.substepped;
  }
  if (stats) {
    stats->fallbacks += n_fallback;
    stats->skipped += n_skipped;
    stats->substepped += n_sub;
    stats->explicit_steps += n - n_fallback - n_skipped;
  }
  return first.result();
}

// One chunk through the explicit path: the one step over the view, the
// substep passes, then scalar(j) for each contact still refused (it returns
// the status and writes the state back). need[j] tells the caller what
// happened to each contact (contact_done, _substepped, _refused, _zero).
// (maybe-uninitialized: see explicit_batch below)
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
template <class Opts, bool D3, class Scalar>
ChunkCounts explicit_chunk_path(const ExplicitConstants &c, double tol, std::size_t i0, std::size_t len,
                                const ChunkView &v, double *const *t, unsigned char *need, int *status,
                                FirstFailure &first, Scalar &&scalar) {
  if (c.scalar_only) {  // an extension of the relation is on: the kernel has the paper's moduli only
    for (std::size_t j = 0; j < len; ++j) {
      const bool zero = v.dgamma1[j] == 0.0 && (!D3 || v.dgamma2[j] == 0.0) && v.du[j] == 0.0;
      need[j] = zero ? contact_zero : contact_refused;  // both to scalar() below
    }
  } else {
    ChunkCode code[explicit_chunk_size];
    explicit_chunk<Opts, D3, ChunkCode>(c, tol, len, v.tau1, v.tau2, v.sigma, v.u, v.gamma1, v.gamma2, v.opening,
                                        v.dgamma1, v.dgamma2, v.du, t[0], t[1], t[2], t[3], code);
    for (std::size_t j = 0; j < len; ++j) need[j] = static_cast<unsigned char>(code[j]);
  }
  ChunkCounts k;
  std::size_t refused = 0, split = 0;
  for (std::size_t j = 0; j < len; ++j) {
    refused += need[j] == contact_refused ? 1 : 0;
    split += need[j] >= contact_split2 ? 1 : 0;
    k.skipped += need[j] == contact_zero ? 1 : 0;
  }
  if (status) std::fill(status + i0, status + i0 + len, 0);
  if (refused + split + k.skipped == 0) return k;
  if constexpr (Opts::substepping) {
    if (split) {
      // (the order of explicit_one: predicted, then the 64, then scalar)
      substep_pass<Opts, D3, 2>(c, tol, len, v, need, contact_split2, contact_split64);
      substep_pass<Opts, D3, 4>(c, tol, len, v, need, contact_split4, contact_split64);
      substep_pass<Opts, D3, 8>(c, tol, len, v, need, contact_split8, contact_split64);
      substep_pass<Opts, D3, 16>(c, tol, len, v, need, contact_split16, contact_split64);
      substep_pass<Opts, D3, rescue_substeps>(c, tol, len, v, need, contact_split64, contact_refused);
    }
  }
  for (std::size_t j = 0; j < len; ++j) {
    // whatever no pass took goes to the scalar step (never left unstepped)
    const bool taken = need[j] == contact_done || need[j] == contact_zero || need[j] == contact_substepped;
    need[j] = taken ? need[j] : static_cast<unsigned char>(contact_refused);
    k.fallbacks += taken ? 0 : 1;
  }
  k.substepped = refused + split - k.fallbacks;
  // Zero increments take scalar() too, as one call does: it checks the
  // state and sets the flags (batch = single, bit for bit).
  for (std::size_t j = 0; j < len && (k.fallbacks || k.skipped); ++j) {
    if (need[j] != contact_refused && need[j] != contact_zero) continue;
    const Status st = scalar(j);
    if (status) status[i0 + j] = static_cast<int>(st);
    if (st != Status::ok) {
#if defined(_OPENMP)
#pragma omp critical(infilljoint_first_failure)
#endif
      first.offer(i0 + j, st);
    }
  }
  return k;
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

}  // namespace detail

// Error-controlled explicit batch update over structure of arrays (see the
// top of this file). `threads` > 1 splits the contacts over OpenMP threads
// when compiled with OpenMP (ignored otherwise). Returns the first failure
// (ok if none); failing contacts keep their state.
template <class Opts = DefaultBatch, class Fallback = DormandPrince54>
Status explicit_batch(const Model &m, std::size_t n, const BatchArrays &a, double tol,
                      BatchStats *stats = nullptr, int threads = 1) {
  if (const Status st = detail::check_tolerance(tol); st != Status::ok) return detail::refuse_all(n, a.status, st);
  if (m.p.line_dilatancy > 0.0 && a.slide == nullptr)  // the sliding must be kept
    return detail::refuse_all(n, a.status, Status::invalid_state);
  const ExplicitConstants &c = m.explicit_constants;
  return detail::for_each_chunk(n, threads, stats, [&](std::size_t i0, std::size_t len, detail::FirstFailure &first) {
    constexpr std::size_t C = detail::explicit_chunk_size;
    double *op = Opts::opening && a.opening ? a.opening + i0 : nullptr;
    double *sl = a.slide ? a.slide + i0 : nullptr;
    double *const sg = a.sigma + i0;
    // The kernel does not read the slide: a chunk with a slide check_state
    // refuses is stepped on a copy of sigma that is NaN there (the kernel
    // refuses it, the scalar step then refuses the state with its own code,
    // as one call does), and sigma is copied back for the other contacts.
    bool bad_slide = false;
    for (std::size_t j = 0; sl && j < len; ++j) bad_slide = bad_slide || !detail::slide_ok(sl[j]);
    double sigma_copy[C];
    if (bad_slide)
      for (std::size_t j = 0; j < len; ++j) sigma_copy[j] = detail::slide_ok(sl[j]) ? sg[j] : NAN;
    const detail::ChunkView v{a.tau + i0, nullptr, bad_slide ? sigma_copy : sg, a.u + i0, a.gamma + i0, nullptr, op,
                              a.dgamma + i0, nullptr, a.du + i0};
    double *t[4] = {nullptr, nullptr, nullptr, nullptr};
    if constexpr (Opts::tangent)
      for (int k = 0; k < 4; ++k) t[k] = a.tangent[k] + i0;
    auto scalar = [&](std::size_t j) {
      State s;
      s.tau = v.tau1[j]; s.sigma = bad_slide && !detail::slide_ok(sl[j]) ? sg[j] : v.sigma[j];
      s.u = v.u[j]; s.gamma = v.gamma1[j];
      if (op) s.opening = op[j];
      if (sl) s.slide = sl[j];
      const Status st = detail::fallback_one<Opts, Fallback>(m, s, v.dgamma1[j], v.du[j], tol);
      if (!failed(st)) {
        v.tau1[j] = s.tau; v.sigma[j] = s.sigma; v.u[j] = s.u; v.gamma1[j] = s.gamma;
        if (op) op[j] = s.opening;
        if (sl) sl[j] = s.slide;
      }
      return st;
    };
    unsigned char need[C];
    const detail::ChunkCounts k = detail::explicit_chunk_path<Opts, false>(c, tol, i0, len, v, t, need, a.status, first, scalar);
    if (bad_slide)
      for (std::size_t j = 0; j < len; ++j)
        if (detail::slide_ok(sl[j])) sg[j] = sigma_copy[j];
    if constexpr (Opts::tangent) {
      // not one explicit step: the tangent at the end state, moduli frozen
      for (std::size_t j = 0; j < len; ++j) {
        if (need[j] != detail::contact_substepped && need[j] != detail::contact_refused) continue;
        double J[4];
        detail::tangent_at(m, v.tau1[j], sg[j], v.dgamma1[j], v.du[j], J);
        for (int q = 0; q < 4; ++q) t[q][j] = J[q];
      }
    }
    return k;
  });
}

// The same over an array of State (the C ABI layout): each chunk is gathered
// into structure-of-arrays buffers on the stack, stepped and scattered back
// (flags = 0: an accepted explicit step ends strictly inside the domain and
// closed); the other contacts take the scalar step in place (which sets the
// flags). The opening is always honoured (it is part of State); no tangent.
// GCC 12 cannot see that the chunk's gathered arrays are read only where the
// gather wrote them (j < len): its maybe-uninitialized warning is a false
// positive here, and filling the arrays would cost the kernel bandwidth.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
template <class Opts = DefaultBatch, class Fallback = DormandPrince54>
Status explicit_batch(const Model &m, std::size_t n, State *states, const double *dgamma, const double *du,
                      double tol, int *status, BatchStats *stats = nullptr, int threads = 1) {
  if (const Status st = detail::check_tolerance(tol); st != Status::ok) return detail::refuse_all(n, status, st);
  using O = BatchOptions<Opts::error_estimate, Opts::substepping, false, true>;
  const ExplicitConstants &c = m.explicit_constants;
  return detail::for_each_chunk(n, threads, stats, [&](std::size_t i0, std::size_t len, detail::FirstFailure &first) {
    constexpr std::size_t C = detail::explicit_chunk_size;
    double tau[C], sigma[C], u[C], gamma[C], opening[C];
    State *s = states + i0;
    for (std::size_t j = 0; j < len; ++j) {
      tau[j] = s[j].tau; u[j] = s[j].u; gamma[j] = s[j].gamma; opening[j] = s[j].opening;
      sigma[j] = detail::slide_ok(s[j].slide) ? s[j].sigma : NAN;
    }
    const detail::ChunkView v{tau, nullptr, sigma, u, gamma, nullptr, opening, dgamma + i0, nullptr, du + i0};
    double *t[4] = {nullptr, nullptr, nullptr, nullptr};
    auto scalar = [&](std::size_t j) { return detail::fallback_one<O, Fallback>(m, s[j], dgamma[i0 + j], du[i0 + j], tol); };
    unsigned char need[C];
    const detail::ChunkCounts k = detail::explicit_chunk_path<O, false>(c, tol, i0, len, v, t, need, status, first, scalar);
    for (std::size_t j = 0; j < len; ++j) {
      if (need[j] != detail::contact_done && need[j] != detail::contact_substepped) continue;
      s[j].tau = tau[j]; s[j].sigma = sigma[j]; s[j].u = u[j]; s[j].gamma = gamma[j]; s[j].flags = 0;
    }
    return k;
  });
}
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

// The 3D update over structure of arrays (BatchArrays3D): the along/across
// split of joint3d.hpp, explicit where it can be, step3d where not.
template <class Opts = DefaultBatch>
Status explicit_batch3d(const Model &m, std::size_t n, const BatchArrays3D &a, double tol,
                        BatchStats *stats = nullptr, int threads = 1) {
  if (const Status st = detail::check_tolerance(tol); st != Status::ok) return detail::refuse_all(n, a.status, st);
  // The line dilatancy reads the accumulated sliding, which these arrays do
  // not carry: every contact refused (use the State3D arrays).
  if (m.p.line_dilatancy > 0.0) return detail::refuse_all(n, a.status, Status::unsupported);
  using O = BatchOptions<Opts::error_estimate, Opts::substepping, false, Opts::opening>;
  const ExplicitConstants &c = m.explicit_constants;
  return detail::for_each_chunk(n, threads, stats, [&](std::size_t i0, std::size_t len, detail::FirstFailure &first) {
    double *op = O::opening && a.opening ? a.opening + i0 : nullptr;
    const detail::ChunkView v{a.tau1 + i0, a.tau2 + i0, a.sigma + i0, a.u + i0, a.gamma1 + i0, a.gamma2 + i0, op,
                              a.dgamma1 + i0, a.dgamma2 + i0, a.du + i0};
    double *t[4] = {nullptr, nullptr, nullptr, nullptr};
    auto scalar = [&](std::size_t j) {
      State3D s;
      s.tau1 = v.tau1[j]; s.tau2 = v.tau2[j]; s.sigma = v.sigma[j]; s.u = v.u[j];
      s.gamma1 = v.gamma1[j]; s.gamma2 = v.gamma2[j];
      if (op) s.opening = op[j];
      const Status st = detail::fallback_one<O>(m, s, v.dgamma1[j], v.dgamma2[j], v.du[j], tol);
      if (!failed(st)) {
        v.tau1[j] = s.tau1; v.tau2[j] = s.tau2; v.sigma[j] = s.sigma; v.u[j] = s.u;
        v.gamma1[j] = s.gamma1; v.gamma2[j] = s.gamma2;
        if (op) op[j] = s.opening;
      }
      return st;
    };
    unsigned char need[detail::explicit_chunk_size];
    return detail::explicit_chunk_path<O, true>(c, tol, i0, len, v, t, need, a.status, first, scalar);
  });
}

// The 3D update over an array of State3D (ij_state3d, what a 3D block code
// holds): gathered and scattered chunk by chunk like the 2D one.
template <class Opts = DefaultBatch>
Status explicit_batch3d(const Model &m, std::size_t n, State3D *states, const double *dgamma1,
                        const double *dgamma2, const double *du, double tol, int *status,
                        BatchStats *stats = nullptr, int threads = 1) {
  if (const Status st = detail::check_tolerance(tol); st != Status::ok) return detail::refuse_all(n, status, st);
  using O = BatchOptions<Opts::error_estimate, Opts::substepping, false, true>;
  const ExplicitConstants &c = m.explicit_constants;
  return detail::for_each_chunk(n, threads, stats, [&](std::size_t i0, std::size_t len, detail::FirstFailure &first) {
    constexpr std::size_t C = detail::explicit_chunk_size;
    double tau1[C], tau2[C], sigma[C], u[C], gamma1[C], gamma2[C], opening[C];
    State3D *s = states + i0;
    for (std::size_t j = 0; j < len; ++j) {
      tau1[j] = s[j].tau1; tau2[j] = s[j].tau2; u[j] = s[j].u;
      sigma[j] = detail::slide_ok(s[j].slide) ? s[j].sigma : NAN;
      gamma1[j] = s[j].gamma1; gamma2[j] = s[j].gamma2; opening[j] = s[j].opening;
    }
    const detail::ChunkView v{tau1, tau2, sigma, u, gamma1, gamma2, opening, dgamma1 + i0, dgamma2 + i0, du + i0};
    double *t[4] = {nullptr, nullptr, nullptr, nullptr};
    auto scalar = [&](std::size_t j) {
      return detail::fallback_one<O>(m, s[j], dgamma1[i0 + j], dgamma2[i0 + j], du[i0 + j], tol);
    };
    unsigned char need[C];
    const detail::ChunkCounts k = detail::explicit_chunk_path<O, true>(c, tol, i0, len, v, t, need, status, first, scalar);
    for (std::size_t j = 0; j < len; ++j) {
      if (need[j] != detail::contact_done && need[j] != detail::contact_substepped) continue;
      s[j].tau1 = tau1[j]; s[j].tau2 = tau2[j]; s[j].sigma = sigma[j]; s[j].u = u[j];
      s[j].gamma1 = gamma1[j]; s[j].gamma2 = gamma2[j]; s[j].flags = 0;
    }
    return k;
  });
}

namespace detail {

// The substeps of one contact whose one step predicted them (code r):
// the predicted count, then 64; M receives the count of the last try. Out
// of line: inlined, its state kept more of the one step's values on the
// stack (SSE has 16 registers), and it is rare at explicit-size increments.
template <class Opts, bool D3>
INFILLJOINT_NOINLINE ContactCode explicit_retry(const ExplicitConstants &c, double tol, double &tau1, double &tau2,
                                                double &sigma, double &u, double &gamma1, double &gamma2,
                                                double opening, double dg1, double dg2, double dn, ContactCode r,
                                                int &M) noexcept {
  double J[4];
  auto split = [&](auto K) {
    M = decltype(K)::value;
    return explicit_substeps<Opts, D3, decltype(K)::value>(c, tol, tau1, tau2, sigma, u, gamma1, gamma2, opening,
                                                           dg1, dg2, dn, J);
  };
  switch (r) {
    case contact_split2: r = split(std::integral_constant<int, 2>{}); break;
    case contact_split4: r = split(std::integral_constant<int, 4>{}); break;
    case contact_split8: r = split(std::integral_constant<int, 8>{}); break;
    case contact_split16: r = split(std::integral_constant<int, 16>{}); break;
    default: break;
  }
  return r != contact_done ? split(std::integral_constant<int, rescue_substeps>{}) : r;
}

// One contact through the same path as a batch (the same bits): the one
// step, the predicted substeps, else scalar(). Zero increments take the scalar
// step too (it checks the state and sets the flags, as one call always did).
// taken (if not null) receives the number of explicit substeps taken (1, 2,
// 4, 8, 16 or 64), or 0 when scalar() took the contact (tangent.hpp follows the path).
// Inlined into each entry point: out of line, the call passed the state's
// fields by reference through the stack and the closure of scalar() with them.
template <class Opts, bool D3, class Scalar>
INFILLJOINT_INLINE Status explicit_one(const Model &m, double tol, double &tau1, double &tau2, double &sigma, double &u,
                    double &gamma1, double &gamma2, double opening, double dg1, double dg2, double dn,
                    std::uint32_t &flags, Scalar &&scalar, int *taken = nullptr) {
  if (const Status st = check_tolerance(tol); st != Status::ok) return st;
  const ExplicitConstants &c = m.explicit_constants;
  if (c.scalar_only) return scalar();
  double J[4];
  int M = 1;
  ContactCode r = explicit_substeps<Opts, D3, 1>(c, tol, tau1, tau2, sigma, u, gamma1, gamma2, opening, dg1, dg2, dn, J);
  if constexpr (Opts::substepping) {
    if (r >= contact_split2)  // the start is inside the explicit domain
      r = explicit_retry<Opts, D3>(c, tol, tau1, tau2, sigma, u, gamma1, gamma2, opening, dg1, dg2, dn, r, M);
  }
  if (taken) *taken = r == contact_done ? M : 0;
  if (r != contact_done) return scalar();
  flags = 0;
  return Status::ok;
}

}  // namespace detail

// One contact per call at batch speed (ij_step): the explicit path of the
// batch, the scalar step<Fallback> only where a batch would take it. No
// allocation, no setup: the constants are the model's.
template <class Opts = DefaultBatch, class Fallback = DormandPrince54>
Status explicit_step(const Model &m, State &s, double dgamma, double du, double tol) {
  using O = BatchOptions<Opts::error_estimate, Opts::substepping, false, true>;
  auto scalar = [&] { return detail::fallback_one<O, Fallback>(m, s, dgamma, du, tol); };
  if (!detail::slide_ok(s.slide)) return scalar();  // the kernel does not read it: the scalar step refuses it
  double t2 = 0.0, g2 = 0.0;
  return detail::explicit_one<O, false>(m, tol, s.tau, t2, s.sigma, s.u, s.gamma, g2, s.opening, dgamma, 0.0, du,
                                        s.flags, scalar);
}

// The same in 3D (ij_step3d, the adapter's run()).
template <class Opts = DefaultBatch>
Status explicit_step3d(const Model &m, State3D &s, double dgamma1, double dgamma2, double du, double tol) {
  using O = BatchOptions<Opts::error_estimate, Opts::substepping, false, true>;
  auto scalar = [&] { return detail::fallback_one<O>(m, s, dgamma1, dgamma2, du, tol); };
  if (!detail::slide_ok(s.slide)) return scalar();
  return detail::explicit_one<O, true>(m, tol, s.tau1, s.tau2, s.sigma, s.u, s.gamma1, s.gamma2, s.opening, dgamma1,
                                       dgamma2, du, s.flags, scalar);
}

// The entry points of hosts (the C ABI, Python), with the default options.

// Array of states: states[i] takes the increment (dgamma[i], du[i]) with
// error control; status[i] (if not null) receives its code. A failing
// contact keeps its state, the others go on; a zero increment is skipped.
// Returns the first failure (ok if none).
template <class Tableau = DormandPrince54>
Status step_batch(const Model &m, std::size_t n, State *states, const double *dgamma, const double *du,
                  double tol, int *status) {
  return explicit_batch<DefaultBatch, Tableau>(m, n, states, dgamma, du, tol, status);
}

// Structure of arrays: the same update on separate arrays (opening may be
// null: the opening of an open joint is then not kept between calls).
template <class Tableau = DormandPrince54>
Status step_batch(const Model &m, std::size_t n, double *tau, double *sigma, double *u, double *gamma,
                  double *opening, const double *dgamma, const double *du, double tol, int *status,
                  double *slide = nullptr) {
  BatchArrays a;
  a.tau = tau; a.sigma = sigma; a.u = u; a.gamma = gamma; a.opening = opening; a.slide = slide;
  a.dgamma = dgamma; a.du = du; a.status = status;
  return explicit_batch<DefaultBatch, Tableau>(m, n, a, tol);
}

// Many 3D contacts (the 3DEC-style update of a time step), as step_batch.
inline Status step3d_batch(const Model &m, std::size_t n, State3D *states, const double *dgamma1,
                           const double *dgamma2, const double *du, double tol, int *status) {
  return explicit_batch3d(m, n, states, dgamma1, dgamma2, du, tol, status);
}

// Structure of arrays in 3D (opening may be null, as in 2D).
inline Status step3d_batch(const Model &m, std::size_t n, double *tau1, double *tau2, double *sigma, double *u,
                           double *gamma1, double *gamma2, double *opening, const double *dgamma1,
                           const double *dgamma2, const double *du, double tol, int *status) {
  BatchArrays3D a;
  a.tau1 = tau1; a.tau2 = tau2; a.sigma = sigma; a.u = u; a.gamma1 = gamma1; a.gamma2 = gamma2;
  a.opening = opening; a.dgamma1 = dgamma1; a.dgamma2 = dgamma2; a.du = du; a.status = status;
  return explicit_batch3d(m, n, a, tol);
}

}  // namespace infilljoint
