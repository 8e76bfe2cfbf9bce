#!/bin/sh
# tests/cli/mpi.sh — `mbd-run basin` and `mbd-run sweep` over MPI
# (./configure --with-mpi): the cells distributed over 2 ranks by mpirun give
# the serial CSV byte for byte; SIGINT to rank 0 stops every rank cleanly
# (exit 130) and --resume on 3 ranks (an uneven share) completes the file;
# the sweep's points distributed over 2 and 3 ranks give the serial output.
# Without MPI: the serial build refuses to run under a launcher (else skipped).
run="$MBD_BUILDDIR/mbd-run/mbd-run"
# the SIGINT checks time the interpreted engine: no generated code
MBD_CODEGEN=off; export MBD_CODEGEN
model="$MBD_SRCDIR/models/compass.xml"
if ! "$run" --version 2>/dev/null | grep -q '^features:.*mpi'; then
  # A build without MPI started by mpirun (seen in the launcher's
  # variables) refuses with exit 2 instead of running the whole job once per
  # rank, every copy writing the same file; one rank, or no launcher, runs.
  tmp=$(mktemp -d) || exit 1
  trap 'rm -rf "$tmp"' EXIT
  n=0
  ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
  for v in OMPI_COMM_WORLD_SIZE=4 PMI_SIZE=2 PMIX_RANK=0 PMI_RANK=1; do
    env "$v" "$run" simulate "$model" --steps 1 --out "$tmp/T.csv" >"$tmp/out" 2>"$tmp/err"
    rc=$?
    [ $rc = 2 ] && [ ! -e "$tmp/T.csv" ] && [ ! -s "$tmp/out" ] &&
      grep -q "started by an MPI launcher ($v), but this mbd-run was built without MPI" "$tmp/err" &&
      grep -q -- '--with-mpi' "$tmp/err"
    ok $? "serial build under a launcher ($v): refused with exit 2 ($rc), nothing written, reconfigure --with-mpi"
  done
  env OMPI_COMM_WORLD_SIZE=2 "$run" "$model" --steps 1 --out "$tmp/w.csv" >/dev/null 2>&1
  [ $? = 2 ] && [ ! -e "$tmp/w.csv" ]; ok $? "serial build under a launcher: the main job is refused too"
  env OMPI_COMM_WORLD_SIZE=1 OMPI_COMM_WORLD_RANK=0 "$run" simulate "$model" --steps 1 --out "$tmp/T.csv" >/dev/null 2>&1
  [ $? = 0 ] && [ -s "$tmp/T.csv" ]; ok $? "serial build under a launcher of one rank: runs"
  env OMPI_COMM_WORLD_SIZE=4 "$run" --version >/dev/null 2>&1
  ok $? "serial build under a launcher: --version still answers"
  echo "ok $((n + 1)) # SKIP mbd-run built without MPI (./configure --with-mpi)"
  echo "1..$((n + 1))"
  exit 0
fi
mpirun=${MPIRUN:-mpirun}
if ! command -v "$mpirun" >/dev/null 2>&1; then
  echo "ok 1 # SKIP mbd-run was built with MPI, but $mpirun is not installed"
  echo "1..1"
  exit 0
fi
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
# the file without the notes of its record (time, command, output, threads,
# ranks, checksum: they decide no number); same A B: equal apart from them
nonotes() { grep -Ev '^# (features|time|command|model_file|output|threads|mpi_ranks|record_sha256)=' "$1"; }
same() { nonotes "$1" >"$tmp/.same1" && nonotes "$2" >"$tmp/.same2" && cmp -s "$tmp/.same1" "$tmp/.same2"; }
# Open MPI refuses root unless told; oversubscribe: more ranks than cores is fine here
mpiflags="--oversubscribe"
[ "$(id -u)" = 0 ] && mpiflags="$mpiflags --allow-run-as-root"
export OMP_NUM_THREADS=1
mpi() { np=$1; shift; "$mpirun" $mpiflags -n "$np" "$run" "$@"; }

