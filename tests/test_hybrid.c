/* tests/test_hybrid.c — the hybrid simulation (libmbd/hybrid): the compass
 * walker of Wisse & Schwab walks and its period settles; RK4 converges with
 * order 4 through a heel strike; energy is conserved between impacts and the
 * energy lost at a heel strike balances the potential energy released along
 * the slope; falls, lift-off and timeouts are named outcomes; a gap that dips
 * below the floor and back inside one RK4 step is caught at its first
 * crossing; the hind foot leaves the floor after a heel strike; simultaneous
 * impacts are handled in a defined order.
 *
 * Models: models/compass.xml (MBD_SRCDIR), tests/models/th-compass-release.xml
 * (the same with liftoff="release"), tests/models/th-dip.xml (a pendulum
 * whose point foot passes under the floor), tests/models/th-twin.xml (two
 * mirrored arms striking their joint stops at the same instant). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

static char path_buf[4][4096];

static const char *src_path(int slot, const char *rel)
{
  const char *dir = getenv("MBD_SRCDIR");
  if (!dir || !*dir) dir = MBD_SRCDIR;
  snprintf(path_buf[slot], sizeof path_buf[slot], "%s/%s", dir, rel);
  return path_buf[slot];
}

static mbd_model *load(const char *rel, size_t nset, const char *const *set)
{
  mbd_err err;
  mbd_model *m = mbd_model_load(src_path(0, rel), nset, set, &err);
  if (!m) tap_diag("loading %s: %s", rel, err.msg);
  return m;
}

static double maxabs_diff(int n, const double *a, const double *b)
{
  double e = 0.0;
  for (int i = 0; i < n; i++) e = fmax(e, fabs(a[i] - b[i]));
  return e;
}

/* ---- an observer that records events ----------------------------------- */

#define MAX_EV 256

typedef struct log_ctx {
  mbd_data *scratch;       /* for gaps and velocities of contacts */
  int n;                   /* events recorded (phase 1) */
  mbd_event ev[MAX_EV];
  int n0;                  /* phase-0 events */
  mbd_event ev0[MAX_EV];
  /* the first foot impact: normal velocity of every contact just after it */
  int have_first;
  double first_vn[8];
  unsigned char first_active_before[8], first_active_after[8];
  /* sample statistics */
  long samples;
  double min_gap_inactive;  /* over samples, of inactive contacts with a guard-free check */
  double t_prev;
  int monotone;
  int stop_at_first_event;  /* return 1 at the first phase-0 event */
  double lam_start[8];      /* contact normal forces at the start */
  double lam_ev0[MAX_EV];   /* normal force of the event's contact at phase 0 */
  double end_q[16], end_qd[16];  /* state at the last observer call */
} log_ctx;

static double contact_vn(const mbd_model *m, mbd_data *x, int c)
{
  int k = m->contacts[c].comp0;
  const double *D = x->pos + m->ncomp + (size_t)k * m->nq;
  double v = 0.0;
  for (int j = 0; j < m->nq; j++) v += D[j] * x->qd[j];
  return v;
}

static int log_obs(void *ctx, const mbd_model *m, const mbd_data *d, const mbd_event *ev)
{
  log_ctx *L = ctx;
  if (m->nq <= 16) {
    memcpy(L->end_q, d->q, (size_t)m->nq * sizeof(double));
    memcpy(L->end_qd, d->qd, (size_t)m->nq * sizeof(double));
  }
  if (!ev && L->samples == 0 && m->nc <= 8)
    for (int c = 0; c < m->nc; c++)
      L->lam_start[c] = d->active[c] ? d->lambda[m->contacts[c].comp0] : 0.0;
  if (!ev) {
    if (L->samples > 0 && !(d->t > L->t_prev)) L->monotone = 0;
    L->t_prev = d->t;
    L->samples++;
    return 0;
  }
  if (ev->phase == 0) {
    if (L->n0 < MAX_EV) {
      if (!L->have_first && m->nc <= 8)
        for (int c = 0; c < m->nc; c++) L->first_active_before[c] = d->active[c];
      L->lam_ev0[L->n0] = ev->kind == MBD_EV_FAIL ? 0.0 : d->lambda[m->contacts[ev->contact].comp0];
      L->ev0[L->n0++] = *ev;
    }
    return L->stop_at_first_event;
  }
  if (L->n < MAX_EV) L->ev[L->n++] = *ev;
  if (ev->kind == MBD_EV_IMPACT && ev->is_step && !L->have_first && m->nc <= 8 && L->scratch) {
    mbd_data_copy_state(m, L->scratch, d);
    mbd_positions(m, L->scratch);
    for (int c = 0; c < m->nc; c++) {
      L->first_vn[c] = contact_vn(m, L->scratch, c);
      L->first_active_after[c] = d->active[c];
    }
    L->have_first = 1;
  }
  return 0;
}

static void log_init(log_ctx *L, mbd_data *scratch)
{
  memset(L, 0, sizeof *L);
  L->scratch = scratch;
  L->monotone = 1;
}

/* ---- 1. the compass walker walks 50 steps ------------------------------ */

