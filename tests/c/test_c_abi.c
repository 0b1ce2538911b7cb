/* Plain C99 check of the C ABI (links only infilljoint_c): every entry
 * point, its error codes, and that failures leave the state untouched. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "infilljoint.h"

#include "check.h"

static int rel_close(double a, double b, double rel) {
  return fabs(a - b) <= rel * fabs(b);
}

static double closed_form(double u, double N) { return pow(2.0 * N * u / 3.0, 1.5); }

/* All parameter values of a model, in the order of ij_parameter_name. */
static void snapshot(const ij_model *m, double *out) {
  size_t i;
  for (i = 0; i < ij_parameter_count(); ++i) {
    out[i] = NAN;
    ij_model_get(m, ij_parameter_name(i), &out[i]);
  }
}

static void test_failures_keep_model(void) {
  ij_model *m = ij_model_create();
  double before[32], after[32];
  size_t i;
  snapshot(m, before);
  for (i = 0; i < ij_parameter_count(); ++i) {
    const char *name = ij_parameter_name(i);
    CHECK_CODE(ij_model_set(m, name, NAN), IJ_E_PARAMETER);
    CHECK_CODE(ij_model_set(m, name, -INFINITY), IJ_E_PARAMETER);
    CHECK_CODE(ij_model_set(m, name, -1.0), IJ_E_PARAMETER); /* every parameter must be >= 0 */
  }
  CHECK_CODE(ij_model_set(m, "stiffness_decay_base", 1.0), IJ_E_PARAMETER);
  CHECK_CODE(ij_model_set(m, "normal_exponent", 1.0), IJ_E_PARAMETER);
  CHECK_CODE(ij_model_set(m, "no_such_name", 1.0), IJ_E_UNKNOWN_PARAMETER);
  CHECK_CODE(ij_model_scale(m, -1.0, 1.0), IJ_E_PARAMETER);
  CHECK_CODE(ij_model_scale(m, 1.0, INFINITY), IJ_E_PARAMETER);
  snapshot(m, after);
  CHECK(memcmp(before, after, ij_parameter_count() * sizeof(double)) == 0);
  ij_model_destroy(m);
}

