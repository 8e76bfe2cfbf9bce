/* libmbd/integ/dopri5.c — Dormand–Prince 5(4) with Hairer's step-size
 * control and continuous extension, following DOPRI5 (Hairer, Nørsett &
 * Wanner, Solving ODEs I, II.4–II.6 and the Fortran code dopri5.f):
 *   - FSAL: k7 = f(t1, y1) is the next k1 when the caller leaves y alone;
 *   - RMS error norm with weights atol + rtol*max(|y_i|, |y1_i|);
 *   - PI control with Lund stabilisation: fac = err^(0.2-0.75*beta) /
 *     facold^beta / 0.9, beta = 0.04, the new step h/fac bounded to
 *     [h/5, 10 h]; no increase right after a rejection;
 *   - HINIT initial step when *h <= 0;
 *   - dense output: the 4th-order extension (CONTD5, coefficients d1..d7).
 * Rejected steps are retried here; only an accepted step returns.
 *
 * The step suggested after a step clipped to reach tmax is not smaller than
 * the step asked for (as GSL's evolve): the clipped step may be tiny and its
 * error says nothing about the natural step. */
#include <math.h>
#include <string.h>

#include "libmbd/integ/integ_internal.h"

static const double
  c2 = 1.0 / 5.0, c3 = 3.0 / 10.0, c4 = 4.0 / 5.0, c5 = 8.0 / 9.0,
  a21 = 1.0 / 5.0,
  a31 = 3.0 / 40.0, a32 = 9.0 / 40.0,
  a41 = 44.0 / 45.0, a42 = -56.0 / 15.0, a43 = 32.0 / 9.0,
  a51 = 19372.0 / 6561.0, a52 = -25360.0 / 2187.0, a53 = 64448.0 / 6561.0,
  a54 = -212.0 / 729.0,
  a61 = 9017.0 / 3168.0, a62 = -355.0 / 33.0, a63 = 46732.0 / 5247.0,
  a64 = 49.0 / 176.0, a65 = -5103.0 / 18656.0,
  a71 = 35.0 / 384.0, a73 = 500.0 / 1113.0, a74 = 125.0 / 192.0,
  a75 = -2187.0 / 6784.0, a76 = 11.0 / 84.0,
  e1 = 71.0 / 57600.0, e3 = -71.0 / 16695.0, e4 = 71.0 / 1920.0,
  e5 = -17253.0 / 339200.0, e6 = 22.0 / 525.0, e7 = -1.0 / 40.0,
  d1 = -12715105075.0 / 11282082432.0, d3 = 87487479700.0 / 32700410799.0,
  d4 = -10690763975.0 / 1880347072.0, d5 = 701980252875.0 / 199316789632.0,
  d6 = -1453857185.0 / 822651844.0, d7 = 69997945.0 / 29380423.0;

#define SAFE 0.9
#define BETA 0.04
#define FACMIN 0.2    /* new h >= h * FACMIN */
#define FACMAX 10.0   /* new h <= h * FACMAX */
#define CLIP_SLACK 1.01

/* fmax(x, y) for x, y >= +0 or NaN, inline (gcc calls libm's fmax, as it
 * must keep its treatment of NaN: the other argument) */
static inline double max_abs(double x, double y) { return x > y || y != y ? x : y; }

/* C's fmax and fmin, inline, with glibc's results on x86-64 (maxsd/minsd:
 * of two equal values the second; a NaN gives the other argument): gcc
 * calls libm for them, seven times a step */
static inline double max2(double x, double y) { return x != x ? y : y != y ? x : x > y ? x : y; }
static inline double min2(double x, double y) { return x != x ? y : y != y ? x : x < y ? x : y; }

static double weight(const mbd_integ *s, double a, double b)
{
  return s->atol + s->rtol * max_abs(fabs(a), fabs(b));
}

/* HINIT: h with h^5 * |y''| ~ 0.01 in the weighted norm, from one explicit
 * Euler probe.  k1 = f(t, y) is known; k[1] and ytmp are scratch. */
