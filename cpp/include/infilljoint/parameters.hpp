// Parameters of the relation: Table 2 of Duriez, Darve & Donze plus the
// paper's fixed constants, validation, access by name and unit scaling.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string_view>

#include "status.hpp"

namespace infilljoint {

constexpr double pi = 3.14159265358979323846;
// The log law of phi(sigma) holds up to sigma = phi_sigma_cap sigma_ref
// (phi constant above; 100 MPa for sigma_ref = 1 MPa): phi_cap_decades =
// log10(1 + phi_sigma_cap) decades (std::log10 is not constexpr; test_core
// checks the digits).
constexpr double phi_sigma_cap = 100.0;
constexpr double phi_cap_decades = 2.0043213737826426;

// Defaults are Table 2 in MPa and mm (moduli in MPa/mm). Any consistent unit
// system works: see scaled().
struct Parameters {
  double N_gamma0 = 2.4;       // contractant slope of sigma(gamma) on CND (MPa/mm)
  double N_gamma_dil = 3.4;    // dilatant slope of sigma(gamma) on CND (MPa/mm)
  double G_gamma0 = 3.8;       // initial shear stiffness on CND (MPa/mm)
  double G_gammaf = 1.2;       // shear stiffness at tau/sigma -> tan(phi) (MPa/mm)
  double N_u0 = 20.0;          // normal stiffness at sigma_ref, tau = 0 (MPa/mm)
  double N_uf = 8.0;           // normal stiffness at sigma_ref on the friction line (MPa/mm)
  double sigma_ref = 1.0;      // reference stress of N_u (the paper's sigma_0) (MPa)
  double G_u_max_plus = 3.7;   // dtau/du on loading CTD on the friction line (MPa/mm)
  double G_u_max_minus = 17.5; // dtau/du on unloading CTD on the friction line (MPa/mm)
  double phi_deg = 29.0;       // macroscopic friction angle (deg)
  double phi_c_deg = 12.0;     // contractant-dilatant transition angle (deg)
  // The paper's fixed constants, kept as parameters with its values.
  double dilatancy_unload_ratio = 3.5;  // N_gamma^- = ratio * N_gamma_dil for x >= tan(phi_c)
  double normal_unload_ratio = 2.7;     // N_u^- = ratio * N_u^+
  double stiffness_decay_base = 20.0;   // the 20 of eq. 24
  double normal_exponent = 1.0 / 3.0;   // N_u ~ (sigma/sigma_ref)^exponent
  // Extensions beyond the paper (docs/theory.md, "Extensions"); the defaults
  // switch them off and give the paper's relation bit for bit.
  double dphi_deg = 0.0;            // fall of phi per decade of 1 + sigma/sigma_ref (deg)
  double G_gamma0_exponent = 0.0;   // G_gamma0 ~ (sigma/sigma_ref)^exponent
  double G_gammaf_exponent = 0.0;   // G_gammaf ~ (sigma/sigma_ref)^exponent
  double line_dilatancy = 0.0;      // d0: dilatancy rate -du/dgamma on the line at zero sliding
  double dilatancy_slide = 1.0;     // sliding on the line over which d decays by e (mm)
  double stress_dilatancy = 1.0;    // beta of tan(phi_mob) = tan(phi_cs) + beta d (Taylor: 1)
  double dilatancy_below_line = 0.0;  // b: plastic dilatancy b (x - tan phi(sigma))/beta below the line
  double reversal_contraction = 0.0;  // c_r: step back below phi_c, N_gamma^- = -N_gamma0 + c_r (N_gamma0 + r N_gamma_dil)
  double reversal_stiffness_ratio = 1.0;  // rho: a step back unloads tau at G_gamma0 [rho + (1 - rho) f(x)]

  // True when any extension is on (the model then takes the extended formulas).
  bool extended() const noexcept {
    return dphi_deg != 0.0 || G_gamma0_exponent != 0.0 || G_gammaf_exponent != 0.0 || line_dilatancy != 0.0 ||
           dilatancy_below_line != 0.0 || reversal_contraction != 0.0 || reversal_stiffness_ratio != 1.0;
  }

  double tan_phi() const noexcept { return std::tan(phi_deg * pi / 180.0); }
  double tan_phi_c() const noexcept { return std::tan(phi_c_deg * pi / 180.0); }

