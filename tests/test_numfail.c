/* tests/test_numfail.c — every class of numerical failure gives a named error
 * code with the time or the offending item in its message, and never a
 * NaN/Inf result passed on silently:
 *   singular M̄           tests/models/hf-massless.xml: compile refuses, names 'phi2'
 *   unsatisfiable        tests/models/hf-shortleg.xml: hip held at 1 m over a 0.4 m
 *   constraints          leg: dependent-coordinate Newton cannot converge (MBD_ENOCONV)
 *   non-finite state     NaN in qd / p: mbd_forward, mbd_sim_run, mbd_gait_map
 *                        -> MBD_ENONFINITE with t and the coordinate
 *   step-size underflow  dopri with an impossible tolerance (compass), and a
 *                        1e30 N m/rad spring (hf-stiff.xml) -> MBD_ESTEP with t
 *   Newton divergence    fixed point from a guess that falls, or out of
 *                        iterations -> MBD_ENOCONV with the reason
 *   LAPACK input         mbd_eig on a matrix with NaN / Inf -> MBD_ENONFINITE */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

static char path_buf[4096];
static const char *path(const char *rel)
{
  snprintf(path_buf, sizeof path_buf, "%s/%s", MBD_SRCDIR, rel);
  return path_buf;
}

static int has(const mbd_err *e, const char *word) { return strstr(e->msg, word) != NULL; }

static int all_finite(const double *v, int n)
{
  for (int i = 0; i < n; i++)
    if (!isfinite(v[i])) return 0;
  return 1;
}

static void singular_mass(void)
{
  mbd_err e = {0};
  mbd_model *m = mbd_model_load(path("tests/models/hf-massless.xml"), 0, NULL, &e);
  tap_ok(!m && e.code == MBD_ESINGULAR, "singular M̄: compile refuses with MBD_ESINGULAR (%d: %s)",
         e.code, e.msg);
  tap_ok(has(&e, "'phi2'") && has(&e, "hf-massless.xml:"),
         "singular M̄: the message names the coordinate 'phi2' and file:line");
  mbd_model_free(m);
}

static void unsatisfiable(void)
{
  mbd_err e = {0};
  mbd_model *m = mbd_model_load(path("tests/models/hf-shortleg.xml"), 0, NULL, &e);
  mbd_data *d = m ? mbd_data_alloc(m, &e) : NULL;
  int rc = -999;
  if (!tap_ok(d != NULL, "unsatisfiable: hf-shortleg.xml compiles (%s)", d ? "ok" : e.msg)) {
    mbd_model_free(m);
    return;
  }
  rc = mbd_initial_state(m, d, &e);
  tap_ok(rc == MBD_ENOCONV && e.code == MBD_ENOCONV,
         "unsatisfiable: completing the initial state fails with MBD_ENOCONV (%d: %s)", rc, e.msg);
  tap_ok(has(&e, "t = ") && has(&e, "'foot'") && has(&e, "violated by"),
         "unsatisfiable: the message gives the time, the constraint 'foot' and the violation");
  /* the section state from the same values fails the same way */
  {
    int idx[2] = {mbd_model_find_state(m, "yh"), mbd_model_find_state(m, "phi'")};
    double v[2] = {1.0, 0.5};
    rc = mbd_section_state(m, d, 2, idx, v, &e);
    tap_ok(rc == MBD_ENOCONV && has(&e, "'foot'"),
           "unsatisfiable: mbd_section_state(yh = 1) fails with MBD_ENOCONV (%d: %s)", rc, e.msg);
  }
  /* reachable hip height: the same model is fine */
  {
    int idx[2] = {mbd_model_find_state(m, "yh"), mbd_model_find_state(m, "phi'")};
    double v[2] = {0.35, 0.5};
    rc = mbd_section_state(m, d, 2, idx, v, &e);
    tap_ok(rc == MBD_OK && all_finite(d->q, m->nq),
           "unsatisfiable (control): yh = 0.35 is completed (%d: %s)", rc, rc ? e.msg : "ok");
  }
  mbd_data_free(d);
  mbd_model_free(m);
}