static void test_parameters(void) {
  ij_model *m = ij_model_create();
  double v = 0.0;
  size_t i, n = ij_parameter_count();
  CHECK(m != NULL);
  CHECK(n == 24);
  CHECK(ij_parameter_name(n) == NULL);
  for (i = 0; i < n; ++i) {
    const char *name = ij_parameter_name(i);
    CHECK(name != NULL);
    CHECK_CODE(ij_model_get(m, name, &v), IJ_OK);
    CHECK(isfinite(v));
  }
  /* Table 2 defaults */
  CHECK_CODE(ij_model_get(m, "N_u0", &v), IJ_OK); CHECK(v == 20.0);
  CHECK_CODE(ij_model_get(m, "phi_deg", &v), IJ_OK); CHECK(v == 29.0);
  CHECK_CODE(ij_model_get(m, "phi_c_deg", &v), IJ_OK); CHECK(v == 12.0);
  CHECK_CODE(ij_model_get(m, "G_u_max_minus", &v), IJ_OK); CHECK(v == 17.5);
  CHECK_CODE(ij_model_get(m, "normal_unload_ratio", &v), IJ_OK); CHECK(v == 2.7);
  /* set / get */
  CHECK_CODE(ij_model_set(m, "N_u0", 25.0), IJ_OK);
  CHECK_CODE(ij_model_get(m, "N_u0", &v), IJ_OK); CHECK(v == 25.0);
  /* invalid values keep the previous value */
  CHECK_CODE(ij_model_set(m, "N_u0", -1.0), IJ_E_PARAMETER);
  CHECK_CODE(ij_model_set(m, "N_u0", 0.0), IJ_E_PARAMETER);
  CHECK_CODE(ij_model_set(m, "N_u0", NAN), IJ_E_PARAMETER);
  CHECK_CODE(ij_model_set(m, "N_u0", INFINITY), IJ_E_PARAMETER);
  CHECK_CODE(ij_model_get(m, "N_u0", &v), IJ_OK); CHECK(v == 25.0);
  CHECK_CODE(ij_model_set(m, "phi_c_deg", 29.0), IJ_E_PARAMETER); /* phi_c >= phi */
  CHECK_CODE(ij_model_set(m, "phi_deg", 11.0), IJ_E_PARAMETER);   /* phi below phi_c */
  CHECK_CODE(ij_model_set(m, "phi_deg", 90.0), IJ_E_PARAMETER);
  CHECK_CODE(ij_model_get(m, "phi_deg", &v), IJ_OK); CHECK(v == 29.0);
  CHECK_CODE(ij_model_get(m, "phi_c_deg", &v), IJ_OK); CHECK(v == 12.0);
  /* unknown names, NULLs */
  CHECK_CODE(ij_model_set(m, "N_u_0", 1.0), IJ_E_UNKNOWN_PARAMETER);
  CHECK_CODE(ij_model_set(m, "", 1.0), IJ_E_UNKNOWN_PARAMETER);
  CHECK_CODE(ij_model_get(m, "nope", &v), IJ_E_UNKNOWN_PARAMETER);
  CHECK_CODE(ij_model_set(NULL, "N_u0", 1.0), IJ_E_NULL);
  CHECK_CODE(ij_model_set(m, NULL, 1.0), IJ_E_NULL);
  CHECK_CODE(ij_model_get(m, "N_u0", NULL), IJ_E_NULL);
  CHECK_CODE(ij_model_get(NULL, "N_u0", &v), IJ_E_NULL);
  /* scale */
  CHECK_CODE(ij_model_set(m, "N_u0", 20.0), IJ_OK);
  CHECK_CODE(ij_model_scale(m, 0.0, 1.0), IJ_E_PARAMETER);
  CHECK_CODE(ij_model_scale(m, 1.0, -1.0), IJ_E_PARAMETER);
  CHECK_CODE(ij_model_scale(m, NAN, 1.0), IJ_E_PARAMETER); /* one code for a bad parameter */
  CHECK_CODE(ij_model_scale(NULL, 1.0, 1.0), IJ_E_NULL);
  CHECK_CODE(ij_model_get(m, "sigma_ref", &v), IJ_OK); CHECK(v == 1.0);
  CHECK_CODE(ij_model_scale(m, 1e6, 1e-3), IJ_OK);
  CHECK_CODE(ij_model_get(m, "sigma_ref", &v), IJ_OK); CHECK(v == 1e6);
  CHECK_CODE(ij_model_get(m, "N_u0", &v), IJ_OK); CHECK(rel_close(v, 2e10, 1e-15));
  CHECK_CODE(ij_model_get(m, "phi_deg", &v), IJ_OK); CHECK(v == 29.0);
  ij_model_destroy(m);
  ij_model_destroy(NULL); /* allowed */
}

static void test_state_init(void) {
  ij_model *m = ij_model_create();
  ij_state s, keep;
  const double t = tan(29.0 * 3.14159265358979323846 / 180.0);
  memset(&s, 0xAB, sizeof s);
  memcpy(&keep, &s, sizeof s);
  CHECK_CODE(ij_state_init(m, &s, 0.0, -1.0), IJ_E_STATE);
  CHECK_CODE(ij_state_init(m, &s, 1.0, 1.0), IJ_E_STATE);
  CHECK_CODE(ij_state_init(m, &s, NAN, 1.0), IJ_E_NONFINITE);
  CHECK_CODE(ij_state_init(m, &s, 0.0, INFINITY), IJ_E_NONFINITE);
  CHECK_CODE(ij_state_init(NULL, &s, 0.0, 1.0), IJ_E_NULL);
  CHECK_CODE(ij_state_init(m, NULL, 0.0, 1.0), IJ_E_NULL);
  CHECK(memcmp(&s, &keep, sizeof s) == 0);
  CHECK_CODE(ij_state_init(m, &s, 0.5 * t * 3.0, 3.0), IJ_OK);
  CHECK(s.tau == 0.5 * t * 3.0 && s.sigma == 3.0 && s.u == 0.0 && s.gamma == 0.0);
  CHECK(s.opening == 0.0 && s.flags == 0 && s.slide == 0.0);
  CHECK_CODE(ij_state_init(m, &s, -t * 3.0, 3.0), IJ_OK); /* on the line, negative */
  CHECK_CODE(ij_state_init(m, &s, 0.0, 0.0), IJ_OK);      /* virgin */
  ij_model_destroy(m);
}

