/* libmbd/linalg/la.c — SPD factor/solve with a dense (hand-written Cholesky or
 * LAPACK dpotrf/dpotrs) and a CHOLMOD backend behind one interface. */
#include "libmbd/linalg/la.h"

#include <math.h>
#include <string.h>

#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <suitesparse/cholmod.h>

#include "config.h"

#include "libmbd/util/alloc.h"

/* Fortran LAPACK (the hidden string-length arguments are not needed for
 * one-character options). */
void dpotrf_(const char *uplo, const int *n, double *a, const int *lda, int *info);
void dpotrs_(const char *uplo, const int *n, const int *nrhs, const double *a,
             const int *lda, double *b, const int *ldb, int *info);

/* Largest n factorised by the hand-written Cholesky instead of LAPACK.
 * Measured with bench_la (small table, built with -DMBD_LA_SMALL_MAX=600),
 * 2026-12-14, 2-core AMD EPYC VM, Debian 12, reference LAPACK/BLAS 3.11:
 * factor + 1 solve, hand-written / dpotrf+dpotrs = 0.19 (n=1), 0.32 (n=4),
 * 0.43 (n=8), 0.5 (n=16), 0.7 (n=32), 0.8 (n=64), 0.85 (n=128).  The C loops
 * win at every measured n against the reference library; the cut is kept at
 * 64 because an optimised BLAS (OpenBLAS via Debian alternatives) makes
 * dpotrf several times faster at larger n while the small-n call overhead,
 * which dominates for n <= 16, stays. */
#ifndef MBD_LA_SMALL_MAX
#define MBD_LA_SMALL_MAX 64
#endif

/* mbd_la_choose crossovers, measured with tests/bench/bench_la (factor + one
 * solve, best of 7), 2026-12-14, 2-core AMD EPYC VM, Debian 12, reference
 * BLAS, SuiteSparse 5.12 (4 runs):
 *   star (3×3 hip + legs, nnz ≈ 4n): cholmod/dense = 1.3-1.4 at n = 16,
 *     0.73-0.94 at n = 24, 0.5 at 32, 0.18 at 64, 0.002 at 500;
 *   dense pattern: dense is faster at every n up to 500 (ratio 1.1-3.9);
 *   random patterns (they fill in, unlike a walker's tree-structured M̄):
 *     nnz_lower = 5n gives 0.9-1.3 at n = 32, 0.4-0.6 at n = 64..128,
 *     0.8-1.9 at n = 256, 0.25-0.3 at n = 500; from 8n on dense wins.
 * A plain density cut cannot fit both a star (density 0.12 at n = 64, 6x
 * faster with CHOLMOD) and the random patterns (density 0.1 at n = 128, 2.5x
 * slower), so the threshold is on entries per column.
 *
 * At the model level (tests/bench/bench_star: mbd_forward on generated
 * models, thread CPU time, best of 11, 2026-12-14, same VM, 6 runs, the
 * machine shared with builds, load 2-8) the star crossover is lower than the
 * matrix-level one: a walker solves with 1 + (enforced constraint rows)
 * right-hand sides, and the dense side also forms the Schur complement from
 * a dense M̄⁻¹Dᵀ:
 *   star, hip xh yh th + N legs, nnz = 4n − 7, 3 right-hand sides:
 *     mbd_forward cholmod/dense = 1.10-1.23 at n = 13, 1.02-1.17 at 15,
 *     0.99-1.08 at 17, 0.89-1.01 at 19, 0.86-0.97 at 21, 0.82-0.95 at 23,
 *     0.73-0.80 at 27 (factor + solve alone: 0.73-0.83 at n = 21);
 *   star2, hip xh yh + N legs, nnz = 3n − 4, 1 right-hand side:
 *     1.05-1.11 at n = 14, 0.95-1.07 at 16, 0.91-1.02 at 18, 0.82-0.95 at
 *     20, 0.71-0.78 at 24;
 *   chain (dense M̄): dense is faster (factor + solve 2-4x; mbd_forward by
 *     0-10 %, the tape dominates).
 * The old rule (CHOLMOD from n = 24) picked the slower backend for stars
 * with n = 18..23 (by 5-20 % in mbd_forward, 20-35 % in factor + solve).
 * Random patterns at these sizes (factor + 3 solves, 5 patterns each) are
 * still slower with CHOLMOD at 5 entries per column (1.2-1.4 at n = 18..22,
 * 1.13 at 24), about even at 4 (1.0-1.2 at n = 18..22, 0.9 at 24) and
 * faster at 3 (0.8-0.95).  Hence two tiers: CHOLMOD when n >= 18 and
 * nnz_lower <= 4n (a hip with one-segment legs: 3-4 entries per column), or
 * when n >= 24 and nnz_lower <= 5n (as before). */
