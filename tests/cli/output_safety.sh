#!/bin/sh
# tests/cli/output_safety.sh — every file mbd-run writes goes to a temporary
# file in the same directory (TARGET.tmp.XXXXXX) and is renamed over the
# target only when complete:
#   * while `simulate --steps 100000 --out T.csv` runs, T.csv is untouched and
#     the data goes to T.csv.tmp.* beside it (nothing else is created);
#   * killed with SIGKILL after 0.5 s, the pre-existing T.csv is byte-identical;
#     a temporary file may remain but never replaces the target;
#   * a completed run replaces T.csv and leaves no temporary file, and the
#     file has the permissions any new file gets (umask), not mkstemp's 0600;
#   * a run that fails (step-size underflow) leaves T.csv intact and removes
#     its temporary file;
#   * the main job (`analyse --out`) writes atomically too.
# TAP; POSIX sh, grep, awk, sed, cmp only.
: "${MBD_SRCDIR:?}" "${MBD_BUILDDIR:?}"
RUN="$MBD_BUILDDIR/mbd-run/mbd-run"
MODEL="$MBD_SRCDIR/models/compass.xml"
W=$(mktemp -d "${TMPDIR:-/tmp}/mbd-outsafe.XXXXXX") || exit 1
pid=
trap '[ -n "$pid" ] && kill -9 "$pid" 2>/dev/null; rm -rf "$W"' EXIT INT TERM

n=0
ok() {   # ok STATUS DESCRIPTION
  n=$((n + 1))
  if [ "$1" -eq 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi
}
diag() { echo "# $*"; }
nap() { sleep "$1" 2>/dev/null || sleep 1; }   # fractional sleep where supported
tmps() { ls "$1" | grep -c '^T\.csv\.tmp\.' ; }

# a recognisable pre-existing target with high-entropy content
D="$W/out"
mkdir "$D"
awk 'BEGIN { srand(20240517); for (i = 0; i < 2000; i++) printf "%d,%.17g,%.17g\n", i, rand(), -rand() }' >"$D/T.csv"
cp "$D/T.csv" "$W/T.orig"

# ---- killed midway -----------------------------------------------------------
"$RUN" simulate "$MODEL" --steps 100000 --out "$D/T.csv" >"$W/kill.out" 2>"$W/kill.err" &
pid=$!
# wait (at most 10 s) until the run has started writing its temporary file
i=0
while [ $i -lt 100 ] && [ "$(tmps "$D")" -eq 0 ]; do nap 0.1; i=$((i + 1)); done
nap 0.5
alive=1
kill -0 "$pid" 2>/dev/null || alive=0
ok $((1 - alive)) "simulate --steps 100000 is still running after 0.5 s of output (a long run)"
cmp -s "$D/T.csv" "$W/T.orig"
ok $? "while the run writes, T.csv is untouched"
t=$(tmps "$D")
[ "$t" -eq 1 ]
ok $? "the run writes to one T.csv.tmp.* in the target's directory (found $t)"
tf=$(ls "$D" | grep '^T\.csv\.tmp\.' | head -n 1)
[ -n "$tf" ] && [ -s "$D/$tf" ] && head -n 1 "$D/$tf" | grep -q '^t,'
ok $? "the temporary file holds the CSV being written (header first)"
others=$(ls "$D" | grep -v '^T\.csv$' | grep -vc '^T\.csv\.tmp\.')
[ "$others" -eq 0 ]
ok $? "nothing else is created in the directory ($others other files)"
kill -9 "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
st=$?
pid=
[ "$st" -eq 137 ] || [ "$st" -gt 128 ]
ok $? "the run is killed by SIGKILL (status $st)"
cmp -s "$D/T.csv" "$W/T.orig"
ok $? "after SIGKILL the pre-existing T.csv is byte-identical"
! head -n 1 "$D/T.csv" | grep -q '^t,'
ok $? "the target was never replaced by the partial CSV"
diag "temporary files left by the killed run: $(tmps "$D") (allowed)"
rm -f "$D"/T.csv.tmp.*

# ---- a completed run ------------------------------------------------------------
"$RUN" simulate "$MODEL" --steps 2 --out "$D/T.csv" >"$W/ok.out" 2>"$W/ok.err"
rc=$?
ok $rc "simulate --steps 2 --out T.csv completes (exit $rc)"
head -n 1 "$D/T.csv" | grep -q '^t,' && ! cmp -s "$D/T.csv" "$W/T.orig"
ok $? "the completed run replaced T.csv with its CSV"
t=$(tmps "$D")
[ "$t" -eq 0 ]
ok $? "the completed run leaves no temporary file ($t)"
touch "$D/ref"
want=$(ls -l "$D/ref" | cut -c1-10)
got=$(ls -l "$D/T.csv" | cut -c1-10)
rm -f "$D/ref"
[ "$got" = "$want" ]
ok $? "the completed T.csv has the permissions of a newly created file under the umask ($got, want $want)"

# ---- a failing run ----------------------------------------------------------------
cp "$W/T.orig" "$D/T.csv"
"$RUN" simulate "$MBD_SRCDIR/tests/models/hf-stiff.xml" --method dopri --tol 1e-10 --steps 1 \
  --out "$D/T.csv" >"$W/fail.out" 2>"$W/fail.err"
rc=$?
[ "$rc" -ne 0 ] && grep -q 'underflow' "$W/fail.err"
ok $? "a run with a step-size underflow fails with a message (exit $rc: $(head -c 120 "$W/fail.err"))"
cmp -s "$D/T.csv" "$W/T.orig"
ok $? "the failing run leaves T.csv byte-identical"
t=$(tmps "$D")
[ "$t" -eq 0 ]
ok $? "the failing run removes its temporary file ($t)"

# ---- the main job (analyse) -----------------------------------------------------
cp "$W/T.orig" "$D/T.csv"
"$RUN" analyse "$MODEL" --steps 2 --out "$D/T.csv" >"$W/an.out" 2>"$W/an.err"
rc=$?
ok $rc "analyse --steps 2 --out T.csv completes (exit $rc)"
head -n 1 "$D/T.csv" | grep -q '^t,' && [ "$(tmps "$D")" -eq 0 ]
ok $? "analyse replaced T.csv and left no temporary file"

echo "1..$n"
