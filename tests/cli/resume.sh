#!/bin/sh
# tests/cli/resume.sh — --resume of basin and sweep reads only a file of the
# same experiment (issue 21): the run's record ("# key=value" lines before
# the CSV header: the model file's SHA-256, every compiled parameter, the
# grid, the integrator, ...) must equal this run's, else the file is refused
# naming what differs and left alone; a file of the same run is resumed bit
# for bit.  Names with commas and quotes are quoted per RFC 4180 and read
# back; CRLF files are read; bad steps / iterations values are named.
run="$MBD_BUILDDIR/mbd-run/mbd-run"
models="$MBD_SRCDIR/models"
model="$models/compass.xml"
names="$MBD_SRCDIR/tests/models/csv-names.xml"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
# the file without the notes of its record (time, command, output, threads,
# ranks, checksum: they decide no number); same A B: equal apart from them
nonotes() { grep -Ev '^# (features|codegen|time|command|model_file|output|threads|mpi_ranks|record_sha256)=' "$1"; }
same() { nonotes "$1" >"$tmp/.same1" && nonotes "$2" >"$tmp/.same2" && cmp -s "$tmp/.same1" "$tmp/.same2"; }
skip() { n=$((n + 1)); echo "ok $n # SKIP $1"; }
first() { head -n 1 "$1" | cut -c1-160; }

# refused: refused DESCRIPTION PATTERN FILE COMMAND...: exit 1, the message
# matches PATTERN, FILE is byte-identical afterwards
refused() {
  what=$1 pat=$2 file=$3
  shift 3
  cp "$file" "$tmp/before"
  "$run" "$@" >/dev/null 2>"$tmp/err"
  rc=$?
  [ $rc = 1 ] && grep -q -- "$pat" "$tmp/err" && cmp -s "$file" "$tmp/before"
  ok $? "$what: refused, the file left alone (exit $rc: $(first "$tmp/err"))"
}

# ---- basin: the issue's case (compass at gamma = 0.01, half the cells) ----
X="phi1:0.1577946889:0.2577946889:6"
Y="phi1':-1.5851631609:-0.8651631609:6"
bs() { m=$1; shift; "$run" basin "$m" --x "$X" --y "$Y" --steps 8 --out "$tmp/b.csv" "$@"; }
bs "$model" --out "$tmp/full.csv" >/dev/null 2>&1
ok $? "a 6 x 6 basin of compass.xml"
# the partial file: the rows of iy >= 3 not computed (what SIGINT leaves)
awk -F, 'BEGIN { OFS = "," } /^#/ || $1 == "ix" || $2 < 3 { print; next } { $5 = "not-computed"; $6 = ""; $7 = 0; print }' \
  "$tmp/full.csv" >"$tmp/part.csv"
[ "$(grep -c ',not-computed,' "$tmp/part.csv")" = 18 ]; ok $? "a partial file with 18 of 36 cells"
if command -v sha256sum >/dev/null 2>&1; then
  [ "$(sed -n 's/^# model_sha256=//p' "$tmp/full.csv")" = "$(sha256sum <"$model" | cut -d' ' -f1)" ]
  ok $? "the record's model_sha256 is the SHA-256 of the model file (as sha256sum computes it)"
else
  skip "sha256sum not available"
fi
cp "$tmp/part.csv" "$tmp/b.csv"
refused "basin --resume with --set gamma=0.02" "not the same basin: param.gamma = 0.01 in the file, 0.02 in this run" \
  "$tmp/b.csv" basin "$model" --x "$X" --y "$Y" --steps 8 --out "$tmp/b.csv" --resume --set gamma=0.02
refused "basin --resume with models/hipspring.xml" "not the same basin: model = compass-round-feet in the file, compass-hipspring in this run" \
  "$tmp/b.csv" basin "$models/hipspring.xml" --x "$X" --y "$Y" --steps 8 --out "$tmp/b.csv" --resume
refused "basin --resume with --steps 9" "steps = 8 in the file, 9 in this run" \
  "$tmp/b.csv" basin "$model" --x "$X" --y "$Y" --steps 9 --out "$tmp/b.csv" --resume
