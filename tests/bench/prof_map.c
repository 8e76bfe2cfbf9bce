/* tests/bench/prof_map.c — N compass step maps from near Table 2's state, for
 * instruction counts with callgrind (doc/performance.md):
 *
 *   valgrind --tool=callgrind --toggle-collect=mbd_gait_map \
 *     tests/bench/prof_map engine METHOD N [off|on]
 *   valgrind --tool=callgrind --toggle-collect=ca_step_map \
 *     tests/bench/prof_map alone METHOD N
 *
 * METHOD: rk4 (dt = 1e-3), dopri8, dopri12 (rtol = atol = 1e-8, 1e-12).
 * The engine runs models/compass.xml interpreted (off) or with its tapes
 * compiled (on, the default; the cached code when there is some).  One map
 * before the N warms up; the last map's S(v) is printed as bits (%a), so that
 * two builds can be checked to give the same results. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "libmbd/tape/codegen.h"
#include "tests/bench/compass_alone.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

static int usage(void)
{
  fprintf(stderr, "usage: prof_map engine|alone rk4|dopri8|dopri12 N [off|on]\n");
  return 2;
}

int main(int argc, char **argv)
{
  const double v[3] = {0.2015, -1.4052, -1.1205};
  double sv[3] = {0, 0, 0}, tol;
  int method, n, alone;
  if (argc < 4) return usage();
  alone = !strcmp(argv[1], "alone");
  if (!alone && strcmp(argv[1], "engine")) return usage();
  if (!strcmp(argv[2], "rk4")) method = CA_RK4, tol = 0.0;
  else if (!strcmp(argv[2], "dopri8")) method = CA_DOPRI, tol = 1e-8;
  else if (!strcmp(argv[2], "dopri12")) method = CA_DOPRI, tol = 1e-12;
  else return usage();
  n = atoi(argv[3]);
  if (n < 1) return usage();
  if (alone) {
    ca_walker w;
    double per, len;
    ca_init(&w, method, 1e-3, tol);
    for (int i = 0; i <= n; i++)
      if (ca_step_map(&w, v, sv, &per, &len) != CA_COMPLETED) return 1;
  } else {
    const char *srcdir = getenv("MBD_SRCDIR");
    char model[4096];
    mbd_err err = {0};
    mbd_gait_opts go;
    mbd_step_info info;
    int used = 0, on = argc < 5 || strcmp(argv[4], "off");
    snprintf(model, sizeof model, "%s/models/compass.xml", srcdir && *srcdir ? srcdir : MBD_SRCDIR);
    mbd_model *m = mbd_model_load(model, 0, NULL, &err);
    if (!m) {
      fprintf(stderr, "prof_map: %s\n", err.msg);
      return 1;
    }
    if (on && (mbd_model_codegen(m, MBD_CODEGEN_ON, -1.0, &used, NULL, &err) != MBD_OK || !used)) {
      fprintf(stderr, "prof_map: no generated code: %s\n", err.msg);
      return 1;
    }
    mbd_gait_opts_default(&go);
    go.sim.method = method == CA_RK4 ? MBD_INTEG_RK4 : MBD_INTEG_DOPRI5;
    go.sim.dt = 1e-3;
    if (method == CA_DOPRI) go.sim.rtol = go.sim.atol = tol;
    mbd_gait *g = mbd_gait_alloc(m, &go, &err);
    if (!g) {
      fprintf(stderr, "prof_map: %s\n", err.msg);
      return 1;
    }
    for (int i = 0; i <= n; i++)
      if (mbd_gait_map(g, v, sv, &info, &err) != MBD_OK || info.outcome != MBD_OUT_COMPLETED) {
        fprintf(stderr, "prof_map: %s\n", err.msg);
        return 1;
      }
    mbd_gait_free(g);
    mbd_model_free(m);
  }
  printf("%a %a %a\n", sv[0], sv[1], sv[2]);
  return 0;
}
