/* tests/test_spatial.c — spatial models (issue 14, items 1, 2 and the
 * format part of 10): the TMT equations the compiler generates for 3D
 * bodies checked against Lagrange's equations built independently from the
 * energies alone (finite differences of the aux tape's T and V); energy
 * conservation; the intermediate-axis instability of a free top with its
 * angular momentum conserved; torques about spatial axes by their power;
 * planar models unchanged (tape sizes, fixed points, the compass written as
 * a spatial file); and every bad spatial input with its file:line and
 * element; the tapes' tangents against central differences. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

#define NQ_MAX 8

static const char *path_of(const char *rel, char *buf, size_t size)
{
  const char *src = getenv("MBD_SRCDIR");
  snprintf(buf, size, "%s/%s", src ? src : MBD_SRCDIR, rel);
  return buf;
}

static mbd_model *load(const char *rel, size_t nset, const char *const *set, mbd_err *err)
{
  char path[4096];
  return mbd_model_load(path_of(rel, path, sizeof path), nset, set, err);
}

static mbd_model *compile_str(const char *xml, mbd_err *err)
{
  mbd_spec *s = mbd_xml_load_memory(xml, strlen(xml), "mem.xml", err);
  if (!s) return NULL;
  mbd_model *m = mbd_compile(s, err);
  mbd_spec_free(s);
  return m;
}

/* high-entropy test values (xorshift64*), uniform in (-a, a) */
static unsigned long long rng_state = 0x9e3779b97f4a7c15ULL;
static double urand(double a)
{
  rng_state ^= rng_state >> 12;
  rng_state ^= rng_state << 25;
  rng_state ^= rng_state >> 27;
  double u = (double)((rng_state * 2685821657736338717ULL) >> 11) / 9007199254740992.0;
  return a * (2.0 * u - 1.0);
}

/* ------------------------------------------------------------ helpers */

static void set_state(const mbd_model *m, mbd_data *d, const double *q, const double *qd)
{
  memcpy(d->q, q, (size_t)m->nq * sizeof *q);
  memcpy(d->qd, qd, (size_t)m->nq * sizeof *qd);
  d->dyn_valid = 0;
}

static double kinetic(const mbd_model *m, mbd_data *d, const double *q, const double *qd)
{
  set_state(m, d, q, qd);
  mbd_aux(m, d);
  return d->aux[m->aux.kinetic];
}

static double potential(const mbd_model *m, mbd_data *d, const double *q, const double *qd)
{
  set_state(m, d, q, qd);
  mbd_aux(m, d);
  return d->aux[m->aux.potential];
}

/* The engine's M̄ (dense, both triangles) and f̄ at (q, qd). */
static int engine_tmt(const mbd_model *m, mbd_data *d, const double *q, const double *qd, double *M,
                      double *f)
{
  mbd_err err;
  int nq = m->nq;
  set_state(m, d, q, qd);
  if (mbd_forward(m, d, &err) != MBD_OK) {
    tap_diag("mbd_forward: %s", err.msg);
    return -1;
  }
  memset(M, 0, (size_t)nq * nq * sizeof *M);
  for (int j = 0; j < nq; j++)
    for (int k = m->mbar_colptr[j]; k < m->mbar_colptr[j + 1]; k++) {
      int i = m->mbar_rowidx[k];
      M[i * nq + j] = M[j * nq + i] = d->dyn[m->dyn.mbar + k];
    }
  for (int i = 0; i < nq; i++) f[i] = d->dyn[m->dyn.fbar + i];
  return 0;
}

/* (a) Lagrange's equations from the energies alone, at random states:
 * ∂²T/∂q̇² must be M̄, and d/dt(∂L/∂q̇) − ∂L/∂q at a random q̈ must be
 * M̄ q̈ − f̄ (no non-conservative force acts: the torques are 0). */
static void check_lagrange(const char *rel, int nstates)
{
  mbd_err err;
  mbd_model *m = load(rel, 0, NULL, &err);
  if (!tap_ok(m != NULL, "%s loads (%s)", rel, m ? "ok" : err.msg)) return;
  mbd_data *d = mbd_data_alloc(m, &err);
  int nq = m->nq;
  for (int s = 0; s < nstates; s++) {
    double q[NQ_MAX], qd[NQ_MAX], qdd[NQ_MAX], M[NQ_MAX * NQ_MAX], f[NQ_MAX];
    double Mfd[NQ_MAX * NQ_MAX], lhs[NQ_MAX], rhs[NQ_MAX];
    for (int i = 0; i < nq; i++) {
      q[i] = urand(1.4);
      qd[i] = urand(2.3);
      qdd[i] = urand(3.1);
    }
    if (engine_tmt(m, d, q, qd, M, f)) break;
    /* T is quadratic in q̇: second differences are exact up to rounding */
    const double h = 0.37;
    double emax = 0.0, mmax = 0.0;
    for (int i = 0; i < nq; i++)
      for (int j = 0; j < nq; j++) {
        double v[NQ_MAX], t4 = 0.0;
        for (int a = -1; a <= 1; a += 2)
          for (int b = -1; b <= 1; b += 2) {
            memcpy(v, qd, sizeof v);
            v[i] += a * h;
            v[j] += b * h;
            t4 += a * b * kinetic(m, d, q, v);
          }
        Mfd[i * nq + j] = t4 / (4.0 * h * h);
        emax = fmax(emax, fabs(Mfd[i * nq + j] - M[i * nq + j]));
        mmax = fmax(mmax, fabs(M[i * nq + j]));
      }
    tap_ok(emax <= 1e-9 * mmax, "%s, state %d: M̄ = ∂²T/∂q̇² (finite differences of T), max err %.2e of %.3g",
           rel, s, emax, mmax);
    /* d/dt(∂T/∂q̇_i) = Σ_j ∂²T/∂q̇_i∂q̇_j q̈_j + Σ_j ∂²T/∂q̇_i∂q_j q̇_j */
    const double hq = 1e-5, k = 0.5;
    double smax = 0.0;
    for (int i = 0; i < nq; i++) {
      double acc = 0.0;
      for (int j = 0; j < nq; j++) acc += Mfd[i * nq + j] * qdd[j];
      for (int j = 0; j < nq; j++) {
        double qa[NQ_MAX], va[NQ_MAX], t4 = 0.0;
        for (int a = -1; a <= 1; a += 2)
          for (int b = -1; b <= 1; b += 2) {
            memcpy(qa, q, sizeof qa);
            memcpy(va, qd, sizeof va);
            qa[j] += a * hq;
            va[i] += b * k;
            t4 += a * b * kinetic(m, d, qa, va);
          }
        acc += t4 / (4.0 * hq * k) * qd[j];
      }
      double qp[NQ_MAX], qm[NQ_MAX];
      memcpy(qp, q, sizeof qp);
      memcpy(qm, q, sizeof qm);
      qp[i] += hq;
      qm[i] -= hq;
      double dT = (kinetic(m, d, qp, qd) - kinetic(m, d, qm, qd)) / (2.0 * hq);
      double dV = (potential(m, d, qp, qd) - potential(m, d, qm, qd)) / (2.0 * hq);
      lhs[i] = acc - dT + dV;
      rhs[i] = -f[i];
      for (int j = 0; j < nq; j++) rhs[i] += M[i * nq + j] * qdd[j];
      smax = fmax(smax, fabs(rhs[i]));
    }
    double lmax = 0.0;
    for (int i = 0; i < nq; i++) lmax = fmax(lmax, fabs(lhs[i] - rhs[i]));
    tap_ok(lmax <= 1e-7 * fmax(1.0, smax),
           "%s, state %d: d/dt(∂L/∂q̇) − ∂L/∂q = M̄ q̈ − f̄ at a random q̈ (max err %.2e of %.3g)", rel, s,
           lmax, smax);
  }
  mbd_data_free(d);
  mbd_model_free(m);
}

