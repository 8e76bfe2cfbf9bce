#!/bin/sh
# tests/cli/provenance.sh — issue 19: every output of mbd-run carries the
# record of its run (CSV: "#" lines after the column names; JSON: a
# provenance object; SVG metadata, a PNG tEXt chunk, the PDF subject, a JSON
# block in the HTML page) with the libmbd version and features, the model's
# name, file and SHA-256, every parameter in effect, the command, the
# settings that decide numbers and those that do not (threads, ranks) and the
# time (SOURCE_DATE_EPOCH), closed by a checksum of its lines.  Checked here
# by an independent reader (Python: the record found in each format, its
# checksum recomputed); --resume refuses every number-changing setting
# altered and allows another thread count; `mbd-run rerun FILE` reproduces
# every kind of output bit for bit, refuses a changed model file unless
# --model gives the right one, reports an edited record and a changed
# number; the CSV loads in numpy's genfromtxt and Octave's importdata.
run="$MBD_BUILDDIR/mbd-run/mbd-run"
models="$MBD_SRCDIR/models"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
skip() { n=$((n + 1)); echo "ok $n # SKIP $1"; }
first() { head -n 1 "$1" | cut -c1-200; }
SOURCE_DATE_EPOCH=1767225600   # 2026-01-01T00:00:00Z
export SOURCE_DATE_EPOCH
cd "$tmp" || exit 1
cp "$models/compass.xml" m.xml
sha=$(sha256sum <m.xml | cut -d' ' -f1)

# a Python with numpy if there is one (Debian's python3-numpy), else any
py=
for p in python3 /usr/bin/python3; do
  command -v "$p" >/dev/null 2>&1 || continue
  [ -z "$py" ] && py=$p
  if "$p" -c 'import numpy' 2>/dev/null; then py=$p; break; fi
done

# record.py FILE KEY=VALUE...: find the record in FILE (any format), check
# its checksum and that each KEY has VALUE ("KEY=" only: present)
cat >record.py <<'PY'
import hashlib, json, re, sys
data = open(sys.argv[1], "rb").read()
def lines_of_json(obj):
    items = list(obj.items())
    assert items[0][0] == "record", items[0]
    return ["# " + items[0][1]] + ["# %s=%s" % kv for kv in items[1:]]
if data.startswith(b"\x89PNG"):
    i, text = 8, None
    while i < len(data):
        n = int.from_bytes(data[i:i + 4], "big"); kind = data[i + 4:i + 8]; body = data[i + 8:i + 8 + n]
        if kind == b"tEXt" and body.startswith(b"mbd-run-record\0"):
            text = body[15:].decode("utf-8")
        i += 12 + n
    lines = text.splitlines()
elif data.startswith(b"%PDF"):
    m = re.search(rb"/Subject <FEFF([0-9A-Fa-f]*)>", data)
    lines = bytes.fromhex(m.group(1).decode()).decode("utf-16-be").splitlines()
elif b'<metadata id="mbd-run-record">' in data:
    t = data.decode("utf-8").split('<metadata id="mbd-run-record">\n', 1)[1].split("</metadata>")[0]
    lines = t.replace("&lt;", "<").replace("&gt;", ">").replace("&amp;", "&").splitlines()
elif b'id="mbd-run-record">' in data:
    t = data.decode("utf-8").split('<script type="application/json" id="mbd-run-record">', 1)[1].split("</script>")[0]
    lines = lines_of_json(json.loads(t)["provenance"])
elif data.startswith(b"{"):
    lines = lines_of_json(json.loads(data)["provenance"])
else:   # CSV: the column names, then the record
    lines = [l for l in data.decode("utf-8").splitlines()[1:] if l.startswith("#")]
    assert data.decode("utf-8").splitlines()[1] == lines[0], "the record follows the column names"
assert re.match(r"# mbd-run \w+ record 2$", lines[0]), lines[0]
body = "".join(l + "\n" for l in lines[:-1]).encode("utf-8")
assert lines[-1] == "# record_sha256=" + hashlib.sha256(body).hexdigest(), "checksum"
rec = dict(l[2:].split("=", 1) for l in lines[1:])
for kv in sys.argv[2:]:
    k, v = kv.split("=", 1)
    assert k in rec, "no key " + k
    assert v == "" or rec[k] == v, "%s = %s, not %s" % (k, rec[k], v)
PY
has() { "$py" record.py "$@" 2>"$tmp/py.err"; }
common="libmbd= features= codegen= time=2026-01-01T00:00:00Z model=compass-round-feet model_file=m.xml model_sha256=$sha"

if [ -z "$py" ]; then
  skip "python3 not available: the records are not read back"
