/* tests/test_linear.c — the linearisation about a steady motion
 * (libmbd/gait/linear.c): closed forms for a pendulum hanging and inverted
 * and a double pendulum at its equilibria (the eigenvalues of M⁻¹K by hand),
 * the exact Jacobian against central differences of the reduced field on
 * constrained models away from equilibrium (the compass walker on one foot,
 * the kneed walker with a locked knee, other choices of state variables),
 * stability changes along a parameter against closed forms (a real pair
 * turning imaginary at k = m g c, a Hopf pair at zero damping), and the
 * errors. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

static mbd_model *load(const char *dir, const char *name, int n_set, const char *const *set)
{
  char path[4096];
  mbd_err err;
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/%s/%s.xml", src ? src : MBD_SRCDIR, dir, name);
  mbd_model *m = mbd_model_load(path, (size_t)n_set, set, &err);
  if (!m) tap_diag("load %s: %s", name, err.msg);
  return m;
}

static double pget(const mbd_model *m, const mbd_lin *L, const char *name)
{
  return mbd_lin_data((mbd_lin *)L)->p[mbd_model_find_p(m, name)];
}

/* point, roles (default), result */
static int lin_at(mbd_lin *L, const char *assign, mbd_lin_result *r)
{
  mbd_err err;
  if (mbd_lin_set_assign(L, assign, &err) || mbd_lin_point(L, &err) ||
      mbd_lin_choose(L, -1, NULL, -1, NULL, NULL, &err) || mbd_lin_eval(L, 1, r, &err)) {
    tap_diag("%s: %s", assign ? assign : "(initial)", err.msg);
    return -1;
  }
  return 0;
}

/* ------------------------------------------------------------ pendulum */

static void test_pendulum(void)
{
  mbd_model *m = load("tests/models", "lin-pendulum", 0, NULL);
  mbd_err err;
  mbd_lin_result r;
  if (!tap_ok(m != NULL, "lin-pendulum loads")) return;
  mbd_lin *L = mbd_lin_alloc(m, NULL, &err);
  double g = pget(m, L, "g"), ms = pget(m, L, "m"), c = pget(m, L, "c"), I = pget(m, L, "I");
  double J = I + ms * c * c, w = sqrt(ms * g * c / J);
  if (lin_at(L, NULL, &r) == 0) {
    tap_ok(r.n == 2 && mbd_lin_state_index(L)[0] == 0 && mbd_lin_state_index(L)[1] == 1,
           "hanging: the state is (theta, theta')");
    tap_ok(fabs(r.re[0]) <= 1e-12 && fabs(r.re[1]) <= 1e-12, "hanging: real parts 0 (%.3g, %.3g)",
           r.re[0], r.re[1]);
    tap_near(r.im[0], w, 1e-12, "hanging: +i w, w^2 = m g c / (I + m c^2)");
    tap_near(r.im[1], -w, 1e-12, "hanging: -i w");
    tap_ok(r.steady && r.stability == MBD_LIN_NEUTRAL,
           "hanging: steady, not asymptotically stable (%s)", mbd_lin_stability_name(r.stability));
    /* the eigenvector of +i w: (1, i w) up to a complex factor: v2 = i w v1 */
    const double *v = r.vecs;
    double a = v[0], bb = v[2], cc = v[1], dd = v[3];   /* v1 = a + i bb, v2 = cc + i dd */
    tap_ok(fabs(cc - (-w * bb)) <= 1e-10 * (1 + fabs(w * bb)) && fabs(dd - w * a) <= 1e-10 * (1 + fabs(w * a)),
           "hanging: the eigenvector of +i w is (1, i w) (times a factor)");
  }
  if (lin_at(L, "theta = pi", &r) == 0) {
    tap_near(r.re[0], w, 1e-12, "inverted: +sqrt(m g c / J)");
    tap_near(r.re[1], -w, 1e-12, "inverted: -sqrt(m g c / J)");
    tap_ok(r.im[0] == 0 && r.im[1] == 0, "inverted: real eigenvalues");
    tap_ok(r.steady && r.stability == MBD_LIN_UNSTABLE && r.n_unstable == 1, "inverted: unstable, one");
  }
  /* a damped hanging pendulum: -b/(2J) ± i sqrt(w^2 - (b/2J)^2): asymptotically stable */
  mbd_lin_data(L)->p[mbd_model_find_p(m, "b")] = 0.0311;
  if (lin_at(L, NULL, &r) == 0) {
    double s = 0.0311 / (2 * J);
    tap_near(r.re[0], -s, 1e-12, "damped: Re = -b / 2J");
    tap_near(r.im[0], sqrt(w * w - s * s), 1e-12, "damped: Im = sqrt(w^2 - (b/2J)^2)");
    tap_ok(r.stability == MBD_LIN_STABLE, "damped: stable");
  }
  mbd_lin_free(L);
  mbd_model_free(m);
}

