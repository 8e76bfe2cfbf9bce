/* tests/bench/compass_alone_main.c — the stand-alone compass walker as a
 * program (libm only; no libmbd): the whole-process yardstick of
 * `mbd-run fixedpoint models/compass.xml` (tests/bench/bench_alone.c).
 *
 *   compass-alone fixedpoint [rk4|dopri TOL]   Newton from {0.15, -1, -1}
 *   compass-alone basin [N]                    N × N cells, dopri 1e-8
 * The fixed point uses RK4 dt = 1e-3 (the model's default integrator) and
 * a forward-difference Jacobian; it prints v*, the eigenvalues and the
 * iterations.  The basin slice is the one of bench_basin (φ1 ∈ [0.1, 0.3] ×
 * φ̇1 ∈ [−2, −0.8], φ̇2 = φ̇2*, at most 30 maps, tolerance 1e-6). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tests/bench/compass_alone.h"

int main(int argc, char **argv)
{
  ca_walker w;
  double v[3] = {0.15, -1.0, -1.0}, J[9], re[3], im[3];
  int it;
  if (argc >= 2 && !strcmp(argv[1], "fixedpoint")) {
    if (argc >= 4 && !strcmp(argv[2], "dopri")) ca_init(&w, CA_DOPRI, 0.0, atof(argv[3]));
    else ca_init(&w, CA_RK4, 1e-3, 0.0);
    if (ca_fixedpoint(&w, v, 1e-12, 30, J, re, im, &it)) {
      fprintf(stderr, "compass-alone: the fixed-point search does not converge\n");
      return 1;
    }
    printf("fixed point (%d iterations): phi1 = %.12f, phi1' = %.12f, phi2' = %.12f\n", it, v[0],
           v[1], v[2]);
    for (int i = 0; i < 3; i++)
      printf("eigenvalue %d: %.10f %+.10fi  |%.10f|\n", i + 1, re[i], im[i], hypot(re[i], im[i]));
    return 0;
  }
  if (argc >= 2 && !strcmp(argv[1], "basin")) {
    int n = argc >= 3 ? atoi(argv[2]) : 100;
    long count[6] = {0}, maps = 0;
    if (n < 1) n = 100;
    ca_init(&w, CA_RK4, 1e-3, 0.0);
    if (ca_fixedpoint(&w, v, 1e-12, 30, J, re, im, &it)) return 1;
    ca_init(&w, CA_DOPRI, 0.0, 1e-8);
    for (int j = 0; j < n; j++)
      for (int i = 0; i < n; i++) {
        double v0[3] = {0.1 + (i + 0.5) * 0.2 / n, -2.0 + (j + 0.5) * 1.2 / n, v[2]};
        int ns, c = ca_basin_cell(&w, v0, v, 30, 1e-6, &ns);
        count[c]++;
        maps += ns;
      }
    printf("converged %ld fell %ld other-cycle %ld undecided %ld error %ld; %ld maps\n",
           count[CA_B_CONVERGED], count[CA_B_FELL], count[CA_B_OTHER_CYCLE],
           count[CA_B_UNDECIDED], count[CA_B_ERROR], maps);
    return 0;
  }
  fprintf(stderr, "usage: compass-alone fixedpoint [rk4|dopri TOL] | basin [N]\n");
  return 2;
}
