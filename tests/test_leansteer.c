/* tests/test_leansteer.c — models/leansteer3d.xml, the walker that steers by
 * leaning (issue 15 item 3): compass3d.xml with an ankle hinge on a tilted
 * axis between each leg and its foot.
 *
 *   - the ankles locked (a latched stop on each, held from the start) and the
 *     feet massless: the model is compass3d.xml — the same fixed point (to
 *     1e-10) and multipliers at b = 0.02, at a tilt as at none, so the leg,
 *     foot and mirror geometry are compass3d's;
 *   - at the default tilt: the fixed point from the model's guess (its
 *     residual, the documented values), its exact Jacobian with the mirror
 *     against Richardson central differences of the map, and the two-step map
 *     without mirroring against the mirrored one-step map twice (the negate
 *     list with the ankles is the walker's symmetry);
 *   - a sweep segment in the tilt: a fixed point at every point, the
 *     spectral radius of each equal to a fresh Newton solve's, and the
 *     verdict the documentation gives. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

static const char *srcdir(void)
{
  const char *src = getenv("MBD_SRCDIR");
  return src ? src : MBD_SRCDIR;
}

static char *slurp(const char *rel)
{
  char path[4096];
  snprintf(path, sizeof path, "%s/%s", srcdir(), rel);
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  rewind(f);
  char *s = malloc((size_t)n + 1);
  if (s && fread(s, 1, (size_t)n, f) != (size_t)n) n = 0;
  if (s) s[n] = 0;
  fclose(f);
  return s;
}

static mbd_model *load(const char *rel, size_t ns, const char *const *set, mbd_err *err)
{
  char path[4096];
  snprintf(path, sizeof path, "%s/%s", srcdir(), rel);
  return mbd_model_load(path, ns, set, err);
}

static mbd_model *compile_str(const char *xml, size_t ns, const char *const *set, mbd_err *err)
{
  mbd_spec *s = mbd_xml_load_memory(xml, strlen(xml), "locked.xml", err);
  if (!s) return NULL;
  mbd_model *m = mbd_spec_apply_sets(s, ns, set, err) == MBD_OK ? mbd_compile(s, err) : NULL;
  mbd_spec_free(s);
  return m;
}

/* replace the first occurrence of a in s by b (s has room) */
static int subst(char *s, size_t cap, const char *a, const char *b)
{
  char *p = strstr(s, a);
  size_t la = strlen(a), lb = strlen(b), ls = strlen(s);
  if (!p || ls - la + lb + 1 > cap) return 0;
  memmove(p + lb, p + la, ls - (size_t)(p - s) - la + 1);
  memcpy(p, b, lb);
  return 1;
}

static double maxabs(int n, const double *a)
{
  double s = 0.0;
  for (int i = 0; i < n; i++) s = fmax(s, fabs(a[i]));
  return s;
}

/* compass3d's gait at b = 0.02 (doc/models.md), polished by Newton */
static const double c3d_b02[7] = {0.1947904280, -0.3544202581, 0.0050666565, -1.3056062593,
                                  -1.0373049303, 0.1478019449,  0.0663841108};

