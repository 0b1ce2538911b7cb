// jmodel_host: drives the 3DEC/UDEC plugin (plugins/itasca) exactly as 3DEC
// does and checks it against the relation (infilljoint::drive) and the
// interface's rules. Exit code 0 when every check passes.
//   jmodel_host interface|shear|states|restore|incline|incline_turned PLUGIN_FILE
//   jmodel_host table PLUGIN_FILE             prints the property table of docs/guides/3dec.md
//   jmodel_host doc PLUGIN_FILE DOC_FILE      checks that DOC_FILE holds that table
// Every command also checks the SDK allocator's balance (the stand-in's
// tagging imalloc / ifree abort on a block freed by the wrong allocator).
#include <cfloat>
#include <fstream>
#include <sstream>

#include "host.hpp"  // the reference block host (examples/): Block, advance
#include "infilljoint.h"
#include "infilljoint/infilljoint.hpp"
#include "jmodel_host.hpp"

using namespace jhost;
namespace ij = infilljoint;

namespace {

const double pi = 3.14159265358979323846, A = 0.01;  // a 0.1 m x 0.1 m subcontact
const Index slip_now = 1, tension_now = 2, slip_past = 4, tension_past = 8;

ij::Model si_model() {
  ij::Model m;
  if (m.set(ij::Parameters{}.scaled(1e6, 1e-3)) != ij::Status::ok) std::exit(2);
  return m;
}
const ij::Model model_si = si_model();
const double tphi = model_si.t;

// Gershgorin bounds of the relation's moduli at (tau, sigma): what a run uses.
void gershgorin(double tau, double sigma, double &kn, double &ks) {
  const ij::ModuliPair P = ij::moduli(model_si, tau, sigma);
  ks = std::max(std::fabs(P.plus(0, 0)), std::fabs(P.minus(0, 0))) + std::max(std::fabs(P.plus(0, 1)), std::fabs(P.minus(0, 1)));
  kn = std::max(std::fabs(P.plus(1, 0)), std::fabs(P.minus(1, 0))) + std::max(std::fabs(P.plus(1, 1)), std::fabs(P.minus(1, 1)));
}

ij::Path reference(double tau0, double sigma0, const std::vector<ij::Leg> &legs, int points) {
  ij::State s;
  s.tau = tau0;
  s.sigma = sigma0;
  ij::Path p;
  if (ij::drive(model_si, s, legs, points, 1e-10, p) != ij::Status::ok) { std::fprintf(stderr, "drive failed\n"); std::exit(2); }
  return p;
}

bool has(const std::string &text, int code) { return text.find(ij_status_message(code)) != std::string::npos; }

// The plugin file's stem as Itasca's examples name it in the extern
// getName(): the file name without the platform's prefix, the extension,
// the "_debug" suffix and the three-digit major version; "d" appended for a
// debug file (jmodelyopi007.dll: "jmodelyopi"; debug: "jmodelyopid").
std::string exported_name(std::string file) {
  file = file.substr(file.find_last_of("/\\") + 1);
  file = file.substr(0, file.find('.'));
  if (file.rfind("lib", 0) == 0) file = file.substr(3);
  const bool debug = file.size() > 6 && file.compare(file.size() - 6, 6, "_debug") == 0;
  if (debug) file.resize(file.size() - 6);
  file.resize(file.size() - 3);  // the ### of the major version
  return debug ? file + "d" : file;
}

// ---- interface: exports, names, properties, stiffness, scaling, energies ----------
// The exports, the names and the properties of the prototype.
void interface_names(const Plugin &plug, const std::string &file, JointModel *proto) {
  check(plug.name() == exported_name(file) && narrow(proto->getName()) == "infilljoint",
        "getName: the file's stem \"" + exported_name(file) + "\" (export), L\"infilljoint\" (model, the name users assign)");
  check(plug.minor() == proto->getMinorVersion(), "extern getMinorVersion equals the model's");
  check(plug.major() == IJ_JMODEL_MAJOR, "extern getMajorVersion: the interface version of the file name (" + std::to_string(IJ_JMODEL_MAJOR) + ")");
  check(narrow(proto->getStates()) == "slip-n,tension-n,slip-p,tension-p", "getStates");
  // properties: the C ABI's names in order, then tolerance; SI values
  bool names = property_count(*proto) == ij_parameter_count() + 1;
  for (std::size_t i = 0; i < ij_parameter_count(); ++i)
    names = names && property_index(*proto, ij_parameter_name(i)) == i + 1;
  check(names && property_index(*proto, "tolerance") == ij_parameter_count() + 1, "properties: the C ABI names (base 1), then tolerance");
  check(property_index(*proto, "PHI_DEG") == property_index(*proto, "phi_deg") &&
            property_index(*proto, "Friction") == property_index(*proto, "phi_deg"),
        "names case-insensitive; synonym friction = phi_deg");
  check(get(*proto, "G_gamma0") == 3.8e9 && get(*proto, "sigma_ref") == 1e6 && get(*proto, "tolerance") == 1e-8,
        "SI defaults: G_gamma0 3.8e9 Pa/m, sigma_ref 1e6 Pa, tolerance 1e-8");
  check(num(proto->getProperty(999)) == 0.0 && num(proto->getProperty(0)) == 0.0, "getProperty(999), (0): 0.0");
  check(has(thrown([&] { proto->setProperty(999, prop(1.0)); }), IJ_E_UNKNOWN_PARAMETER), "setProperty(999) throws");
  const std::string e = thrown([&] { set(*proto, "N_u0", NaN); });
  check(has(e, IJ_E_PARAMETER) && get(*proto, "N_u0") == 2e10, "NaN property: exception with IJ_E_PARAMETER's text, value kept");
  std::printf("    (%s)\n", e.c_str());
}

// The stiffness for the time step of a fresh clone that never ran.
void interface_stiffness(const JointModel &cf) {
  const double kn = cf.getMaxNormalStiffness(), ks = cf.getMaxShearStiffness();
  double kn_ref, ks_ref;
  gershgorin(0.0, 1e6, kn_ref, ks_ref);
  check(std::isfinite(kn) && std::isfinite(ks) && kn >= kn_ref && ks >= ks_ref && ks >= 3.8e9 && kn >= 2.7 * 2e10,
        "fresh clone: max stiffnesses finite, >= the moduli at sigma_ref, >= G_gamma0 and N_u^-");
  std::printf("    kn %.4g Pa/m (moduli bound %.4g), ks %.4g Pa/m (%.4g)\n", kn, kn_ref, ks, ks_ref);
}

// Properties one at a time, any order: phi_c = 30 before phi = 35; an invalid set refused at run.
void interface_property_order(Contact &c) {
  set(*c.model, "phi_c_deg", 30.0);
  set(*c.model, "phi_deg", 35.0);
  check(thrown([&] { c.run(DVect3(1e-6, 0, 0), 0.0); }).empty(), "phi_c_deg = 30 then phi_deg = 35: runs");
  c.s.shear_force_ = DVect3(-0.5 * c.s.normal_force_, 0, 0);
  const double ratio = strength_ratio(*c.model, c.s);
  check(std::fabs(ratio - std::tan(35 * pi / 180) / 0.5) < 1e-12, "stress-strength ratio tan(phi) sigma / tau with the new phi");
  set(*c.model, "phi_c_deg", 40.0);
  const Snapshot before(c.s);
  const std::string bad = thrown([&] { c.model->run(3, &c.s); });
  check(has(bad, IJ_E_PARAMETER) && bad.find("phi_c_deg") != std::string::npos && Snapshot(c.s) == before,
        "an invalid set (phi_c > phi): run throws naming phi_c_deg, State unchanged");
  std::printf("    (%s)\n", bad.c_str());
  set(*c.model, "phi_c_deg", 20.0);
  check(thrown([&] { c.run(DVect3(1e-6, 0, 0), 0.0); }).empty(), "set fixed: the next cycle runs");
}

void interface_shared_sets(const JointModel &proto) {
  // Sub-contacts given equal sets share one adopted set (the plugin's
  // registry); each still runs the set it was given: p30 and q30 alike bit
  // for bit, r40 (adopted between them) stiffer in shear.
  {
    Contact p30(proto, A, 5e6 * A, DVect3(0, 0, 0)), r40(proto, A, 5e6 * A, DVect3(0, 0, 0)),
        q30(proto, A, 5e6 * A, DVect3(0, 0, 0));
    set(*p30.model, "phi_deg", 30.0);
    set(*r40.model, "phi_deg", 40.0);
    set(*q30.model, "phi_deg", 30.0);
    for (int k = 0; k < 400; ++k)
      for (Contact *q : {&p30, &r40, &q30}) q->run(DVect3(1e-5, 0, 0), 0.0);
    const double x30 = p30.tau() / p30.sigma(), x40 = r40.tau() / r40.sigma();
    check(Snapshot(p30.s) == Snapshot(q30.s) && get(*r40.model, "phi_deg") == 40.0 && get(*q30.model, "phi_deg") == 30.0 &&
              x40 > 1.05 * x30,
          "equal sets on different sub-contacts: the same bits; the set adopted between them (phi 40) its own path");
    std::printf("    (tau/sigma after 4 mm: %.6f at phi 30, %.6f at phi 40)\n", x30, x40);
  }
}

// The factor of safety, with tan(phi) and tan(phi_c) scaled.
void interface_scaling(Contact &c) {
  check(c.model->supportsPropertyScaling() && supports_ratio(*c.model), "supports scaling and the ratio");
  c.s.shear_force_ = DVect3(0, 0.1 * c.s.normal_force_, 0);  // inside the scaled cone too
  const double r0 = strength_ratio(*c.model, c.s);
  c.model->scaleProperties(0.5, {property_index(*c.model, "phi_deg")});
  check(std::fabs(std::tan(get(*c.model, "phi_deg") * pi / 180) - 0.5 * std::tan(35 * pi / 180)) < 1e-14 &&
            std::fabs(std::tan(get(*c.model, "phi_c_deg") * pi / 180) - 0.5 * std::tan(20 * pi / 180)) < 1e-14,
        "scaleProperties(0.5, phi): tan(phi) and tan(phi_c) halved");
  c.run(DVect3(0, 0, 0), 0.0);
  check(std::fabs(strength_ratio(*c.model, c.s) - 0.5 * r0) < 1e-12 * r0, "the ratio halves with them (after the next cycle)");
  c.s.normal_force_ = -1.0;
  check(strength_ratio(*c.model, c.s) == 0.0, "ratio 0 without compression");
}

// Energies: slip on the line at constant stress; recoverable strain energies.
void interface_energies(const JointModel &proto) {
  Contact w(proto, A, 1e4, DVect3(-tphi * 1e4, 0, 0));
  w.model->activateEnergy();
  const int n = 100;
  for (int k = 0; k < n; ++k) w.run(DVect3(1e-6, 0, 0), 0.0);
  const double slip = w.model->getEnergy(JointModel::kwESlip), expect = tphi * 1e4 * n * 1e-6;
  check(w.model->getEnergyActivated() && std::fabs(slip - expect) < 1e-9 * expect && w.model->getEnergyAccumulate(JointModel::kwESlip),
        "slip energy on the line: tan(phi) Fn x slip (accumulated)");
  const double es = w.model->getEnergy(JointModel::kwEStrainShear), ec = w.model->getEnergy(JointModel::kwEStrainCompression);
  const ij::ModuliPair P = ij::moduli(model_si, tphi * 1e6, 1e6);
  check(std::fabs(es - 0.5 * A * std::pow(tphi * 1e6, 2) / 3.8e9) < 1e-9 * es &&
            std::fabs(ec - A * 1e12 / ((2.0 - 1.0 / 3.0) * P.minus(1, 1))) < 1e-9 * ec &&
            w.model->getEnergy(JointModel::kwEStrainTension) == 0.0 && !w.model->getEnergyAccumulate(JointModel::kwEStrainShear),
        "strain energies: 0.5 A tau^2 / G_gamma0, A sigma^2 / ((2 - n) N_u^-), tension 0");
  std::printf("    energies (J): slip %.6g, strain-shear %.6g, strain-compression %.6g\n", slip, es, ec);
}

// UDEC's run(2, ...), isBonded, and properties that make a time-step stiffness infinite.
void interface_hosts(const JointModel &proto) {
  // UDEC calls run(2, ...) with the shear along one axis: the same relation
  Contact u2(proto, A, 1e4, DVect3(0, 0, 0)), u3(proto, A, 1e4, DVect3(0, 0, 0));
  bool same2d = true;
  for (int k = 0; k < 200; ++k) {
    for (Contact *c : {&u2, &u3}) {
      c->s.shear_disp_inc_ = DVect3(k < 150 ? 1e-6 : -1e-6, 0, 0);
      c->s.normal_disp_inc_ = 1e-8;
      c->model->run(c == &u2 ? 2 : 3, &c->s);
    }
    same2d = same2d && u2.s.normal_force_ == u3.s.normal_force_ && u2.s.shear_force_ == u3.s.shear_force_ &&
             u2.s.shear_force_.y() == 0.0 && u2.s.shear_force_.z() == 0.0;
  }
  check(same2d, "run(2, ...) (UDEC) = run(3, ...) for a shear along x; the force stays on the axis");
  // an extension reaches the relation by its property: with reversal_stiffness_ratio = 0.3 the
  // forward CND shear is the paper's (to the integrator's tolerance: an extended model takes the
  // scalar integrator, not the paper's explicit fast path), the shear back unloads more slowly
  {
    Contact a(proto, A, 5e6 * A, DVect3(0, 0, 0)), b(proto, A, 5e6 * A, DVect3(0, 0, 0));
    set(*b.model, "reversal_stiffness_ratio", 0.3);
    for (Contact *c : {&a, &b}) c->model->initialize(3, &c->s);  // as 3DEC does before it cycles
    double forward_gap = 0.0, tau_turn = 0.0;
    for (int k = 0; k < 250; ++k) {
      const DVect3 ds(k < 200 ? 1e-5 : -1e-5, 0, 0);  // 2 mm forward, 0.5 mm back (SI)
      a.run(ds, 0.0);
      b.run(ds, 0.0);
      if (k < 200) forward_gap = std::max(forward_gap, std::fabs(a.tau() - b.tau()) + std::fabs(a.sigma() - b.sigma()));
      if (k == 199) tau_turn = a.tau();
    }
    check(tau_turn > 1e6 && forward_gap < 1e-9 * tau_turn && b.tau() > a.tau() + 0.01 * tau_turn,
          "reversal_stiffness_ratio 0.3 by property: forward shear the paper's, the way back softer");
  }
  // isBonded: never (no tension, no cohesion), closed or open
  {
    Contact b(proto, A, 1e4, DVect3(0, 0, 0));
    b.run(DVect3(1e-6, 0, 0), -1e-7);
    const bool closed = b.model->isBonded(b.s);
    b.run(DVect3(0, 0, 0), 1e-3);
    check(!closed && (b.s.state_ & tension_now) && !b.model->isBonded(b.s), "isBonded: false, closed and open");
  }
  // a property that makes a time-step stiffness infinite is refused at setProperty, the value kept
  for (const auto &bad : {std::make_pair("N_gamma_dil", DBL_MAX), std::make_pair("sigma_ref", 5e-324),
                          std::make_pair("N_u0", DBL_MAX)}) {
    JointModel *m = proto.clone();
    const double before = get(*m, bad.first);
    const std::string e = thrown([&] { set(*m, bad.first, bad.second); });
    const double kn = m->getMaxNormalStiffness(), ks = m->getMaxShearStiffness();
    check(has(e, IJ_E_PARAMETER) && e.find(bad.first) != std::string::npos && e.find("infinite") != std::string::npos &&
              get(*m, bad.first) == before && std::isfinite(kn) && std::isfinite(ks),
          std::string(bad.first) + " = " + (bad.second > 1.0 ? "DBL_MAX" : "5e-324") + ": refused at setProperty (infinite stiffness), value kept");
    m->destroy();
  }
  std::printf("    (%s)\n", thrown([&] { JointModel *m = proto.clone(); set(*m, "N_gamma_dil", DBL_MAX); }).c_str());
}

int interface(const Plugin &plug, const std::string &file) {
  JointModel *proto = plug.instance();
  interface_names(plug, file, proto);
  JointModel *fresh = proto->clone();
  interface_stiffness(*fresh);
  Contact c(*proto, A, 1e4, DVect3(0, 0, 0));
  interface_property_order(c);
  interface_shared_sets(*proto);
  interface_scaling(c);
  interface_energies(*proto);
  interface_hosts(*proto);
  fresh->destroy();
  proto->destroy();
  return failures;
}

// ---- shear: closure, CND and CNL in three directions, opening ----------------------
struct Deviation {
  double tau = 0, sigma = 0, u = 0;
};

// CND or CNL along `dir` from (0, 1 MPa), 2000 steps of 1 um; CNL by a
// secant servo on the normal increment (trial runs on copies of the model).
Deviation shear(const JointModel &proto, const DVect3 &dir, bool cnl, bool &antiparallel, bool &stiff) {
  const int steps = 2000;
  const double h = 1e-6, Ft = 1e6 * A;
  const ij::Path ref = reference(0.0, 1e6, {cnl ? ij::Leg::cnl(steps * h) : ij::Leg::cnd(steps * h)}, steps);
  Contact c(proto, A, Ft, DVect3(0, 0, 0));
  JointModel *trial = proto.clone();
  double max_tau = 0, max_sigma = 0, max_u = 0;
  Deviation d;
  antiparallel = stiff = true;
  for (int k = 1; k <= steps; ++k) {
    double dn = 0.0;
    if (cnl) {  // secant on F(dn) = Fn after the run = Ft
      auto F = [&](double x) {
        trial->copy(c.model);
        HostState t = c.s;
        t.shear_disp_inc_ = dir * h;
        t.normal_disp_inc_ = x;
        trial->run(3, &t);
        return t.normal_force_ - Ft;
      };
      double x0 = 0.0, f0 = F(x0), x1 = f0 / (c.model->getMaxNormalStiffness() * A), f1 = F(x1);
      for (int it = 0; it < 30 && f1 != 0.0 && std::fabs(f1) > 1e-13 * Ft && f1 != f0; ++it) {
        const double x2 = x1 - f1 * (x1 - x0) / (f1 - f0);
        x0 = x1; f0 = f1; x1 = x2; f1 = F(x1);
      }
      dn = x1;
    }
    const double tau0 = c.tau(), sigma0 = c.sigma();
    c.run(dir * h, dn);
    const DVect3 F = c.s.shear_force_;
    const double cross = std::hypot(F.y() * dir.z() - F.z() * dir.y(), std::hypot(F.z() * dir.x() - F.x() * dir.z(), F.x() * dir.y() - F.y() * dir.x()));
    antiparallel = antiparallel && (F | dir) < 0.0 && cross <= 1e-12 * F.mag();
    double kn0, ks0, kn1, ks1;
    gershgorin(tau0, sigma0, kn0, ks0);
    gershgorin(c.tau(), c.sigma(), kn1, ks1);
    stiff = stiff && c.model->getMaxNormalStiffness() >= std::max(kn0, kn1) && c.model->getMaxShearStiffness() >= std::max(ks0, ks1);
    const double u = -c.s.normal_disp_;  // closure
    max_tau = std::max(max_tau, std::fabs(ref.tau[k]));
    max_sigma = std::max(max_sigma, ref.sigma[k]);
    max_u = std::max(max_u, std::fabs(ref.u[k]));
    d.tau = std::max(d.tau, std::fabs(c.tau() - ref.tau[k]));
    d.sigma = std::max(d.sigma, std::fabs(c.sigma() - ref.sigma[k]));
    d.u = std::max(d.u, std::fabs(u - ref.u[k]));
  }
  trial->destroy();
  d.tau /= max_tau;
  d.sigma /= max_sigma;
  d.u = max_u > 0.0 ? d.u / max_u : d.u;  // CND: u = 0
  return d;
}

int shear_paths(const Plugin &plug) {
  JointModel *proto = plug.instance();
  // virgin closure to 75 um (sigma ~ 1 MPa), 750 steps
  {
    const int steps = 750;
    const double h = 1e-7;
    const ij::Path ref = reference(0.0, 0.0, {ij::Leg::ctd_u(steps * h)}, steps);
    Contact c(*proto, A, 0.0, DVect3(0, 0, 0));
    double dev = 0, top = 0;
    bool ok = true;
    for (int k = 1; k <= steps; ++k) {
      c.run(DVect3(0, 0, 0), -h);
      ok = ok && c.s.dnop_ == -h && c.s.shear_force_.mag() == 0.0;
      dev = std::max(dev, std::fabs(c.sigma() - ref.sigma[k]));
      top = std::max(top, ref.sigma[k]);
    }
    std::printf("    virgin closure to %.4g MPa: deviation from drive %.2e of max sigma\n", top * 1e-6, dev / top);
    check(ok && dev <= 1e-3 * top, "virgin closure: sigma = drive CTD to 1e-3 of max sigma; dnop_ = the increment");
  }
  const double r = std::sqrt(0.5);
  const struct { const char *name; DVect3 dir; } dirs[] = {
      {"x", DVect3(1, 0, 0)}, {"y", DVect3(0, 1, 0)}, {"diagonal", DVect3(r, r, 0)}};
  double worst = 0;
  for (bool cnl : {false, true})
    for (const auto &dd : dirs) {
      bool anti, stiff;
      const Deviation d = shear(*proto, dd.dir, cnl, anti, stiff);
      std::printf("    %s along %-8s: deviation from drive: tau %.2e, sigma %.2e, u %.2e (of the max)\n", cnl ? "CNL" : "CND",
                  dd.name, d.tau, d.sigma, d.u);
      worst = std::max({worst, d.tau, d.sigma});
      check(d.tau <= 1e-3 && d.sigma <= 1e-3 && (!cnl || d.u <= 1e-3),
            std::string(cnl ? "CNL" : "CND") + " along " + dd.name + ": tau, sigma" + (cnl ? ", u" : "") +
                " = drive to 1e-3 of the max");
      check(anti, std::string("  force anti-parallel to the displacement (") + dd.name + ")");
      check(stiff, "  max stiffnesses never below the moduli bound at the start and end of each run");
    }
  std::printf("    largest deviation from drive over the six paths: %.2e\n", worst);

  // opening from 1 MPa, 2 um per call, and closing again
  {
    const double h = 2e-6;
    Contact c(*proto, A, 1e4, DVect3(0, 0, 0));
    ij::State s;
    s.sigma = 1e6;
    const double u_sep = 0.0 - [&] {  // the closure at which sigma reaches 0 (drive CTD to sigma 0)
      ij::Path p;
      ij::drive(model_si, s, {ij::Leg::ctd_sigma(0.0)}, 1, 1e-12, p);
      return s.u;
    }();
    bool never_negative = true, in_range = true, bits = true, separation_ok = false;
    double opened_at = -1;
    for (int k = 0; k < 20; ++k) {
      const double before = c.s.normal_force_;
      c.run(DVect3(0, 0, 0), h);
      never_negative = never_negative && c.s.normal_force_ >= 0.0;
      in_range = in_range && c.s.dnop_ >= 0.0 && c.s.dnop_ <= h;
      if (before > 0.0 && c.s.normal_force_ == 0.0) {
        opened_at = k * h + c.s.dnop_;
        separation_ok = std::fabs(opened_at - u_sep) <= 1e-6 * u_sep;
      }
      if (c.s.normal_force_ == 0.0) bits = bits && (c.s.state_ & tension_now) && c.s.shear_force_.mag() == 0.0;
    }
    std::printf("    opening: separation after %.6f um (drive CTD to sigma = 0: %.6f um)\n", opened_at * 1e6, u_sep * 1e6);
    check(never_negative && in_range, "opening: normal force never negative, dnop_ within [0, normal_disp_inc_]");
    check(separation_ok, "  dnop_ on the separating call: the part before separation (= drive to 1e-6)");
    check(bits, "  open: tension-n, forces zero");
    for (int k = 0; k < 30; ++k) c.run(DVect3(0, 0, 0), -h);
    check(c.s.normal_force_ > 0.0 && !(c.s.state_ & tension_now) && (c.s.state_ & tension_past), "closing: compression back, tension-p");
  }
  proto->destroy();
  return failures;
}

// ---- states: host forces outside the cone, tension, NaN, bits --------------------------
// The subcontact's forces in the relation's domain: finite compression, |Fs| within the cone.
bool inside(const Contact &c) {
  return std::isfinite(c.s.normal_force_) && c.s.normal_force_ >= 0.0 &&
         c.s.shear_force_.mag() <= tphi * c.s.normal_force_ * (1.0 + 1e-12);
}

// Not frozen: ten more cycles run, stay inside and move the forces.
bool moves_on(Contact &c) {
  bool ok = true;
  for (int k = 0; k < 10; ++k) {
    const double F0 = c.s.normal_force_;
    const DVect3 S0 = c.s.shear_force_;
    ok = ok && thrown([&] { c.run(DVect3(2e-6, 1e-6, 0), -1e-7); }).empty() && inside(c) &&
         (c.s.normal_force_ != F0 || !(c.s.shear_force_ == S0));
  }
  return ok;
}

const double Fn_states = 1e4;  // the normal force of the states checks, N

// Host forces outside the relation's domain are projected onto it and the subcontact moves on.
void states_projected(const JointModel &proto) {
  const double Fn = Fn_states;
  {
    Contact c(proto, A, Fn, DVect3(-(tphi * Fn + 1e-7), 0, 0));  // 1e-7 N above the line
    const std::string e = thrown([&] { c.run(DVect3(1e-7, 0, 0), 0.0); });
    check(e.empty() && inside(c) && (c.s.state_ & slip_now), "shear force 1e-7 N above the line: projected, slip-n, no exception");
    check(moves_on(c), "  and not frozen: the next cycles move");
  }
  {
    Contact c(proto, A, Fn, DVect3(-0.36 * Fn, -0.48 * Fn, 0));  // in situ tau/sigma = 0.6
    c.run(DVect3(0, 0, 0), 0.0);
    const DVect3 F = c.s.shear_force_;
    check(inside(c) && std::fabs(F.mag() - tphi * Fn) < 1e-9 * Fn && std::fabs(F.y() / F.x() - 0.48 / 0.36) < 1e-12 &&
              (c.s.state_ & slip_now),
          "in situ tau/sigma = 0.6: onto the line, direction kept, slip-n");
    check(moves_on(c), "  and not frozen");
  }
  {
    Contact c(proto, A, -1e-6, DVect3(0.3, 0, 0));  // tension
    const std::string e = thrown([&] { c.run(DVect3(0, 0, 0), 0.0); });
    check(e.empty() && c.s.normal_force_ == 0.0 && c.s.shear_force_.mag() == 0.0 && (c.s.state_ & tension_now),
          "tension -1e-6 N: open (forces 0), tension-n, no exception");
    for (int k = 0; k < 5; ++k) c.run(DVect3(0, 0, 0), -1e-6);
    check(c.s.normal_force_ > 0.0 && moves_on(c), "  closing re-engages; not frozen");
  }
  {  // zero increments still validate
    Contact c(proto, A, Fn, DVect3(0, 0, 0));
    c.s.normal_force_ = -5.0;
    c.run(DVect3(0, 0, 0), 0.0);
    check(c.s.normal_force_ == 0.0 && (c.s.state_ & tension_now), "zero increments: a host tension is still projected");
  }
}

// Degenerate subcontacts: a subnormal or zero area, an increment whose square overflows.
void states_degenerate(const JointModel &proto) {
  const double Fn = Fn_states;
  {  // a subnormal area with zero forces: sigma = tau = 0, no 0 * (1 / A) = NaN
    Contact c(proto, 5e-324, 0.0, DVect3(0, 0, 0));
    const std::string e = thrown([&] { c.run(DVect3(1e-6, 0, 0), -1e-7); });
    check(e.empty() && std::isfinite(c.s.normal_force_) && c.s.normal_force_ >= 0.0 && std::isfinite(c.s.shear_force_.x()),
          "area 5e-324, zero forces: runs (no exception), finite forces");
    if (!e.empty()) std::printf("    (%s)\n", e.c_str());
  }
  {  // a shear increment whose square overflows (|ds| = 2e154): not dropped as if it were 0
    Contact c(proto, A, Fn, DVect3(-0.2 * Fn, 0, 0)), zero(proto, A, Fn, DVect3(-0.2 * Fn, 0, 0));
    const std::string e = thrown([&] { c.run(DVect3(2e154, 0, 0), 0.0); });
    zero.run(DVect3(0, 0, 0), 0.0);
    const bool dropped = e.empty() && Snapshot(c.s) == Snapshot(zero.s);
    check(!dropped, "shear increment 2e154 m: not dropped (the run throws or the forces move)");
    std::printf("    (2e154: %s)\n", e.empty() ? "ran" : e.c_str());
  }
  {  // a zero-area subcontact: no exception, no force, the relation's state kept for later calls
    Contact c(proto, A, Fn, DVect3(-0.2 * Fn, 0, 0)), twin(proto, A, Fn, DVect3(-0.2 * Fn, 0, 0));
    c.run(DVect3(1e-6, 0, 0), -1e-7);
    twin.run(DVect3(1e-6, 0, 0), -1e-7);
    c.s.area_ = 0.0;
    c.s.normal_force_inc_ = NaN;
    const std::string e = thrown([&] { c.run(DVect3(1e-6, 0, 0), -1e-7); });
    check(e.empty() && c.s.normal_force_ == 0.0 && c.s.shear_force_.mag() == 0.0 && c.s.normal_force_inc_ == -twin.s.normal_force_ &&
              c.s.dnop_ == 0.0,
          "area 0: no exception, forces 0, increments consistent");
    c.s.area_ = A;
    c.s.normal_force_ = twin.s.normal_force_;
    c.s.shear_force_ = twin.s.shear_force_;
    c.run(DVect3(1e-6, 0, 0), -1e-7);
    twin.run(DVect3(1e-6, 0, 0), -1e-7);
    check(c.s.normal_force_ == twin.s.normal_force_ && (c.s.shear_force_ - twin.s.shear_force_).mag() == 0.0,
          "  area back: the call continues as if the zero-area call had not happened");
  }
}

// NaN and infinite inputs: an exception with the status text, State unchanged, next cycle normal.
void states_nonfinite(const JointModel &proto) {
  const double Fn = Fn_states;
  struct Bad { const char *what; void (*spoil)(HostState &); int code; };
  const Bad bad[] = {
      {"area NaN", [](HostState &s) { s.area_ = NaN; }, IJ_E_NONFINITE},
      {"area infinite", [](HostState &s) { s.area_ = HUGE_VAL; }, IJ_E_NONFINITE},
      {"area negative", [](HostState &s) { s.area_ = -1e-6; }, IJ_E_STATE},
      {"normal force NaN", [](HostState &s) { s.normal_force_ = NaN; }, IJ_E_NONFINITE},
      {"shear force infinite", [](HostState &s) { s.shear_force_.rx() = -HUGE_VAL; }, IJ_E_NONFINITE},
      {"normal increment NaN", [](HostState &s) { s.normal_disp_inc_ = NaN; }, IJ_E_NONFINITE},
      {"shear increment infinite", [](HostState &s) { s.shear_disp_inc_.ry() = HUGE_VAL; }, IJ_E_NONFINITE},
      {"normal force NaN, zero increments", [](HostState &s) { s.normal_force_ = NaN; s.normal_disp_inc_ = 0; s.shear_disp_inc_ = DVect3(0, 0, 0); }, IJ_E_NONFINITE},
  };
  for (const Bad &b : bad) {
    Contact c(proto, A, Fn, DVect3(-0.2 * Fn, 0, 0));
    c.run(DVect3(1e-6, 0, 0), -1e-7);
    HostState good = c.s;
    c.s.shear_disp_inc_ = DVect3(1e-6, 0, 0);
    c.s.normal_disp_inc_ = -1e-7;
    b.spoil(c.s);
    c.s.normal_force_inc_ = NaN;
    const Snapshot before(c.s);
    const std::string e = thrown([&] { c.model->run(3, &c.s); });
    const bool unchanged = Snapshot(c.s) == before;
    c.s = good;
    const std::string next = thrown([&] { c.run(DVect3(1e-6, 0, 0), -1e-7); });
    check(has(e, b.code) && unchanged && next.empty() && inside(c),
          std::string(b.what) + ": exception with the status text, State unchanged, next cycle normal");
  }
}

// The state bits: "now" of the last call becomes "past".
void states_bits(const JointModel &proto) {
  const double Fn = Fn_states;
  {  // state bits now -> past
    Contact c(proto, A, Fn, DVect3(-tphi * Fn, 0, 0));
    c.run(DVect3(1e-6, 0, 0), 0.0);
    const bool now = (c.s.state_ & slip_now) && !(c.s.state_ & slip_past);
    c.run(DVect3(0, 0, 0), 0.0);
    check(now && !(c.s.state_ & slip_now) && (c.s.state_ & slip_past), "bits: slip-n, then slip-p after a call without slip");
    c.run(DVect3(0, 0, 0), 1e-3);
    const bool open = c.s.state_ & tension_now;
    c.run(DVect3(0, 0, 0), -2e-3);
    check(open && !(c.s.state_ & tension_now) && (c.s.state_ & tension_past) && (c.s.state_ & slip_past), "bits: tension-n, then tension-p");
  }
}

int host_states(const Plugin &plug) {
  JointModel *proto = plug.instance();
  states_projected(*proto);
  states_degenerate(*proto);
  states_nonfinite(*proto);
  states_bits(*proto);
  proto->destroy();
  return failures;
}

// ---- save / restore, copy ------------------------------------------------------------
// The model's save() record (jmodelinfilljoint.cpp, format 2): what the
// host's base class wrote, magic IJJM, the format, the properties by name,
// the subcontact's state (8 doubles, flags, projections, energy switch).
struct Record {
  std::string head;  // up to and with the magic
  std::uint32_t format = 0;
  std::vector<std::pair<std::string, double>> props;
  std::string state;
  template <class T> static T read(const std::string &b, std::size_t &at) {
    T v;
    std::memcpy(&v, b.data() + at, sizeof v);
    at += sizeof v;
    return v;
  }
  template <class T> static void write(std::string &b, const T &v) { b.append(reinterpret_cast<const char *>(&v), sizeof v); }
  explicit Record(const std::string &b) {
    std::size_t at = b.find("IJJM") + 4;
    head = b.substr(0, at);
    format = read<std::uint32_t>(b, at);
    const std::uint32_t n = read<std::uint32_t>(b, at);
    for (std::uint32_t k = 0; k < n; ++k) {
      const std::uint32_t len = read<std::uint32_t>(b, at);
      std::string name = b.substr(at, len);
      at += len;
      props.emplace_back(name, read<double>(b, at));
    }
    state = b.substr(at);
  }
  std::string bytes() const {
    std::string b = head;
    write(b, format);
    write(b, static_cast<std::uint32_t>(props.size()));
    for (const auto &p : props) {
      write(b, static_cast<std::uint32_t>(p.first.size()));
      b += p.first;
      write(b, p.second);
    }
    return b + state;
  }
};

int save_restore(const Plugin &plug) {
  JointModel *proto = plug.instance();
  set(*proto, "phi_deg", 31.0);
  Contact a(*proto, A, 1e4, DVect3(0, 0, 0));
  auto path = [](Contact &c, int k) {  // a turning, loading-unloading path
    const double t = 0.01 * k;
    c.run(DVect3(1e-6 * std::cos(t), 1e-6 * std::sin(t), 0), (k % 300 < 150 ? -1e-8 : 3e-8));
  };
  for (int k = 0; k < 600; ++k) path(a, k);
  // 3DEC's save: the properties by index, the model's record, the State
  std::vector<double> props;
  for (Index i = 1; i <= property_count(*a.model); ++i) props.push_back(num(a.model->getProperty(i)));
  std::ostringstream os(std::ios::binary);
  a.model->save(os);
  const HostState saved = a.s;
  // restore into a new instance: setProperty(i, v, 1) for each, restore(is, 1), the State back
  Contact b(*plug.instance(), A, 0, DVect3(0, 0, 0));
  for (Index i = 1; i <= props.size(); ++i) b.model->setProperty(i, prop(props[i - 1]), 1);
  std::istringstream is(os.str(), std::ios::binary);
  b.model->restore(is, 1);
  b.s = saved;
  // copy: properties and state
  Contact c(*plug.instance(), A, 0, DVect3(0, 0, 0));
  c.model->copy(a.model);
  c.s = saved;
  bool props_copied = true;
  for (Index i = 1; i <= props.size(); ++i) props_copied = props_copied && num(c.model->getProperty(i)) == props[i - 1];
  check(props_copied, "copy(): every property copied");
  // a failed restore (truncated, foreign) throws and leaves the model as it was
  Contact d(*proto, A, 0, DVect3(0, 0, 0));
  d.model->copy(a.model);
  d.s = saved;
  std::istringstream cut(os.str().substr(0, 20), std::ios::binary), foreign(std::string(64, 'x'), std::ios::binary);
  const std::string e1 = thrown([&] { d.model->restore(cut, 1); }), e2 = thrown([&] { d.model->restore(foreign, 1); });
  check(!e1.empty() && !e2.empty(), "restore of a truncated or foreign record throws");
  // records this build cannot run or map are refused, naming why; the model unchanged (d continues below)
  const Record rec(os.str());
  check(rec.format == 2 && rec.props.size() == props.size() && rec.props.back().first == "tolerance" &&
            rec.props[property_index(*a.model, "phi_deg") - 1].second == 31.0,
        "the record: format 2, every property by name with its value");
  auto refused = [&](const std::string &bytes, const std::string &why) {
    std::istringstream in(bytes, std::ios::binary);
    const std::string e = thrown([&] { d.model->restore(in, 1); });
    std::printf("    (%s)\n", e.c_str());
    return has(e, IJ_E_STATE) && e.find(why) != std::string::npos;
  };
  {
    Record r = rec;
    const double minus_one = -1.0;
    std::memcpy(&r.state[2 * sizeof(double)], &minus_one, sizeof minus_one);  // the accumulated sliding
    check(refused(r.bytes(), "sliding"), "restore: a record with slide = -1 is refused (run could not continue)");
    r = rec;
    r.props.emplace_back("future_parameter", 1.0);
    check(refused(r.bytes(), "'future_parameter' is unknown"), "restore: a record naming a property this build does not know is refused");
    std::string v1 = rec.head;  // format 1: the state without the names
    Record::write(v1, std::uint32_t{1});
    v1 += rec.state;
    check(refused(v1, "format 1"), "restore: a format-1 record (properties by index only, an older build) is refused");
  }
  // An older build without the last parameter (its tolerance one index
  // lower): the host restores the properties by the old indices, so the new
  // last parameter gets the tolerance's value; the names in the record put
  // every property right, the missing one at its default.
  Contact g(*plug.instance(), A, 0, DVect3(0, 0, 0));
  const std::string last = ij_parameter_name(ij_parameter_count() - 1);
  const double last_default = get(*g.model, last);
  {
    Record r = rec;
    r.props.erase(r.props.end() - 2);  // the last parameter, before the tolerance
    for (Index i = 1; i <= r.props.size(); ++i) g.model->setProperty(i, prop(r.props[i - 1].second), 1);
    const bool shifted = get(*g.model, last) == get(*a.model, "tolerance");
    std::istringstream in(r.bytes(), std::ios::binary);
    const std::string e = thrown([&] { g.model->restore(in, 1); });
    g.s = saved;
    check(shifted && e.empty() && get(*g.model, last) == last_default && get(*g.model, "tolerance") == get(*a.model, "tolerance") &&
              get(*g.model, "phi_deg") == 31.0,
          "restore of an older build's record (one parameter fewer): properties by name, " + last + " at its default");
  }
  // initialize() at any time (3DEC calls it at each solve) touches neither
  // the forces nor the subcontact's state
  Contact e(*proto, A, 0, DVect3(0, 0, 0));
  e.model->copy(a.model);
  e.s = saved;
  const Snapshot before(e.s);
  e.model->initialize(3, &e.s);
  check(Snapshot(e.s) == before, "initialize() mid-path leaves the State as it was");
  for (int k = 600; k < 1500; ++k) {
    path(a, k);
    path(b, k);
    path(c, k);
    path(d, k);
    path(e, k);
    path(g, k);
    if (k == 900) e.model->initialize(3, &e.s);
  }
  auto same = [&](const Contact &x) {
    return x.s.normal_force_ == a.s.normal_force_ && x.s.shear_force_ == a.s.shear_force_ && x.s.state_ == a.s.state_ &&
           x.s.dnop_ == a.s.dnop_;
  };
  std::printf("    after 1500 cycles: Fn %.10g N, |Fs| %.10g N, state bits %u\n", a.s.normal_force_, a.s.shear_force_.mag(), a.s.state_);
  check(same(b), "save at cycle 600, restore into a new instance, continue 900 cycles: bit-identical");
  check(same(c), "copy() at cycle 600 and continue: bit-identical");
  check(same(d), "after the failed restores: bit-identical (model unchanged)");
  check(same(e), "with initialize() called at cycles 600 and 900: bit-identical");
  check(same(g), "the older build's record restored: bit-identical");
  b.model->destroy(); b.model = nullptr;
  c.model->destroy(); c.model = nullptr;
  proto->destroy();
  return failures;
}

// ---- incline: a block sliding on the line through the plugin -----------------------
// The reference host's incline (examples/block_host.cpp, "incline"): a column
// giving sigma = 10 MPa on a joint of 10 subcontacts inclined at beta = 35
// deg, pre-sheared onto the line; translation only, gravity g (sin b, -cos b)
// in the joint frame (x down the slope, y normal, the joint's normal +z of the
// plugin's frame maps to the host's y). turn_deg: the slope's direction in
// the plugin's joint plane, (cos, sin, 0) of it (0: along x, where the
// frame's round trip of the forces is exact; `incline_turned` runs 36.87 deg,
// (0.8, 0.6, 0), where the rounded components put the state on the line
// just inside it by its norm: 9.4 % too fast until the 3D step counted such
// a norm as on the line, state.hpp norm_rounding).
int incline(const Plugin &plug, double turn_deg = 0.0) {
  JointModel *proto = plug.instance();
  const double g = 9.81, beta = 35.0 * pi / 180.0, L = 1.0, density = 2650.0;
  const double H = 10e6 / (density * g * std::cos(beta));
  host::Block b;
  b.m = density * L * H;
  b.fixed[2] = true;
  b.alpha[0] = b.alpha[1] = 0.0;  // sliding: undamped, as the reference host
  const int n = 10;
  const double a = L / n, sigma0 = b.m * g * std::cos(beta) / L;
  std::vector<Contact *> cs;
  for (int i = 0; i < n; ++i) cs.push_back(new Contact(*proto, a, sigma0 * a, DVect3(-tphi * sigma0 * a, 0, 0)));
  const double a_theory = g * (std::sin(beta) - std::cos(beta) * tphi);
  const double cx = turn_deg == 0.0 ? 1.0 : std::cos(turn_deg * pi / 180.0),
               cy = turn_deg == 0.0 ? 0.0 : std::sin(turn_deg * pi / 180.0);
  for (Contact *c : cs) c->s.shear_force_ = DVect3(c->s.shear_force_.x() * cx, c->s.shear_force_.x() * cy, 0.0);
  // time step from the plugin's stiffnesses (per unit area x area), as 3DEC
  auto dt_of = [&] {
    double kx = 0, ky = 0;
    for (Contact *c : cs) { kx += c->model->getMaxShearStiffness() * a; ky += c->model->getMaxNormalStiffness() * a; }
    return 0.5 * 2.0 * std::sqrt(b.m / std::max(kx, ky));
  };
  double t = 0, dt = dt_of(), t_on = -1;
  std::vector<double> ts, vs;
  for (long cycle = 0; t < 3.0; ++cycle) {
    if (cycle % 50 == 0) dt = dt_of();
    double F[3] = {0, 0, 0};
    bool all = true;
    for (Contact *c : cs) {
      c->run(DVect3(b.v[0] * dt * cx, b.v[0] * dt * cy, 0), b.v[1] * dt);  // upper block moving +y: the joint opens
      F[0] += c->s.shear_force_.x() * cx + c->s.shear_force_.y() * cy;
      F[1] += c->s.normal_force_;
      all = all && (c->s.state_ & slip_now);
    }
    F[0] += b.m * g * std::sin(beta);
    F[1] -= b.m * g * std::cos(beta);
    host::advance(b, F, dt);
    t += dt;
    if (all && t_on < 0) t_on = t;
    if (t_on >= 0) { ts.push_back(t); vs.push_back(b.v[0]); }
    if (t_on >= 0 && t - t_on > 2.0) break;
  }
  // Mean acceleration over 2 s on the line: the velocity change over the
  // time elapsed (exact for central differences whatever the time steps).
  const double acc = ts.size() > 2 ? (vs.back() - vs.front()) / (ts.back() - ts.front()) : 0.0;
  const double rel = std::fabs(acc - a_theory) / a_theory;
  std::printf("    on the line after %.4g s; acceleration %.9f m/s^2, g (sin b - cos b tan phi) = %.9f, relative error %.2e\n", t_on,
              acc, a_theory, rel);
  check(t_on >= 0 && rel < 1e-9, "block on a 35 deg incline through the plugin slides at g (sin b - cos b tan phi) to 1e-9");
  for (Contact *c : cs) delete c;
  proto->destroy();
  return failures;
}

// ---- the property table of the user guide, from the plugin and the core -----------
// One row per property: base-1 index, name (with synonyms), SI unit (the
// core's unit kind in SI: the plugin's properties are SI), the plugin's
// default, the core's meaning.
std::vector<std::string> table_rows(const Plugin &plug) {
  JointModel *m = plug.instance();
  std::vector<std::string> rows = {"| # | property | unit | default | meaning |", "|---|---|---|---|---|"};
  const Index n = property_count(*m);
  for (Index i = 1; i <= n; ++i) {
    const std::string name = i <= ij_parameter_count() ? ij_parameter_name(i - 1) : "tolerance";
    const ij::ParameterField *f = ij::find_parameter(name.c_str());
    char v[64];
    std::snprintf(v, sizeof v, "%.6g", num(m->getProperty(i)));
    std::string names = "`" + name + "`";
    if (name == "phi_deg") names += " (`friction`)";
    rows.push_back("| " + std::to_string(i) + " | " + names + " | " + (f ? f->si_unit() : "-") + " | " + v + " | " +
                   (f ? f->meaning : "relative tolerance of the integrator, per call") + " |");
  }
  m->destroy();
  return rows;
}

int table(const Plugin &plug) {
  for (const std::string &r : table_rows(plug)) std::printf("%s\n", r.c_str());
  return 0;
}

// The guide holds the table: its rows from the header row on, as generated.
int doc(const Plugin &plug, const char *file) {
  std::ifstream in(file);
  check(static_cast<bool>(in), std::string("read ") + file);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  const std::vector<std::string> rows = table_rows(plug);
  std::size_t at = 0;
  while (at < lines.size() && lines[at] != rows[0]) ++at;
  std::size_t k = 0;
  while (k < rows.size() && at + k < lines.size() && lines[at + k] == rows[k]) ++k;
  const bool ends = at + k == lines.size() || lines[at + k].rfind("|", 0) != 0;
  check(k == rows.size() && ends, std::string(file) + ": the property table equals the plugin's (" +
                                      std::to_string(rows.size() - 2) + " properties; `jmodel_host table` prints it)");
  if (k < rows.size()) std::printf("    first differing row: %s\n", rows[k].c_str());
  return failures;
}

}  // namespace

