/* tests/test_hoist.c — the tapes' parameter-only prefix (libmbd/tape/tape.h,
 * "Hoisting"), computed once per parameter values and kept in mbd_data,
 * never survives a change of a parameter.  For models/compass.xml (the
 * slope's sin and cos, products of m, l, g) and models/rimless.xml (a
 * singular M̄: the general path), interpreted and with generated code
 * ($MBD_CODEGEN=on; skipped without a compiler):
 *   1. on one run state, after evaluations at γ₀, γ set to γ₁ directly in
 *      d->p (as sweeps and the bindings write it): mbd_forward (q̈, λ, every
 *      tape output), mbd_positions and mbd_aux give the bits of a fresh model
 *      opened with γ = γ₁; so do the tangents of the forward dynamics along
 *      the direction ∂/∂γ; the values at γ₀ differ (so a stale prefix would
 *      be seen); γ set back gives the first bits again;
 *   2. the public API: mbd_state_set_param then a simulation, and
 *      mbd_analysis_set_param then a step map and its exact Jacobian, give
 *      the bits of the fresh model. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "libmbd/engine/tangent.h"
#include "libmbd/tape/codegen.h"
#include "tests/tap.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

static int same(const double *a, const double *b, size_t n)
{
  return memcmp(a, b, n * sizeof *a) == 0;
}

/* everything one evaluation at d's state gives: q̈, λ, the dynamics tape's
 * outputs, the positions, the auxiliaries, and δq̈ along ∂/∂param ip */
typedef struct snap {
  int rc;
  double *v;
  size_t n;
} snap;

static snap take(const mbd_model *m, mbd_data *d, mbd_tangent_ws *w, int ip)
{
  mbd_err err = {0};
  size_t nq = (size_t)m->nq, n = nq + (size_t)m->ncomp + (size_t)m->dyn.n +
             (size_t)m->ncomp * (nq + 1) + (size_t)m->aux.n + nq, k = 0;
  snap s = {0, calloc(n + 1, sizeof(double)), n};
  double *din = calloc((size_t)m->nin + 1, sizeof *din);
  if (!s.v || !din) abort();
  s.rc = mbd_forward(m, d, &err);
  memcpy(s.v + k, d->qdd, nq * sizeof(double)), k += nq;
  memcpy(s.v + k, d->lambda, (size_t)m->ncomp * sizeof(double)), k += (size_t)m->ncomp;
  memcpy(s.v + k, d->dyn, (size_t)m->dyn.n * sizeof(double)), k += (size_t)m->dyn.n;
  din[2 * nq + (size_t)ip] = 1.0;
  if (s.rc == MBD_OK &&
      mbd_forward_tangents(m, d, w, 1, din, (size_t)m->nin, s.v + n - nq, nq, NULL, 0, &err) !=
          MBD_OK)
    s.rc = -1000;
  mbd_positions(m, d);
  memcpy(s.v + k, d->pos, (size_t)m->ncomp * (nq + 1) * sizeof(double)), k += (size_t)m->ncomp * (nq + 1);
  mbd_aux(m, d);
  memcpy(s.v + k, d->aux, (size_t)m->aux.n * sizeof(double));
  free(din);
  return s;
}

static int snap_eq(const snap *a, const snap *b)
{
  return a->rc == b->rc && a->n == b->n && same(a->v, b->v, a->n);
}

/* a state near the model's <initial>, stance contact active, the same on d
 * and on the fresh model's e */
static void set_state(const mbd_model *m, mbd_data *d, const double *q, const double *qd)
{
  memcpy(d->q, q, (size_t)m->nq * sizeof(double));
  memcpy(d->qd, qd, (size_t)m->nq * sizeof(double));
  memset(d->active, 0, (size_t)m->nc);
  d->active[0] = 1;
  d->t = 0.0;
}

