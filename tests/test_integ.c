/* tests/test_integ.c — RK4 and DOPRI5 steppers: order of convergence,
 * tolerance tracking, interpolation, FSAL/caching counts, tmax clipping,
 * the tangents carried with a step (against central differences) and every
 * error path. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "libmbd/integ/integ.h"
#include "libmbd/util/alloc.h"
#include "libmbd/util/err.h"
#include "tests/tap.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ---- problems ---------------------------------------------------------- */

static const double W = 2.385;                    /* oscillator frequency */
static const double OSC_Y0[2] = {0.731, -1.294};

static int osc(void *ctx, double t, const double *y, double *dy, mbd_err *err)
{
  const double w = *(const double *)ctx;
  (void)t;
  (void)err;
  dy[0] = y[1];
  dy[1] = -w * w * y[0];
  return MBD_OK;
}

static void osc_exact(double t0, const double *y0, double t, double *y)
{
  double c = cos(W * (t - t0)), s = sin(W * (t - t0));
  y[0] = y0[0] * c + y0[1] / W * s;
  y[1] = -y0[0] * W * s + y0[1] * c;
}

static const double G = 7.163;                    /* pendulum g/L */
static const double PEN_Y0[2] = {1.237, -0.418};

static int pendulum(void *ctx, double t, const double *y, double *dy, mbd_err *err)
{
  (void)ctx;
  (void)t;
  (void)err;
  dy[0] = y[1];
  dy[1] = -G * sin(y[0]);
  return MBD_OK;
}

static const double ECC = 0.6;                    /* Kepler, a = mu = 1 */

static int kepler(void *ctx, double t, const double *y, double *dy, mbd_err *err)
{
  double r2 = y[0] * y[0] + y[1] * y[1], r3 = r2 * sqrt(r2);
  (void)ctx;
  (void)t;
  (void)err;
  dy[0] = y[2];
  dy[1] = y[3];
  dy[2] = -y[0] / r3;
  dy[3] = -y[1] / r3;
  return MBD_OK;
}

/* Exact orbit from perihelion at t = 0 (Kepler's equation by Newton). */
static void kepler_exact(double t, double *y)
{
  double M = fmod(t, 2.0 * M_PI), E = M + ECC * sin(M), b = sqrt(1 - ECC * ECC),
         Ed;
  int i;
  for (i = 0; i < 50; i++) {
    double dE = (E - ECC * sin(E) - M) / (1.0 - ECC * cos(E));
    E -= dE;
    if (fabs(dE) < 1e-16) break;
  }
  Ed = 1.0 / (1.0 - ECC * cos(E));
  y[0] = cos(E) - ECC;
  y[1] = b * sin(E);
  y[2] = -sin(E) * Ed;
  y[3] = b * cos(E) * Ed;
}

static int blowup(void *ctx, double t, const double *y, double *dy, mbd_err *err)
{
  (void)ctx;
  (void)t;
  (void)err;
  dy[0] = y[0] * y[0];
  return MBD_OK;
}

/* Oscillator that misbehaves past ctx->wall: asks for a retry, returns an
 * error, or returns NaN. */
typedef struct {
  double wall;
  int mode;      /* 0 retry, 1 error, 2 NaN */
} bad_ctx;

static int bad(void *ctx, double t, const double *y, double *dy, mbd_err *err)
{
  const bad_ctx *b = ctx;
  double w = W;
  osc(&w, t, y, dy, err);
  if (t <= b->wall) return MBD_OK;
  if (b->mode == 0) return MBD_RETRY;
  if (b->mode == 1) return mbd_err_set(err, MBD_EMODEL, "test model: leg 2.385 broke");
  dy[1] = NAN;
  return MBD_OK;
}

/* ---- helpers ------------------------------------------------------------ */

static double maxdiff(const double *a, const double *b, size_t n)
{
  double m = 0.0;
  size_t i;
  for (i = 0; i < n; i++) m = fmax(m, fabs(a[i] - b[i]));
  return m;
}

/* Integrate from t0 to tend; returns the code of the last step. */
static int run(mbd_integ *s, mbd_ode_fn f, void *ctx, double t0, double tend,
               double *y, double h, long *nsteps, double *tout)
{
  double t = t0;
  long k = 0;
  int rc = MBD_OK;
  mbd_err e;
  while (t < tend && k < 1000000) {
    rc = mbd_integ_step(s, f, ctx, &t, y, &h, tend, &e);
    if (rc != MBD_OK) break;
    k++;
  }
  if (nsteps) *nsteps = k;
  if (tout) *tout = t;
  return rc;
}

/* RK4 error at t = 1.7 with N steps (against exact or reference yref). */
static double rk4_err(mbd_ode_fn f, void *ctx, const double *y0, long N,
                      const double *yref)
{
  double y[2] = {y0[0], y0[1]}, t;
  mbd_integ *s = mbd_integ_alloc(MBD_INTEG_RK4, 2, NULL);
  run(s, f, ctx, 0.0, 1.7, y, 1.7 / (double)N, NULL, &t);
  mbd_integ_free(s);
  return t == 1.7 ? maxdiff(y, yref, 2) : HUGE_VAL;
}

/* ---- RK4 ---------------------------------------------------------------- */

