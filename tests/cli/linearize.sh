#!/bin/sh
# tests/cli/linearize.sh — `mbd-run linearize`: the text, JSON and CSV
# outputs, the closed forms of a pendulum (hanging +-i w, inverted real +-w,
# the crossing at k = m g c along --param k), the roles on the compass walker,
# the exit statuses and messages of bad input, and -o written atomically.
run="$MBD_BUILDDIR/mbd-run/mbd-run"
pend="$MBD_SRCDIR/tests/models/lin-pendulum.xml"
compass="$MBD_SRCDIR/models/compass.xml"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
skip() { n=$((n + 1)); echo "ok $n # SKIP $1"; }
# the exit status of a command, its stderr in $tmp/err
st() { "$@" >"$tmp/out" 2>"$tmp/err"; echo $?; }

# ---- one point ----
"$run" linearize "$compass" >"$tmp/c.txt" 2>"$tmp/err"
ok $? "linearize the compass walker at <initial> exits 0"
grep -q "state z = (phi1, phi2, phi1', phi2')" "$tmp/c.txt" &&
  grep -q "active contacts, those of <initial>: foot1" "$tmp/c.txt" &&
  grep -Eq '^  xh +[-0-9.e]+ +dependent +xh'"'"' ' "$tmp/c.txt"
ok $? "compass: state (phi1, phi2, phi1', phi2'), active foot1, the hip dependent"
grep -q "verdict: none: not a steady motion" "$tmp/c.txt"
ok $? "compass at <initial> is not steady: no verdict"

"$run" linearize "$pend" >"$tmp/h.txt" 2>"$tmp/err" &&
  grep -q "verdict: not asymptotically stable: 2 eigenvalues with |Re| <=" "$tmp/h.txt" &&
  grep -Eq '^ +0\.0000000000 +\+5\.0628762739i$' "$tmp/h.txt"
ok $? "hanging pendulum: +-i w (w = 5.0628762739), not asymptotically stable"
"$run" linearize "$pend" --at 'theta = pi' >"$tmp/i.txt" 2>"$tmp/err" &&
  grep -q "verdict: unstable: 1 eigenvalue with Re >" "$tmp/i.txt" &&
  grep -Eq '^ +5\.0628762739$' "$tmp/i.txt" && grep -Eq '^ +-5\.0628762739$' "$tmp/i.txt"
ok $? "inverted pendulum (--at theta=pi): real +-w, unstable"
"$run" linearize "$pend" --set b=0.1 >"$tmp/d.txt" 2>"$tmp/err" &&
  grep -q "verdict: asymptotically stable" "$tmp/d.txt"
ok $? "damped pendulum (--set b=0.1): asymptotically stable"

"$run" linearize "$compass" --format json --vectors >"$tmp/c.json" 2>"$tmp/err"
ok $? "--format json --vectors exits 0"
if command -v python3 >/dev/null 2>&1; then
  python3 - "$tmp/c.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
assert j["command"] == "linearize" and j["model"] == "compass-round-feet", j
assert j["active"] == ["foot1"], j["active"]
assert j["state"] == ["phi1", "phi2", "phi1'", "phi2'"], j["state"]
assert j["roles"]["xh"] == "dependent" and j["roles"]["yh'"] == "dependent" and j["roles"]["phi1"] == "state"
assert abs(j["point"]["phi1"] - 0.2015) < 1e-15 and abs(j["point"]["phi2'"] + 1.1205) < 1e-15
assert j["steady"] is False and j["stability"] is None and j["stable"] is None
n = len(j["state"])
assert len(j["jacobian"]) == n and all(len(r) == n for r in j["jacobian"])
# first rows: d(phi)/dt = phi' exactly
assert j["jacobian"][0] == [0, 0, 1, 0] and j["jacobian"][1] == [0, 0, 0, 1], j["jacobian"][:2]
assert len(j["eigenvalues"]) == n and len(j["eigenvectors"]) == n
# each eigenvector v satisfies J v = lambda v
for (lr, li), v in zip(j["eigenvalues"], j["eigenvectors"]):
    for i in range(n):
        s = sum(complex(*v[k]) * j["jacobian"][i][k] for k in range(n))
        assert abs(s - complex(lr, li) * complex(*v[i])) < 1e-9, (lr, li, i, s)
re = [e[0] for e in j["eigenvalues"]]
assert re == sorted(re, reverse=True), re
PY
  ok $? "JSON: model, active, state, roles, point, steady, Jacobian, eigenvalues (sorted) and eigenvectors (J v = lambda v)"
