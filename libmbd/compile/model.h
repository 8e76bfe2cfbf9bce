/* libmbd/compile/model.h — the compiled, immutable model (mbd_model).
 *
 * mbd_compile() turns an mbd_spec into an mbd_model: the joint chain gives the
 * body frames and the mass coordinates x(q) (centre-of-mass positions and body
 * angles); symbolic differentiation gives the TMT quantities of the paper,
 *   T = dx/dq,  h = d(T qd)/dq qd,  M̄ = Tᵀ M T,  f̄ = Tᵀ(f − M h) + Q_forces,
 * and for every unilateral constraint its functions g(q), D = dg/dq and the
 * convective term D2 = d(D qd)/dq qd; plus the energies, guards and fail
 * conditions.  Everything is compiled to tapes whose input vector is
 *
 *     in = [ q (nq) | qd (nq) | p (np) | anchor (n_anchor) ]
 *
 * (coordinates, velocities, parameters, the foothold anchors: contact c has
 * n_anchor of them from anchor0; anchor a belongs to its component 1 + a),
 * so a parameter change never recompiles.  A model is never modified after
 * mbd_compile; all run state lives in mbd_data (libmbd/engine/engine.h).
 *
 * Constraints ("contacts") are unilateral.  Component 0 of each is its normal
 * gap g_n >= 0; a rolling circle has a second, tangential component
 * g_t = x_c + r*theta − anchor (pure rolling, the paper's eq 4) that is
 * enforced together with g_n while the contact is active.
 *
 * A component is either holonomic (a position function g(q), D = ∂g/∂q) or
 * velocity-level (m->comp_velocity[i]: a velocity expression v = D(q) qd,
 * linear in qd, with no position function behind it, D = ∂v/∂qd — the
 * nonholonomic rolling of 3D wheels; a circle with rolling="velocity").
 * Both have D2 = ∂(D qd)/∂q qd and enter the DAE (5), the impact (6), the
 * velocity projection and the lift-off rules alike; a velocity row's g
 * output is 0, no equation uses an anchor, and it is left out of every position
 * projection (libmbd/engine/engine.c).  Component 0 (the normal gap) is
 * always holonomic.
 *
 * Anchors: a holonomic tangential component has one (the circle's x, the
 * point foot's x and z: g_t = p_x − a_x, p_z − a_z); a foot that rolls on
 * the velocities (circle rolling="velocity", disc, sphere) has one anchor
 * that no equation uses, its footprint (the contact point's x when it
 * became active: the step length between footprints); a stop has none. */
#ifndef MBD_COMPILE_MODEL_H
#define MBD_COMPILE_MODEL_H

#include <stddef.h>

#include "libmbd/sym/sym.h"
#include "libmbd/tape/tape.h"
#include "libmbd/util/err.h"
#include "libmbd/xml/spec.h"

typedef struct mbd_contact {
  char *name;
  mbd_contact_kind kind;
  int body;            /* body index */
  int ncomp;           /* 2 for a rolling circle, 3 for a disc, sphere or
                          point (gap, no slip along x and z), 1 for a stop */
  int comp0;           /* index of component 0 in the stacked component list */
  int anchor0;         /* its first anchor in d->anchor (the tape input after p) */
  int n_anchor;        /* 2 for a point foot, 1 for every other foot, 0 for a stop */
  int anchor_z;        /* which of its anchors (0..n_anchor-1) is a lateral
                          position z (a point foot's a_z: a mirrored section
                          negates it), -1 if none */
  int is_foot;         /* circle contacts are feet: their impacts are steps */
  int line;            /* of its element in the model file (messages), 0 if unknown */
  mbd_liftoff liftoff;
  int guard;           /* index into the guard outputs, or -1 (no guard) */
  int release_with;    /* hold: released with this contact (-1: never) */
  int angular;         /* a stop on a hinge: its gap is an angle (rad), its
                          force a torque (N m), its impulse N m s; else m, N, N s */
  int mu;              /* its friction coefficient (attribute mu, an expression
                          of parameters) is aux output aux.mu + mu; -1: none */
  int slide;           /* slide="coulomb": over mu it slides (Coulomb friction,
                          libmbd/hybrid) instead of ending the run with slip */
} mbd_contact;

