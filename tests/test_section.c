/* tests/test_section.c — what the step map says is a fixed point (issue 20,
 * items 1, 2 and 6): the section check of mbd_gait_map (the state after the
 * step against the completion of its own independent variables), the fixed
 * flag of mbd_gait_stability and mbd_gait_fixedpoint, how the section holds
 * each variable (mbd_section_roles), and the message of a Newton search
 * that cannot continue. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

static mbd_model *load(const char *rel, size_t nset, const char **set)
{
  char path[4096];
  mbd_err err;
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/%s", src ? src : MBD_SRCDIR, rel);
  mbd_model *m = mbd_model_load(path, nset, set, &err);
  if (!m) tap_diag("load %s: %s", rel, err.msg);
  return m;
}

static int state_index(const mbd_model *m, const char *name)
{
  char nb[160];
  for (int i = 0; i < 2 * m->nq; i++)
    if (strcmp(mbd_model_state_name(m, i, nb, sizeof nb), name) == 0) return i;
  return -1;
}

/* Newton from the model's initial state: rc, the result, the message */
static int fixedpoint(const mbd_model *m, double *v, mbd_fp_result *r, mbd_step_info *info,
                      mbd_err *err)
{
  mbd_gait *g = mbd_gait_alloc(m, NULL, err);
  if (!g) return err->code;
  int rc = mbd_gait_initial_v(g, v, err);
  if (rc == MBD_OK) rc = mbd_gait_fixedpoint(g, v, r, NULL, NULL, err);
  if (info) {
    double sv[MBD_GAIT_MAX_NV];
    mbd_err e2;
    if (mbd_gait_map(g, v, sv, info, &e2) != MBD_OK) info->outcome = MBD_OUT_ERROR;
  }
  mbd_gait_free(g);
  return rc;
}