static void test_walk50(const mbd_model *m)
{
  mbd_err err;
  mbd_sim_opts o;
  mbd_sim_result res;
  mbd_data *d = mbd_data_alloc(m, &err), *scratch = mbd_data_alloc(m, &err);
  log_ctx *L = calloc(1, sizeof *L);
  mbd_sim_opts_default(&o);
  mbd_sim *s = mbd_sim_alloc(m, &o, &err);
  log_init(L, scratch);
  int ok = d && scratch && s && mbd_initial_state(m, d, &err) == MBD_OK;
  tap_ok(ok, "compass: data, simulation and Table 2 initial state");
  if (!ok) goto out;
  mbd_sim_set_observer(s, log_obs, L);
  int rc = mbd_sim_run(s, d, 50, INFINITY, &res, &err);
  tap_ok(rc == MBD_OK && res.outcome == MBD_OUT_COMPLETED && res.steps == 50,
         "compass (RK4, dt 1e-3): 50 steps without falling (rc %d, outcome %s, %d steps, t %.6f)",
         rc, mbd_outcome_name(res.outcome), res.steps, res.t);
  /* the step events */
  double per[64];
  int np = 0, alternate = 1, prev = -1;
  for (int i = 0; i < L->n && np < 64; i++) {
    if (L->ev[i].kind != MBD_EV_IMPACT || !L->ev[i].is_step) continue;
    if (prev >= 0 && L->ev[i].contact == prev) alternate = 0;
    prev = L->ev[i].contact;
    per[np++] = L->ev[i].period;
  }
  tap_ok(np == 50, "compass: the observer saw 50 foot impacts (%d)", np);
  tap_ok(alternate, "compass: the struck foot alternates foot1/foot2");
  tap_ok(L->monotone && L->samples > 20000,
         "compass: %ld samples with increasing time", L->samples);
  char buf[4096];
  size_t len = 0;
  for (int i = 0; i < np; i++)
    len += (size_t)snprintf(buf + len, sizeof buf - len, "%s%.9f", i ? " " : "", per[i]);
  tap_diag("periods: %s", buf);
  double var = 0.0;
  for (int i = np - 10; i < np; i++)
    if (i > 0) var = fmax(var, fabs(per[i] - per[i - 1]));
  tap_ok(np == 50 && var < 1e-6,
         "compass: the period of the last 10 steps varies by %.3e s (< 1e-6), period %.9f s", var,
         np ? per[np - 1] : 0.0);
  tap_ok(np == 50 && fabs(per[np - 1] - 0.45) < 0.01,
         "compass: the settled period %.6f s is the paper's (about 0.45 s)", np ? per[np - 1] : 0.0);
  tap_ok(res.last.kind == MBD_EV_IMPACT && res.last.is_step && res.last.t == res.t,
         "compass: res.last is the 50th impact (t %.9f)", res.last.t);
out:
  free(L);
  mbd_sim_free(s);
  mbd_data_free(d);
  mbd_data_free(scratch);
}

/* ---- 2. RK4 converges with order 4 through the first heel strike ------- */

/* One step from Table 2: state just after the first heel strike and its time. */
static int one_step(const mbd_model *m, const mbd_sim_opts *o, double *y, double *t)
{
  mbd_err err;
  mbd_sim_result res;
  mbd_data *d = mbd_data_alloc(m, &err);
  mbd_sim *s = mbd_sim_alloc(m, o, &err);
  int rc = -1;
  if (d && s && mbd_initial_state(m, d, &err) == MBD_OK &&
      mbd_sim_run(s, d, 1, INFINITY, &res, &err) == MBD_OK && res.outcome == MBD_OUT_COMPLETED &&
      res.steps == 1) {
    memcpy(y, d->q, 2 * (size_t)m->nq * sizeof(double));
    *t = res.t;
    rc = 0;
  }
  mbd_sim_free(s);
  mbd_data_free(d);
  return rc;
}

static void test_rk4_order(const mbd_model *m)
{
  mbd_sim_opts o;
  double yref[32], tref, y[3][32], t[3], ey[3], et[3];
  const double dt0 = 0.01;
  int nq = m->nq;
  mbd_sim_opts_default(&o);
  o.method = MBD_INTEG_DOPRI5;
  o.rtol = o.atol = 1e-13;
  int ok = one_step(m, &o, yref, &tref) == 0;
  tap_ok(ok, "order: dopri 1e-13 reference step (t = %.15f)", ok ? tref : 0.0);
  for (int k = 0; k < 3; k++) {
    mbd_sim_opts_default(&o);
    o.dt = dt0 / (1 << k);
    ok = one_step(m, &o, y[k], &t[k]) == 0 && ok;
    ey[k] = ok ? maxabs_diff(2 * nq, y[k], yref) : NAN;
    et[k] = ok ? fabs(t[k] - tref) : NAN;
    tap_diag("dt = %.5f: |dy| = %.3e  |dt_event| = %.3e", o.dt, ey[k], et[k]);
  }
  for (int k = 0; k < 2; k++) {
    double ry = ey[k] / ey[k + 1], rt = et[k] / et[k + 1];
    tap_ok(ry >= 12 && ry <= 20, "order: state error ratio dt %.4f / %.4f = %.2f (12..20)",
           dt0 / (1 << k), dt0 / (2 << k), ry);
    tap_ok(rt >= 12 && rt <= 20, "order: event time error ratio dt %.4f / %.4f = %.2f (12..20)",
           dt0 / (1 << k), dt0 / (2 << k), rt);
  }
}

/* ---- 3. energy --------------------------------------------------------- */

static void test_energy(const mbd_model *m)
{
  mbd_err err;
  mbd_gait_opts go;
  mbd_fp_result *fp = calloc(1, sizeof *fp);
  mbd_gait_opts_default(&go);
  go.sim.method = MBD_INTEG_DOPRI5;
  go.sim.rtol = go.sim.atol = 1e-12;
  mbd_gait *g = mbd_gait_alloc(m, &go, &err);
  double v[3] = {0.15, -1.0, -1.0};
  int ok = g && mbd_gait_nv(g) == 3 && mbd_gait_fixedpoint(g, v, fp, NULL, NULL, &err) == MBD_OK &&
           fp->converged;
  tap_ok(ok, "energy: fixed point from {0.15, -1, -1} with dopri 1e-12: %.12f %.12f %.12f "
             "(residual %.2e)",
         v[0], v[1], v[2], fp->residual);
  mbd_gait_free(g);
  if (!ok) {
    free(fp);
    return;
  }

  mbd_data *d = mbd_data_alloc(m, &err), *scratch = mbd_data_alloc(m, &err);
  mbd_sim_opts o = go.sim;
  o.energy = 1;
  mbd_sim *s = mbd_sim_alloc(m, &o, &err);
  log_ctx *L = calloc(1, sizeof *L);
  mbd_sim_result res;
  log_init(L, scratch);
  ok = d && s && mbd_section_state(m, d, m->section.n_indep, m->section.indep, v, &err) == MBD_OK;
  tap_ok(ok, "energy: section state at the fixed point");
  if (!ok) goto out;
  mbd_sim_set_observer(s, log_obs, L);
  int rc = mbd_sim_run(s, d, 6, INFINITY, &res, &err);
  tap_ok(rc == MBD_OK && res.outcome == MBD_OUT_COMPLETED && res.steps == 6,
         "energy: 6 steps from the fixed point (outcome %s)", mbd_outcome_name(res.outcome));
  double mass = 0.0;
  {
    int ip = mbd_model_find_p(m, "m");
    mass = 2.0 * d->p[ip];   /* two legs, massless hip */
  }
  double gg = d->p[mbd_model_find_p(m, "g")], gam = d->p[mbd_model_find_p(m, "gamma")];
  double dmax = 0.0, bal = 0.0;
  int ns = 0;
  for (int i = 0; i < L->n; i++) {
    const mbd_event *e = &L->ev[i];
    if (e->kind != MBD_EV_IMPACT || !e->is_step) continue;
    double pe = mass * gg * sin(gam) * e->step_length;
    tap_diag("step %d: t %.12f length %.15f E_loss %.15e  M g sin(gamma) L %.15e  diff %.2e  "
             "drift %.2e",
             ns + 1, e->t, e->step_length, e->energy_loss, pe, e->energy_loss - pe, e->drift);
    dmax = fmax(dmax, e->drift);
    bal = fmax(bal, fabs(e->energy_loss - pe));
    ns++;
  }
  tap_ok(ns == 6 && dmax < 1e-10, "energy: drift between impacts %.3e J per step (< 1e-10)", dmax);
  tap_ok(res.drift_max < 1e-10 && res.drift_max >= dmax,
         "energy: res.drift_max %.3e J (< 1e-10, >= every step's)", res.drift_max);
  tap_ok(ns == 6 && bal < 1e-9,
         "energy: E_loss = M g sin(gamma) * step length at the fixed point to %.3e J (< 1e-9)", bal);
  tap_ok(ns == 6 && L->ev[0].energy_loss > 0.03 && L->ev[0].energy_loss < 0.033,
         "energy: the loss per step is the paper's 0.0315 J (%.6f)", L->ev[0].energy_loss);
out:
  free(L);
  free(fp);
  mbd_sim_free(s);
  mbd_data_free(d);
  mbd_data_free(scratch);
}

