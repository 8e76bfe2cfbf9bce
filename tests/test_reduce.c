/* tests/test_reduce.c — the reduced equations per holonomic contact mode
 * (libmbd/compile/reduce.c, libmbd/engine/reduced.c; issue 16, item 2)
 * against the full equations, on every bundled model whose modes qualify
 * (each model loaded twice: with $MBD_REDUCE=1 and with 0):
 *   - at random consistent states of each reduced mode: q̈ and λ against
 *     mbd_forward to 1e-12 relative, the constraints held by construction;
 *   - the new symbolic derivatives (T_D = ∂G/∂q_I, Ġ, the convective term
 *     c_D) against central differences of the tape's own G and Ġ;
 *   - with a section: step maps (RK4 dt = 1e-3, dopri at 1e-8 and 1e-12),
 *     the heel-strike time, fixed points and eigenvalues (dopri 1e-12; the
 *     Newton iteration's exact Jacobian runs the reduced equations too);
 *   - the exact Jacobian through the reduced equations (the walkers of
 *     tests/test_exact, at their fixed points): its S(v) is mbd_gait_map's
 *     bit for bit (the tangents ride on the same reduced run), and J agrees
 *     with Richardson central differences of the reduced map to 1e-8, the
 *     tolerance tests/test_exact uses for the full equations;
 *   - a model without qualifying modes gets none, and the switch off
 *     ($MBD_REDUCE=0) builds none; unset is on, any other value refused. */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/compile/model.h"
#include "libmbd/engine/reduced.h"
#include "libmbd/gait/exact.h"
#include "libmbd/gait/gait.h"
#include "tests/tap.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

static unsigned long long rng = 0x2545f4914f6cdd1dULL;
static double urand(void)   /* xorshift64*, uniform in (-1, 1) */
{
  rng ^= rng >> 12;
  rng ^= rng << 25;
  rng ^= rng >> 27;
  return (double)((rng * 2685821657736338717ULL) >> 11) / 9007199254740992.0 * 2.0 - 1.0;
}

static mbd_model *load(const char *path, int reduce)
{
  mbd_err err = {0};
  setenv("MBD_REDUCE", reduce ? "1" : "0", 1);
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  unsetenv("MBD_REDUCE");
  return m;
}

static double rel(double a, double b, double scale)
{
  return fabs(a - b) / (scale > 1.0 ? scale : 1.0);
}

/* The reduced tape's outputs at state in (d's work) into out. */
static void red_eval(const mbd_reduced *r, const double *in, double *out, mbd_data *d)
{
  mbd_tape_eval(r->tape_check, in, out, d->work);
}

/* The ratio of the largest to the smallest squared Cholesky pivot of the
 * n × n matrix a (lower triangle row by row): a lower bound of its
 * condition number. */
static double pivot_ratio(int n, const double *a)
{
  double L[16][16], lo = INFINITY, hi = 0.0;
  for (int i = 0, p = 0; i < n; i++)
    for (int j = 0; j <= i; j++, p++) {
      double s = a[p];
      for (int k = 0; k < j; k++) s -= L[i][k] * L[j][k];
      if (i == j) {
        if (!(s > 0.0)) return INFINITY;
        L[i][i] = sqrt(s);
        lo = fmin(lo, s);
        hi = fmax(hi, s);
      } else {
        L[i][j] = s / L[j][j];
      }
    }
  return hi / lo;
}

