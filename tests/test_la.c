/* tests/test_la.c — the SPD solver backends (dense and CHOLMOD). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <suitesparse/SuiteSparse_config.h>

#include "libmbd/linalg/la.h"
#include "libmbd/util/alloc.h"
#include "tests/tap.h"

#define NRHS 7   /* > 4: CHOLMOD solves one 4-column block and 3 single columns */

/* ---- seeded RNG (xorshift64*), uniform in (-1, 1) ---- */
static unsigned long long rng = 0x2545f4914f6cdd1dULL;
static double urand(void)
{
  rng ^= rng >> 12;
  rng ^= rng << 25;
  rng ^= rng >> 27;
  return (double)((rng * 2685821657736338717ULL) >> 11) / 9007199254740992.0 * 2.0 - 1.0;
}

/* ---- patterns (lower CSC) ---- */
enum { PAT_DENSE, PAT_BAND, PAT_STAR, PAT_RANDOM, PAT_COUNT };
static const char *pat_name[] = {"dense", "banded", "star", "random"};

typedef struct {
  int n, nnz;
  int *colptr, *rowidx;
} pattern;

static int in_pattern(int kind, int i, int j)   /* i >= j */
{
  switch (kind) {
  case PAT_DENSE: return 1;
  case PAT_BAND: return i - j <= 3;
  case PAT_STAR: return i == j || j == 0;
  default: return i == j || urand() < -0.7;   /* ~15 % of the off-diagonals */
  }
}

static void make_pattern(pattern *P, int kind, int n)
{
  int i, j, p = 0;
  P->n = n;
  P->colptr = malloc((size_t)(n + 1) * sizeof(int));
  P->rowidx = malloc((size_t)n * (size_t)(n + 1) / 2 * sizeof(int));
  for (j = 0; j < n; j++) {
    P->colptr[j] = p;
    for (i = j; i < n; i++)
      if (in_pattern(kind, i, j)) P->rowidx[p++] = i;
  }
  P->colptr[n] = P->nnz = p;
}

static void free_pattern(pattern *P)
{
  free(P->colptr);
  free(P->rowidx);
}

/* A = B B' + n I restricted to the pattern; for a sparse pattern the
 * diagonal is raised by the largest off-diagonal row sum (Gershgorin) so that
 * the restriction stays SPD.  Entries are high-entropy (B uniform in (-1,1),
 * scaled by 2.385). */
static double *make_values(const pattern *P)
{
  int n = P->n, i, j, k, p;
  double *B = malloc((size_t)n * (size_t)n * sizeof *B);
  double *v = malloc((size_t)P->nnz * sizeof *v);
  double *rs = calloc((size_t)n, sizeof *rs), shift = 0.0;
  for (k = 0; k < n * n; k++) B[k] = 2.385 * urand();
  for (j = 0; j < n; j++)
    for (p = P->colptr[j]; p < P->colptr[j + 1]; p++) {
      double s = 0.0;
      i = P->rowidx[p];
      for (k = 0; k < n; k++) s += B[i + (size_t)k * n] * B[j + (size_t)k * n];
      v[p] = s;
      if (i != j) {
        rs[i] += fabs(s);
        rs[j] += fabs(s);
      }
    }
  if (P->nnz < n * (n + 1) / 2)
    for (i = 0; i < n; i++)
      if (rs[i] > shift) shift = rs[i];
  for (j = 0; j < n; j++) v[P->colptr[j]] += n + shift;
  free(B);
  free(rs);
  return v;
}

/* y = A x for the symmetric matrix stored as its lower triangle. */
static void symv(const pattern *P, const double *v, const double *x, double *y)
{
  int j, p;
  memset(y, 0, (size_t)P->n * sizeof *y);
  for (j = 0; j < P->n; j++)
    for (p = P->colptr[j]; p < P->colptr[j + 1]; p++) {
      int i = P->rowidx[p];
      y[i] += v[p] * x[j];
      if (i != j) y[j] += v[p] * x[i];
    }
}

