/* libmbd/util/err.c — mbd_strerror() and message formatting. */
#include "libmbd/util/err.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

const char *mbd_strerror(int code)
{
  switch (code) {
#define MBD_X_CASE(name, value, text) case value: return text;
    MBD_CODES(MBD_X_CASE)
#undef MBD_X_CASE
  }
  return "unknown error code";
}

int mbd_err_set(mbd_err *e, int code, const char *fmt, ...)
{
  if (e) {
    va_list ap;
    e->code = code;
    va_start(ap, fmt);
    vsnprintf(e->msg, sizeof e->msg, fmt, ap);
    va_end(ap);
  }
  return code;
}

int mbd_err_prefix(mbd_err *e, const char *fmt, ...)
{
  char head[MBD_ERR_MSG_SIZE], old[MBD_ERR_MSG_SIZE];
  va_list ap;
  if (!e) return MBD_OK;
  memcpy(old, e->msg, sizeof old);
  va_start(ap, fmt);
  vsnprintf(head, sizeof head, fmt, ap);
  va_end(ap);
  {
    size_t hl = strlen(head), ol = strlen(old);
    if (hl > sizeof e->msg - 1) hl = sizeof e->msg - 1;
    if (ol > sizeof e->msg - 1 - hl) ol = sizeof e->msg - 1 - hl;
    memcpy(e->msg, head, hl);
    memcpy(e->msg + hl, old, ol);
    e->msg[hl + ol] = '\0';
  }
  return e->code;
}

void mbd_err_clear(mbd_err *e)
{
  if (e) {
    e->code = MBD_OK;
    e->msg[0] = '\0';
  }
}
