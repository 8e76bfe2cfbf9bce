/* tests/test_gait.c — the paper check (issue: gait analysis): Newton from
 * the paper's guess, Table 2's fixed point, the eigenvalues of Section 3, and
 * the agreement of RK4 and the adaptive method on the fixed point. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

static mbd_model *load(void)
{
  char path[4096];
  mbd_err err;
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/models/compass.xml", src ? src : MBD_SRCDIR);
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  if (!m) tap_diag("load: %s", err.msg);
  return m;
}

typedef struct { int n; double step[64]; } hist;
static int rec(void *ctx, const mbd_fp_iter *it)
{
  hist *h = ctx;
  if (h->n < 64) h->step[h->n++] = it->step;
  return 0;
}

static int solve(const mbd_model *m, mbd_gait_opts *o, double *v, mbd_fp_result *r, hist *h)
{
  mbd_err err;
  mbd_gait *g = mbd_gait_alloc(m, o, &err);
  if (!g) {
    tap_diag("gait alloc: %s", err.msg);
    return -1;
  }
  int rc = mbd_gait_fixedpoint(g, v, r, rec, h, &err);
  if (rc) tap_diag("fixedpoint: %s", err.msg);
  mbd_gait_free(g);
  return rc;
}

int main(void)
{
  mbd_model *m = load();
  mbd_gait_opts o;
  mbd_fp_result r, rd;
  hist h = {0}, hd = {0};
  double v[3] = {0.15, -1.0, -1.0}, vd[3] = {0.15, -1.0, -1.0};
  const double table[3] = {0.2015, -1.4052, -1.1205};
  mbd_err err;

  if (!tap_ok(m != NULL, "compass model loads")) return tap_done();
  tap_ok(m->section.present && m->section.n_indep == 3, "section with 3 independent variables");

  /* RK4 at dt = 1e-3, the paper's integrator */
  mbd_gait_opts_default(&o);
  int rc = solve(m, &o, v, &r, &h);
  tap_ok(rc == MBD_OK && r.converged, "Newton (RK4, dt = 1e-3) from {0.15, -1, -1} converges");
  tap_ok(r.step < 1e-12, "|dv| = %.3e < 1e-12", r.step);
  tap_ok(r.iterations <= 8, "in %d <= 8 iterations (the paper: 7)", r.iterations);
  for (int k = 0; k < h.n; k++) tap_diag("iteration %d: |dv| = %.3e", k, h.step[k]);
  for (int i = 0; i < 3; i++)
    tap_ok(fabs(v[i] - table[i]) <= 0.5e-4, "fixed point v[%d] = %.10f equals Table 2's %.4f to 4 digits",
           i, v[i], table[i]);
  /* eigenvalues 0.65 and 0.22 ± 0.30i (Section 3) */
  int real_i = -1, cplx_i = -1;
  for (int i = 0; i < 3; i++) {
    if (fabs(r.im[i]) < 1e-9) real_i = i;
    else if (r.im[i] > 0) cplx_i = i;
  }
  tap_ok(real_i >= 0 && cplx_i >= 0, "one real eigenvalue and a complex pair");
  if (real_i >= 0 && cplx_i >= 0) {
    tap_ok(fabs(r.re[real_i] - 0.65) <= 0.005, "real eigenvalue %.6f = 0.65 to the printed digits", r.re[real_i]);
    tap_ok(fabs(r.re[cplx_i] - 0.22) <= 0.005, "complex pair real part %.6f = 0.22", r.re[cplx_i]);
    tap_ok(fabs(r.im[cplx_i] - 0.30) <= 0.005, "complex pair imaginary part %.6f = 0.30", r.im[cplx_i]);
  }
  tap_ok(r.stable && r.max_abs < 1.0, "stable: max |lambda| = %.6f < 1", r.max_abs);
  tap_ok(r.residual < 1e-12, "|S(v*) - v*| = %.3e", r.residual);
  tap_ok(r.info.period > 0.3 && r.info.period < 0.6 && r.info.length > 0.1 && r.info.length < 0.3,
         "step period %.6f s and length %.6f m are plausible", r.info.period, r.info.length);

  /* the adaptive method at 1e-12 agrees with RK4 on the fixed point */
  mbd_gait_opts_default(&o);
  o.sim.method = MBD_INTEG_DOPRI5;
  o.sim.rtol = o.sim.atol = 1e-12;
  rc = solve(m, &o, vd, &rd, &hd);
  tap_ok(rc == MBD_OK && rd.converged, "Newton (dopri5, tol 1e-12) converges in %d iterations", rd.iterations);
  double dmax = 0;
  for (int i = 0; i < 3; i++) dmax = fmax(dmax, fabs(v[i] - vd[i]));
  tap_ok(dmax < 1e-9, "RK4 dt = 1e-3 and dopri5 1e-12 agree on the fixed point: %.3e < 1e-9", dmax);
  for (int i = 0; i < 3; i++)
    tap_ok(fabs(r.re[i] - rd.re[i]) < 1e-5 && fabs(r.im[i] - rd.im[i]) < 1e-5,
           "eigenvalue %d agrees: %.8f%+.8fi vs %.8f%+.8fi", i, r.re[i], r.im[i], rd.re[i], rd.im[i]);

  /* central differences give the same Jacobian as the search's (exact) one */
  {
    mbd_gait_opts_default(&o);
    o.jac = MBD_JAC_CENTRAL;
    mbd_gait *g = mbd_gait_alloc(m, &o, &err);
    mbd_fp_result rc2;
    int ok = g && mbd_gait_stability(g, v, &rc2, &err) == MBD_OK;
    double jd = 0, jmax = 0;
    for (int i = 0; ok && i < 9; i++) {
      jd = fmax(jd, fabs(rc2.J[i] - r.J[i]));
      jmax = fmax(jmax, fabs(r.J[i]));
    }
    /* forward differences (h = 1e-7) carry a truncation error ~h |S''| */
    tap_ok(ok && jd < 1e-5 * jmax, "central differences agree with the (exact) Jacobian: %.3e relative to max|J| = %.3f",
           jd / jmax, jmax);
    mbd_gait_free(g);
  }

  /* the two-step map without mirroring has the same fixed point (equal legs) */
  {
    mbd_gait_opts_default(&o);
    o.map_steps = 2;
    double v2[3] = {v[0] + 1e-3, v[1] - 2e-3, v[2] + 1e-3};
    mbd_fp_result r2;
    hist h2 = {0};
    rc = solve(m, &o, v2, &r2, &h2);
    double d2 = 0;
    for (int i = 0; i < 3; i++) d2 = fmax(d2, fabs(v2[i] - v[i]));
    tap_ok(rc == MBD_OK && d2 < 1e-9, "two-step map fixed point equals the one-step one: %.3e", d2);
    /* its eigenvalues are the squares of the one-step ones */
    if (rc == MBD_OK && real_i >= 0) {
      double want = r.re[real_i] * r.re[real_i], best = 1e9;
      for (int i = 0; i < 3; i++) best = fmin(best, hypot(r2.re[i] - want, r2.im[i]));
      tap_ok(best < 1e-5, "two-step eigenvalue lambda^2 = %.6f found (%.2e)", want, best);
    }
  }

  /* a guess from which the walker falls is reported, not crashed on */
  {
    mbd_gait_opts_default(&o);
    mbd_gait *g = mbd_gait_alloc(m, &o, &err);
    double vb[3] = {0.2, 1.5, 0.0}, sv[3];
    mbd_step_info info;
    rc = g ? mbd_gait_map(g, vb, sv, &info, &err) : -1;
    tap_ok(rc == MBD_OK && info.outcome != MBD_OUT_COMPLETED,
           "a backward kick does not complete the step (outcome %s)", mbd_outcome_name(info.outcome));
    mbd_fp_result rf;
    double vf[3] = {0.2, 1.5, 0.0};
    rc = g ? mbd_gait_fixedpoint(g, vf, &rf, NULL, NULL, &err) : -1;
    tap_ok(rc == MBD_ENOCONV && strstr(err.msg, "does not complete"), "Newton from it fails clearly: %s", err.msg);
    mbd_gait_free(g);
  }
  mbd_model_free(m);
  return tap_done();
}
