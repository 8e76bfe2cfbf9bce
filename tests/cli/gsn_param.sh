#!/bin/sh
# tests/cli/gsn_param.sh — mbd-run gsn along a parameter (issue 18 items 3
# and 6): the first value is the single run at that value, the rows do not
# depend on --threads, the hip-spring walker at k = 0 is the paper's walker,
# the rimless wheel's eigenvalue is cos^2(2 pi / 8) = 1/2 at every slope,
# --plot, rerun; the bad input: an unknown parameter, an empty range, an
# unknown indicator, --threads and --plot out of place.  SIGINT mid-study:
# exit 130, a CSV --out file with the values done (the rest not-computed),
# no other output, no temporary file; --resume completes it to the
# uninterrupted file byte for byte (the record's notes aside), keeps the
# values it has, and refuses a file of another study naming what differs.
run="$MBD_BUILDDIR/mbd-run/mbd-run"
compass="$MBD_SRCDIR/models/compass.xml"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
rows() { grep -v '^#' "$1"; }
# the value of "key": in the JSON file $2 (the first one: top level before "provenance" keys of the same name)
jnum() { sed 's/.*"'"$1"'": \([^,}]*\).*/\1/' "$2"; }

# ---- the paper's walker along the slope ----
sweep="--param gamma --from 0.0075 --to 0.0125 --points 3 --survivable --format csv"
"$run" gsn "$compass" $sweep --threads 1 --out "$tmp/t1.csv" >/dev/null 2>"$tmp/err"
ok $? "gsn --param gamma --survivable --threads 1 exits 0"
"$run" gsn "$compass" $sweep --threads 2 --out "$tmp/t2.csv" --plot "$tmp/g.svg" >"$tmp/out" 2>"$tmp/err"
ok $? "... --threads 2 --plot exits 0"
[ "$(rows "$tmp/t1.csv" | wc -l)" = 4 ] && rows "$tmp/t1.csv" >"$tmp/r1" && rows "$tmp/t2.csv" >"$tmp/r2" && cmp -s "$tmp/r1" "$tmp/r2"
ok $? "the rows (header and 3 values) are the same on 1 and on 2 threads"
grep -q '^# threads=2$' "$tmp/t2.csv" && grep -q '^# threads=1$' "$tmp/t1.csv"; ok $? "the record notes the thread count"
awk -F, 'NR > 1 { if ($2 != 1 || !($5 < 0) || !($6 > 0)) bad = 1 } END { exit bad }' "$tmp/r1"
ok $? "every value has a gait, a step down below 0 and a step up above"

"$run" gsn "$compass" --set gamma=0.0075 --survivable --format json >"$tmp/one.json" 2>"$tmp/err"
ok $? "the single run at gamma = 0.0075 exits 0"
first=$(sed -n 2p "$tmp/r1")
g1=$(jnum gsn "$tmp/one.json"); l1=$(jnum max_abs_eigenvalue "$tmp/one.json")
d1=$(sed 's/.*"step_down": {"survived": \([^,]*\),.*/\1/' "$tmp/one.json")
u1=$(sed 's/.*"step_up": {"survived": \([^,]*\),.*/\1/' "$tmp/one.json")
[ "$first" = "0.0074999999999999997,1,$g1,$l1,$d1,$u1" ]
ok $? "the first value's row is the single run's GSN, max |lambda| and steps, to the last digit: $first vs $g1,$l1,$d1,$u1"
# (57.15793590 reduced, 57.15793603 full: either rounds to 57.157936)
grep '^0.01,' "$tmp/r1" | awk -F, '{ exit !($3 > 57.1579355 && $3 < 57.1579365) }'
ok $? "the row at gamma = 0.01 has the paper walker's GSN 57.157936"
awk -F, 'NR > 1 { if (NR > 2 && !($3 < g && $5 < d && $6 > u)) bad = 1; g = $3; d = $5; u = $6 } END { exit bad }' "$tmp/r1"
ok $? "steeper: a lower GSN, a deeper step down and a higher step up survived"

