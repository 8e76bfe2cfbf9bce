/* libmbd/tape/fwdgen.c — the forward dynamics of a small model (eq 5) as
 * straight-line C, one function per contact mode (issue 16, item 2),
 * emitted into the translation unit of the tapes (codegen.c), so that it is
 * compiled, cached and loaded with them.
 *
 * For the mode whose enforced constraint rows are R (n of them; the rows
 * mbd_active_rows lists for that set of active contacts) the function
 *
 *   int mbd_fwd<mask>(const double *in, const double *dyn, double *a,
 *                     double *dinv, double *B, double *S, double *qdd,
 *                     double *lam, double *lambda, int *rows)
 *
 * takes the outputs of the dynamics tape (dyn: M̄, f̄, g, D, D2) and computes
 * what mbd_forward computes after the tape, with the same operations in the
 * same order:
 *   - the Cholesky factor of M̄ as libmbd/linalg/la.c's dense kernel
 *     (left-looking, the reciprocal of each pivot), into a and dinv;
 *   - B = M̄⁻¹ [f̄ | D_Rᵀ] as its solve kernel;
 *   - S = D_R B[:, 1..n] and its Cholesky factor as mbd_dense_chol (S: the
 *     factor in the lower triangle, S itself above it);
 *   - λ = S⁻¹ (−D2_R − D_R B[:, 0]) (mbd_dense_chol_solve) into lam (and
 *     into lambda over all components, 0 off R; R into rows), and
 *     q̈ = B[:, 0] + B[:, 1..n] λ into qdd,
 * so that the state left behind (the factorisations the tangents reuse) is
 * the general path's.  What differs: entries that are structurally zero
 * (outside M̄'s pattern and its fill, constant-zero outputs of the tape) are
 * not multiplied, and the finiteness checks are one sum (state, M̄, f̄, g,
 * D, D2 of the rows, q̈) tested once.  A term a − 0·b equals a except for the
 * sign of a zero, so the results are the interpreter's bit for bit up to the
 * sign of an exact zero (tests/test_codegen.c compares them at random
 * states in every mode of every model).
 *
 * It returns 0, or 1 when a pivot is not positive or the sum is not finite:
 * mbd_forward then runs the general path, which gives the error message
 * (or the result, when only the sum overflowed).
 *
 * Which models: nq <= FWD_MAX_NQ, M̄ regular (not m->mass_singular: that
 * path factorises M̄ + s DᵀD per mode), at most FWD_MAX_NC contacts; the
 * modes in the order of their number of active contacts (0, 1, 2, ...)
 * while the emitted statements stay within FWD_BUDGET; a mode with more
 * rows than coordinates (S singular) is left out.  Every other case runs
 * the general path. */
#include <inttypes.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/compile/model.h"
#include "libmbd/linalg/la.h"
#include "libmbd/tape/codegen.h"
#include "libmbd/tape/tape_internal.h"
#include "libmbd/util/alloc.h"

#define FWD_MAX_NQ 16
#define FWD_MAX_NC 8
#define FWD_MAX_ROWS FWD_MAX_NQ
#define FWD_BUDGET 40000   /* statements over all modes */

/* An operand: structurally zero, or C text (a variable or a literal). */
typedef struct ent {
  int z;
  char s[48];
} ent;

typedef struct fwdgen {
  FILE *f;
  long nstmt;
  int nq;
} fwdgen;

/* output i of tape t is a constant (written by no instruction and no
 * fixup): its value in *v */
static int out_const(const mbd_tape *t, size_t i, const unsigned char *written, double *v)
{
  if (written[i]) return 0;
  *v = t->imm[i];
  return 1;
}

static void lit(ent *e, double x)
{
  e->z = x == 0.0 && !signbit(x);
  if (isfinite(x)) snprintf(e->s, sizeof e->s, "%a", x);
  else {
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    snprintf(e->s, sizeof e->s, "cg_b(UINT64_C(0x%016" PRIx64 "))", bits);
  }
}

/* dyn[i] as an operand: a constant output as its literal */
static void dyn_ent(const mbd_tape *t, const unsigned char *written, size_t i, ent *e)
{
  double v;
  if (out_const(t, i, written, &v)) lit(e, v);
  else {
    e->z = 0;
    snprintf(e->s, sizeof e->s, "dyn[%zu]", i);
  }
}

/* x (a variable named name, zero or not) = x − p·q, as `cj[i] -= ljk * ck[i]` */
static void sub_prod(fwdgen *g, ent *x, const char *name, const ent *p, const ent *q)
{
  if (p->z || q->z) return;
  if (x->z) {
    fprintf(g->f, "  double %s = 0.0 - %s * %s;\n", name, p->s, q->s);
    x->z = 0;
    snprintf(x->s, sizeof x->s, "%s", name);
  } else {
    fprintf(g->f, "  %s -= %s * %s;\n", x->s, p->s, q->s);
  }
  g->nstmt++;
}

