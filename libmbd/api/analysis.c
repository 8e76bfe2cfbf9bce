/* libmbd/api/analysis.c — the public gait analysis (libmbd/mbd.h): an
 * mbd_gait allocated for the options, the step map, Jacobian, fixed point
 * and stability of libmbd/gait/gait.c, the sweep of sweep.c and the basin of
 * basin.c. */
#include "libmbd/api/api.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/util/alloc.h"

#define NULL_ANALYSIS(fn) mbd_err_set(err, MBD_EINVAL, "%s: the analysis is NULL", fn)

_Static_assert((int)MBD_CELL_NOT_COMPUTED == (int)MBD_BASIN_NOT_COMPUTED &&
               (int)MBD_CELL_CONVERGED == (int)MBD_BASIN_CONVERGED &&
               (int)MBD_CELL_FELL == (int)MBD_BASIN_FELL &&
               (int)MBD_CELL_OTHER_CYCLE == (int)MBD_BASIN_OTHER_CYCLE &&
               (int)MBD_CELL_UNDECIDED == (int)MBD_BASIN_UNDECIDED &&
               (int)MBD_CELL_ERROR == (int)MBD_BASIN_ERROR,
               "mbd_cell_class = mbd_basin_class");

const char *mbd_cell_class_name(int cls)
{
  if (cls < MBD_CELL_NOT_COMPUTED || cls > MBD_CELL_ERROR) return "unknown";
  return mbd_basin_class_name((mbd_basin_class)cls);
}

mbd_analysis *mbd_analysis_new(const mbd_model *m, mbd_err *err)
{
  mbd_analysis *a;
  if (!m) {
    mbd_err_set(err, MBD_EINVAL, "mbd_analysis_new: the model is NULL");
    return NULL;
  }
  if (!m->section.present || m->section.n_indep <= 0) {
    mbd_err_set(err, MBD_EMODEL, "mbd_analysis_new: model %s has no <section>: no step map",
                m->name);
    return NULL;
  }
  if (!(a = mbd_calloc(1, sizeof *a)) || !(a->p = mbd_calloc((size_t)m->np + 1, sizeof *a->p))) {
    mbd_free(a);
    mbd_err_set(err, MBD_ENOMEM, "out of memory allocating an analysis");
    return NULL;
  }
  a->m = m;
  mbd_gait_opts_default(&a->o);
  memcpy(a->p, m->p_default, (size_t)m->np * sizeof *a->p);
  return a;
}

void mbd_analysis_free(mbd_analysis *a)
{
  if (!a) return;
  mbd_gait_free(a->g);
  mbd_free(a->p);
  mbd_free(a);
}

const mbd_model *mbd_analysis_model(const mbd_analysis *a) { return a ? a->m : NULL; }
int mbd_analysis_nv(const mbd_analysis *a) { return a ? a->m->section.n_indep : -1; }

/* o.sim.cancel: the user's hook, latched (later polls, the other threads of
 * a sweep or a basin, see it at once without calling the hook again). */
static int cancel_poll(void *ctx)
{
  mbd_analysis *a = ctx;
  if (a->cancelled) return 1;
  if (a->cancel_fn(a->cancel_ctx)) a->cancelled = 1;
  return a->cancelled != 0;
}

int mbd_analysis_set_cancel(mbd_analysis *a, mbd_cancel_fn fn, void *ctx, mbd_err *err)
{
  if (!a) return NULL_ANALYSIS("mbd_analysis_set_cancel");
  a->cancel_fn = fn;
  a->cancel_ctx = fn ? ctx : NULL;
  a->o.sim.cancel = fn ? cancel_poll : NULL;
  a->o.sim.cancel_ctx = fn ? a : NULL;
  mbd_gait_free(a->g);   /* its runs copied the options */
  a->g = NULL;
  return MBD_OK;
}

