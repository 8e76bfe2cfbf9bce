/* libmbd/compile/tmt.c — the TMT equations (van der Linde & Schwab):
 * T = dx/dq on the tree's sparsity, M̄ = Tᵀ M T, f̄ = Tᵀ (f − M h) with the
 * force elements by virtual power, the constraint Jacobians D and D2, the
 * energies.  A spatial body that does not turn about z alone adds its
 * body-frame angular velocity omega_b as three rows with T_w = d omega_b/d qd,
 * coupled through its inertia tensor: M̄ += T_wᵀ I T_w, f̄ −= T_wᵀ (I
 * omega_conv + omega_b × I omega_b).  The same assembly in a contact mode's
 * independent coordinates, x(q(q_I)) (cmp_tmt_reduced, for reduce.c).  And
 * the check that M̄ (or M̄ + DᵀD over the contacts active in <initial>) is
 * positive definite. */
#include "libmbd/compile/compiler.h"

#include "libmbd/compile/compile_internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/linalg/la.h"
#include "libmbd/util/alloc.h"
#include "libmbd/util/dense.h"

/* ----------------------------------------------------------------- TMT */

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

/* One term T_ki W_kl T_lj of M̄(i, j): rows k and l (l = k with W_kk = m_k
 * for a mass coordinate; l in k's inertia block with W_kl = I_kl for an
 * angular velocity), positions pi and pj of T_ki and T_lj in T's rows. */
typedef struct {
  int j, k, l, pi, pj;
} mbar_term;

static int term_order(const void *a, const void *b)
{
  const mbar_term *x = a, *y = b;
  if (x->j != y->j) return x->j < y->j ? -1 : 1;
  if (x->k != y->k) return (x->k > y->k) - (x->k < y->k);
  return (x->l > y->l) - (x->l < y->l);
}

/* M̄ = Tᵀ M T, lower triangle, from the sparse T (row k: columns tcol and
 * values tval at tptr[k] .. tptr[k+1]).  M̄(i, j) sums, over the mass
 * coordinates k in ascending order, the terms with T_ki and T_kj both non-zero
 * (a zero term would add 0): for each row i, the terms come from the k in
 * column i of T, and each such k contributes its columns j <= i.  The entries
 * are built row by row, columns and then k ascending (the order of the dense
 * triple loop, so the graph is the same), and then stored by column.  Work
 * and memory are the number of terms, sum_k (non-zeros of T's row k)^2, not
 * nq^2 * nx.  A body's angular velocity rows are coupled through its
 * inertia tensor: row k pairs with every row l of its block whose entry
 * W_kl is not identically 0 (a principal tensor pairs k with k alone). */
