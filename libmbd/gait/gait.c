/* libmbd/gait/gait.c — Poincaré map, Jacobian, eigenvalues, Newton. */
#include "libmbd/gait/gait.h"
#include "libmbd/gait/exact.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "libmbd/util/alloc.h"
#include "libmbd/util/dense.h"

struct mbd_gait {
  const mbd_model *m;
  mbd_gait_opts o;
  mbd_sim *sim;
  mbd_data *d;
  mbd_data *dc;            /* the section's completion of S(v) (the section check) */
  unsigned char *held;     /* 2 nq: how the completion holds each variable */
  int nv;
  mbd_gait_exact *exact;   /* the exact Jacobian's buffers (lazily) */
  long n_maps, n_jacs;     /* mbd_gait_counts */
};

const char *mbd_jac_name(mbd_jac_kind k)
{
  switch (k) {
  case MBD_JAC_EXACT: return "exact";
  case MBD_JAC_FORWARD: return "forward";
  case MBD_JAC_CENTRAL: return "central";
  }
  return "?";
}

void mbd_gait_opts_default(mbd_gait_opts *o)
{
  memset(o, 0, sizeof *o);
  mbd_sim_opts_default(&o->sim);
  o->map_steps = 1;
  o->jac = MBD_JAC_EXACT;
  o->max_iter = 30;
  o->tol = 1e-12;
  o->fp_tol = 1e-8;
}

mbd_gait *mbd_gait_alloc(const mbd_model *m, const mbd_gait_opts *o, mbd_err *err)
{
  mbd_gait *g;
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
  g = mbd_calloc(1, sizeof *g);
  if (!g) {
    mbd_err_set(err, MBD_ENOMEM, "out of memory");
    return NULL;
  }
  g->m = m;
  if (o) g->o = *o;
  else mbd_gait_opts_default(&g->o);
  if (g->o.map_steps < 1) g->o.map_steps = 1;
  if (g->o.max_iter < 1) g->o.max_iter = 30;
  if (!(g->o.tol > 0.0)) g->o.tol = 1e-12;
  if (!(g->o.fp_tol > 0.0)) g->o.fp_tol = 1e-8;
  g->nv = m->section.n_indep;
  if (!(g->sim = mbd_sim_alloc(m, &g->o.sim, err)) || !(g->d = mbd_data_alloc(m, err)) ||
      !(g->dc = mbd_data_alloc(m, err)) || !(g->held = mbd_calloc(2 * (size_t)m->nq + 1, 1))) {
    if (!g->held && g->dc) mbd_err_set(err, MBD_ENOMEM, "out of memory");
    mbd_gait_free(g);
    return NULL;
  }
  return g;
}

void mbd_gait_free(mbd_gait *g)
{
  if (!g) return;
  mbd_sim_free(g->sim);
  mbd_data_free(g->d);
  mbd_data_free(g->dc);
  mbd_free(g->held);
  mbd_gait_exact_free(g->exact);
  mbd_free(g);
}

int mbd_gait_nv(const mbd_gait *g) { return g->nv; }
void mbd_gait_counts(const mbd_gait *g, long *maps, long *jacobians)
{
  if (maps) *maps = g->n_maps;
  if (jacobians) *jacobians = g->n_jacs;
}
const mbd_model *mbd_gait_model(const mbd_gait *g) { return g->m; }
const mbd_gait_opts *mbd_gait_options(const mbd_gait *g) { return &g->o; }
mbd_data *mbd_gait_data(mbd_gait *g) { return g->d; }

double mbd_gait_fd_step(const mbd_gait *g, const double *v, int j)
{
  /* S is smooth to rounding (~1e-14): forward differences balance that
   * against truncation at ~sqrt(eps), central ones at ~eps^(1/3). */
  double base = g->o.fd_step > 0.0 ? g->o.fd_step : (g->o.jac == MBD_JAC_CENTRAL ? 1e-5 : 1e-7);
  /* (the exact Jacobian's fallback uses the forward step) */
  return base * fmax(1.0, fabs(v[j]));
}

