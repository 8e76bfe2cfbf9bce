/* tests/bench/compass_hand.h — a hand-specialised compass walker with round
 * feet (Wisse & Schwab 2005, Table 1), for the benchmark only: closed-form
 * reduced equations of motion in (φ1, φ2) for the stance phase on foot 1,
 * closed-form heel-strike impact, mirroring, and the step map
 * S(v), v = (φ1, φ̇1, φ̇2) just after heel strike; the integrators are
 * libmbd's (mbd_integ) so that their cost is the same as the engine's. */
#ifndef MBD_TESTS_BENCH_COMPASS_HAND_H
#define MBD_TESTS_BENCH_COMPASS_HAND_H

#include "libmbd/mbd.h"

typedef struct ch_params {
  double g, gamma, l, r, c, w, m, I;
} ch_params;

/* Table 1 of the paper. */
void ch_params_table1(ch_params *p);

typedef struct ch_map ch_map;

/* The same simulation options as the generic engine (method, dt, rtol/atol,
 * step_time_max of mbd_sim_opts; the energy flag is ignored). */
ch_map *ch_map_alloc(const ch_params *p, const mbd_sim_opts *o, mbd_err *err);
void ch_map_free(ch_map *h);
long ch_map_nfev(const ch_map *h);

/* S(v).  MBD_OK with info->outcome COMPLETED when the step completes
 * (info->period, info->length filled); MBD_OK with another outcome when the
 * walker falls, loses contact or stops; negative on numerical errors. */
int ch_step_map(ch_map *h, const double v[3], double sv[3], mbd_step_info *info, mbd_err *err);

/* Reduced dynamics at y = (φ1, φ2, φ̇1, φ̇2), stance on foot 1:
 * acc = (φ̈1, φ̈2) and (if lam_n) the normal contact force of foot 1. */
void ch_eom(const ch_params *p, const double y[4], double acc[2], double *lam_n);

/* Newton–Raphson (eq 10) with the forward-difference Jacobian, exactly as
 * mbd_gait_fixedpoint (fd step 1e-7 max(1, |v_j|), step halving when the
 * trial falls or the residual grows, |Δv| < tol).  v: guess in, fixed point
 * out.  res->J, eigenvalues (via mbd_eig), iterations, residual, info. */
int ch_fixedpoint(ch_map *h, double v[3], double tol, int max_iter, mbd_fp_result *res,
                  mbd_err *err);

#endif