/* ------------------------------------------------------- double pendulum */

/* eigenvalues of J = [0 I; -M⁻¹K 0]: λ² = -μ, μ the eigenvalues of M⁻¹K
 * (2 × 2: from the trace and the determinant) */
static void dp_closed(double M11, double M12, double M22, double K11, double K12, double K22,
                      double mu[2])
{
  double det = M11 * M22 - M12 * M12;
  double A11 = (M22 * K11 - M12 * K12) / det, A12 = (M22 * K12 - M12 * K22) / det;
  double A21 = (-M12 * K11 + M11 * K12) / det, A22 = (-M12 * K12 + M11 * K22) / det;
  double tr = A11 + A22, dt = A11 * A22 - A12 * A21, disc = sqrt(tr * tr / 4 - dt);
  mu[0] = tr / 2 + disc;
  mu[1] = tr / 2 - disc;
}

static int cmp_dbl(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return x < y ? -1 : x > y;
}

static void test_double_pendulum(void)
{
  mbd_model *m = load("tests/models", "tc-dpend", 0, NULL);
  mbd_err err;
  mbd_lin_result r;
  if (!tap_ok(m != NULL, "tc-dpend loads")) return;
  mbd_lin *L = mbd_lin_alloc(m, NULL, &err);
  double g = pget(m, L, "g"), L1 = pget(m, L, "L1"), a1 = pget(m, L, "a1"), a2 = pget(m, L, "a2");
  double m1 = pget(m, L, "m1"), m2 = pget(m, L, "m2"), I1 = pget(m, L, "I1"), I2 = pget(m, L, "I2");
  static const struct { const char *at; double c1, c12, c2; } eq[] = {
      {"q1=0, q2=0, q1'=0, q2'=0", 1, 1, 1},
      {"q1=pi, q2=0, q1'=0, q2'=0", -1, -1, 1},
      {"q1=0, q2=pi, q1'=0, q2'=0", 1, -1, -1},
      {"q1=pi, q2=pi, q1'=0, q2'=0", -1, 1, -1},
  };
  for (size_t e = 0; e < sizeof eq / sizeof eq[0]; e++) {
    /* cos q1, cos(q1+q2), cos q2 at the equilibrium */
    double c1 = eq[e].c1, c12 = eq[e].c12, c2 = eq[e].c2;
    double M11 = I1 + m1 * a1 * a1 + I2 + m2 * (L1 * L1 + a2 * a2 + 2 * L1 * a2 * c2);
    double M12 = I2 + m2 * (a2 * a2 + L1 * a2 * c2), M22 = I2 + m2 * a2 * a2;
    /* V = -m1 g a1 cos q1 - m2 g (L1 cos q1 + a2 cos(q1+q2)): its Hessian */
    double K11 = m1 * g * a1 * c1 + m2 * g * (L1 * c1 + a2 * c12), K12 = m2 * g * a2 * c12,
           K22 = m2 * g * a2 * c12;
    double mu[2], want[4][2], got[4][2];
    dp_closed(M11, M12, M22, K11, K12, K22, mu);
    /* λ = ±sqrt(-μ) */
    for (int k = 0; k < 2; k++) {
      double s = sqrt(fabs(mu[k]));
      want[2 * k][0] = mu[k] < 0 ? s : 0;
      want[2 * k][1] = mu[k] < 0 ? 0 : s;
      want[2 * k + 1][0] = -want[2 * k][0];
      want[2 * k + 1][1] = -want[2 * k][1];
    }
    if (lin_at(L, eq[e].at, &r) != 0) {
      tap_ok(0, "double pendulum at %s", eq[e].at);
      continue;
    }
    for (int i = 0; i < 4; i++) {
      got[i][0] = r.re[i];
      got[i][1] = r.im[i];
    }
    /* compare as sorted (re, im) lists, each with a tolerance */
    double ws[4], gs[4], wi[4], gi[4];
    for (int i = 0; i < 4; i++) {
      ws[i] = want[i][0];
      gs[i] = got[i][0];
      wi[i] = want[i][1];
      gi[i] = got[i][1];
    }
    qsort(ws, 4, sizeof(double), cmp_dbl);
    qsort(gs, 4, sizeof(double), cmp_dbl);
    qsort(wi, 4, sizeof(double), cmp_dbl);
    qsort(gi, 4, sizeof(double), cmp_dbl);
    double err_max = 0, scale = 1;
    for (int i = 0; i < 4; i++) {
      err_max = fmax(err_max, fmax(fabs(ws[i] - gs[i]), fabs(wi[i] - gi[i])));
      scale = fmax(scale, fmax(fabs(ws[i]), fabs(wi[i])));
    }
    tap_ok(err_max <= 1e-11 * scale && r.steady,
           "double pendulum at %s: eigenvalues = ±sqrt(-eig(M^-1 K)) (err %.2e; mu %.6g, %.6g)",
           eq[e].at, err_max, mu[0], mu[1]);
  }
  mbd_lin_free(L);
  mbd_model_free(m);
}

