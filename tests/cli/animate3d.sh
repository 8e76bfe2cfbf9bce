#!/bin/sh
# tests/cli/animate3d.sh — `mbd-run animate` on spatial models (issue 15
# item 6): one self-contained HTML file with a rotatable 3D view of the
# model's 3D drawing (the bicycle, the spatial rimless wheel on pins, a
# rolling torus, circles in a spatial model); headless Chromium plays it:
# no JavaScript errors and a silent console, the frames advance, a drag
# (pointer events), the wheel and the zoom buttons change the picture (a
# hash of the canvas pixels, from a test script added to a copy of the
# page), the view button restores it; a model whose names try to inject a
# script (tests/models/hostile-names-3d.xml) must not.  Without Chromium
# (and not root to install it) the browser checks are skipped.
run="$MBD_BUILDDIR/mbd-run/mbd-run"
models="$MBD_SRCDIR/models"
fixtures="$MBD_SRCDIR/tests/models"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
skip() { n=$((n + 1)); echo "ok $n # SKIP $1"; }

# frames of a page: the lines of the FRAMES array
frames() { grep -c '^\[[0-9.]*,[0-9]*,' "$1"; }
# the number of values in every frame line (one number if all agree)
widths() { grep '^\[[0-9.]*,[0-9]*,' "$1" | sed 's/\],*$//' | awk -F, '{ print NF }' | sort -u | tr '\n' ' ' | sed 's/ $//'; }

bike="$tmp/bike.html"
"$run" animate "$models/bicycle.xml" --tmax 2 --set droll=0.4 --out "$bike" >"$tmp/out" 2>"$tmp/err"
# no steps: the --tmax limit ends it (exit 3, the file written, as simulate)
[ $? = 3 ] && grep -q '^whipple-bicycle: time-limit at t = 2.000000 s' "$tmp/out"
ok $? "animate bicycle.xml runs to --tmax (exit 3, time-limit) ($(head -c 100 "$tmp/err"))"
[ -s "$bike" ] && [ "$(ls "$tmp")" = "$(printf 'bike.html\nerr\nout')" ]
ok $? "exactly one HTML file is written (no temporary files left)"
! grep -qi 'https\?://' "$bike"; ok $? "no http(s):// references in the 3D page"
! grep -qiE '<(script|img|link|iframe|video|audio|source|object|embed)[^>]* (src|href|data)=' "$bike" &&
  ! grep -qiE 'url\(|@import|import\(|fetch\(|XMLHttpRequest' "$bike"
ok $? "no external scripts, images, style sheets, imports or requests"
grep -q '"dim": 3,' "$bike" && grep -q 'id="play"' "$bike" && grep -q 'id="speed"' "$bike" &&
  grep -q 'id="slider"' "$bike" && grep -q "button('zoomin'" "$bike"
ok $? "a spatial model gets the 3D view: play/pause, speed, time slider (and the player adds zoom buttons)"
nf=$(frames "$bike")
[ "$nf" = 121 ] && grep -q "121 frames written to $bike" "$tmp/out"; ok $? "60 frames per simulated second ($nf for 2 s)"
# 4 bodies (12 values: origin, R), 2 contacts (11), 4 masses (3), after t and the active bits
w=$(widths "$bike")
[ "$w" = $((2 + 4 * 12 + 2 * 11 + 4 * 3)) ]; ok $? "every frame holds the 3D drawing: 2 + 4*12 + 2*11 + 4*3 values ($w)"
grep -q '"name": "rear", "body": 1, "foot": true}' "$bike" && grep -q '"name": "frontwheel", "parent": 2}' "$bike"
ok $? "the model's geometry (bodies and parents, contacts on their bodies) is embedded"
# the rear hub's lateral position z (column 5 of a frame) leaves 0 as the bicycle leans and steers
z=$(grep '^\[[0-9.]*,[0-9]*,' "$bike" | tail -n 1 | cut -d, -f5)
awk -v z="$z" 'BEGIN { exit !(z + 0 != 0 && (z > 0.001 || z < -0.001)) }'; ok $? "the lateral motion is in the frames (rear hub z = $z at 2 s)"

