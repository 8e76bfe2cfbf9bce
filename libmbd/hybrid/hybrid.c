/* libmbd/hybrid/hybrid.c — modes, events, impacts (see hybrid.h). */
#include "libmbd/hybrid/hybrid.h"

#include <math.h>
#include <string.h>

#include "libmbd/engine/reduced.h"
#include "libmbd/engine/tangent.h"
#include "libmbd/util/alloc.h"

struct mbd_sim {
  const mbd_model *m;
  mbd_sim_opts o;
  mbd_integ *integ;
  mbd_data *dw;             /* evaluations at stages and interpolated states */
  double *yi;               /* 2nq interpolated state */
  double *g0, *gd0;         /* nc: normal gap and rate at the step start (in the
                               step loop only those of the contacts not enforced
                               are read, and kept) */
  double *g1, *gd1;         /* nc: the same at the step's end (those not enforced) */
  double *lam0;             /* ncomp: forces at the step start */
  unsigned char *fail0;     /* n_fails: conditions at the step start */
  int *rows;                /* ncomp */
  double *imp;              /* ncomp */
  double *qd_minus;         /* nq */
  unsigned char *cand;      /* nc */
  unsigned char *zero;      /* nc: impact bookkeeping (struck / at zero gap) */
  mbd_sim_observer obs;
  void *obs_ctx;
  double t_last_impact;
  double e_mode, drift;
  /* the floor sequence (mbd_sim_set_floor): heights, their count, foot
   * impacts since it was set */
  double *floor_h;
  int floor_n, floor_i;

  /* tangents (mbd_sim_set_tangents): nt directions of the tape input */
  int nt, nt_cap;
  unsigned tflags;
  double *tY;               /* the caller's: nin × nt, stride tld */
  size_t tld;
  mbd_tangent_ws *tw;
  double *tdin;             /* nin × nt: the directions at a stage */
  double *tdq;              /* nq × nt: their δq̈ */
  double *tk;               /* 2nq × nt: tangents of a slope */
  double *tydot;            /* 2nq: time derivative of the interpolant */
  double *tpos;             /* 2 ncomp (nq + 1): tape_pos values and tangents */
  mbd_sim_tangent_stats tst;
  long nfwd;                /* mbd_forward calls outside the integrator (sim_forward) */
  int n_imp;                /* rows of the last impact solve (s->rows, s->imp) */

  /* friction need (opts.friction, or a contact with mu; mbd_sim_friction) */
  mbd_tangent_ws *fw;       /* for λ̇ */
  double *fdin;             /* nin: the direction [qd ; q̈ ; 0] */
  double *fdqdd, *fdlam;    /* nq, ncomp: its q̈ and λ tangents */
  double *fr;               /* 7 nc: need and rate at the step start (fr, frd0),
                               at its end (fr1, frd1), the interior maximum
                               (time fpt, -1: none; value fpr), the run's mu */
  mbd_friction_need *fwin, *frun;   /* nc each: the window, the run */
  int fslip;                /* contact over its mu at a mode start, -1 none */
  /* Coulomb sliding (slide="coulomb"): fslide, such a contact over its mu
   * at a mode start (-1 none: it starts sliding there); vt0 (nc), s v_t of
   * each sliding contact at the step start (its slip speed, > 0) */
  int fslide;
  double *vt0;
  /* sliding impacts (a model with slide="coulomb"): dimp, the state before
   * an impact; imp_slide (nc), the slide direction of each contact that
   * slid through the last impact (0: none) */
  mbd_data *dimp;
  signed char *imp_slide;

  /* reduced equations (libmbd/engine/reduced.h): use_red, the model has
   * them and mbd_sim_set_reduced did not turn them off; red, those of the
   * current mode while no friction needs are carried (else NULL: the full
   * equations), integrated in [q_I | q̇_I] (2 ni states) by ir = integ_r[ni]
   * (one integrator per ni of the model's modes); dw_red, s->dw holds a
   * successful reduced evaluation at its independent state; yr: 2 nq, the
   * reduced state and its slope.  With tangents: tYr, 2nq × nt (stride 2nq),
   * the tangents of [q_I | q̇_I] the reduced integrator carries (s->tY is
   * completed from them after every step); tydr, 2nq, the reduced
   * interpolant's time derivative; rto, rtd, the reduced tapes' values and
   * tangents (the largest r->n) */
  int use_red, dw_red;
  int end_ok;               /* s->dw->red holds the run tape at the reduced
                               integrator's new point, evaluated as its last
                               stage (DOPRI5's k7: ode_red_end); used once */
  const mbd_reduced *red;
  /* the generated code of red's stage and run tapes with their prefixes in
   * s->dw (mbd_tape_rest; NULL: mbd_eval_prepared), set with red */
  mbd_tape_rest_fn st_fn, rt_fn;
  const double *st_h, *rt_h;
  mbd_integ **integ_r, *ir;
  double *yr;
  double *tYr, *tydr, *rto, *rtd;
  size_t rtd_ld;

  /* a run continued on another sim (mbd_sim_fork): resume, the next
   * mbd_sim_run enters the stepping loop with the step size h_next (the
   * loop's h when the observer last saw an ordinary step); g0_src, how the
   * gaps at the step start were computed (0 the position tape at a mode's
   * start, 1 the forward dynamics at a step's end, 2 the reduced run tape) */
  int resume, g0_src;
  double h_next;
  /* find_dip's search for an interior minimum of contact c's gap in the
   * step ending at dip_t1[c]: the least gap it met (+INFINITY: no search,
   * -INFINITY: not finished) — mbd_sim_dip */
  double *dip_t1, *dip_min;
};

#define FR0(s, c) ((s)->fr[(c)])
#define FRD0(s, c) ((s)->fr[(s)->m->nc + (c)])
#define FR1(s, c) ((s)->fr[2 * (s)->m->nc + (c)])
#define FRD1(s, c) ((s)->fr[3 * (s)->m->nc + (c)])
#define FPT(s, c) ((s)->fr[4 * (s)->m->nc + (c)])
#define FPR(s, c) ((s)->fr[5 * (s)->m->nc + (c)])
#define FMU(s, c) ((s)->fr[6 * (s)->m->nc + (c)])

static int ode_red_end(void *ctx, double t, const double *y, double *dydt, mbd_err *err);

const char *mbd_outcome_name(mbd_outcome o)
{
  switch (o) {
  case MBD_OUT_RUNNING: return "running";
  case MBD_OUT_COMPLETED: return "completed";
  case MBD_OUT_FAIL: return "fail";
  case MBD_OUT_LOST_CONTACT: return "lost-contact";
  case MBD_OUT_STOPPED: return "stopped";
  case MBD_OUT_TIMEOUT: return "timeout";
  case MBD_OUT_ERROR: return "error";
  case MBD_OUT_TIME_LIMIT: return "time-limit";
  case MBD_OUT_SLIP: return "slip";
  }
  return "unknown";
}

void mbd_sim_opts_default(mbd_sim_opts *o)
{
  memset(o, 0, sizeof *o);
  o->method = MBD_INTEG_RK4;
  o->dt = 1e-3;
  o->rtol = 1e-10;
  o->atol = 1e-10;
  o->step_time_max = 10.0;
  o->energy = 0;
}

mbd_sim *mbd_sim_alloc(const mbd_model *m, const mbd_sim_opts *o, mbd_err *err)
{
  mbd_sim *s = mbd_calloc(1, sizeof *s);
  size_t nq = (size_t)m->nq, nc = (size_t)m->nc, ncomp = (size_t)m->ncomp;
  if (!s) goto oom;
  s->m = m;
  if (o) s->o = *o;
  else mbd_sim_opts_default(&s->o);
  if (!(s->o.dt > 0.0) || !isfinite(s->o.dt)) {
    mbd_free(s);
    mbd_err_set(err, MBD_EINVAL, "the time step must be positive (got %g)", o ? o->dt : 0.0);
    return NULL;
  }
  if (!(s->o.step_time_max > 0.0)) s->o.step_time_max = 10.0;
  s->yi = mbd_calloc(2 * nq + 1, sizeof(double));
  s->g0 = mbd_calloc(nc + 1, sizeof(double));
  s->gd0 = mbd_calloc(nc + 1, sizeof(double));
  s->g1 = mbd_calloc(nc + 1, sizeof(double));
  s->gd1 = mbd_calloc(nc + 1, sizeof(double));
  s->lam0 = mbd_calloc(ncomp + 1, sizeof(double));
  s->fail0 = mbd_calloc((size_t)m->n_fails + 1, 1);
  s->rows = mbd_calloc(ncomp + 1, sizeof(int));
  s->imp = mbd_calloc(ncomp + 1, sizeof(double));
  s->qd_minus = mbd_calloc(nq + 1, sizeof(double));
  s->cand = mbd_calloc(nc + 1, 1);
  s->zero = mbd_calloc(nc + 1, 1);
  s->dip_t1 = mbd_calloc(nc + 1, sizeof(double));
  s->dip_min = mbd_calloc(nc + 1, sizeof(double));
  if (!s->dip_t1 || !s->dip_min) goto oom;
  if (!s->yi || !s->g0 || !s->gd0 || !s->g1 || !s->gd1 || !s->lam0 || !s->fail0 || !s->rows || !s->imp ||
      !s->qd_minus || !s->cand || !s->zero)
    goto oom;
  if (!(s->dw = mbd_data_alloc(m, err))) goto fail;
  s->fslip = -1;
  s->fslide = -1;
  if (s->o.friction || m->n_mu > 0) {
    s->o.friction = 1;
    s->fdin = mbd_calloc((size_t)m->nin + 1, sizeof(double));
    s->fdqdd = mbd_calloc(nq + 1, sizeof(double));
    s->fdlam = mbd_calloc(ncomp + 1, sizeof(double));
    s->fr = mbd_calloc(7 * nc + 1, sizeof(double));
    s->fwin = mbd_calloc(nc + 1, sizeof *s->fwin);
    s->frun = mbd_calloc(nc + 1, sizeof *s->frun);
    s->vt0 = mbd_calloc(nc + 1, sizeof(double));
    if (!s->fdin || !s->fdqdd || !s->fdlam || !s->fr || !s->fwin || !s->frun || !s->vt0) goto oom;
    if (!(s->fw = mbd_tangent_ws_alloc(m, err))) goto fail;
    int any_slide = 0;
    for (int c = 0; c < m->nc; c++) any_slide |= m->contacts[c].slide;
    if (any_slide) {
      if (!(s->imp_slide = mbd_calloc(nc + 1, 1))) goto oom;
      if (!(s->dimp = mbd_data_alloc(m, err))) goto fail;
    }
  }
  if (!(s->integ = mbd_integ_alloc(s->o.method, 2 * nq, err))) goto fail;
  if (s->o.method == MBD_INTEG_DOPRI5) mbd_integ_set_tol(s->integ, s->o.rtol, s->o.atol);
  /* ode() is mbd_forward, which rejects a non-finite state and never
   * returns a non-finite q̈: the stepper need not check every stage again */
  mbd_integ_set_f_finite(s->integ, 1);
  s->use_red = m->n_red > 0;
  if (m->n_red > 0) {
    if (!(s->integ_r = mbd_calloc(nq + 1, sizeof *s->integ_r)) || !(s->yr = mbd_calloc(4 * nq + 1, sizeof(double))))
      goto oom;
    for (int k = 0; k < m->n_red; k++) {
      int ni = m->red[k].ni;
      if (s->integ_r[ni]) continue;
      if (!(s->integ_r[ni] = mbd_integ_alloc(s->o.method, 2 * (size_t)ni, err))) goto fail;
      if (s->o.method == MBD_INTEG_DOPRI5) mbd_integ_set_tol(s->integ_r[ni], s->o.rtol, s->o.atol);
      /* the step's end is evaluated once, by its last stage (DOPRI5) */
      mbd_integ_set_end_fn(s->integ_r[ni], ode_red_end);
      mbd_integ_set_f_finite(s->integ_r[ni], 1);
    }
  }
  return s;
oom:
  mbd_err_set(err, MBD_ENOMEM, "out of memory allocating the simulation");
fail:
  mbd_sim_free(s);
  return NULL;
}

void mbd_sim_free(mbd_sim *s)
{
  if (!s) return;
  mbd_integ_free(s->integ);
  if (s->integ_r)
    for (int k = 0; k <= s->m->nq; k++) mbd_integ_free(s->integ_r[k]);
  mbd_free(s->integ_r);
  mbd_free(s->yr);
  mbd_free(s->tYr);
  mbd_free(s->tydr);
  mbd_free(s->rto);
  mbd_free(s->rtd);
  mbd_data_free(s->dw);
  mbd_free(s->yi);
  mbd_free(s->g0);
  mbd_free(s->gd0);
  mbd_free(s->g1);
  mbd_free(s->gd1);
  mbd_free(s->lam0);
  mbd_free(s->fail0);
  mbd_free(s->rows);
  mbd_free(s->imp);
  mbd_free(s->floor_h);
  mbd_free(s->qd_minus);
  mbd_free(s->cand);
  mbd_free(s->zero);
  mbd_free(s->dip_t1);
  mbd_free(s->dip_min);
  mbd_tangent_ws_free(s->tw);
  mbd_free(s->tdin);
  mbd_free(s->tdq);
  mbd_free(s->tk);
  mbd_free(s->tydot);
  mbd_free(s->tpos);
  mbd_tangent_ws_free(s->fw);
  mbd_free(s->fdin);
  mbd_free(s->fdqdd);
  mbd_free(s->fdlam);
  mbd_free(s->fr);
  mbd_free(s->vt0);
  mbd_free(s->imp_slide);
  mbd_data_free(s->dimp);
  mbd_free(s->fwin);
  mbd_free(s->frun);
  mbd_free(s);
}

