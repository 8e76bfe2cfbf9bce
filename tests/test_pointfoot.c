/* tests/test_pointfoot.c — the spatial point foot (issue 14 item 4): a pin
 * with no slip, holonomic, with two anchors (x and z) on one contact.
 * tests/models/c3d-point.xml, a rod standing on its tip:
 *   - on the active foot, leaning from rest, its initial tilt acceleration
 *     is the inverted pendulum's about the foot, θ̈ = m g l sinθ / (It + m l²),
 *     and the foot (the slides x, y, z) does not accelerate;
 *   - along the hybrid simulation (0.3 s) the foot stays at its anchors
 *     (|p − a| at rounding) and the energy is conserved;
 *   - dropped onto its tip with the foot inactive, the strike sets both
 *     anchors at the strike point and pins the tip;
 *   - the driver's tangents of that strike's end state (q, qd and both new
 *     anchors) equal Richardson central differences of the runs;
 *   - the layout: one contact, three rows, two anchors, nin = 2nq + np + 2;
 * tests/models/c3d-point-rimless.xml, a spatial rimless wheel on eight point
 * feet (the section swaps two pins, two anchors each):
 *   - the fixed point and the eigenvalue of the step map are the closed
 *     forms of the rimless wheel (doc/models.md), the step length 2 l sin(pi/n);
 *   - the exact Jacobian of the step (the relabelled anchors' tangents)
 *     equals Richardson central differences of mbd_gait_map. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

static mbd_model *load(const char *rel, mbd_err *err)
{
  char path[4096];
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/%s", src ? src : MBD_SRCDIR, rel);
  return mbd_model_load(path, 0, NULL, err);
}

static double param(const mbd_model *m, const char *name) { return m->p_default[mbd_model_find_p(m, name)]; }

/* ------------------------------------------------ standing on the tip */

typedef struct {
  mbd_data *w;        /* a copy of the run state (the observer's d is const) */
  int foot;
  double e0, scale, drift, pin;
  long n;
} obs;

/* |p − a| of the pinned foot (rows 1 and 2 of the contact) and |p_y|, and
 * the energy drift, after every step of the run */
static int observe(void *ctx, const mbd_model *m, const mbd_data *d, const mbd_event *ev)
{
  obs *o = ctx;
  (void)ev;
  mbd_data_copy_state(m, o->w, d);
  o->w->dyn_valid = 0;
  if (!d->active[o->foot]) return 0;
  mbd_positions(m, o->w);
  int k = m->contacts[o->foot].comp0;
  for (int j = 0; j < 3; j++) o->pin = fmax(o->pin, fabs(o->w->pos[k + j]));
  double e = mbd_energy(m, o->w);
  if (o->n++ == 0) o->e0 = e;
  o->drift = fmax(o->drift, fabs(e - o->e0));
  return 0;
}