typedef struct mbd_body_info {
  char *name;
  int parent;
  int has_inertia;
  int n_masses;
} mbd_body_info;

typedef struct mbd_section {
  int present;
  int line;            /* of the <section> element (messages), 0 if unknown */
  int after;           /* contact index */
  int n_indep;
  int *indep;          /* index into the state [q | qd] (0..2nq-1) */
  int *swap_q;         /* permutation of coordinates (nq), identity if none */
  int *swap_c;         /* permutation of contacts (nc) */
  unsigned char *neg_q;  /* nq: 1 = the coordinate and its rate are negated
                            after the swaps, by the new labels (<section
                            negate>: the mirror z -> -z of a 3D biped) */
  int n_negate;        /* how many; > 0 makes the relabelling a mirror, which
                          also negates every lateral anchor (anchor_z) */
  int has_guess;       /* the model suggests where to start a search */
  double *guess;       /* n_indep values (at the default parameters) */
} mbd_section;

/* Outputs of the dynamics tape, in order (offsets into its output array). */
typedef struct mbd_dyn_layout {
  int mbar;            /* nnz values of the lower triangle of M̄ (CSC order) */
  int fbar;            /* nq */
  int g;               /* ncomp: constraint functions */
  int D;               /* ncomp × nq, row-major */
  int D2;              /* ncomp */
  int n;               /* total */
} mbd_dyn_layout;

/* Outputs of the auxiliary tape. */
typedef struct mbd_aux_layout {
  int kinetic, potential;  /* 1 each */
  int guards;              /* n_guards */
  int fails;               /* n_fails (1 = condition holds) */
  int mu;                  /* n_mu friction coefficients (mbd_contact.mu) */
  int n;
} mbd_aux_layout;

/* The reduced equations of one contact mode (libmbd/compile/reduce.c, built
 * unless $MBD_REDUCE=0 at load time; issue 16, item 2): the mode's
 * constraint rows (all holonomic) can be solved one at a time for nd
 * dependent coordinates qdep, each row linear in its coordinate with a
 * numeric coefficient, so q_D = G(q_I) explicitly and q = q(q_I).  With
 * T_r = dq/dq_I and the convective term c:
 *   M_r q̈_I = f_r,   M_r = T_rᵀ M̄ T_r,   f_r = T_rᵀ (f̄ − M̄ c),
 * q̈_D = T_D q̈_I + c_D, and the forces of the rows from the dependent rows
 * of M̄ q̈ − f̄ = Dᵀλ: Cᵀ λ = (M̄ q̈ − f̄)_D with C = ∂g_R/∂q_D; for a numeric C
 * λ = C⁻ᵀ (M̄ q̈ − f̄)_D = LA q̈_I + Lb in the tape.
 * tape: inputs as every tape's, outputs [q̈ | λ | check | G | Ġ | g, D] at
 * the offsets below; tape_pos the positions [G | Ġ | g, D] alone; tape_tan
 * [q̈_I | G | Ġ], the part of tape the tangents need (forward mode, with no
 * λ, check or positions to differentiate); tape_stage [q̈_I | check], what
 * an integrator's stage needs (the rest is needed at a step's end only);
 * tape_check (tests only) the
 * intermediate results too, at offsets of their own. */
