/* tests/bench/bench_codegen.c — the two back ends of issue 16 item 1,
 * measured on the compass walker (models/compass.xml) and a 50-link chain
 * (tests/bench/gen_models.c):
 *   - the system C compiler (cc, as libmbd/tape/codegen.c runs it: posix_spawn,
 *     -fPIC -shared -ffp-contract=off, then dlopen) at -O0, -O1, -O2;
 *   - libgccjit (in process: IR built from the tape, compiled in memory) at
 *     optimisation levels 0, 1, 2 (built only when configure found it);
 * both on the same function, the value of the dynamics tape (tape_dyn) as
 * straight-line code: compile time (best of 3), evaluation time against the
 * interpreter (ns per call, best of 5), and whether the result is the
 * interpreter's bit for bit.  Then the whole model (all tapes, values and
 * tangents) through mbd_model_codegen, as the engine uses it, and where
 * `--codegen auto` breaks even (evaluations of tape_dyn that pay for the
 * compilation).  The numbers are reported, never enforced.
 *
 *   bench_codegen [NLINKS [LEVEL]]   (default 50 links; optimisation levels
 *                                      0 .. LEVEL, default 2; a 50-link
 *                                      chain at -O1 takes longer than
 *                                      half an hour, so `bench_codegen 50 0`
 *                                      measures -O0 alone) */
#include <dlfcn.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "config.h"
#include "libmbd/mbd.h"
#include "libmbd/tape/codegen.h"
#include "tests/bench/gen_models.h"

#ifdef MBD_HAVE_GCCJIT
#include <libgccjit.h>
#include "libmbd/tape/tape_internal.h"
#endif

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static volatile double sink;
static int max_level = 2;   /* the highest optimisation level measured */

/* ns per call of f (or the interpreter when f is NULL), best of 5 */
static double time_eval(const mbd_tape *t, mbd_tape_fn f, const double *in0, double *out, double *w)
{
  size_t ni = mbd_tape_n_in(t);
  double *in = malloc(ni * sizeof *in), best = INFINITY;
  memcpy(in, in0, ni * sizeof *in);
  int n = (int)(2e7 / (double)(mbd_tape_n_instr(t) + 10)) + 1;
  for (int r = 0; r < 5; r++) {
    double t0 = now();
    for (int i = 0; i < n; i++) {
      in[0] = in0[0] + 1e-9 * (i & 7);
      if (f) f(in, out, w);
      else mbd_tape_eval_interp(t, in, out, w);
      sink = out[0];
    }
    best = fmin(best, (now() - t0) / n);
  }
  free(in);
  return 1e9 * best;
}

static int same_as_interp(const mbd_tape *t, mbd_tape_fn f, const double *in)
{
  size_t no = mbd_tape_n_out(t);
  double *a = calloc(no + 1, sizeof *a), *b = calloc(no + 1, sizeof *b);
  double *w = calloc(mbd_tape_work_size(t) + 1, sizeof *w);
  f(in, a, w);
  mbd_tape_eval_interp(t, in, b, w);
  int same = memcmp(a, b, no * sizeof *a) == 0;
  free(a);
  free(b);
  free(w);
  return same;
}

/* ---- the system compiler on the value function alone --------------------- */

static int run_cc(const char *cc, const char *opt, const char *src, const char *so)
{
  pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    int fd = open("/dev/null", O_WRONLY);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
    }
    execl(cc, cc, opt, "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math", "-w", "-o", so,
          src, "-lm", (char *)NULL);
    _exit(127);
  }
  int st;
  if (waitpid(pid, &st, 0) < 0) return -1;
  return WIFEXITED(st) && WEXITSTATUS(st) == 0 ? 0 : -1;
}

