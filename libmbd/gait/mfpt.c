/* libmbd/gait/mfpt.c — the mean first-passage time on stochastic terrain
 * by Monte Carlo and by a Markov chain on a mesh of the section (see
 * mfpt.h), in parallel with OpenMP. */
#include "libmbd/gait/mfpt.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "libmbd/gait/multifloor.h"
#include "libmbd/util/alloc.h"

/* ---- random heights: a pure function of (seed, walker, step) ---- */

static uint64_t mix64(uint64_t z)
{
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/* a uniform in (0, 1): the top 53 bits, offset by half a unit (never 0) */
static double unit(uint64_t x) { return ((double)(x >> 11) + 0.5) * 0x1.0p-53; }

double mbd_mfpt_normal(uint64_t seed, uint64_t walker, uint64_t step)
{
  uint64_t k = mix64(mix64(mix64(seed) ^ walker) ^ step);
  double u1 = unit(k), u2 = unit(mix64(k));
  return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

/* ---- the step: 1 completed, 0 no step (a fall), < 0 an error ---- */

static int step(mbd_gait *g, const double *v, double hp, double h, double *sv, mbd_err *err)
{
  mbd_step_info info;
  mbd_err e2;
  int nv = mbd_gait_nv(g);
  memset(&e2, 0, sizeof e2);
  int rc = mbd_gait_map_floor(g, v, hp, h, sv, &info, &e2);
  if (rc == MBD_ENOCONV || rc == MBD_EDOMAIN || rc == MBD_ESINGULAR) return 0;
  if (rc != MBD_OK) {
    if (err) *err = e2;
    return rc;
  }
  if (info.outcome != MBD_OUT_COMPLETED) return 0;
  for (int i = 0; i < nv; i++)
    if (!isfinite(sv[i]))
      return mbd_err_set(err, MBD_ENONFINITE, "mfpt: the step map gave a value that is not finite");
  return 1;
}

/* The chain's maps from one state to several levels at once (the
 * multi-floor map: one shared stance phase, libmbd/gait/multifloor.h):
 * a thread's buffers for up to K levels */
typedef struct ch_work {
  mbd_gait_floors *f;
  double *sv, *hs;
  mbd_step_info *info;
  int *rc, *cs, *r;
} ch_work;

static void works_free(ch_work *w, int nt)
{
  if (!w) return;
  for (int t = 0; t < nt; t++) {
    mbd_gait_floors_free(w[t].f);
    mbd_free(w[t].sv);
    mbd_free(w[t].hs);
    mbd_free(w[t].info);
    mbd_free(w[t].rc);
    mbd_free(w[t].cs);
    mbd_free(w[t].r);
  }
  mbd_free(w);
}

/* one set per gait (serially, as gaits_alloc) */
static ch_work *works_alloc(mbd_gait **g, int nt, int K, mbd_err *err)
{
  ch_work *w = mbd_calloc((size_t)nt, sizeof *w);
  if (!w) goto oom;
  for (int t = 0; t < nt; t++) {
    int nv = mbd_gait_nv(g[t]);
    if (!(w[t].f = mbd_gait_floors_alloc(g[t], err))) {
      works_free(w, nt);
      return NULL;
    }
    w[t].sv = mbd_calloc((size_t)K * (size_t)nv, sizeof(double));
    w[t].hs = mbd_calloc((size_t)K, sizeof(double));
    w[t].info = mbd_calloc((size_t)K, sizeof *w[t].info);
    w[t].rc = mbd_calloc((size_t)K, sizeof(int));
    w[t].cs = mbd_calloc((size_t)K, sizeof(int));
    w[t].r = mbd_calloc((size_t)K, sizeof(int));
    if (!w[t].sv || !w[t].hs || !w[t].info || !w[t].rc || !w[t].cs || !w[t].r) {
      works_free(w, nt);
      goto oom;
    }
  }
  return w;
oom:
  mbd_err_set(err, MBD_ENOMEM, "out of memory");
  return NULL;
}

/* step() at the n levels h from (v, hp), by one multi-floor map: r[b] as
 * step's return for b below the first error (r[b] < 0, its message in err:
 * the separate map made again for it), sv + b·nv the maps; the return is
 * that error, or MBD_OK.  Bit for bit the n step() calls in order. */
static int steps_at(ch_work *w, mbd_gait *g, const double *v, double hp, int n, const double *h, int *r, double *sv,
                    mbd_err *err)
{
  int nv = mbd_gait_nv(g), rc;
  if ((rc = mbd_gait_map_floors(w->f, v, hp, n, h, sv, w->info, w->rc, NULL, err)) != MBD_OK) {
    for (int b = 0; b < n; b++) r[b] = rc;   /* (out of memory) */
    return rc;
  }
  for (int b = 0; b < n; b++) {
    int rb = w->rc[b];
    if (rb == MBD_ENOCONV || rb == MBD_EDOMAIN || rb == MBD_ESINGULAR) {
      r[b] = 0;
      continue;
    }
    if (rb != MBD_OK) {   /* its message: the same map again */
      double s1[MBD_GAIT_MAX_NV];
      mbd_step_info i1;
      mbd_err e2;
      memset(&e2, 0, sizeof e2);
      rc = mbd_gait_map_floor(g, v, hp, h[b], s1, &i1, &e2);
      if (err) *err = e2;
      return r[b] = rc != MBD_OK ? rc : rb;
    }
    if (w->info[b].outcome != MBD_OUT_COMPLETED) {
      r[b] = 0;
      continue;
    }
    for (int i = 0; i < nv; i++)
      if (!isfinite(sv[(size_t)b * nv + i]))
        return r[b] = mbd_err_set(err, MBD_ENONFINITE, "mfpt: the step map gave a value that is not finite");
    r[b] = 1;
  }
  return MBD_OK;
}

/* one gait per thread, allocated serially (the allocator's failure-injection
 * counter is not thread-safe) */
static mbd_gait **gaits_alloc(const mbd_model *m, const mbd_gait_opts *o, const double *p, int nt,
                              mbd_err *err)
{
  mbd_gait **g = mbd_calloc((size_t)nt, sizeof *g);
  if (!g) {
    mbd_err_set(err, MBD_ENOMEM, "out of memory");
    return NULL;
  }
  for (int t = 0; t < nt; t++) {
    if (!(g[t] = mbd_gait_alloc(m, o, err))) {
      for (int u = 0; u < t; u++) mbd_gait_free(g[u]);
      mbd_free(g);
      return NULL;
    }
    if (p) memcpy(mbd_gait_data(g[t])->p, p, (size_t)m->np * sizeof(double));
  }
  return g;
}

static void gaits_free(mbd_gait **g, int nt)
{
  if (!g) return;
  for (int t = 0; t < nt; t++) mbd_gait_free(g[t]);
  mbd_free(g);
}

static int threads_for(int asked, long work)
{
  int nt = 1;
#ifdef _OPENMP
  nt = asked > 0 ? asked : omp_get_max_threads();
#else
  (void)asked;
#endif
  if (nt < 1) nt = 1;
  if (nt > work) nt = (int)work;
  return nt < 1 ? 1 : nt;
}

static int dist_check(const mbd_mfpt_dist *d, mbd_err *err)
{
  if (d && d->parts > 1 && (!d->share || d->part < 0 || d->part >= d->parts))
    return mbd_err_set(err, MBD_EINVAL, "mfpt: part %d of %d parts (from 0), or no share function", d->part,
                       d->parts);
  return MBD_OK;
}

static int section_check(const mbd_model *m, const double *vstar, mbd_err *err)
{
  if (!m->section.present || m->section.n_indep == 0)
    return mbd_err_set(err, MBD_EMODEL, "%s: the model has no <section>; the MFPT needs one", m->file);
  for (int i = 0; i < m->section.n_indep; i++)
    if (!isfinite(vstar[i])) return mbd_err_set(err, MBD_ENONFINITE, "mfpt: v* is not finite");
  return MBD_OK;
}

/* ---- Monte Carlo ---- */

#define MC_BLOCK MBD_MFPT_MC_BLOCK   /* walkers a task: the sums are added block by block, in order */

/* this part and the number of parts of s's distribution (0 and 1: none) */
static int dist_parts(const mbd_mfpt_dist *d, int *part)
{
  *part = 0;
  if (!d || d->parts <= 1 || !d->share) return 1;
  *part = d->part;
  return d->parts;
}

/* the collective exchange (a no-op when not distributed); items NULL: this
 * part failed, the call only lets the others know (and fails).  In slices
 * of whole rounds (group · parts items: the owners stay the same) of about
 * 2^28 bytes, so that no single exchange is too large for an MPI count. */
static int dist_share(const mbd_mfpt_dist *d, void *items, size_t item_size, long n, long group)
{
  int part, parts = dist_parts(d, &part);
  if (parts == 1) return items ? 0 : -1;
  if (!items) {
    (void)d->share(d->ctx, NULL, item_size, n, group);
    return -1;
  }
  long round = group * parts, rounds = (long)((1UL << 28) / ((size_t)round * item_size + 1));
  long chunk = (rounds > 1 ? rounds : 1) * round;
  for (long a = 0; a < n; a += chunk)
    if (d->share(d->ctx, (char *)items + (size_t)a * item_size, item_size, n - a < chunk ? n - a : chunk, group))
      return -1;
  return 0;
}

typedef struct mc_block {
  long fallen, censored, maps, n_states;
  double sum_t, sum_t2;
  int t_min, t_max;
  double s1[MBD_GAIT_MAX_NV], s2[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV];
  double vmin[MBD_GAIT_MAX_NV], vmax[MBD_GAIT_MAX_NV];
  int rc;
  mbd_err err;
  int done;
} mc_block;

static void mc_walk_block(mbd_gait *g, const double *vstar, const mbd_mfpt_mc_spec *s, long w0, long w1,
                          mc_block *b, int *tout, double *keep, int *nkeep)
{
  int nv = mbd_gait_nv(g);
  b->t_min = s->max_steps;
  b->t_max = 0;
  for (int i = 0; i < nv; i++) {
    b->vmin[i] = INFINITY;
    b->vmax[i] = -INFINITY;
  }
  for (long w = w0; w < w1; w++) {
    double v[MBD_GAIT_MAX_NV], sv[MBD_GAIT_MAX_NV], hp = 0.0;
    int T = 0, fell = 0;
    memcpy(v, vstar, (size_t)nv * sizeof(double));
    for (int k = 1; k <= s->max_steps; k++) {
      double h = s->sigma * mbd_mfpt_normal(s->seed, (uint64_t)w, (uint64_t)k);
      int r = step(g, v, hp, h, sv, &b->err);
      b->maps++;
      T = k;
      if (r < 0) {
        b->rc = r;
        mbd_err_prefix(&b->err, "mfpt: walker %ld, step %d: ", w, k);
        return;
      }
      if (r == 0) {
        fell = 1;
        break;
      }
      memcpy(v, sv, (size_t)nv * sizeof(double));
      hp = h;
      b->n_states++;
      if (keep) {   /* walker w's slots: max_steps states */
        memcpy(keep + ((size_t)w * s->max_steps + nkeep[w]) * nv, v, (size_t)nv * sizeof(double));
        nkeep[w]++;
      }
      for (int i = 0; i < nv; i++) {
        double di = v[i] - vstar[i];
        b->s1[i] += di;
        for (int j = 0; j < nv; j++) b->s2[i + j * nv] += di * (v[j] - vstar[j]);
        b->vmin[i] = fmin(b->vmin[i], v[i]);
        b->vmax[i] = fmax(b->vmax[i], v[i]);
      }
    }
    if (fell) b->fallen++;
    else b->censored++;
    b->sum_t += T;
    b->sum_t2 += (double)T * T;
    if (T < b->t_min) b->t_min = T;
    if (T > b->t_max) b->t_max = T;
    if (tout) tout[w] = T;
  }
  b->done = 1;
}

int mbd_mfpt_mc(const mbd_model *m, const mbd_gait_opts *o, const double *p, const double *vstar,
                const mbd_mfpt_mc_spec *s, mbd_mfpt_mc_result *r, int *t, mbd_mfpt_progress progress,
                void *ctx, volatile sig_atomic_t *cancel, mbd_err *err)
{
  int rc;
  memset(r, 0, sizeof *r);
  if (!m || !s || !r || !vstar) return mbd_err_set(err, MBD_EINVAL, "mfpt: missing argument");
  if (!isfinite(s->sigma) || s->sigma < 0.0)
    return mbd_err_set(err, MBD_EINVAL, "mfpt: sigma %g: the floor's standard deviation must be >= 0", s->sigma);
  if (s->walkers < 1 || s->max_steps < 1)
    return mbd_err_set(err, MBD_EINVAL, "mfpt: needs walkers >= 1 and max_steps >= 1 (got %ld, %d)", s->walkers,
                       s->max_steps);
  if ((rc = section_check(m, vstar, err)) != MBD_OK || (rc = dist_check(s->dist, err)) != MBD_OK) return rc;
  int nv = m->section.n_indep, part, parts = dist_parts(s->dist, &part);
  long nb = (s->walkers + MC_BLOCK - 1) / MC_BLOCK, done = 0;
  long nown = nb / parts + (part < nb % parts ? 1 : 0);   /* blocks part, part + parts, ... */
  int nt = threads_for(s->threads, nown);
  volatile int stop = 0;
  mc_block *blk = mbd_calloc((size_t)nb, sizeof *blk);
  double *keep = NULL;
  int *nkeep = NULL;
  if (s->keep && (double)s->walkers * s->max_steps * nv > 5e8) {   /* the same on every part */
    mbd_free(blk);
    return mbd_err_set(err, MBD_EINVAL, "mfpt: %ld walkers x %d steps are too many states to keep", s->walkers,
                       s->max_steps);
  }
  if (s->keep) {
    keep = mbd_malloc((size_t)s->walkers * (size_t)s->max_steps * (size_t)nv * sizeof(double));
    nkeep = mbd_calloc((size_t)s->walkers, sizeof *nkeep);
  }
  mbd_gait **g = NULL;
  if (!blk || (s->keep && (!keep || !nkeep)) || !(g = gaits_alloc(m, o, p, nt, err))) {
    if (!g && blk && (!s->keep || (keep && nkeep))) rc = err ? err->code : MBD_ENOMEM;
    else rc = mbd_err_set(err, MBD_ENOMEM, "out of memory");
    (void)dist_share(s->dist, NULL, 0, 0, 0);   /* the other parts fail too */
    mbd_free(blk);
    mbd_free(keep);
    mbd_free(nkeep);
    return rc;
  }
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic) num_threads(nt)
#endif
  for (long j = 0; j < nown; j++) {
    int th = 0;
    long k = part + j * parts;
#ifdef _OPENMP
    th = omp_get_thread_num();
#endif
    if (stop || (cancel && *cancel)) continue;
    long w0 = k * MC_BLOCK, w1 = w0 + MC_BLOCK < s->walkers ? w0 + MC_BLOCK : s->walkers;
    mc_walk_block(g[th], vstar, s, w0, w1, &blk[k], t, keep, nkeep);
    if (blk[k].rc) stop = 1;
#ifdef _OPENMP
#pragma omp critical(mbd_mfpt_progress)
#endif
    {
      done += w1 - w0;
      if (progress && progress(ctx, done, s->walkers)) stop = 1;
    }
  }
  gaits_free(g, nt);
  /* every part's blocks (and their walkers' T and states) on every part */
  if (parts > 1 &&
      (dist_share(s->dist, blk, sizeof *blk, nb, 1) || (t && dist_share(s->dist, t, sizeof *t, s->walkers, MC_BLOCK)) ||
       (keep && (dist_share(s->dist, keep, (size_t)s->max_steps * nv * sizeof *keep, s->walkers, MC_BLOCK) ||
                 dist_share(s->dist, nkeep, sizeof *nkeep, s->walkers, MC_BLOCK))))) {
    mbd_free(blk);
    mbd_free(keep);
    mbd_free(nkeep);
    return mbd_err_set(err, MBD_EIO, "mfpt: the exchange between the processes failed");
  }
  /* the first block that failed, in walker order (whatever the threads) */
  for (long k = 0; k < nb; k++)
    if (blk[k].rc) {
      rc = blk[k].rc;
      if (err) *err = blk[k].err;
      mbd_free(blk);
      mbd_free(keep);
      mbd_free(nkeep);
      return rc;
    }
  r->complete = 1;
  for (long k = 0; k < nb; k++)
    if (!blk[k].done) r->complete = 0;
  if (!r->complete) {
    mbd_free(blk);
    mbd_free(keep);
    mbd_free(nkeep);
    return MBD_OK;
  }
  if (keep) {   /* the kept states, packed walker by walker */
    size_t at = 0;
    for (long w = 0; w < s->walkers; w++) {
      memmove(keep + at * nv, keep + (size_t)w * s->max_steps * nv, (size_t)nkeep[w] * nv * sizeof(double));
      at += (size_t)nkeep[w];
    }
    r->states = keep;
    mbd_free(nkeep);
  }
  double sum_t = 0.0, sum_t2 = 0.0, s1[MBD_GAIT_MAX_NV] = {0}, s2[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV] = {0};
  r->t_min = s->max_steps;
  for (int i = 0; i < nv; i++) {
    r->vmin[i] = INFINITY;
    r->vmax[i] = -INFINITY;
  }
  for (long k = 0; k < nb; k++) {
    const mc_block *b = &blk[k];
    r->fallen += b->fallen;
    r->censored += b->censored;
    r->maps += b->maps;
    r->n_states += b->n_states;
    sum_t += b->sum_t;
    sum_t2 += b->sum_t2;
    if (b->t_min < r->t_min) r->t_min = b->t_min;
    if (b->t_max > r->t_max) r->t_max = b->t_max;
    for (int i = 0; i < nv; i++) {
      s1[i] += b->s1[i];
      r->vmin[i] = fmin(r->vmin[i], b->vmin[i]);
      r->vmax[i] = fmax(r->vmax[i], b->vmax[i]);
    }
    for (int i = 0; i < nv * nv; i++) s2[i] += b->s2[i];
  }
  mbd_free(blk);
  long n = s->walkers;
  r->walkers = n;
  r->lower = sum_t / (double)n;
  r->sd = n > 1 ? sqrt(fmax(0.0, (sum_t2 - sum_t * sum_t / (double)n) / (double)(n - 1))) : 0.0;
  if (r->censored == 0) {
    r->mean = r->lower;
    r->stderr_ = r->sd / sqrt((double)n);
  } else if (r->fallen > 0) {
    r->mean = sum_t / (double)r->fallen;
    r->stderr_ = r->mean / sqrt((double)r->fallen);
  } else {
    r->mean = INFINITY;   /* no walker fell: only the lower bound is known */
    r->stderr_ = INFINITY;
  }
  if (r->n_states > 0) {
    double ns = (double)r->n_states, d[MBD_GAIT_MAX_NV];
    for (int i = 0; i < nv; i++) {
      d[i] = s1[i] / ns;
      r->vmean[i] = vstar[i] + d[i];
    }
    for (int i = 0; i < nv; i++)
      for (int j = 0; j < nv; j++) r->vcov[i + j * nv] = s2[i + j * nv] / ns - d[i] * d[j];
  } else {
    memcpy(r->vmean, vstar, (size_t)nv * sizeof(double));
    for (int i = 0; i < nv; i++) r->vmin[i] = r->vmax[i] = vstar[i];
  }
  return MBD_OK;
}

void mbd_mfpt_mc_result_free(mbd_mfpt_mc_result *r)
{
  if (!r) return;
  mbd_free(r->states);
  r->states = NULL;
}

/* ---- heights ---- */

static double phi(double z) { return exp(-0.5 * z * z) / 2.5066282746310002; }

/* Φ⁻¹(q): Acklam's rational approximation, polished by two Newton steps on
 * erfc (relative error near machine precision) */
static double norm_quantile(double q)
{
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01,  -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  double x;
  if (q <= 0.0) return -INFINITY;
  if (q >= 1.0) return INFINITY;
  if (q < 0.02425) {
    double t = sqrt(-2.0 * log(q));
    x = (((((c[0] * t + c[1]) * t + c[2]) * t + c[3]) * t + c[4]) * t + c[5]) /
        ((((d[0] * t + d[1]) * t + d[2]) * t + d[3]) * t + 1.0);
  } else if (q > 1.0 - 0.02425) {
    double t = sqrt(-2.0 * log(1.0 - q));
    x = -(((((c[0] * t + c[1]) * t + c[2]) * t + c[3]) * t + c[4]) * t + c[5]) /
        ((((d[0] * t + d[1]) * t + d[2]) * t + d[3]) * t + 1.0);
  } else {
    double t = q - 0.5, u = t * t;
    x = (((((a[0] * u + a[1]) * u + a[2]) * u + a[3]) * u + a[4]) * u + a[5]) * t /
        (((((b[0] * u + b[1]) * u + b[2]) * u + b[3]) * u + b[4]) * u + 1.0);
  }
  for (int k = 0; k < 2; k++) {
    double e = 0.5 * erfc(-x / 1.4142135623730951) - q;
    x -= e / phi(x);
  }
  return x;
}

void mbd_mfpt_heights(double sigma, int K, double *h)
{
  /* slice j is [Φ⁻¹(j/K), Φ⁻¹((j+1)/K)]; its mean K (φ(z_j) − φ(z_{j+1})) */
  double z0 = -INFINITY;
  for (int j = 0; j < K; j++) {
    double z1 = j + 1 < K ? norm_quantile((double)(j + 1) / K) : INFINITY;
    double p0 = isfinite(z0) ? phi(z0) : 0.0, p1 = isfinite(z1) ? phi(z1) : 0.0;
    h[j] = sigma * K * (p0 - p1);
    z0 = z1;
  }
  if (K % 2 == 1) h[K / 2] = 0.0;   /* the middle slice is symmetric */
  for (int j = 0; j < K / 2; j++) h[K - 1 - j] = -h[j];   /* exactly symmetric */
}

/* ---- the mesh ---- */

/* eigenvalues (descending, into w) and eigenvectors (columns of V) of the
 * symmetric n × n A (column-major) by cyclic Jacobi rotations; each vector's
 * largest component made positive, so the basis is a function of A alone */
static void sym_eig(int n, const double *A0, double *w, double *V)
{
  double A[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV];
  memcpy(A, A0, (size_t)n * n * sizeof(double));
  for (int i = 0; i < n * n; i++) V[i] = 0.0;
  for (int i = 0; i < n; i++) V[i + i * n] = 1.0;
  for (int sweep = 0; sweep < 100; sweep++) {
    double off = 0.0, tot = 0.0;
    for (int i = 0; i < n; i++)
      for (int j = 0; j < n; j++) {
        tot += A[i + j * n] * A[i + j * n];
        if (i != j) off += A[i + j * n] * A[i + j * n];
      }
    if (off <= 1e-30 * tot) break;
    for (int p = 0; p < n; p++)
      for (int q = p + 1; q < n; q++) {
        double apq = A[p + q * n];
        if (apq == 0.0) continue;
        double th = (A[q + q * n] - A[p + p * n]) / (2.0 * apq);
        double t = (th >= 0 ? 1.0 : -1.0) / (fabs(th) + sqrt(th * th + 1.0));
        double c = 1.0 / sqrt(t * t + 1.0), s = t * c;
        for (int k = 0; k < n; k++) {   /* A = Jᵀ A J */
          double akp = A[k + p * n], akq = A[k + q * n];
          A[k + p * n] = c * akp - s * akq;
          A[k + q * n] = s * akp + c * akq;
        }
        for (int k = 0; k < n; k++) {
          double apk = A[p + k * n], aqk = A[q + k * n];
          A[p + k * n] = c * apk - s * aqk;
          A[q + k * n] = s * apk + c * aqk;
        }
        for (int k = 0; k < n; k++) {
          double vkp = V[k + p * n], vkq = V[k + q * n];
          V[k + p * n] = c * vkp - s * vkq;
          V[k + q * n] = s * vkp + c * vkq;
        }
      }
  }
  for (int i = 0; i < n; i++) w[i] = A[i + i * n];
  for (int i = 0; i < n; i++) {   /* selection sort, descending */
    int b = i;
    for (int j = i + 1; j < n; j++)
      if (w[j] > w[b]) b = j;
    if (b != i) {
      double t = w[i];
      w[i] = w[b];
      w[b] = t;
      for (int k = 0; k < n; k++) {
        t = V[k + i * n];
        V[k + i * n] = V[k + b * n];
        V[k + b * n] = t;
      }
    }
    int big = 0;
    for (int k = 1; k < n; k++)
      if (fabs(V[k + i * n]) > fabs(V[big + i * n])) big = k;
    if (V[big + i * n] < 0)
      for (int k = 0; k < n; k++) V[k + i * n] = -V[k + i * n];
  }
}

#define MESH_TRIM 0.01   /* the share of the visited states a mesh box leaves out at each end */

static int cmp_double(const void *x, const void *y)
{
  double a = *(const double *)x, b = *(const double *)y;
  return a < b ? -1 : a > b;
}

int mbd_mfpt_mesh_from_mc(const mbd_mfpt_mc_result *r, int nv, int pca, double span, int n,
                          mbd_mfpt_mesh *mesh, mbd_err *err)
{
  memset(mesh, 0, sizeof *mesh);
  if (nv < 1 || nv > MBD_MFPT_MAX_NV)
    return mbd_err_set(err, MBD_EINVAL, "mfpt: a chain's mesh has 1 to %d dimensions, the section %d",
                       MBD_MFPT_MAX_NV, nv);
  if (n < 2 || n > MBD_MFPT_MAX_N || !(span >= 0.0) || !isfinite(span))
    return mbd_err_set(err, MBD_EINVAL, "mfpt: a mesh needs 2 to %d vertices an axis and a span >= 0 (got %d, %g)",
                       MBD_MFPT_MAX_N, n, span);
  if (span == 0.0 && !r->states && r->n_states > 0)
    return mbd_err_set(err, MBD_EINVAL, "mfpt: a mesh over the visited states needs them kept");
  if (span == 0.0 && r->n_states < 2) span = 1.0;   /* nearly every walk fell at once: a tiny box at v* */
  double w[MBD_GAIT_MAX_NV], V[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV];
  mesh->nv = nv;
  if (pca) sym_eig(nv, r->vcov, w, V);
  double scale = 0.0;
  for (int i = 0; i < nv; i++) {
    mesh->c[i] = r->vmean[i];
    mesh->n[i] = n;
    if (!pca) w[i] = r->vcov[i + i * nv];
    scale = fmax(scale, fabs(mesh->c[i]));
  }
  double *zs = NULL;
  if (span == 0.0 && !(zs = mbd_malloc((size_t)r->n_states * sizeof *zs)))
    return mbd_err_set(err, MBD_ENOMEM, "out of memory");
  for (int i = 0; i < nv; i++) {
    double *U = mesh->U + i * nv, *z = mesh->z[i], lo, hi, wmin = 1e-6 * (1.0 + scale);
    for (int k = 0; k < nv; k++) U[k] = pca ? V[k + i * nv] : (k == i ? 1.0 : 0.0);
    if (span > 0.0) {
      double a = fmax(span * sqrt(fmax(w[i], 0.0)), 0.5 * wmin);
      for (int j = 0; j < n; j++) z[j] = -a + 2.0 * a * j / (n - 1);
      continue;
    }
    long ns = r->n_states;
    for (long q = 0; q < ns; q++) {
      double s = 0.0;
      for (int k = 0; k < nv; k++) s += U[k] * (r->states[q * nv + k] - mesh->c[k]);
      zs[q] = s;
    }
    qsort(zs, (size_t)ns, sizeof *zs, cmp_double);
    /* the box spans the states' MESH_TRIM … 1 − MESH_TRIM quantiles, not
     * their range: one outlier (at 3 mm a state with φ1 = 5.96 rad among 601
     * near 0.2) would set the box and with it the spacing of every cell;
     * the few states beyond are clamped onto the box (mesh->clamp) */
    long ilo = (long)floor(MESH_TRIM * (double)(ns - 1)), ihi = (long)ceil((1.0 - MESH_TRIM) * (double)(ns - 1));
    lo = zs[ilo];
    hi = zs[ihi];
    if (hi - lo < wmin) {
      double mid = 0.5 * (lo + hi);
      lo = mid - 0.5 * wmin;
      hi = mid + 0.5 * wmin;
    }
    double pad = 0.05 * (hi - lo);
    lo -= pad;
    hi += pad;
    for (int j = 0; j < n; j++) {   /* the quantiles of the states in the box */
      double f = (double)j / (n - 1), even = lo + (hi - lo) * f, pos = (double)ilo + f * (double)(ihi - ilo);
      long q0 = (long)floor(pos);
      if (q0 > ns - 2) q0 = ns - 2;
      double quant = zs[q0] + (pos - q0) * (zs[q0 + 1] - zs[q0]);
      z[j] = j == 0 ? lo : j == n - 1 ? hi : 0.1 * even + 0.9 * quant;
    }
    for (int j = 1; j < n; j++)   /* strictly increasing */
      if (!(z[j] > z[j - 1])) z[j] = z[j - 1] + 1e-9 * (hi - lo);
  }
  mbd_free(zs);
  return MBD_OK;
}

/* ---- the chain ---- */

/* a map's result from a state, at one height slice: the cell's first vertex
 * (base) and the fractions along each axis, or FELL / LEFT */
#define CH_FELL (-1)
#define CH_LEFT (-2)
typedef struct ch_entry {
  int base;
  float f[MBD_MFPT_MAX_NV];
} ch_entry;

static long mesh_vertices(const mbd_mfpt_mesh *mh)
{
  long nvert = 1;
  for (int i = 0; i < mh->nv; i++) nvert *= mh->n[i];
  return nvert;
}

static void mesh_point(const mbd_mfpt_mesh *mh, long vert, double *v)
{
  int nv = mh->nv;
  double z[MBD_MFPT_MAX_NV];
  for (int i = 0; i < nv; i++) {
    int ii = (int)(vert % mh->n[i]);
    vert /= mh->n[i];
    z[i] = mh->z[i][ii];
  }
  for (int k = 0; k < nv; k++) {
    double s = mh->c[k];
    for (int i = 0; i < nv; i++) s += mh->U[k + i * nv] * z[i];
    v[k] = s;
  }
}

static void mesh_locate(const mbd_mfpt_mesh *mh, const double *v, ch_entry *e)
{
  int nv = mh->nv;
  long base = 0, stride = 1;
  for (int i = 0; i < nv; i++) {
    double z = 0.0;
    for (int k = 0; k < nv; k++) z += mh->U[k + i * nv] * (v[k] - mh->c[k]);
    const double *zz = mh->z[i];
    int nn = mh->n[i];
    if (mh->clamp && isfinite(z)) z = fmin(fmax(z, zz[0]), zz[nn - 1]);
    if (!(z >= zz[0] && z <= zz[nn - 1])) {
      e->base = CH_LEFT;
      return;
    }
    int ii = 0, hi = nn - 1;   /* zz[ii] <= z <= zz[hi], bisected to one cell */
    while (hi - ii > 1) {
      int mid = (ii + hi) / 2;
      if (zz[mid] <= z) ii = mid;
      else hi = mid;
    }
    e->f[i] = (float)((z - zz[ii]) / (zz[ii + 1] - zz[ii]));
    base += ii * stride;
    stride *= mh->n[i];
  }
  e->base = (int)base;
}

/* the corners of e's cell of non-zero weight: their vertices and weights;
 * how many.  Multilinear: all 2^nv corners, in corner order.  Simplex (the
 * Kuhn/Freudenthal triangulation of the cell, Byl & Tedrake's choice): the
 * nv + 1 corners of the simplex holding the point, from the first vertex
 * along the axes by falling fraction (ties by axis), barycentric weights. */
static int corners(const mbd_mfpt_mesh *mh, const ch_entry *e, long *vert, double *w)
{
  int nv = mh->nv, n = 0;
  long stride[MBD_MFPT_MAX_NV];
  for (int i = 0, st = 1; i < nv; i++) {
    stride[i] = st;
    st *= mh->n[i];
  }
  if (mh->simplex) {
    int ord[MBD_MFPT_MAX_NV];
    for (int i = 0; i < nv; i++) {   /* insertion sort by falling fraction, stable */
      int j = i;
      for (; j > 0 && e->f[ord[j - 1]] < e->f[i]; j--) ord[j] = ord[j - 1];
      ord[j] = i;
    }
    long at = e->base;
    double prev = 1.0;
    for (int j = 0; j <= nv; j++) {
      double fj = j < nv ? (double)e->f[ord[j]] : 0.0, wj = prev - fj;
      if (wj != 0.0) {
        vert[n] = at;
        w[n++] = wj;
      }
      if (j < nv) at += stride[ord[j]];
      prev = fj;
    }
    return n;
  }
  for (int c = 0; c < (1 << nv); c++) {
    double wc = 1.0;
    long off = 0;
    for (int i = 0; i < nv; i++) {
      if (c >> i & 1) {
        wc *= e->f[i];
        off += stride[i];
      } else wc *= 1.0 - e->f[i];
    }
    if (wc != 0.0) {
      vert[n] = e->base + off;
      w[n++] = wc;
    }
  }
  return n;
}

#define CH_CORNERS (1 << MBD_MFPT_MAX_NV)

/* the point e stands for (its fractions are floats: within 1e-7 of a cell) */
static void entry_point(const mbd_mfpt_mesh *mh, const ch_entry *e, double *v)
{
  int nv = mh->nv;
  long base = e->base;
  double z[MBD_MFPT_MAX_NV];
  for (int i = 0; i < nv; i++) {
    int ii = (int)(base % mh->n[i]);
    base /= mh->n[i];
    z[i] = mh->z[i][ii] + (double)e->f[i] * (mh->z[i][ii + 1] - mh->z[i][ii]);
  }
  for (int k = 0; k < nv; k++) {
    double s = mh->c[k];
    for (int i = 0; i < nv; i++) s += mh->U[k + i * nv] * z[i];
    v[k] = s;
  }
}

/* landing flags for the next slice (MBD_MFPT_BOUNDARY_MAP) */
#define FL_AGREE 0   /* the corners agree on falling at that slice */
#define FL_LIVES 1   /* they do not; the point itself does not fall */
#define FL_FALLS 2   /* they do not; the point falls */

/* do the n corners (state vertex·K + b) disagree on falling at slice c? */
static int corners_disagree(const ch_entry *E, const long *vert, int n, int K, int b, int c)
{
  int fell = 0;
  for (int i = 0; i < n; i++) fell += E[(vert[i] * K + b) * K + c].base == CH_FELL;
  return fell > 0 && fell < n;
}

/* φ_c of a landing with flag fl (doc in mfpt.h): 1, 1/W_c or 0 */
static double landing_phi(const ch_entry *E, const long *vert, const double *w, int n, int K, int b, int c, int fl)
{
  if (fl == FL_AGREE) return 1.0;
  if (fl == FL_FALLS) return 0.0;
  double W = 0.0;
  for (int i = 0; i < n; i++)
    if (E[(vert[i] * K + b) * K + c].base != CH_FELL) W += w[i];
  return 1.0 / W;   /* > 0: the corners disagree */
}

/* The expected steps from the landing e at slice b: Σ_x w_x t(x, b), and
 * with the landing's flags fl (K of them, NULL: none) the boundary's
 * correction 1/K Σ_c (φ_c − 1) Σ_x w_x U(x ⊕ c); U is 0 where a step fell
 * or left the mesh. */
static double landing_value(const mbd_mfpt_mesh *mh, const ch_entry *E, const ch_entry *e, int b, const double *t,
                            const double *U, int K, const unsigned char *fl)
{
  long vert[CH_CORNERS];
  double w[CH_CORNERS], s = 0.0;
  int n = corners(mh, e, vert, w);
  for (int i = 0; i < n; i++) s += w[i] * t[vert[i] * K + b];
  if (!fl) return s;
  for (int c = 0; c < K; c++) {
    if (fl[c] == FL_AGREE) continue;
    double u = 0.0, phi = landing_phi(E, vert, w, n, K, b, c, fl[c]);
    for (int i = 0; i < n; i++) u += w[i] * U[(vert[i] * K + b) * K + c];
    s += (phi - 1.0) * u / K;
  }
  return s;
}

/* The flags of the point v (the landing e at slice b) for every next slice:
 * one map where the corners disagree. */
static int landing_flags(mbd_gait *g, ch_work *wk, const mbd_mfpt_mesh *mh, const ch_entry *E, const ch_entry *e,
                         const double *v, const double *h, int K, int b, unsigned char *fl, long *maps, mbd_err *err)
{
  long vert[CH_CORNERS];
  double w[CH_CORNERS];
  int n = corners(mh, e, vert, w), nc = 0;
  for (int c = 0; c < K; c++) {
    fl[c] = FL_AGREE;
    if (!corners_disagree(E, vert, n, K, b, c)) continue;
    wk->cs[nc] = c;
    wk->hs[nc++] = h[c];
  }
  if (nc == 0) return MBD_OK;
  /* the slices the corners disagree on, from one multi-floor map */
  int rc = steps_at(wk, g, v, h[b], nc, wk->hs, wk->r, wk->sv, err);
  for (int i = 0; i < nc; i++) {
    (*maps)++;
    if (wk->r[i] < 0) return wk->r[i];
    fl[wk->cs[i]] = wk->r[i] ? FL_LIVES : FL_FALLS;
  }
  return rc;
}

/* The expected T from (v, hp) with the next `depth` steps exact at the K
 * slices and the chain's t (interpolated; with fl, a scratch of K flags,
 * the boundary's maps made at the exact points) after them. */
static int exact_from(mbd_gait *g, ch_work *wk, const mbd_mfpt_mesh *mh, const ch_entry *E, const double *t,
                      const double *U, const double *h, int K, const double *v, double hp, int depth, unsigned char *fl,
                      double *out, long *maps, mbd_err *err)
{
  int nv = mbd_gait_nv(g), rc = MBD_OK;
  double tv = 1.0, wK = 1.0 / K;
  /* the K maps of this level at once (a level's own buffers: the deeper
   * levels and the boundary's maps use the thread's) */
  double *sv = mbd_calloc((size_t)K * (size_t)nv, sizeof(double));
  int *r = mbd_calloc((size_t)K, sizeof(int));
  if (!sv || !r) {
    rc = mbd_err_set(err, MBD_ENOMEM, "out of memory");
    goto out;
  }
  mbd_err e1;
  memset(&e1, 0, sizeof e1);
  (void)steps_at(wk, g, v, hp, K, h, r, sv, &e1);   /* its error: r[b] < 0 below */
  for (int b = 0; b < K; b++) {
    const double *svb = sv + (size_t)b * nv;
    (*maps)++;
    if (r[b] < 0) {
      if (err) *err = e1;
      rc = r[b];
      goto out;
    }
    if (r[b] == 0) continue;
    if (depth > 1) {
      double sub;
      if ((rc = exact_from(g, wk, mh, E, t, U, h, K, svb, h[b], depth - 1, fl, &sub, maps, err)) != MBD_OK) goto out;
      tv += wK * sub;
    } else {
      ch_entry e;
      mesh_locate(mh, svb, &e);
      if (e.base < 0) continue;
      if (fl && (rc = landing_flags(g, wk, mh, E, &e, svb, h, K, b, fl, maps, err)) != MBD_OK) goto out;
      tv += wK * landing_value(mh, E, &e, b, t, U, K, fl);
    }
  }
  *out = tv;
out:
  mbd_free(sv);
  mbd_free(r);
  return rc;
}

/* this part's first failed state (srow[k] < 0): the message of the thread
 * that met one into perr[part] */
static void first_error(const int *srow, long ns, int part, int parts, const mbd_err *serr, int nt, mbd_err *perr)
{
  for (long k = part; k < ns; k += parts)
    if (srow[k] < 0) {
      for (int th = 0; th < nt; th++)
        if (serr[th].code == srow[k]) {
          perr[part] = serr[th];
          break;
        }
      break;
    }
}

/* after the exchange: the first failed state's error (in state order), or
 * MBD_OK; *complete 0 when a state was not done */
static int states_check(const int *srow, long ns, int parts, const mbd_err *perr, int *complete, mbd_err *err)
{
  for (long k = 0; k < ns; k++)
    if (srow[k] < 0) {
      if (err && perr[k % parts].code == srow[k]) *err = perr[k % parts];
      else mbd_err_set(err, srow[k], "mfpt: chain state %ld: the step map failed", k);
      return srow[k];
    }
  *complete = 1;
  for (long k = 0; k < ns; k++)
    if (srow[k] != 1) *complete = 0;
  return MBD_OK;
}

int mbd_mfpt_chain(const mbd_model *m, const mbd_gait_opts *o, const double *p, const double *vstar,
                   const mbd_mfpt_mesh *mh, const mbd_mfpt_chain_spec *s, mbd_mfpt_chain_result *r,
                   mbd_mfpt_progress progress, void *ctx, volatile sig_atomic_t *cancel, mbd_err *err)
{
  int rc;
  memset(r, 0, sizeof *r);
  if (!m || !s || !r || !vstar || !mh) return mbd_err_set(err, MBD_EINVAL, "mfpt: missing argument");
  if (!isfinite(s->sigma) || !(s->sigma > 0.0))
    return mbd_err_set(err, MBD_EINVAL, "mfpt: sigma %g: the chain needs a standard deviation > 0", s->sigma);
  if (s->heights < 1 || s->heights > 10000)
    return mbd_err_set(err, MBD_EINVAL, "mfpt: %d height slices (1 to 10000)", s->heights);
  if (s->exact_steps < 0 || s->exact_steps > 8 || pow((double)s->heights, s->exact_steps) > 1e7)
    return mbd_err_set(err, MBD_EINVAL, "mfpt: %d exact steps of %d heights (0 to 8, at most 1e7 maps)",
                       s->exact_steps, s->heights);
  if (s->boundary != MBD_MFPT_BOUNDARY_SPREAD && s->boundary != MBD_MFPT_BOUNDARY_MAP)
    return mbd_err_set(err, MBD_EINVAL, "mfpt: boundary %d (0 spread, 1 map)", s->boundary);
  if ((rc = section_check(m, vstar, err)) != MBD_OK || (rc = dist_check(s->dist, err)) != MBD_OK) return rc;
  int nv = m->section.n_indep, K = s->heights, bmap = s->boundary == MBD_MFPT_BOUNDARY_MAP;
  if (mh->nv != nv)
    return mbd_err_set(err, MBD_EINVAL, "mfpt: the mesh has %d dimensions, the section %d", mh->nv, nv);
  if (mh->simplex != 0 && mh->simplex != 1)
    return mbd_err_set(err, MBD_EINVAL, "mfpt: the mesh's weights %d (0 multilinear, 1 simplex)", mh->simplex);
  for (int i = 0; i < nv; i++) {
    if (mh->n[i] < 2 || mh->n[i] > MBD_MFPT_MAX_N)
      return mbd_err_set(err, MBD_EINVAL, "mfpt: axis %d of the mesh: 2 to %d vertices", i, MBD_MFPT_MAX_N);
    for (int j = 1; j < mh->n[i]; j++)
      if (!(mh->z[i][j] > mh->z[i][j - 1]))
        return mbd_err_set(err, MBD_EINVAL, "mfpt: axis %d of the mesh: the vertices must increase", i);
  }
  long nvert = mesh_vertices(mh);
  double nstates_d = (double)nvert * K;
  if (nstates_d * K > 2e9)
    return mbd_err_set(err, MBD_EINVAL, "mfpt: %ld vertices x %d heights is too large a chain", nvert, K);
  if (bmap && nstates_d * K * K > 4e9)
    return mbd_err_set(err, MBD_EINVAL,
                       "mfpt: %ld vertices x %d heights is too large a chain for the boundary's flags (%.3g bytes)",
                       nvert, K, nstates_d * K * K);
  long ns = nvert * K, nl = ns * K;   /* states, landings */
  int max_iter = s->max_iter > 0 ? s->max_iter : 200000;
  double tol = s->tol > 0 ? s->tol : 1e-12;
  double *h = mbd_calloc((size_t)K, sizeof *h);
  ch_entry *E = mbd_calloc((size_t)nl, sizeof *E);
  double *x = mbd_calloc((size_t)nl, sizeof *x), *y = mbd_calloc((size_t)nl, sizeof *y);
  double *t = mbd_calloc((size_t)ns, sizeof *t);
  int *srow = mbd_calloc((size_t)ns, sizeof *srow);
  unsigned char *F = bmap ? mbd_calloc((size_t)nl, (size_t)K) : NULL, *fl = bmap ? mbd_calloc((size_t)K, 1) : NULL;
  mbd_err *serr = NULL, *perr = NULL;
  mbd_gait **g = NULL;
  ch_work *wk = NULL;
  int part, parts = dist_parts(s->dist, &part), pending = parts > 1;   /* pending: an exchange not yet made */
  long nown = ns / parts + (part < ns % parts ? 1 : 0);   /* states part, part + parts, ... */
  int nt = threads_for(s->threads, nown);
  if (!h || !E || !x || !y || !t || !srow || (bmap && (!F || !fl)) ||
      !(perr = mbd_calloc((size_t)parts, sizeof *perr))) {
    rc = mbd_err_set(err, MBD_ENOMEM, "out of memory (a chain of %ld states)", ns);
    goto done;
  }
  mbd_mfpt_heights(s->sigma, K, h);
  if (!(g = gaits_alloc(m, o, p, nt, err))) {
    rc = err ? err->code : MBD_ENOMEM;
    goto done;
  }
  if (!(serr = mbd_calloc((size_t)nt, sizeof *serr))) {
    rc = mbd_err_set(err, MBD_ENOMEM, "out of memory");
    goto done;
  }
  if (!(wk = works_alloc(g, nt, K, err))) {
    rc = err ? err->code : MBD_ENOMEM;
    goto done;
  }
  /* the maps: state (vertex, a) at every slice b; srow[k] = 1 done, < 0 error */
  long done_n = 0;
  volatile int stop = 0;
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 4) num_threads(nt)
#endif
  for (long j = 0; j < nown; j++) {
    int th = 0;
    long k = part + j * parts;
#ifdef _OPENMP
    th = omp_get_thread_num();
#endif
    if (stop || (cancel && *cancel)) continue;
    double v[MBD_GAIT_MAX_NV];
    long vert = k / K;
    int a = (int)(k % K);
    mesh_point(mh, vert, v);
    int st = 1;
    mbd_err e2;
    /* the K slices from one multi-floor map: step() at each, in order */
    memset(&e2, 0, sizeof e2);
    int rk = steps_at(&wk[th], g[th], v, h[a], K, h, wk[th].r, wk[th].sv, &e2);
    for (int b = 0; b < K && st == 1; b++) {
      ch_entry *e = &E[k * K + b];
      int r2 = wk[th].r[b];
      if (r2 < 0) {
        st = r2;
        mbd_err_prefix(&e2, "mfpt: chain state %ld (vertex %ld, slice %d), slice %d: ", k, vert, a, b);
        serr[th] = e2;
      } else if (r2 == 0) e->base = CH_FELL;
      else mesh_locate(mh, wk[th].sv + (size_t)b * nv, e);
    }
    if (st == 1 && rk != MBD_OK) {   /* the call itself failed (out of memory) */
      st = rk;
      serr[th] = e2;
    }
    srow[k] = st;
    if (st < 0) stop = 1;
#ifdef _OPENMP
#pragma omp critical(mbd_mfpt_progress)
#endif
    {
      done_n++;
      if (progress && progress(ctx, done_n, ns)) stop = 1;
    }
  }
  first_error(srow, ns, part, parts, serr, nt, perr);
  /* every part's states (and first error) on every part */
  pending = bmap && parts > 1;   /* the boundary's exchange is still to come */
  if (parts > 1 && (dist_share(s->dist, E, (size_t)K * sizeof *E, ns, 1) ||
                    dist_share(s->dist, srow, sizeof *srow, ns, 1) ||
                    dist_share(s->dist, perr, sizeof *perr, parts, 1))) {
    pending = 0;
    rc = mbd_err_set(err, MBD_EIO, "mfpt: the exchange between the processes failed");
    goto done;
  }
  if ((rc = states_check(srow, ns, parts, perr, &r->complete, err)) != MBD_OK) {
    pending = 0;   /* every part fails here */
    goto done;
  }
  r->states = ns;
  r->maps = ns * K;
  if (!r->complete) {
    pending = 0;
    rc = MBD_OK;
    goto done;
  }
  if (bmap) {
    /* the boundary: a landing's own map at every next slice its corners
     * disagree on (states as above; F[landing · K + c]) */
    memset(serr, 0, (size_t)nt * sizeof *serr);
    for (long j = 0; j < nown; j++) srow[part + j * parts] = 0;
#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic, 4) num_threads(nt)
#endif
    for (long j = 0; j < nown; j++) {
      int th = 0;
      long k = part + j * parts, nm = 0;
#ifdef _OPENMP
      th = omp_get_thread_num();
#endif
      if (stop || (cancel && *cancel)) continue;
      int st = 1;
      for (int b = 0; b < K && st == 1; b++) {
        const ch_entry *e = &E[k * K + b];
        double v[MBD_GAIT_MAX_NV];
        mbd_err e2;
        if (e->base < 0) continue;
        entry_point(mh, e, v);
        int r2 = landing_flags(g[th], &wk[th], mh, E, e, v, h, K, b, F + (size_t)(k * K + b) * K, &nm, &e2);
        if (r2 < 0) {
          st = r2;
          mbd_err_prefix(&e2, "mfpt: chain state %ld, slice %d, the boundary's step: ", k, b);
          serr[th] = e2;
        }
      }
      srow[k] = st;
      if (st < 0) stop = 1;
    }
    memset(perr, 0, (size_t)parts * sizeof *perr);
    first_error(srow, ns, part, parts, serr, nt, perr);
    pending = 0;
    if (parts > 1 && (dist_share(s->dist, F, (size_t)K * K, ns, 1) || dist_share(s->dist, srow, sizeof *srow, ns, 1) ||
                      dist_share(s->dist, perr, sizeof *perr, parts, 1))) {
      rc = mbd_err_set(err, MBD_EIO, "mfpt: the exchange between the processes failed");
      goto done;
    }
    if ((rc = states_check(srow, ns, parts, perr, &r->complete, err)) != MBD_OK) goto done;
    if (!r->complete) {
      rc = MBD_OK;
      goto done;
    }
    for (long q = 0; q < nl * K; q++) r->boundary_maps += F[q] != FL_AGREE;
    r->maps += r->boundary_maps;
  }
  long fell = 0, left = 0, nnz = 0, inside = 0;
  for (long k = 0; k < nl; k++) {
    if (E[k].base == CH_FELL) fell++;
    else if (E[k].base == CH_LEFT) left++;
    else {
      long vert[CH_CORNERS];
      double w[CH_CORNERS];
      nnz += corners(mh, &E[k], vert, w);
      inside++;
    }
  }
  r->nnz = nnz;
  r->fell_frac = (double)fell / (double)nl;
  r->left_frac = (double)left / (double)nl;

  /* λ₁ and the quasi-stationary π over the landings: π ← πQ / |πQ|₁ from
   * the uniform π; the landing's mass goes to the corners' states (y's
   * first nl entries, t as scratch), then to their landings, φ_c − 1 of it
   * to the boundary's corrections */
  double lam = 0.0, wK = 1.0 / K;
  int conv_p = 0, it;
  for (long k = 0; k < nl; k++) x[k] = E[k].base >= 0 ? 1.0 / (double)inside : 0.0;
  for (it = 1; it <= max_iter; it++) {
    if (cancel && *cancel) break;
    memset(y, 0, (size_t)nl * sizeof *y);
    memset(t, 0, (size_t)ns * sizeof *t);
    for (long q = 0; q < nl; q++) {
      if (x[q] == 0.0) continue;
      long vert[CH_CORNERS];
      double w[CH_CORNERS];
      int b = (int)(q % K), n = corners(mh, &E[q], vert, w);
      for (int i = 0; i < n; i++) t[vert[i] * K + b] += w[i] * x[q];
      if (!bmap) continue;
      for (int c = 0; c < K; c++) {
        int f = F[(size_t)q * K + c];
        if (f == FL_AGREE) continue;
        double d = (landing_phi(E, vert, w, n, K, b, c, f) - 1.0) * x[q] * wK;
        for (int i = 0; i < n; i++) {
          long l = (vert[i] * K + b) * K + c;
          if (E[l].base >= 0) y[l] += d * w[i];
        }
      }
    }
    for (long k = 0; k < ns; k++)
      if (t[k] != 0.0)
        for (int c = 0; c < K; c++)
          if (E[k * K + c].base >= 0) y[k * K + c] += t[k] * wK;
    double sum = 0.0, diff = 0.0;
    for (long q = 0; q < nl; q++) sum += y[q];
    if (!(sum > 0.0)) {   /* everything falls in one step */
      lam = 0.0;
      conv_p = 1;
      break;
    }
    for (long q = 0; q < nl; q++) {
      y[q] /= sum;
      diff += fabs(y[q] - x[q]);
    }
    double dl = fabs(sum - lam);
    lam = sum;
    memcpy(x, y, (size_t)nl * sizeof *x);
    if (it > 2 && dl <= tol * lam && diff <= 1e3 * tol) {
      conv_p = 1;
      break;
    }
  }
  r->iter_power = it > max_iter ? max_iter : it;
  r->lambda1 = lam;
  r->mfpt_inf = 1.0 / (1.0 - lam);
  /* the falls and exits of the quasi-stationary distribution x */
  for (long q = 0; q < nl; q++) {
    if (x[q] == 0.0) continue;
    long vert[CH_CORNERS];
    double w[CH_CORNERS];
    int b = (int)(q % K), n = corners(mh, &E[q], vert, w);
    for (int c = 0; c < K; c++) {
      int f = bmap ? F[(size_t)q * K + c] : FL_AGREE;
      if (f == FL_FALLS) {
        r->fall_rate += x[q] * wK;
        continue;
      }
      double phi = landing_phi(E, vert, w, n, K, b, c, f), fr = 0.0, lr = 0.0;
      for (int i = 0; i < n; i++) {
        int cb = E[(vert[i] * K + b) * K + c].base;
        if (cb == CH_FELL && f == FL_AGREE) fr += w[i];
        else if (cb == CH_LEFT) lr += w[i];
      }
      r->fall_rate += x[q] * wK * fr;
      r->leave_rate += x[q] * wK * phi * lr;
    }
  }

  /* U = 1 + Q U over the landings (t = 1 + 1/K Σ_b U at the states); once
   * the differences shrink by λ₁ a step the rest of the geometric series is
   * added at once.  x holds U, y the next U. */
  int conv_t = 0;
  double dprev = 0.0;
  memset(x, 0, (size_t)nl * sizeof *x);
  for (it = 1; it <= max_iter; it++) {
    if (cancel && *cancel) break;
    double dmax = 0.0, tmax = 0.0;
    for (long k = 0; k < ns; k++) {
      double sum = 1.0;
      for (int b = 0; b < K; b++)
        if (E[k * K + b].base >= 0) sum += wK * x[k * K + b];
      t[k] = sum;
    }
    for (long q = 0; q < nl; q++)
      y[q] = E[q].base >= 0 ? landing_value(mh, E, &E[q], (int)(q % K), t, x, K, bmap ? F + (size_t)q * K : NULL)
                            : 0.0;
    for (long q = 0; q < nl; q++) {
      dmax = fmax(dmax, fabs(y[q] - x[q]));
      tmax = fmax(tmax, y[q]);
    }
    double ratio = dprev > 0 ? dmax / dprev : 0.0;
    dprev = dmax;
    if (lam < 1.0 && dmax * lam / (1.0 - lam) <= tol * tmax) {
      memcpy(x, y, (size_t)nl * sizeof *x);
      conv_t = 1;
      break;
    }
    if (lam < 1.0 && it > 10 && fabs(ratio - lam) <= 1e-9) {
      for (long q = 0; q < nl; q++) x[q] = y[q] + (y[q] - x[q]) * lam / (1.0 - lam);
      conv_t = 1;
      break;
    }
    memcpy(x, y, (size_t)nl * sizeof *x);
  }
  for (long k = 0; k < ns; k++) {   /* t of the final U */
    double sum = 1.0;
    for (int b = 0; b < K; b++)
      if (E[k * K + b].base >= 0) sum += wK * x[k * K + b];
    t[k] = sum;
  }
  r->iter_t = it > max_iter ? max_iter : it;
  r->converged = conv_p && conv_t;
  /* from v*: the first exact_steps steps exact (K^E maps), then the chain */
  {
    int depth = s->exact_steps > 0 ? s->exact_steps : 1;
    double tv;
    rc = exact_from(g[0], &wk[0], mh, E, t, x, h, K, vstar, 0.0, depth, fl, &tv, &r->maps, err);
    if (rc != MBD_OK) {
      mbd_err_prefix(err, "mfpt: the steps from v*: ");
      goto done;
    }
    r->mfpt_vstar = tv;
  }
  if (cancel && *cancel) r->complete = 0;
  rc = MBD_OK;
done:
  if (pending) (void)dist_share(s->dist, NULL, 0, 0, 0);   /* failed before an exchange: the others fail too */
  works_free(wk, nt);
  gaits_free(g, nt);
  mbd_free(serr);
  mbd_free(perr);
  mbd_free(h);
  mbd_free(E);
  mbd_free(x);
  mbd_free(y);
  mbd_free(t);
  mbd_free(srow);
  mbd_free(F);
  mbd_free(fl);
  return rc;
}
