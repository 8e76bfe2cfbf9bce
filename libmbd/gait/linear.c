/* libmbd/gait/linear.c — the reduced vector field about a steady motion, its
 * exact Jacobian and eigenvalues, and the stability changes along a
 * parameter (see linear.h). */
#include "libmbd/gait/linear.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/gait/gait.h"
#include "libmbd/util/alloc.h"

#define GAP_TOL 1e-9   /* an inactive contact's gap may not be below −GAP_TOL */

struct mbd_lin {
  const mbd_model *m;
  mbd_lin_opts o;
  mbd_data *d;
  mbd_tangent_ws *w;
  int nq;
  /* the assignments over <initial> */
  mbd_sym *g;
  int n_as;
  int *as_idx;              /* nq*2: indices into [q | qd] */
  mbd_node *as_node;        /* 2 nq */
  double *as_val;           /* 2 nq */
  /* the point */
  double *in0;              /* nin: the tape input at the point */
  int have_point;
  /* the roles */
  int chosen;
  unsigned char *roles;     /* 2 nq */
  int n, ns;
  int *sidx;                /* n: into [q | qd] */
  int npr, nvr;
  int *prows, *vrows;       /* ncomp */
  int *depq, *depv;         /* ncomp: dependent coordinates / rates (into q) */
  unsigned char *mask;      /* 2 nq: fixed for the completion of F(z) */
  unsigned char *work_mask; /* 2 nq */
  unsigned char *pmask;     /* 2 nq: the point's completion */
  int *pdep, *pprows, *pvrows;   /* ncomp: the point's choice, its rows */
  /* results */
  double *z, *F, *J, *re, *im, *vecs, *vt, *dy, *dqdd;
  double *prev, *cur;       /* n: sorted real parts along a parameter */
  int *order;
};

const char *mbd_lin_role_name(mbd_lin_role r)
{
  switch (r) {
  case MBD_LIN_STATE: return "state";
  case MBD_LIN_DEPENDENT: return "dependent";
  case MBD_LIN_CYCLIC: return "cyclic";
  default: return "held";
  }
}

const char *mbd_lin_stability_name(mbd_lin_stability s)
{
  switch (s) {
  case MBD_LIN_STABLE: return "stable";
  case MBD_LIN_NEUTRAL: return "not asymptotically stable";
  default: return "unstable";
  }
}

const char *mbd_lin_cross_name(mbd_lin_cross_kind k)
{
  return k == MBD_LIN_CROSS_HOPF ? "hopf" : "real";
}

void mbd_lin_opts_default(mbd_lin_opts *o)
{
  o->zero_tol = 1e-9;
  o->steady_tol = 1e-8;
  o->param_tol = 1e-12;
}

mbd_lin *mbd_lin_alloc(const mbd_model *m, const mbd_lin_opts *o, mbd_err *err)
{
  size_t nq = (size_t)m->nq, n2 = 2 * nq, nin = (size_t)m->nin, ncomp = (size_t)m->ncomp;
  mbd_lin *L = mbd_calloc(1, sizeof *L);
  if (!L) goto oom;
  L->m = m;
  if (o) L->o = *o;
  else mbd_lin_opts_default(&L->o);
  L->nq = m->nq;
  if (!(L->d = mbd_data_alloc(m, err))) goto fail;
  if (!(L->w = mbd_tangent_ws_alloc(m, err))) goto fail;
  L->g = mbd_sym_alloc();
  L->as_idx = mbd_calloc(n2 + 1, sizeof(int));
  L->as_node = mbd_calloc(n2 + 1, sizeof(mbd_node));
  L->as_val = mbd_calloc(n2 + 1, sizeof(double));
  L->in0 = mbd_calloc(nin + 1, sizeof(double));
  L->roles = mbd_calloc(n2 + 1, 1);
  L->sidx = mbd_calloc(n2 + 1, sizeof(int));
  L->prows = mbd_calloc(ncomp + 1, sizeof(int));
  L->vrows = mbd_calloc(ncomp + 1, sizeof(int));
  L->depq = mbd_calloc(ncomp + 1, sizeof(int));
  L->depv = mbd_calloc(ncomp + 1, sizeof(int));
  L->mask = mbd_calloc(n2 + 1, 1);
  L->work_mask = mbd_calloc(n2 + 1, 1);
  L->pmask = mbd_calloc(n2 + 1, 1);
  L->pdep = mbd_calloc(ncomp + 1, sizeof(int));
  L->pvrows = mbd_calloc(ncomp + 1, sizeof(int));
  L->pprows = mbd_calloc(ncomp + 1, sizeof(int));
  L->z = mbd_calloc(n2 + 1, sizeof(double));
  L->F = mbd_calloc(n2 + 1, sizeof(double));
  L->J = mbd_calloc(n2 * n2 + 1, sizeof(double));
  L->re = mbd_calloc(2 * n2 + 1, sizeof(double));
  L->im = mbd_calloc(2 * n2 + 1, sizeof(double));
  L->vecs = mbd_calloc(n2 * n2 + 1, sizeof(double));
  L->vt = mbd_calloc(n2 * n2 + 1, sizeof(double));
  L->dy = mbd_calloc(n2 * nin + 1, sizeof(double));
  L->dqdd = mbd_calloc(n2 * nq + 1, sizeof(double));
  L->order = mbd_calloc(n2 + 1, sizeof(int));
  L->prev = mbd_calloc(n2 + 1, sizeof(double));
  L->cur = mbd_calloc(n2 + 1, sizeof(double));
  if (!L->g || !L->as_idx || !L->as_node || !L->as_val || !L->in0 || !L->roles || !L->sidx ||
      !L->prows || !L->vrows || !L->depq || !L->depv || !L->mask || !L->work_mask || !L->pmask || !L->pdep || !L->pvrows || !L->pprows || !L->z ||
      !L->F || !L->J || !L->re || !L->im || !L->vecs || !L->vt || !L->dy || !L->dqdd ||
      !L->order || !L->prev || !L->cur)
    goto oom;
  /* variable i of the assignment graph is parameter i */
  for (int i = 0; i < m->np; i++) mbd_sym_var(L->g, m->p_names[i]);
  if (mbd_sym_status(L->g, err) != MBD_OK) goto fail;
  return L;
oom:
  mbd_err_set(err, MBD_ENOMEM, "out of memory allocating the linearisation");
fail:
  mbd_lin_free(L);
  return NULL;
}