grep -qx "plot written to $tmp/g.svg" "$tmp/out"; ok $? "--plot says where it wrote"
grep -q '<desc>compass-round-feet: Gait Sensitivity Norm along gamma; x: gamma; y: GSN; largest survivable floor step; x: gamma; y: step height \[mm\]; legend: step down, step up<' "$tmp/g.svg"
ok $? "the plot: the GSN and the steps down and up against gamma"
grep -q '<metadata id="mbd-run-record">' "$tmp/g.svg"; ok $? "the plot carries the record"
(cd "$tmp" && "$run" rerun t2.csv >"$tmp/rr" 2>&1)
ok $? "rerun reproduces the parameter study on 2 threads: $(tail -1 "$tmp/rr")"

"$run" gsn "$compass" --param gamma --from 0.0075 --to 0.0125 --points 3 --threads 2 --format json >"$tmp/s.json" 2>"$tmp/err"
ok $? "gsn --param --format json exits 0"
grep -q '"sweep": \[{"param": 0.0074999999999999997, "ok": true, "fixed_point": \[0\.[0-9]' "$tmp/s.json" && [ "$(grep -o '"gsn": ' "$tmp/s.json" | wc -l)" = 3 ]
ok $? "JSON: one object per value with its fixed point and GSN"

# ---- the hip-spring walker: from k = 1 down to 0, the paper's walker ----
hip="$MBD_SRCDIR/models/hipspring.xml"
"$run" gsn "$hip" --param k --from 1 --to 0 --points 6 --format csv --threads 2 >"$tmp/h.csv" 2>"$tmp/err"
ok $? "gsn of the hip-spring walker along k exits 0"
rows "$tmp/h.csv" | awk -F, 'NR > 1 && $2 != 1 { bad = 1 } NR == 6 { a = ($3 > 53.18663 && $3 < 53.18664) } NR == 7 { b = ($1 == 0 && $3 > 57.1579355 && $3 < 57.1579365) } END { exit bad || !(a && b) }'
ok $? "every k has its gait (the secant keeps Newton on it); k = 0.2: the model's GSN 53.18663; k = 0: the paper walker's 57.157936: $(rows "$tmp/h.csv" | awk -F, 'NR > 1 { printf "%s:%s ", $1, $3 }')"
"$run" gsn "$hip" --param k --from 0 --to 0.2 --points 2 >"$tmp/h0.txt" 2>"$tmp/err"
ok $? "started at k = 0 from the model's state (the fixed point at k = 0.2), the sweep still exits 0"
grep -Eq '^ +0   no GSN: gsn: the sum is not finite \(spectral radius 2\.0999' "$tmp/h0.txt"
ok $? "... Newton finds an unstable gait at k = 0, reported as 'no GSN' with its spectral radius: $(grep 'no GSN' "$tmp/h0.txt")"

# ---- the rimless wheel: one section variable ----
rim="$MBD_SRCDIR/models/rimless.xml"
"$run" gsn "$rim" --param gamma --from 0.08 --to 0.12 --points 3 --survivable --format csv >"$tmp/w.csv" 2>"$tmp/err"
ok $? "gsn of the rimless wheel along gamma exits 0"
rows "$tmp/w.csv" | awk -F, 'NR > 1 { k++; if ($2 != 1 || !($4 > 0.5 - 1e-8 && $4 < 0.5 + 1e-8)) bad = 1 } END { exit bad || k != 3 }'
ok $? "the rimless wheel's eigenvalue is cos^2(2 pi / 8) = 1/2 at every slope (to 1e-8: RK4 at dt = 1e-3)"
rows "$tmp/w.csv" | awk -F, 'NR > 2 { if (!($3 < g && $6 > u)) bad = 1 } NR > 1 { g = $3; u = $6 } END { exit bad }'
ok $? "steeper: a lower GSN and a higher step up: $(rows "$tmp/w.csv" | awk -F, 'NR > 1 { printf "%s:%s,%s ", $1, $3, $6 }')"

