/* libmbd/compile/compiler.h — the compiler's shared state and the
 * functions its files share (prefix cmp_).  Not installed: private to
 * libmbd/compile.  mbd_compile (compile.c) drives the passes in order:
 * parameters (params.c), coordinates and their names (names.c), body frames
 * and the joint chain (kinematics.c), contacts (contacts.c), the TMT
 * equations and the mass check (tmt.c), events, section and initial state
 * (events.c), and last the tapes. */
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

  mbd_node *q, *qd, *anchor;   /* VAR nodes */
  mbd_node *pvar;              /* leaf parameter VAR nodes (np) */
  int allow_state;             /* may expressions refer to q and qd? */
  double *defvals;             /* variable values for eval_many (n_defvals) */
  int n_defvals;

  name_entry *names;
  size_t n_names;
  int *name_tab;               /* hash index of names (name_cap slots) */
  size_t name_cap;

  /* per body frame */
  mbd_node *ox, *oy, *th;
  /* mass coordinates x_k(q) and their masses */
  size_t nx, cap_x;
  mbd_node *x, *mx;
  int *x_kind;                 /* 0 = along slope, 1 = normal, 2 = angle */
  int *x_body;                 /* the body whose frame x_k is in */
  /* per constraint component: the body whose frame it is in, or -1 for a
   * stop, whose function depends on the coordinate gc_q alone */
  int *gc_body, *gc_q;
  /* drawing: point-mass/CoM positions with their body, contact centres */
  size_t ndm, cap_dm;
  mbd_node *dm;                /* 2 per mass: x, y */
  int *dm_body;
  double *dm_mass;
  mbd_node *dc;                /* 3 per contact: x, y, r */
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
void cmp_name_insert(compiler *c, const char *name, int kind, int index);
int cmp_add_name(compiler *c, const char *name, int kind, int index, const mbd_loc *loc);
int cmp_parse(compiler *c, const char *text, const mbd_loc *loc, const char *attr, mbd_node *out);
int cmp_eval_many(compiler *c, size_t n, const mbd_node *roots, double *out);
int cmp_eval_default(compiler *c, mbd_node n, double *v);

/* ------------------------------------------------- parameters (params.c) */

int cmp_compile_params(compiler *c);

#endif
