/* tests/test_compile.c — the model compiler (TMT equations) and the engine at
 * one instant, on models whose equations are known by hand.
 *
 *  - tc-compass.xml (a compass walker with unequal legs): M̄ and f̄ against
 *    the closed form derived below, at random states and random parameters
 *    (set through d->p: parameters are tape inputs);
 *  - tc-dpend.xml (a double pendulum): q̈ against the textbook equations;
 *  - energy conservation under RK4 in free motion (both models);
 *  - M̄ symmetric positive definite, ½ q̇ᵀM̄q̇ = kinetic energy;
 *  - contact forces of static postures against Newton–Euler by hand;
 *  - D and D2 against finite differences of g;
 *  - models/compass.xml: the dependent coordinates of Table 2 of the paper;
 *  - the dense and CHOLMOD backends agree.
 *
 * Hand derivation for the compass walker, q = (xh, yh, φ1, φ2).  Leg i has
 * CoM  x_i = xh + w_i cos φ_i + c_i sin φ_i,  y_i = yh + w_i sin φ_i − c_i cos φ_i,
 * and body angle θ_i = φ_i.  With
 *     a_i = ∂x_i/∂φ_i = −w_i sin φ_i + c_i cos φ_i,
 *     b_i = ∂y_i/∂φ_i =  w_i cos φ_i + c_i sin φ_i,
 * the rows of T for leg i are  x_i: (1, 0, a_i δ_i),  y_i: (0, 1, b_i δ_i),
 * θ_i: (0, 0, δ_i)  (δ_i the unit row on φ_i), so  M̄ = TᵀMT  is
 *     M̄[xh,xh] = M̄[yh,yh] = m1 + m2,       M̄[xh,yh] = 0,
 *     M̄[xh,φi] = m_i a_i,  M̄[yh,φi] = m_i b_i,
 *     M̄[φi,φi] = m_i (w_i² + c_i²) + I_i,  M̄[φ1,φ2] = 0.
 * The convective accelerations h = (∂(T q̇)/∂q) q̇ are
 *     h_xi = −b_i φ̇_i²,  h_yi = a_i φ̇_i²,  h_θi = 0,
 * gravity is f_i = m_i g (sin γ, −cos γ) on (x_i, y_i), so with
 *     F_xi = m_i (g sin γ + b_i φ̇_i²),  F_yi = −m_i (g cos γ + a_i φ̇_i²),
 * f̄ = Tᵀ(f − M h) is
 *     f̄[xh] = F_x1 + F_x2,  f̄[yh] = F_y1 + F_y2,
 *     f̄[φi] = a_i F_xi + b_i F_yi = m_i g (a_i sin γ − b_i cos γ)
 * (the φ̇² terms cancel in f̄[φi]). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

/* ------------------------------------------------------------ helpers */

static uint64_t rng_state = 0x9e3779b97f4a7c15ull;
static double urand(double lo, double hi)
{
  rng_state ^= rng_state << 13;
  rng_state ^= rng_state >> 7;
  rng_state ^= rng_state << 17;
  return lo + (hi - lo) * ((double)(rng_state >> 11) / 9007199254740992.0);
}
/* a value of random sign with |v| in [lo, hi] */
static double srand_mag(double lo, double hi) { return (urand(0, 1) < 0.5 ? -1 : 1) * urand(lo, hi); }

static mbd_model *load(const char *rel)
{
  char path[1024];
  mbd_err err;
  snprintf(path, sizeof path, "%s/%s", MBD_SRCDIR, rel);
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  if (!m) tap_diag("loading %s: %s", path, err.msg);
  return m;
}

static int P(const mbd_model *m, const char *name)
{
  int k = mbd_model_find_p(m, name);
  if (k < 0) {
    tap_diag("parameter %s not found", name);
    exit(99);
  }
  return k;
}
static int Q(const mbd_model *m, const char *name)
{
  int k = mbd_model_find_q(m, name);
  if (k < 0) {
    tap_diag("coordinate %s not found", name);
    exit(99);
  }
  return k;
}

/* Dense symmetric M̄ (column-major nq×nq) from the CSC lower values in d->dyn. */
static void assemble_mbar(const mbd_model *m, const mbd_data *d, double *A)
{
  int nq = m->nq;
  memset(A, 0, (size_t)nq * nq * sizeof *A);
  for (int j = 0; j < nq; j++)
    for (int k = m->mbar_colptr[j]; k < m->mbar_colptr[j + 1]; k++) {
      int i = m->mbar_rowidx[k];
      A[i + j * nq] = d->dyn[m->dyn.mbar + k];
      A[j + i * nq] = d->dyn[m->dyn.mbar + k];
    }
}

/* Plain Cholesky; returns 0 on success, else 1 + failing column. */
static int cholesky(int n, const double *A, double *L)
{
  memcpy(L, A, (size_t)n * n * sizeof *L);
  for (int j = 0; j < n; j++) {
    double s = L[j + j * n];
    for (int k = 0; k < j; k++) s -= L[j + k * n] * L[j + k * n];
    if (!(s > 0)) return j + 1;
    s = sqrt(s);
    L[j + j * n] = s;
    for (int i = j + 1; i < n; i++) {
      double t = L[i + j * n];
      for (int k = 0; k < j; k++) t -= L[i + k * n] * L[j + k * n];
      L[i + j * n] = t / s;
    }
  }
  return 0;
}

static double max_abs(int n, const double *v)
{
  double s = 0;
  for (int i = 0; i < n; i++)
    if (fabs(v[i]) > s) s = fabs(v[i]);
  return s;
}

/* ------------------------------------------------ compass: hand TMT */

typedef struct {
  double g, gamma, m[2], I[2], c[2], w[2];
} compass_par;

static void compass_set_params(const mbd_model *m, mbd_data *d, const compass_par *cp)
{
  d->p[P(m, "g")] = cp->g;
  d->p[P(m, "gamma")] = cp->gamma;
  d->p[P(m, "m1")] = cp->m[0];
  d->p[P(m, "m2")] = cp->m[1];
  d->p[P(m, "I1")] = cp->I[0];
  d->p[P(m, "I2")] = cp->I[1];
  d->p[P(m, "c1")] = cp->c[0];
  d->p[P(m, "c2")] = cp->c[1];
  d->p[P(m, "w1")] = cp->w[0];
  d->p[P(m, "w2")] = cp->w[1];
  d->dyn_valid = 0;
}

/* Hand M̄ (dense, column-major, in the model's coordinate order) and f̄. */
static void compass_hand(const mbd_model *m, const compass_par *cp, const double *q,
                         const double *qd, double *M, double *f)
{
  int nq = m->nq, ix = Q(m, "xh"), iy = Q(m, "yh"), ip[2] = {Q(m, "phi1"), Q(m, "phi2")};
  double sg = sin(cp->gamma), cg = cos(cp->gamma);
  memset(M, 0, (size_t)nq * nq * sizeof *M);
  memset(f, 0, (size_t)nq * sizeof *f);
#define MM(i, j) M[(i) + (j) * nq]
  MM(ix, ix) = MM(iy, iy) = cp->m[0] + cp->m[1];
  for (int i = 0; i < 2; i++) {
    double ph = q[ip[i]], w = cp->w[i], c = cp->c[i], mi = cp->m[i];
    double a = -w * sin(ph) + c * cos(ph), b = w * cos(ph) + c * sin(ph);
    double pd2 = qd[ip[i]] * qd[ip[i]];
    MM(ix, ip[i]) = MM(ip[i], ix) = mi * a;
    MM(iy, ip[i]) = MM(ip[i], iy) = mi * b;
    MM(ip[i], ip[i]) = mi * (w * w + c * c) + cp->I[i];
    double Fx = mi * (cp->g * sg + b * pd2), Fy = -mi * (cp->g * cg + a * pd2);
    f[ix] += Fx;
    f[iy] += Fy;
    f[ip[i]] = mi * cp->g * (a * sg - b * cg);
  }
#undef MM
}

