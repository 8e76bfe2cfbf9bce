#!/bin/sh
# tests/cli/spec_cache.sh — model files read before are not parsed again
# (libmbd/xml/spec_cache.h, issue 16): the second run of a model loads
# neither libxml2 nor ICU, and gives the same output byte for byte; the
# cached spec of every bundled model equals the parsed one (mbd-run info);
# a truncated, corrupted or group-writable entry is not used but replaced;
# a bad model file is never stored; concurrent first runs agree and leave
# one entry; an unusable cache directory is skipped; a message about a
# cached model names the file of this run; without libxml2 a cached model
# still runs and an uncached one is one clear error.
run="$MBD_BUILDDIR/mbd-run/mbd-run"
src="$MBD_SRCDIR"
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
skip() { n=$((n + 1)); echo "ok $n # SKIP $1"; }
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
XDG_CACHE_HOME="$tmp/cache"; export XDG_CACHE_HOME
unset MBD_SPEC_CACHE MBD_LIBXML2
cache="$tmp/cache/libmbd"
entries() { ls "$cache" 2>/dev/null | grep -c '\.spec$'; }
model="$src/models/compass.xml"

"$run" fixedpoint "$model" >"$tmp/cold.out" 2>&1; rc=$?
[ $rc = 0 ] && [ "$(entries)" = 1 ]
ok $? "the first run stores one entry (exit $rc, $(entries) entries)"
"$run" fixedpoint "$model" >"$tmp/warm.out" 2>&1
MBD_SPEC_CACHE=off "$run" fixedpoint "$model" >"$tmp/off.out" 2>&1
cmp -s "$tmp/cold.out" "$tmp/warm.out" && cmp -s "$tmp/cold.out" "$tmp/off.out"
ok $? "the cached run's output is the parsed run's, byte for byte"

libs=$(LD_DEBUG=libs "$run" fixedpoint "$model" 2>&1 >/dev/null)
if printf '%s\n' "$libs" | grep -q 'calling init'; then
  # (the sanitizer runtime brings libstdc++ itself)
  pat='libxml2|libicu|libstdc\+\+'
  [ "${MBD_SANITIZERS:-no}" = yes ] && pat='libxml2|libicu'
  ! printf '%s\n' "$libs" | grep -Eq "$pat"
  ok $? "a cached model loads none of: $pat"
  libs=$(MBD_SPEC_CACHE=off LD_DEBUG=libs "$run" fixedpoint "$model" 2>&1 >/dev/null)
  printf '%s\n' "$libs" | grep -q 'calling init.*libxml2'
  ok $? "with MBD_SPEC_CACHE=off the file is parsed (libxml2 loaded)"
else
  skip "LD_DEBUG=libs lists nothing (not glibc's loader)"
  skip "LD_DEBUG=libs lists nothing"
fi

out=$(MBD_LIBXML2=/nonexistent/libxml2.so.2 "$run" fixedpoint "$model" 2>&1); rc=$?
[ $rc = 0 ] && printf '%s\n' "$out" | grep -q 'verdict: stable'
ok $? "a cached model runs without libxml2 (exit $rc)"
err=$(MBD_SPEC_CACHE=off MBD_LIBXML2=/nonexistent/libxml2.so.2 "$run" fixedpoint "$model" 2>&1); rc=$?
[ $rc = 1 ] && [ "$(printf '%s\n' "$err" | wc -l)" = 1 ] &&
  printf '%s\n' "$err" | grep -q "compass.xml: reading a model file needs the libxml2 library /nonexistent/libxml2.so.2, which cannot be loaded"
ok $? "an uncached model without libxml2: exit 1, one line naming file and library ($err)"

# every bundled model: the cached spec says what the parsed one says
bad=""
for f in "$src"/models/*.xml "$src"/tests/models/*.xml; do
  case $f in */bad-*) continue ;; esac
  # (less the timings)
  a=$(MBD_SPEC_CACHE=off "$run" info "$f" 2>&1; echo "rc=$?")
  "$run" info "$f" >/dev/null 2>&1
  b=$("$run" info "$f" 2>&1; echo "rc=$?")
  a=$(printf '%s\n' "$a" | grep -v ' time: ')
  b=$(printf '%s\n' "$b" | grep -v ' time: ')
  [ "$a" = "$b" ] || bad="$bad $(basename "$f")"
