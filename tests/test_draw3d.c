/* tests/test_draw3d.c — the 3D drawing of a spatial model (the outputs of
 * m->tape_draw from m->draw3 on, model.h; what `mbd-run animate` draws in
 * its 3D view): every body's origin and rotation matrix, every contact's
 * shape (centre, world axis, radius, tube) and contact point, every mass's
 * position, against the rotations and contact points written out by hand
 * at states of high entropy; the planar drawing block beside it unchanged;
 * a planar model has no 3D block. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

static const double PI = 3.14159265358979323846;

static const char *path_of(const char *rel, char *buf, size_t size)
{
  const char *src = getenv("MBD_SRCDIR");
  snprintf(buf, size, "%s/%s", src ? src : MBD_SRCDIR, rel);
  return buf;
}

static mbd_model *load(const char *rel, size_t nset, const char *const *set)
{
  char path[4096];
  mbd_err err;
  mbd_model *m = mbd_model_load(path_of(rel, path, sizeof path), nset, set, &err);
  if (!m) tap_diag("%s: %s", rel, err.msg);
  return m;
}

static double param(const mbd_model *m, const char *name) { return m->p_default[mbd_model_find_p(m, name)]; }

/* the drawing at the coordinates (name, value) given (the others 0, rates
 * 0, parameters at their values, anchors 0): out has m->n_draw entries */
static double *draw_at(const mbd_model *m, int n, const char *const *names, const double *vals)
{
  double *in = calloc((size_t)m->nin + 1, sizeof *in);
  double *out = calloc((size_t)m->n_draw + 1, sizeof *out);
  double *work = calloc(mbd_tape_work_size(m->tape_draw) + 1, sizeof *work);
  for (int k = 0; k < n; k++) {
    int j = mbd_model_find_q(m, names[k]);
    if (j < 0) tap_diag("no coordinate %s", names[k]);
    else in[j] = vals[k];
  }
  for (int i = 0; i < m->np; i++) in[2 * m->nq + i] = m->p_default[i];
  mbd_tape_eval(m->tape_draw, in, out, work);
  free(in);
  free(work);
  return out;
}

/* row-major 3 x 3 */
static void mat_mul(const double *a, const double *b, double *c)
{
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double s = 0.0;
      for (int k = 0; k < 3; k++) s += a[3 * i + k] * b[3 * k + j];
      c[3 * i + j] = s;
    }
}

static void rot(int axis, double q, double *R)
{
  double c = cos(q), s = sin(q);
  int i = (axis + 1) % 3, j = (axis + 2) % 3;
  memset(R, 0, 9 * sizeof *R);
  R[4 * axis] = 1.0;
  R[4 * i] = R[4 * j] = c;
  R[3 * j + i] = s;
  R[3 * i + j] = -s;
}

static void mat_vec(const double *R, const double *v, double *o)
{
  for (int i = 0; i < 3; i++) o[i] = R[3 * i] * v[0] + R[3 * i + 1] * v[1] + R[3 * i + 2] * v[2];
}

static double max_diff(const double *a, const double *b, int n)
{
  double e = 0.0;
  for (int i = 0; i < n; i++) e = fmax(e, isfinite(a[i]) && isfinite(b[i]) ? fabs(a[i] - b[i]) : INFINITY);
  return e;
}

/* a leaning, turned, spinning torus: R = Ry(psi) Rx(phi) Rz(th); the
 * contact point p = c - R u/|u| - rho n with a = R e_z, u = n - (n.a) a */
