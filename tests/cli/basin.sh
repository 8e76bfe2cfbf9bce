#!/bin/sh
# tests/cli/basin.sh — `mbd-run basin`: the CSV contract, usage errors, the
# thread count not changing the file, SIGINT (exit 130, a well-formed partial
# CSV, no temporary file left) and --resume giving the uninterrupted file
# byte for byte.
run="$MBD_BUILDDIR/mbd-run/mbd-run"
# the SIGINT checks time the interpreted engine: no generated code
MBD_CODEGEN=off; export MBD_CODEGEN
model="$MBD_SRCDIR/models/compass.xml"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
# the file without the notes of its record (time, command, output, threads,
# ranks, checksum: they decide no number); same A B: equal apart from them
nonotes() { grep -Ev '^# (features|codegen|time|command|model_file|output|threads|mpi_ranks|record_sha256)=' "$1"; }
same() { nonotes "$1" >"$tmp/.same1" && nonotes "$2" >"$tmp/.same2" && cmp -s "$tmp/.same1" "$tmp/.same2"; }
data() { grep -v '^#' "$1"; }   # the CSV without the run's record (the "# key=value" lines before the header)

# a small basin around the fixed point (v* at the centre of cell (3, 1))
X="phi1:0.1577946889:0.2577946889:8"
Y="phi1':-1.5851631609:-0.8651631609:6"
"$run" basin "$model" --x "$X" --y "$Y" --steps 15 --out "$tmp/small.csv" >"$tmp/small.txt" 2>"$tmp/err"
ok $? "basin 8 x 6 exits 0"
grep -q "phi1 *= *0.20154" "$tmp/small.txt" && grep -q "phi2' *= *-1.12045" "$tmp/small.txt"
ok $? "prints the fixed point v*"
sed -n 2p "$tmp/small.csv" | grep -qx '# mbd-run basin record 2' && grep -qx '# steps=15' "$tmp/small.csv" &&
  grep -q '^# model_sha256=[0-9a-f]\{64\}$' "$tmp/small.csv" && grep -qx '# param.gamma=0.01' "$tmp/small.csv"
ok $? "the column names, then the run's record (# key=value: model hash, parameters, grid, steps, ...)"
[ "$(data "$tmp/small.csv" | head -n 1)" = "ix,iy,x,y,class,fail,steps" ]; ok $? "CSV header ix,iy,x,y,class,fail,steps"
[ "$(data "$tmp/small.csv" | wc -l)" = 49 ]; ok $? "one row per cell (48) after the header"
data "$tmp/small.csv" | awk -F, 'NR > 1 { if (NF != 7 || $1 != (NR - 2) % 8 || $2 != int((NR - 2) / 8)) bad = 1 } END { exit bad }'
ok $? "7 fields per row, rows in order (iy outer, ix inner)"
grep -q '^3,1,0.2015446889,-1.4051631609,converged,,0$' "$tmp/small.csv"; ok $? "the cell at v* is converged"
grep -q '^7,5,0.2515446889,-0.9251631609,fell,fell-backward,1$' "$tmp/small.csv"; ok $? "the far cell fell backward (a named fail)"
awk -F, '/^#/ || $1 == "ix" { next } NR > 1 && $5 == "fell" && $6 == "" { bad = 1 } NR > 1 && $5 == "undecided" && ($6 != "" || $7 != 15) { bad = 1 }
         NR > 1 && $5 !~ /^(converged|fell|other-cycle|undecided|error)$/ { bad = 1 } END { exit bad }' "$tmp/small.csv"
