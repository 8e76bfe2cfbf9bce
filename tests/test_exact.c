/* tests/test_exact.c — the exact step-to-step Jacobian (issue 10):
 * tangents of the forward dynamics and of the impact map against central
 * differences; the exact Jacobian of every model that finds its gait against
 * Richardson-extrapolated central differences of mbd_gait_map; the saltation
 * term; RK4 against dopri5 on the compass eigenvalues; quadratic convergence
 * of Newton (eq 10) with the exact Jacobian. */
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
  tap_ok(st.mismatch <= 1e-13 && st.events == steps,
         "%s: the tangent pass replays the simulation (%d steps, %d impacts, state mismatch "
         "%.1e <= 1e-13)", name, st.steps, st.events, st.mismatch);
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
  /* out of memory while recording the trajectory (the first call grows the
   * record buffer; a fresh object has none) */
  mbd_gait_exact *y = mbd_gait_exact_alloc(m, NULL, &err);
  double vg[3] = {0.2015, -1.4052, -1.1205};
  mbd_alloc_fail_after(1, 1);
  rc = y ? mbd_gait_exact_jacobian(y, vg, sv, J, &info, &err) : -1;
  mbd_alloc_fail_after(0, 0);
  tap_ok(rc == MBD_ENOMEM, "an allocation failure while recording the step is reported: %s",
         err.msg);
  rc = y ? mbd_gait_exact_jacobian(y, vg, sv, J, &info, &err) : -1;
  tap_ok(rc == MBD_OK, "and the next call works");
  mbd_gait_exact_free(y);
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

  test_saltation();
  test_newton();
  test_eigen();
  test_errors();
  return tap_done();
}
