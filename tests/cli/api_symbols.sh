#!/bin/sh
# tests/cli/api_symbols.sh — the shared library exports the public API and
# nothing else: the dynamic symbols defined in libmbd.so are exactly the
# names of tests/api_symbols.txt (no internal mbd_ name such as
# mbd_gait_map, no name without the mbd_ prefix), besides the OpenMP
# runtime's named critical sections (.gomp_critical_user_*, which the
# compiler makes global); and those names are exactly the functions
# libmbd/mbd.h declares with MBD_API.
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
so="$MBD_BUILDDIR/libmbd/.libs/libmbd.so"
list="$MBD_SRCDIR/tests/api_symbols.txt"
hdr="$MBD_SRCDIR/libmbd/mbd.h"
if [ ! -f "$so" ]; then
  echo "1..0 # SKIP no shared library (configured --disable-shared)"
  exit 0
fi
if ! command -v nm >/dev/null 2>&1; then
  echo "1..0 # SKIP no nm"
  exit 0
fi
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT

grep -v '^#' "$list" | grep . | sort >"$tmp/public"
nm -D --defined-only "$so" | awk '{ print $NF }' | grep -v '^\.gomp_critical_user_' | sort -u >"$tmp/exported"
# a public API function name from each MBD_API declaration of the header
sed -n 's/^MBD_API[^(]*[ *]\(mbd_[a-z0-9_]*\)(.*/\1/p' "$hdr" | sort -u >"$tmp/declared"

comm -13 "$tmp/public" "$tmp/exported" >"$tmp/leaked"
test ! -s "$tmp/leaked"; ok $? "no name outside the public list is exported ($(wc -l <"$tmp/leaked") leaked: $(head -5 "$tmp/leaked" | tr '\n' ' '))"
grep -v '^mbd_' "$tmp/exported" >"$tmp/noprefix"
test ! -s "$tmp/noprefix"; ok $? "every exported name has the mbd_ prefix"
comm -23 "$tmp/public" "$tmp/exported" >"$tmp/missing"
test ! -s "$tmp/missing"; ok $? "every public name is exported ($(head -5 "$tmp/missing" | tr '\n' ' '))"
cmp -s "$tmp/public" "$tmp/declared"; ok $? "the public list = the MBD_API declarations of libmbd/mbd.h ($(diff "$tmp/public" "$tmp/declared" | grep '^[<>]' | head -3 | tr '\n' ' '))"
for internal in mbd_gait_map mbd_sim_run mbd_compile mbd_err_set mbd_xml_schema_rng; do
  if grep -qx "$internal" "$tmp/exported"; then r=1; else r=0; fi
  ok $r "internal $internal is not exported"
done
test "$(wc -l <"$tmp/exported")" -ge 40; ok $? "the library exports the API ($(wc -l <"$tmp/exported") names)"
echo "1..$n"
