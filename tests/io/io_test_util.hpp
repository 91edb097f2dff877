// Helpers shared by the io/ tests: test data paths, temporary folders, and
// checks that a ParseError names the file, the line and what was expected.
#pragma once
#include <atomic>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include <gtest/gtest.h>
#include <unistd.h>

#include "io/text_scanner.hpp"

namespace simhuman::io::test {

inline std::filesystem::path data_path(std::string_view name) {
  return std::filesystem::path(SIMHUMAN_SOURCE_DIR) / "tests" / "io" / "data" / std::string(name);
}

/// A fresh empty folder, removed with its contents on destruction.
class TempDir {
 public:
  TempDir() {
    static std::atomic<int> n{0};
    path_ = std::filesystem::temp_directory_path() /
            ("simhuman_io_test_" + std::to_string(::getpid()) + "_" + std::to_string(n++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(std::string_view name) const { return path_ / std::string(name); }

 private:
  std::filesystem::path path_;
};

/// Runs f, which must throw ParseError; returns it (or nullopt after a test failure).
template <class F>
std::optional<ParseError> catch_parse_error(F&& f) {
  try {
    f();
  } catch (const ParseError& e) {
    return e;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected ParseError, got another exception: " << e.what();
    return std::nullopt;
  }
  ADD_FAILURE() << "expected ParseError, nothing was thrown";
  return std::nullopt;
}

/// Asserts that f throws a ParseError at `file:line:` whose message contains `expect`.
#define EXPECT_PARSE_ERROR(stmt, in_file, at_line, expect)                                          \
  do {                                                                                              \
    auto err_ = ::simhuman::io::test::catch_parse_error([&] { (void)(stmt); });                     \
    if (err_) {                                                                                     \
      const std::string what_ = err_->what();                                                       \
      const std::string file_ = (in_file);                                                          \
      const int line_ = (at_line);                                                                  \
      EXPECT_EQ(err_->file(), file_) << what_;                                                      \
      EXPECT_EQ(err_->line(), line_) << what_;                                                      \
      EXPECT_NE(what_.find(file_ + ":" + std::to_string(line_) + ":"), std::string::npos) << what_; \
      EXPECT_NE(what_.find(expect), std::string::npos) << "message: " << what_;                     \
    }                                                                                               \
  } while (0)

/// True when some warning contains all of the given parts.
inline bool has_warning(const std::vector<std::string>& warnings, std::string_view a, std::string_view b = {}) {
  for (const auto& w : warnings)
    if (w.find(a) != std::string::npos && w.find(b) != std::string::npos) return true;
  return false;
}

}  // namespace simhuman::io::test
