/* tests/test_models.c — the model library (issue 6): every walker in
 * models/ loads, compiles and finds its gait from its documented guess; the
 * limiting cases that tie the models together (round feet r -> 0, hip mass
 * -> 0, equal legs, beta -> 0, locked knees, the rimless wheel's closed
 * form); energy conservation between impacts for every model.
 *
 * Checks that fail because of a known engine limitation are printed as TAP
 * "# TODO" lines (reported as XFAIL by the automake TAP driver, XPASS once
 * the engine can do it, which then asks for the TODO to be removed); the
 * reason is on the line and in doc/models.md. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

#define PI 3.14159265358979323846

/* a check that is expected to fail for a documented engine gap */
#if defined(__GNUC__)
__attribute__((format(printf, 3, 4)))
#endif
static int todo_ok(int cond, const char *why, const char *fmt, ...)
{
  va_list ap;
  tap_n++;
  printf("%sok %d - ", cond ? "" : "not ", tap_n);
  va_start(ap, fmt);
  vprintf(fmt, ap);
  va_end(ap);
  printf(" # TODO %s\n", why);
  fflush(stdout);
  return cond;
}

static const char *model_path(const char *name, char *buf, size_t size)
{
  const char *src = getenv("MBD_SRCDIR");
  snprintf(buf, size, "%s/models/%s.xml", src ? src : MBD_SRCDIR, name);
  return buf;
}

static mbd_model *load(const char *name, size_t nset, const char *const *set, mbd_err *err)
{
  char path[4096];
  return mbd_model_load(model_path(name, path, sizeof path), nset, set, err);
}

/* Newton from `guess` (NULL: the model's own section point).  Returns 0 when
 * converged; v receives the fixed point, res the eigenvalues; msg the error. */
typedef struct fp {
  int rc, nv, converged;
  double v[MBD_GAIT_MAX_NV];
  mbd_fp_result res;
  char msg[MBD_ERR_MSG_SIZE + 16];
} fp;

static int find_fp(const char *name, size_t nset, const char *const *set, int steps,
                   const double *guess, fp *out)
{
  mbd_err err;
  memset(out, 0, sizeof *out);
  mbd_model *m = load(name, nset, set, &err);
  if (!m) {
    snprintf(out->msg, sizeof out->msg, "load: %s", err.msg);
    return out->rc = -1;
  }
  mbd_gait_opts o;
  mbd_gait_opts_default(&o);
  o.map_steps = steps;
  mbd_gait *g = mbd_gait_alloc(m, &o, &err);
  if (!g) {
    snprintf(out->msg, sizeof out->msg, "gait: %s", err.msg);
    mbd_model_free(m);
    return out->rc = -1;
  }
  out->nv = mbd_gait_nv(g);
  int rc = MBD_OK;
  if (guess) memcpy(out->v, guess, (size_t)out->nv * sizeof(double));
  else rc = mbd_gait_initial_v(g, out->v, &err);
  if (rc == MBD_OK) rc = mbd_gait_fixedpoint(g, out->v, &out->res, NULL, NULL, &err);
  if (rc != MBD_OK) snprintf(out->msg, sizeof out->msg, "%s", err.msg);
  out->converged = rc == MBD_OK && out->res.converged;
  mbd_gait_free(g);
  mbd_model_free(m);
  return out->rc = out->converged ? 0 : (rc ? rc : -1);
}

static double vdist(int n, const double *a, const double *b)
{
  double s = 0.0;
  for (int i = 0; i < n; i++) s = fmax(s, fabs(a[i] - b[i]));
  return s;
}

static void diag_fp(const char *what, const fp *f)
{
  if (f->rc) {
    tap_diag("%s: %s", what, f->msg);
    return;
  }
  char line[512];
  int k = snprintf(line, sizeof line, "%s: v* =", what);
  for (int i = 0; i < f->nv && k < (int)sizeof line; i++)
    k += snprintf(line + k, sizeof line - (size_t)k, " %.10f", f->v[i]);
  k += snprintf(line + k, sizeof line - (size_t)k, "  eig");
  for (int i = 0; i < f->nv && k < (int)sizeof line; i++)
    k += snprintf(line + k, sizeof line - (size_t)k, " %.6f%+.6fi", f->res.re[i], f->res.im[i]);
  tap_diag("%s", line);
}

