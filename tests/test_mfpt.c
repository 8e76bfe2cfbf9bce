/* tests/test_mfpt.c — stochastic terrain (issue 18, libmbd/gait/mfpt.h):
 * the counter-based normal heights (a pure function; mean, variance, tail),
 * the equal-probability height slices (closed forms for K = 1, 2, their
 * variance approaching σ²), the principal axes of a mesh against a known
 * covariance, and on the rimless wheel: Monte Carlo independent of the
 * thread count (every walker's T), the censored estimate against its
 * definition, the chain independent of the thread count, the Monte Carlo
 * (with its kept states) and the chain distributed over 2 and 3 parts
 * (mbd_mfpt_dist, as over MPI ranks) equal to the undistributed run, both
 * with the chain's fall boundary spread and mapped, and the errors for bad
 * arguments; on the compass walker the chain (boundary maps, clamped) within
 * 3 standard errors of 2000 Monte Carlo walkers at sigma = 2 mm. */
#include <math.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/gait/basin.h"
#include "libmbd/gait/mfpt.h"
#include "libmbd/mbd.h"
#include "tests/tap.h"

static mbd_model *load(const char *name)
{
  char path[4096];
  mbd_err err;
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/models/%s.xml", src ? src : MBD_SRCDIR, name);
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  if (!m) tap_diag("load %s: %s", name, err.msg);
  return m;
}

/* The parts of a distributed run one after another, no MPI: in every pass
 * each part leaves its own items of every exchange (by the exchange's
 * number) in the store, from pass 1 on it takes the others' items from it
 * (pass 0's).  A run with n exchanges one after another, each needing the
 * one before, is right everywhere in pass n. */
enum { FAKE_CALLS = 16 };
typedef struct fake_net {
  int part, parts, pass, call;
  char *store[FAKE_CALLS];
  size_t size[FAKE_CALLS];
} fake_net;

static int fake_share(void *ctx, void *items, size_t isz, long n, long group)
{
  fake_net *f = ctx;
  if (!items || f->call >= FAKE_CALLS) return -1;
  int c = f->call++;
  size_t bytes = (size_t)n * isz;
  if (!f->store[c]) {
    if (!(f->store[c] = calloc(bytes + 1, 1))) return -1;
    f->size[c] = bytes;
  }
  if (f->size[c] != bytes) return -1;
  for (long k = 0; k < n; k++) {
    int own = (int)(k / group % f->parts) == f->part;
    char *it = (char *)items + (size_t)k * isz, *st = f->store[c] + (size_t)k * isz;
    if (own) memcpy(st, it, isz);
    else if (f->pass >= 1) memcpy(it, st, isz);
  }
  return 0;
}

static void fake_free(fake_net *f)
{
  for (int c = 0; c < FAKE_CALLS; c++) free(f->store[c]);
  memset(f, 0, sizeof *f);
}

static int mc_same(const mbd_mfpt_mc_result *a, const mbd_mfpt_mc_result *b, int nv)
{
  return a->complete && b->complete && a->walkers == b->walkers && a->fallen == b->fallen &&
         a->censored == b->censored && a->maps == b->maps && a->n_states == b->n_states && a->mean == b->mean &&
         a->stderr_ == b->stderr_ && a->lower == b->lower && a->sd == b->sd && a->t_min == b->t_min &&
         a->t_max == b->t_max && memcmp(a->vmean, b->vmean, sizeof a->vmean) == 0 &&
         memcmp(a->vcov, b->vcov, sizeof a->vcov) == 0 && !a->states == !b->states &&
         (!a->states || memcmp(a->states, b->states, (size_t)a->n_states * nv * sizeof(double)) == 0);
}

