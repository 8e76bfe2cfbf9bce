/* libmbd/compile/reduce.c — the reduced equations per holonomic contact mode
 * (issue 16, item 2: the TMT idea applied per mode; model.h, mbd_reduced).
 *
 * A mode qualifies when all its constraint rows R are position functions
 * and a set of nd = |R| coordinates q_D enters every row linearly with a
 * constant coefficient (the rows' D entries in those columns are numeric
 * constants, C invertible): g_R = C q_D + h(q_I, anchors, floor, p), so
 * q_D = G(q_I) = −C⁻¹ h, with h = g_R at q_D = 0 (exact, since g_R is linear
 * in q_D).  The typical case is a floating base and a stance foot: the hip's
 * slide joints in the rolling and normal-gap rows.  M_r and f_r are
 * assembled either directly in q_I (tmt.c, cmp_tmt_reduced: the body
 * coordinates x(q(q_I))) or from the full M̄, f̄ by substitution (q_D → G,
 * q̇_D → Ġ) and products with T_r, whichever tape is smaller; all
 * symbolically, then compiled to tapes per mode like the model's others. */
#include "libmbd/compile/compiler.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/util/alloc.h"

#define RED_MAX_NQ 16     /* larger models keep the general path */
#define RED_MAX_NC 8

static int is_num(const mbd_sym *g, mbd_node n, double *v) { return mbd_sym_is_const(g, n, v); }

/* Invert the n × n matrix a (row-major) into inv by Gauss–Jordan with
 * partial pivoting; 1 when it is singular (a pivot below 1e-12 of the
 * largest entry). */
static int invert(int n, const double *a, double *inv)
{
  double w[RED_MAX_NQ * 2 * RED_MAX_NQ], big = 0.0;
  int n2 = 2 * n;
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n2; j++) {
      w[i * n2 + j] = j < n ? a[i * n + j] : (j - n == i ? 1.0 : 0.0);
      if (j < n && fabs(a[i * n + j]) > big) big = fabs(a[i * n + j]);
    }
  if (!(big > 0.0)) return 1;
  for (int k = 0; k < n; k++) {
    int p = k;
    for (int i = k + 1; i < n; i++)
      if (fabs(w[i * n2 + k]) > fabs(w[p * n2 + k])) p = i;
    if (!(fabs(w[p * n2 + k]) > 1e-12 * big)) return 1;
    if (p != k)
      for (int j = 0; j < n2; j++) {
        double t = w[k * n2 + j];
        w[k * n2 + j] = w[p * n2 + j];
        w[p * n2 + j] = t;
      }
    double piv = w[k * n2 + k];
    for (int j = 0; j < n2; j++) w[k * n2 + j] /= piv;
    for (int i = 0; i < n; i++) {
      if (i == k || w[i * n2 + k] == 0.0) continue;
      double f = w[i * n2 + k];
      for (int j = 0; j < n2; j++) w[i * n2 + j] -= f * w[k * n2 + j];
    }
  }
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) inv[i * n + j] = w[i * n2 + n + j];
  return 0;
}

/* sum_k a_k * b_k, leaving out the terms whose factor is a constant 0 */
static mbd_node dot(mbd_sym *g, int n, const mbd_node *a, size_t sa, const mbd_node *b, size_t sb)
{
  mbd_node s = mbd_sym_const(g, 0.0);
  double v;
  for (int k = 0; k < n; k++) {
    mbd_node x = a[(size_t)k * sa], y = b[(size_t)k * sb];
    if ((is_num(g, x, &v) && v == 0.0) || (is_num(g, y, &v) && v == 0.0)) continue;
    s = mbd_sym_add(g, s, mbd_sym_mul(g, x, y));
  }
  return s;
}