static int eig_finite(const fp *f)
{
  if (f->rc) return 0;
  for (int i = 0; i < f->nv; i++)
    if (!isfinite(f->res.re[i]) || !isfinite(f->res.im[i])) return 0;
  return f->res.max_abs > 0.0;
}

/* ---------------------------------------------------------------- gaits */

static void test_gaits(void)
{
  static const struct { const char *name; int steps; const char *todo; } lib[] = {
    {"compass", 1, NULL},           {"simplest", 1, NULL},   {"goswami", 1, NULL},
    {"roundfoot-hipmass", 1, NULL}, {"kneed", 1, NULL}, {"asymmetric", 2, NULL},
    {"hipspring", 1, NULL},         {"rimless", 1, NULL},
  };
  for (size_t i = 0; i < sizeof lib / sizeof lib[0]; i++) {
    mbd_err err;
    mbd_model *m = load(lib[i].name, 0, NULL, &err);
    if (lib[i].todo && !m)
      todo_ok(0, lib[i].todo, "%s.xml loads and compiles: %s", lib[i].name, err.msg);
    else
      tap_ok(m != NULL, "%s.xml loads and compiles%s%s", lib[i].name, m ? "" : ": ",
             m ? "" : err.msg);
    if (m) {
      tap_ok(m->section.present && m->section.n_indep > 0 && m->nq >= 3,
             "%s.xml has a section (%d independent variables, nq = %d)", lib[i].name,
             m->section.n_indep, m->nq);
      mbd_model_free(m);
    }
    fp f;
    find_fp(lib[i].name, 0, NULL, lib[i].steps, NULL, &f);
    diag_fp(lib[i].name, &f);
    int ok = f.converged && eig_finite(&f) && f.res.residual < 1e-9;
    if (lib[i].todo)
      todo_ok(ok, lib[i].todo, "%s.xml: Newton from the documented guess finds the gait (%d-step map)",
              lib[i].name, lib[i].steps);
    else
      tap_ok(ok, "%s.xml: Newton from the documented guess finds the gait (%d-step map), "
             "residual %.2g, max |eig| %.4f", lib[i].name, lib[i].steps, f.res.residual,
             f.res.max_abs);
  }
}

/* The simplest walker against Garcia et al. (1998), and beta -> 0. */
static void test_simplest(void)
{
  static const char *const betas[] = {"beta=1e-2", "beta=1e-3", "beta=1e-4", "beta=1e-5",
                                      "beta=1e-6"};
  fp f[5];
  double guess[3] = {0.20031, -0.19983, -0.18400};
  int all = 1;
  for (int i = 0; i < 5; i++) {
    find_fp("simplest", 1, &betas[i], 1, guess, &f[i]);
    diag_fp(betas[i], &f[i]);
    all = all && f[i].converged;
    if (f[i].converged) memcpy(guess, f[i].v, sizeof guess);
  }
  tap_ok(all, "simplest: a fixed point for every beta in 1e-2 .. 1e-6");
  if (!all) return;
  int mono = 1;
  for (int i = 1; i < 4; i++) {
    double a = vdist(3, f[i - 1].v, f[4].v), b = vdist(3, f[i].v, f[4].v);
    tap_diag("beta sequence: |v(%s) - v(1e-6)| = %.3e", betas[i - 1], a);
    if (!(b < 0.5 * a)) mono = 0;
  }
  tap_ok(mono, "simplest: the fixed point converges as beta -> 0 (each decade at least halves "
         "the distance to beta = 1e-6)");
  /* Garcia et al.: theta* = 0.20031, theta'* = -0.19983 (5 digits) */
  tap_near(f[4].v[0], 0.20031, 2e-5, "simplest beta=1e-6: stance angle vs Garcia et al. 0.20031");
  tap_near(f[4].v[1], -0.19983, 2e-5, "simplest beta=1e-6: stance rate vs Garcia et al. -0.19983");
  /* the beta -> 0 impact law: swing rate = theta' cos(2 theta) */
  tap_near(f[4].v[2], f[4].v[1] * cos(2 * f[4].v[0]), 1e-5,
           "simplest beta=1e-6: swing rate after heel strike = theta' cos 2 theta");
  /* Garcia et al.: eigenvalues of the long-period gait at gamma = 0.009:
   * -0.19 +- 0.55 i (two digits) */
  int k = fabs(f[4].res.im[0]) > 0 ? 0 : 1;
  tap_ok(fabs(f[4].res.re[k] + 0.19) < 0.01 && fabs(fabs(f[4].res.im[k]) - 0.55) < 0.01 &&
         f[4].res.stable,
         "simplest: stable, eigenvalues %.4f +- %.4fi vs Garcia et al. -0.19 +- 0.55i",
         f[4].res.re[k], fabs(f[4].res.im[k]));
}

