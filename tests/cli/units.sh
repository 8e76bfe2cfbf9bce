#!/bin/sh
# tests/cli/units.sh — units and names by kind (issue 20, item 4): a stop on a
# hinge is an angle, so its gap is in rad, its force in N m and its impulse
# in N m s — in the simulate table and JSON and in the plots' labels and
# legends; a stop on a slide joint keeps m, N, N s.  `info` calls a hold
# latch a latch (not a lift-off that releases) and gives no foothold for a
# stop; liftoff="hold" on a circle contact is refused at load with file and
# line.  TAP; POSIX sh.

: "${MBD_SRCDIR:?}" "${MBD_BUILDDIR:?}"
RUN="$MBD_BUILDDIR/mbd-run/mbd-run"
KNEED="$MBD_SRCDIR/models/kneed.xml"
W=$(mktemp -d "${TMPDIR:-/tmp}/mbd-units.XXXXXX") || exit 1
trap 'rm -rf "$W"' EXIT INT TERM

n=0
ok() {   # ok CONDITION-STATUS DESCRIPTION
  n=$((n + 1))
  if [ "$1" -eq 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi
}

# ---- info ------------------------------------------------------------------
"$RUN" info "$KNEED" >"$W/info" 2>&1
ok $? "info kneed.xml exits 0"
grep -q '^  knee1 .*joint stop .*latch, opens when foot1 lifts off' "$W/info" &&
  grep -q '^  knee2 .*latch, opens when foot2 lifts off' "$W/info"
ok $? "info: the knee latches are latches that open when their foot lifts off"
grep '^  knee[12] ' "$W/info" | grep -q 'releases'
[ $? -ne 0 ]
ok $? "info: no latch is described as a lift-off that releases"
grep '^  active:' "$W/info" >"$W/active"
grep -q 'knee1' "$W/active" && ! grep -q 'knee1 (foothold' "$W/active" && grep -q 'foot1 (foothold' "$W/active"
ok $? "info: the active stop has no foothold, the foot has one ($(cat "$W/active"))"

# ---- simulate: the table and JSON ------------------------------------------
"$RUN" simulate "$KNEED" --steps 1 >"$W/sim" 2>&1
grep -q '^   - .* knee2 .*stop, impulse \[N m s\]$' "$W/sim"
ok $? "simulate: the knee strike's row gives its impulse in N m s"
"$RUN" simulate "$KNEED" --steps 1 --format json >"$W/sim.json" 2>&1
grep -q '"impacts": \[{"t": [^}]*"event": "knee2", "contact": "stop", "impulse": [^,]*, "impulse_unit": "N m s"' "$W/sim.json"
ok $? "simulate JSON: the knee strike's impulse_unit is N m s"

# ---- plots -----------------------------------------------------------------
"$RUN" plot "$KNEED" --steps 1 --out "$W/p" >/dev/null 2>&1
ok $? "plot kneed.xml exits 0"
grep '<desc>' "$W/p/forces.svg" >"$W/f"
grep -q 'y: force \[N\], stop torque \[N m\];' "$W/f" && grep -q 'knee1 torque \[N m\]' "$W/f" &&
  grep -q 'foot1 normal, ' "$W/f" && ! grep -q 'knee1 normal' "$W/f"
ok $? "forces panel: the stops are torques in N m, the feet forces in N"
grep '<desc>' "$W/p/clearance.svg" >"$W/g"
grep -q 'y: gap \[m\], stop gap \[rad\];' "$W/g" && grep -q 'knee1 \[rad\]' "$W/g" && grep -q 'foot1, ' "$W/g"
ok $? "clearance panel: the stops' gaps in rad, the feet's in m"

# ---- a stop on a slide joint is a length -----------------------------------
cat >"$W/drop.xml" <<'EOX'
<?xml version="1.0"?>
<model name="drop">
  <world gravity="9.81" slope="0"/>
  <body name="block">
    <joint name="y" type="slide" axis="0 1"/>
    <inertial mass="1.3" inertia="0.1"/>
    <stop name="floor" joint="y" min="0"/>
  </body>
  <initial>
    <coordinate name="y" value="0.2" rate="0"/>
  </initial>
</model>
EOX
"$RUN" simulate "$W/drop.xml" --steps 1 --tmax 0.5 --format json >"$W/drop.json" 2>&1
grep -q '"event": "floor", "contact": "stop", "impulse": [^,]*, "impulse_unit": "N s"' "$W/drop.json"
ok $? "a stop on a slide joint: impulse in N s"
"$RUN" plot "$W/drop.xml" --steps 1 --tmax 0.5 --out "$W/d" >/dev/null 2>&1
grep -q 'y: gap \[m\]; legend: .*floor<' "$W/d/clearance.svg" && grep -q 'y: force \[N\];' "$W/d/forces.svg"
ok $? "a stop on a slide joint: gap in m, force in N"

# ---- liftoff="hold" on a circle is refused ---------------------------------
sed 's|<contact name="foot1" \(.*\) liftoff="fail"|<contact name="foot1" \1 liftoff="hold"|' "$KNEED" >"$W/hold.xml"
grep -q '<contact name="foot1" .*liftoff="hold"' "$W/hold.xml"
ok $? "fixture: kneed.xml with liftoff=\"hold\" on foot1"
line=$(grep -n '<contact name="foot1"' "$W/hold.xml" | cut -d: -f1)
"$RUN" info "$W/hold.xml" >/dev/null 2>"$W/hold.err"
rc=$?
[ $rc -eq 1 ] && grep -q "hold.xml:$line: element contact: liftoff=\"hold\" (a latch) is for a <stop>" "$W/hold.err"
ok $? "liftoff=\"hold\" on a circle contact is refused at its line (exit $rc: $(cat "$W/hold.err"))"
"$RUN" simulate "$W/hold.xml" --steps 2 >/dev/null 2>&1
[ $? -eq 1 ]
ok $? "simulate of it fails to load (exit 1), instead of stopping after 0 steps"

echo "1..$n"
