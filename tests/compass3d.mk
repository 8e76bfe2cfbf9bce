# tests/compass3d.mk — mirrored sections (<section negate>) and the paper's
# walker in space, models/compass3d.xml (issue 15 items 1 and 2)
dist_models_DATA += models/compass3d.xml
check_PROGRAMS += tests/test_compass3d
tests_test_compass3d_SOURCES = tests/test_compass3d.c
tests_test_compass3d_LDADD = libmbd/libmbd.la
tests_test_compass3d_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'

# the step map and exact Jacobian of compass3d.xml against compass.xml, as
# ratios in one run (issue 15 item 8): `make bench` builds and runs it
EXTRA_PROGRAMS += tests/bench/bench_compass3d
mbd_bench_list += tests/bench/bench_compass3d
tests_bench_bench_compass3d_SOURCES = tests/bench/bench_compass3d.c
tests_bench_bench_compass3d_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"' \
	-DMBD_BUILDDIR='"$(abs_top_builddir)"'
tests_bench_bench_compass3d_LDADD = libmbd/libmbd.la -lm
