/* tests/test_disturb.c — floor disturbances (issue 18): the step map S(v, h)
 * with a floor h higher under the next foothold; its exact derivative
 * ∂S/∂h and those of the step's period and length (mbd_gait_exact_floor)
 * against Richardson-extrapolated central differences of the map, on the
 * paper's walker, the hip-spring walker and the rimless wheel (also away
 * from the fixed point and at a non-zero floor step); a floor sequence in
 * the hybrid driver against the composed maps; the rimless wheel's closed
 * form for a step; the Gait Sensitivity Norm against the nonlinear response
 * to a small floor step (brute force, Richardson to 0); what happens when
 * the next contact is undefined; the survivable-step bisection; both
 * along a parameter on 1 and 3 threads. */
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
  snprintf(path, sizeof path, "%s/models/%s.xml", src ? src : MBD_SRCDIR, name);
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  if (!m) tap_diag("load %s: %s", name, err.msg);
  return m;
}

/* the fixed point from the model's guess (else its initial state) */
static int fixed_point(mbd_gait *g, double *v)
{
  const mbd_model *m = mbd_gait_model(g);
  mbd_fp_result res;
  mbd_err err;
  if (m->section.has_guess) memcpy(v, m->section.guess, (size_t)mbd_gait_nv(g) * sizeof(double));
  else if (mbd_gait_initial_v(g, v, &err) != MBD_OK) return -1;
  if (mbd_gait_fixedpoint(g, v, &res, NULL, NULL, &err) != MBD_OK || !res.fixed) {
    tap_diag("fixed point: %s", err.msg);
    return -1;
  }
  return 0;
}

/* out = [S(v, hp, h) (nv) | period | length] */
static int map_out(mbd_gait *g, const double *v, double hp, double h, double *out)
{
  mbd_step_info info;
  mbd_err err;
  int nv = mbd_gait_nv(g);
  if (mbd_gait_map_floor(g, v, hp, h, out, &info, &err) != MBD_OK || info.outcome != MBD_OUT_COMPLETED) {
    tap_diag("map at h = %g: %s", h, err.msg);
    return -1;
  }
  out[nv] = info.period;
  out[nv + 1] = info.length;
  return 0;
}

/* Richardson-extrapolated central differences of map_out along v_j (j < nv),
 * h (j = nv) or hp (j = nv + 1), steps e, e/2, e/4 */
static int richardson(mbd_gait *g, const double *v, double hp0, double h, int j, double e0, double *der)
{
  int nv = mbd_gait_nv(g), n = nv + 2;
  double D[3][MBD_GAIT_MAX_NV + 2];
  for (int l = 0; l < 3; l++) {
    double vp[MBD_GAIT_MAX_NV], vm[MBD_GAIT_MAX_NV], op[MBD_GAIT_MAX_NV + 2], om[MBD_GAIT_MAX_NV + 2];
    double e = e0 / (1 << l), hp = h, hm = h, pp = hp0, pm = hp0, w;
    memcpy(vp, v, (size_t)nv * sizeof(double));
    memcpy(vm, v, (size_t)nv * sizeof(double));
    if (j < nv) {
      e *= fmax(1.0, fabs(v[j]));
      vp[j] += e;
      vm[j] -= e;
      w = vp[j] - vm[j];
    } else if (j == nv) {
      hp += e;
      hm -= e;
      w = hp - hm;
    } else {
      pp += e;
      pm -= e;
      w = pp - pm;
    }
    if (map_out(g, vp, pp, hp, op) || map_out(g, vm, pm, hm, om)) return -1;
    for (int i = 0; i < n; i++) D[l][i] = (op[i] - om[i]) / w;
  }
  for (int i = 0; i < n; i++) {
    double r1 = (4.0 * D[1][i] - D[0][i]) / 3.0, r2 = (4.0 * D[2][i] - D[1][i]) / 3.0;
    der[i] = (16.0 * r2 - r1) / 15.0;
  }
  return 0;
}

