# libmbd/xml — reading model files (the only code that includes libxml2)

libmbd_libmbd_la_SOURCES += libmbd/xml/load.c libmbd/xml/spec.c libmbd/xml/spec_cache.c
noinst_HEADERS += libmbd/xml/spec.h libmbd/xml/xml.h libmbd/xml/spec_cache.h

# The RelaxNG schema is compiled into the library (an installed mbd-run needs
# no data file): libmbd/xml/schema.c, generated in the build directory from
# $(srcdir)/models/mbd.rng with POSIX od and awk, defines
#   const char mbd_xml_schema_rng[];  const size_t mbd_xml_schema_rng_len;
# (every byte as an octal escape, so any content is safe in the literal).
nodist_libmbd_libmbd_la_SOURCES += libmbd/xml/schema.c
BUILT_SOURCES += libmbd/xml/schema.c
CLEANFILES += libmbd/xml/schema.c
EXTRA_DIST += models/mbd.rng

libmbd/xml/schema.c: $(srcdir)/models/mbd.rng
	$(AM_V_GEN)$(MKDIR_P) libmbd/xml && { \
	  echo '/* Generated from models/mbd.rng by libmbd/xml/local.mk; do not edit. */'; \
	  echo '#include <stddef.h>'; \
	  echo 'const char mbd_xml_schema_rng[] ='; \
	  od -A n -t o1 -v $(srcdir)/models/mbd.rng | \
	    $(AWK) '{ s = ""; for (i = 1; i <= NF; i++) s = s "\\" $$i; if (NF) print "  \"" s "\"" }'; \
	  echo '  "";'; \
	  echo 'const size_t mbd_xml_schema_rng_len = sizeof mbd_xml_schema_rng - 1;'; \
	} > $@-t && mv $@-t $@

check_PROGRAMS += tests/test_xml
tests_test_xml_SOURCES = tests/test_xml.c
tests_test_xml_LDADD = libmbd/libmbd.la
tests_test_xml_CPPFLAGS = $(AM_CPPFLAGS) -DMBD_SRCDIR='"$(abs_top_srcdir)"'

EXTRA_DIST += \
	tests/xml/all.xml \
	tests/xml/compass.xml \
	tests/xml/bad-empty-attr.xml \
	tests/xml/bad-empty.xml \
	tests/xml/bad-entity-undeclared.xml \
	tests/xml/bad-hinge-axis.xml \
	tests/xml/bad-initial-child.xml \
	tests/xml/bad-liftoff-hold.xml \
	tests/xml/bad-joint-type.xml \
	tests/xml/bad-laughs.xml \
	tests/xml/bad-liftoff.xml \
	tests/xml/bad-missing-attr.xml \
	tests/xml/bad-namespace.xml \
	tests/xml/bad-nesting.xml \
	tests/xml/bad-no-world.xml \
	tests/xml/bad-primes.xml \
	tests/xml/bad-root.xml \
	tests/xml/bad-shape.xml \
	tests/xml/bad-slide-noaxis.xml \
	tests/xml/bad-stop-both.xml \
	tests/xml/bad-stop-none.xml \
	tests/xml/bad-swap-attr.xml \
	tests/xml/bad-text.xml \
	tests/xml/bad-two-inertials.xml \
	tests/xml/bad-two-sections.xml \
	tests/xml/bad-two-worlds.xml \
	tests/xml/bad-unclosed.xml \
	tests/xml/bad-unknown-attr.xml \
	tests/xml/bad-unknown-element.xml \
	tests/xml/bad-vector-comma.xml \
	tests/xml/bad-vector-commas.xml \
	tests/xml/bad-vector-empty.xml \
	tests/xml/bad-vector-paren.xml \
	tests/xml/bad-vector-three.xml \
	tests/xml/bad-xxe-external.xml \
	tests/xml/bad-xxe.xml

# installed too, for checking models by hand (xmllint --relaxng)
dist_models_DATA += models/mbd.rng
