/* libmbd/prov/prov.h — the provenance of a run: what the library can say of
 * how a result was made: its version and build features, the model's name,
 * the file it was read from and the SHA-256 of that file's bytes, and every
 * parameter value in effect (the defaults and the --set overrides as
 * compiled, or the values a run's data holds).  mbd-run writes it, with the
 * command and its options, into every output (mbd-run/record.h); a binding
 * attaches it to what it returns.
 *
 *   mbd_prov p;
 *   if (mbd_prov_fill(&p, m, NULL, &err) == MBD_OK) { ... p.sha256 ...; }
 *   mbd_prov_free(&p);
 */
#ifndef MBD_PROV_PROV_H
#define MBD_PROV_PROV_H

#include <stddef.h>

#include "libmbd/compile/model.h"
#include "libmbd/util/err.h"

typedef struct mbd_prov {
  char version[32];     /* MBD_VERSION of the library that ran */
  char features[128];   /* the build's features, space separated: "lapack cholmod openmp" */
  char *model;          /* the model's name (owned) */
  char *file;           /* the file it was read from, as given (m->file; owned) */
  char sha256[65];      /* SHA-256 of the file's bytes, 64 lower-case hex digits */
  int np;
  char **p_names;       /* np parameter names (owned) */
  double *p_values;     /* np values in effect */
} mbd_prov;

/* Fill p for a run of m: p_values from p (np values, e.g. a run's
 * mbd_data.p) or, when p is NULL, the compiled values (m->p_default: the
 * defaults with the --set overrides).  The model file m->file is read again
 * to hash it.  MBD_EIO (the file cannot be read; the message names it) or
 * MBD_ENOMEM; on error p holds nothing to free. */
int mbd_prov_fill(mbd_prov *prov, const mbd_model *m, const double *p, mbd_err *err);
void mbd_prov_free(mbd_prov *prov);

/* SHA-256 (FIPS 180-4) of n bytes as 64 hex digits; of a file's bytes:
 * MBD_EIO with a message if it cannot be read */
void mbd_sha256_hex(const void *data, size_t n, char hex[65]);
int mbd_sha256_file(const char *path, char hex[65], mbd_err *err);

/* the build's features (as mbd_prov.features) */
const char *mbd_build_features(void);

#endif
