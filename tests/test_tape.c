/* tests/test_tape.c — tape compiler and interpreter against the graph.
 *
 * The reference is the graph itself: mbd_sym_eval for values and
 * mbd_sym_diff + mbd_sym_eval for derivatives; closed-form C where the
 * expression is known (compass walker, deep chain, integer powers). */
#include "libmbd/tape/tape.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/sym/sym.h"
#include "libmbd/util/alloc.h"
#include "libmbd/util/err.h"
#include "tests/tap.h"

/* ---- helpers ---- */

static uint64_t rng_state = 0x9e3779b97f4a7c15u;

/* Uniform in [lo, hi) from xorshift64* (deterministic, full 53-bit mantissa). */
static double urand(double lo, double hi)
{
  uint64_t x = rng_state;
  x ^= x >> 12;
  x ^= x << 25;
  x ^= x >> 27;
  rng_state = x;
  return lo + (hi - lo) * ((double)((x * 0x2545f4914f6cdd1du) >> 11) * 0x1.0p-53);
}

/* |a - b| / scale, with NaN/inf mismatches reported as infinite. */
static double rel_err(double a, double b, double scale)
{
  if (!isfinite(a) || !isfinite(b)) return (a == b) ? 0.0 : INFINITY;
  if (a == b) return 0.0;
  if (scale < DBL_MIN) scale = DBL_MIN;
  return fabs(a - b) / scale;
}

static mbd_node C(mbd_sym *g, double v) { return mbd_sym_const(g, v); }
static mbd_node U(mbd_sym *g, int op, mbd_node a) { return mbd_sym_unary(g, op, a); }
static mbd_node B(mbd_sym *g, int op, mbd_node a, mbd_node b)
{
  return mbd_sym_binary(g, op, a, b);
}

/* ---- the corpus: every operator, over inputs x, y, z, u ---- */

#define NV 4
#define NPTS 20
#define MAXE 40

typedef struct corpus {
  mbd_sym *g;
  mbd_node var[NV];          /* x y z u */
  mbd_node f[MAXE];
  const char *name[MAXE];
  size_t n;
} corpus;

static void add(corpus *c, const char *name, mbd_node f)
{
  c->name[c->n] = name;
  c->f[c->n++] = f;
}

static int build_corpus(corpus *c)
{
  mbd_sym *g = c->g;
  mbd_node x, y, z, u;
  x = c->var[0] = mbd_sym_var(g, "x");
  y = c->var[1] = mbd_sym_var(g, "y");
  z = c->var[2] = mbd_sym_var(g, "z");
  u = c->var[3] = mbd_sym_var(g, "u");
  c->n = 0;
  add(c, "x + y", mbd_sym_add(g, x, y));
  add(c, "x - z*u", mbd_sym_sub(g, x, mbd_sym_mul(g, z, u)));
  add(c, "x*y*z", mbd_sym_mul(g, mbd_sym_mul(g, x, y), z));
  add(c, "(x + u)/(z + 2.7)", mbd_sym_div(g, mbd_sym_add(g, x, u), mbd_sym_add(g, z, C(g, 2.7))));
  add(c, "-(x*y) + z", mbd_sym_add(g, mbd_sym_neg(g, mbd_sym_mul(g, x, y)), z));
  add(c, "x^y (real)", mbd_sym_pow(g, x, y));
  add(c, "y^3 (POWI)", mbd_sym_pow(g, y, C(g, 3)));
  add(c, "(z + x)^-2 (POWI)", mbd_sym_pow(g, mbd_sym_add(g, z, x), C(g, -2)));
  add(c, "x^2.5 * z^0.5", mbd_sym_mul(g, mbd_sym_pow(g, x, C(g, 2.5)), mbd_sym_pow(g, z, C(g, 0.5))));
  add(c, "2.3^y", mbd_sym_pow(g, C(g, 2.3), y));
  add(c, "sin(x*y)", U(g, MBD_OP_SIN, mbd_sym_mul(g, x, y)));
  add(c, "cos(z - u)", U(g, MBD_OP_COS, mbd_sym_sub(g, z, u)));
  add(c, "tan(0.7*u)", U(g, MBD_OP_TAN, mbd_sym_mul(g, C(g, 0.7), u)));
  add(c, "exp(0.5*y)", U(g, MBD_OP_EXP, mbd_sym_mul(g, C(g, 0.5), y)));
  add(c, "log(x + z)", U(g, MBD_OP_LOG, mbd_sym_add(g, x, z)));
  add(c, "sqrt(x*z + 0.3)", U(g, MBD_OP_SQRT, mbd_sym_add(g, mbd_sym_mul(g, x, z), C(g, 0.3))));
  add(c, "atan2(y, z - 1.1)", B(g, MBD_OP_ATAN2, y, mbd_sym_sub(g, z, C(g, 1.1))));
  add(c, "abs(y - 0.2)*u", mbd_sym_mul(g, U(g, MBD_OP_ABS, mbd_sym_sub(g, y, C(g, 0.2))), u));
  add(c, "if(x < y, sin(z), cos(x))",
      mbd_sym_if(g, B(g, MBD_OP_LT, x, y), U(g, MBD_OP_SIN, z), U(g, MBD_OP_COS, x)));
  add(c, "if(x <= z, x*u, z*y)",
      mbd_sym_if(g, B(g, MBD_OP_LE, x, z), mbd_sym_mul(g, x, u), mbd_sym_mul(g, z, y)));
  add(c, "(x > y)*u + y", mbd_sym_add(g, mbd_sym_mul(g, B(g, MBD_OP_GT, x, y), u), y));
  add(c, "(z >= x)*x*y", mbd_sym_mul(g, mbd_sym_mul(g, B(g, MBD_OP_GE, z, x), x), y));
  add(c, "if(z == x, 2.5*y, y*u)",
      mbd_sym_if(g, B(g, MBD_OP_EQ, z, x), mbd_sym_mul(g, C(g, 2.5), y), mbd_sym_mul(g, y, u)));
  add(c, "(x != z)*exp(u)", mbd_sym_mul(g, B(g, MBD_OP_NE, x, z), U(g, MBD_OP_EXP, u)));
  add(c, "if(x < y and z > u, x*z, -u)",
      mbd_sym_if(g, B(g, MBD_OP_AND, B(g, MBD_OP_LT, x, y), B(g, MBD_OP_GT, z, u)),
                 mbd_sym_mul(g, x, z), mbd_sym_neg(g, u)));
  add(c, "if(x > 1.1 or y < -0.3, sin(u*x), y)",
      mbd_sym_if(g, B(g, MBD_OP_OR, B(g, MBD_OP_GT, x, C(g, 1.1)), B(g, MBD_OP_LT, y, C(g, -0.3))),
                 U(g, MBD_OP_SIN, mbd_sym_mul(g, u, x)), y));
  add(c, "not(x < z)*y + z", mbd_sym_add(g, mbd_sym_mul(g, U(g, MBD_OP_NOT, B(g, MBD_OP_LT, x, z)), y), z));
  add(c, "sqrt(x^2 + y^2)*exp(-z)*cos(u)",
      mbd_sym_mul(g, mbd_sym_mul(g, U(g, MBD_OP_SQRT, mbd_sym_add(g, mbd_sym_pow(g, x, C(g, 2)),
                                                                    mbd_sym_pow(g, y, C(g, 2)))),
                                 U(g, MBD_OP_EXP, mbd_sym_neg(g, z))),
                  U(g, MBD_OP_COS, u)));
  add(c, "log(abs(sin(x)*cos(y)) + 1.2)",
      U(g, MBD_OP_LOG, mbd_sym_add(g, U(g, MBD_OP_ABS, mbd_sym_mul(g, U(g, MBD_OP_SIN, x),
                                                                   U(g, MBD_OP_COS, y))),
                                   C(g, 1.2))));
  add(c, "(x*y - z)/(u*u + x) - y^7", mbd_sym_sub(g, mbd_sym_div(g, mbd_sym_sub(g, mbd_sym_mul(g, x, y), z),
                                                                   mbd_sym_add(g, mbd_sym_mul(g, u, u), x)),
                                                  mbd_sym_pow(g, y, C(g, 7))));
  /* SIN and COS of one operand fuse into SINCOS (SIN first, then COS first) */
  add(c, "sin(z*u) - cos(z*u)*y", mbd_sym_sub(g, U(g, MBD_OP_SIN, mbd_sym_mul(g, z, u)),
                                              mbd_sym_mul(g, U(g, MBD_OP_COS, mbd_sym_mul(g, z, u)), y)));
  add(c, "cos(y + u)^2 + sin(y + u)",
      mbd_sym_add(g, mbd_sym_pow(g, U(g, MBD_OP_COS, mbd_sym_add(g, y, u)), C(g, 2)),
                  U(g, MBD_OP_SIN, mbd_sym_add(g, y, u))));
  return mbd_sym_status(g, NULL);
}

