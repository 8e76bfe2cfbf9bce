/* tests/test_exact.c — the exact step-to-step Jacobian (issue 10):
 * tangents of the forward dynamics and of the impact map against central
 * differences; the exact Jacobian of every model that finds its gait against
 * Richardson-extrapolated central differences of mbd_gait_map; the saltation
 * term; RK4 against dopri5 on the compass eigenvalues; quadratic convergence
 * of Newton (eq 10) with the exact Jacobian; the Jacobians of the bundled
 * models against those of the earlier implementation (a replay of the step
 * beside the simulation; the full equations, as it used); the hybrid driver's tangents leave its state bit for
 * bit alone. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/engine/tangent.h"
#include "libmbd/gait/exact.h"
#include "libmbd/mbd.h"
#include "libmbd/util/dense.h"
#include "tests/tap.h"

static mbd_model *load(const char *dir, const char *name)
{
  char path[4096];
  mbd_err err;
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/%s/%s.xml", src ? src : MBD_SRCDIR, dir, name);
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  if (!m) tap_diag("load %s: %s", name, err.msg);
  return m;
}

/* The model with the full equations everywhere ($MBD_REDUCE=0 at load):
 * for references computed with them, which the reduced equations (the
 * default) meet only to the integration error */
static mbd_model *load_full(const char *dir, const char *name)
{
  const char *was = getenv("MBD_REDUCE");
  char keep[16];
  snprintf(keep, sizeof keep, "%s", was ? was : "");
  setenv("MBD_REDUCE", "0", 1);
  mbd_model *m = load(dir, name);
  if (was) setenv("MBD_REDUCE", keep, 1);
  else unsetenv("MBD_REDUCE");
  return m;
}

static double maxabs(int n, const double *a)
{
  double s = 0.0;
  for (int i = 0; i < n; i++) s = fmax(s, fabs(a[i]));
  return s;
}

static double maxdiff(int n, const double *a, const double *b)
{
  double s = 0.0;
  for (int i = 0; i < n; i++) s = fmax(s, fabs(a[i] - b[i]));
  return s;
}

/* ------------------------------------------------ forward-dynamics tangent */

/* q̈ and λ at in + s·din (stacked into out: nq + ncomp) */
static int fwd_at(const mbd_model *m, mbd_data *d, const double *in, const double *din, double s,
                  double *out)
{
  mbd_err err;
  for (int i = 0; i < m->nin; i++) d->in[i] = in[i] + s * din[i];
  if (mbd_forward(m, d, &err) != MBD_OK) {
    tap_diag("forward: %s", err.msg);
    return -1;
  }
  memcpy(out, d->qdd, (size_t)m->nq * sizeof(double));
  memcpy(out + m->nq, d->lambda, (size_t)m->ncomp * sizeof(double));
  return 0;
}

/* Richardson-extrapolated central differences of f along din (n outputs)
 * at h, h/2, h/4: truncation O(h^6), so a large h keeps the rounding noise of
 * the engine (amplified by ill-conditioned mass matrices: the simplest
 * walker's feet weigh 1e-6) far below the tolerance. */
typedef int (*vec_fn)(const mbd_model *m, mbd_data *d, const double *in, const double *din,
                      double s, double *out);

static int richardson(vec_fn f, const mbd_model *m, mbd_data *d, const double *in,
                      const double *din, double h, int n, double *deriv)
{
  double p[64], q[64], D[3][64];
  for (int l = 0; l < 3; l++) {
    double hl = h / (1 << l);
    if (f(m, d, in, din, hl, p) || f(m, d, in, din, -hl, q)) return -1;
    for (int i = 0; i < n; i++) D[l][i] = (p[i] - q[i]) / (2.0 * hl);
  }
  for (int i = 0; i < n; i++) {
    double r1 = (4.0 * D[1][i] - D[0][i]) / 3.0, r2 = (4.0 * D[2][i] - D[1][i]) / 3.0;
    deriv[i] = (16.0 * r2 - r1) / 15.0;
  }
  return 0;
}

/* h: base step of the differences; the simplest walker needs a larger one
 * (5e-2): with feet of 1e-6 of the hip mass its forward dynamics carries
 * rounding noise ~1e-10 (second differences at 1e-9 spacing; the compass:
 * ~1e-14), which smaller steps turn into 1e-8 errors of the reference. */
static void test_forward_tangent(const char *name, const unsigned char *act_sets, int nsets, double h)
{
  mbd_model *m = load("models", name);
  if (!tap_ok(m != NULL, "%s loads", name)) return;
  mbd_err err;
  mbd_data *d = mbd_data_alloc(m, &err), *e = mbd_data_alloc(m, &err);
  mbd_tangent_ws *w = mbd_tangent_ws_alloc(m, &err);
  int nq = m->nq, nin = m->nin, n = nq + m->ncomp;
  static const double q0[] = {0.0137, 0.3021, 0.2381, -0.1743, 0.0719, -0.0412};
  static const double qd0[] = {0.4127, -0.0931, -1.3052, -0.8816, 0.2213, 0.6571};
  static const double dq[] = {0.3317, -0.7412, 0.5183, 0.2629, -0.4471, 0.1193};
  static const double dqd[] = {-0.6203, 0.2871, 0.9117, -0.3358, 0.5542, -0.2716};
  double in[64], din[64], ref[64], dqdd[32], dlam[32], got[64];
  for (int s = 0; s < nsets && d && e && w; s++) {
    for (int i = 0; i < nin; i++) in[i] = d->in[i];
    for (int i = 0; i < nq; i++) {
      in[i] = q0[i % 6];
      in[nq + i] = qd0[i % 6];
      din[i] = dq[i % 6];
      din[nq + i] = dqd[i % 6];
    }
    for (int i = 2 * nq; i < nin; i++) din[i] = 0.0;
    /* parameters too: δp along a mix of the first ones (positive values stay positive) */
    for (int i = 0; i < m->np && i < 4; i++) din[2 * nq + i] = 0.17 * (i + 1) * fabs(in[2 * nq + i]);
    for (int c = 0; c < m->nc; c++) d->active[c] = e->active[c] = act_sets[s * m->nc + c];
    int ok = fwd_at(m, d, in, din, 0.0, got) == 0;
    ok = ok && mbd_forward_tangent(m, d, w, din, dqdd, dlam, &err) == MBD_OK;
    ok = ok && richardson(fwd_at, m, e, in, din, h, n, ref) == 0;
    memcpy(got, dqdd, (size_t)nq * sizeof(double));
    memcpy(got + nq, dlam, (size_t)m->ncomp * sizeof(double));
    double scale = maxabs(n, ref), diff = maxdiff(n, got, ref);
    char act[64] = "";
    for (int c = 0; c < m->nc; c++)
      if (d->active[c]) {
        strncat(act, m->contacts[c].name, sizeof act - strlen(act) - 2);
        strcat(act, " ");
      }
    tap_ok(ok && scale > 0.0 && diff <= 1e-8 * scale,
           "%s: forward tangent (active: %s) vs central differences: %.2e relative <= 1e-8",
           name, act[0] ? act : "none ", diff / scale);
  }
  /* the tangent needs the forward evaluation first */
  if (d && w) {
    d->dyn_valid = 0;
    tap_ok(mbd_forward_tangent(m, d, w, din, dqdd, dlam, &err) == MBD_EINVAL,
           "%s: forward tangent without mbd_forward is refused: %s", name, err.msg);
  }
  mbd_tangent_ws_free(w);
  mbd_data_free(d);
  mbd_data_free(e);
  mbd_model_free(m);
}