/* ------------------------------------------- exact Jacobian vs differences */

/* max |J - J_fd| / max(1, max |J|), J_fd by central differences of the
 * reduced field (Richardson-extrapolated: (4 D(h/2) - D(h)) / 3) */
static double fd_error(mbd_lin *L, const mbd_lin_result *r)
{
  int n = r->n;
  double z[64], zp[64], Fp[64], Fm[64], Fp2[64], Fm2[64], worst = 0, jmax = 1;
  mbd_err err;
  memcpy(z, r->z, (size_t)n * sizeof(double));
  for (int i = 0; i < n * n; i++) jmax = fmax(jmax, fabs(r->J[i]));
  for (int k = 0; k < n; k++) {
    double h = 1e-4 * fmax(1.0, fabs(z[k]));
    memcpy(zp, z, (size_t)n * sizeof(double));
    zp[k] = z[k] + h;
    if (mbd_lin_field(L, zp, Fp, &err)) goto fail;
    zp[k] = z[k] - h;
    if (mbd_lin_field(L, zp, Fm, &err)) goto fail;
    zp[k] = z[k] + h / 2;
    if (mbd_lin_field(L, zp, Fp2, &err)) goto fail;
    zp[k] = z[k] - h / 2;
    if (mbd_lin_field(L, zp, Fm2, &err)) goto fail;
    for (int i = 0; i < n; i++) {
      double d1 = (Fp[i] - Fm[i]) / (2 * h), d2 = (Fp2[i] - Fm2[i]) / h;
      double fd = (4 * d2 - d1) / 3;
      worst = fmax(worst, fabs(fd - r->J[i + k * n]));
    }
  }
  return worst / jmax;
fail:
  tap_diag("field: %s", err.msg);
  return INFINITY;
}

