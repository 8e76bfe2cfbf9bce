/* libmbd/gait/basin.c — basins of attraction on a 2D slice of the section
 * (see basin.h), in parallel with OpenMP. */
#include "libmbd/gait/basin.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "libmbd/util/alloc.h"

#define MAX_PERIOD 16

static const char *const class_names[] = {"not-computed", "converged",  "fell",
                                          "other-cycle",  "undecided",  "error"};

const char *mbd_basin_class_name(mbd_basin_class c)
{
  if ((int)c < 0 || (size_t)c >= sizeof class_names / sizeof class_names[0]) return "?";
  return class_names[c];
}

int mbd_basin_class_parse(const char *name)
{
  for (size_t i = 0; i < sizeof class_names / sizeof class_names[0]; i++)
    if (strcmp(name, class_names[i]) == 0) return (int)i;
  return -1;
}

void mbd_basin_spec_default(mbd_basin_spec *s)
{
  memset(s, 0, sizeof *s);
  s->ix = 0;
  s->iy = 1;
  s->nx = s->ny = 1;
  s->steps = 30;
  s->tol = 1e-6;
  s->max_period = 4;
}

void mbd_basin_integrator_default(mbd_sim_opts *o, double tol)
{
  double r = 1e-2 * (tol > 0.0 && isfinite(tol) ? tol : 1e-6);
  o->method = MBD_INTEG_DOPRI5;
  o->rtol = o->atol = fmax(1e-12, fmin(1e-8, r));
}

double mbd_basin_x(const mbd_basin_spec *s, int i)
{
  return s->x0 + ((double)i + 0.5) * (s->x1 - s->x0) / (double)s->nx;
}

double mbd_basin_y(const mbd_basin_spec *s, int j)
{
  return s->y0 + ((double)j + 0.5) * (s->y1 - s->y0) / (double)s->ny;
}

static double dist(int n, const double *a, const double *b)
{
  double d = 0.0;
  for (int i = 0; i < n; i++) {
    double e = fabs(a[i] - b[i]);
    if (!(e <= d)) d = e;   /* NaN propagates */
  }
  return d;
}

static int terminal(int outcome)
{
  return outcome == MBD_OUT_FAIL || outcome == MBD_OUT_LOST_CONTACT || outcome == MBD_OUT_SLIP ||
         outcome == MBD_OUT_STOPPED || outcome == MBD_OUT_TIMEOUT;
}

int mbd_basin_cell_run(mbd_gait *g, const double *v0, const double *vstar,
                       const mbd_basin_spec *s, mbd_basin_cell *c)
{
  int n = mbd_gait_nv(g);
  int maxp = s->max_period < 0 ? 0 : s->max_period > MAX_PERIOD ? MAX_PERIOD : s->max_period;
  double tol = s->tol > 0.0 ? s->tol : 1e-6;
  double sep = s->cycle_sep > 0.0 ? s->cycle_sep : 1e3 * tol;
  /* ring of the last maxp + 1 iterates: hist[k % (maxp + 1)] = v_k */
  double hist[(MAX_PERIOD + 1) * MBD_GAIT_MAX_NV], v[MBD_GAIT_MAX_NV], sv[MBD_GAIT_MAX_NV];
  int ring = maxp + 1;
  mbd_step_info info;
  mbd_err e;

  memset(c, 0, sizeof *c);
  c->fail = -1;
  c->outcome = MBD_OUT_COMPLETED;
  memcpy(v, v0, (size_t)n * sizeof(double));
  memcpy(hist, v, (size_t)n * sizeof(double));
  if (dist(n, v, vstar) < tol) {
    c->cls = MBD_BASIN_CONVERGED;
    return MBD_OK;
  }
  for (int k = 1; k <= s->steps; k++) {
    int rc = mbd_gait_map(g, v, sv, &info, &e);
    c->steps = k;
    if (terminal(info.outcome)) {
      /* a fall, or (rc = MBD_ENOCONV) a step ending in the wrong contact state */
      c->cls = MBD_BASIN_FELL;
      c->outcome = info.outcome;
      c->fail = info.fail;
      return MBD_OK;
    }
    if (rc != MBD_OK || info.outcome != MBD_OUT_COMPLETED) {
      c->cls = MBD_BASIN_ERROR;
      c->outcome = MBD_OUT_ERROR;
      c->fail = rc != MBD_OK ? rc : MBD_ENOCONV;
      return MBD_OK;
    }
    for (int i = 0; i < n; i++)
      if (!isfinite(sv[i])) {
        c->cls = MBD_BASIN_ERROR;
        c->outcome = MBD_OUT_ERROR;
        c->fail = MBD_ENONFINITE;
        return MBD_OK;
      }
    memcpy(v, sv, (size_t)n * sizeof(double));
    double dstar = dist(n, v, vstar);
    if (dstar < tol) {
      c->cls = MBD_BASIN_CONVERGED;
      return MBD_OK;
    }
    if (dstar >= sep)
      for (int p = 1; p <= maxp && p <= k; p++)
        if (dist(n, v, hist + (size_t)((k - p) % ring) * n) < tol) {
          c->cls = MBD_BASIN_OTHER_CYCLE;
          c->period = p;
          return MBD_OK;
        }
    memcpy(hist + (size_t)(k % ring) * n, v, (size_t)n * sizeof(double));
  }
  c->cls = MBD_BASIN_UNDECIDED;
  return MBD_OK;
}

