// The 3DEC/UDEC joint-model plugin over the C ABI (see jmodelinfilljoint.h).
//
// Allocation: this file includes Itasca's SDK, whose basememory.h replaces
// the global operator new / delete here (heap.h); nothing below uses them:
// containers and shared sets take Heap<T>, the model object its class
// operators, strings the runtime library's own heap.
#include "jmodelinfilljoint.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <map>
#include <memory>
#include <mutex>
#include <new>
#include <stdexcept>
#include <string>

#if defined(_WIN32)
#define IJ_JMODEL_EXPORT __declspec(dllexport)
// The loader stub Itasca's plugin description asks for.
int __stdcall DllMain(void *, unsigned, void *) { return 1; }
#else
#define IJ_JMODEL_EXPORT __attribute__((visibility("default")))
#endif

// getName: the DLL's stem (jmodelinfilljoint of jmodelinfilljoint007.dll),
// with "d" appended in debug builds, as Itasca's example plugins do
// (jmodelyopi / jmodelyopid, jmodel2 / jmodel2d, cmodel<name> / cmodel<name>d);
// the model's own getName() below is the name users assign.
extern "C" {
#ifdef IJ_JMODEL_DEBUG
IJ_JMODEL_EXPORT const char *getName() { return "jmodelinfilljointd"; }
#else
IJ_JMODEL_EXPORT const char *getName() { return "jmodelinfilljoint"; }
#endif
IJ_JMODEL_EXPORT unsigned getMajorVersion() { return IJ_JMODEL_MAJOR; }
IJ_JMODEL_EXPORT unsigned getMinorVersion() { return jmodels::JModelInfillJoint::minor_version; }
IJ_JMODEL_EXPORT void *createInstance() {
  jmodels::JointModel *m = new jmodels::JModelInfillJoint();
  return static_cast<void *>(m);
}
}

