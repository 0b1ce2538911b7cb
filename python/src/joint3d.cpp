// infilljoint._core.Joint3D: a joint with two shear components in its plane
// (the block-code form; docs/block-code.md).
#include <sstream>
#include <utility>

#include "bindings.hpp"

namespace infilljoint_py {

namespace {

using Pair = std::pair<double, double>;

Joint3D make(const ij::Parameters &p, Pair tau, double sigma, double u, Pair gamma, double opening, double slide) {
  Joint3D j{model_of(p), {}};
  j.state.tau1 = tau.first;
  j.state.tau2 = tau.second;
  j.state.sigma = sigma;
  j.state.u = u;
  j.state.gamma1 = gamma.first;
  j.state.gamma2 = gamma.second;
  j.state.opening = opening;
  j.state.slide = slide;
  check(ij::check_state(j.model, j.state), "Joint3D");
  return j;
}

py::object step(Joint3D &j, double dg1, double dg2, double du, double tol, bool tangent) {
  if (!tangent) {
    check(ij::step3d(j.model, j.state, dg1, dg2, du, tol, nullptr, ij::analysis_step_evaluations), "step");
    return py::none();
  }
  ij::Matrix3 D;
  check(ij::step3d_tangent(j.model, j.state, dg1, dg2, du, tol, D, nullptr, ij::analysis_step_evaluations), "step");
  py::array_t<double> a({3, 3});
  auto r = a.mutable_unchecked<2>();
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) r(i, k) = D(i, k);
  return std::move(a);
}

void step_cns(Joint3D &j, double dg1, double dg2, double K, double tol) {
  if (K < 0.0) throw py::value_error("step_cns: stiffness must be >= 0, got " + std::to_string(K));
  check(ij::step3d_cns(j.model, j.state, dg1, dg2, K, tol, nullptr, ij::analysis_step_evaluations), "step_cns");
}

// pickle / copy: the parameters and every state field; checked on restore
py::tuple get_state(const Joint3D &j) {
  const ij::State3D &s = j.state;
  return py::make_tuple(j.model.p, s.tau1, s.tau2, s.sigma, s.u, s.gamma1, s.gamma2, s.opening, s.slide, s.flags);
}

Joint3D set_state(const py::tuple &t) {
  if (t.size() != 10) throw py::value_error("Joint3D state: needs 10 fields, got " + std::to_string(t.size()));
  Joint3D j{model_of(t[0].cast<ij::Parameters>()), {}};
  ij::State3D &s = j.state;
  s.tau1 = t[1].cast<double>(); s.tau2 = t[2].cast<double>(); s.sigma = t[3].cast<double>();
  s.u = t[4].cast<double>(); s.gamma1 = t[5].cast<double>(); s.gamma2 = t[6].cast<double>();
  s.opening = t[7].cast<double>(); s.slide = t[8].cast<double>();
  s.flags = t[9].cast<std::uint32_t>() & (ij::flag_sliding | ij::flag_open);
  check(ij::check_state(j.model, s), "Joint3D state");
  return j;
}

std::string repr(const Joint3D &j) {
  std::ostringstream os;
  os.precision(10);
  os << "Joint3D(tau=(" << j.state.tau1 << ", " << j.state.tau2 << "), sigma=" << j.state.sigma
     << ", u=" << j.state.u << ", gamma=(" << j.state.gamma1 << ", " << j.state.gamma2 << "))";
  return os.str();
}

constexpr const char *class_doc = R"doc(One 3D joint: two shear components in the joint plane.

Shear stress (tau1, tau2) and displacement (gamma1, gamma2), sigma and u as
in `Joint`. A shear increment splits along the current shear stress (the
paper's relation) and across it (tau turns at G_gamma0, its magnitude
kept); the :doc:`/block-code` page describes the use in a block code.

Parameters
----------
p : Parameters
    The relation's parameters (copied and validated).
tau : tuple of float, optional
    Shear stress (tau1, tau2) [stress], default (0, 0).
sigma : float, optional
    Normal stress [stress], default 0.
u : float, optional
    Normal displacement [length], > 0 closing, default 0.
gamma : tuple of float, optional
    Shear displacement (gamma1, gamma2) [length], default (0, 0).
opening : float, optional
    Gap of an open joint [length], default 0.
slide : float, optional
    Sliding accumulated on the friction line [length], default 0.

Raises
------
ValueError
    A state outside the domain (as for `Joint`, with the magnitude of (tau1, tau2)).

Examples
--------
A 1 mm shear at constant volume along (0.6, 0.8) at 5 MPa is the 2D step
in that direction:

>>> j = ij.Joint3D(ij.Parameters(), sigma=5.0)
>>> j.step(0.6, 0.8, 0.0)
>>> print(f"|tau| {np.hypot(*j.tau):.4f} sigma {j.sigma:.4f} tau2/tau1 {j.tau2 / j.tau1:.4f}")
|tau| 2.3803 sigma 6.6897 tau2/tau1 1.3333
)doc";

