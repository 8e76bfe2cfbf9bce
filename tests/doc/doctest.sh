#!/bin/sh
# tests/doc/doctest.sh — the doc test (tests/doc/doctest.py, markers in
# doc/doc-test.md): every mbd-run output shown in README.md, doc/tutorial.md
# and doc/models.md equals the program's to the digits shown.
if ! command -v python3 >/dev/null 2>&1; then
  echo "1..0 # SKIP python3 not found"
  exit 0
fi
exec python3 "$MBD_SRCDIR/tests/doc/doctest.py"
