/* libmbd/integ/integ_internal.h — the stepper object shared by integ.c,
 * rk4.c and dopri5.c (not installed). */
#ifndef MBD_INTEG_INTEG_INTERNAL_H
#define MBD_INTEG_INTEG_INTERNAL_H

#include <math.h>
#include <string.h>

#include "libmbd/integ/integ.h"

/* For the step functions specialised to a constant state size (rk4.c,
 * dopri5.c): inlined into each specialisation, whatever gcc's size model
 * thinks. */
#if defined(__GNUC__)
#define MBD_INTEG_ALWAYS_INLINE __attribute__((always_inline))
/* and their loops over the state unrolled (gcc -O2 leaves a 4-iteration
 * loop with a large body rolled) */
#define MBD_INTEG_UNROLL _Pragma("GCC unroll 8")
#else
#define MBD_INTEG_ALWAYS_INLINE
#define MBD_INTEG_UNROLL
#endif

/* f > 0 answers (and the matching h/4 cuts) allowed within one step. */
#define MBD_INTEG_MAX_RETRY 20

struct mbd_integ {
  mbd_integ_kind kind;
  size_t n;
  double rtol, atol;       /* DOPRI5 error control */
  double hmin, hmax;       /* <= 0: default (1e-14*max(1,|t|)), inf */
  long nfev;
  int f_finite;            /* f checks finiteness itself (mbd_integ_set_f_finite) */
  mbd_ode_fn f_end;        /* the end point's evaluation (mbd_integ_set_end_fn), or NULL */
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

  /* Tangents (mbd_integ_set_tangents): nt directions of n entries, each
   * array n × nt column-major.  ty0, tk[], ty1 (and tdy1) belong to the last
   * step taken with tangents (have_tan); a new step overwrites them. */
  int nt, have_tan;
  mbd_ode_tangent_fn step_ft;   /* the step in progress: ft, or NULL without */
  double *step_dy;              /* tangents, and the caller's tangents with */
  size_t step_ldy;              /* their stride */
  double hlast;            /* DOPRI5: the size of that step (t1 − t0 as taken) */
  mbd_ode_tangent_fn ft;   /* ft of the last step (RK4's lazy end slope) */
  double *ty0, *ty1;       /* tangents of y0, y1 */
  double *tk[7];           /* tangents of the stages */
  double *tdy1;            /* tangent of dy1 (RK4; DOPRI5 uses tk[6]) */
  int tdy1_ok;
  double *tyt;             /* tangent of a stage state (work) */
  double *tgiven;          /* tangent of the given start slope */
  int tgiven_ok;
  double *tmem;            /* one block holding the tangent arrays */
};

/* mbd_integ__eval with the checks of y and dy */
int mbd_integ__eval_checked(mbd_integ *s, mbd_ode_fn f, void *ctx, double t,
                            const double *y, double *dy, int stage, mbd_err *err);

/* f(t, y) into dy, counted; checks y and dy for NaN/Inf (MBD_ENONFINITE
 * naming the method, stage and t) unless f does (s->f_finite).  Returns f's
 * code otherwise.  Inline: it is every stage's. */
static inline int mbd_integ__eval(mbd_integ *s, mbd_ode_fn f, void *ctx, double t,
                                  const double *y, double *dy, int stage, mbd_err *err)
{
  if (!s->f_finite) return mbd_integ__eval_checked(s, f, ctx, t, y, dy, stage, err);
  s->nfev++;
  return f(ctx, t, y, dy, err);
}

/* 1 if every v[i] is finite. */
static inline int mbd_integ__finite(const double *v, size_t n)
{
  for (size_t i = 0; i < n; i++)
    if (!isfinite(v[i])) return 0;
  return 1;
}

/* The start of every step (n = s->n): MBD_ENONFINITE for a state y that
 * is not finite, else the last step's tangents forgotten (a new step) and
 * MBD_OK. */
static inline int mbd_integ__state_ok(mbd_integ *s, const double *y, double t, mbd_err *err,
                                      size_t n)
{
  if (!mbd_integ__finite(y, n))
    return mbd_err_set(err, MBD_ENONFINITE, "integ: %s: non-finite state at t = %.17g",
                       mbd_integ_name(s->kind), t);
  s->have_tan = 0;
  return MBD_OK;
}

