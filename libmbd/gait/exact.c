/* libmbd/gait/exact.c — the exact step-to-step Jacobian (see exact.h).
 *
 * Method: internal differentiation.  J = ∂S/∂v is the derivative of the
 * step map *as computed* (the integrator's own steps, projections and event
 * logic), propagated in forward mode for the nv unit directions at once:
 *
 *  1. The map is run once, as mbd_gait_map runs it (same section state, same
 *     mbd_sim_run with the gait's options, same relabelling), with an
 *     observer that records the state after every accepted step, at every
 *     event (before the impact, after the projection onto the active set) and
 *     after it (post-impact, projected).  That run gives S(v).
 *  2. The tangent pass replays the recorded trajectory, linearising every
 *     operation at the recorded states:
 *     - section (mbd_section_state): the initial-value expressions (tape_init,
 *       iterated with tangents), then the implicit-function derivative of the
 *       projection with the independent variables fixed:
 *       δq_dep = −D_dep⁻¹ (D_ind δq_ind), δqd_dep = −D_dep⁻¹ (D_ind δqd_ind +
 *       ∂(D qd)/∂q δq), with the dependent set mbd_project chooses;
 *     - integrator steps: every Runge–Kutta stage with its tangent
 *       (δk = [δqd ; δq̈], δq̈ from mbd_forward_tangent, engine/tangent.c),
 *       RK4 at the fixed step, Dormand–Prince with the very steps the
 *       simulation accepted (step sizes from the recorded times; the size of
 *       the step that holds the event from a replay of the step-size
 *       controller through the recorded states, which reproduces it exactly);
 *     - the projection after every step (mbd_project_active): implicit-function
 *       derivative as above, dependent set chosen at the unprojected state;
 *     - the event: t* is the root of g(q_I(t*)) = 0 on the interpolant of the
 *       step holding it (cubic Hermite for RK4, the 4th-order continuous
 *       extension for dopri5), which is linear in the step's end points and
 *       stages, so δy_I(t*) is the same interpolant of their tangents;
 *       δt* = −δg / ġ with ġ = D · q̇_I(t*), and the state at the event has
 *       δy(t*) = δy_I(t*) + ẏ_I(t*) δt* (the saltation term; with
 *       MBD_EXACT_NO_SALTATION it is left out, for the tests);
 *     - the impact (hybrid.c do_impact): the new foothold anchors
 *       (δanchor = δg_t), the projection onto all the struck and enforced
 *       constraints, eq (6) with the final contact set
 *       (mbd_impact_tangent), the projection onto the new active set;
 *     - the relabelling (a permutation) and the section's independent
 *       variables.
 *  Each recomputed state is compared with the recorded one (stats.mismatch,
 *  rounding level when the replay is faithful).  The replay mirrors hybrid.c
 *  and engine.c in two places that are not public: the rows of do_impact's
 *  landing projection (enforced constraints + normal gaps of the struck) and
 *  the choice of dependent coordinates (complete pivoting at the unprojected
 *  state; mbd_project now keeps the set chosen first in a mode, which for
 *  walkers is the same set — the hip coordinates).  Either diverging shows
 *  as a mismatch above rounding (tests/test_exact.c checks it).
 *
 * Lift-off events inside a step are not differentiated (MBD_EINVAL). */
#include "libmbd/gait/exact.h"

#include <math.h>
#include <string.h>

#include "libmbd/engine/tangent.h"
#include "libmbd/util/alloc.h"

enum { REC_START = 0, REC_STEP, REC_EV0, REC_EV1 };

typedef struct rec {
  int kind, contact, ev_kind;
  double t;
} rec;

#define MAX_STAGE 8

struct mbd_gait_exact {
  const mbd_model *m;
  mbd_gait_opts o;
  int nq, nin, nv;
  unsigned debug;
  mbd_sim *sim;
  mbd_data *d;             /* run state (parameters) */
  mbd_data *wf;            /* stage evaluations of the tangent pass */
  mbd_data *wa, *wb;       /* projections: before / after */
  mbd_data *wr;            /* dopri5 replay */
  mbd_integ *integ;        /* dopri5 replay */
  double hr;               /* dopri5 replay: step size carried between steps */
  mbd_tangent_ws *tw;
  /* the recorded run */
  rec *recs;
  double *pool;            /* per record: nin state + nc active flags */
  size_t nrec, cap, stride;
  int rec_oom;
  /* tangent pass */
  double *Y;               /* nin × nv: tangents of the state */
  double *dY0;             /* 2nq × nv: tangents at the step start */
  double *y0, *y1, *ys, *yI, *ydI;   /* 2nq */
  double *ks[MAX_STAGE], *dks[MAX_STAGE];   /* 2nq, 2nq × nv */
  double *dys, *dyI;       /* 2nq × nv */
  double *din;             /* nin */
  double *dinall, *dqall;  /* nin × nv directions, nq × nv their δq̈ */
  double *tmp;             /* (2nq + nin) (nv + 2) */
  double *qdm, *imp, *gap, *gapd;
  int *rows, *rows2, *dep;
  unsigned char *act, *fixed, *cand;
  mbd_gait_exact_stats st;
};

/* ---- Butcher tableaux (the methods of libmbd/integ) ---- */

