# libmbd/prov — the provenance of a run (version, features, model hash, parameters)
libmbd_libmbd_la_SOURCES += libmbd/prov/prov.c
noinst_HEADERS += libmbd/prov/prov.h