/* Point p: x in [0.35, 1.9), y in [-1.7, 1.6), z in [0.2, 2.3) but z == x at
 * every fourth point (so EQ/LE/GE see ties), u in [-1.3, 1.45). */
static void corpus_point(int p, double *v)
{
  v[0] = urand(0.35, 1.9);
  v[1] = urand(-1.7, 1.6);
  v[2] = (p % 4 == 1) ? v[0] : urand(0.2, 2.3);
  v[3] = urand(-1.3, 1.45);
}

static void test_corpus(void)
{
  corpus c;
  mbd_err err;
  mbd_tape *t;
  mbd_node *jac;
  double pts[NPTS][NV], din[NPTS][NV];
  double maxv[MAXE] = { 0 }, maxt[MAXE] = { 0 };
  int okv[MAXE], okt[MAXE];
  size_t e, i;
  int p, status;

  memset(&c, 0, sizeof c);
  c.g = mbd_sym_alloc();
  if (!tap_ok(c.g != NULL, "corpus: graph allocated")) return;
  status = build_corpus(&c);
  tap_ok(status == MBD_OK && c.n >= 25, "corpus: %zu expressions built without error", c.n);
  if (status != MBD_OK) { mbd_sym_free(c.g); return; }

  t = mbd_tape_compile(c.g, NV, c.var, c.n, c.f, &err);
  if (!tap_ok(t != NULL, "corpus: compiles into one tape with %zu outputs (%s)", c.n,
              t ? "ok" : err.msg)) {
    mbd_sym_free(c.g);
    return;
  }
  tap_ok(mbd_tape_n_in(t) == NV && mbd_tape_n_out(t) == c.n,
         "corpus: n_in %zu and n_out %zu reported", mbd_tape_n_in(t), mbd_tape_n_out(t));

  /* Symbolic Jacobian: jac[e*NV + i] = d f_e / d var_i. */
  jac = malloc(c.n * NV * sizeof *jac);
  for (e = 0; e < c.n; e++)
    for (i = 0; i < NV; i++) jac[e * NV + i] = mbd_sym_diff(c.g, c.f[e], c.var[i]);
  tap_ok(mbd_sym_status(c.g, NULL) == MBD_OK, "corpus: symbolic Jacobian built");

  for (e = 0; e < c.n; e++) okv[e] = okt[e] = 1;
  {
    size_t ws = mbd_tape_work_size(t);
    double *work = malloc((2 * ws + 1) * sizeof *work);
    double out[MAXE], dout[MAXE], out2[MAXE], ref[MAXE], *dref = malloc(c.n * NV * sizeof *dref);
    long made, allocs = 0;
    for (p = 0; p < NPTS; p++) {
      corpus_point(p, pts[p]);
      for (i = 0; i < NV; i++) din[p][i] = urand(-1.5, 1.5);
      if (mbd_sym_eval(c.g, c.n, c.f, pts[p], ref) != MBD_OK) {
        for (e = 0; e < c.n; e++) okv[e] = 0, ref[e] = NAN;
      }
      if (mbd_sym_eval(c.g, c.n * NV, jac, pts[p], dref) != MBD_OK) {
        for (e = 0; e < c.n; e++) okt[e] = 0;
        for (e = 0; e < c.n * NV; e++) dref[e] = NAN;
      }
      mbd_alloc_fail_after(0, 0);
      mbd_tape_eval(t, pts[p], out, work);
      mbd_tape_eval_tangent(t, pts[p], din[p], out2, dout, work);
      made = mbd_alloc_fail_after(0, 0);
      allocs += made;
      for (e = 0; e < c.n; e++) {
        double ev = rel_err(out[e], ref[e], fabs(ref[e]));
        double dsum = 0.0, dscale = 0.0, et;
        for (i = 0; i < NV; i++) {
          dsum += din[p][i] * dref[e * NV + i];
          dscale += fabs(din[p][i] * dref[e * NV + i]);
        }
        et = rel_err(dout[e], dsum, dscale);
        if (out2[e] != out[e]) okt[e] = 0;   /* tangent mode: same values */
        if (!(ev <= 1e-15) || !isfinite(ref[e])) okv[e] = 0;
        if (!(et <= 1e-13) || !isfinite(dsum)) okt[e] = 0;
        if (ev > maxv[e]) maxv[e] = ev;
        if (et > maxt[e]) maxt[e] = et;
      }
    }
    tap_ok(allocs == 0, "evaluation: %d x (eval + eval_tangent) made %ld allocations", NPTS,
           allocs);
    free(work);
    free(dref);
  }
  for (e = 0; e < c.n; e++)
    tap_ok(okv[e], "value of %s equals mbd_sym_eval at %d points (max rel %.1e)", c.name[e],
           NPTS, maxv[e]);
  for (e = 0; e < c.n; e++)
    tap_ok(okt[e], "tangent of %s equals the symbolic directional derivative (max rel %.1e)",
           c.name[e], maxt[e]);

  /* Input order: the same tape with the inputs permuted (u z x y). */
  {
    mbd_node perm_in[NV] = { c.var[3], c.var[2], c.var[0], c.var[1] };
    mbd_tape *tp = mbd_tape_compile(c.g, NV, perm_in, c.n, c.f, &err);
    int same = tp != NULL;
    if (tp) {
      double *w1 = malloc((mbd_tape_work_size(t) + 1) * sizeof *w1);
      double *w2 = malloc((mbd_tape_work_size(tp) + 1) * sizeof *w2);
      double o1[MAXE], o2[MAXE];
      for (p = 0; p < NPTS; p++) {
        double pin[NV] = { pts[p][3], pts[p][2], pts[p][0], pts[p][1] };
        mbd_tape_eval(t, pts[p], o1, w1);
        mbd_tape_eval(tp, pin, o2, w2);
        for (e = 0; e < c.n; e++)
          if (memcmp(&o1[e], &o2[e], sizeof o1[e]) != 0) same = 0;
      }
      free(w1);
      free(w2);
    }
    tap_ok(same, "permuted inputs (u, z, x, y) with the permuted vector give identical results");
    mbd_tape_free(tp);
  }

  /* Allocation failure at every point of compilation. */
  {
    long n;
    int all_enomem = 1;
    mbd_tape *ta = NULL;
    for (n = 1; n < 10000; n++) {
      mbd_err_clear(&err);
      mbd_alloc_fail_after(n, 1);
      ta = mbd_tape_compile(c.g, NV, c.var, c.n, c.f, &err);
      mbd_alloc_fail_after(0, 0);
      if (ta) break;
      if (err.code != MBD_ENOMEM) all_enomem = 0;
    }
    tap_ok(ta != NULL && n > 3, "allocation failure: compile succeeds once %ld allocations are allowed",
           n - 1);
    tap_ok(all_enomem, "allocation failure: each of the %ld earlier failures returned NULL with ENOMEM",
           n - 1);
    if (ta) {
      double *w = malloc((mbd_tape_work_size(ta) + 1) * sizeof *w), o[MAXE], o1[MAXE];
      double *w1 = malloc((mbd_tape_work_size(t) + 1) * sizeof *w1);
      mbd_tape_eval(ta, pts[3], o, w);
      mbd_tape_eval(t, pts[3], o1, w1);
      tap_ok(memcmp(o, o1, c.n * sizeof *o) == 0,
             "allocation failure: the tape finally compiled evaluates like the first");
      free(w);
      free(w1);
    }
    mbd_tape_free(ta);
  }

  free(jac);
  mbd_tape_free(t);
  mbd_sym_free(c.g);
}