typedef struct tableau {
  int s;                   /* stages for y1; the slope at y1 is stage s */
  double a[7][7], b[7];
} tableau;

static const tableau RK4_T = {
  4,
  {{0}, {0.5}, {0, 0.5}, {0, 0, 1.0}},
  {1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0},
};

static const tableau DOPRI_T = {
  6,
  {{0},
   {1.0 / 5.0},
   {3.0 / 40.0, 9.0 / 40.0},
   {44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0},
   {19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0},
   {9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0}},
  {35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0},
};

static const double
  D1 = -12715105075.0 / 11282082432.0, D3 = 87487479700.0 / 32700410799.0,
  D4 = -10690763975.0 / 1880347072.0, D5 = 701980252875.0 / 199316789632.0,
  D6 = -1453857185.0 / 822651844.0, D7 = 69997945.0 / 29380423.0;

static const tableau *method_tableau(const mbd_gait_exact *x)
{
  return x->o.sim.method == MBD_INTEG_DOPRI5 ? &DOPRI_T : &RK4_T;
}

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
  size_t nc = (size_t)m->nc, ncomp = (size_t)m->ncomp;
  x->stride = nin + nc;
  x->Y = mbd_calloc(nin * nv + 1, sizeof(double));
  x->dY0 = mbd_calloc(n2 * nv + 1, sizeof(double));
  x->y0 = mbd_calloc(n2 + 1, sizeof(double));
  x->y1 = mbd_calloc(n2 + 1, sizeof(double));
  x->ys = mbd_calloc(n2 + 1, sizeof(double));
  x->yI = mbd_calloc(n2 + 1, sizeof(double));
  x->ydI = mbd_calloc(n2 + 1, sizeof(double));
  x->dys = mbd_calloc(n2 * nv + 1, sizeof(double));
  x->dyI = mbd_calloc(n2 * nv + 1, sizeof(double));
  x->din = mbd_calloc(nin + 1, sizeof(double));
  x->dinall = mbd_calloc(nin * nv + 1, sizeof(double));
  x->dqall = mbd_calloc((size_t)m->nq * nv + 1, sizeof(double));
  size_t ntmp = (n2 + nin) * (nv + 2), npos2 = 2 * ncomp * ((size_t)m->nq + 1);
  x->tmp = mbd_calloc((ntmp > npos2 ? ntmp : npos2) + 1, sizeof(double));
  x->qdm = mbd_calloc(n2 + 1, sizeof(double));
  x->imp = mbd_calloc(ncomp + 1, sizeof(double));
  x->gap = mbd_calloc(nc + 1, sizeof(double));
  x->gapd = mbd_calloc(nc + 1, sizeof(double));
  x->rows = mbd_calloc(ncomp + 1, sizeof(int));
  x->rows2 = mbd_calloc(ncomp + 1, sizeof(int));
  x->dep = mbd_calloc(ncomp + n2 + 1, sizeof(int));
  x->act = mbd_calloc(nc + 1, 1);
  x->fixed = mbd_calloc(n2 + 1, 1);
  x->cand = mbd_calloc(nc + 1, 1);
  if (!x->Y || !x->dY0 || !x->y0 || !x->y1 || !x->ys || !x->yI || !x->ydI || !x->dys ||
      !x->dyI || !x->din || !x->dinall || !x->dqall || !x->tmp || !x->qdm || !x->imp || !x->gap || !x->gapd || !x->rows ||
      !x->rows2 || !x->dep || !x->act || !x->fixed || !x->cand)
    goto oom;
  for (int i = 0; i < MAX_STAGE; i++) {
    x->ks[i] = mbd_calloc(n2 + 1, sizeof(double));
    x->dks[i] = mbd_calloc(n2 * nv + 1, sizeof(double));
    if (!x->ks[i] || !x->dks[i]) goto oom;
  }
  if (!(x->sim = mbd_sim_alloc(m, &x->o.sim, err))) goto fail;
  if (!(x->d = mbd_data_alloc(m, err)) || !(x->wf = mbd_data_alloc(m, err)) ||
      !(x->wa = mbd_data_alloc(m, err)) || !(x->wb = mbd_data_alloc(m, err)) ||
      !(x->wr = mbd_data_alloc(m, err)))
    goto fail;
  if (!(x->tw = mbd_tangent_ws_alloc(m, err))) goto fail;
  if (x->o.sim.method == MBD_INTEG_DOPRI5) {
    if (!(x->integ = mbd_integ_alloc(MBD_INTEG_DOPRI5, n2, err))) goto fail;
    mbd_integ_set_tol(x->integ, x->o.sim.rtol, x->o.sim.atol);
  }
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
  mbd_data_free(x->wf);
  mbd_data_free(x->wa);
  mbd_data_free(x->wb);
  mbd_data_free(x->wr);
  mbd_integ_free(x->integ);
  mbd_tangent_ws_free(x->tw);
  mbd_free(x->recs);
  mbd_free(x->pool);
  mbd_free(x->Y);
  mbd_free(x->dY0);
  mbd_free(x->y0);
  mbd_free(x->y1);
  mbd_free(x->ys);
  mbd_free(x->yI);
  mbd_free(x->ydI);
  mbd_free(x->dys);
  mbd_free(x->dyI);
  mbd_free(x->din);
  mbd_free(x->dinall);
  mbd_free(x->dqall);
  mbd_free(x->tmp);
  mbd_free(x->qdm);
  mbd_free(x->imp);
  mbd_free(x->gap);
  mbd_free(x->gapd);
  mbd_free(x->rows);
  mbd_free(x->rows2);
  mbd_free(x->dep);
  mbd_free(x->act);
  mbd_free(x->fixed);
  mbd_free(x->cand);
  for (int i = 0; i < MAX_STAGE; i++) {
    mbd_free(x->ks[i]);
    mbd_free(x->dks[i]);
  }
  mbd_free(x);
}

