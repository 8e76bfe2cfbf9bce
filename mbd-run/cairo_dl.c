/* mbd-run/cairo_dl.c — libcairo opened on first use (see cairo_dl.h). */
#include "mbd-run/cairo_dl.h"

#include <dlfcn.h>
#include <stdlib.h>
#include <string.h>

#include "mbd-run/cli.h"

#ifndef MBD_CAIRO_SONAME
#define MBD_CAIRO_SONAME "libcairo.so.2"
#endif

plot_cairo_table plot_cairo;

int plot_cairo_load(void)
{
  static int state;   /* 0: not tried, 1: loaded, -1: failed */
  if (state) return state > 0 ? 0 : -1;
  const char *name = getenv("MBD_LIBCAIRO");
  if (!name || !*name) name = MBD_CAIRO_SONAME;
  state = -1;
  /* RTLD_LOCAL: the table is the only way in; nothing else binds to it */
  void *dl = dlopen(name, RTLD_NOW | RTLD_LOCAL);
  if (!dl) {
    const char *why = dlerror();
    cli_error("pictures need the cairo library %s, which cannot be loaded (%s); on Debian: apt-get install "
              "libcairo2",
              name, why ? why : "unknown reason");
    return -1;
  }
  /* dlsym returns an object pointer; POSIX guarantees it converts to a
   * function pointer, which the memcpy spells without a cast warning */
#define PLOT_CAIRO_RESOLVE(f)                                                                        \
  {                                                                                                \
    void *p = dlsym(dl, "cairo_" #f);                                                              \
    if (!p) {                                                                                      \
      cli_error("the cairo library %s has no function cairo_%s (cairo 1.16 or later is needed)",   \
                name, #f);                                                                         \
      dlclose(dl);                                                                                 \
      return -1;                                                                                   \
    }                                                                                              \
    memcpy(&plot_cairo.f, &p, sizeof p);                                                           \
  }
  PLOT_CAIRO_FUNCS(PLOT_CAIRO_RESOLVE)
#undef PLOT_CAIRO_RESOLVE
  state = 1;
  return 0;
}
