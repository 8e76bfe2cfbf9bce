/* tests/test_api.c — the public C API (libmbd/mbd.h) through the shared
 * library, compiled with that header alone (no internal header, no
 * -DMBD_INTERNAL_API): every function, and every error path — a bad file, a
 * bad XML string, unknown names, wrong sizes, NULL handles and arrays, bad
 * option values, a callback that stops the run, arrays too small, the cancel
 * hook in every long call of an analysis.  The
 * numbers are the paper's (Wisse & Schwab 2005, Table 2 and the eigenvalues
 * 0.65, 0.22 ± 0.30i) and those mbd-run gives for the same model. */
#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

#ifdef MBD_UTIL_ERR_H
#error "test_api must see the public header alone"
#endif

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

static char compass[4096], pendulum[4096], friction[4096], rocker[4096];

static int has(const mbd_err *e, int code, const char *text)
{
  int ok = e->code == code && strstr(e->msg, text) != NULL;
  if (!ok) tap_diag("code %d (want %d), message: %s", e->code, code, e->msg);
  return ok;
}

static void test_versions_errors(void)
{
  tap_ok(strcmp(mbd_version(), MBD_VERSION) == 0, "mbd_version() = MBD_VERSION (%s)", mbd_version());
  tap_ok(mbd_api_version() == MBD_API_VERSION, "mbd_api_version() = MBD_API_VERSION (%d)",
         mbd_api_version());
  tap_ok(strcmp(mbd_strerror(MBD_ENAME), "unknown, duplicate or circular name") == 0 &&
         strcmp(mbd_strerror(12345), "unknown error code") == 0, "mbd_strerror");
}

static void test_load_errors(void)
{
  mbd_err err;
  const char *bad_set[] = {"nosuch=1"};
  const char *xml_bad = "<model name=\"x\"><param name=\"a\" value=\"1\"/>\n<body name=\"b\">";
  memset(&err, 0, sizeof err);
  tap_ok(mbd_model_open("/nonexistent/model.xml", 0, NULL, &err) == NULL &&
         has(&err, MBD_EIO, "/nonexistent/model.xml"), "a missing file: NULL, MBD_EIO naming it");
  tap_ok(mbd_model_open(NULL, 0, NULL, &err) == NULL && has(&err, MBD_EINVAL, "NULL"),
         "a NULL file name: MBD_EINVAL");
  tap_ok(mbd_model_open(compass, 1, bad_set, &err) == NULL && has(&err, MBD_ENAME, "nosuch"),
         "an override of an unknown parameter: MBD_ENAME naming it");
  tap_ok(mbd_model_open(compass, 1, NULL, &err) == NULL && has(&err, MBD_EINVAL, "set is NULL"),
         "n_set = 1 with set NULL: MBD_EINVAL");
  tap_ok(mbd_model_open_string(xml_bad, 0, "mem.xml", 0, NULL, &err) == NULL &&
         has(&err, MBD_EXML, "mem.xml:2"), "malformed XML from a string: MBD_EXML with name:line (%s)",
         err.msg);
  tap_ok(mbd_model_open_string("<model name=\"x\"><bogus/></model>", 0, NULL, 0, NULL, &err) == NULL &&
         has(&err, MBD_ESCHEMA, "<string>:1") && strstr(err.msg, "bogus"),
         "an XML string against the schema: MBD_ESCHEMA naming <string>, line and element (%s)",
         err.msg);
  tap_ok(mbd_model_open_string(NULL, 0, NULL, 0, NULL, &err) == NULL && has(&err, MBD_EINVAL, "NULL"),
         "a NULL string: MBD_EINVAL");
  {
    mbd_model *m = mbd_model_open(compass, 0, NULL, NULL);
    tap_ok(m != NULL && mbd_model_open("/nonexistent.xml", 0, NULL, NULL) == NULL,
           "err may be NULL (success and failure)");
    mbd_model_close(m);
  }
  mbd_model_close(NULL);
  tap_ok(mbd_model_name(NULL) == NULL && mbd_model_dim(NULL) == -1 &&
         mbd_model_count(NULL, MBD_COORD) == -1 && mbd_model_index(NULL, MBD_PARAM, "g") == -1 &&
         mbd_model_section_var(NULL, 0) == -1 && isnan(mbd_model_param_default(NULL, 0)) &&
         mbd_model_name_of(NULL, MBD_COORD, 0, (char[8]){0}, 8) == -1,
         "a NULL model: -1, NULL or NaN, no crash (and mbd_model_close(NULL))");
}

static void test_names(const mbd_model *m)
{
  char buf[64], small[4];
  int n;
  tap_ok(strcmp(mbd_model_name(m), "compass-round-feet") == 0 && mbd_model_dim(m) == 2,
         "name and dimension");
  tap_ok(mbd_model_count(m, MBD_COORD) == 4 && mbd_model_count(m, MBD_STATE) == 8 &&
         mbd_model_count(m, MBD_PARAM) == 8 && mbd_model_count(m, MBD_CONTACT) == 2 &&
         mbd_model_count(m, MBD_SECTION) == 3 && mbd_model_count(m, (mbd_item)99) == -1,
         "counts: 4 coordinates, 8 states, 8 parameters, 2 contacts, 3 section variables");
  n = mbd_model_index(m, MBD_COORD, "phi2");
  tap_ok(n >= 0 && mbd_model_name_of(m, MBD_COORD, n, buf, sizeof buf) == 4 && strcmp(buf, "phi2") == 0,
         "coordinate phi2: index %d and back", n);
  n = mbd_model_index(m, MBD_STATE, "phi2'");
  tap_ok(n >= 4 && mbd_model_name_of(m, MBD_STATE, n, buf, sizeof buf) == 5 && strcmp(buf, "phi2'") == 0,
         "state phi2': index %d and back", n);
  tap_ok(mbd_model_name_of(m, MBD_SECTION, 0, buf, sizeof buf) == 4 && strcmp(buf, "phi1") == 0 &&
         mbd_model_name_of(m, MBD_SECTION, 1, buf, sizeof buf) == 5 && strcmp(buf, "phi1'") == 0 &&
         mbd_model_name_of(m, MBD_SECTION, 2, buf, sizeof buf) == 5 && strcmp(buf, "phi2'") == 0,
         "section variables phi1, phi1', phi2' (Table 2)");
  tap_ok(mbd_model_index(m, MBD_SECTION, "phi2'") == 2 && mbd_model_index(m, MBD_SECTION, "phi2") == -1 &&
         mbd_model_section_var(m, 2) == mbd_model_index(m, MBD_STATE, "phi2'") &&
         mbd_model_section_var(m, 3) == -1, "section indices");
  n = mbd_model_index(m, MBD_PARAM, "gamma");
  tap_ok(n >= 0 && mbd_model_param_default(m, n) == 0.01 && isnan(mbd_model_param_default(m, 99)),
         "parameter gamma: default 0.01 (Table 1)");
  tap_ok(mbd_model_index(m, MBD_CONTACT, "foot2") >= 0 && mbd_model_index(m, MBD_CONTACT, "foot9") == -1 &&
         mbd_model_index(m, MBD_PARAM, "nosuch") == -1 && mbd_model_index(m, MBD_PARAM, NULL) == -1,
         "contact foot2; unknown and NULL names -1");
  tap_ok(mbd_model_name_of(m, MBD_COORD, 0, small, sizeof small) == 2 ||
         (mbd_model_name_of(m, MBD_COORD, 0, small, sizeof small) >= 3 && strlen(small) == 3),
         "a small buffer: truncated, NUL-terminated, the full length returned");
  tap_ok(mbd_model_name_of(m, MBD_COORD, 4, buf, sizeof buf) == -1 &&
         mbd_model_name_of(m, MBD_COORD, -1, buf, sizeof buf) == -1 &&
         mbd_model_name_of(m, MBD_COORD, 0, NULL, 8) == -1 && mbd_model_name_of(m, MBD_COORD, 0, NULL, 0) > 0,
         "index out of range, NULL buffer: -1; size 0: the length only");
}

