/* libmbd/engine/tangent.c — tangents of the forward dynamics, the impact map
 * and the projections (see tangent.h for the equations). */
#include "libmbd/engine/tangent.h"

#include <math.h>
#include <string.h>

#include "libmbd/util/alloc.h"
#include "libmbd/util/dense.h"

struct mbd_tangent_ws {
  double *out, *dout;     /* max(dyn.n, ncomp (nq + 1)) each: tape values, tangents */
  double *din;            /* nin */
  int chunk;              /* directions per batched solve: 1 + ncomp (mbd_la_reserve) */
  double *b;              /* nq × chunk */
  double *x;              /* nq */
  double *c;              /* ncomp × chunk */
  double *A;              /* max(ncomp, nq)^2: LU of D_dep, pivoting copy */
  double *Dsub;           /* ncomp × nq */
  int *piv, *cols;        /* nq + ncomp */
  int *arows, *depq, *depv; /* ncomp: enforced rows, dependent coordinates and rates */
  int *hrows;             /* ncomp: the holonomic ones of a projection's position rows */
};

mbd_tangent_ws *mbd_tangent_ws_alloc(const mbd_model *m, mbd_err *err)
{
  size_t nq = (size_t)m->nq, ncomp = (size_t)m->ncomp, nin = (size_t)m->nin;
  size_t nout = (size_t)m->dyn.n, npos = ncomp * (nq + 1), big = nq > ncomp ? nq : ncomp;
  if (npos > nout) nout = npos;
  mbd_tangent_ws *w = mbd_calloc(1, sizeof *w);
  if (!w) goto oom;
  w->out = mbd_calloc(nout + 1, sizeof(double));
  w->dout = mbd_calloc(nout + 1, sizeof(double));
  w->din = mbd_calloc(nin + 1, sizeof(double));
  w->chunk = 1 + m->ncomp;
  w->b = mbd_calloc(nq * (size_t)w->chunk + 1, sizeof(double));
  w->x = mbd_calloc(nq + 1, sizeof(double));
  w->c = mbd_calloc(ncomp * (size_t)w->chunk + 1, sizeof(double));
  w->A = mbd_calloc(big * big + 1, sizeof(double));
  w->Dsub = mbd_calloc(ncomp * nq + 1, sizeof(double));
  w->piv = mbd_calloc(nq + ncomp + 1, sizeof(int));
  w->cols = mbd_calloc(nq + ncomp + 1, sizeof(int));
  w->arows = mbd_calloc(ncomp + 1, sizeof(int));
  w->hrows = mbd_calloc(ncomp + 1, sizeof(int));
  w->depq = mbd_calloc(ncomp + nq + 1, sizeof(int));
  w->depv = mbd_calloc(ncomp + nq + 1, sizeof(int));
  if (!w->out || !w->dout || !w->din || !w->b || !w->x || !w->c || !w->A || !w->Dsub || !w->piv ||
      !w->cols || !w->arows || !w->hrows || !w->depq || !w->depv)
    goto oom;
  return w;
oom:
  mbd_tangent_ws_free(w);
  mbd_err_set(err, MBD_ENOMEM, "out of memory allocating the tangent workspace");
  return NULL;
}

void mbd_tangent_ws_free(mbd_tangent_ws *w)
{
  if (!w) return;
  mbd_free(w->out);
  mbd_free(w->dout);
  mbd_free(w->din);
  mbd_free(w->b);
  mbd_free(w->x);
  mbd_free(w->c);
  mbd_free(w->A);
  mbd_free(w->Dsub);
  mbd_free(w->piv);
  mbd_free(w->cols);
  mbd_free(w->arows);
  mbd_free(w->hrows);
  mbd_free(w->depq);
  mbd_free(w->depv);
  mbd_free(w);
}

void mbd_mbar_matvec(const mbd_model *m, const double *mbar, const double *x, double *y)
{
  for (int j = 0; j < m->nq; j++)
    for (int p = m->mbar_colptr[j]; p < m->mbar_colptr[j + 1]; p++) {
      int i = m->mbar_rowidx[p];
      y[i] += mbar[p] * x[j];
      if (i != j) y[j] += mbar[p] * x[i];
    }
}

/* With the mass part factorised for these rows (M̄, or M̃: see
 * mbd_mass_solve), Y = d->B columns 1..n (its inverse times D_rowsᵀ) and the
 * Cholesky factor of S in d->S: solve M̄ x − D_rowsᵀ μ = b, D_rows x = c for
 * nt right-hand sides at once (b: nq × nt, c: n × nt, column-major), in
 * place: b becomes x, c becomes μ.  When base is not NULL, column k of base
 * (stride ldbase) is added to M̄⁻¹ b first (x = base + M̄⁻¹ b + Y μ). */