ok $? "classes are known; every fall is named; undecided cells ran 15 maps"
grep -q "fell  *34" "$tmp/small.txt" && grep -q "undecided  *13" "$tmp/small.txt"; ok $? "the summary counts the classes"
"$run" basin "$model" --x "$X" --y "$Y" --steps 15 --threads 1 --out "$tmp/small1.csv" >/dev/null 2>&1
same "$tmp/small.csv" "$tmp/small1.csv"; ok $? "--threads 1 writes the same file"
( cd "$tmp" && "$run" basin "$model" --x "phi1':-1.5:-1.3:2" --y "phi2':-1.2:-1.0:2" --steps 2 >/dev/null 2>&1 )
[ $? = 0 ] && [ "$(data "$tmp/basin.csv" | wc -l)" = 5 ]; ok $? "default output basin.csv; other axes (phi1' x phi2')"
ls "$tmp" | grep -q '\.tmp\.' && bad=1 || bad=0; ok $bad "no temporary file is left"

# usage errors
"$run" basin "$model" --x "foo:0:1:2" --y "$Y" >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "not an independent variable" "$tmp/err" && grep -q "phi1'" "$tmp/err"
ok $? "an unknown axis variable is refused, naming the independent variables"
"$run" basin "$model" --x "phi1:0:1" --y "$Y" >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q "VAR:A:B:N" "$tmp/err"; ok $? "a malformed --x is refused"
"$run" basin "$model" --x "phi1:0.1:0.1:4" --y "$Y" >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "an empty range is refused"
"$run" basin "$model" --x "$X" >/dev/null 2>"$tmp/err"
[ $? = 2 ] && grep -q -- "--y" "$tmp/err"; ok $? "--y is required"
"$run" basin "$model" --x "$X" --y "phi1:0:1:2" >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "the same variable on both axes is refused"
"$run" basin "$model" --x "$X" --y "$Y" --steps -1 >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "negative --steps is refused"
printf 'ix,iy,x,y,class,fail,steps\n0,0,0.5,0.5,converged,,0\n' >"$tmp/other.csv"
"$run" basin "$model" --x "$X" --y "$Y" --steps 15 --resume --out "$tmp/other.csv" >/dev/null 2>"$tmp/err"
[ $? = 1 ] && grep -q "no record of the run" "$tmp/err" && grep -q "0.5,0.5" "$tmp/other.csv"
ok $? "--resume refuses a file without the record of its run and leaves it alone"
cp "$tmp/small.csv" "$tmp/keep.csv"
"$run" basin "$model" --x "phi1:0.1577946889:0.2577946889:9" --y "$Y" --steps 15 --resume --out "$tmp/small.csv" >/dev/null 2>"$tmp/err"
[ $? = 1 ] && grep -q "not the same basin: x = phi1:0.1577946889:0.2577946889:8 in the file, phi1:0.1577946889:0.2577946889:9 in this run" "$tmp/err" &&
  cmp -s "$tmp/small.csv" "$tmp/keep.csv"
ok $? "--resume refuses a file of another grid, naming it, and leaves it alone"

# SIGINT and --resume on a larger basin (16 x 10, 30 maps per cell; RK4 at
# dt = 2e-4 so that one thread needs several seconds: the SIGINT after 1 s
# lands mid-run)
X="phi1:0.1:0.3:16"
Y="phi1':-2:-0.8:10"
slow="--method rk4 --dt 2e-4"
# shellcheck disable=SC2086
"$run" basin "$model" --x "$X" --y "$Y" $slow --out "$tmp/full.csv" >/dev/null 2>&1
ok $? "uninterrupted 16 x 10 basin exits 0"
# shellcheck disable=SC2086
"$run" basin "$model" --x "$X" --y "$Y" $slow --threads 1 --out "$tmp/part.csv" >"$tmp/int.out" 2>"$tmp/int.err" &
pid=$!
# the SIGINT half a second after the cells started (the fixed point comes
# first and takes a while in a sanitizer build)
i=0
while ! grep -q '^cells:' "$tmp/int.out" 2>/dev/null && [ $i -lt 1200 ]; do sleep 0.05; i=$((i + 1)); done
sleep 0.5
kill -INT $pid
wait $pid
st=$?
[ $st = 130 ]; ok $? "SIGINT 0.5 s into the cells: exit status 130 (got $st)"
grep -q "interrupted" "$tmp/int.err"; ok $? "and a message: $(head -c 100 "$tmp/int.err")"
[ -f "$tmp/part.csv" ] && [ "$(data "$tmp/part.csv" | wc -l)" = 161 ] && [ "$(data "$tmp/part.csv" | head -n 1)" = "ix,iy,x,y,class,fail,steps" ]
ok $? "the partial CSV has the header and all 160 cells"
awk -F, '/^#/ || $1 == "ix" { next } { if (NF != 7) bad = 1; if ($5 == "not-computed") { nc++; if ($6 != "" || $7 != 0) bad = 1 } else done++ }
         END { exit !(bad == 0 && nc > 0 && done > 0) }' "$tmp/part.csv"
