#!/bin/sh
# tests/cli/simulate.sh — `mbd-run simulate`: the trajectory CSV (named
# columns, one row per sample, two rows at every impact), the JSON event log
# (outcome, 50 steps with t/event/step_length/period/energy_loss, the energy
# drift), named outcomes and exit status 3 for a fall, exit 1 for a NaN fail
# or guard condition, and atomic output (an
# old file survives a failed run, no temporary files are left).  TAP; POSIX
# sh, grep, awk, sed only.

: "${MBD_SRCDIR:?}" "${MBD_BUILDDIR:?}"
RUN="$MBD_BUILDDIR/mbd-run/mbd-run"
MODEL="$MBD_SRCDIR/models/compass.xml"
W=$(mktemp -d "${TMPDIR:-/tmp}/mbd-simulate.XXXXXX") || exit 1
trap 'rm -rf "$W"' EXIT INT TERM

n=0
fails=0
ok() {   # ok CONDITION-STATUS DESCRIPTION
  n=$((n + 1))
  if [ "$1" -eq 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fails=$((fails + 1)); fi
}
diag() { echo "# $*"; }

# ---- the CSV ---------------------------------------------------------------
"$RUN" simulate "$MODEL" --steps 50 --out "$W/T.csv" >"$W/text.out" 2>"$W/text.err"
rc=$?
ok $rc "simulate --steps 50 --out T.csv exits 0 (got $rc)"
[ -s "$W/T.csv" ]
ok $? "T.csv is written"

grep -v "^#" "$W/T.csv" | head -n 1 >"$W/header"
want='t,xh,yh,phi1,phi2,xh'"'"',yh'"'"',phi1'"'"',phi2'"'"',F_foot1_n,F_foot1_t,F_foot2_n,F_foot2_t,gap_foot1,gap_foot2,need_foot1,need_foot2,kinetic,potential,energy,active'
[ "$(cat "$W/header")" = "$want" ]
ok $? "CSV header names the columns: $(cat "$W/header")"

# every row has the header's number of fields, numbers in all but the last,
# time never decreases; count rows and the pairs of rows at one instant
# (impacts: a row before and one after)
awk -F, -v out="$W/csvstat" '
  /^#/ { next }
  !nf { nf = NF; next }
  {
    rows++
    if (NF != nf) badnf++
    for (i = 1; i < NF; i++) if ($i !~ /^-?[0-9.]+(e[-+]?[0-9]+)?$/) badnum++
    if ($NF != "foot1" && $NF != "foot2" && $NF != "foot1+foot2") badact++
    if (rows > 1 && $1 + 0 < t + 0) back++
    if (rows > 1 && $1 == t) { same++; if ($NF == act) sameact++ }
    # at an impact the energy drops by the loss of the step
    if (rows > 1 && $1 == t && same == 1) first_loss = e - $20
    if (rows == 1) t0 = $1
    t = $1; e = $20; act = $NF
    # energy column = kinetic + potential
    d = $20 - $18 - $19; if (d < 0) d = -d; if (d > 1e-9) bade++
  }
  END {
    printf "rows=%d badnf=%d badnum=%d badact=%d back=%d same=%d sameact=%d bade=%d t0=%s tlast=%s first_loss=%.12g\n",
      rows, badnf, badnum, badact, back, same, sameact, bade, t0, t, first_loss > out
  }' "$W/T.csv"
stat=$(cat "$W/csvstat")
diag "csv: $stat"
get() { echo "$stat" | tr ' ' '\n' | sed -n "s/^$1=//p"; }
[ "$(get badnf)" = 0 ] && [ "$(get badnum)" = 0 ]
ok $? "every CSV row has 21 fields, numeric but for 'active'"
[ "$(get badact)" = 0 ]
ok $? "the 'active' column names the enforced contacts (foot1 or foot2)"
[ "$(get back)" = 0 ] && [ "$(get t0)" = 0 ]
ok $? "CSV time starts at 0 and never decreases"
# 22.51 s at dt = 1e-3: one row per step, and two per impact
rows=$(get rows)
[ "$rows" -ge 22500 ] && [ "$rows" -le 22700 ]
ok $? "one row per sample: $rows rows for 22.5 s at dt 1e-3 (plus the impacts)"
[ "$(get same)" = 50 ] && [ "$(get sameact)" = 0 ]
ok $? "50 impacts, each a row before and a row after with the stance foot exchanged ($(get same) pairs)"
[ "$(get bade)" = 0 ]
ok $? "energy = kinetic + potential in every row"
grep -q '^outcome: completed' "$W/text.out" && grep -q 'trajectory written to' "$W/text.out"
ok $? "text output reports the completed outcome and the file"
[ -z "$(ls "$W" | grep 'T\.csv\.tmp')" ]
ok $? "no temporary file is left next to T.csv"

# ---- JSON --------------------------------------------------------------------
"$RUN" simulate "$MODEL" --steps 50 --format json >"$W/j.json" 2>"$W/j.err"
rc=$?
ok $rc "simulate --format json exits 0"
[ "$(wc -l <"$W/j.json")" -eq 1 ] && grep -q '^{.*}$' "$W/j.json"
ok $? "JSON: one object on one line"
grep -q '"outcome": *"completed"' "$W/j.json"
ok $? "JSON: \"outcome\": \"completed\""
nsteps=$(grep -o '"event": *"foot[12]"' "$W/j.json" | wc -l)
[ "$nsteps" -eq 50 ]
ok $? "JSON: \"steps\" has 50 entries ($nsteps)"
ok_keys=0
for k in t event step_length period energy_loss; do
  c=$(grep -o "[{,] *\"$k\": *[^,}]*" "$W/j.json" | wc -l)
  [ "$c" -eq 50 ] || { ok_keys=1; diag "key $k appears $c times"; }
done
ok $ok_keys "JSON: every step has t, event, step_length, period, energy_loss"
grep -q '"steps": *\[{"t": ' "$W/j.json"
ok $? "JSON: \"steps\" is an array of objects"
# the events alternate foot2, foot1, ...
alt=$(grep -o '"event": *"foot[12]"' "$W/j.json" | sed 's/.*"\(foot[12]\)"/\1/' |
  awk '{ if (NR % 2 == 1 && $0 != "foot2") bad++; if (NR % 2 == 0 && $0 != "foot1") bad++ } END { print bad + 0 }')
[ "$alt" -eq 0 ]
ok $? "JSON: the struck foot alternates foot2, foot1, ..."
# period settles at the paper's ~0.4503 s; step length ~0.1604 m; loss ~0.0315 J
grep -o '"period": *[^,}]*' "$W/j.json" | sed 's/.*: *//' >"$W/periods"
grep -o '"step_length": *[^,}]*' "$W/j.json" | sed 's/.*: *//' >"$W/lengths"
grep -o '"energy_loss": *[^,}]*' "$W/j.json" | sed 's/.*: *//' >"$W/losses"
awk 'NR > 40 { if (NR > 41) { d = $1 - p; if (d < 0) d = -d; if (d > m) m = d } p = $1 }
     END { exit !(m < 1e-6 && p > 0.45 && p < 0.451) }' "$W/periods"
ok $? "JSON: the period of the last 10 steps settles (< 1e-6 s) at 0.4503 s ($(tail -n 1 "$W/periods"))"
awk '{ if (!($1 > 0.16 && $1 < 0.161)) bad++ } END { exit bad > 0 }' "$W/lengths"
ok $? "JSON: every step length is about 0.1604 m"
# energy balance on the settled (periodic) gait: the loss of a step is the
# potential energy released along the slope, 2 m g sin(gamma) * step length
paste -d ' ' "$W/losses" "$W/lengths" |
  awk 'NR > 40 { d = $1 - 2 * 9.81 * sin(0.01) * $2; if (d < 0) d = -d; if (d > m) m = d }
       END { print m > "/dev/stderr"; exit !(NR == 50 && m < 1e-9) }' 2>"$W/bal"
ok $? "JSON: energy_loss = M g sin(gamma) step_length over the last 10 steps (max diff $(cat "$W/bal") J)"
drift=$(grep -o '"energy_drift_max": *[^,}]*' "$W/j.json" | sed 's/.*: *//')
awk -v d="$drift" 'BEGIN { exit !(d != "" && d + 0 >= 0 && d + 0 < 1e-9) }'
ok $? "JSON: \"energy_drift_max\" is given and small ($drift J)"
# the CSV and the JSON are the same run: the energy drop at the first impact
# in the CSV is the first step's energy_loss, the last CSV row is at t_end
first_loss=$(head -n 1 "$W/losses")
awk -v a="$(get first_loss)" -v b="$first_loss" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d < 1e-9) }'
ok $? "CSV energy drop at the first impact ($(get first_loss)) = JSON energy_loss ($first_loss)"
tend=$(grep -o '"t_end": *[^,}]*' "$W/j.json" | sed 's/.*: *//')
awk -v a="$(get tlast)" -v b="$tend" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d < 1e-9) }'
ok $? "the last CSV row is at the JSON t_end ($tend)"

