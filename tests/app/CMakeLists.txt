# Tests for app/ (see tests/CMakeLists.txt for simhuman_test).
