// The work a host step needs, and what a lower work bound costs in accuracy
// (docs/stability.md, "Status codes, work bound and cost of a step"): the
// evaluations of the moduli the scalar integrator makes in one step (what
// ij_step / ij_step3d / ij_step3d_cns fall back to; a contact the explicit
// fast path takes makes none, so the fractions below are upper bounds), over
//   soak:     test_hostile's random models (half with extensions), states
//             (sigma 0..1e4 sigma_ref) and increments (0, subnormal, 1e-7..10),
//             tol 1e-12..1e-2;
//   ordinary: Table 2, sigma 0.1..20 MPa, |tau| < 0.99 sigma tan(phi),
//             increments 1e-6..1e-2 mm per component, tol 1e-6, 1e-8, 1e-10;
//   cns:      mixed control (ij_step3d_cns) on the soak's models, K 0.01..100 N_u0.
// Each step is first run with a large bound (cap) for the work it needs,
// then again under each candidate bound B wherever it needs over 80 % of B:
// the steps the bound changes (IJ_W_TOLERANCE or IJ_E_SUBSTEPS), their CPU
// time (this thread's), and for the ordinary steps their error against the
// unbounded result, in units of tol (the norm of the tests: |dtau| /
// (sigma_ref + |tau|), |dsigma| / (sigma_ref + sigma), |du| / (L + |u|)).
//   bench_work [steps per sample] [2d|3d|cns|all] [cap]
//     (defaults 100000, all, and a cap of 400000 evaluations, 100000 with an
//     extension on; a cap given applies to every sample)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "infilljoint/infilljoint.hpp"
#include "infilljoint/joint3d.hpp"
#include "random_parameters.hpp"

namespace ij = infilljoint;

