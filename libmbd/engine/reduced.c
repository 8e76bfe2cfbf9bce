/* libmbd/engine/reduced.c — forward dynamics from a mode's reduced
 * equations (reduced.h). */
#include "libmbd/engine/reduced.h"

#include <math.h>
#include <string.h>

const mbd_reduced *mbd_reduced_mode(const mbd_model *m, const mbd_data *d)
{
  unsigned mask = 0;
  if (m->n_red == 0) return NULL;
  for (int c = 0; c < m->nc; c++) mask |= (unsigned)(d->active[c] != 0) << c;
  for (int k = 0; k < m->n_red; k++)
    if (m->red[k].mask == mask) return &m->red[k];
  return NULL;
}

#define RED_MAX 16   /* coordinates (reduce.c's RED_MAX_NQ) */

int mbd_forward_reduced(const mbd_model *m, mbd_data *d, const mbd_reduced *r)
{
  const int ni = r->ni, nd = r->nd;
  double *o = d->red, L[RED_MAX * RED_MAX], x[RED_MAX], fin = 0.0;
  mbd_tape_eval(r->tape, d->in, o, d->work);
  d->dyn_valid = 0;
  /* M_r = L Lᵀ (lower triangle row by row), then L Lᵀ x = f_r */
  const double *A = o + r->Mr;
  for (int i = 0, p = 0; i < ni; i++)
    for (int j = 0; j <= i; j++, p++) {
      double s = A[p];
      for (int k = 0; k < j; k++) s -= L[i * RED_MAX + k] * L[j * RED_MAX + k];
      if (i == j) {
        if (!(s > 0.0)) return 1;
        L[i * RED_MAX + i] = sqrt(s);
      } else {
        L[i * RED_MAX + j] = s / L[j * RED_MAX + j];
      }
    }
  for (int i = 0; i < ni; i++) {
    double s = o[r->fr + i];
    for (int k = 0; k < i; k++) s -= L[i * RED_MAX + k] * x[k];
    x[i] = s / L[i * RED_MAX + i];
  }
  for (int i = ni - 1; i >= 0; i--) {
    double s = x[i];
    for (int k = i + 1; k < ni; k++) s -= L[k * RED_MAX + i] * x[k];
    x[i] = s / L[i * RED_MAX + i];
  }
  for (int i = 0; i < ni; i++) fin += x[i];
  /* q̈_D = T_D q̈_I + c_D, λ = LA q̈_I + Lb */
  double qddD[RED_MAX], lam[RED_MAX];
  for (int a = 0; a < nd; a++) {
    double s = o[r->cD + a], l = o[r->Lb + a];
    for (int k = 0; k < ni; k++) {
      s += o[r->TD + a * ni + k] * x[k];
      l += o[r->LA + a * ni + k] * x[k];
    }
    qddD[a] = s;
    lam[a] = l;
    fin += s + l + o[r->G + a] + o[r->Gd + a];
  }
  if (!isfinite(fin)) return 1;
  for (int i = 0; i < ni; i++) d->qdd[r->qi[i]] = x[i];
  memset(d->lambda, 0, (size_t)m->ncomp * sizeof(double));
  for (int a = 0; a < nd; a++) {
    d->qdd[r->qdep[a]] = qddD[a];
    d->lambda[r->rows[a]] = lam[a];
  }
  return 0;
}

void mbd_reduced_complete(const mbd_model *m, mbd_data *d, const mbd_reduced *r)
{
  (void)m;
  for (int a = 0; a < r->nd; a++) {
    d->q[r->qdep[a]] = d->red[r->G + a];
    d->qd[r->qdep[a]] = d->red[r->Gd + a];
  }
}
