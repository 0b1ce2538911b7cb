// infilljoint._core.Parameters: the relation's parameter set, one property
// per field of the core's parameter table (parameters.hpp).
#include <cmath>
#include <sstream>

#include "bindings.hpp"

namespace infilljoint_py {

namespace {

ij::Parameters from_kwargs(const py::kwargs &kw) {
  ij::Parameters p;
  for (auto item : kw) {
    const std::string name = item.first.cast<std::string>();
    const ij::ParameterField *f = ij::find_parameter(name.c_str());
    if (!f) throw py::type_error("Parameters() got an unknown field '" + name + "'");
    p.*(f->member) = number_of(item.second, name);
  }
  model_of(p);  // validates
  return p;
}

py::dict to_dict(const ij::Parameters &p) {
  py::dict d;
  for (const auto &f : ij::parameter_fields) d[f.name] = p.*(f.member);
  return d;
}

ij::Parameters from_dict(const py::dict &d) {
  ij::Parameters p;
  if (d.size() != ij::parameter_count) throw py::value_error("Parameters state: needs every field once");
  for (const auto &f : ij::parameter_fields) {
    if (!d.contains(f.name)) throw py::value_error(std::string("Parameters state: missing ") + f.name);
    p.*(f.member) = number_of(d[f.name], f.name);
  }
  model_of(p);  // validates
  return p;
}

ij::Parameters scaled(const ij::Parameters &p, double stress_factor, double length_factor) {
  if (!(std::isfinite(stress_factor) && stress_factor > 0.0) || !(std::isfinite(length_factor) && length_factor > 0.0))
    throw py::value_error("scaled: stress_factor and length_factor must be finite and > 0, got " +
                          std::to_string(stress_factor) + ", " + std::to_string(length_factor));
  const ij::Parameters q = p.scaled(stress_factor, length_factor);
  model_of(q);  // validates
  return q;
}

std::string repr(const ij::Parameters &p) {
  std::ostringstream os;
  os.precision(10);
  os << "Parameters(";
  for (std::size_t i = 0; i < ij::parameter_count; ++i)
    os << (i ? ", " : "") << ij::parameter_fields[i].name << "=" << p.*(ij::parameter_fields[i].member);
  os << ")";
  return os.str();
}

constexpr const char *class_doc = R"doc(The relation's parameters: Table 2 of the paper and its fixed constants.

Defaults are Table 2 in MPa and mm (moduli in MPa/mm, angles in degrees);
the extensions beyond the paper are off at their defaults. Every field is
a property (``Parameters.names`` lists them; the manual's :doc:`/theory`
page gives their meaning). Setting a field validates the whole set and
leaves it unchanged on failure.

Parameters
----------
**fields : float
    Field values overriding the defaults, by name (``phi_deg=30.0``), in
    the units of the defaults.

Raises
------
TypeError
    An unknown field name, or a value that is not a real number.
ValueError
    A value outside its field's range, naming the field and the rule.

Examples
--------
>>> p = ij.Parameters(phi_deg=30.0)
>>> print(f"{p.phi_deg:.1f} {p.N_u0:.1f} {p.tan_phi:.4f}")
30.0 20.0 0.5774
>>> ij.Parameters(phi_deg=-1.0)
Traceback (most recent call last):
    ...
ValueError: invalid parameter phi_deg = -1: must lie in (0, 90) deg
)doc";

}  // namespace

void declare_parameters(py::module_ &m) {
  py::class_<ij::Parameters> P(m, "Parameters", class_doc);
  P.def(py::init(&from_kwargs));
  for (const auto &f : ij::parameter_fields) {
    const auto member = f.member;
    const std::string doc = std::string(f.meaning) + " [" + f.unit() + "]";
    P.def_property(
        f.name, [member](const ij::Parameters &p) { return p.*member; },
        [member, name = std::string(f.name)](ij::Parameters &p, py::handle v) {
          ij::Parameters q = p;
          q.*member = number_of(v, name);  // a real number: True is refused as in the constructor
          model_of(q);
          p = q;
        },
        doc.c_str());
  }
  P.def("scaled", &scaled, py::arg("stress_factor"), py::arg("length_factor"), R"doc(The same relation in other units.

Parameters
----------
stress_factor : float
    New stress unit per old one (1e6 from MPa to Pa), > 0.
length_factor : float
    New length unit per old one (1e-3 from mm to m), > 0.

Returns
-------
Parameters
    Stresses multiplied by stress_factor, lengths by length_factor
    (moduli by their ratio); angles and ratios unchanged.

Raises
------
ValueError
    A factor that is not finite and > 0.

Examples
--------
>>> q = ij.Parameters().scaled(1e3, 1.0)  # kPa and mm
>>> print(f"{q.N_u0:.1f} {q.sigma_ref:.1f} {q.phi_deg:.1f}")
20000.0 1000.0 29.0
)doc");
  P.def("si", [](const ij::Parameters &p) { return p.scaled(ij::si_stress_factor, ij::si_length_factor); }, R"doc(The same relation in Pa and m, from parameters in MPa and mm.

Returns
-------
Parameters
    ``self.scaled(1e6, 1e-3)``: moduli in Pa/m, stresses in Pa.

Examples
--------
>>> print(f"{ij.Parameters().si().N_u0:.4g}")
2e+10
)doc");
  P.def_property_readonly("tan_phi", &ij::Parameters::tan_phi, "tan(phi_deg) [-]: the paper's friction line slope.");
  P.def_property_readonly("tan_phi_c", &ij::Parameters::tan_phi_c, "tan(phi_c_deg) [-]: the characteristic line.");
  P.def_property_readonly_static(
      "names",
      [](py::object) {
        py::list l;
        for (const auto &f : ij::parameter_fields) l.append(f.name);
        return l;
      },
      "The field names in table order (list of str).");
  P.def("to_dict", &to_dict, R"doc(Every field by name.

Returns
-------
dict of str to float
    Field name -> value, in ``Parameters.names`` order; ``Parameters(**d)``
    rebuilds the set.

Examples
--------
>>> d = ij.Parameters().to_dict()
>>> print(list(d)[:3], d["phi_deg"])
['N_gamma0', 'N_gamma_dil', 'G_gamma0'] 29.0
)doc");
  P.def("__repr__", &repr);
  P.def(py::pickle(&to_dict, &from_dict));
}

}  // namespace infilljoint_py