/* ------------------------------------------------------- impact tangent */

static int g_nrows, g_rows[8];
static int imp_at(const mbd_model *m, mbd_data *d, const double *in, const double *din, double s,
                  double *out)
{
  mbd_err err;
  double imp[8];
  for (int i = 0; i < m->nin; i++) d->in[i] = in[i] + s * din[i];
  if (mbd_impact(m, d, g_nrows, g_rows, imp, &err) != MBD_OK) {
    tap_diag("impact: %s", err.msg);
    return -1;
  }
  memcpy(out, d->qd, (size_t)m->nq * sizeof(double));
  memcpy(out + m->nq, imp, (size_t)g_nrows * sizeof(double));
  return 0;
}

static void test_impact_tangent(void)
{
  mbd_model *m = load("models", "compass");
  if (!m) return;
  mbd_err err;
  mbd_data *d = mbd_data_alloc(m, &err), *e = mbd_data_alloc(m, &err);
  mbd_tangent_ws *w = mbd_tangent_ws_alloc(m, &err);
  int nq = m->nq, nin = m->nin;
  double in[64], din[64], ref[32], got[32], qdm[16], imp[8], dimp[8];
  memcpy(in, d->in, (size_t)nin * sizeof(double));
  const double q[] = {0.0213, 0.3887, 0.2017, -0.1986}, qd[] = {-0.4471, 0.1093, -1.4128, -1.1237};
  const double dq[] = {0.5171, -0.2203, 0.3318, 0.7142}, dqd[] = {-0.2914, 0.6619, 0.1872, -0.4433};
  for (int i = 0; i < nq; i++) {
    in[i] = q[i];
    in[nq + i] = qd[i];
    din[i] = dq[i];
    din[nq + i] = dqd[i];
  }
  for (int i = 2 * nq; i < nin; i++) din[i] = 0.0;
  /* the struck foot alone (both rows), then both feet */
  int c2 = mbd_model_find_contact(m, "foot2"), c1 = mbd_model_find_contact(m, "foot1");
  for (int set = 0; set < 2; set++) {
    g_nrows = 0;
    if (set == 1)
      for (int j = 0; j < m->contacts[c1].ncomp; j++) g_rows[g_nrows++] = m->contacts[c1].comp0 + j;
    for (int j = 0; j < m->contacts[c2].ncomp; j++) g_rows[g_nrows++] = m->contacts[c2].comp0 + j;
    int n = nq + g_nrows;
    memcpy(d->in, in, (size_t)nin * sizeof(double));
    memcpy(qdm, in + nq, (size_t)nq * sizeof(double));
    int ok = mbd_impact(m, d, g_nrows, g_rows, imp, &err) == MBD_OK;
    ok = ok && mbd_impact_tangent(m, d, w, g_nrows, g_rows, qdm, imp, din, got, dimp, &err) == MBD_OK;
    memcpy(got + nq, dimp, (size_t)g_nrows * sizeof(double));
    ok = ok && richardson(imp_at, m, e, in, din, 1e-2, n, ref) == 0;
    double scale = maxabs(n, ref), diff = maxdiff(n, got, ref);
    tap_ok(ok && diff <= 1e-8 * scale,
           "compass: impact tangent (%d rows) vs central differences: %.2e relative", g_nrows,
           diff / scale);
  }
  mbd_tangent_ws_free(w);
  mbd_data_free(d);
  mbd_data_free(e);
  mbd_model_free(m);
}

/* ------------------------------------------------ the step-to-step Jacobian */

/* Richardson-extrapolated central differences of S at three step sizes
 * h, h/2, h/4 (error O(h^6) + rounding / h). */
static int jac_richardson(mbd_gait *g, const double *v, double h0, double *J)
{
  int n = mbd_gait_nv(g);
  mbd_err err;
  mbd_step_info info;
  for (int j = 0; j < n; j++) {
    double D[3][MBD_GAIT_MAX_NV];
    for (int l = 0; l < 3; l++) {
      double vp[MBD_GAIT_MAX_NV], vm[MBD_GAIT_MAX_NV], sp[MBD_GAIT_MAX_NV], sm[MBD_GAIT_MAX_NV];
      double h = h0 * fmax(1.0, fabs(v[j])) / (1 << l);
      memcpy(vp, v, (size_t)n * sizeof(double));
      memcpy(vm, v, (size_t)n * sizeof(double));
      vp[j] += h;
      vm[j] -= h;
      if (mbd_gait_map(g, vp, sp, &info, &err) || info.outcome != MBD_OUT_COMPLETED) return -1;
      if (mbd_gait_map(g, vm, sm, &info, &err) || info.outcome != MBD_OUT_COMPLETED) return -1;
      for (int i = 0; i < n; i++) D[l][i] = (sp[i] - sm[i]) / (vp[j] - vm[j]);
    }
    for (int i = 0; i < n; i++) {
      double r1 = (4.0 * D[1][i] - D[0][i]) / 3.0, r2 = (4.0 * D[2][i] - D[1][i]) / 3.0;
      J[i + j * n] = (16.0 * r2 - r1) / 15.0;
    }
  }
  return 0;
}

static double jac_rel(int n, const double *A, const double *B)
{
  return maxdiff(n * n, A, B) / maxabs(n * n, B);
}

static void print_matrix(const char *what, int n, const double *J)
{
  for (int i = 0; i < n; i++) {
    char line[512];
    int k = snprintf(line, sizeof line, "%s row %d:", what, i);
    for (int j = 0; j < n && k < (int)sizeof line; j++)
      k += snprintf(line + k, sizeof line - (size_t)k, " %+.12f", J[i + j * n]);
    tap_diag("%s", line);
  }
}

