/* libmbd/integ/rk4.c — classical Runge–Kutta 4 with a fixed step and the
 * cubic Hermite interpolant.
 *
 * The end slope f(t1, y1) is not part of the method, so it is evaluated only
 * when an interpolation asks for it; it is then cached and, if the caller
 * continues from the unchanged y1, reused as the next step's k1, so a loop
 * with one interpolation per step still costs 4 evaluations a step.
 *
 * f > 0 (MBD_RETRY) at a stage: the step is retried with h/4 (repeatedly, up
 * to MBD_INTEG_MAX_RETRY times), so the step actually taken is then shorter
 * than h; *h is returned unchanged, as for any RK4 step (the fixed step is
 * the caller's choice).  The end point itself is never checked by f (it is
 * not evaluated), so a state that f rejects is only noticed at the start of
 * the next step, where it is MBD_ESTEP. */
#include <math.h>
#include <string.h>

#include "libmbd/integ/integ_internal.h"

/* A remaining interval within this relative slack of h is taken in one step
 * landing exactly on tmax, so that N steps of (tmax - t)/N leave no sliver
 * behind through the rounding of t += h. */
#define RK4_CLIP_SLACK 1e-8

static const double A2[] = {0.5}, A3[] = {0.0, 0.5}, A4[] = {0.0, 0.0, 1.0},
                    B[] = {1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0};

/* The step with n = s->n, a constant for the common small sizes
 * (mbd_integ__rk4_step), so that the compiler unrolls the loops over the
 * state: the same operations in the same order, the same bits. */
MBD_INTEG_ALWAYS_INLINE
static inline int rk4_step_n(mbd_integ *s, mbd_ode_fn f, void *ctx, double *t, double *y,
                             double *h, double tmax, mbd_err *err, const size_t n)
{
  double *k1 = s->k[0], *k2 = s->k[1], *k3 = s->k[2], *k4 = s->k[3];
  double *yt = s->ytmp, *yn = s->ynew;
  const double t0 = *t;
  double hh = *h, hs, t1;
  int rc, retries = 0;
  size_t i;

  if ((rc = mbd_integ__state_ok(s, y, t0, err, n)) != MBD_OK) return rc;
  rc = mbd_integ__start_slope(s, f, ctx, t0, y, k1, err, n);
  if (rc != MBD_OK) return rc;
  if (s->step_ft && (rc = mbd_integ__start_tangent(s, f, s->step_ft, ctx, t0, y, s->step_dy,
                                                   s->step_ldy, err)) != 0)
    return rc;

  for (;;) {
    if (tmax - t0 <= hh * (1.0 + RK4_CLIP_SLACK)) {
      hs = tmax - t0;
      t1 = tmax;
    } else {
      hs = hh;
      t1 = t0 + hs;
    }
    /* each stage's tangent right after the stage (ft reuses f's work) */
    MBD_INTEG_UNROLL
    for (i = 0; i < n; i++) yt[i] = y[i] + 0.5 * hs * k1[i];
    rc = mbd_integ__eval(s, f, ctx, t0 + 0.5 * hs, yt, k2, 2, err);
    if (rc == MBD_OK && s->step_ft)
      rc = mbd_integ__stage_tangent(s, s->step_ft, ctx, t0 + 0.5 * hs, yt, 1, A2, hs, 0, err);
    if (rc == MBD_OK) {
      MBD_INTEG_UNROLL
      for (i = 0; i < n; i++) yt[i] = y[i] + 0.5 * hs * k2[i];
      rc = mbd_integ__eval(s, f, ctx, t0 + 0.5 * hs, yt, k3, 3, err);
    }
    if (rc == MBD_OK && s->step_ft)
      rc = mbd_integ__stage_tangent(s, s->step_ft, ctx, t0 + 0.5 * hs, yt, 2, A3, hs, 0, err);
    if (rc == MBD_OK) {
      MBD_INTEG_UNROLL
      for (i = 0; i < n; i++) yt[i] = y[i] + hs * k3[i];
      rc = mbd_integ__eval(s, f, ctx, t1, yt, k4, 4, err);
    }
    if (rc == MBD_OK && s->step_ft)
      rc = mbd_integ__stage_tangent(s, s->step_ft, ctx, t1, yt, 3, A4, hs, 0, err);
    if (rc < 0) return rc;
    if (rc == MBD_OK) break;
    /* f asked for a smaller step */
    hh = 0.25 * hs;
    if (++retries > MBD_INTEG_MAX_RETRY || t0 + hh == t0)
      return mbd_err_set(err, MBD_ESTEP,
                         "integ: rk4: f still asks for a smaller step after %d "
                         "retries at t = %.17g (h = %g)",
                         retries, t0, hh);
  }

  MBD_INTEG_UNROLL

  for (i = 0; i < n; i++)
    yn[i] = y[i] + hs / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
  if (!mbd_integ__finite(yn, n))
    return mbd_err_set(err, MBD_ENONFINITE,
                       "integ: rk4: non-finite result of the step at t = %.17g "
                       "(h = %g)", t0, hs);

  mbd_integ__accept(s, f, ctx, t0, t1, y, n);
  s->dy1_ok = 0;
  if (s->step_ft) {
    mbd_integ__tan_comb(s, s->ty1, B, 4, hs);
    s->tdy1_ok = 0;
    mbd_integ__tan_accept(s, s->step_ft, s->step_dy, s->step_ldy);
  }
  memcpy(y, yn, n * sizeof *y);
  *t = t1;
  return MBD_OK;
}

