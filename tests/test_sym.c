/* tests/test_sym.c — the symbolic graph: hash-consing, simplification,
 * differentiation (against finite differences and hand-derived partials),
 * evaluation, substitution, size, deep chains and every error path.
 *
 * Expressions are described once as small test-side trees (pool `P`) that
 * are evaluated directly in C, independently of the library, and built into
 * the graph through the public constructors. */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

#include "libmbd/sym/sym.h"
#include "libmbd/sym/sym_internal.h"
#include "libmbd/util/alloc.h"
#include "tests/tap.h"

/* ---- seeded RNG (xorshift64*) ---- */

static uint64_t rng_state = 0x9E3779B97F4A7C15ULL;

static double urand(double lo, double hi)
{
  rng_state ^= rng_state >> 12;
  rng_state ^= rng_state << 25;
  rng_state ^= rng_state >> 27;
  return lo + (hi - lo) * ((double)((rng_state * 2685821657736338717ULL) >> 11) / 9007199254740992.0);
}

/* ---- test-side expression trees ---- */

typedef struct tx {
  int op, a, b, c;
  double v;
} tx;

static tx P[8192];
static int np;

static int t_new(int op, int a, int b, int c, double v)
{
  P[np].op = op;
  P[np].a = a;
  P[np].b = b;
  P[np].c = c;
  P[np].v = v;
  return np++;
}

static int t_c(double v) { return t_new(MBD_OP_CONST, -1, -1, -1, v); }
static int t_v(int i) { return t_new(MBD_OP_VAR, i, -1, -1, 0); }
static int t1(int op, int a) { return t_new(op, a, -1, -1, 0); }
static int t2(int op, int a, int b) { return t_new(op, a, b, -1, 0); }

#define TADD(a, b) t2(MBD_OP_ADD, a, b)
#define TSUB(a, b) t2(MBD_OP_SUB, a, b)
#define TMUL(a, b) t2(MBD_OP_MUL, a, b)
#define TDIV(a, b) t2(MBD_OP_DIV, a, b)
#define TPOW(a, b) t2(MBD_OP_POW, a, b)
#define TNEG(a) t1(MBD_OP_NEG, a)
#define TSIN(a) t1(MBD_OP_SIN, a)
#define TCOS(a) t1(MBD_OP_COS, a)
#define TTAN(a) t1(MBD_OP_TAN, a)
#define TEXP(a) t1(MBD_OP_EXP, a)
#define TLOG(a) t1(MBD_OP_LOG, a)
#define TSQRT(a) t1(MBD_OP_SQRT, a)
#define TABS(a) t1(MBD_OP_ABS, a)
#define TNOT(a) t1(MBD_OP_NOT, a)
#define TATAN2(a, b) t2(MBD_OP_ATAN2, a, b)
#define TIF(c, a, b) t_new(MBD_OP_IF, c, a, b, 0)

static double t_eval(int t, const double *v)
{
  const tx *n = &P[t];
  double a = 0, b = 0, c = 0;
  if (n->op == MBD_OP_CONST) return n->v;
  if (n->op == MBD_OP_VAR) return v[n->a];
  if (n->a >= 0) a = t_eval(n->a, v);
  if (n->b >= 0) b = t_eval(n->b, v);
  if (n->c >= 0) c = t_eval(n->c, v);
  switch (n->op) {
  case MBD_OP_ADD: return a + b;
  case MBD_OP_SUB: return a - b;
  case MBD_OP_MUL: return a * b;
  case MBD_OP_DIV: return a / b;
  case MBD_OP_NEG: return -a;
  case MBD_OP_POW: return pow(a, b);
  case MBD_OP_SIN: return sin(a);
  case MBD_OP_COS: return cos(a);
  case MBD_OP_TAN: return tan(a);
  case MBD_OP_EXP: return exp(a);
  case MBD_OP_LOG: return log(a);
  case MBD_OP_SQRT: return sqrt(a);
  case MBD_OP_ATAN2: return atan2(a, b);
  case MBD_OP_ABS: return fabs(a);
  }
  /* truth values: NaN in, NaN out (for IF only the condition counts) */
  if (isnan(a) || (n->op != MBD_OP_NOT && n->op != MBD_OP_IF && isnan(b))) return NAN;
  switch (n->op) {
  case MBD_OP_LT: return a < b;
  case MBD_OP_LE: return a <= b;
  case MBD_OP_GT: return a > b;
  case MBD_OP_GE: return a >= b;
  case MBD_OP_EQ: return a == b;
  case MBD_OP_NE: return a != b;
  case MBD_OP_AND: return a != 0 && b != 0;
  case MBD_OP_OR: return a != 0 || b != 0;
  case MBD_OP_NOT: return a == 0;
  case MBD_OP_IF: return a != 0 ? b : c;
  }
  return NAN;
}

static mbd_node t_build(mbd_sym *g, int t, const mbd_node *vars)
{
  const tx *n = &P[t];
  int ar;
  mbd_node a, b, c;
  if (n->op == MBD_OP_CONST) return mbd_sym_const(g, n->v);
  if (n->op == MBD_OP_VAR) return vars[n->a];
  ar = mbd_sym_op_arity(n->op);
  a = t_build(g, n->a, vars);
  b = ar > 1 ? t_build(g, n->b, vars) : MBD_NODE_ERR;
  c = ar > 2 ? t_build(g, n->c, vars) : MBD_NODE_ERR;
  if (ar == 1) return mbd_sym_unary(g, n->op, a);
  if (ar == 2) return mbd_sym_binary(g, n->op, a, b);
  return mbd_sym_if(g, a, b, c);
}

/* ---- graph helpers ---- */

static mbd_sym *G;
static mbd_node X, Y, Z, VN[3];
static int tX, tY, tZ;

#define C(v) mbd_sym_const(G, v)
#define ADD(a, b) mbd_sym_add(G, a, b)
#define SUB(a, b) mbd_sym_sub(G, a, b)
#define MUL(a, b) mbd_sym_mul(G, a, b)
#define DIV(a, b) mbd_sym_div(G, a, b)
#define NEG(a) mbd_sym_neg(G, a)
#define POW(a, b) mbd_sym_pow(G, a, b)
#define UN(op, a) mbd_sym_unary(G, MBD_OP_##op, a)
#define BIN(op, a, b) mbd_sym_binary(G, MBD_OP_##op, a, b)
#define IF(c, a, b) mbd_sym_if(G, c, a, b)

static double ev(mbd_sym *g, mbd_node n, const double *vars)
{
  double out = NAN;
  if (mbd_sym_eval(g, 1, &n, vars, &out) != MBD_OK) return NAN;
  return out;
}

static void rand_point(double *v, int n)
{
  int i;
  for (i = 0; i < n; i++) v[i] = urand(-2.2, 2.2);
}

/* Simplification check: t built through the constructors must be the node
 * `want` (whose operator is want_op), and keep t's value at random points. */
static void simp(const char *what, int t, mbd_node want, int want_op)
{
  mbd_node got = t_build(G, t, VN);
  int k, ok = got == want && got >= 0 && (int)mbd_sym_node_op(G, got) == want_op;
  double worst = 0;
  for (k = 0; k < 8; k++) {
    double v[3], a, b;
    rand_point(v, 3);
    a = ev(G, got, v);
    b = t_eval(t, v);
    if (!(fabs(a - b) <= 1e-13 * (1 + fabs(b)))) ok = 0, worst = a - b;
  }
  tap_ok(ok, "simplify %s (node %d, want %d, op %s, value diff %g)", what, got, want,
         mbd_sym_op_text(mbd_sym_node_op(G, got)), worst);
}

/* Equal values, NaN equal to NaN. */
static int same_value(double a, double b)
{
  return isnan(a) ? isnan(b) : !isnan(b) && fabs(a - b) <= 1e-13 * (1 + fabs(b));
}

/* simp for a rule on comparisons, logical operators or IF, which must be
 * exact for NaN operands too: also at points where x, y or z is NaN. */
static void simp_nan(const char *what, int t, mbd_node want, int want_op)
{
  mbd_node got = t_build(G, t, VN);
  int k, ok = 1, nan_out = 0;
  double va = 0, vb = 0;
  simp(what, t, want, want_op);
  for (k = 0; k < 3 * 4; k++) {
    double v[3];
    rand_point(v, 3);
    if (k % 4 < 3) v[k % 4] = NAN;   /* one NaN operand, or none */
    nan_out += isnan(t_eval(t, v));
    if (!same_value(ev(G, got, v), t_eval(t, v))) ok = 0, va = ev(G, got, v), vb = t_eval(t, v);
  }
  char bad[96] = "";
  if (!ok) snprintf(bad, sizeof bad, "; graph %g, reference %g", va, vb);
  tap_ok(ok, "simplify %s: the same value where an operand is NaN (%d of 12 points NaN%s)", what,
         nan_out, bad);
}

