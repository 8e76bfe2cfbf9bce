/* tests/test_multifloor.c — the multi-floor step map (libmbd/gait/
 * multifloor.c, issue 18): the K maps S(v, hp, h_b) from one shared stance
 * phase against K separate mbd_gait_map_floor calls, bit for bit (S, the
 * return code, every field of the step information, the error message), on
 * the paper's walker, the hip-spring walker, the rimless wheel and the kneed
 * walker; at the fixed point and states near and far from it (falls before
 * some levels' strike and after others), steps up and down, heights the
 * next contact is undefined at (a floor above the leg, one far below, not
 * finite), a short time limit (timeouts), RK4 and DOPRI5, the reduced
 * equations and MBD_REDUCE=0, and friction limits (mu: slips).
 * The share of maps made by forks of the shared run is checked too, so that
 * a silent fall back to the separate maps fails. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/gait/multifloor.h"
#include "libmbd/mbd.h"
#include "tests/tap.h"

static mbd_model *load(const char *dir, const char *name, int reduce)
{
  char path[4096];
  mbd_err err;
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/%s/%s.xml", src ? src : MBD_SRCDIR, dir, name);
  setenv("MBD_REDUCE", reduce ? "1" : "0", 1);
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  unsetenv("MBD_REDUCE");
  if (!m) tap_diag("load %s: %s", name, err.msg);
  return m;
}

static unsigned long long rng = 88172645463325252ULL;
static double urand(void)   /* xorshift64: in [-1, 1) */
{
  rng ^= rng << 13;
  rng ^= rng >> 7;
  rng ^= rng << 17;
  return (double)(rng >> 11) * 0x1.0p-52 - 1.0;
}

static int same_bits(const void *a, const void *b, size_t n) { return memcmp(a, b, n) == 0; }

static int same_info(const mbd_step_info *a, const mbd_step_info *b)
{
  return a->outcome == b->outcome && a->fail == b->fail && a->section_var == b->section_var &&
         same_bits(&a->period, &b->period, sizeof(double)) && same_bits(&a->length, &b->length, sizeof(double)) &&
         same_bits(&a->t_fail, &b->t_fail, sizeof(double)) &&
         same_bits(&a->section_diff, &b->section_diff, sizeof(double)) &&
         same_bits(&a->section_after, &b->section_after, sizeof(double)) &&
         same_bits(&a->section_completed, &b->section_completed, sizeof(double));
}

#define KMAX 24

typedef struct tally {
  long maps, differ, outcomes[16], errors;
} tally;

/* the K maps from (v, hp) both ways; differences counted */
static int compare(mbd_gait *g, mbd_gait_floors *f, const double *v, double hp, int K, const double *h, tally *t,
                   const char *what)
{
  int nv = mbd_gait_nv(g), rc[KMAX], bad = 0;
  double sv[KMAX * 8], s1[8];
  mbd_step_info info[KMAX], i1;
  mbd_err errs[KMAX], e1, err;
  memset(errs, 0, sizeof errs);
  if (mbd_gait_map_floors(f, v, hp, K, h, sv, info, rc, errs, &err) != MBD_OK) {
    tap_diag("%s: mbd_gait_map_floors: %s", what, err.msg);
    return -1;
  }
  for (int b = 0; b < K; b++) {
    memset(&e1, 0, sizeof e1);
    memset(s1, 0, sizeof s1);
    int r1 = mbd_gait_map_floor(g, v, hp, h[b], s1, &i1, &e1);
    int ok = r1 == rc[b] && same_info(&i1, &info[b]) &&
             (r1 != MBD_OK || i1.outcome != MBD_OUT_COMPLETED || same_bits(s1, sv + b * nv, (size_t)nv * sizeof(double))) &&
             (r1 == MBD_OK ? 1 : e1.code == errs[b].code && strcmp(e1.msg, errs[b].msg) == 0);
    t->maps++;
    if (r1 != MBD_OK) t->errors++;
    else t->outcomes[i1.outcome & 15]++;
    if (!ok) {
      t->differ++;
      if (bad++ < 3)
        tap_diag("%s: level %d (h = %g, hp = %g): separate rc %d %s t_fail %.17g sv0 %.17g | shared rc %d %s "
                 "t_fail %.17g sv0 %.17g (%s | %s)",
                 what, b, h[b], hp, r1, mbd_outcome_name(i1.outcome), i1.t_fail, s1[0], rc[b],
                 mbd_outcome_name(info[b].outcome), info[b].t_fail, sv[b * nv], e1.msg, errs[b].msg);
    }
  }
  return 0;
}

/* the sanitizer build or MBD_TEST_LIGHT: fewer states a case (the same
 * checks, a quarter of the maps) */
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