/* ---- 4. a backward kick: the walker falls, named ---------------------- */

static void run_from_section(const mbd_model *m, const double *v, const mbd_sim_opts *o,
                             int steps, mbd_sim_result *res, int *rc, log_ctx *L)
{
  mbd_err err;
  mbd_data *d = mbd_data_alloc(m, &err);
  mbd_sim *s = mbd_sim_alloc(m, o, &err);
  *rc = -100;
  res->outcome = MBD_OUT_ERROR;
  if (d && s && mbd_section_state(m, d, m->section.n_indep, m->section.indep, v, &err) == MBD_OK) {
    if (L) {
      L->scratch = NULL;
      mbd_sim_set_observer(s, log_obs, L);
    }
    *rc = mbd_sim_run(s, d, steps, INFINITY, res, &err);
    if (*rc != MBD_OK) tap_diag("run: %s", err.msg);
  }
  mbd_sim_free(s);
  mbd_data_free(d);
}

static const char *outcome_label(const mbd_model *m, const mbd_sim_result *res)
{
  if (res->outcome == MBD_OUT_FAIL && res->fail >= 0 && res->fail < m->n_fails)
    return m->fail_names[res->fail];
  return mbd_outcome_name(res->outcome);
}

/* compass.xml has liftoff="fail" on both feet: a walker toppling backward
 * unloads its stance foot (an inverted pendulum loses contact when
 * cos(phi) drops to about 2/3 of its value at the start) before the hip comes
 * down to l/2, so the named outcome is lost-contact; the same model with
 * liftoff="release" (th-compass-release.xml) goes on to 'fell-backward'. */
static void test_fall(const mbd_model *m)
{
  mbd_sim_opts o;
  mbd_sim_result res;
  int rc;
  log_ctx *L = calloc(1, sizeof *L);
  double v[3] = {0.2015, 1.5, -1.1205};   /* Table 2 pose, stance leg kicked backward */
  int f1 = mbd_model_find_contact(m, "foot1"), iphi1 = mbd_model_find_q(m, "phi1");
  mbd_sim_opts_default(&o);
  log_init(L, NULL);
  run_from_section(m, v, &o, 50, &res, &rc, L);
  tap_diag("backward kick phi1' = +1.5 (compass.xml): outcome %s at t = %.6f after %d steps",
           outcome_label(m, &res), res.t, res.steps);
  tap_ok(rc == MBD_OK && res.outcome == MBD_OUT_LOST_CONTACT && res.fail == f1 && res.steps == 0,
         "fall: a backward kick ends in the named outcome lost-contact of foot1 (got '%s', "
         "contact %d)",
         outcome_label(m, &res), res.fail);
  tap_ok(L->n0 == 1 && L->ev0[0].kind == MBD_EV_LIFTOFF && L->end_q[iphi1] > 0.8 &&
             L->end_qd[iphi1] > 0.0,
         "fall: ...while toppling backward (phi1 %.4f rad, phi1' %.4f rad/s at t %.4f)",
         L->end_q[iphi1], L->end_qd[iphi1], res.t);

  mbd_model *mr = load("tests/models/th-compass-release.xml", 0, NULL);
  tap_ok(mr != NULL, "fall: load tests/models/th-compass-release.xml (liftoff=\"release\")");
  if (!mr) goto out;
  run_from_section(mr, v, &o, 50, &res, &rc, NULL);
  tap_diag("backward kick phi1' = +1.5 (release): outcome %s at t = %.6f after %d steps",
           outcome_label(mr, &res), res.t, res.steps);
  tap_ok(rc == MBD_OK && res.outcome == MBD_OUT_FAIL &&
             strcmp(outcome_label(mr, &res), "fell-backward") == 0 && res.t > 0.2 && res.t < 1.0,
         "fall: with liftoff=release it is MBD_OUT_FAIL 'fell-backward' (got '%s' at t %.6f)",
         outcome_label(mr, &res), res.t);
  v[1] = -2.2;   /* a forward shove */
  v[2] = 0.0;
  run_from_section(mr, v, &o, 50, &res, &rc, NULL);
  tap_diag("forward shove phi1' = -2.2, phi2' = 0 (release): outcome %s at t = %.6f after %d "
           "steps",
           outcome_label(mr, &res), res.t, res.steps);
  tap_ok(rc == MBD_OK && res.outcome == MBD_OUT_FAIL &&
             strcmp(outcome_label(mr, &res), "fell-forward") == 0,
         "fall: a forward shove is MBD_OUT_FAIL 'fell-forward' (got '%s' at t %.6f)",
         outcome_label(mr, &res), res.t);
  mbd_model_free(mr);
out:
  free(L);
}

