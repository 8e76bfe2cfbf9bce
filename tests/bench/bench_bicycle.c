/* tests/bench/bench_bicycle.c — the spatial engine's cost on the Whipple
 * benchmark bicycle (issue 14 item 9), as ratios to the compass walker in
 * the same run:
 *   1. one evaluation of the forward dynamics (mbd_forward: the tape, the
 *      factorisation of M̄, the Schur complement over the enforced rows) at
 *      the model's <initial> state, bicycle / compass;
 *   2. the whole process `mbd-run linearize models/bicycle.xml --coords
 *      roll,steer` against `mbd-run linearize models/compass.xml` (fork/exec,
 *      best and median of 15);
 *   3. the symbolic generation of the bicycle (load + compile, the time
 *      mbd-run info reports), best of 15 — the bound is 50 ms.
 * Speed is measured here, never in the tests. */
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "libmbd/mbd.h"

static double now(void)
{
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int cmp_d(const void *a, const void *b)
{
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static const char *path(const char *rel, char *buf, size_t n)
{
  const char *src = getenv("MBD_SRCDIR");
  snprintf(buf, n, "%s/%s", src ? src : MBD_SRCDIR, rel);
  return buf;
}

/* ns per mbd_forward at the <initial> state (best of 5 batches) */
static double forward_ns(const char *rel)
{
  char p[4096];
  mbd_err err;
  mbd_model *m = mbd_model_load(path(rel, p, sizeof p), 0, NULL, &err);
  mbd_data *d = m ? mbd_data_alloc(m, &err) : NULL;
  if (!d || mbd_initial_state(m, d, &err) != MBD_OK) {
    fprintf(stderr, "%s: %s\n", rel, err.msg);
    exit(1);
  }
  double best = 1e300;
  for (int b = 0; b < 5; b++) {
    int n = 20000;
    double t0 = now();
    for (int i = 0; i < n; i++) {
      d->dyn_valid = 0;
      d->qd[0] += 1e-300;   /* a new state each time, as in an integration */
      if (mbd_forward(m, d, &err) != MBD_OK) {
        fprintf(stderr, "%s: %s\n", rel, err.msg);
        exit(1);
      }
    }
    double t = (now() - t0) / n;
    if (t < best) best = t;
  }
  mbd_data_free(d);
  mbd_model_free(m);
  return 1e9 * best;
}

/* wall time of one process run: argv[0] is the program */
static double run_once(char *const argv[])
{
  double t0 = now();
  pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    int fd = open("/dev/null", O_WRONLY);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
    }
    execv(argv[0], argv);
    _exit(127);
  }
  int st = 0;
  if (waitpid(pid, &st, 0) < 0 || !WIFEXITED(st) || WEXITSTATUS(st) != 0) return -1;
  return now() - t0;
}

static void process_times(char *const argv[], int n, double *best, double *median)
{
  double t[32];
  for (int i = 0; i < n; i++)
    if ((t[i] = run_once(argv)) < 0) {
      fprintf(stderr, "%s %s %s failed\n", argv[0], argv[1], argv[2]);
      exit(1);
    }
  qsort(t, (size_t)n, sizeof t[0], cmp_d);
  *best = t[0];
  *median = t[n / 2];
}

int main(void)
{
  char bin[4096], pb[4096], pc[4096];
  const char *bd = getenv("MBD_BUILDDIR");
  snprintf(bin, sizeof bin, "%s/mbd-run/mbd-run", bd ? bd : MBD_BUILDDIR);
  double fb = forward_ns("models/bicycle.xml"), fc = forward_ns("models/compass.xml");
  printf("forward dynamics at <initial>: bicycle %.0f ns, compass %.0f ns: ratio %.2f\n", fb, fc, fb / fc);

  char *ab[] = {bin, "linearize", (char *)path("models/bicycle.xml", pb, sizeof pb), "--coords", "roll,steer", NULL};
  char *ac[] = {bin, "linearize", (char *)path("models/compass.xml", pc, sizeof pc), NULL};
  double bb, mb, bc, mc;
  process_times(ab, 15, &bb, &mb);
  process_times(ac, 15, &bc, &mc);
  printf("mbd-run linearize process: bicycle best %.1f ms (median %.1f), compass best %.1f ms (median %.1f): "
         "ratio %.2f (best), %.2f (median)\n", 1e3 * bb, 1e3 * mb, 1e3 * bc, 1e3 * mc, bb / bc, mb / mc);

  double gen = 1e300, ld = 1e300;
  for (int i = 0; i < 15; i++) {
    mbd_err err;
    double t0 = now();
    mbd_model *m = mbd_model_load(pb, 0, NULL, &err);
    double t = now() - t0;
    if (!m) {
      fprintf(stderr, "%s\n", err.msg);
      return 1;
    }
    if (m->gen_seconds < gen) gen = m->gen_seconds;
    if (t < ld) ld = t;
    mbd_model_free(m);
  }
  printf("bicycle: symbolic generation %.2f ms (load and compile %.2f ms; bound 50 ms: %s)\n", 1e3 * gen, 1e3 * ld,
         gen < 0.050 ? "met" : "NOT met");
  return 0;
}