int mbd_gait_initial_v(mbd_gait *g, double *v, mbd_err *err)
{
  int rc = mbd_initial_state(g->m, g->d, err);
  if (rc != MBD_OK) return rc;
  for (int i = 0; i < g->nv; i++) v[i] = g->d->q[g->m->section.indep[i]];
  return MBD_OK;
}

int mbd_gait_step_end(const mbd_model *m, int k, int i, const mbd_sim_result *r, mbd_step_info *info,
                      mbd_err *err)
{
  int expect = m->section.after;
  if (k % 2 == 0 && i % 2 == 1) expect = m->section.swap_c[expect];
  if (r->outcome != MBD_OUT_COMPLETED) {
    info->outcome = r->outcome;
    info->fail = r->fail;
    info->t_fail = r->t;
    return 1;
  }
  if (r->last.contact != expect) {
    info->outcome = MBD_OUT_STOPPED;
    info->fail = r->last.contact;
    info->t_fail = r->t;
    return mbd_err_set(err, MBD_ENOCONV,
                       "step %d ended with an impact of '%s', not of the section contact '%s'", i + 1,
                       m->contacts[r->last.contact].name, m->contacts[expect].name);
  }
  info->period += r->last.period;
  info->length += r->last.step_length;
  return MBD_OK;
}

/* The section check: the state d after the step against the completion of
 * its own independent variables sv at the same footholds, over the variables
 * the completion does not hold (neither independent nor solved from a
 * constraint: they are their <coordinate> values whatever v is), into
 * info->section_*.  Those solved from the constraints follow from v and the
 * contact state, which mbd_section_check has compared (a wheel's symmetric
 * spokes may be touched by another one than <initial> names:
 * models/rimless.xml).  A cyclic coordinate (the position along the slope of
 * a walker whose rolling is on the velocities) is carried from d by the
 * completion. */
static int section_compare(mbd_gait *g, mbd_data *d, const double *sv, mbd_step_info *info, mbd_err *err)
{
  const mbd_model *m = g->m;
  int rc;
  info->section_var = -1;
  info->section_diff = info->section_after = info->section_completed = 0.0;
  mbd_data *c = g->dc;
  memcpy(c->p, d->p, (size_t)m->np * sizeof(double));
  if ((rc = mbd_section_complete(m, c, g->nv, m->section.indep, sv, d, err)) != MBD_OK ||
      (rc = mbd_section_roles(m, c, g->held, err)) != MBD_OK)
    return rc;
  for (int i = 0; i < 2 * m->nq; i++) {
    if (g->held[i] != MBD_HELD_INITIAL) continue;   /* MBD_HELD_CYCLIC: carried */
    double e = fabs(d->q[i] - c->q[i]) / fmax(1.0, fabs(c->q[i]));
    if (!(e <= info->section_diff)) {
      info->section_diff = isnan(e) ? INFINITY : e;
      info->section_var = i;
      info->section_after = d->q[i];
      info->section_completed = c->q[i];
    }
  }
  return MBD_OK;
}

/* the end of a map whose steps completed, d after them */
static int map_tail(mbd_gait *g, mbd_data *d, double *sv, mbd_step_info *info, mbd_err *err)
{
  const mbd_model *m = g->m;
  int rc;
  /* the step must end in the contact state the section is defined with;
   * otherwise S(v) would silently impose the wrong constraints */
  if ((rc = mbd_section_check(m, d, &info->fail, err)) != MBD_OK) {
    info->outcome = MBD_OUT_STOPPED;
    return rc;
  }
  for (int i = 0; i < g->nv; i++) sv[i] = d->q[m->section.indep[i]];
  info->outcome = MBD_OUT_COMPLETED;
  return section_compare(g, d, sv, info, err);
}

