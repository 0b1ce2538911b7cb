// block_host: the reference explicit host of docs/block-code.md, linked only
// through the C ABI. Subcommands (SI inside; options in paper units where
// marked):
//
//   block_host shear  --mode cnl|cns [--sigma0 MPa] [--K MPa/mm] [--gamma mm]
//                     [--rate m/s] [--contacts N] [--reference ref.csv]
//                     [--out host.csv] [--check REL]
//   block_host convergence --mode cnl|cns --reference ref.csv [--rates r1,r2,..]
//                     [--out-prefix P] [--check REL] [--damping local|drift]
//   block_host incline --beta DEG [--sigma MPa] [--start line|virgin] [--check]
//                     [--out trace.csv] [--safety F]
//   block_host many   [--contacts N] [--steps S]
#include <cstring>
#include <map>

#include "host.hpp"

using namespace host;

namespace {

struct Args {
  std::map<std::string, std::string> kv;
  Args(int argc, char **argv, int from) {
    for (int i = from; i < argc; ++i) {
      std::string k = argv[i];
      if (k.rfind("--", 0) != 0) { std::fprintf(stderr, "bad argument %s\n", argv[i]); std::exit(2); }
      k = k.substr(2);
      if (i + 1 < argc && std::strncmp(argv[i + 1], "--", 2) != 0) kv[k] = argv[++i];
      else kv[k] = "1";
    }
  }
  bool has(const std::string &k) const { return kv.count(k) != 0; }
  double num(const std::string &k, double def) const { return has(k) ? std::atof(kv.at(k).c_str()) : def; }
  std::string str(const std::string &k, const std::string &def) const { return has(k) ? kv.at(k) : def; }
};

// ---- direct shear of a two-block joint --------------------------------------

struct ShearSetup {
  bool cns = false;
  double sigma0 = 1e6;      // Pa
  double K = 0.0;           // Pa/m (normal spring per unit area)
  double gamma_max = 2e-3;  // m
  double rate = 1e-3;       // m/s
  std::size_t contacts = 10;
  double alpha = 0.8;       // local damping of the normal degree of freedom
  double drift = 0.01;      // running-mean weight of the drift velocity (0: plain local damping)
  double L = 0.1, depth = 1.0, height = 0.1, density = 2650.0;
};

struct ShearResult {
  Path path;
  long cycles = 0;
  double seconds = 0.0;
};

// The lower block is fixed; the upper block is driven along the joint at
// `rate` (a shear box: x velocity prescribed, rotation fixed) and is free
// normal to it, under a constant load sigma0 A (CNL) or a spring
// sigma0 A + K A (y - y0) (CNS: dilation y > y0 raises the load).
ShearResult direct_shear(const ij_model *m, const ShearSetup &c, const Options &opt) {
  Block b;
  b.m = c.density * c.L * c.height * c.depth;
  b.I = b.m * (c.L * c.L + c.height * c.height) / 12.0;
  b.fixed[0] = b.fixed[2] = true;
  b.v[0] = c.rate;
  b.alpha[1] = c.alpha;
  b.drift = c.drift;
  Joint j;
  j.yoff = -0.5 * c.height;
  j.discretise(m, c.contacts, c.L, c.depth, 0.0, c.sigma0);
  const double A = j.total_area();
  auto load = [&](const Block &blk, double F[3]) { F[1] -= (c.sigma0 + c.K * blk.x[1]) * A; };
  ShearResult r;
  r.path.push(0, 0, 0, c.sigma0);
  double dt = stable_dt(m, b, j, opt.safety);
  const double t0 = now_seconds();
  while (j.mean(&ij_state::gamma) < c.gamma_max) {
    if (r.cycles % opt.dt_every == 0) dt = stable_dt(m, b, j, opt.safety);
    cycle(m, b, j, dt, opt.tol, load);
    ++r.cycles;
    r.path.push(j.mean(&ij_state::gamma), j.mean(&ij_state::u), j.mean(&ij_state::tau), j.mean(&ij_state::sigma));
  }
  r.seconds = now_seconds() - t0;
  return r;
}

ShearSetup shear_setup(const Args &a) {
  ShearSetup c;
  c.cns = a.str("mode", "cnl") == "cns";
  c.sigma0 = a.num("sigma0", 1.0) * 1e6;
  c.K = c.cns ? a.num("K", 5.0) * 1e9 : 0.0;  // MPa/mm -> Pa/m
  c.gamma_max = a.num("gamma", 2.0) * 1e-3;
  c.rate = a.num("rate", 1e-3);
  c.contacts = static_cast<std::size_t>(a.num("contacts", 10));
  c.alpha = a.num("alpha", 0.8);
  // --damping local: Cundall's local damping on v; --damping drift (default):
  // the same on v minus its running mean, which leaves steady dilation undamped.
  c.drift = a.str("damping", "drift") == "local" ? 0.0 : a.num("drift", 0.01);
  return c;
}

int cmd_shear(const Args &a) {
  ij_model *m = si_model();
  const ShearSetup c = shear_setup(a);
  const ShearResult r = direct_shear(m, c, Options{});
  std::printf("direct shear (%s): rate %.3g m/s, %zu contacts, %ld cycles, %.2f s\n", c.cns ? "CNS" : "CNL", c.rate,
              c.contacts, r.cycles, r.seconds);
  const std::size_t n = r.path.size() - 1;
  std::printf("  end: gamma %.4f mm  u %.5f mm  tau %.5f MPa  sigma %.5f MPa\n", r.path.gamma[n] * 1e3,
              r.path.u[n] * 1e3, r.path.tau[n] * 1e-6, r.path.sigma[n] * 1e-6);
  if (a.has("out")) write_csv(a.str("out", ""), r.path, std::max<std::size_t>(1, r.path.size() / 2000));
  int rc = 0;
  if (a.has("reference")) {
    const Path ref = read_csv(a.str("reference", ""));
    const Deviation d = deviation(r.path, ref);
    std::printf("  deviation from the driver path: tau %.3e  u %.3e (relative to max |tau|, max |u|)\n", d.tau, d.u);
    if (a.has("check") && !(std::max(d.tau, d.u) <= a.num("check", 0.01))) {
      std::printf("FAIL: deviation above %g\n", a.num("check", 0.01));
      rc = 1;
    }
  }
  ij_model_destroy(m);
  return rc;
}

int cmd_convergence(const Args &a) {
  ij_model *m = si_model();
  ShearSetup c = shear_setup(a);
  const Path ref = read_csv(a.str("reference", ""));
  std::vector<double> rates;
  {
    std::stringstream ss(a.str("rates", "0.1,0.03,0.01,0.003,0.001"));
    std::string item;
    while (std::getline(ss, item, ',')) rates.push_back(std::atof(item.c_str()));
  }
  std::printf("# direct shear %s, sigma0 = %g MPa, K = %g MPa/mm, gamma to %g mm, %zu contacts, %s damping (alpha %g)\n",
              c.cns ? "CNS" : "CNL", c.sigma0 * 1e-6, c.K * 1e-9, c.gamma_max * 1e3, c.contacts,
              c.drift > 0 ? "drift-local" : "local", c.alpha);
  std::printf("# %-10s %-10s %-12s %-12s %-12s %s\n", "rate_m/s", "cycles", "dgamma/cyc_m", "err_tau", "err_u", "seconds");
  double prev = 1e300;
  bool monotone = true;
  double last = 0.0;
  for (double v : rates) {
    c.rate = v;
    const ShearResult r = direct_shear(m, c, Options{});
    const Deviation d = deviation(r.path, ref);
    std::printf("  %-10.3g %-10ld %-12.3e %-12.3e %-12.3e %.2f\n", v, r.cycles, c.gamma_max / r.cycles, d.tau, d.u,
                r.seconds);
    const double e = std::max(d.tau, d.u);
    if (e > prev * 1.05) monotone = false;
    prev = e;
    last = e;
    if (a.has("out-prefix")) {
      char name[256];
      std::snprintf(name, sizeof name, "%s_rate%g.csv", a.str("out-prefix", "").c_str(), v);
      write_csv(name, r.path, std::max<std::size_t>(1, r.path.size() / 2000));
    }
  }
  ij_model_destroy(m);
  if (a.has("check")) {
    if (!monotone) { std::printf("FAIL: the error does not fall with the rate\n"); return 1; }
    if (!(last <= a.num("check", 0.01))) { std::printf("FAIL: slowest-rate error %g above %g\n", last, a.num("check", 0.01)); return 1; }
  }
  return 0;
}

// ---- block on an inclined joint under gravity ----------------------------------

// Joint-aligned frame: x down the slope, y normal. Gravity g (sin b, -cos b).
// The contacts start at the normal stress of the block's weight (tau = 0);
// the down-slope component of gravity acts from t = 0.
int cmd_incline(const Args &a) {
  ij_model *m = si_model();
  double phi_deg;
  ij_model_get(m, "phi_deg", &phi_deg);
  const double pi = 3.14159265358979323846, g = 9.81;
  const double beta = a.num("beta", 35.0) * pi / 180.0, tphi = std::tan(phi_deg * pi / 180.0);
  // A rock column of width L whose height H gives the normal stress --sigma
  // (MPa, default 10): the acceleration on the line does not depend on H, but
  // the relation does depend on sigma (N_u ~ sigma^(1/3)); below a few MPa a
  // virgin joint under constant normal load never reaches the line (see
  // docs/block-code.md).
  const double L = 1.0, depth = 1.0, density = 2650.0;
  const double H = a.num("sigma", 10.0) * 1e6 / (density * g * std::cos(a.num("beta", 35.0) * pi / 180.0));
  Block b;
  b.m = density * L * H * depth;
  b.I = b.m * (L * L + H * H) / 12.0;
  b.fixed[2] = true;  // translation only (the column is kept from toppling)
  const bool slides = std::tan(beta) > tphi;
  // Damping: normal always; shear only below phi (quasi-static loading). Above
  // phi the shear DOF is undamped so that the sliding acceleration is physical.
  b.alpha[0] = slides ? 0.0 : 0.8;
  b.alpha[1] = a.num("alpha-normal", slides ? 0.0 : 0.8);
  b.drift = a.num("drift", 0.0);
  Joint j;
  j.yoff = -0.5 * H;
  const std::size_t n = static_cast<std::size_t>(a.num("contacts", 10));
  const double sigma0 = b.m * g * std::cos(beta) / (L * depth);
  // --start line: a pre-sheared joint, tau = sigma tan(phi) down the slope
  // (on the Mohr-Coulomb line from the start); --start virgin: tau = 0.
  const bool on_line = a.str("start", "line") == "line";
  j.discretise(m, n, L, depth, on_line ? sigma0 * tphi : 0.0, sigma0);
  // the joint pushes back up the slope: tau of the joint on the block is -tau
  auto gravity = [&](const Block &blk, double F[3]) {
    F[0] += blk.m * g * std::sin(beta);
    F[1] -= blk.m * g * std::cos(beta);
  };
  const double a_theory = slides ? g * (std::sin(beta) - std::cos(beta) * tphi) : 0.0;
  std::printf("block on a joint inclined at %.2f deg (phi = %.2f deg), sigma = %.4g MPa (column height %.4g m)\n",
              beta * 180 / pi, phi_deg, sigma0 * 1e-6, H);
  Options opt;
  opt.safety = a.num("safety", opt.safety);
  double dt = stable_dt(m, b, j, opt.safety);
  std::FILE *trace = a.has("out") ? std::fopen(a.str("out", "").c_str(), "w") : nullptr;
  if (trace) std::fprintf(trace, "t_s,x_m,v_mps,u_m,tau_over_sigma,sliding\n");
  double t = 0.0;
  long cycles = 0;
  int rc = 0;
  if (slides) {
    // Run until every contact is on the Mohr-Coulomb line, then measure the
    // acceleration by a least-squares slope of v(t) over the next --window seconds (2 s).
    double t_on = -1, x_on = 0, u_on = 0;
    std::vector<double> ts, vs;
    const double t_end = a.num("time", 20.0), window = a.num("window", 2.0);
    while (t < t_end) {
      if (cycles % opt.dt_every == 0) dt = stable_dt(m, b, j, opt.safety);
      cycle(m, b, j, dt, opt.tol, gravity);
      ++cycles;
      t += dt;
      bool all = true;
      for (const auto &s : j.s) all = all && (s.flags & IJ_FLAG_SLIDING);
      if (trace)
        std::fprintf(trace, "%.6g,%.6g,%.6g,%.6g,%.6g,%d\n", t, b.x[0], b.v[0], j.mean(&ij_state::u),
                     j.mean(&ij_state::tau) / j.mean(&ij_state::sigma), all ? 1 : 0);
      if (all && t_on < 0) { t_on = t; x_on = b.x[0]; u_on = j.mean(&ij_state::u); }
      if (t_on >= 0) {
        ts.push_back(t - 0.5 * dt);  // v is at t - dt/2
        vs.push_back(b.v[0]);
        if (t - t_on > window) break;
      }
    }
    if (t_on < 0) {
      std::printf("  never on the Mohr-Coulomb line within %.3g s: slip %.4g m, velocity %.4g m/s, tau/sigma %.4f (tan phi %.4f), u %.4g m\n",
                  t, b.x[0], b.v[0], j.mean(&ij_state::tau) / j.mean(&ij_state::sigma), tphi, j.mean(&ij_state::u));
      return a.has("check") ? 1 : 0;
    }
    double mt = 0, mv = 0;
    for (std::size_t i = 0; i < ts.size(); ++i) { mt += ts[i]; mv += vs[i]; }
    mt /= ts.size(); mv /= ts.size();
    double sxy = 0, sxx = 0;
    for (std::size_t i = 0; i < ts.size(); ++i) { sxy += (ts[i] - mt) * (vs[i] - mv); sxx += (ts[i] - mt) * (ts[i] - mt); }
    const double acc = sxy / sxx;
    const double rel = std::fabs(acc - a_theory) / a_theory;
    std::printf("  pre-peak: on the line after %.4f s, slip %.4g mm, normal displacement %.4g mm (closure > 0)\n", t_on,
                x_on * 1e3, u_on * 1e3);
    std::printf("  sliding acceleration %.6f m/s^2, g (sin b - cos b tan phi) = %.6f m/s^2, relative error %.2e\n", acc,
                a_theory, rel);
    // On the line from the start the relation is exactly Coulomb in forward
    // shear (G_gamma^+ = N_gamma^+ = 0): the acceleration is exact. From a
    // virgin joint the pre-peak dilation sets the column vibrating normal to
    // the joint, contacts leave and re-enter the line: only close on average.
    if (a.has("check") && !(rel < (on_line ? 1e-9 : 0.1))) { std::printf("FAIL\n"); rc = 1; }
  } else {
    // Quasi-static: the block creeps to rest at tau/sigma = tan(beta).
    double vmax = 0;
    while (t < 2.0) {
      if (cycles % opt.dt_every == 0) dt = stable_dt(m, b, j, opt.safety);
      cycle(m, b, j, dt, opt.tol, gravity);
      ++cycles;
      t += dt;
      vmax = std::max(vmax, std::fabs(b.v[0]));
      if (trace && cycles % 10 == 0)
        std::fprintf(trace, "%.6g,%.6g,%.6g,%.6g,%.6g,%d\n", t, b.x[0], b.v[0], j.mean(&ij_state::u),
                     j.mean(&ij_state::tau) / j.mean(&ij_state::sigma), 0);
    }
    bool any = false;
    for (const auto &s : j.s) any = any || (s.flags & IJ_FLAG_SLIDING);
    const double ratio = j.mean(&ij_state::tau) / j.mean(&ij_state::sigma);
    // Reference: the CNL path to tau = sigma0 tan(beta) (a 3D step under
    // constant normal load along one axis is exactly the 2D relation).
    ij_state3d r;
    ij_state3d_init(m, &r, 0.0, 0.0, sigma0);
    const double target = sigma0 * std::tan(beta), dg = 1e-7;
    ij_state3d prev = r;
    while (r.tau1 < target) { prev = r; if (ij_step3d_cns(m, &r, dg, 0.0, 0.0, 1e-10)) break; }
    const double g_ref = prev.gamma1 + (target - prev.tau1) / (r.tau1 - prev.tau1) * dg;
    const double rel = std::fabs(b.x[0] - g_ref) / g_ref;
    if (on_line)
      std::printf("  at rest: slip %.5g mm (back up the slope: the joint unloads from the line at G_gamma0)\n", b.x[0] * 1e3);
    else
      std::printf("  at rest: slip %.5g mm (quasi-static CNL path to tau = sigma tan(beta): %.5g mm; the sudden load overshoots)\n",
                  b.x[0] * 1e3, g_ref * 1e3);
    (void)rel;
    std::printf("  tau/sigma = %.6f (tan beta = %.6f), final |v| = %.2e m/s, largest |v| = %.2e m/s, any contact on the line: %s\n",
                ratio, std::tan(beta), std::fabs(b.v[0]), vmax, any ? "yes" : "no");
    if (a.has("check") && !(std::fabs(b.v[0]) < 1e-6 && !any && std::fabs(ratio - std::tan(beta)) < 1e-3)) {
      std::printf("FAIL\n");
      rc = 1;
    }
  }
  if (trace) std::fclose(trace);
  ij_model_destroy(m);
  return rc;
}

// ---- many contacts ------------------------------------------------------------

int cmd_many(const Args &a) {
  ij_model *m = si_model();
  ShearSetup c;
  c.contacts = static_cast<std::size_t>(a.num("contacts", 100000));
  c.rate = 1e-2;
  const long steps = static_cast<long>(a.num("steps", 50));
  // The same shear box, its joint cut into many contacts; compare with 10.
  auto run = [&](std::size_t n, long cycles, double &seconds) {
    Block b;
    b.m = c.density * c.L * c.height * c.depth;
    b.I = b.m * (c.L * c.L + c.height * c.height) / 12.0;
    b.fixed[0] = b.fixed[2] = true;
    b.v[0] = c.rate;
    Joint j;
    j.yoff = -0.5 * c.height;
    j.discretise(m, n, c.L, c.depth, 0.0, c.sigma0);
    const double A = j.total_area();
    auto load = [&](const Block &, double F[3]) { F[1] -= c.sigma0 * A; };
    Block probe = b;
    Joint small;
    small.yoff = j.yoff;
    small.discretise(m, 10, c.L, c.depth, 0.0, c.sigma0);
    const double dt = stable_dt(m, probe, small, 0.5);  // same dt for every n
    const double t0 = now_seconds();
    for (long k = 0; k < cycles; ++k) cycle(m, b, j, dt, 1e-8, load);
    seconds = now_seconds() - t0;
    for (int s : j.status) if (s != IJ_OK) die("contact", s);
    return std::make_pair(j.mean(&ij_state::tau), j.mean(&ij_state::u));
  };
  double t_big, t_small;
  const auto big = run(c.contacts, steps, t_big);
  const auto ref = run(10, steps, t_small);
  std::printf("many contacts: %zu contacts x %ld cycles through ij_step_batch: %.3f s, %.3f us per contact-cycle\n",
              c.contacts, steps, t_big, 1e6 * t_big / (double(c.contacts) * steps));
  const double dtau = std::fabs(big.first - ref.first) / std::fabs(ref.first);
  const double du = std::fabs(big.second - ref.second) / std::fabs(ref.second);
  std::printf("  mean tau %.8g Pa, u %.8g m; same run with 10 contacts: relative differences %.1e, %.1e\n", big.first,
              big.second, dtau, du);
  ij_model_destroy(m);
  return (dtau < 1e-8 && du < 1e-8) ? 0 : 1;
}

}  // namespace

int main(int argc, char **argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s shear|convergence|incline|many [options]\n", argv[0]);
    return 2;
  }
  const std::string cmd = argv[1];
  const Args a(argc, argv, 2);
  if (cmd == "shear") return cmd_shear(a);
  if (cmd == "convergence") return cmd_convergence(a);
  if (cmd == "incline") return cmd_incline(a);
  if (cmd == "many") return cmd_many(a);
  std::fprintf(stderr, "unknown command %s\n", cmd.c_str());
  return 2;
}
