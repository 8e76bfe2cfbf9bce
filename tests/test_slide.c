/* tests/test_slide.c — Coulomb sliding (slide="coulomb", libmbd/hybrid and
 * mbd_forward's sliding rows), against closed forms and conservation laws:
 *   - a block (a point foot) on the slope gamma (tests/models/sl-block.xml):
 *     with mu < tan gamma it slides from rest at a = g (sin gamma − mu cos
 *     gamma), so x(t) = a t²/2 (RK4 and DOPRI5 integrate a quadratic
 *     exactly), F_n = m g cos gamma, F_t = −mu F_n; with mu > tan gamma it
 *     sticks (no slide, x stays 0);
 *   - the block on a level floor held by a spring k, started k x0 > mu m g
 *     past the spring's rest: a half-period of the shifted oscillator,
 *     u(t) = u_f + (x0 − u_f) cos(w t), u_f = mu m g/k, w = sqrt(k/m); at
 *     t = pi/w its slip stops at 2 u_f − x0, where it sticks if
 *     |2 u_f − x0| <= u_f, else slides back for another half-period (the
 *     times, the positions, the foothold re-set where it sticks);
 *   - energy: over the sliding intervals E(0) − E(t) equals the friction's
 *     dissipation, the integral of |F_t| |v_t| (trapezoid on fine samples);
 *   - mu = 0 (tests/models/sl-cart.xml, a cart with a pendulum on a level
 *     floor): no tangential force, the horizontal momentum conserved;
 *   - mu very large on the compass walker (tests/models/sl-compass.xml): no
 *     slide starts, the five steps bit for bit those of the sticking walker
 *     (tests/models/fr-compass.xml, the same mu);
 *   - the compass walker with mu = 0.14 just under its stance need 0.14513:
 *     the stance foot slides from the start and sticks again, slides again
 *     before heel strike, sticks at the impact, whose need 0.166 > mu makes
 *     the struck foot slide through it (the step completes); the same event
 *     times on a second run (bit for bit) and with RK4 and DOPRI5 to their
 *     accuracy;
 *   - the sliding impact (tests/models/sl-drop.xml, a block dropped with a
 *     speed along a level floor): over mu it leaves the impact at
 *     vx0 − mu |vy| and slides on until (vx0 − mu |vy|)/(mu g) later (the
 *     energy lost at the impact, the stick time and place in closed form);
 *     under mu the sticking impact stops it;
 *   - the tangents (the exact Jacobian) refuse sliding with a clear error;
 *   - bad input: slide without mu, on a stop, in a spatial model, a bad
 *     value — load errors naming the file, the line and the element. */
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

/* ---- an observer: slide/stick events, samples of the motion ------------ */

#define MAX_EV 64
typedef struct obs {
  int n_ev;
  int kind[MAX_EV], dir[MAX_EV], contact[MAX_EV];
  double t[MAX_EV];
  double gt_stick;           /* |g_t| of the contact just after its last stick */
  double anchor_stick;       /* its anchor there */
  /* samples (accepted steps and events after): t, energy, dissipation rate,
   * horizontal momentum (the cart), |F_t| */
  int n, cap;
  double *st, *se, *sp, *smom, *sft;
  int sliding_seen;
  int n_imp;                 /* impacts (phase 1) and the energy lost at the first */
  double e_loss;
} obs;

