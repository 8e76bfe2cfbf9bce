/* libmbd/gait/multifloor.h — the step maps to K floor levels from one
 * state at about the cost of one: S(v, hp, h_b) for b < K.
 *
 * Until the swing foot meets its floor the K runs are the same run (the
 * floor level enters only the feet's gaps), so one run, the leader, is
 * carried with the feet that are not enforced over a floor far below
 * (LEADER_FLOOR: they never strike) and stopped once every level is
 * decided.  Its state before every step is kept (mbd_sim_copy); after a step
 * in which level b's swing foot may have met its floor (a gap at most 1e-8
 * at the step's end, a dip of its cubic Hermite below that, or a gap that
 * falls and then rises to a least gap, in the event location's own search, at
 * most that: a superset of the steps in which the run's own event
 * location finds a crossing), the run at level b is forked from the state
 * before the step (mbd_sim_fork: the step start's gaps computed again at
 * h_b by the tape that computed them) and continued by mbd_sim_run itself:
 * that step, the event location, the impact and what follows are the
 * simulation's own code.  A fork that finds no event in its step is
 * dropped (level b stays undecided); the others run to the end of the
 * step.  When the leader meets an event of its own (a fall, a lift-off, a
 * non-foot impact, the same at every level), or ends (a timeout, an error),
 * every undecided level is forked from the last kept state and run to its
 * end.  So every result is what mbd_gait_map_floor gives, bit for bit
 * (tests/test_multifloor).  The maps that cannot be shared this way are made
 * by mbd_gait_map_floor itself, counted in `separate`: a single level (its
 * own map costs less than a leader and a fork), a map of more than one
 * step (map_steps), a height that is not finite, a leader that fails before
 * its first step, a fork the reduced equations do not decide. */
#ifndef MBD_GAIT_MULTIFLOOR_H
#define MBD_GAIT_MULTIFLOOR_H

#include "libmbd/gait/gait.h"

typedef struct mbd_gait_floors mbd_gait_floors;

typedef struct mbd_floors_stats {
  long calls;              /* mbd_gait_map_floors */
  long maps;               /* step maps delivered */
  long forks;              /* runs forked from the leader */
  long dropped;            /* of them: no event in their step */
  long separate;           /* maps made by mbd_gait_map_floor (see above) */
  long leader_steps;       /* ordinary steps of the leaders */
} mbd_floors_stats;

/* Buffers for g (its model, options and parameters: g's data, read at each
 * call).  NULL with err on failure. */
mbd_gait_floors *mbd_gait_floors_alloc(mbd_gait *g, mbd_err *err);
void mbd_gait_floors_free(mbd_gait_floors *f);
void mbd_gait_floors_stats(const mbd_gait_floors *f, mbd_floors_stats *st);

/* For b < K: rc[b], sv + b·nv, info[b] and (errs not NULL) errs[b] are
 * exactly mbd_gait_map_floor(g, v, hp, h[b], ...)'s return code, S, info
 * and error.  Returns MBD_OK, or MBD_ENOMEM/MBD_EINVAL for the call itself
 * (the results are then not all made). */
int mbd_gait_map_floors(mbd_gait_floors *f, const double *v, double hp, int K, const double *h, double *sv,
                        mbd_step_info *info, int *rc, mbd_err *errs, mbd_err *err);

#endif
