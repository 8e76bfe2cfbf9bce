/* libmbd/sym/parse.c — infix expression parser (mbd_sym_parse).
 *
 * Recursive descent over the grammar documented in sym.h, one token of
 * lookahead.  Left-associative chains (a+b+c, a*b*c, a and b and c) are loops,
 * so only real nesting — parentheses, function calls, prefix operators and the
 * right side of "^" — costs stack; it is bounded by MBD_SYM_MAX_DEPTH.  The
 * parser itself allocates nothing: names are copied to a stack buffer, nodes
 * live in the graph.  Nodes built before a syntax error stay in the graph as
 * unreferenced (harmless) entries; a syntax error never makes the graph's
 * status sticky.
 *
 * Columns are 1-based byte offsets of the offending token; the end of the
 * text is at column strlen(text) + 1 (so "  " is "column 3: empty
 * expression").  A failing graph constructor (out of memory, node limit) is
 * reported with the graph's code and message prefixed by the column of the
 * construct being built; a graph that was already in error when the parse
 * started is reported with its own message and *column = 0.
 * Beyond the grammar: the text is limited to PARSE_MAX_TEXT bytes and names
 * to MBD_SYM_MAX_NAME bytes plus one trailing prime (MBD_ELIMIT); a number running into a letter,
 * digit or '.' ("3x", "1e", "1.2.3", "0x1F") is "malformed number", one that
 * overflows a double ("1e999") is "number out of range" (MBD_ESYNTAX). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/sym/sym.h"

#define PARSE_MAX_TEXT 65536       /* bytes of expression text */
#define PARSE_SHOW 40              /* bytes of a token quoted in a message */
#define PARSE_PI 3.14159265358979323846

enum tok {
  T_END, T_NUM, T_NAME, T_LP, T_RP, T_COMMA,
  T_PLUS, T_MINUS, T_STAR, T_SLASH, T_CARET,
  T_LT, T_LE, T_GT, T_GE, T_EQ, T_NE,
  T_AND, T_OR, T_NOT, T_BAD
};

typedef struct parser {
  mbd_sym *g;
  const char *s;          /* the text (NUL-terminated) */
  size_t pos;             /* scan position just after the current token */
  int tk;                 /* current token */
  size_t at, len;         /* its byte offset and length */
  double num;             /* its value when T_NUM */
  int depth;              /* current nesting */
  mbd_sym_resolver resolve;
  void *ctx;
  int *column;
  mbd_err *err;
} parser;

/* Built-in functions: min/max are lowered to if(a<b,a,b) / if(a>b,a,b). */
enum { F_UNARY, F_ATAN2, F_IF, F_MIN, F_MAX };
static const struct func {
  const char *name;
  int kind, nargs;
  int op;                 /* mbd_sym_op */
} funcs[] = {
  {"sin", F_UNARY, 1, MBD_OP_SIN},   {"cos", F_UNARY, 1, MBD_OP_COS},
  {"tan", F_UNARY, 1, MBD_OP_TAN},   {"exp", F_UNARY, 1, MBD_OP_EXP},
  {"log", F_UNARY, 1, MBD_OP_LOG},   {"sqrt", F_UNARY, 1, MBD_OP_SQRT},
  {"abs", F_UNARY, 1, MBD_OP_ABS},   {"atan2", F_ATAN2, 2, MBD_OP_ATAN2},
  {"min", F_MIN, 2, MBD_OP_LT},      {"max", F_MAX, 2, MBD_OP_GT},
  {"if", F_IF, 3, MBD_OP_IF},
};

const char *mbd_sym_reserved(const char *name)
{
  size_t k;
  if (!name) return NULL;
  if (!strcmp(name, "pi")) return "the built-in constant";
  if (!strcmp(name, "and") || !strcmp(name, "or") || !strcmp(name, "not"))
    return "an operator word";
  for (k = 0; k < sizeof funcs / sizeof funcs[0]; k++)
    if (!strcmp(funcs[k].name, name)) return "a built-in function";
  return NULL;
}

