/* tests/test_friction.c — the friction need of the contacts and the outcome
 * slip (libmbd/hybrid, mbd_sim_friction), against independent computations:
 *   - the compass walker at the paper's fixed point (models/compass.xml): the
 *     ratio |P_t|/P_n at heel strike from the impulse equations (6) written
 *     out by hand here (the mass matrix of the two legs, the struck foot's
 *     normal and rolling rows), solved with a small Gaussian elimination;
 *   - the rimless wheel (models/rimless.xml, point-mass hub on massless
 *     spokes): the force and the impulse act along the spoke, so the stance
 *     maximum and the impact ratio are both tan(pi/n) (closed form);
 *   - the spatial rimless wheel on point feet (tests/models/c3d-point-rimless.xml,
 *     hub inertia J: two tangential rows per foot, |P_t| their 2-norm): the
 *     impulse at the new foot is M (v+ − v−) with v± = ω± × r± about the
 *     feet and ω+ = η ω−, η = (M l² cos 2α + J)/(M l² + J), so |P_t|/P_n =
 *     (1 − η)/(1 + η) cot α (closed form);
 *   - an eccentric wheel rocking on the floor (tests/models/fr-rocker.xml):
 *     the stance maximum lies inside an integrator step, located as a root of
 *     d/dt(|F_t|/F_n) on the dense output, against a sampling of the same
 *     motion every 1e-5 s; with mu below it the run ends in slip at the first
 *     crossing of mu (against the crossing of the samples);
 *   - lift-off: the need of a contact whose normal force reaches 0 with a
 *     tangential force is unbounded (INFINITY), not a huge number or NaN;
 *   - mu on the compass walker (tests/models/fr-compass.xml): just below the
 *     impact need, slip of the struck foot at heel strike; just below the
 *     stance need, slip of the stance foot at once; above both, the gait bit
 *     for bit as without friction tracking; a negative or NaN mu, or one that
 *     names a coordinate, is a load error naming the file and line; a
 *     negative mu set at run time (a sweep) is an error naming the contact. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

static const char *src_path(const char *rel)
{
  static char buf[4096];
  const char *dir = getenv("MBD_SRCDIR");
  if (!dir || !*dir) dir = MBD_SRCDIR;
  snprintf(buf, sizeof buf, "%s/%s", dir, rel);
  return buf;
}

static mbd_model *load(const char *rel, size_t nset, const char *const *set)
{
  mbd_err err;
  mbd_model *m = mbd_model_load(src_path(rel), nset, set, &err);
  if (!m) tap_diag("loading %s: %s", rel, err.msg);
  return m;
}

/* the need of contact c from the forces of d (as the library defines it) */
static double need_of(const mbd_model *m, const mbd_data *d, int c)
{
  int k = m->contacts[c].comp0;
  double fn = d->lambda[k], ft = 0.0;
  for (int j = 1; j < m->contacts[c].ncomp; j++) ft = hypot(ft, d->lambda[k + j]);
  return fn > 0.0 ? ft / fn : ft > 0.0 ? INFINITY : 0.0;
}

/* ---- an observer: the state before the first impact, need samples ------ */

typedef struct obs {
  int contact;               /* sampled contact */
  int have_pre;              /* the state at the first impact (phase 0) */
  double q[8], qd[8];
  int n;                     /* samples (every accepted step) */
  double *t, *r;
  int cap;
} obs;

static int observe(void *ctx, const mbd_model *m, const mbd_data *d, const mbd_event *ev)
{
  obs *o = ctx;
  if (ev && ev->kind == MBD_EV_IMPACT && ev->phase == 0 && !o->have_pre && m->nq <= 8) {
    memcpy(o->q, d->q, (size_t)m->nq * sizeof(double));
    memcpy(o->qd, d->qd, (size_t)m->nq * sizeof(double));
    o->have_pre = 1;
  }
  if (!ev && o->contact >= 0 && d->active[o->contact]) {
    if (o->n == o->cap) {
      o->cap = o->cap ? 2 * o->cap : 4096;
      o->t = realloc(o->t, (size_t)o->cap * sizeof(double));
      o->r = realloc(o->r, (size_t)o->cap * sizeof(double));
      if (!o->t || !o->r) return 1;
    }
    o->t[o->n] = d->t;
    o->r[o->n++] = need_of(m, d, o->contact);
  }
  return 0;
}

