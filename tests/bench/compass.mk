# tests/bench/compass.mk
