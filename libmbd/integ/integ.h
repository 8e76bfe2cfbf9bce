/* libmbd/integ/integ.h — one-step-at-a-time ODE integrators (as GSL odeiv2:
 * the stepper keeps its own stage storage; the caller owns the loop).
 *
 *   MBD_INTEG_RK4     classical Runge–Kutta 4, fixed step h (the paper's).
 *                     Interpolant: cubic Hermite from y and f at both ends
 *                     (the paper's third-order polynomial); f at the end is
 *                     evaluated lazily, only when an interpolation needs it.
 *   MBD_INTEG_DOPRI5  Dormand–Prince 5(4) with error control and the
 *                     4th-order continuous extension (dense output).
 *
 * The caller may change y between steps (e.g. project it onto constraints):
 * the stepper notices (the y passed in differs from the y it ended with) and
 * re-evaluates f there instead of reusing the last stage (FSAL).
 *
 * Tangents (forward sensitivities, optional): mbd_integ_step_tangents takes
 * the same step and carries nt directions δy with it — every stage with its
 * tangent δk = f'(y_stage) δy_stage (from the caller's ft, called right
 * after f at the same stage), combined with the same coefficients as the
 * stages, the step size held fixed (the derivative of the step as computed).
 * The interpolant's tangent (mbd_integ_interp_tangents) is the same
 * interpolant of the tangents of its end points and stages.  The state y
 * follows exactly the same arithmetic with or without tangents.
 *
 * No allocation after mbd_integ_alloc (and mbd_integ_set_tangents). */
#ifndef MBD_INTEG_INTEG_H
#define MBD_INTEG_INTEG_H

#include <stddef.h>

#include "libmbd/util/err.h"

/* dydt = f(t, y).  Return 0 on success, > 0 to ask for a retry with a smaller
 * step (MBD_RETRY; e.g. the state left the domain of the model), < 0 for an
 * error (fill err).  */
typedef int (*mbd_ode_fn)(void *ctx, double t, const double *y, double *dydt,
                          mbd_err *err);

/* The tangents of f at (t, y): for each of nt directions dy + j*ldy (n
 * entries), ddydt + j*ldd = ∂f/∂y · dy_j.  Called right after f(ctx, t, y,
 * dydt) returned MBD_OK for the same t and y, with nothing in between, so it
 * may reuse what f left in ctx (a factorisation).  Returns MBD_OK or a
 * negative code (fill err). */
typedef int (*mbd_ode_tangent_fn)(void *ctx, double t, const double *y, const double *dydt,
                                  int nt, const double *dy, size_t ldy, double *ddydt,
                                  size_t ldd, mbd_err *err);

typedef enum { MBD_INTEG_RK4 = 0, MBD_INTEG_DOPRI5 } mbd_integ_kind;

typedef struct mbd_integ mbd_integ;

mbd_integ *mbd_integ_alloc(mbd_integ_kind kind, size_t n, mbd_err *err);
void mbd_integ_free(mbd_integ *s);
const char *mbd_integ_name(mbd_integ_kind kind);   /* "rk4", "dopri5" */

/* Error control for the adaptive method: per component
 * err_i <= atol + rtol * max(|y_i|, |y_new_i|).  Ignored by RK4. */
void mbd_integ_set_tol(mbd_integ *s, double rtol, double atol);
/* Step size bounds for the adaptive method (hmin: below it MBD_ESTEP). */
void mbd_integ_set_hlimits(mbd_integ *s, double hmin, double hmax);

/* yes != 0: the right-hand side f guarantees that it returns an error for a
 * non-finite y and never MBD_OK with a non-finite dy (the hybrid driver's
 * f, mbd_forward, checks both).  The stepper then leaves out its own checks
 * of every stage state and slope (two passes over the state per
 * evaluation).  Default 0: the stepper checks. */
void mbd_integ_set_f_finite(mbd_integ *s, int yes);

/* The evaluation at a step's end point (NULL: f itself).  DOPRI5's last
 * stage k7 = f(t1, y1), the slope at the new point (first same as last),
 * is computed by f_end with the step's ctx, on rejected steps too: the same
 * slope as f's, and whatever more the caller wants at every end point (the
 * hybrid driver: the forces, gaps and dependent coordinates of its reduced
 * equations there, in the same evaluation).  So when an accepted DOPRI5
 * step returns, the last call of f_end was at the new (t, y), and no other
 * evaluation came after it.  RK4 does not call it: its end point is no
 * stage of its step. */