mbd_data *mbd_gait_exact_data(mbd_gait_exact *x) { return x->d; }
void mbd_gait_exact_set_debug(mbd_gait_exact *x, unsigned flags) { x->debug = flags; }
void mbd_gait_exact_get_stats(const mbd_gait_exact *x, mbd_gait_exact_stats *st) { *st = x->st; }

/* ---- recording ---- */

static double *rec_in(const mbd_gait_exact *x, size_t i) { return x->pool + i * x->stride; }

static int push(mbd_gait_exact *x, int kind, const mbd_data *d, int contact, int ev_kind)
{
  const mbd_model *m = x->m;
  if (x->nrec == x->cap) {
    size_t cap = x->cap ? 2 * x->cap : 1024;
    rec *r = mbd_realloc(x->recs, cap * sizeof *r);
    if (!r) return x->rec_oom = 1;
    x->recs = r;
    double *p = mbd_realloc(x->pool, cap * x->stride * sizeof(double));
    if (!p) return x->rec_oom = 1;
    x->pool = p;
    x->cap = cap;
  }
  rec *r = &x->recs[x->nrec];
  r->kind = kind;
  r->contact = contact;
  r->ev_kind = ev_kind;
  r->t = d->t;
  double *s = rec_in(x, x->nrec);
  memcpy(s, d->in, (size_t)m->nin * sizeof(double));
  for (int c = 0; c < m->nc; c++) s[m->nin + c] = d->active[c] ? 1.0 : 0.0;
  x->nrec++;
  return 0;
}

static int observe(void *ctx, const mbd_model *m, const mbd_data *d, const mbd_event *ev)
{
  mbd_gait_exact *x = ctx;
  (void)m;
  int kind = !ev ? REC_STEP : ev->phase ? REC_EV1 : REC_EV0;
  return push(x, kind, d, ev ? ev->contact : -1, ev ? (int)ev->kind : -1);
}

/* a recorded state into w (state, parameters, anchors, active set) */
static void load(const mbd_gait_exact *x, mbd_data *w, size_t i)
{
  const mbd_model *m = x->m;
  const double *s = rec_in(x, i);
  memcpy(w->in, s, (size_t)m->nin * sizeof(double));
  for (int c = 0; c < m->nc; c++) w->active[c] = s[m->nin + c] != 0.0;
  w->t = x->recs[i].t;
  w->dyn_valid = 0;
}

static int rec_active(const mbd_gait_exact *x, size_t i, int c)
{
  return rec_in(x, i)[x->m->nin + c] != 0.0;
}

/* ---- the map (as mbd_gait_map) ---- */

static void relabel_tangent(mbd_gait_exact *x)
{
  const mbd_model *m = x->m;
  const int *sq = m->section.swap_q, *sc = m->section.swap_c;
  int nq = m->nq;
  double *t = x->tmp;
  for (int j = 0; j < x->nv; j++) {
    double *y = x->Y + (size_t)j * x->nin, *a = y + 2 * nq + m->np;
    memcpy(t, y, 2 * (size_t)nq * sizeof(double));
    for (int i = 0; i < nq; i++) {
      y[i] = t[sq[i]];
      y[nq + i] = t[nq + sq[i]];
    }
    memcpy(t, a, (size_t)m->nc * sizeof(double));
    for (int c = 0; c < m->nc; c++) a[c] = t[sc[c]];
  }
}

static int run_map(mbd_gait_exact *x, const double *v, double *sv, mbd_step_info *info,
                   mbd_err *err)
{
  const mbd_model *m = x->m;
  mbd_data *d = x->d;
  mbd_sim_result r;
  int rc, k = x->o.map_steps;
  memset(info, 0, sizeof *info);
  info->fail = -1;
  x->nrec = 0;
  x->rec_oom = 0;
  mbd_sim_set_observer(x->sim, observe, x);
  if ((rc = mbd_section_state(m, d, x->nv, m->section.indep, v, err)) != MBD_OK) return rc;
  for (int i = 0; i < k; i++) {
    int expect = m->section.after;
    if (k % 2 == 0 && i % 2 == 1) expect = m->section.swap_c[expect];
    if (push(x, REC_START, d, -1, -1))
      return mbd_err_set(err, MBD_ENOMEM, "exact Jacobian: out of memory recording the step");
    rc = mbd_sim_run(x->sim, d, 1, INFINITY, &r, err);
    if (x->rec_oom)
      return mbd_err_set(err, MBD_ENOMEM, "exact Jacobian: out of memory recording the step");
    if (rc != MBD_OK) return rc;
    if (r.outcome != MBD_OUT_COMPLETED) {
      info->outcome = r.outcome;
      info->fail = r.fail;
      info->t_fail = r.t;
      const char *name = mbd_outcome_name(r.outcome);
      if (r.outcome == MBD_OUT_FAIL && r.fail >= 0) name = m->fail_names[r.fail];
      return mbd_err_set(err, MBD_ENOCONV,
                         "exact Jacobian: the step does not complete (%s at t = %.6g)", name,
                         r.t);
    }
    if (r.last.contact != expect) {
      info->outcome = MBD_OUT_STOPPED;
      info->fail = r.last.contact;
      info->t_fail = r.t;
      return mbd_err_set(err, MBD_ENOCONV,
                         "step %d ended with an impact of '%s', not of the section contact '%s'",
                         i + 1, m->contacts[r.last.contact].name, m->contacts[expect].name);
    }
    info->period += r.last.period;
    info->length += r.last.step_length;
    if (k % 2 == 1) mbd_section_relabel(m, d);
    d->t = 0.0;
  }
  if ((rc = mbd_section_check(m, d, &info->fail, err)) != MBD_OK) {
    info->outcome = MBD_OUT_STOPPED;
    return rc;
  }
  for (int i = 0; i < x->nv; i++) sv[i] = d->q[m->section.indep[i]];
  info->outcome = MBD_OUT_COMPLETED;
  return MBD_OK;
}