static void test_rk4_order(void)
{
  double w = W, yex[2], yref[2], e1, e2, e3, y[2], t, h;
  int k;

  osc_exact(0.0, OSC_Y0, 1.7, yex);
  e1 = rk4_err(osc, &w, OSC_Y0, 17, yex);
  e2 = rk4_err(osc, &w, OSC_Y0, 34, yex);
  e3 = rk4_err(osc, &w, OSC_Y0, 68, yex);
  tap_diag("rk4 oscillator errors %.3e %.3e %.3e", e1, e2, e3);
  tap_ok(e1 / e2 > 14 && e1 / e2 < 18, "rk4 oscillator global error ratio h/(h/2) = %.3f ~ 16", e1 / e2);
  tap_ok(e2 / e3 > 14 && e2 / e3 < 18, "rk4 oscillator global error ratio (h/2)/(h/4) = %.3f ~ 16", e2 / e3);

  {   /* reference: RK4 with 64x smaller steps than the finest run */
    double yr[2] = {PEN_Y0[0], PEN_Y0[1]};
    mbd_integ *s = mbd_integ_alloc(MBD_INTEG_RK4, 2, NULL);
    run(s, pendulum, NULL, 0.0, 1.7, yr, 1.7 / (68.0 * 64.0), NULL, &t);
    mbd_integ_free(s);
    memcpy(yref, yr, sizeof yr);
  }
  e1 = rk4_err(pendulum, NULL, PEN_Y0, 17, yref);
  e2 = rk4_err(pendulum, NULL, PEN_Y0, 34, yref);
  e3 = rk4_err(pendulum, NULL, PEN_Y0, 68, yref);
  tap_diag("rk4 pendulum errors %.3e %.3e %.3e", e1, e2, e3);
  tap_ok(e1 / e2 > 14 && e1 / e2 < 18, "rk4 pendulum global error ratio h/(h/2) = %.3f ~ 16", e1 / e2);
  tap_ok(e2 / e3 > 14 && e2 / e3 < 18, "rk4 pendulum global error ratio (h/2)/(h/4) = %.3f ~ 16", e2 / e3);

  {   /* one step from the exact state: local error O(h^5) */
    double el[3];
    mbd_integ *s = mbd_integ_alloc(MBD_INTEG_RK4, 2, NULL);
    for (k = 0; k < 3; k++) {
      h = 0.2 / (double)(1 << k);
      t = 0.41;
      osc_exact(0.0, OSC_Y0, t, y);
      mbd_integ_step(s, osc, &w, &t, y, &h, 10.0, NULL);
      osc_exact(0.0, OSC_Y0, t, yex);
      el[k] = maxdiff(y, yex, 2);
    }
    mbd_integ_free(s);
    tap_ok(el[0] / el[1] > 28 && el[0] / el[1] < 36 && el[1] / el[2] > 28 && el[1] / el[2] < 36,
           "rk4 one-step local error ratios %.2f, %.2f ~ 32", el[0] / el[1], el[1] / el[2]);
  }
}

static void test_rk4_clip(void)
{
  double w = W, y[2] = {OSC_Y0[0], OSC_Y0[1]}, t = 0.0, h = 0.3;
  int k = 0, rc = MBD_OK, hsame = 1;
  mbd_integ *s = mbd_integ_alloc(MBD_INTEG_RK4, 2, NULL);
  while (t < 1.0 && k < 10) {
    rc = mbd_integ_step(s, osc, &w, &t, y, &h, 1.0, NULL);
    if (rc) break;
    hsame = hsame && h == 0.3;
    k++;
  }
  tap_ok(rc == MBD_OK && t == 1.0, "rk4 clipped step lands exactly on tmax (t = %.17g)", t);
  tap_ok(k == 4, "rk4 h = 0.3 to tmax = 1: 4 steps (%d)", k);
  tap_ok(hsame, "rk4 clipped step leaves the suggested h = 0.3 unchanged");

  {   /* 17 steps of 1.7/17 land on 1.7 with no sliver step */
    long n;
    double yy[2] = {OSC_Y0[0], OSC_Y0[1]};
    rc = run(s, osc, &w, 0.0, 1.7, yy, 1.7 / 17.0, &n, &t);
    tap_ok(rc == MBD_OK && n == 17 && t == 1.7, "rk4 17 steps of 1.7/17 end exactly at 1.7 (%ld steps)", n);
  }
  mbd_integ_free(s);
}

static void test_rk4_interp(void)
{
  double w = W, e[3], y[2], yi[2], yex[2], y0[2], t, h, t0, t1;
  mbd_integ *s = mbd_integ_alloc(MBD_INTEG_RK4, 2, NULL);
  mbd_err err;
  int k, rc;

  for (k = 0; k < 3; k++) {
    h = 0.2 / (double)(1 << k);
    t = 0.29;
    osc_exact(0.0, OSC_Y0, t, y);
    mbd_integ_step(s, osc, &w, &t, y, &h, 10.0, NULL);
    mbd_integ_last_step(s, &t0, &t1);
    rc = mbd_integ_interp(s, t0 + 0.37 * (t1 - t0), yi, NULL);
    osc_exact(0.0, OSC_Y0, t0 + 0.37 * (t1 - t0), yex);
    e[k] = rc == MBD_OK ? maxdiff(yi, yex, 2) : HUGE_VAL;
  }
  tap_diag("rk4 Hermite errors %.3e %.3e %.3e", e[0], e[1], e[2]);
  tap_ok(e[0] / e[1] > 14 && e[0] / e[1] < 18, "rk4 Hermite interior error ratio h/(h/2) = %.3f ~ 16", e[0] / e[1]);
  tap_ok(e[1] / e[2] > 14 && e[1] / e[2] < 18, "rk4 Hermite interior error ratio (h/2)/(h/4) = %.3f ~ 16", e[1] / e[2]);

  /* end points exactly */
  t = 0.53;
  h = 0.27;
  osc_exact(0.0, OSC_Y0, t, y);
  memcpy(y0, y, sizeof y);
  mbd_integ_step(s, osc, &w, &t, y, &h, 10.0, NULL);
  mbd_integ_last_step(s, &t0, &t1);
  tap_ok(t0 == 0.53 && t1 == t, "rk4 last_step reports [%.17g, %.17g]", t0, t1);
  rc = mbd_integ_interp(s, t0, yi, NULL);
  tap_ok(rc == MBD_OK && memcmp(yi, y0, sizeof yi) == 0, "rk4 interp at t0 returns y0 exactly");
  rc = mbd_integ_interp(s, t1, yi, NULL);
  tap_ok(rc == MBD_OK && memcmp(yi, y, sizeof yi) == 0, "rk4 interp at t1 returns y1 exactly");
  rc = mbd_integ_interp(s, t1 + 1e-3, yi, &err);
  tap_ok(rc == MBD_EINVAL && err.code == MBD_EINVAL && strstr(err.msg, "outside"),
         "rk4 interp outside the step is EINVAL (%s)", err.msg);
  mbd_integ_free(s);
}