else
  "$run" simulate m.xml --steps 2 --set gamma=0.0125 --method dopri --tol 1e-9 --out t.csv --format json >t.json 2>/dev/null
  has t.csv $common param.gamma=0.0125 param.l=0.4 sim.method=dopri5 sim.rtol=1e-09 steps=2 output=t.csv \
    "command=simulate m.xml --steps 2 --set gamma=0.0125 --method dopri --tol 1e-9 --out t.csv --format json"
  ok $? "simulate --out: the CSV's record (version, features, model, hash, --set, integrator, command, time) $(first py.err)"
  has t.json $common param.gamma=0.0125 sim.method=dopri5 output=-
  ok $? "simulate --format json: the provenance object $(first py.err)"
  "$run" fixedpoint m.xml --guess 0.2,-1.4,-1.1 --jacobian central --map-steps 1 --format json --plot e.svg >fp.json 2>/dev/null
  has fp.json $common jacobian=central map_steps=1 guess=0.2,-1.4,-1.1 fp_tol= newton_tol= max_iter=
  ok $? "fixedpoint --format json: Newton's and the Jacobian's settings, the guess $(first py.err)"
  # the back end that ran the equations, as --codegen resolved it
  "$run" fixedpoint m.xml --codegen off --format json >fp0.json 2>/dev/null
  has fp0.json $common codegen=interpreter
  ok $? "--codegen off: the record says codegen=interpreter $(first py.err)"
  if "$run" fixedpoint m.xml --codegen on --format json >fp1.json 2>/dev/null; then
    has fp1.json $common && grep -q '"codegen": "cc [^"]* -O1"' fp1.json
    ok $? "--codegen on: the record names the compiler (codegen=cc CC -O1) $(first py.err)"
    # rerun asks for the recorded back end: an interpreted run stays so with
    # the model in the cache, a compiled one compiles with an empty cache
    "$run" simulate m.xml --steps 1 --codegen off --out cg0.csv >/dev/null 2>&1
    "$run" rerun cg0.csv >rr0.out 2>&1
    grep -q "bit for bit (.*the record included)" rr0.out
    ok $? "rerun of an interpreted run, the model now cached: the record too, bit for bit ($(tail -n 1 rr0.out))"
    "$run" simulate m.xml --steps 1 --codegen on --out cg1.csv >/dev/null 2>&1
    XDG_CACHE_HOME="$tmp/empty-cache" "$run" rerun cg1.csv >rr1.out 2>&1
    grep -q "bit for bit (.*the record included)" rr1.out
    ok $? "rerun of a compiled run with an empty cache: the record too, bit for bit ($(tail -n 1 rr1.out))"
  else
    skip "--codegen on: no C compiler for generated code"
    skip "no C compiler"
    skip "no C compiler"
  fi
  has e.svg $common jacobian=central output=e.svg; ok $? "the eigenvalue plot (SVG): <metadata> $(first py.err)"
  "$run" stability m.xml --at 0.2,-1.4,-1.1 --plot e.png >/dev/null 2>&1
  has e.png $common guess=0.2,-1.4,-1.1 output=e.png; ok $? "stability --plot e.png: a tEXt chunk $(first py.err)"
  "$run" fixedpoint m.xml --plot e.pdf >/dev/null 2>&1
  has e.pdf $common guess=model output=e.pdf; ok $? "fixedpoint --plot e.pdf: the PDF's subject $(first py.err)"
  "$run" m.xml --steps 1 --format json >an.json 2>/dev/null
  has an.json $common steps=1 output=- && has walk.csv $common steps=1 output=walk.csv
  ok $? "the main job: its JSON and walk.csv $(first py.err)"
  "$run" sweep m.xml --param gamma --from 0.01 --to 0.011 --points 2 --threads 2 --out sw.csv --format json >sw.json 2>/dev/null
  has sw.csv $common param=gamma from=0.01 to=0.011 points=2 threads=2 mpi_ranks=1 block=2 output=sw.csv &&
    has sw.json $common param=gamma output=-
  ok $? "sweep --out and --format json: the grid, the block, threads and ranks as notes $(first py.err)"
  "$run" sweep m.xml --param gamma --from 0.01 --to 0.011 --points 2 --format csv >s2.csv 2>/dev/null
  has s2.csv $common output=-; ok $? "sweep --format csv on standard output $(first py.err)"
  "$run" basin m.xml --x "phi1:0.15:0.25:3" --y "phi1':-1.5:-1.3:2" --steps 3 --threads 2 --out b.csv --plot b.pdf >/dev/null 2>&1
  has b.csv $common x=phi1:0.15:0.25:3 steps=3 threads=2 vstar= newton.method=rk4 jacobian=exact &&
    has b.pdf $common output=b.pdf
  ok $? "basin: the CSV (with Newton's settings for v*) and --plot $(first py.err)"
  "$run" plot m.xml --steps 1 --out figs --format png >/dev/null 2>&1
  has figs/hip.png $common start=initial output=figs/hip.png && has figs/walk.png output=figs/walk.png
  ok $? "plot --out figs: every panel file, its output named DIR/FILE $(first py.err)"
  "$run" animate m.xml --steps 1 --fixedpoint --out a.html >/dev/null 2>&1
  has a.html $common start=fixedpoint slope_param=gamma output=a.html; ok $? "animate: the page's JSON block $(first py.err)"
  sed 's/^# steps=2$/# steps=3/' t.csv >edited.csv
  ! has edited.csv && grep -q checksum py.err; ok $? "an edited record fails the independent checksum too"
