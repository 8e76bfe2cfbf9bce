/* libmbd/hybrid/hybrid.h — the hybrid simulation: integrate the constrained
 * dynamics in a mode (a set of enforced contacts), find events on the
 * integrator's interpolant, and switch modes.
 *
 * Events, earliest first (ties: impact before lift-off before fail before slip; among
 * impacts the lowest contact index names the event, and every other inactive
 * contact with |gap| <= 1e-10 that is closing, and whose guard holds, joins
 * the same impact):
 *   impact   the normal gap of an inactive contact crosses zero downward and
 *            the contact's guard (if any) holds at the crossing; the crossing
 *            is found on the interpolant — also when the gap dips below zero
 *            and back inside one step (the minimum of the gap's cubic Hermite
 *            is checked, not only the end points, and when the gap falls and
 *            then rises within a step its minimum on the interpolant is
 *            searched) — and refined to 1e-14 s.  At phase 0 the observer
 *            sees the state and forces at the event.
 *            Eq (6) is solved first with the struck contact(s) and the
 *            engaged latches (liftoff="hold") alone; a contact enforced
 *            before (at zero gap) whose normal velocity would then close
 *            joins the set, a member whose normal impulse would pull (not a
 *            latch) leaves it, and the system is solved again.  If the
 *            contacts needed are redundant, or a left-out one cannot
 *            separate, the walker has stopped.  A latch opens when its
 *            `release` contact leaves the ground at the impact.
 *   lift-off the normal force of an enforced contact (not a latch) turns tensile: the
 *            contact is released, or, with liftoff="fail", the run ends with
 *            outcome "lost contact".
 *   fail     a model fail condition becomes true: the run ends, named.
 *   slip     (a contact with a friction coefficient mu) the friction need
 *            |F_t|/F_n of an enforced contact crosses mu during a mode, or
 *            |P_t|/P_n exceeds it at an impact: the run ends with outcome
 *            "slip" naming the contact and the time (see mbd_sim_friction).
 *   slide    (a contact with slide="coulomb") its need crosses mu in stance,
 *            or is over mu at a mode start: it slides — its tangential row
 *            is dropped and the friction force −μ F_n s acts along it, s the
 *            sign of the slip velocity v_t = D_t q̇ (s = −sign F_t at the
 *            start: the force continues) — until
 *   stick    v_t reaches zero (located like the others): it sticks there,
 *            the foothold anchor re-set where it is, unless the need of
 *            sticking exceeds mu (it slides on the other way); at an impact
 *            every sliding contact sticks first and the sticking impact law
 *            is tried; a slide="coulomb" contact whose impulses need more
 *            than mu slides through the impact (P_t = −μ s P_n) and on after
 *            it (a slide event at the impact).  The exact Jacobian's
 *            tangents are not carried through sliding (MBD_EINVAL).
 * After every step q and qd are projected back onto the enforced constraints
 * (the paper's wse_dep), so feet neither sink nor fly away.
 *
 * Tangents (optional, mbd_sim_set_tangents): forward sensitivities of the
 * state ride along in the same run, computed in the same places as the state
 * — the integrator's stages, the projections, the event time with the
 * saltation term, the impact with its landing projection and eq (6), the
 * projection onto the new mode — so that the exact step-to-step Jacobian
 * (libmbd/gait/exact.c) has one code path with the simulation, and a new
 * constraint kind is written once. */
#ifndef MBD_HYBRID_HYBRID_H
#define MBD_HYBRID_HYBRID_H

#include "libmbd/engine/engine.h"
#include "libmbd/integ/integ.h"

typedef enum {
  MBD_OUT_RUNNING = 0,     /* not finished (internal) */
  MBD_OUT_COMPLETED,       /* the requested number of steps (without a
                              step limit: the time t_end) */
  MBD_OUT_FAIL,            /* a fail condition of the model (see fail) */
  MBD_OUT_LOST_CONTACT,    /* a liftoff="fail" contact turned tensile */
  MBD_OUT_STOPPED,         /* an impact left no motion / hind foot stays */
  MBD_OUT_TIMEOUT,         /* no impact within the time limit */
  MBD_OUT_ERROR,           /* numerical failure (see the error) */
  MBD_OUT_TIME_LIMIT,      /* t_end came before the requested steps */
  MBD_OUT_SLIP             /* a contact needed more friction than its mu (see fail) */
} mbd_outcome;