static int observe(void *ctx, const mbd_model *m, const mbd_data *d, const mbd_event *ev)
{
  obs *o = ctx;
  mbd_data *dd = (mbd_data *)d;   /* the energy and positions evaluate into it */
  if (ev && (ev->kind == MBD_EV_SLIDE || ev->kind == MBD_EV_STICK) && ev->phase == 1 &&
      o->n_ev < MAX_EV) {
    o->kind[o->n_ev] = ev->kind;
    o->dir[o->n_ev] = ev->dir;
    o->contact[o->n_ev] = ev->contact;
    o->t[o->n_ev++] = ev->t;
    if (ev->kind == MBD_EV_STICK && ev->dir == 0) {
      mbd_positions(m, dd);
      o->gt_stick = fabs(dd->pos[m->contacts[ev->contact].comp0 + 1]);
      o->anchor_stick = d->anchor[m->contacts[ev->contact].anchor0];
    }
  }
  if (ev && ev->kind == MBD_EV_IMPACT && ev->phase == 1 && o->n_imp++ == 0) o->e_loss = ev->energy_loss;
  if (ev && ev->phase == 0) return 0;
  if (o->n == o->cap) {
    int cap = o->cap ? 2 * o->cap : 1024;
    double **a[] = {&o->st, &o->se, &o->sp, &o->smom, &o->sft};
    for (int i = 0; i < 5; i++) {
      double *n = realloc(*a[i], (size_t)cap * sizeof(double));
      if (!n) return 1;
      *a[i] = n;
    }
    o->cap = cap;
  }
  int c = 0, k = m->contacts[c].comp0;
  double ft = d->active[c] ? d->lambda[k + 1] : 0.0;
  /* the slip velocity of the point foot at the body origin: x' */
  o->st[o->n] = d->t;
  o->se[o->n] = mbd_energy(m, dd);
  o->sp[o->n] = d->active[c] && d->slide[c] ? fabs(ft * d->qd[0]) : 0.0;
  o->sft[o->n] = fabs(ft);
  o->smom[o->n] = 0.0;
  if (m->nq == 3)   /* the cart: (M + m) x' + m L cos(phi) phi' */
    o->smom[o->n] = 1.5 * d->qd[0] + 0.5 * 0.3 * cos(d->q[2]) * d->qd[2];
  o->sliding_seen |= d->slide[c] != 0;
  o->n++;
  return 0;
}

static void obs_free(obs *o)
{
  free(o->st);
  free(o->se);
  free(o->sp);
  free(o->smom);
  free(o->sft);
  memset(o, 0, sizeof *o);
}

/* Simulate m from its initial state to t_end (steps: 0 none) with the
 * friction tracked; the final state in qend (2 nq), the forces in lam. */
static int run(const mbd_model *m, mbd_integ_kind method, double dt, int steps, double t_end, obs *ob,
               mbd_sim_result *res, double *qend, double *lam, mbd_err *err)
{
  mbd_sim_opts so;
  mbd_data *d = mbd_data_alloc(m, err);
  mbd_sim *s = NULL;
  int rc = d ? MBD_OK : MBD_ENOMEM;
  mbd_sim_opts_default(&so);
  so.method = method;
  so.dt = dt;
  so.rtol = so.atol = 1e-12;
  so.friction = 1;
  if (rc == MBD_OK && !(s = mbd_sim_alloc(m, &so, err))) rc = MBD_ENOMEM;
  if (rc == MBD_OK) rc = mbd_initial_state(m, d, err);
  if (rc == MBD_OK) {
    if (ob) mbd_sim_set_observer(s, observe, ob);
    rc = mbd_sim_run(s, d, steps, t_end, res, err);
  }
  if (qend && d) memcpy(qend, d->q, 2 * (size_t)m->nq * sizeof(double));
  if (lam && d) memcpy(lam, d->lambda, (size_t)m->ncomp * sizeof(double));
  mbd_sim_free(s);
  mbd_data_free(d);
  return rc;
}

/* ---- 1. the block on the incline ---------------------------------------- */

