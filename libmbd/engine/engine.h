/* libmbd/engine/engine.h — the run state (mbd_data) and the dynamics at one
 * instant: the DAE system (5), the impact system (6), and the projection of
 * q and qd onto constraints (the paper's wse_dep, generalised).
 *
 * With M̄ q̈ = f̄ + Dᵀλ and D q̈ + D2 = 0 for the enforced constraint rows,
 * the engine factorises M̄ once per evaluation (libmbd/linalg: dense or
 * CHOLMOD), forms the small Schur complement S = D M̄⁻¹ Dᵀ and solves
 *   S λ = −D2 − D M̄⁻¹ f̄,   q̈ = M̄⁻¹ (f̄ + Dᵀλ).
 * λ > 0 on a normal component is a compressive (pushing) force.
 * Impacts (6): S Λ = −D qd⁻, qd⁺ = qd⁻ + M̄⁻¹ DᵀΛ (Λ the impulses). */
#ifndef MBD_ENGINE_ENGINE_H
#define MBD_ENGINE_ENGINE_H

#include "libmbd/compile/model.h"
#include "libmbd/linalg/la.h"
#include "libmbd/tape/tape.h"

#include <string.h>

/* the tapes whose parameter-only prefix mbd_data keeps (hoist[]) */
enum { MBD_HOIST_DYN, MBD_HOIST_POS, MBD_HOIST_AUX, MBD_HOIST_FAIL, MBD_HOIST_DRAW, MBD_HOIST_N };

/* One tape's parameter-only prefix (mbd_tape_hoist): its values h (n of
 * them; 0: the tape has no prefix), computed from the inputs at =
 * in[lo, lo + n_at) (from the first to the last the prefix reads); ok once
 * computed. */
typedef struct mbd_hoist {
  size_t n, lo, n_at;
  double *h, *at;
  int ok;
} mbd_hoist;

typedef struct mbd_data {
  double t;
  /* state, laid out as the tape input vector */
  double *in;               /* [q nq | qd nq | p np | anchor n_anchor | floor nc] */
  double *q, *qd, *p, *anchor;
  double *floor;            /* nc: the level of the floor under each foot contact, along the
                               slope normal (its normal gap is measured from it; 0: the
                               slope itself; a stop ignores it) — see mbd_floor_ahead */
  unsigned char *active;    /* nc: constraint enforced */
  /* Coulomb sliding (a contact with slide="coulomb"): slide[c] = +1 or -1
   * while contact c slides, the sign s of its slip velocity v_t = D_t qd;
   * 0 while it sticks.  A sliding contact keeps its normal row, its
   * tangential row is not enforced, and the friction force -mu s F_n acts
   * along it (mu = slide_mu[c]).  Set by the hybrid driver; 0 in every
   * initial and section state. */
  signed char *slide;
  double *slide_mu;         /* nc */

  /* forward dynamics (mbd_forward) */
  double *qdd;              /* nq */
  double *lambda;           /* ncomp: forces on enforced components, else 0 */
  double *dyn;              /* m->dyn.n tape outputs: M̄, f̄, g, D, D2 */
  int dyn_valid;            /* dyn matches the current in[] (set by mbd_forward) */

  /* auxiliary outputs (mbd_aux): energies, guards, fails */
  double *aux;              /* m->aux.n */
  double *pos;              /* ncomp*(nq+1): g then D (mbd_positions) */

  /* each tape's parameter-only prefix, indexed by MBD_HOIST_*: an
   * evaluation recomputes it when a parameter it reads differs in any bit
   * from the value it was computed from, so no path that sets a parameter
   * (mbd_state_set_param, sweeps, the analysis API, the bindings, a copied
   * state) can leave it stale */
  mbd_hoist hoist[MBD_HOIST_N];
  mbd_hoist *red_hoist;     /* n_red_hoist = 3 m->n_red: each reduced mode's run,
                               position and stage tapes (libmbd/engine/reduced.c) */
  int n_red_hoist;

  /* workspaces (no allocation after mbd_data_alloc) */
  double *work;             /* tape work, the largest of the model's tapes */
  mbd_la *la;
  double *Mt;               /* nq × nq: Cholesky of M̄ + s DᵀD (m->mass_singular) */
  double reg_s;             /* that s; 0 when M̄ itself is factorised in la */
  double *B;                /* nq × (1+ncomp) right-hand sides */
  double *S;                /* ncomp × (ncomp + nq): Schur complement, column choice */
  double *r;                /* ncomp */
  double *Dsub;             /* ncomp × nq */
  int *rows;                /* ncomp: enforced rows (mbd_active_rows) */
  int *prow, *vrow;         /* ncomp: rows of a section/initial projection */
  int *hrow;                /* ncomp: the holonomic ones of a projection's rows */
  int cache_n[2];           /* remembered dependent choice per row set: */
  int *cache_rows[2];       /*   [0] positions, [1] velocities (ncomp each) */
  int *cache_dep;           /*   2 nq: the dependent columns */
  int cache_stride;
  int *piv;                 /* max(nq, ncomp) */
  int *dep;                 /* nq */
  unsigned char *mask;      /* 3 nq: section fixed flags [q | qd], carried q */
  int *cols;                /* nq */
  double *tmp;              /* 2 nq + ncomp */
  double *draw;             /* m->n_draw (models with velocity-level rows: footprints) */
  double *red;              /* outputs of a reduced-equations tape (m->n_red > 0; reduced.h) */
} mbd_data;