const char *mbd_outcome_name(mbd_outcome o);   /* "completed", "lost-contact", ... */

typedef enum {
  MBD_EV_IMPACT = 0, MBD_EV_LIFTOFF, MBD_EV_FAIL, MBD_EV_SLIP,
  MBD_EV_SLIDE,            /* a slide="coulomb" contact starts sliding (dir) */
  MBD_EV_STICK             /* a sliding contact's slip velocity reaches zero (or it
                              is at an impact): it sticks (dir 0) or slides on the
                              other way (dir) */
} mbd_event_kind;

typedef struct mbd_event {
  mbd_event_kind kind;
  int phase;               /* observer calls: 0 before the event, 1 after */
  double t;
  int contact;             /* struck / released contact, or fail index */
  int is_step;             /* impact of a foot (circle contact) */
  double impulse;          /* normal impulse of the struck contact */
  double step_length;      /* anchor of the struck foot minus the anchor of
                              the foot it replaces (0 if none) */
  double period;           /* time since the previous foot impact (or start) */
  double energy_loss;      /* E before − E after the impact */
  double drift;            /* max |E − E_mode_start| during the mode that ended */
  int dir;                 /* SLIDE, STICK at phase 1: the contact's slide direction
                              after the event (the sign of its slip velocity;
                              0: it sticks) */
} mbd_event;

typedef struct mbd_sim_opts {
  mbd_integ_kind method;   /* MBD_INTEG_RK4 (default) or MBD_INTEG_DOPRI5 */
  double dt;               /* RK4 step (default 1e-3) / initial step for dopri */
  double rtol, atol;       /* dopri tolerances (default 1e-10) */
  double step_time_max;    /* no impact within this time: timeout (default 10 s) */
  int energy;              /* track the energy drift per mode (costs an evaluation per step) */
  int friction;            /* track the friction need of every contact (mbd_sim_friction;
                              always on when a contact has mu) */
  /* polled after every accepted step (may be NULL): non-zero ends the run
   * with MBD_ECANCEL (mbd_analysis_set_cancel) */
  int (*cancel)(void *ctx);
  void *cancel_ctx;
} mbd_sim_opts;

void mbd_sim_opts_default(mbd_sim_opts *o);

/* Called at the start, after every accepted step (ev NULL) and before and
 * after every event; a non-zero return stops the run (outcome COMPLETED). */
typedef int (*mbd_sim_observer)(void *ctx, const mbd_model *m, const mbd_data *d,
                                const mbd_event *ev);

typedef struct mbd_sim mbd_sim;

mbd_sim *mbd_sim_alloc(const mbd_model *m, const mbd_sim_opts *o, mbd_err *err);
void mbd_sim_free(mbd_sim *s);
void mbd_sim_set_observer(mbd_sim *s, mbd_sim_observer f, void *ctx);

typedef struct mbd_sim_result {
  mbd_outcome outcome;
  int fail;                /* fail index for MBD_OUT_FAIL, contact for LOST_CONTACT
                              and SLIP */
  int slip_impact;         /* SLIP: 1 at an impact (|P_t|/P_n > mu), 0 during a mode */
  int steps;               /* foot impacts during this run */
  mbd_event last;          /* the last foot impact (valid if steps > 0) */
  double drift_max;        /* max energy drift over the modes (if opts.energy) */
  double t;                /* time at the end */
} mbd_sim_result;