static double norm_a(const pattern *P, const double *v)   /* infinity norm */
{
  double *rs = calloc((size_t)P->n, sizeof *rs), m = 0.0;
  int j, p;
  for (j = 0; j < P->n; j++)
    for (p = P->colptr[j]; p < P->colptr[j + 1]; p++) {
      rs[P->rowidx[p]] += fabs(v[p]);
      if (P->rowidx[p] != j) rs[j] += fabs(v[p]);
    }
  for (j = 0; j < P->n; j++)
    if (rs[j] > m) m = rs[j];
  free(rs);
  return m;
}

static double amax(const double *x, size_t len)
{
  double m = 0.0;
  size_t k;
  for (k = 0; k < len; k++)
    if (!(fabs(x[k]) <= m)) m = fabs(x[k]);   /* NaN propagates */
  return m;
}

/* max over columns of |A x - b| / (|A| |x|) */
static double residual(const pattern *P, const double *v, int nrhs, const double *X,
                       const double *Bc)
{
  int n = P->n, c, i;
  double *y = malloc((size_t)n * sizeof *y), worst = 0.0, na = norm_a(P, v);
  for (c = 0; c < nrhs; c++) {
    double r = 0.0;
    symv(P, v, X + (size_t)c * n, y);
    for (i = 0; i < n; i++)
      if (!(fabs(y[i] - Bc[i + (size_t)c * n]) <= r)) r = fabs(y[i] - Bc[i + (size_t)c * n]);
    r /= na * amax(X + (size_t)c * n, (size_t)n);
    if (!(r <= worst)) worst = r;
  }
  free(y);
  return worst;
}

static double *random_rhs(int n, int nrhs)
{
  double *b = malloc((size_t)n * (size_t)nrhs * sizeof *b);
  int k;
  for (k = 0; k < n * nrhs; k++) b[k] = 3.7 * urand();
  return b;
}

static double *dup(const double *x, size_t len)
{
  double *y = malloc(len * sizeof *y);
  memcpy(y, x, len * sizeof *y);
  return y;
}

/* alloc + reserve + factor + solve; returns rc, X holds the solution. */
static int la_solve_once(mbd_la_kind kind, const pattern *P, const double *v, int nrhs, double *X,
                         mbd_err *err)
{
  mbd_la *la = mbd_la_alloc(kind, P->n, P->colptr, P->rowidx, err);
  int rc;
  if (!la) return err->code;
  rc = mbd_la_reserve(la, nrhs, err);
  if (!rc) rc = mbd_la_factor(la, v, err);
  if (!rc) rc = mbd_la_solve(la, nrhs, X, err);
  mbd_la_free(la);
  return rc;
}

/* ---- CHOLMOD allocation counting / failure injection via SuiteSparse_config ---- */
static long ss_mallocs, ss_live, ss_fail;   /* ss_fail: fail when ss_mallocs reaches it */
static void *(*ss_malloc0)(size_t);
static void *(*ss_calloc0)(size_t, size_t);
static void *(*ss_realloc0)(void *, size_t);
static void (*ss_free0)(void *);
static int ss_should_fail(void) { return ++ss_mallocs >= ss_fail && ss_fail > 0; }
static void *ss_malloc(size_t s)
{
  void *p = ss_should_fail() ? NULL : ss_malloc0(s);
  if (p) ss_live++;
  return p;
}
static void *ss_calloc(size_t a, size_t b)
{
  void *p = ss_should_fail() ? NULL : ss_calloc0(a, b);
  if (p) ss_live++;
  return p;
}
static void *ss_realloc(void *q, size_t s)
{
  void *p = ss_should_fail() ? NULL : ss_realloc0(q, s);
  if (p && !q) ss_live++;
  return p;
}
static void ss_free(void *p)
{
  if (p) ss_live--;
  ss_free0(p);
}
static void ss_hook(void)
{
  ss_malloc0 = SuiteSparse_config.malloc_func;
  ss_calloc0 = SuiteSparse_config.calloc_func;
  ss_realloc0 = SuiteSparse_config.realloc_func;
  ss_free0 = SuiteSparse_config.free_func;
  SuiteSparse_config.malloc_func = ss_malloc;
  SuiteSparse_config.calloc_func = ss_calloc;
  SuiteSparse_config.realloc_func = ss_realloc;
  SuiteSparse_config.free_func = ss_free;
}

