/* tests/test_contact3d.c — the spatial feet on the slope plane (issue 14
 * item 4): a sphere and a disc/torus rolling without slip on the
 * velocities.  Closed forms from the simulation (the ball's (5/7) g sin
 * gamma, the wheel's g sin gamma / (1 + C/(m (R+rho)^2))), energy conserved
 * while rolling (nonholonomic rolling does no work), the no-slip rows held
 * along the trajectory, a leaning coin that rolls and wobbles, the wheel's
 * spin cyclic, a disc whose axis is along the floor normal refused with
 * file:line. */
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

static double param(const mbd_model *m, const char *name) { return m->p_default[mbd_model_find_p(m, name)]; }

/* ------------------------------------------------------ integration */

typedef struct {
  const mbd_model *m;
  mbd_data *d;
  double e0, scale, drift;   /* energy: start, |T| + |V| scale, max drift */
  double slip;               /* max |v_p . x|, |v_p . z| over the rolling rows */
  double vscale;             /* max |qd| seen */
  int ix;                    /* coordinate watched: its min and max */
  double lo, hi;
} run_obs;

static int ode_rhs(void *ctx, double t, const double *y, double *dydt, mbd_err *err)
{
  run_obs *o = ctx;
  int nq = o->m->nq;
  o->d->t = t;
  memcpy(o->d->q, y, (size_t)nq * sizeof *y);
  memcpy(o->d->qd, y + nq, (size_t)nq * sizeof *y);
  o->d->dyn_valid = 0;
  int rc = mbd_forward(o->m, o->d, err);
  if (rc) return rc;
  memcpy(dydt, y + nq, (size_t)nq * sizeof *dydt);
  memcpy(dydt + nq, o->d->qdd, (size_t)nq * sizeof *dydt);
  return MBD_OK;
}

/* energy, slip residual (D qd on the velocity-level rows) at y */
static void observe(run_obs *o, const double *y)
{
  const mbd_model *m = o->m;
  mbd_data *d = o->d;
  int nq = m->nq;
  memcpy(d->q, y, (size_t)nq * sizeof *y);
  memcpy(d->qd, y + nq, (size_t)nq * sizeof *y);
  d->dyn_valid = 0;
  mbd_aux(m, d);
  o->drift = fmax(o->drift, fabs(mbd_energy(m, d) - o->e0));
  mbd_positions(m, d);
  for (int i = 0; i < m->ncomp; i++) {
    if (!m->comp_velocity[i]) continue;
    double v = 0.0;
    for (int k = 0; k < nq; k++) v += d->pos[m->ncomp + (size_t)i * nq + k] * y[nq + k];
    o->slip = fmax(o->slip, fabs(v));
  }
  for (int k = 0; k < nq; k++) o->vscale = fmax(o->vscale, fabs(y[nq + k]));
  if (o->ix >= 0) {
    o->lo = fmin(o->lo, y[o->ix]);
    o->hi = fmax(o->hi, y[o->ix]);
  }
}

/* Integrate with dopri5 at rtol = atol = tol for tmax seconds from the
 * model's initial state (y out: the final state). */
static int run(const mbd_model *m, mbd_data *d, double tmax, double tol, run_obs *o, double *y)
{
  mbd_err err;
  int nq = m->nq;
  mbd_integ *s = mbd_integ_alloc(MBD_INTEG_DOPRI5, 2 * (size_t)nq, &err);
  if (!s) return err.code;
  mbd_integ_set_tol(s, tol, tol);
  memcpy(y, d->q, (size_t)nq * sizeof *y);
  memcpy(y + nq, d->qd, (size_t)nq * sizeof *y);
  o->m = m;
  o->d = d;
  mbd_aux(m, d);
  o->e0 = mbd_energy(m, d);
  o->scale = fabs(d->aux[m->aux.kinetic]) + fabs(d->aux[m->aux.potential]);
  o->drift = o->slip = o->vscale = 0.0;
  o->lo = INFINITY;
  o->hi = -INFINITY;
  observe(o, y);
  double t = 0.0, h = 1e-3;
  int rc = MBD_OK;
  while (t < tmax && rc == MBD_OK) {
    rc = mbd_integ_step(s, ode_rhs, o, &t, y, &h, tmax, &err);
    if (rc == MBD_OK) observe(o, y);
  }
  if (rc) tap_diag("integration: %s", err.msg);
  mbd_integ_free(s);
  return rc;
}

