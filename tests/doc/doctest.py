#!/usr/bin/env python3
# tests/doc/doctest.py — the doc test: every mbd-run output shown in the user
# docs is run and compared with what the program prints (doc/doc-test.md
# describes the markers).  Prints TAP; with --update rewrites the docs from
# the program instead.
#
#   doctest.py [--update] [-q] [FILE.md ...]      (-q: only what differs)
#
# The files default to README.md doc/tutorial.md doc/models.md under
# $MBD_SRCDIR; the program is $MBD_BUILDDIR/mbd-run/mbd-run.  Every command
# runs in a fresh temporary directory holding links to the source tree's
# models/ and tests/, so relative paths in the docs work and files the
# commands write go nowhere near the sources.
import concurrent.futures
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile

TIMEOUT = 600   # seconds a documented command may take (a hang guard)

# A number: optional ~ (its value varies: timing, round-off) and sign (ASCII
# or U+2212), digits, optional fraction and exponent, an optional i (the
# imaginary part of an eigenvalue); not glued to a word on its left (phi1,
# foot2, x4 are text) nor on its right (4x4 and 2nd stay text).
NUM = re.compile(r"(?<![\w.'])(~?)([-+\u2212]?)(\d+(?:\.\d*)?|\.\d+)([eE][-+\u2212]?\d+)?(?=i?(?!\w|\.\d))")
RUN_DEF = re.compile(r"<!--\s*doc-run\s+([\w.-]+)\s*:\s*(.*?)\s*-->", re.S)
VALUE = re.compile(r"(~?[-\u2212]?\d+(?:\.\d+)?(?:[eE][-+\u2212]?\d+)?)<!--=([\w.-]+)\s+(.*?)-->")
BLOCK_OPT = re.compile(r"^<!--\s*doc-test:\s*(.*?)\s*-->\s*$")
ELLIPSIS = "..."


def fail_usage(msg):
    sys.stderr.write("doctest.py: %s\n" % msg)
    sys.exit(2)


class Runner:
    """Runs mbd-run commands (cached by their argument list)."""

    def __init__(self, srcdir, builddir):
        self.srcdir = srcdir
        self.prog = os.path.join(builddir, "mbd-run", "mbd-run")
        if not os.access(self.prog, os.X_OK):
            fail_usage("no program %s (build it first)" % self.prog)
        self.cache = {}

    def run(self, cmdline):
        """(status, output) of one 'mbd-run ARGS' command line."""
        try:
            argv = shlex.split(cmdline)
        except ValueError as e:
            return None, "cannot parse the command: %s" % e
        if not argv or argv[0] != "mbd-run":
            return None, "a doc-test command must start with 'mbd-run'"
        key = tuple(argv)
        if key in self.cache:
            return self.cache[key]
        tmp = tempfile.mkdtemp(prefix="mbd-doctest.")
        try:
            for sub in ("models", "tests"):
                os.symlink(os.path.join(self.srcdir, sub), os.path.join(tmp, sub))
            try:
                # the run records' time (mbd-run/record.h) fixed: the shown
                # provenance stays the program's output byte for byte
                # and the back end it names (codegen=) independent of what
                # other tests left in the cache: without a cache, a short run
                # is interpreted and a long one compiled, as --codegen auto
                # decides
                env = dict(os.environ, SOURCE_DATE_EPOCH="1767225600", MBD_CODEGEN_CACHE="off")
                # a guard against a hang, not a speed check: the tutorial's
                # 3D sweep takes ~8 s, 10-20 times that built with ASan
                p = subprocess.run([self.prog] + argv[1:], cwd=tmp, stdout=subprocess.PIPE,
                                   stderr=subprocess.PIPE, timeout=TIMEOUT, env=env)
                out, err = (x.decode("utf-8", "replace") for x in (p.stdout, p.stderr))
                if out and err and not out.endswith("\n"):
                    out += "\n"
                res = (p.returncode, out + err)
            except subprocess.TimeoutExpired:
                res = (None, "the command did not finish within %d s" % TIMEOUT)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        self.cache[key] = res
        return res


def tokens(line):
    """The numbers of a line as (match) objects and its shape: the text with
    every number replaced by '#' and white space collapsed."""
    nums = list(NUM.finditer(line))
    shape = NUM.sub("#", line)
    return nums, " ".join(shape.split())


def to_float(sign, mant, exp):
    s = "-" if sign in ("-", "\u2212") else ""
    e = (exp or "").replace("\u2212", "-")
    return float(s + mant + e)