static void nonfinite(void)
{
  mbd_err e = {0};
  mbd_model *m = mbd_model_load(path("models/compass.xml"), 0, NULL, &e);
  mbd_data *d = m ? mbd_data_alloc(m, &e) : NULL;
  mbd_sim *sim = NULL;
  mbd_sim_opts so;
  mbd_sim_result res;
  int rc;
  if (!tap_ok(d && mbd_initial_state(m, d, &e) == MBD_OK, "non-finite: compass loads (%s)",
              d ? "ok" : e.msg))
    goto out;
  mbd_sim_opts_default(&so);
  sim = mbd_sim_alloc(m, &so, &e);

  d->qd[2] = NAN;
  rc = mbd_forward(m, d, &e);
  tap_ok(rc == MBD_ENONFINITE, "non-finite: NaN in qd: mbd_forward gives MBD_ENONFINITE (%d: %s)",
         rc, e.msg);
  tap_ok(has(&e, "t = ") && has(&e, "phi1'"),
         "non-finite: mbd_forward's message gives the time and names the rate phi1' (%s)", e.msg);

  mbd_initial_state(m, d, &e);
  d->qd[2] = NAN;
  memset(&res, 0, sizeof res);
  rc = sim ? mbd_sim_run(sim, d, 2, 5.0, &res, &e) : -999;
  tap_ok(rc == MBD_ENONFINITE && res.outcome == MBD_OUT_ERROR,
         "non-finite: NaN in qd: mbd_sim_run gives MBD_ENONFINITE, outcome error (%d, %s: %s)", rc,
         mbd_outcome_name(res.outcome), e.msg);
  tap_ok(has(&e, "t = ") && has(&e, "phi1'"),
         "non-finite: mbd_sim_run's message gives the time and names the rate phi1' (%s)", e.msg);

  mbd_initial_state(m, d, &e);
  d->qd[0] = INFINITY;
  rc = mbd_forward(m, d, &e);
  tap_ok(rc == MBD_ENONFINITE, "non-finite: +Inf in qd: mbd_forward gives MBD_ENONFINITE (%d: %s)",
         rc, e.msg);

  mbd_initial_state(m, d, &e);
  {
    int pg = mbd_model_find_p(m, "g");
    double save = d->p[pg];
    d->p[pg] = NAN;
    rc = mbd_forward(m, d, &e);
    tap_ok(rc == MBD_ENONFINITE,
           "non-finite: NaN parameter g: mbd_forward gives MBD_ENONFINITE, no NaN q̈ (%d: %s)", rc,
           e.msg);
    d->p[pg] = save;
  }

  {
    mbd_gait_opts go;
    mbd_gait *g;
    double v[3] = {0.2015, NAN, -1.1205}, sv[3] = {0, 0, 0};
    mbd_step_info info;
    mbd_gait_opts_default(&go);
    g = mbd_gait_alloc(m, &go, &e);
    memset(&info, 0, sizeof info);
    rc = g ? mbd_gait_map(g, v, sv, &info, &e) : -999;
    tap_ok(rc == MBD_ENONFINITE,
           "non-finite: NaN in the section point: mbd_gait_map gives MBD_ENONFINITE (%d: %s)", rc,
           e.msg);
    mbd_gait_free(g);
  }
out:
  mbd_sim_free(sim);
  mbd_data_free(d);
  mbd_model_free(m);
}

static void step_underflow(void)
{
  mbd_err e = {0};
  mbd_sim_opts so;
  mbd_sim_result res;
  int rc;
  /* impossible tolerance on the compass walker */
  {
    mbd_model *m = mbd_model_load(path("models/compass.xml"), 0, NULL, &e);
    mbd_data *d = m ? mbd_data_alloc(m, &e) : NULL;
    mbd_sim *sim;
    mbd_sim_opts_default(&so);
    so.method = MBD_INTEG_DOPRI5;
    so.rtol = 0.0;
    so.atol = 1e-300;
    sim = d ? mbd_sim_alloc(m, &so, &e) : NULL;
    memset(&res, 0, sizeof res);
    rc = sim && mbd_initial_state(m, d, &e) == MBD_OK ? mbd_sim_run(sim, d, 1, 2.0, &res, &e)
                                                       : -999;
    tap_ok(rc == MBD_ESTEP && res.outcome == MBD_OUT_ERROR,
           "step underflow: dopri with atol = 1e-300, rtol = 0 gives MBD_ESTEP (%d: %s)", rc, e.msg);
    tap_ok(has(&e, "t = "), "step underflow: the message gives the time");
    tap_ok(d && all_finite(d->q, m->nq) && all_finite(d->qd, m->nq),
           "step underflow: the state left in d is finite");
    mbd_sim_free(sim);
    mbd_data_free(d);
    mbd_model_free(m);
  }
  /* a stiff force element */
  {
    mbd_model *m = mbd_model_load(path("tests/models/hf-stiff.xml"), 0, NULL, &e);
    mbd_data *d = m ? mbd_data_alloc(m, &e) : NULL;
    mbd_sim *sim;
    mbd_sim_opts_default(&so);
    so.method = MBD_INTEG_DOPRI5;
    so.rtol = so.atol = 1e-10;
    sim = d ? mbd_sim_alloc(m, &so, &e) : NULL;
    memset(&res, 0, sizeof res);
    rc = sim && mbd_initial_state(m, d, &e) == MBD_OK ? mbd_sim_run(sim, d, 0, 1e-3, &res, &e)
                                                       : -999;
    tap_ok(rc == MBD_ESTEP && has(&e, "t = "),
           "step underflow: the 1e30 N m/rad spring under dopri gives MBD_ESTEP with the time "
           "(%d: %s)", rc, e.msg);
    mbd_sim_free(sim);
    mbd_data_free(d);
    mbd_model_free(m);
  }
}

