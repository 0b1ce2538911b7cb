// An adapter of the shape block codes use for user joint models (UDEC/3DEC
// style): one object per model, called once per sub-contact per cycle with a
// state record. Written from the public description of such interfaces only
// (docs/block-code.md, "Registering the adapter"); it uses nothing but the C
// ABI (infilljoint.h), so a plugin library needs only libinfilljoint_c.
//
// SI at the face: forces in N, areas in m^2, displacements in m, properties
// in Pa, Pa/m and degrees. Signs at the face are the block code's: normal
// displacement increment > 0 when the joint OPENS, normal force > 0 in
// compression; the shear force has the direction of the shear displacement
// that built it (tau and gamma of the relation). Shear quantities are 3-vectors
// in the joint plane (a 2D host uses one component and leaves the others 0).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "../infilljoint.h"

namespace infilljoint {
namespace plugin {

// State bits the host plots. Each call first turns "now" bits into "past".
enum : std::uint32_t {
  slip_now = 1u << 0,      // on the Mohr-Coulomb line at the end of this call
  tension_now = 1u << 1,   // open (the infill carries no tension) at the end of this call
  slip_past = 1u << 2,     // was on the line in an earlier call
  tension_past = 1u << 3,  // was open in an earlier call
};

// Per-contact scratch kept by the host between calls (plain doubles).
constexpr int working_size = 8;

// The record passed for one sub-contact and one call.
struct JointState {
  // --- in (set by the host) ---
  double area = 0.0;                       // contact area (m^2)
  double normal_disp_inc = 0.0;            // normal displacement increment, > 0 opening (m)
  double shear_disp_inc[3] = {0, 0, 0};    // shear displacement increment, in the joint plane (m)
  double normal_force = 0.0;               // current normal force, > 0 compression (N)
  double shear_force[3] = {0, 0, 0};       // current shear force (N)
  // --- out (set by the model) ---
  double normal_force_inc = 0.0;           // normal force increment, > 0 more compression (N)
  double shear_force_inc[3] = {0, 0, 0};   // shear force increment (N)
  double normal_disp_open = 0.0;           // part of normal_disp_inc taken while open (m, >= 0); the
                                           // joint opened at normal_disp_inc - normal_disp_open
  std::uint32_t state = 0;                 // slip_now | tension_now | slip_past | tension_past
  int status = 0;                          // IJ_OK or the IJ_E_* code of a failed call
  // --- kept between calls (host-owned, opaque to the host) ---
  double working[working_size] = {0, 0, 0, 0, 0, 0, 0, 0};
};

// Layout of JointState::working.
enum Working : int {
  w_u = 0,        // normal displacement of the relation, > 0 closure (m)
  w_opening = 1,  // extension past sigma = 0 (m)
  w_gamma = 2,    // 2, 3, 4: accumulated shear displacement (m)
  w_flags = 5,    // IJ_FLAG_* of the last step
  w_init = 6,     // 1 once initialised
};

class InfilledJointModel {
 public:
  InfilledJointModel() : model_(ij_model_create()) {
    if (model_) ij_model_scale(model_, 1e6, 1e-3);  // Table 2 in Pa, m
    const std::size_t n = ij_parameter_count();
    values_.resize(n);
    for (std::size_t i = 0; i < n; ++i) ij_model_get(model_, ij_parameter_name(i), &values_[i]);
  }
  ~InfilledJointModel() { ij_model_destroy(model_); }
  InfilledJointModel(const InfilledJointModel &o) : InfilledJointModel() { copy_from(o); }
  InfilledJointModel &operator=(const InfilledJointModel &o) {
    if (this != &o) copy_from(o);
    return *this;
  }

  // --- identification -----------------------------------------------------
  static const char *name() { return "infilled"; }
  static int major_version() { return 1; }
  static int minor_version() { return 0; }
  InfilledJointModel *clone() const { return new InfilledJointModel(*this); }
  void copy_from(const InfilledJointModel &o) {
    values_ = o.values_;
    tol_ = o.tol_;
    dirty_ = true;
    kn_max_ = o.kn_max_;
    ks_max_ = o.ks_max_;
  }

