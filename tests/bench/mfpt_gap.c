/* tests/bench/mfpt_gap.c — where the Markov chain's MFPT of the compass
 * walker (models/compass.xml) loses steps against Monte Carlo: the chain's
 * two discretisations, the K height slices and the mesh, taken one at a
 * time by simulation (doc/tutorial.md, the compass walker's gap).
 *
 * Every mode walks W walkers from v* with the maps of mbd-run mfpt
 * (Dormand–Prince at 1e-10, the same step judgement) and prints their mean
 * first-passage time with its standard error:
 *   mc      heights N(0, σ²): plain Monte Carlo (as mbd_mfpt_mc)
 *   slices  heights drawn uniformly from the K slices' conditional means
 *           (mbd_mfpt_heights): the chain's heights, no mesh
 *   median  ... from the slices' medians instead
 *   chain   slice heights, and after every step the point reached is moved
 *           to one corner of its mesh cell with the multilinear weights as
 *           probabilities: the chain's own random process (its MFPT from v*
 *           with --exact-steps 1), leaving the mesh ends the walk
 *   mesh    normal heights, the mesh as in chain: the mesh alone
 *   clamp   as mesh, a point outside the mesh clamped onto its box
 *   nearest slice heights, the point moved to its cell's nearest vertex
 * The mesh is mbd-run mfpt's: along the section variables, laid around the
 * states of a 200-walker pilot (seed 1, 100 steps at most), N vertices an
 * axis.  Heights and corners come from hashes of (seed, walker, step), so
 * the result does not depend on the thread count; walks are cut at 400
 * steps (censored, reported).
 *
 *   mfpt_gap MODE SIGMA K N WALKERS [SEED]   (SEED default 7) */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "libmbd/gait/basin.h"
#include "libmbd/gait/mfpt.h"
#include "libmbd/mbd.h"
#include "libmbd/tape/codegen.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

#define MAX_T 400
#define NT 2

