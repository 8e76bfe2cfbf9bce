/* tests/test_parse.c — mbd_sym_parse and mbd_sym_print: grammar, functions,
 * name resolution, print/parse round trips, every error with its column,
 * limits, out-of-memory and print truncation. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/sym/sym.h"
#include "libmbd/sym/sym_internal.h" /* mbd_sym_set_node_limit (test hook) */
#include "libmbd/util/alloc.h"
#include "tests/tap.h"

#define PI 3.14159265358979323846

/* Variables created first, in this order, so their indices are known. */
enum { X, Y, Z, A, B, C, L, R, M, PHI1, PHI2, PHI1D, NV };
static const char *vname[NV] = {"x", "y", "z", "a", "b", "c", "l",
                                "r", "m", "phi1", "phi2", "phi1'"};
static mbd_sym *G;
static mbd_node var[NV];
static double V[64]; /* values of variables by index (extra ones stay 0) */

static mbd_sym *new_graph(void)
{
  mbd_sym *g = mbd_sym_alloc();
  int i;
  if (!g) return NULL;
  for (i = 0; i < NV; i++) var[i] = mbd_sym_var(g, vname[i]);
  return g;
}

static mbd_node P(const char *s)
{
  int col = -5;
  mbd_err e = {0, ""};
  mbd_node n = mbd_sym_parse(G, s, NULL, NULL, &col, &e);
  if (n == MBD_NODE_ERR) tap_diag("parse '%s': %s", s, e.msg);
  return n;
}

static double EV(mbd_node n)
{
  double out = NAN;
  if (n == MBD_NODE_ERR || mbd_sym_eval(G, 1, &n, V, &out) != MBD_OK)
    return NAN;
  return out;
}

static double value(const char *s) { return EV(P(s)); }

static int same_double(double a, double b)
{
  return (isnan(a) && isnan(b)) || (a == b && signbit(a) == signbit(b));
}

/* text parses to exactly the node built by the constructors */
static void same_node(const char *text, mbd_node expect, const char *what)
{
  mbd_node n = P(text);
  tap_ok(n != MBD_NODE_ERR && n == expect, "'%s' is %s", text, what);
}

/* An expected error: code, column, and the exact message. */
static void err_case(const char *text, int code, int col, const char *msg)
{
  char want[MBD_ERR_MSG_SIZE];
  int c = -5;
  mbd_err e = {0, ""};
  mbd_node n = mbd_sym_parse(G, text, NULL, NULL, &c, &e);
  snprintf(want, sizeof want, "column %d: %s", col, msg);
  if (n != MBD_NODE_ERR || e.code != code || c != col || strcmp(e.msg, want))
    tap_diag("got node %d code %d column %d msg \"%s\"", (int)n, e.code, c,
             e.msg);
  tap_ok(n == MBD_NODE_ERR && e.code == code && c == col && !strcmp(e.msg, want),
         "error '%.40s%s' -> \"%s\" (%s)", text, strlen(text) > 40 ? "..." : "",
         want, mbd_strerror(code));
}

/* ---- C reference functions for the evaluation corpus ---- */
typedef double (*ref_fn)(const double *v);
static double r_ex1(const double *v) { return v[L] - v[R]; }
static double r_ex2(const double *v) { return 0.5 * v[M] * v[C] * v[C]; }
static double r_ex3(const double *v) { return -(v[L] - v[R]) * cos(v[PHI1]); }
static double r_ex4(const double *v)
{
  return v[PHI1] < 0 && v[PHI2] - v[PHI1] > 0.05;
}
static double r_ex5(const double *v)
{
  return 0 > v[PHI1] && v[PHI2] - v[PHI1] > 0.05;
}
static double r_ex6(const double *v)
{
  return v[X] > 1 ? v[X] * v[X] : -v[X];
}
static double r_sin(const double *v) { return sin(v[X]); }
static double r_cos(const double *v) { return cos(v[Y]); }
static double r_tan(const double *v) { return tan(v[Z]); }
static double r_exp(const double *v) { return exp(v[X] / 3); }
static double r_log(const double *v) { return log(v[A]); }
static double r_sqrt(const double *v) { return sqrt(v[B]); }
static double r_abs(const double *v) { return fabs(v[X] - v[Y]); }
static double r_atan2(const double *v) { return atan2(v[Y], v[X]); }
static double r_min(const double *v) { return fmin(v[X], v[Y]); }
static double r_max(const double *v) { return fmax(v[X], -v[Z]); }
static double r_if(const double *v) { return v[A] > v[B] ? v[C] : v[Z]; }
static double r_poly(const double *v)
{
  return v[X] * v[X] * v[X] - 2.5 * v[X] * v[Y] + v[Y] / (1 + v[A] * v[A]);
}
static double r_mix(const double *v)
{
  return exp(-v[X] * v[X] / 2) / sqrt(2 * PI) + atan2(v[Z], -v[C]);
}
static double r_logic(const double *v)
{
  return !(v[X] < v[Y]) || (v[Z] >= 0.25 && v[A] != v[B]);
}
static double r_pow(const double *v) { return pow(v[A], -v[B]) / 2; }
static double r_cmp(const double *v)
{
  return (v[X] <= v[Y]) + 2 * (v[Y] == v[Z]) + 4 * (v[Z] > -1);
}

