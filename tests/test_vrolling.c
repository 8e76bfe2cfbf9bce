/* tests/test_vrolling.c — constraints that exist only at velocity level
 * (issue 14, item 3): tests/models/compass-vrolling.xml is models/compass.xml
 * with rolling="velocity" on both feet, the no-slip condition imposed on the
 * velocities (v = ẋ_c + r θ̇) instead of as a position function.  The motion
 * is the same; the configuration keeps a freedom the velocity does not have
 * (x_h is cyclic).  Checked: the compiled rows (g = 0, the same D and D2),
 * the DAE (5) and the impact (6) with the velocity rows in them, the
 * position projection without them, the section completion (x_h carried,
 * MBD_HELD_CYCLIC), the simulated trajectory, the fixed point, eigenvalues,
 * period and step length against the holonomic model, and the exact
 * Jacobian refused. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

static mbd_model *load(const char *rel)
{
  char path[4096];
  mbd_err err;
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/%s", src ? src : MBD_SRCDIR, rel);
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  if (!m) tap_diag("load %s: %s", rel, err.msg);
  return m;
}

/* max over the enforced velocity-level rows of |D qd| and |D q̈ + D2| (d->dyn
 * and d->qdd from mbd_forward at the current state) */
static void vel_residuals(const mbd_model *m, const mbd_data *d, double *rv, double *ra)
{
  int nq = m->nq;
  *rv = *ra = 0.0;
  for (int c = 0; c < m->nc; c++) {
    if (!d->active[c]) continue;
    for (int k = 0; k < m->contacts[c].ncomp; k++) {
      int i = m->contacts[c].comp0 + k;
      if (!m->comp_velocity[i]) continue;
      const double *D = d->dyn + m->dyn.D + (size_t)i * nq;
      double v = 0.0, a = d->dyn[m->dyn.D2 + i];
      for (int j = 0; j < nq; j++) {
        v += D[j] * d->qd[j];
        a += D[j] * d->qdd[j];
      }
      *rv = fmax(*rv, fabs(v));
      *ra = fmax(*ra, fabs(a));
    }
  }
}

/* ---- a recorded simulation ---- */
#define MAXREC 20000
typedef struct {
  int n, nq;
  double *y;             /* per record: t, q, qd */
  double rv, ra;         /* worst velocity-row residuals seen */
  int impacts, checked_after;
  double t_impact[16];   /* the first impacts' times */
} recorder;

static int observe(void *ctx, const mbd_model *m, const mbd_data *d, const mbd_event *ev)
{
  recorder *r = ctx;
  if (ev && ev->phase == 0) return 0;
  if (r->n < MAXREC) {
    double *y = r->y + (size_t)r->n * (1 + 2 * r->nq);
    y[0] = d->t;
    memcpy(y + 1, d->q, 2 * (size_t)r->nq * sizeof(double));
    r->n++;
  }
  if (m->n_velocity > 0) {
    double rv, ra;
    vel_residuals(m, d, &rv, &ra);
    r->rv = fmax(r->rv, rv);
    r->ra = fmax(r->ra, ra);
    if (ev) r->checked_after++;
  }
  if (ev && ev->kind == MBD_EV_IMPACT && r->impacts < 16) r->t_impact[r->impacts++] = ev->t;
  return 0;
}

static int simulate(const mbd_model *m, mbd_integ_kind method, recorder *r, mbd_sim_result *res,
                    mbd_err *err)
{
  mbd_sim_opts o;
  mbd_sim_opts_default(&o);
  o.method = method;
  o.rtol = o.atol = 1e-11;
  memset(r, 0, sizeof *r);
  r->nq = m->nq;
  r->y = calloc((size_t)MAXREC * (1 + 2 * m->nq), sizeof(double));
  mbd_data *d = mbd_data_alloc(m, err);
  mbd_sim *s = mbd_sim_alloc(m, &o, err);
  int rc = d && s && r->y ? mbd_initial_state(m, d, err) : MBD_ENOMEM;
  if (rc == MBD_OK) {
    mbd_sim_set_observer(s, observe, r);
    rc = mbd_sim_run(s, d, 4, INFINITY, res, err);
  }
  mbd_sim_free(s);
  mbd_data_free(d);
  return rc;
}

static int cmp_eig(const void *a, const void *b)
{
  const double *x = a, *y = b;
  if (x[0] != y[0]) return x[0] < y[0] ? -1 : 1;
  return (x[1] > y[1]) - (x[1] < y[1]);
}