/* ---- tangent pieces ---- */

static void note_mismatch(mbd_gait_exact *x, const double *a, const double *b, int n)
{
  for (int i = 0; i < n; i++) {
    double e = fabs(a[i] - b[i]) / fmax(1.0, fabs(b[i]));
    if (!(e <= x->st.mismatch)) x->st.mismatch = isfinite(e) ? e : INFINITY;
  }
}

/* Tangent through mbd_project_active: pre holds the state before (its q
 * chooses the dependent coordinates), post the projected state. */
static int active_proj_tangent(mbd_gait_exact *x, mbd_data *pre, mbd_data *post, mbd_err *err)
{
  const mbd_model *m = x->m;
  int n = mbd_active_rows(m, post, x->rows), rc;
  if (n == 0) return MBD_OK;
  if ((rc = mbd_project_choose(m, pre, x->tw, n, x->rows, NULL, x->dep, err)) != MBD_OK) return rc;
  if ((rc = mbd_project_tangent_q(m, post, x->tw, n, x->rows, x->dep, x->nv, x->Y,
                                  (size_t)x->nin, err)) != MBD_OK)
    return rc;
  if ((rc = mbd_project_choose(m, post, x->tw, n, x->rows, NULL, x->dep, err)) != MBD_OK) return rc;
  return mbd_project_tangent_qd(m, post, x->tw, n, x->rows, x->dep, x->nv, x->Y,
                                (size_t)x->nin, err);
}

/* k = f(ys) at the mode of x->wf and dk_j = f'(ys) (dys_j, anchors of Y_j). */
static int slope_tangent(mbd_gait_exact *x, const double *ys, const double *dys, double *k,
                         double *dk, mbd_err *err)
{
  const mbd_model *m = x->m;
  int nq = x->nq, n2 = 2 * nq, rc;
  mbd_data *w = x->wf;
  memcpy(w->in, ys, (size_t)n2 * sizeof(double));
  if ((rc = mbd_forward(m, w, err)) != MBD_OK) return rc;
  memcpy(k, ys + nq, (size_t)nq * sizeof(double));
  memcpy(k + nq, w->qdd, (size_t)nq * sizeof(double));
  x->st.fev++;
  /* the directions: (dys_j, δp = 0, δanchor of Y_j) */
  for (int j = 0; j < x->nv; j++) {
    double *dj = x->dinall + (size_t)j * x->nin;
    memcpy(dj, x->Y + (size_t)j * x->nin, (size_t)x->nin * sizeof(double));
    memcpy(dj, dys + (size_t)j * n2, (size_t)n2 * sizeof(double));
  }
  if ((rc = mbd_forward_tangents(m, w, x->tw, x->nv, x->dinall, (size_t)x->nin, x->dqall,
                                 (size_t)nq, NULL, 0, err)) != MBD_OK)
    return rc;
  for (int j = 0; j < x->nv; j++) {
    double *dkj = dk + (size_t)j * n2;
    memcpy(dkj, dys + (size_t)j * n2 + nq, (size_t)nq * sizeof(double));
    memcpy(dkj + nq, x->dqall + (size_t)j * nq, (size_t)nq * sizeof(double));
  }
  x->st.tangents += x->nv;
  return MBD_OK;
}

/* One Runge–Kutta step of size h from x->y0 whose tangents are the first 2nq
 * entries of each Y_j (copied to dY0); Y_j then holds the tangents of the
 * unprojected end x->y1.  end_slope: also ks[s] = f(y1) and its tangents. */