rim="$tmp/rim.html"
"$run" animate "$fixtures/c3d-point-rimless.xml" --steps 5 --out "$rim" >"$tmp/rout" 2>&1
ok $? "animate the spatial rimless wheel on pins exits 0"
[ "$(widths "$rim")" = $((2 + 12 + 8 * 11 + 3)) ] && grep -q '^\[[0-9.]*,1,' "$rim" && grep -q '^\[[0-9.]*,2,' "$rim"
ok $? "its frames: 1 body, 8 point feet, 1 mass; the stance passes from s0 to s1 (active bits 1, 2)"
"$run" animate "$fixtures/c3d-disc.xml" --set phi0=0.3 --set psid0=2 --set v0=1 --set rho=0.03 --tmax 1 \
  --out "$tmp/coin.html" >/dev/null 2>&1
[ $? = 3 ] && [ "$(frames "$tmp/coin.html")" = 61 ]
ok $? "animate a rolling, turning torus (c3d-disc.xml, rho > 0)"
"$run" animate "$fixtures/compass3d-planar.xml" --steps 2 --out "$tmp/c3p.html" >/dev/null 2>&1 &&
  grep -q '"dim": 3,' "$tmp/c3p.html"
ok $? "circles in a spatial model (compass3d-planar.xml) are drawn in 3D"
"$run" animate "$models/compass.xml" --steps 1 --out "$tmp/planar.html" >/dev/null 2>&1 &&
  grep -q '"dc": 9, "dm": 15,' "$tmp/planar.html" && ! grep -q 'zoomin\|"dim": 3' "$tmp/planar.html"
ok $? "a planar model keeps its 2D page"

# ---- hostile names in 3D: the model, a body, a joint, a contact and a
# parameter (the --slope-param) named '...</script><script>...</script>...' ----
hp='s</script><script>console.log("INJECTED");document.title="INJECTED"</script><!--'
hh="$tmp/hostile.html"
"$run" animate "$fixtures/hostile-names-3d.xml" --steps 2 --slope-param "$hp" --out "$hh" >/dev/null 2>"$tmp/herr"
ok $? "animate of a spatial model with hostile names exits 0 ($(head -c 80 "$tmp/herr"))"
[ "$(grep -o '<script' "$hh" | wc -l | tr -d ' ')" = 4 ] && [ "$(grep -o '</script' "$hh" | wc -l | tr -d ' ')" = 4 ]
ok $? "the 3D page has exactly its own 4 script elements (no name opens or closes one)"
sed -n '/^var MODEL = /,/^var FRAMES/p' "$hh" | grep -q '[<>&]'
ok $((1 - $?)) "no <, > or & in the embedded JSON"
if command -v python3 >/dev/null 2>&1; then
  python3 - "$hh" "$hp" <<'PY'
import json, re, sys
page = open(sys.argv[1], encoding="utf-8").read()
m = json.loads(re.search(r"var MODEL = (.*?);\nvar FRAMES", page, re.S).group(1))
p = '</script><script>console.log("INJECTED");document.title="INJECTED"</script>'
assert m["dim"] == 3
assert m["name"] == "x" + p + "<!--&'\u2028\u2029", m["name"]
assert m["bodies"][0]["name"] == "hub" + p + "\u2028", m["bodies"][0]["name"]
assert m["contacts"][0]["name"] == "s0" + p, m["contacts"][0]["name"]
assert m["slope_param"] == sys.argv[2], m["slope_param"]
PY
  ok $? "the JSON decodes to the names as written (model, body, contact, parameter)"
else
  skip "python3 not available to decode the JSON"
fi

