// The explicit fast path in 2D and 3D (explicit.hpp, explicit_contact.hpp):
// accepted results against converged scalar steps, the fallback identical to
// the scalar step, one contact per call identical to the batch, structure of
// arrays identical to arrays of states, a fixed shear direction in 3D equal
// to the 2D relation, and the substeps of larger increments.
#include <infilljoint/infilljoint.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <type_traits>
#include <vector>

#include "check.hpp"

namespace ij = infilljoint;

namespace {

bool same(const void *a, const void *b, std::size_t n) { return std::memcmp(a, b, n) == 0; }

// Contacts inside the domain (sigma 0.5-20 MPa, |tau|/sigma up to 0.95
// tan(phi), tau in a random direction), increments of size mag/10..mag in
// random 3D directions, every 7th along tau, every 11th pure normal.
struct Contacts3 {
  std::vector<ij::State3D> s;
  std::vector<double> d1, d2, dn;
  Contacts3(const ij::Model &m, std::size_t n, double mag, unsigned seed) : s(n), d1(n), d2(n), dn(n) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    for (std::size_t i = 0; i < n; ++i) {
      const double sg = 0.5 * std::pow(40.0, U(rng)), T = 0.95 * m.t * U(rng) * sg, a = 2 * ij::pi * U(rng);
      s[i].sigma = sg; s[i].tau1 = T * std::cos(a); s[i].tau2 = T * std::sin(a); s[i].u = 0.1 * U(rng);
      const double r = mag * std::pow(10.0, -U(rng)), b = 2 * ij::pi * U(rng), c = 2 * ij::pi * U(rng);
      d1[i] = r * std::cos(b) * std::cos(c); d2[i] = r * std::sin(b) * std::cos(c); dn[i] = r * std::sin(c);
      if (i % 7 == 0) { d1[i] = r * std::cos(a) * std::cos(c); d2[i] = r * std::sin(a) * std::cos(c); }
      if (i % 11 == 0) { d1[i] = d2[i] = 0.0; }
    }
  }
};

// Relative error of a against the reference r in the integrator's mixed
// norm (stress floor sigma_ref), in units of tol.
double err3(const ij::Model &m, const ij::State3D &a, const ij::State3D &r, double tol) {
  const double ss = m.stress_scale, ls = m.length_scale;
  return std::max({std::hypot(a.tau1 - r.tau1, a.tau2 - r.tau2) / (ss + std::hypot(r.tau1, r.tau2)),
                   std::fabs(a.sigma - r.sigma) / (ss + r.sigma), std::fabs(a.u - r.u) / (ls + std::fabs(r.u))}) /
         tol;
}