static void test_rk4_cache(void)
{
  double w = W, y[2] = {OSC_Y0[0], OSC_Y0[1]}, yi[2], t = 0.0, h = 0.0913, t0, t1;
  mbd_integ *s = mbd_integ_alloc(MBD_INTEG_RK4, 2, NULL);
  long before;
  mbd_err err;
  int k, rc;

  for (k = 0; k < 10; k++) mbd_integ_step(s, osc, &w, &t, y, &h, 100.0, NULL);
  tap_ok(mbd_integ_nfev(s) == 40, "rk4 plain loop: 4 evaluations per step (40 for 10: %ld)", mbd_integ_nfev(s));

  mbd_integ_reset(s);
  before = mbd_integ_nfev(s);
  for (k = 0; k < 10; k++) {
    mbd_integ_step(s, osc, &w, &t, y, &h, 100.0, NULL);
    mbd_integ_last_step(s, &t0, &t1);
    mbd_integ_interp(s, t0 + 0.61 * (t1 - t0), yi, NULL);
  }
  tap_ok(mbd_integ_nfev(s) - before == 41,
         "rk4 loop with one interp per step: 4 per step + the last end slope (41: %ld)",
         mbd_integ_nfev(s) - before);
  before = mbd_integ_nfev(s);
  mbd_integ_interp(s, t0 + 0.23 * (t1 - t0), yi, NULL);
  tap_ok(mbd_integ_nfev(s) == before, "rk4 second interp on the same step costs no evaluation");

  before = mbd_integ_nfev(s);
  mbd_integ_step(s, osc, &w, &t, y, &h, 100.0, NULL);
  tap_ok(mbd_integ_nfev(s) - before == 3, "rk4 step after interp reuses the end slope as k1 (3 evaluations)");

  mbd_integ_last_step(s, &t0, &t1);
  mbd_integ_interp(s, t0 + 0.5 * (t1 - t0), yi, NULL);
  y[0] += 1e-13;
  before = mbd_integ_nfev(s);
  mbd_integ_step(s, osc, &w, &t, y, &h, 100.0, NULL);
  tap_ok(mbd_integ_nfev(s) - before == 4, "rk4 y perturbed by 1e-13: fresh k1 (4 evaluations)");

  mbd_integ_last_step(s, &t0, &t1);
  mbd_integ_interp(s, t0 + 0.5 * (t1 - t0), yi, NULL);
  mbd_integ_reset(s);
  rc = mbd_integ_interp(s, t1, yi, &err);
  tap_ok(rc == MBD_EINVAL, "rk4 interp after reset is EINVAL (%s)", err.msg);
  before = mbd_integ_nfev(s);
  mbd_integ_step(s, osc, &w, &t, y, &h, 100.0, NULL);
  tap_ok(mbd_integ_nfev(s) - before == 4, "rk4 after reset: the cached end slope is forgotten (4 evaluations)");
  mbd_integ_free(s);
}

/* ---- the step's end evaluated once (mbd_integ_set_end_fn, _set_end_slope) */

/* a linear system of lin_n states (4: a size the steps are specialised to) */
static size_t lin_n;
static int lin(void *ctx, double t, const double *y, double *dy, mbd_err *err)
{
  const double w = *(const double *)ctx;
  (void)t;
  (void)err;
  for (size_t i = 0; i < lin_n; i++) dy[i] = -w * (double)(i + 1) * y[(i + 1) % lin_n] + 0.1 * y[i];
  return MBD_OK;
}

/* lin as the end function: counts its calls and keeps the point of the last */
static double end_w = W, end_t, end_y[8];
static long end_calls;
static int lin_end(void *ctx, double t, const double *y, double *dy, mbd_err *err)
{
  end_calls++;
  end_t = t;
  memcpy(end_y, y, lin_n * sizeof(double));
  return lin(ctx, t, y, dy, err);
}

