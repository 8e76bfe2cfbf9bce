/* tests/test_scale.c — loading at the documented limits (issue 21, item 14).
 *
 *  - a chain of 10 000 parameters (MBD_XML_MAX_ITEMS), each defined in terms
 *    of the one after it in the file (tests/bench/gen_models.c, pchain
 *    reversed): it loads, the last parameter has the value of the recurrence
 *    computed in C, and so has M̄;
 *  - the sparse TMT assembly against the dense one (the test hook
 *    mbd_compile_test_dense_tmt): on a star with 200 legs, an 8-link chain
 *    and every bundled model, the same M̄ pattern, the same expression DAG
 *    and tape sizes, and bit-identical outputs of the dynamics, position,
 *    auxiliary and drawing tapes at random states;
 *  - a star at the joint limit (hip xh, yh, th and 9 997 legs: 10 000 joints,
 *    9 998 bodies): it loads, M̄ is the arrowhead (gen_star_nnz), and the
 *    engine computes the initial state and one forward dynamics;
 *  - a singular M̄ (a massless leg) is refused as before with 104
 *    coordinates, and above 2 048 coordinates from the sparse factorisation
 *    with a message naming the coordinate and the limit;
 *  - a foot on each of 6 000 legs: the dense constraint Jacobian (ncomp × nq
 *    tape outputs) over the tape limit is refused before it is built.
 * Before the fix the chain took about 800 s and the star far longer than
 * that; the loads are checked against a CPU-time bound of 30 s each (100 s
 * under AddressSanitizer; none with MBD_TEST_LIGHT=1, where the sizes are
 * 2 000 parameters and 1 000 legs), and a watchdog fails the program after
 * 600 s instead of letting it run for hours. */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "libmbd/compile/compile_internal.h"
#include "libmbd/mbd.h"
#include "tests/bench/gen_models.h"
#include "tests/tap.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

static int light(void)
{
  const char *e = getenv("MBD_TEST_LIGHT");
  return e && *e && strcmp(e, "0") != 0;
}

static double cpu_bound(void)
{
#if defined(__SANITIZE_ADDRESS__)
  return 100.0;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
  return 100.0;
#endif
#endif
  return 30.0;
}

static double cpu_now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void on_alarm(int sig)
{
  static const char msg[] = "not ok - watchdog: still loading after 600 s\nBail out!\n";
  (void)sig;
  if (write(1, msg, sizeof msg - 1) < 0) _exit(2);
  _exit(1);
}

static unsigned long long rng_state = 0x2545f4914f6cdd1dULL;
static double urand(void)   /* xorshift64*, uniform in (-1, 1) */
{
  rng_state ^= rng_state >> 12;
  rng_state ^= rng_state << 25;
  rng_state ^= rng_state >> 27;
  return (double)((rng_state * 2685821657736338717ULL) >> 11) / 9007199254740992.0 * 2.0 - 1.0;
}

/* Compile generated XML text (NULL on error, message in err). */
static mbd_model *compile_text(const char *xml, size_t len, const char *name, mbd_err *err)
{
  mbd_spec *s = mbd_xml_load_memory(xml, len, name, err);
  mbd_model *m;
  if (!s) return NULL;
  m = mbd_compile(s, err);
  mbd_spec_free(s);
  return m;
}

enum { GEN_STAR, GEN_CHAIN, GEN_PCHAIN };

/* Generate a model into memory and compile it; *cpu gets the CPU time of
 * the load (XML and compile). */
static mbd_model *compile_gen(int kind, int n, int arg, double *cpu, mbd_err *err)
{
  char *buf = NULL;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  mbd_model *m = NULL;
  int rc;
  if (!f) {
    mbd_err_set(err, MBD_ENOMEM, "open_memstream failed");
    return NULL;
  }
  rc = kind == GEN_STAR ? gen_star(f, n, 1, arg) : kind == GEN_CHAIN ? gen_chain(f, n) : gen_pchain(f, n, arg);
  if (fclose(f) != 0 || rc != 0) {
    free(buf);
    mbd_err_set(err, MBD_EIO, "generating the model failed");
    return NULL;
  }
  double t0 = cpu_now();
  m = compile_text(buf, len, "generated.xml", err);
  if (cpu) *cpu = cpu_now() - t0;
  free(buf);
  return m;
}

/* ------------------------------------------------- the parameter chain */