namespace {

double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

using U01 = std::uniform_real_distribution<double>;

// test_hostile.cpp's random_model, on Parameters: the paper's relation, then
// in half the sets each extension on with probability 1/2.
ij::Parameters soak_parameters(std::mt19937_64 &rng) {
  U01 U(0.0, 1.0);
  ij::Parameters p = infilljoint_bench::random_parameters(rng);
  const bool ext = U(rng) < 0.5;
  p.dphi_deg = ext && U(rng) < 0.5 ? 5.0 * U(rng) : 0.0;
  p.G_gamma0_exponent = ext && U(rng) < 0.5 ? 0.9 * U(rng) : 0.0;
  p.G_gammaf_exponent = ext && U(rng) < 0.5 ? 0.9 * U(rng) : 0.0;
  p.line_dilatancy = ext && U(rng) < 0.5 ? 2.0 * U(rng) : 0.0;
  p.dilatancy_below_line = ext && U(rng) < 0.5 ? U(rng) : 0.0;
  return p;
}

double soak_increment(std::mt19937_64 &rng) {
  U01 U(0.0, 1.0);
  const double r = U(rng);
  if (r < 0.05) return 0.0;
  const double mag = r < 0.1 ? std::pow(10.0, -320.0 * U(rng)) : std::pow(10.0, -7.0 + 8.0 * U(rng));
  return U(rng) < 0.5 ? -mag : mag;
}

// One step of a sample: runs it under bound B into s, returns the status and
// its evaluations.
struct Case {
  ij::Model m;
  ij::State3D s;
  double d1 = 0, d2 = 0, du = 0, K = 0, tol = 1e-8;
  int kind = 2;  // 2: step, 3: step3d, 4: step3d_cns
};

ij::Status run(const Case &c, long B, ij::State3D &out, long &evaluations) {
  ij::StepStats st;
  out = c.s;
  ij::Status r;
  if (c.kind == 2) {
    ij::State s;
    s.tau = c.s.tau1; s.sigma = c.s.sigma;
    r = ij::step(c.m, s, c.d1, c.du, c.tol, &st, B);
    out.tau1 = s.tau; out.sigma = s.sigma; out.u = s.u;
  } else if (c.kind == 3) {
    r = ij::step3d(c.m, out, c.d1, c.d2, c.du, c.tol, &st, B);
  } else {
    r = ij::step3d_cns(c.m, out, c.d1, c.d2, c.K, c.tol, &st, B);
  }
  evaluations = st.evaluations;
  return r;
}

double error_over_tol(const Case &c, const ij::State3D &a, const ij::State3D &r) {
  const double S = c.m.stress_scale, L = c.m.length_scale;
  const double e = std::max({std::hypot(a.tau1 - r.tau1, a.tau2 - r.tau2) / (S + std::hypot(r.tau1, r.tau2)),
                             std::fabs(a.sigma - r.sigma) / (S + r.sigma), std::fabs(a.u - r.u) / (L + std::fabs(r.u))});
  return e / c.tol;
}

struct Bounded {
  long changed = 0, warned = 0, refused = 0;
  double max_ms = 0.0, max_err = 0.0;
};

struct Sample {
  std::string name;
  std::vector<long> evaluations;
  long capped = 0;          // not done within the cap
  double ms_per_eval = 0;   // the largest CPU time per evaluation of a step over 1000 evaluations
  std::vector<Bounded> at;  // by candidate bound
};

long percentile(const std::vector<long> &v, double q) {
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

void study(Sample &k, const std::vector<long> &bounds, long cap, long steps, const std::function<void(Case &)> &draw) {
  k.at.assign(bounds.size(), {});
  Case c;
  for (long i = 0; i < steps; ++i) {
    draw(c);
    ij::State3D ref;
    long ev = 0;
    double t0 = cpu_seconds();
    const ij::Status r = run(c, cap, ref, ev);
    const double ms = 1e3 * (cpu_seconds() - t0);
    if (ij::failed(r) && r != ij::Status::too_many_substeps) continue;  // refused inputs: no work to study
    k.evaluations.push_back(ev);
    if (r != ij::Status::ok) ++k.capped;
    if (ev > 1000) k.ms_per_eval = std::max(k.ms_per_eval, ms / static_cast<double>(ev));
    for (std::size_t b = 0; b < bounds.size(); ++b) {
      if (ev < bounds[b] - bounds[b] / 5) continue;  // the bound cannot change this step
      ij::State3D s;
      long e2 = 0;
      t0 = cpu_seconds();
      const ij::Status r2 = run(c, bounds[b], s, e2);
      Bounded &a = k.at[b];
      a.max_ms = std::max(a.max_ms, 1e3 * (cpu_seconds() - t0));
      if (r2 == r && e2 == ev) continue;  // unchanged
      ++a.changed;
      if (r2 == ij::Status::tolerance_not_met) ++a.warned;
      if (ij::failed(r2)) ++a.refused;
      if (!ij::failed(r2) && r == ij::Status::ok) a.max_err = std::max(a.max_err, error_over_tol(c, s, ref));
    }
  }
  std::sort(k.evaluations.begin(), k.evaluations.end());
}

void print(const Sample &k, const std::vector<long> &bounds) {
  const std::vector<long> &v = k.evaluations;
  const double n = static_cast<double>(v.size());
  std::printf("| %s | %zu | %ld | %ld | %ld | %ld | %ld | %.3g |\n", k.name.c_str(), v.size(), percentile(v, 0.5),
              percentile(v, 0.99), percentile(v, 0.9999), v.back(), k.capped, 1e6 * k.ms_per_eval);
  for (std::size_t b = 0; b < bounds.size(); ++b) {
    const Bounded &a = k.at[b];
    std::printf("|   bound %ld | changed %ld (%.2g %%): %ld tolerance not met, %ld refused | worst step %.3g ms CPU | "
                "max error %.3g tol (of steps that met tol unbounded) |\n",
                bounds[b], a.changed, 100.0 * static_cast<double>(a.changed) / n, a.warned, a.refused, a.max_ms,
                a.max_err);
  }
}

}  // namespace

int main(int argc, char **argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // each row as it is done (a run takes minutes)
  const long steps = argc > 1 ? std::atol(argv[1]) : 100000;
  const std::string which = argc > 2 ? argv[2] : "all";
  const long cap_given = argc > 3 ? std::atol(argv[3]) : 0;
  auto cap = [&](bool ext) { return cap_given > 0 ? cap_given : ext ? 100000L : 400000L; };
  const std::vector<long> paper_bounds{45000, 20000, 15000, 8000, 2000}, ext_bounds{6000, 3000, 2000, 1000},
      cns_bounds{30000, 15000, 8000, 2000};
  std::printf("| sample | steps | median | p99 | p99.99 | max | over the cap | max ns per evaluation |\n"
              "|---|---|---|---|---|---|---|---|\n");
  std::mt19937_64 rng(2027);
  U01 U(0.0, 1.0);
  for (int kind : {2, 3}) {
    if (which != "all" && which != (kind == 2 ? "2d" : "3d")) continue;
    for (int ext = 0; ext < 2; ++ext) {
      // the soak's models, split by whether an extension is on (their bounds differ)
      Sample k;
      k.name = std::string("soak ") + (kind == 2 ? "2D" : "3D") + (ext ? ", extended" : ", paper's relation");
      ij::Model m;
      long left = 0;
      study(k, ext ? ext_bounds : paper_bounds, cap(ext), steps, [&](Case &c) {
        while (left == 0) {
          const ij::Parameters p = soak_parameters(rng);
          if (p.extended() != (ext == 1) || m.set(p) != ij::Status::ok) continue;
          left = 256;
          c.tol = std::pow(10.0, -12.0 + 10.0 * U(rng));
        }
        --left;
        c.m = m;
        c.kind = kind;
        const double sigma = U(rng) < 0.05 ? 0.0 : std::pow(10.0, -17.0 + 21.0 * U(rng));
        const double x = U(rng) < 0.2 ? (U(rng) < 0.5 ? -1.0 : 1.0) : 2.0 * U(rng) - 1.0;
        const double a = 2.0 * ij::pi * U(rng), t = m.law(sigma, 0.0).t;
        c.s = ij::State3D{};
        c.s.sigma = sigma;
        c.s.tau1 = (kind == 2 ? x : std::fabs(x) * std::cos(a)) * t * sigma;
        c.s.tau2 = kind == 2 ? 0.0 : std::fabs(x) * std::sin(a) * t * sigma;
        c.d1 = soak_increment(rng);
        c.d2 = soak_increment(rng);
        c.du = soak_increment(rng);
      });
      print(k, ext ? ext_bounds : paper_bounds);
    }
    for (double tol : {1e-6, 1e-8, 1e-10}) {
      Sample k;
      char name[96];
      std::snprintf(name, sizeof name, "ordinary %s, Table 2, tol %g", kind == 2 ? "2D" : "3D", tol);
      k.name = name;
      const ij::Model table2;
      study(k, paper_bounds, cap(false), steps, [&](Case &c) {
        c.m = table2;
        c.kind = kind;
        c.tol = tol;
        const double sigma = std::pow(10.0, -1.0 + std::log10(200.0) * U(rng)), x = 0.99 * (2.0 * U(rng) - 1.0);
        const double a = 2.0 * ij::pi * U(rng);
        c.s = ij::State3D{};
        c.s.sigma = sigma;
        c.s.tau1 = (kind == 2 ? x : std::fabs(x) * std::cos(a)) * table2.t * sigma;
        c.s.tau2 = kind == 2 ? 0.0 : std::fabs(x) * std::sin(a) * table2.t * sigma;
        auto d = [&] { return (U(rng) < 0.5 ? -1.0 : 1.0) * std::pow(10.0, -6.0 + 4.0 * U(rng)); };
        c.d1 = d();
        c.d2 = d();
        c.du = d();
      });
      print(k, paper_bounds);
    }
  }
  for (int ext = 0; ext < 2 && (which == "all" || which == "cns"); ++ext) {
    Sample k;
    k.name = std::string("soak CNS") + (ext ? ", extended" : ", paper's relation");
    ij::Model m;
    long left = 0;
    study(k, ext ? ext_bounds : cns_bounds, cap(ext), steps / 4, [&](Case &c) {
      while (left == 0) {
        ij::Parameters p = soak_parameters(rng);
        p.line_dilatancy = 0.0;  // (ij_step3d_cns supports no line dilatancy)
        if (p.extended() != (ext == 1) || m.set(p) != ij::Status::ok) continue;
        left = 256;
        c.tol = std::pow(10.0, -12.0 + 10.0 * U(rng));
      }
      --left;
      c.m = m;
      c.kind = 4;
      const double sigma = U(rng) < 0.05 ? 0.0 : std::pow(10.0, -17.0 + 21.0 * U(rng));
      const double x = 2.0 * U(rng) - 1.0, a = 2.0 * ij::pi * U(rng), t = m.law(sigma, 0.0).t;
      c.s = ij::State3D{};
      c.s.sigma = sigma;
      c.s.tau1 = std::fabs(x) * std::cos(a) * t * sigma;
      c.s.tau2 = std::fabs(x) * std::sin(a) * t * sigma;
      c.d1 = soak_increment(rng);
      c.d2 = soak_increment(rng);
      c.K = m.p.N_u0 * std::pow(10.0, -2.0 + 4.0 * U(rng));
    });
    print(k, ext ? ext_bounds : cns_bounds);
  }
  return 0;
}