static void test_end_fn(size_t n)
{
  const double y0[8] = {0.731, -1.294, 0.402, 0.918, -0.217, 0.555, 0.1, 0.2};
  double ya[8], yb[8], ta = 0.0, tb = 0.0, ha = 0.05, hb = 0.05;
  mbd_integ *a = mbd_integ_alloc(MBD_INTEG_DOPRI5, n, NULL), *b = mbd_integ_alloc(MBD_INTEG_DOPRI5, n, NULL);
  int same = 1, at_end = 1, k;
  long nf;
  lin_n = n;
  memcpy(ya, y0, sizeof ya);
  memcpy(yb, y0, sizeof yb);
  mbd_integ_set_tol(a, 1e-9, 1e-9);
  mbd_integ_set_tol(b, 1e-9, 1e-9);
  mbd_integ_set_end_fn(b, lin_end);
  end_calls = 0;
  for (k = 0; k < 40; k++) {
    int ra = mbd_integ_step(a, lin, &end_w, &ta, ya, &ha, 100.0, NULL);
    int rb = mbd_integ_step(b, lin, &end_w, &tb, yb, &hb, 100.0, NULL);
    same = same && ra == MBD_OK && rb == MBD_OK && ta == tb && ha == hb && memcmp(ya, yb, n * sizeof(double)) == 0;
    at_end = at_end && end_t == tb && memcmp(end_y, yb, n * sizeof(double)) == 0;
  }
  nf = mbd_integ_nfev(b);
  tap_ok(same, "dopri5 (%zu states) with an end function: the same steps bit for bit", n);
  tap_ok(at_end && end_calls >= 40 && nf == mbd_integ_nfev(a),
         "dopri5 (%zu states): the end function is the last evaluation, at the new point, of every step (%ld calls, %ld evaluations)",
         n, end_calls, nf);
  mbd_integ_free(a);
  mbd_integ_free(b);

  /* RK4: the caller's end slope is the next k1 and the interpolant's */
  a = mbd_integ_alloc(MBD_INTEG_RK4, n, NULL);
  b = mbd_integ_alloc(MBD_INTEG_RK4, n, NULL);
  memcpy(ya, y0, sizeof ya);
  memcpy(yb, y0, sizeof yb);
  ta = tb = 0.0;
  ha = hb = 0.01;
  int interp_same = 1, no_eval = 1;
  for (k = 0; k < 20; k++) {
    double yia[8], yib[8], dy[8], t0, t1;
    long before;
    mbd_integ_step(a, lin, &end_w, &ta, ya, &ha, 100.0, NULL);
    mbd_integ_step(b, lin, &end_w, &tb, yb, &hb, 100.0, NULL);
    lin(&end_w, tb, yb, dy, NULL);
    mbd_integ_set_end_slope(b, dy);
    mbd_integ_last_step(a, &t0, &t1);
    mbd_integ_interp(a, t0 + 0.37 * (t1 - t0), yia, NULL);
    before = mbd_integ_nfev(b);
    mbd_integ_interp(b, t0 + 0.37 * (t1 - t0), yib, NULL);
    no_eval = no_eval && mbd_integ_nfev(b) == before;
    interp_same = interp_same && memcmp(yia, yib, n * sizeof(double)) == 0 && memcmp(ya, yb, n * sizeof(double)) == 0;
  }
  tap_ok(interp_same && no_eval,
         "rk4 (%zu states) with the end slope given: the same steps and interpolants bit for bit, no evaluation for the interpolant", n);
  tap_ok(mbd_integ_nfev(b) == 1 + 3 * 20,
         "rk4 (%zu states): the given end slope is the next k1 (1 + 3 a step: %ld)", n, mbd_integ_nfev(b));
  mbd_integ_free(a);
  mbd_integ_free(b);
}

/* ---- DOPRI5 ------------------------------------------------------------- */

static void test_dopri5_tol(void)
{
  static const double tols[3] = {1e-6, 1e-9, 1e-12};
  double w = W, y[4], yex[4], t, e;
  long steps[3], nfev;
  int k, rc, j;
  mbd_integ *s;

  for (k = 0; k < 3; k++) {
    s = mbd_integ_alloc(MBD_INTEG_DOPRI5, 2, NULL);
    mbd_integ_set_tol(s, tols[k], tols[k]);
    memcpy(y, OSC_Y0, sizeof OSC_Y0);
    rc = run(s, osc, &w, 0.0, 2.6, y, 0.0, NULL, &t);
    osc_exact(0.0, OSC_Y0, 2.6, yex);
    e = maxdiff(y, yex, 2);
    tap_ok(rc == MBD_OK && t == 2.6 && e <= 100 * tols[k],
           "dopri5 oscillator rtol %.0e: error %.2e <= 100 rtol", tols[k], e);
    mbd_integ_free(s);
  }

  for (k = 0; k < 3; k++) {
    s = mbd_integ_alloc(MBD_INTEG_DOPRI5, 4, NULL);
    mbd_integ_set_tol(s, tols[k], tols[k]);
    kepler_exact(0.0, y);
    rc = run(s, kepler, NULL, 0.0, 2.0 * M_PI, y, 0.0, &steps[k], &t);
    kepler_exact(0.0, yex);
    e = maxdiff(y, yex, 4);
    nfev = mbd_integ_nfev(s);
    tap_diag("kepler rtol %.0e: %ld steps, %ld evaluations, error %.2e", tols[k], steps[k], nfev, e);
    /* The orbit amplifies phase errors near perihelion: the global error is
     * a few hundred local errors (the local error is checked below). */
    tap_ok(rc == MBD_OK && t == 2.0 * M_PI && e <= 1000 * tols[k],
           "dopri5 Kepler e=0.6 one period, rtol %.0e: error %.2e <= 1000 rtol", tols[k], e);
    /* k1 + HINIT probe + 6 per attempted step (FSAL) */
    j = (int)((nfev - 2 - 6 * steps[k]) % 6);
    tap_ok(j == 0 && nfev - 2 - 6 * steps[k] >= 0,
           "dopri5 Kepler rtol %.0e: nfev = 2 + 6 (accepted + rejected) (%ld rejected)",
           tols[k], (nfev - 2 - 6 * steps[k]) / 6);
    if (k == 0)
      tap_ok(nfev - 2 - 6 * steps[k] > 0, "dopri5 Kepler rtol 1e-6 rejects some steps (%ld)",
             (nfev - 2 - 6 * steps[k]) / 6);
    mbd_integ_free(s);
  }
  tap_ok((double)steps[1] / steps[0] > 2.5 && (double)steps[1] / steps[0] < 6.3,
         "dopri5 steps grow ~ tol^(-1/5): %ld -> %ld (ratio %.2f ~ 3.98)",
         steps[0], steps[1], (double)steps[1] / steps[0]);
  tap_ok((double)steps[2] / steps[1] > 2.5 && (double)steps[2] / steps[1] < 6.3,
         "dopri5 steps grow ~ tol^(-1/5): %ld -> %ld (ratio %.2f ~ 3.98)",
         steps[1], steps[2], (double)steps[2] / steps[1]);
}

/* Solution through (t0, y0) at t1: RK4 with 256 substeps (local reference). */
static void kepler_local(double t0, const double *y0, double t1, double *y)
{
  mbd_integ *r = mbd_integ_alloc(MBD_INTEG_RK4, 4, NULL);
  memcpy(y, y0, 4 * sizeof *y);
  run(r, kepler, NULL, t0, t1, y, (t1 - t0) / 256.0, NULL, NULL);
  mbd_integ_free(r);
}

