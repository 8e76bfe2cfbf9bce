/* tests/test_prov.c — the provenance of a run (libmbd/prov): SHA-256 against
 * the FIPS 180-4 / NIST test vectors, and mbd_prov_fill for a model: the
 * version, the features, the file's hash, every parameter in effect (the
 * compiled values with a --set override, or a run's values), and the error
 * for a file that cannot be read. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"
#include "tests/tap.h"

#ifndef MBD_SRCDIR
#define MBD_SRCDIR "."
#endif

static void vec(const char *msg, size_t n, const char *want, const char *what)
{
  char hex[65];
  mbd_sha256_hex(msg, n, hex);
  tap_ok(strcmp(hex, want) == 0, "SHA-256 of %s (%s)", what, hex);
}

int main(void)
{
  vec("", 0, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855", "the empty message");
  vec("abc", 3, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad", "\"abc\"");
  /* 56 bytes: the length no longer fits the first block (two padding blocks) */
  vec("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq", 56,
      "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1", "the 56-byte NIST message");
  {
    char *a = malloc(1000000);
    memset(a, 'a', 1000000);
    vec(a, 1000000, "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0", "a million 'a'");
    free(a);
  }

  mbd_err err;
  const char *path = MBD_SRCDIR "/models/compass.xml";
  mbd_spec *s = mbd_xml_load(path, &err);
  const char *set[] = {"gamma=0.0137"};
  mbd_model *m = NULL;
  if (s && mbd_spec_apply_sets(s, 1, set, &err) == MBD_OK) m = mbd_compile(s, &err);
  mbd_spec_free(s);
  if (!tap_ok(m != NULL, "compass.xml compiles with --set gamma=0.0137")) return tap_done();

  mbd_prov p;
  char want[65];
  tap_ok(mbd_sha256_file(path, want, &err) == MBD_OK, "mbd_sha256_file reads the model file");
  tap_ok(mbd_prov_fill(&p, m, NULL, &err) == MBD_OK, "mbd_prov_fill");
  tap_ok(strcmp(p.version, MBD_VERSION) == 0, "version %s", p.version);
  tap_ok(strstr(p.features, "lapack") && strstr(p.features, "cholmod"), "features: %s", p.features);
  tap_ok(strcmp(p.model, m->name) == 0 && strcmp(p.file, path) == 0, "model %s, file %s", p.model, p.file);
  tap_ok(strcmp(p.sha256, want) == 0 && strlen(p.sha256) == 64, "the file's SHA-256 %s", p.sha256);
  int ig = mbd_model_find_p(m, "gamma"), same = p.np == m->np;
  for (int i = 0; same && i < m->np; i++)
    same = strcmp(p.p_names[i], m->p_names[i]) == 0 && p.p_values[i] == m->p_default[i];
  tap_ok(same && ig >= 0 && p.p_values[ig] == 0.0137, "every parameter in effect, gamma = 0.0137 (the override)");
  mbd_prov_free(&p);

  /* a run's values (e.g. a sweep's current point) instead of the compiled ones */
  double *pv = malloc(sizeof(double) * (size_t)m->np);
  for (int i = 0; i < m->np; i++) pv[i] = m->p_default[i] + 0.25 * (i + 1);
  tap_ok(mbd_prov_fill(&p, m, pv, &err) == MBD_OK && p.p_values[ig] == pv[ig] &&
             p.p_values[m->np - 1] == pv[m->np - 1],
         "the values of a run's data when given");
  mbd_prov_free(&p);
  free(pv);

  /* the file gone: an error naming it, nothing to free */
  char *saved = m->file;
  m->file = "/nonexistent/dir/walker.xml";
  int rc = mbd_prov_fill(&p, m, NULL, &err);
  tap_ok(rc == MBD_EIO && strstr(err.msg, "/nonexistent/dir/walker.xml") && p.model == NULL,
         "a model file that cannot be read: MBD_EIO naming it (%s)", err.msg);
  mbd_prov_free(&p);
  m->file = saved;
  tap_ok(mbd_prov_fill(&p, NULL, NULL, &err) == MBD_EINVAL, "no model: MBD_EINVAL");
  mbd_model_free(m);
  return tap_done();
}
