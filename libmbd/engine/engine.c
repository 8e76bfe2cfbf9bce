/* libmbd/engine/engine.c — run state and the dynamics at one instant. */
#include "libmbd/engine/engine.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "libmbd/tape/codegen.h"
#include "libmbd/util/alloc.h"
#include "libmbd/util/dense.h"

static size_t max_sz(size_t a, size_t b) { return a > b ? a : b; }
static const char *comp_contact(const mbd_model *m, int comp);
static int any_sliding(const mbd_model *m, const mbd_data *d);

/* h for tape t's parameter-only prefix (none: h->n = 0) */
static int hoist_alloc(mbd_hoist *h, const mbd_tape *t)
{
  const int32_t *idx;
  size_t ni = mbd_tape_hoist_inputs(t, &idx);
  h->n = mbd_tape_n_hoist(t);
  h->lo = ni ? (size_t)idx[0] : 0;
  h->n_at = ni ? (size_t)idx[ni - 1] + 1 - h->lo : 0;
  if (!(h->h = mbd_calloc(h->n + 1, sizeof(double))) ||
      !(h->at = mbd_calloc(h->n_at + 1, sizeof(double))))
    return MBD_ENOMEM;
  return MBD_OK;
}

mbd_data *mbd_data_alloc(const mbd_model *m, mbd_err *err)
{
  mbd_data *d = mbd_calloc(1, sizeof *d);
  size_t nq = (size_t)m->nq, nc = (size_t)m->nc, ncomp = (size_t)m->ncomp;
  size_t work = 1;
  if (!d) goto oom;
  work = max_sz(work, mbd_tape_work_size(m->tape_dyn));
  work = max_sz(work, mbd_tape_work_size(m->tape_pos));
  work = max_sz(work, mbd_tape_work_size(m->tape_aux));
  work = max_sz(work, mbd_tape_work_size(m->tape_fail));
  if (m->tape_draw) work = max_sz(work, mbd_tape_work_size(m->tape_draw));
  work = max_sz(work, mbd_tape_work_size(m->tape_init));
  {
    size_t nred = 0;
    for (int k = 0; k < m->n_red; k++) {
      work = max_sz(work, mbd_tape_work_size(m->red[k].tape));
      work = max_sz(work, mbd_tape_work_size(m->red[k].tape_check));
      work = max_sz(work, mbd_tape_work_size(m->red[k].tape_pos));
      work = max_sz(work, mbd_tape_work_size(m->red[k].tape_tan));
      work = max_sz(work, mbd_tape_work_size(m->red[k].tape_stage));
      nred = max_sz(nred, (size_t)m->red[k].n);
    }
    if (m->n_red > 0 && !(d->red = mbd_calloc(nred + 1, sizeof(double)))) goto oom;
  }
  d->in = mbd_calloc((size_t)m->nin + 1, sizeof(double));
  d->active = mbd_calloc(nc + 1, 1);
  d->slide = mbd_calloc(nc + 1, 1);
  d->slide_mu = mbd_calloc(nc + 1, sizeof(double));
  d->qdd = mbd_calloc(nq + 1, sizeof(double));
  d->lambda = mbd_calloc(ncomp + 1, sizeof(double));
  d->dyn = mbd_calloc((size_t)m->dyn.n + 1, sizeof(double));
  d->aux = mbd_calloc((size_t)m->aux.n + 1, sizeof(double));
  d->pos = mbd_calloc(ncomp * (nq + 1) + 1, sizeof(double));
  d->work = mbd_calloc(2 * work, sizeof(double));   /* room for tangent mode */
  d->B = mbd_calloc(nq * (1 + ncomp) + 1, sizeof(double));
  /* the Schur complements (n × n, n <= ncomp enforced rows) and the work of
   * the column choice (n × nq): never nq × nq, which a model of thousands of
   * coordinates could not afford */
  d->S = mbd_calloc(ncomp * ncomp + ncomp * nq + 1, sizeof(double));
  d->r = mbd_calloc(ncomp + nq + 1, sizeof(double));
  d->Dsub = mbd_calloc(ncomp * nq + 1, sizeof(double));
  d->rows = mbd_calloc(ncomp + 1, sizeof(int));
  d->prow = mbd_calloc(ncomp + 1, sizeof(int));
  d->hrow = mbd_calloc(ncomp + 1, sizeof(int));
  d->cache_rows[0] = mbd_calloc(ncomp + 1, sizeof(int));
  d->cache_rows[1] = mbd_calloc(ncomp + 1, sizeof(int));
  d->cache_dep = mbd_calloc(2 * nq + 1, sizeof(int));
  d->cache_stride = (int)nq;
  d->cache_n[0] = d->cache_n[1] = -1;
  d->vrow = mbd_calloc(ncomp + 1, sizeof(int));
  d->piv = mbd_calloc(nq + ncomp + 1, sizeof(int));
  d->dep = mbd_calloc(nq + 1, sizeof(int));
  d->mask = mbd_calloc(3 * nq + 1, 1);   /* fixed flags (2 nq), carried coordinates (nq) */
  d->cols = mbd_calloc(nq + 1, sizeof(int));
  d->tmp = mbd_calloc(2 * nq + ncomp + 1, sizeof(double));
  {
    const mbd_tape *ht[MBD_HOIST_N] = {m->tape_dyn, m->tape_pos, m->tape_aux, m->tape_fail,
                                       m->tape_draw};
    for (int k = 0; k < MBD_HOIST_N; k++)
      if (hoist_alloc(&d->hoist[k], ht[k]) != MBD_OK) goto oom;
    if (m->n_red > 0 &&
        !(d->red_hoist = mbd_calloc(3 * (size_t)m->n_red, sizeof *d->red_hoist)))
      goto oom;
    d->n_red_hoist = 3 * m->n_red;
    for (int k = 0; k < m->n_red; k++)
      if (hoist_alloc(&d->red_hoist[3 * k], m->red[k].tape) != MBD_OK ||
          hoist_alloc(&d->red_hoist[3 * k + 1], m->red[k].tape_pos) != MBD_OK ||
          hoist_alloc(&d->red_hoist[3 * k + 2], m->red[k].tape_stage) != MBD_OK)
        goto oom;
  }
  if (m->n_velocity > 0 && !(d->draw = mbd_calloc((size_t)m->n_draw + 1, sizeof(double)))) goto oom;
  if (m->mass_singular && !(d->Mt = mbd_calloc(nq * nq + 1, sizeof(double)))) goto oom;
  if (!d->slide || !d->slide_mu) goto oom;
  if (!d->in || !d->active || !d->qdd || !d->lambda || !d->dyn || !d->aux || !d->pos ||
      !d->work || !d->B || !d->S || !d->r || !d->Dsub || !d->rows || !d->prow || !d->hrow || !d->cache_rows[0] || !d->cache_rows[1] || !d->cache_dep || !d->vrow || !d->piv || !d->dep ||
      !d->mask || !d->cols || !d->tmp)
    goto oom;
  d->q = d->in;
  d->qd = d->in + nq;
  d->p = d->in + 2 * nq;
  d->anchor = d->p + m->np;
  d->floor = d->anchor + m->n_anchor;
  d->la = mbd_la_alloc(MBD_LA_AUTO, m->nq, m->mbar_colptr, m->mbar_rowidx, err);
  if (!d->la) {
    mbd_data_free(d);
    return NULL;
  }
  if (mbd_la_reserve(d->la, 1 + m->ncomp, err) != MBD_OK) {
    mbd_data_free(d);
    return NULL;
  }
  mbd_data_default_params(m, d);
  return d;
oom:
  mbd_data_free(d);
  mbd_err_set(err, MBD_ENOMEM, "out of memory allocating the run state");
  return NULL;
}

