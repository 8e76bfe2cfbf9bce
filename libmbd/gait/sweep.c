/* libmbd/gait/sweep.c — continuation of the fixed point along a parameter,
 * with detection and location of bifurcations (see gait.h).
 *
 * Parameters are inputs of the model's tapes, so a sweep only writes d->p:
 * nothing is recompiled. */
#include <math.h>
#include <string.h>

#include "libmbd/gait/gait.h"

const char *mbd_bif_name(mbd_bif_kind k)
{
  switch (k) {
  case MBD_BIF_NONE: return "none";
  case MBD_BIF_FOLD: return "fold";
  case MBD_BIF_FLIP: return "flip";
  case MBD_BIF_NS: return "neimark-sacker";
  }
  return "?";
}

/* Newton at parameter value p from v (in/out). */
static int solve_at(mbd_gait *g, int ip, double p, double *v, mbd_sweep_point *pt)
{
  mbd_fp_result r;
  mbd_err e;
  int nv = mbd_gait_nv(g);
  mbd_gait_data(g)->p[ip] = p;
  memset(pt, 0, sizeof *pt);
  pt->param = p;
  if (mbd_gait_fixedpoint(g, v, &r, NULL, NULL, &e) != MBD_OK || !r.converged) return -1;
  pt->ok = 1;
  memcpy(pt->v, v, (size_t)nv * sizeof(double));
  memcpy(pt->re, r.re, (size_t)nv * sizeof(double));
  memcpy(pt->im, r.im, (size_t)nv * sizeof(double));
  pt->max_abs = r.max_abs;
  pt->stable = r.stable;
  pt->iterations = r.iterations;
  pt->period = r.info.period;
  pt->length = r.info.length;
  return 0;
}

/* Test functions whose sign changes at a bifurcation:
 *   fold  det(I − J) = Π (1 − λ)            (a real eigenvalue crosses +1)
 *   flip  det(I + J) = Π (1 + λ)            (a real eigenvalue crosses −1)
 *   NS    Π_{i<j} (λ_i λ_j − 1)             (the bialternate product: zero when
 *         a complex pair reaches |λ| = 1 — or a real pair λ_i λ_j = 1, a
 *         neutral saddle, which classify_ns rejects).  Continuous across the
 *         collision of a complex pair on the real axis, unlike Π (|λ|² − 1). */
static void tests_of(int n, const mbd_sweep_point *pt, double t[3])
{
  double fold = 1.0, flip = 1.0, nsr = 1.0, nsi = 0.0;
  for (int i = 0; i < n; i++) {
    double ar = 1.0 - pt->re[i], br = 1.0 + pt->re[i];
    if (pt->im[i] == 0.0) {
      fold *= ar;
      flip *= br;
    } else if (pt->im[i] > 0.0) {
      /* a pair contributes |1 − λ|² and |1 + λ|² > 0 */
      fold *= ar * ar + pt->im[i] * pt->im[i];
      flip *= br * br + pt->im[i] * pt->im[i];
    }
    for (int j = i + 1; j < n; j++) {
      double pr = pt->re[i] * pt->re[j] - pt->im[i] * pt->im[j] - 1.0;
      double pi = pt->re[i] * pt->im[j] + pt->im[i] * pt->re[j];
      double r = nsr * pr - nsi * pi, im = nsr * pi + nsi * pr;
      nsr = r;
      nsi = im;
    }
  }
  t[0] = fold;
  t[1] = flip;
  t[2] = nsr;
}

/* A Neimark–Sacker point has a complex pair on the unit circle. */
static int classify_ns(int n, const mbd_sweep_point *pt)
{
  for (int i = 0; i < n; i++)
    if (pt->im[i] > 1e-8 && fabs(hypot(pt->re[i], pt->im[i]) - 1.0) < 1e-3) return 1;
  return 0;
}

