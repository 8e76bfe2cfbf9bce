/* libmbd/gait/exact.c — the exact step-to-step Jacobian (see exact.h).
 *
 * Method: internal differentiation.  J = ∂S/∂v is the derivative of the
 * step map *as computed* (the integrator's own steps, projections and event
 * logic), propagated in forward mode for the nv unit directions at once.
 * The map is run once, as mbd_gait_map runs it, with the hybrid driver's
 * tangent state on (mbd_sim_set_tangents, libmbd/hybrid/hybrid.h), so the
 * sensitivities are computed in the same places as the state:
 *
 *  1. the section (mbd_section_state): the initial-value expressions
 *     (tape_init, iterated with tangents), then the implicit-function
 *     derivative of the projection with the independent variables fixed:
 *     δq_dep = −D_dep⁻¹ (D_ind δq_ind), δqd_dep = −D_dep⁻¹ (D_ind δqd_ind +
 *     ∂(D qd)/∂q δq), with the dependent set mbd_project chooses (here);
 *  2. mbd_sim_run with the tangents (hybrid.c, integ/): every Runge–Kutta
 *     stage with its tangent (δk = [δqd ; δq̈], δq̈ from mbd_forward_tangents
 *     with the stage's own factorisation), RK4 at the fixed step, dopri5 with
 *     the steps its controller accepts (held fixed); the projection after
 *     every step (mbd_project_active_tangents, with the projection's own
 *     dependent set); the event: t* is the root of g(q_I(t*)) = 0 on the
 *     interpolant of the step holding it (cubic Hermite for RK4, the
 *     4th-order continuous extension for dopri5), which is linear in the
 *     step's end points and stages, so δy_I(t*) is the same interpolant of
 *     their tangents; δt* = −δg / ġ with ġ = D · q̇_I(t*), and the state at
 *     the event has δy(t*) = δy_I(t*) + ẏ_I(t*) δt* (the saltation term; with
 *     MBD_EXACT_NO_SALTATION it is left out, for the tests); the impact
 *     (do_impact): the new foothold anchors (δanchor += δg_t), the landing
 *     projection, eq (6) with the contact set of the impulses applied
 *     (mbd_impact_tangent), the projection onto the new active set;
 *  3. the relabelling (a permutation, then the mirror's signs: linear, so
 *     the tangents take them as the state does) and the section's independent
 *     variables (here).
 * With floor disturbances (mbd_gait_exact_floor) two more directions ride
 * along: the floor level h of the feet not enforced at the section (tape
 * input δfloor = 1 after the section state, which does not depend on h), so
 * B = ∂S/∂h comes out of the same run through the event time (δg = −δh),
 * the landing projection and the impact; the step's period and length get
 * their derivatives from δt* of each step's last impact and from the new
 * foothold's anchor tangent; and the level −hp of those feet in the
 * section's completion (δfloor = −1 through the projection tangents), for
 * ∂S/∂hp.
 * S(v) is bit for bit that of mbd_gait_map (the tangents never feed back into
 * the state).  Lift-off events inside a step are not differentiated
 * (MBD_EINVAL from the run: mbd_gait_jacobian then uses differences). */
#include "libmbd/gait/exact.h"

#include <math.h>
#include <string.h>

#include "libmbd/engine/tangent.h"
#include "libmbd/util/alloc.h"

struct mbd_gait_exact {
  const mbd_model *m;
  mbd_gait_opts o;
  int nq, nin, nv;
  int nt;                  /* directions of the last run: nv, or nv + 2 with ∂/∂h, ∂/∂hp */
  unsigned debug;
  mbd_sim *sim;
  mbd_data *d;             /* run state (parameters) */
  mbd_data *wa;            /* the section state before its projection */
  mbd_tangent_ws *tw;
  double *Y;               /* nin × nv: tangents of the state (the sim's) */
  double *tmp;             /* 2nq (nv + 1), n_anchor: section and relabelling work */
  int *rows, *rows2, *dep;
  unsigned char *fixed;
  mbd_gait_exact_stats st;
};

/* ---- allocation ---- */

