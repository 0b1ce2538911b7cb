/* Plain C99 check of the tangent entry points of the C ABI: the state is
 * bit-identical to ij_step's, D agrees with central differences of ij_step,
 * the batch forms agree with the single call, an open joint's D is zero,
 * errors keep the state and D; the same with the extensions on. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "infilljoint.h"

#include "check.h"

static const double tol = 1e-10;

/* central difference of ij_step for column j, step h */
static void fd_column(const ij_model *m, const ij_state *s0, double dg, double du, int j, double h, double col[2]) {
  ij_state p = *s0, q = *s0;
  ij_step(m, &p, dg + (j == 0 ? h : 0), du + (j == 1 ? h : 0), tol);
  ij_step(m, &q, dg - (j == 0 ? h : 0), du - (j == 1 ? h : 0), tol);
  col[0] = (p.tau - q.tau) / (2 * h);
  col[1] = (p.sigma - q.sigma) / (2 * h);
}

static void test_single(void) {
  ij_model *m = ij_model_create();
  const double states[][2] = {{0.1, 1.0}, {-0.3, 2.0}, {0.45, 0.9}};
  const double incs[][2] = {{1e-3, 0.0}, {-2e-3, 1e-3}, {5e-4, -3e-4}, {0.0, 1e-3}};
  size_t a, b;
  double worst = 0.0;
  for (a = 0; a < 3; ++a)
    for (b = 0; b < 4; ++b) {
      ij_state s, r, t;
      double D[4], big = 0.0, err = 0.0;
      int j, k;
      CHECK(ij_state_init(m, &s, states[a][0], states[a][1]) == IJ_OK);
      r = s;
      t = s;
      CHECK(ij_step_tangent(m, &t, incs[b][0], incs[b][1], tol, D) == IJ_OK);
      CHECK(ij_step(m, &r, incs[b][0], incs[b][1], tol) == IJ_OK);
      CHECK(memcmp(&r, &t, sizeof r) == 0);
      for (j = 0; j < 2; ++j) {
        double col[2];
        const double h = 1e-4 * hypot(incs[b][0], incs[b][1]);
        fd_column(m, &s, incs[b][0], incs[b][1], j, h, col);
        for (k = 0; k < 2; ++k) {
          if (fabs(col[k]) > big) big = fabs(col[k]);
          if (fabs(col[k] - D[2 * k + j]) > err) err = fabs(col[k] - D[2 * k + j]);
        }
      }
      if (err / big > worst) worst = err / big;
    }
  printf("C ABI tangent: max rel error vs FD over 12 cases %.3g\n", worst);
  CHECK(worst < 1e-4);
  ij_model_destroy(m);
}

static void test_open_errors_batch(void) {
  ij_model *m = ij_model_create();
  ij_state s, keep, states[3];
  double D[4] = {7, 7, 7, 7}, Db[12], Ds[12], tau[3], sigma[3], u[3], gamma[3], opening[3];
  const double dg[3] = {1e-3, 0.0, 2e-3}, du[3] = {-1.0, 0.0, 1e-4};
  int status[3], i, k, rb;
  CHECK(ij_state_init(m, &s, 0.2, 0.5) == IJ_OK);
  /* opens: D exactly zero (0.5 mm of extension at tol 1e-10 passes the host
     work bound's forced part: done with IJ_W_TOLERANCE, the joint open) */
  keep = s;
  rb = ij_step_tangent(m, &keep, 0.01, -0.5, tol, D);
  CHECK(rb == IJ_OK || rb == IJ_W_TOLERANCE);
  CHECK((keep.flags & IJ_FLAG_OPEN) != 0);
  CHECK(D[0] == 0.0 && D[1] == 0.0 && D[2] == 0.0 && D[3] == 0.0);
  /* errors: state and D unchanged */
  keep = s;
  D[0] = 7;
  CHECK(ij_step_tangent(m, &keep, NAN, 0.0, tol, D) == IJ_E_NONFINITE);
  CHECK(memcmp(&keep, &s, sizeof s) == 0 && D[0] == 7);
  CHECK(ij_step_tangent(m, &keep, 1e-3, 0.0, 2.0, D) == IJ_E_TOLERANCE);
  CHECK(ij_step_tangent(m, &keep, 1e-3, 0.0, tol, NULL) == IJ_E_NULL);
  CHECK(ij_step_tangent(NULL, &keep, 1e-3, 0.0, tol, D) == IJ_E_NULL);
  /* batches against the single call */
  for (i = 0; i < 3; ++i) {
    CHECK(ij_state_init(m, &states[i], 0.1 * i, 1.0 + i) == IJ_OK);
    tau[i] = states[i].tau; sigma[i] = states[i].sigma; u[i] = 0; gamma[i] = 0; opening[i] = 0;
  }
  /* contact 0 opens by 1 mm from sigma = 1 at tol 1e-10: past the host work
     bound's forced part it is done with IJ_W_TOLERANCE; batch and single
     must agree on the code as on the bits */
  rb = ij_step_batch_tangent(m, 3, states, dg, du, tol, Db, status);
  CHECK(rb == IJ_OK || rb == IJ_W_TOLERANCE);
  CHECK(ij_step_batch_tangent_soa(m, 3, tau, sigma, u, gamma, opening, dg, du, tol, Ds, NULL) == rb);
  for (i = 0; i < 3; ++i) {
    ij_state one;
    double D1[4];
    int c1 = IJ_OK;
    CHECK(ij_state_init(m, &one, 0.1 * i, 1.0 + i) == IJ_OK);
    if (dg[i] != 0.0 || du[i] != 0.0) {
      c1 = ij_step_tangent(m, &one, dg[i], du[i], tol, D1);
      CHECK(c1 == IJ_OK || c1 == IJ_W_TOLERANCE);
    } else {
      double P[4], Q[4];
      CHECK(ij_moduli(m, one.tau, one.sigma, P, Q) == IJ_OK);
      for (k = 0; k < 4; ++k) D1[k] = 0.5 * (P[k] + Q[k]);
    }
    CHECK(status[i] == c1);
    CHECK(memcmp(&one, &states[i], sizeof one) == 0);
    CHECK(one.tau == tau[i] && one.sigma == sigma[i] && one.u == u[i] && one.gamma == gamma[i]);
    for (k = 0; k < 4; ++k) CHECK(Db[4 * i + k] == D1[k] && Ds[k * 3 + i] == D1[k]);
  }
  CHECK(states[0].flags & IJ_FLAG_OPEN);
  ij_model_destroy(m);
}


