/* tests/bench/bench_jac.c — cost of one exact step-to-step Jacobian
 * (libmbd/gait/exact.c) against one forward-difference and one
 * central-difference Jacobian (mbd_gait_jacobian), on the compass walker at
 * its fixed point, for RK4 (dt = 1e-3, the paper's) and dopri5 (1e-12).
 *
 * Reported per Jacobian: CPU time (best of several repeats), the ratios to
 * the exact one, the forward-dynamics evaluations, and the error of each
 * against the exact Jacobian.  One map S(v) is timed too, as the unit. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "libmbd/gait/exact.h"
#include "libmbd/mbd.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

static double cpu_now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct job {
  mbd_gait *g;
  mbd_gait_exact *x;
  const double *v;
  double *J;
  int kind;   /* 0 map, 1 exact, 2 forward, 3 central */
} job;

static int run(job *j)
{
  mbd_err err;
  double sv[MBD_GAIT_MAX_NV];
  mbd_step_info info;
  int rc = MBD_OK;
  switch (j->kind) {
  case 0: rc = mbd_gait_map(j->g, j->v, sv, &info, &err); break;
  case 1: rc = mbd_gait_exact_jacobian(j->x, j->v, sv, j->J, NULL, &err); break;
  default: rc = mbd_gait_jacobian(j->g, j->v, NULL, j->J, &err); break;
  }
  if (rc != MBD_OK) fprintf(stderr, "bench_jac: %s\n", err.msg);
  return rc;
}

/* best CPU time of 5 repeats, each repeat at least 50 ms of calls */
static double best_time(job *j)
{
  double best = INFINITY;
  for (int r = 0; r < 5; r++) {
    int n = 0;
    double t0 = cpu_now(), t;
    do {
      if (run(j) != MBD_OK) return NAN;
      n++;
      t = cpu_now() - t0;
    } while (t < 0.05);
    if (t / n < best) best = t / n;
  }
  return best;
}

static void bench(const mbd_model *m, mbd_integ_kind method, double dt, double tol,
                  const char *label)
{
  mbd_err err;
  mbd_gait_opts o;
  mbd_gait_opts_default(&o);
  o.jac = MBD_JAC_FORWARD;   /* g: the forward-difference Jacobian */
  o.sim.method = method;
  o.sim.dt = dt;
  o.sim.rtol = o.sim.atol = tol;
  mbd_gait *g = mbd_gait_alloc(m, &o, &err);
  mbd_gait_opts oc = o;
  oc.jac = MBD_JAC_CENTRAL;
  mbd_gait *gc = mbd_gait_alloc(m, &oc, &err);
  mbd_gait_exact *x = mbd_gait_exact_alloc(m, &o, &err);
  if (!g || !gc || !x) {
    fprintf(stderr, "bench_jac: %s\n", err.msg);
    exit(1);
  }
  double v[3] = {0.2015, -1.4052, -1.1205};
  mbd_fp_result res;
  if (mbd_gait_fixedpoint(g, v, &res, NULL, NULL, &err) != MBD_OK) {
    fprintf(stderr, "bench_jac: %s\n", err.msg);
    exit(1);
  }
  double Je[9], Jf[9], Jc[9], Jm[9];
  job jm = {g, x, v, Jm, 0}, je = {g, x, v, Je, 1}, jf = {g, x, v, Jf, 2}, jc = {gc, x, v, Jc, 3};
  double tm = best_time(&jm), te = best_time(&je), tf = best_time(&jf), tc = best_time(&jc);
  mbd_gait_exact_stats st;
  run(&je);
  mbd_gait_exact_get_stats(x, &st);
  double ef = 0, ec = 0, jmax = 0;
  for (int i = 0; i < 9; i++) {
    ef = fmax(ef, fabs(Jf[i] - Je[i]));
    ec = fmax(ec, fabs(Jc[i] - Je[i]));
    jmax = fmax(jmax, fabs(Je[i]));
  }
  printf("%s: one map S(v) %.3f ms (%d integrator steps)\n", label, 1e3 * tm, st.steps);
  printf("  exact Jacobian    %8.3f ms  = %5.2f maps   (one map with tangents: %ld forward "
         "evaluations, %ld tangents)\n", 1e3 * te, te / tm, st.fev, st.tangents);
  printf("  forward diff.     %8.3f ms  = %5.2f maps   ratio to exact %.2f   |J - J_exact| / max|J| = %.1e\n",
         1e3 * tf, tf / tm, tf / te, ef / jmax);
  printf("  central diff.     %8.3f ms  = %5.2f maps   ratio to exact %.2f   |J - J_exact| / max|J| = %.1e\n",
         1e3 * tc, tc / tm, tc / te, ec / jmax);
  mbd_gait_exact_free(x);
  mbd_gait_free(g);
  mbd_gait_free(gc);
}

int main(void)
{
  char path[4096];
  mbd_err err;
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/models/compass.xml", src ? src : MBD_SRCDIR);
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  if (!m) {
    fprintf(stderr, "bench_jac: %s\n", err.msg);
    return 1;
  }
  printf("bench_jac: the compass walker at its fixed point (nv = 3); CPU time, best of 5\n");
  bench(m, MBD_INTEG_RK4, 1e-3, 1e-10, "rk4 dt = 1e-3");
  bench(m, MBD_INTEG_DOPRI5, 1e-3, 1e-12, "dopri5 tol = 1e-12");
  mbd_model_free(m);
  return 0;
}