/* ---- 5. the hind foot leaves the floor after the heel strike ----------- */

static void test_hind_foot(const mbd_model *m)
{
  mbd_err err;
  mbd_sim_opts o;
  mbd_sim_result res;
  mbd_data *d = mbd_data_alloc(m, &err), *scratch = mbd_data_alloc(m, &err);
  mbd_sim *s;
  log_ctx *L = calloc(1, sizeof *L);
  int f1 = mbd_model_find_contact(m, "foot1"), f2 = mbd_model_find_contact(m, "foot2");
  mbd_sim_opts_default(&o);
  s = mbd_sim_alloc(m, &o, &err);
  log_init(L, scratch);
  int ok = d && s && f1 >= 0 && f2 >= 0 && mbd_initial_state(m, d, &err) == MBD_OK;
  if (ok) {
    mbd_sim_set_observer(s, log_obs, L);
    ok = mbd_sim_run(s, d, 1, INFINITY, &res, &err) == MBD_OK && res.outcome == MBD_OUT_COMPLETED;
  }
  ok = ok && L->have_first;
  tap_ok(ok && L->ev[0].contact == f2 && L->first_active_before[f1] && !L->first_active_before[f2],
         "hind foot: the first heel strike is foot2's, with foot1 the stance foot");
  tap_ok(ok && !L->first_active_after[f1] && L->first_active_after[f2],
         "hind foot: after it foot2 is enforced and foot1 released");
  tap_ok(ok && L->first_vn[f1] > 1e-3,
         "hind foot: the released foot1 moves up just after the impact (D_n qd = %.6f m/s > 0)",
         ok ? L->first_vn[f1] : NAN);
  tap_ok(ok && fabs(L->first_vn[f2]) < 1e-12,
         "hind foot: the struck foot2 has no normal velocity after it (%.2e)",
         ok ? L->first_vn[f2] : NAN);
  tap_ok(ok && L->ev[0].impulse > 0.0 && L->ev[0].energy_loss > 0.0,
         "hind foot: compressive impulse %.6f N s, energy lost %.6f J", ok ? L->ev[0].impulse : NAN,
         ok ? L->ev[0].energy_loss : NAN);
  free(L);
  mbd_sim_free(s);
  mbd_data_free(d);
  mbd_data_free(scratch);
}

/* ---- 6. lift-off with liftoff="fail", timeout -------------------------- */

static void test_liftoff(const mbd_model *m)
{
  mbd_sim_opts o;
  mbd_sim_result res;
  int rc;
  log_ctx *L = calloc(1, sizeof *L);
  int f1 = mbd_model_find_contact(m, "foot1");
  mbd_sim_opts_default(&o);
  /* launched fast over the stance foot: the centripetal acceleration of
   * the hip exceeds what gravity can give, the stance foot unloads well
   * before the walker could fall */
  double v[3] = {0.2015, -6.0, -1.1205};
  log_init(L, NULL);
  run_from_section(m, v, &o, 50, &res, &rc, L);
  tap_diag("fast launch phi1' = -6: outcome %s at t = %.6f, contact %d, hip height %.4f",
           mbd_outcome_name(res.outcome), res.t, res.fail, L->end_q[1]);
  tap_ok(rc == MBD_OK && res.outcome == MBD_OUT_LOST_CONTACT && res.fail == f1,
         "lift-off: a fast launch ends in MBD_OUT_LOST_CONTACT of foot1 (%s, contact %d)",
         mbd_outcome_name(res.outcome), res.fail);
  int n_lo = 0;
  for (int i = 0; i < L->n0; i++) n_lo += L->ev0[i].kind == MBD_EV_LIFTOFF;
  tap_ok(n_lo == 1 && L->n0 == 1 && L->ev0[0].contact == f1 && L->ev0[0].t == res.t &&
             res.t > 0.01 && res.t < 0.2 && L->end_q[1] > 0.35,
         "lift-off: one lift-off event of foot1 inside the motion, hip still high (t %.6f, yh %.4f)",
         res.t, L->end_q[1]);
  /* the force as the observer sees it at the event (d->lambda at phase 0),
   * against the walker's weight 2 m g = 19.62 N */
  tap_ok(n_lo == 1 && L->lam_start[f1] > 0.0 && fabs(L->lam_ev0[0]) < 1e-9 * 19.62,
         "lift-off: the normal force at the event is zero (%.3e N; %.4f N at the start)",
         L->lam_ev0[0], L->lam_start[f1]);
  free(L);
}

static void test_timeout(void)
{
  const char *set[] = {"L=0.9"};   /* the foot never reaches the floor */
  mbd_model *m = load("tests/models/th-dip.xml", 1, set);
  mbd_err err;
  mbd_sim_opts o;
  mbd_sim_result res;
  mbd_data *d = m ? mbd_data_alloc(m, &err) : NULL;
  mbd_sim *s;
  mbd_sim_opts_default(&o);
  o.dt = 0.01;
  o.step_time_max = 1.37;
  s = m ? mbd_sim_alloc(m, &o, &err) : NULL;
  int ok = m && d && s && mbd_initial_state(m, d, &err) == MBD_OK;
  int rc = ok ? mbd_sim_run(s, d, 5, INFINITY, &res, &err) : -1;
  tap_ok(ok && rc == MBD_OK && res.outcome == MBD_OUT_TIMEOUT && res.steps == 0,
         "timeout: no impact possible ends in MBD_OUT_TIMEOUT (%s)",
         ok ? mbd_outcome_name(res.outcome) : "-");
  tap_ok(ok && res.t > 1.37 && res.t <= 1.37 + o.dt + 1e-12,
         "timeout: at the first step after step_time_max (t %.6f)", ok ? res.t : NAN);
  /* t_end before the timeout and before the 5 steps asked for: the run is
   * cut short (time-limit, not completed); without a step limit t_end is
   * the end asked for (completed) */
  ok = ok && mbd_initial_state(m, d, &err) == MBD_OK;
  rc = ok ? mbd_sim_run(s, d, 5, 0.853, &res, &err) : -1;
  tap_ok(ok && rc == MBD_OK && res.outcome == MBD_OUT_TIME_LIMIT && fabs(res.t - 0.853) < 1e-12 &&
             strcmp(mbd_outcome_name(res.outcome), "time-limit") == 0,
         "timeout: t_end = 0.853 s before 5 steps ends the run as time-limit at t_end (%s, t %.15f)",
         ok ? mbd_outcome_name(res.outcome) : "-", ok ? res.t : NAN);
  ok = ok && mbd_initial_state(m, d, &err) == MBD_OK;
  rc = ok ? mbd_sim_run(s, d, 0, 0.853, &res, &err) : -1;
  tap_ok(ok && rc == MBD_OK && res.outcome == MBD_OUT_COMPLETED && fabs(res.t - 0.853) < 1e-12,
         "timeout: without a step limit t_end = 0.853 s completes the run (%s, t %.15f)",
         ok ? mbd_outcome_name(res.outcome) : "-", ok ? res.t : NAN);
  mbd_sim_free(s);
  mbd_data_free(d);
  mbd_model_free(m);
}