static void test_incline(void)
{
  const double g = 9.81, ga = 0.3, mass = 2.0;
  const char *lo[] = {"mu_f=0.2"}, *hi[] = {"mu_f=0.35"};
  mbd_model *ml = load("tests/models/sl-block.xml", 1, lo), *mh = load("tests/models/sl-block.xml", 1, hi);
  mbd_sim_result r;
  mbd_err err;
  double q[4], lam[2];
  obs o = {0};
  if (!ml || !mh) {
    tap_ok(0, "incline: load");
    goto out;
  }
  double a = g * (sin(ga) - 0.2 * cos(ga)), fn = mass * g * cos(ga);
  static const mbd_integ_kind methods[] = {MBD_INTEG_RK4, MBD_INTEG_DOPRI5};
  for (int i = 0; i < 2; i++) {
    obs_free(&o);
    int rc = run(ml, methods[i], 1e-3, 0, 1.0, &o, &r, q, lam, &err);
    if (rc != MBD_OK) tap_diag("%s", err.msg);
    tap_ok(rc == MBD_OK && r.outcome == MBD_OUT_COMPLETED && o.n_ev == 1 && o.kind[0] == MBD_EV_SLIDE &&
               o.t[0] == 0.0 && o.dir[0] == 1,
           "%s, mu = 0.2 < tan(gamma) = %.4f: it slides downhill from the start (%d events)",
           mbd_integ_name(methods[i]), tan(ga), o.n_ev);
    tap_ok(fabs(q[0] - 0.5 * a) <= 1e-12 && fabs(q[2] - a) <= 1e-12,
           "... x(1) = %.15g, x'(1) = %.15g: g (sin gamma - mu cos gamma) t^2/2 = %.15g exactly", q[0],
           q[2], 0.5 * a);
    tap_ok(fabs(lam[0] - fn) <= 1e-12 * fn && fabs(lam[1] + 0.2 * fn) <= 1e-12 * fn,
           "... F_n = %.12g = m g cos gamma, F_t = %.12g = -mu F_n", lam[0], lam[1]);
  }
  /* energy: the loss is mu F_n x(t) (closed form) */
  {
    double e0 = o.se[0], e1 = o.se[o.n - 1];
    tap_near(e0 - e1, 0.2 * fn * 0.5 * a, 1e-11, "incline: the energy lost is mu F_n x(1)");
  }
  obs_free(&o);
  int rc = run(mh, MBD_INTEG_RK4, 1e-3, 0, 1.0, &o, &r, q, NULL, &err);
  tap_ok(rc == MBD_OK && r.outcome == MBD_OUT_COMPLETED && o.n_ev == 0 && !o.sliding_seen &&
             fabs(q[0]) <= 1e-12 && fabs(q[2]) <= 1e-12,
         "mu = 0.35 > tan(gamma): it sticks (%d events, x = %g)", o.n_ev, q[0]);
out:
  obs_free(&o);
  mbd_model_free(ml);
  mbd_model_free(mh);
}

/* ---- 2. the spring: stick and reverse, energy --------------------------- */

static void test_spring(void)
{
  const double g = 9.81, mass = 2.0, k = 50.0, mu = 0.2, w = sqrt(k / mass), uf = mu * mass * g / k;
  for (int reverse = 0; reverse < 2; reverse++) {
    double x0 = reverse ? 4.0 * uf : 2.5 * uf;
    char s1[64];
    snprintf(s1, sizeof s1, "x0=%.17g", x0);
    const char *set[] = {"gamma=0", "k=50", "mu_f=0.2", s1};
    mbd_model *m = load("tests/models/sl-block.xml", 4, set);
    mbd_sim_result r;
    mbd_err err;
    double q[4];
    obs o = {0};
    if (!m) {
      tap_ok(0, "spring: load");
      continue;
    }
    int rc = run(m, MBD_INTEG_RK4, 1e-4, 0, 1.5, &o, &r, q, NULL, &err);
    if (rc != MBD_OK) tap_diag("%s", err.msg);
    double u1 = 2.0 * uf - x0, T = 3.14159265358979323846 / w;
    if (!reverse) {
      tap_ok(rc == MBD_OK && o.n_ev == 2 && o.kind[0] == MBD_EV_SLIDE && o.dir[0] == -1 &&
                 o.kind[1] == MBD_EV_STICK && o.dir[1] == 0,
             "spring, x0 = 2.5 mu m g/k: it slides toward the spring's rest and sticks (%d events)", o.n_ev);
      tap_near(o.t[1], T, 1e-10, "... its slip stops at t = pi sqrt(m/k)");
      tap_near(q[0], u1 - x0, 1e-10, "... 2 (x0 - mu m g/k) back, where it stays");
      tap_ok(o.gt_stick <= 1e-13 && fabs(o.anchor_stick - (u1 - x0)) <= 1e-10,
             "... its foothold re-set where it sticks (anchor %.12g, |g_t| %.2g)", o.anchor_stick, o.gt_stick);
    } else {
      double u2 = -2.0 * uf - u1;
      tap_ok(rc == MBD_OK && o.n_ev == 3 && o.kind[0] == MBD_EV_SLIDE && o.dir[0] == -1 &&
                 o.kind[1] == MBD_EV_STICK && o.dir[1] == 1 && o.kind[2] == MBD_EV_STICK && o.dir[2] == 0,
             "spring, x0 = 4 mu m g/k: it stops, needs more than mu there and slides back, then "
             "sticks (%d events)", o.n_ev);
      tap_near(o.t[1], T, 1e-10, "... the reversal at t = pi sqrt(m/k)");
      tap_near(o.t[2], 2.0 * T, 1e-10, "... it sticks at t = 2 pi sqrt(m/k)");
      tap_near(q[0], u2 - x0, 1e-10, "... at the spring's rest (the closed form)");
    }
    /* energy: E(0) − E(t) = the integral of |F_t v_t|, by Simpson's rule
     * on pairs of equal steps (the samples are the RK4 steps of 1e-4 s,
     * the events cut them: a trapezoid over an unequal one, whose rate is
     * continuous there) */
    double diss = 0.0, worst = 0.0;
    for (int i = 1; i < o.n;) {
      double h1 = o.st[i] - o.st[i - 1], h2 = i + 1 < o.n ? o.st[i + 1] - o.st[i] : -1.0;
      if (h1 > 0.0 && fabs(h2 - h1) <= 1e-9 * h1) {
        diss += h1 / 3.0 * (o.sp[i - 1] + 4.0 * o.sp[i] + o.sp[i + 1]);
        i += 2;
      } else {
        diss += 0.5 * (o.sp[i] + o.sp[i - 1]) * h1;
        i += 1;
      }
      double e = fabs((o.se[0] - o.se[i - 1]) - diss);
      if (e > worst) worst = e;
    }
    tap_ok(o.n > 100 && worst <= 1e-10 * (o.se[0] - o.se[o.n - 1]) && diss > 0.0,
           "... the energy's loss is the friction's work |F_t| |v_t| integrated (lost %.12g J, "
           "worst difference %.2g J over %d samples)", o.se[0] - o.se[o.n - 1], worst, o.n);
    obs_free(&o);
    mbd_model_free(m);
  }
}

