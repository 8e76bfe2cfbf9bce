/* tests/bench/compass_alone.c — the stand-alone compass walker (see
 * compass_alone.h).  Nothing here comes from libmbd: this is the program a
 * researcher would write by hand for this one walker.
 *
 * Equations of motion, derived by hand (Lagrange / d'Alembert).  Slope frame:
 * x along the slope (downhill positive), y normal to it; gravity
 * g⃗ = (g sin γ, −g cos γ).  Angles φi of the legs counter-clockwise from the
 * slope normal; L = l − r.  Stance on foot 1, rolling without slip:
 *   hip  h⃗ = (x0 − L sin φ1 − r φ1,  L cos φ1 + r)
 *   ∂h⃗/∂φ1 = H = (−(L cos φ1 + r), −L sin φ1),  ∂H/∂φ1 = (L sin φ1, −L cos φ1).
 * Leg i's centre of mass p⃗i = h⃗ + d⃗i, d⃗i = (w cos φi + c sin φi,
 * w sin φi − c cos φi) (the offset (w, −c) rotated by φi); e⃗i = ∂d⃗i/∂φi =
 * (−w sin φi + c cos φi, w cos φi + c sin φi) and ∂e⃗i/∂φi = −d⃗i.  So
 *   ṗ1 = A φ̇1 with A = H + e1,         ṗ2 = H φ̇1 + e2 φ̇2,
 *   p̈1 = A φ̈1 + h1, h1 = (∂H/∂φ1 − d1) φ̇1²,
 *   p̈2 = H φ̈1 + e2 φ̈2 + h2, h2 = ∂H/∂φ1 φ̇1² − d2 φ̇2².
 * The contact force acts at the instantaneous contact point, which does not
 * move (rolling), so it does no virtual work and the virtual work of the
 * inertia and weight forces vanishes for each coordinate:
 *   Σk m (∂p⃗k/∂φj)·(p̈k − g⃗) + I φ̈j = 0,  j = 1, 2,
 * i.e. M q̈ = F with
 *   M11 = m(|A|² + |H|²) + I,  M12 = m H·e2,  M22 = m(w² + c²) + I,
 *   F1 = m[A·(g⃗ − h1) + H·(g⃗ − h2)],  F2 = m e2·(g⃗ − h2),
 * solved by Cramer's rule.  The normal force on foot 1 is the y-momentum
 * balance of the whole walker: λn = m(p̈1y + p̈2y) − 2 m g_y.
 *
 * Heel strike of foot 2 (perfectly inelastic, no slip; foot 1 is released):
 * the only impulse acts at the foot-2 contact point, so the momentum
 * conjugate to each coordinate of the new stance phase — a = φ2 (new stance
 * leg), b = φ1 — is conserved through the impact.  With G = ∂h⃗/∂a under
 * foot 2 = (−(L cos φ2 + r), −L sin φ2) and B = G + e2,
 *   M⁺ (ȧ, ḃ)ᵀ = ( m(B·v2 + G·v1) + I φ̇2,  m e1·v1 + I φ̇1 )ᵀ,
 * M⁺ the mass matrix above with the legs exchanged, v1, v2 the centre-of-
 * mass velocities before the impact.  The result is already mirrored
 * (leg 2 becomes "leg 1").  The impact is refused (the walker stops) when
 * the impulse m Σ Δṗy does not push or the hind foot would not leave.
 *
 * The event: the gap of foot 2, y_h − L cos φ2 − r = L (cos φ1 − cos φ2),
 * changes sign downwards at the end of a step or dips below zero inside it
 * (the cubic Hermite of the gap and its rate), located by Illinois on the
 * integrator's dense output to 1e-14 s, and accepted as heel strike when
 * φ1 < 0 and φ2 − φ1 > 0.05 (the model's guard).  Falls (hip below l/2) and
 * lift-off (λn < 0) are checked at the end of each step. */
#include "tests/bench/compass_alone.h"

#include <math.h>
#include <string.h>

