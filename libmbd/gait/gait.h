/* libmbd/gait/gait.h — step-to-step analysis (the paper's section 3):
 * the Poincaré map S(v), its Jacobian, eigenvalues, and Newton–Raphson fixed
 * points (eq 10), for any model with a <section>.
 *
 * v holds the section's independent variables (e.g. φ1, φ̇1, φ̇2 just after
 * heel strike).  S completes the dependent state (mbd_section_state),
 * simulates to the next impact of the section contact, applies the model's
 * relabelling (mirroring: the swaps, then a <section negate> reflection
 * z -> -z, mbd_section_relabel) and returns the independent variables.  With
 * map_steps = k the map covers k steps; for even k no relabelling is applied
 * at all, neither swaps nor reflection (the struck contacts alternate between
 * `after` and its swap partner), which is what models with unequal legs
 * need. */
#ifndef MBD_GAIT_GAIT_H
#define MBD_GAIT_GAIT_H

#include <signal.h>

#include "libmbd/hybrid/hybrid.h"

/* The step-map Jacobian: exact (sensitivities through the hybrid flow with
 * saltation at the events, libmbd/gait/exact.c; the default), or finite
 * differences.  Where the exact replay does not cover an event of the step
 * (a lift-off), MBD_JAC_EXACT falls back to forward differences. */
typedef enum { MBD_JAC_EXACT = 0, MBD_JAC_FORWARD, MBD_JAC_CENTRAL } mbd_jac_kind;
const char *mbd_jac_name(mbd_jac_kind k);   /* "exact", "forward", "central" */

typedef struct mbd_gait_opts {
  mbd_sim_opts sim;
  int map_steps;           /* steps per map (default 1) */
  mbd_jac_kind jac;        /* default exact */
  double fd_step;          /* 0: automatic (see mbd_gait_fd_step) */
  int max_iter;            /* Newton iterations (default 30) */
  double tol;              /* |Δv| for convergence (default 1e-12) */
  double fp_tol;           /* a point is a fixed point when |S(v) − v| and the
                            * section difference (mbd_step_info) are at most
                            * this (default 1e-8) */
} mbd_gait_opts;

void mbd_gait_opts_default(mbd_gait_opts *o);

typedef struct mbd_step_info {
  mbd_outcome outcome;     /* COMPLETED when the map is defined */
  int fail;                /* as mbd_sim_result.fail */
  double period;           /* time of the k steps */
  double length;           /* distance between footholds over the k steps */
  double t_fail;           /* time of a terminal outcome */
  /* The section check: the full state x after the step against the section's
   * completion x̂ of its own independent variables S(v) (same footholds).  A
   * variable the section does not hold (neither independent nor solved from
   * a constraint: its <coordinate> value or rate) that the step changes
   * makes them differ, and then S(v) = v is not a periodic gait. */
  double section_diff;     /* max |x_i − x̂_i| / max(1, |x̂_i|) (0 if not checked) */
  int section_var;         /* its i, into [q | qd] (−1: none) */
  double section_after, section_completed;   /* x_i and x̂_i */
} mbd_step_info;

typedef struct mbd_gait mbd_gait;

mbd_gait *mbd_gait_alloc(const mbd_model *m, const mbd_gait_opts *o, mbd_err *err);
void mbd_gait_free(mbd_gait *g);
int mbd_gait_nv(const mbd_gait *g);
/* The step maps (mbd_gait_map, mbd_gait_map_floor, a difference Jacobian's)
 * and the runs of the exact Jacobian (each a map with its tangents) made
 * with g since it was allocated (for benchmarks; not thread-safe). */
void mbd_gait_counts(const mbd_gait *g, long *maps, long *jacobians);
const mbd_model *mbd_gait_model(const mbd_gait *g);
const mbd_gait_opts *mbd_gait_options(const mbd_gait *g);
/* The run state (parameters live in it: change them with mbd_gait_data()->p). */
mbd_data *mbd_gait_data(mbd_gait *g);
/* Finite-difference step for component j at v (documented in doc/). */
double mbd_gait_fd_step(const mbd_gait *g, const double *v, int j);