def shown_tol(mant, exp):
    """Half a unit in the last digit shown."""
    dec = len(mant.split(".", 1)[1]) if "." in mant else 0
    e = int(exp[1:].replace("\u2212", "-")) if exp else 0
    return 0.5 * 10.0 ** (e - dec)


def number_ok(doc, out, sig=None):
    """Does the program's number (match 'out') equal the doc's number (match
    'doc') to the digits the doc shows?  sig caps the digits compared."""
    if doc.group(1) == "~":
        return True
    dv = to_float(doc.group(2), doc.group(3), doc.group(4))
    ov = to_float(out.group(2), out.group(3), out.group(4))
    tol = shown_tol(doc.group(3), doc.group(4))
    if sig is not None and dv != 0.0:
        import math
        tol = max(tol, 0.5 * 10.0 ** (math.floor(math.log10(abs(dv))) - sig + 1))
    return abs(dv - ov) <= tol * (1.0 + 1e-9) + 1e-300


def line_problems(dline, oline, sig):
    """Differences between a doc line and a program line of the same shape."""
    dn, _ = tokens(dline)
    on, _ = tokens(oline)
    bad = [d.group(0) + " (program: " + o.group(0) + ")" for d, o in zip(dn, on) if not number_ok(d, o, sig)]
    return bad


def align(doc, out):
    """Edit-distance alignment of doc lines (where '...' stands for any number
    of program lines) with the program's lines; lines correspond when their
    shapes are equal.  Returns the list of operations (op, doc_index,
    out_index): 'eq', 'sub', 'del' (doc line missing from the output), 'ins'
    (output line missing from the doc), 'ell' (an ellipsis and the output
    lines it stands for, as out_index = (j0, j1)).  An extra output line
    costs 2, a changed line 3, a doc line missing from the output 4: a
    changed line is one line, not two; two equal lines and an extra one are
    a better match than three changed ones; and an ellipsis, which takes any
    output lines for free, must not make dropping the doc's lines cheap."""
    dshape = [tokens(l)[1] for l in doc]
    oshape = [tokens(l)[1] for l in out]
    n, m = len(doc), len(out)
    INF = 10 ** 9
    D = [[INF] * (m + 1) for _ in range(n + 1)]
    B = [[None] * (m + 1) for _ in range(n + 1)]
    D[0][0] = 0
    for j in range(1, m + 1):
        D[0][j] = 2 * j
        B[0][j] = ("ins",)
    for i in range(1, n + 1):
        ell = doc[i - 1].strip() == ELLIPSIS
        best, arg = INF, 0
        for j in range(0, m + 1):
            if ell:
                if D[i - 1][j] < best:
                    best, arg = D[i - 1][j], j
                D[i][j] = best
                B[i][j] = ("ell", arg)
                continue
            c, b = D[i - 1][j] + 4, ("del",)
            if j > 0:
                s = 0 if dshape[i - 1] == oshape[j - 1] else 3
                if D[i - 1][j - 1] + s <= c:
                    c, b = D[i - 1][j - 1] + s, ("eq" if s == 0 else "sub",)
                if D[i][j - 1] + 2 < c:
                    c, b = D[i][j - 1] + 2, ("ins",)
            D[i][j] = c
            B[i][j] = b
    ops = []
    i, j = n, m
    while i > 0 or j > 0:
        b = B[i][j]
        if b[0] == "ell":
            ops.append(("ell", i - 1, (b[1], j)))
            i, j = i - 1, b[1]
        elif b[0] in ("eq", "sub"):
            ops.append((b[0], i - 1, j - 1))
            i, j = i - 1, j - 1
        elif b[0] == "del":
            ops.append(("del", i - 1, None))
            i -= 1
        else:
            ops.append(("ins", None, j - 1))
            j -= 1
    ops.reverse()
    return ops


def remark(dline, oline):
    """The program's line with the doc line's '~' marks put back on the same
    numbers (a space before the number makes room for the mark)."""
    dn, _ = tokens(dline)
    on, _ = tokens(oline)
    for d, o in reversed(list(zip(dn, on))):
        if d.group(1) != "~" or o.group(1) == "~":
            continue
        k = o.start()
        if k >= 2 and oline[k - 2:k] == "  ":
            oline = oline[:k - 1] + "~" + oline[k:]
        else:
            oline = oline[:k] + "~" + oline[k:]
    return oline


def strip_marks(s):
    return NUM.sub(lambda mt: mt.group(0).lstrip("~"), s)