static void bench_cc(const char *dir, mbd_tape *t, const double *in, double interp_ns)
{
  const char *cc = mbd_codegen_cc();
  char src[4096], so[4096];
  mbd_err err = {0};
  if (!cc) {
    printf("    cc: none configured\n");
    return;
  }
  snprintf(src, sizeof src, "%s/v.c", dir);
  /* the generated unit without the tangent function */
  {
    char *buf = NULL;
    size_t len = 0;
    FILE *m = open_memstream(&buf, &len);
    if (!m || mbd_tape_emit_c(m, &t, 1, &err) != MBD_OK) return;
    fclose(m);
    char *cut = strstr(buf, "void mbd_cg0_t(");
    if (cut) *cut = 0;
    FILE *f = fopen(src, "w");
    if (!f) return;
    fputs(buf, f);
    fclose(f);
    free(buf);
  }
  const char *opts[3] = {"-O0", "-O1", "-O2"};
  for (int k = 0; k < (mbd_tape_n_instr(t) > 20000 ? 2 : 3) && k <= max_level; k++) {
    double best = INFINITY;
    snprintf(so, sizeof so, "%s/v%d.so", dir, k);
    int ok = 1;
    int reps = mbd_tape_n_instr(t) > 20000 ? 1 : 3;
    for (int r = 0; r < reps && ok; r++) {
      double t0 = now();
      if (run_cc(cc, opts[k], src, so) != 0) ok = 0;
      void *dl = ok ? dlopen(so, RTLD_NOW | RTLD_LOCAL) : NULL;
      double dt = now() - t0;
      if (!dl) {
        ok = 0;
        break;
      }
      best = fmin(best, dt);
      if (r == reps - 1) {
        void *p = dlsym(dl, "mbd_cg0");
        mbd_tape_fn f;
        memcpy(&f, &p, sizeof p);
        double *out = calloc(mbd_tape_n_out(t) + 1, sizeof *out);
        double *w = calloc(mbd_tape_work_size(t) + 1, sizeof *w);
        double ns = time_eval(t, f, in, out, w);
        printf("    cc %s     compile+load %8.1f ms   eval %9.1f ns  (interpreter %9.1f ns, "
               "x%.1f)  %s\n", opts[k], 1e3 * best, ns, interp_ns, interp_ns / ns,
               same_as_interp(t, f, in) ? "bit for bit" : "DIFFERS");
        free(out);
        free(w);
      }
      dlclose(dl);
    }
    if (!ok) printf("    cc %s: failed\n", opts[k]);
    unlink(so);
  }
  unlink(src);
}

/* ---- libgccjit on the same function ---------------------------------------- */

#ifdef MBD_HAVE_GCCJIT
typedef struct jit {
  gcc_jit_context *c;
  gcc_jit_type *dbl, *intt;
  gcc_jit_rvalue *in;
  gcc_jit_lvalue **loc;
  const mbd_tape *t;
} jit;

static gcc_jit_rvalue *jval(jit *j, int32_t s)
{
  const mbd_tape *t = j->t;
  size_t u = (size_t)s;
  if (u < t->n_in)
    return gcc_jit_lvalue_as_rvalue(gcc_jit_context_new_array_access(
      j->c, NULL, j->in, gcc_jit_context_new_rvalue_from_int(j->c, j->intt, (int)u)));
  if (u >= t->n_in + t->n_out && u < t->n_in + t->n_imm)
    return gcc_jit_context_new_rvalue_from_double(j->c, j->dbl, t->imm[u - t->n_in]);
  return gcc_jit_lvalue_as_rvalue(j->loc[u]);
}

/* the value function of t as gccjit IR (arithmetic and libm calls; a tape
 * with truth values or IF is not measured); NULL if unsupported */