static void test_step_ctd(void) {
  ij_model *m = ij_model_create();
  ij_state s;
  const double us[4] = {0.07, 0.21, 0.35, 0.58};
  const double paper[4] = {0.90, 4.69, 10.08, 21.5};
  double worst = 0.0, k, s0;
  int i;
  for (i = 0; i < 4; ++i) {
    CHECK_CODE(ij_state_init(m, &s, 0.0, 0.0), IJ_OK);
    CHECK_CODE(ij_step(m, &s, 0.0, us[i], 1e-10), IJ_OK);
    if (fabs(s.sigma / closed_form(us[i], 20.0) - 1.0) > worst) worst = fabs(s.sigma / closed_form(us[i], 20.0) - 1.0);
    CHECK(fabs(s.sigma - paper[i]) <= (i == 3 ? 0.05 : 0.005));
    CHECK(s.tau == 0.0 && s.u == us[i] && s.gamma == 0.0);
  }
  /* many steps */
  CHECK_CODE(ij_state_init(m, &s, 0.0, 0.0), IJ_OK);
  for (i = 1; i <= 58; ++i) {
    CHECK_CODE(ij_step(m, &s, 0.0, 0.01, 1e-8), IJ_OK);
    if (fabs(s.sigma / closed_form(s.u, 20.0) - 1.0) > worst) worst = fabs(s.sigma / closed_form(s.u, 20.0) - 1.0);
  }
  /* unloading with 2.7 N */
  s0 = pow(s.sigma, 2.0 / 3.0);
  k = 2.0 * 2.7 * 20.0 / 3.0;
  CHECK_CODE(ij_step(m, &s, 0.0, -0.1, 1e-10), IJ_OK);
  CHECK(rel_close(s.sigma, pow(s0 - k * 0.1, 1.5), 1e-9));
  printf("C ABI: CTD closed form max rel err %.2e\n", worst);
  CHECK(worst <= 1e-9);
  /* past sigma = 0: opens */
  CHECK_CODE(ij_step(m, &s, 0.0, -0.3, 1e-10), IJ_OK);
  CHECK(s.sigma == 0.0 && s.tau == 0.0 && s.opening > 0.0 && (s.flags & IJ_FLAG_OPEN));
  /* sliding flag */
  CHECK_CODE(ij_state_init(m, &s, tan(29.0 * 3.14159265358979323846 / 180.0) * 2.0, 2.0), IJ_OK);
  CHECK_CODE(ij_step(m, &s, 0.1, 0.0, 1e-9), IJ_OK);
  CHECK((s.flags & IJ_FLAG_SLIDING) != 0);
  ij_model_destroy(m);
}