/* mbd_integ__start_slope without the cached end slope */
int mbd_integ__start_slope_given(mbd_integ *s, mbd_ode_fn f, void *ctx, double t,
                                 const double *y, double *k1, mbd_err *err);

/* k1 = f(t, y): the cached end slope of the last step when y is bit-identical
 * to the state it produced (same t, f, ctx), else a fresh evaluation.  f > 0
 * here is MBD_ESTEP: no smaller step can move the start point.  Inline, for
 * the steps specialised to a state size (n = s->n). */
static inline int mbd_integ__start_slope(mbd_integ *s, mbd_ode_fn f, void *ctx, double t,
                                         const double *y, double *k1, mbd_err *err, size_t n)
{
  if (s->have_step && s->dy1_ok && f == s->f && ctx == s->ctx && t == s->t1
      && memcmp(y, s->y1, n * sizeof *y) == 0) {
    memcpy(k1, s->dy1, n * sizeof *k1);
    return MBD_OK;
  }
  return mbd_integ__start_slope_given(s, f, ctx, t, y, k1, err);
}

/* Tangents of the start slope: tk[0] from the given slope when (t, y) is
 * the given start, else f and ft at (t, y).  Copies the caller's dy into ty0. */
int mbd_integ__start_tangent(mbd_integ *s, mbd_ode_fn f, mbd_ode_tangent_fn ft, void *ctx,
                             double t, const double *y, const double *dy, size_t ldy,
                             mbd_err *err);

/* out = ty0 + h Σ_{r < ns} a[r] tk[r] (n × nt). */
void mbd_integ__tan_comb(const mbd_integ *s, double *out, const double *a, int ns, double h);

/* The tangent of stage `stage` (0-based), right after f evaluated its slope
 * k[stage] at (t, yt): its state's tangents ty0 + h Σ_{r < stage} a[r] tk[r]
 * (into ty1 when `end`: the stage is the step's end point, else tyt), then
 * tk[stage] = ft along them.  Kept out of line so that the stepping loops
 * without tangents stay as they were. */
int mbd_integ__stage_tangent(mbd_integ *s, mbd_ode_tangent_fn ft, void *ctx, double t,
                             const double *yt, int stage, const double *a, double h, int end,
                             mbd_err *err);

/* After an accepted step with tangents: ty1 holds the new tangents; copy
 * them to the caller's dy and mark the step's tangents valid. */
void mbd_integ__tan_accept(mbd_integ *s, mbd_ode_tangent_fn ft, double *dy, size_t ldy);

/* Record the accepted step (t0, y) -> (t1, ynew) with start slope k1
 * (n = s->n). */
static inline void mbd_integ__accept(mbd_integ *s, mbd_ode_fn f, void *ctx, double t0,
                                     double t1, const double *y, size_t n)
{
  memcpy(s->y0, y, n * sizeof(double));
  memcpy(s->dy0, s->k[0], n * sizeof(double));
  memcpy(s->y1, s->ynew, n * sizeof(double));
  s->t0 = t0;
  s->t1 = t1;
  s->f = f;
  s->ctx = ctx;
  s->have_step = 1;
}

/* With tangents when s->step_ft is set (for this step, by
 * mbd_integ_step_tangents; NULL: none). */
int mbd_integ__rk4_step(mbd_integ *s, mbd_ode_fn f, void *ctx, double *t,
                        double *y, double *h, double tmax, mbd_err *err);
int mbd_integ__rk4_interp(mbd_integ *s, double t, double *y, mbd_err *err);
int mbd_integ__rk4_interp_tangents(mbd_integ *s, double t, double *ydot, double *dy,
                                   size_t ldy, mbd_err *err);

int mbd_integ__dopri5_step(mbd_integ *s, mbd_ode_fn f, void *ctx, double *t,
                           double *y, double *h, double tmax, mbd_err *err);
void mbd_integ__dopri5_interp(const mbd_integ *s, double t, double *y);
void mbd_integ__dopri5_interp_tangents(const mbd_integ *s, double t, double *ydot, double *dy,
                                       size_t ldy);

#endif