/* h0: the base step of the differences (dopri: the adaptive method instead of
 * RK4 at dt = 1e-3).  1e-4 keeps the moved event within
 * about one RK4 step (the computed map is smooth only between the instants
 * where the event time crosses a grid point of the fixed-step integrator:
 * the interpolant's error changes its form there, so differences over many
 * grid points see derivative jumps of ~1e-9 relative).  The simplest walker's
 * map carries rounding noise ~1e-11 (its feet weigh 1e-6 of the hip, so M̄ is
 * ill-conditioned; measured by second differences at 1e-9 spacing, against
 * ~1e-14 for the compass), which needs a larger step: 8e-4. */
static void test_model_jacobian(const char *name, int steps, double h0, int dopri)
{
  mbd_model *m = load("models", name);
  if (!tap_ok(m != NULL, "%s loads", name)) return;
  mbd_err err;
  mbd_gait_opts o;
  mbd_gait_opts_default(&o);
  o.map_steps = steps;
  if (dopri) {
    o.sim.method = MBD_INTEG_DOPRI5;
    o.sim.rtol = o.sim.atol = 1e-12;
    tap_diag("%s with dopri5 (tolerance 1e-12): the same checks", name);
  }
  mbd_gait *g = mbd_gait_alloc(m, &o, &err);
  mbd_gait_exact *x = mbd_gait_exact_alloc(m, &o, &err);
  double v[MBD_GAIT_MAX_NV], sv[MBD_GAIT_MAX_NV], s0[MBD_GAIT_MAX_NV], s1[MBD_GAIT_MAX_NV];
  double J[256], J1[256], Jr[256];
  mbd_fp_result res;
  mbd_step_info info;
  int n = g ? mbd_gait_nv(g) : 0;
  int ok = g && x && mbd_gait_initial_v(g, v, &err) == MBD_OK &&
           mbd_gait_fixedpoint(g, v, &res, NULL, NULL, &err) == MBD_OK && res.converged;
  if (!tap_ok(ok, "%s: the gait is found (%d-step map, finite-difference Newton)", name, steps)) {
    tap_diag("%s", err.msg);
    goto out;
  }
  ok = mbd_gait_exact_jacobian(x, v, sv, J, &info, &err) == MBD_OK;
  if (!tap_ok(ok, "%s: exact Jacobian at the fixed point", name)) {
    tap_diag("%s", err.msg);
    goto out;
  }
  mbd_gait_exact_stats st;
  mbd_gait_exact_get_stats(x, &st);
  ok = mbd_gait_map(g, v, s0, &info, &err) == MBD_OK && info.outcome == MBD_OUT_COMPLETED;
  tap_ok(ok && memcmp(s0, sv, (size_t)n * sizeof(double)) == 0,
         "%s: S(v) of the exact Jacobian equals mbd_gait_map bit for bit", name);
  tap_ok(st.events == steps && st.steps > 0 && st.tangents >= (long)n * st.steps,
         "%s: the tangents ride along in the simulation (%d steps, %d impacts differentiated, "
         "%ld forward evaluations, %ld tangents)", name, st.steps, st.events, st.fev,
         st.tangents);
  ok = jac_richardson(g, v, h0, Jr) == 0;
  double rel = ok ? jac_rel(n, J, Jr) : INFINITY;
  tap_ok(rel <= 1e-8, "%s: exact Jacobian = Richardson central differences (h = %g, h/2, h/4): "
         "%.2e relative <= 1e-8", name, h0, rel);
  /* the one-call form over the mbd_gait */
  ok = mbd_gait_jacobian_exact(g, v, s1, J1, &err) == MBD_OK;
  if (!ok) tap_diag("%s", err.msg);
  tap_ok(ok && memcmp(J1, J, (size_t)n * n * sizeof(double)) == 0 &&
         memcmp(s1, sv, (size_t)n * sizeof(double)) == 0,
         "%s: mbd_gait_jacobian_exact gives the same S and J", name);
  if (strcmp(name, "compass") == 0 && !dopri) {
    print_matrix("compass exact J", n, J);
    print_matrix("compass Richardson J", n, Jr);
  }
out:
  mbd_gait_exact_free(x);
  mbd_gait_free(g);
  mbd_model_free(m);
}

/* ---------------------------------------------------------- saltation */

static void test_saltation(void)
{
  mbd_model *m = load("models", "compass");
  if (!m) return;
  mbd_err err;
  mbd_gait_opts o;
  mbd_gait_opts_default(&o);
  mbd_gait *g = mbd_gait_alloc(m, &o, &err);
  mbd_gait_exact *x = mbd_gait_exact_alloc(m, &o, &err);
  /* off the fixed point, so that nothing is special about v */
  double v[3] = {0.1987, -1.3912, -1.1318}, sv[3], J[9], J0[9], Jr[9];
  mbd_step_info info;
  int ok = g && x && mbd_gait_exact_jacobian(x, v, sv, J, &info, &err) == MBD_OK;
  mbd_gait_exact_set_debug(x, MBD_EXACT_NO_SALTATION);
  ok = ok && mbd_gait_exact_jacobian(x, v, sv, J0, &info, &err) == MBD_OK;
  mbd_gait_exact_set_debug(x, 0);
  ok = ok && jac_richardson(g, v, 1e-4, Jr) == 0;
  if (!ok) tap_diag("%s", err.msg);
  double with = ok ? jac_rel(3, J, Jr) : INFINITY, without = ok ? jac_rel(3, J0, Jr) : 0.0;
  tap_ok(ok && with <= 1e-8, "saltation: with the ẏ δt* term the exact Jacobian is right: %.2e <= 1e-8",
         with);
  tap_ok(ok && without >= 1e-3,
         "saltation: without it the Jacobian is visibly wrong: %.3g relative >= 1e-3", without);
  mbd_gait_exact_stats st;
  mbd_gait_exact_get_stats(x, &st);
  tap_diag("d t*/d v at the heel strike: %.9f %.9f %.9f", st.dt_event[0], st.dt_event[1],
           st.dt_event[2]);
  mbd_gait_exact_free(x);
  mbd_gait_free(g);
  mbd_model_free(m);
}

static void sort_eig(double *re, double *im)
{
  for (int i = 0; i < 3; i++)
    for (int j = i + 1; j < 3; j++)
      if (re[j] > re[i] || (re[j] == re[i] && im[j] > im[i])) {
        double t = re[i]; re[i] = re[j]; re[j] = t;
        t = im[i]; im[i] = im[j]; im[j] = t;
      }
}

/* --------------------------------------------- Newton with the exact Jacobian */

