#!/bin/sh
# tests/cli/bad_input.sh — bad model input through `mbd-run info`: every
# fixture tests/models/bad-*.xml must be refused (non-zero exit, no crash) with
# a message on stderr that names the file and line ("FILE:LINE:"), the element
# and what is wrong.  Also: an external entity (XXE) whose marker must never
# appear in any output, an entity-expansion bomb, and bad --set overrides.
run="$MBD_BUILDDIR/mbd-run/mbd-run"
models="$MBD_SRCDIR/tests/models"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
diag() { sed 's/^/# /' "$tmp/err" | head -n 5; }

# guard against a hang (the bomb): not a timing check, only a bound
if command -v timeout >/dev/null 2>&1; then guard="timeout 60"; else guard=""; fi

# refuse FILE LINE ELEMENT WORD DESCRIPTION: run `mbd-run info` on
# tests/models/bad-FILE.xml; check exit status, "bad-FILE.xml:LINE:",
# "element ELEMENT" (skipped when ELEMENT is -) and WORD (a grep -i regex).
refuse() {
  f="bad-$1.xml"
  $guard "$run" info "$models/$f" >"$tmp/out" 2>"$tmp/err"
  rc=$?
  r=0
  [ "$rc" -ne 0 ] && [ "$rc" -lt 124 ] || r=1
  grep -qF "$f:$2:" "$tmp/err" || r=1
  if [ "$3" != - ]; then grep -qF "element $3" "$tmp/err" || r=1; fi
  grep -qi -- "$4" "$tmp/err" || r=1
  if [ "$3" = - ]; then el=""; else el=" element $3,"; fi
  ok $r "$5: exit $rc, stderr names $f:$2:$el and says '$4'"
  [ $r = 0 ] || diag
}

refuse malformed 12 - "AttValue\|expected\|well-formed" "malformed XML (unquoted attribute value)"
# the XML layer names the element being read when libxml2 stops
grep -qF "element inertial" "$tmp/err"
ok $? "malformed XML: the message names the element (inertial)"
refuse unknown-element 13 sensor "not allowed" "unknown element"
refuse unknown-attr 12 inertial "unknown attribute colour" "unknown attribute"
refuse missing-attr 18 contact "missing attribute radius" "missing required attribute"
refuse undef-param 17 inertial "unknown name 'mhip'" "undefined parameter in an expression"
refuse circular 4 param "circular" "circular parameters a = b + 1, b = 2*a"
refuse syntax 17 inertial "column 9" "syntax error in an expression (with its column)"
grep -qi "unexpected end" "$tmp/err"; ok $? "syntax error: the message says what is wrong (unexpected end)"
refuse mass-inf 12 inertial "finite" "non-finite mass 1/0"
refuse mass-neg 17 inertial "must be finite and >= 0" "negative mass"
refuse massless-leg 16 joint "singular" "massless leg: singular mass matrix"
grep -qF "coordinate 'phi2'" "$tmp/err"; ok $? "massless leg: the message names the coordinate phi2"
refuse dup-param 5 param "duplicate name 'm'" "two parameters with one name"
refuse dup-body 15 body "duplicate body name 'leg1'" "two bodies with one name"
refuse dup-contact 18 contact "duplicate contact name 'foot1'" "two contacts with one name"
refuse joint-param 16 joint "duplicate name 'm'" "a joint named like a parameter"
refuse guard-contact 24 guard "unknown contact 'foot3'" "a guard on an unknown contact"
refuse spring-body 24 spring "no body named 'leg3'" "a spring on an unknown body"
refuse section-contact 21 section "unknown contact 'foot3'" "a section after an unknown contact"
refuse section-indep 21 section "independent variable 'phi3''" "a section with an unknown independent variable"
refuse section-swap 22 swap "unknown name 'phi9'" "a swap with an unknown name"
# names of the expression language (issue 21 item 7): refused, not shadowed
refuse reserved-pi 4 param "name 'pi' is reserved" "a parameter named pi (the constant)"
refuse reserved-joint 16 joint "name 'sqrt' is reserved" "a joint named sqrt (a function)"
# a direction without inertia that rounding makes look positive (issue 21 item 9)
refuse hinges-series 17 joint "singular" "two hinges in series on one body: singular mass matrix"
grep -qF "coordinate 'psi2'" "$tmp/err"; ok $? "hinges in series: the message names the coordinate psi2"