/* max_i |a_i - ref_i| / (tol * (1 + max(|y0_i|, |ref_i|))): in units of the
 * tolerance weight the controller uses (atol = rtol = tol). */
static double werr(const double *a, const double *ref, const double *y0, double tol)
{
  double m = 0.0;
  int i;
  for (i = 0; i < 4; i++)
    m = fmax(m, fabs(a[i] - ref[i]) / (tol * (1.0 + fmax(fabs(y0[i]), fabs(ref[i])))));
  return m;
}

static void test_dopri5_dense(double tol)
{
  static const double th[3] = {0.13, 0.5, 0.87};
  double y[4], yi[4], yex[4], yl[4], y0[4], t = 0.0, h = 0.0, t0, t1;
  double emax = 0.0, eend = 0.0, lend = 0.0, lint = 0.0;
  mbd_integ *s = mbd_integ_alloc(MBD_INTEG_DOPRI5, 4, NULL);
  long before, k = 0;
  int j, rc = MBD_OK, exact_ends = 1, cost0 = 1;

  mbd_integ_set_tol(s, tol, tol);
  kepler_exact(0.0, y);
  while (t < 2.0 * M_PI && k < 100000) {
    memcpy(y0, y, sizeof y);
    rc = mbd_integ_step(s, kepler, NULL, &t, y, &h, 2.0 * M_PI, NULL);
    if (rc) break;
    k++;
    mbd_integ_last_step(s, &t0, &t1);
    kepler_exact(t1, yex);
    eend = fmax(eend, maxdiff(y, yex, 4));
    kepler_local(t0, y0, t1, yl);
    lend = fmax(lend, werr(y, yl, y0, tol));
    before = mbd_integ_nfev(s);
    for (j = 0; j < 3; j++) {
      double ti = t0 + th[j] * (t1 - t0);
      mbd_integ_interp(s, ti, yi, NULL);
      kepler_exact(ti, yex);
      emax = fmax(emax, maxdiff(yi, yex, 4));
      kepler_local(t0, y0, ti, yl);
      lint = fmax(lint, werr(yi, yl, y0, tol));
    }
    cost0 = cost0 && mbd_integ_nfev(s) == before;
    mbd_integ_interp(s, t0, yi, NULL);
    exact_ends = exact_ends && memcmp(yi, y0, sizeof yi) == 0;
    mbd_integ_interp(s, t1, yi, NULL);
    exact_ends = exact_ends && memcmp(yi, y, sizeof yi) == 0;
  }
  tap_diag("dopri5 Kepler rtol %.0e: local error %.3f tol, dense local error %.3f tol; "
           "global: interior %.2e, step ends %.2e", tol, lend, lint, emax, eend);
  tap_ok(rc == MBD_OK && lend <= 2.0,
         "dopri5 Kepler rtol %.0e: local error per step within tolerance (%.3f tol)", tol, lend);
  tap_ok(rc == MBD_OK && lint <= 5.0,
         "dopri5 Kepler rtol %.0e: dense output local error at interior points %.3f tol", tol, lint);
  tap_ok(emax <= 2.0 * eend,
         "dopri5 Kepler rtol %.0e: dense output global error %.2e comparable to the step ends' %.2e",
         tol, emax, eend);
  tap_ok(exact_ends && cost0, "dopri5 Kepler rtol %.0e: interp at t0 / t1 returns y0 / y1 exactly, "
         "interp costs no evaluation", tol);
  mbd_integ_free(s);
}

static void test_dopri5_cache(void)
{
  double w = W, y[2] = {OSC_Y0[0], OSC_Y0[1]}, t = 0.0, h = 0.01, hmax = 0.0, t0, t1;
  mbd_integ *s = mbd_integ_alloc(MBD_INTEG_DOPRI5, 2, NULL);
  long before;
  int k, all6 = 1, first;
  mbd_err err;

  mbd_integ_set_tol(s, 1e-8, 1e-8);
  before = mbd_integ_nfev(s);
  mbd_integ_step(s, osc, &w, &t, y, &h, 100.0, NULL);
  first = (int)(mbd_integ_nfev(s) - before);
  tap_ok(first == 7, "dopri5 first step with h given: k1 + 6 stages (%d)", first);
  for (k = 0; k < 30; k++) {
    before = mbd_integ_nfev(s);
    mbd_integ_step(s, osc, &w, &t, y, &h, 100.0, NULL);
    all6 = all6 && mbd_integ_nfev(s) - before == 6;
  }
  tap_ok(all6, "dopri5 FSAL: 6 evaluations per accepted step on the oscillator");

  y[1] -= 1e-13;
  before = mbd_integ_nfev(s);
  mbd_integ_step(s, osc, &w, &t, y, &h, 100.0, NULL);
  tap_ok(mbd_integ_nfev(s) - before == 7, "dopri5 y perturbed by 1e-13: fresh k1 (7 evaluations)");

  mbd_integ_reset(s);
  before = mbd_integ_nfev(s);
  mbd_integ_step(s, osc, &w, &t, y, &h, 100.0, NULL);
  tap_ok(mbd_integ_nfev(s) - before == 7, "dopri5 after reset: fresh k1 (7 evaluations)");

  {   /* a different ctx at the same y must not reuse the old k7 */
    double w2 = 1.913;
    before = mbd_integ_nfev(s);
    mbd_integ_step(s, osc, &w2, &t, y, &h, 100.0, NULL);
    tap_ok(mbd_integ_nfev(s) - before == 7, "dopri5 a new ctx forces a fresh k1 (7 evaluations)");
  }

  mbd_integ_free(s);
  s = mbd_integ_alloc(MBD_INTEG_DOPRI5, 2, NULL);
  t = 0.0;
  h = -1.0;
  memcpy(y, OSC_Y0, sizeof y);
  mbd_integ_step(s, osc, &w, &t, y, &h, 100.0, &err);
  tap_ok(mbd_integ_nfev(s) == 8 && h > 0 && t > 0,
         "dopri5 h <= 0: HINIT (k1 + probe + 6 = %ld), next h = %.3e", mbd_integ_nfev(s), h);

  mbd_integ_set_hlimits(s, 0.0, 0.0537);
  k = 0;
  while (t < 3.0 && k < 10000) {
    if (mbd_integ_step(s, osc, &w, &t, y, &h, 3.0, NULL)) break;
    mbd_integ_last_step(s, &t0, &t1);
    hmax = fmax(hmax, t1 - t0);
    k++;
  }
  tap_ok(t == 3.0 && hmax <= 0.0537 * (1 + 1e-12), "dopri5 hmax = 0.0537 respected (largest step %.17g)", hmax);
  mbd_integ_free(s);
}

