/* tests/bench/bench_compass.c — the generic engine against a hand-specialised
 * compass walker (tests/bench/compass_hand.c) on models/compass.xml.
 *
 *  1. validation: the hand step map S(v) agrees with mbd_gait_map (same
 *     method, dt, tolerances) on the paper's states and random perturbations
 *     of them, for RK4 dt = 1e-3 and DOPRI5 at rtol = atol = 1e-12; exit 1
 *     when they differ by more than 1e-7 (the expectation is ~1e-9);
 *  2. time per step map, generic vs hand (best of several repeats);
 *  3. a full Newton fixed-point search (eq 10) from {0.15, -1, -1} to
 *     |Δv| < 1e-12, mbd_gait_fixedpoint vs the same loop on the hand map;
 *  4. the cost of the engine's pieces per call (forward dynamics, positions,
 *     auxiliary tape, projection) against the hand equations of motion;
 *  5. the whole process `mbd-run fixedpoint models/compass.xml` (fork/exec,
 *     20 runs, best and median).
 * Times: CLOCK_MONOTONIC.  Timing targets are reported, never enforced.
 *
 *   bench_compass [--profile generic|hand] [--method rk4|dopri] [--maps N]
 *   bench_compass --quick      (validation only)
 * --profile runs only N step maps of one side (for callgrind/perf).
 * The model is $MBD_SRCDIR/models/compass.xml; mbd-run is looked up in
 * $MBD_BUILDDIR (default: the build tree this was compiled in). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <time.h>
#include <unistd.h>

#include "libmbd/mbd.h"
#include "tests/bench/compass_hand.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif
#ifndef MBD_BUILDDIR
#define MBD_BUILDDIR "."
#endif

#define REPEATS 11
#define FP_REPEATS 7
#define BATCH_S 0.02    /* time per repeat of the per-map timing */
#define AGREE_FAIL 1e-7
#define AGREE_GOAL 1e-9