void mbd_data_free(mbd_data *d)
{
  if (!d) return;
  mbd_free(d->in);
  mbd_free(d->active);
  mbd_free(d->slide);
  mbd_free(d->slide_mu);
  mbd_free(d->qdd);
  mbd_free(d->lambda);
  mbd_free(d->dyn);
  mbd_free(d->aux);
  mbd_free(d->pos);
  mbd_free(d->work);
  mbd_free(d->B);
  mbd_free(d->S);
  mbd_free(d->r);
  mbd_free(d->Dsub);
  mbd_free(d->rows);
  mbd_free(d->prow);
  mbd_free(d->hrow);
  mbd_free(d->cache_rows[0]);
  mbd_free(d->cache_rows[1]);
  mbd_free(d->cache_dep);
  mbd_free(d->vrow);
  mbd_free(d->piv);
  mbd_free(d->dep);
  mbd_free(d->mask);
  mbd_free(d->cols);
  mbd_free(d->tmp);
  mbd_free(d->draw);
  mbd_free(d->red);
  mbd_free(d->Mt);
  for (int k = 0; k < MBD_HOIST_N; k++) {
    mbd_free(d->hoist[k].h);
    mbd_free(d->hoist[k].at);
  }
  if (d->red_hoist)
    for (int k = 0; k < d->n_red_hoist; k++) {
      mbd_free(d->red_hoist[k].h);
      mbd_free(d->red_hoist[k].at);
    }
  mbd_free(d->red_hoist);
  mbd_la_free(d->la);
  mbd_free(d);
}

int mbd_data_set_backend(const mbd_model *m, mbd_data *d, mbd_la_kind kind, mbd_err *err)
{
  mbd_la *la = mbd_la_alloc(kind, m->nq, m->mbar_colptr, m->mbar_rowidx, err);
  if (!la) return err ? err->code : MBD_ENOMEM;
  if (mbd_la_reserve(la, 1 + m->ncomp, err) != MBD_OK) {
    mbd_la_free(la);
    return err ? err->code : MBD_ENOMEM;
  }
  mbd_la_free(d->la);
  d->la = la;
  d->dyn_valid = 0;
  return MBD_OK;
}

void mbd_data_default_params(const mbd_model *m, mbd_data *d)
{
  memcpy(d->p, m->p_default, (size_t)m->np * sizeof(double));
  d->dyn_valid = 0;
}

void mbd_data_copy_state(const mbd_model *m, mbd_data *dst, const mbd_data *src)
{
  dst->t = src->t;
  memcpy(dst->in, src->in, (size_t)m->nin * sizeof(double));
  memcpy(dst->active, src->active, (size_t)m->nc);
  memcpy(dst->slide, src->slide, (size_t)m->nc);
  memcpy(dst->slide_mu, src->slide_mu, (size_t)m->nc * sizeof(double));
  dst->dyn_valid = 0;
}

void mbd_data_forget_choices(mbd_data *d)
{
  d->cache_n[0] = d->cache_n[1] = -1;
}

int mbd_active_rows(const mbd_model *m, const mbd_data *d, int *rows)
{
  int n = 0;
  for (int c = 0; c < m->nc; c++)
    if (d->active[c])
      for (int k = 0; k < (d->slide[c] ? 1 : m->contacts[c].ncomp); k++)
        rows[n++] = m->contacts[c].comp0 + k;
  return n;
}

/* Factorise the mass part of the saddle system with the enforced rows
 * (n of them): M̄ itself, or M̃ = M̄ + s D_rowsᵀ D_rows when M̄ is singular
 * (see mbd_mass_solve in engine.h).  s = max diag M̄ / max |D_i|² keeps the
 * two terms of one size. */
/* "s0, knee1": the contacts of the constraint rows (each once), or "" */
static void rows_contacts(const mbd_model *m, int n, const int *rows, char *buf, size_t size)
{
  size_t k = 0;
  buf[0] = '\0';
  for (int i = 0; i < n; i++) {
    const char *name = comp_contact(m, rows[i]);
    int seen = 0;
    for (int j = 0; j < i; j++) seen |= strcmp(comp_contact(m, rows[j]), name) == 0;
    if (seen || k + 1 >= size) continue;
    int w = snprintf(buf + k, size - k, "%s'%s'", k ? ", " : "", name);
    if (w < 0) break;
    k += (size_t)w;
  }
}

static int factor_mass(const mbd_model *m, mbd_data *d, int n, const int *rows, int impact,
                       mbd_err *err)
{
  int rc;
  if (!m->mass_singular) {
    d->reg_s = 0.0;
    rc = mbd_la_factor(d->la, d->dyn + m->dyn.mbar, err);
    if (rc != MBD_OK) mbd_err_prefix(err, "t = %.9g: mass matrix: ", d->t);
    return rc;
  }
  int nq = m->nq, bad;
  const double *mv = d->dyn + m->dyn.mbar, *D = d->dyn + m->dyn.D;
  double *A = d->Mt, dmax = 0.0, dn = 0.0;
  memset(A, 0, (size_t)nq * nq * sizeof *A);
  for (int j = 0; j < nq; j++)
    for (int p = m->mbar_colptr[j]; p < m->mbar_colptr[j + 1]; p++) {
      A[m->mbar_rowidx[p] + j * nq] = mv[p];
      if (m->mbar_rowidx[p] == j) dmax = fmax(dmax, mv[p]);
    }
  for (int i = 0; i < n; i++) dn = fmax(dn, mbd_dense_norm2(nq, D + (size_t)rows[i] * nq));
  d->reg_s = dn > 0.0 ? (dmax > 0.0 ? dmax : 1.0) / (dn * dn) : 0.0;
  for (int i = 0; i < n; i++) {
    const double *Di = D + (size_t)rows[i] * nq;
    for (int b = 0; b < nq; b++)
      for (int a = b; a < nq; a++) A[a + b * nq] += d->reg_s * Di[a] * Di[b];
  }
  bad = isfinite(d->reg_s) ? mbd_dense_chol(nq, A, nq) : 1;
  if (bad) {
    /* the free coordinate: the one that moves most along the direction
     * that has neither inertia nor a constraint (the null direction of M̃) */
    char names[256];
    int free_q = isfinite(d->reg_s) ? mbd_dense_chol_null(nq, A, nq, bad, d->tmp) : bad - 1;
    rows_contacts(m, n, rows, names, sizeof names);
    if (n == 0)
      return mbd_err_set(err, MBD_ESINGULAR,
                         "t = %.9g: the mass matrix is singular: coordinate '%s' has no inertia and "
                         "no constraint is %s to fix it", d->t, m->q_names[free_q],
                         impact ? "in the impact" : "enforced (a flight phase)");
    return mbd_err_set(err, MBD_ESINGULAR,
                       "t = %.9g: the mass matrix is singular: coordinate '%s' has no inertia and "
                       "the %s (%s) leave it free", d->t, m->q_names[free_q],
                       impact ? "constraints of the impact" : "enforced constraints", names);
  }
  return MBD_OK;
}

void mbd_mass_reg_rhs(const mbd_model *m, const mbd_data *d, int n, const int *rows,
                      const double *c, double *b)
{
  int nq = m->nq;
  const double *D = d->dyn + m->dyn.D;
  if (d->reg_s == 0.0) return;
  for (int i = 0; i < n; i++) {
    const double *Di = D + (size_t)rows[i] * nq;
    double f = d->reg_s * c[i];
    for (int k = 0; k < nq; k++) b[k] += f * Di[k];
  }
}

