/* libmbd/sym/sym.h — symbolic expression graph.
 *
 * A graph (mbd_sym) owns hash-consed nodes: building the same expression twice
 * returns the same node id, so common subexpressions are shared without a
 * separate pass.  Node ids are small non-negative integers (indices into the
 * graph; stable across growth).  Constructors fold constants and apply the
 * simplifications that keep TMT expressions small (x*0, x*1, x+0, x-x, -(-x),
 * constant sums/products, sin/cos of constants, ...).  The arithmetic ones
 * assume finite operands (x*0 is 0 and x-x is 0 even where x is NaN or Inf:
 * the TMT derivatives are full of such terms, and a NaN that reaches the
 * state is refused by the integrator); the rewrites of comparisons, logical operators and
 * IF are exact for NaN operands (a NaN condition stays NaN, see
 * mbd_sym_eval_lt), so x < x, x == x, x and 0, x or 1 and if(c, a, a) are
 * kept.  Commutative operations
 * order their operands canonically so that a*b and b*a are one node.
 *
 * Errors are sticky: once an allocation fails or a limit is hit, every
 * constructor returns MBD_NODE_ERR and mbd_sym_status() tells why.  Passing
 * MBD_NODE_ERR as an operand yields MBD_NODE_ERR.  So a long construction can
 * be checked once at the end. */
#ifndef MBD_SYM_SYM_H
#define MBD_SYM_SYM_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "libmbd/util/err.h"

typedef int32_t mbd_node;
#define MBD_NODE_ERR ((mbd_node)-1)

/* The operator table: X(name, arity, infix-or-function text).
 * Comparisons and logical operators yield 1.0 (true) or 0.0 (false), and NaN
 * when an operand is NaN; any other non-zero value counts as true.  IF(c, a,
 * b) is a if c is true, b if c is 0, NaN if c is NaN (see mbd_sym_eval_lt).
 * POW is a real power (integer constant exponents are recognised by the tape).
 * The order of this list is part of the canonical ordering (do not reorder
 * without care; append new ops at the end). */
#define MBD_SYM_OPS(X)        \
  X(CONST, 0, "const")        \
  X(VAR,   0, "var")          \
  X(ADD,   2, "+")            \
  X(SUB,   2, "-")            \
  X(MUL,   2, "*")            \
  X(DIV,   2, "/")            \
  X(NEG,   1, "-")            \
  X(POW,   2, "^")            \
  X(SIN,   1, "sin")          \
  X(COS,   1, "cos")          \
  X(TAN,   1, "tan")          \
  X(EXP,   1, "exp")          \
  X(LOG,   1, "log")          \
  X(SQRT,  1, "sqrt")         \
  X(ATAN2, 2, "atan2")        \
  X(ABS,   1, "abs")          \
  X(LT,    2, "<")            \
  X(LE,    2, "<=")           \
  X(GT,    2, ">")            \
  X(GE,    2, ">=")           \
  X(EQ,    2, "==")           \
  X(NE,    2, "!=")           \
  X(AND,   2, "and")          \
  X(OR,    2, "or")           \
  X(NOT,   1, "not")          \
  X(IF,    3, "if")

typedef enum mbd_sym_op {
#define MBD_X_OP(name, arity, text) MBD_OP_##name,
  MBD_SYM_OPS(MBD_X_OP)
#undef MBD_X_OP
  MBD_OP_COUNT
} mbd_sym_op;

/* Truth values: the semantics of LT ... IF, the one definition that
 * mbd_sym_eval, constant folding and the tape interpreter all call.  A NaN
 * is neither true nor false, so every comparison and logical operator with a
 * NaN operand gives NaN (`0/0 > 1`, `0/0 == 0/0`, `not(0/0)`, `1 or 0/0` and
 * `0 and 0/0` are all NaN, where C would say false, false, false, true,
 * false), and IF with a NaN condition gives NaN (a NaN in the branch that is
 * not taken does not matter: IF(1, 2, 0/0) is 2).  The NaN thus reaches the
 * consumer of the condition (a fail or a guard: an error there) instead of
 * silently becoming true or false.  Infinities are ordinary ordered values.
 * One unordered test per operator; arithmetic is untouched. */
