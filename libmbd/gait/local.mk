# libmbd/gait — Poincaré map, Jacobian, eigenvalues, Newton fixed points
libmbd_libmbd_la_SOURCES += libmbd/gait/gait.c libmbd/gait/sweep.c
nobase_include_HEADERS += libmbd/gait/gait.h
