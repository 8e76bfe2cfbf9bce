/* tests/test_draw3d.c — the drawing's lateral coordinates (issue 15 item 5:
 * the lateral plots and the view from above read them):
 *   - a planar model's drawing is the three blocks it always was (draw_z
 *     = -1, n_draw = 3 nbody + 3 nc + 2 masses);
 *   - in tests/models/c3d-point-rimless.xml, leaned (phi = 0.2385) and
 *     turned (theta = 0.3172) off the slope at zh = 0.1234, the hub's origin
 *     z is zh and every spoke's foot point z is zh - l cos(a_k + theta)
 *     sin(phi) (Rx(phi) Rz(theta) applied to the spoke (l sin a_k, -l cos
 *     a_k, 0), a_k = 2 pi k / n), its x, y drawing unchanged;
 *   - in tests/models/compass3d-planar.xml the circles' centres are at their
 *     z offsets (+-0.05) from the hip, whose origin is at z = 0. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

static mbd_model *load(const char *rel, mbd_err *err)
{
  char path[4096];
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/%s", src ? src : MBD_SRCDIR, rel);
  return mbd_model_load(path, 0, NULL, err);
}

/* the drawing at q (qd = 0, the default parameters, anchors 0) */
static double *draw_at(const mbd_model *m, const double *q)
{
  double *in = calloc((size_t)m->nin + 1, sizeof *in);
  double *out = calloc((size_t)m->n_draw + 1, sizeof *out);
  double *w = calloc(mbd_tape_work_size(m->tape_draw) + 1, sizeof *w);
  if (!in || !out || !w) {
    free(in), free(out), free(w);
    return NULL;
  }
  memcpy(in, q, (size_t)m->nq * sizeof *q);
  memcpy(in + 2 * m->nq, m->p_default, (size_t)m->np * sizeof *in);
  mbd_tape_eval(m->tape_draw, in, out, w);
  free(in);
  free(w);
  return out;
}

int main(void)
{
  mbd_err err;

  mbd_model *m = load("models/compass.xml", &err);
  tap_ok(m && m->draw_z == -1 && m->n_draw == 3 * m->nbody + 3 * m->nc + 2 * m->n_masses,
         "planar compass: no lateral block (draw_z %d, n_draw %d)", m ? m->draw_z : 0, m ? m->n_draw : 0);
  mbd_model_free(m);

  m = load("tests/models/c3d-point-rimless.xml", &err);
  if (!m) tap_diag("%s", err.msg);
  tap_ok(m && m->draw_z == 3 * m->nbody + 3 * m->nc + 2 * m->n_masses && m->n_draw == m->draw_z + m->nbody + m->nc,
         "spatial rimless wheel: the lateral block after the masses (draw_z %d, n_draw %d)",
         m ? m->draw_z : 0, m ? m->n_draw : 0);
  if (m) {
    double q[5] = {0.4321, 0.9123, 0.1234, 0.2385, 0.3172};
    double l = m->p_default[mbd_model_find_p(m, "l")], n = m->p_default[mbd_model_find_p(m, "n")];
    double *o = draw_at(m, q), ez = 0.0, exy = 0.0;
    tap_ok(o && fabs(o[m->draw_z] - q[2]) < 1e-15, "the hub's origin z is zh (%.17g)", o ? o[m->draw_z] : NAN);
    for (int k = 0; o && k < m->nc; k++) {
      double a = 2 * 3.14159265358979323846 * k / n, th = q[4], ph = q[3];
      double zk = q[2] - l * cos(a + th) * sin(ph);
      double xk = q[0] + l * sin(a + th), yk = q[1] - l * cos(a + th) * cos(ph);
      ez = fmax(ez, fabs(o[m->draw_z + m->nbody + k] - zk));
      exy = fmax(exy, fmax(fabs(o[m->draw_contacts + 3 * k] - xk), fabs(o[m->draw_contacts + 3 * k + 1] - yk)));
    }
    tap_ok(o && ez < 1e-14, "every foot point's z is zh - l cos(a + theta) sin(phi) (max error %.2e)", ez);
    tap_ok(o && exy < 1e-14, "and its x, y drawing is the same point's (max error %.2e)", exy);
    free(o);
  } else {
    tap_ok(0, "hub z");
    tap_ok(0, "foot z");
    tap_ok(0, "foot x, y");
  }
  mbd_model_free(m);

  m = load("tests/models/compass3d-planar.xml", &err);
  if (!m) tap_diag("%s", err.msg);
  if (m && m->draw_z >= 0) {
    double q[4] = {0.37, 0.41, 0.19, -0.23};
    double *o = draw_at(m, q);
    int f1 = mbd_model_find_contact(m, "foot1"), f2 = mbd_model_find_contact(m, "foot2");
    int hip = -1;
    for (int b = 0; b < m->nbody; b++)
      if (m->bodies[b].parent < 0) hip = b;
    tap_ok(o && hip >= 0 && o[m->draw_z + hip] == 0.0, "compass3d-planar: the hip's origin z is 0");
    tap_ok(o && fabs(o[m->draw_z + m->nbody + f1] - 0.05) < 1e-15 && fabs(o[m->draw_z + m->nbody + f2] + 0.05) < 1e-15,
           "the circles' centres are at z = +-0.05 (%.17g, %.17g)", o ? o[m->draw_z + m->nbody + f1] : NAN,
           o ? o[m->draw_z + m->nbody + f2] : NAN);
    tap_ok(o && m->draw_contacts == 3 * m->nbody, "the planar blocks keep their places");
    free(o);
  } else {
    tap_ok(0, "compass3d-planar hip z");
    tap_ok(0, "compass3d-planar circles z");
    tap_ok(0, "compass3d-planar layout");
  }
  mbd_model_free(m);
  return tap_done();
}
