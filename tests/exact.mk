# tests/exact.mk — the exact step-to-step Jacobian (issue 10): tangents of the
# forward dynamics and impacts, the exact Jacobian against Richardson
# differences on the model library, saltation, RK4 vs dopri5 eigenvalues,
# Newton's quadratic convergence; and the Jacobian cost benchmark.
check_PROGRAMS += tests/test_exact
tests_test_exact_SOURCES = tests/test_exact.c
tests_test_exact_LDADD = libmbd/libmbd.la
tests_test_exact_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'

EXTRA_PROGRAMS += tests/bench/bench_jac
mbd_bench_list += tests/bench/bench_jac
tests_bench_bench_jac_SOURCES = tests/bench/bench_jac.c
tests_bench_bench_jac_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_bench_bench_jac_LDADD = libmbd/libmbd.la -lm