/* The tapes' tangents on spatial models: the forward-mode derivative of
 * q̈ (mbd_forward_tangent) along a random direction in (q, qd, p) against
 * central differences of mbd_forward. */
static void check_tangents(const char *rel)
{
  mbd_err err;
  mbd_model *m = load(rel, 0, NULL, &err);
  if (!tap_ok(m != NULL, "%s loads (%s)", rel, m ? "ok" : err.msg)) return;
  mbd_data *d = mbd_data_alloc(m, &err);
  mbd_tangent_ws *w = mbd_tangent_ws_alloc(m, &err);
  int nq = m->nq, nin = m->nin;
  double *din = calloc((size_t)nin, sizeof *din), *x0 = calloc((size_t)nin, sizeof *x0);
  double dq[NQ_MAX], qp[NQ_MAX], qm[NQ_MAX], emax = 0.0, smax = 0.0;
  for (int i = 0; i < 2 * nq; i++) d->in[i] = urand(1.3);
  for (int i = 0; i < 2 * nq + m->np; i++) din[i] = urand(1.0);
  memcpy(x0, d->in, (size_t)nin * sizeof *x0);
  d->dyn_valid = 0;
  int rc = mbd_forward(m, d, &err);
  if (rc == MBD_OK) rc = mbd_forward_tangent(m, d, w, din, dq, NULL, &err);
  const double h = 1e-6;
  for (int sgn = -1; sgn <= 1 && rc == MBD_OK; sgn += 2) {
    for (int i = 0; i < nin; i++) d->in[i] = x0[i] + sgn * h * din[i];
    d->dyn_valid = 0;
    rc = mbd_forward(m, d, &err);
    memcpy(sgn < 0 ? qm : qp, d->qdd, (size_t)nq * sizeof *qp);
  }
  for (int i = 0; i < nq && rc == MBD_OK; i++) {
    emax = fmax(emax, fabs(dq[i] - (qp[i] - qm[i]) / (2.0 * h)));
    smax = fmax(smax, fabs(dq[i]));
  }
  tap_ok(rc == MBD_OK && emax <= 1e-6 * fmax(1.0, smax),
         "%s: the tape tangent of q̈ matches central differences (max err %.2e of %.3g)%s%s", rel, emax, smax,
         rc ? ": " : "", rc ? err.msg : "");
  free(din);
  free(x0);
  mbd_tangent_ws_free(w);
  mbd_data_free(d);
  mbd_model_free(m);
}

/* ------------------------------------------------------ integration */

typedef struct {
  const mbd_model *m;
  mbd_data *d;
} ode_ctx;

static int ode_rhs(void *ctx, double t, const double *y, double *dydt, mbd_err *err)
{
  ode_ctx *c = ctx;
  int nq = c->m->nq;
  (void)t;
  set_state(c->m, c->d, y, y + nq);
  int rc = mbd_forward(c->m, c->d, err);
  if (rc) return rc;
  memcpy(dydt, y + nq, (size_t)nq * sizeof *dydt);
  memcpy(dydt + nq, c->d->qdd, (size_t)nq * sizeof *dydt);
  return MBD_OK;
}

/* Integrate with dopri5 at rtol = atol = tol for tmax seconds from y; obs
 * (if given) sees every accepted step.  Returns the error code. */
typedef void (*observer)(const mbd_model *m, mbd_data *d, const double *y, void *ctx);

static int integrate(const mbd_model *m, mbd_data *d, double *y, double tmax, double tol, observer obs,
                     void *octx)
{
  mbd_err err;
  int nq = m->nq;
  mbd_integ *s = mbd_integ_alloc(MBD_INTEG_DOPRI5, 2 * (size_t)nq, &err);
  if (!s) return err.code;
  mbd_integ_set_tol(s, tol, tol);
  ode_ctx c = {m, d};
  double t = 0.0, h = 1e-3;
  int rc = MBD_OK;
  while (t < tmax && rc == MBD_OK) {
    rc = mbd_integ_step(s, ode_rhs, &c, &t, y, &h, tmax, &err);
    if (rc == MBD_OK && obs) obs(m, d, y, octx);
  }
  if (rc) tap_diag("integration: %s", err.msg);
  mbd_integ_free(s);
  return rc;
}

