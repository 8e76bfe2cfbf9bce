/* tests/test_bicycle.c — models/bicycle.xml, the Whipple–Carvallo benchmark
 * bicycle of Meijaard, Papadopoulos, Ruina & Schwab (Proc. R. Soc. A 463,
 * 2007), from the XML alone (issue 14 item 6):
 *  - the eigenvalues of the engine's linearisation (mbd-run linearize, roll
 *    and steer) at v = 0 ... 10 m/s equal those of the published matrices
 *    M q'' + v C1 q' + (g K0 + v^2 K2) q = 0 to 1e-9;
 *  - the weave and capsize speeds to 1e-8;
 *  - a nonlinear simulation from a small lean rate decays at 4.6 m/s (inside
 *    the self-stable range) and grows at 3 m/s (weave unstable);
 *  - the energy is conserved to 1e-9 relative over 10 s with dopri5
 *    (rolling without slip does no work). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

/* the benchmark's published matrices (roll, steer), row-major */
static const double M[4] = {80.81722, 2.31941332208709, 2.31941332208709, 0.29784188199686};
static const double C1[4] = {0, 33.86641391492494, -0.85035641456978, 1.68540397397560};
static const double K0[4] = {-80.95, -2.59951685249872, -2.59951685249872, -0.80329488458618};
static const double K2[4] = {0, 76.59734589573222, 0, 2.65431523794604};
static const double G = 9.81, V_WEAVE = 4.29238253634111, V_CAPSIZE = 6.02426201538837;

/* eigenvalues of the published first-order system at speed v */
static int published(double v, double *re, double *im)
{
  double det = M[0] * M[3] - M[1] * M[2];
  double Mi[4] = {M[3] / det, -M[1] / det, -M[2] / det, M[0] / det};
  double A[16] = {0};   /* column-major 4 x 4: [0 I; -Mi K, -Mi C] */
  A[0 + 2 * 4] = A[1 + 3 * 4] = 1.0;
  for (int i = 0; i < 2; i++)
    for (int j = 0; j < 2; j++) {
      double k = 0.0, c = 0.0;
      for (int l = 0; l < 2; l++) {
        k += Mi[2 * i + l] * (G * K0[2 * l + j] + v * v * K2[2 * l + j]);
        c += Mi[2 * i + l] * v * C1[2 * l + j];
      }
      A[(2 + i) + j * 4] = -k;
      A[(2 + i) + (2 + j) * 4] = -c;
    }
  mbd_err err;
  return mbd_eig(4, A, re, im, NULL, &err);
}

/* the distance between two spectra of n eigenvalues: each of a matched to
 * its nearest unused one of b */
static double spectrum_dist(int n, const double *ar, const double *ai, const double *br, const double *bi)
{
  int used[8] = {0};
  double worst = 0.0;
  for (int i = 0; i < n; i++) {
    int best = -1;
    double bd = INFINITY;
    for (int j = 0; j < n; j++) {
      double dd = hypot(ar[i] - br[j], ai[i] - bi[j]);
      if (!used[j] && dd < bd) bd = dd, best = j;
    }
    if (best < 0) return INFINITY;
    used[best] = 1;
    worst = fmax(worst, bd);
  }
  return worst;
}

static mbd_model *load(size_t nset, const char *const *set)
{
  char path[4096];
  mbd_err err;
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/models/bicycle.xml", src ? src : MBD_SRCDIR);
  mbd_model *m = mbd_model_load(path, nset, set, &err);
  if (!m) tap_diag("%s", err.msg);
  return m;
}

static void test_eigenvalues(void)
{
  mbd_model *m = load(0, NULL);
  mbd_err err;
  mbd_lin_opts lo;
  mbd_lin_opts_default(&lo);
  mbd_lin *L = m ? mbd_lin_alloc(m, &lo, &err) : NULL;
  int iv = m ? mbd_model_find_p(m, "v") : -1;
  int coords[2] = {m ? mbd_model_find_q(m, "roll") : -1, m ? mbd_model_find_q(m, "steer") : -1};
  int ok = L && iv >= 0 && coords[0] >= 0 && coords[1] >= 0;
  double worst = 0.0, wv = 0.0;
  for (int k = 0; ok && k <= 20; k++) {
    double v = 0.5 * k, pr[4], pi[4];
    mbd_lin_result r;
    mbd_lin_data(L)->p[iv] = v;
    ok = mbd_lin_point(L, &err) == MBD_OK && mbd_lin_choose(L, 2, coords, -1, NULL, NULL, &err) == MBD_OK &&
         mbd_lin_eval(L, 0, &r, &err) == MBD_OK && r.n == 4 && published(v, pr, pi) == MBD_OK;
    if (!ok) break;
    double dd = spectrum_dist(4, r.re, r.im, pr, pi);
    if (!(dd <= worst)) worst = dd, wv = v;
    if (k == 4 || k == 9 || k == 12)
      tap_diag("v = %g: %.12g%+.12gi, %.12g%+.12gi, %.12g%+.12gi, %.12g%+.12gi", v, r.re[0], r.im[0], r.re[1],
               r.im[1], r.re[2], r.im[2], r.re[3], r.im[3]);
  }
  if (!ok) tap_diag("%s", err.msg);
  tap_ok(ok && worst <= 1e-9,
         "the engine's eigenvalues at v = 0, 0.5, ..., 10 m/s are the published matrices' (max distance %.3g at "
         "v = %g)", worst, wv);
  /* weave and capsize speeds */
  mbd_lin_crossing cr[8];
  int nc = 0;
  ok = ok && mbd_lin_param_run(L, iv, 0.0, 10.0, 100, 2, coords, -1, NULL, NULL, NULL, NULL, NULL, NULL, cr, 8,
                               &nc, NULL, NULL, &err) == MBD_OK;
  double weave = NAN, capsize = NAN;
  for (int i = 0; ok && i < nc; i++) {
    if (cr[i].kind == MBD_LIN_CROSS_HOPF && !cr[i].to_unstable) weave = cr[i].param;
    if (cr[i].kind == MBD_LIN_CROSS_REAL && cr[i].to_unstable) capsize = cr[i].param;
  }
  tap_ok(ok && fabs(weave - V_WEAVE) <= 1e-8,
         "weave speed %.14g m/s (published %.14g; difference %.2g)", weave, V_WEAVE, weave - V_WEAVE);
  tap_ok(ok && fabs(capsize - V_CAPSIZE) <= 1e-8,
         "capsize speed %.14g m/s (published %.14g; difference %.2g)", capsize, V_CAPSIZE, capsize - V_CAPSIZE);
  tap_ok(ok && nc == 2, "two stability changes between 0 and 10 m/s (found %d)", nc);
  mbd_lin_free(L);
  mbd_model_free(m);
}

