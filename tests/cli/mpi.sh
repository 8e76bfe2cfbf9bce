#!/bin/sh
# tests/cli/mpi.sh — `mbd-run basin`, `sweep` and `mfpt` over MPI
# (./configure --with-mpi): the cells distributed over 2 ranks by mpirun give
# the serial CSV byte for byte; SIGINT to rank 0 stops every rank cleanly
# (exit 130) and --resume on 3 ranks (an uneven share) completes the file;
# the sweep's points distributed over 2 and 3 ranks give the serial output;
# mfpt's walkers and chain states over 2 and 3 ranks give the serial output
# (both methods), and SIGINT to rank 0 stops every rank (exit 130); the gsn
# parameter study's values over 2 and 3 ranks give the serial CSV, text and
# JSON, SIGINT to rank 0 leaves the values done (exit 130) and --resume on 3
# ranks completes the serial file.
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
nonotes() { grep -Ev '^# (features|codegen|time|command|model_file|output|threads|mpi_ranks|record_sha256)=' "$1"; }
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
# an uneven share, 2 threads each) completes the file.  RK4 at dt = 1e-4 so
# that the 2 ranks need a few seconds (at 4e-4 the reduced equations finished
# before the SIGINT landed): the default dopri cells take 0.05 s, done
# before the SIGINT lands
X="phi1:0.1:0.3:16"; Y="phi1':-2:-0.8:10"
slow="--method rk4 --dt 1e-4"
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

# mfpt: the walkers (blocks of 64) and the chain's states over the ranks.
# The rimless wheel, both methods at two sigmas: 200 walkers (an uneven
# share of 4 blocks on 3 ranks, the last block part full), 12 x 6 states
mf="mfpt $MBD_SRCDIR/models/rimless.xml --sigma 0.02,0.04 --walkers 200 --pilot 50 --cells 12 --heights 6"
# shellcheck disable=SC2086
"$run" $mf --threads 1 --format csv --out "$tmp/mf0.csv" >/dev/null 2>"$tmp/err"
ok $? "serial mfpt (both methods, two sigmas) exits 0"
[ "$(grep -vc '^#' "$tmp/mf0.csv")" = 3 ] && grep -Eq '^0.04,[0-9.]+,.*,[0-9.]+,72$' "$tmp/mf0.csv"
ok $? "the serial mfpt CSV has both estimates at both sigmas"
for np in 2 3; do
  # shellcheck disable=SC2086
  mpi $np $mf --format csv --out "$tmp/mf$np.csv" >"$tmp/mf$np.txt" 2>"$tmp/err"
  ok $? "mpirun -n $np mbd-run mfpt exits 0"
  same "$tmp/mf0.csv" "$tmp/mf$np.csv" && grep -qx "# mpi_ranks=$np" "$tmp/mf$np.csv"
  ok $? "$np ranks write the serial mfpt CSV byte for byte (but for the record's notes)"
  [ ! -s "$tmp/mf$np.txt" ]; ok $? "CSV to a file: no rank prints ($np ranks)"
done
(cd "$tmp" && "$run" rerun mf3.csv >rerun.out 2>&1) &&
  grep -q "reproduced: the new result equals mf3.csv bit for bit (the record aside)" "$tmp/rerun.out" &&
  grep -q "the records differ in mpi_ranks: 3 -> (none)" "$tmp/rerun.out"
ok $? "rerun (serial) reproduces the 3 ranks' mfpt CSV, only mpi_ranks differs"
# the compass walker's chain in 3 dimensions (6^3 x 4 states), the text output
mc="mfpt $model --sigma 0.002 --walkers 130 --max-steps 200 --pilot 50 --cells 6 --heights 4"
# shellcheck disable=SC2086
"$run" $mc --threads 1 >"$tmp/mc0.txt" 2>/dev/null && grep -q '^  Markov chain: MFPT' "$tmp/mc0.txt"
ok $? "serial mfpt of the compass walker exits 0"
for np in 2 3; do
  # shellcheck disable=SC2086
  mpi $np $mc >"$tmp/mc$np.txt" 2>/dev/null && cmp -s "$tmp/mc0.txt" "$tmp/mc$np.txt"
  ok $? "mpirun -n $np mfpt of the compass walker prints the serial text byte for byte"