int mbd_mass_solve(const mbd_model *m, mbd_data *d, int nt, double *b, mbd_err *err)
{
  if (!m->mass_singular) return mbd_la_solve(d->la, nt, b, err);
  mbd_dense_chol_solve(m->nq, d->Mt, m->nq, nt, b, m->nq);
  return MBD_OK;
}

/* With M̄ factorised: B = M̄⁻¹ [v | D_rowsᵀ], S = D_rows M̄⁻¹ D_rowsᵀ (Cholesky).
 * v (nq) is copied into column 0 of B.  Returns MBD_ESINGULAR for dependent
 * constraint rows. */
static int schur(const mbd_model *m, mbd_data *d, int n, const int *rows, const double *v,
                 mbd_err *err)
{
  int nq = m->nq, rc, bad;
  const double *D = d->dyn + m->dyn.D;
  memcpy(d->B, v, (size_t)nq * sizeof(double));
  for (int i = 0; i < n; i++)
    memcpy(d->B + (size_t)(1 + i) * nq, D + (size_t)rows[i] * nq, (size_t)nq * sizeof(double));
  rc = mbd_mass_solve(m, d, 1 + n, d->B, err);
  if (rc != MBD_OK) return rc;
  for (int i = 0; i < n; i++)
    for (int j = 0; j <= i; j++) {
      double s = 0.0;
      const double *Di = D + (size_t)rows[i] * nq, *Yj = d->B + (size_t)(1 + j) * nq;
      for (int k = 0; k < nq; k++) s += Di[k] * Yj[k];
      d->S[i + j * n] = s;
      d->S[j + i * n] = s;
    }
  bad = mbd_dense_chol(n, d->S, n);
  if (bad)
    return mbd_err_set(err, MBD_ESINGULAR,
                       "t = %.9g: the enforced constraints are dependent (constraint '%s' is "
                       "redundant with the others)", d->t, comp_contact(m, rows[bad - 1]));
  return MBD_OK;
}

static const char *comp_contact(const mbd_model *m, int comp)
{
  for (int c = 0; c < m->nc; c++)
    if (comp >= m->contacts[c].comp0 && comp < m->contacts[c].comp0 + m->contacts[c].ncomp)
      return m->contacts[c].name;
  return "?";
}

/* v holds n values of the state layout [q | qd] (n <= 2 nq): name the first
 * non-finite one by its model name (a rate as "q'"). */
static int check_finite(const mbd_model *m, mbd_data *d, const double *v, int n, const char *what,
                        mbd_err *err)
{
  for (int i = 0; i < n; i++)
    if (!isfinite(v[i]))
      return mbd_err_set(err, MBD_ENONFINITE, "t = %.9g: %s is not finite (%s%s = %g)", d->t, what,
                         m->q_names[i % m->nq], i < m->nq ? "" : "'", v[i]);
  return MBD_OK;
}

/* out = tape k (MBD_HOIST_*) at d->in (mbd_eval_hoisted) */
static inline void eval_hoisted(mbd_data *d, int k, const mbd_tape *t, double *out)
{
  mbd_eval_hoisted(d, &d->hoist[k], t, out);
}

/* The first of the n components rows[] (NULL: all) whose g, D row (in pos,
 * the layout of d->pos) or D2 (NULL: none) is not finite: its contact, else
 * -1.  Where a contact's geometry is undefined (a disc whose axis is along
 * the floor normal has no contact point) its rows are NaN. */
static int nonfinite_contact(const mbd_model *m, const double *pos, const double *D2, int n,
                             const int *rows)
{
  int nq = m->nq;
  for (int i = 0; i < n; i++) {
    int r = rows ? rows[i] : i, ok = isfinite(pos[r]) && (!D2 || isfinite(D2[r]));
    for (int k = 0; k < nq && ok; k++) ok = isfinite(pos[m->ncomp + (size_t)r * nq + k]);
    if (!ok)
      for (int c = 0; c < m->nc; c++)
        if (r >= m->contacts[c].comp0 && r < m->contacts[c].comp0 + m->contacts[c].ncomp) return c;
  }
  return -1;
}

static const char *const undefined_hint =
    "its contact point is undefined (constraint rows not finite; a disc has no contact point "
    "where its axis is along the floor normal)";

/* The generated forward dynamics of the current mode (libmbd/tape/fwdgen.c:
 * the operations below in the same order, as straight-line code), leaving
 * the same factorisations in d->la, d->B and d->S.  0 when it gave the
 * result; otherwise (no code for this mode or backend, a pivot or a value
 * the general path must judge) the general path runs. */
static int forward_generated(const mbd_model *m, mbd_data *d)
{
  unsigned mask = 0;
  double *a, *dinv;
  mbd_fwd_fn f;
  for (int c = 0; c < m->nc; c++) mask |= (unsigned)(d->active[c] != 0) << c;
  if (!(f = mbd_tape_forward(m->tape_dyn, mask)) || !(a = mbd_la_dense_small(d->la, &dinv)))
    return 1;
  if (f(d->in, d->dyn, a, dinv, d->B, d->S, d->qdd, d->r, d->lambda, d->rows)) return 1;
  mbd_la_set_factored(d->la);
  d->reg_s = 0.0;
  return 0;
}

int mbd_forward_copy(const mbd_model *m, mbd_data *dst, const mbd_data *src)
{
  size_t nq = (size_t)m->nq, nc = (size_t)m->ncomp, D = sizeof(double);
  if (!src->dyn_valid || src->t != dst->t || memcmp(src->in, dst->in, (size_t)m->nin * D) != 0 ||
      memcmp(src->active, dst->active, (size_t)m->nc) != 0 ||
      memcmp(src->slide, dst->slide, (size_t)m->nc) != 0 || any_sliding(m, src))
    return 1;
  if (mbd_la_copy_factor(dst->la, src->la)) return 1;
  memcpy(dst->dyn, src->dyn, (size_t)m->dyn.n * D);
  memcpy(dst->qdd, src->qdd, nq * D);
  memcpy(dst->lambda, src->lambda, nc * D);
  memcpy(dst->B, src->B, nq * (1 + nc) * D);
  memcpy(dst->S, src->S, nc * (nc + nq) * D);
  memcpy(dst->r, src->r, (nc + nq) * D);
  memcpy(dst->rows, src->rows, nc * sizeof(int));
  memcpy(dst->tmp, src->tmp, (2 * nq + nc) * D);
  if (m->mass_singular) memcpy(dst->Mt, src->Mt, nq * nq * D);
  dst->reg_s = src->reg_s;
  dst->dyn_valid = 1;
  return 0;
}

/* The contact whose normal row is component comp while it slides, else -1. */
static int sliding_normal(const mbd_model *m, const mbd_data *d, int comp)
{
  for (int c = 0; c < m->nc; c++)
    if (d->slide[c] && d->active[c] && m->contacts[c].comp0 == comp) return c;
  return -1;
}

/* The sliding systems' common part (forward_sliding, impact_sliding), with
 * d->B[0..nq) the first right-hand side and d->r the rows' right-hand
 * sides: B[1 + i] = W_iᵀ (D of row i, a sliding contact's normal row
 * D_n − μ s D_t; slides(m, d, row) names that contact or -1), B = M̄⁻¹ B,
 * r_i −= D_i B[0], S = D B[1..n] factorised by LU (not symmetric).  0, a
 * negative error code from the mass solve, or 1 + the row at which S is
 * singular. */