static void disc(void)
{
  static const char *const set[] = {"rho=0.0213"};
  static const char *const qn[] = {"x", "y", "z", "psi", "phi", "th"};
  static const double qv[] = {0.731, 0.2387, -0.419, 0.6173, 0.2891, 2.0417};
  mbd_model *m = load("tests/models/c3d-disc.xml", 1, set);
  if (!tap_ok(m != NULL && m->draw3 >= 0, "c3d-disc.xml: a spatial model has the 3D drawing")) {
    mbd_model_free(m);
    return;
  }
  tap_ok(m->n_draw == m->draw3 + 12 * m->nbody + 11 * m->nc + 3 * m->n_masses &&
             m->draw3 == 3 * m->nbody + 3 * m->nc + 2 * m->n_masses && m->draw3_contacts == m->draw3 + 12 * m->nbody &&
             m->draw3_masses == m->draw3_contacts + 11 * m->nc,
         "c3d-disc.xml: the 3D block follows the planar one (%d outputs, 3D from %d)", m->n_draw, m->draw3);
  double *o = draw_at(m, 6, qn, qv);
  double A[9], B[9], C[9], RA[9], R[9];
  rot(1, qv[3], A);
  rot(0, qv[4], B);
  rot(2, qv[5], C);
  mat_mul(A, B, RA);
  mat_mul(RA, C, R);
  const double *b = o + m->draw3, *c = o + m->draw3_contacts;
  tap_ok(max_diff(b, qv, 3) <= 1e-15, "disc: the body origin is (x, y, z)");
  tap_ok(max_diff(b + 3, R, 9) <= 1e-15, "disc: the body rotation is Ry(psi) Rx(phi) Rz(th) (%.2g)",
         max_diff(b + 3, R, 9));
  double a[3] = {R[2], R[5], R[8]}, Rr = param(m, "R"), rho = param(m, "rho");
  double s = sqrt(1.0 - a[1] * a[1]), p[3];
  for (int i = 0; i < 3; i++) p[i] = qv[i] - Rr * ((i == 1) - a[1] * a[i]) / s - rho * (i == 1);
  tap_ok(max_diff(c, qv, 3) <= 1e-15 && max_diff(c + 3, a, 3) <= 1e-15,
         "disc: the shape's centre is the origin and its axis R e_z = (%.4f, %.4f, %.4f)", a[0], a[1], a[2]);
  tap_ok(c[6] == Rr && c[7] == rho, "disc: radius %g and tube %g", c[6], c[7]);
  tap_ok(max_diff(c + 8, p, 3) <= 1e-14, "disc: the contact point (%.4f, %.4f, %.4f) by hand (%.2g)", p[0], p[1],
         p[2], max_diff(c + 8, p, 3));
  tap_ok(max_diff(c + 8, o + m->draw_contacts, 2) <= 1e-15, "disc: its x, y are the planar drawing's");
  free(o);
  mbd_model_free(m);
}

/* a ball turned by Rz(a) Rx(b) Ry(c): the contact point below the centre */
static void sphere(void)
{
  static const char *const qn[] = {"x", "y", "z", "a", "b", "c"};
  static const double qv[] = {-0.3917, 0.2213, 0.5731, 1.237, -0.4129, 0.8311};
  mbd_model *m = load("tests/models/c3d-sphere.xml", 0, NULL);
  if (!tap_ok(m != NULL && m->draw3 >= 0, "c3d-sphere.xml loads")) {
    mbd_model_free(m);
    return;
  }
  double *o = draw_at(m, 6, qn, qv);
  double A[9], B[9], C[9], RA[9], R[9];
  rot(2, qv[3], A);
  rot(0, qv[4], B);
  rot(1, qv[5], C);
  mat_mul(A, B, RA);
  mat_mul(RA, C, R);
  const double *b = o + m->draw3, *c = o + m->draw3_contacts;
  double Rr = param(m, "R"), p[3] = {qv[0], qv[1] - Rr, qv[2]}, z3[3] = {0, 0, 0};
  tap_ok(max_diff(b, qv, 3) <= 1e-15 && max_diff(b + 3, R, 9) <= 1e-15, "sphere: origin and Rz(a) Rx(b) Ry(c)");
  tap_ok(max_diff(c, qv, 3) <= 1e-15 && max_diff(c + 3, z3, 3) == 0.0 && c[6] == Rr && c[7] == 0.0,
         "sphere: centre, no axis, radius %g, no tube", c[6]);
  tap_ok(max_diff(c + 8, p, 3) <= 1e-15, "sphere: the contact point is c - R n");
  /* the ball's mass at its centre */
  tap_ok(m->n_masses == 1 && max_diff(o + m->draw3_masses, qv, 3) <= 1e-15, "sphere: the mass at the centre");
  free(o);
  mbd_model_free(m);
}

