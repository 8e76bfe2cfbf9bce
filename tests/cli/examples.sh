#!/bin/sh
# tests/cli/examples.sh — the C examples of doc/examples/, built against the
# build tree with the public header alone, run on models/compass.xml and
# checked against the paper (doc/examples/check.sh; `make installcheck` runs
# the same checks on the examples built against the installed library).
exec sh "$MBD_SRCDIR/doc/examples/check.sh" "$MBD_BUILDDIR/doc/examples/paper" \
  "$MBD_BUILDDIR/doc/examples/sweep" "$MBD_SRCDIR/models/compass.xml"
