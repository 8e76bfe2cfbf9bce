/* libmbd/gait/exact.h — the exact step-to-step Jacobian J = ∂S/∂v by internal
 * differentiation of the step map: one run of the map with the hybrid
 * driver's tangent state on (mbd_sim_set_tangents: tangents through the
 * integrator stages, the projections, the event time, the impact), then the
 * relabelling.  The method is described at the top of exact.c.
 *
 * mbd_gait_jacobian_exact() is the one-call form over an mbd_gait; the
 * mbd_gait_exact object keeps its buffers between calls (Newton loops,
 * benchmarks) and has a debug switch for the tests. */
#ifndef MBD_GAIT_EXACT_H
#define MBD_GAIT_EXACT_H

#include "libmbd/gait/gait.h"

/* S(v) into sv and J = ∂S/∂v (nv × nv, column-major) with the options and
 * parameters of g.  MBD_ENOCONV when the step from v does not complete (as
 * mbd_gait_jacobian), MBD_EINVAL for events the exact Jacobian does not
 * differentiate (a lift-off during the step). */
int mbd_gait_jacobian_exact(mbd_gait *g, const double *v, double *sv, double *J, mbd_err *err);

typedef struct mbd_gait_exact mbd_gait_exact;

mbd_gait_exact *mbd_gait_exact_alloc(const mbd_model *m, const mbd_gait_opts *o, mbd_err *err);
void mbd_gait_exact_free(mbd_gait_exact *x);
/* The run state whose parameters (->p) the map uses. */
mbd_data *mbd_gait_exact_data(mbd_gait_exact *x);

/* S(v), J = ∂S/∂v and (if info is not NULL) the step information. */
int mbd_gait_exact_jacobian(mbd_gait_exact *x, const double *v, double *sv, double *J,
                            mbd_step_info *info, mbd_err *err);

/* With floor disturbances (mbd_gait_map_floor): S(v, hp, h), J = ∂S/∂v and
 * the derivatives along h and hp and of the step's period and length, exact
 * from the same run (two more tangent directions). */
typedef struct mbd_gait_sens {
  double B[MBD_GAIT_MAX_NV];             /* ∂S/∂h (nv) */
  double Bp[MBD_GAIT_MAX_NV];            /* ∂S/∂hp */
  double period, length;                 /* of the step(s), as mbd_step_info */
  double dperiod[MBD_GAIT_MAX_NV + 2];   /* ∂T/∂v_j (j < nv), ∂T/∂h (nv), ∂T/∂hp (nv + 1) */
  double dlength[MBD_GAIT_MAX_NV + 2];   /* ∂L/∂v_j, ∂L/∂h, ∂L/∂hp */
} mbd_gait_sens;

/* sn NULL: as mbd_gait_exact_jacobian at floors hp, h. */
int mbd_gait_exact_floor(mbd_gait_exact *x, const double *v, double hp, double h, double *sv,
                         double *J, mbd_gait_sens *sn, mbd_step_info *info, mbd_err *err);

/* Debug switches (tests only). */
#define MBD_EXACT_NO_SALTATION 1u   /* drop the ẏ δt* term at every event */
void mbd_gait_exact_set_debug(mbd_gait_exact *x, unsigned flags);

/* What the last mbd_gait_exact_jacobian did. */
typedef struct mbd_gait_exact_stats {
  int steps;               /* integrator steps differentiated */
  int events;              /* impacts differentiated */
  long fev;                /* forward-dynamics evaluations of the map's run */
  long tangents;           /* forward-dynamics tangents (directions × evaluations) */
  double dt_event[8];      /* d t_event / d v_j at the first event (diagnostics) */
} mbd_gait_exact_stats;
void mbd_gait_exact_get_stats(const mbd_gait_exact *x, mbd_gait_exact_stats *st);

#endif