static void test_pchain(void)
{
  int n = light() ? 2000 : MBD_XML_MAX_ITEMS;
  double cpu = 0.0, want = gen_pchain_value(n);
  mbd_err err;
  mbd_model *m = compile_gen(GEN_PCHAIN, n, 1, &cpu, &err);
  if (!tap_ok(m != NULL, "a chain of %d parameters, each using the next one in the file, loads%s%s", n,
              m ? "" : ": ", m ? "" : err.msg))
    return;
  tap_diag("parameter chain of %d: loaded in %.3f s CPU", n, cpu);
  if (!light()) tap_ok(cpu < cpu_bound(), "... in %.2f s CPU (bound %.0f s)", cpu, cpu_bound());
  tap_ok(m->np == 1 && strcmp(m->p_names[0], "p1") == 0, "one leaf parameter, p1 (np = %d)", m->np);
  tap_ok(m->n_masses == 1 && fabs(m->mass_value[0] - want) <= 1e-12 * want,
         "p%d = %.17g at the defaults (the recurrence gives %.17g)", n,
         m->n_masses == 1 ? m->mass_value[0] : NAN, want);
  /* M̄ at q = 0: m (cos² + sin²) + I = p_n + 0.01 */
  mbd_data *d = mbd_data_alloc(m, &err);
  if (tap_ok(d != NULL, "run state allocated")) {
    memset(d->q, 0, sizeof(double) * (size_t)m->nq);
    tap_ok(mbd_forward(m, d, &err) == MBD_OK, "forward dynamics at q = 0");
    tap_near(d->dyn[m->dyn.mbar], want + 0.01, 1e-12, "M̄ = p_n + 0.01 from the tape");
    mbd_data_free(d);
  }
  mbd_model_free(m);
}

/* ------------------------------------ sparse against dense assembly */

/* Evaluate a tape at `in` into a fresh array (NULL on failure). */
static double *eval_tape(const mbd_tape *t, size_t nout, const double *in)
{
  double *out = calloc(nout + 1, sizeof *out);
  double *work = calloc(mbd_tape_work_size(t) + 1, sizeof *work);
  if (out && work) mbd_tape_eval(t, in, out, work);
  free(work);
  if (!work) {
    free(out);
    return NULL;
  }
  return out;
}

/* Number of outputs that differ in their bits (NaN equal to NaN); -1 if an
 * evaluation failed. */
static long tape_diff(const mbd_tape *a, const mbd_tape *b, size_t nout, const double *in)
{
  double *x = eval_tape(a, nout, in), *y = eval_tape(b, nout, in);
  long nd = 0;
  if (!x || !y) nd = -1;
  for (size_t i = 0; nd >= 0 && i < nout; i++)
    if (memcmp(&x[i], &y[i], sizeof x[i]) != 0 && !(isnan(x[i]) && isnan(y[i]))) nd++;
  free(x);
  free(y);
  return nd;
}

static void compare(const char *what, const mbd_model *s, const mbd_model *d)
{
  int same = s->nq == d->nq && s->mbar_nnz == d->mbar_nnz && s->dyn.n == d->dyn.n &&
             s->aux.n == d->aux.n && s->n_draw == d->n_draw && s->nin == d->nin;
  if (!tap_ok(same, "%s: same sizes (nq %d, M̄ entries %d / %d)", what, s->nq, s->mbar_nnz, d->mbar_nnz))
    return;
  tap_ok(memcmp(s->mbar_colptr, d->mbar_colptr, sizeof(int) * ((size_t)s->nq + 1)) == 0 &&
             memcmp(s->mbar_rowidx, d->mbar_rowidx, sizeof(int) * (size_t)s->mbar_nnz) == 0,
         "%s: the same M̄ pattern", what);
  tap_ok(s->nodes_dag == d->nodes_dag && s->nodes_tree == d->nodes_tree &&
             s->tape_dyn_instr == d->tape_dyn_instr,
         "%s: the same equations (%zu DAG nodes, %zu dynamics instructions; dense %zu, %zu)", what,
         s->nodes_dag, s->tape_dyn_instr, d->nodes_dag, d->tape_dyn_instr);
  double *in = calloc((size_t)s->nin + 1, sizeof *in);
  long bad = 0;
  for (int rep = 0; rep < 3 && in; rep++) {
    for (int i = 0; i < s->nin; i++) in[i] = 1.7 * urand();
    for (int i = 0; i < s->np; i++) in[2 * s->nq + i] = s->p_default[i] * (1.0 + 0.2 * urand());
    long r[4] = {tape_diff(s->tape_dyn, d->tape_dyn, (size_t)s->dyn.n, in),
                 tape_diff(s->tape_pos, d->tape_pos, (size_t)s->ncomp * ((size_t)s->nq + 1), in),
                 tape_diff(s->tape_aux, d->tape_aux, (size_t)s->aux.n, in),
                 tape_diff(s->tape_draw, d->tape_draw, (size_t)s->n_draw, in)};
    for (int k = 0; k < 4; k++) bad += r[k] < 0 ? 1000000 : r[k];
  }
  tap_ok(in && bad == 0, "%s: M̄, f̄, g, D, D2, energies, guards, fails and drawing bit-identical at 3 "
                         "random states (%ld differ)", what, bad);
  free(in);
}