/* the spatial rimless wheel on pins: spoke k's foot o + Rx(phi) Rz(theta)
 * (l sin(2 pi k/n), -l cos(2 pi k/n), 0); a point foot is its own centre */
static void pins(void)
{
  static const char *const qn[] = {"xh", "yh", "zh", "phi", "theta"};
  static const double qv[] = {1.3127, 0.9213, -0.2291, 0.1873, 0.3391};
  mbd_model *m = load("tests/models/c3d-point-rimless.xml", 0, NULL);
  if (!tap_ok(m != NULL && m->draw3 >= 0, "c3d-point-rimless.xml loads")) {
    mbd_model_free(m);
    return;
  }
  double *o = draw_at(m, 5, qn, qv);
  double A[9], B[9], R[9], l = param(m, "l"), n = param(m, "n"), e = 0.0, z = 0.0;
  rot(0, qv[3], A);
  rot(2, qv[4], B);
  mat_mul(A, B, R);
  for (int k = 0; k < m->nc; k++) {
    const double *c = o + m->draw3_contacts + 11 * k;
    double v[3] = {l * sin(2 * PI * k / n), -l * cos(2 * PI * k / n), 0.0}, p[3];
    mat_vec(R, v, p);
    for (int i = 0; i < 3; i++) p[i] += qv[i];
    e = fmax(e, fmax(max_diff(c + 8, p, 3), max_diff(c, p, 3)));
    for (int i = 3; i < 8; i++) z = fmax(z, fabs(c[i]));
  }
  tap_ok(e <= 1e-14 && z == 0.0, "pins: the 8 contact points (and centres) by hand (%.2g), no axis or sizes", e);
  free(o);
  mbd_model_free(m);
}

/* circles in a spatial model (the compass walker in 3D, bodies turning
 * about z): the circle in its body's x-y plane at the centre's z */
static void circles(void)
{
  static const char *const qn[] = {"phi1", "phi2"};
  static const double qv[] = {0.2137, -0.3119};
  mbd_model *m = load("tests/models/compass3d-planar.xml", 0, NULL);
  if (!tap_ok(m != NULL && m->draw3 >= 0, "compass3d-planar.xml loads")) {
    mbd_model_free(m);
    return;
  }
  double *o = draw_at(m, 2, qn, qv);
  double e = 0.0, ez = 0.0, zs[2];
  for (int k = 0; k < m->nc; k++) {
    const double *c = o + m->draw3_contacts + 11 * k, *d = o + m->draw_contacts + 3 * k;
    double p[3] = {c[0], c[1] - d[2], c[2]}, ax[3] = {0, 0, 1};
    e = fmax(e, fmax(max_diff(c, d, 2), max_diff(c + 8, p, 3)));
    e = fmax(e, fabs(c[6] - d[2]) + fabs(c[7]));
    ez = fmax(ez, max_diff(c + 3, ax, 3));
    zs[k < 2 ? k : 1] = c[2];
  }
  tap_ok(m->nc == 2 && e <= 1e-15 && ez <= 1e-15,
         "circles: centre and radius as in the planar drawing, axis e_z, contact point below the centre");
  tap_ok(fabs(zs[0] - 0.05) <= 1e-15 && fabs(zs[1] + 0.05) <= 1e-15,
         "circles: at their centres' z (%.3g, %.3g)", zs[0], zs[1]);
  /* masses: x, y as in the planar drawing */
  double em = 0.0;
  for (int k = 0; k < m->n_masses; k++)
    em = fmax(em, max_diff(o + m->draw3_masses + 3 * k, o + m->draw_masses + 2 * k, 2));
  tap_ok(m->n_masses > 0 && em <= 1e-15, "circles: the masses' x, y are the planar drawing's (%d)", m->n_masses);
  /* a planar body's rotation: Rz(angle) with the planar drawing's angle */
  double eb = 0.0;
  for (int b = 0; b < m->nbody; b++) {
    double Rz[9];
    rot(2, o[3 * b + 2], Rz);
    eb = fmax(eb, fmax(max_diff(o + m->draw3 + 12 * b, o + 3 * b, 2), max_diff(o + m->draw3 + 12 * b + 3, Rz, 9)));
  }
  tap_ok(eb <= 1e-15, "circles: body origins and rotations Rz(th) agree with the planar drawing (%.2g)", eb);
  free(o);
  mbd_model_free(m);
}