static void test_exact_vs_fd(void)
{
  mbd_err err;
  mbd_lin_result r;
  mbd_model *m = load("models", "compass", 0, NULL);
  if (!tap_ok(m != NULL, "compass loads")) return;
  mbd_lin *L = mbd_lin_alloc(m, NULL, &err);
  if (lin_at(L, NULL, &r) == 0) {
    const unsigned char *roles = mbd_lin_roles(L);
    int xh = mbd_model_find_q(m, "xh"), yh = mbd_model_find_q(m, "yh");
    int p1 = mbd_model_find_q(m, "phi1"), p2 = mbd_model_find_q(m, "phi2");
    tap_ok(r.n == 4 && roles[xh] == MBD_LIN_DEPENDENT && roles[yh] == MBD_LIN_DEPENDENT &&
               roles[p1] == MBD_LIN_STATE && roles[p2] == MBD_LIN_STATE &&
               roles[m->nq + xh] == MBD_LIN_DEPENDENT && roles[m->nq + p2] == MBD_LIN_STATE,
           "compass on foot1: state (phi1, phi2, phi1', phi2'), hip dependent");
    tap_ok(!r.steady && r.residual > 1, "compass at <initial>: not steady (|F| = %.3g)", r.residual);
    /* z at the point is the <initial> state */
    tap_near(r.z[0], 0.2015, 1e-15, "compass: phi1 of <initial>");
    tap_near(r.z[2], -1.4052, 1e-15, "compass: phi1' of <initial>");
    double e = fd_error(L, &r);
    tap_ok(e <= 1e-7, "compass on one foot: exact Jacobian = central differences (rel %.2e)", e);
    /* the dependent hip: its rates enter the first rows through nothing (the
     * state's rates are its own), but its accelerations through M̄ and D2 */
  }
  /* other state variables: a hinge dependent, the rates not those of the coordinates */
  {
    int c2[2] = {mbd_model_find_q(m, "xh"), mbd_model_find_q(m, "phi2")};
    int r2[2] = {mbd_model_find_q(m, "phi2"), mbd_model_find_q(m, "phi1")};
    if (mbd_lin_choose(L, 2, c2, 2, r2, NULL, &err) == MBD_OK && mbd_lin_eval(L, 0, &r, &err) == MBD_OK) {
      const unsigned char *roles = mbd_lin_roles(L);
      tap_ok(roles[mbd_model_find_q(m, "phi1")] == MBD_LIN_DEPENDENT &&
                 roles[mbd_model_find_q(m, "yh")] == MBD_LIN_DEPENDENT,
             "compass, coords (xh, phi2): phi1 and yh dependent");
      double e = fd_error(L, &r);
      tap_ok(e <= 1e-7, "compass, coords (xh, phi2), rates (phi2', phi1'): exact = differences (rel %.2e)", e);
    } else {
      tap_ok(0, "compass, coords (xh, phi2): %s", err.msg);
    }
  }
  /* held variables: phi2' held (the state (phi1, phi2, phi1')), and a
   * held rate the velocity rows need */
  {
    int c2[2] = {mbd_model_find_q(m, "phi1"), mbd_model_find_q(m, "phi2")};
    int r1[1] = {mbd_model_find_q(m, "phi1")};
    unsigned char hold[8] = {0};
    hold[m->nq + mbd_model_find_q(m, "phi2")] = 1;
    if (mbd_lin_choose(L, 2, c2, 1, r1, hold, &err) == MBD_OK && mbd_lin_eval(L, 0, &r, &err) == MBD_OK) {
      tap_ok(r.n == 3 && mbd_lin_roles(L)[m->nq + mbd_model_find_q(m, "phi2")] == MBD_LIN_HELD,
             "compass, phi2' held: the state (phi1, phi2, phi1')");
      double e = fd_error(L, &r);
      tap_ok(e <= 1e-7, "compass, phi2' held: exact = differences (rel %.2e)", e);
      /* the held rate stays at its value in F's completion: F_2 = phi2' there */
      tap_near(r.F[1], -1.1205, 1e-15, "compass, phi2' held: d phi2/dt = phi2' of the point");
    } else {
      tap_ok(0, "compass, phi2' held: %s", err.msg);
    }
    memset(hold, 0, sizeof hold);
    hold[m->nq + mbd_model_find_q(m, "xh")] = 1;
    int rc = mbd_lin_choose(L, 2, c2, -1, NULL, hold, &err);
    tap_ok(rc == MBD_EINVAL && strstr(err.msg, "phi1' cannot be a state variable with the held ones"),
           "xh' held with (phi1', phi2') chosen: refused (%s)", err.msg);
  }
  /* a coordinate the constraints fix */
  {
    int c4[4] = {0, 1, 2, 3};
    int rc = mbd_lin_choose(L, 4, c4, -1, NULL, NULL, &err);
    tap_ok(rc == MBD_EINVAL && strstr(err.msg, "cannot be a state variable") && strstr(err.msg, "foot1"),
           "every coordinate chosen on one foot: refused (%s)", err.msg);
    int dup[2] = {2, 2};
    rc = mbd_lin_choose(L, 2, dup, -1, NULL, NULL, &err);
    tap_ok(rc == MBD_EINVAL && strstr(err.msg, "twice"), "a coordinate chosen twice: refused (%s)", err.msg);
    unsigned char hold[8] = {0};
    hold[2] = 1;
    rc = mbd_lin_choose(L, 2, c4 + 2, -1, NULL, hold, &err);
    tap_ok(rc == MBD_EINVAL && strstr(err.msg, "held"), "a coordinate chosen and held: refused (%s)", err.msg);
  }
  mbd_lin_free(L);
  mbd_model_free(m);

  /* the kneed walker: foot1 and the locked knee knee1 active */
  m = load("models", "kneed", 0, NULL);
  if (!tap_ok(m != NULL, "kneed loads")) return;
  L = mbd_lin_alloc(m, NULL, &err);
  if (lin_at(L, NULL, &r) == 0) {
    const unsigned char *roles = mbd_lin_roles(L);
    int k1 = mbd_model_find_q(m, "k1");
    tap_ok(k1 >= 0 && roles[k1] == MBD_LIN_DEPENDENT, "kneed: the locked knee k1 is dependent");
    double e = fd_error(L, &r);
    tap_ok(e <= 1e-7, "kneed on one foot, knee locked: exact = differences (rel %.2e, n = %d)", e, r.n);
  }
  mbd_lin_free(L);
  mbd_model_free(m);
}