refused "basin --resume with --tol 1e-5" "tol = 1e-06 in the file, 1e-05 in this run" \
  "$tmp/b.csv" basin "$model" --x "$X" --y "$Y" --steps 8 --tol 1e-5 --out "$tmp/b.csv" --resume
refused "basin --resume with --method rk4" "cells.method = dopri5 in the file, rk4 in this run" \
  "$tmp/b.csv" basin "$model" --x "$X" --y "$Y" --steps 8 --method rk4 --out "$tmp/b.csv" --resume
refused "basin --resume with --map-steps 2" "map_steps = 1 in the file, 2 in this run" \
  "$tmp/b.csv" basin "$model" --x "$X" --y "$Y" --steps 8 --map-steps 2 --out "$tmp/b.csv" --resume
# the model file changed since (a comment added): another SHA-256
cp "$model" "$tmp/m2.xml"
bs "$tmp/m2.xml" --out "$tmp/m2.csv" >/dev/null 2>&1
echo '<!-- edited -->' >>"$tmp/m2.xml"
refused "basin --resume of a file written from another version of the model file" \
  "model_sha256 = $(sed -n 's/^# model_sha256=//p' "$tmp/m2.csv") in the file, [0-9a-f]\{64\} in this run" \
  "$tmp/m2.csv" basin "$tmp/m2.xml" --x "$X" --y "$Y" --steps 8 --out "$tmp/m2.csv" --resume
# a record edited by hand (the slope changed in the header): its checksum
# no longer matches, the file is not trusted
sed 's/^# param.gamma=0.01$/# param.gamma=0.02/' "$tmp/part.csv" >"$tmp/b.csv"
refused "basin --resume of a file whose record was edited by hand" \
  "the record was changed after it was written (record_sha256 does not match its lines): not trusted" \
  "$tmp/b.csv" basin "$model" --x "$X" --y "$Y" --steps 8 --out "$tmp/b.csv" --resume --set gamma=0.02
cp "$tmp/part.csv" "$tmp/b.csv"
cp "$tmp/part.csv" "$tmp/b.csv"
bs "$model" --resume --set gamma=0.010 >"$tmp/out" 2>"$tmp/err"
rc=$?
[ $rc = 0 ] && grep -q "18 of 36 cells kept" "$tmp/out" && same "$tmp/b.csv" "$tmp/full.csv"
ok $? "the same run (gamma=0.010 is the same parameter value) resumes, bit for bit the uninterrupted file (exit $rc)"

# ---- basin: CRLF, bad values ----
sed 's/$/\r/' "$tmp/part.csv" >"$tmp/b.csv"
bs "$model" --resume >"$tmp/out" 2>"$tmp/err"
rc=$?
[ $rc = 0 ] && grep -q "18 of 36 cells kept" "$tmp/out" && same "$tmp/b.csv" "$tmp/full.csv"
ok $? "a CRLF copy of the partial file is read (and rewritten with LF, equal to the uninterrupted file; exit $rc)"
sed -e 's/$/\r/' -e 's/^ix,iy,x,y,class,fail,steps/ix,iy,x,y,class,failure,steps/' "$tmp/part.csv" >"$tmp/b.csv"
bs "$model" --resume >/dev/null 2>"$tmp/err"
rc=$?
[ $rc = 1 ] && grep -q "the header is 'ix,iy,x,y,class,failure,steps', expected 'ix,iy,x,y,class,fail,steps'" "$tmp/err" &&
  ! grep -q "$(printf '\r')" "$tmp/err"
ok $? "a wrong header in a CRLF file: the message shows the header found and the one expected (exit $rc: $(first "$tmp/err"))"
awk -F, 'BEGIN { OFS = "," } $1 == "2" && $2 == "1" { $7 = -1 } { print }' "$tmp/part.csv" >"$tmp/b.csv"
refused "basin --resume of a row with steps = -1" "steps '-1' is not an integer in \[0, 1000000\]" \
  "$tmp/b.csv" basin "$model" --x "$X" --y "$Y" --steps 8 --out "$tmp/b.csv" --resume
! grep -q "not on the" "$tmp/err"; ok $? "... and not reported as a cell off the grid"

