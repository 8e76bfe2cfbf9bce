/* tests/bench/bench_sweep.c — a 100-point slope sweep of the compass walker
 * (gamma 0.005 .. 0.03) by natural continuation (polynomial predictor, Newton
 * with the exact Jacobian), timed, with the step maps and exact Jacobians
 * counted (mbd_gait_counts) and the share of the time spent in step
 * maps and Jacobians measured separately; and the same range by
 * pseudo-arclength continuation.  Target: < 2 s for the sweep.
 * First the goal of issue 16 (item 8): the 100-point sweep (1 thread, the
 * default RK4 dt = 1e-3, exact Jacobians) in <= 0.3 s of CPU time, best of
 * 3, interpreted and with the tapes compiled (--codegen on), reported and
 * never enforced. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "libmbd/mbd.h"
#include "libmbd/tape/codegen.h"

static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static double cpu(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* the 100-point sweep on one thread from v0: best CPU time of 3, or -1 */
static double sweep_cpu(mbd_gait *g, int ip, const double *v0, int nv)
{
  static mbd_sweep_point pts[100];
  mbd_bifurcation bifs[8];
  mbd_sweep_opts s1 = {.threads = 1};
  mbd_err err;
  double best = INFINITY;
  for (int r = 0; r < 3; r++) {
    double v[MBD_GAIT_MAX_NV];
    int nb = 0, nd = 0;
    memcpy(v, v0, (size_t)nv * sizeof *v);
    double t0 = cpu();
    if (mbd_gait_sweep_run(g, &s1, ip, 0.005, 0.03, 100, v, pts, bifs, 8, &nb, NULL, NULL, &nd, &err) != MBD_OK)
      return -1.0;
    best = fmin(best, cpu() - t0);
  }
  return best;
}

