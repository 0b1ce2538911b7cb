// run()'s in-domain test (Adopted::inside_t in jmodelinfilljoint.cpp): the
// plugin with it against the same plugin built without it
// (IJ_JMODEL_NO_INSIDE_TEST: ij_state3d_project on every call), driven side
// by side over random host states and increments. Every State member the run
// writes, the model's save() record (the relation's state, flags, the
// projection count) and the text of any exception must agree bit for bit,
// after every call. The states cover the cone's inside, the line within
// 1e-12 .. 1e-6 relative on both sides, sigma near 0 (subnormal, 0,
// negative), open joints, forces the host overwrote and nonfinite inputs; for
// the property sets of the paper, with the line's dilatancy (slope above
// tan(phi)) and with the log law of phi (the test off).
//
//   jmodel_inside PLUGIN_FILE REFERENCE_PLUGIN_FILE
#include <cfloat>
#include <random>
#include <sstream>

#include "jmodel_host.hpp"

using namespace jhost;

namespace {

std::string record(const JointModel &m) {
  std::ostringstream os(std::ios::binary);
  m.save(os);
  return os.str();
}

struct Pair {
  Contact a, b;  // with the test, the reference
  Pair(const JointModel &pa, const JointModel &pb, double A, double Fn, const DVect3 &Fs)
      : a(pa, A, Fn, Fs), b(pb, A, Fn, Fs) {}
  void host_sets(double Fn, const DVect3 &Fs) {
    a.s.normal_force_ = b.s.normal_force_ = Fn;
    a.s.shear_force_ = b.s.shear_force_ = Fs;
  }
  // One cycle of each; true if they agree bit for bit.
  bool run(const DVect3 &ds, double dn, std::string &what) {
    const std::string ea = thrown([&] { a.run(ds, dn); }), eb = thrown([&] { b.run(ds, dn); });
    what = ea;
    return ea == eb && Snapshot(a.s) == Snapshot(b.s) && record(*a.model) == record(*b.model);
  }
};

}  // namespace

int main(int argc, char **argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s PLUGIN_FILE REFERENCE_PLUGIN_FILE\n", argv[0]);
    return 2;
  }
  const Plugin pa(argv[1]), pb(argv[2]);
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const struct { const char *name; const char *prop; double v; } sets[] = {
      {"the paper's relation", nullptr, 0.0},
      {"line_dilatancy 0.5 (slope above tan(phi))", "line_dilatancy", 0.5},
      {"dphi_deg 2 (the test off)", "dphi_deg", 2.0}};
  for (const auto &set : sets) {
    JointModel *A = pa.instance(), *B = pb.instance();
    if (set.prop) {
      jhost::set(*A, set.prop, set.v);
      jhost::set(*B, set.prop, set.v);
    }
    const double t = std::tan(get(*A, "phi_deg") * 3.14159265358979323846 / 180.0);
    std::size_t calls = 0, differ = 0, thrown_calls = 0, near_line = 0, open = 0;
    std::string first;
    // a shear force at ratio r of the line (relative to tan(phi)), random direction
    auto shear = [&](double r, double Fn) {
      const double a = 2.0 * 3.14159265358979323846 * U(rng);
      const double T = r * t * Fn;
      return DVect3(-T * std::cos(a), -T * std::sin(a), 0.0);
    };
    auto ratio = [&]() {
      const double x = U(rng);
      if (x < 0.4) return 1.2 * U(rng);
      const double e = std::pow(10.0, -12.0 + 6.0 * U(rng)) * (U(rng) < 0.5 ? -1.0 : 1.0);
      ++near_line;
      return x < 0.9 ? 1.0 + e : 1.0 - 1e-9 + e * 1e-3;  // around the line, and around inside_t's margin
    };
    auto sigma = [&]() {
      const double x = U(rng);
      if (x < 0.8) return std::pow(10.0, 2.0 + 6.0 * U(rng));
      const double tiny[] = {0.0, -0.0, DBL_MIN, DBL_MIN / 8, 4.9e-324, -1e-300, -1e3, 1e-300, DBL_MAX, 1e300};
      return tiny[static_cast<std::size_t>(U(rng) * 10) % 10];
    };
    for (int trial = 0; trial < 1000; ++trial) {
      const double area = trial % 3 == 0 ? 1.0 : trial % 3 == 1 ? 0.37 : 1e-3;
      const double sg = sigma();
      Pair p(*A, *B, area, sg * area, shear(ratio(), sg * area));
      for (int k = 0; k < 12; ++k) {
        const double x = U(rng);
        if (x < 0.25) {  // the host overwrites the forces
          const double s2 = sigma();
          p.host_sets(s2 * area, shear(ratio(), s2 * area));
        } else if (x < 0.27) {  // nonfinite: both throw the same
          const double bad[] = {std::nan(""), HUGE_VAL, -HUGE_VAL};
          p.host_sets(U(rng) < 0.5 ? bad[k % 3] : 1e4, DVect3(U(rng) < 0.5 ? bad[k % 3] : -1.0, 0.0, 0.0));
        }
        DVect3 ds(0.0, 0.0, 0.0);
        double dn = 0.0;
        const double y = U(rng);
        if (y > 0.2) ds = DVect3(1e-6 * (U(rng) - 0.3), 1e-6 * (U(rng) - 0.5), 0.0);
        if (y > 0.5) dn = 1e-6 * (U(rng) - 0.7);  // > 0 opens
        std::string what;
        ++calls;
        if (!p.run(ds, dn, what)) {
          if (!differ++) first = "trial " + std::to_string(trial) + " call " + std::to_string(k);
        }
        thrown_calls += !what.empty();
        open += p.a.s.normal_force_ == 0.0 && what.empty();
      }
    }
    check(differ == 0, std::string(set.name) + ": " + std::to_string(calls) + " calls (" +
                           std::to_string(near_line) + " states near the line, " + std::to_string(open) +
                           " ending open, " + std::to_string(thrown_calls) +
                           " refused), the same bits as without the test" + (differ ? "; first differs: " + first : ""));
    check(thrown_calls > 0 && open > 0 && near_line > 500, std::string(set.name) + ": every kind of state met");
    A->destroy();
    B->destroy();
  }
  std::printf("%s\n", failures ? "FAILED" : "all checks passed");
  return failures ? 1 : 0;
}
