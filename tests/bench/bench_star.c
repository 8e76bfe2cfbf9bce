/* tests/bench/bench_star.c — dense versus CHOLMOD at the model level, on
 * growing model families written by tests/bench/gen_models.c to a temporary
 * directory:
 *   star   hip (xh, yh, th) + N legs, feet on legs 1 and 2, foot1 enforced:
 *          M̄ is an arrowhead with 4N + 5 stored entries, 3 right-hand sides;
 *   star2  hip (xh, yh) + N legs, no feet: 3N + 2 entries, 1 right-hand side
 *          (how the crossover moves with the pattern and the solves);
 *   chain  N-link pendulum in relative coordinates, no contacts: M̄ dense.
 * For every N: the generation time (mbd_model_load: XML, symbolic TMT,
 * tapes; process CPU time), then at one random state the time of mbd_forward
 * (dynamics tape + factorisation of M̄ + solves + Schur complement) with
 * MBD_LA_DENSE and with MBD_LA_CHOLMOD, the tape alone, and the backend's
 * factorise + solve alone (best of REPEATS, thread CPU time, the jobs'
 * repeats interleaved); the ratios cholmod/dense; the backend MBD_LA_AUTO
 * picks (mbd_la_choose) and whether that is the faster one, judged on factor
 * + solve (the part that differs: where the tape dominates, the mbd_forward
 * ratio is 1 ± noise); the crossover per family.  A family stops when
 * generating one model takes more than GEN_LIMIT_S.  Usage:
 *   bench_star [star|star2|chain] [N ...]  (default: every family, the lists below) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "libmbd/mbd.h"
#include "tests/bench/gen_models.h"

#define REPEATS 11
#define TARGET_S 3e-3     /* CPU time per repeat */
#define GEN_LIMIT_S 20.0  /* stop a family beyond this generation (CPU) time */

static const int STAR_N[] = {2, 4, 8, 12, 16, 24, 32, 48, 64, 128, 256, 500};
static const int STAR2_N[] = {8, 12, 14, 16, 18, 20, 22, 24, 32, 64};
static const int CHAIN_N[] = {2, 4, 8, 16, 24, 32, 48, 64};  /* 64: the nesting limit */

enum { FAM_STAR, FAM_STAR2, FAM_CHAIN };
static const char *const FAM_NAME[] = {"star", "star2", "chain"};
static const char *const FAM_DESC[] = {
    "hip xh, yh, th + N legs, 2 feet, foot1 enforced (3 right-hand sides)",
    "hip xh, yh only + N legs, no feet (1 right-hand side)",
    "N-link pendulum, relative angles, no contacts"};

static unsigned long long rng_state = 0x2545f4914f6cdd1dULL;
static double urand(void)   /* xorshift64*, uniform in (-1, 1) */
{
  rng_state ^= rng_state >> 12;
  rng_state ^= rng_state << 25;
  rng_state ^= rng_state >> 27;
  return (double)((rng_state * 2685821657736338717ULL) >> 11) / 9007199254740992.0 * 2.0 - 1.0;
}

/* CPU time of the process (generation; the library runs no threads of its
 * own, and a loaded machine does not inflate it as it does wall-clock time). */
static double proc_now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* CPU time of this thread: on a shared machine it leaves out the time the
 * thread is descheduled, which wall-clock best-of-N does not reliably do. */
static double cpu_now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

enum { JOB_TAPE, JOB_FORWARD, JOB_LA };

typedef struct {
  const mbd_model *m;
  mbd_data *d;
  int what;
  int nrhs;            /* JOB_LA: right-hand sides, rhs0 (nq × nrhs) copied to rhs */
  const double *rhs0;
  double *rhs;
  long iters;
  double best;
} job;

/* JOB_LA is the backend-dependent part of mbd_forward alone: factorise this
 * state's M̄ (d->dyn, from a previous mbd_forward) and solve for 1 + the
 * number of enforced constraint rows right-hand sides (f̄ and Dᵀ). */
