/* libmbd/compile/compiler.h — the compiler's shared state and the
 * functions its files share (prefix cmp_).  Not installed: private to
 * libmbd/compile.  mbd_compile (compile.c) drives the passes in order:
 * parameters (params.c), coordinates and their names (names.c), body frames
 * and the joint chain (kinematics.c), contacts (contacts.c), the TMT
 * equations (tmt.c), events, section and initial state (events.c), the
 * tapes (tapes.c), and last the mass check on the dynamics tape (tmt.c).
 * A new joint type is a chain function and an entry in kinematics.c's
 * joint_kinds; a new contact kind a rows function and an entry in
 * contacts.c's contact_kinds. */
#ifndef MBD_COMPILE_COMPILER_H
#define MBD_COMPILE_COMPILER_H

#include <stddef.h>

#include "libmbd/compile/model.h"

/* ---------------------------------------------------------------- names */

enum { NAME_PARAM, NAME_COORD, NAME_RATE };

typedef struct {
  const char *name;
  int kind, index;
} name_entry;

typedef struct compiler {
  const mbd_spec *spec;
  mbd_model *m;
  mbd_sym *g;
  mbd_err *err;

  /* all spec parameters (leaf or derived) */
  size_t n_all_params;
  mbd_node *param_expr;   /* expansion in leaf parameters (or the leaf var) */
  double *param_value;    /* value at the defaults */
  int *param_leaf;        /* leaf index or -1 */

  mbd_node *q, *qd, *anchor;   /* VAR nodes; anchor: 2 per contact (x at i, z at nc + i) */
  mbd_node *floor;             /* VAR nodes: the floor level under contact i (feet) */
  mbd_node *pvar;              /* leaf parameter VAR nodes (np) */
  int allow_state;             /* may expressions refer to q and qd? */
  double *defvals;             /* variable values for eval_many (n_defvals) */
  int n_defvals;

  name_entry *names;
  size_t n_names;
  int *name_tab;               /* hash index of names (name_cap slots) */
  size_t name_cap;

  /* per body frame: origin, and the orientation as the angle th about z
   * while every rotation on the chain is about +-z (planar[b]), else the
   * rotation matrix R (9 per body, row-major; th is then the drawing's
   * angle of the projected body x axis, atan2(R10, R00)) */
  int dim;                     /* 2 planar, 3 spatial (<world dim>) */
  mbd_node *ox, *oy, *th;
  mbd_node *oz;                /* spatial models */
  mbd_node *R;                 /* 9 per body, where !planar[b] */
  mbd_node *w;                 /* 3 per body (spatial models): the angular
                                  velocity in the body frame, omega_b(q, qd) */
  unsigned char *planar;
  /* per body whose last rotation is a hinge about a constant coordinate
   * axis off the planar path (spin[b]): the frame before that hinge, Rs
   * (9), the angular velocity in it ws = w_before + a qd (3) and the axis
   * a (sa, 3).  R = Rs E(q) and Rs ws = R w, but the hinge angle does not
   * appear in Rs, ws: a body symmetric about the axis (a wheel) keeps it
   * cyclic when its inertia and contacts are taken in this frame. */
  unsigned char *spin;
  mbd_node *Rs, *ws, *sa;
  /* and the spin frame's own angular velocity in it, wf = w_before (3): the
   * rate at which that frame turns, which the gyroscopic term of a body
   * taken in it needs (Euler's equations in a frame turning at wf:
   * I dws/dt + wf x I ws) */
  mbd_node *wf;
  /* mass coordinates x_k(q) and their masses; a row of kind 4 is a
   * component of a body's angular velocity omega_b(q, qd) instead (its
   * T row is d omega/d qd), coupled with the other two rows of its block
   * (rows x_blk[k] .. + 2; x_blk is -1 on the other rows) through the
   * inertia tensor: x_iw[3 k + s] is the entry (component of k, s) */
  size_t nx, cap_x;
  mbd_node *x, *mx;
  int *x_kind;                 /* 0 = along slope, 1 = normal, 2 = angle,
                                  3 = lateral (z), 4 = angular velocity */
  int *x_body;                 /* the body whose frame x_k is in */
  int *x_blk;
  mbd_node *x_iw;
  /* per block row k (x_blk[k] == k): the angular velocity of the frame the
   * block's components are taken in (3), MBD_NODE_ERR when that is the
   * body frame itself (the frame turns at the block's own omega) */
  mbd_node *x_wf;
  /* per constraint component: the body whose frame it is in, or -1 for a
   * stop, whose function depends on the coordinate gc_q alone */
  int *gc_body, *gc_q;
  /* per velocity-level component (m->comp_velocity): its velocity
   * expression v(q, qd), linear in qd (the component's gc entry is 0) */
  mbd_node *gc_vel;
  mbd_node *mu;                /* n_mu friction coefficients (contacts with mu) */
  /* drawing: point-mass/CoM positions with their body, contact centres */
  size_t ndm, cap_dm;
  mbd_node *dm;                /* 3 per mass: x, y, z (z: MBD_NODE_ERR when planar) */
  int *dm_body;
  double *dm_mass;
  mbd_node *dc;                /* 3 per contact: x, y, r */
  mbd_node *dc3;               /* spatial models: 11 per contact, the 3D
                                  drawing (model.h, draw3_contacts) */
} compiler;