void ca_init(ca_walker *w, int method, double dt, double tol)
{
  memset(w, 0, sizeof *w);
  w->g = 9.81;
  w->gamma = 0.01;
  w->l = 0.4;
  w->r = 0.1;
  w->c = 0.1;
  w->w = 0.0;
  w->m = 1.0;
  w->I = 0.01;
  w->L = w->l - w->r;
  w->gx = w->g * sin(w->gamma);
  w->gy = -w->g * cos(w->gamma);
  w->M22 = w->m * (w->w * w->w + w->c * w->c) + w->I;
  w->method = method;
  w->dt = dt;
  w->rtol = w->atol = tol;
  w->tmax = 10.0;
}

void ca_eom(const ca_walker *w, const double y[4], double acc[2], double *lam_n)
{
  const double L = w->L, ow = w->w, c = w->c, m = w->m, I = w->I, gx = w->gx, gy = w->gy;
  const double s1 = sin(y[0]), c1 = cos(y[0]), s2 = sin(y[1]), c2 = cos(y[1]);
  const double u1 = y[2] * y[2], u2 = y[3] * y[3];
  const double d1x = ow * c1 + c * s1, d1y = ow * s1 - c * c1;
  const double d2x = ow * c2 + c * s2, d2y = ow * s2 - c * c2;
  const double e1x = -d1y, e1y = d1x, e2x = -d2y, e2y = d2x;
  const double Hx = -(L * c1 + w->r), Hy = -L * s1, Ax = Hx + e1x, Ay = Hy + e1y;
  const double Cx = L * s1 * u1, Cy = -L * c1 * u1;   /* ∂H/∂φ1 φ̇1² */
  const double h1x = Cx - d1x * u1, h1y = Cy - d1y * u1;
  const double h2x = Cx - d2x * u2, h2y = Cy - d2y * u2;
  const double M11 = m * (Ax * Ax + Ay * Ay + Hx * Hx + Hy * Hy) + I;
  const double M12 = m * (Hx * e2x + Hy * e2y), M22 = w->M22;
  const double F1 = m * (Ax * (gx - h1x) + Ay * (gy - h1y) + Hx * (gx - h2x) + Hy * (gy - h2y));
  const double F2 = m * (e2x * (gx - h2x) + e2y * (gy - h2y));
  const double inv = 1.0 / (M11 * M22 - M12 * M12);
  const double a1 = (M22 * F1 - M12 * F2) * inv, a2 = (M11 * F2 - M12 * F1) * inv;
  acc[0] = a1;
  acc[1] = a2;
  if (lam_n) *lam_n = m * (Ay * a1 + h1y + Hy * a1 + e2y * a2 + h2y) - 2.0 * m * gy;
}

static void rhs(ca_walker *w, const double *y, double *f)
{
  f[0] = y[2];
  f[1] = y[3];
  ca_eom(w, y, f + 2, NULL);
  w->nfev++;
}

static int finite4(const double *y)
{
  return isfinite(y[0]) && isfinite(y[1]) && isfinite(y[2]) && isfinite(y[3]);
}

/* ---- RK4: fixed step, cubic Hermite dense output ------------------------ */