/* ---- structure: dead code, slot reuse, outputs ---- */

static void test_structure(void)
{
  mbd_sym *g = mbd_sym_alloc();
  mbd_node x, y, z, in[3], f, dead, out[6];
  mbd_tape *t;
  mbd_err err;
  size_t dag;
  double tree;
  int k;

  x = mbd_sym_var(g, "x");
  y = mbd_sym_var(g, "y");
  z = mbd_sym_var(g, "z");
  in[0] = x; in[1] = y; in[2] = z;
  dead = mbd_sym_mul(g, U(g, MBD_OP_SIN, x), U(g, MBD_OP_EXP, y));   /* never an output */
  f = mbd_sym_add(g, mbd_sym_mul(g, x, y), z);
  (void)dead;

  t = mbd_tape_compile(g, 3, in, 1, &f, &err);
  tap_ok(t && mbd_tape_n_instr(t) == 2,
         "dead code: x*y + z next to unused sin(x)*exp(y) is MUL + ADD = 2 instructions "
         "(inputs and outputs are copies, not instructions; got %zu)", t ? mbd_tape_n_instr(t) : 0);
  mbd_tape_free(t);

  /* Same node twice, a constant and an input as outputs. */
  out[0] = f;
  out[1] = mbd_sym_const(g, 2.718281828459045);
  out[2] = y;
  out[3] = f;
  out[4] = mbd_sym_neg(g, z);
  out[5] = y;
  t = mbd_tape_compile(g, 3, in, 6, out, &err);
  if (tap_ok(t != NULL, "outputs: duplicate node, constant and input outputs compile")) {
    double v[3] = { 1.3721, -0.6183, 2.0917 }, dv[3] = { 0.417, -1.283, 0.0771 };
    double o[6], d[6], ref, *w = malloc((2 * mbd_tape_work_size(t) + 1) * sizeof *w);
    mbd_sym_eval(g, 1, &f, v, &ref);
    mbd_tape_eval(t, v, o, w);
    tap_ok(o[0] == ref && o[3] == ref, "outputs: the node used as outputs 0 and 3 gives %.17g twice",
           ref);
    tap_ok(o[1] == 2.718281828459045 && o[2] == v[1] && o[5] == v[1] && o[4] == -v[2],
           "outputs: constant output is exact, input y stored directly as outputs 2 and 5");
    mbd_tape_eval_tangent(t, v, dv, o, d, w);
    tap_ok(d[1] == 0.0 && d[2] == dv[1] && d[5] == dv[1] && d[4] == -dv[2] &&
           d[0] == d[3] && fabs(d[0] - (dv[0] * v[1] + v[0] * dv[1] + dv[2])) <= 1e-15 * 4,
           "outputs: tangents of constant (0), input (din) and repeated outputs");
    tap_ok(mbd_tape_n_instr(t) == 3,
           "outputs: MUL ADD NEG = 3 instructions; constant, inputs and repeats are copies (got %zu)",
           mbd_tape_n_instr(t));
    free(w);
  }
  mbd_tape_free(t);

  /* Instruction count equals the DAG size of the outputs plus the stores. */
  {
    mbd_node two[2] = { f, mbd_sym_mul(g, U(g, MBD_OP_COS, f), f) };
    mbd_sym_size(g, 2, two, &dag, &tree);
    t = mbd_tape_compile(g, 3, in, 2, two, &err);
    tap_ok(t && mbd_tape_n_instr(t) == dag - 3,
           "dead code: shared cone of 2 outputs gives DAG size %zu - 3 variables (got %zu)", dag,
           t ? mbd_tape_n_instr(t) : 0);
    mbd_tape_free(t);
  }

  /* Slot reuse: a sum of 1000 distinct terms sin(0.37 k + x) * y. */
  {
    mbd_node s = mbd_sym_const(g, 0.0);
    double v[3] = { 0.8137, -1.2291, 0.5 }, o, ref, *w;
    for (k = 1; k <= 1000; k++)
      s = mbd_sym_add(g, s, mbd_sym_mul(g, U(g, MBD_OP_SIN, mbd_sym_add(g, C(g, 0.37 * k), x)), y));
    t = mbd_tape_compile(g, 3, in, 1, &s, &err);
    if (tap_ok(t != NULL, "slot reuse: sum of 1000 terms compiles")) {
      /* 3 inputs, 1 output and 1000 constants have fixed slots */
      tap_ok(mbd_tape_n_instr(t) >= 3999 && mbd_tape_work_size(t) <= 3 + 1 + 1000 + 4,
             "slot reuse: %zu instructions run in %zu work slots (1004 fixed)", mbd_tape_n_instr(t),
             mbd_tape_work_size(t));
      w = malloc((mbd_tape_work_size(t) + 1) * sizeof *w);
      mbd_tape_eval(t, v, &o, w);
      mbd_sym_eval(g, 1, &s, v, &ref);
      tap_ok(o == ref, "slot reuse: sum of 1000 terms equals mbd_sym_eval (%.17g)", ref);
      free(w);
    }
    mbd_tape_free(t);
  }
  mbd_sym_free(g);
}