#define MBD_LA_CROSS_N_TREE 18
#define MBD_LA_PER_COL_TREE 4
#define MBD_LA_CROSS_N 24
#define MBD_LA_PER_COL 5

/* Workspace sets for cholmod_solve2: CHOLMOD reallocates X, Y, E whenever
 * the number of columns changes, so solves go in blocks of exactly 4 columns
 * and then single columns, each width with its own workspace; any nrhs then
 * solves without allocating once both widths have been used. */
#define LA_BLOCK 4

struct mbd_la {
  mbd_la_kind kind;
  int n;
  int nnz;
  int maxrhs;
  int factored;
  int bad_col;         /* column where the last factorisation failed, or -1 */
  int *colptr;
  int *rowidx;
  /* dense */
  double *a;           /* n×n column-major; lower triangle holds the factor */
  double *dinv;        /* n: 1 / L_jj (the small solves multiply, not divide) */
  /* cholmod */
  int cm_started;
  cholmod_common cm;
  cholmod_sparse A;    /* header over colptr/rowidx/values */
  double *values;
  cholmod_factor *L;
  cholmod_dense *X[2], *Y[2], *E[2];
};

mbd_la_kind mbd_la_choose(int n, long nnz_lower)
{
  /* entries per column nnz / n; density nnz / (n(n+1)/2) = 2 (nnz/n) / (n + 1) */
  if (n >= MBD_LA_CROSS_N_TREE && nnz_lower <= (long)MBD_LA_PER_COL_TREE * n)
    return MBD_LA_CHOLMOD;
  if (n >= MBD_LA_CROSS_N && nnz_lower <= (long)MBD_LA_PER_COL * n) return MBD_LA_CHOLMOD;
  return MBD_LA_DENSE;
}

const char *mbd_la_name(mbd_la_kind kind)
{
  switch (kind) {
  case MBD_LA_AUTO: return "auto";
  case MBD_LA_DENSE: return "dense";
  case MBD_LA_CHOLMOD: return "cholmod";
  }
  return "unknown";
}

mbd_la_kind mbd_la_backend(const mbd_la *la) { return la->kind; }

int mbd_la_failed_column(const mbd_la *la) { return la ? la->bad_col : -1; }

static int validate(int n, const int *colptr, const int *rowidx, mbd_err *err)
{
  int j, p;
  if (n < 1) return mbd_err_set(err, MBD_EINVAL, "mbd_la_alloc: n = %d, must be >= 1", n);
  if (!colptr || !rowidx)
    return mbd_err_set(err, MBD_EINVAL, "mbd_la_alloc: colptr or rowidx is NULL");
  if (colptr[0] != 0)
    return mbd_err_set(err, MBD_EINVAL, "mbd_la_alloc: colptr[0] = %d, must be 0", colptr[0]);
  for (j = 0; j < n; j++) {
    int p0 = colptr[j], p1 = colptr[j + 1];
    if (p1 < p0)
      return mbd_err_set(err, MBD_EINVAL,
                         "mbd_la_alloc: colptr not monotone at column %d (%d > %d)", j, p0, p1);
    if (p1 > p0 && rowidx[p0] < j)
      return mbd_err_set(err, MBD_EINVAL,
                         "mbd_la_alloc: column %d: row %d is above the diagonal (lower triangle "
                         "only)", j, rowidx[p0]);
    if (p1 == p0 || rowidx[p0] != j)
      return mbd_err_set(err, MBD_EINVAL,
                         "mbd_la_alloc: column %d has no diagonal entry (first row must be %d)",
                         j, j);
    for (p = p0 + 1; p < p1; p++) {
      int i = rowidx[p];
      if (i >= n)
        return mbd_err_set(err, MBD_EINVAL,
                           "mbd_la_alloc: column %d: row %d out of range 0..%d", j, i, n - 1);
      if (i <= rowidx[p - 1])
        return mbd_err_set(err, MBD_EINVAL,
                           "mbd_la_alloc: column %d: rows not strictly increasing (%d after %d)",
                           j, i, rowidx[p - 1]);
    }
  }
  return MBD_OK;
}

