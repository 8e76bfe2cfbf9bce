/* libmbd/xml/spec_cache.c — model files read before, kept as specs
 * (spec_cache.h says what and why).
 *
 * One function, visit_spec(), walks every field of an mbd_spec in a fixed
 * order, both to write an entry (io.rd == 0) and to read one back
 * (io.rd == 1), so the two directions cannot disagree.  A field added to
 * spec.h must be added to visit_*() here: the size checks at the end of the
 * file fail to compile until the sizes they name are updated. */
#include "libmbd/xml/spec_cache.h"

#include <fcntl.h>
#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "libmbd/tape/codegen.h"
#include "libmbd/util/alloc.h"
#include "libmbd/util/cache.h"
#include "libmbd/xml/xml.h"

#define SPEC_MAGIC "MBDSP001"
#define HEADER_SIZE 32             /* magic 8, key 16, payload size 8 */
#define CHECK_SIZE 16              /* the hash of header and payload */
#define MAX_PAYLOAD (64L << 20)    /* 4 x the largest model file */

/* the element names a loc may carry: the loader's (load.c's rules[]) */
static const char *const elements[] = {
  "model", "param", "world", "body", "joint", "inertial", "mass", "contact", "stop",
  "spring", "torque", "guard", "fail", "section", "swap", "initial", "coordinate",
};
#define N_ELEMENTS (sizeof elements / sizeof elements[0])

typedef struct sio {
  int rd;                /* 1: reading an entry into the spec, 0: writing it */
  int bad;               /* read: corrupt or out of memory; write: out of memory
                            or a value the format cannot hold */
  unsigned char *p;      /* the payload */
  size_t n, cap, at;     /* its size, capacity (write), read position */
  const char *file;      /* read: the spec's file name, for every loc */
} sio;

static void raw(sio *io, void *v, size_t n)
{
  if (io->bad) return;
  if (io->rd) {
    if (io->n - io->at < n) {
      io->bad = 1;
      return;
    }
    memcpy(v, io->p + io->at, n);
    io->at += n;
    return;
  }
  if (io->cap - io->n < n) {
    size_t cap = io->cap ? io->cap : 4096;
    unsigned char *q;
    while (cap - io->n < n) cap *= 2;
    if (cap > (size_t)MAX_PAYLOAD || !(q = mbd_realloc(io->p, cap))) {
      io->bad = 1;
      return;
    }
    io->p = q;
    io->cap = cap;
  }
  memcpy(io->p + io->n, v, n);
  io->n += n;
}

static void u64(sio *io, uint64_t *x)
{
  unsigned char b[8];
  if (!io->rd) mbd_put64(b, *x);
  raw(io, b, sizeof b);
  if (io->rd && !io->bad) *x = mbd_get64(b);
}

/* an int in [lo, hi] */
static void num(sio *io, int *x, int lo, int hi)
{
  uint64_t v = (uint64_t)(int64_t)*x;
  if (!io->rd && (*x < lo || *x > hi)) io->bad = 1;
  u64(io, &v);
  if (!io->rd || io->bad) return;
  if ((int64_t)v < lo || (int64_t)v > hi) io->bad = 1;
  else *x = (int)(int64_t)v;
}

#define ENUM(io, field, hi)                                                                        \
  do {                                                                                             \
    int t_ = (int)(field);                                                                         \
    num(io, &t_, 0, hi);                                                                           \
    if ((io)->rd && !(io)->bad) (field) = t_;                                                      \
  } while (0)

/* a count of at most max; on read it is set only when valid */
static void count(sio *io, size_t *x, size_t max)
{
  uint64_t v = *x;
  if (!io->rd && *x > max) io->bad = 1;
  u64(io, &v);
  if (!io->rd || io->bad) return;
  if (v > max) io->bad = 1;
  else *x = (size_t)v;
}

/* a string or NULL: its size with the terminating NUL, 0 for NULL */
static void str(sio *io, char **s)
{
  uint64_t n = !io->rd && *s ? strlen(*s) + 1 : 0;
  u64(io, &n);
  if (io->bad) return;
  if (!io->rd) {
    if (n) raw(io, *s, (size_t)n);
    return;
  }
  if (n == 0) return;
  if (n > io->n - io->at || !(*s = mbd_malloc((size_t)n))) {
    io->bad = 1;
    return;
  }
  raw(io, *s, (size_t)n);
  if (memchr(*s, '\0', (size_t)n) != *s + n - 1) io->bad = 1;
}

static void strs(sio *io, char **v, int n)
{
  for (int k = 0; k < n; k++) str(io, &v[k]);
}

