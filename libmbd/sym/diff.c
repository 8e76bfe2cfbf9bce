/* libmbd/sym/diff.c — symbolic differentiation, memoised per (node, var).
 *
 * The memo lives in the graph, so the Jacobian of a large model (every
 * equation against every coordinate) and higher derivatives reuse all the
 * derivatives of shared subexpressions.  The traversal uses an explicit
 * stack, and a node whose variable mask excludes v gets derivative 0 without
 * being visited. */
#include "libmbd/sym/sym.h"

#include "libmbd/sym/sym_internal.h"

static uint64_t memo_key(mbd_node f, mbd_node v)
{
  return ((uint64_t)(uint32_t)f << 32) | (uint32_t)v;
}

/* Operands whose derivatives a node needs: [first, first + count). */
static void needed(int32_t op, int *first, int *count)
{
  *first = 0;
  if (op == MBD_OP_IF) {
    *first = 1;
    *count = 2;
  } else if (op >= MBD_OP_LT && op <= MBD_OP_NOT)
    *count = 0;   /* piecewise constant */
  else
    *count = mbd_sym_op_arity((enum mbd_sym_op)op);
}

/* Derivative of an operand: 0 when it provably does not depend on v, else
 * the memo entry (present: operands are finished before their users). */
static mbd_node dget(mbd_sym *g, mbd_node c, mbd_node v)
{
  if (!(g->nodes[c].mask & g->nodes[v].mask)) return mbd_sym_const(g, 0.0);
  return sym_map_get(&g->memo, memo_key(c, v));
}

/* The rule for one node whose operands' derivatives are known. */
static mbd_node rule(mbd_sym *g, mbd_node x, mbd_node v)
{
  const sym_node nd = g->nodes[x];   /* copy: constructors move the array */
  mbd_node a = nd.arg[0], b = nd.arg[1], da = MBD_NODE_ERR, db = MBD_NODE_ERR;
  int first, count;
  double n;
  needed(nd.op, &first, &count);
  if (count > 0) da = dget(g, nd.arg[first], v);
  if (count > 1) db = dget(g, nd.arg[first + 1], v);
  switch (nd.op) {
  case MBD_OP_VAR:
    return mbd_sym_const(g, x == v ? 1.0 : 0.0);
  case MBD_OP_ADD:
    return mbd_sym_add(g, da, db);
  case MBD_OP_SUB:
    return mbd_sym_sub(g, da, db);
  case MBD_OP_NEG:
    return mbd_sym_neg(g, da);
  case MBD_OP_MUL:
    return mbd_sym_add(g, mbd_sym_mul(g, da, b), mbd_sym_mul(g, a, db));
  case MBD_OP_DIV:   /* (a/b)' = (a' - (a/b) b') / b */
    return mbd_sym_div(g, mbd_sym_sub(g, da, mbd_sym_mul(g, x, db)), b);
  case MBD_OP_POW:
    if (mbd_sym_is_const(g, b, &n))   /* n a^(n-1) a' */
      return mbd_sym_mul(g, mbd_sym_mul(g, b, mbd_sym_pow(g, a, mbd_sym_const(g, n - 1.0))),
                         da);
    if (mbd_sym_is_const(g, db, &n) && n == 0.0)   /* b a^(b-1) a': no log(a) */
      return mbd_sym_mul(g, mbd_sym_mul(g, b, mbd_sym_pow(g, a, mbd_sym_sub(g, b, mbd_sym_const(g, 1.0)))),
                         da);
    /* a^b (b' log a + b a'/a) */
    return mbd_sym_mul(g, x, mbd_sym_add(g, mbd_sym_mul(g, db, mbd_sym_unary(g, MBD_OP_LOG, a)),
                                         mbd_sym_div(g, mbd_sym_mul(g, b, da), a)));
  case MBD_OP_SIN:
    return mbd_sym_mul(g, mbd_sym_unary(g, MBD_OP_COS, a), da);
  case MBD_OP_COS:
    return mbd_sym_neg(g, mbd_sym_mul(g, mbd_sym_unary(g, MBD_OP_SIN, a), da));
  case MBD_OP_TAN:   /* a' (1 + tan^2 a) */
    return mbd_sym_mul(g, da, mbd_sym_add(g, mbd_sym_const(g, 1.0), mbd_sym_mul(g, x, x)));
  case MBD_OP_EXP:
    return mbd_sym_mul(g, x, da);
  case MBD_OP_LOG:
    return mbd_sym_div(g, da, a);
  case MBD_OP_SQRT:
    return mbd_sym_div(g, da, mbd_sym_mul(g, mbd_sym_const(g, 2.0), x));
  case MBD_OP_ATAN2:   /* atan2(a, b)' = (b a' - a b') / (a^2 + b^2) */
    return mbd_sym_div(g, mbd_sym_sub(g, mbd_sym_mul(g, b, da), mbd_sym_mul(g, a, db)),
                       mbd_sym_add(g, mbd_sym_mul(g, a, a), mbd_sym_mul(g, b, b)));
  case MBD_OP_ABS:
    return mbd_sym_if(g, mbd_sym_binary(g, MBD_OP_LT, a, mbd_sym_const(g, 0.0)),
                      mbd_sym_neg(g, da), da);
  case MBD_OP_IF:
    return mbd_sym_if(g, a, da, db);
  }
  return mbd_sym_const(g, 0.0);   /* CONST, comparisons, logicals */
}

mbd_node mbd_sym_diff(mbd_sym *g, mbd_node f, mbd_node v)
{
  sym_vec st = {0};
  mbd_node res;
  if (!g || g->status != MBD_OK || f == MBD_NODE_ERR || v == MBD_NODE_ERR)
    return MBD_NODE_ERR;
  if (f < 0 || (size_t)f >= g->n_nodes || v < 0 || (size_t)v >= g->n_nodes)
    return sym_fail(g, MBD_EINVAL, "sym: diff of node %ld by node %ld: not "
                    "nodes of the graph", (long)f, (long)v);
  if (g->nodes[v].op != MBD_OP_VAR)
    return sym_fail(g, MBD_EINVAL, "sym: diff by node %ld, not a variable",
                    (long)v);
  if (!(g->nodes[f].mask & g->nodes[v].mask)) return mbd_sym_const(g, 0.0);
  if ((res = sym_map_get(&g->memo, memo_key(f, v))) >= 0) return res;
  if (sym_vec_push(&st, f)) goto nomem;
  while (st.n > 0) {
    mbd_node x = st.a[st.n - 1], d;
    const sym_node *nd = &g->nodes[x];
    int i, first, count, pushed = 0;
    if (sym_map_get(&g->memo, memo_key(x, v)) >= 0) {
      st.n--;
      continue;
    }
    needed(nd->op, &first, &count);
    for (i = first; i < first + count; i++) {
      mbd_node c = nd->arg[i];
      if ((g->nodes[c].mask & g->nodes[v].mask) &&
          sym_map_get(&g->memo, memo_key(c, v)) < 0) {
        if (sym_vec_push(&st, c)) goto nomem;
        pushed = 1;
      }
    }
    if (pushed) continue;
    d = rule(g, x, v);
    if (d < 0) {
      sym_vec_free(&st);
      return MBD_NODE_ERR;
    }
    if (sym_map_put(&g->memo, memo_key(x, v), d)) goto nomem;
    st.n--;
  }
  sym_vec_free(&st);
  return sym_map_get(&g->memo, memo_key(f, v));
nomem:
  sym_vec_free(&st);
  return sym_fail(g, MBD_ENOMEM, "sym: out of memory in differentiation");
}
