/* tests/test_sweep.c — continuation along a parameter and bifurcations:
 * the simplest walker loses stability by period doubling as the slope grows
 * (Garcia et al. 1998: near gamma = 0.0151); the located flip must agree with
 * a brute-force scan done here, and the compass walker must stay stable and
 * bifurcation-free over the slopes of the paper's neighbourhood. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

static mbd_model *load(const char *name)
{
  char path[4096];
  mbd_err err;
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/models/%s", src ? src : MBD_SRCDIR, name);
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  if (!m) tap_diag("load %s: %s", name, err.msg);
  return m;
}

static double min_real_eig(const mbd_fp_result *r, int n)
{
  double lo = INFINITY;
  for (int i = 0; i < n; i++)
    if (r->im[i] == 0.0 && r->re[i] < lo) lo = r->re[i];
  return lo;
}

int main(void)
{
  mbd_err err;
  mbd_gait_opts o;
  enum { N = 12 };
  mbd_sweep_point pts[N];
  mbd_bifurcation bifs[8];
  int nb = 0;

  mbd_model *m = load("simplest.xml");
  if (!tap_ok(m != NULL, "simplest walker loads")) return tap_done();
  mbd_gait_opts_default(&o);
  o.sim.dt = 0.005;   /* units g = l = 1: a step lasts about 3.9 */
  mbd_gait *g = mbd_gait_alloc(m, &o, &err);
  int ip = mbd_model_find_p(m, "gamma");
  tap_ok(g && ip >= 0, "gait and parameter gamma");
  double v[3];
  tap_ok(mbd_gait_initial_v(g, v, &err) == MBD_OK, "the model's initial state");
  double saved = mbd_gait_data(g)->p[ip];
  int rc = mbd_gait_sweep(g, ip, 0.009, 0.02, N, v, pts, bifs, 8, &nb, NULL, NULL, &err);
  tap_ok(rc == MBD_OK, "sweep gamma 0.009 .. 0.02 in %d points", N);
  int all = 1;
  for (int i = 0; i < N; i++) all &= pts[i].ok;
  tap_ok(all, "a fixed point at every point (parameters are tape inputs: no recompilation)");
  tap_ok(mbd_gait_data(g)->p[ip] == saved, "the parameter is restored after the sweep");
  tap_ok(pts[0].stable && !pts[N - 1].stable, "stable at 0.009, unstable at 0.02");
  tap_ok(nb == 1 && bifs[0].kind == MBD_BIF_FLIP, "exactly one bifurcation, a flip (found %d%s%s)", nb,
         nb ? ": " : "", nb ? mbd_bif_name(bifs[0].kind) : "");
  if (nb >= 1) {
    double gf = bifs[0].param;
    tap_diag("flip located at gamma = %.10f", gf);
    tap_ok(fabs(gf - 0.0151) < 2e-4, "flip at gamma = %.6f, near Garcia et al.'s 0.0151", gf);
    /* brute force: march the fixed point in steps of 1e-4 between the two
     * sweep points that bracket the flip; the real eigenvalue passes -1
     * between the same two scan points that bracket the located value */
    int k = bifs[0].index;
    double a = pts[k - 1].param, b = pts[k].param, w[3], prev_g = a, prev_e = 0;
    memcpy(w, pts[k - 1].v, sizeof w);
    int found = 0;
    double cross_lo = NAN, cross_hi = NAN;
    for (double gg = a; gg <= b + 1e-12; gg += 1e-4) {
      mbd_fp_result r;
      mbd_gait_data(g)->p[ip] = gg;
      if (mbd_gait_fixedpoint(g, w, &r, NULL, NULL, &err) != MBD_OK) break;
      double e = min_real_eig(&r, 3);
      if (gg > a && (prev_e + 1.0) * (e + 1.0) < 0.0 && !found) {
        cross_lo = prev_g;
        cross_hi = gg;
        found = 1;
      }
      prev_g = gg;
      prev_e = e;
    }
    tap_ok(found && gf >= cross_lo - 1e-12 && gf <= cross_hi + 1e-12,
           "brute-force scan: lambda crosses -1 in [%.4f, %.4f], located %.6f", cross_lo, cross_hi, gf);
    /* at the located value an eigenvalue is -1 */
    mbd_fp_result r;
    mbd_gait_data(g)->p[ip] = gf;
    memcpy(w, bifs[0].v, sizeof w);
    rc = mbd_gait_fixedpoint(g, w, &r, NULL, NULL, &err);
    tap_ok(rc == MBD_OK && fabs(min_real_eig(&r, 3) + 1.0) < 1e-6,
           "at the flip the real eigenvalue is %.9f (-1)", rc == MBD_OK ? min_real_eig(&r, 3) : NAN);

    /* pseudo-arclength continuation over the same range: its points lie on
     * the natural continuation's branch, and it locates the same flip */
    {
      mbd_arc_opts ao;
      enum { NA = 40 };
      mbd_sweep_point pa[NA];
      mbd_bifurcation ba[4];
      int na = 0, nba = 0;
      mbd_arc_opts_default(&ao);
      ao.pmin = 0.009;
      ao.pmax = 0.02;
      ao.ds = 0.003;
      ao.max_points = NA;
      mbd_gait_data(g)->p[ip] = saved;
      memcpy(w, pts[0].v, sizeof w);
      rc = mbd_gait_arclength(g, ip, &ao, w, pa, &na, ba, 4, &nba, NULL, NULL, &err);
      tap_ok(rc == MBD_OK && na >= 5 && pa[na - 1].param > 0.02, "arclength: %d points from 0.009 past 0.02", na);
      double dmax = 0, dg = INFINITY;
      int all_ok = 1;
      for (int i = 1; i < na; i += 3) {
        mbd_fp_result rr;
        memcpy(w, pa[i].v, sizeof w);
        mbd_gait_data(g)->p[ip] = pa[i].param;
        /* Newton from the natural branch's neighbouring point */
        int kk = 0;
        while (kk < N - 1 && pts[kk + 1].param < pa[i].param) kk++;
        memcpy(w, pts[kk].v, sizeof w);
        if (mbd_gait_fixedpoint(g, w, &rr, NULL, NULL, &err) != MBD_OK || !rr.converged) {
          all_ok = 0;
          continue;
        }
        for (int j = 0; j < 3; j++) dmax = fmax(dmax, fabs(w[j] - pa[i].v[j]));
        if (pa[i].stable != rr.stable) all_ok = 0;
      }
      mbd_gait_data(g)->p[ip] = saved;
      tap_ok(all_ok && dmax < 1e-8, "arclength points are the natural branch's fixed points (max |dv| = %.2e)", dmax);
      if (nba >= 1) dg = fabs(ba[0].param - gf);
      tap_ok(nba == 1 && ba[0].kind == MBD_BIF_FLIP && dg < 1e-8,
             "arclength locates the same flip (|dgamma| = %.2e)", dg);
      tap_ok(mbd_gait_data(g)->p[ip] == saved, "arclength restores the parameter");
    }

    /* branch switching: the period-2 gait beyond the flip */
    {
      enum { N2 = 16 };
      mbd_sweep_point p2[N2];
      mbd_bifurcation b2[4];
      int n2 = 0, nb2 = 0;
      rc = mbd_gait_period2_branch(g, ip, &bifs[0], 0.0162, 0.009, N2, p2, &n2, b2, 4, &nb2, &err);
      tap_ok(rc == MBD_OK && n2 >= 4 && p2[n2 - 1].param >= 0.0162,
             "period-2 branch from the flip to 0.0162: %d points (%s)", n2, rc ? err.msg : "ok");
      if (n2 >= 4) {
        int ok2 = 1, conv = 1;
        double sep[N2];
        for (int i = 0; i < n2; i++) {
          mbd_step_info inf;
          double sv[3];
          ok2 &= p2[i].ok && p2[i].branch == 2 && p2[i].param > gf;
          mbd_gait_data(g)->p[ip] = p2[i].param;
          sep[i] = NAN;
          if (p2[i].ok && mbd_gait_map(g, p2[i].v, sv, &inf, &err) == MBD_OK)
            sep[i] = fabs(sv[0] - p2[i].v[0]) + fabs(sv[1] - p2[i].v[1]) + fabs(sv[2] - p2[i].v[2]);
          if (i > 0) conv &= sep[i] > sep[i - 1];
        }
        mbd_gait_data(g)->p[ip] = saved;
        tap_ok(ok2, "period-2 points are found, beyond the flip, on branch 2");
        tap_ok(p2[0].stable && p2[0].max_abs < 1.0,
               "just after the flip the two-step eigenvalues are inside the unit circle (%.4f at %.5f)",
               p2[0].max_abs, p2[0].param);
        tap_ok(sep[0] > 1e-5, "the orbit's two points differ: |S(v) - v| = %.3e at gamma = %.5f", sep[0],
               p2[0].param);
        tap_ok(conv, "they converge together towards the flip (|S(v)-v| %.3e .. %.3e)", sep[0], sep[n2 - 1]);
        /* pitchfork of S^2: the separation grows like sqrt(gamma - gamma_flip) */
        double r1 = sep[n2 - 1] / sep[0], r2 = sqrt((p2[n2 - 1].param - gf) / (p2[0].param - gf));
        tap_ok(fabs(r1 / r2 - 1.0) < 0.25, "separation ~ sqrt(gamma - flip): ratio %.3f vs %.3f", r1, r2);
      }
    }
  }
  mbd_gait_free(g);
  mbd_model_free(m);

  /* the compass walker: stable and no bifurcation for gamma in 0.005 .. 0.03 */
  m = load("compass.xml");
  mbd_gait_opts_default(&o);
  g = m ? mbd_gait_alloc(m, &o, &err) : NULL;
  ip = m ? mbd_model_find_p(m, "gamma") : -1;
  if (g && ip >= 0 && mbd_gait_initial_v(g, v, &err) == MBD_OK) {
    enum { NC = 6 };
    mbd_sweep_point pc[NC];
    rc = mbd_gait_sweep(g, ip, 0.005, 0.03, NC, v, pc, bifs, 8, &nb, NULL, NULL, &err);
    int st = rc == MBD_OK;
    for (int i = 0; i < NC; i++) st &= pc[i].ok && pc[i].stable;
    tap_ok(st && nb == 0, "compass: stable at every slope 0.005 .. 0.03, no bifurcation (%d)", nb);
    tap_ok(pc[1].ok && fabs(pc[1].v[0] - 0.2015) < 1e-4, "compass at gamma = 0.01 is Table 2's gait");
    tap_ok(pc[0].length < pc[NC - 1].length, "steeper slope, longer steps (%.4f < %.4f)", pc[0].length,
           pc[NC - 1].length);
  } else {
    tap_ok(0, "compass sweep set-up");
  }
  /* a coarse sweep must not jump branches nor report what it has not
   * located: r from -0.1 to 0.1 in 3 points (r = -0.1 has no gait; from
   * r = 0 one Newton solve at r = 0.1 lands on an unstable fixed point, and
   * the old sweep reported a fold at r = 0.05).  From 0 in 11 points the
   * branch is smooth and stable up to Table 2's gait at r = 0.1. */
  ip = m ? mbd_model_find_p(m, "r") : -1;
  if (g && ip >= 0 && mbd_gait_initial_v(g, v, &err) == MBD_OK) {
    mbd_sweep_point p3[3], p11[11];
    int nb3 = -1, nb11 = -1;
    int r3 = mbd_gait_sweep(g, ip, -0.1, 0.1, 3, v, p3, bifs, 8, &nb3, NULL, NULL, &err);
    int r11 = mbd_gait_sweep(g, ip, 0.0, 0.1, 11, v, p11, bifs, 8, &nb11, NULL, NULL, &err);
    int smooth = r11 == MBD_OK && nb11 == 0;
    for (int i = 0; i < 11; i++) smooth &= p11[i].ok && p11[i].stable;
    tap_ok(smooth, "compass, r from 0 to 0.1 in 11 points: stable throughout, no bifurcation (%d)", nb11);
    tap_ok(r3 == MBD_OK && nb3 == 0, "r from -0.1 to 0.1 in 3 points: no bifurcation reported (%d%s%s)", nb3,
           nb3 > 0 ? ", the first a " : "", nb3 > 0 ? mbd_bif_name(bifs[0].kind) : "");
    double dv = 0.0;
    for (int k = 0; k < 3; k++) dv = fmax(dv, fabs(p3[2].v[k] - p11[10].v[k]));
    tap_ok(r3 == MBD_OK && p3[2].ok && p3[2].stable && dv < 1e-8 && fabs(p3[2].v[0] - 0.2015) < 1e-4,
           "and r = 0.1 is on the stable branch, the 11-point sweep's point (|dv| = %.2e, max|lambda| %.4f)", dv,
           p3[2].max_abs);
  } else {
    tap_ok(0, "compass r sweep set-up");
  }
  mbd_gait_free(g);
  mbd_model_free(m);

  /* a fold: the compass walker's gait as its legs' CoM moves forward off the
   * leg axis (w).  Pseudo-arclength passes the turning point, the located
   * fold has an eigenvalue at +1, and a brute-force scan in w finds two
   * fixed points (one stable, one unstable) just below it and none just
   * above it. */
  m = load("compass.xml");
  mbd_gait_opts_default(&o);
  o.sim.method = MBD_INTEG_DOPRI5;
  o.sim.rtol = o.sim.atol = 1e-11;
  g = m ? mbd_gait_alloc(m, &o, &err) : NULL;
  ip = m ? mbd_model_find_p(m, "w") : -1;
  if (g && ip >= 0) {
    enum { NF = 60 };
    mbd_sweep_point pf[NF];
    mbd_bifurcation bf[4];
    mbd_arc_opts ao;
    int nf = 0, nbf = 0, ifold = -1;
    double w[3] = {0.2015, -1.4052, -1.1205};
    mbd_arc_opts_default(&ao);
    ao.pmin = 0.0;
    ao.pmax = 0.002;
    ao.max_points = NF;
    mbd_gait_data(g)->p[ip] = 0.0;
    rc = mbd_gait_arclength(g, ip, &ao, w, pf, &nf, bf, 4, &nbf, NULL, NULL, &err);
    for (int i = 0; i < nbf; i++)
      if (bf[i].kind == MBD_BIF_FOLD && ifold < 0) ifold = i;
    tap_ok(rc == MBD_OK && ifold >= 0, "compass, CoM offset w from 0: pseudo-arclength finds a fold (%d points)", nf);
    if (ifold >= 0) {
      double wf = bf[ifold].param, pmax = 0.0;
      int imax = 0;
      for (int i = 0; i < nf; i++)
        if (pf[i].param > pmax) pmax = pf[i].param, imax = i;
      tap_diag("fold located at w = %.10g; the branch reaches w = %.10g at point %d of %d", wf, pmax, imax, nf);
      tap_ok(fabs(wf - 4.0274e-4) < 1e-7, "fold at w = %.8f (4.0274e-4)", wf);
      tap_ok(imax > 0 && imax < nf - 1 && pf[nf - 1].param < pmax && wf >= pmax - 1e-12 && wf - pmax < 5e-6,
             "the branch turns back at the fold (max w %.8f, last %.8f)", pmax, pf[nf - 1].param);
      tap_ok(pf[0].stable && !pf[nf - 1].stable, "stable before the fold, unstable after it");
      /* an eigenvalue +1 at the fold */
      mbd_fp_result r;
      double lam = 0;
      mbd_gait_data(g)->p[ip] = wf;
      memcpy(w, bf[ifold].v, sizeof w);
      if (mbd_gait_stability(g, w, &r, &err) == MBD_OK)
        for (int i = 0; i < 3; i++)
          if (r.im[i] == 0.0 && fabs(r.re[i] - 1.0) < fabs(lam - 1.0)) lam = r.re[i];
      tap_ok(fabs(lam - 1.0) < 1e-3, "at the located fold a real eigenvalue is %.6f (+1)", lam);
      /* brute force: Newton at w_f - 2e-6 from a point of each side of the
       * turn, and at w_f + 2e-6 from the fold point */
      double below = wf - 2e-6, above = wf + 2e-6, ws[3], wu[3];
      int is = -1, iu = -1;
      for (int i = 0; i < nf; i++) {
        if (i < imax && fabs(pf[i].param - below) < 5e-5) is = i;
        if (i > imax && iu < 0 && fabs(pf[i].param - below) < 5e-5) iu = i;
      }
      mbd_fp_result rs, ru;
      int cs = 0, cu = 0;
      mbd_gait_data(g)->p[ip] = below;
      if (is >= 0) {
        memcpy(ws, pf[is].v, sizeof ws);
        cs = mbd_gait_fixedpoint(g, ws, &rs, NULL, NULL, &err) == MBD_OK && rs.converged;
      }
      if (iu >= 0) {
        memcpy(wu, pf[iu].v, sizeof wu);
        cu = mbd_gait_fixedpoint(g, wu, &ru, NULL, NULL, &err) == MBD_OK && ru.converged;
      }
      double sepv = cs && cu ? fabs(ws[0] - wu[0]) + fabs(ws[1] - wu[1]) + fabs(ws[2] - wu[2]) : 0.0;
      tap_ok(cs && cu && rs.stable && !ru.stable && sepv > 1e-5,
             "brute force at w_f - 2e-6: two fixed points, stable and unstable (|dv| = %.2e)", sepv);
      mbd_gait_data(g)->p[ip] = above;
      memcpy(w, bf[ifold].v, sizeof w);
      int ca = mbd_gait_fixedpoint(g, w, &r, NULL, NULL, &err) == MBD_OK && r.converged;
      tap_ok(!ca, "brute force at w_f + 2e-6: Newton from the fold point finds none");
      /* the natural-parameter sweep cannot pass the fold: past it Newton
       * fails with no sign change between two good points; the branch is
       * followed from the last good point by arclength over the step, and
       * the fold it turns back at is reported there */
      int i0 = 0;
      for (int i = 0; i < imax; i++)
        if (fabs(pf[i].param - 3.8e-4) < fabs(pf[i0].param - 3.8e-4)) i0 = i;
      mbd_sweep_point pn[5];
      mbd_bifurcation bn[4];
      int nbn = -1;
      rc = mbd_gait_sweep(g, ip, 3.8e-4, 4.2e-4, 5, pf[i0].v, pn, bn, 4, &nbn, NULL, NULL, &err);
      tap_ok(rc == MBD_OK && pn[0].ok && pn[1].ok && pn[2].ok && !pn[3].ok && !pn[4].ok,
             "natural sweep w 3.8e-4 .. 4.2e-4 in 5 points: fixed points up to 4.0e-4, none past the fold");
      tap_ok(rc == MBD_OK && nbn == 1 && bn[0].kind == MBD_BIF_FOLD && bn[0].index == 3 &&
                 fabs(bn[0].param - wf) < 1e-9,
             "and it reports the fold where the branch ends, at w = %.10g (arclength %.10g; %d found)",
             nbn > 0 ? bn[0].param : NAN, wf, nbn);
    }
  } else {
    tap_ok(0, "compass fold set-up");
  }
  mbd_gait_free(g);
  mbd_model_free(m);

  /* a Neimark–Sacker bifurcation: the hip-spring walker with light legs
   * (I = 0.001) and a negative (destabilising) spring k: a complex pair
   * leaves the unit circle; located, it agrees with a brute-force scan in
   * steps of 1e-3, and at the located value the pair has modulus 1 */
  {
    char path[4096];
    const char *src = getenv("MBD_SRCDIR");
    const char *set[] = {"I=0.001"};
    snprintf(path, sizeof path, "%s/models/hipspring.xml", src ? src : MBD_SRCDIR);
    m = mbd_model_load(path, 1, set, &err);
  }
  mbd_gait_opts_default(&o);
  o.sim.method = MBD_INTEG_DOPRI5;
  o.sim.rtol = o.sim.atol = 1e-11;
  g = m ? mbd_gait_alloc(m, &o, &err) : NULL;
  ip = m ? mbd_model_find_p(m, "k") : -1;
  if (g && ip >= 0) {
    enum { NN = 9 };
    mbd_sweep_point pn[NN];
    mbd_bifurcation bn[4];
    int nbn = 0, ins = -1;
    double w[3] = {0.19708801, -1.43012539, -0.90980245};
    rc = mbd_gait_sweep(g, ip, -0.72, -0.76, NN, w, pn, bn, 4, &nbn, NULL, NULL, &err);
    for (int i = 0; i < nbn; i++)
      if (bn[i].kind == MBD_BIF_NS && ins < 0) ins = i;
    tap_ok(rc == MBD_OK && ins >= 0, "hipspring (I = 0.001), k from -0.72 to -0.76: a Neimark-Sacker bifurcation");
    if (ins >= 0) {
      double kn = bn[ins].param;
      int k1 = bn[ins].index;
      tap_diag("neimark-sacker located at k = %.10f", kn);
      tap_ok(fabs(kn + 0.73679) < 1e-4, "at k = %.8f (-0.73679)", kn);
      /* brute force: the complex pair's modulus along k in steps of 1e-3 */
      double a = pn[k1 - 1].param, b = pn[k1].param, lo = NAN, hi = NAN, prev_k = a, prev_m = 0;
      memcpy(w, pn[k1 - 1].v, sizeof w);
      for (int j = 0; j <= 5; j++) {
        double kk = a + (b - a) * j / 5.0, mod = 0;
        mbd_fp_result r;
        mbd_gait_data(g)->p[ip] = kk;
        if (mbd_gait_fixedpoint(g, w, &r, NULL, NULL, &err) != MBD_OK || !r.converged) break;
        for (int i = 0; i < 3; i++)
          if (r.im[i] != 0.0) mod = fmax(mod, hypot(r.re[i], r.im[i]));
        if (j > 0 && (prev_m - 1.0) * (mod - 1.0) < 0.0 && isnan(lo)) lo = prev_k, hi = kk;
        prev_k = kk;
        prev_m = mod;
      }
      tap_ok(!isnan(lo) && kn <= fmax(lo, hi) + 1e-12 && kn >= fmin(lo, hi) - 1e-12,
             "brute-force scan: the complex pair's |lambda| crosses 1 in [%.4f, %.4f], located %.6f", lo, hi, kn);
      mbd_fp_result r;
      double mod = 0, im = 0;
      mbd_gait_data(g)->p[ip] = kn;
      memcpy(w, bn[ins].v, sizeof w);
      if (mbd_gait_fixedpoint(g, w, &r, NULL, NULL, &err) == MBD_OK && r.converged)
        for (int i = 0; i < 3; i++)
          if (r.im[i] > 0.0) mod = hypot(r.re[i], r.im[i]), im = r.im[i];
      tap_ok(fabs(mod - 1.0) < 1e-6 && im > 0.5, "at the located value the complex pair has |lambda| = %.9f (Im %.4f)",
             mod, im);
    }
  } else {
    tap_ok(0, "hipspring Neimark-Sacker set-up");
  }
  mbd_gait_free(g);
  mbd_model_free(m);

  /* the parallel sweep: the same points with 1 and 2 threads, bit for bit */
  m = load("compass.xml");
  mbd_gait_opts_default(&o);
  g = m ? mbd_gait_alloc(m, &o, &err) : NULL;
  ip = m ? mbd_model_find_p(m, "gamma") : -1;
  if (g && ip >= 0 && mbd_gait_initial_v(g, v, &err) == MBD_OK) {
    enum { NT = 7 };
    mbd_sweep_point t1[NT], t2[NT];
    int n1 = 0, n2 = 0, nb1 = 0, nb2 = 0;
    mbd_sweep_opts so1 = {.threads = 1}, so2 = {.threads = 2};
    memset(t1, 0, sizeof t1);
    memset(t2, 0, sizeof t2);
    int r1 = mbd_gait_sweep_run(g, &so1, ip, 0.005, 0.02, NT, v, t1, bifs, 8, &nb1, NULL, NULL, &n1, &err);
    int r2 = mbd_gait_sweep_run(g, &so2, ip, 0.005, 0.02, NT, v, t2, bifs, 8, &nb2, NULL, NULL, &n2, &err);
    int same = r1 == MBD_OK && r2 == MBD_OK && n1 == NT && n2 == NT;
    for (int i = 0; i < NT && same; i++) {
      same &= t1[i].ok && t2[i].ok && t1[i].iterations == t2[i].iterations;
      same &= memcmp(t1[i].v, t2[i].v, sizeof t1[i].v) == 0 && memcmp(t1[i].re, t2[i].re, sizeof t1[i].re) == 0;
    }
    tap_ok(same, "sweep with 1 and 2 threads: the same fixed points and eigenvalues bit for bit");
    /* resumed after 3 points: the same as the whole run */
    mbd_sweep_point t3[NT];
    int n3 = 0, nb3 = 0;
    memset(t3, 0, sizeof t3);
    memcpy(t3, t1, 3 * sizeof t1[0]);
    mbd_sweep_opts so3 = {.threads = 2, .start = 3};
    int r3 = mbd_gait_sweep_run(g, &so3, ip, 0.005, 0.02, NT, v, t3, bifs, 8, &nb3, NULL, NULL, &n3, &err);
    same = r3 == MBD_OK && n3 == NT;
    for (int i = 0; i < NT && same; i++) same &= memcmp(t1[i].v, t3[i].v, sizeof t1[i].v) == 0;
    tap_ok(same, "a sweep resumed after 3 points equals the whole sweep bit for bit");
    /* the predictor: on 40 points (spacing 3.8e-4) the polynomial through
     * the last solutions is close enough for one Newton step a point once
     * the branch is gentle (the secant needed two everywhere: 94 in all),
     * and every step is the exact Jacobian's one run (no separate map) */
    enum { NP = 40 };
    mbd_sweep_point tp[NP];
    long maps0, jacs0, maps1, jacs1;
    int np = 0, nbp = 0, total = 0, ones = 1;
    mbd_gait_counts(g, &maps0, &jacs0);
    int rp = mbd_gait_sweep_run(g, &so1, ip, 0.005, 0.02, NP, v, tp, bifs, 8, &nbp, NULL, NULL, &np, &err);
    mbd_gait_counts(g, &maps1, &jacs1);
    for (int i = 0; i < NP; i++) {
      total += tp[i].iterations;
      if (i >= 22) ones &= tp[i].ok && tp[i].iterations == 1;
    }
    tap_ok(rp == MBD_OK && np == NP && ones && total <= 70 && maps1 == maps0 && jacs1 - jacs0 == total + NP,
           "40-point sweep: one Newton step a point from point 22 on, %d in all (<= 70), %ld exact Jacobians "
           "(= steps + points), %ld separate maps", total, jacs1 - jacs0, maps1 - maps0);
    /* a sweep from a to a: every point the first one; the first block's from
     * the guess, the others from the last solution (no polynomial: the
     * parameter values coincide) */
    mbd_sweep_point ta[4];
    int na = 0, nba = 0, eq = 1;
    mbd_gait_counts(g, &maps0, &jacs0);
    rp = mbd_gait_sweep_run(g, &so1, ip, 0.01, 0.01, 4, v, ta, bifs, 8, &nba, NULL, NULL, &na, &err);
    mbd_gait_counts(g, &maps1, &jacs1);
    /* one exact Jacobian's run a later point: no attempt from a polynomial
     * through coinciding values (0/0) */
    eq &= jacs1 - jacs0 == ta[0].iterations + ta[1].iterations + 4;
    for (int i = 0; i < 4; i++)
      eq &= ta[i].ok && ta[i].param == 0.01 && memcmp(ta[i].v, ta[0].v, sizeof ta[0].v) == 0 &&
            (i < MBD_SWEEP_PAIR || ta[i].iterations == 0);
    tap_ok(rp == MBD_OK && na == 4 && eq, "a sweep from 0.01 to 0.01: 4 equal points, each after the first "
           "block converged at its guess");
  } else {
    tap_ok(0, "parallel sweep set-up");
  }
  mbd_gait_free(g);
  mbd_model_free(m);
  return tap_done();
}