static void random_compass_par(compass_par *cp)
{
  cp->g = urand(9.0, 10.5);
  cp->gamma = urand(-0.12, 0.12);
  for (int i = 0; i < 2; i++) {
    cp->m[i] = urand(0.4, 3.1);
    cp->I[i] = urand(0.004, 0.09);
    cp->c[i] = urand(0.03, 0.31);
    cp->w[i] = srand_mag(0.007, 0.093);
  }
}

static void test_compass_tmt(void)
{
  mbd_model *m = load("tests/models/tc-compass.xml");
  mbd_err err;
  if (!tap_ok(m != NULL, "tc-compass.xml compiles")) return;
  mbd_data *d = mbd_data_alloc(m, &err);
  int nq = m->nq;
  double M[16], f[4], A[16];
  tap_ok(nq == 4 && m->nc == 3 && m->ncomp == 5, "tc-compass: nq = %d (4), nc = %d (3), ncomp = %d (5)",
         nq, m->nc, m->ncomp);
  /* CSC lower pattern: sorted rows >= column, diagonal first */
  int pat_ok = m->mbar_colptr[0] == 0 && m->mbar_colptr[nq] == m->mbar_nnz;
  for (int j = 0; j < nq && pat_ok; j++) {
    if (m->mbar_colptr[j + 1] <= m->mbar_colptr[j] || m->mbar_rowidx[m->mbar_colptr[j]] != j) pat_ok = 0;
    for (int k = m->mbar_colptr[j] + 1; k < m->mbar_colptr[j + 1]; k++)
      if (m->mbar_rowidx[k] <= m->mbar_rowidx[k - 1]) pat_ok = 0;
  }
  tap_ok(pat_ok, "M̄ pattern is a valid lower CSC pattern (nnz %d)", m->mbar_nnz);
  tap_ok(m->mbar_nnz == 8, "M̄ pattern leaves out the structural zeros xh-yh and phi1-phi2 (nnz %d, 8 expected)",
         m->mbar_nnz);

  double worst_m = 0, worst_f = 0;
  for (int t = 0; t < 12; t++) {
    compass_par cp;
    random_compass_par(&cp);
    compass_set_params(m, d, &cp);
    for (int i = 0; i < nq; i++) {
      d->q[i] = urand(-1.2, 1.2);
      d->qd[i] = urand(-3.3, 3.3);
    }
    d->q[Q(m, "yh")] = urand(0.6, 1.4);   /* above the floor: free flight */
    memset(d->active, 0, (size_t)m->nc);
    int rc = mbd_forward(m, d, &err);
    if (!tap_ok(rc == MBD_OK, "state %d: mbd_forward (%s)", t, rc ? err.msg : "ok")) continue;
    compass_hand(m, &cp, d->q, d->qd, M, f);
    assemble_mbar(m, d, A);
    double em = 0, ef = 0;
    for (int i = 0; i < nq * nq; i++) em = fmax(em, fabs(A[i] - M[i]));
    for (int i = 0; i < nq; i++) ef = fmax(ef, fabs(d->dyn[m->dyn.fbar + i] - f[i]));
    em /= max_abs(nq * nq, M);
    ef /= max_abs(nq, f);
    worst_m = fmax(worst_m, em);
    worst_f = fmax(worst_f, ef);
    tap_ok(em <= 1e-12, "state %d (gamma %.4f, w %.4f %.4f, m %.3f %.3f): M̄ = hand TᵀMT, rel err %.2e", t,
           cp.gamma, cp.w[0], cp.w[1], cp.m[0], cp.m[1], em);
    tap_ok(ef <= 1e-12, "state %d: f̄ = hand Tᵀ(f − M h), rel err %.2e", t, ef);
  }
  tap_diag("compass TMT: worst relative error M̄ %.2e, f̄ %.2e", worst_m, worst_f);
  mbd_data_free(d);
  mbd_model_free(m);
}

/* ------------------------------------------- double pendulum: textbook */

typedef struct {
  double g, L1, a1, a2, m1, m2, I1, I2;
} dp_par;

/* Textbook equations in absolute angles φ1 = q1, φ2 = q1 + q2 (from the
 * downward vertical), link i with CoM a_i from its pivot:
 *   (I1 + m1 a1² + m2 L1²) φ̈1 + m2 L1 a2 cos(φ1−φ2) φ̈2
 *        = −m2 L1 a2 sin(φ1−φ2) φ̇2² − (m1 a1 + m2 L1) g sin φ1
 *   m2 L1 a2 cos(φ1−φ2) φ̈1 + (I2 + m2 a2²) φ̈2
 *        =  m2 L1 a2 sin(φ1−φ2) φ̇1² − m2 a2 g sin φ2
 * returns q̈ (relative coordinates). */
static void dp_textbook(const dp_par *p, const double *q, const double *qd, double *qdd)
{
  double f1 = q[0], f2 = q[0] + q[1], w1 = qd[0], w2 = qd[0] + qd[1];
  double k = p->m2 * p->L1 * p->a2, c = cos(f1 - f2), s = sin(f1 - f2);
  double A11 = p->I1 + p->m1 * p->a1 * p->a1 + p->m2 * p->L1 * p->L1, A12 = k * c,
         A22 = p->I2 + p->m2 * p->a2 * p->a2;
  double b1 = -k * s * w2 * w2 - (p->m1 * p->a1 + p->m2 * p->L1) * p->g * sin(f1);
  double b2 = k * s * w1 * w1 - p->m2 * p->a2 * p->g * sin(f2);
  double det = A11 * A22 - A12 * A12;
  double a1 = (A22 * b1 - A12 * b2) / det, a2 = (A11 * b2 - A12 * b1) / det;
  qdd[0] = a1;
  qdd[1] = a2 - a1;
}

static void dp_set(const mbd_model *m, mbd_data *d, const dp_par *p)
{
  d->p[P(m, "g")] = p->g;
  d->p[P(m, "L1")] = p->L1;
  d->p[P(m, "a1")] = p->a1;
  d->p[P(m, "a2")] = p->a2;
  d->p[P(m, "m1")] = p->m1;
  d->p[P(m, "m2")] = p->m2;
  d->p[P(m, "I1")] = p->I1;
  d->p[P(m, "I2")] = p->I2;
  d->dyn_valid = 0;
}