int mbd_sim_set_tangents(mbd_sim *s, int nt, double *dY, size_t ld, unsigned flags, mbd_err *err)
{
  const mbd_model *m = s->m;
  size_t nin = (size_t)m->nin, nq = (size_t)m->nq;
  int rc;
  memset(&s->tst, 0, sizeof s->tst);
  if (nt < 0 || (nt > 0 && (!dY || ld < nin)))
    return mbd_err_set(err, MBD_EINVAL, "tangents: %d directions with a stride of %zu (need %zu)",
                       nt, ld, nin);
  if (nt > s->nt_cap) {
    mbd_free(s->tdin);
    mbd_free(s->tdq);
    mbd_free(s->tk);
    s->tdin = mbd_calloc(nin * (size_t)nt + 1, sizeof(double));
    s->tdq = mbd_calloc(nq * (size_t)nt + 1, sizeof(double));
    s->tk = mbd_calloc(2 * nq * (size_t)nt + 1, sizeof(double));
    if (!s->tydot) s->tydot = mbd_calloc(2 * nq + 1, sizeof(double));
    if (m->n_red > 0) {   /* the reduced modes' tangents (red_tangents_*) */
      size_t nr = 1;
      for (int k = 0; k < m->n_red; k++)
        if ((size_t)m->red[k].n > nr) nr = (size_t)m->red[k].n;
      mbd_free(s->tYr);
      s->tYr = mbd_calloc(2 * nq * (size_t)nt + 1, sizeof(double));
      if (!s->tydr) s->tydr = mbd_calloc(2 * nq + 1, sizeof(double));
      if (!s->rto) s->rto = mbd_calloc(nr + 1, sizeof(double));
      mbd_free(s->rtd);   /* nt directions' tangents, rtd_ld apart */
      s->rtd_ld = nr;
      s->rtd = mbd_calloc(nr * (size_t)nt + 1, sizeof(double));
      if (!s->tYr || !s->tydr || !s->rto || !s->rtd) {
        s->nt = s->nt_cap = 0;
        return mbd_err_set(err, MBD_ENOMEM, "out of memory allocating the tangents");
      }
    }
    if (!s->tpos) s->tpos = mbd_calloc(2 * (size_t)m->ncomp * (nq + 1) + 1, sizeof(double));
    if (!s->tw && !(s->tw = mbd_tangent_ws_alloc(m, err))) {
      s->nt = s->nt_cap = 0;
      return MBD_ENOMEM;
    }
    if (!s->tdin || !s->tdq || !s->tk || !s->tydot || !s->tpos) {
      s->nt = s->nt_cap = 0;
      return mbd_err_set(err, MBD_ENOMEM, "out of memory allocating the tangents");
    }
    s->nt_cap = nt;
  }
  if ((rc = mbd_integ_set_tangents(s->integ, nt, err)) != MBD_OK) {
    s->nt = 0;
    return rc;
  }
  if (s->integ_r)
    for (int k = 0; k <= m->nq; k++)
      if (s->integ_r[k] && (rc = mbd_integ_set_tangents(s->integ_r[k], nt, err)) != MBD_OK) {
        s->nt = 0;
        return rc;
      }
  s->nt = nt;
  s->tY = nt > 0 ? dY : NULL;
  s->tld = ld;
  s->tflags = flags;
  return MBD_OK;
}

void mbd_sim_get_tangent_stats(const mbd_sim *s, mbd_sim_tangent_stats *st) { *st = s->tst; }

int mbd_sim_set_floor(mbd_sim *s, int n, const double *h, mbd_err *err)
{
  double *c = NULL;
  if (n < 0 || (n > 0 && !h)) return mbd_err_set(err, MBD_EINVAL, "floor: %d heights", n);
  for (int i = 0; i < n; i++)
    if (!isfinite(h[i]))
      return mbd_err_set(err, MBD_ENONFINITE, "floor: height %d (%g) is not finite", i + 1, h[i]);
  if (n > 0 && !(c = mbd_malloc((size_t)n * sizeof(double))))
    return mbd_err_set(err, MBD_ENOMEM, "out of memory");
  if (n > 0) memcpy(c, h, (size_t)n * sizeof(double));
  mbd_free(s->floor_h);
  s->floor_h = c;
  s->floor_n = n;
  s->floor_i = 0;
  return MBD_OK;
}

/* After an impact of foot c: the feet not enforced meet the floor at c's
 * level plus the sequence's next height (0 past its end: a level floor),
 * and with tangents δfloor = δfloor_c. */
static void floor_after_step(mbd_sim *s, mbd_data *d, int c)
{
  const mbd_model *m = s->m;
  size_t f0 = 2 * (size_t)m->nq + (size_t)m->np + (size_t)m->n_anchor;
  double h = s->floor_i < s->floor_n ? s->floor_h[s->floor_i] : 0.0;
  s->floor_i++;
  for (int k = 0; k < m->nc; k++) {
    if (!m->contacts[k].is_foot || d->active[k]) continue;
    d->floor[k] = d->floor[c] + h;
    for (int j = 0; j < s->nt; j++) s->tY[(size_t)j * s->tld + f0 + k] = s->tY[(size_t)j * s->tld + f0 + c];
  }
  d->dyn_valid = 0;
}

void mbd_sim_set_observer(mbd_sim *s, mbd_sim_observer f, void *ctx)
{
  s->obs = f;
  s->obs_ctx = ctx;
}

void mbd_sim_set_reduced(mbd_sim *s, int on) { s->use_red = on && s->m->n_red > 0; }

long mbd_sim_nfev(const mbd_sim *s)
{
  long n = mbd_integ_nfev(s->integ) + s->nfwd;
  if (s->integ_r)
    for (int k = 0; k <= s->m->nq; k++)
      if (s->integ_r[k]) n += mbd_integ_nfev(s->integ_r[k]);
  return n;
}

/* mbd_forward at a state of the run (a step's start or end, an event, a
 * force on the interpolant), counted: the one at a step's end is the next
 * step's first stage (give_slope), which the integrator then does not
 * evaluate (RK4: 3 of its 4 stages are its own) */
static int sim_forward(mbd_sim *s, mbd_data *d, mbd_err *err)
{
  s->nfwd++;
  return mbd_forward(s->m, d, err);
}

/* dydt = [qd, q̈(q, qd)] in the current mode */
static int ode(void *ctx, double t, const double *y, double *dydt, mbd_err *err)
{
  mbd_sim *s = ctx;
  const mbd_model *m = s->m;
  size_t nq = (size_t)m->nq;
  int rc;
  memcpy(s->dw->in, y, 2 * nq * sizeof(double));
  s->dw->t = t;
  if ((rc = mbd_forward(m, s->dw, err)) != MBD_OK) return rc;
  memcpy(dydt, y + nq, nq * sizeof(double));
  memcpy(dydt + nq, s->dw->qdd, nq * sizeof(double));
  return MBD_OK;
}

/* ode_red where the reduced equations cannot decide (s->dw holds the
 * stage's independent state): the state completed by the position tape and
 * the general path; out of line, so that the stages' path stays short */
static __attribute__((noinline)) int ode_red_general(mbd_sim *s, const double *y, double *dydt,
                                                     mbd_err *err)
{
  const mbd_model *m = s->m;
  const mbd_reduced *r = s->red;
  mbd_data *w = s->dw;
  int rc;
  mbd_reduced_positions(m, w, r);
  if ((rc = mbd_forward(m, w, err)) != MBD_OK) return rc;
  for (int k = 0; k < r->ni; k++) {
    dydt[k] = y[r->ni + k];
    dydt[r->ni + k] = w->qdd[r->qi[k]];
  }
  return MBD_OK;
}

/* dy/dt = [q̇_I, q̈_I] in a mode with reduced equations, y = [q_I | q̇_I]:
 * the reduced equations do not read the dependent coordinates of s->dw, and
 * its stage tape's prefix is current (step_start: nothing in a run writes
 * the parameters of s->dw after it).  Where they cannot decide (a pivot, a
 * value that is not finite), the dependent coordinates are completed and
 * the general path runs. */
static int ode_red(void *ctx, double t, const double *y, double *dydt, mbd_err *err)
{
  mbd_sim *s = ctx;
  const mbd_reduced *r = s->red;
  mbd_data *w = s->dw;
  const int ni = r->ni, *qi = r->qi;
  double *q = w->q, *qd = w->qd;
  const double *o = w->red;
  for (int k = 0; k < ni; k++) {
    q[qi[k]] = y[k];
    qd[qi[k]] = dydt[k] = y[ni + k];
  }
  w->t = t;
  s->end_ok = 0;
  /* mbd_forward_reduced_stage (prepared), the slope written directly (the
   * stage's q̈_I is read from dydt alone, not from w->qdd) */
  if (s->st_fn) s->st_fn(w->in, s->st_h, w->red);
  else mbd_eval_prepared(w, &w->red_hoist[3 * (r - s->m->red) + 2], r->tape_stage, w->red);
  w->dyn_valid = 0;
  if (!(s->dw_red = isfinite(o[r->schk]) != 0)) return ode_red_general(s, y, dydt, err);
  for (int k = 0; k < ni; k++) dydt[ni + k] = o[k];
  return MBD_OK;
}

/* mbd_reduced_run_prepared on s->dw, by the generated code directly */
static inline int red_run(mbd_sim *s, mbd_data *w)
{
  if (!s->rt_fn) return mbd_reduced_run_prepared(s->m, w, s->red);
  s->rt_fn(w->in, s->rt_h, w->red);
  w->dyn_valid = 0;
  return !isfinite(w->red[s->red->chk]);
}

/* ode_red at the new point of a step (DOPRI5's last stage): the run tape
 * instead of the stage tape, whose q̈_I it gives bit for bit, so that the
 * step's end (reduced_step_end) needs no evaluation of its own.  Where the
 * run tape's check fails, the stage decides as ode_red would, and the
 * step's end evaluates again (and then takes the general path). */
static int ode_red_end(void *ctx, double t, const double *y, double *dydt, mbd_err *err)
{
  mbd_sim *s = ctx;
  const mbd_reduced *r = s->red;
  mbd_data *w = s->dw;
  const int ni = r->ni, *qi = r->qi;
  double *q = w->q, *qd = w->qd;
  const double *o = w->red + r->qdd;
  for (int k = 0; k < ni; k++) {
    q[qi[k]] = y[k];
    qd[qi[k]] = dydt[k] = y[ni + k];
  }
  w->t = t;
  if (red_run(s, w)) return ode_red(ctx, t, y, dydt, err);
  s->end_ok = s->dw_red = 1;
  for (int k = 0; k < ni; k++) dydt[ni + k] = o[qi[k]];
  return MBD_OK;
}

/* [q_I | q̇_I] of d into y (2 ni) */
static void pack_red(const mbd_reduced *r, const mbd_data *d, double *y)
{
  for (int k = 0; k < r->ni; k++) {
    y[k] = d->q[r->qi[k]];
    y[r->ni + k] = d->qd[r->qi[k]];
  }
}

/* The tangents of the slope at the stage just evaluated by ode() (s->dw
 * holds its forward dynamics): the directions are the stage tangents dy
 * (2nq) with the parameters' and anchors' tangents of the run (tY), and
 * δk = [δqd ; δq̈]. */
static int ode_tangent(void *ctx, double t, const double *y, const double *dydt, int nt,
                       const double *dy, size_t ldy, double *ddydt, size_t ldd, mbd_err *err)
{
  mbd_sim *s = ctx;
  const mbd_model *m = s->m;
  size_t nq = (size_t)m->nq, nin = (size_t)m->nin;
  int rc;
  (void)t;
  (void)y;
  (void)dydt;
  for (int j = 0; j < nt; j++) {
    double *dj = s->tdin + (size_t)j * nin;
    memcpy(dj, dy + (size_t)j * ldy, 2 * nq * sizeof(double));
    memcpy(dj + 2 * nq, s->tY + (size_t)j * s->tld + 2 * nq, (nin - 2 * nq) * sizeof(double));
  }
  if ((rc = mbd_forward_tangents(m, s->dw, s->tw, nt, s->tdin, nin, s->tdq, nq, NULL, 0, err)) !=
      MBD_OK)
    return rc;
  for (int j = 0; j < nt; j++) {
    double *kj = ddydt + (size_t)j * ldd;
    memcpy(kj, dy + (size_t)j * ldy + nq, nq * sizeof(double));
    memcpy(kj + nq, s->tdq + (size_t)j * nq, nq * sizeof(double));
  }
  s->tst.tangents += nt;
  return MBD_OK;
}

