/* libmbd/tape/tape.c — compile graph outputs to a flat tape; interpret it.
 *
 * Compilation: an iterative DFS (explicit stack, so expression depth is not
 * limited by the C stack) lists the cone of the outputs in post-order, which
 * is a topological order (operands before users) that also keeps few values
 * live at a time.  Each reachable node is a "virtual register" (its position
 * in that order).  VAR and CONST nodes and outputs get fixed work slots
 * (below); every node other than VAR and CONST becomes one instruction,
 * except that a SIN and a COS of the same operand become one SINCOS at the
 * position of the first.  A second pass finds the last use of every other
 * register, and a third maps those to work slots with a free list: a slot
 * whose value is dead after instruction k is reused from instruction k on
 * (dst may equal an operand; the interpreter reads operands first).
 *
 * Work layout (work_size doubles):
 *   w[0, n_in)                  the inputs, in order
 *   w[n_in + i], i < n_out      output i: the result of its node's instruction
 *                               if i is the first output of that node, the
 *                               constant if the node is a CONST, else unused
 *   w[n_in + n_out, n_in+n_imm) the other constants
 *   then                        temporaries (reused)
 * Evaluation copies in to w[0, n_in) and the template imm (output constants,
 * zeros, other constants) to w[n_in, n_in + n_imm), runs the instructions,
 * copies w[n_in, n_in + n_out) to out and applies the few fixups (outputs that
 * are inputs or repeat a computed node).  So inputs, constants and outputs
 * cost no dispatch, the values do not depend on what the work array held, and
 * out is written only after in has been read completely.
 *
 * Dispatch: direct threading with GCC's labels-as-values where available
 * (each handler jumps to the next; the tape ends with an END instruction, so
 * there is no bounds test), a switch loop otherwise (or with
 * -DMBD_TAPE_SWITCH).  No allocation, no global state.  The op semantics are
 * those of mbd_sym_eval (same library calls), so tape and graph agree to
 * rounding (exactly except POWI, which uses repeated squaring where the graph
 * calls pow(); SINCOS calls sin and cos, which GCC fuses into glibc sincos,
 * bit-identical to them). */
#include "libmbd/tape/tape.h"
#include "libmbd/tape/tape_internal.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "libmbd/util/alloc.h"


size_t mbd_tape_n_in(const mbd_tape *t) { return t ? t->n_in : 0; }
size_t mbd_tape_n_out(const mbd_tape *t) { return t ? t->n_out : 0; }
size_t mbd_tape_n_instr(const mbd_tape *t) { return t ? t->n_instr : 0; }
size_t mbd_tape_work_size(const mbd_tape *t) { return t ? t->work_size : 0; }
size_t mbd_tape_n_hoist(const mbd_tape *t) { return t ? t->n_hoist : 0; }
size_t mbd_tape_n_pre(const mbd_tape *t) { return t ? t->n_pre : 0; }
size_t mbd_tape_hoist_inputs(const mbd_tape *t, const int32_t **idx)
{
  *idx = t ? t->hin : NULL;
  return t ? t->n_hin : 0;
}

void mbd_tape_free(mbd_tape *t)
{
  if (!t) return;
  mbd_tape__code_release(t->code);
  mbd_free(t->fwd);
  mbd_free(t->ins);
  mbd_free(t->pre);
  mbd_free(t->hslot);
  mbd_free(t->hin);
  mbd_free(t->imm);
  mbd_free(t->fix);
  mbd_free(t);
}

/* ------------------------------------------------------------------ compile */

/* Scratch of one compilation; everything here is freed before returning. */
typedef struct compile_ctx {
  const mbd_sym *g;
  size_t n_nodes;
  int n_vars;
  int32_t *var_input;   /* var index -> input position, -1 if not an input */
  int32_t *pos;         /* node -> post-order position; -1 new, -2 on stack */
  mbd_node *order;      /* post-order list of reachable nodes */
  size_t n_order, cap_order;
  mbd_node *stk_node;   /* DFS stack: node and next operand to visit */
  int32_t *stk_arg;
  size_t cap_stk;
} compile_ctx;

static void ctx_free(compile_ctx *cx)
{
  mbd_free(cx->var_input);
  mbd_free(cx->pos);
  mbd_free(cx->order);
  mbd_free(cx->stk_node);
  mbd_free(cx->stk_arg);
}

static int node_ok(const compile_ctx *cx, mbd_node n)
{
  return n >= 0 && (size_t)n < cx->n_nodes;
}

/* 1 and *n if e is a constant integer exponent with |n| <= POWI_MAX. */
static int powi_exponent(const mbd_sym *g, mbd_node e, int *n)
{
  double v;
  if (mbd_sym_node_op(g, e) != MBD_OP_CONST) return 0;
  v = mbd_sym_node_value(g, e);
  if (!(fabs(v) <= POWI_MAX) || v != (double)(int)v) return 0;
  *n = (int)v;
  return 1;
}

/* Room for one more DFS stack entry (both arrays, or neither, grow). */
static int stack_reserve(compile_ctx *cx, size_t sp)
{
  size_t n;
  void *q;
  if (sp < cx->cap_stk) return MBD_OK;
  n = cx->cap_stk ? 2 * cx->cap_stk : 64;
  q = mbd_realloc(cx->stk_node, n * sizeof *cx->stk_node);
  if (!q) return MBD_ENOMEM;
  cx->stk_node = q;
  q = mbd_realloc(cx->stk_arg, n * sizeof *cx->stk_arg);
  if (!q) return MBD_ENOMEM;
  cx->stk_arg = q;
  cx->cap_stk = n;
  return MBD_OK;
}