static void test_dpend(void)
{
  mbd_model *m = load("tests/models/tc-dpend.xml");
  mbd_err err;
  if (!tap_ok(m != NULL, "tc-dpend.xml compiles")) return;
  mbd_data *d = mbd_data_alloc(m, &err);
  int i1 = Q(m, "q1"), i2 = Q(m, "q2");
  tap_ok(m->nq == 2 && m->nc == 0 && i1 == 0 && i2 == 1, "double pendulum: 2 coordinates (q1, q2), no contacts");
  double worst = 0;
  for (int t = 0; t < 10; t++) {
    dp_par p = {urand(9.5, 10.1), urand(0.4, 1.1), 0, 0, urand(0.3, 2.7), urand(0.3, 2.7),
                urand(0.01, 0.2), urand(0.01, 0.2)};
    p.a1 = urand(0.1, 0.9) * p.L1;
    p.a2 = urand(0.1, 0.6);
    dp_set(m, d, &p);
    double q[2] = {urand(-3, 3), urand(-3, 3)}, qd[2] = {urand(-4, 4), urand(-4, 4)}, ref[2];
    d->q[0] = q[0];
    d->q[1] = q[1];
    d->qd[0] = qd[0];
    d->qd[1] = qd[1];
    int rc = mbd_forward(m, d, &err);
    if (!tap_ok(rc == MBD_OK, "dpend state %d: mbd_forward (%s)", t, rc ? err.msg : "ok")) continue;
    dp_textbook(&p, q, qd, ref);
    double e = fmax(fabs(d->qdd[0] - ref[0]), fabs(d->qdd[1] - ref[1])) / fmax(1.0, max_abs(2, ref));
    worst = fmax(worst, e);
    tap_ok(e <= 1e-12, "dpend state %d: q̈ = (%.9g, %.9g) matches the textbook (%.9g, %.9g), rel err %.2e", t,
           d->qdd[0], d->qdd[1], ref[0], ref[1], e);
  }
  tap_diag("double pendulum: worst relative error of q̈ %.2e", worst);

  /* M̄ SPD and ½ q̇ᵀ M̄ q̇ = kinetic energy, at random states */
  int spd = 1, kin_ok = 1;
  double kerr = 0;
  for (int t = 0; t < 20; t++) {
    double A[4], L[4];
    for (int i = 0; i < 2; i++) {
      d->q[i] = urand(-3.1, 3.1);
      d->qd[i] = urand(-5, 5);
    }
    mbd_forward(m, d, &err);
    assemble_mbar(m, d, A);
    if (cholesky(2, A, L)) spd = 0;
    double ke = 0;
    for (int i = 0; i < 2; i++)
      for (int j = 0; j < 2; j++) ke += 0.5 * d->qd[i] * A[i + j * 2] * d->qd[j];
    mbd_aux(m, d);
    double e = fabs(ke - d->aux[m->aux.kinetic]) / fmax(ke, 1e-300);
    kerr = fmax(kerr, e);
    if (!(e <= 1e-13)) kin_ok = 0;
  }
  tap_ok(spd, "double pendulum: M̄ is positive definite (Cholesky) at 20 random states");
  tap_ok(kin_ok, "double pendulum: ½ q̇ᵀM̄q̇ equals the kinetic energy of the aux tape (rel err %.2e)", kerr);
  mbd_data_free(d);
  mbd_model_free(m);
}

/* ---------------------------------------------------- energy under RK4 */

static int rk4_energy(const mbd_model *m, mbd_data *d, double T, double dt, double *rel, double *absdrift,
                      mbd_err *err)
{
  int nq = m->nq, n = 2 * nq, steps = (int)lround(T / dt);
  double y0[64], k[4][64];
  if (n > 64) return MBD_EINVAL;
  double E0 = mbd_energy(m, d), worst = 0;
  for (int s = 0; s < steps; s++) {
    memcpy(y0, d->q, (size_t)n * sizeof(double));
    static const double cst[4] = {0, 0.5, 0.5, 1};
    for (int st = 0; st < 4; st++) {
      for (int i = 0; i < n; i++) d->q[i] = y0[i] + (st ? cst[st] * dt * k[st - 1][i] : 0.0);
      int rc = mbd_forward(m, d, err);
      if (rc) return rc;
      for (int i = 0; i < nq; i++) {
        k[st][i] = d->qd[i];
        k[st][nq + i] = d->qdd[i];
      }
    }
    for (int i = 0; i < n; i++)
      d->q[i] = y0[i] + dt / 6.0 * (k[0][i] + 2 * k[1][i] + 2 * k[2][i] + k[3][i]);
    d->t += dt;
    double E = mbd_energy(m, d);
    worst = fmax(worst, fabs(E - E0));
  }
  *absdrift = worst;
  *rel = worst / fabs(E0);
  return MBD_OK;
}

static void test_energy(void)
{
  mbd_err err;
  double rel, ab;
  mbd_model *m = load("tests/models/tc-dpend.xml");
  if (m) {
    mbd_data *d = mbd_data_alloc(m, &err);
    d->q[0] = 1.137;
    d->q[1] = -0.713;
    d->qd[0] = 0.931;
    d->qd[1] = -1.377;
    double E0 = mbd_energy(m, d);
    int rc = rk4_energy(m, d, 2.0, 1e-3, &rel, &ab, &err);
    tap_ok(rc == MBD_OK && rel < 1e-9,
           "double pendulum, RK4 dt = 1e-3 over 2 s: max |E(t) - E(0)| = %.3e J, relative %.3e (< 1e-9; E0 = %.6f J)",
           ab, rel, E0);
    mbd_data_free(d);
    mbd_model_free(m);
  }
  m = load("tests/models/tc-compass.xml");
  if (m) {
    mbd_data *d = mbd_data_alloc(m, &err);
    d->q[Q(m, "xh")] = 0.213;
    d->q[Q(m, "yh")] = 1.871;
    d->q[Q(m, "phi1")] = 0.377;
    d->q[Q(m, "phi2")] = -0.291;
    d->qd[Q(m, "xh")] = 0.457;
    d->qd[Q(m, "yh")] = 1.213;
    d->qd[Q(m, "phi1")] = -1.731;
    d->qd[Q(m, "phi2")] = 2.113;
    memset(d->active, 0, (size_t)m->nc);
    double E0 = mbd_energy(m, d);
    int rc = rk4_energy(m, d, 2.0, 1e-3, &rel, &ab, &err);
    tap_ok(rc == MBD_OK && rel < 1e-9,
           "compass walker in free flight, RK4 dt = 1e-3 over 2 s: max |E(t) - E(0)| = %.3e J, relative %.3e "
           "(< 1e-9; E0 = %.6f J)", ab, rel, E0);
    mbd_data_free(d);
    mbd_model_free(m);
  }
}

/* ------------------------------------------------------- M̄ SPD compass */

static void test_compass_spd(void)
{
  mbd_model *m = load("tests/models/tc-compass.xml");
  mbd_err err;
  if (!m) return;
  mbd_data *d = mbd_data_alloc(m, &err);
  int nq = m->nq, spd = 1, sym = 1, kin = 1;
  double A[16], L[16], minpiv = INFINITY, kerr = 0;
  for (int t = 0; t < 30; t++) {
    compass_par cp;
    random_compass_par(&cp);
    compass_set_params(m, d, &cp);
    for (int i = 0; i < nq; i++) {
      d->q[i] = urand(-3, 3);
      d->qd[i] = urand(-3, 3);
    }
    if (mbd_forward(m, d, &err)) spd = 0;
    assemble_mbar(m, d, A);
    /* symmetric: the lower triangle against the hand matrix's upper one */
    double M[16], f[4];
    compass_hand(m, &cp, d->q, d->qd, M, f);
    for (int i = 0; i < nq; i++)
      for (int j = i + 1; j < nq; j++)
        if (fabs(A[j + i * nq] - M[i + j * nq]) > 1e-12 * max_abs(16, M)) sym = 0;
    if (cholesky(nq, A, L)) spd = 0;
    else
      for (int i = 0; i < nq; i++) minpiv = fmin(minpiv, L[i + i * nq]);
    double ke = 0;
    for (int i = 0; i < nq; i++)
      for (int j = 0; j < nq; j++) ke += 0.5 * d->qd[i] * A[i + j * nq] * d->qd[j];
    mbd_aux(m, d);
    double e = fabs(ke - d->aux[m->aux.kinetic]) / ke;
    kerr = fmax(kerr, e);
    if (!(e <= 1e-13)) kin = 0;
  }
  tap_ok(spd, "compass: M̄ is positive definite (Cholesky succeeds) at 30 random states and parameters "
              "(smallest Cholesky pivot %.3g)", minpiv);
  tap_ok(sym, "compass: M̄ is symmetric (stored lower = hand upper triangle)");
  tap_ok(kin, "compass: ½ q̇ᵀM̄q̇ equals the kinetic energy of the aux tape (rel err %.2e)", kerr);
  mbd_data_free(d);
  mbd_model_free(m);
}