  // --- properties ---------------------------------------------------------
  // Comma-separated names, the order of the indices below: the parameters of
  // the relation (C ABI / Python names, SI values) and the integration
  // tolerance "tolerance".
  std::string properties() const {
    std::string s;
    for (std::size_t i = 0; i < ij_parameter_count(); ++i) {
      if (i) s += ",";
      s += ij_parameter_name(i);
    }
    return s + ",tolerance";
  }
  std::size_t property_count() const { return ij_parameter_count() + 1; }
  // Index of a property name, -1 if unknown.
  int property_index(const char *name) const {
    for (std::size_t i = 0; i < ij_parameter_count(); ++i)
      if (std::strcmp(ij_parameter_name(i), name) == 0) return static_cast<int>(i);
    return std::strcmp(name, "tolerance") == 0 ? static_cast<int>(ij_parameter_count()) : -1;
  }
  double property(std::size_t i) const { return i < values_.size() ? values_[i] : tol_; }
  // Stores one value. The set is validated as a whole at the next initialize()
  // or run(), so properties may come one by one in any order (as on restore).
  int set_property(std::size_t i, double v) {
    if (i > values_.size()) return IJ_E_UNKNOWN_PARAMETER;
    if (!std::isfinite(v)) return IJ_E_NONFINITE;
    if (i == values_.size()) {
      if (!(v > 0.0 && v < 1.0)) return IJ_E_TOLERANCE;
      tol_ = v;
    } else {
      values_[i] = v;
      dirty_ = true;
    }
    return IJ_OK;
  }
  // The state bit names, in bit order.
  static const char *states() { return "slip-n,tension-n,slip-p,tension-p"; }

  // --- calls --------------------------------------------------------------
  // Validates the property set (IJ_E_PARAMETER names nothing: the host
  // reports the model). Called by run() when properties changed.
  int initialize() {
    if (!model_) return IJ_E_NULL;
    if (!dirty_) return IJ_OK;
    // Pairwise rules (phi_c < phi) may reject a value against the previous
    // one: repeat the passes until the whole set is adopted.
    const std::size_t n = values_.size();
    int rc = IJ_OK;
    for (std::size_t pass = 0; pass <= n; ++pass) {
      rc = IJ_OK;
      for (std::size_t i = 0; i < n; ++i) {
        double cur;
        ij_model_get(model_, ij_parameter_name(i), &cur);
        if (cur == values_[i]) continue;
        const int r = ij_model_set(model_, ij_parameter_name(i), values_[i]);
        if (r != IJ_OK) rc = r;
      }
      if (rc == IJ_OK) break;
    }
    if (rc == IJ_OK) dirty_ = false;
    return rc;
  }

  // One sub-contact, one cycle. Returns IJ_OK or an IJ_E_* code (also in
  // s.status); on failure the force increments are zero and working is kept.
  int run(JointState &s) {
    s.state = (s.state & (slip_past | tension_past)) | ((s.state & (slip_now | tension_now)) << 2);
    s.normal_force_inc = 0.0;
    s.shear_force_inc[0] = s.shear_force_inc[1] = s.shear_force_inc[2] = 0.0;
    s.normal_disp_open = 0.0;
    int rc = initialize();
    if (rc == IJ_OK && !(s.area > 0.0)) rc = IJ_E_STATE;
    if (rc != IJ_OK) return s.status = rc;
    const double A = s.area;
    const double *F = s.shear_force, *d = s.shear_disp_inc;
    // Basis of the plane spanned by the shear force and the increment; the 3D
    // form is isotropic, so any such basis gives the same vectors.
    double e1[3] = {0, 0, 0}, e2[3] = {0, 0, 0};
    const double Fm = norm(F), dm = norm(d);
    if (Fm > 0.0) for (int k = 0; k < 3; ++k) e1[k] = F[k] / Fm;
    else if (dm > 0.0) for (int k = 0; k < 3; ++k) e1[k] = d[k] / dm;
    const double d1 = dot(d, e1);
    double p[3];
    for (int k = 0; k < 3; ++k) p[k] = d[k] - d1 * e1[k];
    const double pm = norm(p);
    if (pm > 0.0 && pm > 1e-14 * dm) for (int k = 0; k < 3; ++k) e2[k] = p[k] / pm;
    const double d2 = dot(d, e2);

    ij_state3d j;
    j.tau1 = Fm / A;
    j.tau2 = 0.0;
    j.sigma = s.normal_force / A;
    const bool fresh = s.working[w_init] == 0.0;
    j.u = fresh ? 0.0 : s.working[w_u];
    j.opening = fresh ? 0.0 : s.working[w_opening];
    j.gamma1 = j.gamma2 = 0.0;
    j.flags = 0;
    j.reserved = 0;
    if (j.sigma < 0.0 && j.sigma > -1e-12 * A * sigma_ref()) j.sigma = 0.0;
    if (j.opening > 0.0 && (j.sigma != 0.0 || j.tau1 != 0.0)) j.opening = 0.0;  // the host re-loaded it
    // Forces come back from stresses x area: allow that rounding at the line.
    const double t_phi = std::tan(values_[index("phi_deg")] * 3.14159265358979323846 / 180.0);
    if (j.tau1 > t_phi * j.sigma && j.tau1 <= t_phi * j.sigma * (1.0 + 1e-9)) j.tau1 = t_phi * j.sigma;
    const double opening0 = j.opening;
    if (d1 != 0.0 || d2 != 0.0 || s.normal_disp_inc != 0.0) {
      rc = ij_step3d(model_, &j, d1, d2, -s.normal_disp_inc, tol_);
      if (rc != IJ_OK) return s.status = rc;
    } else {
      j.flags = j.opening > 0.0 ? static_cast<std::uint32_t>(IJ_FLAG_OPEN) : 0u;  // no increment: no slip in this call
    }

    const double Fn = j.sigma * A;
    s.normal_force_inc = Fn - s.normal_force;
    for (int k = 0; k < 3; ++k) s.shear_force_inc[k] = (j.tau1 * e1[k] + j.tau2 * e2[k]) * A - F[k];
    if (j.opening > 0.0 && s.normal_disp_inc > 0.0)
      s.normal_disp_open = std::fmin(s.normal_disp_inc, j.opening - opening0 > 0.0 ? j.opening - opening0 : 0.0);
    s.working[w_u] = j.u;
    s.working[w_opening] = j.opening;
    for (int k = 0; k < 3; ++k) s.working[w_gamma + k] += d[k];
    s.working[w_flags] = static_cast<double>(j.flags);
    s.working[w_init] = 1.0;
    if (j.flags & IJ_FLAG_SLIDING) s.state |= slip_now;
    if (j.flags & IJ_FLAG_OPEN) s.state |= tension_now;
    note_stiffness(std::hypot(j.tau1, j.tau2), j.sigma);
    return s.status = IJ_OK;
  }