/* the dependent rates where the rows need more than the dependent
 * coordinates' rates: a rate <initial> gives stays held */
static void test_held_rate(void)
{
  mbd_err err;
  mbd_lin_result r;
  mbd_model *m = load("tests/models", "lin-wheel", 0, NULL);
  if (!tap_ok(m != NULL, "lin-wheel loads")) return;
  mbd_lin *L = mbd_lin_alloc(m, NULL, &err);
  int cs[2] = {mbd_model_find_q(m, "s"), mbd_model_find_q(m, "theta")}, rs[1] = {mbd_model_find_q(m, "x")};
  int nq = m->nq;
  if (mbd_lin_set_assign(L, NULL, &err) == MBD_OK && mbd_lin_point(L, &err) == MBD_OK &&
      mbd_lin_choose(L, 2, cs, 1, rs, NULL, &err) == MBD_OK && mbd_lin_eval(L, 0, &r, &err) == MBD_OK) {
    const unsigned char *roles = mbd_lin_roles(L);
    tap_ok(roles[nq + mbd_model_find_q(m, "theta")] == MBD_LIN_HELD &&
               roles[nq + mbd_model_find_q(m, "s")] == MBD_LIN_DEPENDENT &&
               roles[nq + mbd_model_find_q(m, "y")] == MBD_LIN_DEPENDENT,
           "wheel, x' chosen: the rolling row solved for s' (not theta', which <initial> gives and the "
           "pivoting would prefer: R = 1.7 > 1)");
    tap_near(r.F[1], -1.3, 1e-15, "wheel: theta' held at its <initial> value");
    double e = fd_error(L, &r);
    tap_ok(e <= 1e-7, "wheel: exact = differences (rel %.2e)", e);
  } else {
    tap_ok(0, "wheel: %s", err.msg);
  }
  mbd_lin_free(L);
  mbd_model_free(m);
}

/* ---------------------------------------------------- along a parameter */