static gcc_jit_result *jit_compile(const mbd_tape *t, int level, double *secs)
{
  jit j;
  double t0 = now();
  memset(&j, 0, sizeof j);
  j.t = t;
  j.c = gcc_jit_context_acquire();
  gcc_jit_context_set_int_option(j.c, GCC_JIT_INT_OPTION_OPTIMIZATION_LEVEL, level);
  j.dbl = gcc_jit_context_get_type(j.c, GCC_JIT_TYPE_DOUBLE);
  j.intt = gcc_jit_context_get_type(j.c, GCC_JIT_TYPE_INT);
  gcc_jit_type *pd = gcc_jit_type_get_pointer(j.dbl);
  gcc_jit_type *cpd = gcc_jit_type_get_pointer(gcc_jit_type_get_const(j.dbl));
  gcc_jit_param *ps[3] = {gcc_jit_context_new_param(j.c, NULL, cpd, "in"),
                          gcc_jit_context_new_param(j.c, NULL, pd, "out"),
                          gcc_jit_context_new_param(j.c, NULL, pd, "w")};
  gcc_jit_function *fn = gcc_jit_context_new_function(
    j.c, NULL, GCC_JIT_FUNCTION_EXPORTED, gcc_jit_context_get_type(j.c, GCC_JIT_TYPE_VOID),
    "mbd_jit", 3, ps, 0);
  j.in = gcc_jit_param_as_rvalue(ps[0]);
  const char *n1[] = {"sin", "cos", "tan", "exp", "log", "sqrt", "fabs"};
  gcc_jit_function *f1[7];
  for (int i = 0; i < 7; i++) {
    gcc_jit_param *p1 = gcc_jit_context_new_param(j.c, NULL, j.dbl, "x");
    f1[i] = gcc_jit_context_new_function(j.c, NULL, GCC_JIT_FUNCTION_IMPORTED, j.dbl, n1[i], 1,
                                         &p1, 0);
  }
  gcc_jit_param *p2[2] = {gcc_jit_context_new_param(j.c, NULL, j.dbl, "x"),
                          gcc_jit_context_new_param(j.c, NULL, j.dbl, "y")};
  gcc_jit_function *fpow = gcc_jit_context_new_function(j.c, NULL, GCC_JIT_FUNCTION_IMPORTED,
                                                        j.dbl, "pow", 2, p2, 0);
  gcc_jit_param *p3[2] = {gcc_jit_context_new_param(j.c, NULL, j.dbl, "x"),
                          gcc_jit_context_new_param(j.c, NULL, j.dbl, "y")};
  gcc_jit_function *fatan2 = gcc_jit_context_new_function(j.c, NULL, GCC_JIT_FUNCTION_IMPORTED,
                                                          j.dbl, "atan2", 2, p3, 0);
  j.loc = calloc(t->work_size + 1, sizeof *j.loc);
  gcc_jit_block *b = gcc_jit_function_new_block(fn, "entry");
  for (size_t s = t->n_in; s < t->work_size; s++) {
    if (s >= t->n_in + t->n_out && s < t->n_in + t->n_imm) continue;
    char name[32];
    snprintf(name, sizeof name, "w%zu", s);
    j.loc[s] = gcc_jit_function_new_local(fn, NULL, j.dbl, name);
    if (s < t->n_in + t->n_out)
      gcc_jit_block_add_assignment(b, NULL, j.loc[s], gcc_jit_context_new_rvalue_from_double(
                                                        j.c, j.dbl, t->imm[s - t->n_in]));
  }
  int ok = 1;
  for (size_t i = 0; i < t->n_instr && ok; i++) {
    const tape_instr *I = &t->ins[i];
    gcc_jit_rvalue *A = jval(&j, I->a), *r = NULL;
    enum gcc_jit_binary_op bop;
    int f = -1;
    switch (I->op) {
    case T_ADD: bop = GCC_JIT_BINARY_OP_PLUS; goto bin;
    case T_SUB: bop = GCC_JIT_BINARY_OP_MINUS; goto bin;
    case T_MUL: bop = GCC_JIT_BINARY_OP_MULT; goto bin;
    case T_DIV: bop = GCC_JIT_BINARY_OP_DIVIDE;
    bin:
      r = gcc_jit_context_new_binary_op(j.c, NULL, bop, j.dbl, A, jval(&j, I->b));
      break;
    case T_NEG: r = gcc_jit_context_new_unary_op(j.c, NULL, GCC_JIT_UNARY_OP_MINUS, j.dbl, A); break;
    case T_POW: {
      gcc_jit_rvalue *args[2] = {A, jval(&j, I->b)};
      r = gcc_jit_context_new_call(j.c, NULL, fpow, 2, args);
      break;
    }
    case T_ATAN2: {
      gcc_jit_rvalue *args[2] = {A, jval(&j, I->b)};
      r = gcc_jit_context_new_call(j.c, NULL, fatan2, 2, args);
      break;
    }
    case T_POWI: {   /* the interpreter's squaring, unrolled */
      unsigned m = I->b < 0 ? (unsigned)(-I->b) : (unsigned)I->b;
      gcc_jit_rvalue *acc = gcc_jit_context_new_rvalue_from_double(j.c, j.dbl, 1.0), *p = A;
      while (m) {
        if (m & 1u) acc = gcc_jit_context_new_binary_op(j.c, NULL, GCC_JIT_BINARY_OP_MULT, j.dbl, acc, p);
        m >>= 1;
        if (m) p = gcc_jit_context_new_binary_op(j.c, NULL, GCC_JIT_BINARY_OP_MULT, j.dbl, p, p);
      }
      if (I->b < 0)
        acc = gcc_jit_context_new_binary_op(j.c, NULL, GCC_JIT_BINARY_OP_DIVIDE, j.dbl,
                                            gcc_jit_context_new_rvalue_from_double(j.c, j.dbl, 1.0), acc);
      r = acc;
      break;
    }
    case T_SINCOS: {
      char xn[32];
      snprintf(xn, sizeof xn, "x%zu", i);
      gcc_jit_lvalue *x = gcc_jit_function_new_local(fn, NULL, j.dbl, xn);
      gcc_jit_block_add_assignment(b, NULL, x, A);
      gcc_jit_rvalue *xr = gcc_jit_lvalue_as_rvalue(x);
      gcc_jit_block_add_assignment(b, NULL, j.loc[I->dst], gcc_jit_context_new_call(j.c, NULL, f1[0], 1, &xr));
      gcc_jit_block_add_assignment(b, NULL, j.loc[I->b], gcc_jit_context_new_call(j.c, NULL, f1[1], 1, &xr));
      continue;
    }
    case T_SIN: f = 0; break;
    case T_COS: f = 1; break;
    case T_TAN: f = 2; break;
    case T_EXP: f = 3; break;
    case T_LOG: f = 4; break;
    case T_SQRT: f = 5; break;
    case T_ABS: f = 6; break;
    default: ok = 0; break;
    }
    if (f >= 0) r = gcc_jit_context_new_call(j.c, NULL, f1[f], 1, &A);
    if (r) gcc_jit_block_add_assignment(b, NULL, j.loc[I->dst], r);
  }
  gcc_jit_rvalue *out = gcc_jit_param_as_rvalue(ps[1]);
  for (size_t i = 0; i < t->n_out && ok; i++)
    gcc_jit_block_add_assignment(
      b, NULL,
      gcc_jit_context_new_array_access(j.c, NULL, out,
                                       gcc_jit_context_new_rvalue_from_int(j.c, j.intt, (int)i)),
      gcc_jit_lvalue_as_rvalue(j.loc[t->n_in + i]));
  for (size_t i = 0; i < t->n_fix && ok; i++)
    gcc_jit_block_add_assignment(
      b, NULL,
      gcc_jit_context_new_array_access(j.c, NULL, out,
                                       gcc_jit_context_new_rvalue_from_int(j.c, j.intt, t->fix[2 * i])),
      jval(&j, t->fix[2 * i + 1]));
  gcc_jit_block_end_with_void_return(b, NULL);
  gcc_jit_result *res = ok ? gcc_jit_context_compile(j.c) : NULL;
  gcc_jit_context_release(j.c);
  free(j.loc);
  *secs = now() - t0;
  return res;
}

