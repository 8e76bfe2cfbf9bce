/* tests/bench/bench_la.c — factor + solve time per evaluation, dense backend
 * versus CHOLMOD, on the two pattern families the engine produces:
 *   star   a hip block (3×3) coupled to every leg coordinate, legs otherwise
 *          diagonal (a branched walker's M̄, an arrowhead matrix);
 *   dense  a full lower triangle (a serial chain in relative coordinates).
 * A small-n table compares the dense backend (hand-written Cholesky for small
 * n) with a direct LAPACK dpotrf + dpotrs on the same dense copy; build with
 * -DMBD_LA_SMALL_MAX=64 to see the hand-written code beyond its threshold.
 * Times are the best of several repeats, CLOCK_MONOTONIC, one right-hand side
 * per evaluation (argv[1] overrides the number of right-hand sides). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "libmbd/linalg/la.h"
#include "libmbd/util/alloc.h"

void dpotrf_(const char *uplo, const int *n, double *a, const int *lda, int *info);
void dpotrs_(const char *uplo, const int *n, const int *nrhs, const double *a,
             const int *lda, double *b, const int *ldb, int *info);

#define REPEATS 7
#define TARGET_S 4e-3   /* time per repeat */

typedef struct {
  int n, nnz;
  int *colptr, *rowidx;
  double *values;
} pattern;

static unsigned long long rng_state = 0x9e3779b97f4a7c15ULL;
static double urand(void)   /* xorshift64*, uniform in (-1, 1) */
{
  rng_state ^= rng_state >> 12;
  rng_state ^= rng_state << 25;
  rng_state ^= rng_state >> 27;
  return (double)((rng_state * 2685821657736338717ULL) >> 11) / 9007199254740992.0 * 2.0 - 1.0;
}

static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Star: columns 0..h-1 full below the diagonal, the rest diagonal only.
 * Values: random off-diagonals, diagonal dominant (so SPD). */
static void make_star(pattern *P, int n)
{
  int h = n < 3 ? n : 3, j, i, p = 0;
  double *rowsum = calloc((size_t)n, sizeof *rowsum);
  P->n = n;
  P->nnz = 0;
  for (j = 0; j < n; j++) P->nnz += j < h ? n - j : 1;
  P->colptr = malloc((size_t)(n + 1) * sizeof(int));
  P->rowidx = malloc((size_t)P->nnz * sizeof(int));
  P->values = malloc((size_t)P->nnz * sizeof(double));
  for (j = 0; j < n; j++) {
    P->colptr[j] = p;
    for (i = j; i < (j < h ? n : j + 1); i++) {
      P->rowidx[p] = i;
      P->values[p] = i == j ? 0.0 : urand();
      if (i != j) {
        rowsum[i] += fabs(P->values[p]);
        rowsum[j] += fabs(P->values[p]);
      }
      p++;
    }
  }
  P->colptr[n] = p;
  for (j = 0; j < n; j++) P->values[P->colptr[j]] = rowsum[j] + 1.0 + 0.5 * fabs(urand());
  free(rowsum);
}

/* Dense: A = B B' + n I, lower triangle. */
static void make_dense(pattern *P, int n)
{
  int i, j, k, p = 0;
  double *B = malloc((size_t)n * (size_t)n * sizeof *B);
  for (k = 0; k < n * n; k++) B[k] = urand();
  P->n = n;
  P->nnz = n * (n + 1) / 2;
  P->colptr = malloc((size_t)(n + 1) * sizeof(int));
  P->rowidx = malloc((size_t)P->nnz * sizeof(int));
  P->values = malloc((size_t)P->nnz * sizeof(double));
  for (j = 0; j < n; j++) {
    P->colptr[j] = p;
    for (i = j; i < n; i++) {
      double s = i == j ? n : 0.0;
      for (k = 0; k < n; k++) s += B[i + (size_t)k * n] * B[j + (size_t)k * n];
      P->rowidx[p] = i;
      P->values[p++] = s;
    }
  }
  P->colptr[n] = p;
  free(B);
}

/* Random pattern: each lower off-diagonal entry present with probability q,
 * diagonal dominant values. */
