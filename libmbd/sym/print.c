/* libmbd/sym/print.c — infix printer (mbd_sym_print), the inverse of
 * mbd_sym_parse.
 *
 * Parentheses follow the parser's grammar exactly (sym.h), so printing and
 * reparsing rebuilds the same operator tree and therefore, by hash-consing,
 * the same node.  One deliberate extra: a negation (or negative constant)
 * that is the right operand of a binary operator or the operand of another
 * negation is parenthesised, "a - (-b)", "x*(-2.5)", "2^(-x)", rather than
 * the legal but hard to read "a - -b".
 *
 * Constants are printed with the shortest of %.15g, %.16g, %.17g that reads
 * back to the same double (so 0.1 prints as "0.1", never lossy).
 *
 * Limits (the text is then not parseable, but printing never crashes):
 * subtrees nested deeper than PRINT_MAX_DEPTH print as "...", and output
 * stops with "..." after PRINT_MAX_LEN bytes — a shared DAG can expand to a
 * tree of astronomic size.  Variable names are printed verbatim; names that
 * are not identifiers, or that are keywords (pi, and, or, not), do not read
 * back as the same variable. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/sym/sym.h"

#define PRINT_MAX_DEPTH 10000
#define PRINT_MAX_LEN ((size_t)1 << 26)

/* Precedence levels of the grammar, loosest first. */
enum { P_OR = 1, P_AND, P_NOT, P_CMP, P_SUM, P_PROD, P_UNARY, P_POWER, P_ATOM };

typedef struct out {
  const mbd_sym *g;
  char *buf;
  size_t size, len;
  int cut;                /* PRINT_MAX_LEN reached */
} out;

static void put(out *o, const char *s, size_t n)
{
  if (o->size > 0 && o->len < o->size - 1) {
    size_t room = o->size - 1 - o->len;
    memcpy(o->buf + o->len, s, n < room ? n : room);
  }
  o->len += n;
}

static void puts_(out *o, const char *s) { put(o, s, strlen(s)); }

static int valid(const mbd_sym *g, mbd_node n)
{
  return n >= 0 && (size_t)n < mbd_sym_node_count(g);
}

static int prec(const mbd_sym *g, mbd_node n)
{
  if (!valid(g, n)) return P_ATOM;
  switch (mbd_sym_node_op(g, n)) {
  case MBD_OP_CONST: return signbit(mbd_sym_node_value(g, n)) ? P_UNARY : P_ATOM;
  case MBD_OP_ADD: case MBD_OP_SUB: return P_SUM;
  case MBD_OP_MUL: case MBD_OP_DIV: return P_PROD;
  case MBD_OP_NEG: return P_UNARY;
  case MBD_OP_POW: return P_POWER;
  case MBD_OP_LT: case MBD_OP_LE: case MBD_OP_GT: case MBD_OP_GE:
  case MBD_OP_EQ: case MBD_OP_NE: return P_CMP;
  case MBD_OP_AND: return P_AND;
  case MBD_OP_OR: return P_OR;
  case MBD_OP_NOT: return P_NOT;
  default: return P_ATOM;   /* VAR, functions, IF */
  }
}

static void put_num(out *o, double v)
{
  char b[40];
  int digits;
  for (digits = 15; digits < 17; digits++) {
    snprintf(b, sizeof b, "%.*g", digits, v);
    if (strtod(b, NULL) == v) break;
  }
  if (digits == 17) snprintf(b, sizeof b, "%.17g", v);
  puts_(o, b);
}

static void emit(out *o, mbd_node n, int depth);

/* Print child n where the grammar needs precedence >= need; wrap_neg also
 * parenthesises a negation (see the file comment). */
static void child(out *o, mbd_node n, int need, int wrap_neg, int depth)
{
  int pr = prec(o->g, n);
  if (pr < need || (wrap_neg && pr == P_UNARY)) {
    put(o, "(", 1);
    emit(o, n, depth + 1);
    put(o, ")", 1);
  } else {
    emit(o, n, depth + 1);
  }
}

static void emit(out *o, mbd_node n, int depth)
{
  const mbd_sym *g = o->g;
  int op;                 /* mbd_sym_op */
  int i, ar;
  if (o->len >= PRINT_MAX_LEN) {
    if (!o->cut) puts_(o, "...");
    o->cut = 1;
    return;
  }
  if (depth > PRINT_MAX_DEPTH) {
    puts_(o, "...");
    return;
  }
  if (!valid(g, n)) {
    puts_(o, "<invalid>");
    return;
  }
  op = mbd_sym_node_op(g, n);
  switch (op) {
  case MBD_OP_CONST:
    put_num(o, mbd_sym_node_value(g, n));
    return;
  case MBD_OP_VAR: {
    const char *name = mbd_sym_var_name(g, mbd_sym_var_index(g, n));
    puts_(o, name ? name : "<var>");
    return;
  }
  case MBD_OP_NEG:
    put(o, "-", 1);
    child(o, mbd_sym_node_arg(g, n, 0), P_UNARY, 1, depth);
    return;
  case MBD_OP_NOT:
    puts_(o, "not ");
    child(o, mbd_sym_node_arg(g, n, 0), P_NOT, 0, depth);
    return;
  case MBD_OP_ADD: case MBD_OP_SUB: case MBD_OP_MUL: case MBD_OP_DIV:
  case MBD_OP_POW: case MBD_OP_LT: case MBD_OP_LE: case MBD_OP_GT:
  case MBD_OP_GE: case MBD_OP_EQ: case MBD_OP_NE: case MBD_OP_AND:
  case MBD_OP_OR: {
    /* left/right precedence needed; wrap negations on the right of
     * arithmetic operators only (after "<" a "-" reads naturally) */
    int self = prec(g, n), left = self, right = self + 1, wrap = 0;
    const char *text = mbd_sym_op_text(op);
    switch (op) {
    case MBD_OP_ADD: case MBD_OP_SUB: case MBD_OP_MUL: case MBD_OP_DIV:
      wrap = 1;
      break;
    case MBD_OP_POW:       /* atom ^ unary */
      left = P_ATOM;
      right = P_UNARY;
      wrap = 1;
      break;
    case MBD_OP_AND: case MBD_OP_OR:
      break;
    default:               /* comparisons: sum op sum, no chaining */
      left = right = P_SUM;
      break;
    }
    child(o, mbd_sym_node_arg(g, n, 0), left, 0, depth);
    if (op == MBD_OP_MUL || op == MBD_OP_DIV || op == MBD_OP_POW) {
      puts_(o, text);
    } else {
      put(o, " ", 1);
      puts_(o, text);
      put(o, " ", 1);
    }
    child(o, mbd_sym_node_arg(g, n, 1), right, wrap, depth);
    return;
  }
  default:                 /* functions and if(c, a, b) */
    ar = mbd_sym_op_arity(op);
    puts_(o, mbd_sym_op_text(op));
    put(o, "(", 1);
    for (i = 0; i < ar; i++) {
      if (i) put(o, ", ", 2);
      child(o, mbd_sym_node_arg(g, n, i), P_OR, 0, depth);
    }
    put(o, ")", 1);
    return;
  }
}

size_t mbd_sym_print(const mbd_sym *g, mbd_node n, char *buf, size_t size)
{
  out o;
  o.g = g;
  o.buf = buf;
  o.size = buf ? size : 0;
  o.len = 0;
  o.cut = 0;
  if (!g) puts_(&o, "<invalid>");
  else emit(&o, n, 0);
  if (o.size > 0) o.buf[o.len < o.size ? o.len : o.size - 1] = '\0';
  return o.len;
}