// 3D: taken contacts within tol of step3d at tol 1e-12; refused ones (run
// without substepping: left unchanged) bit-for-bit the scalar step3d; one
// contact per call bit-for-bit the batch; structure of arrays the same as
// arrays of states.
void test_3d(double mag, double tol) {
  ij::Model m;
  const std::size_t n = 4000;
  Contacts3 c(m, n, mag, 11);
  std::vector<ij::State3D> batch = c.s, alone = c.s, plain = c.s;
  std::vector<int> st(n), st_plain(n);
  ij::BatchStats bs;
  CHECK(ij::explicit_batch3d(m, n, batch.data(), c.d1.data(), c.d2.data(), c.dn.data(), tol, st.data(), &bs) ==
        ij::Status::ok);
  // one step only, no substeps, no scalar step: which contacts the one step takes
  ij::explicit_batch3d<ij::BatchOptions<true, false>>(m, n, plain.data(), c.d1.data(), c.d2.data(), c.dn.data(), tol,
                                                      st_plain.data());
  double worst_fast = 0.0;
  std::size_t n_fast = 0, n_scalar = 0, n_alone = 0;
  for (std::size_t i = 0; i < n; ++i) {
    CHECK(ij::explicit_step3d(m, alone[i], c.d1[i], c.d2[i], c.dn[i], tol) == ij::Status::ok);
    n_alone += same(&alone[i], &batch[i], sizeof batch[i]) ? 1 : 0;
    ij::State3D ref = c.s[i], scalar = c.s[i];
    CHECK(ij::step3d(m, ref, c.d1[i], c.d2[i], c.dn[i], 1e-12) == ij::Status::ok);
    CHECK(ij::step3d(m, scalar, c.d1[i], c.d2[i], c.dn[i], tol) == ij::Status::ok);
    if (same(&batch[i], &scalar, sizeof scalar)) {
      ++n_scalar;
      continue;
    }
    ++n_fast;
    worst_fast = std::max(worst_fast, err3(m, batch[i], ref, tol));
  }
  // a contact the whole fast path refused is the scalar step's, bit for bit
  std::size_t refused_all = 0, refused_all_same = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (st_plain[i] == 0) continue;
    double J[4];
    ij::State3D t = c.s[i];
    using O = ij::BatchOptions<>;
    const ij::ExplicitConstants &k = m.explicit_constants;
    auto sub = [&](auto M) {
      return ij::detail::explicit_substeps<O, true, decltype(M)::value>(k, tol, t.tau1, t.tau2, t.sigma, t.u, t.gamma1,
                                                                         t.gamma2, 0.0, c.d1[i], c.d2[i], c.dn[i], J);
    };
    ij::detail::ContactCode r = sub(std::integral_constant<int, 1>{});
    const bool rescue = r >= ij::detail::contact_split2;
    if (r == ij::detail::contact_split2) r = sub(std::integral_constant<int, 2>{});
    else if (r == ij::detail::contact_split4) r = sub(std::integral_constant<int, 4>{});
    else if (r == ij::detail::contact_split8) r = sub(std::integral_constant<int, 8>{});
    else if (r == ij::detail::contact_split16) r = sub(std::integral_constant<int, 16>{});
    if (rescue && r != 0) r = sub(std::integral_constant<int, 64>{});
    if (r == 0) continue;
    ++refused_all;
    ij::State3D scalar = c.s[i];
    ij::step3d(m, scalar, c.d1[i], c.d2[i], c.dn[i], tol);
    refused_all_same += same(&scalar, &batch[i], sizeof scalar) ? 1 : 0;
  }
  std::printf("3D, increments %g mm, tol %g: %zu fast (worst %.3g tol against step3d at 1e-12), %zu scalar, "
              "%zu substepped, %zu refused by all fast steps\n",
              mag, tol, n_fast, worst_fast, n_scalar, bs.substepped, refused_all);
  CHECK(worst_fast <= 1.0);
  CHECK(n_fast > n / 2);
  CHECK(refused_all_same == refused_all);
  CHECK(n_alone == n);
  // structure of arrays: the same bits
  std::vector<double> t1(n), t2(n), sg(n), u(n), g1(n), g2(n), op(n);
  for (std::size_t i = 0; i < n; ++i) {
    t1[i] = c.s[i].tau1; t2[i] = c.s[i].tau2; sg[i] = c.s[i].sigma; u[i] = c.s[i].u;
    g1[i] = c.s[i].gamma1; g2[i] = c.s[i].gamma2; op[i] = c.s[i].opening;
  }
  CHECK(ij::step3d_batch(m, n, t1.data(), t2.data(), sg.data(), u.data(), g1.data(), g2.data(), op.data(),
                         c.d1.data(), c.d2.data(), c.dn.data(), tol, nullptr) == ij::Status::ok);
  std::size_t soa_same = 0;
  for (std::size_t i = 0; i < n; ++i)
    soa_same += (t1[i] == batch[i].tau1 && t2[i] == batch[i].tau2 && sg[i] == batch[i].sigma && u[i] == batch[i].u &&
                 g1[i] == batch[i].gamma1 && g2[i] == batch[i].gamma2)
                    ? 1
                    : 0;
  CHECK(soa_same == n);
}

