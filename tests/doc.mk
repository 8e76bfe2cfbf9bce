# tests/doc.mk — the doc test: the outputs and the quoted results in the user
# docs are the program's (tests/doc/doctest.py; the markers: doc/doc-test.md),
# and the doc test's own test on a fixture.  `make doc-update` rewrites the
# docs from the program, then checks again and lists what still differs.
dist_check_SCRIPTS += tests/doc/doctest.sh tests/doc/selftest.sh
EXTRA_DIST += tests/doc/doctest.py tests/doc/selftest.md doc/doc-test.md
doc-update: mbd-run/mbd-run$(EXEEXT)
	MBD_SRCDIR='$(abs_top_srcdir)' MBD_BUILDDIR='$(abs_top_builddir)' python3 '$(top_srcdir)/tests/doc/doctest.py' --update -q
	MBD_SRCDIR='$(abs_top_srcdir)' MBD_BUILDDIR='$(abs_top_builddir)' python3 '$(top_srcdir)/tests/doc/doctest.py' -q
.PHONY: doc-update
