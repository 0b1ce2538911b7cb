// pybind11 bindings of the core: the compiled module infilljoint._core.
// The Python package (infilljoint/__init__.py) adds the legs, the path
// result, calibration and the command line on top.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <sstream>
#include <stdexcept>
#include <string>

#include "infilljoint/infilljoint.hpp"
#include "infilljoint/joint3d.hpp"
#include "batch_kernels.hpp"

namespace py = pybind11;
namespace ij = infilljoint;
using Array = py::array_t<double, py::array::c_style>;

namespace {

// Raises the Python exception matching a failed status; a positive status
// (tolerance_not_met: the state advanced, within the domain) is a
// RuntimeWarning.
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

py::array_t<double> matrix(const ij::Matrix2 &M) {
  py::array_t<double> a({2, 2});
  auto r = a.mutable_unchecked<2>();
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) r(i, j) = M(i, j);
  return a;
}

double finite(double v, const char *name) {
  if (!std::isfinite(v)) throw py::value_error(std::string(name) + " must be finite, got " + std::to_string(v));
  return v;
}

// A joint: parameters, state and the statistics of its last step.
struct Joint {
  ij::Model model;
  ij::State state;
  ij::StepStats last;
};

// A parameter value given from Python: a real number (bool is refused, it is an int in Python).
double number_of(py::handle v, const std::string &name) {
  if (py::isinstance<py::bool_>(v) || !(py::isinstance<py::float_>(v) || py::isinstance<py::int_>(v)))
    throw py::type_error("Parameters: " + name + " must be a number, got " +
                         std::string(py::str(py::type::of(v).attr("__name__"))) + " " + std::string(py::repr(v)));
  return v.cast<double>();
}

Array checked_array(py::handle h, const char *name, py::ssize_t n, bool writeable) {
  if (!py::isinstance<Array>(h)) throw py::type_error(std::string(name) + " must be a C-contiguous float64 numpy array");
  Array a = py::reinterpret_borrow<Array>(h);
  if (a.ndim() != 1 || (n >= 0 && a.shape(0) != n))
    throw py::value_error(std::string(name) + " must be one-dimensional with the length of tau");
  if (writeable && !a.writeable()) throw py::value_error(std::string(name) + " must be writeable");
  return a;
}

}  // namespace

void declare_parameter_table(py::module_ &m);  // parameter_table.cpp