/* Direction j of the tape input from the reduced tangent yr (2 ni): q_I,
 * q̇_I from yr, the parameters', anchors' and floor's from the run's tY; the
 * dependent entries 0 (the reduced tapes do not read them). */
static void red_direction(const mbd_sim *s, const mbd_reduced *r, const double *yr, int j,
                          double *din)
{
  const mbd_model *m = s->m;
  size_t nq = (size_t)m->nq, nin = (size_t)m->nin;
  memset(din, 0, 2 * nq * sizeof(double));
  for (int k = 0; k < r->ni; k++) {
    din[r->qi[k]] = yr[k];
    din[nq + r->qi[k]] = yr[r->ni + k];
  }
  memcpy(din + 2 * nq, s->tY + (size_t)j * s->tld + 2 * nq, (nin - 2 * nq) * sizeof(double));
}

/* The tangents of ode_red's slope at the stage it just evaluated: δk =
 * [δq̇_I ; δq̈_I], δq̈_I by forward mode on the same reduced tape.  Where ode_red
 * ran the general path (s->dw_red = 0: the full forward dynamics at the
 * completed state), the directions are completed onto the constraints and
 * the full tangents taken there (mbd_forward_tangents), as the values. */
static int ode_tangent_red(void *ctx, double t, const double *y, const double *dydt, int nt,
                           const double *dy, size_t ldy, double *ddydt, size_t ldd, mbd_err *err)
{
  mbd_sim *s = ctx;
  const mbd_model *m = s->m;
  const mbd_reduced *r = s->red;
  mbd_data *w = s->dw;
  size_t nq = (size_t)m->nq, nin = (size_t)m->nin;
  const int ni = r->ni;
  int rc;
  (void)t;
  (void)y;
  (void)dydt;
  for (int j = 0; j < nt; j++) {
    const double *dj = dy + (size_t)j * ldy;
    double *din = s->tdin + (size_t)j * nin, *kj = ddydt + (size_t)j * ldd;
    red_direction(s, r, dj, j, din);
    memcpy(kj, dj + ni, (size_t)ni * sizeof(double));
    if (!s->dw_red) mbd_reduced_complete_tangent(m, w, r, din, s->rto, s->rtd);
  }
  if (s->dw_red) {   /* every direction in one evaluation: the values once */
    mbd_reduced_tangents(m, w, r, nt, s->tdin, nin, s->rto, s->rtd, s->rtd_ld);
    for (int j = 0; j < nt; j++)
      memcpy(ddydt + (size_t)j * ldd + ni, s->rtd + (size_t)j * s->rtd_ld, (size_t)ni * sizeof(double));
  } else {
    if ((rc = mbd_forward_tangents(m, w, s->tw, nt, s->tdin, nin, s->tdq, nq, NULL, 0, err)) != MBD_OK)
      return rc;
    for (int j = 0; j < nt; j++)
      for (int k = 0; k < ni; k++) ddydt[(size_t)j * ldd + ni + k] = s->tdq[(size_t)j * nq + r->qi[k]];
  }
  s->tst.tangents += nt;
  return MBD_OK;
}

/* The run's full tangents s->tY (their 2nq state entries) from the reduced
 * ones s->tYr at the independent state of d: q_I, q̇_I copied, q_D and q̇_D
 * by the position tape's derivatives (mbd_reduced_complete_tangent). */
static void red_tangents_full(mbd_sim *s, mbd_data *d)
{
  const mbd_model *m = s->m;
  const mbd_reduced *r = s->red;
  size_t nq = (size_t)m->nq;
  for (int j = 0; j < s->nt; j++) {
    double *din = s->tdin;
    red_direction(s, r, s->tYr + (size_t)j * 2 * nq, j, din);
    mbd_reduced_complete_tangent(m, d, r, din, s->rto, s->rtd);
    memcpy(s->tY + (size_t)j * s->tld, din, 2 * nq * sizeof(double));
  }
}

/* the work data gets the run's parameters, anchors and mode */
static void sync_work(mbd_sim *s, const mbd_data *d) { mbd_data_copy_state(s->m, s->dw, d); }

/* interpolated state at time t into the work data (and s->yi); in a mode
 * with reduced equations the independent state, completed */
static int interp(mbd_sim *s, double t, mbd_err *err)
{
  int rc;
  if (s->ir) {
    const mbd_reduced *r = s->red;
    double *y = s->yr + 2 * s->m->nq;
    if ((rc = mbd_integ_interp(s->ir, t, y, err)) != MBD_OK) return rc;
    for (int k = 0; k < r->ni; k++) {
      s->dw->q[r->qi[k]] = y[k];
      s->dw->qd[r->qi[k]] = y[r->ni + k];
    }
    s->dw->t = t;
    s->dw_red = 0;   /* s->dw->red now holds the positions alone */
    mbd_reduced_positions(s->m, s->dw, r);
    memcpy(s->yi, s->dw->in, 2 * (size_t)s->m->nq * sizeof(double));
    return MBD_OK;
  }
  rc = mbd_integ_interp(s->integ, t, s->yi, err);
  if (rc != MBD_OK) return rc;
  memcpy(s->dw->in, s->yi, 2 * (size_t)s->m->nq * sizeof(double));
  s->dw->t = t;
  return MBD_OK;
}

/* normal gap and its rate for every contact at the state of data x */
static void gaps_from_pos(const mbd_model *m, const mbd_data *x, double *g, double *gd)
{
  int nq = m->nq;
  for (int c = 0; c < m->nc; c++) {
    int k = m->contacts[c].comp0;
    const double *D = x->pos + m->ncomp + (size_t)k * nq;
    double r = 0.0;
    for (int j = 0; j < nq; j++) r += D[j] * x->qd[j];
    g[c] = x->pos[k];
    if (gd) gd[c] = r;
  }
}

static void gaps(const mbd_model *m, mbd_data *x, double *g, double *gd)
{
  mbd_positions(m, x);
  gaps_from_pos(m, x, g, gd);
}

/* Minimum of the cubic Hermite through (0, g0, gd0 h) and (1, g1, gd1 h) on
 * (0, 1): returns the parameter of an interior minimum below 0, or -1. */
static double hermite_dip(double g0, double gd0, double g1, double gd1, double h)
{
  /* p(s) = a s^3 + b s^2 + c s + g0 */
  double m0 = gd0 * h, m1 = gd1 * h;
  double a = 2 * g0 + m0 - 2 * g1 + m1;
  double b = -3 * g0 - 2 * m0 + 3 * g1 - m1;
  double c = m0;
  double roots[2];
  int n = 0;
  if (fabs(a) > 1e-300) {
    double disc = 4 * b * b - 12 * a * c;
    if (disc >= 0) {
      double sq = sqrt(disc);
      roots[n++] = (-2 * b - sq) / (6 * a);
      roots[n++] = (-2 * b + sq) / (6 * a);
    }
  } else if (fabs(b) > 1e-300) {
    roots[n++] = -c / (2 * b);
  }
  double best = -1.0, bestv = 0.0;
  for (int i = 0; i < n; i++) {
    double sp = roots[i];
    if (!(sp > 0.0 && sp < 1.0)) continue;
    double v = ((a * sp + b) * sp + c) * sp + g0;
    double curv = 6 * a * sp + 2 * b;
    if (curv > 0 && v < bestv) {
      bestv = v;
      best = sp;
    }
  }
  return best;
}

/* A fail condition is true or false; one that evaluates to NaN (0/0, the
 * square root of a negative number, ...) is neither, and is an error naming
 * the condition and the time (C would count NaN as true).  x holds the
 * conditions at time t (mbd_fails or mbd_aux). */
static int check_fails(const mbd_model *m, const mbd_data *x, double t, mbd_err *err)
{
  for (int i = 0; i < m->n_fails; i++)
    if (isnan(x->aux[m->aux.fails + i]))
      return mbd_err_set(err, MBD_ENONFINITE,
                         "t = %.9g: fail condition '%s' is not a number (NaN): it is neither true "
                         "nor false", t, m->fail_names[i]);
  return MBD_OK;
}

/* The friction need r = |F_t|/F_n of contact c from the forces lam and, if
 * rd is not NULL, its rate from their rates dlam: ṙ = (|F_t|' F_n − |F_t|
 * Ḟ_n)/F_n².  F_n <= 0 (at a lift-off): INFINITY unless F_t = 0 too. */
static void fr_need(const mbd_model *m, const double *lam, const double *dlam, int c, double *r,
                    double *rd)
{
  const mbd_contact *ct = &m->contacts[c];
  int k = ct->comp0;
  double fn = lam[k], ft2 = 0.0, ftd = 0.0, dt2 = 0.0;
  for (int j = 1; j < ct->ncomp; j++) {
    ft2 += lam[k + j] * lam[k + j];
    if (dlam) {
      ftd += lam[k + j] * dlam[k + j];
      dt2 += dlam[k + j] * dlam[k + j];
    }
  }
  double ft = sqrt(ft2);
  if (rd) *rd = 0.0;
  if (!(fn > 0.0)) {
    *r = ft > 0.0 ? INFINITY : 0.0;
    return;
  }
  *r = ft / fn;
  if (rd) {
    double dft = ft > 0.0 ? ftd / ft : sqrt(dt2);   /* |F_t|' (one-sided at F_t = 0) */
    *rd = (dft * fn - ft * dlam[k]) / (fn * fn);
  }
}

/* Event functions evaluated on the interpolant. */
enum { FN_GAP, FN_FORCE, FN_FAIL, FN_SLIP, FN_STICK };

/* s v_t = s D_t qd: the slip speed of sliding contact c (its tangential
 * row's rate, signed by its slide direction s) at x, x->pos current */
static double slip_speed(const mbd_model *m, const mbd_data *x, int c)
{
  const double *Dt = x->pos + m->ncomp + (size_t)(m->contacts[c].comp0 + 1) * m->nq;
  double v = 0.0;
  for (int j = 0; j < m->nq; j++) v += Dt[j] * x->qd[j];
  return x->slide[c] * v;
}

static int event_fn(mbd_sim *s, int kind, int idx, double t, double *val, mbd_err *err)
{
  const mbd_model *m = s->m;
  int rc = interp(s, t, err);
  if (rc != MBD_OK) return rc;
  switch (kind) {
  case FN_GAP:
    /* in a reduced mode interp() completed g and D with the state (the
     * mode's position tape: the gaps the step's end saw too) */
    if (!s->ir) mbd_positions(m, s->dw);
    *val = s->dw->pos[m->contacts[idx].comp0];
    break;
  case FN_FORCE:
    if ((rc = sim_forward(s, s->dw, err)) != MBD_OK) return rc;
    *val = s->dw->lambda[m->contacts[idx].comp0];
    break;
  case FN_FAIL:
    mbd_fails(m, s->dw);
    if ((rc = check_fails(m, s->dw, t, err)) != MBD_OK) return rc;
    *val = s->dw->aux[m->aux.fails + idx] != 0.0 ? -1.0 : 1.0;
    break;
  case FN_SLIP: {   /* mu − |F_t|/F_n */
    double r;
    if ((rc = mbd_forward(m, s->dw, err)) != MBD_OK) return rc;
    fr_need(m, s->dw->lambda, NULL, idx, &r, NULL);
    *val = FMU(s, idx) - r;
    break;
  }
  case FN_STICK:   /* s v_t */
    mbd_positions(m, s->dw);
    *val = slip_speed(m, s->dw, idx);
    break;
  }
  return MBD_OK;
}

/* Normal gap of contact c and its rate D_n qd on the interpolant at t. */
static int gap_rate_at(mbd_sim *s, int c, double t, double *g, double *gd, mbd_err *err)
{
  const mbd_model *m = s->m;
  int rc = interp(s, t, err), k = m->contacts[c].comp0;
  if (rc != MBD_OK) return rc;
  if (!s->ir) mbd_positions(m, s->dw);   /* (a reduced mode's interp() did) */
  const double *D = s->dw->pos + m->ncomp + (size_t)k * m->nq;
  double r = 0.0;
  for (int j = 0; j < m->nq; j++) r += D[j] * s->dw->qd[j];
  *g = s->dw->pos[k];
  *gd = r;
  return MBD_OK;
}

/* The gap of contact c is positive at both ends of the step [t0, t1]: does it
 * dip to zero or below inside?  First the minimum of the cubic Hermite through
 * the end values is tried (cheap); then, when the gap falls at t0 and rises at
 * t1, the interior minimum of the true gap on the interpolant is searched for
 * as the root of its rate (Illinois), stopping at the first point found with
 * gap <= 0.  (The cubic of the gap alone misses dips when the gap is far from
 * cubic over the step, e.g. a fast swing with a large RK4 step.)  On success
 * *found = 1 and (b, fb) is a point with fb <= 0. */