static int assemble_mbar(compiler *c, const size_t *tptr, const int *tcol, const mbd_node *tval,
                         cmp_tmt *e)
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
      int k = krow[r], b0 = c->x_blk[k], l0 = b0 < 0 ? k : b0, l1 = b0 < 0 ? k : b0 + 2;
      for (int l = l0; l <= l1; l++) {
        if (b0 >= 0 && is_zero(g, c->x_iw[3 * (size_t)k + (size_t)(l - b0)])) continue;
        for (size_t p = tptr[l]; p < tptr[l + 1] && tcol[p] <= i; p++) {
          if (n == cap_terms) {
            mbar_term *nt2 = mbd_realloc(terms, 2 * cap_terms * sizeof *nt2);
            if (!nt2) goto nomem;
            terms = nt2;
            cap_terms *= 2;
          }
          terms[n++] = (mbar_term){tcol[p], k, l, (int)kpos[r], (int)p};
        }
      }
    }
    qsort(terms, n, sizeof *terms, term_order);
    int diag = 0;
    while (a < n || !diag) {
      int j = a < n ? terms[a].j : i;
      mbd_node sum = zero;
      if (a == n || j > i) j = i;   /* no term on the diagonal: 0 */
      for (; a < n && terms[a].j == j; a++) {
        const mbar_term *t = &terms[a];
        int b0 = c->x_blk[t->k];
        mbd_node wkl = b0 < 0 ? c->mx[t->k] : c->x_iw[3 * (size_t)t->k + (size_t)(t->l - b0)];
        sum = mbd_sym_add(g, sum, mbd_sym_mul(g, wkl, mbd_sym_mul(g, tval[t->pi], tval[t->pj])));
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

/* A force element's generalised force is tau times the derivative of its
 * angle by the coordinates dq (a spring's or a torque's angle), or, for a
 * torque about a spatial axis (general), tau times the derivative of its
 * power per unit torque pw by the rates.  The potential is added to *pot. */
typedef struct {
  mbd_node angle, tau, pw;
  qlist dq;
  int general;
} force_term;

static int force_element(compiler *c, const mbd_spec_force *sf, const size_t *bptr, const int *bq, int *ubuf,
                         force_term *ft, mbd_node *pot)
{
  mbd_sym *g = c->g;
  const mbd_spec *s = c->spec;
  mbd_node zero = mbd_sym_const(g, 0.0);
  int rc;
#define BODY_Q(b) ((qlist){bq + bptr[b], (int)(bptr[(b) + 1] - bptr[b])})
  int b2 = cmp_find_body(s, sf->body2), b1 = cmp_find_body(s, sf->body1);
  const name_entry *je = sf->joint ? cmp_find_name(c, sf->joint) : NULL;
  if (sf->joint && (!je || je->kind != NAME_COORD))
    return cmp_loc_err(c, MBD_ENAME, &sf->loc, "spring '%s': no joint named '%s'", sf->name, sf->joint);
  if (!sf->joint && b2 < 0)
    return cmp_loc_err(c, MBD_ENAME, &sf->loc, "no body named '%s'", sf->body2 ? sf->body2 : "");
  if (sf->body1 && b1 < 0)
    return cmp_loc_err(c, MBD_ENAME, &sf->loc, "no body named '%s'", sf->body1);
  mbd_node angle, tau, power_w[3] = {zero, zero, zero};
  qlist dq;
  int general = 0;   /* a torque about a spatial axis: by its power */
  if (je) {   /* a spring on one coordinate */
    angle = c->q[je->index];
    dq = (qlist){&je->index, 1};
  } else {
    angle = c->th[b2];
    dq = BODY_Q(b2);
    if (b1 >= 0) {
      angle = mbd_sym_sub(g, angle, c->th[b1]);
      dq = qlist_union(dq, BODY_Q(b1), ubuf);
    }
  }
#undef BODY_Q
  if (c->dim == 3 && !je) {
    int planar = c->planar[b2] && (b1 < 0 || c->planar[b1]);
    if (sf->kind == MBD_FORCE_SPRING && !planar)
      return cmp_loc_err(c, MBD_EMODEL, &sf->loc,
                         "spring '%s' between bodies: in a spatial model a spring acts on the relative "
                         "angle about z of two bodies that turn about z alone, and body '%s' does not; "
                         "give it joint=\"...\" (a spring on one hinge or slide coordinate)",
                         sf->name, c->planar[b2] ? sf->body1 : sf->body2);
    if (sf->kind == MBD_FORCE_TORQUE) {
      mbd_node a[3];
      int zs;
      if ((rc = cmp_unit_axis(c, sf->axis, &sf->loc, "torque", sf->name, a, &zs))) return rc;
      if (planar && zs) {
        if (zs < 0) angle = mbd_sym_neg(g, angle);
      } else {
        /* power tau a . (omega2 - R2^T R1 omega1), omega in body frames */
        cmp_frame f2, f1;
        mbd_node R2[9], R1[9], w1[3], rel[3];
        cmp_body_frame(c, b2, &f2);
        cmp_body_frame(c, b1, &f1);
        for (int r = 0; r < 3; r++) rel[r] = f2.w[r];
        if (b1 >= 0) {
          cmp_frame_matrix(c, &f2, R2);
          cmp_frame_matrix(c, &f1, R1);
          for (int r = 0; r < 3; r++)   /* R1 omega1: in the world frame */
            w1[r] = mbd_sym_add(g, mbd_sym_add(g, mbd_sym_mul(g, R1[3 * r], f1.w[0]), mbd_sym_mul(g, R1[3 * r + 1], f1.w[1])),
                                mbd_sym_mul(g, R1[3 * r + 2], f1.w[2]));
          for (int r = 0; r < 3; r++)   /* minus R2^T (R1 omega1) */
            rel[r] = mbd_sym_sub(g, rel[r], mbd_sym_add(g, mbd_sym_add(g, mbd_sym_mul(g, R2[r], w1[0]), mbd_sym_mul(g, R2[3 + r], w1[1])),
                                                        mbd_sym_mul(g, R2[6 + r], w1[2])));
        }
        for (int r = 0; r < 3; r++) power_w[r] = mbd_sym_mul(g, a[r], rel[r]);
        general = 1;
      }
    }
  }
  if (sf->kind == MBD_FORCE_SPRING) {
    mbd_node k, d = zero, rest = zero;
    if ((rc = cmp_parse(c, sf->stiffness, &sf->loc, "stiffness", &k))) return rc;
    if (sf->damping && (rc = cmp_parse(c, sf->damping, &sf->loc, "damping", &d))) return rc;
    if (sf->rest && (rc = cmp_parse(c, sf->rest, &sf->loc, "rest", &rest))) return rc;
    mbd_node dev = mbd_sym_sub(g, angle, rest);
    tau = mbd_sym_neg(g, mbd_sym_add(g, mbd_sym_mul(g, k, dev),
                                     mbd_sym_mul(g, d, time_deriv(c, angle, dq))));
    *pot = mbd_sym_add(g, *pot, mbd_sym_mul(g, mbd_sym_mul(g, mbd_sym_const(g, 0.5), k),
                                          mbd_sym_mul(g, dev, dev)));
  } else {
    if ((rc = cmp_parse(c, sf->value, &sf->loc, "value", &tau))) return rc;
  }
  ft->angle = angle;
  ft->tau = tau;
  ft->dq = dq;
  ft->general = general;
  ft->pw = general ? mbd_sym_add(g, mbd_sym_add(g, power_w[0], power_w[1]), power_w[2]) : zero;
  return MBD_OK;
}

/* A body's rotation block (rows k .. k+2 of kind 4): the generalised force
 * fw = -(I h + wf x I omega) of its three rows and the kinetic energy
 * 1/2 omega . I omega added to *kin.  W: the inertia tensor (3 x 3,
 * row-major), w: omega, hw: its convective part, wf: the angular velocity
 * of the frame the block is taken in. */
static void rotation_block(mbd_sym *g, const mbd_node *W, const mbd_node *w, const mbd_node *hw, const mbd_node *wf,
                           mbd_node *fw, mbd_node *kin)
{
  mbd_node Iw[3], Ih[3], zero = mbd_sym_const(g, 0.0);
  for (int r = 0; r < 3; r++) {
    Iw[r] = Ih[r] = zero;
    for (int q2 = 0; q2 < 3; q2++) {
      Iw[r] = mbd_sym_add(g, Iw[r], mbd_sym_mul(g, W[3 * r + q2], w[q2]));
      Ih[r] = mbd_sym_add(g, Ih[r], mbd_sym_mul(g, W[3 * r + q2], hw[q2]));
    }
  }
  for (int r = 0; r < 3; r++) {
    int r1 = (r + 1) % 3, r2 = (r + 2) % 3;
    mbd_node gyro = mbd_sym_sub(g, mbd_sym_mul(g, wf[r1], Iw[r2]), mbd_sym_mul(g, wf[r2], Iw[r1]));
    fw[r] = mbd_sym_neg(g, mbd_sym_add(g, Ih[r], gyro));
    *kin = mbd_sym_add(g, *kin, mbd_sym_mul(g, mbd_sym_const(g, 0.5), mbd_sym_mul(g, w[r], Iw[r])));
  }
}

/* Gravity in the slope frame: x downhill along the slope, y normal. */
static int slope_gravity(compiler *c, mbd_node *gsx, mbd_node *gsy)
{
  const mbd_spec *s = c->spec;
  mbd_node grav, slope;
  int rc;
  if ((rc = cmp_parse(c, s->gravity, &s->world_loc, "gravity", &grav)) ||
      (rc = cmp_parse(c, s->slope, &s->world_loc, "slope", &slope)))
    return rc;
  *gsx = mbd_sym_mul(c->g, grav, mbd_sym_unary(c->g, MBD_OP_SIN, slope));
  *gsy = mbd_sym_neg(c->g, mbd_sym_mul(c->g, grav, mbd_sym_unary(c->g, MBD_OP_COS, slope)));
  return MBD_OK;
}

int cmp_compile_tmt(compiler *c, const mbd_node *gc, cmp_tmt *e)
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
  mbd_node gsx, gsy, zero = mbd_sym_const(g, 0.0);
#define BODY_Q(b) ((qlist){bq + bptr[b], (int)(bptr[(b) + 1] - bptr[b])})

  if (!tptr || !tcol || !tval || !h || !xdot) { rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory"); goto done; }
  if ((rc = body_coords(c, &bptr, &bq))) goto done;
  if (!(ubuf = mbd_malloc((2 * (size_t)nq + 1) * sizeof *ubuf))) {
    rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    goto done;
  }
  if ((rc = slope_gravity(c, &gsx, &gsy))) goto done;

  /* T = dx/dq by rows, its non-zeros only; ẋ = T qd; h = d(T qd)/dq qd.
   * An angular velocity row (kind 4) is omega_k(q, qd) itself: its T row
   * is d omega_k/d qd (omega is linear in qd, so omega_k = T qd) and h the
   * convective part d omega_k/dq qd. */
  for (size_t k = 0; k < nx; k++) {
    qlist dq = BODY_Q(c->x_body[k]);
    int wrow = c->x_kind[k] == 4;
    tptr[k + 1] = tptr[k];
    for (int a = 0; a < dq.n; a++) {
      mbd_node t = mbd_sym_diff(g, c->x[k], wrow ? c->qd[dq.q[a]] : c->q[dq.q[a]]);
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
    xdot[k] = wrow ? c->x[k] : sum;
    h[k] = time_deriv(c, xdot[k], dq);   /* convective acceleration */
  }
  if ((rc = cmp_graph_status(c))) goto done;
  /* M̄ = Tᵀ M T (lower triangle) */
  if ((rc = assemble_mbar(c, tptr, tcol, tval, e))) goto done;
  /* f̄ = Tᵀ (f − M h) */
  mbd_node kin = zero, pot = zero;
  for (int j = 0; j < nq; j++) e->fbar[j] = zero;
  for (size_t k = 0; k < nx; k++) {
    mbd_node fk = zero;
    if (c->x_kind[k] == 4) {
      /* a body's rotation: -(I h + omega x I omega), the kinetic energy
       * 1/2 omega . I omega, over the block's three rows */
      if ((size_t)c->x_blk[k] != k) continue;
      mbd_node fw[3];
      const mbd_node *W = &c->x_iw[3 * k], *w = &xdot[k], *hw = &h[k];
      /* the frame the block is taken in turns at wf: the body frame at w,
       * a wheel's spin frame at the rate of the frame before its hinge */
      const mbd_node *wf = c->x_wf[3 * k] != MBD_NODE_ERR ? &c->x_wf[3 * k] : w;
      rotation_block(g, W, w, hw, wf, fw, &kin);
      for (int r = 0; r < 3; r++)
        for (size_t p = tptr[k + r]; p < tptr[k + r + 1]; p++)
          e->fbar[tcol[p]] = mbd_sym_add(g, e->fbar[tcol[p]], mbd_sym_mul(g, tval[p], fw[r]));
      continue;
    }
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
    force_term ft;
    if ((rc = force_element(c, &s->forces[i], bptr, bq, ubuf, &ft, &pot))) goto done;
    for (int a = 0; a < ft.dq.n; a++) {
      int j = ft.dq.q[a];
      e->fbar[j] = mbd_sym_add(g, e->fbar[j], mbd_sym_mul(g, ft.tau, ft.general ? mbd_sym_diff(g, ft.pw, c->qd[j])
                                                                              : mbd_sym_diff(g, ft.angle, c->q[j])));
    }
  }
  e->kin = kin;
  e->pot = pot;
  /* constraints: D = dg/dq (holonomic) or D = dv/dqd (velocity-level: v
   * linear in qd, on the rates of the same coordinates), D2 = d(D qd)/dq qd */
  for (int i = 0; i < m->ncomp; i++) {
    qlist dq = c->gc_body[i] >= 0 ? BODY_Q(c->gc_body[i]) : (qlist){&c->gc_q[i], 1};
    mbd_node dqd = zero;
    int vel = m->comp_velocity && m->comp_velocity[i];
    if (tmt_dense_reference) dq = (qlist){bq + bptr[0], nq};
    for (int j = 0; j < nq; j++) e->D[i * nq + j] = zero;
    for (int a = 0; a < dq.n; a++)
      e->D[i * nq + dq.q[a]] = vel ? mbd_sym_diff(g, c->gc_vel[i], c->qd[dq.q[a]])
                                   : mbd_sym_diff(g, gc[i], c->q[dq.q[a]]);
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

/* sum_k a_k b_k over the non-zero factors (strides sa, sb) */
static mbd_node sparse_dot(mbd_sym *g, size_t n, const mbd_node *a, size_t sa, const mbd_node *b, size_t sb)
{
  mbd_node s = mbd_sym_const(g, 0.0);
  for (size_t k = 0; k < n; k++)
    if (!is_zero(g, a[k * sa]) && !is_zero(g, b[k * sb])) s = mbd_sym_add(g, s, mbd_sym_mul(g, a[k * sa], b[k * sb]));
  return s;
}

int cmp_tmt_reduced(compiler *c, const cmp_reduction *rd, mbd_node *Mr, mbd_node *fr, mbd_node *LA, mbd_node *Lb)
{
  mbd_sym *g = c->g;
  const mbd_spec *s = c->spec;
  int ni = rd->ni, nd = rd->nd, rc;
  size_t nx = c->nx, ns = rd->ns;
  const mbd_node *from = rd->from, *to = rd->to;
  size_t *bptr = NULL;
  int *bq = NULL, *ubuf = mbd_malloc((2 * (size_t)c->m->nq + 1) * sizeof *ubuf);
  /* per mass row k: T_I (ni), T_D (nd), M T_I (ni), x(q(q_I)) or omega, its rate, h, f */
  mbd_node *buf = mbd_calloc(nx * (2 * (size_t)ni + nd + 4) + 1, sizeof *buf);
  mbd_node gsx, gsy, zero = mbd_sym_const(g, 0.0), dummy = zero;
  if (!buf || !ubuf) {
    rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    goto done;
  }
  mbd_node *TI = buf, *TD = TI + nx * ni, *WT = TD + nx * nd, *xr = WT + nx * ni, *xd = xr + nx, *h = xd + nx,
           *fk = h + nx;
  if ((rc = body_coords(c, &bptr, &bq)) || (rc = slope_gravity(c, &gsx, &gsy))) goto done;
  /* T_I = ∂x(q(q_I))/∂q_I (an angular velocity row: ∂omega/∂q̇_I, omega being
   * linear in q̇_I after q̇_D = Ġ), ẋ = T_I q̇_I, h = ∂ẋ/∂q_I q̇_I; T_D =
   * ∂x/∂q_D at q(q_I) */
  for (size_t k = 0; k < nx; k++) {
    int wrow = c->x_kind[k] == 4;
    const mbd_node *vi = wrow ? c->qd : c->q;
    xr[k] = mbd_sym_subst(g, c->x[k], ns, from, to);
    for (int i = 0; i < ni; i++) TI[k * ni + i] = mbd_sym_diff(g, xr[k], vi[rd->qi[i]]);
    for (int a = 0; a < nd; a++)
      TD[k * nd + a] = mbd_sym_subst(g, mbd_sym_diff(g, c->x[k], vi[rd->qdep[a]]), ns, from, to);
    xd[k] = wrow ? xr[k] : sparse_dot(g, (size_t)ni, TI + k * ni, 1, rd->qdi, 1);
    mbd_node sum = zero;
    for (int i = 0; i < ni; i++)
      sum = mbd_sym_add(g, sum, mbd_sym_mul(g, mbd_sym_diff(g, xd[k], c->q[rd->qi[i]]), rd->qdi[i]));
    h[k] = sum;
  }
  if ((rc = cmp_graph_status(c))) goto done;
  /* f − M h per row, and M T_I (the inertia blocks couple their three rows) */
  for (size_t k = 0; k < nx; k++) {
    int b0 = c->x_blk[k];
    if (b0 >= 0) {
      if ((size_t)b0 == k) {
        mbd_node W[9], wf[3];
        for (int r = 0; r < 9; r++) W[r] = mbd_sym_subst(g, c->x_iw[3 * k + (size_t)r], ns, from, to);
        for (int r = 0; r < 3; r++)
          wf[r] = c->x_wf[3 * k] != MBD_NODE_ERR ? mbd_sym_subst(g, c->x_wf[3 * k + (size_t)r], ns, from, to) : xd[k + (size_t)r];
        rotation_block(g, W, &xd[k], &h[k], wf, &fk[k], &dummy);
      }
      for (int i = 0; i < ni; i++) {
        mbd_node sum = zero;
        for (int l = 0; l < 3; l++) {
          mbd_node w = mbd_sym_subst(g, c->x_iw[3 * k + (size_t)l], ns, from, to);
          if (!is_zero(g, w) && !is_zero(g, TI[((size_t)b0 + (size_t)l) * ni + i]))
            sum = mbd_sym_add(g, sum, mbd_sym_mul(g, w, TI[((size_t)b0 + (size_t)l) * ni + i]));
        }
        WT[k * ni + i] = sum;
      }
      continue;
    }
    mbd_node mk = mbd_sym_subst(g, c->mx[k], ns, from, to), f = zero;
    if (c->x_kind[k] == 0) f = mbd_sym_mul(g, mk, gsx);
    else if (c->x_kind[k] == 1) f = mbd_sym_mul(g, mk, gsy);
    fk[k] = mbd_sym_sub(g, f, mbd_sym_mul(g, mk, h[k]));
    for (int i = 0; i < ni; i++) WT[k * ni + i] = is_zero(g, TI[k * ni + i]) ? zero : mbd_sym_mul(g, mk, TI[k * ni + i]);
  }
  /* M_r = T_Iᵀ M T_I, f_r = T_Iᵀ (f − M h); the dependent rows of
   * M̄ q̈ − f̄: T_Dᵀ M T_I q̈_I − T_Dᵀ (f − M h) */
  for (int i = 0, n = 0; i < ni; i++)
    for (int j = 0; j <= i; j++) Mr[n++] = sparse_dot(g, nx, TI + i, (size_t)ni, WT + j, (size_t)ni);
  for (int i = 0; i < ni; i++) fr[i] = sparse_dot(g, nx, TI + i, (size_t)ni, fk, 1);
  for (int a = 0; a < nd; a++) {
    for (int j = 0; j < ni; j++) LA[a * ni + j] = sparse_dot(g, nx, TD + a, (size_t)nd, WT + j, (size_t)ni);
    Lb[a] = mbd_sym_neg(g, sparse_dot(g, nx, TD + a, (size_t)nd, fk, 1));
  }
  /* force elements by virtual power in q_I; on q_D at q(q_I) */
  for (size_t e = 0; e < s->n_forces; e++) {
    force_term ft;
    if ((rc = force_element(c, &s->forces[e], bptr, bq, ubuf, &ft, &dummy))) goto done;
    mbd_node tau = mbd_sym_subst(g, ft.tau, ns, from, to), arg = ft.general ? ft.pw : ft.angle;
    mbd_node argr = mbd_sym_subst(g, arg, ns, from, to);
    const mbd_node *v = ft.general ? c->qd : c->q;
    for (int i = 0; i < ni; i++) {
      mbd_node d = mbd_sym_diff(g, argr, v[rd->qi[i]]);
      if (!is_zero(g, d)) fr[i] = mbd_sym_add(g, fr[i], mbd_sym_mul(g, tau, d));
    }
    for (int a = 0; a < nd; a++) {
      mbd_node d = mbd_sym_subst(g, mbd_sym_diff(g, arg, v[rd->qdep[a]]), ns, from, to);
      if (!is_zero(g, d)) Lb[a] = mbd_sym_sub(g, Lb[a], mbd_sym_mul(g, tau, d));
    }
  }
  rc = cmp_graph_status(c);
done:
  mbd_free(bptr);
  mbd_free(bq);
  mbd_free(ubuf);
  mbd_free(buf);
  return rc;
}

/* A singular M̄ that the contacts active in <initial> make regular is solved
 * densely by the engine (nq^2 memory, nq^3 work per step), and checked
 * densely here: above this many coordinates a singular M̄ is refused. */
#define MBD_MASS_SINGULAR_MAX_NQ 2048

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

int cmp_check_mass_matrix(compiler *c)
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
