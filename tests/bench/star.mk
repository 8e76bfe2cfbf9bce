# tests/bench/star.mk — dense vs CHOLMOD on generated model families (star
# walkers with N legs, N-link chains): the backend test and the benchmark,
# sharing the model generator tests/bench/gen_models.c.
check_PROGRAMS += tests/test_backends
tests_test_backends_SOURCES = tests/test_backends.c tests/bench/gen_models.c tests/bench/gen_models.h
tests_test_backends_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_test_backends_LDADD = libmbd/libmbd.la

EXTRA_PROGRAMS += tests/bench/bench_star
mbd_bench_list += tests/bench/bench_star
tests_bench_bench_star_SOURCES = tests/bench/bench_star.c tests/bench/gen_models.c tests/bench/gen_models.h
tests_bench_bench_star_LDADD = libmbd/libmbd.la
