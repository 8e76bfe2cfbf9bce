/* tests/bench/compass_hand.c — the hand-specialised compass walker (see
 * compass_hand.h).
 *
 * Stance on foot 1, rolling without slip (eqs 3–4 with g_x = g_y = 0):
 *   x_h = x_f − L sin φ1 − r φ1,  y_h = L cos φ1 + r,   L = l − r.
 * Leg i's centre of mass: p_i = hip + d_i, d_i = (w cos φi + c sin φi,
 * w sin φi − c cos φi), e_i = ∂d_i/∂φi = (−w sin φi + c cos φi,
 * w cos φi + c sin φi), ∂e_i/∂φi = −d_i.  With H = ∂hip/∂φ1 =
 * (−(L cos φ1 + r), −L sin φ1) the TMT quantities in q = (φ1, φ2) are
 *   T = [A 0; 1 0; H e2; 0 1]  (rows: p1 (2), θ1, p2 (2), θ2), A = H + e1,
 *   h = Ṫ q̇:  hip  (L sin φ1, −L cos φ1) φ̇1²,  leg i: hip − d_i φ̇i²,
 *   M̄ = Tᵀ M T:  M11 = m(|A|² + |H|²) + I,  M12 = m H·e2,  M22 = m(w²+c²) + I,
 *   f̄ = Tᵀ(f_g − M h):  f̄1 = m[A·(g − h1) + H·(g − h2)],  f̄2 = m e2·(g − h2),
 * g = (g sin γ, −g cos γ) in the slope frame.  The normal force of foot 1 is
 * the total mass times the CoM acceleration along y minus the weight:
 *   λ_n = m (p̈1y + p̈2y) − 2 m g_y.
 * Heel strike of foot 2: the impulse acts at the foot-2 contact, so the
 * generalized momentum of the new stance coordinates (a, b) = (φ2, φ1) is
 * conserved: M̄(a, b) (ȧ, ḃ)⁺ = T(a, b)ᵀ M ẋ⁻ (ẋ⁻ the CoM velocities before
 * the impact, legs matched physically) — eq (6) with the foot-2 rows,
 * reduced by hand.  The result is already mirrored: leg 1 stands again. */
#include "tests/bench/compass_hand.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

struct ch_map {
  ch_params p;
  mbd_sim_opts o;
  mbd_integ *integ;
  double L, gx, gy, M22;
  double yi[4];
};

void ch_params_table1(ch_params *p)
{
  p->g = 9.81;
  p->gamma = 0.01;
  p->l = 0.4;
  p->r = 0.1;
  p->c = 0.1;
  p->w = 0.0;
  p->m = 1.0;
  p->I = 0.01;
}

ch_map *ch_map_alloc(const ch_params *p, const mbd_sim_opts *o, mbd_err *err)
{
  ch_map *h = calloc(1, sizeof *h);
  if (!h) {
    mbd_err_set(err, MBD_ENOMEM, "out of memory");
    return NULL;
  }
  h->p = *p;
  if (o) h->o = *o;
  else mbd_sim_opts_default(&h->o);
  if (!(h->o.step_time_max > 0.0)) h->o.step_time_max = 10.0;
  h->L = p->l - p->r;
  h->gx = p->g * sin(p->gamma);
  h->gy = -p->g * cos(p->gamma);
  h->M22 = p->m * (p->w * p->w + p->c * p->c) + p->I;
  if (!(h->integ = mbd_integ_alloc(h->o.method, 4, err))) {
    free(h);
    return NULL;
  }
  if (h->o.method == MBD_INTEG_DOPRI5) mbd_integ_set_tol(h->integ, h->o.rtol, h->o.atol);
  return h;
}

void ch_map_free(ch_map *h)
{
  if (!h) return;
  mbd_integ_free(h->integ);
  free(h);
}

long ch_map_nfev(const ch_map *h) { return mbd_integ_nfev(h->integ); }

