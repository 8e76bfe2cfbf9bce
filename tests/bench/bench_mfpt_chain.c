/* tests/bench/bench_mfpt_chain.c — the chain benchmark (issue 18
 * item 8): the compass walker's (models/compass.xml) Markov chain at sigma =
 * 2 mm on an N^3-vertex mesh with K height slices, run in full on T threads
 * (defaults 50, 20, 2: the size; the goal, under a minute on 2
 * cores, is reported, never enforced).  The set-up is mbd-run mfpt's: maps
 * Dormand–Prince at 1e-10, a pilot of 200 walkers (100 steps, seed 1) lays
 * the mesh along the section variables, points outside clamped onto it, the
 * fall boundary by one more map, the first step from v* exact.  Each
 * state's K maps, and a landing's boundary maps, are one multi-floor map
 * (libmbd/gait/multifloor.h).  Times: wall clock (CLOCK_MONOTONIC) and
 * process CPU (clock(): on a shared machine the wall clock says little);
 * memory: the peak resident size.
 *
 *   bench_mfpt_chain [--cells N] [--heights K] [--threads T] [--codegen off|auto|on] */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include "libmbd/gait/basin.h"
#include "libmbd/gait/mfpt.h"
#include "libmbd/mbd.h"
#include "libmbd/tape/codegen.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double cpu(void) { return (double)clock() / CLOCKS_PER_SEC; }

/* every 5 % of the states: the time so far (a run cut short still says its rate) */
typedef struct prog {
  double w0, c0;
  long next;
} prog;

static int progress(void *ctx, long done, long total)
{
  prog *p = ctx;
  if (done < p->next && done != total) return 0;
  p->next = done + total / 20;
  fprintf(stderr, "bench_mfpt_chain: %ld of %ld states' maps, %.1f s wall, %.1f s CPU\n", done, total, now() - p->w0,
          cpu() - p->c0);
  return 0;
}

int main(int argc, char **argv)
{
  char path[4096];
  mbd_err err;
  int cells = 50, K = 20, nt = 2;
  const char *cg = "on";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (strcmp(argv[i], "--cells") == 0) cells = atoi(argv[i + 1]);
    else if (strcmp(argv[i], "--heights") == 0) K = atoi(argv[i + 1]);
    else if (strcmp(argv[i], "--threads") == 0) nt = atoi(argv[i + 1]);
    else if (strcmp(argv[i], "--codegen") == 0) cg = argv[i + 1];
    else {
      fprintf(stderr, "usage: bench_mfpt_chain [--cells N] [--heights K] [--threads T] [--codegen off|auto|on]\n");
      return 2;
    }
  }
  if (cells < 2 || K < 1 || nt < 1) return 2;
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/models/compass.xml", src ? src : MBD_SRCDIR);
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  if (!m) {
    fprintf(stderr, "bench_mfpt_chain: %s\n", err.msg);
    return 1;
  }
  mbd_codegen_mode mode;
  int used = 0;
  if (mbd_codegen_mode_parse(cg, &mode) != 0 || mbd_model_codegen(m, mode, 1e9, &used, NULL, &err) != MBD_OK) {
    fprintf(stderr, "bench_mfpt_chain: --codegen %s: %s\n", cg, err.msg);
    return 1;
  }
  mbd_gait_opts o, co;
  mbd_gait_opts_default(&o);
  mbd_gait *g = mbd_gait_alloc(m, &o, &err);
  double v[MBD_GAIT_MAX_NV];
  mbd_fp_result fp;
  memcpy(v, m->section.guess, 3 * sizeof(double));
  if (!g || mbd_gait_fixedpoint(g, v, &fp, NULL, NULL, &err) != MBD_OK || !fp.fixed) {
    fprintf(stderr, "bench_mfpt_chain: no fixed point: %s\n", err.msg);
    return 1;
  }
  co = o;
  mbd_basin_integrator_default(&co.sim, 1e-8);
  printf("compass walker, sigma = 2 mm, maps dopri5 rtol = atol = %g, generated code %s\n", co.sim.rtol,
         used ? "on" : "off");
  fflush(stdout);
  mbd_mfpt_mc_spec ps = {0.002, 200, 100, 1, nt, 1, NULL};
  mbd_mfpt_mc_result pilot;
  mbd_mfpt_mesh mh;
  mbd_mfpt_chain_spec cs = {0.002, K, nt, 1, 0, 0.0, NULL, MBD_MFPT_BOUNDARY_MAP};   /* mbd-run mfpt's chain */
  mbd_mfpt_chain_result c;
  double w0 = now(), c0 = cpu();
  int crc = mbd_mfpt_mc(m, &co, NULL, v, &ps, &pilot, NULL, NULL, NULL, NULL, &err);
  if (crc == MBD_OK) crc = mbd_mfpt_mesh_from_mc(&pilot, 3, 0, 0.0, cells, &mh, &err);
  mh.clamp = 1;   /* --outside clamp */
  prog pg = {w0, c0, 0};
  if (crc != MBD_OK || mbd_mfpt_chain(m, &co, NULL, v, &mh, &cs, &c, progress, &pg, NULL, &err) != MBD_OK) {
    fprintf(stderr, "bench_mfpt_chain: chain: %s\n", err.msg);
    return 1;
  }
  double cw = now() - w0, cc = cpu() - c0;
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  printf("Markov chain, %d thread%s: %d^3 vertices x %d heights = %ld states, %ld maps (%ld of them at the fall "
         "boundary; pilot %ld) in %.1f s wall, %.1f s CPU; peak resident %.2f GB; MFPT from v* %.4f, "
         "1/(1 - lambda1) %.4f, %s\n",
         nt, nt > 1 ? "s" : "", cells, K, c.states, c.maps, c.boundary_maps, pilot.maps, cw, cc,
         (double)ru.ru_maxrss / 1048576.0, c.mfpt_vstar, c.mfpt_inf, c.converged ? "converged" : "NOT converged");
  if (cells == 50 && K == 20)
    printf("the issue's goal (50^3 x 20 under 60 s on 2 cores): %s (%.1f s wall, %.1f s CPU / 2 = %.1f s)\n",
           cw < 60.0 ? "reached" : "NOT reached", cw, cc, cc / 2.0);
  mbd_mfpt_mc_result_free(&pilot);
  mbd_gait_free(g);
  mbd_model_free(m);
  return 0;
}