/* ---- op table, variables, hash-consing ---- */

static void test_table(void)
{
  int op, ok = 1;
  for (op = 0; op < MBD_OP_COUNT; op++) {
    int ar = mbd_sym_op_arity(op);
    const char *t = mbd_sym_op_text(op);
    if (ar < 0 || ar > 3 || !t || !*t) ok = 0;
  }
  tap_ok(ok, "every operator has arity 0..3 and a text");
  tap_ok(mbd_sym_op_arity(MBD_OP_VAR) == 0 && mbd_sym_op_arity(MBD_OP_NEG) == 1 &&
         mbd_sym_op_arity(MBD_OP_ATAN2) == 2 && mbd_sym_op_arity(MBD_OP_IF) == 3,
         "arity of VAR, NEG, ATAN2, IF is 0, 1, 2, 3");
  tap_ok(strcmp(mbd_sym_op_text(MBD_OP_LE), "<=") == 0 &&
         strcmp(mbd_sym_op_text(MBD_OP_ATAN2), "atan2") == 0 &&
         strcmp(mbd_sym_op_text(MBD_OP_AND), "and") == 0, "texts of LE, ATAN2, AND");
  tap_ok(mbd_sym_op_arity(MBD_OP_COUNT) == -1 && mbd_sym_op_text(MBD_OP_COUNT) == NULL &&
         mbd_sym_op_arity(-3) == -1, "out-of-range operator: arity -1, text NULL");
}

static void test_vars(void)
{
  mbd_node x2 = mbd_sym_var(G, "x");
  tap_ok(X >= 0 && Y >= 0 && Z >= 0 && X != Y && Y != Z, "three distinct variables");
  tap_ok(x2 == X && mbd_sym_var_count(G) == 3, "same name gives the same node, count 3");
  tap_ok(mbd_sym_var_index(G, X) == 0 && mbd_sym_var_index(G, Z) == 2 &&
         mbd_sym_var_node(G, 1) == Y && strcmp(mbd_sym_var_name(G, 2), "z") == 0,
         "variable index, node and name");
  tap_ok(mbd_sym_find_var(G, "y") == Y && mbd_sym_find_var(G, "w") == MBD_NODE_ERR,
         "find_var finds y, not w");
  tap_ok(mbd_sym_node_op(G, X) == MBD_OP_VAR && mbd_sym_var_index(G, C(2.5)) == -1,
         "VAR op; a constant is not a variable");
}

static void test_hashcons(void)
{
  size_t n0;
  mbd_node e1, e2, lt1, lt2;
  tap_ok(ADD(X, Y) == ADD(Y, X), "x+y and y+x are one node");
  tap_ok(MUL(X, Z) == MUL(Z, X), "x*z and z*x are one node");
  lt1 = BIN(LT, X, Y);
  lt2 = BIN(LT, Y, Z);
  tap_ok(BIN(EQ, X, Y) == BIN(EQ, Y, X) && BIN(NE, X, Z) == BIN(NE, Z, X),
         "EQ and NE commute");
  tap_ok(BIN(AND, lt1, lt2) == BIN(AND, lt2, lt1) && BIN(OR, lt1, lt2) == BIN(OR, lt2, lt1),
         "AND and OR commute");
  tap_ok(SUB(X, Y) != SUB(Y, X) && BIN(LT, X, Y) != BIN(LT, Y, X) &&
         BIN(ATAN2, X, Y) != BIN(ATAN2, Y, X) && POW(X, Y) != POW(Y, X) &&
         DIV(X, Y) != DIV(Y, X), "non-commutative ops keep operand order");
  tap_ok(ADD(X, Y) != MUL(X, Y) && UN(SIN, X) != UN(COS, X) && C(2.385) != C(2.386),
         "distinct expressions are distinct nodes");
  tap_ok(C(2.385) == C(2.385) && C(-0.0) == C(0.0), "constants hash by value, -0 is 0");
  e1 = UN(SIN, ADD(MUL(C(1.7), X), DIV(Y, UN(EXP, Z))));
  n0 = mbd_sym_node_count(G);
  e2 = UN(SIN, ADD(DIV(Y, UN(EXP, Z)), MUL(X, C(1.7))));
  tap_ok(e1 == e2 && mbd_sym_node_count(G) == n0,
         "rebuilding an expression (commuted) returns it, node count unchanged (%zu)", n0);
  tap_ok(mbd_sym_node_op(G, e1) == MBD_OP_SIN && mbd_sym_node_arg(G, e1, 0) >= 0 &&
         mbd_sym_node_arg(G, e1, 1) == MBD_NODE_ERR,
         "inspection: op and operands of sin(...)");
  {
    double v = 0;
    tap_ok(mbd_sym_is_const(G, C(-3.25), &v) && v == -3.25 &&
           mbd_sym_node_value(G, C(-3.25)) == -3.25 && !mbd_sym_is_const(G, X, &v) &&
           isnan(mbd_sym_node_value(G, X)), "is_const and node_value");
  }
}

/* ---- simplifications ---- */