static int hinit(mbd_integ *s, mbd_ode_fn f, void *ctx, double t,
                 const double *y, double hmax, double *hout, mbd_err *err)
{
  const size_t n = s->n;
  const double *k1 = s->k[0];
  double *f1 = s->k[1], *yt = s->ytmp;
  double dnf = 0.0, dny = 0.0, der2, der12, h, h1, sk;
  int rc, tries;
  size_t i;

  for (i = 0; i < n; i++) {
    sk = weight(s, y[i], 0.0);
    dnf += (k1[i] / sk) * (k1[i] / sk);
    dny += (y[i] / sk) * (y[i] / sk);
  }
  dnf /= (double)n;
  dny /= (double)n;
  h = (dnf <= 1e-10 || dny <= 1e-10) ? 1e-6 : 0.01 * sqrt(dny / dnf);
  h = fmin(h, hmax);
  /* A failing probe (f > 0 or a non-finite slope) only means h is too
   * large; it is not an error of the step. */
  for (tries = 0;; tries++) {
    for (i = 0; i < n; i++) yt[i] = y[i] + h * k1[i];
    if (mbd_integ__finite(yt, n)) {
      rc = f(ctx, t + h, yt, f1, err);
      s->nfev++;
      if (rc < 0) return rc;
      if (rc == MBD_OK && mbd_integ__finite(f1, n)) break;
    }
    if (tries >= MBD_INTEG_MAX_RETRY) {
      *hout = h;
      return MBD_OK;
    }
    h *= 0.25;
  }
  der2 = 0.0;
  for (i = 0; i < n; i++) {
    sk = weight(s, y[i], 0.0);
    der2 += ((f1[i] - k1[i]) / sk) * ((f1[i] - k1[i]) / sk);
  }
  der2 = sqrt(der2 / (double)n) / h;
  der12 = fmax(fabs(der2), sqrt(dnf));
  h1 = der12 <= 1e-15 ? fmax(1e-6, h * 1e-3) : pow(0.01 / der12, 0.2);
  *hout = fmin(fmin(100.0 * h, h1), hmax);
  return MBD_OK;
}

/* The rows of the tableau as arrays, for the tangents of the stages (each
 * right after its stage; the last is the end point y1). */
static const double A2[] = {a21}, A3[] = {a31, a32}, A4[] = {a41, a42, a43},
                    A5[] = {a51, a52, a53, a54}, A6[] = {a61, a62, a63, a64, a65},
                    A7[] = {a71, 0.0, a73, a74, a75, a76};

/* Stages 2..7 of a step of size h from (t, y); k1 given.  ynew = the 5th
 * order result, k[6] = f(t + h, ynew).  *errn = RMS weighted error.  With
 * tangents (s->step_ft) each stage's tangent right after it.  n = s->n
 * (a constant in the specialised steps: mbd_integ__dopri5_step). */
MBD_INTEG_ALWAYS_INLINE
static inline int stages_n(mbd_integ *s, mbd_ode_fn f, void *ctx, double t, double t1,
                           const double *y, double h, double *errn, mbd_err *err, const size_t n)
{
  double *k1 = s->k[0], *k2 = s->k[1], *k3 = s->k[2], *k4 = s->k[3],
         *k5 = s->k[4], *k6 = s->k[5], *k7 = s->k[6];
  double *yt = s->ytmp, *yn = s->ynew, sum = 0.0, e, sk;
  size_t i;
  int rc;

  MBD_INTEG_UNROLL

  for (i = 0; i < n; i++) yt[i] = y[i] + h * a21 * k1[i];
  if ((rc = mbd_integ__eval(s, f, ctx, t + c2 * h, yt, k2, 2, err))) return rc;
  if (s->step_ft && (rc = mbd_integ__stage_tangent(s, s->step_ft, ctx, t + c2 * h, yt, 1, A2, h, 0, err)))
    return rc;
  MBD_INTEG_UNROLL
  for (i = 0; i < n; i++) yt[i] = y[i] + h * (a31 * k1[i] + a32 * k2[i]);
  if ((rc = mbd_integ__eval(s, f, ctx, t + c3 * h, yt, k3, 3, err))) return rc;
  if (s->step_ft && (rc = mbd_integ__stage_tangent(s, s->step_ft, ctx, t + c3 * h, yt, 2, A3, h, 0, err)))
    return rc;
  MBD_INTEG_UNROLL
  for (i = 0; i < n; i++)
    yt[i] = y[i] + h * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
  if ((rc = mbd_integ__eval(s, f, ctx, t + c4 * h, yt, k4, 4, err))) return rc;
  if (s->step_ft && (rc = mbd_integ__stage_tangent(s, s->step_ft, ctx, t + c4 * h, yt, 3, A4, h, 0, err)))
    return rc;
  MBD_INTEG_UNROLL
  for (i = 0; i < n; i++)
    yt[i] = y[i] + h * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
  if ((rc = mbd_integ__eval(s, f, ctx, t + c5 * h, yt, k5, 5, err))) return rc;
  if (s->step_ft && (rc = mbd_integ__stage_tangent(s, s->step_ft, ctx, t + c5 * h, yt, 4, A5, h, 0, err)))
    return rc;
  MBD_INTEG_UNROLL
  for (i = 0; i < n; i++)
    yt[i] = y[i] + h * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i]
                        + a65 * k5[i]);
  if ((rc = mbd_integ__eval(s, f, ctx, t1, yt, k6, 6, err))) return rc;
  if (s->step_ft && (rc = mbd_integ__stage_tangent(s, s->step_ft, ctx, t1, yt, 5, A6, h, 0, err)))
    return rc;
  MBD_INTEG_UNROLL
  for (i = 0; i < n; i++)
    yn[i] = y[i] + h * (a71 * k1[i] + a73 * k3[i] + a74 * k4[i] + a75 * k5[i]
                        + a76 * k6[i]);
  /* the new point's slope, by f_end when the caller wants more there */
  if ((rc = mbd_integ__eval(s, s->f_end ? s->f_end : f, ctx, t1, yn, k7, 7, err))) return rc;
  if (s->step_ft && (rc = mbd_integ__stage_tangent(s, s->step_ft, ctx, t1, yn, 6, A7, h, 1, err)))
    return rc;

  MBD_INTEG_UNROLL

  for (i = 0; i < n; i++) {
    e = h * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i]
             + e7 * k7[i]);
    sk = weight(s, y[i], yn[i]);
    if (sk > 0.0) e /= sk;
    else if (e != 0.0) e = HUGE_VAL;
    sum += e * e;
  }
  *errn = sqrt(sum / (double)n);
  return MBD_OK;
}

