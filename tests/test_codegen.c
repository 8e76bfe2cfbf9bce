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
 *   - the cache ($XDG_CACHE_HOME/libmbd, here a private directory): mode
 *     0700/0600, a second load is a hit with the same numbers; a truncated,
 *     a foreign (group/world-writable) and a corrupted entry are rebuilt, not
 *     loaded; an unwritable cache location still compiles; two processes
 *     compiling the same model at once both succeed and leave one valid
 *     entry;
 *   - the private directory is removed afterwards (TMPDIR left empty).
 * The build-time compiler is needed (skipped when configure found none). */
#include <dirent.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "libmbd/mbd.h"
#include "libmbd/engine/tangent.h"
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

/* the two tapes agree bit for bit at npts random points near x0; so do the
 * hoisted parameter-only prefix (mbd_tape_hoist) and the rest after it
 * (mbd_tape_eval_hoisted), compiled and interpreted (*nhoist: the points
 * where the tape had a prefix) */
static long compare(const mbd_tape *t, const double *x0, double spread, int npts, long *nfinite,
                    long *nhoist)
{
  size_t ni = mbd_tape_n_in(t), no = mbd_tape_n_out(t), nw = mbd_tape_work_size(t);
  size_t nh = mbd_tape_n_hoist(t);
  double *h1 = calloc(nh + 1, sizeof *h1), *h2 = calloc(nh + 1, sizeof *h2);
  double *in = calloc(ni + 1, sizeof *in), *din = calloc(ni + 1, sizeof *din);
  double *o1 = calloc(no + 1, sizeof *o1), *o2 = calloc(no + 1, sizeof *o2);
  double *d1 = calloc(no + 1, sizeof *d1), *d2 = calloc(no + 1, sizeof *d2);
  double *w = calloc(2 * nw + 1, sizeof *w);
  double *dn = calloc(3 * ni + 1, sizeof *dn), *dd = calloc(3 * no + 1, sizeof *dd);
  long bad = 0;
  if (!in || !din || !o1 || !o2 || !d1 || !d2 || !w || !h1 || !h2 || !dn || !dd) return -1;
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
    /* three directions at once (mbd_tape_eval_tangents: the values once in
     * generated code) = each by the interpreter */
    for (size_t i = 0; i < 3 * ni; i++) dn[i] = urand();
    mbd_tape_eval_tangents(t, in, 3, dn, ni, o1, dd, no, w);
    for (int j = 0; j < 3; j++) {
      mbd_tape_eval_tangent_interp(t, in, dn + (size_t)j * ni, o2, d2, w);
      if (memcmp(o1, o2, no * sizeof *o1) != 0 || memcmp(dd + (size_t)j * no, d2, no * sizeof *d2) != 0)
        bad++;
    }
    if (nh) {
      (*nhoist)++;
      mbd_tape_hoist(t, in, h1, w);
      mbd_tape_hoist_interp(t, in, h2, w);
      if (memcmp(h1, h2, nh * sizeof *h1) != 0) bad++;
      mbd_tape_eval_interp(t, in, o2, w);
      mbd_tape_eval_hoisted(t, in, h1, o1, w);
      if (memcmp(o1, o2, no * sizeof *o1) != 0) bad++;
      mbd_tape_eval_hoisted_interp(t, in, h2, o1, w);
      if (memcmp(o1, o2, no * sizeof *o1) != 0) bad++;
    }
  }
  free(h1);
  free(h2);
  free(in);
  free(din);
  free(o1);
  free(o2);
  free(d1);
  free(d2);
  free(w);
  free(dn);
  free(dd);
  return bad;
}

/* The generated forward dynamics (libmbd/tape/fwdgen.c) of the compiled
 * model mc against the general path of the interpreted one mi, in every
 * mode (every set of active contacts, up to 64 of them) at npts random
 * states: the return code, q̈ and λ as bit patterns (the sign of an exact
 * zero aside: fwdgen.c skips products with structural zeros), and the
 * tangents of the forward dynamics after it (which reuse the factorisation
 * the generated code leaves behind) likewise.  *ngen: the evaluations the
 * generated code answered. */