static const struct {
  const char *text;
  ref_fn ref;
} corpus[] = {
  {"l - r", r_ex1},
  {"0.5*m*c^2", r_ex2},
  {"-(l-r)*cos(phi1)", r_ex3},
  {"phi1 < 0 && phi2 - phi1 > 0.05", r_ex4},
  {"0 > phi1 and phi2 - phi1 > 0.05", r_ex5},
  {"if(x > 1, x^2, -x)", r_ex6},
  {"sin(x)", r_sin},
  {"cos( y )", r_cos},
  {"tan(z)", r_tan},
  {"exp(x/3)", r_exp},
  {"log(a)", r_log},
  {"sqrt(b)", r_sqrt},
  {"abs(x - y)", r_abs},
  {"atan2(y, x)", r_atan2},
  {"min(x, y)", r_min},
  {"max(x, -z)", r_max},
  {"if(a > b, c, z)", r_if},
  {"x^3 - 2.5*x*y + y/(1 + a^2)", r_poly},
  {"exp(-x^2/2)/sqrt(2*pi) + atan2(z, -c)", r_mix},
  {"!(x < y) || z >= .25 && a != b", r_logic},
  {"a^-b/2", r_pow},
  {"(x <= y) + 2*(y == z) + 4*(z > -1)", r_cmp},
};

/* High-entropy evaluation points; they make every comparison go both ways
 * (phi1 < 0 and not, phi2 - phi1 above and below 0.05, x above and below 1,
 * y == z once). */
static const double points[][NV] = {
  /* x      y       z       a      b      c      l      r      m      phi1    phi2   phi1' */
  {2.385, -0.7316, 1.1734, 1.913, 0.4471, 3.0172, 1.2718, 0.3849, 2.9931, -0.3172, -0.2311, 0.5},
  {0.6613, 1.0417, 1.0417, 0.3519, 2.8803, -1.4142, 0.9127, 1.4833, 0.7719, 0.2718, 0.3027, -1.7},
  {-1.3351, 0.0937, -2.6517, 2.2013, 2.2013, 0.8111, -0.4719, -2.1173, 5.1371, -0.0413, -0.0221, 0.1},
  {1.0001, 2.4163, -0.8219, 0.7777, 1.6180, -2.7183, 3.3333, 1.0009, 0.2357, 0.1391, 0.1888, 2.2},
};

static void set_point(int k)
{
  int i;
  for (i = 0; i < NV; i++) V[i] = points[k][i];
}

/* ---- resolver: knows q (a variable "q0"), g (the constant 9.81) and q' ---- */
static int resolver_calls;
static int resolve(void *ctx, mbd_sym *g, const char *name, mbd_node *out)
{
  (void)ctx;
  resolver_calls++;
  if (!strcmp(name, "q")) *out = mbd_sym_var(g, "q0");
  else if (!strcmp(name, "q'")) *out = mbd_sym_var(g, "q0_rate");
  else if (!strcmp(name, "g")) *out = mbd_sym_const(g, 9.81);
  else return 1;
  return 0;
}
static int resolve_bad(void *ctx, mbd_sym *g, const char *name, mbd_node *out)
{
  (void)ctx; (void)g; (void)name;
  *out = 1 << 30; /* claims success, gives garbage */
  return 0;
}

/* print then parse: the same node, and the text is stable */
static int round_trip(mbd_node n, char *text, size_t size)
{
  char again[4096];
  mbd_node m;
  size_t len = mbd_sym_print(G, n, text, size);
  if (len >= size) return 0;
  m = P(text);
  if (m != n) {
    tap_diag("round trip of '%s' gave node %d, not %d", text, (int)m, (int)n);
    return 0;
  }
  mbd_sym_print(G, m, again, sizeof again);
  return !strcmp(again, text);
}

