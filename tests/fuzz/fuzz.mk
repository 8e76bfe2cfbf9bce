# tests/fuzz/fuzz.mk — `make fuzz`: build the libFuzzer harnesses of
# tests/fuzz/ with clang (-fsanitize=fuzzer,address,undefined, straight from
# the library sources) and run each for FUZZ_SECONDS seconds
# (`make fuzz FUZZ_SECONDS=300`; FUZZ_HARNESSES="xml expr cli" picks some).
# Skips with a message and success when clang's libFuzzer is not installed.
# `make check` replays tests/fuzz/regress/ and the seeds through the same
# entry points with the ordinary compiler (tests/test_fuzz_replay_*).
FUZZ_SECONDS = 60
FUZZ_HARNESSES = xml expr cli
FUZZ_CC = clang

fuzz: libmbd/xml/schema.c
	SRCDIR='$(abs_top_srcdir)' BUILDDIR='$(abs_top_builddir)' \
	FUZZ_SECONDS='$(FUZZ_SECONDS)' FUZZ_HARNESSES='$(FUZZ_HARNESSES)' FUZZ_CC='$(FUZZ_CC)' \
	XML2_CFLAGS='$(XML2_CFLAGS)' XML2_LIBS='$(XML2_LIBS)' \
	$(SHELL) $(srcdir)/tests/fuzz/fuzz.sh
.PHONY: fuzz

EXTRA_DIST += tests/fuzz/fuzz.sh tests/fuzz/seeds.sh tests/fuzz/mbd.dict \
	tests/fuzz/fuzz_xml.c tests/fuzz/fuzz_expr.c tests/fuzz/fuzz_cli.c \
	tests/fuzz/seed tests/fuzz/regress