/* The dependent coordinates and their functions G(q_I), solving the rows
 * one at a time: a row that contains a coordinate not yet taken linearly
 * with a numeric coefficient d (its derivative is that constant) gives
 * q_j = −h/d, h the row at q_j = 0, which is substituted into the rows not
 * yet solved and into the earlier solutions (a knee lock k − k0 first, then
 * the foot on the locked shank: linear in the hip's slides).  Each row takes
 * its candidate with the largest |d|; rows are tried in order.  1 when the
 * mode does not qualify.  r->qdep ascending, G in that order. */
static int eliminate(compiler *c, const mbd_node *gc, mbd_reduced *r, mbd_node *G)
{
  mbd_sym *g = c->g;
  int nq = c->m->nq, nd = r->nd, col[RED_MAX_NQ];
  mbd_node R[RED_MAX_NQ], X[RED_MAX_NQ], zero = mbd_sym_const(g, 0.0);
  unsigned char done[RED_MAX_NQ] = {0}, taken[RED_MAX_NQ] = {0};
  double v;
  for (int i = 0; i < nd; i++) R[i] = gc[r->rows[i]];
  for (int st = 0; st < nd; st++) {
    int bi = -1, bj = -1;
    double bv = 0.0, coef = 0.0;
    for (int i = 0; i < nd && bi < 0; i++) {
      if (done[i]) continue;
      for (int j = 0; j < nq; j++)
        if (!taken[j] && is_num(g, mbd_sym_diff(g, R[i], c->q[j]), &v) && fabs(v) > bv) {
          bv = fabs(v);
          coef = v;
          bj = j;
        }
      if (bj >= 0) bi = i;
    }
    if (bi < 0 || cmp_graph_status(c)) return 1;
    mbd_node h = mbd_sym_subst(g, R[bi], 1, &c->q[bj], &zero), x;
    /* 0 − (1/d) h: for d = ±1 (the usual case) exact, and the form the
     * graph simplifies best */
    x = mbd_sym_sub(g, zero, mbd_sym_mul(g, mbd_sym_const(g, 1.0 / coef), h));
    done[bi] = taken[bj] = 1;
    col[st] = bj;
    X[st] = x;
    for (int i = 0; i < nd; i++)
      if (!done[i]) R[i] = mbd_sym_subst(g, R[i], 1, &c->q[bj], &x);
    for (int t = 0; t < st; t++) X[t] = mbd_sym_subst(g, X[t], 1, &c->q[bj], &x);
  }
  for (int j = 0, a = 0; j < nq; j++)
    if (taken[j]) {
      r->qdep[a] = j;
      for (int st = 0; st < nd; st++)
        if (col[st] == j) G[a] = X[st];
      a++;
    }
  return cmp_graph_status(c) ? 1 : 0;
}

/* The tangents' tape of a mode (r->tape_tan): [q̈_I | G | Ġ] of the run's
 * outputs o (offsets r->qdd, r->G, r->Gd), the only ones the variational
 * equations differentiate (libmbd/hybrid/hybrid.c: δq̈_I for the stages,
 * δG and δĠ to complete a tangent); the same nodes, so forward mode on it
 * gives the derivatives of what the run computes. */
static int compile_tangent_tape(compiler *c, mbd_reduced *r, const mbd_node *in, const mbd_node *o,
                                mbd_err *te)
{
  mbd_node sel[3 * RED_MAX_NQ];
  int n = 0;
  for (int k = 0; k < r->ni; k++) sel[n++] = o[r->qdd + r->qi[k]];
  for (int a = 0; a < r->nd; a++) sel[n++] = o[r->G + a];
  for (int a = 0; a < r->nd; a++) sel[n++] = o[r->Gd + a];
  r->n_tan = n;
  r->tape_tan = mbd_tape_compile(c->g, (size_t)c->m->nin, in, (size_t)n, sel, te);
  mbd_tape_set_many(r->tape_tan);   /* the integrator's directions in one call */
  return r->tape_tan ? 0 : 1;
}

