/* tests/bench/bench_alone.c — the generic engine on models/compass.xml
 * against the stand-alone hand-written compass walker
 * (tests/bench/compass_alone.c, which shares no code with libmbd), in one
 * run (issue 16 items 3 and 8); ratios engine / baseline:
 *   1. time per step map from the paper's state (Table 2), RK4 dt = 1e-3,
 *      dopri at 1e-8 and at 1e-12 (best of repeats, interleaved, process
 *      CPU time, as the machine may be shared), with the
 *      f evaluations per map and the time per evaluation;
 *   2. the 100 × 100 basin grid of bench_basin (φ1 × φ̇1, ≤ 30 maps a cell,
 *      dopri at 1e-8, tolerance 1e-6), one thread each (CPU time); the class counts of
 *      both (they should be equal or nearly so); the engine on 2 threads too;
 *   3. the whole process `mbd-run/mbd-run fixedpoint models/compass.xml` as
 *      the README runs it against `compass-alone fixedpoint` (fork/exec,
 *      best and median of 20);
 *   4. 1 and 2 again with the engine's tapes compiled (mbd_model_codegen,
 *      --codegen on);
 *   5. 1 and 2 again with the reduced equations per holonomic contact mode
 *      (the model loaded with MBD_REDUCE=1, libmbd/compile/reduce.c), compiled.
 * Sections 1-4 use the full equations ($MBD_REDUCE=0 at load) whatever
 * $MBD_REDUCE says.
 * Goals of issue 16 are printed beside the ratios, never enforced; exit 1
 * only when the two walkers disagree (step map beyond 1e-7 or fixed point).
 *
 *   bench_alone [N]     N × N basin cells (default 100; 0 skips the basin)
 * $MBD_SRCDIR: the source tree; $MBD_BUILDDIR: the build tree (mbd-run,
 * tests/bench/compass-alone). */
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "libmbd/mbd.h"
#include "libmbd/gait/basin.h"
#include "libmbd/tape/codegen.h"
#include "tests/bench/compass_alone.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif
#ifndef MBD_BUILDDIR
#define MBD_BUILDDIR "."
#endif

#define REPEATS 9
#define BATCH_S 0.03

static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* CPU time of the process: the single-thread comparisons use it, as the
 * machine may be shared (wall clock for the 2-thread basin and processes) */
