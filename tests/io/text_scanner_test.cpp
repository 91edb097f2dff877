#include "io/text_scanner.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "io_test_util.hpp"

namespace simhuman::io {
namespace {

using test::TempDir;

TEST(ParseError, MessageNamesFileLineColumn) {
  ParseError e("man.dat", 12, 5, "expected a number after 'centre', found 'abc'");
  EXPECT_STREQ(e.what(), "man.dat:12:5: expected a number after 'centre', found 'abc'");
  EXPECT_EQ(e.file(), "man.dat");
  EXPECT_EQ(e.line(), 12);
  EXPECT_EQ(e.column(), 5);
  EXPECT_EQ(e.message(), "expected a number after 'centre', found 'abc'");
  const std::runtime_error& base = e;  // usable as a runtime_error
  EXPECT_NE(std::string(base.what()).find("man.dat:12:5"), std::string::npos);
}

TEST(TextScanner, LineAndColumnFromOffsets) {
  TextScanner sc("ab\ncd\r\n\nxyz", "f.txt");
  EXPECT_EQ(sc.pos_at(0).line, 1);
  EXPECT_EQ(sc.pos_at(0).column, 1);
  EXPECT_EQ(sc.pos_at(1).column, 2);
  EXPECT_EQ(sc.pos_at(3).line, 2);
  EXPECT_EQ(sc.pos_at(3).column, 1);
  EXPECT_EQ(sc.pos_at(8).line, 4);
  EXPECT_EQ(sc.pos_at(10).column, 3);
  EXPECT_EQ(sc.pos_at(1000).line, 4);  // clamped
}

TEST(TextScanner, FailReportsLocation) {
  TextScanner sc("one two\n  three", "x.dat");
  sc.next();
  sc.next();
  Token t = sc.next();
  EXPECT_EQ(t.text, "three");
  EXPECT_PARSE_ERROR(sc.fail_expected(t, "a number"), "x.dat", 2, "x.dat:2:3: expected a number, found 'three'");
  Token end = sc.next();
  EXPECT_TRUE(end.empty());
  EXPECT_PARSE_ERROR(sc.fail_expected(end, "NODE"), "x.dat", 2, "expected NODE, found end of file");
}

TEST(TextScanner, VrmlTokens) {
  TextScanner sc("#VRML V2.0 utf8\nDEF a{b[1,2 -3]}\"s \\\"q\\\" \\\\\"c#comment\nd", "t.wrl",
                 ScanOptions{true, true, true});
  std::vector<std::string> got;
  for (Token t = sc.next(); !t.empty(); t = sc.next()) got.emplace_back(t.text);
  std::vector<std::string> want = {"DEF", "a", "{", "b", "[", "1", "2", "-3", "]", "}", "\"s \\\"q\\\" \\\\\"",
                                   "c",   "d"};
  EXPECT_EQ(got, want);
  EXPECT_EQ(TextScanner::unquote(got[10]), "s \"q\" \\");
}

TEST(TextScanner, UnterminatedStringIsAnError) {
  TextScanner sc("#VRML\n  \"abc", "t.wrl", ScanOptions{true, true, true});
  EXPECT_PARSE_ERROR(sc.next(), "t.wrl", 2, "unterminated string");
}

TEST(TextScanner, LineFormatHashOnlyAtTokenStart) {
  TextScanner sc("MESH my#file.wrl  # trailing\nNODE a#b # c\n#whole line\nEND", "t.dat");
  EXPECT_EQ(sc.next().text, "MESH");
  EXPECT_EQ(sc.rest_of_line().text, "my#file.wrl");
  EXPECT_EQ(sc.next().text, "NODE");
  EXPECT_EQ(sc.next_in_line().text, "a#b");
  EXPECT_TRUE(sc.at_line_end());
  EXPECT_TRUE(sc.next_in_line().empty());
  EXPECT_EQ(sc.next().text, "END");
  EXPECT_TRUE(sc.at_end());
}

TEST(TextScanner, SkipsUtf8Bom) {
  TextScanner sc("\xEF\xBB\xBFword", "bom.txt");
  Token t = sc.next();
  EXPECT_EQ(t.text, "word");
  EXPECT_EQ(sc.pos_at(t.offset).column, 4);
}

TEST(TextScanner, DescribeEscapesControlBytesAndTruncates) {
  TextScanner sc("", "f");
  EXPECT_EQ(sc.describe(Token{"a\x01"
                              "b",
                              0}),
            "'a\\x01b'");
  std::string long_text(100, 'x');
  std::string d = sc.describe(Token{long_text, 0});
  EXPECT_LT(d.size(), 50u);
  EXPECT_NE(d.find("..."), std::string::npos);
  EXPECT_EQ(sc.describe(Token{}, true), "end of line");
}

TEST(Numbers, FloatForms) {
  struct Case {
    const char* text;
    float value;
  } cases[] = {{"1", 1.0f},       {"-1", -1.0f},    {"+1.5", 1.5f},    {".5", 0.5f}, {"-.5e-3", -0.0005f},
               {"1E+3", 1000.0f}, {"0x1F", 31.0f},  {"-0x10", -16.0f}, {"5.", 5.0f}, {"0.0024036", 0.0024036f},
               {"3e-2", 0.03f},   {"1e-40", 1e-40f}};
  for (const auto& c : cases) {
    float f = -99;
    EXPECT_EQ(parse_float(c.text, f), NumberStatus::ok) << c.text;
    EXPECT_EQ(f, c.value) << c.text;
  }
  float z = 1;
  EXPECT_EQ(parse_float("-1e-60", z), NumberStatus::ok);  // underflow becomes a signed zero
  EXPECT_EQ(z, 0.0f);
  EXPECT_TRUE(std::signbit(z));
}

TEST(Numbers, FloatRejects) {
  float f = 0;
  for (const char* s : {"nan", "NaN", "-nan", "inf", "-inf", "infinity", "+Infinity"})
    EXPECT_EQ(parse_float(s, f), NumberStatus::not_finite) << s;
  for (const char* s : {"1e39", "-3.5e38", "1e999999999999"})
    EXPECT_EQ(parse_float(s, f), NumberStatus::out_of_range) << s;
  for (const char* s : {"", "abc", "1e", "1.5f", "+-1", "--1", "0x", "0xg", "1..2", "-", ".", "1,2", "0x1.8p3"})
    EXPECT_EQ(parse_float(s, f), NumberStatus::not_a_number) << s;
  double d = 0;
  EXPECT_EQ(parse_double("1e39", d), NumberStatus::ok);
  EXPECT_EQ(d, 1e39);
  EXPECT_EQ(parse_double("1e400", d), NumberStatus::out_of_range);
}

TEST(Numbers, Integers) {
  std::int64_t v = 0;
  EXPECT_EQ(parse_int("42", v, -100, 100), NumberStatus::ok);
  EXPECT_EQ(v, 42);
  EXPECT_EQ(parse_int("-0x10", v, -100, 100), NumberStatus::ok);
  EXPECT_EQ(v, -16);
  EXPECT_EQ(parse_int("+7", v, -100, 100), NumberStatus::ok);
  EXPECT_EQ(v, 7);
  EXPECT_EQ(parse_int("3.0", v, -100, 100), NumberStatus::ok);
  EXPECT_EQ(v, 3);
  EXPECT_EQ(parse_int("1.5", v, -100, 100), NumberStatus::not_a_number);
  EXPECT_EQ(parse_int("101", v, -100, 100), NumberStatus::out_of_range);
  EXPECT_EQ(parse_int("99999999999999999999999", v, -100, 100), NumberStatus::out_of_range);
  EXPECT_EQ(parse_int("nan", v, -100, 100), NumberStatus::not_finite);
  EXPECT_EQ(parse_int("x1", v, -100, 100), NumberStatus::not_a_number);
}

TEST(Numbers, NumericLooksAndNonFiniteWords) {
  EXPECT_TRUE(looks_numeric("-1"));
  EXPECT_TRUE(looks_numeric(".5"));
  EXPECT_TRUE(looks_numeric("+x"));
  EXPECT_FALSE(looks_numeric("a1"));
  EXPECT_FALSE(looks_numeric(""));
  EXPECT_TRUE(is_non_finite_word("-INF"));
  EXPECT_TRUE(is_non_finite_word("NaN"));
  EXPECT_FALSE(is_non_finite_word("info"));
}

TEST(Numbers, FormatFloatRoundTripsBitExactly) {
  std::mt19937 rng(1234);
  std::uniform_int_distribution<std::uint32_t> bits;
  int checked = 0;
  while (checked < 20000) {
    float f = std::bit_cast<float>(bits(rng));
    if (!std::isfinite(f)) continue;
    float back = 0;
    std::string s = format_float(f);
    ASSERT_EQ(parse_float(s, back), NumberStatus::ok) << s;
    ASSERT_EQ(std::bit_cast<std::uint32_t>(back), std::bit_cast<std::uint32_t>(f)) << s;
    ++checked;
  }
  EXPECT_EQ(format_float(0.1f), "0.1");
  EXPECT_EQ(format_float(-0.0f), "-0");
  EXPECT_EQ(format_float(1.0f), "1");
}

TEST(Files, ReadMissingFileThrowsFileError) {
  TempDir dir;
  EXPECT_THROW(read_text_file(dir / "none.txt"), FileError);
  EXPECT_THROW(read_text_file(dir.path()), FileError);
}

TEST(Files, AtomicWriteCreatesAndReplaces) {
  TempDir dir;
  auto p = dir / "out.txt";
  write_file_atomically(p, "first");
  EXPECT_EQ(read_text_file(p), "first");
  write_file_atomically(p, "second, longer content");
  EXPECT_EQ(read_text_file(p), "second, longer content");
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1u);  // no temporaries left behind
}

TEST(Files, AtomicWriteFailureLeavesNothing) {
  TempDir dir;
  EXPECT_THROW(write_file_atomically(dir / "missing_folder" / "x.txt", "data"), FileError);
  // The target is a non-empty directory: rename fails, the temporary must be removed.
  std::filesystem::create_directory(dir / "target");
  std::ofstream(dir / "target" / "keep.txt") << "keep";
  EXPECT_THROW(write_file_atomically(dir / "target", "data"), FileError);
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    ++files;
    EXPECT_EQ(e.path().filename(), "target");
  }
  EXPECT_EQ(files, 1u);
  EXPECT_EQ(read_text_file(dir / "target" / "keep.txt"), "keep");
}

}  // namespace
}  // namespace simhuman::io