/* eq (10): v <- v + (I − J)⁻¹ (S(v) − v); the step is halved only when the
 * trial step does not complete.  Records |S(v) − v| before every update. */
static int newton_exact(mbd_gait_exact *x, double *v, int max_iter, double *resid, int *nres,
                        double *J)
{
  int n = 3, piv[3];
  double sv[3], A[9], dv[3];
  mbd_err err;
  mbd_step_info info;
  *nres = 0;
  for (int k = 0; k < max_iter; k++) {
    if (mbd_gait_exact_jacobian(x, v, sv, J, &info, &err) != MBD_OK) {
      tap_diag("newton: %s", err.msg);
      return -1;
    }
    for (int i = 0; i < n; i++) dv[i] = sv[i] - v[i];
    resid[(*nres)++] = mbd_dense_norm2(n, dv);
    if (resid[*nres - 1] < 1e-14) return 0;
    for (int j = 0; j < n; j++)
      for (int i = 0; i < n; i++) A[i + j * n] = (i == j) - J[i + j * n];
    if (mbd_dense_lu(n, A, n, piv)) return -1;
    mbd_dense_lu_solve(n, A, n, piv, 1, dv, n);
    double lam = 1.0, vt[3], st[3];
    for (int half = 0; half < 12; half++, lam *= 0.5) {
      for (int i = 0; i < n; i++) vt[i] = v[i] + lam * dv[i];
      if (mbd_gait_exact_jacobian(x, vt, st, J, &info, &err) == MBD_OK) break;
    }
    memcpy(v, vt, sizeof vt);
    if (mbd_dense_norm2(n, dv) * lam < 1e-15) {
      mbd_gait_exact_jacobian(x, v, sv, J, &info, &err);
      for (int i = 0; i < n; i++) dv[i] = sv[i] - v[i];
      resid[(*nres)++] = mbd_dense_norm2(n, dv);
      return 0;
    }
  }
  return 0;
}

static void test_newton(void)
{
  mbd_model *m = load("models", "compass");
  if (!m) return;
  mbd_err err;
  mbd_gait_opts o;
  mbd_gait_opts_default(&o);
  mbd_gait_exact *x = mbd_gait_exact_alloc(m, &o, &err);
  double v[3] = {0.15, -1.0, -1.0}, J[9], r[64];
  int nr = 0;
  int rc = x ? newton_exact(x, v, 20, r, &nr, J) : -1;
  char line[1024];
  int k = snprintf(line, sizeof line, "residuals |S(v)-v|:");
  for (int i = 0; i < nr && k < (int)sizeof line; i++)
    k += snprintf(line + k, sizeof line - (size_t)k, " %.3e", r[i]);
  tap_diag("%s", line);
  tap_ok(rc == 0 && nr > 2 && r[nr - 1] < 1e-13,
         "Newton (eq 10) with the exact Jacobian from {0.15, -1, -1} converges: v* = %.10f %.10f %.10f "
         "in %d iterations", v[0], v[1], v[2], nr - 1);
  /* quadratic convergence: r_{k+1} <= C r_k^2 on the last steps above the
   * rounding floor (r_k >= 1e-9: then C r_k^2 is still above rounding) */
  int nq_ = 0, quad = 1;
  double cmax = 0.0;
  for (int i = 0; i + 1 < nr; i++) {
    if (!(r[i] >= 1e-9 && r[i] <= 1e-2)) continue;
    double c = r[i + 1] / (r[i] * r[i]);
    cmax = fmax(cmax, c);
    if (c > 10.0) quad = 0;
    nq_++;
  }
  tap_ok(rc == 0 && nq_ >= 2 && quad,
         "quadratic convergence: r_{k+1} <= C r_k^2 with C = %.3g <= 10 on the last %d steps", cmax,
         nq_);
  double re[3], im[3];
  if (rc == 0 && mbd_eig(3, J, re, im, NULL, &err) == MBD_OK) {
    sort_eig(re, im);
    tap_diag("eigenvalues (RK4 dt = 1e-3, exact J): %.10f, %.10f%+.10fi, %.10f%+.10fi", re[0],
             re[1], im[1], re[2], im[2]);
  }
  double table[3] = {0.2015, -1.4052, -1.1205};
  tap_ok(maxdiff(3, v, table) <= 0.5e-4, "the fixed point is Table 2's to 4 digits");
  mbd_gait_exact_free(x);
  mbd_model_free(m);
}

/* ------------------------------------------- RK4 against dopri5 on eigenvalues */

static int eig_at_fp(const mbd_model *m, mbd_integ_kind method, double dt, double tol, double *v,
                     double *re, double *im)
{
  mbd_err err;
  mbd_gait_opts o;
  mbd_gait_opts_default(&o);
  o.sim.method = method;
  o.sim.dt = dt;
  o.sim.rtol = o.sim.atol = tol;
  mbd_gait_exact *x = mbd_gait_exact_alloc(m, &o, &err);
  double J[9], r[64];
  int nr, rc = x ? newton_exact(x, v, 12, r, &nr, J) : -1;
  if (rc == 0) rc = mbd_eig(3, J, re, im, NULL, &err);
  mbd_gait_exact_free(x);
  return rc;
}

static void test_eigen(void)
{
  mbd_model *m = load("models", "compass");
  if (!m) return;
  double v1[3] = {0.2015, -1.4052, -1.1205}, v2[3] = {0.2015, -1.4052, -1.1205};
  double re1[3], im1[3], re2[3], im2[3];
  int ok = eig_at_fp(m, MBD_INTEG_DOPRI5, 1e-3, 1e-12, v1, re1, im1) == 0 &&
           eig_at_fp(m, MBD_INTEG_RK4, 1e-4, 0.0, v2, re2, im2) == 0;
  if (ok) {
    sort_eig(re1, im1);
    sort_eig(re2, im2);
  }
  double d = 0.0;
  for (int i = 0; ok && i < 3; i++) d = fmax(d, hypot(re1[i] - re2[i], im1[i] - im2[i]));
  for (int i = 0; ok && i < 3; i++)
    tap_diag("compass eigenvalue %d: dopri5 1e-12 %.12f%+.12fi   rk4 1e-4 %.12f%+.12fi", i, re1[i],
             im1[i], re2[i], im2[i]);
  tap_diag("fixed point: dopri5 %.12f %.12f %.12f, rk4 1e-4 %.12f %.12f %.12f", v1[0], v1[1],
           v1[2], v2[0], v2[1], v2[2]);
  tap_ok(ok && d <= 1e-9,
         "compass eigenvalues from the exact Jacobian: dopri5 (1e-12) and RK4 (dt = 1e-4) agree: "
         "%.2e <= 1e-9", d);
  mbd_model_free(m);
}

