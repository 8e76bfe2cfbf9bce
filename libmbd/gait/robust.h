/* libmbd/gait/robust.h — how robust is a gait: the response to floor
 * disturbances (the step map S(v, h) of mbd_gait_map_floor).
 *
 * Gait Sensitivity Norm (Hobbelen & Wisse, IEEE T-RO 23(6), 2007): the
 * disturbed walk is v_{k+1} = S(v_k, h_{k−1}, h_k) (mbd_gait_map_floor: the
 * hind foot at the section stands on the floor of the step before), so the
 * state of the linearised map is (Δv, h_{k−1}):
 *     Δv_{k+1} = A Δv_k + B_p h_{k−1} + B h_k,   e_k = C Δv_k + D_p h_{k−1} + D h_k
 * (A = ∂S/∂v, B = ∂S/∂h, B_p = ∂S/∂hp at the fixed point v*; e the gait
 * indicators of step k).  The response to one unit floor step at step 0
 * (h_0 = 1, every other h_k = 0; Δv_0 = 0) is
 *     e_0 = D,  e_1 = C B + D_p,  e_k = C A^(k−2) (A B + B_p)  (k >= 2),
 * and GSN = sqrt(Σ_{k=0}^{N−1} ||e_k||²).  A, B, B_p, C, D and D_p are
 * exact (one run of the map with its tangents, mbd_gait_exact_floor).
 *
 * Largest survivable step: the walker starts at v*, the floor under its
 * next foothold is h higher (lower for h < 0) and stays there (v_1 =
 * S(v*, 0, h), v_2 = S(v_1, h, 0), then S(v_k, 0, 0)); it survives
 * when every step of N completes and its section point returns to within
 * ret_tol of v* (max-norm, relative to max(1, |v*_i|)) by step N. */
#ifndef MBD_GAIT_ROBUST_H
#define MBD_GAIT_ROBUST_H

#include <signal.h>

#include "libmbd/gait/gait.h"

typedef enum {
  MBD_IND_PERIOD = 0,      /* step period (s) */
  MBD_IND_LENGTH,          /* step length (m, along the slope) */
  MBD_IND_SPEED,           /* length / period (m/s) */
  MBD_IND_VAR              /* a section variable after the step: S(v, h)_i */
} mbd_ind_kind;

typedef struct mbd_indicator {
  mbd_ind_kind kind;
  int var;                 /* MBD_IND_VAR: index into v (the section's independent variables) */
} mbd_indicator;

#define MBD_GSN_MAX_IND 32

/* "period", "length", "speed" or the name of an independent section
 * variable ("phi1", "phi1'"): MBD_ENAME naming it and the choices when
 * there is none. */
int mbd_indicator_parse(const mbd_model *m, const char *name, mbd_indicator *ind, mbd_err *err);
/* Its name into buf. */
const char *mbd_indicator_name(const mbd_model *m, const mbd_indicator *ind, char *buf, size_t size);

/* The indicators' values e (n_ind) of the step from v with the floors hp and
 * h (mbd_gait_map_floor), and S(v, hp, h) into sv.  MBD_ENOCONV when the
 * step does not complete. */
int mbd_gait_indicators(mbd_gait *g, const double *v, double hp, double h, int n_ind,
                        const mbd_indicator *ind, double *e, double *sv, mbd_step_info *info, mbd_err *err);

typedef struct mbd_gsn_result {
  double gsn;
  int steps;                                  /* terms summed (N) */
  double part[MBD_GSN_MAX_IND];               /* sqrt(Σ_k e_k,i²) per indicator */
  double A[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV]; /* ∂S/∂v (column-major) */
  double B[MBD_GAIT_MAX_NV];                  /* ∂S/∂h */
  double Bp[MBD_GAIT_MAX_NV];                 /* ∂S/∂hp */
  double C[MBD_GSN_MAX_IND * MBD_GAIT_MAX_NV]; /* ∂e/∂v (n_ind × nv, column-major) */
  double D[MBD_GSN_MAX_IND];                  /* ∂e/∂h */
  double Dp[MBD_GSN_MAX_IND];                 /* ∂e/∂hp */
  double e0[MBD_GSN_MAX_IND];                 /* the indicators at v* */
  double max_abs;                             /* spectral radius of A */
  double tail;                                /* ||Δv_N||: what the sum left out is of this order */
} mbd_gsn_result;

/* The GSN at v* (a fixed point: the caller's) over `steps` steps (<= 0:
 * until ||Δv_k|| <= 1e-14 ||B|| or 100000 steps).  MBD_EINVAL for more than
 * MBD_GSN_MAX_IND indicators; MBD_ENOCONV when the step from v* does not
 * complete. */
int mbd_gait_gsn(mbd_gait *g, const double *vstar, int n_ind, const mbd_indicator *ind, int steps,
                 mbd_gsn_result *res, mbd_err *err);

/* The response e_k (k < n; n × n_ind, row k at e + k n_ind) of a result of
 * mbd_gait_gsn with nv section variables and n_ind indicators. */
