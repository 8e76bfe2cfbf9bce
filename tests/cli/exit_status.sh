#!/bin/sh
# tests/cli/exit_status.sh — every subcommand's exit status against the man
# page's EXIT STATUS (doc/mbd-run.1): 0 on success, 1 on an error (a model
# file that is missing or bad, a sweep that finds no fixed point), 2 on bad
# usage (an unknown option, a bad value, --set without a name or a value or
# with a name that is no parameter or a value that is no expression of the
# parameters, --steps 0, a --dt or --tol that cannot
# finish, a --format the command does not write), 3 when a simulation ends
# before the requested steps (a fall, a slip, or the --tmax limit: outcome
# "time-limit", also before the first step) — simulate, plot and animate
# alike.  TAP; POSIX sh.

: "${MBD_SRCDIR:?}" "${MBD_BUILDDIR:?}"
RUN="$MBD_BUILDDIR/mbd-run/mbd-run"
MODEL="$MBD_SRCDIR/models/compass.xml"
W=$(mktemp -d "${TMPDIR:-/tmp}/mbd-exit.XXXXXX") || exit 1
trap 'rm -rf "$W"' EXIT INT TERM
cd "$W" || exit 1

n=0
ok() {   # ok CONDITION-STATUS DESCRIPTION
  n=$((n + 1))
  if [ "$1" -eq 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi
}
# st WANT DESCRIPTION ARGS...: mbd-run ARGS exits WANT (stdout in out, stderr in err)
st() {
  want=$1 what=$2
  shift 2
  "$RUN" "$@" >"$W/out" 2>"$W/err"
  got=$?
  [ "$got" = "$want" ]
  ok $? "$what: exit $want (got $got)"
  [ "$got" = "$want" ] || sed 's/^/# /' "$W/err" | head -n 5
}

AT="0.2015446889,-1.4051631609,-1.1204588166"   # compass.xml's fixed point
BX="phi1:0.2:0.3:2"
BY="phi1':-1.2:-1.0:2"
FALL="gamma=-0.05"   # uphill: the stance foot pulls (liftoff="fail"): lost-contact
SLIPM="$MBD_SRCDIR/tests/models/fr-compass.xml"   # mu_f below the heel strike's 0.1664: slip

# ---- 0: success --------------------------------------------------------------
st 0 "--help" --help
st 0 "--version" --version
st 0 "info" info "$MODEL"
st 0 "simulate --steps 1" simulate "$MODEL" --steps 1
st 0 "fixedpoint" fixedpoint "$MODEL"
st 0 "stability --at v*" stability "$MODEL" --at "$AT"
st 0 "sweep (2 points)" sweep "$MODEL" --param gamma --from 0.009 --to 0.01 --points 2
st 0 "basin (2 x 2 cells)" basin "$MODEL" --x "$BX" --y "$BY" --steps 2 --out "$W/b.csv"
st 0 "plot --steps 1" plot "$MODEL" --steps 1 --out "$W/plots"
st 0 "animate --steps 1" animate "$MODEL" --steps 1 --out "$W/a.html"
st 0 "the main job --steps 1" "$MODEL" --steps 1 --out "$W/walk.csv"

# ---- 2: bad usage, for every subcommand ------------------------------------
st 2 "an unknown command" frobnicate "$MODEL"
st 2 "an unknown option of the main job" "$MODEL" --frobnicate
for cmd in info simulate fixedpoint stability sweep basin plot animate; do
  case $cmd in
    stability) extra="--at $AT" ;;
    sweep) extra="--param gamma --from 0.009 --to 0.01 --points 2" ;;
    basin) extra="--x $BX --y $BY --steps 2 --out $W/b2.csv" ;;
    plot) extra="--steps 1 --out $W/plots2" ;;
    animate) extra="--steps 1 --out $W/a2.html" ;;
    simulate) extra="--steps 1" ;;
    *) extra="" ;;
  esac
  # shellcheck disable=SC2086
  {
    st 2 "$cmd: an unknown option" $cmd "$MODEL" $extra --frobnicate
    st 2 "$cmd --set gamma= (no value)" $cmd "$MODEL" $extra --set gamma=
    st 2 "$cmd --set =1 (no name)" $cmd "$MODEL" $extra --set =1
    st 2 "$cmd --set nosuch=1 (no such parameter)" $cmd "$MODEL" $extra --set nosuch=1
    grep -q "no parameter named 'nosuch'" "$W/err"
    ok $? "$cmd --set nosuch=1: the message names the parameter"
  }
done
st 2 "simulate --set gamma=0.0.1 (a value that does not parse)" simulate "$MODEL" --steps 1 --set gamma=0.0.1
grep -q "compass.xml:10: element param (value from --set): .*malformed number '0.0.1'" "$W/err"
ok $? "simulate --set gamma=0.0.1: the message gives gamma's line and the fault"
st 2 "simulate --set gamma=abc (a name that is no parameter)" simulate "$MODEL" --steps 1 --set gamma=abc
st 0 "simulate --set gamma=l/40 (an expression of the parameters)" simulate "$MODEL" --steps 1 --set gamma=l/40
for a in "--set gamma=" "--set =1" "--set nosuch=1" "--steps 0" "--dt 1e-300" "--dt 0"; do
  # shellcheck disable=SC2086
  st 2 "the main job $a" "$MODEL" $a --out "$W/walk2.csv"