static void locked_is_compass3d(void)
{
  mbd_err err;
  char *xml = slurp("models/leansteer3d.xml");
  size_t cap = xml ? strlen(xml) + 4096 : 0;
  char *s = xml ? realloc(xml, cap) : NULL;
  /* the ankles latched at 0 from the start (a held stop never releases
   * without `release`), swapped with the legs; the section without them */
  int ok = s && subst(s, cap, "<contact name=\"sole1\"",
                      "<stop name=\"lock1\" joint=\"a1\" max=\"0\" liftoff=\"hold\"/><contact name=\"sole1\"") &&
           subst(s, cap, "<contact name=\"sole2\"",
                 "<stop name=\"lock2\" joint=\"a2\" max=\"0\" liftoff=\"hold\"/><contact name=\"sole2\"") &&
           subst(s, cap, "<swap a=\"sole1\" b=\"sole2\"/>",
                 "<swap a=\"sole1\" b=\"sole2\"/><swap a=\"lock1\" b=\"lock2\"/>") &&
           subst(s, cap, "independent=\"phi1 yaw roll a1 a2 phi1' phi2' yaw' roll' a1' a2'\"",
                 "independent=\"phi1 yaw roll phi1' phi2' yaw' roll'\"") &&
           subst(s, cap, "active=\"sole1\"", "active=\"sole1 lock1 lock2\"");
  if (!tap_ok(ok, "the locked variant of leansteer3d.xml is written")) {
    free(s);
    return;
  }
  /* the section's guess has 11 values: drop it (the start is given) */
  char *gs = strstr(s, "guess=\""), *ge = gs ? strchr(gs + 7, '"') : NULL;
  if (ge) memmove(gs, ge + 1, strlen(ge + 1) + 1);
  const char *set0[] = {"mf=0", "If=0", "b=0.02", "alpha=0"}, *set3[] = {"mf=0", "If=0", "b=0.02", "alpha=0.7"};
  const char *setc[] = {"b=0.02"};
  mbd_model *ml0 = compile_str(s, 4, set0, &err), *ml3 = ml0 ? compile_str(s, 4, set3, &err) : NULL;
  mbd_model *mc = ml3 ? load("models/compass3d.xml", 1, setc, &err) : NULL;
  free(s);
  if (!tap_ok(ml0 && ml3 && mc, "locked, massless feet: compiles (a singular M̄ fixed by the latches)%s%s",
              mc ? "" : ": ", mc ? "" : err.msg))
    goto done;
  mbd_gait_opts go;
  mbd_gait_opts_default(&go);
  mbd_gait *gc = mbd_gait_alloc(mc, &go, &err), *g0 = mbd_gait_alloc(ml0, &go, &err);
  mbd_gait *g3 = mbd_gait_alloc(ml3, &go, &err);
  static mbd_fp_result rc, r0, r3;
  double vc[16], v0[16], v3[16];
  memcpy(vc, c3d_b02, sizeof c3d_b02);
  memcpy(v0, c3d_b02, sizeof c3d_b02);
  memcpy(v3, c3d_b02, sizeof c3d_b02);
  for (int i = 0; i < 7; i++) v0[i] += 1e-4, v3[i] -= 1e-4;   /* Newton has something to do */
  ok = gc && g0 && g3 && mbd_gait_nv(g0) == 7 &&
       mbd_gait_fixedpoint(gc, vc, &rc, NULL, NULL, &err) == MBD_OK && rc.fixed &&
       mbd_gait_fixedpoint(g0, v0, &r0, NULL, NULL, &err) == MBD_OK && r0.fixed &&
       mbd_gait_fixedpoint(g3, v3, &r3, NULL, NULL, &err) == MBD_OK && r3.fixed;
  if (tap_ok(ok, "compass3d and the locked walker (tilt 0 and 0.7): fixed points at b = 0.02%s%s", ok ? "" : ": ",
             ok ? "" : err.msg)) {
    double e0 = 0.0, e3 = 0.0;
    for (int i = 0; i < 7; i++) e0 = fmax(e0, fabs(v0[i] - vc[i])), e3 = fmax(e3, fabs(v3[i] - vc[i]));
    tap_ok(e0 <= 1e-10 && e3 <= 1e-10, "locked: compass3d's fixed point (max diff %.2g at tilt 0, %.2g at 0.7)", e0,
           e3);
    tap_ok(fabs(r0.max_abs - rc.max_abs) <= 1e-8 && fabs(r3.max_abs - rc.max_abs) <= 1e-8,
           "locked: compass3d's spectral radius %.9f (%.9f, %.9f)", rc.max_abs, r0.max_abs, r3.max_abs);
  }
  mbd_gait_free(gc);
  mbd_gait_free(g0);
  mbd_gait_free(g3);
done:
  mbd_model_free(ml0);
  mbd_model_free(ml3);
  mbd_model_free(mc);
}

static int map_ok(mbd_gait *g, const double *v, double *sv, mbd_err *err)
{
  mbd_step_info info;
  int rc = mbd_gait_map(g, v, sv, &info, err);
  if (rc == MBD_OK && info.outcome != MBD_OUT_COMPLETED)
    tap_diag("the map does not complete: %s at t = %g", mbd_outcome_name(info.outcome), info.t_fail);
  return rc == MBD_OK && info.outcome == MBD_OUT_COMPLETED;
}

/* the documented fixed point and spectral radius at the defaults
 * (doc/models.md, leansteer3d.xml) */
static const double doc_v[11] = {0.1917537037, -0.3595056068, 0.0059647193, -0.0000413194, -0.0048061545,
                                 -1.2818586217, -1.0970182975, -0.1456115622, -0.0915763466, 1.0364669675,
                                 0.2263062187};
static const double doc_rho = 3.800739;

/* the tilt sweep's segment: from the default alpha over SWEEP_SPAN, its
 * verdict and bifurcation count (doc/models.md) */
#define SWEEP_SPAN 0.1
#define SWEEP_STABLE 0
#define SWEEP_NBIF 0