int main(void)
{
  char path[4096];
  mbd_err err;
  mbd_gait_opts o;
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/models/compass.xml", src ? src : MBD_SRCDIR);
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  if (!m) {
    fprintf(stderr, "bench_sweep: %s\n", err.msg);
    return 1;
  }
  mbd_gait_opts_default(&o);
  mbd_gait *g = mbd_gait_alloc(m, &o, &err);
  int ip = mbd_model_find_p(m, "gamma");
  double v[MBD_GAIT_MAX_NV], sv[MBD_GAIT_MAX_NV], J[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV];
  if (!g || ip < 0 || mbd_gait_initial_v(g, v, &err) != MBD_OK) {
    fprintf(stderr, "bench_sweep: set-up failed\n");
    return 1;
  }
  {
    int nv = mbd_gait_nv(g);
    double t_int = sweep_cpu(g, ip, v, nv), t_gen = -1.0;
    mbd_codegen_stats st;
    int used = 0;
    mbd_model *mc = mbd_model_load(path, 0, NULL, &err);
    mbd_gait *gc = NULL;
    if (mc && mbd_model_codegen(mc, MBD_CODEGEN_ON, -1.0, &used, &st, &err) == MBD_OK && used &&
        (gc = mbd_gait_alloc(mc, &o, &err)))
      t_gen = sweep_cpu(gc, ip, v, nv);
    printf("bench_sweep: 100-point slope sweep, 1 thread, CPU time, best of 3 (issue 16 goal <= 0.3 s):\n");
    printf("  interpreted %.3f s; --codegen on ", t_int);
    if (t_gen >= 0) printf("%.3f s (%s)\n", t_gen, t_gen <= 0.3 ? "met" : "NOT met");
    else printf("not available (%s)\n", used ? "sweep failed" : err.msg);
    mbd_gait_free(gc);
    mbd_model_free(mc);
  }
  enum { N = 100 };
  static mbd_sweep_point pts[N], pts2[N];
  mbd_bifurcation bifs[8];
  int nb = 0, nb2 = 0, iters = 0, ok = 0, nd = 0;
  mbd_sweep_opts s1 = {.threads = 1}, s2 = {.threads = 2};
  long maps0, jacs0, maps1, jacs1;
  mbd_gait_counts(g, &maps0, &jacs0);
  double t0 = now();
  if (mbd_gait_sweep_run(g, &s1, ip, 0.005, 0.03, N, v, pts, bifs, 8, &nb, NULL, NULL, &nd, &err) != MBD_OK) {
    fprintf(stderr, "bench_sweep: %s\n", err.msg);
    return 1;
  }
  double t_sweep = now() - t0;
  mbd_gait_counts(g, &maps1, &jacs1);
  t0 = now();
  if (mbd_gait_sweep_run(g, &s2, ip, 0.005, 0.03, N, v, pts2, bifs, 8, &nb2, NULL, NULL, &nd, &err) != MBD_OK) {
    fprintf(stderr, "bench_sweep: %s\n", err.msg);
    return 1;
  }
  double t_sweep2 = now() - t0;
  int same = 1;
  for (int i = 0; i < N; i++) {
    iters += pts[i].iterations;
    ok += pts[i].ok;
    same &= memcmp(pts[i].v, pts2[i].v, sizeof pts[i].v) == 0;
  }
  /* what dominates: one map and one exact Jacobian at the middle point */
  mbd_step_info info;
  int reps = 20;
  mbd_gait_data(g)->p[ip] = pts[N / 2].param;
  t0 = now();
  for (int r = 0; r < reps; r++) mbd_gait_map(g, pts[N / 2].v, sv, &info, &err);
  double t_map = (now() - t0) / reps;
  t0 = now();
  for (int r = 0; r < reps; r++) mbd_gait_jacobian(g, pts[N / 2].v, sv, J, &err);
  double t_jac = (now() - t0) / reps;
  /* the maps and Jacobians counted above, at the middle point's cost */
  double est = (maps1 - maps0) * t_map + (jacs1 - jacs0) * t_jac;
  printf("bench_sweep: compass, gamma 0.005 .. 0.03, %d points (%d ok), %d Newton iterations, %d bifurcations\n",
         N, ok, iters, nb);
  printf("  natural continuation, 1 thread : %.3f s (%.2f ms/point); %ld step maps and %ld exact Jacobians "
         "(%.2f and %.2f a point)\n", t_sweep, 1e3 * t_sweep / N, maps1 - maps0, jacs1 - jacs0,
         (double)(maps1 - maps0) / N, (double)(jacs1 - jacs0) / N);
  printf("  natural continuation, 2 threads: %.3f s, speed-up %.2f (target < 2 s: %s); %s points\n", t_sweep2,
         t_sweep / t_sweep2, t_sweep2 < 2.0 ? "met" : "NOT met", same ? "identical" : "DIFFERENT");
  printf("  one step map %.3f ms, one exact Jacobian %.3f ms: maps+Jacobians account for ~%.0f%% "
         "(Jacobians %.0f%%)\n",
         1e3 * t_map, 1e3 * t_jac, 100 * est / t_sweep, 100 * (jacs1 - jacs0) * t_jac / t_sweep);
  /* pseudo-arclength over the same range */
  mbd_arc_opts ao;
  int na = 0;
  mbd_arc_opts_default(&ao);
  ao.pmin = 0.005;
  ao.pmax = 0.03;
  ao.ds = 0.0025;
  ao.max_points = N;
  mbd_gait_data(g)->p[ip] = 0.005;
  t0 = now();
  mbd_gait_arclength(g, ip, &ao, pts[0].v, pts, &na, bifs, 8, &nb, NULL, NULL, &err);
  double t_arc = now() - t0;
  printf("  pseudo-arclength (ds 0.0025, adaptive): %d points to gamma = %.4f in %.3f s (%.2f ms/point)\n", na,
         na ? pts[na - 1].param : NAN, t_arc, na ? 1e3 * t_arc / na : 0.0);
  mbd_gait_free(g);
  mbd_model_free(m);
  return 0;
}
