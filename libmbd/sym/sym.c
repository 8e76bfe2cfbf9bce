/* libmbd/sym/sym.c — hash-consed expression graph: construction with
 * simplification, inspection, reference evaluation, size and substitution.
 *
 * Every traversal is iterative (explicit stacks), so chains of any depth
 * work.  Simplifications are applied in the constructors; existing nodes are
 * therefore always in simplified form, which keeps the rewrite rules below
 * terminating (each rule only produces nodes no larger than its input). */
#include "libmbd/sym/sym.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "libmbd/sym/sym_internal.h"
#include "libmbd/util/alloc.h"

#define NOFOLD (-2)   /* internal: "constant folding not possible" */

/* ---- operator table ---- */

static const int op_arity[MBD_OP_COUNT] = {
#define MBD_X_OP(name, arity, text) arity,
  MBD_SYM_OPS(MBD_X_OP)
#undef MBD_X_OP
};

static const char *const op_text[MBD_OP_COUNT] = {
#define MBD_X_OP(name, arity, text) text,
  MBD_SYM_OPS(MBD_X_OP)
#undef MBD_X_OP
};

int mbd_sym_op_arity(enum mbd_sym_op op)
{
  return (unsigned)op < MBD_OP_COUNT ? op_arity[op] : -1;
}

const char *mbd_sym_op_text(enum mbd_sym_op op)
{
  return (unsigned)op < MBD_OP_COUNT ? op_text[op] : NULL;
}

/* ---- small utilities ---- */

static uint64_t mix64(uint64_t h)
{
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdULL;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ULL;
  h ^= h >> 33;
  return h;
}

static uint64_t dbits(double v)
{
  uint64_t b;
  memcpy(&b, &v, sizeof b);
  return b;
}

mbd_node sym_fail(mbd_sym *g, int code, const char *fmt, ...)
{
  if (g->status == MBD_OK) {
    va_list ap;
    g->status = code;
    va_start(ap, fmt);
    vsnprintf(g->msg, sizeof g->msg, fmt, ap);
    va_end(ap);
  }
  return MBD_NODE_ERR;
}

int sym_vec_grow(sym_vec *v)
{
  size_t cap = v->cap ? 2 * v->cap : 64;
  int32_t *a = mbd_realloc(v->a, cap * sizeof *a);
  if (!a) return MBD_ENOMEM;
  v->a = a;
  v->cap = cap;
  return MBD_OK;
}

void sym_vec_free(sym_vec *v)
{
  mbd_free(v->a);
  v->a = NULL;
  v->n = v->cap = 0;
}

int32_t sym_map_get(const sym_map *m, uint64_t key)
{
  size_t mask, i;
  if (m->cap == 0) return -1;
  mask = m->cap - 1;
  for (i = (size_t)mix64(key) & mask;; i = (i + 1) & mask) {
    if (m->keys[i] == key) return m->vals[i];
    if (m->keys[i] == UINT64_MAX) return -1;
  }
}

static void map_insert(uint64_t *keys, int32_t *vals, size_t cap, uint64_t key,
                       int32_t val)
{
  size_t mask = cap - 1, i;
  for (i = (size_t)mix64(key) & mask; keys[i] != UINT64_MAX && keys[i] != key;
       i = (i + 1) & mask)
    ;
  keys[i] = key;
  vals[i] = val;
}

int sym_map_put(sym_map *m, uint64_t key, int32_t val)
{
  if (2 * (m->len + 1) > m->cap) {
    size_t cap = m->cap ? 2 * m->cap : 64, i;
    uint64_t *keys = mbd_malloc(cap * sizeof *keys);
    int32_t *vals = mbd_malloc(cap * sizeof *vals);
    if (!keys || !vals) {
      mbd_free(keys);
      mbd_free(vals);
      return MBD_ENOMEM;
    }
    memset(keys, 0xff, cap * sizeof *keys);
    for (i = 0; i < m->cap; i++)
      if (m->keys[i] != UINT64_MAX)
        map_insert(keys, vals, cap, m->keys[i], m->vals[i]);
    mbd_free(m->keys);
    mbd_free(m->vals);
    m->keys = keys;
    m->vals = vals;
    m->cap = cap;
  }
  {
    size_t mask = m->cap - 1, i;
    for (i = (size_t)mix64(key) & mask; m->keys[i] != UINT64_MAX;
         i = (i + 1) & mask)
      if (m->keys[i] == key) {
        m->vals[i] = val;
        return MBD_OK;
      }
    m->keys[i] = key;
    m->vals[i] = val;
    m->len++;
  }
  return MBD_OK;
}

void sym_map_free(sym_map *m)
{
  mbd_free(m->keys);
  mbd_free(m->vals);
  m->keys = NULL;
  m->vals = NULL;
  m->cap = m->len = 0;
}

/* ---- graph lifetime ---- */

#define INIT_NODES 256
#define INIT_TAB 512
#define INIT_NAMES 64

mbd_sym *mbd_sym_alloc(void)
{
  mbd_sym *g = mbd_calloc(1, sizeof *g);
  if (!g) return NULL;
  g->nodes = mbd_malloc(INIT_NODES * sizeof *g->nodes);
  g->tab = mbd_malloc(INIT_TAB * sizeof *g->tab);
  g->name_tab = mbd_malloc(INIT_NAMES * sizeof *g->name_tab);
  if (!g->nodes || !g->tab || !g->name_tab) {
    mbd_sym_free(g);
    return NULL;
  }
  memset(g->tab, 0xff, INIT_TAB * sizeof *g->tab);
  memset(g->name_tab, 0xff, INIT_NAMES * sizeof *g->name_tab);
  g->cap_nodes = INIT_NODES;
  g->tab_cap = INIT_TAB;
  g->name_cap = INIT_NAMES;
  g->max_nodes = MBD_SYM_MAX_NODES;
  return g;
}