done
[ -z "$bad" ]
ok $? "mbd-run info from the cache = from the parse, every model of models/ and tests/models/${bad:+ (differ:$bad)}"

# a bad file is never stored: its messages always come from the loader
before=$(entries)
for f in "$src"/tests/xml/bad-unknown-attr.xml "$src"/tests/xml/bad-unclosed.xml \
  "$src"/tests/xml/bad-missing-attr.xml "$src"/tests/xml/bad-xxe.xml; do
  "$run" info "$f" >/dev/null 2>&1
done
[ "$(entries)" = "$before" ]
ok $? "files the loader refuses are not stored"

# the entry of compass.xml, damaged in three ways: not used, replaced
rm -rf "$cache"
"$run" fixedpoint "$model" >/dev/null 2>&1
e=$(ls "$cache"/*.spec)
size=$(wc -c <"$e")
damaged() {   # $1: what; the entry was damaged just before
  libs=$(LD_DEBUG=libs "$run" fixedpoint "$model" 2>&1 >"$tmp/d.out")
  cmp -s "$tmp/d.out" "$tmp/cold.out" && [ "$(wc -c <"$e")" = "$size" ] &&
    [ "$(stat -c %a "$e")" = 600 ] &&
    { ! printf '%s\n' "$libs" | grep -q 'calling init' || printf '%s\n' "$libs" | grep -q 'calling init.*libxml2'; }
  ok $? "$1: parsed again (same output), the entry rewritten"
}
head -c $((size / 2)) "$e" >"$tmp/half" && cat "$tmp/half" >"$e"
damaged "a truncated entry"
printf 'X' | dd of="$e" bs=1 seek=$((size / 2)) conv=notrunc 2>/dev/null
damaged "an entry with a changed byte"
chmod 0666 "$e"
damaged "an entry writable by others"

# one byte of the model changed: another entry, the new model's result
sed 's/name="gamma" value="0.01"/name="gamma" value="0.011"/' "$model" >"$tmp/steeper.xml"
"$run" fixedpoint "$tmp/steeper.xml" >"$tmp/s1.out" 2>&1
MBD_SPEC_CACHE=off "$run" fixedpoint "$tmp/steeper.xml" >"$tmp/s2.out" 2>&1
! cmp -s "$tmp/s1.out" "$tmp/cold.out" && cmp -s "$tmp/s1.out" "$tmp/s2.out" && [ "$(entries)" = 2 ]
ok $? "a changed file is another entry with its own result"

# the file name in a message is this run's, not the stored one's
cp "$src/tests/models/bad-undef-param.xml" "$tmp/first.xml"
cp "$src/tests/models/bad-undef-param.xml" "$tmp/second.xml"
"$run" info "$tmp/first.xml" >/dev/null 2>&1
err=$("$run" info "$tmp/second.xml" 2>&1)
printf '%s\n' "$err" | grep -q "second.xml:17: element inertial: .*unknown name 'mhip'" &&
  ! printf '%s\n' "$err" | grep -q first.xml
ok $? "a compile error of a cached spec names this run's file ($err)"

# concurrent first runs
rm -rf "$cache"
for i in 1 2 3 4; do "$run" fixedpoint "$model" >"$tmp/p$i.out" 2>&1 & done
wait
same=0
for i in 1 2 3 4; do cmp -s "$tmp/p$i.out" "$tmp/cold.out" || same=1; done
[ $same = 0 ] && [ "$(entries)" = 1 ] && [ -z "$(ls -a "$cache" | grep tmp)" ]
ok $? "four concurrent first runs: the same output, one entry, no temporary file left"

# a cache directory that cannot be made: skipped, the run is the same
: >"$tmp/file"
XDG_CACHE_HOME="$tmp/file" "$run" fixedpoint "$model" >"$tmp/nc.out" 2>&1; rc=$?
[ $rc = 0 ] && cmp -s "$tmp/nc.out" "$tmp/cold.out"
ok $? "no usable cache directory: the same output (exit $rc)"
echo "1..$n"