static int is_digit(int c) { return c >= '0' && c <= '9'; }
static int is_alpha(int c)
{
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
}
static int is_alnum(int c) { return is_alpha(c) || is_digit(c); }
static int is_space(int c)
{
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' ||
         c == '\f';
}
static unsigned char at_(const parser *p, size_t i)
{
  return (unsigned char)p->s[i];
}

/* Record an error at byte offset `at`; always returns MBD_NODE_ERR. */
#if defined(__GNUC__)
__attribute__((format(printf, 4, 5)))
#endif
static mbd_node fail(parser *p, int code, size_t at, const char *fmt, ...)
{
  char msg[MBD_ERR_MSG_SIZE];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  if (p->column) *p->column = (int)at + 1;
  mbd_err_set(p->err, code, "column %d: %s", (int)at + 1, msg);
  return MBD_NODE_ERR;
}

/* A constructor returned MBD_NODE_ERR: report the graph's sticky error. */
static mbd_node graph_fail(parser *p, size_t at)
{
  mbd_err e;
  int code = mbd_sym_status(p->g, &e);
  if (code == MBD_OK) /* not expected: a constructor failed without cause */
    return fail(p, MBD_EINVAL, at, "graph constructor failed");
  return fail(p, code, at, "%s", e.msg);
}

static mbd_node mk(parser *p, mbd_node n, size_t at)
{
  return n == MBD_NODE_ERR ? graph_fail(p, at) : n;
}

/* The current token quoted for a message ("unexpected '...'"). */
static mbd_node unexpected(parser *p)
{
  unsigned char c = at_(p, p->at);
  if (p->tk == T_END)
    return fail(p, MBD_ESYNTAX, p->at, "unexpected end of expression");
  if (p->tk == T_BAD && (c < 0x20 || c >= 0x7f))
    return fail(p, MBD_ESYNTAX, p->at, "unexpected '\\x%02x'", c);
  return fail(p, MBD_ESYNTAX, p->at, "unexpected '%.*s'%s",
              (int)(p->len < PARSE_SHOW ? p->len : PARSE_SHOW), p->s + p->at,
              p->len > PARSE_SHOW ? "..." : "");
}

/* Scan the next token into p->tk/at/len (and num); 0 or -1 on a lexical
 * error (malformed or out-of-range number), already reported. */
static int next(parser *p)
{
  size_t i = p->pos;
  unsigned char c;
  while (is_space(at_(p, i))) i++;
  p->at = i;
  c = at_(p, i);
  if (c == '\0') {
    p->tk = T_END;
  } else if (is_digit(c) || (c == '.' && is_digit(at_(p, i + 1)))) {
    size_t end;
    char *stop;
    while (is_digit(at_(p, i))) i++;
    if (at_(p, i) == '.') {
      i++;
      while (is_digit(at_(p, i))) i++;
    }
    if (at_(p, i) == 'e' || at_(p, i) == 'E') {
      size_t j = i + 1;
      if (at_(p, j) == '+' || at_(p, j) == '-') j++;
      if (is_digit(at_(p, j))) {
        while (is_digit(at_(p, j))) j++;
        i = j;
      }
    }
    end = i;
    /* "3x", "1e", "1.2.3", "0x10": a number must not run into a name */
    while (is_alnum(at_(p, i)) || at_(p, i) == '.') i++;
    if (i > end) {
      fail(p, MBD_ESYNTAX, p->at, "malformed number '%.*s'",
           (int)(i - p->at < PARSE_SHOW ? i - p->at : PARSE_SHOW),
           p->s + p->at);
      return -1;
    }
    /* The scanned form is a subset of strtod's decimal syntax, so strtod
     * stops exactly at `end` (no hex, inf or nan can start with a digit). */
    p->num = strtod(p->s + p->at, &stop);
    if (stop != p->s + end || !isfinite(p->num)) {
      fail(p, MBD_ESYNTAX, p->at, "number out of range '%.*s'",
           (int)(end - p->at < PARSE_SHOW ? end - p->at : PARSE_SHOW),
           p->s + p->at);
      return -1;
    }
    p->tk = T_NUM;
  } else if (is_alpha(c)) {
    size_t n;
    while (is_alnum(at_(p, i))) i++;
    while (at_(p, i) == '\'') i++;
    n = i - p->at;
    p->tk = T_NAME;
    if (n == 3 && !memcmp(p->s + p->at, "and", 3)) p->tk = T_AND;
    else if (n == 2 && !memcmp(p->s + p->at, "or", 2)) p->tk = T_OR;
    else if (n == 3 && !memcmp(p->s + p->at, "not", 3)) p->tk = T_NOT;
  } else {
    unsigned char d = at_(p, i + 1);
    i++;
    switch (c) {
    case '(': p->tk = T_LP; break;
    case ')': p->tk = T_RP; break;
    case ',': p->tk = T_COMMA; break;
    case '+': p->tk = T_PLUS; break;
    case '-': p->tk = T_MINUS; break;
    case '*': p->tk = T_STAR; break;
    case '/': p->tk = T_SLASH; break;
    case '^': p->tk = T_CARET; break;
    case '<': p->tk = d == '=' ? (i++, T_LE) : T_LT; break;
    case '>': p->tk = d == '=' ? (i++, T_GE) : T_GT; break;
    case '!': p->tk = d == '=' ? (i++, T_NE) : T_NOT; break;
    case '=': p->tk = d == '=' ? (i++, T_EQ) : T_BAD; break;
    case '&': p->tk = d == '&' ? (i++, T_AND) : T_BAD; break;
    case '|': p->tk = d == '|' ? (i++, T_OR) : T_BAD; break;
    default: p->tk = T_BAD; break;
    }
  }
  p->len = i - p->at;
  p->pos = i;
  return 0;
}