# 6 x 4 cells around the fixed point (v* at the centre of cell (2, 1): converged;
# others fall or stay undecided)
X="phi1:0.1765446889:0.2365446889:6"
Y="phi1':-1.6751631609:-0.9551631609:4"
"$run" basin "$model" --x "$X" --y "$Y" --steps 8 --out "$tmp/serial.csv" >"$tmp/serial.txt" 2>"$tmp/err"
ok $? "serial basin 6 x 4 exits 0"
[ "$(grep -vc '^#' "$tmp/serial.csv")" = 25 ] && grep -q '^2,1,.*,converged,,0$' "$tmp/serial.csv" &&
  grep -q ',fell,' "$tmp/serial.csv" && grep -q ',undecided,' "$tmp/serial.csv"
ok $? "the serial CSV has 24 cells: v*'s cell converged, others fell or are undecided"
mpi 2 basin "$model" --x "$X" --y "$Y" --steps 8 --out "$tmp/mpi2.csv" >"$tmp/mpi2.txt" 2>"$tmp/err2"
ok $? "mpirun -n 2 mbd-run basin exits 0"
same "$tmp/serial.csv" "$tmp/mpi2.csv"; ok $? "2 ranks write the serial CSV byte for byte (but for the record's notes: ranks, command, time)"
grep -qx '# mpi_ranks=2' "$tmp/mpi2.csv" && (cd "$tmp" && "$run" rerun mpi2.csv >rerun.out 2>&1) &&
  grep -q "reproduced: the new result equals mpi2.csv bit for bit (the record aside)" "$tmp/rerun.out" &&
  grep -q "the records differ in mpi_ranks: 2 -> 1" "$tmp/rerun.out"
ok $? "the record notes 2 ranks; rerun (serial) reproduces the cells, only mpi_ranks differs ($(tail -n 1 "$tmp/rerun.out"))"
[ "$(grep -c '^fixed point v\*' "$tmp/mpi2.txt")" = 1 ] && [ "$(grep -c '^written to' "$tmp/mpi2.txt")" = 1 ]
ok $? "only rank 0 prints (one fixed point, one 'written to')"
grep -v '^written to' "$tmp/serial.txt" >"$tmp/s.txt"; grep -v '^written to' "$tmp/mpi2.txt" >"$tmp/m.txt"
cmp -s "$tmp/s.txt" "$tmp/m.txt"; ok $? "the printed v* and class counts equal the serial run's"
ls "$tmp" | grep -q '\.tmp\.' && bad=1 || bad=0; ok $bad "no temporary file is left"

# SIGINT to rank 0 (mpirun itself aborts the job on SIGINT): exit 130, the
# other rank is cancelled too, and --resume over MPI on 3 ranks (160 cells:
# an uneven share, 2 threads each) completes the file.  RK4 at dt = 4e-4 so
# that the 2 ranks need about 2 s: the default dopri cells take 0.05 s, done
# before the SIGINT lands
X="phi1:0.1:0.3:16"; Y="phi1':-2:-0.8:10"
slow="--method rk4 --dt 4e-4"
# shellcheck disable=SC2086
"$run" basin "$model" --x "$X" --y "$Y" $slow --threads 2 --out "$tmp/full.csv" >/dev/null 2>&1
ok $? "serial 16 x 10 basin (30 maps) exits 0"
cat >"$tmp/wrap.sh" <<'EOS'
#!/bin/sh
# rank 0 leaves its pid (exec keeps it) for the test to send SIGINT to;
# line-buffered stdout tells the test when v* is printed (the handler is set)
[ "${OMPI_COMM_WORLD_RANK:-${PMIX_RANK:-$PMI_RANK}}" = 0 ] && echo $$ >"$PIDFILE.tmp" && mv "$PIDFILE.tmp" "$PIDFILE"
if command -v stdbuf >/dev/null 2>&1; then exec stdbuf -oL "$@"; fi
exec "$@"
EOS
chmod +x "$tmp/wrap.sh"
PIDFILE="$tmp/pid"; export PIDFILE
# shellcheck disable=SC2086
"$mpirun" $mpiflags -x PIDFILE -n 2 "$tmp/wrap.sh" "$run" basin "$model" --x "$X" --y "$Y" $slow --threads 1 \
  --out "$tmp/part.csv" >"$tmp/int.txt" 2>"$tmp/int.err" &