static void test_dopri5_clip_hmin(void)
{
  double y[4], ysave[4], t = 0.0, h = 0.0, tsave;
  mbd_integ *s = mbd_integ_alloc(MBD_INTEG_DOPRI5, 4, NULL);
  mbd_err err;
  int rc = MBD_OK, k = 0;

  /* large-h suggestions end on a tmax that is not a step multiple */
  mbd_integ_set_tol(s, 1e-7, 1e-7);
  kepler_exact(0.0, y);
  while (t < 0.9137 && k < 10000) {
    rc = mbd_integ_step(s, kepler, NULL, &t, y, &h, 0.9137, NULL);
    if (rc) break;
    k++;
  }
  tap_ok(rc == MBD_OK && t == 0.9137, "dopri5 lands exactly on tmax = 0.9137 (t = %.17g)", t);

  /* hmin larger than the steps the tolerance needs at perihelion */
  mbd_integ_reset(s);
  mbd_integ_set_tol(s, 1e-12, 1e-12);
  mbd_integ_set_hlimits(s, 0.5, 0.0);
  kepler_exact(0.0, y);
  t = 0.0;
  h = 0.6;
  memcpy(ysave, y, sizeof y);
  tsave = t;
  rc = mbd_integ_step(s, kepler, NULL, &t, y, &h, 6.0, &err);
  tap_ok(rc == MBD_ESTEP && strstr(err.msg, "t =") && strstr(err.msg, "h ="),
         "dopri5 h < hmin is MBD_ESTEP (%s)", err.msg);
  tap_ok(t == tsave && memcmp(y, ysave, sizeof y) == 0, "dopri5 ESTEP leaves t and y unchanged");
  mbd_integ_free(s);
}

/* ---- errors ------------------------------------------------------------- */

static void test_errors_kind(mbd_integ_kind kind)
{
  const char *nm = mbd_integ_name(kind);
  double y[2], ysave[2], yi[2], yi2[2], t, h, tsave, t0, t1;
  bad_ctx b;
  mbd_integ *s = mbd_integ_alloc(kind, 2, NULL);
  mbd_err err;
  int rc;
  double w = W;

  /* always retry */
  b.wall = 0.3;
  b.mode = 0;
  memcpy(y, OSC_Y0, sizeof y);
  memcpy(ysave, y, sizeof y);
  t = tsave = 0.3;
  h = 0.2;
  rc = mbd_integ_step(s, bad, &b, &t, y, &h, 10.0, &err);
  tap_ok(rc == MBD_ESTEP && t == tsave && memcmp(y, ysave, sizeof y) == 0,
         "%s f always asking for a retry: MBD_ESTEP, state unchanged (%s)", nm, err.msg);

  /* retry that a shorter step cures */
  b.wall = 0.61;
  t = 0.3;
  h = 0.4;
  rc = mbd_integ_step(s, bad, &b, &t, y, &h, 10.0, &err);
  if (kind == MBD_INTEG_RK4)
    tap_ok(rc == MBD_OK && fabs(t - 0.4) < 1e-15 && h == 0.4,
           "rk4 retry: step shrinks to h/4 (t = %.17g), suggested h stays 0.4", t);
  else
    tap_ok(rc == MBD_OK && t > 0.3 && t <= 0.61, "dopri5 retry: step ends before the wall (t = %.17g)", t);

  /* negative code from f: code and message propagated, state unchanged */
  memcpy(y, OSC_Y0, sizeof y);
  t = 0.2;
  h = 0.2;
  mbd_integ_reset(s);
  mbd_integ_step(s, osc, &w, &t, y, &h, 10.0, NULL);
  memcpy(ysave, y, sizeof y);
  tsave = t;
  b.mode = 1;
  b.wall = tsave + 0.05;     /* inside the next step of 0.2 */
  h = 0.2;
  mbd_err_clear(&err);
  rc = mbd_integ_step(s, bad, &b, &t, y, &h, 10.0, &err);
  tap_ok(rc == MBD_EMODEL && err.code == MBD_EMODEL && strcmp(err.msg, "test model: leg 2.385 broke") == 0
         && t == tsave && memcmp(y, ysave, sizeof y) == 0,
         "%s f error propagated unchanged (%d: %s), state unchanged", nm, rc, err.msg);

  /* NaN from f: ENONFINITE, state unchanged, last step still interpolable */
  mbd_integ_last_step(s, &t0, &t1);
  mbd_integ_interp(s, t0 + 0.41 * (t1 - t0), yi, NULL);
  b.mode = 2;
  h = 0.2;
  rc = mbd_integ_step(s, bad, &b, &t, y, &h, 10.0, &err);
  tap_ok(rc == MBD_ENONFINITE && strstr(err.msg, "t =") && t == tsave && memcmp(y, ysave, sizeof y) == 0,
         "%s NaN from f: MBD_ENONFINITE, state unchanged (%s)", nm, err.msg);
  rc = mbd_integ_interp(s, t0 + 0.41 * (t1 - t0), yi2, NULL);
  tap_ok(rc == MBD_OK && memcmp(yi, yi2, sizeof yi) == 0, "%s failed step leaves the last step interpolable", nm);

  /* NaN in the state passed in */
  y[0] = NAN;
  rc = mbd_integ_step(s, osc, &w, &t, y, &h, 10.0, &err);
  tap_ok(rc == MBD_ENONFINITE, "%s NaN in y: MBD_ENONFINITE (%s)", nm, err.msg);
  memcpy(y, ysave, sizeof y);

  /* bad arguments */
  rc = mbd_integ_step(s, osc, &w, &t, y, &h, t, &err);
  tap_ok(rc == MBD_EINVAL, "%s tmax <= t: MBD_EINVAL (%s)", nm, err.msg);
  mbd_integ_free(s);

  /* y' = y^2 from 1: blows up at t = 1 */
  s = mbd_integ_alloc(kind, 1, NULL);
  {
    long n;
    double yb = 1.0, tb;
    rc = run(s, blowup, NULL, 0.0, 2.0, &yb, kind == MBD_INTEG_RK4 ? 0.01 : 0.0, &n, &tb);
    tap_ok((rc == MBD_ESTEP || rc == MBD_ENONFINITE) && n < 1000000 && tb < 1.1,
           "%s y' = y^2 past t = 1: %s after %ld steps at t = %.6f", nm, mbd_strerror(rc), n, tb);
  }
  mbd_integ_free(s);
}