int mbd_gait_map(mbd_gait *g, const double *v, double *sv, mbd_step_info *info, mbd_err *err)
{
  return mbd_gait_map_floor(g, v, 0.0, 0.0, sv, info, err);
}

int mbd_gait_map_floor(mbd_gait *g, const double *v, double hp, double h, double *sv,
                       mbd_step_info *info, mbd_err *err)
{
  const mbd_model *m = g->m;
  mbd_data *d = g->d;
  mbd_sim_result r;
  int rc, k = g->o.map_steps;
  memset(info, 0, sizeof *info);
  info->fail = -1;
  info->section_var = -1;
  g->n_maps++;
  mbd_data_forget_choices(d);   /* S(v) depends on v alone */
  rc = mbd_section_state_floor(m, d, g->nv, m->section.indep, v, -hp, err);
  if (rc != MBD_OK) return rc;
  /* the floor the next foothold meets */
  if ((rc = mbd_floor_ahead(m, d, h, err)) != MBD_OK) return rc;
  for (int i = 0; i < k; i++) {
    rc = mbd_sim_run(g->sim, d, 1, INFINITY, &r, err);
    if (rc != MBD_OK) return rc;
    if ((rc = mbd_gait_step_end(m, k, i, &r, info, err)) != MBD_OK) return rc > 0 ? MBD_OK : rc;
    /* a contact that slid through the section's impact and slides on: the
     * section state (every contact sticking) cannot hold it */
    for (int c = 0; i == k - 1 && c < m->nc; c++)
      if (d->active[c] && d->slide[c]) {
        info->outcome = MBD_OUT_SLIP;
        info->fail = c;
        info->t_fail = d->t;
        return mbd_err_set(err, MBD_EDOMAIN,
                           "the gait slides across the section: contact '%s' slides on after the "
                           "impact that ends the step (slide=\"coulomb\"), and the section state has "
                           "every contact sticking: no step map here", m->contacts[c].name);
      }
    if (k % 2 == 1) mbd_section_relabel(m, d);
    /* the next step starts at time 0 from the new foothold */
    d->t = 0.0;
  }
  return map_tail(g, d, sv, info, err);
}

int mbd_gait__map_end(mbd_gait *g, mbd_data *d, const mbd_sim_result *r, double *sv, mbd_step_info *info,
                      mbd_err *err)
{
  const mbd_model *m = g->m;
  int rc;
  memset(info, 0, sizeof *info);
  info->fail = -1;
  info->section_var = -1;
  if (g->o.map_steps != 1) return mbd_err_set(err, MBD_EINVAL, "map end: a one-step map only");
  if ((rc = mbd_gait_step_end(m, 1, 0, r, info, err)) != MBD_OK) return rc > 0 ? MBD_OK : rc;
  mbd_section_relabel(m, d);
  d->t = 0.0;
  return map_tail(g, d, sv, info, err);
}

void mbd_gait__count_maps(mbd_gait *g, long n) { g->n_maps += n; }

/* res->fixed from the residual and the section check of res->info */
static void fixed_flag(const mbd_gait *g, mbd_fp_result *res)
{
  res->fixed = res->residual <= g->o.fp_tol && res->info.section_diff <= g->o.fp_tol;
}

/* "fell-forward", "lost-contact (foot1)", "stopped", ... */
static const char *outcome_text(const mbd_gait *g, const mbd_step_info *info, char *buf, size_t size)
{
  const mbd_model *m = g->m;
  const char *name = mbd_outcome_name(info->outcome);
  if (info->outcome == MBD_OUT_FAIL && info->fail >= 0 && info->fail < m->n_fails)
    return m->fail_names[info->fail];
  if ((info->outcome == MBD_OUT_LOST_CONTACT || info->outcome == MBD_OUT_SLIP) && info->fail >= 0 &&
      info->fail < m->nc) {
    snprintf(buf, size, "%s (%s)", name, m->contacts[info->fail].name);
    return buf;
  }
  return name;
}

