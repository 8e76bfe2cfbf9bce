# tests/harden.mk — hardening (issue 9): the fuzz corpus replayed through the
# harnesses' entry points, the documented limits (doc/limits.md), the
# allocation-failure walk, numerical failures, atomic output files; and
# `make check-valgrind`.
check_PROGRAMS += tests/test_fuzz_replay_xml tests/test_fuzz_replay_expr tests/test_fuzz_replay_cli
tests_test_fuzz_replay_xml_SOURCES = tests/test_fuzz_replay.c tests/fuzz/fuzz_xml.c
tests_test_fuzz_replay_xml_LDADD = libmbd/libmbd.la
tests_test_fuzz_replay_xml_CPPFLAGS = $(AM_CPPFLAGS) -DREPLAY_XML -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_test_fuzz_replay_expr_SOURCES = tests/test_fuzz_replay.c tests/fuzz/fuzz_expr.c
tests_test_fuzz_replay_expr_LDADD = libmbd/libmbd.la
tests_test_fuzz_replay_expr_CPPFLAGS = $(AM_CPPFLAGS) -DREPLAY_EXPR -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_test_fuzz_replay_cli_SOURCES = tests/test_fuzz_replay.c tests/fuzz/fuzz_cli.c mbd-run/cli.c
tests_test_fuzz_replay_cli_LDADD = libmbd/libmbd.la
tests_test_fuzz_replay_cli_CPPFLAGS = $(AM_CPPFLAGS) -DREPLAY_CLI -DMBD_SRCDIR='"$(abs_top_srcdir)"' \
	-DMBD_DEFAULT_MODEL='"compass.xml"'

check_PROGRAMS += tests/test_alloc
tests_test_alloc_SOURCES = tests/test_alloc.c
tests_test_alloc_LDADD = libmbd/libmbd.la
tests_test_alloc_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'

check_PROGRAMS += tests/test_numfail
tests_test_numfail_SOURCES = tests/test_numfail.c
tests_test_numfail_LDADD = libmbd/libmbd.la
tests_test_numfail_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'

dist_check_SCRIPTS += tests/cli/output_safety.sh
EXTRA_DIST += tests/models/hf-massless.xml tests/models/hf-shortleg.xml tests/models/hf-stiff.xml \
	doc/limits.md

# `make check-valgrind`: every C test program of the suite under valgrind
# memcheck (--error-exitcode=1 --leak-check=full); MBD_TEST_LIGHT=1 makes the
# tests skip their checks that need hundreds of MB.  Logs in
# tests/valgrind/<test>.log.  Fails if any program has a memcheck error, a
# definite leak, or a failing check.
VALGRIND = valgrind
VALGRIND_FLAGS = --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite,indirect \
	--show-leak-kinds=definite,indirect --track-origins=no --num-callers=30 -q
check-valgrind: $(check_PROGRAMS)
	@command -v $(VALGRIND) >/dev/null 2>&1 || { echo "check-valgrind: valgrind not found (apt-get install valgrind)"; exit 1; }
	@$(MKDIR_P) tests/valgrind; fail=0; \
	for p in $(check_PROGRAMS); do \
	  b=`basename $$p`; \
	  if test -f $(top_builddir)/$$p; then :; else continue; fi; \
	  MBD_SRCDIR='$(abs_top_srcdir)' MBD_BUILDDIR='$(abs_top_builddir)' MBD_TEST_LIGHT=1 \
	    $(LIBTOOL) --mode=execute $(VALGRIND) $(VALGRIND_FLAGS) --log-file=tests/valgrind/$$b.log \
	    ./$$p >tests/valgrind/$$b.out 2>&1; r=$$?; \
	  nok=`grep -c '^not ok' tests/valgrind/$$b.out`; \
	  if test -s tests/valgrind/$$b.log; then mc="memcheck ERRORS (tests/valgrind/$$b.log)"; fail=1; else mc="memcheck clean"; fi; \
	  if test $$r -eq 0; then echo "PASS: $$p ($$mc)"; \
	  else echo "FAIL: $$p (exit $$r, $$nok failing checks, $$mc)"; fail=1; fi; \
	done; exit $$fail
.PHONY: check-valgrind