/* ---- fused SIN/COS, outputs read later, fixed slots, work reuse ---- */

static void test_fused(void)
{
  enum { NO = 12 };
  mbd_sym *g = mbd_sym_alloc();
  mbd_node x = mbd_sym_var(g, "x"), y = mbd_sym_var(g, "y"), z = mbd_sym_var(g, "z");
  mbd_node in[3] = { x, y, z }, out[NO], s1 = mbd_sym_add(g, x, y), xy = mbd_sym_mul(g, x, y);
  mbd_node chain, jac[NO * 3];
  mbd_tape *t, *t2;
  mbd_err err;
  int k, i;

  out[0] = U(g, MBD_OP_SIN, s1);                                     /* SIN first */
  out[1] = mbd_sym_mul(g, U(g, MBD_OP_COS, s1), z);
  out[2] = mbd_sym_add(g, mbd_sym_pow(g, U(g, MBD_OP_COS, z), C(g, 2)), U(g, MBD_OP_SIN, z));
  out[3] = U(g, MBD_OP_SIN, y);                                      /* lone SIN */
  out[4] = U(g, MBD_OP_COS, mbd_sym_mul(g, x, z));                   /* lone COS */
  out[5] = out[0];                                                   /* repeated */
  out[6] = xy;                          /* an output that later instructions read */
  chain = xy;
  for (k = 1; k <= 12; k++) chain = mbd_sym_add(g, mbd_sym_mul(g, chain, z), C(g, 0.25 * k));
  out[7] = mbd_sym_add(g, mbd_sym_mul(g, U(g, MBD_OP_SIN, xy), U(g, MBD_OP_COS, xy)),
                       mbd_sym_mul(g, chain, xy));
  out[8] = x;
  out[9] = C(g, 3.25);
  out[10] = C(g, 3.25);
  out[11] = mbd_sym_sub(g, xy, out[3]);
  for (i = 0; i < NO; i++)
    for (k = 0; k < 3; k++) jac[3 * i + k] = mbd_sym_diff(g, out[i], in[k]);
  if (!tap_ok(mbd_sym_status(g, NULL) == MBD_OK, "fused: graph built")) { mbd_sym_free(g); return; }
  t = mbd_tape_compile(g, 3, in, NO, out, &err);
  if (!tap_ok(t != NULL, "fused: compiles (%zu instructions, %zu slots)", t ? mbd_tape_n_instr(t) : 0,
              t ? mbd_tape_work_size(t) : 0)) {
    mbd_sym_free(g);
    return;
  }
  /* ADD SINCOS MUL | SINCOS POWI ADD | SIN | MUL COS | MUL | 12 x (MUL ADD) |
   * SINCOS MUL MUL ADD | SUB: three SIN/COS pairs, each one instruction */
  tap_ok(mbd_tape_n_instr(t) == 3 + 3 + 1 + 2 + 1 + 24 + 4 + 1,
         "fused: 39 instructions, each SIN/COS pair of an operand is one SINCOS (got %zu)",
         mbd_tape_n_instr(t));
  {
    size_t ws = mbd_tape_work_size(t);
    double *w = malloc((2 * ws + 1) * sizeof *w), o[NO], o2[NO], o3[NO], d[NO], ref[NO], dref[NO * 3];
    double v[3] = { 0.7163, -1.2209, 1.0871 }, dv[3] = { 0.391, -0.877, 1.213 };
    int exact, same, okd = 1, okv = 1;
    double worst = 0.0;
    for (i = 0; i < (int)(2 * ws + 1); i++) w[i] = NAN;   /* nothing may rely on work contents */
    mbd_tape_eval(t, v, o, w);
    mbd_sym_eval(g, NO, out, v, ref);
    mbd_sym_eval(g, NO * 3, jac, v, dref);
    exact = o[0] == sin(v[0] + v[1]) && o[1] == cos(v[0] + v[1]) * v[2] &&
            o[2] == cos(v[2]) * cos(v[2]) + sin(v[2]) && o[3] == sin(v[1]) &&
            o[4] == cos(v[0] * v[2]) && o[5] == o[0] && o[6] == v[0] * v[1] && o[8] == v[0] &&
            o[9] == 3.25 && o[10] == 3.25 && o[11] == v[0] * v[1] - sin(v[1]);
    tap_ok(exact, "fused: SINCOS results equal sin() and cos() exactly; repeated, input and "
                  "constant outputs are copies");
    for (i = 0; i < NO; i++) {
      double e = rel_err(o[i], ref[i], fabs(ref[i]));
      if (!(e <= 1e-15)) okv = 0;
      if (e > worst) worst = e;
    }
    tap_ok(okv, "fused: all %d outputs equal mbd_sym_eval (max rel %.1e; output 6 is read by "
                "later instructions)", NO, worst);
    mbd_tape_eval_tangent(t, v, dv, o2, d, w);
    same = memcmp(o, o2, sizeof o) == 0;
    for (i = 0; i < NO; i++) {
      double ds = 0.0, sc = 0.0;
      for (k = 0; k < 3; k++) {
        ds += dref[3 * i + k] * dv[k];
        sc += fabs(dref[3 * i + k] * dv[k]);
      }
      if (!(rel_err(d[i], ds, sc) <= 1e-13)) okd = 0;
    }
    tap_ok(same, "fused: tangent mode gives the same values bit for bit");
    tap_ok(okd && d[0] == cos(v[0] + v[1]) * (dv[0] + dv[1]) && d[8] == dv[0] && d[9] == 0.0 &&
               d[10] == 0.0 && d[5] == d[0],
           "fused: tangents equal the symbolic directional derivatives; SINCOS gives cos(a) a'");

    /* The same work array used by another tape in between (its constants and
     * inputs sit in the same slots). */
    t2 = mbd_tape_compile(g, 3, in, 2, &out[6], &err);
    if (t2 && mbd_tape_work_size(t2) <= ws) {
      double o4[2];
      for (i = 0; i < (int)(2 * ws + 1); i++) w[i] = -1e300;
      mbd_tape_eval(t2, v, o4, w);
      mbd_tape_eval(t, v, o3, w);
      tap_ok(memcmp(o, o3, sizeof o) == 0 && o4[0] == o[6] && o4[1] == o[7],
             "fused: results do not depend on what the work array held before");
    } else {
      tap_ok(0, "fused: second tape compiles (%s)", t2 ? "too large" : err.msg);
    }
    mbd_tape_free(t2);
    free(w);
  }
  mbd_tape_free(t);
  mbd_sym_free(g);
}

