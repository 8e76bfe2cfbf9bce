/* libmbd/integ/integ_internal.h — the stepper object shared by integ.c,
 * rk4.c and dopri5.c (not installed). */
#ifndef MBD_INTEG_INTEG_INTERNAL_H
#define MBD_INTEG_INTEG_INTERNAL_H

#include "libmbd/integ/integ.h"

/* f > 0 answers (and the matching h/4 cuts) allowed within one step. */
#define MBD_INTEG_MAX_RETRY 20

struct mbd_integ {
  mbd_integ_kind kind;
  size_t n;
  double rtol, atol;       /* DOPRI5 error control */
  double hmin, hmax;       /* <= 0: default (1e-14*max(1,|t|)), inf */
  long nfev;
  double facold;           /* DOPRI5 PI controller memory (Hairer) */

  /* The last accepted step [t0, t1], its end points and slopes. */
  int have_step;           /* 0 before the first step and after reset */
  int dy1_ok;              /* dy1 = f(t1, y1) is known (FSAL / lazy RK4) */
  double t0, t1;
  mbd_ode_fn f;            /* f and ctx of the last step (for the lazy */
  void *ctx;               /* end slope and the FSAL identity test) */
  double *y0, *y1, *dy0, *dy1;
  double *rc[5];           /* DOPRI5 dense-output coefficients */

  /* Work space of the step in progress (a failed step touches only these,
   * so the last step stays valid for mbd_integ_interp). */
  double *k[7], *ytmp, *ynew;

  /* A start slope supplied by the caller (mbd_integ_set_slope). */
  int given_ok;
  double given_t;
  double *given_y, *given_dy;
  double *mem;             /* one block holding every array above */
};

/* f(t, y) into dy, counted; checks dy for NaN/Inf (MBD_ENONFINITE naming the
 * method, stage and t).  Returns f's code otherwise. */
int mbd_integ__eval(mbd_integ *s, mbd_ode_fn f, void *ctx, double t,
                    const double *y, double *dy, int stage, mbd_err *err);

/* 1 if every v[i] is finite. */
int mbd_integ__finite(const double *v, size_t n);

/* k1 = f(t, y): the cached end slope of the last step when y is bit-identical
 * to the state it produced (same t, f, ctx), else a fresh evaluation.  f > 0
 * here is MBD_ESTEP: no smaller step can move the start point. */
int mbd_integ__start_slope(mbd_integ *s, mbd_ode_fn f, void *ctx, double t,
                           const double *y, double *k1, mbd_err *err);

/* Record the accepted step (t0, y) -> (t1, ynew) with start slope k1. */
void mbd_integ__accept(mbd_integ *s, mbd_ode_fn f, void *ctx, double t0,
                       double t1, const double *y);

int mbd_integ__rk4_step(mbd_integ *s, mbd_ode_fn f, void *ctx, double *t,
                        double *y, double *h, double tmax, mbd_err *err);
int mbd_integ__rk4_interp(mbd_integ *s, double t, double *y, mbd_err *err);

int mbd_integ__dopri5_step(mbd_integ *s, mbd_ode_fn f, void *ctx, double *t,
                           double *y, double *h, double tmax, mbd_err *err);
void mbd_integ__dopri5_interp(const mbd_integ *s, double t, double *y);

#endif