/* Nesting guard: entered for "(", calls, prefix operators and "^". */
static int enter(parser *p, size_t at)
{
  if (++p->depth > MBD_SYM_MAX_DEPTH) {
    fail(p, MBD_ELIMIT, at, "expression nested too deeply");
    return -1;
  }
  return 0;
}

static mbd_node p_or(parser *p);

static mbd_node p_call(parser *p, const char *name, size_t at)
{
  const struct func *f = NULL;
  mbd_node arg[3] = {MBD_NODE_ERR, MBD_NODE_ERR, MBD_NODE_ERR}, r, c;
  int nargs = 0;
  size_t k;
  for (k = 0; k < sizeof funcs / sizeof funcs[0]; k++)
    if (!strcmp(funcs[k].name, name)) f = &funcs[k];
  if (!f) return fail(p, MBD_ESYNTAX, at, "unknown function '%s'", name);
  if (enter(p, at) || next(p) /* the "(" */ || next(p)) return MBD_NODE_ERR;
  if (p->tk != T_RP) {
    for (;;) {
      mbd_node a = p_or(p);
      if (a == MBD_NODE_ERR) return a;
      if (nargs < 3) arg[nargs] = a;
      nargs++;
      if (p->tk != T_COMMA) break;
      if (next(p)) return MBD_NODE_ERR;
    }
  }
  if (p->tk != T_RP)
    return fail(p, MBD_ESYNTAX, p->at, "expected ')' after argument list");
  if (nargs != f->nargs)
    return fail(p, MBD_ESYNTAX, at, "%s takes %d argument%s, got %d", name,
                f->nargs, f->nargs == 1 ? "" : "s", nargs);
  switch (f->kind) {
  case F_UNARY: r = mbd_sym_unary(p->g, f->op, arg[0]); break;
  case F_ATAN2: r = mbd_sym_binary(p->g, MBD_OP_ATAN2, arg[0], arg[1]); break;
  case F_IF: r = mbd_sym_if(p->g, arg[0], arg[1], arg[2]); break;
  default: /* min, max */
    c = mbd_sym_binary(p->g, f->op, arg[0], arg[1]);
    r = c == MBD_NODE_ERR ? c : mbd_sym_if(p->g, c, arg[0], arg[1]);
    break;
  }
  if (mk(p, r, at) == MBD_NODE_ERR || next(p)) return MBD_NODE_ERR;
  p->depth--;
  return r;
}

