// C++ checks of the header-only core: parameters, moduli, eq. 13, the
// integrator with each Runge-Kutta pair, mixed control, drivers, batches.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <vector>

#include "check.hpp"
#include "infilljoint/infilljoint.hpp"

using namespace infilljoint;

namespace {

double closed_form(double u, double N = 20.0) { return std::pow(2.0 * N * u / 3.0, 1.5); }

void test_parameters() {
  Parameters p;
  CHECK(validate(p) == Status::ok);
  CHECK(parameter_count == 24);
  for (const auto &f : parameter_fields) {
    CHECK(find_parameter(f.name) == &f);
    Parameters q = p;
    q.*(f.member) = std::nan("");
    const char *field = nullptr, *rule = nullptr;
    CHECK(validate(q, &field, &rule) == Status::invalid_parameter);
    CHECK(field && std::strcmp(field, f.name) == 0);
    CHECK(rule != nullptr);
  }
  CHECK(find_parameter("nope") == nullptr && find_parameter(nullptr) == nullptr);
  Parameters q = p;
  q.phi_c_deg = 29.0;
  const char *field = nullptr;
  CHECK(validate(q, &field) == Status::invalid_parameter && std::strcmp(field, "phi_c_deg") == 0);
  q = p;
  q.N_gamma0 = -1;
  CHECK(validate(q, &field) == Status::invalid_parameter && std::strcmp(field, "N_gamma0") == 0);
  // Model::set keeps the previous parameters on failure
  Model m;
  Parameters r = p;
  r.N_u0 = 30;
  CHECK(m.set(r) == Status::ok && m.p.N_u0 == 30);
  r.sigma_ref = 0;
  CHECK(m.set(r) == Status::invalid_parameter && m.p.sigma_ref == 1.0 && m.p.N_u0 == 30);
  const Parameters s = p.scaled(1e6, 1e-3);
  CHECK_CLOSE(s.N_u0, 2e10, 1e-15, 0);
  CHECK(s.sigma_ref == 1e6 && s.phi_deg == 29.0 && s.normal_exponent == p.normal_exponent);
}

// The parameter table drives validate(): each finite end of a row's valid
// range is refused just outside (naming the row, with the range's rule) and
// accepted at a closed end; the defaults and the calibration boxes lie
// inside the valid ranges; scaled() scales by each row's unit.
void test_parameter_table() {
  const Parameters p;
  CHECK(phi_cap_decades == std::log10(1.0 + phi_sigma_cap));
  for (std::size_t i = 0; i < parameter_count; ++i) {
    const ParameterField &f = parameter_fields[i];
    CHECK(f.valid.contains(f.default_value()));
    if (f.fit_span > 0.0) {
      CHECK(f.fit_span > 1.0);
    } else {
      CHECK(f.fit.lower < f.fit.upper && f.fit.lower >= f.valid.lower && f.fit.upper <= f.valid.upper);
      CHECK(f.valid.contains(0.5 * (f.fit.lower + f.fit.upper)));
    }
    for (int end = 0; end < 2; ++end) {
      const double b = end == 0 ? f.valid.lower : f.valid.upper;
      if (!std::isfinite(b)) continue;
      const bool open_end = end == 0 ? f.valid.lower_open : f.valid.upper_open;
      Parameters q = p;
      q.*(f.member) = open_end ? b : std::nextafter(b, end == 0 ? -1e300 : 1e300);
      const char *field = nullptr, *rule = nullptr;
      CHECK(validate(q, &field, &rule) == Status::invalid_parameter);
      CHECK(field && std::strcmp(field, f.name) == 0);
      CHECK(rule && std::strcmp(rule, detail::range_rule(i)) == 0);
    }
  }
  {
    const char *field = nullptr, *rule = nullptr;
    Parameters q = p;
    q.phi_deg = 90.0;
    CHECK(validate(q, &field, &rule) == Status::invalid_parameter && std::strcmp(rule, "must lie in (0, 90) deg") == 0);
    q = p;
    q.line_dilatancy = 2.0;  // a closed end is accepted
    CHECK(validate(q) == Status::ok);
    q.line_dilatancy = 2.5;
    CHECK(validate(q, &field, &rule) == Status::invalid_parameter && std::strcmp(rule, "must lie in [0, 2]") == 0);
    q = p;
    q.N_gamma0 = 0.0;
    CHECK(validate(q, &field, &rule) == Status::invalid_parameter && std::strcmp(rule, "must be > 0") == 0);
  }
  const Parameters s = p.scaled(3.0, 0.5);
  for (const auto &f : parameter_fields) {
    const double k = f.dim == Dimension::stiffness ? 6.0 : f.dim == Dimension::stress ? 3.0
                   : f.dim == Dimension::length ? 0.5 : 1.0;
    CHECK(s.*(f.member) == p.*(f.member) * k);
  }
  CHECK(find_parameter("N_u0")->si_factor() == 1e9 && find_parameter("sigma_ref")->si_factor() == 1e6 &&
        find_parameter("dilatancy_slide")->si_factor() == 1e-3 && find_parameter("phi_deg")->si_factor() == 1.0);
  CHECK(std::strcmp(find_parameter("N_u0")->si_unit(), "Pa/m") == 0 &&
        std::strcmp(find_parameter("dilatancy_slide")->unit(), "length") == 0);
}

void test_moduli() {
  Model m;
  const double t = m.t, tc = m.tc;
  CHECK_CLOSE(m.normal_stiffness(0.0), 20.0, 1e-14, 0);
  CHECK_CLOSE(m.normal_stiffness(t), 8.0, 1e-14, 0);
  CHECK(m.hardening(0.0) == 0.0);
  CHECK_CLOSE(m.hardening(t), 1.0, 1e-15, 0);
  // zones and the calibration paths of eq. 13, at several states
  const double sigmas[] = {1e-4, 0.5, 1.0, 8.0, 27.0};
  for (double sigma : sigmas) {
    const double xs[] = {0.0, 0.5 * tc, 0.5 * (tc + t), t};
    for (double x : xs) {
      for (double o : {1.0, -1.0}) {
        const double tau = o * x * sigma;
        const ModuliPair P = moduli(m, tau, sigma);
        const double h = 1e-3;
        // du = 0: dgamma > 0 and < 0
        Vector2 r = increment(m, tau, sigma, h, 0.0);
        const bool tau_zero = tau == 0.0;
        // physical moduli: dgamma > 0 uses column 0 of P+ (the mirrored one for tau < 0)
        CHECK_CLOSE(r(0), P.plus(0, 0) * h, 1e-13, 1e-16);
        CHECK_CLOSE(r(1), P.plus(1, 0) * h, 1e-13, 1e-16);
        r = increment(m, tau, sigma, -h, 0.0);
        if (!tau_zero) {  // at tau = 0 shearing either way is loading
          CHECK_CLOSE(r(0), -P.minus(0, 0) * h, 1e-13, 1e-16);
          CHECK_CLOSE(r(1), -P.minus(1, 0) * h, 1e-13, 1e-16);
        }
        r = increment(m, tau, sigma, 0.0, h);
        CHECK_CLOSE(r(0), P.plus(0, 1) * h, 1e-13, 1e-16);
        CHECK_CLOSE(r(1), P.plus(1, 1) * h, 1e-13, 1e-16);
        r = increment(m, tau, sigma, 0.0, -h);
        CHECK_CLOSE(r(0), -P.minus(0, 1) * h, 1e-13, 1e-16);
        CHECK_CLOSE(r(1), -P.minus(1, 1) * h, 1e-13, 1e-16);
        // zone values of eqs. 22-23 (oriented)
        const ModuliPair Q = oriented_moduli(m, m.zone_of(x), x);
        if (x < tc) CHECK(Q.plus(1, 0) == -2.4 && Q.minus(1, 0) == -2.4);
        else if (x < t) CHECK(Q.plus(1, 0) == 3.4 && Q.minus(1, 0) == 3.5 * 3.4);
        else CHECK(Q.plus(1, 0) == 0.0 && Q.plus(0, 0) == 0.0);
        CHECK(Q.minus(0, 0) == 3.8);
        CHECK_CLOSE(Q.minus(1, 1), 2.7 * Q.plus(1, 1), 1e-15, 0);
      }
    }
  }
  // rate independence of eq. 13
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int i = 0; i < 200; ++i) {
    const double sigma = 10 * (U(rng) + 1), tau = U(rng) * t * sigma;
    const double dg = U(rng), du = U(rng), lam = std::exp(5 * U(rng));
    const Vector2 a = increment(m, tau, sigma, lam * dg, lam * du), b = lam * increment(m, tau, sigma, dg, du);
    CHECK_CLOSE(a(0), b(0), 1e-13, 1e-14 * b.norm());
    CHECK_CLOSE(a(1), b(1), 1e-13, 1e-14 * b.norm());
    // mirror
    const Vector2 c = increment(m, -tau, sigma, -dg, du);
    CHECK_CLOSE(c(0), -increment(m, tau, sigma, dg, du)(0), 1e-14, 1e-300);
  }
}

