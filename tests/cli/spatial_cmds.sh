#!/bin/sh
# tests/cli/spatial_cmds.sh — every analysis command on spatial walkers
# (issue 15 item 5), with cheap settings, each checked by its result:
# tests/models/c3d-point-rimless.xml (a spatial rimless wheel on point feet,
# section theta') and c3d-point-rimless-lean.xml (the same with the lean
# phi, phi' in the section: the lateral multipliers) through info,
# simulate, fixedpoint, stability, sweep (with --plot), basin over a lateral
# and a sagittal section variable, linearize (the lean's closed form), plot
# (the lateral and top panels: files, valid SVG, the tracks and labels),
# and rerun; a planar model's plot files are byte for byte those of before
# the spatial panels (the record aside); and sweep's bifurcations on
# sagittal walkers written as spatial models: a fold (compass3d-planar.xml),
# a flip (simplest3d-planar.xml) and a Neimark-Sacker bifurcation
# (hipspring3d-planar.xml, light legs: a complex pair crosses the unit
# circle, at the k of models/hipspring.xml).  TAP; POSIX sh.

: "${MBD_SRCDIR:?}" "${MBD_BUILDDIR:?}"
RUN="$MBD_BUILDDIR/mbd-run/mbd-run"
RW="$MBD_SRCDIR/tests/models/c3d-point-rimless.xml"
LW="$MBD_SRCDIR/tests/models/c3d-point-rimless-lean.xml"
W=$(mktemp -d "${TMPDIR:-/tmp}/mbd-spcmd.XXXXXX") || exit 1
trap 'rm -rf "$W"' EXIT INT TERM

n=0
ok() {   # ok CONDITION-STATUS DESCRIPTION
  n=$((n + 1))
  if [ "$1" -eq 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi
}
# near A B TOL: |A - B| <= TOL
near() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(a != "" && d <= t) }'; }
# a JSON number field's first value
jnum() { sed -n "s/.*\"$1\": \(-\{0,1\}[0-9][0-9.e+-]*\).*/\1/p" "$2" | head -n 1; }

# ---- info
"$RUN" info "$LW" >"$W/info" 2>&1
rc=$?
[ $rc -eq 0 ] && grep -q "^the section holds: phi phi' theta' independent;" "$W/info" &&
  grep -q '^spatial model (<world dim="3">); plots show the sagittal (x-y) projection, the lateral motion and a view from above (x-z); animate a rotatable 3D view$' "$W/info"
ok $? "info on the leaning rimless wheel: exit $rc, the lean in the section, the spatial drawing named"

# ---- simulate: the step length is the pins' distance 2 l sin(pi/8) downhill
"$RUN" simulate "$RW" --steps 2 --format json >"$W/sim.json" 2>&1
rc=$?
len=$(jnum step_length "$W/sim.json")
[ $rc -eq 0 ] && grep -q '"outcome": "completed"' "$W/sim.json" && near "$len" 0.76536686473018 1e-12
ok $? "simulate --steps 2: completed (exit $rc), step length $len = 2 l sin(pi/8)"

# the trajectory CSV: a column per force component, named (a spatial foot's
# two tangential forces; then the friction need of each of the 8 spokes), as
# many names as numbers in every row
"$RUN" simulate "$RW" --steps 1 --out "$W/sim.csv" >/dev/null 2>&1
rc=$?
nf=$(grep -v '^#' "$W/sim.csv" | awk -F, '{ print NF }' | sort -u | tr '\n' ' ')
[ $rc -eq 0 ] && [ "$nf" = "55 " ] && grep -q '^t,xh,yh,zh,phi,theta,.*,F_s0_n,F_s0_tx,F_s0_tz,F_s1_n,' "$W/sim.csv"
ok $? "simulate --out: the header names the three force components of a pin, 55 fields in every line ($nf)"