static char *repeat(const char *head, const char *unit, size_t times,
                    const char *tail)
{
  size_t hl = strlen(head), ul = strlen(unit), tl = strlen(tail), i;
  char *s = malloc(hl + ul * times + tl + 1), *p = s;
  if (!s) return NULL;
  memcpy(p, head, hl), p += hl;
  for (i = 0; i < times; i++) memcpy(p, unit, ul), p += ul;
  memcpy(p, tail, tl + 1);
  return s;
}

static void test_precedence(void)
{
  mbd_sym *g = G;
  mbd_node x = var[X], y = var[Y], z = var[Z], a = var[A], b = var[B],
           c = var[C];
  set_point(0);
  tap_ok(value("2-3-4") == -5.0, "2-3-4 = -5 (left associative)");
  tap_near(value("2/3/4"), 2.0 / 3.0 / 4.0, 1e-15, "2/3/4 = (2/3)/4");
  tap_ok(value("2^3^2") == 512.0, "2^3^2 = 512 (right associative)");
  tap_ok(value("-2^2") == -4.0, "-2^2 = -4 (power binds tighter than minus)");
  tap_ok(value("2*-3") == -6.0, "2*-3 = -6");
  tap_ok(value("2 + 3*4^2/8 - 1") == 7.0, "2 + 3*4^2/8 - 1 = 7");
  tap_ok(value("(2 + 3)*4") == 20.0, "(2 + 3)*4 = 20");
  tap_near(value("1.5 + .5 + 1e-3 + 2.5E+4 + 3."), 1.5 + .5 + 1e-3 + 2.5E+4 + 3.,
           1e-15, "number forms 1.5 .5 1e-3 2.5E+4 3.");
  same_node("x-y-z", mbd_sym_sub(g, mbd_sym_sub(g, x, y), z), "(x-y)-z");
  same_node("x/y/z", mbd_sym_div(g, mbd_sym_div(g, x, y), z), "(x/y)/z");
  same_node("x^y^z", mbd_sym_pow(g, x, mbd_sym_pow(g, y, z)), "x^(y^z)");
  same_node("-x^y", mbd_sym_neg(g, mbd_sym_pow(g, x, y)), "-(x^y)");
  same_node("x^-y", mbd_sym_pow(g, x, mbd_sym_neg(g, y)), "x^(-y)");
  same_node("-x*y", mbd_sym_mul(g, mbd_sym_neg(g, x), y), "(-x)*y");
  same_node("x + y*z", mbd_sym_add(g, x, mbd_sym_mul(g, y, z)), "x + (y*z)");
  same_node("+x", x, "x (unary plus)");
  same_node("- -x", mbd_sym_neg(g, mbd_sym_neg(g, x)), "-(-x)");
  same_node("not a and b",
            mbd_sym_binary(g, MBD_OP_AND, mbd_sym_unary(g, MBD_OP_NOT, a), b),
            "(not a) and b");
  same_node("a or b and c",
            mbd_sym_binary(g, MBD_OP_OR, a, mbd_sym_binary(g, MBD_OP_AND, b, c)),
            "a or (b and c)");
  same_node("!a || b && c",
            mbd_sym_binary(g, MBD_OP_OR, mbd_sym_unary(g, MBD_OP_NOT, a),
                           mbd_sym_binary(g, MBD_OP_AND, b, c)),
            "(!a) || (b && c)");
  same_node("not a < b",
            mbd_sym_unary(g, MBD_OP_NOT, mbd_sym_binary(g, MBD_OP_LT, a, b)),
            "not (a < b)");
  same_node("a + b <= c*2.385",
            mbd_sym_binary(g, MBD_OP_LE, mbd_sym_add(g, a, b),
                           mbd_sym_mul(g, c, mbd_sym_const(g, 2.385))),
            "(a + b) <= (c*2.385)");
  same_node("a>=b", mbd_sym_binary(g, MBD_OP_GE, a, b), "GE(a, b)");
  same_node("a==b", mbd_sym_binary(g, MBD_OP_EQ, a, b), "EQ(a, b)");
  same_node("a!=b", mbd_sym_binary(g, MBD_OP_NE, a, b), "NE(a, b)");
  same_node("a>b", mbd_sym_binary(g, MBD_OP_GT, a, b), "GT(a, b)");
  same_node("min(a, b)",
            mbd_sym_if(g, mbd_sym_binary(g, MBD_OP_LT, a, b), a, b),
            "if(a < b, a, b)");
  same_node("max(a, b)",
            mbd_sym_if(g, mbd_sym_binary(g, MBD_OP_GT, a, b), a, b),
            "if(a > b, a, b)");
  tap_ok(P(" \t(\n x\r)\f") == x, "x amid space, tab, newline, CR and FF");
}

