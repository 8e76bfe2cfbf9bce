/* libmbd/util/dense.c — small dense Cholesky and LU (see dense.h). */
#include "libmbd/util/dense.h"

#include <math.h>
#include <stddef.h>

int mbd_dense_chol(int n, double *A, int lda) { return mbd_dense_chol_rel(n, A, lda, 0.0); }

int mbd_dense_chol_rel(int n, double *A, int lda, double rtol)
{
  for (int j = 0; j < n; j++) {
    double d = A[j + j * lda], d0 = d;
    for (int k = 0; k < j; k++) d -= A[j + k * lda] * A[j + k * lda];
    if (!(d > 0.0) || (rtol > 0.0 && !(d > rtol * d0))) return j + 1;   /* also catches NaN */
    d = sqrt(d);
    A[j + j * lda] = d;
    for (int i = j + 1; i < n; i++) {
      double s = A[i + j * lda];
      for (int k = 0; k < j; k++) s -= A[i + k * lda] * A[j + k * lda];
      A[i + j * lda] = s / d;
    }
  }
  return 0;
}

int mbd_dense_chol_null(int n, const double *L, int lda, int bad, double *x)
{
  int j = bad - 1, imax = j;
  for (int i = 0; i < n; i++) x[i] = 0.0;
  if (j < 0 || j >= n) return 0;
  x[j] = 1.0;
  /* the leading block is L11 L11ᵀ with its column j = L11 l (l: row j of
   * L so far): L11ᵀ y = −l, x = [y; 1] */
  for (int i = j - 1; i >= 0; i--) {
    double s = -L[j + i * lda];
    for (int k = i + 1; k < j; k++) s -= L[k + i * lda] * x[k];
    x[i] = s / L[i + i * lda];
  }
  for (int i = 0; i < j; i++)
    if (fabs(x[i]) > fabs(x[imax])) imax = i;
  return imax;
}

void mbd_dense_chol_solve(int n, const double *L, int lda, int nrhs, double *B, int ldb)
{
  for (int r = 0; r < nrhs; r++) {
    double *b = B + r * ldb;
    for (int i = 0; i < n; i++) {          /* L y = b */
      double s = b[i];
      for (int k = 0; k < i; k++) s -= L[i + k * lda] * b[k];
      b[i] = s / L[i + i * lda];
    }
    for (int i = n - 1; i >= 0; i--) {     /* Lᵀ x = y */
      double s = b[i];
      for (int k = i + 1; k < n; k++) s -= L[k + i * lda] * b[k];
      b[i] = s / L[i + i * lda];
    }
  }
}

/* mbd_dense_lu for n = 2, the operations of the loops below in their order
 * (the projection onto a rolling foot's two rows solves one such system per
 * step, twice: the loops' bookkeeping cost more than the arithmetic) */
static int lu2(double *A, int lda, int *piv)
{
  double *c1 = A + lda, amax = 0.0;
  if (fabs(A[0]) > amax) amax = fabs(A[0]);
  if (fabs(A[1]) > amax) amax = fabs(A[1]);
  if (fabs(c1[0]) > amax) amax = fabs(c1[0]);
  if (fabs(c1[1]) > amax) amax = fabs(c1[1]);
  if (!(amax > 0.0) || !isfinite(amax)) return 1;
  int p = fabs(A[1]) > fabs(A[0]);
  piv[0] = p;
  if (fabs(A[p]) <= 1e-14 * amax) return 1;
  if (p) {
    double t = A[0];
    A[0] = A[1];
    A[1] = t;
    t = c1[0];
    c1[0] = c1[1];
    c1[1] = t;
  }
  double l = A[1] / A[0];
  A[1] = l;
  c1[1] -= l * c1[0];
  piv[1] = 1;
  if (fabs(c1[1]) <= 1e-14 * amax) return 2;
  return 0;
}