static void test_normal(void)
{
  const long n = 200000;
  double s = 0.0, s2 = 0.0;
  long tail = 0;
  for (long i = 0; i < n; i++) {
    double z = mbd_mfpt_normal(1, (uint64_t)(i / 100), (uint64_t)(i % 100));
    s += z;
    s2 += z * z;
    if (fabs(z) > 1.959963984540054) tail++;
  }
  double mean = s / n, var = s2 / n - mean * mean, ft = (double)tail / n;
  tap_ok(fabs(mean) < 0.01, "normal heights: mean %.5f (200000 draws, |mean| < 0.01 = 4.5 standard errors)", mean);
  tap_ok(fabs(var - 1.0) < 0.015, "normal heights: variance %.5f", var);
  tap_ok(fabs(ft - 0.05) < 0.0025, "normal heights: P(|z| > 1.96) = %.5f (0.05)", ft);
  tap_ok(mbd_mfpt_normal(42, 7, 3) == mbd_mfpt_normal(42, 7, 3), "normal heights: a pure function of (seed, walker, step)");
  tap_ok(mbd_mfpt_normal(42, 7, 3) != mbd_mfpt_normal(43, 7, 3) && mbd_mfpt_normal(42, 7, 3) != mbd_mfpt_normal(42, 8, 3) &&
             mbd_mfpt_normal(42, 7, 3) != mbd_mfpt_normal(42, 7, 4),
         "normal heights: another seed, walker or step, another height");
}

static void test_heights(void)
{
  double h[1000];
  mbd_mfpt_heights(0.01, 1, h);
  tap_ok(h[0] == 0.0, "1 slice: the mean, 0");
  mbd_mfpt_heights(0.01, 2, h);
  tap_near(h[1], 0.01 * sqrt(2.0 / M_PI), 1e-14, "2 slices: the half-normal mean sigma sqrt(2/pi)");
  tap_ok(h[0] == -h[1], "2 slices: symmetric");
  for (int K = 5; K <= 1000; K *= 200) {
    mbd_mfpt_heights(0.02, K, h);
    double s = 0.0, s2 = 0.0;
    int inc = 1;
    for (int j = 0; j < K; j++) {
      s += h[j];
      s2 += h[j] * h[j] / K;
      if (j && !(h[j] > h[j - 1])) inc = 0;
    }
    tap_ok(inc && fabs(s) < 1e-12, "%d slices: increasing, sum 0 (%.3g)", K, s);
    tap_ok(s2 < 0.02 * 0.02 && s2 > (K == 5 ? 0.85 : 0.995) * 0.02 * 0.02,
           "%d slices: their variance %.6g below sigma^2 = 4e-4 (conditional means) and near it", K, s2);
  }
  /* K = 4: the slices' edges are the quartiles; the outer slice's mean is
   * phi(z_0.75) / 0.25 sigma */
  mbd_mfpt_heights(1.0, 4, h);
  tap_near(h[3], 4.0 * exp(-0.5 * 0.6744897501960817 * 0.6744897501960817) / sqrt(2.0 * M_PI), 1e-12,
           "4 slices: the outer slice's conditional mean 4 phi(0.67449)");
}