void mbd_lin_free(mbd_lin *L)
{
  if (!L) return;
  mbd_data_free(L->d);
  mbd_tangent_ws_free(L->w);
  mbd_sym_free(L->g);
  mbd_free(L->as_idx);
  mbd_free(L->as_node);
  mbd_free(L->as_val);
  mbd_free(L->in0);
  mbd_free(L->roles);
  mbd_free(L->sidx);
  mbd_free(L->prows);
  mbd_free(L->vrows);
  mbd_free(L->depq);
  mbd_free(L->depv);
  mbd_free(L->mask);
  mbd_free(L->work_mask);
  mbd_free(L->pmask);
  mbd_free(L->pdep);
  mbd_free(L->pvrows);
  mbd_free(L->pprows);
  mbd_free(L->z);
  mbd_free(L->F);
  mbd_free(L->J);
  mbd_free(L->re);
  mbd_free(L->im);
  mbd_free(L->vecs);
  mbd_free(L->vt);
  mbd_free(L->dy);
  mbd_free(L->dqdd);
  mbd_free(L->order);
  mbd_free(L->prev);
  mbd_free(L->cur);
  mbd_free(L);
}

mbd_data *mbd_lin_data(mbd_lin *L) { return L->d; }
int mbd_lin_dim(const mbd_lin *L) { return L->n; }
int mbd_lin_ncoords(const mbd_lin *L) { return L->ns; }
const int *mbd_lin_state_index(const mbd_lin *L) { return L->sidx; }
const unsigned char *mbd_lin_roles(const mbd_lin *L) { return L->roles; }

/* ------------------------------------------------------------ the point */

/* The rows of the velocity constraints at the point: every enforced row,
 * holonomic (D qd = 0 is the derivative of g = 0) or velocity-level. */
static int velocity_rows(const mbd_model *m, const mbd_data *d, int *rows)
{
  return mbd_active_rows(m, d, rows);
}

/* The rows of the position constraints: the enforced holonomic rows (a
 * velocity-level row, m->comp_velocity, has no position function). */
static int position_rows(const mbd_model *m, const mbd_data *d, int *rows)
{
  int n = mbd_active_rows(m, d, rows), k = 0;
  for (int i = 0; i < n; i++)
    if (!m->comp_velocity[rows[i]]) rows[k++] = rows[i];
  return k;
}


static int resolve_param(void *ctx, mbd_sym *g, const char *name, mbd_node *out)
{
  const mbd_model *m = ctx;
  if (mbd_model_find_p(m, name) < 0) return 1;
  *out = mbd_sym_find_var(g, name);
  return *out == MBD_NODE_ERR;
}

static void trim(char *s)
{
  size_t n = strlen(s), k = 0;
  while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t')) s[--n] = '\0';
  while (s[k] == ' ' || s[k] == '\t') k++;
  if (k) memmove(s, s + k, n - k + 1);
}