typedef struct {
  double e0, scale, drift;
} energy_obs;

static void watch_energy(const mbd_model *m, mbd_data *d, const double *y, void *ctx)
{
  energy_obs *o = ctx;
  set_state(m, d, y, y + m->nq);
  double e = mbd_energy(m, d);
  o->drift = fmax(o->drift, fabs(e - o->e0));
}

/* (b) energy conservation with dopri5 at a tight tolerance: the drift is
 * relative to |T| + |V| at the start. */
static void check_energy(const char *rel, double tmax)
{
  mbd_err err;
  mbd_model *m = load(rel, 0, NULL, &err);
  if (!tap_ok(m != NULL, "%s loads (%s)", rel, m ? "ok" : err.msg)) return;
  mbd_data *d = mbd_data_alloc(m, &err);
  int nq = m->nq;
  double y[2 * NQ_MAX];
  for (int i = 0; i < nq; i++) {
    y[i] = urand(1.1);
    y[nq + i] = urand(2.7);
  }
  set_state(m, d, y, y + nq);
  mbd_aux(m, d);
  energy_obs o = {mbd_energy(m, d), fabs(d->aux[m->aux.kinetic]) + fabs(d->aux[m->aux.potential]), 0.0};
  int rc = integrate(m, d, y, tmax, 1e-13, watch_energy, &o);
  tap_ok(rc == MBD_OK && o.drift <= 1e-9 * o.scale,
         "%s: energy conserved over %.1f s with dopri5 (tol 1e-13): drift %.2e J of %.4g J (%.2e relative)", rel,
         tmax, o.drift, o.scale, o.drift / o.scale);
  mbd_data_free(d);
  mbd_model_free(m);
}

/* ------------------------------------------------ the free asymmetric top */

/* The z-x-y top: R = Rz(psi) Rx(theta) Ry(phi); the body-frame angular
 * velocity and the world-frame angular momentum R I omega, written out by
 * hand (independent of the compiler). */
static void top_omega(const double *q, const double *qd, double *w)
{
  double st = sin(q[1]), ct = cos(q[1]), sp = sin(q[2]), cp = cos(q[2]);
  w[0] = cp * qd[1] - sp * qd[0] * ct;
  w[1] = qd[0] * st + qd[2];
  w[2] = sp * qd[1] + cp * qd[0] * ct;
}

static void top_R(const double *q, double *R)
{
  double a = q[0], b = q[1], c = q[2];
  double Rz[9] = {cos(a), -sin(a), 0, sin(a), cos(a), 0, 0, 0, 1};
  double Rx[9] = {1, 0, 0, 0, cos(b), -sin(b), 0, sin(b), cos(b)};
  double Ry[9] = {cos(c), 0, sin(c), 0, 1, 0, -sin(c), 0, cos(c)};
  double T[9];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      T[3 * i + j] = 0;
      for (int k = 0; k < 3; k++) T[3 * i + j] += Rz[3 * i + k] * Rx[3 * k + j];
    }
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      R[3 * i + j] = 0;
      for (int k = 0; k < 3; k++) R[3 * i + j] += T[3 * i + k] * Ry[3 * k + j];
    }
}

typedef struct {
  double I[3], L0[3], wz_min, wz_max, L_drift, Lnorm;
} top_obs;

static void top_L(const top_obs *o, const double *q, const double *qd, double *L)
{
  double w[3], R[9];
  top_omega(q, qd, w);
  top_R(q, R);
  for (int i = 0; i < 3; i++) L[i] = R[3 * i] * o->I[0] * w[0] + R[3 * i + 1] * o->I[1] * w[1] + R[3 * i + 2] * o->I[2] * w[2];
}

static void watch_top(const mbd_model *m, mbd_data *d, const double *y, void *ctx)
{
  top_obs *o = ctx;
  double w[3], L[3];
  (void)d;
  top_omega(y, y + m->nq, w);
  o->wz_min = fmin(o->wz_min, w[2]);
  o->wz_max = fmax(o->wz_max, w[2]);
  top_L(o, y, y + m->nq, L);
  for (int i = 0; i < 3; i++) o->L_drift = fmax(o->L_drift, fabs(L[i] - o->L0[i]));
}

static void check_free_top(void)
{
  static const struct {
    const char *what;
    double I[3];
    int flips;
  } cases[] = {
      {"intermediate", {0.42, 1.07, 0.71}, 1},
      {"largest", {0.42, 0.71, 1.07}, 0},
      {"smallest", {0.71, 1.07, 0.42}, 0},
  };
  for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
    char s0[64], s1[64], s2[64];
    snprintf(s0, sizeof s0, "Ix=%.17g", cases[c].I[0]);
    snprintf(s1, sizeof s1, "Iy=%.17g", cases[c].I[1]);
    snprintf(s2, sizeof s2, "Iz=%.17g", cases[c].I[2]);
    const char *set[] = {s0, s1, s2};
    mbd_err err;
    mbd_model *m = load("tests/models/spatial-freetop.xml", 3, set, &err);
    if (!tap_ok(m != NULL, "free top (%s) loads (%s)", cases[c].what, m ? "ok" : err.msg)) continue;
    mbd_data *d = mbd_data_alloc(m, &err);
    const double w0 = 5.0;
    double y[6] = {0.0, 0.0, 0.0, w0, 0.0113, 0.0071};   /* spin about body z, a small wobble */
    top_obs o;
    memset(&o, 0, sizeof o);
    memcpy(o.I, cases[c].I, sizeof o.I);
    top_L(&o, y, y + 3, o.L0);
    o.Lnorm = sqrt(o.L0[0] * o.L0[0] + o.L0[1] * o.L0[1] + o.L0[2] * o.L0[2]);
    o.wz_min = o.wz_max = w0;
    set_state(m, d, y, y + 3);
    energy_obs eo = {mbd_energy(m, d), mbd_energy(m, d), 0.0};
    int rc = integrate(m, d, y, 8.0, 1e-12, watch_top, &o);
    set_state(m, d, y, y + 3);
    watch_energy(m, d, y, &eo);
    if (cases[c].flips)
      tap_ok(rc == MBD_OK && o.wz_min < -0.9 * w0,
             "free top spun about its intermediate axis flips: the spin component goes from %.3g to %.3g rad/s",
             w0, o.wz_min);
    else
      tap_ok(rc == MBD_OK && o.wz_min > 0.99 * w0 && o.wz_max < 1.01 * w0,
             "free top spun about its %s axis stays: spin component in [%.5g, %.5g] rad/s", cases[c].what, o.wz_min,
             o.wz_max);
    tap_ok(rc == MBD_OK && o.L_drift <= 1e-9 * o.Lnorm,
           "free top (%s axis): angular momentum conserved, drift %.2e of |L| = %.4g", cases[c].what, o.L_drift,
           o.Lnorm);
    tap_ok(rc == MBD_OK && eo.drift <= 1e-9 * eo.scale, "free top (%s axis): energy conserved, drift %.2e of %.4g",
           cases[c].what, eo.drift, eo.scale);
    mbd_data_free(d);
    mbd_model_free(m);
  }
}

