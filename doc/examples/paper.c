/* doc/examples/paper.c — the analysis of Wisse & Schwab, "First steps in
 * passive dynamic walking" (2005), in one page of C on libmbd's public API:
 * load the compass walker, find the fixed point of the step-to-step map by
 * Newton-Raphson (eq 10) from a rough guess, and print it and the eigenvalues
 * of the Jacobian against the paper (Table 2; 0.65, 0.22 +- 0.30i).
 *
 *   cc paper.c $(pkg-config --cflags --libs libmbd) -o paper
 *   ./paper /usr/local/share/libmbd/models/compass.xml [gamma=0.01 ...]
 *
 * Exit status 0 when the numbers agree with the paper to the digits it
 * prints, 1 when not, 2 on an error. */
#include <libmbd/mbd.h>
#include <math.h>
#include <stdio.h>

int main(int argc, char **argv)
{
  static const double table2[3] = {0.2015, -1.4052, -1.1205};   /* phi1, phi1', phi2' */
  static const double paper_re[3] = {0.65, 0.22, 0.22}, paper_im[3] = {0, 0.30, -0.30};
  double v[3] = {0.15, -1.0, -1.0}, re[3], im[3];
  char name[64];
  mbd_fixedpoint_info fp;
  mbd_err err;
  int agree = 1;
  mbd_model *m = mbd_model_open(argc > 1 ? argv[1] : "models/compass.xml", (size_t)(argc > 2 ? argc - 2 : 0),
                                (const char *const *)argv + 2, &err);
  mbd_analysis *a = m ? mbd_analysis_new(m, &err) : NULL;
  if (!a || mbd_analysis_nv(a) != 3 ||
      mbd_analysis_fixedpoint(a, v, 3, NULL, re, im, &fp, &err) != MBD_OK) {
    fprintf(stderr, "paper: %s\n", a && mbd_analysis_nv(a) != 3 ? "not a compass walker" : err.msg);
    mbd_analysis_free(a);
    mbd_model_close(m);
    return 2;
  }
  printf("%s: fixed point after %d Newton iterations, |S(v) - v| = %.1e\n", mbd_model_name(m),
         fp.iterations, fp.residual);
  for (int i = 0; i < 3; i++) {
    mbd_model_name_of(m, MBD_SECTION, i, name, sizeof name);
    int same = fabs(v[i] - table2[i]) <= 0.00005;
    printf("  %-6s = %10.6f   Table 2: %7.4f  %s\n", name, v[i], table2[i], same ? "agrees" : "DIFFERS");
    agree &= same;
  }
  printf("eigenvalues of the Jacobian (the paper: 0.65, 0.22 + 0.30i, 0.22 - 0.30i):\n");
  for (int i = 0; i < 3; i++) {
    int same = fabs(re[i] - paper_re[i]) <= 0.005 && fabs(im[i] - paper_im[i]) <= 0.005;
    printf("  %9.6f %+9.6fi   |lambda| = %.6f  %s\n", re[i], im[i], hypot(re[i], im[i]),
           same ? "agrees" : "DIFFERS");
    agree &= same;
  }
  printf("step period %.6f s, step length %.6f m: %s\n", fp.period, fp.length,
         fp.stable ? "stable (every |lambda| < 1)" : "unstable");
  mbd_analysis_free(a);
  mbd_model_close(m);
  return agree && fp.stable ? 0 : 1;
}
