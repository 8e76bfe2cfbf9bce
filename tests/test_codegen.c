/* tests/test_codegen.c — generated code (libmbd/tape/codegen.c) gives the
 * interpreter's numbers bit for bit:
 *   - every model in models/ and tests/models/ that loads: each of its tapes
 *     (dynamics, positions, auxiliaries, fails, initial state, drawing),
 *     compiled by mbd_model_codegen(ON), against mbd_tape_eval_interp at 2000
 *     random points, values and tangents (random directions), compared as
 *     bit patterns;
 *   - a tape of every instruction (POW, POWI of several exponents, the
 *     truth values, IF; zero, NaN and infinite inputs; outputs that are
 *     inputs or constants or repeat a node) the same way;
 *   - the fallback: no compiler ($MBD_CODEGEN_CC=/nonexistent): ON fails
 *     with a message naming the compiler and leaves the tapes interpreted,
 *     AUTO returns MBD_OK with the reason; a compiler that fails
 *     ($MBD_CODEGEN_CC=false) likewise;
 *   - AUTO with a short expected run compiles nothing;
 *   - the private directory is removed afterwards (TMPDIR left empty).
 * The build-time compiler is needed (skipped when configure found none). */
#include <dirent.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "libmbd/mbd.h"
#include "libmbd/tape/codegen.h"
#include "tests/tap.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

static unsigned long long rng = 0x2545F4914F6CDD1DULL;
static double urand(void)   /* xorshift64*, uniform in (-1, 1) */
{
  rng ^= rng >> 12;
  rng ^= rng << 25;
  rng ^= rng >> 27;
  return (double)((rng * 2685821657736338717ULL) >> 11) / 9007199254740992.0 * 2.0 - 1.0;
}

/* the two tapes agree bit for bit at npts random points near x0 */
static long compare(const mbd_tape *t, const double *x0, double spread, int npts, long *nfinite)
{
  size_t ni = mbd_tape_n_in(t), no = mbd_tape_n_out(t), nw = mbd_tape_work_size(t);
  double *in = calloc(ni + 1, sizeof *in), *din = calloc(ni + 1, sizeof *din);
  double *o1 = calloc(no + 1, sizeof *o1), *o2 = calloc(no + 1, sizeof *o2);
  double *d1 = calloc(no + 1, sizeof *d1), *d2 = calloc(no + 1, sizeof *d2);
  double *w = calloc(2 * nw + 1, sizeof *w);
  long bad = 0;
  if (!in || !din || !o1 || !o2 || !d1 || !d2 || !w) return -1;
  for (int k = 0; k < npts; k++) {
    for (size_t i = 0; i < ni; i++) {
      in[i] = x0[i] * (1.0 + 0.1 * urand()) + spread * urand();
      din[i] = urand();
    }
    mbd_tape_eval(t, in, o1, w);
    mbd_tape_eval_interp(t, in, o2, w);
    if (memcmp(o1, o2, no * sizeof *o1) != 0) bad++;
    mbd_tape_eval_tangent(t, in, din, o1, d1, w);
    mbd_tape_eval_tangent_interp(t, in, din, o2, d2, w);
    if (memcmp(o1, o2, no * sizeof *o1) != 0 || memcmp(d1, d2, no * sizeof *d1) != 0) bad++;
    for (size_t i = 0; i < no; i++) *nfinite += isfinite(o1[i]) && isfinite(d1[i]);
  }
  free(in);
  free(din);
  free(o1);
  free(o2);
  free(d1);
  free(d2);
  free(w);
  return bad;
}

static void check_model(const char *path, int *n_models)
{
  mbd_err err = {0};
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  if (!m) return;   /* the bad-*.xml models are refused: nothing to compile */
  (*n_models)++;
  int used = 0;
  mbd_codegen_stats st;
  int rc = mbd_model_codegen(m, MBD_CODEGEN_ON, -1.0, &used, &st, &err);
  const char *base = strrchr(path, '/') ? strrchr(path, '/') + 1 : path;
  if (!tap_ok(rc == MBD_OK && used, "%s: compiled (%zu instructions, %.0f ms)", base, st.n_instr,
              1e3 * st.t_compile)) {
    tap_diag("%s", err.msg);
    mbd_model_free(m);
    return;
  }
  double *x0 = calloc((size_t)m->nin + 1, sizeof *x0);
  for (int i = 0; i < m->nin; i++) x0[i] = 0.0;
  for (int i = 0; i < m->np; i++) x0[2 * m->nq + i] = m->p_default[i];
  const mbd_tape *tapes[6] = {m->tape_dyn, m->tape_pos, m->tape_aux, m->tape_fail, m->tape_init,
                              m->tape_draw};
  const char *names[6] = {"dyn", "pos", "aux", "fail", "init", "draw"};
  long bad = 0, fin = 0;
  int all = 1;
  for (int k = 0; k < 6; k++) {
    if (!tapes[k]) continue;
    if (!mbd_tape_is_compiled(tapes[k])) all = 0;
    long b = compare(tapes[k], x0, 1.3, 2000, &fin);
    if (b) tap_diag("%s: tape %s: %ld of 4000 evaluations differ", base, names[k], b);
    bad += b;
  }
  tap_ok(all && bad == 0 && fin > 0, "%s: every tape = the interpreter bit for bit at 2000 points, "
         "values and tangents (%ld finite outputs)", base, fin);
  free(x0);
  mbd_model_free(m);
}