/* an array of elem-sized items: on read, allocated zeroed (so a partly read
 * spec frees cleanly) and its count set only with it */
static void arr(sio *io, void **v, size_t *n, size_t elem)
{
  size_t m = *n;
  count(io, &m, MBD_XML_MAX_ITEMS);
  if (!io->rd || io->bad) return;
  if (m && !(*v = mbd_calloc(m, elem))) {
    io->bad = 1;
    return;
  }
  *n = m;
}

static void names(sio *io, char ***v, size_t *n)
{
  arr(io, (void **)v, n, sizeof **v);
  for (size_t i = 0; i < *n && !io->bad; i++) str(io, &(*v)[i]);
}

static void loc(sio *io, mbd_loc *l)
{
  int e = 0;
  if (!io->rd) {
    while ((size_t)e < N_ELEMENTS && (!l->element || strcmp(l->element, elements[e]) != 0)) e++;
    if ((size_t)e == N_ELEMENTS) io->bad = 1;   /* e.g. an edited spec: not stored */
  }
  num(io, &l->line, 0, INT_MAX);
  num(io, &e, 0, (int)N_ELEMENTS - 1);
  if (io->rd && !io->bad) {
    l->element = elements[e];
    l->file = io->file;
  }
}

static void visit_body(sio *io, mbd_spec_body *b, int self)
{
  str(io, &b->name);
  num(io, &b->parent, -1, self - 1);   /* parents before children */
  strs(io, b->pos, 3);
  arr(io, (void **)&b->joints, &b->n_joints, sizeof *b->joints);
  for (size_t i = 0; i < b->n_joints && !io->bad; i++) {
    mbd_spec_joint *j = &b->joints[i];
    str(io, &j->name);
    ENUM(io, j->type, MBD_JOINT_SLIDE);
    strs(io, j->axis, 3);
    loc(io, &j->loc);
  }
  arr(io, (void **)&b->masses, &b->n_masses, sizeof *b->masses);
  for (size_t i = 0; i < b->n_masses && !io->bad; i++) {
    mbd_spec_mass *m = &b->masses[i];
    str(io, &m->name);
    str(io, &m->mass);
    str(io, &m->inertia);
    num(io, &m->n_inertia, 0, 6);
    strs(io, m->inertia_v, 6);
    strs(io, m->pos, 3);
    loc(io, &m->loc);
  }
  loc(io, &b->loc);
}

static void visit_spec(sio *io, mbd_spec *s)
{
  size_t i;
  str(io, &s->name);
  str(io, &s->gravity);
  str(io, &s->slope);
  num(io, &s->dim, 2, 3);
  loc(io, &s->world_loc);
  arr(io, (void **)&s->params, &s->n_params, sizeof *s->params);
  for (i = 0; i < s->n_params && !io->bad; i++) {
    mbd_spec_param *p = &s->params[i];
    str(io, &p->name);
    str(io, &p->value);
    str(io, &p->unit);
    str(io, &p->desc);
    loc(io, &p->loc);
  }
  arr(io, (void **)&s->bodies, &s->n_bodies, sizeof *s->bodies);
  for (i = 0; i < s->n_bodies && !io->bad; i++) visit_body(io, &s->bodies[i], (int)i);
  arr(io, (void **)&s->contacts, &s->n_contacts, sizeof *s->contacts);
  for (i = 0; i < s->n_contacts && !io->bad; i++) {
    mbd_spec_contact *c = &s->contacts[i];
    str(io, &c->name);
    ENUM(io, c->kind, MBD_CONTACT_POINT);
    num(io, &c->body, 0, (int)s->n_bodies - 1);
    strs(io, c->center, 3);
    str(io, &c->radius);
    strs(io, c->axis, 3);
    str(io, &c->tube);
    str(io, &c->joint);
    str(io, &c->min);
    str(io, &c->max);
    ENUM(io, c->liftoff, MBD_LIFTOFF_HOLD);
    num(io, &c->rolling_velocity, 0, 1);
    loc(io, &c->loc);
    str(io, &c->release);
    str(io, &c->mu);
    num(io, &c->slide, 0, 1);
  }
  arr(io, (void **)&s->forces, &s->n_forces, sizeof *s->forces);
  for (i = 0; i < s->n_forces && !io->bad; i++) {
    mbd_spec_force *f = &s->forces[i];
    str(io, &f->name);
    ENUM(io, f->kind, MBD_FORCE_TORQUE);
    str(io, &f->body1);
    str(io, &f->body2);
    str(io, &f->stiffness);
    str(io, &f->damping);
    str(io, &f->rest);
    str(io, &f->value);
    strs(io, f->axis, 3);
    str(io, &f->joint);
    loc(io, &f->loc);
  }
  arr(io, (void **)&s->guards, &s->n_guards, sizeof *s->guards);
  for (i = 0; i < s->n_guards && !io->bad; i++) {
    str(io, &s->guards[i].contact);
    str(io, &s->guards[i].when);
    loc(io, &s->guards[i].loc);
  }
  arr(io, (void **)&s->fails, &s->n_fails, sizeof *s->fails);
  for (i = 0; i < s->n_fails && !io->bad; i++) {
    str(io, &s->fails[i].name);
    str(io, &s->fails[i].when);
    loc(io, &s->fails[i].loc);
  }
  num(io, &s->has_section, 0, 1);
  if (s->has_section) {
    mbd_spec_section *x = &s->section;
    str(io, &x->after);
    names(io, &x->independent, &x->n_independent);
    arr(io, (void **)&x->swaps, &x->n_swaps, sizeof *x->swaps);
    for (i = 0; i < x->n_swaps && !io->bad; i++) {
      str(io, &x->swaps[i].a);
      str(io, &x->swaps[i].b);
      loc(io, &x->swaps[i].loc);
    }
    names(io, &x->negate, &x->n_negate);
    loc(io, &x->loc);
    str(io, &x->guess);
  }
  num(io, &s->has_initial, 0, 1);
  if (s->has_initial) {
    mbd_spec_initial *x = &s->initial;
    names(io, &x->active, &x->n_active);
    names(io, &x->touching, &x->n_touching);
    arr(io, (void **)&x->coords, &x->n_coords, sizeof *x->coords);
    for (i = 0; i < x->n_coords && !io->bad; i++) {
      str(io, &x->coords[i].name);
      str(io, &x->coords[i].value);
      str(io, &x->coords[i].rate);
      loc(io, &x->coords[i].loc);
    }
    loc(io, &x->loc);
  }
}