int main(int argc, char **argv) {
  if (argc != 3 && !(argc == 4 && std::string(argv[1]) == "doc")) {
    std::fprintf(stderr, "usage: %s interface|shear|states|restore|incline|incline_turned|table PLUGIN_FILE\n"
                         "       %s doc PLUGIN_FILE DOC_FILE\n", argv[0], argv[0]);
    return 2;
  }
  const std::string cmd = argv[1];
  const Plugin plug(argv[2]);
  std::printf("%s: plugin %s (jmodel %u.%u)\n", cmd.c_str(), plug.name(), plug.major(), plug.minor());
  int f = -1;
  if (cmd == "table") return table(plug);
  if (cmd == "doc") f = doc(plug, argv[3]);
  if (cmd == "interface") f = interface(plug, argv[2]);
  if (cmd == "shear") f = shear_paths(plug);
  if (cmd == "states") f = host_states(plug);
  if (cmd == "restore") f = save_restore(plug);
  if (cmd == "incline") f = incline(plug);
  if (cmd == "incline_turned") f = incline(plug, std::atan2(0.6, 0.8) * 180.0 / pi);
  if (f < 0) { std::fprintf(stderr, "unknown command %s\n", argv[1]); return 2; }
  // Every model destroyed: the SDK's allocator balanced (a block made by
  // imalloc and freed elsewhere, or the reverse, aborted already).
  const unsigned long long made = itasca::memory::allocations(), freed = itasca::memory::releases();
  std::printf("  SDK allocator: %llu imalloc, %llu ifree\n", made, freed);
  f += !check(made == freed, "SDK allocator balanced (imalloc = ifree)");
  std::printf("%s\n", f ? "FAILED" : "all checks passed");
  return f ? 1 : 0;
}
