/* libmbd/gait/mfpt.h — stochastic terrain: the mean first-passage time
 * (Byl & Tedrake, IJRR 28(8), 2009), the expected number of steps before a
 * fall when the floor under every new foothold is h_k ~ N(0, σ²), i.i.d.
 *
 * The walk is v_{k+1} = S(v_k, h_{k−1}, h_k) (mbd_gait_map_floor, robust.h),
 * from v_0 = v* with h_{−1} = 0.  T, the first-passage time, is the number
 * of the step that does not complete (a fall, a stop, a timeout, a state the
 * map is not defined at): T − 1 steps were walked.  MFPT = E[T].
 *
 * Two independent estimates:
 *
 * Monte Carlo (mbd_mfpt_mc): `walkers` walks from v*, at most max_steps
 * maps each.  The height of walker w at step k is σ·z with z a standard
 * normal drawn from a counter-based hash of (seed, w, k) (splitmix64 and
 * Box–Muller): no generator state, so any split of the walkers over threads
 * (or ranks) gives the same walks, and the result is the same bytes.  A
 * walker still walking at max_steps is censored: its T is only known to be
 * > max_steps.  Then `mean` is the geometric (constant-hazard) estimate
 * Σ min(T_i, max_steps) / fallen with standard error mean/√fallen, and
 * `lower` the plain mean with the censored walkers counted at max_steps (a
 * lower bound); without censored walkers mean = lower = the plain mean with
 * standard error s/√n.
 *
 * Markov chain (mbd_mfpt_chain): the states are (vertex of a mesh of the
 * section, height slice of the previous step).  The mesh is a rectilinear
 * grid of n_1 × ... × n_nv vertices in coordinates z = Uᵀ(v − c): c the
 * centre, U an orthonormal basis (the principal axes of the states the
 * walkers visit, or the identity), the vertices along axis i at z_i[0..n_i−1]
 * (see mbd_mfpt_mesh_from_mc).  The heights are K equal-probability
 * slices of N(0, σ²), each represented by its conditional mean.  From
 * state (vertex x, slice a) every slice b (probability 1/K) gives
 * v' = S(x, h_a, h_b): a fall (absorbed), a point outside the box (absorbed
 * too, counted apart as "left the mesh"), or a point inside, spread over the
 * 2^nv vertices of its mesh cell with multilinear weights (interpolation, not
 * the nearest cell: a thin basin is not rounded away) at slice b.  Q, the
 * transition matrix among the states (sparse, row sums 1 − absorption), has
 * leading eigenvalue λ₁ (power iteration on πQ = λ₁π, π the quasi-stationary
 * distribution): once the start is forgotten a step falls with probability
 * 1 − λ₁, MFPT_∞ = 1/(1 − λ₁).  The expected steps from v*, t = 1 + Q t
 * (fixed-point iteration, extrapolated with λ₁), evaluated at v* through
 * exact_steps exact steps from it, is what the Monte Carlo estimates.
 *
 * The fall boundary (boundary = MBD_MFPT_BOUNDARY_MAP): the expected steps
 * jump where the next step starts to fall, and the basin of a thin-basined
 * walker is only a few cells wide, so spreading a landing point over corners
 * on both sides of the jump raises its hazard (doc/tutorial.md).  Then the
 * chain's states are the landings (state, slice b) and from landing point y
 * the next slice c (probability 1/K) goes on as follows: where the corners of
 * y's cell (those of non-zero weight) agree on whether their step at c falls,
 * as above; where they disagree, one more map S(y, h_b, h_c) decides whether
 * y itself falls, and if it does not, its weight goes to the corners that do
 * not fall, renormalised.  The extra maps are made only in the cells the
 * boundary crosses.  The expected steps U at the landings solve
 * U(y, b) = 1 + 1/K Σ_c φ_c Σ_x w_x U(x ⊕ c) with φ_c = 1 (agree), 1/W_c (y
 * survives; W_c the weight of the corners that do not fall) or 0 (y falls);
 * λ₁ is that operator's leading eigenvalue.
 *
 * A state's K maps (and a landing's boundary maps, and each level of the
 * exact steps from v*) are one multi-floor map (libmbd/gait/multifloor.h):
 * one stance phase shared until each level's swing foot meets its floor,
 * every result the separate mbd_gait_map_floor's bit for bit. */
#ifndef MBD_GAIT_MFPT_H
#define MBD_GAIT_MFPT_H

#include <signal.h>
#include <stdint.h>

#include "libmbd/gait/gait.h"

/* the standard normal of (seed, walker, step): a pure function */
double mbd_mfpt_normal(uint64_t seed, uint64_t walker, uint64_t step);