/* Post-order DFS from root, appending newly reached nodes to cx->order. */
static int visit(compile_ctx *cx, mbd_node root, mbd_err *err)
{
  size_t sp;
  if (cx->pos[root] != -1) return MBD_OK;
  if (stack_reserve(cx, 0)) goto nomem;
  cx->stk_node[0] = root;
  cx->stk_arg[0] = 0;
  cx->pos[root] = -2;
  sp = 1;
  while (sp > 0) {
    mbd_node n = cx->stk_node[sp - 1];
    int op = (int)mbd_sym_node_op(cx->g, n);
    int i = cx->stk_arg[sp - 1];
    if (i < mbd_sym_op_arity(op)) {
      mbd_node m = mbd_sym_node_arg(cx->g, n, i);
      int e;
      cx->stk_arg[sp - 1] = i + 1;
      if (!node_ok(cx, m))
        return mbd_err_set(err, MBD_EINVAL, "tape: node %ld has invalid operand %ld",
                           (long)n, (long)m);
      /* POWI carries its exponent as an immediate: no CONST instruction. */
      if (op == MBD_OP_POW && i == 1 && powi_exponent(cx->g, m, &e)) continue;
      if (cx->pos[m] == -1) {
        if (stack_reserve(cx, sp)) goto nomem;
        cx->stk_node[sp] = m;
        cx->stk_arg[sp] = 0;
        cx->pos[m] = -2;
        sp++;
      } else if (cx->pos[m] == -2) {
        return mbd_err_set(err, MBD_EINVAL, "tape: graph has a cycle through node %ld",
                           (long)m);
      }
      continue;
    }
    /* All operands done: n gets the next position. */
    if (op == MBD_OP_VAR) {
      int v = mbd_sym_var_index(cx->g, n);
      if (v < 0 || v >= cx->n_vars || cx->var_input[v] < 0) {
        const char *name = v >= 0 && v < cx->n_vars ? mbd_sym_var_name(cx->g, v) : NULL;
        return mbd_err_set(err, MBD_ENAME,
                           "tape: variable '%s' is used by an output but is not an input",
                           name ? name : "?");
      }
    }
    if (cx->n_order == cx->cap_order) {
      size_t cap = cx->cap_order ? 2 * cx->cap_order : 64;
      mbd_node *q = mbd_realloc(cx->order, cap * sizeof *q);
      if (!q) goto nomem;
      cx->order = q;
      cx->cap_order = cap;
    }
    cx->pos[n] = (int32_t)cx->n_order;
    cx->order[cx->n_order++] = n;
    sp--;
  }
  return MBD_OK;
nomem:
  return mbd_err_set(err, MBD_ENOMEM, "tape: out of memory while ordering nodes");
}

static uint8_t tape_op_of(int op)
{
  switch (op) {
  case MBD_OP_ADD: return T_ADD;
  case MBD_OP_SUB: return T_SUB;
  case MBD_OP_MUL: return T_MUL;
  case MBD_OP_DIV: return T_DIV;
  case MBD_OP_NEG: return T_NEG;
  case MBD_OP_POW: return T_POW;
  case MBD_OP_SIN: return T_SIN;
  case MBD_OP_COS: return T_COS;
  case MBD_OP_TAN: return T_TAN;
  case MBD_OP_EXP: return T_EXP;
  case MBD_OP_LOG: return T_LOG;
  case MBD_OP_SQRT: return T_SQRT;
  case MBD_OP_ATAN2: return T_ATAN2;
  case MBD_OP_ABS: return T_ABS;
  case MBD_OP_LT: return T_LT;
  case MBD_OP_LE: return T_LE;
  case MBD_OP_GT: return T_GT;
  case MBD_OP_GE: return T_GE;
  case MBD_OP_EQ: return T_EQ;
  case MBD_OP_NE: return T_NE;
  case MBD_OP_AND: return T_AND;
  case MBD_OP_OR: return T_OR;
  case MBD_OP_NOT: return T_NOT;
  case MBD_OP_IF: return T_IF;
  default: return T_COUNT;
  }
}

/* Number of slot operands (a, b, c) an opcode reads. */
static int slot_operands(uint8_t op)
{
  switch (op) {
  case T_END: return 0;
  case T_NEG: case T_POWI: case T_SIN: case T_COS: case T_SINCOS: case T_TAN:
  case T_EXP: case T_LOG: case T_SQRT: case T_ABS: case T_NOT:
    return 1;
  case T_IF: return 3;
  default: return 2;
  }
}

static void tape_run(const mbd_tape *t, const tape_instr *I, const double *in, const double *h,
                     double *hout, double *out, double *w, const void *const **labels);

/* last[] value of registers that are never freed: inputs, constants, outputs. */
#define PINNED INT32_MAX

/* Slot for a new register r defined by instruction k (from the free list or a
 * new one). */
static int32_t take_slot(int32_t *freel, size_t *n_free, size_t *n_slots)
{
  return *n_free ? freel[--*n_free] : (int32_t)(*n_slots)++;
}

/* Rough cost of an instruction in machine instructions (a libm call some
 * 40; SINCOS two results of one call) for the decision to hoist. */
