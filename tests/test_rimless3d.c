/* tests/test_rimless3d.c — the rimless spoked wheel in 3D (issue 15 item 4),
 * models/rimless3d.xml: the hub free in space (xh, yh, zh, heading psi,
 * lean phi, the wheel's rotation theta), n point-foot spokes, the section
 * just after a strike with the spokes relabelled by the completion.
 *   - upright downhill rolling is the planar wheel's closed form: theta'*
 *     (1e-10), the sagittal multiplier eta^2 (1e-10; the theta' row and
 *     column decoupled from the lateral ones), the period (the pendulum's
 *     quadrature, 1e-10) and step length 2 l sin(pi/n);
 *   - with RK4 the same as models/rimless.xml at J = C, to 1e-10;
 *   - the exact Jacobian (5 x 5) = Richardson central differences of the map;
 *   - the fixed points form a family (the heading): I - J has rank 4, one
 *     eigenvalue is 1; Newton from a guess off the upright plane converges
 *     (the minimum-norm step) to a member of the family that rolls at
 *     another heading, a fixed point (it used to stop: I - J singular);
 *   - the verdict looks at the other eigenvalues: n = 12 is laterally
 *     stable at gamma = 0.2 and unstable at gamma = 0.05;
 *   - a spoke count outside 3..16 is refused by the model's 'bad-n' failure;
 *   - mbd_gait_family on a synthetic rank-2 I - J: the minimum-norm step. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

static mbd_model *load(const char *rel, size_t n_set, const char *const *set, mbd_err *err)
{
  char path[4096];
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/%s", src ? src : MBD_SRCDIR, rel);
  return mbd_model_load(path, n_set, set, err);
}

/* a parameter of the model (C is derived in the file: the tests set it) */
static double param(const mbd_model *m, const char *name)
{
  int i = mbd_model_find_p(m, name);
  return i >= 0 ? m->p_default[i] : NAN;
}

/* the planar closed form (doc/models.md, rimless.xml): theta'* just after
 * a strike, eta, and the period: the stance is the pendulum about the foot,
 * (1/2) I0 w^2 + M g l cos(psi + gamma) = const, psi from -alpha to alpha */
typedef struct {
  double thd, eta, period, alpha;
} closed;

static closed closed_form(const mbd_model *m)
{
  closed c;
  double M = param(m, "M"), C = param(m, "C"), l = param(m, "l"), g = param(m, "g"), gam = param(m, "gamma");
  double al = acos(-1.0) / param(m, "n"), I0 = M * l * l + C;
  c.alpha = al;
  c.eta = (M * l * l * cos(2 * al) + C) / I0;
  double K = 4 * M * g * l * sin(al) * sin(gam) / I0, w0 = c.eta * sqrt(K / (1 - c.eta * c.eta));
  c.thd = -w0;
  /* T = int_{-alpha}^{alpha} dpsi / w(psi), composite Simpson (smooth integrand) */
  int N = 4000;
  double h = 2 * al / N, s = 0.0;
  for (int i = 0; i <= N; i++) {
    double p = -al + i * h;
    double w = sqrt(w0 * w0 + 2 * M * g * l / I0 * (cos(gam - al) - cos(p + gam)));
    s += (i == 0 || i == N ? 1.0 : i % 2 ? 4.0 : 2.0) / w;
  }
  c.period = s * h / 3.0;
  return c;
}

static mbd_gait *gait_of(const mbd_model *m, int dopri, mbd_err *err)
{
  mbd_gait_opts go;
  mbd_gait_opts_default(&go);
  if (dopri) {
    go.sim.method = MBD_INTEG_DOPRI5;
    go.sim.rtol = go.sim.atol = 1e-13;
  }
  return mbd_gait_alloc(m, &go, err);
}

enum { PSI, PHI, THD, PSID, PHID, NV };