static void rk4_step(ca_walker *w, double t, double *y, double h)
{
  double k2[4], k3[4], k4[4], yt[4];
  if (!w->f1_ok) rhs(w, y, w->k1);
  else memcpy(w->k1, w->f1, sizeof w->k1);
  for (int i = 0; i < 4; i++) yt[i] = y[i] + 0.5 * h * w->k1[i];
  rhs(w, yt, k2);
  for (int i = 0; i < 4; i++) yt[i] = y[i] + 0.5 * h * k2[i];
  rhs(w, yt, k3);
  for (int i = 0; i < 4; i++) yt[i] = y[i] + h * k3[i];
  rhs(w, yt, k4);
  memcpy(w->dense[0], y, sizeof w->dense[0]);
  for (int i = 0; i < 4; i++) y[i] += h / 6.0 * (w->k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
  memcpy(w->dense[1], y, sizeof w->dense[1]);
  w->t0 = t;
  w->t1 = t + h;
  w->f1_ok = 0;   /* f(y1) only when an interpolation needs it */
}

/* ---- Dormand–Prince 5(4), Hairer's control, CONTD5 dense output --------- */

static const double
  A21 = 1.0 / 5.0, A31 = 3.0 / 40.0, A32 = 9.0 / 40.0,
  A41 = 44.0 / 45.0, A42 = -56.0 / 15.0, A43 = 32.0 / 9.0,
  A51 = 19372.0 / 6561.0, A52 = -25360.0 / 2187.0, A53 = 64448.0 / 6561.0, A54 = -212.0 / 729.0,
  A61 = 9017.0 / 3168.0, A62 = -355.0 / 33.0, A63 = 46732.0 / 5247.0, A64 = 49.0 / 176.0,
  A65 = -5103.0 / 18656.0,
  B1 = 35.0 / 384.0, B3 = 500.0 / 1113.0, B4 = 125.0 / 192.0, B5 = -2187.0 / 6784.0,
  B6 = 11.0 / 84.0,
  E1 = 71.0 / 57600.0, E3 = -71.0 / 16695.0, E4 = 71.0 / 1920.0, E5 = -17253.0 / 339200.0,
  E6 = 22.0 / 525.0, E7 = -1.0 / 40.0,
  D1 = -12715105075.0 / 11282082432.0, D3 = 87487479700.0 / 32700410799.0,
  D4 = -10690763975.0 / 1880347072.0, D5 = 701980252875.0 / 199316789632.0,
  D6 = -1453857185.0 / 822651844.0, D7 = 69997945.0 / 29380423.0;

/* one accepted step from (t, y) trying *h first; 0, or 1 on underflow */
static int dopri_step(ca_walker *w, double t, double *y, double *h)
{
  double k2[4], k3[4], k4[4], k5[4], k6[4], k7[4], yt[4], yn[4], *k1 = w->k1;
  double hh = *h;
  int rejected = 0;
  if (!w->f1_ok) rhs(w, y, k1);
  else memcpy(k1, w->f1, sizeof w->f1);
  if (!(hh > 0.0)) {   /* a crude initial step: |h y'| ~ 1e-2 tol^(1/5) */
    double n = 0.0;
    for (int i = 0; i < 4; i++) n = fmax(n, fabs(k1[i]) / (w->atol + w->rtol * fabs(y[i])));
    hh = n > 0.0 ? 0.01 * pow(n, -0.2) : 1e-3;
    hh = fmin(hh, 0.1);
  }
  for (;;) {
    if (hh < 1e-14 * fmax(1.0, fabs(t))) return 1;
    for (int i = 0; i < 4; i++) yt[i] = y[i] + hh * A21 * k1[i];
    rhs(w, yt, k2);
    for (int i = 0; i < 4; i++) yt[i] = y[i] + hh * (A31 * k1[i] + A32 * k2[i]);
    rhs(w, yt, k3);
    for (int i = 0; i < 4; i++) yt[i] = y[i] + hh * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
    rhs(w, yt, k4);
    for (int i = 0; i < 4; i++)
      yt[i] = y[i] + hh * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
    rhs(w, yt, k5);
    for (int i = 0; i < 4; i++)
      yt[i] = y[i] + hh * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
    rhs(w, yt, k6);
    for (int i = 0; i < 4; i++)
      yn[i] = y[i] + hh * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i]);
    rhs(w, yn, k7);
    double sum = 0.0;
    for (int i = 0; i < 4; i++) {
      double e = hh * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
      e /= w->atol + w->rtol * fmax(fabs(y[i]), fabs(yn[i]));
      sum += e * e;
    }
    double err = sqrt(0.25 * sum);
    if (!isfinite(err)) err = 1e10;
    double fac11 = pow(err, 0.2 - 0.75 * 0.04);
    if (err <= 1.0) {
      double fac = fac11 / pow(w->facold, 0.04) / 0.9;
      fac = fmax(0.1, fmin(5.0, fac));
      double hnew = hh / fac;
      if (rejected) hnew = fmin(hnew, hh);
      w->facold = fmax(err, 1e-4);
      for (int i = 0; i < 4; i++) {
        double dy = yn[i] - y[i], bspl = hh * k1[i] - dy;
        w->dense[0][i] = y[i];
        w->dense[1][i] = dy;
        w->dense[2][i] = bspl;
        w->dense[3][i] = dy - hh * k7[i] - bspl;
        w->dense[4][i] = hh * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] +
                               D7 * k7[i]);
      }
      memcpy(w->f1, k7, sizeof w->f1);
      w->f1_ok = 1;
      memcpy(y, yn, sizeof yn);
      w->t0 = t;
      w->t1 = t + hh;
      *h = hnew;
      return 0;
    }
    hh /= fmin(5.0, fac11 / 0.9);
    rejected = 1;
  }
}