/* Simulate m from its initial state (parameters p, if not NULL): steps,
 * t_end, RK4 with dt, the friction tracked; the result and the run's need of
 * every contact (need[nc]); the final state in qend (nq + nq). */
static int run(const mbd_model *m, double dt, int steps, double t_end, obs *ob, mbd_sim_result *res,
               mbd_friction_need *need, double *qend, const double *p, mbd_err *err)
{
  mbd_sim_opts so;
  mbd_data *d = mbd_data_alloc(m, err);
  mbd_sim *s = NULL;
  int rc = d ? MBD_OK : MBD_ENOMEM;
  mbd_sim_opts_default(&so);
  so.dt = dt;
  so.friction = 1;
  if (rc == MBD_OK && !(s = mbd_sim_alloc(m, &so, err))) rc = MBD_ENOMEM;
  if (rc == MBD_OK) rc = mbd_initial_state(m, d, err);
  if (rc == MBD_OK && p) memcpy(d->p, p, (size_t)m->np * sizeof(double));
  if (rc == MBD_OK) {
    if (ob) mbd_sim_set_observer(s, observe, ob);
    rc = mbd_sim_run(s, d, steps, t_end, res, err);
  }
  for (int c = 0; need && c < m->nc; c++)
    if (!s || mbd_sim_friction(s, c, 1, &need[c]) != MBD_OK) memset(&need[c], 0, sizeof need[c]);
  if (qend && d) memcpy(qend, d->q, 2 * (size_t)m->nq * sizeof(double));
  mbd_sim_free(s);
  mbd_data_free(d);
  return rc;
}

/* Solve A x = b (n <= 8, A row-major, overwritten) by Gaussian elimination
 * with partial pivoting. */
static void solve(int n, double *A, double *b)
{
  for (int k = 0; k < n; k++) {
    int p = k;
    for (int i = k + 1; i < n; i++)
      if (fabs(A[i * n + k]) > fabs(A[p * n + k])) p = i;
    for (int j = 0; j < n; j++) {
      double t = A[k * n + j];
      A[k * n + j] = A[p * n + j];
      A[p * n + j] = t;
    }
    double t = b[k];
    b[k] = b[p];
    b[p] = t;
    for (int i = k + 1; i < n; i++) {
      double f = A[i * n + k] / A[k * n + k];
      for (int j = k; j < n; j++) A[i * n + j] -= f * A[k * n + j];
      b[i] -= f * b[k];
    }
  }
  for (int k = n - 1; k >= 0; k--) {
    for (int j = k + 1; j < n; j++) b[k] -= A[k * n + j] * b[j];
    b[k] /= A[k * n + k];
  }
}

/* ---- 1. the compass walker's heel strike, by hand ---------------------- */