/* The end of a call that polled the hook: MBD_ECANCEL once it fired. */
static int finish(const char *fn, mbd_analysis *a, int rc, mbd_err *err)
{
  if (a->cancelled) return mbd_err_set(err, MBD_ECANCEL, "%s: cancelled", fn);
  return rc;
}

/* The gait for the current options and parameters (a call starts here: the
 * cancel latch is cleared). */
static mbd_gait *gait(mbd_analysis *a, mbd_err *err)
{
  a->cancelled = 0;
  if (!a->g && !(a->g = mbd_gait_alloc(a->m, &a->o, err))) return NULL;
  memcpy(mbd_gait_data(a->g)->p, a->p, (size_t)a->m->np * sizeof *a->p);
  mbd_gait_data(a->g)->dyn_valid = 0;
  return a->g;
}

static int option_int(const char *name, const char *value, int lo, int *x, mbd_err *err)
{
  double v;
  int rc = mbd_api_option_double("mbd_analysis_set_option", name, value, &v, err);
  if (rc != MBD_OK) return rc;
  if (v != floor(v) || v < lo || v > 1e6)
    return mbd_err_set(err, MBD_EINVAL, "mbd_analysis_set_option: option %s: %s is not an integer "
                       "from %d to 1000000", name, value, lo);
  *x = (int)v;
  return MBD_OK;
}

int mbd_analysis_set_option(mbd_analysis *a, const char *name, const char *value, mbd_err *err)
{
  const char *fn = "mbd_analysis_set_option";
  mbd_gait_opts o;
  int rc, threads;
  double x;
  if (!a) return NULL_ANALYSIS(fn);
  o = a->o;
  threads = a->threads;
  rc = mbd_api_sim_option(fn, &o.sim, name, value, err);
  if (rc < 0) return rc;
  /* the integrator of the basin cells: the user's once method or dt is set
   * (as mbd-run basin) */
  if (rc == MBD_OK && (strcmp(name, "method") == 0 || strcmp(name, "dt") == 0)) a->method_set = 1;
  if (rc == 1) {
    rc = MBD_OK;
    if (strcmp(name, "map_steps") == 0) {
      rc = option_int(name, value, 1, &o.map_steps, err);
    } else if (strcmp(name, "max_iter") == 0) {
      rc = option_int(name, value, 1, &o.max_iter, err);
    } else if (strcmp(name, "threads") == 0) {
      rc = option_int(name, value, 0, &threads, err);
    } else if (strcmp(name, "jacobian") == 0) {
      if (value && strcmp(value, "exact") == 0) o.jac = MBD_JAC_EXACT;
      else if (value && strcmp(value, "forward") == 0) o.jac = MBD_JAC_FORWARD;
      else if (value && strcmp(value, "central") == 0) o.jac = MBD_JAC_CENTRAL;
      else
        return mbd_err_set(err, MBD_EINVAL, "%s: option jacobian: '%s' is not exact, forward or "
                           "central", fn, value ? value : "(null)");
    } else if (strcmp(name, "fd_step") == 0 || strcmp(name, "tol") == 0 ||
               strcmp(name, "fp_tol") == 0) {
      if ((rc = mbd_api_option_double(fn, name, value, &x, err)) != MBD_OK) return rc;
      if (x < 0.0 || (x == 0.0 && strcmp(name, "fd_step") != 0))
        return mbd_err_set(err, MBD_EINVAL, "%s: option %s: %s is out of range", fn, name, value);
      if (strcmp(name, "fd_step") == 0) o.fd_step = x;
      else if (strcmp(name, "tol") == 0) o.tol = x;
      else o.fp_tol = x;
    } else {
      return mbd_err_set(err, MBD_ENAME, "%s: no option '%s' (method, dt, rtol, atol, "
                         "step_time_max, map_steps, jacobian, fd_step, max_iter, tol, fp_tol, "
                         "threads)", fn, name);
    }
    if (rc != MBD_OK) return rc;
  }
  a->o = o;
  a->threads = threads;
  mbd_gait_free(a->g);
  a->g = NULL;
  return MBD_OK;
}