static void scan(const char *dir, int *n_models)
{
  DIR *d = opendir(dir);
  struct dirent *e;
  char *names[256];
  int n = 0;
  if (!d) return;
  while ((e = readdir(d)) && n < 256) {
    size_t l = strlen(e->d_name);
    if (l > 4 && !strcmp(e->d_name + l - 4, ".xml")) names[n++] = strdup(e->d_name);
  }
  closedir(d);
  for (int i = 0; i < n; i++) {
    char p[4096];
    snprintf(p, sizeof p, "%s/%s", dir, names[i]);
    check_model(p, n_models);
    free(names[i]);
  }
}

/* a tape of every instruction, with the edge cases of the truth values */
static void check_ops(void)
{
  mbd_sym *g = mbd_sym_alloc();
  mbd_err err = {0};
  if (!g) return;
  mbd_node x = mbd_sym_var(g, "x"), y = mbd_sym_var(g, "y"), z = mbd_sym_var(g, "z");
  mbd_node c = mbd_sym_const(g, 2.385);
  mbd_node out[40];
  int n = 0;
#define U(op, a) mbd_sym_unary(g, MBD_OP_##op, a)
#define BI(op, a, b) mbd_sym_binary(g, MBD_OP_##op, a, b)
  out[n++] = mbd_sym_add(g, x, y);
  out[n++] = mbd_sym_sub(g, x, c);
  out[n++] = mbd_sym_mul(g, x, y);
  out[n++] = mbd_sym_div(g, x, z);
  out[n++] = mbd_sym_neg(g, y);
  out[n++] = mbd_sym_pow(g, z, y);
  out[n++] = mbd_sym_pow(g, x, mbd_sym_const(g, 3.0));
  out[n++] = mbd_sym_pow(g, y, mbd_sym_const(g, -5.0));
  out[n++] = mbd_sym_pow(g, mbd_sym_add(g, x, z), mbd_sym_const(g, 0.0));
  out[n++] = mbd_sym_pow(g, z, mbd_sym_const(g, 0.5));
  out[n++] = U(SIN, x);
  out[n++] = U(COS, x);   /* with the SIN: one SINCOS */
  out[n++] = U(COS, y);
  out[n++] = U(TAN, y);
  out[n++] = U(EXP, x);
  out[n++] = U(LOG, z);
  out[n++] = U(SQRT, z);
  out[n++] = BI(ATAN2, x, y);
  out[n++] = U(ABS, y);
  out[n++] = BI(LT, x, y);
  out[n++] = BI(LE, x, z);
  out[n++] = BI(GT, x, c);
  out[n++] = BI(GE, y, x);
  out[n++] = BI(EQ, x, y);
  out[n++] = BI(NE, x, y);
  out[n++] = BI(AND, BI(GT, x, y), BI(LT, y, z));
  out[n++] = BI(OR, BI(GT, x, y), z);
  out[n++] = U(NOT, BI(LT, x, y));
  out[n++] = mbd_sym_if(g, BI(LT, x, y), mbd_sym_mul(g, x, z), U(SIN, y));
  out[n++] = mbd_sym_if(g, z, x, y);
  out[n++] = x;              /* an output that is an input */
  out[n++] = c;              /* a constant output */
  out[n++] = out[2];         /* a node repeated */
#undef U
#undef BI
  mbd_node in[3] = {x, y, z};
  int okb = 1;
  for (int i = 0; i < n; i++)
    if (out[i] < 0) okb = 0;
  mbd_tape *t = okb ? mbd_tape_compile(g, 3, in, (size_t)n, out, &err) : NULL;
  if (!tap_ok(t != NULL, "the all-instructions tape compiles (%d outputs)", n)) {
    tap_diag("%s", err.msg);
    mbd_sym_free(g);
    return;
  }
  mbd_codegen_stats st;
  int rc = mbd_tape_codegen(&t, 1, NULL, &st, &err);
  tap_ok(rc == MBD_OK && mbd_tape_is_compiled(t), "the all-instructions tape is compiled by %s",
         st.compiler);
  if (rc != MBD_OK) tap_diag("%s", err.msg);
  const double x0[3] = {0.7, -0.4, 1.9};
  long fin = 0, bad = compare(t, x0, 1.5, 2000, &fin);
  /* also exact zeros, NaN and infinite inputs */
  double specials[5] = {0.0, -0.0, NAN, INFINITY, -1.0};
  for (int a = 0; a < 5; a++)
    for (int b = 0; b < 5; b++) {
      double p[3] = {specials[a], specials[b], 2.385};
      bad += compare(t, p, 0.0, 1, &fin);
    }
  tap_ok(bad == 0, "every instruction = the interpreter bit for bit (2025 points, %ld differ)", bad);
  mbd_tape_free(t);
  mbd_sym_free(g);
}

