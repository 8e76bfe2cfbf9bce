/* tests/bench/bench_compass3d.c — the paper's walker in space against the
 * planar one (issue 15 item 8), as ratios in one run: at each model's fixed
 * point (models/compass.xml; models/compass3d.xml at b = 0, the same gait
 * with 7 section variables instead of 3, and at b = 0.02, the swaying gait),
 *   1. one step map S(v) (mbd_gait_map: the section completion, the RK4
 *      steps, the heel strike, the relabelling with the mirror);
 *   2. the exact Jacobian (mbd_gait_jacobian with MBD_JAC_EXACT: the map
 *      with nv tangents);
 * each the best of 5 batches; ratios compass3d / compass.  The models run
 * as mbd_model_load makes them (generated code where MBD_CODEGEN allows it).
 * Speed is measured here, never in the tests. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "libmbd/mbd.h"

static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

typedef struct {
  double map_s, jac_s;
  int nv;
} timing;

static void die(const char *what, const mbd_err *err)
{
  fprintf(stderr, "bench_compass3d: %s: %s\n", what, err->msg);
  exit(1);
}

/* the fixed point from guess (NULL: the model's), then the timings */
static timing measure(const char *rel, double b, const double *guess)
{
  char p[4096];
  const char *src = getenv("MBD_SRCDIR");
  mbd_err err;
  snprintf(p, sizeof p, "%s/%s", src ? src : MBD_SRCDIR, rel);
  mbd_model *m = mbd_model_load(p, 0, NULL, &err);
  if (!m) die(rel, &err);
  mbd_gait_opts go;
  mbd_gait_opts_default(&go);
  mbd_gait *g = mbd_gait_alloc(m, &go, &err);
  if (!g) die(rel, &err);
  int ib = mbd_model_find_p(m, "b");
  if (ib >= 0) mbd_gait_data(g)->p[ib] = b;
  static mbd_fp_result r;
  double v[MBD_GAIT_MAX_NV], sv[MBD_GAIT_MAX_NV], J[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV];
  timing t = {1e300, 1e300, m->section.n_indep};
  memcpy(v, guess ? guess : m->section.guess, (size_t)t.nv * sizeof(double));
  if (mbd_gait_fixedpoint(g, v, &r, NULL, NULL, &err) != MBD_OK || !r.fixed) die(rel, &err);
  for (int k = 0; k < 5; k++) {
    mbd_step_info info;
    int n = 20;
    double t0 = now();
    for (int i = 0; i < n; i++)
      if (mbd_gait_map(g, v, sv, &info, &err) != MBD_OK) die(rel, &err);
    double t1 = now();
    for (int i = 0; i < n; i++)
      if (mbd_gait_jacobian(g, v, sv, J, &err) != MBD_OK) die(rel, &err);
    double t2 = now();
    if ((t1 - t0) / n < t.map_s) t.map_s = (t1 - t0) / n;
    if ((t2 - t1) / n < t.jac_s) t.jac_s = (t2 - t1) / n;
  }
  mbd_gait_free(g);
  mbd_model_free(m);
  return t;
}

int main(void)
{
  static const double sway[7] = {0.1948, -0.3544, 0.0051, -1.3056, -1.0373, 0.1478, 0.0664};
  timing c = measure("models/compass.xml", 0.0, NULL);
  timing z = measure("models/compass3d.xml", 0.0, NULL);
  timing s = measure("models/compass3d.xml", 0.02, sway);
  printf("compass.xml (nv %d):            step map %.3f ms, exact Jacobian %.3f ms (%.2f maps)\n", c.nv,
         1e3 * c.map_s, 1e3 * c.jac_s, c.jac_s / c.map_s);
  printf("compass3d.xml b = 0 (nv %d):    step map %.3f ms, exact Jacobian %.3f ms (%.2f maps)\n", z.nv,
         1e3 * z.map_s, 1e3 * z.jac_s, z.jac_s / z.map_s);
  printf("compass3d.xml b = 0.02 (nv %d): step map %.3f ms, exact Jacobian %.3f ms (%.2f maps)\n", s.nv,
         1e3 * s.map_s, 1e3 * s.jac_s, s.jac_s / s.map_s);
  printf("ratios compass3d / compass: step map %.2f (b = 0) %.2f (b = 0.02); exact Jacobian %.2f (b = 0) %.2f "
         "(b = 0.02)\n",
         z.map_s / c.map_s, s.map_s / c.map_s, z.jac_s / c.jac_s, s.jac_s / c.jac_s);
  return 0;
}