/* Random consistent states of mode r: returns the number checked. */
static int check_mode(const char *name, const mbd_model *mr, const mbd_model *mf, const mbd_reduced *r)
{
  mbd_err err = {0};
  mbd_data *d = mbd_data_alloc(mr, &err), *f = mbd_data_alloc(mf, &err);
  printf("# %s mode %u: tape instructions: run %zu, stage %zu, positions %zu\n", name, r->mask,
         mbd_tape_n_instr(r->tape), mbd_tape_n_instr(r->tape_stage), mbd_tape_n_instr(r->tape_pos));
  int nq = mr->nq, ni = r->ni, nd = r->nd, n_ok = 0, n_skip = 0;
  double w_stage = 0.0, w_pos = 0.0, kappa = 1.0, w_qdd = 0.0, w_lam = 0.0, w_g = 0.0, w_TD = 0.0, w_Gd = 0.0, w_cD = 0.0;
  double *o = calloc((size_t)r->n_check + 1, sizeof *o), *op = calloc((size_t)r->n_check + 1, sizeof *op),
         *om = calloc((size_t)r->n_check + 1, sizeof *om), *x = calloc((size_t)mr->nin + 1, sizeof *x);
  if (!d || !f || !o || !op || !om || !x) {
    tap_ok(0, "%s: allocation", name);
    return 0;
  }
  for (int k = 0; k < 200; k++) {
    mbd_data_default_params(mr, d);
    for (int c = 0; c < mr->nc; c++) d->active[c] = (unsigned char)(r->mask >> c & 1);
    for (int i = 0; i < nq; i++) {
      d->q[i] = 0.5 * urand();
      d->qd[i] = 2.0 * urand();
    }
    for (int a = 0; a < mr->n_anchor; a++) d->anchor[a] = 0.3 * urand();
    for (int c = 0; c < mr->nc; c++) d->floor[c] = 0.02 * urand();
    if (mbd_forward_reduced(mr, d, r)) {
      n_skip++;
      continue;
    }
    mbd_reduced_complete(mr, d, r);
    /* the full equations at the same (consistent) state */
    memcpy(f->in, d->in, (size_t)mf->nin * sizeof(double));
    memcpy(f->active, d->active, (size_t)mf->nc);
    f->t = 0.0;
    if (mbd_forward(mf, f, &err) != MBD_OK) {
      n_skip++;
      continue;
    }
    /* the reduced forward once more at the completed state (it must not
     * read the dependent coordinates: the same bits) */
    double qdd0[64], lam0[64];
    memcpy(qdd0, d->qdd, (size_t)nq * sizeof(double));
    memcpy(lam0, d->lambda, (size_t)mr->ncomp * sizeof(double));
    mbd_forward_reduced(mr, d, r);
    double sq = 0.0, sl = 0.0;
    for (int i = 0; i < nq; i++) sq = fmax(sq, fabs(f->qdd[i]));
    for (int a = 0; a < nd; a++) sl = fmax(sl, fabs(f->lambda[r->rows[a]]));
    for (int i = 0; i < nq; i++) {
      w_qdd = fmax(w_qdd, rel(d->qdd[i], f->qdd[i], sq));
      if (d->qdd[i] != qdd0[i]) w_qdd = INFINITY;
    }
    for (int j = 0; j < mr->ncomp; j++) {
      w_lam = fmax(w_lam, rel(d->lambda[j], f->lambda[j], sl));
      if (d->lambda[j] != lam0[j]) w_lam = INFINITY;
    }
    /* the constraints hold: g_R = 0 and D_R q̇ = 0; the tape's g and D (of
     * every component) are tape_pos's at the completed state */
    mbd_positions(mf, f);
    for (int i = 0; i < mf->ncomp * (nq + 1); i++)
      w_pos = fmax(w_pos, rel(d->red[r->pos + i], f->pos[i], fabs(f->pos[i])));
    for (int a = 0; a < nd; a++) {
      int row = r->rows[a];
      double v = 0.0, sv = 0.0;
      for (int j = 0; j < nq; j++) {
        v += f->pos[mf->ncomp + (size_t)row * nq + j] * f->qd[j];
        sv = fmax(sv, fabs(f->pos[mf->ncomp + (size_t)row * nq + j] * f->qd[j]));
      }
      w_g = fmax(w_g, fmax(fabs(f->pos[row]), rel(v, 0.0, sv)));
    }
    /* the stage tape: q̈_I the run tape's bits */
    if (mbd_forward_reduced_stage(mr, d, r)) w_stage = INFINITY;
    for (int i = 0; i < nq; i++)
      if (memcmp(&d->qdd[i], &qdd0[i], sizeof(double)) != 0) w_stage = INFINITY;
    /* T_D and c_D against central differences of G and Ġ */
    red_eval(r, d->in, o, d);
    kappa = fmax(kappa, pivot_ratio(ni, o + r->Mr));
    const double h = 1e-6;
    for (int k2 = 0; k2 < ni; k2++) {
      int j = r->qi[k2];
      memcpy(x, d->in, (size_t)mr->nin * sizeof(double));
      x[j] = d->in[j] + h;
      red_eval(r, x, op, d);
      x[j] = d->in[j] - h;
      red_eval(r, x, om, d);
      for (int a = 0; a < nd; a++)
        w_TD = fmax(w_TD, rel((op[r->cG + a] - om[r->cG + a]) / (2 * h), o[r->TD + a * ni + k2],
                              fabs(o[r->TD + a * ni + k2])));
    }
    memcpy(x, d->in, (size_t)mr->nin * sizeof(double));
    for (int k2 = 0; k2 < ni; k2++) x[r->qi[k2]] = d->in[r->qi[k2]] + h * d->qd[r->qi[k2]];
    red_eval(r, x, op, d);
    for (int k2 = 0; k2 < ni; k2++) x[r->qi[k2]] = d->in[r->qi[k2]] - h * d->qd[r->qi[k2]];
    red_eval(r, x, om, d);
    for (int a = 0; a < nd; a++) {
      double gd = 0.0, sg = 0.0;
      for (int k2 = 0; k2 < ni; k2++) {
        gd += o[r->TD + a * ni + k2] * d->qd[r->qi[k2]];
        sg = fmax(sg, fabs(o[r->TD + a * ni + k2] * d->qd[r->qi[k2]]));
      }
      w_Gd = fmax(w_Gd, rel(o[r->cGd + a], gd, sg));
      w_cD = fmax(w_cD, rel((op[r->cGd + a] - om[r->cGd + a]) / (2 * h), o[r->cD + a], fabs(o[r->cD + a])));
    }
    n_ok++;
  }
  /* a state that is not finite is left to the general path (which names it) */
  {
    int k0 = r->qi[0];
    double keep = d->q[k0];
    d->q[k0] = NAN;
    tap_ok(mbd_forward_reduced(mr, d, r) == 1, "%s mode %u: a NaN coordinate goes to the general path", name,
           r->mask);
    tap_ok(mbd_forward_reduced_stage(mr, d, r) == 1, "%s mode %u: and so it does at a stage", name, r->mask);
    d->q[k0] = keep;
  }
  tap_ok(n_ok >= 150, "%s mode %u: %d random consistent states (%d skipped)", name, r->mask, n_ok, n_skip);
  /* both solves lose about κ ε: the tolerance is 1e-12 up to κ = 1e4
   * (every model but the simplest walker, whose foot mass ratio 1e-6 makes
   * κ ~ 1e6: both paths then differ by about κ ε = 1e-10), κ·1e-15 beyond */
  double tol = kappa <= 1e4 ? 1e-12 : 1e-15 * kappa;
  tap_ok(w_qdd <= tol, "%s mode %u: q̈ reduced = full to %.2e (%.0e; M_r pivot ratio %.1e)", name, r->mask,
         w_qdd, tol, kappa);
  tap_ok(w_stage == 0.0, "%s mode %u: the stage tape's q̈_I = the run tape's, bit for bit", name, r->mask);
  tap_ok(w_lam <= tol, "%s mode %u: λ reduced = full to %.2e (%.0e)", name, r->mask, w_lam, tol);
  tap_ok(w_g <= 1e-13, "%s mode %u: the completed state is on the constraints (%.2e)", name, r->mask, w_g);
  tap_ok(w_pos <= 1e-13, "%s mode %u: g and D at q(q_I) = mbd_positions (%.2e)", name, r->mask, w_pos);
  tap_ok(w_TD <= 1e-7, "%s mode %u: T_D = dG/dq_I, central differences %.2e (1e-7)", name, r->mask, w_TD);
  tap_ok(w_Gd <= 1e-14, "%s mode %u: Ġ = T_D q̇_I (%.2e)", name, r->mask, w_Gd);
  tap_ok(w_cD <= 1e-7, "%s mode %u: c_D = d(Ġ)/dq_I q̇_I, central differences %.2e (1e-7)", name, r->mask,
         w_cD);
  mbd_data_free(d);
  mbd_data_free(f);
  free(o);
  free(op);
  free(om);
  free(x);
  return n_ok;
}