void mbd_sym_free(mbd_sym *g)
{
  int i;
  if (!g) return;
  for (i = 0; i < g->n_vars; i++) mbd_free(g->var_names[i]);
  mbd_free(g->var_names);
  mbd_free(g->var_nodes);
  mbd_free(g->name_tab);
  mbd_free(g->tab);
  mbd_free(g->nodes);
  sym_map_free(&g->memo);
  mbd_free(g);
}

void mbd_sym_set_node_limit(mbd_sym *g, size_t max_nodes)
{
  if (g) g->max_nodes = max_nodes < MBD_SYM_MAX_NODES ? max_nodes : MBD_SYM_MAX_NODES;
}

int mbd_sym_status(const mbd_sym *g, mbd_err *err)
{
  if (!g) return mbd_err_set(err, MBD_EINVAL, "sym: NULL graph");
  if (g->status == MBD_OK) {
    mbd_err_clear(err);
    return MBD_OK;
  }
  return mbd_err_set(err, g->status, "%s", g->msg);
}

/* ---- hash-consing ---- */

static uint64_t node_hash(int32_t op, int32_t a, int32_t b, int32_t c,
                          uint64_t vb)
{
  uint64_t h = ((uint64_t)(uint32_t)a << 32) | (uint32_t)b;
  return mix64(h ^ mix64((((uint64_t)(uint32_t)c << 8) | (uint64_t)op) ^ vb));
}

static int tab_grow(mbd_sym *g)
{
  size_t cap = 2 * g->tab_cap, mask = cap - 1, k;
  int32_t *tab = mbd_malloc(cap * sizeof *tab);
  if (!tab) return MBD_ENOMEM;
  memset(tab, 0xff, cap * sizeof *tab);
  for (k = 0; k < g->n_nodes; k++) {
    const sym_node *n = &g->nodes[k];
    size_t i = (size_t)node_hash(n->op, n->arg[0], n->arg[1], n->arg[2],
                                 dbits(n->value)) & mask;
    while (tab[i] >= 0) i = (i + 1) & mask;
    tab[i] = (int32_t)k;
  }
  mbd_free(g->tab);
  g->tab = tab;
  g->tab_cap = cap;
  return MBD_OK;
}

/* Find or create the node; operands must be valid and already canonical. */
static mbd_node make(mbd_sym *g, int32_t op, int32_t a, int32_t b, int32_t c,
                     double value)
{
  uint64_t vb = dbits(value), h = node_hash(op, a, b, c, vb);
  size_t mask = g->tab_cap - 1, i;
  sym_node *n;
  int32_t id;
  for (i = (size_t)h & mask; (id = g->tab[i]) >= 0; i = (i + 1) & mask) {
    const sym_node *m = &g->nodes[id];
    if (m->op == op && m->arg[0] == a && m->arg[1] == b && m->arg[2] == c &&
        dbits(m->value) == vb)
      return id;
  }
  if (g->n_nodes >= g->max_nodes)
    return sym_fail(g, MBD_ELIMIT, "sym: more than %zu expression nodes",
                    g->max_nodes);
  if (g->n_nodes == g->cap_nodes) {
    size_t cap = 2 * g->cap_nodes;
    sym_node *nodes = mbd_realloc(g->nodes, cap * sizeof *nodes);
    if (!nodes)
      return sym_fail(g, MBD_ENOMEM, "sym: out of memory growing the graph to "
                      "%zu nodes", cap);
    g->nodes = nodes;
    g->cap_nodes = cap;
  }
  if (2 * (g->n_nodes + 1) > g->tab_cap) {
    if (tab_grow(g) != MBD_OK)
      return sym_fail(g, MBD_ENOMEM, "sym: out of memory growing the node "
                      "table to %zu slots", 2 * g->tab_cap);
    mask = g->tab_cap - 1;
    for (i = (size_t)h & mask; g->tab[i] >= 0; i = (i + 1) & mask)
      ;
  }
  id = (int32_t)g->n_nodes++;
  n = &g->nodes[id];
  n->op = op;
  n->arg[0] = a;
  n->arg[1] = b;
  n->arg[2] = c;
  n->value = value;
  if (op == MBD_OP_VAR)
    n->mask = (uint64_t)1 << (a & 63);
  else
    n->mask = (a >= 0 ? g->nodes[a].mask : 0) | (b >= 0 ? g->nodes[b].mask : 0) |
              (c >= 0 ? g->nodes[c].mask : 0);
  g->tab[i] = id;
  return id;
}

/* ---- evaluation of one operator (shared by folding and eval) ---- */

static double apply(int op, double x, double y, double z)
{
  switch (op) {
  case MBD_OP_ADD: return x + y;
  case MBD_OP_SUB: return x - y;
  case MBD_OP_MUL: return x * y;
  case MBD_OP_DIV: return x / y;
  case MBD_OP_NEG: return -x;
  case MBD_OP_POW: return pow(x, y);
  case MBD_OP_SIN: return sin(x);
  case MBD_OP_COS: return cos(x);
  case MBD_OP_TAN: return tan(x);
  case MBD_OP_EXP: return exp(x);
  case MBD_OP_LOG: return log(x);
  case MBD_OP_SQRT: return sqrt(x);
  case MBD_OP_ATAN2: return atan2(x, y);
  case MBD_OP_ABS: return fabs(x);
  case MBD_OP_LT: return mbd_sym_eval_lt(x, y);
  case MBD_OP_LE: return mbd_sym_eval_le(x, y);
  case MBD_OP_GT: return mbd_sym_eval_gt(x, y);
  case MBD_OP_GE: return mbd_sym_eval_ge(x, y);
  case MBD_OP_EQ: return mbd_sym_eval_eq(x, y);
  case MBD_OP_NE: return mbd_sym_eval_ne(x, y);
  case MBD_OP_AND: return mbd_sym_eval_and(x, y);
  case MBD_OP_OR: return mbd_sym_eval_or(x, y);
  case MBD_OP_NOT: return mbd_sym_eval_not(x);
  case MBD_OP_IF: return mbd_sym_eval_if(x, y, z);
  }
  return NAN;
}

