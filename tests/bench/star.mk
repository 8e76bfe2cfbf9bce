# tests/bench/star.mk
