#!/bin/sh
# tests/cli/startup.sh — the program the README runs, mbd-run/mbd-run in the
# build tree, is the real binary (linked with libtool's -static against
# libmbd's archive), not a libtool wrapper script that costs ~60 ms a call
# (issue 16 item 4); it needs no LD_LIBRARY_PATH and carries no rpath into
# the build tree.  A build configured --disable-static has no archive and
# keeps the wrapper: the checks are skipped there.
# Libraries needed only for pictures cost nothing to a run that draws
# nothing: cairo is opened with dlopen on the first picture, so --version
# and fixedpoint do not load it, and a plot without it is one clear error
# that writes nothing.  So is CHOLMOD (with its ordering libraries), which
# libmbd opens when a model first needs the sparse backend: the walkers
# never do.  With a cached model (libmbd/xml/spec_cache.h) libxml2 is not
# loaded either: tests/cli/spec_cache.sh.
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
# glibc's loader lists what it loads with LD_DEBUG=libs (elsewhere: skipped)
libs=$(LD_DEBUG=libs "$run" --version 2>&1 >/dev/null)
if printf '%s\n' "$libs" | grep -q 'calling init'; then
  ! printf '%s\n' "$libs" | grep -q 'libcairo'
  ok $? "--version does not load libcairo"
  ! printf '%s\n' "$libs" | grep -Eq 'libcholmod|libamd|libmetis'
  ok $? "--version does not load CHOLMOD or its ordering libraries"
  libs=$(LD_DEBUG=libs "$run" fixedpoint "$MBD_SRCDIR/models/compass.xml" 2>&1 >/dev/null)
  ! printf '%s\n' "$libs" | grep -q 'libcairo'
  ok $? "fixedpoint does not load libcairo"
  ! printf '%s\n' "$libs" | grep -Eq 'libcholmod|libamd|libcolamd|libmetis|libsuitesparseconfig'
  ok $? "fixedpoint does not load CHOLMOD or its ordering libraries"
else
  skip "LD_DEBUG=libs lists nothing (not glibc's loader)"
  skip "LD_DEBUG=libs lists nothing"
  skip "LD_DEBUG=libs lists nothing"
  skip "LD_DEBUG=libs lists nothing"
fi
# configure found the static LAPACK/BLAS archives: mbd-run needs no shared
# LAPACK, BLAS, libgfortran or libquadmath (configure.ac says why)
if [ "${MBD_STATIC_LAPACK:-no}" = yes ] && command -v readelf >/dev/null 2>&1; then
  needed=$(readelf -d "$run" | grep NEEDED)
  ! printf '%s\n' "$needed" | grep -Eq 'liblapack|libblas|libgfortran|libquadmath'
  ok $? "mbd-run links the static LAPACK/BLAS: no shared LAPACK, BLAS, gfortran, quadmath needed"
else
  skip "mbd-run links the shared LAPACK/BLAS (configure found no static archives, or no readelf)"
fi
out=$(MBD_LIBCHOLMOD=/nonexistent/libcholmod.so.3 "$run" fixedpoint "$MBD_SRCDIR/models/compass.xml" 2>&1); rc=$?
[ $rc = 0 ] && printf '%s\n' "$out" | grep -q 'verdict: stable'
ok $? "fixedpoint runs without CHOLMOD (\$MBD_LIBCHOLMOD=/nonexistent: exit $rc)"
tmp=$(mktemp -d) || exit 1
trap 'rm -rf "$tmp"' EXIT
err=$(cd "$tmp" && MBD_LIBCAIRO=/nonexistent/libcairo.so.2 "$run" plot "$MBD_SRCDIR/models/compass.xml" \
  --steps 1 --out pics 2>&1); rc=$?
[ $rc = 1 ] && printf '%s\n' "$err" | grep -q 'cairo library /nonexistent/libcairo.so.2.*cannot be loaded' &&
  [ ! -e "$tmp/pics" ]
ok $? "plot without cairo: exit 1, one error naming the library, no directory written ($err)"
err=$(cd "$tmp" && MBD_LIBCAIRO=/nonexistent "$run" fixedpoint "$MBD_SRCDIR/models/compass.xml" --plot e.svg 2>&1)
rc=$?
[ $rc = 1 ] && printf '%s\n' "$err" | grep -q 'cairo library' && [ ! -e "$tmp/e.svg" ]
ok $? "fixedpoint --plot without cairo: exit 1 before the work, nothing written"
(cd "$tmp" && "$run" fixedpoint "$MBD_SRCDIR/models/compass.xml" --plot e.svg >/dev/null 2>&1) &&
  grep -q '<svg' "$tmp/e.svg"
ok $? "with cairo the eigenvalue plot is drawn"
echo "1..$n"
