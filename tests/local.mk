# tests — model-level tests (the unit tests are listed with their stage)
