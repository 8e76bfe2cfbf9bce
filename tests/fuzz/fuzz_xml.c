/* tests/fuzz/fuzz_xml.c — libFuzzer harness for the model loader:
 * bytes -> mbd_xml_load_memory -> mbd_compile -> mbd_data_alloc ->
 * mbd_initial_state, then everything is freed.  Every failure must be an
 * error code with a message; anything else (crash, leak, UB, a NULL result
 * without a message) is a finding.  Also linked into tests/test_fuzz_replay
 * (built with gcc) to replay the corpus in `make check`. */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include "libmbd/mbd.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* A failure must come with a code < 0 and a non-empty message. */
static void need_msg(int code, const mbd_err *e)
{
  if (code >= 0 || e->msg[0] == '\0') abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
  mbd_err err;
  mbd_spec *s;
  mbd_model *m;
  mbd_data *d;
  int rc;

  err.code = 0;
  err.msg[0] = '\0';
  s = mbd_xml_load_memory((const char *)data, size, "fuzz.xml", &err);
  if (!s) {
    need_msg(err.code, &err);
    return 0;
  }
  err.msg[0] = '\0';
  m = mbd_compile(s, &err);
  mbd_spec_free(s);
  if (!m) {
    need_msg(err.code, &err);
    return 0;
  }
  err.msg[0] = '\0';
  d = mbd_data_alloc(m, &err);
  if (!d) {
    need_msg(err.code, &err);
    mbd_model_free(m);
    return 0;
  }
  err.msg[0] = '\0';
  rc = mbd_initial_state(m, d, &err);
  if (rc < 0) need_msg(rc, &err);
  mbd_data_free(d);
  mbd_model_free(m);
  return 0;
}