/* Step maps, heel-strike times, fixed points and eigenvalues, reduced
 * against full, from the model's own section point. */
static void check_gait(const char *name, const mbd_model *mr, const mbd_model *mf)
{
  static const struct {
    int method;
    double tol, agree;
    const char *what;
  } run[] = {{MBD_INTEG_RK4, 0.0, 1e-9, "RK4 dt=1e-3"},
             {MBD_INTEG_DOPRI5, 1e-8, 1e-7, "dopri 1e-8"},
             {MBD_INTEG_DOPRI5, 1e-12, 1e-9, "dopri 1e-12"}};
  for (size_t k = 0; k < sizeof run / sizeof run[0]; k++) {
    mbd_gait_opts o;
    mbd_err err = {0};
    mbd_gait_opts_default(&o);
    o.sim.method = run[k].method;
    if (run[k].tol > 0.0) o.sim.rtol = o.sim.atol = run[k].tol;
    mbd_gait *gr = mbd_gait_alloc(mr, &o, &err), *gf = mbd_gait_alloc(mf, &o, &err);
    if (!tap_ok(gr && gf, "%s %s: gait (%s)", name, run[k].what, err.msg)) {
      mbd_gait_free(gr);
      mbd_gait_free(gf);
      continue;
    }
    int nv = mbd_gait_nv(gf);
    double v[16], sr[16], sf[16], w = 0.0;
    mbd_step_info ir, inf;
    double v2[16];
    int rv = mbd_gait_initial_v(gr, v2, &err), rvf = mbd_gait_initial_v(gf, v, &err);
    if (rv != MBD_OK || rvf != MBD_OK) {   /* hf-shortleg: the section cannot be completed */
      tap_ok(rv == rvf, "%s %s: the section point refused alike (%d / %d: %s)", name, run[k].what, rv, rvf,
             err.msg);
      mbd_gait_free(gr);
      mbd_gait_free(gf);
      continue;
    }
    int ok = 1;
    /* the section point and two perturbations of it */
    for (int p = 0; ok && p < 3; p++) {
      double vp[16];
      for (int i = 0; i < nv; i++) vp[i] = v[i] * (1.0 + (p ? 0.01 * urand() : 0.0));
      int rr = mbd_gait_map(gr, vp, sr, &ir, &err), rf = mbd_gait_map(gf, vp, sf, &inf, &err);
      ok = rr == rf && (rr != MBD_OK || ir.outcome == inf.outcome);   /* the same error, or outcome */
      if (!ok) tap_diag("%s: map %d: rc %d / %d, outcome %d / %d: %s", name, p, rr, rf, ir.outcome, inf.outcome, err.msg);
      if (ok && rr == MBD_OK && inf.outcome == MBD_OUT_COMPLETED) {
        for (int i = 0; i < nv; i++) w = fmax(w, rel(sr[i], sf[i], fabs(sf[i])));
        w = fmax(w, rel(ir.period, inf.period, inf.period));
      }
    }
    tap_ok(ok && w <= run[k].agree, "%s %s: step maps and heel-strike times agree to %.2e (%.0e)", name,
           run[k].what, w, run[k].agree);
    if (k == 2 && ok) {
      mbd_fp_result fr, ff;
      double vr[16], vf[16];
      memcpy(vr, v, sizeof vr);
      memcpy(vf, v, sizeof vf);
      int okr = mbd_gait_fixedpoint(gr, vr, &fr, NULL, NULL, &err) == MBD_OK;
      int okf = mbd_gait_fixedpoint(gf, vf, &ff, NULL, NULL, &err) == MBD_OK;
      double wv = 0.0, we = 0.0;
      if (okr && okf) {
        for (int i = 0; i < nv; i++) wv = fmax(wv, rel(vr[i], vf[i], fabs(vf[i])));
        for (int i = 0; i < nv; i++) {
          /* the same order: dgeev of two nearby matrices */
          we = fmax(we, fabs(fr.re[i] - ff.re[i]));
          we = fmax(we, fabs(fr.im[i] - ff.im[i]));
        }
      }
      tap_ok(okr && okf && fr.converged == ff.converged, "%s: fixed points found alike (%s)", name, err.msg);
      tap_ok(okr && okf && wv <= 1e-9, "%s: fixed points agree to %.2e (1e-9)", name, wv);
      tap_ok(okr && okf && we <= 1e-7, "%s: eigenvalues agree to %.2e (1e-7)", name, we);
    }
    mbd_gait_free(gr);
    mbd_gait_free(gf);
  }
}

