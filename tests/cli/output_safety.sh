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
#   * the main job (`analyse --out`) writes atomically too;
#   * a target that is not a regular file is never replaced: a device or a
#     FIFO is written through, a symbolic link followed, a directory or a
#     dangling link refused;
#   * SIGINT, SIGTERM, SIGHUP remove the temporary file (simulate, analyse);
#   * every output path (and --plot format) is checked before the work.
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
[ -n "$tf" ] && [ -s "$D/$tf" ] && grep -v "^#" "$D/$tf" | head -n 1 | grep -q '^t,'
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
! grep -v "^#" "$D/T.csv" | head -n 1 | grep -q '^t,'
ok $? "the target was never replaced by the partial CSV"
diag "temporary files left by the killed run: $(tmps "$D") (allowed)"
rm -f "$D"/T.csv.tmp.*

# ---- a completed run ------------------------------------------------------------
"$RUN" simulate "$MODEL" --steps 2 --out "$D/T.csv" >"$W/ok.out" 2>"$W/ok.err"
rc=$?
ok $rc "simulate --steps 2 --out T.csv completes (exit $rc)"
grep -v "^#" "$D/T.csv" | head -n 1 | grep -q '^t,' && ! cmp -s "$D/T.csv" "$W/T.orig"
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
grep -v "^#" "$D/T.csv" | head -n 1 | grep -q '^t,' && [ "$(tmps "$D")" -eq 0 ]
ok $? "analyse replaced T.csv and left no temporary file"

# ---- targets that are not regular files (issue 21) ---------------------------
# a character device or a FIFO is written through (never replaced by a
# regular file), a symbolic link is followed (the link stays, its file is
# written), a dangling link and a directory are refused.  Device nodes need
# root (mknod); without it those checks are skipped.
S="$W/special"
mkdir "$S"
kind() { ls -ld "$1" | cut -c1; }
if mknod "$S/full" c 1 7 2>/dev/null && mknod "$S/null" c 1 3 2>/dev/null; then
  "$RUN" simulate "$MODEL" --steps 2 --out "$S/null" >"$W/sp.out" 2>"$W/sp.err"
  rc=$?
  [ $rc -eq 0 ] && [ "$(kind "$S/null")" = c ] && [ ! -s "$S/null" ]
  ok $? "--out a copy of /dev/null: written through, still a device (exit $rc, kind $(kind "$S/null"))"
  "$RUN" simulate "$MODEL" --steps 2 --out "$S/full" >"$W/sp.out" 2>"$W/sp.err"
  rc=$?
  [ $rc -eq 1 ] && [ "$(kind "$S/full")" = c ] && grep -q 'No space left' "$W/sp.err"
  ok $? "--out a copy of /dev/full: exit 1 with the write error, still a device (exit $rc: $(head -c 100 "$W/sp.err"))"
  "$RUN" animate "$MODEL" --steps 1 --out "$S/null" >/dev/null 2>&1
  rc=$?
  [ $rc -eq 0 ] && [ "$(kind "$S/null")" = c ]
  ok $? "animate --out a copy of /dev/null: still a device (exit $rc)"
else
  n=$((n + 1)); echo "ok $n # SKIP mknod needs root"
  n=$((n + 1)); echo "ok $n # SKIP mknod needs root"
  n=$((n + 1)); echo "ok $n # SKIP mknod needs root"
fi
mkfifo "$S/fifo"
cat "$S/fifo" >"$W/fifo.got" &
cpid=$!
"$RUN" simulate "$MODEL" --steps 2 --out "$S/fifo" >"$W/sp.out" 2>"$W/sp.err"
rc=$?
# the reader ends when the writer closes; if the FIFO was replaced it waits
# for ever: stopped after 10 s
i=0
while kill -0 $cpid 2>/dev/null && [ $i -lt 100 ]; do nap 0.1; i=$((i + 1)); done
kill $cpid 2>/dev/null
wait $cpid
[ $rc -eq 0 ] && [ "$(kind "$S/fifo")" = p ] && grep -v "^#" "$W/fifo.got" | head -n 1 | grep -q '^t,' &&
  [ "$(wc -l <"$W/fifo.got")" -gt 100 ]
ok $? "--out a FIFO: the CSV goes through it to its reader, the FIFO stays (exit $rc, kind $(kind "$S/fifo"), $(wc -l <"$W/fifo.got") lines)"
cp "$W/T.orig" "$S/real.csv"
ln -s real.csv "$S/link.csv"
"$RUN" simulate "$MODEL" --steps 2 --out "$S/link.csv" >"$W/sp.out" 2>"$W/sp.err"
rc=$?
[ $rc -eq 0 ] && [ "$(kind "$S/link.csv")" = l ] && [ "$(readlink "$S/link.csv")" = real.csv ] &&
  grep -v "^#" "$S/real.csv" | head -n 1 | grep -q '^t,'