typedef struct stop_ctx {
  int samples, impacts_before, impacts_after, stop_after;
  double last_t;
  int monotone;
} stop_ctx;

static int on_sample(void *vctx, const mbd_state *s, int kind, int contact)
{
  stop_ctx *c = vctx;
  double t = mbd_state_time(s);
  if (t < c->last_t) c->monotone = 0;
  c->last_t = t;
  c->samples++;
  if (kind == MBD_SAMPLE_IMPACT_BEFORE && contact >= 0) c->impacts_before++;
  if (kind == MBD_SAMPLE_IMPACT_AFTER && contact >= 0) c->impacts_after++;
  return c->stop_after > 0 && c->impacts_after >= c->stop_after;
}

static void test_state(const mbd_model *m)
{
  mbd_err err;
  mbd_state *s = mbd_state_new(m, &err);
  double q[4], qd[4], p[8], lam[16], act[2], x;
  int iphi1 = mbd_model_index(m, MBD_COORD, "phi1"), iphi2 = mbd_model_index(m, MBD_COORD, "phi2");
  int ixh = mbd_model_index(m, MBD_COORD, "xh"), iyh = mbd_model_index(m, MBD_COORD, "yh");
  int outcome = 0, steps = 0, nl;
  memset(&err, 0, sizeof err);
  if (!tap_ok(s != NULL, "mbd_state_new")) return;
  tap_ok(mbd_state_model(s) == m && mbd_state_model(NULL) == NULL, "mbd_state_model");
  tap_ok(mbd_state_size(s, MBD_VEC_Q) == 4 && mbd_state_size(s, MBD_VEC_QD) == 4 &&
         mbd_state_size(s, MBD_VEC_PARAMS) == 8 && mbd_state_size(s, MBD_VEC_ACTIVE) == 2 &&
         mbd_state_size(s, MBD_VEC_LAMBDA) >= 2 && mbd_state_size(s, (mbd_vec)9) == -1 &&
         mbd_state_size(NULL, MBD_VEC_Q) == -1, "vector sizes");
  nl = mbd_state_size(s, MBD_VEC_LAMBDA);
  tap_ok(mbd_state_get(s, MBD_VEC_Q, q, 4, &err) == MBD_OK &&
         mbd_state_get(s, MBD_VEC_QD, qd, 4, &err) == MBD_OK, "get q and qd");
  /* Table 2, the dependent initial conditions from wse_dep (the sign of x_h
   * as doc/tutorial.md explains: x along the slope, the foothold at 0) */
  tap_ok(fabs(q[iphi1] - 0.2015) < 1e-9 && fabs(q[iphi2] + 0.2015) < 1e-9 &&
         fabs(fabs(q[ixh]) - 0.0802) < 5e-5 && fabs(q[iyh] - 0.3939) < 5e-5,
         "initial state: phi1 %.4f phi2 %.4f |xh| %.4f yh %.4f (Table 2)", q[iphi1], q[iphi2],
         fabs(q[ixh]), q[iyh]);
  tap_ok(fabs(qd[ixh] - 0.5535) < 2e-4 && fabs(qd[iyh] - 0.0844) < 2e-4,
         "initial rates: xh' %.4f yh' %.4f (Table 2)", qd[ixh], qd[iyh]);
  tap_ok(mbd_state_get(s, MBD_VEC_ACTIVE, act, 2, &err) == MBD_OK &&
         act[mbd_model_index(m, MBD_CONTACT, "foot1")] == 1.0 &&
         act[mbd_model_index(m, MBD_CONTACT, "foot2")] == 0.0, "foot1 active, foot2 not");
  /* sizes, NULLs, names */
  tap_ok(mbd_state_get(s, MBD_VEC_Q, q, 3, &err) == MBD_EINVAL && has(&err, MBD_EINVAL, "q has 3 values"),
         "get q with a wrong size: MBD_EINVAL (%s)", err.msg);
  tap_ok(mbd_state_set(s, MBD_VEC_QD, qd, 5, &err) == MBD_EINVAL, "set qd with a wrong size");
  tap_ok(mbd_state_get(s, MBD_VEC_Q, NULL, 4, &err) == MBD_EINVAL && has(&err, MBD_EINVAL, "NULL"),
         "get into NULL: MBD_EINVAL");
  tap_ok(mbd_state_get(NULL, MBD_VEC_Q, q, 4, &err) == MBD_EINVAL && has(&err, MBD_EINVAL, "state is NULL") &&
         mbd_state_set(NULL, MBD_VEC_Q, q, 4, &err) == MBD_EINVAL, "get/set on a NULL state");
  tap_ok(mbd_state_set(s, MBD_VEC_LAMBDA, lam, (size_t)nl, &err) == MBD_EINVAL &&
         mbd_state_get(s, (mbd_vec)9, q, 4, &err) == MBD_EINVAL, "lambda cannot be set; unknown vector");
  {
    double bad[4] = {0, NAN, 0, 0};
    tap_ok(mbd_state_set(s, MBD_VEC_Q, bad, 4, &err) == MBD_ENONFINITE, "set a NaN: MBD_ENONFINITE");
  }
  tap_ok(mbd_state_get_param(s, "gamma", &x, &err) == MBD_OK && x == 0.01, "get_param gamma");
  tap_ok(mbd_state_set_param(s, "nosuch", 1.0, &err) == MBD_ENAME && has(&err, MBD_ENAME, "nosuch") &&
         mbd_state_get_param(s, "nosuch", &x, &err) == MBD_ENAME, "unknown parameter: MBD_ENAME naming it");
  tap_ok(mbd_state_set_param(s, NULL, 1.0, &err) == MBD_EINVAL &&
         mbd_state_get_param(s, "g", NULL, &err) == MBD_EINVAL &&
         mbd_state_set_param(s, "g", INFINITY, &err) == MBD_ENONFINITE &&
         mbd_state_set_param(NULL, "g", 1, &err) == MBD_EINVAL &&
         mbd_state_get_param(NULL, "g", &x, &err) == MBD_EINVAL, "NULL names, values and states; inf");
  tap_ok(mbd_state_set_option(s, "method", "euler", &err) == MBD_EINVAL &&
         mbd_state_set_option(s, "dt", "fast", &err) == MBD_EINVAL &&
         mbd_state_set_option(s, "dt", "-1e-3", &err) == MBD_EINVAL &&
         mbd_state_set_option(s, "speed", "1", &err) == MBD_ENAME && has(&err, MBD_ENAME, "speed") &&
         mbd_state_set_option(s, NULL, "1", &err) == MBD_EINVAL &&
         mbd_state_set_option(NULL, "dt", "1e-3", &err) == MBD_EINVAL,
         "bad options: MBD_EINVAL / MBD_ENAME");
  tap_ok(isnan(mbd_state_time(NULL)) && mbd_state_time(s) == 0.0 &&
         mbd_state_set_time(s, NAN, &err) == MBD_ENONFINITE && mbd_state_set_time(NULL, 0, &err) == MBD_EINVAL,
         "time");
  /* a callback that stops the run after two impacts */
  {
    stop_ctx c = {0, 0, 0, 2, -1.0, 1};
    int rc = mbd_state_simulate(s, 10, INFINITY, on_sample, &c, &outcome, &steps, &err);
    tap_ok(rc == MBD_OK && outcome == MBD_RUN_COMPLETED && c.impacts_after == 2 && steps == 2 &&
           c.impacts_before == 2 && c.monotone && c.samples > 800,
           "a callback stops the run after 2 impacts of 10 (%d samples, %d steps, t = %.4f)", c.samples,
           steps, mbd_state_time(s));
    tap_ok(fabs(mbd_state_time(s) - 0.9004) < 1e-3, "stopped at the second impact, t = %.6f",
           mbd_state_time(s));
  }
  /* the same walk on: 10 steps from the start */
  tap_ok(mbd_state_reset(s, &err) == MBD_OK && mbd_state_time(s) == 0.0, "reset");
  {
    int rc = mbd_state_simulate(s, 10, INFINITY, NULL, NULL, &outcome, &steps, &err);
    tap_ok(rc == MBD_OK && outcome == MBD_RUN_COMPLETED && steps == 10,
           "10 steps without a callback: %s", mbd_run_outcome_name(outcome));
    tap_ok(mbd_state_get(s, MBD_VEC_LAMBDA, lam, (size_t)nl, &err) == MBD_OK, "lambda after the run");
  }
  tap_ok(mbd_state_simulate(NULL, 1, 1.0, NULL, NULL, &outcome, NULL, &err) == MBD_EINVAL &&
         outcome == MBD_RUN_ERROR, "simulate a NULL state");
  tap_ok(mbd_state_simulate(s, 1, NAN, NULL, NULL, NULL, NULL, &err) == MBD_EINVAL, "t_end NaN");
  tap_ok(strcmp(mbd_run_outcome_name(MBD_RUN_FAIL), "fail") == 0 &&
         strcmp(mbd_run_outcome_name(MBD_RUN_TIME_LIMIT), "time-limit") == 0 &&
         strcmp(mbd_run_outcome_name(0), "unknown") == 0, "outcome names");
  /* into arrays: one step, dopri5 */
  {
    enum { CAP = 4000 };
    double *t = malloc(CAP * sizeof *t), *qa = malloc(CAP * 4 * sizeof *qa);
    double *qda = malloc(CAP * 4 * sizeof *qda), *la = malloc((size_t)CAP * (size_t)nl * sizeof *la);
    size_t n = 0;
    int rc;
    mbd_state_reset(s, &err);
    tap_ok(mbd_state_set_option(s, "method", "dopri5", &err) == MBD_OK &&
           mbd_state_set_option(s, "rtol", "1e-12", &err) == MBD_OK &&
           mbd_state_set_option(s, "atol", "1e-12", &err) == MBD_OK, "options method, rtol, atol");
    rc = mbd_state_simulate_into(s, 1, INFINITY, CAP, t, qa, qda, la, &n, &outcome, &err);
    tap_ok(rc == MBD_OK && outcome == MBD_RUN_COMPLETED && n > 10 && t[0] == 0.0 &&
           qa[iphi1] == 0.2015, "simulate_into: %zu samples, the first the initial state", n);
    tap_ok(n > 2 && fabs(t[n - 1] - 0.450117384197) < 1e-8,
           "the last sample at the heel strike t = %.12f (mbd-run: 0.45011738419727582)", t[n - 1]);
    mbd_state_reset(s, &err);
    rc = mbd_state_simulate_into(s, 1, INFINITY, 5, t, qa, NULL, NULL, &n, &outcome, &err);
    tap_ok(rc == MBD_ELIMIT && n == 5 && has(&err, MBD_ELIMIT, "5 samples"),
           "arrays too small: MBD_ELIMIT after 5 samples (%s)", err.msg);
    rc = mbd_state_simulate_into(NULL, 1, 1.0, CAP, t, NULL, NULL, NULL, &n, &outcome, &err);
    tap_ok(rc == MBD_EINVAL && n == 0, "simulate_into a NULL state");
    free(t);
    free(qa);
    free(qda);
    free(la);
  }
  /* section state: Table 2's independent values */
  {
    double v[3] = {0.2015, -1.4052, -1.1205};
    tap_ok(mbd_state_set_section(s, v, 3, &err) == MBD_OK && mbd_state_get(s, MBD_VEC_Q, q, 4, &err) == 0 &&
           mbd_state_get(s, MBD_VEC_QD, qd, 4, &err) == 0 && fabs(q[iphi2] + 0.2015) < 1e-9 &&
           fabs(q[iyh] - 0.3939) < 5e-5 && fabs(qd[iyh] - 0.0844) < 2e-4,
           "set_section: phi2 = -phi1, yh, yh' of Table 2");
    tap_ok(mbd_state_set_section(s, v, 2, &err) == MBD_EINVAL && mbd_state_set_section(s, NULL, 3, &err) == MBD_EINVAL &&
           mbd_state_set_section(NULL, v, 3, &err) == MBD_EINVAL, "set_section: wrong size, NULLs");
  }
  /* parameters as a vector; set q and the active flags */
  tap_ok(mbd_state_get(s, MBD_VEC_PARAMS, p, 8, &err) == MBD_OK, "get params");
  p[mbd_model_index(m, MBD_PARAM, "gamma")] = 0.0123;
  tap_ok(mbd_state_set(s, MBD_VEC_PARAMS, p, 8, &err) == MBD_OK && mbd_state_get_param(s, "gamma", &x, &err) == 0 &&
         x == 0.0123, "set params, read back by name");
  act[0] = act[1] = 1.0;
  tap_ok(mbd_state_set(s, MBD_VEC_ACTIVE, act, 2, &err) == MBD_OK && mbd_state_set(s, MBD_VEC_Q, q, 4, &err) == 0,
         "set active and q");
  tap_ok(mbd_state_linearize(NULL, NULL, 0, &nl, NULL, NULL, NULL, NULL, &err) == MBD_EINVAL, "linearize NULL");
  mbd_state_free(s);
  mbd_state_free(NULL);
  tap_ok(mbd_state_new(NULL, &err) == NULL && has(&err, MBD_EINVAL, "model is NULL"), "state of a NULL model");
}