/* Newton with the forward-difference Jacobian from the model's own point */
static int fixedpoint(const mbd_model *m, double *v, mbd_fp_result *r, mbd_err *err)
{
  mbd_gait_opts o;
  mbd_gait_opts_default(&o);
  o.jac = MBD_JAC_FORWARD;
  mbd_gait *g = mbd_gait_alloc(m, &o, err);
  if (!g) return err->code;
  int rc = mbd_gait_initial_v(g, v, err);
  if (rc == MBD_OK) rc = mbd_gait_fixedpoint(g, v, r, NULL, NULL, err);
  mbd_gait_free(g);
  return rc;
}

int main(void)
{
  mbd_err err;
  /* the holonomic model with its full equations, as the velocity rows have
   * no reduced ones: the same equations, compared digit for digit (the
   * reduced equations, the default, differ at the integration error) */
  setenv("MBD_REDUCE", "0", 1);
  mbd_model *mh = load("models/compass.xml");
  mbd_model *mv = load("tests/models/compass-vrolling.xml");
  if (!tap_ok(mh && mv, "models/compass.xml and tests/models/compass-vrolling.xml load")) return tap_done();
  int nq = mv->nq, xh = mbd_model_find_q(mv, "xh");
  int f1 = mbd_model_find_contact(mv, "foot1"), f2 = mbd_model_find_contact(mv, "foot2");

  /* ---- the compiled rows ---- */
  {
    int ok = mv->n_velocity == 2 && mh->n_velocity == 0 && mv->ncomp == mh->ncomp;
    for (int i = 0; ok && i < mv->ncomp; i++)
      ok = mv->comp_velocity[i] == (i == mv->contacts[f1].comp0 + 1 || i == mv->contacts[f2].comp0 + 1);
    tap_ok(ok, "rolling=\"velocity\": the two rolling components are velocity-level, the gaps holonomic");
    ok = 1;
    for (int j = 0; j < nq; j++) ok &= mv->q_cyclic[j] == (j == xh) && !mh->q_cyclic[j];
    tap_ok(ok, "xh is cyclic with rolling=\"velocity\" (and not with rolling on positions)");
  }
  mbd_data *dh = mbd_data_alloc(mh, &err), *dv = mbd_data_alloc(mv, &err);
  if (!tap_ok(dh && dv, "run states")) return tap_done();
  {
    /* a generic state: g of a velocity row is 0; D and D2 are those of the
     * holonomic rolling function */
    double dmax = 0.0, gv = 0.0;
    for (int i = 0; i < 2 * nq; i++) dh->q[i] = dv->q[i] = 0.137 + 0.291 * i - 0.05 * i * i;
    dh->anchor[mh->contacts[f1].anchor0] = 0.0731;
    mbd_forward(mh, dh, &err);
    mbd_forward(mv, dv, &err);
    for (int i = 0; i < mv->ncomp; i++) {
      if (mv->comp_velocity[i]) gv = fmax(gv, fabs(dv->dyn[mv->dyn.g + i]));
      for (int j = 0; j < nq; j++)
        dmax = fmax(dmax, fabs(dv->dyn[mv->dyn.D + i * nq + j] - dh->dyn[mh->dyn.D + i * nq + j]));
      dmax = fmax(dmax, fabs(dv->dyn[mv->dyn.D2 + i] - dh->dyn[mh->dyn.D2 + i]));
    }
    tap_ok(gv == 0.0, "a velocity row's g output is 0 (max %.3g)", gv);
    tap_ok(dmax <= 1e-14, "D = dv/dqd and D2 = d(D qd)/dq qd equal the holonomic rows' (max diff %.3g)", dmax);
  }

  /* ---- DAE (5) and impact (6) at the compass's initial state ---- */
  if (!tap_ok(mbd_initial_state(mh, dh, &err) == MBD_OK, "compass initial state")) return tap_done();
  mbd_data_copy_state(mh, dv, dh);
  {
    int ok = mbd_forward(mh, dh, &err) == MBD_OK && mbd_forward(mv, dv, &err) == MBD_OK;
    double e = 0.0, rv, ra;
    for (int j = 0; ok && j < nq; j++) e = fmax(e, fabs(dv->qdd[j] - dh->qdd[j]));
    for (int i = 0; ok && i < mv->ncomp; i++) e = fmax(e, fabs(dv->lambda[i] - dh->lambda[i]) / 20.0);
    tap_ok(ok && e <= 1e-12, "forward dynamics: the same q̈ and forces as the holonomic compass (max diff %.3g)", e);
    vel_residuals(mv, dv, &rv, &ra);
    tap_ok(ok && ra <= 1e-12 && fabs(dv->lambda[mv->contacts[f1].comp0 + 1]) > 0.1,
           "the velocity row is in the DAE: D q̈ + D2 = %.3g on it, its force %.6g N", ra,
           dv->lambda[mv->contacts[f1].comp0 + 1]);
  }
  {
    /* foot2 strikes: the impact on both its rows */
    int rows[2] = {mv->contacts[f2].comp0, mv->contacts[f2].comp0 + 1};
    double ih[2], iv[2], e = 0.0, v = 0.0;
    int ok = mbd_impact(mh, dh, 2, rows, ih, &err) == MBD_OK && mbd_impact(mv, dv, 2, rows, iv, &err) == MBD_OK;
    for (int j = 0; ok && j < nq; j++) e = fmax(e, fabs(dv->qd[j] - dh->qd[j]));
    for (int j = 0; ok && j < nq; j++) v += dv->dyn[mv->dyn.D + rows[1] * nq + j] * dv->qd[j];
    tap_ok(ok && e <= 1e-13 && fabs(iv[1] - ih[1]) <= 1e-13,
           "impact: the same post-impact velocity and tangential impulse as the holonomic compass "
           "(max diff %.3g; impulse %.6g N s)", e, iv[1]);
    tap_ok(ok && fabs(v) <= 1e-13, "the velocity row is in the impact: D qd+ = %.3g on it", v);
  }

  /* ---- projections leave the velocity rows out of the positions ---- */
  {
    mbd_initial_state(mv, dv, &err);
    double x0 = 0.3127;
    dv->q[xh] = x0;
    dv->q[mbd_model_find_q(mv, "yh")] += 2e-3;
    dv->qd[xh] += 0.05;
    int ok = mbd_project_active(mv, dv, &err) == MBD_OK;
    mbd_positions(mv, dv);
    double g = fabs(dv->pos[mv->contacts[f1].comp0]), r = 0.0;
    for (int k = 0; k < 2; k++) {
      double s = 0.0;
      for (int j = 0; j < nq; j++) s += dv->pos[mv->ncomp + (mv->contacts[f1].comp0 + k) * nq + j] * dv->qd[j];
      r = fmax(r, fabs(s));
    }
    tap_ok(ok && dv->q[xh] == x0 && g <= 1e-14 && r <= 1e-14,
           "projection: positions on the gap alone (xh stays %.4g: %.17g), rates on both rows "
           "(|g| %.2g, |D qd| %.2g)", x0, dv->q[xh], g, r);
    /* with xh and yh fixed only phi1 can close the gap: a rolling row
     * taken as a position row would also ask D_t dq = 0 of it, which no
     * free coordinate can give (phi2 moves neither) */
    unsigned char fixed[16] = {0};
    int rows[2] = {mv->contacts[f1].comp0, mv->contacts[f1].comp0 + 1};
    int yh = mbd_model_find_q(mv, "yh"), phi1 = mbd_model_find_q(mv, "phi1");
    double p0 = dv->q[phi1];
    fixed[xh] = fixed[yh] = 1;
    dv->q[yh] += 1e-3;
    int rc = mbd_project(mv, dv, 2, rows, 0, NULL, fixed, &err);
    mbd_positions(mv, dv);
    g = fabs(dv->pos[rows[0]]);
    tap_ok(rc == MBD_OK && dv->q[xh] == x0 && g <= 1e-14 && dv->q[phi1] != p0,
           "mbd_project with xh, yh fixed closes the gap by phi1 alone (%s; phi1 %.9g -> %.9g, |g| %.2g)",
           rc == MBD_OK ? "ok" : err.msg, p0, dv->q[phi1], g);
  }

  /* ---- section completion and roles ---- */
  {
    unsigned char held[64];
    mbd_data *dc = mbd_data_alloc(mv, &err);
    int ok = mbd_initial_state(mv, dv, &err) == MBD_OK && mbd_section_roles(mv, dv, held, &err) == MBD_OK;
    int yh = mbd_model_find_q(mv, "yh"), phi2 = mbd_model_find_q(mv, "phi2");
    tap_ok(ok && held[xh] == MBD_HELD_CYCLIC && held[yh] == MBD_HELD_CONSTRAINT &&
           held[phi2] == MBD_HELD_CONSTRAINT && held[nq + xh] == MBD_HELD_CONSTRAINT &&
           held[nq + yh] == MBD_HELD_CONSTRAINT,
           "roles: xh cyclic; yh, phi2 from the gaps; xh', yh' from both rows of foot1 (%s)",
           ok ? "ok" : err.msg);
    double v[3] = {0.2011, -1.4013, -1.1237};
    dv->q[xh] = -2.345;
    ok = dc && mbd_section_complete(mv, dc, 3, mv->section.indep, v, dv, &err) == MBD_OK;
    tap_ok(ok && dc->q[xh] == -2.345, "the section completion carries xh from the state completed (%.17g)",
           ok ? dc->q[xh] : NAN);
    ok = dc && mbd_section_state(mv, dc, 3, mv->section.indep, v, &err) == MBD_OK;
    tap_ok(ok && dc->q[xh] == 0.0 && dc->anchor[mv->contacts[f1].anchor0] != 0.0,
           "without a state to complete: xh from <initial> (%g), foot1's footprint recorded (%.6g)",
           ok ? dc->q[xh] : NAN, ok ? dc->anchor[mv->contacts[f1].anchor0] : NAN);
    mbd_data_free(dc);
  }

  /* ---- the simulated trajectory ---- */
  {
    recorder rh, rv;
    mbd_sim_result sh, sv;
    /* RK4 at its fixed step: the same sample times */
    int ok = simulate(mh, MBD_INTEG_RK4, &rh, &sh, &err) == MBD_OK &&
             simulate(mv, MBD_INTEG_RK4, &rv, &sv, &err) == MBD_OK;
    ok = ok && sh.outcome == MBD_OUT_COMPLETED && sv.outcome == MBD_OUT_COMPLETED && rh.n == rv.n;
    tap_ok(ok, "simulate 4 steps (RK4, dt = 1e-3) of both: %d and %d records", rh.n, rv.n);
    double e = 0.0, shift0 = 0.0, eshift = 0.0;
    int w = 1 + 2 * nq;
    for (int k = 0; ok && k < rh.n; k++) {
      const double *a = rh.y + (size_t)k * w, *b = rv.y + (size_t)k * w;
      e = fmax(e, fabs(a[0] - b[0]));
      for (int i = 0; i < 2 * nq; i++)
        if (i != xh) e = fmax(e, fabs(a[1 + i] - b[1 + i]));
      if (k == 0) shift0 = b[1 + xh] - a[1 + xh];
      eshift = fmax(eshift, fabs(b[1 + xh] - a[1 + xh] - shift0));
    }
    tap_ok(ok && e <= 1e-9, "the same trajectory of t, yh, phi1, phi2 and every rate (max diff %.3g)", e);
    tap_ok(ok && eshift <= 1e-9, "xh is the holonomic compass's shifted by a constant %.6g (max dev %.3g)",
           shift0, eshift);
    tap_ok(ok && rv.impacts >= 4 && rv.checked_after >= 4 && rv.rv <= 1e-10 && rv.ra <= 1e-8,
           "during stance and after each of %d impacts D_v qd = 0 (max %.3g) and D_v q̈ + D2 = 0 (max %.3g)",
           rv.impacts, rv.rv, rv.ra);
    tap_ok(ok && fabs(sv.last.period - sh.last.period) <= 1e-10 &&
           fabs(sv.last.step_length - sh.last.step_length) <= 1e-6,
           "the same step period (%.12g s) and step length (%.9g m vs %.9g m)", sv.last.period,
           sv.last.step_length, sh.last.step_length);
    free(rh.y);
    free(rv.y);
    /* the adaptive method chooses its steps on the whole state (xh too):
     * the same motion to its tolerance */
    ok = simulate(mh, MBD_INTEG_DOPRI5, &rh, &sh, &err) == MBD_OK &&
         simulate(mv, MBD_INTEG_DOPRI5, &rv, &sv, &err) == MBD_OK && rh.impacts == rv.impacts &&
         rh.impacts >= 4;
    e = 0.0;
    for (int k = 0; ok && k < rh.impacts; k++) e = fmax(e, fabs(rh.t_impact[k] - rv.t_impact[k]));
    tap_ok(ok && e <= 1e-8 && rv.rv <= 1e-10 && rv.ra <= 1e-8,
           "dopri5 (1e-11): the same %d impact times (max diff %.3g s), D_v qd = 0 (max %.3g)",
           rv.impacts, e, rv.rv);
    free(rh.y);
    free(rv.y);
  }

  /* ---- the gait ---- */
  {
    static mbd_fp_result ph, pv;
    double vh[MBD_GAIT_MAX_NV], vv[MBD_GAIT_MAX_NV], eh[3][2], ev[3][2];
    int ok = fixedpoint(mh, vh, &ph, &err) == MBD_OK;
    if (!ok) tap_diag("compass: %s", err.msg);
    ok = ok && fixedpoint(mv, vv, &pv, &err) == MBD_OK;
    if (!ok) tap_diag("compass-vrolling: %s", err.msg);
    double e = 0.0, ee = 0.0;
    for (int i = 0; ok && i < 3; i++) e = fmax(e, fabs(vv[i] - vh[i]));
    tap_ok(ok && pv.converged && pv.fixed && e <= 1e-10,
           "the same fixed point (forward differences): (%.12g, %.12g, %.12g), max diff %.3g", vv[0],
           vv[1], vv[2], e);
    for (int i = 0; ok && i < 3; i++) {
      eh[i][0] = ph.re[i], eh[i][1] = ph.im[i];
      ev[i][0] = pv.re[i], ev[i][1] = pv.im[i];
    }
    qsort(eh, 3, sizeof eh[0], cmp_eig);
    qsort(ev, 3, sizeof ev[0], cmp_eig);
    for (int i = 0; ok && i < 3; i++) ee = fmax(ee, hypot(ev[i][0] - eh[i][0], ev[i][1] - eh[i][1]));
    tap_ok(ok && ee <= 1e-7, "the same eigenvalues (max diff %.3g, |lambda| %.9g)", ee, pv.max_abs);
    tap_ok(ok && fabs(pv.info.period - ph.info.period) <= 1e-10 &&
           fabs(pv.info.length - ph.info.length) <= 1e-10,
           "the same period %.12g s and step length %.12g m at the fixed point", pv.info.period,
           pv.info.length);
    tap_ok(ok && pv.info.section_diff <= 1e-12 && pv.info.section_var != xh,
           "the section check does not call the cyclic xh changed (difference %.3g)", pv.info.section_diff);
  }
  {
    /* the exact Jacobian carries the velocity rows: the same J as the
     * holonomic model's (the same motion), and the differences agree */
    mbd_gait *gv = mbd_gait_alloc(mv, NULL, &err), *gh = mbd_gait_alloc(mh, NULL, &err);
    double v[MBD_GAIT_MAX_NV], Jv[9], Jh[9], Jc[9], e = 0.0, ec = 0.0, jmax = 0.0;
    int rc = gv && gh ? mbd_gait_initial_v(gv, v, &err) : -1;
    if (rc == MBD_OK) rc = mbd_gait_jacobian(gv, v, NULL, Jv, &err);
    if (rc == MBD_OK) rc = mbd_gait_jacobian(gh, v, NULL, Jh, &err);
    mbd_gait_opts oc;
    mbd_gait_opts_default(&oc);
    oc.jac = MBD_JAC_CENTRAL;
    mbd_gait *gc = rc == MBD_OK ? mbd_gait_alloc(mv, &oc, &err) : NULL;
    if (rc == MBD_OK) rc = gc ? mbd_gait_jacobian(gc, v, NULL, Jc, &err) : -1;
    for (int i = 0; rc == MBD_OK && i < 9; i++) {
      e = fmax(e, fabs(Jv[i] - Jh[i]));
      ec = fmax(ec, fabs(Jv[i] - Jc[i]));
      jmax = fmax(jmax, fabs(Jh[i]));
    }
    if (rc) tap_diag("%s", err.msg);
    tap_ok(rc == MBD_OK && e <= 1e-12 * jmax,
           "the exact Jacobian with velocity rows is the holonomic model's (max diff %.3g of %.3g)", e, jmax);
    tap_ok(rc == MBD_OK && ec <= 1e-6 * jmax,
           "and central differences agree with it (max diff %.3g)", ec);
    mbd_gait_free(gv);
    mbd_gait_free(gh);
    mbd_gait_free(gc);
  }
  mbd_data_free(dh);
  mbd_data_free(dv);
  mbd_model_free(mh);
  mbd_model_free(mv);
  return tap_done();
}