static void test_compass_impact(void)
{
  mbd_model *m = load("models/compass.xml", 0, NULL);
  mbd_sim_result res;
  mbd_friction_need need[2];
  mbd_err err;
  obs ob = {.contact = -1};
  if (!m) {
    tap_ok(0, "compass: load");
    return;
  }
  int f1 = mbd_model_find_contact(m, "foot1"), f2 = mbd_model_find_contact(m, "foot2");
  int ix = mbd_model_find_q(m, "xh"), iy = mbd_model_find_q(m, "yh");
  int i1 = mbd_model_find_q(m, "phi1"), i2 = mbd_model_find_q(m, "phi2");
  int rc = run(m, 1e-3, 1, INFINITY, &ob, &res, need, NULL, NULL, &err);
  tap_ok(rc == MBD_OK && res.outcome == MBD_OUT_COMPLETED && res.steps == 1 && ob.have_pre,
         "compass: one step from the paper's fixed point (%s)", rc ? err.msg : mbd_outcome_name(res.outcome));
  /* Table 1: l = 0.4, r = 0.1, c = 0.1, w = 0, m = 1, I = 0.01.  Leg k's
   * centre of mass (xh + c sin phi, yh - c cos phi); foot 2's centre
   * (xh + (l-r) sin phi2, yh - (l-r) cos phi2): gap y_c - r, rolling
   * x_c + r phi2 - anchor. */
  const double l = 0.4, r = 0.1, c = 0.1, mass = 1.0, I = 0.01;
  double M[16] = {0}, A[36] = {0}, b[6] = {0};
  int idx[4] = {ix, iy, i1, i2};
  for (int leg = 0; leg < 2; leg++) {
    double ph = ob.q[leg ? i2 : i1];
    double J[2][4] = {{0}};
    int col = leg ? 3 : 2;   /* position of phi_k in idx */
    J[0][0] = 1.0;
    J[0][col] = c * cos(ph);
    J[1][1] = 1.0;
    J[1][col] = c * sin(ph);
    for (int a = 0; a < 4; a++)
      for (int e = 0; e < 4; e++) M[a * 4 + e] += mass * (J[0][a] * J[0][e] + J[1][a] * J[1][e]);
    M[col * 4 + col] += I;
  }
  double p2 = ob.q[i2];
  double Dn[4] = {0.0, 1.0, 0.0, (l - r) * sin(p2)}, Dt[4] = {1.0, 0.0, 0.0, (l - r) * cos(p2) + r};
  /* M qd+ - D^T P = M qd-,  D qd+ = 0 */
  for (int a = 0; a < 4; a++) {
    for (int e = 0; e < 4; e++) {
      A[a * 6 + e] = M[a * 4 + e];
      b[a] += M[a * 4 + e] * ob.qd[idx[e]];
    }
    A[a * 6 + 4] = -Dn[a];
    A[a * 6 + 5] = -Dt[a];
    A[4 * 6 + a] = Dn[a];
    A[5 * 6 + a] = Dt[a];
  }
  solve(6, A, b);
  double ratio = fabs(b[5]) / b[4];
  tap_diag("compass heel strike by hand: P_n = %.12g N s, P_t = %.12g N s, |P_t|/P_n = %.12g", b[4],
           b[5], ratio);
  tap_ok(b[4] > 0.0, "compass: the hand-computed normal impulse pushes (%.6g N s)", b[4]);
  tap_ok(need[f2].has_impact && !need[f1].has_impact, "compass: foot2 alone takes the impact");
  tap_near(need[f2].impact, ratio, 1e-10, "compass: heel-strike ratio |P_t|/P_n = the impulse equations by hand");
  tap_near(need[f2].t_impact, res.t, 1e-15, "compass: the impact ratio's time is the heel strike");
  tap_ok(need[f1].has_stance && need[f1].stance > 0.1 && need[f1].stance < 0.2 && isinf(need[f1].mu),
         "compass: foot1's stance need %.9g, no mu", need[f1].stance);
  tap_ok(need[f2].has_stance && need[f2].t_stance == res.t && fabs(need[f2].stance - need[f1].stance) < 1e-3,
         "compass: foot2's stance begins at the end of the run (%.9g at t = %.9g, near foot1's start)",
         need[f2].stance, need[f2].t_stance);
  mbd_model_free(m);
}

/* ---- 2. the rimless wheel: tan(pi/n) ----------------------------------- */

static void test_rimless(void)
{
  mbd_model *m = load("models/rimless.xml", 0, NULL);
  mbd_sim_result res;
  mbd_friction_need need[8];
  mbd_err err;
  if (!m || m->nc != 8) {
    tap_ok(0, "rimless: load");
    mbd_model_free(m);
    return;
  }
  int rc = run(m, 1e-3, 2, INFINITY, NULL, &res, need, NULL, NULL, &err);
  double t = tan(3.14159265358979323846 / 8.0);
  int s0 = mbd_model_find_contact(m, "s0"), s1 = mbd_model_find_contact(m, "s1");
  tap_ok(rc == MBD_OK && res.outcome == MBD_OUT_COMPLETED, "rimless: two steps");
  tap_near(need[s0].stance, t, 1e-9, "rimless: stance need of s0 = tan(pi/8) (force along the spoke)");
  tap_near(need[s1].impact, t, 1e-9, "rimless: impact need of s1 = tan(pi/8) (impulse along the spoke)");
  tap_near(need[s1].stance, t, 1e-9, "rimless: stance need of s1 = tan(pi/8)");
  mbd_model_free(m);
}

/* ---- 2b. the spatial rimless wheel on point feet: a closed form -------- */

