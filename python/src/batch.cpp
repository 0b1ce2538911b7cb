// infilljoint._core.step_batch, step3d_batch and the status codes: many
// contacts updated in place, each exactly as ij_step / ij_step3d of the C ABI
// (the batch kernels of cpp/src pick the instruction set at run time).
#include <cmath>

#include "batch_kernels.hpp"
#include "bindings.hpp"

namespace infilljoint_py {

namespace {

/// The error of the whole call (a bad tolerance), raised; per-contact
/// failures stay in the status array.
void check_call(ij::Status first, double tol, const char *what) {
  if (first == ij::Status::invalid_tolerance || (first == ij::Status::non_finite_input && !std::isfinite(tol)))
    check(first, what);
}

py::array_t<int> step_batch(const ij::Parameters &p, py::handle tau, py::handle sigma, py::handle u, py::handle gamma,
                            py::handle dgamma, py::handle du, double tol, py::object opening, py::object slide) {
  const ij::Model mod = model_of(p);
  Array t = checked_array(tau, "tau", -1, true);
  const py::ssize_t n = t.shape(0);
  Array s = checked_array(sigma, "sigma", n, true), uu = checked_array(u, "u", n, true),
        g = checked_array(gamma, "gamma", n, true), dg = checked_array(dgamma, "dgamma", n, false),
        dd = checked_array(du, "du", n, false);
  Array op;
  if (!opening.is_none()) op = checked_array(opening, "opening", n, true);
  Array sl;
  if (!slide.is_none()) sl = checked_array(slide, "slide", n, true);
  double *op_data = opening.is_none() ? nullptr : op.mutable_data();
  py::array_t<int> status(n);
  ij::Status first;
  {
    py::gil_scoped_release release;
    if (!slide.is_none())  // the dilatancy extension: every contact takes the scalar step, nothing to dispatch
      first = ij::step_batch(mod, static_cast<std::size_t>(n), t.mutable_data(), s.mutable_data(), uu.mutable_data(),
                             g.mutable_data(), op_data, dg.data(), dd.data(), tol, status.mutable_data(),
                             sl.mutable_data());
    else
      first = ij::dispatch::batch_kernels().step_batch_soa(mod, static_cast<std::size_t>(n), t.mutable_data(),
                                                           s.mutable_data(), uu.mutable_data(), g.mutable_data(),
                                                           op_data, dg.data(), dd.data(), tol, status.mutable_data());
  }
  check_call(first, tol, "step_batch");
  if (first == ij::Status::invalid_state && slide.is_none() && mod.p.line_dilatancy > 0.0)
    throw py::value_error("step_batch: line_dilatancy > 0 needs the slide array (slide=...)");
  return status;
}

py::array_t<int> step3d_batch(const ij::Parameters &p, py::handle tau1, py::handle tau2, py::handle sigma,
                              py::handle u, py::handle gamma1, py::handle gamma2, py::handle dgamma1,
                              py::handle dgamma2, py::handle du, double tol, py::object opening) {
  const ij::Model mod = model_of(p);
  Array t1 = checked_array(tau1, "tau1", -1, true);
  const py::ssize_t n = t1.shape(0);
  Array t2 = checked_array(tau2, "tau2", n, true), s = checked_array(sigma, "sigma", n, true),
        uu = checked_array(u, "u", n, true), g1 = checked_array(gamma1, "gamma1", n, true),
        g2 = checked_array(gamma2, "gamma2", n, true), d1 = checked_array(dgamma1, "dgamma1", n, false),
        d2 = checked_array(dgamma2, "dgamma2", n, false), dd = checked_array(du, "du", n, false);
  Array op;
  if (!opening.is_none()) op = checked_array(opening, "opening", n, true);
  py::array_t<int> status(n);
  ij::Status first;
  {
    py::gil_scoped_release release;
    first = ij::dispatch::batch_kernels().step3d_batch_soa(
        mod, static_cast<std::size_t>(n), t1.mutable_data(), t2.mutable_data(), s.mutable_data(), uu.mutable_data(),
        g1.mutable_data(), g2.mutable_data(), opening.is_none() ? nullptr : op.mutable_data(), d1.data(), d2.data(),
        dd.data(), tol, status.mutable_data());
  }
  check_call(first, tol, "step3d_batch");
  if (first == ij::Status::unsupported)
    throw py::value_error("step3d_batch: line_dilatancy > 0 reads the accumulated sliding, which these arrays "
                          "do not carry; use Joint3D");
  return status;
}

constexpr const char *step_batch_doc = R"doc(Steps many contacts in place, each as ``Joint.step``.

Every contact exactly as ``ij_step`` of the C ABI (the host work bound):
the arrays are updated without copies; a contact that fails keeps its
state and reports its code. The :doc:`/block-code` page describes the use
in a host.

Parameters
----------
p : Parameters
    The relation's parameters (one set for every contact).
tau, sigma : numpy.ndarray
    Shear and normal stress [stress]: float64, C-contiguous, writeable,
    one value per contact; updated in place.
u, gamma : numpy.ndarray
    Normal and shear displacement [length], as tau; updated in place.
dgamma, du : numpy.ndarray
    The increments [length], float64 of the same length.
tol : float, optional
    Relative tolerance, default 1e-8.
opening : numpy.ndarray, optional
    The gap of each contact [length], updated in place; without it every
    contact starts closed.
slide : numpy.ndarray, optional
    Sliding accumulated on the friction line [length], updated in place;
    needed with ``line_dilatancy > 0``.

Returns
-------
numpy.ndarray
    int32 status per contact: 0 done, 1 done without meeting tol within
    the work bound, < 0 failed (state kept; ``status_message`` names it).

Raises
------
TypeError
    An array that is not C-contiguous float64.
ValueError
    Arrays of different lengths or read-only, a bad tol, or
    ``line_dilatancy > 0`` without `slide`.

Examples
--------
Three contacts at 5 MPa sheared at constant volume by 1, 0.5 and 0 mm:

>>> n = 3
>>> tau, sigma, u, gamma = np.zeros(n), np.full(n, 5.0), np.zeros(n), np.zeros(n)
>>> status = ij.step_batch(ij.Parameters(), tau, sigma, u, gamma, np.array([1.0, 0.5, 0.0]), np.zeros(n))
>>> print(status.tolist(), " ".join(f"{t:.4f}" for t in tau), f"{sigma[0]:.4f}")
[0, 0, 0] 2.3803 1.3877 0.0000 6.6897
)doc";

constexpr const char *step3d_batch_doc = R"doc(Steps many 3D contacts in place, each as ``Joint3D.step``.

Every contact exactly as ``ij_step3d`` of the C ABI (the same bits): the
explicit fast path where its error estimate meets tol, else the integrator
of ``Joint3D.step`` with the host work bound. Where the fast path takes a
contact the result differs from ``Joint3D.step`` within the tolerance (up
to a few tol), not bit for bit.

Parameters
----------
p : Parameters
    The relation's parameters (one set for every contact).
tau1, tau2, sigma : numpy.ndarray
    Stresses [stress]: float64, C-contiguous, writeable, one value per
    contact; updated in place.
u, gamma1, gamma2 : numpy.ndarray
    Displacements [length], as tau1; updated in place.
dgamma1, dgamma2, du : numpy.ndarray
    The increments [length].
tol : float, optional
    Relative tolerance, default 1e-8.
opening : numpy.ndarray, optional
    The gap of each contact [length], updated in place.

Returns
-------
numpy.ndarray
    int32 status per contact, as for ``step_batch``.

Raises
------
TypeError
    An array that is not C-contiguous float64.
ValueError
    Arrays of different lengths or read-only, a bad tol, or
    ``line_dilatancy > 0`` (these arrays carry no sliding: use Joint3D).

Examples
--------
>>> n = 2
>>> t1, t2, s, u, g1, g2 = (np.zeros(n), np.zeros(n), np.full(n, 5.0), np.zeros(n), np.zeros(n), np.zeros(n))
>>> status = ij.step3d_batch(ij.Parameters(), t1, t2, s, u, g1, g2, np.full(n, 0.6), np.full(n, 0.8), np.zeros(n))
>>> print(status.tolist(), f"{np.hypot(t1[0], t2[0]):.4f} {s[1]:.4f}")
[0, 0] 2.3803 6.6897
)doc";

