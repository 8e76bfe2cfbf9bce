/* libmbd/gait/multifloor.c — K floor levels' step maps from one shared
 * stance phase (see multifloor.h). */
#include "libmbd/gait/multifloor.h"

#include <math.h>
#include <string.h>

#include "libmbd/util/alloc.h"

/* the leader's floor under the feet not enforced: far below, so that they
 * never strike (its gaps are ~1e3; the levels' are taken from them to
 * ~1e-13, far inside the test's margin) */
#define LEADER_FLOOR (-1024.0)
#define MARGIN 1e-8

struct mbd_gait_floors {
  mbd_gait *g;
  const mbd_model *m;
  mbd_sim *lead, *snap[2], *fork;
  mbd_data *dl, *ds[2], *df;
  double *gs[2];           /* 2 nc: the gaps and rates at each kept state */
  double *sc;              /* 4 nc: step_scan's */
  int cur, have;           /* snap[cur] holds the leader before its current step */
  /* the call in progress */
  int K, nv;
  const double *h;
  double *sv;
  mbd_step_info *info;
  int *rc;
  mbd_err *errs;
  unsigned char *todo;     /* K: 1 undecided, 2 to be made separately */
  int ntodo, cap;
  int discard, seen;       /* the fork's observer */
  int fatal;               /* MBD_ENOMEM etc. from the machinery: the call fails */
  mbd_err ferr;
  mbd_floors_stats st;
};

void mbd_gait_floors_free(mbd_gait_floors *f)
{
  if (!f) return;
  mbd_sim_free(f->lead);
  mbd_sim_free(f->fork);
  mbd_data_free(f->dl);
  mbd_data_free(f->df);
  for (int i = 0; i < 2; i++) {
    mbd_sim_free(f->snap[i]);
    mbd_data_free(f->ds[i]);
    mbd_free(f->gs[i]);
  }
  mbd_free(f->todo);
  mbd_free(f->sc);
  mbd_free(f);
}

mbd_gait_floors *mbd_gait_floors_alloc(mbd_gait *g, mbd_err *err)
{
  const mbd_model *m = mbd_gait_model(g);
  const mbd_sim_opts *so = &mbd_gait_options(g)->sim;
  mbd_gait_floors *f = mbd_calloc(1, sizeof *f);
  if (!f) {
    mbd_err_set(err, MBD_ENOMEM, "out of memory");
    return NULL;
  }
  f->g = g;
  f->m = m;
  if (!(f->lead = mbd_sim_alloc(m, so, err)) || !(f->fork = mbd_sim_alloc(m, so, err)) ||
      !(f->snap[0] = mbd_sim_alloc(m, so, err)) || !(f->snap[1] = mbd_sim_alloc(m, so, err)) ||
      !(f->dl = mbd_data_alloc(m, err)) || !(f->df = mbd_data_alloc(m, err)) ||
      !(f->ds[0] = mbd_data_alloc(m, err)) || !(f->ds[1] = mbd_data_alloc(m, err)))
    goto fail;
  if (!(f->sc = mbd_calloc(4 * (size_t)m->nc + 1, sizeof(double)))) {
    mbd_err_set(err, MBD_ENOMEM, "out of memory");
    goto fail;
  }
  for (int i = 0; i < 2; i++)
    if (!(f->gs[i] = mbd_calloc(2 * (size_t)m->nc + 1, sizeof(double)))) {
      mbd_err_set(err, MBD_ENOMEM, "out of memory");
      goto fail;
    }
  return f;
fail:
  mbd_gait_floors_free(f);
  return NULL;
}

void mbd_gait_floors_stats(const mbd_gait_floors *f, mbd_floors_stats *st) { *st = f->st; }

/* the gaps and their rates of every contact at d (d->pos: as the run left it) */
static void gaps_of(const mbd_model *m, const mbd_data *d, double *gs)
{
  for (int c = 0; c < m->nc; c++) {
    int k = m->contacts[c].comp0;
    const double *D = d->pos + m->ncomp + (size_t)k * m->nq;
    double r = 0.0;
    for (int j = 0; j < m->nq; j++) r += D[j] * d->qd[j];
    gs[c] = d->pos[k];
    gs[m->nc + c] = r;
  }
}

/* the least value of the cubic Hermite through (0, g0, m0) and (1, g1, m1) on [0, 1] */
static double hermite_min(double g0, double m0, double g1, double m1)
{
  double a = 2 * g0 + m0 - 2 * g1 + m1, b = -3 * g0 - 2 * m0 + 3 * g1 - m1, c = m0;
  double lo = fmin(g0, g1), r[2];
  int n = 0;
  if (fabs(a) > 1e-300) {
    double disc = 4 * b * b - 12 * a * c;
    if (disc >= 0) {
      double sq = sqrt(disc);
      r[n++] = (-2 * b - sq) / (6 * a);
      r[n++] = (-2 * b + sq) / (6 * a);
    }
  } else if (fabs(b) > 1e-300)
    r[n++] = -c / (2 * b);
  for (int i = 0; i < n; i++)
    if (r[i] > 0.0 && r[i] < 1.0) lo = fmin(lo, ((a * r[i] + b) * r[i] + c) * r[i] + g0);
  return lo;
}