static void test_rimless3d(void)
{
  mbd_model *m = load("tests/models/c3d-point-rimless.xml", 0, NULL);
  mbd_sim_result res;
  mbd_friction_need need[8];
  mbd_err err;
  if (!m || m->nc != 8 || m->contacts[0].ncomp != 3) {
    tap_ok(0, "spatial rimless: load (8 point feet of 3 rows)");
    mbd_model_free(m);
    return;
  }
  int rc = run(m, 1e-3, 2, INFINITY, NULL, &res, need, NULL, NULL, &err);
  const double a = 3.14159265358979323846 / 8.0, M = 1.0, l = 1.0, J = 0.1;
  double eta = (M * l * l * cos(2 * a) + J) / (M * l * l + J);
  double want = (1.0 - eta) / (1.0 + eta) / tan(a);
  int s1 = mbd_model_find_contact(m, "s1");
  tap_ok(rc == MBD_OK && res.outcome == MBD_OUT_COMPLETED && s1 >= 0 && need[s1].has_impact,
         "spatial rimless: two steps, s1 strikes");
  tap_near(need[s1].impact, want, 1e-9, "spatial rimless: |P_t|/P_n = (1 - eta)/(1 + eta) cot(pi/8)");
  mbd_model_free(m);
}

/* ---- 3. the rocker: an interior maximum, a slip inside a step ---------- */

static void test_rocker(void)
{
  mbd_model *m = load("tests/models/fr-rocker.xml", 0, NULL);
  mbd_sim_result res, rs;
  mbd_friction_need need[1], ns[1];
  mbd_err err;
  obs fine = {.contact = 0};
  if (!m) {
    tap_ok(0, "rocker: load");
    return;
  }
  const double T = 1.2;
  int rc = run(m, 1e-3, 0, T, NULL, &res, need, NULL, NULL, &err);
  int rc2 = run(m, 1e-5, 0, T, &fine, &rs, ns, NULL, NULL, &err);
  tap_ok(rc == MBD_OK && rc2 == MBD_OK && res.outcome == MBD_OUT_COMPLETED && fine.n > 100000,
         "rocker: rocks to t = %g without an impact (%d samples at 1e-5 s)", T, fine.n);
  int k = 0;
  for (int i = 1; i < fine.n; i++)
    if (fine.r[i] > fine.r[k]) k = i;
  double tk = k < fine.n ? fine.t[k] : 0.0;
  tap_diag("rocker: exact max %.15g at t = %.12g; sampled max %.15g at t = %.6f", need[0].stance,
           need[0].t_stance, fine.r[k], tk);
  tap_ok(need[0].t_stance > 0.01 && need[0].t_stance < T - 0.01,
         "rocker: the maximum is inside the stance (t = %.9g)", need[0].t_stance);
  double frac = need[0].t_stance / 1e-3 - floor(need[0].t_stance / 1e-3 + 0.5);
  tap_ok(fabs(frac) > 1e-3, "rocker: ... and inside an integrator step (not at a step end)");
  tap_near(need[0].stance, fine.r[k], 1e-9, "rocker: the stance maximum = the sampled maximum (1e-5 s)");
  tap_ok(need[0].stance >= fine.r[k] - 1e-11, "rocker: no sample exceeds the located maximum");
  tap_near(need[0].t_stance, tk, 2e-5, "rocker: its time = the sampled argmax");

  /* mu between the start and the maximum: slip at the first crossing */
  double mu = 0.9 * need[0].stance;
  int i = 1;
  while (i < fine.n && !(fine.r[i] >= mu)) i++;
  tap_ok(i < fine.n && fine.r[0] < mu, "rocker: the samples cross mu = %.9g", mu);
  double tc = i < fine.n ? fine.t[i - 1] + (mu - fine.r[i - 1]) * (fine.t[i] - fine.t[i - 1]) /
                                               (fine.r[i] - fine.r[i - 1])
                         : 0.0;
  double *p = calloc((size_t)m->np + 1, sizeof(double));
  memcpy(p, m->p_default, (size_t)m->np * sizeof(double));
  p[mbd_model_find_p(m, "mu_f")] = mu;
  rc = run(m, 1e-3, 0, T, NULL, &res, need, NULL, p, &err);
  tap_ok(rc == MBD_OK && res.outcome == MBD_OUT_SLIP && res.fail == 0 && !res.slip_impact,
         "rocker: mu below the need: outcome %s of contact %d in stance", mbd_outcome_name(res.outcome),
         res.fail);
  tap_near(res.t, tc, 1e-8, "rocker: slip at the first crossing of mu (the samples')");
  tap_near(need[0].stance, mu, 1e-9, "rocker: the need recorded up to the slip is mu");
  /* a negative mu at run time (a sweep sets the parameters): an error */
  p[mbd_model_find_p(m, "mu_f")] = -0.25;
  rc = run(m, 1e-3, 0, T, NULL, &res, NULL, NULL, p, &err);
  tap_ok(rc == MBD_EMODEL && strstr(err.msg, "fr-rocker.xml:") && strstr(err.msg, "'rim'") &&
             strstr(err.msg, "-0.25"),
         "rocker: mu = -0.25 at run time is an error naming file, line and contact (%s)",
         rc ? err.msg : "no error");
  free(p);
  free(fine.t);
  free(fine.r);
  mbd_model_free(m);
}

