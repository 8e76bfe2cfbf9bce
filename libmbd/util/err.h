/* libmbd/util/err.h — return codes and error messages shared by every layer.
 *
 * Convention (as SUNDIALS): 0 is success, > 0 is informational (an event was
 * found, a step was rejected), < 0 is an error.  Functions that can fail take
 * an `mbd_err *` (may be NULL) and fill it with the code and a message that
 * names what went wrong and where (file:line: element: ...).  The list of
 * codes, MBD_CODES in libmbd/mbd.h, is the single source of the codes and of
 * mbd_strerror(). */
#ifndef MBD_UTIL_ERR_H
#define MBD_UTIL_ERR_H

#include <stddef.h>

/* The codes (the X-macro list MBD_CODES that also backs mbd_strerror), the
 * mbd_err struct and mbd_strerror() are part of the public API: they are
 * declared in libmbd/mbd.h. */
#define MBD_ERR_H_INCLUDING 1
#include "libmbd/mbd.h"
#undef MBD_ERR_H_INCLUDING

/* Fill *e (if not NULL) with code and a printf-style message; returns code. */
int mbd_err_set(mbd_err *e, int code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Prefix the existing message of *e with printf-style context (e.g. the file
 * and line); returns e->code.  No-op when e is NULL. */
int mbd_err_prefix(mbd_err *e, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Reset *e to MBD_OK with an empty message. */
void mbd_err_clear(mbd_err *e);

#endif