static void test_simplify(void)
{
  int x = tX, y = tY, z = tZ;
  mbd_node lt = BIN(LT, X, Y);
  simp("x+0 -> x", TADD(x, t_c(0)), X, MBD_OP_VAR);
  simp("0+x -> x", TADD(t_c(0), x), X, MBD_OP_VAR);
  simp("x-0 -> x", TSUB(x, t_c(0)), X, MBD_OP_VAR);
  simp("0-x -> -x", TSUB(t_c(0), x), NEG(X), MBD_OP_NEG);
  simp("(x*y)-(y*x) -> 0", TSUB(TMUL(x, y), TMUL(y, x)), C(0), MBD_OP_CONST);
  simp("x*0 -> 0", TMUL(x, t_c(0)), C(0), MBD_OP_CONST);
  simp("0*sin(y) -> 0", TMUL(t_c(0), TSIN(y)), C(0), MBD_OP_CONST);
  simp("x*1 -> x", TMUL(x, t_c(1)), X, MBD_OP_VAR);
  simp("1*y -> y", TMUL(t_c(1), y), Y, MBD_OP_VAR);
  simp("x*-1 -> -x", TMUL(x, t_c(-1)), NEG(X), MBD_OP_NEG);
  simp("x/1 -> x", TDIV(x, t_c(1)), X, MBD_OP_VAR);
  simp("x/-1 -> -x", TDIV(x, t_c(-1)), NEG(X), MBD_OP_NEG);
  simp("0/(y+7.3) -> 0", TDIV(t_c(0), TADD(y, t_c(7.3))), C(0), MBD_OP_CONST);
  simp("(x+z)/(z+x) -> 1", TDIV(TADD(x, z), TADD(z, x)), C(1), MBD_OP_CONST);
  simp("-(-x) -> x", TNEG(TNEG(x)), X, MBD_OP_VAR);
  simp("-(2.5) -> -2.5", TNEG(t_c(2.5)), C(-2.5), MBD_OP_CONST);
  simp("x^0 -> 1", TPOW(x, t_c(0)), C(1), MBD_OP_CONST);
  simp("x^1 -> x", TPOW(x, t_c(1)), X, MBD_OP_VAR);
  simp("1^y -> 1", TPOW(t_c(1), y), C(1), MBD_OP_CONST);
  simp("(-x)*(-y) -> x*y", TMUL(TNEG(x), TNEG(y)), MUL(X, Y), MBD_OP_MUL);
  simp("x+(-y) -> x-y", TADD(x, TNEG(y)), SUB(X, Y), MBD_OP_SUB);
  simp("(-y)+x -> x-y", TADD(TNEG(y), x), SUB(X, Y), MBD_OP_SUB);
  simp("x-(-y) -> x+y", TSUB(x, TNEG(y)), ADD(X, Y), MBD_OP_ADD);
  simp("(-x)*y -> -(x*y)", TMUL(TNEG(x), y), NEG(MUL(X, Y)), MBD_OP_NEG);
  simp("x*(-y) -> -(x*y)", TMUL(x, TNEG(y)), NEG(MUL(X, Y)), MBD_OP_NEG);
  simp("(-x)/(-y) -> x/y", TDIV(TNEG(x), TNEG(y)), DIV(X, Y), MBD_OP_DIV);
  simp("x/(-y) -> -(x/y)", TDIV(x, TNEG(y)), NEG(DIV(X, Y)), MBD_OP_NEG);
  simp("2.5*(1.5*x) -> 3.75*x", TMUL(t_c(2.5), TMUL(t_c(1.5), x)), MUL(C(3.75), X),
       MBD_OP_MUL);
  simp("(x*1.5)*2.5 -> 3.75*x", TMUL(TMUL(x, t_c(1.5)), t_c(2.5)), MUL(X, C(3.75)),
       MBD_OP_MUL);
  simp("2.5*(-x) -> -2.5*x", TMUL(t_c(2.5), TNEG(x)), MUL(C(-2.5), X), MBD_OP_MUL);
  simp("1.25+(x+2.5) -> 3.75+x", TADD(t_c(1.25), TADD(x, t_c(2.5))), ADD(C(3.75), X),
       MBD_OP_ADD);
  simp("-(x-y) -> y-x", TNEG(TSUB(x, y)), SUB(Y, X), MBD_OP_SUB);
  simp("(-x)-y -> -(x+y)", TSUB(TNEG(x), y), NEG(ADD(X, Y)), MBD_OP_NEG);
  simp("sin(0.7) folded", TSIN(t_c(0.7)), C(sin(0.7)), MBD_OP_CONST);
  simp("cos(0.7) folded", TCOS(t_c(0.7)), C(cos(0.7)), MBD_OP_CONST);
  simp("sin(-x) -> -sin(x)", TSIN(TNEG(x)), NEG(UN(SIN, X)), MBD_OP_NEG);
  simp("cos(-x) -> cos(x)", TCOS(TNEG(x)), UN(COS, X), MBD_OP_COS);
  simp("tan(-x) -> -tan(x)", TTAN(TNEG(x)), NEG(UN(TAN, X)), MBD_OP_NEG);
  simp("abs(-x) -> abs(x)", TABS(TNEG(x)), UN(ABS, X), MBD_OP_ABS);
  simp("abs(abs(x)) -> abs(x)", TABS(TABS(x)), UN(ABS, X), MBD_OP_ABS);
  simp_nan("not(not(x<y)) -> x<y", TNOT(TNOT(t2(MBD_OP_LT, x, y))), lt, MBD_OP_LT);
  simp_nan("not(not(x)) kept (x not 0/1)", TNOT(TNOT(x)), UN(NOT, UN(NOT, X)), MBD_OP_NOT);
  simp_nan("if(1.3, x, y) -> x", TIF(t_c(1.3), x, y), X, MBD_OP_VAR);
  simp_nan("if(0, x, y) -> y", TIF(t_c(0), x, y), Y, MBD_OP_VAR);
  simp_nan("if(not(x<y), y, z) -> if(x<y, z, y)", TIF(TNOT(t2(MBD_OP_LT, x, y)), y, z),
           IF(lt, Z, Y), MBD_OP_IF);
  simp_nan("and(2.5, x<y) -> x<y", t2(MBD_OP_AND, t_c(2.5), t2(MBD_OP_LT, x, y)), lt, MBD_OP_LT);
  simp_nan("and(2.5, x) kept (x not 0/1)", t2(MBD_OP_AND, t_c(2.5), x), BIN(AND, C(2.5), X),
           MBD_OP_AND);
  simp_nan("or(0, x<y) -> x<y", t2(MBD_OP_OR, t_c(0), t2(MBD_OP_LT, x, y)), lt, MBD_OP_LT);
  simp_nan("and(x<y, x<y) -> x<y", t2(MBD_OP_AND, t2(MBD_OP_LT, x, y), t2(MBD_OP_LT, x, y)), lt,
           MBD_OP_LT);
  /* rewrites that would drop a NaN operand are not made: each of these is
   * NaN where x (or y, z) is, so it stays an operation */
  simp_nan("if(x<y, z, z) kept (NaN where x<y is)", TIF(t2(MBD_OP_LT, x, y), z, z),
           IF(lt, Z, Z), MBD_OP_IF);
  simp_nan("x<x kept", t2(MBD_OP_LT, x, x), BIN(LT, X, X), MBD_OP_LT);
  simp_nan("x>=x kept", t2(MBD_OP_GE, x, x), BIN(GE, X, X), MBD_OP_GE);
  simp_nan("x==x kept", t2(MBD_OP_EQ, x, x), BIN(EQ, X, X), MBD_OP_EQ);
  simp_nan("x!=x kept", t2(MBD_OP_NE, x, x), BIN(NE, X, X), MBD_OP_NE);
  simp_nan("and(x, 0) kept", t2(MBD_OP_AND, x, t_c(0)), BIN(AND, X, C(0)), MBD_OP_AND);
  simp_nan("and(0, x<y) kept", t2(MBD_OP_AND, t_c(0), t2(MBD_OP_LT, x, y)), BIN(AND, C(0), lt),
           MBD_OP_AND);
  simp_nan("or(y, -0.5) kept", t2(MBD_OP_OR, y, t_c(-0.5)), BIN(OR, Y, C(-0.5)), MBD_OP_OR);
  simp_nan("or(1, x<y) kept", t2(MBD_OP_OR, t_c(1), t2(MBD_OP_LT, x, y)), BIN(OR, C(1), lt),
           MBD_OP_OR);
}

/* NaN operands of comparisons, logical operators and IF: NaN, in
 * mbd_sym_eval and in the graph built by the constructors (nothing is folded
 * away), against the test-side reference. */
static void test_nan_truth(void)
{
  const double nan = NAN;
  int nn = TDIV(t_c(0), t_c(0)), one = t_c(1), zero = t_c(0), x = tX, y = tY;
  struct { const char *what; int t; double want; } c[] = {
    {"0/0 and 1", t2(MBD_OP_AND, nn, one), nan},
    {"1 and 0/0", t2(MBD_OP_AND, one, nn), nan},
    {"0 and 0/0", t2(MBD_OP_AND, zero, nn), nan},
    {"0/0 and 1 > 0", t2(MBD_OP_AND, nn, t2(MBD_OP_GT, one, zero)), nan},
    {"1 or 0/0", t2(MBD_OP_OR, one, nn), nan},
    {"0/0 or 0", t2(MBD_OP_OR, nn, zero), nan},
    {"not(0/0)", TNOT(nn), nan},
    {"not(not(0/0 > 1))", TNOT(TNOT(t2(MBD_OP_GT, nn, one))), nan},
    {"0/0 > 1", t2(MBD_OP_GT, nn, one), nan},
    {"0/0 >= 1", t2(MBD_OP_GE, nn, one), nan},
    {"1 < 0/0", t2(MBD_OP_LT, one, nn), nan},
    {"0/0 <= 1", t2(MBD_OP_LE, nn, one), nan},
    {"0/0 == 0/0", t2(MBD_OP_EQ, nn, nn), nan},
    {"0/0 != 0/0", t2(MBD_OP_NE, nn, nn), nan},
    {"0/0 != 1", t2(MBD_OP_NE, nn, one), nan},
    {"(0/0 > 1) or 0.3 > 0.1", t2(MBD_OP_OR, t2(MBD_OP_GT, nn, one), t2(MBD_OP_GT, t_c(0.3), t_c(0.1))), nan},
    {"if(0/0, 1, 2)", TIF(nn, one, t_c(2)), nan},
    {"if(0/0 > 1, 2, 2)", TIF(t2(MBD_OP_GT, nn, one), t_c(2), t_c(2)), nan},
    {"min(0/0, 1) = if(0/0 < 1, 0/0, 1)", TIF(t2(MBD_OP_LT, nn, one), nn, one), nan},
    {"if(1, 2.5, 0/0): the branch not taken does not count", TIF(one, t_c(2.5), nn), 2.5},
    {"if(x > 9, 0/0, 2.5) at x = 1", TIF(t2(MBD_OP_GT, x, t_c(9)), nn, t_c(2.5)), 2.5},
    {"1/0 > 1: Inf is ordered", t2(MBD_OP_GT, TDIV(one, zero), one), 1.0},
    {"-1/0 < 0 and 1/0 != 0", t2(MBD_OP_AND, t2(MBD_OP_LT, TDIV(t_c(-1), zero), zero),
                                  t2(MBD_OP_NE, TDIV(one, zero), zero)), 1.0},
    {"x and y at x = 0/0 (a NaN variable)", t2(MBD_OP_AND, x, y), nan},
    {"x < y at y = 0/0", t2(MBD_OP_LT, y, x), nan},
  };
  size_t i;
  for (i = 0; i < sizeof c / sizeof *c; i++) {
    double v[3] = {1.0, 0.5, 0.0}, got, ref;
    mbd_node n = t_build(G, c[i].t, VN);
    if (strstr(c[i].what, "a NaN variable")) v[0] = NAN;
    if (strstr(c[i].what, "at y = 0/0")) v[1] = NAN;
    got = ev(G, n, v);
    ref = t_eval(c[i].t, v);
    tap_ok(n >= 0 && same_value(got, c[i].want) && same_value(ref, c[i].want) &&
               (!isnan(c[i].want) || !mbd_sym_is_const(G, n, NULL)),
           "NaN truth: %s is %g (graph %g, %s)", c[i].what, c[i].want, got,
           mbd_sym_is_const(G, n, NULL) ? "folded" : "not folded");
  }
}

