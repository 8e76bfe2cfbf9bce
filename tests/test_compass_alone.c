/* tests/test_compass_alone.c — the stand-alone compass walker of
 * tests/bench/compass_alone.c (issue 16's baseline, which shares no code with
 * libmbd) is the same walker as models/compass.xml run by the engine:
 *   - its equations of motion (φ̈1, φ̈2, λn) against mbd_forward at random
 *     states;
 *   - its step maps against mbd_gait_map (RK4 dt = 1e-3, dopri at 1e-12) at
 *     the paper's states and perturbations of them, outcome and values;
 *   - its fixed point and eigenvalues against mbd_gait_fixedpoint (the
 *     engine's default exact Jacobian) for both integrators, from the paper's
 *     guess {0.15, -1, -1};
 *   - its 3×3 eigenvalue routine against mbd_eig on random matrices;
 *   - a fall, a lift-off-free stop and the basin-cell classes on states
 *     whose engine outcomes are known. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "libmbd/gait/basin.h"
#include "tests/bench/compass_alone.h"
#include "tests/tap.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

static unsigned long long rng = 0x9e3779b97f4a7c15ULL;
static double urand(void)   /* xorshift64*, uniform in (-1, 1) */
{
  rng ^= rng >> 12;
  rng ^= rng << 25;
  rng ^= rng >> 27;
  return (double)((rng * 2685821657736338717ULL) >> 11) / 9007199254740992.0 * 2.0 - 1.0;
}

static int ca_outcome_to_mbd(int o)
{
  switch (o) {
  case CA_COMPLETED: return MBD_OUT_COMPLETED;
  case CA_FELL: return MBD_OUT_FAIL;
  case CA_LIFTOFF: return MBD_OUT_LOST_CONTACT;
  case CA_STOPPED: return MBD_OUT_STOPPED;
  case CA_TIMEOUT: return MBD_OUT_TIMEOUT;
  default: return MBD_OUT_ERROR;
  }
}

static void check_eom(const mbd_model *m)
{
  mbd_err err = {0};
  mbd_data *d = mbd_data_alloc(m, &err);
  ca_walker w;
  int i1 = mbd_model_find_q(m, "phi1"), i2 = mbd_model_find_q(m, "phi2");
  int f1 = mbd_model_find_contact(m, "foot1");
  double worst = 0.0;
  int ok = d && i1 >= 0 && i2 >= 0 && f1 >= 0;
  ca_init(&w, CA_RK4, 1e-3, 0.0);
  for (int k = 0; ok && k < 500; k++) {
    double y[4] = {0.5 * urand(), 0.7 * urand(), 2.385 * urand(), 3.1 * urand()}, acc[2], lam;
    memset(d->q, 0, (size_t)m->nq * sizeof(double));
    memset(d->qd, 0, (size_t)m->nq * sizeof(double));
    d->q[i1] = y[0];
    d->q[i2] = y[1];
    d->qd[i1] = y[2];
    d->qd[i2] = y[3];
    memset(d->active, 0, (size_t)m->nc);
    d->active[f1] = 1;
    if (mbd_project_active(m, d, &err) != MBD_OK || mbd_forward(m, d, &err) != MBD_OK) {
      ok = 0;
      break;
    }
    ca_eom(&w, y, acc, &lam);
    double scale = fmax(1.0, fmax(fabs(d->qdd[i1]), fabs(d->qdd[i2])));
    double e = fmax(fabs(acc[0] - d->qdd[i1]), fabs(acc[1] - d->qdd[i2])) / scale;
    e = fmax(e, fabs(lam - d->lambda[m->contacts[f1].comp0]) / fmax(1.0, fabs(lam)));
    worst = fmax(worst, e);
  }
  tap_ok(ok && worst < 1e-12, "equations of motion = mbd_forward at 500 random states "
         "(max rel. diff %.2e, limit 1e-12)", worst);
  mbd_data_free(d);
}