pid=$!
i=0
while ! grep -q '^cells:' "$tmp/int.txt" 2>/dev/null && [ $i -lt 600 ]; do sleep 0.05; i=$((i + 1)); done
sleep 0.5
[ -s "$tmp/pid" ] && kill -INT "$(cat "$tmp/pid")"
wait $pid
st=$?
[ $st = 130 ]; ok $? "SIGINT to rank 0: mpirun exits 130 (got $st)"
grep -q "interrupted" "$tmp/int.err"; ok $? "rank 0 says it was interrupted"
nonotes "$tmp/full.csv" >"$tmp/full.nn"
nonotes "$tmp/part.csv" >"$tmp/part.nn"
[ "$(grep -vc '^#' "$tmp/part.csv")" = 161 ] && awk -F, 'NR == FNR { a[FNR] = $0; next } $5 != "not-computed" && a[FNR] != $0 { bad = 1 } END { exit bad }' "$tmp/full.nn" "$tmp/part.nn"
ok $? "the partial CSV has every cell; those done equal the serial run"
awk -F, '/^#/ { next } $5 == "not-computed" { c[($2 * 16 + $1) % 2]++ } END { exit !(c[0] > 0 && c[1] > 0) }' "$tmp/part.csv"
ok $? "cells of both ranks are left not-computed (rank 1 was cancelled too)"
# shellcheck disable=SC2086
OMP_NUM_THREADS=2 mpi 3 basin "$model" --x "$X" --y "$Y" $slow --out "$tmp/part.csv" --resume >/dev/null 2>&1
ok $? "mpirun -n 3 --resume of the interrupted file exits 0"
same "$tmp/full.csv" "$tmp/part.csv"; ok $? "interrupted + --resume over MPI equals the serial file byte for byte"
ls "$tmp" | grep -q '\.tmp\.' && bad=1 || bad=0; ok $bad "no temporary file is left after SIGINT"

# an error on every rank (unknown variable) is one clean failure, not a hang
mpi 2 basin "$model" --x "foo:0:1:2" --y "$Y" --out "$tmp/bad.csv" >/dev/null 2>"$tmp/err5"
[ $? != 0 ] && grep -q "not an independent variable" "$tmp/err5" && [ ! -e "$tmp/bad.csv" ]
ok $? "a usage error under mpirun fails without writing a file"

# the sweep: the points of each block over the ranks
sw="sweep $model --param gamma --from 0.005 --to 0.03 --points 12"
# shellcheck disable=SC2086
"$run" $sw --block 3 --threads 1 --out "$tmp/sw0.csv" >"$tmp/sw0.txt" 2>/dev/null
ok $? "serial sweep (12 points, blocks of 3) exits 0"
# shellcheck disable=SC2086
mpi 3 $sw --block 3 --out "$tmp/sw3.csv" >"$tmp/sw3.txt" 2>/dev/null
same "$tmp/sw0.csv" "$tmp/sw3.csv" && cmp -s "$tmp/sw0.txt" "$tmp/sw3.txt"
ok $? "mpirun -n 3 sweep writes the serial CSV and table byte for byte"
# shellcheck disable=SC2086
mpi 2 $sw --block 3 --out "$tmp/sw2.csv" >/dev/null 2>&1
same "$tmp/sw0.csv" "$tmp/sw2.csv"; ok $? "mpirun -n 2 with blocks of 3 (an uneven share) too"
# shellcheck disable=SC2086
mpi 2 $sw --arclength >/dev/null 2>"$tmp/err"
[ $? != 0 ] && grep -q "not distributed" "$tmp/err"; ok $? "--arclength under mpirun is refused"
echo "1..$n"