/* ∂S/∂h, ∂S/∂hp, ∂T/∂(v, h, hp), ∂L/∂(v, h, hp) against differences at (v, hp, h) */
static void check_derivatives(const char *name, mbd_gait *g, mbd_gait_exact *x, const double *v,
                              double hp, double h, double e0, const char *where)
{
  int nv = mbd_gait_nv(g);
  double sv[MBD_GAIT_MAX_NV], J[MBD_GAIT_MAX_NV * MBD_GAIT_MAX_NV], s0[MBD_GAIT_MAX_NV];
  mbd_gait_sens sn;
  mbd_step_info info, info0;
  mbd_err err;
  memcpy(mbd_gait_exact_data(x)->p, mbd_gait_data(g)->p, (size_t)mbd_gait_model(g)->np * sizeof(double));
  int rc = mbd_gait_exact_floor(x, v, hp, h, sv, J, &sn, &info, &err);
  if (!tap_ok(rc == MBD_OK, "%s %s: exact S(v, hp, h) with dS/dh, dS/dhp%s%s", name, where, rc ? ": " : "",
              rc ? err.msg : ""))
    return;
  /* the map's own value, bit for bit */
  rc = mbd_gait_map_floor(g, v, hp, h, s0, &info0, &err);
  tap_ok(rc == MBD_OK && memcmp(s0, sv, (size_t)nv * sizeof(double)) == 0 &&
             info0.period == sn.period && info0.length == sn.length,
         "%s %s: S(v, hp, h), period and length of the exact run = mbd_gait_map_floor bit for bit", name,
         where);
  double worst_b = 0.0, worst_t = 0.0, worst_l = 0.0, sc_b = 0.0, worst_p = 0.0, sc_p = 0.0;
  int ok = 1;
  for (int j = 0; j <= nv + 1 && ok; j++) {
    double der[MBD_GAIT_MAX_NV + 2];
    if (richardson(g, v, hp, h, j, e0, der)) {
      ok = 0;
      break;
    }
    for (int i = 0; i < nv; i++) {
      if (j == nv) {
        worst_b = fmax(worst_b, fabs(sn.B[i] - der[i]));
        sc_b = fmax(sc_b, fabs(der[i]));
      } else if (j == nv + 1) {
        worst_p = fmax(worst_p, fabs(sn.Bp[i] - der[i]));
        sc_p = fmax(sc_p, fabs(der[i]));
      }
    }
    worst_t = fmax(worst_t, fabs(sn.dperiod[j] - der[nv]) / fmax(1.0, fabs(der[nv])));
    worst_l = fmax(worst_l, fabs(sn.dlength[j] - der[nv + 1]) / fmax(1.0, fabs(der[nv + 1])));
    if (j == nv)
      tap_diag("%s %s: dS/dh[0] %.15g (differences %.15g), dT/dh %.15g, dL/dh %.15g", name, where,
               sn.B[0], der[0], sn.dperiod[nv], sn.dlength[nv]);
  }
  if (!tap_ok(ok, "%s %s: Richardson differences of the map complete", name, where)) return;
  double rb = worst_b / fmax(1.0, sc_b);
  tap_ok(rb <= 1e-8, "%s %s: dS/dh = Richardson central differences (max rel. difference %.2e <= 1e-8)",
         name, where, rb);
  double rp = worst_p / fmax(1.0, sc_p);
  tap_ok(rp <= 1e-8, "%s %s: dS/dhp = Richardson central differences (max rel. difference %.2e <= 1e-8, |dS/dhp| %.4g)",
         name, where, rp, sc_p);
  tap_ok(worst_t <= 1e-8, "%s %s: d(period)/d(v, h, hp) = differences (%.2e <= 1e-8)", name, where, worst_t);
  tap_ok(worst_l <= 1e-8, "%s %s: d(length)/d(v, h, hp) = differences (%.2e <= 1e-8)", name, where, worst_l);
  /* the disturbance is felt: dS/dh is not zero */
  double nb = 0.0;
  for (int i = 0; i < nv; i++) nb = fmax(nb, fabs(sn.B[i]));
  tap_ok(nb > 1e-3 && fabs(sn.dperiod[nv]) > 1e-3, "%s %s: |dS/dh| = %.4g, |dT/dh| = %.4g (a floor step changes the step)",
         name, where, nb, fabs(sn.dperiod[nv]));
}