else
  skip "python3 not available to decode the JSON"
fi

# ---- along a parameter: the inverted pendulum with a spring at its hinge ----
kstar=3.7160034750000  # m g c = 1.385 * 9.81 * 0.2735
"$run" linearize "$pend" --set rest=pi --at theta=pi --param k --from 1.1 --to 6.3 --n 7 -o "$tmp/k.csv" \
  >"$tmp/k.txt" 2>"$tmp/err"
ok $? "--param k --from 1.1 --to 6.3 --n 7 -o FILE exits 0"
head -n 1 "$tmp/k.csv" | grep -qx 'k,re_1,im_1,re_2,im_2,max_re,stability,residual' &&
  [ "$(grep -vc '^#' "$tmp/k.csv")" = 9 ]
ok $? "CSV: header k, re_i, im_i, max_re, stability, residual; 8 values"
grep -v '^#' "$tmp/k.csv" |
  awk -F, 'NR == 2 { a = ($7 == "unstable") } NR == 9 { b = ($7 == "not asymptotically stable") } END { exit !(a && b) }' 
ok $? "CSV: unstable at the first value, not asymptotically stable at the last"
grep -q "crossing: a real eigenvalue (divergence, capsize-like) at k = 3.716003475" "$tmp/k.txt"
ok $? "text: the real crossing at k = m g c"
"$run" linearize "$pend" --set rest=pi --at theta=pi --param k --from 1.1 --to 6.3 --n 7 --format csv >"$tmp/k2.csv" \
  2>"$tmp/err" && grep -v '^# \(time\|command\|output\|record_sha256\)=' "$tmp/k.csv" >"$tmp/k1.n" &&
  grep -v '^# \(time\|command\|output\|record_sha256\)=' "$tmp/k2.csv" >"$tmp/k2.n" && cmp -s "$tmp/k1.n" "$tmp/k2.n"
ok $? "--format csv writes the same CSV to stdout (the record's notes aside)"
"$run" linearize "$pend" --set rest=pi --at theta=pi --param k --from 1.1 --to 6.3 --n 7 --format json >"$tmp/k.json" \
  2>"$tmp/err"
ok $? "--param ... --format json exits 0"
if command -v python3 >/dev/null 2>&1; then
  python3 - "$tmp/k.json" "$kstar" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
ks = float(sys.argv[2])
assert j["param"] == "k" and j["from"] == 1.1 and j["to"] == 6.3 and j["n"] == 7
assert len(j["points"]) == 8 and j["points"][0]["param"] == 1.1 and j["points"][-1]["param"] == 6.3
assert j["points"][0]["stability"] == "unstable"
c = j["crossings"]
assert len(c) == 1 and c[0]["kind"] == "real" and c[0]["real_part"] == "to_negative", c
assert abs(c[0]["param"] - ks) <= 1e-10 * ks, (c[0]["param"], ks)
assert c[0]["between"][0] < ks < c[0]["between"][1]
PY
  ok $? "JSON: 8 points, one real crossing at k = m g c (1e-10), its bracket"
else
  skip "python3 not available to decode the JSON"
fi
"$run" linearize "$pend" --param b --from -0.0437 --to 0.0913 --n 5 >"$tmp/b.txt" 2>"$tmp/err" &&
  grep -Eq 'crossing: a complex pair \(Hopf, weave-like; frequency 5.062876274 rad/s\) at b = -?[0-9.]+e-1[3-9]' \
    "$tmp/b.txt"
ok $? "damping through 0: a Hopf pair at b = 0 with frequency w"

"$run" linearize "$compass" --coords phi1,phi2 --rates "phi1'" --hold "phi2'" --format json >"$tmp/hold.json" \
  2>"$tmp/err" && grep -q '"state": \["phi1", "phi2", "phi1'"'"'"\]' "$tmp/hold.json" &&
  grep -q '"phi2'"'"'": "held"' "$tmp/hold.json"
