#!/bin/sh
# tests/cli/mfpt.sh — mbd-run mfpt (issue 18): the mean first-passage time on
# stochastic terrain.  On the rimless wheel the Monte Carlo estimate and the
# Markov chain agree within three standard errors at two sigmas; the Monte
# Carlo result is the same bytes with 1 and 2 threads (and the chain's
# too, with its fall-boundary maps on the compass walker); the chain's
# --boundary, --outside and --interp recorded and bad values refused;
# censored walks are reported as such; the compass walker's Monte
# Carlo value and the chain's on a small mesh (one along the principal axes
# under-estimates it more: doc/tutorial.md); the JSON and CSV outputs with their record, rerun,
# the plot; and the bad input: a negative sigma, a malformed list, sigma 0
# for the chain, unknown methods, sizes out of range.
run="$MBD_BUILDDIR/mbd-run/mbd-run"
rimless="$MBD_SRCDIR/models/rimless.xml"
compass="$MBD_SRCDIR/models/compass.xml"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
data() { grep -v '^#' "$1"; }

# the rimless wheel: both methods at two sigmas, the CSV
"$run" mfpt "$rimless" --sigma 0.02,0.04 --walkers 400 --pilot 100 --cells 30 --heights 10 --threads 2 \
  --format csv --out "$tmp/r.csv" >"$tmp/out" 2>"$tmp/err"
ok $? "mfpt rimless --sigma 0.02,0.04 --format csv exits 0: $(head -c 200 "$tmp/err")"
head -1 "$tmp/r.csv" | grep -q '^sigma,mc_mfpt,mc_stderr,mc_lower_bound,mc_walkers,mc_fallen,mc_censored,markov_mfpt,markov_mfpt_stationary,markov_lambda1,markov_leave_rate,markov_states$'
ok $? "CSV header"
grep -q '^# mbd-run mfpt record 2$' "$tmp/r.csv" && grep -q '^# sigma=0.02,0.04$' "$tmp/r.csv" &&
  grep -q '^# mc.walkers=400$' "$tmp/r.csv" && grep -q '^# markov.cells=30$' "$tmp/r.csv" &&
  grep -q '^# maps.method=dopri5$' "$tmp/r.csv" && grep -q '^# record_sha256=' "$tmp/r.csv"
ok $? "CSV carries the record (sigma, walkers, mesh, the maps' integrator)"
[ "$(data "$tmp/r.csv" | wc -l)" = 3 ]; ok $? "CSV: a header and one row per sigma"
for s in 0.02 0.04; do
  row=$(grep "^$s," "$tmp/r.csv")
  echo "$row" | awk -F, '{ d = $8 - $2; if (d < 0) d = -d; exit !($2 > 3 && $3 > 0 && $7 == 0 && $6 == 400 && d < 3 * $3) }'
  ok $? "sigma = $s: Monte Carlo and Markov chain agree within 3 standard errors: $row"
done
awk -F, '/^0.02,/ { a = $2 } /^0.04,/ { b = $2 } END { exit !(a > b) }' "$tmp/r.csv"
ok $? "rougher ground, fewer steps"
(cd "$tmp" && "$run" rerun r.csv >"$tmp/rr" 2>&1)
ok $? "rerun reproduces the mfpt CSV from its record: $(tail -1 "$tmp/rr")"

# the same walks whatever the thread count
for t in 1 2; do
  "$run" mfpt "$rimless" --sigma 0.03 --walkers 150 --pilot 40 --cells 12 --heights 6 --threads $t \
    --format csv --out "$tmp/t$t.csv" >/dev/null 2>"$tmp/err$t"