static void standing(void)
{
  mbd_err err;
  mbd_model *m = load("tests/models/c3d-point.xml", &err);
  if (!tap_ok(m != NULL, "c3d-point.xml (a rod on a point foot) loads%s%s", m ? "" : ": ", m ? "" : err.msg))
    return;
  int f = mbd_model_find_contact(m, "foot");
  const mbd_contact *mc = &m->contacts[f];
  tap_ok(mc->kind == MBD_CONTACT_POINT && mc->ncomp == 3 && mc->n_anchor == 2 && m->n_anchor == 2 &&
             m->nin == 2 * m->nq + m->np + 2 + m->nc && m->n_velocity == 0,
         "layout: the point foot has 3 holonomic rows and 2 anchors (ncomp %d, n_anchor %d, nin %d = 2*%d + %d + 2 + one floor level per contact)",
         mc->ncomp, mc->n_anchor, m->nin, m->nq, m->np);
  mbd_data *d = mbd_data_alloc(m, &err);
  int ok = d && mbd_initial_state(m, d, &err) == MBD_OK;
  if (!tap_ok(ok, "initial state on the foot%s%s", ok ? "" : ": ", ok ? "" : err.msg)) goto done;
  int ix = mbd_model_find_q(m, "x"), iy = mbd_model_find_q(m, "y"), iz = mbd_model_find_q(m, "z");
  int ia = mbd_model_find_q(m, "a"), ib = mbd_model_find_q(m, "b");
  ok = mbd_forward(m, d, &err) == MBD_OK;
  /* the rod's direction u = Rz(a) Rx(b) ŷ has u_y = cos a cos b = cos θ; at
   * rest d²(cos θ)/dt² = −sin θ θ̈ */
  double a = d->q[ia], b = d->q[ib], ct = cos(a) * cos(b), st = sqrt(1.0 - ct * ct);
  double thdd = ok ? (sin(a) * cos(b) * d->qdd[ia] + cos(a) * sin(b) * d->qdd[ib]) / st : NAN;
  double M = param(m, "m"), l = param(m, "l"), g = param(m, "g"), It = M * l * l / 3.0;
  double closed = M * g * l * st / (It + M * l * l);
  tap_ok(ok && fabs(thdd - closed) <= 1e-12 * closed,
         "leaning %.4f rad from rest: theta'' = %.15g about the foot, closed form m g l sin(theta) / (It + m l^2) = %.15g",
         acos(ct), thdd, closed);
  double acc = ok ? fmax(fabs(d->qdd[ix]), fmax(fabs(d->qdd[iy]), fabs(d->qdd[iz]))) : NAN;
  tap_ok(ok && acc <= 1e-13 * closed, "the foot does not accelerate: max |x''|, |y''|, |z''| = %.2e", acc);

  /* the hybrid simulation for 0.3 s on the foot */
  mbd_sim_opts so;
  mbd_sim_opts_default(&so);
  so.method = MBD_INTEG_DOPRI5;
  so.rtol = so.atol = 1e-12;
  mbd_sim *s = mbd_sim_alloc(m, &so, &err);
  obs o = {.w = mbd_data_alloc(m, &err), .foot = f};
  mbd_sim_result r;
  double a0x = d->anchor[mc->anchor0], a0z = d->anchor[mc->anchor0 + 1];
  ok = s && o.w;
  if (ok) mbd_sim_set_observer(s, observe, &o);
  if (ok) o.scale = fabs(mbd_energy(m, d));
  ok = ok && mbd_sim_run(s, d, 0, 0.3, &r, &err) == MBD_OK && r.outcome == MBD_OUT_COMPLETED &&
       d->active[f];
  if (!ok) tap_diag("run: %s", err.msg);
  tap_ok(ok && o.n > 10 && o.pin <= 1e-14, "the foot stays at its anchors along the run: max |p - a|, |p_y| = %.2e m (%ld steps)",
         o.pin, o.n);
  double tilt = acos(cos(d->q[ia]) * cos(d->q[ib]));
  tap_ok(ok && d->anchor[mc->anchor0] == a0x && d->anchor[mc->anchor0 + 1] == a0z && tilt > acos(ct) + 0.1,
         "the anchors stay (%.3g, %.3g) while the rod falls (tilt %.4f -> %.4f rad)", d->anchor[mc->anchor0],
         d->anchor[mc->anchor0 + 1], acos(ct), tilt);
  tap_ok(ok && o.drift <= 1e-10 * o.scale, "energy conserved on the pin: drift %.2e of %.4g J", o.drift, o.scale);
  mbd_sim_free(s);
  mbd_data_free(o.w);
done:
  mbd_data_free(d);
  mbd_model_free(m);
}

/* ----------------------------------------------------- the strike */

typedef struct {
  int foot, seen;
  double px, pz;   /* the foot point at the strike */
} strike_obs;

static int at_strike(void *ctx, const mbd_model *m, const mbd_data *d, const mbd_event *ev)
{
  strike_obs *o = ctx;
  if (!ev || ev->kind != MBD_EV_IMPACT || ev->phase != 0 || ev->contact != o->foot) return 0;
  /* the slides are the tip's position (the foot at the body origin) */
  o->px = d->q[mbd_model_find_q(m, "x")];
  o->pz = d->q[mbd_model_find_q(m, "z")];
  o->seen++;
  return 0;
}

/* the rod in the air over its tip, moving, the foot inactive */
static void drop_state(const mbd_model *m, mbd_data *d)
{
  int f = mbd_model_find_contact(m, "foot");
  d->active[f] = 0;
  d->q[mbd_model_find_q(m, "x")] = 0.137;
  d->q[mbd_model_find_q(m, "y")] = 0.05;
  d->q[mbd_model_find_q(m, "z")] = -0.091;
  d->qd[mbd_model_find_q(m, "x")] = 0.31;
  d->qd[mbd_model_find_q(m, "z")] = 0.17;
  d->qd[mbd_model_find_q(m, "a")] = -0.4;
  d->qd[mbd_model_find_q(m, "b")] = 0.25;
  d->t = 0.0;
  d->dyn_valid = 0;
}