static int run_once(job *j, mbd_err *err)
{
  int rc;
  switch (j->what) {
  case JOB_TAPE:
    mbd_tape_eval(j->m->tape_dyn, j->d->in, j->d->dyn, j->d->work);
    return MBD_OK;
  case JOB_FORWARD:
    return mbd_forward(j->m, j->d, err);
  default:
    if ((rc = mbd_la_factor(j->d->la, j->d->dyn + j->m->dyn.mbar, err)) != MBD_OK) return rc;
    memcpy(j->rhs, j->rhs0, (size_t)j->m->nq * (size_t)j->nrhs * sizeof(double));
    return mbd_la_solve(j->d->la, j->nrhs, j->rhs, err);
  }
}

/* Iterations per repeat so that one repeat takes about TARGET_S. */
static int calibrate(job *j)
{
  mbd_err err;
  long iters = 1, k;
  for (;;) {
    double t0 = cpu_now(), dt;
    for (k = 0; k < iters; k++)
      if (run_once(j, &err) != MBD_OK) {
        fprintf(stderr, "mbd_forward: %s\n", err.msg);
        return -1;
      }
    dt = cpu_now() - t0;
    if (dt >= TARGET_S || iters >= (1L << 24)) break;
    iters = dt > 0 ? (long)(iters * 1.2 * TARGET_S / dt) + 1 : iters * 8;
  }
  j->iters = iters;
  j->best = HUGE_VAL;
  return 0;
}

/* Best time per call of each job in seconds; the repeats of the jobs are
 * interleaved, so that a slow phase of the machine hits all of them. */
static int best_times(int njobs, job *jobs)
{
  mbd_err err;
  int r, i;
  long k;
  for (i = 0; i < njobs; i++)
    if (calibrate(&jobs[i]) != 0) return -1;
  for (r = 0; r < REPEATS; r++)
    for (i = 0; i < njobs; i++) {
      job *j = &jobs[i];
      double t0 = cpu_now(), dt;
      for (k = 0; k < j->iters; k++) run_once(j, &err);
      dt = (cpu_now() - t0) / (double)j->iters;
      if (dt < j->best) j->best = dt;
    }
  return 0;
}

static double max_rel_diff(int n, const double *a, const double *b)
{
  double scale = 0.0, diff = 0.0;
  int i;
  for (i = 0; i < n; i++) {
    if (fabs(b[i]) > scale) scale = fabs(b[i]);
    if (fabs(a[i] - b[i]) > diff) diff = fabs(a[i] - b[i]);
  }
  return diff / (scale > 0.0 ? scale : 1.0);
}

typedef struct {
  int n;
  double ratio;      /* mbd_forward cholmod / dense */
  double la_ratio;   /* factor + solve alone */
} point;