/* a contact with mu: the run ends with the outcome slip.  At an impact
 * (tests/models/fr-compass.xml; mu 0.16 lies between the stance need 0.145
 * and the heel-strike need 0.166) the impact's samples are the last; in
 * stance (tests/models/fr-rocker.xml, mu 0.2 below its need 0.254) the
 * callback sees the slip (mbd-run simulate: t = 0.180246). */
static int count_slip(void *ctx, const mbd_state *s, int kind, int contact)
{
  (void)s;
  if (kind == MBD_SAMPLE_SLIP) *(int *)ctx = 100 + contact;
  return 0;
}

static void test_slip(void)
{
  mbd_err err;
  const char *set[] = {"mu_f=0.16"}, *set2[] = {"mu_f=0.2"};
  mbd_model *m = mbd_model_open(friction, 1, set, &err);
  mbd_state *s = m ? mbd_state_new(m, &err) : NULL;
  int outcome = 0, steps = -1, seen = -1, rc;
  if (tap_ok(s != NULL, "fr-compass loads")) {
    rc = mbd_state_simulate(s, 3, INFINITY, NULL, NULL, &outcome, &steps, &err);
    tap_ok(rc == MBD_OK && outcome == MBD_RUN_SLIP && strcmp(mbd_run_outcome_name(outcome), "slip") == 0 &&
           steps == 0 && fabs(mbd_state_time(s) - 0.450117) < 1e-6,
           "mu below the heel-strike need: outcome %s at t = %.6f", mbd_run_outcome_name(outcome),
           mbd_state_time(s));
  }
  mbd_state_free(s);
  mbd_model_close(m);
  m = mbd_model_open(rocker, 1, set2, &err);
  s = m ? mbd_state_new(m, &err) : NULL;
  if (tap_ok(s != NULL, "fr-rocker loads")) {
    rc = mbd_state_simulate(s, 0, 0.5, count_slip, &seen, &outcome, &steps, &err);
    tap_ok(rc == MBD_OK && outcome == MBD_RUN_SLIP && seen == 100 + mbd_model_index(m, MBD_CONTACT, "rim") &&
           fabs(mbd_state_time(s) - 0.180246) < 1e-6,
           "mu below the stance need: outcome %s, the callback saw the slip, t = %.6f",
           mbd_run_outcome_name(outcome), mbd_state_time(s));
  }
  mbd_state_free(s);
  mbd_model_close(m);
}