static int find_dip(mbd_sim *s, int c, double t0, double t1, double g0, double gd0, double g1,
                    double gd1, double *b, double *fb, int *found, mbd_err *err)
{
  double h = t1 - t0, g, gd;
  int rc;
  *found = 0;
  s->dip_t1[c] = t1;
  s->dip_min[c] = -INFINITY;
  double sp = hermite_dip(g0, gd0, g1, gd1, h);
  if (sp >= 0.0) {
    *b = t0 + sp * h;
    if ((rc = event_fn(s, FN_GAP, c, *b, fb, err)) != MBD_OK) return rc;
    if (*fb <= 0.0) {
      *found = 1;
      return MBD_OK;
    }
  }
  if (!(gd0 < 0.0 && gd1 > 0.0)) {
    s->dip_min[c] = INFINITY;
    return MBD_OK;
  }
  double a = t0, ra = gd0, z = t1, rz = gd1, gmin = INFINITY;
  int side = 0;
  for (int it = 0; it < 100; it++) {
    if (z - a <= 1e-10 * h) break;
    double tc = (a * rz - z * ra) / (rz - ra);
    if (!(tc > a && tc < z)) tc = 0.5 * (a + z);
    if ((rc = gap_rate_at(s, c, tc, &g, &gd, err)) != MBD_OK) return rc;
    if (!(g >= gmin)) gmin = g;
    if (g <= 0.0) {
      *b = tc;
      *fb = g;
      *found = 1;
      return MBD_OK;
    }
    if (gd < 0.0) {
      a = tc;
      ra = gd;
      if (side == 1) rz *= 0.5;
      side = 1;
    } else {
      z = tc;
      rz = gd;
      if (side == -1) ra *= 0.5;
      side = -1;
      if (gd == 0.0) break;
    }
  }
  s->dip_min[c] = gmin;
  return MBD_OK;
}

/* Root of an event function with fa > 0 >= fb on [a, b] (Illinois; plain
 * bisection for the boolean fail conditions), to about 1e-14 s. */
static int locate(mbd_sim *s, int kind, int idx, double a, double fa, double b, double fb,
                  double *root, mbd_err *err)
{
  int side = 0, rc;
  for (int it = 0; it < 200; it++) {
    double w = b - a;
    if (w <= 1e-14 + 4e-16 * fabs(b)) break;
    double c = kind == FN_FAIL ? 0.5 * (a + b) : (a * fb - b * fa) / (fb - fa);
    if (!(c > a && c < b)) c = 0.5 * (a + b);
    double fc;
    if ((rc = event_fn(s, kind, idx, c, &fc, err)) != MBD_OK) return rc;
    if (fc > 0.0) {
      a = c;
      fa = fc;
      if (side == 1 && kind != FN_FAIL) fb *= 0.5;
      side = 1;
    } else {
      b = c;
      fb = fc;
      if (side == -1 && kind != FN_FAIL) fa *= 0.5;
      side = -1;
      if (fc == 0.0) break;
    }
  }
  *root = b;   /* first point on the far side (gap <= 0, force <= 0, fail true) */
  return MBD_OK;
}

/* ------------------------------------------------------- friction need */

static int fr_tracked(const mbd_sim *s, const mbd_data *d, int c)
{
  return s->fw && d->active[c] && s->m->contacts[c].ncomp > 1;
}

/* λ̇ at the state of x, right after mbd_forward(m, x): the forward-dynamics
 * tangent along [qd ; q̈ ; 0] into s->fdlam. */
static int fr_lamdot(mbd_sim *s, mbd_data *x, mbd_err *err)
{
  const mbd_model *m = s->m;
  size_t nq = (size_t)m->nq;
  /* while a contact slides the rates are not computed (0: the needs at the
   * step ends alone; a sliding contact's need is its mu) */
  for (int c = 0; c < m->nc; c++)
    if (x->slide[c] && x->active[c]) {
      memset(s->fdlam, 0, (size_t)m->ncomp * sizeof(double));
      return MBD_OK;
    }
  memset(s->fdin, 0, (size_t)m->nin * sizeof(double));
  memcpy(s->fdin, x->qd, nq * sizeof(double));
  memcpy(s->fdin + nq, x->qdd, nq * sizeof(double));
  return mbd_forward_tangent(m, x, s->fw, s->fdin, s->fdqdd, s->fdlam, err);
}

static void fr_note(mbd_friction_need *w, double r, double t)
{
  if (!w->has_stance || r > w->stance) {
    w->stance = r;
    w->t_stance = t;
  }
  w->has_stance = 1;
}

static void fr_note2(mbd_sim *s, int c, double r, double t)
{
  fr_note(&s->fwin[c], r, t);
  fr_note(&s->frun[c], r, t);
}

/* The run's coefficients (aux outputs at its parameters), the records reset. */
static int fr_run_start(mbd_sim *s, mbd_err *err)
{
  const mbd_model *m = s->m;
  if (!s->fw) return MBD_OK;
  mbd_aux(m, s->dw);
  for (int c = 0; c < m->nc; c++) {
    const mbd_contact *ct = &m->contacts[c];
    double mu = ct->mu >= 0 ? s->dw->aux[m->aux.mu + ct->mu] : INFINITY;
    if (!(mu >= 0.0) || (ct->mu >= 0 && !isfinite(mu)))
      return mbd_err_set(err, MBD_EMODEL,
                         "%s:%d: contact '%s': friction coefficient mu = %g at this run's "
                         "parameters (it must be finite and >= 0)",
                         m->file ? m->file : "model", ct->line, ct->name, mu);
    FMU(s, c) = mu;
    memset(&s->fwin[c], 0, sizeof s->fwin[c]);
    memset(&s->frun[c], 0, sizeof s->frun[c]);
    s->fwin[c].mu = s->frun[c].mu = mu;
  }
  return MBD_OK;
}

/* At a mode start (d after mbd_forward): the needs and rates of the
 * enforced contacts, noted in the run (the window gets them with the next
 * step, fr_commit: an impact's observer still sees the window it ends);
 * s->fslip names one already over its mu. */
static int fr_start(mbd_sim *s, mbd_data *d, mbd_err *err)
{
  const mbd_model *m = s->m;
  int rc;
  s->fslip = -1;
  s->fslide = -1;
  if (!s->fw) return MBD_OK;
  if ((rc = fr_lamdot(s, d, err)) != MBD_OK) return rc;
  for (int c = 0; c < m->nc; c++) {
    if (!fr_tracked(s, d, c)) continue;
    fr_need(m, d->lambda, s->fdlam, c, &FR0(s, c), &FRD0(s, c));
    fr_note(&s->frun[c], FR0(s, c), d->t);
    if (d->slide[c]) continue;   /* its need is its mu */
    if (FR0(s, c) > FMU(s, c) && m->contacts[c].slide) {   /* it starts sliding here */
      if (s->fslide < 0) s->fslide = c;
      continue;
    }
    if (FR0(s, c) > FMU(s, c) && s->fslip < 0) {
      s->fslip = c;
      fr_note2(s, c, FR0(s, c), d->t);
    }
  }
  return MBD_OK;
}

/* need and rate of contact c on the interpolant at t */
static int fr_at(mbd_sim *s, int c, double t, double *r, double *rd, mbd_err *err)
{
  int rc = interp(s, t, err);
  if (rc == MBD_OK) rc = mbd_forward(s->m, s->dw, err);
  if (rc == MBD_OK) rc = fr_lamdot(s, s->dw, err);
  if (rc != MBD_OK) return rc;
  fr_need(s->m, s->dw->lambda, s->fdlam, c, r, rd);
  return MBD_OK;
}

/* The step [t0, t1] just taken (d at t1 after mbd_forward): the needs at
 * its end, an interior maximum (a root of the rate on the interpolant,
 * Illinois) and the first crossing of mu (*ts, contact *cs; INFINITY if
 * none).  Nothing is recorded until fr_commit. */
static int fr_step(mbd_sim *s, mbd_data *d, double t0, double t1, double *ts, int *cs,
                   mbd_err *err)
{
  const mbd_model *m = s->m;
  int rc;
  *ts = INFINITY;
  *cs = -1;
  if (!s->fw) return MBD_OK;
  if ((rc = fr_lamdot(s, d, err)) != MBD_OK) return rc;
  for (int c = 0; c < m->nc; c++) {
    if (!fr_tracked(s, d, c)) continue;
    fr_need(m, d->lambda, s->fdlam, c, &FR1(s, c), &FRD1(s, c));
  }
  for (int c = 0; c < m->nc; c++) {
    if (!fr_tracked(s, d, c)) continue;
    double r0 = FR0(s, c), r1 = FR1(s, c), rd0 = FRD0(s, c), rd1 = FRD1(s, c);
    FPT(s, c) = -1.0;
    if (rd0 > 0.0 && rd1 < 0.0 && isfinite(r0) && isfinite(r1)) {
      double a = t0, fa = rd0, b = t1, fb = rd1, bt = t0, br = r0, r, rd;
      int side = 0;
      for (int it = 0; it < 100 && b - a > 1e-13 + 4e-16 * fabs(b); it++) {
        double tc = (a * fb - b * fa) / (fb - fa);
        if (!(tc > a && tc < b)) tc = 0.5 * (a + b);
        if ((rc = fr_at(s, c, tc, &r, &rd, err)) != MBD_OK) return rc;
        if (r > br) {
          br = r;
          bt = tc;
        }
        if (rd > 0.0) {
          a = tc;
          fa = rd;
          if (side == 1) fb *= 0.5;
          side = 1;
        } else {
          b = tc;
          fb = rd;
          if (side == -1) fa *= 0.5;
          side = -1;
          if (rd == 0.0) break;
        }
      }
      if (br > fmax(r0, r1)) {
        FPT(s, c) = bt;
        FPR(s, c) = br;
      }
    }
    if (!isfinite(FMU(s, c)) || d->slide[c]) continue;
    double b = FPT(s, c) >= 0.0 && FPR(s, c) > FMU(s, c) ? FPT(s, c) : r1 > FMU(s, c) ? t1 : -1.0;
    if (b < 0.0 || !(r0 <= FMU(s, c))) continue;
    double fb, root;
    if ((rc = event_fn(s, FN_SLIP, c, b, &fb, err)) != MBD_OK) return rc;
    if ((rc = locate(s, FN_SLIP, c, t0, FMU(s, c) - r0, b, fb, &root, err)) != MBD_OK) return rc;
    if (root < *ts) {
      *ts = root;
      *cs = c;
    }
  }
  return MBD_OK;
}

/* Record the step's needs up to tcut (t1, or the time of an event inside
 * it); at t1 its end becomes the next step's start. */
static void fr_commit(mbd_sim *s, const mbd_data *d, double t0, double t1, double tcut)
{
  if (!s->fw) return;
  for (int c = 0; c < s->m->nc; c++) {
    if (!fr_tracked(s, d, c)) continue;
    fr_note2(s, c, FR0(s, c), t0);
    if (FPT(s, c) >= 0.0 && FPT(s, c) <= tcut) fr_note2(s, c, FPR(s, c), FPT(s, c));
    if (t1 <= tcut) {
      fr_note2(s, c, FR1(s, c), t1);
      FR0(s, c) = FR1(s, c);
      FRD0(s, c) = FRD1(s, c);
    }
  }
}

/* At an event (d after mbd_forward at its time): the needs there. */
static void fr_event(mbd_sim *s, const mbd_data *d)
{
  if (!s->fw) return;
  for (int c = 0; c < s->m->nc; c++) {
    if (!fr_tracked(s, d, c)) continue;
    double r;
    fr_need(s->m, d->lambda, NULL, c, &r, NULL);
    fr_note2(s, c, r, d->t);
  }
}

/* After an impact at t (the last solve in s->rows, s->imp): |P_t|/P_n of
 * every contact with a tangential component in it; returns the first over
 * its mu, or -1. */
static int fr_impact(mbd_sim *s, double t)
{
  const mbd_model *m = s->m;
  int slip = -1;
  if (!s->fw) return -1;
  for (int c = 0; c < m->nc; c++) {
    const mbd_contact *ct = &m->contacts[c];
    double pn = 0.0, pt2 = 0.0, r;
    int in = 0;
    if (ct->ncomp < 2) continue;
    for (int i = 0; i < s->n_imp; i++) {
      int j = s->rows[i] - ct->comp0;
      if (j < 0 || j >= ct->ncomp) continue;
      in = 1;
      if (j == 0) pn = s->imp[i];
      else pt2 += s->imp[i] * s->imp[i];
    }
    if (!in) continue;
    r = pn > 0.0 ? sqrt(pt2) / pn : pt2 > 0.0 ? INFINITY : 0.0;
    if (s->imp_slide && s->imp_slide[c]) r = FMU(s, c);   /* it slid: P_t = −μ s P_n */
    s->fwin[c].has_impact = 1;
    s->fwin[c].impact = r;
    s->fwin[c].t_impact = t;
    if (!s->frun[c].has_impact || r > s->frun[c].impact) {
      s->frun[c].impact = r;
      s->frun[c].t_impact = t;
    }
    s->frun[c].has_impact = 1;
    if (r > FMU(s, c) && slip < 0) slip = c;
  }
  return slip;
}