static void derivatives_on(const char *name, double e0)
{
  mbd_err err;
  mbd_model *m = load(name);
  if (!tap_ok(m != NULL, "%s loads", name)) return;
  mbd_gait *g = mbd_gait_alloc(m, NULL, &err);
  mbd_gait_exact *x = mbd_gait_exact_alloc(m, NULL, &err);
  double v[MBD_GAIT_MAX_NV];
  int nv = mbd_gait_nv(g);
  if (tap_ok(g && x && fixed_point(g, v) == 0, "%s: fixed point", name)) {
    check_derivatives(name, g, x, v, 0.0, 0.0, e0, "at v*, h = 0");
    double w[MBD_GAIT_MAX_NV];
    for (int i = 0; i < nv; i++) w[i] = v[i] * (1.0 + 0.00731 * (i + 1)) + 0.00213;
    check_derivatives(name, g, x, w, 0.00219, -0.00387, e0, "off v*, hp = 0.00219, h = -0.00387");
  }
  mbd_gait_exact_free(x);
  mbd_gait_free(g);
  mbd_model_free(m);
}

/* A floor sequence in the hybrid driver: two steps of the simulation with
 * --floor h1,h2 are the composed maps S(S(v*, 0, h1), h1, h2) (relabelled
 * twice: the labels are the simulation's again); without hp (the hind foot
 * re-completed on the level floor) they are not. */
static void sequence_vs_maps(void)
{
  mbd_err err;
  mbd_model *m = load("compass");
  mbd_gait *g = mbd_gait_alloc(m, NULL, &err);
  double v[MBD_GAIT_MAX_NV], s1[MBD_GAIT_MAX_NV], s2[MBD_GAIT_MAX_NV];
  const double h[2] = {0.00311, -0.00173};
  mbd_step_info info;
  int nv = mbd_gait_nv(g);
  if (!tap_ok(fixed_point(g, v) == 0, "compass: fixed point")) goto done;
  double s2l[MBD_GAIT_MAX_NV];
  int ok = mbd_gait_map_floor(g, v, 0.0, h[0], s1, &info, &err) == MBD_OK && info.outcome == MBD_OUT_COMPLETED;
  ok = ok && mbd_gait_map_floor(g, s1, h[0], h[1], s2, &info, &err) == MBD_OK && info.outcome == MBD_OUT_COMPLETED;
  ok = ok && mbd_gait_map_floor(g, s1, 0.0, h[1], s2l, &info, &err) == MBD_OK && info.outcome == MBD_OUT_COMPLETED;
  mbd_sim *s = mbd_sim_alloc(m, NULL, &err);
  mbd_data *d = mbd_data_alloc(m, &err);
  mbd_sim_result r;
  ok = ok && s && d && mbd_section_state(m, d, nv, m->section.indep, v, &err) == MBD_OK;
  ok = ok && mbd_floor_ahead(m, d, h[0], &err) == MBD_OK && mbd_sim_set_floor(s, 1, h + 1, &err) == MBD_OK;
  ok = ok && mbd_sim_run(s, d, 2, INFINITY, &r, &err) == MBD_OK && r.outcome == MBD_OUT_COMPLETED;
  double dmax = INFINITY, dlev = 0.0, level = NAN;
  if (ok) {
    dmax = 0.0;
    for (int i = 0; i < nv; i++) {
      dmax = fmax(dmax, fabs(d->q[m->section.indep[i]] - s2[i]));
      dlev = fmax(dlev, fabs(d->q[m->section.indep[i]] - s2l[i]));
    }
    level = d->floor[mbd_model_find_contact(m, "foot1")];
  }
  tap_ok(ok && dmax <= 1e-9, "compass: 2 simulated steps with the floor sequence %g, %g = S(S(v*, 0, h1), h1, h2) (%.2e)%s%s",
         h[0], h[1], dmax, ok ? "" : ": ", ok ? "" : err.msg);
  tap_ok(ok && dlev > 1e-4, "compass: ... and not S(S(v*, 0, h1), 0, h2), the hind foot on the level floor (%.2e)", dlev);
  tap_near(level, h[0] + h[1], 1e-15, "compass: the stance foot stands on the floor h1 + h2 after 2 steps");
  /* a height that is not finite is refused, naming it */
  double bad = NAN;
  int rc = mbd_sim_set_floor(s, 1, &bad, &err);
  tap_ok(rc == MBD_ENONFINITE && strstr(err.msg, "not finite"), "a floor height NaN is refused (%s)", err.msg);
  rc = mbd_gait_map_floor(g, v, 0.0, INFINITY, s1, &info, &err);
  tap_ok(rc == MBD_ENONFINITE, "S(v, inf) is refused (%s)", err.msg);
  mbd_sim_free(s);
  mbd_data_free(d);
done:
  mbd_gait_free(g);
  mbd_model_free(m);
}

