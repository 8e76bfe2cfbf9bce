# tests/bench/compass.mk — the generic engine against a hand-specialised
# compass walker (issue 5 item 7): `make bench` builds and runs it.
EXTRA_PROGRAMS += tests/bench/bench_compass
mbd_bench_list += tests/bench/bench_compass
tests_bench_bench_compass_SOURCES = tests/bench/bench_compass.c tests/bench/compass_hand.c \
	tests/bench/compass_hand.h
tests_bench_bench_compass_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"' \
	-DMBD_BUILDDIR='"$(abs_top_builddir)"'
tests_bench_bench_compass_LDADD = libmbd/libmbd.la -lm