/* many states and floors for one model and set of options */
static void run_case(const char *dir, const char *name, int reduce, int dopri, double tmax, double mu)
{
  char what[200];
  char mus[40] = "";
  if (mu > 0) snprintf(mus, sizeof mus, ", mu %g", mu);
  snprintf(what, sizeof what, "%s, %s, %s%s%s", name, reduce ? "reduced" : "MBD_REDUCE=0", dopri ? "dopri5 1e-8" : "rk4",
           tmax > 0 ? ", step time limit" : "", mus);
  mbd_model *m = load(dir, name, reduce);
  if (!m) {
    tap_ok(0, "%s: loads", what);
    return;
  }
  mbd_gait_opts o;
  mbd_err err;
  mbd_gait_opts_default(&o);
  if (dopri) {
    o.sim.method = MBD_INTEG_DOPRI5;
    o.sim.rtol = o.sim.atol = 1e-8;
  }
  if (tmax > 0) o.sim.step_time_max = tmax;
  mbd_gait *g = mbd_gait_alloc(m, &o, &err);
  mbd_gait_floors *f = g ? mbd_gait_floors_alloc(g, &err) : NULL;
  if (!f) {
    tap_ok(0, "%s: allocates (%s)", what, err.msg);
    mbd_gait_free(g);
    mbd_model_free(m);
    return;
  }
  int nv = mbd_gait_nv(g);
  double vs[8], v[8];
  for (int i = 0; i < m->np && mu > 0; i++)   /* the feet's friction coefficient */
    if (strcmp(m->p_names[i], "mu_f") == 0) mbd_gait_data(g)->p[i] = mu;
  mbd_fp_result fp;
  if (m->section.has_guess) memcpy(vs, m->section.guess, (size_t)nv * sizeof(double));
  else mbd_gait_initial_v(g, vs, &err);
  if (mbd_gait_fixedpoint(g, vs, &fp, NULL, NULL, &err) != MBD_OK) tap_diag("%s: no fixed point: %s", what, err.msg);
  /* levels: the chain's (slices of N(0, σ²)), large steps both ways, a
   * floor above the leg, one far below, and (with K = 24) not finite */
  double h[KMAX];
  int K = 0;
  for (int i = 0; i < 12; i++) h[K++] = 0.003 * (i - 5.5) / 5.5;
  h[K++] = 0.02;
  h[K++] = -0.02;
  h[K++] = 0.06;
  h[K++] = -0.06;
  h[K++] = 0.5;
  h[K++] = -0.3;
  h[K++] = 0.0;
  h[K++] = 1e-12;
  h[K++] = 0.004;
  h[K++] = -0.004;
  h[K++] = NAN;
  h[K++] = INFINITY;
  tally t;
  memset(&t, 0, sizeof t);
  double hps[] = {0.0, 0.003, -0.003, 0.03};
  double scales[] = {0.0, 1e-4, 1e-3, 1e-2, 3e-2, 0.1, 0.3};
  int lt = light();
  for (int si = 0; si < 7; si++)
    for (int rep = 0; rep < (si == 0 || lt ? 1 : 3); rep++)
      for (int hi = 0; hi < (lt ? 2 : 4); hi++) {
        for (int i = 0; i < nv; i++) v[i] = vs[i] + scales[si] * urand() * fmax(0.2, fabs(vs[i]));
        if (compare(g, f, v, hps[hi], K, h, &t, what) != 0) t.differ++;
      }
  mbd_floors_stats st;
  mbd_gait_floors_stats(f, &st);
  tap_ok(t.differ == 0, "%s: %ld maps (%ld completed, %ld fail, %ld stopped, %ld timeout, %ld lost-contact, %ld slip, "
         "%ld errors) = the separate maps bit for bit (%ld differ)", what, t.maps, t.outcomes[MBD_OUT_COMPLETED],
         t.outcomes[MBD_OUT_FAIL], t.outcomes[MBD_OUT_STOPPED], t.outcomes[MBD_OUT_TIMEOUT],
         t.outcomes[MBD_OUT_LOST_CONTACT], t.outcomes[MBD_OUT_SLIP], t.errors, t.differ);
  tap_diag("%s: %ld calls, %ld maps: %ld forks (%ld dropped), %ld separate, %ld leader steps", what, st.calls, st.maps,
           st.forks, st.dropped, st.separate, st.leader_steps);
  /* only the two non-finite heights of every call are made separately */
  tap_ok(st.separate == 2 * st.calls && st.forks > st.dropped,
         "%s: shared: %ld of %ld maps made separately (the non-finite heights: %ld)", what, st.separate, st.maps,
         2 * st.calls);
  if (mu > 0) tap_ok(t.outcomes[MBD_OUT_SLIP] > 0, "%s: %ld slips among them", what, t.outcomes[MBD_OUT_SLIP]);
  mbd_gait_floors_free(f);
  mbd_gait_free(g);
  mbd_model_free(m);
}

int main(void)
{
  run_case("models", "compass", 1, 0, 0, 0);
  run_case("models", "compass", 0, 0, 0, 0);
  run_case("models", "compass", 1, 1, 0, 0);
  run_case("models", "compass", 0, 1, 0, 0);
  run_case("models", "compass", 1, 0, 0.3, 0);
  run_case("models", "hipspring", 1, 0, 0, 0);
  run_case("models", "hipspring", 1, 1, 0, 0);
  run_case("models", "rimless", 1, 0, 0, 0);
  run_case("models", "rimless", 1, 1, 0.2, 0);
  run_case("models", "kneed", 1, 0, 0, 0);
  run_case("tests/models", "fr-compass", 1, 0, 0, 0.15);   /* slips */
  run_case("tests/models", "fr-compass", 1, 1, 0, 0.13);
  return tap_done();
}
