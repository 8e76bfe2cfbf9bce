/* libmbd/util/cache.h — the user's cache directory and the hash that keys and
 * checks its entries, shared by the compiled code (libmbd/tape/codegen.c)
 * and the read model files (libmbd/xml/spec_cache.c).
 *
 * The directory is $XDG_CACHE_HOME/libmbd (else ~/.cache/libmbd), made with
 * mode 0700 and used only if it is a directory owned by this user that
 * nobody else may access.  The hash is two 64-bit FNV-1a-like lanes (128
 * bits, little-endian words): a key and a checksum, not a defence against an attacker (the
 * directory's mode is). */
#ifndef MBD_UTIL_CACHE_H
#define MBD_UTIL_CACHE_H

#include <stddef.h>
#include <stdint.h>

typedef struct mbd_hash2 {
  uint64_t a, b;
} mbd_hash2;

mbd_hash2 mbd_hash2_init(void);
/* Adding A then B is adding A B at once when A's length is a multiple of 8
 * (the bytes are taken eight at a time, the rest one by one). */
void mbd_hash2_add(mbd_hash2 *h, const void *p, size_t n);

/* little-endian 64-bit integers in entry headers and trailers */
void mbd_put64(unsigned char *p, uint64_t x);
uint64_t mbd_get64(const unsigned char *p);

/* The cache directory into dir (made if missing); 0 when usable, -1 when
 * not (no home, not ours, too open, or the environment variable `off_var`
 * is "off" or "0"). */
int mbd_cache_dir(char *dir, size_t size, const char *off_var);

#endif
