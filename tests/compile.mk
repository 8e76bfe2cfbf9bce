# tests/compile.mk — the model compiler (TMT equations against hand
# derivations, Table 2's dependent coordinates, backends) and bad model input
check_PROGRAMS += tests/test_compile
tests_test_compile_SOURCES = tests/test_compile.c
tests_test_compile_LDADD = libmbd/libmbd.la
tests_test_compile_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'
EXTRA_DIST += tests/models/tc-compass.xml tests/models/tc-dpend.xml
dist_check_SCRIPTS += tests/cli/bad_input.sh
EXTRA_DIST += tests/models/bad-malformed.xml tests/models/bad-unknown-element.xml \
  tests/models/bad-unknown-attr.xml tests/models/bad-missing-attr.xml \
  tests/models/bad-undef-param.xml tests/models/bad-circular.xml tests/models/bad-syntax.xml \
  tests/models/bad-mass-inf.xml tests/models/bad-mass-neg.xml tests/models/bad-massless-leg.xml \
  tests/models/bad-dup-param.xml tests/models/bad-dup-body.xml tests/models/bad-dup-contact.xml \
  tests/models/bad-joint-param.xml tests/models/bad-guard-contact.xml \
  tests/models/bad-spring-body.xml tests/models/bad-section-contact.xml \
  tests/models/bad-section-indep.xml tests/models/bad-section-swap.xml \
  tests/models/bad-xxe.xml tests/models/bad-xxe-marker.xml tests/models/bad-bomb.xml
EXTRA_DIST += tests/models/bad-reserved-pi.xml tests/models/bad-reserved-joint.xml \
  tests/models/bad-hinges-series.xml