int mbd_analysis_set_param(mbd_analysis *a, const char *name, double value, mbd_err *err)
{
  if (!a) return NULL_ANALYSIS("mbd_analysis_set_param");
  return mbd_api_param("mbd_analysis_set_param", a->m, a->p, name, &value, 1, err);
}

int mbd_analysis_get_param(const mbd_analysis *a, const char *name, double *value, mbd_err *err)
{
  if (!a) return NULL_ANALYSIS("mbd_analysis_get_param");
  return mbd_api_param("mbd_analysis_get_param", a->m, a->p, name, value, 0, err);
}

/* The common checks: a, the arrays, n = nv. */
static int check(const char *fn, mbd_analysis *a, const void *x, const void *y, size_t n,
                 mbd_err *err)
{
  if (!a) return NULL_ANALYSIS(fn);
  if (!x || !y) return mbd_err_set(err, MBD_EINVAL, "%s: an array is NULL", fn);
  return mbd_api_check_size(fn, "v", n, (size_t)a->m->section.n_indep, err);
}

int mbd_analysis_initial(mbd_analysis *a, double *v, size_t n, mbd_err *err)
{
  mbd_gait *g;
  int rc = check("mbd_analysis_initial", a, v, v, n, err);
  if (rc != MBD_OK) return rc;
  if (!(g = gait(a, err))) return err ? err->code : MBD_ENOMEM;
  return mbd_gait_initial_v(g, v, err);
}

int mbd_analysis_step_map(mbd_analysis *a, const double *v, double *sv, size_t n,
                          mbd_step_result *r, mbd_err *err)
{
  mbd_step_info info;
  mbd_gait *g;
  int rc = check("mbd_analysis_step_map", a, v, sv, n, err);
  if (r) memset(r, 0, sizeof *r);
  if (rc != MBD_OK) return rc;
  if (!(g = gait(a, err))) return err ? err->code : MBD_ENOMEM;
  memset(&info, 0, sizeof info);
  rc = finish("mbd_analysis_step_map", a, mbd_gait_map(g, v, sv, &info, err), err);
  if (r) {
    r->outcome = rc < 0 ? MBD_RUN_ERROR : (int)info.outcome;
    r->period = info.period;
    r->length = info.length;
  }
  return rc;
}

int mbd_analysis_jacobian(mbd_analysis *a, const double *v, double *J, size_t n, mbd_err *err)
{
  mbd_gait *g;
  double Jw[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV];   /* J only when complete */
  int rc = check("mbd_analysis_jacobian", a, v, J, n, err);
  if (rc != MBD_OK) return rc;
  if (!(g = gait(a, err))) return err ? err->code : MBD_ENOMEM;
  rc = finish("mbd_analysis_jacobian", a, mbd_gait_jacobian(g, v, NULL, Jw, err), err);
  if (rc == MBD_OK) memcpy(J, Jw, n * n * sizeof *J);
  return rc;
}

static void fp_out(const mbd_fp_result *res, size_t n, double *J, double *re, double *im,
                   mbd_fixedpoint_info *info)
{
  if (J) memcpy(J, res->J, n * n * sizeof *J);
  if (re) memcpy(re, res->re, n * sizeof *re);
  if (im) memcpy(im, res->im, n * sizeof *im);
  if (info) {
    info->converged = res->converged;
    info->fixed = res->fixed;
    info->stable = res->stable;
    info->iterations = res->iterations;
    info->residual = res->residual;
    info->max_abs = res->max_abs;
    info->period = res->info.period;
    info->length = res->info.length;
  }
}

