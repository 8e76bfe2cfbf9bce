#!/bin/sh
# tests/fuzz/fuzz.sh — build the libFuzzer harnesses straight from the
# library sources and run each for FUZZ_SECONDS seconds (called by `make fuzz`,
# see tests/fuzz/fuzz.mk).  Environment: SRCDIR, BUILDDIR (absolute),
# FUZZ_SECONDS (default 60), FUZZ_HARNESSES (default "xml expr cli"),
# FUZZ_CC (default clang),
# XML2_CFLAGS, XML2_LIBS, LIBS_EXTRA.  Without clang and its libFuzzer
# runtime it prints a skip message and exits 0.  Crash inputs are left in
# BUILDDIR/tests/fuzz/out/<harness>/ (copy them to tests/fuzz/regress/<harness>/
# after fixing; `make check` replays that directory).
set -u
: "${SRCDIR:?}" "${BUILDDIR:?}"
secs=${FUZZ_SECONDS:-60}
cc=${FUZZ_CC:-clang}
harnesses=${FUZZ_HARNESSES:-xml expr cli}
xml2_cflags=${XML2_CFLAGS:-$(pkg-config --cflags libxml-2.0 2>/dev/null)}
xml2_libs=${XML2_LIBS:-$(pkg-config --libs libxml-2.0 2>/dev/null || echo -lxml2)}
libs="$xml2_libs -llapack -lblas -lcholmod -lm ${LIBS_EXTRA:-}"
fdir=$BUILDDIR/tests/fuzz
mkdir -p "$fdir"

skip() {
  echo "fuzz: SKIP: $1"
  echo "fuzz: to fuzz, install clang and its libFuzzer runtime: apt-get install clang libclang-rt-14-dev"
  exit 0
}
command -v "$cc" >/dev/null 2>&1 || skip "no $cc found"
printf '#include <stddef.h>\n#include <stdint.h>\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n);\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; (void)n; return 0; }\n' > "$fdir/probe.c"
"$cc" -fsanitize=fuzzer,address,undefined "$fdir/probe.c" -o "$fdir/probe" >/dev/null 2>&1 ||
  skip "$cc cannot link -fsanitize=fuzzer,address,undefined"
rm -f "$fdir/probe" "$fdir/probe.c"
[ -f "$BUILDDIR/libmbd/xml/schema.c" ] || { echo "fuzz: $BUILDDIR/libmbd/xml/schema.c missing"; exit 1; }

# the library sources (the generated schema.c is added from the build dir;
# in an in-tree build it is also among them: leave it out here)
libsrc=$(ls "$SRCDIR"/libmbd/*/*.c | grep -v "/libmbd/xml/schema\.c$")
cflags="-g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -std=c11 -D_POSIX_C_SOURCE=200809L -DMBD_INTERNAL_API -I$SRCDIR -I$BUILDDIR $xml2_cflags"

"$SRCDIR/tests/fuzz/seeds.sh" "$SRCDIR" "$fdir/seeds" || exit 1
status=0
run_one() {
  h=$1
  extra=""
  [ "$h" = cli ] && extra="$SRCDIR/mbd-run/cli.c -DMBD_DEFAULT_MODEL=\"compass.xml\""
  echo "fuzz: building fuzz_$h"
  # shellcheck disable=SC2086
  "$cc" $cflags -o "$fdir/fuzz_$h" "$SRCDIR/tests/fuzz/fuzz_$h.c" $extra $libsrc \
    "$BUILDDIR/libmbd/xml/schema.c" $libs || return 1
  mkdir -p "$fdir/corpus/$h" "$fdir/out/$h"
  maxlen=4096
  [ "$h" = xml ] && maxlen=16384
  echo "fuzz: running fuzz_$h for $secs s"
  ( cd "$fdir/out/$h" &&
    UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "$fdir/fuzz_$h" -max_total_time="$secs" -max_len=$maxlen -timeout=20 -rss_limit_mb=3072 \
      -close_fd_mask=2 -print_final_stats=1 -dict="$SRCDIR/tests/fuzz/mbd.dict" \
      "$fdir/corpus/$h" "$fdir/seeds/$h" >"$fdir/fuzz_$h.log" 2>&1 )
  r=$?
  grep -E '^stat::number_of_executed_units|^stat::new_units_added|^stat::peak_rss_mb' "$fdir/fuzz_$h.log" | sed "s/^/fuzz_$h: /"
  if [ $r -ne 0 ]; then
    echo "fuzz: fuzz_$h FOUND A PROBLEM (exit $r); see $fdir/fuzz_$h.log and $fdir/out/$h/"
    grep -E 'ERROR:|SUMMARY:|^    #[0-9] ' "$fdir/fuzz_$h.log" | head -n 20
    return 1
  fi
  return 0
}
for h in $harnesses; do
  run_one "$h" || status=1
done
exit $status
