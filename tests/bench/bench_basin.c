/* tests/bench/bench_basin.c — a 100 × 100 basin slice phi1 × phi1' of the
 * compass walker (models/compass.xml) around its fixed point, at most 30
 * maps per cell, timed with 1 and 2 threads (wall clock, CLOCK_MONOTONIC);
 * prints the times, the speed-up, the maps per second and the class counts,
 * and checks that both runs give the same cells (exit 1 if not).  The target
 * (under 5 s on 2 cores) is reported, never enforced.  v* comes from the
 * model's default integrator (RK4, dt = 1e-3); the cells use what
 * `mbd-run basin` uses by default (mbd_basin_integrator_default: dopri at
 * tol/100) unless --method / --rtol say otherwise.
 *
 *   bench_basin [N] [--method rk4|dopri] [--rtol R]     N × N cells (default 100)
 * The model is $MBD_SRCDIR/models/compass.xml. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "libmbd/mbd.h"
#include "libmbd/gait/basin.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
  char path[4096];
  mbd_err err;
  int n = 100;
  mbd_gait_opts o, co;
  mbd_gait_opts_default(&o);
  co = o;
  mbd_basin_integrator_default(&co.sim, 1e-6);
  for (int i = 1; i < argc; i++) {
    if (strcmp(argv[i], "--method") == 0 && i + 1 < argc) {
      i++;
      co.sim.method = strcmp(argv[i], "dopri") == 0 ? MBD_INTEG_DOPRI5 : MBD_INTEG_RK4;
    } else if (strcmp(argv[i], "--rtol") == 0 && i + 1 < argc) {
      co.sim.rtol = co.sim.atol = atof(argv[++i]);
    } else {
      n = atoi(argv[i]);
      if (n < 1) n = 100;
    }
  }
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/models/compass.xml", src ? src : MBD_SRCDIR);
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  if (!m) {
    fprintf(stderr, "bench_basin: %s\n", err.msg);
    return 1;
  }
  mbd_gait *g = mbd_gait_alloc(m, &o, &err);
  double v[3] = {0.15, -1.0, -1.0};
  mbd_fp_result fp;
  if (!g || mbd_gait_fixedpoint(g, v, &fp, NULL, NULL, &err) != MBD_OK || !fp.converged) {
    fprintf(stderr, "bench_basin: fixed point: %s\n", err.msg);
    return 1;
  }
  mbd_basin_spec s;
  mbd_basin_spec_default(&s);
  s.ix = 0;
  s.iy = 1;
  s.x0 = 0.1;
  s.x1 = 0.3;
  s.y0 = -2.0;
  s.y1 = -0.8;
  s.nx = s.ny = n;
  s.steps = 30;
  size_t nc = (size_t)n * n;
  mbd_basin_cell *c1 = calloc(nc, sizeof *c1), *c2 = calloc(nc, sizeof *c2);
  if (!c1 || !c2) return 1;
  printf("bench_basin: %s, %d x %d cells phi1 in [0.1, 0.3] x phi1' in [-2, -0.8], <= 30 maps, "
         "tol 1e-6, cells: %s", m->name, n, n, mbd_integ_name(co.sim.method));
  if (co.sim.method == MBD_INTEG_DOPRI5) printf(" rtol %g\n", co.sim.rtol);
  else printf(" dt %g\n", co.sim.dt);
  printf("v* = (%.10f, %.10f, %.10f)\n", v[0], v[1], v[2]);
  fflush(stdout);

  double t0 = now();
  s.threads = 1;
  if (mbd_basin(m, &co, mbd_gait_data(g)->p, v, &s, c1, NULL, NULL, NULL, NULL, &err) != MBD_OK) {
    fprintf(stderr, "bench_basin: %s\n", err.msg);
    return 1;
  }
  double t1 = now();
  s.threads = 2;
  if (mbd_basin(m, &co, mbd_gait_data(g)->p, v, &s, c2, NULL, NULL, NULL, NULL, &err) != MBD_OK) {
    fprintf(stderr, "bench_basin: %s\n", err.msg);
    return 1;
  }
  double t2 = now();

  long maps = 0, count[6] = {0}, cmaps[6] = {0};
  for (size_t k = 0; k < nc; k++) {
    maps += c1[k].steps;
    if (c1[k].cls >= 0 && c1[k].cls < 6) {
      count[c1[k].cls]++;
      cmaps[c1[k].cls] += c1[k].steps;
    }
  }
  int same = memcmp(c1, c2, nc * sizeof *c1) == 0;
  printf("classes:");
  for (int k = MBD_BASIN_CONVERGED; k <= MBD_BASIN_ERROR; k++)
    printf(" %s %ld", mbd_basin_class_name(k), count[k]);
  printf("\nstep maps: %ld (%.2f per cell; by class:", maps, (double)maps / (double)nc);
  for (int k = MBD_BASIN_CONVERGED; k <= MBD_BASIN_ERROR; k++)
    if (count[k]) printf(" %s %ld", mbd_basin_class_name(k), cmaps[k]);
  printf(")\n");
  printf("1 thread : %8.3f s  (%.3f ms per map)\n", t1 - t0, 1e3 * (t1 - t0) / (double)maps);
  printf("2 threads: %8.3f s  speed-up %.2f\n", t2 - t1, (t1 - t0) / (t2 - t1));
  if (n == 100)
    printf("2-thread time %s the 5 s target (100 x 100)\n", t2 - t1 < 5.0 ? "meets" : "does NOT meet");
  printf("1 and 2 threads give %s cells\n", same ? "identical" : "DIFFERENT");
  free(c1);
  free(c2);
  mbd_gait_free(g);
  mbd_model_free(m);
  return same ? 0 : 1;
}