int mbd_lin_set_assign(mbd_lin *L, const char *text, mbd_err *err)
{
  const mbd_model *m = L->m;
  char *buf, *p;
  int rc = MBD_OK;
  L->n_as = 0;
  L->have_point = 0;
  if (!text || !*text) return MBD_OK;
  if (!(buf = mbd_malloc(strlen(text) + 1))) return mbd_err_set(err, MBD_ENOMEM, "out of memory");
  strcpy(buf, text);
  p = buf;
  while (p && rc == MBD_OK) {
    /* one assignment: up to a comma outside parentheses */
    int depth = 0;
    char *e = p;
    while (*e && !(*e == ',' && depth == 0)) {
      depth += *e == '(' ? 1 : *e == ')' ? -1 : 0;
      e++;
    }
    char *next = *e ? e + 1 : NULL;
    *e = '\0';
    char *eq = strchr(p, '=');
    if (!eq) {
      trim(p);
      rc = mbd_err_set(err, MBD_EINVAL, "'%s': expected name=value (a coordinate or a rate such as phi')", p);
      break;
    }
    *eq = '\0';
    trim(p);
    trim(eq + 1);
    if (!*p || !eq[1]) {
      rc = mbd_err_set(err, MBD_EINVAL, "'%s=%s': expected name=value", p, eq + 1);
      break;
    }
    int idx = mbd_model_find_state(m, p);
    if (idx < 0) {
      rc = mbd_err_set(err, MBD_ENAME, "'%s' is no coordinate or rate of %s", p, m->file);
      break;
    }
    for (int k = 0; k < L->n_as; k++)
      if (L->as_idx[k] == idx) rc = mbd_err_set(err, MBD_ENAME, "'%s' is assigned twice", p);
    if (rc) break;
    int col = 0;
    mbd_node x = mbd_sym_parse(L->g, eq + 1, resolve_param, (void *)m, &col, err);
    if (x == MBD_NODE_ERR) {
      rc = err ? err->code : MBD_ESYNTAX;
      mbd_err_prefix(err, "%s=%s: ", p, eq + 1);
      break;
    }
    L->as_idx[L->n_as] = idx;
    L->as_node[L->n_as++] = x;
    p = next;
  }
  mbd_free(buf);
  if (rc) L->n_as = 0;
  return rc;
}

/* The variables the point keeps: the assigned ones, and (mode 0) the values
 * and rates <initial> gives, or (mode 1) the section's independent variables
 * (as mbd_initial_state). */
static void keep_mask(const mbd_lin *L, int mode, unsigned char *keep)
{
  const mbd_model *m = L->m;
  int nq = L->nq;
  memset(keep, 0, 2 * (size_t)nq);
  if (mode == 0) {
    for (int i = 0; i < nq; i++) {
      keep[i] = m->init_has_value[i];
      keep[nq + i] = m->init_has_rate[i];
    }
  } else if (mode == 1 && m->section.present) {
    for (int i = 0; i < m->section.n_indep; i++) keep[m->section.indep[i]] = 1;
  }
  for (int k = 0; k < L->n_as; k++) keep[L->as_idx[k]] = 1;
}

int mbd_lin_point(mbd_lin *L, mbd_err *err)
{
  const mbd_model *m = L->m;
  mbd_data *d = L->d;
  int nq = L->nq, rc;
  double *out = d->tmp;
  char nb[160];
  L->have_point = 0;
  if (mbd_sym_eval(L->g, (size_t)L->n_as, L->as_node, d->p, L->as_val) != MBD_OK)
    return mbd_err_set(err, MBD_ENOMEM, "out of memory");
  for (int k = 0; k < L->n_as; k++)
    if (!isfinite(L->as_val[k]))
      return mbd_err_set(err, MBD_ENONFINITE, "%s: the value assigned to %s is not finite (%g)",
                         m->file, mbd_model_state_name(m, L->as_idx[k], nb, sizeof nb), L->as_val[k]);
  d->t = 0.0;
  memset(d->q, 0, 2 * (size_t)nq * sizeof(double));
  memset(d->anchor, 0, (size_t)m->n_anchor * sizeof(double));
  memset(d->floor, 0, (size_t)m->nc * sizeof(double));
  memcpy(d->active, m->init_active, (size_t)m->nc);
  for (int k = 0; k < L->n_as; k++) d->q[L->as_idx[k]] = L->as_val[k];
  /* the <initial> values with the assignments in place (values may refer
   * to other coordinates: iterate, as mbd_section_state does) */
  for (int pass = 0; pass <= 2 * nq + 1; pass++) {
    mbd_tape_eval(m->tape_init, d->in, out, d->work);
    for (int k = 0; k < L->n_as; k++) out[L->as_idx[k]] = L->as_val[k];
    int same = memcmp(out, d->q, 2 * (size_t)nq * sizeof(double)) == 0;
    memcpy(d->q, out, 2 * (size_t)nq * sizeof(double));
    if (same) break;
    if (pass == 2 * nq + 1)
      return mbd_err_set(err, MBD_ENAME, "%s: the initial values refer to each other in a cycle",
                         m->file);
  }
  for (int i = 0; i < 2 * nq; i++)
    if (!isfinite(d->q[i]))
      return mbd_err_set(err, MBD_ENONFINITE, "%s: the value of %s at the point is not finite",
                         m->file, mbd_model_state_name(m, i, nb, sizeof nb));
  /* complete on the active contacts of <initial>: keep what is assigned and
   * what <initial> gives where the constraints allow it, else the section's
   * independent variables, else the assigned ones alone */
  int *rows = L->pprows, n, nv;
  n = position_rows(m, d, rows);
  nv = velocity_rows(m, d, L->pvrows);
  unsigned char *keep = L->pmask, *kv = L->work_mask;
  if (n > 0 || nv > 0) {
    int mode_q = 2, mode_v = 2;
    for (int mode = 0; mode < 2; mode++) {
      keep_mask(L, mode, kv);
      if (mode_q == 2 && (n == 0 || mbd_project_choose(m, d, L->w, n, rows, kv, L->pdep, NULL) == MBD_OK))
        mode_q = mode;
      if (mode_v == 2 && (nv == 0 || mbd_project_choose(m, d, L->w, nv, L->pvrows, kv + nq, L->pdep, NULL) == MBD_OK))
        mode_v = mode;
    }
    keep_mask(L, mode_q, keep);
    keep_mask(L, mode_v, kv);
    memcpy(keep + nq, kv + nq, (size_t)nq);
    rc = mbd_project(m, d, n, rows, nv, L->pvrows, keep, err);
    if (rc != MBD_OK) {
      mbd_err_prefix(err, "%s: the point cannot satisfy the active constraints: ", m->file);
      return rc;
    }
  }
  /* no contact inside the floor, no stop past its limit */
  mbd_positions(m, d);
  for (int c = 0; c < m->nc; c++) {
    const mbd_contact *mc = &m->contacts[c];
    double gap = d->pos[mc->comp0];
    if (d->active[c] || gap >= -GAP_TOL) continue;
    return mbd_err_set(err, MBD_EDOMAIN, "%s: at the point %s '%s' is violated: its gap is %.6g, "
                       "but it is not active", m->file, mc->kind == MBD_CONTACT_STOP ? "stop" : "contact",
                       mc->name, gap);
  }
  d->dyn_valid = 0;
  memcpy(L->in0, d->in, (size_t)m->nin * sizeof(double));
  L->have_point = 1;
  if (L->chosen) mbd_lin_z(L, L->z);
  return MBD_OK;
}