/* ---- simplifying constructors (internal: operands valid or ERR) ---- */

static int32_t OP(const mbd_sym *g, mbd_node n) { return g->nodes[n].op; }
static mbd_node ARG(const mbd_sym *g, mbd_node n, int i) { return g->nodes[n].arg[i]; }

static int isc(const mbd_sym *g, mbd_node n, double *v)
{
  if (g->nodes[n].op != MBD_OP_CONST) return 0;
  *v = g->nodes[n].value;
  return 1;
}

/* A node whose value is always 0 or 1, or NaN where an operand is NaN. */
static int is_bool(const mbd_sym *g, mbd_node n)
{
  int32_t op = OP(g, n);
  if (op >= MBD_OP_LT && op <= MBD_OP_NOT) return 1;
  return op == MBD_OP_CONST && (g->nodes[n].value == 0.0 || g->nodes[n].value == 1.0);
}

/* n = c op e with a constant operand c (either side): *w = c, *e = other. */
static int const_side(const mbd_sym *g, mbd_node n, int32_t op, double *w,
                      mbd_node *e)
{
  if (OP(g, n) != op) return 0;
  if (isc(g, ARG(g, n, 0), w)) {
    *e = ARG(g, n, 1);
    return 1;
  }
  if (isc(g, ARG(g, n, 1), w)) {
    *e = ARG(g, n, 0);
    return 1;
  }
  return 0;
}

static mbd_node k_const(mbd_sym *g, double v)
{
  if (!isfinite(v))
    return sym_fail(g, MBD_EDOMAIN, "sym: non-finite constant %g", v);
  if (v == 0.0) v = 0.0;   /* one zero: -0.0 and 0.0 are the same node */
  return make(g, MBD_OP_CONST, -1, -1, -1, v);
}

/* Fold an all-constant operation when the result is finite; otherwise the
 * node is built unfolded so that evaluation reports the NaN/Inf. */
static mbd_node fold(mbd_sym *g, int op, double x, double y, double z)
{
  double r = apply(op, x, y, z);
  return isfinite(r) ? k_const(g, r) : NOFOLD;
}

static mbd_node make2c(mbd_sym *g, int32_t op, mbd_node a, mbd_node b)
{
  return a <= b ? make(g, op, a, b, -1, 0.0) : make(g, op, b, a, -1, 0.0);
}

static mbd_node k_neg(mbd_sym *g, mbd_node a);
static mbd_node k_sub(mbd_sym *g, mbd_node a, mbd_node b);
static mbd_node k_mul(mbd_sym *g, mbd_node a, mbd_node b);

static mbd_node k_add(mbd_sym *g, mbd_node a, mbd_node b)
{
  double x = 0, y = 0, w;
  mbd_node e;
  int ca, cb;
  if (a < 0 || b < 0) return MBD_NODE_ERR;
  ca = isc(g, a, &x);
  cb = isc(g, b, &y);
  if (ca && cb) {
    mbd_node r = fold(g, MBD_OP_ADD, x, y, 0);
    if (r != NOFOLD) return r;
  }
  if (ca && x == 0.0) return b;
  if (cb && y == 0.0) return a;
  if (OP(g, b) == MBD_OP_NEG) return k_sub(g, a, ARG(g, b, 0));
  if (OP(g, a) == MBD_OP_NEG) return k_sub(g, b, ARG(g, a, 0));
  /* c1 + (c2 + e) -> (c1 + c2) + e */
  if (ca && const_side(g, b, MBD_OP_ADD, &w, &e) && isfinite(x + w))
    return k_add(g, k_const(g, x + w), e);
  if (cb && const_side(g, a, MBD_OP_ADD, &w, &e) && isfinite(y + w))
    return k_add(g, k_const(g, y + w), e);
  return make2c(g, MBD_OP_ADD, a, b);
}

static mbd_node k_sub(mbd_sym *g, mbd_node a, mbd_node b)
{
  double x = 0, y = 0;
  int ca, cb;
  if (a < 0 || b < 0) return MBD_NODE_ERR;
  ca = isc(g, a, &x);
  cb = isc(g, b, &y);
  if (ca && cb) {
    mbd_node r = fold(g, MBD_OP_SUB, x, y, 0);
    if (r != NOFOLD) return r;
  }
  if (a == b) return k_const(g, 0.0);
  if (cb && y == 0.0) return a;
  if (ca && x == 0.0) return k_neg(g, b);
  if (OP(g, b) == MBD_OP_NEG) return k_add(g, a, ARG(g, b, 0));
  if (OP(g, a) == MBD_OP_NEG) return k_neg(g, k_add(g, ARG(g, a, 0), b));
  return make(g, MBD_OP_SUB, a, b, -1, 0.0);
}

