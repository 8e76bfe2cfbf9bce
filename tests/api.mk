# tests/api.mk — the public C API (libmbd/mbd.h) and the shared library's
# exported names.  test_api is compiled with the public header alone (no
# -DMBD_INTERNAL_API) and linked against the shared library (no -static), as
# a user's program is.
check_PROGRAMS += tests/test_api
tests_test_api_SOURCES = tests/test_api.c
tests_test_api_CPPFLAGS = -I$(top_srcdir) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
tests_test_api_CFLAGS = $(AM_CFLAGS) -pthread
tests_test_api_LDADD = libmbd/libmbd.la
tests_test_api_LDFLAGS = $(SAN_LDFLAGS) -pthread
dist_check_SCRIPTS += tests/cli/api_symbols.sh
EXTRA_DIST += tests/api_symbols.txt

# The C examples (doc/examples/): built (by `make`, not installed: as
# check_PROGRAMS they would count as TAP tests) against the build tree with
# the public header alone and checked by `make check` (tests/cli/examples.sh);
# installed with their check script under $(docdir)/examples, and built from
# there against the installed library through pkg-config by
# `make installcheck` (also with DESTDIR).
noinst_PROGRAMS = doc/examples/paper doc/examples/sweep
doc_examples_paper_SOURCES = doc/examples/paper.c
doc_examples_paper_CPPFLAGS = -I$(top_srcdir)
doc_examples_paper_LDADD = libmbd/libmbd.la -lm
doc_examples_paper_LDFLAGS = $(SAN_LDFLAGS)
doc_examples_sweep_SOURCES = doc/examples/sweep.c
doc_examples_sweep_CPPFLAGS = -I$(top_srcdir)
doc_examples_sweep_LDADD = libmbd/libmbd.la -lm
doc_examples_sweep_LDFLAGS = $(SAN_LDFLAGS)
dist_check_SCRIPTS += tests/cli/examples.sh
examplesdir = $(docdir)/examples
dist_examples_DATA = doc/examples/paper.c doc/examples/sweep.c doc/examples/check.sh

installcheck-local:
	@set -e; \
	pc='$(DESTDIR)$(pkgconfigdir)'; dir=`mktemp -d`; trap 'rm -rf "$$dir"' EXIT; \
	test -f "$$pc/libmbd.pc" || { echo "installcheck: no $$pc/libmbd.pc"; exit 1; }; \
	test ! -e '$(DESTDIR)$(includedir)/libmbd/compile/model.h' || \
	  { echo "installcheck: an internal header is installed"; exit 1; }; \
	flags=`PKG_CONFIG_PATH="$$pc" $(PKG_CONFIG) \
	  --define-variable=libdir='$(DESTDIR)$(libdir)' \
	  --define-variable=includedir='$(DESTDIR)$(includedir)' --cflags --libs libmbd`; \
	echo "installcheck: pkg-config --cflags --libs libmbd: $$flags"; \
	for ex in paper sweep; do \
	  $(CC) -std=c11 -Wall -Wextra -Werror -o "$$dir/$$ex" \
	    '$(DESTDIR)$(examplesdir)'/$$ex.c $$flags -lm; \
	done; \
	LD_LIBRARY_PATH='$(DESTDIR)$(libdir)'$${LD_LIBRARY_PATH:+:$$LD_LIBRARY_PATH}; \
	export LD_LIBRARY_PATH; \
	sh '$(DESTDIR)$(examplesdir)/check.sh' "$$dir/paper" "$$dir/sweep" \
	  '$(DESTDIR)$(modelsdir)/compass.xml' >"$$dir/tap"; \
	cat "$$dir/tap"; \
	if grep -q '^not ok' "$$dir/tap"; then echo "installcheck: FAILED"; exit 1; fi; \
	echo "installcheck: the examples pass against the installed library"
EXTRA_DIST += doc/api.md