#define HOIST_MIN_COST 40
static long op_cost(uint8_t op)
{
  switch (op) {
  case T_SIN: case T_COS: case T_TAN: case T_EXP: case T_LOG: case T_POW: case T_ATAN2:
    return 40;
  case T_SINCOS: return 60;
  case T_DIV: case T_SQRT: case T_POWI: return 8;
  default: return 1;
  }
}

/* The parameter-only prefix (tape.h): with the instructions of t on virtual
 * registers, in the order of the graph, mark every register whose value
 * depends only on inputs [p0, p1) and constants, move the instructions
 * defining them to the front (each part keeps its order: a topological
 * order still, as a prefix instruction reads only prefix registers), and pin
 * to slots of their own (from *n_slots on) the registers the rest or an
 * output reads: they are t->hslot.  slot/last as in mbd_tape_compile (the
 * output registers already pinned). */
static int split_prefix(const compile_ctx *cx, mbd_tape *t, size_t p0, size_t p1, size_t n_reg,
                        size_t n_out, const mbd_node *outputs, int32_t *slot, int32_t *last,
                        size_t *n_slots)
{
  size_t n = t->n_instr, np = 0, nh = 0, k;
  unsigned char *inv = mbd_calloc(n_reg + 1, 1), *need = mbd_calloc(n_reg + 1, 1);
  unsigned char *in_pre = mbd_calloc(n + 1, 1), *in_read = mbd_calloc(p1 - p0 + 1, 1);
  tape_instr *ins = mbd_malloc((n + 1) * sizeof *ins);
  int rc = MBD_ENOMEM;
  if (!inv || !need || !in_pre || !in_read || !ins) goto done;
  for (k = 0; k < n_reg; k++) {
    mbd_node nd = cx->order[k];
    int op = (int)mbd_sym_node_op(cx->g, nd);
    if (op == MBD_OP_CONST) inv[k] = 1;
    else if (op == MBD_OP_VAR) {
      int32_t pos = cx->var_input[mbd_sym_var_index(cx->g, nd)];
      inv[k] = pos >= (int32_t)p0 && pos < (int32_t)p1;
    }
  }
  for (k = 0; k < n; k++) {
    const tape_instr *I = &t->ins[k];
    int no = slot_operands(I->op), ok = 1;
    if (no > 0) ok &= inv[I->a];
    if (no > 1) ok &= inv[I->b];
    if (no > 2) ok &= inv[I->c];
    if (!ok) continue;
    {   /* the parameters it reads: their values are what h depends on */
      int32_t opnd[3] = {I->a, I->b, I->c};
      for (int j = 0; j < no; j++)
        if (mbd_sym_node_op(cx->g, cx->order[opnd[j]]) == MBD_OP_VAR)
          in_read[cx->var_input[mbd_sym_var_index(cx->g, cx->order[opnd[j]])] - p0] = 1;
    }
    in_pre[k] = 1;
    inv[I->dst] = 1;
    if (I->op == T_SINCOS) inv[I->b] = 1;
    np++;
  }
  /* Hoisting costs the caller a comparison of the parameters and the copy of
   * h at every evaluation, some 40 instructions: a prefix that saves less
   * (no libm call, a few products) stays where it is. */
  {
    long cost = 0;
    for (k = 0; k < n; k++)
      if (in_pre[k]) cost += op_cost(t->ins[k].op);
    if (cost < HOIST_MIN_COST) np = 0;
  }
  if (np == 0) { rc = MBD_OK; goto done; }
  /* what the rest and the outputs read of the prefix's results (not inputs
   * or constants, which have their slots anyway) */
  for (k = 0; k < n; k++) {
    const tape_instr *I = &t->ins[k];
    int32_t opnd[3] = {I->a, I->b, I->c};
    if (in_pre[k]) continue;
    for (int j = 0; j < slot_operands(I->op); j++) need[opnd[j]] |= inv[opnd[j]];
  }
  for (k = 0; k < n_out; k++) need[cx->pos[outputs[k]]] |= inv[cx->pos[outputs[k]]];
  for (k = 0; k < n_reg; k++) {
    int op = (int)mbd_sym_node_op(cx->g, cx->order[k]);
    if (op == MBD_OP_VAR || op == MBD_OP_CONST) need[k] = 0;
    nh += need[k];
  }
  if (!(t->hslot = mbd_malloc((nh + 1) * sizeof *t->hslot)) ||
      !(t->pre = mbd_malloc((np + 1) * sizeof *t->pre)) ||
      !(t->hin = mbd_malloc((p1 - p0 + 1) * sizeof *t->hin)))
    goto done;
  for (k = p0; k < p1; k++)
    if (in_read[k - p0]) t->hin[t->n_hin++] = (int32_t)k;
  for (k = 0, nh = 0; k < n_reg; k++) {
    if (!need[k]) continue;
    if (last[k] != PINNED) {
      last[k] = PINNED;
      slot[k] = (int32_t)(*n_slots)++;
    }
    t->hslot[nh++] = slot[k];
  }
  /* stable partition: the prefix, then the rest */
  {
    size_t a = 0, b = np;
    for (k = 0; k < n; k++) ins[in_pre[k] ? a++ : b++] = t->ins[k];
    ins[n] = t->ins[n];   /* END */
    memcpy(t->ins, ins, (n + 1) * sizeof *ins);
  }
  t->n_pre = np;
  t->n_hoist = nh;
  rc = MBD_OK;
done:
  mbd_free(inv);
  mbd_free(need);
  mbd_free(in_pre);
  mbd_free(in_read);
  mbd_free(ins);
  return rc;
}