static void test_step_errors(void) {
  ij_model *m = ij_model_create();
  ij_state s, keep;
  const double bad_tols[5] = {0.0, -1e-8, 1.0, 2.0, NAN};
  int i;
  CHECK_CODE(ij_state_init(m, &s, 0.2, 2.0), IJ_OK);
  CHECK_CODE(ij_step(m, &s, 0.05, 0.01, 1e-8), IJ_OK); /* some history */
  memcpy(&keep, &s, sizeof s);
  CHECK_CODE(ij_step(m, &s, NAN, 0.0, 1e-8), IJ_E_NONFINITE);
  CHECK_CODE(ij_step(m, &s, 0.0, NAN, 1e-8), IJ_E_NONFINITE);
  CHECK_CODE(ij_step(m, &s, INFINITY, 0.0, 1e-8), IJ_E_NONFINITE);
  CHECK_CODE(ij_step(m, &s, 0.0, -INFINITY, 1e-8), IJ_E_NONFINITE);
  CHECK_CODE(ij_step(m, &s, 0.1, 0.0, INFINITY), IJ_E_NONFINITE);
  for (i = 0; i < 4; ++i) CHECK_CODE(ij_step(m, &s, 0.1, 0.0, bad_tols[i]), IJ_E_TOLERANCE);
  CHECK(ij_step(m, &s, 0.1, 0.0, bad_tols[4]) < 0);
  CHECK_CODE(ij_step(NULL, &s, 0.1, 0.0, 1e-8), IJ_E_NULL);
  CHECK_CODE(ij_step(m, NULL, 0.1, 0.0, 1e-8), IJ_E_NULL);
  CHECK(memcmp(&s, &keep, sizeof s) == 0);
  /* an inadmissible state given by the host: rejected and untouched */
  s.tau = 10.0;
  memcpy(&keep, &s, sizeof s);
  CHECK_CODE(ij_step(m, &s, 0.1, 0.0, 1e-8), IJ_E_STATE);
  CHECK(memcmp(&s, &keep, sizeof s) == 0);
  s.tau = 0.0; s.sigma = -1.0;
  memcpy(&keep, &s, sizeof s);
  CHECK_CODE(ij_step(m, &s, 0.1, 0.0, 1e-8), IJ_E_STATE);
  CHECK(memcmp(&s, &keep, sizeof s) == 0);
  s.sigma = NAN;
  memcpy(&keep, &s, sizeof s);
  CHECK_CODE(ij_step(m, &s, 0.1, 0.0, 1e-8), IJ_E_NONFINITE);
  CHECK(memcmp(&s, &keep, sizeof s) == 0);
  s.sigma = 1.0; s.opening = 0.5; /* open but stressed */
  memcpy(&keep, &s, sizeof s);
  CHECK_CODE(ij_step(m, &s, 0.1, 0.0, 1e-8), IJ_E_STATE);
  CHECK(memcmp(&s, &keep, sizeof s) == 0);
  ij_model_destroy(m);
}

static void test_batch(void) {
  enum { N = 5 };
  ij_model *m = ij_model_create();
  ij_state st[N], one, keep_bad;
  double dg[N] = {0.1, 0.02, NAN, -0.05, 0.0};
  double du[N] = {0.0, 0.01, 0.0, -0.001, 0.02};
  int status[N], i;
  for (i = 0; i < N; ++i) CHECK_CODE(ij_state_init(m, &st[i], 0.1 * i, 1.0 + i), IJ_OK);
  memcpy(&keep_bad, &st[2], sizeof keep_bad);
  CHECK_CODE(ij_step_batch(m, N, st, dg, du, 1e-9, status), IJ_E_NONFINITE);
  CHECK(status[0] == IJ_OK && status[1] == IJ_OK && status[2] == IJ_E_NONFINITE);
  CHECK(status[3] == IJ_OK && status[4] == IJ_OK);
  CHECK(memcmp(&st[2], &keep_bad, sizeof keep_bad) == 0);
  for (i = 0; i < N; ++i) {
    if (i == 2) continue;
    CHECK_CODE(ij_state_init(m, &one, 0.1 * i, 1.0 + i), IJ_OK);
    CHECK_CODE(ij_step(m, &one, dg[i], du[i], 1e-9), IJ_OK);
    CHECK(memcmp(&one, &st[i], sizeof one) == 0); /* same as one step */
  }
  /* status may be NULL; n = 0 is fine; NULL arrays are not */
  CHECK_CODE(ij_step_batch(m, 0, NULL, NULL, NULL, 1e-8, NULL), IJ_OK);
  dg[2] = 0.0;
  CHECK_CODE(ij_step_batch(m, N, st, dg, du, 1e-8, NULL), IJ_OK);
  CHECK_CODE(ij_step_batch(NULL, N, st, dg, du, 1e-8, status), IJ_E_NULL);
  CHECK_CODE(ij_step_batch(m, N, NULL, dg, du, 1e-8, status), IJ_E_NULL);
  CHECK_CODE(ij_step_batch(m, N, st, NULL, du, 1e-8, status), IJ_E_NULL);
  CHECK_CODE(ij_step_batch(m, N, st, dg, NULL, 1e-8, status), IJ_E_NULL);
  CHECK_CODE(ij_step_batch(m, N, st, dg, du, 0.0, status), IJ_E_TOLERANCE);
  ij_model_destroy(m);
  /* the batch calls name the instruction set they run on */
  {
    const char *isa = ij_batch_isa();
    CHECK(isa != NULL && (strcmp(isa, "sse2") == 0 || strcmp(isa, "avx2") == 0 || strcmp(isa, "avx512") == 0 ||
                          strcmp(isa, "native") == 0 || strcmp(isa, "portable") == 0));
  }
}

