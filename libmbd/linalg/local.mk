# libmbd/linalg — SPD solves: dense (hand-written Cholesky / LAPACK) and CHOLMOD.
libmbd_libmbd_la_SOURCES += libmbd/linalg/la.c
noinst_HEADERS += libmbd/linalg/la.h

check_PROGRAMS += tests/test_la
tests_test_la_SOURCES = tests/test_la.c
# the test hooks CHOLMOD's allocator through SuiteSparse_config directly
tests_test_la_LDADD = libmbd/libmbd.la -lsuitesparseconfig

EXTRA_PROGRAMS += tests/bench/bench_la
mbd_bench_list += tests/bench/bench_la
tests_bench_bench_la_SOURCES = tests/bench/bench_la.c
# the bench calls dpotrf_/dpotrs_ directly as a reference
tests_bench_bench_la_LDADD = libmbd/libmbd.la $(LAPACK_LIBS)