/* The rimless wheel with a point-mass hub (J = 0), a closed form: the hub
 * (x, y) = l (sin b, cos b) about the stance foot swings from b = -alpha
 * (the section) until the next spoke's tip, at y = l cos b - l cos(2 alpha
 * - b), meets the floor h: sin(b - alpha) = -h / (2 l sin alpha).  Energy
 * is conserved on the way (potential M g (y cos gamma - x sin gamma)), and
 * the impact keeps cos(2 alpha) of the rate (the hub's velocity turns
 * through the angle between the spokes): S(w+, h) = cos(2 alpha) w-. */
static void rimless_closed_form(void)
{
  mbd_err err;
  mbd_model *m = load("rimless");
  mbd_gait *g = mbd_gait_alloc(m, NULL, &err);
  double v[1], sv[1];
  mbd_step_info info;
  if (!tap_ok(g && fixed_point(g, v) == 0, "rimless: fixed point")) goto done;
  const mbd_data *d = mbd_gait_data(g);
  double G = d->p[0], gam = d->p[1], l = d->p[2], n = d->p[3], a = 3.14159265358979323846 / n;
  double h = 0.0123;
  int ok = mbd_gait_map_floor(g, v, 0.0, h, sv, &info, &err) == MBD_OK && info.outcome == MBD_OUT_COMPLETED;
  double b = a - asin(h / (2.0 * l * sin(a)));
  double dV = (cos(b) - cos(a)) * cos(gam) - (sin(b) + sin(a)) * sin(gam);   /* / (M g l) */
  double wm = -sqrt(v[0] * v[0] - 2.0 * G / l * dV);
  double ref = cos(2.0 * a) * wm;
  tap_ok(ok && fabs(sv[0] - ref) <= 1e-9 * fabs(ref),
         "rimless: S(theta'*, h = %g) = cos(2 alpha) w-, the closed form (%.15g vs %.15g)", h, ok ? sv[0] : NAN, ref);
done:
  mbd_gait_free(g);
  mbd_model_free(m);
}

/* One disturbed walk simulated (the hybrid driver, no step map: the state
 * carried on from step to step on the floor sequence eps, 0, 0, ...; the
 * section variables read through the swaps after an odd number of steps):
 * the indicators of each step into e (N × n_ind). */
static int walk(const mbd_model *m, const double *v, int n_ind, const mbd_indicator *ind, int N,
                double eps, double *e)
{
  mbd_err err;
  mbd_sim *s = mbd_sim_alloc(m, NULL, &err);
  mbd_data *d = mbd_data_alloc(m, &err);
  mbd_sim_result r;
  int rc = -1, nv = m->section.n_indep;
  if (!s || !d || mbd_section_state(m, d, nv, m->section.indep, v, &err) ||
      mbd_floor_ahead(m, d, eps, &err))
    goto done;
  for (int k = 0; k < N; k++) {
    if (mbd_sim_run(s, d, 1, INFINITY, &r, &err) || r.outcome != MBD_OUT_COMPLETED) goto done;
    double sv[MBD_GAIT_MAX_NV];
    for (int i = 0; i < nv; i++) {
      int j = m->section.indep[i], nq = m->nq;
      if (k % 2 == 0) j = j < nq ? m->section.swap_q[j] : nq + m->section.swap_q[j - nq];
      sv[i] = d->q[j];
    }
    for (int i = 0; i < n_ind; i++) switch (ind[i].kind) {
      case MBD_IND_PERIOD: e[k * n_ind + i] = r.last.period; break;
      case MBD_IND_LENGTH: e[k * n_ind + i] = r.last.step_length; break;
      case MBD_IND_SPEED: e[k * n_ind + i] = r.last.step_length / r.last.period; break;
      case MBD_IND_VAR: e[k * n_ind + i] = sv[ind[i].var]; break;
      }
  }
  rc = 0;
done:
  if (rc) tap_diag("walk at %g: %s", eps, err.msg);
  mbd_sim_free(s);
  mbd_data_free(d);
  return rc;
}