static int run_end(const mbd_model *m, mbd_sim *s, mbd_data *d, const double *in0, const double *dir, double eps,
                   double *out)
{
  mbd_err err;
  mbd_sim_result r;
  for (int i = 0; i < m->nin; i++) d->in[i] = in0[i] + eps * dir[i];
  memset(d->active, 0, (size_t)m->nc);
  d->t = 0.0;
  d->dyn_valid = 0;
  mbd_data_forget_choices(d);
  if (mbd_sim_run(s, d, 1, 2.0, &r, &err) != MBD_OK || r.outcome != MBD_OUT_COMPLETED) {
    tap_diag("run: %s (outcome %s)", err.msg, mbd_outcome_name(r.outcome));
    return -1;
  }
  memcpy(out, d->in, (size_t)m->nin * sizeof(double));
  return 0;
}

static void strike(void)
{
  mbd_err err;
  mbd_model *m = load("tests/models/c3d-point.xml", &err);
  if (!tap_ok(m != NULL, "c3d-point.xml loads for the strike%s%s", m ? "" : ": ", m ? "" : err.msg)) return;
  int f = mbd_model_find_contact(m, "foot"), nq = m->nq, nin = m->nin;
  const mbd_contact *mc = &m->contacts[f];
  mbd_sim_opts so;
  mbd_sim_opts_default(&so);
  so.method = MBD_INTEG_DOPRI5;
  so.rtol = so.atol = 1e-12;
  mbd_sim *s = mbd_sim_alloc(m, &so, &err), *s0 = mbd_sim_alloc(m, &so, &err);
  mbd_data *d = mbd_data_alloc(m, &err);
  strike_obs o = {.foot = f};
  mbd_sim_result r;
  int ok = s && s0 && d && nin <= 64 && mbd_initial_state(m, d, &err) == MBD_OK;
  double in0[64], Y[2 * 64], dir[64], end[64], p[3][64], q[3][64];
  if (ok) {
    drop_state(m, d);
    memcpy(in0, d->in, (size_t)nin * sizeof(double));
    mbd_sim_set_observer(s, at_strike, &o);
    ok = mbd_sim_run(s, d, 1, 2.0, &r, &err) == MBD_OK && r.outcome == MBD_OUT_COMPLETED && r.steps == 1;
    if (!ok) tap_diag("drop: %s", err.msg);
  }
  double ax = ok ? d->anchor[mc->anchor0] : NAN, az = ok ? d->anchor[mc->anchor0 + 1] : NAN;
  tap_ok(ok && o.seen == 1 && d->active[f] && fabs(ax - o.px) <= 1e-15 && fabs(az - o.pz) <= 1e-15 &&
             fabs(ax - 0.137) > 0.01 && fabs(az + 0.091) > 0.01,
         "the strike sets both anchors at the strike point: (%.15g, %.15g) = (%.15g, %.15g)", ax, az, o.px, o.pz);
  double vt = 0.0;
  for (int j = 0; ok && j < 3; j++) vt = fmax(vt, fabs(d->qd[j]));
  tap_ok(ok && vt <= 1e-13, "after the strike the tip is pinned: max |x'|, |y'|, |z'| = %.2e", vt);
  mbd_sim_set_observer(s, NULL, NULL);

  /* the driver's tangents of the end state against central differences */
  double worst = 0.0, scale = 0.0, anch[2] = {0.0, 0.0};
  for (int j = 0; ok && j < 2; j++) {
    for (int i = 0; i < nin; i++) dir[i] = i < 2 * nq ? 0.037 * (i + 1) - 0.061 * j - 0.04 : 0.0;
    memcpy(Y + (size_t)j * nin, dir, (size_t)nin * sizeof(double));
  }
  ok = ok && mbd_sim_set_tangents(s, 2, Y, (size_t)nin, 0, &err) == MBD_OK;
  ok = ok && run_end(m, s, d, in0, dir, 0.0, end) == 0;
  for (int j = 0; ok && j < 2; j++) {
    for (int i = 0; i < nin; i++) dir[i] = i < 2 * nq ? 0.037 * (i + 1) - 0.061 * j - 0.04 : 0.0;
    for (int l = 0; ok && l < 3; l++) {
      double h = 1e-4 / (1 << l);
      ok = run_end(m, s0, d, in0, dir, h, p[l]) == 0 && run_end(m, s0, d, in0, dir, -h, q[l]) == 0;
    }
    for (int i = 0; ok && i < nin; i++) {
      if (i >= 2 * nq && i < 2 * nq + m->np) continue;   /* parameters: constant */
      double D0 = (p[0][i] - q[0][i]) / 2e-4, D1 = (p[1][i] - q[1][i]) / 1e-4;
      double D2 = (p[2][i] - q[2][i]) / 0.5e-4;
      double r1 = (4 * D1 - D0) / 3, r2 = (4 * D2 - D1) / 3, ref = (16 * r2 - r1) / 15;
      worst = fmax(worst, fabs(ref - Y[(size_t)j * nin + i]));
      scale = fmax(scale, fabs(ref));
    }
    for (int k = 0; k < 2; k++) anch[k] = fmax(anch[k], fabs(Y[(size_t)j * nin + 2 * nq + m->np + mc->anchor0 + k]));
  }
  if (!ok) tap_diag("%s", err.msg);
  tap_ok(ok && scale > 0.0 && worst <= 1e-7 * scale && anch[0] > 1e-3 && anch[1] > 1e-3,
         "the tangents of the strike's end state (q, qd, both anchors: max |da_x| %.3g, |da_z| %.3g) = "
         "Richardson central differences: %.2e relative <= 1e-7",
         anch[0], anch[1], ok ? worst / scale : INFINITY);
  mbd_data_free(d);
  mbd_sim_free(s);
  mbd_sim_free(s0);
  mbd_model_free(m);
}