/* ------------------------------------------------------------ the roles */

static const char *rows_names(const mbd_model *m, const mbd_data *d, char *buf, size_t size)
{
  size_t k = 0;
  buf[0] = '\0';
  for (int c = 0; c < m->nc; c++) {
    if (!d->active[c] || k + 1 >= size) continue;
    int w = snprintf(buf + k, size - k, "%s'%s'", k ? ", " : "", m->contacts[c].name);
    if (w < 0) break;
    k += (size_t)w;
  }
  return buf;
}

/* Pick the dependent columns (into q) for rows among those with mask 0;
 * the chosen ones (list, cnt) are added to the mask one at a time so that
 * the one that over-determines the constraints can be named. */
static int pick_with(mbd_lin *L, int nrows, const int *rows, unsigned char *mask, int cnt,
                     const int *list, int rate, int *dep, mbd_err *err)
{
  const mbd_model *m = L->m;
  char nb[160], cn[256];
  int held = 0;
  if (nrows == 0) return MBD_OK;
  for (int j = 0; j < m->nq; j++) held |= mask[j] && !(!rate && m->q_cyclic[j]);
  for (int k = 0; k < cnt; k++) {
    mask[list[k]] = 1;
    if (mbd_project_choose(m, L->d, L->w, nrows, rows, mask, dep, NULL) != MBD_OK)
      return mbd_err_set(err, MBD_EINVAL,
                         "%s cannot be a state variable%s%s: the active constraints (%s) fix it "
                         "(it is dependent)",
                         mbd_model_state_name(m, list[k] + (rate ? m->nq : 0), nb, sizeof nb),
                         k ? " together with the ones before it" : "",
                         held ? (k ? " and the held ones" : " with the held ones") : "",
                         rows_names(m, L->d, cn, sizeof cn));
  }
  if (mbd_project_choose(m, L->d, L->w, nrows, rows, mask, dep, NULL) != MBD_OK)
    return mbd_err_set(err, MBD_ESINGULAR,
                       "the active constraints (%s) cannot be solved for the %s not chosen or held",
                       rows_names(m, L->d, cn, sizeof cn), rate ? "rates" : "coordinates");
  return MBD_OK;
}

static int check_list(const mbd_model *m, int cnt, const int *list, const unsigned char *hold,
                      int rate, mbd_err *err)
{
  char nb[160];
  int nq = m->nq;
  for (int k = 0; k < cnt; k++) {
    if (list[k] < 0 || list[k] >= nq) return mbd_err_set(err, MBD_EINVAL, "bad coordinate index %d", list[k]);
    for (int j = 0; j < k; j++)
      if (list[j] == list[k])
        return mbd_err_set(err, MBD_EINVAL, "%s is chosen twice",
                           mbd_model_state_name(m, list[k] + (rate ? nq : 0), nb, sizeof nb));
    if (hold && hold[list[k] + (rate ? nq : 0)])
      return mbd_err_set(err, MBD_EINVAL, "%s is both chosen and held",
                         mbd_model_state_name(m, list[k] + (rate ? nq : 0), nb, sizeof nb));
  }
  return MBD_OK;
}