/* ----------------------------------------------- static contact forces */

/* One rigid leg on its round foot, at rest (q̇ = 0).  P is the contact
 * point, ρ = G − P.  At rest P has zero acceleration (rolling), so
 *   (I + m|ρ|²) α = (ρ × m g⃗)  = m g (−ρx cos γ − ρy sin γ),
 *   a_G = α k × ρ = α (−ρy, ρx),
 *   F = m a_G − m g⃗:  λ_t = −m α ρy − m g sin γ,  λ_n = m α ρx + m g cos γ. */
static void one_leg_hand(double mass, double I, double w, double c, double l, double r, double g,
                         double gamma, double phi, double *lam_n, double *lam_t, double *alpha)
{
  double rx = w * cos(phi) + c * sin(phi) - (l - r) * sin(phi);
  double ry = r + (l - r) * cos(phi) + w * sin(phi) - c * cos(phi);
  double a = mass * g * (-rx * cos(gamma) - ry * sin(gamma)) / (I + mass * (rx * rx + ry * ry));
  *alpha = a;
  *lam_t = -mass * a * ry - mass * g * sin(gamma);
  *lam_n = mass * a * rx + mass * g * cos(gamma);
}

static void test_static_forces(void)
{
  mbd_model *m = load("tests/models/tc-compass.xml");
  mbd_err err;
  if (!m) return;
  mbd_data *d = mbd_data_alloc(m, &err);
  int f1 = mbd_model_find_contact(m, "foot1");
  int n0 = m->contacts[f1].comp0;
  double l = d->p[P(m, "l")], r = d->p[P(m, "r")];
  compass_par cp = {9.7803, 0.0, {1.137, 0.862}, {0.0123, 0.0089}, {0.1093, 0.1471}, {0.0, 0.0}};

  /* 1: both legs vertical, foot1 active, γ = 0, w = 0: the total weight */
  compass_set_params(m, d, &cp);
  memset(d->q, 0, 2 * (size_t)m->nq * sizeof(double));
  d->q[Q(m, "xh")] = 0.0371;
  d->q[Q(m, "yh")] = l;
  memset(d->active, 0, (size_t)m->nc);
  d->active[f1] = 1;
  mbd_anchor_contact(m, d, f1);
  int rc = mbd_forward(m, d, &err);
  tap_ok(rc == MBD_OK, "static posture 1: mbd_forward (%s)", rc ? err.msg : "ok");
  double W = (cp.m[0] + cp.m[1]) * cp.g;
  tap_near(d->lambda[n0], W, 1e-12, "legs vertical, gamma 0: normal force = total weight (m1+m2) g");
  tap_ok(fabs(d->lambda[n0 + 1]) <= 1e-12 * W, "legs vertical, gamma 0: tangential force %.3g = 0",
         d->lambda[n0 + 1]);
  tap_ok(max_abs(m->nq, d->qdd) <= 1e-12, "legs vertical, gamma 0: the walker is in equilibrium (|q̈| = %.3g)",
         max_abs(m->nq, d->qdd));
  {
    int zero = 1;
    for (int c = 0; c < m->ncomp; c++)
      if (c != n0 && c != n0 + 1 && d->lambda[c] != 0.0) zero = 0;
    tap_ok(zero, "the inactive contacts (foot2, stop2) carry no force");
  }

  /* both feet enforced with both legs vertical: the two normal rows of D
   * are both (0, 1, 0, 0), a dependent set; the error names the contact */
  d->active[mbd_model_find_contact(m, "foot2")] = 1;
  mbd_anchor_contact(m, d, mbd_model_find_contact(m, "foot2"));
  rc = mbd_forward(m, d, &err);
  tap_ok(rc == MBD_ESINGULAR && strstr(err.msg, "dependent") && strstr(err.msg, "'foot2'"),
         "both feet enforced under a vertical stance: MBD_ESINGULAR naming foot2 (%d: %s)", rc, err.msg);

  /* 2: γ ≠ 0, one leg standing at an angle, w ≠ 0; leg 2 made a massless
   * rotor (m2 = 0, I2 > 0) so that it exerts no force on the hip */
  const double phis[3] = {0.2371, -0.1733, 0.4127};
  const double gammas[3] = {0.0713, -0.0391, 0.1530};
  for (int t = 0; t < 3; t++) {
    compass_par c2 = {9.81, gammas[t], {1.473, 0.0}, {0.0217, 0.0131}, {0.1377, 0.12}, {0.0291, 0.03}};
    if (t == 2) c2.w[0] = -0.0413;
    compass_set_params(m, d, &c2);
    memset(d->q, 0, 2 * (size_t)m->nq * sizeof(double));
    double phi = phis[t];
    d->q[Q(m, "phi1")] = phi;
    d->q[Q(m, "phi2")] = -0.3117;
    d->q[Q(m, "yh")] = r + (l - r) * cos(phi);
    d->q[Q(m, "xh")] = -(l - r) * sin(phi) - r * phi;
    memset(d->active, 0, (size_t)m->nc);
    d->active[f1] = 1;
    d->anchor[m->contacts[f1].anchor0] = 0.0;
    mbd_positions(m, d);
    double ln, lt, alpha;
    one_leg_hand(c2.m[0], c2.I[0], c2.w[0], c2.c[0], l, r, c2.g, c2.gamma, phi, &ln, &lt, &alpha);
    rc = mbd_forward(m, d, &err);
    tap_ok(rc == MBD_OK && fabs(d->pos[n0]) < 1e-15 && fabs(d->pos[n0 + 1]) < 1e-15,
           "static posture 2.%d: the state is on foot1 (g = %.2g, %.2g) and mbd_forward succeeds", t,
           d->pos[n0], d->pos[n0 + 1]);
    tap_near(d->lambda[n0], ln, 1e-12, "one leg at an angle on a slope: normal force by Newton-Euler");
    tap_near(d->lambda[n0 + 1], lt, 1e-12, "one leg at an angle on a slope: tangential force by Newton-Euler");
    tap_near(d->qdd[Q(m, "phi1")], alpha, 1e-12, "one leg at an angle on a slope: angular acceleration");
    tap_ok(fabs(d->qdd[Q(m, "phi2")]) <= 1e-12, "massless rotor leg 2 has no angular acceleration (%.3g)",
           d->qdd[Q(m, "phi2")]);
  }
  mbd_data_free(d);
  mbd_model_free(m);
}

/* -------------------------------------------------- D, D2 by differences */