typedef struct mbd_reduced {
  unsigned mask;       /* the active contacts (bit c: contact c) */
  int ni, nd;          /* independent and dependent coordinates; nd = rows */
  int *qi, *qdep;      /* ni and nd coordinate indices, ascending */
  int *rows;           /* nd component rows (the mode's, in order) */
  mbd_tape *tape;      /* the run's: */
  int qdd;             /*   nq: q̈ (all coordinates), from M_r = L diag(piv) Lᵀ */
  int lam;             /*   nd: λ of the rows, or with lam_solve the right-hand
                              side r_D = (M̄ q̈ − f̄)_D of Cᵀ λ = r_D */
  int chk;             /*   1: finite exactly when q̈, λ, G, Ġ, q_I, q̇_I are and every pivot of
                              that factorisation is positive (the result may be used) */
  int G, Gd;           /*   nd each: q_D and q̇_D = T_D q̇_I */
  int pos;             /*   ncomp (nq + 1): g, then D row-major, at q = q(q_I) (as tape_pos) */
  int lam_solve, Cv;   /*   C = ∂g_R/∂q_D is not constant: it is at Cv (nd × nd,
                              row-major, row i: component rows[i]) and the
                              engine solves Cᵀ λ = r_D */
  int n;               /*   outputs */
  mbd_tape *tape_pos;  /* positions alone, the completion of a state: */
  int pG, pGd, ppos;   /*   G, Ġ (nd each), g and D (as pos above) */
  int n_pos;           /*   outputs */
  mbd_tape *tape_tan;  /* tangents: q̈_I at 0 (ni), G at ni, Ġ at ni + nd */
  int n_tan;           /*   outputs: ni + 2 nd */
  mbd_tape *tape_stage;   /* a stage of the integrator's: q̈_I at 0 (ni), */
  int schk;            /*   at ni: finite exactly when q̈_I, q_I, q̇_I are and
                              every pivot is positive (the run tape's nodes) */
  mbd_tape *tape_check;   /* the tests': */
  int Mr;              /*   ni (ni+1)/2: M_r's lower triangle, row by row */
  int fr;              /*   ni */
  int cG, cGd;         /*   G and Ġ */
  int TD;              /*   nd × ni, row-major */
  int cD;              /*   nd */
  int LA;              /*   nd × ni, row-major (row k: component rows[k]) */
  int Lb;              /*   nd */
  int piv;             /*   ni: the pivots of M_r = L diag(piv) Lᵀ */
  int n_check;         /*   outputs */
} mbd_reduced;

