// _core.parameter_table() and the constants of parameters.hpp that the
// Python package reads: the table of the parameters lives in the core, and
// the calibration's bounds, the start values and the docs read it from here.
#include <pybind11/pybind11.h>

#include <cstddef>

#include "infilljoint/parameters.hpp"

#include "bindings.hpp"

namespace infilljoint_py {

void declare_parameter_table(py::module_ &m) {
  m.def(
      "parameter_table",
      [] {
        py::list rows;
        for (std::size_t i = 0; i < ij::parameter_count; ++i) {
          const ij::ParameterField &f = ij::parameter_fields[i];
          const bool span = f.fit_span > 0.0;
          py::dict r;
          r["name"] = f.name;
          r["unit"] = f.unit();
          r["si_unit"] = f.si_unit();
          r["meaning"] = f.meaning;
          r["default"] = f.default_value();
          r["lower"] = f.valid.lower;
          r["upper"] = f.valid.upper;
          r["lower_open"] = f.valid.lower_open;
          r["upper_open"] = f.valid.upper_open;
          r["si_factor"] = f.si_factor();
          r["plugin_index"] = i + 1;
          r["fit_lower"] = span ? py::object(py::none()) : py::object(py::float_(f.fit.lower));
          r["fit_upper"] = span ? py::object(py::none()) : py::object(py::float_(f.fit.upper));
          r["fit_span"] = span ? py::object(py::float_(f.fit_span)) : py::object(py::none());
          rows.append(r);
        }
        return rows;
      },
      R"doc(The table of the parameters, one dict per field in the order of Parameters.names.

Returns
-------
list of dict
    Per field: ``name``; ``unit`` in any consistent system (``"stress/length"``,
    ``"stress"``, ``"length"``, ``"deg"``, ``"-"``) and ``si_unit`` (``"Pa/m"``, ...);
    ``meaning``; ``default`` (Table 2, MPa and mm); ``lower``, ``upper``,
    ``lower_open``, ``upper_open``: the range Parameters accepts for the field
    alone (coupled rules such as phi_c_deg < phi_deg come on top); ``si_factor``:
    the factor from MPa and mm to Pa and m; ``plugin_index``: the 3DEC property's
    index (base 1); ``fit_lower``, ``fit_upper``: the default search box of a
    calibration, or None with ``fit_span``: the box start / span .. start x span.

Examples
--------
>>> row = ij._core.parameter_table()[0]
>>> row["name"], row["unit"], row["si_factor"], row["plugin_index"]
('N_gamma0', 'stress/length', 1000000000.0, 1)
)doc");
  m.attr("phi_sigma_cap") = ij::phi_sigma_cap;      // phi's log law holds up to phi_sigma_cap sigma_ref
  m.attr("phi_cap_decades") = ij::phi_cap_decades;  // log10(1 + phi_sigma_cap): decades of that law
}

}  // namespace infilljoint_py
