// plugin_host: a 3DEC-style host driving the adapter of
// cpp/include/infilljoint/plugin.hpp (the model object called once per
// sub-contact per cycle with a state record), checked against the 2D host
// path of the C ABI. Exit code 0 when every check passes.
//
// A square shear box (0.1 m x 0.1 m joint, 10 x 10 sub-contacts, normal +z),
// the upper block driven at 30 degrees to x in the joint plane under a
// constant normal load, free along z. Forces are kept by the host and updated
// with the increments the model returns.
#include <cstring>

#include "host.hpp"
#include "infilljoint/plugin.hpp"

using infilljoint::plugin::InfilledJointModel;
using infilljoint::plugin::JointState;
namespace pl = infilljoint::plugin;

namespace {

int failures = 0;
void check(bool ok, const char *what) {
  std::printf("  [%s] %s\n", ok ? "ok" : "FAIL", what);
  if (!ok) ++failures;
}

struct Box {
  double sigma0 = 1e6, L = 0.1, height = 0.1, density = 2650.0, rate = 3e-3, angle = 30.0;
  int n = 100;
  double mass() const { return density * L * L * height; }
};

struct Run {
  std::vector<JointState> c;
  double vz = 0, z = 0, vbar = 0;
  std::vector<double> dts;  // time steps used
  long cycles = 0;
};

// One cycle of the 3D host through the adapter.
void cycle3d(InfilledJointModel &model, const Box &b, Run &r, double dt) {
  const double pi = 3.14159265358979323846, a = b.angle * pi / 180.0;
  const double vs[3] = {b.rate * std::cos(a), b.rate * std::sin(a), 0.0};
  double Fz = 0.0;
  for (auto &s : r.c) {
    s.normal_disp_inc = r.vz * dt;  // upper block moving up (+z): the joint opens
    for (int k = 0; k < 3; ++k) s.shear_disp_inc[k] = vs[k] * dt;
    if (model.run(s) != IJ_OK) host::die("model.run", s.status);
    s.normal_force += s.normal_force_inc;
    for (int k = 0; k < 3; ++k) s.shear_force[k] += s.shear_force_inc[k];
    Fz += s.normal_force;
  }
  Fz -= b.sigma0 * b.L * b.L;
  // local damping of the velocity fluctuation about its running mean
  r.vbar += 0.01 * (r.vz - r.vbar);
  const double v = r.vz - r.vbar;
  const double Fd = Fz - 0.8 * std::fabs(Fz) * (v > 0 ? 1.0 : v < 0 ? -1.0 : 0.0);
  r.vz += Fd / b.mass() * dt;
  r.z += r.vz * dt;
  ++r.cycles;
}

Run start3d(const Box &b) {
  Run r;
  r.c.resize(b.n);
  for (auto &s : r.c) {
    s.area = b.L * b.L / b.n;
    s.normal_force = b.sigma0 * s.area;
  }
  return r;
}

double dt_of(const InfilledJointModel &m, const Box &b) {
  return 0.5 * 2.0 * std::sqrt(b.mass() / (m.max_normal_stiffness() * b.L * b.L));
}

}  // namespace