static void test_dense_reference(void)
{
  static const char *const files[] = {"asymmetric", "compass", "goswami", "hipspring", "kneed",
                                      "rimless", "roundfoot-hipmass", "simplest",
                                      /* spatial: angular velocity rows and inertia blocks */
                                      "../tests/models/spatial-dpend", "../tests/models/spatial-slider",
                                      "../tests/models/spatial-top"};
  mbd_err err;
  for (int fam = 0; fam < 2; fam++) {
    int kind = fam == 0 ? GEN_STAR : GEN_CHAIN, n = fam == 0 ? 200 : 8;
    mbd_model *s = compile_gen(kind, n, 2, NULL, &err), *d;
    mbd_compile_test_dense_tmt(1);
    d = compile_gen(kind, n, 2, NULL, &err);
    mbd_compile_test_dense_tmt(0);
    char what[64];
    snprintf(what, sizeof what, "%s with %d %s", fam == 0 ? "star" : "chain", n, fam == 0 ? "legs" : "links");
    if (tap_ok(s && d, "%s: compiled sparse and dense", what)) compare(what, s, d);
    if (s && fam == 0)
      tap_ok(s->mbar_nnz == gen_star_nnz(n, 1), "%s: M̄ is the arrowhead (%d entries, expected %ld)", what,
             s->mbar_nnz, gen_star_nnz(n, 1));
    mbd_model_free(s);
    mbd_model_free(d);
  }
  for (size_t i = 0; i < sizeof files / sizeof *files; i++) {
    char path[4096];
    snprintf(path, sizeof path, "%s/models/%s.xml", MBD_SRCDIR, files[i]);
    mbd_model *s = mbd_model_load(path, 0, NULL, &err), *d;
    mbd_compile_test_dense_tmt(1);
    d = mbd_model_load(path, 0, NULL, &err);
    mbd_compile_test_dense_tmt(0);
    if (tap_ok(s && d, "models/%s.xml: compiled sparse and dense", files[i])) compare(files[i], s, d);
    mbd_model_free(s);
    mbd_model_free(d);
  }
}

/* --------------------------------------------- the star at the limit */

static void test_star_limit(void)
{
  int n = light() ? 1000 : MBD_XML_MAX_ITEMS - 3;   /* + xh, yh, th: 10 000 joints */
  double cpu = 0.0;
  mbd_err err;
  mbd_model *m = compile_gen(GEN_STAR, n, 2, &cpu, &err);
  if (!tap_ok(m != NULL, "a star with %d legs (%d joints) loads%s%s", n, n + 3, m ? "" : ": ",
              m ? "" : err.msg))
    return;
  tap_diag("star with %d legs: loaded in %.3f s CPU", n, cpu);
  if (!light()) tap_ok(cpu < cpu_bound(), "... in %.2f s CPU (bound %.0f s)", cpu, cpu_bound());
  tap_ok(m->nq == n + 3 && m->mbar_nnz == gen_star_nnz(n, 1), "M̄ %dx%d is the arrowhead (%d entries, expected %ld)",
         m->nq, m->nq, m->mbar_nnz, gen_star_nnz(n, 1));
  double t0 = cpu_now();
  mbd_data *d = mbd_data_alloc(m, &err);
  int rc = d ? mbd_initial_state(m, d, &err) : -1;
  if (rc == MBD_OK) rc = mbd_forward(m, d, &err);
  tap_ok(d && rc == MBD_OK, "initial state and forward dynamics (%s, %.2f s CPU)%s%s",
         d ? mbd_la_name(mbd_la_backend(d->la)) : "-", cpu_now() - t0, rc == MBD_OK ? "" : ": ",
         rc == MBD_OK ? "" : err.msg);
  if (d && rc == MBD_OK) {
    int finite = 1;
    for (int i = 0; i < m->nq; i++) finite &= isfinite(d->qdd[i]) != 0;
    tap_ok(finite, "the accelerations are finite");
  }
  mbd_data_free(d);
  mbd_model_free(m);
}

