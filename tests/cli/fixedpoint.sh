#!/bin/sh
# tests/cli/fixedpoint.sh — the fixedpoint/stability JSON contract, the main
# job (the paper's analysis) and usage errors of mbd-run.
run="$MBD_BUILDDIR/mbd-run/mbd-run"
model="$MBD_SRCDIR/models/compass.xml"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }

"$run" fixedpoint "$model" --guess 0.15,-1,-1 --format json >"$tmp/fp.json" 2>"$tmp/err"
ok $? "fixedpoint --format json exits 0"
for key in independent fixed_point iterations residual eigenvalues stable step_period step_length speed; do
  grep -q "\"$key\": " "$tmp/fp.json"; ok $? "JSON has key \"$key\""
done
grep -q '"independent": \["phi1", "phi1'"'"'", "phi2'"'"'"\]' "$tmp/fp.json"; ok $? "independent names come from the model"
grep -q '"stable": true' "$tmp/fp.json"; ok $? "verdict stable"
[ "$(grep -c '^{' "$tmp/fp.json")" = 1 ] && [ "$(wc -l <"$tmp/fp.json")" = 1 ]; ok $? "exactly one JSON object on one line"
fp=$(sed 's/.*"fixed_point": \[\([^]]*\)\].*/\1/' "$tmp/fp.json")
awk -v fp="$fp" 'BEGIN { split(fp, v, ", "); e = (v[1] - 0.2015)^2 + (v[2] + 1.4052)^2 + (v[3] + 1.1205)^2; exit !(sqrt(e) < 1e-4) }'
ok $? "fixed point $fp is Table 2's"
it=$(sed 's/.*"iterations": \([0-9]*\).*/\1/' "$tmp/fp.json")
[ "$it" -ge 1 ] && [ "$it" -le 8 ]; ok $? "iterations = $it <= 8"

at=$(echo "$fp" | tr -d ' ')
"$run" stability "$model" --at "$at" --format json >"$tmp/st.json" 2>"$tmp/err"
ok $? "stability --at the fixed point exits 0"
grep -q '"eigenvalues": \[\[0.65' "$tmp/st.json" || grep -q '"eigenvalues": \[\[0.2' "$tmp/st.json"; ok $? "stability prints the eigenvalues"

"$run" fixedpoint "$model" --guess 0.15,-1 >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "expected 3 comma-separated numbers" "$tmp/err"; ok $? "a short --guess is a usage error"
"$run" fixedpoint "$model" --guess 0.15,-1,nan >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "not a finite number" "$tmp/err"; ok $? "a NaN in --guess is refused"
"$run" fixedpoint "$model" --bogus 1 >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "unknown option '--bogus'" "$tmp/err"; ok $? "unknown options are refused"
"$run" stability "$model" >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q -- "--at" "$tmp/err"; ok $? "stability needs --at"
"$run" fixedpoint "$model" --guess 0.2,1.5,0 >/dev/null 2>"$tmp/err"
[ $? = 1 ] && grep -q "does not complete" "$tmp/err"; ok $? "a falling guess fails with a message: $(head -c 120 "$tmp/err")"
"$run" fixedpoint "$model" --set gamma=0.02 --format json >"$tmp/fp2.json" 2>"$tmp/err"
ok $? "--set gamma=0.02 finds another gait"
! cmp -s "$tmp/fp.json" "$tmp/fp2.json"; ok $? "and it differs"

# the main job: the paper's analysis, writing a CSV of 10 steps
( cd "$tmp" && "$run" "$model" >main.txt 2>main.err )
ok $? "mbd-run MODEL (the main job) exits 0"
grep -q "fixed point" "$tmp/main.txt" && grep -q "eigenvalues" "$tmp/main.txt" && grep -q "stable" "$tmp/main.txt"
ok $? "main job prints the fixed point, the eigenvalues and the verdict"
[ -s "$tmp/walk.csv" ] && grep -v "^#" "$tmp/walk.csv" | head -n 1 | grep -q "^t,xh,yh,phi1,phi2"; ok $? "main job writes walk.csv"
( cd "$tmp" && MBD_MODEL_DIR="$MBD_SRCDIR/models" "$run" >main2.txt 2>&1 )
ok $? "plain mbd-run uses the bundled compass model"
echo "1..$n"