static void make_random(pattern *P, int n, double q)
{
  int i, j, p = 0, cap = n * (n + 1) / 2;
  double *rowsum = calloc((size_t)n, sizeof *rowsum);
  P->n = n;
  P->colptr = malloc((size_t)(n + 1) * sizeof(int));
  P->rowidx = malloc((size_t)cap * sizeof(int));
  P->values = malloc((size_t)cap * sizeof(double));
  for (j = 0; j < n; j++) {
    P->colptr[j] = p;
    for (i = j; i < n; i++) {
      if (i != j && 0.5 * (urand() + 1.0) >= q) continue;
      P->rowidx[p] = i;
      P->values[p] = i == j ? 0.0 : urand();
      if (i != j) {
        rowsum[i] += fabs(P->values[p]);
        rowsum[j] += fabs(P->values[p]);
      }
      p++;
    }
  }
  P->colptr[n] = P->nnz = p;
  for (j = 0; j < n; j++) P->values[P->colptr[j]] = rowsum[j] + 1.0 + 0.5 * fabs(urand());
  free(rowsum);
}

static void free_pattern(pattern *P)
{
  free(P->colptr);
  free(P->rowidx);
  free(P->values);
}

/* Best time (µs) of one factor + solve with nrhs right-hand sides. */
static double time_la(mbd_la_kind kind, const pattern *P, int nrhs)
{
  mbd_err err;
  mbd_la *la = mbd_la_alloc(kind, P->n, P->colptr, P->rowidx, &err);
  double *b0, *b, best = INFINITY, t;
  long reps = 1, r;
  int k, rep;
  if (!la) {
    fprintf(stderr, "bench_la: alloc: %s\n", err.msg);
    exit(1);
  }
  if (mbd_la_reserve(la, nrhs, &err)) exit(1);
  b0 = malloc((size_t)P->n * (size_t)nrhs * sizeof *b0);
  b = malloc((size_t)P->n * (size_t)nrhs * sizeof *b);
  for (k = 0; k < P->n * nrhs; k++) b0[k] = urand();
  for (;;) {                                  /* calibrate (also warms up) */
    t = now();
    for (r = 0; r < reps; r++) {
      memcpy(b, b0, (size_t)P->n * (size_t)nrhs * sizeof *b);
      if (mbd_la_factor(la, P->values, &err) || mbd_la_solve(la, nrhs, b, &err)) {
        fprintf(stderr, "bench_la: %s\n", err.msg);
        exit(1);
      }
    }
    t = now() - t;
    if (t >= TARGET_S || reps >= (1L << 24)) break;
    reps *= 2;
  }
  for (rep = 0; rep < REPEATS; rep++) {
    t = now();
    for (r = 0; r < reps; r++) {
      memcpy(b, b0, (size_t)P->n * (size_t)nrhs * sizeof *b);
      mbd_la_factor(la, P->values, NULL);
      mbd_la_solve(la, nrhs, b, NULL);
    }
    t = (now() - t) / (double)reps;
    if (t < best) best = t;
  }
  free(b0);
  free(b);
  mbd_la_free(la);
  return best * 1e6;
}

/* Direct LAPACK on a dense copy, as the dense backend does for large n. */
static double time_lapack(const pattern *P, int nrhs)
{
  int n = P->n, info, j, p, k, rep;
  double *a = malloc((size_t)n * (size_t)n * sizeof *a);
  double *b0 = malloc((size_t)n * (size_t)nrhs * sizeof *b0);
  double *b = malloc((size_t)n * (size_t)nrhs * sizeof *b);
  double best = INFINITY, t;
  long reps = 1, r;
  for (k = 0; k < n * nrhs; k++) b0[k] = urand();
  for (rep = -1; rep < REPEATS; rep++) {
    for (;;) {
      t = now();
      for (r = 0; r < reps; r++) {
        for (j = 0; j < n; j++) {
          memset(a + (size_t)j * n + j, 0, (size_t)(n - j) * sizeof *a);
          for (p = P->colptr[j]; p < P->colptr[j + 1]; p++) a[P->rowidx[p] + (size_t)j * n] = P->values[p];
        }
        memcpy(b, b0, (size_t)n * (size_t)nrhs * sizeof *b);
        dpotrf_("L", &n, a, &n, &info);
        dpotrs_("L", &n, &nrhs, a, &n, b, &n, &info);
      }
      t = now() - t;
      if (rep >= 0 || t >= TARGET_S || reps >= (1L << 24)) break;
      reps *= 2;
    }
    t /= (double)reps;
    if (rep >= 0 && t < best) best = t;
  }
  free(a);
  free(b0);
  free(b);
  return best * 1e6;
}