static void test_crossings(void)
{
  mbd_err err;
  const char *set[] = {"rest=pi"};
  mbd_model *m = load("tests/models", "lin-pendulum", 1, set);
  mbd_lin_crossing cr[8];
  int nc = 0;
  if (!tap_ok(m != NULL, "lin-pendulum (rest = pi) loads")) return;
  mbd_lin *L = mbd_lin_alloc(m, NULL, &err);
  double g = pget(m, L, "g"), ms = pget(m, L, "m"), c = pget(m, L, "c"), I = pget(m, L, "I");
  double J = I + ms * c * c, kstar = ms * g * c;
  int ik = mbd_model_find_p(m, "k"), ib = mbd_model_find_p(m, "b");
  double re[7 * 2], im[7 * 2];
  unsigned char st[7];
  mbd_lin_set_assign(L, "theta=pi", &err);
  int rc = mbd_lin_param_run(L, ik, 0.4137 * kstar, 1.7391 * kstar, 6, -1, NULL, -1, NULL, NULL, re, im, st,
                             NULL, cr, 8, &nc, NULL, NULL, &err);
  if (rc) tap_diag("%s", err.msg);
  tap_ok(rc == MBD_OK && nc == 1, "inverted, spring k: one crossing (%d)", nc);
  if (nc >= 1) {
    tap_ok(fabs(cr[0].param - kstar) <= 1e-10 * kstar, "the crossing at k = m g c: %.15g vs %.15g (%.2e)",
           cr[0].param, kstar, cr[0].param - kstar);
    tap_ok(cr[0].kind == MBD_LIN_CROSS_REAL && !cr[0].to_unstable,
           "a real eigenvalue, becoming stable with k (%s)", mbd_lin_cross_name(cr[0].kind));
  }
  tap_ok(rc == MBD_OK && st[0] == MBD_LIN_UNSTABLE && st[6] == MBD_LIN_NEUTRAL,
         "unstable below, not asymptotically stable above");
  tap_near(re[0], sqrt((kstar - 0.4137 * kstar) / J), 1e-12, "first value: +sqrt((m g c - k) / J)");
  tap_ok(mbd_lin_data(L)->p[ik] == 0.0, "the parameter is restored");
  /* the grid on the crossing itself */
  rc = mbd_lin_param_run(L, ik, 0.0, 2 * kstar, 2, -1, NULL, -1, NULL, NULL, NULL, NULL, NULL, NULL, cr, 8,
                         &nc, NULL, NULL, &err);
  tap_ok(rc == MBD_OK && nc == 1 && fabs(cr[0].param - kstar) <= 1e-10 * kstar,
         "a grid value on the crossing: located at %.15g", nc ? cr[0].param : NAN);
  /* a Hopf pair: damping b through 0 at the hanging pendulum */
  mbd_lin_data(L)->p[ik] = 0.0;
  mbd_lin_data(L)->p[mbd_model_find_p(m, "rest")] = 0.0;
  mbd_lin_set_assign(L, "theta=0", &err);
  rc = mbd_lin_param_run(L, ib, -0.0437, 0.0913, 5, -1, NULL, -1, NULL, NULL, NULL, NULL, NULL, NULL, cr, 8,
                         &nc, NULL, NULL, &err);
  if (rc) tap_diag("%s", err.msg);
  tap_ok(rc == MBD_OK && nc == 1, "hanging, damping b: one crossing (%d)", nc);
  if (nc >= 1) {
    tap_ok(fabs(cr[0].param) <= 1e-12, "Hopf at b = 0: %.3g", cr[0].param);
    tap_ok(cr[0].kind == MBD_LIN_CROSS_HOPF && !cr[0].to_unstable, "a complex pair, becoming stable (%s)",
           mbd_lin_cross_name(cr[0].kind));
    tap_near(cr[0].freq, sqrt(kstar / J), 1e-9, "its frequency sqrt(m g c / J)");
  }
  /* the Hopf crossing on a grid value (b = 0 to rounding): located at it,
   * not where Re reaches the tolerance */
  rc = mbd_lin_param_run(L, ib, -0.05, 0.1, 3, -1, NULL, -1, NULL, NULL, NULL, NULL, NULL, NULL, cr, 8, &nc,
                         NULL, NULL, &err);
  tap_ok(rc == MBD_OK && nc == 1 && fabs(cr[0].param) <= 1e-12 && cr[0].kind == MBD_LIN_CROSS_HOPF,
         "Hopf on a grid value: located at b = %.3g", nc ? cr[0].param : NAN);
  /* bad ranges */
  rc = mbd_lin_param_run(L, ib, 0.5, 0.5, 4, -1, NULL, -1, NULL, NULL, NULL, NULL, NULL, NULL, cr, 8, &nc,
                         NULL, NULL, &err);
  tap_ok(rc == MBD_EINVAL && strstr(err.msg, "two different"), "from == to: refused (%s)", err.msg);
  mbd_lin_free(L);
  mbd_model_free(m);
}