done
[ -s "$tmp/t1.csv" ] && data "$tmp/t1.csv" >"$tmp/d1" && data "$tmp/t2.csv" >"$tmp/d2" && cmp -s "$tmp/d1" "$tmp/d2"
ok $? "1 and 2 threads: the same numbers, byte for byte: $(tail -1 "$tmp/d1")"
grep -q '^# threads=1$' "$tmp/t1.csv" && grep -q '^# threads=2$' "$tmp/t2.csv"; ok $? "the record says the thread count"
"$run" mfpt "$rimless" --sigma 0.03 --walkers 150 --method mc --seed 7 --format csv --out "$tmp/s7.csv" >/dev/null 2>&1
[ "$(data "$tmp/s7.csv" | tail -1 | cut -d, -f2)" != "$(tail -1 "$tmp/d1" | cut -d, -f2)" ]
ok $? "another --seed, other walks"

# censored walks: at most 3 steps each
"$run" mfpt "$rimless" --sigma 0.03 --walkers 200 --max-steps 3 --method mc >"$tmp/c.txt" 2>"$tmp/err"
ok $? "mfpt --max-steps 3 exits 0"
grep -q "geometric tail: [0-9]* of 200 walkers still walking after 3 steps; plain mean [0-9.]*, a lower bound" "$tmp/c.txt"
ok $? "censored walks: the geometric estimate and the plain mean as a lower bound: $(grep Monte "$tmp/c.txt")"

# JSON, and the plot on a log scale
"$run" mfpt "$rimless" --sigma 0.02:0.04:3 --walkers 100 --pilot 40 --cells 12 --heights 6 --format json \
  --plot "$tmp/m.svg" >"$tmp/m.json" 2>"$tmp/err"
ok $? "mfpt --sigma FROM:TO:N --format json --plot exits 0"
for key in provenance model fixed_point results monte_carlo markov mfpt stderr lower_bound lambda1 mfpt_stationary leave_rate mesh axes vertices; do
  grep -q "\"$key\": " "$tmp/m.json"; ok $? "JSON has key \"$key\""
done
[ "$(grep -o '{"sigma": ' "$tmp/m.json" | wc -l)" = 3 ] &&
  grep -o '{"sigma": [0-9.e-]*' "$tmp/m.json" | sed -n 2p | awk '{ d = $2 - 0.03; exit !(d < 1e-15 && d > -1e-15) }'
ok $? "FROM:TO:N: three sigmas, evenly spaced"
[ "$(wc -l <"$tmp/m.json")" = 1 ]; ok $? "one JSON object on one line"
grep -q 'mbd-run-record' "$tmp/m.svg" && grep -q 'MFPT \[steps\] (log scale)' "$tmp/m.svg"
ok $? "the plot: an SVG with its record and the log-scale axis"

# the compass walker (the paper's): Monte Carlo, and the chain on a small mesh
"$run" mfpt "$compass" --sigma 0.002 --walkers 200 --pilot 60 --cells 6 --heights 4 --threads 2 --format csv \
  --out "$tmp/cw.csv" >/dev/null 2>"$tmp/err"
ok $? "mfpt compass --sigma 0.002 exits 0: $(head -c 200 "$tmp/err")"
row=$(data "$tmp/cw.csv" | tail -1)
echo "$row" | awk -F, '{ exit !($2 > 4.6 && $2 < 6.2 && $3 > 0.1 && $3 < 0.4) }'
ok $? "compass, sigma = 2 mm: Monte Carlo 5.4 +- 0.4 steps (1000 walkers: 5.40 +- 0.09): $row"
echo "$row" | awk -F, '{ d = $8 - $2; if (d < 0) d = -d; exit !(d < 3 * $3) }'
ok $? "compass: the chain on 6^3 vertices (along the section variables, by the quantiles) within 3 standard errors: $row"

# a sigma far beyond what the gait takes: every walker falls at once; the
# chain's pilot visits nothing and its mesh is a tiny box at v*
"$run" mfpt "$compass" --sigma 5 --walkers 5 --pilot 5 --cells 3 --heights 2 --format csv --out "$tmp/big.csv" >/dev/null 2>"$tmp/err"
ok $? "sigma 5 m exits 0: $(head -c 200 "$tmp/err")"
data "$tmp/big.csv" | tail -1 | awk -F, '{ exit !($2 == 1 && $8 == 1 && $10 == 0) }'
ok $? "sigma 5 m: both methods say the first step falls (MFPT 1, lambda1 0): $(data "$tmp/big.csv" | tail -1)"

