/* libmbd/gait/robust.c — the Gait Sensitivity Norm and the largest
 * survivable floor step (see robust.h). */
#include "libmbd/gait/robust.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "libmbd/gait/exact.h"
#include "libmbd/util/alloc.h"

int mbd_indicator_parse(const mbd_model *m, const char *name, mbd_indicator *ind, mbd_err *err)
{
  static const char *const fixed[] = {"period", "length", "speed"};
  char nb[160], list[512];
  size_t k = 0;
  ind->var = -1;
  for (int i = 0; i < 3; i++)
    if (strcmp(name, fixed[i]) == 0) {
      ind->kind = (mbd_ind_kind)i;
      return MBD_OK;
    }
  list[0] = '\0';
  for (int i = 0; i < m->section.n_indep; i++) {
    const char *s = mbd_model_state_name(m, m->section.indep[i], nb, sizeof nb);
    if (strcmp(name, s) == 0) {
      ind->kind = MBD_IND_VAR;
      ind->var = i;
      return MBD_OK;
    }
    int w = snprintf(list + k, sizeof list - k, ", %s", s);
    if (w > 0 && (size_t)w < sizeof list - k) k += (size_t)w;
  }
  return mbd_err_set(err, MBD_ENAME,
                     "unknown gait indicator '%s' (the indicators are period, length, speed and "
                     "the section's independent variables%s)",
                     name, list);
}

const char *mbd_indicator_name(const mbd_model *m, const mbd_indicator *ind, char *buf, size_t size)
{
  switch (ind->kind) {
  case MBD_IND_PERIOD: return "period";
  case MBD_IND_LENGTH: return "length";
  case MBD_IND_SPEED: return "speed";
  case MBD_IND_VAR: break;
  }
  return mbd_model_state_name(m, m->section.indep[ind->var], buf, size);
}

/* the indicators of one step from its result */
static void ind_values(int n_ind, const mbd_indicator *ind, const double *sv, double period,
                       double length, double *e)
{
  for (int i = 0; i < n_ind; i++) switch (ind[i].kind) {
    case MBD_IND_PERIOD: e[i] = period; break;
    case MBD_IND_LENGTH: e[i] = length; break;
    case MBD_IND_SPEED: e[i] = length / period; break;
    case MBD_IND_VAR: e[i] = sv[ind[i].var]; break;
    }
}

int mbd_gait_indicators(mbd_gait *g, const double *v, double hp, double h, int n_ind,
                        const mbd_indicator *ind, double *e, double *sv, mbd_step_info *info, mbd_err *err)
{
  int rc = mbd_gait_map_floor(g, v, hp, h, sv, info, err);
  if (rc != MBD_OK) return rc;
  if (info->outcome != MBD_OUT_COMPLETED)
    return mbd_err_set(err, MBD_ENOCONV, "the step from v with the floor %g ahead does not complete (%s)",
                       h, mbd_outcome_name(info->outcome));
  ind_values(n_ind, ind, sv, info->period, info->length, e);
  return MBD_OK;
}

/* Step k of the response to the unit floor step (robust.h): e = e_k, and
 * dv (Δv_k in, Δv_{k+1} out; nx work): e_0 = D, Δv_1 = B; e_1 = C Δv_1 + D_p,
 * Δv_2 = A Δv_1 + B_p (the step behind the hind foot); then e_k = C Δv_k,
 * Δv_{k+1} = A Δv_k. */
static void response_step(const mbd_gsn_result *res, int nv, int n_ind, int k, double *dv, double *nx,
                          double *e)
{
  if (k == 0) {
    memcpy(e, res->D, (size_t)n_ind * sizeof(double));
    memcpy(dv, res->B, (size_t)nv * sizeof(double));
    return;
  }
  for (int i = 0; i < n_ind; i++) {
    double s = k == 1 ? res->Dp[i] : 0.0;
    for (int j = 0; j < nv; j++) s += res->C[i + j * n_ind] * dv[j];
    e[i] = s;
  }
  for (int i = 0; i < nv; i++) {
    double s = k == 1 ? res->Bp[i] : 0.0;
    for (int j = 0; j < nv; j++) s += res->A[i + j * nv] * dv[j];
    nx[i] = s;
  }
  memcpy(dv, nx, (size_t)nv * sizeof(double));
}

void mbd_gsn_response(const mbd_gsn_result *res, int nv, int n_ind, int n, double *e)
{
  double dv[MBD_GAIT_MAX_NV] = {0}, nx[MBD_GAIT_MAX_NV];
  for (int k = 0; k < n; k++) response_step(res, nv, n_ind, k, dv, nx, e + (size_t)k * n_ind);
}

