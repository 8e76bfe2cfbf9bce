/* libmbd/util/err.h — return codes and error messages shared by every layer.
 *
 * Convention (as SUNDIALS): 0 is success, > 0 is informational (an event was
 * found, a step was rejected), < 0 is an error.  Functions that can fail take
 * an `mbd_err *` (may be NULL) and fill it with the code and a message that
 * names what went wrong and where (file:line: element: ...).  The list below is
 * the single source of the codes and of mbd_strerror(). */
#ifndef MBD_UTIL_ERR_H
#define MBD_UTIL_ERR_H

#include <stddef.h>

#define MBD_CODES(X)                                                        \
  X(MBD_OK,          0, "success")                                          \
  X(MBD_EVENT,       1, "event located")                                    \
  X(MBD_RETRY,       2, "step rejected, retry with a smaller step")         \
  X(MBD_ENOMEM,     -1, "out of memory")                                    \
  X(MBD_EINVAL,     -2, "invalid argument")                                 \
  X(MBD_EIO,        -3, "input/output error")                               \
  X(MBD_EXML,       -4, "malformed XML")                                    \
  X(MBD_ESCHEMA,    -5, "model does not follow the schema")                 \
  X(MBD_ESYNTAX,    -6, "expression syntax error")                          \
  X(MBD_ENAME,      -7, "unknown, duplicate or circular name")              \
  X(MBD_EMODEL,     -8, "invalid model")                                    \
  X(MBD_ELIMIT,     -9, "limit exceeded")                                   \
  X(MBD_ESINGULAR, -10, "singular or indefinite matrix")                    \
  X(MBD_ENOCONV,   -11, "iteration did not converge")                       \
  X(MBD_ENONFINITE,-12, "non-finite value")                                 \
  X(MBD_ESTEP,     -13, "integration step size underflow")                  \
  X(MBD_ELAPACK,   -14, "LAPACK reported an error")                         \
  X(MBD_ECHOLMOD,  -15, "CHOLMOD reported an error")                        \
  X(MBD_EDOMAIN,   -16, "argument outside the domain of a function")

enum mbd_code {
#define MBD_X_ENUM(name, value, text) name = value,
  MBD_CODES(MBD_X_ENUM)
#undef MBD_X_ENUM
};

#define MBD_ERR_MSG_SIZE 512

typedef struct mbd_err {
  int code;                     /* one of enum mbd_code */
  char msg[MBD_ERR_MSG_SIZE];   /* human-readable, without trailing newline */
} mbd_err;

/* Text of a code ("out of memory"); "unknown error code" for others. */
const char *mbd_strerror(int code);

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