# ---- a fall is a named outcome, exit status 3 -------------------------------
"$RUN" simulate "$MODEL" --steps 5 --set gamma=0.1 --format json >"$W/f.json" 2>/dev/null
rc=$?
ok $([ $rc -eq 3 ]; echo $?) "a walker that cannot walk (gamma 0.1) exits with status 3 (got $rc)"
outc=$(grep -o '"outcome": *"[^"]*"' "$W/f.json" | sed 's/.*: *//')
case "$outc" in
  '"lost-contact"' | '"fell-forward"' | '"fell-backward"' | '"stopped"') r=0 ;;
  *) r=1 ;;
esac
ok $r "...with a named outcome in the JSON ($outc)"

# ---- atomic output ---------------------------------------------------------
printf 'old contents\n' >"$W/T.csv"
"$RUN" simulate "$MODEL" --steps 50 --set nosuch=1 --out "$W/T.csv" >/dev/null 2>"$W/e1"
rc=$?
[ $rc -ne 0 ] && [ "$(cat "$W/T.csv")" = "old contents" ]
ok $? "a bad --set (unknown parameter) fails (status $rc) and leaves the old T.csv untouched"
grep -q 'nosuch' "$W/e1"
ok $? "...with a message naming the parameter: $(head -n 1 "$W/e1")"
"$RUN" simulate "$MODEL" --steps 50 --set gamma=abc --out "$W/T.csv" >/dev/null 2>/dev/null
rc=$?
[ $rc -ne 0 ] && [ "$(cat "$W/T.csv")" = "old contents" ]
ok $? "a bad --set value fails (status $rc) and leaves the old T.csv untouched"
"$RUN" simulate "$MODEL" --steps 50 --dt -1 --out "$W/T.csv" >/dev/null 2>/dev/null
rc=$?
[ $rc -ne 0 ] && [ "$(cat "$W/T.csv")" = "old contents" ]
ok $? "a bad --dt fails (status $rc) and leaves the old T.csv untouched"
[ -z "$(ls "$W" | grep 'T\.csv\.tmp')" ]
ok $? "no temporary files are left after the failed runs"
"$RUN" simulate "$MODEL" --steps 3 --out "$W/T.csv" >/dev/null 2>&1
rc=$?
[ $rc -eq 0 ] && grep -v "^#" "$W/T.csv" | head -n 1 | grep -q '^t,xh,' && [ "$(wc -l <"$W/T.csv")" -gt 1000 ]
ok $? "a good run replaces the old T.csv"
"$RUN" simulate "$MODEL" --steps 3 --format csv >/dev/null 2>&1
rc=$?
ok $([ $rc -eq 2 ]; echo $?) "--format csv is refused (status $rc: the CSV goes to --out)"
"$RUN" simulate "$MODEL" --steps 3 --out "$W/nodir/T.csv" >/dev/null 2>&1
rc=$?
ok $([ $rc -ne 0 ]; echo $?) "an --out in a missing directory fails (status $rc)"