static void test_linearize(void)
{
  mbd_err err;
  mbd_model *m = mbd_model_open(pendulum, 0, NULL, &err);
  mbd_state *s = m ? mbd_state_new(m, &err) : NULL;
  double J[4], re[2], im[2], g = 9.81, ms = 1.385, c = 0.2735, I = 0.04137, w = sqrt(ms * g * c / (I + ms * c * c));
  int n = 0, st = -2, rc;
  if (!tap_ok(s != NULL, "lin-pendulum loads")) return;
  tap_ok(mbd_state_linearize(s, NULL, 0, &n, NULL, NULL, NULL, NULL, &err) == MBD_ELIMIT && n == 2,
         "linearize with no room: MBD_ELIMIT and n = 2");
  tap_ok(mbd_state_linearize(s, NULL, 2, &n, J, re, im, &st, &err) == MBD_OK && n == 2 &&
         fabs(im[0] - w) < 1e-12 && fabs(im[1] + w) < 1e-12 && fabs(re[0]) < 1e-12 &&
         fabs(J[1] + w * w) < 1e-10 && J[2] == 1.0 && st == 1,
         "hanging pendulum: J = [0 1; -w^2 0], eigenvalues +-i w (w = %.10f), neutral", w);
  rc = mbd_state_linearize(s, "theta=pi", 2, &n, J, re, im, &st, &err);
  tap_ok(rc == MBD_OK &&
         fabs(re[0] - w) < 1e-9 && fabs(re[1] + w) < 1e-9 && st == 2, "inverted: +-w, unstable");
  rc = mbd_state_linearize(s, "nosuch=1", 2, &n, J, re, im, &st, &err);
  tap_ok(rc == MBD_ENAME && st == -1,
         "linearize at an unknown coordinate: MBD_ENAME (%s)", err.msg);
  tap_ok(mbd_analysis_new(m, &err) == NULL && has(&err, MBD_EMODEL, "no <section>"),
         "an analysis of a model without a section: MBD_EMODEL");
  {
    double v[1] = {0};
    tap_ok(mbd_state_set_section(s, v, 1, &err) == MBD_EMODEL, "set_section without a section: MBD_EMODEL");
  }
  mbd_state_free(s);
  mbd_model_close(m);
}

static const double VSTAR[3] = {0.20154468886498741, -1.4051631608924215, -1.1204588165535949};

typedef struct sweep_rec {
  int calls, ok, stable, stop_at;
  double param[8], max_abs[8];
} sweep_rec;

static int on_point(void *vctx, int i, int n, double param, int ok, const double *v, const double *re,
                    const double *im, int nv, int stable)
{
  sweep_rec *r = vctx;
  double ma = 0;
  (void)v;
  (void)n;
  for (int k = 0; k < nv; k++) ma = fmax(ma, hypot(re[k], im[k]));
  if (i < 8) {
    r->param[i] = param;
    r->max_abs[i] = ma;
  }
  r->calls++;
  r->ok += ok;
  r->stable += stable;
  return r->stop_at > 0 && r->calls >= r->stop_at;
}

static int progress_stop(void *ctx, long done, long total)
{
  (void)total;
  *(long *)ctx = done;
  return done >= 3;
}