# ---- fixedpoint: the sagittal gait and, with the lean, its lateral multipliers
"$RUN" fixedpoint "$RW" --format json >"$W/fp.json" 2>&1
rc=$?
th=$(sed -n 's/.*"fixed_point": \[\(-[0-9.e+-]*\)\].*/\1/p' "$W/fp.json")
[ $rc -eq 0 ] && grep -q '"stable": true' "$W/fp.json" && near "$th" -1.1279507569 1e-9
ok $? "fixedpoint: theta' = $th (exit $rc), stable"
"$RUN" fixedpoint "$LW" --format json >"$W/fpl.json" 2>&1
rc=$?
big=$(jnum max_abs_eigenvalue "$W/fpl.json")
[ $rc -eq 0 ] && grep -q '"stable": false' "$W/fpl.json" && grep -q '"fixed_point": \[0, 0, -1.12795075' "$W/fpl.json" &&
  near "$big" 15.366 0.01
ok $? "fixedpoint with the lean: phi = phi' = 0, the lateral multiplier $big (exit $rc): unstable"

# ---- stability at the fixed point
"$RUN" stability "$LW" --at "0,0,-1.1279507569" --format json >"$W/st.json" 2>&1
rc=$?
[ $rc -eq 0 ] && grep -q '"is_fixed_point": true' "$W/st.json" && grep -q '"stable": false' "$W/st.json"
ok $? "stability --at the fixed point: a fixed point, unstable (exit $rc)"

# ---- sweep (CSV, the diagram), rerun of its CSV
"$RUN" sweep "$RW" --param gamma --from 0.07 --to 0.09 --points 3 --out "$W/sw.csv" >"$W/sw.out" 2>&1
rc=$?
th8=$(awk -F, '!/^#/ && $1 == "0.08" { print $3 }' "$W/sw.csv")
[ $rc -eq 0 ] && near "$th8" -1.1279507569 1e-8
ok $? "sweep over gamma: at 0.08 theta' = $th8 (exit $rc)"
"$RUN" rerun "$W/sw.csv" >"$W/rr1" 2>&1
rc=$?
[ $rc -eq 0 ] && grep -q '^reproduced:' "$W/rr1"
ok $? "rerun of the sweep's CSV: reproduced (exit $rc)"
"$RUN" sweep "$LW" --param J --from 0.1 --to 0.3 --points 3 --plot "$W/sw.svg" >"$W/swl.out" 2>&1
rc=$?
[ $rc -eq 0 ] && xmllint --noout "$W/sw.svg" 2>/dev/null && grep -q "<desc>.*y: theta'" "$W/sw.svg"
ok $? "sweep --plot with the lean: the diagram shows theta', not phi that stays 0 (exit $rc)"

# ---- basin over a lateral and a sagittal section variable: upright it
# converges to the gait, leaned it falls over
"$RUN" basin "$LW" --x "phi:-0.015:0.015:3" --y "theta':-1.1379507569:-1.1179507569:1" --steps 12 --tol 1e-3 \
  --out "$W/b.csv" >"$W/b.out" 2>&1
rc=$?
cls=$(awk -F, '!/^#/ && NR > 1 && $1 != "ix" { printf "%s ", $5 }' "$W/b.csv")
[ $rc -eq 0 ] && [ "$cls" = "fell converged fell " ] && grep -q '3 x 1 cells (phi x theta'"'"')' "$W/b.out"
ok $? "basin over phi x theta': fell, converged, fell ($cls; exit $rc)"

# ---- linearize: the lean about the pin's x axis is an inverted pendulum,
# d phi''/d phi = M g cos(gamma) l cos(theta) / (J + M l^2 cos(theta)^2)
"$RUN" linearize "$LW" --format json >"$W/lin.json" 2>&1
rc=$?
j=$(sed -n 's/.*"jacobian": \[\[[^]]*\], \[[^]]*\], \[\([^,]*\),.*/\1/p' "$W/lin.json")
want=$(awk 'BEGIN { c = cos(3.14159265358979 / 8); printf "%.15g", 9.81 * cos(0.08) * c / (0.1 + c * c) }')
[ $rc -eq 0 ] && grep -q '"phi": "state"' "$W/lin.json" && near "$j" "$want" 1e-9
ok $? "linearize: d phi''/d phi = $j, the inverted pendulum's $want (exit $rc)"

# ---- plot: the lateral and top panels
"$RUN" plot "$RW" --steps 3 --out "$W/p" >"$W/plot.out" 2>&1
rc=$?
all=0
for f in angles velocities hip forces clearance energy lateral top walk; do
  xmllint --noout "$W/p/$f.svg" 2>/dev/null || all=1