/* the dynamics with the constants of h precomputed */
static void eom(const ch_map *h, const double *y, double *acc, double *lam_n)
{
  const double L = h->L, w = h->p.w, c = h->p.c, m = h->p.m, I = h->p.I;
  const double gx = h->gx, gy = h->gy;
  double s1 = sin(y[0]), c1 = cos(y[0]), s2 = sin(y[1]), c2 = cos(y[1]);
  double u1s = y[2] * y[2], u2s = y[3] * y[3];
  double d1x = w * c1 + c * s1, d1y = w * s1 - c * c1;
  double d2x = w * c2 + c * s2, d2y = w * s2 - c * c2;
  double e1x = -w * s1 + c * c1, e1y = w * c1 + c * s1;
  double e2x = -w * s2 + c * c2, e2y = w * c2 + c * s2;
  double Hx = -(L * c1 + h->p.r), Hy = -L * s1;
  double Ax = Hx + e1x, Ay = Hy + e1y;
  double hHx = L * s1 * u1s, hHy = -L * c1 * u1s;
  double h1x = hHx - d1x * u1s, h1y = hHy - d1y * u1s;
  double h2x = hHx - d2x * u2s, h2y = hHy - d2y * u2s;
  double M11 = m * (Ax * Ax + Ay * Ay + Hx * Hx + Hy * Hy) + I;
  double M12 = m * (Hx * e2x + Hy * e2y), M22 = h->M22;
  double F1 = m * (Ax * (gx - h1x) + Ay * (gy - h1y) + Hx * (gx - h2x) + Hy * (gy - h2y));
  double F2 = m * (e2x * (gx - h2x) + e2y * (gy - h2y));
  double det = M11 * M22 - M12 * M12;
  double a1 = (M22 * F1 - M12 * F2) / det, a2 = (M11 * F2 - M12 * F1) / det;
  acc[0] = a1;
  acc[1] = a2;
  if (lam_n) {
    double p1y = Ay * a1 + h1y, p2y = Hy * a1 + e2y * a2 + h2y;
    *lam_n = m * (p1y + p2y) - 2.0 * m * gy;
  }
}

void ch_eom(const ch_params *p, const double y[4], double acc[2], double *lam_n)
{
  ch_map h;
  memset(&h, 0, sizeof h);
  h.p = *p;
  h.L = p->l - p->r;
  h.gx = p->g * sin(p->gamma);
  h.gy = -p->g * cos(p->gamma);
  h.M22 = p->m * (p->w * p->w + p->c * p->c) + p->I;
  eom(&h, y, acc, lam_n);
}

static int ode(void *ctx, double t, const double *y, double *dydt, mbd_err *err)
{
  (void)t;
  (void)err;
  dydt[0] = y[2];
  dydt[1] = y[3];
  eom(ctx, y, dydt + 2, NULL);
  return MBD_OK;
}

/* gap of foot 2 (eq 3 with y_h from foot 1) and its rate */
static double gap2(const ch_map *h, const double *y, double *rate)
{
  double L = h->L;
  double yh = L * cos(y[0]) + h->p.r;
  if (rate) *rate = -L * sin(y[0]) * y[2] + L * sin(y[1]) * y[3];
  return yh - L * cos(y[1]) - h->p.r;
}

/* as hybrid.c: interior minimum of the gap's cubic Hermite below 0, or -1 */
static double hermite_dip(double g0, double gd0, double g1, double gd1, double h)
{
  double m0 = gd0 * h, m1 = gd1 * h;
  double a = 2 * g0 + m0 - 2 * g1 + m1;
  double b = -3 * g0 - 2 * m0 + 3 * g1 - m1;
  double c = m0;
  double roots[2];
  int n = 0;
  if (fabs(a) > 1e-300) {
    double disc = 4 * b * b - 12 * a * c;
    if (disc >= 0) {
      double sq = sqrt(disc);
      roots[n++] = (-2 * b - sq) / (6 * a);
      roots[n++] = (-2 * b + sq) / (6 * a);
    }
  } else if (fabs(b) > 1e-300) {
    roots[n++] = -c / (2 * b);
  }
  double best = -1.0, bestv = 0.0;
  for (int i = 0; i < n; i++) {
    double sp = roots[i];
    if (!(sp > 0.0 && sp < 1.0)) continue;
    double v = ((a * sp + b) * sp + c) * sp + g0;
    double curv = 6 * a * sp + 2 * b;
    if (curv > 0 && v < bestv) {
      bestv = v;
      best = sp;
    }
  }
  return best;
}

