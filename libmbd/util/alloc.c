/* libmbd/util/alloc.c — malloc wrappers with a failure-injection counter. */
#include "libmbd/util/alloc.h"

#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

static long fail_at;     /* 0: never; else fail when count reaches it */
static int fail_sticky;
static _Atomic long count;   /* atomic: parallel sweeps allocate lazily in threads */

static int should_fail(void)
{
  long c = ++count;
  if (fail_at == 0) return 0;
  if (c == fail_at) return 1;
  return fail_sticky && c > fail_at;
}

long mbd_alloc_fail_after(long n, int sticky)
{
  long made = count;
  count = 0;
  fail_at = n;
  fail_sticky = sticky;
  return made;
}

void *mbd_malloc(size_t size)
{
  if (should_fail()) return NULL;
  return malloc(size ? size : 1);
}

void *mbd_calloc(size_t n, size_t size)
{
  if (should_fail()) return NULL;
  return calloc(n ? n : 1, size ? size : 1);
}

void *mbd_realloc(void *ptr, size_t size)
{
  if (should_fail()) return NULL;
  return realloc(ptr, size ? size : 1);
}

void mbd_free(void *ptr) { free(ptr); }

char *mbd_strndup(const char *s, size_t n)
{
  char *d;
  if (!s) return NULL;
  d = mbd_malloc(n + 1);
  if (!d) return NULL;
  memcpy(d, s, n);
  d[n] = '\0';
  return d;
}

char *mbd_strdup(const char *s)
{
  return s ? mbd_strndup(s, strlen(s)) : NULL;
}