int mbd_lin_choose(mbd_lin *L, int ns, const int *coords, int nr, const int *rates,
                   const unsigned char *hold, mbd_err *err)
{
  const mbd_model *m = L->m;
  mbd_data *d = L->d;
  int nq = L->nq, rc;
  int *cs = L->sidx, *rs;
  unsigned char *mk = L->work_mask;
  L->chosen = 0;
  if (!L->have_point) return mbd_err_set(err, MBD_EINVAL, "linearisation: no point (mbd_lin_point)");
  memcpy(d->in, L->in0, (size_t)m->nin * sizeof(double));
  d->dyn_valid = 0;
  L->npr = position_rows(m, d, L->prows);
  L->nvr = velocity_rows(m, d, L->vrows);
  /* coordinates */
  memset(mk, 0, 2 * (size_t)nq);
  for (int j = 0; j < nq; j++) mk[j] = m->q_cyclic[j] || (hold && hold[j]);
  if (ns < 0) {
    if ((rc = pick_with(L, L->npr, L->prows, mk, 0, NULL, 0, L->depq, err)) != MBD_OK) return rc;
    ns = 0;
    for (int j = 0; j < nq; j++) {
      int dep = 0;
      for (int k = 0; k < L->npr; k++) dep |= L->depq[k] == j;
      if (!dep && !m->q_cyclic[j] && !(hold && hold[j])) cs[ns++] = j;
    }
  } else {
    if ((rc = check_list(m, ns, coords, hold, 0, err)) != MBD_OK) return rc;
    memcpy(cs, coords, (size_t)ns * sizeof(int));
    if ((rc = pick_with(L, L->npr, L->prows, mk, ns, cs, 0, L->depq, err)) != MBD_OK) return rc;
  }
  /* rates */
  rs = cs + ns;
  if (nr < 0) {
    nr = ns;
    memcpy(rs, cs, (size_t)ns * sizeof(int));
  } else {
    if ((rc = check_list(m, nr, rates, hold, 1, err)) != MBD_OK) return rc;
    memcpy(rs, rates, (size_t)nr * sizeof(int));
  }
  if (L->nvr > 0) {
    /* first the rates of the dependent coordinates alone */
    unsigned char *vm = mk + nq;
    memset(vm, 1, (size_t)nq);
    for (int k = 0; k < L->npr; k++) vm[L->depq[k]] = 0;
    for (int k = 0; k < nr; k++) vm[rs[k]] = 1;
    for (int j = 0; j < nq; j++)
      if (hold && hold[nq + j]) vm[j] = 1;
    if (mbd_project_choose(m, d, L->w, L->nvr, L->vrows, vm, L->depv, NULL) != MBD_OK) {
      /* then also the rates <initial> does not give (those it gives, a
       * wheel's rate that sets the speed, stay held), then any */
      for (int j = 0; j < nq; j++) vm[j] = (hold && hold[nq + j]) || m->init_has_rate[j];
      for (int k = 0; k < nr; k++) vm[rs[k]] = 1;
      if (mbd_project_choose(m, d, L->w, L->nvr, L->vrows, vm, L->depv, NULL) != MBD_OK) {
        for (int j = 0; j < nq; j++) vm[j] = hold && hold[nq + j];
        if ((rc = pick_with(L, L->nvr, L->vrows, vm, nr, rs, 1, L->depv, err)) != MBD_OK) return rc;
      }
    }
  }
  L->ns = ns;
  L->n = ns + nr;
  for (int k = 0; k < nr; k++) rs[k] += nq;
  if (L->n == 0) return mbd_err_set(err, MBD_EINVAL, "linearisation: no state variable is left");
  /* roles and the completion mask */
  for (int j = 0; j < nq; j++) {
    L->roles[j] = m->q_cyclic[j] ? MBD_LIN_CYCLIC : MBD_LIN_HELD;
    L->roles[nq + j] = MBD_LIN_HELD;
  }
  for (int k = 0; k < L->n; k++) L->roles[L->sidx[k]] = MBD_LIN_STATE;
  memset(L->mask, 1, 2 * (size_t)nq);
  for (int k = 0; k < L->npr; k++) {
    L->roles[L->depq[k]] = MBD_LIN_DEPENDENT;
    L->mask[L->depq[k]] = 0;
  }
  for (int k = 0; k < L->nvr; k++) {
    L->roles[nq + L->depv[k]] = MBD_LIN_DEPENDENT;
    L->mask[nq + L->depv[k]] = 0;
  }
  L->chosen = 1;
  mbd_lin_z(L, L->z);
  return MBD_OK;
}

void mbd_lin_z(const mbd_lin *L, double *z)
{
  for (int k = 0; k < L->n; k++) z[k] = L->in0[L->sidx[k]];
}

/* ------------------------------------------------------- field, Jacobian */