/* A model at its initial state (active contacts from <initial>). */
static mbd_data *start(const mbd_model *m)
{
  mbd_err err;
  mbd_data *d = mbd_data_alloc(m, &err);
  if (!d) return NULL;
  if (mbd_initial_state(m, d, &err) != MBD_OK) {
    tap_diag("initial state: %s", err.msg);
    mbd_data_free(d);
    return NULL;
  }
  return d;
}

/* ---------------------------------------- straight down the slope */

/* The centre's acceleration along x from the simulation (at t = 0 and the
 * distance after 1 s, x = a t^2 / 2) against the closed form a. */
static void straight(const char *rel, size_t nset, const char *const *set, const char *what,
                     double (*closed)(const mbd_model *m), const char *spin, double (*rroll)(const mbd_model *m))
{
  mbd_err err;
  mbd_model *m = load(rel, nset, set, &err);
  if (!tap_ok(m != NULL, "%s (%s) loads%s%s", rel, what, m ? "" : ": ", m ? "" : err.msg)) return;
  mbd_data *d = start(m);
  int ix = mbd_model_find_q(m, "x"), nq = m->nq;
  double a = closed(m), y[2 * NQ_MAX], x0 = d ? d->q[ix] : 0.0;
  int rc = d ? mbd_forward(m, d, &err) : MBD_EINVAL;
  tap_ok(rc == MBD_OK && fabs(d->qdd[ix] - a) <= 1e-9 * a, "%s: x'' = %.15g at t = 0, closed form %.15g",
         what, rc ? NAN : d->qdd[ix], a);
  run_obs o = {.ix = -1};
  rc = d ? run(m, d, 1.0, 1e-12, &o, y) : MBD_EINVAL;
  tap_ok(rc == MBD_OK && fabs((y[ix] - x0) - 0.5 * a) <= 1e-9 * 0.5 * a,
         "%s: x(1 s) - x(0) = %.15g from the simulation, a/2 = %.15g", what, y[ix] - x0, 0.5 * a);
  tap_ok(rc == MBD_OK && o.drift <= 1e-9 * o.scale, "%s: energy conserved while rolling: drift %.2e of %.4g J",
         what, o.drift, o.scale);
  tap_ok(rc == MBD_OK && o.slip <= 1e-12 * fmax(1.0, o.vscale),
         "%s: no slip along the trajectory, max |v_p.x|, |v_p.z| = %.2e m/s", what, o.slip);
  /* rolling, not sliding: the body turns about -z at x'/r (r the
   * rolling radius), which the rows' sign decides */
  int is = mbd_model_find_q(m, spin);
  double r = rroll(m);
  tap_ok(rc == MBD_OK && fabs(y[nq + is] + y[nq + ix] / r) <= 1e-12 * fabs(y[nq + ix] / r),
         "%s: %s' = %.15g = -x'/r = %.15g (rolling about -z)", what, spin, y[nq + is], -y[nq + ix] / r);
  mbd_data_free(d);
  mbd_model_free(m);
}

static double ball_a(const mbd_model *m) { return 5.0 / 7.0 * param(m, "g") * sin(param(m, "gamma")); }

static double ball_r(const mbd_model *m) { return param(m, "R"); }
static double wheel_r(const mbd_model *m) { return param(m, "R") + param(m, "rho"); }

static double wheel_a(const mbd_model *m)
{
  /* C = m R^2 / 2 (the fixture's derived parameter) */
  double R = param(m, "R"), Rr = R + param(m, "rho"), C = 0.5 * param(m, "m") * R * R;
  return param(m, "g") * sin(param(m, "gamma")) / (1.0 + C / (param(m, "m") * Rr * Rr));
}

/* ---------------------------------------------------------- the coin */

