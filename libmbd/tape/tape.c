/* libmbd/tape/tape.c — compile graph outputs to a flat tape; interpret it.
 *
 * Compilation: an iterative DFS (explicit stack, so expression depth is not
 * limited by the C stack) lists the cone of the outputs in post-order, which
 * is a topological order (operands before users) that also keeps few values
 * live at a time.  Each reachable node becomes one instruction on "virtual
 * registers" (its position in that order); a STORE follows the instruction of
 * every node that is an output.  A second pass finds the last use of every
 * register, and a third maps registers to work slots with a free list: a slot
 * whose value is dead after instruction k is reused from instruction k on
 * (dst may equal an operand; the interpreter reads operands first).
 *
 * Evaluation: a switch loop over a compact instruction array; no allocation,
 * no global state.  The op semantics are those of mbd_sym_eval (same library
 * calls), so tape and graph agree to rounding (exactly except POWI, which
 * uses repeated squaring where the graph calls pow()). */
#include "libmbd/tape/tape.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "libmbd/util/alloc.h"

/* The instruction set: X(name, semantics ; tangent rule).
 *
 * Every instruction is `w[dst] = f(a, b, c)` where a, b, c name work slots
 * (w[a], ...) unless noted; operands an opcode does not read are 0.  v is the
 * instruction's result, x' the tangent of operand x (t = d/ds along din; the
 * tangents live in the second half of the work array).  Truth values are
 * 1.0/0.0; any non-zero value (NaN included, as in C) is true.  IF evaluates
 * both branches (the tape has no jumps), as mbd_sym_eval does.
 *
 * Mapping from the graph: VAR -> LOAD from its position among the inputs,
 * CONST -> CONST (value in the immediate pool), POW with a constant integer
 * exponent |n| <= 64 -> POWI, every other op -> the opcode of the same name.
 * Each output is a STORE right after the instruction of its node, so output
 * values need not stay live; in and out therefore must not overlap. */
#define MBD_TAPE_OPS(X)                                                        \
  X(LOAD,  "w[dst] = in[a]                      ; t[dst] = din[a]")          \
  X(CONST, "w[dst] = imm[a]                     ; t[dst] = 0")               \
  X(STORE, "out[dst] = w[a]                     ; dout[dst] = t[a]")         \
  X(ADD,   "a + b                               ; a' + b'")                  \
  X(SUB,   "a - b                               ; a' - b'")                  \
  X(MUL,   "a * b                               ; a'b + ab'")                \
  X(DIV,   "a / b                               ; (a' - v b') / b")          \
  X(NEG,   "-a                                  ; -a'")                      \
  X(POW,   "pow(a, b)                           ; b'=0: b pow(a,b-1) a', "   \
                                        "a'=0: v log(a) b', else v(b' log a + b a'/a)") \
  X(POWI,  "a^n, n = b (|n| <= 64), by squaring ; n a^(n-1) a'")             \
  X(SIN,   "sin(a)                              ; cos(a) a'")                \
  X(COS,   "cos(a)                              ; -sin(a) a'")               \
  X(TAN,   "tan(a)                              ; (1 + v^2) a'")             \
  X(EXP,   "exp(a)                              ; v a'")                     \
  X(LOG,   "log(a)                              ; a' / a")                   \
  X(SQRT,  "sqrt(a)                             ; a' / (2 v)")               \
  X(ATAN2, "atan2(a, b)                         ; (b a' - a b') / (a^2 + b^2)") \
  X(ABS,   "fabs(a)                             ; a < 0 ? -a' : a'")         \
  X(LT,    "a <  b                              ; 0")                        \
  X(LE,    "a <= b                              ; 0")                        \
  X(GT,    "a >  b                              ; 0")                        \
  X(GE,    "a >= b                              ; 0")                        \
  X(EQ,    "a == b                              ; 0")                        \
  X(NE,    "a != b                              ; 0")                        \
  X(AND,   "a != 0 && b != 0                    ; 0")                        \
  X(OR,    "a != 0 || b != 0                    ; 0")                        \
  X(NOT,   "a == 0                              ; 0")                        \
  X(IF,    "a != 0 ? b : c                      ; a != 0 ? b' : c'")

enum tape_op {
#define TAPE_X_ENUM(name, sem) T_##name,
  MBD_TAPE_OPS(TAPE_X_ENUM)
#undef TAPE_X_ENUM
  T_COUNT
};