/* A new window after an impact (its observer calls are done). */
static void fr_window_reset(mbd_sim *s)
{
  if (!s->fw) return;
  for (int c = 0; c < s->m->nc; c++) {
    double mu = s->fwin[c].mu;
    memset(&s->fwin[c], 0, sizeof s->fwin[c]);
    s->fwin[c].mu = mu;
  }
}

int mbd_sim_friction(const mbd_sim *s, int contact, int which, mbd_friction_need *out)
{
  if (!s->fw || contact < 0 || contact >= s->m->nc || s->m->contacts[contact].ncomp < 2)
    return MBD_EINVAL;
  *out = which ? s->frun[contact] : s->fwin[contact];
  return MBD_OK;
}

static int notify(mbd_sim *s, const mbd_data *d, const mbd_event *ev)
{
  return s->obs ? s->obs(s->obs_ctx, s->m, d, ev) : 0;
}

/* ----------------------------------------------------- Coulomb sliding */

/* s v_t of every sliding contact at d (d->pos current) into s->vt0 */
static void slide_speeds(mbd_sim *s, const mbd_data *d)
{
  if (!s->vt0) return;
  for (int c = 0; c < s->m->nc; c++)
    s->vt0[c] = d->active[c] && d->slide[c] ? slip_speed(s->m, d, c) : 0.0;
}

/* Sticking contact c (d after mbd_forward, its need at mu or over it)
 * starts sliding against its friction force: s = −sign(F_t), so the force
 * −μ s F_n it slides with continues the sticking one. */
static void slide_begin(mbd_sim *s, mbd_data *d, int c)
{
  d->slide[c] = d->lambda[s->m->contacts[c].comp0 + 1] > 0.0 ? -1 : 1;
  d->slide_mu[c] = FMU(s, c);
  d->dyn_valid = 0;
}

/* Sliding contact c where its slip velocity is zero: it sticks where it is
 * (the foothold anchor re-set there, the velocities projected onto its
 * rows), unless the need of sticking there exceeds mu: then it slides on,
 * the other way. */
static int slide_end(mbd_sim *s, mbd_data *d, int c, mbd_err *err)
{
  int rc;
  double r;
  d->slide[c] = 0;
  d->dyn_valid = 0;
  mbd_anchor_contact(s->m, d, c);
  if ((rc = mbd_project_active(s->m, d, err)) != MBD_OK) return rc;
  if ((rc = sim_forward(s, d, err)) != MBD_OK) return rc;
  fr_need(s->m, d->lambda, NULL, c, &r, NULL);
  if (r > FMU(s, c)) slide_begin(s, d, c);
  return MBD_OK;
}

static int step_start(mbd_sim *s, mbd_data *d, mbd_err *err);
static int project_active(mbd_sim *s, mbd_data *d, mbd_err *err);

/* At a mode start (after step_start): each contact with slide="coulomb"
 * over its mu there (s->fslide) starts sliding, one at a time, each a new
 * mode (at most nc).  *stop: the observer stopped the run. */
static int slide_at_start(mbd_sim *s, mbd_data *d, int *stop, mbd_err *err)
{
  int rc;
  *stop = 0;
  for (int it = 0; s->fslide >= 0 && it <= s->m->nc; it++) {
    mbd_event ev;
    int c = s->fslide;
    memset(&ev, 0, sizeof ev);
    ev.kind = MBD_EV_SLIDE;
    ev.t = d->t;
    ev.contact = c;
    ev.drift = s->drift;
    if (notify(s, d, &ev)) {
      *stop = 1;
      return MBD_OK;
    }
    slide_begin(s, d, c);
    ev.dir = d->slide[c];
    ev.phase = 1;
    if ((rc = project_active(s, d, err)) != MBD_OK) return rc;
    mbd_integ_reset(s->integ);
    sync_work(s, d);
    if ((rc = step_start(s, d, err)) != MBD_OK) return rc;
    if (notify(s, d, &ev)) {
      *stop = 1;
      return MBD_OK;
    }
  }
  return MBD_OK;
}

/* An inactive contact whose gap is within this of zero at an impact, and
 * closing, strikes at the same instant (a length, or an angle for a stop). */
#define MBD_SIM_TOUCH 1e-10

/* Impact of contact c (eq 6) with the unilateral active-set check.
 * Simultaneous strikes: every other inactive contact that touches at this
 * instant (|gap| <= MBD_SIM_TOUCH), closes (D_n qd < 0) and whose guard (if
 * any) holds joins the impact with c; the event is named after c, the
 * lowest-numbered of them (see the tie rule in mbd_sim_run).
 * Returns MBD_OK and sets *outcome (RUNNING or STOPPED). */
static int do_impact(mbd_sim *s, mbd_data *d, int c, mbd_event *ev, mbd_outcome *outcome,
                     mbd_err *err)
{
  const mbd_model *m = s->m;
  int nq = m->nq, rc, n, prev_foot = -1;
  double e0 = mbd_energy(m, d);

  /* the struck contact joins, and whatever strikes with it */
  gaps(m, d, s->g0, s->gd0);
  mbd_aux(m, d);
  for (int k = 0; k < m->nc; k++) {
    int holds;
    s->cand[k] = d->active[k] || k == c;
    if (s->cand[k] || !(fabs(s->g0[k]) <= MBD_SIM_TOUCH) || !(s->gd0[k] < 0.0)) continue;
    if ((rc = mbd_guard(m, d, k, &holds, err)) != MBD_OK) return rc;
    if (!holds) continue;
    s->cand[k] = 1;
  }
  /* new footholds: anchor += g_t (tangents: δanchor += δg_t) */
  if (s->nt > 0) {
    size_t npos = (size_t)m->ncomp * ((size_t)nq + 1);
    for (int j = 0; j < s->nt; j++) {
      double *y = s->tY + (size_t)j * s->tld, *dpos = s->tpos + npos;
      mbd_tape_eval_tangent(m->tape_pos, d->in, y, s->tpos, dpos, d->work);
      for (int k = 0; k < m->nc; k++)
        if (s->cand[k] && !d->active[k])   /* anchor a belongs to component 1 + a */
          for (int a = 0; a < m->contacts[k].n_anchor; a++)
            y[2 * nq + m->np + m->contacts[k].anchor0 + a] += dpos[m->contacts[k].comp0 + 1 + a];
    }
  }
  for (int k = 0; k < m->nc; k++)
    if (s->cand[k] && !d->active[k]) mbd_anchor_contact(m, d, k);
  /* land exactly on the constraints: the enforced ones, and the gaps of the
   * struck (their rolling functions are zero by the new anchors) */
  n = 0;
  for (int k = 0; k < m->nc; k++) {
    if (d->active[k])
      for (int j = 0; j < m->contacts[k].ncomp; j++) s->rows[n++] = m->contacts[k].comp0 + j;
    else if (s->cand[k])
      s->rows[n++] = m->contacts[k].comp0;
  }
  if (s->nt == 0) rc = mbd_project(m, d, n, s->rows, 0, NULL, NULL, err);
  else rc = mbd_project_tangents(m, d, s->tw, n, s->rows, 0, NULL, s->nt, s->tY, s->tld, err);
  if (rc != MBD_OK) return rc;
  memcpy(s->qd_minus, d->qd, (size_t)nq * sizeof(double));
  /* The unilateral impact (eq 6 with complementarity): start from the
   * struck contacts alone; a contact at zero gap (enforced before) whose
   * normal velocity after the impact would close joins the set; a member
   * whose normal impulse would pull leaves it.  For a walker: the front foot
   * takes the impact and the hind foot must separate (the paper's check). */
  unsigned char *zero = s->zero;
  for (int k = 0; k < m->nc; k++) {
    zero[k] = s->cand[k] && !(d->active[k] && k != c);   /* 1: struck */
    if (d->active[k] && k != c) zero[k] = 2;             /* 2: at zero gap */
    /* a latch (liftoff="hold") that is engaged takes part in the impact */
    if (d->active[k] && m->contacts[k].liftoff == MBD_LIFTOFF_HOLD) zero[k] = 1;
    s->cand[k] = zero[k] == 1;
  }
  int iter;
  for (iter = 0; iter < 4 * m->nc + 4; iter++) {
    n = 0;
    for (int k = 0; k < m->nc; k++)
      if (s->cand[k])   /* a contact sliding through the impact: its normal row */
        for (int j = 0; j < (d->slide[k] ? 1 : m->contacts[k].ncomp); j++)
          s->rows[n++] = m->contacts[k].comp0 + j;
    memcpy(d->qd, s->qd_minus, (size_t)nq * sizeof(double));
    rc = n ? mbd_impact(m, d, n, s->rows, s->imp, err) : MBD_OK;
    if (rc == MBD_ESINGULAR) {
      /* the contacts needed to stop penetration are redundant: no motion
       * is left that satisfies them all — the walker has stopped */
      memcpy(d->qd, s->qd_minus, (size_t)nq * sizeof(double));
      *outcome = MBD_OUT_STOPPED;
      ev->energy_loss = 0.0;
      return MBD_OK;
    }
    if (rc != MBD_OK) return rc;
    /* the most tensile normal impulse leaves the set */
    int worst = -1;
    double wv = 0.0, scale = 0.0;
    for (int i = 0; i < n; i++) scale = fmax(scale, fabs(s->imp[i]));
    for (int i = 0; i < n; i++) {
      int k = -1;
      for (int q = 0; q < m->nc; q++)
        if (m->contacts[q].comp0 == s->rows[i]) k = q;
      if (k >= 0 && m->contacts[k].liftoff == MBD_LIFTOFF_HOLD) continue;   /* latches pull too */
      if (k >= 0 && s->imp[i] < wv && s->imp[i] < -1e-12 * scale) {
        wv = s->imp[i];
        worst = k;
      }
    }
    if (worst >= 0) {
      s->cand[worst] = 0;
      if (worst == c) {   /* the struck contact itself would pull: no impact */
        memcpy(d->qd, s->qd_minus, (size_t)nq * sizeof(double));
        *outcome = MBD_OUT_RUNNING;
        ev->impulse = 0.0;
        return MBD_OK;
      }
      continue;
    }
    /* the most closing contact at zero gap joins */
    gaps(m, d, s->g0, s->gd0);
    double vmax = 0.0, gv = 0.0;
    int join = -1;
    for (int k = 0; k < nq; k++) vmax = fmax(vmax, fabs(d->qd[k]));
    for (int k = 0; k < m->nc; k++)
      if (zero[k] && !s->cand[k] && s->gd0[k] < -1e-9 * (1.0 + vmax) && s->gd0[k] < gv) {
        gv = s->gd0[k];
        join = k;
      }
    if (join < 0) break;
    s->cand[join] = 1;
  }
  if (iter == 4 * m->nc + 4) {
    *outcome = MBD_OUT_STOPPED;
    return MBD_OK;
  }
  /* the tangents of eq (6) with the contact set of the impulses applied
   * (right after that mbd_impact: its factorisation is in d) */
  for (int j = 0; j < s->nt && n > 0; j++) {
    double *y = s->tY + (size_t)j * s->tld;
    if ((rc = mbd_impact_tangent(m, d, s->tw, n, s->rows, s->qd_minus, s->imp, y, s->tk, NULL,
                                 err)) != MBD_OK)
      return rc;
    memcpy(y + nq, s->tk, (size_t)nq * sizeof(double));
  }
  s->n_imp = n;
  for (int i = 0; i < n; i++)
    if (s->rows[i] == m->contacts[c].comp0) ev->impulse = s->imp[i];
  /* left-out contacts must separate */
  double vmax = 0.0;
  for (int k = 0; k < nq; k++) vmax = fmax(vmax, fabs(d->qd[k]));
  gaps(m, d, s->g0, s->gd0);
  *outcome = MBD_OUT_RUNNING;
  for (int k = 0; k < m->nc; k++) {
    if (d->active[k] && !s->cand[k]) {
      if (m->contacts[k].is_foot && prev_foot < 0) prev_foot = k;
      if (s->gd0[k] < -1e-9 * (1.0 + vmax)) *outcome = MBD_OUT_STOPPED;
    }
  }
  if (vmax < 1e-12) *outcome = MBD_OUT_STOPPED;
  /* a latch opens when the contact it is released with leaves the ground */
  for (int k = 0; k < m->nc; k++) {
    int r = m->contacts[k].release_with;
    if (s->cand[k] && m->contacts[k].liftoff == MBD_LIFTOFF_HOLD && r >= 0 && d->active[r] &&
        !s->cand[r])
      s->cand[k] = 0;
  }
  memcpy(d->active, s->cand, (size_t)m->nc);
  ev->energy_loss = e0 - mbd_energy(m, d);
  ev->step_length = prev_foot >= 0 && m->contacts[c].n_anchor > 0 && m->contacts[prev_foot].n_anchor > 0
                        ? d->anchor[m->contacts[c].anchor0] - d->anchor[m->contacts[prev_foot].anchor0]
                        : 0.0;
  return MBD_OK;
}

