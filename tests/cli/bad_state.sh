#!/bin/sh
# tests/cli/bad_state.sh — a start that breaks a constraint (issue 21 item 8):
# `simulate`, `info` and `fixedpoint` refuse an initial state with an
# inactive stop past its limit or a foot inside the floor, naming the
# constraint and the amount (exit 1, no output file), from the file, after
# --set, and from --guess; the same models with valid values run.
run="$MBD_BUILDDIR/mbd-run/mbd-run"
models="$MBD_SRCDIR/tests/models"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }

# refused WHAT WORDS CMD...: exit 1, stderr has WORDS (fixed string)
refused() {
  what=$1 words=$2
  shift 2
  "$run" "$@" >"$tmp/out" 2>"$tmp/err"
  rc=$?
  [ $rc = 1 ] && grep -qF -- "$words" "$tmp/err" && [ ! -e "$tmp/walk.csv" ]
  r=$?
  ok $r "$what: exit $rc, says \"$words\""
  [ $r = 0 ] || sed 's/^/# /' "$tmp/err" | head -n 3
}

stop="$models/th-stop-violated.xml"
foot="$models/th-foot-below.xml"
refused "simulate: a stop phi2 >= 0 with phi2 = -0.2015" "stop 'stop2' is violated: its gap is -0.2015" \
  simulate "$stop" --steps 2 --out "$tmp/walk.csv"
refused "info: the same" "stop 'stop2' is violated" info "$stop"
refused "fixedpoint: the same" "stop 'stop2' is violated" fixedpoint "$stop"
refused "simulate: a foot 1.67 mm inside the floor" "contact 'foot2' is violated" \
  simulate "$foot" --steps 2 --out "$tmp/walk.csv"
grep -qF "inside the floor by 0.00167" "$tmp/err"; ok $? "the message gives the amount (0.00167)"
refused "--set that moves the foot into the floor" "contact 'foot2' is violated" \
  simulate "$foot" --set dphi=0.01 --steps 1
refused "fixedpoint --guess past the stop (with --set smin=-0.25)" "stop 'stop2' is violated: its gap is -0.05" \
  fixedpoint "$stop" --set smin=-0.25 --guess 0.3,-1.4,-1.1

# valid values: accepted
"$run" simulate "$foot" --set dphi=-0.03 --steps 1 >"$tmp/out" 2>"$tmp/err"
ok $? "the foot above the floor (dphi = -0.03): simulate runs"
"$run" fixedpoint "$stop" --set smin=-0.25 >"$tmp/out" 2>"$tmp/err"
r=$?
[ $r = 0 ] && grep -q "stable" "$tmp/out"; ok $? "the stop at -0.25: the fixed point is found (exit $r)"
echo "1..$n"