done
for cmd in simulate plot animate; do
  # shellcheck disable=SC2086
  {
    st 2 "$cmd --steps 0 (no 'no limit')" $cmd "$MODEL" --steps 0 --out "$W/x0"
    st 2 "$cmd --steps 1000001" $cmd "$MODEL" --steps 1000001 --out "$W/x1"
    st 2 "$cmd --dt 1e-300 (RK4 would never finish)" $cmd "$MODEL" --steps 1 --dt 1e-300 --out "$W/x2"
    st 2 "$cmd --method dopri --dt 1e-300" $cmd "$MODEL" --steps 1 --method dopri --dt 1e-300 --out "$W/x3"
    st 2 "$cmd --method dopri --tol 1e-300" $cmd "$MODEL" --steps 1 --method dopri --tol 1e-300 --out "$W/x4"
  }
done
grep -q 'expected 1e-15 <= tol <= 1e-2' "$W/err"
ok $? "the --tol message gives the range"
st 2 "fixedpoint --dt 1e-7" fixedpoint "$MODEL" --dt 1e-7
grep -q 'expected 1e-06 <= dt <= 1' "$W/err"
ok $? "fixedpoint --dt 1e-7: the message gives the range"
st 2 "sweep --dt 1e-7" sweep "$MODEL" --dt 1e-7 --param gamma --from 0.009 --to 0.01 --points 2
st 2 "sweep --tol 1e-16" sweep "$MODEL" --tol 1e-16 --param gamma --from 0.009 --to 0.01 --points 2
st 2 "fixedpoint --format csv (it writes text or json)" fixedpoint "$MODEL" --format csv
[ ! -s "$W/out" ]
ok $? "fixedpoint --format csv prints nothing on stdout"
st 2 "stability --format csv" stability "$MODEL" --at "$AT" --format csv
st 2 "simulate --format csv" simulate "$MODEL" --format csv
st 2 "plot --format html" plot "$MODEL" --format html
st 2 "stability without --at" stability "$MODEL"

# ---- 1: errors ---------------------------------------------------------------
for cmd in info simulate fixedpoint plot animate; do
  st 1 "$cmd of a missing model file" $cmd "$W/nosuch.xml"
done
st 1 "stability of a missing model file" stability "$W/nosuch.xml" --at "$AT"
st 1 "sweep of a missing model file" sweep "$W/nosuch.xml" --param gamma --from 0 --to 1
st 1 "basin of a missing model file" basin "$W/nosuch.xml" --x "$BX" --y "$BY"
st 1 "the main job of a missing model file" "$W/nosuch.xml"
st 1 "sweep in which no point has a fixed point" sweep "$MODEL" --param gamma --from -0.05 --to -0.04 \
  --points 2 --max-iter 3
grep -q 'no fixed point was found at any of the 2 points' "$W/err"
ok $? "sweep without any fixed point says so"

# ---- 3: the run ends before the requested steps ----------------------------
st 3 "simulate --steps 3 --tmax 1.0 (2 steps in 1 s)" simulate "$MODEL" --steps 3 --tmax 1.0
grep -q '^outcome: time-limit at t = 1.000000 s after 2 steps' "$W/out"
ok $? "simulate --tmax: the outcome is time-limit, not completed"
st 3 "simulate --tmax 0.2 (before the first step)" simulate "$MODEL" --steps 1 --tmax 0.2
grep -q '^outcome: time-limit at t = 0.200000 s after 0 steps' "$W/out"
ok $? "simulate --tmax before the first step: time-limit after 0 steps"
st 3 "simulate --tmax, JSON" simulate "$MODEL" --steps 3 --tmax 1.0 --format json
grep -q '"outcome": "time-limit"' "$W/out"
ok $? "simulate --tmax: JSON outcome time-limit"
st 0 "simulate --steps 2 --tmax 1.0 (the steps come first)" simulate "$MODEL" --steps 2 --tmax 1.0
grep -q '^outcome: completed' "$W/out"
ok $? "the steps reached before --tmax: completed"
st 3 "simulate of a fall" simulate "$MODEL" --set "$FALL" --steps 2
st 3 "plot of a fall" plot "$MODEL" --set "$FALL" --steps 2 --out "$W/fall"
[ -s "$W/fall/walk.svg" ]
ok $? "plot of a fall still draws the panels"
grep -q 'lost-contact' "$W/out"
ok $? "plot of a fall prints the outcome"
st 3 "plot cut by --tmax" plot "$MODEL" --steps 3 --tmax 0.5 --out "$W/tm"
st 3 "animate of a fall" animate "$MODEL" --set "$FALL" --steps 2 --out "$W/fall.html"
[ -s "$W/fall.html" ]
ok $? "animate of a fall still writes the page"
st 3 "animate cut by --tmax" animate "$MODEL" --steps 3 --tmax 0.5 --out "$W/tm.html"
st 3 "simulate of a slip" simulate "$SLIPM" --set mu_f=0.16 --steps 2
grep -q '^outcome: slip of foot2 at t = 0.450117 s' "$W/out"
ok $? "simulate of a slip names the contact and the time"
st 3 "plot of a slip" plot "$SLIPM" --set mu_f=0.16 --steps 2 --out "$W/slip"
st 0 "simulate with mu above the need" simulate "$SLIPM" --set mu_f=0.2 --steps 2
st 1 "a negative mu (the model's error)" simulate "$SLIPM" --set mu_f=-0.1 --steps 2
grep -q 'fr-compass.xml:[0-9]*: .*foot1.*mu' "$W/err"
ok $? "a negative mu names the file, the line and the contact"

echo "1..$n"
