#!/bin/sh
# tests/cli/friction.sh — the friction need in `simulate` (a text line per
# step, JSON fields per step and for the run, a CSV column per foot) and
# `fixedpoint` (the gait's need over one step), the outcome slip (mu on the
# feet of tests/models/fr-compass.xml), an unbounded need at a lift-off, and
# a bad mu; the same on the hip-spring walker and the rimless wheel (mu put
# on the bundled models' contacts here: their need in every output, a slip
# in stance and at an impact, the wheel's need tan(pi/8) both).  TAP; POSIX
# sh (python3 for the JSON and CSV checks).

: "${MBD_SRCDIR:?}" "${MBD_BUILDDIR:?}"
RUN="$MBD_BUILDDIR/mbd-run/mbd-run"
MODEL="$MBD_SRCDIR/models/compass.xml"
FR="$MBD_SRCDIR/tests/models/fr-compass.xml"
W=$(mktemp -d "${TMPDIR:-/tmp}/mbd-friction.XXXXXX") || exit 1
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

# ---- simulate: text ----
"$RUN" simulate "$MODEL" --steps 2 >"$W/t.out" 2>"$W/t.err"
ok $? "simulate --steps 2 exits 0"
grep -q '^     friction need: foot1 stance 0.145133 at 0.000000 s; foot2 impact 0.166431$' "$W/t.out"
ok $? "the first step's row: foot1's stance need and foot2's heel-strike ratio"
grep -q '^     friction need: foot1 impact 0.16618[0-9]*; foot2 stance 0.145171 at 0.450117 s$' "$W/t.out"
ok $? "the second step's row: the feet swapped"
grep -q '^friction need of foot2 over the run: stance max 0.145171, impact max 0.166431$' "$W/t.out"
ok $? "the run's need per foot"

# ---- simulate: JSON and CSV ----
"$RUN" simulate "$MODEL" --steps 2 --format json --out "$W/t.csv" >"$W/t.json" 2>"$W/j.err"
ok $? "simulate --format json --out exits 0"
"$RUN" simulate "$MODEL" --set gamma=-0.05 --steps 2 --format json >"$W/up.json" 2>/dev/null
[ $? -eq 3 ]
ok $? "uphill: lost contact (exit 3)"
"$RUN" simulate "$FR" --set mu_f=0.16 --steps 2 --format json >"$W/slip.json" 2>/dev/null
[ $? -eq 3 ]
ok $? "mu_f = 0.16: slip (exit 3)"
"$RUN" simulate "$FR" --set mu_f=0.16 --steps 2 >"$W/slip.out" 2>/dev/null
grep -q '^outcome: slip of foot2 at t = 0.450117 s (at the impact, |P_t|/P_n: the friction need exceeds mu = 0.16) after 0 steps$' "$W/slip.out"
ok $? "the slip's text names the contact, the time and mu"
"$RUN" simulate "$FR" --set mu_f=0.145 --steps 2 >"$W/slip2.out" 2>/dev/null
grep -q '^outcome: slip of foot1 at t = 0.000000 s (in stance' "$W/slip2.out"
ok $? "mu_f = 0.145: slip of the stance foot at once (its need is 0.14513 just after heel strike)"
if command -v python3 >/dev/null 2>&1; then
  python3 - "$W" <<'PY'
import csv, json, math, sys
w = sys.argv[1]
j = json.load(open(w + "/t.json"))
s0 = j["steps"][0]["friction"]
assert [f["contact"] for f in s0] == ["foot1", "foot2"], s0
assert abs(s0[0]["stance"] - 0.1451328908) < 1e-9 and s0[0]["t_stance"] == 0 and "impact" not in s0[0], s0
assert abs(s0[1]["impact"] - 0.16643070397) < 1e-10 and "stance" not in s0[1], s0
assert s0[1]["t_impact"] == j["steps"][0]["t"] and s0[0]["mu"] is None, s0
run = {f["contact"]: f for f in j["friction_need"]}
assert run["foot1"]["stance"] >= s0[0]["stance"] and run["foot2"]["impact"] >= s0[1]["impact"], run
# the CSV column need_C is |F_C_t|/F_C_n where C is enforced, 0 elsewhere
rows = list(csv.reader(l for l in open(w + "/t.csv") if not l.startswith("#")))
h = rows[0]
for c in ("foot1", "foot2"):
    i, fn, ft = h.index("need_" + c), h.index("F_%s_n" % c), h.index("F_%s_t" % c)
    for r in rows[1:]:
        on = c in r[-1].split("+")
        want = abs(float(r[ft])) / float(r[fn]) if on else 0.0
        assert abs(float(r[i]) - want) <= 1e-9 * max(1, want), (c, r)
