# libmbd/tape — flat instruction tapes compiled from the symbolic graph.
libmbd_libmbd_la_SOURCES += libmbd/tape/tape.c libmbd/tape/tape_internal.h \
	libmbd/tape/codegen.c libmbd/tape/fwdgen.c libmbd/tape/buildid.c
noinst_HEADERS += libmbd/tape/tape.h libmbd/tape/codegen.h
check_PROGRAMS += tests/test_tape
tests_test_tape_SOURCES = tests/test_tape.c
tests_test_tape_LDADD = libmbd/libmbd.la
EXTRA_PROGRAMS += tests/bench/bench_tape
mbd_bench_list += tests/bench/bench_tape
tests_bench_bench_tape_SOURCES = tests/bench/bench_tape.c
tests_bench_bench_tape_LDADD = libmbd/libmbd.la
# generated code (issue 16): bit for bit the interpreter's numbers
check_PROGRAMS += tests/test_codegen
tests_test_codegen_SOURCES = tests/test_codegen.c
tests_test_codegen_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_test_codegen_LDADD = libmbd/libmbd.la -lm
# the hoisted parameter-only prefix never survives a parameter change
check_PROGRAMS += tests/test_hoist
tests_test_hoist_SOURCES = tests/test_hoist.c
tests_test_hoist_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_test_hoist_LDADD = libmbd/libmbd.la -lm
# the back ends measured (make bench): cc against libgccjit (when found)
EXTRA_PROGRAMS += tests/bench/bench_codegen
mbd_bench_list += tests/bench/bench_codegen
tests_bench_bench_codegen_SOURCES = tests/bench/bench_codegen.c tests/bench/gen_models.c \
	tests/bench/gen_models.h
tests_bench_bench_codegen_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_bench_bench_codegen_LDADD = libmbd/libmbd.la -lm
if MBD_GCCJIT
tests_bench_bench_codegen_CPPFLAGS += -DMBD_HAVE_GCCJIT=1
tests_bench_bench_codegen_LDADD += -lgccjit
endif