namespace jmodels {

namespace {

const std::size_t n_parameters = ij_parameter_count();  // properties 1..n; n + 1 is the tolerance
using Values = JModelInfillJoint::Values;
// setProperty refuses a set whose time-step stiffness is infinite at normal
// stresses up to this (1 GPa, above any rock joint's), Pa.
const double check_sigma = 1e9;

// A C ABI status: any code >= 0 is a success (IJ_OK, or a positive "done,
// with a note" code a later C ABI may add); failures are negative.
bool failed(int code) { return code < 0; }

// |v| without overflow or underflow in the squares (a shear increment above
// ~1.3e154 made DVect3::mag() infinite, and the increment was lost).
double norm(const DVect3 &v) { return std::hypot(v.x(), v.y(), v.z()); }

// v / a component by component: a subnormal area a makes 1 / a infinite,
// and 0 * inf NaN, where 0 / a is 0.
DVect3 divided(const DVect3 &v, double a) { return DVect3(v.x() / a, v.y() / a, v.z() / a); }

[[noreturn]] void fail(int code, const std::string &what) {
  throw std::runtime_error(std::string("infilljoint: ") + ij_status_message(code) + ": " + what);
}

// A value in an error message: short, and exact enough to find it (not std::to_string's 300 digits of 1e300).
std::string text_of(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

std::string property_name(std::size_t i) { return i < n_parameters ? ij_parameter_name(i) : "tolerance"; }

std::size_t parameter_index(const char *name) {
  for (std::size_t i = 0; i < n_parameters; ++i)
    if (std::strcmp(ij_parameter_name(i), name) == 0) return i;
  return n_parameters;  // not reached for the names used here
}

// A model of the C ABI holding v (SI), or the failing code and index. The
// only pairwise rule is phi_c < phi: phi_c goes to 0 first and is set last,
// so any order of setProperty calls is accepted as long as the set is valid.
ij_model *make_model(const Values &v, int &code, std::size_t &bad) {
  ij_model *m = ij_model_create();
  if (!m) throw std::bad_alloc();
  // Start from Table 2 in Pa and m, the units of v: the core checks the set
  // after each value, and its bounds compare the moduli with N_u0, so a
  // start in MPa and mm would refuse the first SI modulus set beside them.
  ij_model_scale(m, 1e6, 1e-3);
  const std::size_t ic = parameter_index("phi_c_deg");
  ij_model_set(m, "phi_c_deg", 0.0);
  for (std::size_t k = 0; k <= n_parameters; ++k) {
    const std::size_t i = k < n_parameters ? (k < ic ? k : k + 1) : ic;  // phi_c_deg last
    if (i >= n_parameters) continue;
    code = ij_model_set(m, ij_parameter_name(i), v[i]);
    if (failed(code)) {
      bad = i;
      ij_model_destroy(m);
      return nullptr;
    }
  }
  const double tol = v[n_parameters];
  if (!(tol > 0.0 && tol < 1.0)) {
    code = IJ_E_TOLERANCE;
    bad = n_parameters;
    ij_model_destroy(m);
    return nullptr;
  }
  code = IJ_OK;
  return m;
}

// A host state with 0 <= |tau| < inside_t sigma (and sigma finite, the
// joint closed) is inside the relation's domain: ij_state3d_project would
// leave it as it is, so run() does not call it. inside_t is at most the
// relation's tan(phi) at any point: without the log law of phi (dphi_deg =
// 0) the line's slope is tan(phi) plus a dilatancy term >= 0 (Model::law),
// less a margin for the rounding of tan (10^-9, far above the few ulps by
// which two evaluations of tan(phi_deg pi / 180) could differ); with dphi_deg
// > 0 it is 0 (the test never passes; project decides). k <= t is all it
// needs: rounding is monotone, so k sigma <= t sigma as computed.
#ifdef IJ_JMODEL_NO_INSIDE_TEST
constexpr bool no_inside_test = true;
#else
constexpr bool no_inside_test = false;
#endif
double inside_slope(const Values &v) {
  if (v[parameter_index("dphi_deg")] != 0.0) return 0.0;
  return std::tan(v[parameter_index("phi_deg")] * 3.14159265358979323846 / 180.0) * (1.0 - 1e-9);
}

}  // namespace

struct JModelInfillJoint::Adopted {
  Values values;    // as values()
  ij_model *model;
  double tol;       // values[n_parameters]
  double inside_t;  // inside_slope(values), 0 if IJ_JMODEL_NO_INSIDE_TEST (the tests' reference)
  Adopted(const Values &v, ij_model *m)
      : values(v), model(m), tol(v[n_parameters]), inside_t(no_inside_test ? 0.0 : inside_slope(v)) {}
  Adopted(const Adopted &) = delete;
  Adopted &operator=(const Adopted &) = delete;
  ~Adopted() { ij_model_destroy(model); }
};

// Table 2 in Pa and m, tolerance 1e-8: the set of every new model (made
// once, shared).
JModelInfillJoint::JModelInfillJoint() {
  static const std::shared_ptr<const Adopted> defaults = [] {
    ij_model *m = ij_model_create();
    if (!m) throw std::bad_alloc();
    ij_model_scale(m, 1e6, 1e-3);
    Values v(n_parameters + 1);
    for (std::size_t i = 0; i < n_parameters; ++i) ij_model_get(m, ij_parameter_name(i), &v[i]);
    v[n_parameters] = 1e-8;  // integration tolerance
    ij_model_destroy(m);
    int code = IJ_OK;
    std::size_t bad = 0;
    m = make_model(v, code, bad);  // through the one path every set takes
    if (!m) fail(code, "default properties");
    return std::allocate_shared<const Adopted>(Heap<Adopted>(), v, m);
  }();
  adopted_ = defaults;
}

JModelInfillJoint::~JModelInfillJoint() = default;

void *JModelInfillJoint::operator new(std::size_t size) { return Heap<unsigned char>().allocate(size); }
void JModelInfillJoint::operator delete(void *p) noexcept { Heap<unsigned char>().deallocate(static_cast<unsigned char *>(p), 0); }

sdk::Text JModelInfillJoint::getName() const { return sdk::text("infilljoint"); }
sdk::Text JModelInfillJoint::getFullName() const { return sdk::text("Infilled rock joint (Duriez, Darve & Donze)"); }
sdk::Index JModelInfillJoint::getMinorVersion() const { return minor_version; }

sdk::Text JModelInfillJoint::getProperties() const {
  std::string s;
  for (std::size_t i = 0; i <= n_parameters; ++i) {
    if (i) s += ',';
    s += property_name(i);
    if (property_name(i) == "phi_deg") s += " friction";  // a synonym, in degrees as Itasca's friction
  }
  return sdk::text(s);
}

sdk::Text JModelInfillJoint::getStates() const { return sdk::text("slip-n,tension-n,slip-p,tension-p"); }

sdk::Property JModelInfillJoint::getProperty(Index index) const {
  if (index < 1 || index > n_parameters + 1) return sdk::Property(0.0);  // no such property
  return sdk::Property(values()[index - 1]);
}

// One value at a time, in any order: the set is checked as a whole by
// initialize() (at the next run). Refused here, the value not taken: NaN or
// infinite, or one that makes a time-step stiffness infinite.
void JModelInfillJoint::setProperty(Index index, const Property &p, Index restoreVersion) {
  if (index < 1 || index > n_parameters + 1)
    fail(IJ_E_UNKNOWN_PARAMETER, "no property with index " + std::to_string(index) + " (1.." +
                                     std::to_string(n_parameters + 1) + ")");
  const double v = sdk::number(p);
  const std::string what = property_name(index - 1) + " = " + text_of(v);
  if (!std::isfinite(v)) fail(IJ_E_PARAMETER, what);
  const double before = values()[index - 1];
  edit()[index - 1] = v;
  if (!std::isfinite(normal_bound(check_sigma)) || !std::isfinite(getMaxShearStiffness())) {
    edit()[index - 1] = before;
    fail(IJ_E_PARAMETER, what + ": the largest stiffness for the time step would be infinite; value not taken");
  }
  JointModel::setProperty(index, p, restoreVersion);  // setValid(0): initialize() before the next run
}

const Values &JModelInfillJoint::values() const { return pending_ ? *pending_ : adopted_->values; }

Values &JModelInfillJoint::edit() {
  if (!pending_) pending_.emplace(adopted_->values);
  return *pending_;
}

// Equal sets (bit for bit) adopted by different objects share one Adopted:
// 3DEC sets the properties on each sub-contact's object, and a set of its
// own per object put one ij_model per sub-contact in memory, which run()
// then missed in cache on every call. The registry maps the sets' bits to
// the sets in use (weak: a set goes with its last object), ordered so that
// a scene with a set per sub-contact adopts in O(log n); expired entries
// are swept when the map has doubled since the last sweep. run() never sees
// it, and initialize() may run on several threads at once, hence the lock.
std::shared_ptr<const JModelInfillJoint::Adopted> JModelInfillJoint::shared_set(const Values &v) {
  using Key = std::vector<std::uint64_t, Heap<std::uint64_t>>;
  using Entry = std::pair<const Key, std::weak_ptr<const Adopted>>;
  static std::mutex lock;
  static std::map<Key, std::weak_ptr<const Adopted>, std::less<Key>, Heap<Entry>> sets;
  static std::size_t sweep_at = 64;
  Key key(v.size());
  std::memcpy(key.data(), v.data(), v.size() * sizeof(double));
  const std::lock_guard<std::mutex> hold(lock);
  std::weak_ptr<const Adopted> &entry = sets[key];
  if (std::shared_ptr<const Adopted> found = entry.lock()) return found;
  int code = IJ_OK;
  std::size_t bad = 0;
  ij_model *m = make_model(v, code, bad);
  if (!m) {
    sets.erase(key);
    fail(code, "property " + property_name(bad) + " = " + text_of(v[bad]) +
                   " (checked with the whole set; the previous set stays in use)");
  }
  std::shared_ptr<const Adopted> made = std::allocate_shared<const Adopted>(Heap<Adopted>(), v, m);
  entry = made;
  if (sets.size() >= sweep_at) {
    for (auto it = sets.begin(); it != sets.end();) it = it->second.expired() ? sets.erase(it) : std::next(it);
    sweep_at = 2 * std::max<std::size_t>(64, sets.size());
  }
  return made;
}

void JModelInfillJoint::adopt() {
  if (!pending_) return;
  if (*pending_ != adopted_->values) adopted_ = shared_set(*pending_);
  pending_.reset();
}

double JModelInfillJoint::adopted(const char *name) const { return adopted_->values[parameter_index(name)]; }

void JModelInfillJoint::initialize(Dim dim, State *s) {
  adopt();                        // throws on an invalid set: stays invalid, retried next time
  JointModel::initialize(dim, s);  // setValid(dim)
  // The time-step bound follows the in-situ stress from the start.
  if (s && s->area_ > 0.0 && std::isfinite(s->normal_force_) && std::isfinite(s->area_))
    sigma_peak_ = std::max(sigma_peak_, s->normal_force_ / s->area_);
}

void JModelInfillJoint::take_properties(const JModelInfillJoint &o) {
  if (&o == this) return;
  adopted_ = o.adopted_;
  pending_.reset();
  if (o.pending_) pending_.emplace(*o.pending_);
}

void JModelInfillJoint::take_contact(const JModelInfillJoint &o) {
  u_ = o.u_;
  opening_ = o.opening_;
  slide_ = o.slide_;
  flags_ = o.flags_;
  projections_ = o.projections_;
  sigma_peak_ = o.sigma_peak_;
  std::copy(o.energy_, o.energy_ + 4, energy_);
  energy_on_ = o.energy_on_;
}

// A new subcontact: the same properties, a virgin state.
JModelInfillJoint *JModelInfillJoint::clone() const {
  JModelInfillJoint *c = new JModelInfillJoint();
  c->take_properties(*this);
  return c;
}

void JModelInfillJoint::copy(const JointModel *mod) {
  const JModelInfillJoint *o = dynamic_cast<const JModelInfillJoint *>(mod);
  if (!o) fail(IJ_E_NULL, "copy: the model is not an infilljoint model");
  JointModel::copy(mod);
  take_properties(*o);
  take_contact(*o);
}

double JModelInfillJoint::bound_value(const char *name) const {
  const double v = values()[parameter_index(name)];
  return std::isfinite(v) && v > 0.0 ? v : adopted(name);
}

// Gershgorin bounds of the loading and unloading moduli over every stress
// ratio (eqs. 22-24), per unit area, from the properties alone: the normal
// one at the larger of sigma_ref and the largest normal stress this
// subcontact saw in its last run (N_u grows like sigma^n). Bounds of the set
// as given when it is usable, else of the set in use. setProperty refuses a
// value that makes either bound infinite at sigma_ref; a normal stress so
// large that the bound overflows reports the largest finite double (still
// an upper bound: the time step the host derives is 0 in effect, never NaN).
double JModelInfillJoint::normal_bound(double sigma) const {
  auto p = [this](const char *name) { return bound_value(name); };
  const double n = p("normal_exponent") < 1.0 ? p("normal_exponent") : adopted("normal_exponent");
  const double sref = p("sigma_ref"), s = std::max(sref, sigma);
  const double n_gamma = std::max({p("N_gamma0"), p("N_gamma_dil"), p("dilatancy_unload_ratio") * p("N_gamma_dil")});
  const double n_u = std::max(1.0, p("normal_unload_ratio")) * std::max(p("N_u0"), p("N_uf"));
  return n_gamma + n_u * std::pow(s / sref, n);
}

double JModelInfillJoint::getMaxNormalStiffness() const { return std::min(normal_bound(sigma_peak_), DBL_MAX); }

double JModelInfillJoint::getMaxShearStiffness() const {
  auto p = [this](const char *name) { return bound_value(name); };
  return std::max(p("G_gamma0"), p("G_gammaf")) + std::max(p("G_u_max_plus"), p("G_u_max_minus"));
}

namespace {
// The state bits at the start of a run() call: the last call's "now" bits become "past" ones.
std::uint32_t rolled_over(std::uint32_t bits) {
  if (bits & JModelInfillJoint::slip_now) bits |= JModelInfillJoint::slip_past;
  if (bits & JModelInfillJoint::tension_now) bits |= JModelInfillJoint::tension_past;
  return bits & ~(JModelInfillJoint::slip_now | JModelInfillJoint::tension_now);
}

// Refuses a subcontact whose area, force or displacement increment is not
// finite, or whose area is negative.
void check_subcontact(const State &s) {
  const double A = s.area_, Fn0 = s.normal_force_, dn = s.normal_disp_inc_;
  const DVect3 Fs0 = s.shear_force_, ds = s.shear_disp_inc_;
  // All finite: x * 0 is 0 for each (NaN for an infinite or NaN x).
  const double zero = (A * 0.0 + Fn0 * 0.0 + dn * 0.0) + (Fs0.x() * 0.0 + Fs0.y() * 0.0 + Fs0.z() * 0.0) +
                      (ds.x() * 0.0 + ds.y() * 0.0 + ds.z() * 0.0);
  if (!(zero == 0.0)) fail(IJ_E_NONFINITE, "run: area, force or displacement increment of the subcontact");
  if (A < 0.0) fail(IJ_E_STATE, "run: the subcontact area must be >= 0, got " + text_of(A));
}

// A degenerate subcontact (area 0) carries no force and defines no stress:
// the relation's own state waits for the next call with an area.
void release(State *s) {
  s->normal_force_inc_ = -s->normal_force_;
  s->shear_force_inc_ = s->shear_force_ * -1.0;
  s->normal_force_ = 0.0;
  s->shear_force_ = DVect3(0.0, 0.0, 0.0);
  s->dnop_ = 0.0;
  s->state_ = rolled_over(s->state_);
}

// The plane of the shear stress tau and the shear increment ds, in which the
// relation steps: the 3D form is isotropic, so any such basis gives the same
// vectors.
struct ShearPlane {
  DVect3 e1;    // along tau (along ds if there is no shear stress)
  DVect3 e2;    // across e1 in the plane of ds (0 if ds is along e1)
  double tau1;  // |tau| along e1, Pa (0: no shear stress)
  double d1;    // the increment along e1, m
  double d2;    // and along e2, m
};

ShearPlane shear_plane(const DVect3 &t0, const DVect3 &ds) {
  const double tm = norm(t0), dm = norm(ds);
  // A shear stress whose square overflows (above ~1.3e154 Pa) is refused, as
  // a NaN is: the relation's moduli square it (the core would integrate on
  // such a state for minutes). The increment's norm is taken without
  // squaring: any finite increment is stepped, never dropped.
  if (!(tm * tm < HUGE_VAL))
    fail(IJ_E_NONFINITE, "run: shear stress |tau| = " + text_of(tm) + " Pa of the subcontact (its square overflows)");
  // At the other end, a shear stress whose square is subnormal (|tau| below
  // ~1.5e-154 Pa) is taken as 0: the relation's arithmetic on such a state
  // runs on subnormal numbers, orders of magnitude slower, for a stress that
  // means nothing physically (DVect3::mag() zeroed it below ~1e-162 Pa).
  const bool no_shear = tm * tm < DBL_MIN;
  const DVect3 e1 = !no_shear ? divided(t0, tm) : dm > 0.0 ? divided(ds, dm) : DVect3(1.0, 0.0, 0.0);
  const double d1 = ds | e1;
  const DVect3 across = ds - e1 * d1;
  const double am = norm(across);
  const bool sideways = am > 1e-14 * dm;
  return {e1, sideways ? divided(across, am) : DVect3(0.0, 0.0, 0.0), no_shear ? 0.0 : tm, d1, sideways ? am : 0.0};
}

// dnop_ as Itasca's models: the whole increment dn, except on the call that
// separates a closed joint: the part before separation.
double dnop_of(double dn, double start_opening, double opening) {
  if (start_opening == 0.0 && opening > 0.0 && dn > 0.0) return std::min(dn, std::max(0.0, dn - opening));
  return dn;
}

// The host's state j brought into the relation's domain (m's) where it may
// lie outside; returns ij_state3d_project's bits (0: left as it was).
std::uint32_t projected_into_domain(const ij_model *m, double inside_t, ij_state3d &j) {
  // Certainly inside (Adopted::inside_t): what ij_state3d_project would
  // leave unchanged (tau2 = gamma = 0, tm >= 0; tm < inside_t sigma with
  // sigma finite makes tm finite and sigma > 0).
  const bool inside = j.opening == 0.0 && j.tau1 < inside_t * j.sigma && j.sigma <= DBL_MAX && j.u * 0.0 == 0.0;
  std::uint32_t projected = 0;
  if (!inside)
    if (const int rc = ij_state3d_project(m, &j, &projected); failed(rc)) fail(rc, "run: host state");
  return projected;
}

// The state bits after a run() call: the last call's rolled over, then this
// call's slip and tension (the relation's or the projection's).
std::uint32_t state_after(std::uint32_t bits, std::uint32_t flags, std::uint32_t projected) {
  bits = rolled_over(bits);
  if ((flags & IJ_FLAG_SLIDING) || (projected & IJ_PROJECT_LINE)) bits |= JModelInfillJoint::slip_now;
  if ((flags & IJ_FLAG_OPEN) || (projected & IJ_PROJECT_TENSION)) bits |= JModelInfillJoint::tension_now;
  return bits;
}
}  // namespace

void JModelInfillJoint::track_energy(const ij_state3d &j, double A, const DVect3 &Fs_start, const DVect3 &Fs1,
                                     const DVect3 &ds) {
  energy_on_ = true;
  if (j.flags & IJ_FLAG_SLIDING) energy_[kwESlip - 1] -= (Fs_start + Fs1) * 0.5 | ds;
  double P[4], M[4];
  const double tau = std::hypot(j.tau1, j.tau2);
  energy_[kwEStrainShear - 1] = 0.5 * A * tau * tau / adopted("G_gamma0");  // recoverable at G_gamma0
  energy_[kwEStrainCompression - 1] = 0.0;
  if (j.sigma > 0.0 && !failed(ij_moduli(adopted_->model, tau, j.sigma, P, M)))  // at N_u^- ~ sigma^n
    energy_[kwEStrainCompression - 1] = A * j.sigma * j.sigma / ((2.0 - adopted("normal_exponent")) * M[3]);
}

void JModelInfillJoint::run(Dim dim, State *s) {
  if (!s) fail(IJ_E_NULL, "run: no state");
  JointModel::run(dim, s);  // initialize() after a property change
  // Asked before the state is read: no values are live across the host's
  // virtual call (a degenerate subcontact does not use it).
  const bool energy = energy_on_ || s->trackEnergy();
  check_subcontact(*s);
  if (s->area_ == 0.0) {
    release(s);
    return;
  }
  const double A = s->area_, Fn0 = s->normal_force_, dn = s->normal_disp_inc_;
  const DVect3 Fs0 = s->shear_force_, ds = s->shear_disp_inc_;
  // The relation's shear stress tau is along -Fs (Itasca's force opposes the
  // displacement that built it).
  const ShearPlane p = shear_plane(divided(Fs0, -A), ds);
  ij_state3d j;
  std::memset(&j, 0, sizeof j);
  j.tau1 = p.tau1;
  j.sigma = Fn0 / A;
  j.u = u_;
  j.opening = opening_;
  j.slide = slide_;
  j.flags = flags_;
  const std::uint32_t projected = projected_into_domain(adopted_->model, adopted_->inside_t, j);
  const double start_tau1 = j.tau1, start_sigma = j.sigma, start_opening = j.opening;
  if (p.d1 != 0.0 || p.d2 != 0.0 || dn != 0.0) {
    if (const int rc = ij_step3d(adopted_->model, &j, p.d1, p.d2, -dn, adopted_->tol); failed(rc))
      fail(rc, "run: step");
  } else {
    j.flags = j.opening > 0.0 ? static_cast<std::uint32_t>(IJ_FLAG_OPEN) : 0u;  // no displacement: no slip in this call
  }
  const DVect3 Fs1 = (p.e1 * j.tau1 + p.e2 * j.tau2) * (-A);
  const double Fn1 = j.sigma * A;
  if (energy) track_energy(j, A, p.e1 * (-A * start_tau1), Fs1, ds);

  s->normal_force_inc_ = Fn1 - Fn0;
  s->shear_force_inc_ = Fs1 - Fs0;
  s->normal_force_ = Fn1;
  s->shear_force_ = Fs1;
  s->dnop_ = dnop_of(dn, start_opening, j.opening);
  s->state_ = state_after(s->state_, j.flags, projected);
  u_ = j.u;
  opening_ = j.opening;
  slide_ = j.slide;
  flags_ = j.flags;
  sigma_peak_ = std::max(start_sigma, j.sigma);
  if (projected) ++projections_;
}

// Strength over stress (the factor of safety of the subcontact), at most 10
// by Itasca's convention; 0 when the joint carries no compression.
namespace {
double strength_ratio(double tan_phi, double Fn, const DVect3 &shear) {
  const double Fs = norm(shear);
  if (!(Fn > 0.0) || !std::isfinite(Fn) || !std::isfinite(Fs)) return 0.0;
  return Fs > 0.0 ? std::min(10.0, tan_phi * Fn / Fs) : 10.0;
}
}  // namespace
#if IJ_JMODEL_MAJOR >= 9
double JModelInfillJoint::getStrengthStressRatio(const double &normal_force, const DVect3 &shear_force) const {
  return strength_ratio(std::tan(adopted("phi_deg") * 3.14159265358979323846 / 180.0), normal_force, shear_force);
}
#else
double JModelInfillJoint::getStressStrengthRatio(const State &s) const {
  return strength_ratio(std::tan(adopted("phi_deg") * 3.14159265358979323846 / 180.0), s.normal_force_, s.shear_force_);
}
#endif

// Factor-of-safety runs: the strength of the relation is tan(phi); phi_c
// scales with it (tan(phi_c) x factor), so that phi_c < phi is kept. Either
// index scales both once; other properties are not strengths and are left.
void JModelInfillJoint::scaleProperties(const double &factor, const std::vector<Index> &indices) {
  if (!(factor > 0.0) || !std::isfinite(factor)) fail(IJ_E_PARAMETER, "scaleProperties: factor " + text_of(factor));
  const Index ip = static_cast<Index>(parameter_index("phi_deg")) + 1, ic = static_cast<Index>(parameter_index("phi_c_deg")) + 1;
  if (std::find_if(indices.begin(), indices.end(), [&](Index i) { return i == ip || i == ic; }) == indices.end()) return;
  const double deg = 180.0 / 3.14159265358979323846;
  Values &v = edit();
  for (Index i : {ip, ic}) v[i - 1] = std::atan(std::tan(v[i - 1] / deg) * factor) * deg;
  setValid(0);
}

bool JModelInfillJoint::isSliding(const State &s) { return (s.state_ & slip_now) != 0; }

// Energies (per subcontact): strain-shear and strain-compression are the
// recoverable energies at the current state (unloading at G_gamma0 and at
// N_u^-), strain-tension is 0 (the infill carries no tension), slip is the
// work of the shear force in calls on the Mohr-Coulomb line, accumulated.
double JModelInfillJoint::getEnergy(Index key) const { return key >= 1 && key <= 4 ? energy_[key - 1] : 0.0; }
bool JModelInfillJoint::getEnergyAccumulate(Index key) const { return key == kwESlip; }
void JModelInfillJoint::setEnergy(Index key, const double &value) {
  if (key >= 1 && key <= 4) energy_[key - 1] = value;
}
void JModelInfillJoint::activateEnergy() { energy_on_ = true; }
bool JModelInfillJoint::getEnergyActivated() const { return energy_on_; }

// Binary record (little-endian as written by the host's platform): magic
// IJJM, the format (uint32), the properties by NAME (uint32 count, then for
// each: uint32 length, the name's bytes, the value as a double), then the
// subcontact's state. The host restores the properties by index first
// (setProperty(i, v, 1)); the names here override them, so that a record
// written by a build with another property list (a parameter added or moved)
// restores onto the right properties, and a property this build does not
// know is refused. Format 1 (no names: the properties by index only) is
// refused: which property an old index meant cannot be known.
namespace {
const char save_magic[4] = {'I', 'J', 'J', 'M'};
const std::uint32_t max_record_names = 1024, max_name_length = 256;  // a corrupt count or length is refused
template <class T> void put(std::ostream &o, const T &v) { o.write(reinterpret_cast<const char *>(&v), sizeof v); }
template <class T> bool get(std::istream &i, T &v) { return static_cast<bool>(i.read(reinterpret_cast<char *>(&v), sizeof v)); }
}  // namespace

void JModelInfillJoint::save(std::ostream &o) const {
  JointModel::save(o);
  o.write(save_magic, 4);
  put(o, save_format);
  const Values &v = values();
  put(o, static_cast<std::uint32_t>(v.size()));
  for (std::size_t k = 0; k < v.size(); ++k) {
    const std::string name = property_name(k);
    put(o, static_cast<std::uint32_t>(name.size()));
    o.write(name.data(), static_cast<std::streamsize>(name.size()));
    put(o, v[k]);
  }
  for (double x : {u_, opening_, slide_, sigma_peak_, energy_[0], energy_[1], energy_[2], energy_[3]}) put(o, x);
  put(o, flags_);
  put(o, projections_);
  put(o, static_cast<std::uint8_t>(energy_on_ ? 1 : 0));
}

// Reads and checks everything first: a truncated, foreign or unrunnable
// record (a state run() could not continue from) throws and leaves the
// model as it was.
void JModelInfillJoint::restore(std::istream &i, Index restoreVersion) {
  JointModel::restore(i, restoreVersion);
  char magic[4] = {0, 0, 0, 0};
  std::uint32_t format = 0;
  i.read(magic, 4);
  if (!get(i, format) || std::memcmp(magic, save_magic, 4) != 0) fail(IJ_E_STATE, "restore: not an infilljoint record");
  if (format == 1)
    fail(IJ_E_STATE, "restore: record format 1 was written by an older build that saved the properties by index only; "
                     "this build cannot tell which property each index meant: assign the model again from the data file");
  if (format != save_format)
    fail(IJ_E_STATE, "restore: record format " + std::to_string(format) + " unknown to this build (format " +
                         std::to_string(save_format) + "): written by a newer build?");
  // The properties: this build's defaults, then every recorded name.
  const JModelInfillJoint fresh;
  Values v = fresh.values();
  std::uint32_t count = 0;
  if (!get(i, count) || count > max_record_names) fail(IJ_E_STATE, "restore: truncated or corrupt record (property count)");
  for (std::uint32_t k = 0; k < count; ++k) {
    std::uint32_t length = 0;
    if (!get(i, length) || length > max_name_length) fail(IJ_E_STATE, "restore: truncated or corrupt record (property name)");
    std::string name(length, ' ');
    double value = 0.0;
    if (!i.read(&name[0], length) || !get(i, value)) fail(IJ_E_STATE, "restore: truncated record");
    std::size_t index = 0;
    while (index < v.size() && property_name(index) != name) ++index;
    if (index == v.size())
      fail(IJ_E_STATE, "restore: the record's property '" + name + "' is unknown to this build (written by a newer build?)");
    if (!std::isfinite(value)) fail(IJ_E_NONFINITE, "restore: property " + name + " = " + text_of(value));
    v[index] = value;
  }
  double d[8];
  std::uint32_t flags = 0, projections = 0;
  std::uint8_t on = 0;
  bool ok = true;
  for (double &x : d) ok = ok && get(i, x);
  ok = ok && get(i, flags) && get(i, projections) && get(i, on);
  if (!ok) fail(IJ_E_STATE, "restore: truncated record");
  for (double x : d)
    if (!std::isfinite(x)) fail(IJ_E_NONFINITE, "restore: record state");
  // Only states run() can continue from: what a run leaves.
  if (d[1] < 0.0) fail(IJ_E_STATE, "restore: opening " + text_of(d[1]) + " < 0 in the record");
  if (d[2] < 0.0) fail(IJ_E_STATE, "restore: accumulated sliding " + text_of(d[2]) + " < 0 in the record");
  if (d[3] < 0.0) fail(IJ_E_STATE, "restore: peak normal stress " + text_of(d[3]) + " < 0 in the record");
  if (flags & ~static_cast<std::uint32_t>(IJ_FLAG_SLIDING | IJ_FLAG_OPEN))
    fail(IJ_E_STATE, "restore: unknown flag bits " + std::to_string(flags) + " in the record");
  std::shared_ptr<const Adopted> set = shared_set(v);  // throws (naming the property) on an invalid set
  adopted_ = set;
  pending_.reset();
  u_ = d[0];
  opening_ = d[1];
  slide_ = d[2];
  sigma_peak_ = d[3];
  std::copy(d + 4, d + 8, energy_);
  flags_ = flags;
  projections_ = projections;
  energy_on_ = on != 0;
  setValid(0);
}

}  // namespace jmodels