static void bench_jit(mbd_tape *t, const double *in, double interp_ns)
{
  for (int level = 0; level <= (mbd_tape_n_instr(t) > 20000 ? 1 : 2) && level <= max_level; level++) {
    double best = INFINITY, secs;
    gcc_jit_result *res = NULL;
    int reps = mbd_tape_n_instr(t) > 20000 ? 1 : 3;
    for (int r = 0; r < reps; r++) {
      if (res) gcc_jit_result_release(res);
      res = jit_compile(t, level, &secs);
      if (!res) break;
      best = fmin(best, secs);
    }
    if (!res) {
      printf("    libgccjit -O%d: not measured (the tape has an instruction the IR builder "
             "here does not cover, or the compilation failed)\n", level);
      continue;
    }
    void *p = gcc_jit_result_get_code(res, "mbd_jit");
    mbd_tape_fn f;
    memcpy(&f, &p, sizeof p);
    double *out = calloc(mbd_tape_n_out(t) + 1, sizeof *out);
    double *w = calloc(mbd_tape_work_size(t) + 1, sizeof *w);
    double ns = time_eval(t, f, in, out, w);
    printf("    libgccjit -O%d  compile      %8.1f ms   eval %9.1f ns  (interpreter %9.1f ns, "
           "x%.1f)  %s\n", level, 1e3 * best, ns, interp_ns, interp_ns / ns,
           same_as_interp(t, f, in) ? "bit for bit" : "DIFFERS");
    free(out);
    free(w);
    gcc_jit_result_release(res);
  }
}
#endif