  // Same relation in another unit system: stresses x stress_factor, lengths x
  // length_factor (e.g. scaled(si_stress_factor, si_length_factor) turns MPa,
  // mm into Pa, m). Each field scales by its unit (parameter_fields).
  Parameters scaled(double stress_factor, double length_factor) const noexcept;
};

// The unit of a parameter as a power of the stress and length units: what
// scaled() multiplies it by, its SI factor and the names of its unit.
enum class Dimension : unsigned char { none, angle, stress, length, stiffness };

// The defaults (Table 2) are in MPa and mm: these factors take them to Pa and m.
constexpr double si_stress_factor = 1e6;
constexpr double si_length_factor = 1e-3;

// The factor of a quantity of dimension d when stresses scale by
// stress_factor and lengths by length_factor.
constexpr double unit_factor(Dimension d, double stress_factor, double length_factor) noexcept {
  switch (d) {
    case Dimension::stress: return stress_factor;
    case Dimension::length: return length_factor;
    case Dimension::stiffness: return stress_factor / length_factor;
    default: return 1.0;
  }
}
// The unit in any consistent system ("stress/length"), and in SI ("Pa/m").
constexpr const char *unit_name(Dimension d) noexcept {
  switch (d) {
    case Dimension::angle: return "deg";
    case Dimension::stress: return "stress";
    case Dimension::length: return "length";
    case Dimension::stiffness: return "stress/length";
    default: return "-";
  }
}
constexpr const char *si_unit_name(Dimension d) noexcept {
  switch (d) {
    case Dimension::angle: return "degrees";
    case Dimension::stress: return "Pa";
    case Dimension::length: return "m";
    case Dimension::stiffness: return "Pa/m";
    default: return "-";
  }
}

// An interval of values, each end open or closed (an infinite end is open).
struct Range {
  double lower, upper;          ///< the ends (upper: unbounded for none)
  bool lower_open, upper_open;  ///< an open end is not in the range
  /// Whether v lies in the range (NaN never does).
  constexpr bool contains(double v) const noexcept {
    return (lower_open ? v > lower : v >= lower) && (upper_open ? v < upper : v <= upper);
  }
};
constexpr double unbounded = std::numeric_limits<double>::infinity();
constexpr Range above(double a) noexcept { return {a, unbounded, true, true}; }      // (a, inf)
constexpr Range at_least(double a) noexcept { return {a, unbounded, false, true}; }  // [a, inf)
constexpr Range closed(double a, double b) noexcept { return {a, b, false, false}; } // [a, b]
constexpr Range open(double a, double b) noexcept { return {a, b, true, true}; }     // (a, b)
constexpr Range closed_open(double a, double b) noexcept { return {a, b, false, true}; }  // [a, b)
constexpr Range open_closed(double a, double b) noexcept { return {a, b, true, false}; }  // (a, b]

// The table of the parameters, one row each, in the order of the C ABI's
// indices (ij_parameter_name) and of the 3DEC plugin's properties (row i is
// property i + 1): the names of the C ABI and of Python, the unit, the
// range validate() accepts (the coupled rules are in validate()), and the
// default search box of a calibration (python/infilljoint/calibration.py).
// The defaults are Parameters{}'s (Table 2, MPa and mm).
struct ParameterField {
  const char *name;
  double Parameters::*member;
  Dimension dim;
  const char *meaning;
  Range valid;      ///< the values validate() accepts for this field alone
  Range fit;        ///< calibration: the search box (used when fit_span == 0)
  double fit_span;  ///< calibration: > 0 for a scale: the box is start / span .. start x span