typedef struct mbd_model {
  char *name, *file;
  int nq, np, nc, ncomp, nbody;
  int dim;                 /* 2 planar, 3 spatial (<world dim>) */
  int n_anchor;            /* anchors over all contacts */
  int nin;                 /* 2 nq + np + n_anchor */
  char **q_names;          /* nq */
  char **p_names;          /* np (parameters that are tape inputs) */
  char **p_units, **p_desc;
  double *p_default;       /* np */
  mbd_contact *contacts;   /* nc */
  /* comp_velocity[i] = 1 for a velocity-level (nonholonomic) component
   * (ncomp entries); n_velocity of them */
  unsigned char *comp_velocity;
  int n_velocity;
  mbd_body_info *bodies;   /* nbody */
  int n_guards;
  int n_fails;
  char **fail_names;
  int n_mu;                /* contacts with a friction coefficient */
  mbd_section section;

  /* initial state: active/touching contacts, coordinate values as
   * expressions of p and (other) q, evaluated by mbd_model_initial() */
  unsigned char *init_active, *init_touching;   /* nc */
  unsigned char *init_has_value, *init_has_rate; /* nq */

  /* M̄ sparsity (lower triangle, CSC) */
  int mbar_nnz;
  int *mbar_colptr, *mbar_rowidx;
  /* M̄ alone is singular (a coordinate without inertia, e.g. a point-mass
   * hub's angle) but M̄ + DᵀD over all contacts is not: the engine then
   * solves the saddle systems through M̄ + s DᵀD over the enforced rows
   * (libmbd/engine/engine.c), and a state whose enforced constraints leave a
   * massless direction free is refused at run time.  mass_free names the
   * first coordinate without inertia. */
  int mass_singular, mass_free;
  /* q_cyclic[j] = 1 when no equation of motion, constraint function or guard
   * depends on coordinate j (M̄, f̄, g, D, D2 and the guards are the same
   * for every value of it): the motion is invariant under a shift of q_j —
   * a wheel's rotation angle, the position along the slope of a walker whose
   * rolling is imposed on velocities only.  The potential energy and the
   * fail conditions may still depend on it.  (nq entries.) */
  unsigned char *q_cyclic;

  mbd_dyn_layout dyn;
  mbd_aux_layout aux;
  mbd_tape *tape_dyn;      /* M̄, f̄, g, D, D2 */
  mbd_tape *tape_pos;      /* g, D (positions only; for projections) */
  mbd_tape *tape_aux;      /* energies, guards, fails */
  mbd_tape *tape_fail;     /* the fail conditions alone (checked every step) */
  mbd_tape *tape_init;     /* 2nq outputs: initial values and rates */
  /* Drawing (plots, animation): tape_draw outputs, in order,
   *   per body b:     origin x, y and angle at 3b
   *   per contact c:  circle centre x, y and radius at draw_contacts + 3c
   *                   (a stop: its joint's body origin and radius 0)
   *   per mass k:     position x, y at draw_masses + 2k (mass_body[k] its body,
   *                   mass_value[k] its mass at the default parameters)
   * and in a spatial model (dim 3; -1 in a planar one) the 3D drawing:
   *   per body b:     origin x, y, z and rotation matrix R (row-major; body
   *                   to slope frame) at draw3 + 12b
   *   per contact c:  at draw3_contacts + 11c: the shape's centre x, y, z,
   *                   its world axis (a disc's or circle's; 0 for a sphere,
   *                   point or stop), radius, tube radius, and the contact
   *                   point x, y, z (a stop: its body origin, all sizes 0)
   *   per mass k:     position x, y, z at draw3_masses + 3k */
  mbd_tape *tape_draw;
  /* reduced equations per qualifying contact mode (n_red of them; 0 with
   * $MBD_REDUCE=0 at load: mbd_reduced above) */
  int n_red;
  mbd_reduced *red;
  int n_draw, draw_contacts, draw_masses, n_masses;
  int draw3, draw3_contacts, draw3_masses;
  int *mass_body;
  double *mass_value;

  /* statistics for `mbd-run info` */
  size_t nodes_dag, graph_nodes;
  double nodes_tree;
  size_t tape_dyn_instr;
  double gen_seconds;
  int nx;                  /* mass coordinates */
} mbd_model;

/* Compile a spec.  On error returns NULL; err names file, line and element. */
mbd_model *mbd_compile(const mbd_spec *spec, mbd_err *err);
void mbd_model_free(mbd_model *m);

/* Apply overrides "name=value" (n_set of them) to a spec: MBD_EINVAL for a
 * text that is not name=value, MBD_ENAME for a name that is no parameter,
 * MBD_ESYNTAX or MBD_ENAME for a value that is no expression of the
 * model's parameters (on an error the spec may hold the overrides before
 * it). */
int mbd_spec_apply_sets(mbd_spec *s, size_t n_set, const char *const *set, mbd_err *err);

/* Load (mbd_xml_load), apply overrides (mbd_spec_apply_sets), compile. */
mbd_model *mbd_model_load(const char *path, size_t n_set, const char *const *set,
                          mbd_err *err);

int mbd_model_find_q(const mbd_model *m, const char *name);       /* -1 if none */
int mbd_model_find_p(const mbd_model *m, const char *name);
int mbd_model_find_contact(const mbd_model *m, const char *name);
/* "phi1" -> index of q, "phi1'" -> nq + index of qd; -1 if none. */
int mbd_model_find_state(const mbd_model *m, const char *name);
/* Name of state index i (0..2nq-1) into buf ("phi1" or "phi1'"). */
const char *mbd_model_state_name(const mbd_model *m, int i, char *buf, size_t size);

#endif
