/* libmbd/engine/tangent.h — directional derivatives (tangents) of the
 * dynamics at one instant: the constrained forward dynamics (5), the impact
 * map (6) and the projections onto constraints (the paper's wse_dep), exact
 * to rounding, from the forward-mode tangents of the model's tapes
 * (mbd_tape_eval_tangent on m->tape_dyn and m->tape_pos).
 *
 * A direction is a vector over the tape input [δq | δqd | δp | δanchor]
 * (m->nin entries), so parameter and foothold sensitivities come for free.
 *
 * Forward dynamics: differentiating M̄ q̈ = f̄ + Dᵀλ, D q̈ + D2 = 0 gives
 *     M̄ δq̈ − Dᵀ δλ = δf̄ + δDᵀλ − δM̄ q̈,     D δq̈ = −δD2 − δD q̈,
 * the same saddle-point system as (5) with another right-hand side; it is
 * solved with the factorisation of M̄ and the Cholesky factor of the Schur
 * complement S = D M̄⁻¹ Dᵀ that mbd_forward left in d (one extra M̄ solve per
 * direction, no refactorisation).
 *
 * Impact: with Δ = qd⁺ − qd⁻, M̄ Δ = DᵀΛ and D qd⁺ = 0:
 *     M̄ (δqd⁺ − δqd⁻) − Dᵀ δΛ = δDᵀΛ − δM̄ Δ,    D δqd⁺ = −δD qd⁺,
 * again solved with what mbd_impact left in d.
 *
 * Projections: mbd_project moves the dependent coordinates (chosen by
 * complete pivoting on D) until g_rows(q) = 0 and then sets the dependent
 * rates so that D_rows qd = 0.  By the implicit-function theorem its tangent
 * keeps the independent components and solves for the dependent ones:
 *     δq_dep  = −D_dep⁻¹ (D_ind δq_ind + ∂g/∂anchor δanchor + ∂g/∂p δp),
 *     δqd_dep = −D_dep⁻¹ (D_ind δqd_ind + (∂(D qd)/∂q) δq + ...),
 * with D at the projected point.  mbd_project_choose() makes the same choice
 * of dependent coordinates as mbd_project (same algorithm, same data).
 *
 * All functions use the caller's workspace (mbd_tangent_ws) and never
 * allocate. */
#ifndef MBD_ENGINE_TANGENT_H
#define MBD_ENGINE_TANGENT_H

#include "libmbd/engine/engine.h"

typedef struct mbd_tangent_ws mbd_tangent_ws;

mbd_tangent_ws *mbd_tangent_ws_alloc(const mbd_model *m, mbd_err *err);
void mbd_tangent_ws_free(mbd_tangent_ws *w);

/* Tangent of the forward dynamics at the state of d along din (m->nin):
 * dqdd (nq) = δq̈ and, if not NULL, dlambda (m->ncomp) = δλ (0 on the
 * components that are not enforced).  Must follow mbd_forward(m, d) with
 * nothing in between that changes d (it reuses d->dyn, the factorisation of
 * M̄, d->B and d->S).  MBD_EINVAL if d->dyn_valid is 0. */
int mbd_forward_tangent(const mbd_model *m, mbd_data *d, mbd_tangent_ws *w, const double *din,
                        double *dqdd, double *dlambda, mbd_err *err);

/* The same for nt directions at once (one solve with M̄ for up to 1 + ncomp
 * of them): direction t is din + t*ldin, its δq̈ goes to dqdd + t*ldq and, if
 * dlambda is not NULL, its δλ to dlambda + t*ldl. */
int mbd_forward_tangents(const mbd_model *m, mbd_data *d, mbd_tangent_ws *w, int nt,
                         const double *din, size_t ldin, double *dqdd, size_t ldq,
                         double *dlambda, size_t ldl, mbd_err *err);

/* Tangent of the impact map along din = [δq | δqd⁻ | δp | δanchor]: right
 * after mbd_impact(m, d, n, rows, impulse, err) — d->qd holds qd⁺ — with the
 * pre-impact velocity qd_minus (nq) and the impulses it returned, gives
 * dqd_plus (nq) = δqd⁺ and, if not NULL, dimpulse (n) = δΛ. */
int mbd_impact_tangent(const mbd_model *m, mbd_data *d, mbd_tangent_ws *w, int n,
                       const int *rows, const double *qd_minus, const double *impulse,
                       const double *din, double *dqd_plus, double *dimpulse, mbd_err *err);

/* The n dependent coordinates (indices into q) that mbd_project chooses for
 * the constraint rows `rows` at the current q of d, among the coordinates with
 * fixed[j] == 0 (fixed NULL: all free).  For the rate projection pass
 * fixed + nq.  Evaluates mbd_positions(m, d).  MBD_ESINGULAR when
 * mbd_project would fail the same way. */
int mbd_project_choose(const mbd_model *m, mbd_data *d, mbd_tangent_ws *w, int n,
                       const int *rows, const unsigned char *fixed, int *dep, mbd_err *err);

/* Tangent of the position projection onto g_rows = 0 with dependent
 * coordinates dep (n of them), at the projected state d: each of the nt
 * directions dy + k*ld (m->nin entries) gets its δq_dep replaced. */
int mbd_project_tangent_q(const mbd_model *m, mbd_data *d, mbd_tangent_ws *w, int n,
                          const int *rows, const int *dep, int nt, double *dy, size_t ld,
                          mbd_err *err);

/* Tangent of the rate projection onto D_rows qd = 0 with dependent rates dep
 * (indices into q), at the projected state d (δq already final). */
int mbd_project_tangent_qd(const mbd_model *m, mbd_data *d, mbd_tangent_ws *w, int n,
                           const int *rows, const int *dep, int nt, double *dy, size_t ld,
                           mbd_err *err);

/* mbd_project (without fixed coordinates) with nt tangent directions
 * carried through it: dy + k*ld (m->nin entries each) get the tangents of
 * the projected state.  The dependent coordinates of the tangent are those
 * the projection itself uses: the set it chose (by complete pivoting before
 * it moved q; the rates' at the projected q) or reused (the mode's set), which
 * it remembers for the rows in d; when it moved nothing, its choice at the
 * state.  The projected state is bit for bit that of mbd_project. */
int mbd_project_tangents(const mbd_model *m, mbd_data *d, mbd_tangent_ws *w, int npos,
                         const int *prows, int nvel, const int *vrows, int nt, double *dy,
                         size_t ld, mbd_err *err);

/* The same onto the enforced constraints (mbd_project_active). */
int mbd_project_active_tangents(const mbd_model *m, mbd_data *d, mbd_tangent_ws *w, int nt,
                                double *dy, size_t ld, mbd_err *err);

/* y += M̄ x with M̄ given by its lower-triangle CSC values (m->mbar_*). */
void mbd_mbar_matvec(const mbd_model *m, const double *mbar, const double *x, double *y);

#endif
