# tests/animate3d.mk — the 3D drawing of spatial models (m->draw3) and
# mbd-run animate's rotatable 3D view (issue 15 item 6)
check_PROGRAMS += tests/test_draw3d
tests_test_draw3d_SOURCES = tests/test_draw3d.c
tests_test_draw3d_LDADD = libmbd/libmbd.la
tests_test_draw3d_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
dist_check_SCRIPTS += tests/cli/animate3d.sh
EXTRA_DIST += tests/models/hostile-names-3d.xml
EXTRA_DIST += doc/figures/animation3d.png
