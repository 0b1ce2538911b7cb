// infilljoint._core.moduli, increment, friction_line: the relation at one
// stress state, evaluated once (no integration), for checks and plots.
#include "bindings.hpp"

namespace infilljoint_py {

namespace {

/// The state (tau, sigma, slide) checked finite and inside the domain.
ij::State state_at(const ij::Model &mod, double tau, double sigma, double slide, const char *what) {
  ij::State s;
  s.tau = finite(tau, "tau");
  s.sigma = finite(sigma, "sigma");
  s.slide = finite(slide, "slide");
  check(ij::check_state(mod, s), what);
  return s;
}

py::tuple moduli(const ij::Parameters &p, double tau, double sigma, double slide) {
  const ij::Model mod = model_of(p);
  const ij::State s = state_at(mod, tau, sigma, slide, "moduli");
  const ij::ModuliPair M = ij::moduli(mod, s.tau, s.sigma, s.slide);
  return py::make_tuple(matrix(M.plus), matrix(M.minus));
}

py::tuple increment(const ij::Parameters &p, double tau, double sigma, double dgamma, double du, double slide) {
  const ij::Model mod = model_of(p);
  finite(dgamma, "dgamma");
  finite(du, "du");
  const ij::State s = state_at(mod, tau, sigma, slide, "increment");
  const ij::Vector2 r = ij::increment(mod, s.tau, s.sigma, dgamma, du, s.slide);
  return py::make_tuple(r(0), r(1));
}

double friction_line(const ij::Parameters &p, double sigma, double slide) {
  return model_of(p).law(finite(sigma, "sigma"), finite(slide, "slide")).t;
}

}  // namespace

void declare_relation(py::module_ &m) {
  m.def("moduli", &moduli, py::arg("p"), py::arg("tau"), py::arg("sigma"), py::arg("slide") = 0.0,
        R"doc(The moduli P+ and P- of the relation at a stress state.

The tangent matrices of eq. 11 for the two loading directions (the
:doc:`/theory` page); for tau < 0 their mirror image, at tau = 0 the
positive orientation.

Parameters
----------
p : Parameters
    The relation's parameters.
tau : float
    Shear stress [stress].
sigma : float
    Normal stress [stress], > 0 in compression.
slide : float, optional
    Sliding accumulated on the friction line [length]; read only by the
    dilatancy extension (``line_dilatancy > 0``).

Returns
-------
P_plus, P_minus : numpy.ndarray
    (2, 2) arrays ``[[G_gamma, G_u], [N_gamma, N_u]]`` [stress/length].

Raises
------
ValueError
    A non-finite argument (naming it), or a state outside the domain
    (sigma < 0, or abs(tau) above the friction line).

Examples
--------
>>> P_plus, P_minus = ij.moduli(ij.Parameters(), tau=0.0, sigma=5.0)
>>> print(f"G_gamma {P_plus[0, 0]:.4f}, N_u {P_plus[1, 1]:.4f} / {P_minus[1, 1]:.4f}")
G_gamma 3.8000, N_u 34.1995 / 92.3387
)doc");

  m.def("increment", &increment, py::arg("p"), py::arg("tau"), py::arg("sigma"), py::arg("dgamma"), py::arg("du"),
        py::arg("slide") = 0.0, R"doc(The stress increment of eq. 13 evaluated once at a state.

No substepping and no projection onto the friction line: a check of the
relation itself; ``Joint.step`` integrates a finite increment.

Parameters
----------
p : Parameters
    The relation's parameters.
tau, sigma : float
    Shear and normal stress [stress].
dgamma, du : float
    Shear and normal displacement increments [length] (du > 0 closes).
slide : float, optional
    Sliding accumulated on the friction line [length] (the dilatancy
    extension only).

Returns
-------
dtau, dsigma : float
    The stress increments [stress].

Raises
------
ValueError
    A non-finite argument (naming it), or a state outside the domain.

Examples
--------
>>> dtau, dsigma = ij.increment(ij.Parameters(), tau=0.0, sigma=5.0, dgamma=0.01, du=0.0)
>>> print(f"{dtau:.4f} {dsigma:.4f}")
0.0380 -0.0240
)doc");

  m.def("friction_line", &friction_line, py::arg("p"), py::arg("sigma"), py::arg("slide") = 0.0,
        R"doc(The slope of the Mohr-Coulomb line at a normal stress.

Parameters
----------
p : Parameters
    The relation's parameters.
sigma : float
    Normal stress [stress].
slide : float, optional
    Sliding accumulated on the line [length] (the dilatancy extension).

Returns
-------
float
    tan(phi) for the paper's relation; with the extensions on (the
    :doc:`/theory` page), tan(phi(sigma)) plus the dilatancy of the slide.

Raises
------
ValueError
    A non-finite sigma or slide.

Examples
--------
>>> print(f"{ij.friction_line(ij.Parameters(), sigma=5.0):.4f}")
0.5543
>>> print(f"{ij.friction_line(ij.Parameters(dphi_deg=5.0), sigma=99.0):.4f}")
0.3443
)doc");
}

}  // namespace infilljoint_py