/* the state at t in the last step */
static void dense(ca_walker *w, double t, double *y)
{
  double h = w->t1 - w->t0, th = (t - w->t0) / h, th1 = 1.0 - th;
  if (w->method == CA_DOPRI) {
    for (int i = 0; i < 4; i++)
      y[i] = w->dense[0][i] +
             th * (w->dense[1][i] +
                   th1 * (w->dense[2][i] + th * (w->dense[3][i] + th1 * w->dense[4][i])));
    return;
  }
  if (!w->f1_ok) {   /* the end slope, reused as the next step's k1 */
    rhs(w, w->dense[1], w->f1);
    w->f1_ok = 1;
  }
  for (int i = 0; i < 4; i++) {
    double y0 = w->dense[0][i], y1 = w->dense[1][i];
    double h00 = (1.0 + 2.0 * th) * th1 * th1, h10 = th * th1 * th1;
    double h01 = th * th * (3.0 - 2.0 * th), h11 = -th * th * th1;
    y[i] = h00 * y0 + h10 * h * w->k1[i] + h01 * y1 + h11 * h * w->f1[i];
  }
}

/* ---- the step map ------------------------------------------------------- */

static double gap(const ca_walker *w, const double *y, double *rate)
{
  if (rate) *rate = w->L * (sin(y[1]) * y[3] - sin(y[0]) * y[2]);
  return w->L * (cos(y[0]) - cos(y[1]));
}

/* where in (0, 1) the cubic Hermite of the gap over a step of length h has
 * a minimum below zero, or −1 */
static double dip(double g0, double r0, double g1, double r1, double h)
{
  double m0 = r0 * h, m1 = r1 * h;
  double a = 2.0 * g0 + m0 - 2.0 * g1 + m1, b = -3.0 * g0 - 2.0 * m0 + 3.0 * g1 - m1, c = m0;
  double s[2], best = -1.0, vbest = 0.0;
  int n = 0;
  if (fabs(a) > 1e-300) {
    double disc = b * b - 3.0 * a * c;   /* roots of 3a s² + 2b s + c */
    if (disc >= 0.0) {
      s[n++] = (-b - sqrt(disc)) / (3.0 * a);
      s[n++] = (-b + sqrt(disc)) / (3.0 * a);
    }
  } else if (fabs(b) > 1e-300) {
    s[n++] = -c / (2.0 * b);
  }
  for (int i = 0; i < n; i++) {
    if (!(s[i] > 0.0 && s[i] < 1.0)) continue;
    double v = ((a * s[i] + b) * s[i] + c) * s[i] + g0;
    if (6.0 * a * s[i] + 2.0 * b > 0.0 && v < vbest) {
      vbest = v;
      best = s[i];
    }
  }
  return best;
}