mbd_tape *mbd_tape_compile(const mbd_sym *g, size_t n_in, const mbd_node *inputs,
                           size_t n_out, const mbd_node *outputs, mbd_err *err)
{
  return mbd_tape_compile_split(g, n_in, inputs, n_out, outputs, 0, 0, err);
}

mbd_tape *mbd_tape_compile_split(const mbd_sym *g, size_t n_in, const mbd_node *inputs,
                                 size_t n_out, const mbd_node *outputs, size_t p0, size_t p1,
                                 mbd_err *err)
{
  compile_ctx cx;
  mbd_tape *t = NULL;
  int32_t *last = NULL, *slot = NULL, *freel = NULL, *sin_at = NULL, *cos_at = NULL;
  size_t i, k, n_const = 0, n_imm, n_instr = 0, n_free = 0, n_slots;
  size_t n_reg;
  int nvars;

  memset(&cx, 0, sizeof cx);
  if (!g) { mbd_err_set(err, MBD_EINVAL, "tape: no graph"); return NULL; }
  if ((n_in && !inputs) || (n_out && !outputs)) {
    mbd_err_set(err, MBD_EINVAL, "tape: NULL input or output list");
    return NULL;
  }
  if (n_in > (size_t)(INT32_MAX - MBD_TAPE_MAX_INSTR) || n_out > (size_t)MBD_TAPE_MAX_INSTR) {
    mbd_err_set(err, MBD_ELIMIT, "tape: too many inputs (%zu) or outputs (%zu)", n_in, n_out);
    return NULL;
  }
  cx.g = g;
  cx.n_nodes = mbd_sym_node_count(g);
  nvars = mbd_sym_var_count(g);
  if (nvars < 0) nvars = 0;
  cx.n_vars = nvars;

  /* Inputs: VAR nodes, each at most once. */
  cx.var_input = mbd_malloc((size_t)nvars * sizeof *cx.var_input);
  if (!cx.var_input) goto nomem;
  for (i = 0; i < (size_t)nvars; i++) cx.var_input[i] = -1;
  for (i = 0; i < n_in; i++) {
    int v;
    if (!node_ok(&cx, inputs[i]) || mbd_sym_node_op(g, inputs[i]) != MBD_OP_VAR ||
        (v = mbd_sym_var_index(g, inputs[i])) < 0 || v >= nvars) {
      mbd_err_set(err, MBD_EINVAL, "tape: input %zu (node %ld) is not a variable", i,
                  (long)inputs[i]);
      goto fail;
    }
    if (cx.var_input[v] >= 0) {
      mbd_err_set(err, MBD_EINVAL, "tape: variable '%s' is input %ld and input %zu",
                  mbd_sym_var_name(g, v), (long)cx.var_input[v], i);
      goto fail;
    }
    cx.var_input[v] = (int32_t)i;
  }
  for (i = 0; i < n_out; i++) {
    if (!node_ok(&cx, outputs[i])) {
      mbd_err_set(err, MBD_EINVAL, "tape: output %zu is not a node of the graph (id %ld)",
                  i, (long)outputs[i]);
      goto fail;
    }
  }

  /* Cone of the outputs in post-order.  The limit counts one instruction per
   * node and per output, as a tape with explicit loads and stores would. */
  cx.pos = mbd_malloc((cx.n_nodes ? cx.n_nodes : 1) * sizeof *cx.pos);
  if (!cx.pos) goto nomem;
  for (i = 0; i < cx.n_nodes; i++) cx.pos[i] = -1;
  for (i = 0; i < n_out; i++) {
    if (visit(&cx, outputs[i], err)) goto fail;
    if (cx.n_order + n_out > (size_t)MBD_TAPE_MAX_INSTR) {
      mbd_err_set(err, MBD_ELIMIT, "tape: more than %d instructions", MBD_TAPE_MAX_INSTR);
      goto fail;
    }
  }
  n_reg = cx.n_order;

  last = mbd_malloc((n_reg ? n_reg : 1) * sizeof *last);
  slot = mbd_malloc((n_reg ? n_reg : 1) * sizeof *slot);
  freel = mbd_malloc((n_reg ? n_reg : 1) * sizeof *freel);
  sin_at = mbd_malloc((n_reg ? n_reg : 1) * sizeof *sin_at);
  cos_at = mbd_malloc((n_reg ? n_reg : 1) * sizeof *cos_at);
  t = mbd_calloc(1, sizeof *t);
  if (!last || !slot || !freel || !sin_at || !cos_at || !t) goto nomem;

  /* Count instructions and constants; note the first SIN and COS of each
   * operand register (a pair becomes one SINCOS at the first of the two). */
  for (k = 0; k < n_reg; k++) sin_at[k] = cos_at[k] = -1;
  for (k = 0; k < n_reg; k++) {
    mbd_node n = cx.order[k];
    int op = (int)mbd_sym_node_op(g, n);
    if (op == MBD_OP_CONST) n_const++;
    if (op == MBD_OP_SIN || op == MBD_OP_COS) {
      int32_t *at = op == MBD_OP_SIN ? sin_at : cos_at;
      int32_t r = cx.pos[mbd_sym_node_arg(g, n, 0)];
      if (at[r] < 0) at[r] = (int32_t)k;
    }
  }
  for (k = 0; k < n_reg; k++) {
    int op = (int)mbd_sym_node_op(g, cx.order[k]);
    if (op == MBD_OP_VAR || op == MBD_OP_CONST) continue;
    if (op == MBD_OP_SIN || op == MBD_OP_COS) {
      int32_t r = cx.pos[mbd_sym_node_arg(g, cx.order[k], 0)];
      if (sin_at[r] >= 0 && cos_at[r] >= 0 && (int32_t)k == (sin_at[r] > cos_at[r] ? sin_at[r] : cos_at[r]))
        continue;   /* the second of a pair */
    }
    n_instr++;
  }

  t->ins = mbd_malloc((n_instr + 1) * sizeof *t->ins);
  t->imm = mbd_malloc((n_out + n_const ? n_out + n_const : 1) * sizeof *t->imm);
  t->fix = mbd_malloc((n_out ? 2 * n_out : 1) * sizeof *t->fix);
  if (!t->ins || !t->imm || !t->fix) goto nomem;
  t->n_in = n_in;
  t->n_out = n_out;
  t->n_instr = n_instr;

  /* Fixed slots (see the top of the file), pinned: never reused.  VAR ->
   * its input position; the first output of a node that is not a VAR ->
   * w[n_in + i]; any other CONST -> the constant area after the outputs.
   * imm[i] for i < n_out is the value of output i if it is a CONST, else 0. */
  for (k = 0; k < n_reg; k++) {
    mbd_node n = cx.order[k];
    last[k] = -1;
    if (mbd_sym_node_op(g, n) == MBD_OP_VAR) {
      slot[k] = cx.var_input[mbd_sym_var_index(g, n)];
      last[k] = PINNED;
    }
  }
  for (i = 0; i < n_out; i++) {
    int32_t r = cx.pos[outputs[i]];
    mbd_node n = outputs[i];
    int is_const = mbd_sym_node_op(g, n) == MBD_OP_CONST;
    /* every output of a CONST is set by the template, so never a fixup */
    t->imm[i] = is_const ? mbd_sym_node_value(g, n) : 0.0;
    if (last[r] == PINNED) continue;
    last[r] = PINNED;
    slot[r] = (int32_t)(n_in + i);
  }
  n_imm = n_out;
  for (k = 0; k < n_reg; k++) {
    mbd_node n = cx.order[k];
    if (last[k] == PINNED || mbd_sym_node_op(g, n) != MBD_OP_CONST) continue;
    last[k] = PINNED;
    slot[k] = (int32_t)(n_in + n_imm);
    t->imm[n_imm++] = mbd_sym_node_value(g, n);
  }
  t->n_imm = n_imm;
  n_slots = n_in + n_imm;

  /* Pass 1: instructions on virtual registers (= order positions). */
  {
    size_t ni = 0;
    for (k = 0; k < n_reg; k++) {
      mbd_node n = cx.order[k];
      int op = (int)mbd_sym_node_op(g, n);
      tape_instr *I;
      int e;
      if (op == MBD_OP_VAR || op == MBD_OP_CONST) continue;
      if (op == MBD_OP_SIN || op == MBD_OP_COS) {
        int32_t r = cx.pos[mbd_sym_node_arg(g, n, 0)];
        if (sin_at[r] >= 0 && cos_at[r] >= 0) {
          if ((int32_t)k != (sin_at[r] < cos_at[r] ? sin_at[r] : cos_at[r])) continue;
          I = &t->ins[ni++];
          I->op = T_SINCOS;
          I->dst = sin_at[r];
          I->a = r;
          I->b = cos_at[r];
          I->c = 0;
          continue;
        }
      }
      I = &t->ins[ni++];
      I->dst = (int32_t)k;
      I->a = I->b = I->c = 0;
      if (op == MBD_OP_POW && powi_exponent(g, mbd_sym_node_arg(g, n, 1), &e)) {
        I->op = T_POWI;
        I->a = cx.pos[mbd_sym_node_arg(g, n, 0)];
        I->b = e;
      } else {
        int ar = mbd_sym_op_arity(op);
        I->op = tape_op_of(op);
        if (I->op == T_COUNT) {
          mbd_err_set(err, MBD_EINVAL, "tape: node %ld has unknown operator %d", (long)n,
                      (int)op);
          goto fail;
        }
        if (ar > 0) I->a = cx.pos[mbd_sym_node_arg(g, n, 0)];
        if (ar > 1) I->b = cx.pos[mbd_sym_node_arg(g, n, 1)];
        if (ar > 2) I->c = cx.pos[mbd_sym_node_arg(g, n, 2)];
      }
    }
    t->ins[ni].op = T_END;
    t->ins[ni].dst = t->ins[ni].a = t->ins[ni].b = t->ins[ni].c = 0;
  }

  /* The parameter-only prefix first, its results the rest reads pinned. */
  if (p1 > p0 && p1 <= n_in &&
      split_prefix(&cx, t, p0, p1, n_reg, n_out, outputs, slot, last, &n_slots) != MBD_OK)
    goto nomem;

  /* Pass 2: last instruction reading each register that is not pinned. */
  for (k = 0; k < n_instr; k++) {
    const tape_instr *I = &t->ins[k];
    int no = slot_operands(I->op);
    if (no > 0 && last[I->a] != PINNED) last[I->a] = (int32_t)k;
    if (no > 1 && last[I->b] != PINNED) last[I->b] = (int32_t)k;
    if (no > 2 && last[I->c] != PINNED) last[I->c] = (int32_t)k;
  }

  /* Pass 3: registers -> slots.  Operands dying at k are freed before dst is
   * taken, so dst may reuse one of them. */
  for (k = 0; k < n_instr; k++) {
    tape_instr *I = &t->ins[k];
    int32_t *opnd[3] = { &I->a, &I->b, &I->c };
    int no = slot_operands(I->op), j;
    for (j = 0; j < no; j++) {
      int32_t r = *opnd[j];
      *opnd[j] = slot[r];
      if (last[r] == (int32_t)k) {
        freel[n_free++] = slot[r];
        last[r] = -2;   /* freed once even if read twice by this instruction */
      }
    }
    {
      int32_t r = I->dst, r2 = I->b;
      if (last[r] != PINNED) slot[r] = take_slot(freel, &n_free, &n_slots);
      I->dst = slot[r];
      if (I->op == T_SINCOS) {
        if (last[r2] != PINNED) slot[r2] = take_slot(freel, &n_free, &n_slots);
        I->b = slot[r2];
      }
      /* a result never read is dead at once (both of SINCOS are taken first) */
      if (last[r] == -1) freel[n_free++] = slot[r];
      if (I->op == T_SINCOS && last[r2] == -1) freel[n_free++] = slot[r2];
    }
  }
  for (i = 0; i < n_out; i++) {
    int32_t s = slot[cx.pos[outputs[i]]];
    if (s == (int32_t)(n_in + i) || mbd_sym_node_op(g, outputs[i]) == MBD_OP_CONST) continue;
    t->fix[2 * t->n_fix] = (int32_t)i;
    t->fix[2 * t->n_fix + 1] = s;
    t->n_fix++;
  }
  t->work_size = n_slots;
#ifdef TAPE_THREADED
  {
    const void *const *lbl;
    tape_run(NULL, NULL, NULL, NULL, NULL, NULL, NULL, &lbl);
    for (k = 0; k <= n_instr; k++) t->ins[k].h = lbl[t->ins[k].op];
  }
#endif
  if (t->pre) {   /* the prefix alone, on slots, ended by END */
    memcpy(t->pre, t->ins, t->n_pre * sizeof *t->pre);
    t->pre[t->n_pre] = t->ins[n_instr];
  }

  mbd_free(last);
  mbd_free(slot);
  mbd_free(freel);
  mbd_free(sin_at);
  mbd_free(cos_at);
  ctx_free(&cx);
  return t;

nomem:
  mbd_err_set(err, MBD_ENOMEM, "tape: out of memory");
fail:
  mbd_free(last);
  mbd_free(slot);
  mbd_free(freel);
  mbd_free(sin_at);
  mbd_free(cos_at);
  ctx_free(&cx);
  mbd_tape_free(t);
  return NULL;
}