class Block:
    def __init__(self, path, lineno, start, end, cmd, body, opts):
        self.path, self.lineno = path, lineno
        self.start, self.end = start, end     # line indices of the output lines [start, end)
        self.cmd, self.body, self.opts = cmd, body, opts


def parse_opts(text):
    opts = {}
    for w in text.split():
        k, _, v = w.partition("=")
        if k in ("sig", "status") and v.isdigit():
            opts[k] = int(v)
        else:
            fail_usage("unknown doc-test option '%s'" % w)
    return opts


def find_blocks(path, lines):
    """Fenced code blocks whose first line is '$ mbd-run ...'."""
    blocks = []
    i = 0
    while i < len(lines):
        fence = re.match(r"^(```+|~~~+)", lines[i])
        if not fence:
            i += 1
            continue
        j = i + 1
        while j < len(lines) and not lines[j].startswith(fence.group(1)):
            j += 1
        if i + 1 < j and lines[i + 1].startswith("$ "):
            opts = {}
            if i > 0:
                mo = BLOCK_OPT.match(lines[i - 1])
                if mo:
                    opts = parse_opts(mo.group(1))
            blocks.append(Block(path, i + 2, i + 2, j, lines[i + 1][2:].strip(),
                                lines[i + 2:j], opts))
        i = j + 1
    return blocks


def check_block(runner, b):
    """(problems, new_body): what differs, and the body the program gives."""
    status, text = runner.run(b.cmd)
    if status is None:
        return [text], None
    out = text.rstrip("\n").split("\n") if text.strip() else []
    sig = b.opts.get("sig")
    probs = []
    new = []
    last = b.start  # the 1-based number of the doc line before the current one
    for op, i, j in align(b.body, out):
        if i is not None:
            last = b.start + i
        if op == "eq":
            bad = line_problems(b.body[i], out[j], sig)
            if bad:
                probs.append("line %d: %s" % (b.start + i + 1, "; ".join(bad)))
                new.append(remark(b.body[i], out[j]))
            else:
                new.append(b.body[i])
        elif op == "sub":
            probs.append("line %d: shown   %s\n      program %s" % (b.start + i + 1, b.body[i].strip(), out[j].strip()))
            new.append(remark(b.body[i], out[j]))
        elif op == "del":
            probs.append("line %d: not in the program's output: %s" % (b.start + i + 1, b.body[i].strip()))
        elif op == "ins":
            probs.append("after line %d: the program also prints: %s" % (last, out[j].strip()))
            new.append(out[j])
        else:
            new.append(b.body[i])
    if status != b.opts.get("status", 0):
        # an unexpected failure is reported, never pasted over the doc
        probs.append("the command exits with status %d: %s" % (status, " | ".join(out[-3:])))
        return probs, None
    return probs, new


def select(text, sel):
    """The value a selector picks from a command's output: a dotted JSON path
    (fixed_point.0, eigenvalues.1.1) or /regex/ whose first group is it."""
    sel = sel.strip()
    if sel.startswith("/") and sel.endswith("/") and len(sel) > 2:
        mo = re.search(sel[1:-1], text, re.M)
        if not mo:
            raise ValueError("/%s/ does not match the output" % sel[1:-1])
        return float(mo.group(1) if mo.groups() else mo.group(0))
    try:
        # the JSON object is one line of standard output (warnings may follow)
        v = json.loads(next(l for l in text.split("\n") if l.startswith("{")))
    except (ValueError, StopIteration):
        raise ValueError("the output is not JSON (use --format json or a /regex/ selector)")
    for k in sel.split("."):
        if isinstance(v, list):
            v = v[int(k)]
        elif isinstance(v, dict) and k in v:
            v = v[k]
        else:
            raise ValueError("no '%s' in the output" % k)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ValueError("'%s' is not a number" % sel)
    return float(v)


def format_like(shown, v):
    """v written with the digits and the minus sign of the shown number."""
    mo = NUM.fullmatch(shown)
    mant, exp = mo.group(3), mo.group(4)
    dec = len(mant.split(".", 1)[1]) if "." in mant else 0
    if exp:
        m, e = ("%.*e" % (dec, v)).split("e")
        s = "%se%d" % (m, int(e))
    else:
        s = "%.*f" % (dec, v)
    if s.startswith("-"):
        s = ("\u2212" if "\u2212" in shown else "-") + s[1:]
    if re.fullmatch(r"[-\u2212]0(\.0*)?(e.*)?", s):
        s = s[1:]
    return s


