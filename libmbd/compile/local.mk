# libmbd/compile — spec -> immutable model (TMT equations, tapes)
libmbd_libmbd_la_SOURCES += libmbd/compile/compile.c libmbd/compile/compile_internal.h \
	libmbd/compile/compiler.h libmbd/compile/names.c libmbd/compile/params.c \
	libmbd/compile/kinematics.c libmbd/compile/contacts.c \
	libmbd/compile/tmt.c libmbd/compile/events.c libmbd/compile/tapes.c \
	libmbd/compile/reduce.c
noinst_HEADERS += libmbd/compile/model.h