static void test_increment_moduli(void) {
  ij_model *m = ij_model_create();
  double dtau = -7, dsig = -7, plus[4], minus[4];
  CHECK_CODE(ij_increment(m, 0.0, 1.0, 0.1, 0.0, &dtau, &dsig), IJ_OK);
  CHECK(rel_close(dtau, 0.38, 1e-14) && rel_close(dsig, -0.24, 1e-14));
  CHECK_CODE(ij_increment(m, 0.0, 1.0, 0.0, 0.1, &dtau, &dsig), IJ_OK);
  CHECK(dtau == 0.0 && rel_close(dsig, 2.0, 1e-14));
  CHECK_CODE(ij_increment(m, 0.0, 1.0, 0.0, -0.1, &dtau, &dsig), IJ_OK);
  CHECK(rel_close(dsig, -5.4, 1e-14));
  CHECK_CODE(ij_increment(m, 0.0, 1.0, NAN, 0.0, &dtau, &dsig), IJ_E_NONFINITE);
  CHECK_CODE(ij_increment(m, 5.0, 1.0, 0.1, 0.0, &dtau, &dsig), IJ_E_STATE);
  CHECK_CODE(ij_increment(m, 0.0, 1.0, 0.1, 0.0, NULL, &dsig), IJ_E_NULL);
  CHECK_CODE(ij_moduli(m, 0.0, 1.0, plus, minus), IJ_OK);
  CHECK(plus[0] == 3.8 && plus[1] == 0.0 && plus[2] == -2.4 && rel_close(plus[3], 20.0, 1e-15));
  CHECK(minus[0] == 3.8 && minus[2] == -2.4 && rel_close(minus[3], 54.0, 1e-14));
  CHECK_CODE(ij_moduli(m, 0.0, -1.0, plus, minus), IJ_E_STATE);
  CHECK_CODE(ij_moduli(m, 0.0, 1.0, NULL, minus), IJ_E_NULL);
  ij_model_destroy(m);
}

static void test_messages(void) {
#define IJ_CODE(c_name, cpp_name, value, message) c_name,
  const int codes[] = {IJ_STATUS_LIST(IJ_CODE)};
#undef IJ_CODE
  const int n = (int)(sizeof codes / sizeof codes[0]);
  const char *unknown = ij_status_message(-100);
  int i, j;
  char version[32];
  CHECK(unknown != NULL && strlen(unknown) > 0);
  CHECK(ij_status_message(1) != NULL);
  /* the failures 0, -1, ... -11 consecutively (append only), then the warning IJ_W_TOLERANCE = 1 */
  CHECK(n == 13 && codes[n - 2] == IJ_E_UNSUPPORTED && codes[n - 1] == IJ_W_TOLERANCE && IJ_W_TOLERANCE == 1 &&
        IJ_E_ABI == -10 && IJ_E_LEG == -9);
  for (i = 0; i < n; ++i) {
    CHECK(i == n - 1 || codes[i] == -i); /* consecutive, 0 first: append only */
    const char *msg = ij_status_message(codes[i]);
    CHECK(msg != NULL && strlen(msg) > 3);
    CHECK(strcmp(msg, unknown) != 0);
    for (j = 0; j < i; ++j) CHECK(strcmp(msg, ij_status_message(codes[j])) != 0);
  }
  CHECK(strcmp(ij_status_message(IJ_OK), "success") == 0);
  snprintf(version, sizeof version, "%d.%d.%d", IJ_VERSION_MAJOR, IJ_VERSION_MINOR, IJ_VERSION_PATCH);
  CHECK(ij_version() != NULL && strcmp(ij_version(), version) == 0 && strcmp(IJ_VERSION_STRING, version) == 0);
  CHECK(IJ_VERSION_MAJOR == 1); /* the layout of this header's structs */
  CHECK_CODE(ij_abi_check(sizeof(ij_state), sizeof(ij_state3d)), IJ_OK);
  CHECK_CODE(ij_abi_check(sizeof(ij_state) - 8, sizeof(ij_state3d)), IJ_E_ABI);
  CHECK_CODE(ij_abi_check(sizeof(ij_state), 64), IJ_E_ABI); /* the 0.x layout */
  CHECK(sizeof(ij_state) == 56 && sizeof(ij_state3d) == 72);
  CHECK(offsetof(ij_state, slide) == 40 && offsetof(ij_state3d, slide) == 56);
}