ok $? "--coords phi1,phi2 --rates phi1' --hold phi2': the state (phi1, phi2, phi1'), phi2' held"
[ "$(st "$run" linearize "$compass" --hold "zz'")" = 2 ] && grep -q "'zz'' is no coordinate" "$tmp/err"
ok $? "--hold with an unknown name: exit 2"

# ---- bad input ----
[ "$(st "$run" linearize "$compass" --coords phi1,psi)" = 2 ] && grep -q "'psi' is no coordinate" "$tmp/err"
ok $? "--coords with an unknown coordinate: exit 2, named"
[ "$(st "$run" linearize "$compass" --coords xh,yh,phi1,phi2)" = 2 ] &&
  grep -q "cannot be a state variable" "$tmp/err" && grep -q "foot1" "$tmp/err"
ok $? "--coords naming a dependent coordinate: exit 2, the constraint named"
[ "$(st "$run" linearize "$compass" --coords "phi1'")" = 2 ] && grep -q "is a rate" "$tmp/err"
ok $? "--coords with a rate: exit 2"
[ "$(st "$run" linearize "$compass" --at 'psi=1')" = 2 ] && grep -q "'psi' is no coordinate or rate" "$tmp/err"
ok $? "--at with an unknown name: exit 2"
[ "$(st "$run" linearize "$compass" --at 'phi1=log(0)')" = 2 ] && grep -q "not finite" "$tmp/err"
ok $? "--at with a value that is not finite: exit 2"
[ "$(st "$run" linearize "$compass" --at 'phi1=0.2*')" = 2 ] && grep -q "column" "$tmp/err"
ok $? "--at with a bad expression: exit 2, the column"
[ "$(st "$run" linearize "$compass" --at 'yh=0.9')" = 1 ] && grep -q "cannot satisfy the active constraints" "$tmp/err"
ok $? "a state the stance leg cannot reach: exit 1"
[ "$(st "$run" linearize "$compass" --at 'phi2=0')" = 1 ] && grep -q "'foot2' is violated" "$tmp/err"
ok $? "the swing foot inside the floor: exit 1, the contact named"
[ "$(st "$run" linearize "$pend" --param k --from 2 --to 2)" = 2 ] && grep -q "same value" "$tmp/err"
ok $? "--from == --to: exit 2"
[ "$(st "$run" linearize "$pend" --param kk --from 1 --to 2)" = 2 ] && grep -q "no parameter named 'kk'" "$tmp/err"
ok $? "--param naming no parameter: exit 2"
[ "$(st "$run" linearize "$pend" --param k --from 1)" = 2 ]
ok $? "--param without --to: exit 2"
[ "$(st "$run" linearize "$pend" --n 4)" = 2 ] && [ "$(st "$run" linearize "$pend" --format csv)" = 2 ]
ok $? "--n or --format csv without --param: exit 2"
[ "$(st "$run" linearize "$pend" --param k --from 1 --to 2 --n 0)" = 2 ]
ok $? "--n 0: exit 2"
[ "$(st "$run" linearize "$compass" --coords phi1,psi --format json)" = 2 ] &&
  grep -q '"command": "linearize", "error": ' "$tmp/out" && grep -q '"code_name"' "$tmp/out"
ok $? "--format json: the error as a JSON object on stdout"
[ "$(st "$run" linearize "$compass" --at 'yh=0.9' --param gamma --from 0 --to 0.02 -o "$tmp/bad.csv")" = 1 ] &&
  [ ! -e "$tmp/bad.csv" ] && [ -z "$(ls "$tmp" | grep 'bad.csv.tmp')" ]
ok $? "a failing run writes no -o file (and leaves no temporary file)"
[ "$(st "$run" linearize "$pend" --param k --from 1 --to 2 -o "$tmp/nodir/x.csv")" = 1 ]
ok $? "-o in a directory that does not exist: exit 1 before the work"

# provenance (issue 19): the record in the JSON and the CSV, and rerun
# reproduces both
"$run" linearize "$pend" --format json >"$tmp/prov.json" 2>"$tmp/err" &&
  grep -q '^{"provenance": {"record": "mbd-run linearize record' "$tmp/prov.json" &&
  grep -q '"coords": "default"' "$tmp/prov.json"
ok $? "linearize JSON carries its provenance record"
(cd "$tmp" && "$run" linearize "$pend" --param k --from 1 --to 3 -o prov.csv >/dev/null 2>"$tmp/err") &&
  sed -n 2p "$tmp/prov.csv" | grep -q '^# mbd-run linearize record' && grep -q '^# param=k$' "$tmp/prov.csv"
ok $? "linearize CSV carries its record after the column names"
(cd "$tmp" && "$run" rerun prov.csv >"$tmp/rr.out" 2>&1 && "$run" rerun prov.json >>"$tmp/rr.out" 2>&1) &&
  [ "$(grep -c 'bit for bit' "$tmp/rr.out")" = 2 ]
ok $? "rerun reproduces a linearize CSV and JSON bit for bit: $(tr '\n' ' ' <"$tmp/rr.out")"

echo "1..$n"
