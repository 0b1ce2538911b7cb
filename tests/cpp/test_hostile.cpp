// Hostile input through the C ABI (docs/stability.md): every status array
// written on every return, no NaN with a success code, a bound on every
// step's work, batch = single bit for bit (zero increments included), the
// state checks of zero increments, the parameter bounds.
//
//   test_hostile              the reproducers and a short soak (~2 s)
//   test_hostile soak N [T [SEED]]  the soak with N steps over T threads (default 1)
//                             from SEED (default 2027; thread i: SEED + i); 10^7:
//                             ctest -L long, or tools/soak.sh in resumable parts
#include <cfloat>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "check.hpp"
#include "infilljoint.h"
#include "infilljoint/infilljoint.hpp"
#include "infilljoint/joint3d.hpp"

namespace {

constexpr int sentinel = 12345;

double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);  // not wall time: preemption by other processes is not the step's
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

bool same_bits(const ij_state &a, const ij_state &b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_bits(const ij_state3d &a, const ij_state3d &b) { return std::memcmp(&a, &b, sizeof a) == 0; }
// A slide the library accepts (check_state's test).
bool slide_admissible(double slide) { return slide >= 0.0 && slide <= DBL_MAX; }

// Every status of a batch call is written, also when the call is refused.
void batch_status_always_written() {
  ij_model *m = ij_model_create();
  constexpr size_t n = 5;
  ij_state s[n];
  ij_state3d s3[n];
  double dg[n], du[n];
  for (size_t i = 0; i < n; ++i) {
    ij_state_init(m, &s[i], 0.1, 1.0);
    ij_state3d_init(m, &s3[i], 0.1, 0.0, 1.0);
    dg[i] = 1e-3;
    du[i] = 0.0;
  }
  const double bad[] = {NAN, 0.0, 2.0, 1e-15, -1e-8};
  for (double tol : bad) {
    int st[n];
    for (int &c : st) c = sentinel;
    const int r = ij_step_batch(m, n, s, dg, du, tol, st);
    CHECK(r < 0);
    for (int c : st) CHECK(c == r);
    for (int &c : st) c = sentinel;
    const int r3 = ij_step3d_batch(m, n, s3, dg, dg, du, tol, st);
    CHECK(r3 < 0);
    for (int c : st) CHECK(c == r3);
    double D[4 * n];
    for (int &c : st) c = sentinel;
    const int rt = ij_step_batch_tangent(m, n, s, dg, du, tol, D, st);
    CHECK(rt < 0);
    for (int c : st) CHECK(c == rt);
  }
  int st[n];
  for (int &c : st) c = sentinel;
  CHECK(ij_step_batch(m, n, nullptr, dg, du, 1e-8, st) == IJ_E_NULL);
  for (int c : st) CHECK(c == IJ_E_NULL);
  ij_model_destroy(m);
}

// The states ij_step refuses are refused by the batches too, zero increments included.
void zero_increments_check_the_state() {
  ij_model *m = ij_model_create();
  struct Bad { double tau, sigma, u, opening; };
  const Bad bad[] = {{NAN, 1.0, 0.0, 0.0},  {0.0, -1.0, 0.0, 0.0},   {10.0, 5.0, 0.0, 0.0}, {0.0, 1.0, NAN, 0.0},
                     {0.1, 1.0, 0.0, 0.5},  {0.0, 0.0, 0.0, -1.0},   {0.0, INFINITY, 0.0, 0.0}};
  for (const Bad &b : bad) {
    ij_state s{};
    s.tau = b.tau; s.sigma = b.sigma; s.u = b.u; s.opening = b.opening;
    ij_state one = s, many = s;
    const double z = 0.0;
    const int c1 = ij_step(m, &one, 0.0, 0.0, 1e-8);
    int st = sentinel;
    const int cb = ij_step_batch(m, 1, &many, &z, &z, 1e-8, &st);
    CHECK(c1 < 0);
    CHECK(cb == c1 && st == c1);
    ij_state3d s3{};
    s3.tau1 = b.tau; s3.sigma = b.sigma; s3.u = b.u; s3.opening = b.opening;
    ij_state3d m3 = s3;
    st = sentinel;
    CHECK(ij_step3d(m, &s3, 0.0, 0.0, 0.0, 1e-8) == c1);
    CHECK(ij_step3d_batch(m, 1, &m3, &z, &z, &z, 1e-8, &st) == c1 && st == c1);
  }
  // a zero 3D step on a sliding state moves nothing (it moved tau by 1-3 ulps)
  ij_state3d s3;
  const double t = std::tan(29.0 * M_PI / 180.0);
  ij_state3d_init(m, &s3, 0.6 * t * 2.0, 0.8 * t * 2.0, 2.0);
  ij_state3d before = s3;
  CHECK(ij_step3d(m, &s3, 0.0, 0.0, 0.0, 1e-8) == IJ_OK);
  CHECK(s3.tau1 == before.tau1 && s3.tau2 == before.tau2 && s3.sigma == before.sigma);
  ij_model_destroy(m);
}

// NaN tangents with a success status: a tiny increment (|d|^-3 overflowed).
void tangents_finite() {
  ij_model *m = ij_model_create();
  const double incs[][2] = {{5e-324, 0.0}, {0.0, 5e-324}, {1e-200, -3e-201}, {-1e-110, 1e-110}, {1e200, 0.0}};
  for (const auto &d : incs) {
    ij_state s;
    ij_state_init(m, &s, 0.0, 5.0);
    double D[4] = {NAN, NAN, NAN, NAN};
    const int c = ij_step_tangent(m, &s, d[0], d[1], 1e-8, D);
    if (c >= 0)
      for (double v : D) CHECK(std::isfinite(v));
    ij_state st[2];
    ij_state_init(m, &st[0], 0.0, 5.0);
    ij_state_init(m, &st[1], 0.3, 5.0);
    const double dg[2] = {d[0], d[0]}, du[2] = {d[1], d[1]};
    double Db[8];
    int sc[2];
    const int cb = ij_step_batch_tangent(m, 2, st, dg, du, 1e-8, Db, sc);
    for (int i = 0; i < 2; ++i)
      if (sc[i] >= 0)
        for (int k = 0; k < 4; ++k) CHECK(std::isfinite(Db[4 * i + k]));
    CHECK(cb >= 0 || d[0] == 1e200);
  }
  ij_state s;
  ij_state_init(m, &s, 0.0, 5.0);
  double D[4];
  CHECK(ij_step_tangent(m, &s, 5e-324, 0.0, 1e-8, D) >= 0);
  CHECK(std::isfinite(D[0]) && std::isfinite(D[1]) && std::isfinite(D[2]) && std::isfinite(D[3]));
  // a 3D shear increment so small that its direction's derivative overflows (a soak case): the state is
  // ij_step3d's, the status says the tangent was not carried (1) and D is the mean tangent, finite
  {
    ij_state3d t, p;
    ij_state3d_init(m, &t, -0x1.37aa0d2954669p-11, 0x1.bf7a4885a7731p-10, 0x1.191f681007459p-6);
    p = t;
    double D3[9] = {NAN, NAN, NAN, NAN, NAN, NAN, NAN, NAN, NAN};
    CHECK(ij_step3d_tangent(m, &t, 0.0, -0x1.500c3b6da5f8cp-806, 0.0, 1e-8, D3) == IJ_W_TOLERANCE);
    CHECK(ij_step3d(m, &p, 0.0, -0x1.500c3b6da5f8cp-806, 0.0, 1e-8) == IJ_OK && same_bits(t, p));
    for (double v : D3) CHECK(std::isfinite(v));
  }
  // every extension on (the soak case of the audit)
  ij_model_set(m, "dphi_deg", 4.0);
  ij_model_set(m, "G_gamma0_exponent", 0.4);
  ij_model_set(m, "G_gammaf_exponent", 0.4);
  ij_model_set(m, "line_dilatancy", 0.3);
  ij_model_set(m, "dilatancy_below_line", 0.5);
  ij_state_init(m, &s, 0.072861, 0.119195);
  const int c = ij_step_tangent(m, &s, -0.0012011, -0.0097428, 7.9e-6, D);
  CHECK(c >= 0);
  if (c >= 0) CHECK(std::isfinite(D[0]) && std::isfinite(D[1]) && std::isfinite(D[2]) && std::isfinite(D[3]));
  ij_model_destroy(m);
}

// The reproducers of single calls that stalled; the work of the scalar path
// is counted (StepStats::evaluations) and must stay within the bound.
void work_bound() {
  namespace ij = infilljoint;
  const ij::Model model;
  ij::State3D s;
  s.tau1 = 0.00048506180786799885; s.tau2 = 3.1225333504384421e-05; s.sigma = 0.001010608903697866;
  ij::StepStats stats;
  const double t0 = cpu_seconds();
  const ij::Status st = ij::step3d(model, s, -0.18314354596268601, -0.00061271372074805865, 0.00023911752021239997,
                                   1e-8, &stats, ij::host_step_evaluations);
  const double t = cpu_seconds() - t0;
  std::printf("3D reproducer: status %d, %ld evaluations, %.3g ms\n", static_cast<int>(st), stats.evaluations,
              1e3 * t);
  CHECK(!ij::failed(st));
  CHECK(stats.evaluations <= ij::host_step_evaluations + 100);  // (+ the last Runge-Kutta step)
  CHECK(t < 0.05);  // was 0.69 s
  ij::State3D chk = s;
  CHECK(ij::check_state(model, chk) == ij::Status::ok);
  // the same through the C ABI
  ij_model *m = ij_model_create();
  ij_state3d c;
  ij_state3d_init(m, &c, 0.00048506180786799885, 3.1225333504384421e-05, 0.001010608903697866);
  const double t1 = cpu_seconds();
  const int code = ij_step3d(m, &c, -0.18314354596268601, -0.00061271372074805865, 0.00023911752021239997, 1e-8);
  CHECK(code >= 0 && cpu_seconds() - t1 < 0.05);
  // tolerances: refused below 1e-14, and met or flagged (never refused) at 1e-14
  ij_state s2;
  ij_state_init(m, &s2, 0.1, 1.0);
  CHECK(ij_step(m, &s2, 0.01, 0.0, 1e-15) == IJ_E_TOLERANCE);
  CHECK(ij_step(m, &s2, 0.01, 0.0, 1e-14) >= 0);
  CHECK(std::strstr(ij_status_message(IJ_E_TOLERANCE), "1e-14") != nullptr);
  CHECK(std::strstr(ij_status_message(IJ_W_TOLERANCE), "tolerance not met") != nullptr);
  // mixed control from sigma ~ 1e-16 (failed at tol 1e-8)
  ij_state3d lo;
  ij_state3d_init(m, &lo, 0.0, 0.0, 1e-16);
  CHECK(ij_step3d_cns(m, &lo, 1e-3, 0.0, 0.0, 1e-8) >= 0);
  ij_state3d_init(m, &lo, 0.0, 0.0, 1e-16);
  CHECK(ij_step3d_cns(m, &lo, 1e-3, 0.0, 10.0, 1e-8) >= 0);
  // a negative CNS stiffness is named
  CHECK(ij_step3d_cns(m, &lo, 1e-3, 0.0, -1.0, 1e-8) == IJ_E_LEG);
  CHECK(std::strstr(ij_status_message(IJ_E_LEG), "stiffness") != nullptr);
  ij_model_destroy(m);
}

void parameter_bounds() {
  ij_model *m = ij_model_create();
  CHECK(ij_model_set(m, "N_gamma_dil", DBL_MAX) == IJ_E_PARAMETER);
  CHECK(ij_model_set(m, "sigma_ref", 5e-324) == IJ_E_PARAMETER);
  CHECK(ij_model_set(m, "sigma_ref", 1e101) == IJ_E_PARAMETER);
  CHECK(ij_model_set(m, "G_gamma0", 1e-300) == IJ_E_PARAMETER);
  CHECK(ij_model_set(m, "normal_unload_ratio", 1e4) == IJ_E_PARAMETER);
  CHECK(ij_model_set(m, "stiffness_decay_base", 1e300) == IJ_E_PARAMETER);
  CHECK(ij_model_set(m, "dilatancy_slide", 1e-300) == IJ_E_PARAMETER);
  double v = 0.0;
  CHECK(ij_model_get(m, "N_gamma_dil", &v) == IJ_OK && v == 3.4);  // kept
  CHECK(ij_model_scale(m, 1e6, 1e-3) == IJ_OK);                      // SI stays admissible
  CHECK(ij_model_scale(m, 1e200, 1.0) == IJ_E_PARAMETER);
  ij_model_destroy(m);
}

void project_slide() {
  ij_model *m = ij_model_create();
  for (int extended = 0; extended < 2; ++extended) {
    if (extended) ij_model_set(m, "line_dilatancy", 0.3);
    for (double slide : {double(NAN), double(INFINITY), -1.0}) {
      ij_state s;
      ij_state_init(m, &s, 0.1, 1.0);
      s.slide = slide;
      uint32_t done = 77;
      const int c = ij_state_project(m, &s, &done);
      CHECK(c == (std::isfinite(slide) ? IJ_E_STATE : IJ_E_NONFINITE));
      CHECK(done == 77);
      CHECK(ij_step(m, &s, 1e-3, 0.0, 1e-8) < 0);  // the steps refuse it too
      ij_state z = s;  // zero increments too (their shortcut did not read the slide: IJ_OK)
      CHECK(ij_step(m, &z, 0.0, 0.0, 1e-8) == c && std::memcmp(&z, &s, sizeof z) == 0);
      ij_state3d z3;
      ij_state3d_init(m, &z3, 0.1, 0.0, 1.0);
      z3.slide = slide;
      const ij_state3d z3_before = z3;
      CHECK(ij_step3d(m, &z3, 0.0, 0.0, 0.0, 1e-8) == c && same_bits(z3, z3_before));
    }
  }
  ij_model_destroy(m);
}

// The structure-of-arrays batch with a slide array (what Python's
// step_batch(..., slide=) takes) against one explicit_step per contact (what
// ij_step takes), on random states some with a slide check_state refuses
// (NaN, inf, -1: the kernel, which does not read the slide, stepped them).
void soa_batch_checks_the_slide() {
  namespace ij = infilljoint;
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double bad[] = {NAN, INFINITY, -1.0, -5e-324};
  for (int extended = 0; extended < 2; ++extended) {
    ij::Parameters p;
    if (extended) p.line_dilatancy = 0.3;
    ij::Model m;
    CHECK(m.set(p) == ij::Status::ok);
    constexpr std::size_t n = 300;  // several chunks, some with no bad slide
    std::vector<ij::State> one(n);
    std::vector<double> tau(n), sigma(n), u(n), gamma(n), opening(n), slide(n), dg(n), du(n);
    for (std::size_t i = 0; i < n; ++i) {
      ij::State &s = one[i];
      s.sigma = U(rng) < 0.1 ? 0.0 : std::pow(10.0, -6.0 + 8.0 * U(rng));
      s.tau = (2.0 * U(rng) - 1.0) * m.t * s.sigma;
      s.u = U(rng) - 0.5;
      s.gamma = U(rng) - 0.5;
      s.slide = i < 256 && U(rng) < 0.1 ? bad[i % 4] : (U(rng) < 0.5 ? 0.0 : U(rng));
      dg[i] = U(rng) < 0.2 ? 0.0 : (U(rng) - 0.5) * std::pow(10.0, -6.0 + 5.0 * U(rng));
      du[i] = U(rng) < 0.2 ? 0.0 : (U(rng) - 0.5) * std::pow(10.0, -6.0 + 5.0 * U(rng));
      tau[i] = s.tau; sigma[i] = s.sigma; u[i] = s.u; gamma[i] = s.gamma; opening[i] = s.opening; slide[i] = s.slide;
    }
    std::vector<int> status(n, sentinel);
    ij::step_batch(m, n, tau.data(), sigma.data(), u.data(), gamma.data(), opening.data(), dg.data(), du.data(),
                   1e-8, status.data(), slide.data());
    long refused = 0, differ = 0;
    for (std::size_t i = 0; i < n; ++i) {
      ij::State s = one[i];
      const ij::State before = s;
      const int c = static_cast<int>(ij::explicit_step(m, s, dg[i], du[i], 1e-8));
      if (!slide_admissible(before.slide)) {
        ++refused;
        CHECK(c < 0);
        CHECK(std::memcmp(&s, &before, sizeof s) == 0);
      }
      const bool same = status[i] == c && std::memcmp(&tau[i], &s.tau, 8) == 0 &&
                        std::memcmp(&sigma[i], &s.sigma, 8) == 0 && std::memcmp(&u[i], &s.u, 8) == 0 &&
                        std::memcmp(&gamma[i], &s.gamma, 8) == 0 && std::memcmp(&opening[i], &s.opening, 8) == 0 &&
                        std::memcmp(&slide[i], &s.slide, 8) == 0;
      differ += same ? 0 : 1;
    }
    std::printf("SoA batch with slides (%s): %ld of %zu contacts with a bad slide, %ld differ from explicit_step\n",
                extended ? "line dilatancy" : "paper's relation", refused, n, differ);
    CHECK(refused > 10);
    CHECK(differ == 0);
  }
}

// ---- the soak: random models, states and increments ----------------------

// The soak's limit on one call's thread CPU time: the 10 ms. The
// work bounds keep the worst step near 2-3 ms on this project's machine
// (bench/bench_work.cpp). The short soak of the default run counts calls
// over 25 ms instead: it runs on CI machines of any speed under any load,
// and shared caches under load slowed single calls here by up to 2x; it is
// a guard against a lost bound (a step of 0.1-30 s), the long soak is the
// measurement.
constexpr double soak_limit_ms = 10.0;
constexpr double short_soak_limit_ms = 25.0;

struct Soak {
  long steps = 0, models = 0, ok = 0, warned = 0, failed = 0, batch_diff = 0, nonfinite = 0, outside = 0, slow = 0;
  long over_1ms = 0, over_3ms = 0;  // calls over 1 and 3 ms CPU
  long not_carried = 0;  // 3D tangent steps that met tol but returned the mean tangent (status 1 where ij_step3d says 0)
  double max_ms = 0.0, limit_ms = 0.0;
  const char *slowest = "none";  // the kind of call that took max_ms
  long codes[16] = {};  // by -code (0: success or warning)
  void operator+=(const Soak &o) {
    steps += o.steps; models += o.models; ok += o.ok; warned += o.warned; failed += o.failed;
    batch_diff += o.batch_diff; nonfinite += o.nonfinite; outside += o.outside; slow += o.slow;
    over_1ms += o.over_1ms; over_3ms += o.over_3ms; not_carried += o.not_carried;
    if (o.max_ms > max_ms) {
      max_ms = o.max_ms;
      slowest = o.slowest;
    }
    for (int c = 0; c < 16; ++c) codes[c] += o.codes[c];
  }
};

void random_model(std::mt19937_64 &rng, ij_model *m) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  auto lg = [&](double a, double b) { return a * std::pow(b / a, U(rng)); };
  const char *moduli[] = {"N_gamma0", "N_gamma_dil", "G_gamma0", "G_gammaf", "N_u0", "N_uf", "G_u_max_plus",
                          "G_u_max_minus"};
  for (const char *f : moduli) ij_model_set(m, f, lg(0.05, 50.0));
  const double phi = 10.0 + 50.0 * U(rng);
  ij_model_set(m, "phi_c_deg", 0.0);
  ij_model_set(m, "phi_deg", phi);
  ij_model_set(m, "phi_c_deg", (phi - 1.0) * U(rng));
  ij_model_set(m, "dilatancy_unload_ratio", lg(0.2, 10.0));
  ij_model_set(m, "normal_unload_ratio", lg(0.5, 10.0));
  ij_model_set(m, "stiffness_decay_base", lg(1.5, 100.0));
  ij_model_set(m, "normal_exponent", 0.05 + 0.9 * U(rng));
  const bool ext = U(rng) < 0.5;
  ij_model_set(m, "dphi_deg", ext && U(rng) < 0.5 ? 5.0 * U(rng) : 0.0);
  ij_model_set(m, "G_gamma0_exponent", ext && U(rng) < 0.5 ? 0.9 * U(rng) : 0.0);
  ij_model_set(m, "G_gammaf_exponent", ext && U(rng) < 0.5 ? 0.9 * U(rng) : 0.0);
  ij_model_set(m, "line_dilatancy", ext && U(rng) < 0.5 ? 2.0 * U(rng) : 0.0);
  ij_model_set(m, "dilatancy_below_line", ext && U(rng) < 0.5 ? U(rng) : 0.0);
}

