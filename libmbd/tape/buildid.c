/* libmbd/tape/buildid.c — the GNU build ID of the object (executable or
 * shared library) that holds libmbd's code, for the code generator's cache
 * key (codegen.c): the linker's hash of the whole linked output, so it
 * changes with any change of the emitters or of the compiler of the model.
 * Its own file because dl_iterate_phdr needs _GNU_SOURCE. */
#define _GNU_SOURCE 1
#include <link.h>
#include <stdint.h>
#include <string.h>

#include "libmbd/tape/codegen.h"

typedef struct find {
  uintptr_t addr;
  unsigned char *id;
  size_t size, n;
} find;

static int visit(struct dl_phdr_info *info, size_t size, void *ctx)
{
  find *f = ctx;
  int mine = 0;
  (void)size;
  for (int i = 0; i < info->dlpi_phnum && !mine; i++) {
    const ElfW(Phdr) *p = &info->dlpi_phdr[i];
    uintptr_t lo = (uintptr_t)info->dlpi_addr + p->p_vaddr;
    mine = p->p_type == PT_LOAD && f->addr >= lo && f->addr - lo < p->p_memsz;
  }
  if (!mine) return 0;
  for (int i = 0; i < info->dlpi_phnum; i++) {
    const ElfW(Phdr) *p = &info->dlpi_phdr[i];
    const unsigned char *q, *end;
    if (p->p_type != PT_NOTE) continue;
    q = (const unsigned char *)(info->dlpi_addr + p->p_vaddr);
    end = q + p->p_memsz;
    while ((size_t)(end - q) >= sizeof(ElfW(Nhdr))) {
      ElfW(Nhdr) h;
      size_t nsz, dsz;
      memcpy(&h, q, sizeof h);
      nsz = (h.n_namesz + 3u) & ~3u;
      dsz = (h.n_descsz + 3u) & ~3u;
      if ((size_t)(end - q) - sizeof h < nsz + dsz) break;
      if (h.n_type == NT_GNU_BUILD_ID && h.n_namesz == 4 &&
          memcmp(q + sizeof h, "GNU", 4) == 0 && h.n_descsz > 0 && h.n_descsz <= f->size) {
        memcpy(f->id, q + sizeof h + nsz, h.n_descsz);
        f->n = h.n_descsz;
        return 1;
      }
      q += sizeof h + nsz + dsz;
    }
  }
  return 1;   /* the object, without a build ID */
}

size_t mbd_codegen_build_id(unsigned char *id, size_t size)
{
  find f;
  int (*self)(const mbd_tape *) = mbd_tape_is_compiled;
  memset(&f, 0, sizeof f);
  memcpy(&f.addr, &self, sizeof f.addr < sizeof self ? sizeof f.addr : sizeof self);
  f.id = id;
  f.size = size;
  dl_iterate_phdr(visit, &f);
  return f.n;
}