/* One row of the table; returns 0 = ok, 1 = stop the family, -1 = error. */
static int bench_one(const char *dir, int fam, int N, point *pt)
{
  mbd_err err;
  int star = fam != FAM_CHAIN;
  char *path = fam == FAM_STAR    ? gen_star_file(dir, N, 1, 2)
               : fam == FAM_STAR2 ? gen_star_file(dir, N, 0, 0)
                                  : gen_chain_file(dir, N);
  mbd_model *m;
  mbd_data *dd = NULL, *dc = NULL;
  double t0, gen_ms, t_tape, t_dense, t_chol, la_dense, la_chol, diff;
  mbd_la_kind pick;
  int i, rc = 0;
  if (!path) return -1;
  t0 = proc_now();
  m = mbd_model_load(path, 0, NULL, &err);
  gen_ms = 1e3 * (proc_now() - t0);
  free(path);
  if (!m) {
    fprintf(stderr, "%s N = %d: %s\n", FAM_NAME[fam], N, err.msg);
    return -1;
  }
  dd = mbd_data_alloc(m, &err);
  dc = dd ? mbd_data_alloc(m, &err) : NULL;
  if (!dc) goto fail;
  pick = mbd_la_backend(dd->la);
  if (mbd_data_set_backend(m, dd, MBD_LA_DENSE, &err) != MBD_OK ||
      mbd_data_set_backend(m, dc, MBD_LA_CHOLMOD, &err) != MBD_OK)
    goto fail;
  /* a random state: angles in ±0.3 rad, rates in ±1, hip at leg height */
  for (i = 0; i < m->nq; i++) {
    dd->q[i] = 0.3 * urand();
    dd->qd[i] = urand();
  }
  if (star) dd->q[1] = 0.4 + 0.05 * urand();
  for (i = 0; i < m->nc; i++) dd->active[i] = (i == 0);
  mbd_data_copy_state(m, dc, dd);

  if (mbd_forward(m, dd, &err) != MBD_OK || mbd_forward(m, dc, &err) != MBD_OK) goto fail;
  {
    /* right-hand sides for JOB_LA: f̄ and the enforced rows of D */
    int nq = m->nq, na = mbd_active_rows(m, dd, dd->rows), r, k;
    size_t sz = (size_t)nq * (size_t)(1 + na);
    double *rhs = malloc(3 * sz * sizeof(double));
    if (!rhs) goto fail_quiet;
    memcpy(rhs, dd->dyn + m->dyn.fbar, (size_t)nq * sizeof(double));
    for (r = 0; r < na; r++)
      for (k = 0; k < nq; k++) rhs[(size_t)(1 + r) * nq + k] = dd->dyn[m->dyn.D + dd->rows[r] * nq + k];
    job jobs[5] = {{m, dd, JOB_TAPE, 0, NULL, NULL, 0, 0},
                   {m, dd, JOB_FORWARD, 0, NULL, NULL, 0, 0},
                   {m, dc, JOB_FORWARD, 0, NULL, NULL, 0, 0},
                   {m, dd, JOB_LA, 1 + na, rhs, rhs + sz, 0, 0},
                   {m, dc, JOB_LA, 1 + na, rhs, rhs + 2 * sz, 0, 0}};
    rc = best_times(5, jobs);
    free(rhs);
    if (rc != 0) goto fail_quiet;
    t_tape = jobs[0].best;
    t_dense = jobs[1].best;
    t_chol = jobs[2].best;
    la_dense = jobs[3].best;
    la_chol = jobs[4].best;
  }
  diff = max_rel_diff(m->nq, dc->qdd, dd->qdd);
  if (m->ncomp > 0) {
    double dl = max_rel_diff(m->ncomp, dc->lambda, dd->lambda);
    if (dl > diff) diff = dl;
  }
  {
    /* judged on the backend's own part: in a tape-dominated model the
     * mbd_forward ratio is 1 ± noise */
    mbd_la_kind faster = la_chol < la_dense ? MBD_LA_CHOLMOD : MBD_LA_DENSE;
    printf("%5d %5d %7d %9.1f %8.2f %9.2f %9.2f %6.3f %9.2f %9.2f %6.3f  %-7s%s %7.1e\n", N,
           m->nq, m->mbar_nnz, gen_ms, 1e6 * t_tape, 1e6 * t_dense, 1e6 * t_chol,
           t_chol / t_dense, 1e6 * la_dense, 1e6 * la_chol, la_chol / la_dense, mbd_la_name(pick),
           pick == faster ? "    " : " (*)", diff);
  }
  fflush(stdout);
  pt->n = N;
  pt->ratio = t_chol / t_dense;
  pt->la_ratio = la_chol / la_dense;
  if (gen_ms > 1e3 * GEN_LIMIT_S) rc = 1;
  goto done;
fail:
  fprintf(stderr, "%s N = %d: %s\n", FAM_NAME[fam], N, err.msg);
fail_quiet:
  rc = -1;
done:
  mbd_data_free(dd);
  mbd_data_free(dc);
  mbd_model_free(m);
  return rc;
}

