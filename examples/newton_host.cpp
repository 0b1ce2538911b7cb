// newton_host: an implicit host (docs/implicit.md). A rigid block on a joint
// of several integration points is sheared through a loading spring, under a
// constant normal load (CNL) or a normal spring (CNS), with large load steps;
// each load step is solved by Newton's method on the block's degrees of
// freedom, with the joint's consistent tangent (ij_step_tangent) or, for
// comparison, with the start-of-step moduli (eq. 13's Jacobian at the state
// the step starts from) as the Jacobian. The joint is driven only through the
// C ABI; the C++ path driver gives the reference path.
//
//   newton_host [--mode cnl|cns] [--K MPa/mm] [--sigma0 MPa] [--points N]
//               [--eccentric mm] [--refine R] [--extended] [--tol T] [--verbose] [--check]
//
// --extended: DEM-like parameters with every optional extension of the
// relation on (docs/theory.md, "Extensions"; the set of tests/cpp/test_extensions.cpp).
//
// Units: MPa, mm, N (forces per unit depth of a 100 mm long block).
// Unknowns q = (g, v, theta): shear displacement, normal closure (> 0 in
// closure) and rotation of the block; point i at x_i along the joint has the
// jumps gamma_i = g, u_i = v + theta x_i. Equations (the residual R):
//   shear:  k_s (a - g) - sum A_i tau_i = 0      (a: actuator, prescribed)
//   normal: F(v) - sum A_i sigma_i = 0            (F = sigma0 A, or A (sigma0 - K v))
//   moment: -e k_s (a - g) - sum A_i sigma_i x_i = 0  (shear load at height e)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "infilljoint.h"
#include "infilljoint/drivers.hpp"

namespace {

// --extended: DEM-like constants (docs/calibration.md) and every extension on.
struct NamedValue {
  const char *name;
  double value;
};
const NamedValue extended_set[] = {
    {"phi_deg", 40.0}, {"phi_c_deg", 25.0}, {"G_gamma0", 13.0}, {"G_gammaf", 2.7}, {"N_gamma0", 8.0},
    {"N_gamma_dil", 5.7}, {"G_u_max_plus", 12.5}, {"G_u_max_minus", 24.0}, {"dphi_deg", 4.0},
    {"G_gamma0_exponent", 0.4}, {"G_gammaf_exponent", 0.2}, {"line_dilatancy", 0.45}, {"dilatancy_slide", 2.5},
    {"stress_dilatancy", 0.4}, {"dilatancy_below_line", 0.8}};

struct Setup {
  bool extended = false;
  bool cns = false;
  double K = 0.0, sigma0 = 1.0, L = 100.0, ks = 1000.0, e = 0.0, tol = 1e-10;
  int points = 5;
  bool verbose = false;
};

struct Point {
  double x, A;
};

std::vector<Point> gauss_points(int n, double L) {
  // Gauss-Legendre nodes on [-1, 1] by Newton on P_n
  std::vector<Point> p(n);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(M_PI * (i + 0.75) / (n + 0.5)), dp = 1.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = z;
      for (int k = 2; k <= n; ++k) { const double pk = ((2 * k - 1) * z * p1 - (k - 1) * p0) / k; p0 = p1; p1 = pk; }
      if (n == 1) p0 = 1.0;
      dp = n * (z * p1 - p0) / (z * z - 1.0);
      const double dz = p1 / dp;
      z -= dz;
      if (std::fabs(dz) < 1e-16) break;
    }
    p[i] = {0.5 * L * z, 0.5 * L * 2.0 / ((1.0 - z * z) * dp * dp)};
  }
  return p;
}

bool solve3(double J[3][3], const double R[3], double dq[3]) {
  double a[3][4];
  for (int i = 0; i < 3; ++i) { for (int j = 0; j < 3; ++j) a[i][j] = J[i][j]; a[i][3] = -R[i]; }
  for (int c = 0; c < 3; ++c) {
    int piv = c;
    for (int r = c + 1; r < 3; ++r) if (std::fabs(a[r][c]) > std::fabs(a[piv][c])) piv = r;
    if (a[piv][c] == 0.0) return false;
    for (int k = 0; k < 4; ++k) std::swap(a[c][k], a[piv][k]);
    for (int r = 0; r < 3; ++r) {
      if (r == c) continue;
      const double f = a[r][c] / a[c][c];
      for (int k = c; k < 4; ++k) a[r][k] -= f * a[c][k];
    }
  }
  for (int i = 0; i < 3; ++i) dq[i] = a[i][3] / a[i][i];
  return true;
}

