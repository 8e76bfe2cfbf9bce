/* libmbd/api/state.c — the public simulation state (libmbd/mbd.h): an
 * mbd_data with its mbd_sim; simulation through mbd_sim_run with an
 * observer, and the linearisation through libmbd/gait/linear.c. */
#include "libmbd/api/api.h"

#include <math.h>
#include <string.h>

#include "libmbd/util/alloc.h"

#define NULL_STATE(fn) mbd_err_set(err, MBD_EINVAL, "%s: the state is NULL", fn)

/* Public values are the internal ones (no translation table to keep). */
_Static_assert((int)MBD_RUN_COMPLETED == (int)MBD_OUT_COMPLETED &&
               (int)MBD_RUN_FAIL == (int)MBD_OUT_FAIL &&
               (int)MBD_RUN_LOST_CONTACT == (int)MBD_OUT_LOST_CONTACT &&
               (int)MBD_RUN_STOPPED == (int)MBD_OUT_STOPPED &&
               (int)MBD_RUN_TIMEOUT == (int)MBD_OUT_TIMEOUT &&
               (int)MBD_RUN_ERROR == (int)MBD_OUT_ERROR &&
               (int)MBD_RUN_TIME_LIMIT == (int)MBD_OUT_TIME_LIMIT &&
               (int)MBD_RUN_SLIP == (int)MBD_OUT_SLIP,
               "mbd_run_outcome = mbd_outcome");

const char *mbd_run_outcome_name(int outcome)
{
  if (outcome < MBD_RUN_COMPLETED || outcome > MBD_RUN_SLIP) return "unknown";
  return mbd_outcome_name((mbd_outcome)outcome);
}

mbd_state *mbd_state_new(const mbd_model *m, mbd_err *err)
{
  mbd_state *s;
  if (!m) {
    mbd_err_set(err, MBD_EINVAL, "mbd_state_new: the model is NULL");
    return NULL;
  }
  if (!(s = mbd_calloc(1, sizeof *s))) {
    mbd_err_set(err, MBD_ENOMEM, "out of memory allocating a state");
    return NULL;
  }
  s->m = m;
  mbd_sim_opts_default(&s->o);
  if (!(s->d = mbd_data_alloc(m, err)) || mbd_initial_state(m, s->d, err) != MBD_OK) {
    mbd_state_free(s);
    return NULL;
  }
  return s;
}

void mbd_state_free(mbd_state *s)
{
  if (!s) return;
  mbd_sim_free(s->sim);
  mbd_data_free(s->d);
  mbd_free(s);
}

const mbd_model *mbd_state_model(const mbd_state *s) { return s ? s->m : NULL; }

int mbd_state_set_option(mbd_state *s, const char *name, const char *value, mbd_err *err)
{
  int rc;
  if (!s) return NULL_STATE("mbd_state_set_option");
  rc = mbd_api_sim_option("mbd_state_set_option", &s->o, name, value, err);
  if (rc == 1)
    return mbd_err_set(err, MBD_ENAME, "mbd_state_set_option: no option '%s' (method, dt, rtol, "
                       "atol, step_time_max)", name);
  if (rc == MBD_OK) {
    mbd_sim_free(s->sim);
    s->sim = NULL;
  }
  return rc;
}

int mbd_state_set_param(mbd_state *s, const char *name, double value, mbd_err *err)
{
  int rc;
  if (!s) return NULL_STATE("mbd_state_set_param");
  rc = mbd_api_param("mbd_state_set_param", s->m, s->d->p, name, &value, 1, err);
  if (rc == MBD_OK) s->d->dyn_valid = 0;
  return rc;
}

int mbd_state_get_param(const mbd_state *s, const char *name, double *value, mbd_err *err)
{
  if (!s) return NULL_STATE("mbd_state_get_param");
  return mbd_api_param("mbd_state_get_param", s->m, s->d->p, name, value, 0, err);
}

int mbd_state_size(const mbd_state *s, mbd_vec which)
{
  if (!s) return -1;
  switch (which) {
  case MBD_VEC_Q:
  case MBD_VEC_QD: return s->m->nq;
  case MBD_VEC_PARAMS: return s->m->np;
  case MBD_VEC_LAMBDA: return s->m->ncomp;
  case MBD_VEC_ACTIVE: return s->m->nc;
  }
  return -1;
}

static const char *vec_name(mbd_vec which)
{
  static const char *names[] = {"q", "qd", "params", "lambda", "active"};
  return (unsigned)which < 5 ? names[which] : "?";
}

/* The array of a vector (NULL for active: bytes) and its size, checked. */
static int vec_check(const char *fn, const mbd_state *s, mbd_vec which, const void *x, size_t n,
                     mbd_err *err)
{
  int want;
  if (!s) return mbd_err_set(err, MBD_EINVAL, "%s: the state is NULL", fn);
  if ((want = mbd_state_size(s, which)) < 0)
    return mbd_err_set(err, MBD_EINVAL, "%s: no vector %d", fn, (int)which);
  if (!x && n > 0) return mbd_err_set(err, MBD_EINVAL, "%s: the array is NULL", fn);
  return mbd_api_check_size(fn, vec_name(which), n, (size_t)want, err);
}