static void test_jacobians(void)
{
  mbd_model *m = load("tests/models/tc-compass.xml");
  mbd_err err;
  if (!m) return;
  mbd_data *d = mbd_data_alloc(m, &err);
  int nq = m->nq, nc = m->ncomp;
  double D[5 * 4], Dq0[5], gp[5], gm[5], worst_D = 0, worst_D2 = 0, same = 0;
  for (int t = 0; t < 10; t++) {
    compass_par cp;
    random_compass_par(&cp);
    compass_set_params(m, d, &cp);
    for (int i = 0; i < nq; i++) {
      d->q[i] = urand(-1, 1);
      d->qd[i] = urand(-2.5, 2.5);
    }
    for (int a = 0; a < m->n_anchor; a++) d->anchor[a] = urand(-0.5, 0.5);
    memset(d->active, 0, (size_t)m->nc);
    mbd_forward(m, d, &err);
    mbd_positions(m, d);
    memcpy(D, d->pos + nc, sizeof(double) * nc * nq);
    for (int i = 0; i < nc; i++) {
      same = fmax(same, fabs(d->pos[i] - d->dyn[m->dyn.g + i]));
      for (int j = 0; j < nq; j++) same = fmax(same, fabs(D[i * nq + j] - d->dyn[m->dyn.D + i * nq + j]));
    }
    /* D = dg/dq, central differences */
    double h = 1e-5, e = 0, scale = fmax(1.0, max_abs(nc * nq, D));
    for (int j = 0; j < nq; j++) {
      double q0 = d->q[j];
      d->q[j] = q0 + h;
      mbd_positions(m, d);
      memcpy(gp, d->pos, sizeof gp);
      d->q[j] = q0 - h;
      mbd_positions(m, d);
      memcpy(gm, d->pos, sizeof gm);
      d->q[j] = q0;
      for (int i = 0; i < nc; i++) e = fmax(e, fabs((gp[i] - gm[i]) / (2 * h) - D[i * nq + j]));
    }
    e /= scale;
    worst_D = fmax(worst_D, e);
    tap_ok(e < 1e-9, "state %d: D = dg/dq by central differences (rel err %.2e)", t, e);
    /* D2 = q̇ᵀ(∂²g/∂q²)q̇ = d/ds [D(q + s q̇) q̇] at s = 0 */
    double q0[4];
    memcpy(q0, d->q, sizeof q0);
    double Dp[5], Dm[5];
    for (int sgn = -1; sgn <= 1; sgn += 2) {
      for (int j = 0; j < nq; j++) d->q[j] = q0[j] + sgn * h * d->qd[j];
      mbd_positions(m, d);
      double *out = sgn > 0 ? Dp : Dm;
      for (int i = 0; i < nc; i++) {
        double s = 0;
        for (int j = 0; j < nq; j++) s += d->pos[nc + i * nq + j] * d->qd[j];
        out[i] = s;
      }
    }
    memcpy(d->q, q0, sizeof q0);
    for (int i = 0; i < nc; i++) {
      double s = 0;
      for (int j = 0; j < nq; j++) s += D[i * nq + j] * d->qd[j];
      Dq0[i] = s;
    }
    double e2 = 0, sc2 = 1.0;
    for (int i = 0; i < nc; i++) {
      sc2 = fmax(sc2, fabs(d->dyn[m->dyn.D2 + i]));
      e2 = fmax(e2, fabs((Dp[i] - Dm[i]) / (2 * h) - d->dyn[m->dyn.D2 + i]));
    }
    e2 /= sc2;
    worst_D2 = fmax(worst_D2, e2);
    tap_ok(e2 < 1e-8, "state %d: D2 = d(D q̇)/dq q̇ by central differences along q̇ (rel err %.2e, |D q̇| %.3g)", t,
           e2, max_abs(nc, Dq0));
  }
  tap_ok(same <= 1e-14, "g and D of the position tape equal those of the dynamics tape (max diff %.2e)", same);
  tap_diag("worst relative FD error: D %.2e, D2 %.2e (h = 1e-5)", worst_D, worst_D2);
  /* the stop's row: gap = split − phi2 */
  int s2 = mbd_model_find_contact(m, "stop2");
  int r2 = m->contacts[s2].comp0, ip2 = Q(m, "phi2");
  mbd_positions(m, d);
  int ok = m->contacts[s2].ncomp == 1 && fabs(d->pos[r2] - (d->p[P(m, "split")] - d->q[ip2])) < 1e-15;
  for (int j = 0; j < nq; j++) ok = ok && d->pos[nc + r2 * nq + j] == (j == ip2 ? -1.0 : 0.0);
  tap_ok(ok, "stop2: g = split − phi2, D = −e_phi2");
  mbd_data_free(d);
  mbd_model_free(m);
}

/* ------------------------------------------ Table 2: dependent coords */

static int printed(double v, double table, int digits)
{
  double s = pow(10.0, digits);
  double rv = round(v * s) / s;
  return fabs(rv - table) <= 1.0 / s + 1e-12;
}

static void test_table2(void)
{
  mbd_model *m = load("models/compass.xml");
  mbd_err err;
  if (!tap_ok(m != NULL, "models/compass.xml compiles")) return;
  mbd_data *d = mbd_data_alloc(m, &err);
  int rc = mbd_initial_state(m, d, &err);
  tap_ok(rc == MBD_OK, "compass: mbd_initial_state (%s)", rc ? err.msg : "ok");
  int ix = Q(m, "xh"), iy = Q(m, "yh"), i1 = Q(m, "phi1"), i2 = Q(m, "phi2");
  double l = d->p[P(m, "l")], r = d->p[P(m, "r")];
  double p1 = d->q[i1], p1d = d->qd[i1];
  tap_ok(p1 == 0.2015 && p1d == -1.4052 && d->qd[i2] == -1.1205,
         "the independent variables keep Table 2's values (phi1 %.4f, phi1' %.4f, phi2' %.4f)", p1, p1d,
         d->qd[i2]);
  tap_ok(printed(d->q[i2], -0.2015, 4), "phi2 = %.6f prints as Table 2's -0.2015", d->q[i2]);
  tap_ok(printed(d->q[iy], 0.3939, 4), "yh = %.6f prints as Table 2's 0.3939", d->q[iy]);
  tap_ok(printed(d->qd[iy], 0.0844, 4), "yh' = %.6f prints as Table 2's 0.0844", d->qd[iy]);
  tap_ok(printed(d->q[ix], -0.0802, 4), "xh = %.6f is -0.0802 (eq. 4 with x_f = 0; Table 2 prints +0.0802)",
         d->q[ix]);
  tap_diag("Table 2 prints x_h = +0.0802, but eq (4) with x_f1 = 0 gives x_h = -(l-r) sin(phi1) - r phi1 = %.6f:"
           " the stance foot is downhill of the hip; we test the equations' sign", d->q[ix]);
  tap_ok(fabs(d->qd[ix] - 0.5535) <= 1e-4, "xh' = %.6f within 1e-4 of Table 2's 0.5535", d->qd[ix]);
  tap_diag("xh' from Table 2's rounded inputs is %.6f, which rounds to %.4f, not 0.5535; at the unrounded fixed "
           "point (checked next) it is 0.553533: Table 2 printed xh' from the unrounded state", d->qd[ix],
           d->qd[ix]);
  {
    /* the fixed point to 1e-12 (mbd-run fixedpoint models/compass.xml, RK4
     * with its default step): the same dependent solve from there reproduces
     * every printed digit of Table 2, xh' = 0.5535 included */
    const double fp[3] = {0.20154468886357413, -1.4051631608748094, -1.1204588165365581};
    const int idx[3] = {i1, m->nq + i1, m->nq + i2};
    mbd_data *e = mbd_data_alloc(m, &err);
    rc = mbd_section_state(m, e, 3, idx, fp, &err);
    tap_ok(rc == MBD_OK, "mbd_section_state at the unrounded fixed point (%s)", rc ? err.msg : "ok");
    tap_ok(printed(e->qd[ix], 0.5535, 4) && fabs(e->qd[ix] - 0.5535) < 5e-5,
           "at the unrounded fixed point xh' = %.6f rounds to Table 2's 0.5535", e->qd[ix]);
    tap_ok(fabs(e->q[i2] + 0.2015) < 5e-5 && fabs(e->q[iy] - 0.3939) < 5e-5 && fabs(e->qd[iy] - 0.0844) < 5e-5 &&
               fabs(e->q[ix] + 0.0802) < 5e-5,
           "at the unrounded fixed point phi2 %.6f, yh %.6f, yh' %.6f, xh %.6f round to Table 2's digits "
           "(xh with the equations' sign)", e->q[i2], e->q[iy], e->qd[iy], e->q[ix]);
    mbd_data_free(e);
  }
  /* the closed forms of the constraints (eqs 3, 4 with x_f = 0) */
  double xh = -(l - r) * sin(p1) - r * p1, yh = r + (l - r) * cos(p1);
  double xhd = -((l - r) * cos(p1) + r) * p1d, yhd = -(l - r) * sin(p1) * p1d;
  tap_ok(fabs(d->q[ix] - xh) < 1e-12 && fabs(d->q[iy] - yh) < 1e-12 && fabs(d->q[i2] + p1) < 1e-12,
         "dependent positions equal the closed forms of eqs (3), (4): xh %.3g, yh %.3g, phi2 %.3g off",
         d->q[ix] - xh, d->q[iy] - yh, d->q[i2] + p1);
  tap_ok(fabs(d->qd[ix] - xhd) < 1e-12 && fabs(d->qd[iy] - yhd) < 1e-12,
         "dependent rates equal the derivatives of eqs (3), (4): xh' %.3g, yh' %.3g off", d->qd[ix] - xhd,
         d->qd[iy] - yhd);
  mbd_data_free(d);
  mbd_model_free(m);
}