static int map_ok(mbd_gait *g, const double *v, double *sv, mbd_step_info *info, const char *what,
                  mbd_err *err)
{
  int rc = mbd_gait_map(g, v, sv, info, err);
  if (rc != MBD_OK) return rc;
  if (info->outcome != MBD_OUT_COMPLETED) {
    char b[160];
    return mbd_err_set(err, MBD_ENOCONV, "%s: the step does not complete (%s at t = %.6g)", what,
                       outcome_text(g, info, b, sizeof b), info->t_fail);
  }
  return MBD_OK;
}

int mbd_gait_jacobian(mbd_gait *g, const double *v, const double *sv, double *J, mbd_err *err)
{
  int n = g->nv, rc;
  double s0[MBD_GAIT_MAX_NV], vp[MBD_GAIT_MAX_NV], sp[MBD_GAIT_MAX_NV], sm[MBD_GAIT_MAX_NV];
  mbd_step_info info;
  mbd_jac_kind kind = g->o.jac;
  if (kind == MBD_JAC_EXACT) {
    if (!g->exact && !(g->exact = mbd_gait_exact_alloc(g->m, &g->o, err))) return err ? err->code : MBD_ENOMEM;
    /* the run's parameters (a sweep changes them) */
    memcpy(mbd_gait_exact_data(g->exact)->p, g->d->p, (size_t)g->m->np * sizeof(double));
    g->n_jacs++;
    rc = mbd_gait_exact_jacobian(g->exact, v, s0, J, NULL, err);
    if (rc != MBD_EINVAL) return rc;
    kind = MBD_JAC_FORWARD;   /* an event the replay does not cover: differences */
    sv = NULL;
  }
  if (kind == MBD_JAC_FORWARD) {
    if (sv) memcpy(s0, sv, (size_t)n * sizeof(double));
    else if ((rc = map_ok(g, v, s0, &info, "Jacobian", err)) != MBD_OK) return rc;
  }
  for (int j = 0; j < n; j++) {
    double h = mbd_gait_fd_step(g, v, j);
    memcpy(vp, v, (size_t)n * sizeof(double));
    vp[j] = v[j] + h;
    h = vp[j] - v[j];   /* the step actually representable */
    if ((rc = map_ok(g, vp, sp, &info, "Jacobian", err)) != MBD_OK) return rc;
    if (kind == MBD_JAC_FORWARD) {
      for (int i = 0; i < n; i++) J[i + j * n] = (sp[i] - s0[i]) / h;
    } else {
      vp[j] = v[j] - h;
      if ((rc = map_ok(g, vp, sm, &info, "Jacobian", err)) != MBD_OK) return rc;
      for (int i = 0; i < n; i++) J[i + j * n] = (sp[i] - sm[i]) / (2.0 * h);
    }
  }
  return MBD_OK;
}

/* S(v), J and the step information from the one run of the exact Jacobian,
 * whose S(v) and state after the step are mbd_gait_map's bit for bit: the
 * separate map before it is saved.  MBD_OK; MBD_ECANCEL (the caller stops);
 * else non-zero when that run does not give them (another Jacobian, a step
 * that does not complete, an event it does not differentiate, no memory):
 * the caller then takes the separate map and mbd_gait_jacobian, as without
 * this, which name what happened. */
static int map_jacobian(mbd_gait *g, const double *v, double *sv, double *J, mbd_step_info *info,
                        mbd_err *err)
{
  int rc;
  if (g->o.jac != MBD_JAC_EXACT) return MBD_EINVAL;
  if (!g->exact && !(g->exact = mbd_gait_exact_alloc(g->m, &g->o, NULL))) return MBD_ENOMEM;
  mbd_data *x = mbd_gait_exact_data(g->exact);
  memcpy(x->p, g->d->p, (size_t)g->m->np * sizeof(double));
  g->n_jacs++;
  if ((rc = mbd_gait_exact_jacobian(g->exact, v, sv, J, info, err)) != MBD_OK) return rc;
  return section_compare(g, x, sv, info, err);
}