/* 20 bytes; dst/a/b/c are slot numbers except as documented above. */
typedef struct tape_instr {
  uint8_t op;
  int32_t dst, a, b, c;
} tape_instr;

struct mbd_tape {
  size_t n_in, n_out, n_instr, work_size;
  tape_instr *ins;
  double *imm;       /* constants, indexed by CONST's a */
};

#define POWI_MAX 64

size_t mbd_tape_n_in(const mbd_tape *t) { return t ? t->n_in : 0; }
size_t mbd_tape_n_out(const mbd_tape *t) { return t ? t->n_out : 0; }
size_t mbd_tape_n_instr(const mbd_tape *t) { return t ? t->n_instr : 0; }
size_t mbd_tape_work_size(const mbd_tape *t) { return t ? t->work_size : 0; }

void mbd_tape_free(mbd_tape *t)
{
  if (!t) return;
  mbd_free(t->ins);
  mbd_free(t->imm);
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
  case T_LOAD: case T_CONST: return 0;
  case T_STORE: case T_NEG: case T_POWI: case T_SIN: case T_COS: case T_TAN:
  case T_EXP: case T_LOG: case T_SQRT: case T_ABS: case T_NOT:
    return 1;
  case T_IF: return 3;
  default: return 2;
  }
}

mbd_tape *mbd_tape_compile(const mbd_sym *g, size_t n_in, const mbd_node *inputs,
                           size_t n_out, const mbd_node *outputs, mbd_err *err)
{
  compile_ctx cx;
  mbd_tape *t = NULL;
  int32_t *out_head = NULL, *out_next = NULL, *last = NULL, *slot = NULL, *freel = NULL;
  size_t i, k, n_const = 0, n_instr, n_free = 0, n_slots = 0;
  int nvars;

  memset(&cx, 0, sizeof cx);
  if (!g) { mbd_err_set(err, MBD_EINVAL, "tape: no graph"); return NULL; }
  if ((n_in && !inputs) || (n_out && !outputs)) {
    mbd_err_set(err, MBD_EINVAL, "tape: NULL input or output list");
    return NULL;
  }
  if (n_in > (size_t)INT32_MAX || n_out > (size_t)MBD_TAPE_MAX_INSTR) {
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

  /* Cone of the outputs in post-order. */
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
  n_instr = cx.n_order + n_out;

  /* Outputs grouped by the position of their node (linked lists). */
  out_head = mbd_malloc((cx.n_order ? cx.n_order : 1) * sizeof *out_head);
  out_next = mbd_malloc((n_out ? n_out : 1) * sizeof *out_next);
  last = mbd_malloc((cx.n_order ? cx.n_order : 1) * sizeof *last);
  t = mbd_calloc(1, sizeof *t);
  if (!out_head || !out_next || !last || !t) goto nomem;
  for (k = 0; k < cx.n_order; k++) out_head[k] = -1;
  for (i = n_out; i-- > 0;) {   /* reverse, so each list is in output order */
    int32_t p = cx.pos[outputs[i]];
    out_next[i] = out_head[p];
    out_head[p] = (int32_t)i;
  }
  for (k = 0; k < cx.n_order; k++)
    if (mbd_sym_node_op(g, cx.order[k]) == MBD_OP_CONST) n_const++;
  t->ins = mbd_malloc((n_instr ? n_instr : 1) * sizeof *t->ins);
  t->imm = mbd_malloc((n_const ? n_const : 1) * sizeof *t->imm);
  if (!t->ins || !t->imm) goto nomem;
  t->n_in = n_in;
  t->n_out = n_out;
  t->n_instr = n_instr;

  /* Pass 1: instructions on virtual registers (= order positions). */
  {
    size_t ni = 0, nc = 0;
    for (k = 0; k < cx.n_order; k++) {
      mbd_node n = cx.order[k];
      int op = (int)mbd_sym_node_op(g, n);
      tape_instr *I = &t->ins[ni++];
      int32_t o;
      int e;
      I->dst = (int32_t)k;
      I->a = I->b = I->c = 0;
      if (op == MBD_OP_VAR) {
        I->op = T_LOAD;
        I->a = cx.var_input[mbd_sym_var_index(g, n)];
      } else if (op == MBD_OP_CONST) {
        I->op = T_CONST;
        t->imm[nc] = mbd_sym_node_value(g, n);
        I->a = (int32_t)nc++;
      } else if (op == MBD_OP_POW && powi_exponent(g, mbd_sym_node_arg(g, n, 1), &e)) {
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
      for (o = out_head[k]; o >= 0; o = out_next[o]) {
        tape_instr *S = &t->ins[ni++];
        S->op = T_STORE;
        S->dst = o;
        S->a = (int32_t)k;
        S->b = S->c = 0;
      }
    }
  }

  /* Pass 2: last instruction reading each register. */
  for (k = 0; k < cx.n_order; k++) last[k] = -1;
  for (k = 0; k < n_instr; k++) {
    const tape_instr *I = &t->ins[k];
    int no = slot_operands(I->op);
    if (no > 0) last[I->a] = (int32_t)k;
    if (no > 1) last[I->b] = (int32_t)k;
    if (no > 2) last[I->c] = (int32_t)k;
  }

  /* Pass 3: registers -> slots.  Operands dying at k are freed before dst is
   * taken, so dst may reuse one of them. */
  slot = mbd_malloc((cx.n_order ? cx.n_order : 1) * sizeof *slot);
  freel = mbd_malloc((cx.n_order ? cx.n_order : 1) * sizeof *freel);
  if (!slot || !freel) goto nomem;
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
    if (I->op != T_STORE) {
      int32_t r = I->dst, s;
      s = n_free ? freel[--n_free] : (int32_t)n_slots++;
      slot[r] = s;
      I->dst = s;
      if (last[r] == -1) freel[n_free++] = s;   /* never read: free at once */
    }
  }
  t->work_size = n_slots;

  mbd_free(out_head);
  mbd_free(out_next);
  mbd_free(last);
  mbd_free(slot);
  mbd_free(freel);
  ctx_free(&cx);
  return t;

nomem:
  mbd_err_set(err, MBD_ENOMEM, "tape: out of memory");
fail:
  mbd_free(out_head);
  mbd_free(out_next);
  mbd_free(last);
  mbd_free(slot);
  mbd_free(freel);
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

void mbd_tape_eval(const mbd_tape *t, const double *in, double *out, double *w)
{
  const tape_instr *I = t->ins, *end = t->ins + t->n_instr;
  const double *imm = t->imm;
  for (; I < end; I++) {
    switch (I->op) {
    case T_LOAD:  w[I->dst] = in[I->a]; break;
    case T_CONST: w[I->dst] = imm[I->a]; break;
    case T_STORE: out[I->dst] = w[I->a]; break;
    case T_ADD:   w[I->dst] = w[I->a] + w[I->b]; break;
    case T_SUB:   w[I->dst] = w[I->a] - w[I->b]; break;
    case T_MUL:   w[I->dst] = w[I->a] * w[I->b]; break;
    case T_DIV:   w[I->dst] = w[I->a] / w[I->b]; break;
    case T_NEG:   w[I->dst] = -w[I->a]; break;
    case T_POW:   w[I->dst] = pow(w[I->a], w[I->b]); break;
    case T_POWI:  w[I->dst] = powi(w[I->a], I->b); break;
    case T_SIN:   w[I->dst] = sin(w[I->a]); break;
    case T_COS:   w[I->dst] = cos(w[I->a]); break;
    case T_TAN:   w[I->dst] = tan(w[I->a]); break;
    case T_EXP:   w[I->dst] = exp(w[I->a]); break;
    case T_LOG:   w[I->dst] = log(w[I->a]); break;
    case T_SQRT:  w[I->dst] = sqrt(w[I->a]); break;
    case T_ATAN2: w[I->dst] = atan2(w[I->a], w[I->b]); break;
    case T_ABS:   w[I->dst] = fabs(w[I->a]); break;
    case T_LT:    w[I->dst] = w[I->a] < w[I->b] ? 1.0 : 0.0; break;
    case T_LE:    w[I->dst] = w[I->a] <= w[I->b] ? 1.0 : 0.0; break;
    case T_GT:    w[I->dst] = w[I->a] > w[I->b] ? 1.0 : 0.0; break;
    case T_GE:    w[I->dst] = w[I->a] >= w[I->b] ? 1.0 : 0.0; break;
    case T_EQ:    w[I->dst] = w[I->a] == w[I->b] ? 1.0 : 0.0; break;
    case T_NE:    w[I->dst] = w[I->a] != w[I->b] ? 1.0 : 0.0; break;
    case T_AND:   w[I->dst] = (w[I->a] != 0.0 && w[I->b] != 0.0) ? 1.0 : 0.0; break;
    case T_OR:    w[I->dst] = (w[I->a] != 0.0 || w[I->b] != 0.0) ? 1.0 : 0.0; break;
    case T_NOT:   w[I->dst] = w[I->a] == 0.0 ? 1.0 : 0.0; break;
    case T_IF:    w[I->dst] = w[I->a] != 0.0 ? w[I->b] : w[I->c]; break;
    default: break;
    }
  }
}

void mbd_tape_eval_tangent(const mbd_tape *t, const double *in, const double *din,
                           double *out, double *dout, double *w)
{
  const tape_instr *I = t->ins, *end = t->ins + t->n_instr;
  const double *imm = t->imm;
  double *d = w + t->work_size;
  /* Each case computes value v and tangent dv from its operands before either
   * is written, because dst may share a slot with an operand. */
#define A  w[I->a]
#define B  w[I->b]
#define DA d[I->a]
#define DB d[I->b]
  for (; I < end; I++) {
    double v, dv, x, y;
    switch (I->op) {
    case T_LOAD:  v = in[I->a]; dv = din[I->a]; break;
    case T_CONST: v = imm[I->a]; dv = 0.0; break;
    case T_STORE: out[I->dst] = A; dout[I->dst] = DA; continue;
    case T_ADD:   v = A + B; dv = DA + DB; break;
    case T_SUB:   v = A - B; dv = DA - DB; break;
    case T_MUL:   v = A * B; dv = DA * B + A * DB; break;
    case T_DIV:   v = A / B; dv = (DA - v * DB) / B; break;
    case T_NEG:   v = -A; dv = -DA; break;
    case T_POW: {
      double dx = DA, dy = DB;
      x = A; y = B;
      v = pow(x, y);
      /* A constant exponent must stay finite for x <= 0 (integer y), and a
       * constant base must not divide by x. */
      if (dy == 0.0) dv = dx == 0.0 ? 0.0 : y * pow(x, y - 1.0) * dx;
      else if (dx == 0.0) dv = v * log(x) * dy;
      else dv = v * (dy * log(x) + y * dx / x);
      break;
    }
    case T_POWI:
      x = A;
      v = powi(x, I->b);
      dv = I->b == 0 ? 0.0 : I->b * powi(x, I->b - 1) * DA;
      break;
    case T_SIN:   x = A; v = sin(x); dv = cos(x) * DA; break;
    case T_COS:   x = A; v = cos(x); dv = -sin(x) * DA; break;
    case T_TAN:   v = tan(A); dv = (1.0 + v * v) * DA; break;
    case T_EXP:   v = exp(A); dv = v * DA; break;
    case T_LOG:   x = A; v = log(x); dv = DA / x; break;
    case T_SQRT:  v = sqrt(A); dv = 0.5 * DA / v; break;
    case T_ATAN2:
      x = A; y = B;
      v = atan2(x, y);
      dv = (y * DA - x * DB) / (x * x + y * y);
      break;
    case T_ABS:   x = A; v = fabs(x); dv = x < 0.0 ? -DA : DA; break;
    case T_LT:    v = A < B ? 1.0 : 0.0; dv = 0.0; break;
    case T_LE:    v = A <= B ? 1.0 : 0.0; dv = 0.0; break;
    case T_GT:    v = A > B ? 1.0 : 0.0; dv = 0.0; break;
    case T_GE:    v = A >= B ? 1.0 : 0.0; dv = 0.0; break;
    case T_EQ:    v = A == B ? 1.0 : 0.0; dv = 0.0; break;
    case T_NE:    v = A != B ? 1.0 : 0.0; dv = 0.0; break;
    case T_AND:   v = (A != 0.0 && B != 0.0) ? 1.0 : 0.0; dv = 0.0; break;
    case T_OR:    v = (A != 0.0 || B != 0.0) ? 1.0 : 0.0; dv = 0.0; break;
    case T_NOT:   v = A == 0.0 ? 1.0 : 0.0; dv = 0.0; break;
    case T_IF:
      if (A != 0.0) { v = B; dv = DB; }
      else { v = w[I->c]; dv = d[I->c]; }
      break;
    default: continue;
    }
    w[I->dst] = v;
    d[I->dst] = dv;
  }
#undef A
#undef B
#undef DA
#undef DB
}