/* ---- integer powers ---- */

static void test_powi(void)
{
  static const int ns[] = { -64, -37, -13, -2, -1, 0, 1, 2, 3, 7, 31, 64, 65 };
  const size_t nn = sizeof ns / sizeof ns[0];
  static const double xs[] = { 1.0372, -0.9137, 2.6041 };
  mbd_sym *g = mbd_sym_alloc();
  mbd_node x = mbd_sym_var(g, "x"), out[sizeof ns / sizeof ns[0]];
  mbd_tape *t;
  mbd_err err;
  size_t i, j;

  for (i = 0; i < nn; i++) out[i] = mbd_sym_pow(g, x, C(g, ns[i]));
  t = mbd_tape_compile(g, 1, &x, nn, out, &err);
  if (!tap_ok(t != NULL, "powi: x^n for n in -64..65 compiles")) { mbd_sym_free(g); return; }
  for (j = 0; j < sizeof xs / sizeof xs[0]; j++) {
    double o[sizeof ns / sizeof ns[0]], d[sizeof ns / sizeof ns[0]], dx = 0.7131, worst = 0, worstd = 0;
    double *w = malloc((2 * mbd_tape_work_size(t) + 1) * sizeof *w);
    int ok = 1, okd = 1;
    mbd_tape_eval_tangent(t, &xs[j], &dx, o, d, w);
    for (i = 0; i < nn; i++) {
      double ref = pow(xs[j], ns[i]), dref = ns[i] * pow(xs[j], ns[i] - 1) * dx;
      /* binary powering rounds once per multiplication: allow 2|n| ulp */
      double tol = (2.0 * abs(ns[i]) + 2.0) * DBL_EPSILON;
      double e = rel_err(o[i], ref, fabs(ref)), ed = rel_err(d[i], dref, fabs(dref));
      if (!(e <= tol)) ok = 0;
      if (!(ed <= tol + 2 * DBL_EPSILON)) okd = 0;
      if (e / tol > worst) worst = e / tol;
      if (ed / tol > worstd) worstd = ed / tol;
    }
    tap_ok(ok, "powi: x^n matches pow() within 2|n|+2 ulp at x = %g (worst %.2f of tol)", xs[j], worst);
    tap_ok(okd, "powi: tangent n x^(n-1) dx matches at x = %g (worst %.2f of tol)", xs[j], worstd);
    free(w);
  }
  {
    double zero = 0.0, nzero = -0.0, o[sizeof ns / sizeof ns[0]], *w = malloc((mbd_tape_work_size(t) + 1) * sizeof *w);
    int ok = 1;
    mbd_tape_eval(t, &zero, o, w);
    for (i = 0; i < nn; i++) ok &= (o[i] == pow(0.0, ns[i]));
    mbd_tape_eval(t, &nzero, o, w);
    for (i = 0; i < nn; i++) ok &= (o[i] == pow(-0.0, ns[i]) && signbit(o[i]) == signbit(pow(-0.0, ns[i])));
    tap_ok(ok, "powi: x = +0 and -0 give pow()'s zeros and signed infinities");
    free(w);
  }
  mbd_tape_free(t);

  /* x^3 is LOAD, POWI, STORE: the exponent is an immediate, not a CONST. */
  t = mbd_tape_compile(g, 1, &x, 1, &out[8], &err);
  tap_ok(ns[8] == 3 && t && mbd_tape_n_instr(t) == 1,
         "powi: x^3 compiles to 1 instruction (got %zu)", t ? mbd_tape_n_instr(t) : 0);
  mbd_tape_free(t);

  /* Real POW with a non-constant exponent that is integer-valued at the point:
   * with y' = 0 the tangent must stay finite for a negative base. */
  {
    mbd_node y = mbd_sym_var(g, "y"), in[2] = { x, y }, f = mbd_sym_pow(g, x, y);
    double v[2] = { -1.3117, 3.0 }, dv[2] = { 0.6271, 0.0 }, o, d, *w;
    t = mbd_tape_compile(g, 2, in, 1, &f, &err);
    w = malloc((2 * mbd_tape_work_size(t) + 1) * sizeof *w);
    if (t) mbd_tape_eval_tangent(t, v, dv, &o, &d, w);
    tap_ok(t && o == pow(v[0], 3.0) && isfinite(d) &&
               rel_err(d, 3.0 * pow(v[0], 2.0) * dv[0], fabs(3.0 * pow(v[0], 2.0) * dv[0])) <= 1e-15,
           "pow: x^y at x = -1.3117, y = 3 with y' = 0 has finite tangent 3 x^2 x' (%.17g)",
           t ? d : NAN);
    free(w);
    mbd_tape_free(t);
  }
  mbd_sym_free(g);
}

