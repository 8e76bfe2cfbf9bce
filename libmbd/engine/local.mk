# libmbd/engine — run state, DAE (5), impact (6), projections
libmbd_libmbd_la_SOURCES += libmbd/engine/engine.c
noinst_HEADERS += libmbd/engine/engine.h
libmbd_libmbd_la_SOURCES += libmbd/engine/tangent.c
noinst_HEADERS += libmbd/engine/tangent.h
libmbd_libmbd_la_SOURCES += libmbd/engine/reduced.c
noinst_HEADERS += libmbd/engine/reduced.h
