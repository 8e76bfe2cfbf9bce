/* doc/examples/sweep.c — a parameter sweep with a callback on libmbd's
 * public API: follow the compass walker's fixed point along the slope angle
 * gamma and print, for every point as soon as it is solved, the fixed point,
 * the spectral radius of the step-to-step Jacobian and the verdict.
 *
 *   cc sweep.c $(pkg-config --cflags --libs libmbd) -o sweep
 *   ./sweep /usr/local/share/libmbd/models/compass.xml [from to points]
 *
 * Exit status 0 when every point was solved, 1 when not, 2 on an error. */
#include <libmbd/mbd.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

typedef struct {
  int solved;
} tally;

/* Called by mbd_analysis_sweep after each point; returning non-zero would
 * stop the sweep there. */
static int point(void *ctx, int i, int n, double gamma, int ok, const double *v, const double *re,
                 const double *im, int nv, int stable)
{
  tally *t = ctx;
  double rho = 0;
  for (int k = 0; k < nv; k++) rho = fmax(rho, hypot(re[k], im[k]));
  if (!ok) {
    printf("%2d/%d  gamma %.5f  no fixed point\n", i + 1, n, gamma);
    return 0;
  }
  t->solved++;
  printf("%2d/%d  gamma %.5f  v* = (%.8f, %.8f, %.8f)  max|lambda| %.6f  %s\n", i + 1, n, gamma,
         v[0], v[1], v[2], rho, stable ? "stable" : "unstable");
  return 0;
}

int main(int argc, char **argv)
{
  double from = argc > 3 ? atof(argv[2]) : 0.005, to = argc > 3 ? atof(argv[3]) : 0.015;
  int n = argc > 4 ? atoi(argv[4]) : 5;
  double v[3];
  tally t = {0};
  mbd_err err;
  mbd_model *m = mbd_model_open(argc > 1 ? argv[1] : "models/compass.xml", 0, NULL, &err);
  mbd_analysis *a = m ? mbd_analysis_new(m, &err) : NULL;
  /* the guess at the first value: the model's own section point */
  if (!a || mbd_analysis_nv(a) != 3 || mbd_analysis_initial(a, v, 3, &err) != MBD_OK ||
      mbd_analysis_sweep(a, "gamma", from, to, n, v, 3, point, &t, NULL, &err) != MBD_OK) {
    fprintf(stderr, "sweep: %s\n", a && mbd_analysis_nv(a) != 3 ? "not a compass walker" : err.msg);
    mbd_analysis_free(a);
    mbd_model_close(m);
    return 2;
  }
  printf("%d of %d points solved\n", t.solved, n);
  mbd_analysis_free(a);
  mbd_model_close(m);
  return t.solved == n ? 0 : 1;
}
