// infilljoint._core.Joint: one joint (parameters and state) and its
// integrated finite increment, with the consistent tangent on request.
#include <sstream>

#include "bindings.hpp"

namespace infilljoint_py {

namespace {

Joint make(const ij::Parameters &p, double tau, double sigma, double u, double gamma, double opening, double slide) {
  Joint j{model_of(p), {}, {}};
  j.state.tau = tau;
  j.state.sigma = sigma;
  j.state.u = u;
  j.state.gamma = gamma;
  j.state.opening = opening;
  j.state.slide = slide;
  check(ij::check_state(j.model, j.state), "Joint");
  return j;
}

py::object step(Joint &j, double dgamma, double du, double tol, bool tangent) {
  ij::StepStats st;
  if (!tangent) {
    check(ij::step(j.model, j.state, dgamma, du, tol, &st, ij::analysis_step_evaluations), "step");
    j.last = st;
    return py::none();
  }
  ij::Matrix2 D;
  check(ij::step_tangent(j.model, j.state, dgamma, du, tol, D, &st, ij::analysis_step_evaluations), "step");
  j.last = st;
  return matrix(D);
}

// pickle, copy.copy and copy.deepcopy: the parameters and every state field
// (flags too); the state is checked again on restore
py::tuple get_state(const Joint &j) {
  const ij::State &s = j.state;
  return py::make_tuple(j.model.p, s.tau, s.sigma, s.u, s.gamma, s.opening, s.slide, s.flags);
}

Joint set_state(const py::tuple &t) {
  if (t.size() != 8) throw py::value_error("Joint state: needs 8 fields, got " + std::to_string(t.size()));
  Joint j{model_of(t[0].cast<ij::Parameters>()), {}, {}};
  ij::State &s = j.state;
  s.tau = t[1].cast<double>(); s.sigma = t[2].cast<double>(); s.u = t[3].cast<double>();
  s.gamma = t[4].cast<double>(); s.opening = t[5].cast<double>(); s.slide = t[6].cast<double>();
  s.flags = t[7].cast<std::uint32_t>() & (ij::flag_sliding | ij::flag_open);
  check(ij::check_state(j.model, s), "Joint state");
  return j;
}

std::string repr(const Joint &j) {
  std::ostringstream os;
  os.precision(10);
  os << "Joint(tau=" << j.state.tau << ", sigma=" << j.state.sigma << ", u=" << j.state.u
     << ", gamma=" << j.state.gamma << ", opening=" << j.state.opening << ")";
  return os.str();
}

constexpr const char *class_doc = R"doc(One joint: the relation's parameters and a state.

Parameters
----------
p : Parameters
    The relation's parameters (copied and validated).
tau, sigma : float, optional
    Shear and normal stress [stress], default 0 (the virgin state).
u, gamma : float, optional
    Normal (> 0 closing) and shear displacement [length], default 0.
opening : float, optional
    Gap of an open joint [length], default 0 (closed).
slide : float, optional
    Sliding accumulated on the friction line [length], default 0.

Raises
------
ValueError
    A state outside the domain: sigma < 0, abs(tau) above the friction line,
    opening < 0, or stresses on an open joint.

Examples
--------
>>> j = ij.Joint(ij.Parameters(), sigma=5.0)
>>> j.step(dgamma=1.0, du=0.0)  # a constant-volume shear of 1 mm at 5 MPa
>>> print(f"tau {j.tau:.4f} sigma {j.sigma:.4f} gamma {j.gamma:.4f}")
tau 2.3803 sigma 6.6897 gamma 1.0000
>>> ij.Joint(ij.Parameters(), tau=10.0, sigma=1.0)
Traceback (most recent call last):
    ...
ValueError: Joint: invalid state: need sigma >= 0, |tau| <= sigma tan(phi), opening >= 0 (and tau = sigma = 0 while open)
)doc";

constexpr const char *step_doc = R"doc(Integrates one straight finite increment (dgamma, du).

Substeps with error control (relative tolerance tol, absolute floor
sigma_ref), the friction line and the opening enforced; the
:doc:`/stability` page gives the integrator's limits. On failure the state
is unchanged.

Parameters
----------
dgamma : float
    Shear displacement increment [length].
du : float
    Normal displacement increment [length], > 0 closing.
tol : float, optional
    Relative tolerance of the integration, default 1e-8.
tangent : bool, optional
    Also return the consistent tangent, default False.

Returns
-------
numpy.ndarray or None
    With tangent=True the (2, 2) derivative d(tau, sigma)/d(dgamma, du) of
    the integrated increment [stress/length] (zero if the joint ends open;
    (P+ + P-)/2 for a zero increment); else None.

Raises
------
ValueError
    A non-finite increment or tolerance, tol <= 0.
RuntimeError
    The integrator cannot meet tol within its substep budget.

Warns
-----
RuntimeWarning
    The step was completed without meeting tol (the state advanced).

Examples
--------
>>> j = ij.Joint(ij.Parameters(), sigma=5.0)
>>> D = j.step(1.0, 0.0, tangent=True)
>>> print(f"{D[0, 0]:.4f} {D[1, 1]:.4f}")
1.8515 52.4780
)doc";

}  // namespace

void declare_joint(py::module_ &m) {
  py::class_<Joint>(m, "Joint", class_doc)
      .def(py::init(&make), py::arg("p"), py::arg("tau") = 0.0, py::arg("sigma") = 0.0, py::arg("u") = 0.0,
           py::arg("gamma") = 0.0, py::arg("opening") = 0.0, py::arg("slide") = 0.0)
      .def("step", &step, py::arg("dgamma"), py::arg("du"), py::arg("tol") = 1e-8, py::arg("tangent") = false,
           step_doc)
      .def_property_readonly("tau", [](const Joint &j) { return j.state.tau; }, "Shear stress [stress].")
      .def_property_readonly("sigma", [](const Joint &j) { return j.state.sigma; },
                             "Normal stress [stress], > 0 in compression.")
      .def_property_readonly("u", [](const Joint &j) { return j.state.u; },
                             "Normal displacement [length], > 0 closing.")
      .def_property_readonly("gamma", [](const Joint &j) { return j.state.gamma; }, "Shear displacement [length].")
      .def_property_readonly("opening", [](const Joint &j) { return j.state.opening; },
                             "Gap of an open joint [length]; 0 while closed.")
      .def_property_readonly("slide", [](const Joint &j) { return j.state.slide; },
                             "Sliding accumulated on the friction line [length].")
      .def_property_readonly("sliding", [](const Joint &j) { return (j.state.flags & ij::flag_sliding) != 0; },
                             "True while the state is on the friction line.")
      .def_property_readonly("is_open", [](const Joint &j) { return (j.state.flags & ij::flag_open) != 0; },
                             "True while the joint is open (no contact, zero stresses).")
      .def_property_readonly("parameters", [](const Joint &j) { return j.model.p; },
                             "A copy of the joint's Parameters.")
      .def_property_readonly("last_stats", [](const Joint &j) { return stats_dict(j.last); },
                             "The last step's work (dict: substeps, rejected, events, evaluations).")
      .def(py::pickle(&get_state, &set_state))
      .def("__repr__", &repr);
}

}  // namespace infilljoint_py
