// The host of the independent stand-in SDK (../sdk-standin-indep/, see its
// README): written, like that stand-in, from Itasca's public headers only,
// without reading the project's own stand-ins or host. A 3DEC-like host:
// loads the plugin file with dlopen, creates the model with createInstance(), sets its properties with
// setProperty(i, Variant(...)), and cycles run(3, &state) in Itasca's signs
// (normal displacement > 0 opening, normal force > 0 compression, force
// increments = -stiffness x displacement increments). Exit code 0 = all
// checks passed.
#include "jointmodel.h"
#include "state.h"

#include <dlfcn.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <cwctype>
#include <exception>
#include <limits>
#include <string>
#include <vector>

using jmodels::JointModel;
using jmodels::State;

namespace {

int failures = 0;
void check(bool ok, const char *what, double a = 0.0, double b = 0.0) {
  if (!ok) {
    ++failures;
    std::printf("FAIL %s (%.17g, %.17g)\n", what, a, b);
  }
}

struct HostState : State {
  Double getTimeStep() const override { return 1e-6; }
  bool isThermal() const override { return false; }
  bool isCreep() const override { return false; }
  bool isFluid() const override { return false; }
  bool trackEnergy() const override { return false; }
  void *getTableIndexFromID(const String &) const override { return nullptr; }
  Double getYFromX(void *, const Double &) const override { return 0.0; }
  Double getSlopeFromX(void *, const Double &) const override { return 0.0; }
};

const double qnan = std::numeric_limits<double>::quiet_NaN();

// All data members of the State, bitwise (NaN-safe "unchanged" check).
std::vector<unsigned char> bytes(const State &s) {
  std::vector<unsigned char> b;
  auto add = [&](const void *p, std::size_t n) {
    const unsigned char *c = static_cast<const unsigned char *>(p);
    b.insert(b.end(), c, c + n);
  };
  auto addv = [&](const DVect3 &v) { for (unsigned k = 0; k < 3; ++k) add(&v[k], sizeof(double)); };
  add(&s.state_, sizeof s.state_);
  add(&s.area_, sizeof s.area_);
  add(&s.normal_force_, sizeof(double));
  addv(s.shear_force_);
  add(&s.normal_disp_, sizeof(double));
  addv(s.shear_disp_);
  add(&s.normal_disp_inc_, sizeof(double));
  addv(s.shear_disp_inc_);
  add(&s.normal_force_inc_, sizeof(double));
  addv(s.shear_force_inc_);
  add(&s.dnop_, sizeof(double));
  add(s.working_, sizeof s.working_);
  add(s.iworking_, sizeof s.iworking_);
  return b;
}

// Base-1 index of a property name in getProperties() (comma list, synonyms
// separated by spaces), case-insensitive; 0 if absent.
UInt property_index(const JointModel &m, const std::wstring &name) {
  const String all = m.getProperties();
  UInt index = 1;
  std::wstring word;
  auto lower = [](std::wstring w) { for (auto &c : w) c = std::towlower(c); return w; };
  for (std::size_t i = 0; i <= all.size(); ++i) {
    const wchar_t c = i < all.size() ? all[i] : L',';
    if (c == L',' || c == L' ') {
      if (!word.empty() && lower(word) == lower(name)) return index;
      word.clear();
      if (c == L',') ++index;
    } else {
      word += c;
    }
  }
  return 0;
}

// One host cycle: garbage in the outputs, run, then the host's own update of
// the displacements. Returns false if run threw.
bool cycle(JointModel *m, HostState &s, double dn, const DVect3 &ds, std::string *error = nullptr) {
  s.normal_disp_inc_ = dn;
  s.shear_disp_inc_ = ds;
  s.normal_force_inc_ = qnan;
  s.shear_force_inc_ = DVect3(qnan, qnan, qnan);
  s.dnop_ = qnan;
  try {
    m->run(3, &s);
  } catch (const std::exception &e) {
    if (error) *error = e.what();
    return false;
  }
  s.normal_disp_ += dn;
  s.shear_disp_ += ds;
  return true;
}

HostState fresh_state(double area) {
  HostState s;
  s.state_ = 0;
  s.area_ = area;
  s.normal_force_ = 0.0;
  s.shear_force_ = DVect3(0.0, 0.0, 0.0);
  s.normal_disp_ = 0.0;
  s.shear_disp_ = DVect3(0.0, 0.0, 0.0);
  return s;
}

// The loading of the two subcontacts, as 3DEC makes them: shear along x, and along a diagonal.
const double A = 0.01;         // subcontact area, m^2
const double dn_close = -2e-6;  // closing increment, m
const double dg = 2e-5;         // shear increment, m
const DVect3 ex(1.0, 0.0, 0.0), ed = DVect3(1.0, 1.0, 0.0) * (1.0 / std::sqrt(2.0));
const DVect3 zero(0.0, 0.0, 0.0);

struct Subcontacts {
  JointModel *cx, *cd;  // shear along ex, along ed
  HostState sx, sd;
};

// The plugin's exports and names; the prototype model (nullptr if an export is missing).
JointModel *exported_model(void *lib) {
  auto get_name = reinterpret_cast<const char *(*)()>(dlsym(lib, "getName"));
  auto get_major = reinterpret_cast<unsigned (*)()>(dlsym(lib, "getMajorVersion"));
  auto get_minor = reinterpret_cast<unsigned (*)()>(dlsym(lib, "getMinorVersion"));
  auto create = reinterpret_cast<void *(*)()>(dlsym(lib, "createInstance"));
  if (!get_name || !get_major || !get_minor || !create) {
    std::printf("FAIL exports getName/getMajorVersion/getMinorVersion/createInstance\n");
    return nullptr;
  }
  check(std::string(get_name()) == "jmodelinfilljoint", "extern getName: the DLL's stem, as Itasca's examples");
  check(get_major() == JointModel::getMajorVersion(), "extern getMajorVersion = interface", get_major(), JointModel::getMajorVersion());
  JointModel *proto = static_cast<JointModel *>(create());
  check(proto->getName() == L"infilljoint", "getName");
  check(get_minor() == proto->getMinorVersion(), "extern getMinorVersion = model's", get_minor(), proto->getMinorVersion());
  check(proto->getStates() == L"slip-n,tension-n,slip-p,tension-p", "getStates");
  return proto;
}

// Properties: every one read and written back as a Double Variant; then
// phi_c before phi (the order a script may use), phi as an Int Variant.
// Returns tan(phi) of the set.
double set_properties(JointModel *proto) {
  const UInt i_phi = property_index(*proto, L"PHI_DEG"), i_phic = property_index(*proto, L"phi_c_deg");
  const UInt i_tol = property_index(*proto, L"tolerance");
  check(i_phi && i_phic && i_tol, "property names phi_deg, phi_c_deg, tolerance", i_phi, i_phic);
  for (UInt i = 1; i <= i_tol; ++i) proto->setProperty(i, Variant(proto->getProperty(i).toDouble()));
  proto->setProperty(i_phic, Variant(30.0));
  proto->setProperty(i_phi, Variant(Int(35)));
  check(proto->getProperty(i_phi).toDouble() == 35.0, "phi_deg from an Int Variant", proto->getProperty(i_phi).toDouble());
  check(proto->getProperty(i_phic).toDouble() == 30.0, "phi_c_deg", proto->getProperty(i_phic).toDouble());
  check(!proto->isValid(3), "setProperty invalidates (base class)");
  check(property_index(*proto, L"Friction") == i_phi, "friction: a synonym of phi_deg", property_index(*proto, L"friction"));
  return std::tan(35.0 * std::atan(1.0) / 45.0);
}

// Virgin closure: closing increments (< 0) must build compression (> 0).
void closure(Subcontacts &c) {
  HostState &sd = c.sd;
  for (int k = 0; k < 50; ++k) {
    const double fn0 = sd.normal_force_;
    check(cycle(c.cx, c.sx, dn_close, zero), "closure run (x)");
    check(cycle(c.cd, sd, dn_close, zero), "closure run (diagonal)");
    check(c.cd->isValid(3), "run initialized the model (base class)");
    check(sd.normal_force_inc_ > 0.0, "closure: normal force increment > 0 for a closing increment", sd.normal_force_inc_);
    check(sd.normal_force_ >= 0.0, "closure: normal force >= 0", sd.normal_force_);
    check(sd.normal_force_ - fn0 == sd.normal_force_inc_, "closure: normal_force_ updated by the increment", sd.normal_force_ - fn0, sd.normal_force_inc_);
    check(sd.normal_force_inc_ <= c.cd->getMaxNormalStiffness() * A * std::fabs(dn_close) * (1 + 1e-12),
          "closure: |dFn| <= getMaxNormalStiffness() A |dn|", sd.normal_force_inc_, c.cd->getMaxNormalStiffness() * A * std::fabs(dn_close));
    check(sd.shear_force_.mag() == 0.0 && sd.shear_force_inc_.mag() == 0.0, "closure: no shear force", sd.shear_force_.mag());
    check(std::isfinite(sd.dnop_), "closure: dnop_ written", sd.dnop_);
  }
  std::printf("after closure: sigma = %.6g Pa (u = %.3g m)\n", sd.normal_force_ / A, -sd.normal_disp_);
  check(sd.normal_force_ == c.sx.normal_force_, "closure: both subcontacts equal", sd.normal_force_, c.sx.normal_force_);
}

// NaN from the host: an exception, the State untouched, and the next
// cycle as if the bad one had never happened (a twin that skipped it).
void nan_from_host(JointModel *proto, Subcontacts &c) {
  HostState &sd = c.sd;
  JointModel *twin = proto->clone();
  twin->copy(c.cd);
  HostState st = sd;
  for (int bad = 0; bad < 2; ++bad) {
    sd.normal_disp_inc_ = bad == 0 ? qnan : 0.0;
    sd.shear_disp_inc_ = bad == 0 ? ed * dg : DVect3(qnan, 0.0, 0.0);
    sd.normal_force_inc_ = 1.0;
    sd.shear_force_inc_ = DVect3(1.0, 2.0, 3.0);
    sd.dnop_ = 4.0;
    const std::vector<unsigned char> before = bytes(sd);
    bool threw = false;
    try {
      c.cd->run(3, &sd);
    } catch (const std::exception &e) {
      threw = true;
      if (bad == 0) std::printf("NaN normal_disp_inc_ -> std::exception: %s\n", e.what());
    }
    check(threw, bad == 0 ? "NaN normal_disp_inc_ throws" : "NaN shear_disp_inc_ throws");
    check(bytes(sd) == before, "State unchanged after the exception");
  }
  sd.normal_disp_inc_ = 0.0;
  sd.shear_disp_inc_ = zero;
  check(cycle(c.cd, sd, 0.0, ed * dg), "next cycle after the NaN runs");
  check(cycle(twin, st, 0.0, ed * dg), "twin cycle");
  check(bytes(sd) == bytes(st), "after the NaN: identical to the twin that never saw it");
  twin->destroy();
}

// CND shear (normal displacement held) in steps of 20 um to 6 mm, a NaN from the host half way.
void cnd_shear(JointModel *proto, Subcontacts &c, double tan_phi, double ks_max) {
  HostState &sd = c.sd, &sx = c.sx;
  const int n_shear = 300;
  double tau_max = 0.0;
  bool slipped = false;
  for (int k = 0; k < n_shear; ++k) {
    const DVect3 fs0 = sd.shear_force_;
    if (k == 150) {
      nan_from_host(proto, c);
      check(cycle(c.cx, sx, 0.0, ex * dg), "shear run (x)");
      continue;
    }
    check(cycle(c.cx, sx, 0.0, ex * dg), "shear run (x)");
    check(cycle(c.cd, sd, 0.0, ed * dg), "shear run (diagonal)");
    const DVect3 fs = sd.shear_force_, ds = sd.shear_disp_inc_;
    const double f = fs.mag();
    tau_max = std::max(tau_max, f / A);
    check((fs | ds) < 0.0, "shear force anti-parallel to the shear displacement increment (dot < 0)", fs | ds);
    check((fs & ds).mag() <= 1e-12 * f * ds.mag(), "shear force along the increment's line", (fs & ds).mag(), f * ds.mag());
    check(std::fabs(fs.z()) <= 1e-15 * f, "shear force in the joint plane", fs.z());
    check(sx.shear_force_.x() <= 0.0 && sx.shear_force_.y() == 0.0 && sx.shear_force_.z() == 0.0,
          "shear along x: force along -x", sx.shear_force_.x(), sx.shear_force_.y());
    check(std::fabs(f - sx.shear_force_.mag()) <= 1e-12 * f, "diagonal = axial (isotropy) |Fs|", f, sx.shear_force_.mag());
    check(std::fabs(sd.normal_force_ - sx.normal_force_) <= 1e-12 * sx.normal_force_, "diagonal = axial (isotropy) Fn",
          sd.normal_force_, sx.normal_force_);
    check(((fs - fs0) - sd.shear_force_inc_).mag() <= 1e-12 * f, "shear_force_ updated by the increment");
    check(sd.shear_force_inc_.mag() <= ks_max * A * ds.mag() * (1 + 1e-9) || (sd.state_ & 1),
          "|dFs| <= getMaxShearStiffness() A |ds| off the line", sd.shear_force_inc_.mag(), ks_max * A * ds.mag());
    check(sd.normal_force_ >= 0.0, "CND: normal force >= 0", sd.normal_force_);
    check(f <= tan_phi * sd.normal_force_ * (1 + 1e-9), "CND: inside the Mohr-Coulomb cone", f, tan_phi * sd.normal_force_);
    check(sd.dnop_ >= 0.0 && sd.dnop_ <= sd.normal_disp_inc_, "CND: dnop_ in [0, normal_disp_inc_]", sd.dnop_, sd.normal_disp_inc_);
    if (sd.state_ & 1) slipped = true;
    if (k > 0 && (sd.state_ & 1) == 0 && slipped) check((sd.state_ & 4) != 0, "slip-n -> slip-p");
  }
  std::printf("after CND shear to %.3g m: sigma = %.6g Pa, tau = %.6g Pa (max %.6g Pa), state %u\n",
              sd.shear_disp_.mag(), sd.normal_force_ / A, sd.shear_force_.mag() / A, tau_max, sd.state_);
  check(tau_max > 0.0, "CND: shear stress built", tau_max);
}

// Opening: increments > 0 until the joint separates and beyond.
void opening(Subcontacts &c, double tan_phi) {
  HostState &sd = c.sd;
  const double dn_open = 2e-6;
  bool separated = false;
  for (int k = 0; k < 200; ++k) {
    const double fn0 = sd.normal_force_;
    check(cycle(c.cd, sd, dn_open, zero), "opening run");
    check(sd.normal_force_ >= 0.0, "opening: normal force >= 0", sd.normal_force_);
    check(sd.dnop_ >= 0.0 && sd.dnop_ <= dn_open, "opening: dnop_ in [0, normal_disp_inc_]", sd.dnop_, dn_open);
    check(sd.normal_force_inc_ <= 0.0, "opening: normal force increment <= 0 for an opening increment", sd.normal_force_inc_);
    check(sd.shear_force_.mag() <= tan_phi * sd.normal_force_ * (1 + 1e-9) + 1e-300, "opening: inside the cone",
          sd.shear_force_.mag(), sd.normal_force_);
    if (!separated && fn0 > 0.0 && sd.normal_force_ == 0.0) {
      separated = true;
      std::printf("separation at step %d: dnop_ = %.6g of normal_disp_inc_ = %.6g\n", k, sd.dnop_, dn_open);
      check(sd.state_ & 2, "tension-n on separation");
    }
  }
  check(separated, "opening: the joint separated");
  check(sd.normal_force_ == 0.0 && sd.shear_force_.mag() == 0.0, "open joint: no force", sd.normal_force_, sd.shear_force_.mag());
}

// Host forces outside the domain (over the cone; in tension): no
// exception, brought back in, flagged, and the contact goes on. Then, not
// asserted, a degenerate subcontact (area 0), as the host might hand over.
void host_forces(JointModel *proto, double tan_phi) {
  for (int kind = 0; kind < 2; ++kind) {
    JointModel *c = proto->clone();
    HostState s = fresh_state(A);
    s.normal_force_ = kind == 0 ? 1e4 : -1e-6;
    s.shear_force_ = kind == 0 ? DVect3(-2.0 * tan_phi * 1e4, 0.0, 0.0) : zero;
    std::string err;
    const bool ok = cycle(c, s, 0.0, zero, &err);
    check(ok, kind == 0 ? "host force over the cone: no exception" : "host tension: no exception");
    if (!ok) std::printf("  %s\n", err.c_str());
    check(s.normal_force_ >= 0.0 && s.shear_force_.mag() <= tan_phi * s.normal_force_ * (1 + 1e-9),
          "host state brought into the cone", s.shear_force_.mag(), s.normal_force_);
    check(s.state_ & (kind == 0 ? 1u : 2u), kind == 0 ? "slip-n flagged" : "tension-n flagged", s.state_);
    check(cycle(c, s, dn_close, ex * dg), "and the next cycle runs");
    c->destroy();
  }
  {
    JointModel *c = proto->clone();
    HostState s = fresh_state(0.0);
    std::string err;
    const bool ok = cycle(c, s, dn_close, ex * dg, &err);
    std::printf("area_ = 0: %s %s\n", ok ? "runs" : "throws:", err.c_str());
    c->destroy();
  }
}

}  // namespace