/* --------------------------------------------------------- backends */

static void test_backends(void)
{
  mbd_model *m = load("models/compass.xml");
  mbd_err err;
  if (!m) return;
  mbd_data *a = mbd_data_alloc(m, &err), *b = mbd_data_alloc(m, &err);
  int rc = mbd_data_set_backend(m, a, MBD_LA_DENSE, &err);
  tap_ok(rc == MBD_OK && mbd_la_backend(a->la) == MBD_LA_DENSE, "dense backend selected (%s)",
         rc ? err.msg : "ok");
  rc = mbd_data_set_backend(m, b, MBD_LA_CHOLMOD, &err);
  tap_ok(rc == MBD_OK && mbd_la_backend(b->la) == MBD_LA_CHOLMOD, "CHOLMOD backend selected (%s)",
         rc ? err.msg : "ok");
  mbd_initial_state(m, a, &err);
  double eq = 0, el = 0;
  int ok = 1;
  for (int t = 0; t < 6; t++) {
    if (t > 0) {   /* perturbed states, with one or both feet active */
      for (int i = 0; i < m->nq; i++) {
        a->q[i] += urand(-0.05, 0.05);
        a->qd[i] += urand(-0.3, 0.3);
      }
      a->active[1] = (unsigned char)(t % 2);
    }
    mbd_data_copy_state(m, b, a);
    if (mbd_forward(m, a, &err) || mbd_forward(m, b, &err)) {
      ok = 0;
      tap_diag("forward: %s", err.msg);
      continue;
    }
    double sq = fmax(1.0, max_abs(m->nq, a->qdd)), sl = fmax(1.0, max_abs(m->ncomp, a->lambda));
    for (int i = 0; i < m->nq; i++) eq = fmax(eq, fabs(a->qdd[i] - b->qdd[i]) / sq);
    for (int i = 0; i < m->ncomp; i++) el = fmax(el, fabs(a->lambda[i] - b->lambda[i]) / sl);
  }
  tap_ok(ok && eq <= 1e-12, "dense and CHOLMOD give the same q̈ (max rel diff %.2e)", eq);
  tap_ok(ok && el <= 1e-12, "dense and CHOLMOD give the same λ (max rel diff %.2e)", el);
  mbd_data_free(a);
  mbd_data_free(b);
  mbd_model_free(m);
}

/* ------------------------------------------------- singular mass matrix */

/* A body whose angle has no inertia: refused without a contact that could
 * fix it; accepted with one, and the engine's M̄ + s DᵀD solve then gives
 * the dynamics of the constrained system (checked against the same wheel
 * with a tiny hub inertia), refusing a state that leaves theta free. */
static mbd_model *compile_str(const char *xml, mbd_err *err)
{
  mbd_spec *s = mbd_xml_load_memory(xml, strlen(xml), "mem.xml", err);
  if (!s) return NULL;
  mbd_model *m = mbd_compile(s, err);
  mbd_spec_free(s);
  return m;
}