int mbd_basin(const mbd_model *m, const mbd_gait_opts *o, const double *p, const double *vstar,
              const mbd_basin_spec *s, mbd_basin_cell *cells, mbd_basin_progress progress,
              void *ctx, volatile sig_atomic_t *cancel, long *n_done, mbd_err *err)
{
  int nv, nt = 1, rc = MBD_OK;
  long total, done = 0;
  mbd_gait **g;
  volatile int stop = 0;

  if (n_done) *n_done = 0;
  if (!m || !s || !cells || !vstar) return mbd_err_set(err, MBD_EINVAL, "basin: missing argument");
  if (!m->section.present || m->section.n_indep == 0)
    return mbd_err_set(err, MBD_EMODEL, "%s: the model has no <section>; a basin needs one",
                       m->file);
  nv = m->section.n_indep;
  if (s->ix < 0 || s->ix >= nv || s->iy < 0 || s->iy >= nv || s->ix == s->iy)
    return mbd_err_set(err, MBD_EINVAL,
                       "basin: the axes must be two different independent variables (0..%d), "
                       "not %d and %d", nv - 1, s->ix, s->iy);
  if (s->nx < 1 || s->ny < 1 || (double)s->nx * (double)s->ny > 1e9)
    return mbd_err_set(err, MBD_EINVAL, "basin: bad grid size %d x %d", s->nx, s->ny);
  if (!isfinite(s->x0) || !isfinite(s->x1) || !isfinite(s->y0) || !isfinite(s->y1) ||
      s->x0 == s->x1 || s->y0 == s->y1)
    return mbd_err_set(err, MBD_EINVAL, "basin: the ranges must be finite and not empty");
  if (s->steps < 0) return mbd_err_set(err, MBD_EINVAL, "basin: steps must be >= 0");
  if (!(s->tol > 0.0) || !isfinite(s->tol))
    return mbd_err_set(err, MBD_EINVAL, "basin: tol must be positive");
  for (int i = 0; i < nv; i++)
    if (!isfinite(vstar[i])) return mbd_err_set(err, MBD_ENONFINITE, "basin: v* is not finite");
  total = (long)s->nx * s->ny;

#ifdef _OPENMP
  nt = s->threads > 0 ? s->threads : omp_get_max_threads();
#endif
  if (nt < 1) nt = 1;
  if (nt > total) nt = (int)total;
  /* one gait per thread, allocated here (serially: the allocator's
   * failure-injection counter is not thread-safe) */
  g = mbd_calloc((size_t)nt, sizeof *g);
  if (!g) return mbd_err_set(err, MBD_ENOMEM, "out of memory");
  for (int t = 0; t < nt; t++) {
    if (!(g[t] = mbd_gait_alloc(m, o, err))) {
      rc = err ? err->code : MBD_ENOMEM;
      goto done;
    }
    if (p) memcpy(mbd_gait_data(g[t])->p, p, (size_t)m->np * sizeof(double));
  }
  for (long k = 0; k < total; k++)
    if (cells[k].cls != MBD_BASIN_NOT_COMPUTED) done++;

#ifdef _OPENMP
#pragma omp parallel for schedule(dynamic) num_threads(nt)
#endif
  for (long k = 0; k < total; k++) {
    int t = 0;
#ifdef _OPENMP
    t = omp_get_thread_num();
#endif
    if (stop || (cancel && *cancel)) continue;
    if (cells[k].cls != MBD_BASIN_NOT_COMPUTED) continue;
    double v[MBD_GAIT_MAX_NV];
    mbd_basin_cell c;
    memcpy(v, vstar, (size_t)nv * sizeof(double));
    v[s->ix] = mbd_basin_x(s, (int)(k % s->nx));
    v[s->iy] = mbd_basin_y(s, (int)(k / s->nx));
    mbd_basin_cell_run(g[t], v, vstar, s, &c);
    cells[k] = c;
#ifdef _OPENMP
#pragma omp critical(mbd_basin_progress)
#endif
    {
      done++;
      if (progress && progress(ctx, done, total)) stop = 1;
    }
  }
  if (n_done) *n_done = done;
done:
  for (int t = 0; t < nt; t++) mbd_gait_free(g[t]);
  mbd_free(g);
  return rc;
}

/* ---- labels ---- */

static const char *code_name(int code)
{
  switch (code) {
#define MBD_X_NAME(name, value, text) case value: return #name;
    MBD_CODES(MBD_X_NAME)
#undef MBD_X_NAME
  }
  return NULL;
}