int main(void)
{
  mbd_err err;
  mbd_fp_result r;
  mbd_step_info info;
  double v[MBD_GAIT_MAX_NV];
  char nb[160];

  /* ---- the round-foot kneed walker: k2' is not held by the section ---- */
  mbd_model *m = load("tests/models/kneed-roundfoot.xml", 0, NULL);
  if (!tap_ok(m != NULL, "tests/models/kneed-roundfoot.xml loads")) return tap_done();
  int k2d = state_index(m, "k2'"), k1d = state_index(m, "k1'"), phi2 = state_index(m, "phi2");
  {
    mbd_data *d = mbd_data_alloc(m, &err);
    unsigned char held[64];
    int rc = d ? mbd_initial_state(m, d, &err) : -1;
    if (rc == MBD_OK) rc = mbd_section_roles(m, d, held, &err);
    tap_ok(rc == MBD_OK, "mbd_section_roles: %s", rc == MBD_OK ? "ok" : err.msg);
    int n_init = 0, n_ind = 0;
    for (int i = 0; rc == MBD_OK && i < 2 * m->nq; i++) {
      n_init += held[i] == MBD_HELD_INITIAL;
      n_ind += held[i] == MBD_HELD_INDEP;
    }
    tap_ok(rc == MBD_OK && held[k2d] == MBD_HELD_INITIAL && n_init == 1,
           "the section holds every variable but k2' (%d not held)", n_init);
    tap_ok(rc == MBD_OK && n_ind == 3 && held[k1d] == MBD_HELD_CONSTRAINT &&
           held[phi2] == MBD_HELD_CONSTRAINT,
           "phi1, phi1', phi2' independent; k1' and phi2 solved from the constraints");
    mbd_data_free(d);
  }
  int rc = fixedpoint(m, v, &r, &info, &err);
  tap_ok(rc == MBD_OK && r.converged && r.fixed, "k2rate = 0: a fixed point (%s)",
         rc == MBD_OK ? "ok" : err.msg);
  tap_ok(info.outcome == MBD_OUT_COMPLETED && info.section_var == k2d && info.section_diff < 1e-12,
         "the section check looks at k2' alone: difference %.3g", info.section_diff);
  double v0 = v[0];
  mbd_model_free(m);

  const char *set[] = {"k2rate=0.5"};
  m = load("tests/models/kneed-roundfoot.xml", 1, set);
  if (!tap_ok(m != NULL, "kneed-roundfoot with k2rate = 0.5 loads")) return tap_done();
  rc = fixedpoint(m, v, &r, &info, &err);
  tap_ok(rc == MBD_EMODEL && r.converged && !r.fixed,
         "k2rate = 0.5: Newton converges in v (|S(v) - v| = %.3g) but it is not a fixed point",
         r.residual);
  tap_ok(rc != MBD_OK && strstr(err.msg, "k2' = 0.5") && strstr(err.msg, "after the step k2' = ") &&
             strstr(err.msg, "<coordinate> rate"),
         "the message names k2', both values and where the 0.5 comes from: %s", err.msg);
  tap_ok(info.section_var == k2d && fabs(info.section_completed - 0.5) < 1e-15 &&
             fabs(info.section_after) < 1e-10 && info.section_diff > 0.4,
         "mbd_gait_map reports k2' = %.3g after the step, %.3g completed", info.section_after,
         info.section_completed);
  tap_ok(fabs(v[0] - v0) > 1e-4, "the unheld rate moves the would-be fixed point (%.6f vs %.6f)",
         v[0], v0);
  {
    mbd_gait *g = mbd_gait_alloc(m, NULL, &err);
    int src = g ? mbd_gait_stability(g, v, &r, &err) : -1;
    tap_ok(src == MBD_OK && r.residual < 1e-10 && !r.fixed,
           "stability there: residual %.3g, but not a fixed point", r.residual);
    mbd_gait_free(g);
  }
  mbd_model_free(m);

  /* ---- the bundled models are fixed points, their unheld variables
   * repeat after the step ---- */
  static const char *bundled[] = {"compass", "simplest", "goswami", "hipspring", "kneed",
                                  "asymmetric", "roundfoot-hipmass", "rimless"};
  for (size_t k = 0; k < sizeof bundled / sizeof bundled[0]; k++) {
    char rel[128];
    snprintf(rel, sizeof rel, "models/%s.xml", bundled[k]);
    if (!(m = load(rel, 0, NULL))) {
      tap_ok(0, "%s loads", rel);
      continue;
    }
    mbd_gait *g = mbd_gait_alloc(m, NULL, &err);
    if (g && m->section.has_guess) memcpy(v, m->section.guess, (size_t)m->section.n_indep * sizeof(double));
    else if (g) mbd_gait_initial_v(g, v, &err);
    rc = g ? mbd_gait_fixedpoint(g, v, &r, NULL, NULL, &err) : -1;
    tap_ok(rc == MBD_OK && r.fixed && r.info.section_diff <= 1e-10,
           "%s: a fixed point, section difference %.3g (%s)", bundled[k], r.info.section_diff,
           r.info.section_var >= 0 ? mbd_model_state_name(m, r.info.section_var, nb, sizeof nb)
                                   : "every variable held");
    if (rc != MBD_OK) tap_diag("%s", err.msg);
    mbd_gait_free(g);
    mbd_model_free(m);
  }

  /* ---- item 1: the verdict only at a fixed point ---- */
  m = load("models/compass.xml", 0, NULL);
  if (!tap_ok(m != NULL, "compass loads")) return tap_done();
  mbd_gait *g = mbd_gait_alloc(m, NULL, &err);
  double at[3] = {0.25, -1.6, -1.3};
  rc = mbd_gait_stability(g, at, &r, &err);
  tap_ok(rc == MBD_OK && !r.fixed && fabs(r.residual - 0.3588) < 1e-3,
         "stability at (0.25, -1.6, -1.3): |S(v) - v| = %.4f, not a fixed point", r.residual);
  double fp[3] = {0.2015446889, -1.4051631609, -1.1204588166};
  rc = mbd_gait_stability(g, fp, &r, &err);
  tap_ok(rc == MBD_OK && r.fixed && r.stable, "at Table 2's fixed point (10 digits): fixed, stable");
  mbd_gait_opts o;
  mbd_gait_opts_default(&o);
  tap_ok(o.fp_tol == 1e-8, "the default fixed-point tolerance is 1e-8");

  /* ---- item 6: a Newton search that cannot continue says why ---- */
  double guess[3] = {0.15, -0.8, -0.2};
  rc = mbd_gait_fixedpoint(g, guess, &r, NULL, NULL, &err);
  tap_ok(rc == MBD_ENOCONV && strstr(err.msg, "no step along the Newton direction"),
         "Newton from (0.15, -0.8, -0.2) cannot continue");
  tap_ok(rc != MBD_OK && strstr(err.msg, "(iteration ") && strstr(err.msg, " at v = (") &&
             strstr(err.msg, "the full Newton step to (") &&
             strstr(err.msg, "ends in lost-contact (foot1) at t = ") &&
             strstr(err.msg, "the last trial (1/4096 of it) to ("),
         "the message gives the iteration, the point, the trial steps, their outcome and time: %s",
         err.msg);
  mbd_gait_free(g);
  mbd_model_free(m);
  return tap_done();
}
