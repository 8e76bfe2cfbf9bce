#!/bin/sh
# tests/cli/animate.sh — `mbd-run animate`: one self-contained HTML file
# that plays offline; then headless Chromium loads it (no JS errors, a
# non-blank picture that changes with time #t=...); a model whose names try
# to inject a script (tests/models/hostile-names.xml) must not.  Without Chromium (and
# not root to install it) the browser checks are skipped.
run="$MBD_BUILDDIR/mbd-run/mbd-run"
models="$MBD_SRCDIR/models"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
skip() { n=$((n + 1)); echo "ok $n # SKIP $1"; }
size() { wc -c <"$1" | tr -d ' '; }

html="$tmp/walk.html"
"$run" animate "$models/compass.xml" --steps 4 --out "$html" >"$tmp/out" 2>"$tmp/err"
ok $? "animate exits 0"
[ -s "$html" ] && [ "$(ls "$tmp")" = "$(printf 'err\nout\nwalk.html')" ]; ok $? "exactly one HTML file is written (no temporary files left)"
! grep -qi 'https\?://' "$html"; ok $? "no http(s):// references in the page"
! grep -qiE '<(script|img|link|iframe)[^>]* (src|href)=' "$html"; ok $? "no external scripts, images or style sheets"
grep -q '<canvas' "$html" && grep -q '^var FRAMES = \[' "$html"; ok $? "a canvas and the frames as a JSON array"
nf=$(grep -c '^\[[0-9.]*,[0-9]*,' "$html")
# 4 steps of about 0.45 s at 60 frames per simulated second
[ "$nf" -ge 100 ] && [ "$nf" -le 115 ]; ok $? "about 60 frames per simulated second ($nf frames for 1.8 s)"
grep -q '"name": "foot1"' "$html" && grep -q '"name": "leg2"' "$html"; ok $? "the model's geometry (bodies, contacts) is embedded"
grep -q 'id="play"' "$html" && grep -q 'id="speed"' "$html" && grep -q 'id="slider"' "$html"
ok $? "play/pause, speed selector and time slider"
grep -q "frames written to $html" "$tmp/out"; ok $? "animate reports the file"
"$run" animate "$models/goswami.xml" --steps 2 --out "$tmp/g.html" >/dev/null 2>&1 && grep -q '"masses": \[{"body"' "$tmp/g.html"
ok $? "animate goswami.xml: the point masses are embedded"
rm -f "$tmp/g.html"
"$run" animate "$models/compass.xml" --slope-param nosuch --out "$tmp/x.html" >/dev/null 2>&1
[ $? = 2 ] && [ ! -e "$tmp/x.html" ]; ok $? "--slope-param with an unknown parameter is a usage error"
"$run" animate "$models/compass.xml" --format svg --out "$tmp/x.html" >/dev/null 2>&1
[ $? = 2 ]; ok $? "animate --format is a usage error"

