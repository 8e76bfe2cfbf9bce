/* libmbd/prov/prov.c — the provenance of a run (prov.h) and SHA-256
 * (FIPS 180-4) for the model file. */
#include "libmbd/prov/prov.h"

#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "libmbd/mbd.h"

/* ---- SHA-256 ---- */

static const uint32_t K256[64] = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};

#define ROR(x, n) (((x) >> (n)) | ((x) << (32 - (n))))

static void sha256_block(uint32_t h[8], const unsigned char *p)
{
  uint32_t w[64], a[8];
  for (int i = 0; i < 16; i++)
    w[i] = (uint32_t)p[4 * i] << 24 | (uint32_t)p[4 * i + 1] << 16 | (uint32_t)p[4 * i + 2] << 8 | p[4 * i + 3];
  for (int i = 16; i < 64; i++) {
    uint32_t s0 = ROR(w[i - 15], 7) ^ ROR(w[i - 15], 18) ^ (w[i - 15] >> 3);
    uint32_t s1 = ROR(w[i - 2], 17) ^ ROR(w[i - 2], 19) ^ (w[i - 2] >> 10);
    w[i] = w[i - 16] + s0 + w[i - 7] + s1;
  }
  memcpy(a, h, sizeof a);
  for (int i = 0; i < 64; i++) {
    uint32_t s1 = ROR(a[4], 6) ^ ROR(a[4], 11) ^ ROR(a[4], 25);
    uint32_t ch = (a[4] & a[5]) ^ (~a[4] & a[6]);
    uint32_t t1 = a[7] + s1 + ch + K256[i] + w[i];
    uint32_t s0 = ROR(a[0], 2) ^ ROR(a[0], 13) ^ ROR(a[0], 22);
    uint32_t mj = (a[0] & a[1]) ^ (a[0] & a[2]) ^ (a[1] & a[2]);
    memmove(a + 1, a, 7 * sizeof a[0]);
    a[4] += t1;
    a[0] = t1 + s0 + mj;
  }
  for (int i = 0; i < 8; i++) h[i] += a[i];
}

void mbd_sha256_hex(const void *data, size_t n, char hex[65])
{
  uint32_t h[8] = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a, 0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  const unsigned char *p = data;
  unsigned char last[128];
  size_t full = n / 64 * 64, rest = n - full;
  for (size_t i = 0; i < full; i += 64) sha256_block(h, p + i);
  memset(last, 0, sizeof last);
  if (rest) memcpy(last, p + full, rest);
  last[rest] = 0x80;
  size_t len = rest + 1 + 8 <= 64 ? 64 : 128;
  uint64_t bits = (uint64_t)n * 8;
  for (int i = 0; i < 8; i++) last[len - 1 - i] = (unsigned char)(bits >> (8 * i));
  sha256_block(h, last);
  if (len == 128) sha256_block(h, last + 64);
  for (int i = 0; i < 8; i++) snprintf(hex + 8 * i, 9, "%08x", (unsigned)h[i]);
}

int mbd_sha256_file(const char *path, char hex[65], mbd_err *err)
{
  FILE *f = fopen(path, "rb");
  unsigned char *buf = NULL;
  size_t n = 0, cap = 0;
  if (!f) return mbd_err_set(err, MBD_EIO, "%s: %s", path, strerror(errno));
  for (;;) {
    if (n == cap) {
      size_t c2 = cap ? 2 * cap : 65536;
      unsigned char *b2 = realloc(buf, c2);
      if (!b2) {
        free(buf);
        fclose(f);
        return mbd_err_set(err, MBD_ENOMEM, "%s: out of memory reading the file", path);
      }
      buf = b2;
      cap = c2;
    }
    size_t got = fread(buf + n, 1, cap - n, f);
    n += got;
    if (got == 0) break;
  }
  int bad = ferror(f);
  fclose(f);
  if (bad) {
    free(buf);
    return mbd_err_set(err, MBD_EIO, "%s: read error", path);
  }
  mbd_sha256_hex(buf, n, hex);
  free(buf);
  return MBD_OK;
}

const char *mbd_build_features(void)
{
  /* LAPACK and CHOLMOD are required by configure; OpenMP when the compiler has it */
#ifdef _OPENMP
  return "lapack cholmod openmp";
#else
  return "lapack cholmod";
#endif
}

static char *prov_strdup(const char *s)
{
  size_t n = strlen(s ? s : "") + 1;
  char *d = malloc(n);
  if (d) memcpy(d, s ? s : "", n);
  return d;
}

void mbd_prov_free(mbd_prov *prov)
{
  if (!prov) return;
  for (int i = 0; prov->p_names && i < prov->np; i++) free(prov->p_names[i]);
  free(prov->p_names);
  free(prov->p_values);
  free(prov->model);
  free(prov->file);
  memset(prov, 0, sizeof *prov);
}

int mbd_prov_fill(mbd_prov *prov, const mbd_model *m, const double *p, mbd_err *err)
{
  memset(prov, 0, sizeof *prov);
  if (!m) return mbd_err_set(err, MBD_EINVAL, "provenance: no model");
  snprintf(prov->version, sizeof prov->version, "%s", MBD_VERSION);
  snprintf(prov->features, sizeof prov->features, "%s", mbd_build_features());
  int rc = mbd_sha256_file(m->file, prov->sha256, err);
  if (rc != MBD_OK) return rc;
  prov->model = prov_strdup(m->name);
  prov->file = prov_strdup(m->file);
  prov->np = m->np;
  prov->p_names = calloc((size_t)(m->np > 0 ? m->np : 1), sizeof *prov->p_names);
  prov->p_values = calloc((size_t)(m->np > 0 ? m->np : 1), sizeof *prov->p_values);
  if (!prov->model || !prov->file || !prov->p_names || !prov->p_values) goto oom;
  for (int i = 0; i < m->np; i++) {
    if (!(prov->p_names[i] = prov_strdup(m->p_names[i]))) goto oom;
    prov->p_values[i] = p ? p[i] : m->p_default[i];
  }
  return MBD_OK;
oom:
  mbd_prov_free(prov);
  return mbd_err_set(err, MBD_ENOMEM, "provenance: out of memory");
}