int main(int argc, char **argv) {
  if (argc != 2) {
    std::printf("usage: %s path/to/libjmodelinfilljoint007.so\n", argv[0]);
    return 2;
  }
  void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
  if (!lib) {
    std::printf("FAIL dlopen: %s\n", dlerror());
    return 1;
  }
  JointModel *proto = exported_model(lib);
  if (!proto) return 1;
  const double tan_phi = set_properties(proto);
  Subcontacts c{proto->clone(), proto->clone(), fresh_state(A), fresh_state(A)};
  const double kn_max = c.cd->getMaxNormalStiffness(), ks_max = c.cd->getMaxShearStiffness();
  check(std::isfinite(kn_max) && kn_max > 0.0, "getMaxNormalStiffness > 0 on a fresh clone", kn_max);
  check(std::isfinite(ks_max) && ks_max > 0.0, "getMaxShearStiffness > 0 on a fresh clone", ks_max);
  closure(c);
  cnd_shear(proto, c, tan_phi, ks_max);
  opening(c, tan_phi);
  host_forces(proto, tan_phi);
  c.cx->destroy();
  c.cd->destroy();
  proto->destroy();
  std::printf("%s: %d failure(s)\n", failures ? "FAILED" : "passed", failures);
  return failures ? 1 : 0;
}
