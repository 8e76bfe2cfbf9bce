/* libmbd/util/dense.h — tiny dense kernels for the small systems of the
 * engine (Schur complements of a few constraint rows, Newton steps on a few
 * dependent coordinates).  Column-major, leading dimension given.  LAPACK is
 * used where sizes grow (mass matrices: libmbd/linalg, eigenvalues: gait). */
#ifndef MBD_UTIL_DENSE_H
#define MBD_UTIL_DENSE_H

/* In-place Cholesky A = L Lᵀ (lower triangle used and overwritten).
 * Returns 0, or j+1 if the leading minor of order j+1 is not positive. */
int mbd_dense_chol(int n, double *A, int lda);
/* After mbd_dense_chol(n, A, lda) returned bad > 0 (the leading bad × bad
 * block of a positive semidefinite A is singular): a null direction x[n] of
 * that block (x[bad−1] = 1, zero beyond it; for a semidefinite A also
 * A x ≈ 0) from the columns factored so far.  Returns the index of its
 * largest component: the coordinate that moves most along the direction. */
int mbd_dense_chol_null(int n, const double *L, int lda, int bad, double *x);
/* The same with a rank test: column j fails (returns j+1) when its pivot is
 * not above rtol times its own diagonal entry — the part of the column
 * independent of the earlier ones is rounding (a direction without inertia
 * whose pivot came out as +1e-17 instead of 0 or -1e-17). */
int mbd_dense_chol_rel(int n, double *A, int lda, double rtol);
/* Solve L Lᵀ X = B in place (B: n × nrhs, leading dimension ldb). */
void mbd_dense_chol_solve(int n, const double *L, int lda, int nrhs, double *B, int ldb);

/* In-place LU with partial pivoting; returns 0 or j+1 for a zero pivot in
 * column j (|pivot| <= tiny * max|A|). */
int mbd_dense_lu(int n, double *A, int lda, int *piv);
void mbd_dense_lu_solve(int n, const double *LU, int lda, const int *piv, int nrhs,
                        double *B, int ldb);

/* Choose n independent columns of the n × ncol matrix D (row-major, row
 * stride ldd) among those not marked in fixed (may be NULL) by complete
 * pivoting (Gaussian elimination on a copy): pick[0..n) receives the column
 * indices in pivot order.  work: n·ncol doubles; cols: ncol ints.  Returns 0,
 * or −1 when fewer than n free columns remain or a pivot is ≤ 1e-12 (the
 * rows are degenerate).  The engine's projections and their tangents both
 * use it, so they pick the same dependent coordinates. */
int mbd_dense_pick_columns(int n, int ncol, const double *D, int ldd, const unsigned char *fixed,
                           double *work, int *cols, int *pick);

/* Euclidean and max norms. */
double mbd_dense_norm2(int n, const double *x);
double mbd_dense_norminf(int n, const double *x);

#endif