static int sliding_schur(const mbd_model *m, mbd_data *d, int n, const int *rows,
                         int (*slides)(const mbd_model *, const mbd_data *, int), mbd_err *err)
{
  int nq = m->nq, rc;
  const double *D = d->dyn + m->dyn.D;
  for (int i = 0; i < n; i++) {
    double *w = d->B + (size_t)(1 + i) * nq;
    int c = slides(m, d, rows[i]);
    memcpy(w, D + (size_t)rows[i] * nq, (size_t)nq * sizeof(double));
    if (c >= 0) {
      const double *Dt = D + (size_t)(m->contacts[c].comp0 + 1) * nq, f = d->slide_mu[c] * d->slide[c];
      for (int k = 0; k < nq; k++) w[k] -= f * Dt[k];
    }
  }
  if ((rc = mbd_mass_solve(m, d, 1 + n, d->B, err))) return rc;
  for (int i = 0; i < n; i++) {
    const double *Di = D + (size_t)rows[i] * nq;
    for (int k = 0; k < nq; k++) d->r[i] -= Di[k] * d->B[k];
    for (int j = 0; j < n; j++) {
      const double *Yj = d->B + (size_t)(1 + j) * nq;
      double a = 0.0;
      for (int k = 0; k < nq; k++) a += Di[k] * Yj[k];
      d->S[i + j * n] = a;
    }
  }
  return mbd_dense_lu(n, d->S, n, d->piv);
}

/* mbd_forward with sliding contacts (the n rows in d->rows, v = f̄ with the
 * regularisation's term, M̄ factorised): B = M̄⁻¹ [v | Wᵀ] with W a sliding
 * contact's normal row D_n − μ s D_t, the Schur complement S = D B (not
 * symmetric) by LU, λ = S⁻¹(−D2 − D a0), q̈ = a0 + B λ; the sliding
 * tangential component gets −μ s λ_n (the friction force). */
static int forward_sliding(const mbd_model *m, mbd_data *d, int n, const double *v, mbd_err *err)
{
  int nq = m->nq;
  const double *D2 = d->dyn + m->dyn.D2;
  memcpy(d->B, v, (size_t)nq * sizeof(double));
  for (int i = 0; i < n; i++) d->r[i] = -D2[d->rows[i]];
  int bad = sliding_schur(m, d, n, d->rows, sliding_normal, err);
  if (bad < 0) return bad;
  if (bad)
    return mbd_err_set(err, MBD_ESINGULAR,
                       "t = %.9g: the enforced constraints with the sliding friction are singular "
                       "(constraint '%s')", d->t, comp_contact(m, d->rows[bad - 1]));
  mbd_dense_lu_solve(n, d->S, n, d->piv, 1, d->r, n);
  memset(d->lambda, 0, (size_t)m->ncomp * sizeof(double));
  for (int k = 0; k < nq; k++) {
    double s = d->B[k];
    for (int i = 0; i < n; i++) s += d->B[(size_t)(1 + i) * nq + k] * d->r[i];
    d->qdd[k] = s;
  }
  for (int i = 0; i < n; i++) {
    int c = sliding_normal(m, d, d->rows[i]);
    d->lambda[d->rows[i]] = d->r[i];
    if (c >= 0) d->lambda[m->contacts[c].comp0 + 1] = -d->slide_mu[c] * d->slide[c] * d->r[i];
  }
  return check_finite(m, d, d->qdd, nq, "the acceleration", err);
}

/* any enforced contact sliding? */
static int any_sliding(const mbd_model *m, const mbd_data *d)
{
  for (int c = 0; c < m->nc; c++)
    if (d->slide[c] && d->active[c]) return 1;
  return 0;
}

int mbd_forward(const mbd_model *m, mbd_data *d, mbd_err *err)
{
  int nq = m->nq, n, rc, sliding = any_sliding(m, d);
  eval_hoisted(d, MBD_HOIST_DYN, m->tape_dyn, d->dyn);
  d->dyn_valid = 1;
  if (!sliding && forward_generated(m, d) == 0) return MBD_OK;
  if ((rc = check_finite(m, d, d->in, 2 * nq, "the state", err))) return rc;
  n = mbd_active_rows(m, d, d->rows);
  int bad = nonfinite_contact(m, d->dyn + m->dyn.g, d->dyn + m->dyn.D2, n, d->rows);
  if (bad >= 0)
    return mbd_err_set(err, MBD_ENONFINITE, "t = %.9g: contact '%s': %s", d->t, m->contacts[bad].name,
                       undefined_hint);
  if ((rc = factor_mass(m, d, n, d->rows, 0, err))) return rc;
  const double *D = d->dyn + m->dyn.D, *D2 = d->dyn + m->dyn.D2, *v = d->dyn + m->dyn.fbar;
  if (d->reg_s != 0.0) {   /* f̄ + s Dᵀ(−D2) */
    double *c = d->tmp + nq;
    for (int i = 0; i < n; i++) c[i] = -D2[d->rows[i]];
    memcpy(d->tmp, v, (size_t)nq * sizeof(double));
    mbd_mass_reg_rhs(m, d, n, d->rows, c, d->tmp);
    v = d->tmp;
  }
  if (sliding) return forward_sliding(m, d, n, v, err);
  if ((rc = schur(m, d, n, d->rows, v, err))) return rc;
  /* S λ = −D2 − D a0 */
  for (int i = 0; i < n; i++) {
    double s = -D2[d->rows[i]];
    for (int k = 0; k < nq; k++) s -= D[(size_t)d->rows[i] * nq + k] * d->B[k];
    d->r[i] = s;
  }
  mbd_dense_chol_solve(n, d->S, n, 1, d->r, n);
  memset(d->lambda, 0, (size_t)m->ncomp * sizeof(double));
  for (int k = 0; k < nq; k++) {
    double s = d->B[k];
    for (int i = 0; i < n; i++) s += d->B[(size_t)(1 + i) * nq + k] * d->r[i];
    d->qdd[k] = s;
  }
  for (int i = 0; i < n; i++) d->lambda[d->rows[i]] = d->r[i];
  return check_finite(m, d, d->qdd, nq, "the acceleration", err);
}

/* The contact whose normal row is component comp and that slides (d->slide,
 * enforced or not: an impact's struck contact), else -1. */
static int sliding_row(const mbd_model *m, const mbd_data *d, int comp)
{
  for (int c = 0; c < m->nc; c++)
    if (d->slide[c] && m->contacts[c].comp0 == comp) return c;
  return -1;
}

/* mbd_impact with sliding contacts among the rows (M̄ factorised, d->r =
 * −D qd⁻): M̄ Δ = Wᵀ Λ, D Δ = −D qd⁻ with W a sliding contact's normal row
 * D_n − μ s D_t, the Schur complement D M̄⁻¹ Wᵀ by LU; the regularised M̃
 * adds s Dᵀ(D Δ) = s Dᵀ r on the right. */
static int impact_sliding(const mbd_model *m, mbd_data *d, int n, const int *rows, double *impulse,
                          mbd_err *err)
{
  int nq = m->nq;
  memset(d->B, 0, (size_t)nq * sizeof(double));
  mbd_mass_reg_rhs(m, d, n, rows, d->r, d->B);
  int bad = sliding_schur(m, d, n, rows, sliding_row, err);
  if (bad < 0) return bad;
  if (bad)
    return mbd_err_set(err, MBD_ESINGULAR,
                       "impact: t = %.9g: the impact's constraints with the sliding friction are "
                       "singular (constraint '%s')", d->t, comp_contact(m, rows[bad - 1]));
  mbd_dense_lu_solve(n, d->S, n, d->piv, 1, d->r, n);
  for (int k = 0; k < nq; k++) {
    double s = d->B[k];
    for (int i = 0; i < n; i++) s += d->B[(size_t)(1 + i) * nq + k] * d->r[i];
    d->qd[k] += s;
  }
  if (impulse) memcpy(impulse, d->r, (size_t)n * sizeof(double));
  return check_finite(m, d, d->qd, nq, "the post-impact velocity", err);
}