static void test_pca(void)
{
  /* states along a known ellipse: axis (cos a, sin a) with sd 2, the other sd 0.5 */
  enum { N = 4000 };
  double a = 0.3, c = cos(a), s = sin(a);
  static double st[2 * N];
  mbd_mfpt_mc_result r;
  mbd_mfpt_mesh mh;
  mbd_err err;
  memset(&r, 0, sizeof r);
  double m0 = 0, m1 = 0, c00 = 0, c01 = 0, c11 = 0;
  for (int i = 0; i < N; i++) {
    double u = 2.0 * mbd_mfpt_normal(5, (uint64_t)i, 0), w = 0.5 * mbd_mfpt_normal(5, (uint64_t)i, 1);
    st[2 * i] = 1.0 + c * u - s * w;
    st[2 * i + 1] = -2.0 + s * u + c * w;
    m0 += st[2 * i] / N;
    m1 += st[2 * i + 1] / N;
  }
  for (int i = 0; i < N; i++) {
    double d0 = st[2 * i] - m0, d1 = st[2 * i + 1] - m1;
    c00 += d0 * d0 / N;
    c01 += d0 * d1 / N;
    c11 += d1 * d1 / N;
  }
  r.vmean[0] = m0;
  r.vmean[1] = m1;
  r.vcov[0] = c00;
  r.vcov[1] = r.vcov[2] = c01;
  r.vcov[3] = c11;
  r.states = st;
  r.n_states = N;
  int rc = mbd_mfpt_mesh_from_mc(&r, 2, 1, 0.0, 9, &mh, &err);
  tap_ok(rc == MBD_OK, "mesh from 4000 states: %s", rc ? err.msg : "ok");
  tap_ok(fabs(mh.U[0] * c + mh.U[1] * s) > 0.998 && mh.U[0] > 0,
         "mesh: the first axis (%.4f, %.4f) is the long one (%.4f, %.4f), its largest component positive", mh.U[0],
         mh.U[1], c, s);
  tap_ok(fabs(mh.U[0] * mh.U[2] + mh.U[1] * mh.U[3]) < 1e-12, "mesh: the axes are orthogonal");
  tap_ok(mh.z[0][8] - mh.z[0][0] > 3.0 * (mh.z[1][8] - mh.z[1][0]), "mesh: the long axis spans more (%.3g vs %.3g)",
         mh.z[0][8] - mh.z[0][0], mh.z[1][8] - mh.z[1][0]);
  int inc = 1;
  for (int j = 1; j < 9; j++) inc &= mh.z[0][j] > mh.z[0][j - 1] && mh.z[1][j] > mh.z[1][j - 1];
  tap_ok(inc, "mesh: vertices increasing");
  /* the middle vertices closer together than the outer ones (the quantiles) */
  tap_ok(mh.z[0][5] - mh.z[0][4] < mh.z[0][1] - mh.z[0][0], "mesh: finer in the core than in the tails");
  rc = mbd_mfpt_mesh_from_mc(&r, 2, 0, 3.0, 5, &mh, &err);
  tap_ok(rc == MBD_OK && mh.U[0] == 1.0 && mh.U[1] == 0.0 && fabs(mh.z[0][4] - 3.0 * sqrt(c00)) < 1e-12,
         "mesh --mesh axis --span 3: the section variables, 3 standard deviations");
  tap_ok(mbd_mfpt_mesh_from_mc(&r, 2, 1, 0.0, 1, &mh, &err) == MBD_EINVAL, "mesh: 1 vertex an axis is refused");
  tap_ok(mbd_mfpt_mesh_from_mc(&r, 7, 1, 0.0, 4, &mh, &err) == MBD_EINVAL, "mesh: 7 dimensions are refused");
}

/* the box over the visited states' 1 % ... 99 % quantiles: one far state
 * (as the compass walker's phi1 = 5.96 among states near 0.2 at 3 mm) does
 * not stretch it; meshes whose n - 1 doubles are nested */
static void test_mesh_box(void)
{
  enum { N = 1000 };
  static double st[N];
  mbd_mfpt_mc_result r;
  mbd_mfpt_mesh a, b, c9, c17;
  mbd_err err;
  memset(&r, 0, sizeof r);
  for (int i = 0; i < N; i++) st[i] = 0.2 + 0.02 * mbd_mfpt_normal(3, (uint64_t)i, 0);
  r.n_states = N;
  r.states = st;
  r.vmean[0] = 0.2;
  r.vcov[0] = 0.02 * 0.02;
  int rc = mbd_mfpt_mesh_from_mc(&r, 1, 0, 0.0, 12, &a, &err);
  st[N / 2] = 5.96;   /* one far state */
  rc |= mbd_mfpt_mesh_from_mc(&r, 1, 0, 0.0, 12, &b, &err);
  double wa = a.z[0][11] - a.z[0][0], wb = b.z[0][11] - b.z[0][0], dmax = 0.0;
  for (int j = 0; j < 12; j++) dmax = fmax(dmax, fabs(b.z[0][j] - a.z[0][j]));
  tap_ok(rc == MBD_OK && wa > 4 * 0.02 && wa < 6 * 0.02 && fabs(wb - wa) < 0.05 * wa && dmax < 0.02 * wa,
         "mesh: the box spans the 1 %% ... 99 %% quantiles widened by 5 %% each way (%.4g: 5.1 sd), one far state moves it by %.2g, "
         "no vertex by more than %.2g", wa, wb - wa, dmax);
  rc = mbd_mfpt_mesh_from_mc(&r, 1, 0, 0.0, 9, &c9, &err) | mbd_mfpt_mesh_from_mc(&r, 1, 0, 0.0, 17, &c17, &err);
  int nested = rc == MBD_OK;
  for (int j = 0; j < 9; j++) nested &= c9.z[0][j] == c17.z[0][2 * j];
  tap_ok(nested, "mesh: the 9 vertices are every other of the 17 (refinement nested)");
}