/* ---- tests ---- */

static void test_solves(void)
{
  static const int sizes[] = {1, 2, 4, 7, 30, 200};
  int k, s;
  for (k = 0; k < PAT_COUNT; k++)
    for (s = 0; s < (int)(sizeof sizes / sizeof *sizes); s++) {
      pattern P;
      int n = sizes[s], rcd, rcc;
      double *v, *b, *xd, *xc, rd, rc_, diff = 0.0;
      size_t len = (size_t)n * NRHS, i;
      mbd_err err = {0, ""};
      make_pattern(&P, k, n);
      v = make_values(&P);
      b = random_rhs(n, NRHS);
      xd = dup(b, len);
      xc = dup(b, len);
      rcd = la_solve_once(MBD_LA_DENSE, &P, v, NRHS, xd, &err);
      rcc = la_solve_once(MBD_LA_CHOLMOD, &P, v, NRHS, xc, &err);
      rd = residual(&P, v, NRHS, xd, b);
      rc_ = residual(&P, v, NRHS, xc, b);
      for (i = 0; i < len; i++)
        if (!(fabs(xd[i] - xc[i]) <= diff)) diff = fabs(xd[i] - xc[i]);
      diff /= amax(xd, len);
      tap_ok(rcd == 0 && rcc == 0 && rd < 1e-13 && rc_ < 1e-13 && diff < 1e-12,
             "%s n=%d nnz=%d, %d rhs: residual dense %.1e cholmod %.1e (< 1e-13), agree %.1e "
             "(< 1e-12)", pat_name[k], n, P.nnz, NRHS, rd, rc_, diff);
      free(v);
      free(b);
      free(xd);
      free(xc);
      free_pattern(&P);
    }
}

/* Refactorise with new values on the same pattern: the solution must satisfy
 * the new matrix (and therefore not the old one). */
static void test_refactor(mbd_la_kind kind, int pat, int n)
{
  pattern P;
  mbd_err err;
  mbd_la *la;
  double *v1, *v2, *b, *x1, *x2, r11, r22, r21;
  int rc = 0;
  make_pattern(&P, pat, n);
  v1 = make_values(&P);
  v2 = make_values(&P);
  b = random_rhs(n, 3);
  x1 = dup(b, (size_t)n * 3);
  x2 = dup(b, (size_t)n * 3);
  la = mbd_la_alloc(kind, n, P.colptr, P.rowidx, &err);
  if (!la) rc = err.code;
  if (!rc) rc = mbd_la_factor(la, v1, &err);
  if (!rc) rc = mbd_la_solve(la, 3, x1, &err);
  if (!rc) rc = mbd_la_factor(la, v2, &err);
  if (!rc) rc = mbd_la_solve(la, 3, x2, &err);
  r11 = residual(&P, v1, 3, x1, b);
  r22 = residual(&P, v2, 3, x2, b);
  r21 = residual(&P, v2, 3, x1, b);
  tap_ok(rc == 0 && r11 < 1e-13 && r22 < 1e-13 && r21 > 1e-6,
         "%s %s n=%d: refactorisation with new values: residuals %.1e, %.1e (old x vs new A "
         "%.1e)", mbd_la_name(kind), pat_name[pat], n, r11, r22, r21);
  mbd_la_free(la);
  free(v1);
  free(v2);
  free(b);
  free(x1);
  free(x2);
  free_pattern(&P);
}