# ---- bad input ----
"$run" gsn "$compass" --param nosuch --from 0 --to 1 --out "$tmp/bad.csv" --format csv >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "no (free) parameter named 'nosuch'" "$tmp/err" && [ ! -e "$tmp/bad.csv" ]
ok $? "an unknown parameter is a usage error naming it, nothing written: $(cat "$tmp/err")"
"$run" gsn "$compass" --param gamma --from 0.01 --to 0.01 --points 3 >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "the same value (0.01): an empty range for 3 points" "$tmp/err"
ok $? "an empty range is a usage error: $(cat "$tmp/err")"
"$run" gsn "$compass" --param gamma --from 0.01 --to 0.01 --points 1 --format csv >"$tmp/p1.csv" 2>"$tmp/err"
[ $? = 0 ] && [ "$(rows "$tmp/p1.csv" | wc -l)" = 2 ]; ok $? "... but one point at --from = --to is one value"
"$run" gsn "$compass" --param gamma --from 0.005 --to 0.01 --indicators period,nosuch >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "unknown gait indicator 'nosuch'" "$tmp/err"
ok $? "an unknown indicator in a parameter study is a usage error naming it"
"$run" gsn "$compass" --param gamma --from 0.005 --to 0.01 --threads 0 >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q -- "--threads 0: expected an integer in \[1, 1024\]" "$tmp/err"; ok $? "--threads 0 is a usage error"
"$run" gsn "$compass" --threads 2 >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q -- "--threads is for a parameter study" "$tmp/err"; ok $? "--threads without --param is a usage error"
"$run" gsn "$compass" --plot "$tmp/p.svg" >/dev/null 2>"$tmp/err"
[ $? = 2 ] && [ ! -e "$tmp/p.svg" ]; ok $? "--plot without --param is a usage error"
"$run" gsn "$compass" --param gamma --from 0.005 --to 0.01 --plot "$tmp/p.txt" >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "must end in .svg, .png or .pdf" "$tmp/err" && [ ! -e "$tmp/p.txt" ]
ok $? "a plot file that is not .svg, .png or .pdf is a usage error"
"$run" gsn "$compass" --param gamma --from 0.2 --to 0.3 --points 2 --plot "$tmp/none.svg" >"$tmp/none.txt" 2>"$tmp/err"
[ $? = 1 ] && grep -q "no value of the parameter has a gait with a GSN" "$tmp/err" && [ "$(grep -c 'no gait:' "$tmp/none.txt")" = 2 ]
ok $? "no gait at any value: exit 1, each value says why"