// Eq. 13's Jacobian at a state for the direction (dg, du), from ij_moduli:
// (P+ + P-)/2 + (P+ - P-)/2 d(d_j^2/|d|)/d d_k (the start-of-step moduli).
void start_moduli(const ij_model *m, const ij_state &s, double dg, double du, double D[4]) {
  double P[4], M[4];
  ij_moduli(m, s.tau, s.sigma, P, M);
  const double n2 = dg * dg + du * du;
  double A[2][2] = {{0, 0}, {0, 0}};
  if (n2 > 0) {
    const double in3 = 1.0 / (n2 * std::sqrt(n2));
    A[0][0] = dg * (dg * dg + 2 * du * du) * in3; A[0][1] = -dg * dg * du * in3;
    A[1][0] = -du * du * dg * in3; A[1][1] = du * (du * du + 2 * dg * dg) * in3;
  }
  for (int r = 0; r < 2; ++r)
    for (int k = 0; k < 2; ++k) {
      double v = 0.5 * (P[2 * r + k] + M[2 * r + k]);
      for (int j = 0; j < 2; ++j) v += 0.5 * (P[2 * r + j] - M[2 * r + j]) * A[j][k];
      D[2 * r + k] = v;
    }
}

struct StepLog {
  int iterations = 0;
  bool converged = false;
  std::vector<double> residuals;  // ||R||_inf / (sigma0 L)
};

class Block {
 public:
  Block(const ij_model *m, const Setup &s) : m_(m), S_(s), pts_(gauss_points(s.points, s.L)) {
    states_.resize(pts_.size());
    for (auto &st : states_) ij_state_init(m, &st, 0.0, s.sigma0);
  }
  double g() const { return q_[0]; }
  double v() const { return q_[1]; }
  const ij_state &point(std::size_t i) const { return states_[i]; }
  std::size_t size() const { return pts_.size(); }

  // Solves the load step to the actuator position a. consistent: Jacobian
  // from ij_step_tangent, else from the start-of-step moduli. On success
  // the block and its points move to the converged state.
  StepLog solve(double a, bool consistent, int max_it) {
    StepLog log;
    double q[3] = {q_[0], q_[1], q_[2]};
    std::vector<ij_state> trial(states_.size());
    const double scale = S_.sigma0 * S_.L;
    for (int it = 0; it <= max_it; ++it) {
      double R[3], J[3][3];
      if (!evaluate(a, q, consistent, trial, R, J)) { log.iterations = it; return log; }
      const double r = std::max({std::fabs(R[0]), std::fabs(R[1]), std::fabs(R[2])}) / scale;
      log.residuals.push_back(r);
      if (r < 1e-12) {
        log.converged = true;
        log.iterations = it;
        std::copy(q, q + 3, q_);
        states_ = trial;
        return log;
      }
      if (it == max_it) break;
      double dq[3];
      if (!solve3(J, R, dq)) break;
      for (int k = 0; k < 3; ++k) q[k] += dq[k];
    }
    log.iterations = max_it;
    return log;
  }

 private:
  const ij_model *m_;
  Setup S_;
  std::vector<Point> pts_;
  std::vector<ij_state> states_;  // converged at the end of the last load step
  double q_[3] = {0, 0, 0};