static void upright(void)
{
  mbd_err err;
  const char *set[] = {"C=1/3"};   /* the default, as a parameter of its own */
  mbd_model *m = load("models/rimless3d.xml", 1, set, &err);
  if (!tap_ok(m != NULL, "rimless3d.xml loads%s%s", m ? "" : ": ", m ? "" : err.msg)) return;
  mbd_gait *g = gait_of(m, 1, &err);
  tap_ok(g && mbd_gait_nv(g) == NV, "5 section variables: psi phi theta' psi' phi'");
  closed c = closed_form(m);
  double v[NV];
  mbd_fp_result r;
  int ok = g && mbd_gait_initial_v(g, v, &err) == MBD_OK && mbd_gait_fixedpoint(g, v, &r, NULL, NULL, &err) == MBD_OK &&
           r.converged && r.fixed;
  if (!ok) tap_diag("%s", err.msg);
  double lat = 0.0;
  for (int i = 0; ok && i < NV; i++)
    if (i != THD) lat = fmax(lat, fabs(v[i]));
  tap_ok(ok && fabs(v[THD] - c.thd) <= 1e-10 * fabs(c.thd) && lat <= 1e-12,
         "upright rolling: theta'* = %.13g, the closed form %.13g (|lateral| %.1e)", v[THD], c.thd, lat);
  tap_ok(ok && fabs(r.info.period - c.period) <= 1e-10 * c.period &&
             fabs(r.info.length - 2 * param(m, "l") * sin(c.alpha)) <= 1e-12,
         "period %.13g s = the pendulum's quadrature %.13g s; step length %.15g = 2 l sin(pi/n)", r.info.period,
         c.period, r.info.length);
  double cross = 0.0;
  for (int i = 0; ok && i < NV; i++)
    if (i != THD) cross = fmax(cross, fmax(fabs(r.J[THD + i * NV]), fabs(r.J[i + THD * NV])));
  int sag = -1;
  for (int i = 0; ok && i < NV; i++)
    if (r.im[i] == 0.0 && fabs(r.re[i] - c.eta * c.eta) <= 1e-10) sag = i;
  tap_ok(ok && fabs(r.J[THD + THD * NV] - c.eta * c.eta) <= 1e-10 && cross <= 1e-12 && sag >= 0,
         "the sagittal multiplier dtheta'/dtheta' = %.13g = eta^2 = %.13g, an eigenvalue; decoupled from the "
         "lateral variables (%.1e)",
         ok ? r.J[THD + THD * NV] : NAN, c.eta * c.eta, cross);
  int one = -1;
  for (int i = 0; ok && i < NV; i++)
    if (r.im[i] == 0.0 && fabs(r.re[i] - 1.0) <= 1e-10) one = i;
  tap_ok(ok && r.family == 1 && one >= 0,
         "a family of fixed points: I - J has rank 4 (family %d), an eigenvalue %.13g is 1 (the heading)",
         ok ? r.family : -1, one >= 0 ? r.re[one] : NAN);

  /* the exact Jacobian against Richardson central differences of the map */
  double Jx[NV * NV], ref[NV * NV], sv[NV], worst = 0.0, scale = 0.0;
  ok = ok && mbd_gait_jacobian(g, v, NULL, Jx, &err) == MBD_OK;
  for (int j = 0; ok && j < NV; j++) {
    double D[3][NV];
    for (int k = 0; ok && k < 3; k++) {
      double h = 1e-3 / (1 << k), a[NV], b[NV], sa[NV], sb[NV];
      mbd_step_info info;
      memcpy(a, v, sizeof a);
      memcpy(b, v, sizeof b);
      a[j] += h;
      b[j] -= h;
      ok = mbd_gait_map(g, a, sa, &info, &err) == MBD_OK && info.outcome == MBD_OUT_COMPLETED &&
           mbd_gait_map(g, b, sb, &info, &err) == MBD_OK && info.outcome == MBD_OUT_COMPLETED;
      for (int i = 0; i < NV; i++) D[k][i] = (sa[i] - sb[i]) / (2 * h);
    }
    for (int i = 0; ok && i < NV; i++) {
      double r1 = (4 * D[1][i] - D[0][i]) / 3, r2 = (4 * D[2][i] - D[1][i]) / 3;
      ref[i + j * NV] = (16 * r2 - r1) / 15;
      worst = fmax(worst, fabs(ref[i + j * NV] - Jx[i + j * NV]));
      scale = fmax(scale, fabs(ref[i + j * NV]));
    }
  }
  (void)sv;
  if (!ok) tap_diag("%s", err.msg);
  tap_ok(ok && scale > 1.0 && worst <= 1e-7 * scale,
         "the exact 5x5 Jacobian = Richardson central differences of the step map: %.2e of %.3g", worst, scale);

  /* off the upright plane: Newton reaches another member of the family */
  double w[NV] = {0.02, 0.003, v[THD] + 0.01, 0.01, -0.004};
  mbd_fp_result rf;
  int rc = mbd_gait_fixedpoint(g, w, &rf, NULL, NULL, &err);
  if (rc != MBD_OK) tap_diag("%s", err.msg);
  tap_ok(rc == MBD_OK && rf.converged && rf.fixed && rf.residual <= 1e-10 && fabs(w[PSI]) > 1e-3 &&
             rf.family == 1,
         "Newton from (0.02, 0.003, ..) converges on the family: heading psi* = %.10g, lean phi* = %.3e, "
         "theta'* = %.10g, |S(v) - v| = %.1e",
         w[PSI], w[PHI], w[THD], rc == MBD_OK ? rf.residual : NAN);
  mbd_gait_free(g);
  mbd_model_free(m);
}