/* Constant folding of every operator, and refusal to fold to NaN/Inf. */
static void test_fold(void)
{
  static const int un[] = {MBD_OP_NEG, MBD_OP_SIN, MBD_OP_COS, MBD_OP_TAN, MBD_OP_EXP,
                           MBD_OP_LOG, MBD_OP_SQRT, MBD_OP_ABS, MBD_OP_NOT};
  static const int bin[] = {MBD_OP_ADD, MBD_OP_SUB, MBD_OP_MUL, MBD_OP_DIV, MBD_OP_POW,
                            MBD_OP_ATAN2, MBD_OP_LT, MBD_OP_LE, MBD_OP_GT, MBD_OP_GE,
                            MBD_OP_EQ, MBD_OP_NE, MBD_OP_AND, MBD_OP_OR};
  size_t i;
  int ok = 1;
  double v;
  mbd_node n;
  for (i = 0; i < sizeof un / sizeof *un; i++) {
    int t = t1(un[i], t_c(0.6180339887));
    n = t_build(G, t, VN);
    if (!mbd_sym_is_const(G, n, &v) || v != t_eval(t, NULL)) ok = 0;
  }
  tap_ok(ok, "every unary op of a constant is folded to the exact value");
  ok = 1;
  for (i = 0; i < sizeof bin / sizeof *bin; i++) {
    int t = t2(bin[i], t_c(2.385), t_c(1.25)), u = t2(bin[i], t_c(1.25), t_c(1.25));
    n = t_build(G, t, VN);
    if (!mbd_sym_is_const(G, n, &v) || v != t_eval(t, NULL)) ok = 0;
    n = t_build(G, u, VN);
    if (!mbd_sym_is_const(G, n, &v) || v != t_eval(u, NULL)) ok = 0;
  }
  tap_ok(ok, "every binary op of constants is folded to the exact value");
  tap_ok(mbd_sym_is_const(G, IF(C(0), C(1.5), C(2.5)), &v) && v == 2.5,
         "if(0, 1.5, 2.5) folds to 2.5");
  n = UN(LOG, C(-1));
  tap_ok(mbd_sym_node_op(G, n) == MBD_OP_LOG && isnan(ev(G, n, NULL)),
         "log(-1) is not folded; evaluates to NaN");
  n = DIV(C(1), C(0));
  tap_ok(mbd_sym_node_op(G, n) == MBD_OP_DIV && isinf(ev(G, n, NULL)),
         "1/0 is not folded; evaluates to Inf");
  n = DIV(C(0), C(0));
  tap_ok(mbd_sym_node_op(G, n) == MBD_OP_DIV && isnan(ev(G, n, NULL)),
         "0/0 is neither folded nor simplified to 0");
  n = DIV(X, C(0));
  tap_ok(mbd_sym_node_op(G, n) == MBD_OP_DIV, "x/0 is kept");
  tap_ok(mbd_sym_node_op(G, UN(SQRT, C(-2))) == MBD_OP_SQRT &&
         mbd_sym_node_op(G, POW(C(-8), C(1.0 / 3))) == MBD_OP_POW &&
         mbd_sym_node_op(G, UN(EXP, C(1000))) == MBD_OP_EXP &&
         mbd_sym_node_op(G, MUL(C(1e200), C(1e200))) == MBD_OP_MUL,
         "sqrt(-2), (-8)^(1/3), exp(1000), 1e200*1e200 are not folded");
  tap_ok(mbd_sym_status(G, NULL) == MBD_OK, "non-folding leaves the graph healthy");
}

/* ---- differentiation ---- */

/* 4-point central difference of t_eval in variable i. */
static double fd(int t, double *v, int i, double *fmax)
{
  double x0 = v[i], h = 1e-5 * (1 + fabs(x0)), f[4];
  int k;
  static const double off[4] = {-2, -1, 1, 2};
  for (k = 0; k < 4; k++) {
    v[i] = x0 + off[k] * h;
    f[k] = t_eval(t, v);
    if (fabs(f[k]) > *fmax) *fmax = fabs(f[k]);
  }
  v[i] = x0;
  return (f[0] - 8 * f[1] + 8 * f[2] - f[3]) / (12 * h);
}

/* Same, of a graph node. */
static double fd_node(mbd_sym *g, mbd_node n, double *v, int i, double *fmax)
{
  double x0 = v[i], h = 1e-5 * (1 + fabs(x0)), f[4];
  int k;
  static const double off[4] = {-2, -1, 1, 2};
  for (k = 0; k < 4; k++) {
    v[i] = x0 + off[k] * h;
    f[k] = ev(g, n, v);
    if (fabs(f[k]) > *fmax) *fmax = fabs(f[k]);
  }
  v[i] = x0;
  return (f[0] - 8 * f[1] + 8 * f[2] - f[3]) / (12 * h);
}

static int fd_close(double d, double ref, double fmax, double x0)
{
  double h = 1e-5 * (1 + fabs(x0));
  return isfinite(d) && fabs(d - ref) <= 1e-6 * (1 + fabs(ref)) + 1e-14 * (1 + fmax) / h;
}

static void test_diff_corpus(void)
{
  int x = tX, y = tY, z = tZ, corpus[40], n = 0, k;
  int sq = TADD(TMUL(x, x), TMUL(y, y));
  corpus[n++] = TADD(TMUL(x, y), z);
  corpus[n++] = TSUB(x, TMUL(y, z));
  corpus[n++] = TDIV(x, TADD(TMUL(y, y), t_c(0.5)));
  corpus[n++] = TNEG(TMUL(TMUL(x, y), z));
  corpus[n++] = TPOW(TADD(TMUL(x, x), t_c(1.1)), y);
  corpus[n++] = TPOW(x, t_c(3));
  corpus[n++] = TPOW(TADD(TMUL(x, x), t_c(0.3)), t_c(-2.5));
  corpus[n++] = TSIN(TMUL(x, y));
  corpus[n++] = TCOS(TADD(x, z));
  corpus[n++] = TTAN(TMUL(t_c(0.4), x));
  corpus[n++] = TEXP(TMUL(TMUL(x, y), t_c(0.5)));
  corpus[n++] = TLOG(TADD(sq, t_c(0.2)));
  corpus[n++] = TSQRT(TADD(TADD(TMUL(x, x), TMUL(z, z)), t_c(0.4)));
  corpus[n++] = TATAN2(y, x);
  corpus[n++] = TATAN2(TADD(TMUL(x, z), t_c(0.3)), TSUB(y, t_c(3.1)));
  corpus[n++] = TABS(TSUB(x, y));
  corpus[n++] = TIF(t2(MBD_OP_LT, x, y), TMUL(x, z), TMUL(y, y));
  corpus[n++] = TIF(t2(MBD_OP_AND, t2(MBD_OP_GE, x, y), t2(MBD_OP_GT, z, t_c(0))),
                    TSIN(x), TCOS(y));
  corpus[n++] = TADD(TADD(TADD(t2(MBD_OP_LT, x, y), t2(MBD_OP_LE, x, z)),
                          TADD(t2(MBD_OP_GT, y, z), t2(MBD_OP_GE, y, x))),
                     TADD(t2(MBD_OP_EQ, x, y), t2(MBD_OP_NE, x, z)));
  corpus[n++] = TMUL(TNOT(t2(MBD_OP_LT, x, y)), TMUL(x, z));
  corpus[n++] = TIF(t2(MBD_OP_OR, t2(MBD_OP_LT, x, t_c(0)), t2(MBD_OP_GT, y, t_c(0))),
                    TEXP(z), TMUL(x, y));
  corpus[n++] = TSIN(TMUL(TCOS(x), TEXP(y)));
  corpus[n++] = TPOW(TEXP(x), y);
  corpus[n++] = TLOG(TADD(t_c(1), TEXP(TMUL(x, y))));
  corpus[n++] = TMUL(TSQRT(TADD(sq, t_c(0.01))), TATAN2(y, x));
  corpus[n++] = TMUL(TTAN(TSIN(x)), y);
  corpus[n++] = TDIV(TSUB(x, y), TADD(sq, t_c(1)));
  corpus[n++] = TPOW(TADD(TSIN(x), t_c(2)), TCOS(y));
  corpus[n++] = TADD(TNEG(TDIV(x, TADD(TMUL(z, z), t_c(1)))), TMUL(TABS(y), x));
  corpus[n++] = TMUL(TEXP(TNEG(TMUL(x, x))), TCOS(TMUL(t_c(3.17), y)));
  corpus[n++] = TIF(t2(MBD_OP_GT, TABS(x), t_c(1)), TPOW(x, t_c(2)), TMUL(x, y));
  corpus[n++] = TSUB(TPOW(y, t_c(4)), TMUL(t_c(2.5), TPOW(z, t_c(-1))));
  corpus[n++] = TIF(TNOT(t2(MBD_OP_LT, y, z)), TDIV(TSIN(z), TADD(sq, t_c(0.7))), TNEG(x));
  for (k = 0; k < n; k++) {
    mbd_node f = t_build(G, corpus[k], VN), d[3];
    int p, i, ok_f = f >= 0, ok_d = 1;
    for (i = 0; i < 3; i++) {
      d[i] = mbd_sym_diff(G, f, VN[i]);
      if (d[i] < 0) ok_d = 0;
    }
    for (p = 0; p < 12; p++) {
      double v[3], fv, tv;
      rand_point(v, 3);
      fv = ev(G, f, v);
      tv = t_eval(corpus[k], v);
      if (!(fabs(fv - tv) <= 1e-12 * (1 + fabs(tv)))) ok_f = 0;
      for (i = 0; i < 3 && ok_d; i++) {
        double fmax = 0, ref = fd(corpus[k], v, i, &fmax), dv = ev(G, d[i], v);
        if (!fd_close(dv, ref, fmax, v[i])) {
          ok_d = 0;
          tap_diag("corpus %d d/d%s at (%g, %g, %g): %.15g vs fd %.15g", k,
                   mbd_sym_var_name(G, i), v[0], v[1], v[2], dv, ref);
        }
      }
    }
    tap_ok(ok_f && ok_d, "corpus %d: value matches direct evaluation and d/dx, d/dy, "
           "d/dz match 4-point differences at 12 points", k);
  }
  tap_ok(n >= 25, "derivative corpus has %d expressions", n);
}