static double cpu(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void die(const char *what, const char *msg)
{
  fprintf(stderr, "bench_alone: %s: %s\n", what, msg);
  exit(2);
}

static int cmp_double(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

static const char *goal(double ratio, double target)
{
  return ratio <= target ? "met" : "NOT met";
}

/* ---- 1. step maps ------------------------------------------------------- */

static int step_maps(const mbd_model *m, int method, double tol, const char *name)
{
  mbd_err err = {0};
  mbd_gait_opts go;
  ca_walker w;
  mbd_gait_opts_default(&go);
  go.sim.method = method == CA_RK4 ? MBD_INTEG_RK4 : MBD_INTEG_DOPRI5;
  go.sim.dt = 1e-3;
  if (method == CA_DOPRI) go.sim.rtol = go.sim.atol = tol;
  ca_init(&w, method, 1e-3, tol);
  mbd_gait *g = mbd_gait_alloc(m, &go, &err);
  mbd_sim *s = mbd_sim_alloc(m, &go.sim, &err);
  mbd_data *d = mbd_data_alloc(m, &err);
  if (!g || !s || !d) die("setup", err.msg);
  const double v[3] = {0.2015, -1.4052, -1.1205};
  double sg[3], sh[3], per, len;
  mbd_step_info info;
  /* agreement, and the evaluations per map */
  if (mbd_gait_map(g, v, sg, &info, &err) != MBD_OK || info.outcome != MBD_OUT_COMPLETED)
    die("engine map", err.msg);
  long f0 = w.nfev;
  if (ca_step_map(&w, v, sh, &per, &len) != CA_COMPLETED) die("baseline map", "no heel strike");
  long nh = w.nfev - f0, ng = -1;
  mbd_sim_result r;
  if (mbd_section_state(m, d, 3, m->section.indep, v, &err) == MBD_OK &&
      mbd_sim_run(s, d, 1, INFINITY, &r, &err) == MBD_OK)
    ng = mbd_sim_nfev(s);
  double dmax = 0.0;
  for (int i = 0; i < 3; i++) dmax = fmax(dmax, fabs(sg[i] - sh[i]));
  /* batches sized to BATCH_S, interleaved, best of REPEATS */
  double t0 = now();
  mbd_gait_map(g, v, sg, &info, &err);
  double one_g = now() - t0;
  t0 = now();
  ca_step_map(&w, v, sh, &per, &len);
  double one_h = now() - t0;
  int bg = one_g > 0 ? (int)(BATCH_S / one_g) + 1 : 100, bh = one_h > 0 ? (int)(BATCH_S / one_h) + 1 : 100;
  double tg = INFINITY, th = INFINITY;
  for (int k = 0; k < REPEATS; k++) {
    t0 = cpu();
    for (int i = 0; i < bg; i++) mbd_gait_map(g, v, sg, &info, &err);
    tg = fmin(tg, (cpu() - t0) / bg);
    t0 = cpu();
    for (int i = 0; i < bh; i++) ca_step_map(&w, v, sh, &per, &len);
    th = fmin(th, (cpu() - t0) / bh);
  }
  if (!strcmp(name, "rk4 1e-3"))
    printf("  (per step map: best of %d batches, CPU time; f = right-hand sides counted by "
           "mbd_sim_nfev / the baseline)\n", REPEATS);
  printf("  step map %-12s engine %8.1f us (%4ld f, %5.0f ns/f)  baseline %7.1f us (%4ld f, "
         "%4.0f ns/f)  ratio %5.2f  (goal <= 1.5: %s)  |dS| %.1e\n",
         name, 1e6 * tg, ng, ng > 0 ? 1e9 * tg / ng : 0.0, 1e6 * th, nh,
         nh > 0 ? 1e9 * th / nh : 0.0, tg / th, goal(tg / th, 1.5), dmax);
  mbd_gait_free(g);
  mbd_sim_free(s);
  mbd_data_free(d);
  return dmax > 1e-7;
}

/* ---- 2. basin ----------------------------------------------------------- */

static int basin(const mbd_model *m, int n)
{
  mbd_err err = {0};
  mbd_gait_opts o, co;
  ca_walker w;
  mbd_gait_opts_default(&o);
  co = o;
  co.sim.method = MBD_INTEG_DOPRI5;
  co.sim.rtol = co.sim.atol = 1e-8;
  mbd_gait *g = mbd_gait_alloc(m, &o, &err);
  double ve[3] = {0.15, -1.0, -1.0}, vh[3] = {0.15, -1.0, -1.0}, J[9], re[3], im[3];
  mbd_fp_result fp;
  int it;
  if (!g || mbd_gait_fixedpoint(g, ve, &fp, NULL, NULL, &err) != MBD_OK || !fp.converged)
    die("engine fixed point", err.msg);
  ca_init(&w, CA_RK4, 1e-3, 0.0);
  if (ca_fixedpoint(&w, vh, 1e-12, 30, J, re, im, &it)) die("baseline fixed point", "no convergence");
  mbd_basin_spec s;
  mbd_basin_spec_default(&s);
  s.x0 = 0.1;
  s.x1 = 0.3;
  s.y0 = -2.0;
  s.y1 = -0.8;
  s.nx = s.ny = n;
  s.steps = 30;
  s.tol = 1e-6;
  size_t nc = (size_t)n * n;
  mbd_basin_cell *c1 = calloc(nc, sizeof *c1), *c2 = calloc(nc, sizeof *c2);
  int *ch = calloc(nc, sizeof *ch);
  if (!c1 || !c2 || !ch) die("basin", "out of memory");
  double t0 = cpu();
  s.threads = 1;
  if (mbd_basin(m, &co, mbd_gait_data(g)->p, ve, &s, c1, NULL, NULL, NULL, NULL, &err) != MBD_OK)
    die("engine basin", err.msg);
  double te1 = cpu() - t0;
  t0 = now();
  s.threads = 2;
  if (mbd_basin(m, &co, mbd_gait_data(g)->p, ve, &s, c2, NULL, NULL, NULL, NULL, &err) != MBD_OK)
    die("engine basin", err.msg);
  double te2 = now() - t0;
  ca_init(&w, CA_DOPRI, 0.0, 1e-8);
  long maps_h = 0, maps_e = 0, cnt_e[6] = {0}, cnt_h[6] = {0}, differ = 0;
  t0 = cpu();
  for (int j = 0; j < n; j++)
    for (int i = 0; i < n; i++) {
      double v0[3] = {mbd_basin_x(&s, i), mbd_basin_y(&s, j), vh[2]};
      int ns;
      ch[(size_t)j * n + i] = ca_basin_cell(&w, v0, vh, 30, 1e-6, &ns);
      maps_h += ns;
    }
  double th = cpu() - t0;
  /* cells are stored row by row (y outer), as mbd_basin writes them */
  for (size_t k = 0; k < nc; k++) {
    maps_e += c1[k].steps;
    if (c1[k].cls >= 0 && c1[k].cls < 6) cnt_e[c1[k].cls]++;
    if (ch[k] >= 0 && ch[k] < 6) cnt_h[ch[k]]++;
    if ((int)c1[k].cls != ch[k]) differ++;
  }
  printf("  basin %dx%d (dopri 1e-8, <= 30 maps, 1 thread, CPU time):\n", n, n);
  printf("    engine   %7.3f s  %6ld maps  converged %ld fell %ld other-cycle %ld undecided %ld "
         "error %ld\n", te1, maps_e, cnt_e[1], cnt_e[2], cnt_e[3], cnt_e[4], cnt_e[5]);
  printf("    baseline %7.3f s  %6ld maps  converged %ld fell %ld other-cycle %ld undecided %ld "
         "error %ld\n", th, maps_h, cnt_h[1], cnt_h[2], cnt_h[3], cnt_h[4], cnt_h[5]);
  printf("    ratio %.2f (engine/baseline, 1 thread; goal <= 1.5: %s); cells that differ: %ld; "
         "engine on 2 threads %.3f s (goal <= 0.5 s: %s)\n", te1 / th, goal(te1 / th, 1.5),
         differ, te2, te2 <= 0.5 ? "met" : "NOT met");
  free(c1);
  free(c2);
  free(ch);
  mbd_gait_free(g);
  return 0;
}

/* ---- 3. the whole process ----------------------------------------------- */

static double run_once(const char *bin, char *const argv[], int *status)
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
    execv(bin, argv);
    _exit(127);
  }
  int st = 0;
  if (waitpid(pid, &st, 0) < 0) return -1;
  *status = st;
  return now() - t0;
}