/* Illinois on the dense output, gap(a) > 0 >= gap(b) */
static double locate(ca_walker *w, double a, double fa, double b, double fb)
{
  double y[4];
  int side = 0;
  for (int it = 0; it < 200 && b - a > 1e-14 + 4e-16 * fabs(b); it++) {
    double c = (a * fb - b * fa) / (fb - fa);
    if (!(c > a && c < b)) c = 0.5 * (a + b);
    dense(w, c, y);
    double fc = gap(w, y, NULL);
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
  return b;
}

/* the heel-strike impact at y; mirrored section values in sv; 0, or 1 when
 * the walker stops */
static int impact(const ca_walker *w, const double *y, double *sv)
{
  const double L = w->L, ow = w->w, c = w->c, m = w->m, I = w->I, r = w->r;
  const double s1 = sin(y[0]), c1 = cos(y[0]), s2 = sin(y[1]), c2 = cos(y[1]);
  const double e1x = -ow * s1 + c * c1, e1y = ow * c1 + c * s1;
  const double e2x = -ow * s2 + c * c2, e2y = ow * c2 + c * s2;
  const double Hx = -(L * c1 + r), Hy = -L * s1;
  const double v1x = (Hx + e1x) * y[2], v1y = (Hy + e1y) * y[2];
  const double v2x = Hx * y[2] + e2x * y[3], v2y = Hy * y[2] + e2y * y[3];
  const double Gx = -(L * c2 + r), Gy = -L * s2, Bx = Gx + e2x, By = Gy + e2y;
  const double M11 = m * (Bx * Bx + By * By + Gx * Gx + Gy * Gy) + I;
  const double M12 = m * (Gx * e1x + Gy * e1y), M22 = w->M22;
  const double R1 = m * (Bx * v2x + By * v2y + Gx * v1x + Gy * v1y) + I * y[3];
  const double R2 = m * (e1x * v1x + e1y * v1y) + I * y[2];
  const double inv = 1.0 / (M11 * M22 - M12 * M12);
  const double ad = (M22 * R1 - M12 * R2) * inv, bd = (M11 * R2 - M12 * R1) * inv;
  sv[0] = y[1];
  sv[1] = ad;
  sv[2] = bd;
  double imp = m * (By * ad - v2y) + m * (Gy * ad + e1y * bd - v1y);
  double vmax = fmax(fmax(fabs(ad), fabs(bd)), fmax(fabs(Gx * ad), fabs(Gy * ad)));
  double hind = Gy * ad + L * s1 * bd;
  return !(imp > 0.0) || hind < -1e-9 * (1.0 + vmax) || vmax < 1e-12;
}

int ca_step_map(ca_walker *w, const double v[3], double sv[3], double *period, double *length)
{
  double y[4] = {v[0], -v[0], v[1], v[2]}, t = 0.0, h = w->method == CA_RK4 ? w->dt : 0.0;
  double g0, r0, g1, r1, yr[4];
  if (!isfinite(v[0]) || !isfinite(v[1]) || !isfinite(v[2])) return CA_ERROR;
  w->f1_ok = 0;
  w->facold = 1e-4;
  g0 = gap(w, y, &r0);
  for (;;) {
    const double ts = t;
    if (t > w->tmax) return CA_TIMEOUT;
    if (w->method == CA_RK4) rk4_step(w, t, y, h);
    else if (dopri_step(w, t, y, &h)) return CA_ERROR;
    t = w->t1;
    if (!finite4(y)) return CA_ERROR;
    g1 = gap(w, y, &r1);
    if (g0 > 0.0) {
      double b = t, fb = g1;
      int cand = g1 <= 0.0;
      if (!cand) {
        double s = dip(g0, r0, g1, r1, t - ts);
        if (s >= 0.0) {
          b = ts + s * (t - ts);
          dense(w, b, yr);
          fb = gap(w, yr, NULL);
          cand = !(fb > 0.0);
        }
      }
      if (cand) {
        double root = locate(w, ts, g0, b, fb);
        dense(w, root, yr);
        if (0.0 > yr[0] && yr[1] - yr[0] > 0.05) {
          double xh = -w->L * sin(yr[0]) - w->r * yr[0];
          *length = xh + w->L * sin(yr[1]) + w->r * yr[1];
          *period = root;
          return impact(w, yr, sv) ? CA_STOPPED : CA_COMPLETED;
        }
      }
    }
    double acc[2], lam;
    ca_eom(w, y, acc, &lam);
    if (lam < 0.0) return CA_LIFTOFF;
    if (w->L * cos(y[0]) + w->r < 0.5 * w->l) return CA_FELL;
    g0 = g1;
    r0 = r1;
  }
}

/* ---- Newton, 3×3 algebra ------------------------------------------------ */

static double norm3(const double *x) { return sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]); }