/* ---- 7. two crossings inside one RK4 step ------------------------------ */

/* first event time of th-dip with the given options (the run is stopped by
 * the observer at the event, before the impact) */
static double dip_event(const mbd_model *m, const mbd_sim_opts *o, int *nev)
{
  mbd_err err;
  mbd_sim_result res;
  mbd_data *d = mbd_data_alloc(m, &err);
  mbd_sim *s = mbd_sim_alloc(m, o, &err);
  log_ctx *L = calloc(1, sizeof *L);
  double t = NAN;
  log_init(L, NULL);
  L->stop_at_first_event = 1;
  *nev = 0;
  if (d && s && mbd_initial_state(m, d, &err) == MBD_OK) {
    mbd_sim_set_observer(s, log_obs, L);
    if (mbd_sim_run(s, d, 1, 2.0, &res, &err) == MBD_OK && L->n0 >= 1 &&
        L->ev0[0].kind == MBD_EV_IMPACT)
      t = L->ev0[0].t;
    *nev = L->n0;
  }
  free(L);
  mbd_sim_free(s);
  mbd_data_free(d);
  return t;
}

typedef struct gap_ctx {
  int c;
  double tmin, gmin;          /* smallest gap at a sample */
  double t_neg0, t_neg1;      /* first and last sample with a negative gap */
  double g_at[4];             /* gap at t = 0, 0.2, 0.4 */
  mbd_data *x;
} gap_ctx;

static int gap_obs(void *ctx, const mbd_model *m, const mbd_data *d, const mbd_event *ev)
{
  gap_ctx *G = ctx;
  if (ev) return 0;
  mbd_data_copy_state(m, G->x, d);
  mbd_positions(m, G->x);
  double g = G->x->pos[m->contacts[G->c].comp0];
  if (g < G->gmin) {
    G->gmin = g;
    G->tmin = d->t;
  }
  if (g < 0 && !(G->t_neg0 >= 0)) G->t_neg0 = d->t;
  if (g < 0) G->t_neg1 = d->t;
  for (int k = 0; k < 3; k++)
    if (fabs(d->t - 0.2 * k) < 1e-9) G->g_at[k] = g;
  return 0;
}

/* the gap along an unarmed run (no impacts) with step dt */
static void dip_gaps(const mbd_model *m, double dt, gap_ctx *G)
{
  mbd_err err;
  mbd_sim_opts o;
  mbd_sim_result res;
  mbd_data *d = mbd_data_alloc(m, &err);
  mbd_sim_opts_default(&o);
  o.dt = dt;
  mbd_sim *s = mbd_sim_alloc(m, &o, &err);
  memset(G, 0, sizeof *G);
  G->gmin = INFINITY;
  G->t_neg0 = G->t_neg1 = -1;
  G->x = mbd_data_alloc(m, &err);
  G->c = 0;
  for (int k = 0; k < 4; k++) G->g_at[k] = NAN;
  if (d && s && G->x && mbd_initial_state(m, d, &err) == MBD_OK) {
    mbd_sim_set_observer(s, gap_obs, G);
    mbd_sim_run(s, d, 0, 0.4, &res, &err);
  }
  mbd_data_free(G->x);
  G->x = NULL;
  mbd_sim_free(s);
  mbd_data_free(d);
}