double random_increment(std::mt19937_64 &rng) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double r = U(rng);
  if (r < 0.05) return 0.0;
  const double mag = r < 0.1 ? std::pow(10.0, -320.0 * U(rng)) : std::pow(10.0, -7.0 + 8.0 * U(rng));
  return U(rng) < 0.5 ? -mag : mag;
}

// step: the single call on one contact; batch: the batch call on all. With
// tangent_of_step, the single call is a tangent step and the batch a plain
// one: the states must be the same bits and so must the codes, except a
// tangent that met tol but could not be carried (not finite: an increment
// component below ~1e-154, whose square underflows; infilljoint.h), which
// returns status 1 with the mean tangent where the step returns 0.
template <class S, class Step, class Batch>
void soak_batch(Soak &k, const char *kind, bool tangent_of_step, std::vector<S> &start, Step &&step, Batch &&batch) {
  const size_t n = start.size();
  std::vector<S> one = start, many = start;
  std::vector<int> codes(n), bcodes(n, sentinel);
  for (size_t i = 0; i < n; ++i) {
    const double t0 = cpu_seconds();
    codes[i] = step(one[i], i);
    const double ms = 1e3 * (cpu_seconds() - t0);
    if (ms > k.max_ms) {
      k.max_ms = ms;
      k.slowest = kind;
    }
    k.slow += ms > k.limit_ms ? 1 : 0;
    k.over_1ms += ms > 1.0 ? 1 : 0;
    k.over_3ms += ms > 3.0 ? 1 : 0;
    ++k.steps;
    if (codes[i] == IJ_OK) ++k.ok;
    else if (codes[i] > 0) ++k.warned;
    else ++k.failed;
  }
  batch(many, bcodes);
  for (size_t i = 0; i < n; ++i) {
    const bool not_carried = tangent_of_step && codes[i] == IJ_W_TOLERANCE && bcodes[i] == IJ_OK;
    if (!same_bits(one[i], many[i]) || (codes[i] != bcodes[i] && !not_carried)) ++k.batch_diff;
    else k.not_carried += not_carried ? 1 : 0;
  }
}

