/* libmbd/gait/sweep.c — continuation of the fixed point along a parameter,
 * with detection and location of bifurcations (see gait.h).
 *
 * Parameters are inputs of the model's tapes, so a sweep only writes d->p:
 * nothing is recompiled. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/gait/gait.h"

#ifdef _OPENMP
#include <omp.h>
#endif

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

/* Newton's first step is at most *ctx (else it stops) */
static int first_step_within(void *ctx, const mbd_fp_iter *it)
{
  return it->iter == 0 && !(it->step <= *(const double *)ctx);
}

/* Newton at parameter value p from v (in/out); with max_first, given up
 * when its first step is longer than that (a guess that is no good). */
static int solve_at_within(mbd_gait *g, int ip, double p, double *v, mbd_sweep_point *pt, double max_first)
{
  mbd_fp_result r;
  mbd_err e;
  int nv = mbd_gait_nv(g);
  mbd_gait_data(g)->p[ip] = p;
  memset(pt, 0, sizeof *pt);
  pt->param = p;
  if (mbd_gait_fixedpoint(g, v, &r, isfinite(max_first) ? first_step_within : NULL, &max_first, &e) != MBD_OK ||
      !r.converged)
    return -1;
  pt->ok = 1;
  memcpy(pt->v, v, (size_t)nv * sizeof(double));
  memcpy(pt->re, r.re, (size_t)nv * sizeof(double));
  memcpy(pt->im, r.im, (size_t)nv * sizeof(double));
  pt->max_abs = r.max_abs;
  pt->stable = r.stable;
  pt->iterations = r.iterations;
  pt->period = r.info.period;
  pt->length = r.info.length;
  pt->family = r.family;
  return 0;
}