static mbd_node p_name(parser *p)
{
  char name[MBD_SYM_MAX_NAME + 2];
  size_t at = p->at, i = p->pos;
  mbd_node r;
  /* the limit does not count one trailing prime (a rate) */
  if (p->len - (at_(p, at + p->len - 1) == '\'') > MBD_SYM_MAX_NAME)
    return fail(p, MBD_ELIMIT, at, "name longer than %d bytes",
                MBD_SYM_MAX_NAME);
  memcpy(name, p->s + at, p->len);
  name[p->len] = '\0';
  while (is_space(at_(p, i))) i++;
  if (at_(p, i) == '(') return p_call(p, name, at);
  if (!strcmp(name, "pi")) {
    r = mk(p, mbd_sym_const(p->g, PARSE_PI), at);
  } else if (!p->resolve) {
    r = mk(p, mbd_sym_var(p->g, name), at);
  } else {
    r = MBD_NODE_ERR;
    if (p->resolve(p->ctx, p->g, name, &r))
      return fail(p, MBD_ENAME, at, "unknown name '%s'", name);
    if (r < 0 || (size_t)r >= mbd_sym_node_count(p->g)) {
      if (mbd_sym_status(p->g, NULL) != MBD_OK) return graph_fail(p, at);
      return fail(p, MBD_EINVAL, at, "resolver gave no valid node for '%s'",
                  name);
    }
  }
  if (r == MBD_NODE_ERR || next(p)) return MBD_NODE_ERR;
  return r;
}

static mbd_node p_atom(parser *p)
{
  mbd_node r;
  size_t at = p->at;
  switch (p->tk) {
  case T_NUM:
    r = mk(p, mbd_sym_const(p->g, p->num), at);
    return r == MBD_NODE_ERR || next(p) ? MBD_NODE_ERR : r;
  case T_NAME:
    return p_name(p);
  case T_LP:
    if (enter(p, at) || next(p)) return MBD_NODE_ERR;
    r = p_or(p);
    if (r == MBD_NODE_ERR) return r;
    if (p->tk != T_RP) return fail(p, MBD_ESYNTAX, p->at, "expected ')'");
    if (next(p)) return MBD_NODE_ERR;
    p->depth--;
    return r;
  default:
    return unexpected(p);
  }
}

static mbd_node p_unary(parser *p);

static mbd_node p_power(parser *p)
{
  mbd_node a = p_atom(p), b;
  size_t at = p->at;
  if (a == MBD_NODE_ERR || p->tk != T_CARET) return a;
  if (enter(p, at) || next(p)) return MBD_NODE_ERR;
  b = p_unary(p);
  if (b == MBD_NODE_ERR) return b;
  p->depth--;
  return mk(p, mbd_sym_pow(p->g, a, b), at);
}

static mbd_node p_unary(parser *p)
{
  mbd_node a;
  size_t at = p->at;
  int tk = p->tk;
  if (tk != T_MINUS && tk != T_PLUS) return p_power(p);
  if (enter(p, at) || next(p)) return MBD_NODE_ERR;
  a = p_unary(p);
  if (a == MBD_NODE_ERR) return a;
  p->depth--;
  return tk == T_PLUS ? a : mk(p, mbd_sym_neg(p->g, a), at);
}

static mbd_node p_prod(parser *p)
{
  mbd_node a = p_unary(p), b;
  while (a != MBD_NODE_ERR && (p->tk == T_STAR || p->tk == T_SLASH)) {
    size_t at = p->at;
    int tk = p->tk;
    if (next(p)) return MBD_NODE_ERR;
    b = p_unary(p);
    if (b == MBD_NODE_ERR) return b;
    a = mk(p, tk == T_STAR ? mbd_sym_mul(p->g, a, b) : mbd_sym_div(p->g, a, b),
           at);
  }
  return a;
}