/* ---- 3. mu = 0: frictionless ------------------------------------------- */

static void test_frictionless(void)
{
  mbd_model *m = load("tests/models/sl-cart.xml", 0, NULL);
  mbd_sim_result r;
  mbd_err err;
  double q[6];
  obs o = {0};
  if (!m) {
    tap_ok(0, "cart: load");
    return;
  }
  int rc = run(m, MBD_INTEG_RK4, 1e-3, 0, 2.0, &o, &r, q, NULL, &err);
  if (rc != MBD_OK) tap_diag("%s", err.msg);
  double pmax = 0.0, ftmax = 0.0, xmax = 0.0;
  int stuck_after = 0;
  for (int i = 0; i < o.n; i++) {
    pmax = fmax(pmax, fabs(o.smom[i]));
    if (o.st[i] > 0.0) ftmax = fmax(ftmax, o.sft[i]);
  }
  for (int i = 0; i < o.n_ev; i++) stuck_after |= o.kind[i] == MBD_EV_STICK && o.dir[i] == 0;
  xmax = fabs(q[0]);
  tap_ok(rc == MBD_OK && o.n_ev >= 2 && o.kind[0] == MBD_EV_SLIDE && !stuck_after,
         "mu = 0: the cart slides at once and never sticks (%d slide/reverse events)", o.n_ev);
  tap_ok(ftmax == 0.0, "... no tangential force (max |F_t| %g)", ftmax);
  /* p_x is not a linear function of the state (cos phi): RK4 keeps it to
   * its accuracy, not to rounding (5.5e-12 at dt = 1e-3) */
  tap_ok(pmax <= 1e-10, "... the horizontal momentum conserved to the integrator's accuracy (max |p_x| "
         "%.2g, starting at 0)", pmax);
  tap_ok(o.sliding_seen && (xmax > 1e-3 || fabs(q[3]) > 1e-3), "... while the cart moves (x = %g, x' = %g)",
         q[0], q[3]);
  obs_free(&o);
  mbd_model_free(m);
}

/* ---- 4. the compass walker --------------------------------------------- */