static void test_analysis(const mbd_model *m)
{
  mbd_err err;
  mbd_analysis *a = mbd_analysis_new(m, &err);
  double v[3], sv[3], J[9], re[3], im[3], x;
  int rc;
  mbd_step_result sr;
  mbd_fixedpoint_info fi;
  memset(&err, 0, sizeof err);
  if (!tap_ok(a != NULL, "mbd_analysis_new")) return;
  tap_ok(mbd_analysis_nv(a) == 3 && mbd_analysis_nv(NULL) == -1 && mbd_analysis_model(a) == m &&
         mbd_analysis_model(NULL) == NULL, "nv and model");
  tap_ok(mbd_analysis_initial(a, v, 3, &err) == MBD_OK && v[0] == 0.2015 && v[1] == -1.4052 &&
         v[2] == -1.1205, "the model's section point: Table 2 (0.2015, -1.4052, -1.1205)");
  rc = mbd_analysis_step_map(a, v, sv, 3, &sr, &err);
  tap_ok(rc == MBD_OK && sr.outcome == MBD_RUN_COMPLETED &&
         fabs(sv[0] - v[0]) < 2e-3 && sr.period > 0.44 && sr.period < 0.46 && sr.length > 0.15,
         "S(Table 2) ~ Table 2: period %.4f, length %.4f", sr.period, sr.length);
  {
    double fall[3] = {0.2015, -3.5, 2.0};
    rc = mbd_analysis_step_map(a, fall, sv, 3, &sr, &err);
    tap_ok(rc >= 0 && sr.outcome != MBD_RUN_COMPLETED, "a step that does not complete: MBD_OK (%d), outcome %s",
           rc, mbd_run_outcome_name(sr.outcome));
  }
  /* the paper's analysis: fixed point and eigenvalues */
  v[0] = 0.15, v[1] = -1.0, v[2] = -1.0;
  rc = mbd_analysis_fixedpoint(a, v, 3, J, re, im, &fi, &err);
  tap_ok(rc == MBD_OK && fi.converged && fi.fixed &&
         fi.stable && fi.iterations > 2, "fixed point from the paper's guess (0.15, -1, -1): %d iterations",
         fi.iterations);
  tap_ok(fabs(v[0] - VSTAR[0]) < 1e-9 && fabs(v[1] - VSTAR[1]) < 1e-9 && fabs(v[2] - VSTAR[2]) < 1e-9,
         "v* = (%.10f, %.10f, %.10f) = mbd-run fixedpoint's, Table 2 to 4 digits", v[0], v[1], v[2]);
  tap_ok(fabs(re[0] - 0.65444986162052) < 1e-8 && fabs(im[0]) == 0.0 &&
         fabs(re[1] - 0.21718120870606) < 1e-8 && fabs(fabs(im[1]) - 0.30365548070077) < 1e-8 &&
         im[1] == -im[2] && fabs(fi.max_abs - 0.65444986162052) < 1e-8,
         "eigenvalues 0.65, 0.22 +- 0.30i (the paper): %.6f, %.6f %+.6fi", re[0], re[1], im[1]);
  tap_ok(fabs(J[0] + 0.07301477614929) < 1e-7 && fabs(J[1] - 3.18618328422144) < 1e-7,
         "J column-major, as mbd-run's (J11 %.8f, J21 %.8f)", J[0], J[1]);
  {
    double ev_re[3], ev_im[3];
    tap_ok(mbd_eigenvalues(3, J, ev_re, ev_im, &err) == MBD_OK && fabs(ev_re[0] - re[0]) < 1e-12,
           "mbd_eigenvalues of J = those of the fixed point");
    tap_ok(mbd_eigenvalues(0, J, ev_re, ev_im, &err) == MBD_EINVAL &&
           mbd_eigenvalues(3, NULL, ev_re, ev_im, &err) == MBD_EINVAL, "mbd_eigenvalues: n = 0, NULL");
  }
  {
    double J2[9];
    tap_ok(mbd_analysis_jacobian(a, v, J2, 3, &err) == MBD_OK && fabs(J2[0] - J[0]) < 1e-9,
           "mbd_analysis_jacobian at v* = the fixed point's");
    rc = mbd_analysis_set_option(a, "jacobian", "central", &err);
    if (rc == MBD_OK) rc = mbd_analysis_jacobian(a, v, J2, 3, &err);
    tap_ok(rc == MBD_OK && fabs(J2[1] - J[1]) < 1e-5,
           "central differences agree with the exact Jacobian (%.2e)", fabs(J2[1] - J[1]));
    mbd_analysis_set_option(a, "jacobian", "exact", &err);
  }
  rc = mbd_analysis_stability(a, v, 3, NULL, re, im, &fi, &err);
  tap_ok(rc == MBD_OK && fi.fixed && fi.stable &&
         fabs(re[0] - 0.65444986162052) < 1e-8 && fi.period > 0.45, "stability at v*: period %.6f", fi.period);
  {
    double w[3] = {0.2, -1.4, -1.1};
    tap_ok(mbd_analysis_stability(a, w, 3, J, re, im, &fi, &err) == MBD_OK && !fi.fixed,
           "stability at a point that is not fixed: fixed = 0");
  }
  /* errors */
  tap_ok(mbd_analysis_fixedpoint(a, v, 2, J, re, im, &fi, &err) == MBD_EINVAL && has(&err, MBD_EINVAL, "v has 2"),
         "fixedpoint with 2 values: MBD_EINVAL (%s)", err.msg);
  tap_ok(mbd_analysis_fixedpoint(NULL, v, 3, J, re, im, &fi, &err) == MBD_EINVAL &&
         mbd_analysis_fixedpoint(a, NULL, 3, J, re, im, &fi, &err) == MBD_EINVAL &&
         mbd_analysis_step_map(a, v, NULL, 3, &sr, &err) == MBD_EINVAL &&
         mbd_analysis_step_map(NULL, v, sv, 3, &sr, &err) == MBD_EINVAL &&
         mbd_analysis_step_map(a, v, sv, 4, &sr, &err) == MBD_EINVAL &&
         mbd_analysis_jacobian(a, v, J, 1, &err) == MBD_EINVAL &&
         mbd_analysis_jacobian(NULL, v, J, 3, &err) == MBD_EINVAL &&
         mbd_analysis_stability(a, v, 9, J, re, im, &fi, &err) == MBD_EINVAL &&
         mbd_analysis_stability(NULL, v, 3, J, re, im, &fi, &err) == MBD_EINVAL &&
         mbd_analysis_initial(a, v, 1, &err) == MBD_EINVAL && mbd_analysis_initial(NULL, v, 3, &err) == MBD_EINVAL,
         "NULL analysis, NULL arrays and wrong sizes: MBD_EINVAL everywhere");
  {
    double far[3] = {1.2, 5.0, 5.0};
    rc = mbd_analysis_fixedpoint(a, far, 3, J, re, im, &fi, &err);
    tap_ok(rc == MBD_ENOCONV && err.msg[0] != '\0', "Newton from a point that falls: MBD_ENOCONV (%s)", err.msg);
  }
  tap_ok(mbd_analysis_set_option(a, "map_steps", "1.5", &err) == MBD_EINVAL &&
         mbd_analysis_set_option(a, "map_steps", "0", &err) == MBD_EINVAL &&
         mbd_analysis_set_option(a, "jacobian", "magic", &err) == MBD_EINVAL &&
         mbd_analysis_set_option(a, "tol", "x", &err) == MBD_EINVAL &&
         mbd_analysis_set_option(a, "nosuch", "1", &err) == MBD_ENAME && has(&err, MBD_ENAME, "nosuch") &&
         mbd_analysis_set_option(a, "dt", "0", &err) == MBD_EINVAL &&
         mbd_analysis_set_option(a, "fp_tol", "0", &err) == MBD_EINVAL &&
         mbd_analysis_set_option(a, "fd_step", "-1e-6", &err) == MBD_EINVAL &&
         mbd_analysis_set_option(a, "fd_step", "0", &err) == MBD_OK &&
         mbd_analysis_set_option(NULL, "dt", "1e-3", &err) == MBD_EINVAL,
         "bad analysis options: MBD_EINVAL / MBD_ENAME (fd_step 0: automatic, allowed)");
  tap_ok(mbd_analysis_set_param(a, "nosuch", 1, &err) == MBD_ENAME &&
         mbd_analysis_get_param(a, "nosuch", &x, &err) == MBD_ENAME &&
         mbd_analysis_set_param(NULL, "g", 1, &err) == MBD_EINVAL &&
         mbd_analysis_get_param(NULL, "g", &x, &err) == MBD_EINVAL, "analysis parameters: unknown, NULL");
  /* a parameter changes the fixed point (as mbd-run sweep: gamma 0.015) */
  tap_ok(mbd_analysis_set_param(a, "gamma", 0.015, &err) == MBD_OK &&
         mbd_analysis_get_param(a, "gamma", &x, &err) == MBD_OK && x == 0.015, "set_param gamma = 0.015");
  {
    double w[3] = {VSTAR[0], VSTAR[1], VSTAR[2]};
    rc = mbd_analysis_fixedpoint(a, w, 3, NULL, NULL, NULL, NULL, &err);
    tap_ok(rc == MBD_OK && fabs(w[0] - 0.23194846) < 1e-8 && fabs(w[2] + 1.15277385) < 1e-8,
           "fixed point at gamma 0.015 = mbd-run sweep's (%.8f, %.8f, %.8f)", w[0], w[1], w[2]);
  }
  /* options survive: map_steps 2 gives the same fixed point */
  tap_ok(mbd_analysis_set_param(a, "gamma", 0.01, &err) == MBD_OK &&
         mbd_analysis_set_option(a, "map_steps", "2", &err) == MBD_OK &&
         mbd_analysis_set_option(a, "max_iter", "40", &err) == MBD_OK &&
         mbd_analysis_set_option(a, "fp_tol", "1e-8", &err) == MBD_OK, "options map_steps, max_iter, fp_tol");
  {
    double w[3] = {0.2, -1.4, -1.12};
    rc = mbd_analysis_fixedpoint(a, w, 3, NULL, re, im, &fi, &err);
    tap_ok(rc == MBD_OK && fabs(w[0] - VSTAR[0]) < 1e-8 &&
           fabs(hypot(re[0], im[0]) - 0.65444986162052 * 0.65444986162052) < 1e-7,
           "two-step map: the same v*, eigenvalue 0.6544^2 (%.8f)", hypot(re[0], im[0]));
    mbd_analysis_set_option(a, "map_steps", "1", &err);
  }
  /* sweep with a callback (the points of mbd-run sweep), and one that stops */
  {
    sweep_rec r;
    int done = 0;
    memset(&r, 0, sizeof r);
    double w[3] = {VSTAR[0], VSTAR[1], VSTAR[2]};
    tap_ok(mbd_analysis_sweep(a, "gamma", 0.005, 0.015, 5, w, 3, on_point, &r, &done, &err) == MBD_OK &&
           done == 5 && r.calls == 5 && r.ok == 5 && r.stable == 5, "sweep of gamma: 5 points, all stable");
    tap_ok(fabs(r.param[1] - 0.0075) < 1e-15 && fabs(r.max_abs[0] - 0.793454) < 1e-6 &&
           fabs(r.max_abs[4] - 0.510807) < 1e-6, "sweep: |lambda|max 0.793454 at 0.005, 0.510807 at 0.015 "
           "(mbd-run sweep)");
    tap_ok(mbd_analysis_get_param(a, "gamma", &x, &err) == MBD_OK && x == 0.01, "the sweep leaves gamma at 0.01");
    memset(&r, 0, sizeof r);
    r.stop_at = 2;
    rc = mbd_analysis_sweep(a, "gamma", 0.005, 0.015, 6, w, 3, on_point, &r, &done, &err);
    tap_ok(rc == MBD_OK && r.calls == 2 && done < 6, "a callback that stops the sweep after 2 points (%d done)", done);
    tap_ok(mbd_analysis_sweep(a, "nosuch", 0, 1, 3, w, 3, NULL, NULL, &done, &err) == MBD_ENAME &&
           mbd_analysis_sweep(a, NULL, 0, 1, 3, w, 3, NULL, NULL, &done, &err) == MBD_EINVAL &&
           mbd_analysis_sweep(a, "gamma", 0, 1, 0, w, 3, NULL, NULL, &done, &err) == MBD_EINVAL &&
           mbd_analysis_sweep(a, "gamma", 0, NAN, 3, w, 3, NULL, NULL, &done, &err) == MBD_ENONFINITE &&
           mbd_analysis_sweep(a, "gamma", 0, 1, 3, w, 2, NULL, NULL, &done, &err) == MBD_EINVAL &&
           mbd_analysis_sweep(NULL, "gamma", 0, 1, 3, w, 3, NULL, NULL, &done, &err) == MBD_EINVAL,
           "sweep errors: unknown parameter, NULLs, no points, NaN, wrong size");
  }
  /* basin: a 3 x 3 slice around v*, the centre cell converges */
  {
    int cls[16], maps[9];   /* 16: the second slice has 4 x 4 cells */
    long seen = 0;
    rc = mbd_analysis_basin(a, VSTAR, 3, 0, VSTAR[0] - 0.003, VSTAR[0] + 0.003, 3, 1, VSTAR[1] - 0.03,
                                VSTAR[1] + 0.03, 3, 30, 1e-6, cls, maps, NULL, NULL, &err);
    tap_ok(rc == MBD_OK && cls[4] == MBD_CELL_CONVERGED && maps[4] <= 1,
           "basin 3x3: the cell at v* converged at once (%s, %d maps)", mbd_cell_class_name(cls[4]), maps[4]);
    int nconv = 0;
    for (int k = 0; k < 9; k++) nconv += cls[k] == MBD_CELL_CONVERGED;
    tap_ok(nconv == 9, "basin 3x3 near v*: all 9 cells converge (%d)", nconv);
    rc = mbd_analysis_basin(a, VSTAR, 3, 0, 0.1, 0.3, 4, 2, -1.3, -0.9, 4, 30, 1e-6, cls, NULL,
                            progress_stop, &seen, &err);
    tap_ok(rc == MBD_OK && seen >= 3, "a progress callback that stops the basin after 3 cells (%ld)", seen);
    tap_ok(mbd_analysis_basin(a, VSTAR, 3, 0, 0, 1, 2, 0, 0, 1, 2, 0, 0, cls, NULL, NULL, NULL, &err) == MBD_EINVAL &&
           mbd_analysis_basin(a, VSTAR, 3, 0, 0, 1, 2, 5, 0, 1, 2, 0, 0, cls, NULL, NULL, NULL, &err) == MBD_EINVAL &&
           mbd_analysis_basin(a, VSTAR, 3, 0, 0, 1, 0, 1, 0, 1, 2, 0, 0, cls, NULL, NULL, NULL, &err) == MBD_EINVAL &&
           mbd_analysis_basin(a, VSTAR, 3, 0, 0, NAN, 2, 1, 0, 1, 2, 0, 0, cls, NULL, NULL, NULL, &err) == MBD_ENONFINITE &&
           mbd_analysis_basin(a, VSTAR, 3, 0, 0, 1, 2, 1, 0, 1, 2, 0, 0, NULL, NULL, NULL, NULL, &err) == MBD_EINVAL &&
           mbd_analysis_basin(a, VSTAR, 2, 0, 0, 1, 2, 1, 0, 1, 2, 0, 0, cls, NULL, NULL, NULL, &err) == MBD_EINVAL &&
           mbd_analysis_basin(NULL, VSTAR, 3, 0, 0, 1, 2, 1, 0, 1, 2, 0, 0, cls, NULL, NULL, NULL, &err) == MBD_EINVAL,
           "basin errors: same axes, axis out of range, no cells, NaN, NULLs, wrong size");
    tap_ok(strcmp(mbd_cell_class_name(MBD_CELL_OTHER_CYCLE), "other-cycle") == 0 &&
           strcmp(mbd_cell_class_name(17), "unknown") == 0, "cell class names");
  }
  mbd_analysis_free(a);
  mbd_analysis_free(NULL);
  tap_ok(mbd_analysis_new(NULL, &err) == NULL && has(&err, MBD_EINVAL, "model is NULL"), "analysis of a NULL model");
}

