#!/bin/sh
# tests/cli/fixedpoint_truth.sh — what fixedpoint, stability and info say is
# so (issue 20, items 1, 2, 6, 7): no verdict at a point that is not a fixed
# point, the section check (tests/models/kneed-roundfoot.xml: the swing
# knee's rate k2' is not held by the section), Newton failures that say why
# (text and JSON), and the options stability takes.
run="$MBD_BUILDDIR/mbd-run/mbd-run"
model="$MBD_SRCDIR/models/compass.xml"
kneed="$MBD_SRCDIR/tests/models/kneed-roundfoot.xml"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }

# ---- item 1: stability at a point that is not a fixed point
"$run" stability "$model" --at 0.25,-1.6,-1.3 >"$tmp/out" 2>"$tmp/err"
ok $? "stability at a point that is not a fixed point exits 0"
grep -q '^|S(v) - v| = 3.588e-01 at the given point: not a fixed point (--fp-tol 1e-08)$' "$tmp/out"
ok $? "the heading says it is not a fixed point"
! grep -q '^fixed point:' "$tmp/out" && grep -q '^the point (not a fixed point):$' "$tmp/out"
ok $? "the point is not called a fixed point"
! grep -q '^verdict' "$tmp/out" && grep -q '^max |lambda| = 0.552683 (not a verdict)$' "$tmp/out"
ok $? "no stability verdict, the eigenvalues as what they are"
grep -q 'Jacobian at this point (no stability verdict: not a fixed point):' "$tmp/out"
ok $? "the eigenvalues are those of the Jacobian at the point"
"$run" stability "$model" --at 0.25,-1.6,-1.3 --format json >"$tmp/st.json" 2>"$tmp/err"
grep -q '"is_fixed_point": false' "$tmp/st.json" && grep -q '"stable": null' "$tmp/st.json"
ok $? "JSON: is_fixed_point false, stable null"
"$run" stability "$model" --at 0.25,-1.6,-1.3 --fp-tol 0.5 >"$tmp/out" 2>"$tmp/err"
grep -q '^verdict: stable' "$tmp/out"; ok $? "--fp-tol 0.5 accepts it as a fixed point"
"$run" stability "$model" --at 0.25,-1.6,-1.3 --plot "$tmp/eig.svg" >"$tmp/out" 2>"$tmp/err"
grep -q 'not a fixed point (no verdict)' "$tmp/eig.svg" && ! grep -q 'stable<\|, stable' "$tmp/eig.svg"
ok $? "the eigenvalue plot's title gives no verdict either"
"$run" stability "$model" --at 0.2015446889,-1.4051631609,-1.1204588166 >"$tmp/out" 2>"$tmp/err"
grep -q '^fixed point:$' "$tmp/out" && grep -q '^verdict: stable (max |lambda| = 0.654450)$' "$tmp/out"
ok $? "at the fixed point (10 digits) the verdict as before"
"$run" stability "$model" --at 0.2015446889,-1.4051631609,-1.1204588166 --format json >"$tmp/st.json"
grep -q '"is_fixed_point": true' "$tmp/st.json" && grep -q '"stable": true' "$tmp/st.json"
ok $? "JSON: is_fixed_point true, stable true"

# ---- item 2: the section check
"$run" fixedpoint "$kneed" >"$tmp/out" 2>"$tmp/err"
ok $? "kneed-roundfoot (k2rate = 0): a fixed point, exit 0"
grep -q '^verdict: stable' "$tmp/out"; ok $? "kneed-roundfoot: stable"
"$run" fixedpoint "$kneed" --set k2rate=0.5 >"$tmp/out" 2>"$tmp/err"
[ $? = 1 ] && ! grep -q 'verdict' "$tmp/out"; ok $? "k2rate = 0.5: not a fixed point, exit 1, no verdict"
grep -q "after the step k2' = .*the section's completion of S(v) has k2' = 0.5 (k2' is neither independent nor solved from a constraint" "$tmp/err"
ok $? "the message names k2' and both values: $(cut -c1-200 "$tmp/err")"
"$run" fixedpoint "$kneed" --set k2rate=0.5 --format json >"$tmp/fp.json" 2>"$tmp/err"
[ $? = 1 ] && grep -q '^{"command": "fixedpoint", "error": "fixed point: .*k2'"'"' = 0.5.*", "code": -8, "code_name": "invalid model"}$' "$tmp/fp.json"
ok $? "--format json: the JSON error object on stdout"
"$run" info "$kneed" >"$tmp/out" 2>"$tmp/err"
grep -q "^the section holds: phi1 phi1' phi2' independent; xh yh k1 phi2 k2 xh' yh' k1' solved from the constraints (active foot1 knee1; touching foot2 knee2)$" "$tmp/out"
ok $? "info says which variables the section holds and how"
grep -q "^  not held (taken from <initial> at every section point): k2' = 0$" "$tmp/out" &&
  grep -q "^  k2'        =       0.0000   not held by the section (from <initial>)$" "$tmp/out"
