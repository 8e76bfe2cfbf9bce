/* libmbd/integ/integ.c — allocation, settings, step dispatch and the helpers
 * both methods share (counted evaluation, FSAL start slope, bookkeeping). */
#include "libmbd/integ/integ_internal.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "libmbd/util/alloc.h"

const char *mbd_integ_name(mbd_integ_kind kind)
{
  switch (kind) {
  case MBD_INTEG_RK4: return "rk4";
  case MBD_INTEG_DOPRI5: return "dopri5";
  }
  return "unknown";
}

mbd_integ *mbd_integ_alloc(mbd_integ_kind kind, size_t n, mbd_err *err)
{
  /* y0 y1 dy0 dy1 ytmp ynew + stages (+ dense output for DOPRI5) */
  size_t nstage, narr, i, j;
  mbd_integ *s;
  double *p;

  if (kind != MBD_INTEG_RK4 && kind != MBD_INTEG_DOPRI5) {
    mbd_err_set(err, MBD_EINVAL, "integ: unknown method %d", (int)kind);
    return NULL;
  }
  if (n == 0) {
    mbd_err_set(err, MBD_EINVAL, "integ: %s: state dimension is 0",
                mbd_integ_name(kind));
    return NULL;
  }
  nstage = kind == MBD_INTEG_RK4 ? 4 : 7;
  narr = 6 + nstage + (kind == MBD_INTEG_DOPRI5 ? 5 : 0) + 2;
  if (n > SIZE_MAX / sizeof(double) / narr) {
    mbd_err_set(err, MBD_ENOMEM, "integ: %s: state dimension %zu too large",
                mbd_integ_name(kind), n);
    return NULL;
  }
  s = mbd_calloc(1, sizeof *s);
  if (!s) {
    mbd_err_set(err, MBD_ENOMEM, "integ: %s: out of memory (stepper)",
                mbd_integ_name(kind));
    return NULL;
  }
  s->mem = mbd_calloc(narr * n, sizeof(double));
  if (!s->mem) {
    mbd_free(s);
    mbd_err_set(err, MBD_ENOMEM,
                "integ: %s: out of memory (%zu work vectors of %zu)",
                mbd_integ_name(kind), narr, n);
    return NULL;
  }
  s->kind = kind;
  s->n = n;
  s->rtol = 1e-10;
  s->atol = 1e-10;
  s->hmin = 0.0;
  s->hmax = 0.0;
  p = s->mem;
  s->y0 = p; p += n;
  s->y1 = p; p += n;
  s->dy0 = p; p += n;
  s->dy1 = p; p += n;
  s->ytmp = p; p += n;
  s->ynew = p; p += n;
  s->given_y = p; p += n;
  s->given_dy = p; p += n;
  for (i = 0; i < nstage; i++, p += n) s->k[i] = p;
  if (kind == MBD_INTEG_DOPRI5)
    for (j = 0; j < 5; j++, p += n) s->rc[j] = p;
  mbd_integ_reset(s);
  return s;
}

void mbd_integ_free(mbd_integ *s)
{
  if (!s) return;
  mbd_free(s->mem);
  mbd_free(s->tmem);
  mbd_free(s);
}

/* Invalid values (negative, NaN, or both zero, which would make the error
 * weights vanish) leave the previous setting in place. */
void mbd_integ_set_tol(mbd_integ *s, double rtol, double atol)
{
  if (!s) return;
  if (!(rtol >= 0.0) || !(atol >= 0.0) || !isfinite(rtol) || !isfinite(atol)
      || (rtol == 0.0 && atol == 0.0))
    return;
  s->rtol = rtol;
  s->atol = atol;
}

void mbd_integ_set_f_finite(mbd_integ *s, int yes) { s->f_finite = yes != 0; }

void mbd_integ_set_end_fn(mbd_integ *s, mbd_ode_fn f_end) { s->f_end = f_end; }

/* hmin <= 0 (or NaN) restores the default 1e-14*max(1,|t|); hmax <= 0 (or
 * NaN) means no bound. */
void mbd_integ_set_hlimits(mbd_integ *s, double hmin, double hmax)
{
  if (!s) return;
  s->hmin = hmin > 0.0 ? hmin : 0.0;
  s->hmax = hmax > 0.0 ? hmax : 0.0;
}