# ---- the browser ----
chromium=""
for c in /usr/bin/chromium /usr/bin/chromium-browser; do [ -x "$c" ] && chromium=$c && break; done
if [ -z "$chromium" ] && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "# installing chromium (apt-get install -y chromium) ..."
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >"$tmp/apt.log" 2>&1 ||
    { DEBIAN_FRONTEND=noninteractive apt-get update -qq >>"$tmp/apt.log" 2>&1 &&
      DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >>"$tmp/apt.log" 2>&1; }
  [ -x /usr/bin/chromium ] && chromium=/usr/bin/chromium
fi
if [ -z "$chromium" ]; then
  for i in 1 2 3 4 5 6 7 8 9 10 11 12; do skip "chromium not available"; done
  echo "1..$n"
  exit 0
fi

browse() {   # browse URL: the DOM after the virtual time budget (tmp/dom.html), console in tmp/console.log
  prof=$(mktemp -d "$tmp/prof.XXXXXX")
  HOME="$prof" timeout 120 "$chromium" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$prof" --window-size=800,600 --virtual-time-budget=3000 \
    --enable-logging=stderr --v=0 --dump-dom "$1" >"$tmp/dom.html" 2>"$tmp/console.log"
  r=$?
  rm -rf "$prof"
  return $r
}

# the test script, added to a copy of the page after the player: a hash of
# the canvas pixels (its PNG) before and after a drag (pointer events on the canvas),
# the wheel, the zoom buttons and the view button; the time shown now and
# 1 s later (after a click on play when the page was paused by #t=); the
# results as JSON in <pre id="mbd-test">
cat >"$tmp/probe.js" <<'EOF'
<script>
(function(){
var cv = document.getElementById('view'), st = document.getElementById('status');
var tl = document.getElementById('time'), out = {};
function hash(){ var d = cv.toDataURL('image/png'), h = 2166136261, i;
  for (i = 0; i < d.length; i++) { h ^= d.charCodeAt(i); h = Math.imul(h, 16777619) >>> 0; }
  return h.toString(16) + '.' + d.length; }
function ptr(type, x, y){ var r = cv.getBoundingClientRect();
  cv.dispatchEvent(new PointerEvent(type, {pointerId: 7, isPrimary: true, pointerType: 'mouse', buttons: 1,
    clientX: r.left + x, clientY: r.top + y, bubbles: true, cancelable: true})); }
out.state = st.getAttribute('data-state');
out.h0 = hash();
out.h0b = hash();
ptr('pointerdown', 400, 240); ptr('pointermove', 430, 250); ptr('pointermove', 470, 275); ptr('pointerup', 470, 275);
out.drag = hash();
cv.dispatchEvent(new WheelEvent('wheel', {deltaY: -400, bubbles: true, cancelable: true}));
out.wheel = hash();
document.getElementById('zoomout').click();
out.zoomout = hash();
document.getElementById('zoomin').click();
out.zoomin = hash();
document.getElementById('home').click();
out.home = hash();
out.t0 = tl.textContent;
out.paused = document.getElementById('play').textContent;
if (out.paused === 'play') document.getElementById('play').click();
setTimeout(function(){
  out.t1 = tl.textContent; out.h1 = hash();
  var p = document.createElement('pre'); p.id = 'mbd-test'; p.textContent = JSON.stringify(out);
  document.body.appendChild(p); }, 1000);
})();
</script>
EOF
probe() {   # probe PAGE URL-FRAGMENT: the test results as "key=value" lines in tmp/probe.out
  # the probe goes after the player, before </body>
  awk -v f="$tmp/probe.js" '/^<\/body>$/ { while ((getline l < f) > 0) print l } { print }' "$1" >"$tmp/probe.html"
  : >"$tmp/probe.out"
  browse "file://$tmp/probe.html$2" || return 1
  sed -n 's/.*<pre id="mbd-test">\(.*\)<\/pre>.*/\1/p' "$tmp/dom.html" | tr -d '{}' | tr ',' '\n' |
    sed 's/^"\([a-z0-9]*\)":"\(.*\)"$/\1=\2/' >"$tmp/probe.out"
}
val() { sed -n "s/^$1=//p" "$tmp/probe.out"; }