static int code_parse(const char *s)
{
#define MBD_X_PARSE(name, value, text) if (strcmp(s, #name) == 0) return value;
  MBD_CODES(MBD_X_PARSE)
#undef MBD_X_PARSE
  return INT_MIN;   /* not found */
}

const char *mbd_basin_fail_label(const mbd_model *m, const mbd_basin_cell *c, char *buf,
                                 size_t size)
{
  if (size == 0) return buf;
  buf[0] = '\0';
  switch (c->cls) {
  case MBD_BASIN_FELL:
    if (c->outcome == MBD_OUT_FAIL && c->fail >= 0 && c->fail < m->n_fails)
      snprintf(buf, size, "%s", m->fail_names[c->fail]);
    else if ((c->outcome == MBD_OUT_LOST_CONTACT || c->outcome == MBD_OUT_STOPPED ||
              c->outcome == MBD_OUT_SLIP) && c->fail >= 0 && c->fail < m->nc)
      snprintf(buf, size, "%s:%s", mbd_outcome_name((mbd_outcome)c->outcome),
               m->contacts[c->fail].name);
    else
      snprintf(buf, size, "%s", mbd_outcome_name((mbd_outcome)c->outcome));
    break;
  case MBD_BASIN_OTHER_CYCLE:
    snprintf(buf, size, "period-%d", c->period);
    break;
  case MBD_BASIN_ERROR: {
    const char *n = code_name(c->fail);
    if (n) snprintf(buf, size, "%s", n);
    else snprintf(buf, size, "error%d", c->fail);
    break;
  }
  default:
    break;
  }
  return buf;
}

int mbd_basin_cell_parse(const mbd_model *m, const char *cls, const char *fail, int steps,
                         mbd_basin_cell *c, mbd_err *err)
{
  int k = mbd_basin_class_parse(cls);
  memset(c, 0, sizeof *c);
  c->fail = -1;
  c->outcome = MBD_OUT_COMPLETED;
  if (k < 0) return mbd_err_set(err, MBD_EINVAL, "unknown basin class '%s'", cls);
  if (steps < 0) return mbd_err_set(err, MBD_EINVAL, "negative step count %d", steps);
  c->cls = k;
  c->steps = steps;
  switch (k) {
  case MBD_BASIN_NOT_COMPUTED:
    memset(c, 0, sizeof *c);   /* as a zeroed cell */
    if (*fail || steps != 0) return mbd_err_set(err, MBD_EINVAL, "a not-computed cell with data");
    return MBD_OK;
  case MBD_BASIN_FELL: {
    for (int i = 0; i < m->n_fails; i++)
      if (strcmp(fail, m->fail_names[i]) == 0) {
        c->outcome = MBD_OUT_FAIL;
        c->fail = i;
        return MBD_OK;
      }
    static const mbd_outcome outs[] = {MBD_OUT_FAIL, MBD_OUT_LOST_CONTACT, MBD_OUT_STOPPED,
                                       MBD_OUT_TIMEOUT, MBD_OUT_SLIP};
    for (size_t j = 0; j < sizeof outs / sizeof outs[0]; j++) {
      const char *on = mbd_outcome_name(outs[j]);
      size_t ln = strlen(on);
      if (strncmp(fail, on, ln) != 0) continue;
      c->outcome = outs[j];
      if (fail[ln] == '\0') return MBD_OK;
      if (fail[ln] == ':' && (outs[j] == MBD_OUT_LOST_CONTACT || outs[j] == MBD_OUT_STOPPED ||
                              outs[j] == MBD_OUT_SLIP)) {
        c->fail = mbd_model_find_contact(m, fail + ln + 1);
        if (c->fail >= 0) return MBD_OK;
      }
    }
    return mbd_err_set(err, MBD_EINVAL, "'%s' is no fail condition or outcome of %s", fail,
                       m->name);
  }
  case MBD_BASIN_OTHER_CYCLE: {
    char *end;
    long pp;
    if (strncmp(fail, "period-", 7) != 0)
      return mbd_err_set(err, MBD_EINVAL, "other-cycle without 'period-P' ('%s')", fail);
    pp = strtol(fail + 7, &end, 10);
    if (*end || end == fail + 7 || pp < 1 || pp > MAX_PERIOD)
      return mbd_err_set(err, MBD_EINVAL, "bad period '%s'", fail);
    c->period = (int)pp;
    return MBD_OK;
  }
  case MBD_BASIN_ERROR: {
    int code = code_parse(fail);
    if (code == INT_MIN && strncmp(fail, "error", 5) == 0) {
      char *end;
      long x = strtol(fail + 5, &end, 10);
      if (!*end && end != fail + 5) code = (int)x;
    }
    if (code == INT_MIN) return mbd_err_set(err, MBD_EINVAL, "unknown error code '%s'", fail);
    c->outcome = MBD_OUT_ERROR;
    c->fail = code;
    return MBD_OK;
  }
  default:
    if (*fail) return mbd_err_set(err, MBD_EINVAL, "a %s cell with a fail label '%s'", cls, fail);
    return MBD_OK;
  }
}
