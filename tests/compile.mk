# tests/compile.mk
