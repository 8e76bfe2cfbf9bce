# tests/hybrid.mk — the hybrid simulation (libmbd/hybrid) and `mbd-run simulate`
check_PROGRAMS += tests/test_hybrid
tests_test_hybrid_SOURCES = tests/test_hybrid.c
tests_test_hybrid_LDADD = libmbd/libmbd.la
tests_test_hybrid_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
dist_check_SCRIPTS += tests/cli/simulate.sh tests/cli/bad_state.sh
EXTRA_DIST += tests/models/th-dip.xml tests/models/th-twin.xml tests/models/th-compass-release.xml \
  tests/models/th-nanfail.xml tests/models/th-stop-violated.xml tests/models/th-foot-below.xml \
  tests/models/th-nanlogic.xml