static mbd_node k_neg(mbd_sym *g, mbd_node a)
{
  double x;
  mbd_node e;
  int32_t op;
  if (a < 0) return MBD_NODE_ERR;
  if (isc(g, a, &x)) return k_const(g, -x);
  op = OP(g, a);
  if (op == MBD_OP_NEG) return ARG(g, a, 0);
  if (op == MBD_OP_SUB) return k_sub(g, ARG(g, a, 1), ARG(g, a, 0));
  if (const_side(g, a, MBD_OP_MUL, &x, &e))   /* -(c*e) -> (-c)*e */
    return k_mul(g, k_const(g, -x), e);
  return make(g, MBD_OP_NEG, a, -1, -1, 0.0);
}

static mbd_node k_mul(mbd_sym *g, mbd_node a, mbd_node b)
{
  double x = 0, y = 0, w;
  mbd_node e;
  int ca, cb;
  if (a < 0 || b < 0) return MBD_NODE_ERR;
  ca = isc(g, a, &x);
  cb = isc(g, b, &y);
  if (ca && cb) {
    mbd_node r = fold(g, MBD_OP_MUL, x, y, 0);
    if (r != NOFOLD) return r;
  }
  if ((ca && x == 0.0) || (cb && y == 0.0)) return k_const(g, 0.0);
  if (ca && x == 1.0) return b;
  if (cb && y == 1.0) return a;
  if (ca && x == -1.0) return k_neg(g, b);
  if (cb && y == -1.0) return k_neg(g, a);
  if (OP(g, a) == MBD_OP_NEG && OP(g, b) == MBD_OP_NEG)
    return k_mul(g, ARG(g, a, 0), ARG(g, b, 0));
  if (OP(g, a) == MBD_OP_NEG) return k_neg(g, k_mul(g, ARG(g, a, 0), b));
  if (OP(g, b) == MBD_OP_NEG) return k_neg(g, k_mul(g, a, ARG(g, b, 0)));
  /* c1 * (c2 * e) -> (c1 * c2) * e */
  if (ca && const_side(g, b, MBD_OP_MUL, &w, &e) && isfinite(x * w))
    return k_mul(g, k_const(g, x * w), e);
  if (cb && const_side(g, a, MBD_OP_MUL, &w, &e) && isfinite(y * w))
    return k_mul(g, k_const(g, y * w), e);
  return make2c(g, MBD_OP_MUL, a, b);
}

static mbd_node k_div(mbd_sym *g, mbd_node a, mbd_node b)
{
  double x = 0, y = 0;
  int ca, cb;
  if (a < 0 || b < 0) return MBD_NODE_ERR;
  ca = isc(g, a, &x);
  cb = isc(g, b, &y);
  if (ca && cb) {
    mbd_node r = fold(g, MBD_OP_DIV, x, y, 0);
    if (r != NOFOLD) return r;
  }
  if (cb && y == 0.0)   /* e/0 stays, so evaluation shows the Inf/NaN */
    return make(g, MBD_OP_DIV, a, b, -1, 0.0);
  if (cb && y == 1.0) return a;
  if (cb && y == -1.0) return k_neg(g, a);
  if (ca && x == 0.0) return k_const(g, 0.0);
  if (a == b) return k_const(g, 1.0);
  if (OP(g, a) == MBD_OP_NEG && OP(g, b) == MBD_OP_NEG)
    return k_div(g, ARG(g, a, 0), ARG(g, b, 0));
  if (OP(g, a) == MBD_OP_NEG) return k_neg(g, k_div(g, ARG(g, a, 0), b));
  if (OP(g, b) == MBD_OP_NEG) return k_neg(g, k_div(g, a, ARG(g, b, 0)));
  return make(g, MBD_OP_DIV, a, b, -1, 0.0);
}

static mbd_node k_pow(mbd_sym *g, mbd_node a, mbd_node b)
{
  double x = 0, y = 0;
  int ca, cb;
  if (a < 0 || b < 0) return MBD_NODE_ERR;
  ca = isc(g, a, &x);
  cb = isc(g, b, &y);
  if (ca && cb) {
    mbd_node r = fold(g, MBD_OP_POW, x, y, 0);
    if (r != NOFOLD) return r;
  }
  if (cb && y == 0.0) return k_const(g, 1.0);
  if (cb && y == 1.0) return a;
  if (ca && x == 1.0) return k_const(g, 1.0);
  return make(g, MBD_OP_POW, a, b, -1, 0.0);
}

static mbd_node k_unary(mbd_sym *g, int32_t op, mbd_node a)
{
  double x;
  if (a < 0) return MBD_NODE_ERR;
  if (op == MBD_OP_NEG) return k_neg(g, a);
  if (isc(g, a, &x)) {
    mbd_node r = fold(g, op, x, 0, 0);
    if (r != NOFOLD) return r;
  }
  switch (op) {
  case MBD_OP_SIN:
  case MBD_OP_TAN:   /* odd functions */
    if (OP(g, a) == MBD_OP_NEG) return k_neg(g, k_unary(g, op, ARG(g, a, 0)));
    break;
  case MBD_OP_COS:   /* even */
    if (OP(g, a) == MBD_OP_NEG) return k_unary(g, op, ARG(g, a, 0));
    break;
  case MBD_OP_ABS:
    if (OP(g, a) == MBD_OP_NEG) return k_unary(g, op, ARG(g, a, 0));
    if (OP(g, a) == MBD_OP_ABS) return a;
    break;
  case MBD_OP_NOT:   /* not(not e) = e only when e is already 0/1 */
    if (OP(g, a) == MBD_OP_NOT && is_bool(g, ARG(g, a, 0))) return ARG(g, a, 0);
    break;
  }
  return make(g, op, a, -1, -1, 0.0);
}