/* --------------------------------------------- torques by their power */

/* A torque tau about the unit axis a (in the body's frame) on the top does
 * the power tau a . omega_b; between the links of the double pendulum about
 * the elbow's second axis a_b2 (reaction on the upper link) the power is
 * tau (a_b2 . a_a2 qd_a2 + qd_b2), since the relative angular velocity is
 * Rot(b2)^T a_a2 qd_a2 + a_b2 qd_b2.  The generalised force f̄(tau) − f̄(0)
 * is checked against these by components. */
static void check_torques(void)
{
  mbd_err err;
  mbd_model *m = load("tests/models/spatial-top.xml", 0, NULL, &err);
  if (!tap_ok(m != NULL, "spatial-top loads (%s)", m ? "ok" : err.msg)) return;
  mbd_data *d = mbd_data_alloc(m, &err);
  int ip = mbd_model_find_p(m, "tq");
  double q[3], qd[3], M[9], f0[3], f1[3], w[3];
  const double tau = 0.731, a[3] = {0.36, 0.48, 0.8};
  for (int i = 0; i < 3; i++) {
    q[i] = urand(1.2);
    qd[i] = urand(2.0);
  }
  engine_tmt(m, d, q, qd, M, f0);
  d->p[ip] = tau;
  engine_tmt(m, d, q, qd, M, f1);
  double p = 0.0, pw;
  for (int i = 0; i < 3; i++) p += (f1[i] - f0[i]) * qd[i];
  top_omega(q, qd, w);
  pw = tau * (a[0] * w[0] + a[1] * w[1] + a[2] * w[2]);
  /* and by components: Q_j = tau a . d omega/d qd_j */
  double qmax = 0.0;
  for (int j = 0; j < 3; j++) {
    double e[3] = {0, 0, 0}, wj[3];
    e[j] = 1.0;
    top_omega(q, e, wj);
    qmax = fmax(qmax, fabs(f1[j] - f0[j] - tau * (a[0] * wj[0] + a[1] * wj[1] + a[2] * wj[2])));
  }
  tap_ok(fabs(p - pw) <= 1e-12 * fabs(pw) + 1e-14 && qmax <= 1e-13,
         "torque about a body axis on the z-x-y top: its generalised force does the power tau a.omega (%.15g vs %.15g, "
         "components to %.1e)",
         p, pw, qmax);
  mbd_data_free(d);
  mbd_model_free(m);

  m = load("tests/models/spatial-dpend.xml", 0, NULL, &err);
  if (!tap_ok(m != NULL, "spatial-dpend loads (%s)", m ? "ok" : err.msg)) return;
  d = mbd_data_alloc(m, &err);
  double q4[4], qd4[4], M4[16], g0[4], g1[4];
  for (int i = 0; i < 4; i++) {
    q4[i] = urand(1.2);
    qd4[i] = urand(2.0);
  }
  engine_tmt(m, d, q4, qd4, M4, g0);
  d->p[mbd_model_find_p(m, "te")] = tau;
  engine_tmt(m, d, q4, qd4, M4, g1);
  double al = d->p[mbd_model_find_p(m, "al")];
  double want[4] = {0.0, 0.0, tau * (0.6 * sin(al) - 0.8 * cos(al)), tau}, err4 = 0.0;
  for (int j = 0; j < 4; j++) err4 = fmax(err4, fabs(g1[j] - g0[j] - want[j]));
  tap_ok(err4 <= 1e-13, "torque between two links (reaction on body1): Q = tau (0, 0, a_b2.a_a2, 1), err %.1e", err4);
  mbd_data_free(d);
  mbd_model_free(m);
}

/* An axis that depends on parameters is normalised symbolically: scaling
 * it at run time (a sweep changes the parameter inputs, not the model)
 * leaves the dynamics unchanged; a constant one is used as given. */
