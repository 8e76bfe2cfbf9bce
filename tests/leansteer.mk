# tests/leansteer.mk — a walker that steers by leaning, models/leansteer3d.xml
# (issue 15 item 3): compass3d.xml with tilted ankle hinges
dist_models_DATA += models/leansteer3d.xml
check_PROGRAMS += tests/test_leansteer
tests_test_leansteer_SOURCES = tests/test_leansteer.c
tests_test_leansteer_LDADD = libmbd/libmbd.la
tests_test_leansteer_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
# tests/test_codegen compiles every bundled model: leansteer3d.xml is the
# largest (4254 tape instructions, 12.5 s to compile on a loaded machine;
# the whole test_codegen took 26.8 s of CPU with it, 23.5 s without, 25 Dec 2026)