static int saddle(const mbd_model *m, mbd_data *d, int n, const int *rows, const double *D,
                  int nt, const double *base, size_t ldbase, double *b, double *c, mbd_err *err)
{
  int nq = m->nq, rc;
  if (d->reg_s != 0.0)   /* M̃ = M̄ + s DᵀD factorised: b += s Dᵀ (c − D base) */
    for (int t = 0; t < nt; t++) {
      double *bt = b + (size_t)t * nq;
      const double *ct = c + (size_t)t * n, *bs = base ? base + (size_t)t * ldbase : NULL;
      for (int i = 0; i < n; i++) {
        const double *Di = D + (size_t)rows[i] * nq;
        double ce = ct[i];
        if (bs)
          for (int k = 0; k < nq; k++) ce -= Di[k] * bs[k];
        ce *= d->reg_s;
        for (int k = 0; k < nq; k++) bt[k] += ce * Di[k];
      }
    }
  if ((rc = mbd_mass_solve(m, d, nt, b, err)) != MBD_OK) return rc;
  for (int t = 0; t < nt; t++) {
    double *bt = b + (size_t)t * nq, *ct = c + (size_t)t * n;
    if (base)
      for (int k = 0; k < nq; k++) bt[k] += base[(size_t)t * ldbase + k];
    for (int i = 0; i < n; i++) {
      const double *Di = D + (size_t)rows[i] * nq;
      double s = ct[i];
      for (int k = 0; k < nq; k++) s -= Di[k] * bt[k];
      ct[i] = s;
    }
  }
  if (n > 0) mbd_dense_chol_solve(n, d->S, n, nt, c, n);
  for (int t = 0; t < nt; t++) {
    double *bt = b + (size_t)t * nq, *ct = c + (size_t)t * n;
    for (int k = 0; k < nq; k++) {
      double s = bt[k];
      for (int i = 0; i < n; i++) s += d->B[(size_t)(1 + i) * nq + k] * ct[i];
      bt[k] = s;
    }
  }
  return MBD_OK;
}

int mbd_forward_tangents(const mbd_model *m, mbd_data *d, mbd_tangent_ws *w, int nt,
                         const double *din, size_t ldin, double *dqdd, size_t ldq,
                         double *dlambda, size_t ldl, mbd_err *err)
{
  int nq = m->nq, rc;
  if (!d->dyn_valid)
    return mbd_err_set(err, MBD_EINVAL, "forward tangent: mbd_forward must be called first");
  for (int c = 0; c < m->nc; c++)   /* its Schur complement is an LU, not this Cholesky */
    if (d->slide[c] && d->active[c])
      return mbd_err_set(err, MBD_EINVAL,
                         "t = %.9g: contact '%s' slides: the tangents (the exact Jacobian) are not "
                         "carried through Coulomb sliding (--jacobian central differences the map "
                         "instead)", d->t, m->contacts[c].name);
  const double *D = d->dyn + m->dyn.D;
  const double *dM = w->dout + m->dyn.mbar, *df = w->dout + m->dyn.fbar;
  const double *dD = w->dout + m->dyn.D, *dD2 = w->dout + m->dyn.D2;
  int n = mbd_active_rows(m, d, w->cols);
  const int *rows = w->cols;
  for (int t0 = 0; t0 < nt; t0 += w->chunk) {
    int nb = nt - t0 < w->chunk ? nt - t0 : w->chunk;
    for (int t = 0; t < nb; t++) {
      double *b = w->b + (size_t)t * nq, *c = w->c + (size_t)t * n;
      mbd_tape_eval_tangent(m->tape_dyn, d->in, din + (size_t)(t0 + t) * ldin, w->out, w->dout,
                            d->work);
      /* b = δf̄ + δDᵀλ − δM̄ q̈ */
      for (int k = 0; k < nq; k++) b[k] = df[k];
      for (int i = 0; i < n; i++) {
        double l = d->lambda[rows[i]];
        const double *dDi = dD + (size_t)rows[i] * nq;
        for (int k = 0; k < nq; k++) b[k] += dDi[k] * l;
      }
      for (int k = 0; k < nq; k++) w->x[k] = -d->qdd[k];
      mbd_mbar_matvec(m, dM, w->x, b);
      /* c = −δD2 − δD q̈ */
      for (int i = 0; i < n; i++) {
        const double *dDi = dD + (size_t)rows[i] * nq;
        double s = -dD2[rows[i]];
        for (int k = 0; k < nq; k++) s -= dDi[k] * d->qdd[k];
        c[i] = s;
      }
    }
    if ((rc = saddle(m, d, n, rows, D, nb, NULL, 0, w->b, w->c, err)) != MBD_OK) return rc;
    for (int t = 0; t < nb; t++) {
      memcpy(dqdd + (size_t)(t0 + t) * ldq, w->b + (size_t)t * nq, (size_t)nq * sizeof(double));
      if (dlambda) {
        double *dl = dlambda + (size_t)(t0 + t) * ldl;
        memset(dl, 0, (size_t)m->ncomp * sizeof(double));
        for (int i = 0; i < n; i++) dl[rows[i]] = w->c[(size_t)t * n + i];
      }
    }
  }
  return MBD_OK;
}