constexpr const char *step_doc = R"doc(Integrates one straight finite increment (dgamma1, dgamma2, du).

As `Joint.step`, with two shear components; the state is unchanged on
failure.

Parameters
----------
dgamma1, dgamma2 : float
    Shear displacement increments [length].
du : float
    Normal displacement increment [length], > 0 closing.
tol : float, optional
    Relative tolerance of the integration, default 1e-8.
tangent : bool, optional
    Also return the consistent tangent, default False (the paper's
    relation only: ValueError with an extension on).

Returns
-------
numpy.ndarray or None
    With tangent=True the (3, 3) derivative d(tau1, tau2, sigma) /
    d(dgamma1, dgamma2, du) [stress/length]; else None.

Raises
------
ValueError
    A non-finite increment or tolerance; tangent=True with an extension.
RuntimeError
    The integrator cannot meet tol within its substep budget.

Examples
--------
>>> j = ij.Joint3D(ij.Parameters(), sigma=5.0)
>>> D = j.step(0.6, 0.8, 0.0, tangent=True)
>>> print(D.shape, f"{D[2, 2]:.4f}")
(3, 3) 52.4780
)doc";

constexpr const char *step_cns_doc = R"doc(Shears under a constant normal stiffness.

Holds sigma = sigma_start - K (u - u_start) over the increment (K = 0:
constant normal load); the state is unchanged on failure.

Parameters
----------
dgamma1, dgamma2 : float
    Shear displacement increments [length].
stiffness : float, optional
    Normal stiffness K of the surroundings [stress/length], >= 0,
    default 0.
tol : float, optional
    Relative tolerance of the integration, default 1e-8.

Raises
------
ValueError
    stiffness < 0, a non-finite increment or tolerance.
RuntimeError
    The integrator cannot meet tol within its substep budget.

Examples
--------
>>> j = ij.Joint3D(ij.Parameters(), sigma=5.0)
>>> j.step_cns(0.6, 0.8, stiffness=0.0)
>>> print(f"sigma {j.sigma:.4f} u {j.u:.4f}")
sigma 5.0000 u -0.0284
)doc";

}  // namespace

void declare_joint3d(py::module_ &m) {
  py::class_<Joint3D>(m, "Joint3D", class_doc)
      .def(py::init(&make), py::arg("p"), py::arg("tau") = std::make_pair(0.0, 0.0), py::arg("sigma") = 0.0,
           py::arg("u") = 0.0, py::arg("gamma") = std::make_pair(0.0, 0.0), py::arg("opening") = 0.0,
           py::arg("slide") = 0.0)
      .def("step", &step, py::arg("dgamma1"), py::arg("dgamma2"), py::arg("du"), py::arg("tol") = 1e-8,
           py::arg("tangent") = false, step_doc)
      .def("step_cns", &step_cns, py::arg("dgamma1"), py::arg("dgamma2"), py::arg("stiffness") = 0.0,
           py::arg("tol") = 1e-8, step_cns_doc)
      .def_property_readonly("tau", [](const Joint3D &j) { return py::make_tuple(j.state.tau1, j.state.tau2); },
                             "Shear stress (tau1, tau2) [stress].")
      .def_property_readonly("gamma", [](const Joint3D &j) { return py::make_tuple(j.state.gamma1, j.state.gamma2); },
                             "Shear displacement (gamma1, gamma2) [length].")
      .def_property_readonly("tau1", [](const Joint3D &j) { return j.state.tau1; }, "First shear stress [stress].")
      .def_property_readonly("tau2", [](const Joint3D &j) { return j.state.tau2; }, "Second shear stress [stress].")
      .def_property_readonly("gamma1", [](const Joint3D &j) { return j.state.gamma1; },
                             "First shear displacement [length].")
      .def_property_readonly("gamma2", [](const Joint3D &j) { return j.state.gamma2; },
                             "Second shear displacement [length].")
      .def_property_readonly("sigma", [](const Joint3D &j) { return j.state.sigma; },
                             "Normal stress [stress], > 0 in compression.")
      .def_property_readonly("u", [](const Joint3D &j) { return j.state.u; },
                             "Normal displacement [length], > 0 closing.")
      .def_property_readonly("opening", [](const Joint3D &j) { return j.state.opening; },
                             "Gap of an open joint [length]; 0 while closed.")
      .def_property_readonly("slide", [](const Joint3D &j) { return j.state.slide; },
                             "Sliding accumulated on the friction line [length].")
      .def_property_readonly("sliding", [](const Joint3D &j) { return (j.state.flags & ij::flag_sliding) != 0; },
                             "True while the state is on the friction line.")
      .def_property_readonly("is_open", [](const Joint3D &j) { return (j.state.flags & ij::flag_open) != 0; },
                             "True while the joint is open (no contact, zero stresses).")
      .def_property_readonly("parameters", [](const Joint3D &j) { return j.model.p; },
                             "A copy of the joint's Parameters.")
      .def(py::pickle(&get_state, &set_state))
      .def("__repr__", &repr);
}

}  // namespace infilljoint_py