static void test_auto(void)
{
  static const int sizes[] = {1, 4, 30, 64, 200};
  int k, s, all = 1, ok = 1, seen_dense = 0, seen_chol = 0;
  pattern P;
  for (k = 0; k < PAT_COUNT; k++)
    for (s = 0; s < (int)(sizeof sizes / sizeof *sizes); s++) {
      mbd_err err;
      mbd_la *la;
      mbd_la_kind want;
      make_pattern(&P, k, sizes[s]);
      want = mbd_la_choose(P.n, P.nnz);
      la = mbd_la_alloc(MBD_LA_AUTO, P.n, P.colptr, P.rowidx, &err);
      if (!la || mbd_la_backend(la) != want) all = 0;
      if (want == MBD_LA_DENSE) seen_dense++;
      if (want == MBD_LA_CHOLMOD) seen_chol++;
      if (want != MBD_LA_DENSE && want != MBD_LA_CHOLMOD) ok = 0;
      mbd_la_free(la);
      free_pattern(&P);
    }
  tap_ok(all && ok, "AUTO allocates what mbd_la_choose says for 20 patterns");
  tap_ok(seen_dense > 0 && seen_chol > 0,
         "mbd_la_choose picks both backends over these patterns (%d dense, %d cholmod)",
         seen_dense, seen_chol);
  tap_ok(mbd_la_choose(4, 10) == MBD_LA_DENSE && mbd_la_choose(200, 200 * 201 / 2) == MBD_LA_DENSE,
         "mbd_la_choose: a compass walker (n=4) and a dense n=200 pattern are dense");
  make_pattern(&P, PAT_STAR, 200);
  tap_ok(mbd_la_choose(200, P.nnz) == MBD_LA_CHOLMOD,
         "mbd_la_choose: a star of 200 (nnz %d) goes to CHOLMOD (bench: 30x faster)", P.nnz);
  free_pattern(&P);
  tap_ok(!strcmp(mbd_la_name(MBD_LA_DENSE), "dense") && !strcmp(mbd_la_name(MBD_LA_CHOLMOD), "cholmod") &&
             !strcmp(mbd_la_name(MBD_LA_AUTO), "auto"),
         "mbd_la_name: dense, cholmod, auto");
}

/* msg contains "column <col>" not followed by another digit */
static int names_column(const char *msg, int col)
{
  char want[32];
  const char *at = msg;
  size_t len;
  snprintf(want, sizeof want, "column %d", col);
  len = strlen(want);
  while ((at = strstr(at, want)) != NULL) {
    if (at[len] < '0' || at[len] > '9') return 1;
    at += len;
  }
  return 0;
}

/* Factor must fail with `code`; returns the message through err. */
static int factor_code(mbd_la_kind kind, const pattern *P, const double *v, mbd_err *err)
{
  mbd_la *la = mbd_la_alloc(kind, P->n, P->colptr, P->rowidx, err);
  int rc;
  if (!la) return 99;
  rc = mbd_la_factor(la, v, err);
  mbd_la_free(la);
  return rc;
}

