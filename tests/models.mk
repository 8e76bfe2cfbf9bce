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