int mbd_impact(const mbd_model *m, mbd_data *d, int n, const int *rows, double *impulse,
               mbd_err *err)
{
  int nq = m->nq, rc, sliding = 0;
  eval_hoisted(d, MBD_HOIST_DYN, m->tape_dyn, d->dyn);
  d->dyn_valid = 0;
  if ((rc = factor_mass(m, d, n, rows, 1, err))) return rc;
  const double *D = d->dyn + m->dyn.D;
  for (int i = 0; i < n && !sliding; i++) sliding = sliding_row(m, d, rows[i]) >= 0;
  if (sliding) {
    for (int i = 0; i < n; i++) {
      double s = 0.0;
      for (int k = 0; k < nq; k++) s -= D[(size_t)rows[i] * nq + k] * d->qd[k];
      d->r[i] = s;
    }
    return impact_sliding(m, d, n, rows, impulse, err);
  }
  /* M̄ Δ − Dᵀ Λ = 0, D Δ = −D qd⁻ (r); with M̃ the first right-hand side is s Dᵀ r */
  for (int i = 0; i < n; i++) {
    double s = 0.0;
    for (int k = 0; k < nq; k++) s -= D[(size_t)rows[i] * nq + k] * d->qd[k];
    d->r[i] = s;
  }
  memset(d->tmp, 0, (size_t)nq * sizeof(double));
  mbd_mass_reg_rhs(m, d, n, rows, d->r, d->tmp);
  if ((rc = schur(m, d, n, rows, d->tmp, err))) {
    if (rc == MBD_ESINGULAR) mbd_err_prefix(err, "impact: ");
    return rc;
  }
  for (int i = 0; i < n; i++)
    for (int k = 0; k < nq; k++) d->r[i] -= D[(size_t)rows[i] * nq + k] * d->B[k];
  mbd_dense_chol_solve(n, d->S, n, 1, d->r, n);
  for (int k = 0; k < nq; k++) {
    double s = d->B[k];
    for (int i = 0; i < n; i++) s += d->B[(size_t)(1 + i) * nq + k] * d->r[i];
    d->qd[k] += s;
  }
  if (impulse) memcpy(impulse, d->r, (size_t)n * sizeof(double));
  return check_finite(m, d, d->qd, nq, "the post-impact velocity", err);
}

void mbd_positions(const mbd_model *m, mbd_data *d)
{
  eval_hoisted(d, MBD_HOIST_POS, m->tape_pos, d->pos);
}

void mbd_aux(const mbd_model *m, mbd_data *d)
{
  eval_hoisted(d, MBD_HOIST_AUX, m->tape_aux, d->aux);
}

void mbd_fails(const mbd_model *m, mbd_data *d)
{
  eval_hoisted(d, MBD_HOIST_FAIL, m->tape_fail, d->aux + m->aux.fails);
}

int mbd_guard(const mbd_model *m, const mbd_data *d, int c, int *holds, mbd_err *err)
{
  int k = m->contacts[c].guard;
  double v;
  *holds = 1;
  if (k < 0) return MBD_OK;
  v = d->aux[m->aux.guards + k];
  if (isnan(v))
    return mbd_err_set(err, MBD_ENONFINITE,
                       "t = %.9g: the guard of contact '%s' is not a number (NaN): it is neither "
                       "true nor false", d->t, m->contacts[c].name);
  *holds = v != 0.0;
  return MBD_OK;
}

double mbd_energy(const mbd_model *m, mbd_data *d)
{
  mbd_aux(m, d);
  return d->aux[m->aux.kinetic] + d->aux[m->aux.potential];
}

void mbd_anchor_contact(const mbd_model *m, mbd_data *d, int c)
{
  const mbd_contact *mc = &m->contacts[c];
  double *a = d->anchor + mc->anchor0;
  if (mc->n_anchor == 0) return;
  if (m->comp_velocity[mc->comp0 + 1]) {
    /* no equation uses it: the anchor records the footprint, the contact
     * point's x along the slope now (the step length between footprints) */
    eval_hoisted(d, MBD_HOIST_DRAW, m->tape_draw, d->draw);
    a[0] = d->draw[m->draw_contacts + 3 * c];
    return;
  }
  mbd_positions(m, d);
  /* anchor k belongs to component 1 + k, g_t = (x_c + r θ, p_x, p_z) −
   * anchor: shift each anchor by the current value */
  for (int k = 0; k < mc->n_anchor; k++) a[k] += d->pos[mc->comp0 + 1 + k];
}

/* Choose n dependent columns among the free ones of the n × nq matrix in
 * d->Dsub (row-major) by complete pivoting; writes them to d->dep. */
static int choose_dependent(const mbd_model *m, mbd_data *d, int n, const unsigned char *fixed)
{
  return mbd_dense_pick_columns(n, m->nq, d->Dsub, m->nq, fixed, d->S, d->cols, d->dep) ? MBD_ESINGULAR
                                                                                      : MBD_OK;
}

/* fmax(x, y) for x, y >= +0 or NaN, inline (gcc calls libm's fmax, as it
 * must keep its treatment of NaN: the other argument); once per rate in
 * every projection */
static inline double max_abs(double x, double y) { return x > y || y != y ? x : y; }

/* Dsub = D[rows, :], r = -g[rows] (or the velocity residual). */
static void gather_rows(const mbd_model *m, mbd_data *d, int n, const int *rows)
{
  int nq = m->nq;
  const double *D = d->pos + m->ncomp;
  for (int i = 0; i < n; i++)
    memcpy(d->Dsub + (size_t)i * nq, D + (size_t)rows[i] * nq, (size_t)nq * sizeof(double));
}

/* Solve Dsub[:, dep] x = r (n × n, LU in d->S) into x = r. */
static int solve_dep(const mbd_model *m, mbd_data *d, int n)
{
  int nq = m->nq;
  double *A = d->S;
  for (int k = 0; k < n; k++)
    for (int i = 0; i < n; i++) A[i + k * n] = d->Dsub[(size_t)i * nq + d->dep[k]];
  if (mbd_dense_lu(n, A, n, d->piv)) return MBD_ESINGULAR;
  mbd_dense_lu_solve(n, A, n, d->piv, 1, d->r, n);
  return MBD_OK;
}

/* The dependent-coordinate choice is remembered per row set (slot 0:
 * positions, 1: velocities) for unfixed projections. */
static int same_rows(const mbd_data *d, int n, const int *rows, int slot)
{
  return d->cache_n[slot] == n && memcmp(d->cache_rows[slot], rows, (size_t)n * sizeof(int)) == 0;
}

static void remember_rows(mbd_data *d, int n, const int *rows, int slot)
{
  d->cache_n[slot] = n;
  memcpy(d->cache_rows[slot], rows, (size_t)n * sizeof(int));
  memcpy(d->cache_dep + (slot ? d->cache_stride : 0), d->dep, (size_t)n * sizeof(int));
}

