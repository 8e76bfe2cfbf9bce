# tests/gait.mk — the paper check (fixed point, eigenvalues)
check_PROGRAMS += tests/test_gait
tests_test_gait_SOURCES = tests/test_gait.c
tests_test_gait_LDADD = libmbd/libmbd.la
tests_test_gait_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
