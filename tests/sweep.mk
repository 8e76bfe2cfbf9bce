# tests/sweep.mk — continuation and bifurcations
check_PROGRAMS += tests/test_sweep
tests_test_sweep_SOURCES = tests/test_sweep.c
tests_test_sweep_LDADD = libmbd/libmbd.la
tests_test_sweep_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