/* --------------------------------------------------------------- interpret */

/* x^n by binary powering; n < 0 gives the reciprocal of x^|n|. */
static inline double powi(double x, int n)
{
  unsigned m = n < 0 ? (unsigned)(-n) : (unsigned)n;
  double r = 1.0, p = x;
  while (m) {
    if (m & 1u) r *= p;
    m >>= 1;
    if (m) p *= p;
  }
  return n < 0 ? 1.0 / r : r;
}

/* Dispatch: OP(name) starts a handler, NEXT ends it, DISPATCH enters the
 * first.  Threaded code needs every opcode to have a handler (the tables are
 * generated from MBD_TAPE_OPS).  mbd_tape_eval jumps through I->h;
 * mbd_tape_eval_tangent, used less, through its table indexed by op. */
#ifdef TAPE_THREADED
#define OP(name) L_##name:
#define NEXT goto *(++I)->h
#define DISPATCH goto *I->h;
#define NEXT_OP goto *lbl[(++I)->op]
#define DISPATCH_OP goto *lbl[I->op];
#define DISPATCH_END
#define TAPE_X_LBL(name, sem) &&L_##name,
#else
#define NEXT_OP NEXT
#define DISPATCH_OP DISPATCH
#define OP(name) case T_##name:
#define NEXT break
#define DISPATCH for (;; I++) { switch (I->op) {
#define DISPATCH_END default: goto done; } }
#endif