def process(runner, path, update, report):
    with open(path, encoding="utf-8") as f:
        text = f.read()
    lines = text.split("\n")
    rel = os.path.relpath(path, runner.srcdir) if path.startswith(runner.srcdir) else path
    changed = False
    # output blocks
    edits = []
    for b in find_blocks(path, lines):
        probs, new = check_block(runner, b)
        report("%s:%d: %s" % (rel, b.lineno, b.cmd), probs)
        if update and new is not None and new != b.body:
            edits.append((b, new))
    for b, new in reversed(edits):
        lines[b.start:b.end] = new
        changed = True
    text = "\n".join(lines)
    # values quoted in prose and tables
    runs = {}
    for mo in RUN_DEF.finditer(text):
        name = mo.group(1)
        if name in runs:
            fail_usage("%s: doc-run %s defined twice" % (rel, name))
        runs[name] = " ".join(mo.group(2).split())
    # a mark that follows no number would check nothing: name it
    used = set(mo.end(1) for mo in VALUE.finditer(text))
    for k in [mo.start() for mo in re.finditer(r"<!--=", text)]:
        if k not in used:
            report("%s:%d: %s" % (rel, text.count("\n", 0, k) + 1, text[k:text.find("-->", k) + 3]),
                   ["a <!--= mark must follow its number directly (no space)"])
    pieces = []
    last = 0
    for mo in VALUE.finditer(text):
        shown, name, sel = mo.group(1), mo.group(2), mo.group(3)
        lineno = text.count("\n", 0, mo.start()) + 1
        where = "%s:%d: %s = %s" % (rel, lineno, sel.strip(), shown)
        pieces.append(text[last:mo.start()])
        last = mo.end()
        if name not in runs:
            report(where, ["no <!-- doc-run %s: ... --> in %s" % (name, rel)])
            pieces.append(mo.group(0))
            continue
        status, out = runner.run(runs[name])
        try:
            if status is None:
                raise ValueError(out)
            v = select(out, sel)
        except (ValueError, IndexError) as e:
            report(where, ["%s (%s)" % (e, runs[name])])
            pieces.append(mo.group(0))
            continue
        probs = []
        if status != 0:
            probs.append("'%s' exits with status %d" % (runs[name], status))
        dmo = NUM.fullmatch(shown)
        if not number_ok(dmo, NUM.fullmatch(repr(v)) or NUM.fullmatch("%.17g" % v)):
            probs.append("the program gives %.12g (%s)" % (v, runs[name]))
        report(where, probs)
        if update and probs and status == 0 and dmo.group(1) != "~":
            pieces.append(format_like(shown, v) + text[mo.end(1):mo.end()])
            changed = True
        else:
            pieces.append(mo.group(0))
    pieces.append(text[last:])
    text = "".join(pieces)
    if update and changed:
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
        sys.stderr.write("updated %s\n" % rel)


def main():
    args = sys.argv[1:]
    update = "--update" in args
    quiet = "-q" in args
    files = [a for a in args if a not in ("--update", "-q")]
    for a in files:
        if a.startswith("-"):
            fail_usage("unknown option '%s' (usage: doctest.py [--update] [-q] [FILE.md ...])" % a)
    srcdir = os.path.abspath(os.environ.get("MBD_SRCDIR", "."))
    builddir = os.path.abspath(os.environ.get("MBD_BUILDDIR", srcdir))
    if not files:
        files = [os.path.join(srcdir, f) for f in ("README.md", "doc/tutorial.md", "doc/models.md")]
    runner = Runner(srcdir, builddir)
    # run every command first, two at a time (the order of the output does
    # not depend on it: each command has its own directory)
    cmds = []
    for f in files:
        with open(f, encoding="utf-8") as fh:
            text = fh.read()
        cmds += [b.cmd for b in find_blocks(f, text.split("\n"))]
        cmds += [" ".join(mo.group(2).split()) for mo in RUN_DEF.finditer(text)]
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        list(pool.map(runner.run, dict.fromkeys(cmds)))
    n = [0, 0]

    def report(what, probs):
        n[0] += 1
        if probs:
            n[1] += 1
            print("not ok %d - %s" % (n[0], what))
            for p in probs:
                for l in p.split("\n"):
                    print("#   " + l)
        elif not quiet:
            print("ok %d - %s" % (n[0], what))

    for f in files:
        process(runner, f, update, report)
    print("1..%d" % n[0])
    if update:
        sys.stderr.write("%d of %d checks differed%s\n" % (n[1], n[0], " (now updated: run again to check)" if n[1] else ""))
    return 1 if n[1] and not update else 0


if __name__ == "__main__":
    sys.exit(main())