constexpr const char *status_message_doc = R"doc(The message of a status code.

Parameters
----------
code : int
    A status of ``step_batch``, ``step3d_batch`` or the C ABI
    (``status_codes`` lists them).

Returns
-------
str
    One line saying what the code means.

Examples
--------
>>> print(ij.status_message(0))
success
>>> code = ij._core.status_codes["IJ_E_STATE"]
>>> print(code, ij.status_message(code).split(":")[0])
-5 invalid state
)doc";

constexpr const char *batch_isa_doc = R"doc(The instruction set the batch steps run on.

The best this CPU has, or a lower one named by the environment variable
``INFILLJOINT_ISA``; results are bit-identical on all of them.

Returns
-------
str
    'sse2', 'avx2' or 'avx512'; 'native' or 'portable' for a build
    compiled for one instruction set.

Examples
--------
>>> ij.batch_isa() in ("sse2", "avx2", "avx512", "native", "portable")
True
)doc";

}  // namespace

void declare_batch(py::module_ &m) {
  m.def("step_batch", &step_batch, py::arg("p"), py::arg("tau"), py::arg("sigma"), py::arg("u"), py::arg("gamma"),
        py::arg("dgamma"), py::arg("du"), py::arg("tol") = 1e-8, py::arg("opening") = py::none(),
        py::arg("slide") = py::none(), step_batch_doc);
  m.def("step3d_batch", &step3d_batch, py::arg("p"), py::arg("tau1"), py::arg("tau2"), py::arg("sigma"), py::arg("u"),
        py::arg("gamma1"), py::arg("gamma2"), py::arg("dgamma1"), py::arg("dgamma2"), py::arg("du"),
        py::arg("tol") = 1e-8, py::arg("opening") = py::none(), step3d_batch_doc);
  m.def("status_message", [](int code) { return std::string(ij::status_message(code)); }, py::arg("code"),
        status_message_doc);
  m.def("batch_isa", [] { return std::string(ij::dispatch::batch_kernels().isa); }, batch_isa_doc);
  py::dict codes;  // the status list of status_list.h: C name -> code
#define IJ_STATUS_ITEM(c_name, cpp_name, value, message) codes[#c_name] = value;
  IJ_STATUS_LIST(IJ_STATUS_ITEM)
#undef IJ_STATUS_ITEM
  m.attr("status_codes") = codes;
}

}  // namespace infilljoint_py