static void test_diff_second(void)
{
  int x = tX, y = tY;
  struct { int t, i, j; const char *what; } cs[5];
  int k, n = 0;
  cs[n].t = TMUL(TSIN(TMUL(x, y)), TEXP(x)); cs[n].i = 0; cs[n].j = 0;
  cs[n++].what = "d2/dx2 sin(xy) exp(x)";
  cs[n].t = TMUL(TSIN(TMUL(x, y)), TEXP(x)); cs[n].i = 0; cs[n].j = 1;
  cs[n++].what = "d2/dxdy sin(xy) exp(x)";
  cs[n].t = TPOW(TADD(TMUL(x, x), t_c(1.1)), y); cs[n].i = 1; cs[n].j = 0;
  cs[n++].what = "d2/dydx (x^2+1.1)^y";
  cs[n].t = TATAN2(y, TADD(x, t_c(3.3))); cs[n].i = 0; cs[n].j = 0;
  cs[n++].what = "d2/dx2 atan2(y, x+3.3)";
  cs[n].t = TTAN(TMUL(t_c(0.4), x)); cs[n].i = 0; cs[n].j = 0;
  cs[n++].what = "d2/dx2 tan(0.4x)";
  for (k = 0; k < n; k++) {
    mbd_node f = t_build(G, cs[k].t, VN);
    mbd_node di = mbd_sym_diff(G, f, VN[cs[k].i]);
    mbd_node dij = mbd_sym_diff(G, di, VN[cs[k].j]);
    mbd_node dji = mbd_sym_diff(G, mbd_sym_diff(G, f, VN[cs[k].j]), VN[cs[k].i]);
    int p, ok = dij >= 0 && dji >= 0;
    for (p = 0; p < 10 && ok; p++) {
      double v[3], fmax = 0, ref, a, b;
      rand_point(v, 3);
      ref = fd_node(G, di, v, cs[k].j, &fmax);
      a = ev(G, dij, v);
      b = ev(G, dji, v);
      ok = fd_close(a, ref, fmax, v[cs[k].j]) && fabs(a - b) <= 1e-12 * (1 + fabs(a));
    }
    tap_ok(ok, "%s matches differences of the first derivative, mixed order "
           "symmetric", cs[k].what);
  }
}

static void test_memo(void)
{
  mbd_node f = UN(SIN, MUL(ADD(X, C(0.3)), UN(EXP, Y))), d1, d2, d0;
  size_t n;
  d1 = mbd_sym_diff(G, f, X);
  n = mbd_sym_node_count(G);
  d2 = mbd_sym_diff(G, f, X);
  tap_ok(d1 >= 0 && d1 == d2 && mbd_sym_node_count(G) == n,
         "differentiating twice returns the same node, no new nodes");
  d0 = mbd_sym_diff(G, f, Z);
  tap_ok(d0 == C(0), "derivative by a variable f does not depend on is the 0 node");
  tap_ok(mbd_sym_diff(G, X, X) == C(1) && mbd_sym_diff(G, X, Y) == C(0) &&
         mbd_sym_diff(G, C(2.7), X) == C(0), "dx/dx = 1, dx/dy = 0, dc/dx = 0");
  tap_ok(mbd_sym_diff(G, ADD(X, Y), X) == C(1) &&
         mbd_sym_diff(G, MUL(C(2.5), X), X) == C(2.5),
         "d(x+y)/dx = 1 and d(2.5x)/dx = 2.5 exactly (simplified)");
  tap_ok(mbd_sym_diff(G, UN(SIN, X), X) == UN(COS, X), "d sin(x)/dx is the node cos(x)");
}

/* ---- compass walker ---- */

enum { XH, YH, PHI1, PHI2, W, CC, L, R, XF, NW };

/* Hand-derived partials of the six kinematic expressions. */
static void walker_grad(int e, const double *q, double *gr)
{
  double p1 = q[PHI1], p2 = q[PHI2], w = q[W], c = q[CC], lr = q[L] - q[R];
  memset(gr, 0, NW * sizeof *gr);
  switch (e) {
  case 0: case 2: {   /* x of CoM of leg 1 / 2 */
    double p = e == 0 ? p1 : p2;
    gr[XH] = 1;
    gr[e == 0 ? PHI1 : PHI2] = -w * sin(p) + c * cos(p);
    gr[W] = cos(p);
    gr[CC] = sin(p);
    break;
  }
  case 1: case 3: {   /* y of CoM */
    double p = e == 1 ? p1 : p2;
    gr[YH] = 1;
    gr[e == 1 ? PHI1 : PHI2] = w * cos(p) + c * sin(p);
    gr[W] = sin(p);
    gr[CC] = -cos(p);
    break;
  }
  case 4:   /* foot gap yh - (l-r) cos(phi2) - r */
    gr[YH] = 1;
    gr[PHI2] = lr * sin(p2);
    gr[L] = -cos(p2);
    gr[R] = cos(p2) - 1;
    break;
  case 5:   /* rolling xh + (l-r) sin(phi1) + r phi1 - xf */
    gr[XH] = 1;
    gr[PHI1] = lr * cos(p1) + q[R];
    gr[L] = sin(p1);
    gr[R] = -sin(p1) + p1;
    gr[XF] = -1;
    break;
  }
}

static void walker_point(double *q)
{
  q[XH] = urand(-1, 1);
  q[YH] = urand(0.5, 1.5);
  q[PHI1] = urand(-0.6, 0.6);
  q[PHI2] = urand(-0.6, 0.6);
  q[W] = urand(-0.1, 0.1);
  q[CC] = urand(0.2, 0.6);
  q[L] = urand(0.8, 1.2);
  q[R] = urand(0.1, 0.5);
  q[XF] = urand(-1, 1);
}

static int walker_trees(int *t)
{
  int v[NW], i, lr;
  for (i = 0; i < NW; i++) v[i] = t_v(i);
  for (i = 0; i < 2; i++) {
    int p = v[PHI1 + i];
    t[2 * i] = TADD(TADD(v[XH], TMUL(v[W], TCOS(p))), TMUL(v[CC], TSIN(p)));
    t[2 * i + 1] = TSUB(TADD(v[YH], TMUL(v[W], TSIN(p))), TMUL(v[CC], TCOS(p)));
  }
  lr = TSUB(v[L], v[R]);
  t[4] = TSUB(TSUB(v[YH], TMUL(lr, TCOS(v[PHI2]))), v[R]);
  t[5] = TSUB(TADD(TADD(v[XH], TMUL(lr, TSIN(v[PHI1]))), TMUL(v[R], v[PHI1])), v[XF]);
  return 6;
}

static const char *const wnames[NW] = {"xh", "yh", "phi1", "phi2", "w", "c", "l", "r", "xf"};
static const char *const wexpr[6] = {"x of leg-1 CoM", "y of leg-1 CoM", "x of leg-2 CoM",
                                     "y of leg-2 CoM", "foot gap", "rolling constraint"};