static void test_3d(void) {
  ij_model *m = ij_model_create();
  ij_state3d s, a, b;
  double D[9], worst = 0.0, big = 0.0;
  const double q[3] = {1e-3, 4e-4, 2e-4};
  int j, k;
  CHECK(ij_state3d_init(m, &s, 0.1, -0.05, 1.0) == IJ_OK);
  a = s;
  b = s;
  CHECK(ij_step3d_tangent(m, &a, q[0], q[1], q[2], tol, D) == IJ_OK);
  CHECK(ij_step3d(m, &b, q[0], q[1], q[2], tol) == IJ_OK);
  CHECK(memcmp(&a, &b, sizeof a) == 0);
  for (j = 0; j < 3; ++j) {
    ij_state3d p = s, n = s;
    double qp[3] = {q[0], q[1], q[2]}, qm[3] = {q[0], q[1], q[2]}, f[3];
    const double h = 1e-7;
    qp[j] += h;
    qm[j] -= h;
    ij_step3d(m, &p, qp[0], qp[1], qp[2], tol);
    ij_step3d(m, &n, qm[0], qm[1], qm[2], tol);
    f[0] = (p.tau1 - n.tau1) / (2 * h);
    f[1] = (p.tau2 - n.tau2) / (2 * h);
    f[2] = (p.sigma - n.sigma) / (2 * h);
    for (k = 0; k < 3; ++k) {
      if (fabs(f[k]) > big) big = fabs(f[k]);
      if (fabs(f[k] - D[3 * k + j]) > worst) worst = fabs(f[k] - D[3 * k + j]);
    }
  }
  printf("C ABI 3D tangent: rel error vs FD %.3g\n", worst / big);
  CHECK(worst / big < 1e-4);
  CHECK(ij_step3d_tangent(m, &a, q[0], q[1], q[2], tol, NULL) == IJ_E_NULL);
  ij_model_destroy(m);
}

/* With the extensions on (every one, DEM-like parameters) the 2D tangent of
 * ij_step_tangent and ij_step_batch_tangent: the state bit-identical to
 * ij_step's, D against central differences of ij_step, a slide carried in
 * ij_state.slide; the 3D tangent and the SoA batch (no slide array) refuse
 * with IJ_E_UNSUPPORTED, the state left as it was. */