int mbd_gait_gsn(mbd_gait *g, const double *vstar, int n_ind, const mbd_indicator *ind, int steps,
                 mbd_gsn_result *res, mbd_err *err)
{
  const mbd_model *m = mbd_gait_model(g);
  int nv = mbd_gait_nv(g), rc;
  double sv[MBD_GAIT_MAX_NV], dv[MBD_GAIT_MAX_NV] = {0}, nx[MBD_GAIT_MAX_NV];
  double re[MBD_GAIT_MAX_NV], im[MBD_GAIT_MAX_NV];
  double sum[MBD_GSN_MAX_IND];
  mbd_gait_sens sn;
  mbd_step_info info;
  memset(res, 0, sizeof *res);
  if (n_ind < 1 || n_ind > MBD_GSN_MAX_IND)
    return mbd_err_set(err, MBD_EINVAL, "gsn: %d indicators (1 to %d)", n_ind, MBD_GSN_MAX_IND);
  mbd_gait_exact *x = mbd_gait_exact_alloc(m, mbd_gait_options(g), err);
  if (!x) return err ? err->code : MBD_ENOMEM;
  memcpy(mbd_gait_exact_data(x)->p, mbd_gait_data(g)->p, (size_t)m->np * sizeof(double));
  rc = mbd_gait_exact_floor(x, vstar, 0.0, 0.0, sv, res->A, &sn, &info, err);
  mbd_gait_exact_free(x);
  if (rc == MBD_EINVAL)
    mbd_err_prefix(err, "gsn: the exact derivatives are needed (no differences are taken): ");
  if (rc != MBD_OK) return rc;
  memcpy(res->B, sn.B, (size_t)nv * sizeof(double));
  memcpy(res->Bp, sn.Bp, (size_t)nv * sizeof(double));
  /* C and D, row i of the n_ind × nv (column-major) C */
  double T = sn.period, L = sn.length;
  ind_values(n_ind, ind, sv, T, L, res->e0);
  for (int i = 0; i < n_ind; i++)
    for (int j = 0; j <= nv + 1; j++) {
      double c;
      switch (ind[i].kind) {
      case MBD_IND_PERIOD: c = sn.dperiod[j]; break;
      case MBD_IND_LENGTH: c = sn.dlength[j]; break;
      case MBD_IND_SPEED: c = (sn.dlength[j] * T - L * sn.dperiod[j]) / (T * T); break;
      default: c = j < nv ? res->A[ind[i].var + j * nv] : j == nv ? sn.B[ind[i].var] : sn.Bp[ind[i].var];
        break;
      }
      if (j < nv) res->C[i + j * n_ind] = c;
      else if (j == nv) res->D[i] = c;
      else res->Dp[i] = c;
    }
  if ((rc = mbd_eig(nv, res->A, re, im, NULL, err)) != MBD_OK) return rc;
  for (int i = 0; i < nv; i++) res->max_abs = fmax(res->max_abs, hypot(re[i], im[i]));
  double nb = 0.0;
  for (int i = 0; i < nv; i++) nb = fmax(nb, fmax(fabs(res->B[i]), fabs(res->Bp[i])));
  int nmax = steps > 0 ? steps : 100000, k;
  double e[MBD_GSN_MAX_IND];
  for (int i = 0; i < n_ind; i++) sum[i] = 0.0;
  for (k = 0; k < nmax; k++) {
    double nd = 0.0;
    for (int i = 0; i < nv; i++) nd = fmax(nd, fabs(dv[i]));
    if (steps <= 0 && k > 1 && nd <= 1e-14 * nb) break;
    response_step(res, nv, n_ind, k, dv, nx, e);
    for (int i = 0; i < n_ind; i++) sum[i] += e[i] * e[i];
  }
  res->steps = k;
  double tot = 0.0, nd = 0.0;
  for (int i = 0; i < nv; i++) nd = fmax(nd, fabs(dv[i]));
  res->tail = nd;
  for (int i = 0; i < n_ind; i++) {
    res->part[i] = sqrt(sum[i]);
    tot += sum[i];
  }
  res->gsn = sqrt(tot);
  if (!isfinite(res->gsn))
    return mbd_err_set(err, MBD_ENONFINITE, "gsn: the sum is not finite (spectral radius %.6g)",
                       res->max_abs);
  return MBD_OK;
}