static int gap_at(ch_map *h, double t, double *g, mbd_err *err)
{
  int rc = mbd_integ_interp(h->integ, t, h->yi, err);
  if (rc != MBD_OK) return rc;
  *g = gap2(h, h->yi, NULL);
  return MBD_OK;
}

/* Illinois on the interpolant, fa > 0 >= fb, to about 1e-14 s (as hybrid.c) */
static int locate(ch_map *h, double a, double fa, double b, double fb, double *root, mbd_err *err)
{
  int side = 0, rc;
  for (int it = 0; it < 200; it++) {
    double wd = b - a;
    if (wd <= 1e-14 + 4e-16 * fabs(b)) break;
    double c = (a * fb - b * fa) / (fb - fa);
    if (!(c > a && c < b)) c = 0.5 * (a + b);
    double fc;
    if ((rc = gap_at(h, c, &fc, err)) != MBD_OK) return rc;
    if (fc > 0.0) {
      a = c;
      fa = fc;
      if (side == 1) fb *= 0.5;
      side = 1;
    } else {
      b = c;
      fb = fc;
      if (side == -1) fa *= 0.5;
      side = -1;
      if (fc == 0.0) break;
    }
  }
  *root = b;
  return MBD_OK;
}

/* heel strike of foot 2 at state y (foot 1 standing); writes the mirrored
 * post-impact section values; returns 0, or 1 when the hind foot does not
 * separate or the impulse would pull (the walker stops) */
static int impact(const ch_map *h, const double *y, double *sv)
{
  const double L = h->L, w = h->p.w, c = h->p.c, m = h->p.m, I = h->p.I, r = h->p.r;
  double s1 = sin(y[0]), c1 = cos(y[0]), s2 = sin(y[1]), c2 = cos(y[1]);
  double u1 = y[2], u2 = y[3];
  /* CoM velocities before the impact (stance on foot 1) */
  double e1x = -w * s1 + c * c1, e1y = w * c1 + c * s1;
  double e2x = -w * s2 + c * c2, e2y = w * c2 + c * s2;
  double Hx = -(L * c1 + r), Hy = -L * s1;
  double v1x = (Hx + e1x) * u1, v1y = (Hy + e1y) * u1;
  double v2x = Hx * u1 + e2x * u2, v2y = Hy * u1 + e2y * u2;
  /* new stance leg a = physical leg 2, swing b = leg 1 */
  double Gx = -(L * c2 + r), Gy = -L * s2;   /* ∂hip/∂a under foot 2 */
  double Ax = Gx + e2x, Ay = Gy + e2y;
  double M11 = m * (Ax * Ax + Ay * Ay + Gx * Gx + Gy * Gy) + I;
  double M12 = m * (Gx * e1x + Gy * e1y), M22 = h->M22;
  double R1 = m * (Ax * v2x + Ay * v2y + Gx * v1x + Gy * v1y) + I * u2;
  double R2 = m * (e1x * v1x + e1y * v1y) + I * u1;
  double det = M11 * M22 - M12 * M12;
  double ad = (M22 * R1 - M12 * R2) / det, bd = (M11 * R2 - M12 * R1) / det;
  sv[0] = y[1];
  sv[1] = ad;
  sv[2] = bd;
  /* the normal impulse (momentum change along y) must push, and the hind
   * foot must leave the floor (as hybrid.c's active-set check) */
  double w1y = Gy * ad + e1y * bd, w2y = Ay * ad;   /* CoM velocities after */
  double imp = m * (w1y - v1y) + m * (w2y - v2y);
  double vmax = fmax(fmax(fabs(ad), fabs(bd)), fmax(fabs(Gx * ad), fabs(Gy * ad)));
  double hind = Gy * ad + L * s1 * bd;   /* gap rate of foot 1 after */
  if (!(imp > 0.0) || hind < -1e-9 * (1.0 + vmax) || vmax < 1e-12) return 1;
  return 0;
}