/* A x = b by Gaussian elimination with partial pivoting (A column-major,
 * overwritten); 1 when singular */
static int solve3(double *A, double *b)
{
  for (int k = 0; k < 3; k++) {
    int p = k;
    for (int i = k + 1; i < 3; i++)
      if (fabs(A[i + 3 * k]) > fabs(A[p + 3 * k])) p = i;
    if (A[p + 3 * k] == 0.0) return 1;
    for (int j = 0; j < 3; j++) {
      double x = A[k + 3 * j];
      A[k + 3 * j] = A[p + 3 * j];
      A[p + 3 * j] = x;
    }
    double x = b[k];
    b[k] = b[p];
    b[p] = x;
    for (int i = k + 1; i < 3; i++) {
      double f = A[i + 3 * k] / A[k + 3 * k];
      for (int j = k; j < 3; j++) A[i + 3 * j] -= f * A[k + 3 * j];
      b[i] -= f * b[k];
    }
  }
  for (int k = 2; k >= 0; k--) {
    double s = b[k];
    for (int j = k + 1; j < 3; j++) s -= A[k + 3 * j] * b[j];
    b[k] = s / A[k + 3 * k];
  }
  return 0;
}

/* λ³ + a λ² + b λ + c = 0: one real root by bisection and Newton, then the
 * quadratic of the deflated polynomial */
void ca_eig3(const double J[9], double re[3], double im[3])
{
#define E(i, j) J[(i) + 3 * (j)]
  double tr = E(0, 0) + E(1, 1) + E(2, 2);
  double m2 = E(0, 0) * E(1, 1) - E(0, 1) * E(1, 0) + E(0, 0) * E(2, 2) - E(0, 2) * E(2, 0) +
              E(1, 1) * E(2, 2) - E(1, 2) * E(2, 1);
  double det = E(0, 0) * (E(1, 1) * E(2, 2) - E(1, 2) * E(2, 1)) -
               E(0, 1) * (E(1, 0) * E(2, 2) - E(1, 2) * E(2, 0)) +
               E(0, 2) * (E(1, 0) * E(2, 1) - E(1, 1) * E(2, 0));
#undef E
  double a = -tr, b = m2, c = -det;
  double B = 1.0 + fmax(fabs(a), fmax(fabs(b), fabs(c)));
  double lo = -B, hi = B;   /* p(lo) < 0 < p(hi) */
  for (int it = 0; it < 200 && hi - lo > 0.0; it++) {
    double mid = 0.5 * (lo + hi);
    if (mid == lo || mid == hi) break;
    double p = ((mid + a) * mid + b) * mid + c;
    if (p < 0.0) lo = mid;
    else hi = mid;
  }
  double x = 0.5 * (lo + hi);
  for (int it = 0; it < 3; it++) {
    double p = ((x + a) * x + b) * x + c, dp = (3.0 * x + 2.0 * a) * x + b;
    if (dp == 0.0) break;
    x -= p / dp;
  }
  /* p(λ) = (λ − x)(λ² + q1 λ + q0) */
  double q1 = a + x, q0 = b + x * q1;
  double disc = 0.25 * q1 * q1 - q0;
  re[0] = x;
  im[0] = 0.0;
  if (disc >= 0.0) {
    double s = sqrt(disc), r1 = -0.5 * q1 - copysign(s, q1);
    re[1] = r1;
    re[2] = r1 != 0.0 ? q0 / r1 : 0.0;
    im[1] = im[2] = 0.0;
  } else {
    re[1] = re[2] = -0.5 * q1;
    im[1] = sqrt(-disc);
    im[2] = -im[1];
  }
}