static mbd_node k_binary(mbd_sym *g, int32_t op, mbd_node a, mbd_node b)
{
  double x = 0, y = 0;
  int ca, cb;
  if (a < 0 || b < 0) return MBD_NODE_ERR;
  switch (op) {
  case MBD_OP_ADD: return k_add(g, a, b);
  case MBD_OP_SUB: return k_sub(g, a, b);
  case MBD_OP_MUL: return k_mul(g, a, b);
  case MBD_OP_DIV: return k_div(g, a, b);
  case MBD_OP_POW: return k_pow(g, a, b);
  }
  ca = isc(g, a, &x);
  cb = isc(g, b, &y);
  if (ca && cb) {
    mbd_node r = fold(g, op, x, y, 0);
    if (r != NOFOLD) return r;
  }
  /* The rewrites of comparisons and logical operators are exact for every
   * value of the non-constant operand, NaN included (constants are finite):
   * a NaN condition must stay NaN so that its consumer reports it (see
   * mbd_sym_eval_lt).  So x < x, x == x, x and 0, x or 1 are not folded to a
   * constant (each is NaN when x is), while 1 and b, 0 or b, b and b are b
   * for a b that is 0, 1 or NaN. */
  switch (op) {
  case MBD_OP_AND:
    if (ca && x != 0.0 && is_bool(g, b)) return b;
    if (cb && y != 0.0 && is_bool(g, a)) return a;
    if (a == b && is_bool(g, a)) return a;
    break;
  case MBD_OP_OR:
    if (ca && x == 0.0 && is_bool(g, b)) return b;
    if (cb && y == 0.0 && is_bool(g, a)) return a;
    if (a == b && is_bool(g, a)) return a;
    break;
  }
  if (op == MBD_OP_EQ || op == MBD_OP_NE || op == MBD_OP_AND || op == MBD_OP_OR)
    return make2c(g, op, a, b);
  return make(g, op, a, b, -1, 0.0);
}

static mbd_node k_if(mbd_sym *g, mbd_node c, mbd_node a, mbd_node b)
{
  double x;
  if (a < 0 || b < 0 || c < 0) return MBD_NODE_ERR;
  if (isc(g, c, &x)) return x != 0.0 ? a : b;
  /* if(c, a, a) is kept: it is NaN when c is (exact, as for the logicals) */
  if (OP(g, c) == MBD_OP_NOT) return k_if(g, ARG(g, c, 0), b, a);
  return make(g, MBD_OP_IF, c, a, b, 0.0);
}

/* Rebuild (with simplification) an operator node from new operands. */
static mbd_node k_build(mbd_sym *g, int32_t op, mbd_node a, mbd_node b, mbd_node c)
{
  switch (op_arity[op]) {
  case 1: return k_unary(g, op, a);
  case 2: return k_binary(g, op, a, b);
  case 3: return k_if(g, a, b, c);
  }
  return MBD_NODE_ERR;
}

/* ---- public constructors ---- */

/* 0 if n is a usable operand; otherwise MBD_NODE_ERR (sticky EINVAL for an
 * id that is neither MBD_NODE_ERR nor a node of g). */
static int check(mbd_sym *g, mbd_node n)
{
  if (n == MBD_NODE_ERR) return -1;
  if (n < 0 || (size_t)n >= g->n_nodes) {
    sym_fail(g, MBD_EINVAL, "sym: operand %ld is not a node of the graph",
             (long)n);
    return -1;
  }
  return 0;
}

mbd_node mbd_sym_const(mbd_sym *g, double value)
{
  if (!g || g->status != MBD_OK) return MBD_NODE_ERR;
  return k_const(g, value);
}

static uint64_t name_hash(const char *s, size_t len)
{
  uint64_t h = 1469598103934665603ULL;   /* FNV-1a */
  size_t i;
  for (i = 0; i < len; i++) h = (h ^ (unsigned char)s[i]) * 1099511628211ULL;
  return mix64(h);
}

static int32_t name_find(const mbd_sym *g, const char *name, size_t len, size_t *slot)
{
  size_t mask = g->name_cap - 1, i;
  int32_t k;
  for (i = (size_t)name_hash(name, len) & mask; (k = g->name_tab[i]) >= 0;
       i = (i + 1) & mask)
    if (strcmp(g->var_names[k], name) == 0) break;
  if (slot) *slot = i;
  return k;
}

static int names_grow(mbd_sym *g)
{
  size_t cap = 2 * g->name_cap, mask = cap - 1;
  int32_t *tab = mbd_malloc(cap * sizeof *tab);
  int k;
  if (!tab) return MBD_ENOMEM;
  memset(tab, 0xff, cap * sizeof *tab);
  for (k = 0; k < g->n_vars; k++) {
    const char *s = g->var_names[k];
    size_t i = (size_t)name_hash(s, strlen(s)) & mask;
    while (tab[i] >= 0) i = (i + 1) & mask;
    tab[i] = k;
  }
  mbd_free(g->name_tab);
  g->name_tab = tab;
  g->name_cap = cap;
  return MBD_OK;
}