static void test_names(void)
{
  mbd_node n;
  double v;
  set_point(1);
  tap_ok(value("pi") == PI, "pi is the constant 3.14159...");
  v = value("2*pi*r");
  tap_near(v, 2 * PI * V[R], 1e-15, "2*pi*r evaluates");
  tap_ok(P("phi1'") == var[PHI1D], "phi1' is the variable named \"phi1'\"");
  n = P("phi1'' - phi1");
  tap_ok(n != MBD_NODE_ERR && mbd_sym_find_var(G, "phi1''") != MBD_NODE_ERR &&
             mbd_sym_find_var(G, "phi1''") != var[PHI1D],
         "phi1'' is a further name, distinct from phi1'");
  n = P("sin + cos*2");
  tap_ok(n != MBD_NODE_ERR && mbd_sym_find_var(G, "sin") != MBD_NODE_ERR &&
             mbd_sym_find_var(G, "cos") != MBD_NODE_ERR,
         "function names without '(' are plain variables");
  n = P("_k9 + if");
  tap_ok(n != MBD_NODE_ERR && mbd_sym_find_var(G, "_k9") != MBD_NODE_ERR &&
             mbd_sym_find_var(G, "if") != MBD_NODE_ERR,
         "names with '_' and digits; 'if' without '(' is a name");
}

static void test_eval(void)
{
  size_t i;
  int k;
  for (i = 0; i < sizeof corpus / sizeof corpus[0]; i++) {
    mbd_node n = P(corpus[i].text);
    double worst = 0;
    int ok = n != MBD_NODE_ERR;
    for (k = 0; ok && k < (int)(sizeof points / sizeof points[0]); k++) {
      double got, want, d;
      set_point(k);
      got = EV(n);
      want = corpus[i].ref(V);
      d = fabs(got - want) / fmax(1, fabs(want));
      if (!(d <= 1e-14)) ok = 0;
      if (d > worst) worst = d;
    }
    tap_ok(ok, "'%s' matches C at %d points (worst rel. diff %.1e)",
           corpus[i].text, k, worst);
  }
  /* the logical examples must really have taken both values */
  {
    mbd_node n = P("phi1 < 0 && phi2 - phi1 > 0.05");
    int seen[2] = {0, 0};
    for (k = 0; k < (int)(sizeof points / sizeof points[0]); k++) {
      double v;
      set_point(k);
      v = EV(n);
      if (v == 0.0 || v == 1.0) seen[(int)v] = 1;
    }
    tap_ok(seen[0] && seen[1], "the points make the guard both true and false");
  }
}

static void test_resolver(void)
{
  int col = -5;
  mbd_err e = {0, ""};
  mbd_node n, q0;
  double out = 0;
  resolver_calls = 0;
  n = mbd_sym_parse(G, "q*g + q' + sin(pi)", resolve, NULL, &col, &e);
  q0 = mbd_sym_find_var(G, "q0");
  tap_ok(n != MBD_NODE_ERR && q0 != MBD_NODE_ERR &&
             mbd_sym_find_var(G, "q0_rate") != MBD_NODE_ERR &&
             mbd_sym_depends(G, n, q0) && resolver_calls == 3,
         "resolver maps q, g and q' (called 3 times, not for sin or pi)");
  if (n != MBD_NODE_ERR && mbd_sym_var_count(G) <= 64) {
    V[mbd_sym_var_index(G, q0)] = 1.25;
    V[mbd_sym_var_index(G, mbd_sym_find_var(G, "q0_rate"))] = -0.375;
    mbd_sym_eval(G, 1, &n, V, &out);
  }
  tap_near(out, 1.25 * 9.81 - 0.375 + sin(PI), 1e-15,
           "resolved expression evaluates");
  col = -5;
  n = mbd_sym_parse(G, "q + 2*foo", resolve, NULL, &col, &e);
  tap_ok(n == MBD_NODE_ERR && e.code == MBD_ENAME && col == 7 &&
             !strcmp(e.msg, "column 7: unknown name 'foo'"),
         "unknown name -> MBD_ENAME \"%s\"", e.msg);
  n = mbd_sym_parse(G, "q + x'", resolve, NULL, &col, &e);
  tap_ok(n == MBD_NODE_ERR && e.code == MBD_ENAME && col == 5 &&
             !strcmp(e.msg, "column 5: unknown name 'x''"),
         "unknown primed name -> \"%s\"", e.msg);
  n = mbd_sym_parse(G, "1 + w", resolve_bad, NULL, &col, &e);
  tap_ok(n == MBD_NODE_ERR && e.code == MBD_EINVAL && col == 5,
         "resolver returning an invalid node -> MBD_EINVAL (%s)", e.msg);
}