/* Goswami et al.: period-one gait at 3 degrees (their 4 digits). */
static void test_goswami(void)
{
  fp f;
  find_fp("goswami", 0, NULL, 1, NULL, &f);
  if (!f.converged) {
    tap_ok(0, "goswami: fixed point (%s)", f.msg);
    return;
  }
  double gam = 3 * PI / 180;
  tap_near(f.v[0] - gam, 0.2187, 3e-4, "goswami: stance angle from the vertical vs 0.2187");
  tap_near(-f.v[0] - gam, -0.3234, 3e-4, "goswami: swing angle from the vertical vs -0.3234");
  tap_near(f.v[1], -1.0918, 1e-3, "goswami: stance rate vs -1.0918");
  tap_near(f.v[2], -0.3772, 1e-3, "goswami: swing rate vs -0.3772");
}

/* Round feet r -> 0 reproduce point feet (model 3). */
static void test_round_to_point(void)
{
  static const char *const rs[] = {"r=0.02", "r=0.01", "r=0.005", "r=0.0025", "r=0"};
  fp f[5];
  int all = 1;
  double *guess = NULL, gbuf[3];
  for (int i = 0; i < 5; i++) {
    find_fp("roundfoot-hipmass", 1, &rs[i], 1, guess, &f[i]);
    diag_fp(rs[i], &f[i]);
    all = all && f[i].converged;
    if (f[i].converged) {
      memcpy(gbuf, f[i].v, sizeof gbuf);
      guess = gbuf;
    }
  }
  tap_ok(all, "roundfoot-hipmass: a fixed point for r = 0.02 .. 0 (point feet)");
  if (!all) return;
  int conv = 1;
  double prev = INFINITY;
  for (int i = 0; i < 4; i++) {
    double d = vdist(3, f[i].v, f[4].v);
    tap_diag("r sequence: |v(%s) - v(r=0)| = %.4e", rs[i], d);
    if (!(d < 0.6 * prev)) conv = 0;
    prev = d;
  }
  tap_ok(conv && prev < 0.01,
         "roundfoot-hipmass: the fixed point converges to the point-foot one as r -> 0 "
         "(each halving of r at least 0.6x closer; %.3e at r = 0.0025)", prev);
}

/* Hip mass -> 0: model 3 is compass.xml. */
static void test_hipmass_zero(void)
{
  static const char *const set[] = {"M=0"};
  fp a, b;
  find_fp("compass", 0, NULL, 1, NULL, &a);
  find_fp("roundfoot-hipmass", 1, set, 1, NULL, &b);
  diag_fp("compass", &a);
  diag_fp("roundfoot-hipmass M=0", &b);
  tap_ok(a.converged && b.converged && vdist(3, a.v, b.v) < 1e-8,
         "roundfoot-hipmass with M = 0 reproduces compass.xml's fixed point (|dv| = %.3g, tol 1e-8)",
         a.converged && b.converged ? vdist(3, a.v, b.v) : NAN);
  tap_ok(a.converged && b.converged && fabs(a.res.max_abs - b.res.max_abs) < 1e-6,
         "roundfoot-hipmass with M = 0: spectral radius %.8f vs compass %.8f", b.res.max_abs,
         a.res.max_abs);
}