/* The dense-output coefficients of the accepted step (n as in stages_n). */
MBD_INTEG_ALWAYS_INLINE
static inline void dense_coeffs_n(mbd_integ *s, const double *y, double hs, const size_t n)
{
  const double *y1 = s->ynew, *k1 = s->k[0], *k3 = s->k[2], *k4 = s->k[3], *k5 = s->k[4],
               *k6 = s->k[5], *k7 = s->k[6];
  double *r1 = s->rc[0], *r2 = s->rc[1], *r3 = s->rc[2], *r4 = s->rc[3], *r5 = s->rc[4];
  MBD_INTEG_UNROLL
  for (size_t i = 0; i < n; i++) {
    double ydiff = y1[i] - y[i], bspl = hs * k1[i] - ydiff;
    r1[i] = y[i];
    r2[i] = ydiff;
    r3[i] = bspl;
    r4[i] = ydiff - hs * k7[i] - bspl;
    r5[i] = hs * (d1 * k1[i] + d3 * k3[i] + d4 * k4[i] + d5 * k5[i] + d6 * k6[i] + d7 * k7[i]);
  }
}


/* The step with n = s->n, a constant for the common small sizes
 * (mbd_integ__dopri5_step), so that the compiler unrolls the loops over the
 * state: the same operations in the same order, the same bits. */
MBD_INTEG_ALWAYS_INLINE
static inline int dopri5_step_n(mbd_integ *s, mbd_ode_fn f, void *ctx, double *t, double *y,
                                double *h, double tmax, mbd_err *err, const size_t n)
{
  const double t0 = *t;
  const double hmax = s->hmax > 0.0 ? s->hmax : HUGE_VAL;
  const double hmin = s->hmin > 0.0 ? s->hmin : 1e-14 * max2(1.0, fabs(t0));
  double *k1 = s->k[0], *k7 = s->k[6];
  double hh, hs = 0.0, t1, errn, fac11, fac, hnew = 0.0, hreq;
  int rc, retries = 0, rejected = 0, clipped;

  if ((rc = mbd_integ__state_ok(s, y, t0, err, n)) != MBD_OK) return rc;
  rc = mbd_integ__start_slope(s, f, ctx, t0, y, k1, err, n);
  if (rc != MBD_OK) return rc;
  if (s->step_ft && (rc = mbd_integ__start_tangent(s, f, s->step_ft, ctx, t0, y, s->step_dy,
                                                   s->step_ldy, err)) != 0)
    return rc;
  hh = *h;
  if (!(hh > 0.0)) {
    rc = hinit(s, f, ctx, t0, y, hmax, &hh, err);
    if (rc != MBD_OK) return rc;
  }
  hh = min2(hh, hmax);
  hreq = hh;

  for (;;) {
    if (!(hh >= hmin) || t0 + hh == t0)
      return mbd_err_set(err, MBD_ESTEP,
                         "integ: dopri5: step size underflow at t = %.17g: "
                         "h = %g < hmin = %g", t0, hh, hmin);
    clipped = t0 + CLIP_SLACK * hh >= tmax;
    hs = clipped ? tmax - t0 : hh;
    t1 = clipped ? tmax : t0 + hs;

    rc = stages_n(s, f, ctx, t0, t1, y, hs, &errn, err, n);
    if (rc < 0) return rc;
    if (rc > 0) {   /* f asked for a smaller step */
      if (++retries > MBD_INTEG_MAX_RETRY)
        return mbd_err_set(err, MBD_ESTEP,
                           "integ: dopri5: f still asks for a smaller step "
                           "after %d retries at t = %.17g (h = %g)",
                           MBD_INTEG_MAX_RETRY, t0, hs);
      hh = 0.25 * hs;
      rejected = 1;
      continue;
    }
    fac11 = pow(errn, 0.2 - 0.75 * BETA);
    fac = fac11 / pow(s->facold, BETA);
    fac = max2(1.0 / FACMAX, min2(1.0 / FACMIN, fac / SAFE));
    if (errn <= 1.0) {
      hnew = min2(hs / fac, hmax);
      s->facold = max2(errn, 1e-4);
      if (rejected) hnew = min2(hnew, hs);
      else if (clipped) hnew = max2(hnew, hreq);
      break;
    }
    hh = hs / min2(1.0 / FACMIN, fac11 / SAFE);
    rejected = 1;
  }

  dense_coeffs_n(s, y, hs, n);
  mbd_integ__accept(s, f, ctx, t0, t1, y, n);
  memcpy(s->dy1, k7, n * sizeof *k7);
  s->dy1_ok = 1;
  if (s->step_ft) {
    s->hlast = hs;
    mbd_integ__tan_accept(s, s->step_ft, s->step_dy, s->step_ldy);
  }
  memcpy(y, s->ynew, n * sizeof *y);
  *t = t1;
  *h = hnew;
  return MBD_OK;
}