# ---- sweep: another model, --set, --block, --method, ... ----
sw() { m=$1; shift; "$run" sweep "$m" --param gamma --from 0.009 --to 0.012 --points 6 "$@"; }
sw "$model" --out "$tmp/sfull.csv" >"$tmp/sfull.txt" 2>/dev/null
ok $? "a 6-point sweep of compass.xml"
# the partial file: the first 3 points (what SIGINT leaves)
awk '/^#/ || /^gamma,/ { print; next } k < 3 { print; k++ }' "$tmp/sfull.csv" >"$tmp/spart.csv"
cp "$tmp/spart.csv" "$tmp/s.csv"
refused "sweep --resume with models/hipspring.xml" "not the same sweep: model = compass-round-feet in the file, compass-hipspring in this run" \
  "$tmp/s.csv" sweep "$models/hipspring.xml" --param gamma --from 0.009 --to 0.012 --points 6 --out "$tmp/s.csv" --resume
refused "sweep --resume with --set l=0.41" "param.l = 0.4 in the file, 0.41 in this run" \
  "$tmp/s.csv" sweep "$model" --param gamma --from 0.009 --to 0.012 --points 6 --out "$tmp/s.csv" --resume --set l=0.41
refused "sweep --resume with --block 3" "block = 2 in the file, 3 in this run" \
  "$tmp/s.csv" sweep "$model" --param gamma --from 0.009 --to 0.012 --points 6 --out "$tmp/s.csv" --resume --block 3
refused "sweep --resume with --method dopri" "sim.method = rk4 in the file, dopri5 in this run" \
  "$tmp/s.csv" sweep "$model" --param gamma --from 0.009 --to 0.012 --points 6 --out "$tmp/s.csv" --resume --method dopri
refused "sweep --resume with --dt 0.002" "sim.dt = 0.001 in the file, 0.002 in this run" \
  "$tmp/s.csv" sweep "$model" --param gamma --from 0.009 --to 0.012 --points 6 --out "$tmp/s.csv" --resume --dt 0.002
refused "sweep --resume with --jacobian forward" "jacobian = exact in the file, forward in this run" \
  "$tmp/s.csv" sweep "$model" --param gamma --from 0.009 --to 0.012 --points 6 --out "$tmp/s.csv" --resume --jacobian forward
refused "sweep --resume with another --guess" "start = 0.2015,-1.4052,-1.1205 in the file, 0.2,-1.4,-1.1 in this run" \
  "$tmp/s.csv" sweep "$model" --param gamma --from 0.009 --to 0.012 --points 6 --out "$tmp/s.csv" --resume --guess 0.2,-1.4,-1.1
grep -v '^#' "$tmp/spart.csv" >"$tmp/s.csv"
refused "sweep --resume of a file without a record" "no record of the run" \
  "$tmp/s.csv" sweep "$model" --param gamma --from 0.009 --to 0.012 --points 6 --out "$tmp/s.csv" --resume
cp "$tmp/spart.csv" "$tmp/s.csv"
sw "$model" --out "$tmp/s.csv" --resume >"$tmp/s.txt" 2>"$tmp/err"
rc=$?
[ $rc = 0 ] && grep -q "3 of 6 points kept" "$tmp/err" && same "$tmp/s.csv" "$tmp/sfull.csv" && cmp -s "$tmp/s.txt" "$tmp/sfull.txt"
ok $? "the same sweep resumes, bit for bit the uninterrupted CSV and table (exit $rc)"
awk -F, 'BEGIN { OFS = "," } /^#/ || /^gamma,/ { print; next } { if (++k == 2) $14 = "1e300"; print }' "$tmp/spart.csv" >"$tmp/s.csv"
refused "sweep --resume of a row with iterations = 1e300" "iterations '1e300' is not an integer" \
  "$tmp/s.csv" sweep "$model" --param gamma --from 0.009 --to 0.012 --points 6 --out "$tmp/s.csv" --resume
sed 's/$/\r/' "$tmp/spart.csv" >"$tmp/s.csv"
sw "$model" --out "$tmp/s.csv" --resume >/dev/null 2>"$tmp/err"
rc=$?
[ $rc = 0 ] && same "$tmp/s.csv" "$tmp/sfull.csv"
ok $? "a CRLF sweep file is resumed (exit $rc)"