void mbd_integ_set_end_fn(mbd_integ *s, mbd_ode_fn f_end);

/* Forget everything cached (after a discontinuity such as an impact). */
void mbd_integ_reset(mbd_integ *s);

/* Take one accepted step from (*t, y) of size at most *h and at most
 * (tmax - *t).  On return *t and y are the new point, *h is the step size
 * suggested for the next step (RK4: unchanged unless clipped by tmax).
 * The last step [t0, t1] stays available for mbd_integ_interp.
 * Returns MBD_OK or a negative code (MBD_ESTEP when the adaptive step would
 * underflow hmin, MBD_ENONFINITE on NaN/Inf in the state, or f's error). */
int mbd_integ_step(mbd_integ *s, mbd_ode_fn f, void *ctx, double *t, double *y,
                   double *h, double tmax, mbd_err *err);

/* Tell the stepper that f(t, y) = dydt, computed by the caller (e.g. while
 * checking constraint forces at a projected state): the next step from
 * exactly this (t, y) uses it as its first stage instead of evaluating f.
 * Cleared by mbd_integ_reset. */
void mbd_integ_set_slope(mbd_integ *s, double t, const double *y, const double *dydt);

/* The slope f(t1, y1) at the end point of the last step, computed by the
 * caller there (y as the step returned it): kept as the step's end slope,
 * so that the next step from that unchanged point starts with it (first
 * same as last) and an interpolation of the step (RK4's cubic Hermite)
 * does not evaluate it.  Ignored when the end slope is known already
 * (DOPRI5: k7) or there is no step. */
void mbd_integ_set_end_slope(mbd_integ *s, const double *dydt);

/* Bounds of the last step. */
void mbd_integ_last_step(const mbd_integ *s, double *t0, double *t1);

/* Interpolated state at time t in [t0, t1] of the last step (dense output or
 * cubic Hermite); may evaluate f once (RK4's end slope, cached; with the f
 * and ctx given to the last mbd_integ_step).  Returns
 * MBD_OK or an error from f. */
int mbd_integ_interp(mbd_integ *s, double t, double *y, mbd_err *err);

/* Room for nt tangent directions (0: none; allocates, so call it before the
 * stepping loop).  MBD_ENOMEM. */
int mbd_integ_set_tangents(mbd_integ *s, int nt, mbd_err *err);

/* mbd_integ_step carrying the nt directions of mbd_integ_set_tangents:
 * dy + j*ldy (n entries each) holds the tangents of y at the start and
 * receives those of the new point.  The start slope's tangent is the one given
 * with mbd_integ_set_slope_tangents when the start is that of
 * mbd_integ_set_slope, else f and ft are evaluated there (one extra
 * evaluation).  The tangents of the step stay available to
 * mbd_integ_interp_tangents until the next step. */
int mbd_integ_step_tangents(mbd_integ *s, mbd_ode_fn f, mbd_ode_tangent_fn ft, void *ctx,
                            double *t, double *y, double *dy, size_t ldy, double *h, double tmax,
                            mbd_err *err);

/* With mbd_integ_set_slope: the tangents of that slope (ddydt + j*ld, n
 * entries, nt directions), for the next mbd_integ_step_tangents from there. */
void mbd_integ_set_slope_tangents(mbd_integ *s, const double *ddydt, size_t ld);

/* The interpolant of the last mbd_integ_step_tangents at t in [t0, t1]: its
 * time derivative into ydot (n, if not NULL) and the tangents into dy + j*ldy
 * (n entries, nt directions; exact at the end points, as mbd_integ_interp).
 * May evaluate f and ft once (RK4's end slope).  MBD_EINVAL when the last
 * step was taken without tangents. */
int mbd_integ_interp_tangents(mbd_integ *s, double t, double *ydot, double *dy, size_t ldy,
                              mbd_err *err);

/* dst becomes src (the same kind and dimension, without tangents):
 * its last step, cached slopes, given slope and step-size memory, so that
 * dst steps and interpolates bit for bit as src would; ctx replaces src's
 * context for the lazily evaluated end slope and the FSAL identity test
 * (the copy belongs to another caller: libmbd/gait/multifloor.c).  The
 * evaluation count is dst's own.  MBD_EINVAL when they do not match. */
int mbd_integ_copy(mbd_integ *dst, const mbd_integ *src, void *ctx, mbd_err *err);

/* Number of evaluations of f since alloc (for benchmarks and tests). */
long mbd_integ_nfev(const mbd_integ *s);

#endif
