# tests/spatial_cmds.mk — every analysis command on spatial models (issue 15
# item 5): the lateral and top plot
# panels, and each mbd-run command on spatial walkers with a section (the
# drawing itself: tests/test_draw3d in animate3d.mk)
EXTRA_DIST += tests/models/c3d-point-rimless-lean.xml tests/models/hipspring3d-planar.xml \
  tests/models/simplest3d-planar.xml
dist_check_SCRIPTS += tests/cli/spatial_cmds.sh