int ca_fixedpoint(ca_walker *w, double v[3], double tol, int max_iter, double J[9],
                  double re[3], double im[3], int *iterations)
{
  double sv[3], r[3], A[9], dv[3], vt[3], svt[3], vp[3], sp[3], per, len;
  *iterations = 0;
  if (ca_step_map(w, v, sv, &per, &len) != CA_COMPLETED) return 1;
  for (int k = 0; k <= max_iter; k++) {
    for (int i = 0; i < 3; i++) r[i] = sv[i] - v[i];
    double rn = norm3(r);
    for (int j = 0; j < 3; j++) {
      double hj = 1e-7 * fmax(1.0, fabs(v[j]));
      memcpy(vp, v, sizeof vp);
      vp[j] = v[j] + hj;
      hj = vp[j] - v[j];
      if (ca_step_map(w, vp, sp, &per, &len) != CA_COMPLETED) return 1;
      for (int i = 0; i < 3; i++) J[i + 3 * j] = (sp[i] - sv[i]) / hj;
    }
    for (int i = 0; i < 9; i++) A[i] = (i % 4 == 0 ? 1.0 : 0.0) - J[i];
    memcpy(dv, r, sizeof dv);
    if (solve3(A, dv)) return 1;
    if (norm3(dv) < tol) {
      *iterations = k;
      ca_eig3(J, re, im);
      return 0;
    }
    if (k == max_iter) break;
    double lam = 1.0;
    int ok = 0;
    for (int half = 0; half <= 12 && !ok; half++, lam *= 0.5) {
      for (int i = 0; i < 3; i++) vt[i] = v[i] + lam * dv[i];
      if (ca_step_map(w, vt, svt, &per, &len) != CA_COMPLETED) continue;
      double rt[3] = {svt[0] - vt[0], svt[1] - vt[1], svt[2] - vt[2]};
      ok = lam == 1.0 || norm3(rt) < rn;
    }
    if (!ok) return 1;
    memcpy(v, vt, sizeof vt);
    memcpy(sv, svt, sizeof svt);
    *iterations = k + 1;
  }
  return 1;
}

/* ---- basin cell --------------------------------------------------------- */

static double dist3(const double *a, const double *b)
{
  double d = 0.0;
  for (int i = 0; i < 3; i++) {
    double e = fabs(a[i] - b[i]);
    if (!(e <= d)) d = e;
  }
  return d;
}

int ca_basin_cell(ca_walker *w, const double v0[3], const double vstar[3], int steps, double tol,
                  int *nsteps)
{
  enum { MAXP = 4 };
  double hist[MAXP + 1][3], v[3], sv[3], per, len, sep = 1e3 * tol;
  memcpy(v, v0, sizeof v);
  memcpy(hist[0], v, sizeof v);
  *nsteps = 0;
  if (dist3(v, vstar) < tol) return CA_B_CONVERGED;
  for (int k = 1; k <= steps; k++) {
    int out = ca_step_map(w, v, sv, &per, &len);
    *nsteps = k;
    if (out == CA_ERROR) return CA_B_ERROR;
    if (out != CA_COMPLETED) return CA_B_FELL;
    if (!isfinite(sv[0]) || !isfinite(sv[1]) || !isfinite(sv[2])) return CA_B_ERROR;
    memcpy(v, sv, sizeof v);
    double ds = dist3(v, vstar);
    if (ds < tol) return CA_B_CONVERGED;
    if (ds >= sep)
      for (int p = 1; p <= MAXP && p <= k; p++)
        if (dist3(v, hist[(k - p) % (MAXP + 1)]) < tol) return CA_B_OTHER_CYCLE;
    memcpy(hist[k % (MAXP + 1)], v, sizeof v);
  }
  return CA_B_UNDECIDED;
}
