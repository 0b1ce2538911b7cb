// Shared by the binding files of infilljoint._core (one file per concept:
// parameters.cpp, relation.cpp, joint.cpp, joint3d.cpp, paths.cpp, batch.cpp;
// module.cpp puts them together). Docstrings are numpydoc: help() shows
// them and the manual's Python reference renders them; their Examples run
// as doctests (tests/python/test_doctests.py) with `ij` = infilljoint and
// `np` = numpy in scope.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>

#include "infilljoint/infilljoint.hpp"
#include "infilljoint/joint3d.hpp"

namespace infilljoint_py {

namespace py = pybind11;
namespace ij = infilljoint;
/// A C-contiguous float64 numpy array (the batch arrays, the path columns).
using Array = py::array_t<double, py::array::c_style>;

/// A joint: parameters, state and the statistics of its last step.
struct Joint {
  ij::Model model;     ///< validated parameters
  ij::State state;     ///< stresses [stress], displacements [length], flags
  ij::StepStats last;  ///< substeps, rejections, events, evaluations of the last step
};

/// A 3D joint (two shear components in the joint plane).
struct Joint3D {
  ij::Model model;    ///< validated parameters
  ij::State3D state;  ///< stresses [stress], displacements [length], flags
};

/// Raises the Python exception matching a failed status (ValueError for bad
/// input, RuntimeError when the integrator gives up); a positive status
/// (tolerance not met: the state advanced, within the domain) is a
/// RuntimeWarning.
void check(ij::Status s, const char *what);

/// The validated model of p; ValueError naming the first invalid field.
ij::Model model_of(const ij::Parameters &p);

/// v if finite, else ValueError naming it.
double finite(double v, const char *name);

/// A parameter value given from Python: a real number (bool is refused, it
/// is an int in Python); TypeError naming the field otherwise.
double number_of(py::handle v, const std::string &name);

/// A (2, 2) numpy array of M.
py::array_t<double> matrix(const ij::Matrix2 &M);

/// h as a one-dimensional float64 array of length n (n < 0: any length),
/// writeable if asked; TypeError / ValueError naming it otherwise.
Array checked_array(py::handle h, const char *name, py::ssize_t n, bool writeable);

/// The substep statistics as a dict (substeps, rejected, events, evaluations).
py::dict stats_dict(const ij::StepStats &st);

void declare_parameters(py::module_ &m);  ///< Parameters
void declare_relation(py::module_ &m);    ///< moduli, increment, friction_line
void declare_joint(py::module_ &m);       ///< Joint
void declare_joint3d(py::module_ &m);     ///< Joint3D
void declare_paths(py::module_ &m);       ///< Leg, drive
void declare_batch(py::module_ &m);       ///< step_batch, step3d_batch, batch_isa, status_message, status_codes
void declare_parameter_table(py::module_ &m);  ///< parameter_table, phi_sigma_cap, phi_cap_decades

}  // namespace infilljoint_py