/* --------------------------------------------------------------- errors */

static void test_errors(void)
{
  mbd_err err;
  mbd_model *m = load("tests/models", "tc-dpend");
  if (m) {
    mbd_gait_exact *x = mbd_gait_exact_alloc(m, NULL, &err);
    tap_ok(!x && err.code == MBD_EMODEL, "a model without a section is refused: %s", err.msg);
    mbd_gait_exact_free(x);
    mbd_model_free(m);
  }
  m = load("models", "compass");
  if (!m) return;
  mbd_gait_exact *x = mbd_gait_exact_alloc(m, NULL, &err);
  double vb[3] = {0.2, 1.5, 0.0}, sv[3], J[9];
  mbd_step_info info;
  int rc = x ? mbd_gait_exact_jacobian(x, vb, sv, J, &info, &err) : -1;
  tap_ok(rc == MBD_ENOCONV && info.outcome != MBD_OUT_COMPLETED,
         "a step that does not complete is reported (%s): %s", mbd_outcome_name(info.outcome),
         err.msg);
  /* a Jacobian allocates nothing (all its memory comes with the object):
   * with every allocation failing, a fresh object's first call still works
   * and gives the same numbers */
  mbd_gait_exact *y = mbd_gait_exact_alloc(m, NULL, &err);
  double vg[3] = {0.2015, -1.4052, -1.1205}, sv2[3], J2[9];
  mbd_alloc_fail_after(1, 1);
  rc = y ? mbd_gait_exact_jacobian(y, vg, sv, J, &info, &err) : -1;
  long made = mbd_alloc_fail_after(0, 0);
  if (rc != MBD_OK && y) tap_diag("%s", err.msg);
  int rc2 = y ? mbd_gait_exact_jacobian(y, vg, sv2, J2, &info, &err) : -1;
  tap_ok(rc == MBD_OK && made == 0 && rc2 == MBD_OK && memcmp(J, J2, sizeof J) == 0 &&
             memcmp(sv, sv2, sizeof sv) == 0,
         "a Jacobian allocates nothing: with every allocation failing it works (%ld allocations "
         "tried) and gives the same S and J as the next call", made);
  mbd_gait_exact_free(y);
  /* a step that does not complete after a lift-off (liftoff="release"): the
   * step's outcome is reported, as without tangents */
  mbd_model *mr = load("tests/models", "th-compass-release");
  mbd_gait_exact *xr = mr ? mbd_gait_exact_alloc(mr, NULL, &err) : NULL;
  double vf[3] = {0.2015, 1.5, -1.1205};
  rc = xr ? mbd_gait_exact_jacobian(xr, vf, sv, J, &info, &err) : -1;
  tap_ok(rc == MBD_ENOCONV && info.outcome == MBD_OUT_FAIL,
         "a step that falls after a lift-off is reported as not completing: %s", err.msg);
  mbd_gait_exact_free(xr);
  mbd_model_free(mr);
  /* every allocation of mbd_gait_exact_alloc may fail: reported, nothing leaks */
  int fails = 0, nalloc = 0;
  for (int k = 1; k < 400; k++) {
    mbd_alloc_fail_after(k, 1);
    mbd_gait_exact *z = mbd_gait_exact_alloc(m, NULL, &err);
    mbd_alloc_fail_after(0, 0);
    if (z) {
      nalloc = k - 1;
      mbd_gait_exact_free(z);
      break;
    }
    if (err.code != MBD_ENOMEM) fails++;
  }
  tap_ok(nalloc > 0 && fails == 0,
         "each of the %d allocations of mbd_gait_exact_alloc failing gives MBD_ENOMEM", nalloc);
  double vn[3] = {NAN, -1.4, -1.1};
  rc = x ? mbd_gait_exact_jacobian(x, vn, sv, J, &info, &err) : -1;
  tap_ok(rc == MBD_ENONFINITE, "a non-finite section point is refused: %s", err.msg);
  mbd_gait_exact_free(x);
  mbd_model_free(m);
}

/* ------------------------------------- against the earlier implementation */

/* The exact Jacobians computed by the earlier implementation (libmbd/gait/
 * exact.c before the tangents rode along in the hybrid driver: it recorded
 * the trajectory and replayed it with tangents, commit a1cf27e), printed with
 * %.17g at v = the model's initial section values times 1 + 0.01 (i + 1):
 * model, map steps, dopri5 (tolerance 1e-12), nv, v, J (column-major). */
typedef struct ref_jac {
  const char *model;
  int steps, dopri, nv;
  double v[3], J[9];
} ref_jac;

