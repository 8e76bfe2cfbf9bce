/* libmbd/linalg/la.h — symmetric positive definite solves behind one small
 * interface with two backends.
 *
 * The engine's systems (the DAE system (5), the impact system (6), the
 * dependent-coordinate projections) are all reduced to solves with the
 * generalized mass matrix M̄ (SPD) plus small dense Schur complements, so the
 * only operation a backend provides is: factorise an SPD matrix with a fixed
 * sparsity pattern, then solve with several right-hand sides.
 *
 *   MBD_LA_DENSE    LAPACK dpotrf/dpotrs on a dense copy (small systems).
 *   MBD_LA_CHOLMOD  SuiteSparse CHOLMOD: cholmod_analyze once for the pattern
 *                   (at alloc), cholmod_factorize per matrix, cholmod_solve2
 *                   with reused workspace (no allocation per solve).
 *   MBD_LA_AUTO     chooses by size and density (mbd_la_choose()); the
 *                   crossover is measured by tests/bench/bench_la.
 *
 * The pattern is the LOWER triangle (diagonal included) in compressed sparse
 * column form: column j holds rows rowidx[colptr[j] .. colptr[j+1]-1], sorted,
 * all >= j.  Values are passed in the same order. */
#ifndef MBD_LINALG_LA_H
#define MBD_LINALG_LA_H

#include <stddef.h>

#include "libmbd/util/err.h"

typedef enum { MBD_LA_AUTO = 0, MBD_LA_DENSE, MBD_LA_CHOLMOD } mbd_la_kind;

typedef struct mbd_la mbd_la;

/* The backend MBD_LA_AUTO picks for an n×n pattern with nnz lower entries. */
mbd_la_kind mbd_la_choose(int n, long nnz_lower);

mbd_la *mbd_la_alloc(mbd_la_kind kind, int n, const int *colptr, const int *rowidx,
                     mbd_err *err);
void mbd_la_free(mbd_la *la);

mbd_la_kind mbd_la_backend(const mbd_la *la);   /* never MBD_LA_AUTO */
const char *mbd_la_name(mbd_la_kind kind);      /* "dense", "cholmod", "auto" */

/* Factorise the matrix with these lower-triangle values.  A matrix that is
 * not positive definite gives MBD_ESINGULAR (message names the column). */
int mbd_la_factor(mbd_la *la, const double *values, mbd_err *err);

/* After mbd_la_factor returned MBD_ESINGULAR: the column (0-based, the
 * caller's numbering) where the factorisation found a non-positive pivot;
 * -1 otherwise.  With CHOLMOD's fill-reducing order this need not be the
 * column a factorisation in the natural order would stop at. */
int mbd_la_failed_column(const mbd_la *la);

/* Solve A X = B in place; B is n×nrhs, column-major, leading dimension n.
 * nrhs may be up to the maximum given by mbd_la_reserve (default 1 + n). */
int mbd_la_solve(mbd_la *la, int nrhs, double *B, mbd_err *err);

/* Allow solves with up to nrhs right-hand sides without allocating later. */
int mbd_la_reserve(mbd_la *la, int nrhs, mbd_err *err);

/* The dense backend's storage for small n (the hand-written Cholesky,
 * n <= MBD_LA_SMALL_MAX): the factor L (n × n column-major, lower triangle
 * read) and the reciprocals of its diagonal (*dinv), which mbd_la_solve
 * uses; NULL for any other backend.  Straight-line code that factorises
 * with the same operations in the same order (libmbd/tape/fwdgen.c) writes
 * them and then calls mbd_la_set_factored. */
double *mbd_la_dense_small(mbd_la *la, double **dinv);
void mbd_la_set_factored(mbd_la *la);
/* The factorisation of src (dense backend, same n) into dst, as if dst had
 * factorised the same values: 0; 1 for another backend or size (nothing
 * copied). */
int mbd_la_copy_factor(mbd_la *dst, const mbd_la *src);

#endif