# XXE: a SYSTEM entity pointing at a file with a marker
refuse xxe 2 - "DOCTYPE" "external entity (XXE)"
marker=XXE_MARKER_5c1e9d
grep -q "$marker" "$models/bad-xxe-marker.xml"; ok $? "the XXE marker file holds the marker"
"$run" info "$models/bad-xxe.xml" >"$tmp/all" 2>&1
! grep -q "$marker" "$tmp/out" "$tmp/err" "$tmp/all"; ok $? "the XXE marker appears in no output"
"$run" simulate "$models/bad-xxe.xml" --steps 1 --out "$tmp/x.csv" >"$tmp/all" 2>&1
s=$?
! grep -q "$marker" "$tmp/all" && [ ! -s "$tmp/x.csv" ] && [ $s -ne 0 ]
ok $? "simulate refuses the XXE file too (exit $s) and leaks nothing"

# entity-expansion bomb (10^9 expansions if libxml2 expanded it)
refuse bomb 2 - "DOCTYPE" "entity-expansion bomb, refused at the DOCTYPE"
[ "$(wc -c <"$tmp/err")" -lt 1000 ]; ok $? "entity bomb: the message is short (nothing was expanded)"

# --set overrides
compass="$MBD_SRCDIR/models/compass.xml"
"$run" info "$compass" --set nosuch=1.25 >"$tmp/out" 2>"$tmp/err"
rc=$?
[ $rc -ne 0 ] && [ $rc -lt 124 ] && grep -qF -- "--set nosuch=1.25" "$tmp/err" && grep -qF "no parameter named 'nosuch'" "$tmp/err"
r=$?; ok $r "--set of an unknown parameter: exit $rc, names the parameter"
[ $r = 0 ] || diag
"$run" info "$compass" --set gamma=0.0.1 >"$tmp/out" 2>"$tmp/err"
rc=$?
[ $rc -ne 0 ] && [ $rc -lt 124 ] && grep -qF "compass.xml:10:" "$tmp/err" && grep -qF -- "--set" "$tmp/err" &&
  grep -qF "malformed number '0.0.1'" "$tmp/err"
r=$?; ok $r "--set gamma=0.0.1: exit $rc, malformed number, at gamma's line, says it came from --set"
[ $r = 0 ] || diag
"$run" info "$compass" --set "gamma=2*(1" >"$tmp/out" 2>"$tmp/err"
rc=$?
[ $rc -ne 0 ] && [ $rc -lt 124 ] && grep -qF "compass.xml:10:" "$tmp/err" && grep -q "column [0-9]" "$tmp/err"
ok $? "--set gamma=2*(1: exit $rc, syntax error with its column"
"$run" info "$compass" --set gamma >"$tmp/out" 2>"$tmp/err"
rc=$?
[ $rc -ne 0 ] && [ $rc -lt 124 ] && grep -qF "expected name=value" "$tmp/err"
ok $? "--set gamma (no value): exit $rc, expected name=value"
"$run" info "$compass" --set "gamma=" >"$tmp/out" 2>"$tmp/err"
rc=$?
[ $rc -ne 0 ] && [ $rc -lt 124 ] && grep -q "gamma" "$tmp/err"
ok $? "--set gamma= (empty value): exit $rc, names gamma"
"$run" info "$compass" --set "gamma=1/0" >"$tmp/out" 2>"$tmp/err"
rc=$?
[ $rc -ne 0 ] && [ $rc -lt 124 ] && grep -q "not finite" "$tmp/err" && grep -qF "compass.xml:10:" "$tmp/err"
ok $? "--set gamma=1/0: exit $rc, not finite, at gamma's line"
# and a good file and value still load (the checks above are not vacuous)
"$run" info "$compass" --set gamma=0.0213 >"$tmp/out" 2>"$tmp/err"
rc=$?
[ $rc = 0 ] && grep -q "gamma *= 0.0213" "$tmp/out"; ok $? "--set gamma=0.0213 is accepted (exit $rc)"
echo "1..$n"