static int locate(mbd_gait *g, int ip, int kind, const mbd_sweep_point *a, const mbd_sweep_point *b,
                  mbd_bifurcation *out)
{
  int n = mbd_gait_nv(g);
  mbd_sweep_point lo = *a, hi = *b, mid;
  double tl[3], th[3], tm[3];
  tests_of(n, &lo, tl);
  tests_of(n, &hi, th);
  for (int it = 0; it < 60; it++) {
    double pm = 0.5 * (lo.param + hi.param), v[MBD_GAIT_MAX_NV];
    if (fabs(hi.param - lo.param) <= 1e-10 * fmax(1.0, fabs(pm))) break;
    for (int i = 0; i < n; i++) v[i] = 0.5 * (lo.v[i] + hi.v[i]);
    if (solve_at(g, ip, pm, v, &mid) != 0) break;
    tests_of(n, &mid, tm);
    if ((tm[kind] > 0) == (tl[kind] > 0)) {
      lo = mid;
      memcpy(tl, tm, sizeof tl);
    } else {
      hi = mid;
      memcpy(th, tm, sizeof th);
    }
  }
  out->kind = (mbd_bif_kind)(kind + 1);
  out->param = 0.5 * (lo.param + hi.param);
  for (int i = 0; i < n; i++) out->v[i] = 0.5 * (lo.v[i] + hi.v[i]);
  if (kind == 2 && !classify_ns(n, &hi) && !classify_ns(n, &lo)) return 1;   /* neutral saddle */
  return 0;
}

int mbd_gait_sweep(mbd_gait *g, int ip, double a, double b, int n, const double *v0,
                   mbd_sweep_point *pts, mbd_bifurcation *bifs, int max_bifs, int *n_bifs,
                   mbd_sweep_observer obs, void *ctx, mbd_err *err)
{
  const int nv = mbd_gait_nv(g);
  mbd_data *d = mbd_gait_data(g);
  double saved, v[MBD_GAIT_MAX_NV];
  int last = -1, prev = -1;
  if (ip < 0 || n < 1 || !isfinite(a) || !isfinite(b))
    return mbd_err_set(err, MBD_EINVAL, "sweep: bad parameter index or range");
  saved = d->p[ip];
  *n_bifs = 0;
  memcpy(v, v0, (size_t)nv * sizeof(double));
  for (int i = 0; i < n; i++) {
    double p = n == 1 ? a : a + (b - a) * i / (n - 1);
    /* secant predictor from the last two solutions */
    if (last >= 0 && prev >= 0) {
      double s = (p - pts[last].param) / (pts[last].param - pts[prev].param);
      for (int k = 0; k < nv; k++) v[k] = pts[last].v[k] + s * (pts[last].v[k] - pts[prev].v[k]);
    } else if (last >= 0) {
      memcpy(v, pts[last].v, (size_t)nv * sizeof(double));
    }
    if (solve_at(g, ip, p, v, &pts[i]) != 0 && last >= 0) {
      /* retry from the last solution itself */
      memcpy(v, pts[last].v, (size_t)nv * sizeof(double));
      solve_at(g, ip, p, v, &pts[i]);
    }
    pts[i].param = p;
    if (pts[i].ok) {
      if (last >= 0 && last == i - 1) {
        double t0[3], t1[3];
        tests_of(nv, &pts[last], t0);
        tests_of(nv, &pts[i], t1);
        for (int k = 0; k < 3; k++)
          if ((t0[k] > 0) != (t1[k] > 0) && *n_bifs < max_bifs) {
            if (locate(g, ip, k, &pts[last], &pts[i], &bifs[*n_bifs]) == 0) {
              bifs[*n_bifs].index = i;
              (*n_bifs)++;
            }
          }
      }
      prev = last;
      last = i;
    } else {
      prev = -1;   /* restart the predictor after a gap */
    }
    if (obs && obs(ctx, i, n, &pts[i])) break;
  }
  d->p[ip] = saved;
  return MBD_OK;
}