mbd_node mbd_sym_var(mbd_sym *g, const char *name)
{
  size_t len, slot;
  int32_t k;
  char *copy;
  mbd_node n;
  if (!g || g->status != MBD_OK) return MBD_NODE_ERR;
  if (!name || !*name) return sym_fail(g, MBD_EINVAL, "sym: empty variable name");
  len = strlen(name);
  if (len - (name[len - 1] == '\'') > MBD_SYM_MAX_NAME)
    return sym_fail(g, MBD_ELIMIT, "sym: variable name of %zu bytes (limit %d, and a "
                    "trailing prime): %.32s...", len, MBD_SYM_MAX_NAME, name);
  k = name_find(g, name, len, &slot);
  if (k >= 0) return g->var_nodes[k];
  /* Reserve everything that can fail before the graph changes. */
  if (g->n_vars == g->cap_vars) {
    int cap = g->cap_vars ? 2 * g->cap_vars : 16;
    char **names = mbd_realloc(g->var_names, (size_t)cap * sizeof *names);
    int32_t *nodes;
    if (!names) goto nomem;
    g->var_names = names;
    nodes = mbd_realloc(g->var_nodes, (size_t)cap * sizeof *nodes);
    if (!nodes) goto nomem;
    g->var_nodes = nodes;
    g->cap_vars = cap;
  }
  if (2 * ((size_t)g->n_vars + 1) > g->name_cap) {
    if (names_grow(g) != MBD_OK) goto nomem;
    name_find(g, name, len, &slot);
  }
  copy = mbd_strndup(name, len);
  if (!copy) goto nomem;
  n = make(g, MBD_OP_VAR, g->n_vars, -1, -1, 0.0);
  if (n < 0) {
    mbd_free(copy);
    return MBD_NODE_ERR;
  }
  g->var_names[g->n_vars] = copy;
  g->var_nodes[g->n_vars] = n;
  g->name_tab[slot] = g->n_vars;
  g->n_vars++;
  return n;
nomem:
  return sym_fail(g, MBD_ENOMEM, "sym: out of memory adding variable %s", name);
}

mbd_node mbd_sym_make(mbd_sym *g, enum mbd_sym_op op, mbd_node a, mbd_node b, mbd_node c)
{
  mbd_node args[3];
  int i, ar;
  if (!g || g->status != MBD_OK) return MBD_NODE_ERR;
  if ((unsigned)op >= MBD_OP_COUNT || op_arity[op] == 0)
    return sym_fail(g, MBD_EINVAL, "sym: %d is not an operator with operands",
                    (int)op);
  args[0] = a;
  args[1] = b;
  args[2] = c;
  ar = op_arity[op];
  for (i = 0; i < ar; i++)
    if (check(g, args[i]) != 0) return MBD_NODE_ERR;
  return k_build(g, op, a, ar > 1 ? b : -1, ar > 2 ? c : -1);
}

mbd_node mbd_sym_add(mbd_sym *g, mbd_node a, mbd_node b)
{
  return mbd_sym_make(g, MBD_OP_ADD, a, b, MBD_NODE_ERR);
}

mbd_node mbd_sym_sub(mbd_sym *g, mbd_node a, mbd_node b)
{
  return mbd_sym_make(g, MBD_OP_SUB, a, b, MBD_NODE_ERR);
}

mbd_node mbd_sym_mul(mbd_sym *g, mbd_node a, mbd_node b)
{
  return mbd_sym_make(g, MBD_OP_MUL, a, b, MBD_NODE_ERR);
}

mbd_node mbd_sym_div(mbd_sym *g, mbd_node a, mbd_node b)
{
  return mbd_sym_make(g, MBD_OP_DIV, a, b, MBD_NODE_ERR);
}

mbd_node mbd_sym_neg(mbd_sym *g, mbd_node a)
{
  return mbd_sym_make(g, MBD_OP_NEG, a, MBD_NODE_ERR, MBD_NODE_ERR);
}

mbd_node mbd_sym_pow(mbd_sym *g, mbd_node a, mbd_node b)
{
  return mbd_sym_make(g, MBD_OP_POW, a, b, MBD_NODE_ERR);
}

mbd_node mbd_sym_unary(mbd_sym *g, enum mbd_sym_op op, mbd_node a)
{
  if (!g || g->status != MBD_OK) return MBD_NODE_ERR;
  if ((unsigned)op >= MBD_OP_COUNT || op_arity[op] != 1)
    return sym_fail(g, MBD_EINVAL, "sym: %d is not a unary operator", (int)op);
  return mbd_sym_make(g, op, a, MBD_NODE_ERR, MBD_NODE_ERR);
}

mbd_node mbd_sym_binary(mbd_sym *g, enum mbd_sym_op op, mbd_node a, mbd_node b)
{
  if (!g || g->status != MBD_OK) return MBD_NODE_ERR;
  if ((unsigned)op >= MBD_OP_COUNT || op_arity[op] != 2)
    return sym_fail(g, MBD_EINVAL, "sym: %d is not a binary operator", (int)op);
  return mbd_sym_make(g, op, a, b, MBD_NODE_ERR);
}

mbd_node mbd_sym_if(mbd_sym *g, mbd_node cond, mbd_node a, mbd_node b)
{
  return mbd_sym_make(g, MBD_OP_IF, cond, a, b);
}

/* ---- inspection ---- */

static int valid(const mbd_sym *g, mbd_node n)
{
  return g && n >= 0 && (size_t)n < g->n_nodes;
}

size_t mbd_sym_node_count(const mbd_sym *g) { return g ? g->n_nodes : 0; }

enum mbd_sym_op mbd_sym_node_op(const mbd_sym *g, mbd_node n)
{
  return valid(g, n) ? (enum mbd_sym_op)g->nodes[n].op : MBD_OP_COUNT;
}

mbd_node mbd_sym_node_arg(const mbd_sym *g, mbd_node n, int i)
{
  if (!valid(g, n) || i < 0 || i >= op_arity[g->nodes[n].op]) return MBD_NODE_ERR;
  return g->nodes[n].arg[i];
}

double mbd_sym_node_value(const mbd_sym *g, mbd_node n)
{
  return valid(g, n) && g->nodes[n].op == MBD_OP_CONST ? g->nodes[n].value : NAN;
}

int mbd_sym_is_const(const mbd_sym *g, mbd_node n, double *value)
{
  if (!valid(g, n) || g->nodes[n].op != MBD_OP_CONST) return 0;
  if (value) *value = g->nodes[n].value;
  return 1;
}