  // --- time step ----------------------------------------------------------
  // Largest normal and shear stiffness (Pa/m, per unit area: the host
  // multiplies by the contact area) met by run() since the last reset: the
  // Gershgorin bound of the loading and unloading moduli at the end states,
  // never less than the bound at sigma = sigma_ref.
  double max_normal_stiffness() const { return kn_max_; }
  double max_shear_stiffness() const { return ks_max_; }
  void reset_stiffness() { kn_max_ = ks_max_ = 0.0; }

  // --- save / restore -------------------------------------------------------
  // The model's data as plain doubles: the property values in the order of
  // properties(). Restore: set_property(i, data[i]) one by one.
  std::vector<double> save() const {
    std::vector<double> v = values_;
    v.push_back(tol_);
    return v;
  }
  int restore(const double *data, std::size_t n) {
    if (n != property_count()) return IJ_E_STATE;
    for (std::size_t i = 0; i < n; ++i)
      if (const int r = set_property(i, data[i]); r != IJ_OK) return r;
    return initialize();
  }
  // A contact's state as plain data (JointState is trivially copyable): the
  // forces, the state bits and the working array.
  static constexpr std::size_t contact_data_size = 4 + 1 + working_size;
  static void save_contact(const JointState &s, double out[contact_data_size]) {
    out[0] = s.normal_force;
    for (int k = 0; k < 3; ++k) out[1 + k] = s.shear_force[k];
    out[4] = static_cast<double>(s.state);
    for (int k = 0; k < working_size; ++k) out[5 + k] = s.working[k];
  }
  static void restore_contact(JointState &s, const double in[contact_data_size]) {
    s.normal_force = in[0];
    for (int k = 0; k < 3; ++k) s.shear_force[k] = in[1 + k];
    s.state = static_cast<std::uint32_t>(in[4]);
    for (int k = 0; k < working_size; ++k) s.working[k] = in[5 + k];
  }

  const ij_model *c_model() const { return model_; }

 private:
  ij_model *model_ = nullptr;
  std::vector<double> values_;
  double tol_ = 1e-8;
  bool dirty_ = false;
  double kn_max_ = 0.0, ks_max_ = 0.0;

  static double dot(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  static double norm(const double *a) { return std::sqrt(dot(a, a)); }
  std::size_t index(const char *name) const { return static_cast<std::size_t>(property_index(name)); }
  double sigma_ref() const { return values_[index("sigma_ref")]; }

  void bounds(double tau, double sigma, double &kn, double &ks) const {
    double P[4], M[4];
    kn = ks = 0.0;
    if (ij_moduli(model_, tau, sigma, P, M) != IJ_OK) return;
    ks = std::fmax(std::fabs(P[0]), std::fabs(M[0])) + std::fmax(std::fabs(P[1]), std::fabs(M[1]));
    kn = std::fmax(std::fabs(P[2]), std::fabs(M[2])) + std::fmax(std::fabs(P[3]), std::fabs(M[3]));
  }
  void note_stiffness(double tau, double sigma) {
    double kn, ks, kn0, ks0;
    bounds(tau, sigma, kn, ks);
    bounds(0.0, sigma_ref(), kn0, ks0);
    kn_max_ = std::fmax(kn_max_, std::fmax(kn, kn0));
    ks_max_ = std::fmax(ks_max_, std::fmax(ks, ks0));
  }
};

}  // namespace plugin
}  // namespace infilljoint
