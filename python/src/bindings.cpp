// pybind11 bindings of the core: the compiled module infilljoint._core.
// The Python package (infilljoint/__init__.py) adds the legs, the path
// result, calibration and the command line on top. One file per concept
// (bindings.hpp lists them); this one holds the shared checks and the module.
#include "bindings.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace infilljoint_py {

void check(ij::Status s, const char *what) {
  if (s == ij::Status::ok) return;
  std::string msg = std::string(what) + ": " + ij::status_message(s);
  if (!ij::failed(s)) {
    if (PyErr_WarnEx(PyExc_RuntimeWarning, msg.c_str(), 1) != 0) throw py::error_already_set();
    return;
  }
  if (s == ij::Status::too_many_substeps || s == ij::Status::root_not_found) throw std::runtime_error(msg);
  throw py::value_error(msg);
}

ij::Model model_of(const ij::Parameters &p) {
  ij::Model m;
  const char *field = nullptr, *rule = nullptr;
  if (m.set(p, &field, &rule) != ij::Status::ok) {
    std::ostringstream os;
    os << "invalid parameter " << field << " = " << p.*(ij::find_parameter(field)->member) << ": " << rule;
    throw py::value_error(os.str());
  }
  return m;
}

double finite(double v, const char *name) {
  if (!std::isfinite(v)) throw py::value_error(std::string(name) + " must be finite, got " + std::to_string(v));
  return v;
}

double number_of(py::handle v, const std::string &name) {
  if (py::isinstance<py::bool_>(v) || !(py::isinstance<py::float_>(v) || py::isinstance<py::int_>(v)))
    throw py::type_error("Parameters: " + name + " must be a number, got " +
                         std::string(py::str(py::type::of(v).attr("__name__"))) + " " + std::string(py::repr(v)));
  return v.cast<double>();
}

py::array_t<double> matrix(const ij::Matrix2 &M) {
  py::array_t<double> a({2, 2});
  auto r = a.mutable_unchecked<2>();
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) r(i, j) = M(i, j);
  return a;
}

Array checked_array(py::handle h, const char *name, py::ssize_t n, bool writeable) {
  if (!py::isinstance<Array>(h)) throw py::type_error(std::string(name) + " must be a C-contiguous float64 numpy array");
  Array a = py::reinterpret_borrow<Array>(h);
  if (a.ndim() != 1 || (n >= 0 && a.shape(0) != n))
    throw py::value_error(std::string(name) + " must be one-dimensional with the length of tau");
  if (writeable && !a.writeable()) throw py::value_error(std::string(name) + " must be writeable");
  return a;
}

py::dict stats_dict(const ij::StepStats &st) {
  py::dict d;
  d["substeps"] = st.substeps;
  d["rejected"] = st.rejected;
  d["events"] = st.events;
  d["evaluations"] = st.evaluations;
  return d;
}

}  // namespace infilljoint_py

PYBIND11_MODULE(_core, m) {
  namespace ipy = infilljoint_py;
  m.doc() = "Compiled core of infilljoint (C++17, Eigen). Use the infilljoint package.";
  m.attr("version") = INFILLJOINT_VERSION;
  // in this order: a signature names the Python type of an argument only once its class is declared
  ipy::declare_parameters(m);
  ipy::declare_relation(m);
  ipy::declare_joint(m);
  ipy::declare_joint3d(m);
  ipy::declare_paths(m);
  ipy::declare_batch(m);
  ipy::declare_parameter_table(m);
}
