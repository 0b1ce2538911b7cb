// Cost of the extensions beyond the paper in the host batch path
// (step_batch over ij_state-like State arrays, error-controlled fast path):
// the paper's relation (extensions off: the explicit fast path) against the
// extended relation (every extension on: every contact takes the scalar
// step), and the scalar step of the paper's relation as the reference
// between them. Medians over rounds, measured in the same run; ratios to the
// paper's fast path. Build: bench/CMakeLists.txt (python bench/run.py, or
// cmake --build <dir> --target bench_extensions).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include "infilljoint/infilljoint.hpp"

using namespace infilljoint;

namespace {

struct Setup {
  std::vector<State> start;
  std::vector<double> dg, du;
};

// States in the domain of the paper's relation (sigma in [0.5, 20] MPa,
// x below the line), host-sized increments (1e-4 mm of shear).
Setup make(std::size_t n, double t) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  Setup s;
  s.start.resize(n);
  s.dg.resize(n);
  s.du.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    s.start[i].sigma = 0.5 * std::pow(40.0, U(rng));
    s.start[i].tau = 0.8 * t * s.start[i].sigma * U(rng);
    s.dg[i] = 1e-4 * (2 * U(rng) - 1);
    s.du[i] = 2e-5 * (2 * U(rng) - 1);
  }
  return s;
}

template <class F>
double median_ns(F &&f, const Setup &s, int rounds) {
  std::vector<double> t;
  std::vector<State> st;
  for (int r = 0; r < rounds; ++r) {
    st = s.start;  // restored untimed
    const auto a = std::chrono::steady_clock::now();
    f(st);
    const auto b = std::chrono::steady_clock::now();
    t.push_back(std::chrono::duration<double, std::nano>(b - a).count() / static_cast<double>(st.size()));
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

}  // namespace

int main() {
  const std::size_t n = 100000;
  const int rounds = 15;
  Model paper;
  const Setup s = make(n, paper.t);
  const double tol = 1e-6;
  const double fast = median_ns([&](std::vector<State> &st) {
    step_batch(paper, st.size(), st.data(), s.dg.data(), s.du.data(), tol, nullptr); }, s, rounds);
  const double scalar = median_ns([&](std::vector<State> &st) {
    step_batch_scalar(paper, st.size(), st.data(), s.dg.data(), s.du.data(), tol, nullptr); }, s, rounds);
#ifndef IJ_PAPER_ONLY  // -DIJ_PAPER_ONLY: the same bench against headers without the extensions
  Model ext;
  Parameters q;
  q.dphi_deg = 3.0; q.G_gamma0_exponent = 0.3; q.G_gammaf_exponent = 0.15; q.line_dilatancy = 0.3;
  q.dilatancy_slide = 1.5; q.stress_dilatancy = 0.5;
  if (ext.set(q) != Status::ok) return 2;
  const double extended = median_ns([&](std::vector<State> &st) {
    step_batch(ext, st.size(), st.data(), s.dg.data(), s.du.data(), tol, nullptr); }, s, rounds);
  Model below;
  q.dilatancy_below_line = 0.8;
  if (below.set(q) != Status::ok) return 2;
  const double with_below = median_ns([&](std::vector<State> &st) {
    step_batch(below, st.size(), st.data(), s.dg.data(), s.du.data(), tol, nullptr); }, s, rounds);
#endif
  std::printf("%-52s %10s %8s\n", "step_batch, 1e5 contacts, tol 1e-6", "median ns", "x paper");
  std::printf("%-52s %10.2f %8.2f\n", "paper's relation (extensions off, fast path)", fast, 1.0);
  std::printf("%-52s %10.2f %8.2f\n", "paper's relation, scalar step per contact", scalar, scalar / fast);
#ifndef IJ_PAPER_ONLY
  std::printf("%-52s %10.2f %8.2f\n", "extended relation (line extensions on: scalar step)", extended, extended / fast);
  std::printf("%-52s %10.2f %8.2f\n", "  + dilatancy below the line (b = 0.8)", with_below, with_below / fast);
#endif
  return 0;
}