static int cache_default;   /* the library's: off (mbd-run turns it on) */

void mbd_spec_cache_set_default(int on) { cache_default = on != 0; }

/* $MBD_SPEC_CACHE on|1 / off|0, else the default */
static int cache_on(void)
{
  const char *v = getenv("MBD_SPEC_CACHE");
  if (v && (!strcmp(v, "off") || !strcmp(v, "0"))) return 0;
  if (v && (!strcmp(v, "on") || !strcmp(v, "1"))) return 1;
  return cache_default;
}

/* the entry's path for these bytes; 0 when there is a usable cache */
static int entry_path(const char *buf, size_t len, char *path, size_t size, mbd_hash2 *key)
{
  unsigned char bid[64];
  size_t nb;
  char dir[4096];
  uint64_t n = len;
  if (!cache_on()) return -1;
  nb = mbd_codegen_build_id(bid, sizeof bid);
  if (!nb || mbd_cache_dir(dir, sizeof dir, NULL) != 0) return -1;
  *key = mbd_hash2_init();
  mbd_hash2_add(key, SPEC_MAGIC, 8);
  mbd_hash2_add(key, bid, nb);
  mbd_hash2_add(key, &n, sizeof n);
  mbd_hash2_add(key, buf, len);
  if ((size_t)snprintf(path, size, "%s/%016llx%016llx.spec", dir, (unsigned long long)key->a,
                       (unsigned long long)key->b) >= size)
    return -1;
  return 0;
}

mbd_spec *mbd_spec_cache_get(const char *buf, size_t len, const char *name)
{
  char path[4200];
  mbd_hash2 key, h;
  struct stat sb;
  unsigned char *e = NULL;
  mbd_spec *s = NULL;
  sio io;
  size_t n, got = 0;
  int fd;
  if (entry_path(buf, len, path, sizeof path, &key) != 0) return NULL;
  if ((fd = open(path, O_RDONLY | O_NOFOLLOW | O_CLOEXEC)) < 0) return NULL;
  if (fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode) || sb.st_uid != geteuid() ||
      (sb.st_mode & 022) != 0 || sb.st_size < HEADER_SIZE + CHECK_SIZE ||
      sb.st_size > MAX_PAYLOAD + HEADER_SIZE + CHECK_SIZE)
    goto miss;
  n = (size_t)sb.st_size;
  if (!(e = mbd_malloc(n))) goto miss;
  while (got < n) {
    ssize_t r = read(fd, e + got, n - got);
    if (r <= 0) goto miss;
    got += (size_t)r;
  }
  h = mbd_hash2_init();
  mbd_hash2_add(&h, e, n - CHECK_SIZE);
  if (memcmp(e, SPEC_MAGIC, 8) != 0 || mbd_get64(e + 8) != key.a || mbd_get64(e + 16) != key.b ||
      mbd_get64(e + 24) != n - HEADER_SIZE - CHECK_SIZE || mbd_get64(e + n - 16) != h.a ||
      mbd_get64(e + n - 8) != h.b)
    goto miss;
  if (!(s = mbd_calloc(1, sizeof *s)) || !(s->file = mbd_strdup(name))) goto miss;
  memset(&io, 0, sizeof io);
  io.rd = 1;
  io.p = e + HEADER_SIZE;
  io.n = n - HEADER_SIZE - CHECK_SIZE;
  io.file = s->file;
  visit_spec(&io, s);
  if (io.bad || io.at != io.n) goto miss;
  mbd_free(e);
  close(fd);
  return s;