int mbd_project(const mbd_model *m, mbd_data *d, int npos, const int *prows, int nvel,
                const int *vrows, const unsigned char *fixed, mbd_err *err)
{
  int nq = m->nq, rc, it;
  double gmax = 0.0;
  d->dyn_valid = 0;
  if (m->n_velocity > 0 && npos > 0) {
    /* velocity-level rows have no position function: positions from the
     * holonomic rows alone */
    int n = 0;
    for (int i = 0; i < npos; i++)
      if (!m->comp_velocity[prows[i]]) d->hrow[n++] = prows[i];
    npos = n;
    prows = d->hrow;
  }
  if (npos > 0) {
    for (it = 0; it < 30; it++) {
      mbd_positions(m, d);
      gmax = 0.0;
      for (int i = 0; i < npos; i++) {
        double gi = d->pos[prows[i]];
        if (!isfinite(gi)) gmax = INFINITY;
        else if (fabs(gi) > gmax) gmax = fabs(gi);
        d->r[i] = -gi;
      }
      if (!isfinite(gmax)) break;
      if (gmax <= 1e-15) break;
      gather_rows(m, d, npos, prows);
      if (it == 0) {
        /* within a mode the dependent coordinates stay the same (the
         * paper's hip coordinates); choose them by pivoting once */
        int cached = !fixed && same_rows(d, npos, prows, 0);
        if (cached) {
          memcpy(d->dep, d->cache_dep, (size_t)npos * sizeof(int));
        } else if (choose_dependent(m, d, npos, fixed) != MBD_OK) {
          return mbd_err_set(err, MBD_ESINGULAR,
                             "t = %.9g: the constraints cannot be satisfied by the free coordinates "
                             "(dependent or degenerate constraint '%s')", d->t,
                             comp_contact(m, prows[npos - 1]));
        }
        if (cached && solve_dep(m, d, npos) != MBD_OK) {
          if (choose_dependent(m, d, npos, NULL) != MBD_OK) cached = -1;
          for (int i = 0; i < npos; i++) d->r[i] = -d->pos[prows[i]];
        } else if (cached) {
          goto solved;
        }
        if (!fixed && cached >= 0) remember_rows(d, npos, prows, 0);
      }
      if (solve_dep(m, d, npos) != MBD_OK)
        return mbd_err_set(err, MBD_ESINGULAR,
                           "t = %.9g: singular constraint Jacobian while projecting ('%s')", d->t,
                           comp_contact(m, prows[npos - 1]));
    solved:;
      double dmax = 0.0, qmax = 0.0;
      for (int k = 0; k < npos; k++) {
        d->q[d->dep[k]] += d->r[k];
        if (fabs(d->r[k]) > dmax) dmax = fabs(d->r[k]);
        if (fabs(d->q[d->dep[k]]) > qmax) qmax = fabs(d->q[d->dep[k]]);
      }
      if (dmax <= 1e-16 * (1.0 + qmax) && it > 0) {
        mbd_positions(m, d);
        gmax = 0.0;
        for (int i = 0; i < npos; i++)
          if (fabs(d->pos[prows[i]]) > gmax) gmax = fabs(d->pos[prows[i]]);
        break;
      }
    }
    if (!(gmax <= 1e-10))
      return mbd_err_set(err, MBD_ENOCONV,
                         "t = %.9g: the dependent coordinates do not converge (constraint '%s' "
                         "violated by %.3g)", d->t, comp_contact(m, prows[npos - 1]), gmax);
  }
  if (nvel > 0) {
    /* the position loop leaves d->pos evaluated at the final q */
    if (npos == 0) mbd_positions(m, d);
    gather_rows(m, d, nvel, vrows);
    /* D[:, dep] qd_dep = −D[:, ind] qd_ind : solve for the correction */
    double rmax = 0.0, vmax = 0.0;
    for (int i = 0; i < nvel; i++) {
      double s = 0.0;
      for (int k = 0; k < nq; k++) s += d->Dsub[(size_t)i * nq + k] * d->qd[k];
      d->r[i] = -s;
      rmax = max_abs(rmax, fabs(s));
    }
    for (int k = 0; k < nq; k++) vmax = max_abs(vmax, fabs(d->qd[k]));
    if (!isfinite(rmax) || rmax > 1e-16 * (1.0 + vmax)) {
      int cached = !fixed && same_rows(d, nvel, vrows, 1);
      if (!cached && choose_dependent(m, d, nvel, fixed ? fixed + nq : NULL) != MBD_OK)
        return mbd_err_set(err, MBD_ESINGULAR,
                           "t = %.9g: the velocity constraints cannot be satisfied by the free rates",
                           d->t);
      if (cached) memcpy(d->dep, d->cache_dep + nq, (size_t)nvel * sizeof(int));
      if ((rc = solve_dep(m, d, nvel)) != MBD_OK && cached) {
        /* the cached choice became degenerate: choose again */
        if (choose_dependent(m, d, nvel, NULL) == MBD_OK) rc = solve_dep(m, d, nvel);
      }
      if (rc != MBD_OK)
        return mbd_err_set(err, MBD_ESINGULAR, "t = %.9g: singular velocity constraints", d->t);
      if (!fixed) remember_rows(d, nvel, vrows, 1);
      for (int k = 0; k < nvel; k++) d->qd[d->dep[k]] += d->r[k];
    }
  }
  return MBD_OK;
}

int mbd_project_active(const mbd_model *m, mbd_data *d, mbd_err *err)
{
  int n = mbd_active_rows(m, d, d->rows);
  int *rows = d->rows;
  if (n == 0) return MBD_OK;
  /* d->rows is reused inside? no: mbd_project uses d->rows only via args */
  return mbd_project(m, d, n, rows, n, rows, NULL, err);
}

void mbd_section_relabel(const mbd_model *m, mbd_data *d)
{
  const int *sq = m->section.swap_q, *sc = m->section.swap_c;
  int nq = m->nq;
  /* the swaps are pairs (an involution): exchange each pair once */
  for (int i = 0; i < nq; i++) {
    int j = sq[i];
    if (j <= i) continue;
    double t = d->q[i];
    d->q[i] = d->q[j];
    d->q[j] = t;
    t = d->qd[i];
    d->qd[i] = d->qd[j];
    d->qd[j] = t;
  }
  for (int c = 0; c < m->nc; c++) {
    int e = sc[c];
    if (e <= c) continue;
    /* swapped contacts have as many anchors (checked at the <swap>) */
    for (int k = 0; k < m->contacts[c].n_anchor; k++) {
      double t = d->anchor[m->contacts[c].anchor0 + k];
      d->anchor[m->contacts[c].anchor0 + k] = d->anchor[m->contacts[e].anchor0 + k];
      d->anchor[m->contacts[e].anchor0 + k] = t;
    }
    double f = d->floor[c];
    d->floor[c] = d->floor[e];
    d->floor[e] = f;
    unsigned char a = d->active[c];
    d->active[c] = d->active[e];
    d->active[e] = a;
    signed char sl = d->slide[c];
    d->slide[c] = d->slide[e];
    d->slide[e] = sl;
    double f_mu = d->slide_mu[c];
    d->slide_mu[c] = d->slide_mu[e];
    d->slide_mu[e] = f_mu;
  }
  if (m->section.n_negate > 0) mbd_section_mirror(m, d->q, d->qd, d->anchor);
  d->dyn_valid = 0;
}