static void test_walker(void)
{
  mbd_sym *g = mbd_sym_alloc();
  mbd_node v[NW], f[6], d[6][NW], s;
  int t[6], ne = walker_trees(t), e, i, p;
  for (i = 0; i < NW; i++) v[i] = mbd_sym_var(g, wnames[i]);
  for (e = 0; e < ne; e++) {
    f[e] = t_build(g, t[e], v);
    for (i = 0; i < NW; i++) d[e][i] = mbd_sym_diff(g, f[e], v[i]);
  }
  tap_ok(mbd_sym_status(g, NULL) == MBD_OK, "walker: built 6 expressions and 54 partials");
  for (e = 0; e < ne; e++) {
    int ok_fd = 1, ok_an = 1;
    double worst = 0;
    for (p = 0; p < 10; p++) {
      double q[NW], gr[NW];
      walker_point(q);
      walker_grad(e, q, gr);
      for (i = 0; i < NW; i++) {
        double fmax = 0, ref = fd(t[e], q, i, &fmax), dv = ev(g, d[e][i], q);
        double err = fabs(dv - gr[i]) / (fabs(gr[i]) > 1 ? fabs(gr[i]) : 1.0);
        if (!fd_close(dv, ref, fmax, q[i])) ok_fd = 0;
        if (!(err <= 1e-14)) ok_an = 0;
        if (err > worst) worst = err;
      }
    }
    tap_ok(ok_fd, "walker %s: all 9 partials match finite differences", wexpr[e]);
    tap_ok(ok_an, "walker %s: all 9 partials match the analytic ones to 1e-14 (worst %.2g)",
           wexpr[e], worst);
  }
  /* substitution: leg 1 with phi1 -> phi2 is leg 2 (hash-consing makes it the
   * same node) */
  s = mbd_sym_subst(g, f[0], 1, &v[PHI1], &v[PHI2]);
  tap_ok(s == f[2], "subst phi1 -> phi2 in x of leg 1 gives the node x of leg 2");
  s = mbd_sym_subst(g, d[1][PHI1], 1, &v[PHI1], &v[PHI2]);
  tap_ok(s == d[3][PHI2], "subst phi1 -> phi2 in d y1/d phi1 gives d y2/d phi2");
  tap_ok(mbd_sym_depends(g, f[0], v[PHI1]) == 1 && mbd_sym_depends(g, f[0], v[PHI2]) == 0 &&
         mbd_sym_depends(g, f[5], v[XF]) == 1 && mbd_sym_depends(g, f[4], v[XH]) == 0,
         "depends: leg 1 on phi1 not phi2, rolling on xf, gap not on xh");
  {
    unsigned char used[64];
    int nv = mbd_sym_var_count(g), ok = nv <= 64;
    if (ok) ok = mbd_sym_vars_used(g, 1, &f[4], used) == MBD_OK;
    for (int i = 0; ok && i < nv; i++) ok = used[i] == mbd_sym_depends(g, f[4], mbd_sym_var_node(g, i));
    tap_ok(ok, "vars_used of the gap is what depends says, variable by variable");
    if (ok) ok = mbd_sym_vars_used(g, 6, f, used) == MBD_OK;
    for (int i = 0; ok && i < nv; i++) {
      int any = 0;
      for (int k = 0; k < 6; k++) any |= mbd_sym_depends(g, f[k], mbd_sym_var_node(g, i));
      ok = used[i] == any;
    }
    tap_ok(ok, "vars_used of six roots is the union of their dependencies");
    mbd_node bad = 1 << 30;
    tap_ok(mbd_sym_vars_used(g, 1, &bad, used) == MBD_EINVAL, "vars_used: an invalid root is MBD_EINVAL");
  }
  tap_ok(d[4][XH] == mbd_sym_const(g, 0) && d[5][XF] == mbd_sym_const(g, -1),
         "d gap/d xh is 0, d roll/d xf is -1 (exact nodes)");
  mbd_sym_free(g);
}

/* ---- eval, subst, depends, size ---- */

static void test_eval_subst_size(void)
{
  mbd_node s = UN(SIN, MUL(X, Y)), f = ADD(s, MUL(s, Z)), roots[3], e, r;
  double v[3] = {0.8372, -1.4421, 2.0519}, out[3];
  size_t dag = 0;
  double tree = 0;
  int rc;
  roots[0] = f;
  roots[1] = s;
  roots[2] = Z;
  tap_ok(mbd_sym_eval(G, 3, roots, v, out) == MBD_OK &&
         out[0] == sin(v[0] * v[1]) + sin(v[0] * v[1]) * v[2] &&
         out[1] == sin(v[0] * v[1]) && out[2] == v[2],
         "eval of three roots gives the exact IEEE values");
  rc = mbd_sym_size(G, 1, &f, &dag, &tree);
  tap_ok(rc == MBD_OK && dag == 7 && tree == 11.0,
         "size of sin(xy) + sin(xy)*z: dag 7, tree 11 (got %zu, %g)", dag, tree);
  rc = mbd_sym_size(G, 2, roots, &dag, &tree);
  tap_ok(rc == MBD_OK && dag == 7 && tree == 15.0,
         "size of {f, sin(xy)}: dag 7, tree 15 (got %zu, %g)", dag, tree);
  tap_ok(mbd_sym_size(G, 0, NULL, &dag, &tree) == MBD_OK && dag == 0 && tree == 0,
         "size of no roots is 0");
  e = C(4.5);
  tap_ok(mbd_sym_eval(G, 1, &e, NULL, out) == MBD_OK && out[0] == 4.5,
         "eval of a constant needs no variable values");
  tap_ok(mbd_sym_eval(G, 1, &f, NULL, out) == MBD_EINVAL,
         "eval of a variable without values is EINVAL");
  e = ADD(Y, C(1.3));
  r = mbd_sym_subst(G, f, 1, &X, &e);
  {
    double w[3] = {v[0], v[1], v[2]}, a, b;
    a = ev(G, r, w);
    b = sin((v[1] + 1.3) * v[1]) * (1 + v[2]);
    tap_ok(fabs(a - b) <= 1e-14 * (1 + fabs(b)) && !mbd_sym_depends(G, r, X),
           "subst x -> y+1.3: value %g vs %g, no longer depends on x", a, b);
  }
  {
    mbd_node from[2] = {X, Y}, to[2] = {Y, X};
    tap_ok(mbd_sym_subst(G, SUB(X, MUL(Y, C(2.5))), 2, from, to) ==
           SUB(Y, MUL(X, C(2.5))), "simultaneous subst x <-> y swaps");
  }
  {
    mbd_node from[2] = {X, X}, to[2] = {Y, Z};
    tap_ok(mbd_sym_subst(G, ADD(X, C(0.75)), 2, from, to) == ADD(Y, C(0.75)),
           "subst with a variable listed twice uses the first pair");
  }
  tap_ok(mbd_sym_subst(G, f, 1, &Z, &Z) == f && mbd_sym_subst(G, s, 1, &Z, &X) == s,
         "subst of an identity or of an absent variable returns f");
  tap_ok(mbd_sym_depends(G, f, Z) == 1 && mbd_sym_depends(G, s, Z) == 0 &&
         mbd_sym_depends(G, X, X) == 1 && mbd_sym_depends(G, C(1.5), X) == 0 &&
         mbd_sym_depends(G, f, s) == 0, "depends on z/x; not on a non-variable node");
}

/* Variables 0 and 64 share a Bloom bit: answers must still be exact. */
static void test_bloom(void)
{
  mbd_sym *g = mbd_sym_alloc();
  mbd_node v[70], f, d;
  char name[16];
  int i;
  double vals[70];
  for (i = 0; i < 70; i++) {
    snprintf(name, sizeof name, "q%d", i);
    v[i] = mbd_sym_var(g, name);
    vals[i] = 0.1 * i + 0.37;
  }
  f = mbd_sym_mul(g, mbd_sym_unary(g, MBD_OP_SIN, v[64]), mbd_sym_add(g, v[1], v[65]));
  tap_ok(mbd_sym_depends(g, f, v[0]) == 0 && mbd_sym_depends(g, f, v[64]) == 1,
         "Bloom collision (q0, q64): depends is exact");
  d = mbd_sym_diff(g, f, v[0]);
  tap_ok(d == mbd_sym_const(g, 0), "Bloom collision: d/dq0 is 0");
  tap_ok(mbd_sym_subst(g, f, 1, &v[0], &v[2]) == f, "Bloom collision: subst q0 keeps f");
  d = mbd_sym_diff(g, f, v[64]);
  tap_ok(fabs(ev(g, d, vals) - cos(vals[64]) * (vals[1] + vals[65])) < 1e-15,
         "Bloom collision: d/dq64 is right");
  tap_ok(mbd_sym_var_count(g) == 70 && mbd_sym_find_var(g, "q69") == v[69] &&
         strcmp(mbd_sym_var_name(g, 33), "q33") == 0, "70 variables by name (table growth)");
  mbd_sym_free(g);
}

/* ---- deep chains ---- */