static long compare_forward(const mbd_model *mc, const mbd_model *mi, int npts, long *ngen,
                            long *nok)
{
  mbd_err e1 = {0}, e2 = {0};
  mbd_data *d1 = mbd_data_alloc(mc, &e1), *d2 = mbd_data_alloc(mi, &e2);
  mbd_tangent_ws *w1 = mbd_tangent_ws_alloc(mc, &e1), *w2 = mbd_tangent_ws_alloc(mi, &e2);
  int nq = mc->nq, nin = mc->nin, nc = mc->nc > 6 ? 6 : mc->nc;
  double *din = calloc((size_t)nin + 1, sizeof *din), *t1 = calloc((size_t)nq + 1, sizeof *t1);
  double *t2 = calloc((size_t)nq + 1, sizeof *t2);
  long bad = 0;
  if (!d1 || !d2 || !w1 || !w2 || !din || !t1 || !t2) return -1;
  for (unsigned mask = 0; mask < 1u << nc; mask++)
    for (int k = 0; k < npts; k++) {
      for (int i = 0; i < nin; i++) {
        d1->in[i] = i < 2 * nq ? 1.3 * urand() : i < 2 * nq + mc->np ? mc->p_default[i - 2 * nq] : 0.2 * urand();
        din[i] = urand();
      }
      for (int c = 0; c < mc->nc; c++) d1->active[c] = c < nc && (mask >> c & 1u);
      d1->t = d2->t = 0.25;
      memcpy(d2->in, d1->in, (size_t)nin * sizeof *din);
      memcpy(d2->active, d1->active, (size_t)mc->nc);
      *ngen += mbd_tape_forward(mc->tape_dyn, mask) != NULL;
      int r1 = mbd_forward(mc, d1, &e1), r2 = mbd_forward(mi, d2, &e2), same = r1 == r2;
      if (r1 != MBD_OK || !same) {
        bad += !same || strcmp(e1.msg, e2.msg) != 0;
        continue;
      }
      (*nok)++;
      for (int i = 0; i < nq; i++) same &= d1->qdd[i] == d2->qdd[i] && (d1->qdd[i] == 0.0 ||
                                           !memcmp(&d1->qdd[i], &d2->qdd[i], sizeof(double)));
      for (int i = 0; i < mc->ncomp; i++)
        same &= d1->lambda[i] == d2->lambda[i] &&
                (d1->lambda[i] == 0.0 || !memcmp(&d1->lambda[i], &d2->lambda[i], sizeof(double)));
      r1 = mbd_forward_tangents(mc, d1, w1, 1, din, (size_t)nin, t1, (size_t)nq, NULL, 0, &e1);
      r2 = mbd_forward_tangents(mi, d2, w2, 1, din, (size_t)nin, t2, (size_t)nq, NULL, 0, &e2);
      same &= r1 == r2;
      for (int i = 0; i < nq && r1 == MBD_OK; i++)
        same &= t1[i] == t2[i] && (t1[i] == 0.0 || !memcmp(&t1[i], &t2[i], sizeof(double)));
      if (!same && bad++ == 0)
        tap_diag("mode %u: the generated forward dynamics differs (q̈0 %.17g / %.17g)", mask,
                 d1->qdd[0], d2->qdd[0]);
    }
  mbd_tangent_ws_free(w1);
  mbd_tangent_ws_free(w2);
  mbd_data_free(d1);
  mbd_data_free(d2);
  free(din);
  free(t1);
  free(t2);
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
  long bad = 0, fin = 0, nhoist = 0;
  int all = 1;
  for (int k = 0; k < 6; k++) {
    if (!tapes[k]) continue;
    if (!mbd_tape_is_compiled(tapes[k])) all = 0;
    long b = compare(tapes[k], x0, 1.3, 2000, &fin, &nhoist);
    if (b) tap_diag("%s: tape %s: %ld evaluations differ", base, names[k], b);
    bad += b;
  }
  /* the reduced equations' tapes of every mode (run, positions, tangents —
   * the one with the function of all directions — and stage) */
  for (int r = 0; r < m->n_red; r++) {
    const mbd_tape *rt[4] = {m->red[r].tape, m->red[r].tape_pos, m->red[r].tape_tan, m->red[r].tape_stage};
    for (int k = 0; k < 4; k++) {
      if (!rt[k]) continue;
      if (!mbd_tape_is_compiled(rt[k])) all = 0;
      long b = compare(rt[k], x0, 1.3, 500, &fin, &nhoist);
      if (b) tap_diag("%s: reduced mode %d tape %d: %ld evaluations differ", base, r, k, b);
      bad += b;
    }
  }
  tap_ok(all && bad == 0 && fin > 0, "%s: every tape = the interpreter bit for bit at 2000 points (the reduced modes' at 500), "
         "values and tangents (three directions at once too), and the hoisted prefix and rest (%ld finite outputs, %ld points "
         "hoisted)", base, fin, nhoist);
  if (!strcmp(base, "compass.xml"))
    tap_ok(mbd_tape_n_hoist(m->tape_dyn) > 0 && nhoist >= 2000,
           "compass.xml: the dynamics tape has a parameter-only prefix (%zu instructions)",
           mbd_tape_n_pre(m->tape_dyn));
  /* the generated forward dynamics in every mode, against an interpreted copy */
  mbd_model *mi = mbd_model_load(path, 0, NULL, &err);
  long ngen = 0, nok = 0;
  long fb = mi ? compare_forward(m, mi, 2000 >> (m->nc > 3 ? 3 : m->nc), &ngen, &nok) : -1;
  tap_ok(fb == 0, "%s: mbd_forward with generated code = the general path (q̈, λ, tangents; %ld "
         "evaluations by generated code, %ld regular)", base, ngen, nok);
  if (!strcmp(base, "compass.xml"))
    tap_ok(ngen == 2000 && nok > 1000, "compass.xml: every mode has generated forward dynamics");
  mbd_model_free(mi);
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
  /* x as the parameter: its SINCOS, EXP, POWI, SUB, GT and the outputs of them
   * are the hoisted prefix */
  mbd_tape *t = okb ? mbd_tape_compile_split(g, 3, in, (size_t)n, out, 0, 1, &err) : NULL;
  if (!tap_ok(t != NULL && mbd_tape_n_hoist(t) > 0,
              "the all-instructions tape compiles (%d outputs; prefix of %zu instructions)", n,
              t ? mbd_tape_n_pre(t) : (size_t)0)) {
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
  long fin = 0, nh = 0, bad = compare(t, x0, 1.5, 2000, &fin, &nh);
  /* also exact zeros, NaN and infinite inputs */
  double specials[5] = {0.0, -0.0, NAN, INFINITY, -1.0};
  for (int a = 0; a < 5; a++)
    for (int b = 0; b < 5; b++) {
      double p[3] = {specials[a], specials[b], 2.385};
      bad += compare(t, p, 0.0, 1, &fin, &nh);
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

/* load compass.xml, codegen ON; *cached and the entry path; 1 if compiled
 * and bit for bit the interpreter at 200 points */
static int load_cg(const char *model, int *cached, char *entry, size_t size)
{
  mbd_err err = {0};
  mbd_model *m = mbd_model_load(model, 0, NULL, &err);
  mbd_codegen_stats st;
  int used = 0;
  if (!m) return 0;
  int rc = mbd_model_codegen(m, MBD_CODEGEN_ON, -1.0, &used, &st, &err);
  *cached = st.cached;
  if (entry) snprintf(entry, size, "%s", st.cache);
  double *x0 = calloc((size_t)m->nin + 1, sizeof *x0);
  for (int i = 0; i < m->np; i++) x0[2 * m->nq + i] = m->p_default[i];
  long fin = 0, nh = 0, bad = rc == MBD_OK && used ? compare(m->tape_dyn, x0, 1.3, 200, &fin, &nh) : 1;
  free(x0);
  mbd_model_free(m);
  return rc == MBD_OK && used && bad == 0;
}

static void check_cache(const char *model, const char *tmp)
{
  char cache[4096], entry[4096], e2[4096], dir[4200];
  struct stat sb;
  int cached = -1, ok;
  snprintf(cache, sizeof cache, "%s/xdg", tmp);
  setenv("XDG_CACHE_HOME", cache, 1);
  ok = load_cg(model, &cached, entry, sizeof entry);
  snprintf(dir, sizeof dir, "%s/libmbd", cache);
  tap_ok(ok && !cached && stat(dir, &sb) == 0 && (sb.st_mode & 0777) == 0700 &&
         stat(entry, &sb) == 0 && (sb.st_mode & 0777) == 0600,
         "cache: first load compiles; directory 0700, entry 0600 (%s)", entry);
  /* the second load finds the entry by the fast key (codegen.c: no source
   * emitted), a second name of the same file */
  ok = load_cg(model, &cached, e2, sizeof e2);
  {
    struct stat s1, s2;
    tap_ok(ok && cached && strcmp(entry, e2) != 0 && stat(entry, &s1) == 0 && stat(e2, &s2) == 0 &&
           s1.st_ino == s2.st_ino, "cache: second load is a hit by the fast key (%s, a link to "
           "the entry), bit for bit", e2);
  }
  {
    mbd_err err = {0};
    mbd_model *m = mbd_model_load(model, 0, NULL, &err);
    int used = 0;
    int rc = m ? mbd_model_codegen(m, MBD_CODEGEN_AUTO, 10.0, &used, NULL, &err) : -1;
    tap_ok(rc == MBD_OK && used, "cache: auto with a short run uses the cached code");
    mbd_model_free(m);
  }
  /* truncated */
  if (stat(entry, &sb) == 0 && truncate(entry, sb.st_size / 2) != 0) sb.st_size = -1;
  ok = load_cg(model, &cached, NULL, 0);
  tap_ok(ok && !cached, "cache: a truncated entry is rebuilt, not loaded");
  ok = load_cg(model, &cached, NULL, 0);
  tap_ok(ok && cached, "cache: ... and the rebuilt entry is a hit");
  /* foreign: writable by others */
  chmod(entry, 0666);
  ok = load_cg(model, &cached, NULL, 0);
  tap_ok(ok && !cached && stat(entry, &sb) == 0 && (sb.st_mode & 0777) == 0600,
         "cache: a world-writable entry is not trusted: rebuilt and replaced (0600)");
  /* corrupted: one byte of the object changed, size kept */
  {
    FILE *f = fopen(entry, "r+b");
    int c;
    long mid = stat(entry, &sb) == 0 ? (long)sb.st_size / 2 : 200;
    if (f && fseek(f, mid, SEEK_SET) == 0 && (c = fgetc(f)) != EOF && fseek(f, mid, SEEK_SET) == 0)
      fputc(c ^ 0x5a, f);
    if (f) fclose(f);
  }
  ok = load_cg(model, &cached, NULL, 0);
  tap_ok(ok && !cached, "cache: a corrupted entry (its middle byte changed) is rebuilt, not loaded");
  /* a cache location that cannot be written (a path under a regular file) */
  snprintf(e2, sizeof e2, "%s/plainfile", tmp);
  FILE *pf = fopen(e2, "w");
  if (pf) fclose(pf);
  setenv("XDG_CACHE_HOME", e2, 1);
  ok = load_cg(model, &cached, entry, sizeof entry);
  tap_ok(ok && !cached && entry[0] == 0, "cache: an unusable cache location: compiled, no cache");
  /* two processes at once on an empty cache */
  snprintf(cache, sizeof cache, "%s/xdg2", tmp);
  setenv("XDG_CACHE_HOME", cache, 1);
  pid_t p[2];
  for (int k = 0; k < 2; k++)
    if ((p[k] = fork()) == 0) {
      int c;
      _exit(load_cg(model, &c, NULL, 0) ? 0 : 1);
    }
  int both = 1;
  for (int k = 0; k < 2; k++) {
    int st = 0;
    if (p[k] < 0 || waitpid(p[k], &st, 0) < 0 || !WIFEXITED(st) || WEXITSTATUS(st) != 0) both = 0;
  }
  ok = load_cg(model, &cached, NULL, 0);
  tap_ok(both && ok && cached, "cache: two processes compiling at once both succeed; the entry "
         "left is valid (a hit)");
  /* no temporary files left in the cache directory */
  {
    char d2[4200];
    snprintf(d2, sizeof d2, "%s/libmbd", cache);
    DIR *d = opendir(d2);
    struct dirent *e;
    int n = 0, tmps = 0, inodes = 0;
    ino_t ino = 0;
    while (d && (e = readdir(d))) {
      char f[4600];
      struct stat fs;
      size_t len = strlen(e->d_name);
      if (e->d_name[0] == '.' && (e->d_name[1] == 0 || e->d_name[1] == '.')) continue;
      if (!strncmp(e->d_name, ".tmp-", 5) || !strncmp(e->d_name, ".lnk-", 5) ||
          strstr(e->d_name, ".tmp-"))
        tmps++;
      /* the read model file's entry (libmbd/xml/spec_cache.c) is not counted */
      if (len > 5 && !strcmp(e->d_name + len - 5, ".spec")) continue;
      n++;
      snprintf(f, sizeof f, "%s/%s", d2, e->d_name);
      if (stat(f, &fs) == 0 && (inodes == 0 || fs.st_ino != ino)) inodes++, ino = fs.st_ino;
    }
    if (d) closedir(d);
    tap_ok(n == 2 && inodes == 1 && tmps == 0, "cache: one entry under its two keys (source and "
           "fast), no temporary file left (%d files)", n);
  }
  unsetenv("XDG_CACHE_HOME");
}

static void rm_tree(const char *path)
{
  DIR *d = opendir(path);
  struct dirent *e;
  char p[4096];
  if (!d) {
    unlink(path);
    return;
  }
  while ((e = readdir(d))) {
    if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
    snprintf(p, sizeof p, "%s/%s", path, e->d_name);
    rm_tree(p);
  }
  closedir(d);
  rmdir(path);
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
  /* a private TMPDIR, to see that the compiler's directory is removed, and
   * no cache (its own checks below use a private one) */
  snprintf(tmp, sizeof tmp, "%s/mbd-test-codegen-XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
  if (!mkdtemp(tmp)) return 1;
  char cachetmp[4096];
  snprintf(cachetmp, sizeof cachetmp, "%s-cache", tmp);
  if (mkdir(cachetmp, 0700) != 0) return 1;
  setenv("TMPDIR", tmp, 1);
  setenv("MBD_CODEGEN_CACHE", "off", 1);
  check_ops();
  snprintf(dir, sizeof dir, "%s/models", src);
  scan(dir, &n_models);
  snprintf(dir, sizeof dir, "%s/tests/models", src);
  scan(dir, &n_models);
  tap_ok(n_models >= 20, "%d models compiled and compared", n_models);
  snprintf(model, sizeof model, "%s/models/compass.xml", src);
  check_fallback(model);
  unsetenv("MBD_CODEGEN_CACHE");
  check_cache(model, cachetmp);
  tap_ok(dir_empty(tmp), "the compiler's private directories are removed");
  rmdir(tmp);
  rm_tree(cachetmp);
  return tap_done();
}