done
[ $rc -eq 0 ] && [ $all -eq 0 ]
ok $? "plot on a spatial model: nine valid SVG files, lateral and top among them (exit $rc)"
grep -q '<desc>Seen from above: hip path and foot tracks; x: x \[m\] (downhill); y: z \[m\] (lateral); legend: hub path, s0 track, s1 track, s2 track, s3 track</desc>' "$W/p/top.svg" &&
  ! grep -q 's4 track' "$W/p/top.svg"
ok $? "the top panel: the hub's path and the tracks of the four feet that touched in 3 steps"
grep -q 'legend: heel strike, hub z, s0 z, s1 z, s2 z, s3 z' "$W/p/lateral.svg"
ok $? "the lateral panel: z of the hub and of the feet against time"
grep -q 'phi (about x: roll), theta (about z: pitch)' "$W/p/angles.svg" &&
  grep -q "phi' (about x: roll), theta' (about z: pitch)" "$W/p/velocities.svg" &&
  grep -q 'xh (along x: downhill), yh (along y: normal), zh (along z: lateral)' "$W/p/hip.svg" &&
  grep -q 's0 tangential x, s0 tangential z' "$W/p/forces.svg"
ok $? "the panels name the hinges' and slides' axes (roll, pitch, lateral) and both friction components"
grep -q 'Lateral motion' "$W/p/walk.svg" && grep -q 'Seen from above' "$W/p/walk.svg"
ok $? "the walk page holds the lateral and top panels"
"$RUN" rerun "$W/p/top.svg" >"$W/rr2" 2>&1
rc=$?
[ $rc -eq 0 ] && grep -q '^reproduced:' "$W/rr2"
ok $? "rerun of top.svg: reproduced (exit $rc)"

# a leaning start: the top panel's hub path leaves z = 0 (drawn from z, not y)
sed 's|<coordinate name="theta" value="pi/n" rate="-1.1"/>|&<coordinate name="phi" value="0.02" rate="0.05"/>|' "$LW" >"$W/lean2.xml"
"$RUN" plot "$W/lean2.xml" --steps 3 --out "$W/p2" >"$W/plot2.out" 2>&1
rc=$?
[ $rc -eq 3 ] && grep -q 'fell at t = ' "$W/plot2.out" && xmllint --noout "$W/p2/top.svg" 2>/dev/null &&
  ! cmp -s "$W/p/top.svg" "$W/p2/top.svg"
ok $? "plot from a leaning start: it falls over sideways (exit $rc), the panels are drawn"

# the compass walker written as a spatial model: its feet are rolling
# circles at z = +-0.05 beside the hip
"$RUN" plot "$MBD_SRCDIR/tests/models/compass3d-planar.xml" --steps 2 --out "$W/p3" >"$W/plot3.out" 2>&1
rc=$?
[ $rc -eq 0 ] && grep -q 'legend: hip path, foot1 track, foot2 track</desc>' "$W/p3/top.svg" &&
  grep -q 'legend: heel strike, hip z, foot1 z, foot2 z</desc>' "$W/p3/lateral.svg" &&
  grep -q 'phi1 (about z: pitch), phi2 (about z: pitch)' "$W/p3/angles.svg"
ok $? "plot on compass3d-planar: the hip's path and both feet's tracks, their z, the legs' pitch (exit $rc)"

# ---- a planar model's plot is unchanged (the record stripped): the SHA-256
# of compass.xml's seven SVG files as the code before the spatial panels
# wrote them (cairo 1.18 of the build machine)
"$RUN" plot "$MBD_SRCDIR/models/compass.xml" --out "$W/c" >"$W/c.out" 2>&1
rc=$?
sum=$(for f in angles velocities hip forces clearance energy walk; do
  sed '/<metadata id="mbd-run-record">/,/<\/metadata>/d' "$W/c/$f.svg"; done | sha256sum | cut -d' ' -f1)
[ $rc -eq 0 ] && [ "$sum" = a37c116cc32544bd2e06c0e3b25179f198c3cde8407bda790eb7ed9c47731c75 ] &&
  [ ! -e "$W/c/top.svg" ] && [ ! -e "$W/c/lateral.svg" ]
ok $? "planar compass: the same seven SVG files byte for byte, no lateral or top panel (exit $rc)"