mbd_data *mbd_data_alloc(const mbd_model *m, mbd_err *err);
void mbd_data_free(mbd_data *d);

/* t's parameter-only prefix h (t's mbd_hoist in d) recomputed unless the
 * parameters it reads, in[lo, lo + n_at), have the bits it was computed
 * from (memcmp: a NaN equals itself, -0 differs from +0). */
static inline void mbd_hoist_refresh(mbd_data *d, mbd_hoist *h, const mbd_tape *t)
{
  if (h->n && (!h->ok || memcmp(d->in + h->lo, h->at, h->n_at * sizeof(double)) != 0)) {
    mbd_tape_hoist(t, d->in, h->h, d->work);
    memcpy(h->at, d->in + h->lo, h->n_at * sizeof(double));
    h->ok = 1;
  }
}

/* mbd_eval_hoisted without the comparison: only where h was refreshed
 * (mbd_hoist_refresh) since the last write to a parameter of d */
static inline void mbd_eval_prepared(mbd_data *d, const mbd_hoist *h, const mbd_tape *t, double *out)
{
  if (!h->n) mbd_tape_eval(t, d->in, out, d->work);
  else mbd_tape_eval_hoisted(t, d->in, h->h, out, d->work);
}

/* out = tape t at d->in with its prefix from h, refreshed first: the
 * result is mbd_tape_eval's bit for bit, and no parameter path can leave h
 * stale. */
static inline void mbd_eval_hoisted(mbd_data *d, mbd_hoist *h, const mbd_tape *t, double *out)
{
  mbd_hoist_refresh(d, h, t);
  mbd_eval_prepared(d, h, t, out);
}
/* Use a given linear-algebra backend for M̄ (default: MBD_LA_AUTO). */
int mbd_data_set_backend(const mbd_model *m, mbd_data *d, mbd_la_kind kind, mbd_err *err);
/* Copy state (t, q, qd, p, anchors, active, slide) from src to dst. */
void mbd_data_copy_state(const mbd_model *m, mbd_data *dst, const mbd_data *src);

/* Forget the dependent-coordinate choices remembered per mode (cache_*), so
 * that what follows depends on the state alone, not on earlier calls: a step
 * map starts with it, which makes its result the same on every mbd_data (a
 * parallel sweep or basin gives the same numbers on any thread). */
void mbd_data_forget_choices(mbd_data *d);

/* Component rows of the enforced constraints (active contacts), in order;
 * a sliding contact (d->slide) gives its normal row alone. */
int mbd_active_rows(const mbd_model *m, const mbd_data *d, int *rows);

/* Forward dynamics at the current state: q̈ and λ (eq 5).  With sliding
 * contacts (d->slide) the system is M̄ q̈ = f̄ + Wᵀλ, D q̈ = −D2 with W the
 * rows D but a sliding contact's normal row D_n − μ s D_t (not symmetric:
 * its small Schur complement D M̄⁻¹ Wᵀ is solved by LU), and λ of the
 * sliding contact's tangential component is set to the friction force
 * −μ s λ_n.  Errors: MBD_ESINGULAR (M̄ not positive definite, or dependent
 * constraints), MBD_ENONFINITE. */
int mbd_forward(const mbd_model *m, mbd_data *d, mbd_err *err);