static void test_extensions(void) {
  ij_model *m = ij_model_create();
  ij_state s, r, t, before, batch[2];
  ij_state3d s3, before3;
  double D[9] = {0}, Db[8], zero = 0.0, worst = 0.0;
  double tau = 0.5, sigma = 5.0, uu = 0.0, gg = 0.0;
  const double incs[][2] = {{1e-3, 0.0}, {-2e-3, 1e-3}, {5e-3, -3e-4}, {2e-2, 1e-3}};
  const double dgb[2] = {1e-3, 0.0}, dub[2] = {2e-4, 0.0};
  int k = 0, st[2], a, b, j, i;
  CHECK(ij_model_set(m, "phi_deg", 40.0) == IJ_OK && ij_model_set(m, "phi_c_deg", 25.0) == IJ_OK);
  CHECK(ij_model_set(m, "G_gamma0", 13.0) == IJ_OK && ij_model_set(m, "N_gamma_dil", 5.7) == IJ_OK);
  CHECK(ij_model_set(m, "G_u_max_plus", 12.5) == IJ_OK && ij_model_set(m, "G_u_max_minus", 24.0) == IJ_OK);
  CHECK(ij_model_set(m, "dphi_deg", 4.0) == IJ_OK && ij_model_set(m, "G_gamma0_exponent", 0.4) == IJ_OK);
  CHECK(ij_model_set(m, "line_dilatancy", 0.45) == IJ_OK && ij_model_set(m, "dilatancy_slide", 2.5) == IJ_OK);
  CHECK(ij_model_set(m, "stress_dilatancy", 0.4) == IJ_OK && ij_model_set(m, "dilatancy_below_line", 0.8) == IJ_OK);
  for (a = 0; a < 3; ++a)
    for (b = 0; b < 4; ++b) {
      double big = 0.0, err = 0.0;
      CHECK(ij_state_init(m, &s, 0.0, 1.0 + a) == IJ_OK);
      /* below the line, on it, on it after 2 mm of sliding */
      s.slide = a == 2 ? 2.0 : 0.0;
      s.tau = a == 0 ? 0.5 * s.sigma : 10.0 * s.sigma; /* outside: projected onto the curved line */
      if (a > 0) {
        uint32_t done = 0;
        CHECK(ij_state_project(m, &s, &done) == IJ_OK && done == IJ_PROJECT_LINE);
      }
      r = s;
      t = s;
      CHECK(ij_step_tangent(m, &t, incs[b][0], incs[b][1], tol, D) == IJ_OK);
      CHECK(ij_step(m, &r, incs[b][0], incs[b][1], tol) == IJ_OK);
      CHECK(memcmp(&r, &t, sizeof r) == 0);
      for (j = 0; j < 2; ++j) {
        double col[2];
        const double h = 1e-4 * hypot(incs[b][0], incs[b][1]);
        fd_column(m, &s, incs[b][0], incs[b][1], j, h, col);
        for (i = 0; i < 2; ++i) {
          if (fabs(col[i]) > big) big = fabs(col[i]);
          if (fabs(col[i] - D[2 * i + j]) > err) err = fabs(col[i] - D[2 * i + j]);
        }
      }
      if (err / big > worst) worst = err / big;
    }
  printf("C ABI tangent, extensions on: max rel error vs FD over 12 cases %.3g\n", worst);
  CHECK(worst < 1e-5);
  /* the batch: the single call's state and D, a zero increment the direction mean */
  CHECK(ij_state_init(m, &batch[0], 0.5, 2.0) == IJ_OK);
  batch[0].slide = 1.0;
  batch[1] = batch[0];
  s = batch[0];
  CHECK(ij_step_batch_tangent(m, 2, batch, dgb, dub, tol, Db, st) == IJ_OK && st[0] == IJ_OK && st[1] == IJ_OK);
  CHECK(ij_step_tangent(m, &s, dgb[0], dub[0], tol, D) == IJ_OK);
  CHECK(memcmp(&s, &batch[0], sizeof s) == 0 && memcmp(D, Db, 4 * sizeof(double)) == 0);
  CHECK(Db[4] > 0.0 && Db[7] > 0.0);
  /* refused: the SoA batch (line_dilatancy reads the slide it does not carry), 3D */
  before = batch[1];
  CHECK(ij_step_batch_tangent_soa(m, 1, &tau, &sigma, &uu, &gg, NULL, &zero, &zero, tol, D, &k) == IJ_E_UNSUPPORTED &&
        k == IJ_E_UNSUPPORTED && tau == 0.5 && sigma == 5.0);
  CHECK(ij_state3d_init(m, &s3, 0.5, 0.0, 5.0) == IJ_OK);
  before3 = s3;
  CHECK(ij_step3d_tangent(m, &s3, 1e-3, 1e-3, 0.0, tol, D) == IJ_E_UNSUPPORTED);
  CHECK(memcmp(&s3, &before3, sizeof s3) == 0);
  CHECK(strstr(ij_status_message(IJ_E_UNSUPPORTED), "3D") != NULL);
  CHECK(memcmp(&before, &batch[1], sizeof before) == 0);
  ij_model_destroy(m);
}

int main(void) {
  test_extensions();
  test_single();
  test_open_errors_batch();
  test_3d();
  printf("C ABI tangent: %d checks, %d failures\n", checks, failures);
  return failures == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