# ---- SIGINT and --resume ----
# the file without the notes of its record (time, command, output, threads,
# ranks, checksum: they decide no number); same A B: equal apart from them
nonotes() { grep -Ev '^# (features|time|command|model_file|output|threads|mpi_ranks|record_sha256)=' "$1"; }
same() { nonotes "$1" >"$tmp/.same1" && nonotes "$2" >"$tmp/.same2" && cmp -s "$tmp/.same1" "$tmp/.same2"; }
# the interpreted engine, RK4 at dt = 4e-4: 6 values, about 0.4 s a task
MBD_CODEGEN=off; export MBD_CODEGEN
study="--param gamma --from 0.0075 --to 0.0125 --points 6 --survivable --method rk4 --dt 4e-4"
# ticks PID: its user + system clock ticks so far (/proc/PID/stat fields
# 14 and 15; empty once it is gone or a zombie)
ticks() { awk '$3 != "Z" { print $14 + $15 }' "/proc/$1/stat" 2>/dev/null; }
# the uninterrupted run on one thread, its work sampled to the end: T ticks
# (whatever the machine's speed, load or sanitizers, T / 2 is half the work)
# shellcheck disable=SC2086
"$run" gsn "$compass" $study --threads 1 --format csv --out "$tmp/full.csv" >/dev/null 2>"$tmp/err" &
pid=$!
T=0
while t=$(ticks $pid) && [ -n "$t" ]; do T=$t; sleep 0.05; done
wait $pid
ok $? "the uninterrupted study (6 values, RK4) exits 0 ($T clock ticks of work)"
# wait_handler PID: until mbd-run catches SIGINT (Linux: bit 2 of SigCgt in
# /proc/PID/status; a background job ignores SIGINT until then; at most 30 s)
wait_handler() {
  i=0
  while [ -r "/proc/$1/status" ] && [ $i -lt 600 ]; do
    case $(sed -n 's/^SigCgt:[[:space:]]*//p' "/proc/$1/status" | tail -c 2) in
    2 | 3 | 6 | 7 | a | b | e | f) return ;;
    esac
    sleep 0.05
    i=$((i + 1))
  done
}
# wait_cpu PID TICKS: until the process has done TICKS clock ticks of work
# (at most 2 minutes)
wait_cpu() {
  i=0
  while t=$(ticks "$1") && [ -n "$t" ] && [ "$t" -lt "$2" ] && [ $i -lt 2400 ]; do
    sleep 0.05
    i=$((i + 1))
  done
}
# (mbd-run itself in the background, not a function: $! must be its pid);
# SIGINT after half the work: about 3 of the 6 values are done
# shellcheck disable=SC2086
"$run" gsn "$compass" $study --threads 1 --format csv --out "$tmp/part.csv" >"$tmp/int.out" 2>"$tmp/int.err" &
pid=$!
wait_handler $pid
wait_cpu $pid $((T / 2))
kill -INT $pid
wait $pid
st=$?
[ $st = 130 ] && grep -q "interrupted: [0-9] of 6 values computed, written to $tmp/part.csv; rerun with --resume" "$tmp/int.err"
ok $? "SIGINT mid-study: exit 130 ($st) and a message: $(head -c 160 "$tmp/int.err")"
nc=$(grep -c ',not-computed,,,,$' "$tmp/part.csv")
[ "$(grep -vc '^#' "$tmp/part.csv")" = 7 ] && [ "$nc" -ge 1 ] && [ "$nc" -le 5 ] && [ ! -s "$tmp/int.out" ]
ok $? "the partial CSV has all 6 values, $nc of them not-computed; nothing printed"
awk -F, 'NR == FNR { a[FNR] = $0; next } !/^#/ && $2 != "not-computed" && a[FNR] != $0 { bad = 1 } END { exit bad }' \
  "$tmp/full.csv" "$tmp/part.csv" && [ "$(nonotes "$tmp/full.csv" | grep '^#')" = "$(nonotes "$tmp/part.csv" | grep '^#')" ]
ok $? "the values done are the uninterrupted run's, the same record"
ls "$tmp" | grep -q '\.tmp' && bad=1 || bad=0; ok $bad "no temporary file is left"
# shellcheck disable=SC2086
"$run" gsn "$compass" $study --format csv --out "$tmp/part.csv" --resume >/dev/null 2>"$tmp/err"
ok $? "--resume of the interrupted study exits 0: $(cat "$tmp/err")"
grep -q "resuming $tmp/part.csv: $((6 - nc)) of 6 values kept" "$tmp/err" && same "$tmp/full.csv" "$tmp/part.csv"
ok $? "interrupted + --resume equals the uninterrupted file byte for byte (but for the record's notes)"
# shellcheck disable=SC2086
"$run" gsn "$compass" $study --format json --out "$tmp/int.json" >"$tmp/int.out" 2>"$tmp/int.err" &
pid=$!
wait_handler $pid
wait_cpu $pid $((T / 3))
kill -INT $pid
wait $pid
st=$?
[ $st = 130 ] && grep -q "interrupted: nothing written" "$tmp/int.err" && [ ! -e "$tmp/int.json" ] && [ ! -s "$tmp/int.out" ]
ok $? "SIGINT of a JSON study: exit 130 ($st), nothing written: $(head -c 120 "$tmp/int.err")"
ls "$tmp" | grep -q '\.tmp' && bad=1 || bad=0; ok $bad "... and no temporary file"
# one value (no --param): SIGINT as soon as it is caught; the value is
# finished (its phases are not cut), then nothing is written, exit 130
"$run" gsn "$compass" --survivable --method rk4 --dt 4e-4 --format csv --out "$tmp/one.csv" >"$tmp/int.out" 2>"$tmp/int.err" &
pid=$!
wait_handler $pid
kill -INT $pid
wait $pid
st=$?
[ $st = 130 ] && grep -q "gsn: interrupted: nothing written" "$tmp/int.err" && [ ! -e "$tmp/one.csv" ] && [ ! -s "$tmp/int.out" ]
ok $? "SIGINT of a single gsn: exit 130 ($st), nothing written: $(head -c 120 "$tmp/int.err")"