/* May the run at level hb have found a crossing of a foot's floor in the
 * leader's step that ended at d?  A superset of the run's own test
 * (hybrid.c: gap > 0 at the start, and <= 0 at the end, or a dip of the
 * cubic Hermite below 0, or, where the gap falls and then rises, a point of
 * the search for its minimum at or below 0).  At level hb every gap is the
 * leader's + (LEADER_FLOOR − hb): so is the cubic's least value (shifting
 * both ends shifts the cubic), and the search visits the same points at
 * every floor (the gap's rate does not depend on it), so the leader's least
 * gap in it (mbd_sim_dip) decides.  sc, per contact, from step_scan: the
 * leader's gaps at the step's ends, the cubic's least value and the
 * search's (+INFINITY: none; NAN: every level must be tried). */
static void step_scan(const mbd_gait_floors *f, const mbd_data *d, const double *g0, const double *g1, double dt,
                      double *sc)
{
  const mbd_model *m = f->m;
  for (int c = 0; c < m->nc; c++) {
    double *o = sc + 4 * c, ra = g0[m->nc + c], rb = g1[m->nc + c];
    o[0] = g0[c];
    o[1] = g1[c];
    o[2] = hermite_min(g0[c], ra * dt, g1[c], rb * dt);
    o[3] = INFINITY;
    if (ra < 0.0 && rb > 0.0) {
      double t1, gmin;
      mbd_sim_dip(f->lead, c, &t1, &gmin);
      o[3] = t1 == d->t && (gmin == INFINITY || isfinite(gmin)) ? gmin : NAN;
    }
    if (!isfinite(o[0]) || !isfinite(o[1]) || !isfinite(ra) || !isfinite(rb) || isnan(o[2])) o[3] = NAN;
  }
}

static int may_strike(const mbd_model *m, const mbd_data *d, const double *sc, double hb)
{
  double s = LEADER_FLOOR - hb;
  for (int c = 0; c < m->nc; c++) {
    if (!m->contacts[c].is_foot || d->active[c]) continue;
    const double *o = sc + 4 * c;
    if (isnan(o[3])) return 1;
    if (o[0] + s < -MARGIN) continue;   /* not above its floor at the start: no crossing there */
    if (o[1] + s <= MARGIN || o[2] + s <= MARGIN || o[3] + s <= MARGIN) return 1;
  }
  return 0;
}

/* the fork's observer: stop at the end of its first step when that had no
 * event and the fork is on trial */
static int fork_obs(void *ctx, const mbd_model *m, const mbd_data *d, const mbd_event *ev)
{
  mbd_gait_floors *f = ctx;
  (void)m;
  (void)d;
  if (ev) {
    f->seen = 1;
    return 0;
  }
  return f->discard && !f->seen;
}

/* Level b from the kept state: on trial (discard), dropped when its step has
 * no event; else run to its end.  Its result into the call's arrays. */
static void run_fork(mbd_gait_floors *f, int b, int discard)
{
  mbd_sim_result r;
  mbd_err e2;
  memset(&e2, 0, sizeof e2);
  f->st.forks++;
  if (mbd_sim_fork(f->fork, f->df, f->snap[f->cur], f->ds[f->cur], f->h[b], &e2) != MBD_OK) {
    f->todo[b] = 2;   /* made separately */
    f->ntodo--;
    return;
  }
  f->discard = discard;
  f->seen = 0;
  mbd_sim_set_observer(f->fork, fork_obs, f);
  int rc = mbd_sim_run(f->fork, f->df, 1, INFINITY, &r, &e2);
  if (rc == MBD_OK && discard && !f->seen) {
    f->st.dropped++;
    return;
  }
  mbd_step_info *info = &f->info[b];
  memset(info, 0, sizeof *info);
  info->fail = -1;
  info->section_var = -1;
  if (rc == MBD_OK) rc = mbd_gait__map_end(f->g, f->df, &r, f->sv + (size_t)b * f->nv, info, &e2);
  f->rc[b] = rc;
  if (f->errs) f->errs[b] = e2;
  f->todo[b] = 0;
  f->ntodo--;
}

static void run_all(mbd_gait_floors *f)
{
  for (int b = 0; b < f->K; b++)
    if (f->todo[b] == 1) run_fork(f, b, 0);
}

/* the leader's observer: after each step, the levels that may have struck
 * in it; then the state kept for the next */