// Special states and bad inputs: the 3D batch gives what step3d gives, bit
// for bit, code for code, and a failing contact keeps its state.
void test_3d_special() {
  ij::Model m;
  std::vector<ij::State3D> s(8);
  s[0].sigma = 0.0;                                               // apex
  s[1].opening = 0.01;                                            // open
  s[2].sigma = 2.0; s[2].tau1 = m.t * 2.0 * 0.6; s[2].tau2 = m.t * 2.0 * 0.8;  // on the line
  s[3].sigma = 2.0; s[3].tau1 = 0.3;                              // large increment
  s[4].sigma = 2.0; s[4].tau1 = 0.3;                              // NaN increment
  s[5].sigma = -1.0;                                              // invalid state
  s[6].sigma = 1e-300;                                            // tiny sigma
  s[7].sigma = 3.0; s[7].tau1 = 0.5 * m.tc * 3.0;                 // normal only
  const std::vector<double> d1 = {1e-4, 1e-4, 2e-5, 0.3, std::nan(""), 1e-5, 1e-5, 0.0};
  const std::vector<double> d2 = {0.0, 1e-4, -3e-5, 0.1, 0.0, 0.0, 1e-6, 0.0};
  const std::vector<double> dn = {1e-4, 0.0, 0.0, 0.05, 0.0, 0.0, 1e-5, -1e-5};
  std::vector<ij::State3D> b = s;
  std::vector<int> st(s.size());
  ij::step3d_batch(m, s.size(), b.data(), d1.data(), d2.data(), dn.data(), 1e-8, st.data());
  for (std::size_t i = 0; i < s.size(); ++i) {
    ij::State3D r = s[i];
    const ij::Status code = ij::step3d(m, r, d1[i], d2[i], dn[i], 1e-8);
    CHECK(st[i] == static_cast<int>(code));
    if (i == 7) continue;  // a normal-only increment inside the domain is explicit
    CHECK(same(&r, &b[i], sizeof r));
  }
  CHECK(st[4] == static_cast<int>(ij::Status::non_finite_input) && same(&b[4], &s[4], sizeof s[4]));
  CHECK(st[5] == static_cast<int>(ij::Status::invalid_state) && same(&b[5], &s[5], sizeof s[5]));
  CHECK(ij::step3d_batch(m, 1, b.data(), d1.data(), d2.data(), dn.data(), 0.0, nullptr) ==
        ij::Status::invalid_tolerance);
}

// A fixed shear direction: the 3D path is the 2D relation (tau along e),
// along a whole path of explicit-size increments, to 1e-12.
void test_fixed_direction() {
  ij::Model m;
  const double angle = 0.7, c = std::cos(angle), s = std::sin(angle);
  ij::State two;
  two.sigma = 1.5; two.tau = 0.2;
  ij::State3D three;
  three.sigma = two.sigma; three.tau1 = c * two.tau; three.tau2 = s * two.tau;
  double worst = 0.0, worst_perp = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const double g = (k / 500) % 2 == 0 ? 4e-4 : -3e-4, du = 1e-4 * std::sin(0.01 * k);
    CHECK(ij::step_batch(m, 1, &two, &g, &du, 1e-6, nullptr) == ij::Status::ok);
    const double g1 = c * g, g2 = s * g;
    CHECK(ij::step3d_batch(m, 1, &three, &g1, &g2, &du, 1e-6, nullptr) == ij::Status::ok);
    const double along = c * three.tau1 + s * three.tau2, perp = -s * three.tau1 + c * three.tau2;
    worst = std::max({worst, std::fabs(along - two.tau) / (1.0 + std::fabs(two.tau)),
                      std::fabs(three.sigma - two.sigma) / (1.0 + two.sigma), std::fabs(three.u - two.u)});
    worst_perp = std::max(worst_perp, std::fabs(perp));
  }
  std::printf("fixed direction, 2000 increments: 3D - 2D %.3g (relative), across %.3g MPa\n", worst, worst_perp);
  CHECK(worst <= 1e-12);
  CHECK(worst_perp <= 1e-12);
}

