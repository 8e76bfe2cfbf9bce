#!/bin/sh
# tests/cli/plot.sh — `mbd-run plot` (the Figure 4 panels) for the walking
# models in SVG, PNG and PDF, and the eigenvalue plot of
# `stability --plot` / `fixedpoint --plot`.
run="$MBD_BUILDDIR/mbd-run/mbd-run"
models="$MBD_SRCDIR/models"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
panels="angles velocities hip forces clearance energy walk"

# all panel files exist and are non-empty: all_files DIR EXT
all_files() {
  for p in $panels; do [ -s "$1/$p.$2" ] || return 1; done
  return 0
}
# the 8-byte PNG signature
is_png() { [ "$(od -An -tx1 -N8 "$1" | tr -d ' \n')" = 89504e470d0a1a0a ]; }
# file size in bytes
size() { wc -c <"$1" | tr -d ' '; }

for name in compass simplest goswami roundfoot-hipmass hipspring asymmetric; do
  model="$models/$name.xml"
  out="$tmp/$name"
  "$run" plot "$model" --steps 3 --out "$out" >"$tmp/out" 2>"$tmp/err"
  ok $? "$name: plot exits 0"
  all_files "$out" svg; ok $? "$name: the seven SVG panels are written and non-empty"
  grep -q '<svg' "$out/walk.svg" && grep -q '</svg>' "$out/walk.svg"; ok $? "$name: walk.svg is a complete SVG document"
  # the coordinate names from the model, as `info` lists them
  names=$("$run" info "$model" | sed -n 's/^generalized coordinates ([0-9]*): //p')
  [ -n "$names" ]; ok $? "$name: info lists the coordinates ($names)"
  miss=""
  for q in $names; do
    grep '<desc>' "$out/walk.svg" | grep -q "legend:.* $q[,<;]" || miss="$miss $q"
  done
  [ -z "$miss" ]; ok $? "$name: every coordinate name is in a legend of walk.svg${miss:+ (missing:$miss)}"
  grep -q "heel strike" "$out/angles.svg"; ok $? "$name: heel strikes are marked"
  grep -q 'completed at t = .* after 3 steps' "$tmp/out"; ok $? "$name: the run completed 3 steps"
  left=$(find "$out" -name '*.tmp.*' | wc -l)
  [ "$left" = 0 ]; ok $? "$name: no temporary files left behind"
done

model="$models/compass.xml"
# the compass walker's panels carry the contact and energy names
grep -q 'legend:.*foot1 normal, .*foot1 tangential' "$tmp/compass/forces.svg"; ok $? "forces.svg: normal and tangential force per contact"
grep -q 'y: force \[N\]' "$tmp/compass/forces.svg"; ok $? "forces.svg: axis label with unit N"
grep -q 'legend:.*kinetic, potential, total' "$tmp/compass/energy.svg"; ok $? "energy.svg: kinetic, potential, total"
grep -q 'x: t \[s\]; y: angular velocity \[rad/s\]' "$tmp/compass/velocities.svg"; ok $? "velocities.svg: axis labels with units"
grep -q "legend:.* phi1', phi2'" "$tmp/compass/velocities.svg"; ok $? "velocities.svg: rates named phi1', phi2'"

"$run" plot "$model" --out "$tmp/png" --format png >/dev/null 2>"$tmp/err"
ok $? "compass: plot --format png exits 0"
all_files "$tmp/png" png; ok $? "compass: the seven PNG files are written"
bad=""
for p in $panels; do is_png "$tmp/png/$p.png" || bad="$bad $p"; done
[ -z "$bad" ]; ok $? "compass: every PNG file starts with the PNG signature${bad:+ (bad:$bad)}"
s=$(size "$tmp/png/angles.png")
[ "$s" -gt 10000 ] && [ "$s" -lt 2000000 ]; ok $? "compass: angles.png has a plausible size ($s bytes)"
s2=$(size "$tmp/png/walk.png")
[ "$s2" -gt "$s" ]; ok $? "compass: the six-panel walk.png ($s2 bytes) is larger than one panel"

"$run" plot "$model" --out "$tmp/pdf" --format pdf >/dev/null 2>"$tmp/err"
ok $? "compass: plot --format pdf exits 0"
all_files "$tmp/pdf" pdf; ok $? "compass: the seven PDF files are written"
[ "$(head -c 5 "$tmp/pdf/walk.pdf")" = "%PDF-" ] && tail -c 64 "$tmp/pdf/walk.pdf" | grep -q '%%EOF'
ok $? "compass: walk.pdf is a complete PDF (header and %%EOF)"

"$run" plot "$model" --fixedpoint --steps 2 --out "$tmp/fp" >"$tmp/out" 2>"$tmp/err"
ok $? "compass: plot --fixedpoint exits 0"
all_files "$tmp/fp" svg; ok $? "compass: plot --fixedpoint writes the panels"