/* ---- deep chain: f <- 0.99991 f + sin(y), 100000 levels ---- */

static void test_deep(void)
{
  enum { DEPTH = 100000 };
  mbd_sym *g = mbd_sym_alloc();
  mbd_node x = mbd_sym_var(g, "x"), y = mbd_sym_var(g, "y"), in[2] = { x, y }, f = x;
  mbd_node a = mbd_sym_const(g, 0.99991), sy = U(g, MBD_OP_SIN, y);
  mbd_tape *t;
  mbd_err err;
  int k;

  for (k = 0; k < DEPTH; k++) f = mbd_sym_add(g, mbd_sym_mul(g, a, f), sy);
  tap_ok(mbd_sym_status(g, NULL) == MBD_OK, "deep: chain of %d levels built", DEPTH);
  t = mbd_tape_compile(g, 2, in, 1, &f, &err);
  if (tap_ok(t != NULL, "deep: chain of depth %d compiles (%zu instructions, %zu slots)", DEPTH,
             t ? mbd_tape_n_instr(t) : 0, t ? mbd_tape_work_size(t) : 0)) {
    double v[2] = { 0.5731, 0.9166 }, dv[2] = { 1.113, -0.407 }, o, d, ref = v[0], dref = dv[0];
    double s = sin(v[1]), ds = cos(v[1]) * dv[1];
    double *w = malloc((2 * mbd_tape_work_size(t) + 1) * sizeof *w);
    for (k = 0; k < DEPTH; k++) {
      ref = 0.99991 * ref + s;
      dref = 0.99991 * dref + ds;
    }
    mbd_tape_eval_tangent(t, v, dv, &o, &d, w);
    /* fixed slots: 2 inputs, 1 output, 1 constant */
    tap_ok(mbd_tape_work_size(t) <= 4 + 3 && rel_err(o, ref, fabs(ref)) <= 1e-15 &&
               rel_err(d, dref, fabs(dref)) <= 1e-15,
           "deep: value %.17g and tangent %.17g match the C loop", o, d);
    free(w);
  }
  mbd_tape_free(t);
  mbd_sym_free(g);
}

/* ---- compass walker kinematics and Jacobian ---- */