/* ---- 4. lift-off: unbounded -------------------------------------------- */

static void test_liftoff(void)
{
  mbd_model *m = load("models/compass.xml", 0, NULL);
  mbd_sim_opts so;
  mbd_sim_result res;
  mbd_friction_need n;
  mbd_err err;
  if (!m) {
    tap_ok(0, "lift-off: load");
    return;
  }
  mbd_data *d = mbd_data_alloc(m, &err);
  mbd_sim_opts_default(&so);
  so.friction = 1;
  mbd_sim *s = mbd_sim_alloc(m, &so, &err);
  int f1 = mbd_model_find_contact(m, "foot1");
  double v[3] = {0.2015, -6.0, -1.1205};   /* launched fast over the stance foot */
  int rc = mbd_initial_state(m, d, &err);
  if (rc == MBD_OK) rc = mbd_section_state(m, d, 3, m->section.indep, v, &err);
  if (rc == MBD_OK) rc = mbd_sim_run(s, d, 5, INFINITY, &res, &err);
  tap_ok(rc == MBD_OK && res.outcome == MBD_OUT_LOST_CONTACT && mbd_sim_friction(s, f1, 1, &n) == MBD_OK &&
             n.has_stance && n.stance == INFINITY && n.t_stance == res.t,
         "lift-off: the need of foot1 at its lift-off (t = %.6f) is unbounded (%g)", res.t,
         n.has_stance ? n.stance : -1.0);
  tap_ok(mbd_sim_friction(s, -1, 1, &n) == MBD_EINVAL && mbd_sim_friction(s, 2, 1, &n) == MBD_EINVAL,
         "mbd_sim_friction: no such contact is MBD_EINVAL");
  mbd_sim_free(s);
  mbd_sim_opts_default(&so);   /* not tracked */
  s = mbd_sim_alloc(m, &so, &err);
  tap_ok(mbd_sim_friction(s, f1, 0, &n) == MBD_EINVAL, "mbd_sim_friction: not tracked is MBD_EINVAL");
  mbd_sim_free(s);
  mbd_data_free(d);
  mbd_model_free(m);
}

/* ---- 5. mu on the compass walker --------------------------------------- */

