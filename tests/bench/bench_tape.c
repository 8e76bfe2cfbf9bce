/* tests/bench/bench_tape.c — tape interpreter against hand-written C.
 *
 * Workload: the TMT mass matrix of an N-link planar pendulum chain (N = 6).
 * Joint angles q_k are relative, so link j has the absolute angle
 * phi_j = q_1 + ... + q_j; the point mass m_k sits at the end of link k:
 *   x_k =  sum_{j<=k} l_j sin(phi_j),   y_k = -sum_{j<=k} l_j cos(phi_j).
 * T = d(x, y)/dq comes from mbd_sym_diff and Mbar = T^T diag(m) T is formed
 * symbolically (upper triangle, N(N+1)/2 entries).  The inputs are q, l and m
 * (parameters stay inputs).  The same matrix is written in C with closed-form
 * loops (dx_k/dq_i = sum_{j=i..k} l_j cos phi_j, dy_k/dq_i likewise with sin).
 * Both are timed over many evaluations (best of 5) and must agree to 1e-12;
 * the program exits non-zero otherwise. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "libmbd/sym/sym.h"
#include "libmbd/tape/tape.h"
#include "libmbd/util/err.h"

#define N 6
#define NIN (3 * N)
#define NOUT (N * (N + 1) / 2)
#define NPTS 16
#define EVALS 300000
#define REPEATS 5

#if defined(__GNUC__)
#define NOINLINE __attribute__((noinline))
#else
#define NOINLINE
#endif

/* in = (q[N], l[N], m[N]); out = upper triangle of Mbar, row by row. */
static NOINLINE void hand_mass(const double *in, double *out)
{
  const double *q = in, *l = in + N, *m = in + 2 * N;
  double c[N], s[N], tx[N][N], ty[N][N], phi = 0.0;
  int i, j, k, o = 0;
  for (j = 0; j < N; j++) {
    phi += q[j];
    c[j] = l[j] * cos(phi);
    s[j] = l[j] * sin(phi);
  }
  /* tx[k][i] = d x_k / d q_i = sum_{j=i..k} c_j (0 for i > k). */
  for (k = 0; k < N; k++) {
    double ax = 0.0, ay = 0.0;
    for (i = N - 1; i >= 0; i--) {
      if (i <= k) { ax += c[i]; ay += s[i]; }
      tx[k][i] = i <= k ? ax : 0.0;
      ty[k][i] = i <= k ? ay : 0.0;
    }
  }
  for (i = 0; i < N; i++)
    for (j = i; j < N; j++) {
      double sum = 0.0;
      for (k = j; k < N; k++) sum += m[k] * (tx[k][i] * tx[k][j] + ty[k][i] * ty[k][j]);
      out[o++] = sum;
    }
}

static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Builds Mbar symbolically; returns the tape or NULL. */
static mbd_tape *build(mbd_sym *g, mbd_err *err)
{
  mbd_node in[NIN], *q = in, *l = in + N, *m = in + 2 * N, out[NOUT];
  mbd_node x[N], y[N], tx[N][N], ty[N][N], phi, sx, sy;
  char name[16];
  int i, j, k, o = 0;
  size_t dag;
  double tree;
  mbd_tape *t;

  for (i = 0; i < N; i++) {
    snprintf(name, sizeof name, "q%d", i + 1);
    q[i] = mbd_sym_var(g, name);
  }
  for (i = 0; i < N; i++) {
    snprintf(name, sizeof name, "l%d", i + 1);
    l[i] = mbd_sym_var(g, name);
  }
  for (i = 0; i < N; i++) {
    snprintf(name, sizeof name, "m%d", i + 1);
    m[i] = mbd_sym_var(g, name);
  }
  phi = mbd_sym_const(g, 0.0);
  sx = mbd_sym_const(g, 0.0);
  sy = mbd_sym_const(g, 0.0);
  for (k = 0; k < N; k++) {
    phi = mbd_sym_add(g, phi, q[k]);
    sx = mbd_sym_add(g, sx, mbd_sym_mul(g, l[k], mbd_sym_unary(g, MBD_OP_SIN, phi)));
    sy = mbd_sym_sub(g, sy, mbd_sym_mul(g, l[k], mbd_sym_unary(g, MBD_OP_COS, phi)));
    x[k] = sx;
    y[k] = sy;
  }
  for (k = 0; k < N; k++)
    for (i = 0; i < N; i++) {
      tx[k][i] = mbd_sym_diff(g, x[k], q[i]);
      ty[k][i] = mbd_sym_diff(g, y[k], q[i]);
    }
  for (i = 0; i < N; i++)
    for (j = i; j < N; j++) {
      mbd_node sum = mbd_sym_const(g, 0.0);
      for (k = 0; k < N; k++) {
        mbd_node dot = mbd_sym_add(g, mbd_sym_mul(g, tx[k][i], tx[k][j]),
                                   mbd_sym_mul(g, ty[k][i], ty[k][j]));
        sum = mbd_sym_add(g, sum, mbd_sym_mul(g, m[k], dot));
      }
      out[o++] = sum;
    }
  if (mbd_sym_status(g, err) != MBD_OK) return NULL;
  t = mbd_tape_compile(g, NIN, in, NOUT, out, err);
  if (t && mbd_sym_size(g, NOUT, out, &dag, &tree) == MBD_OK)
    printf("graph: %zu distinct nodes (%.0f as a tree); tape: %zu instructions, %zu work slots\n",
           dag, tree, mbd_tape_n_instr(t), mbd_tape_work_size(t));
  return t;
}

