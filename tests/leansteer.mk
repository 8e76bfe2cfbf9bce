# tests/leansteer.mk — a walker that steers by leaning, models/leansteer3d.xml
# (issue 15 item 3): compass3d.xml with tilted ankle hinges
dist_models_DATA += models/leansteer3d.xml
check_PROGRAMS += tests/test_leansteer
tests_test_leansteer_SOURCES = tests/test_leansteer.c
tests_test_leansteer_LDADD = libmbd/libmbd.la
tests_test_leansteer_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