/* Inputs and constants into their slots (the caller's work memory may have
 * served another tape since). */
static inline void tape_prologue(const mbd_tape *t, const double *in, double *w)
{
  if (t->n_in) memcpy(w, in, t->n_in * sizeof *w);
  if (t->n_imm) memcpy(w + t->n_in, t->imm, t->n_imm * sizeof *w);
}

/* The interpreter of mbd_tape_eval: the instructions from I (t->ins: all;
 * t->pre: the prefix; t->ins + n_pre: the rest) after the prologue and, with
 * h, the hoisted values put back; then the outputs to out, or with hout the
 * hoisted values to hout (and nothing to out).  With labels != NULL it only
 * reports its handler addresses (indexed by op) for mbd_tape_compile to
 * store in I->h.  It must exist once: GCC neither inlines nor clones a
 * function that keeps label addresses in a static table, and noinline says
 * so for others. */
#ifdef TAPE_THREADED
__attribute__((noinline))
#endif
static void tape_run(const mbd_tape *t, const tape_instr *I, const double *in, const double *h,
                     double *hout, double *out, double *w, const void *const **labels)
{
  const int32_t *fix;
  size_t i, n_fix;
#ifdef TAPE_THREADED
  static const void *const lbl[T_COUNT] = { MBD_TAPE_OPS(TAPE_X_LBL) };
  if (labels) { *labels = lbl; return; }
#else
  (void)labels;
#endif
  fix = t->fix;
  n_fix = t->n_fix;
  tape_prologue(t, in, w);
  if (h)
    for (i = 0; i < t->n_hoist; i++) w[t->hslot[i]] = h[i];
  DISPATCH
  OP(END)   goto done;
  OP(ADD)   w[I->dst] = w[I->a] + w[I->b]; NEXT;
  OP(SUB)   w[I->dst] = w[I->a] - w[I->b]; NEXT;
  OP(MUL)   w[I->dst] = w[I->a] * w[I->b]; NEXT;
  OP(DIV)   w[I->dst] = w[I->a] / w[I->b]; NEXT;
  OP(NEG)   w[I->dst] = -w[I->a]; NEXT;
  OP(POW)   w[I->dst] = pow(w[I->a], w[I->b]); NEXT;
  OP(POWI)  w[I->dst] = powi(w[I->a], I->b); NEXT;
  OP(SIN)   w[I->dst] = sin(w[I->a]); NEXT;
  OP(COS)   w[I->dst] = cos(w[I->a]); NEXT;
  OP(SINCOS) {
    double x = w[I->a], s = sin(x), c = cos(x);
    w[I->dst] = s;
    w[I->b] = c;
    NEXT;
  }
  OP(TAN)   w[I->dst] = tan(w[I->a]); NEXT;
  OP(EXP)   w[I->dst] = exp(w[I->a]); NEXT;
  OP(LOG)   w[I->dst] = log(w[I->a]); NEXT;
  OP(SQRT)  w[I->dst] = sqrt(w[I->a]); NEXT;
  OP(ATAN2) w[I->dst] = atan2(w[I->a], w[I->b]); NEXT;
  OP(ABS)   w[I->dst] = fabs(w[I->a]); NEXT;
  OP(LT)    w[I->dst] = mbd_sym_eval_lt(w[I->a], w[I->b]); NEXT;
  OP(LE)    w[I->dst] = mbd_sym_eval_le(w[I->a], w[I->b]); NEXT;
  OP(GT)    w[I->dst] = mbd_sym_eval_gt(w[I->a], w[I->b]); NEXT;
  OP(GE)    w[I->dst] = mbd_sym_eval_ge(w[I->a], w[I->b]); NEXT;
  OP(EQ)    w[I->dst] = mbd_sym_eval_eq(w[I->a], w[I->b]); NEXT;
  OP(NE)    w[I->dst] = mbd_sym_eval_ne(w[I->a], w[I->b]); NEXT;
  OP(AND)   w[I->dst] = mbd_sym_eval_and(w[I->a], w[I->b]); NEXT;
  OP(OR)    w[I->dst] = mbd_sym_eval_or(w[I->a], w[I->b]); NEXT;
  OP(NOT)   w[I->dst] = mbd_sym_eval_not(w[I->a]); NEXT;
  OP(IF)    w[I->dst] = mbd_sym_eval_if(w[I->a], w[I->b], w[I->c]); NEXT;
  DISPATCH_END
done:
  if (hout) {
    for (i = 0; i < t->n_hoist; i++) hout[i] = w[t->hslot[i]];
    return;
  }
  if (t->n_out) memcpy(out, w + t->n_in, t->n_out * sizeof *out);
  for (i = 0; i < n_fix; i++) out[fix[2 * i]] = w[fix[2 * i + 1]];
}