int mbd_dense_lu(int n, double *A, int lda, int *piv)
{
  if (n == 2) return lu2(A, lda, piv);
  double amax = 0.0;
  for (int j = 0; j < n; j++)
    for (int i = 0; i < n; i++)
      if (fabs(A[i + j * lda]) > amax) amax = fabs(A[i + j * lda]);
  if (!(amax > 0.0) || !isfinite(amax)) return 1;
  for (int j = 0; j < n; j++) {
    int p = j;
    for (int i = j + 1; i < n; i++)
      if (fabs(A[i + j * lda]) > fabs(A[p + j * lda])) p = i;
    piv[j] = p;
    if (fabs(A[p + j * lda]) <= 1e-14 * amax) return j + 1;
    if (p != j)
      for (int k = 0; k < n; k++) {
        double t = A[j + k * lda];
        A[j + k * lda] = A[p + k * lda];
        A[p + k * lda] = t;
      }
    for (int i = j + 1; i < n; i++) {
      double l = A[i + j * lda] / A[j + j * lda];
      A[i + j * lda] = l;
      for (int k = j + 1; k < n; k++) A[i + k * lda] -= l * A[j + k * lda];
    }
  }
  return 0;
}

void mbd_dense_lu_solve(int n, const double *LU, int lda, const int *piv, int nrhs,
                        double *B, int ldb)
{
  if (n == 2) {   /* the loops below for n = 2, in their order */
    for (int r = 0; r < nrhs; r++) {
      double *b = B + r * ldb, t;
      if (piv[0] != 0) {
        t = b[0];
        b[0] = b[piv[0]];
        b[piv[0]] = t;
      }
      if (piv[1] != 1) {
        t = b[1];
        b[1] = b[piv[1]];
        b[piv[1]] = t;
      }
      b[1] -= LU[1] * b[0];
      b[1] = b[1] / LU[1 + lda];
      b[0] = (b[0] - LU[lda] * b[1]) / LU[0];
    }
    return;
  }
  for (int r = 0; r < nrhs; r++) {
    double *b = B + r * ldb;
    for (int j = 0; j < n; j++) {
      if (piv[j] != j) {
        double t = b[j];
        b[j] = b[piv[j]];
        b[piv[j]] = t;
      }
    }
    for (int i = 0; i < n; i++) {
      double s = b[i];
      for (int k = 0; k < i; k++) s -= LU[i + k * lda] * b[k];
      b[i] = s;
    }
    for (int i = n - 1; i >= 0; i--) {
      double s = b[i];
      for (int k = i + 1; k < n; k++) s -= LU[i + k * lda] * b[k];
      b[i] = s / LU[i + i * lda];
    }
  }
}

int mbd_dense_pick_columns(int n, int ncol, const double *D, int ldd, const unsigned char *fixed,
                           double *work, int *cols, int *pick)
{
  int nfree = 0;
  double *A = work;   /* n × nfree copy, column-major, ld n */
  for (int j = 0; j < ncol; j++)
    if (!fixed || !fixed[j]) cols[nfree++] = j;
  if (nfree < n) return -1;
  for (int jj = 0; jj < nfree; jj++)
    for (int i = 0; i < n; i++) A[i + jj * n] = D[(size_t)i * ldd + cols[jj]];
  for (int k = 0; k < n; k++) {
    int bi = k, bj = k;
    double best = -1.0;
    for (int jj = k; jj < nfree; jj++)
      for (int i = k; i < n; i++)
        if (fabs(A[i + jj * n]) > best) {
          best = fabs(A[i + jj * n]);
          bi = i;
          bj = jj;
        }
    if (!(best > 1e-12)) return -1;
    if (bj != k) {
      int t = cols[k];
      cols[k] = cols[bj];
      cols[bj] = t;
      for (int i = 0; i < n; i++) {
        double x = A[i + k * n];
        A[i + k * n] = A[i + bj * n];
        A[i + bj * n] = x;
      }
    }
    if (bi != k)
      for (int jj = 0; jj < nfree; jj++) {
        double x = A[k + jj * n];
        A[k + jj * n] = A[bi + jj * n];
        A[bi + jj * n] = x;
      }
    for (int i = k + 1; i < n; i++) {
      double l = A[i + k * n] / A[k + k * n];
      for (int jj = k; jj < nfree; jj++) A[i + jj * n] -= l * A[k + jj * n];
    }
  }
  for (int k = 0; k < n; k++) pick[k] = cols[k];
  return 0;
}

double mbd_dense_norm2(int n, const double *x)
{
  double s = 0.0;
  for (int i = 0; i < n; i++) s += x[i] * x[i];
  return sqrt(s);
}

double mbd_dense_norminf(int n, const double *x)
{
  double s = 0.0;
  for (int i = 0; i < n; i++) {
    double a = fabs(x[i]);
    if (a > s || isnan(a)) s = a;
  }
  return s;
}
