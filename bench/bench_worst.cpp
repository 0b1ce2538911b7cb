// The cost of the worst single steps (docs/stability.md, "Status codes,
// work bound and cost of a step"): the reproducers of the hostile-input
// audit and a random sample of hostile (model, state, increment, tol),
// against Table 2's ordinary step (a 1e-3 mm 3D increment at sigma = 1 MPa,
// tol 1e-8). Each row: median and max time per call, the ratio of the
// median to Table 2's, and the largest number of evaluations of the moduli
// the integrator made (StepStats; the explicit fast path is not counted).
// The scalar integrator with the host work bound (what ij_step3d falls back to).
//   bench_worst [random_samples]      (IJ_BENCH_CPU_TIME=1: thread CPU time)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <vector>

#include "bench_clock.hpp"
#include "random_parameters.hpp"
#include "infilljoint/infilljoint.hpp"
#include "infilljoint/joint3d.hpp"

namespace ij = infilljoint;

namespace {

struct Row {
  double median_us, max_us;
  long max_evaluations;
};

// Times `call` (which restores its own start state) reps times.
Row time_calls(int reps, const std::function<long()> &call) {
  std::vector<double> t;
  long ev = 0;
  for (int r = 0; r < reps; ++r) {
    const double t0 = now();
    ev = std::max(ev, call());
    t.push_back(1e6 * (now() - t0));
  }
  std::sort(t.begin(), t.end());
  return {t[t.size() / 2], t.back(), ev};
}

using infilljoint_bench::random_parameters;

void print(const char *name, const Row &r, double ref_median) {
  std::printf("| %s | %.3g | %.3g | %.3g | %ld |\n", name, r.median_us, r.max_us, r.median_us / ref_median,
              r.max_evaluations);
}

}  // namespace