# ---- bounded memory and frames (issue 21, item 12) -------------------------
# 1400 steps (630 s) at RK4 dt = 0.01: the recorder keeps at most 65536
# samples (thinned, said on stdout), and the page at most 36000 frames at a
# lower frame rate (the player reads it from M.fps)
"$run" animate "$models/compass.xml" --steps 1400 --dt 0.01 --out "$tmp/long.html" >"$tmp/long.out" 2>&1
ok $? "animate --steps 1400 exits 0"
nf=$(grep -c '^\[[0-9.]*,[0-9]*,' "$tmp/long.html")
[ "$nf" = 36000 ] && grep -q '36000 frames written to' "$tmp/long.out"
ok $? "a 630 s walk is written as 36000 frames, the most there are ($nf)"
grep -q '"fps": 57\.1' "$tmp/long.html" && grep -q '^(at most 36000 frames: 57.11 per simulated second instead of 60)$' "$tmp/long.out"
ok $? "...at 57.1 frames per simulated second, and animate says so"
kept=$(sed -n 's/^(memory bound: \([0-9]*\) of the \([0-9]*\) samples kept, one time in \([0-9]*\))$/\1 \2 \3/p' "$tmp/long.out")
set -- $kept
[ $# = 3 ] && [ "$1" -le 65537 ] && [ "$2" -gt 65536 ] && [ "$3" -ge 2 ]
ok $? "the samples held in memory are thinned to at most 65536 and animate says so ($kept)"
rm -f "$tmp/long.html" "$tmp/long.out"

# ---- hostile names (issue 21): the model, a body, a contact, a joint and a
# parameter (the --slope-param, embedded as slope_param) named
# '...</script><script>console.log("INJECTED");...</script><!--...' ----
hostile="$MBD_SRCDIR/tests/models/hostile-names.xml"
hp='s</script><script>console.log("INJECTED");document.title="INJECTED"</script><!--'
hh="$tmp/hostile.html"
"$run" animate "$hostile" --steps 2 --slope-param "$hp" --out "$hh" >"$tmp/hout" 2>"$tmp/herr"
ok $? "animate of a model with hostile names exits 0 ($(head -c 80 "$tmp/herr"))"
[ "$(grep -o '<script' "$hh" | wc -l | tr -d ' ')" = 4 ] && [ "$(grep -o '</script' "$hh" | wc -l | tr -d ' ')" = 4 ]
ok $? "the page has exactly its own 4 script elements, the run's record among them (no name opens or closes one)"
sed -n '/^var MODEL = /,/^var FRAMES/p' "$hh" | grep -q '[<>&]'
ok $((1 - $?)) "no <, > or & in the embedded JSON: every name is \\u-escaped"
grep -qF '"name": "x\u003c/script\u003e\u003cscript\u003econsole.log(\"INJECTED\");' "$hh" &&
  grep -qF "\u003c!--\u0026'\u2028\u2029\"" "$hh"
ok $? "the model's name is written with \\u003c, \\u003e, \\u0026 and U+2028/2029 escapes"
if command -v python3 >/dev/null 2>&1; then
  python3 - "$hh" "$hp" <<'PY'
import json, re, sys
page = open(sys.argv[1], encoding="utf-8").read()
m = json.loads(re.search(r"var MODEL = (.*?);\nvar FRAMES", page, re.S).group(1))
p = '</script><script>console.log("INJECTED");document.title="INJECTED"</script>'
assert m["name"] == "x" + p + "<!--&'\u2028\u2029", m["name"]
assert m["bodies"][0]["name"] == "hip" + p + "\u2028", m["bodies"][0]["name"]
assert m["contacts"][0]["name"] == "foot1" + p, m["contacts"][0]["name"]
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
  for i in 1 2 3 4 5 6 7; do skip "chromium not available"; done
  echo "1..$n"
  exit 0
fi

browse() {   # browse URL OUTPUT-ARGS...
  url=$1
  shift
  prof=$(mktemp -d "$tmp/prof.XXXXXX")
  HOME="$prof" timeout 120 "$chromium" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$prof" --window-size=800,600 --virtual-time-budget=1500 "$@" "$url" 2>>"$tmp/chromium.log"
  r=$?
  rm -rf "$prof"
  return $r
}

browse "file://$html#t=0.5" --dump-dom >"$tmp/dom.html"
grep -q 'id="status" data-state="ready"' "$tmp/dom.html" && ! grep -q '<title>JS-ERROR' "$tmp/dom.html"
ok $? "the page loads without JavaScript errors (status: $(sed -n 's/.*id="status"[^>]*>\([^<]*\)<.*/\1/p' "$tmp/dom.html"))"

# the console: a control page proves that console messages are captured;
# the hostile page must leave it silent and run no injected script
console() {   # console URL: the page's console messages, one per line
  browse "$1" --enable-logging=stderr --v=0 --dump-dom >"$tmp/cdom.html" 2>/dev/null
}
printf '<!DOCTYPE html><html><body><script>console.log("CONTROL-MSG")</script></body></html>\n' >"$tmp/ctl.html"
: >"$tmp/chromium.log"
console "file://$tmp/ctl.html"
grep -q 'CONSOLE.*CONTROL-MSG' "$tmp/chromium.log"; ok $? "a console message of a page is seen (control)"
: >"$tmp/chromium.log"
console "file://$hh#t=0.5"
! grep -q 'CONSOLE' "$tmp/chromium.log" && grep -q 'id="status" data-state="ready"' "$tmp/cdom.html" &&
  ! grep -q 'INJECTED</title>\|<title>JS-ERROR' "$tmp/cdom.html"
ok $? "the page with hostile names plays with a silent console ($(grep CONSOLE "$tmp/chromium.log" | head -n 1 | cut -c1-120))"

# a blank page for comparison
printf '<!DOCTYPE html><html><body></body></html>\n' >"$tmp/blank.html"
browse "file://$tmp/blank.html" --screenshot="$tmp/blank.png" >/dev/null
browse "file://$html#t=0.2" --screenshot="$tmp/a.png" >/dev/null
browse "file://$html#t=1.0" --screenshot="$tmp/b.png" >/dev/null
[ -s "$tmp/a.png" ] && [ -s "$tmp/b.png" ]; ok $? "screenshots at t = 0.2 s and t = 1.0 s are taken"
sb=$(size "$tmp/blank.png" 2>/dev/null || echo 0)
sa=$(size "$tmp/a.png" 2>/dev/null || echo 0)
[ "$sb" -gt 0 ] && [ "$sa" -gt $((4 * sb)) ]; ok $? "the walker's picture is not blank ($sa bytes against $sb for a blank page)"
! cmp -s "$tmp/a.png" "$tmp/b.png"; ok $? "the pictures at t = 0.2 s and t = 1.0 s differ"
browse "file://$html#t=0.2" --screenshot="$tmp/a2.png" >/dev/null
cmp -s "$tmp/a.png" "$tmp/a2.png"; ok $? "the picture at t = 0.2 s is reproducible (#t= pauses at that time)"
echo "1..$n"