/* Equal legs in model 5: two-step fixed point = one-step one. */
static void test_equal_legs(void)
{
  static const char *const set[] = {"m2=1", "c2=0.1", "I2=0.01", "w2=0"};
  fp one, two, comp;
  find_fp("asymmetric", 4, set, 1, NULL, &one);
  find_fp("asymmetric", 4, set, 2, NULL, &two);
  find_fp("compass", 0, NULL, 1, NULL, &comp);
  diag_fp("asymmetric equal legs, 1 step", &one);
  diag_fp("asymmetric equal legs, 2 steps", &two);
  int ok = one.converged && two.converged;
  tap_ok(ok && vdist(3, one.v, two.v) < 1e-8,
         "asymmetric with equal legs: two-step fixed point = one-step fixed point (|dv| = %.3g)",
         ok ? vdist(3, one.v, two.v) : NAN);
  tap_ok(ok && comp.converged && vdist(3, one.v, comp.v) < 1e-8,
         "asymmetric with equal legs: one-step fixed point = compass.xml's (|dv| = %.3g)",
         ok && comp.converged ? vdist(3, one.v, comp.v) : NAN);
  /* the two-step map's eigenvalues are the squares of the one-step ones */
  double r1 = one.res.max_abs, r2 = two.res.max_abs;
  tap_ok(ok && fabs(r2 - r1 * r1) < 1e-5,
         "asymmetric with equal legs: spectral radius of the two-step map %.8f = (%.8f)^2", r2, r1);
  fp asym;
  find_fp("asymmetric", 0, NULL, 2, NULL, &asym);
  tap_ok(asym.converged && vdist(3, asym.v, comp.v) > 1e-3,
         "asymmetric (default, unequal legs): its two-step gait differs from the symmetric one "
         "(|dv| = %.3g)", asym.converged ? vdist(3, asym.v, comp.v) : NAN);
}

/* Kneed walker with locked knees = compass walker with the same mass
 * distribution (roundfoot-hipmass with r = 0 and the legs' m, c, I). */
static void test_kneed_locked(void)
{
  /* massive shanks, then massless ones (M̄ singular: the latched knee stops
   * fix the shank angles) */
  for (int k = 0; k < 2; k++) {
    const double mt = 0.5, ms = k == 0 ? 0.05 : 0.0, b2 = 0.325, lt = 0.5, b1 = 0.125;
    double m = mt + ms, c = (mt * b2 + ms * (lt + b1)) / m;
    double I = mt * (b2 - c) * (b2 - c) + ms * (lt + b1 - c) * (lt + b1 - c);
    char sm[64], sc[64], sI[64], sms[64];
    snprintf(sm, sizeof sm, "m=%.17g", m);
    snprintf(sc, sizeof sc, "c=%.17g", c);
    snprintf(sI, sizeof sI, "I=%.17g", I);
    snprintf(sms, sizeof sms, "ms=%g", ms);
    const char *const cset[] = {"r=0", "l=1", "M=0.5", "gamma=0.0504", "w=0", sm, sc, sI};
    const char *const kset[] = {sms};
    fp a, b;
    const double guess[3] = {0.2381, -1.1014, -0.0399};
    find_fp("roundfoot-hipmass", 8, cset, 1, guess, &a);
    /* both knees latched for good (liftoff="hold" without release) */
    find_fp("../tests/models/tk-locked", 1, kset, 1, guess, &b);
    diag_fp("compass with the kneed walker's legs", &a);
    diag_fp(sms, &b);
    tap_ok(a.converged, "compass walker with the kneed walker's mass distribution (%s) walks", sms);
    tap_ok(a.converged && b.converged && vdist(3, a.v, b.v) < 1e-8,
           "kneed walker with locked knees (%s) reproduces the compass walker (|dv| = %.3g, tol 1e-8)",
           sms, a.converged && b.converged ? vdist(3, a.v, b.v) : NAN);
  }
}

/* The kneed walker's step phases with the thesis' initial state (d = 0).
 * Without a lock the stance knee's stop force is tensile at t = 0; with a
 * torque pressing only the stance knee into its stop (kstance, which does no
 * work while the knee is locked) the swing knee unlocks at t = 0, swings and
 * strikes its stop, as in Hsu Chen (2007). */
typedef struct kneed_obs {
  int knee1, knee2, foot1;
  double f_min3;          /* min stance-knee stop force in the three-link phase */
  double t_release2;      /* lift-off of the swing knee */
  double t_strike2;       /* knee strike */
  int stance_after_strike; /* knee1 enforced just after the knee strike */
} kneed_obs;