ok $? "--out a symbolic link: the link stays, the file it names gets the CSV (exit $rc)"
[ "$(ls "$S" | grep -c '\.tmp\.')" -eq 0 ]
ok $? "no temporary file beside the link or its file"
ln -s nowhere/x.csv "$S/dangling.csv"
"$RUN" simulate "$MODEL" --steps 2 --out "$S/dangling.csv" >"$W/sp.out" 2>"$W/sp.err"
rc=$?
[ $rc -eq 1 ] && [ "$(kind "$S/dangling.csv")" = l ] && grep -q 'symbolic link' "$W/sp.err"
ok $? "--out a dangling symbolic link: refused, the link stays (exit $rc: $(head -c 100 "$W/sp.err"))"
if mknod "$S/blk" b 7 250 2>/dev/null; then   # a loop device number nothing uses: never opened
  "$RUN" simulate "$MODEL" --steps 2 --out "$S/blk" >"$W/sp.out" 2>"$W/sp.err"
  rc=$?
  [ $rc -eq 1 ] && [ "$(kind "$S/blk")" = b ] && grep -q 'a block device' "$W/sp.err"
  ok $? "--out a block device: refused, still a device (exit $rc: $(head -c 100 "$W/sp.err"))"
else
  n=$((n + 1)); echo "ok $n # SKIP mknod needs root"
fi
mkdir "$S/dir.csv"
"$RUN" simulate "$MODEL" --steps 2 --out "$S/dir.csv" >"$W/sp.out" 2>"$W/sp.err"
rc=$?
[ $rc -eq 1 ] && [ -d "$S/dir.csv" ] && grep -q 'a directory' "$W/sp.err"
ok $? "--out a directory: refused (exit $rc: $(head -c 100 "$W/sp.err"))"

# ---- fatal signals remove the temporary file (issue 21) ----------------------
# SIGINT, SIGTERM and SIGHUP during simulate and the main job: the process
# dies of the signal, the target is untouched and no T.csv.tmp.* is left.
# (A shell starts background jobs with SIGINT ignored, nohup ignores SIGHUP,
# and an ignored signal stays ignored in mbd-run; env --default-signal gives
# the program the default actions back.  A process that outlives its signal
# by 20 s is killed and the check fails, rather than the test hanging.)
dflt=
env --default-signal=INT,TERM,HUP true 2>/dev/null && dflt="env --default-signal=INT,TERM,HUP"
for sig in INT TERM HUP; do
  for cmd in simulate analyse; do
    if [ "$sig" != TERM ] && [ -z "$dflt" ]; then
      n=$((n + 1)); echo "ok $n # SKIP env --default-signal not available"
      continue
    fi
    cp "$W/T.orig" "$D/T.csv"
    $dflt "$RUN" $cmd "$MODEL" --steps 100000 --out "$D/T.csv" >/dev/null 2>&1 &
    pid=$!
    i=0
    while [ $i -lt 300 ] && [ "$(tmps "$D")" -eq 0 ]; do nap 0.1; i=$((i + 1)); done
    nap 0.5
    kill -$sig "$pid"
    i=0
    while [ $i -lt 200 ] && kill -0 "$pid" 2>/dev/null; do nap 0.1; i=$((i + 1)); done
    if kill -0 "$pid" 2>/dev/null; then kill -9 "$pid"; echo "# $cmd outlived SIG$sig by 20 s: killed"; fi
    wait "$pid"
    st=$?
    [ $i -lt 200 ] || st=0
    pid=
    t=$(tmps "$D")
    [ "$st" -gt 128 ] && [ "$t" -eq 0 ] && cmp -s "$D/T.csv" "$W/T.orig"
    ok $? "$cmd killed by SIG$sig (status $st) leaves no temporary file ($t) and T.csv untouched"
    rm -f "$D"/T.csv.tmp.*
  done
done

# ---- outputs are checked before the work (issue 21) ------------------------
# jobs that would run for hours: each must stop at once (well within the
# timeout) because an output cannot be written, and write nothing
big="--x phi1:0.1:0.3:400 --y phi1':-2:-0.8:400"
early() {   # early STATUS DESCRIPTION COMMAND...: exits STATUS within 60 s, a message naming nodir
  want=$1 what=$2
  shift 2
  ( cd "$W" && timeout 60 "$RUN" "$@" >"$W/early.out" 2>"$W/early.err" )
  rc=$?
  [ $rc -eq "$want" ] && grep -q "nodir\|b\.txt" "$W/early.err" && [ ! -e "$W/basin.csv" ]
  ok $? "$what: exit $rc at once ($(head -c 100 "$W/early.err"))"
}
early 1 "basin --out nodir/b.csv" basin "$MODEL" $big --out nodir/b.csv
early 1 "basin --plot nodir/b.svg" basin "$MODEL" $big --plot nodir/b.svg
early 2 "basin --plot b.txt (an unknown format is a usage error)" basin "$MODEL" $big --plot b.txt
early 1 "sweep --out nodir/s.csv" sweep "$MODEL" --param gamma --from 0.01 --to 0.02 --points 100000 --out nodir/s.csv
early 1 "sweep --plot nodir/s.svg" sweep "$MODEL" --param gamma --from 0.01 --to 0.02 --points 100000 --plot nodir/s.svg
early 1 "analyse --out nodir/w.csv" analyse "$MODEL" --dt 1e-6 --steps 1000000 --out nodir/w.csv
early 1 "fixedpoint --plot nodir/e.svg" fixedpoint "$MODEL" --dt 1e-6 --plot nodir/e.svg
early 1 "animate --out nodir/a.html" animate "$MODEL" --dt 1e-6 --steps 1000000 --out nodir/a.html

echo "1..$n"
