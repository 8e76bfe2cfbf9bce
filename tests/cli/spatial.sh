#!/bin/sh
# tests/cli/spatial.sh — mbd-run on spatial models (issue 14, items 1 and 2):
# info says the model is spatial and that the drawing is the sagittal
# projection; simulate, plot and animate run on a 3D double pendulum; a
# planar model's info does not change; a wrong vector count is an error
# (exit 1) naming file:line, element and attribute.  TAP; POSIX sh.

: "${MBD_SRCDIR:?}" "${MBD_BUILDDIR:?}"
RUN="$MBD_BUILDDIR/mbd-run/mbd-run"
DP="$MBD_SRCDIR/tests/models/spatial-dpend.xml"
W=$(mktemp -d "${TMPDIR:-/tmp}/mbd-spatial.XXXXXX") || exit 1
trap 'rm -rf "$W"' EXIT INT TERM

n=0
ok() {   # ok CONDITION-STATUS DESCRIPTION
  n=$((n + 1))
  if [ "$1" -eq 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi
}

"$RUN" info "$DP" >"$W/info" 2>&1
ok $? "info spatial-dpend.xml exits 0"
grep -q '^spatial model (<world dim="3">); plots show the sagittal (x-y) projection, the lateral motion and a view from above (x-z); animate a rotatable 3D view$' "$W/info"
ok $? "info says the model is spatial and the drawing a projection"
"$RUN" info "$MBD_SRCDIR/models/compass.xml" >"$W/info2" 2>&1
! grep -q 'spatial' "$W/info2"
ok $? "info on a planar model does not mention a spatial model"

"$RUN" simulate "$DP" --method dopri --tmax 2 --format json >"$W/sim.json" 2>&1
rc=$?
[ $rc -eq 3 ] && grep -q '"outcome": "time-limit"' "$W/sim.json"
ok $? "simulate --tmax 2 on the 3D pendulum runs to the time limit (exit $rc, 3 expected)"
drift=$(sed -n 's/.*"energy_drift_max": \([^,}]*\).*/\1/p' "$W/sim.json")
awk -v d="$drift" 'BEGIN { exit !(d != "" && d + 0 < 1e-7) }'
ok $? "simulate: the energy drift is small ($drift J)"

"$RUN" plot "$DP" --out "$W/plot" >"$W/plot.log" 2>&1
[ -s "$W/plot/walk.svg" ] && [ -s "$W/plot/energy.svg" ]
ok $? "plot writes walk.svg and energy.svg for a spatial model"
"$RUN" animate "$DP" --out "$W/a.html" >"$W/anim.log" 2>&1
[ -s "$W/a.html" ]
ok $? "animate writes the sagittal projection of a spatial model"

"$RUN" simulate "$MBD_SRCDIR/tests/models/spatial-stop.xml" --tmax 1 --method dopri --format json >"$W/stop.json" 2>&1
grep -q '"impacts": \[{"t": 0.475[0-9]*, "event": "limit", "contact": "stop", "impulse": [0-9.e-]*, "impulse_unit": "N m s"' "$W/stop.json"
ok $? "a joint stop in a spatial model: the pendulum strikes it once, at t = 0.475 s"

cat >"$W/bad.xml" <<'XML'
<model name="bad">
  <world gravity="9.81" slope="0" dim="3"/>
  <body name="b">
    <joint name="q" type="hinge" axis="1 0 0"/>
    <inertial mass="1" inertia="1 1 1" com="0, -1"/>
  </body>
</model>
XML
"$RUN" info "$W/bad.xml" >"$W/bad.out" 2>&1
rc=$?
[ $rc -eq 1 ] && grep -q 'bad.xml:5: element inertial: attribute com: expected three components' "$W/bad.out"
ok $? "a two-component com in a spatial model: exit 1 ($rc), names file:line, element and attribute"

echo "1..$n"