/* ------------------------------------------ names and expressions (names.c) */

/* An error at the element `loc` ("file:line: element E: ..."), or of the
 * model file when loc has none; returns code. */
int cmp_loc_err(compiler *c, int code, const mbd_loc *loc, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
/* The graph's error state, reported in c->err. */
int cmp_graph_status(compiler *c);
long cmp_first_duplicate(const void *base, size_t n, size_t stride, size_t offset);
const name_entry *cmp_find_name(const compiler *c, const char *name);
int cmp_add_name(compiler *c, const char *name, int kind, int index, const mbd_loc *loc);
int cmp_parse(compiler *c, const char *text, const mbd_loc *loc, const char *attr, mbd_node *out);
int cmp_eval_many(compiler *c, size_t n, const mbd_node *roots, double *out);
int cmp_eval_default(compiler *c, mbd_node n, double *v);
/* The coordinates q and rates qd, one per joint, and their names. */
int cmp_compile_coords(compiler *c);

/* ------------------------------------------------- parameters (params.c) */

int cmp_compile_params(compiler *c);

/* ------------------------------------- body frames, joints (kinematics.c) */

/* A body frame along the chain: the origin o, the orientation (the angle
 * th about z while planar, else the matrix R, row-major) and, in a spatial
 * model, the angular velocity w in the frame itself. */
typedef struct {
  mbd_node o[3];
  mbd_node th;
  int planar;
  mbd_node R[9];
  mbd_node w[3];
  int spin;            /* the frame before a last hinge: see compiler.spin */
  mbd_node Rs[9], ws[3], sa[3], wf[3];
} cmp_frame;

/* A joint type: its name in the model format, whether its coordinate is an
 * angle (a stop on it reports angular gaps), and its step along the chain:
 * the frame before the joint, moved by the joint's coordinate q[iq], in
 * place. */
typedef struct {
  const char *name;
  int angular;
  int (*chain)(compiler *c, const mbd_spec_joint *sj, int iq, cmp_frame *f);
} cmp_joint_kind;

/* The table entry of a joint type, NULL if there is none. */
const cmp_joint_kind *cmp_joint_kind_of(mbd_joint_type type);
/* (ox, oy) + R(th) (vx, vy) */
void cmp_frame_point(mbd_sym *g, mbd_node ox, mbd_node oy, mbd_node th, mbd_node vx, mbd_node vy,
                     mbd_node *px, mbd_node *py);
/* o + R v for a frame (v: 2 components in a planar model, 3 in a spatial one). */
void cmp_frame_apply(compiler *c, const cmp_frame *f, const mbd_node *v, mbd_node *out);
/* The frame of body b (-1: the world). */
void cmp_body_frame(const compiler *c, int b, cmp_frame *f);
/* The rotation matrix of a frame (Rz(th) for a planar one), row-major. */
void cmp_frame_matrix(compiler *c, const cmp_frame *f, mbd_node *R);
/* A unit axis attribute of a spatial model (all NULL: 0 0 1), checked at
 * the default parameters (finite, non-zero, length 1 within 1e-9; errors
 * name `what` and `name`); normalised symbolically if it depends on
 * parameters.  *zsign: +-1 for the constant axis (0, 0, +-1), else 0. */
int cmp_unit_axis(compiler *c, char *const axis[3], const mbd_loc *loc, const char *what,
                  const char *name, mbd_node *a, int *zsign);
/* A 3-vector attribute of a spatial model (all NULL: the default d). */
int cmp_parse_vec3(compiler *c, char *const v[3], const mbd_loc *loc, const char *attr,
                   const double d[3], mbd_node *out);
/* A 2-vector attribute (both components NULL: the default (dx, dy)). */
int cmp_parse_vec(compiler *c, char *const v[2], const mbd_loc *loc, const char *attr, double dx,
                  double dy, mbd_node *x, mbd_node *y);
/* The world direction of the body-frame vector v of body b (a spatial
 * model): R v, taken in the spin frame (Rs v) when v is constant and along
 * the spin axis, so that the spin angle does not appear. */
void cmp_body_direction(compiler *c, int b, const mbd_node *v, mbd_node *out);
/* The world position o + R v of the body-frame point v (as above). */
void cmp_body_point(compiler *c, int b, const mbd_node *v, mbd_node *out);
/* The world angular velocity of body b: R w, as Rs ws where the body has
 * a spin frame. */
void cmp_body_omega(compiler *c, int b, mbd_node *out);
/* The index of the spec's body of that name, -1 if none. */
int cmp_find_body(const mbd_spec *s, const char *name);
/* Body frames along the joint chain, mass coordinates, drawing masses. */
int cmp_compile_bodies(compiler *c);

/* ---------------------------------------------- contacts (contacts.c) */

/* The constraint functions of all contacts (*gout, 3 per contact at most). */
int cmp_compile_contacts(compiler *c, mbd_node **gout);

/* ---------------------------------------------- TMT equations (tmt.c) */

/* The TMT quantities.  M̄ is kept sparse, as its lower triangle in CSC
 * order: every entry that is on the diagonal or not identically 0. */
typedef struct {
  int mbar_nnz;
  int *mbar_colptr;   /* nq + 1 */
  int *mbar_rowidx;   /* mbar_nnz, rows ascending in each column */
  mbd_node *mbar;     /* mbar_nnz */
  mbd_node *fbar;     /* nq */
  mbd_node *D;        /* ncomp*nq */
  mbd_node *D2;       /* ncomp */
  mbd_node kin, pot;
} cmp_tmt;

/* M̄, f̄, D, D2 and the energies from the mass coordinates, the force
 * elements and the constraint functions gc (e's fbar, D, D2 allocated by
 * the caller; the M̄ pattern and values allocated here). */
int cmp_compile_tmt(compiler *c, const mbd_node *gc, cmp_tmt *e);
/* A contact mode's coordinates q = q(q_I): the independent ones qi (ni,
 * their rate VARs qdi), the dependent ones qdep (nd), and the substitution
 * q_D → G(q_I), q̇_D → Ġ (ns pairs from → to). */
typedef struct {
  int ni, nd;
  const int *qi, *qdep;
  const mbd_node *qdi;
  size_t ns;
  const mbd_node *from, *to;
} cmp_reduction;

/* The TMT assembly directly in q_I (reduce.c): the mass coordinates and the
 * force elements at q = q(q_I) first, then T_I = ∂x/∂q_I, h its convective
 * accelerations, M_r = T_Iᵀ M T_I (Mr: lower triangle, row by row),
 * f_r = T_Iᵀ (f − M h) + the force elements' (fr: ni); and the dependent rows
 * of M̄ q̈ − f̄ = LA q̈_I + Lb (LA: nd × ni row-major, Lb: nd). */
int cmp_tmt_reduced(compiler *c, const cmp_reduction *rd, mbd_node *Mr, mbd_node *fr, mbd_node *LA, mbd_node *Lb);
/* M̄ positive definite (or made so by the contacts active in <initial>),
 * checked on the compiled dynamics tape. */
int cmp_check_mass_matrix(compiler *c);

/* ------------------------------ guards, fails, section, initial (events.c) */

int cmp_compile_events(compiler *c, mbd_node **guards, mbd_node **fails);
int cmp_compile_section(compiler *c);
/* init_out: 2 nq expressions of the initial state (q, then qd). */
int cmp_compile_initial(compiler *c, mbd_node *init_out);

/* ------------------------------------------------------ tapes (tapes.c) */

/* All the model's tapes and their layouts (m->dyn, m->aux, the drawing),
 * from the TMT quantities e (its M̄ pattern moves to the model), the
 * constraint functions gc, the guards, fails and the initial state. */
int cmp_compile_tapes(compiler *c, cmp_tmt *e, const mbd_node *gc, const mbd_node *guards,
                      const mbd_node *fails, const mbd_node *init);

/* ------------------------------------- reduced equations (reduce.c) */

/* Unless $MBD_REDUCE=0: the reduced equations of every contact mode that
 * qualifies (model.h, mbd_reduced) into m->red, from the TMT quantities e
 * (after cmp_compile_tapes: the M̄ pattern is the model's) and the
 * constraint functions gc.  Modes that do not qualify are left out
 * silently; MBD_OK, or an error (out of memory, a tape refused,
 * $MBD_REDUCE neither unset, 0 nor 1). */
int cmp_compile_reduced(compiler *c, const cmp_tmt *e, const mbd_node *gc);

#endif
