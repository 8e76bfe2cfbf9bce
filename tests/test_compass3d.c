/* tests/test_compass3d.c — mirrored Poincaré sections (<section negate>) and
 * models/compass3d.xml, the paper's round-foot walker in space (issue 15
 * items 1 and 2).
 *
 *   - negate: the relabelling of a point-foot model swaps, then negates the
 *     named coordinates and rates by the new labels and every lateral anchor
 *     (a_z), not the others; the errors (unknown name, a rate, a contact,
 *     a name twice) name the file and line;
 *   - compass3d.xml with b = 0 and a planar state: the fixed point is
 *     models/compass.xml's (1e-10), the lateral section variables are 0, the
 *     exact Jacobian is block diagonal with the planar Jacobian as its
 *     sagittal block (so the sagittal eigenvalues are the planar ones); the
 *     lateral ones are reported;
 *   - b > 0, by continuation in b from the planar gait: a fixed point with
 *     lateral sway (residual), whose exact Jacobian with the mirror equals
 *     Richardson central differences of the map;
 *   - the two-step map without mirroring (map_steps = 2) against the
 *     one-step map with it: S2(v) = S1(S1(v)) away from the fixed point, the
 *     same fixed point (Newton on S2 from a perturbed start), J2 = J1² and
 *     eig(J2) = eig(J1)², the squared spectral radius. */
#include <complex.h>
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

static mbd_model *compile_str(const char *xml, mbd_err *err)
{
  mbd_spec *s = mbd_xml_load_memory(xml, strlen(xml), "mem.xml", err);
  if (!s) return NULL;
  mbd_model *m = mbd_compile(s, err);
  mbd_spec_free(s);
  return m;
}

/* ------------------------------------------------- the mirror itself */

/* two pins on a free body (its own coordinates named so that a swap and a
 * negate can be told apart); SECTION_ATTRS goes into <section> */
static const char *pins_fmt =
  "<model name=\"pins\"><param name=\"g\" value=\"9.81\"/>"
  "<world gravity=\"g\" slope=\"0.013\" dim=\"3\"/>"
  "<body name=\"hub\">"
  " <joint name=\"x\" type=\"slide\" axis=\"1 0 0\"/><joint name=\"y\" type=\"slide\" axis=\"0 1 0\"/>"
  " <joint name=\"z\" type=\"slide\" axis=\"0 0 1\"/><joint name=\"yaw\" type=\"hinge\" axis=\"0 1 0\"/>"
  " <joint name=\"roll\" type=\"hinge\" axis=\"1 0 0\"/>"
  " <inertial mass=\"1.3\" inertia=\"0.031 0.027 0.019\" com=\"0 0.4 0\"/>"
  " <body name=\"l1\"><joint name=\"p1\" type=\"hinge\" axis=\"0 0 1\"/>"
  "  <inertial mass=\"0.7\" inertia=\"0.011 0.002 0.01\" com=\"0 -0.2 0.05\"/>"
  "  <contact name=\"f1\" shape=\"point\" center=\"0 -0.4 0.05\"/></body>"
  " <body name=\"l2\"><joint name=\"p2\" type=\"hinge\" axis=\"0 0 1\"/>"
  "  <inertial mass=\"0.7\" inertia=\"0.011 0.002 0.01\" com=\"0 -0.2 -0.05\"/>"
  "  <contact name=\"f2\" shape=\"point\" center=\"0 -0.4 -0.05\"/></body>"
  "</body>"
  "<section after=\"f2\" independent=\"p1 p1'\" %s>\n"
  " <swap a=\"p1\" b=\"p2\"/><swap a=\"f1\" b=\"f2\"/></section>"
  "<initial active=\"f1\"/></model>";

static mbd_model *pins(const char *attrs, mbd_err *err)
{
  char xml[4096];
  snprintf(xml, sizeof xml, pins_fmt, attrs);
  return compile_str(xml, err);
}