template <class Tableau>
void test_ctd_closed_form(const char *name) {
  Model m;
  double worst = 0;
  for (double u = 0.01; u <= 0.58 + 1e-12; u += 0.01) {
    State s;
    CHECK(step<Tableau>(m, s, 0.0, u, 1e-10) == Status::ok);
    worst = std::max(worst, std::fabs(s.sigma / closed_form(u) - 1));
  }
  State s;
  for (int i = 0; i < 58; ++i) {
    CHECK(step<Tableau>(m, s, 0.0, 0.01, 1e-8) == Status::ok);
    worst = std::max(worst, std::fabs(s.sigma / closed_form(s.u) - 1));
  }
  std::printf("%s: CTD closed form max rel err %.2e\n", name, worst);
  CHECK(worst <= 1e-9);
}

// Each pair converges on a CND path with a switch at tan(phi_c); reference:
// Dormand-Prince at tol 1e-12.
template <class Tableau>
void test_pair_converges(const char *name) {
  Model m;
  State ref;
  ref.sigma = 5.0;
  CHECK(step<DormandPrince54>(m, ref, 1.5, 0.0, 1e-12) == Status::ok);
  double prev = 1e300;
  std::printf("%s: CND 1.5 mm from sigma0 = 5, error at tol", name);
  for (double tol : {1e-4, 1e-6, 1e-8}) {
    State s;
    s.sigma = 5.0;
    StepStats st;
    CHECK(step<Tableau>(m, s, 1.5, 0.0, tol, &st) == Status::ok);
    const double e = std::max(std::fabs(s.tau - ref.tau), std::fabs(s.sigma - ref.sigma));
    std::printf("  %g: %.1e (%ld steps)", tol, e, st.substeps);
    CHECK(e <= 20 * tol * (1 + ref.sigma));
    CHECK(e < prev || e < 1e-11);
    prev = e;
  }
  std::printf("\n");
}

