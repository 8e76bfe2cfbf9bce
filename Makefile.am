# Makefile.am — one non-recursive build.  Each pipeline stage lists its own
# sources and tests in libmbd/<stage>/local.mk (included below).
ACLOCAL_AMFLAGS = -I m4

# MBD_INTERNAL_API: inside the tree libmbd/mbd.h also brings the internal
# headers of every stage (the library, mbd-run and the unit tests use them);
# a user of the installed library sees the public API alone.
AM_CPPFLAGS = -I$(top_srcdir) -I$(top_builddir) -D_POSIX_C_SOURCE=200809L -DMBD_INTERNAL_API
AM_CFLAGS = -std=c11 $(WARN_CFLAGS) $(SAN_CFLAGS)
# Programs link libmbd's archive (libtool -static): the unit tests call the
# internal functions, which the shared library does not export.
AM_LDFLAGS = $(SAN_LDFLAGS) -static

lib_LTLIBRARIES = libmbd/libmbd.la
libmbd_libmbd_la_SOURCES =
nodist_libmbd_libmbd_la_SOURCES =
# -fvisibility=hidden: the shared library exports only the names libmbd/mbd.h
# declares with MBD_API (doc/api.md)
libmbd_libmbd_la_CFLAGS = $(AM_CFLAGS) $(XML2_CFLAGS) $(OPENMP_CFLAGS) -fvisibility=hidden
# CHOLMOD and libxml2 are opened with dlopen on first use (libmbd/linalg/la.c,
# libmbd/xml/load.c)
libmbd_libmbd_la_LIBADD = $(LAPACK_LIBS)
libmbd_libmbd_la_LDFLAGS = -version-info $(MBD_LT_VERSION) $(OPENMP_CFLAGS)

# the one installed header (internal headers are noinst_HEADERS)
nobase_include_HEADERS = libmbd/mbd.h
noinst_HEADERS = tests/tap.h
bin_PROGRAMS =
check_PROGRAMS =
dist_check_SCRIPTS =
EXTRA_PROGRAMS =
mbd_bench_list =
BUILT_SOURCES =
CLEANFILES =
EXTRA_DIST = bootstrap README.md .ci/run tests/lsan.supp
dist_man_MANS = doc/mbd-run.1
dist_doc_DATA =
pkgconfigdir = $(libdir)/pkgconfig
pkgconfig_DATA = libmbd.pc
modelsdir = $(pkgdatadir)/models
dist_models_DATA =

include libmbd/util/local.mk
include libmbd/sym/local.mk
include libmbd/tape/local.mk
include libmbd/xml/local.mk
include libmbd/linalg/local.mk
include libmbd/compile/local.mk
include libmbd/engine/local.mk
include libmbd/integ/local.mk
include libmbd/hybrid/local.mk
include libmbd/gait/local.mk
include libmbd/prov/local.mk
include libmbd/api/local.mk
include libmbd/bindings/python/local.mk
include mbd-run/local.mk
# the Octave / MATLAB binding (issue 17)
include libmbd/bindings/octave/local.mk
include tests/local.mk

# Tests print TAP (one line per check); the driver counts every check.
TESTS = $(check_PROGRAMS) $(dist_check_SCRIPTS)
LOG_DRIVER = env AM_TAP_AWK='$(AWK)' $(SHELL) $(top_srcdir)/build-aux/tap-driver.sh
# The suite never reads or fills the user's cache of compiled models
# (~/.cache/libmbd): a cached model would make `--codegen auto` runs faster
# than the timings some tests rely on; it gets one of its own in the build tree.
TESTS_ENVIRONMENT = MBD_SRCDIR='$(abs_top_srcdir)' MBD_BUILDDIR='$(abs_top_builddir)' \
	MBD_SANITIZERS='$(enable_sanitizers)' MBD_STATIC_LAPACK='$(mbd_static_lapack)' \
	XDG_CACHE_HOME='$(abs_top_builddir)/tests/cache' \
	LSAN_OPTIONS='suppressions=$(abs_top_srcdir)/tests/lsan.supp:print_suppressions=0'; \
	export MBD_SRCDIR MBD_BUILDDIR MBD_SANITIZERS MBD_STATIC_LAPACK XDG_CACHE_HOME LSAN_OPTIONS;
clean-local:
	-rm -rf tests/cache

# Benchmarks: built and run by `make bench`, never by `make check`.
bench: $(mbd_bench_list)
	@for b in $(mbd_bench_list); do \
	  echo "== $$b"; MBD_SRCDIR='$(abs_top_srcdir)' ./$$b || exit 1; \
	done
.PHONY: bench
CLEANFILES += $(EXTRA_PROGRAMS)