static const ref_jac REF[] = {
  {"compass", 1, 0, 3,
   {0.203515, -1.4333040000000001, -1.154115},
   {0.16696676345310912, 2.5245181504901808, 9.2327545776282633,
    -0.11881594289277281, 1.1851319782107037, 1.6145641123105425,
    -0.0068866293325046818, -0.083909338178443593, -0.1321182212201984}},
  {"compass", 1, 1, 3,
   {0.203515, -1.4333040000000001, -1.154115},
   {0.16696677203938959, 2.524518163895884, 9.2327546047819986,
    -0.118815941544149, 1.1851319803122884, 1.6145641165850659,
    -0.0068866295303178227, -0.083909338472715644, -0.13211822184911104}},
  {"simplest", 1, 0, 3,
   {0.2023131, -0.20382660000000002, -0.18951999999999999},
   {-3.082003916535939, 2.8406370014417917, 2.0490880130777409,
    -3.7053620126477327, 3.3083496425533667, 2.3662762969898812,
    -0.30553672620183925, 0.2066455066378694, 0.13489180803479123}},
  {"simplest", 1, 1, 3,
   {0.2023131, -0.20382660000000002, -0.18951999999999999},
   {-3.0820039075184429, 2.8406370050506666, 2.0490880178893556,
    -3.7053620039466715, 3.3083496458129957, 2.3662763015946293,
    -0.30553672620528116, 0.2066455064486945, 0.13489180786891708}},
  {"goswami", 1, 0, 3,
   {0.27381100000000003, -1.1136360000000001, -0.38851599999999997},
   {-1.0444754211882863, 2.5866658894541246, 0.31741033188514223,
    -0.5112619753558354, 0.84039624482040409, -1.2143194919755289,
    0.023768520694692347, -0.057907661810640998, 0.098209753487246088}},
  {"goswami", 1, 1, 3,
   {0.27381100000000003, -1.1136360000000001, -0.38851599999999997},
   {-1.0444754097382789, 2.5866659150248665, 0.31741037950707529,
    -0.51126197271423257, 0.84039625072323432, -1.2143194809805991,
    0.023768520415265417, -0.057907662435065066, 0.098209752323806243}},
  {"roundfoot-hipmass", 1, 0, 3,
   {0.208565, -1.4162700000000001, -1.132897},
   {0.14555850305605578, 2.4704953877315035, 8.1011399197121303,
    -0.1248162870822454, 1.1796763247404716, 1.4560711577985461,
    -0.0084403982803345351, -0.067018045156434503, -0.10520706317457026}},
  {"roundfoot-hipmass", 1, 1, 3,
   {0.208565, -1.4162700000000001, -1.132897},
   {0.14555850001066517, 2.4704953828176102, 8.1011399098198762,
    -0.12481628756941902, 1.1796763239467563, 1.4560711562155486,
    -0.0084403982207752158, -0.067018045043365004, -0.1052070629792019}},
  {"hipspring", 1, 0, 3,
   {0.19664700000000002, -1.458804, -1.188723},
   {0.33546325655715625, 2.1304593626672386, 9.5532771131370531,
    -0.089476974203909765, 1.1304697286614918, 1.6327294124039402,
    -0.0052740773822218812, -0.089070276961173755, -0.12009892548889309}},
  {"hipspring", 1, 1, 3,
   {0.19664700000000002, -1.458804, -1.188723},
   {0.33546322551201624, 2.1304593250563215, 9.5532770152722009,
    -0.089476978822853284, 1.1304697230580398, 1.6327293978475614,
    -0.0052740767564163921, -0.089070276186062614, -0.12009892352228499}},
  {"asymmetric", 2, 0, 3,
   {0.19765700000000003, -1.4316720000000001, -1.2293050000000001},
   {-0.37225241363038053, 2.4752525738010718, 2.584075811032736,
    -0.19797303559231189, 1.0189866756898853, 0.36045218882301222,
    -0.0018370202167270061, -0.082000882973997991, -0.1952246265768485}},
  {"asymmetric", 2, 1, 3,
   {0.19765700000000003, -1.4316720000000001, -1.2293050000000001},
   {-0.37225240034114521, 2.4752525888307915, 2.5840759947456924,
    -0.19797303276037806, 1.0189866788572646, 0.36045221976335684,
    -0.0018370201525338206, -0.082000882900173933, -0.19522463038558471}},
  {"kneed", 1, 0, 3,
   {0.240481, -1.1234279999999999, -0.041097000000000002},
   {-0.37173994173820724, 3.2368003737211808, 7.4631708151212983,
    -0.30667095215614559, 0.9602184295877727, -0.18046406631416456,
    0.033391108761264901, -0.053542307573564873, 0.30507703885346177}},
  {"kneed", 1, 1, 3,
   {0.240481, -1.1234279999999999, -0.041097000000000002},
   {-0.37173995148190553, 3.2368003471651434, 7.4631707657746631,
    -0.30667095407169109, 0.96021842448537598, -0.18046407603256398,
    0.033391108591020749, -0.053542307477531192, 0.30507703776787298}},
  {"rimless", 1, 0, 1,
   {-1.1110000000000002},
   {0.50350835012874595}},
  {"rimless", 1, 1, 1,
   {-1.1110000000000002},
   {0.50350834738572137}},
};

static void test_reference(void)
{
  for (size_t k = 0; k < sizeof REF / sizeof REF[0]; k++) {
    const ref_jac *r = &REF[k];
    mbd_model *m = load_full("models", r->model);
    if (!m) continue;
    mbd_err err;
    mbd_gait_opts o;
    mbd_gait_opts_default(&o);
    o.map_steps = r->steps;
    if (r->dopri) {
      o.sim.method = MBD_INTEG_DOPRI5;
      o.sim.rtol = o.sim.atol = 1e-12;
    }
    mbd_gait_exact *x = mbd_gait_exact_alloc(m, &o, &err);
    double sv[3], J[9];
    mbd_step_info info;
    int ok = x && mbd_gait_exact_jacobian(x, r->v, sv, J, &info, &err) == MBD_OK;
    if (!ok) tap_diag("%s", err.msg);
    double rel = ok ? jac_rel(r->nv, J, r->J) : INFINITY;
    /* the simplest walker with dopri5: its forward dynamics carries rounding
     * noise ~1e-10 (feet of 1e-6 of the hip mass), and the earlier code
     * evaluated the tangents at its own recomputation of the dopri5 stage
     * states (the same to rounding, not bit for bit); everywhere else the two
     * agree to rounding */
    double tol = strcmp(r->model, "simplest") == 0 && r->dopri ? 1e-9 : 1e-12;
    tap_ok(rel <= tol, "%s (%s, %d-step map): exact Jacobian = the earlier implementation's: "
           "%.2e relative <= %g", r->model, r->dopri ? "dopri5" : "rk4", r->steps, rel, tol);
    mbd_gait_exact_free(x);
    mbd_model_free(m);
  }
}

/* --------------------------- the tangents leave the simulated state alone */

typedef struct trace {
  double *buf;
  size_t n, cap, pos;
  int compare, differ;
} trace;

static int trace_obs(void *ctx, const mbd_model *m, const mbd_data *d, const mbd_event *ev)
{
  trace *T = ctx;
  double rec[128];
  size_t w = 0;
  rec[w++] = d->t;
  rec[w++] = ev ? 10.0 * ev->kind + ev->phase : -1.0;
  for (int i = 0; i < m->nin && w < 120; i++) rec[w++] = d->in[i];
  for (int c = 0; c < m->nc && w < 128; c++) rec[w++] = d->active[c];
  if (T->compare) {
    if (T->pos + w > T->n || memcmp(T->buf + T->pos, rec, w * sizeof(double))) T->differ++;
    T->pos += w;
    return 0;
  }
  if (T->n + w > T->cap) {
    size_t cap = T->cap ? 2 * T->cap : 4096;
    double *b = realloc(T->buf, cap * sizeof(double));
    if (!b) return 1;
    T->buf = b;
    T->cap = cap;
  }
  memcpy(T->buf + T->n, rec, w * sizeof(double));
  T->n += w;
  return 0;
}

/* mbd_sim_run from the section state at v for `steps` foot impacts, without
 * and with nt = nv tangent directions: every state the observer sees (each
 * step, each event), the end state and the result are bit for bit the same. */