static void test_rimless(void)
{
  mbd_model *m = load("rimless");
  mbd_err err;
  if (!tap_ok(m != NULL, "load the rimless wheel")) return;
  mbd_gait_opts o;
  mbd_gait_opts_default(&o);
  mbd_gait *g = mbd_gait_alloc(m, &o, &err);
  double v[MBD_GAIT_MAX_NV];
  mbd_fp_result fp;
  mbd_gait_initial_v(g, v, &err);
  int rc = mbd_gait_fixedpoint(g, v, &fp, NULL, NULL, &err);
  tap_ok(rc == MBD_OK && fp.fixed, "rimless wheel: fixed point theta' = %.8f", v[0]);
  mbd_sim_opts so = o.sim;
  so.method = MBD_INTEG_DOPRI5;
  so.rtol = so.atol = 1e-9;
  o.sim = so;

  enum { W = 120 };
  int t1[W], t2[W];
  mbd_mfpt_mc_spec s = {0.03, W, 1000, 11, 1, 0, NULL};
  mbd_mfpt_mc_result r1, r2;
  rc = mbd_mfpt_mc(m, &o, NULL, v, &s, &r1, t1, NULL, NULL, NULL, &err);
  s.threads = 2;
  int rc2 = mbd_mfpt_mc(m, &o, NULL, v, &s, &r2, t2, NULL, NULL, NULL, &err);
  tap_ok(rc == MBD_OK && rc2 == MBD_OK && r1.complete, "Monte Carlo, 120 walkers: %s", rc ? err.msg : "ok");
  tap_ok(memcmp(t1, t2, sizeof t1) == 0 && r1.mean == r2.mean && r1.stderr_ == r2.stderr_ &&
             memcmp(r1.vcov, r2.vcov, sizeof r1.vcov) == 0,
         "Monte Carlo: every walker's T, the estimate and the visited states' covariance equal with 1 and 2 threads");
  double sum = 0.0;
  for (int i = 0; i < W; i++) sum += t1[i];
  tap_near(r1.mean, sum / W, 1e-15, "Monte Carlo: the mean of the walkers' T");
  tap_ok(r1.fallen == W && r1.censored == 0 && r1.t_min >= 2, "Monte Carlo: all fell (none at the first step: %d)",
         r1.t_min);
  /* censored at 3 steps: the geometric estimate by its definition */
  s.max_steps = 3;
  rc = mbd_mfpt_mc(m, &o, NULL, v, &s, &r2, t2, NULL, NULL, NULL, &err);
  double cs = 0.0;
  for (int i = 0; i < W; i++) cs += t1[i] < 3 ? t1[i] : 3;
  int same = 1;   /* a walk cut at 3 steps is the same walk: min(T, 3) */
  for (int i = 0; i < W; i++) same &= t2[i] == (t1[i] < 3 ? t1[i] : 3);
  tap_ok(rc == MBD_OK && same, "censored at 3 steps: every walk is the uncensored one cut at 3");
  tap_ok(r2.censored > 0 && r2.fallen + r2.censored == W, "censored at 3 steps: %ld censored, %ld fell", r2.censored,
         r2.fallen);
  tap_near(r2.lower, cs / W, 1e-15, "censored: the plain mean (a lower bound)");
  tap_near(r2.mean, cs / (double)r2.fallen, 1e-15, "censored: the geometric estimate, sum min(T, 3) / falls");
  tap_near(r2.stderr_, r2.mean / sqrt((double)r2.fallen), 1e-15, "censored: its standard error mean/sqrt(falls)");

  /* the chain, with 1 and 2 threads */
  s.max_steps = 100;
  s.keep = 1;
  s.walkers = 40;
  rc = mbd_mfpt_mc(m, &o, NULL, v, &s, &r2, NULL, NULL, NULL, NULL, &err);
  mbd_mfpt_mesh mh;
  rc |= mbd_mfpt_mesh_from_mc(&r2, 1, 1, 0.0, 16, &mh, &err);
  mbd_mfpt_mc_result_free(&r2);
  mbd_mfpt_chain_spec cs1 = {0.03, 6, 1, 1, 0, 0.0, NULL, MBD_MFPT_BOUNDARY_SPREAD}, cs2 = cs1, cb1;
  mbd_mfpt_chain_result c1, c2, cb;
  for (int bd = MBD_MFPT_BOUNDARY_SPREAD; bd <= MBD_MFPT_BOUNDARY_MAP; bd++) {
    const char *bn = bd == MBD_MFPT_BOUNDARY_MAP ? "boundary map" : "boundary spread";
    cs1.boundary = cs2.boundary = bd;
    cs2.threads = 2;
    int rcb = rc | mbd_mfpt_chain(m, &o, NULL, v, &mh, &cs1, &c1, NULL, NULL, NULL, &err);
    rcb |= mbd_mfpt_chain(m, &o, NULL, v, &mh, &cs2, &c2, NULL, NULL, NULL, &err);
    tap_ok(rcb == MBD_OK && c1.converged && c1.states == 96, "chain, %s: 16 vertices x 6 heights, converged: %s", bn,
           rcb ? err.msg : "ok");
    tap_ok(memcmp(&c1, &c2, sizeof c1) == 0, "chain, %s: the same result with 1 and 2 threads", bn);
    tap_ok(fabs(c1.fall_rate + c1.leave_rate - (1.0 - c1.lambda1)) <= 1e-9,
           "chain, %s: falls + exits per step = 1 - lambda1: %.17g vs %.17g", bn, c1.fall_rate + c1.leave_rate,
           1.0 - c1.lambda1);
    tap_ok(c1.mfpt_inf > 1.0 && c1.mfpt_vstar > 1.0 && fabs(c1.mfpt_vstar - r1.mean) < 4.0 * r1.stderr_,
           "chain, %s: from v* %.4f, Monte Carlo %.4f +- %.3f (within 4 standard errors)", bn, c1.mfpt_vstar, r1.mean,
           r1.stderr_);
    tap_ok(bd == MBD_MFPT_BOUNDARY_MAP ? c1.boundary_maps > 0 && c1.maps > 96 * 6 + c1.boundary_maps
                                       : c1.boundary_maps == 0 && c1.maps == 96 * 6 + 6,
           "chain, %s: %ld maps, %ld of them the boundary's", bn, c1.maps, c1.boundary_maps);
    if (bd == MBD_MFPT_BOUNDARY_SPREAD) cb = c1;
  }
  {   /* in one dimension the Kuhn simplex is the cell: the same weights */
    mbd_mfpt_chain_result cx;
    mh.simplex = 1;
    rc = mbd_mfpt_chain(m, &o, NULL, v, &mh, &cs1, &cx, NULL, NULL, NULL, &err);
    mh.simplex = 0;
    tap_ok(rc == MBD_OK && memcmp(&cx, &c1, sizeof cx) == 0,
           "chain, boundary map, simplex weights on one axis: the multilinear chain bit for bit");
  }
  cb1 = cs1;   /* the boundary's chain, for the distributed runs */
  cs1.boundary = MBD_MFPT_BOUNDARY_SPREAD;
  c1 = cb;

  /* distributed over 2 and 3 parts (3: a part without a block of walkers) */
  for (int parts = 2; parts <= 3; parts++) {
    fake_net f;
    mbd_mfpt_dist d = {0, parts, fake_share, &f};
    mbd_mfpt_mc_spec sd = {0.03, W, 1000, 11, 1, 0, &d}, sk = {0.03, 150, 100, 11, 1, 1, &d}, su = sk;
    mbd_mfpt_chain_spec cd = cs1;
    mbd_mfpt_mc_result rk, rp;
    mbd_mfpt_chain_result cp;
    int tp[W], ok_mc = 1, ok_keep = 1, ok_ch = 1, inc = 1;
    su.dist = NULL;
    cd.dist = &d;
    memset(&f, 0, sizeof f);
    f.parts = parts;
    for (f.pass = 0; f.pass < 2; f.pass++)
      for (d.part = f.part = 0; f.part < parts; d.part = ++f.part) {
        f.call = 0;
        memset(tp, 0xff, sizeof tp);
        rc = mbd_mfpt_mc(m, &o, NULL, v, &sd, &rp, tp, NULL, NULL, NULL, &err);
        if (f.pass == 0) inc &= rc == MBD_OK && !rp.complete;   /* the others' walkers not yet there */
        else ok_mc &= rc == MBD_OK && mc_same(&rp, &r1, 1) && memcmp(tp, t1, sizeof t1) == 0;
        mbd_mfpt_mc_result_free(&rp);
      }
    fake_free(&f);
    tap_ok(inc && ok_mc, "Monte Carlo over %d parts: every walker's T and the estimates equal the undistributed run",
           parts);
    rc = mbd_mfpt_mc(m, &o, NULL, v, &su, &rk, NULL, NULL, NULL, NULL, &err);
    f.parts = parts;
    for (f.pass = 0; f.pass < 2; f.pass++)
      for (d.part = f.part = 0; f.part < parts; d.part = ++f.part) {
        f.call = 0;
        int rc3 = mbd_mfpt_mc(m, &o, NULL, v, &sk, &rp, NULL, NULL, NULL, NULL, &err);
        if (f.pass == 1) ok_keep &= rc == MBD_OK && rc3 == MBD_OK && mc_same(&rp, &rk, 1);
        mbd_mfpt_mc_result_free(&rp);
      }
    fake_free(&f);
    mbd_mfpt_mc_result_free(&rk);
    tap_ok(ok_keep, "Monte Carlo over %d parts, 150 walkers: the kept states equal the undistributed run's", parts);
    f.parts = parts;
    for (f.pass = 0; f.pass < 2; f.pass++)
      for (d.part = f.part = 0; f.part < parts; d.part = ++f.part) {
        f.call = 0;
        rc = mbd_mfpt_chain(m, &o, NULL, v, &mh, &cd, &cp, NULL, NULL, NULL, &err);
        if (f.pass == 1) ok_ch &= rc == MBD_OK && memcmp(&cp, &c1, sizeof cp) == 0;
      }
    fake_free(&f);
    tap_ok(ok_ch, "chain over %d parts: lambda1, the MFPT from v* and the rates equal the undistributed run's", parts);
    /* the boundary's maps are a second exchange after the first: 3 passes */
    mbd_mfpt_chain_result cq;
    mbd_mfpt_chain(m, &o, NULL, v, &mh, &cb1, &cq, NULL, NULL, NULL, &err);
    cd = cb1;
    cd.dist = &d;
    ok_ch = 1;
    f.parts = parts;
    for (f.pass = 0; f.pass < 3; f.pass++)
      for (d.part = f.part = 0; f.part < parts; d.part = ++f.part) {
        f.call = 0;
        rc = mbd_mfpt_chain(m, &o, NULL, v, &mh, &cd, &cp, NULL, NULL, NULL, &err);
        if (f.pass == 2) ok_ch &= rc == MBD_OK && memcmp(&cp, &cq, sizeof cp) == 0;
        else ok_ch &= rc == MBD_OK;
      }
    fake_free(&f);
    tap_ok(ok_ch && cq.complete && cq.boundary_maps > 0,
           "chain, boundary map, over %d parts: the result equals the undistributed run's", parts);
  }
  /* a part that fails before the exchange makes the others fail too */
  {
    fake_net f;
    mbd_mfpt_dist d = {1, 2, fake_share, &f};
    mbd_mfpt_mc_spec sd = {0.03, W, 1000, 11, 1, 0, &d};
    mbd_mfpt_mc_result rp;
    memset(&f, 0, sizeof f);
    f.parts = 2;
    f.call = FAKE_CALLS;   /* the exchange fails */
    rc = mbd_mfpt_mc(m, &o, NULL, v, &sd, &rp, NULL, NULL, NULL, NULL, &err);
    tap_ok(rc == MBD_EIO && strstr(err.msg, "exchange"), "a failed exchange: MBD_EIO: %s", err.msg);
    d.part = 2;
    rc = mbd_mfpt_mc(m, &o, NULL, v, &sd, &rp, NULL, NULL, NULL, NULL, &err);
    tap_ok(rc == MBD_EINVAL && strstr(err.msg, "part 2 of 2"), "part 2 of 2 parts: MBD_EINVAL: %s", err.msg);
  }

  /* bad arguments */
  mbd_mfpt_mc_spec bad = {-0.01, 10, 10, 1, 1, 0, NULL};
  rc = mbd_mfpt_mc(m, &o, NULL, v, &bad, &r2, NULL, NULL, NULL, NULL, &err);
  tap_ok(rc == MBD_EINVAL && strstr(err.msg, "sigma -0.01"), "a negative sigma: MBD_EINVAL: %s", err.msg);
  bad.sigma = NAN;
  tap_ok(mbd_mfpt_mc(m, &o, NULL, v, &bad, &r2, NULL, NULL, NULL, NULL, &err) == MBD_EINVAL, "sigma NaN: MBD_EINVAL");
  bad.sigma = 0.01;
  bad.walkers = 0;
  tap_ok(mbd_mfpt_mc(m, &o, NULL, v, &bad, &r2, NULL, NULL, NULL, NULL, &err) == MBD_EINVAL, "0 walkers: MBD_EINVAL");
  cs1.sigma = 0.0;
  tap_ok(mbd_mfpt_chain(m, &o, NULL, v, &mh, &cs1, &c1, NULL, NULL, NULL, &err) == MBD_EINVAL,
         "the chain at sigma 0: MBD_EINVAL");
  cs1.sigma = 0.01;
  cs1.boundary = 5;
  tap_ok(mbd_mfpt_chain(m, &o, NULL, v, &mh, &cs1, &c1, NULL, NULL, NULL, &err) == MBD_EINVAL &&
             strstr(err.msg, "boundary 5"),
         "the chain with boundary 5: MBD_EINVAL: %s", err.msg);
  cs1.boundary = MBD_MFPT_BOUNDARY_MAP;
  mh.simplex = 2;
  tap_ok(mbd_mfpt_chain(m, &o, NULL, v, &mh, &cs1, &c1, NULL, NULL, NULL, &err) == MBD_EINVAL,
         "a mesh with weights 2: MBD_EINVAL: %s", err.msg);
  mh.simplex = 0;
  mh.z[0][3] = mh.z[0][2];
  tap_ok(mbd_mfpt_chain(m, &o, NULL, v, &mh, &cs1, &c1, NULL, NULL, NULL, &err) == MBD_EINVAL,
         "a mesh whose vertices do not increase: MBD_EINVAL");
  double vn[1] = {NAN};
  bad.walkers = 5;
  tap_ok(mbd_mfpt_mc(m, &o, NULL, vn, &bad, &r2, NULL, NULL, NULL, NULL, &err) == MBD_ENONFINITE,
         "a start that is not finite: MBD_ENONFINITE");
  mbd_gait_free(g);
  mbd_model_free(m);
}