# ---- names with commas and quotes (RFC 4180) ----
"$run" simulate "$names" --steps 2 --out "$tmp/t.csv" >/dev/null 2>&1
ok $? "simulate of a model with a comma and quotes in its names"
grep -v "^#" "$tmp/t.csv" | head -n 1 | grep -q '^t,"x,""h""",yh,phi1,phi2,"x,""h""'"'"'",.*,"F_foot1,""a""_n","F_foot1,""a""_t",.*,"gap_foot1,""a""",'
ok $? "the trajectory header quotes them ($(head -c 60 "$tmp/t.csv"))"
grep -q ',"foot1,""a"""$' "$tmp/t.csv"; ok $? "the active column quotes the contact's name"
if command -v python3 >/dev/null 2>&1; then
  python3 - "$tmp/t.csv" <<'PY'
import csv, sys
rows = list(csv.reader(l for l in open(sys.argv[1], newline="") if not l.startswith("#")))
assert len(rows) > 100 and all(len(r) == len(rows[0]) for r in rows), "field counts differ"
assert rows[0][1] == 'x,"h"' and rows[0][-1] == "active" and rows[1][-1] == 'foot1,"a"', rows[0]
PY
  ok $? "an RFC 4180 reader (Python's csv) finds the same number of fields in every row"
else
  skip "python3 not available"
fi
"$run" basin "$names" --x "phi1:0.1577946889:0.2577946889:8" --y "$Y" --steps 5 --out "$tmp/nb.csv" >/dev/null 2>&1
ok $? "basin of that model"
grep -q ',fell,"fell, ""backward""",1$' "$tmp/nb.csv" && grep -q ',fell,"lost-contact:foot1,""a""",' "$tmp/nb.csv"
ok $? "the fail column quotes the fail's and the contact's names"
cp "$tmp/nb.csv" "$tmp/nb0.csv"
"$run" basin "$names" --x "phi1:0.1577946889:0.2577946889:8" --y "$Y" --steps 5 --out "$tmp/nb.csv" --resume >"$tmp/out" 2>"$tmp/err"
rc=$?
[ $rc = 0 ] && grep -q "48 of 48 cells kept" "$tmp/out" && same "$tmp/nb.csv" "$tmp/nb0.csv"
ok $? "--resume reads its own file back (exit $rc: $(first "$tmp/err"))"
"$run" sweep "$names" --param 's,"q"' --from 0 --to 1 --points 3 --out "$tmp/ns.csv" >/dev/null 2>&1
grep -v '^#' "$tmp/ns.csv" | head -n 1 | grep -q '^"s,""q""",ok,phi1,'
ok $? "sweep over a parameter 's,\"q\"': the header quotes it"
cp "$tmp/ns.csv" "$tmp/ns0.csv"
"$run" sweep "$names" --param 's,"q"' --from 0 --to 1 --points 3 --out "$tmp/ns.csv" --resume >/dev/null 2>"$tmp/err"
rc=$?
[ $rc = 0 ] && grep -q "3 of 3 points kept" "$tmp/err" && same "$tmp/ns.csv" "$tmp/ns0.csv"
ok $? "and --resume reads it back (exit $rc)"
# a line break in a name (&#10;): one quoted field over two lines, read back
sed 's/<fail name="fell-backward"/<fail name="fell\&#10;\&quot;backward\&quot;"/' "$model" >"$tmp/nl.xml"
"$run" basin "$tmp/nl.xml" --x "phi1:0.1:0.3:4" --y "phi1':-2.5:-0.8:4" --steps 8 --out "$tmp/nl.csv" >/dev/null 2>&1
grep -q '^3,3,0.275,-1.0125,fell,"fell$' "$tmp/nl.csv" && grep -q '^""backward""",1$' "$tmp/nl.csv"
ok $? "a fail name with a line break is one quoted field over two lines"
cp "$tmp/nl.csv" "$tmp/nl0.csv"
"$run" basin "$tmp/nl.xml" --x "phi1:0.1:0.3:4" --y "phi1':-2.5:-0.8:4" --steps 8 --out "$tmp/nl.csv" --resume >"$tmp/out" 2>"$tmp/err"
rc=$?
[ $rc = 0 ] && grep -q "16 of 16 cells kept" "$tmp/out" && same "$tmp/nl.csv" "$tmp/nl0.csv"
ok $? "and --resume reads it back (exit $rc: $(first "$tmp/err"))"