static void test_compass(void)
{
  const char *big[] = {"mu_f=1e6"}, *lo[] = {"mu_f=0.14"};
  mbd_model *mb = load("tests/models/sl-compass.xml", 1, big), *mf = load("tests/models/fr-compass.xml", 1, big);
  mbd_model *ml = load("tests/models/sl-compass.xml", 1, lo);
  mbd_sim_result r0, r1;
  mbd_err err;
  double q0[8], q1[8];
  obs o = {0}, o2 = {0}, o3 = {0};
  if (!mb || !mf || !ml) {
    tap_ok(0, "compass: load");
    goto out;
  }
  int rc = run(mb, MBD_INTEG_RK4, 1e-3, 5, INFINITY, &o, &r0, q0, NULL, &err);
  int rc1 = run(mf, MBD_INTEG_RK4, 1e-3, 5, INFINITY, NULL, &r1, q1, NULL, &err);
  int same = rc == MBD_OK && rc1 == MBD_OK && r0.outcome == MBD_OUT_COMPLETED && r0.steps == 5 &&
             r1.steps == 5 && r0.t == r1.t && o.n_ev == 0;
  for (int i = 0; i < 2 * mb->nq; i++) same = same && q0[i] == q1[i];
  tap_ok(same, "mu = 1e6: no slide starts, five steps bit for bit as the sticking walker's");
  obs_free(&o);

  int f1 = mbd_model_find_contact(ml, "foot1"), f2 = mbd_model_find_contact(ml, "foot2");
  rc = run(ml, MBD_INTEG_RK4, 2.5e-4, 1, INFINITY, &o, &r0, NULL, NULL, &err);
  if (rc != MBD_OK) tap_diag("%s", err.msg);
  tap_ok(rc == MBD_OK && o.n_ev == 5 && o.kind[0] == MBD_EV_SLIDE && o.t[0] == 0.0 &&
             o.kind[1] == MBD_EV_STICK && o.dir[1] == 0 && o.t[1] > 0.005 && o.t[1] < 0.02 &&
             o.kind[2] == MBD_EV_SLIDE && o.kind[3] == MBD_EV_STICK && o.dir[3] == 0 &&
             o.contact[0] == f1 && o.contact[3] == f1,
         "mu = 0.14 (just under the stance need 0.14513): foot1 slides at once, sticks at %.6f s, "
         "slides again at %.6f s and sticks at the heel strike (%d events)", o.t[1], o.t[2], o.n_ev);
  tap_ok(r0.outcome == MBD_OUT_COMPLETED && r0.steps == 1 && o.n_ev == 5 && o.kind[4] == MBD_EV_SLIDE &&
             o.contact[4] == f2 && o.t[4] == r0.last.t && o.t[3] == r0.last.t && o.dir[4] != 0,
         "... the heel strike's need 0.166 > mu: foot2 slides through the impact (at %.9g s) and on: "
         "the step completes (%s)", r0.last.t, mbd_outcome_name(r0.outcome));
  tap_ok(o.gt_stick <= 1e-12, "... foot1's rolling function is 0 by its re-set foothold (%.2g)", o.gt_stick);
  rc = run(ml, MBD_INTEG_RK4, 2.5e-4, 1, INFINITY, &o2, &r1, NULL, NULL, &err);
  same = rc == MBD_OK && o2.n_ev == o.n_ev && r1.t == r0.t;
  for (int i = 0; same && i < o.n_ev; i++) same = o2.t[i] == o.t[i] && o2.dir[i] == o.dir[i];
  tap_ok(same, "... deterministic: a second run has the same events bit for bit");
  rc = run(ml, MBD_INTEG_DOPRI5, 1e-3, 1, INFINITY, &o3, &r1, NULL, NULL, &err);
  double dmax = 0.0;
  same = rc == MBD_OK && o3.n_ev == o.n_ev && r1.outcome == MBD_OUT_COMPLETED;
  for (int i = 0; same && i < o.n_ev; i++) {
    same = o3.kind[i] == o.kind[i] && o3.dir[i] == o.dir[i];
    dmax = fmax(dmax, fabs(o3.t[i] - o.t[i]));
  }
  tap_ok(same && dmax <= 1e-9, "... DOPRI5 (tol 1e-12) has the same events, times within %.2g s of RK4's", dmax);
out:
  obs_free(&o);
  obs_free(&o2);
  obs_free(&o3);
  mbd_model_free(mb);
  mbd_model_free(mf);
  mbd_model_free(ml);
}

/* ---- 5. the sliding impact: a block dropped onto the floor -------------- */