static int solve_at(mbd_gait *g, int ip, double p, double *v, mbd_sweep_point *pt)
{
  return solve_at_within(g, ip, p, v, pt, INFINITY);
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
  /* the eigenvalues 1 of a family of fixed points (pt->family of them, the
   * real ones nearest to 1) are 1 all along the branch: left out */
  unsigned char skip[MBD_GAIT_MAX_NV];
  mbd_gait_family_eigs(n, pt->re, pt->im, pt->family, skip);
  for (int i = 0; i < n; i++) {
    if (skip[i]) continue;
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
      if (skip[j]) continue;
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

/* The eigenvalue of a bifurcation of kind k (0 fold, 1 flip, 2 NS) is at the
 * point: a real one near +1 or -1, or a complex pair on the unit circle. */
static int critical(int n, int kind, const mbd_sweep_point *pt)
{
  if (kind == 2) return classify_ns(n, pt);
  for (int i = 0; i < n; i++)
    if (pt->im[i] == 0.0 && fabs(pt->re[i] - (kind == 0 ? 1.0 : -1.0)) < 1e-3) return 1;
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
  /* The Illinois variant of regula falsi on the test function, which is
   * smooth along the branch (superlinear, where bisection gains one bit a
   * solve): the root of the secant through the bracket's ends, the value
   * kept at an end that stays twice halved, a step at least tol/2 inside
   * the bracket (so that a root found to tol closes it); a test value that
   * is not finite bisects.  Newton starts from the linear interpolation
   * between the ends' solutions. */
  double fl = tl[kind], fh = th[kind];
  int side = 0;
  for (int it = 0; it < 60; it++) {
    double w = hi.param - lo.param, pm = 0.5 * (lo.param + hi.param), v[MBD_GAIT_MAX_NV];
    double tol = 1e-10 * fmax(1.0, fabs(pm));
    if (fabs(w) <= tol) break;
    if (isfinite(fl) && isfinite(fh) && fl != fh) {
      double s = fl / (fl - fh);
      if (s > 0.0 && s < 1.0) pm = lo.param + s * w;
      /* at least tol/2 inside: a root found to tol then closes the bracket */
      if (fabs(pm - lo.param) < 0.5 * tol) pm = lo.param + copysign(0.5 * tol, w);
      if (fabs(hi.param - pm) < 0.5 * tol) pm = hi.param - copysign(0.5 * tol, w);
    }
    double s = (pm - lo.param) / w;
    for (int i = 0; i < n; i++) v[i] = lo.v[i] + s * (hi.v[i] - lo.v[i]);
    if (solve_at(g, ip, pm, v, &mid) != 0) break;
    tests_of(n, &mid, tm);
      if ((tm[kind] > 0) == (tl[kind] > 0)) {
      lo = mid;
      memcpy(tl, tm, sizeof tl);
      fl = tm[kind];
      if (side == -1) fh *= 0.5;
      side = -1;
    } else {
      hi = mid;
      memcpy(th, tm, sizeof th);
      fh = tm[kind];
      if (side == 1) fl *= 0.5;
      side = 1;
    }
  }
  out->kind = (mbd_bif_kind)(kind + 1);
  out->param = 0.5 * (lo.param + hi.param);
  for (int i = 0; i < n; i++) out->v[i] = 0.5 * (lo.v[i] + hi.v[i]);
  /* confirmed only if the bracket closed on one branch (its ends came
   * together as the parameter interval shrank: no jump between branches)
   * and the critical eigenvalue is there */
  double gap = 0.0, gap0 = 0.0, scale = 1.0;
  for (int i = 0; i < n; i++) {
    gap = fmax(gap, fabs(lo.v[i] - hi.v[i]));
    gap0 = fmax(gap0, fabs(a->v[i] - b->v[i]));
    scale = fmax(scale, fabs(lo.v[i]));
  }
  if (!(gap <= 1e-3 * gap0 + 1e-8 * scale)) return 1;
  if (!critical(n, kind, &lo) && !critical(n, kind, &hi)) return 1;   /* e.g. a neutral saddle */
  return 0;
}

static double grid(double a, double b, int n, int i) { return n == 1 ? a : a + (b - a) * i / (n - 1); }

/* The guess for the point at p from the last two good solutions (secant),
 * the last one alone, or v0. */
static void predict(int nv, const mbd_sweep_point *pts, int last, int prev, double p, const double *v0,
                    double *v)
{
  if (last >= 0 && prev >= 0) {
    double s = (p - pts[last].param) / (pts[last].param - pts[prev].param);
    for (int k = 0; k < nv; k++) v[k] = pts[last].v[k] + s * (pts[last].v[k] - pts[prev].v[k]);
  } else if (last >= 0) {
    memcpy(v, pts[last].v, (size_t)nv * sizeof(double));
  } else {
    memcpy(v, v0, (size_t)nv * sizeof(double));
  }
}

/* The predictor of the sweep's points: the polynomial through the last
 * good points of the branch (hist[0] the newest) at p, by Lagrange's
 * formula, of the given order (0: the last point; 1: the secant); the last
 * point where two of them share a parameter value (a sweep from a to a). */
#define SWEEP_ORDER 4
static void extrapolate(int nv, const mbd_sweep_point *pts, const int *hist, int order, double p, double *v)
{
  for (int j = 0; j <= order; j++)
    for (int k = 0; k < j; k++)
      if (!(pts[hist[j]].param != pts[hist[k]].param)) order = 0;
  memset(v, 0, (size_t)nv * sizeof(double));
  for (int j = 0; j <= order; j++) {
    double w = 1.0, pj = pts[hist[j]].param;
    for (int k = 0; k <= order; k++)
      if (k != j) w *= (p - pts[hist[k]].param) / (pj - pts[hist[k]].param);
    for (int i = 0; i < nv; i++) v[i] += w * pts[hist[j]].v[i];
  }
}

/* The order of the predictor from the nh points of the history: the one
 * (1 .. SWEEP_ORDER) that would have predicted the newest point best from
 * the ones before it.  On a smooth branch sampled finely each order gains
 * a factor of about the spacing over the last; where the spacing is coarse
 * for the branch's curvature the higher orders lose, and Newton from a bad
 * guess costs many Jacobians or fails.  Two points: the secant; one: itself. */
static int predictor_order(int nv, const mbd_sweep_point *pts, const int *hist, int nh)
{
  int best = nh >= 2 ? 1 : nh - 1;
  double best_err = INFINITY, v[MBD_GAIT_MAX_NV];
  for (int q = 1; q <= SWEEP_ORDER && q + 2 <= nh; q++) {
    double e = 0.0;
    extrapolate(nv, pts, hist + 1, q, pts[hist[0]].param, v);
    for (int i = 0; i < nv; i++) e = fmax(e, fabs(v[i] - pts[hist[0]].v[i]));
    if (e < best_err) {   /* NaN: not better */
      best_err = e;
      best = q;
    }
  }
  return best;
}

/* Two solutions are the same point of a branch. */
static int same_point(int n, const mbd_sweep_point *x, const mbd_sweep_point *y)
{
  double d = 0.0, scale = 1.0;
  for (int i = 0; i < n; i++) {
    d = fmax(d, fabs(x->v[i] - y->v[i]));
    scale = fmax(scale, fabs(x->v[i]));
  }
  return d <= 1e-6 * scale;   /* NaN: not the same */
}

/* Natural-parameter continuation with step control from point a (ap: the
 * good point before it, or NULL) to the parameter of *pt: a step is taken
 * when two half steps (the second predicted by the secant through the
 * first) reach the same solution as the whole step, else it is halved.
 * *pt, solved once from a predictor over the whole interval, may have
 * jumped to another branch: it is replaced by the point the continuation
 * reaches when that differs.  Returns 0, or -1 when the branch of a cannot
 * be followed to pt's parameter (it ends: a fold) — *pt is then unchanged. */
static int bridge(mbd_gait *g, int ip, int nv, const mbd_sweep_point *a, const mbd_sweep_point *ap,
                  mbd_sweep_point *pt)
{
  mbd_sweep_point cur = *a, prv, x1, xm, x2;
  const double target = pt->param, span = target - a->param;
  double h = span, v[MBD_GAIT_MAX_NV];
  int have_prev = ap && ap->ok, first = 1;
  prv = have_prev ? *ap : *a;
  for (int it = 0; it < 200 && cur.param != target; it++) {
    double p1 = fabs(target - cur.param) <= fabs(h) * (1.0 + 1e-12) ? target : cur.param + h;
    double pm = 0.5 * (cur.param + p1);
    int ok1, okm, ok2 = 0;
    if (first && p1 == target) {
      x1 = *pt;
      ok1 = pt->ok;
    } else {
      predict(nv, (mbd_sweep_point[2]){prv, cur}, 1, have_prev ? 0 : -1, p1, NULL, v);
      ok1 = solve_at(g, ip, p1, v, &x1) == 0;
    }
    first = 0;
    predict(nv, (mbd_sweep_point[2]){prv, cur}, 1, have_prev ? 0 : -1, pm, NULL, v);
    okm = solve_at(g, ip, pm, v, &xm) == 0;
    if (okm) {
      predict(nv, (mbd_sweep_point[2]){cur, xm}, 1, 0, p1, NULL, v);
      ok2 = solve_at(g, ip, p1, v, &x2) == 0;
    }
    if (ok1 && okm && ok2 && same_point(nv, &x1, &x2)) {
      prv = cur;
      have_prev = 1;
      cur = x2;
      h *= 2.0;
      continue;
    }
    h *= 0.5;
    if (!(fabs(h) >= 1e-6 * fabs(span))) return -1;
  }
  if (cur.param != target) return -1;
  if (!same_point(nv, &cur, pt)) {
    cur.branch = pt->branch;
    *pt = cur;
  }
  return 0;
}

/* The branch of point a (good) is lost at the parameter of point b (no fixed
 * point there).  Natural-parameter continuation cannot pass a fold, where
 * the branch turns back, and there Newton fails without any sign change
 * between two good points to locate: follow the branch from a by
 * pseudo-arclength continuation over the step and a step back, and if it
 * turns back at a fold inside (a, b], report that fold (index i).  A
 * non-smooth end (a walker that falls, an event that changes) finds none. */
static void branch_end(mbd_gait *g, int ip, const mbd_sweep_point *a, double pb, int i, mbd_bifurcation *bifs,
                       int max_bifs, int *n_bifs)
{
  mbd_data *d = mbd_gait_data(g);
  double span = pb - a->param, saved = d->p[ip];
  if (*n_bifs >= max_bifs || !(span != 0.0)) return;
  mbd_arc_opts o;
  mbd_arc_opts_default(&o);
  o.pmin = fmin(a->param - span, pb);
  o.pmax = fmax(a->param - span, pb);
  o.dir = span > 0 ? 1 : -1;
  o.max_points = 24;
  o.ds = 0;   /* the first step advances p by a tenth of the span or so */
  mbd_sweep_point pts[24];
  mbd_bifurcation fb[4];
  int np = 0, nb = 0;
  d->p[ip] = a->param;
  if (mbd_gait_arclength(g, ip, &o, a->v, pts, &np, fb, 4, &nb, NULL, NULL, NULL) == MBD_OK)
    for (int k = 0; k < nb && *n_bifs < max_bifs; k++)
      if (fb[k].kind == MBD_BIF_FOLD && (fb[k].param - a->param) * (pb - fb[k].param) >= 0.0) {
        bifs[*n_bifs] = fb[k];
        bifs[*n_bifs].index = i;
        (*n_bifs)++;
        break;
      }
  d->p[ip] = saved;
}

/* Point i after the points before it: locate the bifurcations between it and
 * its predecessor, advance the predictor's history (hist[0 .. *nh - 1]: the
 * last good points of the branch, newest first; hist[0] the last good point).
 * A test function that changes sign is first checked by continuation with
 * step control (bridge): the point may have been solved on another branch,
 * and a bifurcation is only reported between two points of one branch,
 * located and confirmed (locate). */
static void advance(mbd_gait *g, int ip, int nv, mbd_sweep_point *pts, int i, int *hist, int *nh,
                    mbd_bifurcation *bifs, int max_bifs, int *n_bifs)
{
  int last = *nh > 0 ? hist[0] : -1;
  if (!pts[i].ok) {
    /* the branch is lost after a good point: a fold it turned back at? */
    if (last >= 0 && last == i - 1) branch_end(g, ip, &pts[last], pts[i].param, i, bifs, max_bifs, n_bifs);
    if (*nh > 1) *nh = 1;   /* restart the predictor after a gap (from the last good point) */
    return;
  }
  if (last >= 0 && last == i - 1) {
    double t0[3], t1[3];
    int change = 0;
    tests_of(nv, &pts[last], t0);
    tests_of(nv, &pts[i], t1);
    for (int k = 0; k < 3; k++) change |= (t0[k] > 0) != (t1[k] > 0);
    if (change && bridge(g, ip, nv, &pts[last], *nh > 1 ? &pts[hist[1]] : NULL, &pts[i]) != 0) {
      /* the branch of the last point does not reach this one: no
       * bifurcation can be confirmed between them; restart the predictor */
      hist[0] = i;
      *nh = 1;
      return;
    }
    tests_of(nv, &pts[i], t1);
    for (int k = 0; k < 3; k++)
      if ((t0[k] > 0) != (t1[k] > 0) && *n_bifs < max_bifs) {
        if (locate(g, ip, k, &pts[last], &pts[i], &bifs[*n_bifs]) == 0) {
          bifs[*n_bifs].index = i;
          (*n_bifs)++;
        }
      }
  }
  if (*nh == SWEEP_ORDER + 2) (*nh)--;
  memmove(hist + 1, hist, (size_t)*nh * sizeof *hist);
  hist[0] = i;
  (*nh)++;
}

#define SWEEP_MAX_BLOCK 64

int mbd_gait_sweep_run(mbd_gait *g, const mbd_sweep_opts *so, int ip, double a, double b, int n,
                       const double *v0, mbd_sweep_point *pts, mbd_bifurcation *bifs, int max_bifs,
                       int *n_bifs, mbd_sweep_observer obs, void *ctx, int *n_done, mbd_err *err)
{
  const int nv = mbd_gait_nv(g);
  const mbd_model *m = mbd_gait_model(g);
  mbd_data *d = mbd_gait_data(g);
  mbd_gait *gg[SWEEP_MAX_BLOCK] = {g};
  double saved;
  int hist[SWEEP_ORDER + 2], nh = 0, nt = 1, start = so ? so->start : 0, done, rc = MBD_OK, stop = 0;
  int bs = so && so->block > 0 ? so->block : MBD_SWEEP_PAIR;
  int rank = so && so->nranks > 1 ? so->rank : 0, nranks = so && so->nranks > 1 ? so->nranks : 1;
  if (n_done) *n_done = 0;
  *n_bifs = 0;
  if (ip < 0 || ip >= m->np || n < 1 || !isfinite(a) || !isfinite(b) || start < 0 || start > n)
    return mbd_err_set(err, MBD_EINVAL, "sweep: bad parameter index, range or start");
  if (bs > SWEEP_MAX_BLOCK || rank < 0 || rank >= nranks || (nranks > 1 && !so->share))
    return mbd_err_set(err, MBD_EINVAL, "sweep: bad block size (1..%d) or ranks", SWEEP_MAX_BLOCK);
#ifdef _OPENMP
  nt = so && so->threads > 0 ? so->threads : omp_get_max_threads();
#endif
  {
    int own = (bs + nranks - 1 - rank) / nranks;   /* points of a block this process solves */
    if (nt > own) nt = own;
  }
  if (nt < 1) nt = 1;
  for (int t = 1; t < nt; t++) {
    if (!(gg[t] = mbd_gait_alloc(m, mbd_gait_options(g), err))) {
      rc = err ? err->code : MBD_ENOMEM;
      goto out;
    }
    memcpy(mbd_gait_data(gg[t])->p, d->p, (size_t)m->np * sizeof(double));
  }
  saved = d->p[ip];
  /* the given points: the predictor state and their bifurcations, as if
   * they had just been computed; blocks stay aligned to multiples of bs, so
   * the block a resumed sweep starts in is predicted from the points before it */
  int p0 = start - start % bs;
  for (int i = 0; i < p0; i++) advance(g, ip, nv, pts, i, hist, &nh, bifs, max_bifs, n_bifs);
  done = start;
  for (int i0 = p0; i0 < n && !stop; i0 += bs) {
    int cnt = n - i0 < bs ? n - i0 : bs, mine[SWEEP_MAX_BLOCK], nm = 0;
    if (so && so->cancel && *so->cancel) break;
    for (int j = 0; j < cnt; j++)
      if (i0 + j >= start && j % nranks == rank) mine[nm++] = j;
    /* one predictor for the block: its points do not depend on each other */
    int order = predictor_order(nv, pts, hist, nh);
#ifdef _OPENMP
#pragma omp parallel for schedule(static, 1) num_threads(nt) if (nt > 1 && nm > 1)
#endif
    for (int jj = 0; jj < nm; jj++) {
      int t = 0;
#ifdef _OPENMP
      t = omp_get_thread_num();
#endif
      int i = i0 + mine[jj];
      double p = grid(a, b, n, i), v[MBD_GAIT_MAX_NV];
      double keep = mbd_gait_data(gg[t])->p[ip];
      /* from the polynomial through the last points; where Newton fails from
       * it, from the secant, then from the last solution itself */
      int orders[3], no = 0;
      orders[no++] = order;
      if (order > 1) orders[no++] = 1;
      if (order > 0) orders[no++] = 0;
      for (int k = 0; k < no; k++) {
        double reach = INFINITY;
        if (nh == 0) memcpy(v, v0, (size_t)nv * sizeof(double));
        else extrapolate(nv, pts, hist, orders[k], p, v);
        if (orders[k] > 1) {
          /* a polynomial guess is given up when Newton's first step from it
           * is longer than the guess's own step from the last solution: it
           * is then no better than that solution, the branch bends more
           * than the polynomial follows, and Newton from it may wander */
          reach = 0.0;
          for (int c = 0; c < nv; c++) reach += (v[c] - pts[hist[0]].v[c]) * (v[c] - pts[hist[0]].v[c]);
          reach = sqrt(reach);
        }
        if (solve_at_within(gg[t], ip, p, v, &pts[i], reach) == 0) break;
      }
      mbd_gait_data(gg[t])->p[ip] = keep;
      pts[i].param = p;
      pts[i].branch = 1;
    }
    if (so && so->share) {
      int r = so->share(so->share_ctx, pts, i0, cnt);
      if (r < 0) {
        rc = mbd_err_set(err, MBD_EINVAL, "sweep: sharing the points %d..%d failed", i0, i0 + cnt - 1);
        break;
      }
      if (r > 0) stop = 2;   /* after this block */
    }
    for (int j = 0; j < cnt && stop != 1; j++) {
      int i = i0 + j;
      advance(g, ip, nv, pts, i, hist, &nh, bifs, max_bifs, n_bifs);
      if (i < start) continue;
      done = i + 1;
      if (obs && obs(ctx, i, n, &pts[i])) stop = 1;
    }
  }
  d->p[ip] = saved;
  if (n_done) *n_done = done;
out:
  for (int t = 1; t < nt; t++) mbd_gait_free(gg[t]);
  return rc;
}

int mbd_gait_sweep(mbd_gait *g, int ip, double a, double b, int n, const double *v0,
                   mbd_sweep_point *pts, mbd_bifurcation *bifs, int max_bifs, int *n_bifs,
                   mbd_sweep_observer obs, void *ctx, mbd_err *err)
{
  mbd_sweep_opts so = {.threads = 1};
  return mbd_gait_sweep_run(g, &so, ip, a, b, n, v0, pts, bifs, max_bifs, n_bifs, obs, ctx, NULL, err);
}

/* ---- pseudo-arclength continuation ---- */

void mbd_arc_opts_default(mbd_arc_opts *o)
{
  memset(o, 0, sizeof *o);
  o->ds = 1e-3;
  o->pmin = -INFINITY;
  o->pmax = INFINITY;
  o->dir = 1;
  o->max_points = 100;
  o->max_newton = 8;
  o->tol = 1e-10;
}

/* Dense solve A x = b (n ≤ 17, column-major A, overwritten), partial pivoting. */
static int dense_solve(int n, double *A, double *b)
{
  for (int k = 0; k < n; k++) {
    int piv = k;
    for (int i = k + 1; i < n; i++)
      if (fabs(A[i + k * n]) > fabs(A[piv + k * n])) piv = i;
    if (A[piv + k * n] == 0.0 || !isfinite(A[piv + k * n])) return -1;
    if (piv != k) {
      for (int j = 0; j < n; j++) {
        double t = A[k + j * n];
        A[k + j * n] = A[piv + j * n];
        A[piv + j * n] = t;
      }
      double t = b[k];
      b[k] = b[piv];
      b[piv] = t;
    }
    for (int i = k + 1; i < n; i++) {
      double f = A[i + k * n] / A[k + k * n];
      if (f == 0.0) continue;
      for (int j = k; j < n; j++) A[i + j * n] -= f * A[k + j * n];
      b[i] -= f * b[k];
    }
  }
  for (int k = n - 1; k >= 0; k--) {
    double s = b[k];
    for (int j = k + 1; j < n; j++) s -= A[k + j * n] * b[j];
    b[k] = s / A[k + k * n];
  }
  return 0;
}

typedef struct arc_eval {
  double sv[MBD_GAIT_MAX_NV];      /* S(v; p) */
  double J[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV];
  double Gp[MBD_GAIT_MAX_NV];      /* ∂S/∂p */
  mbd_step_info info;
} arc_eval;

/* S, J and G_p at (v, p). */
static int arc_eval_at(mbd_gait *g, int ip, const double *v, double p, arc_eval *e, mbd_err *err)
{
  int n = mbd_gait_nv(g), rc;
  double *P = &mbd_gait_data(g)->p[ip];
  double h = 1e-6 * fmax(1e-2, fabs(p)), sp[MBD_GAIT_MAX_NV], sm[MBD_GAIT_MAX_NV];
  mbd_step_info inf;
  *P = p;
  /* S and J (with the exact Jacobian from one run) */
  rc = mbd_gait_map_jacobian(g, v, e->sv, e->J, &e->info, err);
  if (rc == MBD_ENOCONV) return mbd_err_set(err, MBD_ENOCONV, "arclength: the step does not complete");
  if (rc != MBD_OK) return rc;
  *P = p + h;
  rc = mbd_gait_map(g, v, sp, &inf, err);
  if (rc == MBD_OK && inf.outcome == MBD_OUT_COMPLETED) {
    *P = p - h;
    rc = mbd_gait_map(g, v, sm, &inf, err);
  }
  *P = p;
  if (rc != MBD_OK) return rc;
  if (inf.outcome != MBD_OUT_COMPLETED) return mbd_err_set(err, MBD_ENOCONV, "arclength: a perturbed step does not complete");
  for (int i = 0; i < n; i++) e->Gp[i] = (sp[i] - sm[i]) / (2 * h);
  return MBD_OK;
}

/* Unit null vector of [J − I, G_p] (n × n+1), oriented so that t·tref > 0. */
static int arc_tangent(int n, const arc_eval *e, const double *tref, double *t)
{
  int m = n + 1;
  double A[(MBD_GAIT_MAX_NV + 1) * (MBD_GAIT_MAX_NV + 1)], b[MBD_GAIT_MAX_NV + 1], nn = 0;
  for (int j = 0; j < m; j++)
    for (int i = 0; i < n; i++)
      A[i + j * m] = j < n ? e->J[i + j * n] - (i == j) : e->Gp[i];
  for (int j = 0; j < m; j++) A[n + j * m] = tref[j];
  for (int i = 0; i < n; i++) b[i] = 0;
  b[n] = 1;
  if (dense_solve(m, A, b) != 0) return -1;
  for (int i = 0; i < m; i++) nn += b[i] * b[i];
  nn = sqrt(nn);
  if (!(nn > 0) || !isfinite(nn)) return -1;
  double dot = 0;
  for (int i = 0; i < m; i++) dot += b[i] * tref[i];
  for (int i = 0; i < m; i++) t[i] = (dot < 0 ? -b[i] : b[i]) / nn;
  return 0;
}

/* Fill a point from x = (v, p) and its evaluation. */
static int arc_point(int n, const double *x, const arc_eval *e, int iters, mbd_sweep_point *pt)
{
  memset(pt, 0, sizeof *pt);
  pt->param = x[n];
  pt->ok = 1;
  pt->branch = 1;
  memcpy(pt->v, x, (size_t)n * sizeof(double));
  if (mbd_eig(n, e->J, pt->re, pt->im, NULL, NULL) != MBD_OK) return -1;
  pt->max_abs = 0;
  for (int i = 0; i < n; i++) pt->max_abs = fmax(pt->max_abs, hypot(pt->re[i], pt->im[i]));
  pt->stable = pt->max_abs < 1.0;
  pt->iterations = iters;
  pt->period = e->info.period;
  pt->length = e->info.length;
  return 0;
}

/* Newton on [S(v;p) − v; tᵀ(x − xp)] from xp; x out, e the evaluation at x. */
static int arc_correct(mbd_gait *g, int ip, const mbd_arc_opts *o, const double *xp, const double *t,
                       double *x, arc_eval *e, int *iters, mbd_err *err)
{
  int n = mbd_gait_nv(g), m = n + 1;
  memcpy(x, xp, (size_t)m * sizeof(double));
  for (int it = 0; it <= o->max_newton; it++) {
    double A[(MBD_GAIT_MAX_NV + 1) * (MBD_GAIT_MAX_NV + 1)], b[MBD_GAIT_MAX_NV + 1], st = 0, res = 0;
    if (arc_eval_at(g, ip, x, x[n], e, err) != MBD_OK) return -1;
    for (int i = 0; i < n; i++) {
      b[i] = -(e->sv[i] - x[i]);
      res = fmax(res, fabs(b[i]));
    }
    b[n] = 0;
    for (int i = 0; i < m; i++) b[n] -= t[i] * (x[i] - xp[i]);
    *iters = it;
    if (it == o->max_newton) break;
    for (int j = 0; j < m; j++) {
      for (int i = 0; i < n; i++) A[i + j * m] = j < n ? e->J[i + j * n] - (i == j) : e->Gp[i];
      A[n + j * m] = t[j];
    }
    if (dense_solve(m, A, b) != 0) return -1;
    for (int i = 0; i < m; i++) {
      x[i] += b[i];
      st = fmax(st, fabs(b[i]));
    }
    if (!isfinite(st)) return -1;
    if (st < o->tol || (it > 0 && res < 1e-11 && st < 100 * o->tol)) {
      /* the evaluation (eigenvalues, tangent) at the accepted point */
      if (arc_eval_at(g, ip, x, x[n], e, err) != MBD_OK) return -1;
      *iters = it + 1;
      return 0;
    }
  }
  return -1;
}

int mbd_gait_arclength(mbd_gait *g, int ip, const mbd_arc_opts *oin, const double *v0, mbd_sweep_point *pts,
                       int *n_pts, mbd_bifurcation *bifs, int max_bifs, int *n_bifs,
                       mbd_sweep_observer obs, void *ctx, mbd_err *err)
{
  const int n = mbd_gait_nv(g), m = n + 1;
  mbd_data *d = mbd_gait_data(g);
  mbd_arc_opts o = *oin;
  double saved, x[MBD_GAIT_MAX_NV + 1], t[MBD_GAIT_MAX_NV + 1], tref[MBD_GAIT_MAX_NV + 1];
  double xn[MBD_GAIT_MAX_NV + 1], xp[MBD_GAIT_MAX_NV + 1], tn[MBD_GAIT_MAX_NV + 1];
  arc_eval e;
  mbd_fp_result r;
  int np = 0, its;
  *n_pts = 0;
  *n_bifs = 0;
  if (ip < 0 || o.max_points < 1 || !(o.ds >= 0) || (o.ds == 0 && !(isfinite(o.pmin) && isfinite(o.pmax))))
    return mbd_err_set(err, MBD_EINVAL, "arclength: bad options");
  if (o.max_newton <= 0) o.max_newton = 8;
  if (o.tol <= 0) o.tol = 1e-10;
  saved = d->p[ip];
  double p0 = saved;
  if (!(p0 >= o.pmin && p0 <= o.pmax)) p0 = o.dir >= 0 ? o.pmin : o.pmax;
  memcpy(x, v0, (size_t)n * sizeof(double));
  x[n] = p0;
  d->p[ip] = p0;
  int rc = mbd_gait_fixedpoint(g, x, &r, NULL, NULL, err);
  /* a start that is already a solution (at S's noise floor) may not be
   * re-detected as converged by the stall test: accept a tiny residual */
  if (rc != MBD_OK || !r.converged) {
    double sv[MBD_GAIT_MAX_NV], res = INFINITY;
    mbd_step_info inf;
    memcpy(x, v0, (size_t)n * sizeof(double));
    r.iterations = 0;
    if (mbd_gait_map(g, x, sv, &inf, NULL) == MBD_OK && inf.outcome == MBD_OUT_COMPLETED) {
      res = 0;
      for (int i = 0; i < n; i++) res = fmax(res, fabs(sv[i] - x[i]));
    }
    if (res < 1e-9) rc = MBD_OK, r.converged = 1;
  }
  if (rc != MBD_OK || !r.converged) {
    d->p[ip] = saved;
    return rc != MBD_OK ? rc : mbd_err_set(err, MBD_ENOCONV, "arclength: no fixed point at the start");
  }
  if (r.family > 0) {
    /* the solutions near the start are a (family + 1)-dimensional set, not a
     * curve: the tangent system has no unique solution */
    mbd_err_set(err, MBD_EINVAL,
                "arclength: the fixed points form a %d-parameter family at the start (I - J has rank %d of "
                "%d); pseudo-arclength continuation needs an isolated branch: sweep without --arclength",
                r.family, n - r.family, n);
    goto fail;
  }
  if (arc_eval_at(g, ip, x, p0, &e, err) != MBD_OK) goto fail;
  for (int i = 0; i < m; i++) tref[i] = i == n ? (o.dir >= 0 ? 1.0 : -1.0) : 0.0;
  if (arc_tangent(n, &e, tref, t) != 0) {
    mbd_err_set(err, MBD_ENOCONV, "arclength: singular tangent system at the start");
    goto fail;
  }
  if (o.ds == 0) {
    /* automatic: the first step advances p by (pmax − pmin)/(max_points − 1) */
    o.ds = (o.pmax - o.pmin) / (o.max_points > 1 ? o.max_points - 1 : 1) / fmax(fabs(t[n]), 1e-3);
    if (!(o.ds > 0)) o.ds = 1e-3;
  }
  if (o.ds_min <= 0) o.ds_min = o.ds / 1000;
  if (o.ds_max <= 0) o.ds_max = 10 * o.ds;
  arc_point(n, x, &e, r.iterations, &pts[np++]);
  if (obs && obs(ctx, 0, o.max_points, &pts[0])) goto out;
  double ds = o.ds;
  while (np < o.max_points) {
    int ok = 0;
    while (ds >= o.ds_min) {
      for (int i = 0; i < m; i++) xp[i] = x[i] + ds * t[i];
      if (arc_correct(g, ip, &o, xp, t, xn, &e, &its, NULL) == 0 && arc_tangent(n, &e, t, tn) == 0 &&
          (!o.accept || o.accept(o.accept_ctx, xn))) {
        ok = 1;
        break;
      }
      ds *= 0.5;
    }
    if (!ok) break;
    mbd_sweep_point *pt = &pts[np];
    arc_point(n, xn, &e, its, pt);
    pt->ds = ds;
    /* bifurcations between the last two points: bisection along the step */
    double t0[3], t1[3];
    tests_of(n, &pts[np - 1], t0);
    tests_of(n, pt, t1);
    for (int k = 0; k < 3; k++) {
      if ((t0[k] > 0) == (t1[k] > 0) || *n_bifs >= max_bifs) continue;
      double lo = 0, hi = ds, tl = t0[k];
      double xb[MBD_GAIT_MAX_NV + 1], xm[MBD_GAIT_MAX_NV + 1];
      mbd_sweep_point pm, plo = pts[np - 1], phi = *pt;
      arc_eval em;
      int im;
      memcpy(xb, xn, sizeof xb);
      for (int it = 0; it < 50 && hi - lo > 1e-12 * fmax(1.0, ds); it++) {
        double s = 0.5 * (lo + hi), tm[3];
        for (int i = 0; i < m; i++) xp[i] = x[i] + s * t[i];
        if (arc_correct(g, ip, &o, xp, t, xm, &em, &im, NULL) != 0) break;
        arc_point(n, xm, &em, im, &pm);
        tests_of(n, &pm, tm);
        if ((tm[k] > 0) == (tl > 0)) {
          lo = s;
          plo = pm;
        } else {
          hi = s;
          phi = pm;
          memcpy(xb, xm, sizeof xb);
        }
      }
      /* confirmed: the critical eigenvalue is at the located point */
      if (!critical(n, k, &plo) && !critical(n, k, &phi)) continue;
      mbd_bifurcation *b = &bifs[(*n_bifs)++];
      b->kind = (mbd_bif_kind)(k + 1);
      b->param = 0.5 * (plo.param + phi.param);
      for (int i = 0; i < n; i++) b->v[i] = 0.5 * (plo.v[i] + phi.v[i]);
      b->index = np;
    }
    memcpy(x, xn, sizeof x);
    memcpy(t, tn, sizeof t);
    np++;
    if (obs && obs(ctx, np - 1, o.max_points, pt)) break;
    if (!(x[n] >= o.pmin && x[n] <= o.pmax)) break;
    /* three corrector iterations is the aim (tol 1e-10 from a good predictor) */
    if (its <= 3) ds = fmin(o.ds_max, ds * 1.5);
    else if (its >= 6) ds = fmax(o.ds_min, ds * 0.5);
  }
out:
  *n_pts = np;
  d->p[ip] = saved;
  return MBD_OK;
fail:
  d->p[ip] = saved;
  return err ? err->code : MBD_ENOCONV;
}

/* ---- branch switching at a flip ---- */

/* Try to start the period-2 branch on the side of `target`; 0 and pts filled
 * on success, P2_NONE when no distinct period-2 point is found. */
#define P2_NONE 1000

typedef struct p2_ctx {
  mbd_gait *g;             /* the one-step map */
  int ip, nv;
  double scale;
} p2_ctx;

/* distinct from the period-one gait: v ≠ S(v) */
static int p2_distinct(void *ctx, const double *x)
{
  p2_ctx *c = ctx;
  double sv[MBD_GAIT_MAX_NV], dd = 0, saved = mbd_gait_data(c->g)->p[c->ip];
  mbd_step_info info;
  mbd_gait_data(c->g)->p[c->ip] = x[c->nv];
  int rc = mbd_gait_map(c->g, x, sv, &info, NULL);
  mbd_gait_data(c->g)->p[c->ip] = saved;
  if (rc != MBD_OK || info.outcome != MBD_OUT_COMPLETED) return 0;
  for (int j = 0; j < c->nv; j++) dd = fmax(dd, fabs(sv[j] - x[j]));
  return dd >= 1e-7 * fmax(1.0, c->scale);
}
static int p2_side(mbd_gait *g, mbd_gait *g2, int ip, const double *vstar, const double *e, double pf,
                   double target, int n, mbd_sweep_point *pts, int *n_pts, mbd_bifurcation *bifs,
                   int max_bifs, int *n_bifs, mbd_err *err)
{
  const int nv = mbd_gait_nv(g);
  mbd_data *d2 = mbd_gait_data(g2);
  static const double eps[] = {1e-2, 3e-3, 3e-2, 1e-3, 1e-1, 3e-4};
  double span = target - pf;
  if (span == 0.0 || n < 1) return P2_NONE;
  /* The first point a little beyond the flip, by branch switching as in
   * AUTO (Kuznetsov, Elements of Applied Bifurcation Theory, ch. 10): for S²
   * the flip is a pitchfork whose new branch leaves tangent to (e, 0), e the
   * eigenvector of −1.  The corrector on [S²(v; p) − v; eᵀ(v − v*) − ε]
   * fixes the amplitude ε and solves for p; the period-one branch, which
   * crosses that hyperplane at |p − pf| = O(ε) instead of O(ε²), is not
   * reached from p = pf.  The side of the branch is the sign of p − pf (the
   * same for ±ε); the amplitude is then rescaled by the normal form
   * p − pf ∝ ε² to put the first point 1% of the way to target, as far from
   * the flip as the branch's square-root shape allows. */
  mbd_arc_opts co;
  double t[MBD_GAIT_MAX_NV + 1];
  mbd_arc_opts_default(&co);
  co.tol = 1e-9;   /* the two-step map's noise floor is higher */
  for (int i = 0; i < nv; i++) t[i] = e[i];
  t[nv] = 0.0;
  {
    for (size_t ke = 0; ke < sizeof eps / sizeof eps[0]; ke++)
      for (int sg = -1; sg <= 1; sg += 2) {
        double v[MBD_GAIT_MAX_NV], sv[MBD_GAIT_MAX_NV], x[MBD_GAIT_MAX_NV + 1], xp[MBD_GAIT_MAX_NV + 1];
        double dist = 0, scale = 0, amp = eps[ke], p1;
        mbd_step_info info;
        mbd_err e2;
        arc_eval ev;
        int its, found = 0;
        for (int tries = 0; tries < 4; tries++) {
          double y[MBD_GAIT_MAX_NV + 1];
          for (int i = 0; i < nv; i++) xp[i] = vstar[i] + sg * amp * e[i];
          xp[nv] = pf;
          if (arc_correct(g2, ip, &co, xp, t, y, &ev, &its, NULL) != 0) break;
          double dp = y[nv] - pf, scl = 0;
          for (int i = 0; i < nv; i++) scl = fmax(scl, fabs(y[i]));
          p2_ctx pc0 = {g, ip, nv, scl};
          if (!isfinite(dp) || !p2_distinct(&pc0, y)) break;
          if (dp * span <= 0.0) return P2_NONE;   /* the branch is on the other side */
          if (dp / span <= 1.0) {
            memcpy(x, y, sizeof x);
            found = 1;
          }
          if (dp / span >= 0.003 && dp / span <= 0.03) break;
          amp *= sqrt(0.01 * span / dp);
        }
        if (!found) continue;
        memcpy(v, x, (size_t)nv * sizeof(double));
        p1 = x[nv];
        mbd_gait_data(g)->p[ip] = p1;
        if (mbd_gait_map(g, v, sv, &info, &e2) != MBD_OK || info.outcome != MBD_OUT_COMPLETED) continue;
        for (int i = 0; i < nv; i++) {
          dist = fmax(dist, fabs(sv[i] - v[i]));
          scale = fmax(scale, fabs(v[i]));
        }
        if (dist < 1e-7 * fmax(1.0, scale)) continue;
        /* follow it from p1 to target by pseudo-arclength continuation (the
         * branch leaves the flip like sqrt(p - pf): a fold in p at pf) */
        mbd_arc_opts ao;
        int np2 = 0;
        mbd_arc_opts_default(&ao);
        ao.pmin = fmin(pf, target);
        ao.pmax = fmax(pf, target);
        ao.dir = target > pf ? 1 : -1;
        /* the length of the branch to target: |Δp| plus the amplitude's growth */
        ao.ds = (fabs(target - p1) + dist * sqrt(fabs(target - pf) / fabs(p1 - pf))) / (n > 3 ? n - 2 : 1);
        ao.max_points = n;
        ao.tol = 1e-9;   /* the two-step map's noise floor is higher */
        p2_ctx pc = {g, ip, nv, scale};
        ao.accept = p2_distinct;
        ao.accept_ctx = &pc;
        d2->p[ip] = p1;
        int rc = mbd_gait_arclength(g2, ip, &ao, v, pts, &np2, bifs, max_bifs, n_bifs, NULL, NULL, err);
        if (rc != MBD_OK) return rc;
        for (int i = 0; i < np2; i++) {
          pts[i].branch = 2;
          /* a point that fell back onto the period-one gait is not on this branch */
          mbd_gait_data(g)->p[ip] = pts[i].param;
          double dd = 0;
          if (mbd_gait_map(g, pts[i].v, sv, &info, &e2) != MBD_OK || info.outcome != MBD_OUT_COMPLETED) continue;
          for (int j = 0; j < nv; j++) dd = fmax(dd, fabs(sv[j] - pts[i].v[j]));
          if (dd < 1e-7 * fmax(1.0, scale)) pts[i].ok = 0;
        }
        *n_pts = np2;
        return 0;
      }
  }
  return P2_NONE;
}

int mbd_gait_period2_branch(mbd_gait *g, int ip, const mbd_bifurcation *flip, double p_end, double p_other,
                            int n, mbd_sweep_point *pts, int *n_pts, mbd_bifurcation *bifs, int max_bifs,
                            int *n_bifs, mbd_err *err)
{
  const int nv = mbd_gait_nv(g);
  const mbd_model *m = mbd_gait_model(g);
  mbd_data *d = mbd_gait_data(g);
  mbd_gait_opts o2 = *mbd_gait_options(g);
  double saved = d->p[ip], vstar[MBD_GAIT_MAX_NV], e[MBD_GAIT_MAX_NV], best = INFINITY, nn = 0;
  mbd_fp_result r;
  mbd_gait *g2;
  int rc, col = -1;
  *n_pts = 0;
  *n_bifs = 0;
  if (!flip || flip->kind != MBD_BIF_FLIP) return mbd_err_set(err, MBD_EINVAL, "period-2: not a flip");
  memcpy(vstar, flip->v, (size_t)nv * sizeof(double));
  d->p[ip] = flip->param;
  rc = mbd_gait_fixedpoint(g, vstar, &r, NULL, NULL, err);
  if (rc != MBD_OK || !r.converged) {
    d->p[ip] = saved;
    return rc != MBD_OK ? rc : mbd_err_set(err, MBD_ENOCONV, "period-2: no fixed point at the flip");
  }
  for (int i = 0; i < nv; i++)
    if (r.im[i] == 0.0 && fabs(r.re[i] + 1.0) < best) {
      best = fabs(r.re[i] + 1.0);
      col = i;
    }
  if (col < 0) {
    d->p[ip] = saved;
    return mbd_err_set(err, MBD_ENOCONV, "period-2: no real eigenvalue near -1 at the flip");
  }
  for (int i = 0; i < nv; i++) nn += r.vecs[i + col * nv] * r.vecs[i + col * nv];
  nn = sqrt(nn);
  for (int i = 0; i < nv; i++) e[i] = r.vecs[i + col * nv] / nn;
  o2.map_steps = 2 * (o2.map_steps > 0 ? o2.map_steps : 1);
  if (!(g2 = mbd_gait_alloc(m, &o2, err))) {
    d->p[ip] = saved;
    return err ? err->code : MBD_ENOMEM;
  }
  memcpy(mbd_gait_data(g2)->p, d->p, (size_t)m->np * sizeof(double));
  rc = p2_side(g, g2, ip, vstar, e, flip->param, p_end, n, pts, n_pts, bifs, max_bifs, n_bifs, err);
  if (rc != MBD_OK && rc != P2_NONE) goto out;
  if (rc == P2_NONE && isfinite(p_other))
    rc = p2_side(g, g2, ip, vstar, e, flip->param, p_other, n, pts, n_pts, bifs, max_bifs, n_bifs, err);
  if (rc == P2_NONE) rc = MBD_OK;   /* none found: *n_pts = 0 */
out:
  mbd_gait_free(g2);
  d->p[ip] = saved;
  return rc;
}