/* ------------------------------------------ the rimless wheel on pins */

static void rimless(void)
{
  mbd_err err;
  mbd_model *m = load("tests/models/c3d-point-rimless.xml", &err);
  if (!tap_ok(m != NULL, "c3d-point-rimless.xml (a spatial rimless wheel on point feet) loads%s%s", m ? "" : ": ",
              m ? "" : err.msg))
    return;
  mbd_gait_opts go;
  mbd_gait_opts_default(&go);
  go.sim.method = MBD_INTEG_DOPRI5;
  go.sim.rtol = go.sim.atol = 1e-12;
  mbd_gait *g = mbd_gait_alloc(m, &go, &err);
  double M = param(m, "M"), J = param(m, "J"), l = param(m, "l"), gr = param(m, "g"), gam = param(m, "gamma");
  double al = acos(-1.0) / param(m, "n"), I0 = M * l * l + J, eta = (M * l * l * cos(2 * al) + J) / I0;
  double K = 4 * M * gr * l * sin(al) * sin(gam) / I0, v = -eta * sqrt(K / (1 - eta * eta)), sv = NAN, Jx = NAN;
  mbd_step_info info;
  int ok = g && mbd_gait_map(g, &v, &sv, &info, &err) == MBD_OK && info.outcome == MBD_OUT_COMPLETED;
  if (!ok) tap_diag("map: %s", err.msg);
  tap_ok(ok && fabs(sv - v) <= 1e-9 * fabs(v) && fabs(info.length - 2 * l * sin(al)) <= 1e-12,
         "the closed-form fixed point theta'* = %.12g is one: S = %.12g; step length %.15g = 2 l sin(pi/n)", v, sv,
         info.length);
  ok = ok && mbd_gait_jacobian_exact(g, &v, &sv, &Jx, &err) == MBD_OK;
  tap_ok(ok && fabs(Jx - eta * eta) <= 1e-8, "its exact Jacobian %.12g = eta^2 = %.12g", Jx, eta * eta);
  double p[3], q[3];
  for (int k = 0; ok && k < 3; k++) {
    double h = 1e-3 / (1 << k), a = v + h, b = v - h;
    ok = mbd_gait_map(g, &a, &p[k], &info, &err) == MBD_OK && info.outcome == MBD_OUT_COMPLETED &&
         mbd_gait_map(g, &b, &q[k], &info, &err) == MBD_OK && info.outcome == MBD_OUT_COMPLETED;
    p[k] = (p[k] - q[k]) / (2 * h);
  }
  double r1 = (4 * p[1] - p[0]) / 3, r2 = (4 * p[2] - p[1]) / 3, ref = (16 * r2 - r1) / 15;
  tap_ok(ok && fabs(Jx - ref) <= 1e-8 * fabs(ref), "exact Jacobian %.12g = Richardson central differences %.12g",
         Jx, ref);
  mbd_gait_free(g);
  mbd_model_free(m);
}

int main(void)
{
  standing();
  strike();
  rimless();
  return tap_done();
}