static void test_singular(void)
{
  static const mbd_la_kind kinds[] = {MBD_LA_DENSE, MBD_LA_CHOLMOD};
  pattern P;
  double *v;
  int q, j, p;
  mbd_err err;

  for (q = 0; q < 2; q++) {   /* negative diagonal, dense n = 30, column 17 */
    make_pattern(&P, PAT_DENSE, 30);
    v = make_values(&P);
    v[P.colptr[17]] = -2.385;
    tap_ok(factor_code(kinds[q], &P, v, &err) == MBD_ESINGULAR && names_column(err.msg, 17),
           "%s: negative diagonal at column 17 (dense n=30) -> ESINGULAR (%s)", mbd_la_name(kinds[q]),
           err.msg);
    free(v);
    free_pattern(&P);
  }
  for (q = 0; q < 2; q++) {   /* n = 200: the LAPACK path of the dense backend */
    make_pattern(&P, PAT_BAND, 200);
    v = make_values(&P);
    v[P.colptr[150]] = -1.618;
    tap_ok(factor_code(kinds[q], &P, v, &err) == MBD_ESINGULAR && names_column(err.msg, 150),
           "%s: negative diagonal at column 150 (banded n=200) -> ESINGULAR (%s)",
           mbd_la_name(kinds[q]), err.msg);
    free(v);
    free_pattern(&P);
  }
  for (q = 0; q < 2; q++) {   /* negative diagonal on a leg of a star */
    make_pattern(&P, PAT_STAR, 7);
    v = make_values(&P);
    v[P.colptr[3]] = -0.731;
    tap_ok(factor_code(kinds[q], &P, v, &err) == MBD_ESINGULAR && names_column(err.msg, 3),
           "%s: negative diagonal at column 3 (star n=7) -> ESINGULAR (%s)", mbd_la_name(kinds[q]),
           err.msg);
    free(v);
    free_pattern(&P);
  }
  for (q = 0; q < 2; q++) {   /* singular PSD: exact rank-one 2×2 block (2.5,1.5)(2.5,1.5)' */
    make_pattern(&P, PAT_DENSE, 4);
    v = calloc((size_t)P.nnz, sizeof *v);
    v[0] = 6.25; v[1] = 3.75;                      /* column 0: rows 0..3 */
    v[4] = 2.25;                                   /* column 1: rows 1..3 */
    v[7] = 3.1; v[8] = 0.7;                        /* column 2: rows 2..3 */
    v[9] = 2.9;                                    /* column 3 */
    tap_ok(factor_code(kinds[q], &P, v, &err) == MBD_ESINGULAR,
           "%s: singular PSD matrix (rank-one block) -> ESINGULAR (%s)", mbd_la_name(kinds[q]),
           err.msg);
    free(v);
    free_pattern(&P);
  }
  for (q = 0; q < 2; q++) {   /* singular PSD: zero row/column 11 in a random n = 30 pattern */
    make_pattern(&P, PAT_RANDOM, 30);
    v = make_values(&P);
    for (j = 0; j < 30; j++)
      for (p = P.colptr[j]; p < P.colptr[j + 1]; p++)
        if (j == 11 || P.rowidx[p] == 11) v[p] = 0.0;
    tap_ok(factor_code(kinds[q], &P, v, &err) == MBD_ESINGULAR && names_column(err.msg, 11),
           "%s: zero row/column 11 (PSD, random n=30) -> ESINGULAR (%s)", mbd_la_name(kinds[q]),
           err.msg);
    free(v);
    free_pattern(&P);
  }
}

/* After a failed factorisation solve refuses; a good matrix then works. */
static void test_recover(mbd_la_kind kind)
{
  pattern P;
  mbd_err err;
  mbd_la *la;
  double *v, *b, *x;
  int rc1, rc2, rc3, rc4;
  make_pattern(&P, PAT_BAND, 30);
  v = make_values(&P);
  b = random_rhs(30, 2);
  x = dup(b, 60);
  la = mbd_la_alloc(kind, 30, P.colptr, P.rowidx, &err);
  rc1 = mbd_la_solve(la, 1, x, &err);   /* nothing factorised yet */
  v[P.colptr[29]] = -v[P.colptr[29]];
  rc2 = mbd_la_factor(la, v, &err);
  rc3 = mbd_la_solve(la, 2, x, &err);
  v[P.colptr[29]] = -v[P.colptr[29]];
  rc4 = mbd_la_factor(la, v, &err);
  if (!rc4) rc4 = mbd_la_solve(la, 2, x, &err);
  tap_ok(rc1 == MBD_EINVAL && rc2 == MBD_ESINGULAR && rc3 == MBD_EINVAL && rc4 == 0 &&
             residual(&P, v, 2, x, b) < 1e-13,
         "%s: solve before factor and after ESINGULAR -> EINVAL; refactor then solves (%d %d %d %d)",
         mbd_la_name(kind), rc1, rc2, rc3, rc4);
  mbd_la_free(la);
  free(v);
  free(b);
  free(x);
  free_pattern(&P);
}