# the sampled needs never exceed the located maxima
m1 = max(float(r[h.index("need_foot1")]) for r in rows[1:])
assert m1 <= run["foot1"]["stance"] + 1e-9, (m1, run)   # (the CSV has 10 digits)
u = json.load(open(w + "/up.json"))
assert u["outcome"] == "lost-contact" and u["friction_need"][0]["stance"] == "unbounded", u["friction_need"]
s = json.load(open(w + "/slip.json"))
assert s["outcome"] == "slip" and s["slip"]["contact"] == "foot2" and s["slip"]["at"] == "impact", s
assert abs(s["slip"]["t"] - 0.45011738420143) < 1e-12 and s["steps"][0]["friction"][1]["mu"] == 0.16, s
PY
  ok $? "JSON per step and per run, the CSV need columns = |F_t|/F_n, unbounded at a lift-off, the slip record"
else
  skip "python3 not available"
fi

# ---- fixedpoint ----
"$RUN" fixedpoint "$MODEL" >"$W/fp.out" 2>"$W/fp.err"
ok $? "fixedpoint exits 0"
grep -q '^friction need of foot1 over the step: stance max 0.1451[0-9]* at t = 0.000000 s, impact -$' "$W/fp.out" &&
  grep -q '^friction need of foot2 over the step: stance max 0.1451[0-9]* at t = 0.450270 s, impact 0.1660[0-9]*$' "$W/fp.out"
ok $? "fixedpoint reports the gait's need per foot: $(grep 'friction need' "$W/fp.out" | tr '\n' ' ')"
# at the fixed point foot2's stance starts (after its heel strike) as foot1's did
s1=$(sed -n 's/^friction need of foot1 over the step: stance max \([0-9.]*\) .*/\1/p' "$W/fp.out")
s2=$(sed -n 's/^friction need of foot2 over the step: stance max \([0-9.]*\) .*/\1/p' "$W/fp.out")
[ -n "$s1" ] && [ "$s1" = "$s2" ]
ok $? "the gait repeats: foot2's stance need after the step = foot1's at its start ($s1, $s2)"
"$RUN" fixedpoint "$MODEL" --format json >"$W/fp.json" 2>/dev/null
if command -v python3 >/dev/null 2>&1; then
  python3 - "$W/fp.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
f = {x["contact"]: x for x in j["friction_need"]}
assert 0.145 < f["foot1"]["stance"] < 0.1452 and 0.166 < f["foot2"]["impact"] < 0.1661, f
assert abs(f["foot2"]["t_impact"] - j["step_period"]) < 1e-12, (f, j["step_period"])
PY
  ok $? "fixedpoint JSON: friction_need, the impact at the end of the step"
else
  skip "python3 not available"
fi
"$RUN" fixedpoint "$FR" --set mu_f=0.2 >"$W/fp2.out" 2>&1
ok $? "fixedpoint with mu above the need converges"
grep -q 'friction need of foot2 over the step: stance max 0.1451[0-9]* at t = 0.450270 s, impact 0.1660[0-9]* (mu = 0.2)' "$W/fp2.out"
ok $? "... and names mu"
"$RUN" fixedpoint "$FR" --set mu_f=0.16 >"$W/fp3.out" 2>"$W/fp3.err"
[ $? -eq 1 ] && grep -q 'does not complete (slip (foot2) at t = 0.450117)' "$W/fp3.err"
ok $? "fixedpoint on a gait that slips says so: $(cat "$W/fp3.err")"

# ---- the hip-spring walker and the rimless wheel ----
# the bundled models with mu_f on every contact (a parameter, default 0.5)
sed -e 's|<world |<param name="mu_f" value="0.5" unit="" desc="friction coefficient"/>\
  <world |' -e 's|liftoff="fail"/>|liftoff="fail" mu="mu_f"/>|' "$MBD_SRCDIR/models/hipspring.xml" >"$W/frh.xml"
sed -e 's|<world |<param name="mu_f" value="0.5" unit="" desc="friction coefficient"/>\
  <world |' -e 's|radius="0"/>|radius="0" mu="mu_f"/>|' "$MBD_SRCDIR/models/rimless.xml" >"$W/frr.xml"
[ "$(grep -c 'mu="mu_f"' "$W/frh.xml")" = 2 ] && [ "$(grep -c 'mu="mu_f"' "$W/frr.xml")" = 8 ]
ok $? "mu on the hip-spring walker's 2 feet and the rimless wheel's 8 spokes"
HIP="$MBD_SRCDIR/models/hipspring.xml"
RIM="$MBD_SRCDIR/models/rimless.xml"
"$RUN" simulate "$HIP" --steps 2 >"$W/h.out" 2>&1 &&
  grep -q '^     friction need: foot1 stance 0.130034 at 0.000000 s; foot2 impact 0.153606$' "$W/h.out" &&
  grep -q '^friction need of foot2 over the run: stance max 0.130026, impact max 0.153606$' "$W/h.out"