int mbd_gait_map_jacobian(mbd_gait *g, const double *v, double *sv, double *J, mbd_step_info *info,
                          mbd_err *err)
{
  int rc = map_jacobian(g, v, sv, J, info, err);
  if (rc == MBD_OK || rc == MBD_ECANCEL) return rc;
  if ((rc = map_ok(g, v, sv, info, "Jacobian", err)) != MBD_OK) return rc;
  return mbd_gait_jacobian(g, v, sv, J, err);
}

extern void dgeev_(const char *jobvl, const char *jobvr, const int *n, double *a, const int *lda,
                   double *wr, double *wi, double *vl, const int *ldvl, double *vr,
                   const int *ldvr, double *work, const int *lwork, int *info);

int mbd_eig(int n, const double *J, double *re, double *im, double *vecs, mbd_err *err)
{
  double A_[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV], vr_[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV], dummy;
  double work_[8 * MBD_GAIT_MAX_NV * 4], *A = A_, *vr = vr_, *work = work_, *heap = NULL;
  int lwork = (int)(sizeof work_ / sizeof work_[0]), info = 0, one = 1;
  if (n < 1) return mbd_err_set(err, MBD_EINVAL, "eigenvalues: bad size %d", n);
  for (int i = 0; i < n * n; i++)
    if (!isfinite(J[i])) return mbd_err_set(err, MBD_ENONFINITE, "eigenvalues: the matrix is not finite");
  if (n > MBD_GAIT_MAX_NV) {   /* a larger matrix (a linearisation): its own workspace */
    lwork = 8 * n;
    if (!(heap = mbd_malloc((2 * (size_t)n * n + (size_t)lwork) * sizeof(double))))
      return mbd_err_set(err, MBD_ENOMEM, "eigenvalues: out of memory");
    A = heap;
    vr = A + (size_t)n * n;
    work = vr + (size_t)n * n;
  }
  memcpy(A, J, (size_t)n * n * sizeof(double));
  dgeev_("N", vecs ? "V" : "N", &n, A, &n, re, im, &dummy, &one, vr, &n, work, &lwork, &info);
  if (info == 0 && vecs) memcpy(vecs, vr, (size_t)n * n * sizeof(double));
  mbd_free(heap);
  if (info != 0)
    return mbd_err_set(err, MBD_ELAPACK, "LAPACK dgeev failed (info = %d)", info);
  return MBD_OK;
}

extern void dgesvd_(const char *jobu, const char *jobvt, const int *m, const int *n, double *a,
                    const int *lda, double *s, double *u, const int *ldu, double *vt, const int *ldvt,
                    double *work, const int *lwork, int *info);

int mbd_gait_family(int n, const double *J, const double *r, double *dv)
{
  double A[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV], U[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV];
  double VT[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV], sv[MBD_GAIT_MAX_NV], work[8 * MBD_GAIT_MAX_NV * 4];
  int lwork = (int)(sizeof work / sizeof work[0]), info = 0;
  if (n < 1 || n > MBD_GAIT_MAX_NV) return -1;
  for (int j = 0; j < n; j++)
    for (int i = 0; i < n; i++) A[i + j * n] = (i == j ? 1.0 : 0.0) - J[i + j * n];
  int want = r && dv;
  dgesvd_(want ? "A" : "N", want ? "A" : "N", &n, &n, A, &n, sv, U, &n, VT, &n, work, &lwork, &info);
  if (info != 0 || !isfinite(sv[0])) return -1;
  int rank = 0;
  while (rank < n && sv[rank] > MBD_GAIT_FAMILY_RTOL * sv[0]) rank++;
  if (want) {
    /* dv = V Σ⁺ Uᵀ r over the rank */
    double c[MBD_GAIT_MAX_NV];
    for (int k = 0; k < rank; k++) {
      double t = 0.0;
      for (int i = 0; i < n; i++) t += U[i + k * n] * r[i];
      c[k] = t / sv[k];
    }
    for (int i = 0; i < n; i++) {
      double t = 0.0;
      for (int k = 0; k < rank; k++) t += VT[k + i * n] * c[k];
      dv[i] = t;
    }
  }
  return n - rank;
}