static void test_dip(void)
{
  const char *unarmed[] = {"armed=0"};
  const char *grav[] = {"g=9.81"};
  const char *grav_unarmed[] = {"g=9.81", "armed=0"};
  mbd_model *m = load("tests/models/th-dip.xml", 0, NULL);
  mbd_model *mu = load("tests/models/th-dip.xml", 1, unarmed);
  mbd_model *mg = load("tests/models/th-dip.xml", 1, grav);
  mbd_model *mgu = load("tests/models/th-dip.xml", 2, grav_unarmed);
  mbd_sim_opts o;
  gap_ctx G;
  int nev;
  tap_ok(m && mu && mg && mgu, "dip: load tests/models/th-dip.xml (and with --set)");
  if (!(m && mu && mg && mgu)) goto out;

  /* g = 0: the motion is exact for RK4; the first crossing is analytic */
  double t1 = (0.6 - acos(1.0 / 1.01)) / 5.3, t2 = (0.6 + acos(1.0 / 1.01)) / 5.3;
  dip_gaps(mu, 0.2, &G);
  tap_ok(G.g_at[0] > 0.1 && G.g_at[1] > 0.05 && G.g_at[2] > 0.05,
         "dip (g = 0): the gap is positive at the RK4 step ends t = 0, 0.2, 0.4 (%.4f %.4f %.4f)",
         G.g_at[0], G.g_at[1], G.g_at[2]);
  dip_gaps(mu, 1e-3, &G);
  tap_ok(G.gmin < -0.005 && G.t_neg0 > t1 - 2e-3 && G.t_neg1 < t2 + 2e-3,
         "dip (g = 0): ...but negative in between (fine steps: min %.5f at %.4f s, below 0 on "
         "[%.4f, %.4f])",
         G.gmin, G.tmin, G.t_neg0, G.t_neg1);
  mbd_sim_opts_default(&o);
  o.dt = 0.2;
  double te = dip_event(m, &o, &nev);
  tap_ok(nev >= 1 && fabs(te - t1) < 1e-10,
         "dip (g = 0, dt 0.2): the FIRST crossing is caught: %.15f vs exact %.15f (second at %.4f)",
         te, t1, t2);

  /* g = 9.81: compare with a fine-step reference */
  dip_gaps(mgu, 0.2, &G);
  double ga0 = G.g_at[0], ga1 = G.g_at[1];
  dip_gaps(mgu, 1e-4, &G);
  tap_ok(ga0 > 0 && ga1 > 0 && G.gmin < 0,
         "dip (g = 9.81): gap %.4f and %.4f at the ends of the first 0.2 s step, min %.5f at %.4f "
         "s in between (below 0 on [%.4f, %.4f])",
         ga0, ga1, G.gmin, G.tmin, G.t_neg0, G.t_neg1);
  double span = G.t_neg1 - G.t_neg0;
  mbd_sim_opts_default(&o);
  o.method = MBD_INTEG_DOPRI5;
  o.rtol = o.atol = 1e-12;
  double tref = dip_event(mg, &o, &nev);
  mbd_sim_opts_default(&o);
  o.dt = 1e-4;
  double tfine = dip_event(mg, &o, &nev);
  tap_ok(fabs(tref - tfine) < 1e-9, "dip (g = 9.81): fine RK4 and dopri references agree: %.12f "
                                   "vs %.12f",
         tfine, tref);
  mbd_sim_opts_default(&o);
  o.dt = 0.2;
  te = dip_event(mg, &o, &nev);
  tap_diag("dip (g = 9.81, dt 0.2): event %.9f, reference first crossing %.9f, dip %.4f s long",
           te, tref, span);
  tap_ok(fabs(te - tref) < 0.1 * span,
         "dip (g = 9.81, dt 0.2): the first crossing is caught (%.6f vs %.6f; |err| < 10%% of the "
         "%.4f s dip)",
         te, tref, span);
  o.dt = 0.05;
  double te2 = dip_event(mg, &o, &nev);
  o.dt = 0.025;
  double te3 = dip_event(mg, &o, &nev);
  tap_diag("dip (g = 9.81): event error dt 0.05: %.3e, dt 0.025: %.3e (ratio %.2f)",
           fabs(te2 - tref), fabs(te3 - tref), fabs(te2 - tref) / fabs(te3 - tref));
  tap_ok(fabs(te3 - tref) < fabs(te2 - tref) && fabs(te2 - tref) < fabs(te - tref),
         "dip (g = 9.81): the event time converges as dt falls (0.2, 0.05, 0.025)");
out:
  mbd_model_free(m);
  mbd_model_free(mu);
  mbd_model_free(mg);
  mbd_model_free(mgu);
}

/* ---- 8. simultaneous impacts ------------------------------------------- */

/* Order of simultaneous events, as mbd_sim_run defines it: the earliest
 * crossing wins; ties (equal located times) go to impacts before lift-offs
 * before fails, and among impacts to the lowest contact index; every other
 * inactive contact that touches (|gap| <= 1e-10) and closes at that instant
 * takes part in the same impact (eq 6 with all of them, then the unilateral
 * check).  th-twin strikes its two stops at the same instant by symmetry. */
static void test_simultaneous(void)
{
  mbd_model *m = load("tests/models/th-twin.xml", 0, NULL);
  mbd_err err;
  mbd_sim_opts o;
  mbd_sim_result res;
  log_ctx *L = calloc(1, sizeof *L);
  mbd_data *d = m ? mbd_data_alloc(m, &err) : NULL;
  mbd_sim *s;
  mbd_sim_opts_default(&o);
  o.dt = 2.5e-3;
  s = m ? mbd_sim_alloc(m, &o, &err) : NULL;
  log_init(L, NULL);
  int ok = m && d && s && mbd_initial_state(m, d, &err) == MBD_OK;
  tap_ok(ok, "simultaneous: load tests/models/th-twin.xml");
  if (!ok) goto out;
  int s1 = mbd_model_find_contact(m, "stop1"), s2 = mbd_model_find_contact(m, "stop2");
  int ia1 = mbd_model_find_q(m, "a1"), ia2 = mbd_model_find_q(m, "a2");
  mbd_sim_set_observer(s, log_obs, L);
  int rc = mbd_sim_run(s, d, 0, 1.5, &res, &err);
  if (rc != MBD_OK) tap_diag("run: %s", err.msg);
  for (int i = 0; i < L->n; i++)
    tap_diag("twin event %d: kind %d contact %s t %.12f impulse %.6f", i, L->ev[i].kind,
             m->contacts[L->ev[i].contact].name, L->ev[i].t, L->ev[i].impulse);
  tap_ok(rc == MBD_OK && res.outcome == MBD_OUT_COMPLETED && fabs(res.t - 1.5) < 1e-12,
         "simultaneous: the run completes at t_end (%s, t %.6f)", mbd_outcome_name(res.outcome),
         res.t);
  tap_ok(L->n == 1 && L->ev[0].kind == MBD_EV_IMPACT && L->ev[0].contact == s1 && !L->ev[0].is_step,
         "simultaneous: one impact event, named after the lower index stop1 (%d events)", L->n);
  tap_ok(d->active[s1] && d->active[s2], "simultaneous: both stops are enforced after it");
  tap_ok(d->q[ia1] <= 0.3 + 1e-9 && d->q[ia2] >= -0.3 - 1e-9,
         "simultaneous: neither arm passes its stop (a1 %.12f, a2 %.12f)", d->q[ia1], d->q[ia2]);
  tap_ok(fabs(d->qd[ia1]) < 1e-12 && fabs(d->qd[ia2]) < 1e-12,
         "simultaneous: both arms are at rest on their stops (%.2e %.2e)", d->qd[ia1], d->qd[ia2]);
  /* the base keeps the momentum of the whole system (no external y force) */
  int iy = mbd_model_find_q(m, "y");
  tap_ok(L->n == 1 && fabs(d->qd[iy]) > 1e-3, "simultaneous: the base moves on (y' = %.6f)",
         d->qd[iy]);
out:
  free(L);
  mbd_sim_free(s);
  mbd_data_free(d);
  mbd_model_free(m);
}

/* ---- 9. an observer that stops the run ---------------------------------- */

typedef struct stop_ctx {
  int phase_stop;   /* stop at this phase of the first foot impact */
  double t_ev;
  int calls;
} stop_ctx;