int mbd_gait_survive(mbd_gait *g, const double *vstar, double h, int steps, double ret_tol,
                     int *survived, int *k_back, char *why, size_t size, mbd_err *err)
{
  int nv = mbd_gait_nv(g), rc;
  double v[MBD_GAIT_MAX_NV], sv[MBD_GAIT_MAX_NV];
  mbd_step_info info;
  mbd_err e2;
  *survived = 0;
  *k_back = -1;
  if (why && size) why[0] = '\0';
  memcpy(v, vstar, (size_t)nv * sizeof(double));
  for (int k = 1; k <= steps; k++) {
    memset(&e2, 0, sizeof e2);
    rc = mbd_gait_map_floor(g, v, k == 2 ? h : 0.0, k == 1 ? h : 0.0, sv, &info, &e2);
    if (rc == MBD_ENOCONV || rc == MBD_EDOMAIN || rc == MBD_ESINGULAR) {
      if (why) snprintf(why, size, "step %d: %s", k, e2.msg);
      return MBD_OK;
    }
    if (rc != MBD_OK) {
      if (err) *err = e2;
      return rc;
    }
    if (info.outcome != MBD_OUT_COMPLETED) {
      const mbd_model *m = mbd_gait_model(g);
      const char *name = mbd_outcome_name(info.outcome);
      if (info.outcome == MBD_OUT_FAIL && info.fail >= 0 && info.fail < m->n_fails)
        name = m->fail_names[info.fail];
      if (why) snprintf(why, size, "step %d: %s at t = %.6g s", k, name, info.t_fail);
      return MBD_OK;
    }
    double dmax = 0.0;
    for (int i = 0; i < nv; i++) dmax = fmax(dmax, fabs(sv[i] - vstar[i]) / fmax(1.0, fabs(vstar[i])));
    memcpy(v, sv, (size_t)nv * sizeof(double));
    if (!(dmax <= ret_tol)) continue;
    *survived = 1;
    *k_back = k;
    return MBD_OK;
  }
  if (why) snprintf(why, size, "not back within %.3g of the cycle after %d steps", ret_tol, steps);
  return MBD_OK;
}

/* a run's stop flags (either may be NULL): the caller's cancel, the
 * sweep's own (its progress said stop, or a task failed) */
typedef struct halt {
  volatile sig_atomic_t *cancel, *stop;
} halt;

static int halted(const halt *h)
{
  return h && ((h->cancel && *h->cancel) || (h->stop && *h->stop));
}

/* mbd_gait_survivable, looking at h between walks: stopped, *cut = 1 */
static int survivable_run(mbd_gait *g, const double *vstar, int dir, int steps, double ret_tol, double tol,
                          double h0, double hmax, const halt *hl, int *cut, mbd_survivable *res, mbd_err *err)
{
  double sgn = dir < 0 ? -1.0 : 1.0, lo = 0.0, hi = INFINITY, a = h0;
  int ok, kb, rc, kb_ok = 0;
  char why[256];
  memset(res, 0, sizeof *res);
  *cut = 0;
  if (!(tol > 0.0) || !(h0 > 0.0) || !(hmax >= h0) || !(ret_tol > 0.0) || steps < 1)
    return mbd_err_set(err, MBD_EINVAL,
                       "survivable step: needs tol > 0, h0 > 0, hmax >= h0, a return tolerance > 0 "
                       "and steps >= 1 (got %g, %g, %g, %g, %d)", tol, h0, hmax, ret_tol, steps);
  /* bracket: double until a walk fails */
  for (;;) {
    if (halted(hl)) return *cut = 1, MBD_OK;
    if ((rc = mbd_gait_survive(g, vstar, sgn * a, steps, ret_tol, &ok, &kb, why, sizeof why, err)))
      return rc;
    res->walks++;
    if (!ok) {
      hi = a;
      snprintf(res->why, sizeof res->why, "%s", why);
      break;
    }
    lo = a;
    kb_ok = kb;
    if (a >= hmax) break;
    a = fmin(2.0 * a, hmax);
  }
  while (isfinite(hi) && hi - lo > tol) {
    double mid = 0.5 * (lo + hi);
    if (halted(hl)) return *cut = 1, MBD_OK;
    if ((rc = mbd_gait_survive(g, vstar, sgn * mid, steps, ret_tol, &ok, &kb, why, sizeof why, err)))
      return rc;
    res->walks++;
    if (ok) {
      lo = mid;
      kb_ok = kb;
    } else {
      hi = mid;
      snprintf(res->why, sizeof res->why, "%s", why);
    }
  }
  res->h_ok = sgn * lo;
  res->h_fail = sgn * hi;
  res->k_back = kb_ok;
  return MBD_OK;
}