static void test_errors(void)
{
  mbd_err err;
  mbd_integ *s;
  double y[2] = {OSC_Y0[0], OSC_Y0[1]}, t = 0.0, h = 0.0, w = W;
  int rc, k;

  test_errors_kind(MBD_INTEG_RK4);
  test_errors_kind(MBD_INTEG_DOPRI5);

  s = mbd_integ_alloc(MBD_INTEG_RK4, 0, &err);
  tap_ok(!s && err.code == MBD_EINVAL, "alloc n = 0: MBD_EINVAL (%s)", err.msg);
  s = mbd_integ_alloc((mbd_integ_kind)7, 2, &err);
  tap_ok(!s && err.code == MBD_EINVAL, "alloc unknown kind: MBD_EINVAL (%s)", err.msg);

  s = mbd_integ_alloc(MBD_INTEG_RK4, 2, NULL);
  rc = mbd_integ_interp(s, 0.0, y, &err);
  tap_ok(rc == MBD_EINVAL, "interp before any step: MBD_EINVAL (%s)", err.msg);
  rc = mbd_integ_step(s, osc, &w, &t, y, &h, 1.0, &err);
  tap_ok(rc == MBD_EINVAL && t == 0.0, "rk4 h = 0: MBD_EINVAL (%s)", err.msg);
  mbd_integ_free(s);

  for (k = 0; k < 2; k++) {
    mbd_integ_kind kind = k ? MBD_INTEG_DOPRI5 : MBD_INTEG_RK4;
    long i, nfail = 0, bad = 0;
    s = NULL;
    for (i = 1; i < 50 && !s; i++) {
      mbd_err_clear(&err);
      mbd_alloc_fail_after(i, 1);
      s = mbd_integ_alloc(kind, 5, &err);
      mbd_alloc_fail_after(0, 0);
      if (!s) {
        nfail++;
        if (err.code != MBD_ENOMEM || !err.msg[0]) bad++;
      }
    }
    tap_ok(s && nfail >= 1 && bad == 0,
           "%s alloc: each of %ld injected failures is MBD_ENOMEM, then success",
           mbd_integ_name(kind), nfail);
    mbd_integ_free(s);
  }

  tap_ok(strcmp(mbd_integ_name(MBD_INTEG_RK4), "rk4") == 0
         && strcmp(mbd_integ_name(MBD_INTEG_DOPRI5), "dopri5") == 0,
         "method names rk4, dopri5");
}

/* ---- tangents ------------------------------------------------------------ */

/* ∂f/∂y · dy for the Kepler problem (a = −x / r³) */
static int kepler_tan(void *ctx, double t, const double *y, const double *dydt, int nt,
                      const double *dy, size_t ldy, double *ddydt, size_t ldd, mbd_err *err)
{
  double r2 = y[0] * y[0] + y[1] * y[1], r = sqrt(r2), r3 = r2 * r, r5 = r3 * r2;
  int *calls = ctx;
  (void)t;
  (void)dydt;
  (void)err;
  for (int j = 0; j < nt; j++) {
    const double *v = dy + (size_t)j * ldy;
    double *o = ddydt + (size_t)j * ldd, xv = y[0] * v[0] + y[1] * v[1];
    o[0] = v[2];
    o[1] = v[3];
    o[2] = -v[0] / r3 + 3.0 * y[0] * xv / r5;
    o[3] = -v[1] / r3 + 3.0 * y[1] * xv / r5;
  }
  (*calls)++;
  return MBD_OK;
}

static int kepler_ctx(void *ctx, double t, const double *y, double *dy, mbd_err *err)
{
  (void)ctx;
  return kepler(NULL, t, y, dy, err);
}

/* one step of size h from y (reset first), then the interpolant at tq */
static int step_at(mbd_integ_kind kind, const double *y0, double h, double tq, double *y1,
                   double *yq)
{
  mbd_err err;
  mbd_integ *s = mbd_integ_alloc(kind, 4, &err);
  double t = 0.3, hh = h;
  int rc = s ? MBD_OK : -1;
  memcpy(y1, y0, 4 * sizeof(double));
  mbd_integ_set_tol(s, 1e-5, 1e-5);
  mbd_integ_set_hlimits(s, 0.0, h);
  if (rc == MBD_OK) rc = mbd_integ_step(s, kepler_ctx, NULL, &t, y1, &hh, 10.0, &err);
  if (rc == MBD_OK && fabs(t - (0.3 + h)) > 1e-15) rc = -2;   /* not the step asked for */
  if (rc == MBD_OK) rc = mbd_integ_interp(s, tq, yq, &err);
  mbd_integ_free(s);
  return rc;
}

