# libmbd/hybrid — modes, events, impacts, the simulation driver
libmbd_libmbd_la_SOURCES += libmbd/hybrid/hybrid.c
noinst_HEADERS += libmbd/hybrid/hybrid.h
