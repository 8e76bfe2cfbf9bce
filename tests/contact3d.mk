# tests/contact3d.mk — the spatial feet on the slope (issue 14 item 4):
# sphere and disc/torus rolling without slip on the velocities, closed
# forms, energy, no slip, the coin, the cyclic spin, a flat disc refused
check_PROGRAMS += tests/test_contact3d
tests_test_contact3d_SOURCES = tests/test_contact3d.c
tests_test_contact3d_LDADD = libmbd/libmbd.la
tests_test_contact3d_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
EXTRA_DIST += tests/models/c3d-drop.xml tests/models/c3d-sphere.xml tests/models/c3d-disc.xml tests/models/c3d-disc-flat.xml
dist_check_SCRIPTS += tests/cli/contact3d.sh

# the Whipple benchmark bicycle from models/bicycle.xml: the published
# eigenvalues, weave and capsize speeds, the nonlinear motion (issue 14 item 6)
check_PROGRAMS += tests/test_bicycle
tests_test_bicycle_SOURCES = tests/test_bicycle.c
tests_test_bicycle_LDADD = libmbd/libmbd.la
tests_test_bicycle_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
# the point foot: a pin with two anchors (x, z) on one contact
check_PROGRAMS += tests/test_pointfoot
tests_test_pointfoot_SOURCES = tests/test_pointfoot.c
tests_test_pointfoot_LDADD = libmbd/libmbd.la
tests_test_pointfoot_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
EXTRA_DIST += tests/models/c3d-point.xml tests/models/c3d-point-rimless.xml