static void newton(void)
{
  mbd_err e = {0};
  mbd_model *m = mbd_model_load(path("models/compass.xml"), 0, NULL, &e);
  mbd_gait_opts go;
  mbd_gait *g;
  mbd_fp_result *res = calloc(1, sizeof *res);
  int rc;
  mbd_gait_opts_default(&go);
  g = m ? mbd_gait_alloc(m, &go, &e) : NULL;
  if (!tap_ok(g && res, "newton: compass gait allocated (%s)", g ? "ok" : e.msg)) goto out;
  {
    double v[3] = {0.5, -1.0, -1.0};
    rc = mbd_gait_fixedpoint(g, v, res, NULL, NULL, &e);
    tap_ok(rc == MBD_ENOCONV && !res->converged,
           "newton: a guess whose step falls gives MBD_ENOCONV (%d: %s)", rc, e.msg);
    tap_ok(has(&e, "does not complete") && has(&e, "fell-") && has(&e, "t = "),
           "newton: the reason names the outcome and its time");
  }
  mbd_gait_free(g);
  go.max_iter = 2;
  g = mbd_gait_alloc(m, &go, &e);
  {
    double v[3] = {0.15, -1.0, -1.0};
    rc = g ? mbd_gait_fixedpoint(g, v, res, NULL, NULL, &e) : -999;
    tap_ok(rc == MBD_ENOCONV && !res->converged && all_finite(v, 3),
           "newton: 2 iterations from (0.15, -1, -1) give MBD_ENOCONV, finite v (%d: %s)", rc,
           e.msg);
    tap_ok(has(&e, "did not converge in 2 iterations") && has(&e, "residual"),
           "newton: the reason gives the iteration count and the residual");
  }
out:
  free(res);
  mbd_gait_free(g);
  mbd_model_free(m);
}

static void lapack(void)
{
  mbd_err e = {0};
  double J[9] = {0.5, 0.1, 0.0, -0.2, 0.3, 0.1, 0.0, 0.4, -0.6}, re[3], im[3], vecs[9];
  int rc = mbd_eig(3, J, re, im, vecs, &e);
  tap_ok(rc == MBD_OK && all_finite(re, 3) && all_finite(im, 3),
         "eig (control): a finite 3x3 matrix gives finite eigenvalues (%d)", rc);
  J[4] = NAN;
  rc = mbd_eig(3, J, re, im, vecs, &e);
  tap_ok(rc == MBD_ENONFINITE && e.msg[0], "eig: a NaN entry gives MBD_ENONFINITE (%d: %s)", rc,
         e.msg);
  J[4] = -INFINITY;
  rc = mbd_eig(3, J, re, im, NULL, &e);
  tap_ok(rc == MBD_ENONFINITE, "eig: an -Inf entry gives MBD_ENONFINITE (%d: %s)", rc, e.msg);
  J[4] = 1e308;
  J[0] = 1e308;
  J[8] = -1e308;
  rc = mbd_eig(3, J, re, im, vecs, &e);
  tap_ok(rc != MBD_OK ? e.msg[0] != '\0' : all_finite(re, 3) && all_finite(im, 3),
         "eig: entries near DBL_MAX give finite eigenvalues or a named error (%d: %s)", rc,
         rc ? e.msg : "ok");
}

int main(void)
{
  singular_mass();
  unsatisfiable();
  nonfinite();
  step_underflow();
  newton();
  lapack();
  return tap_done();
}