void mbd_section_mirror(const mbd_model *m, double *q, double *qd, double *anchor)
{
  for (int i = 0; i < m->nq; i++)
    if (m->section.neg_q[i]) {
      q[i] = -q[i];
      qd[i] = -qd[i];
    }
  for (int c = 0; c < m->nc; c++)
    if (m->contacts[c].anchor_z >= 0) {
      double *a = anchor + m->contacts[c].anchor0 + m->contacts[c].anchor_z;
      *a = -*a;
    }
}

int mbd_floor_ahead(const mbd_model *m, mbd_data *d, double level, mbd_err *err)
{
  if (!isfinite(level))
    return mbd_err_set(err, MBD_ENONFINITE, "%s: the floor level %g is not finite", m->file, level);
  for (int c = 0; c < m->nc; c++)
    if (m->contacts[c].is_foot && !d->active[c]) d->floor[c] = level;
  d->dyn_valid = 0;
  return MBD_OK;
}

int mbd_section_check(const mbd_model *m, const mbd_data *d, int *contact, mbd_err *err)
{
  for (int c = 0; c < m->nc; c++)
    if (!d->active[c] != !m->init_active[c]) {
      if (contact) *contact = c;
      return mbd_err_set(err, MBD_ENOCONV,
                         "the step ends with contact '%s' %s, but the section (<initial>) has it %s",
                         m->contacts[c].name, d->active[c] ? "active" : "inactive",
                         m->init_active[c] ? "active" : "inactive");
    }
  return MBD_OK;
}

/* Does the completed state respect the unilateral constraints?  Every
 * equation of an active contact holds (|g| <= STATE_TOL), and the gap of
 * every other contact is not negative (g >= -STATE_TOL), guard or not (a
 * guard decides which crossings during the motion are impacts — it lets a
 * compass walker's swing foot scuff through the floor at mid-stance — but a
 * run that starts inside the floor has crossed nothing).  A violation is
 * MBD_EDOMAIN naming the constraint and the amount: the step map is not
 * defined there. */
#define STATE_TOL 1e-9

static int check_state(const mbd_model *m, mbd_data *d, mbd_err *err)
{
  mbd_positions(m, d);
  for (int c = 0; c < m->nc; c++) {
    const mbd_contact *mc = &m->contacts[c];
    const char *kind = mc->kind == MBD_CONTACT_STOP ? "stop" : "contact";
    if (d->active[c]) {
      for (int k = 0; k < mc->ncomp; k++) {
        double g = d->pos[mc->comp0 + k];
        if (!(fabs(g) <= STATE_TOL))
          return mbd_err_set(err, MBD_EDOMAIN,
                             "%s '%s' is active but violated by %.3g (equation %d of %d)", kind,
                             mc->name, g, k + 1, mc->ncomp);
      }
      continue;
    }
    double g = d->pos[mc->comp0];
    if (g >= -STATE_TOL) continue;
    return mbd_err_set(err, MBD_EDOMAIN,
                       "%s '%s' is violated: its gap is %.6g (%s by %.3g), but it is neither "
                       "active nor touching", kind, mc->name, g,
                       mc->kind == MBD_CONTACT_STOP ? "past its limit" : "inside the floor", -g);
  }
  return MBD_OK;
}

int mbd_initial_state(const mbd_model *m, mbd_data *d, mbd_err *err)
{
  return mbd_section_state(m, d, 0, NULL, NULL, err);
}

/* The section's fixed flags (the given values, else the section's
 * independent variables, else what the model file gives) and its
 * projection rows: positions on the active contacts (all their holonomic
 * equations) and the touching ones (their gap), rates on the active ones
 * (all their equations, velocity-level ones included). */
static void section_rows(const mbd_model *m, int nv, const int *idx, unsigned char *fixed,
                         int *prows, int *np_, int *vrows, int *nvel)
{
  int nq = m->nq;
  memset(fixed, 0, 2 * (size_t)(unsigned)nq);
  if (nv > 0) {
    for (int i = 0; i < nv; i++) fixed[idx[i]] = 1;
  } else if (m->section.present && m->section.n_indep > 0) {
    for (int i = 0; i < m->section.n_indep; i++) fixed[m->section.indep[i]] = 1;
  } else {
    for (int i = 0; i < nq; i++) {
      fixed[i] = m->init_has_value[i];
      fixed[nq + i] = m->init_has_rate[i];
    }
  }
  *np_ = *nvel = 0;
  for (int c = 0; c < m->nc; c++) {
    const mbd_contact *mc = &m->contacts[c];
    if (m->init_active[c])
      for (int k = 0; k < mc->ncomp; k++) {
        if (!m->comp_velocity[mc->comp0 + k]) prows[(*np_)++] = mc->comp0 + k;
        vrows[(*nvel)++] = mc->comp0 + k;
      }
    else if (m->init_touching[c])
      prows[(*np_)++] = mc->comp0;   /* at zero gap, not enforced */
  }
}

int mbd_section_state(const mbd_model *m, mbd_data *d, int nv, const int *idx, const double *v,
                      mbd_err *err)
{
  return mbd_section_complete(m, d, nv, idx, v, NULL, err);
}

/* Does the section fix rates that its velocity constraints (vrows, with
 * d->pos at the section's q) make dependent?  Then MBD_EMODEL at the
 * <section> element, naming the independent rates whose release (any one
 * of them) lets the free rates satisfy the constraints, and the count of
 * freedoms.  MBD_OK when the rates are not the trouble (or the fixed set is
 * not the section's). */
static int section_rate_check(const mbd_model *m, mbd_data *d, int nvel, const int *vrows,
                              unsigned char *fixed, int section_fixed, mbd_err *err)
{
  int nq = m->nq, nrate = 0, ncand = 0;
  char nb[160], names[256], rates[512], cand[512];
  size_t kr = 0, kc = 0;
  if (nvel == 0 || !section_fixed) return MBD_OK;
  gather_rows(m, d, nvel, vrows);
  if (choose_dependent(m, d, nvel, fixed + nq) == MBD_OK) return MBD_OK;
  rates[0] = cand[0] = '\0';
  for (int i = 0; i < m->section.n_indep; i++) {
    int k = m->section.indep[i], w;
    if (k < nq) continue;
    nrate++;
    w = snprintf(rates + kr, sizeof rates - kr, "%s%s", kr ? " " : "",
                 mbd_model_state_name(m, k, nb, sizeof nb));
    if (w > 0 && (size_t)w < sizeof rates - kr) kr += (size_t)w;
    fixed[k] = 0;
    gather_rows(m, d, nvel, vrows);
    int ok = choose_dependent(m, d, nvel, fixed + nq) == MBD_OK;
    fixed[k] = 1;
    if (!ok) continue;
    w = snprintf(cand + kc, sizeof cand - kc, "%s'%s'", ncand ? " or " : "",
                 mbd_model_state_name(m, k, nb, sizeof nb));
    if (w > 0 && (size_t)w < sizeof cand - kc) kc += (size_t)w;
    ncand++;
  }
  rows_contacts(m, nvel, vrows, names, sizeof names);
  if (ncand == 0)
    return mbd_err_set(err, MBD_EMODEL,
                       "%s:%d: element section: the velocity constraints of the contacts active in "
                       "<initial> (%s) leave at most %d of the %d rates free, but the section names "
                       "%d independent rates (%s) that they do not leave free; make fewer rates "
                       "independent",
                       m->file, m->section.line, names, nq - nvel, nq, nrate, rates);
  return mbd_err_set(err, MBD_EMODEL,
                     "%s:%d: element section: independent rate %s is made dependent by the "
                     "velocity constraints of the contacts active in <initial> (%s): they leave "
                     "%d of the %d rates free, and the section fixes %d (%s); remove %s from "
                     "independent",
                     m->file, m->section.line, cand, names, nq - nvel, nq, nrate, rates,
                     ncand > 1 ? "one of them" : "it");
}