static int stop_obs(void *ctx, const mbd_model *m, const mbd_data *d, const mbd_event *ev)
{
  stop_ctx *c = ctx;
  (void)m;
  (void)d;
  c->calls++;
  if (ev && ev->kind == MBD_EV_IMPACT && ev->phase == c->phase_stop) {
    c->t_ev = ev->t;
    return 1;
  }
  return 0;
}

static void test_observer_stop(const mbd_model *m)
{
  mbd_err err;
  mbd_sim_opts o;
  mbd_sim_result res;
  mbd_data *d = mbd_data_alloc(m, &err);
  mbd_sim_opts_default(&o);
  mbd_sim *s = mbd_sim_alloc(m, &o, &err);
  for (int phase = 0; phase < 2; phase++) {
    stop_ctx c = {phase, NAN, 0};
    int ok = d && s && mbd_initial_state(m, d, &err) == MBD_OK;
    if (ok) {
      mbd_sim_set_observer(s, stop_obs, &c);
      ok = mbd_sim_run(s, d, 10, INFINITY, &res, &err) == MBD_OK;
    }
    tap_ok(ok && res.outcome == MBD_OUT_COMPLETED && res.steps == phase && res.t == c.t_ev &&
               (phase == 0 || res.last.t == c.t_ev),
           "observer: a stop at phase %d of the first heel strike ends the run there, completed, "
           "with %d step(s) counted (got %d, t %.9f)",
           phase, phase, ok ? res.steps : -1, ok ? res.t : NAN);
  }
  mbd_sim_free(s);
  mbd_data_free(d);
}

/* mbd_sim_nfev counts every evaluation of the dynamics: 50 plain RK4 steps
 * (0.05 s from Table 2's state, no event) cost 1 + 4 × 50, the step-end
 * evaluation being the next step's first stage (it used to count 3 a step) */
static void test_nfev(const mbd_model *m)
{
  mbd_err err;
  mbd_sim_opts o;
  mbd_sim_result res;
  mbd_data *d = mbd_data_alloc(m, &err);
  mbd_sim_opts_default(&o);
  o.dt = 1e-3;
  mbd_sim *s = mbd_sim_alloc(m, &o, &err);
  int ok = d && s && mbd_initial_state(m, d, &err) == MBD_OK &&
           mbd_sim_run(s, d, 0, 0.05, &res, &err) == MBD_OK;
  long nf = ok ? mbd_sim_nfev(s) : -1;
  tap_ok(ok && res.outcome == MBD_OUT_COMPLETED && nf == 201,
         "rk4: 50 steps without an event count 1 + 4 x 50 = 201 evaluations (got %ld)", nf);
  mbd_sim_free(s);
  mbd_data_free(d);
}

/* ---- 9. a NaN fail condition is an error, not "true" ------------------- */

static void nan_fail_run(const char *set, const char *what, double t_lo, double t_hi)
{
  const char *sets[] = {set};
  mbd_model *m = load("tests/models/th-nanfail.xml", set ? 1 : 0, sets);
  mbd_err err;
  mbd_sim_opts o;
  mbd_sim_result res;
  mbd_data *d = m ? mbd_data_alloc(m, &err) : NULL;
  mbd_sim *s;
  mbd_sim_opts_default(&o);
  s = m ? mbd_sim_alloc(m, &o, &err) : NULL;
  int ok = m && d && s && mbd_initial_state(m, d, &err) == MBD_OK;
  int rc = ok ? mbd_sim_run(s, d, 3, INFINITY, &res, &err) : MBD_OK;
  tap_ok(ok && rc == MBD_ENONFINITE && res.outcome == MBD_OUT_ERROR && res.t >= t_lo && res.t <= t_hi &&
             strstr(err.msg, "fail condition 'nan-above-h0'") && strstr(err.msg, "NaN"),
         "NaN fail condition %s: an error naming the fail and the time (%s, t %.4f: %s)", what,
         ok ? mbd_outcome_name(res.outcome) : "-", ok ? res.t : NAN, ok && rc ? err.msg : "-");
  mbd_sim_free(s);
  mbd_data_free(d);
  mbd_model_free(m);
}

static void test_nan_fail(void)
{
  nan_fail_run("h0=0", "at t = 0", 0.0, 0.0);
  nan_fail_run(NULL, "during the first step", 0.01, 0.2);
  /* the same condition where it is defined: the walker walks */
  {
    const char *set[] = {"h0=1"};
    mbd_model *m = load("tests/models/th-nanfail.xml", 1, set);
    mbd_err err;
    mbd_sim_result res;
    mbd_data *d = m ? mbd_data_alloc(m, &err) : NULL;
    mbd_sim *s = m ? mbd_sim_alloc(m, NULL, &err) : NULL;
    int ok = m && d && s && mbd_initial_state(m, d, &err) == MBD_OK;
    int rc = ok ? mbd_sim_run(s, d, 3, INFINITY, &res, &err) : -1;
    tap_ok(rc == MBD_OK && res.outcome == MBD_OUT_COMPLETED && res.steps == 3,
           "the condition where it is 0 throughout: 3 steps completed");
    mbd_sim_free(s);
    mbd_data_free(d);
    mbd_model_free(m);
  }
}

/* NaN inside and/or/not and comparisons (tests/models/th-nanlogic.xml): the
 * whole condition is NaN, so a fail and a guard are errors naming the
 * condition and the time, never silently true or false. */
static void nan_logic_run(const char *set, const char *what, const char *want, double t_lo,
                          double t_hi)
{
  const char *sets[] = {set};
  mbd_model *m = load("tests/models/th-nanlogic.xml", set ? 1 : 0, sets);
  mbd_err err;
  mbd_sim_result res;
  mbd_data *d = m ? mbd_data_alloc(m, &err) : NULL;
  mbd_sim *s = m ? mbd_sim_alloc(m, NULL, &err) : NULL;
  int ok = m && d && s && mbd_initial_state(m, d, &err) == MBD_OK;
  int rc = ok ? mbd_sim_run(s, d, 3, INFINITY, &res, &err) : MBD_OK;
  double tm = NAN;   /* the time in the message */
  if (ok && rc && strstr(err.msg, "t = ")) sscanf(strstr(err.msg, "t = "), "t = %lf", &tm);
  if (!want)
    tap_ok(ok && rc == MBD_OK && res.outcome == MBD_OUT_COMPLETED && res.steps == 3,
           "%s: 3 steps completed (%s)", what, ok ? (rc ? err.msg : mbd_outcome_name(res.outcome)) : "-");
  else
    tap_ok(ok && rc == MBD_ENONFINITE && res.outcome == MBD_OUT_ERROR && tm >= t_lo && tm <= t_hi &&
               strstr(err.msg, want) && strstr(err.msg, "NaN"),
           "%s: an error naming it and the time (%s: %s)", what,
           ok ? mbd_outcome_name(res.outcome) : "-", ok && rc ? err.msg : "no error");
  mbd_sim_free(s);
  mbd_data_free(d);
  mbd_model_free(m);
}