/* The cancel hook: fires at poll number `at` (0: never); polls may come from
 * the threads of a sweep or a basin at once. */
typedef struct cancel_rec {
  atomic_long polls;
  long at;
} cancel_rec;

static int cancel_at(void *ctx)
{
  cancel_rec *c = ctx;
  long k = atomic_fetch_add(&c->polls, 1) + 1;
  return c->at > 0 && k >= c->at;
}

static int count_point(void *ctx, int i, int n, double param, int ok, const double *v,
                       const double *re, const double *im, int nv, int stable)
{
  (void)i, (void)n, (void)param, (void)v, (void)re, (void)im, (void)nv, (void)stable;
  if (!ok) ((int *)ctx)[1]++;
  ((int *)ctx)[0]++;
  return 0;
}

/* Every long call of an analysis stops at the hook with MBD_ECANCEL and
 * writes none of its outputs; without it (or with one that never fires) the
 * numbers are those of test_analysis. */
static void test_cancel(const mbd_model *m)
{
  mbd_err err;
  mbd_analysis *a = mbd_analysis_new(m, &err);
  cancel_rec c;
  const double guess[3] = {0.15, -1.0, -1.0};
  double v[3], sv[3], J[9], re[3], im[3];
  int rc, cls[16];
  mbd_fixedpoint_info fi;
  if (!tap_ok(a != NULL, "cancel: mbd_analysis_new")) return;
  tap_ok(strcmp(mbd_strerror(MBD_ECANCEL), "cancelled") == 0 && MBD_ECANCEL < 0,
         "MBD_ECANCEL: \"%s\"", mbd_strerror(MBD_ECANCEL));
  tap_ok(mbd_analysis_set_cancel(NULL, cancel_at, &c, &err) == MBD_EINVAL, "set_cancel on NULL: MBD_EINVAL");
  /* a hook that never fires is polled and changes nothing */
  atomic_init(&c.polls, 0);
  c.at = 0;
  tap_ok(mbd_analysis_set_cancel(a, cancel_at, &c, &err) == MBD_OK, "set_cancel");
  memcpy(v, guess, sizeof v);
  rc = mbd_analysis_fixedpoint(a, v, 3, J, re, im, &fi, &err);
  long full = atomic_load(&c.polls);
  tap_ok(rc == MBD_OK && fabs(v[0] - VSTAR[0]) < 1e-9 && fabs(re[0] - 0.65444986162052) < 1e-8 && full > 1000,
         "a hook that never fires: the paper's fixed point, %ld polls (every integrator step)", full);
  /* fixed point: cancelled half-way, the guess is left as it was */
  atomic_store(&c.polls, 0);
  c.at = full / 2;
  memcpy(v, guess, sizeof v);
  re[0] = 42.0;
  rc = mbd_analysis_fixedpoint(a, v, 3, J, re, im, &fi, &err);
  tap_ok(rc == MBD_ECANCEL && has(&err, MBD_ECANCEL, "mbd_analysis_fixedpoint: cancelled") &&
         atomic_load(&c.polls) == c.at, "fixedpoint cancelled at poll %ld: MBD_ECANCEL (%s)", c.at, err.msg);
  tap_ok(memcmp(v, guess, sizeof v) == 0 && re[0] == 42.0 && fi.iterations == 0 && !fi.converged,
         "a cancelled fixedpoint leaves the guess, the eigenvalues and info unwritten");
  /* step map, Jacobian (differences and exact), stability */
  memcpy(v, VSTAR, sizeof v);
  atomic_store(&c.polls, 0);
  c.at = 100;
  sv[0] = 42.0;
  rc = mbd_analysis_step_map(a, v, sv, 3, NULL, &err);
  tap_ok(rc == MBD_ECANCEL && has(&err, MBD_ECANCEL, "mbd_analysis_step_map: cancelled") && sv[0] == 42.0,
         "step_map cancelled at poll 100: MBD_ECANCEL, S(v) not written");
  J[0] = 42.0;
  atomic_store(&c.polls, 0);
  rc = mbd_analysis_jacobian(a, v, J, 3, &err);
  tap_ok(rc == MBD_ECANCEL && has(&err, MBD_ECANCEL, "mbd_analysis_jacobian") && J[0] == 42.0,
         "exact jacobian cancelled: MBD_ECANCEL, J not written");
  mbd_analysis_set_option(a, "jacobian", "forward", &err);
  atomic_store(&c.polls, 0);
  c.at = 1000;   /* within the second or third of the four maps */
  rc = mbd_analysis_jacobian(a, v, J, 3, &err);
  tap_ok(rc == MBD_ECANCEL && J[0] == 42.0, "forward-difference jacobian cancelled after a column: J not "
         "written (%d)", rc);
  mbd_analysis_set_option(a, "jacobian", "exact", &err);
  atomic_store(&c.polls, 0);
  c.at = 300;   /* within its one run: S(v) and the exact Jacobian's tangents together */
  rc = mbd_analysis_stability(a, v, 3, J, re, im, &fi, &err);
  tap_ok(rc == MBD_ECANCEL && has(&err, MBD_ECANCEL, "mbd_analysis_stability") && J[0] == 42.0,
         "stability cancelled in its Jacobian: MBD_ECANCEL");
  /* sweep and basin with two threads: the latch stops every thread */
  {
    int rec[2] = {0, 0}, done = -1;
    mbd_analysis_set_option(a, "threads", "2", &err);
    atomic_store(&c.polls, 0);
    c.at = 20000;
    rc = mbd_analysis_sweep(a, "gamma", 0.005, 0.015, 40, v, 3, count_point, rec, &done, &err);
    tap_ok(rc == MBD_ECANCEL && has(&err, MBD_ECANCEL, "mbd_analysis_sweep: cancelled") && done < 40 &&
           rec[1] == 0, "sweep cancelled: MBD_ECANCEL after %d of 40 points, %d seen, none failed", done,
           rec[0]);
    double x;
    tap_ok(mbd_analysis_get_param(a, "gamma", &x, &err) == MBD_OK && x == 0.01,
           "a cancelled sweep leaves gamma at 0.01");
    atomic_store(&c.polls, 0);
    c.at = 0;
    rc = mbd_analysis_basin(a, VSTAR, 3, 0, 0.1, 0.3, 4, 2, -1.3, -0.9, 4, 30, 1e-6, cls, NULL, NULL,
                            NULL, &err);
    full = atomic_load(&c.polls);
    tap_ok(rc == MBD_OK && full > 100, "basin 4x4 with a hook that never fires: %ld polls", full);
    for (int k = 0; k < 16; k++) cls[k] = -7;
    atomic_store(&c.polls, 0);
    c.at = full / 2;
    rc = mbd_analysis_basin(a, VSTAR, 3, 0, 0.1, 0.3, 4, 2, -1.3, -0.9, 4, 30, 1e-6, cls, NULL, NULL,
                            NULL, &err);
    int untouched = 1;
    for (int k = 0; k < 16; k++) untouched &= cls[k] == -7;
    tap_ok(rc == MBD_ECANCEL && has(&err, MBD_ECANCEL, "mbd_analysis_basin: cancelled") && untouched,
           "basin cancelled: MBD_ECANCEL, no class written (%d)", rc);
    mbd_analysis_set_option(a, "threads", "0", &err);
  }
  /* the hook removed: the analysis works as before */
  tap_ok(mbd_analysis_set_cancel(a, NULL, NULL, &err) == MBD_OK, "set_cancel NULL removes the hook");
  atomic_store(&c.polls, 0);
  memcpy(v, guess, sizeof v);
  rc = mbd_analysis_fixedpoint(a, v, 3, NULL, re, im, &fi, &err);
  tap_ok(rc == MBD_OK && fabs(v[0] - VSTAR[0]) < 1e-9 && atomic_load(&c.polls) == 0,
         "after a cancel and without the hook: the paper's fixed point, no poll");
  mbd_analysis_free(a);
}