/* The model's own section point (its initial state's independent values). */
int mbd_gait_initial_v(mbd_gait *g, double *v, mbd_err *err);

/* S(v).  Returns MBD_OK and info->outcome == MBD_OUT_COMPLETED when the map
 * is defined; MBD_OK with another outcome when the walker falls (etc.);
 * negative on numerical errors. */
int mbd_gait_map(mbd_gait *g, const double *v, double *sv, mbd_step_info *info, mbd_err *err);

/* S(v, hp, h): the map with floor disturbances, heights along the slope
 * normal.  h: the floor the next foothold meets is h higher (h < 0: lower)
 * than the one the stance foot stands on at the section (every foot not
 * enforced at the section meets it, mbd_floor_ahead), and stays at that
 * level for the rest of a k-step map.  hp: the step the section's own
 * impact came up (the previous h): the section's feet that are not enforced
 * (the hind foot, touching) are completed on a floor hp lower
 * (mbd_section_state_floor) — the section variables alone do not hold that,
 * so a disturbed walk is v_{k+1} = S(v_k, h_{k−1}, h_k).  The section
 * variables are measured as at any section (the state's angles and rates do
 * not depend on the floor's level).  S(v) = S(v, 0, 0) bit for bit.  A
 * height that makes the next
 * contact undefined shows as the outcome (the foot never reaches the
 * floor: a fall or a timeout; a foot struck below its floor's edge: a
 * stop); MBD_ENONFINITE for a height that is not finite. */
int mbd_gait_map_floor(mbd_gait *g, const double *v, double hp, double h, double *sv,
                       mbd_step_info *info, mbd_err *err);

/* Internal (libmbd/gait/multifloor.c): the end of a one-step map whose
 * run on d (at the floors of mbd_gait_map_floor) gave r — what
 * mbd_gait_map_floor does after its run, into sv and info; and the maps
 * counter (mbd_gait_counts) advanced by n. */
int mbd_gait__map_end(mbd_gait *g, mbd_data *d, const mbd_sim_result *r, double *sv, mbd_step_info *info,
                      mbd_err *err);
void mbd_gait__count_maps(mbd_gait *g, long n);

/* Step i (0-based) of a k-step map ended with r (one mbd_sim_run of one
 * step): the judgement both step maps (mbd_gait_map and the exact
 * Jacobian's) make.  1 when the step did not complete (info's outcome,
 * fail and t_fail say how); MBD_OK when it ended with an impact of the
 * section contact (with even k the struck contact alternates: no
 * relabelling) and its period and length are added to info; MBD_ENOCONV
 * (outcome STOPPED, the message naming both contacts) when it ended with
 * another contact's impact. */
int mbd_gait_step_end(const mbd_model *m, int k, int i, const mbd_sim_result *r, mbd_step_info *info,
                      mbd_err *err);

/* J = dS/dv by the method of the options; sv = S(v) if already known (else
 * NULL).  MBD_ENOCONV if a (perturbed) step does not complete. */
int mbd_gait_jacobian(mbd_gait *g, const double *v, const double *sv, double *J, mbd_err *err);

/* S(v), its step information (as mbd_gait_map) and J = dS/dv (as
 * mbd_gait_jacobian): with the exact Jacobian from its one run, whose S(v)
 * is the map's bit for bit.  MBD_ENOCONV (the message naming the outcome)
 * when the step from v does not complete. */
int mbd_gait_map_jacobian(mbd_gait *g, const double *v, double *sv, double *J, mbd_step_info *info,
                          mbd_err *err);