/* ---- the nonlinear motion ---- */

typedef struct {
  int iroll;
  double e0, drift, scale;
  double roll_max_early;  /* max |roll| over the first two seconds */
  double roll_max_late;   /* max |roll| over the last second */
  double tmax, early;
} obs;

static int watch(void *ctx, const mbd_model *m, const mbd_data *d, const mbd_event *ev)
{
  obs *o = ctx;
  (void)ev;
  mbd_data *w = (mbd_data *)d;
  double e = mbd_energy(m, w);
  if (isnan(o->e0)) o->e0 = e;
  o->drift = fmax(o->drift, fabs(e - o->e0));
  if (d->t <= o->early) o->roll_max_early = fmax(o->roll_max_early, fabs(d->q[o->iroll]));
  if (d->t >= o->tmax - 1.0) o->roll_max_late = fmax(o->roll_max_late, fabs(d->q[o->iroll]));
  return 0;
}

static int run(double v, double droll, double tmax, double early, obs *o, mbd_sim_result *res)
{
  char sv[64], sr[64];
  snprintf(sv, sizeof sv, "v=%.17g", v);
  snprintf(sr, sizeof sr, "droll=%.17g", droll);
  const char *set[2] = {sv, sr};
  mbd_model *m = load(2, set);
  mbd_err err;
  mbd_data *d = m ? mbd_data_alloc(m, &err) : NULL;
  int rc = d ? mbd_initial_state(m, d, &err) : -1;
  mbd_sim_opts so;
  mbd_sim_opts_default(&so);
  so.method = MBD_INTEG_DOPRI5;
  so.rtol = so.atol = 1e-12;
  so.step_time_max = 2 * tmax;
  mbd_sim *s = rc == MBD_OK ? mbd_sim_alloc(m, &so, &err) : NULL;
  memset(o, 0, sizeof *o);
  o->e0 = NAN;
  o->tmax = tmax;
  o->early = early;
  o->iroll = m ? mbd_model_find_q(m, "roll") : 0;
  if (s) {
    mbd_sim_set_observer(s, watch, o);
    rc = mbd_sim_run(s, d, 0, tmax, res, &err);
    o->scale = fabs(o->e0);
  } else rc = rc ? rc : -1;
  if (rc) tap_diag("v = %g: %s", v, err.msg);
  mbd_sim_free(s);
  mbd_data_free(d);
  mbd_model_free(m);
  return rc;
}

static void test_motion(void)
{
  obs o;
  mbd_sim_result r;
  int rc = run(4.6, 0.5, 10.0, 2.0, &o, &r);
  tap_ok(rc == MBD_OK && r.outcome == MBD_OUT_COMPLETED && o.roll_max_late < 0.1 * o.roll_max_early,
         "4.6 m/s, roll rate 0.5 rad/s at the start: the lean decays (max |roll| %.3g rad over the first 2 s, "
         "%.3g rad over the last second of 10)", o.roll_max_early, o.roll_max_late);
  tap_ok(rc == MBD_OK && o.drift <= 1e-9 * o.scale,
         "4.6 m/s: energy conserved over 10 s with dopri5 (drift %.3g J of %.6g J, relative %.2g)", o.drift,
         o.scale, o.drift / o.scale);
  rc = run(3.0, 0.01, 4.0, 1.0, &o, &r);
  tap_ok(rc == MBD_OK && o.roll_max_late > 5 * o.roll_max_early,
         "3 m/s, roll rate 0.01 rad/s at the start: the weave grows (max |roll| %.3g rad over the first second, "
         "%.3g rad over the last second of 4; outcome %s)", o.roll_max_early, o.roll_max_late,
         mbd_outcome_name(r.outcome));
}

int main(void)
{
  test_eigenvalues();
  test_motion();
  return tap_done();
}