int mbd_integ__dopri5_step(mbd_integ *s, mbd_ode_fn f, void *ctx, double *t,
                           double *y, double *h, double tmax, mbd_err *err)
{
  switch (s->n) {   /* the reduced walkers' [q_I | q̇_I]: 2, 3 coordinates */
  case 4: return dopri5_step_n(s, f, ctx, t, y, h, tmax, err, 4);
  case 6: return dopri5_step_n(s, f, ctx, t, y, h, tmax, err, 6);
  default: return dopri5_step_n(s, f, ctx, t, y, h, tmax, err, s->n);
  }
}

/* CONTD5: y(t0 + theta h) on the last accepted step. */
void mbd_integ__dopri5_interp(const mbd_integ *s, double t, double *y)
{
  const double th = (t - s->t0) / (s->t1 - s->t0), th1 = 1.0 - th;
  size_t i;
  for (i = 0; i < s->n; i++)
    y[i] = s->rc[0][i]
           + th * (s->rc[1][i]
                   + th1 * (s->rc[2][i] + th * (s->rc[3][i] + th1 * s->rc[4][i])));
}

/* The continuous extension's time derivative (from rc) and the extension of
 * the tangents (from ty0, ty1 and the stage tangents, the same formula). */
void mbd_integ__dopri5_interp_tangents(const mbd_integ *s, double t, double *ydot, double *dy,
                                       size_t ldy)
{
  const double h = s->t1 - s->t0, th = (t - s->t0) / h, th1 = 1.0 - th, hs = s->hlast;
  const size_t n = s->n;
  size_t i;
  if (ydot)
    for (i = 0; i < n; i++) {
      double C = s->rc[3][i] + th1 * s->rc[4][i], dC = -s->rc[4][i];
      double Bv = s->rc[2][i] + th * C, dB = C + th * dC;
      double A = s->rc[1][i] + th1 * Bv, dA = -Bv + th1 * dB;
      ydot[i] = (A + th * dA) / h;
    }
  for (int j = 0; j < s->nt; j++) {
    const size_t o = (size_t)j * n;
    const double *y0 = s->ty0 + o, *y1 = s->ty1 + o, *k1 = s->tk[0] + o, *k3 = s->tk[2] + o,
                 *k4 = s->tk[3] + o, *k5 = s->tk[4] + o, *k6 = s->tk[5] + o, *k7 = s->tk[6] + o;
    double *out = dy + (size_t)j * ldy;
    if (t == s->t0 || t == s->t1) {
      memcpy(out, t == s->t0 ? y0 : y1, n * sizeof(double));
      continue;
    }
    for (i = 0; i < n; i++) {
      double r2 = y1[i] - y0[i], r3 = hs * k1[i] - r2, r4 = r2 - hs * k7[i] - r3;
      double r5 = hs * (d1 * k1[i] + d3 * k3[i] + d4 * k4[i] + d5 * k5[i] + d6 * k6[i] +
                        d7 * k7[i]);
      out[i] = y0[i] + th * (r2 + th1 * (r3 + th * (r4 + th1 * r5)));
    }
  }
}
