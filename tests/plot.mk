# tests/plot.mk — mbd-run plot, the eigenvalue plot, mbd-run animate
dist_check_SCRIPTS += tests/cli/plot.sh tests/cli/animate.sh
EXTRA_DIST += doc/tutorial.md doc/figures/compass-walk.svg doc/figures/eigenvalues.svg doc/figures/animation.png \
	doc/figures/fold.svg doc/figures/basin.png doc/figures/gsn-gamma.svg doc/figures/mfpt.svg
EXTRA_DIST += tests/models/hostile-names.xml
