#!/bin/sh
# tests/doc/selftest.sh — the doc test itself (tests/doc/doctest.py) on a
# fixture with known good and bad outputs (tests/doc/selftest.md): numbers
# compared to the digits shown, '~', '...', quoted values; and --update.
if ! command -v python3 >/dev/null 2>&1; then
  echo "1..0 # SKIP python3 not found"
  exit 0
fi
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
dt="$MBD_SRCDIR/tests/doc/doctest.py"
cp "$MBD_SRCDIR/tests/doc/selftest.md" "$tmp/t.md" && chmod u+w "$tmp/t.md"

python3 "$dt" "$tmp/t.md" >"$tmp/out" 2>"$tmp/err"
[ $? = 1 ]; ok $? "a doc that differs from the program fails"
for c in "ok 1 " "not ok 2 " "not ok 3 " "not ok 4 " "ok 5 " "not ok 6 " "ok 7 " "not ok 8 " "not ok 9 " "1..9"; do
  grep -q "^$c" "$tmp/out"; ok $? "check '$c': $(grep "^$c" "$tmp/out" | head -c 100)"
done
grep -q "0.640270 (program: 0.640271)" "$tmp/out"; ok $? "a wrong last digit is named with the program's number"
grep -q "0.6402 \| = 0.6402" "$tmp/out"; ok $? "a wrong quoted number is reported"
grep -q "the program also prints: eigenvalues of the step-to-step Jacobian:" "$tmp/out"; ok $? "a line the doc leaves out (without '...') is reported"
grep -q "shown   verdict: stable, max" "$tmp/out"; ok $? "a changed text line is reported with the program's line"

python3 "$dt" --update "$tmp/t.md" >/dev/null 2>"$tmp/err"
ok $? "--update exits 0"
grep -q "^    0.640271            |0.640271|" "$tmp/t.md" && ! grep -q "0.640270" "$tmp/t.md"; ok $? "--update rewrites the shown output"
grep -q "0.6403<!--=m01 max_abs_eigenvalue--> fails" "$tmp/t.md"; ok $? "--update rewrites a quoted number to its digits"
grep -q "4<!--=m01t" "$tmp/t.md"; ok $? "--update rewrites a number picked by a regex"
grep -q "step period ~" "$tmp/t.md" && grep -c '^\.\.\.$' "$tmp/t.md" | grep -q '^6$'; ok $? "--update keeps '~' and '...'"
sed -n '/^\$ mbd-run fixedpoint models\/rimless.xml$/,/^```$/p' "$tmp/t.md" | sed '1,2d;$d' >"$tmp/rim.doc"
(cd "$MBD_SRCDIR" && "$MBD_BUILDDIR/mbd-run/mbd-run" fixedpoint models/rimless.xml) | sed -n '/^fixed point:$/,$p' >"$tmp/rim.out"
cmp -s "$tmp/rim.doc" "$tmp/rim.out"; ok $? "--update inserts missing lines and replaces changed ones"
python3 "$dt" "$tmp/t.md" >"$tmp/out2" 2>&1
[ "$(grep -c '^not ok' "$tmp/out2")" = 2 ] && grep -q "^not ok 4 .*<!--=m01 max_abs" "$tmp/out2" &&
  grep -q "^not ok 9 .*nosuch" "$tmp/out2"; ok $? "after --update only the bad selector and the mark after a space fail"
echo "1..$n"