# bad --format: a usage error, nothing written
mkdir "$tmp/bad"
"$run" plot "$model" --out "$tmp/bad" --format gif >/dev/null 2>"$tmp/err"
[ $? = 2 ]; ok $? "plot --format gif is a usage error (exit 2)"
grep -q 'svg, png or pdf' "$tmp/err"; ok $? "the message names the formats"
[ -z "$(ls "$tmp/bad")" ]; ok $? "nothing is written on a usage error"
"$run" plot "$model" --format >/dev/null 2>&1
[ $? = 2 ]; ok $? "plot --format without a value is a usage error"
"$run" plot "$model" --frobnicate 1 >/dev/null 2>&1
[ $? = 2 ]; ok $? "plot with an unknown option is a usage error"
: >"$tmp/afile"
"$run" plot "$model" --out "$tmp/afile" >/dev/null 2>"$tmp/err"
[ $? = 1 ]; ok $? "plot --out onto a regular file fails (exit 1)"

# the eigenvalue plot
fp="0.2015446889,-1.4051631609,-1.1204588165"
"$run" stability "$model" --at "$fp" --plot "$tmp/eig.svg" >"$tmp/out" 2>"$tmp/err"
ok $? "stability --plot eig.svg exits 0"
[ -s "$tmp/eig.svg" ] && grep -q '</svg>' "$tmp/eig.svg"; ok $? "eig.svg is written"
grep -q 'legend:.*unit circle.*eigenvalues' "$tmp/eig.svg"; ok $? "eig.svg: legend has the unit circle and the eigenvalues"
grep -q 'max |λ| = 0.654' "$tmp/eig.svg"; ok $? "eig.svg: title gives max |lambda| = 0.654"
grep -q 'verdict: stable' "$tmp/out"; ok $? "stability --plot still prints the report"
"$run" fixedpoint "$model" --guess 0.15,-1,-1 --plot "$tmp/eig.png" --format json >"$tmp/out" 2>"$tmp/err"
ok $? "fixedpoint --plot eig.png --format json exits 0"
is_png "$tmp/eig.png"; ok $? "eig.png has the PNG signature"
[ "$(grep -c '^{' "$tmp/out")" = 1 ] && [ "$(wc -l <"$tmp/out")" = 1 ]; ok $? "the JSON output stays one object on one line"
"$run" fixedpoint "$model" --guess 0.15,-1,-1 --plot "$tmp/eig.pdf" >/dev/null 2>&1
[ "$(head -c 5 "$tmp/eig.pdf")" = "%PDF-" ]; ok $? "fixedpoint --plot eig.pdf writes a PDF"
"$run" stability "$model" --at "$fp" --plot "$tmp/eig.gif" >/dev/null 2>"$tmp/err"
[ $? = 2 ] && [ ! -e "$tmp/eig.gif" ]; ok $? "--plot eig.gif is a usage error, nothing written"
"$run" stability "$model" --at "$fp" --plot >/dev/null 2>&1
[ $? = 2 ]; ok $? "--plot without a file name is a usage error"

# ---- bounded memory (issue 21, item 12) --------------------------------------
# 160 steps at RK4 dt = 1e-4: 720 640 samples, of which at most 65536 are held
# (thinned, said on stdout); the maximum resident size stays far below the
# 230 MB that every sample would take
mem=""
if [ -x /usr/bin/time ]; then
  /usr/bin/time -f '%M' -o "$tmp/rss" "$run" plot "$model" --steps 160 --dt 1e-4 --out "$tmp/long" >"$tmp/long.out" 2>&1
  rc=$?
  mem=$(tail -n 1 "$tmp/rss")
else
  "$run" plot "$model" --steps 160 --dt 1e-4 --out "$tmp/long" >"$tmp/long.out" 2>&1
  rc=$?
fi
ok $rc "plot --steps 160 --dt 1e-4 exits 0"
grep -q 'after 160 steps (720640 samples)' "$tmp/long.out" &&
  sed -n 's/^(memory bound: \([0-9]*\) of the 720640 samples kept, one time in \([0-9]*\))$/\1 \2/p' "$tmp/long.out" |
  awk '{ n++; k = $1; s = $2 } END { exit !(n == 1 && k <= 65537 && k > 32768 && s >= 2) }'
ok $? "720640 samples are thinned to at most 65536 in memory, and plot says so: $(grep 'memory bound' "$tmp/long.out")"
if [ "${MBD_SANITIZERS:-no}" = yes ]; then
  n=$((n + 1)); echo "ok $n # SKIP resident size under AddressSanitizer (shadow memory, quarantine) is no measure; checked in the plain build"
elif [ -n "$mem" ]; then
  [ "$mem" -lt 120000 ]; ok $? "plot of 720640 samples stays below 120 MB resident ($mem kB)"
else
  n=$((n + 1)); echo "ok $n # SKIP /usr/bin/time is not installed"
fi
[ -s "$tmp/long/walk.svg" ]; ok $? "the panels of the thinned trace are drawn"
rm -rf "$tmp/long"

echo "1..$n"