int ch_step_map(ch_map *h, const double v[3], double sv[3], mbd_step_info *info, mbd_err *err)
{
  const double L = h->L, r = h->p.r, lhalf = 0.5 * h->p.l;
  double y[4] = {v[0], -v[0], v[1], v[2]};
  double t = 0.0, dt = h->o.dt, g0, gd0, g1, gd1;
  int rc;
  memset(info, 0, sizeof *info);
  info->fail = -1;
  for (int i = 0; i < 3; i++)
    if (!isfinite(v[i])) return mbd_err_set(err, MBD_ENONFINITE, "section value %d is not finite", i);
  mbd_integ_reset(h->integ);
  g0 = gap2(h, y, &gd0);
  for (;;) {
    double t0 = t;
    if (t > h->o.step_time_max) {
      info->outcome = MBD_OUT_TIMEOUT;
      info->t_fail = t;
      return MBD_OK;
    }
    rc = mbd_integ_step(h->integ, ode, h, &t, y, &dt, 1e300, err);
    if (rc != MBD_OK) return rc;
    if (h->o.method == MBD_INTEG_RK4) dt = h->o.dt;
    g1 = gap2(h, y, &gd1);
    /* heel strike of foot 2 */
    if (g0 > 0.0) {
      double b = t, fb = g1;
      int cand = g1 <= 0.0;
      if (!cand) {
        double sp = hermite_dip(g0, gd0, g1, gd1, t - t0);
        if (sp >= 0.0) {
          b = t0 + sp * (t - t0);
          if ((rc = gap_at(h, b, &fb, err)) != MBD_OK) return rc;
          cand = !(fb > 0.0);
        }
      }
      if (cand) {
        double root;
        if ((rc = locate(h, t0, g0, b, fb, &root, err)) != MBD_OK) return rc;
        if ((rc = mbd_integ_interp(h->integ, root, h->yi, err)) != MBD_OK) return rc;
        const double *yr = h->yi;
        if (0.0 > yr[0] && yr[1] - yr[0] > 0.05) {
          /* step length: new foothold minus the old one (anchor 0) */
          double xh = -L * sin(yr[0]) - r * yr[0];
          info->length = xh + L * sin(yr[1]) + r * yr[1];
          info->period = root;
          if (impact(h, yr, sv)) {
            info->outcome = MBD_OUT_STOPPED;
            info->t_fail = root;
            return MBD_OK;
          }
          info->outcome = MBD_OUT_COMPLETED;
          return MBD_OK;
        }
      }
    }
    /* lift-off of foot 1 (liftoff="fail") and falls, at the step end */
    {
      double acc[2], lam;
      eom(h, y, acc, &lam);
      if (lam < 0.0) {
        info->outcome = MBD_OUT_LOST_CONTACT;
        info->fail = 0;
        info->t_fail = t;
        return MBD_OK;
      }
      if (L * cos(y[0]) + r < lhalf) {
        info->outcome = MBD_OUT_FAIL;
        info->fail = y[0] + y[1] < 0.0 ? 0 : 1;
        info->t_fail = t;
        return MBD_OK;
      }
    }
    g0 = g1;
    gd0 = gd1;
  }
}

static double norm3(const double *x) { return sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]); }

/* solve A x = b (3×3 column-major) by Gaussian elimination, partial pivoting */
static int solve3(double *A, double *b)
{
  int n = 3;
  for (int k = 0; k < n; k++) {
    int p = k;
    for (int i = k + 1; i < n; i++)
      if (fabs(A[i + k * n]) > fabs(A[p + k * n])) p = i;
    if (A[p + k * n] == 0.0) return 1;
    if (p != k) {
      for (int j = 0; j < n; j++) {
        double x = A[k + j * n];
        A[k + j * n] = A[p + j * n];
        A[p + j * n] = x;
      }
      double x = b[k];
      b[k] = b[p];
      b[p] = x;
    }
    for (int i = k + 1; i < n; i++) {
      double l = A[i + k * n] / A[k + k * n];
      for (int j = k; j < n; j++) A[i + j * n] -= l * A[k + j * n];
      b[i] -= l * b[k];
    }
  }
  for (int k = n - 1; k >= 0; k--) {
    double s = b[k];
    for (int j = k + 1; j < n; j++) s -= A[k + j * n] * b[j];
    b[k] = s / A[k + k * n];
  }
  return 0;
}