static void family(const char *name, void (*make)(pattern *, int), int nrhs)
{
  static const int sizes[] = {2, 4, 8, 16, 24, 32, 48, 64, 128, 256, 500};
  int ns = (int)(sizeof sizes / sizeof *sizes), s, cross = -1;
  printf("\nfamily %s (%d rhs)\n%6s %8s %8s %12s %12s %8s %8s\n", name, nrhs, "n", "nnz", "density",
         "dense_us", "cholmod_us", "ratio", "auto");
  for (s = 0; s < ns; s++) {
    pattern P;
    double td, tc, dens;
    make(&P, sizes[s]);
    td = time_la(MBD_LA_DENSE, &P, nrhs);
    tc = time_la(MBD_LA_CHOLMOD, &P, nrhs);
    dens = P.nnz / (0.5 * P.n * (P.n + 1.0));
    printf("%6d %8d %8.3f %12.3f %12.3f %8.3f %8s\n", P.n, P.nnz, dens, td, tc, tc / td,
           mbd_la_name(mbd_la_choose(P.n, P.nnz)));
    if (tc < td) {
      if (cross < 0) cross = P.n;
    } else {
      cross = -1;
    }
    free_pattern(&P);
  }
  if (cross > 0)
    printf("crossover %s: n = %d (CHOLMOD faster from here on)\n", name, cross);
  else
    printf("crossover %s: none (dense faster up to n = %d)\n", name, sizes[ns - 1]);
}

/* Where does a sparse pattern stop favouring CHOLMOD?  Random patterns fill
 * in, unlike the tree-structured M̄ of a walker, so this is the pessimistic
 * side; the sweep is over c = nnz_lower / n (entries per lower column). */
static void sweep(int nrhs)
{
  static const int sizes[] = {32, 64, 128, 256, 500};
  static const double per_col[] = {2, 3, 4, 5, 6, 8, 12};
  int s, t;
  printf("\nrandom patterns: cholmod_us / dense_us by c = nnz_lower/n (%d rhs)\n%6s", nrhs, "n");
  for (t = 0; t < (int)(sizeof per_col / sizeof *per_col); t++) printf("   c=%-4.0f@dens", per_col[t]);
  printf("\n");
  for (s = 0; s < (int)(sizeof sizes / sizeof *sizes); s++) {
    int n = sizes[s];
    printf("%6d", n);
    for (t = 0; t < (int)(sizeof per_col / sizeof *per_col); t++) {
      pattern P;
      double q = 2.0 * (per_col[t] - 1.0) / (n - 1.0);
      make_random(&P, n, q > 1 ? 1 : q);
      printf("  %6.3f@%5.3f", time_la(MBD_LA_CHOLMOD, &P, nrhs) / time_la(MBD_LA_DENSE, &P, nrhs),
             P.nnz / (0.5 * n * (n + 1.0)));
      fflush(stdout);
      free_pattern(&P);
    }
    printf("\n");
  }
  printf("(ratio@actual density; < 1: CHOLMOD faster)\n");
}

int main(int argc, char **argv)
{
  static const int small[] = {1, 2, 3, 4, 6, 8, 12, 16, 24, 32, 48, 64, 80, 96, 128};
  int nrhs = argc > 1 ? atoi(argv[1]) : 1, s;
  if (nrhs < 1) nrhs = 1;
  printf("bench_la: factor + solve per evaluation, best of %d repeats\n", REPEATS);
  printf("\nsmall dense n: dense backend vs direct LAPACK dpotrf+dpotrs (%d rhs)\n", nrhs);
  printf("%6s %12s %12s %8s\n", "n", "backend_us", "lapack_us", "ratio");
  for (s = 0; s < (int)(sizeof small / sizeof *small); s++) {
    pattern P;
    double tb, tl;
    make_dense(&P, small[s]);
    tb = time_la(MBD_LA_DENSE, &P, nrhs);
    tl = time_lapack(&P, nrhs);
    printf("%6d %12.3f %12.3f %8.3f\n", P.n, tb, tl, tb / tl);
    free_pattern(&P);
  }
  family("star", make_star, nrhs);
  family("dense", make_dense, nrhs);
  sweep(nrhs);
  return 0;
}