int main(void)
{
  mbd_err err;
  mbd_sym *g = mbd_sym_alloc();
  mbd_tape *t;
  double pts[NPTS][NIN], ref[NOUT], got[NOUT], dout[NOUT], din[NIN], *work;
  double best_tape = INFINITY, best_hand = INFINITY, best_tan = INFINITY, sink = 0.0, worst = 0.0;
  int p, r, i, e;
  unsigned seed = 12345u;

  if (!g) { fprintf(stderr, "bench_tape: out of memory\n"); return 1; }
  t = build(g, &err);
  if (!t) {
    fprintf(stderr, "bench_tape: %s\n", err.msg);
    mbd_sym_free(g);
    return 1;
  }
  work = malloc((2 * mbd_tape_work_size(t) + 1) * sizeof *work);
  if (!work) {
    fprintf(stderr, "bench_tape: out of memory\n");
    mbd_tape_free(t);
    mbd_sym_free(g);
    return 1;
  }

  for (p = 0; p < NPTS; p++)
    for (i = 0; i < NIN; i++) {
      double u;
      seed = seed * 1103515245u + 12345u;
      u = (double)(seed >> 8) / 16777216.0;
      pts[p][i] = i < N ? -1.3 + 2.6 * u : i < 2 * N ? 0.4 + 0.9 * u : 0.7 + 2.1 * u;
    }
  for (i = 0; i < NIN; i++) din[i] = i < N ? 0.3 + 0.1 * i : 0.0;

  /* Same numbers first. */
  for (p = 0; p < NPTS; p++) {
    hand_mass(pts[p], ref);
    mbd_tape_eval(t, pts[p], got, work);
    for (e = 0; e < NOUT; e++) {
      double scale = fabs(ref[e]) > 1.0 ? fabs(ref[e]) : 1.0;
      double d = fabs(got[e] - ref[e]) / scale;
      if (!(d <= worst)) worst = isnan(d) ? INFINITY : d;
    }
  }
  printf("max difference tape vs hand: %.2e (over %d points, %d entries)\n", worst, NPTS, NOUT);
  if (!(worst <= 1e-12)) {
    fprintf(stderr, "bench_tape: tape and hand-written mass matrix differ (%.3e)\n", worst);
    free(work);
    mbd_tape_free(t);
    mbd_sym_free(g);
    return 1;
  }

  for (r = 0; r < REPEATS; r++) {
    double t0, t1;
    t0 = now();
    for (i = 0; i < EVALS; i++) {
      mbd_tape_eval(t, pts[i % NPTS], got, work);
      sink += got[i % NOUT];
    }
    t1 = now();
    if (t1 - t0 < best_tape) best_tape = t1 - t0;
    t0 = now();
    for (i = 0; i < EVALS; i++) {
      hand_mass(pts[i % NPTS], ref);
      sink += ref[i % NOUT];
    }
    t1 = now();
    if (t1 - t0 < best_hand) best_hand = t1 - t0;
    t0 = now();
    for (i = 0; i < EVALS; i++) {
      mbd_tape_eval_tangent(t, pts[i % NPTS], din, got, dout, work);
      sink += dout[i % NOUT];
    }
    t1 = now();
    if (t1 - t0 < best_tan) best_tan = t1 - t0;
  }
  printf("N = %d pendulum mass matrix, %d entries, %d evaluations, best of %d\n", N, NOUT,
         EVALS, REPEATS);
  printf("tape:    %8.1f ns per evaluation\n", 1e9 * best_tape / EVALS);
  printf("hand:    %8.1f ns per evaluation\n", 1e9 * best_hand / EVALS);
  printf("tangent: %8.1f ns per evaluation (values + directional derivative)\n",
         1e9 * best_tan / EVALS);
  printf("tape/hand ratio: %.2f\n", best_tape / best_hand);
  printf("(checksum %.6g)\n", sink);

  free(work);
  mbd_tape_free(t);
  mbd_sym_free(g);
  return 0;
}
