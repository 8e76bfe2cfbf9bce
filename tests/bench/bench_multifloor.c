/* tests/bench/bench_multifloor.c — the multi-floor step map (libmbd/gait/
 * multifloor.c) against K separate mbd_gait_map_floor calls on the compass
 * walker (models/compass.xml): CPU time of both over the same states (v*
 * and states around it, as the chain's vertices) and K levels (the chain's
 * slices of N(0, (2 mm)²)), one thread, and whether they agree bit for bit
 * (exit 1 when not).  Maps: Dormand–Prince at 1e-10 (mbd-run mfpt's) or RK4
 * dt = 1e-3.
 *
 *   bench_multifloor [--states N] [--heights K] [--integrator dopri|rk4] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "libmbd/gait/mfpt.h"
#include "libmbd/gait/multifloor.h"
#include "libmbd/mbd.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

static double cpu(void) { return (double)clock() / CLOCKS_PER_SEC; }

int main(int argc, char **argv)
{
  char path[4096];
  mbd_err err;
  int ns = 200, K = 20, dopri = 1;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (strcmp(argv[i], "--states") == 0) ns = atoi(argv[i + 1]);
    else if (strcmp(argv[i], "--heights") == 0) K = atoi(argv[i + 1]);
    else if (strcmp(argv[i], "--integrator") == 0) dopri = strcmp(argv[i + 1], "rk4") != 0;
    else {
      fprintf(stderr, "usage: bench_multifloor [--states N] [--heights K] [--integrator dopri|rk4]\n");
      return 2;
    }
  }
  if (ns < 1 || K < 1 || K > 1000) return 2;
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/models/compass.xml", src ? src : MBD_SRCDIR);
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  if (!m) {
    fprintf(stderr, "bench_multifloor: %s\n", err.msg);
    return 1;
  }
  mbd_gait_opts o;
  mbd_gait_opts_default(&o);
  mbd_gait *g0 = mbd_gait_alloc(m, &o, &err);
  double vs[MBD_GAIT_MAX_NV];
  mbd_fp_result fp;
  memcpy(vs, m->section.guess, 3 * sizeof(double));
  if (!g0 || mbd_gait_fixedpoint(g0, vs, &fp, NULL, NULL, &err) != MBD_OK || !fp.fixed) {
    fprintf(stderr, "bench_multifloor: no fixed point: %s\n", err.msg);
    return 1;
  }
  if (dopri) {
    o.sim.method = MBD_INTEG_DOPRI5;
    o.sim.rtol = o.sim.atol = 1e-10;
  }
  mbd_gait *g = mbd_gait_alloc(m, &o, &err);
  mbd_gait_floors *f = g ? mbd_gait_floors_alloc(g, &err) : NULL;
  double *h = malloc((size_t)K * sizeof *h), *v = malloc((size_t)ns * 3 * sizeof *v);
  double *s1 = malloc((size_t)ns * K * 3 * sizeof *s1), *s2 = malloc((size_t)ns * K * 3 * sizeof *s2);
  mbd_step_info *i1 = malloc((size_t)K * sizeof *i1), *i2 = malloc((size_t)K * sizeof *i2);
  int *r1 = malloc((size_t)ns * K * sizeof *r1), *r2 = malloc((size_t)ns * K * sizeof *r2);
  if (!f || !h || !v || !s1 || !s2 || !i1 || !i2 || !r1 || !r2) {
    fprintf(stderr, "bench_multifloor: %s\n", f ? "out of memory" : err.msg);
    return 1;
  }
  mbd_mfpt_heights(0.002, K, h);
  /* the states: v* and a cloud around it (the spread of the 2 mm walks) */
  unsigned long long x = 0x9e3779b97f4a7c15ULL;
  for (int k = 0; k < ns; k++)
    for (int i = 0; i < 3; i++) {
      x ^= x << 13;
      x ^= x >> 7;
      x ^= x << 17;
      double u = (double)(x >> 11) * 0x1.0p-52 - 1.0;
      v[k * 3 + i] = vs[i] + (k ? 0.05 * u * fmax(0.2, fabs(vs[i])) : 0.0);
    }
  long done = 0;
  double c0 = cpu();
  for (int k = 0; k < ns; k++)
    for (int b = 0; b < K; b++) {
      mbd_err e2;
      r1[k * K + b] = mbd_gait_map_floor(g, v + k * 3, h[k % K], h[b], s1 + (k * K + b) * 3, &i1[b], &e2);
      done += i1[b].outcome == MBD_OUT_COMPLETED;
    }
  double t1 = cpu() - c0;
  c0 = cpu();
  int same = 1;
  for (int k = 0; k < ns; k++) {
    if (mbd_gait_map_floors(f, v + k * 3, h[k % K], K, h, s2 + k * K * 3, i2, r2 + k * K, NULL, &err) != MBD_OK) {
      fprintf(stderr, "bench_multifloor: %s\n", err.msg);
      return 1;
    }
  }
  double t2 = cpu() - c0;
  for (long q = 0; q < (long)ns * K; q++)
    if (r1[q] != r2[q] || (r1[q] == MBD_OK && memcmp(s1 + q * 3, s2 + q * 3, 3 * sizeof(double)) != 0)) same = 0;
  mbd_floors_stats st;
  mbd_gait_floors_stats(f, &st);
  printf("compass walker, %s, %d states x %d levels (slices of N(0, (2 mm)^2)) = %ld maps, %ld completed\n",
         dopri ? "dopri5 rtol = atol = 1e-10" : "rk4 dt = 1e-3", ns, K, (long)ns * K, done);
  printf("separate maps: %.3f s CPU (%.1f us a map); multi-floor: %.3f s CPU (%.1f us a map, %.1f us a state): %.2fx\n",
         t1, 1e6 * t1 / ((double)ns * K), t2, 1e6 * t2 / ((double)ns * K), 1e6 * t2 / ns, t1 / t2);
  printf("multi-floor: %ld forks (%ld dropped), %ld separate, %ld leader steps; results %s\n", st.forks, st.dropped,
         st.separate, st.leader_steps, same ? "the same bits" : "DIFFERENT");
  mbd_gait_floors_free(f);
  mbd_gait_free(g);
  mbd_gait_free(g0);
  mbd_model_free(m);
  free(h), free(v), free(s1), free(s2), free(i1), free(i2), free(r1), free(r2);
  return same ? 0 : 1;
}
