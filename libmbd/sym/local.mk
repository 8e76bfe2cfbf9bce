# libmbd/sym — hash-consed symbolic expression graph (construction with
# simplification, differentiation, evaluation, parsing and printing).
libmbd_libmbd_la_SOURCES += libmbd/sym/sym.c libmbd/sym/diff.c libmbd/sym/parse.c libmbd/sym/print.c libmbd/sym/sym_internal.h
noinst_HEADERS += libmbd/sym/sym.h
check_PROGRAMS += tests/test_sym
tests_test_sym_SOURCES = tests/test_sym.c
tests_test_sym_LDADD = libmbd/libmbd.la
check_PROGRAMS += tests/test_parse
tests_test_parse_SOURCES = tests/test_parse.c
tests_test_parse_LDADD = libmbd/libmbd.la