static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* CPU time of this thread: less sensitive to a loaded machine */
static double now_cpu(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static unsigned long long rng_state;
static double urand(void)   /* xorshift64*, uniform in (-1, 1) */
{
  rng_state ^= rng_state >> 12;
  rng_state ^= rng_state << 25;
  rng_state ^= rng_state >> 27;
  return (double)((rng_state * 2685821657736338717ULL) >> 11) / 9007199254740992.0 * 2.0 - 1.0;
}

static int cmp_double(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

typedef struct cfg {
  const char *name;
  mbd_sim_opts sim;
} cfg;

static void make_cfg(cfg *c, mbd_integ_kind kind)
{
  mbd_sim_opts_default(&c->sim);
  c->sim.method = kind;
  c->sim.dt = 1e-3;
  if (kind == MBD_INTEG_DOPRI5) c->sim.rtol = c->sim.atol = 1e-12;
  c->name = kind == MBD_INTEG_RK4 ? "rk4" : "dopri";
}

typedef struct side {
  mbd_gait *g;
  ch_map *h;
} side;

static int open_side(const mbd_model *m, const cfg *c, side *s, mbd_err *err)
{
  mbd_gait_opts go;
  ch_params p;
  mbd_gait_opts_default(&go);
  go.jac = MBD_JAC_FORWARD;   /* the same Newton as the hand code's */
  go.sim = c->sim;
  go.tol = 1e-12;
  ch_params_table1(&p);
  if (!(s->g = mbd_gait_alloc(m, &go, err))) return err->code;
  if (!(s->h = ch_map_alloc(&p, &c->sim, err))) return err->code;
  return MBD_OK;
}

static void close_side(side *s)
{
  mbd_gait_free(s->g);
  ch_map_free(s->h);
}

static void die(const char *what, const mbd_err *err)
{
  fprintf(stderr, "bench_compass: %s: %s\n", what, err->msg);
  exit(2);
}

/* generic evaluations per step map (the same run as mbd_gait_map does) */
static long generic_nfev(const mbd_model *m, const cfg *c, const double *v)
{
  mbd_err err = {0};
  mbd_sim *s = mbd_sim_alloc(m, &c->sim, &err);
  mbd_data *d = mbd_data_alloc(m, &err);
  mbd_sim_result r;
  long n = -1;
  if (s && d && mbd_section_state(m, d, 3, m->section.indep, v, &err) == MBD_OK &&
      mbd_sim_run(s, d, 1, INFINITY, &r, &err) == MBD_OK)
    n = mbd_sim_nfev(s);
  mbd_sim_free(s);
  mbd_data_free(d);
  return n;
}

/* ---- 1. validation ------------------------------------------------------ */

static int validate(const mbd_model *m, const cfg *c, const double *vfix, double *worst_out)
{
  side s;
  mbd_err err = {0};
  double pts[16][3];
  int npts = 0, bad = 0;
  double worst = 0.0, worst_pl = 0.0;
  if (open_side(m, c, &s, &err) != MBD_OK) die("setup", &err);
  double v0[3] = {0.2015, -1.4052, -1.1205}, v1[3] = {0.15, -1.0, -1.0};
  memcpy(pts[npts++], v0, sizeof v0);
  memcpy(pts[npts++], v1, sizeof v1);
  if (vfix) memcpy(pts[npts++], vfix, 3 * sizeof(double));
  while (npts < 10) {
    pts[npts][0] = v0[0] + 0.01 * urand();
    pts[npts][1] = v0[1] + 0.05 * urand();
    pts[npts][2] = v0[2] + 0.05 * urand();
    npts++;
  }
  printf("validation (%s%s): hand S(v) vs mbd_gait_map\n", c->name,
         c->sim.method == MBD_INTEG_RK4 ? ", dt = 1e-3" : ", rtol = atol = 1e-12");
  for (int k = 0; k < npts; k++) {
    double sg[3], sh[3];
    mbd_step_info ig, ih;
    int rg = mbd_gait_map(s.g, pts[k], sg, &ig, &err);
    if (rg < 0 && rg != MBD_ENOCONV) die("generic map", &err);
    int rh = ch_step_map(s.h, pts[k], sh, &ih, &err);
    if (rh < 0) die("hand map", &err);
    if (ig.outcome != ih.outcome) {
      printf("  v = (%.6f, %.6f, %.6f): outcomes differ: generic %s, hand %s  DISAGREE\n",
             pts[k][0], pts[k][1], pts[k][2], mbd_outcome_name(ig.outcome),
             mbd_outcome_name(ih.outcome));
      bad++;
      continue;
    }
    if (ig.outcome != MBD_OUT_COMPLETED) {
      printf("  v = (%.6f, %.6f, %.6f): both %s\n", pts[k][0], pts[k][1], pts[k][2],
             mbd_outcome_name(ig.outcome));
      continue;
    }
    double dmax = 0.0;
    for (int i = 0; i < 3; i++) dmax = fmax(dmax, fabs(sg[i] - sh[i]));
    double dpl = fmax(fabs(ig.period - ih.period), fabs(ig.length - ih.length));
    printf("  v = (%.6f, %.6f, %.6f) -> S = (%.12f, %.12f, %.12f)  |dS| %.2e  "
           "|d period/length| %.2e%s\n",
           pts[k][0], pts[k][1], pts[k][2], sg[0], sg[1], sg[2], dmax, dpl,
           dmax > AGREE_FAIL || dpl > AGREE_FAIL ? "  DISAGREE" : "");
    if (dmax > AGREE_FAIL || dpl > AGREE_FAIL || !isfinite(dmax)) bad++;
    worst = fmax(worst, dmax);
    worst_pl = fmax(worst_pl, dpl);
  }
  printf("  max |S_generic - S_hand| = %.3e, max |period, length| diff = %.3e  (%s; goal %.0e, "
         "limit %.0e)\n", worst, worst_pl,
         bad ? "FAIL" : worst <= AGREE_GOAL ? "agree" : "agree within the limit", AGREE_GOAL,
         AGREE_FAIL);
  *worst_out = worst;
  close_side(&s);
  return bad;
}

/* the hand equations of motion against mbd_forward at random states */
static int check_eom(const mbd_model *m)
{
  mbd_err err = {0};
  mbd_data *d = mbd_data_alloc(m, &err);
  ch_params p;
  int i1 = mbd_model_find_q(m, "phi1"), i2 = mbd_model_find_q(m, "phi2");
  int f1 = mbd_model_find_contact(m, "foot1");
  double worst = 0.0;
  ch_params_table1(&p);
  if (!d || i1 < 0 || i2 < 0 || f1 < 0) die("eom check: model names", &err);
  for (int k = 0; k < 200; k++) {
    double y[4] = {0.4 * urand(), 0.6 * urand(), 2.0 * urand(), 3.0 * urand()}, acc[2], lam;
    memset(d->q, 0, 2 * (size_t)m->nq * sizeof(double));
    d->q[i1] = y[0];
    d->q[i2] = y[1];
    d->qd[i1] = y[2];
    d->qd[i2] = y[3];
    memset(d->active, 0, (size_t)m->nc);
    d->active[f1] = 1;
    if (mbd_project_active(m, d, &err) != MBD_OK || mbd_forward(m, d, &err) != MBD_OK)
      die("eom check", &err);
    ch_eom(&p, y, acc, &lam);
    double e = fmax(fabs(acc[0] - d->qdd[i1]), fabs(acc[1] - d->qdd[i2]));
    e = fmax(e, fabs(lam - d->lambda[m->contacts[f1].comp0]));
    worst = fmax(worst, e);
  }
  mbd_data_free(d);
  printf("equations of motion: hand vs mbd_forward at 200 random states: max |d qdd|, |d lambda| "
         "= %.2e%s\n", worst, worst > 1e-10 ? "  DISAGREE" : "");
  return worst > 1e-10 || !isfinite(worst);
}

/* ---- 2. time per step map ----------------------------------------------- */

typedef int (*map_fn)(side *s, const double *v, double *sv);
static int gmap(side *s, const double *v, double *sv)
{
  mbd_step_info info;
  mbd_err err = {0};
  int rc = mbd_gait_map(s->g, v, sv, &info, &err);
  if (rc != MBD_OK || info.outcome != MBD_OUT_COMPLETED) die("generic map", &err);
  return 0;
}
static int hmap(side *s, const double *v, double *sv)
{
  mbd_step_info info;
  mbd_err err = {0};
  int rc = ch_step_map(s->h, v, sv, &info, &err);
  if (rc != MBD_OK || info.outcome != MBD_OUT_COMPLETED) die("hand map", &err);
  return 0;
}

/* generic and hand batches interleaved, so that both see the same machine
 * load; best of REPEATS per side */
static void time_maps(side *s, const double *v, double *tg, double *th, double *cg, double *chh)
{
  double sv[3], t0 = now();
  gmap(s, v, sv);
  double one_g = now() - t0;
  t0 = now();
  hmap(s, v, sv);
  double one_h = now() - t0;
  int ng = one_g > 0 ? (int)(BATCH_S / one_g) : 1000, nh = one_h > 0 ? (int)(BATCH_S / one_h) : 1000;
  if (ng < 1) ng = 1;
  if (nh < 1) nh = 1;
  *tg = *th = *cg = *chh = INFINITY;
  for (int r = 0; r < REPEATS; r++) {
    double c0 = now_cpu();
    t0 = now();
    for (int i = 0; i < ng; i++) gmap(s, v, sv);
    *tg = fmin(*tg, (now() - t0) / ng);
    *cg = fmin(*cg, (now_cpu() - c0) / ng);
    c0 = now_cpu();
    t0 = now();
    for (int i = 0; i < nh; i++) hmap(s, v, sv);
    *th = fmin(*th, (now() - t0) / nh);
    *chh = fmin(*chh, (now_cpu() - c0) / nh);
  }
}

/* ---- 3. fixed point ----------------------------------------------------- */

static double fp_cpu[2][2];   /* [cfg][generic, hand] thread CPU time */
static void time_fp(side *s, double *vg, mbd_fp_result *rg, double *tg, double *vh,
                    mbd_fp_result *rh, double *th, double *cpu)
{
  mbd_err err = {0};
  *tg = *th = cpu[0] = cpu[1] = INFINITY;
  for (int r = 0; r < FP_REPEATS; r++) {
    double v[3] = {0.15, -1.0, -1.0};
    double c0 = now_cpu(), t0 = now();
    if (mbd_gait_fixedpoint(s->g, v, rg, NULL, NULL, &err) != MBD_OK || !rg->converged)
      die("generic fixed point", &err);
    *tg = fmin(*tg, now() - t0);
    cpu[0] = fmin(cpu[0], now_cpu() - c0);
    memcpy(vg, v, sizeof v);
    double w[3] = {0.15, -1.0, -1.0};
    c0 = now_cpu();
    t0 = now();
    if (ch_fixedpoint(s->h, w, 1e-12, 30, rh, &err) != MBD_OK || !rh->converged)
      die("hand fixed point", &err);
    *th = fmin(*th, now() - t0);
    cpu[1] = fmin(cpu[1], now_cpu() - c0);
    memcpy(vh, w, sizeof w);
  }
}

/* ---- 4. pieces ---------------------------------------------------------- */

static volatile double sink;

static void pieces(const mbd_model *m, const double *v)
{
  mbd_err err = {0};
  mbd_data *d = mbd_data_alloc(m, &err);
  ch_params p;
  ch_params_table1(&p);
  if (!d || mbd_section_state(m, d, 3, m->section.indep, v, &err) != MBD_OK) die("pieces", &err);
  if (m->nin > 64) return;
  const int N = 20000;
  double t[6];
  double base[64];
  memcpy(base, d->in, (size_t)m->nin * sizeof(double));
  for (int r = 0; r < 6; r++) t[r] = INFINITY;
  for (int rep = 0; rep < 5; rep++) {
    double t0 = now();
    for (int i = 0; i < N; i++) {
      d->q[2] = base[2] + 1e-9 * (i & 7);
      if (mbd_forward(m, d, &err) != MBD_OK) die("forward", &err);
    }
    t[0] = fmin(t[0], (now() - t0) / N);
    t0 = now();
    for (int i = 0; i < N; i++) {
      d->q[2] = base[2] + 1e-9 * (i & 7);
      mbd_tape_eval(m->tape_dyn, d->in, d->dyn, d->work);
    }
    t[1] = fmin(t[1], (now() - t0) / N);
    t0 = now();
    for (int i = 0; i < N; i++) {
      d->q[2] = base[2] + 1e-9 * (i & 7);
      mbd_positions(m, d);
    }
    t[2] = fmin(t[2], (now() - t0) / N);
    t0 = now();
    for (int i = 0; i < N; i++) {
      d->q[2] = base[2] + 1e-9 * (i & 7);
      mbd_aux(m, d);
    }
    t[3] = fmin(t[3], (now() - t0) / N);
    t0 = now();
    for (int i = 0; i < N; i++) {
      /* a small off-manifold perturbation of the hip, as after an RK4 step */
      memcpy(d->in, base, (size_t)m->nin * sizeof(double));
      d->q[1] += 1e-13 * (1 + (i & 3));
      d->qd[0] += 1e-13;
      if (mbd_project_active(m, d, &err) != MBD_OK) die("project", &err);
    }
    t[4] = fmin(t[4], (now() - t0) / N);
    double y[4] = {v[0], -v[0], v[1], v[2]}, acc[2], lam, s = 0.0;
    t0 = now();
    for (int i = 0; i < N; i++) {
      y[0] = v[0] + 1e-9 * (i & 7);
      ch_eom(&p, y, acc, &lam);
      s += acc[0];
    }
    t[5] = fmin(t[5], (now() - t0) / N);
    sink = s;
  }
  printf("cost per call (best of 5 x %d):\n", N);
  printf("  mbd_forward (tape + factor + Schur)  %8.1f ns   of which tape_dyn %8.1f ns "
         "(%zu instructions)\n", 1e9 * t[0], 1e9 * t[1], m->tape_dyn_instr);
  printf("  mbd_positions (tape_pos)             %8.1f ns\n", 1e9 * t[2]);
  printf("  mbd_aux (tape_aux)                   %8.1f ns\n", 1e9 * t[3]);
  printf("  mbd_project_active (small residual)  %8.1f ns\n", 1e9 * t[4]);
  printf("  hand equations of motion (+ lambda)  %8.1f ns   forward/hand: %.1f\n", 1e9 * t[5],
         t[0] / t[5]);
  mbd_data_free(d);
}

/* ---- 5. the whole process ----------------------------------------------- */

static double run_once(const char *bin, char *const argv[], const char *ldpath, int *status)
{
  double t0 = now();
  pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    int fd = open("/dev/null", O_WRONLY);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
    }
    if (ldpath) {
      const char *old = getenv("LD_LIBRARY_PATH");
      char buf[4096];
      snprintf(buf, sizeof buf, "%s%s%s", ldpath, old && *old ? ":" : "", old ? old : "");
      setenv("LD_LIBRARY_PATH", buf, 1);
    }
    execv(bin, argv);
    _exit(127);
  }
  int st = 0;
  if (waitpid(pid, &st, 0) < 0) return -1;
  *status = st;
  return now() - t0;
}