static void test_nonfinite(mbd_la_kind kind)
{
  pattern P;
  mbd_err err;
  double *v;
  int rc1, rc2;
  make_pattern(&P, PAT_STAR, 7);
  v = make_values(&P);
  v[P.colptr[0] + 4] = NAN;
  rc1 = factor_code(kind, &P, v, &err);
  tap_ok(rc1 == MBD_ENONFINITE && strstr(err.msg, "row 4, column 0"),
         "%s: NaN off the diagonal -> ENONFINITE (%s)", mbd_la_name(kind), err.msg);
  v[P.colptr[0] + 4] = 0.25;
  v[P.colptr[5]] = -INFINITY;
  rc2 = factor_code(kind, &P, v, &err);
  tap_ok(rc2 == MBD_ENONFINITE && strstr(err.msg, "row 5, column 5"),
         "%s: -Inf on the diagonal -> ENONFINITE (%s)", mbd_la_name(kind), err.msg);
  free(v);
  free_pattern(&P);
}

static void test_invalid(void)
{
  /* 3×3 lower patterns: good = {0,1,2 | 1,2 | 2} */
  static const int cp_good[] = {0, 3, 5, 6}, ri_good[] = {0, 1, 2, 1, 2, 2};
  static const int cp_start[] = {1, 3, 5, 6};
  static const int cp_dec[] = {0, 3, 2, 6};
  static const int ri_range[] = {0, 1, 3, 1, 2, 2};
  static const int ri_unsorted[] = {0, 2, 1, 1, 2, 2};
  static const int ri_dup[] = {0, 1, 1, 1, 2, 2};
  static const int cp_nodiag[] = {0, 3, 4, 5}, ri_nodiag[] = {0, 1, 2, 2, 2};
  static const int cp_upper[] = {0, 3, 5, 7}, ri_upper[] = {0, 1, 2, 1, 2, 1, 2};
  static const struct {
    const char *what, *expect;   /* expect: part of the message */
    int kind, n;
    const int *cp, *ri;
  } cases[] = {
      {"n = 0", "n = 0", MBD_LA_DENSE, 0, cp_good, ri_good},
      {"n = -3", "n = -3", MBD_LA_CHOLMOD, -3, cp_good, ri_good},
      {"colptr NULL", "NULL", MBD_LA_DENSE, 3, NULL, ri_good},
      {"rowidx NULL", "NULL", MBD_LA_CHOLMOD, 3, cp_good, NULL},
      {"colptr[0] != 0", "colptr[0] = 1", MBD_LA_DENSE, 3, cp_start, ri_good},
      {"colptr not monotone", "not monotone at column 1", MBD_LA_CHOLMOD, 3, cp_dec, ri_good},
      {"row out of range", "row 3 out of range", MBD_LA_DENSE, 3, cp_good, ri_range},
      {"rows unsorted", "not strictly increasing (1 after 2)", MBD_LA_CHOLMOD, 3, cp_good, ri_unsorted},
      {"duplicate row", "(1 after 1)", MBD_LA_DENSE, 3, cp_good, ri_dup},
      {"missing diagonal", "column 1 has no diagonal", MBD_LA_AUTO, 3, cp_nodiag, ri_nodiag},
      {"entry above the diagonal", "row 1 is above the diagonal", MBD_LA_CHOLMOD, 3, cp_upper, ri_upper},
      {"unknown backend", "unknown backend 7", 7, 3, cp_good, ri_good},
  };
  int c;
  mbd_err err;
  mbd_la *la;
  for (c = 0; c < (int)(sizeof cases / sizeof *cases); c++) {
    err.code = 0;
    err.msg[0] = '\0';
    la = mbd_la_alloc((mbd_la_kind)cases[c].kind, cases[c].n, cases[c].cp, cases[c].ri, &err);
    tap_ok(!la && err.code == MBD_EINVAL && strstr(err.msg, cases[c].expect),
           "invalid input (%s) -> EINVAL: %s", cases[c].what, err.msg);
    mbd_la_free(la);
  }
  la = mbd_la_alloc(MBD_LA_DENSE, 3, cp_good, ri_good, NULL);   /* NULL err is allowed */
  tap_ok(la != NULL && mbd_la_backend(la) == MBD_LA_DENSE, "the valid 3x3 pattern allocates (err NULL)");
  mbd_la_free(la);
}

