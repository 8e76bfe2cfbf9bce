# libmbd/integ — one-step ODE integrators (RK4, DOPRI5) with interpolation
libmbd_libmbd_la_SOURCES += libmbd/integ/integ.c libmbd/integ/rk4.c libmbd/integ/dopri5.c libmbd/integ/integ_internal.h
noinst_HEADERS += libmbd/integ/integ.h
check_PROGRAMS += tests/test_integ
tests_test_integ_SOURCES = tests/test_integ.c
tests_test_integ_LDADD = libmbd/libmbd.la
