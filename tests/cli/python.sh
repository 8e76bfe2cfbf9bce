#!/bin/sh
# tests/cli/python.sh — the Python module mbd (libmbd/bindings/python): the
# pytest suite tests/python/test_mbd.py against the module of the build
# tree, as TAP (one line per test).  Skipped, with the reason, when configure
# found no Python with NumPy (MBD_PYTHON empty), when pytest is missing, and
# in the sanitizer build (an ASan-instrumented extension does not load into
# an un-instrumented python).
py=${MBD_PYTHON:-}
mod="$MBD_BUILDDIR/libmbd/bindings/python/.libs"
if [ "${MBD_SANITIZERS:-no}" = yes ]; then
  echo "1..0 # SKIP the sanitizer build: the instrumented module cannot be loaded into python"
  exit 0
fi
if [ -z "$py" ]; then
  echo "1..0 # SKIP built without the Python module (configure found no python3 with headers and NumPy: apt-get install python3-dev python3-numpy)"
  exit 0
fi
if ! "$py" -c 'import pytest' >/dev/null 2>&1; then
  echo "1..0 # SKIP $py has no pytest (apt-get install python3-pytest)"
  exit 0
fi
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
# no cache or bytecode in the source tree (read-only in distcheck)
PYTHONPATH="$mod" LD_LIBRARY_PATH="$MBD_BUILDDIR/libmbd/.libs${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" \
  PYTHONDONTWRITEBYTECODE=1 MBD_TMPDIR="$tmp" \
  "$py" -m pytest -v -p no:cacheprovider "$MBD_SRCDIR/tests/python/test_mbd.py" \
  >"$tmp/log" 2>&1
status=$?
n=0
while IFS= read -r line; do
  case $line in
    *"::"*" PASSED"*) n=$((n + 1)); t=${line%% PASSED*}; echo "ok $n - test_mbd.py::${t##*::}" ;;
    *"::"*" SKIPPED"*) n=$((n + 1)); t=${line%% SKIPPED*}; echo "ok $n - test_mbd.py::${t##*::} # SKIP ${line#* SKIPPED}" ;;
    *"::"*" FAILED"*|*"::"*" ERROR"*) n=$((n + 1)); t=${line%% [FE][AR][IR]*}; echo "not ok $n - test_mbd.py::${t##*::}" ;;
  esac
done <"$tmp/log"
n=$((n + 1))
if [ "$status" = 0 ] && [ "$n" -gt 20 ]; then
  echo "ok $n - pytest exit status 0, $((n - 1)) tests"
else
  echo "not ok $n - pytest exit status $status, $((n - 1)) tests"
  sed 's/^/# /' "$tmp/log" | tail -n 80
fi
echo "1..$n"