// 2D: one contact per call is the batch, bit for bit; the substeps of larger
// increments stay within tol of a converged step and cut the fallbacks.
void test_2d_and_substeps() {
  ij::Model m;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const std::size_t n = 4000;
  for (double mag : {1e-5, 1e-3}) {
    std::vector<ij::State> s(n);
    std::vector<double> dg(n), du(n);
    for (std::size_t i = 0; i < n; ++i) {
      s[i].sigma = 0.5 * std::pow(40.0, U(rng));
      s[i].tau = (U(rng) < 0.5 ? -1 : 1) * 0.95 * m.t * U(rng) * s[i].sigma;
      const double a = 2 * ij::pi * U(rng), r = mag * std::pow(10.0, -U(rng));
      dg[i] = r * std::cos(a); du[i] = r * std::sin(a);
    }
    std::vector<ij::State> b = s, alone = s, one_only = s;
    ij::BatchStats bs, bs1;
    ij::explicit_batch(m, n, b.data(), dg.data(), du.data(), 1e-6, nullptr, &bs);
    ij::explicit_batch<ij::BatchOptions<true, false>>(m, n, one_only.data(), dg.data(), du.data(), 1e-6, nullptr, &bs1);
    std::size_t n_same = 0;
    double worst = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      ij::explicit_step(m, alone[i], dg[i], du[i], 1e-6);
      n_same += same(&alone[i], &b[i], sizeof b[i]) ? 1 : 0;
      ij::State ref = s[i], scalar = s[i];
      ij::step(m, ref, dg[i], du[i], 1e-13);
      ij::step(m, scalar, dg[i], du[i], 1e-6);
      if (same(&scalar, &b[i], sizeof scalar)) continue;
      worst = std::max(worst, std::max(std::fabs(b[i].tau - ref.tau) / (1.0 + std::fabs(ref.tau)),
                                       std::fabs(b[i].sigma - ref.sigma) / (1.0 + ref.sigma)) / 1e-6);
    }
    std::printf("2D, increments %g mm: fallbacks %zu with substeps, %zu without; substepped %zu; worst fast %.3g tol\n",
                mag, bs.fallbacks, bs1.fallbacks, bs.substepped, worst);
    CHECK(n_same == n);
    CHECK(worst <= 1.0);
    CHECK(bs.fallbacks <= bs1.fallbacks);
    if (mag >= 1e-3) CHECK(bs.substepped > 0 && 10 * bs.fallbacks < bs1.fallbacks);
  }
}

// A zero increment in one call (ij_step, ij_step3d) skips the integrator
// where detail::zero_increment says it may: there the same status and bits
// as the scalar step, for states from sigma 1e-300 to 1e300 MPa, |tau| from
// 0 to the line (and a rounding past it), -0 fields and increments, normal
// exponents up to near 1 (the scalar step's sigma^(1-n) round trip).
void test_zero_increments() {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double near_line[] = {0.0, 0.5, 1.0 - 1e-9, 1.0 - 1e-11, 1.0 - 1e-13, 1.0 - 1e-16, 1.0, 1.0 + 1e-13};
  std::size_t n = 0, n_short = 0, n_same = 0;
  for (double ne : {1e-3, 1.0 / 3.0, 0.9, 1.0 - 1e-9}) {
    ij::Model m;
    ij::Parameters p = m.p;
    p.normal_exponent = ne;
    CHECK(m.set(p) == ij::Status::ok);
    for (int i = 0; i < 4000; ++i) {
      const double sg = i % 13 == 0 ? std::pow(10.0, -300.0 + 600.0 * U(rng)) : 0.5 * std::pow(40.0, U(rng));
      const double x = i % 3 == 0 ? near_line[i / 3 % 8] : U(rng), T = x * m.t * sg, a = 2 * ij::pi * U(rng);
      const double z = i % 5 == 0 ? -0.0 : 0.0;
      ij::State s;
      s.tau = (i % 2 ? -1 : 1) * T; s.sigma = sg; s.u = i % 7 == 0 ? -0.0 : U(rng); s.gamma = i % 4 == 0 ? z : U(rng);
      s.flags = 3;
      ij::State3D s3;
      s3.tau1 = T * std::cos(a); s3.tau2 = T * std::sin(a); s3.sigma = sg; s3.u = s.u; s3.gamma1 = s.gamma;
      s3.gamma2 = i % 6 == 0 ? -0.0 : U(rng); s3.flags = 3;
      for (double tol : {1e-6, 0.0}) {
        ij::State a2 = s, b2 = s;
        ij::State3D a3 = s3, b3 = s3;
        n += 2;
        if (ij::detail::zero_increment(m, a2, z, z, tol)) {
          ++n_short;
          n_same += ij::step(m, b2, z, z, tol) == ij::Status::ok && same(&a2, &b2, sizeof a2);
        }
        if (ij::detail::zero_increment(m, a3, z, 0.0, z, tol)) {
          ++n_short;
          n_same += ij::step3d(m, b3, z, 0.0, z, tol) == ij::Status::ok && same(&a3, &b3, sizeof a3);
        }
      }
    }
  }
  std::printf("zero increments: %zu of %zu calls skip the integrator, %zu of them as it, bit for bit\n", n_short, n,
              n_same);
  CHECK(n_short > n / 3);
  CHECK(n_same == n_short);
}