static void test_singular_mass(void)
{
  mbd_err err;
  static const char free_hub[] =
      "<model name=\"hub\"><param name=\"J\" value=\"0\"/><world gravity=\"9.81\" slope=\"0\"/>\n"
      "<body name=\"hub\"><joint name=\"x\" type=\"slide\" axis=\"1 0\"/>"
      "<joint name=\"y\" type=\"slide\" axis=\"0 1\"/>\n"
      "<joint name=\"theta\" type=\"hinge\"/>\n"
      "<inertial mass=\"1\" inertia=\"J\" com=\"0, 0\"/></body></model>\n";
  mbd_model *m = compile_str(free_hub, &err);
  tap_ok(!m && err.code == MBD_ESINGULAR && strstr(err.msg, "mem.xml:3") &&
             strstr(err.msg, "'theta' has no inertia"),
         "a massless angle no constraint can fix is refused, naming file, line and joint (%s)",
         m ? "accepted" : err.msg);
  mbd_model_free(m);
  /* two hinges in series on one body: M̄ is singular in the direction
   * b - a at every pose, but rounding leaves a pivot of +-1e-17, so a plain
   * Cholesky test may pass it; refused, naming the second hinge */
  static const char *const series[] = {
      "<model name=\"s\"><world gravity=\"9.81\" slope=\"0\"/>\n"
      "<body name=\"arm\"><joint name=\"a\" type=\"hinge\"/>\n<joint name=\"b\" type=\"hinge\"/>\n"
      "<inertial mass=\"1.37\" inertia=\"0.0213\" com=\"0.1, -0.41\"/></body></model>\n",
      "<model name=\"s\"><param name=\"m\" value=\"1\"/><world gravity=\"9.81\" slope=\"0.01\"/>\n"
      "<body name=\"hip\"><joint name=\"xh\" type=\"slide\" axis=\"1 0\"/>"
      "<joint name=\"yh\" type=\"slide\" axis=\"0 1\"/>\n"
      "<body name=\"leg1\"><joint name=\"phi1\" type=\"hinge\"/>"
      "<inertial mass=\"m\" inertia=\"0.01\" com=\"0, -0.1\"/></body>\n"
      "<body name=\"leg2\"><joint name=\"phi2\" type=\"hinge\"/>\n<joint name=\"b\" type=\"hinge\"/>\n"
      "<inertial mass=\"m\" inertia=\"0.01\" com=\"0, -0.1\"/></body></body></model>\n"};
  for (int k = 0; k < 2; k++) {
    m = compile_str(series[k], &err);
    tap_ok(!m && err.code == MBD_ESINGULAR && strstr(err.msg, k ? "mem.xml:5: element joint" : "mem.xml:3: element joint") &&
               strstr(err.msg, "coordinate 'b' has no inertia"),
           "two hinges in series on one body (%s) are refused, naming the second (%s)",
           k ? "the compass's leg 2" : "a pendulum", m ? "accepted" : err.msg);
    mbd_model_free(m);
  }

  /* two coordinates without inertia, the hub angle (fixed by the active
   * spoke) and a massless arm's angle psi (fixed by nothing): the message
   * names psi and the active contacts, not theta (the first without
   * inertia) */
  static const char arm[] =
      "<model name=\"arm\"><world gravity=\"9.81\" slope=\"0\"/>\n"
      "<body name=\"hub\"><joint name=\"x\" type=\"slide\" axis=\"1 0\"/>"
      "<joint name=\"y\" type=\"slide\" axis=\"0 1\"/><joint name=\"theta\" type=\"hinge\"/>\n"
      "<inertial mass=\"2\" inertia=\"0\" com=\"0, 0\"/>\n"
      "<contact name=\"s0\" shape=\"circle\" center=\"0, -1\" radius=\"0\"/>\n"
      "<body name=\"arm\"><joint name=\"psi\" type=\"hinge\"/></body></body>\n"
      "<initial active=\"s0\"><coordinate name=\"theta\" value=\"0.3\"/></initial></model>\n";
  m = compile_str(arm, &err);
  tap_ok(!m && err.code == MBD_ESINGULAR && strstr(err.msg, "mem.xml:5: element joint") &&
             strstr(err.msg, "coordinate 'psi' has no inertia and the contacts active in <initial> "
                             "('s0') do not fix it"),
         "the coordinate that is really free is named, with the active contacts (%s)",
         m ? "accepted" : err.msg);
  mbd_model_free(m);

  /* the same arm held by an active stop: accepted; a state that enforces
   * s0 alone leaves psi free, and the message names psi and s0 */
  static const char arm_stop[] =
      "<model name=\"arm\"><world gravity=\"9.81\" slope=\"0\"/>\n"
      "<body name=\"hub\"><joint name=\"x\" type=\"slide\" axis=\"1 0\"/>"
      "<joint name=\"y\" type=\"slide\" axis=\"0 1\"/><joint name=\"theta\" type=\"hinge\"/>\n"
      "<inertial mass=\"2\" inertia=\"0\" com=\"0, 0\"/>\n"
      "<contact name=\"s0\" shape=\"circle\" center=\"0, -1\" radius=\"0\"/>\n"
      "<body name=\"arm\"><joint name=\"psi\" type=\"hinge\"/>"
      "<stop name=\"lock\" joint=\"psi\" max=\"0\"/></body></body>\n"
      "<initial active=\"s0 lock\"><coordinate name=\"theta\" value=\"0.3\"/></initial></model>\n";
  m = compile_str(arm_stop, &err);
  tap_ok(m != NULL, "a massless arm held by an active stop compiles (%s)", m ? "ok" : err.msg);
  if (m) {
    mbd_data *d = mbd_data_alloc(m, &err);
    int rc = d ? mbd_initial_state(m, d, &err) : -1;
    if (rc == MBD_OK) rc = mbd_forward(m, d, &err);
    tap_ok(rc == MBD_OK, "arm with s0 and lock enforced: forward dynamics (%s)", rc ? err.msg : "ok");
    for (int c = 0; d && c < m->nc; c++) d->active[c] = strcmp(m->contacts[c].name, "s0") == 0;
    rc = d ? mbd_forward(m, d, &err) : -1;
    tap_ok(rc == MBD_ESINGULAR &&
               strstr(err.msg, "coordinate 'psi' has no inertia and the enforced constraints ('s0') "
                               "leave it free"),
           "arm with s0 alone enforced: names psi and the enforced constraints (%s)",
           rc ? err.msg : "no error");
    mbd_data_free(d);
  }
  mbd_model_free(m);

  char wheel[2048];
  for (int k = 0; k < 2; k++) {
    const double J = k == 0 ? 0.0 : 1e-3, mass = 2.0, g = 9.81, gam = 0.1, th = 0.3;
    snprintf(wheel, sizeof wheel,
             "<model name=\"spoke\"><param name=\"J\" value=\"%.17g\"/>"
             "<world gravity=\"9.81\" slope=\"0.1\"/>\n"
             "<body name=\"hub\"><joint name=\"x\" type=\"slide\" axis=\"1 0\"/>"
             "<joint name=\"y\" type=\"slide\" axis=\"0 1\"/><joint name=\"theta\" type=\"hinge\"/>\n"
             "<inertial mass=\"2\" inertia=\"J\" com=\"0, 0\"/>\n"
             "<contact name=\"s0\" shape=\"circle\" center=\"0, -1\" radius=\"0\"/></body>\n"
             "<initial active=\"s0\"><coordinate name=\"theta\" value=\"0.3\" rate=\"-1.2\"/></initial>\n"
             "</model>\n", J);
    m = compile_str(wheel, &err);
    if (!m) {
      tap_ok(0, "spoke wheel J=%g compiles: %s", J, err.msg);
      return;
    }
    tap_ok(m->mass_singular == (k == 0), "spoke wheel J=%g: mass_singular = %d", J, m->mass_singular);
    mbd_data *d = mbd_data_alloc(m, &err);
    int rc = d ? mbd_initial_state(m, d, &err) : -1;
    if (rc == MBD_OK) rc = mbd_forward(m, d, &err);
    tap_ok(rc == MBD_OK, "spoke wheel J=%g: forward dynamics in stance (%s)", J,
           rc == MBD_OK ? "ok" : err.msg);
    if (rc == MBD_OK) {
      /* an inverted pendulum about the foot (hub at angle -theta from the
       * normal): (m l² + J) theta'' = m g l sin(theta - gamma), l = 1 */
      double want = mass * g * sin(th - gam) / (mass + J), res = 0.0;
      const double *D = d->dyn + m->dyn.D, *D2 = d->dyn + m->dyn.D2;
      for (int i = 0; i < 2; i++) {
        double r = D2[i];
        for (int j = 0; j < 3; j++) r += D[i * 3 + j] * d->qdd[j];
        res = fmax(res, fabs(r));
      }
      /* J = 1e-3 goes through M̄ itself, of condition 2e3: 1e-10 */
      double tol = k == 0 ? 1e-12 : 1e-10;
      tap_ok(fabs(d->qdd[2] - want) < tol, "spoke wheel J=%g: theta'' = m g l sin(theta - gamma) / (m l^2 + J): %.15g vs %.15g", J, d->qdd[2], want);
      tap_ok(res < tol, "spoke wheel J=%g: D qdd + D2 = 0 (%.2g)", J, res);
    }
    if (k == 0 && d) {
      d->active[0] = 0;
      rc = mbd_forward(m, d, &err);
      tap_ok(rc == MBD_ESINGULAR && strstr(err.msg, "'theta'"),
             "spoke wheel J=0 in flight: MBD_ESINGULAR naming theta (%s)", rc ? err.msg : "no error");
      tap_ok(rc == MBD_ESINGULAR &&
                 strstr(err.msg, "coordinate 'theta' has no inertia and no constraint is enforced "
                                 "(a flight phase) to fix it"),
             "spoke wheel J=0 in flight: the message says no constraint is enforced");
    }
    mbd_data_free(d);
    mbd_model_free(m);
  }
}

/* ------------------------------------------------------ reserved names */

/* A parameter or coordinate named like a built-in constant, function or
 * operator word would be listed but never used (pi is always 3.14159...):
 * refused with file, line and element; a name that merely contains one
 * (pi2, sinx) is fine. */