int mbd_analysis_fixedpoint(mbd_analysis *a, double *v, size_t n, double *J, double *re,
                            double *im, mbd_fixedpoint_info *info, mbd_err *err)
{
  mbd_fp_result *res;
  mbd_gait *g;
  double guess[MBD_GAIT_MAX_NV];
  int rc = check("mbd_analysis_fixedpoint", a, v, v, n, err);
  if (info) memset(info, 0, sizeof *info);
  if (rc != MBD_OK) return rc;
  if (!(g = gait(a, err))) return err ? err->code : MBD_ENOMEM;
  if (!(res = mbd_calloc(1, sizeof *res))) return mbd_err_set(err, MBD_ENOMEM, "out of memory");
  memcpy(guess, v, n * sizeof *v);
  rc = finish("mbd_analysis_fixedpoint", a, mbd_gait_fixedpoint(g, v, res, NULL, NULL, err), err);
  if (rc == MBD_ECANCEL) memcpy(v, guess, n * sizeof *v);   /* as it was */
  if (rc == MBD_OK || rc == MBD_EMODEL) fp_out(res, n, J, re, im, info);
  mbd_free(res);
  return rc;
}

int mbd_analysis_stability(mbd_analysis *a, const double *v, size_t n, double *J, double *re,
                           double *im, mbd_fixedpoint_info *info, mbd_err *err)
{
  mbd_fp_result *res;
  mbd_gait *g;
  int rc = check("mbd_analysis_stability", a, v, v, n, err);
  if (info) memset(info, 0, sizeof *info);
  if (rc != MBD_OK) return rc;
  if (!(g = gait(a, err))) return err ? err->code : MBD_ENOMEM;
  if (!(res = mbd_calloc(1, sizeof *res))) return mbd_err_set(err, MBD_ENOMEM, "out of memory");
  rc = finish("mbd_analysis_stability", a, mbd_gait_stability(g, v, res, err), err);
  if (rc == MBD_OK) fp_out(res, n, J, re, im, info);
  mbd_free(res);
  return rc;
}

int mbd_eigenvalues(size_t n, const double *A, double *re, double *im, mbd_err *err)
{
  if (n == 0 || n > 100000) return mbd_err_set(err, MBD_EINVAL, "mbd_eigenvalues: n = %zu", n);
  if (!A || !re || !im) return mbd_err_set(err, MBD_EINVAL, "mbd_eigenvalues: an array is NULL");
  return mbd_eig((int)n, A, re, im, NULL, err);
}

/* ---- sweep ---- */

typedef struct sweep_ctx {
  mbd_sweep_fn f;
  void *ctx;
  int nv;
  const mbd_analysis *a;
} sweep_ctx;

static int sweep_obs(void *vctx, int i, int n, const mbd_sweep_point *pt)
{
  sweep_ctx *c = vctx;
  if (c->a->cancelled) return 1;   /* a point the cancel cut short is no result */
  return c->f(c->ctx, i, n, pt->param, pt->ok, pt->v, pt->re, pt->im, c->nv, pt->stable);
}

int mbd_analysis_sweep(mbd_analysis *a, const char *param, double from, double to, int npts,
                       const double *v, size_t nv, mbd_sweep_fn f, void *ctx, int *n_done,
                       mbd_err *err)
{
  const char *fn = "mbd_analysis_sweep";
  mbd_sweep_opts so;
  mbd_sweep_point *pts;
  sweep_ctx c;
  mbd_gait *g;
  int ip, nb = 0, rc = check(fn, a, v, v, nv, err);
  if (n_done) *n_done = 0;
  if (rc != MBD_OK) return rc;
  if (!param) return mbd_err_set(err, MBD_EINVAL, "%s: the parameter name is NULL", fn);
  if ((ip = mbd_model_find_p(a->m, param)) < 0)
    return mbd_err_set(err, MBD_ENAME, "%s: model %s has no parameter '%s'", fn, a->m->name, param);
  if (npts < 1 || npts > 10000000)
    return mbd_err_set(err, MBD_EINVAL, "%s: %d points (1 to 10000000)", fn, npts);
  if (!isfinite(from) || !isfinite(to))
    return mbd_err_set(err, MBD_ENONFINITE, "%s: the range is not finite", fn);
  if (!(g = gait(a, err))) return err ? err->code : MBD_ENOMEM;
  if (!(pts = mbd_calloc((size_t)npts, sizeof *pts)))
    return mbd_err_set(err, MBD_ENOMEM, "%s: out of memory for %d points", fn, npts);
  memset(&so, 0, sizeof so);
  so.threads = a->threads;
  so.cancel = &a->cancelled;
  c.f = f;
  c.ctx = ctx;
  c.nv = (int)nv;
  c.a = a;
  rc = mbd_gait_sweep_run(g, &so, ip, from, to, npts, v, pts, NULL, 0, &nb, f ? sweep_obs : NULL,
                          &c, n_done, err);
  rc = finish(fn, a, rc, err);
  mbd_free(pts);
  return rc;
}