static void test_primal_unchanged(const char *dir, const char *name, const double *v, int steps,
                                  int dopri, int liftoffs)
{
  mbd_model *m = load(dir, name);
  if (!m) return;
  mbd_err err;
  mbd_sim_opts o;
  mbd_sim_opts_default(&o);
  if (dopri) {
    o.method = MBD_INTEG_DOPRI5;
    o.rtol = o.atol = 1e-12;
  }
  int nv = m->section.n_indep, nin = m->nin;
  mbd_sim *s = mbd_sim_alloc(m, &o, &err);
  mbd_data *d = mbd_data_alloc(m, &err);
  double *Y = calloc((size_t)nin * nv + 1, sizeof(double)), end[256];
  trace T = {0};
  mbd_sim_result r0, r1;
  mbd_sim_tangent_stats ts;
  int ok = s && d && Y;
  for (int pass = 0; ok && pass < 2; pass++) {
    ok = mbd_section_state(m, d, nv, m->section.indep, v, &err) == MBD_OK;
    mbd_data_forget_choices(d);
    for (int j = 0; j < nv; j++)
      for (int i = 0; i < 2 * m->nq; i++) Y[(size_t)j * nin + i] = 0.3 * (i + 1) - 0.7 * j;
    ok = ok && mbd_sim_set_tangents(s, pass ? nv : 0, Y, (size_t)nin, 0, &err) == MBD_OK;
    T.compare = pass;
    mbd_sim_set_observer(s, trace_obs, &T);
    ok = ok && mbd_sim_run(s, d, steps, INFINITY, pass ? &r1 : &r0, &err) == MBD_OK;
    if (!pass) memcpy(end, d->in, (size_t)nin * sizeof(double));
  }
  if (!ok) tap_diag("%s", err.msg);
  mbd_sim_get_tangent_stats(s, &ts);
  int same = ok && T.differ == 0 && T.pos == T.n && T.n > 0 &&
             memcmp(end, d->in, (size_t)nin * sizeof(double)) == 0 && r0.outcome == r1.outcome &&
             r0.steps == r1.steps && r0.t == r1.t;
  tap_ok(same && ts.liftoffs == liftoffs && ts.steps > 0,
         "%s (%s): the run with %d tangent directions is bit for bit the run without (%zu values "
         "over every step and event, %s after %d steps; %d lift-off(s) not differentiated)",
         name, dopri ? "dopri5" : "rk4", nv, T.n, mbd_outcome_name(r1.outcome), r1.steps,
         ts.liftoffs);
  free(T.buf);
  free(Y);
  mbd_data_free(d);
  mbd_sim_free(s);
  mbd_model_free(m);
}

/* The driver's tangents of the whole end state (q, qd and the anchors: the
 * new foothold's too) of one step of mbd_sim_run against Richardson central
 * differences of the runs from perturbed starts (directions over [q | qd];
 * the run's first projection makes them consistent). */
static int run_end(const mbd_model *m, mbd_sim *s, mbd_data *d, const double *in0,
                   const double *dir, double eps, double *out)
{
  mbd_err err;
  mbd_sim_result r;
  for (int i = 0; i < m->nin; i++) d->in[i] = in0[i] + eps * dir[i];
  memcpy(d->active, m->init_active, (size_t)m->nc);
  d->t = 0.0;
  mbd_data_forget_choices(d);
  if (mbd_sim_run(s, d, 1, INFINITY, &r, &err) != MBD_OK || r.outcome != MBD_OUT_COMPLETED) {
    tap_diag("run: %s", err.msg);
    return -1;
  }
  memcpy(out, d->in, (size_t)m->nin * sizeof(double));
  return 0;
}

static void test_sim_tangents(int dopri)
{
  mbd_model *m = load("models", "compass");
  if (!m) return;
  mbd_err err;
  mbd_sim_opts o;
  mbd_sim_opts_default(&o);
  if (dopri) {
    o.method = MBD_INTEG_DOPRI5;
    o.rtol = o.atol = 1e-12;
  }
  int nin = m->nin, nq = m->nq;
  mbd_sim *s = mbd_sim_alloc(m, &o, &err), *s0 = mbd_sim_alloc(m, &o, &err);
  mbd_data *d = mbd_data_alloc(m, &err);
  double v[3] = {0.1987, -1.3912, -1.1318}, in0[64], Y[2 * 64], dir[64], end[64];
  double p[3][64], q[3][64], ref[64];
  int ok = s && s0 && d && nin <= 64 &&
           mbd_section_state(m, d, 3, m->section.indep, v, &err) == MBD_OK;
  if (ok) memcpy(in0, d->in, (size_t)nin * sizeof(double));
  double worst = 0.0, scale = 0.0;
  for (int j = 0; ok && j < 2; j++) {
    for (int i = 0; i < nin; i++) dir[i] = i < 2 * nq ? 0.37 * (i + 1) - 0.61 * j - 0.4 : 0.0;
    memcpy(Y + (size_t)j * nin, dir, (size_t)nin * sizeof(double));
  }
  ok = ok && mbd_sim_set_tangents(s, 2, Y, (size_t)nin, 0, &err) == MBD_OK;
  ok = ok && run_end(m, s, d, in0, dir, 0.0, end) == 0;   /* (dir unused: eps 0) */
  for (int j = 0; ok && j < 2; j++) {
    for (int i = 0; i < nin; i++) dir[i] = i < 2 * nq ? 0.37 * (i + 1) - 0.61 * j - 0.4 : 0.0;
    for (int l = 0; ok && l < 3; l++) {
      double h = 1e-4 / (1 << l);
      ok = run_end(m, s0, d, in0, dir, h, p[l]) == 0 && run_end(m, s0, d, in0, dir, -h, q[l]) == 0;
    }
    for (int i = 0; ok && i < nin; i++) {
      double D0 = (p[0][i] - q[0][i]) / 2e-4, D1 = (p[1][i] - q[1][i]) / 1e-4;
      double D2 = (p[2][i] - q[2][i]) / 0.5e-4;
      double r1 = (4 * D1 - D0) / 3, r2 = (4 * D2 - D1) / 3;
      ref[i] = (16 * r2 - r1) / 15;
      if (i >= 2 * nq && i < 2 * nq + m->np) continue;   /* parameters: constant */
      worst = fmax(worst, fabs(ref[i] - Y[(size_t)j * nin + i]));
      scale = fmax(scale, fabs(ref[i]));
    }
  }
  if (!ok) tap_diag("%s", err.msg);
  double anch = 0.0;
  for (int j = 0; ok && j < 2; j++)
    for (int a = 0; a < m->n_anchor; a++) anch = fmax(anch, fabs(Y[(size_t)j * nin + 2 * nq + m->np + a]));
  tap_ok(ok && scale > 0.0 && worst <= 1e-7 * scale && anch > 1e-3,
         "compass (%s): the tangents of a whole step's end state (q, qd, anchors: max |δanchor| "
         "%.3g) = Richardson central differences of the runs: %.2e relative <= 1e-7",
         dopri ? "dopri5" : "rk4", anch, ok ? worst / scale : INFINITY);
  mbd_data_free(d);
  mbd_sim_free(s);
  mbd_sim_free(s0);
  mbd_model_free(m);
}

