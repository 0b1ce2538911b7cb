// The infilled-joint relation of Duriez, Darve & Donze as an Itasca 3DEC /
// UDEC joint constitutive model plugin (docs/block-code.md, "3DEC plugin").
// Written from the public description of Itasca's joint-model interface
// (jointmodel.h, state.h); it reaches the relation through the C ABI
// (infilljoint.h), linked in statically.
//
// Itasca's signs at the face: normal displacement > 0 opening, normal force
// > 0 compression, force increments = -stiffness x displacement increments
// (the shear force opposes the shear displacement that built it). SI units:
// N, m, Pa, Pa/m, degrees. One object per subcontact (through clone()); the
// object holds that subcontact's state of the relation.
#pragma once

#include <istream>
#include <memory>
#include <ostream>
#include <vector>

#include "infilljoint.h"
#include "jointmodel.h"
#include "state.h"

namespace jmodels {

class JModelInfillJoint : public JointModel {
 public:
  // State bits (getStates(), bit 0 first); run() first turns "now" into "past".
  static const UInt slip_now = 1, tension_now = 2, slip_past = 4, tension_past = 8;
  static const UInt minor_version = 1;        // of this model (the extern getMinorVersion too)
  static const UInt save_format = 1;          // version of the save() record

  JModelInfillJoint();
  JModelInfillJoint(const JModelInfillJoint &) = delete;
  JModelInfillJoint &operator=(const JModelInfillJoint &) = delete;
  ~JModelInfillJoint() override;

  String getName() const override;
  String getFullName() const override;
  UInt getMinorVersion() const override;
  String getProperties() const override;
  String getStates() const override;
  Variant getProperty(UInt index) const override;
  void setProperty(UInt index, const Variant &p, UInt restoreVersion = 0) override;
  void save(std::ostream &o) const override;
  void restore(std::istream &i, UInt restoreVersion) override;
  JModelInfillJoint *clone() const override;
  Double getMaxNormalStiffness() const override;
  Double getMaxShearStiffness() const override;
  void copy(const JointModel *mod) override;
  void run(UByte dim, State *s) override;
  void initialize(UByte dim, State *s) override;

  Double getStressStrengthRatio(const State &s) const override;
  void scaleProperties(const Double &factor, const std::vector<UInt> &indices) override;
  bool supportsStressStrengthRatio() const override { return true; }
  bool supportsPropertyScaling() const override { return true; }
  bool isSliding(const State &s) override;

  double getEnergy(UInt key) const override;
  bool getEnergyAccumulate(UInt key) const override;
  void setEnergy(UInt key, const double &value) override;
  void activateEnergy() override;
  bool getEnergyActivated() const override;

  // Not part of Itasca's interface: how many run() calls brought a host
  // state into the relation's domain (ij_state3d_project) so far.
  UInt projections() const { return projections_; }

 private:
  // The last property set that passed validation and its model of the C
  // ABI: what run() uses. Immutable, so clone() and copy() share it: one set
  // in memory and in cache for all sub-contacts, not one per sub-contact
  // (3DEC holds one object per sub-contact, far more than the caches);
  // objects that adopt equal sets on their own share one too (shared_set).
  struct Adopted;
  std::shared_ptr<const Adopted> adopted_;
  // The sub-contact's state of the relation (the forces are the host's):
  // what run() reads and writes, next to adopted_.
  Double u_ = 0.0, opening_ = 0.0, slide_ = 0.0;
  Double sigma_peak_ = 0.0;  // largest normal stress of the last run or initialize (time step)
  UInt flags_ = 0;
  bool energy_on_ = false;
  UInt projections_ = 0;
  Double energy_[4] = {0.0, 0.0, 0.0, 0.0};  // EnergyKeys - 1
  // The properties as set, base 0 (parameters in C ABI order, then the
  // tolerance), only while they differ from the adopted set.
  std::unique_ptr<std::vector<Double>> pending_;

  const std::vector<Double> &values() const;      // the properties as set: pending_, else the adopted set
  std::vector<Double> &edit();                    // pending_, made from the adopted set if null
  void adopt();                                   // values() -> adopted_ (throws if invalid)
  static std::shared_ptr<const Adopted> shared_set(const std::vector<Double> &v);  // the one Adopted of v (throws if invalid)
  void take_properties(const JModelInfillJoint &o);
  void take_contact(const JModelInfillJoint &o);
  Double adopted(const char *name) const;     // a property of the set in use
  Double bound_value(const char *name) const;  // as given if usable (finite, > 0), else in use
};

}  // namespace jmodels
