// The infilled-joint relation of Duriez, Darve & Donze as an Itasca 3DEC /
// UDEC joint constitutive model plugin (docs/guides/3dec.md). Written from
// the public description of Itasca's joint-model interface (jointmodel.h,
// state.h, the public example models of 3DEC 7 and 9.x); it reaches the
// relation through the C ABI (infilljoint.h), linked in statically. One
// source for both interface versions: jmodel_sdk.h.
//
// Itasca's signs at the face: normal displacement > 0 opening, normal force
// > 0 compression, force increments = -stiffness x displacement increments
// (the shear force opposes the shear displacement that built it). SI units:
// N, m, Pa, Pa/m, degrees. One object per subcontact (through clone()); the
// object holds that subcontact's state of the relation.
#pragma once

#include <cstddef>
#include <cstdint>
#include <istream>
#include <memory>
#include <optional>
#include <ostream>
#include <vector>

#include "heap.h"
#include "infilljoint.h"
#include "jmodel_sdk.h"

namespace jmodels {

class JModelInfillJoint : public JointModel {
 public:
  using Index = sdk::Index;
  using Dim = sdk::Dim;
  using Text = sdk::Text;
  using Property = sdk::Property;
  /// The properties as set (base 0: parameters in C ABI order, then the tolerance), SI.
  using Values = std::vector<double, Heap<double>>;

  // State bits (getStates(), bit 0 first); run() first turns "now" into "past".
  static constexpr std::uint32_t slip_now = 1, tension_now = 2, slip_past = 4, tension_past = 8;
  static constexpr std::uint32_t minor_version = 2;  ///< of this model (the extern getMinorVersion too)
  static constexpr std::uint32_t save_format = 2;    ///< version of the save() record (2: properties by name)

  JModelInfillJoint();
  JModelInfillJoint(const JModelInfillJoint &) = delete;
  JModelInfillJoint &operator=(const JModelInfillJoint &) = delete;
  ~JModelInfillJoint() override;

  /// The model object's own heap (heap.h): never the SDK's replaced global operators.
  static void *operator new(std::size_t size);
  /// Releases what operator new made (the host's destroy() and delete land here).
  static void operator delete(void *p) noexcept;

  Text getName() const override;
  Text getFullName() const override;
  Index getMinorVersion() const override;
  Text getProperties() const override;
  Text getStates() const override;
  Property getProperty(Index index) const override;
  void setProperty(Index index, const Property &p, Index restoreVersion = 0) override;
  void save(std::ostream &o) const override;
  void restore(std::istream &i, Index restoreVersion) override;
  JModelInfillJoint *clone() const override;
  double getMaxNormalStiffness() const override;
  double getMaxShearStiffness() const override;
  void copy(const JointModel *mod) override;
  void run(Dim dim, State *s) override;
  void initialize(Dim dim, State *s) override;

#if IJ_JMODEL_MAJOR >= 9
  double getStrengthStressRatio(const double &normal_force, const DVect3 &shear_force) const override;
  bool supportsStrengthStressRatio() const override { return true; }
#else
  double getStressStrengthRatio(const State &s) const override;
  bool supportsStressStrengthRatio() const override { return true; }
#endif
  void scaleProperties(const double &factor, const std::vector<Index> &indices) override;
  bool supportsPropertyScaling() const override { return true; }
  bool isSliding(const State &s) override;
  /// Never: the infill carries no tension and has no cohesion, so a subcontact
  /// does not bond its blocks (fragment calculations), open or closed.
  bool isBonded(const State &) override { return false; }

  double getEnergy(Index key) const override;
  bool getEnergyAccumulate(Index key) const override;
  void setEnergy(Index key, const double &value) override;
  void activateEnergy() override;
  bool getEnergyActivated() const override;

  /// Not part of Itasca's interface: how many run() calls brought a host
  /// state into the relation's domain (ij_state3d_project) so far.
  std::uint32_t projections() const { return projections_; }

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
  double u_ = 0.0, opening_ = 0.0, slide_ = 0.0;
  double sigma_peak_ = 0.0;  // largest normal stress of the last run or initialize (time step)
  std::uint32_t flags_ = 0;
  bool energy_on_ = false;
  std::uint32_t projections_ = 0;
  double energy_[4] = {0.0, 0.0, 0.0, 0.0};  // EnergyKeys - 1
  // The properties as set, only while they differ from the adopted set.
  std::optional<Values> pending_;

  const Values &values() const;  // the properties as set: pending_, else the adopted set
  Values &edit();                // pending_, made from the adopted set if empty
  void adopt();                  // values() -> adopted_ (throws if invalid)
  static std::shared_ptr<const Adopted> shared_set(const Values &v);  // the one Adopted of v (throws if invalid)
  void take_properties(const JModelInfillJoint &o);
  void take_contact(const JModelInfillJoint &o);
  double adopted(const char *name) const;      // a property of the set in use
  double bound_value(const char *name) const;  // as given if usable (finite, > 0), else in use
  double normal_bound(double sigma) const;     // getMaxNormalStiffness at sigma* = sigma
  /// run()'s energies after the step to j on area A (m^2): the slip work of
  /// the shear force from Fs_start to Fs1 (N) along ds (m) added, the strain
  /// energies (J) set.
  void track_energy(const ij_state3d &j, double A, const DVect3 &Fs_start, const DVect3 &Fs1, const DVect3 &ds);
};

}  // namespace jmodels