/* ----------------------------------------------------------------- errors */

static void test_errors(void)
{
  mbd_err err;
  mbd_model *m = load("models", "compass", 0, NULL);
  if (!m) return;
  mbd_lin *L = mbd_lin_alloc(m, NULL, &err);
  int rc = mbd_lin_set_assign(L, "phi1=0.2, psi=1", &err);
  tap_ok(rc == MBD_ENAME && strstr(err.msg, "'psi'"), "an unknown coordinate: %s", err.msg);
  rc = mbd_lin_set_assign(L, "phi1=0.2, phi1=0.3", &err);
  tap_ok(rc == MBD_ENAME && strstr(err.msg, "twice"), "assigned twice: %s", err.msg);
  rc = mbd_lin_set_assign(L, "phi1=0.2*", &err);
  tap_ok(rc == MBD_ESYNTAX && strstr(err.msg, "phi1"), "a bad expression: %s", err.msg);
  rc = mbd_lin_set_assign(L, "phi1=zeta", &err);
  tap_ok(rc == MBD_ENAME && strstr(err.msg, "zeta"), "an unknown name in a value: %s", err.msg);
  rc = mbd_lin_set_assign(L, "phi1", &err);
  tap_ok(rc == MBD_EINVAL, "no '=': %s", err.msg);
  rc = mbd_lin_set_assign(L, "phi1=log(0)", &err);
  if (rc == MBD_OK) rc = mbd_lin_point(L, &err);
  tap_ok(rc == MBD_ENONFINITE && strstr(err.msg, "phi1"), "a value that is not finite: %s", err.msg);
  rc = mbd_lin_set_assign(L, "phi1=0.1+gamma, phi1'=-1.2", &err);
  if (rc == MBD_OK) rc = mbd_lin_point(L, &err);
  tap_ok(rc == MBD_OK && fabs(mbd_lin_data(L)->q[2] - 0.11) < 1e-15 && fabs(mbd_lin_data(L)->q[3] + 0.11) < 1e-15,
         "phi1 = 0.1 + gamma (an expression of the parameters); phi2 = -phi1 from <initial>");
  rc = mbd_lin_set_assign(L, "yh=0.9", &err);
  if (rc == MBD_OK) rc = mbd_lin_point(L, &err);
  tap_ok(rc < 0 && strstr(err.msg, "cannot satisfy"), "a hip too high for the stance leg: %s", err.msg);
  rc = mbd_lin_set_assign(L, "phi2=0", &err);
  if (rc == MBD_OK) rc = mbd_lin_point(L, &err);
  tap_ok(rc == MBD_EDOMAIN && strstr(err.msg, "foot2"), "the swing foot inside the floor: %s", err.msg);
  mbd_lin_free(L);
  mbd_model_free(m);
}

/* mbd_eig beyond MBD_GAIT_MAX_NV (a linearisation of more than 8
 * coordinates and rates): an upper triangular matrix with 1.5, 2.5, ... on
 * its diagonal, made full by a similarity with a Householder reflector */