static void test_round_trip(void)
{
  static const char *texts[] = {
    "l - r", "0.5*m*c^2", "-(l-r)*cos(phi1)",
    "phi1 < 0 && phi2 - phi1 > 0.05", "0 > phi1 and phi2 - phi1 > 0.05",
    "if(x > 1, x^2, -x)", "-2.5*x", "x*-2.5", "(-2)^x", "(-x)^2", "-x^2",
    "- -x", "-(-(-x))", "x - -y", "x/(y*z)", "x/y/z", "x^y^z", "(x^y)^z",
    "a - (b - c)", "a - (b + c)", "-(a + b)", "not (a and b)",
    "not a or not b", "(a < b) == (b < c)", "(not a) < b",
    "if(a < b and b < c, sin(a), atan2(b, -c))", "min(x, y) + max(-x, 2.5)",
    "abs(x - 1e-300)", "exp(-x^2/2)/sqrt(2*pi)", "log(1 + x^2) - tan(y)",
    "0.1 + x/3", "x*1.7976931348623157e308", "x + 4.9406564584124654e-324",
    "(a or b) and c", "phi1' * 2 + phi1", "-(x*y)", "(x + y)^-2", "2^-x",
    "sqrt(x)^(1/3)", "if(x, y, z) * -1", "x - 1e+17", "(a + b < c) + 1",
    "-0.1", "if(not a, -(-2.5)^x, y > -z)", "x - y*(-3.25) + z/(-7)",
  };
  char buf[4096];
  size_t i;
  int ok;
  mbd_sym *g = G;
  mbd_node x = var[X], y = var[Y];
  mbd_node built[8];
  for (i = 0; i < sizeof texts / sizeof texts[0]; i++) {
    mbd_node n = P(texts[i]);
    buf[0] = '\0';
    ok = n != MBD_NODE_ERR && round_trip(n, buf, sizeof buf);
    tap_ok(ok, "round trip '%s' -> '%s' -> same node", texts[i], buf);
  }
  /* nodes built directly, including negative constants in every position */
  built[0] = mbd_sym_const(g, -2.385);
  built[1] = mbd_sym_mul(g, x, mbd_sym_const(g, -0.75));
  built[2] = mbd_sym_pow(g, mbd_sym_const(g, -2.0), x);
  built[3] = mbd_sym_add(g, x, mbd_sym_const(g, -3.0));
  built[4] = mbd_sym_pow(g, x, mbd_sym_const(g, -0.5));
  built[5] = mbd_sym_sub(g, mbd_sym_const(g, -1.0 / 3.0), mbd_sym_neg(g, y));
  built[6] = mbd_sym_unary(g, MBD_OP_NOT,
                           mbd_sym_binary(g, MBD_OP_LT, mbd_sym_const(g, -1e-7), x));
  built[7] = mbd_sym_neg(g, mbd_sym_pow(g, mbd_sym_neg(g, x), mbd_sym_const(g, 3)));
  for (i = 0; i < 8; i++) {
    buf[0] = '\0';
    ok = built[i] != MBD_NODE_ERR && round_trip(built[i], buf, sizeof buf);
    tap_ok(ok, "round trip of constructed node %zu ('%s')", i, buf);
  }
  /* exact text for shapes that no simplification touches */
  {
    static const struct { const char *in, *out; } exact[] = {
      {"x^y^z", "x^y^z"}, {"(x^y)^z", "(x^y)^z"}, {"x-y-z", "x - y - z"},
      {"x-(y-z)", "x - (y - z)"}, {"x/(y/z)", "x/(y/z)"},
      {"-(x*y)", "-(x*y)"}, {"(-2)^x", "(-2)^x"}, {"0.1", "0.1"},
      {"-2.5", "-2.5"}, {"if(x<y,sin(x),atan2(y,x))",
                         "if(x < y, sin(x), atan2(y, x))"},
      {"not (x < y)", "not x < y"}, {"2^-x", "2^(-x)"}, {"(-2)^-x", "(-2)^(-x)"},
    };
    for (i = 0; i < sizeof exact / sizeof exact[0]; i++) {
      mbd_node n = P(exact[i].in);
      buf[0] = '\0';
      if (n != MBD_NODE_ERR) mbd_sym_print(G, n, buf, sizeof buf);
      tap_ok(!strcmp(buf, exact[i].out), "print(parse('%s')) = '%s' (got '%s')",
             exact[i].in, exact[i].out, buf);
    }
  }
  /* constants read back bit for bit */
  {
    static const double cs[] = {0.1, 1.0 / 3.0, 2.385e-17, 6.02214076e23,
                                1.7976931348623157e308, 5e-324, 123456789.0,
                                0.30000000000000004, 2.2250738585072014e-308};
    int all = 1;
    for (i = 0; i < sizeof cs / sizeof cs[0]; i++) {
      double v = 0;
      mbd_node n = mbd_sym_const(g, cs[i]), m;
      mbd_sym_print(G, n, buf, sizeof buf);
      m = P(buf);
      if (m != n || !mbd_sym_is_const(G, m, &v) || !same_double(v, cs[i])) {
        tap_diag("constant %.17g printed '%s' read %.17g", cs[i], buf, v);
        all = 0;
      }
    }
    tap_ok(all, "constants print shortest and reparse to the same double");
  }
}

