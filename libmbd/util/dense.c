/* libmbd/util/dense.c — small dense Cholesky and LU (see dense.h). */
#include "libmbd/util/dense.h"

#include <math.h>

int mbd_dense_chol(int n, double *A, int lda)
{
  for (int j = 0; j < n; j++) {
    double d = A[j + j * lda];
    for (int k = 0; k < j; k++) d -= A[j + k * lda] * A[j + k * lda];
    if (!(d > 0.0)) return j + 1;   /* also catches NaN */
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

int mbd_dense_lu(int n, double *A, int lda, int *piv)
{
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