/* Simulate from the state in d until `steps` foot impacts have happened
 * (steps <= 0: no limit), a terminal outcome, or time t_end.  Reaching
 * t_end is MBD_OUT_TIME_LIMIT when steps > 0 were asked for (the run was cut
 * short), MBD_OUT_COMPLETED when there is no step limit.  An observer that
 * stops the run ends it as MBD_OUT_COMPLETED.  d holds the
 * state at the end (just after the last impact when steps are reached).
 * Returns MBD_OK (look at res->outcome) or a negative error code with err
 * filled (res->outcome = MBD_OUT_ERROR). */
int mbd_sim_run(mbd_sim *s, mbd_data *d, int steps, double t_end, mbd_sim_result *res,
                mbd_err *err);

/* A floor sequence (disturbances): after the i-th foot impact (i = 1, 2, ...)
 * of the following runs the feet that are not enforced meet a floor h[i-1]
 * higher than the one the struck foot stands on (negative: lower); past the
 * n heights (and by default) the floor stays level at the struck foot's.
 * The level of each foot is d->floor (mbd_floor_ahead sets the first one).
 * Copies h; resets the count.  MBD_ENONFINITE for a height that is not
 * finite. */
int mbd_sim_set_floor(mbd_sim *s, int n, const double *h, mbd_err *err);

/* Forks (libmbd/gait/multifloor.c: one stance phase shared by the step maps
 * to several floor levels).  mbd_sim_copy: the run state of src (its data
 * sd), as its observer sees it after an ordinary step (or at the start),
 * into dst and dd: the stepper, the step start's gaps, forces and fail
 * flags, the mode, the projections' remembered choices.  mbd_sim_fork: the
 * same, then the feet that are not enforced get the floor `level`
 * (mbd_floor_ahead) and the step start's gaps are computed again at it by
 * the tape that computed them; the next mbd_sim_run of dst continues the
 * run from there, stepping exactly as src would and as a run at that floor
 * from the same start would (the floor enters only the gaps; the friction
 * needs tracked so far are copied).  dst and src are of the same model and
 * options, without tangents or a floor sequence (MBD_EINVAL; also when the
 * reduced equations do not decide at the new floor: the caller runs the map
 * itself then). */
int mbd_sim_copy(mbd_sim *dst, mbd_data *dd, const mbd_sim *src, const mbd_data *sd, mbd_err *err);
int mbd_sim_fork(mbd_sim *dst, mbd_data *dd, const mbd_sim *src, const mbd_data *sd, double level, mbd_err *err);

/* The last search for an interior minimum of contact c's gap (the event
 * location's, when the gap falls at a step's start and rises at its end:
 * the points it visits depend on the gap's rate alone, not on the floor):
 * the end of that step and the least gap the search met, +INFINITY when
 * it did not search, -INFINITY when it stopped early (a crossing found, an
 * error).  For the forks' trial (libmbd/gait/multifloor.c). */
void mbd_sim_dip(const mbd_sim *s, int c, double *t1, double *gmin);

/* Friction need of a contact with a tangential force (a foot: ncomp > 1),
 * tracked when opts.friction is set or a contact has mu.  With the normal
 * force F_n (component 0 of λ) and the tangential F_t (the other components;
 * |F_t| their 2-norm in a spatial model):
 *   stance   the maximum of |F_t|/F_n while the contact is enforced, exact on
 *            the integrator's dense output: the values at the ends of every
 *            step and, where d/dt(|F_t|/F_n) changes sign from + to − inside
 *            a step, at the root of that rate on the interpolant (Illinois to
 *            1e-13 s; the rate from the exact λ̇ of the forward-dynamics
 *            tangent along [qd ; q̈]); a maximum and a minimum both inside one
 *            step are not resolved.  At F_n <= 0 with F_t != 0 (a contact at
 *            its lift-off) the need is unbounded: INFINITY.
 *   impact   |P_t|/P_n of the impulses at an impact the contact takes part in
 *            (INFINITY when P_n <= 0 and P_t != 0).
 * A sliding contact (slide="coulomb") needs its mu (its F_t is −μ s F_n);
 * while any contact slides the rates are not computed, so the stance
 * maxima are the values at the step ends (and at the events); the run's
 * maximum keeps the need over mu that started a slide.
 * which = 0: the window since the last impact (any impact, the steps and the
 * others), as an observer sees it at an impact's phase 1: the stance of the
 * window up to the impact and that impact's ratio; which = 1: the maximum
 * over the whole run so far.  mu is the coefficient of this run (INFINITY
 * without one).  MBD_EINVAL when friction is not tracked or the contact has
 * no tangential component. */