static void coin(void)
{
  static const char *const set[] = {"phi0=0.137", "psid0=0.61", "v0=2.3", "rho=0.021"};
  mbd_err err;
  mbd_model *m = load("tests/models/c3d-disc.xml", 4, set, &err);
  if (!tap_ok(m != NULL, "leaning coin loads%s%s", m ? "" : ": ", m ? "" : err.msg)) return;
  mbd_data *d = start(m);
  int iphi = mbd_model_find_q(m, "phi"), ipsi = mbd_model_find_q(m, "psi"), ix = mbd_model_find_q(m, "x");
  int iz = mbd_model_find_q(m, "z");
  double y[2 * NQ_MAX], p0[3] = {0};
  if (d) {
    p0[0] = d->q[ix];
    p0[1] = d->q[iz];
  }
  run_obs o = {.ix = iphi};
  int rc = d ? run(m, d, 2.0, 1e-12, &o, y) : MBD_EINVAL;
  double dist = hypot(y[ix] - p0[0], y[iz] - p0[1]);
  /* it turns (the heading by about 0.73 rad: the gyroscopic coupling of
   * its spin into lean and heading, which tests/test_bicycle checks against
   * the benchmark's published eigenvalues) */
  tap_ok(rc == MBD_OK && dist > 0.5 && fabs(y[ipsi]) > 0.5,
         "coin: rolls %.3f m and turns %.3f rad in 2 s", dist, y[ipsi]);
  tap_ok(rc == MBD_OK && o.hi - o.lo > 1e-3 && o.hi < 1.5, "coin: the lean wobbles within [%.4f, %.4f] rad",
         o.lo, o.hi);
  tap_ok(rc == MBD_OK && o.drift <= 1e-9 * o.scale, "coin: energy conserved: drift %.2e of %.4g J (%.2e)",
         o.drift, o.scale, o.drift / o.scale);
  tap_ok(rc == MBD_OK && o.slip <= 1e-12 * fmax(1.0, o.vscale), "coin: no slip, max residual %.2e m/s",
         o.slip);
  mbd_data_free(d);
  mbd_model_free(m);
}

/* --------------------------------------------------- cyclic, refused */

static void cyclic_spin(void)
{
  mbd_err err;
  mbd_model *m = load("tests/models/c3d-disc.xml", 0, NULL, &err);
  if (!tap_ok(m != NULL, "disc loads")) return;
  tap_ok(m->q_cyclic[mbd_model_find_q(m, "th")] && m->q_cyclic[mbd_model_find_q(m, "x")] &&
             !m->q_cyclic[mbd_model_find_q(m, "phi")] && !m->q_cyclic[mbd_model_find_q(m, "psi")],
         "disc: the wheel's spin th (and x, z) cyclic, the lean and heading not");
  mbd_model_free(m);
  m = load("tests/models/c3d-sphere.xml", 0, NULL, &err);
  if (!tap_ok(m != NULL, "sphere loads")) return;
  tap_ok(m->q_cyclic[mbd_model_find_q(m, "c")] && !m->q_cyclic[mbd_model_find_q(m, "y")],
         "sphere: the last hinge c cyclic, the height y not");
  mbd_model_free(m);
}

static void flat_disc(void)
{
  mbd_err err;
  mbd_model *m = load("tests/models/c3d-disc-flat.xml", 0, NULL, &err);
  if (!tap_ok(m != NULL, "flat disc compiles (refused at its state)")) return;
  mbd_data *d = mbd_data_alloc(m, &err);
  int rc = mbd_initial_state(m, d, &err);
  tap_ok(rc != MBD_OK && strstr(err.msg, "c3d-disc-flat.xml:26:") && strstr(err.msg, "contact 'rim'") &&
             strstr(err.msg, "floor normal"),
         "a disc whose axis is along the floor normal is refused with file:line and the contact (%s)",
         rc ? err.msg : "accepted");
  mbd_data_free(d);
  mbd_model_free(m);
  /* during a run: the rolling disc brought to lie flat (lean pi/2) */
  m = load("tests/models/c3d-disc.xml", 0, NULL, &err);
  d = m ? start(m) : NULL;
  if (!tap_ok(d != NULL, "disc starts")) {
    mbd_model_free(m);
    return;
  }
  d->t = 1.25;
  d->q[mbd_model_find_q(m, "phi")] = acos(0.0);   /* pi/2: sin = 1 exactly */
  d->dyn_valid = 0;
  rc = mbd_forward(m, d, &err);
  tap_ok(rc == MBD_ENONFINITE && strstr(err.msg, "t = 1.25: contact 'rim': its contact point is undefined"),
         "a disc lying flat during a run: an error naming the contact and the time, not a NaN (%s)",
         rc ? err.msg : "accepted");
  mbd_data_free(d);
  mbd_model_free(m);
}

/* The drawing's contact entry of a spatial foot: the contact point's
 * sagittal projection (p_x, p_y, 0), at the touching ball and the leaning
 * disc (p = c - R u/|u| - rho n, by hand). */