  bool evaluate(double a, const double q[3], bool consistent, std::vector<ij_state> &trial, double R[3],
                double J[3][3]) const {
    const double A = S_.L;
    const double Fs = S_.ks * (a - q[0]);
    R[0] = Fs;
    R[1] = S_.cns ? A * (S_.sigma0 - S_.K * q[1]) : A * S_.sigma0;
    R[2] = -S_.e * Fs;
    double Jl[3][3] = {{-S_.ks, 0, 0}, {0, S_.cns ? -A * S_.K : 0.0, 0}, {S_.e * S_.ks, 0, 0}};
    std::memcpy(J, Jl, sizeof Jl);
    for (std::size_t i = 0; i < pts_.size(); ++i) {
      const double x = pts_[i].x, w = pts_[i].A;
      const double dg = q[0] - q_[0], du = (q[1] + q[2] * x) - (q_[1] + q_[2] * x);
      trial[i] = states_[i];
      double D[4];
      const int rc = consistent ? ij_step_tangent(m_, &trial[i], dg, du, S_.tol, D)
                                : ij_step(m_, &trial[i], dg, du, S_.tol);
      if (rc != IJ_OK) {
        std::fprintf(stderr, "point %zu: %s\n", i, ij_status_message(rc));
        return false;
      }
      if (!consistent) start_moduli(m_, states_[i], dg, du, D);
      // d(tau_i, sigma_i)/dq: columns g, v, theta = D (1, 0), D (0, 1), D (0, x)
      const double dt[3] = {D[0], D[1], D[1] * x}, ds[3] = {D[2], D[3], D[3] * x};
      R[0] -= w * trial[i].tau;
      R[1] -= w * trial[i].sigma;
      R[2] -= w * trial[i].sigma * x;
      for (int k = 0; k < 3; ++k) {
        J[0][k] -= w * dt[k];
        J[1][k] -= w * ds[k];
        J[2][k] -= w * ds[k] * x;
      }
    }
    return true;
  }
};

struct RunResult {
  std::vector<double> g, tau, sigma, u;  // point 0 after each load step
  std::vector<int> it_consistent, it_start;
  double worst_order = 1e300;  // smallest observed log(r_k+1)/log(r_k) near the solution
  bool all_converged = true, quadratic = true;
};

// Actuator schedule: load steps of 0.05 to 0.5 mm (refined R times).
std::vector<double> schedule(int refine) {
  const double steps[] = {0.05, 0.05, 0.1, 0.1, 0.2, 0.2, 0.3, 0.5, 0.5};
  std::vector<double> a;
  double pos = 0.0;
  for (double s : steps)
    for (int r = 0; r < refine; ++r) a.push_back(pos += s / refine);
  return a;
}

RunResult run(const ij_model *m, const Setup &S, int refine, bool print) {
  Block cons(m, S), start(m, S);
  RunResult res;
  const std::vector<double> acts = schedule(refine);
  for (std::size_t n = 0; n < acts.size(); ++n) {
    const double g_before = cons.g();
    const StepLog a = cons.solve(acts[n], true, 30);
    const StepLog b = start.solve(acts[n], false, 200);
    res.all_converged = res.all_converged && a.converged;
    res.it_consistent.push_back(a.converged ? a.iterations : -1);
    res.it_start.push_back(b.converged ? b.iterations : -1);
    // quadratic near the solution: r_k+1 <= r_k^2 once r_k < 1e-3 (above the 1e-12 floor)
    for (std::size_t k = 0; k + 1 < a.residuals.size(); ++k) {
      const double r0 = a.residuals[k], r1 = a.residuals[k + 1];
      if (r0 < 1e-3 && r0 > 0 && r1 > 1e-12) {
        res.worst_order = std::min(res.worst_order, std::log(r1) / std::log(r0));
        if (r1 > r0 * r0) res.quadratic = false;
      }
    }
    const ij_state &p = cons.point(0);
    res.g.push_back(cons.g());
    res.tau.push_back(p.tau);
    res.sigma.push_back(p.sigma);
    res.u.push_back(p.u);
    if (print) {
      std::printf("step %2zu  a %.3f mm  shear %.4f mm  tau0 %.6f sigma0 %.6f MPa  iterations: consistent %d, start-of-step %d%s\n",
                  n + 1, acts[n], cons.g() - g_before, p.tau, p.sigma, res.it_consistent.back(), res.it_start.back(),
                  b.converged ? "" : " (not converged in 200)");
      std::printf("   consistent residuals:");
      for (double r : a.residuals) std::printf(" %.2e", r);
      std::printf("\n   start-of-step residuals:");
      const std::size_t shown = S.verbose ? b.residuals.size() : std::min<std::size_t>(b.residuals.size(), 8);
      for (std::size_t k = 0; k < shown; ++k) std::printf(" %.2e", b.residuals[k]);
      if (shown < b.residuals.size()) std::printf(" ... %.2e", b.residuals.back());
      std::printf("\n");
    }
  }
  return res;
}

