# tests/scale.mk — loading at the documented limits (issue 21, item 14): the
# parameter chain and the star at MBD_XML_MAX_ITEMS, the sparse TMT assembly
# against the dense one; and the load-time benchmark of both families.
check_PROGRAMS += tests/test_scale
tests_test_scale_SOURCES = tests/test_scale.c tests/bench/gen_models.c tests/bench/gen_models.h
tests_test_scale_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_test_scale_LDADD = libmbd/libmbd.la -lm

EXTRA_PROGRAMS += tests/bench/bench_load
mbd_bench_list += tests/bench/bench_load
tests_bench_bench_load_SOURCES = tests/bench/bench_load.c tests/bench/gen_models.c tests/bench/gen_models.h
tests_bench_bench_load_LDADD = libmbd/libmbd.la -lm