static void drawing(void)
{
  static const char *const set[] = {"phi0=0.31", "rho=0.021"};
  const char *rel[2] = {"tests/models/c3d-sphere.xml", "tests/models/c3d-disc.xml"};
  for (int k = 0; k < 2; k++) {
    mbd_err err;
    mbd_model *m = load(rel[k], k ? 2 : 0, set, &err);
    mbd_data *d = m ? start(m) : NULL;
    if (!tap_ok(d != NULL, "%s starts", rel[k])) {
      mbd_model_free(m);
      continue;
    }
    double *out = calloc(mbd_tape_n_out(m->tape_draw) + 1, sizeof *out);
    double *work = calloc(mbd_tape_work_size(m->tape_draw) + 1, sizeof *work);
    mbd_tape_eval(m->tape_draw, d->in, out, work);
    const double *e = out + m->draw_contacts;
    double px = d->q[mbd_model_find_q(m, "x")];
    if (k) {   /* lean phi about x: a = (0, -sin phi, cos phi), p_x = c_x */
      double phi = d->q[mbd_model_find_q(m, "phi")];
      tap_ok(fabs(phi - 0.31) < 1e-15, "disc: the initial lean is phi0");
    }
    tap_ok(fabs(e[0] - px) <= 1e-14 && fabs(e[1]) <= 1e-14 && e[2] == 0.0,
           "%s: the drawing's contact entry is the contact point's projection (%.3g, %.3g, %g), c_x = %.3g",
           rel[k], e[0], e[1], e[2], px);
    free(out);
    free(work);
    mbd_data_free(d);
    mbd_model_free(m);
  }
}

/* ------------------------------------------- strike, roll, lift off */

/* The ball's world angular velocity for the hinges a (z), b (x), c (y) in
 * series, R = Rz(a) Rx(b) Ry(c), written out by hand:
 * omega = a' e_z + b' Rz(a) e_x + c' Rz(a) Rx(b) e_y. */
static void ball_omega(const mbd_model *m, const double *q, const double *qd, double *w)
{
  int ia = mbd_model_find_q(m, "a"), ib = mbd_model_find_q(m, "b"), ic = mbd_model_find_q(m, "c");
  double a = q[ia], b = q[ib];
  double ex[3] = {cos(a), sin(a), 0.0};
  double ey[3] = {-sin(a) * cos(b), cos(a) * cos(b), sin(b)};
  for (int i = 0; i < 3; i++) w[i] = qd[ib] * ex[i] + qd[ic] * ey[i];
  w[2] += qd[ia];
}

/* H_P = I omega + m (c - p) x v_c of the uniform ball (I isotropic) about
 * the point p. */
static void ball_momentum(const mbd_model *m, const double *q, const double *qd, const double *p, double *H)
{
  double w[3], c[3], v[3], mass = param(m, "m"), R = param(m, "R"), I = 0.4 * mass * R * R;
  const char *xyz[3] = {"x", "y", "z"};
  ball_omega(m, q, qd, w);
  for (int i = 0; i < 3; i++) {
    int k = mbd_model_find_q(m, xyz[i]);
    c[i] = q[k] - p[i];
    v[i] = qd[k];
  }
  H[0] = I * w[0] + mass * (c[1] * v[2] - c[2] * v[1]);
  H[1] = I * w[1] + mass * (c[2] * v[0] - c[0] * v[2]);
  H[2] = I * w[2] + mass * (c[0] * v[1] - c[1] * v[0]);
}

typedef struct {
  int impacts, liftoffs, active_steps;
  double q0[NQ_MAX], qd0[NQ_MAX], q1[NQ_MAX], qd1[NQ_MAX];   /* at the first impact */
  double slip, vscale, t_impact, t_liftoff;
} drop_obs;

static int drop_watch(void *ctx, const mbd_model *m, const mbd_data *d, const mbd_event *ev)
{
  drop_obs *o = ctx;
  int nq = m->nq;
  if (ev && ev->kind == MBD_EV_IMPACT && o->impacts == 0) {
    memcpy(ev->phase ? o->q1 : o->q0, d->q, (size_t)nq * sizeof(double));
    memcpy(ev->phase ? o->qd1 : o->qd0, d->qd, (size_t)nq * sizeof(double));
    if (ev->phase) {
      o->impacts++;
      o->t_impact = ev->t;
    }
  } else if (ev && ev->kind == MBD_EV_IMPACT && ev->phase) {
    o->impacts++;
  } else if (ev && ev->kind == MBD_EV_LIFTOFF && ev->phase) {
    if (!o->liftoffs) o->t_liftoff = ev->t;
    o->liftoffs++;
  } else if (!ev && d->active[0] && !o->liftoffs) {
    /* rolling: the slip of the contact point from the velocity rows */
    mbd_data *dd = (mbd_data *)d;
    mbd_positions(m, dd);
    for (int i = 1; i < 3; i++) {
      double v = 0.0;
      for (int k = 0; k < nq; k++) v += dd->pos[m->ncomp + (size_t)i * nq + k] * d->qd[k];
      o->slip = fmax(o->slip, fabs(v));
    }
    for (int k = 0; k < nq; k++) o->vscale = fmax(o->vscale, fabs(d->qd[k]));
    o->active_steps++;
  }
  return 0;
}