static void test_drop(void)
{
  const double g = 9.81, mass = 2.0, y0 = 0.05, mu = 0.3;
  const double vy = sqrt(2.0 * g * y0), tf = sqrt(2.0 * y0 / g);
  for (int fast = 1; fast >= 0; fast--) {
    double vx0 = fast ? 1.0 : 0.2;   /* the sticking impulses need vx0/|vy|: 1.0096, 0.2019 */
    char s1[64];
    snprintf(s1, sizeof s1, "vx0=%.17g", vx0);
    const char *set[] = {s1};
    mbd_model *m = load("tests/models/sl-drop.xml", 1, set);
    mbd_sim_result r;
    mbd_err err;
    double q[4];
    obs o = {0};
    if (!m) {
      tap_ok(0, "drop: load");
      continue;
    }
    int rc = run(m, MBD_INTEG_RK4, 1e-3, 0, 1.0, &o, &r, q, NULL, &err);
    if (rc != MBD_OK) tap_diag("%s", err.msg);
    if (fast) {
      double vp = vx0 - mu * vy, ts = tf + vp / (mu * g), xs = vx0 * tf + vp * vp / (2.0 * mu * g);
      tap_ok(rc == MBD_OK && o.n_imp == 1 && o.n_ev == 2 && o.kind[0] == MBD_EV_SLIDE && o.dir[0] == 1 &&
                 o.kind[1] == MBD_EV_STICK && o.dir[1] == 0,
             "drop, vx0/|vy| = %.4f > mu: it slides through the impact and on, then sticks (%d events)",
             vx0 / vy, o.n_ev);
      tap_near(o.t[0], tf, 1e-12, "... the impact at sqrt(2 y0/g)");
      tap_near(o.e_loss, 0.5 * mass * (vx0 * vx0 + vy * vy - vp * vp), 1e-12,
               "... the impact takes the normal speed and mu |P_n|/m of vx0: its energy loss");
      tap_near(o.t[1], ts, 1e-10, "... it sticks after (vx0 - mu |vy|)/(mu g)");
      tap_near(q[0], xs, 1e-10, "... where the closed form has it");
    } else {
      tap_ok(rc == MBD_OK && o.n_imp == 1 && o.n_ev == 0 && r.outcome == MBD_OUT_STOPPED,
             "drop, vx0/|vy| = %.4f < mu: the sticking impact stops it (%d events, %s)", vx0 / vy,
             o.n_ev, mbd_outcome_name(r.outcome));
      tap_near(q[0], vx0 * tf, 1e-12, "... where it landed");
    }
    obs_free(&o);
    mbd_model_free(m);
  }
}

/* ---- 6. tangents ------------------------------------------------------- */

static void test_tangents(void)
{
  const char *set[] = {"mu_f=0.2"};
  mbd_model *m = load("tests/models/sl-block.xml", 1, set);
  mbd_err err;
  mbd_sim_result r;
  if (!m) {
    tap_ok(0, "tangents: load");
    return;
  }
  mbd_data *d = mbd_data_alloc(m, &err);
  mbd_sim *s = mbd_sim_alloc(m, NULL, &err);
  double *dY = calloc((size_t)m->nin * 2, sizeof(double));
  int rc = d && s && dY ? mbd_initial_state(m, d, &err) : MBD_ENOMEM;
  if (rc == MBD_OK) {
    dY[0] = 1.0;
    dY[m->nin + 2] = 1.0;
    rc = mbd_sim_set_tangents(s, 2, dY, (size_t)m->nin, 0, &err);
  }
  if (rc == MBD_OK) rc = mbd_sim_run(s, d, 0, 0.1, &r, &err);
  tap_ok(rc == MBD_EINVAL && strstr(err.msg, "'foot' slides") && strstr(err.msg, "Coulomb sliding"),
         "tangents through sliding: a clear error (%s)", rc ? err.msg : "none");
  free(dY);
  mbd_sim_free(s);
  mbd_data_free(d);
  mbd_model_free(m);
}

/* ---- 7. bad input ------------------------------------------------------ */

static void test_bad(void)
{
  static const struct {
    const char *file, *set, *what, *line, *says;
  } bad[] = {
      {"tests/models/bad-slide-nomu.xml", NULL, "without mu", "bad-slide-nomu.xml:9: element contact",
       "slide needs mu"},
      {"tests/models/bad-slide-stop.xml", NULL, "on a stop", "bad-slide-stop.xml:8: element stop",
       "slide"},
      {"tests/models/bad-slide-spatial.xml", NULL, "spatial", "bad-slide-spatial.xml:9: element contact",
       "planar model only"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    mbd_err err;
    mbd_model *m = mbd_model_load(src_path(bad[i].file), 0, NULL, &err);
    tap_ok(!m && strstr(err.msg, bad[i].line) && strstr(err.msg, bad[i].says),
           "bad slide (%s): a load error naming file, line and element (%s)", bad[i].what,
           m ? "loaded" : err.msg);
    mbd_model_free(m);
  }
}

int main(void)
{
  test_incline();
  test_spring();
  test_frictionless();
  test_compass();
  test_drop();
  test_tangents();
  test_bad();
  return tap_done();
}