/* ---- basin ---- */

typedef struct basin_ctx {
  mbd_progress_fn f;
  void *ctx;
  const mbd_analysis *a;
} basin_ctx;

static int basin_progress(void *vctx, long done, long total)
{
  basin_ctx *c = vctx;
  if (c->a->cancelled) return 1;
  return c->f(c->ctx, done, total);
}

int mbd_analysis_basin(mbd_analysis *a, const double *vstar, size_t nv, int ix, double x0,
                       double x1, int nx, int iy, double y0, double y1, int ny, int steps,
                       double tol, int *cls, int *maps, mbd_progress_fn progress, void *ctx,
                       mbd_err *err)
{
  const char *fn = "mbd_analysis_basin";
  mbd_basin_spec s;
  mbd_basin_cell *cells;
  mbd_gait_opts o;
  basin_ctx c;
  size_t ncell;
  int rc = check(fn, a, vstar, cls, nv, err);
  if (rc != MBD_OK) return rc;
  if (ix < 0 || iy < 0 || (size_t)ix >= nv || (size_t)iy >= nv || ix == iy)
    return mbd_err_set(err, MBD_EINVAL, "%s: the axes %d and %d are not two different section "
                       "variables (0 to %zu)", fn, ix, iy, nv - 1);
  if (nx < 1 || ny < 1 || (double)nx * ny > 1e8)
    return mbd_err_set(err, MBD_EINVAL, "%s: %d x %d cells", fn, nx, ny);
  if (!isfinite(x0) || !isfinite(x1) || !isfinite(y0) || !isfinite(y1) || isnan(tol))
    return mbd_err_set(err, MBD_ENONFINITE, "%s: a range is not finite", fn);
  mbd_basin_spec_default(&s);
  s.ix = ix;
  s.iy = iy;
  s.x0 = x0;
  s.x1 = x1;
  s.y0 = y0;
  s.y1 = y1;
  s.nx = nx;
  s.ny = ny;
  if (steps > 0) s.steps = steps;
  if (tol > 0) s.tol = tol;
  s.threads = a->threads;
  a->cancelled = 0;   /* (no gait(): the basin allocates its own) */
  o = a->o;
  if (!a->method_set) mbd_basin_integrator_default(&o.sim, s.tol);
  ncell = (size_t)nx * (size_t)ny;
  if (!(cells = mbd_calloc(ncell, sizeof *cells)))
    return mbd_err_set(err, MBD_ENOMEM, "%s: out of memory for %zu cells", fn, ncell);
  c.f = progress;
  c.ctx = ctx;
  c.a = a;
  rc = mbd_basin(a->m, &o, a->p, vstar, &s, cells, progress ? basin_progress : NULL, &c,
                 &a->cancelled, NULL, err);
  if ((rc = finish(fn, a, rc, err)) == MBD_ECANCEL) {   /* cells cut short: no classes */
    mbd_free(cells);
    return rc;
  }
  for (size_t k = 0; k < ncell; k++) {
    cls[k] = cells[k].cls;
    if (maps) maps[k] = cells[k].steps;
  }
  mbd_free(cells);
  return rc;
}