static int dir_empty(const char *dir)
{
  DIR *d = opendir(dir);
  struct dirent *e;
  int n = 0;
  if (!d) return 0;
  while ((e = readdir(d)))
    if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) n++;
  closedir(d);
  return n == 0;
}

static void check_fallback(const char *model)
{
  mbd_err err = {0};
  mbd_model *m = mbd_model_load(model, 0, NULL, &err);
  int used = 1, rc;
  if (!m) return;
  setenv("MBD_CODEGEN_CC", "/nonexistent/cc", 1);
  rc = mbd_model_codegen(m, MBD_CODEGEN_ON, -1.0, &used, NULL, &err);
  tap_ok(rc < 0 && !used && !mbd_tape_is_compiled(m->tape_dyn) && strstr(err.msg, "/nonexistent/cc"),
         "no compiler, on: an error naming it, the tapes interpreted (%s)", err.msg);
  memset(&err, 0, sizeof err);
  rc = mbd_model_codegen(m, MBD_CODEGEN_AUTO, -1.0, &used, NULL, &err);
  tap_ok(rc == MBD_OK && !used && err.code < 0 && err.msg[0],
         "no compiler, auto: MBD_OK, interpreted, the reason given (%s)", err.msg);
  setenv("MBD_CODEGEN_CC", "false", 1);
  memset(&err, 0, sizeof err);
  rc = mbd_model_codegen(m, MBD_CODEGEN_ON, -1.0, &used, NULL, &err);
  tap_ok(rc < 0 && !used && strstr(err.msg, "failed"), "a failing compiler: an error (%s)", err.msg);
  unsetenv("MBD_CODEGEN_CC");
  memset(&err, 0, sizeof err);
  rc = mbd_model_codegen(m, MBD_CODEGEN_AUTO, 10.0, &used, NULL, &err);
  tap_ok(rc == MBD_OK && !used && !mbd_tape_is_compiled(m->tape_dyn),
         "auto with 10 expected evaluations: not compiled");
  rc = mbd_model_codegen(m, MBD_CODEGEN_AUTO, 1e9, &used, NULL, &err);
  tap_ok(rc == MBD_OK && used, "auto with 1e9 expected evaluations: compiled");
  mbd_codegen_mode md;
  setenv("MBD_CODEGEN", "on", 1);
  int e1 = mbd_codegen_mode_env(MBD_CODEGEN_OFF) == MBD_CODEGEN_ON;
  setenv("MBD_CODEGEN", "bogus", 1);
  int e2 = mbd_codegen_mode_env(MBD_CODEGEN_AUTO) == MBD_CODEGEN_AUTO;
  unsetenv("MBD_CODEGEN");
  tap_ok(e1 && e2 && mbd_codegen_mode_parse("auto", &md) == 0 && md == MBD_CODEGEN_AUTO &&
         mbd_codegen_mode_parse("yes", &md) < 0, "modes: parse, $MBD_CODEGEN");
  mbd_model_free(m);
}

int main(void)
{
  const char *src = getenv("MBD_SRCDIR");
  char dir[4096], tmp[4096], model[4096];
  int n_models = 0;
  if (!src) src = MBD_SRCDIR;
  if (!mbd_codegen_cc()) {
    printf("1..0 # SKIP configured without a run-time C compiler\n");
    return 0;
  }
  /* a private TMPDIR, to see that the compiler's directory is removed */
  snprintf(tmp, sizeof tmp, "%s/mbd-test-codegen-XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
  if (!mkdtemp(tmp)) return 1;
  setenv("TMPDIR", tmp, 1);
  check_ops();
  snprintf(dir, sizeof dir, "%s/models", src);
  scan(dir, &n_models);
  snprintf(dir, sizeof dir, "%s/tests/models", src);
  scan(dir, &n_models);
  tap_ok(n_models >= 20, "%d models compiled and compared", n_models);
  snprintf(model, sizeof model, "%s/models/compass.xml", src);
  check_fallback(model);
  tap_ok(dir_empty(tmp), "the compiler's private directories are removed");
  rmdir(tmp);
  return tap_done();
}