miss:
  mbd_spec_free(s);
  mbd_free(e);
  close(fd);
  return NULL;
}

void mbd_spec_cache_put(const char *buf, size_t len, const mbd_spec *s)
{
  char path[4200], tmp[4300];
  unsigned char hd[HEADER_SIZE], ck[CHECK_SIZE];
  mbd_hash2 key, h;
  sio io;
  int fd = -1, made = 0, ok = 0;
  if (!s || entry_path(buf, len, path, sizeof path, &key) != 0) return;
  memset(&io, 0, sizeof io);
  visit_spec(&io, (mbd_spec *)s);   /* writing only reads the spec */
  if (io.bad) goto done;
  memcpy(hd, SPEC_MAGIC, 8);
  mbd_put64(hd + 8, key.a);
  mbd_put64(hd + 16, key.b);
  mbd_put64(hd + 24, io.n);
  h = mbd_hash2_init();
  mbd_hash2_add(&h, hd, sizeof hd);
  mbd_hash2_add(&h, io.p, io.n);
  mbd_put64(ck, h.a);
  mbd_put64(ck + 8, h.b);
  /* no fsync: an entry cut short by a crash fails its checksum and is
   * replaced, at the price of one parse */
  if ((size_t)snprintf(tmp, sizeof tmp, "%s.tmp-XXXXXX", path) >= sizeof tmp ||
      (fd = mkstemp(tmp)) < 0)
    goto done;
  made = 1;
  if (write(fd, hd, sizeof hd) != (ssize_t)sizeof hd ||
      write(fd, io.p, io.n) != (ssize_t)io.n || write(fd, ck, sizeof ck) != (ssize_t)sizeof ck ||
      fchmod(fd, 0600) != 0)
    goto done;
  if (close(fd) != 0) {
    fd = -1;
    goto done;
  }
  fd = -1;
  ok = rename(tmp, path) == 0;
done:
  if (fd >= 0) close(fd);
  if (made && !ok) unlink(tmp);
  mbd_free(io.p);
}

/* A field added to these structs must be visited above; then update the
 * size here (LP64 sizes). */
#if UINTPTR_MAX == 0xffffffffffffffffu && INT_MAX == 0x7fffffff
_Static_assert(sizeof(mbd_loc) == 24, "mbd_loc changed: update visit_*()");
_Static_assert(sizeof(mbd_spec_param) == 56, "mbd_spec_param changed: update visit_spec()");
_Static_assert(sizeof(mbd_spec_joint) == 64, "mbd_spec_joint changed: update visit_body()");
_Static_assert(sizeof(mbd_spec_mass) == 128, "mbd_spec_mass changed: update visit_body()");
_Static_assert(sizeof(mbd_spec_contact) == 160, "mbd_spec_contact changed: update visit_spec()");
_Static_assert(sizeof(mbd_spec_body) == 96, "mbd_spec_body changed: update visit_body()");
_Static_assert(sizeof(mbd_spec_force) == 120, "mbd_spec_force changed: update visit_spec()");
_Static_assert(sizeof(mbd_spec_guard) == 40, "mbd_spec_guard changed: update visit_spec()");
_Static_assert(sizeof(mbd_spec_fail) == 40, "mbd_spec_fail changed: update visit_spec()");
_Static_assert(sizeof(mbd_spec_swap) == 40, "mbd_spec_swap changed: update visit_spec()");
_Static_assert(sizeof(mbd_spec_section) == 88, "mbd_spec_section changed: update visit_spec()");
_Static_assert(sizeof(mbd_spec_init_coord) == 48, "mbd_spec_init_coord changed: update visit_spec()");
_Static_assert(sizeof(mbd_spec_initial) == 72, "mbd_spec_initial changed: update visit_spec()");
_Static_assert(sizeof(mbd_spec) == 336, "mbd_spec changed: update visit_spec()");
#endif