static void bench_model(const char *label, const char *path, const char *dir)
{
  mbd_err err = {0};
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  if (!m) {
    printf("%s: %s\n", label, err.msg);
    return;
  }
  mbd_data *d = mbd_data_alloc(m, &err);
  double *in = calloc((size_t)m->nin + 1, sizeof *in);
  for (int i = 0; i < m->nq; i++) {
    in[i] = 0.1 + 0.01 * i;
    in[m->nq + i] = -0.3 + 0.02 * i;
  }
  for (int i = 0; i < m->np; i++) in[2 * m->nq + i] = m->p_default[i];
  mbd_tape *t = m->tape_dyn;
  double *out = calloc(mbd_tape_n_out(t) + 1, sizeof *out);
  double *w = calloc(2 * mbd_tape_work_size(t) + 1, sizeof *w);
  double interp = time_eval(t, NULL, in, out, w);
  printf("%s: nq %d, tape_dyn %zu instructions, %zu outputs, %zu work slots\n", label, m->nq,
         mbd_tape_n_instr(t), mbd_tape_n_out(t), mbd_tape_work_size(t));
  printf("  value of tape_dyn (best of 3 compilations):\n");
  bench_cc(dir, t, in, interp);
#ifdef MBD_HAVE_GCCJIT
  bench_jit(t, in, interp);
#else
  printf("    libgccjit: not found by configure (Debian: libgccjit-12-dev)\n");
#endif
  /* the whole model, as the engine compiles it (not for a large one: the
   * tangents take several times the value's compile time) */
  if (mbd_tape_n_instr(t) > 20000) {
    printf("  whole model: not compiled here (tape_dyn has %zu instructions)\n",
           mbd_tape_n_instr(t));
    free(in);
    free(out);
    free(w);
    mbd_data_free(d);
    mbd_model_free(m);
    return;
  }
  mbd_codegen_stats st;
  int used = 0;
  double t0 = now();
  int rc = mbd_model_codegen(m, MBD_CODEGEN_ON, -1.0, &used, &st, &err);
  double tall = now() - t0;
  if (rc == MBD_OK && used) {
    double ns = time_eval(t, NULL, in, out, w);   /* the interpreter */
    /* compiled: mbd_tape_eval goes through the attached function */
    double best = INFINITY;
    int n = (int)(2e7 / (double)(mbd_tape_n_instr(t) + 10)) + 1;
    for (int r = 0; r < 5; r++) {
      double s0 = now();
      for (int i = 0; i < n; i++) {
        in[0] = 0.1 + 1e-9 * (i & 7);
        mbd_tape_eval(t, in, out, w);
        sink = out[0];
      }
      best = fmin(best, (now() - s0) / n);
    }
    double saved = ns - 1e9 * best;
    printf("  whole model (all tapes, values and tangents; mbd_model_codegen, cc -O1): %zu "
           "instructions, emit %.1f ms, compile %.1f ms, load %.1f ms, total %.1f ms\n",
           st.n_instr, 1e3 * st.t_emit, 1e3 * st.t_compile, 1e3 * st.t_load, 1e3 * tall);
    printf("  tape_dyn through mbd_tape_eval: interpreted %.1f ns, compiled %.1f ns; "
           "break-even after %.3g evaluations (auto's model: %.3g)\n", ns, 1e9 * best,
           saved > 0 ? tall / (1e-9 * saved) : INFINITY,
           (0.060 + 4e-6 * (double)st.n_instr) / (1.5e-9 * (double)mbd_tape_n_instr(t)));
  } else {
    printf("  whole model: %s\n", err.msg);
  }
  free(in);
  free(out);
  free(w);
  mbd_data_free(d);
  mbd_model_free(m);
}

int main(int argc, char **argv)
{
  int nlinks = argc > 1 ? atoi(argv[1]) : 50;
  if (argc > 2) max_level = atoi(argv[2]);
  const char *src = getenv("MBD_SRCDIR");
  char path[4096];
  if (!src || !*src) src = MBD_SRCDIR;
  setvbuf(stdout, NULL, _IOLBF, 0);   /* a long compilation: show each line as it comes */
  char *dir = gen_tmpdir("bench-codegen");
  if (!dir) return 1;
  printf("bench_codegen: the system C compiler (%s) against libgccjit\n",
         mbd_codegen_cc() ? mbd_codegen_cc() : "none");
  snprintf(path, sizeof path, "%s/models/compass.xml", src);
  bench_model("compass walker", path, dir);
  if (nlinks > 0) {
    char *chain = gen_chain_file(dir, nlinks);
    char label[64];
    snprintf(label, sizeof label, "%d-link chain", nlinks);
    if (chain) bench_model(label, chain, dir);
    if (chain) unlink(chain);
    free(chain);
  }
  gen_rmdir(dir);
  free(dir);
  return 0;
}
