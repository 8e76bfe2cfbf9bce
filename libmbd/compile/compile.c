/* libmbd/compile/compile.c — from the spec to the immutable mbd_model:
 * names, parameters, the joint chain, the TMT equations and the tapes.
 *
 * Nothing here knows what a walker is: bodies, joints, masses, contacts and
 * force elements are generic; the names come only from the model file. */
#include "libmbd/compile/model.h"

#include "libmbd/compile/compile_internal.h"
#include "libmbd/compile/compiler.h"

#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "libmbd/linalg/la.h"
#include "libmbd/util/alloc.h"
#include "libmbd/util/dense.h"
#include "libmbd/xml/xml.h"


/* ----------------------------------------------------------------- TMT */

/* The TMT quantities.  M̄ is kept sparse, as its lower triangle in CSC
 * order: every entry that is on the diagonal or not identically 0. */
typedef struct {
  int mbar_nnz;
  int *mbar_colptr;   /* nq + 1 */
  int *mbar_rowidx;   /* mbar_nnz, rows ascending in each column */
  mbd_node *mbar;     /* mbar_nnz */
  mbd_node *fbar;     /* nq */
  mbd_node *D;        /* ncomp*nq */
  mbd_node *D2;       /* ncomp */
  mbd_node kin, pot;
} tmt;

/* Test hook (libmbd/compile/compile_internal.h): every expression is taken
 * to depend on every coordinate, which is the dense TMT assembly the sparse
 * one must reproduce. */
static int tmt_dense_reference;

void mbd_compile_test_dense_tmt(int on) { tmt_dense_reference = on != 0; }

/* A list of coordinate indices, ascending. */
typedef struct {
  const int *q;
  int n;
} qlist;

/* The coordinates each body's frame depends on: the body's own joints and
 * those of its ancestors, ascending (a parent precedes its children in the
 * spec and joints are numbered in body order).  Body expressions refer to
 * parameters only, so nothing else of the state enters x(q), the contact
 * functions or the force elements' angles: every other column of T = dx/dq,
 * of D and of M̄ is identically 0, and this is the sparsity of the tree
 * that the assembly below exploits.  CSR: body b has q[ptr[b] .. ptr[b+1]). */
static int body_coords(compiler *c, size_t **ptr_out, int **q_out)
{
  const mbd_spec *s = c->spec;
  size_t nb = s->n_bodies, total = 0;
  int nq = c->m->nq, iq = 0;
  size_t *ptr = mbd_calloc(nb + 1, sizeof *ptr);
  int *first = mbd_calloc(nb + 1, sizeof *first), *q = NULL;
  if (!ptr || !first) goto nomem;
  for (size_t b = 0; b < nb; b++) {
    int par = s->bodies[b].parent;
    size_t len = tmt_dense_reference ? (size_t)nq
                 : (par >= 0 ? ptr[par + 1] - ptr[par] : 0) + s->bodies[b].n_joints;
    first[b] = iq;
    iq += (int)s->bodies[b].n_joints;
    ptr[b] = total;
    ptr[b + 1] = total + len;   /* the length, for the children */
    total += len;
  }
  if (!(q = mbd_malloc((total + 1) * sizeof *q))) goto nomem;
  for (size_t b = 0; b < nb; b++) {
    int par = s->bodies[b].parent;
    size_t n = ptr[b];
    if (tmt_dense_reference) {
      for (int j = 0; j < nq; j++) q[n++] = j;
      continue;
    }
    if (par >= 0)
      for (size_t k = ptr[par]; k < ptr[par + 1]; k++) q[n++] = q[k];
    for (size_t k = 0; k < s->bodies[b].n_joints; k++) q[n++] = first[b] + (int)k;
  }
  mbd_free(first);
  *ptr_out = ptr;
  *q_out = q;
  return MBD_OK;
nomem:
  mbd_free(ptr);
  mbd_free(first);
  return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
}

/* sum_j d(e)/dq_j qd_j over the coordinates e depends on: the time
 * derivative of e(q).  (A coordinate outside the list would add 0.) */
static mbd_node time_deriv(compiler *c, mbd_node e, qlist deps)
{
  mbd_node s = mbd_sym_const(c->g, 0.0);
  for (int k = 0; k < deps.n; k++) {
    int j = deps.q[k];
    s = mbd_sym_add(c->g, s, mbd_sym_mul(c->g, mbd_sym_diff(c->g, e, c->q[j]), c->qd[j]));
  }
  return s;
}

static int is_zero(const mbd_sym *g, mbd_node n)
{
  double v;
  return mbd_sym_is_const(g, n, &v) && v == 0.0;
}

/* The union of two ascending lists into buf (room for both). */
static qlist qlist_union(qlist a, qlist b, int *buf)
{
  int i = 0, j = 0, n = 0;
  while (i < a.n || j < b.n) {
    if (j == b.n || (i < a.n && a.q[i] < b.q[j])) buf[n++] = a.q[i++];
    else if (i == a.n || b.q[j] < a.q[i]) buf[n++] = b.q[j++];
    else {
      buf[n++] = a.q[i++];
      j++;
    }
  }
  return (qlist){buf, n};
}

/* One term m_k T_ki T_kj of M̄(i, j): mass coordinate k, positions pi and pj
 * of T_ki and T_kj in T's rows. */
typedef struct {
  int j, k, pi, pj;
} mbar_term;

static int cmp_term(const void *a, const void *b)
{
  const mbar_term *x = a, *y = b;
  if (x->j != y->j) return x->j < y->j ? -1 : 1;
  return (x->k > y->k) - (x->k < y->k);
}

/* M̄ = Tᵀ M T, lower triangle, from the sparse T (row k: columns tcol and
 * values tval at tptr[k] .. tptr[k+1]).  M̄(i, j) sums, over the mass
 * coordinates k in ascending order, the terms with T_ki and T_kj both non-zero
 * (a zero term would add 0): for each row i, the terms come from the k in
 * column i of T, and each such k contributes its columns j <= i.  The entries
 * are built row by row, columns and then k ascending (the order of the dense
 * triple loop, so the graph is the same), and then stored by column.  Work
 * and memory are the number of terms, sum_k (non-zeros of T's row k)^2, not
 * nq^2 * nx. */