static uint64_t mix64(uint64_t z)
{
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/* a uniform in (0, 1) from (a, b, c), independent of mbd_mfpt_normal's */
static double uni(uint64_t a, uint64_t b, uint64_t c)
{
  uint64_t k = mix64(mix64(mix64(a ^ 0x5bd1e995u) ^ b) ^ c);
  return ((double)(k >> 11) + 0.5) * 0x1.0p-53;
}

static int step(mbd_gait *g, const double *v, double hp, double h, double *sv)
{
  mbd_step_info info;
  mbd_err e;
  memset(&e, 0, sizeof e);
  return mbd_gait_map_floor(g, v, hp, h, sv, &info, &e) == MBD_OK && info.outcome == MBD_OUT_COMPLETED;
}

/* the cell of v: its first vertex's indices and the fractions; 0 outside */
static int locate(const mbd_mfpt_mesh *mh, const double *v, int clamp, int *ii, double *f)
{
  int nv = mh->nv;
  for (int i = 0; i < nv; i++) {
    double z = 0.0;
    for (int k = 0; k < nv; k++) z += mh->U[k + i * nv] * (v[k] - mh->c[k]);
    const double *zz = mh->z[i];
    int n = mh->n[i], lo = 0, hi = n - 1;
    if (clamp && isfinite(z)) z = fmin(fmax(z, zz[0]), zz[n - 1]);
    if (!(z >= zz[0] && z <= zz[n - 1])) return 0;
    while (hi - lo > 1) {
      int mid = (lo + hi) / 2;
      if (zz[mid] <= z) lo = mid;
      else hi = mid;
    }
    ii[i] = lo;
    f[i] = (z - zz[lo]) / (zz[lo + 1] - zz[lo]);
  }
  return 1;
}

static void vertex(const mbd_mfpt_mesh *mh, const int *ii, double *v)
{
  int nv = mh->nv;
  for (int k = 0; k < nv; k++) {
    double s = mh->c[k];
    for (int i = 0; i < nv; i++) s += mh->U[k + i * nv] * mh->z[i][ii[i]];
    v[k] = s;
  }
}

int main(int argc, char **argv)
{
  static const char *const modes[] = {"mc", "slices", "median", "chain", "mesh", "clamp", "nearest"};
  enum { MC, SLICES, MEDIAN, CHAIN, MESH, CLAMP, NEAREST, N_MODES };
  int mode = -1;
  if (argc >= 6)
    for (int i = 0; i < N_MODES; i++)
      if (strcmp(argv[1], modes[i]) == 0) mode = i;
  if (mode < 0 || argc > 7) {
    fprintf(stderr, "usage: mfpt_gap mc|slices|median|chain|mesh|clamp|nearest SIGMA K N WALKERS [SEED]\n");
    return 2;
  }
  double sigma = atof(argv[2]);
  int K = atoi(argv[3]), cells = atoi(argv[4]);
  long W = atol(argv[5]);
  uint64_t seed = argc > 6 ? strtoull(argv[6], NULL, 10) : 7;
  if (!(sigma > 0.0) || K < 1 || K > 1000 || cells < 2 || cells > MBD_MFPT_MAX_N || W < 1) {
    fprintf(stderr, "mfpt_gap: needs SIGMA > 0, K 1 to 1000, N 2 to %d, WALKERS >= 1\n", MBD_MFPT_MAX_N);
    return 2;
  }
  char path[4096];
  mbd_err err;
  const char *src = getenv("MBD_SRCDIR");
  snprintf(path, sizeof path, "%s/models/compass.xml", src ? src : MBD_SRCDIR);
  mbd_model *m = mbd_model_load(path, 0, NULL, &err);
  if (!m) {
    fprintf(stderr, "mfpt_gap: %s\n", err.msg);
    return 1;
  }
  mbd_codegen_mode cm;
  int used = 0;
  if (mbd_codegen_mode_parse("auto", &cm) != 0 || mbd_model_codegen(m, cm, 1e9, &used, NULL, &err) != MBD_OK) {
    fprintf(stderr, "mfpt_gap: codegen: %s\n", err.msg);
    return 1;
  }
  mbd_gait_opts o, co;
  mbd_gait_opts_default(&o);
  mbd_gait *g = mbd_gait_alloc(m, &o, &err), *G[NT] = {0};
  double vs[MBD_GAIT_MAX_NV];
  mbd_fp_result fp;
  memcpy(vs, m->section.guess, 3 * sizeof(double));
  if (!g || mbd_gait_fixedpoint(g, vs, &fp, NULL, NULL, &err) != MBD_OK || !fp.fixed) {
    fprintf(stderr, "mfpt_gap: no fixed point: %s\n", err.msg);
    return 1;
  }
  co = o;
  mbd_basin_integrator_default(&co.sim, 1e-8);
  int nv = mbd_gait_nv(g);
  double *h = malloc((size_t)K * sizeof *h), *hm = malloc((size_t)K * sizeof *hm);
  if (!h || !hm) return 1;
  mbd_mfpt_heights(sigma, K, h);
  for (int j = 0; j < K; j++) {   /* the slice's median Φ⁻¹((j + ½)/K), by bisection */
    double q = (j + 0.5) / K, a = -40.0, b = 40.0;
    for (int it = 0; it < 200; it++) {
      double mid = 0.5 * (a + b);
      if (0.5 * erfc(-mid / sqrt(2.0)) < q) a = mid;
      else b = mid;
    }
    hm[j] = sigma * 0.5 * (a + b);
  }
  mbd_mfpt_mesh mh;
  int meshed = mode >= CHAIN;
  if (meshed) {
    mbd_mfpt_mc_spec ps = {sigma, 200, 100, 1, NT, 1, NULL};
    mbd_mfpt_mc_result pr;
    if (mbd_mfpt_mc(m, &co, NULL, vs, &ps, &pr, NULL, NULL, NULL, NULL, &err) != MBD_OK ||
        mbd_mfpt_mesh_from_mc(&pr, nv, 0, 0.0, cells, &mh, &err) != MBD_OK) {
      fprintf(stderr, "mfpt_gap: mesh: %s\n", err.msg);
      return 1;
    }
    mbd_mfpt_mc_result_free(&pr);
  }
  for (int t = 0; t < NT; t++)
    if (!(G[t] = mbd_gait_alloc(m, &co, &err))) {
      fprintf(stderr, "mfpt_gap: %s\n", err.msg);
      return 1;
    }
  static long fallat[MAX_T + 1], alive[MAX_T + 1];
  long left = 0, censored = 0;
  double sumT = 0.0, sumT2 = 0.0;
#ifdef _OPENMP
#pragma omp parallel for num_threads(NT) schedule(dynamic, 16) reduction(+ : sumT, sumT2, left, censored)
#endif
  for (long w = 0; w < W; w++) {
    int th = 0;
#ifdef _OPENMP
    th = omp_get_thread_num();
#endif
    double v[MBD_GAIT_MAX_NV], sv[MBD_GAIT_MAX_NV], hp = 0.0;
    int T = 0, ended = 0;
    memcpy(v, vs, sizeof v);
    for (int k = 1; k <= MAX_T && !ended; k++) {
      double hh;
      if (mode == MC || mode == MESH || mode == CLAMP) hh = sigma * mbd_mfpt_normal(seed, (uint64_t)w, (uint64_t)k);
      else {
        int j = (int)(uni(seed, (uint64_t)w, (uint64_t)k * 8) * K);
        hh = mode == MEDIAN ? hm[j < K ? j : K - 1] : h[j < K ? j : K - 1];
      }
      T = k;
#ifdef _OPENMP
#pragma omp atomic
#endif
      alive[k]++;
      if (!step(G[th], v, hp, hh, sv)) ended = 1;
      else if (meshed) {
        int ii[MBD_MFPT_MAX_NV];
        double f[MBD_MFPT_MAX_NV];
        if (!locate(&mh, sv, mode == CLAMP, ii, f)) {
          left++;
          ended = 1;
        } else {
          for (int i = 0; i < nv; i++)
            if (mode == NEAREST ? f[i] >= 0.5 : uni(seed, (uint64_t)w, (uint64_t)k * 8 + 1 + (uint64_t)i) < f[i])
              ii[i]++;
          vertex(&mh, ii, sv);
        }
      }
      if (ended) {
#ifdef _OPENMP
#pragma omp atomic
#endif
        fallat[k]++;
      }
      hp = hh;
      memcpy(v, sv, sizeof v);
    }
    if (!ended) censored++;
    sumT += T;
    sumT2 += (double)T * T;
  }
  double mean = sumT / W, sd = sqrt(fmax(0.0, sumT2 / W - mean * mean));
  printf("%s sigma = %g K = %d N = %d: MFPT %.3f +- %.3f (%ld walkers, seed %llu; %ld left the mesh, %ld censored)\n",
         modes[mode], sigma, K, cells, mean, sd / sqrt((double)W), W, (unsigned long long)seed, left, censored);
  printf("  hazard, steps 1-8:");
  for (int k = 1; k <= 8; k++) printf(" %.3f", alive[k] ? (double)fallat[k] / alive[k] : 0.0);
  printf("\n");
  for (int t = 0; t < NT; t++) mbd_gait_free(G[t]);
  mbd_gait_free(g);
  mbd_model_free(m);
  free(h);
  free(hm);
  return 0;
}