PYBIND11_MODULE(_core, m) {
  m.doc() = "Compiled core of infilljoint (C++17, Eigen). Use the infilljoint package.";
  m.attr("version") = INFILLJOINT_VERSION;

  py::class_<ij::Parameters> P(m, "Parameters", R"doc(
Parameters of the relation: Table 2 of Duriez, Darve & Donze and the paper's
fixed constants. Defaults in MPa and mm (moduli in MPa/mm, angles in degrees).
Keyword arguments override defaults; invalid values raise ValueError naming
the field. Use scaled(stress_factor, length_factor) or si() for other units.)doc");
  P.def(py::init([](py::kwargs kw) {
          ij::Parameters p;
          for (auto item : kw) {
            const std::string name = item.first.cast<std::string>();
            const ij::ParameterField *f = ij::find_parameter(name.c_str());
            if (!f) throw py::type_error("Parameters() got an unknown field '" + name + "'");
            p.*(f->member) = number_of(item.second, name);
          }
          model_of(p);  // validates
          return p;
        }));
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
  P.def(
      "scaled",
      [](const ij::Parameters &p, double stress_factor, double length_factor) {
        if (!(std::isfinite(stress_factor) && stress_factor > 0.0) || !(std::isfinite(length_factor) && length_factor > 0.0))
          throw py::value_error("scaled: stress_factor and length_factor must be finite and > 0, got " +
                                std::to_string(stress_factor) + ", " + std::to_string(length_factor));
        const ij::Parameters q = p.scaled(stress_factor, length_factor);
        model_of(q);  // validates
        return q;
      },
      py::arg("stress_factor"), py::arg("length_factor"),
        "The same relation with stresses x stress_factor and lengths x length_factor.");
  P.def("si", [](const ij::Parameters &p) { return p.scaled(ij::si_stress_factor, ij::si_length_factor); },
        "The same relation in Pa and m (from the default MPa and mm).");
  P.def_property_readonly("tan_phi", &ij::Parameters::tan_phi);
  P.def_property_readonly("tan_phi_c", &ij::Parameters::tan_phi_c);
  P.def_property_readonly_static("names", [](py::object) {
    py::list l;
    for (const auto &f : ij::parameter_fields) l.append(f.name);
    return l;
  });
  P.def("to_dict", [](const ij::Parameters &p) {
    py::dict d;
    for (const auto &f : ij::parameter_fields) d[f.name] = p.*(f.member);
    return d;
  });
  P.def("__repr__", [](const ij::Parameters &p) {
    std::ostringstream os;
    os.precision(10);
    os << "Parameters(";
    for (std::size_t i = 0; i < ij::parameter_count; ++i)
      os << (i ? ", " : "") << ij::parameter_fields[i].name << "=" << p.*(ij::parameter_fields[i].member);
    os << ")";
    return os.str();
  });
  P.def(py::pickle(
      [](const ij::Parameters &p) {
        py::dict d;
        for (const auto &f : ij::parameter_fields) d[f.name] = p.*(f.member);
        return d;
      },
      [](py::dict d) {
        ij::Parameters p;
        if (d.size() != ij::parameter_count) throw py::value_error("Parameters state: needs every field once");
        for (const auto &f : ij::parameter_fields) {
          if (!d.contains(f.name)) throw py::value_error(std::string("Parameters state: missing ") + f.name);
          p.*(f.member) = number_of(d[f.name], f.name);
        }
        model_of(p);  // validates
        return p;
      }));

  m.def(
      "moduli",
      [](const ij::Parameters &p, double tau, double sigma, double slide) {
        const ij::Model mod = model_of(p);
        ij::State s;
        s.tau = finite(tau, "tau");
        s.sigma = finite(sigma, "sigma");
        s.slide = finite(slide, "slide");
        check(ij::check_state(mod, s), "moduli");
        const ij::ModuliPair M = ij::moduli(mod, s.tau, s.sigma, s.slide);
        return py::make_tuple(matrix(M.plus), matrix(M.minus));
      },
      py::arg("p"), py::arg("tau"), py::arg("sigma"), py::arg("slide") = 0.0,
      R"doc(P+ and P- of eq. 11 at (tau, sigma) as numpy (2, 2) arrays
[[G_gamma, G_u], [N_gamma, N_u]] in stress/length. For tau < 0 the mirror
image; at tau = 0 the positive orientation.)doc");

  m.def(
      "increment",
      [](const ij::Parameters &p, double tau, double sigma, double dgamma, double du, double slide) {
        const ij::Model mod = model_of(p);
        ij::State s;
        s.tau = finite(tau, "tau");
        s.sigma = finite(sigma, "sigma");
        s.slide = finite(slide, "slide");
        finite(dgamma, "dgamma");
        finite(du, "du");
        check(ij::check_state(mod, s), "increment");
        const ij::Vector2 r = ij::increment(mod, s.tau, s.sigma, dgamma, du, s.slide);
        return py::make_tuple(r(0), r(1));
      },
      py::arg("p"), py::arg("tau"), py::arg("sigma"), py::arg("dgamma"), py::arg("du"), py::arg("slide") = 0.0,
      "Eq. 13 evaluated once at the state: (dtau, dsigma). No substepping, no projection.");

  m.def(
      "friction_line",
      [](const ij::Parameters &p, double sigma, double slide) {
        return model_of(p).law(finite(sigma, "sigma"), finite(slide, "slide")).t;
      },
      py::arg("p"), py::arg("sigma"), py::arg("slide") = 0.0,
      R"doc(tan of the Mohr-Coulomb line at normal stress sigma after sliding
`slide` on it: tan(phi) for the paper's relation, tan(phi(sigma)) + beta d(slide)
with the extensions (docs/theory.md).)doc");

  py::class_<Joint>(m, "Joint", R"doc(
One joint: parameters and state (tau, sigma [stress], u, gamma [length]).
step(dgamma, du, tol) integrates one straight finite increment with error
control (relative tol, absolute floor sigma_ref); the state is unchanged if it
fails (ValueError for bad input, RuntimeError if tol cannot be met).)doc")
      .def(py::init([](const ij::Parameters &p, double tau, double sigma, double u, double gamma, double opening,
                       double slide) {
             Joint j{model_of(p), {}, {}};
             j.state.tau = tau;
             j.state.sigma = sigma;
             j.state.u = u;
             j.state.gamma = gamma;
             j.state.opening = opening;
             j.state.slide = slide;
             check(ij::check_state(j.model, j.state), "Joint");
             return j;
           }),
           py::arg("p"), py::arg("tau") = 0.0, py::arg("sigma") = 0.0, py::arg("u") = 0.0,
           py::arg("gamma") = 0.0, py::arg("opening") = 0.0, py::arg("slide") = 0.0)
      // step: defined below with its `tangent` option (one function, no overloads)
      .def_property_readonly("tau", [](const Joint &j) { return j.state.tau; })
      .def_property_readonly("sigma", [](const Joint &j) { return j.state.sigma; })
      .def_property_readonly("u", [](const Joint &j) { return j.state.u; })
      .def_property_readonly("gamma", [](const Joint &j) { return j.state.gamma; })
      .def_property_readonly("opening", [](const Joint &j) { return j.state.opening; })
      .def_property_readonly("slide", [](const Joint &j) { return j.state.slide; })
      .def_property_readonly("sliding", [](const Joint &j) { return (j.state.flags & ij::flag_sliding) != 0; })
      .def_property_readonly("is_open", [](const Joint &j) { return (j.state.flags & ij::flag_open) != 0; })
      .def_property_readonly("parameters", [](const Joint &j) { return j.model.p; })
      .def_property_readonly("last_stats", [](const Joint &j) {
        py::dict d;
        d["substeps"] = j.last.substeps;
        d["rejected"] = j.last.rejected;
        d["events"] = j.last.events;
        d["evaluations"] = j.last.evaluations;
        return d;
      })
      // pickle, copy.copy and copy.deepcopy: the parameters and every state
      // field (flags too); the state is checked again on restore
      .def(py::pickle(
          [](const Joint &j) {
            const ij::State &s = j.state;
            return py::make_tuple(j.model.p, s.tau, s.sigma, s.u, s.gamma, s.opening, s.slide, s.flags);
          },
          [](const py::tuple &t) {
            if (t.size() != 8) throw py::value_error("Joint state: needs 8 fields, got " + std::to_string(t.size()));
            Joint j{model_of(t[0].cast<ij::Parameters>()), {}, {}};
            ij::State &s = j.state;
            s.tau = t[1].cast<double>(); s.sigma = t[2].cast<double>(); s.u = t[3].cast<double>();
            s.gamma = t[4].cast<double>(); s.opening = t[5].cast<double>(); s.slide = t[6].cast<double>();
            s.flags = t[7].cast<std::uint32_t>() & (ij::flag_sliding | ij::flag_open);
            check(ij::check_state(j.model, s), "Joint state");
            return j;
          }))
      .def("__repr__", [](const Joint &j) {
        std::ostringstream os;
        os.precision(10);
        os << "Joint(tau=" << j.state.tau << ", sigma=" << j.state.sigma << ", u=" << j.state.u
           << ", gamma=" << j.state.gamma << ", opening=" << j.state.opening << ")";
        return os.str();
      });

  py::class_<ij::Leg> L(m, "Leg", R"doc(
One leg of a path (the C++ ij::Leg): a control held to a total target.
Built by the legs of infilljoint.paths (CTD, CND, CNL, CNS, Mixed).)doc");
  L.def_static("ctd_u", &ij::Leg::ctd_u, py::arg("u"))
      .def_static("ctd_sigma", &ij::Leg::ctd_sigma, py::arg("sigma"))
      .def_static("cnd", &ij::Leg::cnd, py::arg("gamma"))
      .def_static("cnl", &ij::Leg::cnl, py::arg("gamma"))
      .def_static("cns", &ij::Leg::cns, py::arg("gamma"), py::arg("stiffness"))
      .def_static("condition", &ij::Leg::condition, py::arg("gamma"), py::arg("a"), py::arg("b"), py::arg("c"),
                  py::arg("e"))
      .def_readonly("target", &ij::Leg::target)
      .def_readonly("a", &ij::Leg::a)
      .def_readonly("b", &ij::Leg::b)
      .def_readonly("c", &ij::Leg::c)
      .def_readonly("e", &ij::Leg::e)
      .def_property_readonly("kind", [](const ij::Leg &l) {
        switch (l.kind) {
          case ij::Leg::Kind::ctd_u: return "ctd_u";
          case ij::Leg::Kind::ctd_sigma: return "ctd_sigma";
          case ij::Leg::Kind::cnd: return "cnd";
          case ij::Leg::Kind::condition: break;
        }
        return "condition";
      })
      .def("__repr__", [](const ij::Leg &l) {
        std::ostringstream os;
        os.precision(10);
        os << "Leg(" << py::str(py::cast(l).attr("kind")).cast<std::string>() << ", target=" << l.target
           << ", a=" << l.a << ", b=" << l.b << ", c=" << l.c << ", e=" << l.e << ")";
        return os.str();
      });

  m.def(
      "drive",
      [](const ij::Parameters &p, const std::vector<ij::Leg> &legs, const Joint &start, double tol, int points) {
        Joint j{model_of(p), start.state, {}};
        ij::Path path;
        ij::Status status;
        {
          py::gil_scoped_release release;
          status = ij::drive(j.model, j.state, legs, points, tol, path, &j.last);
        }
        check(status, "drive");
        auto arr = [](const std::vector<double> &v) { return Array(static_cast<py::ssize_t>(v.size()), v.data()); };
        py::dict stats;
        stats["substeps"] = j.last.substeps;
        stats["rejected"] = j.last.rejected;
        stats["events"] = j.last.events;
        stats["evaluations"] = j.last.evaluations;
        return py::make_tuple(arr(path.gamma), arr(path.u), arr(path.tau), arr(path.sigma), j, stats);
      },
      py::arg("p"), py::arg("legs"), py::arg("start"), py::arg("tol"), py::arg("points"),
      R"doc(Drives the legs in sequence from the state of `start` (a Joint; its
parameters are not used) with parameters p: (gamma, u, tau, sigma, final
Joint, stats); the start state is row 0, then `points` rows per leg.)doc");

  m.def(
      "step_batch",
      [](const ij::Parameters &p, py::handle tau, py::handle sigma, py::handle u, py::handle gamma,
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
        py::array_t<int> status(n);
        ij::Status first;
        {
          py::gil_scoped_release release;
          if (!slide.is_none())  // the dilatancy extension: every contact takes the scalar step, nothing to dispatch
            first = ij::step_batch(mod, static_cast<std::size_t>(n), t.mutable_data(), s.mutable_data(),
                                   uu.mutable_data(), g.mutable_data(), opening.is_none() ? nullptr : op.mutable_data(),
                                   dg.data(), dd.data(), tol, status.mutable_data(), sl.mutable_data());
          else
            first = ij::dispatch::batch_kernels().step_batch_soa(
                mod, static_cast<std::size_t>(n), t.mutable_data(), s.mutable_data(), uu.mutable_data(),
                g.mutable_data(), opening.is_none() ? nullptr : op.mutable_data(), dg.data(), dd.data(), tol,
                status.mutable_data());
        }
        if (first == ij::Status::invalid_tolerance || (first == ij::Status::non_finite_input && !std::isfinite(tol)))
          check(first, "step_batch");
        if (first == ij::Status::invalid_state && slide.is_none() && mod.p.line_dilatancy > 0.0)
          throw py::value_error("step_batch: line_dilatancy > 0 needs the slide array (slide=...)");
        return status;
      },
      py::arg("p"), py::arg("tau"), py::arg("sigma"), py::arg("u"), py::arg("gamma"), py::arg("dgamma"),
      py::arg("du"), py::arg("tol") = 1e-8, py::arg("opening") = py::none(), py::arg("slide") = py::none(),
      R"doc(Updates many contacts in place: tau, sigma, u, gamma (and opening, if
given) are float64 arrays modified without copies; dgamma, du the increments.
Each contact exactly as ij_step of the C ABI (host work bound). Returns an
int array of status codes (0 ok; 1 done, tol not met within the work bound;
< 0 the contact failed and kept its state).)doc");

  m.def(
      "step3d_batch",
      [](const ij::Parameters &p, py::handle tau1, py::handle tau2, py::handle sigma, py::handle u, py::handle gamma1,
         py::handle gamma2, py::handle dgamma1, py::handle dgamma2, py::handle du, double tol, py::object opening) {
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
              mod, static_cast<std::size_t>(n), t1.mutable_data(), t2.mutable_data(), s.mutable_data(),
              uu.mutable_data(), g1.mutable_data(), g2.mutable_data(), opening.is_none() ? nullptr : op.mutable_data(),
              d1.data(), d2.data(), dd.data(), tol, status.mutable_data());
        }
        if (first == ij::Status::invalid_tolerance || (first == ij::Status::non_finite_input && !std::isfinite(tol)))
          check(first, "step3d_batch");
        if (first == ij::Status::unsupported)
          throw py::value_error("step3d_batch: line_dilatancy > 0 reads the accumulated sliding, which these arrays "
                                "do not carry; use Joint3D");
        return status;
      },
      py::arg("p"), py::arg("tau1"), py::arg("tau2"), py::arg("sigma"), py::arg("u"), py::arg("gamma1"),
      py::arg("gamma2"), py::arg("dgamma1"), py::arg("dgamma2"), py::arg("du"), py::arg("tol") = 1e-8,
      py::arg("opening") = py::none(),
      R"doc(The 3D form of step_batch: tau1, tau2, sigma, u, gamma1, gamma2 (and