// After a success the state is one the library accepts (a zero step checks it).
void count_domain(Soak &k, const ij_model *m, const ij_state &s, int code) {
  ++k.codes[code < 0 ? -code : 0];
  if (code < 0) return;
  if (!std::isfinite(s.tau) || !std::isfinite(s.sigma) || !std::isfinite(s.u) || !std::isfinite(s.gamma)) ++k.nonfinite;
  ij_state c = s;
  if (ij_step(m, &c, 0.0, 0.0, 1e-8) < 0) ++k.outside;
}
void count_domain(Soak &k, const ij_model *m, const ij_state3d &s, int code) {
  ++k.codes[code < 0 ? -code : 0];
  if (code < 0) return;
  if (!std::isfinite(s.tau1) || !std::isfinite(s.tau2) || !std::isfinite(s.sigma) || !std::isfinite(s.u)) ++k.nonfinite;
  ij_state3d c = s;
  if (ij_step3d(m, &c, 0.0, 0.0, 0.0, 1e-8) < 0) ++k.outside;
}

void print_soak(const char *what, const Soak &k) {
  std::printf("%s: %ld steps over %ld models: %ld ok, %ld tolerance not met, %ld refused; "
              "%ld batch/single differences, %ld non-finite, %ld outside the domain, %ld over %g ms "
              "(max %.3g ms CPU, a %s; %ld over 1 ms, %ld over 3 ms; %ld 3D tangents not carried)\n",
              what, k.steps, k.models, k.ok, k.warned, k.failed, k.batch_diff, k.nonfinite, k.outside, k.slow,
              k.limit_ms, k.max_ms, k.slowest, k.over_1ms, k.over_3ms, k.not_carried);
}