/* One model, one state per thread is the rule; two states of one model give
 * the same numbers as one (nothing of a run lives in the model). */
static void test_shared_model(const mbd_model *m)
{
  mbd_err err;
  mbd_state *s1 = mbd_state_new(m, &err), *s2 = mbd_state_new(m, &err);
  double q1[4], q2[4];
  int o1, o2;
  mbd_state_set_param(s2, "gamma", 0.02, &err);
  mbd_state_simulate(s2, 2, INFINITY, NULL, NULL, &o2, NULL, &err);
  mbd_state_simulate(s1, 3, INFINITY, NULL, NULL, &o1, NULL, &err);
  mbd_state_get(s1, MBD_VEC_Q, q1, 4, &err);
  mbd_state_free(s2);
  s2 = mbd_state_new(m, &err);
  mbd_state_simulate(s2, 3, INFINITY, NULL, NULL, &o2, NULL, &err);
  mbd_state_get(s2, MBD_VEC_Q, q2, 4, &err);
  tap_ok(o1 == MBD_RUN_COMPLETED && memcmp(q1, q2, sizeof q1) == 0,
         "two states of one model: a run does not depend on the other state's");
  mbd_state_free(s1);
  mbd_state_free(s2);
}


/* The thread rule: one model shared by threads, a state and an analysis per
 * thread.  Four threads at once each simulate and find the fixed point (at
 * their own slope); every result is bit for bit the one of a serial run. */
