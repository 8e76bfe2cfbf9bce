# tests/compass3d.mk — mirrored sections (<section negate>) and the paper's
# walker in space, models/compass3d.xml (issue 15 items 1 and 2)
dist_models_DATA += models/compass3d.xml
check_PROGRAMS += tests/test_compass3d
tests_test_compass3d_SOURCES = tests/test_compass3d.c
tests_test_compass3d_LDADD = libmbd/libmbd.la
tests_test_compass3d_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