int mbd_sym_var_count(const mbd_sym *g) { return g ? g->n_vars : 0; }

int mbd_sym_var_index(const mbd_sym *g, mbd_node n)
{
  return valid(g, n) && g->nodes[n].op == MBD_OP_VAR ? g->nodes[n].arg[0] : -1;
}

mbd_node mbd_sym_var_node(const mbd_sym *g, int index)
{
  return g && index >= 0 && index < g->n_vars ? g->var_nodes[index] : MBD_NODE_ERR;
}

const char *mbd_sym_var_name(const mbd_sym *g, int index)
{
  return g && index >= 0 && index < g->n_vars ? g->var_names[index] : NULL;
}

mbd_node mbd_sym_find_var(const mbd_sym *g, const char *name)
{
  int32_t k;
  size_t len;
  if (!g || !name) return MBD_NODE_ERR;
  len = strlen(name);
  if (len == 0 || len - (name[len - 1] == '\'') > MBD_SYM_MAX_NAME) return MBD_NODE_ERR;
  k = name_find(g, name, len, NULL);
  return k >= 0 ? g->var_nodes[k] : MBD_NODE_ERR;
}

/* ---- traversals ---- */

/* Post-order (operands first) of the union of the cones of roots into
 * `order`; `pos` maps each node to its index in `order`.  Cost is
 * proportional to the cone, independent of the graph size. */
static int topo(const mbd_sym *g, size_t n, const mbd_node *roots, sym_vec *order,
                sym_map *pos)
{
  sym_vec st = {0};
  size_t r;
  int rc = MBD_OK;
  for (r = 0; r < n && rc == MBD_OK; r++) {
    if (sym_map_get(pos, (uint64_t)roots[r]) >= 0) continue;
    if (sym_vec_push(&st, roots[r])) rc = MBD_ENOMEM;
    while (st.n > 0 && rc == MBD_OK) {
      mbd_node x = st.a[st.n - 1];
      const sym_node *nd = &g->nodes[x];
      int i, ar = op_arity[nd->op], pushed = 0;
      if (sym_map_get(pos, (uint64_t)x) >= 0) {
        st.n--;
        continue;
      }
      for (i = 0; i < ar; i++)
        if (sym_map_get(pos, (uint64_t)nd->arg[i]) < 0) {
          if (sym_vec_push(&st, nd->arg[i])) {
            rc = MBD_ENOMEM;
            break;
          }
          pushed = 1;
        }
      if (pushed || rc) continue;
      if (sym_map_put(pos, (uint64_t)x, (int32_t)order->n) ||
          sym_vec_push(order, x))
        rc = MBD_ENOMEM;
      st.n--;
    }
  }
  sym_vec_free(&st);
  return rc;
}

static int roots_valid(const mbd_sym *g, size_t n, const mbd_node *roots)
{
  size_t r;
  if (!g || (n > 0 && !roots)) return 0;
  for (r = 0; r < n; r++)
    if (!valid(g, roots[r])) return 0;
  return 1;
}

/* Operands are made before the nodes that use them, so every operand's id is
 * below its user's: one sweep from the highest root down marks the cone. */
int mbd_sym_vars_used(const mbd_sym *g, size_t n, const mbd_node *roots, unsigned char *used)
{
  unsigned char *mark;
  mbd_node top = -1;
  if (!roots_valid(g, n, roots) || (g->n_vars > 0 && !used)) return MBD_EINVAL;
  memset(used, 0, (size_t)g->n_vars);
  for (size_t r = 0; r < n; r++)
    if (roots[r] > top) top = roots[r];
  if (top < 0) return MBD_OK;
  if (!(mark = mbd_calloc((size_t)top + 1, 1))) return MBD_ENOMEM;
  for (size_t r = 0; r < n; r++) mark[roots[r]] = 1;
  for (mbd_node k = top; k >= 0; k--) {
    const sym_node *nd = &g->nodes[k];
    if (!mark[k]) continue;
    if (nd->op == MBD_OP_VAR) {
      used[nd->arg[0]] = 1;
      continue;
    }
    for (int i = 0; i < op_arity[nd->op]; i++) mark[nd->arg[i]] = 1;
  }
  mbd_free(mark);
  return MBD_OK;
}

int mbd_sym_depends(const mbd_sym *g, mbd_node n, mbd_node v)
{
  uint64_t bit;
  sym_vec st = {0};
  sym_map seen = {0};
  int found = 0;
  if (!valid(g, n) || !valid(g, v) || g->nodes[v].op != MBD_OP_VAR) return 0;
  bit = g->nodes[v].mask;
  if (!(g->nodes[n].mask & bit)) return 0;
  if (n == v) return 1;
  /* The Bloom bit may be shared with other variables: search the cone,
   * entering only operands whose mask has the bit. */
  if (sym_vec_push(&st, n) || sym_map_put(&seen, (uint64_t)n, 1)) goto nomem;
  while (st.n > 0 && !found) {
    const sym_node *nd = &g->nodes[st.a[--st.n]];
    int i, ar = op_arity[nd->op];
    for (i = 0; i < ar; i++) {
      mbd_node c = nd->arg[i];
      if (c == v) {
        found = 1;
        break;
      }
      if (!(g->nodes[c].mask & bit) || sym_map_get(&seen, (uint64_t)c) >= 0)
        continue;
      if (sym_map_put(&seen, (uint64_t)c, 1) || sym_vec_push(&st, c)) goto nomem;
    }
  }
  sym_vec_free(&st);
  sym_map_free(&seen);
  return found;
nomem:
  sym_vec_free(&st);
  sym_map_free(&seen);
  return MBD_ENOMEM;
}