int mbd_integ__rk4_step(mbd_integ *s, mbd_ode_fn f, void *ctx, double *t,
                        double *y, double *h, double tmax, mbd_err *err)
{
  switch (s->n) {   /* the reduced walkers' [q_I | q̇_I]: 2, 3 coordinates */
  case 4: return rk4_step_n(s, f, ctx, t, y, h, tmax, err, 4);
  case 6: return rk4_step_n(s, f, ctx, t, y, h, tmax, err, 6);
  default: return rk4_step_n(s, f, ctx, t, y, h, tmax, err, s->n);
  }
}

/* The end slope dy1 = f(t1, y1), evaluated when first needed; with the
 * step's tangents, its tangent tdy1 right after it. */
static int end_slope(mbd_integ *s, mbd_err *err)
{
  int rc;
  int want_tan = s->have_tan && s->ft && !s->tdy1_ok;
  if (s->dy1_ok && !want_tan) return MBD_OK;
  rc = mbd_integ__eval(s, s->f, s->ctx, s->t1, s->y1, s->dy1, 5, err);
  if (rc > 0)
    return mbd_err_set(err, MBD_EDOMAIN,
                       "integ: rk4: interp: f rejects the end point of the "
                       "last step (t = %.17g); no end slope", s->t1);
  if (rc < 0) return rc;
  s->dy1_ok = 1;
  if (want_tan) {
    rc = s->ft(s->ctx, s->t1, s->y1, s->dy1, s->nt, s->ty1, s->n, s->tdy1, s->n, err);
    if (rc != MBD_OK) return rc;
    s->tdy1_ok = 1;
  }
  return MBD_OK;
}

/* Cubic Hermite on [t0, t1] from y and f at both ends (O(h^4) error). */
int mbd_integ__rk4_interp(mbd_integ *s, double t, double *y, mbd_err *err)
{
  const size_t n = s->n;
  const double h = s->t1 - s->t0, th = (t - s->t0) / h, u = 1.0 - th;
  double h00, h10, h01, h11;
  size_t i;

  int rc = end_slope(s, err);
  if (rc != MBD_OK) return rc;
  h00 = (1.0 + 2.0 * th) * u * u;
  h10 = th * u * u * h;
  h01 = th * th * (3.0 - 2.0 * th);
  h11 = -th * th * u * h;
  for (i = 0; i < n; i++)
    y[i] = h00 * s->y0[i] + h10 * s->dy0[i] + h01 * s->y1[i] + h11 * s->dy1[i];
  return MBD_OK;
}

/* The Hermite interpolant's time derivative and the interpolant of the
 * tangents (y0, k1 = dy0, y1, dy1 each replaced by its tangent). */
int mbd_integ__rk4_interp_tangents(mbd_integ *s, double t, double *ydot, double *dy,
                                   size_t ldy, mbd_err *err)
{
  const size_t n = s->n;
  const double h = s->t1 - s->t0, th = (t - s->t0) / h, u = 1.0 - th;
  const double h00 = (1.0 + 2.0 * th) * u * u, h10 = th * u * u * h;
  const double h01 = th * th * (3.0 - 2.0 * th), h11 = -th * th * u * h;
  const double d00 = 6.0 * th * th - 6.0 * th, d10 = (3.0 * th * th - 4.0 * th + 1.0) * h;
  const double d01 = -d00, d11 = (3.0 * th * th - 2.0 * th) * h;
  int rc = end_slope(s, err);
  size_t i;
  if (rc != MBD_OK) return rc;
  if (ydot)
    for (i = 0; i < n; i++)
      ydot[i] = (d00 * s->y0[i] + d10 * s->dy0[i] + d01 * s->y1[i] + d11 * s->dy1[i]) / h;
  for (int j = 0; j < s->nt; j++) {
    const size_t o = (size_t)j * n;
    double *out = dy + (size_t)j * ldy;
    if (t == s->t0 || t == s->t1) {
      memcpy(out, (t == s->t0 ? s->ty0 : s->ty1) + o, n * sizeof(double));
      continue;
    }
    for (i = 0; i < n; i++)
      out[i] = h00 * s->ty0[o + i] + h10 * s->tk[0][o + i] + h01 * s->ty1[o + i] +
               h11 * s->tdy1[o + i];
  }
  return MBD_OK;
}
