#!/bin/sh
# tests/cli/vrolling.sh — rolling imposed on the velocities (issue 14, items 3
# and 10): what `mbd-run info` says of tests/models/compass-vrolling.xml (the
# velocity-level rows, the cyclic x_h, how the section holds it), the section
# that names a rate the velocity rows make dependent
# (tests/models/bad-section-vrate.xml, refused at its <section> line), a bad
# value of the attribute, and --jacobian exact as on the holonomic model.
run="$MBD_BUILDDIR/mbd-run/mbd-run"
vr="$MBD_SRCDIR/tests/models/compass-vrolling.xml"
bad="$MBD_SRCDIR/tests/models/bad-section-vrate.xml"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }

"$run" info "$vr" >"$tmp/out" 2>"$tmp/err"
ok $? "info on the velocity-rolling compass exits 0"
grep -q '^  foot1 .*2 equations (gap, rolling on the velocities)' "$tmp/out"
ok $? "info: foot1's rolling is a velocity-level row"
grep -q '^  cyclic (the motion does not depend on them): xh$' "$tmp/out"
ok $? "info: xh is cyclic"
grep -q "^the section holds: phi1 phi1' phi2' independent; yh phi2 xh' yh' solved from the constraints" "$tmp/out"
ok $? "info: positions from the gaps, rates from all rows (fewer velocity freedoms)"
grep -q '^  cyclic (carried from the state completed; the motion does not depend on them): xh$' "$tmp/out" &&
  grep -q '^  not held (taken from <initial> at every section point): none$' "$tmp/out"
ok $? "info: the section carries the cyclic xh; nothing is not held"
grep -q '^  xh  *=  *0.0000   cyclic (carried by the section)$' "$tmp/out" &&
  grep -q '^  active: foot1 (footprint 0.0600; rolling on the velocities)$' "$tmp/out"
ok $? "info: the initial state lists xh as cyclic and foot1's footprint"

"$run" info "$bad" >"$tmp/out" 2>"$tmp/err"
rc=$?
line=$(grep -n '<section ' "$bad" | cut -d: -f1)
[ "$rc" = 1 ] && grep -q "bad-section-vrate.xml:$line: element section: independent rate 'phi1'' or 'xh'' is made dependent by the velocity constraints of the contacts active in <initial> ('foot1'): they leave 2 of the 4 rates free, and the section fixes 3 (phi1' phi2' xh'); remove one of them from independent" "$tmp/err"
ok $? "a section naming a dependent rate is refused at its line ($line), naming the rates: $(cat "$tmp/err")"
"$run" fixedpoint "$bad" --jacobian forward >"$tmp/out" 2>"$tmp/err"
[ $? = 1 ] && grep -q "bad-section-vrate.xml:$line: element section: independent rate" "$tmp/err"
ok $? "fixedpoint refuses it the same way (exit 1)"

sed 's/rolling="velocity"/rolling="rolling"/' "$vr" >"$tmp/badattr.xml"
line=$(grep -n '<contact name="foot1"' "$tmp/badattr.xml" | cut -d: -f1)
"$run" info "$tmp/badattr.xml" >"$tmp/out" 2>"$tmp/err"
[ $? = 1 ] && grep -q "badattr.xml:$line: element contact: attribute rolling must be position or velocity, not \"rolling\"" "$tmp/err"
ok $? "rolling=\"rolling\" is refused at the contact's line: $(cat "$tmp/err")"
sed 's/rolling="velocity"/rolling="position"/' "$vr" >"$tmp/pos.xml"
"$run" fixedpoint "$tmp/pos.xml" --format json >"$tmp/pos.json" 2>"$tmp/err" &&
  "$run" fixedpoint "$MBD_SRCDIR/models/compass.xml" --format json >"$tmp/c.json" 2>"$tmp/err" &&
  sed 's/^{"provenance": {[^}]*}, /{/' "$tmp/pos.json" >"$tmp/pos.np" &&
  sed 's/^{"provenance": {[^}]*}, /{/' "$tmp/c.json" >"$tmp/c.np" &&
  grep -q '^{"model"' "$tmp/c.np" && cmp -s "$tmp/pos.np" "$tmp/c.np"
ok $? "rolling=\"position\" is the default: the same fixed point output as models/compass.xml"

# (compass.xml with the full equations, as the velocity-level rows have no
# reduced ones: the reduced equations differ at the integration error)
"$run" fixedpoint "$vr" >"$tmp/out" 2>"$tmp/err" &&
  "$run" fixedpoint "$MBD_SRCDIR/models/compass.xml" --reduce off >"$tmp/c.out" 2>>"$tmp/err" &&
  sed -n '/^fixed point:/,$p' "$tmp/out" >"$tmp/a" && sed -n '/^fixed point:/,$p' "$tmp/c.out" >"$tmp/b" &&
  [ -s "$tmp/a" ] && cmp -s "$tmp/a" "$tmp/b"
ok $? "--jacobian exact (the default): the compass's fixed point, eigenvalues, period and length, digit for digit $(cat "$tmp/err")"
"$run" fixedpoint "$vr" --jacobian forward --format json >"$tmp/v.json" 2>"$tmp/err"
[ $? = 0 ] && grep -q '"fixed_point": \[0.2015446888649' "$tmp/v.json" && grep -q '"is_fixed_point": true' "$tmp/v.json" &&
  grep -q '"step_length": 0.160418732436' "$tmp/v.json"
ok $? "--jacobian forward: the compass's fixed point and step length"
echo "1..$n"
