#!/bin/sh
# tests/cli/gsn.sh — mbd-run gsn (issue 18): the Gait Sensitivity Norm's text,
# JSON and CSV outputs with their provenance record, the survivable step,
# simulate --floor, and the bad input: an unknown indicator, a negative
# tolerance, a floor height that is not a number, a disturbance that makes
# the next contact undefined.
run="$MBD_BUILDDIR/mbd-run/mbd-run"
model="$MBD_SRCDIR/models/compass.xml"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }

"$run" gsn "$model" >"$tmp/t.txt" 2>"$tmp/err"
ok $? "gsn exits 0"
# 57.15793590 with the reduced equations (the default), 57.15793603 with the
# full ones: the RK4 dt = 1e-3 integration error; either rounds to 57.157936
awk '/^GSN = / { f = 1; exit !($3 > 57.1579355 && $3 < 57.1579365) } END { if (!f) exit 1 }' "$tmp/t.txt"
ok $? "text: the paper walker's GSN (period, length, speed) is 57.157936: $(grep GSN "$tmp/t.txt")"
grep -q "fixed point:  phi1 = 0.2015446889" "$tmp/t.txt"; ok $? "text: at the fixed point"

"$run" gsn "$model" --indicators "period,phi1'" --format json >"$tmp/g.json" 2>"$tmp/err"
ok $? "gsn --format json exits 0"
for key in provenance fixed_point indicators gsn gsn_parts steps dS_dh dS_dhp de_dh de_dhp response; do
  grep -q "\"$key\": " "$tmp/g.json"; ok $? "JSON has key \"$key\""
done
grep -q '"indicators": \["period", "phi1'"'"'"\]' "$tmp/g.json"; ok $? "JSON names the indicators"
grep -q '"record": "mbd-run gsn record 2"' "$tmp/g.json" && grep -q '"indicators": "period,phi1'"'"'"' "$tmp/g.json"
ok $? "JSON carries the provenance record with the indicators"
[ "$(wc -l <"$tmp/g.json")" = 1 ]; ok $? "one JSON object on one line"

"$run" gsn "$model" --steps 40 --format csv --out "$tmp/r.csv" >"$tmp/out" 2>"$tmp/err"
ok $? "gsn --format csv --out exits 0"
head -1 "$tmp/r.csv" | grep -q '^step,period,length,speed,gsn_partial$'; ok $? "CSV header"
grep -q '^# mbd-run gsn record 2$' "$tmp/r.csv" && grep -q '^# steps=40$' "$tmp/r.csv" && grep -q '^# record_sha256=' "$tmp/r.csv"
ok $? "CSV carries the record"
[ "$(grep -c '^[0-9]' "$tmp/r.csv")" = 40 ]; ok $? "CSV: one row per step (40)"
(cd "$tmp" && "$run" rerun r.csv >"$tmp/rr" 2>&1)
ok $? "rerun reproduces the gsn CSV from its record: $(tail -1 "$tmp/rr")"
last=$(tail -1 "$tmp/r.csv" | awk -F, '{print $5}')
awk -v g="$last" 'BEGIN { exit !(g > 57.0 && g < 57.158) }'; ok $? "CSV: the partial GSN after 40 steps ($last) approaches the total"

"$run" gsn "$model" --survivable --step-tol 1e-5 >"$tmp/s.txt" 2>"$tmp/err"
ok $? "gsn --survivable exits 0"
grep -q "down: -0.0025" "$tmp/s.txt" && grep -q "up:   0.0020" "$tmp/s.txt"
ok $? "survivable: 2.5 mm down, 2.0 mm up: $(grep -E 'down:|up:' "$tmp/s.txt" | tr '\n' ' ')"

# the sweep along a parameter
"$run" gsn "$model" --param gamma --from 0.005 --to 0.02 --points 4 --survivable --format csv --out "$tmp/sw.csv" >/dev/null 2>"$tmp/err"
ok $? "gsn --param gamma --survivable --format csv exits 0"
head -1 "$tmp/sw.csv" | grep -q '^gamma,ok,gsn,max_abs_eigenvalue,step_down,step_up$'; ok $? "sweep CSV header"
grep -q '^# sweep.param=gamma$' "$tmp/sw.csv" && grep -q '^# sweep.points=4$' "$tmp/sw.csv"; ok $? "sweep CSV record"
grep '^0.01,1,' "$tmp/sw.csv" | awk -F, '{ exit !($3 > 57.15793 && $3 < 57.15794 && $5 > -0.00254 && $5 < -0.00253) }'
ok $? "the sweep's gamma = 0.01 row is the single run's GSN and step down: $(grep '^0.01,' "$tmp/sw.csv")"
awk -F, '/^[0-9]/ { n++; if (n > 1 && !($3 < g && $6 > u)) bad = 1; g = $3; u = $6 } END { exit bad || n != 4 }' "$tmp/sw.csv"
ok $? "a steeper slope: a lower GSN and a higher survivable step up"
"$run" gsn "$model" --param nosuch --from 0 --to 1 >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "no (free) parameter named 'nosuch'" "$tmp/err"; ok $? "gsn --param of no parameter is a usage error"
"$run" gsn "$model" --from 0 --to 1 >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "gsn --from without --param is a usage error"

# bad input
"$run" gsn "$model" --indicators period,bogus >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "unknown gait indicator 'bogus'" "$tmp/err"; ok $? "an unknown indicator is a usage error naming it: $(cat "$tmp/err")"
"$run" gsn "$model" --indicators "" >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "an empty indicator list is a usage error"
"$run" gsn "$model" --survivable --step-tol -1e-5 >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q -- "--step-tol -1e-5: expected a positive number" "$tmp/err"; ok $? "a negative tolerance is a usage error: $(cat "$tmp/err")"
"$run" gsn "$model" --survivable --return-tol 0 >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "a zero return tolerance is a usage error"
"$run" gsn "$model" --walk-steps 0 >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "--walk-steps 0 is a usage error"
"$run" gsn "$model" --format svg >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "gsn --format svg is a usage error"

# simulate --floor
"$run" simulate "$model" --steps 3 --floor 0.002,-0.001 --format json >"$tmp/f.json" 2>"$tmp/err"
ok $? "simulate --floor exits 0"
grep -q '"outcome": "completed"' "$tmp/f.json" && grep -q '"floor": "0.002,-0.001"' "$tmp/f.json"
ok $? "simulate --floor completes and records the floor"
"$run" simulate "$model" --steps 3 --format json >"$tmp/l.json" 2>"$tmp/err"
l0=$(sed 's/.*"steps": \[{"t": \([^,]*\),.*/\1/' "$tmp/l.json")
l1=$(sed 's/.*"steps": \[{"t": \([^,]*\),.*/\1/' "$tmp/f.json")
[ "$l0" != "$l1" ]; ok $? "a floor 2 mm higher changes the first heel strike ($l0 s level, $l1 s)"
"$run" simulate "$model" --steps 3 --floor 0.5 >"$tmp/u.txt" 2>"$tmp/err"
[ $? = 3 ] && grep -q "outcome: lost-contact" "$tmp/u.txt"
ok $? "a step up higher than the leg (0.5 m): the foot never lands, the outcome is named, exit 3: $(grep outcome "$tmp/u.txt")"
"$run" simulate "$model" --floor 0.1,x >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "not a finite number" "$tmp/err"; ok $? "a floor height that is not a number is a usage error"
"$run" simulate "$model" --floor >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "--floor without a value is a usage error"
echo "1..$n"