ok $? "hip-spring walker, simulate text: the need per step and over the run"
"$RUN" simulate "$RIM" --steps 2 >"$W/r.out" 2>&1 &&
  grep -q '^     friction need: s0 stance 0.414214 at [0-9.]* s; s1 impact 0.414214$' "$W/r.out" &&
  grep -q '^friction need of s1 over the run: stance max 0.414214, impact max 0.414214$' "$W/r.out"
ok $? "rimless wheel, simulate text: the need of the stance spoke and of the spoke landing, tan(pi/8)"
"$RUN" fixedpoint "$HIP" >"$W/hf.out" 2>&1 &&
  grep -q '^friction need of foot2 over the step: stance max 0.1300[0-9]* at t = 0.408149 s, impact 0.1537[0-9]*$' "$W/hf.out"
ok $? "hip-spring walker, fixedpoint text: the gait's need"
"$RUN" fixedpoint "$RIM" >"$W/rf.out" 2>&1 &&
  grep -q '^friction need of s1 over the step: stance max 0.414214 at t = [0-9.]* s, impact 0.414214$' "$W/rf.out"
ok $? "rimless wheel, fixedpoint text: the gait's need"
for m in HIP RIM; do
  eval "f=\$$m"
  "$RUN" simulate "$f" --steps 2 --format json --out "$W/$m.csv" >"$W/$m.json" 2>/dev/null &&
    "$RUN" fixedpoint "$f" --format json >"$W/${m}fp.json" 2>/dev/null
  ok $? "$m: simulate --format json --out CSV and fixedpoint --format json exit 0"
done
"$RUN" fixedpoint "$HIP" --format csv >/dev/null 2>&1
[ $? -eq 2 ]; ok $? "fixedpoint writes no CSV (a usage error): its need is in the text and the JSON"
if command -v python3 >/dev/null 2>&1; then
  python3 - "$W" <<'PY'
import csv, json, math, sys
w = sys.argv[1]
t = math.tan(math.pi / 8)
for m, feet in (("HIP", ["foot1", "foot2"]), ("RIM", ["s%d" % i for i in range(8)])):
    j = json.load(open("%s/%s.json" % (w, m)))
    run = {f["contact"]: f for f in j["friction_need"]}
    fp = {f["contact"]: f for f in json.load(open("%s/%sfp.json" % (w, m)))["friction_need"]}
    for f in list(run.values()) + list(fp.values()):
        assert f["mu"] is None, f
    if m == "HIP":
        assert abs(run["foot1"]["stance"] - 0.1300340366) < 1e-9 and abs(run["foot2"]["impact"] - 0.1536059198) < 1e-9, run
        assert abs(fp["foot2"]["impact"] - 0.1537289425) < 1e-9 and abs(fp["foot1"]["stance"] - fp["foot2"]["stance"]) < 1e-12, fp
    else:   # the hub's force and the impulse lie along the spoke: tan(pi/8)
        for c in ("s0", "s1", "s2"):
            assert abs(run[c]["stance"] - t) < 1e-9, run
        for c in ("s1", "s2"):
            assert abs(run[c]["impact"] - t) < 1e-9, run
        assert abs(fp["s1"]["impact"] - t) < 1e-9 and abs(fp["s0"]["stance"] - t) < 1e-9, fp
    # the CSV has a need column per contact: |F_t|/F_n where it is enforced, 0 elsewhere
    rows = list(csv.reader(l for l in open("%s/%s.csv" % (w, m)) if not l.startswith("#")))
    h = rows[0]
    assert [c for c in h if c.startswith("need_")] == ["need_" + c for c in feet], h
    for c in feet:
        i, fn, ft = h.index("need_" + c), h.index("F_%s_n" % c), h.index("F_%s_t" % c)
        for r in rows[1:]:
            on = c in r[-1].split("+")
            want = abs(float(r[ft])) / float(r[fn]) if on else 0.0
            assert abs(float(r[i]) - want) <= 1e-9 * max(1, want), (m, c, r)
PY
  ok $? "JSON (per run, per gait) and CSV (a column per contact = |F_t|/F_n) of both; the wheel's need is tan(pi/8)"
else
  skip "python3 not available"
fi
"$RUN" simulate "$W/frh.xml" --set mu_f=0.13 --steps 2 >"$W/hs.out" 2>/dev/null
[ $? -eq 3 ] && grep -q '^outcome: slip of foot1 at t = 0.000000 s (in stance, |F_t|/F_n: the friction need exceeds mu = 0.13) after 0 steps$' "$W/hs.out"
ok $? "hip-spring walker, mu = 0.13 (below its stance need 0.1300): slip of the stance foot at once, exit 3"
"$RUN" simulate "$W/frh.xml" --set mu_f=0.14 --steps 2 --format json >"$W/hs.json" 2>/dev/null
[ $? -eq 3 ] && grep -q '"outcome": "slip"' "$W/hs.json" &&
  grep -q '"slip": {"contact": "foot2", "t": 0.408189917307[0-9]*, "at": "impact"}' "$W/hs.json"