static int time_cmd(const char *bin, char *const argv[], double *best, double *median)
{
  double t[20];
  int ok = 1, st = 0;
  for (int i = 0; i < 20; i++) {
    t[i] = run_once(bin, argv, &st);
    if (t[i] < 0 || !WIFEXITED(st) || WEXITSTATUS(st) != 0) ok = 0;
  }
  qsort(t, 20, sizeof t[0], cmp_double);
  *best = t[0];
  *median = 0.5 * (t[9] + t[10]);
  return ok;
}

static void process(const char *srcdir, const char *builddir)
{
  char model[4096], prog[4096], alone[4096];
  snprintf(model, sizeof model, "%s/models/compass.xml", srcdir);
  snprintf(prog, sizeof prog, "%s/mbd-run/mbd-run", builddir);
  snprintf(alone, sizeof alone, "%s/tests/bench/compass-alone", builddir);
  if (access(prog, X_OK) != 0 || access(alone, X_OK) != 0) {
    printf("  process: %s or %s not built; skipped\n", prog, alone);
    return;
  }
  char *av_e[] = {(char *)"mbd-run", (char *)"fixedpoint", model, NULL};
  char *av_h[] = {(char *)"compass-alone", (char *)"fixedpoint", NULL};
  double be, me, bh, mh;
  int oke = time_cmd(prog, av_e, &be, &me), okh = time_cmd(alone, av_h, &bh, &mh);
  printf("  process fixedpoint (20 runs): mbd-run/mbd-run best %.1f ms median %.1f ms%s; "
         "compass-alone best %.1f ms median %.1f ms%s\n", 1e3 * be, 1e3 * me,
         oke ? "" : " (NON-ZERO EXIT)", 1e3 * bh, 1e3 * mh, okh ? "" : " (NON-ZERO EXIT)");
  printf("    ratio (best) %.2f (goal <= 1.5: %s)\n", be / bh, goal(be / bh, 1.5));
}