opening, if given) are float64 arrays updated in place; dgamma1, dgamma2, du
the increments. Each contact exactly as ij_step3d of the C ABI (the same
bits): the explicit fast path where its estimate meets tol, else the
integrator of Joint3D.step with the host work bound. Where the fast path
takes a contact the result differs from Joint3D.step by the error each
makes within tol (up to a few tol), not bit for bit. Returns an int array
of status codes (0 ok; 1 done, tol not met within the work bound; < 0 the
contact failed and kept its state). Not with line_dilatancy > 0 (ValueError).)doc");

  m.def("status_message", [](int c) { return std::string(ij::status_message(c)); });
  m.def("batch_isa", [] { return std::string(ij::dispatch::batch_kernels().isa); },
        "The instruction set step_batch and step3d_batch run on ('sse2', 'avx2', 'avx512'; 'native' or "
        "'portable' for a single build): the best this CPU has, or a lower one named by the environment variable "
        "INFILLJOINT_ISA. Results are bit-identical on all of them.");
  {  // the status list of status_list.h: C name -> code
    py::dict codes;
#define IJ_STATUS_ITEM(c_name, cpp_name, value, message) codes[#c_name] = value;
    IJ_STATUS_LIST(IJ_STATUS_ITEM)
#undef IJ_STATUS_ITEM
    m.attr("status_codes") = codes;
  }

  {  // 3D joints (two shear components): docs/block-code.md
    struct Joint3D {
      ij::Model model;
      ij::State3D state;
    };
    py::class_<Joint3D>(m, "Joint3D", R"doc(
One 3D joint: shear stress (tau1, tau2) and shear displacement (gamma1,
gamma2) in the joint plane, sigma, u as in Joint. The shear increment splits
along the current shear stress (the paper's relation) and across it (tau
turns at G_gamma0, |tau| kept). step(dgamma1, dgamma2, du) is a straight
increment; step_cns(dgamma1, dgamma2, stiffness=0) holds
sigma = sigma_start - K (u - u_start) (K = 0: constant normal load).)doc")
        .def(py::init([](const ij::Parameters &p, std::pair<double, double> tau, double sigma, double u,
                         std::pair<double, double> gamma, double opening, double slide) {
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
             }),
             py::arg("p"), py::arg("tau") = std::make_pair(0.0, 0.0), py::arg("sigma") = 0.0, py::arg("u") = 0.0,
             py::arg("gamma") = std::make_pair(0.0, 0.0), py::arg("opening") = 0.0, py::arg("slide") = 0.0)
        .def("step",
             [](Joint3D &j, double dg1, double dg2, double du, double tol, bool tangent) -> py::object {
               if (!tangent) {
                 check(ij::step3d(j.model, j.state, dg1, dg2, du, tol, nullptr, ij::analysis_step_evaluations),
                       "step");
                 return py::none();
               }
               ij::Matrix3 D;
               check(ij::step3d_tangent(j.model, j.state, dg1, dg2, du, tol, D, nullptr, ij::analysis_step_evaluations),
                     "step");
               py::array_t<double> a({3, 3});
               auto r = a.mutable_unchecked<2>();
               for (int i = 0; i < 3; ++i)
                 for (int k = 0; k < 3; ++k) r(i, k) = D(i, k);
               return std::move(a);
             },
             py::arg("dgamma1"), py::arg("dgamma2"), py::arg("du"), py::arg("tol") = 1e-8, py::arg("tangent") = false,
             "With tangent=True, also returns the (3, 3) consistent tangent d(tau1, tau2, sigma)/d(dgamma1, dgamma2, du); "
             "the paper's relation only (ValueError, state kept, with any extension on).")
        .def("step_cns",
             [](Joint3D &j, double dg1, double dg2, double K, double tol) {
               if (K < 0.0) throw py::value_error("step_cns: stiffness must be >= 0, got " + std::to_string(K));
               check(ij::step3d_cns(j.model, j.state, dg1, dg2, K, tol, nullptr, ij::analysis_step_evaluations),
                     "step_cns");
             },
             py::arg("dgamma1"), py::arg("dgamma2"), py::arg("stiffness") = 0.0, py::arg("tol") = 1e-8)
        .def_property_readonly("tau", [](const Joint3D &j) { return py::make_tuple(j.state.tau1, j.state.tau2); })
        .def_property_readonly("gamma", [](const Joint3D &j) { return py::make_tuple(j.state.gamma1, j.state.gamma2); })
        .def_property_readonly("tau1", [](const Joint3D &j) { return j.state.tau1; })
        .def_property_readonly("tau2", [](const Joint3D &j) { return j.state.tau2; })
        .def_property_readonly("gamma1", [](const Joint3D &j) { return j.state.gamma1; })
        .def_property_readonly("gamma2", [](const Joint3D &j) { return j.state.gamma2; })
        .def_property_readonly("sigma", [](const Joint3D &j) { return j.state.sigma; })
        .def_property_readonly("u", [](const Joint3D &j) { return j.state.u; })
        .def_property_readonly("opening", [](const Joint3D &j) { return j.state.opening; })
        .def_property_readonly("slide", [](const Joint3D &j) { return j.state.slide; })
        .def_property_readonly("sliding", [](const Joint3D &j) { return (j.state.flags & ij::flag_sliding) != 0; })
        .def_property_readonly("is_open", [](const Joint3D &j) { return (j.state.flags & ij::flag_open) != 0; })
        .def(py::pickle(
            [](const Joint3D &j) {
              const ij::State3D &s = j.state;
              return py::make_tuple(j.model.p, s.tau1, s.tau2, s.sigma, s.u, s.gamma1, s.gamma2, s.opening, s.slide,
                                    s.flags);
            },
            [](const py::tuple &t) {
              if (t.size() != 10)
                throw py::value_error("Joint3D state: needs 10 fields, got " + std::to_string(t.size()));
              Joint3D j{model_of(t[0].cast<ij::Parameters>()), {}};
              ij::State3D &s = j.state;
              s.tau1 = t[1].cast<double>(); s.tau2 = t[2].cast<double>(); s.sigma = t[3].cast<double>();
              s.u = t[4].cast<double>(); s.gamma1 = t[5].cast<double>(); s.gamma2 = t[6].cast<double>();
              s.opening = t[7].cast<double>(); s.slide = t[8].cast<double>();
              s.flags = t[9].cast<std::uint32_t>() & (ij::flag_sliding | ij::flag_open);
              check(ij::check_state(j.model, s), "Joint3D state");
              return j;
            }))
        .def_property_readonly("parameters", [](const Joint3D &j) { return j.model.p; })
        .def("__repr__", [](const Joint3D &j) {
          std::ostringstream os;
          os.precision(10);
          os << "Joint3D(tau=(" << j.state.tau1 << ", " << j.state.tau2 << "), sigma=" << j.state.sigma
             << ", u=" << j.state.u << ", gamma=(" << j.state.gamma1 << ", " << j.state.gamma2 << "))";
          return os.str();
        });
  }

  // Joint.step(..., tangent=False|True): with tangent=True it also returns
  // the consistent tangent.
  py::class_<Joint> joint = py::reinterpret_borrow<py::class_<Joint>>(m.attr("Joint"));
  joint.def(
      "step",
      [](Joint &j, double dgamma, double du, double tol, bool tangent) -> py::object {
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
      },
      py::arg("dgamma"), py::arg("du"), py::arg("tol") = 1e-8, py::arg("tangent") = false,
      R"doc(With tangent=True, also returns the consistent tangent of the increment: a (2, 2)
array d(tau, sigma)/d(dgamma, du) (rows tau, sigma), the exact derivative of the
integrated increment (with the extensions on too); zero if the joint ends open;
(P+ + P-)/2 for a zero increment.)doc");
  declare_parameter_table(m);
}