static inline double mbd_sym_eval_lt(double a, double b)
{
  return isunordered(a, b) ? NAN : a < b ? 1.0 : 0.0;
}
static inline double mbd_sym_eval_le(double a, double b)
{
  return isunordered(a, b) ? NAN : a <= b ? 1.0 : 0.0;
}
static inline double mbd_sym_eval_gt(double a, double b)
{
  return isunordered(a, b) ? NAN : a > b ? 1.0 : 0.0;
}
static inline double mbd_sym_eval_ge(double a, double b)
{
  return isunordered(a, b) ? NAN : a >= b ? 1.0 : 0.0;
}
static inline double mbd_sym_eval_eq(double a, double b)
{
  return isunordered(a, b) ? NAN : a == b ? 1.0 : 0.0;
}
static inline double mbd_sym_eval_ne(double a, double b)
{
  return isunordered(a, b) ? NAN : a != b ? 1.0 : 0.0;
}
static inline double mbd_sym_eval_and(double a, double b)
{
  return isunordered(a, b) ? NAN : (a != 0.0 && b != 0.0) ? 1.0 : 0.0;
}
static inline double mbd_sym_eval_or(double a, double b)
{
  return isunordered(a, b) ? NAN : (a != 0.0 || b != 0.0) ? 1.0 : 0.0;
}
static inline double mbd_sym_eval_not(double a)
{
  return isnan(a) ? NAN : a == 0.0 ? 1.0 : 0.0;
}
static inline double mbd_sym_eval_if(double c, double a, double b)
{
  return isnan(c) ? NAN : c != 0.0 ? a : b;
}

/* Arity and text of an operator (from the table above). */
int mbd_sym_op_arity(mbd_sym_op op);
const char *mbd_sym_op_text(mbd_sym_op op);

typedef struct mbd_sym mbd_sym;

/* Limits (refused with MBD_ELIMIT, never a crash). */
#define MBD_SYM_MAX_NODES  (1 << 24)   /* nodes per graph */
#define MBD_SYM_MAX_NAME   128         /* bytes in a variable name, not counting
                                          one trailing prime (the rate q' of a
                                          coordinate q of 128 bytes) */

mbd_sym *mbd_sym_alloc(void);          /* NULL when out of memory */
void mbd_sym_free(mbd_sym *g);

/* MBD_OK, or the sticky error (MBD_ENOMEM, MBD_ELIMIT) with a message. */
int mbd_sym_status(const mbd_sym *g, mbd_err *err);

/* ---- construction (all simplify and hash-cons) ---- */
mbd_node mbd_sym_const(mbd_sym *g, double value);   /* non-finite refused: ERR + EDOMAIN */
mbd_node mbd_sym_var(mbd_sym *g, const char *name); /* same name -> same node */
/* Generic constructor; unused operands are ignored (pass MBD_NODE_ERR or 0). */
mbd_node mbd_sym_make(mbd_sym *g, mbd_sym_op op, mbd_node a, mbd_node b, mbd_node c);

mbd_node mbd_sym_add(mbd_sym *g, mbd_node a, mbd_node b);
mbd_node mbd_sym_sub(mbd_sym *g, mbd_node a, mbd_node b);
mbd_node mbd_sym_mul(mbd_sym *g, mbd_node a, mbd_node b);
mbd_node mbd_sym_div(mbd_sym *g, mbd_node a, mbd_node b);
mbd_node mbd_sym_neg(mbd_sym *g, mbd_node a);
mbd_node mbd_sym_pow(mbd_sym *g, mbd_node a, mbd_node b);
mbd_node mbd_sym_unary(mbd_sym *g, mbd_sym_op op, mbd_node a);   /* SIN..ABS, NOT */
mbd_node mbd_sym_binary(mbd_sym *g, mbd_sym_op op, mbd_node a, mbd_node b);
mbd_node mbd_sym_if(mbd_sym *g, mbd_node cond, mbd_node a, mbd_node b);

/* ---- inspection ---- */
size_t mbd_sym_node_count(const mbd_sym *g);
mbd_sym_op mbd_sym_node_op(const mbd_sym *g, mbd_node n);
mbd_node mbd_sym_node_arg(const mbd_sym *g, mbd_node n, int i); /* i < arity */
double mbd_sym_node_value(const mbd_sym *g, mbd_node n);        /* CONST only */
int mbd_sym_is_const(const mbd_sym *g, mbd_node n, double *value);
/* Variables are numbered 0, 1, ... in order of first creation. */
int mbd_sym_var_count(const mbd_sym *g);
int mbd_sym_var_index(const mbd_sym *g, mbd_node n);         /* -1 if not a VAR */
mbd_node mbd_sym_var_node(const mbd_sym *g, int index);
const char *mbd_sym_var_name(const mbd_sym *g, int index);
mbd_node mbd_sym_find_var(const mbd_sym *g, const char *name); /* ERR if none */
/* 1 if the expression n depends on variable node v. */
int mbd_sym_depends(const mbd_sym *g, mbd_node n, mbd_node v);
/* Which variables a set of expressions depends on: used[i] = 1 for every
 * variable index i (mbd_sym_var_index) some root reaches, else 0 (used has
 * mbd_sym_var_count entries).  One pass over the graph: O(nodes).  MBD_ENOMEM
 * or MBD_EINVAL (an invalid root). */