/* The 3D functions (moved here from the former examples/plugin_host.cpp). */
static void test_3d(void) {
  ij_model *m = ij_model_create();
  ij_state3d a, c, v[5], w[5];
  const double g1[5] = {1e-2, -2e-2, 0, 3e-3, 1e-1}, g2[5] = {0, 1e-2, -1e-2, 3e-3, -1e-1}, dn[5] = {0, 1e-3, -1e-3, 0, 2e-3};
  int st[5], i, same = 1;
  CHECK_CODE(ij_state3d_init(m, &a, 0.3, 0.4, 1.0), IJ_OK);
  CHECK(a.slide == 0.0 && a.flags == 0);
  CHECK_CODE(ij_state3d_init(m, &c, 0.6, 0.0, 1.0), IJ_E_STATE); /* outside the cone */
  CHECK_CODE(ij_step3d(m, NULL, 0, 0, 0, 1e-8), IJ_E_NULL);
  c = a;
  CHECK_CODE(ij_step3d_cns(m, &c, 1e-2, 0.0, -1.0, 1e-8), IJ_E_LEG);
  CHECK(memcmp(&a, &c, sizeof a) == 0);
  CHECK_CODE(ij_step3d(m, &c, 1e-2, 0.0, NAN, 1e-8), IJ_E_NONFINITE);
  CHECK(memcmp(&a, &c, sizeof a) == 0);
  for (i = 0; i < 5; ++i) v[i] = w[i] = a;
  CHECK_CODE(ij_step3d_batch(m, 5, v, g1, g2, dn, 1e-8, st), IJ_OK);
  for (i = 0; i < 5; ++i) {
    ij_step3d(m, &w[i], g1[i], g2[i], dn[i], 1e-8);
    same = same && memcmp(&v[i], &w[i], sizeof v[i]) == 0 && st[i] == IJ_OK && v[i].slide == 0.0;
  }
  CHECK(same); /* the batch equals ij_step3d per contact; slide stays 0 */
  for (i = 0; i < 3; ++i) { /* a zero increment leaves the state as it was, bit for bit (as the batch) */
    const double t1[3] = {-2.4081442627238836, -2.1725736470625807, 0.07}, t2[3] = {1.2590800348424909, -0.6997850443903725, -0.011},
                 sg[3] = {16.548678904595352, 10.59251809605728, 1.0}; /* sigma moved by an ulp before */
    CHECK_CODE(ij_state3d_init(m, &c, t1[i], t2[i], sg[i]), IJ_OK);
    v[0] = c;
    CHECK_CODE(ij_step3d(m, &c, 0.0, 0.0, 0.0, 1e-8), IJ_OK);
    CHECK(memcmp(&v[0], &c, sizeof c) == 0);
  }
  ij_model_destroy(m);
}