static void time_process(const char *srcdir, const char *builddir)
{
  char model[4096], bin[4096], wrapper[4096], ld[4096];
  snprintf(model, sizeof model, "%s/models/compass.xml", srcdir);
  snprintf(bin, sizeof bin, "%s/mbd-run/.libs/mbd-run", builddir);
  snprintf(wrapper, sizeof wrapper, "%s/mbd-run/mbd-run", builddir);
  snprintf(ld, sizeof ld, "%s/libmbd/.libs", builddir);
  struct { const char *label, *path, *ld; } runs[2] = {
    {"binary (.libs/mbd-run)", bin, ld}, {"libtool wrapper (mbd-run/mbd-run)", wrapper, NULL}};
  int nruns = 2;
  if (access(bin, X_OK) != 0) {   /* static build: the program itself */
    runs[0].label = "binary (mbd-run/mbd-run)";
    runs[0].path = wrapper;
    runs[0].ld = NULL;
    nruns = 1;
  }
  if (access(runs[0].path, X_OK) != 0) {
    printf("process: %s not found (set MBD_BUILDDIR); skipped\n", runs[0].path);
    return;
  }
  printf("process `mbd-run fixedpoint models/compass.xml`, 20 runs:\n");
  for (int k = 0; k < nruns; k++) {
    char *argv[] = {(char *)"mbd-run", (char *)"fixedpoint", model, NULL};
    double t[20];
    int st = 0, ok = 1;
    for (int i = 0; i < 20; i++) {
      t[i] = run_once(runs[k].path, argv, runs[k].ld, &st);
      if (t[i] < 0 || !WIFEXITED(st) || WEXITSTATUS(st) != 0) ok = 0;
    }
    qsort(t, 20, sizeof t[0], cmp_double);
    printf("  %-34s best %6.1f ms  median %6.1f ms%s%s\n", runs[k].label, 1e3 * t[0],
           1e3 * 0.5 * (t[9] + t[10]), ok ? "" : "  (NON-ZERO EXIT)",
           k == 0 ? (t[0] < 0.05 ? "  (target < 50 ms: met)" : "  (target < 50 ms: NOT met)")
                  : "");
  }
  /* where the process time goes, in-process */
  mbd_err err = {0};
  double t0 = now();
  mbd_model *m = mbd_model_load(model, 0, NULL, &err);
  double tload = now() - t0;
  if (!m) die("load", &err);
  mbd_gait_opts go;
  mbd_gait_opts_default(&go);
  go.jac = MBD_JAC_FORWARD;
  mbd_gait *g = mbd_gait_alloc(m, &go, &err);
  double v[3];
  mbd_fp_result res;
  if (!g || mbd_gait_initial_v(g, v, &err) != MBD_OK) die("fixed point", &err);
  t0 = now();
  if (mbd_gait_fixedpoint(g, v, &res, NULL, NULL, &err) != MBD_OK) die("fixed point", &err);
  double tfp = now() - t0;
  printf("  in-process: load + compile %.1f ms, fixed point from Table 2 %.1f ms "
         "(%d iterations)\n", 1e3 * tload, 1e3 * tfp, res.iterations);
  mbd_gait_free(g);
  mbd_model_free(m);
}

