# tests/basin.mk — basins of attraction (libmbd/gait/basin.c, mbd-run basin)
check_PROGRAMS += tests/test_basin
tests_test_basin_SOURCES = tests/test_basin.c
tests_test_basin_LDADD = libmbd/libmbd.la
tests_test_basin_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
dist_check_SCRIPTS += tests/cli/basin.sh
EXTRA_PROGRAMS += tests/bench/bench_basin
mbd_bench_list += tests/bench/bench_basin
tests_bench_bench_basin_SOURCES = tests/bench/bench_basin.c
tests_bench_bench_basin_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_bench_bench_basin_LDADD = libmbd/libmbd.la
# --resume of basin and sweep: the run's record, RFC 4180 names, CRLF (issue 21)
dist_check_SCRIPTS += tests/cli/resume.sh
EXTRA_DIST += tests/models/csv-names.xml
