/* libmbd/util/alloc.h — the library's only allocator.
 *
 * Every allocation in libmbd goes through these functions, so that tests can
 * make the N-th allocation fail (as the SQLite and CHOLMOD test suites do) and
 * check that each failure is reported and leaks nothing. */
#ifndef MBD_UTIL_ALLOC_H
#define MBD_UTIL_ALLOC_H

#include <stddef.h>

void *mbd_malloc(size_t size);
void *mbd_calloc(size_t count, size_t size);
void *mbd_realloc(void *ptr, size_t size);
void mbd_free(void *ptr);
char *mbd_strdup(const char *s);            /* NULL for NULL */
char *mbd_strndup(const char *s, size_t n);

/* Test hook: the n-th allocation from now (1 = the next one) and, if sticky,
 * every later one fails; n = 0 disables.  Returns the number of allocations
 * made since the last call. */
long mbd_alloc_fail_after(long n, int sticky);

#endif
