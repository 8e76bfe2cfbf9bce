# tests — model-level tests and benchmarks; each group in its own fragment
include tests/compile.mk
include tests/hybrid.mk
include tests/gait.mk
include tests/cli.mk
include tests/bench/compass.mk
include tests/bench/star.mk
include tests/models.mk
include tests/fuzz/fuzz.mk
include tests/harden.mk
include tests/plot.mk
include tests/basin.mk
include tests/exact.mk
include tests/sweep.mk
include tests/mpi.mk
include tests/doc.mk
include tests/scale.mk
include tests/linear.mk