template <class Tableau>
void test_splitting(const char *name) {
  Model m;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(0, 1);
  double worst = 0;
  const double tol = 1e-8;
  for (int k = 0; k < 60; ++k) {
    State a;
    a.sigma = k % 5 == 0 ? 0.0 : 20 * U(rng);
    a.tau = (2 * U(rng) - 1) * m.t * a.sigma;
    const double ang = 2 * pi * U(rng), mag = std::pow(10.0, -3 * U(rng));
    const double dg = mag * std::cos(ang), du = 0.1 * mag * std::sin(ang);
    State b = a;
    CHECK(step<Tableau>(m, a, dg, du, tol) == Status::ok);
    for (int i = 0; i < 1000; ++i) CHECK(step<Tableau>(m, b, dg / 1000, du / 1000, tol) == Status::ok);
    const double d = std::max(std::fabs(a.tau - b.tau) / (1 + std::fabs(a.tau)),
                              std::fabs(a.sigma - b.sigma) / (1 + std::fabs(a.sigma))) / tol;
    worst = std::max(worst, d);
    // admissible after every step
    CHECK(a.sigma >= 0 && std::fabs(a.tau) <= m.t * a.sigma * (1 + 1e-12));
  }
  std::printf("%s: step splitting max discrepancy %.2f tol\n", name, worst);
  CHECK(worst <= 10.0);
}

