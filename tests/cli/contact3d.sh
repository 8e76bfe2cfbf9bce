#!/bin/sh
# tests/cli/contact3d.sh — mbd-run on the spatial feet (issue 14 item 4):
# info lists a disc and a sphere with their three rows and a wheel's spin
# as cyclic; the shapes' attributes are checked at load with file:line (a
# spatial shape in a planar model, an attribute of another shape, a
# missing axis, a non-unit axis, a negative tube, a point foot with a
# radius); info lists the point foot pinned in x and z with its two
# footholds; a disc lying flat at the initial state is refused with the
# contact's file:line.  TAP; POSIX sh.

: "${MBD_SRCDIR:?}" "${MBD_BUILDDIR:?}"
RUN="$MBD_BUILDDIR/mbd-run/mbd-run"
DISC="$MBD_SRCDIR/tests/models/c3d-disc.xml"
BALL="$MBD_SRCDIR/tests/models/c3d-sphere.xml"
W=$(mktemp -d "${TMPDIR:-/tmp}/mbd-c3d.XXXXXX") || exit 1
trap 'rm -rf "$W"' EXIT INT TERM

n=0
ok() {   # ok CONDITION-STATUS DESCRIPTION
  n=$((n + 1))
  if [ "$1" -eq 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi
}

"$RUN" info "$DISC" >"$W/info" 2>&1
ok $? "info c3d-disc.xml exits 0"
grep -q '^  cyclic (the motion does not depend on them): x z th$' "$W/info"
ok $? "info lists the wheel's spin th (and x, z) as cyclic"
grep -q '^  rim  *rolling disc  *on wheel  *3 equations (gap, rolling on the velocities), lift-off releases$' "$W/info"
ok $? "info lists the disc with its three rows"
"$RUN" info "$BALL" >"$W/info2" 2>&1
grep -q '^  foot  *rolling sphere  *on ball  *3 equations' "$W/info2"
ok $? "info lists the sphere"
"$RUN" info "$MBD_SRCDIR/tests/models/c3d-point.xml" >"$W/info3" 2>&1
grep -q '^  foot  *point foot  *on rod  *3 equations (gap, pinned in x and z), lift-off releases$' "$W/info3" &&
  grep -q '^  active: foot (foothold 0.0000 0.0000)$' "$W/info3"
ok $? "info lists the point foot pinned in x and z, active with its two footholds"

# bad XML: each refused with exit 1 naming file:line and what is wrong
bad() {   # bad SED-EXPRESSION EXPECTED-TEXT DESCRIPTION [FILE]
  f=${4:-$DISC}
  sed "$1" "$f" >"$W/bad.xml"
  line=$(grep -n '<contact ' "$W/bad.xml" | cut -d: -f1)
  "$RUN" info "$W/bad.xml" >"$W/out" 2>&1
  rc=$?
  [ $rc -eq 1 ] && grep -q "bad.xml:$line: .*$2" "$W/out"
  ok $? "$3 (exit $rc): $(cat "$W/out" | head -1)"
}
bad 's/ dim="3"//; s/center="0 0 0"/center="0 0"/g; s/com="0 0 0"/com="0 0"/; s/ axis="[^"]*"//g; /type="slide"/d' \
  'shape "disc" is for a spatial model' "a disc in a planar model"
bad 's/radius="R" tube="rho"/radius="R" tube="rho" rolling="velocity"/' \
  'attribute rolling is not for a contact of shape disc' "rolling on a disc"
bad 's/ axis="0 0 1" radius/ radius/' 'missing attribute axis (required for a contact of shape disc)' \
  "a disc without an axis"
bad 's/ axis="0 0 1" radius/ axis="0 0 1.1" radius/' "contact 'rim': attribute axis .* not 1" \
  "a non-unit disc axis"
bad 's/tube="rho"/tube="-0.01"/' "contact 'rim': tube -0.01 = -0.01 must be finite and >= 0" "a negative tube"
bad 's/radius="R"\/>/radius="R" axis="0 0 1"\/>/' 'attribute axis is not for a contact of shape sphere' \
  "an axis on a sphere" "$BALL"
bad 's/shape="sphere" center="0 0 0" radius="R"/shape="point" center="0 0 0" radius="R"/' \
  'attribute radius is not for a contact of shape point' "a point foot with a radius" "$BALL"
bad 's/shape="sphere"/shape="cube"/' 'attribute shape must be circle, disc, sphere or point, not "cube"' \
  "an unknown shape" "$BALL"
"$RUN" simulate "$MBD_SRCDIR/tests/models/c3d-disc-flat.xml" >"$W/out" 2>&1
rc=$?
[ $rc -eq 1 ] && grep -q "c3d-disc-flat.xml:26: contact 'rim': its contact point is undefined" "$W/out"
ok $? "simulate on a disc lying flat is refused with the contact's file:line (exit $rc)"

echo "1..$n"