void mbd_integ_reset(mbd_integ *s)
{
  if (!s) return;
  s->have_step = 0;
  s->dy1_ok = 0;
  s->t0 = s->t1 = NAN;
  s->f = NULL;
  s->ctx = NULL;
  s->facold = 1e-4;
  s->given_ok = 0;
  s->have_tan = 0;
  s->tdy1_ok = 0;
  s->tgiven_ok = 0;
  s->ft = NULL;
}

int mbd_integ_set_tangents(mbd_integ *s, int nt, mbd_err *err)
{
  size_t nstage = s->kind == MBD_INTEG_RK4 ? 4 : 7, narr = 6 + nstage, m, i;
  double *p;
  if (nt < 0) return mbd_err_set(err, MBD_EINVAL, "integ: %d tangent directions", nt);
  s->have_tan = s->tdy1_ok = s->tgiven_ok = 0;
  if (nt == s->nt) return MBD_OK;
  mbd_free(s->tmem);
  s->tmem = NULL;
  s->nt = 0;
  if (nt == 0) return MBD_OK;
  m = s->n * (size_t)nt;
  if (m / (size_t)nt != s->n || m > SIZE_MAX / sizeof(double) / narr ||
      !(s->tmem = mbd_calloc(narr * m, sizeof(double))))
    return mbd_err_set(err, MBD_ENOMEM, "integ: %s: out of memory (%d tangent directions of %zu)",
                       mbd_integ_name(s->kind), nt, s->n);
  p = s->tmem;
  s->ty0 = p; p += m;
  s->ty1 = p; p += m;
  s->tdy1 = p; p += m;
  s->tyt = p; p += m;
  s->tgiven = p; p += m;
  p += m;   /* spare */
  for (i = 0; i < nstage; i++, p += m) s->tk[i] = p;
  s->nt = nt;
  return MBD_OK;
}

void mbd_integ_set_slope_tangents(mbd_integ *s, const double *ddydt, size_t ld)
{
  for (int j = 0; j < s->nt; j++)
    memcpy(s->tgiven + (size_t)j * s->n, ddydt + (size_t)j * ld, s->n * sizeof(double));
  s->tgiven_ok = s->nt > 0;
}

void mbd_integ_set_slope(mbd_integ *s, double t, const double *y, const double *dydt)
{
  size_t bytes = s->n * sizeof(double);
  memcpy(s->given_y, y, bytes);
  memcpy(s->given_dy, dydt, bytes);
  s->given_t = t;
  s->given_ok = 1;
  s->tgiven_ok = 0;   /* its tangents, if any, come after (set_slope_tangents) */
}

void mbd_integ_set_end_slope(mbd_integ *s, const double *dydt)
{
  if (!s->have_step || s->dy1_ok) return;
  memcpy(s->dy1, dydt, s->n * sizeof(double));
  s->dy1_ok = 1;
}

void mbd_integ_last_step(const mbd_integ *s, double *t0, double *t1)
{
  if (t0) *t0 = s && s->have_step ? s->t0 : NAN;
  if (t1) *t1 = s && s->have_step ? s->t1 : NAN;
}

long mbd_integ_nfev(const mbd_integ *s) { return s ? s->nfev : 0; }

int mbd_integ_copy(mbd_integ *dst, const mbd_integ *src, void *ctx, mbd_err *err)
{
  if (!dst || !src || dst->kind != src->kind || dst->n != src->n || src->nt != 0 || dst->nt != 0)
    return mbd_err_set(err, MBD_EINVAL, "integ: copy: different steppers (or tangents)");
  if (dst == src) return MBD_OK;
  size_t nstage = src->kind == MBD_INTEG_RK4 ? 4 : 7;
  size_t narr = 6 + nstage + (src->kind == MBD_INTEG_DOPRI5 ? 5 : 0) + 2;
  double *mem = dst->mem;
  long nfev = dst->nfev;
  /* every field, then the arrays rebased onto dst's block */
  *dst = *src;
#define REBASE(p) ((p) ? mem + ((p) - src->mem) : NULL)
  dst->mem = mem;
  dst->nfev = nfev;
  dst->y0 = REBASE(src->y0);
  dst->y1 = REBASE(src->y1);
  dst->dy0 = REBASE(src->dy0);
  dst->dy1 = REBASE(src->dy1);
  dst->ytmp = REBASE(src->ytmp);
  dst->ynew = REBASE(src->ynew);
  dst->given_y = REBASE(src->given_y);
  dst->given_dy = REBASE(src->given_dy);
  for (int i = 0; i < 7; i++) dst->k[i] = REBASE(src->k[i]);
  for (int i = 0; i < 5; i++) dst->rc[i] = REBASE(src->rc[i]);
#undef REBASE
  memcpy(mem, src->mem, narr * src->n * sizeof(double));
  if (src->ctx) dst->ctx = ctx;
  return MBD_OK;
}