static void mirror_relabel(void)
{
  mbd_err err;
  mbd_model *m = pins("negate=\"z yaw p1\"", &err);
  if (!tap_ok(m != NULL, "a point-foot model with negate=\"z yaw p1\" compiles%s%s", m ? "" : ": ",
              m ? "" : err.msg))
    return;
  mbd_data *d = mbd_data_alloc(m, &err);
  int nq = m->nq;
  double q0[16], qd0[16], a0[8];
  for (int i = 0; i < nq; i++) {
    q0[i] = d->q[i] = 0.137 * (i + 1) - 0.291;
    qd0[i] = d->qd[i] = -0.413 * (i + 2) + 0.777;
  }
  for (int k = 0; k < m->n_anchor; k++) a0[k] = d->anchor[k] = 0.0317 * (k + 3) + 0.05 * k * k;
  d->active[0] = 1;
  d->active[1] = 0;
  mbd_section_relabel(m, d);
  int x = mbd_model_find_q(m, "x"), z = mbd_model_find_q(m, "z"), yaw = mbd_model_find_q(m, "yaw");
  int roll = mbd_model_find_q(m, "roll"), p1 = mbd_model_find_q(m, "p1"), p2 = mbd_model_find_q(m, "p2");
  const mbd_contact *c1 = &m->contacts[0], *c2 = &m->contacts[1];
  tap_ok(d->q[x] == q0[x] && d->qd[x] == qd0[x] && d->q[roll] == q0[roll] && d->qd[roll] == qd0[roll],
         "coordinates not named keep their values and rates (x, roll)");
  tap_ok(d->q[z] == -q0[z] && d->qd[z] == -qd0[z] && d->q[yaw] == -q0[yaw] && d->qd[yaw] == -qd0[yaw],
         "negated coordinates change sign with their rates (z, yaw)");
  tap_ok(d->q[p1] == -q0[p2] && d->qd[p1] == -qd0[p2] && d->q[p2] == q0[p1] && d->qd[p2] == qd0[p1],
         "negate applies after the swaps, by the new labels: p1 <- -p2, p2 <- p1");
  tap_ok(d->anchor[c1->anchor0] == a0[c2->anchor0] && d->anchor[c2->anchor0] == a0[c1->anchor0] &&
             d->anchor[c1->anchor0 + 1] == -a0[c2->anchor0 + 1] &&
             d->anchor[c2->anchor0 + 1] == -a0[c1->anchor0 + 1],
         "the pins' anchors are swapped, the lateral ones (a_z) reflected: %g %g %g %g", d->anchor[0],
         d->anchor[1], d->anchor[2], d->anchor[3]);
  tap_ok(d->active[0] == 0 && d->active[1] == 1, "the enforced flags are swapped");
  mbd_data_free(d);
  mbd_model_free(m);

  /* without negate the relabelling is the swaps alone (the planar walkers) */
  m = pins("", &err);
  d = m ? mbd_data_alloc(m, &err) : NULL;
  if (tap_ok(d != NULL, "the same model without negate")) {
    for (int k = 0; k < m->n_anchor; k++) a0[k] = d->anchor[k] = 0.0317 * (k + 3);
    d->q[mbd_model_find_q(m, "z")] = 0.25;
    mbd_section_relabel(m, d);
    tap_ok(m->section.n_negate == 0 && d->q[mbd_model_find_q(m, "z")] == 0.25 &&
               d->anchor[m->contacts[0].anchor0 + 1] == a0[m->contacts[1].anchor0 + 1],
           "no mirror: z and the lateral anchors keep their signs");
  }
  mbd_data_free(d);
  mbd_model_free(m);

  static const struct {
    const char *attrs, *msg;
  } bad[] = {
    {"negate=\"z zz\"", "mem.xml:1: element section: negate: unknown coordinate 'zz'"},
    {"negate=\"z yaw z\"", "mem.xml:1: element section: negate: coordinate 'z' listed twice"},
    {"negate=\"z'\"", "mem.xml:1: element section: negate: 'z'' is a rate; name the coordinate 'z'"},
    {"negate=\"f1\"", "mem.xml:1: element section: negate: unknown coordinate 'f1' (a contact"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    m = pins(bad[i].attrs, &err);
    tap_ok(!m && err.code == MBD_ENAME && strstr(err.msg, bad[i].msg), "%s is refused: %s", bad[i].attrs,
           m ? "(compiled)" : err.msg);
    mbd_model_free(m);
  }
}

/* ------------------------------------------------------ compass3d.xml */

static double maxabs(int n, const double *a)
{
  double s = 0.0;
  for (int i = 0; i < n; i++) s = fmax(s, fabs(a[i]));
  return s;
}

/* the index of state name in the section's independent variables */
static int indep(const mbd_model *m, const char *name)
{
  int k = mbd_model_find_state(m, name);
  for (int i = 0; i < m->section.n_indep; i++)
    if (m->section.indep[i] == k) return i;
  return -1;
}

static const char *sag[3] = {"phi1", "phi1'", "phi2'"};
static const char *lat[4] = {"yaw", "roll", "yaw'", "roll'"};

static void planar_limit(void)
{
  mbd_err err;
  mbd_model *m3 = load("models/compass3d.xml", &err), *m2 = load("models/compass.xml", &err);
  if (!tap_ok(m3 && m2, "compass3d.xml and compass.xml load%s%s", m3 && m2 ? "" : ": ", m3 && m2 ? "" : err.msg))
    goto done0;
  mbd_gait_opts go;
  mbd_gait_opts_default(&go);
  mbd_gait *g3 = mbd_gait_alloc(m3, &go, &err), *g2 = mbd_gait_alloc(m2, &go, &err);
  static mbd_fp_result r3, r2;
  double v3[16], v2[16];
  memcpy(v3, m3->section.guess, 7 * sizeof(double));
  memcpy(v2, m2->section.guess, 3 * sizeof(double));
  int ok = g3 && g2 && m3->section.n_indep == 7 && m3->p_default[mbd_model_find_p(m3, "b")] == 0.0 &&
           mbd_gait_fixedpoint(g3, v3, &r3, NULL, NULL, &err) == MBD_OK && r3.fixed &&
           mbd_gait_fixedpoint(g2, v2, &r2, NULL, NULL, &err) == MBD_OK && r2.fixed;
  if (!tap_ok(ok, "b = 0: both fixed points found from the models' guesses%s%s", ok ? "" : ": ", ok ? "" : err.msg))
    goto done;
  double e = 0.0;
  for (int i = 0; i < 3; i++) e = fmax(e, fabs(v3[indep(m3, sag[i])] - v2[i]));
  tap_ok(e <= 1e-10, "b = 0: the sagittal fixed point is compass.xml's: max diff %.3g (phi1 %.12f)", e, v3[0]);
  e = 0.0;
  for (int i = 0; i < 4; i++) e = fmax(e, fabs(v3[indep(m3, lat[i])]));
  tap_ok(e <= 1e-12, "b = 0: the lateral section variables stay 0 (max %.3g)", e);
  /* the exact Jacobian: sagittal block = the planar Jacobian, no coupling */
  double Js = 0.0, Jc = 0.0;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      Js = fmax(Js, fabs(r3.J[indep(m3, sag[i]) + 7 * indep(m3, sag[j])] - r2.J[i + 3 * j]));
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 4; j++)
      Jc = fmax(Jc, fmax(fabs(r3.J[indep(m3, sag[i]) + 7 * indep(m3, lat[j])]),
                         fabs(r3.J[indep(m3, lat[j]) + 7 * indep(m3, sag[i])])));
  tap_ok(Js <= 1e-9 && Jc <= 1e-10,
         "b = 0: the exact Jacobian's sagittal block is the planar one (%.2g) and it does not couple to the lateral "
         "block (%.2g)", Js, Jc);
  /* the sagittal eigenvalues are among the 3D ones */
  double ee = 0.0;
  for (int i = 0; i < 3; i++) {
    double best = INFINITY;
    for (int j = 0; j < 7; j++) best = fmin(best, cabs((r3.re[j] + I * r3.im[j]) - (r2.re[i] + I * r2.im[i])));
    ee = fmax(ee, best);
  }
  tap_ok(ee <= 1e-9, "b = 0: the planar eigenvalues are eigenvalues of the 3D map (%.2g)", ee);
  /* the lateral block's eigenvalues, reported */
  double L[16], lre[4], lim[4];
  for (int i = 0; i < 4; i++)
    for (int j = 0; j < 4; j++) L[i + 4 * j] = r3.J[indep(m3, lat[i]) + 7 * indep(m3, lat[j])];
  ok = mbd_eig(4, L, lre, lim, NULL, &err) == MBD_OK;
  double lmax = 0.0;
  for (int i = 0; ok && i < 4; i++) {
    tap_diag("b = 0 lateral multiplier %+.9f %+.9fi  |%.9f|", lre[i], lim[i], hypot(lre[i], lim[i]));
    lmax = fmax(lmax, hypot(lre[i], lim[i]));
  }
  tap_ok(ok && lmax > 1.0, "b = 0: the lateral block is unstable (max |lambda| %.6f; Kuo 1999)", lmax);
done:
  mbd_gait_free(g3);
  mbd_gait_free(g2);
done0:
  mbd_model_free(m3);
  mbd_model_free(m2);
}

