/* tests/bench/bench_gsn.c — cost of the robustness measures (issue 18
 * item 8): one Gait Sensitivity Norm (mbd_gait_gsn: the step map with its
 * tangents for v and the two floor heights, the eigenvalues, the sum over
 * the steps) against one exact Jacobian (mbd_gait_exact_jacobian), their
 * ratio measured in the same run; the survivable-step bisection down and
 * up (walks, steps walked, time per walk); and a parameter study of the
 * paper's walker (mbd_gait_robust_sweep) on 1 and on 2 threads, its rows
 * compared.  The paper's walker, the hip-spring walker and the rimless
 * wheel, each at its fixed point, RK4 at the models' dt.
 *
 * CPU times are the best of 5 repeats of at least 50 ms each (thread CPU
 * time); the bisection is timed once (thread CPU time), the parameter
 * study once by the wall clock and the process's CPU time (with the load
 * average: on a shared machine the speed-up says what the other load left). */
#define _DEFAULT_SOURCE   /* getloadavg */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "libmbd/gait/exact.h"
#include "libmbd/gait/robust.h"
#include "libmbd/mbd.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

static double clock_s(clockid_t id)
{
  struct timespec ts;
  clock_gettime(id, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void die(const char *what, const mbd_err *err)
{
  fprintf(stderr, "bench_gsn: %s: %s\n", what, err->msg);
  exit(1);
}

typedef struct job {
  mbd_gait *g;
  mbd_gait_exact *x;
  const double *v;
  int kind;   /* 0 map, 1 exact Jacobian, 2 GSN, 3 the GSN's step (with the floor tangents), 4 its workspace,
               * 5 its sum over the steps (the response e_k) */
  const mbd_indicator *ind;
  int n_ind;
  mbd_gsn_result *res;
} job;

static void run(job *j)
{
  mbd_err err;
  double sv[MBD_GAIT_MAX_NV], J[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV];
  mbd_step_info info;
  int rc = MBD_OK;
  switch (j->kind) {
  case 0: rc = mbd_gait_map(j->g, j->v, sv, &info, &err); break;
  case 1: rc = mbd_gait_exact_jacobian(j->x, j->v, sv, J, NULL, &err); break;
  case 2: rc = mbd_gait_gsn(j->g, j->v, j->n_ind, j->ind, 0, j->res, &err); break;
  case 3: {
    mbd_gait_sens sn;
    rc = mbd_gait_exact_floor(j->x, j->v, 0.0, 0.0, sv, J, &sn, &info, &err);
    break;
  }
  case 4: {
    mbd_gait_exact *x = mbd_gait_exact_alloc(mbd_gait_model(j->g), mbd_gait_options(j->g), &err);
    if (!x) rc = err.code;
    mbd_gait_exact_free(x);
    break;
  }
  default: {
    static double e[100000 * 3];
    int n = j->res->steps < 100000 ? j->res->steps : 100000;
    mbd_gsn_response(j->res, mbd_gait_nv(j->g), j->n_ind, n, e);
    if (!isfinite(e[(size_t)(n - 1) * j->n_ind])) rc = MBD_ENONFINITE;
  }
  }
  if (rc != MBD_OK) die("run", &err);
}

/* best CPU time of one call: 5 repeats, each at least 50 ms of calls */
static double best_time(job *j)
{
  double best = INFINITY;
  for (int r = 0; r < 5; r++) {
    int n = 0;
    double t0 = clock_s(CLOCK_THREAD_CPUTIME_ID), t;
    do {
      run(j);
      n++;
      t = clock_s(CLOCK_THREAD_CPUTIME_ID) - t0;
    } while (t < 0.05);
    if (t / n < best) best = t / n;
  }
  return best;
}

/* the start of the fixed-point search: the model's guess, else its initial state */
static void start(mbd_gait *g, const mbd_model *m, double *v)
{
  mbd_err err;
  if (m->section.has_guess) memcpy(v, m->section.guess, (size_t)mbd_gait_nv(g) * sizeof(double));
  else if (mbd_gait_initial_v(g, v, &err) != MBD_OK) die("start", &err);
}

static mbd_model *load(const char *name)
{
  char path[4096];
  mbd_err err;
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/models/%s", src ? src : MBD_SRCDIR, name);
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  if (!m) die(path, &err);
  return m;
}

static void bench(const char *file, const char *label)
{
  mbd_err err;
  mbd_model *m = load(file);
  mbd_gait_opts o;
  mbd_gait_opts_default(&o);
  mbd_gait *g = mbd_gait_alloc(m, &o, &err);
  if (!g) die("gait", &err);
  mbd_gait_exact *x = mbd_gait_exact_alloc(m, &o, &err);
  if (!x) die("exact", &err);
  int nv = mbd_gait_nv(g);
  double v[MBD_GAIT_MAX_NV];
  start(g, m, v);
  mbd_fp_result fp;
  if (mbd_gait_fixedpoint(g, v, &fp, NULL, NULL, &err) != MBD_OK) die("fixed point", &err);
  mbd_indicator ind[3] = {{MBD_IND_PERIOD, -1}, {MBD_IND_LENGTH, -1}, {MBD_IND_SPEED, -1}};
  mbd_gsn_result res;
  job jm = {g, x, v, 0, ind, 3, &res}, je = jm, jg = jm, jf = jm, ja = jm, js = jm;
  je.kind = 1;
  jg.kind = 2;
  jf.kind = 3;
  ja.kind = 4;
  js.kind = 5;
  double tm = best_time(&jm), te = best_time(&je), tg = best_time(&jg), tf = best_time(&jf), ta = best_time(&ja);
  double ts = best_time(&js);   /* after jg: res holds the GSN's steps */
  printf("%s (nv = %d): GSN %.8g over %d steps\n", label, nv, res.gsn, res.steps);
  printf("  one map S(v)        %8.3f ms\n", 1e3 * tm);
  printf("  one exact Jacobian  %8.3f ms  = %5.2f maps\n", 1e3 * te, te / tm);
  printf("  one GSN             %8.3f ms  = %5.2f maps  = %5.2f exact Jacobians\n", 1e3 * tg, tg / tm, tg / te);
  printf("    its parts: the step with the tangents for v, h and hp %.3f ms (%.2f exact Jacobians), the workspace"
         " %.4f ms, the sum over %d steps %.4f ms\n", 1e3 * tf, tf / te, 1e3 * ta, res.steps, 1e3 * ts);

  /* the survivable-step bisection, down and up */
  for (int dir = -1; dir <= 1; dir += 2) {
    mbd_survivable s;
    double t0 = clock_s(CLOCK_THREAD_CPUTIME_ID);
    if (mbd_gait_survivable(g, v, dir, 100, 1e-6, 1e-5, 1e-3, 0.5, &s, &err) != MBD_OK) die("survivable", &err);
    double t = clock_s(CLOCK_THREAD_CPUTIME_ID) - t0;
    printf("  survivable step %-4s %9.6g m: %2d walks (of up to 100 steps) in %7.1f ms = %6.2f ms a walk"
           " = %6.1f maps a walk\n", dir < 0 ? "down" : "up", s.h_ok, s.walks, 1e3 * t, 1e3 * t / s.walks,
           t / s.walks / tm);
  }
  mbd_gait_exact_free(x);
  mbd_gait_free(g);
  mbd_model_free(m);
}

/* the paper's walker along gamma with the survivable steps, 1 and 2 threads */
static void bench_study(void)
{
  mbd_err err;
  mbd_model *m = load("compass.xml");
  mbd_gait_opts o;
  mbd_gait_opts_default(&o);
  mbd_gait *g = mbd_gait_alloc(m, &o, &err);
  if (!g) die("gait", &err);
  double v[MBD_GAIT_MAX_NV];
  start(g, m, v);
  int ip = mbd_model_find_p(m, "gamma"), n = 8;
  mbd_indicator ind[3] = {{MBD_IND_PERIOD, -1}, {MBD_IND_LENGTH, -1}, {MBD_IND_SPEED, -1}};
  mbd_robust_point *pts[2];
  double t[2], cpu[2];
  for (int k = 0; k < 2; k++) {
    mbd_robust_opts ro = {.n_ind = 3, .ind = ind, .survivable = 1, .walk_steps = 100, .ret_tol = 1e-6,
                          .tol = 1e-5, .h0 = 1e-3, .hmax = 0.5, .threads = k + 1};
    pts[k] = calloc((size_t)n, sizeof *pts[k]);
    if (!pts[k]) {
      fprintf(stderr, "bench_gsn: out of memory\n");
      exit(1);
    }
    double t0 = clock_s(CLOCK_MONOTONIC), c0 = clock_s(CLOCK_PROCESS_CPUTIME_ID);
    if (mbd_gait_robust_sweep(g, &ro, ip, 0.005, 0.02, n, v, pts[k], &err) != MBD_OK) die("study", &err);
    t[k] = clock_s(CLOCK_MONOTONIC) - t0;
    cpu[k] = clock_s(CLOCK_PROCESS_CPUTIME_ID) - c0;
  }
  int same = 1, ok = 0;
  for (int i = 0; i < n; i++) {
    ok += pts[0][i].ok;
    same &= pts[0][i].ok == pts[1][i].ok && pts[0][i].gsn == pts[1][i].gsn &&
            pts[0][i].down.h_ok == pts[1][i].down.h_ok && pts[0][i].up.h_ok == pts[1][i].up.h_ok;
  }
  printf("parameter study: the paper's walker, gamma 0.005 .. 0.02, %d values (%d with a GSN), survivable steps\n",
         n, ok);
  double load[1] = {NAN};
  if (getloadavg(load, 1) != 1) load[0] = NAN;
  printf("  1 thread  %7.3f s wall, %7.3f s CPU\n  2 threads %7.3f s wall, %7.3f s CPU: speed-up %.2f (wall; load "
         "average %.1f on %ld cores); the points %s\n", t[0], cpu[0], t[1], cpu[1], t[0] / t[1], load[0],
         sysconf(_SC_NPROCESSORS_ONLN), same ? "are the same" : "DIFFER");
  free(pts[0]);
  free(pts[1]);
  mbd_gait_free(g);
  mbd_model_free(m);
  if (!same) exit(1);
}

int main(void)
{
  printf("bench_gsn: the Gait Sensitivity Norm against one exact Jacobian, the survivable step (RK4 at the "
         "models' dt)\n");
  bench("compass.xml", "the paper's walker");
  bench("hipspring.xml", "the hip-spring walker");
  bench("rimless.xml", "the rimless wheel");
  bench_study();
  return 0;
}