mbd_gait_exact *mbd_gait_exact_alloc(const mbd_model *m, const mbd_gait_opts *o, mbd_err *err)
{
  mbd_gait_exact *x;
  if (!m->section.present || m->section.n_indep == 0) {
    mbd_err_set(err, MBD_EMODEL, "%s: the model has no <section> with independent variables; "
                "a step-to-step map needs one", m->file);
    return NULL;
  }
  if (m->section.n_indep > MBD_GAIT_MAX_NV) {
    mbd_err_set(err, MBD_ELIMIT, "%s: at most %d independent section variables", m->file,
                MBD_GAIT_MAX_NV);
    return NULL;
  }
  x = mbd_calloc(1, sizeof *x);
  if (!x) goto oom;
  x->m = m;
  if (o) x->o = *o;
  else mbd_gait_opts_default(&x->o);
  if (x->o.map_steps < 1) x->o.map_steps = 1;
  x->nq = m->nq;
  x->nin = m->nin;
  x->nv = m->section.n_indep;
  size_t n2 = 2 * (size_t)m->nq, nv = (size_t)x->nv, nin = (size_t)m->nin;
  size_t ncomp = (size_t)m->ncomp;
  x->Y = mbd_calloc(nin * (nv + 2) + 1, sizeof(double));   /* nv + 2: ∂/∂h, ∂/∂hp */
  x->tmp = mbd_calloc(n2 * (nv + 3) + (size_t)m->n_anchor + (size_t)m->nc + 1, sizeof(double));
  x->rows = mbd_calloc(ncomp + 1, sizeof(int));
  x->rows2 = mbd_calloc(ncomp + 1, sizeof(int));
  x->dep = mbd_calloc(ncomp + n2 + 1, sizeof(int));
  x->fixed = mbd_calloc(n2 + 1, 1);
  if (!x->Y || !x->tmp || !x->rows || !x->rows2 || !x->dep || !x->fixed) goto oom;
  if (!(x->sim = mbd_sim_alloc(m, &x->o.sim, err))) goto fail;
  if (!(x->d = mbd_data_alloc(m, err)) || !(x->wa = mbd_data_alloc(m, err))) goto fail;
  if (!(x->tw = mbd_tangent_ws_alloc(m, err))) goto fail;
  if (mbd_sim_set_tangents(x->sim, x->nv, x->Y, nin, 0, err) != MBD_OK) goto fail;
  return x;
oom:
  mbd_err_set(err, MBD_ENOMEM, "out of memory allocating the exact Jacobian");
fail:
  mbd_gait_exact_free(x);
  return NULL;
}

void mbd_gait_exact_free(mbd_gait_exact *x)
{
  if (!x) return;
  mbd_sim_free(x->sim);
  mbd_data_free(x->d);
  mbd_data_free(x->wa);
  mbd_tangent_ws_free(x->tw);
  mbd_free(x->Y);
  mbd_free(x->tmp);
  mbd_free(x->rows);
  mbd_free(x->rows2);
  mbd_free(x->dep);
  mbd_free(x->fixed);
  mbd_free(x);
}

mbd_data *mbd_gait_exact_data(mbd_gait_exact *x) { return x->d; }
void mbd_gait_exact_set_debug(mbd_gait_exact *x, unsigned flags) { x->debug = flags; }
void mbd_gait_exact_get_stats(const mbd_gait_exact *x, mbd_gait_exact_stats *st) { *st = x->st; }

/* ---- the section and the relabelling ---- */

static void relabel_tangent(mbd_gait_exact *x)
{
  const mbd_model *m = x->m;
  const int *sq = m->section.swap_q, *sc = m->section.swap_c;
  int nq = m->nq;
  double *t = x->tmp;
  for (int j = 0; j < x->nt; j++) {
    double *y = x->Y + (size_t)j * x->nin, *a = y + 2 * nq + m->np;
    memcpy(t, y, 2 * (size_t)nq * sizeof(double));
    for (int i = 0; i < nq; i++) {
      y[i] = t[sq[i]];
      y[nq + i] = t[nq + sq[i]];
    }
    memcpy(t, a, (size_t)m->n_anchor * sizeof(double));
    for (int c = 0; c < m->nc; c++)   /* swapped contacts have as many anchors */
      for (int k = 0; k < m->contacts[c].n_anchor; k++)
        a[m->contacts[c].anchor0 + k] = t[m->contacts[sc[c]].anchor0 + k];
    double *f = a + m->n_anchor;   /* the floor levels */
    memcpy(t, f, (size_t)m->nc * sizeof(double));
    for (int c = 0; c < m->nc; c++) f[c] = t[sc[c]];
    if (m->section.n_negate > 0) mbd_section_mirror(m, y, y + nq, a);   /* linear */
  }
}

