# tests/bench/compass.mk — the generic engine against a hand-specialised
# compass walker (issue 5 item 7): `make bench` builds and runs it.
EXTRA_PROGRAMS += tests/bench/bench_compass
mbd_bench_list += tests/bench/bench_compass
tests_bench_bench_compass_SOURCES = tests/bench/bench_compass.c tests/bench/compass_hand.c \
	tests/bench/compass_hand.h
tests_bench_bench_compass_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"' \
	-DMBD_BUILDDIR='"$(abs_top_builddir)"'
tests_bench_bench_compass_LDADD = libmbd/libmbd.la -lm

# The honest baseline (issue 16 item 3): a stand-alone compass walker that
# shares no code with libmbd (tests/bench/compass_alone.c, libm only), checked
# against the engine by tests/test_compass_alone, raced by bench_alone.
check_PROGRAMS += tests/test_compass_alone
tests_test_compass_alone_SOURCES = tests/test_compass_alone.c tests/bench/compass_alone.c \
	tests/bench/compass_alone.h
tests_test_compass_alone_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_test_compass_alone_LDADD = libmbd/libmbd.la -lm

EXTRA_PROGRAMS += tests/bench/compass-alone tests/bench/bench_alone
mbd_bench_list += tests/bench/bench_alone
tests_bench_compass_alone_SOURCES = tests/bench/compass_alone_main.c tests/bench/compass_alone.c \
	tests/bench/compass_alone.h
tests_bench_compass_alone_LDADD = -lm
tests_bench_bench_alone_SOURCES = tests/bench/bench_alone.c tests/bench/compass_alone.c \
	tests/bench/compass_alone.h
tests_bench_bench_alone_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"' \
	-DMBD_BUILDDIR='"$(abs_top_builddir)"'
tests_bench_bench_alone_LDADD = libmbd/libmbd.la -lm
EXTRA_tests_bench_bench_alone_DEPENDENCIES = tests/bench/compass-alone$(EXEEXT)
# N step maps of either walker, for callgrind (doc/performance.md)
EXTRA_PROGRAMS += tests/bench/prof_map
tests_bench_prof_map_SOURCES = tests/bench/prof_map.c tests/bench/compass_alone.c \
	tests/bench/compass_alone.h
tests_bench_prof_map_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_bench_prof_map_LDADD = libmbd/libmbd.la -lm
EXTRA_DIST += doc/performance.md

# The spatial engine on the Whipple bicycle against the compass walker
# (issue 14 item 9): forward dynamics, the linearize process, generation
EXTRA_PROGRAMS += tests/bench/bench_bicycle
mbd_bench_list += tests/bench/bench_bicycle
tests_bench_bench_bicycle_SOURCES = tests/bench/bench_bicycle.c
tests_bench_bench_bicycle_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"' \
	-DMBD_BUILDDIR='"$(abs_top_builddir)"'
tests_bench_bench_bicycle_LDADD = libmbd/libmbd.la -lm