static void check(const char *file, const char *param, double v1, const char *how)
{
  char path[4096], set[128];
  mbd_err err = {0};
  snprintf(path, sizeof path, "%s/models/%s", MBD_SRCDIR, file);
  snprintf(set, sizeof set, "%s=%.17g", param, v1);
  const char *sets[1] = {set};
  mbd_model *m = mbd_model_open(path, 0, NULL, &err);
  mbd_model *f = m ? mbd_model_open(path, 1, sets, &err) : NULL;
  if (!tap_ok(m && f, "%s (%s): loads", file, how)) {
    tap_diag("%s", err.msg);
    mbd_model_close(m);
    return;
  }
  int ip = mbd_model_index(m, MBD_PARAM, param), nq = m->nq;
  double v0 = m->p_default[ip];
  /* the state: <initial>, perturbed a little */
  mbd_state *st = mbd_state_new(m, &err);
  double *q = calloc((size_t)nq, sizeof *q), *qd = calloc((size_t)nq, sizeof *qd);
  if (!st || !q || !qd || mbd_state_get(st, MBD_VEC_Q, q, (size_t)nq, &err) != MBD_OK ||
      mbd_state_get(st, MBD_VEC_QD, qd, (size_t)nq, &err) != MBD_OK)
    abort();
  for (int i = 0; i < nq; i++) {
    q[i] += 1e-3 * (i + 1);
    qd[i] -= 2e-3 * (i + 1);
  }
  mbd_data *d = mbd_data_alloc(m, &err), *e = mbd_data_alloc(f, &err);
  mbd_tangent_ws *w = mbd_tangent_ws_alloc(m, &err), *we = mbd_tangent_ws_alloc(f, &err);
  if (!d || !e || !w || !we) abort();
  tap_ok(mbd_tape_n_hoist(m->tape_dyn) > 0 &&
         (strcmp(how, "compiled") != 0 || mbd_tape_is_compiled(m->tape_dyn)),
         "%s (%s): the dynamics tape hoists %zu values of a %zu-instruction prefix", file, how,
         mbd_tape_n_hoist(m->tape_dyn), mbd_tape_n_pre(m->tape_dyn));

  /* 1. the run state: γ₀, then γ₁ written into d->p, then γ₀ again */
  set_state(m, d, q, qd);
  set_state(f, e, q, qd);
  snap a0 = take(m, d, w, ip), a0b = take(m, d, w, ip);
  d->p[ip] = v1;
  snap a1 = take(m, d, w, ip), fresh = take(f, e, we, ip);
  d->p[ip] = v0;
  snap a2 = take(m, d, w, ip);
  tap_ok(a0.rc == MBD_OK && snap_eq(&a0, &a0b), "%s (%s): two evaluations at %s = %g agree",
         file, how, param, v0);
  tap_ok(!same(a0.v, fresh.v, a0.n), "%s (%s): the results at %s = %g and %g differ (a stale "
         "prefix would show)", file, how, param, v0, v1);
  tap_ok(fresh.rc == MBD_OK && snap_eq(&a1, &fresh),
         "%s (%s): %s set to %g in the run state = a fresh model with %s, bit for bit (q̈, λ, "
         "tape outputs, positions, auxiliaries, δq̈/δ%s)", file, how, param, v1, set, param);
  tap_ok(snap_eq(&a2, &a0), "%s (%s): %s set back to %g gives the first bits again", file, how,
         param, v0);
  /* a parameter the prefix reads, changed by the bits of a zero's sign only */
  d->p[ip] = v1;
  e->p[ip] = v1;
  {
    double z = -0.0, g0 = d->p[0];
    int ig = 0;
    d->p[ig] = z;
    e->p[ig] = z;
    snap b1 = take(m, d, w, ip), b2 = take(f, e, we, ip);
    d->p[ig] = 0.0;
    e->p[ig] = 0.0;
    snap c1 = take(m, d, w, ip), c2 = take(f, e, we, ip);
    tap_ok(snap_eq(&b1, &b2) && snap_eq(&c1, &c2),
           "%s (%s): parameter 0 set to -0 and then +0 = the fresh model's bits", file, how);
    d->p[ig] = g0;
    e->p[ig] = g0;
    free(b1.v);
    free(b2.v);
    free(c1.v);
    free(c2.v);
  }
  free(a0.v);
  free(a0b.v);
  free(a1.v);
  free(a2.v);
  free(fresh.v);

  /* 2. the public API */
  {
    mbd_state *s1 = mbd_state_new(m, &err), *s2 = mbd_state_new(f, &err);
    double x1[64], x2[64];
    int ok = s1 && s2 && nq <= 32;
    ok = ok && mbd_state_simulate(s1, 1, INFINITY, NULL, NULL, NULL, NULL, &err) == MBD_OK;   /* at γ₀ */
    ok = ok && mbd_state_reset(s1, &err) == MBD_OK &&
         mbd_state_set_param(s1, param, v1, &err) == MBD_OK &&
         mbd_state_reset(s1, &err) == MBD_OK;
    ok = ok && mbd_state_simulate(s1, 1, INFINITY, NULL, NULL, NULL, NULL, &err) == MBD_OK &&
         mbd_state_simulate(s2, 1, INFINITY, NULL, NULL, NULL, NULL, &err) == MBD_OK;
    ok = ok && mbd_state_get(s1, MBD_VEC_Q, x1, (size_t)nq, &err) == MBD_OK &&
         mbd_state_get(s1, MBD_VEC_QD, x1 + nq, (size_t)nq, &err) == MBD_OK &&
         mbd_state_get(s2, MBD_VEC_Q, x2, (size_t)nq, &err) == MBD_OK &&
         mbd_state_get(s2, MBD_VEC_QD, x2 + nq, (size_t)nq, &err) == MBD_OK;
    if (!tap_ok(ok && same(x1, x2, 2 * (size_t)nq) && mbd_state_time(s1) == mbd_state_time(s2),
                "%s (%s): mbd_state_set_param then a step = the fresh model's step, bit for bit",
                file, how))
      tap_diag("%s", err.msg);
    mbd_state_free(s1);
    mbd_state_free(s2);
  }
  {
    mbd_analysis *an1 = mbd_analysis_new(m, &err), *an2 = mbd_analysis_new(f, &err);
    int nv = an1 ? mbd_analysis_nv(an1) : 0, ok = an1 && an2 && nv > 0 && nv <= 8;
    double v[8], s1[8], s2[8], J1[64], J2[64];
    ok = ok && mbd_analysis_initial(an1, v, (size_t)nv, &err) == MBD_OK &&
         mbd_analysis_step_map(an1, v, s1, (size_t)nv, NULL, &err) == MBD_OK;   /* at γ₀ */
    ok = ok && mbd_analysis_set_param(an1, param, v1, &err) == MBD_OK &&
         mbd_analysis_step_map(an1, v, s1, (size_t)nv, NULL, &err) == MBD_OK &&
         mbd_analysis_step_map(an2, v, s2, (size_t)nv, NULL, &err) == MBD_OK &&
         mbd_analysis_jacobian(an1, v, J1, (size_t)nv, &err) == MBD_OK &&
         mbd_analysis_jacobian(an2, v, J2, (size_t)nv, &err) == MBD_OK;
    if (!tap_ok(ok && same(s1, s2, (size_t)nv) && same(J1, J2, (size_t)nv * nv),
                "%s (%s): mbd_analysis_set_param then S(v) and its Jacobian = the fresh model's, "
                "bit for bit", file, how))
      tap_diag("%s", err.msg);
    mbd_analysis_free(an1);
    mbd_analysis_free(an2);
  }
  mbd_tangent_ws_free(w);
  mbd_tangent_ws_free(we);
  mbd_data_free(d);
  mbd_data_free(e);
  mbd_state_free(st);
  free(q);
  free(qd);
  mbd_model_close(m);
  mbd_model_close(f);
}

int main(void)
{
  setenv("MBD_CODEGEN", "off", 1);
  check("compass.xml", "gamma", 0.0173, "interpreted");
  check("rimless.xml", "gamma", 0.061, "interpreted");
  if (!mbd_codegen_cc()) {
    printf("ok %d - # SKIP no C compiler for generated code\n", ++tap_n);
  } else {
    setenv("MBD_CODEGEN", "on", 1);
    setenv("MBD_CODEGEN_CACHE", "off", 1);
    check("compass.xml", "gamma", 0.0173, "compiled");
    check("rimless.xml", "gamma", 0.061, "compiled");
  }
  return tap_done();
}