static void test_tangents(mbd_integ_kind kind)
{
  const char *name = mbd_integ_name(kind);
  mbd_err err;
  double e = 0.4;
  const double y0[4] = {1.0 - e, 0.0, 0.0, sqrt((1.0 + e) / (1.0 - e))};
  /* two directions, stored with a stride of 6 (the caller's layout) */
  double dy[12] = {0.31, -0.57, 0.23, 0.71, 9, 9, -0.44, 0.18, 0.66, -0.29, 9, 9};
  double dy0[12], y[4], t = 0.3, h = 0.05, tq = 0.3 + 0.37 * h, ydot[4], dq[12];
  int calls = 0;
  memcpy(dy0, dy, sizeof dy);
  mbd_integ *s = mbd_integ_alloc(kind, 4, &err);
  memcpy(y, y0, sizeof y);
  int ok = s && mbd_integ_set_tangents(s, 2, &err) == MBD_OK;
  mbd_integ_set_tol(s, 1e-5, 1e-5);
  mbd_integ_set_hlimits(s, 0.0, h);
  ok = ok && mbd_integ_step_tangents(s, kepler_ctx, kepler_tan, &calls, &t, y, dy, 6, &h, 10.0,
                                     &err) == MBD_OK;
  ok = ok && mbd_integ_interp_tangents(s, tq, ydot, dq, 6, &err) == MBD_OK;
  if (!ok) tap_diag("%s", err.msg);
  /* the same step without tangents: the state is bit for bit the same */
  double y1[4], yq[4], yq2[4];
  int same = step_at(kind, y0, 0.05, tq, y1, yq) == MBD_OK && memcmp(y1, y, sizeof y) == 0;
  tap_ok(ok && same && dy[4] == 9 && dy[11] == 9,
         "%s tangents: the state is bit for bit the step without them; the stride's gaps "
         "are left alone", name);
  /* central differences along each direction (step and interpolant) */
  double worst = 0.0, worst_q = 0.0;
  for (int j = 0; j < 2 && ok; j++) {
    double yp[4], ym[4], p1[4], m1[4], pq[4], mq[4], eps = 1e-5;
    for (int i = 0; i < 4; i++) {
      yp[i] = y0[i] + eps * dy0[6 * j + i];
      ym[i] = y0[i] - eps * dy0[6 * j + i];
    }
    if (step_at(kind, yp, 0.05, tq, p1, pq) != MBD_OK || step_at(kind, ym, 0.05, tq, m1, mq)) {
      ok = 0;
      break;
    }
    for (int i = 0; i < 4; i++) {
      worst = fmax(worst, fabs((p1[i] - m1[i]) / (2 * eps) - dy[6 * j + i]));
      worst_q = fmax(worst_q, fabs((pq[i] - mq[i]) / (2 * eps) - dq[6 * j + i]));
    }
  }
  tap_ok(ok && worst < 1e-8 && worst_q < 1e-8,
         "%s tangents of a step and of its interpolant = central differences (%.1e, %.1e)", name,
         worst, worst_q);
  /* ydot: the time derivative of the interpolant */
  double dt = 1e-6, ydd = 0.0;
  ok = ok && step_at(kind, y0, 0.05, tq + dt, y1, yq) == MBD_OK &&
       step_at(kind, y0, 0.05, tq - dt, y1, yq2) == MBD_OK;
  for (int i = 0; i < 4 && ok; i++) ydd = fmax(ydd, fabs((yq[i] - yq2[i]) / (2 * dt) - ydot[i]));
  tap_ok(ok && ydd < 1e-8, "%s: the interpolant's time derivative = central differences (%.1e)",
         name, ydd);
  /* the end points are exact */
  ok = mbd_integ_interp_tangents(s, t, NULL, dq, 6, &err) == MBD_OK;
  tap_ok(ok && memcmp(dq, dy, 4 * sizeof(double)) == 0 && memcmp(dq + 6, dy + 6, 4 * sizeof(double)) == 0,
         "%s: the interpolated tangents at the end of the step are the step's", name);
  /* without tangents reserved / after a step without them: refused */
  mbd_integ *u = mbd_integ_alloc(kind, 4, &err);
  double tt = 0.0, hu = 0.01, yu[4];
  memcpy(yu, y0, sizeof yu);
  int rc1 = mbd_integ_step_tangents(u, kepler_ctx, kepler_tan, &calls, &tt, yu, dy, 6, &hu, 1.0,
                                    &err);
  int rc2 = mbd_integ_step(u, kepler_ctx, NULL, &tt, yu, &hu, 1.0, &err) == MBD_OK
                ? mbd_integ_interp_tangents(u, tt, NULL, dq, 6, &err)
                : 0;
  tap_ok(rc1 == MBD_EINVAL && rc2 == MBD_EINVAL,
         "%s: a step with tangents none reserved, or their interpolant after a step without "
         "them, is MBD_EINVAL: %s", name, err.msg);
  mbd_integ_free(u);
  mbd_integ_free(s);
}

int main(void)
{
  test_rk4_order();
  test_rk4_clip();
  test_rk4_interp();
  test_rk4_cache();
  test_dopri5_tol();
  test_dopri5_dense(1e-6);
  test_dopri5_dense(1e-9);
  test_dopri5_dense(1e-12);
  test_dopri5_cache();
  test_dopri5_clip_hmin();
  test_tangents(MBD_INTEG_RK4);
  test_tangents(MBD_INTEG_DOPRI5);
  test_end_fn(4);
  test_end_fn(5);   /* (a size of the generic loops) */
  test_errors();
  return tap_done();
}
