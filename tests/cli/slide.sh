#!/bin/sh
# tests/cli/slide.sh — Coulomb sliding (slide="coulomb") in `simulate`: the
# text log's "sliding:" line, the JSON "sliding" events (slide, stick,
# reverse, with the times and directions), the CSV mode (foot:slide in the
# active column) on the block of tests/models/sl-block.xml and the compass
# walker of tests/models/sl-compass.xml (sliding in stance and through the
# heel strikes), a block dropped onto the floor (tests/models/sl-drop.xml);
# `fixedpoint` (mu large: the sticking gait; a gait whose struck foot slides
# on across the section: refused, said so); bad input naming file, line and
# element.  TAP; POSIX sh (python3 for the
# JSON and CSV checks).

: "${MBD_SRCDIR:?}" "${MBD_BUILDDIR:?}"
RUN="$MBD_BUILDDIR/mbd-run/mbd-run"
BLOCK="$MBD_SRCDIR/tests/models/sl-block.xml"
SC="$MBD_SRCDIR/tests/models/sl-compass.xml"
W=$(mktemp -d "${TMPDIR:-/tmp}/mbd-slide.XXXXXX") || exit 1
trap 'rm -rf "$W"' EXIT INT TERM

n=0
ok() {
  n=$((n + 1))
  if [ "$1" -eq 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi
}
skip() {
  n=$((n + 1))
  echo "ok $n # SKIP $1"
}

# ---- the block on the incline: it slides from the start ----
"$RUN" simulate "$BLOCK" --tmax 1 >"$W/b.out" 2>"$W/b.err"
[ $? -eq 3 ] && grep -q '^sliding: foot slide at t = 0.000000 s (slip +)$' "$W/b.out"
ok $? "block, mu 0.2 < tan 0.3: the log says it slides at t = 0 (downhill, +)"
"$RUN" simulate "$BLOCK" --set mu_f=0.35 --tmax 1 >"$W/b2.out" 2>&1
! grep -q '^sliding:' "$W/b2.out" && grep -q 'stance max 0.309336' "$W/b2.out"
ok $? "mu 0.35 > tan 0.3: it sticks (no sliding line; its need tan 0.3)"

# ---- the spring: stick and reverse ----
"$RUN" simulate "$BLOCK" --set gamma=0 --set k=50 --set x0=0.31392 --tmax 1.5 --format json \
  --out "$W/s.csv" >"$W/s.json" 2>"$W/s.err"
[ $? -eq 3 ]
ok $? "block on a spring: simulate --format json --out (time-limit, exit 3)"
"$RUN" simulate "$BLOCK" --set gamma=0 --set k=50 --set x0=0.31392 --tmax 1.5 >"$W/s.out" 2>&1
grep -q '^sliding: foot slide at t = 0.000000 s (slip -); foot reverse at t = 0.628319 s (slip +); foot stick at t = 1.256637 s$' "$W/s.out"
ok $? "the text log: slides, reverses at pi sqrt(m/k), sticks at 2 pi sqrt(m/k)"

# ---- the compass walker with mu just under its stance need ----
"$RUN" simulate "$SC" --set mu_f=0.14 --steps 2 --format json >"$W/c.json" 2>/dev/null
ok $? "compass, mu 0.14: two steps, sliding in stance and through the heel strikes (exit 0)"
"$RUN" simulate "$SC" --set mu_f=0.14 --steps 1 >"$W/c.out" 2>/dev/null
grep -q '^sliding: foot1 slide at t = 0.000000 s (slip [+-]); foot1 stick at t = 0.0108[0-9]* s; foot1 slide at t = 0.446[0-9]* s (slip [+-]); foot1 stick at t = 0.4502[0-9]* s; foot2 slide at t = 0.4502[0-9]* s (slip [+-])$' "$W/c.out" &&
  grep -q '^     friction need: foot1 stance 0.14 at 0.000000 s; foot2 impact 0.14$' "$W/c.out" &&
  grep -q '^outcome: completed at t = 0.4502[0-9]* s after 1 steps' "$W/c.out"
ok $? "the log: foot1 slides, sticks, slides again, sticks at the heel strike; foot2 slides through it (its need mu)"
"$RUN" simulate "$SC" --set mu_f=0.16 --steps 10 >"$W/c16.out" 2>/dev/null
[ $? -eq 0 ] && grep -q '^outcome: completed at .* after 10 steps' "$W/c16.out" && grep -q '^sliding: foot2 slide at t = 0.450117 s (slip +); foot2 stick at' "$W/c16.out"
ok $? "compass, mu 0.16 (between the needs): ten steps, each heel strike sliding, the foot sticking soon after"
"$RUN" simulate "$MBD_SRCDIR/tests/models/sl-drop.xml" --tmax 1 >"$W/d.out" 2>/dev/null
grep -q '^sliding: foot slide at t = 0.100964 s (slip +); foot stick at t = 0.339789 s$' "$W/d.out" &&
  grep -q '^     friction need: foot impact 0.3$' "$W/d.out"
ok $? "a block dropped onto the floor slides through the impact and sticks (vx0 - mu |vy|)/(mu g) later"

if command -v python3 >/dev/null 2>&1; then
  python3 - "$W" <<'PY'
import csv, json, math, sys
w = sys.argv[1]
j = json.load(open(w + "/s.json"))
ev = j["sliding"]
assert [e["event"] for e in ev] == ["slide", "reverse", "stick"], ev
assert [e["direction"] for e in ev] == [-1, 1, 0], ev
T = math.pi / math.sqrt(50 / 2)
assert ev[0]["t"] == 0 and abs(ev[1]["t"] - T) < 1e-9 and abs(ev[2]["t"] - 2 * T) < 1e-9, ev
rows = [r for r in csv.reader(l for l in open(w + "/s.csv") if not l.startswith("#"))]
h = rows[0]
a, x = h.index("active"), h.index("x")
modes = [r[a] for r in rows[1:]]
assert "foot:slide" in modes and modes[-1] == "foot", set(modes)
for r in rows[1:]:
    t = float(r[0])
    if 0.01 < t < T - 0.01 or T + 0.01 < t < 2 * T - 0.01:
        assert r[a] == "foot:slide", r
    if t > 2 * T + 0.01:
        assert r[a] == "foot" and abs(float(r[x]) + 0.31392) < 1e-9, r
c = json.load(open(w + "/c.json"))
assert c["outcome"] == "completed" and len(c["steps"]) == 2 and "slip" not in c, c["outcome"]
ev = [(e["contact"], e["event"]) for e in c["sliding"]]
assert ev[:5] == [("foot1", "slide"), ("foot1", "stick"), ("foot1", "slide"), ("foot1", "stick"),
                  ("foot2", "slide")], ev
assert c["sliding"][4]["t"] == c["steps"][0]["t"] == c["sliding"][3]["t"], c["sliding"]
f = {x["contact"]: x for x in c["steps"][0]["friction"]}
assert f["foot2"]["impact"] == 0.14 and f["foot1"]["stance"] == 0.14, f
PY
  ok $? "JSON: the sliding events with their times and directions; the CSV's mode column"
else
  skip "python3 not available"
fi

# ---- a model without slide has no "sliding" field ----
"$RUN" simulate "$MBD_SRCDIR/tests/models/fr-compass.xml" --steps 1 --format json >"$W/f.json" 2>/dev/null
! grep -q '"sliding"' "$W/f.json"
ok $? "a model without slide=\"coulomb\": no sliding field (the output as before)"

# ---- fixedpoint: mu large (never slides) gives the sticking gait ----
"$RUN" fixedpoint "$SC" --set mu_f=1 >"$W/fp1.out" 2>&1 &&
  "$RUN" fixedpoint "$MBD_SRCDIR/tests/models/fr-compass.xml" --set mu_f=1 >"$W/fp2.out" 2>&1
[ $? -eq 0 ] && [ "$(grep -v '^#' "$W/fp1.out" | sed 's/compass-sliding/M/')" = "$(grep -v '^#' "$W/fp2.out" | sed 's/compass-friction/M/')" ]
ok $? "fixedpoint with mu 1: the same gait as the sticking walker's"

"$RUN" fixedpoint "$SC" --set mu_f=0.16 --jacobian central >/dev/null 2>"$W/fp3.err"
[ $? -eq 1 ] && grep -q "the gait slides across the section: contact 'foot2' slides on after the impact that ends the step" "$W/fp3.err"
ok $? "fixedpoint with mu 0.16: the struck foot slides on across the section: refused, said so"
"$RUN" fixedpoint "$SC" --set mu_f=0.16 >/dev/null 2>"$W/fp4.err"
[ $? -eq 1 ] && grep -q "slides" "$W/fp4.err"
ok $? "... with the exact Jacobian too"

# ---- bad input ----
"$RUN" simulate "$MBD_SRCDIR/tests/models/bad-slide-nomu.xml" >/dev/null 2>"$W/bad1.err"
[ $? -eq 1 ] && grep -q 'bad-slide-nomu.xml:9: element contact: attribute slide needs mu' "$W/bad1.err"
ok $? "slide without mu: exit 1 naming file, line and element"
"$RUN" simulate "$MBD_SRCDIR/tests/models/bad-slide-spatial.xml" >/dev/null 2>"$W/bad2.err"
[ $? -eq 1 ] && grep -q "bad-slide-spatial.xml:9: element contact: contact 'foot': slide=\"coulomb\" is modelled for a circle in a planar model only" "$W/bad2.err"
ok $? "slide in a spatial model: refused naming file, line, element and contact"
"$RUN" simulate "$MBD_SRCDIR/tests/models/bad-slide-stop.xml" >/dev/null 2>"$W/bad3.err"
[ $? -eq 1 ] && grep -q 'bad-slide-stop.xml:8: element stop: .*slide' "$W/bad3.err"
ok $? "slide on a stop (no tangential row): refused naming file, line and element"
sed 's/slide="coulomb"/slide="sometimes"/' "$BLOCK" >"$W/badv.xml"
"$RUN" simulate "$W/badv.xml" >/dev/null 2>"$W/bad4.err"
[ $? -eq 1 ] && grep -q 'badv.xml:[0-9]*: element contact: .*slide' "$W/bad4.err"
ok $? "a bad slide value: refused naming file, line and element"

echo "1..$n"