static int kneed_observer(void *ctx, const mbd_model *m, const mbd_data *d, const mbd_event *ev)
{
  kneed_obs *o = ctx;
  if (!ev) {
    if (d->active[o->foot1] && d->active[o->knee1] && !d->active[o->knee2]) {
      double f = d->lambda[m->contacts[o->knee1].comp0];
      if (f < o->f_min3) o->f_min3 = f;
    }
    return 0;
  }
  if (ev->phase != 1) return 0;
  if (ev->kind == MBD_EV_LIFTOFF && ev->contact == o->knee2 && !(o->t_release2 >= 0))
    o->t_release2 = ev->t;
  if (ev->kind == MBD_EV_IMPACT && ev->contact == o->knee2 && !(o->t_strike2 >= 0)) {
    o->t_strike2 = ev->t;
    o->stance_after_strike = d->active[o->knee1];
    return 1;
  }
  return 0;
}

static void test_kneed_phases(void)
{
  mbd_err err;
  mbd_model *m = load("kneed", 0, NULL, &err);
  mbd_data *d = m ? mbd_data_alloc(m, &err) : NULL;
  int rc = d ? mbd_initial_state(m, d, &err) : -1;
  if (rc == MBD_OK) rc = mbd_forward(m, d, &err);
  int k1 = m ? mbd_model_find_contact(m, "knee1") : -1;
  double f0 = rc == MBD_OK && k1 >= 0 ? d->lambda[m->contacts[k1].comp0] : NAN;
  tap_ok(f0 < -0.05 && f0 > -0.1,
         "kneed (thesis state, no lock): stance-knee stop force at t = 0 is tensile, "
         "%.6f N m (the knee would flex: the thesis' gait needs a bilateral stance lock)", f0);
  mbd_data_free(d);
  mbd_model_free(m);

  /* with the knee latches of the model (liftoff="hold", released with the
   * foot of their leg): the swing knee is free after heel strike, strikes its
   * stop and latches; the stance knee stays latched through the knee strike */
  m = load("kneed", 0, NULL, &err);
  d = m ? mbd_data_alloc(m, &err) : NULL;
  mbd_sim_opts so;
  mbd_sim_opts_default(&so);
  mbd_sim *s = d ? mbd_sim_alloc(m, &so, &err) : NULL;
  kneed_obs o = {-1, -1, -1, INFINITY, -1, -1, -1};
  mbd_sim_result r;
  memset(&r, 0, sizeof r);
  rc = s ? mbd_initial_state(m, d, &err) : -1;
  int free_at_start = 0;
  if (rc == MBD_OK) {
    o.knee1 = mbd_model_find_contact(m, "knee1");
    o.knee2 = mbd_model_find_contact(m, "knee2");
    o.foot1 = mbd_model_find_contact(m, "foot1");
    free_at_start = d->active[o.knee1] && !d->active[o.knee2];
    mbd_sim_set_observer(s, kneed_observer, &o);
    rc = mbd_sim_run(s, d, 1, 2.0, &r, &err);
  }
  tap_diag("kneed: knee strike at t = %.6f, stance knee latched after it: %d", o.t_strike2,
           o.stance_after_strike);
  tap_ok(rc == MBD_OK && free_at_start, "kneed: after heel strike the stance knee is latched, the swing knee free");
  tap_ok(rc == MBD_OK && o.t_strike2 > 0.3 && o.t_strike2 < 0.4,
         "kneed: the swing knee strikes its stop at t = %.4f s", o.t_strike2);
  tap_ok(o.stance_after_strike == 1, "kneed: the stance knee stays latched through the knee strike");
  mbd_sim_free(s);
  mbd_data_free(d);
  mbd_model_free(m);
}

/* Rimless wheel vs its closed form. */
static double rimless_closed(double g, double l, double M, double J, double alpha, double gam,
                             double *eig)
{
  double eta = (M * l * l * cos(2 * alpha) + J) / (M * l * l + J);
  double K = 4 * M * g * l * sin(alpha) * sin(gam) / (M * l * l + J);
  *eig = eta * eta;
  return -eta * sqrt(K / (1 - eta * eta));
}