ok $? "hip-spring walker, mu = 0.14 (below its impact need 0.1536): slip of foot2 at its heel strike (JSON)"
"$RUN" simulate "$W/frh.xml" --set mu_f=0.16 --steps 2 >/dev/null 2>&1 &&
  "$RUN" fixedpoint "$W/frh.xml" --set mu_f=0.16 >"$W/hf2.out" 2>&1 &&
  grep -q 'friction need of foot2 over the step: stance max 0.1300[0-9]* at t = 0.408149 s, impact 0.1537[0-9]* (mu = 0.16)' "$W/hf2.out"
ok $? "hip-spring walker, mu = 0.16: walks, and fixedpoint names mu"
"$RUN" fixedpoint "$W/frh.xml" --set mu_f=0.14 >/dev/null 2>"$W/hf3.err"
[ $? -eq 1 ] && grep -q 'does not complete (slip (foot2) at t = 0.40819)' "$W/hf3.err"
ok $? "hip-spring walker: fixedpoint on a gait that slips says so: $(cat "$W/hf3.err")"
"$RUN" simulate "$W/frr.xml" --set mu_f=0.4142 --steps 2 >"$W/rs.out" 2>/dev/null
[ $? -eq 3 ] && grep -q '^outcome: slip of s0 at t = 0.000000 s (in stance, |F_t|/F_n: the friction need exceeds mu = 0.4142) after 0 steps$' "$W/rs.out"
ok $? "rimless wheel, mu = 0.4142 < tan(pi/8) = 0.41421356: slip of the stance spoke, exit 3"
"$RUN" simulate "$W/frr.xml" --set mu_f=0.4143 --steps 2 >/dev/null 2>&1 &&
  "$RUN" fixedpoint "$W/frr.xml" --set mu_f=0.4143 >"$W/rf2.out" 2>&1 && grep -q '(mu = 0.4143)$' "$W/rf2.out"
ok $? "rimless wheel, mu = 0.4143 > tan(pi/8): it rolls, and fixedpoint names mu"
"$RUN" fixedpoint "$W/frr.xml" --set mu_f=0.4142 >/dev/null 2>"$W/rf3.err"
[ $? -eq 1 ] && grep -q 'does not complete (slip (s0) at t = 0)' "$W/rf3.err"
ok $? "rimless wheel: fixedpoint on a gait that slips says so"

# ---- plot: the friction panel ----
"$RUN" plot "$FR" --set mu_f=0.3 --steps 2 --out "$W/pl" >"$W/pl.out" 2>&1
ok $? "plot of the compass walker with mu exits 0"
grep -qx "$W/pl/friction.svg" "$W/pl.out" && grep -q '<desc>Friction need; x: t \[s\]; y: |F_t| / F_n; legend: heel strike, foot1, foot1 mu, foot2, foot2 mu<' "$W/pl/friction.svg"
ok $? "plot writes friction.svg: the need of both feet and their mu"
! grep -q 'Friction need' "$W/pl/walk.svg"
ok $? "the friction panel is a file of its own, not on the walk page"
"$RUN" plot "$FR" --set mu_f=0.16 --steps 2 --out "$W/pl2" >"$W/pl2.out" 2>&1
[ $? -eq 3 ] && grep -q '^compass-friction: slip of foot2 at t = 0.450117 s after 0 steps' "$W/pl2.out" && [ -s "$W/pl2/friction.svg" ]
ok $? "plot of a slip: exit 3, the outcome names the foot, the panel is drawn"
"$RUN" plot "$MBD_SRCDIR/tests/models/lin-pendulum.xml" --tmax 0.5 --steps 1 --out "$W/pl3" >"$W/pl3.out" 2>&1
[ -s "$W/pl3/walk.svg" ] && [ ! -e "$W/pl3/friction.svg" ] && ! grep -q '/friction\.svg$' "$W/pl3.out"
ok $? "a model without feet has no friction panel"

# ---- bad mu ----
"$RUN" simulate "$MBD_SRCDIR/tests/models/bad-mu-nan.xml" >/dev/null 2>"$W/bad.err"
[ $? -eq 1 ] && grep -q 'bad-mu-nan.xml:11: .*rim.*mu="sqrt(k)" = NaN (not a number) must be finite and >= 0' "$W/bad.err"
ok $? "a NaN mu: exit 1 naming file, line and contact"

echo "1..$n"