int mbd_sym_size(const mbd_sym *g, size_t n, const mbd_node *roots, size_t *dag,
                 double *tree)
{
  sym_vec order = {0};
  sym_map pos = {0};
  double *t = NULL, total = 0.0;
  size_t k, r;
  int rc;
  if (!roots_valid(g, n, roots)) return MBD_EINVAL;
  rc = topo(g, n, roots, &order, &pos);
  if (rc == MBD_OK && order.n > 0 && !(t = mbd_malloc(order.n * sizeof *t)))
    rc = MBD_ENOMEM;
  if (rc == MBD_OK) {
    for (k = 0; k < order.n; k++) {
      const sym_node *nd = &g->nodes[order.a[k]];
      int i, ar = op_arity[nd->op];
      double s = 1.0;
      for (i = 0; i < ar; i++) s += t[sym_map_get(&pos, (uint64_t)nd->arg[i])];
      t[k] = s < 1e300 ? s : 1e300;
    }
    for (r = 0; r < n; r++) {
      total += t[sym_map_get(&pos, (uint64_t)roots[r])];
      if (total > 1e300) total = 1e300;
    }
    if (dag) *dag = order.n;
    if (tree) *tree = total;
  }
  mbd_free(t);
  sym_vec_free(&order);
  sym_map_free(&pos);
  return rc;
}

int mbd_sym_eval(const mbd_sym *g, size_t n, const mbd_node *roots,
                 const double *vars, double *out)
{
  sym_vec order = {0};
  sym_map pos = {0};
  double *val = NULL;
  size_t k, r;
  int rc;
  if (!roots_valid(g, n, roots) || (n > 0 && !out)) return MBD_EINVAL;
  rc = topo(g, n, roots, &order, &pos);
  if (rc == MBD_OK && order.n > 0 && !(val = mbd_malloc(order.n * sizeof *val)))
    rc = MBD_ENOMEM;
  for (k = 0; rc == MBD_OK && k < order.n; k++) {
    const sym_node *nd = &g->nodes[order.a[k]];
    double x[3] = {0.0, 0.0, 0.0};
    int i, ar = op_arity[nd->op];
    for (i = 0; i < ar; i++) x[i] = val[sym_map_get(&pos, (uint64_t)nd->arg[i])];
    if (nd->op == MBD_OP_CONST)
      val[k] = nd->value;
    else if (nd->op == MBD_OP_VAR) {
      if (!vars) rc = MBD_EINVAL;
      else val[k] = vars[nd->arg[0]];
    } else
      val[k] = apply(nd->op, x[0], x[1], x[2]);
  }
  for (r = 0; rc == MBD_OK && r < n; r++)
    out[r] = val[sym_map_get(&pos, (uint64_t)roots[r])];
  mbd_free(val);
  sym_vec_free(&order);
  sym_map_free(&pos);
  return rc;
}

mbd_node mbd_sym_subst(mbd_sym *g, mbd_node f, size_t n, const mbd_node *from,
                       const mbd_node *to)
{
  sym_map done = {0};
  sym_vec st = {0};
  uint64_t fmask = 0;
  size_t i;
  mbd_node res = MBD_NODE_ERR;
  if (!g || g->status != MBD_OK || check(g, f) != 0) return MBD_NODE_ERR;
  if (n > 0 && (!from || !to))
    return sym_fail(g, MBD_EINVAL, "sym: subst with NULL arrays");
  for (i = 0; i < n; i++) {
    if (check(g, from[i]) != 0 || check(g, to[i]) != 0) return MBD_NODE_ERR;
    if (g->nodes[from[i]].op != MBD_OP_VAR)
      return sym_fail(g, MBD_EINVAL, "sym: subst of node %ld, not a variable",
                      (long)from[i]);
    fmask |= g->nodes[from[i]].mask;
  }
  if (!(g->nodes[f].mask & fmask)) return f;
  for (i = 0; i < n; i++)   /* the first pair for a variable wins */
    if (sym_map_get(&done, (uint64_t)from[i]) < 0 &&
        sym_map_put(&done, (uint64_t)from[i], to[i]))
      goto nomem;
  if (sym_vec_push(&st, f)) goto nomem;
  while (st.n > 0) {
    mbd_node x = st.a[st.n - 1], na[3] = {-1, -1, -1}, r;
    sym_node nd = g->nodes[x];   /* copy: constructors may move the array */
    int k, ar = op_arity[nd.op], pushed = 0, changed = 0;
    if (sym_map_get(&done, (uint64_t)x) >= 0) {
      st.n--;
      continue;
    }
    for (k = 0; k < ar; k++) {
      mbd_node c = nd.arg[k];
      if ((g->nodes[c].mask & fmask) && sym_map_get(&done, (uint64_t)c) < 0) {
        if (sym_vec_push(&st, c)) goto nomem;
        pushed = 1;
      }
    }
    if (pushed) continue;
    for (k = 0; k < ar; k++) {
      mbd_node c = nd.arg[k];
      na[k] = (g->nodes[c].mask & fmask) ? sym_map_get(&done, (uint64_t)c) : c;
      changed |= na[k] != c;
    }
    r = changed ? k_build(g, nd.op, na[0], na[1], na[2]) : x;
    if (r < 0) goto out;
    if (sym_map_put(&done, (uint64_t)x, r)) goto nomem;
    st.n--;
  }
  res = sym_map_get(&done, (uint64_t)f);
  goto out;
nomem:
  res = sym_fail(g, MBD_ENOMEM, "sym: out of memory in substitution");
out:
  sym_map_free(&done);
  sym_vec_free(&st);
  return res;
}