static void restore(mbd_lin *L)
{
  memcpy(L->d->in, L->in0, (size_t)L->m->nin * sizeof(double));
  memcpy(L->d->active, L->m->init_active, (size_t)L->m->nc);
  L->d->t = 0.0;
  L->d->dyn_valid = 0;
}

int mbd_lin_field(mbd_lin *L, const double *z, double *F, mbd_err *err)
{
  const mbd_model *m = L->m;
  mbd_data *d = L->d;
  int nq = L->nq, rc;
  if (!L->chosen) return mbd_err_set(err, MBD_EINVAL, "linearisation: no roles (mbd_lin_choose)");
  restore(L);
  for (int k = 0; k < L->n; k++) d->q[L->sidx[k]] = z[k];
  rc = mbd_project(m, d, L->npr, L->prows, L->nvr, L->vrows, L->mask, err);
  if (rc == MBD_OK) rc = mbd_forward(m, d, err);
  if (rc == MBD_OK)
    for (int k = 0; k < L->n; k++)
      F[k] = k < L->ns ? d->qd[L->sidx[k]] : d->qdd[L->sidx[k] - nq];
  restore(L);
  return rc;
}

/* the Jacobian at the point: directions e_k of z through the completion's
 * tangent, then the forward dynamics' */
static int jacobian(mbd_lin *L, mbd_err *err)
{
  const mbd_model *m = L->m;
  mbd_data *d = L->d;
  int nq = L->nq, n = L->n, rc;
  size_t nin = (size_t)m->nin;
  restore(L);
  memset(L->dy, 0, (size_t)n * nin * sizeof(double));
  for (int k = 0; k < n; k++) L->dy[(size_t)k * nin + L->sidx[k]] = 1.0;
  if ((rc = mbd_project_tangent_q(m, d, L->w, L->npr, L->prows, L->depq, n, L->dy, nin, err)))
    return rc;
  if ((rc = mbd_project_tangent_qd(m, d, L->w, L->nvr, L->vrows, L->depv, n, L->dy, nin, err)))
    return rc;
  if ((rc = mbd_forward(m, d, err))) return rc;
  if ((rc = mbd_forward_tangents(m, d, L->w, n, L->dy, nin, L->dqdd, (size_t)nq, NULL, 0, err)))
    return rc;
  for (int k = 0; k < n; k++)
    for (int i = 0; i < n; i++)
      L->J[i + (size_t)k * n] = i < L->ns ? L->dy[(size_t)k * nin + nq + L->sidx[i]]
                                          : L->dqdd[(size_t)k * nq + L->sidx[i] - nq];
  restore(L);
  return MBD_OK;
}

static const double *sort_re, *sort_im;

static int by_re(const void *a, const void *b)
{
  int i = *(const int *)a, j = *(const int *)b;
  if (sort_re[i] != sort_re[j]) return sort_re[i] > sort_re[j] ? -1 : 1;
  if (fabs(sort_im[i]) != fabs(sort_im[j])) return fabs(sort_im[i]) > fabs(sort_im[j]) ? -1 : 1;
  if (sort_im[i] != sort_im[j]) return sort_im[i] > sort_im[j] ? -1 : 1;
  return i < j ? -1 : i > j;
}

int mbd_lin_eval(mbd_lin *L, int vectors, mbd_lin_result *res, mbd_err *err)
{
  int n = L->n, rc;
  double *re = L->re + n, *im = L->im + n;   /* dgeev's order, sorted into L->re / L->im */
  memset(res, 0, sizeof *res);
  if (!L->chosen) return mbd_err_set(err, MBD_EINVAL, "linearisation: no roles (mbd_lin_choose)");
  mbd_lin_z(L, L->z);
  if ((rc = mbd_lin_field(L, L->z, L->F, err)) != MBD_OK) return rc;
  if ((rc = jacobian(L, err)) != MBD_OK) return rc;
  if ((rc = mbd_eig(n, L->J, re, im, vectors ? L->vt : NULL, err)) != MBD_OK) return rc;
  for (int i = 0; i < n; i++) L->order[i] = i;
  /* qsort's comparator has no context: the arrays are set just before */
  sort_re = re;
  sort_im = im;
  qsort(L->order, (size_t)n, sizeof(int), by_re);
  double amax = 0.0;
  for (int i = 0; i < n; i++) {
    int k = L->order[i];
    L->re[i] = re[k];
    L->im[i] = im[k];
    amax = fmax(amax, hypot(re[k], im[k]));
  }
  if (vectors) {
    /* dgeev: a pair with Im > 0 at column k has its vector's real part in
     * column k and its imaginary part in k+1 (the partner, sorted right
     * after it, has the conjugate): the same two columns, in that order */
    for (int i = 0; i < n; i++) {
      int k = L->order[i];
      memcpy(L->vecs + (size_t)i * n, L->vt + (size_t)k * n, (size_t)n * sizeof(double));
      if (im[k] > 0 && i + 1 < n) {
        memcpy(L->vecs + (size_t)(i + 1) * n, L->vt + (size_t)(k + 1) * n, (size_t)n * sizeof(double));
        i++;
      }
    }
  }
  res->n = n;
  res->z = L->z;
  res->F = L->F;
  res->residual = 0.0;
  for (int i = 0; i < n; i++) res->residual = fmax(res->residual, fabs(L->F[i]));
  res->steady = res->residual <= L->o.steady_tol;
  res->J = L->J;
  res->re = L->re;
  res->im = L->im;
  res->vecs = vectors ? L->vecs : NULL;
  res->max_re = n > 0 ? L->re[0] : 0.0;
  res->tol = L->o.zero_tol * fmax(1.0, amax);
  for (int i = 0; i < n; i++) {
    if (L->re[i] > res->tol) res->n_unstable++;
    else if (L->re[i] >= -res->tol) res->n_neutral++;
  }
  res->stability = res->n_unstable ? MBD_LIN_UNSTABLE : res->n_neutral ? MBD_LIN_NEUTRAL : MBD_LIN_STABLE;
  return MBD_OK;
}