/* CHOLMOD is opened on first use: a model whose M̄ is dense (every walker of
 * models/) neither loads it nor its ordering libraries (seven shared
 * objects, a start-up cost of every run; issue 16).  The library is
 * configure's CHOLMOD_SONAME or $MBD_LIBCHOLMOD; these seven functions are
 * all la.c calls, through the table (the macros below keep the calls as
 * CHOLMOD spells them).  pthread_once: threads allocate backends at once. */
#ifndef MBD_CHOLMOD_SONAME
#define MBD_CHOLMOD_SONAME "libcholmod.so.3"
#endif
#define LA_CHOLMOD_FUNCS(X) X(start) X(finish) X(analyze) X(factorize) X(solve2) X(free_dense) X(free_factor)
static struct {
#define LA_CM_FIELD(f) __typeof__(cholmod_##f) *f;
  LA_CHOLMOD_FUNCS(LA_CM_FIELD)
#undef LA_CM_FIELD
} la_cm;
static pthread_once_t la_cm_once = PTHREAD_ONCE_INIT;
static int la_cm_ok;
static char la_cm_why[600];

static void la_cm_load(void)
{
  const char *name = getenv("MBD_LIBCHOLMOD");
  void *dl;
  if (!name || !*name) name = MBD_CHOLMOD_SONAME;
  /* RTLD_LOCAL: the table is the only way in */
  if (!(dl = dlopen(name, RTLD_NOW | RTLD_LOCAL))) {
    const char *why = dlerror();
    snprintf(la_cm_why, sizeof la_cm_why, "the sparse backend needs the CHOLMOD library %s, which "
             "cannot be loaded (%s); on Debian: apt-get install libcholmod3", name,
             why ? why : "unknown reason");
    return;
  }
  /* POSIX: a dlsym result converts to a function pointer (memcpy spells it) */
#define LA_CM_RESOLVE(f)                                                                           \
  {                                                                                                \
    void *p = dlsym(dl, "cholmod_" #f);                                                            \
    if (!p) {                                                                                      \
      snprintf(la_cm_why, sizeof la_cm_why, "the CHOLMOD library %s has no function cholmod_%s",   \
               name, #f);                                                                          \
      dlclose(dl);                                                                                 \
      return;                                                                                      \
    }                                                                                              \
    memcpy(&la_cm.f, &p, sizeof p);                                                                \
  }
  LA_CHOLMOD_FUNCS(LA_CM_RESOLVE)
#undef LA_CM_RESOLVE
  la_cm_ok = 1;
}

#define cholmod_start (*la_cm.start)
#define cholmod_finish (*la_cm.finish)
#define cholmod_analyze (*la_cm.analyze)
#define cholmod_factorize (*la_cm.factorize)
#define cholmod_solve2 (*la_cm.solve2)
#define cholmod_free_dense (*la_cm.free_dense)
#define cholmod_free_factor (*la_cm.free_factor)

/* Map a CHOLMOD failure to our codes; the status is kept in the message. */
static int cholmod_fail(mbd_la *la, const char *what, mbd_err *err)
{
  int st = la->cm.status;
  if (st == CHOLMOD_OUT_OF_MEMORY)
    return mbd_err_set(err, MBD_ENOMEM, "%s: CHOLMOD out of memory (status %d)", what, st);
  return mbd_err_set(err, MBD_ECHOLMOD, "%s: CHOLMOD failed (status %d)", what, st);
}

void mbd_la_free(mbd_la *la)
{
  int k;
  if (!la) return;
  if (la->cm_started) {
    for (k = 0; k < 2; k++) {
      cholmod_free_dense(&la->X[k], &la->cm);
      cholmod_free_dense(&la->Y[k], &la->cm);
      cholmod_free_dense(&la->E[k], &la->cm);
    }
    cholmod_free_factor(&la->L, &la->cm);
    cholmod_finish(&la->cm);
  }
  mbd_free(la->a);
  mbd_free(la->dinv);
  mbd_free(la->values);
  mbd_free(la->colptr);
  mbd_free(la->rowidx);
  mbd_free(la);
}

static int cholmod_setup(mbd_la *la, mbd_err *err)
{
  cholmod_sparse *A = &la->A;
  la->values = mbd_malloc((size_t)la->nnz * sizeof *la->values);
  if (!la->values) return mbd_err_set(err, MBD_ENOMEM, "mbd_la_alloc: out of memory");
  memset(la->values, 0, (size_t)la->nnz * sizeof *la->values);
  if (pthread_once(&la_cm_once, la_cm_load) != 0 || !la_cm_ok)
    return mbd_err_set(err, MBD_ECHOLMOD, "mbd_la_alloc: %s",
                       la_cm_why[0] ? la_cm_why : "CHOLMOD could not be loaded");
  if (!cholmod_start(&la->cm))
    return mbd_err_set(err, MBD_ECHOLMOD, "mbd_la_alloc: cholmod_start failed (status %d)",
                       la->cm.status);
  la->cm_started = 1;
  la->cm.print = 0;            /* a library must not print */
  la->cm.error_handler = NULL; /* every status is checked here */
  la->cm.nmethods = 1;         /* AMD only: deterministic, cheap analysis */
  la->cm.method[0].ordering = CHOLMOD_AMD;
  la->cm.postorder = 1;
  la->cm.final_ll = 1;         /* LL': a negative pivot is NOT_POSDEF */

  A->nrow = A->ncol = (size_t)la->n;
  A->nzmax = (size_t)la->nnz;
  A->p = la->colptr;
  A->i = la->rowidx;
  A->nz = NULL;
  A->x = la->values;
  A->z = NULL;
  A->stype = -1;
  A->itype = CHOLMOD_INT;
  A->xtype = CHOLMOD_REAL;
  A->dtype = CHOLMOD_DOUBLE;
  A->sorted = 1;
  A->packed = 1;

  la->L = cholmod_analyze(A, &la->cm);
  if (!la->L || la->cm.status < CHOLMOD_OK) return cholmod_fail(la, "mbd_la_alloc: cholmod_analyze", err);
  return MBD_OK;
}

mbd_la *mbd_la_alloc(mbd_la_kind kind, int n, const int *colptr, const int *rowidx,
                     mbd_err *err)
{
  mbd_la *la;
  int nnz, rc;
  if (kind != MBD_LA_AUTO && kind != MBD_LA_DENSE && kind != MBD_LA_CHOLMOD) {
    mbd_err_set(err, MBD_EINVAL, "mbd_la_alloc: unknown backend %d", (int)kind);
    return NULL;
  }
  if (validate(n, colptr, rowidx, err) != MBD_OK) return NULL;
  nnz = colptr[n];
  if (kind == MBD_LA_AUTO) kind = mbd_la_choose(n, nnz);

  la = mbd_calloc(1, sizeof *la);
  if (!la) {
    mbd_err_set(err, MBD_ENOMEM, "mbd_la_alloc: out of memory");
    return NULL;
  }
  la->bad_col = -1;
  la->kind = kind;
  la->n = n;
  la->nnz = nnz;
  la->maxrhs = n + 1;
  la->colptr = mbd_malloc((size_t)(n + 1) * sizeof *la->colptr);
  la->rowidx = mbd_malloc((size_t)nnz * sizeof *la->rowidx);
  if (!la->colptr || !la->rowidx) {
    mbd_err_set(err, MBD_ENOMEM, "mbd_la_alloc: out of memory");
    mbd_la_free(la);
    return NULL;
  }
  memcpy(la->colptr, colptr, (size_t)(n + 1) * sizeof *colptr);
  memcpy(la->rowidx, rowidx, (size_t)nnz * sizeof *rowidx);

  if (kind == MBD_LA_DENSE) {
    la->a = mbd_calloc((size_t)n * (size_t)n, sizeof *la->a);
    la->dinv = mbd_calloc((size_t)n + 1, sizeof *la->dinv);
    rc = la->a && la->dinv ? MBD_OK : mbd_err_set(err, MBD_ENOMEM, "mbd_la_alloc: out of memory (%d×%d)", n, n);
  } else {
    rc = cholmod_setup(la, err);
  }
  if (rc != MBD_OK) {
    mbd_la_free(la);
    return NULL;
  }
  return la;
}

int mbd_la_reserve(mbd_la *la, int nrhs, mbd_err *err)
{
  if (nrhs < 0)
    return mbd_err_set(err, MBD_EINVAL, "mbd_la_reserve: nrhs = %d < 0", nrhs);
  /* Neither backend needs workspace proportional to nrhs (CHOLMOD solves in
   * fixed-width blocks), so this only raises the limit. */
  if (nrhs > la->maxrhs) la->maxrhs = nrhs;
  return MBD_OK;
}

/* In-place Cholesky of the lower triangle; returns the failing column or -1.
 * Left-looking with contiguous axpy updates (column j -= l_jk * column k), so
 * the inner loop runs down a column and vectorises.  For n <= 8 (a walker's
 * M̄) the kernels below are instantiated with n a constant, so the compiler
 * unrolls them: the loop overhead was most of their cost. */
/* GCC at -O2 does not peel these loops by itself; clang does (and warns
 * about a pragma it cannot honour on the variable-n instance) */
#if defined(__GNUC__) && !defined(__clang__)
#define LA_UNROLL _Pragma("GCC unroll 8")
#else
#define LA_UNROLL
#endif

static inline int chol_kernel(int n, double *a, double *dinv)
{
  int i, j, k;
  LA_UNROLL
  for (j = 0; j < n; j++) {
    double *cj = a + (size_t)j * n, d;
    LA_UNROLL
    for (k = 0; k < j; k++) {
      const double *ck = a + (size_t)k * n;
      double ljk = ck[j];
      LA_UNROLL
      for (i = j; i < n; i++) cj[i] -= ljk * ck[i];
    }
    d = cj[j];
    if (!(d > 0.0)) return j;
    d = sqrt(d);
    cj[j] = d;
    d = 1.0 / d;
    dinv[j] = d;
    LA_UNROLL
    for (i = j + 1; i < n; i++) cj[i] *= d;
  }
  return -1;
}

static inline void solve_kernel(int n, const double *a, const double *dinv, double *b)
{
  int i, k;
  LA_UNROLL
  for (k = 0; k < n; k++) {            /* L y = b, column oriented */
    const double *ck = a + (size_t)k * n;
    double y = b[k] * dinv[k];
    b[k] = y;
    LA_UNROLL
    for (i = k + 1; i < n; i++) b[i] -= ck[i] * y;
  }
  LA_UNROLL
  for (k = n - 1; k >= 0; k--) {       /* L' x = y, dot products of columns */
    const double *ck = a + (size_t)k * n;
    double s = b[k];
    LA_UNROLL
    for (i = k + 1; i < n; i++) s -= ck[i] * b[i];
    b[k] = s * dinv[k];
  }
}

#define LA_FIXED(N)                                                              \
  static int chol_##N(double *a, double *dinv) { return chol_kernel(N, a, dinv); } \
  static void solve_##N(const double *a, const double *dinv, int nrhs, double *b)   \
  {                                                                              \
    for (int c = 0; c < nrhs; c++) solve_kernel(N, a, dinv, b + (size_t)c * N);  \
  }
LA_FIXED(1)
LA_FIXED(2)
LA_FIXED(3)
LA_FIXED(4)
LA_FIXED(5)
LA_FIXED(6)
LA_FIXED(7)
LA_FIXED(8)
#undef LA_FIXED

static int chol_small(int n, double *a, double *dinv)
{
  switch (n) {
  case 1: return chol_1(a, dinv);
  case 2: return chol_2(a, dinv);
  case 3: return chol_3(a, dinv);
  case 4: return chol_4(a, dinv);
  case 5: return chol_5(a, dinv);
  case 6: return chol_6(a, dinv);
  case 7: return chol_7(a, dinv);
  case 8: return chol_8(a, dinv);
  default: return chol_kernel(n, a, dinv);
  }
}

static void solve_small(int n, const double *a, const double *dinv, int nrhs, double *b)
{
  switch (n) {
  case 1: solve_1(a, dinv, nrhs, b); return;
  case 2: solve_2(a, dinv, nrhs, b); return;
  case 3: solve_3(a, dinv, nrhs, b); return;
  case 4: solve_4(a, dinv, nrhs, b); return;
  case 5: solve_5(a, dinv, nrhs, b); return;
  case 6: solve_6(a, dinv, nrhs, b); return;
  case 7: solve_7(a, dinv, nrhs, b); return;
  case 8: solve_8(a, dinv, nrhs, b); return;
  default:
    for (int c = 0; c < nrhs; c++) solve_kernel(n, a, dinv, b + (size_t)c * n);
  }
}

static int factor_dense(mbd_la *la, const double *values, mbd_err *err)
{
  int n = la->n, j, p, info = 0;
  double *a = la->a;
  if (n <= 8) memset(a, 0, (size_t)n * n * sizeof *a);   /* one call for a small matrix */
  for (j = 0; j < n; j++) {            /* zero the lower triangle, then scatter */
    if (n > 8) memset(a + (size_t)j * n + j, 0, (size_t)(n - j) * sizeof *a);
    for (p = la->colptr[j]; p < la->colptr[j + 1]; p++) a[la->rowidx[p] + (size_t)j * n] = values[p];
  }
  if (n <= MBD_LA_SMALL_MAX) {
    int col = chol_small(n, a, la->dinv);
    if (col >= 0) info = col + 1;
  } else {
    dpotrf_("L", &n, a, &n, &info);
    if (info < 0)
      return mbd_err_set(err, MBD_ELAPACK, "mbd_la_factor: dpotrf argument %d invalid", -info);
  }
  if (info > 0) {
    la->bad_col = info - 1;
    return mbd_err_set(err, MBD_ESINGULAR, "mbd_la_factor: matrix not positive definite at column %d",
                       info - 1);
  }
  return MBD_OK;
}

static int factor_cholmod(mbd_la *la, mbd_err *err)
{
  cholmod_factor *L = la->L;
  int ok = cholmod_factorize(&la->A, L, &la->cm);
  if (la->cm.status == CHOLMOD_NOT_POSDEF || (ok && (int)L->minor < la->n)) {
    int k = (int)L->minor, col = k;
    if (L->Perm && k >= 0 && k < la->n) col = ((const int *)L->Perm)[k];
    la->bad_col = col;
    return mbd_err_set(err, MBD_ESINGULAR,
                       "mbd_la_factor: matrix not positive definite at column %d (CHOLMOD status %d)",
                       col, la->cm.status);
  }
  if (!ok || la->cm.status < CHOLMOD_OK) return cholmod_fail(la, "mbd_la_factor: cholmod_factorize", err);
  return MBD_OK;
}

double *mbd_la_dense_small(mbd_la *la, double **dinv)
{
  if (la->kind != MBD_LA_DENSE || la->n > MBD_LA_SMALL_MAX) return NULL;
  *dinv = la->dinv;
  return la->a;
}

int mbd_la_copy_factor(mbd_la *dst, const mbd_la *src)
{
  if (dst->kind != MBD_LA_DENSE || src->kind != MBD_LA_DENSE || dst->n != src->n) return 1;
  size_t n = (size_t)src->n;
  memcpy(dst->a, src->a, n * n * sizeof *dst->a);
  memcpy(dst->dinv, src->dinv, (n + 1) * sizeof *dst->dinv);
  dst->factored = src->factored;
  dst->bad_col = src->bad_col;
  return 0;
}

void mbd_la_set_factored(mbd_la *la)
{
  la->factored = 1;
  la->bad_col = -1;
}

int mbd_la_factor(mbd_la *la, const double *values, mbd_err *err)
{
  int j, p, rc;
  la->factored = 0;
  la->bad_col = -1;
  for (j = 0; j < la->n; j++)
    for (p = la->colptr[j]; p < la->colptr[j + 1]; p++)
      if (!isfinite(values[p]))
        return mbd_err_set(err, MBD_ENONFINITE,
                           "mbd_la_factor: value %d (row %d, column %d) is not finite (%g)", p,
                           la->rowidx[p], j, values[p]);
  if (la->kind == MBD_LA_DENSE) {
    rc = factor_dense(la, values, err);
  } else {
    memcpy(la->values, values, (size_t)la->nnz * sizeof *values);
    rc = factor_cholmod(la, err);
  }
  if (rc == MBD_OK) la->factored = 1;
  return rc;
}

/* Solve a block of w (1 or LA_BLOCK) columns with workspace set k. */
static int solve_block(mbd_la *la, int k, int w, double *B, mbd_err *err)
{
  cholmod_dense Bh;
  size_t n = (size_t)la->n;
  int ok;
  Bh.nrow = n;
  Bh.ncol = (size_t)w;
  Bh.nzmax = n * (size_t)w;
  Bh.d = n;
  Bh.x = B;
  Bh.z = NULL;
  Bh.xtype = CHOLMOD_REAL;
  Bh.dtype = CHOLMOD_DOUBLE;
  /* The simplicial solve leaves Y shaped like its last chunk of columns
   * (1×n after a one-column solve, though allocated 4×n), and the next call
   * would then reallocate it.  Restore the allocated shape, nzmax / ncol rows
   * (a no-op for the supernodal Y, n×w). */
  if (la->Y[k] && la->Y[k]->ncol > 0 && la->Y[k]->nzmax % la->Y[k]->ncol == 0)
    la->Y[k]->nrow = la->Y[k]->d = la->Y[k]->nzmax / la->Y[k]->ncol;
  ok = cholmod_solve2(CHOLMOD_A, la->L, &Bh, NULL, &la->X[k], NULL, &la->Y[k], &la->E[k], &la->cm);
  if (!ok || la->cm.status < CHOLMOD_OK || !la->X[k])
    return cholmod_fail(la, "mbd_la_solve: cholmod_solve2", err);
  memcpy(B, la->X[k]->x, n * (size_t)w * sizeof *B);
  return MBD_OK;
}

int mbd_la_solve(mbd_la *la, int nrhs, double *B, mbd_err *err)
{
  int n = la->n, c, rc;
  if (!la->factored)
    return mbd_err_set(err, MBD_EINVAL, "mbd_la_solve: no valid factorisation (call mbd_la_factor)");
  if (nrhs < 0 || nrhs > la->maxrhs)
    return mbd_err_set(err, MBD_EINVAL, "mbd_la_solve: nrhs = %d outside 0..%d (see mbd_la_reserve)",
                       nrhs, la->maxrhs);
  if (nrhs == 0) return MBD_OK;
  if (la->kind == MBD_LA_DENSE) {
    if (n <= MBD_LA_SMALL_MAX) {
      solve_small(n, la->a, la->dinv, nrhs, B);
    } else {
      int info = 0;
      dpotrs_("L", &n, &nrhs, la->a, &n, B, &n, &info);
      if (info != 0)
        return mbd_err_set(err, MBD_ELAPACK, "mbd_la_solve: dpotrs argument %d invalid", -info);
    }
    return MBD_OK;
  }
  for (c = 0; c + LA_BLOCK <= nrhs; c += LA_BLOCK)
    if ((rc = solve_block(la, 1, LA_BLOCK, B + (size_t)c * n, err)) != MBD_OK) return rc;
  for (; c < nrhs; c++)
    if ((rc = solve_block(la, 0, 1, B + (size_t)c * n, err)) != MBD_OK) return rc;
  return MBD_OK;
}
