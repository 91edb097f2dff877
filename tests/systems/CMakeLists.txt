# Tests for systems/ (see tests/CMakeLists.txt for simhuman_test).