static void check_axis_normalised(void)
{
  static const char xml[] =
      "<model name=\"ax\"><param name=\"ca\" value=\"0.6\"/><param name=\"sa\" value=\"0.8\"/>\n"
      "<world gravity=\"9.81\" slope=\"0.02\" dim=\"3\"/>\n"
      "<body name=\"arm\"><joint name=\"a\" type=\"hinge\" axis=\"1 0 0\"/>\n"
      "<joint name=\"b\" type=\"hinge\" axis=\"ca, 0, sa\"/>\n"
      "<inertial mass=\"1.3\" inertia=\"0.021 0.013 0.017\" com=\"0.11, -0.41, 0.07\"/></body></model>\n";
  mbd_err err;
  mbd_model *m = compile_str(xml, &err);
  if (!tap_ok(m != NULL, "a parameter-dependent hinge axis compiles (%s)", m ? "ok" : err.msg)) return;
  mbd_data *d = mbd_data_alloc(m, &err);
  double q[2] = {0.731, -0.417}, qd[2] = {1.37, -2.11}, M0[4], f0[4], M1[4], f1[4];
  engine_tmt(m, d, q, qd, M0, f0);
  d->p[mbd_model_find_p(m, "ca")] = 1.2;
  d->p[mbd_model_find_p(m, "sa")] = 1.6;
  engine_tmt(m, d, q, qd, M1, f1);
  double e = 0.0;
  for (int i = 0; i < 4; i++) e = fmax(e, fabs(M1[i] - M0[i]));
  for (int i = 0; i < 2; i++) e = fmax(e, fabs(f1[i] - f0[i]));
  tap_ok(e <= 1e-14, "the axis (ca, 0, sa) scaled by 2 at run time gives the same M̄ and f̄ (diff %.1e)", e);
  mbd_data_free(d);
  mbd_model_free(m);
}

/* The loader's spatial spec: three components split at commas or white
 * space, the inertia's values, the axes, a spring's joint. */
static void check_spec(void)
{
  static const char xml[] =
      "<model name=\"s\"><world gravity=\"9.81\" slope=\"0\" dim=\"3\"/>\n"
      "<body name=\"b\" pos=\"f(1, 2), -(l - r), 3\"><joint name=\"q\" type=\"hinge\" axis=\"0 sin(a) cos(a)\"/>\n"
      "<inertial mass=\"1\" inertia=\"1, 2, 2.5, 0.1, -0.2, 0.3\" com=\"0 -1 0.5\"/></body>\n"
      "<spring name=\"s\" joint=\"q\" stiffness=\"1\"/>"
      "<torque name=\"t\" body=\"b\" value=\"1\" axis=\"1 0 0\"/></model>\n";
  mbd_err err;
  mbd_spec *sp = mbd_xml_load_memory(xml, strlen(xml), "mem.xml", &err);
  if (!tap_ok(sp != NULL, "a spatial spec loads (%s)", sp ? "ok" : err.msg)) return;
  const mbd_spec_body *b = &sp->bodies[0];
  const mbd_spec_mass *ms = &b->masses[0];
#define EQ(x, y) ((x) && strcmp((x), (y)) == 0)
  tap_ok(sp->dim == 3 && EQ(b->pos[0], "f(1, 2)") && EQ(b->pos[1], "-(l - r)") && EQ(b->pos[2], "3") &&
             EQ(b->joints[0].axis[0], "0") && EQ(b->joints[0].axis[1], "sin(a)") && EQ(b->joints[0].axis[2], "cos(a)") &&
             EQ(ms->pos[2], "0.5") && ms->n_inertia == 6 && EQ(ms->inertia_v[0], "1") && EQ(ms->inertia_v[5], "0.3") &&
             EQ(sp->forces[0].joint, "q") && !sp->forces[0].body2 && EQ(sp->forces[1].axis[0], "1"),
         "spatial spec: dim 3, pos (%s | %s | %s), hinge axis, com z, six inertia values, spring joint, torque axis",
         b->pos[0], b->pos[1], b->pos[2]);
#undef EQ
  mbd_spec_free(sp);
}

/* Bodies that turn about z alone keep the planar force elements in a
 * spatial model: a spring between two legs, a torque about -z (the
 * planar torque's sign flipped), a torque with a reaction on body1 give
 * the same M̄ and f̄ as the planar file. */
static void check_planar_forces(void)
{
  static const char planar[] =
      "<model name=\"p\"><world gravity=\"9.81\" slope=\"0.031\"/>\n"
      "<body name=\"hip\"><joint name=\"x\" type=\"slide\" axis=\"1 0\"/><joint name=\"y\" type=\"slide\" axis=\"0 1\"/>\n"
      "<mass mass=\"1.7\"/>\n"
      "<body name=\"l1\"><joint name=\"p1\" type=\"hinge\"/><inertial mass=\"0.9\" inertia=\"0.013\" com=\"0.02, -0.21\"/></body>\n"
      "<body name=\"l2\"><joint name=\"p2\" type=\"hinge\"/><inertial mass=\"1.1\" inertia=\"0.017\" com=\"-0.01, -0.23\"/></body></body>\n"
      "<spring name=\"s\" body1=\"l1\" body2=\"l2\" stiffness=\"3.1\" damping=\"0.3\" rest=\"0.2\"/>\n"
      "<torque name=\"t1\" body=\"l1\" value=\"0.7\"/><torque name=\"t2\" body=\"l2\" body1=\"l1\" value=\"0.4\"/></model>\n";
  static const char spatial[] =
      "<model name=\"p\"><world gravity=\"9.81\" slope=\"0.031\" dim=\"3\"/>\n"
      "<body name=\"hip\"><joint name=\"x\" type=\"slide\" axis=\"1 0 0\"/><joint name=\"y\" type=\"slide\" axis=\"0 1 0\"/>\n"
      "<mass mass=\"1.7\" pos=\"0 0 0.1\"/>\n"
      "<body name=\"l1\"><joint name=\"p1\" type=\"hinge\"/><inertial mass=\"0.9\" inertia=\"0.011 0.005 0.013\" com=\"0.02, -0.21, 0.1\"/></body>\n"
      "<body name=\"l2\"><joint name=\"p2\" type=\"hinge\" axis=\"0 0 1\"/><inertial mass=\"1.1\" inertia=\"0.015 0.004 0.017 0 0.001 -0.002\" com=\"-0.01, -0.23, -0.1\"/></body></body>\n"
      "<spring name=\"s\" body1=\"l1\" body2=\"l2\" stiffness=\"3.1\" damping=\"0.3\" rest=\"0.2\"/>\n"
      "<torque name=\"t1\" body=\"l1\" value=\"-0.7\" axis=\"0 0 -1\"/><torque name=\"t2\" body=\"l2\" body1=\"l1\" value=\"0.4\"/></model>\n";
  mbd_err err;
  mbd_model *a = compile_str(planar, &err), *b = a ? compile_str(spatial, &err) : NULL;
  if (!tap_ok(a && b, "the planar and the spatial two-leg files compile (%s)", a && b ? "ok" : err.msg)) {
    mbd_model_free(a);
    mbd_model_free(b);
    return;
  }
  mbd_data *da = mbd_data_alloc(a, &err), *db = mbd_data_alloc(b, &err);
  double q[4], qd[4], Ma[16], fa[4], Mb[16], fb[4], e = 0.0;
  for (int i = 0; i < 4; i++) {
    q[i] = urand(1.0);
    qd[i] = urand(2.0);
  }
  engine_tmt(a, da, q, qd, Ma, fa);
  engine_tmt(b, db, q, qd, Mb, fb);
  for (int i = 0; i < 16; i++) e = fmax(e, fabs(Ma[i] - Mb[i]));
  for (int i = 0; i < 4; i++) e = fmax(e, fabs(fa[i] - fb[i]));
  tap_ok(e <= 1e-14, "a spring and torques on legs that turn about z: the spatial file gives the planar M̄ and f̄ (diff %.1e)", e);
  mbd_data_free(da);
  mbd_data_free(db);
  mbd_model_free(a);
  mbd_model_free(b);
}