/* The forward dynamics of src, a successful mbd_forward at the state of dst
 * (the same t, input vector and active set: checked), into dst: q̈, λ, the
 * tape outputs and the factorisations the tangents reuse, exactly what
 * mbd_forward(m, dst) would compute.  0 when copied; 1 when the states
 * differ or the backend is not the dense one (nothing copied: call
 * mbd_forward).  The hybrid driver uses it at a step's end, where the
 * integrator's last stage (DOPRI5's FSAL stage) was evaluated at the state
 * the projection left unchanged. */
int mbd_forward_copy(const mbd_model *m, mbd_data *dst, const mbd_data *src);

/* Impact (eq 6) with the constraint components `rows` (n of them): replaces
 * qd by the post-impact velocity; impulse[n] receives Λ.  A contact whose
 * d->slide is set (a sliding impact: its normal row alone among the rows)
 * takes the impulse P_n along D_n − μ s D_t, its tangential impulse −μ s P_n
 * (the non-symmetric system by LU, as mbd_forward's). */
int mbd_impact(const mbd_model *m, mbd_data *d, int n, const int *rows, double *impulse,
               mbd_err *err);

/* The saddle systems M̄ x − D_rowsᵀ μ = b, D_rows x = c.  After
 * mbd_forward or mbd_impact the mass part is factorised: either M̄ itself
 * (d->reg_s = 0) or, for a model with a singular M̄ (m->mass_singular),
 * M̃ = M̄ + s D_rowsᵀ D_rows over the rows of that call, which is positive
 * definite when the enforced constraints fix every massless direction and
 * leaves the solution unchanged once b is replaced by b + s D_rowsᵀ c.
 * mbd_mass_reg_rhs adds that term (nothing when reg_s = 0); mbd_mass_solve
 * solves with the factorised matrix (nt columns of nq, in place). */
void mbd_mass_reg_rhs(const mbd_model *m, const mbd_data *d, int n, const int *rows,
                      const double *c, double *b);
int mbd_mass_solve(const mbd_model *m, mbd_data *d, int nt, double *b, mbd_err *err);

/* Evaluate g and D at the current q into d->pos (g: ncomp, then D row-major). */
void mbd_positions(const mbd_model *m, mbd_data *d);
/* Evaluate energies, guards and fails into d->aux. */
void mbd_aux(const mbd_model *m, mbd_data *d);
double mbd_energy(const mbd_model *m, mbd_data *d);   /* kinetic + potential */
/* Evaluate only the fail conditions (into d->aux at m->aux.fails). */
void mbd_fails(const mbd_model *m, mbd_data *d);
/* Whether the guard of contact c holds in d->aux (as left by mbd_aux at
 * time d->t): *holds = 1 without a guard.  A guard that is NaN (a NaN
 * operand anywhere in it, see mbd_sym_eval_lt) is neither true nor false:
 * MBD_ENONFINITE naming the contact and the time. */
int mbd_guard(const mbd_model *m, const mbd_data *d, int c, int *holds, mbd_err *err);

/* Make q satisfy g_rows(q) = 0 (Newton on dependent coordinates) and qd
 * satisfy D_vrows qd = 0 (linear solve), changing only coordinates whose
 * `fixed` flag is 0 (fixed may be NULL: all free; fixed[i] for q_i and
 * fixed[nq+i] for qd_i).  Velocity-level rows (m->comp_velocity) among prows
 * are left out of the positions (they have no position function): dependent
 * q come from the holonomic rows alone, dependent qd from all of vrows, so
 * a state may have fewer velocity freedoms than configuration freedoms.
 * The dependent coordinates are chosen by complete
 * pivoting on D (the best-conditioned choice).  MBD_ENOCONV when the
 * constraints cannot be satisfied, MBD_ESINGULAR when they are dependent or
 * the free coordinates cannot move them. */
int mbd_project(const mbd_model *m, mbd_data *d, int npos, const int *prows, int nvel,
                const int *vrows, const unsigned char *fixed, mbd_err *err);
/* Project onto the active constraints (positions and velocities). */
int mbd_project_active(const mbd_model *m, mbd_data *d, mbd_err *err);

/* Set the anchors of contact c (m->contacts[c].n_anchor of them from
 * d->anchor + anchor0) so that its tangential functions are 0 now: one for
 * a rolling circle, x and z for a point foot, nothing for a stop.  A
 * contact whose rolling is imposed on the
 * velocities has no tangential function: its anchor only records the
 * footprint (the contact point's x along the slope now), from which the
 * step length is measured; no equation uses it. */
void mbd_anchor_contact(const mbd_model *m, mbd_data *d, int c);

