/* libmbd/engine/reduced.c — forward dynamics from a mode's reduced
 * equations (reduced.h). */
#include "libmbd/engine/reduced.h"

#include <math.h>
#include <string.h>

#include "libmbd/util/dense.h"

#define RED_MAX 16   /* coordinates (libmbd/compile/reduce.c) */

const mbd_reduced *mbd_reduced_mode(const mbd_model *m, const mbd_data *d)
{
  unsigned mask = 0;
  if (m->n_red == 0) return NULL;
  for (int c = 0; c < m->nc; c++) mask |= (unsigned)(d->active[c] != 0) << c;
  for (int k = 0; k < m->n_red; k++)
    if (m->red[k].mask == mask) return &m->red[k];
  return NULL;
}

/* q̈ and λ into d from the run tape's outputs o (d->red, or another data's
 * at the same independent state); 0, or 1 when the general path must
 * decide (d unchanged then) */
static int run_results(const mbd_model *m, mbd_data *d, const mbd_reduced *r, const double *o)
{
  const int nq = m->nq, nd = r->nd;
  const double *lam = o + r->lam;
  double A[RED_MAX * RED_MAX], b[RED_MAX];
  /* the tape solved M_r q̈_I = f_r by L diag(piv) Lᵀ; its check output is
   * finite exactly when every pivot is positive and the results are finite */
  if (!isfinite(o[r->chk])) return 1;
  if (r->lam_solve) {
    /* Cᵀ λ = r_D (C row-major is Cᵀ column-major) */
    int piv[RED_MAX];
    memcpy(A, o + r->Cv, (size_t)nd * nd * sizeof(double));
    memcpy(b, lam, (size_t)nd * sizeof(double));
    if (mbd_dense_lu(nd, A, nd, piv)) return 1;
    mbd_dense_lu_solve(nd, A, nd, piv, 1, b, nd);
    for (int a = 0; a < nd; a++)
      if (!isfinite(b[a])) return 1;
    lam = b;
  }
  for (int i = 0; i < nq; i++) d->qdd[i] = o[r->qdd + i];
  for (int i = 0; i < m->ncomp; i++) d->lambda[i] = 0.0;
  for (int a = 0; a < nd; a++) d->lambda[r->rows[a]] = lam[a];
  return 0;
}

int mbd_forward_reduced(const mbd_model *m, mbd_data *d, const mbd_reduced *r)
{
  mbd_eval_hoisted(d, &d->red_hoist[3 * (r - m->red)], r->tape, d->red);
  d->dyn_valid = 0;
  return run_results(m, d, r, d->red);
}

void mbd_reduced_refresh(const mbd_model *m, mbd_data *d, const mbd_reduced *r)
{
  mbd_hoist_refresh(d, &d->red_hoist[3 * (r - m->red)], r->tape);
  mbd_hoist_refresh(d, &d->red_hoist[3 * (r - m->red) + 2], r->tape_stage);
}

/* the completion of d from run-tape outputs o */
static void complete_from(const mbd_model *m, mbd_data *d, const mbd_reduced *r, const double *o)
{
  memcpy(d->pos, o + r->pos, (size_t)m->ncomp * ((size_t)m->nq + 1) * sizeof(double));
  for (int a = 0; a < r->nd; a++) {
    d->q[r->qdep[a]] = o[r->G + a];
    d->qd[r->qdep[a]] = o[r->Gd + a];
  }
}

int mbd_reduced_take(const mbd_model *m, mbd_data *d, const mbd_data *w, const mbd_reduced *r)
{
  int rc = run_results(m, d, r, w->red);
  d->dyn_valid = 0;
  complete_from(m, d, r, w->red);
  return rc;
}

int mbd_forward_reduced_stage(const mbd_model *m, mbd_data *d, const mbd_reduced *r)
{
  const double *o = d->red;
  mbd_eval_hoisted(d, &d->red_hoist[3 * (r - m->red) + 2], r->tape_stage, d->red);
  d->dyn_valid = 0;
  if (!isfinite(o[r->schk])) return 1;
  for (int k = 0; k < r->ni; k++) d->qdd[r->qi[k]] = o[k];
  return 0;
}

void mbd_reduced_complete(const mbd_model *m, mbd_data *d, const mbd_reduced *r)
{
  complete_from(m, d, r, d->red);
}

void mbd_reduced_positions(const mbd_model *m, mbd_data *d, const mbd_reduced *r)
{
  const double *o = d->red;
  mbd_eval_hoisted(d, &d->red_hoist[3 * (r - m->red) + 1], r->tape_pos, d->red);
  d->dyn_valid = 0;
  memcpy(d->pos, o + r->ppos, (size_t)m->ncomp * ((size_t)m->nq + 1) * sizeof(double));
  for (int a = 0; a < r->nd; a++) {
    d->q[r->qdep[a]] = o[r->pG + a];
    d->qd[r->qdep[a]] = o[r->pGd + a];
  }
}

void mbd_reduced_tangent(const mbd_model *m, mbd_data *d, const mbd_reduced *r,
                         const double *din, double *out, double *dout)
{
  (void)m;
  mbd_tape_eval_tangent(r->tape_tan, d->in, din, out, dout, d->work);
}

void mbd_reduced_tangents(const mbd_model *m, mbd_data *d, const mbd_reduced *r, int nt,
                          const double *din, size_t ldin, double *out, double *dout, size_t ldout)
{
  (void)m;
  mbd_tape_eval_tangents(r->tape_tan, d->in, nt, din, ldin, out, dout, ldout, d->work);
}

void mbd_reduced_complete_tangent(const mbd_model *m, mbd_data *d, const mbd_reduced *r,
                                  double *din, double *out, double *dout)
{
  mbd_tape_eval_tangent(r->tape_pos, d->in, din, out, dout, d->work);
  for (int a = 0; a < r->nd; a++) {
    din[r->qdep[a]] = dout[r->pG + a];
    din[m->nq + r->qdep[a]] = dout[r->pGd + a];
  }
}