/* A sliding impact (slide="coulomb"), after do_impact's sticking law at
 * the state s->dimp had before it: the first contact with slide="coulomb"
 * whose impulses need more than its mu slides through the impact instead —
 * the state restored, the contact marked sliding with s = −sign P_t (its
 * friction impulse −μ s P_n keeps the sticking one's direction) and the
 * impact solved again — until none does (at most nc contacts).  After it a
 * contact that slid slides on in the new mode while its slip velocity is
 * s-signed, or sticks at zero slip (its foothold where it struck); its
 * impact need is its mu (fr_impact).  The observer sees a slide event (and
 * a stick) at the impact, before the impact's phase 1. */
static int slide_impact(mbd_sim *s, mbd_data *d, int c, mbd_event *ev, mbd_outcome *oc, int *stop,
                        mbd_err *err)
{
  const mbd_model *m = s->m;
  int rc, any = 0;
  *stop = 0;
  memset(s->imp_slide, 0, (size_t)m->nc);
  /* (also when the sticking law stopped all motion: sliding may leave some) */
  for (int it = 0; it < m->nc && d->active[c]; it++) {
    int sc = -1;
    double pt_sc = 0.0;
    for (int k = 0; k < m->nc && sc < 0; k++) {
      const mbd_contact *ct = &m->contacts[k];
      double pn = 0.0, pt = 0.0;
      int in = 0;
      if (!ct->slide || s->imp_slide[k]) continue;
      for (int i = 0; i < s->n_imp; i++) {
        if (s->rows[i] == ct->comp0) pn = s->imp[i], in = 1;
        if (s->rows[i] == ct->comp0 + 1) pt = s->imp[i];
      }
      if (in && (pn > 0.0 ? fabs(pt) / pn : pt != 0.0 ? INFINITY : 0.0) > FMU(s, k)) {
        sc = k;
        pt_sc = pt;
      }
    }
    if (sc < 0) break;
    if (s->nt > 0)
      return mbd_err_set(err, MBD_EINVAL,
                         "t = %.9g: contact '%s' slides through the impact: the tangents (the exact "
                         "Jacobian) are not carried through Coulomb sliding (--jacobian central "
                         "differences the map instead)", d->t, m->contacts[sc].name);
    s->imp_slide[sc] = pt_sc > 0.0 ? -1 : 1;
    any = 1;
    mbd_data_copy_state(m, d, s->dimp);
    for (int k = 0; k < m->nc; k++) {
      d->slide[k] = s->imp_slide[k];
      d->slide_mu[k] = FMU(s, k);
    }
    if ((rc = do_impact(s, d, c, ev, oc, err)) != MBD_OK) return rc;
  }
  if (!any) return MBD_OK;
  /* after the impact: slides on, or sticks at zero slip */
  mbd_positions(m, d);
  double vmax = 0.0;
  for (int k = 0; k < m->nq; k++) vmax = fmax(vmax, fabs(d->qd[k]));
  for (int k = 0; k < m->nc; k++) {
    if (!s->imp_slide[k]) continue;
    mbd_event se;
    memset(&se, 0, sizeof se);
    se.kind = MBD_EV_SLIDE;
    se.phase = 1;
    se.t = d->t;
    se.contact = k;
    se.dir = s->imp_slide[k];
    if (!d->active[k]) {   /* it left the impact's set */
      d->slide[k] = 0;
      continue;
    }
    double v = slip_speed(m, d, k);
    if (v < -1e-9 * (1.0 + vmax))
      return mbd_err_set(err, MBD_ESINGULAR,
                         "t = %.9g: contact '%s': the sliding impact reverses its slip (the Coulomb "
                         "impact has no consistent sliding solution here)", d->t, m->contacts[k].name);
    if (notify(s, d, &se)) {
      *stop = 1;
      return MBD_OK;
    }
    if (v <= 1e-12 * (1.0 + vmax)) {   /* no slip left: it sticks where it struck */
      d->slide[k] = 0;
      se.kind = MBD_EV_STICK;
      se.dir = 0;
      if (notify(s, d, &se)) {
        *stop = 1;
        return MBD_OK;
      }
    }
  }
  d->dyn_valid = 0;
  return MBD_OK;
}

/* The forward evaluation at a (projected) state is the next step's first
 * stage: hand it to the integrator instead of evaluating f again. */
static void give_slope(mbd_sim *s, const mbd_data *d)
{
  size_t nq = (size_t)s->m->nq;
  if (s->ir) {
    const mbd_reduced *r = s->red;
    pack_red(r, d, s->yr);
    for (int k = 0; k < r->ni; k++) {
      s->yi[k] = d->qd[r->qi[k]];
      s->yi[r->ni + k] = d->qdd[r->qi[k]];
    }
    mbd_integ_set_slope(s->ir, d->t, s->yr, s->yi);
    return;
  }
  memcpy(s->yi, d->qd, nq * sizeof(double));
  memcpy(s->yi + nq, d->qdd, nq * sizeof(double));
  mbd_integ_set_slope(s->integ, d->t, d->in, s->yi);
}

/* With tangents: the slope's tangents too, from the same forward evaluation
 * (d's factorisation), for the next step's first stage.  In a mode with
 * reduced equations (a mode's start, or a step the general path ended) the
 * full tangents, which the projection made tangent to the constraints, are
 * restricted to [q_I | q̇_I], and so is the slope's. */
static int give_slope_tangents(mbd_sim *s, mbd_data *d, mbd_err *err)
{
  const mbd_model *m = s->m;
  size_t nq = (size_t)m->nq;
  int rc;
  if ((rc = mbd_forward_tangents(m, d, s->tw, s->nt, s->tY, s->tld, s->tdq, nq, NULL, 0, err)) !=
      MBD_OK)
    return rc;
  if (s->ir) {
    const mbd_reduced *r = s->red;
    const int ni = r->ni;
    for (int j = 0; j < s->nt; j++) {
      const double *y = s->tY + (size_t)j * s->tld;
      double *yr = s->tYr + (size_t)j * 2 * nq, *kj = s->tk + (size_t)j * 2 * nq;
      for (int k = 0; k < ni; k++) {
        yr[k] = y[r->qi[k]];
        yr[ni + k] = kj[k] = y[nq + r->qi[k]];
        kj[ni + k] = s->tdq[(size_t)j * nq + r->qi[k]];
      }
    }
    s->tst.tangents += s->nt;
    mbd_integ_set_slope_tangents(s->ir, s->tk, 2 * nq);
    return MBD_OK;
  }
  for (int j = 0; j < s->nt; j++) {
    double *kj = s->tk + (size_t)j * 2 * nq;
    memcpy(kj, s->tY + (size_t)j * s->tld + nq, nq * sizeof(double));
    memcpy(kj + nq, s->tdq + (size_t)j * nq, nq * sizeof(double));
  }
  s->tst.tangents += s->nt;
  mbd_integ_set_slope_tangents(s->integ, s->tk, 2 * nq);
  return MBD_OK;
}

/* With tangents, the end of a step that reduced_step_end completed: the
 * reduced run tape's forward mode at the new independent state gives the
 * next slope's tangents (δq̇_I, δq̈_I) and the dependent tangents (δG, δĠ:
 * the full s->tY, for events, the run's end and the caller). */
static void red_tangents_end(mbd_sim *s, mbd_data *d)
{
  const mbd_model *m = s->m;
  const mbd_reduced *r = s->red;
  size_t nq = (size_t)m->nq;
  const int ni = r->ni;
  size_t nin = (size_t)m->nin;
  for (int j = 0; j < s->nt; j++)
    red_direction(s, r, s->tYr + (size_t)j * 2 * nq, j, s->tdin + (size_t)j * nin);
  mbd_reduced_tangents(m, d, r, s->nt, s->tdin, nin, s->rto, s->rtd, s->rtd_ld);
  for (int j = 0; j < s->nt; j++) {
    const double *yr = s->tYr + (size_t)j * 2 * nq, *rtd = s->rtd + (size_t)j * s->rtd_ld;
    double *y = s->tY + (size_t)j * s->tld, *kj = s->tk + (size_t)j * 2 * nq;
    memcpy(y, s->tdin + (size_t)j * nin, 2 * nq * sizeof(double));
    for (int a = 0; a < r->nd; a++) {
      y[r->qdep[a]] = rtd[ni + a];
      y[nq + r->qdep[a]] = rtd[ni + r->nd + a];
    }
    memcpy(kj, yr + ni, (size_t)ni * sizeof(double));
    memcpy(kj + ni, rtd, (size_t)ni * sizeof(double));
  }
  s->tst.tangents += s->nt;
  mbd_integ_set_slope_tangents(s->ir, s->tk, 2 * nq);
}

/* mbd_project_active, with the tangents when they are carried */
static int project_active(mbd_sim *s, mbd_data *d, mbd_err *err)
{
  if (s->nt == 0) return mbd_project_active(s->m, d, err);
  return mbd_project_active_tangents(s->m, d, s->tw, s->nt, s->tY, s->tld, err);
}

/* The tangents at an impact of contact c found at t* on the interpolant of
 * the last step, whose state is in s->dw: t* is the root of the gap g(y_I(t))
 * = 0, so δt* = −δg / ġ with δg along δy_I(t*) and ġ along ẏ_I(t*), and the
 * state at the event has δy = δy_I + ẏ_I δt* (the saltation term). */
static int event_tangents(mbd_sim *s, int c, double tstar, mbd_err *err)
{
  const mbd_model *m = s->m;
  int nq = m->nq, n2 = 2 * nq, k0 = m->contacts[c].comp0, rc;
  size_t npos = (size_t)m->ncomp * ((size_t)nq + 1);
  mbd_data *w = s->dw;
  if (s->ir) {
    /* a reduced mode: the interpolant of [q_I | q̇_I] and of its tangents,
     * completed at the interpolated state (s->yi, from interp()): the
     * dependent tangents as red_tangents_full, the dependent part of ẏ as
     * the derivative of (G, Ġ) along ẏ_I with the parameters held */
    const mbd_reduced *r = s->red;
    if ((rc = mbd_integ_interp_tangents(s->ir, tstar, s->tydr, s->tYr, 2 * (size_t)nq, err)) != MBD_OK)
      return rc;
    memcpy(w->in, s->yi, (size_t)n2 * sizeof(double));
    w->t = tstar;
    red_tangents_full(s, w);
    double *din = s->tdin;
    memset(din, 0, (size_t)m->nin * sizeof(double));
    for (int k = 0; k < r->ni; k++) {
      din[r->qi[k]] = s->tydr[k];
      din[nq + r->qi[k]] = s->tydr[r->ni + k];
    }
    mbd_reduced_complete_tangent(m, w, r, din, s->rto, s->rtd);
    memcpy(s->tydot, din, (size_t)n2 * sizeof(double));
  } else {
    if ((rc = mbd_integ_interp_tangents(s->integ, tstar, s->tydot, s->tY, s->tld, err)) != MBD_OK)
      return rc;
    /* (RK4's end slope may have been evaluated in w since interp()) */
    memcpy(w->in, s->yi, (size_t)n2 * sizeof(double));
    w->t = tstar;
  }
  mbd_positions(m, w);
  const double *Dn = w->pos + m->ncomp + (size_t)k0 * nq;
  double gdot = 0.0;
  for (int i = 0; i < nq; i++) gdot += Dn[i] * s->tydot[i];
  if (!(fabs(gdot) > 0.0))
    return mbd_err_set(err, MBD_ESINGULAR,
                       "tangents: the gap of '%s' is tangent to zero at t = %.9g (grazing "
                       "impact: the flow is not differentiable there)", m->contacts[c].name, tstar);
  for (int j = 0; j < s->nt; j++) {
    double *y = s->tY + (size_t)j * s->tld;
    mbd_tape_eval_tangent(m->tape_pos, w->in, y, s->tpos, s->tpos + npos, w->work);
    double dts = -s->tpos[npos + (size_t)k0] / gdot;
    if (j < 8 && s->tst.events == 0) s->tst.dt_event[j] = dts;
    if (j < 18) s->tst.dt_last[j] = dts;
    if (!(s->tflags & MBD_SIM_TAN_NO_SALTATION))
      for (int i = 0; i < n2; i++) y[i] += s->tydot[i] * dts;
  }
  s->tst.events++;
  return MBD_OK;
}

/* The end of a step in a mode with reduced equations: q̈, λ, G, Ġ and the
 * gaps at the independent state the integrator reached, by the run tape
 * (the stages computed q̈_I alone: ode_red), then the dependent coordinates
 * and rates from them, which puts the state on the constraints without a
 * projection.  DOPRI5's last stage was that evaluation (ode_red_end, in
 * s->dw); RK4's end is evaluated here, in s->dw too (its prefix is
 * current), and is the next step's first stage (give_slope).  0, or 1 when
 * the general path must run (project, evaluate, and report any error). */
static int reduced_step_end(mbd_sim *s, mbd_data *d)
{
  const mbd_model *m = s->m;
  const mbd_reduced *r = s->red;
  mbd_data *w = s->dw;
  if (!s->end_ok) {
    const int *qi = r->qi;
    s->nfwd++;
    for (int k = 0; k < r->ni; k++) {
      w->q[qi[k]] = d->q[qi[k]];
      w->qd[qi[k]] = d->qd[qi[k]];
    }
    w->t = d->t;
    (void)red_run(s, w);   /* checked by mbd_reduced_take */
  }
  s->end_ok = 0;
  return mbd_reduced_take(m, d, w, r);
}

