/* tests/bench/bench_load.c — model load time against model size (issue 21,
 * item 14), for two families written by tests/bench/gen_models.c:
 *   pchain  N parameters, each defined in terms of the next one in the file
 *           (p_k = p_{k-1} * 1.0001 + 0.5, written p_N first): parameter
 *           resolution (ordering, substitution, evaluation);
 *   star    a hip (xh, yh, th) with N sibling legs, two feet: the TMT
 *           assembly (M̄ has 4N + 5 stored entries), the tapes, the
 *           mass-matrix check.
 * For every N: the CPU time of the load (XML in memory, mbd_xml_load_memory
 * and mbd_compile; best of REPEATS), then per family the growth exponent,
 * the least-squares slope of log time against log N (1 is linear; the old
 * code gave 3 for the chain and about 2.5 for the star).  Usage:
 *   bench_load [pchain|star] [N ...]  (default: both families, the lists below) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "libmbd/mbd.h"
#include "tests/bench/gen_models.h"

#define REPEATS 3

static const int PCHAIN_N[] = {1000, 2000, 4000, 8000, 10000};   /* 10000: MBD_XML_MAX_ITEMS */
static const int STAR_N[] = {125, 250, 500, 1000, 2000, 4000, 9997}; /* 9997: 10000 joints */

static double cpu_now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Best CPU time of REPEATS loads of the model; -1 on error. */
static double time_load(int star, int n, long *nnz)
{
  char *buf = NULL;
  size_t len = 0;
  FILE *f = open_memstream(&buf, &len);
  double best = -1.0;
  int rc;
  if (!f) return -1.0;
  rc = star ? gen_star(f, n, 1, 2) : gen_pchain(f, n, 1);
  if (fclose(f) != 0 || rc != 0) {
    free(buf);
    return -1.0;
  }
  for (int r = 0; r < REPEATS; r++) {
    mbd_err err;
    double t0 = cpu_now(), t;
    mbd_spec *s = mbd_xml_load_memory(buf, len, star ? "star.xml" : "pchain.xml", &err);
    mbd_model *m = s ? mbd_compile(s, &err) : NULL;
    t = cpu_now() - t0;
    mbd_spec_free(s);
    if (!m) {
      fprintf(stderr, "bench_load: %s %d: %s\n", star ? "star" : "pchain", n, err.msg);
      free(buf);
      return -1.0;
    }
    *nnz = m->mbar_nnz;
    mbd_model_free(m);
    if (best < 0.0 || t < best) best = t;
  }
  free(buf);
  return best;
}

static void family(int star, int count, const int *sizes)
{
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int k = 0;
  printf("%s: %s\n", star ? "star" : "pchain",
         star ? "hip xh, yh, th + N sibling legs, 2 feet" : "N parameters, each using the next one in the file");
  printf("  %8s  %12s  %10s  %14s\n", "N", "load CPU s", "M̄ entries", "us per item");
  for (int i = 0; i < count; i++) {
    long nnz = 0;
    double t = time_load(star, sizes[i], &nnz);
    if (t < 0.0) continue;
    printf("  %8d  %12.4f  %10ld  %14.2f\n", sizes[i], t, nnz, 1e6 * t / sizes[i]);
    fflush(stdout);
    if (t > 0.0) {
      double x = log((double)sizes[i]), y = log(t);
      sx += x;
      sy += y;
      sxx += x * x;
      sxy += x * y;
      k++;
    }
  }
  if (k >= 2)
    printf("  growth exponent (slope of log time vs log N over %d sizes): %.2f\n\n", k,
           (k * sxy - sx * sy) / (k * sxx - sx * sx));
  else
    printf("  growth exponent: fewer than 2 sizes\n\n");
}

int main(int argc, char **argv)
{
  int only = -1, n = 0, sizes[64];
  if (argc > 1) {
    if (strcmp(argv[1], "pchain") == 0) only = 0;
    else if (strcmp(argv[1], "star") == 0) only = 1;
    else {
      fprintf(stderr, "usage: bench_load [pchain|star] [N ...]\n");
      return 2;
    }
    for (int i = 2; i < argc && n < 64; i++) sizes[n++] = atoi(argv[i]);
  }
  printf("bench_load: model load time (XML + compile, CPU, best of %d)\n\n", REPEATS);
  if (only != 1)
    family(0, n ? n : (int)(sizeof PCHAIN_N / sizeof *PCHAIN_N), n ? sizes : PCHAIN_N);
  if (only != 0) family(1, n ? n : (int)(sizeof STAR_N / sizeof *STAR_N), n ? sizes : STAR_N);
  return 0;
}