# the first steps from v* exact: the same chain, more maps from v*
"$run" mfpt "$rimless" --sigma 0.03 --method markov --pilot 40 --cells 12 --heights 6 --exact-steps 3 --format csv \
  --out "$tmp/e3.csv" >/dev/null 2>"$tmp/err"
ok $? "--exact-steps 3 exits 0"
grep -q '^# markov.exact_steps=3$' "$tmp/e3.csv" &&
  [ "$(data "$tmp/e3.csv" | tail -1 | cut -d, -f10)" = "$(tail -1 "$tmp/d1" | cut -d, -f10)" ] &&
  data "$tmp/e3.csv" | tail -1 | awk -F, -v t="$(tail -1 "$tmp/d1" | cut -d, -f8)" '{ d = $8 - t; if (d < 0) d = -d; exit !(d < 0.3) }'
ok $? "--exact-steps 3: recorded, lambda1 unchanged, the MFPT from v* near the one-step value: $(data "$tmp/e3.csv" | tail -1)"
"$run" mfpt "$rimless" --sigma 0.03 --exact-steps 0 >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "--exact-steps 0 is a usage error"
"$run" mfpt "$rimless" --sigma 0.03 --heights 100 --exact-steps 4 >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "more than 1e7 maps" "$tmp/err"; ok $? "100 heights, 4 exact steps: refused: $(cat "$tmp/err")"

# the chain's discretisation: the fall boundary by one more map (default)
# or spread over the cell; points outside the mesh clamped (default) or
# leaving it; multilinear (default) or simplex weights
"$run" mfpt "$compass" --sigma 0.002 --method markov --pilot 60 --cells 5 --heights 3 >"$tmp/bm.txt" 2>"$tmp/err"
ok $? "compass, the default chain (--boundary map --outside clamp) exits 0: $(head -c 200 "$tmp/err")"
grep -q "maps ([0-9][0-9]* at the fall boundary); per step [0-9.e-]* fall$" "$tmp/bm.txt"
ok $? "the text says the boundary's maps and no exits from the mesh: $(grep vertices "$tmp/bm.txt")"
for t in 1 2; do
  "$run" mfpt "$compass" --sigma 0.002 --method markov --pilot 60 --cells 5 --heights 3 --threads $t --format json \
    --out "$tmp/bt$t.json" >/dev/null 2>&1
  sed '/"threads"/d' "$tmp/bt$t.json" | tr ',' '\n' | grep -v '"threads\|"command\|"output\|"date' >"$tmp/bt$t"
done
grep -q '"boundary_maps": [1-9]' "$tmp/bt1.json" && cmp -s "$tmp/bt1" "$tmp/bt2"
ok $? "compass, --boundary map: the JSON results the same bytes with 1 and 2 threads"
"$run" mfpt "$compass" --sigma 0.002 --method markov --pilot 60 --cells 5 --heights 3 --boundary spread \
  --outside leave --interp simplex --format csv --out "$tmp/bs.csv" >/dev/null 2>"$tmp/err"
ok $? "--boundary spread --outside leave --interp simplex exits 0: $(head -c 200 "$tmp/err")"
grep -q '^# markov.boundary=spread$' "$tmp/bs.csv" && grep -q '^# markov.outside=leave$' "$tmp/bs.csv" &&
  grep -q '^# markov.interp=simplex$' "$tmp/bs.csv"
ok $? "the record says the chain's boundary, outside and interp"
"$run" mfpt "$compass" --sigma 0.002 --method markov --pilot 60 --cells 5 --heights 3 --format csv \
  --out "$tmp/bd.csv" >/dev/null 2>"$tmp/err"
