# tests/friction.mk — the friction need of the contacts and the outcome slip
check_PROGRAMS += tests/test_friction
tests_test_friction_SOURCES = tests/test_friction.c
tests_test_friction_LDADD = libmbd/libmbd.la
tests_test_friction_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
dist_check_SCRIPTS += tests/cli/friction.sh
EXTRA_DIST += tests/models/fr-compass.xml tests/models/fr-rocker.xml tests/models/bad-mu-nan.xml \
  tests/models/bad-mu-state.xml