/* Two steps from the model's initial state: with mbd_sim_set_reduced(s, 0)
 * the model with reduced equations runs the full equations, the same bits
 * as the model without them; with them, the same steps to the integration
 * error. */
static void check_sim_switch(const char *name, const mbd_model *mr, const mbd_model *mf)
{
  mbd_err err = {0};
  mbd_sim_opts so;
  mbd_sim_opts_default(&so);
  double qf[2][64];
  int ok = 1;
  {
    /* a model whose initial state is refused (hf-shortleg, th-stop-violated) */
    mbd_data *a = mbd_data_alloc(mf, &err), *b = mbd_data_alloc(mr, &err);
    int ra = a ? mbd_initial_state(mf, a, &err) : -1, rb = b ? mbd_initial_state(mr, b, &err) : -1;
    mbd_data_free(a);
    mbd_data_free(b);
    if (ra != MBD_OK || rb != MBD_OK) {
      tap_ok(ra == rb, "%s: the initial state refused alike (%d / %d)", name, ra, rb);
      return;
    }
  }
  for (int k = 0; k < 3 && ok; k++) {
    const mbd_model *m = k == 0 ? mf : mr;
    mbd_sim *s = mbd_sim_alloc(m, &so, &err);
    mbd_data *d = mbd_data_alloc(m, &err);
    mbd_sim_result res;
    ok = s && d && mbd_initial_state(m, d, &err) == MBD_OK;
    if (ok && k == 1) mbd_sim_set_reduced(s, 0);
    ok = ok && mbd_sim_run(s, d, 2, INFINITY, &res, &err) == MBD_OK && res.outcome == MBD_OUT_COMPLETED;
    if (ok && k < 2) memcpy(qf[k], d->in, 2 * (size_t)m->nq * sizeof(double));
    if (ok && k == 1)
      tap_ok(memcmp(qf[0], qf[1], 2 * (size_t)m->nq * sizeof(double)) == 0,
             "%s: mbd_sim_set_reduced(s, 0): two steps the same bits as with MBD_REDUCE=0", name);
    if (ok && k == 2) {
      double w = 0.0;
      for (int i = 0; i < 2 * m->nq; i++) w = fmax(w, rel(d->in[i], qf[0][i], fabs(qf[0][i])));
      tap_ok(w <= 1e-9, "%s: with the reduced equations the same two steps (RK4) to %.2e (1e-9)", name, w);
    }
    mbd_sim_free(s);
    mbd_data_free(d);
  }
  if (!ok) tap_ok(0, "%s: two steps from the initial state (%s)", name, err.msg);
}