/* One mode's reduced equations into r (its mask, rows set by the caller),
 * M_r and f_r assembled directly in q_I (from_mbar 0) or from the full M̄
 * and f̄; 1 when the mode does not qualify, else MBD_OK or an error. */
static int reduce_mode(compiler *c, const cmp_tmt *e, const mbd_node *gc, const mbd_node *in,
                       mbd_reduced *r, int from_mbar)
{
  mbd_model *m = c->m;
  mbd_sym *g = c->g;
  int nq = m->nq, nd = r->nd, ni = nq - nd, rc = 1;
  double C[RED_MAX_NQ * RED_MAX_NQ], Ci[RED_MAX_NQ * RED_MAX_NQ];
  size_t nqq = (size_t)nq * nq;
  /* one block of nodes: M̄ (nq²), f̄, T_r (nq × ni), c, M̄T_r, M̄c, outputs */
  /* M_r, f_r, G, Ġ, T_D, c_D, LA, Lb, pivots; q̈, λ, check, G, Ġ, g and D */
  size_t nout_max = (size_t)ni * (ni + 1) / 2 + ni + 4 * (size_t)nd + 2 * (size_t)nd * ni + ni + nq +
                    3 * (size_t)nd + 1 + (size_t)m->ncomp * (nq + 1) + (size_t)nd * nd;
  mbd_node *buf = mbd_calloc(nqq + 10 * (size_t)nq + 2 * (size_t)nq * ni + nout_max + 1, sizeof *buf);
  if (!buf) return mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
  mbd_node stage[RED_MAX_NQ + 1];
  mbd_node *M = buf, *f = M + nqq, *T = f + nq, *cv = T + (size_t)nq * ni, *MT = cv + nq,
           *Mc = MT + (size_t)nq * ni, *from = Mc + nq, *to = from + 2 * (size_t)nq, *G = to + 2 * (size_t)nq,
           *Gd = G + nq, *out = Gd + nq;
  if (eliminate(c, gc, r, G)) {   /* does not qualify, unless the graph ran out of memory */
    if ((rc = cmp_graph_status(c)) == MBD_OK) rc = 1;
    goto done;
  }
  {
    unsigned char isdep[RED_MAX_NQ] = {0};
    for (int a = 0; a < nd; a++) isdep[r->qdep[a]] = 1;
    for (int j = 0, k = 0; j < nq; j++)
      if (!isdep[j]) r->qi[k++] = j;
  }
  mbd_node qdi[RED_MAX_NQ];
  for (int k = 0; k < ni; k++) qdi[k] = c->qd[r->qi[k]];
  /* λ from the dependent rows: Cᵀ λ = (M̄ q̈ − f̄)_D with C = ∂g_R/∂q_D;
   * a numeric C is inverted here and folded into the tape, otherwise the
   * engine solves with C from the tape (r->lam_solve) */
  mbd_node zero = mbd_sym_const(g, 0.0);
  r->lam_solve = 0;
  for (int i = 0; i < nd && !r->lam_solve; i++)
    for (int a = 0; a < nd && !r->lam_solve; a++)
      if (!is_num(g, e->D[(size_t)r->rows[i] * nq + r->qdep[a]], &C[i * nd + a])) r->lam_solve = 1;
  if (r->lam_solve) {
    for (int i = 0; i < nd * nd; i++) Ci[i] = i % (nd + 1) == 0 ? 1.0 : 0.0;
  } else if (invert(nd, C, Ci)) {
    goto done;
  }
  if ((rc = cmp_graph_status(c))) goto done;
  /* a row that is not linear in q_D (its D entry constant but the function
   * not) cannot happen, but G must not depend on q_D for q = q(q_I) */
  for (int a = 0; a < nd; a++)
    for (int b = 0; b < nd; b++)
      if (mbd_sym_depends(g, G[a], c->q[r->qdep[b]])) {
        rc = 1;
        goto done;
      }
  /* T_r, Ġ, c: rows of the independent coordinates are the identity and 0 */
  for (size_t k = 0; k < (size_t)nq * ni; k++) T[k] = zero;
  for (int j = 0; j < nq; j++) cv[j] = zero;
  for (int k = 0; k < ni; k++) T[(size_t)r->qi[k] * ni + k] = mbd_sym_const(g, 1.0);
  for (int a = 0; a < nd; a++) {
    mbd_node s = zero;
    for (int k = 0; k < ni; k++) {
      mbd_node t = mbd_sym_diff(g, G[a], c->q[r->qi[k]]);
      T[(size_t)r->qdep[a] * ni + k] = t;
      s = mbd_sym_add(g, s, mbd_sym_mul(g, t, c->qd[r->qi[k]]));
    }
    Gd[a] = s;
  }
  for (int a = 0; a < nd; a++) {
    mbd_node s = zero;
    for (int k = 0; k < ni; k++)
      s = mbd_sym_add(g, s, mbd_sym_mul(g, mbd_sym_diff(g, Gd[a], c->q[r->qi[k]]), c->qd[r->qi[k]]));
    cv[r->qdep[a]] = s;
  }
  for (int a = 0; a < nd; a++) {
    from[a] = c->q[r->qdep[a]];
    to[a] = G[a];
    from[nd + a] = c->qd[r->qdep[a]];
    to[nd + a] = Gd[a];
  }
  /* M_r, f_r and the dependent rows of M̄ q̈ − f̄ = A q̈_I + b */
  mbd_node *A = MT, *b = Mc, *Mr0 = M, *fr0 = f;
  if (from_mbar) {
    /* from the full M̄ and f̄ at q_D = G, q̇_D = Ġ */
    mbd_node *Mf = mbd_calloc(nqq + 3 * (size_t)nq * ni + 2 * (size_t)nq + 1, sizeof *Mf);
    if (!Mf) {
      rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
      goto done;
    }
    mbd_node *ff = Mf + nqq, *MTf = ff + nq, *Mcf = MTf + (size_t)nq * ni;
    for (size_t k = 0; k < nqq; k++) Mf[k] = zero;
    for (int j = 0; j < nq; j++)
      for (int p = m->mbar_colptr[j]; p < m->mbar_colptr[j + 1]; p++) {
        int i = m->mbar_rowidx[p];
        mbd_node v = mbd_sym_subst(g, e->mbar[p], 2 * (size_t)nd, from, to);
        Mf[(size_t)i * nq + j] = Mf[(size_t)j * nq + i] = v;
      }
    for (int i = 0; i < nq; i++) ff[i] = mbd_sym_subst(g, e->fbar[i], 2 * (size_t)nd, from, to);
    for (int i = 0; i < nq; i++) {
      for (int k = 0; k < ni; k++) MTf[(size_t)i * ni + k] = dot(g, nq, Mf + (size_t)i * nq, 1, T + k, (size_t)ni);
      Mcf[i] = dot(g, nq, Mf + (size_t)i * nq, 1, cv, 1);
    }
    for (int k = 0, n = 0; k < ni; k++)
      for (int l = 0; l <= k; l++) Mr0[n++] = dot(g, nq, T + k, (size_t)ni, MTf + l, (size_t)ni);
    for (int k = 0; k < ni; k++) {
      mbd_node sum = zero;
      for (int i = 0; i < nq; i++) {
        double v;
        if (is_num(g, T[(size_t)i * ni + k], &v) && v == 0.0) continue;
        sum = mbd_sym_add(g, sum, mbd_sym_mul(g, T[(size_t)i * ni + k], mbd_sym_sub(g, ff[i], Mcf[i])));
      }
      fr0[k] = sum;
    }
    for (int a = 0; a < nd; a++) {
      for (int k = 0; k < ni; k++) A[(size_t)a * ni + k] = MTf[(size_t)r->qdep[a] * ni + k];
      b[a] = mbd_sym_sub(g, Mcf[r->qdep[a]], ff[r->qdep[a]]);
    }
    mbd_free(Mf);
  } else {
    cmp_reduction rd = {ni, nd, r->qi, r->qdep, qdi, 2 * (size_t)nd, from, to};
    if ((rc = cmp_tmt_reduced(c, &rd, Mr0, fr0, A, b))) goto done;
  }
  if ((rc = cmp_graph_status(c))) goto done;
  /* outputs: M_r (lower, row by row), f_r, G, Ġ, T_D, c_D, LA, Lb */
  {
    int n = 0;
    r->Mr = n;
    for (int k = 0; k < ni * (ni + 1) / 2; k++) out[n++] = Mr0[k];
    r->fr = n;
    for (int k = 0; k < ni; k++) out[n++] = fr0[k];
    r->cG = n;
    for (int a = 0; a < nd; a++) out[n++] = G[a];
    r->cGd = n;
    for (int a = 0; a < nd; a++) out[n++] = Gd[a];
    r->TD = n;
    for (int a = 0; a < nd; a++)
      for (int k = 0; k < ni; k++) out[n++] = T[(size_t)r->qdep[a] * ni + k];
    r->cD = n;
    for (int a = 0; a < nd; a++) out[n++] = cv[r->qdep[a]];
    /* λ = C⁻ᵀ (M̄ q̈ − f̄)_D = C⁻ᵀ (A q̈_I + b) */
    r->LA = n;
    for (int i = 0; i < nd; i++)
      for (int k = 0; k < ni; k++) {
        mbd_node s = zero;
        for (int a = 0; a < nd; a++)
          if (Ci[a * nd + i] != 0.0)
            s = mbd_sym_add(g, s, mbd_sym_mul(g, mbd_sym_const(g, Ci[a * nd + i]), A[(size_t)a * ni + k]));
        out[n++] = s;
      }
    r->Lb = n;
    for (int i = 0; i < nd; i++) {
      mbd_node s = zero;
      for (int a = 0; a < nd; a++)
        if (Ci[a * nd + i] != 0.0) s = mbd_sym_add(g, s, mbd_sym_mul(g, mbd_sym_const(g, Ci[a * nd + i]), b[a]));
      out[n++] = s;
    }
    /* the solve, straight-line: M_r = L diag(p) Lᵀ (no pivoting: M_r is
     * positive definite where the mode's motion is defined; the engine
     * checks the pivots p), then q̈ and λ */
    {
      mbd_node Lm[RED_MAX_NQ][RED_MAX_NQ], W[RED_MAX_NQ][RED_MAX_NQ], piv[RED_MAX_NQ], x[RED_MAX_NQ];
      const mbd_node *Mr = out + r->Mr;
#define MR(i, j) Mr[(i) * ((i) + 1) / 2 + (j)]
      for (int i = 0; i < ni; i++) {
        for (int j = 0; j < i; j++) {
          mbd_node s = MR(i, j);
          for (int k = 0; k < j; k++) s = mbd_sym_sub(g, s, mbd_sym_mul(g, W[i][k], Lm[j][k]));
          W[i][j] = s;   /* L_ij p_j */
          Lm[i][j] = mbd_sym_div(g, s, piv[j]);
        }
        mbd_node s = MR(i, i);
        for (int k = 0; k < i; k++) s = mbd_sym_sub(g, s, mbd_sym_mul(g, W[i][k], Lm[i][k]));
        piv[i] = s;
      }
#undef MR
      for (int i = 0; i < ni; i++) {
        mbd_node s = out[r->fr + i];
        for (int k = 0; k < i; k++) s = mbd_sym_sub(g, s, mbd_sym_mul(g, Lm[i][k], x[k]));
        x[i] = s;
      }
      for (int i = 0; i < ni; i++) x[i] = mbd_sym_div(g, x[i], piv[i]);
      for (int i = ni - 1; i >= 0; i--)
        for (int k = i + 1; k < ni; k++) x[i] = mbd_sym_sub(g, x[i], mbd_sym_mul(g, Lm[k][i], x[k]));
      r->piv = n;   /* (the check tape's) */
      for (int i = 0; i < ni; i++) out[n++] = piv[i];
      r->qdd = n;
      for (int j = 0; j < nq; j++) out[n + j] = zero;
      for (int k = 0; k < ni; k++) out[n + r->qi[k]] = x[k];
      for (int a = 0; a < nd; a++) {
        mbd_node s = out[r->cD + a];
        for (int k = 0; k < ni; k++) s = mbd_sym_add(g, s, mbd_sym_mul(g, out[r->TD + a * ni + k], x[k]));
        out[n + r->qdep[a]] = s;
      }
      n += nq;
      r->lam = n;
      for (int i = 0; i < nd; i++) {
        mbd_node s = out[r->Lb + i];
        for (int k = 0; k < ni; k++) s = mbd_sym_add(g, s, mbd_sym_mul(g, out[r->LA + i * ni + k], x[k]));
        out[n++] = s;
      }
      /* one test for the engine: the sum of q̈, λ, G, Ġ and q_I, q̇_I over the truth
       * of "every pivot is positive" (0: inf or NaN; NaN: NaN) is finite
       * exactly when the result may be used */
      mbd_node ok = mbd_sym_const(g, 1.0), sum = zero;
      for (int i = 0; i < ni; i++) ok = mbd_sym_binary(g, MBD_OP_AND, ok, mbd_sym_binary(g, MBD_OP_GT, piv[i], zero));
      for (int j = 0; j < nq + nd; j++) sum = mbd_sym_add(g, sum, out[r->qdd + j]);
      for (int a = 0; a < nd; a++) sum = mbd_sym_add(g, mbd_sym_add(g, sum, G[a]), Gd[a]);
      for (int k = 0; k < ni; k++)   /* and the state (as the general path checks it) */
        sum = mbd_sym_add(g, mbd_sym_add(g, sum, c->q[r->qi[k]]), c->qd[r->qi[k]]);
      r->chk = n;
      out[n++] = mbd_sym_div(g, sum, ok);
      /* the stage tape's: q̈_I and the same test over q̈_I and the state
       * alone (a stage needs nothing else; the step's end checks all) */
      sum = zero;
      for (int k = 0; k < ni; k++) {
        stage[k] = x[k];
        sum = mbd_sym_add(g, sum, x[k]);
      }
      for (int k = 0; k < ni; k++)
        sum = mbd_sym_add(g, mbd_sym_add(g, sum, c->q[r->qi[k]]), c->qd[r->qi[k]]);
      stage[ni] = mbd_sym_div(g, sum, ok);
    }
    r->G = n;
    for (int a = 0; a < nd; a++) out[n++] = G[a];
    r->Gd = n;
    for (int a = 0; a < nd; a++) out[n++] = Gd[a];
    /* g and D of every component at q = q(q_I): the gaps of the contacts
     * that are not enforced, for the event checks after each step */
    r->pos = n;
    for (int i = 0; i < m->ncomp; i++) out[n++] = mbd_sym_subst(g, gc[i], (size_t)nd, from, to);
    for (int i = 0; i < m->ncomp * nq; i++) out[n++] = mbd_sym_subst(g, e->D[i], (size_t)nd, from, to);
    r->Cv = n;
    if (r->lam_solve)   /* C at q(q_I), row-major (row i: component rows[i]) */
      for (int i = 0; i < nd; i++)
        for (int a = 0; a < nd; a++)
          out[n++] = out[r->pos + m->ncomp + r->rows[i] * nq + r->qdep[a]];
    r->n_check = n;
    if ((rc = cmp_graph_status(c))) goto done;
    /* every output is a function of q_I, q̇_I (and p, anchors, floor) */
    {
      int nv = mbd_sym_var_count(g);
      unsigned char *used = mbd_calloc((size_t)nv + 1, 1);
      if (!used) {
        rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
        goto done;
      }
      if ((rc = mbd_sym_vars_used(g, (size_t)n, out, used))) {
        mbd_free(used);
        rc = mbd_err_set(c->err, rc, "out of memory");
        goto done;
      }
      for (int a = 0; a < nd && rc == MBD_OK; a++)
        if (used[mbd_sym_var_index(g, c->q[r->qdep[a]])] || used[mbd_sym_var_index(g, c->qd[r->qdep[a]])])
          rc = 1;
      mbd_free(used);
      if (rc) goto done;
    }
    /* the run's tape: [q̈ | λ | pivots | G | Ġ | g, D]; the check tape (tests)
     * has every output above */
    int base = r->qdd;
    r->qdd -= base;
    r->lam -= base;
    r->chk -= base;
    r->G -= base;
    r->Gd -= base;
    r->pos -= base;
    r->Cv -= base;
    r->n = n - base;
    mbd_err te;
    /* the parameters' prefix hoisted, as in the model's other tapes */
    size_t p0 = 2 * (size_t)m->nq, p1 = p0 + (size_t)m->np;
    r->tape = mbd_tape_compile_split(g, (size_t)m->nin, in, (size_t)r->n, out + base, p0, p1, &te);
    if (r->tape) r->tape_check = mbd_tape_compile(g, (size_t)m->nin, in, (size_t)n, out, &te);
    /* positions alone, [G | Ġ | g, D]: the completion of an interpolated
     * state (event location) */
    if (r->tape_check) {
      int at = base + r->G, np = r->Cv - r->G;   /* without C */
      r->tape_pos = mbd_tape_compile_split(g, (size_t)m->nin, in, (size_t)np, out + at, p0, p1, &te);
      r->pG = 0;
      r->pGd = nd;
      r->ppos = r->pos - r->G;
      r->n_pos = np;
    }
    if (r->tape_pos) compile_tangent_tape(c, r, in, out + base, &te);
    /* the stages', [q̈_I | check] */
    if (r->tape_tan) {
      r->tape_stage = mbd_tape_compile_split(g, (size_t)m->nin, in, (size_t)ni + 1, stage, p0, p1, &te);
      r->schk = ni;
    }
    if (!r->tape || !r->tape_check || !r->tape_pos || !r->tape_tan || !r->tape_stage) {
      rc = mbd_err_set(c->err, te.code, "%s: reduced equations: %s", m->file, te.msg);
      goto done;
    }
  }
  rc = MBD_OK;
done:
  mbd_free(buf);
  return rc;
}