static int map_ok(ch_map *h, const double *v, double *sv, mbd_step_info *info, mbd_err *err)
{
  int rc = ch_step_map(h, v, sv, info, err);
  if (rc != MBD_OK) return rc;
  if (info->outcome != MBD_OUT_COMPLETED)
    return mbd_err_set(err, MBD_ENOCONV, "hand map: the step does not complete (%s)",
                       mbd_outcome_name(info->outcome));
  return MBD_OK;
}

int ch_fixedpoint(ch_map *h, double v[3], double tol, int max_iter, mbd_fp_result *res,
                  mbd_err *err)
{
  const int n = 3;
  double sv[3], r[3], A[9], dv[3], vt[3], svt[3], vp[3], sp[3];
  mbd_step_info info, infot;
  int rc;
  memset(res, 0, sizeof *res);
  if ((rc = map_ok(h, v, sv, &info, err)) != MBD_OK) return rc;
  for (int k = 0; k <= max_iter; k++) {
    for (int i = 0; i < n; i++) r[i] = sv[i] - v[i];
    double res_norm = norm3(r);
    for (int j = 0; j < n; j++) {
      double hj = 1e-7 * fmax(1.0, fabs(v[j]));
      memcpy(vp, v, sizeof vp);
      vp[j] = v[j] + hj;
      hj = vp[j] - v[j];
      if ((rc = map_ok(h, vp, sp, &infot, err)) != MBD_OK) return rc;
      for (int i = 0; i < n; i++) res->J[i + j * n] = (sp[i] - sv[i]) / hj;
    }
    for (int j = 0; j < n; j++)
      for (int i = 0; i < n; i++) A[i + j * n] = (i == j ? 1.0 : 0.0) - res->J[i + j * n];
    memcpy(dv, r, sizeof dv);
    if (solve3(A, dv)) return mbd_err_set(err, MBD_ESINGULAR, "hand fixed point: I − J singular");
    double step = norm3(dv);
    res->residual = res_norm;
    res->step = step;
    res->info = info;
    if (step < tol) {
      res->converged = 1;
      res->iterations = k;
      if ((rc = mbd_eig(n, res->J, res->re, res->im, res->vecs, err)) != MBD_OK) return rc;
      res->max_abs = 0.0;
      for (int i = 0; i < n; i++) res->max_abs = fmax(res->max_abs, hypot(res->re[i], res->im[i]));
      res->stable = res->max_abs < 1.0;
      return MBD_OK;
    }
    if (k == max_iter) break;
    double lam = 1.0;
    int accepted = 0;
    for (int half = 0; half <= 12; half++, lam *= 0.5) {
      for (int i = 0; i < n; i++) vt[i] = v[i] + lam * dv[i];
      rc = ch_step_map(h, vt, svt, &infot, err);
      if (rc != MBD_OK) return rc;
      if (infot.outcome == MBD_OUT_COMPLETED) {
        double rt[3];
        for (int i = 0; i < n; i++) rt[i] = svt[i] - vt[i];
        if (lam == 1.0 || norm3(rt) < res_norm) {
          accepted = 1;
          break;
        }
      }
    }
    if (!accepted) return mbd_err_set(err, MBD_ENOCONV, "hand fixed point: no step completes");
    memcpy(v, vt, sizeof vt);
    memcpy(sv, svt, sizeof svt);
    info = infot;
    res->iterations = k + 1;
  }
  return mbd_err_set(err, MBD_ENOCONV, "hand fixed point: no convergence in %d iterations", max_iter);
}