static void test_errors(void)
{
  mbd_err e = {0, ""};
  int col = -5;
  char *s;
  err_case("1 +", MBD_ESYNTAX, 4, "unexpected end of expression");
  err_case("(1+2", MBD_ESYNTAX, 5, "expected ')'");
  err_case("1 2", MBD_ESYNTAX, 3, "unexpected '2'");
  err_case("sin(1,2)", MBD_ESYNTAX, 1, "sin takes 1 argument, got 2");
  err_case("x + atan2(1)", MBD_ESYNTAX, 5, "atan2 takes 2 arguments, got 1");
  err_case("if(1, 2)", MBD_ESYNTAX, 1, "if takes 3 arguments, got 2");
  err_case("max(1, 2, 3, 4)", MBD_ESYNTAX, 1, "max takes 2 arguments, got 4");
  err_case("sqrt()", MBD_ESYNTAX, 1, "sqrt takes 1 argument, got 0");
  err_case("sin(x", MBD_ESYNTAX, 6, "expected ')' after argument list");
  err_case("min(x y)", MBD_ESYNTAX, 7, "expected ')' after argument list");
  err_case("3x", MBD_ESYNTAX, 1, "malformed number '3x'");
  err_case("2 * 1e", MBD_ESYNTAX, 5, "malformed number '1e'");
  err_case("1.2.3", MBD_ESYNTAX, 1, "malformed number '1.2.3'");
  err_case("0x1F", MBD_ESYNTAX, 1, "malformed number '0x1F'");
  err_case("1e999", MBD_ESYNTAX, 1, "number out of range '1e999'");
  err_case("foo(1)", MBD_ESYNTAX, 1, "unknown function 'foo'");
  err_case("2*pi(1)", MBD_ESYNTAX, 3, "unknown function 'pi'");
  err_case("", MBD_ESYNTAX, 1, "empty expression");
  err_case("  ", MBD_ESYNTAX, 3, "empty expression");
  err_case("1 +* 2", MBD_ESYNTAX, 4, "unexpected '*'");
  err_case("a >= ", MBD_ESYNTAX, 6, "unexpected end of expression");
  err_case("2^^3", MBD_ESYNTAX, 3, "unexpected '^'");
  err_case("a < b < c", MBD_ESYNTAX, 7, "unexpected '<'");
  err_case("a = b", MBD_ESYNTAX, 3, "unexpected '='");
  err_case("a & b", MBD_ESYNTAX, 3, "unexpected '&'");
  err_case("(1))", MBD_ESYNTAX, 4, "unexpected ')'");
  err_case("x * not y", MBD_ESYNTAX, 5, "unexpected 'not'");
  err_case("1, 2", MBD_ESYNTAX, 2, "unexpected ','");
  err_case("x $ y", MBD_ESYNTAX, 3, "unexpected '$'");
  err_case("x + \xc3\xa9", MBD_ESYNTAX, 5, "unexpected '\\xc3'");
  err_case("2'", MBD_ESYNTAX, 2, "unexpected '''");

  /* nesting: MBD_SYM_MAX_DEPTH levels are fine, one more is refused */
  s = repeat("", "(", MBD_SYM_MAX_DEPTH, "x");
  {
    char *t = repeat(s, ")", MBD_SYM_MAX_DEPTH, "");
    tap_ok(t && P(t) == var[X], "%d nested parentheses parse", MBD_SYM_MAX_DEPTH);
    free(t);
  }
  free(s);
  s = repeat("", "(", MBD_SYM_MAX_DEPTH + 1, "x");
  {
    char *t = repeat(s, ")", MBD_SYM_MAX_DEPTH + 1, "");
    err_case(t, MBD_ELIMIT, MBD_SYM_MAX_DEPTH + 1,
             "expression nested too deeply");
    free(t);
  }
  free(s);
  s = repeat("", "sin(", 1000, "");
  err_case(s ? s : "", MBD_ELIMIT, 4 * MBD_SYM_MAX_DEPTH + 1,
           "expression nested too deeply");
  free(s);
  s = repeat("", "-", 30000, "x");
  err_case(s ? s : "", MBD_ELIMIT, MBD_SYM_MAX_DEPTH + 1,
           "expression nested too deeply");
  free(s);
  s = repeat("x", "^x", 1000, "");
  err_case(s ? s : "", MBD_ELIMIT, 2 * (MBD_SYM_MAX_DEPTH + 1),
           "expression nested too deeply");
  free(s);

  /* length: a flat 65534-byte sum parses (no recursion); 65537 bytes do not */
  s = repeat("x", "+x", 32766, "");
  {
    mbd_node n = P(s);
    set_point(2);
    tap_ok(n != MBD_NODE_ERR && fabs(EV(n) - 32767 * V[X]) <= 1e-12 * 32767 * fabs(V[X]),
           "a flat sum of 32767 terms (65533 bytes) parses and evaluates");
  }
  free(s);
  s = repeat("1", "+1", 32768, "");
  err_case(s ? s : "", MBD_ELIMIT, 65537, "expression longer than 65536 bytes");
  free(s);
  s = repeat("", "k", MBD_SYM_MAX_NAME, "");
  tap_ok(s && P(s) == mbd_sym_find_var(G, s) && P(s) != MBD_NODE_ERR,
         "a name of %d bytes is accepted", MBD_SYM_MAX_NAME);
  free(s);
  s = repeat("1 + ", "k", MBD_SYM_MAX_NAME + 1, "");
  err_case(s ? s : "", MBD_ELIMIT, 5, "name longer than 128 bytes");
  free(s);
  /* one trailing prime (a rate) is not counted */
  s = repeat("", "k", MBD_SYM_MAX_NAME, "'");
  tap_ok(s && P(s) == mbd_sym_find_var(G, s) && P(s) != MBD_NODE_ERR,
         "a name of %d bytes and a prime is accepted (the rate of a %d-byte coordinate)",
         MBD_SYM_MAX_NAME, MBD_SYM_MAX_NAME);
  free(s);
  s = repeat("1 + ", "k", MBD_SYM_MAX_NAME + 1, "'");
  err_case(s ? s : "", MBD_ELIMIT, 5, "name longer than 128 bytes");
  free(s);
  s = repeat("1 + ", "k", MBD_SYM_MAX_NAME, "''");
  err_case(s ? s : "", MBD_ELIMIT, 5, "name longer than 128 bytes");
  free(s);

  tap_ok(mbd_sym_parse(G, NULL, NULL, NULL, &col, &e) == MBD_NODE_ERR &&
             e.code == MBD_EINVAL,
         "NULL text -> MBD_EINVAL (%s)", e.msg);
  tap_ok(mbd_sym_parse(NULL, "x", NULL, NULL, &col, &e) == MBD_NODE_ERR &&
             e.code == MBD_EINVAL,
         "NULL graph -> MBD_EINVAL (%s)", e.msg);
  tap_ok(mbd_sym_parse(G, "1 +", NULL, NULL, NULL, NULL) == MBD_NODE_ERR,
         "an error with NULL column and NULL err is still reported by value");
  tap_ok(mbd_sym_status(G, NULL) == MBD_OK,
         "syntax errors leave the graph usable (status OK)");
}