static int lead_obs(void *ctx, const mbd_model *m, const mbd_data *d, const mbd_event *ev)
{
  mbd_gait_floors *f = ctx;
  if (ev) {   /* an event of its own: at every level alike */
    run_all(f);
    return 1;
  }
  if (f->have) {
    f->st.leader_steps++;
    double dt = d->t - f->ds[f->cur]->t, *gn = f->gs[1 - f->cur];
    gaps_of(m, d, gn);
    step_scan(f, d, f->gs[f->cur], gn, dt, f->sc);
    for (int b = 0; b < f->K; b++)
      if (f->todo[b] == 1 && may_strike(m, d, f->sc, f->h[b])) run_fork(f, b, 1);
  } else
    gaps_of(m, d, f->gs[0]);
  if (f->ntodo == 0) return 1;
  int nx = f->have ? 1 - f->cur : 0;
  mbd_err e2;
  if (mbd_sim_copy(f->snap[nx], f->ds[nx], f->lead, f->dl, &e2) != MBD_OK) {
    f->fatal = e2.code ? e2.code : MBD_EINVAL;
    f->ferr = e2;
    return 1;
  }
  f->cur = nx;
  f->have = 1;
  return 0;
}

int mbd_gait_map_floors(mbd_gait_floors *f, const double *v, double hp, int K, const double *h, double *sv,
                        mbd_step_info *info, int *rc, mbd_err *errs, mbd_err *err)
{
  mbd_gait *g = f->g;
  const mbd_model *m = f->m;
  const mbd_gait_opts *o = mbd_gait_options(g);
  int nv = mbd_gait_nv(g), r0;
  if (K < 0 || (K > 0 && (!h || !sv || !info || !rc)))
    return mbd_err_set(err, MBD_EINVAL, "multi-floor map: %d levels or a missing array", K);
  if (K > f->cap) {
    unsigned char *t = mbd_calloc((size_t)K, 1);
    if (!t) return mbd_err_set(err, MBD_ENOMEM, "out of memory");
    mbd_free(f->todo);
    f->todo = t;
    f->cap = K;
  }
  f->st.calls++;
  f->st.maps += K;
  f->K = K;
  f->nv = nv;
  f->h = h;
  f->sv = sv;
  f->info = info;
  f->rc = rc;
  f->errs = errs;
  f->ntodo = 0;
  f->have = f->cur = 0;
  f->fatal = 0;
  /* shared: one-step maps of a model without Coulomb sliding (a fork does
   * not carry the sliding driver's state: those levels are made separately) */
  int shared = o->map_steps == 1;
  for (int c = 0; c < m->nc && shared; c++)
    if (m->contacts[c].slide) shared = 0;
  for (int b = 0; b < K; b++) {
    f->todo[b] = shared && isfinite(h[b]) ? 1 : 2;
    f->ntodo += f->todo[b] == 1;
  }
  if (f->ntodo == 1)   /* one level: its own map costs less than a leader and a fork */
    for (int b = 0; b < K; b++)
      if (f->todo[b] == 1) {
        f->todo[b] = 2;
        f->ntodo = 0;
      }
  mbd_gait__count_maps(g, K);
  if (f->ntodo > 0) {
    /* the leader: mbd_gait_map_floor's start, over the far floor */
    mbd_data *dl = f->dl;
    mbd_sim_result res;
    mbd_err e2;
    memset(&e2, 0, sizeof e2);
    memcpy(dl->p, mbd_gait_data(g)->p, (size_t)m->np * sizeof(double));
    mbd_data_forget_choices(dl);
    r0 = mbd_section_state_floor(m, dl, nv, m->section.indep, v, -hp, &e2);
    if (r0 == MBD_OK) r0 = mbd_floor_ahead(m, dl, LEADER_FLOOR, &e2);
    if (r0 != MBD_OK) {   /* every level's map stops here, alike */
      for (int b = 0; b < K; b++) {
        if (f->todo[b] != 1) continue;
        memset(&info[b], 0, sizeof info[b]);
        info[b].fail = -1;
        info[b].section_var = -1;
        rc[b] = r0;
        if (errs) errs[b] = e2;
        f->todo[b] = 0;
      }
      f->ntodo = 0;
    } else {
      mbd_sim_set_observer(f->lead, lead_obs, f);
      mbd_sim_run(f->lead, dl, 1, INFINITY, &res, &e2);
      if (f->fatal) {
        if (err) *err = f->ferr;
        return f->fatal;
      }
      if (f->ntodo > 0) {
        if (f->have) run_all(f);   /* it ended (a timeout, an error): from its last state */
        else                       /* before its first step: each its own */
          for (int b = 0; b < K; b++)
            if (f->todo[b] == 1) f->todo[b] = 2;
      }
    }
  }
  for (int b = 0; b < K; b++) {
    if (f->todo[b] != 2) continue;
    mbd_err e2;
    memset(&e2, 0, sizeof e2);
    f->st.separate++;
    rc[b] = mbd_gait_map_floor(g, v, hp, h[b], sv + (size_t)b * nv, &info[b], &e2);
    mbd_gait__count_maps(g, -1);   /* counted above */
    if (errs) errs[b] = e2;
  }
  return MBD_OK;
}