/* the sanitizer build or MBD_TEST_LIGHT: the compass chain on a tiny mesh
 * (the code, not the agreement: that is 400 000 maps) */
static int light(void)
{
  const char *e = getenv("MBD_TEST_LIGHT");
#if defined(__SANITIZE_ADDRESS__)
  return 1;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
  return 1;
#endif
#endif
  return e && *e && strcmp(e, "0") != 0;
}

/* The paper's walker at sigma = 2 mm: the chain (the boundary's maps, points
 * outside the mesh clamped; 12^3 x 8, the pilot's mesh as mbd-run mfpt lays
 * it: about 320 000 maps, 40 s of one core) against Monte Carlo walkers of
 * another seed.  The bound is 3 standard errors of the walkers' mean; the
 * chain's own error at this mesh is measured in doc/tutorial.md. */
static void test_compass(void)
{
  mbd_model *m = load("compass");
  mbd_err err;
  if (!tap_ok(m != NULL, "load the compass walker")) return;
  mbd_gait_opts o;
  mbd_gait_opts_default(&o);
  mbd_gait *g = mbd_gait_alloc(m, &o, &err);
  double v[MBD_GAIT_MAX_NV];
  mbd_fp_result fp;
  mbd_gait_initial_v(g, v, &err);
  int rc = mbd_gait_fixedpoint(g, v, &fp, NULL, NULL, &err);
  tap_ok(rc == MBD_OK && fp.fixed, "compass walker: fixed point: %s", rc ? err.msg : "ok");
  mbd_basin_integrator_default(&o.sim, 1e-8);   /* the maps of mbd-run mfpt */
  mbd_mfpt_mc_spec ps = {0.002, 200, 100, 1, 0, 1, NULL}, ms = {0.002, 2000, 1000, 5, 0, 0, NULL};
  mbd_mfpt_mc_result pr, mr;
  mbd_mfpt_mesh mh;
  rc |= mbd_mfpt_mc(m, &o, NULL, v, &ps, &pr, NULL, NULL, NULL, NULL, &err);
  int lt = light(), cells = lt ? 4 : 12;
  rc |= mbd_mfpt_mesh_from_mc(&pr, 3, 0, 0.0, cells, &mh, &err);
  mbd_mfpt_mc_result_free(&pr);
  mh.clamp = 1;
  mbd_mfpt_chain_spec cs = {0.002, lt ? 3 : 8, 0, 1, 0, 0.0, NULL, MBD_MFPT_BOUNDARY_MAP};
  mbd_mfpt_chain_result c;
  rc |= mbd_mfpt_chain(m, &o, NULL, v, &mh, &cs, &c, NULL, NULL, NULL, &err);
  if (lt) ms.walkers = 64;
  rc |= mbd_mfpt_mc(m, &o, NULL, v, &ms, &mr, NULL, NULL, NULL, NULL, &err);
  tap_ok(rc == MBD_OK && c.converged && c.boundary_maps > 0 && mr.complete && mr.censored == 0,
         "compass, sigma 2 mm: both ran (%ld maps, %ld of them the boundary's): %s", c.maps, c.boundary_maps,
         rc ? err.msg : "ok");
  if (lt)
    tap_ok(1, "# SKIP sanitizer build or MBD_TEST_LIGHT: the chain on 4^3 x 3 only (%.4f steps)", c.mfpt_vstar);
  else
    tap_ok(fabs(c.mfpt_vstar - mr.mean) < 3.0 * mr.stderr_,
           "compass, sigma 2 mm: the chain (12^3 x 8, boundary map) %.4f, Monte Carlo (2000 walkers) %.4f +- %.3f "
           "(within 3 standard errors: %.2f)",
           c.mfpt_vstar, mr.mean, mr.stderr_, (c.mfpt_vstar - mr.mean) / mr.stderr_);
  tap_ok(c.leave_rate == 0.0 && c.left_frac == 0.0, "compass: with the points clamped onto the mesh none leave it");
  mbd_gait_free(g);
  mbd_model_free(m);
}

int main(void)
{
  test_normal();
  test_heights();
  test_pca();
  test_rimless();
  test_mesh_box();
  test_compass();
  return tap_done();
}