/* Central differences of the map, Richardson-extrapolated over h0, h0/2,
 * h0/4 (as tests/test_exact) */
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

/* The exact Jacobian of the reduced map (mr) at its fixed point: S(v) bit
 * for bit mbd_gait_map's, J against Richardson differences of the reduced
 * map (h0 as tests/test_exact: the simplest walker's ill-conditioned M̄
 * needs a larger step), and against the full equations' exact J (mf): they
 * differ as the differences of the two maps do. */
static void check_exact(const char *name, const mbd_model *mr, const mbd_model *mf, int steps, double h0,
                        int dopri)
{
  mbd_err err = {0};
  mbd_gait_opts o;
  mbd_gait_opts_default(&o);
  o.map_steps = steps;
  if (dopri) o.sim.method = MBD_INTEG_DOPRI5, o.sim.rtol = o.sim.atol = 1e-12;
  const char *what = dopri ? "dopri 1e-12" : "RK4 dt=1e-3";
  mbd_gait *g = mbd_gait_alloc(mr, &o, &err);
  mbd_gait_exact *x = mbd_gait_exact_alloc(mr, &o, &err), *xf = mbd_gait_exact_alloc(mf, &o, &err);
  double v[MBD_GAIT_MAX_NV], sv[MBD_GAIT_MAX_NV], s0[MBD_GAIT_MAX_NV], sf[MBD_GAIT_MAX_NV];
  double J[256], Jr[256], Jf[256];
  mbd_fp_result res;
  mbd_step_info info;
  int n = g ? mbd_gait_nv(g) : 0;
  o.jac = MBD_JAC_CENTRAL;   /* the fixed point by differences: nothing of the tangents in it */
  mbd_gait *gd = g ? mbd_gait_alloc(mr, &o, &err) : NULL;
  int ok = g && gd && x && xf && mbd_gait_initial_v(gd, v, &err) == MBD_OK &&
           mbd_gait_fixedpoint(gd, v, &res, NULL, NULL, &err) == MBD_OK && res.converged;
  if (!tap_ok(ok, "%s %s: the reduced gait is found (%d-step map, central differences)", name, what, steps)) {
    tap_diag("%s", err.msg);
    goto out;
  }
  ok = mbd_gait_exact_jacobian(x, v, sv, J, &info, &err) == MBD_OK;
  if (!tap_ok(ok, "%s %s: exact Jacobian through the reduced equations", name, what)) {
    tap_diag("%s", err.msg);
    goto out;
  }
  ok = mbd_gait_map(g, v, s0, &info, &err) == MBD_OK && info.outcome == MBD_OUT_COMPLETED;
  tap_ok(ok && memcmp(s0, sv, (size_t)n * sizeof(double)) == 0,
         "%s %s: S(v) of the exact Jacobian = the reduced mbd_gait_map bit for bit", name, what);
  double dr = INFINITY, df = INFINITY, big = 0.0, wdr = 0.0, wdf = 0.0;
  if (jac_richardson(g, v, h0, Jr) == 0) {
    for (int i = 0; i < n * n; i++) {
      big = fmax(big, fabs(Jr[i]));
      wdr = fmax(wdr, fabs(J[i] - Jr[i]));
    }
    dr = wdr / big;
  }
  tap_ok(dr <= 1e-8, "%s %s: exact J = Richardson central differences of the reduced map (h = %g): %.2e "
         "relative (1e-8)", name, what, h0, dr);
  if (mbd_gait_exact_jacobian(xf, v, sf, Jf, &info, &err) == MBD_OK) {
    for (int i = 0; i < n * n; i++) wdf = fmax(wdf, fabs(J[i] - Jf[i]));
    df = wdf / big;
  }
  /* the two maps are different computations (RK4's error on 4 states or
   * 8): their derivatives differ by the derivative of the integration
   * error, which the differences of the two maps show alike */
  mbd_gait *gf = mbd_gait_alloc(mf, &o, &err);
  double Jrf[256], dd = INFINITY, wdd = 0.0;
  if (gf && jac_richardson(gf, v, h0, Jrf) == 0) {
    for (int i = 0; i < n * n; i++) wdd = fmax(wdd, fabs(Jr[i] - Jrf[i]));
    dd = wdd / big;
  }
  mbd_gait_free(gf);
  tap_ok(df <= 1e-6 && fabs(df - dd) <= 1e-8, "%s %s: exact J reduced - full equations' %.2e relative "
         "(1e-6); their Richardson differences differ alike: %.2e", name, what, df, dd);
out:
  mbd_gait_exact_free(x);
  mbd_gait_exact_free(xf);
  mbd_gait_free(gd);
  mbd_gait_free(g);
}

