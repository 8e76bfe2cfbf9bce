#!/bin/sh
# tests/cli/codegen.sh — `--codegen off|auto|on` and $MBD_CODEGEN (issue 16):
# the compiled model gives the interpreter's output byte for byte; a missing
# compiler is an error with `on` (exit 1, the compiler named, nothing on
# stdout); a bad mode is bad usage (exit 2); --version says which compiler.
# Skipped in a build without a run-time C compiler.
run="$MBD_BUILDDIR/mbd-run/mbd-run"
models="$MBD_SRCDIR/models"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
# a private cache (the user's ~/.cache/libmbd is left alone)
XDG_CACHE_HOME="$tmp/cache"; export XDG_CACHE_HOME
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }

"$run" --version >"$tmp/v" 2>&1
if grep -q '^codegen: none' "$tmp/v"; then
  echo "1..0 # SKIP built without a run-time C compiler"
  exit 0
fi
grep -q '^codegen: /.* (--codegen auto)$' "$tmp/v"; ok $? "--version names the compiler and the default mode"
MBD_CODEGEN=off "$run" --version | grep -q '(--codegen off)$'; ok $? "--version shows \$MBD_CODEGEN"

for model in compass kneed; do
  "$run" fixedpoint "$models/$model.xml" --codegen off >"$tmp/off" 2>&1; r1=$?
  "$run" fixedpoint "$models/$model.xml" --codegen on >"$tmp/on" 2>&1; r2=$?
  [ $r1 = 0 ] && [ $r2 = 0 ] && cmp -s "$tmp/off" "$tmp/on"
  ok $? "$model: fixedpoint --codegen on = --codegen off, byte for byte"
done
"$run" simulate "$models/compass.xml" --steps 3 --out "$tmp/on.csv" --codegen=on >/dev/null 2>&1; r1=$?
MBD_CODEGEN=off "$run" simulate "$models/compass.xml" --steps 3 --out "$tmp/off.csv" >/dev/null 2>&1; r2=$?
# the run records differ in their command lines (notes): compare the rest
grep -v '^#' "$tmp/on.csv" >"$tmp/on.rows" && grep -v '^#' "$tmp/off.csv" >"$tmp/off.rows"
[ $r1 = 0 ] && [ $r2 = 0 ] && [ -s "$tmp/on.rows" ] && cmp -s "$tmp/off.rows" "$tmp/on.rows"
ok $? "simulate --out CSV: the compiled trajectory = the interpreted one, byte for byte (the record aside)"

MBD_CODEGEN_CC=/nonexistent/cc "$run" fixedpoint "$models/compass.xml" --codegen on >"$tmp/out" 2>"$tmp/err"
[ $? = 1 ] && [ ! -s "$tmp/out" ] && grep -q 'codegen on: .*/nonexistent/cc' "$tmp/err"
ok $? "no compiler, --codegen on: exit 1, the compiler named, nothing on stdout"
MBD_CODEGEN=on MBD_CODEGEN_CC=/nonexistent/cc "$run" fixedpoint "$models/compass.xml" >/dev/null 2>"$tmp/err"
[ $? = 1 ] && grep -q '/nonexistent/cc' "$tmp/err"; ok $? "\$MBD_CODEGEN=on: the same"
MBD_CODEGEN_CC=/nonexistent/cc "$run" fixedpoint "$models/compass.xml" --codegen auto >"$tmp/out" 2>"$tmp/err"
[ $? = 0 ] && [ -s "$tmp/out" ]
ok $? "no compiler, --codegen auto: the interpreter runs (exit 0)"
"$run" fixedpoint "$models/compass.xml" --codegen maybe >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q -- '--codegen maybe: expected one of: off auto on' "$tmp/err"
ok $? "--codegen maybe: bad usage (exit 2)"
# auto weighs a basin by its grid (cells x --steps maps): a 25 x 25 grid of
# 30 maps pays for a compilation (here: tried, no compiler, one note), a 2 x 2
# grid does not (no attempt, no note); it used to count 30 maps in all.  (With
# the reduced equations' tapes, about 935 instructions for the compass walker,
# a 20 x 20 grid's 1.8e7 evaluations no longer pay: 3.4 s saved < 3.5 s.)
X="phi1:0.19:0.21"; Y="phi1':-1.42:-1.39"
MBD_CODEGEN_CC=/nonexistent/cc "$run" basin "$models/compass.xml" --x "$X:25" --y "$Y:25" \
  --out "$tmp/b20.csv" --codegen auto >/dev/null 2>"$tmp/err"
[ $? = 0 ] && grep -q 'note: --codegen auto: .*/nonexistent/cc' "$tmp/err"
ok $? "basin 25 x 25, --codegen auto: the grid's work pays for a compilation (tried)"
MBD_CODEGEN_CC=/nonexistent/cc "$run" basin "$models/compass.xml" --x "$X:2" --y "$Y:2" \
  --out "$tmp/b2.csv" --codegen auto >/dev/null 2>"$tmp/err"
[ $? = 0 ] && ! grep -q 'codegen' "$tmp/err"
ok $? "basin 2 x 2, --codegen auto: not worth a compilation (none tried)"
echo "1..$n"