/* ------------------------------------------------------ along a parameter */

typedef struct probe {
  mbd_lin *L;
  int ip, j;
  mbd_err *err;
  int rc;
  double im, tol;
} probe;

/* the j-th largest real part at parameter value P (and its imaginary part) */
static double probe_re(probe *pb, double P)
{
  mbd_lin_result r;
  pb->L->d->p[pb->ip] = P;
  if (pb->rc == MBD_OK) pb->rc = mbd_lin_point(pb->L, pb->err);
  if (pb->rc == MBD_OK) pb->rc = mbd_lin_eval(pb->L, 0, &r, pb->err);
  if (pb->rc != MBD_OK) return NAN;
  pb->im = r.im[pb->j];
  pb->tol = r.tol;
  return r.re[pb->j];
}

/* Brent's method (zeroin: bisection, secant and inverse quadratic steps) on
 * f in [a, b] with f(a) fa and f(b) fb of opposite signs. */
static double brent(probe *pb, double a, double b, double fa, double fb, double xtol)
{
  double c = a, fc = fa, dd = b - a, e = dd;
  for (int it = 0; it < 200 && pb->rc == MBD_OK; it++) {
    if ((fb > 0) == (fc > 0)) {
      c = a;
      fc = fa;
      dd = e = b - a;
    }
    if (fabs(fc) < fabs(fb)) {
      a = b;
      b = c;
      c = a;
      fa = fb;
      fb = fc;
      fc = fa;
    }
    double tol1 = 2.0 * 2.2e-16 * fabs(b) + 0.5 * xtol, xm = 0.5 * (c - b);
    if (fabs(xm) <= tol1 || fb == 0.0) return b;
    if (fabs(e) >= tol1 && fabs(fa) > fabs(fb)) {
      double s = fb / fa, p, q, r;
      if (a == c) {
        p = 2.0 * xm * s;
        q = 1.0 - s;
      } else {
        q = fa / fc;
        r = fb / fc;
        p = s * (2.0 * xm * q * (q - r) - (b - a) * (r - 1.0));
        q = (q - 1.0) * (r - 1.0) * (s - 1.0);
      }
      if (p > 0) q = -q;
      p = fabs(p);
      if (2.0 * p < fmin(3.0 * xm * q - fabs(tol1 * q), fabs(e * q))) {
        e = dd;
        dd = p / q;
      } else {
        dd = xm;
        e = dd;
      }
    } else {
      dd = xm;
      e = dd;
    }
    a = b;
    fa = fb;
    b += fabs(dd) > tol1 ? dd : (xm > 0 ? tol1 : -tol1);
    fb = probe_re(pb, b);
  }
  return b;
}

/* Locate the crossing of sorted real part j between P0 (value f0, tolerance
 * t0) and P1; *P the located value, the crossing eigenvalue's |Im| in *freq. */
static int locate(probe *pb, double P0, double f0, double t0, double P1, double f1, double t1,
                  double *P, double *freq)
{
  double xtol = pb->L->o.param_tol * fmax(1.0, fmax(fabs(P0), fabs(P1)));
  if ((f0 > t0 && f1 < -t1) || (f0 < -t0 && f1 > t1)) {
    /* a clear change of sign: the eigenvalue there says what crosses */
    *P = brent(pb, P0, P1, f0, f1, xtol);
    (void)probe_re(pb, *P);
  } else {
    /* one side is within tol of 0: bisect on Re λ > tol.  Where the
     * eigenvalue is of one kind on both sides (real, or one of a complex
     * pair) its real part is smooth through 0 and the boundary of Re λ > tol
     * lies tol / |dRe/dP| before the crossing: Brent's method between the
     * unstable side and the neutral value (if its real part is below 0;
     * else the neutral value is the crossing to rounding).  Where a real
     * pair meets and turns imaginary (Re λ ~ sqrt(P* − P)) the boundary is
     * the crossing to rounding. */
    int up0 = f0 > t0;
    double a = P0, b = P1, Pn = up0 ? P1 : P0;
    for (int it = 0; it < 200 && fabs(b - a) > xtol && pb->rc == MBD_OK; it++) {
      double mid = 0.5 * (a + b), fm = probe_re(pb, mid);
      if ((fm > pb->tol) == up0) a = mid;
      else b = mid;
    }
    double Pu = up0 ? a : b;
    double fn = probe_re(pb, Pn), imn = pb->im, tn = pb->tol;
    double fu = probe_re(pb, Pu), imu = pb->im, tu = pb->tol;
    int smooth = (fabs(imu) > tu) == (fabs(imn) > tn);
    if (pb->rc == MBD_OK && smooth && fn < 0 && fu > 0) *P = brent(pb, Pu, Pn, fu, fn, xtol);
    else if (smooth) *P = Pn;
    else *P = 0.5 * (a + b);
    (void)probe_re(pb, Pu);   /* what crosses: the eigenvalue on the unstable side */
  }
  *freq = fabs(pb->im);
  return pb->rc;
}