# a comment among the record's lines that is none of them: refused by name
awk 'NR == 3 { print "# a stray comment" } { print }' "$tmp/part.csv" >"$tmp/b.csv"
refused "basin --resume with a stray comment in the record" "b.csv:3: not a line of a basin record: '# a stray comment'" \
  "$tmp/b.csv" basin "$model" --x "$X" --y "$Y" --steps 8 --out "$tmp/b.csv" --resume
awk 'NR == 3 { print "# a stray comment" } { print }' "$tmp/spart.csv" >"$tmp/s.csv"
refused "sweep --resume with a stray comment in the record" "s.csv:3: not a line of a sweep record: '# a stray comment'" \
  "$tmp/s.csv" sweep "$model" --param gamma --from 0.009 --to 0.012 --points 6 --out "$tmp/s.csv" --resume
# the equations (--reduce, issue 16): the reduced ones by default, named in
# the record; a file of one setting is not resumed with the other
grep -q '^# equations=reduced per holonomic mode (MBD_REDUCE=1, 2 modes)$' "$tmp/part.csv"
ok $? "the record of a default run says equations=reduced"
cp "$tmp/part.csv" "$tmp/b.csv"
# (the first key that differs is the grid's fixed point vstar, found by the
# other equations)
refused "basin --resume of a reduced file with --reduce off" "not the same basin: vstar = " \
  "$tmp/b.csv" basin "$model" --x "$X" --y "$Y" --steps 8 --out "$tmp/b.csv" --resume --reduce off
bs "$model" --out "$tmp/off.csv" --reduce off >/dev/null 2>&1 && ! grep -q '^# equations=' "$tmp/off.csv"
ok $? "basin --reduce off: no equations line in the record"
cp "$tmp/off.csv" "$tmp/b.csv"
refused "basin --resume of a full-equations file with the default" "equations is not in the file's record (this run: reduced per holonomic mode (MBD_REDUCE=1, 2 modes))" \
  "$tmp/b.csv" basin "$model" --x "$X" --y "$Y" --steps 8 --out "$tmp/b.csv" --resume
MBD_REDUCE=0 "$run" basin "$model" --x "$X" --y "$Y" --steps 8 --out "$tmp/b.csv" --resume >"$tmp/out" 2>"$tmp/err"
rc=$?
[ $rc = 0 ] && same "$tmp/b.csv" "$tmp/off.csv"
ok $? "... and resumed with MBD_REDUCE=0, the same file (exit $rc: $(first "$tmp/err"))"
# rerun asks for the recorded equations: a sweep of the full ones again
# bit for bit (the reduced ones differ from them at the integration error)
"$run" sweep "$model" --param gamma --from 0.009 --to 0.012 --points 2 --reduce off --out "$tmp/soff.csv" >/dev/null 2>&1 &&
  (cd "$tmp" && "$run" rerun soff.csv >"$tmp/rr" 2>&1) && grep -q "bit for bit" "$tmp/rr"
ok $? "rerun of a sweep made with --reduce off: $(tail -n 1 "$tmp/rr")"
"$run" basin "$model" --x "$X" --y "$Y" --steps 8 --out "$tmp/b3.csv" --reduce maybe >/dev/null 2>"$tmp/err"
rc=$?
[ $rc = 2 ] && grep -q "basin: --reduce maybe: expected one of: on off" "$tmp/err" && [ ! -e "$tmp/b3.csv" ]
ok $? "--reduce maybe: a usage error, nothing written (exit $rc: $(first "$tmp/err"))"
MBD_REDUCE=2 "$run" basin "$model" --x "$X" --y "$Y" --steps 8 --out "$tmp/b2.csv" >/dev/null 2>"$tmp/err"
rc=$?
[ $rc = 1 ] && grep -q "MBD_REDUCE='2': expected 1" "$tmp/err" && [ ! -e "$tmp/b2.csv" ]
ok $? "MBD_REDUCE=2: refused by name, nothing written (exit $rc: $(first "$tmp/err"))"
echo "1..$n"
