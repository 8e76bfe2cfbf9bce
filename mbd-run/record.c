/* mbd-run/record.c — the record of a run in the CSV files --resume reads
 * (see record.h), and SHA-256 (FIPS 180-4) for the model file. */
#include "mbd-run/record.h"

#include <errno.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "mbd-run/cli.h"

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

void cli_sha256_hex(const void *data, size_t n, char hex[65])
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

/* ---- the record ---- */

const char *cli_record_g(double x, char buf[32])
{
  /* the shortest of %.15g, %.16g, %.17g that reads back as x */
  for (int prec = 15; prec <= 17; prec++) {
    snprintf(buf, 32, "%.*g", prec, x);
    if (strtod(buf, NULL) == x) break;
  }
  return buf;
}

void cli_record_init(cli_record *r, const char *cmd)
{
  memset(r, 0, sizeof *r);
  snprintf(r->cmd, sizeof r->cmd, "%s", cmd);
}

void cli_record_free(cli_record *r)
{
  for (int i = 0; i < r->n; i++) {
    free(r->key[i]);
    free(r->val[i]);
  }
  free(r->key);
  free(r->val);
  memset(r, 0, sizeof *r);
}

static const char *lookup(const cli_record *r, const char *key)
{
  for (int i = 0; i < r->n; i++)
    if (strcmp(r->key[i], key) == 0) return r->val[i];
  return NULL;
}

static void put(cli_record *r, const char *key, const char *val)
{
  char clean[2048];
  if (r->n == r->cap) {
    int cap = r->cap ? 2 * r->cap : 32;
    char **k = realloc(r->key, (size_t)cap * sizeof *k);
    if (k) r->key = k;
    char **v = realloc(r->val, (size_t)cap * sizeof *v);
    if (v) r->val = v;
    if (!k || !v) {
      r->oom = 1;
      return;
    }
    r->cap = cap;
  }
  cli_text_quote(val, clean, sizeof clean);   /* one line, printable */
  r->key[r->n] = strdup(key);
  r->val[r->n] = strdup(clean);
  if (!r->key[r->n] || !r->val[r->n]) {
    free(r->key[r->n]);
    free(r->val[r->n]);
    r->oom = 1;
    return;
  }
  r->n++;
}

void cli_record_add(cli_record *r, const char *key, const char *fmt, ...)
{
  char buf[2048];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  put(r, key, buf);
}

int cli_record_model(cli_record *r, const mbd_model *m, const char *path)
{
  FILE *f = fopen(path, "rb");
  char hex[65], key[160], g[32];
  unsigned char *buf = NULL;
  size_t n = 0, cap = 0;
  if (!f) {
    cli_error("%s: %s", path, strerror(errno));
    return -1;
  }
  for (;;) {
    if (n == cap) {
      size_t c2 = cap ? 2 * cap : 65536;
      unsigned char *b2 = realloc(buf, c2);
      if (!b2) {
        free(buf);
        fclose(f);
        cli_error("out of memory");
        return -1;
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
    cli_error("%s: read error", path);
    return -1;
  }
  cli_sha256_hex(buf, n, hex);
  free(buf);
  cli_record_add(r, "model", "%s", m->name);
  cli_record_add(r, "model_sha256", "%s", hex);
  for (int i = 0; i < m->np; i++) {
    snprintf(key, sizeof key, "param.%s", m->p_names[i]);
    cli_record_add(r, key, "%s", cli_record_g(m->p_default[i], g));
  }
  return 0;
}

void cli_record_sim(cli_record *r, const char *prefix, const mbd_sim_opts *so)
{
  char key[64], g[32];
  snprintf(key, sizeof key, "%s.method", prefix);
  cli_record_add(r, key, "%s", mbd_integ_name(so->method));
  snprintf(key, sizeof key, "%s.dt", prefix);
  cli_record_add(r, key, "%s", cli_record_g(so->dt, g));
  snprintf(key, sizeof key, "%s.rtol", prefix);
  cli_record_add(r, key, "%s", cli_record_g(so->rtol, g));
  snprintf(key, sizeof key, "%s.atol", prefix);
  cli_record_add(r, key, "%s", cli_record_g(so->atol, g));
  snprintf(key, sizeof key, "%s.step_time_max", prefix);
  cli_record_add(r, key, "%s", cli_record_g(so->step_time_max, g));
}

void cli_record_vec(cli_record *r, const char *key, const double *v, int n)
{
  char buf[1024], g[32];
  size_t len = 0;
  buf[0] = '\0';
  for (int i = 0; i < n && len < sizeof buf; i++)
    len += (size_t)snprintf(buf + len, sizeof buf - len, "%s%s", i ? "," : "", cli_record_g(v[i], g));
  put(r, key, buf);
}

void cli_record_write(FILE *f, const cli_record *r)
{
  fprintf(f, "# mbd-run %s record 1\n", r->cmd);
  for (int i = 0; i < r->n; i++) fprintf(f, "# %s=%s\n", r->key[i], r->val[i]);
}

int cli_record_parse_line(cli_record *r, const char *line)
{
  char first[64];
  snprintf(first, sizeof first, "# mbd-run %s record 1", r->cmd);
  if (strcmp(line, first) == 0) return 1;
  if (strncmp(line, "# ", 2) != 0) return -1;
  const char *eq = strchr(line + 2, '=');
  if (!eq || eq == line + 2) return -1;
  char key[512];
  size_t len = (size_t)(eq - line - 2);
  if (len >= sizeof key) return -1;
  memcpy(key, line + 2, len);
  key[len] = '\0';
  put(r, key, eq + 1);
  return 0;
}

/* the value of the i-th key of r in f: at the same place when both were
 * written in the same order (no search: linear in the parameters), else
 * the first of that name */
static const char *value_of(const cli_record *f, const cli_record *r, int i)
{
  if (i < f->n && strcmp(f->key[i], r->key[i]) == 0) return f->val[i];
  return lookup(f, r->key[i]);
}

int cli_record_compare(const cli_record *file, const cli_record *run, char *msg, size_t size)
{
  for (int i = 0; i < run->n; i++) {
    const char *fv = value_of(file, run, i);
    if (!fv) {
      snprintf(msg, size, "%s is not in the file's record (this run: %s)", run->key[i], run->val[i]);
      return -1;
    }
    if (strcmp(fv, run->val[i]) != 0) {
      snprintf(msg, size, "%s = %s in the file, %s in this run", run->key[i], fv, run->val[i]);
      return -1;
    }
  }
  for (int i = 0; i < file->n; i++)
    if (!value_of(run, file, i)) {
      snprintf(msg, size, "the file's record has %s = %s, which this run does not have", file->key[i],
               file->val[i]);
      return -1;
    }
  return 0;
}

int cli_record_check(const cli_record *file, int have, const cli_record *run, const char *path)
{
  char msg[1200];
  if (!have) {
    cli_error("%s: --resume: %s: the file has no record of the run that wrote it (lines \"# key=value\" "
              "before the header; written by an older mbd-run?): it cannot be checked to be the same "
              "%s, and is left alone", run->cmd, path, run->cmd);
    return -1;
  }
  if (file->oom) {
    cli_error("out of memory");
    return -1;
  }
  if (cli_record_compare(file, run, msg, sizeof msg)) {
    cli_error("%s: --resume: %s: not the same %s: %s (the file is left alone)", run->cmd, path, run->cmd, msg);
    return -1;
  }
  return 0;
}