int mbd_forward_tangent(const mbd_model *m, mbd_data *d, mbd_tangent_ws *w, const double *din,
                        double *dqdd, double *dlambda, mbd_err *err)
{
  return mbd_forward_tangents(m, d, w, 1, din, 0, dqdd, 0, dlambda, 0, err);
}

int mbd_impact_tangent(const mbd_model *m, mbd_data *d, mbd_tangent_ws *w, int n,
                       const int *rows, const double *qd_minus, const double *impulse,
                       const double *din, double *dqd_plus, double *dimpulse, mbd_err *err)
{
  int nq = m->nq, rc;
  mbd_tape_eval_tangent(m->tape_dyn, d->in, din, w->out, w->dout, d->work);
  const double *D = d->dyn + m->dyn.D;
  const double *dM = w->dout + m->dyn.mbar, *dD = w->dout + m->dyn.D;
  /* b = δDᵀΛ − δM̄ (qd⁺ − qd⁻) */
  memset(w->b, 0, (size_t)nq * sizeof(double));
  for (int i = 0; i < n; i++) {
    const double *dDi = dD + (size_t)rows[i] * nq;
    for (int k = 0; k < nq; k++) w->b[k] += dDi[k] * impulse[i];
  }
  for (int k = 0; k < nq; k++) w->x[k] = qd_minus[k] - d->qd[k];
  mbd_mbar_matvec(m, dM, w->x, w->b);
  /* c = −δD qd⁺ */
  for (int i = 0; i < n; i++) {
    const double *dDi = dD + (size_t)rows[i] * nq;
    double s = 0.0;
    for (int k = 0; k < nq; k++) s -= dDi[k] * d->qd[k];
    w->c[i] = s;
  }
  /* x = δqd⁻ + M̄⁻¹ b + Y μ */
  if ((rc = saddle(m, d, n, rows, D, 1, din + nq, 0, w->b, w->c, err)) != MBD_OK) return rc;
  memcpy(dqd_plus, w->b, (size_t)nq * sizeof(double));
  if (dimpulse) memcpy(dimpulse, w->c, (size_t)n * sizeof(double));
  return MBD_OK;
}

/* The projection's own choice (mbd_dense_pick_columns, as engine.c). */
int mbd_project_choose(const mbd_model *m, mbd_data *d, mbd_tangent_ws *w, int n,
                       const int *rows, const unsigned char *fixed, int *dep, mbd_err *err)
{
  int nq = m->nq, nfree = 0;
  if (n == 0) return MBD_OK;
  mbd_positions(m, d);
  const double *Dall = d->pos + m->ncomp;
  for (int i = 0; i < n; i++)
    memcpy(w->Dsub + (size_t)i * nq, Dall + (size_t)rows[i] * nq, (size_t)nq * sizeof(double));
  for (int j = 0; j < nq; j++) nfree += !fixed || !fixed[j];
  if (nfree < n)
    return mbd_err_set(err, MBD_ESINGULAR, "projection tangent: fewer free coordinates than rows");
  if (mbd_dense_pick_columns(n, nq, w->Dsub, nq, fixed, w->A, w->cols, dep))
    return mbd_err_set(err, MBD_ESINGULAR,
                       "projection tangent: the constraints are degenerate at t = %.9g", d->t);
  return MBD_OK;
}

/* LU of D_rows[:, dep] at the state of d (positions evaluated). */
static int factor_dep(const mbd_model *m, mbd_data *d, mbd_tangent_ws *w, int n, const int *rows,
                      const int *dep, mbd_err *err)
{
  int nq = m->nq;
  mbd_positions(m, d);
  const double *Dall = d->pos + m->ncomp;
  for (int k = 0; k < n; k++)
    for (int i = 0; i < n; i++) w->A[i + k * n] = Dall[(size_t)rows[i] * nq + dep[k]];
  if (mbd_dense_lu(n, w->A, n, w->piv))
    return mbd_err_set(err, MBD_ESINGULAR,
                       "projection tangent: singular constraint Jacobian at t = %.9g", d->t);
  return MBD_OK;
}

