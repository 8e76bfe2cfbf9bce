# tests/models.mk — the model library (issue 6): every model in models/
# finds its gait, limiting cases, energy conservation
dist_models_DATA += models/simplest.xml models/goswami.xml models/roundfoot-hipmass.xml \
	models/kneed.xml models/asymmetric.xml models/hipspring.xml models/rimless.xml \
	models/bicycle.xml
EXTRA_DIST += doc/models.md
check_PROGRAMS += tests/test_models
tests_test_models_SOURCES = tests/test_models.c
tests_test_models_LDADD = libmbd/libmbd.la
tests_test_models_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
EXTRA_DIST += tests/models/tk-locked.xml
# the rimless spoked wheel in 3D (issue 15 item 4): the planar closed form,
# the exact Jacobian, the family of headings, the lateral verdict
dist_models_DATA += models/rimless3d.xml
check_PROGRAMS += tests/test_rimless3d
tests_test_rimless3d_SOURCES = tests/test_rimless3d.c
tests_test_rimless3d_LDADD = libmbd/libmbd.la
tests_test_rimless3d_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
dist_check_SCRIPTS += tests/cli/rimless3d.sh