int mbd_gait_survivable(mbd_gait *g, const double *vstar, int dir, int steps, double ret_tol,
                        double tol, double h0, double hmax, mbd_survivable *res, mbd_err *err)
{
  int cut;
  return survivable_run(g, vstar, dir, steps, ret_tol, tol, h0, hmax, NULL, &cut, res, err);
}

/* ---- along a parameter ---- */

static double grid_at(double a, double b, int n, int i) { return n == 1 ? a : a + (b - a) * i / (n - 1); }

int mbd_gait_robust_fixed(mbd_gait *g, int ip, double a, double b, int n, const double *v0, mbd_robust_point *pts,
                          mbd_err *err)
{
  const mbd_model *m = mbd_gait_model(g);
  mbd_data *d = mbd_gait_data(g);
  int nv = mbd_gait_nv(g);
  double v[MBD_GAIT_MAX_NV];
  if (!v0 || !pts || ip < 0 || ip >= m->np || n < 1 || !isfinite(a) || !isfinite(b))
    return mbd_err_set(err, MBD_EINVAL, "robust sweep: bad parameter index, range or argument");
  double keep = d->p[ip];
  int last = -1, prev = -1;   /* the last two values with a fixed point */
  /* each from the secant through the last two found (the last one alone,
   * v0 at first), again from the last one when that fails */
  for (int i = 0; i < n; i++) {
    mbd_robust_point *pt = &pts[i];
    mbd_fp_result fp;
    mbd_err e2;
    int r;
    memset(pt, 0, sizeof *pt);
    pt->param = grid_at(a, b, n, i);
    d->p[ip] = pt->param;
    for (int tries = 0; tries < 2; tries++) {
      if (last < 0) memcpy(v, v0, (size_t)nv * sizeof(double));
      else if (prev < 0 || tries == 1) memcpy(v, pts[last].v, (size_t)nv * sizeof(double));
      else {
        double s = (pt->param - pts[last].param) / (pts[last].param - pts[prev].param);
        for (int j = 0; j < nv; j++) v[j] = pts[last].v[j] + s * (pts[last].v[j] - pts[prev].v[j]);
      }
      memset(&e2, 0, sizeof e2);
      r = mbd_gait_fixedpoint(g, v, &fp, NULL, NULL, &e2);
      if (r == MBD_OK || r == MBD_ENOMEM || last < 0 || prev < 0) break;
    }
    if (r == MBD_ENOMEM) {
      if (err) *err = e2;
      d->p[ip] = keep;
      return r;
    }
    if (r != MBD_OK) {
      snprintf(pt->why, sizeof pt->why, "%.199s", e2.msg);
      pt->done = 1;   /* nothing more to compute */
      continue;
    }
    memcpy(pt->v, v, (size_t)nv * sizeof(double));
    pt->fixed = 1;
    prev = last;
    last = i;
  }
  d->p[ip] = keep;
  return MBD_OK;
}