/* The model's initial state: parameters (kept as they are in d->p), coordinate
 * values from <initial> (iterated so that values may refer to other
 * coordinates), anchors 0, floor levels 0, active contacts, then the dependent coordinates
 * completed on the active and touching contacts, keeping the section's
 * independent variables (or, without a section, the given values) fixed. */
int mbd_initial_state(const mbd_model *m, mbd_data *d, mbd_err *err);
/* The state at the Poincaré section from nv given state values v (indices
 * idx into [q | qd]): as mbd_initial_state, with those values fixed. */
int mbd_section_state(const mbd_model *m, mbd_data *d, int nv, const int *idx, const double *v,
                      mbd_err *err);
/* As mbd_section_state, with the feet that are not enforced at the section
 * (a walker's hind foot, touching) on a floor `behind` higher than the
 * enforced ones (the floor step the last impact came down or up: −h of that
 * step); mbd_section_state has the level floor, behind = 0. */
int mbd_section_state_floor(const mbd_model *m, mbd_data *d, int nv, const int *idx, const double *v,
                            double behind, mbd_err *err);
/* As mbd_section_state, completing the state `from` (NULL: none) where it
 * is: the anchors (footholds) of the rolling constraints and the cyclic
 * coordinates (m->q_cyclic) that are not independent are taken from it
 * instead of 0 and <initial> — the completion of a state that is somewhere
 * else along the slope (mbd_gait_map compares the state after a step with
 * the completion of its own independent variables).  from may not be d. */
int mbd_section_complete(const mbd_model *m, mbd_data *d, int nv, const int *idx, const double *v,
                         const mbd_data *from, mbd_err *err);
/* How the section holds each state variable ([q | qd], 2 nq of them) at the
 * section state in d (from mbd_initial_state): an independent variable, a
 * dependent one solved from the constraints of <initial> (the choice
 * mbd_section_state makes: coordinates from the holonomic rows, rates from
 * all rows), a cyclic coordinate (MBD_HELD_CYCLIC: the motion does not
 * depend on it; mbd_section_complete carries it from the state completed),
 * or none of these (MBD_HELD_INITIAL: its value is the <coordinate> value
 * or rate, 0 without one, whatever v is).  A section whose independent
 * rates the velocity constraints of <initial> make dependent is
 * MBD_EMODEL naming the <section> element (file:line) and the rate, here
 * and in mbd_section_state. */
enum { MBD_HELD_INITIAL = 0, MBD_HELD_INDEP = 1, MBD_HELD_CONSTRAINT = 2, MBD_HELD_CYCLIC = 3 };
int mbd_section_roles(const mbd_model *m, mbd_data *d, unsigned char *held, mbd_err *err);
/* Floor disturbances: every foot contact that is not enforced gets the floor
 * level `level` (d->floor), the floor its next impact meets: positive is a
 * step up (the gap shrinks by it), negative a step down.  The initial and
 * section states are completed on the level floor (all levels 0, see
 * mbd_section_complete); after each foot impact the hybrid driver moves the
 * feet that are not enforced to the struck foot's level (plus the next
 * height of a floor sequence, mbd_sim_set_floor).  MBD_ENONFINITE for a
 * level that is not finite. */
int mbd_floor_ahead(const mbd_model *m, mbd_data *d, double level, mbd_err *err);
/* Relabel the state by the section's swaps (the paper's mirroring):
 * coordinates, rates, anchors, floor levels and the enforced flags of
 * swapped pairs; then, with <section negate>, the mirror (mbd_section_mirror). */
void mbd_section_relabel(const mbd_model *m, mbd_data *d);
/* The mirror of a section with negate (m->section.n_negate > 0), applied
 * after the swaps by the new labels: the negated coordinates and their
 * rates change sign, and so does every lateral anchor (a point foot's a_z,
 * mbd_contact.anchor_z) — the world is reflected z -> -z.  Linear: the
 * exact Jacobian applies it to the tangents (q, qd: nq each; anchor:
 * m->n_anchor). */
void mbd_section_mirror(const mbd_model *m, double *q, double *qd, double *anchor);
/* MBD_OK when the enforced contacts are those the section is defined with
 * (<initial active>), else MBD_ENOCONV naming the first that differs. */
int mbd_section_check(const mbd_model *m, const mbd_data *d, int *contact, mbd_err *err);

/* Parameters to the model's defaults. */
void mbd_data_default_params(const mbd_model *m, mbd_data *d);

#endif