static int step_tangent(mbd_gait_exact *x, double h, int end_slope, mbd_err *err)
{
  const tableau *T = method_tableau(x);
  int n2 = 2 * x->nq, nv = x->nv, rc;
  for (int j = 0; j < nv; j++)
    memcpy(x->dY0 + (size_t)j * n2, x->Y + (size_t)j * x->nin, (size_t)n2 * sizeof(double));
  for (int s = 0; s < T->s; s++) {
    for (int i = 0; i < n2; i++) {
      double acc = 0.0;
      for (int r = 0; r < s; r++)
        if (T->a[s][r] != 0.0) acc += T->a[s][r] * x->ks[r][i];
      x->ys[i] = x->y0[i] + h * acc;
    }
    for (int j = 0; j < nv; j++)
      for (int i = 0; i < n2; i++) {
        double acc = 0.0;
        for (int r = 0; r < s; r++)
          if (T->a[s][r] != 0.0) acc += T->a[s][r] * x->dks[r][(size_t)j * n2 + i];
        x->dys[(size_t)j * n2 + i] = x->dY0[(size_t)j * n2 + i] + h * acc;
      }
    if ((rc = slope_tangent(x, x->ys, x->dys, x->ks[s], x->dks[s], err)) != MBD_OK) return rc;
  }
  for (int i = 0; i < n2; i++) {
    double acc = 0.0;
    for (int r = 0; r < T->s; r++)
      if (T->b[r] != 0.0) acc += T->b[r] * x->ks[r][i];
    x->y1[i] = x->y0[i] + h * acc;
  }
  for (int j = 0; j < nv; j++) {
    double *y = x->Y + (size_t)j * x->nin;
    for (int i = 0; i < n2; i++) {
      double acc = 0.0;
      for (int r = 0; r < T->s; r++)
        if (T->b[r] != 0.0) acc += T->b[r] * x->dks[r][(size_t)j * n2 + i];
      y[i] = x->dY0[(size_t)j * n2 + i] + h * acc;
      x->dys[(size_t)j * n2 + i] = y[i];
    }
  }
  x->st.steps++;
  if (end_slope) return slope_tangent(x, x->y1, x->dys, x->ks[T->s], x->dks[T->s], err);
  return MBD_OK;
}

/* The step's interpolant at θ (h = t1 − t0): value and time derivative, from
 * the start y0, the slopes k (stride ks between vectors of one set) and the
 * end y1.  Linear in (y0, k, y1): called with tangents as well. */
static void interp_lin(const mbd_gait_exact *x, double h, double th, const double *y0,
                       double *const *k, size_t koff, const double *y1, double *out,
                       double *outdot)
{
  int n2 = 2 * x->nq;
  if (x->o.sim.method == MBD_INTEG_RK4) {
    double u = 1.0 - th;
    double h00 = (1.0 + 2.0 * th) * u * u, h10 = th * u * u * h;
    double h01 = th * th * (3.0 - 2.0 * th), h11 = -th * th * u * h;
    double d00 = 6.0 * th * th - 6.0 * th, d10 = (3.0 * th * th - 4.0 * th + 1.0) * h;
    double d01 = -d00, d11 = (3.0 * th * th - 2.0 * th) * h;
    const double *k0 = k[0] + koff, *k1 = k[4] + koff;
    for (int i = 0; i < n2; i++) {
      out[i] = h00 * y0[i] + h10 * k0[i] + h01 * y1[i] + h11 * k1[i];
      outdot[i] = (d00 * y0[i] + d10 * k0[i] + d01 * y1[i] + d11 * k1[i]) / h;
    }
  } else {
    double t1 = 1.0 - th;
    const double *k1 = k[0] + koff, *k3 = k[2] + koff, *k4 = k[3] + koff, *k5 = k[4] + koff;
    const double *k6 = k[5] + koff, *k7 = k[6] + koff;
    for (int i = 0; i < n2; i++) {
      double r1 = y0[i], r2 = y1[i] - y0[i], r3 = h * k1[i] - r2;
      double r4 = r2 - h * k7[i] - r3;
      double r5 = h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
      double C = r4 + t1 * r5, dC = -r5;
      double B = r3 + th * C, dB = C + th * dC;
      double A = r2 + t1 * B, dA = -B + t1 * dB;
      out[i] = r1 + th * A;
      outdot[i] = (A + th * dA) / h;
    }
  }
}

/* dopri5: replay the simulation's integrator from recorded state `cur`, so
 * that its step-size controller goes through the same states; returns the
 * step taken in [*t0, *t1]. */
static int replay_ode(void *ctx, double t, const double *y, double *dydt, mbd_err *err)
{
  mbd_gait_exact *x = ctx;
  int nq = x->nq, rc;
  memcpy(x->wr->in, y, 2 * (size_t)nq * sizeof(double));
  x->wr->t = t;
  if ((rc = mbd_forward(x->m, x->wr, err)) != MBD_OK) return rc;
  memcpy(dydt, y + nq, (size_t)nq * sizeof(double));
  memcpy(dydt + nq, x->wr->qdd, (size_t)nq * sizeof(double));
  return MBD_OK;
}

static int replay_step(mbd_gait_exact *x, size_t cur, double *t0, double *t1, mbd_err *err)
{
  int nq = x->nq, rc;
  double *y = x->tmp, *dy = x->tmp + 2 * nq;
  load(x, x->wr, cur);
  if ((rc = mbd_forward(x->m, x->wr, err)) != MBD_OK) return rc;
  memcpy(y, x->wr->in, 2 * (size_t)nq * sizeof(double));
  memcpy(dy, x->wr->qd, (size_t)nq * sizeof(double));
  memcpy(dy + nq, x->wr->qdd, (size_t)nq * sizeof(double));
  double t = x->recs[cur].t;
  mbd_integ_set_slope(x->integ, t, y, dy);
  if ((rc = mbd_integ_step(x->integ, replay_ode, x, &t, y, &x->hr, 1e300, err)) != MBD_OK)
    return rc;
  mbd_integ_last_step(x->integ, t0, t1);
  return MBD_OK;
}