int mbd_integ_step(mbd_integ *s, mbd_ode_fn f, void *ctx, double *t, double *y,
                   double *h, double tmax, mbd_err *err)
{
  if (!s || !f || !t || !y || !h)
    return mbd_err_set(err, MBD_EINVAL, "integ: step: NULL argument");
  if (!isfinite(*t) || !isfinite(tmax) || !(tmax > *t))
    return mbd_err_set(err, MBD_EINVAL,
                       "integ: %s: need finite t < tmax (t = %.17g, tmax = %.17g)",
                       mbd_integ_name(s->kind), *t, tmax);
  if (isnan(*h) || (s->kind == MBD_INTEG_RK4 && !(*h > 0.0)))
    return mbd_err_set(err, MBD_EINVAL, "integ: %s: invalid step size h = %g at t = %.17g",
                       mbd_integ_name(s->kind), *h, *t);
  /* the state's finiteness is checked by the steps (mbd_integ__state_ok), at
   * their constant size */
  if (s->kind == MBD_INTEG_RK4)
    return mbd_integ__rk4_step(s, f, ctx, t, y, h, tmax, err);
  return mbd_integ__dopri5_step(s, f, ctx, t, y, h, tmax, err);
}

int mbd_integ_step_tangents(mbd_integ *s, mbd_ode_fn f, mbd_ode_tangent_fn ft, void *ctx,
                            double *t, double *y, double *dy, size_t ldy, double *h, double tmax,
                            mbd_err *err)
{
  int rc;
  if (!s || !ft || !dy || s->nt == 0 || ldy < s->n)
    return mbd_err_set(err, MBD_EINVAL,
                       "integ: step with tangents: no tangent function, none reserved "
                       "(mbd_integ_set_tangents) or a stride below the state dimension");
  s->step_ft = ft;
  s->step_dy = dy;
  s->step_ldy = ldy;
  rc = mbd_integ_step(s, f, ctx, t, y, h, tmax, err);
  s->step_ft = NULL;
  return rc;
}

int mbd_integ_interp_tangents(mbd_integ *s, double t, double *ydot, double *dy, size_t ldy,
                              mbd_err *err)
{
  if (!s || !dy)
    return mbd_err_set(err, MBD_EINVAL, "integ: interp tangents: NULL argument");
  if (!s->have_step || !s->have_tan)
    return mbd_err_set(err, MBD_EINVAL,
                       "integ: %s: interp tangents: the last step was taken without tangents",
                       mbd_integ_name(s->kind));
  if (!(t >= s->t0 && t <= s->t1))
    return mbd_err_set(err, MBD_EINVAL,
                       "integ: %s: interp tangents: t = %.17g outside the last step "
                       "[%.17g, %.17g]",
                       mbd_integ_name(s->kind), t, s->t0, s->t1);
  if (s->kind == MBD_INTEG_RK4) return mbd_integ__rk4_interp_tangents(s, t, ydot, dy, ldy, err);
  mbd_integ__dopri5_interp_tangents(s, t, ydot, dy, ldy);
  return MBD_OK;
}

int mbd_integ_interp(mbd_integ *s, double t, double *y, mbd_err *err)
{
  if (!s || !y)
    return mbd_err_set(err, MBD_EINVAL, "integ: interp: NULL argument");
  if (!s->have_step)
    return mbd_err_set(err, MBD_EINVAL,
                       "integ: %s: interp: no step to interpolate "
                       "(none taken since alloc or reset)",
                       mbd_integ_name(s->kind));
  if (!(t >= s->t0 && t <= s->t1))
    return mbd_err_set(err, MBD_EINVAL,
                       "integ: %s: interp: t = %.17g outside the last step "
                       "[%.17g, %.17g]",
                       mbd_integ_name(s->kind), t, s->t0, s->t1);
  /* The end points are returned exactly (both interpolants reproduce them
   * only up to rounding). */
  if (t == s->t0) {
    memcpy(y, s->y0, s->n * sizeof *y);
    return MBD_OK;
  }
  if (t == s->t1) {
    memcpy(y, s->y1, s->n * sizeof *y);
    return MBD_OK;
  }
  if (s->kind == MBD_INTEG_RK4) return mbd_integ__rk4_interp(s, t, y, err);
  mbd_integ__dopri5_interp(s, t, y);
  return MBD_OK;
}