int mbd_sym_vars_used(const mbd_sym *g, size_t n, const mbd_node *roots, unsigned char *used);

/* Size of a set of expressions: `dag` counts distinct nodes (with sharing),
 * `tree` counts nodes as if every use were a copy (saturates at 1e300). */
int mbd_sym_size(const mbd_sym *g, size_t n, const mbd_node *roots,
                 size_t *dag, double *tree);

/* ---- evaluation (reference, not fast: allocates a scratch array) ----
 * vars[i] is the value of variable i.  Returns MBD_OK or MBD_ENOMEM. */
int mbd_sym_eval(const mbd_sym *g, size_t n, const mbd_node *roots,
                 const double *vars, double *out);

/* ---- transformation ---- */
/* d f / d v for a VAR node v, memoised per (node, variable) pair so repeated
 * and higher derivatives reuse work.  Comparisons and logicals have derivative
 * 0; IF(c,a,b) -> IF(c,a',b'); ABS -> IF(x<0,-x',x'). */
mbd_node mbd_sym_diff(mbd_sym *g, mbd_node f, mbd_node v);
/* Replace each VAR node from[i] by to[i] everywhere in f (memoised per call). */
mbd_node mbd_sym_subst(mbd_sym *g, mbd_node f, size_t n, const mbd_node *from,
                       const mbd_node *to);

/* ---- text ---- */
/* Infix text with minimal parentheses that mbd_sym_parse reads back to the
 * same node.  Writes at most size bytes (NUL-terminated) and returns the
 * length the full text needs (like snprintf). */
size_t mbd_sym_print(const mbd_sym *g, mbd_node n, char *buf, size_t size);

/* Name resolution for the parser: called for every identifier (an identifier
 * may end in primes, e.g. "phi1'"); sets *out and returns 0, or returns
 * non-zero if the name is unknown (the parser then reports it with its
 * column).  With a NULL resolver every identifier becomes mbd_sym_var(name). */
typedef int (*mbd_sym_resolver)(void *ctx, mbd_sym *g, const char *name,
                                mbd_node *out);

#define MBD_SYM_MAX_DEPTH 256   /* parser nesting limit */

/* Parse an infix expression.  Grammar (lowest precedence first):
 *   expr   := or
 *   or     := and { ("or" | "||") and }
 *   and    := not { ("and" | "&&") not }
 *   not    := ("not" | "!") not | cmp
 *   cmp    := sum [ ("<" | "<=" | ">" | ">=" | "==" | "!=") sum ]
 *   sum    := prod { ("+" | "-") prod }
 *   prod   := unary { ("*" | "/") unary }
 *   unary  := ("-" | "+") unary | power
 *   power  := atom [ "^" unary ]          (right associative; -x^2 = -(x^2))
 *   atom   := number | name | name "(" args ")" | "(" expr ")"
 * Functions: sin cos tan exp log sqrt abs atan2(y,x) if(c,a,b) min(a,b) max(a,b);
 * the constant pi.  On error returns MBD_NODE_ERR, sets err (code
 * MBD_ESYNTAX or MBD_ENAME, message "column C: ...") and *column (1-based)
 * when column is not NULL. */
mbd_node mbd_sym_parse(mbd_sym *g, const char *text, mbd_sym_resolver resolve,
                       void *ctx, int *column, mbd_err *err);

/* The words the parser gives a meaning of its own: the constant pi, the
 * operator words and, or, not, and the function names above.  Returns what
 * the name is ("the built-in constant", "an operator word", "a built-in
 * function"), or NULL for a name free for parameters and coordinates.  (pi
 * is always the constant, and/or/not always operators, and a function name
 * followed by "(" always the call, so a variable of such a name could not be
 * referred to consistently: the model compiler refuses them.) */
const char *mbd_sym_reserved(const char *name);

#endif