fi

# ---- --resume: every number-changing setting altered is refused ----
X="phi1:0.1577946889:0.2577946889:4"
Y="phi1':-1.5851631609:-0.8651631609:4"
"$run" basin m.xml --x "$X" --y "$Y" --steps 6 --out full.csv >/dev/null 2>&1
awk -F, 'BEGIN { OFS = "," } /^#/ || $1 == "ix" || $2 < 2 { print; next } { $5 = "not-computed"; $6 = ""; $7 = 0; print }' \
  full.csv >part.csv
refused() {
  what=$1 pat=$2 file=$3
  shift 3
  cp "$file" before
  "$run" "$@" >/dev/null 2>err
  rc=$?
  [ $rc = 1 ] && grep -q -- "$pat" err && cmp -s "$file" before
  ok $? "$what: refused naming it, the file left alone (exit $rc: $(first err))"
}
for alt in "--method rk4|cells.method = dopri5 in the file, rk4 in this run" \
           "--jacobian central|jacobian = exact in the file, central in this run" \
           "--max-iter 7|max_iter = 30 in the file, 7 in this run" \
           "--set l=0.41|param.l = 0.4 in the file, 0.41 in this run" \
           "--tol 1e-7|tol = 1e-06 in the file, 1e-07 in this run"; do
  opt=${alt%%|*} pat=${alt#*|}
  cp part.csv b.csv
  # shellcheck disable=SC2086
  refused "basin --resume with $opt" "$pat" b.csv basin m.xml --x "$X" --y "$Y" --steps 6 --out b.csv --resume $opt
done
cp part.csv b.csv
"$run" basin m.xml --x "$X" --y "$Y" --steps 6 --out b.csv --resume --threads 1 >out 2>err
rc=$?
grep -v '^# \(threads\|command\|output\|record_sha256\)=' b.csv >b.nn
grep -v '^# \(threads\|command\|output\|record_sha256\)=' full.csv >full.nn
[ $rc = 0 ] && grep -q "8 of 16 cells kept" out && cmp -s b.nn full.nn && grep -qx '# threads=1' b.csv
ok $? "basin --resume with another --threads: allowed, the same file but for the notes (exit $rc)"
sw() { "$run" sweep m.xml --param gamma --from 0.009 --to 0.012 --points 4 "$@"; }
sw --out sfull.csv >/dev/null 2>&1
awk '/^#/ || /^gamma,/ { print; next } k < 2 { print; k++ }' sfull.csv >spart.csv
for alt in "--map-steps 2|map_steps = 1 in the file, 2 in this run" \
           "--max-iter 9|max_iter = 30 in the file, 9 in this run" \
           "--tol 1e-9|sim.rtol = " \
           "--block 3|block = 2 in the file, 3 in this run" \
           "--set gamma=0.02|param.gamma = 0.01 in the file, 0.02 in this run"; do
  opt=${alt%%|*} pat=${alt#*|}
  cp spart.csv s.csv
  # shellcheck disable=SC2086
  refused "sweep --resume with $opt" "$pat" s.csv sweep m.xml --param gamma --from 0.009 --to 0.012 --points 4 --out s.csv --resume $opt
done
cp spart.csv s.csv
refused "sweep --resume with --to 0.013" "to = 0.012 in the file, 0.013 in this run" \
  s.csv sweep m.xml --param gamma --from 0.009 --to 0.013 --points 4 --out s.csv --resume
cp spart.csv s.csv
sw --out s.csv --resume --threads 2 >/dev/null 2>err
rc=$?
grep -v '^# \(threads\|command\|output\|record_sha256\)=' s.csv >s.nn
grep -v '^# \(threads\|command\|output\|record_sha256\)=' sfull.csv >sfull.nn
[ $rc = 0 ] && grep -q "2 of 4 points kept" err && cmp -s s.nn sfull.nn
ok $? "sweep --resume with --threads 2: allowed, the same points and record (exit $rc)"
sed 's/^# mbd-run sweep record 2$/# mbd-run sweep record 1/' spart.csv >s.csv
refused "sweep --resume of a file with an older record" "the record is of version 1" \
  s.csv sweep m.xml --param gamma --from 0.009 --to 0.012 --points 4 --out s.csv --resume

# ---- rerun: every kind of output reproduced ----
rr() {   # rr FILE [options]: rerun, exit 0 and "reproduced"
  f=$1
  shift
  "$run" rerun "$f" "$@" >rr.out 2>rr.err
  rc=$?
  [ $rc = 0 ] && grep -q "^reproduced: the new .* bit for bit" rr.out
}
for f in t.csv t.json fp.json e.svg e.png e.pdf an.json walk.csv sw.csv sw.json s2.csv b.csv b.pdf figs/angles.png a.html; do
  if [ -f "$f" ]; then
    rr "$f"
    ok $? "rerun $f: $(tail -n 1 rr.out)$(first rr.err)"
  else
    skip "$f was not written (python3 missing)"
  fi
done
ls | grep -q '\.tmp\.' && bad=1 || bad=0
[ $bad = 0 ] && ! ls "${TMPDIR:-/tmp}" | grep -q "^mbd-rerun\.$$" ; ok $? "rerun leaves no temporary file"
"$run" simulate m.xml --steps 1 --out t1.csv >/dev/null 2>&1
rr t1.csv -o t1new.csv
[ $? = 0 ] && cmp -s t1.csv t1new.csv && grep -q "written to t1new.csv" rr.out
ok $? "rerun -o OUT keeps the new file: the same bytes"

# the model file changed: refused with the reason; --model with the file used
cp m.xml used.xml
echo '<!-- changed -->' >>m.xml
"$run" rerun t1.csv >rr.out 2>rr.err
rc=$?
[ $rc = 1 ] && grep -q "the model file m.xml is not the one of the run: its SHA-256 is [0-9a-f]\{64\}, the record's $sha" rr.err
ok $? "rerun after the model file changed: refused, saying why (exit $rc: $(first rr.err))"
rr t1.csv --model used.xml
ok $? "rerun --model with the file that was used: reproduced ($(tail -n 1 rr.out))"
"$run" rerun t1.csv --model "$models/hipspring.xml" >rr.out 2>rr.err
[ $? = 1 ] && grep -q "is not the one of the run" rr.err; ok $? "rerun --model with another model: refused"
cp used.xml m.xml

# an edited record is reported, not trusted; an edited number is found
sed 's/^# param.gamma=0.01$/# param.gamma=0.02/' t1.csv >ed.csv
"$run" rerun ed.csv >rr.out 2>rr.err
rc=$?
[ $rc = 1 ] && grep -q "ed.csv: the record was changed after it was written (record_sha256 does not match its lines): the record is not trusted, nothing is rerun" rr.err
ok $? "rerun of a CSV whose record was edited by hand: reported, not run (exit $rc)"
sed 's/"model": "compass-round-feet", "model_file"/"model": "compass", "model_file"/' fp.json >ed.json
"$run" rerun ed.json >rr.out 2>rr.err
[ $? = 1 ] && grep -q "not trusted" rr.err; ok $? "... and of a JSON file whose provenance was edited"
awk -F, 'BEGIN { OFS = "," } NR == 60 { $3 = $3 + 0.001 } { print }' t1.csv >num.csv
"$run" rerun num.csv >rr.out 2>rr.err
rc=$?
[ $rc = 4 ] && grep -q "^NOT reproduced" rr.out && grep -q "largest numeric difference 0.000999.* at line 60 of num.csv" rr.out
ok $? "rerun of a file with a number changed: exit 4 and the largest difference ($(grep largest rr.out | cut -c1-120))"
if [ -n "$py" ] && [ -f e.png ]; then
  # e.png's record on the picture of another point: the pixels differ
  "$run" stability m.xml --at 0.21,-1.4,-1.1 --plot f.png >/dev/null 2>&1
  "$py" - <<'PY'
def chunks(d):
    i, out = 8, []
    while i < len(d):
        n = int.from_bytes(d[i:i + 4], "big"); out.append(d[i:i + 12 + n]); i += 12 + n
    return out
e = chunks(open("e.png", "rb").read()); f = chunks(open("f.png", "rb").read())
rec = [c for c in e if c[4:8] == b"tEXt"][0]
pic = [c for c in f if c[4:8] != b"tEXt"]
open("mix.png", "wb").write(b"\x89PNG\r\n\x1a\n" + pic[0] + rec + b"".join(pic[1:]))
PY
  "$run" rerun mix.png >rr.out 2>rr.err
  rc=$?
  [ $rc = 4 ] && grep -q "largest difference [0-9]* of 255 in a colour channel; [1-9][0-9]* pixels differ" rr.out
  ok $? "rerun of a PNG whose picture is not the run's: exit 4, the pixel difference ($(tail -n 1 rr.out))"
  sed 's/jacobian=central/jacobian=forward/' e.svg >ed.svg
  "$run" rerun ed.svg >rr.out 2>rr.err
  [ $? = 1 ] && grep -q "not trusted" rr.err; ok $? "rerun of an SVG whose <metadata> record was edited: not trusted"
else
  skip "python3 not available"
  skip "python3 not available"
fi
printf 't,x\n0,1\n' >plain.csv
"$run" rerun plain.csv >/dev/null 2>rr.err
[ $? = 1 ] && grep -q "no record of an mbd-run run" rr.err; ok $? "rerun of a file without a record: exit 1"
"$run" rerun >/dev/null 2>&1; [ $? = 2 ]; ok $? "rerun without a file: usage, exit 2"

# ---- the CSV in numpy and Octave, with their default comment handling ----
"$run" simulate m.xml --steps 2 --out traj.csv >/dev/null 2>&1
cut -d, -f1-20 traj.csv >traj20.csv   # without the text column 'active'
"$run" basin m.xml --x "$X" --y "$Y" --steps 6 --out bas.csv >/dev/null 2>&1
if [ -n "$py" ] && "$py" -c 'import numpy' 2>/dev/null; then
  "$py" - <<'PY'
import numpy as np
a = np.genfromtxt("traj.csv", delimiter=",", names=True, dtype=None, encoding=None)
assert a.dtype.names[:3] == ("t", "xh", "yh"), a.dtype.names[:3]
assert a["t"][0] == 0 and a.shape[0] > 900 and np.all(np.diff(a["t"]) >= 0), a.shape
b = np.genfromtxt("traj.csv", delimiter=",", skip_header=1)
assert b.shape[1] == 21 and not np.isnan(b[:, :20]).any(), b.shape
c = np.genfromtxt("bas.csv", delimiter=",", names=True, dtype=None, encoding=None)
assert c.shape == (16,) and c["ix"][5] == 1 and c["iy"][5] == 1, c
s = np.genfromtxt("sfull.csv", delimiter=",", names=True)
assert s["gamma"][0] == 0.009 and s.shape == (4,), s
PY
  ok $? "numpy genfromtxt (comments '#'): names=True, the trajectory, basin and sweep CSVs"
else
  skip "python3 with numpy not available"
fi
if command -v octave >/dev/null 2>&1; then
  # importdata finds header lines by itself only up to 25 (a record is longer):
  # the count is given, or textscan skips the '#' lines (CommentStyle)
  timeout 120 octave --no-gui -q --eval '
    t = strsplit(fileread("traj.csv"), "\n");
    nh = 1 + sum(strncmp(t, "#", 1));
    s = importdata("traj20.csv", ",", nh);
    assert(size(s.data, 2) == 20 && size(s.data, 1) > 900 && s.data(1, 1) == 0);
    assert(strncmp(s.textdata{1}, "t,xh,yh,phi1,phi2", 17));
    d = dlmread("traj.csv", ",", nh, 0);
    assert(d(1, 1) == 0 && abs(d(2, 2) - s.data(2, 2)) < 1e-12 && size(d, 1) == size(s.data, 1));
    fid = fopen("traj.csv");
    c = textscan(fid, [repmat("%f", 1, 20) "%s"], "Delimiter", ",", "HeaderLines", 1, "CommentStyle", "#");
    fclose(fid);
    assert(numel(c{1}) == size(s.data, 1) && c{1}(1) == 0 && strcmp(c{21}{1}, "foot1"));
    fid = fopen("sfull.csv");
    w = textscan(fid, "%f %f %*[^\n]", "Delimiter", ",", "HeaderLines", 1, "CommentStyle", "#");
    fclose(fid);
    assert(abs(w{1}(1) - 0.009) < 1e-15 && numel(w{1}) >= 4 && all(w{2}(1:4) == 1));
  ' >oct.out 2>&1
  ok $? "Octave: textscan (HeaderLines 1, CommentStyle #), dlmread and importdata with the header count ($(grep -i error oct.out | head -n 1))"
else
  skip "octave not available"
fi
echo "1..$n"