static void test_compass(void)
{
  mbd_sym *g = mbd_sym_alloc();
  const char *names[8] = { "xh", "yh", "phi1", "phi2", "w", "c", "l", "r" };
  mbd_node v[8], pos[5], out[25];
  mbd_tape *t;
  mbd_err err;
  int i, j;

  for (i = 0; i < 8; i++) v[i] = mbd_sym_var(g, names[i]);
  for (i = 0; i < 2; i++) {
    mbd_node phi = v[2 + i], s = U(g, MBD_OP_SIN, phi), co = U(g, MBD_OP_COS, phi);
    pos[2 * i] = mbd_sym_add(g, mbd_sym_add(g, v[0], mbd_sym_mul(g, v[4], co)), mbd_sym_mul(g, v[5], s));
    pos[2 * i + 1] = mbd_sym_sub(g, mbd_sym_add(g, v[1], mbd_sym_mul(g, v[4], s)), mbd_sym_mul(g, v[5], co));
  }
  pos[4] = mbd_sym_sub(g, mbd_sym_sub(g, v[1], mbd_sym_mul(g, mbd_sym_sub(g, v[6], v[7]),
                                                          U(g, MBD_OP_COS, v[3]))),
                       v[7]);
  for (i = 0; i < 5; i++) {
    out[i] = pos[i];
    for (j = 0; j < 4; j++) out[5 + 4 * i + j] = mbd_sym_diff(g, pos[i], v[j]);
  }
  tap_ok(mbd_sym_status(g, NULL) == MBD_OK, "compass: kinematics and Jacobian built");
  t = mbd_tape_compile(g, 8, v, 25, out, &err);
  if (tap_ok(t != NULL, "compass: 5 positions + 20 Jacobian entries compile (%zu instr, %zu slots)",
             t ? mbd_tape_n_instr(t) : 0, t ? mbd_tape_work_size(t) : 0)) {
    double *w = malloc((2 * mbd_tape_work_size(t) + 1) * sizeof *w);
    double q[8] = { 0.3127, 0.9841, 0.2213, -0.3377, 0.0513, 0.1137, 1.0021, 0.2871 };
    double dq[8] = { 0.817, -0.233, 1.411, -0.697, 0, 0, 0, 0 };
    double o[25], d[25], ref[25] = { 0 }, ev = 0, et = 0;
    double W = q[4], Cc = q[5], L = q[6], R = q[7];
    for (i = 0; i < 2; i++) {
      double phi = q[2 + i], s = sin(phi), co = cos(phi);
      ref[2 * i] = q[0] + W * co + Cc * s;
      ref[2 * i + 1] = q[1] + W * s - Cc * co;
      ref[5 + 4 * (2 * i) + 0] = 1.0;
      ref[5 + 4 * (2 * i) + 2 + i] = -W * s + Cc * co;
      ref[5 + 4 * (2 * i + 1) + 1] = 1.0;
      ref[5 + 4 * (2 * i + 1) + 2 + i] = W * co + Cc * s;
    }
    ref[4] = q[1] - (L - R) * cos(q[3]) - R;
    ref[5 + 16 + 1] = 1.0;
    ref[5 + 16 + 3] = (L - R) * sin(q[3]);
    mbd_tape_eval_tangent(t, q, dq, o, d, w);
    for (i = 0; i < 25; i++) {
      double e = rel_err(o[i], ref[i], fabs(ref[i]) > 1 ? fabs(ref[i]) : 1);
      if (e > ev) ev = e;
    }
    tap_ok(ev <= 1e-15, "compass: positions, gap and Jacobian equal the C formulas (max err %.1e)", ev);
    /* Tangent of the positions = J dq. */
    for (i = 0; i < 5; i++) {
      double jd = 0, e;
      for (j = 0; j < 4; j++) jd += ref[5 + 4 * i + j] * dq[j];
      e = rel_err(d[i], jd, 1.0);
      if (e > et) et = e;
    }
    tap_ok(et <= 1e-15, "compass: tangent of the positions equals J dq (max err %.1e)", et);
    free(w);
  }
  mbd_tape_free(t);
  mbd_sym_free(g);
}

/* ---- error paths ---- */

static void test_errors(void)
{
  mbd_sym *g = mbd_sym_alloc();
  mbd_node x = mbd_sym_var(g, "x"), y = mbd_sym_var(g, "y");
  mbd_node ghost = mbd_sym_var(g, "ghost_var7");
  mbd_node f = mbd_sym_mul(g, mbd_sym_add(g, x, ghost), y), h = mbd_sym_mul(g, x, y);
  mbd_node in2[2] = { x, y }, bad_in[2] = { x, h }, dup_in[3] = { x, y, x }, bad_out;
  mbd_node extra_in[3] = { y, ghost, x };
  mbd_tape *t;
  mbd_err err;

  mbd_err_clear(&err);
  t = mbd_tape_compile(g, 2, in2, 1, &f, &err);
  tap_ok(!t && err.code == MBD_ENAME && strstr(err.msg, "ghost_var7"),
         "errors: reachable variable not among the inputs -> ENAME naming it (%s)", err.msg);
  mbd_tape_free(t);

  mbd_err_clear(&err);
  t = mbd_tape_compile(g, 2, bad_in, 1, &h, &err);
  tap_ok(!t && err.code == MBD_EINVAL, "errors: input that is not a VAR -> EINVAL (%s)", err.msg);
  mbd_tape_free(t);

  mbd_err_clear(&err);
  t = mbd_tape_compile(g, 3, dup_in, 1, &h, &err);
  tap_ok(!t && err.code == MBD_EINVAL && strstr(err.msg, "'x'"),
         "errors: duplicate input x -> EINVAL (%s)", err.msg);
  mbd_tape_free(t);

  bad_out = (mbd_node)(mbd_sym_node_count(g) + 5);
  mbd_err_clear(&err);
  t = mbd_tape_compile(g, 2, in2, 1, &bad_out, &err);
  tap_ok(!t && err.code == MBD_EINVAL, "errors: output id beyond the graph -> EINVAL (%s)", err.msg);
  mbd_tape_free(t);

  bad_out = MBD_NODE_ERR;
  mbd_err_clear(&err);
  t = mbd_tape_compile(g, 2, in2, 1, &bad_out, &err);
  tap_ok(!t && err.code == MBD_EINVAL, "errors: MBD_NODE_ERR as output -> EINVAL (%s)", err.msg);
  mbd_tape_free(t);

  mbd_err_clear(&err);
  t = mbd_tape_compile(NULL, 2, in2, 1, &h, &err);
  tap_ok(!t && err.code == MBD_EINVAL, "errors: NULL graph -> EINVAL");
  mbd_tape_free(t);

  /* The output count limit is checked before the list is read. */
  mbd_err_clear(&err);
  t = mbd_tape_compile(g, 2, in2, (size_t)MBD_TAPE_MAX_INSTR + 1, &h, &err);
  tap_ok(!t && err.code == MBD_ELIMIT, "errors: more outputs than MBD_TAPE_MAX_INSTR -> ELIMIT (%s)",
         err.msg);
  mbd_tape_free(t);

  /* An input that no output uses is fine; order y, ghost, x. */
  t = mbd_tape_compile(g, 3, extra_in, 1, &h, &err);
  if (tap_ok(t != NULL, "inputs: an unused input is accepted")) {
    double v[3] = { -0.7713, 123.0, 1.9051 }, o, *w = malloc((mbd_tape_work_size(t) + 1) * sizeof *w);
    mbd_tape_eval(t, v, &o, w);
    tap_ok(o == 1.9051 * -0.7713 && mbd_tape_n_instr(t) == 1,
           "inputs: x*y with inputs (y, ghost, x) reads positions 2 and 0 (one MUL)");
    free(w);
  }
  mbd_tape_free(t);

  /* The tape does not refer to the graph: it outlives it. */
  {
    mbd_tape *th = mbd_tape_compile(g, 2, in2, 1, &h, &err);
    double v[2] = { 1.4417, -0.3389 }, o = 0, w[4];
    mbd_sym_free(g);
    g = NULL;
    if (th && mbd_tape_work_size(th) <= 4) mbd_tape_eval(th, v, &o, w);
    tap_ok(th && o == 1.4417 * -0.3389, "lifetime: a tape evaluates after its graph is freed");
    mbd_tape_free(th);
  }

  /* An empty tape. */
  g = mbd_sym_alloc();
  t = mbd_tape_compile(g, 0, NULL, 0, NULL, &err);
  tap_ok(t && mbd_tape_n_instr(t) == 0 && mbd_tape_work_size(t) == 0,
         "empty: no outputs gives an empty tape");
  if (t) mbd_tape_eval(t, NULL, NULL, NULL);
  mbd_tape_free(t);
  mbd_sym_free(g);
}

