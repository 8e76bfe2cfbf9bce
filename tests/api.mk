# tests/api.mk — the public C API (libmbd/mbd.h) and the shared library's
# exported names.  test_api is compiled with the public header alone (no
# -DMBD_INTERNAL_API) and linked against the shared library (no -static), as
# a user's program is.
check_PROGRAMS += tests/test_api
tests_test_api_SOURCES = tests/test_api.c
tests_test_api_CPPFLAGS = -I$(top_srcdir) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_test_api_LDADD = libmbd/libmbd.la
tests_test_api_LDFLAGS = $(SAN_LDFLAGS)
dist_check_SCRIPTS += tests/cli/api_symbols.sh
EXTRA_DIST += tests/api_symbols.txt
