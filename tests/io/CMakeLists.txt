# Tests for io/ (see tests/CMakeLists.txt for simhuman_test).
