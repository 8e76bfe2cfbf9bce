/* tests/tap.h — a minimal TAP producer for the unit test programs.
 * Each check prints "ok N - description" or "not ok N - description"; the
 * automake TAP driver counts them.  tap_done() prints the plan and returns the
 * exit status (0 when every check passed). */
#ifndef MBD_TESTS_TAP_H
#define MBD_TESTS_TAP_H

#include <math.h>
#include <stdarg.h>
#include <stdio.h>

static int tap_n, tap_failed;

#if defined(__GNUC__)
__attribute__((format(printf, 2, 3), unused))
#endif
static int tap_ok(int cond, const char *fmt, ...)
{
  va_list ap;
  tap_n++;
  if (!cond) tap_failed++;
  printf("%sok %d - ", cond ? "" : "not ", tap_n);
  va_start(ap, fmt);
  vprintf(fmt, ap);
  va_end(ap);
  printf("\n");
  fflush(stdout);
  return cond;
}

/* |a - b| <= tol * max(1, |b|)  (relative for large values, absolute near 0) */
#if defined(__GNUC__)
__attribute__((unused))
#endif
static int tap_near(double a, double b, double tol, const char *what)
{
  double scale = fabs(b) > 1.0 ? fabs(b) : 1.0;
  int ok = isfinite(a) && isfinite(b) && fabs(a - b) <= tol * scale;
  return tap_ok(ok, "%s: %.17g vs %.17g (tol %.1e)", what, a, b, tol);
}

#if defined(__GNUC__)
__attribute__((unused))
#endif
static void tap_diag(const char *fmt, ...)
{
  va_list ap;
  printf("# ");
  va_start(ap, fmt);
  vprintf(fmt, ap);
  va_end(ap);
  printf("\n");
}

#if defined(__GNUC__)
__attribute__((unused))
#endif
static int tap_done(void)
{
  printf("1..%d\n", tap_n);
  return tap_failed ? 1 : 0;
}

#endif