void test_mixed_control_and_drive() {
  Model m;
  // CNL: sigma held; CNS: sigma = sigma0 - K (u - u0)
  for (double K : {0.0, 10.0}) {
    State s;
    s.sigma = 5.0;
    Path path;
    CHECK(drive(m, s, {Leg::cns(2.0, K)}, 100, 1e-10, path) == Status::ok);
    CHECK(path.size() == 101);
    for (std::size_t i = 0; i < path.size(); ++i)
      CHECK_CLOSE(path.sigma[i], 5.0 - K * path.u[i], 0, 1e-9 * 5.0);
    for (std::size_t i = 1; i < path.size(); ++i) CHECK(path.tau[i] >= path.tau[i - 1] - 1e-12);
  }
  // CTD(sigma) and reversal
  State s;
  Path path;
  CHECK(drive(m, s, {Leg::ctd_sigma(10.0), Leg::ctd_sigma(2.0), Leg::cnd(1.0), Leg::cnd(-1.0)}, 20, 1e-10, path) ==
        Status::ok);
  CHECK_CLOSE(path.sigma[20], 10.0, 1e-12, 0);
  CHECK_CLOSE(path.sigma[40], 2.0, 1e-12, 0);
  CHECK_CLOSE(path.gamma.back(), -1.0, 1e-14, 1e-14);
  // bad legs
  State v;
  CHECK(drive(m, v, {Leg::ctd_sigma(-1.0)}, 10, 1e-8, path) == Status::invalid_leg);
  CHECK(drive(m, v, {Leg::cnd(std::nan(""))}, 10, 1e-8, path) == Status::non_finite_input);
  CHECK(drive(m, v, {Leg::condition(1.0, 0, 0, 1, 0)}, 10, 1e-8, path) == Status::invalid_leg);
  CHECK(drive(m, v, {Leg::cnd(1.0)}, 0, 1e-8, path) == Status::invalid_leg);
}

void test_errors_leave_state() {
  Model m;
  State s;
  s.sigma = 3.0;
  s.tau = 0.5;
  CHECK(step(m, s, 0.1, 0.01) == Status::ok);
  const State keep = s;
  auto same = [&](const State &a) { return std::memcmp(&a, &keep, sizeof(State)) == 0; };
  CHECK(step(m, s, std::nan(""), 0.0) == Status::non_finite_input && same(s));
  CHECK(step(m, s, 0.0, HUGE_VAL) == Status::non_finite_input && same(s));
  CHECK(step(m, s, 0.1, 0.0, 0.0) == Status::invalid_tolerance && same(s));
  CHECK(step(m, s, 0.1, 0.0, 1.0) == Status::invalid_tolerance && same(s));
  CHECK(step(m, s, 0.1, 0.0, std::nan("")) == Status::non_finite_input && same(s));
  State bad = s;
  bad.tau = 10.0;
  const State keep_bad = bad;
  CHECK(step(m, bad, 0.1, 0.0) == Status::invalid_state && std::memcmp(&bad, &keep_bad, sizeof(State)) == 0);
  // the substep budget: a failure leaves the state unchanged
  StepOptions opt;
  opt.tol = 1e-12;
  opt.max_substeps = 2;
  State t = keep;
  CHECK(advance(m, t, Control::straight(5.0, 0.3), opt) == Status::too_many_substeps && same(t));
  CHECK(std::strcmp(status_message(-7), status_message(Status::too_many_substeps)) == 0);
  CHECK(std::strcmp(status_message(-42), "unknown status code") == 0);
}