/* max |λ| over all eigenvalues, and over those without the res->family real
 * ones nearest to 1 */
void mbd_gait_family_eigs(int n, const double *re, const double *im, int family, unsigned char *skip)
{
  memset(skip, 0, (size_t)n);
  for (int k = 0; k < family && k < n; k++) {
    int best = -1;
    for (int i = 0; i < n; i++)
      if (!skip[i] && im[i] == 0.0 && (best < 0 || fabs(re[i] - 1.0) < fabs(re[best] - 1.0))) best = i;
    if (best >= 0) skip[best] = 1;
  }
}

static void verdict(int n, mbd_fp_result *res)
{
  unsigned char skip[MBD_GAIT_MAX_NV];
  mbd_gait_family_eigs(n, res->re, res->im, res->family, skip);
  res->max_abs = res->max_abs_transverse = 0.0;
  for (int i = 0; i < n; i++) {
    double a = hypot(res->re[i], res->im[i]);
    res->max_abs = fmax(res->max_abs, a);
    if (!skip[i]) res->max_abs_transverse = fmax(res->max_abs_transverse, a);
  }
  res->stable = (res->family > 0 ? res->max_abs_transverse : res->max_abs) < 1.0;
}

/* res->family from res->J */
static int family_of(int n, mbd_fp_result *res, mbd_err *err)
{
  int f = mbd_gait_family(n, res->J, NULL, NULL);
  if (f < 0) return mbd_err_set(err, MBD_ELAPACK, "LAPACK dgesvd failed on I - J");
  res->family = f;
  return MBD_OK;
}

int mbd_gait_stability(mbd_gait *g, const double *v, mbd_fp_result *res, mbd_err *err)
{
  int n = g->nv, rc;
  double sv[MBD_GAIT_MAX_NV];
  int have_j;
  memset(res, 0, sizeof *res);
  if ((rc = map_jacobian(g, v, sv, res->J, &res->info, err)) == MBD_ECANCEL) return rc;
  have_j = rc == MBD_OK;
  if (!have_j && (rc = map_ok(g, v, sv, &res->info, "stability", err)) != MBD_OK) return rc;
  double r[MBD_GAIT_MAX_NV];
  for (int i = 0; i < n; i++) r[i] = sv[i] - v[i];
  res->residual = mbd_dense_norm2(n, r);
  fixed_flag(g, res);
  if (!have_j && (rc = mbd_gait_jacobian(g, v, sv, res->J, err)) != MBD_OK) return rc;
  if ((rc = mbd_eig(n, res->J, res->re, res->im, res->vecs, err)) != MBD_OK) return rc;
  if ((rc = family_of(n, res, err)) != MBD_OK) return rc;
  verdict(n, res);
  return MBD_OK;
}

/* "(0.2015, -1.405, -1.12)" */
static const char *vec_text(int n, const double *v, char *buf, size_t size)
{
  size_t k = 0;
  for (int i = 0; i < n && k + 1 < size; i++) {
    int w = snprintf(buf + k, size - k, "%s%.10g", i ? ", " : "(", v[i]);
    if (w < 0) break;
    k += (size_t)w;
  }
  if (k + 1 < size) snprintf(buf + k, size - k, ")");
  return buf;
}

/* The point converged in v, but the full state after the step is not the
 * section's completion of S(v): name the variable, both values and how the
 * section holds it. */
