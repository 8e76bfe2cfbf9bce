#!/bin/sh
# doc/examples/check.sh PAPER SWEEP MODEL — run the two examples and check
# their output against the paper and against mbd-run (TAP).  Used by
# `make check` (tests/cli/examples.sh: the examples built against the build
# tree) and by `make installcheck` (built from the installed sources through
# pkg-config against the installed library).
paper=$1 sweep=$2 model=$3
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT

"$paper" "$model" >"$tmp/paper.txt" 2>"$tmp/paper.err"
ok $? "paper: exit 0, the numbers agree with the paper ($(head -c 200 "$tmp/paper.err"))"
grep -q "^  phi1   =   0.201545   Table 2:  0.2015  agrees" "$tmp/paper.txt"; ok $? "paper: phi1 0.201545 (Table 2: 0.2015)"
grep -q "^  phi1'  =  -1.405163   Table 2: -1.4052  agrees" "$tmp/paper.txt"; ok $? "paper: phi1' -1.405163 (Table 2: -1.4052)"
grep -q "^  phi2'  =  -1.120459   Table 2: -1.1205  agrees" "$tmp/paper.txt"; ok $? "paper: phi2' -1.120459 (Table 2: -1.1205)"
grep -q "^   0.654450 +0.000000i   |lambda| = 0.654450  agrees" "$tmp/paper.txt"; ok $? "paper: eigenvalue 0.654450 (0.65)"
grep -q "^   0.217181 +0.303655i" "$tmp/paper.txt" && grep -q "^   0.217181 -0.303655i" "$tmp/paper.txt"
ok $? "paper: eigenvalues 0.217181 +- 0.303655i (0.22 +- 0.30i)"
grep -q "stable (every |lambda| < 1)" "$tmp/paper.txt"; ok $? "paper: stable"
# a steeper slope: the walker is another one, and the example says so
"$paper" "$model" gamma=0.02 >"$tmp/steep.txt" 2>&1
test $? = 1 && grep -q "DIFFERS" "$tmp/steep.txt"; ok $? "paper at gamma = 0.02: exit 1, DIFFERS from Table 2"
"$paper" /nonexistent.xml >/dev/null 2>"$tmp/bad.err"
test $? = 2 && grep -q "/nonexistent.xml" "$tmp/bad.err"; ok $? "paper with a missing file: exit 2, the library's message"

"$sweep" "$model" >"$tmp/sweep.txt" 2>"$tmp/sweep.err"
ok $? "sweep: exit 0 ($(head -c 200 "$tmp/sweep.err"))"
test "$(grep -c '^ [1-5]/5  gamma' "$tmp/sweep.txt")" = 5; ok $? "sweep: the callback printed 5 points"
# the numbers of `mbd-run sweep models/compass.xml --param gamma --from 0.005 --to 0.015 --points 5`
grep -q "^ 1/5  gamma 0.00500  v\* = (0.15891595, -1.13878719, -0.99627063)  max|lambda| 0.793454  stable" "$tmp/sweep.txt"
ok $? "sweep: gamma 0.005 as mbd-run sweep"
grep -q "^ 3/5  gamma 0.01000  v\* = (0.20154469, -1.40516316, -1.12045882)  max|lambda| 0.654450  stable" "$tmp/sweep.txt"
ok $? "sweep: gamma 0.01 the paper's fixed point"
grep -q "^ 5/5  gamma 0.01500  v\* = (0.23194846, -1.57924205, -1.15277385)  max|lambda| 0.510807  stable" "$tmp/sweep.txt"
ok $? "sweep: gamma 0.015 as mbd-run sweep"
echo "1..$n"
