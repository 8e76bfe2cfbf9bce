# tests/spatial.mk — spatial models (issue 14): the 3D TMT equations
# against Lagrange's equations from the energies, energy and angular
# momentum conservation, the intermediate-axis instability, planar models
# unchanged, bad spatial input
check_PROGRAMS += tests/test_spatial
tests_test_spatial_SOURCES = tests/test_spatial.c
tests_test_spatial_LDADD = libmbd/libmbd.la
tests_test_spatial_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
EXTRA_DIST += tests/models/compass3d-planar.xml tests/models/spatial-top.xml \
  tests/models/spatial-dpend.xml tests/models/spatial-freetop.xml \
  tests/models/spatial-slider.xml tests/models/spatial-stop.xml
dist_check_SCRIPTS += tests/cli/spatial.sh
