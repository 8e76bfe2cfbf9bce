/* libmbd/util/cache.c — the cache directory and hash (cache.h). */
#include "libmbd/util/cache.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

mbd_hash2 mbd_hash2_init(void)
{
  mbd_hash2 h = {0xcbf29ce484222325ULL, 0x84222325cbf29ce4ULL};
  return h;
}

void mbd_hash2_add(mbd_hash2 *h, const void *p, size_t n)
{
  const unsigned char *c = p;
  uint64_t a = h->a, b = h->b;
  /* eight bytes a step (byte by byte this was 3 % of the instructions of a
   * cached `mbd-run fixedpoint`: every load checks the whole object) */
  for (; n >= 8; n -= 8, c += 8) {
    uint64_t w;
    memcpy(&w, c, 8);   /* one load; little-endian words everywhere */
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    w = __builtin_bswap64(w);
#endif
    a = (a ^ w) * 0x100000001b3ULL;
    a ^= a >> 32;
    b = (b ^ w) * 0x9e3779b97f4a7c15ULL;
    b ^= b >> 29;
  }
  for (; n > 0; n--, c++) {
    a = (a ^ *c) * 0x100000001b3ULL;
    b = (b ^ *c) * 0x100000001b3ULL;
    b ^= b >> 29;
  }
  h->a = a;
  h->b = b;
}

void mbd_put64(unsigned char *p, uint64_t x)
{
  for (int i = 0; i < 8; i++) p[i] = (unsigned char)(x >> (8 * i));
}

uint64_t mbd_get64(const unsigned char *p)
{
  uint64_t x = 0;
  for (int i = 0; i < 8; i++) x |= (uint64_t)p[i] << (8 * i);
  return x;
}

int mbd_cache_dir(char *dir, size_t size, const char *off_var)
{
  const char *x = getenv("XDG_CACHE_HOME"), *home = getenv("HOME");
  const char *off = off_var ? getenv(off_var) : NULL;
  struct stat sb;
  char parent[4096];
  if (off && (!strcmp(off, "off") || !strcmp(off, "0"))) return -1;
  if (x && x[0] == '/') snprintf(parent, sizeof parent, "%s", x);
  else if (home && home[0] == '/') snprintf(parent, sizeof parent, "%s/.cache", home);
  else return -1;
  if ((size_t)snprintf(dir, size, "%s/libmbd", parent) >= size) return -1;
  if (mkdir(parent, 0700) != 0 && errno != EEXIST) return -1;
  if (mkdir(dir, 0700) != 0 && errno != EEXIST) return -1;
  if (lstat(dir, &sb) != 0 || !S_ISDIR(sb.st_mode) || sb.st_uid != geteuid() ||
      (sb.st_mode & 077) != 0)
    return -1;
  return 0;
}