# a partial file made by hand: values 2 to 5 not computed, value 1's GSN
# changed (the rows are not in the record's checksum): --resume keeps 0 and
# 1 as they are (it does not compute them again) and computes 2 to 5
awk -F, 'BEGIN { OFS = "," } /^#/ || $1 == "gamma" { print; next } { k++ } k == 2 { $3 = 1234.5 } k > 2 { $2 = "not-computed"; $3 = $4 = $5 = $6 = "" } { print }' \
  "$tmp/full.csv" >"$tmp/hand.csv"
# shellcheck disable=SC2086
"$run" gsn "$compass" $study --format csv --out "$tmp/hand.csv" --resume >/dev/null 2>"$tmp/err"
ok $? "--resume of a file with 2 of 6 values exits 0"
sed 's/^\(0.0085000000000000006,1,\)1234.5,/\1/' "$tmp/hand.csv" >"$tmp/hand2.csv"
grep -q '^0.0085000000000000006,1,1234.5,' "$tmp/hand.csv" && grep -q "2 of 6 values kept" "$tmp/err" &&
  [ "$(grep -vc '^#' "$tmp/hand.csv")" = 7 ] && ! grep -q not-computed "$tmp/hand.csv"
ok $? "the values kept are not computed again (value 1 keeps the GSN 1234.5 of the file)"
sed 's/,1234.5,/,'"$(awk -F, '!/^#/ && ++k == 3 { print $3 }' "$tmp/full.csv")"',/' "$tmp/hand.csv" >"$tmp/hand3.csv"
same "$tmp/full.csv" "$tmp/hand3.csv"; ok $? "... and the values computed are the uninterrupted run's"

# refused: DESCRIPTION PATTERN FILE ARGS...: exit 1 or 2, the message, the file left alone
refused() {
  what=$1 pat=$2 file=$3
  shift 3
  cp "$file" "$tmp/before"
  "$run" gsn "$@" >/dev/null 2>"$tmp/err"
  rc=$?
  [ $rc = 1 ] && grep -q -- "$pat" "$tmp/err" && cmp -s "$file" "$tmp/before"
  ok $? "$what: refused, the file left alone (exit $rc: $(head -c 200 "$tmp/err"))"
}
awk -F, 'BEGIN { OFS = "," } /^#/ || $1 == "gamma" { print; next } { k++ } k > 3 { $2 = "not-computed"; $3 = $4 = $5 = $6 = "" } { print }' \
  "$tmp/full.csv" >"$tmp/p.csv"
# shellcheck disable=SC2086
refused "--resume with --points 7" "not the same gsn: sweep.points = 6 in the file, 7 in this run" "$tmp/p.csv" \
  "$compass" $study --points 7 --format csv --out "$tmp/p.csv" --resume
# shellcheck disable=SC2086
refused "--resume with --to 0.013" "sweep.to = 0.0125 in the file, 0.013 in this run" "$tmp/p.csv" \
  "$compass" $study --to 0.013 --format csv --out "$tmp/p.csv" --resume
# shellcheck disable=SC2086
refused "--resume with --indicators period" "indicators = period,length,speed in the file, period in this run" \
  "$tmp/p.csv" "$compass" $study --indicators period --format csv --out "$tmp/p.csv" --resume
# shellcheck disable=SC2086
refused "--resume with --step-tol 1e-4" "survivable.step_tol = 1e-05 in the file, 0.0001 in this run" "$tmp/p.csv" \
  "$compass" $study --step-tol 1e-4 --format csv --out "$tmp/p.csv" --resume