/* Eigenvalues (and right eigenvectors, columns, may be NULL) of the n×n
 * column-major matrix J by LAPACK dgeev (any n >= 1; above MBD_GAIT_MAX_NV
 * with a workspace of its own). */
int mbd_eig(int n, const double *J, double *re, double *im, double *vecs, mbd_err *err);

typedef struct mbd_fp_iter {
  int iter;
  double v[16];
  double residual;         /* |S(v) − v| */
  double step;             /* |Δv| */
  double damping;          /* 1 = full Newton step */
} mbd_fp_iter;

typedef int (*mbd_fp_observer)(void *ctx, const mbd_fp_iter *it);

typedef struct mbd_fp_result {
  int converged;
  int fixed;               /* a fixed point: |S(v) − v| <= fp_tol and the section
                            * difference of info <= fp_tol (the eigenvalues and
                            * `stable` are a verdict only then) */
  int iterations;          /* Newton updates made */
  double residual;         /* |S(v*) − v*| */
  double step;             /* last |Δv| */
  double J[256];           /* Jacobian at v* (nv × nv column-major) */
  double re[16], im[16];   /* its eigenvalues */
  double vecs[256];        /* eigenvectors */
  double max_abs;          /* spectral radius */
  int stable;              /* max_abs < 1; on a family (below): max_abs_transverse < 1 */
  mbd_step_info info;      /* the step from v* */
  /* A family of fixed points (a symmetry or a conserved quantity of the map:
   * the heading of a 3D rimless wheel): I − J has rank nv − family, i.e.
   * `family` eigenvalues are 1 (singular values of I − J at or below
   * MBD_GAIT_FAMILY_RTOL of the largest).  Newton then takes the
   * minimum-norm step (the nearest point of the family) and the verdict
   * looks at the other eigenvalues: max_abs_transverse is the largest |λ|
   * without the `family` real eigenvalues nearest to 1 (= max_abs when
   * family = 0). */
  int family;
  double max_abs_transverse;
} mbd_fp_result;

#define MBD_GAIT_FAMILY_RTOL 1e-9

/* The dimension of the family of fixed points through a point with step-map
 * Jacobian J (nv × nv, column-major): nv − rank(I − J), the rank counting the
 * singular values above MBD_GAIT_FAMILY_RTOL of the largest; negative on a
 * LAPACK failure.  With dv != NULL and r != NULL, dv = the minimum-norm
 * solution of (I − J) dv = r over that rank (the pseudo-inverse). */
int mbd_gait_family(int n, const double *J, const double *r, double *dv);
/* skip[i] = 1 for the `family` real eigenvalues (re, im; n) nearest to 1,
 * the family's, else 0. */
void mbd_gait_family_eigs(int n, const double *re, const double *im, int family, unsigned char *skip);

#define MBD_GAIT_MAX_NV 16

/* Newton–Raphson (eq 10) from v (in: guess, out: fixed point), Jacobian
 * re-estimated every iteration, step halved (up to 12 times) when the trial
 * step falls or the residual grows.  Converged when |Δv| < tol, or when |Δv|
 * stalls below 1000 tol (the noise floor of S; res->step says what was
 * reached).  Returns MBD_OK (see res->converged, res->fixed) or
 * an error: MBD_ENOCONV when it cannot continue (the message names the
 * iteration, the point, and the outcome and time of the full and the
 * smallest trial step), MBD_EMODEL when it converges in v but the section
 * check fails (a variable the section does not hold changes over the step:
 * the message names it and both values; res is filled). */
int mbd_gait_fixedpoint(mbd_gait *g, double *v, mbd_fp_result *res, mbd_fp_observer obs,
                        void *ctx, mbd_err *err);

/* Jacobian, eigenvalues and verdict at v (no iteration); res->fixed says
 * whether v is a fixed point. */
int mbd_gait_stability(mbd_gait *g, const double *v, mbd_fp_result *res, mbd_err *err);

/* ---- continuation along a parameter (libmbd/gait/sweep.c) ---- */

