/* libmbd/sym/sym_internal.h — graph layout and helpers shared by sym.c and
 * diff.c.  Not installed; other modules use only sym.h. */
#ifndef MBD_SYM_SYM_INTERNAL_H
#define MBD_SYM_SYM_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "libmbd/sym/sym.h"

/* One node.  Operands always have smaller ids than their user (a node is
 * created after its operands), so id order is a topological order.  `mask`
 * is a 64-bit Bloom set of the variables the node depends on (bit
 * index % 64): a clear bit proves independence, which prunes diff, subst and
 * depends to the part of the cone that matters. */
typedef struct sym_node {
  double value;       /* CONST: the value (never -0.0); else 0.0 */
  uint64_t mask;      /* variables reachable from this node (Bloom) */
  int32_t arg[3];     /* operands; unused = -1; VAR: arg[0] = var index */
  int32_t op;         /* mbd_sym_op */
} sym_node;

/* Open-addressing map uint64 -> int32 (key UINT64_MAX is reserved). */
typedef struct sym_map {
  uint64_t *keys;
  int32_t *vals;
  size_t cap, len;    /* cap: 0 or a power of two */
} sym_map;

/* Growable int32 array (explicit traversal stacks, node lists). */
typedef struct sym_vec {
  int32_t *a;
  size_t n, cap;
} sym_vec;

struct mbd_sym {
  sym_node *nodes;
  size_t n_nodes, cap_nodes, max_nodes;
  int32_t *tab;               /* hash-consing table of node ids, -1 empty */
  size_t tab_cap;             /* power of two, load <= 1/2 */
  char **var_names;           /* var index -> owned name */
  int32_t *var_nodes;         /* var index -> node id */
  int n_vars, cap_vars;
  int32_t *name_tab;          /* name hash table of var indices, -1 empty */
  size_t name_cap;
  sym_map memo;               /* diff memo: (node << 32 | var node) -> node */
  int status;                 /* sticky error, MBD_OK when healthy */
  char msg[MBD_ERR_MSG_SIZE];
};

/* Record a sticky error (the first one wins); returns MBD_NODE_ERR. */
mbd_node sym_fail(mbd_sym *g, int code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

int32_t sym_map_get(const sym_map *m, uint64_t key);     /* -1 if absent */
int sym_map_put(sym_map *m, uint64_t key, int32_t val);  /* MBD_OK / ENOMEM */
void sym_map_free(sym_map *m);

int sym_vec_grow(sym_vec *v);                            /* MBD_OK / ENOMEM */
static inline int sym_vec_push(sym_vec *v, int32_t x)
{
  if (v->n == v->cap && sym_vec_grow(v) != 0) return -1;
  v->a[v->n++] = x;
  return 0;
}
void sym_vec_free(sym_vec *v);

/* Test hook: lower the node limit (default MBD_SYM_MAX_NODES) so the
 * MBD_ELIMIT path can be exercised without building 16M nodes. */
void mbd_sym_set_node_limit(mbd_sym *g, size_t max_nodes);

#endif