int mbd_state_get(const mbd_state *s, mbd_vec which, double *x, size_t n, mbd_err *err)
{
  int rc = vec_check("mbd_state_get", s, which, x, n, err);
  const mbd_data *d;
  if (rc != MBD_OK) return rc;
  d = s->d;
  switch (which) {
  case MBD_VEC_Q: memcpy(x, d->q, n * sizeof *x); break;
  case MBD_VEC_QD: memcpy(x, d->qd, n * sizeof *x); break;
  case MBD_VEC_PARAMS: memcpy(x, d->p, n * sizeof *x); break;
  case MBD_VEC_LAMBDA: memcpy(x, d->lambda, n * sizeof *x); break;
  case MBD_VEC_ACTIVE:
    for (size_t i = 0; i < n; i++) x[i] = d->active[i] ? 1.0 : 0.0;
    break;
  }
  return MBD_OK;
}

int mbd_state_set(mbd_state *s, mbd_vec which, const double *x, size_t n, mbd_err *err)
{
  int rc = vec_check("mbd_state_set", s, which, x, n, err);
  mbd_data *d;
  if (rc != MBD_OK) return rc;
  if (which == MBD_VEC_LAMBDA)
    return mbd_err_set(err, MBD_EINVAL, "mbd_state_set: lambda is computed, it cannot be set");
  for (size_t i = 0; i < n; i++)
    if (!isfinite(x[i]))
      return mbd_err_set(err, MBD_ENONFINITE, "mbd_state_set: %s[%zu] is not finite",
                         vec_name(which), i);
  d = s->d;
  switch (which) {
  case MBD_VEC_Q: memcpy(d->q, x, n * sizeof *x); break;
  case MBD_VEC_QD: memcpy(d->qd, x, n * sizeof *x); break;
  case MBD_VEC_PARAMS: memcpy(d->p, x, n * sizeof *x); break;
  case MBD_VEC_ACTIVE:
    for (size_t i = 0; i < n; i++) d->active[i] = x[i] != 0.0;
    break;
  case MBD_VEC_LAMBDA: break;
  }
  d->dyn_valid = 0;
  return MBD_OK;
}

double mbd_state_time(const mbd_state *s) { return s ? s->d->t : NAN; }

int mbd_state_set_time(mbd_state *s, double t, mbd_err *err)
{
  if (!s) return NULL_STATE("mbd_state_set_time");
  if (!isfinite(t)) return mbd_err_set(err, MBD_ENONFINITE, "mbd_state_set_time: t is not finite");
  s->d->t = t;
  return MBD_OK;
}

int mbd_state_reset(mbd_state *s, mbd_err *err)
{
  if (!s) return NULL_STATE("mbd_state_reset");
  return mbd_initial_state(s->m, s->d, err);
}

int mbd_state_set_section(mbd_state *s, const double *v, size_t n, mbd_err *err)
{
  const mbd_model *m;
  int rc;
  if (!s) return NULL_STATE("mbd_state_set_section");
  m = s->m;
  if (!m->section.present || m->section.n_indep <= 0)
    return mbd_err_set(err, MBD_EMODEL, "mbd_state_set_section: model %s has no <section>",
                       m->name);
  if (!v) return mbd_err_set(err, MBD_EINVAL, "mbd_state_set_section: v is NULL");
  if ((rc = mbd_api_check_size("mbd_state_set_section", "v", n, (size_t)m->section.n_indep, err)))
    return rc;
  return mbd_section_state(m, s->d, m->section.n_indep, m->section.indep, v, err);
}

/* ---- simulation ---- */

typedef struct run_ctx {
  mbd_state *s;
  mbd_sample_fn f;
  void *ctx;
  /* into arrays */
  size_t cap, n;
  double *t, *q, *qd, *lambda;
  int full;
} run_ctx;

static int observe(void *vctx, const mbd_model *m, const mbd_data *d, const mbd_event *ev)
{
  run_ctx *r = vctx;
  int kind = MBD_SAMPLE_STEP, contact = -1;
  (void)m;
  (void)d;   /* d is r->s->d: the callback reads it through the state */
  if (ev) {
    contact = ev->contact;
    switch (ev->kind) {
    case MBD_EV_IMPACT: kind = ev->phase ? MBD_SAMPLE_IMPACT_AFTER : MBD_SAMPLE_IMPACT_BEFORE; break;
    case MBD_EV_LIFTOFF:
      if (ev->phase == 0) return 0;
      kind = MBD_SAMPLE_LIFTOFF;
      break;
    case MBD_EV_FAIL:
      if (ev->phase == 0) return 0;
      kind = MBD_SAMPLE_FAIL;
      break;
    case MBD_EV_SLIP:
      if (ev->phase == 0) return 0;
      kind = MBD_SAMPLE_SLIP;
      break;
    case MBD_EV_SLIDE:
    case MBD_EV_STICK:
      return 0;   /* no sample kind of their own: the samples go on */
    }
  }
  return r->f(r->ctx, r->s, kind, contact);
}