/* ---- shared helpers ---------------------------------------------------- */

int mbd_integ__eval_checked(mbd_integ *s, mbd_ode_fn f, void *ctx, double t,
                            const double *y, double *dy, int stage, mbd_err *err)
{
  size_t i;
  int rc;
  if (!mbd_integ__finite(y, s->n))
    return mbd_err_set(err, MBD_ENONFINITE,
                       "integ: %s: non-finite stage state (stage %d) at t = %.17g",
                       mbd_integ_name(s->kind), stage, t);
  rc = f(ctx, t, y, dy, err);
  s->nfev++;
  if (rc != MBD_OK) return rc;
  for (i = 0; i < s->n; i++)
    if (!isfinite(dy[i]))
      return mbd_err_set(err, MBD_ENONFINITE,
                         "integ: %s: f returned a non-finite value "
                         "(component %zu, stage %d) at t = %.17g",
                         mbd_integ_name(s->kind), i, stage, t);
  return MBD_OK;
}

int mbd_integ__start_slope_given(mbd_integ *s, mbd_ode_fn f, void *ctx, double t,
                                 const double *y, double *k1, mbd_err *err)
{
  int rc;
  if (s->given_ok && t == s->given_t && memcmp(y, s->given_y, s->n * sizeof *y) == 0) {
    memcpy(k1, s->given_dy, s->n * sizeof *k1);
    return MBD_OK;
  }
  rc = mbd_integ__eval(s, f, ctx, t, y, k1, 1, err);
  if (rc > 0)
    return mbd_err_set(err, MBD_ESTEP,
                       "integ: %s: f asks for a smaller step at the start of "
                       "the step (t = %.17g), which no step size can avoid",
                       mbd_integ_name(s->kind), t);
  return rc;
}

int mbd_integ__start_tangent(mbd_integ *s, mbd_ode_fn f, mbd_ode_tangent_fn ft, void *ctx,
                             double t, const double *y, const double *dy, size_t ldy,
                             mbd_err *err)
{
  size_t n = s->n, m = n * (size_t)s->nt;
  int rc;
  for (int j = 0; j < s->nt; j++)
    memcpy(s->ty0 + (size_t)j * n, dy + (size_t)j * ldy, n * sizeof(double));
  if (s->tgiven_ok && s->given_ok && t == s->given_t &&
      memcmp(y, s->given_y, n * sizeof *y) == 0) {
    memcpy(s->tk[0], s->tgiven, m * sizeof(double));
    return MBD_OK;
  }
  /* f and ft at the start (ynew is free before the stages) */
  rc = mbd_integ__eval(s, f, ctx, t, y, s->ynew, 1, err);
  if (rc > 0)
    return mbd_err_set(err, MBD_ESTEP,
                       "integ: %s: f asks for a smaller step at the start of the step "
                       "(t = %.17g), which no step size can avoid",
                       mbd_integ_name(s->kind), t);
  if (rc != MBD_OK) return rc;
  return ft(ctx, t, y, s->ynew, s->nt, s->ty0, n, s->tk[0], n, err);
}

void mbd_integ__tan_comb(const mbd_integ *s, double *out, const double *a, int ns, double h)
{
  size_t m = s->n * (size_t)s->nt;
  for (size_t i = 0; i < m; i++) {
    double acc = 0.0;
    for (int r = 0; r < ns; r++)
      if (a[r] != 0.0) acc += a[r] * s->tk[r][i];
    out[i] = s->ty0[i] + h * acc;
  }
}

int mbd_integ__stage_tangent(mbd_integ *s, mbd_ode_tangent_fn ft, void *ctx, double t,
                             const double *yt, int stage, const double *a, double h, int end,
                             mbd_err *err)
{
  size_t n = s->n;
  double *tyt = end ? s->ty1 : s->tyt;
  mbd_integ__tan_comb(s, tyt, a, stage, h);
  return ft(ctx, t, yt, s->k[stage], s->nt, tyt, n, s->tk[stage], n, err);
}

void mbd_integ__tan_accept(mbd_integ *s, mbd_ode_tangent_fn ft, double *dy, size_t ldy)
{
  for (int j = 0; j < s->nt; j++)
    memcpy(dy + (size_t)j * ldy, s->ty1 + (size_t)j * s->n, s->n * sizeof(double));
  s->ft = ft;
  s->have_tan = 1;
}