typedef struct mbd_friction_need {
  int has_stance;          /* enforced during the window */
  double stance, t_stance; /* the maximum and its time */
  int has_impact;          /* took part in an impact (the window's, or any of the run's) */
  double impact, t_impact; /* |P_t|/P_n (which = 1: the maximum) and its time */
  double mu;
} mbd_friction_need;
int mbd_sim_friction(const mbd_sim *s, int contact, int which, mbd_friction_need *out);

/* Evaluations of the constrained dynamics (mbd_forward) so far, for
 * benchmarks: the integrator's stages and the sim's own at step starts and
 * ends (the next step's first stage), events and force roots.  An RK4 run
 * of N plain steps costs 1 + 4 N. */
long mbd_sim_nfev(const mbd_sim *s);

/* The reduced equations of the contact modes that have them
 * (libmbd/compile/reduce.c: a model loaded without $MBD_REDUCE=0) are used
 * while no friction needs are carried, with tangents too (their variational
 * equations: forward mode on the reduced tapes, the full tangents restricted
 * to [q_I | q̇_I] at a mode's start and completed by δG, δĠ after every step
 * and at events); on = 0 turns them off for this simulation (the full
 * equations, as without them). */
void mbd_sim_set_reduced(mbd_sim *s, int on);

/* Tangents (forward sensitivities) carried through the runs: nt directions
 * over the tape input [δq | δqd | δp | δanchor] (m->nin entries), column j at
 * dY + j*ld (ld >= m->nin), the caller's array.  Every following mbd_sim_run
 * takes the tangents of d->in from dY at its start and leaves those of its
 * end state there: the derivative of the run as computed (step sizes held
 * fixed), in the same places that compute the state — every Runge–Kutta
 * stage with its tangent δk = [δqd ; δq̈] (mbd_forward_tangents, reusing the
 * stage's factorisation), the projections (mbd_project_tangents, with the
 * projection's own dependent set), the event time on the interpolant (δt* =
 * −δg/ġ) with the saltation term ẏ δt*, and the impact (new anchors δanchor
 * += δg_t, the landing projection, eq (6) with the contact set of the
 * impulses applied via mbd_impact_tangent, the projection onto the new mode).
 * The state computed is bit for bit the same with or without tangents.  A
 * lift-off is not differentiated: the tangents stop there for the rest of
 * that run (counted in the stats, the run itself goes on); a grazing impact
 * (ġ = 0) is MBD_ESINGULAR.  nt = 0 turns them off.  Allocates (call it
 * before the runs); MBD_ENOMEM, MBD_EINVAL. */
#define MBD_SIM_TAN_NO_SALTATION 1u   /* flag (tests): leave out ẏ δt* at the events */
int mbd_sim_set_tangents(mbd_sim *s, int nt, double *dY, size_t ld, unsigned flags,
                         mbd_err *err);

/* What the runs did with tangents since mbd_sim_set_tangents. */
typedef struct mbd_sim_tangent_stats {
  long steps;              /* integrator steps taken with tangents */
  long tangents;           /* forward-dynamics tangents (directions × evaluations) */
  int events;              /* impacts differentiated */
  double dt_event[8];      /* δt* of the first of them, per direction (first 8) */
  double dt_last[18];      /* δt* of the last of them, per direction (first 18) */
  int liftoffs;            /* lift-offs met (not differentiated: the tangents of
                              their run stopped there) */
  double t_liftoff;        /* the time of the first */
} mbd_sim_tangent_stats;
void mbd_sim_get_tangent_stats(const mbd_sim *s, mbd_sim_tangent_stats *st);

#endif