static mbd_node p_sum(parser *p)
{
  mbd_node a = p_prod(p), b;
  while (a != MBD_NODE_ERR && (p->tk == T_PLUS || p->tk == T_MINUS)) {
    size_t at = p->at;
    int tk = p->tk;
    if (next(p)) return MBD_NODE_ERR;
    b = p_prod(p);
    if (b == MBD_NODE_ERR) return b;
    a = mk(p, tk == T_PLUS ? mbd_sym_add(p->g, a, b) : mbd_sym_sub(p->g, a, b),
           at);
  }
  return a;
}

/* Comparisons do not chain: "a < b < c" stops at the second "<". */
static mbd_node p_cmp(parser *p)
{
  mbd_node a = p_sum(p), b;
  size_t at = p->at;
  int op;                 /* mbd_sym_op */
  if (a == MBD_NODE_ERR) return a;
  switch (p->tk) {
  case T_LT: op = MBD_OP_LT; break;
  case T_LE: op = MBD_OP_LE; break;
  case T_GT: op = MBD_OP_GT; break;
  case T_GE: op = MBD_OP_GE; break;
  case T_EQ: op = MBD_OP_EQ; break;
  case T_NE: op = MBD_OP_NE; break;
  default: return a;
  }
  if (next(p)) return MBD_NODE_ERR;
  b = p_sum(p);
  if (b == MBD_NODE_ERR) return b;
  return mk(p, mbd_sym_binary(p->g, op, a, b), at);
}

static mbd_node p_not(parser *p)
{
  mbd_node a;
  size_t at = p->at;
  if (p->tk != T_NOT) return p_cmp(p);
  if (enter(p, at) || next(p)) return MBD_NODE_ERR;
  a = p_not(p);
  if (a == MBD_NODE_ERR) return a;
  p->depth--;
  return mk(p, mbd_sym_unary(p->g, MBD_OP_NOT, a), at);
}

static mbd_node p_and(parser *p)
{
  mbd_node a = p_not(p), b;
  while (a != MBD_NODE_ERR && p->tk == T_AND) {
    size_t at = p->at;
    if (next(p)) return MBD_NODE_ERR;
    b = p_not(p);
    if (b == MBD_NODE_ERR) return b;
    a = mk(p, mbd_sym_binary(p->g, MBD_OP_AND, a, b), at);
  }
  return a;
}

static mbd_node p_or(parser *p)
{
  mbd_node a = p_and(p), b;
  while (a != MBD_NODE_ERR && p->tk == T_OR) {
    size_t at = p->at;
    if (next(p)) return MBD_NODE_ERR;
    b = p_and(p);
    if (b == MBD_NODE_ERR) return b;
    a = mk(p, mbd_sym_binary(p->g, MBD_OP_OR, a, b), at);
  }
  return a;
}

mbd_node mbd_sym_parse(mbd_sym *g, const char *text, mbd_sym_resolver resolve,
                       void *ctx, int *column, mbd_err *err)
{
  parser p;
  mbd_node r;
  size_t n = 0;
  if (column) *column = 0;
  if (!g || !text) {
    mbd_err_set(err, MBD_EINVAL, "mbd_sym_parse: NULL %s", g ? "text" : "graph");
    return MBD_NODE_ERR;
  }
  memset(&p, 0, sizeof p);
  p.g = g;
  p.s = text;
  p.resolve = resolve;
  p.ctx = ctx;
  p.column = column;
  p.err = err;
  /* an earlier sticky error concerns no column of this text */
  if (mbd_sym_status(g, err) != MBD_OK) return MBD_NODE_ERR;
  while (n <= PARSE_MAX_TEXT && text[n]) n++;
  if (n > PARSE_MAX_TEXT)
    return fail(&p, MBD_ELIMIT, PARSE_MAX_TEXT,
                "expression longer than %d bytes", PARSE_MAX_TEXT);
  if (next(&p)) return MBD_NODE_ERR;
  if (p.tk == T_END) return fail(&p, MBD_ESYNTAX, p.at, "empty expression");
  r = p_or(&p);
  if (r != MBD_NODE_ERR && p.tk != T_END) return unexpected(&p);
  return r;
}