static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static void test_deep(void)
{
  enum { N = 100000 };
  mbd_sym *g = mbd_sym_alloc();
  mbd_node x = mbd_sym_var(g, "x"), z = mbd_sym_var(g, "z"), y = mbd_sym_var(g, "y");
  mbd_node e = x, dx, dz, s;
  double v[3] = {1.37, 0.5, 0.0}, t0, tree = 0;
  size_t dag = 0;
  int i, rc;
  t0 = now();
  for (i = 0; i < N; i++) e = mbd_sym_add(g, mbd_sym_mul(g, e, z), x);
  tap_diag("deep chain: %d links built in %.3f s", N, now() - t0);
  tap_ok(e >= 0 && mbd_sym_node_count(g) == 3 + 2 * (size_t)N, "100000-link chain built");
  tap_near(ev(g, e, v), 2 * 1.37, 1e-12, "chain value x sum z^k (z = 1/2)");
  t0 = now();
  dx = mbd_sym_diff(g, e, x);
  dz = mbd_sym_diff(g, e, z);
  tap_diag("deep chain: two derivatives in %.3f s", now() - t0);
  tap_near(ev(g, dx, v), 2.0, 1e-12, "chain d/dx = sum z^k = 2");
  tap_near(ev(g, dz, v), 4 * 1.37, 1e-10, "chain d/dz = x/(1-z)^2");
  rc = mbd_sym_size(g, 1, &e, &dag, &tree);
  tap_ok(rc == MBD_OK && dag == 2 * (size_t)N + 2 && tree == 4.0 * N + 1,
         "chain size: dag %zu = 2N+2, tree %g = 4N+1", dag, tree);
  s = mbd_sym_subst(g, e, 1, &x, &y);
  v[2] = -0.731;
  tap_near(ev(g, s, v), 2 * -0.731, 1e-12, "chain subst x -> y evaluates");
  tap_ok(mbd_sym_depends(g, e, z) == 1 && mbd_sym_depends(g, e, y) == 0 &&
         mbd_sym_depends(g, s, x) == 0, "chain depends");
  {
    /* 100000 nested sines: the derivative is a 100000-factor product of
     * cosines, itself a deep chain */
    mbd_node c = x, dc;
    double val = 0.9, dval = 1, w[3] = {0.9, 0, 0};
    for (i = 0; i < N; i++) c = mbd_sym_unary(g, MBD_OP_SIN, c);
    dc = mbd_sym_diff(g, c, x);
    for (i = 0; i < N; i++) {
      dval *= cos(val);
      val = sin(val);
    }
    tap_ok(fabs(ev(g, c, w) - val) < 1e-15 && fabs(ev(g, dc, w) - dval) < 1e-15 * (1 + dval)
           && mbd_sym_status(g, NULL) == MBD_OK, "100000 nested sines: value and derivative");
  }
  {
    /* the tree size of repeated squaring saturates */
    mbd_node q = x;
    for (i = 0; i < 1100; i++) q = mbd_sym_add(g, q, mbd_sym_mul(g, q, z));
    rc = mbd_sym_size(g, 1, &q, &dag, &tree);
    tap_ok(rc == MBD_OK && tree == 1e300 && dag == 2 * 1100 + 2,
           "tree size of a doubling DAG saturates at 1e300 (dag %zu)", dag);
  }
  mbd_sym_free(g);
}

/* ---- error paths ---- */

static int status_is(mbd_sym *g, int code)
{
  mbd_err err;
  int s = mbd_sym_status(g, &err);
  return s == code && err.code == code && (code == MBD_OK) == (err.msg[0] == '\0');
}

/* A moderately sized construction: walker kinematics, partials, second
 * partials, a substitution.  Returns a node combining everything. */
static mbd_node build_moderate(mbd_sym *g)
{
  mbd_node v[NW], acc;
  int t[6], ne = walker_trees(t), e, i;
  for (i = 0; i < NW; i++) v[i] = mbd_sym_var(g, wnames[i]);
  acc = mbd_sym_const(g, 0.0);
  for (e = 0; e < ne; e++) {
    mbd_node f = t_build(g, t[e], v);
    for (i = 0; i < NW; i++) {
      mbd_node d = mbd_sym_diff(g, f, v[i]);
      acc = mbd_sym_add(g, acc, mbd_sym_mul(g, d, mbd_sym_diff(g, d, v[PHI1])));
    }
    acc = mbd_sym_add(g, acc, mbd_sym_subst(g, f, 1, &v[PHI1], &v[PHI2]));
  }
  return acc;
}

static void test_alloc_fail(void)
{
  mbd_sym *g = mbd_sym_alloc();
  mbd_node ref = build_moderate(g), r;
  double q[NW], want;
  long n, nsucc = 0;
  int bad = 0, nfail = 0, sticky_ok = 1, ok_val = 1;
  walker_point(q);
  want = ev(g, ref, q);
  tap_ok(ref >= 0 && isfinite(want), "moderate expression builds (%zu nodes)",
         mbd_sym_node_count(g));
  mbd_sym_free(g);
  for (n = 1; n < 100000; n++) {
    mbd_alloc_fail_after(n, 1);
    g = mbd_sym_alloc();
    r = g ? build_moderate(g) : MBD_NODE_ERR;
    mbd_alloc_fail_after(0, 0);
    if (!g) {
      nfail++;
      continue;
    }
    if (r >= 0) {
      if (!status_is(g, MBD_OK) || ev(g, r, q) != want) ok_val = 0;
      nsucc = n;
      mbd_sym_free(g);
      break;
    }
    nfail++;
    if (!status_is(g, MBD_ENOMEM)) bad++;
    /* sticky: even with memory back, constructors refuse */
    if (mbd_sym_var(g, "x") != MBD_NODE_ERR || mbd_sym_const(g, 1.5) != MBD_NODE_ERR ||
        mbd_sym_add(g, 0, 0) != MBD_NODE_ERR)
      sticky_ok = 0;
    mbd_sym_free(g);
  }
  tap_ok(nsucc > 0 && bad == 0, "every injected allocation failure (%d) gives ERR with "
         "sticky ENOMEM; success at n = %ld", nfail, nsucc);
  tap_ok(sticky_ok, "after ENOMEM every constructor keeps returning ERR");
  tap_ok(ok_val, "the construction that succeeds has the reference value");
  /* single (non-sticky) failures: either a clean ENOMEM or the right value */
  bad = 0;
  for (n = 1; n < nsucc + 5; n++) {
    mbd_alloc_fail_after(n, 0);
    g = mbd_sym_alloc();
    r = g ? build_moderate(g) : MBD_NODE_ERR;
    mbd_alloc_fail_after(0, 0);
    if (!g) continue;
    if (r >= 0 ? (!status_is(g, MBD_OK) || ev(g, r, q) != want) : !status_is(g, MBD_ENOMEM))
      bad++;
    mbd_sym_free(g);
  }
  tap_ok(bad == 0, "single injected failures: ENOMEM or the reference value");
  /* const traversals report ENOMEM without touching the graph */
  g = mbd_sym_alloc();
  ref = build_moderate(g);
  {
    size_t dag;
    double tree, out;
    mbd_node v1 = mbd_sym_find_var(g, "phi1");
    int rc1, rc2, rc3;
    mbd_alloc_fail_after(1, 1);
    rc1 = mbd_sym_eval(g, 1, &ref, q, &out);
    rc2 = mbd_sym_size(g, 1, &ref, &dag, &tree);
    rc3 = mbd_sym_depends(g, ref, v1);
    mbd_alloc_fail_after(0, 0);
    tap_ok(rc1 == MBD_ENOMEM && rc2 == MBD_ENOMEM && rc3 == MBD_ENOMEM &&
           status_is(g, MBD_OK), "eval, size, depends report ENOMEM; graph stays healthy");
    r = mbd_sym_unary(g, MBD_OP_SIN, mbd_sym_mul(g, ref, v1));
    mbd_alloc_fail_after(1, 1);
    r = mbd_sym_diff(g, r, v1);
    mbd_alloc_fail_after(0, 0);
    tap_ok(r == MBD_NODE_ERR && status_is(g, MBD_ENOMEM), "diff out of memory: sticky ENOMEM");
  }
  mbd_sym_free(g);
}

