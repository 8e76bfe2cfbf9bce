# tests/harden.mk
