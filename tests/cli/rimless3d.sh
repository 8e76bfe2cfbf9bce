#!/bin/sh
# tests/cli/rimless3d.sh — every analysis command on models/rimless3d.xml,
# the rimless spoked wheel in 3D (issue 15 item 4), with cheap settings:
# info (the section holds psi phi and the rates; xh yh zh theta solved),
# simulate (3 steps, every one the length 2 l sin(pi/n)), fixedpoint (the
# planar closed form, the heading family, unstable at gamma = 0.08),
# stability at that point, sweep along gamma (the lean mode's crossing,
# the upright branch stable beyond it), basin over phi and theta' (falls at
# gamma = 0.1, settles on another heading at 0.22), linearize (no steady
# motion: no verdict), --arclength refused on the family.  TAP; POSIX sh.

: "${MBD_SRCDIR:?}" "${MBD_BUILDDIR:?}"
RUN="$MBD_BUILDDIR/mbd-run/mbd-run"
M="$MBD_SRCDIR/models/rimless3d.xml"
W=$(mktemp -d "${TMPDIR:-/tmp}/mbd-rim3d.XXXXXX") || exit 1
trap 'rm -rf "$W"' EXIT INT TERM

n=0
ok() {   # ok CONDITION-STATUS DESCRIPTION
  n=$((n + 1))
  if [ "$1" -eq 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi
}

"$RUN" info "$M" >"$W/info" 2>&1 &&
  grep -q "^Poincare section: just after the impact of s1; independent: psi phi theta' psi' phi'$" "$W/info" &&
  grep -q "^the section holds: psi phi psi' phi' theta' independent; xh yh zh theta xh' yh' zh' solved from the constraints (active s0; touching b1)$" "$W/info"
ok $? "info: the section's independent variables and the variables solved from the pin and the touching spoke"

"$RUN" simulate "$M" --steps 3 >"$W/sim" 2>&1 &&
  grep -q '^outcome: completed at t = .* after 3 steps' "$W/sim" &&
  [ "$(grep -c '^   [123]  .*  0\.765367  ' "$W/sim")" -eq 3 ]
ok $? "simulate: 3 steps, each 2 l sin(pi/8) = 0.765367 m long"

"$RUN" fixedpoint "$M" >"$W/fp" 2>&1
ok $? "fixedpoint exits 0 (Newton on the family of headings: no 'I - J is singular')"
grep -q "^  theta'     =   -1.1837802163$" "$W/fp" &&
  grep -q '^    0.608915            |0.608915|$' "$W/fp"
ok $? "fixedpoint: theta'* = -1.1837802163 and eta^2 = 0.608915, the planar closed form at J = C = 1/3"
grep -q '^family: 1 eigenvalue is 1 (I - J has rank 4 of 5: the fixed points form a 1-parameter family); the others: max |lambda| = 6.8794' "$W/fp" &&
  grep -q '^verdict: unstable (max |lambda| of the others = 6.8794' "$W/fp"
ok $? "fixedpoint: the heading family is reported; at gamma = 0.08 the lean mode is unstable"

"$RUN" stability "$M" --at 0,0,-1.1837802163,0,0 --format json >"$W/st" 2>&1 &&
  grep -q '"is_fixed_point": true' "$W/st" && grep -q '"family": 1, "max_abs_transverse": 6.879' "$W/st" &&
  grep -q '"stable": false' "$W/st"
ok $? "stability --at the fixed point (json): family 1, the others' max |lambda| 6.879, not stable"

"$RUN" sweep "$M" --param gamma --from 0.19 --to 0.21 --points 2 >"$W/sw" 2>&1 &&
  grep -q '^        0.19 .*   no .*period-1$' "$W/sw" && grep -q '^        0.21 .*  yes .*period-1$' "$W/sw" &&
  [ "$(grep -c '^bifurcation:' "$W/sw")" -eq 1 ] && grep -q '^bifurcation: fold at gamma = 0.20086591' "$W/sw"
ok $? "sweep along gamma: unstable at 0.19, stable at 0.21, one crossing located at gamma = 0.2008659 (no spurious one from the family's eigenvalue 1)"

"$RUN" basin "$M" --set gamma=0.1 --x phi:-0.01:0.01:2 --y "theta':-1.2:-1.5:2" --steps 60 --out "$W/b1.csv" >"$W/b1" 2>&1 &&
  [ "$(grep -c ',fell,fell,' "$W/b1.csv")" -eq 4 ]
ok $? "basin over phi and theta' at gamma = 0.1: a lean of 0.005 rad falls (all 4 cells)"
"$RUN" basin "$M" --set gamma=0.22 --x phi:-0.01:0.01:2 --y "theta':-1.8:-2.1:2" --steps 300 --out "$W/b2.csv" >"$W/b2" 2>&1 &&
  [ "$(grep -c ',other-cycle,period-1,' "$W/b2.csv")" -eq 4 ]
ok $? "basin at gamma = 0.22: every cell settles on a steady rolling at another heading (other-cycle, period 1)"

"$RUN" linearize "$M" >"$W/lin" 2>&1 && grep -q '^verdict: none: not a steady motion' "$W/lin"
ok $? "linearize: the wheel on its spoke is not a steady motion, no verdict"

"$RUN" fixedpoint "$M" --set n=17 >"$W/bad" 2>&1
rc=$?
[ "$rc" -ne 0 ] && grep -q 'bad-n' "$W/bad"
ok $? "n = 17 (the file has spokes for 3..16): refused through the failure 'bad-n' (exit $rc)"

"$RUN" sweep "$M" --param gamma --from 0.19 --to 0.21 --points 3 --arclength >"$W/arc" 2>&1
rc=$?
[ "$rc" -eq 1 ] && grep -q 'arclength: the fixed points form a 1-parameter family at the start (I - J has rank 4 of 5); pseudo-arclength continuation needs an isolated branch' "$W/arc" &&
  ! grep -q '^bifurcation' "$W/arc"
ok $? "sweep --arclength on the family is refused with the reason (exit $rc), no spurious fold"

echo "1..$n"
