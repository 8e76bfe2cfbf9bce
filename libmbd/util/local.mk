libmbd_libmbd_la_SOURCES += libmbd/util/err.c libmbd/util/alloc.c libmbd/util/dense.c libmbd/util/cache.c
noinst_HEADERS += libmbd/util/err.h libmbd/util/alloc.h libmbd/util/dense.h libmbd/util/cache.h