ok $? "some cells done ($(grep -vc not-computed "$tmp/part.csv") lines), the rest not-computed"
nonotes "$tmp/full.csv" >"$tmp/full.nn"
nonotes "$tmp/part.csv" >"$tmp/part.nn"
awk -F, 'NR == FNR { a[FNR] = $0; next } $5 != "not-computed" && a[FNR] != $0 { bad = 1 } END { exit bad }' "$tmp/full.nn" "$tmp/part.nn"
ok $? "the cells done equal the uninterrupted run"
ls "$tmp" | grep -q '\.tmp\.' && bad=1 || bad=0; ok $bad "no temporary file is left after SIGINT"
# shellcheck disable=SC2086
"$run" basin "$model" --x "$X" --y "$Y" $slow --out "$tmp/part.csv" --resume >"$tmp/res.txt" 2>&1
ok $? "--resume exits 0"
grep -q "cells kept" "$tmp/res.txt"; ok $? "--resume reports the cells kept: $(grep kept "$tmp/res.txt")"
same "$tmp/full.csv" "$tmp/part.csv"; ok $? "interrupted + --resume equals the uninterrupted file byte for byte"
"$run" basin "$model" --x "phi1:0.19:0.21:2" --y "$Y" --steps 1 --resume --out "$tmp/new.csv" >/dev/null 2>&1
[ $? = 0 ] && [ "$(data "$tmp/new.csv" | wc -l)" = 21 ]; ok $? "--resume without a file computes everything"

# the image: PNG and SVG with a legend naming the classes and the fail conditions
"$run" basin "$model" --x "phi1:0.1:0.3:10" --y "phi1':-2:-0.8:8" --steps 30 --out "$tmp/p.csv" \
  --plot "$tmp/p.png" >"$tmp/p.txt" 2>&1
[ $? = 0 ] && [ "$(head -c 8 "$tmp/p.png" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ]
ok $? "--plot basin.png writes a PNG"
grep -q "written to .*p.csv and .*p.png" "$tmp/p.txt"; ok $? "and says so"
"$run" basin "$model" --x "phi1:0.1:0.3:10" --y "phi1':-2:-0.8:8" --steps 30 --out "$tmp/p.csv" \
  --plot "$tmp/p.svg" >/dev/null 2>&1
grep -q "legend:.*converged ([0-9]*).*fell: fell-backward ([0-9]*).*fixed point" "$tmp/p.svg"
ok $? "the SVG's legend lists the classes with counts, falls by fail name, and the fixed point"
"$run" basin "$model" --x "phi1:0.1:0.3:2" --y "$Y" --steps 1 --out "$tmp/q.csv" --plot "$tmp/q.gif" >/dev/null 2>"$tmp/err"
[ $? != 0 ] && grep -q "svg, .png or .pdf" "$tmp/err"; ok $? "--plot with an unknown extension is refused"
grep -q "^cells: dopri5, rtol = atol = 1e-08" "$tmp/p.txt"; ok $? "cells default to dopri at tol/100"
echo "1..$n"