static int map_ok(mbd_gait *g, const double *v, double *sv, mbd_err *err)
{
  mbd_step_info info;
  int rc = mbd_gait_map(g, v, sv, &info, err);
  if (rc == MBD_OK && info.outcome != MBD_OUT_COMPLETED)
    tap_diag("the map does not complete: %s at t = %g", mbd_outcome_name(info.outcome), info.t_fail);
  return rc == MBD_OK && info.outcome == MBD_OUT_COMPLETED;
}

static void hip_width(void)
{
  const double B = 0.02;
  mbd_err err;
  mbd_model *m = load("models/compass3d.xml", &err);
  if (!tap_ok(m != NULL, "compass3d.xml loads")) return;
  int ib = mbd_model_find_p(m, "b"), nv = m->section.n_indep;
  mbd_gait_opts go;
  mbd_gait_opts_default(&go);
  mbd_gait *g1 = mbd_gait_alloc(m, &go, &err);
  go.map_steps = 2;
  mbd_gait *g2 = mbd_gait_alloc(m, &go, &err);
  static mbd_fp_result r1, r2;
  double v[16], w[16], s[16], t[16];
  memcpy(v, m->section.guess, (size_t)nv * sizeof(double));
  /* continuation in b from the planar gait, each point from the secant
   * extrapolation of the last two (as mbd-run sweep does: without it the
   * Newton from the last point lands on another period-one gait at b = 0.02,
   * phi1 = 0.1752, yaw = -0.3127, max |lambda| 3.383) */
  int ok = g1 && g2;
  double vp[16];
  for (int k = 0; ok && k <= 8; k++) {
    double vk[16];
    memcpy(vk, v, sizeof vk);
    if (k >= 2)
      for (int i = 0; i < nv; i++) v[i] = 2 * v[i] - vp[i];
    mbd_gait_data(g1)->p[ib] = B * k / 8;
    ok = mbd_gait_fixedpoint(g1, v, &r1, NULL, NULL, &err) == MBD_OK && r1.fixed;
    if (k >= 1) memcpy(vp, vk, sizeof vp);
  }
  mbd_gait_data(g2)->p[ib] = B;
  if (!tap_ok(ok, "b = %g: a fixed point by continuation from the planar gait%s%s", B, ok ? "" : ": ",
              ok ? "" : err.msg))
    goto done;
  tap_ok(r1.residual <= 1e-10 && fabs(v[indep(m, "yaw")]) > 1e-2 && fabs(v[indep(m, "roll'")]) > 1e-2,
         "b = %g: |S(v*) - v*| = %.3g, with lateral sway (yaw %.6f, roll' %.6f)", B, r1.residual,
         v[indep(m, "yaw")], v[indep(m, "roll'")]);
  tap_diag("b = %g fixed point %.10f %.10f %.10f %.10f %.10f %.10f %.10f", B, v[0], v[1], v[2], v[3], v[4], v[5],
           v[6]);
  for (int i = 0; i < nv; i++)
    tap_diag("b = %g multiplier %+.9f %+.9fi  |%.9f|", B, r1.re[i], r1.im[i], hypot(r1.re[i], r1.im[i]));

  /* the exact Jacobian with the mirror = Richardson central differences */
  double Jx[256], Jd[256];
  ok = mbd_gait_jacobian_exact(g1, v, s, Jx, &err) == MBD_OK;
  for (int j = 0; ok && j < nv; j++) {
    double p[3][16];
    for (int k = 0; ok && k < 3; k++) {
      double h = 1e-4 / (1 << k);
      memcpy(w, v, sizeof w);
      w[j] = v[j] + h;
      ok = map_ok(g1, w, s, &err);
      w[j] = v[j] - h;
      ok = ok && map_ok(g1, w, t, &err);
      for (int i = 0; i < nv; i++) p[k][i] = (s[i] - t[i]) / (2 * h);
    }
    for (int i = 0; i < nv; i++) {
      double r1_ = (4 * p[1][i] - p[0][i]) / 3, r2_ = (4 * p[2][i] - p[1][i]) / 3;
      Jd[i + nv * j] = (16 * r2_ - r1_) / 15;
    }
  }
  double dj = 0.0;
  for (int i = 0; ok && i < nv * nv; i++) dj = fmax(dj, fabs(Jx[i] - Jd[i]));
  tap_ok(ok && dj <= 1e-7 * fmax(1.0, maxabs(nv * nv, Jd)),
         "b = %g: the exact Jacobian with the mirror = central differences of the map (max diff %.2g, |J| %.3g)", B,
         dj, maxabs(nv * nv, Jd));

  /* the two-step map without mirroring = the mirrored one-step map twice,
   * away from the fixed point */
  for (int i = 0; i < nv; i++) w[i] = v[i] + 1e-4 * ((i * 7) % 5 - 2);
  ok = map_ok(g1, w, s, &err) && map_ok(g1, s, t, &err) && map_ok(g2, w, s, &err);
  double e = 0.0;
  for (int i = 0; ok && i < nv; i++) e = fmax(e, fabs(s[i] - t[i]));
  tap_ok(ok && e <= 1e-10, "b = %g: S2(v) (two steps, no mirroring) = S1(S1(v)) (mirrored) off the gait: %.2g%s%s",
         B, e, ok ? "" : ": ", ok ? "" : err.msg);
  /* the same fixed point by Newton on S2 from a perturbed start */
  for (int i = 0; i < nv; i++) w[i] = v[i] + 1e-3 * ((i * 3) % 4 - 1.5);
  ok = mbd_gait_fixedpoint(g2, w, &r2, NULL, NULL, &err) == MBD_OK && r2.fixed;
  e = 0.0;
  for (int i = 0; ok && i < nv; i++) e = fmax(e, fabs(w[i] - v[i]));
  tap_ok(ok && e <= 1e-10, "b = %g: Newton on the two-step map finds the mirrored map's fixed point (%.2g)%s%s", B,
         e, ok ? "" : ": ", ok ? "" : err.msg);
  /* J2 = J1^2 and the squared spectral radius */
  double J11[256];
  for (int i = 0; i < nv; i++)
    for (int j = 0; j < nv; j++) {
      double a = 0.0;
      for (int k = 0; k < nv; k++) a += r1.J[i + nv * k] * r1.J[k + nv * j];
      J11[i + nv * j] = a;
    }
  dj = 0.0;
  for (int i = 0; ok && i < nv * nv; i++) dj = fmax(dj, fabs(r2.J[i] - J11[i]));
  tap_ok(ok && dj <= 1e-8 * maxabs(nv * nv, J11), "b = %g: J2 = J1^2 at the gait (max diff %.2g of %.3g)", B, dj,
         maxabs(nv * nv, J11));
  tap_ok(ok && fabs(r2.max_abs - r1.max_abs * r1.max_abs) <= 1e-8 * r2.max_abs,
         "b = %g: spectral radius of the two-step map %.10f = (%.10f)^2 = %.10f", B, r2.max_abs, r1.max_abs,
         r1.max_abs * r1.max_abs);
  double ee = 0.0;
  for (int i = 0; ok && i < nv; i++) {
    double complex l2 = (r1.re[i] + I * r1.im[i]) * (r1.re[i] + I * r1.im[i]);
    double best = INFINITY;
    for (int j = 0; j < nv; j++) best = fmin(best, cabs(l2 - (r2.re[j] + I * r2.im[j])));
    ee = fmax(ee, best / fmax(1.0, cabs(l2)));
  }
  tap_ok(ok && ee <= 1e-7, "b = %g: eig(J1)^2 = eig(J2) (max rel diff %.2g)", B, ee);
done:
  mbd_gait_free(g1);
  mbd_gait_free(g2);
  mbd_model_free(m);
}

int main(void)
{
  /* compared digit for digit with the planar / frictionless model's full
   * equations (the reduced ones, the default, differ at the integration
   * error; friction needs keep the full equations anyway) */
  setenv("MBD_REDUCE", "0", 1);
  mirror_relabel();
  planar_limit();
  hip_width();
  return tap_done();
}