/* the brute-force GSN: the simulated walks at ±eps, N steps, central */
static double gsn_brute(const mbd_model *m, const double *v, int n_ind, const mbd_indicator *ind, int N,
                        double eps)
{
  double *ep = calloc((size_t)(N * n_ind), sizeof(double)), *em = calloc((size_t)(N * n_ind), sizeof(double));
  double sum = NAN;
  if (ep && em && walk(m, v, n_ind, ind, N, eps, ep) == 0 && walk(m, v, n_ind, ind, N, -eps, em) == 0) {
    sum = 0.0;
    for (int i = 0; i < N * n_ind; i++) {
      double e = (ep[i] - em[i]) / (2.0 * eps);
      sum += e * e;
    }
  }
  free(ep);
  free(em);
  return sqrt(sum);
}

static void gsn_vs_brute(const char *name, const char *const *names, int n_ind, int N, double eps)
{
  mbd_err err;
  mbd_model *m = load(name);
  mbd_gait *g = mbd_gait_alloc(m, NULL, &err);
  double v[MBD_GAIT_MAX_NV];
  mbd_indicator ind[MBD_GSN_MAX_IND];
  mbd_gsn_result res;
  if (!tap_ok(g && fixed_point(g, v) == 0, "%s: fixed point", name)) goto done;
  for (int i = 0; i < n_ind; i++)
    if (mbd_indicator_parse(m, names[i], &ind[i], &err) != MBD_OK) {
      tap_ok(0, "%s: indicator %s: %s", name, names[i], err.msg);
      goto done;
    }
  int rc = mbd_gait_gsn(g, v, n_ind, ind, N, &res, &err);
  if (!tap_ok(rc == MBD_OK, "%s: GSN over %d steps%s%s", name, N, rc ? ": " : "", rc ? err.msg : "")) goto done;
  double b1 = gsn_brute(m, v, n_ind, ind, N, eps), b2 = gsn_brute(m, v, n_ind, ind, N, eps / 2);
  double br = (4.0 * b2 - b1) / 3.0;
  double rel = fabs(res.gsn - br) / br;
  tap_ok(rel <= 1e-6, "%s: GSN %.12g = brute force (simulated walks at +-%g, +-%g, Richardson: %.12g; rel %.2e <= 1e-6)",
         name, res.gsn, eps, eps / 2, br, rel);
  /* the exact sum converges: the default N stops when the response is gone */
  mbd_gsn_result r2;
  rc = mbd_gait_gsn(g, v, n_ind, ind, 0, &r2, &err);
  double nb = 0.0;
  for (int i = 0; i < mbd_gait_nv(g); i++) nb = fmax(nb, fabs(r2.B[i]) + fabs(r2.Bp[i]));
  tap_ok(rc == MBD_OK && r2.steps > N / 2 && r2.gsn >= res.gsn - 1e-12 && r2.tail <= 1e-14 * nb,
         "%s: GSN to convergence %.12g after %d steps (tail %.2g)", name, r2.gsn, r2.steps, r2.tail);
done:
  mbd_gait_free(g);
  mbd_model_free(m);
}

/* Undefined disturbances: a step up higher than the walker can lift its foot
 * (the foot never reaches the floor: a fall), a step down the walker falls
 * into before it lands; and the bisection of the survivable step. */