/* ------------------------- S(v) and J from one run: mbd_gait_map_jacobian */

static int info_same(const mbd_step_info *a, const mbd_step_info *b)
{
  return a->outcome == b->outcome && a->fail == b->fail && a->period == b->period &&
         a->length == b->length && a->t_fail == b->t_fail && a->section_diff == b->section_diff &&
         a->section_var == b->section_var && a->section_after == b->section_after &&
         a->section_completed == b->section_completed;
}

/* mbd_gait_map_jacobian (the exact Jacobian's one run, as Newton uses it)
 * against mbd_gait_map then mbd_gait_jacobian: S(v), J and the step
 * information (the section check's too) bit for bit, or the same error. */
static void test_map_jacobian(const char *dir, const char *name, const char *set, int steps,
                              int dopri, const double *v0, const char *what)
{
  mbd_err err;
  char path[4096];
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/%s/%s.xml", src ? src : MBD_SRCDIR, dir, name);
  mbd_model *m = mbd_model_load(path, set ? 1 : 0, set ? &set : NULL, &err);
  if (!m) {
    tap_ok(0, "%s: load: %s", name, err.msg);
    return;
  }
  mbd_gait_opts o;
  mbd_gait_opts_default(&o);
  o.map_steps = steps;
  if (dopri) {
    o.sim.method = MBD_INTEG_DOPRI5;
    o.sim.rtol = o.sim.atol = 1e-10;
  }
  mbd_gait *g = mbd_gait_alloc(m, &o, &err), *g2 = mbd_gait_alloc(m, &o, &err);
  int n = g ? mbd_gait_nv(g) : 0, rc1 = -1, rc2 = -2;
  double v[MBD_GAIT_MAX_NV], sv1[MBD_GAIT_MAX_NV], sv2[MBD_GAIT_MAX_NV];
  double J1[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV], J2[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV];
  mbd_step_info i1, i2;
  if (g && g2 && (v0 || mbd_gait_initial_v(g, v, &err) == MBD_OK)) {
    if (v0) memcpy(v, v0, (size_t)n * sizeof *v);
    rc1 = mbd_gait_map(g, v, sv1, &i1, &err);
    if (rc1 == MBD_OK && i1.outcome == MBD_OUT_COMPLETED) rc1 = mbd_gait_jacobian(g, v, sv1, J1, &err);
    else if (rc1 == MBD_OK) rc1 = MBD_ENOCONV;
    rc2 = mbd_gait_map_jacobian(g2, v, sv2, J2, &i2, &err);
  }
  int same = rc1 == rc2 &&
             (rc1 != MBD_OK || (memcmp(sv1, sv2, (size_t)n * sizeof *sv1) == 0 &&
                                memcmp(J1, J2, (size_t)n * n * sizeof *J1) == 0 && info_same(&i1, &i2)));
  tap_ok(same, "%s (%s, %s): S(v), J and the step information from one run = the map's and the "
         "Jacobian's bit for bit (rc %d, %d; section difference %.3g)", name, dopri ? "dopri5" : "rk4", what,
         rc1, rc2, rc1 == MBD_OK ? i1.section_diff : NAN);
  mbd_gait_free(g);
  mbd_gait_free(g2);
  mbd_model_free(m);
}

int main(void)
{
  /* forward tangent: no contact, the stance foot, both feet */
  static const unsigned char sets2[] = {0, 0, 1, 0, 1, 1};
  test_forward_tangent("compass", sets2, 3, 1e-2);
  test_forward_tangent("hipspring", sets2, 2, 1e-2);
  test_forward_tangent("simplest", sets2, 2, 5e-2);
  test_forward_tangent("goswami", sets2, 3, 1e-2);
  test_impact_tangent();

  test_model_jacobian("compass", 1, 1e-4, 0);
  test_model_jacobian("simplest", 1, 8e-4, 0);
  test_model_jacobian("goswami", 1, 1e-4, 0);
  test_model_jacobian("roundfoot-hipmass", 1, 1e-4, 0);
  test_model_jacobian("hipspring", 1, 1e-4, 0);
  test_model_jacobian("asymmetric", 2, 1e-4, 0);
  /* dopri5: the accepted steps are replayed, the event step's size from
   * the step-size controller; its map is smooth at larger steps */
  test_model_jacobian("compass", 1, 1e-3, 1);
  test_model_jacobian("asymmetric", 2, 1e-3, 1);

  test_reference();
  static const double vc[3] = {0.2015, -1.4052, -1.1205}, vk[3] = {0.1987, -1.3912, -1.1318};
  static const double vf[3] = {0.2015, 1.5, -1.1205};
  test_primal_unchanged("models", "compass", vc, 3, 0, 0);
  test_primal_unchanged("models", "compass", vk, 3, 1, 0);
  test_primal_unchanged("models", "asymmetric", vc, 2, 1, 0);
  test_primal_unchanged("tests/models", "th-compass-release", vf, 1, 0, 1);
  for (size_t k = 0; k < sizeof REF / sizeof REF[0]; k++)   /* knee latches, stops */
    if (strcmp(REF[k].model, "kneed") == 0)
      test_primal_unchanged("models", "kneed", REF[k].v, 1, REF[k].dopri, 0);

  for (size_t k = 0; k < sizeof REF / sizeof REF[0]; k++)
    test_map_jacobian("models", REF[k].model, NULL, REF[k].steps, REF[k].dopri, REF[k].v, "near the gait");
  test_map_jacobian("models", "compass3d", NULL, 1, 0, NULL, "its initial state");
  test_map_jacobian("tests/models", "kneed-roundfoot", NULL, 1, 0, NULL, "its initial state");
  /* a rate the section does not hold: the section check's difference */
  test_map_jacobian("tests/models", "kneed-roundfoot", "k2rate=0.5", 1, 1, NULL, "k2rate = 0.5");
  /* steps that do not complete: the same error */
  test_map_jacobian("tests/models", "th-compass-release", NULL, 1, 0, vf, "a step that does not complete");
  static const double vfall[3] = {0.2015, -4.0, 3.0};
  test_map_jacobian("models", "compass", NULL, 1, 0, vfall, "a fall");

  test_sim_tangents(0);
  test_sim_tangents(1);

  test_saltation();
  test_newton();
  test_eigen();
  test_errors();
  return tap_done();
}