# ---- every impact in the output (issue 20, item 5) --------------------------
# kneed.xml: a knee strikes its stop between the heel strikes.  The text table
# lists it after the header (not before), with its impulse in N m s; the JSON
# has the steps in "steps" and the other impacts in "impacts"; each impact's
# energy_drift covers the modes since the previous impact, so
# energy_drift_max (the run ends at a step) equals the largest of them and is
# never below one.
KNEED="$MBD_SRCDIR/models/kneed.xml"
"$RUN" simulate "$KNEED" --steps 3 >"$W/k.txt" 2>"$W/k.err"
ok $? "kneed: simulate --steps 3 exits 0"
awk '/^step /{h=NR} /knee[12] .*stop, impulse \[N m s\]/{ if (h && NR > h) k++; else bad++ }
     END { exit !(k == 3 && !bad) }' "$W/k.txt"
ok $? "kneed: the 3 knee strikes are rows of the table, after its header, impulses in N m s"
awk '/^step /{h=1; next} h && /^ *[0-9-]/{ t = $2 + 0; if (t < last) bad = 1; last = t } END { exit bad }' "$W/k.txt"
ok $? "kneed: the table's rows are in time order"
"$RUN" simulate "$KNEED" --steps 3 --format json >"$W/k.json" 2>/dev/null
ok $? "kneed: simulate --format json exits 0"
# the drifts of "steps" and "impacts" and the maximum, by awk on the one-line JSON
sed 's/"impacts": \[/\n&/' "$W/k.json" | tr '{' '\n' | awk '
  /^"impacts"/ { in_imp = 1 }
  /"event": / { match($0, /"energy_drift": [^,}]*/); d = substr($0, RSTART + 16, RLENGTH - 16) + 0;
                n++; if (d > dmax) dmax = d
                if (in_imp && /"event": "knee/ && /"contact": "stop"/ && /"impulse_unit": "N m s"/) knees++
                if (!in_imp && /"event": "foot/) steps++ }
  /"energy_drift_max"/ { match($0, /"energy_drift_max": [^,}]*/); mx = substr($0, RSTART + 20, RLENGTH - 20) + 0 }
  END { printf "# impacts %d (knees %d, steps %d), largest energy_drift %.17g, energy_drift_max %.17g\n", n, knees, steps, dmax, mx;
        exit !(knees == 3 && steps == 3 && n == 6 && mx >= dmax && mx == dmax) }'
ok $? "kneed: JSON \"impacts\" holds the 3 knee strikes (N m s), \"steps\" the 3 steps; energy_drift_max is the largest energy_drift"
"$RUN" simulate "$MODEL" --steps 2 --format json | grep -q '"impacts": \[\], "energy_drift_max"'
ok $? "compass: no other impacts (\"impacts\": [])"

# ---- a NaN inside a condition (tests/models/th-nanlogic.xml) -------------
# a NaN operand of or/not makes the whole fail or guard NaN: an error (exit
# 1) naming it and the time, not a walk that ignores the term
NANL="$MBD_SRCDIR/tests/models/th-nanlogic.xml"
"$RUN" simulate "$NANL" --steps 2 >/dev/null 2>"$W/nl.err"
ok $? "NaN terms that stay 0: simulate exits 0"
"$RUN" simulate "$NANL" --steps 2 --set hf=0 >/dev/null 2>"$W/nl.err"
rc=$?
[ $rc = 1 ] && grep -q "t = 0: fail condition 'fell-or-nan' is not a number (NaN)" "$W/nl.err"
ok $? "fail (NaN > 1) or 0.1 > yh: exit 1 (got $rc), naming the fail and the time: $(cat "$W/nl.err")"
"$RUN" simulate "$NANL" --steps 2 --set hg=0 >/dev/null 2>"$W/nl.err"
rc=$?
[ $rc = 1 ] && grep -q "t = 0\.2.*: the guard of contact 'foot2' is not a number (NaN)" "$W/nl.err"
ok $? "guard ... and not(NaN > 1): exit 1 (got $rc), naming the contact and the time: $(cat "$W/nl.err")"

echo "1..$n"
[ $fails -eq 0 ]