grep -q '^# markov.boundary=map$' "$tmp/bd.csv" && grep -q '^# markov.outside=clamp$' "$tmp/bd.csv" &&
  grep -q '^# markov.interp=multilinear$' "$tmp/bd.csv" &&
  [ "$(data "$tmp/bd.csv" | tail -1 | cut -d, -f8)" != "$(data "$tmp/bs.csv" | tail -1 | cut -d, -f8)" ]
ok $? "the defaults recorded (map, clamp, multilinear) and another chain than spread/leave/simplex: $(data "$tmp/bd.csv" | tail -1 | cut -d, -f8,9) vs $(data "$tmp/bs.csv" | tail -1 | cut -d, -f8,9)"
"$run" mfpt "$rimless" --sigma 0.01 --boundary exact >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "expected map or spread" "$tmp/err"; ok $? "an unknown --boundary is a usage error: $(cat "$tmp/err")"
"$run" mfpt "$rimless" --sigma 0.01 --interp cubic >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "expected multilinear or simplex" "$tmp/err"; ok $? "an unknown --interp is a usage error"
"$run" mfpt "$rimless" --sigma 0.01 --outside wrap >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "expected clamp or leave" "$tmp/err"; ok $? "an unknown --outside is a usage error"

# bad input
"$run" mfpt "$rimless" --sigma -0.01 >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "must be >= 0 (-0.01 is negative)" "$tmp/err"; ok $? "a negative sigma is a usage error: $(cat "$tmp/err")"
"$run" mfpt "$rimless" --sigma 0.01,-0.02 >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "negative" "$tmp/err"; ok $? "a negative sigma in a list is a usage error"
"$run" mfpt "$rimless" --sigma 0.01,abc >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "finite numbers" "$tmp/err"; ok $? "a sigma that is not a number: $(cat "$tmp/err")"
"$run" mfpt "$rimless" --sigma 0.01:0.02 >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "FROM:TO without N is a usage error"
"$run" mfpt "$rimless" --sigma nan >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "sigma nan is a usage error"
"$run" mfpt "$rimless" >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q -- "--sigma S" "$tmp/err"; ok $? "no --sigma: a usage error saying so"
"$run" mfpt "$rimless" --sigma 0 >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "needs sigma > 0" "$tmp/err"; ok $? "sigma 0 for the chain is a usage error: $(cat "$tmp/err")"
"$run" mfpt "$rimless" --sigma 0 --method mc --walkers 3 --max-steps 20 >"$tmp/z.txt" 2>"$tmp/err"
ok $? "sigma 0 for Monte Carlo: the level floor"
grep -q "MFPT > 20 steps (no walker of 3 fell)" "$tmp/z.txt"; ok $? "no walker falls on the level floor: $(grep Monte "$tmp/z.txt")"
"$run" mfpt "$rimless" --sigma 0.01 --method euler >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "expected mc, markov or both" "$tmp/err"; ok $? "an unknown method is a usage error"
"$run" mfpt "$rimless" --sigma 0.01 --walkers 0 >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "--walkers 0 is a usage error"
"$run" mfpt "$rimless" --sigma 0.01 --cells 1 >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "--cells 1 is a usage error"
"$run" mfpt "$rimless" --sigma 0.01 --heights 0 >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "--heights 0 is a usage error"
"$run" mfpt "$rimless" --sigma 0.01 --mesh round >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "an unknown mesh is a usage error"
"$run" mfpt "$rimless" --sigma 0.01 --plot "$tmp/m.txt" >/dev/null 2>"$tmp/err"
[ $? = 2 ] && [ ! -e "$tmp/m.txt" ]; ok $? "a plot that is no svg/png/pdf is a usage error, nothing written"
"$run" mfpt "$rimless" --sigma 0.01 --format svg >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "mfpt --format svg is a usage error"
"$run" mfpt "$rimless" --sigma 0.01 --integrator euler >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "an unknown integrator is a usage error"
"$run" mfpt "$compass" --sigma 0.01 --cells 256 --heights 1000 >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "too large a chain" "$tmp/err"; ok $? "a chain too large is refused before any work"
echo "1..$n"
