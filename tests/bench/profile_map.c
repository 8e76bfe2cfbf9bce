/* tests/bench/profile_map.c — N compass step maps from Table 2's state, for
 * callgrind (doc/performance.md, "Reduced equations per holonomic mode"):
 *
 *   profile_map engine|hand rk4|dopri [TOL [N]]
 *
 * engine: mbd_gait_map on models/compass.xml with its tapes compiled
 * (--codegen on; the reduced equations unless $MBD_REDUCE=0); hand: the
 * stand-alone walker's ca_step_map (tests/bench/compass_alone.c).  RK4 has
 * dt = 1e-3; dopri rtol = atol = TOL (default 1e-8); N maps (default 100).
 * Count the instructions of the maps alone with
 *   valgrind --tool=callgrind --toggle-collect=mbd_gait_map profile_map engine ...
 *   valgrind --tool=callgrind --toggle-collect=ca_step_map profile_map hand ...
 * and divide by N.  Prints the last S(v). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "libmbd/gait/gait.h"
#include "libmbd/tape/codegen.h"
#include "tests/bench/compass_alone.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

int main(int argc, char **argv)
{
  if (argc < 3 || (strcmp(argv[1], "engine") && strcmp(argv[1], "hand")) ||
      (strcmp(argv[2], "rk4") && strcmp(argv[2], "dopri"))) {
    fprintf(stderr, "usage: %s engine|hand rk4|dopri [TOL [N]]\n", argv[0]);
    return 2;
  }
  int rk4 = !strcmp(argv[2], "rk4"), n = argc > 4 ? atoi(argv[4]) : 100;
  double tol = argc > 3 ? atof(argv[3]) : 1e-8;
  double v[3] = {0.2015, -1.4052, -1.1205}, sv[3] = {0, 0, 0}, per, len;
  if (!strcmp(argv[1], "hand")) {
    ca_walker w;
    if (rk4) ca_init(&w, CA_RK4, 1e-3, 0.0);
    else ca_init(&w, CA_DOPRI, 0.0, tol);
    for (int i = 0; i < n; i++) ca_step_map(&w, v, sv, &per, &len);
    printf("%.17g %.17g %.17g\n", sv[0], sv[1], sv[2]);
    return 0;
  }
  const char *srcdir = getenv("MBD_SRCDIR");
  char model[4096];
  snprintf(model, sizeof model, "%s/models/compass.xml", srcdir && *srcdir ? srcdir : MBD_SRCDIR);
  mbd_err err = {0};
  mbd_model *m = mbd_model_load(model, 0, NULL, &err);
  int used = 0;
  if (!m || mbd_model_codegen(m, MBD_CODEGEN_ON, -1.0, &used, NULL, &err) != MBD_OK || !used) {
    fprintf(stderr, "profile_map: %s: %s\n", model, err.msg);
    mbd_model_free(m);
    return 1;
  }
  mbd_gait_opts o;
  mbd_gait_opts_default(&o);
  o.sim.method = rk4 ? MBD_INTEG_RK4 : MBD_INTEG_DOPRI5;
  o.sim.dt = 1e-3;
  if (!rk4) o.sim.rtol = o.sim.atol = tol;
  mbd_gait *g = mbd_gait_alloc(m, &o, &err);
  mbd_step_info info;
  int rc = g ? MBD_OK : -1;
  for (int i = 0; i < n && rc == MBD_OK; i++) rc = mbd_gait_map(g, v, sv, &info, &err);
  if (rc != MBD_OK) fprintf(stderr, "profile_map: %s\n", err.msg);
  else printf("%.17g %.17g %.17g (reduced modes: %d)\n", sv[0], sv[1], sv[2], m->n_red);
  mbd_gait_free(g);
  mbd_model_free(m);
  return rc == MBD_OK ? 0 : 1;
}