static int run(mbd_state *s, int steps, double t_end, run_ctx *r, int *outcome, int *steps_done,
               mbd_err *err)
{
  mbd_sim_result res;
  int rc;
  if (outcome) *outcome = MBD_RUN_ERROR;
  if (steps_done) *steps_done = 0;
  if (isnan(t_end)) return mbd_err_set(err, MBD_EINVAL, "mbd_state_simulate: t_end is NaN");
  if (!s->sim && !(s->sim = mbd_sim_alloc(s->m, &s->o, err))) return err ? err->code : MBD_ENOMEM;
  mbd_sim_set_observer(s->sim, r ? observe : NULL, r);
  memset(&res, 0, sizeof res);
  rc = mbd_sim_run(s->sim, s->d, steps, t_end, &res, err);
  mbd_sim_set_observer(s->sim, NULL, NULL);
  if (outcome) *outcome = (int)res.outcome;
  if (steps_done) *steps_done = res.steps;
  return rc;
}

int mbd_state_simulate(mbd_state *s, int steps, double t_end, mbd_sample_fn f, void *ctx,
                       int *outcome, int *steps_done, mbd_err *err)
{
  run_ctx r = {0};
  if (!s) {
    if (outcome) *outcome = MBD_RUN_ERROR;
    return NULL_STATE("mbd_state_simulate");
  }
  r.s = s;
  r.f = f;
  r.ctx = ctx;
  return run(s, steps, t_end, f ? &r : NULL, outcome, steps_done, err);
}

static int record(void *vctx, const mbd_state *s, int kind, int contact)
{
  run_ctx *r = vctx;
  const mbd_data *d = s->d;
  size_t nq = (size_t)s->m->nq, nc = (size_t)s->m->ncomp;
  (void)kind;
  (void)contact;
  if (r->n == r->cap) {
    r->full = 1;
    return 1;
  }
  if (r->t) r->t[r->n] = d->t;
  if (r->q) memcpy(r->q + r->n * nq, d->q, nq * sizeof(double));
  if (r->qd) memcpy(r->qd + r->n * nq, d->qd, nq * sizeof(double));
  if (r->lambda) memcpy(r->lambda + r->n * nc, d->lambda, nc * sizeof(double));
  r->n++;
  return 0;
}

int mbd_state_simulate_into(mbd_state *s, int steps, double t_end, size_t cap, double *t,
                            double *q, double *qd, double *lambda, size_t *n, int *outcome,
                            mbd_err *err)
{
  run_ctx r = {0};
  int rc;
  if (n) *n = 0;
  if (!s) {
    if (outcome) *outcome = MBD_RUN_ERROR;
    return NULL_STATE("mbd_state_simulate_into");
  }
  r.s = s;
  r.f = record;
  r.ctx = &r;
  r.cap = cap;
  r.t = t;
  r.q = q;
  r.qd = qd;
  r.lambda = lambda;
  rc = run(s, steps, t_end, &r, outcome, NULL, err);
  if (n) *n = r.n;
  if (rc == MBD_OK && r.full)
    rc = mbd_err_set(err, MBD_ELIMIT, "mbd_state_simulate_into: the arrays hold %zu samples and "
                     "the run needs more (stopped at t = %.9g)", cap, s->d->t);
  return rc;
}

/* ---- linearisation ---- */

int mbd_state_linearize(const mbd_state *s, const char *at, size_t cap, int *n, double *J,
                        double *re, double *im, int *stability, mbd_err *err)
{
  mbd_lin_opts lo;
  mbd_lin *L;
  mbd_lin_result res;
  int rc;
  if (n) *n = 0;
  if (stability) *stability = -1;
  if (!s) return NULL_STATE("mbd_state_linearize");
  mbd_lin_opts_default(&lo);
  if (!(L = mbd_lin_alloc(s->m, &lo, err))) return err ? err->code : MBD_ENOMEM;
  memcpy(mbd_lin_data(L)->p, s->d->p, (size_t)s->m->np * sizeof(double));
  if ((rc = mbd_lin_set_assign(L, at, err)) == MBD_OK && (rc = mbd_lin_point(L, err)) == MBD_OK &&
      (rc = mbd_lin_choose(L, -1, NULL, -1, NULL, NULL, err)) == MBD_OK &&
      (rc = mbd_lin_eval(L, 0, &res, err)) == MBD_OK) {
    size_t dim = (size_t)res.n;
    if (n) *n = res.n;
    if (cap < dim) {
      rc = mbd_err_set(err, MBD_ELIMIT, "mbd_state_linearize: the state z has %zu components, "
                       "the arrays room for %zu", dim, cap);
    } else {
      if (J) memcpy(J, res.J, dim * dim * sizeof *J);
      if (re) memcpy(re, res.re, dim * sizeof *re);
      if (im) memcpy(im, res.im, dim * sizeof *im);
      if (stability) *stability = res.steady ? (int)res.stability : -1;
    }
  }
  mbd_lin_free(L);
  return rc;
}