int main() {
  std::printf("plugin adapter (%s %d.%d), properties: %s\n", InfilledJointModel::name(),
              InfilledJointModel::major_version(), InfilledJointModel::minor_version(),
              InfilledJointModel().properties().c_str());

  // --- properties by name from the comma list, one by one ---------------------
  InfilledJointModel model;
  {
    const std::string list = model.properties();
    std::size_t count = 0, pos = 0;
    while (pos <= list.size()) {
      const std::size_t end = std::min(list.find(',', pos), list.size());
      const std::string name = list.substr(pos, end - pos);
      const int i = model.property_index(name.c_str());
      if (i < 0 || model.set_property(i, model.property(i)) != IJ_OK) break;
      ++count;
      pos = end + 1;
    }
    check(count == model.property_count(), "every listed property is found by name and set");
    check(std::fabs(model.property(model.property_index("G_gamma0")) - 3.8e9) < 1, "SI at the face: G_gamma0 = 3.8e9 Pa/m");
    // restore order: phi_deg below the current phi_c_deg, then phi_c_deg
    InfilledJointModel other;
    other.set_property(other.property_index("phi_deg"), 10.0);
    other.set_property(other.property_index("phi_c_deg"), 5.0);
    check(other.initialize() == IJ_OK, "properties set one by one in any order (phi before phi_c) validate as a set");
    other.set_property(other.property_index("phi_c_deg"), 20.0);
    check(other.initialize() == IJ_E_PARAMETER, "an invalid set is reported (phi_c >= phi)");
  }

  // --- the shear box through the adapter ---------------------------------------
  const Box b;
  const double gamma_end = 1e-3;
  Run r = start3d(b);
  for (auto &s : r.c) {  // a zero call: the model reports its stiffness
    JointState probe = s;
    model.run(probe);
  }
  Run saved;
  InfilledJointModel restored;
  std::vector<double> model_data;
  std::vector<std::vector<double>> contact_data;
  double dt = dt_of(model, b);
  long half = -1;
  while (r.c[0].working[pl::w_gamma] * r.c[0].working[pl::w_gamma] +
             r.c[0].working[pl::w_gamma + 1] * r.c[0].working[pl::w_gamma + 1] <
         gamma_end * gamma_end) {
    if (r.cycles % 50 == 0) { dt = dt_of(model, b); model.reset_stiffness(); }
    r.dts.push_back(dt);
    cycle3d(model, b, r, dt);
    if (half < 0 && r.cycles == 2000) {
      // save as plain data: the model's properties and every contact record
      half = r.cycles;
      model_data = model.save();
      for (const auto &s : r.c) {
        std::vector<double> d(InfilledJointModel::contact_data_size);
        InfilledJointModel::save_contact(s, d.data());
        contact_data.push_back(d);
      }
      saved = r;
    }
  }
  const JointState &e = r.c[0];
  const double A = e.area;
  const double tau = std::sqrt(e.shear_force[0] * e.shear_force[0] + e.shear_force[1] * e.shear_force[1]) / A;
  const double sigma = e.normal_force / A, u = e.working[pl::w_u];
  std::printf("  3D shear box: %ld cycles, |tau| %.6f MPa, sigma %.6f MPa, u %.6f mm at |gamma| %.4f mm\n", r.cycles,
              tau * 1e-6, sigma * 1e-6, u * 1e3, gamma_end * 1e3);
  const double ang = std::atan2(e.shear_force[1], e.shear_force[0]) * 180.0 / 3.14159265358979323846;
  check(std::fabs(ang - b.angle) < 1e-9, "the shear force stays along the shear direction (30 deg)");

  // --- the same box with the C ABI directly (2D: one shear component) -----------
  {
    ij_model *m = host::si_model();
    std::vector<ij_state> s(b.n);
    for (auto &x : s) ij_state_init(m, &x, 0.0, b.sigma0);
    std::vector<double> dg(b.n), du(b.n);
    double vz = 0, vbar = 0;
    for (double h : r.dts) {
      for (int i = 0; i < b.n; ++i) { dg[i] = b.rate * h; du[i] = -vz * h; }
      for (int i = 0; i < b.n; ++i)  // ij_step: the integrator ij_step3d uses (ij_step_batch has its own fast path)
        if (const int rc = ij_step(m, &s[i], dg[i], du[i], 1e-8)) host::die("ij_step", rc);
      double Fz = -b.sigma0 * b.L * b.L;
      for (int i = 0; i < b.n; ++i) Fz += s[i].sigma * (b.L * b.L / b.n);
      vbar += 0.01 * (vz - vbar);
      const double v = vz - vbar;
      vz += (Fz - 0.8 * std::fabs(Fz) * (v > 0 ? 1.0 : v < 0 ? -1.0 : 0.0)) / b.mass() * h;
    }
    const double dt_rel = std::fabs(s[0].tau - tau) / tau, ds_rel = std::fabs(s[0].sigma - sigma) / sigma,
                 du_rel = std::fabs(s[0].u - u) / std::fabs(u);
    std::printf("  2D C ABI host, same time steps: tau %.6f MPa, u %.6f mm; relative differences %.1e %.1e %.1e\n",
                s[0].tau * 1e-6, s[0].u * 1e3, dt_rel, ds_rel, du_rel);
    // Not bitwise: forces pass through stresses x area each call, and the
    // sign switches of the local damping amplify such rounding a little.
    check(dt_rel < 1e-6 && ds_rel < 1e-6 && du_rel < 1e-6, "3D adapter path = 2D C ABI path (to 1e-6)");
    ij_model_destroy(m);
  }

  // --- save / restore as plain data and continue ----------------------------------
  {
    check(restored.restore(model_data.data(), model_data.size()) == IJ_OK, "model restored from its plain data");
    Run c = start3d(b);
    for (int i = 0; i < b.n; ++i) {
      c.c[i].area = saved.c[i].area;
      InfilledJointModel::restore_contact(c.c[i], contact_data[i].data());
    }
    c.vz = saved.vz; c.z = saved.z; c.vbar = saved.vbar; c.cycles = saved.cycles;
    for (std::size_t k = static_cast<std::size_t>(half); k < r.dts.size(); ++k) cycle3d(restored, b, c, r.dts[k]);
    bool same = true;
    for (int i = 0; i < b.n; ++i)
      same = same && c.c[i].normal_force == r.c[i].normal_force && c.c[i].shear_force[0] == r.c[i].shear_force[0] &&
             c.c[i].shear_force[1] == r.c[i].shear_force[1] && std::memcmp(c.c[i].working, r.c[i].working, sizeof c.c[i].working) == 0;
    check(same, "save at cycle 2000, restore into a new model and records, continue: identical to the uninterrupted run");
  }

  // --- state bits, opening, stiffness -------------------------------------------
  {
    InfilledJointModel m2;
    JointState s;
    s.area = 0.01;
    const double tphi = std::tan(29.0 * 3.14159265358979323846 / 180.0);
    s.normal_force = 1e6 * s.area;
    s.shear_force[0] = tphi * s.normal_force;  // on the Mohr-Coulomb line
    s.shear_disp_inc[0] = 1e-6;                // forward slip
    m2.run(s);
    s.normal_force += s.normal_force_inc;
    s.shear_force[0] += s.shear_force_inc[0];
    check((s.state & pl::slip_now) && !(s.state & pl::slip_past), "forward shear on the line: slip now");
    check(std::fabs(s.shear_force[0] / s.normal_force - tphi) < 1e-12, "the shear force stays on the line");
    s.shear_disp_inc[0] = 0.0;  // a call without slip
    m2.run(s);
    s.normal_force += s.normal_force_inc;
    s.shear_force[0] += s.shear_force_inc[0];
    check(!(s.state & pl::slip_now) && (s.state & pl::slip_past), "a call without slip: slip now turned into slip past");
    s.shear_disp_inc[0] = 0.0;
    s.normal_disp_inc = 1e-3;  // pull apart: far past sigma = 0
    const double Fn0 = s.normal_force;
    m2.run(s);
    s.normal_force += s.normal_force_inc;
    s.shear_force[0] += s.shear_force_inc[0];
    check((s.state & pl::tension_now) && s.normal_force == 0.0 && s.shear_force[0] == 0.0,
          "opening: tension now, forces zero (no tension in the infill)");
    std::printf("    opening call: normal force %.4g N -> 0, normal_disp_open %.6g mm of %.6g mm\n", Fn0,
                s.normal_disp_open * 1e3, s.normal_disp_inc * 1e3);
    check(s.normal_disp_open > 0.0 && s.normal_disp_open < s.normal_disp_inc, "part of the increment taken while open reported");
    s.normal_disp_inc = -2e-3;  // close again: re-engages
    m2.run(s);
    s.normal_force += s.normal_force_inc;
    check(!(s.state & pl::tension_now) && (s.state & pl::tension_past) && s.normal_force > 0.0,
          "closing again: tension past, compression back");
    const double kn = m2.max_normal_stiffness(), ks = m2.max_shear_stiffness();
    std::printf("    largest stiffnesses reported: kn %.4g Pa/m, ks %.4g Pa/m\n", kn, ks);
    check(kn >= 2.7 * 20e9 && ks >= 3.8e9, "stiffness for the time step at least that at sigma_ref (N_u^-, G_gamma0)");
  }
  // --- the 3D C ABI underneath ------------------------------------------------------
  {
    ij_model *m = host::si_model();
    ij_state3d a, c;
    check(ij_state3d_init(m, &a, 3e5, 4e5, 1e6) == IJ_OK, "ij_state3d_init inside the cone");
    check(ij_state3d_init(m, &c, 6e5, 0.0, 1e6) == IJ_E_STATE, "ij_state3d_init outside the cone: IJ_E_STATE");
    check(ij_step3d(m, nullptr, 0, 0, 0, 1e-8) == IJ_E_NULL, "ij_step3d(NULL state): IJ_E_NULL");
    c = a;
    check(ij_step3d_cns(m, &c, 1e-5, 0.0, -1.0, 1e-8) == IJ_E_LEG && std::memcmp(&a, &c, sizeof a) == 0,
          "ij_step3d_cns with K < 0 fails and leaves the state unchanged");
    check(ij_step3d(m, &c, 1e-5, 0.0, std::nan(""), 1e-8) == IJ_E_NONFINITE, "NaN increment: IJ_E_NONFINITE");
    std::vector<ij_state3d> v(5, a), w(5, a);
    const double g1[5] = {1e-5, -2e-5, 0, 3e-6, 1e-4}, g2[5] = {0, 1e-5, -1e-5, 3e-6, -1e-4}, dn[5] = {0, 1e-6, -1e-6, 0, 2e-6};
    int st[5];
    check(ij_step3d_batch(m, 5, v.data(), g1, g2, dn, 1e-8, st) == IJ_OK, "ij_step3d_batch");
    bool same = true;
    for (int i = 0; i < 5; ++i) {
      ij_step3d(m, &w[i], g1[i], g2[i], dn[i], 1e-8);
      same = same && std::memcmp(&v[i], &w[i], sizeof v[i]) == 0 && st[i] == IJ_OK;
    }
    check(same, "ij_step3d_batch equals ij_step3d per contact");
    ij_model_destroy(m);
  }
  std::printf("%s\n", failures ? "FAILED" : "all plugin checks passed");
  return failures ? 1 : 0;
}