/* Called with the work done so far (walkers or states) out of total; calls
 * are serialised.  A non-zero return stops as cancel does: no new walker or
 * state is started, the call returns MBD_OK with `complete` = 0 and the
 * estimates not computed. */
typedef int (*mbd_mfpt_progress)(void *ctx, long done, long total);

/* Distribution over processes (MPI ranks: mbd-run/mpi.c).  The work is cut
 * into units (Monte Carlo: blocks of MBD_MFPT_MC_BLOCK walkers; the chain:
 * its states) and unit u is computed by part u % parts only.  Then every
 * part calls share with the same arguments: items[k] (n of them, item_size
 * bytes each) belong to unit k / group; on return every part holds every
 * item as its owner computed it (the same binary on every part: bytes).
 * A large array is shared in several calls, each on a slice that starts at
 * a whole round of group · parts items (so k / group % parts stays the owner).
 * Non-zero: failed (the call fails with MBD_EIO).  The sums are then made
 * in unit order on every part, so the result is the same bytes for any
 * number of parts.  Cancel and progress look at this part's units only. */
typedef int (*mbd_mfpt_share)(void *ctx, void *items, size_t item_size, long n, long group);
typedef struct mbd_mfpt_dist {
  int part, parts;         /* parts <= 1: everything here, share not called */
  mbd_mfpt_share share;
  void *ctx;
} mbd_mfpt_dist;

#define MBD_MFPT_MC_BLOCK 64   /* walkers a unit of the Monte Carlo */

typedef struct mbd_mfpt_mc_spec {
  double sigma;            /* >= 0 (0: the level floor) */
  long walkers;            /* >= 1 */
  int max_steps;           /* >= 1 */
  uint64_t seed;
  int threads;             /* 0: the OpenMP default */
  int keep;                /* keep the visited states (for a mesh: r->states) */
  const mbd_mfpt_dist *dist;   /* NULL: not distributed */
} mbd_mfpt_mc_spec;

typedef struct mbd_mfpt_mc_result {
  long walkers, fallen, censored;
  double mean;             /* the estimate of E[T] (see above) */
  double stderr_;          /* its standard error */
  double lower;            /* plain mean, censored counted at max_steps */
  double sd;               /* sample standard deviation of min(T, max_steps) */
  long maps;               /* step maps evaluated */
  int t_min, t_max;        /* shortest and longest walk (min(T, max_steps)) */
  /* the section states visited after completed steps: their mean and
   * covariance (nv × nv, column-major), for a mesh along their principal
   * axes; n_states of them */
  double vmean[MBD_GAIT_MAX_NV];
  double vcov[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV];
  double vmin[MBD_GAIT_MAX_NV], vmax[MBD_GAIT_MAX_NV];
  long n_states;
  /* with keep: the n_states visited states (nv each), walker by walker;
   * mbd_mfpt_mc_result_free frees them */
  double *states;
  int complete;            /* 0: stopped by progress/cancel */
} mbd_mfpt_mc_result;

void mbd_mfpt_mc_result_free(mbd_mfpt_mc_result *r);

/* Monte Carlo from vstar (nv values) with the map options o (NULL:
 * defaults) and parameters p (m->np values; NULL: the model's).  T per walker
 * into t (walkers values) when not NULL.  MBD_EINVAL for a negative or
 * non-finite sigma, walkers < 1, max_steps < 1; a numerical error of a map
 * other than those that mean "no step" (MBD_ENOCONV, MBD_EDOMAIN,
 * MBD_ESINGULAR: a fall) is returned with the walker and step named. */
int mbd_mfpt_mc(const mbd_model *m, const mbd_gait_opts *o, const double *p, const double *vstar,
                const mbd_mfpt_mc_spec *s, mbd_mfpt_mc_result *r, int *t, mbd_mfpt_progress progress,
                void *ctx, volatile sig_atomic_t *cancel, mbd_err *err);

/* The K equal-probability slices of N(0, σ²): their conditional means. */
void mbd_mfpt_heights(double sigma, int K, double *h);

#define MBD_MFPT_MAX_NV 6     /* a chain's mesh dimension (2^nv vertices a cell) */
#define MBD_MFPT_MAX_N 256    /* vertices an axis */