typedef enum { MBD_BIF_NONE = 0, MBD_BIF_FOLD, MBD_BIF_FLIP, MBD_BIF_NS } mbd_bif_kind;
const char *mbd_bif_name(mbd_bif_kind k);   /* "fold", "flip", "neimark-sacker" */

typedef struct mbd_sweep_point {
  double param;
  int ok;                  /* a fixed point was found */
  double v[MBD_GAIT_MAX_NV];
  double re[MBD_GAIT_MAX_NV], im[MBD_GAIT_MAX_NV];
  double max_abs;
  int stable;
  int iterations;
  double period, length;
  int branch;              /* 1: period-one branch, 2: period-two (map_steps = 2) */
  double ds;               /* arclength: the step that reached this point (else 0) */
  int family;              /* as mbd_fp_result: eigenvalues 1 of a family of fixed
                            * points, left out of the bifurcation tests */
} mbd_sweep_point;

typedef struct mbd_bifurcation {
  mbd_bif_kind kind;
  double param;            /* located value */
  double v[MBD_GAIT_MAX_NV];
  int index;               /* between sweep points index-1 and index */
} mbd_bifurcation;

/* Called after every point (for progress); non-zero stops the sweep. */
typedef int (*mbd_sweep_observer)(void *ctx, int i, int n, const mbd_sweep_point *pt);

/* Follow the fixed point from v (a guess at the first value) along
 * parameter `ip` (index into d->p) at n equally spaced values from a to b.
 * The points are solved in blocks (mbd_sweep_opts.block, default
 * MBD_SWEEP_PAIR = 2 consecutive points), all from the extrapolation of
 * the last solutions before the block (the polynomial through up to five
 * of them, of the order 1 .. 4 that would have predicted the last one best),
 * so that the points of a block can be solved at the same time (OpenMP
 * threads, MPI ranks); the numbers depend on the block size only, never on
 * the thread or rank count.  A point where Newton fails from it, or whose
 * first Newton step from a polynomial of order 2 or more is longer than
 * that guess's distance from the last solution, is retried from the secant,
 * then from the last good solution, and else marked !ok.  Between two consecutive points where an eigenvalue crosses the unit
 * circle, the crossing is located on the parameter (to 1e-10 relative) by
 * the Illinois variant of regula falsi on the test function, after the
 * branch has been followed between the two points with step control, and
 * classified.  pts[n]; bifs up to max_bifs.  The parameter is
 * restored afterwards.  mbd_gait_sweep is mbd_gait_sweep_run with one thread
 * and the default block. */
#define MBD_SWEEP_PAIR 2
int mbd_gait_sweep(mbd_gait *g, int ip, double a, double b, int n, const double *v,
                   mbd_sweep_point *pts, mbd_bifurcation *bifs, int max_bifs, int *n_bifs,
                   mbd_sweep_observer obs, void *ctx, mbd_err *err);

/* Called after every block with the block's points (pts[i0 .. i0+cnt-1]);
 * a distributed sweep makes every point known on every process here (each
 * was solved by its owner).  0: go on, 1: stop after this block (e.g. an
 * agreed cancel), negative: an error. */
typedef int (*mbd_sweep_share)(void *ctx, mbd_sweep_point *pts, int i0, int cnt);

typedef struct mbd_sweep_opts {
  int threads;             /* 0: OpenMP's default; at most `block` are used */
  int start;               /* pts[0 .. start-1] are given (a resumed sweep): continue
                            * after them, bifurcations between them located again */
  volatile sig_atomic_t *cancel;   /* non-zero (e.g. from a signal handler): stop
                                    * after the block in progress */
  int block;               /* points per block (0: MBD_SWEEP_PAIR; at most 64) */
  int rank, nranks;        /* distributed: this process solves the points j of a
                            * block with j % nranks == rank (0, 0: all of them) */
  mbd_sweep_share share;   /* required when nranks > 1 */
  void *share_ctx;
} mbd_sweep_opts;

