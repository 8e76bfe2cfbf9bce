# tests/slide.mk — Coulomb sliding (slide="coulomb")
check_PROGRAMS += tests/test_slide
tests_test_slide_SOURCES = tests/test_slide.c
tests_test_slide_LDADD = libmbd/libmbd.la
tests_test_slide_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
dist_check_SCRIPTS += tests/cli/slide.sh
EXTRA_DIST += tests/models/sl-block.xml tests/models/sl-cart.xml tests/models/sl-compass.xml tests/models/sl-drop.xml \
  tests/models/bad-slide-nomu.xml tests/models/bad-slide-stop.xml tests/models/bad-slide-spatial.xml
