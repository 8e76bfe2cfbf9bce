# libmbd/api — the public C API (libmbd/mbd.h, the one installed header): a
# thin layer over the stages; the only names the shared library exports
# (doc/api.md; tests/cli/api_symbols.sh checks them)
libmbd_libmbd_la_SOURCES += libmbd/api/model.c libmbd/api/state.c libmbd/api/analysis.c
noinst_HEADERS += libmbd/api/api.h