/* The tangents of the section state (mbd_section_state, in x->d): tape_init
 * iterated with tangents, then the projection with the independent variables
 * fixed (the choice of mbd_project with fixed coordinates: complete pivoting
 * before the move for q, at the projected q for the rates).  x->nt
 * directions: the nv of v, then (nt = nv + 2) the floor ahead (nothing
 * here) and the floor behind hp, the level −hp of the feet not enforced. */
static int section_tangent(mbd_gait_exact *x, const double *v, double hp, mbd_err *err)
{
  const mbd_model *m = x->m;
  int nq = x->nq, n2 = 2 * nq, nv = x->nv, nin = x->nin, nt = x->nt, rc;
  size_t f0 = 2 * (size_t)nq + (size_t)m->np + (size_t)m->n_anchor;   /* the floor levels */
  const int *idx = m->section.indep;
  mbd_data *wa = x->wa, *wb = x->d;   /* before / after the projection */
  double *out = x->tmp, *dT = x->tmp + n2;   /* 2nq, 2nq × nv */
  wa->t = 0.0;
  memset(wa->q, 0, (size_t)n2 * sizeof(double));
  memcpy(wa->p, x->d->p, (size_t)m->np * sizeof(double));
  memset(wa->anchor, 0, (size_t)m->n_anchor * sizeof(double));
  memcpy(wa->active, m->init_active, (size_t)m->nc);
  for (int c = 0; c < m->nc; c++)   /* as mbd_section_state_floor */
    wa->floor[c] = m->contacts[c].is_foot && !m->init_active[c] ? -hp : 0.0;
  wa->dyn_valid = 0;
  for (int i = 0; i < nv; i++) wa->q[idx[i]] = v[i];
  memset(x->Y, 0, (size_t)nin * nt * sizeof(double));
  for (int j = 0; j < nv; j++) x->Y[(size_t)j * nin + idx[j]] = 1.0;
  if (nt == nv + 2)
    for (int c = 0; c < m->nc; c++)
      if (m->contacts[c].is_foot && !m->init_active[c]) x->Y[(size_t)(nv + 1) * nin + f0 + c] = -1.0;
  for (int pass = 0; pass <= n2 + 2; pass++) {
    int same = 1;
    for (int j = 0; j < nt; j++) {
      double *dj = dT + (size_t)j * n2;
      mbd_tape_eval_tangent(m->tape_init, wa->in, x->Y + (size_t)j * nin, out, dj, wa->work);
      for (int i = 0; i < nv; i++) {
        out[idx[i]] = v[i];
        dj[idx[i]] = i == j ? 1.0 : 0.0;
      }
    }
    if (memcmp(out, wa->q, (size_t)n2 * sizeof(double))) same = 0;
    memcpy(wa->q, out, (size_t)n2 * sizeof(double));
    for (int j = 0; j < nt; j++) {
      double *y = x->Y + (size_t)j * nin;
      if (memcmp(dT + (size_t)j * n2, y, (size_t)n2 * sizeof(double))) same = 0;
      memcpy(y, dT + (size_t)j * n2, (size_t)n2 * sizeof(double));
    }
    if (same) break;
  }
  /* the projection of mbd_section_state */
  unsigned char *fixed = x->fixed;
  memset(fixed, 0, (size_t)(unsigned)n2);
  for (int i = 0; i < nv; i++) fixed[idx[i]] = 1;
  int np_ = 0, nvel = 0;
  for (int c = 0; c < m->nc; c++) {
    const mbd_contact *mc = &m->contacts[c];
    if (m->init_active[c])
      for (int k = 0; k < mc->ncomp; k++) {
        x->rows2[nvel++] = mc->comp0 + k;
        if (!m->comp_velocity[mc->comp0 + k]) x->rows[np_++] = mc->comp0 + k;   /* positions: holonomic */
      }
    else if (m->init_touching[c])
      x->rows[np_++] = mc->comp0;
  }
  if (np_ > 0) {
    if ((rc = mbd_project_choose(m, wa, x->tw, np_, x->rows, fixed, x->dep, err)) != MBD_OK) return rc;
    if ((rc = mbd_project_tangent_q(m, wb, x->tw, np_, x->rows, x->dep, nt, x->Y, (size_t)nin,
                                    err)) != MBD_OK)
      return rc;
  }
  if (nvel > 0) {
    if ((rc = mbd_project_choose(m, wb, x->tw, nvel, x->rows2, fixed + nq, x->dep, err)) != MBD_OK)
      return rc;
    if ((rc = mbd_project_tangent_qd(m, wb, x->tw, nvel, x->rows2, x->dep, nt, x->Y, (size_t)nin,
                                     err)) != MBD_OK)
      return rc;
  }
  return MBD_OK;
}