static int drop(size_t nset, const char *const *set, double tmax, drop_obs *o, mbd_model **mout)
{
  mbd_err err;
  mbd_model *m = load("tests/models/c3d-drop.xml", nset, set, &err);
  *mout = m;
  if (!m) {
    tap_diag("load: %s", err.msg);
    return MBD_EINVAL;
  }
  mbd_data *d = start(m);
  mbd_sim_opts opts;
  mbd_sim_opts_default(&opts);
  opts.method = MBD_INTEG_DOPRI5;
  opts.rtol = opts.atol = 1e-12;
  mbd_sim *s = d ? mbd_sim_alloc(m, &opts, &err) : NULL;
  mbd_sim_result res;
  memset(o, 0, sizeof *o);
  int rc = s ? MBD_OK : MBD_EINVAL;
  if (s) {
    mbd_sim_set_observer(s, drop_watch, o);
    rc = mbd_sim_run(s, d, 0, tmax, &res, &err);
    if (rc) tap_diag("run: %s", err.msg);
  }
  mbd_sim_free(s);
  mbd_data_free(d);
  return rc;
}

static void strike(void)
{
  drop_obs o;
  mbd_model *m;
  int rc = drop(0, NULL, 0.6, &o, &m);
  tap_ok(rc == MBD_OK && o.impacts == 1 && o.liftoffs == 0 && o.active_steps > 10,
         "thrown ball: strikes once (t = %.6f s) and rolls (%d steps, %d lift-offs)", o.t_impact, o.active_steps,
         o.liftoffs);
  if (m && o.impacts) {
    /* the struck contact point: below the centre at the impact */
    double p[3] = {o.q0[mbd_model_find_q(m, "x")], 0.0, o.q0[mbd_model_find_q(m, "z")]}, H0[3], H1[3], e = 0, s = 0;
    ball_momentum(m, o.q0, o.qd0, p, H0);
    ball_momentum(m, o.q1, o.qd1, p, H1);
    for (int i = 0; i < 3; i++) {
      e = fmax(e, fabs(H1[i] - H0[i]));
      s = fmax(s, fabs(H0[i]));
    }
    tap_ok(e <= 1e-12 * s, "impact: angular momentum about the struck point conserved, |dH_P| = %.2e of %.4g "
           "(H_P = %.6g %.6g %.6g)", e, s, H0[0], H0[1], H0[2]);
    int iy = mbd_model_find_q(m, "y");
    double wa[3];
    ball_omega(m, o.q1, o.qd1, wa);
    double R = param(m, "R");
    double sx = o.qd1[mbd_model_find_q(m, "x")] + R * wa[2], sz = o.qd1[mbd_model_find_q(m, "z")] - R * wa[0];
    tap_ok(fabs(o.qd1[iy]) <= 1e-12 && fabs(sx) <= 1e-12 && fabs(sz) <= 1e-12,
           "impact: plastic, no bounce and no slip after it (y' = %.1e, slip %.1e, %.1e)", o.qd1[iy], sx, sz);
    tap_ok(o.slip <= 1e-12 * fmax(1.0, o.vscale), "thrown ball: rolls without slip after the impact (%.2e m/s)",
           o.slip);
  }
  mbd_model_free(m);
}

static void hop(void)
{
  static const char *const set[] = {"e=0.12", "w0=-40", "zd0=0", "bd0=0", "cd0=0"};
  drop_obs o;
  mbd_model *m;
  int rc = drop(5, set, 0.4, &o, &m);
  tap_ok(rc == MBD_OK && o.impacts >= 1 && o.liftoffs >= 1 && o.active_steps > 3 && o.t_liftoff > o.t_impact,
         "ball with its mass off centre: strikes (t = %.4f s), rolls (%d steps, slip %.1e) and lifts off "
         "(t = %.4f s)", o.t_impact, o.active_steps, o.slip, o.t_liftoff);
  mbd_model_free(m);
}

int main(void)
{
  static const char *const torus[] = {"rho=0.047"};
  straight("tests/models/c3d-sphere.xml", 0, NULL, "ball", ball_a, "a", ball_r);
  straight("tests/models/c3d-disc.xml", 0, NULL, "upright disc", wheel_a, "th", wheel_r);
  straight("tests/models/c3d-disc.xml", 1, torus, "upright torus", wheel_a, "th", wheel_r);
  coin();
  cyclic_spin();
  flat_disc();
  drawing();
  strike();
  hop();
  return tap_done();
}
