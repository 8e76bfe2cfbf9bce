# tests/sweep.mk — continuation and bifurcations
check_PROGRAMS += tests/test_sweep
dist_check_SCRIPTS += tests/cli/sweep.sh
tests_test_sweep_SOURCES = tests/test_sweep.c
tests_test_sweep_LDADD = libmbd/libmbd.la
tests_test_sweep_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
# benchmark (make bench)
EXTRA_PROGRAMS += tests/bench/bench_sweep
mbd_bench_list += tests/bench/bench_sweep
tests_bench_bench_sweep_SOURCES = tests/bench/bench_sweep.c
tests_bench_bench_sweep_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_bench_bench_sweep_LDADD = libmbd/libmbd.la -lm