// One thread's part of the soak: `total` steps from `seed`.
Soak soak_part(long total, unsigned seed, double limit_ms, bool progress) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  Soak k;
  k.limit_ms = limit_ms;
  constexpr size_t batch = 64;
  long next_report = 50000;
  while (k.steps < total) {
    if (progress && k.steps >= next_report) {  // a long soak's partial counts, in case it is cut short
      char what[64];
      std::snprintf(what, sizeof what, "soak part (seed %u) so far", seed);
      print_soak(what, k);
      std::fflush(stdout);
      next_report += 50000;
    }
    ij_model *m = ij_model_create();
    random_model(rng, m);
    ++k.models;
    double t = 0.0;
    ij_model_get(m, "phi_deg", &t);
    t = std::tan(t * M_PI / 180.0);
    const double tol = std::pow(10.0, -12.0 + 10.0 * U(rng));
    for (int round = 0; round < 4 && k.steps < total; ++round) {
      // states: sigma from 0 to 1e4 (log-uniform, some exactly 0), tau anywhere in the cone
      std::vector<ij_state> s2(batch);
      std::vector<ij_state3d> s3(batch);
      std::vector<double> dg(batch), dg2(batch), du(batch), Dm(4 * batch);
      for (size_t i = 0; i < batch; ++i) {
        const double sigma = U(rng) < 0.05 ? 0.0 : std::pow(10.0, -17.0 + 21.0 * U(rng));
        const double x = U(rng) < 0.2 ? (U(rng) < 0.5 ? -1.0 : 1.0) : 2.0 * U(rng) - 1.0;
        ij_state_init(m, &s2[i], 0.0, sigma);
        ij_state_project(m, &s2[i], nullptr);
        s2[i].tau = x * t * sigma;
        ij_state_project(m, &s2[i], nullptr);
        const double a = 2.0 * M_PI * U(rng);
        ij_state3d_init(m, &s3[i], 0.0, 0.0, sigma);
        s3[i].tau1 = std::fabs(x) * t * sigma * std::cos(a);
        s3[i].tau2 = std::fabs(x) * t * sigma * std::sin(a);
        ij_state3d_project(m, &s3[i], nullptr);
        dg[i] = random_increment(rng);
        dg2[i] = random_increment(rng);
        du[i] = random_increment(rng);
      }
      const bool tangent = round == 3;
      soak_batch(k, tangent ? "2D tangent step" : "2D step", false, s2,
                 [&](ij_state &s, size_t i) {
                   if (!tangent) {
                     const ij_state s0 = s;
                     const int c = ij_step(m, &s, dg[i], du[i], tol);
                     if (c < 0 && std::getenv("IJ_HOSTILE_TRACE"))  // a refusal to replay
                       std::printf("refused %d: tau %a sigma %a d (%a, %a) tol %a\n", c, s0.tau, s0.sigma, dg[i], du[i],
                                   tol);
                     count_domain(k, m, s, c);
                     return c;
                   }
                   double D[4];
                   const int c = ij_step_tangent(m, &s, dg[i], du[i], tol, D);
                   count_domain(k, m, s, c);
                   if (c >= 0)
                     for (double v : D) k.nonfinite += std::isfinite(v) ? 0 : 1;
                   return c;
                 },
                 [&](std::vector<ij_state> &v, std::vector<int> &codes) {
                   if (tangent) ij_step_batch_tangent(m, batch, v.data(), dg.data(), du.data(), tol, Dm.data(), codes.data());
                   else ij_step_batch(m, batch, v.data(), dg.data(), du.data(), tol, codes.data());
                 });
      // the last round's 3D calls are tangent steps where the model allows them (the paper's relation):
      // their state is ij_step3d's bit for bit, so the batch comparison checks that too
      soak_batch(k, tangent ? "3D tangent step" : "3D step", tangent, s3,
                 [&](ij_state3d &s, size_t i) {
                   double D[9];
                   int c = tangent ? ij_step3d_tangent(m, &s, dg[i], dg2[i], du[i], tol, D) : IJ_E_UNSUPPORTED;
                   if (c == IJ_E_UNSUPPORTED) c = ij_step3d(m, &s, dg[i], dg2[i], du[i], tol);
                   else if (c >= 0)
                     for (double v : D) k.nonfinite += std::isfinite(v) ? 0 : 1;
                   count_domain(k, m, s, c);
                   return c;
                 },
                 [&](std::vector<ij_state3d> &v, std::vector<int> &codes) {
                   ij_step3d_batch(m, batch, v.data(), dg.data(), dg2.data(), du.data(), tol, codes.data());
                 });
    }
    ij_model_destroy(m);
  }
  return k;
}