void mbd_tape_eval_interp(const mbd_tape *t, const double *in, double *out, double *w)
{
  tape_run(t, t->ins, in, NULL, NULL, out, w, NULL);
}

void mbd_tape_eval(const mbd_tape *t, const double *in, double *out, double *w)
{
  if (t->fn) t->fn(in, out, w);
  else tape_run(t, t->ins, in, NULL, NULL, out, w, NULL);
}

void mbd_tape_hoist_interp(const mbd_tape *t, const double *in, double *h, double *w)
{
  if (t->n_hoist) tape_run(t, t->pre, in, NULL, h, NULL, w, NULL);
}

void mbd_tape_eval_hoisted_interp(const mbd_tape *t, const double *in, const double *h,
                                  double *out, double *w)
{
  if (t->n_hoist) tape_run(t, t->ins + t->n_pre, in, h, NULL, out, w, NULL);
  else tape_run(t, t->ins, in, NULL, NULL, out, w, NULL);
}

void mbd_tape_hoist(const mbd_tape *t, const double *in, double *h, double *w)
{
  if (t->hfn) t->hfn(in, h);
  else mbd_tape_hoist_interp(t, in, h, w);
}

mbd_tape_rest_fn mbd_tape_rest(const mbd_tape *t) { return t->n_hoist ? t->rfn : NULL; }

void mbd_tape_eval_hoisted(const mbd_tape *t, const double *in, const double *h, double *out,
                           double *w)
{
  if (t->rfn) t->rfn(in, h, out);
  else if (t->fn) t->fn(in, out, w);
  else mbd_tape_eval_hoisted_interp(t, in, h, out, w);
}

void mbd_tape_eval_tangent(const mbd_tape *t, const double *in, const double *din,
                           double *out, double *dout, double *w)
{
  if (t->tfn) t->tfn(in, din, out, dout, w);
  else mbd_tape_eval_tangent_interp(t, in, din, out, dout, w);
}

