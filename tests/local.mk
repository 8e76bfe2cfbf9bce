# tests — model-level tests and benchmarks; each group in its own fragment
include tests/compile.mk
include tests/hybrid.mk
include tests/gait.mk
include tests/cli.mk
include tests/bench/compass.mk
include tests/bench/star.mk
include tests/models.mk
include tests/fuzz/fuzz.mk
include tests/harden.mk
include tests/plot.mk
include tests/animate3d.mk
include tests/basin.mk
include tests/exact.mk
include tests/sweep.mk
include tests/mpi.mk
include tests/doc.mk
include tests/scale.mk
include tests/spatial.mk
include tests/linear.mk
include tests/contact3d.mk
include tests/compass3d.mk
include tests/leansteer.mk
include tests/spatial_cmds.mk
include tests/api.mk
include tests/friction.mk
include tests/slide.mk
# reduced equations per holonomic contact mode (issue 16, item 2) against the full ones
check_PROGRAMS += tests/test_reduce
tests_test_reduce_SOURCES = tests/test_reduce.c
tests_test_reduce_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_test_reduce_LDADD = libmbd/libmbd.la -lm