typedef struct mbd_mfpt_mesh {
  int nv;
  int n[MBD_MFPT_MAX_NV];         /* vertices per axis, 2 ... MBD_MFPT_MAX_N */
  double c[MBD_MFPT_MAX_NV];      /* centre */
  double U[MBD_MFPT_MAX_NV * MBD_MFPT_MAX_NV];   /* axes: column i is axis i (orthonormal) */
  double z[MBD_MFPT_MAX_NV][MBD_MFPT_MAX_N];     /* the vertices' coordinates along axis i,
                                                  * increasing; the box is [z_0, z_{n−1}] */
  int simplex;                    /* a point's weights: 0 multilinear over its cell's 2^nv
                                   * corners, 1 barycentric in its Kuhn simplex (nv + 1) */
  int clamp;                      /* a point outside the box: 0 absorbed ("left the mesh"),
                                   * 1 moved onto the box */
} mbd_mfpt_mesh;

/* A mesh around the section states a Monte Carlo run visited (r, with the
 * states it kept: mbd_mfpt_mc_spec.keep), n vertices an axis.  Centre their
 * mean; axes their principal axes (pca != 0: the covariance's eigenvectors,
 * largest first, each with its largest component positive) or the section
 * variables (pca = 0).  span > 0: the vertices evenly spaced over ±span
 * standard deviations along each axis.  span = 0: over the 1 % … 99 %
 * quantiles of the states' coordinates along the axis, widened by 5 % each
 * way (not their range: at 3 mm one state of the compass walker's 601 lies
 * at φ1 = 5.96 rad, the rest near 0.2, and a box to it coarsened every
 * cell; the states beyond are for mesh->clamp), the inner vertices mostly by
 * the quantiles of the states in the box (vertex j at 0.1 × the even point
 * + 0.9 × the quantile j/(n−1), a fixed function of j/(n−1): meshes whose
 * n − 1 doubles are nested): the tails (states a step or two before a fall)
 * are covered, the core, where the walkers spend their time, is fine (on
 * the compass walker 0.9 came closer to Monte Carlo than 0.5,
 * 0.75 or 1, and the section variables' axes closer than the principal
 * ones, whose covariance the tails dominate: doc/tutorial.md).  At least
 * 1e-6 (1 + |c|) wide.  Fewer than two states (every walk fell at its
 * first or second step): as span = 1, a box of that least width. */
int mbd_mfpt_mesh_from_mc(const mbd_mfpt_mc_result *r, int nv, int pca, double span, int n,
                          mbd_mfpt_mesh *mesh, mbd_err *err);

typedef struct mbd_mfpt_chain_spec {
  double sigma;            /* > 0 */
  int heights;             /* K >= 1 */
  int threads;
  int exact_steps;         /* E: the first E steps from v* exact at the K slices
                            * (K^E maps; 0 as 1): the states they reach lie on
                            * curves and surfaces of the section that a mesh
                            * would blur */
  int max_iter;            /* power / fixed-point iterations (default 200000) */
  double tol;              /* relative (default 1e-12) */
  const mbd_mfpt_dist *dist;   /* NULL: not distributed (the iterations run on every part) */
  int boundary;            /* MBD_MFPT_BOUNDARY_SPREAD (0) or _MAP: see above */
} mbd_mfpt_chain_spec;

#define MBD_MFPT_BOUNDARY_SPREAD 0   /* landing points spread over their cell's corners */
#define MBD_MFPT_BOUNDARY_MAP 1      /* ... except across the fall boundary: one more map */

typedef struct mbd_mfpt_chain_result {
  long states;             /* vertices · K */
  long nnz;                /* entries of Q */
  long maps;               /* step maps evaluated (states · K + K from v*, + boundary maps) */
  long boundary_maps;      /* of them: the boundary's (landing, slice) pairs */
  double lambda1;          /* leading eigenvalue of Q */
  double mfpt_inf;         /* 1/(1 − λ₁) */
  double mfpt_vstar;       /* expected T from v* (h_{−1} = 0) */
  double fall_rate;        /* per step in the quasi-stationary distribution: falls */
  double leave_rate;       /*  ... and exits from the mesh (fall_rate + leave_rate = 1 − λ₁) */
  double fell_frac;        /* of the state-height pairs: the map fell */
  double left_frac;        /*   ... left the mesh */
  int iter_power, iter_t;  /* iterations made */
  int converged;           /* both iterations reached tol */
  int complete;            /* 0: stopped by progress/cancel */
} mbd_mfpt_chain_result;

/* The chain on mesh (its nv must be the section's), as above. */
int mbd_mfpt_chain(const mbd_model *m, const mbd_gait_opts *o, const double *p, const double *vstar,
                   const mbd_mfpt_mesh *mesh, const mbd_mfpt_chain_spec *s, mbd_mfpt_chain_result *r,
                   mbd_mfpt_progress progress, void *ctx, volatile sig_atomic_t *cancel, mbd_err *err);

#endif