static void undefined_and_survivable(void)
{
  mbd_err err;
  mbd_model *m = load("compass");
  mbd_gait *g = mbd_gait_alloc(m, NULL, &err);
  double v[MBD_GAIT_MAX_NV], sv[MBD_GAIT_MAX_NV];
  mbd_step_info info;
  if (!tap_ok(g && fixed_point(g, v) == 0, "compass: fixed point")) goto done;
  int rc = mbd_gait_map_floor(g, v, 0.0, 0.5, sv, &info, &err);   /* higher than the leg (0.4 m) */
  tap_ok(rc == MBD_OK && info.outcome != MBD_OUT_COMPLETED,
         "compass: a step up of 0.5 m (more than the leg) is an outcome, not a step (%s at t = %.4g)",
         mbd_outcome_name(info.outcome), info.t_fail);
  rc = mbd_gait_map_floor(g, v, 0.0, -0.3, sv, &info, &err);
  tap_ok(rc == MBD_OK && info.outcome != MBD_OUT_COMPLETED,
         "compass: a step down of 0.3 m is an outcome, not a step (%s at t = %.4g)",
         info.outcome == MBD_OUT_FAIL && info.fail >= 0 ? m->fail_names[info.fail] : mbd_outcome_name(info.outcome),
         info.t_fail);
  int ok, kb;
  char why[256];
  rc = mbd_gait_survive(g, v, 0.5, 20, 1e-6, &ok, &kb, why, sizeof why, &err);
  tap_ok(rc == MBD_OK && !ok && strstr(why, "step 1"), "compass: 0.5 m up is not survived (%s)", why);
  mbd_survivable sd, su;
  rc = mbd_gait_survivable(g, v, -1, 40, 1e-6, 1e-6, 1e-3, 0.5, &sd, &err);
  int rc2 = mbd_gait_survivable(g, v, +1, 40, 1e-6, 1e-6, 1e-3, 0.5, &su, &err);
  tap_ok(rc == MBD_OK && rc2 == MBD_OK && sd.h_ok < 0 && su.h_ok > 0 && sd.h_ok - sd.h_fail <= 1e-6 &&
             su.h_fail - su.h_ok <= 1e-6,
         "compass: largest step down %.7g m, up %.7g m (bisection to 1e-6: %d and %d walks)", sd.h_ok, su.h_ok,
         sd.walks, su.walks);
  tap_diag("down fails at %.7g: %s; up fails at %.7g: %s", sd.h_fail, sd.why, su.h_fail, su.why);
  /* the brackets are what they say: h_ok survives, h_fail does not */
  int ok1, ok2;
  mbd_gait_survive(g, v, su.h_ok, 40, 1e-6, &ok1, &kb, why, sizeof why, &err);
  mbd_gait_survive(g, v, su.h_fail, 40, 1e-6, &ok2, &kb, why, sizeof why, &err);
  tap_ok(ok1 && !ok2, "compass: up: %.7g survives, %.7g does not", su.h_ok, su.h_fail);
  rc = mbd_gait_survivable(g, v, 1, 40, 1e-6, -1e-6, 1e-3, 0.5, &su, &err);
  tap_ok(rc == MBD_EINVAL, "a negative tolerance is refused (%s)", err.msg);
done:
  mbd_gait_free(g);
  mbd_model_free(m);
}

/* mbd_gait_robust_sweep: the same points on 1 and 3 threads, point 0 is the
 * single computation at p = a, the parameter restored, the bad arguments */
