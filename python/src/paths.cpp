// infilljoint._core.Leg and drive: a loading path as legs, each a control
// held to a total target (the C++ ij::Leg, ij::drive). The package's legs
// (infilljoint.paths: CTD, CND, CNL, CNS, Mixed) build these.
#include <sstream>
#include <vector>

#include "bindings.hpp"

namespace infilljoint_py {

namespace {

const char *kind_name(const ij::Leg &l) {
  switch (l.kind) {
    case ij::Leg::Kind::ctd_u: return "ctd_u";
    case ij::Leg::Kind::ctd_sigma: return "ctd_sigma";
    case ij::Leg::Kind::cnd: return "cnd";
    case ij::Leg::Kind::condition: break;
  }
  return "condition";
}

std::string repr(const ij::Leg &l) {
  std::ostringstream os;
  os.precision(10);
  os << "Leg(" << kind_name(l) << ", target=" << l.target << ", a=" << l.a << ", b=" << l.b << ", c=" << l.c
     << ", e=" << l.e << ")";
  return os.str();
}

py::tuple drive(const ij::Parameters &p, const std::vector<ij::Leg> &legs, const Joint &start, double tol,
                int points) {
  Joint j{model_of(p), start.state, {}};
  ij::Path path;
  ij::Status status;
  {
    py::gil_scoped_release release;
    status = ij::drive(j.model, j.state, legs, points, tol, path, &j.last);
  }
  check(status, "drive");
  auto arr = [](const std::vector<double> &v) { return Array(static_cast<py::ssize_t>(v.size()), v.data()); };
  return py::make_tuple(arr(path.gamma), arr(path.u), arr(path.tau), arr(path.sigma), j, stats_dict(j.last));
}

constexpr const char *leg_doc = R"doc(One leg of a path: a control held to a total target.

Built by the legs of the package (``ij.CTD``, ``ij.CND``, ``ij.CNL``,
``ij.CNS``, ``ij.Mixed``); ``ij.drive`` runs them. A leg with a condition
holds a dtau + b dsigma + c dgamma + e du = 0 up to a total gamma.

Examples
--------
>>> from infilljoint._core import Leg
>>> Leg.cns(gamma=1.0, stiffness=20.0)
Leg(condition, target=1, a=0, b=1, c=0, e=20)
)doc";

constexpr const char *drive_doc = R"doc(Drives the legs in sequence from the state of a joint.

The compiled driver behind ``ij.drive`` (use that: it builds the legs and
returns a PathResult).

Parameters
----------
p : Parameters
    The relation's parameters.
legs : list of Leg
    The legs, in order.
start : Joint
    The start state (its parameters are not used).
tol : float
    Relative tolerance of the integration.
points : int
    Rows per leg.

Returns
-------
gamma, u, tau, sigma : numpy.ndarray
    The path's rows [length, stress]: the start state, then `points` per leg.
final : Joint
    The joint at the end of the path.
stats : dict
    The integrator's work (substeps, rejected, events, evaluations).

Raises
------
ValueError
    An unreachable or invalid leg, a bad tolerance.
RuntimeError
    The integrator cannot meet tol within its substep budget.

Examples
--------
>>> from infilljoint import _core
>>> p = ij.Parameters()
>>> g, u, tau, sigma, final, stats = _core.drive(p, [_core.Leg.ctd_sigma(5.0)], ij.Joint(p), 1e-8, 4)
>>> print(len(g), f"{sigma[-1]:.4f} {final.sigma:.4f}")
5 5.0000 5.0000
)doc";

}  // namespace

void declare_paths(py::module_ &m) {
  py::class_<ij::Leg>(m, "Leg", leg_doc)
      .def_static("ctd_u", &ij::Leg::ctd_u, py::arg("u"),
                  "CTD to a total normal displacement u [length]: dgamma = 0.")
      .def_static("ctd_sigma", &ij::Leg::ctd_sigma, py::arg("sigma"),
                  "CTD to a normal stress sigma [stress]: dgamma = 0.")
      .def_static("cnd", &ij::Leg::cnd, py::arg("gamma"), "CND to a total shear displacement gamma [length]: du = 0.")
      .def_static("cnl", &ij::Leg::cnl, py::arg("gamma"), "CNL to a total gamma [length]: dsigma = 0.")
      .def_static("cns", &ij::Leg::cns, py::arg("gamma"), py::arg("stiffness"),
                  "CNS to a total gamma [length]: dsigma + stiffness du = 0 (stiffness [stress/length]).")
      .def_static("condition", &ij::Leg::condition, py::arg("gamma"), py::arg("a"), py::arg("b"), py::arg("c"),
                  py::arg("e"), "To a total gamma [length] holding a dtau + b dsigma + c dgamma + e du = 0.")
      .def_readonly("target", &ij::Leg::target, "The leg's total target [length, or stress for ctd_sigma].")
      .def_readonly("a", &ij::Leg::a, "Coefficient of dtau in the condition.")
      .def_readonly("b", &ij::Leg::b, "Coefficient of dsigma in the condition.")
      .def_readonly("c", &ij::Leg::c, "Coefficient of dgamma in the condition [stress/length].")
      .def_readonly("e", &ij::Leg::e, "Coefficient of du in the condition [stress/length].")
      .def_property_readonly("kind", &kind_name, "'ctd_u', 'ctd_sigma', 'cnd' or 'condition'.")
      .def("__repr__", &repr);

  m.def("drive", &drive, py::arg("p"), py::arg("legs"), py::arg("start"), py::arg("tol"), py::arg("points"),
        drive_doc);
}

}  // namespace infilljoint_py