int mbd_gait_robust_eval(mbd_gait *g, const mbd_robust_opts *o, int ip, int n, mbd_robust_point *pts,
                         mbd_err *err)
{
  const mbd_model *m = mbd_gait_model(g);
  mbd_data *d = mbd_gait_data(g);
  int nt = 1, rc = MBD_OK;
  if (!o || !pts || ip < 0 || ip >= m->np || n < 1)
    return mbd_err_set(err, MBD_EINVAL, "robust sweep: bad parameter index, range or argument");
  if (o->n_ind < 1 || o->n_ind > MBD_GSN_MAX_IND || !o->ind)
    return mbd_err_set(err, MBD_EINVAL, "robust sweep: %d indicators (1 to %d)", o->n_ind, MBD_GSN_MAX_IND);
  double keep = d->p[ip];
  /* the GSN with the step down (task 2i) and the step up (2i + 1) of every
   * value of this part still to do, each on its own: one gait per thread
   * (allocated here, serially), g the first */
  int parts = o->survivable ? 2 : 1, ntask = n * parts, bad = ntask, ranks = o->parts > 1 ? o->parts : 1;
  long total = 0, all = 0, ndone = 0;   /* tasks of this part, of every part */
  volatile sig_atomic_t stop = 0;
  halt hl = {o->cancel, &stop};
  for (int i = 0; i < n; i++)
    if (pts[i].fixed && !pts[i].done) {
      all += parts;
      if (ranks == 1 || i % ranks == o->part) total += parts;
    }
#ifdef _OPENMP
  nt = o->threads > 0 ? o->threads : omp_get_max_threads();
#endif
  if (nt > total) nt = (int)total;
  if (nt < 1) nt = 1;
  mbd_gait **gg = mbd_calloc((size_t)nt, sizeof *gg);
  char *no_gsn = mbd_calloc((size_t)n, 1), *task_done = mbd_calloc((size_t)ntask, 1);
  mbd_err first;
  memset(&first, 0, sizeof first);
  if (!gg || !no_gsn || !task_done) {
    rc = mbd_err_set(err, MBD_ENOMEM, "out of memory");
    goto out;
  }
  gg[0] = g;
  for (int t = 1; t < nt; t++) {
    if (!(gg[t] = mbd_gait_alloc(m, mbd_gait_options(g), err))) {
      rc = err ? err->code : MBD_ENOMEM;
      goto out;
    }
    memcpy(mbd_gait_data(gg[t])->p, d->p, (size_t)m->np * sizeof(double));
  }
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic) num_threads(nt) if (nt > 1)
#endif
  for (int k = 0; k < ntask; k++) {
    int t = 0, i = k / parts, r = MBD_OK, cut = 0;
#ifdef _OPENMP
    t = omp_get_thread_num();
#endif
    mbd_robust_point *pt = &pts[i];
    mbd_gait *gt = gg[t];
    mbd_err e2;
    if ((ranks > 1 && i % ranks != o->part) || !pt->fixed || pt->done || halted(&hl)) continue;
    memset(&e2, 0, sizeof e2);
    mbd_gait_data(gt)->p[ip] = pt->param;
    if (k % parts == 0) {
      mbd_gsn_result res;
      r = mbd_gait_gsn(gt, pt->v, o->n_ind, o->ind, o->gsn_steps, &res, &e2);
      if (r == MBD_OK) {
        pt->gsn = res.gsn;
        pt->max_abs = res.max_abs;
        pt->gsn_steps = res.steps;
        if (o->survivable)
          r = survivable_run(gt, pt->v, -1, o->walk_steps, o->ret_tol, o->tol, o->h0, o->hmax, &hl, &cut,
                             &pt->down, &e2);
      } else if (r != MBD_ENOMEM) {
        /* no GSN here (an unstable gait, a step the exact derivatives do
         * not cover): a point without one */
        snprintf(pt->why, sizeof pt->why, "%.199s", e2.msg);
        no_gsn[i] = 1;
        r = MBD_OK;
      }
    } else
      r = survivable_run(gt, pt->v, +1, o->walk_steps, o->ret_tol, o->tol, o->h0, o->hmax, &hl, &cut, &pt->up,
                         &e2);
    if (r != MBD_OK) {
#ifdef _OPENMP
#pragma omp critical(mbd_robust_error)
#endif
      if (k < bad) {   /* the first failed task's error, whatever the schedule */
        bad = k;
        first = e2;
      }
    } else if (!cut) {
      task_done[k] = 1;
#ifdef _OPENMP
#pragma omp critical(mbd_robust_progress)
#endif
      {
        ndone++;
        if (o->progress && o->progress(o->ctx, ndone, all)) stop = 1;
      }
    }
  }
  for (int i = 0; i < n; i++) {
    int fin = pts[i].fixed && !pts[i].done && (ranks == 1 || i % ranks == o->part);
    for (int j = 0; j < parts && fin; j++) fin = task_done[i * parts + j];
    if (!fin) continue;
    pts[i].done = 1;
    pts[i].ok = !no_gsn[i];
  }
  if (bad < ntask) {
    if (err) *err = first;
    rc = first.code ? first.code : MBD_EINVAL;
  }
out:
  d->p[ip] = keep;
  if (gg)
    for (int t = 1; t < nt; t++) mbd_gait_free(gg[t]);
  mbd_free(gg);
  mbd_free(no_gsn);
  mbd_free(task_done);
  return rc;
}

int mbd_gait_robust_sweep(mbd_gait *g, const mbd_robust_opts *o, int ip, double a, double b, int n,
                          const double *v0, mbd_robust_point *pts, mbd_err *err)
{
  if (!o || !v0 || !pts || ip < 0 || ip >= mbd_gait_model(g)->np || n < 1 || !isfinite(a) || !isfinite(b))
    return mbd_err_set(err, MBD_EINVAL, "robust sweep: bad parameter index, range or argument");
  if (o->n_ind < 1 || o->n_ind > MBD_GSN_MAX_IND || !o->ind)
    return mbd_err_set(err, MBD_EINVAL, "robust sweep: %d indicators (1 to %d)", o->n_ind, MBD_GSN_MAX_IND);
  int rc = mbd_gait_robust_fixed(g, ip, a, b, n, v0, pts, err);
  return rc != MBD_OK ? rc : mbd_gait_robust_eval(g, o, ip, n, pts, err);
}