static void test_eig_large(void)
{
  enum { N = 23 };
  static double A[N * N], H[N * N], T[N * N], B[N * N], vecs[N * N];
  double re[N], im[N], u[N], uu = 0;
  mbd_err err;
  for (int i = 0; i < N; i++) u[i] = sin(1.3 * i + 0.4), uu += u[i] * u[i];
  for (int j = 0; j < N; j++)
    for (int i = 0; i < N; i++) {
      H[i + j * N] = (i == j) - 2 * u[i] * u[j] / uu;
      T[i + j * N] = i == j ? 1.5 + i : i < j ? 0.37 * cos(i + 2.0 * j) : 0.0;
    }
  for (int j = 0; j < N; j++)   /* B = T H */
    for (int i = 0; i < N; i++) {
      double s = 0;
      for (int k = 0; k < N; k++) s += T[i + k * N] * H[k + j * N];
      B[i + j * N] = s;
    }
  for (int j = 0; j < N; j++)   /* A = H T H (H = H⁻¹) */
    for (int i = 0; i < N; i++) {
      double s = 0;
      for (int k = 0; k < N; k++) s += H[i + k * N] * B[k + j * N];
      A[i + j * N] = s;
    }
  int rc = mbd_eig(N, A, re, im, vecs, &err);
  double worst = 0;
  for (int i = 0; rc == MBD_OK && i < N; i++) {
    double best = INFINITY;
    for (int k = 0; k < N; k++) best = fmin(best, fabs(re[i] - (1.5 + k)));
    worst = fmax(worst, fmax(best, fabs(im[i])));
  }
  tap_ok(rc == MBD_OK && worst <= 1e-9, "mbd_eig of a %d x %d matrix (above MBD_GAIT_MAX_NV): 1.5, 2.5, ... "
         "(err %.2e)", N, N, rc == MBD_OK ? worst : NAN);
}

/* ------------------------------------------ the allocation-failure walk */

/* load, mbd_lin_alloc, the assignments, the point, the roles, the
 * eigenvalues: 0 on success, else the error code (with a message) */
static int alloc_run(const char *path, double *re0, mbd_err *e)
{
  mbd_model *m = mbd_model_load(path, 0, NULL, e);
  mbd_lin *L = NULL;
  mbd_lin_result r;
  int rc = MBD_OK;
  if (!m) return e->code;
  if (!(L = mbd_lin_alloc(m, NULL, e))) rc = e->code;
  if (rc == MBD_OK) rc = mbd_lin_set_assign(L, "phi1 = 0.19 + gamma", e);
  if (rc == MBD_OK) rc = mbd_lin_point(L, e);
  if (rc == MBD_OK) rc = mbd_lin_choose(L, -1, NULL, -1, NULL, NULL, e);
  if (rc == MBD_OK) rc = mbd_lin_eval(L, 1, &r, e);
  if (rc == MBD_OK) *re0 = r.re[0];
  mbd_lin_free(L);
  mbd_model_free(m);
  return rc;
}

static void test_alloc_walk(void)
{
  char path[4096];
  const char *src = getenv("MBD_SRCDIR");
  mbd_err e;
  double base = 0, re0 = 0;
  long n, bad = 0;
  snprintf(path, sizeof path, "%s/models/compass.xml", src ? src : MBD_SRCDIR);
  mbd_alloc_fail_after(0, 0);
  if (!tap_ok(alloc_run(path, &base, &e) == MBD_OK, "allocation walk: the baseline runs")) return;
  long total = mbd_alloc_fail_after(0, 0);
  for (n = 1; n <= total + 10; n++) {
    mbd_alloc_fail_after(n, 1);
    memset(&e, 0, sizeof e);
    int rc = alloc_run(path, &re0, &e);
    mbd_alloc_fail_after(0, 0);
    if (rc == MBD_OK) break;
    if (rc != MBD_ENOMEM || !e.msg[0]) {
      if (bad++ < 5) tap_diag("n = %ld: code %d, '%s'", n, rc, e.msg);
    }
  }
  tap_ok(bad == 0 && n <= total + 1 && re0 == base,
         "allocation walk: each of the first %ld allocations failing gives MBD_ENOMEM with a message "
         "(%ld did not); then the same eigenvalues", n - 1, bad);
}

int main(void)
{
  test_pendulum();
  test_double_pendulum();
  test_exact_vs_fd();
  test_held_rate();
  test_crossings();
  test_errors();
  test_eig_large();
  test_alloc_walk();
  return tap_done();
}