static void test_nrhs(mbd_la_kind kind)
{
  pattern P;
  mbd_err err;
  mbd_la *la;
  double *v, *b, *x;
  int n = 5, rc1, rc2, rc3, rc4, rc5;
  make_pattern(&P, PAT_DENSE, n);
  v = make_values(&P);
  b = random_rhs(n, 11);
  x = dup(b, (size_t)n * 11);
  la = mbd_la_alloc(kind, n, P.colptr, P.rowidx, &err);
  rc1 = mbd_la_factor(la, v, &err);
  rc2 = mbd_la_solve(la, n + 2, x, &err);   /* default limit is 1 + n */
  rc3 = mbd_la_reserve(la, -1, &err);
  rc4 = mbd_la_reserve(la, 11, &err);
  rc5 = mbd_la_solve(la, 11, x, &err);
  tap_ok(rc1 == 0 && rc2 == MBD_EINVAL && rc3 == MBD_EINVAL && rc4 == 0 && rc5 == 0 &&
             residual(&P, v, 11, x, b) < 1e-13 && mbd_la_solve(la, 0, x, NULL) == 0,
         "%s: nrhs above the reserve -> EINVAL, reserve(-1) -> EINVAL, reserve(11) then 11 rhs "
         "solve, 0 rhs is a no-op", mbd_la_name(kind));
  mbd_la_free(la);
  free(v);
  free(b);
  free(x);
  free_pattern(&P);
}

/* Every allocation failure in alloc gives ENOMEM (ASan checks for leaks). */
static void test_alloc_fail(mbd_la_kind kind, int pat, int n)
{
  pattern P;
  mbd_err err;
  mbd_la *la = NULL;
  long k;
  int all_enomem = 1, works;
  double *v, *b;
  make_pattern(&P, pat, n);
  for (k = 1; k < 100; k++) {
    mbd_alloc_fail_after(k, 1);
    la = mbd_la_alloc(kind, n, P.colptr, P.rowidx, &err);
    mbd_alloc_fail_after(0, 0);
    if (la) break;
    if (err.code != MBD_ENOMEM) all_enomem = 0;
  }
  v = make_values(&P);
  b = random_rhs(n, 1);
  works = la && !mbd_la_factor(la, v, &err) && !mbd_la_solve(la, 1, b, &err);
  tap_ok(all_enomem && k > 1 && works,
         "%s %s n=%d: each of the first %ld allocations failing -> ENOMEM, then alloc works",
         mbd_la_name(kind), pat_name[pat], n, k - 1);
  mbd_la_free(la);
  free(v);
  free(b);
  free_pattern(&P);
}

/* factor and solve never call mbd_malloc; CHOLMOD solves stop allocating
 * after the first. */
static void test_no_alloc(mbd_la_kind kind, int pat, int n)
{
  pattern P;
  mbd_err err;
  mbd_la *la;
  double *v, *b, *x;
  long made, cm0 = ss_mallocs;
  int rc = 0, r;
  make_pattern(&P, pat, n);
  v = make_values(&P);
  b = random_rhs(n, 9);
  x = dup(b, (size_t)n * 9);
  la = mbd_la_alloc(kind, n, P.colptr, P.rowidx, &err);
  rc = mbd_la_reserve(la, 9, &err);
  mbd_alloc_fail_after(1, 1);   /* every mbd allocation from now fails */
  for (r = 1; r <= 9 && !rc; r++) {
    memcpy(x, b, (size_t)n * 9 * sizeof *x);
    rc = mbd_la_factor(la, v, &err);
    if (!rc) rc = mbd_la_solve(la, r, x, &err);
  }
  made = mbd_alloc_fail_after(0, 0);
  tap_ok(rc == 0 && made == 0 && residual(&P, v, 9, x, b) < 1e-13,
         "%s %s n=%d: 9 factorisations and solves (1..9 rhs) make no mbd allocation",
         mbd_la_name(kind), pat_name[pat], n);
  if (kind == MBD_LA_CHOLMOD) {
    long before, during = 0, warm = ss_mallocs - cm0;
    for (r = 1; r <= 9 && !rc; r++) {
      rc = mbd_la_factor(la, v, &err);
      before = ss_mallocs;
      if (!rc) rc = mbd_la_solve(la, r, x, &err);
      during += ss_mallocs - before;
    }
    tap_ok(rc == 0 && during == 0 && warm > 0,
           "cholmod %s n=%d: once warmed up (%ld CHOLMOD allocations), solves with 1..9 rhs make "
           "none (%ld)", pat_name[pat], n, warm, during);
  }
  mbd_la_free(la);
  free(v);
  free(b);
  free(x);
  free_pattern(&P);
}