done
# the JSON without the record's notes that differ (time, ranks, checksum)
jnotes() { sed -e 's/"time": "[^"]*"//' -e 's/"mpi_ranks": "[^"]*", //' -e 's/"record_sha256": "[^"]*"//' "$1"; }
# shellcheck disable=SC2086
mpi 2 $mc --method mc --format json >"$tmp/mj2.json" 2>/dev/null &&
  "$run" $mc --method mc --format json >"$tmp/mj0.json" 2>/dev/null && grep -q '"mpi_ranks": "2"' "$tmp/mj2.json" &&
  jnotes "$tmp/mj0.json" >"$tmp/mj0.nn" && jnotes "$tmp/mj2.json" >"$tmp/mj2.nn" && cmp -s "$tmp/mj0.nn" "$tmp/mj2.nn"
ok $? "mpirun -n 2 mfpt --method mc --format json: the serial JSON (but for the record's notes)"

# SIGINT to rank 0 during a long Monte Carlo run (20000 walkers by RK4: minutes
# of work a rank): every rank stops within a block, exit 130, nothing written
rm -f "$tmp/pid"
# shellcheck disable=SC2086
"$mpirun" $mpiflags -x PIDFILE -n 2 "$tmp/wrap.sh" "$run" mfpt "$model" --sigma 0.001 --walkers 20000 --max-steps 50 \
  --method mc --integrator rk4 --dt 4e-4 --threads 1 --out "$tmp/mint.txt" >/dev/null 2>"$tmp/mint.err" &
pid=$!
i=0
while [ ! -s "$tmp/pid" ] && [ $i -lt 600 ]; do sleep 0.05; i=$((i + 1)); done
sleep 3   # the model loaded, v* found, the handler set: the walks have begun
[ -s "$tmp/pid" ] && kill -INT "$(cat "$tmp/pid")"
i=0
while kill -0 $pid 2>/dev/null && [ $i -lt 1200 ]; do sleep 0.05; i=$((i + 1)); done
if kill -0 $pid 2>/dev/null; then
  kill -TERM $pid
  late=1
else late=0; fi
wait $pid
st=$?
[ $late = 0 ] && [ $st = 130 ]
ok $? "SIGINT to rank 0 of mfpt: every rank stops within a minute, mpirun exits 130 (got $st)"
[ "$(grep -c "interrupted: nothing written" "$tmp/mint.err")" = 1 ] && [ ! -e "$tmp/mint.txt" ]
ok $? "rank 0 says it was interrupted, once; no file written"
ls "$tmp" | grep -q '\.tmp\.' && bad=1 || bad=0; ok $bad "no temporary file is left after SIGINT of mfpt"

# gsn along a parameter: the fixed points on rank 0 (serially, the secant),
# value i's GSN and bisections on rank i % size
gs="gsn $model --param gamma --from 0.0075 --to 0.0125 --points 5 --survivable"
# shellcheck disable=SC2086
"$run" $gs --threads 1 --format csv --out "$tmp/gs0.csv" >/dev/null 2>"$tmp/err"
ok $? "serial gsn study (5 values, the steps down and up) exits 0"
for np in 2 3; do
  # shellcheck disable=SC2086
  mpi $np $gs --format csv --out "$tmp/gs$np.csv" >"$tmp/gs$np.txt" 2>"$tmp/err"
  ok $? "mpirun -n $np mbd-run gsn --param exits 0"
  same "$tmp/gs0.csv" "$tmp/gs$np.csv" && grep -qx "# mpi_ranks=$np" "$tmp/gs$np.csv" && [ ! -s "$tmp/gs$np.txt" ]
  ok $? "$np ranks write the serial gsn CSV byte for byte (but for the record's notes); no rank prints"
