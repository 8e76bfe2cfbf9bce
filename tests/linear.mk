# tests/linear.mk — the linearisation about a steady motion (mbd-run linearize)
check_PROGRAMS += tests/test_linear
tests_test_linear_SOURCES = tests/test_linear.c
tests_test_linear_LDADD = libmbd/libmbd.la
tests_test_linear_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
EXTRA_DIST += tests/models/lin-pendulum.xml tests/models/lin-wheel.xml
dist_check_SCRIPTS += tests/cli/linearize.sh