/* ---- the map with its tangents (as mbd_gait_map) ---- */

/* sn (may be NULL): the disturbance direction rides along, its results there */
static int run_map(mbd_gait_exact *x, const double *v, double hp, double h, double *sv,
                   mbd_step_info *info, mbd_gait_sens *sn, mbd_err *err)
{
  const mbd_model *m = x->m;
  mbd_data *d = x->d;
  mbd_sim_result r;
  mbd_sim_tangent_stats ts;
  int rc, k = x->o.map_steps, nt = x->nv + (sn ? 2 : 0), nin = x->nin;
  size_t a0 = 2 * (size_t)m->nq + (size_t)m->np;   /* the anchors in the tape input */
  long nfev0 = mbd_sim_nfev(x->sim);
  memset(info, 0, sizeof *info);
  info->fail = -1;
  x->nt = nt;
  if ((rc = mbd_section_state_floor(m, d, x->nv, m->section.indep, v, -hp, err)) != MBD_OK) return rc;
  if ((rc = section_tangent(x, v, hp, err)) != MBD_OK) {
    mbd_err_prefix(err, "exact Jacobian: ");
    return rc;
  }
  if ((rc = mbd_floor_ahead(m, d, h, err)) != MBD_OK) return rc;
  if (sn) {   /* direction nv: the level of the floor ahead; nv + 1: hp no longer in it */
    double *y = x->Y + (size_t)x->nv * nin, *yp = y + nin;
    for (int c = 0; c < m->nc; c++)
      if (m->contacts[c].is_foot && !d->active[c]) {
        y[a0 + (size_t)m->n_anchor + c] = 1.0;
        yp[a0 + (size_t)m->n_anchor + c] = 0.0;
      }
    memset(sn, 0, sizeof *sn);
  }
  unsigned flags = x->debug & MBD_EXACT_NO_SALTATION ? MBD_SIM_TAN_NO_SALTATION : 0;
  if ((rc = mbd_sim_set_tangents(x->sim, nt, x->Y, (size_t)x->nin, flags, err)) != MBD_OK)
    return rc;
  for (int i = 0; i < k; i++) {
    int prev = -1;   /* the foot the step leaves (as the hybrid driver's step length) */
    for (int c = 0; c < m->nc && prev < 0; c++)
      if (m->contacts[c].is_foot && d->active[c]) prev = c;
    if ((rc = mbd_sim_run(x->sim, d, 1, INFINITY, &r, err)) != MBD_OK) return rc;
    if ((rc = mbd_gait_step_end(m, k, i, &r, info, err)) > 0) {
      const char *name = mbd_outcome_name(r.outcome);
      if (r.outcome == MBD_OUT_FAIL && r.fail >= 0) name = m->fail_names[r.fail];
      return mbd_err_set(err, MBD_ENOCONV,
                         "exact Jacobian: the step does not complete (%s at t = %.6g)", name,
                         r.t);
    }
    if (rc != MBD_OK) return rc;
    if (sn) {
      mbd_sim_get_tangent_stats(x->sim, &ts);
      int c = r.last.contact;
      if (prev >= 0 && d->active[prev]) prev = -1;
      for (int j = 0; j < nt; j++) {
        const double *y = x->Y + (size_t)j * nin;
        sn->dperiod[j] += ts.dt_last[j];
        if (prev >= 0 && m->contacts[c].n_anchor > 0 && m->contacts[prev].n_anchor > 0)
          sn->dlength[j] += y[a0 + m->contacts[c].anchor0] - y[a0 + m->contacts[prev].anchor0];
      }
    }
    if (k % 2 == 1) {
      mbd_section_relabel(m, d);
      relabel_tangent(x);
    }
    d->t = 0.0;
  }
  mbd_sim_get_tangent_stats(x->sim, &ts);
  if (ts.liftoffs > 0)
    return mbd_err_set(err, MBD_EINVAL,
                       "exact Jacobian: a lift-off event at t = %.9g is not differentiated (only "
                       "impacts are)", ts.t_liftoff);
  x->st.steps = (int)ts.steps;
  x->st.events = ts.events;
  x->st.tangents = ts.tangents;
  x->st.fev = mbd_sim_nfev(x->sim) - nfev0;
  memcpy(x->st.dt_event, ts.dt_event, sizeof ts.dt_event);
  if ((rc = mbd_section_check(m, d, &info->fail, err)) != MBD_OK) {
    info->outcome = MBD_OUT_STOPPED;
    return rc;
  }
  for (int i = 0; i < x->nv; i++) sv[i] = d->q[m->section.indep[i]];
  info->outcome = MBD_OUT_COMPLETED;
  return MBD_OK;
}