void test_batches() {
  Model m;
  const std::size_t n = 6;
  std::vector<State> st(n);
  std::vector<double> dg = {0.1, 0.0, std::nan(""), -0.05, 0.2, 0.0}, du = {0.0, 0.05, 0.0, 0.001, -0.01, 0.0};
  for (std::size_t i = 0; i < n; ++i) st[i].sigma = 1.0 + i;
  std::vector<State> ref = st;
  std::vector<int> status(n, 99);
  CHECK(step_batch(m, n, st.data(), dg.data(), du.data(), 1e-9, status.data()) == Status::non_finite_input);
  for (std::size_t i = 0; i < n; ++i) {
    if (i == 2) {
      CHECK(status[i] == -2 && std::memcmp(&st[i], &ref[i], sizeof(State)) == 0);
      continue;
    }
    CHECK(status[i] == 0);
    State one = ref[i];
    if (dg[i] != 0 || du[i] != 0) CHECK(step(m, one, dg[i], du[i], 1e-9) == Status::ok);
    CHECK(std::memcmp(&one, &st[i], sizeof(State)) == 0);
  }
  // structure of arrays
  std::vector<double> tau(n, 0.0), sigma(n), u(n, 0.0), gamma(n, 0.0), opening(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) sigma[i] = 1.0 + i;
  CHECK(step_batch(m, n, tau.data(), sigma.data(), u.data(), gamma.data(), opening.data(), dg.data(), du.data(),
                   1e-9, status.data()) == Status::non_finite_input);
  for (std::size_t i = 0; i < n; ++i) {
    if (i == 2) { CHECK(status[i] == -2 && sigma[i] == 3.0); continue; }
    CHECK(tau[i] == st[i].tau && sigma[i] == st[i].sigma && u[i] == st[i].u && gamma[i] == st[i].gamma);
  }
}

void test_opening() {
  Model m;
  State s;
  CHECK(step(m, s, 0.0, 0.35, 1e-10) == Status::ok);
  const double k = 2.0 * 2.7 * 20.0 / 3.0, u0 = 0.35 - std::pow(s.sigma, 2.0 / 3.0) / k;
  CHECK(step(m, s, 0.0, -0.3, 1e-10) == Status::ok);
  CHECK(s.sigma == 0.0 && s.tau == 0.0 && (s.flags & flag_open));
  CHECK_CLOSE(s.opening, u0 - 0.05, 1e-9, 0);
  CHECK(step(m, s, 0.0, (u0 - s.u) + 0.07, 1e-10) == Status::ok);
  CHECK_CLOSE(s.sigma, closed_form(0.07), 1e-9, 0);
  CHECK(s.opening == 0.0 && !(s.flags & flag_open));
}

}  // namespace

int main() {
  test_parameters();
  test_parameter_table();
  test_moduli();
  test_ctd_closed_form<DormandPrince54>("DormandPrince54");
  test_ctd_closed_form<BogackiShampine32>("BogackiShampine32");
  test_ctd_closed_form<HeunEuler21>("HeunEuler21");
  test_pair_converges<DormandPrince54>("DormandPrince54");
  test_pair_converges<BogackiShampine32>("BogackiShampine32");
  test_pair_converges<HeunEuler21>("HeunEuler21");
  test_splitting<DormandPrince54>("DormandPrince54");
  test_splitting<BogackiShampine32>("BogackiShampine32");
  test_mixed_control_and_drive();
  test_errors_leave_state();
  test_batches();
  test_opening();
  return CHECK_REPORT();
}