/* The fixed set of section_rows is the section's independent variables. */
static int is_section_fixed(const mbd_model *m, int nv, const int *idx)
{
  return m->section.present && m->section.n_indep > 0 && (nv == 0 || idx == m->section.indep);
}

static int section_complete(const mbd_model *m, mbd_data *d, int nv, const int *idx, const double *v,
                            const mbd_data *from, double behind, mbd_err *err);

int mbd_section_complete(const mbd_model *m, mbd_data *d, int nv, const int *idx, const double *v,
                         const mbd_data *from, mbd_err *err)
{
  return section_complete(m, d, nv, idx, v, from, 0.0, err);
}

int mbd_section_state_floor(const mbd_model *m, mbd_data *d, int nv, const int *idx, const double *v,
                            double behind, mbd_err *err)
{
  if (!isfinite(behind))
    return mbd_err_set(err, MBD_ENONFINITE, "%s: the floor level %g is not finite", m->file, behind);
  return section_complete(m, d, nv, idx, v, NULL, behind, err);
}

static int section_complete(const mbd_model *m, mbd_data *d, int nv, const int *idx, const double *v,
                            const mbd_data *from, double behind, mbd_err *err)
{
  int nq = m->nq;
  double *out = d->tmp;
  unsigned char *fixed = d->mask;
  d->t = 0.0;
  memset(d->q, 0, 2 * (size_t)(unsigned)nq * sizeof(double));
  if (from) memcpy(d->anchor, from->anchor, (size_t)m->n_anchor * sizeof(double));
  else memset(d->anchor, 0, (size_t)m->n_anchor * sizeof(double));
  /* the enforced feet on the floor at 0, the others `behind` */
  for (int c = 0; c < m->nc; c++)
    d->floor[c] = m->contacts[c].is_foot && !m->init_active[c] ? behind : 0.0;
  memcpy(d->active, m->init_active, (size_t)m->nc);
  memset(d->slide, 0, (size_t)m->nc);   /* every contact sticks at a section */
  for (int i = 0; i < nv; i++) {
    if (idx[i] < 0 || idx[i] >= 2 * nq) return mbd_err_set(err, MBD_EINVAL, "bad state index");
    if (!isfinite(v[i]))
      return mbd_err_set(err, MBD_ENONFINITE, "%s: section value %d is not finite", m->file, i);
    d->q[idx[i]] = v[i];
  }
  /* the cyclic coordinates that are not given stay where `from` has them */
  unsigned char *carry = d->mask + 2 * nq;
  memset(carry, 0, (size_t)(unsigned)nq);
  if (from)
    for (int j = 0; j < nq; j++) carry[j] = m->q_cyclic[j];
  for (int i = 0; i < nv; i++)
    if (idx[i] < nq) carry[idx[i]] = 0;
  for (int j = 0; j < nq; j++)
    if (carry[j]) d->q[j] = from->q[j];
  /* values may refer to other coordinates: iterate (acyclic: converges) */
  for (int pass = 0; pass <= 2 * nq + 1; pass++) {
    mbd_tape_eval(m->tape_init, d->in, out, d->work);
    for (int i = 0; i < nv; i++) out[idx[i]] = v[i];
    for (int j = 0; j < nq; j++)
      if (carry[j]) out[j] = from->q[j];
    int same = memcmp(out, d->q, 2 * (size_t)nq * sizeof(double)) == 0;
    memcpy(d->q, out, 2 * (size_t)nq * sizeof(double));
    if (same) break;
    if (pass == 2 * nq + 1)
      return mbd_err_set(err, MBD_ENAME, "%s: the initial values refer to each other in a cycle",
                         m->file);
  }
  for (int i = 0; i < 2 * nq; i++)
    if (!isfinite(d->q[i]))
      return mbd_err_set(err, MBD_ENONFINITE, "%s: initial value of %s%s is not finite", m->file,
                         m->q_names[i % nq], i < nq ? "" : "'");
  mbd_positions(m, d);
  int bad = nonfinite_contact(m, d->pos, NULL, m->ncomp, NULL);
  if (bad >= 0)
    return mbd_err_set(err, MBD_ENONFINITE, "%s:%d: contact '%s': %s in the %s", m->file,
                       m->contacts[bad].line, m->contacts[bad].name, undefined_hint,
                       nv > 0 ? "state at the section" : "initial state");
  int *prows = d->prow, *vrows = d->vrow, np_, nvel;
  section_rows(m, nv, idx, fixed, prows, &np_, vrows, &nvel);
  int rc = mbd_project(m, d, np_, prows, 0, NULL, fixed, err);
  if (rc == MBD_OK && nvel > 0) {
    rc = mbd_project(m, d, 0, NULL, nvel, vrows, fixed, err);
    /* d->pos is at the projected q: a section that fixes a rate the
     * velocity constraints make dependent is the model's error */
    if (rc == MBD_ESINGULAR) {
      int rc2 = section_rate_check(m, d, nvel, vrows, fixed, is_section_fixed(m, nv, idx), err);
      if (rc2) return rc2;
    }
  }
  /* an active contact rolling on the velocities has its footprint here */
  if (rc == MBD_OK && !from && m->n_velocity > 0)
    for (int c = 0; c < m->nc; c++)
      if (d->active[c]) mbd_anchor_contact(m, d, c);
  if (rc == MBD_OK) rc = check_state(m, d, err);
  if (rc) mbd_err_prefix(err, "%s: %s: ", m->file, nv > 0 ? "state at the section" : "initial state");
  d->dyn_valid = 0;
  return rc;
}

int mbd_section_roles(const mbd_model *m, mbd_data *d, unsigned char *held, mbd_err *err)
{
  int nq = m->nq, *prows = d->prow, *vrows = d->vrow, np_, nvel;
  unsigned char *fixed = d->mask;
  section_rows(m, m->section.present ? m->section.n_indep : 0,
               m->section.present ? m->section.indep : NULL, fixed, prows, &np_, vrows, &nvel);
  for (int i = 0; i < 2 * nq; i++) held[i] = fixed[i] ? MBD_HELD_INDEP : MBD_HELD_INITIAL;
  mbd_positions(m, d);
  d->dyn_valid = 0;
  if (np_ > 0) {
    gather_rows(m, d, np_, prows);
    if (choose_dependent(m, d, np_, fixed) != MBD_OK)
      return mbd_err_set(err, MBD_ESINGULAR, "%s: the section's constraints cannot be satisfied by "
                         "the free coordinates", m->file);
    for (int k = 0; k < np_; k++) held[d->dep[k]] = MBD_HELD_CONSTRAINT;
  }
  if (nvel > 0) {
    gather_rows(m, d, nvel, vrows);
    if (choose_dependent(m, d, nvel, fixed + nq) != MBD_OK) {
      int rc = section_rate_check(m, d, nvel, vrows, fixed, is_section_fixed(m, 0, NULL), err);
      if (rc) return rc;
      return mbd_err_set(err, MBD_ESINGULAR, "%s: the section's velocity constraints cannot be "
                         "satisfied by the free rates", m->file);
    }
    for (int k = 0; k < nvel; k++) held[nq + d->dep[k]] = MBD_HELD_CONSTRAINT;
  }
  for (int j = 0; j < nq; j++)
    if (held[j] == MBD_HELD_INITIAL && m->q_cyclic[j]) held[j] = MBD_HELD_CYCLIC;
  return MBD_OK;
}