/* *n_done: the points computed or given (pts[0 .. n_done-1] are valid;
 * n_done < n after a cancel or an observer's stop). */
int mbd_gait_sweep_run(mbd_gait *g, const mbd_sweep_opts *so, int ip, double a, double b, int n,
                       const double *v, mbd_sweep_point *pts, mbd_bifurcation *bifs, int max_bifs,
                       int *n_bifs, mbd_sweep_observer obs, void *ctx, int *n_done, mbd_err *err);

/* Pseudo-arclength continuation: unknowns x = (v, p) on the curve
 * G(v, p) = S(v; p) − v = 0, each point from the predictor x + ds t and
 * Newton on [G; tᵀ(x − x_pred)] (Jacobian [J − I, G_p; tᵀ], G_p = ∂S/∂p by
 * central differences).  The tangent t is the null vector of [J − I, G_p],
 * oriented like the previous one (the first along `dir` in p).  ds adapts to
 * the Newton iteration count (×1.5 after ≤ 3, ×0.5 after ≥ 6; halved on
 * failure, down to ds_min).  Passes
 * folds.  Stops when p leaves [pmin, pmax] or max_points are made.
 * Bifurcations (test functions as mbd_gait_sweep) are located by bisection
 * along the arclength step. */
typedef struct mbd_arc_opts {
  double ds;               /* first step in the (v, p) norm (default 1e-3); 0: the
                            * step that advances p by (pmax − pmin)/(max_points − 1) */
  double ds_min, ds_max;   /* defaults ds/1000, 10 ds */
  double pmin, pmax;
  int dir;                 /* +1 / −1: initial direction in p */
  int max_points;
  int max_newton;          /* corrector iterations (default 8) */
  double tol;              /* |Δx| (default 1e-10) */
  /* optional: a corrected point (x = (v, p)) is rejected (the step halved)
   * when accept returns 0 — e.g. to stay off another branch */
  int (*accept)(void *ctx, const double *x);
  void *accept_ctx;
} mbd_arc_opts;

void mbd_arc_opts_default(mbd_arc_opts *o);

/* Starts with a Newton search at p = d->p[ip] (pmin if dir > 0 and the
 * current value is outside [pmin, pmax], else pmax) from v. pts[max_points]. */
int mbd_gait_arclength(mbd_gait *g, int ip, const mbd_arc_opts *o, const double *v, mbd_sweep_point *pts,
                       int *n_pts, mbd_bifurcation *bifs, int max_bifs, int *n_bifs,
                       mbd_sweep_observer obs, void *ctx, mbd_err *err);

/* Branch switching at a flip (as in AUTO): from the flip point, the
 * two-step map (a gait with map_steps = 2, the same options and parameters)
 * is solved together with the parameter at a fixed amplitude ε along e (the
 * eigenvector of λ = −1), eᵀ(v − v*) = ±ε, from (v* ± ε e, p_flip); ε is
 * rescaled by the normal form p − p_flip ∝ ε² so that this first point lies
 * about 1% of the way towards p_end; the branch is followed by pseudo-arclength continuation (mbd_gait_arclength on the
 * two-step map; ds from the range / n) until the parameter passes p_end or n
 * points are made (a subcritical flip: tried on the other side, towards
 * p_other, when p_end fails).  The
 * points have branch = 2, v one point of the period-2 orbit and the
 * eigenvalues those of the two-step map.  *n_pts = 0 when no period-two
 * solution distinct from the period-one gait is found. */
int mbd_gait_period2_branch(mbd_gait *g, int ip, const mbd_bifurcation *flip, double p_end, double p_other,
                            int n, mbd_sweep_point *pts, int *n_pts, mbd_bifurcation *bifs, int max_bifs,
                            int *n_bifs, mbd_err *err);

#endif
