#!/bin/sh
# tests/cli/startup.sh — the program the README runs, mbd-run/mbd-run in the
# build tree, is the real binary (linked with libtool's -static against
# libmbd's archive), not a libtool wrapper script that costs ~60 ms a call
# (issue 16 item 4); it needs no LD_LIBRARY_PATH and carries no rpath into
# the build tree.  A build configured --disable-static has no archive and
# keeps the wrapper: the checks are skipped there.
run="$MBD_BUILDDIR/mbd-run/mbd-run"
n=0
ok() { n=$((n + 1)); if [ "$1" = 0 ]; then echo "ok $n - $2"; else echo "not ok $n - $2"; fi; }
skip() { n=$((n + 1)); echo "ok $n # SKIP $1"; }

if [ ! -f "$MBD_BUILDDIR/libmbd/.libs/libmbd.a" ]; then
  skip "no static libmbd (configured --disable-static): mbd-run is the libtool wrapper"
  skip "no static libmbd"
  skip "no static libmbd"
  echo "1..$n"
  exit 0
fi
magic=$(od -An -c -N4 "$run" | tr -d ' ')
[ "$magic" = '177ELF' ]; ok $? "mbd-run/mbd-run is an ELF binary, not a wrapper script (magic '$magic')"
if command -v readelf >/dev/null 2>&1; then
  ! readelf -d "$run" | grep -E 'R(UN)?PATH' | grep -q "$MBD_BUILDDIR"
  ok $? "no RPATH/RUNPATH into the build tree"
else
  skip "readelf not found"
fi
out=$(env -i "$run" --version 2>&1); rc=$?
[ $rc = 0 ] && printf '%s\n' "$out" | grep -q '^mbd-run'
ok $? "runs with an empty environment (no LD_LIBRARY_PATH): --version exits 0"
echo "1..$n"