static int assemble_mbar(compiler *c, const size_t *tptr, const int *tcol, const mbd_node *tval,
                         tmt *e)
{
  mbd_sym *g = c->g;
  int nq = c->m->nq, rc = MBD_OK;
  size_t nx = c->nx, nt = tptr[nx], cap_terms = 64, cap_ent = 2 * (size_t)nq + 16, nent = 0;
  size_t *kptr = mbd_calloc((size_t)nq + 2, sizeof *kptr);
  size_t *kpos = mbd_malloc((nt + 1) * sizeof *kpos);
  int *krow = mbd_malloc((nt + 1) * sizeof *krow);
  mbar_term *terms = mbd_malloc(cap_terms * sizeof *terms);
  int *ei = mbd_malloc(cap_ent * sizeof *ei), *ej = mbd_malloc(cap_ent * sizeof *ej);
  mbd_node *ev = mbd_malloc(cap_ent * sizeof *ev), zero = mbd_sym_const(g, 0.0);
  if (!kptr || !kpos || !krow || !terms || !ei || !ej || !ev) goto nomem;
  /* columns of T: the k (ascending) with T_ki != 0, and where T_ki is */
  for (size_t p = 0; p < nt; p++) kptr[tcol[p] + 2]++;
  for (int i = 0; i < nq; i++) kptr[i + 2] += kptr[i + 1];
  for (size_t k = 0; k < nx; k++)
    for (size_t p = tptr[k]; p < tptr[k + 1]; p++) {
      size_t at = kptr[tcol[p] + 1]++;
      krow[at] = (int)k;
      kpos[at] = p;
    }
  for (int i = 0; i < nq; i++) {
    size_t n = 0, a = 0;
    for (size_t r = kptr[i]; r < kptr[i + 1]; r++) {
      int k = krow[r];
      for (size_t p = tptr[k]; p < tptr[k + 1] && tcol[p] <= i; p++) {
        if (n == cap_terms) {
          mbar_term *nt2 = mbd_realloc(terms, 2 * cap_terms * sizeof *nt2);
          if (!nt2) goto nomem;
          terms = nt2;
          cap_terms *= 2;
        }
        terms[n++] = (mbar_term){tcol[p], k, (int)kpos[r], (int)p};
      }
    }
    qsort(terms, n, sizeof *terms, cmp_term);
    int diag = 0;
    while (a < n || !diag) {
      int j = a < n ? terms[a].j : i;
      mbd_node sum = zero;
      if (a == n || j > i) j = i;   /* no term on the diagonal: 0 */
      for (; a < n && terms[a].j == j; a++) {
        const mbar_term *t = &terms[a];
        sum = mbd_sym_add(g, sum, mbd_sym_mul(g, c->mx[t->k], mbd_sym_mul(g, tval[t->pi], tval[t->pj])));
      }
      if (j == i) diag = 1;
      if (nent == cap_ent) {
        size_t cap = 2 * cap_ent;
        int *ni = mbd_realloc(ei, cap * sizeof *ni);
        if (!ni) goto nomem;
        ei = ni;
        int *nj = mbd_realloc(ej, cap * sizeof *nj);
        if (!nj) goto nomem;
        ej = nj;
        mbd_node *nv = mbd_realloc(ev, cap * sizeof *nv);
        if (!nv) goto nomem;
        ev = nv;
        cap_ent = cap;
      }
      if (j == i || !is_zero(g, sum)) {   /* the stored pattern */
        ei[nent] = i;
        ej[nent] = j;
        ev[nent++] = sum;
      }
    }
  }
  if ((rc = cmp_graph_status(c))) goto done;
  /* by column; the rows come out ascending because the entries are by row */
  e->mbar_colptr = mbd_calloc((size_t)nq + 2, sizeof *e->mbar_colptr);
  e->mbar_rowidx = mbd_malloc((nent + 1) * sizeof *e->mbar_rowidx);
  e->mbar = mbd_malloc((nent + 1) * sizeof *e->mbar);
  if (!e->mbar_colptr || !e->mbar_rowidx || !e->mbar) goto nomem;
  for (size_t p = 0; p < nent; p++) e->mbar_colptr[ej[p] + 2]++;
  for (int j = 0; j < nq; j++) e->mbar_colptr[j + 2] += e->mbar_colptr[j + 1];
  for (size_t p = 0; p < nent; p++) {
    int at = e->mbar_colptr[ej[p] + 1]++;
    e->mbar_rowidx[at] = ei[p];
    e->mbar[at] = ev[p];
  }
  e->mbar_nnz = (int)nent;
  goto done;
nomem:
  rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
done:
  mbd_free(kptr);
  mbd_free(kpos);
  mbd_free(krow);
  mbd_free(terms);
  mbd_free(ei);
  mbd_free(ej);
  mbd_free(ev);
  return rc;
}