/* Section state: tape_init iterated with tangents, then the projection with
 * the independent variables fixed. */
static int section_tangent(mbd_gait_exact *x, const double *v, mbd_err *err)
{
  const mbd_model *m = x->m;
  int nq = x->nq, n2 = 2 * nq, nv = x->nv, nin = x->nin, rc;
  const int *idx = m->section.indep;
  mbd_data *wa = x->wa, *wb = x->wb;
  double *out = x->tmp, *dT = x->tmp + n2;   /* 2nq, 2nq × nv */
  wa->t = 0.0;
  memset(wa->q, 0, (size_t)n2 * sizeof(double));
  memcpy(wa->p, x->d->p, (size_t)m->np * sizeof(double));
  memset(wa->anchor, 0, (size_t)m->nc * sizeof(double));
  memcpy(wa->active, m->init_active, (size_t)m->nc);
  wa->dyn_valid = 0;
  for (int i = 0; i < nv; i++) wa->q[idx[i]] = v[i];
  memset(x->Y, 0, (size_t)nin * nv * sizeof(double));
  for (int j = 0; j < nv; j++) x->Y[(size_t)j * nin + idx[j]] = 1.0;
  for (int pass = 0; pass <= n2 + 2; pass++) {
    int same = 1;
    for (int j = 0; j < nv; j++) {
      double *dj = dT + (size_t)j * n2;
      mbd_tape_eval_tangent(m->tape_init, wa->in, x->Y + (size_t)j * nin, out, dj, wa->work);
      for (int i = 0; i < nv; i++) {
        out[idx[i]] = v[i];
        dj[idx[i]] = i == j ? 1.0 : 0.0;
      }
    }
    if (memcmp(out, wa->q, (size_t)n2 * sizeof(double))) same = 0;
    memcpy(wa->q, out, (size_t)n2 * sizeof(double));
    for (int j = 0; j < nv; j++) {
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
      for (int k = 0; k < mc->ncomp; k++) x->rows[np_++] = x->rows2[nvel++] = mc->comp0 + k;
    else if (m->init_touching[c])
      x->rows[np_++] = mc->comp0;
  }
  load(x, wb, 0);
  note_mismatch(x, wa->p, wb->p, m->np);
  if (np_ > 0) {
    if ((rc = mbd_project_choose(m, wa, x->tw, np_, x->rows, fixed, x->dep, err)) != MBD_OK) return rc;
    if ((rc = mbd_project_tangent_q(m, wb, x->tw, np_, x->rows, x->dep, nv, x->Y, (size_t)nin,
                                    err)) != MBD_OK)
      return rc;
  }
  if (nvel > 0) {
    if ((rc = mbd_project_choose(m, wb, x->tw, nvel, x->rows2, fixed + nq, x->dep, err)) != MBD_OK)
      return rc;
    if ((rc = mbd_project_tangent_qd(m, wb, x->tw, nvel, x->rows2, x->dep, nv, x->Y, (size_t)nin,
                                     err)) != MBD_OK)
      return rc;
  }
  return MBD_OK;
}

/* The event at record ie (before the impact) at the end of the step from
 * record cur: interpolant, event time, saltation, projection. */
static int event_tangent(mbd_gait_exact *x, size_t cur, size_t ie, double hs, double ht,
                         mbd_err *err)
{
  const mbd_model *m = x->m;
  int nq = x->nq, n2 = 2 * nq, nv = x->nv, nin = x->nin, rc;
  const tableau *T = method_tableau(x);
  int c = x->recs[ie].contact, k0 = m->contacts[c].comp0;
  double tstar = x->recs[ie].t, t0 = x->recs[cur].t;
  if ((rc = step_tangent(x, hs, 1, err)) != MBD_OK) return rc;
  (void)T;
  double th = (tstar - t0) / ht;
  interp_lin(x, ht, th, x->y0, x->ks, 0, x->y1, x->yI, x->ydI);
  for (int j = 0; j < nv; j++)
    interp_lin(x, ht, th, x->dY0 + (size_t)j * n2, x->dks, (size_t)j * n2,
               x->Y + (size_t)j * nin, x->dyI + (size_t)j * n2, x->tmp);
  /* the gap on the interpolant: δt* = −δg / ġ */
  mbd_data *wa = x->wa;
  load(x, wa, cur);
  memcpy(wa->in, x->yI, (size_t)n2 * sizeof(double));
  wa->t = tstar;
  mbd_positions(m, wa);
  const double *Dn = wa->pos + m->ncomp + (size_t)k0 * nq;
  double gdot = 0.0;
  for (int i = 0; i < nq; i++) gdot += Dn[i] * x->ydI[i];
  if (!(fabs(gdot) > 0.0))
    return mbd_err_set(err, MBD_ESINGULAR,
                       "exact Jacobian: the gap of '%s' is tangent to zero at t = %.9g (grazing "
                       "impact: S is not differentiable)", m->contacts[c].name, tstar);
  for (int j = 0; j < nv; j++) {
    double *y = x->Y + (size_t)j * nin, *dyI = x->dyI + (size_t)j * n2;
    memcpy(y, dyI, (size_t)n2 * sizeof(double));
    mbd_tape_eval_tangent(m->tape_pos, wa->in, y, x->tmp, x->tmp + m->ncomp * (nq + 1), wa->work);
    double dg = x->tmp[m->ncomp * (nq + 1) + k0];
    double dts = -dg / gdot;
    if (j < 8 && x->st.events == 0) x->st.dt_event[j] = dts;
    if (!(x->debug & MBD_EXACT_NO_SALTATION))
      for (int i = 0; i < n2; i++) y[i] += x->ydI[i] * dts;
  }
  /* the projection onto the enforced constraints at the event */
  load(x, x->wb, ie);
  if ((rc = active_proj_tangent(x, wa, x->wb, err)) != MBD_OK) return rc;
  if ((rc = mbd_project_active(m, wa, err)) != MBD_OK) return rc;
  note_mismatch(x, wa->in, x->wb->in, n2);
  return MBD_OK;
}

/* The impact between records ie (before) and i1 (after), as do_impact. */
static int impact_tangent(mbd_gait_exact *x, size_t ie, size_t i1, mbd_err *err)
{
  const mbd_model *m = x->m;
  int nq = x->nq, nv = x->nv, nin = x->nin, rc;
  int c = x->recs[ie].contact;
  mbd_data *wa = x->wa;
  load(x, wa, ie);
  /* the candidates: enforced, struck, and what strikes with it */
  mbd_positions(m, wa);
  for (int k = 0; k < m->nc; k++) {
    int q0 = m->contacts[k].comp0;
    const double *D = wa->pos + m->ncomp + (size_t)q0 * nq;
    double r = 0.0;
    for (int j = 0; j < nq; j++) r += D[j] * wa->qd[j];
    x->gap[k] = wa->pos[q0];
    x->gapd[k] = r;
  }
  mbd_aux(m, wa);
  for (int k = 0; k < m->nc; k++) {
    int holds;
    x->cand[k] = wa->active[k] || k == c;
    if (x->cand[k] || !(fabs(x->gap[k]) <= 1e-10) || !(x->gapd[k] < 0.0)) continue;
    if ((rc = mbd_guard(m, wa, k, &holds, err)) != MBD_OK) return rc;
    if (!holds) continue;
    x->cand[k] = 1;
  }
  /* new footholds: anchor += g_t, so δanchor += δg_t */
  for (int j = 0; j < nv; j++) {
    double *y = x->Y + (size_t)j * nin, *dpos = x->tmp + m->ncomp * (nq + 1);
    mbd_tape_eval_tangent(m->tape_pos, wa->in, y, x->tmp, dpos, wa->work);
    for (int k = 0; k < m->nc; k++)
      if (x->cand[k] && !wa->active[k] && m->contacts[k].ncomp >= 2)
        y[2 * nq + m->np + k] += dpos[m->contacts[k].comp0 + 1];
  }
  for (int k = 0; k < m->nc; k++)
    if (x->cand[k] && !wa->active[k]) mbd_anchor_contact(m, wa, k);
  /* land exactly on the constraints (positions only): the enforced ones and
   * the gaps of the struck (their rolling functions are zero by the anchors) */
  int n = 0;
  for (int k = 0; k < m->nc; k++) {
    if (wa->active[k])
      for (int j = 0; j < m->contacts[k].ncomp; j++) x->rows[n++] = m->contacts[k].comp0 + j;
    else if (x->cand[k])
      x->rows[n++] = m->contacts[k].comp0;
  }
  if ((rc = mbd_project_choose(m, wa, x->tw, n, x->rows, NULL, x->dep, err)) != MBD_OK) return rc;
  if ((rc = mbd_project(m, wa, n, x->rows, 0, NULL, NULL, err)) != MBD_OK) return rc;
  if ((rc = mbd_project_tangent_q(m, wa, x->tw, n, x->rows, x->dep, nv, x->Y, (size_t)nin, err)) !=
      MBD_OK)
    return rc;
  /* eq (6) with the final contact set, plus the latches (liftoff="hold")
   * that took the impact and opened after it with their release contact */
  if (rec_active(x, i1, c)) {
    int nf = 0;
    for (int k = 0; k < m->nc; k++) {
      int r = m->contacts[k].release_with;
      int latch = m->contacts[k].liftoff == MBD_LIFTOFF_HOLD && wa->active[k] && r >= 0 &&
                  wa->active[r] && !rec_active(x, i1, r);
      if (rec_active(x, i1, k) || latch)
        for (int j = 0; j < m->contacts[k].ncomp; j++) x->rows2[nf++] = m->contacts[k].comp0 + j;
    }
    memcpy(x->qdm, wa->qd, (size_t)nq * sizeof(double));
    if ((rc = mbd_impact(m, wa, nf, x->rows2, x->imp, err)) != MBD_OK) return rc;
    for (int j = 0; j < nv; j++) {
      double *y = x->Y + (size_t)j * nin;
      if ((rc = mbd_impact_tangent(m, wa, x->tw, nf, x->rows2, x->qdm, x->imp, y, x->tmp, NULL,
                                   err)) != MBD_OK)
        return rc;
      memcpy(y + nq, x->tmp, (size_t)nq * sizeof(double));
    }
    for (int k = 0; k < m->nc; k++) wa->active[k] = (unsigned char)rec_active(x, i1, k);
  }
  /* the projection onto the new active set */
  load(x, x->wb, i1);
  if ((rc = active_proj_tangent(x, wa, x->wb, err)) != MBD_OK) return rc;
  if ((rc = mbd_project_active(m, wa, err)) != MBD_OK) return rc;
  note_mismatch(x, wa->in, x->wb->in, x->nin);
  x->st.events++;
  return MBD_OK;
}

static int tangent_pass(mbd_gait_exact *x, const double *v, mbd_err *err)
{
  const mbd_model *m = x->m;
  int nq = x->nq, n2 = 2 * nq, rc, k = x->o.map_steps;
  int dopri = x->o.sim.method == MBD_INTEG_DOPRI5;
  size_t i = 0;
  if ((rc = section_tangent(x, v, err)) != MBD_OK) return rc;
  for (int seg = 0; seg < k; seg++) {
    if (i + 1 >= x->nrec || x->recs[i].kind != REC_START || x->recs[i + 1].kind != REC_STEP)
      return mbd_err_set(err, MBD_EINVAL, "exact Jacobian: unexpected record sequence");
    /* mbd_sim_run starts with a projection onto the active set */
    load(x, x->wa, i);
    load(x, x->wb, i + 1);
    if ((rc = active_proj_tangent(x, x->wa, x->wb, err)) != MBD_OK) return rc;
    size_t cur = i + 1;
    if (dopri) {
      mbd_integ_reset(x->integ);
      x->hr = x->o.sim.dt;
    }
    for (i = cur + 1; i < x->nrec && x->recs[i].kind != REC_START;) {
      const rec *r = &x->recs[i];
      double t0 = x->recs[cur].t, hs, ht, a, b;
      load(x, x->wf, cur);
      memcpy(x->y0, rec_in(x, cur), (size_t)n2 * sizeof(double));
      if (r->kind == REC_STEP) {
        if (dopri) {
          if ((rc = replay_step(x, cur, &a, &b, err)) != MBD_OK) return rc;
          if (fabs(b - r->t) > 1e-12 * fmax(1.0, fabs(r->t)))
            return mbd_err_set(err, MBD_EINVAL,
                               "exact Jacobian: the replayed step ends at t = %.17g, the "
                               "simulation's at %.17g", b, r->t);
          hs = r->t - t0;
        } else {
          hs = x->o.sim.dt;
        }
        if ((rc = step_tangent(x, hs, 0, err)) != MBD_OK) return rc;
        load(x, x->wa, cur);
        memcpy(x->wa->in, x->y1, (size_t)n2 * sizeof(double));
        load(x, x->wb, i);
        if ((rc = active_proj_tangent(x, x->wa, x->wb, err)) != MBD_OK) return rc;
        if ((rc = mbd_project_active(m, x->wa, err)) != MBD_OK) return rc;
        note_mismatch(x, x->wa->in, x->wb->in, n2);
        cur = i++;
      } else if (r->kind == REC_EV0) {
        if (r->ev_kind != MBD_EV_IMPACT)
          return mbd_err_set(err, MBD_EINVAL,
                             "exact Jacobian: a %s event at t = %.9g is not differentiated "
                             "(only impacts are)", r->ev_kind == MBD_EV_LIFTOFF ? "lift-off" : "fail",
                             r->t);
        if (i + 1 >= x->nrec || x->recs[i + 1].kind != REC_EV1)
          return mbd_err_set(err, MBD_EINVAL, "exact Jacobian: unexpected record sequence");
        if (dopri) {
          if ((rc = replay_step(x, cur, &a, &b, err)) != MBD_OK) return rc;
          hs = ht = b - a;
        } else {
          hs = x->o.sim.dt;
          ht = (t0 + hs) - t0;
        }
        if ((rc = event_tangent(x, cur, i, hs, ht, err)) != MBD_OK) return rc;
        if ((rc = impact_tangent(x, i, i + 1, err)) != MBD_OK) return rc;
        if (dopri) mbd_integ_reset(x->integ);
        cur = i + 1;
        i += 2;
      } else {
        return mbd_err_set(err, MBD_EINVAL, "exact Jacobian: unexpected record sequence");
      }
    }
    if (k % 2 == 1) relabel_tangent(x);
  }
  return MBD_OK;
}

int mbd_gait_exact_jacobian(mbd_gait_exact *x, const double *v, double *sv, double *J,
                            mbd_step_info *info, mbd_err *err)
{
  mbd_step_info inf;
  int rc, nv = x->nv;
  memset(&x->st, 0, sizeof x->st);
  mbd_data *all[] = {x->d, x->wf, x->wa, x->wb, x->wr};
  for (size_t k = 0; k < sizeof all / sizeof all[0]; k++) mbd_data_forget_choices(all[k]);
  if ((rc = run_map(x, v, sv, info ? info : &inf, err)) != MBD_OK) return rc;
  if ((rc = tangent_pass(x, v, err)) != MBD_OK) {
    mbd_err_prefix(err, "exact Jacobian: ");
    return rc;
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
