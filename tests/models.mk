# tests/models.mk