// The soak over `threads` threads (each its own models, from seed + part;
// one thread: from seed), each call timed in its thread's CPU time.
Soak soak(long total, unsigned seed, double limit_ms, int threads = 1) {
  std::vector<Soak> parts(static_cast<size_t>(threads));
  std::vector<std::thread> pool;
  for (int i = 0; i < threads; ++i)
    pool.emplace_back([&, i] {
      parts[static_cast<size_t>(i)] =
          soak_part(total / threads + (i == 0 ? total % threads : 0), seed + static_cast<unsigned>(i), limit_ms,
                    total >= 2000000);
    });
  for (std::thread &t : pool) t.join();
  Soak k;
  k.limit_ms = limit_ms;
  for (const Soak &p : parts) k += p;
  print_soak("soak", k);
  std::printf("refusals by code:");
  for (int c = 1; c < 16; ++c)
    if (k.codes[c]) std::printf(" %d: %ld", -c, k.codes[c]);
  std::printf("\n");
  return k;
}

void check_soak(const Soak &k) {
  CHECK(k.batch_diff == 0);
  CHECK(k.nonfinite == 0);
  CHECK(k.outside == 0);
  CHECK(k.slow == 0);
  CHECK(k.failed * 100 <= k.steps);  // refusals are for hostile inputs only: under 1 %
}

}  // namespace

int main(int argc, char **argv) {
  // soak N [THREADS [SEED]]: a part of a long soak from its own seed (tools/soak.sh runs 10^7 steps as
  // parts, so it can be resumed where a machine is not free for hours)
  if (argc >= 3 && argc <= 5 && std::string(argv[1]) == "soak") {
    const int threads = argc >= 4 ? std::atoi(argv[3]) : 1;
    const long seed = argc == 5 ? std::atol(argv[4]) : 2027;
    if (threads < 1 || threads > 64 || seed < 0 || seed > 4000000000L) return 2;
    check_soak(soak(std::atol(argv[2]), static_cast<unsigned>(seed), soak_limit_ms, threads));
    return CHECK_REPORT();
  }
  batch_status_always_written();
  zero_increments_check_the_state();
  tangents_finite();
  work_bound();
  parameter_bounds();
  project_slide();
  soa_batch_checks_the_slide();
  check_soak(soak(8000, 7, short_soak_limit_ms));
  return CHECK_REPORT();
}