/* The crossover: the first N from which CHOLMOD is faster at every larger N. */
static void crossover(const char *fam, const char *what, int np, const point *pts, int la)
{
  int k, cross = -1;
  for (k = np - 1; k >= 0 && (la ? pts[k].la_ratio : pts[k].ratio) < 1.0; k--) cross = pts[k].n;
  if (np == 0) return;
  if (cross < 0)
    printf("# %s crossover (%s): dense is faster at the largest N (%d, ratio %.2f)\n", fam, what,
           pts[np - 1].n, la ? pts[np - 1].la_ratio : pts[np - 1].ratio);
  else if (k < 0)
    printf("# %s crossover (%s): CHOLMOD is faster at every measured N (from %d)\n", fam, what,
           cross);
  else
    printf("# %s crossover (%s): CHOLMOD faster from N = %d on (N = %d: ratio %.2f)\n", fam,
           what, cross, pts[k].n, la ? pts[k].la_ratio : pts[k].ratio);
}

static int bench_family(const char *dir, int fam, int count, const int *list)
{
  point pts[64];
  int k, np = 0, rc = 0;
  printf("\n%s family (%s)\n", FAM_NAME[fam], FAM_DESC[fam]);
  printf("%5s %5s %7s %9s %8s %9s %9s %6s %9s %9s %6s  %-11s %7s\n", "N", "nq", "nnz",
         "gen ms", "tape us", "dense us", "chol us", "ch/de", "LA de us", "LA ch us", "LA c/d",
         "auto", "|diff|");
  for (k = 0; k < count && np < 64; k++) {
    rc = bench_one(dir, fam, list[k], &pts[np]);
    if (rc < 0) return -1;
    np++;
    if (rc == 1) {
      printf("# generation took more than %.0f s: %s family stopped at N = %d\n", GEN_LIMIT_S,
             FAM_NAME[fam], list[k]);
      break;
    }
  }
  crossover(FAM_NAME[fam], "mbd_forward", np, pts, 0);
  crossover(FAM_NAME[fam], "factor + solve", np, pts, 1);
  return 0;
}

int main(int argc, char **argv)
{
  static const int *const lists[] = {STAR_N, STAR2_N, CHAIN_N};
  static const int counts[] = {(int)(sizeof STAR_N / sizeof *STAR_N),
                               (int)(sizeof STAR2_N / sizeof *STAR2_N),
                               (int)(sizeof CHAIN_N / sizeof *CHAIN_N)};
  char *dir;
  int rc = 0, which = 7, nlist = 0, k, f;
  int list[64];
  for (f = 0; f < 3; f++)
    if (argc > 1 && !strcmp(argv[1], FAM_NAME[f])) which = 1 << f;
  for (k = which == 7 ? 1 : 2; k < argc && nlist < 64; k++) {
    list[nlist] = atoi(argv[k]);
    if (list[nlist] < 1) {
      fprintf(stderr, "usage: bench_star [star|star2|chain] [N ...]\n");
      return 2;
    }
    nlist++;
  }
  if (!(dir = gen_tmpdir("mbd_bench_star"))) return 1;
  printf("mbd_forward per evaluation, best of %d (thread CPU time); ch/de = cholmod/dense; "
         "(*) = AUTO (mbd_la_choose) picks the slower backend (by LA c/d);\n|diff| = max relative "
         "difference of qdd, lambda between the backends; LA = the backend's part alone "
         "(mbd_la_factor of this M̄ + mbd_la_solve with f̄ and the enforced Dᵀ rows)\n", REPEATS);
  for (f = 0; f < 3; f++)
    if (which & (1 << f))
      rc |= bench_family(dir, f, nlist ? nlist : counts[f], nlist ? list : lists[f]);
  gen_rmdir(dir);
  free(dir);
  return rc ? 1 : 0;
}