static void test_compass_mu(void)
{
  mbd_model *m0 = load("models/compass.xml", 0, NULL);
  const char *lo[] = {"mu_f=0.16"}, *st[] = {"mu_f=0.145"}, *hi[] = {"mu_f=0.2"};
  mbd_model *ml = load("tests/models/fr-compass.xml", 1, lo), *ms = load("tests/models/fr-compass.xml", 1, st);
  mbd_model *mh = load("tests/models/fr-compass.xml", 1, hi);
  mbd_sim_result r0, r;
  mbd_friction_need need[2];
  mbd_err err;
  double q0[8], q1[8];
  if (!m0 || !ml || !ms || !mh) {
    tap_ok(0, "compass mu: load");
    goto out;
  }
  int f1 = mbd_model_find_contact(ml, "foot1"), f2 = mbd_model_find_contact(ml, "foot2");
  /* the reference: no mu, no friction tracking */
  {
    mbd_sim_opts so;
    mbd_data *d = mbd_data_alloc(m0, &err);
    mbd_sim_opts_default(&so);
    mbd_sim *s = mbd_sim_alloc(m0, &so, &err);
    int rc = mbd_initial_state(m0, d, &err);
    if (rc == MBD_OK) rc = mbd_sim_run(s, d, 5, INFINITY, &r0, &err);
    memcpy(q0, d->q, 2 * (size_t)m0->nq * sizeof(double));
    mbd_sim_free(s);
    mbd_data_free(d);
    tap_ok(rc == MBD_OK && r0.outcome == MBD_OUT_COMPLETED, "compass: five steps without mu");
  }
  int rc = run(ml, 1e-3, 5, INFINITY, NULL, &r, need, NULL, NULL, &err);
  tap_ok(rc == MBD_OK && r.outcome == MBD_OUT_SLIP && r.fail == f2 && r.slip_impact && r.steps == 0,
         "mu = 0.16 (below the impact need 0.1664): slip of foot2 at the heel strike (%s, contact %d)",
         mbd_outcome_name(r.outcome), r.fail);
  mbd_sim_result r1;
  {
    mbd_sim_opts so;
    mbd_data *d = mbd_data_alloc(m0, &err);
    mbd_sim_opts_default(&so);
    mbd_sim *s = mbd_sim_alloc(m0, &so, &err);
    mbd_initial_state(m0, d, &err);
    mbd_sim_run(s, d, 1, INFINITY, &r1, &err);
    mbd_sim_free(s);
    mbd_data_free(d);
  }
  tap_ok(r.t == r1.last.t, "... at the time of the first heel strike (%.15g s)", r.t);
  tap_ok(need[f2].has_impact && need[f2].impact > 0.16 && need[f2].mu == 0.16, "... whose need %.9g > mu",
         need[f2].impact);
  rc = run(ms, 1e-3, 5, INFINITY, NULL, &r, need, NULL, NULL, &err);
  tap_ok(rc == MBD_OK && r.outcome == MBD_OUT_SLIP && r.fail == f1 && !r.slip_impact && r.t == 0.0,
         "mu = 0.145 (below the stance need 0.14513 just after heel strike): slip of foot1 at once "
         "(%s, contact %d, t = %g)", mbd_outcome_name(r.outcome), r.fail, r.t);
  rc = run(mh, 1e-3, 5, INFINITY, NULL, &r, need, q1, NULL, &err);
  int same = rc == MBD_OK && r.outcome == MBD_OUT_COMPLETED && r.steps == 5 && r.t == r0.t;
  for (int i = 0; i < 2 * m0->nq; i++) same = same && q1[i] == q0[i];
  tap_ok(same, "mu = 0.2 (above the need): the five steps bit for bit as without friction");
  tap_ok(need[f1].stance < 0.2 && need[f2].impact < 0.2 && need[f1].mu == 0.2,
         "... with the needs %.6f (stance), %.6f (impact) below mu", need[f1].stance, need[f2].impact);
out:
  mbd_model_free(m0);
  mbd_model_free(ml);
  mbd_model_free(ms);
  mbd_model_free(mh);
}

/* ---- 6. bad mu --------------------------------------------------------- */

static void test_bad_mu(void)
{
  static const struct {
    const char *file, *set, *what, *line, *says;
  } bad[] = {
      {"tests/models/fr-compass.xml", "mu_f=-0.1", "negative", "fr-compass.xml:30:", "= -0.1 must be finite and >= 0"},
      {"tests/models/fr-compass.xml", "mu_f=-0", "minus zero is zero", NULL, NULL},
      {"tests/models/bad-mu-nan.xml", NULL, "NaN", "bad-mu-nan.xml:11:", "= NaN (not a number) must be"},
      {"tests/models/bad-mu-state.xml", NULL, "a coordinate", "bad-mu-state.xml:11:", "unknown name 'th'"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    mbd_err err;
    const char *set[] = {bad[i].set};
    mbd_model *m = mbd_model_load(src_path(bad[i].file), bad[i].set ? 1 : 0, set, &err);
    if (!bad[i].line)
      tap_ok(m && m->n_mu == 2, "mu (%s, %s): loads", bad[i].what, bad[i].set);
    else
      tap_ok(!m && strstr(err.msg, bad[i].line) && strstr(err.msg, "mu") && strstr(err.msg, bad[i].says),
             "bad mu (%s): a load error naming file, line and the value (%s)", bad[i].what,
             m ? "loaded" : err.msg);
    mbd_model_free(m);
  }
}

int main(void)
{
  /* compared digit for digit with the planar / frictionless model's full
   * equations (the reduced ones, the default, differ at the integration
   * error; friction needs keep the full equations anyway) */
  setenv("MBD_REDUCE", "0", 1);
  test_compass_impact();
  test_rimless();
  test_rimless3d();
  test_rocker();
  test_liftoff();
  test_compass_mu();
  test_bad_mu();
  return tap_done();
}