// A state on the Mohr-Coulomb line (tau = t sigma as the integrator tests
// it) sheared forward at constant u slides with its stresses unchanged,
// whatever the last bits of the increment: the explicit path's own test
// (tau times a rounded 1/sigma) once let some increments harden it inward.
void test_on_the_line() {
  ij::Model m;
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::size_t n = 0, n_slid = 0;
  for (int i = 0; i < 200; ++i) {
    const double sg = 0.5 * std::pow(40.0, U(rng)), a = 2 * ij::pi * U(rng), T = m.t * sg;
    double dg = 2e-5 * std::pow(10.0, U(rng));
    for (int k = 0; k < 16; ++k, dg = std::nextafter(dg, 1.0)) {
      ij::State s;
      s.sigma = sg; s.tau = T; s.u = 0.05;
      ij::State3D s3;
      s3.sigma = sg; s3.tau1 = T * std::cos(a); s3.tau2 = T * std::sin(a); s3.u = 0.05;
      const double on3 = std::hypot(s3.tau1, s3.tau2);
      if (!(on3 >= m.t * sg)) continue;  // the rotated tau rounded inside: not on the line
      ij::State one = s, arr = s;
      ij::State3D arr3 = s3;
      const double zero = 0.0, g1 = dg * s3.tau1 / on3, g2 = dg * s3.tau2 / on3;
      CHECK(ij::explicit_step(m, one, dg, 0.0, 1e-6) == ij::Status::ok);
      CHECK(ij::step_batch(m, 1, &arr, &dg, &zero, 1e-6, nullptr) == ij::Status::ok);
      CHECK(ij::step3d_batch(m, 1, &arr3, &g1, &g2, &zero, 1e-6, nullptr) == ij::Status::ok);
      n += 3;
      for (const ij::State *r : {&one, &arr})
        n_slid += (r->flags & ij::flag_sliding) && r->sigma == sg && std::fabs(r->tau - T) <= 1e-15 * T;
      n_slid += (arr3.flags & ij::flag_sliding) && arr3.sigma == sg &&
                std::fabs(std::hypot(arr3.tau1, arr3.tau2) - on3) <= 1e-15 * on3;
    }
  }
  std::printf("on the line, forward shear at constant u: %zu of %zu calls slide with the stresses kept\n", n_slid, n);
  CHECK(n > 3000);
  CHECK(n_slid == n);
}

}  // namespace

int main() {
  test_3d(1e-5, 1e-6);
  test_3d(1e-3, 1e-6);
  test_3d(1e-4, 1e-8);
  test_3d_special();
  test_fixed_direction();
  test_2d_and_substeps();
  test_zero_increments();
  test_on_the_line();
  return CHECK_REPORT();
}
