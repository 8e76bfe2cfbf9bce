#!/bin/sh
# tests/cli/octave.sh — the Octave binding (libmbd/bindings/octave): runs
# tests/octave/test_mbd.m with octave-cli (the paper's numbers and every
# misuse), then Ctrl-C: a long mbd_simulate interrupted by SIGINT ends with
# the error mbd:interrupted, promptly, and Octave goes on.  TAP.  Skipped
# when the binding is not built (no mkoctfile/octave-cli, --without-octave)
# and in the sanitizer build.  `make installcheck` runs it on the installed
# binding: MBD_OCTAVE_DIR (its .m and .mex files) and MBD_COMPASS set.
: "${MBD_SRCDIR:?}" "${MBD_BUILDDIR:?}"
if [ "${MBD_SANITIZERS:-no}" = yes ]; then
  echo "1..0 # SKIP the sanitizer build (octave-cli would need the ASan runtime preloaded)"
  exit 0
fi
if [ -n "${MBD_OCTAVE_DIR:-}" ]; then
  path="$MBD_OCTAVE_DIR"
  mex="$MBD_OCTAVE_DIR/mbd_mex.mex"
else
  path="$MBD_SRCDIR/libmbd/bindings/octave:$MBD_BUILDDIR/libmbd/bindings/octave"
  mex="$MBD_BUILDDIR/libmbd/bindings/octave/mbd_mex.mex"
  LD_LIBRARY_PATH="$MBD_BUILDDIR/libmbd/.libs${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  export LD_LIBRARY_PATH
fi
compass="${MBD_COMPASS:-$MBD_SRCDIR/models/compass.xml}"
if ! command -v octave-cli >/dev/null 2>&1; then
  echo "1..0 # SKIP no octave-cli (Debian: apt-get install octave octave-dev, then configure again)"
  exit 0
fi
if [ ! -f "$mex" ]; then
  echo "1..0 # SKIP the Octave binding is not built ($mex: configured --without-octave or without mkoctfile)"
  exit 0