void mbd_tape_set_many(mbd_tape *t)
{
  if (t) t->many = 1;
}

void mbd_tape_eval_tangents(const mbd_tape *t, const double *in, int nt, const double *din,
                            size_t ldin, double *out, double *dout, size_t ldout, double *w)
{
  if (t->nfn) {
    t->nfn(in, nt, din, ldin, out, dout, ldout);
    return;
  }
  for (int j = 0; j < nt; j++)
    mbd_tape_eval_tangent(t, in, din + (size_t)j * ldin, out, dout + (size_t)j * ldout, w);
}

void mbd_tape_eval_tangent_interp(const mbd_tape *t, const double *in, const double *din,
                                  double *out, double *dout, double *w)
{
  const tape_instr *I = t->ins;
  const int32_t *fix = t->fix;
  size_t i, n_fix = t->n_fix;
  double *d = w + t->work_size;
  double v, dv, x, y;
#ifdef TAPE_THREADED
  static const void *const lbl[T_COUNT] = { MBD_TAPE_OPS(TAPE_X_LBL) };
#endif
  tape_prologue(t, in, w);
  if (t->n_in) memcpy(d, din, t->n_in * sizeof *d);
  if (t->n_imm) memset(d + t->n_in, 0, t->n_imm * sizeof *d);
  /* Each handler computes value v and tangent dv from its operands before
   * either is written (PUT), because dst may share a slot with an operand. */
#define A  w[I->a]
#define B  w[I->b]
#define DA d[I->a]
#define DB d[I->b]
#define PUT w[I->dst] = v; d[I->dst] = dv; NEXT_OP
  DISPATCH_OP
  OP(END)   goto done;
  OP(ADD)   v = A + B; dv = DA + DB; PUT;
  OP(SUB)   v = A - B; dv = DA - DB; PUT;
  OP(MUL)   v = A * B; dv = DA * B + A * DB; PUT;
  OP(DIV)   v = A / B; dv = (DA - v * DB) / B; PUT;
  OP(NEG)   v = -A; dv = -DA; PUT;
  OP(POW) {
    double dx = DA, dy = DB;
    x = A; y = B;
    v = pow(x, y);
    /* A constant exponent must stay finite for x <= 0 (integer y), and a
     * constant base must not divide by x. */
    if (dy == 0.0) dv = dx == 0.0 ? 0.0 : y * pow(x, y - 1.0) * dx;
    else if (dx == 0.0) dv = v * log(x) * dy;
    else dv = v * (dy * log(x) + y * dx / x);
    PUT;
  }
  OP(POWI)
    x = A;
    v = powi(x, I->b);
    dv = I->b == 0 ? 0.0 : I->b * powi(x, I->b - 1) * DA;
    PUT;
  OP(SIN)   x = A; v = sin(x); dv = cos(x) * DA; PUT;
  OP(COS)   x = A; v = cos(x); dv = -sin(x) * DA; PUT;
  OP(SINCOS) {
    double s, c, dx = DA;
    x = A;
    s = sin(x);
    c = cos(x);
    w[I->dst] = s;
    d[I->dst] = c * dx;
    w[I->b] = c;
    d[I->b] = -s * dx;
    NEXT_OP;
  }
  OP(TAN)   v = tan(A); dv = (1.0 + v * v) * DA; PUT;
  OP(EXP)   v = exp(A); dv = v * DA; PUT;
  OP(LOG)   x = A; v = log(x); dv = DA / x; PUT;
  OP(SQRT)  v = sqrt(A); dv = 0.5 * DA / v; PUT;
  OP(ATAN2)
    x = A; y = B;
    v = atan2(x, y);
    dv = (y * DA - x * DB) / (x * x + y * y);
    PUT;
  OP(ABS)   x = A; v = fabs(x); dv = x < 0.0 ? -DA : DA; PUT;
  OP(LT)    v = mbd_sym_eval_lt(A, B); dv = 0.0; PUT;
  OP(LE)    v = mbd_sym_eval_le(A, B); dv = 0.0; PUT;
  OP(GT)    v = mbd_sym_eval_gt(A, B); dv = 0.0; PUT;
  OP(GE)    v = mbd_sym_eval_ge(A, B); dv = 0.0; PUT;
  OP(EQ)    v = mbd_sym_eval_eq(A, B); dv = 0.0; PUT;
  OP(NE)    v = mbd_sym_eval_ne(A, B); dv = 0.0; PUT;
  OP(AND)   v = mbd_sym_eval_and(A, B); dv = 0.0; PUT;
  OP(OR)    v = mbd_sym_eval_or(A, B); dv = 0.0; PUT;
  OP(NOT)   v = mbd_sym_eval_not(A); dv = 0.0; PUT;
  OP(IF)    /* as mbd_sym_eval_if, for the value and its tangent */
    x = A;
    v = mbd_sym_eval_if(x, B, w[I->c]);
    dv = mbd_sym_eval_if(x, DB, d[I->c]);
    PUT;
  DISPATCH_END
#undef A
#undef B
#undef DA
#undef DB
#undef PUT
done:
  if (t->n_out) {
    memcpy(out, w + t->n_in, t->n_out * sizeof *out);
    memcpy(dout, d + t->n_in, t->n_out * sizeof *dout);
  }
  for (i = 0; i < n_fix; i++) {
    out[fix[2 * i]] = w[fix[2 * i + 1]];
    dout[fix[2 * i]] = d[fix[2 * i + 1]];
  }
}