/* The reduced tapes' prefixes made current in s->dw and their generated
 * code taken (at a mode start, after sync_work; and in a copy or fork of a
 * run, whose s->dw is its own) */
static void red_prepare(mbd_sim *s)
{
  const mbd_model *m = s->m;
  s->st_fn = s->rt_fn = NULL;
  if (s->red) {
    const mbd_hoist *h = &s->dw->red_hoist[3 * (s->red - m->red)];
    mbd_reduced_refresh(m, s->dw, s->red);
    if (h[0].n && (s->rt_fn = mbd_tape_rest(s->red->tape))) s->rt_h = h[0].h;
    if (h[2].n && (s->st_fn = mbd_tape_rest(s->red->tape_stage))) s->st_h = h[2].h;
  }
  s->dw_red = s->end_ok = 0;
}

/* state at the start of a step: forces, gaps, fail flags */
static int step_start(mbd_sim *s, mbd_data *d, mbd_err *err)
{
  const mbd_model *m = s->m;
  int rc = sim_forward(s, d, err);
  if (rc != MBD_OK) return rc;
  s->red = s->use_red && !s->o.friction ? mbd_reduced_mode(m, d) : NULL;
  s->ir = s->red ? s->integ_r[s->red->ni] : NULL;
  if (s->ir) mbd_integ_reset(s->ir);
  /* s->dw has the run's parameters now (sync_work before every mode start)
   * and nothing writes them until the next: the reduced tapes' prefixes
   * are made current once here, not at every stage */
  red_prepare(s);
  give_slope(s, d);
  if (s->nt > 0 && (rc = give_slope_tangents(s, d, err)) != MBD_OK) return rc;
  if ((rc = fr_start(s, d, err)) != MBD_OK) return rc;
  memcpy(s->lam0, d->lambda, (size_t)m->ncomp * sizeof(double));
  /* g and D came with the forward evaluation (the dynamics tape's outputs
   * are the position tape's nodes); g0_src says which for mbd_sim_fork */
  if (d->dyn_valid) {
    memcpy(d->pos, d->dyn + m->dyn.g, (size_t)m->ncomp * ((size_t)m->nq + 1) * sizeof(double));
    gaps_from_pos(m, d, s->g0, s->gd0);
    s->g0_src = 1;
  } else {
    gaps(m, d, s->g0, s->gd0);
    s->g0_src = 0;
  }
  slide_speeds(s, d);
  if (s->o.energy) mbd_aux(m, d);
  else mbd_fails(m, d);
  if ((rc = check_fails(m, d, d->t, err)) != MBD_OK) return rc;
  for (int i = 0; i < m->n_fails; i++) s->fail0[i] = d->aux[m->aux.fails + i] != 0.0;
  if (s->o.energy) {
    double e = d->aux[m->aux.kinetic] + d->aux[m->aux.potential];
    if (fabs(e - s->e_mode) > s->drift) s->drift = fabs(e - s->e_mode);
  }
  return MBD_OK;
}

int mbd_sim_run(mbd_sim *s, mbd_data *d, int steps, double t_end, mbd_sim_result *res,
                mbd_err *err)
{
  const mbd_model *m = s->m;
  int nq = m->nq, rc;
  double h = s->o.dt;
  mbd_event ev;

  const int nt = s->nt;   /* a lift-off turns the tangents off until the run ends */

  memset(res, 0, sizeof *res);
  res->outcome = MBD_OUT_RUNNING;
  res->fail = -1;
  if (s->resume) {   /* a fork (mbd_sim_fork): its start was the original's */
    s->resume = 0;
    h = s->h_next;
    if (s->fslip < 0) goto loop;
    res->outcome = MBD_OUT_SLIP;   /* forked at the start, over its mu there (below) */
    res->fail = s->fslip;
    goto done;
  }
  mbd_integ_reset(s->integ);
  /* a non-finite start is named as given, before a projection spreads it */
  for (int i = 0; i < 2 * nq; i++)
    if (!isfinite(d->in[i])) {
      rc = mbd_err_set(err, MBD_ENONFINITE, "t = %.9g: the initial state is not finite (%s%s = %g)",
                       d->t, m->q_names[i % nq], i < nq ? "" : "'", d->in[i]);
      goto error;
    }
  if ((rc = project_active(s, d, err)) != MBD_OK) goto error;
  sync_work(s, d);
  if ((rc = fr_run_start(s, err)) != MBD_OK) goto error;
  s->t_last_impact = d->t;
  s->e_mode = mbd_energy(m, d);
  s->drift = 0.0;
  if ((rc = step_start(s, d, err)) != MBD_OK) goto error;
  s->h_next = h;
  if (notify(s, d, NULL)) goto completed;
  {
    int stop;
    if ((rc = slide_at_start(s, d, &stop, err)) != MBD_OK) goto error;
    if (stop) goto completed;
  }
  if (s->fslip >= 0) {   /* over its mu from the start */
    res->outcome = MBD_OUT_SLIP;
    res->fail = s->fslip;
    goto done;
  }

loop:
  for (;;) {
    double t0 = d->t, t1;
    if (s->o.cancel && s->o.cancel(s->o.cancel_ctx)) {
      rc = mbd_err_set(err, MBD_ECANCEL, "t = %.9g: cancelled", d->t);
      goto error;
    }
    if (d->t >= t_end) {
      if (steps <= 0) goto completed;
      res->outcome = MBD_OUT_TIME_LIMIT;   /* cut short before the steps asked for */
      break;
    }
    if (d->t - s->t_last_impact > s->o.step_time_max) {
      res->outcome = MBD_OUT_TIMEOUT;
      break;
    }
    /* fail conditions or tensile forces already at the start */
    for (int i = 0; i < m->n_fails; i++)
      if (s->fail0[i]) {
        res->outcome = MBD_OUT_FAIL;
        res->fail = i;
        goto done;
      }
    double t = d->t;
    if (s->ir) {
      const mbd_reduced *r = s->red;
      /* s->yr is [q_I | q̇_I] of d already: the integrator left it there,
       * or give_slope packed it (a mode start, a step the general path
       * ended), and nothing writes d's q_I in between */
      if (s->nt == 0) {
        rc = mbd_integ_step(s->ir, ode_red, s, &t, s->yr, &h, isfinite(t_end) ? t_end : 1e300, err);
      } else {
        rc = mbd_integ_step_tangents(s->ir, ode_red, ode_tangent_red, s, &t, s->yr, s->tYr,
                                     2 * (size_t)nq, &h, isfinite(t_end) ? t_end : 1e300, err);
        s->tst.steps++;
      }
      for (int k = 0; k < r->ni; k++) {
        d->q[r->qi[k]] = s->yr[k];
        d->qd[r->qi[k]] = s->yr[r->ni + k];
      }
    } else if (s->nt == 0) {
      rc = mbd_integ_step(s->integ, ode, s, &t, d->in, &h, isfinite(t_end) ? t_end : 1e300, err);
    } else {
      rc = mbd_integ_step_tangents(s->integ, ode, ode_tangent, s, &t, d->in, s->tY, s->tld, &h,
                                   isfinite(t_end) ? t_end : 1e300, err);
      s->tst.steps++;
    }
    if (rc != MBD_OK) goto error;
    if (s->o.method == MBD_INTEG_RK4) h = s->o.dt;
    d->t = t1 = t;
    int red_end = s->red && reduced_step_end(s, d) == 0;
    if (!red_end) {
      if (s->red && s->nt > 0) red_tangents_full(s, d);   /* then projected */
      if ((rc = project_active(s, d, err)) != MBD_OK) goto error;
      /* the end of the step: forces, gaps, fails.  Where the projection left
       * the state as the integrator's last stage evaluated it in s->dw
       * (DOPRI5's FSAL stage; at tight tolerances most steps), that
       * evaluation is copied instead of repeated. */
      if ((s->o.method != MBD_INTEG_DOPRI5 || mbd_forward_copy(m, d, s->dw) != 0) &&
          (rc = sim_forward(s, d, err)) != MBD_OK)
        goto error;
    }
    if (red_end && s->nt == 0) {
      /* the integrator's own end point: DOPRI5 has its slope (k7, the run
       * tape's); RK4 gets the run tape's as its end slope, the next step's
       * first stage (first same as last), which an interpolation of this
       * step then need not evaluate */
      if (s->o.method == MBD_INTEG_RK4) {
        const mbd_reduced *r = s->red;
        for (int k = 0; k < r->ni; k++) {
          s->yi[k] = d->qd[r->qi[k]];
          s->yi[r->ni + k] = d->qdd[r->qi[k]];
        }
        mbd_integ_set_end_slope(s->ir, s->yi);
      }
    } else {
      give_slope(s, d);
    }
    if (s->nt > 0 && red_end) red_tangents_end(s, d);
    else if (s->nt > 0 && (rc = give_slope_tangents(s, d, err)) != MBD_OK) goto error;
    double best_t = INFINITY;
    int best_kind = -1, best_idx = -1, fail_nan = 0;
    {
      /* impacts: the first downward zero crossing of an inactive gap,
       * including dips below zero and back inside the step.  g and D at
       * the end of the step come with the forward evaluation. */
      if (!red_end) memcpy(d->pos, d->dyn + m->dyn.g, (size_t)m->ncomp * (nq + 1) * sizeof(double));
      for (int c = 0; c < m->nc; c++) {
        if (d->active[c]) continue;
        int k = m->contacts[c].comp0;
        const double *D = d->pos + m->ncomp + (size_t)k * nq;
        double gc1 = d->pos[k], gdc1 = 0.0;
        for (int j = 0; j < nq; j++) gdc1 += D[j] * d->qd[j];
        s->g1[c] = gc1;   /* the next step's start, if this one ends without an event */
        s->gd1[c] = gdc1;
        double a = t0, b;
        double fa = s->g0[c], fb;
        if (!(fa > 0.0)) continue;
        if (a >= best_t) continue;   /* a later crossing cannot be first */
        if (gc1 <= 0.0) {
          b = t1;
          fb = gc1;
        } else {
          int found;
          if ((rc = find_dip(s, c, t0, t1, fa, s->gd0[c], gc1, gdc1, &b, &fb, &found, err)) !=
              MBD_OK)
            goto error;
          if (!found) continue;   /* the true gap stays positive */
        }
        double root;
        if ((rc = locate(s, FN_GAP, c, a, fa, b, fb, &root, err)) != MBD_OK) goto error;
        if (root >= best_t) continue;   /* ties: the lower contact index wins */
        /* the guard decides whether this crossing is an impact (NaN: an error) */
        if (m->contacts[c].guard >= 0) {
          int holds;
          if ((rc = interp(s, root, err)) != MBD_OK) goto error;
          mbd_aux(m, s->dw);
          if ((rc = mbd_guard(m, s->dw, c, &holds, err)) != MBD_OK) goto error;
          if (!holds) continue;
        }
        best_t = root;
        best_kind = MBD_EV_IMPACT;
        best_idx = c;
      }
      /* lift-off: normal force of an enforced contact turns tensile */
      for (int c = 0; c < m->nc; c++) {
        if (!d->active[c] || m->contacts[c].liftoff == MBD_LIFTOFF_HOLD) continue;
        int k = m->contacts[c].comp0;
        double l0 = s->lam0[k], l1 = d->lambda[k];
        if (!(l1 < 0.0)) continue;
        double root = t0;
        if (l0 > 0.0) {
          if ((rc = locate(s, FN_FORCE, c, t0, l0, t1, l1, &root, err)) != MBD_OK) goto error;
        }
        if (root < best_t) {
          best_t = root;
          best_kind = MBD_EV_LIFTOFF;
          best_idx = c;
        }
      }
      /* fail conditions (with the energies only when the drift is tracked) */
      if (s->o.energy) mbd_aux(m, d);
      else mbd_fails(m, d);
      for (int i = 0; i < m->n_fails; i++) {
        /* NaN at the end of the step: an error unless an event comes first */
        double fi = d->aux[m->aux.fails + i];
        if (fi == 0.0) continue;
        if (isnan(fi)) {
          fail_nan = 1;
          continue;
        }
        double root;
        if ((rc = locate(s, FN_FAIL, i, t0, 1.0, t1, -1.0, &root, err)) != MBD_OK) goto error;
        if (root < best_t) {
          best_t = root;
          best_kind = MBD_EV_FAIL;
          best_idx = i;
        }
      }
    }
    /* Coulomb sliding: the slip velocity of a sliding contact reaches zero */
    for (int c = 0; s->vt0 && c < m->nc; c++) {
      if (!d->active[c] || !d->slide[c]) continue;
      double v0 = s->vt0[c], v1 = slip_speed(m, d, c), root;
      if (v0 <= 0.0 && v1 < 0.0) {
        /* it began sliding at t0 (zero slip) and slips the other way at once */
        rc = mbd_err_set(err, MBD_ESINGULAR,
                         "t = %.9g: contact '%s' slides against its friction force (the Coulomb "
                         "contact problem has no consistent sliding solution here)", t0,
                         m->contacts[c].name);
        goto error;
      }
      if (!(v0 > 0.0) || !(v1 <= 0.0) || t0 >= best_t) continue;
      if ((rc = locate(s, FN_STICK, c, t0, v0, t1, v1, &root, err)) != MBD_OK) goto error;
      if (root < best_t) {
        best_t = root;
        best_kind = MBD_EV_STICK;
        best_idx = c;
      }
    }
    {
      /* friction: the first crossing of a contact's mu (slide="coulomb": it
       * starts sliding there) */
      double ts;
      int cs;
      if ((rc = fr_step(s, d, t0, t1, &ts, &cs, err)) != MBD_OK) goto error;
      if (ts < best_t) {
        best_t = ts;
        best_kind = m->contacts[cs].slide ? MBD_EV_SLIDE : MBD_EV_SLIP;
        best_idx = cs;
      }
      fr_commit(s, d, t0, t1, best_kind < 0 ? t1 : best_t);
    }
    if (best_kind < 0 && fail_nan && (rc = check_fails(m, d, t1, err)) != MBD_OK) goto error;
    if (best_kind < 0) {
      /* an ordinary step */
      if (s->o.energy) {
        double e = d->aux[m->aux.kinetic] + d->aux[m->aux.potential];
        if (fabs(e - s->e_mode) > s->drift) s->drift = fabs(e - s->e_mode);
      }
      /* the end of this step is the start of the next: reuse its forces and
       * gaps (from the forward evaluation).  Its fail flags are all 0, as
       * s->fail0 is already: a condition that holds is an event, a NaN an
       * error (check_fails). */
      memcpy(s->lam0, d->lambda, (size_t)m->ncomp * sizeof(double));
      for (int c = 0; c < m->nc; c++)
        if (!d->active[c]) {
          s->g0[c] = s->g1[c];
          s->gd0[c] = s->gd1[c];
        }
      slide_speeds(s, d);
      s->g0_src = red_end ? 2 : 1;
      s->h_next = h;
      if (notify(s, d, NULL)) goto completed;
      continue;
    }

    /* move to the event */
    if ((rc = interp(s, best_t, err)) != MBD_OK) goto error;
    memcpy(d->in, s->yi, 2 * (size_t)nq * sizeof(double));
    d->t = best_t;
    if (s->nt > 0 && best_kind == MBD_EV_LIFTOFF &&
        m->contacts[best_idx].liftoff != MBD_LIFTOFF_FAIL) {
      /* not differentiated: the tangents stop here, the run goes on */
      if (s->tst.liftoffs++ == 0) s->tst.t_liftoff = best_t;
      s->nt = 0;
    }
    if (s->nt > 0 && best_kind == MBD_EV_IMPACT &&
        (rc = event_tangents(s, best_idx, best_t, err)) != MBD_OK)
      goto error;
    if ((rc = project_active(s, d, err)) != MBD_OK) goto error;
    /* forces and accelerations at the event (the observer sees them) */
    if ((rc = sim_forward(s, d, err)) != MBD_OK) goto error;
    fr_event(s, d);
    if (s->o.energy) {
      double e = mbd_energy(m, d);
      if (fabs(e - s->e_mode) > s->drift) s->drift = fabs(e - s->e_mode);
    }
    memset(&ev, 0, sizeof ev);
    ev.kind = (mbd_event_kind)best_kind;
    ev.t = best_t;
    ev.contact = best_idx;
    ev.drift = s->drift;
    if (notify(s, d, &ev)) goto completed;
    ev.phase = 1;
    if (best_kind == MBD_EV_SLIP) {
      res->outcome = MBD_OUT_SLIP;
      res->fail = best_idx;
      notify(s, d, &ev);
      break;
    }
    if (best_kind == MBD_EV_FAIL) {
      res->outcome = MBD_OUT_FAIL;
      res->fail = best_idx;
      notify(s, d, &ev);
      break;
    }
    if (best_kind == MBD_EV_SLIDE) {
      slide_begin(s, d, best_idx);
      ev.dir = d->slide[best_idx];
    } else if (best_kind == MBD_EV_STICK) {
      if ((rc = slide_end(s, d, best_idx, err)) != MBD_OK) goto error;
      ev.dir = d->slide[best_idx];   /* 0: stuck; else it slides on the other way */
    } else if (best_kind == MBD_EV_LIFTOFF) {
      if (m->contacts[best_idx].liftoff == MBD_LIFTOFF_FAIL) {
        res->outcome = MBD_OUT_LOST_CONTACT;
        res->fail = best_idx;
        notify(s, d, &ev);
        break;
      }
      d->active[best_idx] = 0;
      d->slide[best_idx] = 0;
    } else {
      mbd_outcome oc;
      /* a sliding contact sticks at an impact (its foothold where it is):
       * the impact law is the sticking one, its |P_t|/P_n checked against mu */
      for (int k = 0; k < m->nc; k++) {
        if (!d->active[k] || !d->slide[k]) continue;
        mbd_event se;
        memset(&se, 0, sizeof se);
        se.kind = MBD_EV_STICK;
        se.phase = 1;
        se.t = best_t;
        se.contact = k;
        d->slide[k] = 0;
        d->dyn_valid = 0;
        mbd_anchor_contact(m, d, k);
        if (notify(s, d, &se)) goto completed;
      }
      if (s->dimp) mbd_data_copy_state(m, s->dimp, d);
      if ((rc = do_impact(s, d, best_idx, &ev, &oc, err)) != MBD_OK) goto error;
      if (s->dimp) {   /* over mu: a contact with slide="coulomb" slides through it */
        int stop;
        if ((rc = slide_impact(s, d, best_idx, &ev, &oc, &stop, err)) != MBD_OK) goto error;
        if (stop) goto completed;
      }
      /* a crossing whose contact would pull (no impact applied) is no step */
      ev.is_step = m->contacts[best_idx].is_foot && d->active[best_idx];
      if (ev.is_step) {
        ev.period = best_t - s->t_last_impact;
        s->t_last_impact = best_t;
        floor_after_step(s, d, best_idx);
      }
      if (oc == MBD_OUT_STOPPED) {
        res->outcome = MBD_OUT_STOPPED;
        res->fail = best_idx;
        notify(s, d, &ev);
        break;
      }
      int cs = oc == MBD_OUT_RUNNING && d->active[best_idx] ? fr_impact(s, best_t) : -1;
      if (cs >= 0) {   /* the impulses need more friction than mu: no step */
        res->outcome = MBD_OUT_SLIP;
        res->fail = cs;
        res->slip_impact = 1;
        notify(s, d, &ev);
        break;
      }
    }
    if ((rc = project_active(s, d, err)) != MBD_OK) goto error;
    if (res->drift_max < s->drift) res->drift_max = s->drift;
    mbd_integ_reset(s->integ);
    sync_work(s, d);
    s->e_mode = mbd_energy(m, d);
    s->drift = 0.0;
    if ((rc = step_start(s, d, err)) != MBD_OK) goto error;
    /* the step has happened: count it before the observer may stop the run */
    if (best_kind == MBD_EV_IMPACT && ev.is_step) {
      res->steps++;
      res->last = ev;
    }
    if (notify(s, d, &ev)) goto completed;
    if (best_kind == MBD_EV_IMPACT) fr_window_reset(s);
    if (s->fslip >= 0) {   /* over its mu at the start of the new mode */
      res->outcome = MBD_OUT_SLIP;
      res->fail = s->fslip;
      break;
    }
    if (best_kind == MBD_EV_IMPACT && ev.is_step && steps > 0 && res->steps >= steps)
      goto completed;
    {
      int stop;
      if ((rc = slide_at_start(s, d, &stop, err)) != MBD_OK) goto error;
      if (stop) goto completed;
      if (s->fslip >= 0) {
        res->outcome = MBD_OUT_SLIP;
        res->fail = s->fslip;
        break;
      }
    }
  }
  goto done;
completed:
  res->outcome = MBD_OUT_COMPLETED;
done:
  if (res->drift_max < s->drift) res->drift_max = s->drift;
  res->t = d->t;
  s->nt = nt;
  return MBD_OK;
error:
  res->outcome = MBD_OUT_ERROR;
  res->t = d->t;
  s->nt = nt;
  return rc;
}

