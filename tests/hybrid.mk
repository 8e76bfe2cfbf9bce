# tests/hybrid.mk