// The drive path at the host's shear displacements (point 0's path; with
// e = 0 every point follows it): max differences of tau, sigma [MPa], u [mm].
double drive_difference(const Setup &S, const RunResult &r) {
  namespace ij = infilljoint;
  ij::Model m;
  if (S.extended) {
    ij::Parameters p;
    for (const NamedValue &nv : extended_set) p.*(ij::find_parameter(nv.name)->member) = nv.value;
    if (m.set(p) != ij::Status::ok) return 1e300;
  }
  ij::State s;
  s.sigma = S.sigma0;
  std::vector<ij::Leg> legs;
  for (double g : r.g) legs.push_back(S.cns ? ij::Leg::cns(g, S.K) : ij::Leg::cnl(g));
  ij::Path path;
  if (ij::drive(m, s, legs, 1, S.tol, path) != ij::Status::ok) return 1e300;
  double d = 0.0;
  for (std::size_t n = 0; n < r.g.size(); ++n)
    d = std::max({d, std::fabs(path.tau[n + 1] - r.tau[n]), std::fabs(path.sigma[n + 1] - r.sigma[n]),
                  std::fabs(path.u[n + 1] - r.u[n])});
  return d;
}

}  // namespace

int main(int argc, char **argv) {
  Setup S;
  bool check = false;
  int refine = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto val = [&] {
      if (i + 1 >= argc) { std::fprintf(stderr, "%s needs a value\n", argv[i]); std::exit(2); }
      return std::atof(argv[++i]);
    };
    if (k == "--mode") { const std::string v = argv[++i]; S.cns = v == "cns"; }
    else if (k == "--K") S.K = val();
    else if (k == "--sigma0") S.sigma0 = val();
    else if (k == "--points") S.points = static_cast<int>(val());
    else if (k == "--eccentric") S.e = val();
    else if (k == "--refine") refine = static_cast<int>(val());
    else if (k == "--extended") S.extended = true;
    else if (k == "--tol") S.tol = val();
    else if (k == "--verbose") S.verbose = true;
    else if (k == "--check") check = true;
    else { std::fprintf(stderr, "unknown argument %s\n", argv[i]); return 2; }
  }
  if (S.cns && !(S.K > 0)) S.K = 5.0;
  ij_model *m = ij_model_create();
  if (S.extended)
    for (const NamedValue &nv : extended_set)
      if (ij_model_set(m, nv.name, nv.value) != IJ_OK) { std::fprintf(stderr, "cannot set %s\n", nv.name); return 2; }
  std::printf("newton_host: %s%s, sigma0 %.3g MPa, %d points, eccentricity %.3g mm, tol %.0e%s\n", S.cns ? "CNS K = " : "CNL",
              S.cns ? std::to_string(S.K).c_str() : "", S.sigma0, S.points, S.e, S.tol,
              S.extended ? ", extended relation (DEM-like parameters, every extension on)" : "");
  const RunResult r = run(m, S, refine, true);
  long sum_c = 0, sum_s = 0, fail_s = 0;
  for (std::size_t n = 0; n < r.it_consistent.size(); ++n) {
    sum_c += r.it_consistent[n];
    if (r.it_start[n] < 0) ++fail_s; else sum_s += r.it_start[n];
  }
  std::printf("iterations per step: consistent tangent mean %.2f; start-of-step moduli mean %.2f (%ld steps not converged in 200)\n",
              double(sum_c) / r.it_consistent.size(), fail_s < long(r.it_start.size()) ? double(sum_s) / (r.it_start.size() - fail_s) : 0.0, fail_s);
  std::printf("smallest observed order near the solution: %.2f\n", r.worst_order);
  bool ok = r.all_converged && r.quadratic;
  if (S.e == 0.0) {
    // The host's path against drive: the host's increment is straight in
    // (gamma, u) within a load step, drive follows the CNL/CNS condition
    // along it, so they differ at first order in the load step.
    const double d1 = drive_difference(S, r);
    const RunResult r4 = run(m, S, 4 * refine, false);
    const double d4 = drive_difference(S, r4);
    std::printf("max difference to drive (tau, sigma MPa; u mm): load steps as above %.3g, 4x finer %.3g (ratio %.2f)\n",
                d1, d4, d1 / d4);
    ok = ok && d4 < d1 / 2.0;
  }
  ij_model_destroy(m);
  if (check) {
    std::printf("%s\n", ok ? "check passed" : "CHECK FAILED");
    return ok ? 0 : 1;
  }
  return 0;
}