# ---- a fold in a spatial model: the compass walker in space, its CoM
# offset w from 0 by pseudo-arclength; the fold of models/compass.xml
# (tests/test_sweep: w = 4.0274e-4)
"$RUN" sweep "$MBD_SRCDIR/tests/models/compass3d-planar.xml" --param w --from 0 --to 0.002 --arclength --points 60 \
  --method dopri --tol 1e-11 --guess 0.2015,-1.4052,-1.1205 --format json >"$W/fold.json" 2>"$W/fold.err"
rc=$?
wf=$(sed -n 's/.*"bifurcations": \[{"type": "fold", "param": \([-0-9.e+]*\)}.*/\1/p' "$W/fold.json")
[ $rc -eq 0 ] && near "$wf" 4.0274e-4 1e-7
ok $? "sweep --arclength on compass3d-planar: a fold at w = $wf, the planar walker's (exit $rc)"

# ---- a flip in a spatial model: the simplest walker in space, the sweep of
# tests/cli/sweep.sh ending just past its flip (gamma = 0.0150882), the
# period-2 branch after it
"$RUN" sweep "$MBD_SRCDIR/tests/models/simplest3d-planar.xml" --param gamma --from 0.0149 --to 0.0152 --points 2 \
  --method dopri >"$W/flip.txt" 2>"$W/flip.err"
rc=$?
[ $rc -eq 0 ] && grep -q "bifurcation: flip at gamma = 0.0150882" "$W/flip.txt" &&
  awk '$NF == "period-2" && $1 > 0.015088 && $1 <= 0.0153 { k++ } END { exit !(k >= 1) }' "$W/flip.txt"
ok $? "sweep on simplest3d-planar: the flip at gamma = 0.0150882 and a period-2 point after it (exit $rc)"

# ---- Neimark-Sacker on the command line: the hip-spring walker with light
# legs (I = 0.001) and a destabilising spring, planar (models/hipspring.xml)
# and written as a spatial model (tests/models/hipspring3d-planar.xml): a
# complex pair leaves the unit circle at the same k, where its modulus is 1
NSOPT="--set I=0.001 --guess 0.19708801,-1.43012539,-0.90980245 --method dopri --tol 1e-11"
# shellcheck disable=SC2086
"$RUN" sweep "$MBD_SRCDIR/models/hipspring.xml" $NSOPT --param k --from -0.72 --to -0.76 --points 9 \
  --format json >"$W/ns.json" 2>"$W/ns.err"
rc=$?
kn=$(sed -n 's/.*"bifurcations": \[{"type": "neimark-sacker", "param": \([-0-9.e+]*\)}.*/\1/p' "$W/ns.json")
[ $rc -eq 0 ] && near "$kn" -0.73679 1e-4
ok $? "sweep, planar: a Neimark-Sacker bifurcation located at k = $kn (exit $rc)"
# shellcheck disable=SC2086
"$RUN" sweep "$MBD_SRCDIR/tests/models/hipspring3d-planar.xml" $NSOPT --param k --from -0.72 --to -0.76 --points 9 \
  --format json >"$W/ns3.json" 2>"$W/ns3.err"
rc=$?
k3=$(sed -n 's/.*"bifurcations": \[{"type": "neimark-sacker", "param": \([-0-9.e+]*\)}.*/\1/p' "$W/ns3.json")
[ $rc -eq 0 ] && near "$k3" "$kn" 1e-10
ok $? "sweep, spatial: the Neimark-Sacker bifurcation at k = $k3, the planar one's (exit $rc)"
# shellcheck disable=SC2086
"$RUN" fixedpoint "$MBD_SRCDIR/tests/models/hipspring3d-planar.xml" $NSOPT --set "k=$k3" --format json >"$W/nsfp.json" 2>&1
mod=$(sed -n 's/.*"eigenvalues": \[\(.*\)\], "jacobian".*/\1/p' "$W/nsfp.json" | tr -d '[] ' | tr ',' '\n' |
  awk 'NR % 2 == 1 { re = $1 } NR % 2 == 0 && $1 > 0 { printf "%.12g\n", sqrt(re * re + $1 * $1) }')
near "$mod" 1 1e-6
ok $? "at the located k the spatial walker's complex pair has |lambda| = $mod"

echo "1..$n"