static void check_maps(const mbd_model *m, int method, double tol)
{
  mbd_err err = {0};
  mbd_gait_opts go;
  ca_walker w;
  mbd_gait_opts_default(&go);
  go.sim.method = method == CA_RK4 ? MBD_INTEG_RK4 : MBD_INTEG_DOPRI5;
  go.sim.dt = 1e-3;
  if (method == CA_DOPRI) go.sim.rtol = go.sim.atol = tol;
  ca_init(&w, method, 1e-3, tol);
  mbd_gait *g = mbd_gait_alloc(m, &go, &err);
  double worst = 0.0, limit = method == CA_RK4 ? 1e-8 : 1e-9;
  int same = 1, n = 0, nc = 0;
  for (int k = 0; g && k < 40; k++) {
    double v[3] = {0.2015, -1.4052, -1.1205}, sg[3], sh[3], per = 0, len = 0;
    if (k > 0) {
      v[0] += 0.02 * urand();
      v[1] += 0.15 * urand();
      v[2] += 0.15 * urand();
    }
    mbd_step_info info;
    int rg = mbd_gait_map(g, v, sg, &info, &err);
    int oh = ca_step_map(&w, v, sh, &per, &len);
    n++;
    if (rg < 0 && rg != MBD_ENOCONV) {
      same = 0;
      continue;
    }
    if (ca_outcome_to_mbd(oh) != (int)info.outcome) {
      same = 0;
      tap_diag("v = (%.6f, %.6f, %.6f): engine %s, alone %d", v[0], v[1], v[2],
               mbd_outcome_name(info.outcome), oh);
      continue;
    }
    if (oh != CA_COMPLETED) continue;
    nc++;
    for (int i = 0; i < 3; i++) worst = fmax(worst, fabs(sg[i] - sh[i]));
    worst = fmax(worst, fmax(fabs(per - info.period), fabs(len - info.length)));
  }
  tap_ok(g && same && nc >= 20 && worst < limit,
         "step maps (%s): %d states, %d complete, same outcomes, max |S, period, length diff| "
         "%.2e (limit %.0e)", method == CA_RK4 ? "rk4 dt 1e-3" : "dopri 1e-12", n, nc, worst, limit);
  mbd_gait_free(g);
}

static int cmp_eig(const void *a, const void *b)
{
  const double *x = a, *y = b;
  return x[0] < y[0] ? -1 : x[0] > y[0] ? 1 : x[1] < y[1] ? -1 : x[1] > y[1];
}

static double eig_diff(const double *re1, const double *im1, const double *re2, const double *im2)
{
  double a[3][2], b[3][2], d = 0.0;
  for (int i = 0; i < 3; i++) {
    a[i][0] = re1[i];
    a[i][1] = im1[i];
    b[i][0] = re2[i];
    b[i][1] = im2[i];
  }
  qsort(a, 3, sizeof a[0], cmp_eig);
  qsort(b, 3, sizeof b[0], cmp_eig);
  for (int i = 0; i < 3; i++) d = fmax(d, hypot(a[i][0] - b[i][0], a[i][1] - b[i][1]));
  return isfinite(d) ? d : INFINITY;
}

static void check_fixedpoint(const mbd_model *m, int method, double tol)
{
  mbd_err err = {0};
  mbd_gait_opts go;
  mbd_fp_result res;
  ca_walker w;
  mbd_gait_opts_default(&go);
  go.sim.method = method == CA_RK4 ? MBD_INTEG_RK4 : MBD_INTEG_DOPRI5;
  go.sim.dt = 1e-3;
  if (method == CA_DOPRI) go.sim.rtol = go.sim.atol = tol;
  ca_init(&w, method, 1e-3, tol);
  mbd_gait *g = mbd_gait_alloc(m, &go, &err);
  double vg[3] = {0.15, -1.0, -1.0}, vh[3] = {0.15, -1.0, -1.0}, J[9], re[3], im[3];
  int it = 0;
  int okg = g && mbd_gait_fixedpoint(g, vg, &res, NULL, NULL, &err) == MBD_OK && res.converged;
  int okh = ca_fixedpoint(&w, vh, 1e-12, 30, J, re, im, &it) == 0;
  const char *name = method == CA_RK4 ? "rk4 dt 1e-3" : "dopri 1e-12";
  double dv = 0.0;
  for (int i = 0; i < 3; i++) dv = fmax(dv, fabs(vg[i] - vh[i]));
  tap_ok(okg && okh && dv < 1e-9, "fixed point (%s): engine (%.12f, %.12f, %.12f), alone "
         "(%.12f, %.12f, %.12f) in %d iterations: |dv*| %.2e (limit 1e-9)", name, vg[0], vg[1],
         vg[2], vh[0], vh[1], vh[2], it, dv);
  /* the engine's Jacobian is exact (variational equations), the baseline's a
   * forward difference with step 1e-7: they agree to about 1e-6 */
  double de = okg && okh ? eig_diff(res.re, res.im, re, im) : INFINITY;
  tap_ok(de < 1e-5, "eigenvalues (%s): |%.8f%+.8fi|, |%.8f%+.8fi|, |%.8f%+.8fi|: max diff to "
         "the engine's %.2e (limit 1e-5)", name, re[0], im[0], re[1], im[1], re[2], im[2], de);
  mbd_gait_free(g);
}