/* ------------------------------------------- a singular M̄, sparse check */

/* A star with n legs and one more leg, "limp", without inertia: M̄ is
 * singular and no contact fixes the limp coordinate. */
static mbd_model *compile_limp(int n, mbd_err *err)
{
  char *buf = NULL;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  mbd_model *m;
  if (!f) {
    mbd_err_set(err, MBD_ENOMEM, "open_memstream failed");
    return NULL;
  }
  fprintf(f, "<model name=\"limp\"><world gravity=\"9.81\" slope=\"0.01\"/>\n<body name=\"hip\">\n"
             "<joint name=\"xh\" type=\"slide\" axis=\"1 0\"/><joint name=\"yh\" type=\"slide\" axis=\"0 1\"/>\n"
             "<joint name=\"th\" type=\"hinge\"/><inertial mass=\"2\" inertia=\"0.05\"/>\n");
  for (int k = 1; k <= n; k++)
    fprintf(f, "<body name=\"leg%d\"><joint name=\"phi%d\" type=\"hinge\"/>"
               "<inertial mass=\"1.3\" inertia=\"0.013\" com=\"0.01, -0.37\"/></body>\n", k, k);
  fprintf(f, "<body name=\"limp\"><joint name=\"limp\" type=\"hinge\"/></body>\n</body></model>\n");
  if (fclose(f) != 0) {
    free(buf);
    mbd_err_set(err, MBD_EIO, "generating the model failed");
    return NULL;
  }
  m = compile_text(buf, len, "limp.xml", err);
  free(buf);
  return m;
}

static void test_singular_sparse(void)
{
  mbd_err err;
  /* 104 coordinates: CHOLMOD finds it singular, the dense check names it */
  mbd_model *m = compile_limp(100, &err);
  tap_ok(!m && err.code == MBD_ESINGULAR && strstr(err.msg, "coordinate 'limp' has no inertia and no contact") &&
             strstr(err.msg, "limp.xml:"),
         "a star with 100 legs and a massless one is refused as before: %s", m ? "(loaded)" : err.msg);
  mbd_model_free(m);
  /* 2 104 coordinates: refused from the sparse factorisation, no dense copy */
  double t0 = cpu_now();
  m = compile_limp(2100, &err);
  tap_ok(!m && err.code == MBD_ESINGULAR && strstr(err.msg, "coordinate 'limp' has no inertia") &&
             strstr(err.msg, "more than 2048 coordinates") && strstr(err.msg, "limp.xml:"),
         "with 2100 legs it is refused naming the coordinate and the limit (%.2f s CPU): %s", cpu_now() - t0,
         m ? "(loaded)" : err.msg);
  mbd_model_free(m);
}

/* A foot on every one of 6000 legs: D would have 12000 x 6003 entries,
 * more than a tape's outputs; refused before it is built. */
static void test_jacobian_limit(void)
{
  mbd_err err;
  double cpu = 0.0;
  mbd_model *m = compile_gen(GEN_STAR, 6000, 6000, &cpu, &err);
  tap_ok(!m && err.code == MBD_ELIMIT && strstr(err.msg, "12000 constraint components x 6003 coordinates") &&
             strstr(err.msg, "67108864"),
         "6000 feet on 6000 legs: the dense constraint Jacobian is refused (%.2f s CPU): %s", cpu,
         m ? "(loaded)" : err.msg);
  if (!light()) tap_ok(cpu < cpu_bound(), "... in %.2f s CPU (bound %.0f s)", cpu, cpu_bound());
  mbd_model_free(m);
}

int main(void)
{
  if (!light()) {
    signal(SIGALRM, on_alarm);
    alarm(600);
  }
  test_pchain();
  test_dense_reference();
  test_star_limit();
  test_singular_sparse();
  test_jacobian_limit();
  return tap_done();
}