static void test_errors(void)
{
  mbd_sym *g;
  mbd_node x;
  char name[MBD_SYM_MAX_NAME + 2];
  mbd_err err;
  tap_ok(mbd_sym_status(NULL, &err) == MBD_EINVAL && err.code == MBD_EINVAL,
         "status of NULL graph is EINVAL");
  tap_ok(mbd_sym_const(NULL, 1.0) == MBD_NODE_ERR && mbd_sym_add(NULL, 0, 0) == MBD_NODE_ERR &&
         mbd_sym_node_count(NULL) == 0, "NULL graph: constructors return ERR");

  g = mbd_sym_alloc();
  x = mbd_sym_var(g, "x");
  tap_ok(mbd_sym_add(g, x, MBD_NODE_ERR) == MBD_NODE_ERR &&
         mbd_sym_unary(g, MBD_OP_SIN, MBD_NODE_ERR) == MBD_NODE_ERR &&
         mbd_sym_if(g, x, x, MBD_NODE_ERR) == MBD_NODE_ERR &&
         mbd_sym_diff(g, MBD_NODE_ERR, x) == MBD_NODE_ERR && status_is(g, MBD_OK),
         "ERR operands give ERR and leave the status OK");
  tap_ok(mbd_sym_neg(g, x) >= 0 && mbd_sym_op_arity(MBD_OP_NEG) == 1 &&
         mbd_sym_unary(g, MBD_OP_NEG, x) == mbd_sym_neg(g, x), "unary NEG is neg");
  tap_ok(mbd_sym_add(g, x, 12345) == MBD_NODE_ERR && status_is(g, MBD_EINVAL),
         "operand id out of range: ERR, sticky EINVAL");
  tap_ok(mbd_sym_add(g, x, x) == MBD_NODE_ERR && mbd_sym_var(g, "y") == MBD_NODE_ERR,
         "after EINVAL constructors return ERR");
  mbd_sym_free(g);

  g = mbd_sym_alloc();
  x = mbd_sym_var(g, "x");
  tap_ok(mbd_sym_mul(g, -7, x) == MBD_NODE_ERR && status_is(g, MBD_EINVAL),
         "negative operand id: EINVAL");
  mbd_sym_free(g);

  g = mbd_sym_alloc();
  x = mbd_sym_var(g, "x");
  tap_ok(mbd_sym_const(g, INFINITY) == MBD_NODE_ERR && status_is(g, MBD_EDOMAIN),
         "infinite constant: ERR, sticky EDOMAIN");
  mbd_sym_free(g);
  g = mbd_sym_alloc();
  tap_ok(mbd_sym_const(g, NAN) == MBD_NODE_ERR && status_is(g, MBD_EDOMAIN),
         "NaN constant: ERR, EDOMAIN");
  mbd_sym_free(g);

  g = mbd_sym_alloc();
  memset(name, 'a', sizeof name);
  name[MBD_SYM_MAX_NAME] = '\0';
  tap_ok(mbd_sym_var(g, name) >= 0 && status_is(g, MBD_OK), "name of 128 bytes accepted");
  name[MBD_SYM_MAX_NAME] = 'b';
  name[MBD_SYM_MAX_NAME + 1] = '\0';
  tap_ok(mbd_sym_find_var(g, name) == MBD_NODE_ERR, "find_var of a too long name: ERR");
  tap_ok(mbd_sym_var(g, name) == MBD_NODE_ERR && status_is(g, MBD_ELIMIT),
         "name of 129 bytes: ERR, sticky ELIMIT");
  mbd_sym_free(g);

  g = mbd_sym_alloc();
  tap_ok(mbd_sym_var(g, "") == MBD_NODE_ERR && status_is(g, MBD_EINVAL),
         "empty variable name: EINVAL");
  mbd_sym_free(g);
  g = mbd_sym_alloc();
  tap_ok(mbd_sym_var(g, NULL) == MBD_NODE_ERR && status_is(g, MBD_EINVAL),
         "NULL variable name: EINVAL");
  mbd_sym_free(g);

  g = mbd_sym_alloc();
  x = mbd_sym_var(g, "x");
  tap_ok(mbd_sym_unary(g, MBD_OP_ADD, x) == MBD_NODE_ERR && status_is(g, MBD_EINVAL),
         "unary with a binary operator: EINVAL");
  mbd_sym_free(g);
  g = mbd_sym_alloc();
  x = mbd_sym_var(g, "x");
  tap_ok(mbd_sym_binary(g, MBD_OP_SIN, x, x) == MBD_NODE_ERR && status_is(g, MBD_EINVAL),
         "binary with a unary operator: EINVAL");
  mbd_sym_free(g);
  g = mbd_sym_alloc();
  x = mbd_sym_var(g, "x");
  tap_ok(mbd_sym_make(g, MBD_OP_CONST, x, x, x) == MBD_NODE_ERR && status_is(g, MBD_EINVAL),
         "generic constructor with CONST: EINVAL");
  mbd_sym_free(g);
  g = mbd_sym_alloc();
  x = mbd_sym_var(g, "x");
  tap_ok(mbd_sym_make(g, MBD_OP_IF, x, mbd_sym_const(g, 2.5), x) >= 0 &&
         mbd_sym_make(g, MBD_OP_COUNT, x, x, x) == MBD_NODE_ERR && status_is(g, MBD_EINVAL),
         "generic constructor: IF works, an unknown operator is EINVAL");
  mbd_sym_free(g);

  g = mbd_sym_alloc();
  x = mbd_sym_var(g, "x");
  tap_ok(mbd_sym_diff(g, x, mbd_sym_add(g, x, mbd_sym_const(g, 1))) == MBD_NODE_ERR &&
         status_is(g, MBD_EINVAL), "diff by a non-variable: EINVAL");
  mbd_sym_free(g);
  g = mbd_sym_alloc();
  x = mbd_sym_var(g, "x");
  {
    mbd_node two = mbd_sym_const(g, 2);
    tap_ok(mbd_sym_subst(g, x, 1, &two, &x) == MBD_NODE_ERR && status_is(g, MBD_EINVAL),
           "subst of a non-variable: EINVAL");
  }
  mbd_sym_free(g);

  g = mbd_sym_alloc();
  x = mbd_sym_var(g, "x");
  {
    double out;
    mbd_node bad = 999;
    size_t dag;
    tap_ok(mbd_sym_eval(g, 1, &bad, NULL, &out) == MBD_EINVAL &&
           mbd_sym_size(g, 1, &bad, &dag, NULL) == MBD_EINVAL &&
           mbd_sym_depends(g, bad, x) == 0 && status_is(g, MBD_OK),
           "eval/size/depends of an invalid node: EINVAL / 0, graph healthy");
    tap_ok(mbd_sym_node_op(g, bad) == MBD_OP_COUNT && mbd_sym_node_arg(g, x, 0) == MBD_NODE_ERR &&
           mbd_sym_node_arg(g, bad, 0) == MBD_NODE_ERR && mbd_sym_var_node(g, 5) == MBD_NODE_ERR &&
           mbd_sym_var_name(g, -1) == NULL && mbd_sym_var_index(g, bad) == -1,
           "inspection of invalid nodes and indices");
  }
  mbd_sym_free(g);

  /* node limit (lowered through the internal test hook) */
  g = mbd_sym_alloc();
  mbd_sym_set_node_limit(g, 50);
  {
    mbd_node e = mbd_sym_var(g, "x");
    int i;
    for (i = 0; i < 100 && e >= 0; i++) e = mbd_sym_add(g, e, mbd_sym_const(g, 1.5 + i));
    tap_ok(e == MBD_NODE_ERR && status_is(g, MBD_ELIMIT) && mbd_sym_node_count(g) == 50,
           "node limit: ERR, sticky ELIMIT, exactly 50 nodes");
    mbd_sym_status(g, &err);
    tap_diag("limit message: %s", err.msg);
  }
  mbd_sym_free(g);
}

/* Constructor throughput (informational; -O2 builds are ~10x faster than
 * sanitized ones). */
static void test_speed(void)
{
  mbd_sym *g = mbd_sym_alloc();
  mbd_node v[8], e;
  int i, calls = 0;
  double t0 = now(), dt;
  char nm[16];
  for (i = 0; i < 8; i++) {
    snprintf(nm, sizeof nm, "s%d", i);
    v[i] = mbd_sym_var(g, nm);
  }
  e = v[0];
  for (i = 0; i < 300000; i++) {
    e = mbd_sym_add(g, mbd_sym_mul(g, e, v[i & 7]), mbd_sym_unary(g, MBD_OP_SIN, v[(i + 3) & 7]));
    calls += 3;
  }
  dt = now() - t0;
  tap_ok(e >= 0 && mbd_sym_status(g, NULL) == MBD_OK,
         "%d constructor calls (%zu nodes) in %.3f s: %.0f ns per call", calls,
         mbd_sym_node_count(g), dt, 1e9 * dt / calls);
  mbd_sym_free(g);
}

int main(void)
{
  G = mbd_sym_alloc();
  X = VN[0] = mbd_sym_var(G, "x");
  Y = VN[1] = mbd_sym_var(G, "y");
  Z = VN[2] = mbd_sym_var(G, "z");
  tX = t_v(0);
  tY = t_v(1);
  tZ = t_v(2);
  test_table();
  test_vars();
  test_hashcons();
  test_simplify();
  test_fold();
  test_nan_truth();
  test_diff_corpus();
  test_diff_second();
  test_memo();
  test_walker();
  test_eval_subst_size();
  test_bloom();
  tap_ok(mbd_sym_status(G, NULL) == MBD_OK, "shared graph healthy after all checks");
  mbd_sym_free(G);
  test_deep();
  test_alloc_fail();
  test_errors();
  test_speed();
  return tap_done();
}