static void check_eig3(void)
{
  mbd_err err = {0};
  double worst = 0.0;
  int ok = 1;
  for (int k = 0; k < 200; k++) {
    double J[9], A[9], re[3], im[3], re2[3], im2[3], vecs[9];
    for (int i = 0; i < 9; i++) J[i] = 2.385 * urand();
    memcpy(A, J, sizeof A);
    ca_eig3(J, re, im);
    if (mbd_eig(3, A, re2, im2, vecs, &err) != MBD_OK) ok = 0;
    double s = 0.0;
    for (int i = 0; i < 9; i++) s = fmax(s, fabs(J[i]));
    worst = fmax(worst, eig_diff(re, im, re2, im2) / s);
  }
  tap_ok(ok && worst < 1e-7, "ca_eig3 = mbd_eig on 200 random 3x3 matrices (max rel. diff %.2e)",
         worst);
}

static void check_outcomes(const mbd_model *m)
{
  mbd_err err = {0};
  mbd_gait_opts go;
  ca_walker w;
  mbd_gait_opts_default(&go);
  go.sim.method = MBD_INTEG_DOPRI5;
  go.sim.rtol = go.sim.atol = 1e-8;
  ca_init(&w, CA_DOPRI, 1e-3, 1e-8);
  mbd_gait *g = mbd_gait_alloc(m, &go, &err);
  /* far from the gait: too slow (falls back) and too fast (falls forward or
   * lifts off) */
  const double vs[3][3] = {{0.2015, -0.3, -0.3}, {0.2015, -3.5, -1.0}, {0.1, -2.0, -1.1205}};
  int same = g != NULL;
  for (int k = 0; g && k < 3; k++) {
    double sg[3], sh[3], per, len;
    mbd_step_info info;
    int rg = mbd_gait_map(g, vs[k], sg, &info, &err);
    int oh = ca_step_map(&w, vs[k], sh, &per, &len);
    tap_diag("v = (%g, %g, %g): engine %s (rc %d), alone %d", vs[k][0], vs[k][1], vs[k][2],
             mbd_outcome_name(info.outcome), rg, oh);
    if (ca_outcome_to_mbd(oh) != (int)info.outcome) same = 0;
  }
  tap_ok(same, "outcomes away from the gait (lift-off of the stance foot) as the engine's");

  /* basin cells: the engine's classes at a few cells of the 100 x 100 grid */
  double vstar[3] = {0.15, -1.0, -1.0}, J[9], re[3], im[3];
  int it, agree = 1;
  ca_walker wr;
  ca_init(&wr, CA_RK4, 1e-3, 0.0);
  mbd_gait_opts o0;
  mbd_gait_opts_default(&o0);
  mbd_gait *g0 = mbd_gait_alloc(m, &o0, &err);
  double ve[3] = {0.15, -1.0, -1.0};
  mbd_fp_result res;
  if (!g0 || mbd_gait_fixedpoint(g0, ve, &res, NULL, NULL, &err) != MBD_OK ||
      ca_fixedpoint(&wr, vstar, 1e-12, 30, J, re, im, &it) != 0)
    agree = 0;
  mbd_basin_spec s;
  mbd_basin_spec_default(&s);
  int classes[6] = {0};
  for (int k = 0; agree && k < 24; k++) {
    double v0[3] = {0.1 + 0.2 * (0.5 + 0.5 * urand()), -2.0 + 1.2 * (0.5 + 0.5 * urand()),
                    vstar[2]};
    double e0[3] = {v0[0], v0[1], ve[2]};
    mbd_basin_cell c;
    int ns;
    mbd_basin_cell_run(g, e0, ve, &s, &c);
    int ch = ca_basin_cell(&w, v0, vstar, 30, 1e-6, &ns);
    if (ch != (int)c.cls) agree = 0;
    if (ch >= 0 && ch < 6) classes[ch]++;
  }
  tap_ok(agree && classes[CA_B_CONVERGED] > 0 && classes[CA_B_FELL] > 0,
         "basin cells: the engine's class at 24 random cells (converged %d, fell %d, other %d)",
         classes[CA_B_CONVERGED], classes[CA_B_FELL],
         24 - classes[CA_B_CONVERGED] - classes[CA_B_FELL]);
  mbd_gait_free(g0);
  mbd_gait_free(g);
}

int main(void)
{
  char path[4096];
  mbd_err err = {0};
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/models/compass.xml", src ? src : MBD_SRCDIR);
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  if (!tap_ok(m != NULL, "load %s", path)) {
    tap_diag("%s", err.msg);
    return tap_done();
  }
  check_eom(m);
  check_maps(m, CA_RK4, 0.0);
  check_maps(m, CA_DOPRI, 1e-12);
  check_fixedpoint(m, CA_RK4, 0.0);
  check_fixedpoint(m, CA_DOPRI, 1e-12);
  check_eig3();
  check_outcomes(m);
  mbd_model_free(m);
  return tap_done();
}