/* ---- NaN in conditions ---- */

/* NaN equal to NaN; otherwise equal. */
static int same_or_nan(double a, double b)
{
  return isnan(a) ? isnan(b) : a == b;
}

/* Comparisons, logical operators and IF with a NaN operand give NaN in
 * every evaluator: the tape's value pass and tangent pass, and mbd_sym_eval
 * (the graph, after the constructors' simplification).  The tangents are
 * checked against the symbolic directional derivative. */
static void test_nan_truth(void)
{
  static const struct { const char *text; double want; double dwant; } c[] = {
    {"0/0 and 1", NAN, 0.0},
    {"1 and 0/0", NAN, 0.0},
    {"0 and 0/0", NAN, 0.0},
    {"0/0 and 1 > 0", NAN, 0.0},
    {"1 or 0/0", NAN, 0.0},
    {"0/0 or 0", NAN, 0.0},
    {"not(0/0)", NAN, 0.0},
    {"!(0/0 > 1)", NAN, 0.0},
    {"0/0 > 1", NAN, 0.0},
    {"0/0 >= 1", NAN, 0.0},
    {"0/0 < 1", NAN, 0.0},
    {"0/0 <= 1", NAN, 0.0},
    {"0/0 == 0/0", NAN, 0.0},
    {"0/0 != 0/0", NAN, 0.0},
    {"0/0 != 1", NAN, 0.0},
    {"x and y", NAN, 0.0},          /* x = 0/0 at run time */
    {"y or x", NAN, 0.0},
    {"!x", NAN, 0.0},
    {"x < y", NAN, 0.0},
    {"y == x", NAN, 0.0},
    {"x == x", NAN, 0.0},
    {"(x > 1) or y < 0.1", NAN, 0.0},
    {"if(x, 1.5, 2.5)", NAN, NAN},
    {"if(x > 0, 2*y, y*y)", NAN, NAN},
    {"min(x, y)", NAN, NAN},
    {"max(y, x)", NAN, NAN},
    {"if(y > 0, 3*y, x)", 1.5, 6.0},   /* the NaN branch is not taken (dy = 2) */
    {"y > 0 and 1/0 > y", 1.0, 0.0},  /* Inf is an ordinary value */
    {"y or 0", 1.0, 0.0},
  };
  enum { NC = sizeof c / sizeof *c };
  mbd_sym *g = mbd_sym_alloc();
  mbd_err err;
  mbd_node var[2], f[NC], jac[2 * NC];
  double in[2] = {NAN, 0.5}, din[2] = {0.75, 2.0}, ref[NC], dref[2 * NC];
  double out[NC], out2[NC], dout[NC], *w;
  mbd_tape *t;
  size_t i;
  int ok;
  var[0] = mbd_sym_var(g, "x");
  var[1] = mbd_sym_var(g, "y");
  for (i = 0; i < NC; i++) f[i] = mbd_sym_parse(g, c[i].text, NULL, NULL, NULL, &err);
  for (i = 0; i < NC; i++) {
    jac[2 * i] = mbd_sym_diff(g, f[i], var[0]);
    jac[2 * i + 1] = mbd_sym_diff(g, f[i], var[1]);
  }
  ok = mbd_sym_status(g, &err) == MBD_OK;
  t = ok ? mbd_tape_compile(g, 2, var, NC, f, &err) : NULL;
  if (!tap_ok(t != NULL, "NaN truth: %d expressions parsed and compiled (%s)", (int)NC,
              t ? "ok" : err.msg)) {
    mbd_sym_free(g);
    return;
  }
  w = malloc((2 * mbd_tape_work_size(t) + 1) * sizeof *w);
  mbd_tape_eval(t, in, out, w);
  mbd_tape_eval_tangent(t, in, din, out2, dout, w);
  ok = mbd_sym_eval(g, NC, f, in, ref) == MBD_OK && mbd_sym_eval(g, 2 * NC, jac, in, dref) == MBD_OK;
  for (i = 0; i < NC; i++) {
    double dsym = din[0] * dref[2 * i] + din[1] * dref[2 * i + 1];
    tap_ok(ok && same_or_nan(out[i], c[i].want) && same_or_nan(out2[i], c[i].want) &&
               same_or_nan(ref[i], c[i].want),
           "NaN truth: %s at x = 0/0, y = 0.5 is %g in the tape, its tangent pass and "
           "mbd_sym_eval (%g, %g, %g)", c[i].text, c[i].want, out[i], out2[i], ref[i]);
    tap_ok(ok && same_or_nan(dout[i], c[i].dwant) && same_or_nan(dsym, c[i].dwant),
           "NaN truth: the tangent of %s is %g, as the symbolic derivative (%g, %g)", c[i].text,
           c[i].dwant, dout[i], dsym);
  }
  free(w);
  mbd_tape_free(t);
  mbd_sym_free(g);
}

int main(void)
{
  test_corpus();
  test_nan_truth();
  test_structure();
  test_fused();
  test_powi();
  test_deep();
  test_compass();
  test_errors();
  return tap_done();
}