done
# shellcheck disable=SC2086
"$run" $gs >"$tmp/gt0.txt" 2>/dev/null && mpi 3 $gs >"$tmp/gt3.txt" 2>/dev/null && cmp -s "$tmp/gt0.txt" "$tmp/gt3.txt"
ok $? "mpirun -n 3 gsn --param prints the serial table byte for byte"
# shellcheck disable=SC2086
mpi 2 $gs --format json >"$tmp/gj2.json" 2>/dev/null && "$run" $gs --format json >"$tmp/gj0.json" 2>/dev/null &&
  jnotes "$tmp/gj0.json" >"$tmp/gj0.nn" && jnotes "$tmp/gj2.json" >"$tmp/gj2.nn" && cmp -s "$tmp/gj0.nn" "$tmp/gj2.nn"
ok $? "mpirun -n 2 gsn --param --format json: the serial JSON (but for the record's notes)"
mpi 2 gsn "$model" --out "$tmp/g1.txt" >/dev/null 2>"$tmp/err"
[ $? != 0 ] && grep -q "only a parameter study (--param) is distributed" "$tmp/err" && [ ! -e "$tmp/g1.txt" ]
ok $? "a single gsn under mpirun is refused, nothing written"

# SIGINT to rank 0 mid-study (RK4 at dt = 4e-4: about 0.8 s of work a
# value, 4 values a rank) after half of rank 0's work (a quarter of the
# serial run's clock ticks, /proc/PID/stat fields 14 and 15, whatever the
# machine's load); then --resume on 3 ranks (another share) completes it
slow="--param gamma --from 0.0075 --to 0.0125 --points 8 --survivable --method rk4 --dt 4e-4 --format csv"
ticks() { awk '$3 != "Z" { print $14 + $15 }' "/proc/$1/stat" 2>/dev/null; }
# shellcheck disable=SC2086
"$run" gsn "$model" $slow --threads 1 --out "$tmp/gfull.csv" >/dev/null 2>&1 &
pid=$!
T=0
while t=$(ticks $pid) && [ -n "$t" ]; do T=$t; sleep 0.05; done
wait $pid
ok $? "serial gsn study (8 values, RK4) exits 0 ($T clock ticks)"
rm -f "$tmp/pid"
# shellcheck disable=SC2086
"$mpirun" $mpiflags -x PIDFILE -n 2 "$tmp/wrap.sh" "$run" gsn "$model" $slow --threads 1 --out "$tmp/gpart.csv" \
  >/dev/null 2>"$tmp/gint.err" &
pid=$!
i=0
while [ ! -s "$tmp/pid" ] && [ $i -lt 600 ]; do sleep 0.05; i=$((i + 1)); done
r0=$(cat "$tmp/pid" 2>/dev/null)
i=0
while [ -n "$r0" ] && t=$(ticks "$r0") && [ -n "$t" ] && [ "$t" -lt $((T / 4)) ] && [ $i -lt 2400 ]; do
  sleep 0.05
  i=$((i + 1))
done
[ -n "$r0" ] && kill -INT "$r0"
wait $pid
st=$?
[ $st = 130 ] && grep -q "interrupted: [0-9] of 8 values computed" "$tmp/gint.err"
ok $? "SIGINT to rank 0 of gsn: mpirun exits 130 ($st), rank 0 says how many values are done"
nonotes "$tmp/gfull.csv" >"$tmp/gfull.nn"
nonotes "$tmp/gpart.csv" >"$tmp/gpart.nn"
[ "$(grep -vc '^#' "$tmp/gpart.csv")" = 9 ] && grep -q ',not-computed,' "$tmp/gpart.csv" &&
  awk -F, 'NR == FNR { a[FNR] = $0; next } $2 != "not-computed" && a[FNR] != $0 { bad = 1 } END { exit bad }' "$tmp/gfull.nn" "$tmp/gpart.nn"
ok $? "the partial CSV has every value, $(grep -c ',not-computed,' "$tmp/gpart.csv") not computed; those done equal the serial run"
# shellcheck disable=SC2086
mpi 3 gsn "$model" $slow --out "$tmp/gpart.csv" --resume >/dev/null 2>&1
ok $? "mpirun -n 3 gsn --resume of the interrupted file exits 0"
same "$tmp/gfull.csv" "$tmp/gpart.csv"; ok $? "interrupted + --resume over MPI equals the serial gsn file byte for byte"
ls "$tmp" | grep -q '\.tmp\.' && bad=1 || bad=0; ok $bad "no temporary file is left after SIGINT of gsn"
echo "1..$n"