/* with the default RK4 the 3D wheel is the planar model at J = C */
static void planar(void)
{
  mbd_err err;
  const char *set3[] = {"C=0.4137"}, *set2[] = {"J=0.4137"};
  mbd_model *m3 = load("models/rimless3d.xml", 1, set3, &err);
  mbd_model *m2 = m3 ? load("models/rimless.xml", 1, set2, &err) : NULL;
  if (!tap_ok(m3 && m2, "rimless3d.xml (C = 0.4137) and rimless.xml (J = 0.4137) load%s%s", m2 ? "" : ": ",
              m2 ? "" : err.msg)) {
    mbd_model_free(m3);
    return;
  }
  mbd_gait *g3 = gait_of(m3, 0, &err), *g2 = g3 ? gait_of(m2, 0, &err) : NULL;
  double v3[NV], v2[1];
  mbd_fp_result r3, r2;
  int ok = g2 && mbd_gait_initial_v(g3, v3, &err) == MBD_OK && mbd_gait_initial_v(g2, v2, &err) == MBD_OK &&
           mbd_gait_fixedpoint(g3, v3, &r3, NULL, NULL, &err) == MBD_OK &&
           mbd_gait_fixedpoint(g2, v2, &r2, NULL, NULL, &err) == MBD_OK;
  if (!ok) tap_diag("%s", err.msg);
  tap_ok(ok && fabs(v3[THD] - v2[0]) <= 1e-10 * fabs(v2[0]) &&
             fabs(r3.info.period - r2.info.period) <= 1e-10 * r2.info.period &&
             fabs(r3.J[THD + THD * NV] - r2.J[0]) <= 1e-10,
         "RK4: theta'* %.13g, period %.13g, multiplier %.13g = the planar model's %.13g, %.13g, %.13g",
         ok ? v3[THD] : NAN, ok ? r3.info.period : NAN, ok ? r3.J[THD + THD * NV] : NAN, ok ? v2[0] : NAN,
         ok ? r2.info.period : NAN, ok ? r2.J[0] : NAN);
  mbd_gait_free(g3);
  mbd_gait_free(g2);
  mbd_model_free(m3);
  mbd_model_free(m2);
}

/* the lateral verdict on the family: the eigenvalues but the heading's */
static void lateral(const char *gamma, int want_stable)
{
  mbd_err err;
  char sg[64];
  snprintf(sg, sizeof sg, "gamma=%s", gamma);
  const char *set[] = {"n=12", sg, "C=1/3"};
  mbd_model *m = load("models/rimless3d.xml", 3, set, &err);
  mbd_gait *g = m ? gait_of(m, 0, &err) : NULL;
  double v[NV];
  mbd_fp_result r;
  int ok = g && mbd_gait_initial_v(g, v, &err) == MBD_OK && mbd_gait_fixedpoint(g, v, &r, NULL, NULL, &err) == MBD_OK &&
           r.fixed;
  if (!ok) tap_diag("%s", err.msg);
  closed c = m ? closed_form(m) : (closed){0};
  tap_ok(ok && r.family == 1 && r.stable == want_stable && (r.max_abs_transverse < 1.0) == want_stable &&
             (want_stable ? fabs(r.max_abs - 1.0) <= 1e-10 : r.max_abs > 1.0) &&
             fabs(v[THD] - c.thd) <= 1e-8 * fabs(c.thd),
         "n = 12, gamma = %s: theta'* = %.10g (closed form %.10g); the other eigenvalues have max |lambda| = %.6f: %s",
         gamma, ok ? v[THD] : NAN, c.thd, ok ? r.max_abs_transverse : NAN,
         want_stable ? "stable (neutral only along the family)" : "unstable");
  mbd_gait_free(g);
  mbd_model_free(m);
}