static void red_free(mbd_reduced *r)
{
  mbd_free(r->qi);
  mbd_free(r->qdep);
  mbd_free(r->rows);
  mbd_tape_free(r->tape);
  mbd_tape_free(r->tape_check);
  mbd_tape_free(r->tape_pos);
  mbd_tape_free(r->tape_tan);
  mbd_tape_free(r->tape_stage);
  memset(r, 0, sizeof *r);
}

int cmp_compile_reduced(compiler *c, const cmp_tmt *e, const mbd_node *gc)
{
  mbd_model *m = c->m;
  const char *env = getenv("MBD_REDUCE");
  int nq = m->nq, nc = m->nc, rc = MBD_OK;
  mbd_node *in = NULL;
  /* on by default; 0 keeps the full equations everywhere (the results of
   * before); anything else is refused rather than guessed */
  if (env && strcmp(env, "0") == 0) return MBD_OK;
  if (env && strcmp(env, "1") != 0)
    return mbd_err_set(c->err, MBD_EINVAL, "$MBD_REDUCE='%.40s': expected 1 (the reduced equations, the default) or 0 (the full equations)", env);
  if (nq > RED_MAX_NQ || nc < 1 || nc > RED_MAX_NC || m->mass_singular) return MBD_OK;
  in = mbd_calloc((size_t)m->nin + 1, sizeof *in);
  m->red = mbd_calloc((size_t)1 << nc, sizeof *m->red);
  if (!in || !m->red) {
    rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    goto done;
  }
  /* the inputs of every tape: [q | qd | p | anchor | floor] (tapes.c) */
  for (int i = 0; i < nq; i++) {
    in[i] = c->q[i];
    in[nq + i] = c->qd[i];
  }
  for (int i = 0; i < m->np; i++) in[2 * nq + i] = c->pvar[i];
  for (int i = 0; i < nc; i++)
    for (int a = 0; a < m->contacts[i].n_anchor; a++)
      in[2 * nq + m->np + m->contacts[i].anchor0 + a] = c->anchor[a * nc + i];
  for (int i = 0; i < nc; i++) in[2 * nq + m->np + m->n_anchor + i] = c->floor[i];
  for (unsigned mask = 1; mask < (1u << nc); mask++) {
    mbd_reduced *r = &m->red[m->n_red];
    int nr = 0, ok = 1;
    for (int k = 0; k < nc; k++)
      if (mask >> k & 1) {
        const mbd_contact *ct = &m->contacts[k];
        for (int i = 0; i < ct->ncomp; i++) ok = ok && !m->comp_velocity[ct->comp0 + i];
        nr += ct->ncomp;
      }
    if (!ok || nr >= nq) continue;
    memset(r, 0, sizeof *r);
    r->mask = mask;
    r->nd = nr;
    r->ni = nq - nr;
    r->qi = mbd_calloc((size_t)nq + 1, sizeof(int));
    r->qdep = mbd_calloc((size_t)nr + 1, sizeof(int));
    r->rows = mbd_calloc((size_t)nr + 1, sizeof(int));
    if (!r->qi || !r->qdep || !r->rows) {
      rc = mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
      m->n_red++;   /* freed with the model */
      goto done;
    }
    nr = 0;
    for (int k = 0; k < nc; k++)
      if (mask >> k & 1)
        for (int i = 0; i < m->contacts[k].ncomp; i++) r->rows[nr++] = m->contacts[k].comp0 + i;
    /* M_r, f_r assembled both ways; the smaller run tape is kept.  Neither
     * is smaller for every model: the direct assembly repeats the hip's
     * slides in every body's rows, where M̄ sums the masses on them once
     * (doc/performance.md) */
    mbd_reduced alt = *r;
    alt.qi = mbd_calloc((size_t)nq + 1, sizeof(int));
    alt.qdep = mbd_calloc((size_t)nr + 1, sizeof(int));
    alt.rows = mbd_calloc((size_t)nr + 1, sizeof(int));
    if (alt.rows) memcpy(alt.rows, r->rows, (size_t)nr * sizeof(int));
    rc = alt.qi && alt.qdep && alt.rows ? reduce_mode(c, e, gc, in, r, 0)
                                        : mbd_err_set(c->err, MBD_ENOMEM, "out of memory");
    if (rc == MBD_OK) {
      int rc2 = reduce_mode(c, e, gc, in, &alt, 1);
      if (rc2 == MBD_OK && mbd_tape_n_instr(alt.tape) < mbd_tape_n_instr(r->tape)) {
        mbd_reduced t = *r;
        *r = alt;
        alt = t;
      } else if (rc2 != MBD_OK && rc2 != 1) {
        rc = rc2;
      }
    }
    red_free(&alt);
    m->n_red++;   /* kept to be freed; a mode that does not qualify is dropped below */
    if (rc == 1) {
      m->n_red--;
      red_free(r);
      rc = MBD_OK;
    } else if (rc) {
      goto done;
    }
  }
done:
  mbd_free(in);
  return rc;
}