/* the bicycle's centres of mass: o + R com in the rear frame (yaw about
 * -y, roll about x, pitch about z) */
static void bicycle(void)
{
  static const char *const qn[] = {"x", "y", "z", "yaw", "roll", "pitch", "steer"};
  static const double qv[] = {2.913, 0.3017, -0.7193, 0.4127, 0.1931, 0.0713, 0.2519};
  mbd_model *m = load("models/bicycle.xml", 0, NULL);
  if (!tap_ok(m != NULL && m->draw3 >= 0, "bicycle.xml loads")) {
    mbd_model_free(m);
    return;
  }
  double *o = draw_at(m, 7, qn, qv);
  double A[9], B[9], C[9], RA[9], R[9];
  rot(1, -qv[3], A);
  rot(0, qv[4], B);
  rot(2, qv[5], C);
  mat_mul(A, B, RA);
  mat_mul(RA, C, R);
  double com[3] = {param(m, "xB"), -param(m, "zB") - param(m, "rR"), 0.0}, p[3];
  mat_vec(R, com, p);
  for (int i = 0; i < 3; i++) p[i] += qv[i];
  int k = 0;
  while (k < m->n_masses && m->mass_body[k] != 0) k++;
  tap_ok(k < m->n_masses && max_diff(o + m->draw3_masses + 3 * k, p, 3) <= 1e-14,
         "bicycle: the rear body's centre of mass (%.4f, %.4f, %.4f)", p[0], p[1], p[2]);
  tap_ok(max_diff(o + m->draw3 + 3, R, 9) <= 1e-15, "bicycle: the rear frame's rotation by hand");
  free(o);
  mbd_model_free(m);
}

/* a stop: drawn at its body's origin */
static void stop(void)
{
  static const char *const qn[] = {"a", "b"};
  static const double qv[] = {0.4413, -0.1127};
  mbd_model *m = load("tests/models/spatial-stop.xml", 0, NULL);
  if (!tap_ok(m != NULL && m->draw3 >= 0 && m->nc == 1, "spatial-stop.xml loads")) {
    mbd_model_free(m);
    return;
  }
  double *o = draw_at(m, 2, qn, qv);
  const double *c = o + m->draw3_contacts, *b = o + m->draw3;
  tap_ok(max_diff(c, b, 3) == 0.0 && max_diff(c + 8, b, 3) == 0.0 && c[6] == 0.0,
         "stop: centre and point at the body origin, radius 0");
  free(o);
  mbd_model_free(m);
}

/* a planar model: no 3D block, the planar drawing as it was */
static void planar(void)
{
  mbd_model *m = load("models/compass.xml", 0, NULL);
  if (!tap_ok(m != NULL, "compass.xml loads")) return;
  tap_ok(m->draw3 == -1 && m->draw3_contacts == -1 && m->draw3_masses == -1 &&
             m->n_draw == 3 * m->nbody + 3 * m->nc + 2 * m->n_masses,
         "a planar model has no 3D drawing (%d outputs)", m->n_draw);
  mbd_model_free(m);
}

int main(void)
{
  disc();
  sphere();
  pins();
  circles();
  bicycle();
  stop();
  planar();
  return tap_done();
}