/* M̄ stays sparse: two spatial pendulums side by side (hinges about z and
 * x, full tensors) couple nothing, so M̄ has two 2 x 2 blocks (6 stored
 * entries of the lower triangle, not 10). */
static void check_sparse(void)
{
  static const char xml[] =
      "<model name=\"two\"><world gravity=\"9.81\" slope=\"0\" dim=\"3\"/>\n"
      "<body name=\"p1\"><joint name=\"a1\" type=\"hinge\"/><joint name=\"b1\" type=\"hinge\" axis=\"1 0 0\"/>\n"
      "<inertial mass=\"1\" inertia=\"0.02 0.01 0.02 0.001 0.002 0.003\" com=\"0.1 -0.5 0.05\"/></body>\n"
      "<body name=\"p2\" pos=\"0 0 1\"><joint name=\"a2\" type=\"hinge\"/><joint name=\"b2\" type=\"hinge\" axis=\"1 0 0\"/>\n"
      "<inertial mass=\"1\" inertia=\"0.02 0.01 0.02 0.001 0.002 0.003\" com=\"0.1 -0.5 0.05\"/></body></model>\n";
  mbd_err err;
  mbd_model *m = compile_str(xml, &err);
  tap_ok(m && m->mbar_nnz == 6, "two independent spatial pendulums: M̄ has %d stored entries (6: no coupling)",
         m ? m->mbar_nnz : -1);
  mbd_model_free(m);
}

/* ------------------------------------------------- planar unchanged */

static void check_planar(void)
{
  /* the dynamics tape sizes of the bundled models before spatial models
   * existed (mbd-run info MODEL): a planar model builds the same graph
   * (the kneed walker's work 132 -> 130: its two knee stops have no
   * anchors since the anchor layout went per component); since the floor
   * disturbances (issue 18) every foot's normal gap is measured from its
   * floor level, a tape input per contact: one subtraction more per foot,
   * one work slot more per contact; since the parameter-only prefix is
   * hoisted (libmbd/tape/tape.h) the values of it that the rest reads keep
   * slots of their own: 3 to 12 more work slots, the instructions the same */
  static const struct {
    const char *model;
    size_t instr, work;
  } sizes[] = {
      {"models/asymmetric.xml", 94, 76}, {"models/compass.xml", 92, 70},  {"models/goswami.xml", 77, 70},
      {"models/hipspring.xml", 96, 71},  {"models/kneed.xml", 253, 138}, {"models/rimless.xml", 150, 144},
      {"models/roundfoot-hipmass.xml", 97, 73}, {"models/simplest.xml", 65, 63},
  };
  mbd_err err;
  for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
    mbd_model *m = load(sizes[k].model, 0, NULL, &err);
    size_t feet = 0, nc = m ? (size_t)m->nc : 0;
    for (size_t c = 0; c < nc; c++) feet += m->contacts[c].is_foot != 0;
    tap_ok(m && m->dim == 2 && m->tape_dyn_instr == sizes[k].instr + feet &&
               mbd_tape_work_size(m->tape_dyn) == sizes[k].work + nc,
           "%s: planar, dynamics tape %zu instructions, %zu work slots (%zu, %zu before spatial models, "
           "+ %zu feet, + %zu contacts' floor levels)", sizes[k].model,
           m ? m->tape_dyn_instr : 0, m ? mbd_tape_work_size(m->tape_dyn) : 0, sizes[k].instr, sizes[k].work, feet, nc);
    mbd_model_free(m);
  }
  /* the compass written as a spatial file: the same tape (two more
   * parameter inputs, Ix and Iy, which nothing uses) and fixed point */
  mbd_model *a = load("models/compass.xml", 0, NULL, &err);
  mbd_model *b = load("tests/models/compass3d-planar.xml", 0, NULL, &err);
  if (!tap_ok(a && b, "compass.xml and compass3d-planar.xml load (%s)", a && b ? "ok" : err.msg)) {
    mbd_model_free(a);
    mbd_model_free(b);
    return;
  }
  tap_ok(b->dim == 3 && b->tape_dyn_instr == a->tape_dyn_instr &&
             mbd_tape_work_size(b->tape_dyn) - (size_t)b->np == mbd_tape_work_size(a->tape_dyn) - (size_t)a->np,
         "compass as a spatial file: the same dynamics tape (%zu vs %zu instructions; work less parameters %zu vs %zu)",
         b->tape_dyn_instr, a->tape_dyn_instr, mbd_tape_work_size(b->tape_dyn) - (size_t)b->np,
         mbd_tape_work_size(a->tape_dyn) - (size_t)a->np);
  double v[2][MBD_GAIT_MAX_NV];
  int ok[2] = {0, 0}, nv = 0;
  mbd_model *ms[2] = {a, b};
  for (int k = 0; k < 2; k++) {
    mbd_gait_opts o;
    mbd_gait_opts_default(&o);
    mbd_gait *g = mbd_gait_alloc(ms[k], &o, &err);
    mbd_fp_result res;
    if (!g) continue;
    nv = mbd_gait_nv(g);
    if (mbd_gait_initial_v(g, v[k], &err) == MBD_OK &&
        mbd_gait_fixedpoint(g, v[k], &res, NULL, NULL, &err) == MBD_OK)
      ok[k] = res.converged;
    mbd_gait_free(g);
  }
  double dmax = 0.0;
  for (int i = 0; i < nv; i++) dmax = fmax(dmax, fabs(v[0][i] - v[1][i]));
  tap_ok(ok[0] && ok[1] && nv == 3 && dmax <= 1e-14,
         "compass as a spatial file: the same fixed point (%.15f %.15f %.15f), max diff %.1e", v[1][0], v[1][1], v[1][2],
         dmax);
  mbd_model_free(a);
  mbd_model_free(b);
}

