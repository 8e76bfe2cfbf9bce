/* libmbd/engine/reduced.h — the forward dynamics of a contact mode from its
 * reduced equations (libmbd/compile/reduce.c, model.h mbd_reduced; issue
 * 16, item 2): one tape evaluation and an ni × ni Cholesky solve instead of
 * the dynamics tape, M̄'s factorisation and the Schur complement. */
#ifndef MBD_ENGINE_REDUCED_H
#define MBD_ENGINE_REDUCED_H

#include <math.h>

#include "libmbd/engine/engine.h"

/* The reduced equations of the mode of d (its active contacts), NULL when
 * the mode has none (it does not qualify, or $MBD_REDUCE was 0 when the
 * model was loaded). */
const mbd_reduced *mbd_reduced_mode(const mbd_model *m, const mbd_data *d);

/* q̈ (all nq) and λ (the mode's rows; 0 elsewhere) at the independent
 * coordinates and rates of d, from r's tape into d->red; the dependent q, q̇
 * of d are not read.  d->dyn is not evaluated (d->dyn_valid = 0).  0 on
 * success; 1 when the general path must decide (a value that is not finite,
 * M_r not positive definite): nothing else is changed then. */
int mbd_forward_reduced(const mbd_model *m, mbd_data *d, const mbd_reduced *r);

/* q̈_I alone (d->qdd at the independent coordinates), from r's stage tape
 * into d->red: what an integrator's stage needs, the same bits as
 * mbd_forward_reduced's.  0, or 1 when the general path must decide (q̈_I
 * or the state not finite, M_r not positive definite).  d->red then holds
 * no completion (mbd_reduced_complete cannot follow; mbd_reduced_positions
 * can). */
int mbd_forward_reduced_stage(const mbd_model *m, mbd_data *d, const mbd_reduced *r);

/* The parameter-only prefixes of r's run and stage tapes in d made current
 * (mbd_hoist_refresh).  Until a parameter of d is written again, the
 * _prepared evaluations below may then leave out the comparison of the
 * parameters that every other evaluation makes: the stages of an
 * integrator, where nothing writes one. */
void mbd_reduced_refresh(const mbd_model *m, mbd_data *d, const mbd_reduced *r);

/* r's run tape at the independent state of d into d->red, after
 * mbd_reduced_refresh; 1 when its check output says the general path must
 * decide (q̈_I is at o[r->qdd + qi[k]] otherwise).  d->qdd, d->lambda and
 * the dependent coordinates are not written: mbd_reduced_take moves the
 * results to where they are needed. */
static inline int mbd_reduced_run_prepared(const mbd_model *m, mbd_data *d, const mbd_reduced *r)
{
  mbd_eval_prepared(d, &d->red_hoist[3 * (r - m->red)], r->tape, d->red);
  d->dyn_valid = 0;
  return !isfinite(d->red[r->chk]);
}

/* mbd_forward_reduced and mbd_reduced_complete for d, from the run tape's
 * outputs in w->red, evaluated at the same independent state (and
 * parameters, anchors, floor) in w: q̈, λ, q_D, q̇_D and d->pos.  0; or 1
 * when the general path must decide (q̈ and λ of d unchanged then; q_D, q̇_D
 * and d->pos completed all the same). */
int mbd_reduced_take(const mbd_model *m, mbd_data *d, const mbd_data *w, const mbd_reduced *r);

/* After mbd_forward_reduced: the dependent coordinates and rates of d from
 * its outputs, q_D = G(q_I), q̇_D = T_D q̇_I — the constraints of the mode hold
 * by construction, no projection is needed — and d->pos (g and D of every
 * component, as mbd_positions) at that state. */
void mbd_reduced_complete(const mbd_model *m, mbd_data *d, const mbd_reduced *r);

/* The same completion (q_D, q̇_D and d->pos) from the independent state
 * alone, by the mode's position tape (no dynamics; d->red is overwritten). */
void mbd_reduced_positions(const mbd_model *m, mbd_data *d, const mbd_reduced *r);

/* Tangents in a reduced mode (the variational equations of [q_I | q̇_I]).
 * A direction is a tape input direction din (m->nin): its q_I, q̇_I entries
 * and those of the parameters, anchors and floor levels are read, its q_D,
 * q̇_D entries are not (the reduced tapes do not depend on them). */

/* Forward mode on r's tangent tape at the independent state of d: the
 * values into out and their derivatives along din into dout (r->n_tan
 * each): δq̈_I (ni, at 0), δG (nd, at ni) and δĠ (nd, at ni + nd).  The
 * run tape's nodes, so δq̈_I is the derivative of the q̈_I the reduced run
 * integrates. */
void mbd_reduced_tangent(const mbd_model *m, mbd_data *d, const mbd_reduced *r,
                         const double *din, double *out, double *dout);
/* The same for nt directions din + j ldin into dout + j ldout (the values
 * once where the tangent tape is compiled: mbd_tape_eval_tangents), each
 * direction's bits mbd_reduced_tangent's. */
void mbd_reduced_tangents(const mbd_model *m, mbd_data *d, const mbd_reduced *r, int nt,
                          const double *din, size_t ldin, double *out, double *dout, size_t ldout);

/* The dependent entries of din from its independent ones, by forward mode
 * on r's position tape at the independent state of d: δq_D = δG (T_D δq_I
 * and G's derivatives in the parameters, anchors, floor), δq̇_D = δĠ.  The
 * full direction is then tangent to the mode's constraints.  out, dout:
 * r->n_pos doubles of work. */
void mbd_reduced_complete_tangent(const mbd_model *m, mbd_data *d, const mbd_reduced *r,
                                  double *din, double *out, double *dout);

#endif