static void bad_n(void)
{
  mbd_err err;
  const char *set[] = {"n=17"};
  mbd_model *m = load("models/rimless3d.xml", 1, set, &err);
  mbd_gait *g = m ? gait_of(m, 0, &err) : NULL;
  double v[NV] = {0, 0, -1.2, 0, 0}, sv[NV];
  mbd_step_info info;
  int rc = g ? mbd_gait_map(g, v, sv, &info, &err) : -1;
  int f = m ? info.fail : -1;
  tap_ok(g && rc == MBD_OK && info.outcome == MBD_OUT_FAIL && f >= 0 && strcmp(m->fail_names[f], "bad-n") == 0 &&
             info.t_fail == 0.0,
         "n = 17 (more spokes than the file has) ends at t = 0 in the failure '%s'",
         g && f >= 0 && f < m->n_fails ? m->fail_names[f] : "?");
  mbd_gait_free(g);
  mbd_model_free(m);
}

/* mbd_gait_family on a synthetic map: I - J = Q diag(2.385, 0.617, 0) Q^T
 * with a rotation Q; r in its range: the minimum-norm solution is
 * Q diag(1/2.385, 1/0.617, 0) Q^T r (no component along the null vector);
 * a full-rank I - J has family 0 */
static void family_unit(void)
{
  double c1 = cos(0.73), s1 = sin(0.73), c2 = cos(-1.21), s2 = sin(-1.21);
  /* Q = Rz(0.73) Rx(-1.21), columns q_k */
  double Q[9] = {c1, s1, 0, -s1 * c2, c1 * c2, s2, s1 * s2, -c1 * s2, c2};
  double sig[3] = {2.385, 0.617, 0.0}, J[9], J2[9], r[3], dv[3], want[3];
  for (int j = 0; j < 3; j++)
    for (int i = 0; i < 3; i++) {
      double a = 0.0, a2 = 0.0;
      for (int k = 0; k < 3; k++) {
        a += Q[i + 3 * k] * sig[k] * Q[j + 3 * k];
        a2 += Q[i + 3 * k] * (k == 2 ? 0.0421 : sig[k]) * Q[j + 3 * k];
      }
      J[i + 3 * j] = (i == j) - a;
      J2[i + 3 * j] = (i == j) - a2;
    }
  double y[3] = {0.31, -0.47, 0.0};   /* r = Q y, in the range */
  for (int i = 0; i < 3; i++) {
    r[i] = want[i] = 0.0;
    for (int k = 0; k < 3; k++) {
      r[i] += Q[i + 3 * k] * y[k];
      if (k < 2) want[i] += Q[i + 3 * k] * y[k] / sig[k];
    }
  }
  int f = mbd_gait_family(3, J, r, dv), f2 = mbd_gait_family(3, J2, NULL, NULL);
  double e = 0.0, null = 0.0;
  for (int i = 0; i < 3; i++) {
    e = fmax(e, fabs(dv[i] - want[i]));
    null += dv[i] * Q[i + 6];
  }
  tap_ok(f == 1 && f2 == 0 && e <= 1e-14 && fabs(null) <= 1e-14,
         "mbd_gait_family: rank 2 of 3 (family %d; full rank: %d), the minimum-norm step to %.1e, nothing along "
         "the null vector (%.1e)",
         f, f2, e, null);
}

int main(void)
{
  /* compared digit for digit with the planar / frictionless model's full
   * equations (the reduced ones, the default, differ at the integration
   * error; friction needs keep the full equations anyway) */
  setenv("MBD_REDUCE", "0", 1);
  family_unit();
  upright();
  planar();
  lateral("0.2", 1);
  lateral("0.05", 0);
  bad_n();
  return tap_done();
}