int mbd_gait_exact_jacobian(mbd_gait_exact *x, const double *v, double *sv, double *J,
                            mbd_step_info *info, mbd_err *err)
{
  return mbd_gait_exact_floor(x, v, 0.0, 0.0, sv, J, NULL, info, err);
}

int mbd_gait_exact_floor(mbd_gait_exact *x, const double *v, double hp, double h, double *sv,
                         double *J, mbd_gait_sens *sn, mbd_step_info *info, mbd_err *err)
{
  mbd_step_info inf;
  int rc, nv = x->nv;
  memset(&x->st, 0, sizeof x->st);
  /* a step map's result must not depend on earlier calls */
  mbd_data_forget_choices(x->d);
  mbd_data_forget_choices(x->wa);
  if (!info) info = &inf;
  if ((rc = run_map(x, v, hp, h, sv, info, sn, err)) != MBD_OK) return rc;
  if (sn) {
    for (int i = 0; i < nv; i++) {
      sn->B[i] = x->Y[(size_t)nv * x->nin + x->m->section.indep[i]];
      sn->Bp[i] = x->Y[(size_t)(nv + 1) * x->nin + x->m->section.indep[i]];
    }
    sn->period = info->period;
    sn->length = info->length;
    for (int i = 0; i <= nv + 1; i++)
      if ((i < nv && (!isfinite(sn->B[i]) || !isfinite(sn->Bp[i]))) || !isfinite(sn->dperiod[i]) ||
          !isfinite(sn->dlength[i]))
        return mbd_err_set(err, MBD_ENONFINITE, "exact Jacobian: dS/dh is not finite");
  }
  for (int j = 0; j < nv; j++)
    for (int i = 0; i < nv; i++) J[i + j * nv] = x->Y[(size_t)j * x->nin + x->m->section.indep[i]];
  for (int i = 0; i < nv * nv; i++)
    if (!isfinite(J[i]))
      return mbd_err_set(err, MBD_ENONFINITE, "exact Jacobian: the Jacobian is not finite");
  return MBD_OK;
}

/* ---- over an mbd_gait (its model and options through the accessors) ---- */
static int gait_view(mbd_gait *g, const mbd_model **m, const mbd_gait_opts **o, mbd_err *err)
{
  if (!g) return mbd_err_set(err, MBD_EINVAL, "exact Jacobian: no gait");
  *m = mbd_gait_model(g);
  *o = mbd_gait_options(g);
  return MBD_OK;
}

int mbd_gait_jacobian_exact(mbd_gait *g, const double *v, double *sv, double *J, mbd_err *err)
{
  const mbd_model *m = NULL;
  const mbd_gait_opts *o = NULL;
  int rc;
  double s[MBD_GAIT_MAX_NV];
  if ((rc = gait_view(g, &m, &o, err)) != MBD_OK) return rc;
  mbd_gait_exact *x = mbd_gait_exact_alloc(m, o, err);
  if (!x) return err ? err->code : MBD_ENOMEM;
  memcpy(x->d->p, mbd_gait_data(g)->p, (size_t)m->np * sizeof(double));
  rc = mbd_gait_exact_jacobian(x, v, sv ? sv : s, J, NULL, err);
  mbd_gait_exact_free(x);
  return rc;
}