static void at_tilt(void)
{
  mbd_err err;
  mbd_model *m = load("models/leansteer3d.xml", 0, NULL, &err);
  if (!tap_ok(m != NULL, "leansteer3d.xml loads%s%s", m ? "" : ": ", m ? "" : err.msg)) return;
  int nv = m->section.n_indep;
  tap_ok(nv == 11 && m->section.n_negate == 5 && m->section.has_guess,
         "11 section variables, 5 negated coordinates (zh yaw roll a1 a2), a guess");
  mbd_gait_opts go;
  mbd_gait_opts_default(&go);
  mbd_gait *g1 = mbd_gait_alloc(m, &go, &err);
  go.map_steps = 2;
  mbd_gait *g2 = mbd_gait_alloc(m, &go, &err);
  static mbd_fp_result r;
  double v[16], w[16], s[16], t[16];
  memcpy(v, m->section.guess, (size_t)nv * sizeof(double));
  int ok = g1 && g2 && mbd_gait_fixedpoint(g1, v, &r, NULL, NULL, &err) == MBD_OK && r.fixed;
  if (!tap_ok(ok, "the defaults: a fixed point from the model's guess%s%s", ok ? "" : ": ", ok ? "" : err.msg))
    goto done;
  double e = 0.0;
  for (int i = 0; i < nv; i++) e = fmax(e, fabs(v[i] - doc_v[i]));
  tap_diag("fixed point %.10f %.10f %.10f %.10f %.10f %.10f %.10f %.10f %.10f %.10f %.10f", v[0], v[1], v[2], v[3],
           v[4], v[5], v[6], v[7], v[8], v[9], v[10]);
  for (int i = 0; i < nv; i++)
    tap_diag("multiplier %+.9f %+.9fi  |%.9f|", r.re[i], r.im[i], hypot(r.re[i], r.im[i]));
  tap_ok(r.residual <= 1e-10 && e <= 1e-8, "|S(v*) - v*| = %.2g, the documented point (max diff %.2g)", r.residual,
         e);
  tap_ok(fabs(r.max_abs - doc_rho) <= 1e-5 && (r.stable != 0) == (doc_rho < 1.0),
         "spectral radius %.6f (documented %.6f): %s", r.max_abs, doc_rho, r.stable ? "stable" : "unstable");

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
      double a = (4 * p[1][i] - p[0][i]) / 3, b = (4 * p[2][i] - p[1][i]) / 3;
      Jd[i + nv * j] = (16 * b - a) / 15;
    }
  }
  double dj = 0.0;
  for (int i = 0; ok && i < nv * nv; i++) dj = fmax(dj, fabs(Jx[i] - Jd[i]));
  tap_ok(ok && dj <= 1e-7 * fmax(1.0, maxabs(nv * nv, Jd)),
         "the exact Jacobian with the mirror = central differences of the map (max diff %.2g, |J| %.3g)", dj,
         maxabs(nv * nv, Jd));

  /* two steps without the mirror = the mirrored step twice, off the gait */
  for (int i = 0; i < nv; i++) w[i] = v[i] + 1e-4 * ((i * 7) % 5 - 2);
  ok = map_ok(g1, w, s, &err) && map_ok(g1, s, t, &err) && map_ok(g2, w, s, &err);
  e = 0.0;
  for (int i = 0; ok && i < nv; i++) e = fmax(e, fabs(s[i] - t[i]));
  tap_ok(ok && e <= 1e-10, "S2(v) (two steps, no mirroring) = S1(S1(v)) (mirrored, ankles negated): %.2g", e);
done:
  mbd_gait_free(g1);
  mbd_gait_free(g2);
  mbd_model_free(m);
}

/* a segment of the documented tilt sweep */
static void tilt_sweep(void)
{
  mbd_err err;
  mbd_model *m = load("models/leansteer3d.xml", 0, NULL, &err);
  if (!tap_ok(m != NULL, "leansteer3d.xml loads")) return;
  mbd_gait_opts go;
  mbd_gait_opts_default(&go);
  mbd_gait *g = mbd_gait_alloc(m, &go, &err);
  int ip = mbd_model_find_p(m, "alpha"), nv = m->section.n_indep;
  double a0 = m->p_default[ip];
  enum { N = 3 };
  mbd_sweep_point pts[N];
  mbd_bifurcation bifs[4];
  int nb = 0;
  int rc = g ? mbd_gait_sweep(g, ip, a0, a0 + SWEEP_SPAN, N, m->section.guess, pts, bifs, 4, &nb, NULL, NULL, &err)
             : -1;
  int all = rc == MBD_OK, verdict = 1;
  for (int i = 0; i < N; i++) all &= pts[i].ok;
  tap_ok(all, "sweep alpha %g .. %g in %d points: a fixed point at each", a0, a0 + SWEEP_SPAN, N);
  double dr = 0.0;
  for (int i = 0; all && i < N; i++) {
    mbd_fp_result r;
    double v[16];
    for (int k = 0; k < nv; k++) v[k] = pts[i].v[k] + 1e-6;
    mbd_gait_data(g)->p[ip] = pts[i].param;
    if (mbd_gait_fixedpoint(g, v, &r, NULL, NULL, &err) != MBD_OK || !r.fixed) {
      all = 0;
      break;
    }
    dr = fmax(dr, fabs(r.max_abs - pts[i].max_abs));
    verdict &= pts[i].stable == SWEEP_STABLE;
    tap_diag("alpha %.4f max|lambda| %.6f %s", pts[i].param, pts[i].max_abs, pts[i].stable ? "stable" : "unstable");
  }
  tap_ok(all && dr <= 1e-8, "each point's spectral radius is a fresh Newton solve's (%.2g)", dr);
  tap_ok(all && verdict && nb == SWEEP_NBIF, "%s all along, %d bifurcation(s) (documented: %d)",
         SWEEP_STABLE ? "stable" : "unstable", nb, SWEEP_NBIF);
  mbd_gait_free(g);
  mbd_model_free(m);
}

int main(void)
{
  locked_is_compass3d();
  at_tilt();
  tilt_sweep();
  return tap_done();
}
