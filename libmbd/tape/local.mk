# libmbd/tape — flat instruction tapes compiled from the symbolic graph.
libmbd_libmbd_la_SOURCES += libmbd/tape/tape.c
nobase_include_HEADERS += libmbd/tape/tape.h
check_PROGRAMS += tests/test_tape
tests_test_tape_SOURCES = tests/test_tape.c
tests_test_tape_LDADD = libmbd/libmbd.la
EXTRA_PROGRAMS += tests/bench/bench_tape
mbd_bench_list += tests/bench/bench_tape
tests_bench_bench_tape_SOURCES = tests/bench/bench_tape.c
tests_bench_bench_tape_LDADD = libmbd/libmbd.la