/* make x a variable named name (copying a literal or a dyn[] read) */
static void own(fwdgen *g, ent *x, const char *name)
{
  if (strcmp(x->s, name) == 0) return;
  fprintf(g->f, "  double %s = %s;\n", name, x->z ? "0.0" : x->s);
  snprintf(x->s, sizeof x->s, "%s", name);
  x->z = 0;
  g->nstmt++;
}

static void emit_mode(fwdgen *g, const mbd_model *m, const mbd_tape *t,
                      const unsigned char *written, unsigned mask, const int *R, int n)
{
  FILE *f = g->f;
  const int N = m->nq;
  ent L[FWD_MAX_NQ][FWD_MAX_NQ], Dm[FWD_MAX_ROWS][FWD_MAX_NQ];
  ent Bc[FWD_MAX_ROWS + 1][FWD_MAX_NQ];
  char name[48];
  fprintf(f, "int mbd_fwd%u(const double *in, const double *dyn, double *a, double *dinv, "
          "double *B, double *S, double *qdd, double *lam, double *lambda, int *rows)\n{\n", mask);
  /* M̄'s lower triangle: its pattern, else zero */
  for (int i = 0; i < N; i++)
    for (int j = 0; j <= i; j++) L[i][j].z = 1, L[i][j].s[0] = '\0';
  for (int j = 0; j < N; j++)
    for (int p = m->mbar_colptr[j]; p < m->mbar_colptr[j + 1]; p++) {
      int i = m->mbar_rowidx[p];
      dyn_ent(t, written, (size_t)(m->dyn.mbar + p), &L[i][j]);
      snprintf(name, sizeof name, "L%d_%d", i, j);
      if (!L[i][j].z) own(g, &L[i][j], name);
    }
  /* the dense kernel of la.c: cj[i] -= ljk ck[i] for k < j, i >= j; the pivot
   * d = sqrt(cj[j]), dinv = 1/d, cj[i] *= dinv below it */
  for (int j = 0; j < N; j++) {
    for (int k = 0; k < j; k++)
      for (int i = j; i < N; i++) {
        snprintf(name, sizeof name, "L%d_%d", i, j);
        sub_prod(g, &L[i][j], name, &L[j][k], &L[i][k]);
      }
    snprintf(name, sizeof name, "L%d_%d", j, j);
    own(g, &L[j][j], name);   /* (a zero pivot fails the test below) */
    fprintf(f, "  if (!(%s > 0.0)) return 1;\n", L[j][j].s);
    fprintf(f, "  %s = sqrt(%s);\n  const double v%d = 1.0 / %s;\n", L[j][j].s, L[j][j].s, j,
            L[j][j].s);
    for (int i = j + 1; i < N; i++)
      if (!L[i][j].z) fprintf(f, "  %s *= v%d;\n", L[i][j].s, j), g->nstmt++;
    g->nstmt += 3;
  }
  /* the columns [f̄ | D_Rᵀ] and the solve kernel on each */
  for (int c = 0; c <= n; c++)
    for (int k = 0; k < N; k++) {
      size_t o = c == 0 ? (size_t)(m->dyn.fbar + k) : (size_t)m->dyn.D + (size_t)R[c - 1] * N + k;
      dyn_ent(t, written, o, &Bc[c][k]);
      if (c > 0) Dm[c - 1][k] = Bc[c][k];
    }
  for (int c = 0; c <= n; c++) {
    ent *b = Bc[c];
    for (int k = 0; k < N; k++) {   /* L y = b: y = b_k dinv_k; b_i -= l_ik y */
      if (b[k].z) continue;
      snprintf(name, sizeof name, "b%d_%d", c, k);
      own(g, &b[k], name);
      fprintf(f, "  %s = %s * v%d;\n", b[k].s, b[k].s, k);
      g->nstmt++;
      for (int i = k + 1; i < N; i++) {
        snprintf(name, sizeof name, "b%d_%d", c, i);
        if (!b[i].z && !L[i][k].z) own(g, &b[i], name);
        sub_prod(g, &b[i], name, &L[i][k], &b[k]);
      }
    }
    for (int k = N - 1; k >= 0; k--) {   /* Lᵀ x = y: s = b_k − Σ l_ik b_i; b_k = s dinv_k */
      snprintf(name, sizeof name, "b%d_%d", c, k);
      for (int i = k + 1; i < N; i++) {
        if (!b[k].z && !L[i][k].z && !b[i].z) own(g, &b[k], name);
        sub_prod(g, &b[k], name, &L[i][k], &b[i]);
      }
      if (!b[k].z) fprintf(f, "  %s = %s * v%d;\n", b[k].s, b[k].s, k), g->nstmt++;
    }
  }
  /* S = D_R Y (s = 0; s += D_ik Y_jk), then mbd_dense_chol on its lower
   * triangle (F) */
  for (int i = 0; i < n; i++)
    for (int j = 0; j <= i; j++) {
      int first = 1;
      fprintf(f, "  double S%d_%d = 0.0", i, j);
      for (int k = 0; k < N; k++) {
        if (Dm[i][k].z || Bc[1 + j][k].z) continue;
        if (first) fprintf(f, " + %s * %s;\n", Dm[i][k].s, Bc[1 + j][k].s), first = 0;
        else fprintf(f, "  S%d_%d += %s * %s;\n", i, j, Dm[i][k].s, Bc[1 + j][k].s);
        g->nstmt++;
      }
      if (first) fprintf(f, ";\n");
      fprintf(f, "  double F%d_%d = S%d_%d;\n", i, j, i, j);
      g->nstmt += 2;
    }
  for (int j = 0; j < n; j++) {
    for (int k = 0; k < j; k++) fprintf(f, "  F%d_%d -= F%d_%d * F%d_%d;\n", j, j, j, k, j, k);
    fprintf(f, "  if (!(F%d_%d > 0.0)) return 1;\n  F%d_%d = sqrt(F%d_%d);\n", j, j, j, j, j, j);
    for (int i = j + 1; i < n; i++) {
      for (int k = 0; k < j; k++) fprintf(f, "  F%d_%d -= F%d_%d * F%d_%d;\n", i, j, i, k, j, k);
      fprintf(f, "  F%d_%d = F%d_%d / F%d_%d;\n", i, j, i, j, j, j);
    }
    g->nstmt += 2 + (long)(n - j) * (j + 1);
  }
  /* r = −D2_R − D_R B0; F Fᵀ λ = r (mbd_dense_chol_solve) */
  for (int i = 0; i < n; i++) {
    ent d2;
    dyn_ent(t, written, (size_t)(m->dyn.D2 + R[i]), &d2);
    fprintf(f, "  double r%d = -(%s);\n", i, d2.s);
    for (int k = 0; k < N; k++)
      if (!Dm[i][k].z && !Bc[0][k].z) fprintf(f, "  r%d -= %s * %s;\n", i, Dm[i][k].s, Bc[0][k].s);
    g->nstmt += 1 + N;
  }
  for (int i = 0; i < n; i++) {
    for (int k = 0; k < i; k++) fprintf(f, "  r%d -= F%d_%d * r%d;\n", i, i, k, k);
    fprintf(f, "  r%d = r%d / F%d_%d;\n", i, i, i, i);
  }
  for (int i = n - 1; i >= 0; i--) {
    for (int k = i + 1; k < n; k++) fprintf(f, "  r%d -= F%d_%d * r%d;\n", i, k, i, k);
    fprintf(f, "  r%d = r%d / F%d_%d;\n", i, i, i, i);
  }
  g->nstmt += (long)n * (n + 1);
  /* q̈ = B0 + Σ B_i λ_i */
  for (int k = 0; k < N; k++) {
    fprintf(f, "  double a%d = %s;\n", k, Bc[0][k].z ? "0.0" : Bc[0][k].s);
    for (int i = 0; i < n; i++)
      if (!Bc[1 + i][k].z) fprintf(f, "  a%d += %s * r%d;\n", k, Bc[1 + i][k].s, i);
    g->nstmt += 1 + n;
  }
  /* one finiteness test over everything the general path checks */
  fprintf(f, "  double chk = 0.0;\n");
  fprintf(f, "  for (int i = 0; i < %d; i++) chk += in[i];\n", 2 * N);
  fprintf(f, "  for (int i = 0; i < %d; i++) chk += dyn[%d + i];\n", m->mbar_nnz, m->dyn.mbar);
  fprintf(f, "  for (int i = 0; i < %d; i++) chk += dyn[%d + i];\n", N, m->dyn.fbar);
  for (int i = 0; i < n; i++) {
    fprintf(f, "  chk += dyn[%d] + dyn[%d];\n", m->dyn.g + R[i], m->dyn.D2 + R[i]);
    fprintf(f, "  for (int k = 0; k < %d; k++) chk += dyn[%d + k];\n", N, m->dyn.D + R[i] * N);
  }
  for (int k = 0; k < N; k++) fprintf(f, "  chk += a%d;\n", k);
  fprintf(f, "  if (!isfinite(chk)) return 1;\n");
  g->nstmt += 8 + 2 * N + 3 * n;
  /* the state the general path leaves */
  for (int j = 0; j < N; j++) {
    fprintf(f, "  dinv[%d] = v%d;\n", j, j);
    for (int i = j; i < N; i++) fprintf(f, "  a[%d] = %s;\n", i + j * N, L[i][j].z ? "0.0" : L[i][j].s);
  }
  for (int c = 0; c <= n; c++)
    for (int k = 0; k < N; k++) fprintf(f, "  B[%d] = %s;\n", c * N + k, Bc[c][k].z ? "0.0" : Bc[c][k].s);
  for (int i = 0; i < n; i++)
    for (int j = 0; j <= i; j++) {
      fprintf(f, "  S[%d] = F%d_%d;\n", i + j * n, i, j);
      if (j < i) fprintf(f, "  S[%d] = S%d_%d;\n", j + i * n, i, j);
    }
  for (int k = 0; k < N; k++) fprintf(f, "  qdd[%d] = a%d;\n", k, k);
  for (int i = 0; i < n; i++) fprintf(f, "  lam[%d] = r%d;\n  rows[%d] = %d;\n", i, i, i, R[i]);
  for (int k = 0; k < m->ncomp; k++) {   /* λ on every component: 0 off the mode's rows */
    int i = 0;
    while (i < n && R[i] != k) i++;
    if (i < n) fprintf(f, "  lambda[%d] = r%d;\n", k, i);
    else fprintf(f, "  lambda[%d] = 0.0;\n", k);
  }
  g->nstmt += (long)N * N + (long)(n + 1) * N + (long)n * n + N + 2 * n + m->ncomp;
  fprintf(f, "  return 0;\n}\n\n");
}