  /// The unit in any consistent system ("stress/length", "stress", "length", "deg", "-").
  constexpr const char *unit() const noexcept { return unit_name(dim); }
  /// The unit in SI ("Pa/m", "Pa", "m", "degrees", "-").
  constexpr const char *si_unit() const noexcept { return si_unit_name(dim); }
  /// The factor from the default units (MPa, mm) to SI (Pa, m).
  constexpr double si_factor() const noexcept { return unit_factor(dim, si_stress_factor, si_length_factor); }
  /// Table 2's value (MPa, mm): Parameters{}'s.
  double default_value() const noexcept { return Parameters{}.*member; }
};

// The calibration's boxes: moduli within a factor 30 of their start (they
// span decades between materials), sigma_ref within a factor 100 (it only
// scales the other moduli); the angles and ratios within a physical box
// inside the valid range, away from the ends where the relation degenerates.
constexpr double fit_span_modulus = 30.0;
constexpr double fit_span_stress = 100.0;
constexpr Range no_box{0.0, 0.0, false, false};  // the row has a fit_span instead

inline constexpr ParameterField parameter_fields[] = {
    {"N_gamma0", &Parameters::N_gamma0, Dimension::stiffness, "contractant slope of sigma(gamma) on CND",
     above(0.0), no_box, fit_span_modulus},
    {"N_gamma_dil", &Parameters::N_gamma_dil, Dimension::stiffness, "dilatant slope of sigma(gamma) on CND",
     above(0.0), no_box, fit_span_modulus},
    {"G_gamma0", &Parameters::G_gamma0, Dimension::stiffness, "initial shear stiffness",
     above(0.0), no_box, fit_span_modulus},
    {"G_gammaf", &Parameters::G_gammaf, Dimension::stiffness, "shear stiffness near the friction line",
     above(0.0), no_box, fit_span_modulus},
    // the scale of every stiffness: within 1e+-100 of the units in use
    {"N_u0", &Parameters::N_u0, Dimension::stiffness, "normal stiffness at sigma_ref, tau = 0",
     closed(1e-100, 1e100), no_box, fit_span_modulus},
    {"N_uf", &Parameters::N_uf, Dimension::stiffness, "normal stiffness at sigma_ref on the friction line",
     above(0.0), no_box, fit_span_modulus},
    // the scale of every stress: within 1e+-100 of the units in use
    {"sigma_ref", &Parameters::sigma_ref, Dimension::stress, "reference stress of the normal stiffness",
     closed(1e-100, 1e100), no_box, fit_span_stress},
    {"G_u_max_plus", &Parameters::G_u_max_plus, Dimension::stiffness, "dtau/du, loading CTD, on the line",
     above(0.0), no_box, fit_span_modulus},
    {"G_u_max_minus", &Parameters::G_u_max_minus, Dimension::stiffness, "dtau/du, unloading CTD, on the line",
     above(0.0), no_box, fit_span_modulus},
    {"phi_deg", &Parameters::phi_deg, Dimension::angle, "macroscopic friction angle",
     open(0.0, 90.0), closed(5.0, 60.0), 0.0},
    {"phi_c_deg", &Parameters::phi_c_deg, Dimension::angle, "contractant-dilatant transition angle",
     at_least(0.0), closed(0.0, 45.0), 0.0},
    {"dilatancy_unload_ratio", &Parameters::dilatancy_unload_ratio, Dimension::none, "N_gamma^- / N_gamma_dil (3.5)",
     open_closed(0.0, 1e3), closed(1.0, 30.0), 0.0},
    {"normal_unload_ratio", &Parameters::normal_unload_ratio, Dimension::none, "N_u^- / N_u^+ (2.7)",
     open_closed(0.0, 1e3), closed(1.0, 30.0), 0.0},
    {"stiffness_decay_base", &Parameters::stiffness_decay_base, Dimension::none, "base of the power in eq. 24 (20)",
     open_closed(1.0, 1e6), closed(1.05, 1e4), 0.0},
    {"normal_exponent", &Parameters::normal_exponent, Dimension::none, "exponent of sigma/sigma_ref in N_u (1/3)",
     open(0.0, 1.0), closed(0.01, 0.95), 0.0},
    {"dphi_deg", &Parameters::dphi_deg, Dimension::angle,
     "extension: fall of phi per decade of 1 + sigma/sigma_ref (0: off)", at_least(0.0), closed(0.0, 10.0), 0.0},
    {"G_gamma0_exponent", &Parameters::G_gamma0_exponent, Dimension::none,
     "extension: G_gamma0 ~ (sigma/sigma_ref)^exponent (0: off)", closed_open(0.0, 1.0), closed(0.0, 0.95), 0.0},
    {"G_gammaf_exponent", &Parameters::G_gammaf_exponent, Dimension::none,
     "extension: G_gammaf ~ (sigma/sigma_ref)^exponent (0: off)", closed_open(0.0, 1.0), closed(0.0, 0.95), 0.0},
    {"line_dilatancy", &Parameters::line_dilatancy, Dimension::none,
     "extension: dilatancy rate -du/dgamma on the line at zero sliding (0: off)", closed(0.0, 2.0), closed(0.0, 1.5),
     0.0},
    {"dilatancy_slide", &Parameters::dilatancy_slide, Dimension::length,
     "extension: sliding on the line over which the dilatancy decays by e", above(0.0), no_box, fit_span_modulus},
    // fitted > 0: the dilatancy below the line divides by it
    {"stress_dilatancy", &Parameters::stress_dilatancy, Dimension::none,
     "extension: beta of tan(phi_mob) = tan(phi(sigma)) + beta d", closed(0.0, 10.0), closed(0.05, 3.0), 0.0},
    {"dilatancy_below_line", &Parameters::dilatancy_below_line, Dimension::none,
     "extension: plastic dilatancy b (x - tan(phi(sigma)))/beta in forward shear below the line (0: off)",
     closed(0.0, 1.0), closed(0.0, 1.0), 0.0},
    {"reversal_contraction", &Parameters::reversal_contraction, Dimension::none,
     "extension: a step back below phi_c contracts, N_gamma^- from -N_gamma0 (0: off) to ratio * N_gamma_dil (1)",
     closed(0.0, 1.0), closed(0.0, 1.0), 0.0},
    {"reversal_stiffness_ratio", &Parameters::reversal_stiffness_ratio, Dimension::none,
     "extension: a step back unloads tau at G_gamma0 [ratio + (1 - ratio) f(x)] (1: off)", open_closed(0.0, 10.0),
     closed(0.05, 2.0), 0.0},
};
inline constexpr std::size_t parameter_count = sizeof(parameter_fields) / sizeof(parameter_fields[0]);

inline Parameters Parameters::scaled(double stress_factor, double length_factor) const noexcept {
  Parameters q = *this;
  for (const auto &f : parameter_fields) {
    if (f.dim == Dimension::none || f.dim == Dimension::angle) continue;
    q.*(f.member) *= unit_factor(f.dim, stress_factor, length_factor);
  }
  return q;
}

inline const ParameterField *find_parameter(const char *name) noexcept {
  if (name == nullptr) return nullptr;
  for (const auto &f : parameter_fields)
    if (std::strcmp(f.name, name) == 0) return &f;
  return nullptr;
}

// "must lie in (0, 90) deg", "must be > 0": the rule of a row's valid range.
namespace detail {
struct RangeRules {
  char text[parameter_count][64];
  RangeRules() noexcept {
    for (std::size_t i = 0; i < parameter_count; ++i) {
      const ParameterField &f = parameter_fields[i];
      const Range &r = f.valid;
      const char *unit = f.dim == Dimension::angle ? " deg" : "";
      if (r.upper == unbounded)
        std::snprintf(text[i], sizeof text[i], "must be %s %g%s", r.lower_open ? ">" : ">=", r.lower, unit);
      else
        std::snprintf(text[i], sizeof text[i], "must lie in %c%g, %g%c%s", r.lower_open ? '(' : '[', r.lower,
                      r.upper, r.upper_open ? ')' : ']', unit);
    }
  }
};
inline const char *range_rule(std::size_t i) noexcept {
  static const RangeRules rules;  // once, thread-safe
  return rules.text[i];
}
}  // namespace detail

// Checks every field; on failure returns invalid_parameter and names the
// first offending field and the rule it breaks.
inline Status validate(const Parameters &p, const char **bad_field = nullptr,
                       const char **rule = nullptr) noexcept {
  auto fail = [&](const char *field, const char *why) {
    if (bad_field) *bad_field = field;
    if (rule) *rule = why;
    return Status::invalid_parameter;
  };
  for (const auto &f : parameter_fields)
    if (!std::isfinite(p.*(f.member))) return fail(f.name, "must be finite");
  for (std::size_t i = 0; i < parameter_count; ++i)
    if (!parameter_fields[i].valid.contains(p.*(parameter_fields[i].member)))
      return fail(parameter_fields[i].name, detail::range_rule(i));
  // The coupled rules, which keep every derived quantity finite (the moduli
  // times the ratios, sigma_ref^-n, the error scales, the stiffness bounds a
  // host asks for), in units-free form where the relation is:
  //   - every other modulus within 1e+-9 of N_u0 (a ratio, unit-free);
  //   - dilatancy_slide within 1e+-12 of the length scale sigma_ref / N_u0;
  //   - phi_c < phi(sigma) up to the cap of phi's log law.
  for (const auto &f : parameter_fields) {
    if (f.dim != Dimension::stiffness || f.member == &Parameters::N_u0) continue;
    const double r = p.*(f.member) / p.N_u0;
    if (!(r >= 1e-9 && r <= 1e9)) return fail(f.name, "must lie within 1e-9 to 1e9 times N_u0");
  }
  if (!(p.phi_c_deg < p.phi_deg)) return fail("phi_c_deg", "must be < phi_deg");
  // phi(sigma) stays above phi_c up to the cap of the log law (phi_sigma_cap).
  if (!(p.phi_deg - p.dphi_deg * phi_cap_decades > p.phi_c_deg))
    return fail("dphi_deg", "makes phi fall below phi_c before sigma = 100 sigma_ref");
  {
    const double r = p.dilatancy_slide * p.N_u0 / p.sigma_ref;  // over the length scale sigma_ref / N_u0
    if (!(r >= 1e-12 && r <= 1e12)) return fail("dilatancy_slide", "must lie within 1e-12 to 1e12 times sigma_ref / N_u0");
  }
  if (p.dilatancy_below_line > 0.0 && !(p.stress_dilatancy > 0.0))
    return fail("stress_dilatancy", "must be > 0 when dilatancy_below_line > 0 (the rate divides by it)");
  return Status::ok;
}

}  // namespace infilljoint