int mbd_project_tangent_q(const mbd_model *m, mbd_data *d, mbd_tangent_ws *w, int n,
                          const int *rows, const int *dep, int nt, double *dy, size_t ld,
                          mbd_err *err)
{
  int rc;
  if (n == 0) return MBD_OK;
  if ((rc = factor_dep(m, d, w, n, rows, dep, err)) != MBD_OK) return rc;
  for (int t = 0; t < nt; t++) {
    double *v = dy + (size_t)t * ld;
    for (int k = 0; k < n; k++) v[dep[k]] = 0.0;
    mbd_tape_eval_tangent(m->tape_pos, d->in, v, w->out, w->dout, d->work);
    for (int i = 0; i < n; i++) w->c[i] = -w->dout[rows[i]];
    mbd_dense_lu_solve(n, w->A, n, w->piv, 1, w->c, n);
    for (int k = 0; k < n; k++) v[dep[k]] = w->c[k];
  }
  return MBD_OK;
}

int mbd_project_tangent_qd(const mbd_model *m, mbd_data *d, mbd_tangent_ws *w, int n,
                           const int *rows, const int *dep, int nt, double *dy, size_t ld,
                           mbd_err *err)
{
  int nq = m->nq, rc;
  if (n == 0) return MBD_OK;
  if ((rc = factor_dep(m, d, w, n, rows, dep, err)) != MBD_OK) return rc;
  const double *Dall = d->pos + m->ncomp;
  for (int t = 0; t < nt; t++) {
    double *v = dy + (size_t)t * ld;
    for (int k = 0; k < n; k++) v[nq + dep[k]] = 0.0;
    /* δD along (δq, δp, δanchor) */
    mbd_tape_eval_tangent(m->tape_pos, d->in, v, w->out, w->dout, d->work);
    const double *dD = w->dout + m->ncomp;
    for (int i = 0; i < n; i++) {
      const double *Di = Dall + (size_t)rows[i] * nq, *dDi = dD + (size_t)rows[i] * nq;
      double s = 0.0;
      for (int k = 0; k < nq; k++) s += Di[k] * v[nq + k] + dDi[k] * d->qd[k];
      w->c[i] = -s;
    }
    mbd_dense_lu_solve(n, w->A, n, w->piv, 1, w->c, n);
    for (int k = 0; k < n; k++) v[nq + dep[k]] = w->c[k];
  }
  return MBD_OK;
}

/* The dependent set that mbd_project (unfixed) uses for these rows: the one
 * it remembers for the row set in d (slot 0 positions, 1 rates), else its
 * own choice by complete pivoting at the current q. */
static int projection_dep(const mbd_model *m, mbd_data *d, mbd_tangent_ws *w, int slot, int n,
                          const int *rows, int *dep, mbd_err *err)
{
  if (d->cache_n[slot] == n && memcmp(d->cache_rows[slot], rows, (size_t)n * sizeof(int)) == 0) {
    memcpy(dep, d->cache_dep + (slot ? d->cache_stride : 0), (size_t)n * sizeof(int));
    return MBD_OK;
  }
  return mbd_project_choose(m, d, w, n, rows, NULL, dep, err);
}

int mbd_project_tangents(const mbd_model *m, mbd_data *d, mbd_tangent_ws *w, int npos,
                         const int *prows, int nvel, const int *vrows, int nt, double *dy,
                         size_t ld, mbd_err *err)
{
  int rc;
  if ((rc = mbd_project(m, d, npos, prows, nvel, vrows, NULL, err)) != MBD_OK) return rc;
  /* the positions are projected onto the holonomic rows alone (a
   * velocity-level row has no position function): so are their tangents */
  if (m->n_velocity > 0) {
    int k = 0;
    for (int i = 0; i < npos; i++)
      if (!m->comp_velocity[prows[i]]) w->hrows[k++] = prows[i];
    npos = k;
    prows = w->hrows;
  }
  /* A projection that moved q (or qd) chose its dependent set at the state
   * before and remembers it for these rows; one that did not move them
   * chooses nothing, and the choice at the (unchanged) state is its own. */
  if (npos > 0) {
    if ((rc = projection_dep(m, d, w, 0, npos, prows, w->depq, err)) != MBD_OK) return rc;
    if ((rc = mbd_project_tangent_q(m, d, w, npos, prows, w->depq, nt, dy, ld, err)) != MBD_OK)
      return rc;
  }
  if (nvel > 0) {
    if ((rc = projection_dep(m, d, w, 1, nvel, vrows, w->depv, err)) != MBD_OK) return rc;
    if ((rc = mbd_project_tangent_qd(m, d, w, nvel, vrows, w->depv, nt, dy, ld, err)) != MBD_OK)
      return rc;
  }
  d->dyn_valid = 0;
  return MBD_OK;
}

int mbd_project_active_tangents(const mbd_model *m, mbd_data *d, mbd_tangent_ws *w, int nt,
                                double *dy, size_t ld, mbd_err *err)
{
  int n = mbd_active_rows(m, d, w->arows);
  if (n == 0) return MBD_OK;
  return mbd_project_tangents(m, d, w, n, w->arows, n, w->arows, nt, dy, ld, err);
}