void mbd_gsn_response(const mbd_gsn_result *res, int nv, int n_ind, int n, double *e);

/* One disturbed walk: from v* with the floor ahead h, then `steps` − 1
 * steps on the level floor.  *survived = 1 when every step completes and
 * |v_k − v*| <= ret_tol (relative) at some k <= steps (*k_back = that k);
 * else 0 with why (if not NULL, size bytes) saying what happened and at
 * which step.  Steps that end in a fall, a stop or a state the map is not
 * defined at count as not survived; other errors are returned. */
int mbd_gait_survive(mbd_gait *g, const double *vstar, double h, int steps, double ret_tol,
                     int *survived, int *k_back, char *why, size_t size, mbd_err *err);

typedef struct mbd_survivable {
  double h_ok;             /* the largest |h| survived (signed: down < 0) */
  double h_fail;           /* the smallest |h| found not survived (signed; ±INFINITY:
                            * none up to hmax) */
  int k_back;              /* steps back to the cycle at h_ok */
  int walks;               /* disturbed walks simulated */
  char why[256];           /* what happened at h_fail */
} mbd_survivable;

/* The largest step down (dir < 0) or up (dir > 0): |h| doubled from h0
 * until a walk fails (or |h| passes hmax), then bisected until the bracket
 * is at most tol wide.  Survival need not be monotone in h: the result is
 * the first boundary met from 0 on that doubling grid.  MBD_EINVAL for
 * tol <= 0, h0 <= 0 or hmax < h0. */
int mbd_gait_survivable(mbd_gait *g, const double *vstar, int dir, int steps, double ret_tol,
                        double tol, double h0, double hmax, mbd_survivable *res, mbd_err *err);

/* ---- along a parameter ---- */

typedef struct mbd_robust_opts {
  int n_ind;                         /* the indicators (mbd_gait_gsn) */
  const mbd_indicator *ind;
  int gsn_steps;                     /* as mbd_gait_gsn's steps */
  int survivable;                    /* also the steps down and up: */
  int walk_steps;                    /*   as mbd_gait_survivable */
  double ret_tol, tol, h0, hmax;
  int threads;                       /* <= 0: OpenMP's default */
  /* a study resumed or distributed (mbd-run gsn --resume, mpirun): */
  int part, parts;                   /* parts > 1: only the values i with i % parts == part here */
  volatile sig_atomic_t *cancel;     /* set (e.g. by SIGINT): the values not finished stay done = 0 */
  /* after each task (a value's GSN and step down, or its step up), one
   * thread at a time: the tasks done on this part, and those to do on all
   * parts; non-zero: stop as cancel does */
  int (*progress)(void *ctx, long done, long total);
  void *ctx;
} mbd_robust_opts;

typedef struct mbd_robust_point {
  double param;
  int fixed;                         /* a fixed point was found: v */
  int ok;                            /* and its GSN (not for an unstable one: why) */
  int done;                          /* its results are in (computed, kept by the caller, or no fixed point) */
  double v[MBD_GAIT_MAX_NV];
  double gsn, max_abs;
  int gsn_steps;                     /* terms summed */
  mbd_survivable down, up;           /* with o->survivable */
  char why[200];                     /* why not ok */
} mbd_robust_point;

/* The GSN (and with o->survivable the largest steps down and up) at n
 * values of parameter ip from a to b (a + (b − a) i / (n − 1)).  The fixed
 * points are followed serially, each from the secant through the last two
 * found (from the last one when that fails; v0 for the first, so point 0 is
 * what mbd_gait_fixedpoint and mbd_gait_gsn give from v0 at p = a); then the GSNs and the survivable steps, independent of one
 * another, run on o->threads OpenMP threads (one gait each): the points do
 * not depend on the thread count.  A value without a fixed point (fixed =
 * 0) or without a GSN (an unstable one: ok = 0) says why; other errors (MBD_ENOMEM, MBD_EINVAL) are
 * returned.  The parameter is restored. */
int mbd_gait_robust_sweep(mbd_gait *g, const mbd_robust_opts *o, int ip, double a, double b, int n,
                          const double *v0, mbd_robust_point *pts, mbd_err *err);

/* mbd_gait_robust_sweep in its two phases, for a study that is resumed
 * (the caller fills in the values it has between them: done = 1) or
 * distributed (every part gets the same fixed points, then its share of
 * the values):
 * the fixed points, serially (pts cleared first: param, fixed, v, why; a
 * value without one is done); */
int mbd_gait_robust_fixed(mbd_gait *g, int ip, double a, double b, int n, const double *v0, mbd_robust_point *pts,
                          mbd_err *err);
/* the GSN and the steps of every value of this part (o->part, o->parts)
 * that has a fixed point and is not done, on o->threads threads; a value
 * whose tasks all finished gets done = 1 (and ok), one cut short by
 * o->cancel or o->progress keeps done = 0.  The parameter is restored. */
int mbd_gait_robust_eval(mbd_gait *g, const mbd_robust_opts *o, int ip, int n, mbd_robust_point *pts,
                         mbd_err *err);

#endif