int main(int argc, char **argv) {
  const int samples = argc > 1 ? std::atoi(argv[1]) : 2000;
  const ij::Model table2;
  std::printf("| step | median us | max us | median / Table 2 step | max evaluations |\n|---|---|---|---|---|\n");
  // Table 2's ordinary step: the scalar 3D path (what a contact that leaves the fast path costs)
  const Row ref = time_calls(2001, [&] {
    ij::State3D s;
    s.tau1 = 0.2; s.tau2 = 0.1; s.sigma = 1.0;
    ij::StepStats st;
    ij::step3d(table2, s, 1e-3, -5e-4, 1e-4, 1e-8, &st, ij::host_step_evaluations);
    return st.evaluations;
  });
  print("Table 2, 3D step3d 1e-3 mm at sigma = 1 MPa, tol 1e-8", ref, ref.median_us);
  print("3D reproducer (Table 2, tau ~ 5e-4 at sigma 1e-3 MPa, 0.18 mm; was 0.69 s)", time_calls(201, [&] {
          ij::State3D s;
          s.tau1 = 0.00048506180786799885; s.tau2 = 3.1225333504384421e-05; s.sigma = 0.001010608903697866;
          ij::StepStats st;
          ij::step3d(table2, s, -0.18314354596268601, -0.00061271372074805865, 0.00023911752021239997, 1e-8, &st,
                     ij::host_step_evaluations);
          return st.evaluations;
        }),
        ref.median_us);
  // the 3D tangent integrates the step, then replays its accepted pieces with sensitivities
  print("the same through the 3D tangent (step3d_tangent: ij_step3d_tangent's scalar path)", time_calls(201, [&] {
          ij::State3D s;
          s.tau1 = 0.00048506180786799885; s.tau2 = 3.1225333504384421e-05; s.sigma = 0.001010608903697866;
          ij::StepStats st;
          ij::Matrix3 D;
          ij::step3d_tangent(table2, s, -0.18314354596268601, -0.00061271372074805865, 0.00023911752021239997, 1e-8,
                             D, &st, ij::host_step_evaluations);
          return st.evaluations;
        }),
        ref.median_us);
  print("2D extension to opening from sigma 5e-6 MPa near the line (Table 2, tol 1e-9)", time_calls(201, [&] {
          ij::State s;
          s.tau = 0x1.e96ef0d16497cp-20; s.sigma = 0x1.42861124bc598p-18;
          ij::StepStats st;
          ij::step(table2, s, -0x1.0f4a0c851ec51p-14, -0x1.a9bf0e2287971p-9, 0x1.2d6ef82f15a1bp-30, &st,
                   ij::host_step_evaluations);
          return st.evaluations;
        }),
        ref.median_us);
  // the tangent carries the sensitivities through every evaluation (dual numbers): about twice a step's cost
  print("the same through the tangent (step_tangent: ij_step_tangent's scalar path)", time_calls(201, [&] {
          ij::State s;
          s.tau = 0x1.e96ef0d16497cp-20; s.sigma = 0x1.42861124bc598p-18;
          ij::StepStats st;
          ij::Matrix2 D;
          ij::step_tangent(table2, s, -0x1.0f4a0c851ec51p-14, -0x1.a9bf0e2287971p-9, 0x1.2d6ef82f15a1bp-30, D, &st,
                           ij::host_step_evaluations);
          return st.evaluations;
        }),
        ref.median_us);
  print("CNS from sigma 1e-16 MPa, K = 10 MPa/mm (Table 2, tol 1e-8)", time_calls(201, [&] {
          ij::State3D s;
          s.sigma = 1e-16;
          ij::StepStats st;
          ij::step3d_cns(table2, s, 1e-3, 0.0, 10.0, 1e-8, &st, ij::host_mixed_evaluations);
          return st.evaluations;
        }),
        ref.median_us);
  // random hostile sample: each (model, state, increment, tol) timed once
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<double> t2, t2t, t3, t3t;
  long ev2 = 0, ev2t = 0, ev3 = 0, ev3t = 0;
  for (int k = 0; k < samples; ++k) {
    ij::Model m;
    if (m.set(random_parameters(rng)) != ij::Status::ok) continue;
    const double sigma = std::pow(10.0, -17.0 + 21.0 * U(rng)), x = 2.0 * U(rng) - 1.0;
    auto inc = [&] { return (U(rng) < 0.5 ? -1.0 : 1.0) * std::pow(10.0, -7.0 + 8.0 * U(rng)); };
    const double dg = inc(), dg2 = inc(), du = inc(), tol = std::pow(10.0, -12.0 + 10.0 * U(rng));
    ij::State s;
    s.sigma = sigma;
    s.tau = x * m.t * sigma;
    ij::State st_start = s;
    ij::StepStats st;
    double t0 = now();
    ij::step(m, s, dg, du, tol, &st, ij::host_evaluations(m));
    t2.push_back(1e6 * (now() - t0));
    ev2 = std::max(ev2, st.evaluations);
    ij::Matrix2 D;
    ij::StepStats stt;
    t0 = now();
    ij::step_tangent(m, st_start, dg, du, tol, D, &stt, ij::host_evaluations(m));
    t2t.push_back(1e6 * (now() - t0));
    ev2t = std::max(ev2t, stt.evaluations);
    ij::State3D s3;
    s3.sigma = sigma;
    s3.tau1 = 0.6 * x * m.t * sigma;
    s3.tau2 = 0.8 * x * m.t * sigma;
    ij::State3D s3t = s3;
    ij::StepStats st3;
    t0 = now();
    ij::step3d(m, s3, dg, dg2, du, tol, &st3, ij::host_evaluations(m));
    t3.push_back(1e6 * (now() - t0));
    ev3 = std::max(ev3, st3.evaluations);
    ij::Matrix3 D3;
    ij::StepStats st3t;
    t0 = now();
    ij::step3d_tangent(m, s3t, dg, dg2, du, tol, D3, &st3t, ij::host_evaluations(m));
    t3t.push_back(1e6 * (now() - t0));
    ev3t = std::max(ev3t, st3t.evaluations);
  }
  for (auto *t : {&t2, &t2t, &t3, &t3t}) std::sort(t->begin(), t->end());
  char name[160];
  std::snprintf(name, sizeof name, "random hostile 2D step (%zu models, sigma 1e-17..1e4, |d| 1e-7..10, tol 1e-12..1e-2)",
                t2.size());
  print(name, {t2[t2.size() / 2], t2.back(), ev2}, ref.median_us);
  std::snprintf(name, sizeof name, "the same through the tangent (step_tangent)");
  print(name, {t2t[t2t.size() / 2], t2t.back(), ev2t}, ref.median_us);
  std::snprintf(name, sizeof name, "random hostile 3D step (%zu models, as above)", t3.size());
  print(name, {t3[t3.size() / 2], t3.back(), ev3}, ref.median_us);
  print("the same through the 3D tangent (step3d_tangent)", {t3t[t3t.size() / 2], t3t.back(), ev3t}, ref.median_us);
  return 0;
}