/* A graph limit hit while parsing is reported with the graph's code and
 * message, prefixed by the column of the construct that failed; a graph
 * already in error refuses further parses without blaming a column. */
static void test_graph_errors(void)
{
  mbd_sym *g = mbd_sym_alloc();
  mbd_err e = {0, ""}, ge = {0, ""};
  char head[32];
  int col = -5;
  mbd_node n;
  if (!tap_ok(g != NULL, "graph for the node-limit test")) return;
  mbd_sym_set_node_limit(g, 6);
  n = mbd_sym_parse(g, "a + b*c + sin(d) - e/f", NULL, NULL, &col, &e);
  snprintf(head, sizeof head, "column %d: ", col);
  tap_ok(n == MBD_NODE_ERR && e.code == MBD_ELIMIT &&
             mbd_sym_status(g, &ge) == MBD_ELIMIT && col >= 1 &&
             !strncmp(e.msg, head, strlen(head)) && strstr(e.msg, ge.msg),
         "node limit during parse -> MBD_ELIMIT \"%s\"", e.msg);
  col = -5;
  n = mbd_sym_parse(g, "x", NULL, NULL, &col, &e);
  tap_ok(n == MBD_NODE_ERR && e.code == MBD_ELIMIT && col == 0 &&
             !strcmp(e.msg, ge.msg),
         "a graph in error refuses to parse, column 0 (\"%s\")", e.msg);
  mbd_sym_free(g);
}