typedef struct worker {
  const mbd_model *m;
  double gamma, q[4], v[3], re[3];
  int rc;
} worker;

static void *work(void *arg)
{
  worker *w = arg;
  mbd_err err;
  mbd_state *s = mbd_state_new(w->m, &err);
  mbd_analysis *a = mbd_analysis_new(w->m, &err);
  double im[3];
  int outcome;
  w->rc = -100;
  if (s && a) {
    w->v[0] = 0.2, w->v[1] = -1.4, w->v[2] = -1.12;
    w->rc = mbd_state_set_param(s, "gamma", w->gamma, &err);
    if (w->rc == 0) w->rc = mbd_state_reset(s, &err);
    if (w->rc == 0) w->rc = mbd_state_simulate(s, 3, INFINITY, NULL, NULL, &outcome, NULL, &err);
    if (w->rc == 0) w->rc = mbd_state_get(s, MBD_VEC_Q, w->q, 4, &err);
    if (w->rc == 0) w->rc = mbd_analysis_set_param(a, "gamma", w->gamma, &err);
    if (w->rc == 0) w->rc = mbd_analysis_fixedpoint(a, w->v, 3, NULL, w->re, im, NULL, &err);
  }
  mbd_analysis_free(a);
  mbd_state_free(s);
  return NULL;
}

static void test_threads(const mbd_model *m)
{
  enum { NT = 4 };
  worker par[NT], ser[NT];
  pthread_t th[NT];
  int started = 0, same = 1, ok = 1;
  for (int i = 0; i < NT; i++) {
    memset(&par[i], 0, sizeof par[i]);
    par[i].m = m;
    par[i].gamma = 0.008 + 0.0013 * i;
    ser[i] = par[i];
  }
  for (int i = 0; i < NT; i++) started += pthread_create(&th[i], NULL, work, &par[i]) == 0;
  for (int i = 0; i < started; i++) pthread_join(th[i], NULL);
  for (int i = 0; i < NT; i++) work(&ser[i]);
  for (int i = 0; i < NT; i++) {
    ok &= par[i].rc == 0 && ser[i].rc == 0;
    same &= memcmp(par[i].q, ser[i].q, sizeof par[i].q) == 0 && memcmp(par[i].v, ser[i].v, sizeof par[i].v) == 0 &&
            memcmp(par[i].re, ser[i].re, sizeof par[i].re) == 0;
  }
  tap_ok(started == NT && ok && same, "4 threads on one model (own states and analyses): results = serial, "
         "bit for bit (%d started)", started);
  tap_ok(ser[0].v[0] != ser[3].v[0], "the threads' slopes give different fixed points");
}

static void test_string(void)
{
  mbd_err err;
  FILE *f = fopen(compass, "rb");
  char *buf = malloc(1 << 16);
  size_t n = f ? fread(buf, 1, (1 << 16) - 1, f) : 0;
  const char *set[] = {"gamma=0.02", "c=0.1 + 0.0"};
  mbd_model *m;
  if (f) fclose(f);
  buf[n] = '\0';
  m = mbd_model_open_string(buf, n, "compass-in-memory", 2, set, &err);
  tap_ok(m != NULL && strcmp(mbd_model_name(m), "compass-round-feet") == 0 &&
         mbd_model_param_default(m, mbd_model_index(m, MBD_PARAM, "gamma")) == 0.02,
         "a model from a string with overrides: gamma = 0.02");
  mbd_model_close(m);
  m = mbd_model_open_string(buf, 0, NULL, 0, NULL, &err);
  tap_ok(m != NULL, "a string with len 0: up to the NUL");
  mbd_model_close(m);
  {
    const char *bad[] = {"gamma=1/"};
    mbd_model *mb = mbd_model_open_string(buf, n, "mem", 1, bad, &err);
    tap_ok(mb == NULL && has(&err, MBD_ESYNTAX, "value=\"1/\""),
           "an override that is no expression: MBD_ESYNTAX (%s)", err.msg);
  }
  free(buf);
}

int main(void)
{
  mbd_err err;
  mbd_model *m;
  const char *src = getenv("MBD_SRCDIR");
  if (!src) src = MBD_SRCDIR;
  snprintf(compass, sizeof compass, "%s/models/compass.xml", src);
  snprintf(pendulum, sizeof pendulum, "%s/tests/models/lin-pendulum.xml", src);
  snprintf(friction, sizeof friction, "%s/tests/models/fr-compass.xml", src);
  snprintf(rocker, sizeof rocker, "%s/tests/models/fr-rocker.xml", src);
  test_versions_errors();
  test_load_errors();
  memset(&err, 0, sizeof err);
  m = mbd_model_open(compass, 0, NULL, &err);
  if (!tap_ok(m != NULL, "models/compass.xml loads (%s)", err.msg)) return tap_done();
  test_names(m);
  test_state(m);
  test_linearize();
  test_slip();
  test_analysis(m);
  test_cancel(m);
  test_shared_model(m);
  test_threads(m);
  test_string();
  mbd_model_close(m);
  return tap_done();
}