/* ij_state_project / ij_state3d_project: host states brought into the domain. */
static void test_project(void) {
  ij_model *m = ij_model_create();
  const double t = tan(29.0 * 3.14159265358979323846 / 180.0);
  ij_state s, keep;
  ij_state3d q, keep3;
  uint32_t done = 99;
  memset(&s, 0, sizeof s);
  /* inside: unchanged, no bit */
  s.tau = 0.3; s.sigma = 1.0; s.u = 0.2; s.gamma = 0.1; s.flags = 1;
  keep = s;
  CHECK_CODE(ij_state_project(m, &s, &done), IJ_OK);
  CHECK(done == 0 && memcmp(&s, &keep, sizeof s) == 0);
  /* just above the line (a host's rounding), and far above: onto the line, sign kept */
  s.tau = -(t + 1e-7); s.sigma = 1.0;
  CHECK_CODE(ij_state_project(m, &s, &done), IJ_OK);
  CHECK(done == IJ_PROJECT_LINE && s.tau < 0 && fabs(s.tau + t) <= 1e-15 && -s.tau <= t * s.sigma);
  CHECK(s.u == 0.2 && s.gamma == 0.1 && s.flags == 1);
  CHECK_CODE(ij_step(m, &s, -1e-3, 0.0, 1e-8), IJ_OK); /* the contact moves on */
  CHECK((s.flags & IJ_FLAG_SLIDING) && fabs(s.tau + t * s.sigma) < 1e-12);
  /* tension: open, tau = sigma = 0 */
  s.tau = 0.2; s.sigma = -1e-6;
  CHECK_CODE(ij_state_project(m, &s, &done), IJ_OK);
  CHECK(done == IJ_PROJECT_TENSION && s.tau == 0.0 && s.sigma == 0.0 && s.opening == 0.0);
  CHECK_CODE(ij_step(m, &s, 0.0, 1e-3, 1e-8), IJ_OK); /* closes again */
  CHECK(s.sigma > 0.0);
  /* an open joint the host loaded again */
  s.opening = 1e-3; s.tau = 0.0; s.sigma = 0.5;
  CHECK_CODE(ij_state_project(m, &s, &done), IJ_OK);
  CHECK(done == IJ_PROJECT_OPENING && s.opening == 0.0 && s.sigma == 0.5);
  /* NaN: an error, nothing changed */
  s.tau = NAN; keep = s; done = 77;
  CHECK_CODE(ij_state_project(m, &s, &done), IJ_E_NONFINITE);
  CHECK(done == 77 && memcmp(&s, &keep, sizeof s) == 0);
  CHECK_CODE(ij_state_project(m, NULL, &done), IJ_E_NULL);
  /* 3D: direction kept, |tau| = sigma tan(phi); an in-situ ratio of 0.6 */
  memset(&q, 0, sizeof q);
  q.tau1 = 0.36; q.tau2 = 0.48; q.sigma = 1.0; /* |tau|/sigma = 0.6 > tan 29 deg */
  CHECK_CODE(ij_state3d_project(m, &q, NULL), IJ_OK);
  CHECK(fabs(hypot(q.tau1, q.tau2) - t) < 1e-15 && fabs(q.tau2 / q.tau1 - 0.48 / 0.36) < 1e-14);
  q.sigma = -2.0; q.tau1 = 1.0;
  CHECK_CODE(ij_state3d_project(m, &q, &done), IJ_OK);
  CHECK(done == IJ_PROJECT_TENSION && q.tau1 == 0.0 && q.tau2 == 0.0 && q.sigma == 0.0);
  q.gamma2 = INFINITY; keep3 = q;
  CHECK_CODE(ij_state3d_project(m, &q, &done), IJ_E_NONFINITE);
  CHECK(memcmp(&q, &keep3, sizeof q) == 0);
  ij_model_destroy(m);
}

/* The reversal contraction through the C ABI: Table 2 with c_r = 0.6, a step
 * back at tau/sigma = 0.1 (below tan phi_c) reads N_gamma^- = -2.4 + 0.6
 * (2.4 + 3.5 x 3.4) = 6.18 MPa/mm; on CND (du = 0) tau and sigma fall
 * linearly at G_gamma0 and N_gamma^- (tests/python/test_reversal_extension.py
 * checks the same numbers through Python). */
static void test_reversal_contraction(void) {
  ij_model *m = ij_model_create();
  ij_state s;
  double dtau = 0, dsig = 0, plus[4], minus[4], v = -1;
  CHECK_CODE(ij_model_set(m, "reversal_contraction", 0.6), IJ_OK);
  CHECK_CODE(ij_model_get(m, "reversal_contraction", &v), IJ_OK);
  CHECK(v == 0.6);
  CHECK_CODE(ij_model_set(m, "reversal_contraction", 1.5), IJ_E_PARAMETER);
  CHECK_CODE(ij_increment(m, 0.5, 5.0, -0.01, 0.0, &dtau, &dsig), IJ_OK);
  CHECK(rel_close(dtau, -0.038, 1e-13) && rel_close(dsig, -0.0618, 1e-13));
  CHECK_CODE(ij_moduli(m, 0.5, 5.0, plus, minus), IJ_OK);
  CHECK(plus[2] == -2.4 && rel_close(minus[2], 6.18, 1e-14));
  CHECK_CODE(ij_state_init(m, &s, 0.5, 5.0), IJ_OK);
  CHECK_CODE(ij_step(m, &s, -0.1, 0.0, 1e-10), IJ_OK);
  CHECK(fabs(s.tau - (0.5 - 0.38)) <= 1e-9 && fabs(s.sigma - (5.0 - 0.618)) <= 1e-9);
  ij_model_destroy(m);
}

