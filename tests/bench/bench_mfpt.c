/* tests/bench/bench_mfpt.c — the mean first-passage time of the compass
 * walker (models/compass.xml) at sigma = 2 mm (issue 18 item 8): Monte
 * Carlo walkers per second with 1 and 2 threads (and the check that both
 * give the same walks), and the Markov chain on an N^3-vertex mesh with K
 * height slices on 2 threads: its time and step maps per second (the
 * issue's size, 50^3 vertices with 20 samples, is bench_mfpt_chain's).  Times are wall clock (CLOCK_MONOTONIC) and process CPU time
 * (clock(): on a machine shared with other work the wall clock says
 * little).  The goal (the 50^3 chain under a minute on 2 cores) is
 * reported, never enforced; exit 1 only when 1 and 2 threads differ.
 * Maps: Dormand–Prince at 1e-10, the mesh along the section variables (as
 * mbd-run mfpt).
 *
 *   bench_mfpt [--walkers W] [--cells N] [--heights K] [--codegen off|auto|on]
 * (defaults 1000, 10, 8, on).  The model is $MBD_SRCDIR/models/compass.xml. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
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

int main(int argc, char **argv)
{
  char path[4096];
  mbd_err err;
  long walkers = 1000;
  int cells = 10, K = 8;
  const char *cg = "on";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (strcmp(argv[i], "--walkers") == 0) walkers = atol(argv[i + 1]);
    else if (strcmp(argv[i], "--cells") == 0) cells = atoi(argv[i + 1]);
    else if (strcmp(argv[i], "--heights") == 0) K = atoi(argv[i + 1]);
    else if (strcmp(argv[i], "--codegen") == 0) cg = argv[i + 1];
    else {
      fprintf(stderr, "usage: bench_mfpt [--walkers W] [--cells N] [--heights K] [--codegen off|auto|on]\n");
      return 2;
    }
  }
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/models/compass.xml", src ? src : MBD_SRCDIR);
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  if (!m) {
    fprintf(stderr, "bench_mfpt: %s\n", err.msg);
    return 1;
  }
  mbd_codegen_mode mode;
  int used = 0;
  if (mbd_codegen_mode_parse(cg, &mode) != 0 || mbd_model_codegen(m, mode, 1e9, &used, NULL, &err) != MBD_OK) {
    fprintf(stderr, "bench_mfpt: --codegen %s: %s\n", cg, err.msg);
    return 1;
  }
  mbd_gait_opts o, co;
  mbd_gait_opts_default(&o);
  mbd_gait *g = mbd_gait_alloc(m, &o, &err);
  double v[MBD_GAIT_MAX_NV];
  mbd_fp_result fp;
  memcpy(v, m->section.guess, 3 * sizeof(double));
  if (!g || mbd_gait_fixedpoint(g, v, &fp, NULL, NULL, &err) != MBD_OK || !fp.fixed) {
    fprintf(stderr, "bench_mfpt: no fixed point: %s\n", err.msg);
    return 1;
  }
  co = o;
  mbd_basin_integrator_default(&co.sim, 1e-8);
  printf("compass walker, sigma = 2 mm, maps dopri5 rtol = atol = %g, generated code %s\n", co.sim.rtol,
         used ? "on" : "off");

  /* Monte Carlo, 1 and 2 threads */
  mbd_mfpt_mc_result r[2];
  int *t[2];
  double wall[2], proc[2];
  for (int k = 0; k < 2; k++) {
    mbd_mfpt_mc_spec s = {0.002, walkers, 10000, 1, k + 1, 0, NULL};
    t[k] = malloc((size_t)walkers * sizeof(int));
    double w0 = now(), c0 = cpu();
    if (!t[k] || mbd_mfpt_mc(m, &co, NULL, v, &s, &r[k], t[k], NULL, NULL, NULL, &err) != MBD_OK) {
      fprintf(stderr, "bench_mfpt: Monte Carlo: %s\n", err.msg);
      return 1;
    }
    wall[k] = now() - w0;
    proc[k] = cpu() - c0;
    printf("Monte Carlo, %d thread%s: %ld walkers, %ld maps in %.3f s wall, %.3f s CPU: %.0f walkers/s, %.0f maps/s "
           "(wall); %.0f maps per CPU second; MFPT %.4f +- %.3f\n",
           k + 1, k ? "s" : "", walkers, r[k].maps, wall[k], proc[k], walkers / wall[k], r[k].maps / wall[k],
           r[k].maps / proc[k], r[k].mean, r[k].stderr_);
  }
  int same = memcmp(t[0], t[1], (size_t)walkers * sizeof(int)) == 0 && r[0].mean == r[1].mean;
  printf("1 and 2 threads: %s; speed-up %.2f (wall)\n", same ? "the same walks" : "DIFFERENT WALKS", wall[0] / wall[1]);

  /* the chain, 2 threads */
  mbd_mfpt_mc_spec ps = {0.002, 200, 100, 1, 2, 1, NULL};
  mbd_mfpt_mc_result pilot;
  mbd_mfpt_mesh mh;
  mbd_mfpt_chain_spec cs = {0.002, K, 2, 1, 0, 0.0, NULL, MBD_MFPT_BOUNDARY_MAP};   /* mbd-run mfpt's chain */
  mbd_mfpt_chain_result c;
  double w0 = now(), c0 = cpu();
  int crc = mbd_mfpt_mc(m, &co, NULL, v, &ps, &pilot, NULL, NULL, NULL, NULL, &err);
  if (crc == MBD_OK) crc = mbd_mfpt_mesh_from_mc(&pilot, 3, 0, 0.0, cells, &mh, &err);
  mh.clamp = 1;   /* --outside clamp */
  if (crc != MBD_OK || mbd_mfpt_chain(m, &co, NULL, v, &mh, &cs, &c, NULL, NULL, NULL, &err) != MBD_OK) {
    fprintf(stderr, "bench_mfpt: chain: %s\n", err.msg);
    return 1;
  }
  double cw = now() - w0, cc = cpu() - c0;
  mbd_mfpt_mc_result_free(&pilot);
  long maps = c.maps + pilot.maps;
  printf("Markov chain, 2 threads: %d^3 vertices x %d heights = %ld states, %ld maps (pilot included; %ld at the fall "
         "boundary) in %.3f s wall, %.3f s CPU: %.0f maps/s (wall), %.0f maps per CPU second; MFPT from v* %.4f, "
         "1/(1 - lambda1) %.4f\n",
         cells, K, c.states, maps, c.boundary_maps, cw, cc, maps / cw, maps / cc, c.mfpt_vstar, c.mfpt_inf);
  /* the size is run in full by bench_mfpt_chain: a state's K maps
   * share one stance phase (the multi-floor map), so the chain's cost is no
   * longer its maps times one map's */
  printf("50^3 vertices x 20 heights: run in full by tests/bench/bench_mfpt_chain\n");
  free(t[0]);
  free(t[1]);
  mbd_gait_free(g);
  mbd_model_free(m);
  return same ? 0 : 1;
}
