// Central differences of infilljoint::step for the tangent tests: the
// oracle test_tangent.cpp and test_tangent_extended.cpp share.
#pragma once

#include <cmath>
#include <cstdint>

#include "infilljoint/infilljoint.hpp"

namespace tangent_fd {

using infilljoint::Matrix2;
using infilljoint::Vector2;

inline double max_abs(const Matrix2 &M) { return M.cwiseAbs().maxCoeff(); }

struct FdResult {
  Matrix2 D;
  bool clean;
};

// Central differences of step() at tol, with the stencil checked for cleanliness:
// the same number of events and the same end flags at every point, and two
// stencil widths agreeing to 1e-6 of the largest entry.
inline FdResult central_fd(const infilljoint::Model &m, const infilljoint::State &s0, double dg, double du,
                           double tol) {
  using namespace infilljoint;
  const double n = std::hypot(dg, du);
  auto run = [&](double a, double b, long &events, std::uint32_t &flags, bool &ok) {
    State s = s0;
    StepStats st;
    ok = step(m, s, a, b, tol, &st) == Status::ok;
    events = st.events;
    flags = s.flags;
    return Vector2(s.tau, s.sigma);
  };
  long ev0;
  std::uint32_t fl0;
  bool ok;
  run(dg, du, ev0, fl0, ok);
  bool clean = ok;
  Matrix2 D[2];
  for (int k = 0; k < 2; ++k) {
    const double h = (k == 0 ? 1e-4 : 2e-4) * n;
    for (int j = 0; j < 2; ++j) {
      long e1, e2;
      std::uint32_t f1, f2;
      bool o1, o2;
      const Vector2 p = run(dg + (j == 0 ? h : 0), du + (j == 1 ? h : 0), e1, f1, o1);
      const Vector2 q = run(dg - (j == 0 ? h : 0), du - (j == 1 ? h : 0), e2, f2, o2);
      clean = clean && o1 && o2 && e1 == ev0 && e2 == ev0 && f1 == fl0 && f2 == fl0;
      D[k].col(j) = (p - q) / (2 * h);
    }
  }
  clean = clean && max_abs(D[0] - D[1]) <= 1e-6 * max_abs(D[0]) + 1e-12;
  return {D[0], clean};
}

}  // namespace tangent_fd