refused "--resume without --survivable" "the file's record has survivable" "$tmp/p.csv" \
  "$compass" --param gamma --from 0.0075 --to 0.0125 --points 6 --method rk4 --dt 4e-4 --format csv --out "$tmp/p.csv" --resume
# shellcheck disable=SC2086
refused "--resume with --dt 2e-4" "sim.dt = 0.0004 in the file, 0.0002 in this run" "$tmp/p.csv" \
  "$compass" $study --dt 2e-4 --format csv --out "$tmp/p.csv" --resume
# shellcheck disable=SC2086
refused "--resume with the hip-spring walker" "model = compass-round-feet in the file, compass-hipspring in this run" \
  "$tmp/p.csv" "$hip" $study --format csv --out "$tmp/p.csv" --resume
# shellcheck disable=SC2086
refused "--resume with --set l=0.41" "param.l = 0.4 in the file, 0.41 in this run" "$tmp/p.csv" \
  "$compass" $study --set l=0.41 --format csv --out "$tmp/p.csv" --resume
# shellcheck disable=SC2086
refused "--resume of a study with another time step (t1.csv: the model's dt)" "sim.dt = 0.001 in the file, 0.0004 in this run" \
  "$tmp/t1.csv" "$compass" $study --format csv --out "$tmp/t1.csv" --resume
"$run" sweep "$compass" --param gamma --from 0.0075 --to 0.0125 --points 2 --out "$tmp/sw.csv" >/dev/null 2>&1
# shellcheck disable=SC2086
refused "--resume of a sweep's CSV" "not a line of a gsn record" "$tmp/sw.csv" \
  "$compass" $study --format csv --out "$tmp/sw.csv" --resume
sed 's/^0.0085000000000000006,/0.0085,/' "$tmp/p.csv" >"$tmp/q.csv"
# shellcheck disable=SC2086
refused "--resume of a row at another value" "gamma = 0.0085 is not value 1 of the study (0.0085000000000000006)" \
  "$tmp/q.csv" "$compass" $study --format csv --out "$tmp/q.csv" --resume
sed 's/^\(0.0085000000000000006,1,\)[^,]*,/\1oops,/' "$tmp/p.csv" >"$tmp/q.csv"
# shellcheck disable=SC2086
refused "--resume of a malformed GSN" "q.csv:[0-9]*: a malformed value" "$tmp/q.csv" \
  "$compass" $study --format csv --out "$tmp/q.csv" --resume
"$run" gsn "$compass" --param gamma --from 0.0075 --to 0.0125 --resume --out "$tmp/x.json" --format json >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q -- "--resume continues a parameter study written with --format csv --out FILE" "$tmp/err" && [ ! -e "$tmp/x.json" ]
ok $? "--resume of a JSON output is a usage error"
"$run" gsn "$compass" --resume --format csv --out "$tmp/x.csv" >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q -- "--resume is for a parameter study" "$tmp/err"; ok $? "--resume without --param is a usage error"
"$run" gsn "$compass" --param gamma --from 0.0075 --to 0.0125 --points 2 --format csv --out "$tmp/new.csv" --resume >/dev/null 2>"$tmp/err"
[ $? = 0 ] && grep -q "new.csv does not exist yet: computing every value" "$tmp/err" && [ "$(grep -vc '^#' "$tmp/new.csv")" = 3 ]
ok $? "--resume of a file not there yet computes every value"

# ---- rerun: the commands it reruns ----
"$run" rerun --help >"$tmp/h.txt" 2>&1
[ $? = 0 ] && grep -q ' gsn ' "$tmp/h.txt" && grep -q ' linearize ' "$tmp/h.txt"; ok $? "rerun --help lists gsn and linearize"
(cd "$tmp" && "$run" gsn --steps 5 --format csv --out d.csv >/dev/null 2>&1 && "$run" rerun d.csv >"$tmp/rd" 2>&1)
ok $? "rerun of gsn on the bundled model (no MODEL argument): $(tail -1 "$tmp/rd")"
echo "1..$n"