/* ------------------------------------------------------------- forks */

/* the run state of src into dst (mbd_sim_copy, mbd_sim_fork) */
static int sim_copy(mbd_sim *dst, mbd_data *dd, const mbd_sim *src, const mbd_data *sd, mbd_err *err)
{
  const mbd_model *m = src->m;
  int rc;
  if (dst == src || dst->m != m || src->nt || dst->nt || !src->fw != !dst->fw || src->floor_n || dst->floor_n ||
      dst->o.method != src->o.method || dst->o.energy != src->o.energy || dst->use_red != src->use_red ||
      src->dimp)
    return mbd_err_set(err, MBD_EINVAL, "sim copy: not the same kind of simulation (or tangents, a floor "
                       "sequence or Coulomb sliding, which a copy does not carry)");
  mbd_integ *di = src->ir ? dst->integ_r[src->red->ni] : dst->integ;
  if ((rc = mbd_integ_copy(di, src->ir ? src->ir : src->integ, dst, err)) != MBD_OK) return rc;
  dst->red = src->red;
  dst->ir = src->ir ? di : NULL;
  if (src->red)   /* the reduced integrator's state, which the step loop reads as it is */
    memcpy(dst->yr, src->yr, 2 * (size_t)src->red->ni * sizeof(double));
  dst->dw_red = 0;
  memcpy(dst->g0, src->g0, (size_t)m->nc * sizeof(double));
  memcpy(dst->gd0, src->gd0, (size_t)m->nc * sizeof(double));
  memcpy(dst->lam0, src->lam0, (size_t)m->ncomp * sizeof(double));
  memcpy(dst->fail0, src->fail0, (size_t)m->n_fails);
  dst->t_last_impact = src->t_last_impact;
  dst->e_mode = src->e_mode;
  dst->drift = src->drift;
  dst->fslip = src->fslip;
  dst->floor_i = src->floor_i;
  dst->h_next = src->h_next;
  dst->g0_src = src->g0_src;
  dst->resume = 0;
  if (src->fw) {   /* the friction needs so far, their step start and mu */
    memcpy(dst->fr, src->fr, 7 * (size_t)m->nc * sizeof(double));
    memcpy(dst->fwin, src->fwin, (size_t)m->nc * sizeof *dst->fwin);
    memcpy(dst->frun, src->frun, (size_t)m->nc * sizeof *dst->frun);
  }
  /* the state and the projections' remembered dependent choices */
  mbd_data_copy_state(m, dd, sd);
  for (int k = 0; k < 2; k++) {
    dd->cache_n[k] = sd->cache_n[k];
    memcpy(dd->cache_rows[k], sd->cache_rows[k], (size_t)m->ncomp * sizeof(int));
  }
  memcpy(dd->cache_dep, sd->cache_dep, 2 * (size_t)m->nq * sizeof(int));
  sync_work(dst, dd);
  red_prepare(dst);
  return MBD_OK;
}

int mbd_sim_copy(mbd_sim *dst, mbd_data *dd, const mbd_sim *src, const mbd_data *sd, mbd_err *err)
{
  return sim_copy(dst, dd, src, sd, err);
}

int mbd_sim_fork(mbd_sim *dst, mbd_data *dd, const mbd_sim *src, const mbd_data *sd, double level, mbd_err *err)
{
  const mbd_model *m = src->m;
  int rc;
  if ((rc = sim_copy(dst, dd, src, sd, err)) != MBD_OK) return rc;
  if ((rc = mbd_floor_ahead(m, dd, level, err)) != MBD_OK) return rc;
  sync_work(dst, dd);
  red_prepare(dst);   /* at the new floor */
  /* the step start's gaps at the new floor, from the tape that gave them */
  switch (dst->g0_src) {
  case 0:
    if ((rc = sim_forward(dst, dd, err)) != MBD_OK) return rc;
    gaps(m, dd, dst->g0, dst->gd0);
    break;
  case 1:
    if ((rc = sim_forward(dst, dd, err)) != MBD_OK) return rc;
    memcpy(dd->pos, dd->dyn + m->dyn.g, (size_t)m->ncomp * (m->nq + 1) * sizeof(double));
    gaps_from_pos(m, dd, dst->g0, dst->gd0);
    break;
  default:
    dst->nfwd++;
    if (!dst->red || mbd_forward_reduced(m, dd, dst->red))
      return mbd_err_set(err, MBD_EINVAL, "sim fork: the reduced equations do not decide at the new floor");
    mbd_reduced_complete(m, dd, dst->red);
    gaps_from_pos(m, dd, dst->g0, dst->gd0);
    break;
  }
  dst->resume = 1;
  return MBD_OK;
}

void mbd_sim_dip(const mbd_sim *s, int c, double *t1, double *gmin)
{
  *t1 = s->dip_t1[c];
  *gmin = s->dip_min[c];
}