/* Every allocation failure during a long parse is MBD_ENOMEM, no crash, and
 * the graph is freed cleanly (leaks are caught by ASan). */
static void test_oom(void)
{
  char text[8192], *p = text;
  int i, failures = 0, bad = 0, done = 0;
  long n;
  for (i = 0; i < 150; i++)
    p += sprintf(p, "%ssin(v%d*%.4f + w%d)", i ? " + " : "", i, 1.0 + i * 0.0137,
                 i % 7);
  for (n = 1; n < 100000 && !done; n++) {
    mbd_sym *g = mbd_sym_alloc();
    mbd_err e = {0, ""};
    int col = 0;
    mbd_node r;
    if (!g) continue;
    mbd_alloc_fail_after(n, 1);
    r = mbd_sym_parse(g, text, NULL, NULL, &col, &e);
    mbd_alloc_fail_after(0, 0);
    if (r == MBD_NODE_ERR) {
      failures++;
      if (e.code != MBD_ENOMEM || mbd_sym_status(g, NULL) != MBD_ENOMEM) {
        if (!bad) tap_diag("failure %ld: code %d \"%s\"", n, e.code, e.msg);
        bad++;
      }
    } else {
      done = 1;
    }
    mbd_sym_free(g);
  }
  tap_ok(done && failures > 0 && bad == 0,
         "allocation failure at each of %d points -> MBD_ENOMEM, then success",
         failures);
}

static void test_print_limits(void)
{
  char buf[64], small[8];
  mbd_node n = P("x - y - z*2.385");
  size_t full = mbd_sym_print(G, n, buf, sizeof buf), len;
  mbd_node deep;
  int i, ok;
  tap_ok(full == strlen(buf) && full > sizeof small,
         "print returns the text length (%zu for '%s')", full, buf);
  memset(small, 'Q', sizeof small);
  len = mbd_sym_print(G, n, small, sizeof small);
  tap_ok(len == full && small[7] == '\0' && !strncmp(small, buf, 7),
         "truncated print: NUL-terminated prefix '%s', returns full length %zu",
         small, len);
  memset(small, 'Q', sizeof small);
  len = mbd_sym_print(G, n, small, 1);
  tap_ok(len == full && small[0] == '\0' && small[1] == 'Q',
         "size 1: empty string, nothing written beyond");
  tap_ok(mbd_sym_print(G, n, NULL, 0) == full, "NULL buffer of size 0: length only");
  /* nested deeper than the printer's limit: "..." instead of a crash */
  deep = var[X];
  for (i = 0; i < 12000; i++) deep = mbd_sym_unary(G, MBD_OP_SIN, deep);
  {
    size_t need = mbd_sym_print(G, deep, NULL, 0);
    char *t = malloc(need + 1);
    ok = t && mbd_sym_print(G, deep, t, need + 1) == need &&
         strstr(t, "...") != NULL && strstr(t, "x") == NULL &&
         !strncmp(t, "sin(sin(", 8);
    tap_ok(ok, "12000 nested sin print with '...' past 10000 levels (%zu bytes)",
           need);
    free(t);
  }
  /* a shared DAG whose tree is 2^80 nodes: output is capped, it returns */
  deep = var[X];
  for (i = 0; i < 80; i++)
    deep = mbd_sym_add(G, deep, mbd_sym_unary(G, MBD_OP_COS, deep));
  len = mbd_sym_print(G, deep, buf, sizeof buf);
  tap_ok(len > ((size_t)1 << 20) && len < ((size_t)1 << 30) &&
             strlen(buf) == sizeof buf - 1 && strstr(buf, "cos(") != NULL,
         "a DAG with a 2^80-node tree prints a capped text (%zu bytes)", len);
}

int main(void)
{
  G = new_graph();
  if (!tap_ok(G != NULL, "graph allocated")) return tap_done();
  test_precedence();
  test_names();
  test_eval();
  test_resolver();
  test_round_trip();
  test_errors();
  test_graph_errors();
  test_oom();
  test_print_limits();
  mbd_sym_free(G);
  return tap_done();
}