static int model_file(const char *n)
{
  size_t len = strlen(n);
  return len > 4 && strcmp(n + len - 4, ".xml") == 0 && strncmp(n, "bad-", 4) != 0;
}

int main(void)
{
  static const char *const dirs[] = {"models", "tests/models"};
  int n_models = 0, n_reduced = 0;
  for (size_t k = 0; k < 2; k++) {
    char dpath[4096];
    snprintf(dpath, sizeof dpath, "%s/%s", MBD_SRCDIR, dirs[k]);
    DIR *dir = opendir(dpath);
    if (!tap_ok(dir != NULL, "open %s", dpath)) continue;
    struct dirent *e;
    char *names[256];
    int nn = 0;
    while ((e = readdir(dir)) && nn < 256)
      if (model_file(e->d_name)) names[nn++] = strdup(e->d_name);
    closedir(dir);
    for (int a = 1; a < nn; a++)   /* sorted: the same order on every system */
      for (int b = a; b > 0 && strcmp(names[b - 1], names[b]) > 0; b--) {
        char *t = names[b];
        names[b] = names[b - 1];
        names[b - 1] = t;
      }
    for (int i = 0; i < nn; i++) {
      char path[8192], name[512];
      snprintf(path, sizeof path, "%s/%s", dpath, names[i]);
      snprintf(name, sizeof name, "%s/%s", dirs[k], names[i]);
      mbd_model *mf = load(path, 0), *mr = load(path, 1);
      if (!mf || !mr) {
        tap_ok(!mf && !mr, "%s: loads alike with MBD_REDUCE=1 and 0", name);
        mbd_model_free(mf);
        mbd_model_free(mr);
        free(names[i]);
        continue;
      }
      n_models++;
      if (mf->n_red != 0) tap_ok(0, "%s: no reduced equations with MBD_REDUCE=0", name);
      if (mr->n_red > 0) {
        n_reduced++;
        char modes[512] = "";
        size_t at = 0;
        for (int j = 0; j < mr->n_red; j++)
          at += (size_t)snprintf(modes + at, sizeof modes - at, " %u(nI %d, %zu instr)", mr->red[j].mask,
                                 mr->red[j].ni, mbd_tape_n_instr(mr->red[j].tape));
        tap_diag("%s: %d reduced modes:%s; the dynamics tape %zu instructions", name, mr->n_red, modes,
                 mbd_tape_n_instr(mr->tape_dyn));
        for (int j = 0; j < mr->n_red; j++) check_mode(name, mr, mf, &mr->red[j]);
        const mbd_reduced *r0 = NULL;
        for (int j = 0; j < mr->n_red; j++) {
          unsigned mask = 0;
          for (int c = 0; c < mr->nc; c++) mask |= (unsigned)(mr->init_active[c] != 0) << c;
          if (mr->red[j].mask == mask) r0 = &mr->red[j];
        }
        if (mr->section.present && r0 && mr->n_mu == 0) {
          check_gait(name, mr, mf);
          check_sim_switch(name, mr, mf);
        }
        /* the walkers of tests/test_exact, with its steps and h0 */
        static const struct {
          const char *name;
          int steps;
          double h0;
          int dopri;
        } ex[] = {{"models/compass.xml", 1, 1e-4, 0},     {"models/simplest.xml", 1, 8e-4, 0},
                  {"models/goswami.xml", 1, 1e-4, 0},     {"models/roundfoot-hipmass.xml", 1, 1e-4, 0},
                  {"models/hipspring.xml", 1, 1e-4, 0},   {"models/asymmetric.xml", 2, 1e-4, 0},
                  {"models/compass.xml", 1, 1e-3, 1},     {"models/asymmetric.xml", 2, 1e-3, 1}};
        for (size_t j = 0; j < sizeof ex / sizeof ex[0]; j++)
          if (strcmp(name, ex[j].name) == 0) check_exact(name, mr, mf, ex[j].steps, ex[j].h0, ex[j].dopri);
      }
      mbd_model_free(mf);
      mbd_model_free(mr);
      free(names[i]);
    }
  }
  /* the switch: unset is on (the default), any value but 0 or 1 refused by
   * name rather than read as either */
  {
    char path[4096];
    mbd_err err = {0};
    snprintf(path, sizeof path, "%s/models/compass.xml", MBD_SRCDIR);
    unsetenv("MBD_REDUCE");
    mbd_model *m = mbd_model_load(path, 0, NULL, &err);
    tap_ok(m && m->n_red == 2, "models/compass.xml: $MBD_REDUCE unset: the reduced equations (%d modes)",
           m ? m->n_red : -1);
    mbd_model_free(m);
    setenv("MBD_REDUCE", "yes", 1);
    m = mbd_model_load(path, 0, NULL, &err);
    unsetenv("MBD_REDUCE");
    tap_ok(!m && err.code == MBD_EINVAL && strstr(err.msg, "MBD_REDUCE='yes'"),
           "models/compass.xml: $MBD_REDUCE=yes refused: %s", m ? "(loaded)" : err.msg);
    mbd_model_free(m);
  }
  tap_diag("%d models, %d with reduced modes", n_models, n_reduced);
  tap_ok(n_reduced >= 1, "at least the compass walker has reduced modes (%d models)", n_reduced);
  return tap_done();
}