fi
W=$(mktemp -d "${TMPDIR:-/tmp}/mbd-octave.XXXXXX") || exit 1
trap 'rm -rf "$W"' EXIT INT TERM
cd "$W" || exit 1
oct() { HOME="$W" octave-cli --norc --no-history --quiet "$@"; }
q() { printf "'%s'" "$(printf '%s' "$1" | sed "s/'/''/g")"; }
paths=$(printf '%s\n' "$path" | tr ':' '\n' | while read -r d; do printf 'addpath (%s); ' "$(q "$d")"; done)
paths="$paths addpath ($(q "$MBD_SRCDIR/tests/octave"));"

oct --eval "$paths test_mbd ($(q "$compass"), $(q "$MBD_SRCDIR"));" >"$W/out" 2>"$W/err"
rc=$?
cat "$W/out"
n=$(grep -c '^\(not \)\{0,1\}ok ' "$W/out")
fails=$(grep -c '^not ok ' "$W/out")
ok() { n=$((n + 1)); if [ "$1" -eq 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fails=$((fails + 1)); fi; }
[ "$rc" -eq 0 ] && grep -q '^# test_mbd.m: the end$' "$W/out"
ok $? "test_mbd.m ran to its end: octave-cli exit status $rc, $n checks"
if [ "$rc" -ne 0 ] || [ "$fails" -gt 0 ]; then sed 's/^/# stderr: /' "$W/err" | head -n 20; fi

# doc/octave.md's session: its >> lines run from the top of the source tree
# print its other lines
awk '/^<!-- octave-session/ { on = 1; next } on && /^```/ { if (blk) exit; blk = 1; next } blk' \
  "$MBD_SRCDIR/doc/octave.md" >"$W/session"
sed -n 's/^>> //p' "$W/session" >"$W/session.m"
grep -v '^>> ' "$W/session" >"$W/session.want"
oct --eval "$paths cd ($(q "$MBD_SRCDIR")); source ($(q "$W/session.m"));" >"$W/session.got" 2>"$W/session.err"
rc=$?
[ "$rc" -eq 0 ] && [ -s "$W/session.want" ] && cmp -s "$W/session.want" "$W/session.got"
ok $? "doc/octave.md: the session prints what it shows ($(wc -l <"$W/session.m") commands, exit status $rc)"
if ! cmp -s "$W/session.want" "$W/session.got"; then diff "$W/session.want" "$W/session.got" | sed 's/^/# /' | head -n 20; fi

# Ctrl-C: a run of 10^4 s (minutes of work) polls Octave's interrupt flag
# between samples; SIGINT a moment after it starts must end it at once.  A
# background job of a script starts with SIGINT ignored: env gives it back.
if ! env --default-signal=INT true 2>/dev/null; then
  ok 0 "# SKIP env --default-signal is missing: Ctrl-C is not tested"
  ok 0 "# SKIP env --default-signal is missing: Ctrl-C is not tested"
  echo "1..$n"
  [ "$fails" -eq 0 ]
  exit
fi
HOME="$W" env --default-signal=INT octave-cli --norc --no-history --quiet --eval "$paths m = mbd_load ($(q "$compass")); printf ('started\n'); fflush (stdout);
  tic; try, mbd_simulate (m, 'steps', 0, 't_end', 1e4, 'max_samples', 1e6); printf ('no error\n');
  catch e, printf ('%s after %.2f s\n', e.identifier, toc); end
  v = mbd_fixedpoint (m, [0.15; -1; -1]); printf ('then phi1 = %.10f\n', v(1)); mbd_free (m);" \
  >"$W/int.out" 2>"$W/int.err" &
pid=$!
i=0
while [ $i -lt 300 ] && ! grep -q started "$W/int.out" 2>/dev/null; do sleep 0.1; i=$((i + 1)); done
sleep 0.3
kill -INT $pid 2>/dev/null
wait $pid
rc=$?
grep -q '^mbd:interrupted after' "$W/int.out"
ok $? "SIGINT during mbd_simulate: the error mbd:interrupted ($(grep -v started "$W/int.out" | head -n 1))"
grep -q '^then phi1 = 0.2015446889$' "$W/int.out" && [ "$rc" -eq 0 ]
ok $? "Octave goes on after the interrupt: the next call works (exit status $rc)"
# ... and during mbd_fixedpoint, through the C API's cancel hook: at
# dt = 1e-6 each trial step of Newton takes seconds of integration
HOME="$W" env --default-signal=INT octave-cli --norc --no-history --quiet --eval "$paths
  m = mbd_load ($(q "$compass")); mbd_set_option (m, 'dt', 1e-6); printf ('started\n'); fflush (stdout);
  tic; try, mbd_fixedpoint (m, [0.15; -1; -1]); printf ('no error\n');
  catch e, printf ('%s after %.2f s: %s\n', e.identifier, toc, e.message); end
  mbd_set_option (m, 'dt', 1e-3); v = mbd_fixedpoint (m, [0.15; -1; -1]); printf ('then phi1 = %.10f\n', v(1));
  mbd_free (m);" >"$W/fp.out" 2>"$W/fp.err" &
pid=$!
i=0
while [ $i -lt 300 ] && ! grep -q started "$W/fp.out" 2>/dev/null; do sleep 0.1; i=$((i + 1)); done
sleep 0.5
kill -INT $pid 2>/dev/null
wait $pid
rc=$?
grep -q '^mbd:interrupted after' "$W/fp.out" && grep -q '^then phi1 = 0.2015446889$' "$W/fp.out" && [ "$rc" -eq 0 ]
ok $? "SIGINT during mbd_fixedpoint: mbd:interrupted, then the model works ($(grep -v started "$W/fp.out" | head -n 1))"
# ... and during mbd_sweep (5000 points, a few minutes): between points
HOME="$W" env --default-signal=INT octave-cli --norc --no-history --quiet --eval "$paths
  m = mbd_load ($(q "$compass")); printf ('started\n'); fflush (stdout);
  tic; try, mbd_sweep (m, 'gamma', 0.005, 0.015, 5000, [0.15; -1; -1]); printf ('no error\n');
  catch e, printf ('%s after %.2f s: %s\n', e.identifier, toc, e.message); end
  printf ('gamma = %g\n', mbd_params (m).gamma); mbd_free (m);" >"$W/sw.out" 2>"$W/sw.err" &
pid=$!
i=0
while [ $i -lt 300 ] && ! grep -q started "$W/sw.out" 2>/dev/null; do sleep 0.1; i=$((i + 1)); done
sleep 0.5
kill -INT $pid 2>/dev/null
wait $pid
rc=$?
grep -q '^mbd:interrupted after' "$W/sw.out" && grep -q '^gamma = 0.01$' "$W/sw.out" && [ "$rc" -eq 0 ]
ok $? "SIGINT during mbd_sweep: mbd:interrupted, the parameter as it was ($(grep -v started "$W/sw.out" | head -n 1))"
echo "1..$n"
[ "$fails" -eq 0 ]
