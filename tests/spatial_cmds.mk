# tests/spatial_cmds.mk — every analysis command on spatial models (issue 15
# item 5): the drawing's lateral coordinates, the lateral and top plot
# panels, and each mbd-run command on spatial walkers with a section
check_PROGRAMS += tests/test_draw3d
tests_test_draw3d_SOURCES = tests/test_draw3d.c
tests_test_draw3d_LDADD = libmbd/libmbd.la
tests_test_draw3d_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
EXTRA_DIST += tests/models/c3d-point-rimless-lean.xml tests/models/hipspring3d-planar.xml \
  tests/models/simplest3d-planar.xml
dist_check_SCRIPTS += tests/cli/spatial_cmds.sh
