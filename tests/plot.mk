# tests/plot.mk