static void test_nan_logic(void)
{
  nan_logic_run(NULL, "NaN terms that stay 0 (the hip below hf and hg)", NULL, 0, 0);
  nan_logic_run("hf=0", "fail (if(hf > yh, 0, 0/0) > 1) or 0.1 > yh, NaN at t = 0",
                "fail condition 'fell-or-nan'", 0.0, 0.0);
  nan_logic_run("hf=0.398", "the same fail, NaN once the hip rises past 0.398 m",
                "fail condition 'fell-or-nan'", 0.01, 0.2);
  /* the first crossing of foot2's gap is the scuff at mid-stance (t about
   * 0.21 s), before the heel strike at 0.45 s: the guard is consulted there */
  nan_logic_run("hg=0", "guard of foot2 ... and not(if(hg > yh, 0, 0/0) > 1), NaN throughout",
                "the guard of contact 'foot2'", 0.1, 0.44);
}

/* ---- 10. a start that breaks a constraint is refused -------------------- */

static int state_refused(const char *rel, const char *set, int nv, const double *v, const char *want1,
                         const char *want2, char *msg, size_t size)
{
  const char *sets[] = {set};
  mbd_model *m = load(rel, set ? 1 : 0, sets);
  mbd_err err;
  mbd_data *d = m ? mbd_data_alloc(m, &err) : NULL;
  int rc = -1000;
  snprintf(msg, size, "-");
  if (d) {
    rc = nv ? mbd_section_state(m, d, nv, m->section.indep, v, &err) : mbd_initial_state(m, d, &err);
    snprintf(msg, size, "%s", rc ? err.msg : "accepted");
  }
  mbd_data_free(d);
  mbd_model_free(m);
  if (!want1) return rc == MBD_OK;
  return rc == MBD_EDOMAIN && strstr(msg, want1) && strstr(msg, want2);
}

static void test_violated_start(void)
{
  char msg[MBD_ERR_MSG_SIZE];
  const double v_in[3] = {0.2015, -1.4052, -1.1205}, v_out[3] = {0.3, -1.4, -1.1};
  tap_ok(state_refused("tests/models/th-stop-violated.xml", NULL, 0, NULL, "stop 'stop2' is violated",
                       "gap is -0.2015", msg, sizeof msg),
         "a stop phi2 >= 0 with phi2 = -0.2015 at the start is refused with the stop and the amount (%s)", msg);
  tap_ok(state_refused("tests/models/th-stop-violated.xml", "smin=-0.25", 0, NULL, NULL, NULL, msg, sizeof msg),
         "with the stop at -0.25 the same start is accepted (%s)", msg);
  tap_ok(state_refused("tests/models/th-stop-violated.xml", "smin=-0.25", 3, v_in, NULL, NULL, msg, sizeof msg),
         "and the section point of Table 2 (%s)", msg);
  tap_ok(state_refused("tests/models/th-stop-violated.xml", "smin=-0.25", 3, v_out, "stop 'stop2' is violated",
                       "gap is -0.05", msg, sizeof msg),
         "a section point with phi1 = 0.3 (phi2 = -0.3, past the stop at -0.25) is refused (%s)", msg);
  tap_ok(state_refused("tests/models/th-foot-below.xml", NULL, 0, NULL, "contact 'foot2' is violated",
                       "inside the floor by 0.00167", msg, sizeof msg),
         "a foot 1.67 mm inside the floor at the start is refused, guard or not (%s)", msg);
  tap_ok(state_refused("tests/models/th-foot-below.xml", "dphi=-0.03", 0, NULL, NULL, NULL, msg, sizeof msg),
         "the foot above the floor is accepted (%s)", msg);

  /* the fixed point from a guess past the stop, and a basin cell there */
  const char *set[] = {"smin=-0.25"};
  mbd_model *m = load("tests/models/th-stop-violated.xml", 1, set);
  mbd_err err;
  mbd_gait *g = m ? mbd_gait_alloc(m, NULL, &err) : NULL;
  if (g) {
    double v[3] = {0.3, -1.4, -1.1};
    mbd_fp_result r;
    int rc = mbd_gait_fixedpoint(g, v, &r, NULL, NULL, &err);
    tap_ok(rc == MBD_EDOMAIN && strstr(err.msg, "stop 'stop2'"),
           "fixed point from that guess: refused, naming the stop (%s)", rc ? err.msg : "converged");
    mbd_basin_spec bs;
    mbd_basin_cell cell;
    mbd_basin_spec_default(&bs);
    mbd_basin_cell_run(g, v_out, v_in, &bs, &cell);
    char lab[64];
    tap_ok(cell.cls == MBD_BASIN_ERROR && cell.fail == MBD_EDOMAIN,
           "a basin cell there is an error cell labelled %s", mbd_basin_fail_label(m, &cell, lab, sizeof lab));
  } else {
    tap_ok(0, "th-stop-violated with smin=-0.25: %s", err.msg);
  }
  mbd_gait_free(g);
  mbd_model_free(m);
}

int main(void)
{
  mbd_model *m = load("models/compass.xml", 0, NULL);
  tap_ok(m != NULL, "load models/compass.xml");
  if (!m) return tap_done();
  test_walk50(m);
  test_rk4_order(m);
  test_energy(m);
  test_fall(m);
  test_hind_foot(m);
  test_liftoff(m);
  test_observer_stop(m);
  test_nfev(m);
  mbd_model_free(m);
  test_timeout();
  test_dip();
  test_simultaneous();
  test_nan_fail();
  test_nan_logic();
  test_violated_start();
  return tap_done();
}