static int popcount(unsigned x)
{
  int c = 0;
  for (; x; x &= x - 1) c++;
  return c;
}

int mbd_fwd_emit_c(FILE *f, const mbd_model *m, unsigned **masks, size_t *nmasks, mbd_err *err)
{
  const mbd_tape *t = m->tape_dyn;
  unsigned char *written;
  fwdgen g;
  *masks = NULL;
  *nmasks = 0;
  if (!t || m->nq < 1 || m->nq > FWD_MAX_NQ || m->mass_singular || m->nc > FWD_MAX_NC ||
      mbd_la_choose(m->nq, m->mbar_nnz) != MBD_LA_DENSE)
    return MBD_OK;
  unsigned nmode = 1u << m->nc;
  if (!(written = mbd_calloc(t->n_out + 1, 1)) || !(*masks = mbd_calloc(nmode, sizeof **masks))) {
    mbd_free(written);
    return mbd_err_set(err, MBD_ENOMEM, "codegen: out of memory");
  }
  for (size_t i = 0; i < t->n_instr; i++) {
    size_t d = (size_t)t->ins[i].dst;
    if (d >= t->n_in && d < t->n_in + t->n_out) written[d - t->n_in] = 1;
    if (t->ins[i].op == T_SINCOS) {   /* SINCOS writes b too */
      size_t b = (size_t)t->ins[i].b;
      if (b >= t->n_in && b < t->n_in + t->n_out) written[b - t->n_in] = 1;
    }
  }
  for (size_t i = 0; i < t->n_fix; i++) written[t->fix[2 * i]] = 1;
  memset(&g, 0, sizeof g);
  g.f = f;
  g.nq = m->nq;
  fprintf(f, "/* forward dynamics per contact mode (libmbd/tape/fwdgen.c) */\n");
  for (int pc = 0; pc <= m->nc; pc++)
    for (unsigned mask = 0; mask < nmode; mask++) {
      int R[FWD_MAX_ROWS], n = 0, ok = 1;
      if (popcount(mask) != pc) continue;
      for (int c = 0; c < m->nc && ok; c++)
        if (mask & (1u << c))
          for (int k = 0; k < m->contacts[c].ncomp; k++) {
            if (n >= m->nq) { ok = 0; break; }
            R[n++] = m->contacts[c].comp0 + k;
          }
      if (!ok) continue;
      /* a rough size of the mode: the factorisation, the n + 1 solves, S */
      long est = (long)m->nq * m->nq * m->nq / 3 + (long)(n + 1) * m->nq * m->nq +
                 (long)n * n * (m->nq + n);
      if (g.nstmt + est > FWD_BUDGET) continue;
      emit_mode(&g, m, t, written, mask, R, n);
      (*masks)[(*nmasks)++] = mask;
    }
  mbd_free(written);
  return MBD_OK;
}