probe "$bike" "#t=0.5"
[ "$(val state)" = ready ] && ! grep -q 'CONSOLE' "$tmp/console.log" && ! grep -q '<title>JS-ERROR' "$tmp/dom.html" &&
  grep -q '<button id="zoomin" type="button" title="zoom in">+</button>' "$tmp/dom.html" &&
  grep -q '<button id="home" type="button" title="the first view">view</button>' "$tmp/dom.html"
ok $? "the bicycle's 3D page loads without JavaScript errors, console silent, zoom and view buttons there (state $(val state); $(grep CONSOLE "$tmp/console.log" | head -n 1 | cut -c1-120))"
h0=$(val h0)
[ -n "$h0" ] && [ "$h0" = "$(val h0b)" ] && [ "$h0" != "$(val drag)" ]
ok $? "a drag on the canvas turns the camera: the picture changes ($h0 -> $(val drag))"
[ -n "$(val wheel)" ] && [ "$(val wheel)" != "$(val drag)" ]; ok $? "the mouse wheel zooms: the picture changes"
[ -n "$(val zoomout)" ] && [ "$(val zoomout)" != "$(val wheel)" ] && [ "$(val zoomin)" != "$(val zoomout)" ]
ok $? "the zoom buttons change the picture"
[ -n "$h0" ] && [ "$(val home)" = "$h0" ]; ok $? "the view button restores the first view (the same pixels)"
[ "$(val paused)" = play ] && [ "$(val t0)" = "t = 0.500 s" ] && [ -n "$(val t1)" ] && [ "$(val t1)" != "$(val t0)" ] &&
  [ "$(val h1)" != "$h0" ]
ok $? "#t=0.5 pauses at t = 0.5 s; play advances the frames ($(val t0) -> $(val t1))"

probe "$rim" ""
[ "$(val state)" = ready ] && ! grep -q 'CONSOLE' "$tmp/console.log" && [ "$(val paused)" = pause ] &&
  [ "$(val t1)" != "$(val t0)" ] && [ -n "$(val t1)" ]
ok $? "the rimless wheel plays from the start: the frames advance by themselves ($(val t0) -> $(val t1))"
[ -n "$(val drag)" ] && [ "$(val drag)" != "$(val h0)" ]; ok $? "...and the camera turns there too"

probe "$tmp/coin.html" "#t=0.8"
[ "$(val state)" = ready ] && ! grep -q 'CONSOLE' "$tmp/console.log" && [ "$(val drag)" != "$(val h0)" ]
ok $? "the rolling torus plays without errors and turns with the camera"
probe "$tmp/c3p.html" "#t=0.3"
[ "$(val state)" = ready ] && ! grep -q 'CONSOLE' "$tmp/console.log" && [ "$(val drag)" != "$(val h0)" ]
ok $? "the spatial compass (circles) plays without errors and turns with the camera"

# hostile names: no console message, no injected title, and the page plays
browse "file://$hh#t=0.5"
! grep -q 'CONSOLE' "$tmp/console.log" && grep -q 'id="status" data-state="ready"' "$tmp/dom.html" &&
  ! grep -q 'INJECTED</title>\|<title>JS-ERROR' "$tmp/dom.html"
ok $? "the 3D page with hostile names plays with a silent console ($(grep CONSOLE "$tmp/console.log" | head -n 1 | cut -c1-120))"
# the console is seen at all: a page that writes to it
printf '<!DOCTYPE html><html><body><script>console.log("CONTROL-MSG")</script></body></html>\n' >"$tmp/ctl.html"
browse "file://$tmp/ctl.html"
grep -q 'CONSOLE.*CONTROL-MSG' "$tmp/console.log"; ok $? "a console message of a page is seen (control)"
echo "1..$n"