/* CHOLMOD's own allocations failing: ENOMEM from alloc and factor, no leak
 * of CHOLMOD objects, and recovery once memory is back. */
static void test_cholmod_oom(void)
{
  pattern P;
  mbd_err err;
  mbd_la *la = NULL;
  double *v, *b;
  long live0 = ss_live, k;
  int all = 1, rc, rc2;
  make_pattern(&P, PAT_RANDOM, 30);
  v = make_values(&P);
  b = random_rhs(30, 1);
  for (k = 1; k < 200; k++) {
    ss_mallocs = 0;
    ss_fail = k;
    la = mbd_la_alloc(MBD_LA_CHOLMOD, 30, P.colptr, P.rowidx, &err);
    ss_fail = 0;
    if (la) break;
    if (err.code != MBD_ENOMEM || ss_live != live0) all = 0;
  }
  tap_ok(all && la && k > 1,
         "cholmod: each of the first %ld CHOLMOD allocations in alloc failing -> ENOMEM, nothing "
         "left allocated", k - 1);
  ss_mallocs = 0;
  ss_fail = 1;
  rc = mbd_la_factor(la, v, &err);
  ss_fail = 0;
  rc2 = mbd_la_factor(la, v, &err);
  if (!rc2) rc2 = mbd_la_solve(la, 1, b, &err);
  tap_ok(rc == MBD_ENOMEM && rc2 == 0, "cholmod: factor with CHOLMOD out of memory -> ENOMEM, then "
         "factor and solve succeed (%d, %d)", rc, rc2);
  mbd_la_free(la);
  tap_ok(ss_live == live0, "cholmod: mbd_la_free releases every CHOLMOD object (%ld live)",
         ss_live - live0);
  free(v);
  free(b);
  free_pattern(&P);
}

int main(void)
{
  ss_hook();
  test_solves();
  test_refactor(MBD_LA_DENSE, PAT_DENSE, 30);
  test_refactor(MBD_LA_CHOLMOD, PAT_STAR, 200);
  test_refactor(MBD_LA_DENSE, PAT_RANDOM, 200);
  test_refactor(MBD_LA_CHOLMOD, PAT_BAND, 7);
  test_auto();
  test_singular();
  test_recover(MBD_LA_DENSE);
  test_recover(MBD_LA_CHOLMOD);
  test_nonfinite(MBD_LA_DENSE);
  test_nonfinite(MBD_LA_CHOLMOD);
  test_invalid();
  test_nrhs(MBD_LA_DENSE);
  test_nrhs(MBD_LA_CHOLMOD);
  test_alloc_fail(MBD_LA_DENSE, PAT_DENSE, 4);
  test_alloc_fail(MBD_LA_DENSE, PAT_RANDOM, 200);
  test_alloc_fail(MBD_LA_CHOLMOD, PAT_STAR, 30);
  test_no_alloc(MBD_LA_DENSE, PAT_DENSE, 7);
  test_no_alloc(MBD_LA_DENSE, PAT_STAR, 200);
  test_no_alloc(MBD_LA_CHOLMOD, PAT_STAR, 64);
  test_no_alloc(MBD_LA_CHOLMOD, PAT_DENSE, 200);
  test_cholmod_oom();
  return tap_done();
}