static void robust_sweep(void)
{
  mbd_model *m = load("compass");
  mbd_err err;
  mbd_gait_opts o;
  mbd_gait_opts_default(&o);
  mbd_gait *g = m ? mbd_gait_alloc(m, &o, &err) : NULL;
  mbd_indicator ind[3] = {{MBD_IND_PERIOD, -1}, {MBD_IND_LENGTH, -1}, {MBD_IND_SPEED, -1}};
  mbd_robust_point p1[3], p3[3];
  double v0[3], v[3];
  int ip = m ? mbd_model_find_p(m, "gamma") : -1, rc;
  if (!tap_ok(g && ip >= 0, "robust sweep: the compass walker and its gamma")) goto done;
  memcpy(v0, m->section.guess, sizeof v0);
  mbd_robust_opts ro = {.n_ind = 3, .ind = ind, .survivable = 1, .walk_steps = 60, .ret_tol = 1e-6,
                        .tol = 1e-4, .h0 = 1e-3, .hmax = 0.5, .threads = 1};
  double keep = mbd_gait_data(g)->p[ip];
  rc = mbd_gait_robust_sweep(g, &ro, ip, 0.0083, 0.0121, 3, v0, p1, &err);
  tap_ok(rc == MBD_OK && p1[0].ok && p1[1].ok && p1[2].ok && mbd_gait_data(g)->p[ip] == keep,
         "robust sweep: 3 values of gamma on 1 thread, each with a GSN; gamma restored%s%s", rc ? ": " : "",
         rc ? err.msg : "");
  ro.threads = 3;
  rc = mbd_gait_robust_sweep(g, &ro, ip, 0.0083, 0.0121, 3, v0, p3, &err);
  int same = rc == MBD_OK;
  for (int i = 0; i < 3 && same; i++)
    same = p1[i].ok == p3[i].ok && p1[i].param == p3[i].param && memcmp(p1[i].v, p3[i].v, sizeof v) == 0 &&
           p1[i].gsn == p3[i].gsn && p1[i].max_abs == p3[i].max_abs && p1[i].down.h_ok == p3[i].down.h_ok &&
           p1[i].up.h_ok == p3[i].up.h_ok && p1[i].down.walks == p3[i].down.walks;
  tap_ok(same, "robust sweep: the same points, bit for bit, on 3 threads");
  tap_ok(p1[1].param == 0.0102 && p1[0].gsn > p1[1].gsn && p1[1].gsn > p1[2].gsn && p1[0].down.h_ok > p1[2].down.h_ok,
         "robust sweep: steeper, a lower GSN (%.8g, %.8g, %.8g) and a deeper step down (%.6g, %.6g m)", p1[0].gsn,
         p1[1].gsn, p1[2].gsn, p1[0].down.h_ok, p1[2].down.h_ok);
  /* the two phases by hand: the values dealt to 2 parts (as to MPI ranks)
   * and merged give the sweep bit for bit; a value done is not computed
   * again; a cancel set leaves every value to do */
  {
    mbd_robust_point q[2][3];
    mbd_robust_opts po = ro;
    po.threads = 1;
    po.parts = 2;
    int r2 = MBD_OK;
    for (int part = 0; part < 2 && r2 == MBD_OK; part++) {
      po.part = part;
      r2 = mbd_gait_robust_fixed(g, ip, 0.0083, 0.0121, 3, v0, q[part], &err);
      if (r2 == MBD_OK) r2 = mbd_gait_robust_eval(g, &po, ip, 3, q[part], &err);
    }
    int split = r2 == MBD_OK;
    for (int i = 0; i < 3 && split; i++) {
      const mbd_robust_point *a = &q[i % 2][i], *b = &q[1 - i % 2][i];
      split = a->done && a->ok && !b->done && p1[i].done && a->gsn == p1[i].gsn && a->max_abs == p1[i].max_abs &&
              a->down.h_ok == p1[i].down.h_ok && a->up.h_ok == p1[i].up.h_ok && a->up.walks == p1[i].up.walks &&
              memcmp(a->v, p1[i].v, sizeof v) == 0;
    }
    tap_ok(split, "robust sweep: value i on part i %% 2 of 2, merged, is the sweep bit for bit; the other part leaves it");
    po.parts = 1;
    po.part = 0;
    r2 = mbd_gait_robust_fixed(g, ip, 0.0083, 0.0121, 3, v0, q[0], &err);
    q[0][1].done = 1;
    q[0][1].ok = 1;
    q[0][1].gsn = -1.0;
    if (r2 == MBD_OK) r2 = mbd_gait_robust_eval(g, &po, ip, 3, q[0], &err);
    tap_ok(r2 == MBD_OK && q[0][1].gsn == -1.0 && q[0][1].down.walks == 0 && q[0][0].done && q[0][2].done &&
               q[0][2].gsn == p1[2].gsn,
           "robust sweep: a value given as done is kept, not computed again; the others are");
    volatile sig_atomic_t stop = 1;
    po.cancel = &stop;
    r2 = mbd_gait_robust_fixed(g, ip, 0.0083, 0.0121, 3, v0, q[0], &err);
    if (r2 == MBD_OK) r2 = mbd_gait_robust_eval(g, &po, ip, 3, q[0], &err);
    tap_ok(r2 == MBD_OK && q[0][0].fixed && !q[0][0].done && !q[0][1].done && !q[0][2].done &&
               mbd_gait_data(g)->p[ip] == keep,
           "robust sweep: cancelled, every value with a fixed point is left to do (done = 0), gamma restored");
  }
  /* point 0: Newton from v0 and the GSN at gamma = 0.0083, on a fresh gait */
  {
    mbd_gait *g2 = mbd_gait_alloc(m, &o, &err);
    mbd_fp_result fp;
    mbd_gsn_result res;
    mbd_survivable sd;
    memcpy(v, v0, sizeof v);
    int r2 = g2 ? MBD_OK : MBD_ENOMEM;
    if (g2) mbd_gait_data(g2)->p[ip] = 0.0083;
    if (r2 == MBD_OK) r2 = mbd_gait_fixedpoint(g2, v, &fp, NULL, NULL, &err);
    if (r2 == MBD_OK) r2 = mbd_gait_gsn(g2, v, 3, ind, 0, &res, &err);
    if (r2 == MBD_OK) r2 = mbd_gait_survivable(g2, v, -1, 60, 1e-6, 1e-4, 1e-3, 0.5, &sd, &err);
    tap_ok(r2 == MBD_OK && memcmp(v, p1[0].v, sizeof v) == 0 && res.gsn == p1[0].gsn &&
               sd.h_ok == p1[0].down.h_ok,
           "robust sweep: point 0 is the fixed point, GSN (%.17g) and step down of the single run (%.17g)",
           r2 == MBD_OK ? res.gsn : NAN, p1[0].gsn);
    mbd_gait_free(g2);
  }
  ro.threads = 1;
  ro.survivable = 0;
  rc = mbd_gait_robust_sweep(g, &ro, -1, 0.0083, 0.0121, 3, v0, p1, &err);
  tap_ok(rc == MBD_EINVAL, "robust sweep: a parameter index -1 is refused (%s)", err.msg);
  rc = mbd_gait_robust_sweep(g, &ro, ip, NAN, 0.0121, 3, v0, p1, &err);
  tap_ok(rc == MBD_EINVAL, "robust sweep: a range from NaN is refused");
  rc = mbd_gait_robust_sweep(g, &ro, ip, 0.0083, 0.0121, 0, v0, p1, &err);
  tap_ok(rc == MBD_EINVAL, "robust sweep: no values is refused");
  ro.n_ind = 0;
  rc = mbd_gait_robust_sweep(g, &ro, ip, 0.0083, 0.0121, 3, v0, p1, &err);
  tap_ok(rc == MBD_EINVAL && strstr(err.msg, "0 indicators"), "robust sweep: no indicators is refused (%s)", err.msg);
  ro.n_ind = 3;
  ro.survivable = 1;
  ro.tol = -1e-4;
  rc = mbd_gait_robust_sweep(g, &ro, ip, 0.0083, 0.0121, 2, v0, p1, &err);
  tap_ok(rc == MBD_EINVAL && strstr(err.msg, "survivable step") && mbd_gait_data(g)->p[ip] == keep,
         "robust sweep: a negative bisection tolerance is the bisection's error, gamma restored (%s)", err.msg);
done:
  mbd_gait_free(g);
  mbd_model_free(m);
}

int main(void)
{
  derivatives_on("compass", 1e-4);
  derivatives_on("hipspring", 1e-4);
  derivatives_on("rimless", 1e-4);
  sequence_vs_maps();
  rimless_closed_form();
  {
    static const char *const ind[] = {"period", "length", "speed", "phi1", "phi1'", "phi2'"};
    gsn_vs_brute("compass", ind, 6, 40, 1e-4);
    gsn_vs_brute("hipspring", ind, 3, 40, 1e-4);
  }
  {
    static const char *const ind[] = {"period", "theta'"};
    gsn_vs_brute("rimless", ind, 2, 30, 1e-4);
  }
  undefined_and_survivable();
  robust_sweep();
  return tap_done();
}