/* The reversal stiffness through the C ABI: Table 2 with rho = 0.4, a CND step
 * back at tau/sigma = 0.1 unloads tau at G_gamma0 [rho + (1 - rho) f(0.1)],
 * f(x) = (1 - exp(-x / tan 29 deg)) / (1 - exp(-1)) (2.1154 MPa/mm, not the
 * paper's 3.8; tests/python/test_reversal_extension.py checks the same
 * numbers); a forward step is the paper's bit for bit; the tangent call
 * leaves ij_step's state bit for bit, its dtau/dgamma close to a difference
 * quotient of ij_step. */
static void test_reversal_stiffness(void) {
  ij_model *m = ij_model_create(), *m0 = ij_model_create();
  ij_state s, a, b;
  double dtau = 0, dsig = 0, dtau0 = 0, dsig0 = 0, plus[4], minus[4], D[4], v = -1;
  const double f = (1.0 - exp(-0.1 / tan(29.0 * 3.14159265358979323846 / 180.0))) / (1.0 - exp(-1.0));
  const double G_back = 3.8 * (0.4 + 0.6 * f), h = 1e-6;
  CHECK_CODE(ij_model_set(m, "reversal_stiffness_ratio", 0.4), IJ_OK);
  CHECK_CODE(ij_model_get(m, "reversal_stiffness_ratio", &v), IJ_OK);
  CHECK(v == 0.4);
  CHECK_CODE(ij_model_set(m, "reversal_stiffness_ratio", 0.0), IJ_E_PARAMETER);
  CHECK(rel_close(G_back, 2.1154, 1e-4));
  CHECK_CODE(ij_increment(m, 0.5, 5.0, -0.01, 0.0, &dtau, &dsig), IJ_OK);
  CHECK_CODE(ij_increment(m0, 0.5, 5.0, -0.01, 0.0, &dtau0, &dsig0), IJ_OK);
  CHECK(rel_close(dtau, -G_back * 0.01, 1e-13) && dsig == dsig0);
  CHECK_CODE(ij_increment(m, 0.5, 5.0, 0.01, 0.002, &dtau, &dsig), IJ_OK);
  CHECK_CODE(ij_increment(m0, 0.5, 5.0, 0.01, 0.002, &dtau0, &dsig0), IJ_OK);
  CHECK(dtau == dtau0 && dsig == dsig0);
  CHECK_CODE(ij_moduli(m, 0.5, 5.0, plus, minus), IJ_OK);
  CHECK(rel_close(minus[0], G_back, 1e-14) && plus[0] < 3.8);
  CHECK_CODE(ij_state_init(m, &s, 0.5, 5.0), IJ_OK);
  a = b = s;
  CHECK_CODE(ij_step(m, &a, -0.05, 0.001, 1e-10), IJ_OK);
  CHECK_CODE(ij_step_tangent(m, &s, -0.05, 0.001, 1e-10, D), IJ_OK);
  CHECK(memcmp(&a, &s, sizeof a) == 0);
  CHECK_CODE(ij_step(m, &b, -0.05 + h, 0.001, 1e-10), IJ_OK);
  s = b;
  CHECK_CODE(ij_state_init(m, &b, 0.5, 5.0), IJ_OK);
  CHECK_CODE(ij_step(m, &b, -0.05 - h, 0.001, 1e-10), IJ_OK);
  CHECK(rel_close(D[0], (s.tau - b.tau) / (2 * h), 1e-4));
  ij_model_destroy(m);
  ij_model_destroy(m0);
}

int main(void) {
  test_parameters();
  test_failures_keep_model();
  test_state_init();
  test_step_ctd();
  test_step_errors();
  test_batch();
  test_increment_moduli();
  test_messages();
  test_project();
  test_3d();
  test_reversal_contraction();
  test_reversal_stiffness();
  printf("C ABI: %d checks, %d failures\n", checks, failures);
  return failures == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