/* ------------------------------------------------------ bad input */

static void check_bad(void)
{
#define W3 "<world gravity=\"9.81\" slope=\"0\" dim=\"3\"/>\n"
#define W2 "<world gravity=\"9.81\" slope=\"0\"/>\n"
#define HEAD "<model name=\"bad\">\n"
  static const struct {
    const char *what, *xml;
    int line;
    const char *element, *msg;
  } bad[] = {
      {"a three-component vector in a planar model",
       HEAD W2 "<body name=\"b\" pos=\"0 0 1\"><joint name=\"q\" type=\"hinge\"/>\n"
               "<inertial mass=\"1\" inertia=\"1\"/></body></model>\n",
       3, "element body", "attribute pos: expected two components"},
      {"a three-component vector with commas in a planar model",
       HEAD W2 "<body name=\"b\"><joint name=\"q\" type=\"hinge\"/>\n"
               "<inertial mass=\"1\" inertia=\"1\" com=\"0, 1, 2\"/></body></model>\n",
       4, "element inertial", "dim=\"3\""},
      {"a two-component vector in a spatial model",
       HEAD W3 "<body name=\"b\"><joint name=\"q\" type=\"hinge\"/>\n"
               "<inertial mass=\"1\" inertia=\"1 1 1\" com=\"0 1\"/></body></model>\n",
       4, "element inertial", "attribute com: expected three components"},
      {"a two-component slide axis in a spatial model",
       HEAD W3 "<body name=\"b\">\n<joint name=\"x\" type=\"slide\" axis=\"1 0\"/>\n"
               "<inertial mass=\"1\" inertia=\"1 1 1\"/></body></model>\n",
       4, "element joint", "the model is spatial"},
      {"a hinge axis in a planar model",
       HEAD W2 "<body name=\"b\"><joint name=\"q\" type=\"hinge\" axis=\"0 1\"/>\n"
               "<inertial mass=\"1\" inertia=\"1\"/></body></model>\n",
       3, "element joint", "axis is not allowed for a hinge in a planar model"},
      {"a zero hinge axis",
       HEAD W3 "<body name=\"b\">\n<joint name=\"q\" type=\"hinge\" axis=\"0 0 0\"/>\n"
               "<inertial mass=\"1\" inertia=\"1 1 1\"/></body></model>\n",
       4, "element joint", "hinge 'q': attribute axis is zero"},
      {"a non-unit hinge axis",
       HEAD W3 "<body name=\"b\">\n<joint name=\"q\" type=\"hinge\" axis=\"0, 0.6, 0.81\"/>\n"
               "<inertial mass=\"1\" inertia=\"1 1 1\"/></body></model>\n",
       4, "element joint", "not 1: an axis must be a unit vector"},
      {"a parameter-dependent hinge axis that is not unit at the defaults",
       HEAD "<param name=\"a\" value=\"2\"/>\n" W3 "<body name=\"b\">\n<joint name=\"q\" type=\"hinge\" axis=\"a 0 0\"/>\n"
               "<inertial mass=\"1\" inertia=\"1 1 1\"/></body></model>\n",
       5, "element joint", "has length 2, not 1"},
      {"a non-finite hinge axis",
       HEAD "<param name=\"z\" value=\"0\"/>\n" W3 "<body name=\"b\">\n<joint name=\"q\" type=\"hinge\" axis=\"0 0 1/z\"/>\n"
               "<inertial mass=\"1\" inertia=\"1 1 1\"/></body></model>\n",
       5, "element joint", "hinge 'q': attribute axis is not finite"},
      {"a non-finite inertia entry",
       HEAD "<param name=\"z\" value=\"0\"/>\n" W3 "<body name=\"b\"><joint name=\"q\" type=\"hinge\"/>\n"
               "<inertial mass=\"1\" inertia=\"1 1 1/z\"/></body></model>\n",
       5, "element inertial", "component 3 (1/z) is not finite"},
      {"a torque axis in a planar model",
       HEAD W2 "<body name=\"b\"><joint name=\"q\" type=\"hinge\"/><inertial mass=\"1\" inertia=\"1\"/></body>\n"
               "<torque name=\"t\" body=\"b\" value=\"1\" axis=\"1 0\"/></model>\n",
       4, "element torque", "axis is not allowed for a torque in a planar model"},
      {"a non-unit torque axis",
       HEAD W3 "<body name=\"b\"><joint name=\"q\" type=\"hinge\"/><inertial mass=\"1\" inertia=\"1 1 1\"/></body>\n"
               "<torque name=\"t\" body=\"b\" value=\"1\" axis=\"1 1 0\"/></model>\n",
       4, "element torque", "torque 't': attribute axis"},
      {"an inertia tensor that is not positive definite",
       HEAD W3 "<body name=\"b\"><joint name=\"q\" type=\"hinge\" axis=\"1 0 0\"/>\n"
               "<inertial mass=\"1\" inertia=\"0.1 0.1 0.1 0.2 0 0\"/></body></model>\n",
       4, "element inertial", "not positive definite"},
      {"principal moments that break the triangle inequality",
       HEAD W3 "<body name=\"b\"><joint name=\"q\" type=\"hinge\" axis=\"1 0 0\"/>\n"
               "<inertial mass=\"1\" inertia=\"0.1 0.1 0.3\"/></body></model>\n",
       4, "element inertial", "triangle inequality"},
      {"a tensor whose principal moments break the triangle inequality",
       HEAD W3 "<body name=\"b\"><joint name=\"q\" type=\"hinge\" axis=\"1 0 0\"/>\n"
               "<inertial mass=\"1\" inertia=\"0.2 0.2 0.1 0.15 0 0\"/></body></model>\n",
       4, "element inertial", "triangle inequality"},
      {"a single inertia value in a spatial model",
       HEAD W3 "<body name=\"b\"><joint name=\"q\" type=\"hinge\"/>\n"
               "<inertial mass=\"1\" inertia=\"0.1\"/></body></model>\n",
       4, "element inertial", "ambiguous"},
      {"four inertia values",
       HEAD W3 "<body name=\"b\"><joint name=\"q\" type=\"hinge\"/>\n"
               "<inertial mass=\"1\" inertia=\"0.1 0.1 0.1 0\"/></body></model>\n",
       4, "element inertial", "got 4"},
      {"a circle on a body that turns about another axis than z",
       HEAD W3 "<body name=\"b\"><joint name=\"q\" type=\"hinge\" axis=\"1 0 0\"/>\n"
               "<inertial mass=\"1\" inertia=\"1 1 1\"/>\n"
               "<contact name=\"foot\" shape=\"circle\" center=\"0 -1 0\" radius=\"0.1\"/></body></model>\n",
       5, "element contact", "(the 3D feet are the shapes point, sphere and disc/torus)"},
      {"a spring between bodies that do not turn about z alone",
       HEAD W3 "<body name=\"b\"><joint name=\"q\" type=\"hinge\" axis=\"1 0 0\"/>\n"
               "<inertial mass=\"1\" inertia=\"1 1 1\"/></body>\n"
               "<spring name=\"s\" body2=\"b\" stiffness=\"1\"/></model>\n",
       5, "element spring", "give it joint="},
      {"a spring on a joint that does not exist",
       HEAD W3 "<body name=\"b\"><joint name=\"q\" type=\"hinge\" axis=\"1 0 0\"/>\n"
               "<inertial mass=\"1\" inertia=\"1 1 1\"/></body>\n"
               "<spring name=\"s\" joint=\"qq\" stiffness=\"1\"/></model>\n",
       5, "element spring", "no joint named 'qq'"},
      {"a spring with both joint and bodies",
       HEAD W2 "<body name=\"b\"><joint name=\"q\" type=\"hinge\"/>\n"
               "<inertial mass=\"1\" inertia=\"1\"/></body>\n"
               "<spring name=\"s\" joint=\"q\" body2=\"b\" stiffness=\"1\"/></model>\n",
       5, "element spring", "either joint or body2"},
      {"a dim that is neither 2 nor 3",
       HEAD "<world gravity=\"9.81\" slope=\"0\" dim=\"4\"/>\n</model>\n", 2, "element world",
       "dim must be 2 (planar) or 3 (spatial)"},
  };
  for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
    mbd_err err;
    char where[32];
    mbd_model *m = compile_str(bad[k].xml, &err);
    snprintf(where, sizeof where, "mem.xml:%d: ", bad[k].line);
    tap_ok(!m && strstr(err.msg, where) && strstr(err.msg, bad[k].element) && strstr(err.msg, bad[k].msg),
           "%s is refused, naming file:line and element (%s)", bad[k].what, m ? "accepted" : err.msg);
    mbd_model_free(m);
  }
  /* accepted: the default hinge axis, a spring on a joint in a planar model */
  static const char *const good[] = {
      HEAD W3 "<body name=\"b\"><joint name=\"q\" type=\"hinge\"/>\n"
              "<inertial mass=\"1\" inertia=\"1 1 1\" com=\"0 -1 0\"/></body></model>\n",
      HEAD W2 "<body name=\"b\"><joint name=\"q\" type=\"hinge\"/>\n"
              "<inertial mass=\"1\" inertia=\"1\" com=\"0 -1\"/></body>\n"
              "<spring name=\"s\" joint=\"q\" stiffness=\"2\"/></model>\n",
  };
  for (size_t k = 0; k < 2; k++) {
    mbd_err err;
    mbd_model *m = compile_str(good[k], &err);
    tap_ok(m != NULL, "%s compiles (%s)", k ? "a spring on a joint in a planar model" : "a hinge without axis in a spatial model (about z)",
           m ? "ok" : err.msg);
    mbd_model_free(m);
  }
#undef W3
#undef W2
#undef HEAD
}

int main(void)
{
  check_lagrange("tests/models/spatial-top.xml", 3);
  check_lagrange("tests/models/spatial-dpend.xml", 3);
  check_lagrange("tests/models/spatial-slider.xml", 3);
  check_tangents("tests/models/spatial-top.xml");
  check_tangents("tests/models/spatial-dpend.xml");
  check_tangents("tests/models/spatial-slider.xml");
  check_energy("tests/models/spatial-top.xml", 3.0);
  check_energy("tests/models/spatial-dpend.xml", 3.0);
  check_energy("tests/models/spatial-slider.xml", 3.0);
  check_free_top();
  check_torques();
  check_axis_normalised();
  check_planar();
  check_spec();
  check_sparse();
  check_planar_forces();
  check_bad();
  return tap_done();
}