ok $? "info names the variable the section does not hold"
"$run" info "$model" >"$tmp/out" 2>"$tmp/err"
grep -q "^  not held (taken from <initial> at every section point): none$" "$tmp/out"
ok $? "compass: the section holds every variable"
for f in compass simplest goswami hipspring kneed asymmetric roundfoot-hipmass rimless; do
  "$run" fixedpoint "$MBD_SRCDIR/models/$f.xml" --format json >"$tmp/fp.json" 2>"$tmp/err"
  [ $? = 0 ] && grep -q '"is_fixed_point": true' "$tmp/fp.json"
  ok $? "models/$f.xml: a fixed point $(sed 's/.*"section_difference": \([^,]*\),.*/(section difference \1)/' "$tmp/fp.json")"
done

# ---- item 6: Newton that cannot continue says why
"$run" fixedpoint "$model" --guess 0.15,-0.8,-0.2 >"$tmp/out" 2>"$tmp/err"
[ $? = 1 ] && grep -q 'no step along the Newton direction completes a step (iteration 4 at v = (0.11583' "$tmp/err"
ok $? "the iteration and the point: $(cut -c1-160 "$tmp/err")"
grep -q 'the full Newton step to (.*) ends in lost-contact (foot1) at t = 0.711357 s; the last trial (1/4096 of it) to (.*) ends in lost-contact (foot1) at t = ' "$tmp/err"
ok $? "the trial steps, their outcome and time"
"$run" fixedpoint "$model" --guess 0.15,-0.8,-0.2 --format json >"$tmp/fp.json" 2>"$tmp/err"
[ $? = 1 ] && grep -q '^{"command": "fixedpoint", "error": "fixed point: no step along the Newton direction' "$tmp/fp.json" &&
  grep -q '"code": -11, "code_name": "iteration did not converge"}$' "$tmp/fp.json" && [ -s "$tmp/err" ]
ok $? "--format json: a JSON error object on stdout and the message on stderr"
"$run" fixedpoint "$MBD_SRCDIR/tests/models/bad-syntax.xml" --format json >"$tmp/fp.json" 2>"$tmp/err"
[ $? = 1 ] && grep -q '^{"command": "fixedpoint", "error": ' "$tmp/fp.json"
ok $? "--format json: a model that does not load is a JSON error too"
"$run" stability "$model" --at 0.3,-1,-1 --format json >"$tmp/st.json" 2>"$tmp/err"
[ $? = 1 ] && grep -q '^{"command": "stability", "error": "stability: the step does not complete (fell-backward' "$tmp/st.json"
ok $? "stability --format json: the JSON error object"

# ---- item 7: the options stability takes (as --help and the man page say)
"$run" --help >"$tmp/help"
grep -q '^       mbd-run stability MODEL --at a,b,c \[--method rk4|dopri\] \[--dt DT\] \[--tol TOL\]$' "$tmp/help"
ok $? "--help lists what stability takes"
"$run" stability "$model" --at 0.2015446889,-1.4051631609,-1.1204588166 --method dopri --dt 1e-3 --tol 1e-10 \
  --jacobian central --map-steps 2 --set gamma=0.01 --fp-tol 1e-6 --format text >"$tmp/out" 2>"$tmp/err"
ok $? "stability takes every option --help lists: $(head -c 160 "$tmp/err")"
"$run" stability "$model" --at 0.2,-1.4,-1.1 --max-iter 3 >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "unknown option '--max-iter'" "$tmp/err"; ok $? "stability refuses --max-iter (Newton's), as documented"
"$run" stability "$model" --at 0.2,-1.4,-1.1 --format csv >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "expected one of: text json" "$tmp/err"; ok $? "stability --format csv is a usage error"
grep -q '^usage: mbd-run \[MODEL\] \[--guess a,b,c\] .*\[--tol TOL\]$' "$tmp/help" &&
  grep -q '^                        \[--out walk.csv\] \[--set p=v\]... \[--format text|json\]$' "$tmp/help"
ok $? "--help: the main job's synopsis lists its options, --format json included"
(cd "$tmp" && "$run" "$model" --steps 2 --out "$tmp/walk.csv" --format json >"$tmp/an.json" 2>"$tmp/err")
ok $? "the main job --format json exits 0: $(head -c 160 "$tmp/err")"
[ "$(wc -l <"$tmp/an.json")" = 1 ] && grep -q '^{"provenance": {"record": "mbd-run analyse record 2", .*}, "model": "compass-round-feet", "file": ' "$tmp/an.json" &&
  grep -q '"fixed_point": \[0.2015446' "$tmp/an.json" && grep -q '"is_fixed_point": true' "$tmp/an.json" &&
  grep -q '"stable": true' "$tmp/an.json" && grep -q '"history": \[{"iter": 0' "$tmp/an.json" &&
  grep -q '"state": {"xh": -0.0802' "$tmp/an.json" &&
  grep -q '"simulation": {"steps": 2, "outcome": "completed", "energy_drift_max": ' "$tmp/an.json" &&
  [ -s "$tmp/walk.csv" ]
ok $? "the main job --format json: the whole analysis as one JSON object"
"$run" "$model" --format csv >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "the main job --format csv is a usage error"
"$run" "$MBD_SRCDIR/tests/models/bad-syntax.xml" --format json >"$tmp/an.json" 2>"$tmp/err"
[ $? = 1 ] && grep -q '^{"command": "analyse", "error": ' "$tmp/an.json"; ok $? "the main job --format json: errors as JSON"
echo "1..$n"
