# tests/gait.mk — the paper check (fixed point, eigenvalues)
check_PROGRAMS += tests/test_gait
tests_test_gait_SOURCES = tests/test_gait.c
tests_test_gait_LDADD = libmbd/libmbd.la
tests_test_gait_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'

# the section check, the fixed-point flag and Newton's failure message (issue 20)
check_PROGRAMS += tests/test_section
tests_test_section_SOURCES = tests/test_section.c
tests_test_section_LDADD = libmbd/libmbd.la
tests_test_section_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
EXTRA_DIST += tests/models/kneed-roundfoot.xml

# constraints that exist only at velocity level: rolling="velocity" (issue 14, item 3)
check_PROGRAMS += tests/test_vrolling
tests_test_vrolling_SOURCES = tests/test_vrolling.c
tests_test_vrolling_LDADD = libmbd/libmbd.la
tests_test_vrolling_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
EXTRA_DIST += tests/models/compass-vrolling.xml tests/models/bad-section-vrate.xml
# the provenance of a run: SHA-256 vectors, mbd_prov_fill (issue 19)
check_PROGRAMS += tests/test_prov
tests_test_prov_SOURCES = tests/test_prov.c
tests_test_prov_LDADD = libmbd/libmbd.la
tests_test_prov_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'

# floor disturbances, the Gait Sensitivity Norm, the survivable step (issue 18)
check_PROGRAMS += tests/test_disturb
tests_test_disturb_SOURCES = tests/test_disturb.c
tests_test_disturb_LDADD = libmbd/libmbd.la
tests_test_disturb_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
# the GSN against one exact Jacobian, the survivable-step bisection, the
# parameter study on 1 and 2 threads (make bench)
EXTRA_PROGRAMS += tests/bench/bench_gsn
mbd_bench_list += tests/bench/bench_gsn
tests_bench_bench_gsn_SOURCES = tests/bench/bench_gsn.c
tests_bench_bench_gsn_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_bench_bench_gsn_LDADD = libmbd/libmbd.la -lm

# stochastic terrain: the mean first-passage time (issue 18)
check_PROGRAMS += tests/test_mfpt
tests_test_mfpt_SOURCES = tests/test_mfpt.c
tests_test_mfpt_LDADD = libmbd/libmbd.la
tests_test_mfpt_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
EXTRA_PROGRAMS += tests/bench/bench_mfpt
mbd_bench_list += tests/bench/bench_mfpt
tests_bench_bench_mfpt_SOURCES = tests/bench/bench_mfpt.c
tests_bench_bench_mfpt_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_bench_bench_mfpt_LDADD = libmbd/libmbd.la
# where the chain loses steps against Monte Carlo (doc/tutorial.md); built on demand, never run by make bench
EXTRA_PROGRAMS += tests/bench/mfpt_gap
tests_bench_mfpt_gap_SOURCES = tests/bench/mfpt_gap.c
tests_bench_mfpt_gap_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_bench_mfpt_gap_CFLAGS = $(AM_CFLAGS) $(OPENMP_CFLAGS)
tests_bench_mfpt_gap_LDADD = libmbd/libmbd.la -lm
# the multi-floor step map = K separate maps, bit for bit
check_PROGRAMS += tests/test_multifloor
tests_test_multifloor_SOURCES = tests/test_multifloor.c
tests_test_multifloor_LDADD = libmbd/libmbd.la
tests_test_multifloor_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"' -DMBD_INTERNAL_API
# the multi-floor map against K separate maps (CPU time, bits)
EXTRA_PROGRAMS += tests/bench/bench_multifloor
mbd_bench_list += tests/bench/bench_multifloor
tests_bench_bench_multifloor_SOURCES = tests/bench/bench_multifloor.c
tests_bench_bench_multifloor_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_bench_bench_multifloor_LDADD = libmbd/libmbd.la
# the issue's chain benchmark: 50^3 vertices x 20 heights in full (long)
EXTRA_PROGRAMS += tests/bench/bench_mfpt_chain
mbd_bench_list += tests/bench/bench_mfpt_chain
tests_bench_bench_mfpt_chain_SOURCES = tests/bench/bench_mfpt_chain.c
tests_bench_bench_mfpt_chain_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_bench_bench_mfpt_chain_LDADD = libmbd/libmbd.la