static int compile_tmt(compiler *c, const mbd_node *gc, tmt *e)
{
  mbd_model *m = c->m;
  mbd_sym *g = c->g;
  const mbd_spec *s = c->spec;
  int nq = m->nq, rc;
  size_t nx = c->nx, cap_t = 4 * nx + 16;
  size_t *bptr = NULL, *tptr = mbd_calloc(nx + 2, sizeof *tptr);
  int *bq = NULL, *tcol = mbd_malloc(cap_t * sizeof *tcol), *ubuf = NULL;
  mbd_node *tval = mbd_malloc(cap_t * sizeof *tval);
  mbd_node *h = mbd_calloc(nx + 1, sizeof *h), *xdot = mbd_calloc(nx + 1, sizeof *xdot);
  mbd_node grav, slope, gsx, gsy, zero = mbd_sym_const(g, 0.0);
#define BODY_Q(b) ((qlist){bq + bptr[b], (int)(bptr[(b) + 1] - bptr[b])})

  if (!tptr || !tcol || !tval || !h || !xdot) { rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory"); goto done; }
  if ((rc = body_coords(c, &bptr, &bq))) goto done;
  if (!(ubuf = mbd_malloc((2 * (size_t)nq + 1) * sizeof *ubuf))) {
    rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    goto done;
  }
  if ((rc = cmp_parse(c, s->gravity, &s->world_loc, "gravity", &grav)) ||
      (rc = cmp_parse(c, s->slope, &s->world_loc, "slope", &slope)))
    goto done;
  /* gravity in the slope frame: x downhill along the slope, y normal */
  gsx = mbd_sym_mul(g, grav, mbd_sym_unary(g, MBD_OP_SIN, slope));
  gsy = mbd_sym_neg(g, mbd_sym_mul(g, grav, mbd_sym_unary(g, MBD_OP_COS, slope)));

  /* T = dx/dq by rows, its non-zeros only; ẋ = T qd; h = d(T qd)/dq qd */
  for (size_t k = 0; k < nx; k++) {
    qlist dq = BODY_Q(c->x_body[k]);
    tptr[k + 1] = tptr[k];
    for (int a = 0; a < dq.n; a++) {
      mbd_node t = mbd_sym_diff(g, c->x[k], c->q[dq.q[a]]);
      if (t < 0 || is_zero(g, t)) continue;   /* errors: cmp_graph_status below */
      if (tptr[k + 1] == cap_t) {
        int *nc = mbd_realloc(tcol, 2 * cap_t * sizeof *nc);
        if (!nc) { rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory"); goto done; }
        tcol = nc;
        mbd_node *nv = mbd_realloc(tval, 2 * cap_t * sizeof *nv);
        if (!nv) { rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory"); goto done; }
        tval = nv;
        cap_t *= 2;
      }
      tcol[tptr[k + 1]] = dq.q[a];
      tval[tptr[k + 1]++] = t;
    }
    mbd_node sum = zero;
    for (size_t p = tptr[k]; p < tptr[k + 1]; p++)
      sum = mbd_sym_add(g, sum, mbd_sym_mul(g, tval[p], c->qd[tcol[p]]));
    xdot[k] = sum;
    h[k] = time_deriv(c, sum, dq);   /* convective acceleration */
  }
  if ((rc = cmp_graph_status(c))) goto done;
  /* M̄ = Tᵀ M T (lower triangle) */
  if ((rc = assemble_mbar(c, tptr, tcol, tval, e))) goto done;
  /* f̄ = Tᵀ (f − M h) */
  mbd_node kin = zero, pot = zero;
  for (int j = 0; j < nq; j++) e->fbar[j] = zero;
  for (size_t k = 0; k < nx; k++) {
    mbd_node fk = zero;
    if (c->x_kind[k] == 0) {
      fk = mbd_sym_mul(g, c->mx[k], gsx);
      pot = mbd_sym_sub(g, pot, mbd_sym_mul(g, fk, c->x[k]));
    } else if (c->x_kind[k] == 1) {
      fk = mbd_sym_mul(g, c->mx[k], gsy);
      pot = mbd_sym_sub(g, pot, mbd_sym_mul(g, fk, c->x[k]));
    }
    fk = mbd_sym_sub(g, fk, mbd_sym_mul(g, c->mx[k], h[k]));
    for (size_t p = tptr[k]; p < tptr[k + 1]; p++)
      e->fbar[tcol[p]] = mbd_sym_add(g, e->fbar[tcol[p]], mbd_sym_mul(g, tval[p], fk));
    kin = mbd_sym_add(g, kin, mbd_sym_mul(g, mbd_sym_mul(g, mbd_sym_const(g, 0.5), c->mx[k]),
                                         mbd_sym_mul(g, xdot[k], xdot[k])));
  }
  /* force elements: generalised forces by virtual power */
  for (size_t i = 0; i < s->n_forces; i++) {
    const mbd_spec_force *sf = &s->forces[i];
    int b2 = cmp_find_body(s, sf->body2), b1 = cmp_find_body(s, sf->body1);
    if (b2 < 0)
      { rc = cmp_loc_err(c, MBD_ENAME, &sf->loc, "no body named '%s'", sf->body2 ? sf->body2 : ""); goto done; }
    if (sf->body1 && b1 < 0)
      { rc = cmp_loc_err(c, MBD_ENAME, &sf->loc, "no body named '%s'", sf->body1); goto done; }
    mbd_node angle = c->th[b2], tau;
    qlist dq = BODY_Q(b2);
    if (b1 >= 0) {
      angle = mbd_sym_sub(g, angle, c->th[b1]);
      dq = qlist_union(dq, BODY_Q(b1), ubuf);
    }
    if (sf->kind == MBD_FORCE_SPRING) {
      mbd_node k, d = zero, rest = zero;
      if ((rc = cmp_parse(c, sf->stiffness, &sf->loc, "stiffness", &k))) goto done;
      if (sf->damping && (rc = cmp_parse(c, sf->damping, &sf->loc, "damping", &d))) goto done;
      if (sf->rest && (rc = cmp_parse(c, sf->rest, &sf->loc, "rest", &rest))) goto done;
      mbd_node dev = mbd_sym_sub(g, angle, rest);
      tau = mbd_sym_neg(g, mbd_sym_add(g, mbd_sym_mul(g, k, dev),
                                       mbd_sym_mul(g, d, time_deriv(c, angle, dq))));
      pot = mbd_sym_add(g, pot, mbd_sym_mul(g, mbd_sym_mul(g, mbd_sym_const(g, 0.5), k),
                                            mbd_sym_mul(g, dev, dev)));
    } else {
      if ((rc = cmp_parse(c, sf->value, &sf->loc, "value", &tau))) goto done;
    }
    for (int a = 0; a < dq.n; a++) {
      int j = dq.q[a];
      e->fbar[j] = mbd_sym_add(g, e->fbar[j], mbd_sym_mul(g, tau, mbd_sym_diff(g, angle, c->q[j])));
    }
  }
  e->kin = kin;
  e->pot = pot;
  /* constraints: D = dg/dq, D2 = d(D qd)/dq qd */
  for (int i = 0; i < m->ncomp; i++) {
    qlist dq = c->gc_body[i] >= 0 ? BODY_Q(c->gc_body[i]) : (qlist){&c->gc_q[i], 1};
    mbd_node dqd = zero;
    if (tmt_dense_reference) dq = (qlist){bq + bptr[0], nq};
    for (int j = 0; j < nq; j++) e->D[i * nq + j] = zero;
    for (int a = 0; a < dq.n; a++) e->D[i * nq + dq.q[a]] = mbd_sym_diff(g, gc[i], c->q[dq.q[a]]);
    for (int a = 0; a < dq.n; a++)
      dqd = mbd_sym_add(g, dqd, mbd_sym_mul(g, e->D[i * nq + dq.q[a]], c->qd[dq.q[a]]));
    e->D2[i] = time_deriv(c, dqd, dq);
  }
  rc = cmp_graph_status(c);
done:
#undef BODY_Q
  mbd_free(bptr);
  mbd_free(bq);
  mbd_free(ubuf);
  mbd_free(tptr);
  mbd_free(tcol);
  mbd_free(tval);
  mbd_free(h);
  mbd_free(xdot);
  return rc;
}

/* ------------------------------------------- guards, fails, section, init */

static int compile_events(compiler *c, mbd_node **guards, mbd_node **fails)
{
  const mbd_spec *s = c->spec;
  mbd_model *m = c->m;
  int rc, ng = 0;
  *guards = mbd_calloc(s->n_guards + 1, sizeof(mbd_node));
  *fails = mbd_calloc(s->n_fails + 1, sizeof(mbd_node));
  m->fail_names = mbd_calloc(s->n_fails + 1, sizeof(char *));
  if (!*guards || !*fails || !m->fail_names) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  long dup = cmp_first_duplicate(s->fails, s->n_fails, sizeof *s->fails, offsetof(mbd_spec_fail, name));
  if (dup == -2) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  c->allow_state = 1;
  for (size_t i = 0; i < s->n_guards; i++) {
    const mbd_spec_guard *sg = &s->guards[i];
    int ci = mbd_model_find_contact(m, sg->contact);
    mbd_node w;
    if (ci < 0) return cmp_loc_err(c, MBD_ENAME, &sg->loc, "guard on unknown contact '%s'", sg->contact ? sg->contact : "");
    if ((rc = cmp_parse(c, sg->when, &sg->loc, "when", &w))) return rc;
    if (m->contacts[ci].guard >= 0) {   /* several guards on one contact: all must hold */
      int k = m->contacts[ci].guard;
      (*guards)[k] = mbd_sym_binary(c->g, MBD_OP_AND, (*guards)[k], w);
    } else {
      m->contacts[ci].guard = ng;
      (*guards)[ng++] = w;
    }
  }
  m->n_guards = ng;
  for (size_t i = 0; i < s->n_fails; i++) {
    const mbd_spec_fail *sf = &s->fails[i];
    if ((long)i == dup)
      return cmp_loc_err(c, MBD_ENAME, &sf->loc, "duplicate fail name '%s'", sf->name);
    if ((rc = cmp_parse(c, sf->when, &sf->loc, "when", &(*fails)[i]))) return rc;
    m->fail_names[i] = mbd_strdup(sf->name);
    m->n_fails = (int)i + 1;   /* so that mbd_model_free releases what is copied */
    if (!m->fail_names[i]) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  }
  m->n_fails = (int)s->n_fails;
  return cmp_graph_status(c);
}

/* The section's guess: expressions of parameters, separated by commas at
 * parenthesis depth 0, one per independent variable. */
static int parse_guess(compiler *c, const char *text, const mbd_loc *loc)
{
  mbd_section *sec = &c->m->section;
  const char *p = text, *start = text;
  int depth = 0, k = 0, rc;
  char buf[1024];
  sec->guess = mbd_calloc((size_t)sec->n_indep + 1, sizeof(double));
  if (!sec->guess) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  c->allow_state = 0;
  for (;; p++) {
    if (*p == '(') depth++;
    else if (*p == ')') depth--;
    if (*p == '\0' || (*p == ',' && depth == 0)) {
      size_t len = (size_t)(p - start);
      mbd_node e;
      double v;
      if (k >= sec->n_indep)
        return cmp_loc_err(c, MBD_ESCHEMA, loc, "guess=\"%s\": more values than the %d independent variables",
                       text, sec->n_indep);
      if (len >= sizeof buf) return cmp_loc_err(c, MBD_ELIMIT, loc, "guess: value too long");
      memcpy(buf, start, len);
      buf[len] = '\0';
      if ((rc = cmp_parse(c, buf, loc, "guess", &e)) || (rc = cmp_eval_default(c, e, &v))) return rc;
      if (!isfinite(v)) return cmp_loc_err(c, MBD_EMODEL, loc, "guess: value %d is not finite", k + 1);
      sec->guess[k++] = v;
      if (*p == '\0') break;
      start = p + 1;
    }
  }
  if (k != sec->n_indep)
    return cmp_loc_err(c, MBD_ESCHEMA, loc, "guess=\"%s\": %d values for %d independent variables", text, k,
                   sec->n_indep);
  sec->has_guess = 1;
  return MBD_OK;
}

static int compile_section(compiler *c)
{
  const mbd_spec *s = c->spec;
  mbd_model *m = c->m;
  mbd_section *sec = &m->section;
  const mbd_spec_section *ss = &s->section;
  sec->swap_q = mbd_calloc((size_t)m->nq + 1, sizeof(int));
  sec->swap_c = mbd_calloc((size_t)m->nc + 1, sizeof(int));
  if (!sec->swap_q || !sec->swap_c) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  for (int i = 0; i < m->nq; i++) sec->swap_q[i] = i;
  for (int i = 0; i < m->nc; i++) sec->swap_c[i] = i;
  if (!s->has_section) return MBD_OK;
  sec->present = 1;
  sec->after = mbd_model_find_contact(m, ss->after);
  if (sec->after < 0)
    return cmp_loc_err(c, MBD_ENAME, &ss->loc, "section after unknown contact '%s'", ss->after ? ss->after : "");
  sec->indep = mbd_calloc(ss->n_independent + 1, sizeof(int));
  if (!sec->indep) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  for (size_t i = 0; i < ss->n_independent; i++) {
    int k = mbd_model_find_state(m, ss->independent[i]);
    if (k < 0)
      return cmp_loc_err(c, MBD_ENAME, &ss->loc, "independent variable '%s' is not a coordinate or rate",
                     ss->independent[i]);
    for (int j = 0; j < sec->n_indep; j++)
      if (sec->indep[j] == k)
        return cmp_loc_err(c, MBD_ENAME, &ss->loc, "independent variable '%s' listed twice", ss->independent[i]);
    sec->indep[sec->n_indep++] = k;
  }
  if (ss->guess) {
    int rc = parse_guess(c, ss->guess, &ss->loc);
    if (rc) return rc;
  }
  for (size_t i = 0; i < ss->n_swaps; i++) {
    const mbd_spec_swap *sw = &ss->swaps[i];
    int qa = mbd_model_find_q(m, sw->a), qb = mbd_model_find_q(m, sw->b);
    int ca = mbd_model_find_contact(m, sw->a), cb = mbd_model_find_contact(m, sw->b);
    if (qa >= 0 && qb >= 0) {
      if (sec->swap_q[qa] != qa || sec->swap_q[qb] != qb)
        return cmp_loc_err(c, MBD_ENAME, &sw->loc, "coordinate swapped twice");
      sec->swap_q[qa] = qb;
      sec->swap_q[qb] = qa;
    } else if (ca >= 0 && cb >= 0) {
      if (sec->swap_c[ca] != ca || sec->swap_c[cb] != cb)
        return cmp_loc_err(c, MBD_ENAME, &sw->loc, "contact swapped twice");
      if (m->contacts[ca].kind != m->contacts[cb].kind)
        return cmp_loc_err(c, MBD_EMODEL, &sw->loc, "cannot swap contacts of different kinds");
      sec->swap_c[ca] = cb;
      sec->swap_c[cb] = ca;
    } else if ((qa < 0 && ca < 0) || (qb < 0 && cb < 0)) {
      const char *u = qa < 0 && ca < 0 ? sw->a : sw->b;
      return cmp_loc_err(c, MBD_ENAME, &sw->loc, "swap: unknown name '%s' (not a coordinate or contact)",
                     u ? u : "");
    } else {
      return cmp_loc_err(c, MBD_ENAME, &sw->loc,
                     "swap '%s' '%s': both must name coordinates or both contacts",
                     sw->a ? sw->a : "", sw->b ? sw->b : "");
    }
  }
  return MBD_OK;
}

static int compile_initial(compiler *c, mbd_node *init_out)
{
  const mbd_spec *s = c->spec;
  mbd_model *m = c->m;
  const mbd_spec_initial *si = &s->initial;
  int nq = m->nq, rc;
  m->init_active = mbd_calloc((size_t)m->nc + 1, 1);
  m->init_touching = mbd_calloc((size_t)m->nc + 1, 1);
  m->init_has_value = mbd_calloc((size_t)nq + 1, 1);
  m->init_has_rate = mbd_calloc((size_t)nq + 1, 1);
  if (!m->init_active || !m->init_touching || !m->init_has_value || !m->init_has_rate)
    return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  for (int i = 0; i < nq; i++) {
    init_out[i] = c->q[i];
    init_out[nq + i] = c->qd[i];
  }
  if (!s->has_initial) return MBD_OK;
  c->allow_state = 1;
  for (size_t i = 0; i < si->n_active; i++) {
    int k = mbd_model_find_contact(m, si->active[i]);
    if (k < 0) return cmp_loc_err(c, MBD_ENAME, &si->loc, "active: unknown contact '%s'", si->active[i]);
    m->init_active[k] = 1;
  }
  for (size_t i = 0; i < si->n_touching; i++) {
    int k = mbd_model_find_contact(m, si->touching[i]);
    if (k < 0) return cmp_loc_err(c, MBD_ENAME, &si->loc, "touching: unknown contact '%s'", si->touching[i]);
    if (m->init_active[k])
      return cmp_loc_err(c, MBD_EMODEL, &si->loc, "contact '%s' is both active and touching", si->touching[i]);
    m->init_touching[k] = 1;
  }
  for (size_t i = 0; i < si->n_coords; i++) {
    const mbd_spec_init_coord *ic = &si->coords[i];
    int k = mbd_model_find_q(m, ic->name);
    if (k < 0) return cmp_loc_err(c, MBD_ENAME, &ic->loc, "unknown coordinate '%s'", ic->name ? ic->name : "");
    if (m->init_has_value[k] || m->init_has_rate[k])
      return cmp_loc_err(c, MBD_ENAME, &ic->loc, "coordinate '%s' given twice", ic->name);
    if (ic->value) {
      if ((rc = cmp_parse(c, ic->value, &ic->loc, "value", &init_out[k]))) return rc;
      if (mbd_sym_depends(c->g, init_out[k], c->q[k]))
        return cmp_loc_err(c, MBD_ENAME, &ic->loc, "initial value of '%s' refers to itself", ic->name);
      m->init_has_value[k] = 1;
    }
    if (ic->rate) {
      if ((rc = cmp_parse(c, ic->rate, &ic->loc, "rate", &init_out[nq + k]))) return rc;
      if (mbd_sym_depends(c->g, init_out[nq + k], c->qd[k]))
        return cmp_loc_err(c, MBD_ENAME, &ic->loc, "initial rate of '%s' refers to itself", ic->name);
      m->init_has_rate[k] = 1;
    }
  }
  return cmp_graph_status(c);
}

/* -------------------------------------------------------------- driver */

static mbd_tape *make_tape(compiler *c, size_t n_out, const mbd_node *out, const mbd_node *in)
{
  mbd_err e;
  mbd_tape *t = mbd_tape_compile(c->g, (size_t)c->m->nin, in, n_out, out, &e);
  if (!t) mbd_err_set(c->err, e.code, "%s: %s", c->spec->file ? c->spec->file : "model", e.msg);
  return t;
}

static double now_seconds(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int check_mass_matrix(compiler *c);

/* A singular M̄ that the contacts active in <initial> make regular is solved
 * densely by the engine (nq^2 memory, nq^3 work per step), and checked
 * densely here: above this many coordinates a singular M̄ is refused. */
#define MBD_MASS_SINGULAR_MAX_NQ 2048

mbd_model *mbd_compile(const mbd_spec *spec, mbd_err *err)
{
  compiler cc, *c = &cc;
  mbd_model *m;
  int rc = MBD_OK, nq = 0;
  mbd_node *gc = NULL, *guards = NULL, *fails = NULL, *in = NULL, *out = NULL, *init = NULL;
  tmt e = {0};
  double t0 = now_seconds();
  char buf[MBD_SYM_MAX_NAME + 8];

  memset(c, 0, sizeof *c);
  mbd_err_clear(err);
  if (!spec) {
    mbd_err_set(err, MBD_EINVAL, "no model spec");
    return NULL;
  }
  c->spec = spec;
  c->err = err;
  m = c->m = mbd_calloc(1, sizeof *m);
  c->g = mbd_sym_alloc();
  if (!m || !c->g) {
    mbd_err_set(err, MBD_ENOMEM, "out of memory");
    goto fail;
  }
  m->name = mbd_strdup(spec->name ? spec->name : "model");
  m->file = mbd_strdup(spec->file ? spec->file : "model");
  if (!m->name || !m->file) { rc = mbd_err_set(err, MBD_ENOMEM, "out of memory"); goto fail; }

  for (size_t b = 0; b < spec->n_bodies; b++) nq += (int)spec->bodies[b].n_joints;
  m->nq = nq;
  {
    size_t cap = spec->n_params + (size_t)nq * 2 + 1;
    c->names = mbd_calloc(cap, sizeof *c->names);
    for (c->name_cap = 16; c->name_cap < 2 * cap; c->name_cap *= 2)
      ;
    c->name_tab = mbd_malloc(c->name_cap * sizeof *c->name_tab);
    if (c->name_tab) memset(c->name_tab, 0xff, c->name_cap * sizeof *c->name_tab);
    else c->name_cap = 0;
  }
  c->q = mbd_calloc((size_t)nq + 1, sizeof(mbd_node));
  c->qd = mbd_calloc((size_t)nq + 1, sizeof(mbd_node));
  c->anchor = mbd_calloc(spec->n_contacts + 1, sizeof(mbd_node));
  m->q_names = mbd_calloc((size_t)nq + 1, sizeof(char *));
  if (!c->names || !c->name_tab || !c->q || !c->qd || !c->anchor || !m->q_names) {
    rc = mbd_err_set(err, MBD_ENOMEM, "out of memory");
    goto fail;
  }
  if ((rc = cmp_compile_params(c))) goto fail;

  /* generalised coordinates: one per joint, named by the joint */
  {
    int iq = 0;
    for (size_t b = 0; b < spec->n_bodies; b++)
      for (size_t k = 0; k < spec->bodies[b].n_joints; k++, iq++) {
        const mbd_spec_joint *sj = &spec->bodies[b].joints[k];
        size_t len = sj->name ? strlen(sj->name) : 0;
        if (len == 0 || len > MBD_SYM_MAX_NAME) {
          rc = cmp_loc_err(c, MBD_ESCHEMA, &sj->loc, "joint name missing or too long");
          goto fail;
        }
        if (strchr(sj->name, '\'')) {
          rc = cmp_loc_err(c, MBD_ESCHEMA, &sj->loc, "joint name '%s' may not contain a prime", sj->name);
          goto fail;
        }
        if ((rc = cmp_add_name(c, sj->name, NAME_COORD, iq, &sj->loc))) goto fail;
        snprintf(buf, sizeof buf, "%s'", sj->name);
        m->q_names[iq] = mbd_strdup(sj->name);
        if (!m->q_names[iq]) { rc = mbd_err_set(err, MBD_ENOMEM, "out of memory"); goto fail; }
        c->q[iq] = mbd_sym_var(c->g, sj->name);
        c->qd[iq] = mbd_sym_var(c->g, buf);
      }
    /* rate names "q'" share the coordinate's entry with kind RATE */
    for (int i = 0; i < nq; i++) {
      const char *rn = mbd_sym_var_name(c->g, mbd_sym_var_index(c->g, c->qd[i]));
      const name_entry *dup = rn ? cmp_find_name(c, rn) : NULL;
      if (dup && dup->kind == NAME_PARAM) {   /* a parameter named "q'" would shadow the rate */
        rc = cmp_loc_err(c, MBD_ENAME, &spec->params[dup->index].loc,
                     "duplicate name '%s' (the rate of coordinate '%s')", rn, m->q_names[i]);
        goto fail;
      }
      cmp_name_insert(c, rn, NAME_RATE, i);
    }
  }
  for (size_t i = 0; i < spec->n_contacts; i++) {
    snprintf(buf, sizeof buf, "@anchor%zu", i);   /* not a parsable name */
    c->anchor[i] = mbd_sym_var(c->g, buf);
  }
  if ((rc = cmp_graph_status(c))) goto fail;

  m->nc = (int)spec->n_contacts;
  m->nin = 2 * nq + m->np + m->nc;
  if ((rc = cmp_compile_bodies(c))) goto fail;
  if ((rc = cmp_compile_contacts(c, &gc))) goto fail;
  /* D is stored dense (ncomp × nq outputs of the dynamics tape): refuse
   * what the tape would refuse before building and allocating it */
  if ((size_t)m->ncomp * (size_t)nq > (size_t)MBD_TAPE_MAX_INSTR) {
    rc = mbd_err_set(err, MBD_ELIMIT,
                     "%s: %d constraint components x %d coordinates = %zu constraint Jacobian entries, "
                     "more than a tape's %d outputs",
                     spec->file ? spec->file : "model", m->ncomp, nq, (size_t)m->ncomp * (size_t)nq,
                     MBD_TAPE_MAX_INSTR);
    goto fail;
  }

  e.fbar = mbd_calloc((size_t)nq + 1, sizeof(mbd_node));
  e.D = mbd_calloc((size_t)m->ncomp * nq + 1, sizeof(mbd_node));
  e.D2 = mbd_calloc((size_t)m->ncomp + 1, sizeof(mbd_node));
  if (!e.fbar || !e.D || !e.D2) { rc = mbd_err_set(err, MBD_ENOMEM, "out of memory"); goto fail; }
  if ((rc = compile_tmt(c, gc, &e))) goto fail;
  if ((rc = compile_events(c, &guards, &fails))) goto fail;
  if ((rc = compile_section(c))) goto fail;
  init = mbd_calloc(2 * (size_t)nq + 1, sizeof(mbd_node));
  if (!init) { rc = mbd_err_set(err, MBD_ENOMEM, "out of memory"); goto fail; }
  if ((rc = compile_initial(c, init))) goto fail;

  /* M̄ pattern: structurally non-zero lower entries, CSC (from compile_tmt) */
  m->mbar_colptr = e.mbar_colptr;
  m->mbar_rowidx = e.mbar_rowidx;
  m->mbar_nnz = e.mbar_nnz;
  e.mbar_colptr = e.mbar_rowidx = NULL;

  /* tape inputs: [q | qd | p | anchor] */
  in = mbd_calloc((size_t)m->nin + 1, sizeof(mbd_node));
  {
    size_t nout = (size_t)m->mbar_nnz + nq + (size_t)m->ncomp * (nq + 2) + 2 + m->n_guards + m->n_fails;
    size_t ndraw = 3 * (size_t)m->nbody + 3 * (size_t)m->nc + 2 * c->ndm;
    if (ndraw > nout) nout = ndraw;
    out = mbd_calloc(nout + 1, sizeof(mbd_node));
  }
  if (!in || !out) { rc = mbd_err_set(err, MBD_ENOMEM, "out of memory"); goto fail; }
  for (int i = 0; i < nq; i++) {
    in[i] = c->q[i];
    in[nq + i] = c->qd[i];
  }
  for (int i = 0; i < m->np; i++) in[2 * nq + i] = c->pvar[i];
  for (int i = 0; i < m->nc; i++) in[2 * nq + m->np + i] = c->anchor[i];

  {
    int n = 0, ncomp = m->ncomp;
    m->dyn.mbar = n;
    for (int j = 0; j < nq; j++)
      for (int k = m->mbar_colptr[j]; k < m->mbar_colptr[j + 1]; k++)
        out[n++] = e.mbar[k];
    m->dyn.fbar = n;
    for (int j = 0; j < nq; j++) out[n++] = e.fbar[j];
    m->dyn.g = n;
    for (int i = 0; i < ncomp; i++) out[n++] = gc[i];
    m->dyn.D = n;
    for (int i = 0; i < ncomp * nq; i++) out[n++] = e.D[i];
    m->dyn.D2 = n;
    for (int i = 0; i < ncomp; i++) out[n++] = e.D2[i];
    m->dyn.n = n;
    if (mbd_sym_size(c->g, (size_t)n, out, &m->nodes_dag, &m->nodes_tree) != MBD_OK) {
      rc = mbd_err_set(err, MBD_ENOMEM, "out of memory");
      goto fail;
    }
    if (!(m->tape_dyn = make_tape(c, (size_t)n, out, in))) { rc = err ? err->code : MBD_ENOMEM; goto fail; }
    /* positions only: g and D, laid out contiguously at dyn.g */
    if (!(m->tape_pos = make_tape(c, (size_t)ncomp * (nq + 1), out + m->dyn.g, in))) {
      rc = err ? err->code : MBD_ENOMEM;
      goto fail;
    }
    n = 0;
    m->aux.kinetic = n;
    out[n++] = e.kin;
    m->aux.potential = n;
    out[n++] = e.pot;
    m->aux.guards = n;
    for (int i = 0; i < m->n_guards; i++) out[n++] = guards[i];
    m->aux.fails = n;
    for (int i = 0; i < m->n_fails; i++) out[n++] = fails[i];
    m->aux.n = n;
    if (!(m->tape_aux = make_tape(c, (size_t)n, out, in))) { rc = err ? err->code : MBD_ENOMEM; goto fail; }
    if (!(m->tape_fail = make_tape(c, (size_t)m->n_fails, out + m->aux.fails, in))) {
      rc = err ? err->code : MBD_ENOMEM;
      goto fail;
    }
    if (!(m->tape_init = make_tape(c, 2 * (size_t)nq, init, in))) { rc = err ? err->code : MBD_ENOMEM; goto fail; }
    /* drawing: body frames, contact circles, masses */
    n = 0;
    for (int b = 0; b < m->nbody; b++) {
      out[n++] = c->ox[b];
      out[n++] = c->oy[b];
      out[n++] = c->th[b];
    }
    m->draw_contacts = n;
    for (int k = 0; k < 3 * m->nc; k++) out[n++] = c->dc[k];
    m->draw_masses = n;
    for (size_t k = 0; k < 2 * c->ndm; k++) out[n++] = c->dm[k];
    m->n_draw = n;
    m->n_masses = (int)c->ndm;
    m->mass_body = mbd_calloc(c->ndm + 1, sizeof(int));
    m->mass_value = mbd_calloc(c->ndm + 1, sizeof(double));
    if (!m->mass_body || !m->mass_value) { rc = mbd_err_set(err, MBD_ENOMEM, "out of memory"); goto fail; }
    for (size_t k = 0; k < c->ndm; k++) {
      m->mass_body[k] = c->dm_body[k];
      m->mass_value[k] = c->dm_mass[k];
    }
    if (!(m->tape_draw = make_tape(c, (size_t)n, out, in))) { rc = err ? err->code : MBD_ENOMEM; goto fail; }
  }
  m->nx = (int)c->nx;
  m->graph_nodes = mbd_sym_node_count(c->g);
  m->tape_dyn_instr = mbd_tape_n_instr(m->tape_dyn);
  if ((rc = check_mass_matrix(c))) goto fail;
  m->gen_seconds = now_seconds() - t0;
  goto cleanup;

fail:
  if (rc == MBD_OK) rc = err && err->code ? err->code : MBD_ENOMEM;
  if (err && err->code == MBD_OK) mbd_err_set(err, rc, "%s", mbd_strerror(rc));
  mbd_model_free(m);
  m = NULL;
cleanup:
  mbd_free(gc);
  mbd_free(guards);
  mbd_free(fails);
  mbd_free(in);
  mbd_free(out);
  mbd_free(init);
  mbd_free(e.mbar);
  mbd_free(e.mbar_colptr);
  mbd_free(e.mbar_rowidx);
  mbd_free(e.fbar);
  mbd_free(e.D);
  mbd_free(e.D2);
  mbd_free(c->param_expr);
  mbd_free(c->param_value);
  mbd_free(c->param_leaf);
  mbd_free(c->defvals);
  mbd_free(c->q);
  mbd_free(c->qd);
  mbd_free(c->anchor);
  mbd_free(c->pvar);
  mbd_free(c->names);
  mbd_free(c->name_tab);
  mbd_free(c->ox);
  mbd_free(c->oy);
  mbd_free(c->th);
  mbd_free(c->x);
  mbd_free(c->mx);
  mbd_free(c->x_kind);
  mbd_free(c->x_body);
  mbd_free(c->gc_body);
  mbd_free(c->gc_q);
  mbd_free(c->dm);
  mbd_free(c->dm_body);
  mbd_free(c->dm_mass);
  mbd_free(c->dc);
  mbd_sym_free(c->g);
  return m;
}

/* The location of the joint that defines coordinate iq (NULL if none). */
static const mbd_loc *coord_loc(const compiler *c, int iq)
{
  const mbd_spec *s = c->spec;
  for (size_t b = 0; b < s->n_bodies; b++) {
    if ((size_t)iq < s->bodies[b].n_joints) return &s->bodies[b].joints[iq].loc;
    iq -= (int)s->bodies[b].n_joints;
  }
  return NULL;
}

/* M̄ must be positive definite, or at least M̄ + DᵀD over the contacts
 * active in <initial> (their constraints fix what has no inertia: a
 * point-mass hub's angle, a massless link; then m->mass_singular; a later
 * active set that leaves it free is a run-time error).  Checked at the
 * default parameters and a generic (high-entropy) configuration; the error
 * names the first coordinate without inertia and the file, line and joint
 * element that define it. */
/* A coordinate whose inertia independent of the coordinates before it is
 * below this fraction of its diagonal entry has none (what is left is
 * rounding: two hinges in series on one body give a pivot of +-1e-17). */
#define MASS_RTOL 1e-10

static int check_mass_matrix(compiler *c)
{
  mbd_model *m = c->m;
  int nq = m->nq, bad;
  double *in = mbd_calloc((size_t)m->nin + 1, sizeof *in);
  double *out = mbd_calloc((size_t)m->dyn.n + 1, sizeof *out);
  double *work = mbd_calloc(mbd_tape_work_size(m->tape_dyn) + 1, sizeof *work);
  double *A = NULL, *A0 = NULL;
  int *rows = mbd_calloc((size_t)m->ncomp + 1, sizeof *rows);
  int rc = MBD_OK;
  if (!in || !out || !work || !rows) {
    rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    goto done;
  }
  for (int i = 0; i < nq; i++) in[i] = 0.1 + 0.0137 * (i + 1);   /* generic pose */
  for (int i = 0; i < m->np; i++) in[2 * nq + i] = m->p_default[i];
  mbd_tape_eval(m->tape_dyn, in, out, work);
  for (int j = 0; j < nq; j++)
    for (int k = m->mbar_colptr[j]; k < m->mbar_colptr[j + 1]; k++)
      if (!isfinite(out[m->dyn.mbar + k])) {
        rc = cmp_loc_err(c, MBD_ENONFINITE, coord_loc(c, j), "the mass matrix is not finite (coordinate '%s')",
                     m->q_names[j]);
        goto done;
      }
  /* A sparse M̄ (where the engine factorises with CHOLMOD too) is checked
   * sparsely: a dense copy and factorisation cost nq^2 memory and nq^3 time
   * (minutes at a few thousand coordinates).  Only a singular one goes on to
   * the dense check below, which names the coordinate as it always has. */
  if (mbd_la_choose(nq, m->mbar_nnz) == MBD_LA_CHOLMOD) {
    mbd_err e;
    mbd_la *la = mbd_la_alloc(MBD_LA_CHOLMOD, nq, m->mbar_colptr, m->mbar_rowidx, &e);
    int frc, col;
    if (!la) {
      rc = mbd_err_set(c->err, e.code, "%s", e.msg);
      goto done;
    }
    frc = mbd_la_factor(la, out + m->dyn.mbar, &e);
    col = mbd_la_failed_column(la);
    mbd_la_free(la);
    if (frc == MBD_OK) goto done;
    if (frc != MBD_ESINGULAR) {
      rc = mbd_err_set(c->err, frc, "%s", e.msg);
      goto done;
    }
    if (nq > MBD_MASS_SINGULAR_MAX_NQ) {
      if (col < 0 || col >= nq) col = 0;
      rc = cmp_loc_err(c, MBD_ESINGULAR, coord_loc(c, col),
                   "the mass matrix is singular: coordinate '%s' has no inertia (give the bodies it "
                   "moves a positive mass or moment of inertia; with more than %d coordinates a mass "
                   "matrix made regular only by the contacts is not supported)",
                   m->q_names[col], MBD_MASS_SINGULAR_MAX_NQ);
      goto done;
    }
  }
  A = mbd_calloc((size_t)nq * nq + 1, sizeof *A);
  A0 = mbd_calloc((size_t)nq * nq + 1, sizeof *A0);
  if (!A || !A0) {
    rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    goto done;
  }
  for (int j = 0; j < nq; j++)
    for (int k = m->mbar_colptr[j]; k < m->mbar_colptr[j + 1]; k++)
      A[m->mbar_rowidx[k] + j * nq] = out[m->dyn.mbar + k];
  memcpy(A0, A, (size_t)nq * nq * sizeof *A);
  bad = mbd_dense_chol_rel(nq, A, nq, MASS_RTOL);
  if (!bad) goto done;
  /* Singular M̄: do the constraints of all contacts fix the massless
   * directions?  (Scaled as the engine does: s = max diag M̄ / max |D_i|².) */
  {
    const double *D = out + m->dyn.D;
    double dmax = 0.0, dn = 0.0, s;
    int bad2;
    for (int j = 0; j < nq; j++) dmax = fmax(dmax, A0[j + j * nq]);
    int n = 0;
    for (int k = 0; k < m->nc; k++)
      if (m->init_active[k])
        for (int j = 0; j < m->contacts[k].ncomp; j++) rows[n++] = m->contacts[k].comp0 + j;
    for (int i = 0; i < n; i++) dn = fmax(dn, mbd_dense_norm2(nq, D + (size_t)rows[i] * nq));
    s = dn > 0.0 ? (dmax > 0.0 ? dmax : 1.0) / (dn * dn) : 0.0;
    for (int i = 0; i < n; i++) {
      const double *Di = D + (size_t)rows[i] * nq;
      for (int b = 0; b < nq; b++)
        for (int a = b; a < nq; a++) A0[a + b * nq] += s * Di[a] * Di[b];
    }
    bad2 = s > 0.0 && isfinite(s) ? mbd_dense_chol_rel(nq, A0, nq, MASS_RTOL) : bad;
    if (!bad2) {
      m->mass_singular = 1;
      m->mass_free = bad - 1;
      goto done;
    }
    /* the coordinate that is really free: the one that moves most along the
     * null direction of M̄ + s DᵀD (of M̄ without active contacts), not the
     * first without inertia (the active contacts may fix that one) */
    int q_free = mbd_dense_chol_null(nq, s > 0.0 && isfinite(s) ? A0 : A, nq, bad2, in);
    char names[256];
    size_t k = 0;
    names[0] = '\0';
    for (int j = 0; j < m->nc && k + 1 < sizeof names; j++)
      if (m->init_active[j]) {
        int w = snprintf(names + k, sizeof names - k, "%s'%s'", k ? ", " : "", m->contacts[j].name);
        if (w < 0) break;
        k += (size_t)w;
      }
    rc = cmp_loc_err(c, MBD_ESINGULAR, coord_loc(c, q_free),
                 "the mass matrix is singular: coordinate '%s' has no inertia and %s%s%s fix it "
                 "(give the bodies it moves a positive mass or moment of inertia, and no two joints "
                 "that move them alike, e.g. two hinges in series on one body)",
                 m->q_names[q_free], n ? "the contacts active in <initial> (" : "no contact is active in <initial> to",
                 n ? names : "", n ? ") do not" : "");
    goto done;
  }
done:
  mbd_free(in);
  mbd_free(out);
  mbd_free(work);
  mbd_free(A);
  mbd_free(A0);
  mbd_free(rows);
  return rc;
}

static void free_strv(char **v, int n)
{
  if (!v) return;
  for (int i = 0; i < n; i++) mbd_free(v[i]);
  mbd_free(v);
}

void mbd_model_free(mbd_model *m)
{
  if (!m) return;
  mbd_free(m->name);
  mbd_free(m->file);
  free_strv(m->q_names, m->nq);
  free_strv(m->p_names, m->np);
  free_strv(m->p_units, m->np);
  free_strv(m->p_desc, m->np);
  mbd_free(m->p_default);
  if (m->contacts)
    for (int i = 0; i < m->nc; i++) mbd_free(m->contacts[i].name);
  mbd_free(m->contacts);
  if (m->bodies)
    for (int i = 0; i < m->nbody; i++) mbd_free(m->bodies[i].name);
  mbd_free(m->bodies);
  free_strv(m->fail_names, m->n_fails);
  mbd_free(m->section.indep);
  mbd_free(m->section.swap_q);
  mbd_free(m->section.swap_c);
  mbd_free(m->init_active);
  mbd_free(m->init_touching);
  mbd_free(m->init_has_value);
  mbd_free(m->init_has_rate);
  mbd_free(m->mbar_colptr);
  mbd_free(m->mbar_rowidx);
  mbd_tape_free(m->tape_dyn);
  mbd_tape_free(m->tape_pos);
  mbd_tape_free(m->tape_aux);
  mbd_tape_free(m->tape_fail);
  mbd_tape_free(m->tape_init);
  mbd_tape_free(m->tape_draw);
  mbd_free(m->mass_body);
  mbd_free(m->mass_value);
  mbd_free(m->section.guess);
  mbd_free(m);
}

/* a --set value may name the model's parameters only */
static int set_resolve(void *ctx, mbd_sym *g, const char *name, mbd_node *out)
{
  const mbd_spec *s = ctx;
  for (size_t k = 0; k < s->n_params; k++)
    if (s->params[k].name && strcmp(s->params[k].name, name) == 0) {
      *out = mbd_sym_var(g, name);
      return 0;
    }
  return 1;
}

int mbd_spec_apply_sets(mbd_spec *s, size_t n_set, const char *const *set, mbd_err *err)
{
  for (size_t i = 0; i < n_set; i++) {
    const char *eq = strchr(set[i], '=');
    char name[256];
    size_t len;
    if (!eq || eq == set[i] || !eq[1])
      return mbd_err_set(err, MBD_EINVAL, "--set %s: expected name=value", set[i]);
    len = (size_t)(eq - set[i]);
    if (len >= sizeof name) len = sizeof name - 1;
    memcpy(name, set[i], len);
    name[len] = '\0';
    if (mbd_spec_set_param(s, name, eq + 1, err) != MBD_OK) return mbd_err_prefix(err, "--set %s: ", set[i]);
    for (size_t k = 0; k < s->n_params; k++) {
      mbd_spec_param *sp = &s->params[k];
      if (!sp->name || strcmp(sp->name, name) != 0) continue;
      /* an error in the new value is reported at the param's line, saying
       * that the value came from the command line, not from the file */
      sp->loc.element = "param (value from --set)";
      /* the value is an expression of the parameters: checked here, so
       * that a bad value is told from a bad model file */
      mbd_sym *g = mbd_sym_alloc();
      if (!g) return mbd_err_set(err, MBD_ENOMEM, "out of memory checking --set %s", set[i]);
      mbd_node r = mbd_sym_parse(g, eq + 1, set_resolve, s, NULL, err);
      mbd_sym_free(g);
      if (r == MBD_NODE_ERR)
        return mbd_err_prefix(err, "%s:%d: element %s: attribute value=\"%s\": ", sp->loc.file ? sp->loc.file : "model",
                              sp->loc.line, sp->loc.element, eq + 1);
    }
  }
  return MBD_OK;
}

mbd_model *mbd_model_load(const char *path, size_t n_set, const char *const *set, mbd_err *err)
{
  mbd_spec *s = mbd_xml_load(path, err);
  mbd_model *m = NULL;
  if (!s) return NULL;
  if (mbd_spec_apply_sets(s, n_set, set, err) == MBD_OK) m = mbd_compile(s, err);
  mbd_spec_free(s);
  return m;
}

int mbd_model_find_q(const mbd_model *m, const char *name)
{
  if (!name) return -1;
  for (int i = 0; i < m->nq; i++)
    if (m->q_names[i] && strcmp(m->q_names[i], name) == 0) return i;
  return -1;
}

int mbd_model_find_p(const mbd_model *m, const char *name)
{
  if (!name) return -1;
  for (int i = 0; i < m->np; i++)
    if (strcmp(m->p_names[i], name) == 0) return i;
  return -1;
}

int mbd_model_find_contact(const mbd_model *m, const char *name)
{
  if (!name || !m->contacts) return -1;
  for (int i = 0; i < m->nc; i++)
    if (m->contacts[i].name && strcmp(m->contacts[i].name, name) == 0) return i;
  return -1;
}

int mbd_model_find_state(const mbd_model *m, const char *name)
{
  size_t len;
  char buf[MBD_SYM_MAX_NAME + 2];
  if (!name) return -1;
  len = strlen(name);
  if (len > 1 && name[len - 1] == '\'' && len <= MBD_SYM_MAX_NAME + 1) {
    int k;
    memcpy(buf, name, len - 1);
    buf[len - 1] = '\0';
    k = mbd_model_find_q(m, buf);
    return k < 0 ? -1 : m->nq + k;
  }
  return mbd_model_find_q(m, name);
}

const char *mbd_model_state_name(const mbd_model *m, int i, char *buf, size_t size)
{
  if (i < m->nq) snprintf(buf, size, "%s", m->q_names[i]);
  else snprintf(buf, size, "%s'", m->q_names[i - m->nq]);
  return buf;
}