static void test_rimless(void)
{
  const double alpha = PI / 8, gam = 0.08, g = 9.81, l = 1.0;
  for (int k = 0; k < 2; k++) {
    double J = k == 0 ? 0.0 : 0.05;
    char sJ[64];
    snprintf(sJ, sizeof sJ, "J=%g", J);
    const char *const set[] = {"n=8", "gamma=0.08", "g=9.81", "l=1", "M=1", sJ};
    double eig, w = rimless_closed(g, l, 1.0, J, alpha, gam, &eig);
    if (k == 0)
      tap_near(w, -sqrt(4 * g / l * sin(alpha) * sin(gam)) / tan(2 * alpha), 1e-14,
               "rimless closed form at J = 0 is -cot(2 alpha) sqrt(4 g/l sin alpha sin gamma)");
    fp f;
    find_fp("rimless", 6, set, 1, NULL, &f);
    diag_fp(sJ, &f);
    /* J = 0 (a point-mass hub): M̄ is singular, the stance constraint fixes
     * theta (the engine's M̄ + s DᵀD path); J > 0: M̄ itself */
    int ok1 = f.converged && fabs(f.v[0] - w) < 1e-8;
    int ok2 = f.converged && fabs(f.res.re[0] - eig) < 1e-6 && fabs(f.res.im[0]) == 0.0;
    tap_ok(ok1, "rimless wheel (%s): fixed point %.12g vs closed form %.12g (tol 1e-8)", sJ,
           f.converged ? f.v[0] : NAN, w);
    tap_ok(ok2, "rimless wheel (%s): eigenvalue %.10g vs eta^2 = %.10g", sJ,
           f.converged ? f.res.re[0] : NAN, eig);
  }
}

/* ---------------------------------------------------------------- energy */

static void energy_case(const char *name, size_t nset, const char *const *set, int steps,
                        double t_end, int min_steps, const char *todo)
{
  mbd_err err;
  mbd_model *m = load(name, nset, set, &err);
  if (!m) {
    tap_ok(0, "energy %s: load: %s", name, err.msg);
    return;
  }
  mbd_sim_opts o;
  mbd_sim_opts_default(&o);
  o.method = MBD_INTEG_DOPRI5;
  o.rtol = o.atol = 1e-12;
  o.dt = 1e-3;
  o.energy = 1;
  mbd_data *d = mbd_data_alloc(m, &err);
  mbd_sim *s = d ? mbd_sim_alloc(m, &o, &err) : NULL;
  mbd_sim_result r;
  memset(&r, 0, sizeof r);
  int rc = s ? mbd_initial_state(m, d, &err) : -1;
  if (rc == MBD_OK) rc = mbd_sim_run(s, d, steps, t_end, &r, &err);
  char what[1024];
  snprintf(what, sizeof what, "energy %s%s%s: drift per mode %.3g J over %d steps, t = %.3f s (%s; dopri 1e-12)",
           name, nset ? " " : "", nset ? set[nset - 1] : "", r.drift_max, r.steps, r.t,
           rc == MBD_OK ? mbd_outcome_name(r.outcome) : err.msg);
  int ok = rc == MBD_OK && r.drift_max < 1e-10 && r.steps >= min_steps && r.t > 0.3;
  if (todo) todo_ok(ok, todo, "%s", what);
  else tap_ok(ok, "%s", what);
  mbd_sim_free(s);
  mbd_data_free(d);
  mbd_model_free(m);
}

static void test_energy(void)
{
  static const char *const none[] = {NULL};
  static const char *const rim[] = {"J=0.05"};
  static const char *const rim0[] = {"J=0"};
  energy_case("compass", 0, none, 3, INFINITY, 3, NULL);
  energy_case("simplest", 0, none, 3, INFINITY, 3, NULL);
  energy_case("goswami", 0, none, 3, INFINITY, 3, NULL);
  energy_case("roundfoot-hipmass", 0, none, 3, INFINITY, 3, NULL);
  energy_case("asymmetric", 0, none, 3, INFINITY, 3, NULL);
  energy_case("hipspring", 0, none, 3, INFINITY, 3, NULL);
  energy_case("../tests/models/tk-locked", 0, none, 3, INFINITY, 3, NULL);
  /* knee strikes and latch releases conserve energy between the impacts */
  energy_case("kneed", 0, none, 3, INFINITY, 3, NULL);
  energy_case("rimless", 1, rim, 3, INFINITY, 3, NULL);
  energy_case("rimless", 1, rim0, 3, INFINITY, 3, NULL);
}

int main(void)
{
  test_gaits();
  test_simplest();
  test_goswami();
  test_round_to_point();
  test_hipmass_zero();
  test_equal_legs();
  test_kneed_locked();
  test_kneed_phases();
  test_rimless();
  test_energy();
  return tap_done();
}
