#!/bin/sh
# tests/cli/sweep.sh — `mbd-run sweep`: the CSV contract, the thread count not
# changing a byte of the output, SIGINT (exit 130, the points done kept in
# --out) and --resume giving the uninterrupted output byte for byte, and the
# refusals of --resume.
run="$MBD_BUILDDIR/mbd-run/mbd-run"
# the SIGINT checks time the interpreted engine: no generated code
MBD_CODEGEN=off; export MBD_CODEGEN
model="$MBD_SRCDIR/models/simplest.xml"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
# the file without the notes of its record (time, command, output, threads,
# ranks, checksum: they decide no number); same A B: equal apart from them
nonotes() { grep -Ev '^# (features|codegen|time|command|model_file|output|threads|mpi_ranks|record_sha256)=' "$1"; }
same() { nonotes "$1" >"$tmp/.same1" && nonotes "$2" >"$tmp/.same2" && cmp -s "$tmp/.same1" "$tmp/.same2"; }
data() { grep -v '^#' "$1"; }   # the CSV without the run's record (the "# key=value" lines before the header)
sw() { "$run" sweep "$model" --param gamma --from 0.009 --to 0.02 --points 30 --method dopri "$@"; }

sw --threads 1 --out "$tmp/t1.csv" >"$tmp/t1.txt" 2>/dev/null
ok $? "a 30-point slope sweep of the simplest walker exits 0"
sw --threads 2 --out "$tmp/t2.csv" >"$tmp/t2.txt" 2>/dev/null
same "$tmp/t1.csv" "$tmp/t2.csv" && cmp -s "$tmp/t1.txt" "$tmp/t2.txt"
ok $? "1 and 2 threads write the same CSV and the same table byte for byte"
data "$tmp/t1.csv" | head -n 1 | grep -q "^gamma,ok,phi1,phi1',phi2',re1,im1,re2,im2,re3,im3,max_abs,stable,iterations,step_period,step_length,speed,branch$"
ok $? "CSV header: parameter, ok, the section variables, eigenvalues, max_abs, stable, iterations, period, length, speed, branch"
[ "$(grep -c ',period-1$' "$tmp/t1.csv")" = 30 ] && grep -q ',period-2$' "$tmp/t1.csv"
ok $? "30 period-1 rows, then the period-2 branch after the flip"
grep -q "bifurcation: flip at gamma = 0.0150882" "$tmp/t1.txt"; ok $? "the flip near gamma = 0.01509 is reported"
# a sweep that ends just past the flip (1.1e-4 beyond it): the period-2 branch
# is still found, started at a fixed amplitude along the eigenvector of -1 by
# the bordered corrector; Newton on S^2 at a guessed gamma fell back onto the
# period-one gait from every guess and found none after minutes
"$run" sweep "$model" --param gamma --from 0.0149 --to 0.0152 --points 2 >"$tmp/near.txt" 2>/dev/null &&
  grep -q "bifurcation: flip at gamma = 0.0150882" "$tmp/near.txt" &&
  awk '$NF == "period-2" && $1 > 0.015088 && $1 <= 0.0152 { k++ } END { exit !(k >= 1) }' "$tmp/near.txt"
ok $? "a sweep ending 1.1e-4 past the flip reports it and a period-2 point between them"

# SIGINT mid-sweep, then --resume: 40 slopes below the flip with RK4 at
# dt = 0.002, which takes one thread about 5 s here; the SIGINT after 0.5 s
# (the pair in progress is finished: at least 2 points are kept)
slow="--method rk4 --dt 0.002"
sw() { "$run" sweep "$model" --param gamma --from 0.009 --to 0.014 --points 40 "$@"; }
# shellcheck disable=SC2086
sw $slow --out "$tmp/full.csv" >"$tmp/full.txt" 2>/dev/null
ok $? "uninterrupted sweep (RK4, dt 0.002) exits 0"
# (mbd-run itself in the background, not a function: $! must be its pid)
# shellcheck disable=SC2086
"$run" sweep "$model" --param gamma --from 0.009 --to 0.014 --points 40 $slow --threads 1 \
  --out "$tmp/part.csv" >/dev/null 2>"$tmp/int.err" &
pid=$!
# SIGINT is ignored in a background job until mbd-run installs its handler:
# wait for that (Linux: bit 2 of SigCgt in /proc/PID/status; at most 30 s),
# then 0.5 s more
i=0
while [ -r "/proc/$pid/status" ] && [ $i -lt 600 ]; do
  case $(sed -n 's/^SigCgt:[[:space:]]*//p' "/proc/$pid/status" | tail -c 2) in
  2 | 3 | 6 | 7 | a | b | e | f) break ;;
  esac
  sleep 0.05
  i=$((i + 1))
done
sleep 0.5
kill -INT $pid
wait $pid
st=$?
[ $st = 130 ]; ok $? "SIGINT after 0.5 s: exit status 130 (got $st)"
grep -q "interrupted: [0-9]* of 40 points computed; rerun with --resume" "$tmp/int.err"
ok $? "and a message: $(head -c 120 "$tmp/int.err")"
k=$(($(data "$tmp/part.csv" | wc -l) - 1))
[ "$k" -ge 2 ] && [ "$k" -lt 40 ] && ! grep -q period-2 "$tmp/part.csv"
ok $? "the partial CSV keeps the $k points done (no period-2 branch yet)"
data "$tmp/full.csv" | head -n $((k + 1)) >"$tmp/full.k"
data "$tmp/part.csv" | cmp -s - "$tmp/full.k" && [ "$(nonotes "$tmp/full.csv" | grep '^#')" = "$(nonotes "$tmp/part.csv" | grep '^#')" ]
ok $? "the points done and the record equal the uninterrupted run's"
ls "$tmp" | grep -q '\.tmp\.' && bad=1 || bad=0; ok $bad "no temporary file is left after SIGINT"
# shellcheck disable=SC2086
sw $slow --out "$tmp/part.csv" --resume >"$tmp/res.txt" 2>"$tmp/res.err"
ok $? "--resume exits 0"
grep -q "resuming .*part.csv: $k of 40 points kept" "$tmp/res.err"; ok $? "--resume reports the points kept: $(cat "$tmp/res.err")"
same "$tmp/full.csv" "$tmp/part.csv" && cmp -s "$tmp/full.txt" "$tmp/res.txt"
ok $? "interrupted + --resume equals the uninterrupted CSV and table byte for byte"

# refusals
cp "$tmp/t1.csv" "$tmp/keep.csv"
"$run" sweep "$model" --param gamma --from 0.009 --to 0.015 --points 30 --out "$tmp/t1.csv" --resume >/dev/null 2>"$tmp/err"
[ $? = 1 ] && grep -q "not the same sweep: to = 0.02 in the file, 0.015 in this run" "$tmp/err" && cmp -s "$tmp/t1.csv" "$tmp/keep.csv"
ok $? "--resume refuses a file of another grid, naming it, and leaves it alone"
"$run" sweep "$model" --param beta --from 0.009 --to 0.02 --points 30 --out "$tmp/t1.csv" --resume >/dev/null 2>"$tmp/err"
[ $? = 1 ] && grep -q "not the same sweep: param = gamma in the file, beta in this run" "$tmp/err"
ok $? "--resume refuses a sweep of another parameter"
sw --resume >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "with --out FILE" "$tmp/err"; ok $? "--resume needs --out"
sw --arclength --resume --out "$tmp/x.csv" >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "--resume is refused with --arclength"
sw --threads 0 >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "threads" "$tmp/err"; ok $? "--threads 0 is refused"
echo "1..$n"