int main(int argc, char **argv)
{
  const char *srcdir = getenv("MBD_SRCDIR"), *builddir = getenv("MBD_BUILDDIR");
  int n = argc > 1 ? atoi(argv[1]) : 100;
  if (!srcdir || !*srcdir) srcdir = MBD_SRCDIR;
  if (!builddir || !*builddir) builddir = MBD_BUILDDIR;
  char model[4096];
  snprintf(model, sizeof model, "%s/models/compass.xml", srcdir);
  mbd_err err = {0};
  setenv("MBD_REDUCE", "0", 1);   /* sections 1-4 (and their process) the full equations */
  mbd_model *m = mbd_model_load(model, 0, NULL, &err);
  if (!m) die(model, err.msg);
  printf("bench_alone: engine (%s) / stand-alone hand-written walker "
         "(tests/bench/compass_alone.c)\n", model);
  int bad = 0;
  bad += step_maps(m, CA_RK4, 0.0, "rk4 1e-3");
  bad += step_maps(m, CA_DOPRI, 1e-8, "dopri 1e-8");
  bad += step_maps(m, CA_DOPRI, 1e-12, "dopri 1e-12");
  if (n > 0) basin(m, n);
  process(srcdir, builddir);
  /* the same engine with its tapes compiled (--codegen on) */
  {
    mbd_codegen_stats st;
    int used = 0;
    if (mbd_model_codegen(m, MBD_CODEGEN_ON, -1.0, &used, &st, &err) == MBD_OK && used) {
      printf("engine with generated code (--codegen on; compiled in %.0f ms by %s):\n",
             1e3 * (st.t_emit + st.t_compile + st.t_load), st.compiler);
      bad += step_maps(m, CA_RK4, 0.0, "rk4 1e-3");
      bad += step_maps(m, CA_DOPRI, 1e-8, "dopri 1e-8");
      bad += step_maps(m, CA_DOPRI, 1e-12, "dopri 1e-12");
      if (n > 0) basin(m, n);
    } else {
      printf("engine with generated code: not available: %s\n", err.msg);
    }
  }
  mbd_model_free(m);
  /* the reduced equations per holonomic mode (issue 16, item 2), compiled */
  setenv("MBD_REDUCE", "1", 1);
  m = mbd_model_load(model, 0, NULL, &err);
  if (!m) die(model, err.msg);
  {
    mbd_codegen_stats st;
    int used = 0;
    if (mbd_model_codegen(m, MBD_CODEGEN_ON, -1.0, &used, &st, &err) == MBD_OK && used) {
      printf("engine with reduced equations (MBD_REDUCE=1, --codegen on; compiled in %.0f ms):\n",
             1e3 * (st.t_emit + st.t_compile + st.t_load));
      bad += step_maps(m, CA_RK4, 0.0, "rk4 1e-3");
      bad += step_maps(m, CA_DOPRI, 1e-8, "dopri 1e-8");
      bad += step_maps(m, CA_DOPRI, 1e-12, "dopri 1e-12");
      if (n > 0) basin(m, n);
    } else {
      printf("engine with reduced equations: generated code not available: %s\n", err.msg);
    }
  }
  mbd_model_free(m);
  if (bad) printf("FAIL: the engine and the baseline disagree\n");
  return bad ? 1 : 0;
}