int mbd_lin_param_run(mbd_lin *L, int ip, double a, double b, int n_int, int ns, const int *coords,
                      int nr, const int *rates, const unsigned char *hold, double *re, double *im,
                      unsigned char *stab, double *residual, mbd_lin_crossing *cross, int max_cross,
                      int *n_cross, mbd_lin_observer obs, void *ctx, mbd_err *err)
{
  const mbd_model *m = L->m;
  mbd_data *d = L->d;
  double p0, prev_tol = 0.0, P = a;
  int rc = MBD_OK, n = 0, prev_u = 0;
  *n_cross = 0;
  if (ip < 0 || ip >= m->np) return mbd_err_set(err, MBD_EINVAL, "bad parameter index %d", ip);
  if (n_int < 1) return mbd_err_set(err, MBD_EINVAL, "at least one interval");
  if (!isfinite(a) || !isfinite(b) || a == b)
    return mbd_err_set(err, MBD_EINVAL, "the range of %s must have two different finite ends",
                       m->p_names[ip]);
  p0 = d->p[ip];
  for (int i = 0; i <= n_int; i++) {
    mbd_lin_result r;
    P = i == n_int ? b : a + (b - a) * (double)i / n_int;
    d->p[ip] = P;
    if ((rc = mbd_lin_point(L, err)) != MBD_OK) break;
    if (i == 0 && (rc = mbd_lin_choose(L, ns, coords, nr, rates, hold, err)) != MBD_OK) break;
    n = L->n;
    if ((rc = mbd_lin_eval(L, 0, &r, err)) != MBD_OK) break;
    if (re) memcpy(re + (size_t)i * n, r.re, (size_t)n * sizeof(double));
    if (im) memcpy(im + (size_t)i * n, r.im, (size_t)n * sizeof(double));
    if (stab) stab[i] = (unsigned char)r.stability;
    if (residual) residual[i] = r.residual;
    if (obs && obs(ctx, i, P, &r)) break;
    int u = r.n_unstable;
    double cur_tol = r.tol;
    memcpy(L->cur, r.re, (size_t)n * sizeof(double));
    if (i > 0 && u != prev_u) {
      double P0 = a + (b - a) * (double)(i - 1) / n_int;
      int lo = u < prev_u ? u : prev_u, hi = u < prev_u ? prev_u : u;
      for (int j = lo; j < hi && rc == MBD_OK; j++) {
        probe pb = {L, ip, j, err, MBD_OK, 0.0, 0.0};
        double Pc = 0, freq = 0;
        if (fmax(fabs(L->prev[j]), fabs(L->cur[j])) <= fmax(prev_tol, cur_tol)) continue;   /* neutral */
        if ((rc = locate(&pb, P0, L->prev[j], prev_tol, P, L->cur[j], cur_tol, &Pc, &freq)) != MBD_OK) {
          mbd_err_prefix(err, "locating the crossing between %s = %.10g and %.10g: ", m->p_names[ip],
                         P0, P);
          break;
        }
        mbd_lin_cross_kind kind = freq > pb.tol ? MBD_LIN_CROSS_HOPF : MBD_LIN_CROSS_REAL;
        if (*n_cross < max_cross) {
          mbd_lin_crossing *c = &cross[(*n_cross)++];
          c->kind = kind;
          c->param = Pc;
          c->freq = kind == MBD_LIN_CROSS_HOPF ? freq : 0.0;
          c->index = i;
          c->to_unstable = u > prev_u;
        }
        if (kind == MBD_LIN_CROSS_HOPF) j++;   /* the pair's partner crosses with it */
      }
      if (rc != MBD_OK) break;
    }
    memcpy(L->prev, L->cur, (size_t)n * sizeof(double));
    prev_tol = cur_tol;
    prev_u = u;
  }
  if (rc != MBD_OK && !strstr(err ? err->msg : "", "locating"))
    mbd_err_prefix(err, "at %s = %.10g: ", m->p_names[ip], P);
  d->p[ip] = p0;
  return rc;
}