/* ---- main --------------------------------------------------------------- */

static void check_params(const mbd_model *m)
{
  ch_params p;
  ch_params_table1(&p);
  const char *names[] = {"g", "gamma", "l", "r", "c", "w", "m", "I"};
  const double vals[] = {p.g, p.gamma, p.l, p.r, p.c, p.w, p.m, p.I};
  for (int i = 0; i < 8; i++) {
    int k = mbd_model_find_p(m, names[i]);
    if (k >= 0 && m->p_default[k] != vals[i]) {
      fprintf(stderr, "bench_compass: parameter %s = %g in the model, %g in Table 1\n", names[i],
              m->p_default[k], vals[i]);
      exit(2);
    }
  }
}

int main(int argc, char **argv)
{
  const char *srcdir = getenv("MBD_SRCDIR"), *builddir = getenv("MBD_BUILDDIR");
  const char *profile = NULL;
  int quick = 0, nmaps = 200;
  mbd_integ_kind pmethod = MBD_INTEG_RK4;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--profile") && i + 1 < argc) profile = argv[++i];
    else if (!strcmp(argv[i], "--maps") && i + 1 < argc) nmaps = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--method") && i + 1 < argc) {
      i++;
      pmethod = !strcmp(argv[i], "rk4") ? MBD_INTEG_RK4 : MBD_INTEG_DOPRI5;
    } else if (!strcmp(argv[i], "--quick")) quick = 1;
    else {
      fprintf(stderr, "usage: %s [--profile generic|hand] [--method rk4|dopri] [--maps N] "
              "[--quick]\n", argv[0]);
      return 2;
    }
  }
  if (!srcdir || !*srcdir) srcdir = MBD_SRCDIR;
  if (!builddir || !*builddir) builddir = MBD_BUILDDIR;
  char model[4096];
  snprintf(model, sizeof model, "%s/models/compass.xml", srcdir);
  mbd_err err = {0};
  mbd_model *m = mbd_model_load(model, 0, NULL, &err);
  if (!m) die(model, &err);
  check_params(m);

  if (profile) {
    cfg c;
    side s;
    make_cfg(&c, pmethod);
    if (open_side(m, &c, &s, &err) != MBD_OK) die("setup", &err);
    double v[3] = {0.2015, -1.4052, -1.1205}, sv[3];
    map_fn f = !strcmp(profile, "hand") ? hmap : gmap;
    double t0 = now();
    for (int i = 0; i < nmaps; i++) f(&s, v, sv);
    printf("%d %s maps (%s): %.3f ms each\n", nmaps, profile, c.name, 1e3 * (now() - t0) / nmaps);
    close_side(&s);
    mbd_model_free(m);
    return 0;
  }

  const char *seed_env = getenv("MBD_BENCH_SEED");
  rng_state = seed_env ? strtoull(seed_env, NULL, 0) : (unsigned long long)time(NULL) * 2654435761ULL + 1;
  if (!rng_state) rng_state = 1;
  printf("bench_compass: %s (random perturbations: MBD_BENCH_SEED=%llu)\n", model, rng_state);

  cfg cr, cd;
  make_cfg(&cr, MBD_INTEG_RK4);
  make_cfg(&cd, MBD_INTEG_DOPRI5);
  cfg *cfgs[2] = {&cr, &cd};
  int bad = 0;
  double worst[2];
  double vfix[2][3];

  /* the fixed points first (validated at them too) */
  side sides[2];
  mbd_fp_result rg[2], rh[2];
  double tfg[2], tfh[2], vg[2][3], vh[2][3];
  for (int k = 0; k < 2; k++) {
    if (open_side(m, cfgs[k], &sides[k], &err) != MBD_OK) die("setup", &err);
    time_fp(&sides[k], vg[k], &rg[k], &tfg[k], vh[k], &rh[k], &tfh[k], fp_cpu[k]);
    memcpy(vfix[k], vg[k], sizeof vfix[k]);
  }
  bad += check_eom(m);
  for (int k = 0; k < 2; k++) bad += validate(m, cfgs[k], vfix[k], &worst[k]);
  for (int k = 0; k < 2; k++) {
    double dv = 0.0, de = 0.0;
    for (int i = 0; i < 3; i++) dv = fmax(dv, fabs(vg[k][i] - vh[k][i]));
    de = fabs(rg[k].max_abs - rh[k].max_abs);
    int ok = dv <= AGREE_FAIL && de <= 1e-5;
    printf("fixed point (%s): generic (%.12f, %.12f, %.12f) in %d iterations, hand in %d; "
           "|dv*| %.2e, |d max|eig|| %.2e%s\n", cfgs[k]->name, vg[k][0], vg[k][1], vg[k][2],
           rg[k].iterations, rh[k].iterations, dv, de, ok ? "" : "  DISAGREE");
    if (!ok) bad++;
  }
  if (quick) {
    for (int k = 0; k < 2; k++) close_side(&sides[k]);
    mbd_model_free(m);
    printf("%s\n", bad ? "FAIL: the hand and generic maps disagree" : "ok: the maps agree");
    return bad ? 1 : 0;
  }

  printf("\ntiming (best of %d repeats):\n", REPEATS);
  double v0[3] = {0.2015, -1.4052, -1.1205};
  double tmg[2], tmh[2], cmg[2], cmh[2];
  for (int k = 0; k < 2; k++) {
    time_maps(&sides[k], v0, &tmg[k], &tmh[k], &cmg[k], &cmh[k]);
    long ng = generic_nfev(m, cfgs[k], v0);
    long h0 = ch_map_nfev(sides[k].h);
    double sv[3];
    hmap(&sides[k], v0, sv);
    long nh = ch_map_nfev(sides[k].h) - h0;
    printf("  step map (%-5s): generic %8.1f us  hand %8.1f us   (f evaluations %ld / %ld)\n",
           cfgs[k]->name, 1e6 * tmg[k], 1e6 * tmh[k], ng, nh);
  }
  for (int k = 0; k < 2; k++)
    printf("  fixed point (%-5s): generic %7.2f ms  hand %7.2f ms\n", cfgs[k]->name,
           1e3 * tfg[k], 1e3 * tfh[k]);
  printf("\n");
  for (int k = 0; k < 2; k++)
    printf("generic/hand per step map (%s): %.2f%s\n", cfgs[k]->name, tmg[k] / tmh[k],
           tmg[k] / tmh[k] <= 3.0 ? "  (target <= 3: met)" : "  (target <= 3: NOT met)");
  for (int k = 0; k < 2; k++)
    printf("  same by thread CPU time (%s): %.2f  (generic %.1f us, hand %.1f us)\n",
           cfgs[k]->name, cmg[k] / cmh[k], 1e6 * cmg[k], 1e6 * cmh[k]);
  for (int k = 0; k < 2; k++)
    printf("generic/hand fixed point (%s): %.2f  (by thread CPU time %.2f)\n", cfgs[k]->name,
           tfg[k] / tfh[k], fp_cpu[k][0] / fp_cpu[k][1]);
  printf("\n");
  pieces(m, v0);
  printf("\n");
  for (int k = 0; k < 2; k++) close_side(&sides[k]);
  time_process(srcdir, builddir);
  mbd_model_free(m);
  printf("\n%s (max |dS| rk4 %.2e, dopri %.2e)\n",
         bad ? "FAIL: the hand and generic maps disagree" : "ok: the maps agree", worst[0],
         worst[1]);
  return bad ? 1 : 0;
}