static void test_reserved_names(void)
{
  static const struct { const char *param, *joint, *elem; } cases[] = {
      {"pi", "q", "element param"}, {"sin", "q", "element param"}, {"and", "q", "element param"},
      {"a", "pi", "element joint"}, {"a", "max", "element joint"}, {"a", "not", "element joint"},
      {"if", "q", "element param"}, {"atan2", "q", "element param"},
  };
  char xml[1024];
  mbd_err err;
  for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
    snprintf(xml, sizeof xml,
             "<model name=\"r\">\n<param name=\"%s\" value=\"2\"/>\n"
             "<world gravity=\"9.81\" slope=\"0\"/>\n<body name=\"b\">\n"
             "<joint name=\"%s\" type=\"hinge\"/>\n<inertial mass=\"1\" inertia=\"1\" com=\"0, -1\"/>"
             "</body></model>\n", cases[k].param, cases[k].joint);
    mbd_model *m = compile_str(xml, &err);
    const char *bad = strcmp(cases[k].param, "a") ? cases[k].param : cases[k].joint;
    char want[64];
    snprintf(want, sizeof want, "name '%s' is reserved", bad);
    tap_ok(!m && err.code == MBD_ENAME && strstr(err.msg, want) && strstr(err.msg, cases[k].elem) &&
               strstr(err.msg, strcmp(cases[k].param, "a") ? "mem.xml:2:" : "mem.xml:5:"),
           "a %s named '%s' is refused with file:line (%s)", strcmp(cases[k].param, "a") ? "parameter" : "joint",
           bad, m ? "accepted" : err.msg);
    mbd_model_free(m);
  }
  /* a parameter named like a coordinate's rate would shadow it */
  snprintf(xml, sizeof xml,
           "<model name=\"r\">\n<param name=\"q'\" value=\"2\"/>\n<world gravity=\"9.81\" slope=\"0\"/>\n"
           "<body name=\"b\"><joint name=\"q\" type=\"hinge\"/>"
           "<inertial mass=\"1\" inertia=\"1\" com=\"0, -1\"/></body></model>\n");
  {
    mbd_model *mr = compile_str(xml, &err);
    tap_ok(!mr && err.code == MBD_ENAME && strstr(err.msg, "mem.xml:2: element param: duplicate name 'q''"),
           "a parameter named q' (the rate of joint q) is refused (%s)", mr ? "accepted" : err.msg);
    mbd_model_free(mr);
  }
  /* names that contain a reserved word are ordinary */
  snprintf(xml, sizeof xml,
           "<model name=\"r\"><param name=\"pi2\" value=\"2\"/><param name=\"sinx\" value=\"pi2*pi\"/>"
           "<world gravity=\"sinx\" slope=\"0\"/><body name=\"b\"><joint name=\"android\" type=\"hinge\"/>"
           "<inertial mass=\"1\" inertia=\"1\" com=\"0, -1\"/></body></model>\n");
  mbd_model *m = compile_str(xml, &err);
  tap_ok(m && m->np == 1 && !strcmp(m->p_names[0], "pi2"), "pi2, sinx and android are ordinary names (%s)",
         m ? "ok" : err.msg);
  mbd_model_free(m);
}

/* ------------------------------------------ circular parameters, name length */

/* A cycle r = c, c = r with l = c*4 (l first in the file) blames a parameter
 * on the cycle, with the cycle, not l; a 128-byte name (the documented
 * limit) is a parameter or a joint whose rate (129 bytes with the prime) is
 * usable in an expression; a 129-byte name is refused with file and line. */
/* Cyclic coordinates: those no equation of motion, constraint or guard
 * depends on. */
static void test_cyclic(void)
{
  mbd_model *m = load("tests/models/th-twin.xml");
  int y = m ? mbd_model_find_q(m, "y") : -1, ok = y >= 0;
  for (int j = 0; ok && j < m->nq; j++) ok = m->q_cyclic[j] == (j == y);
  tap_ok(ok, "th-twin (no gravity): the base's slide y is cyclic, the arms' angles are not");
  mbd_model_free(m);
  m = load("models/compass.xml");
  ok = m != NULL;
  for (int j = 0; ok && j < m->nq; j++) ok = !m->q_cyclic[j];
  tap_ok(ok, "compass: no coordinate is cyclic (x_h is held by the rolling constraint)");
  mbd_model_free(m);
}

static void test_cycle_and_name_length(void)
{
  char xml[2048], n128[MBD_SYM_MAX_NAME + 1], n129[MBD_SYM_MAX_NAME + 2];
  mbd_err err;
  mbd_model *m;
  snprintf(xml, sizeof xml,
           "<model name=\"c\">\n<param name=\"l\" value=\"c*4\"/>\n<param name=\"r\" value=\"c\"/>\n"
           "<param name=\"c\" value=\"r\"/>\n<world gravity=\"9.81\" slope=\"l\"/>\n"
           "<body name=\"b\"><joint name=\"q\" type=\"hinge\"/>"
           "<inertial mass=\"1\" inertia=\"1\" com=\"0, -1\"/></body></model>\n");
  m = compile_str(xml, &err);
  tap_ok(!m && err.code == MBD_ENAME && !strstr(err.msg, "'l'") &&
             (strstr(err.msg, "mem.xml:3: element param: parameter 'r'") ||
              strstr(err.msg, "mem.xml:4: element param: parameter 'c'")) &&
             (strstr(err.msg, "r -> c -> r") || strstr(err.msg, "c -> r -> c")),
         "r = c, c = r, l = c*4: the cycle is blamed, not l (%s)", m ? "accepted" : err.msg);
  mbd_model_free(m);

  memset(n128, 'n', MBD_SYM_MAX_NAME);
  n128[MBD_SYM_MAX_NAME] = '\0';
  memset(n129, 'p', MBD_SYM_MAX_NAME + 1);
  n129[MBD_SYM_MAX_NAME + 1] = '\0';
  /* the 128-byte joint's rate in a fail condition and in <initial> */
  snprintf(xml, sizeof xml,
           "<model name=\"c\">\n<param name=\"%s\" value=\"9.81\"/>\n<world gravity=\"%s\" slope=\"0\"/>\n"
           "<body name=\"b\"><joint name=\"%s\" type=\"hinge\"/>"
           "<inertial mass=\"1\" inertia=\"1\" com=\"0, -1\"/></body>\n"
           "<fail name=\"fast\" when=\"%s' > 10\"/>\n"
           "<initial><coordinate name=\"%s\" value=\"0.3\" rate=\"-0.7\"/></initial></model>\n",
           n128, n128, n129 + 1, n129 + 1, n129 + 1);
  m = compile_str(xml, &err);
  char rate[MBD_SYM_MAX_NAME + 2];
  snprintf(rate, sizeof rate, "%s'", n129 + 1);
  tap_ok(m && m->np == 1 && strlen(m->p_names[0]) == MBD_SYM_MAX_NAME && m->nq == 1 &&
             mbd_model_find_state(m, n129 + 1) == 0 && mbd_model_find_state(m, rate) == 1,
         "a %d-byte parameter and joint name load, the joint's rate usable in an expression (%s)",
         MBD_SYM_MAX_NAME, m ? "ok" : err.msg);
  mbd_model_free(m);
  snprintf(xml, sizeof xml,
           "<model name=\"c\">\n<param name=\"g\" value=\"9.81\"/>\n<param name=\"%s\" value=\"1\"/>\n"
           "<world gravity=\"g\" slope=\"0\"/>\n<body name=\"b\"><joint name=\"q\" type=\"hinge\"/>"
           "<inertial mass=\"1\" inertia=\"1\" com=\"0, -1\"/></body></model>\n", n129);
  m = compile_str(xml, &err);
  tap_ok(!m && err.code == MBD_ELIMIT && strstr(err.msg, "mem.xml:3: element param: name of 129 bytes"),
         "a 129-byte parameter name is refused with file and line (%s)", m ? "accepted" : err.msg);
  mbd_model_free(m);
}

int main(void)
{
  test_compass_tmt();
  test_dpend();
  test_energy();
  test_compass_spd();
  test_static_forces();
  test_jacobians();
  test_table2();
  test_backends();
  test_singular_mass();
  test_reserved_names();
  test_cycle_and_name_length();
  test_cyclic();
  return tap_done();
}