static int section_error(mbd_gait *g, const mbd_fp_result *res, mbd_err *err)
{
  const mbd_model *m = g->m;
  const mbd_step_info *in = &res->info;
  char nb[160];
  int i = in->section_var, nq = m->nq;
  const char *name = i >= 0 ? mbd_model_state_name(m, i, nb, sizeof nb) : "?";
  return mbd_err_set(err, MBD_EMODEL,
                     "fixed point: |S(v) - v| = %.3g, but v is not a fixed point of the full "
                     "state: after the step %s = %.10g, the section's completion of S(v) has "
                     "%s = %.10g (%s is neither independent nor solved from a constraint at the "
                     "section, so the completion takes its <coordinate> %s); make it independent "
                     "or hold it by a constraint in <initial>",
                     res->residual, name, in->section_after, name, in->section_completed, name,
                     i >= 0 && i < nq ? "value" : "rate");
}

int mbd_gait_fixedpoint(mbd_gait *g, double *v, mbd_fp_result *res, mbd_fp_observer obs,
                        void *ctx, mbd_err *err)
{
  int n = g->nv, rc, piv[MBD_GAIT_MAX_NV];
  double sv[MBD_GAIT_MAX_NV], r[MBD_GAIT_MAX_NV], A[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV];
  double dv[MBD_GAIT_MAX_NV], vt[MBD_GAIT_MAX_NV], svt[MBD_GAIT_MAX_NV];
  mbd_step_info info, infot;
  mbd_fp_iter it;
  double prev_step = INFINITY, Jt[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV];
  /* J at v is known (from the run that gave S(v): map_jacobian) */
  int have_j;

  memset(res, 0, sizeof *res);
  if ((rc = map_jacobian(g, v, sv, res->J, &info, err)) == MBD_ECANCEL) return rc;
  have_j = rc == MBD_OK;
  if (!have_j && (rc = map_ok(g, v, sv, &info, "fixed point: the initial guess", err)) != MBD_OK) return rc;
  for (int k = 0; k <= g->o.max_iter; k++) {
    for (int i = 0; i < n; i++) r[i] = sv[i] - v[i];
    double res_norm = mbd_dense_norm2(n, r);
    if (!have_j && (rc = mbd_gait_jacobian(g, v, sv, res->J, err)) != MBD_OK) return rc;
    have_j = 0;
    /* Δv = (I − J)⁻¹ (S(v) − v); on a family of fixed points (I − J of
     * rank n − f, f eigenvalues 1) the minimum-norm solution, which moves to
     * the nearest point of the family */
    if ((res->family = mbd_gait_family(n, res->J, NULL, NULL)) < 0)
      return mbd_err_set(err, MBD_ELAPACK, "LAPACK dgesvd failed on I - J");
    if (res->family == n)
      return mbd_err_set(err, MBD_ESINGULAR, "fixed point: I − J is zero at iteration %d", k);
    if (res->family > 0) {
      mbd_gait_family(n, res->J, r, dv);
    } else {
      for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) A[i + j * n] = (i == j ? 1.0 : 0.0) - res->J[i + j * n];
      if (mbd_dense_lu(n, A, n, piv))
        return mbd_err_set(err, MBD_ESINGULAR,
                           "fixed point: I − J is singular at iteration %d (an eigenvalue is 1)", k);
      memcpy(dv, r, (size_t)n * sizeof(double));
      mbd_dense_lu_solve(n, A, n, piv, 1, dv, n);
    }
    double step = mbd_dense_norm2(n, dv);
    memset(&it, 0, sizeof it);
    it.iter = k;
    memcpy(it.v, v, (size_t)n * sizeof(double));
    it.residual = res_norm;
    it.step = step;
    it.damping = 1.0;
    res->residual = res_norm;
    res->step = step;
    res->info = info;
    /* converged: v is the fixed point to within |Δv| < tol; or Newton has
     * reached the noise floor of S (|Δv| stalls within 1000 tol, e.g. for an
     * ill-conditioned model): stop there and report the |Δv| reached */
    int stalled = k >= 3 && step < 1e3 * g->o.tol && step > 0.5 * prev_step;
    prev_step = step;
    if (step < g->o.tol || stalled) {
      res->converged = 1;
      res->iterations = k;
      if (obs) obs(ctx, &it);
      if ((rc = mbd_eig(n, res->J, res->re, res->im, res->vecs, err)) != MBD_OK) return rc;
      verdict(n, res);
      fixed_flag(g, res);
      if (!(res->info.section_diff <= g->o.fp_tol)) return section_error(g, res, err);
      return MBD_OK;
    }
    if (k == g->o.max_iter) break;
    /* safeguard: halve the step while the trial falls or the residual grows */
    double lam = 1.0, v_full[MBD_GAIT_MAX_NV];
    int accepted = 0;
    char why_full[400] = "", why_last[400] = "";
    for (int half = 0; half <= 12; half++, lam *= 0.5) {
      for (int i = 0; i < n; i++) vt[i] = v[i] + lam * dv[i];
      /* the full step is taken when its map completes: its run gives J too */
      if (half == 0 && g->o.jac == MBD_JAC_EXACT) {
        if ((rc = map_jacobian(g, vt, svt, Jt, &infot, err)) == MBD_ECANCEL) return rc;
        if (rc == MBD_OK) {
          have_j = accepted = 1;
          break;
        }
      }
      rc = mbd_gait_map(g, vt, svt, &infot, err);
      /* a trial that does not complete a step, or whose state breaks a
       * constraint (MBD_EDOMAIN: a foot below the floor), is halved */
      if (rc != MBD_OK && rc != MBD_ENOCONV && rc != MBD_EDOMAIN) return rc;
      char *why = half == 0 ? why_full : why_last;
      if (rc == MBD_OK && infot.outcome == MBD_OUT_COMPLETED) {
        double rt[MBD_GAIT_MAX_NV];
        for (int i = 0; i < n; i++) rt[i] = svt[i] - vt[i];
        double rtn = mbd_dense_norm2(n, rt);
        if (lam == 1.0 || rtn < res_norm) {
          accepted = 1;
          break;
        }
        snprintf(why, sizeof why_full, "completes, but |S(v) - v| = %.3g is not below %.3g", rtn,
                 res_norm);
      } else if (rc != MBD_OK) {
        snprintf(why, sizeof why_full, "%.300s", err ? err->msg : mbd_strerror(rc));
      } else {
        char b[160];
        snprintf(why, sizeof why_full, "ends in %s at t = %.6g s",
                 outcome_text(g, &infot, b, sizeof b), infot.t_fail);
      }
      if (half == 0) memcpy(v_full, vt, (size_t)n * sizeof(double));
    }
    it.damping = lam;
    if (obs && obs(ctx, &it)) break;
    if (!accepted) {
      char b0[400], b1[400], b2[400];
      return mbd_err_set(err, MBD_ENOCONV,
                         "fixed point: no step along the Newton direction completes a step "
                         "(iteration %d at v = %s, residual %.3g): the full Newton step to %s %s; "
                         "the last trial (1/4096 of it) to %s %s",
                         k, vec_text(n, v, b0, sizeof b0), res_norm, vec_text(n, v_full, b1, sizeof b1),
                         why_full, vec_text(n, vt, b2, sizeof b2), why_last);
    }
    memcpy(v, vt, (size_t)n * sizeof(double));
    memcpy(sv, svt, (size_t)n * sizeof(double));
    if (have_j) memcpy(res->J, Jt, (size_t)n * n * sizeof(double));
    info = infot;
    res->iterations = k + 1;
  }
  return mbd_err_set(err, MBD_ENOCONV,
                     "fixed point: Newton did not converge in %d iterations (|Δv| = %.3g, "
                     "residual %.3g)", g->o.max_iter, res->step, res->residual);
}
