// readme_snippets README.md OUT_DIR: extracts every ```cpp block of a Markdown file
// into a small CMake project that builds each block as its own executable against
// the installed simhuman package (tests/docs/run_readme_snippets.cmake drives it).
//
// A block may be preceded (blank lines between are fine) by a marker comment, which
// Markdown does not render:
//
//   <!-- snippet: WORD[, WORD...]
//   optional prelude: C++ lines put at file scope before the block
//   -->
//
// WORDs (optionally followed by a `(note)` on the same line): `program` (the default: the block is a whole translation unit; a main() is
// appended when it has none), `fragment` (statements: its #include lines go to file
// scope, the rest becomes the body of a function), `skip` (not compiled), and the
// flag `known-broken` (compiled and expected to fail; the test says when it starts
// compiling). #line directives make compiler messages point at README.md lines.
//
// Writes OUT_DIR/CMakeLists.txt, OUT_DIR/snippet_<n>.cpp and OUT_DIR/manifest.txt
// (one line per block: n|line|kind|expect|section|note). Exit 1 on a malformed marker.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Snippet {
  int line = 0;         // 1-based line of the opening fence
  std::string section;  // the heading above it
  std::string kind = "program";
  bool known_broken = false;
  std::string note;      // "(...)" at the end of the marker's first line
  int prelude_line = 0;  // 1-based line of the first prelude line
  std::vector<std::string> prelude;
  std::vector<std::string> code;  // the block's lines, fence excluded
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

[[noreturn]] void fail(const std::string& file, int line, const std::string& what) {
  std::cerr << file << ":" << line << ": readme_snippets: " << what << "\n";
  std::exit(1);
}

// Characters the manifest (read by a CMake script) must not carry.
std::string manifest_safe(std::string s) {
  for (char& c : s)
    if (c == ';' || c == '|' || c == '[' || c == ']' || c == '\\' || c == '"' || c == '$') c = ' ';
  return s;
}

std::vector<Snippet> parse(const std::string& file) {
  std::ifstream in(file);
  if (!in) fail(file, 0, "cannot read the file");
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);

  const std::regex marker_re(R"(^\s*<!--\s*snippet:\s*(.*)$)");
  const std::regex open_re(R"(^\s*```\s*cpp\s*$)");
  const std::regex any_fence_re(R"(^\s*```)");
  std::vector<Snippet> out;
  std::string section = "(top)";
  bool have_marker = false;
  int marker_line = 0;
  Snippet pending;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    const int n = static_cast<int>(i) + 1;
    std::smatch m;
    if (std::regex_match(l, m, marker_re)) {
      if (have_marker) fail(file, marker_line, "snippet marker not followed by a ```cpp block");
      have_marker = true;
      marker_line = n;
      pending = Snippet{};
      std::string words = m[1].str();
      bool closed = false;
      if (const auto end = words.find("-->"); end != std::string::npos) {
        closed = true;
        if (!trim(words.substr(end + 3)).empty()) fail(file, n, "text after --> on a snippet marker");
        words = words.substr(0, end);
      }
      if (const auto open = words.find('('); open != std::string::npos) {
        const auto close = words.rfind(')');
        if (close == std::string::npos || close < open || !trim(words.substr(close + 1)).empty())
          fail(file, n, "a snippet marker's note is one (...) at the end of its first line");
        pending.note = words.substr(open + 1, close - open - 1);
        words = words.substr(0, open);
      }
      std::replace(words.begin(), words.end(), ',', ' ');
      std::istringstream ws(words);
      for (std::string w; ws >> w;) {
        if (w == "program" || w == "fragment" || w == "skip")
          pending.kind = w;
        else if (w == "known-broken")
          pending.known_broken = true;
        else
          fail(file, n, "unknown snippet marker word '" + w + "' (program, fragment, skip, known-broken)");
      }
      pending.prelude_line = n + 1;
      while (!closed) {
        if (++i >= lines.size()) fail(file, marker_line, "snippet marker without -->");
        const std::string& p = lines[i];
        if (const auto end = p.find("-->"); end != std::string::npos) {
          if (!trim(p.substr(0, end)).empty()) pending.prelude.push_back(p.substr(0, end));
          closed = true;
        } else {
          pending.prelude.push_back(p);
        }
      }
      continue;
    }
    if (std::regex_search(l, any_fence_re)) {
      const bool is_cpp = std::regex_match(l, open_re);
      if (have_marker && !is_cpp) fail(file, marker_line, "snippet marker not followed by a ```cpp block");
      // Skip to the closing fence, collecting the block when it is C++.
      Snippet s = have_marker ? pending : Snippet{};
      s.line = n;
      s.section = section;
      std::size_t j = i + 1;
      for (; j < lines.size() && !std::regex_search(lines[j], any_fence_re); ++j) s.code.push_back(lines[j]);
      if (j >= lines.size()) fail(file, n, "code block without a closing ```");
      if (is_cpp) out.push_back(std::move(s));
      have_marker = false;
      i = j;
      continue;
    }
    if (have_marker && !trim(l).empty()) fail(file, marker_line, "snippet marker not followed by a ```cpp block");
    if (!l.empty() && l[0] == '#') section = trim(l.substr(l.find_first_not_of('#')));
  }
  if (have_marker) fail(file, marker_line, "snippet marker not followed by a ```cpp block");
  return out;
}

std::string line_directive(int line, const std::string& file) {
  return "#line " + std::to_string(line) + " \"" + file + "\"\n";
}

void write_snippet(const Snippet& s, int id, const std::string& readme, const std::filesystem::path& dir) {
  std::ofstream f(dir / ("snippet_" + std::to_string(id) + ".cpp"));
  f << "// Generated by readme_snippets from " << readme << ":" << s.line << " (" << s.section << "), kind " << s.kind
    << (s.known_broken ? ", known-broken" : "") << ". Do not edit.\n";
  const std::regex include_re(R"(^\s*#\s*include\b)");
  const std::regex main_re(R"(\bint\s+main\s*\()");
  if (s.kind == "fragment") {
    for (std::size_t k = 0; k < s.code.size(); ++k)
      if (std::regex_search(s.code[k], include_re))
        f << line_directive(s.line + 1 + static_cast<int>(k), readme) << s.code[k] << "\n";
  }
  if (!s.prelude.empty()) {
    f << line_directive(s.prelude_line, readme);
    for (const std::string& p : s.prelude) f << p << "\n";
  }
  bool has_main = false;
  if (s.kind == "fragment") {
    f << "void readme_snippet_" << id << "();\n";
    f << "void readme_snippet_" << id << "() {\n";
  }
  f << line_directive(s.line + 1, readme);
  for (const std::string& c : s.code) {
    const bool hoisted = s.kind == "fragment" && std::regex_search(c, include_re);
    f << (hoisted ? "" : c) << "\n";
    if (std::regex_search(c, main_re)) has_main = true;
  }
  if (s.kind == "fragment") f << "}\n";
  if (!has_main || s.kind == "fragment") f << "int main() { return 0; }\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: readme_snippets README.md OUT_DIR\n";
    return 2;
  }
  const std::string readme = std::filesystem::absolute(argv[1]).string();
  const std::filesystem::path dir = argv[2];
  std::filesystem::create_directories(dir);
  const std::vector<Snippet> snippets = parse(readme);

  std::ofstream cm(dir / "CMakeLists.txt");
  cm << "# Generated by readme_snippets from " << readme << ". Do not edit.\n"
     << "cmake_minimum_required(VERSION 3.25)\n"
     << "project(readme_snippets LANGUAGES CXX)\n"
     << "set(CMAKE_CXX_STANDARD 20)\nset(CMAKE_CXX_STANDARD_REQUIRED ON)\nset(CMAKE_CXX_EXTENSIONS OFF)\n"
     << "find_package(simhuman REQUIRED)\n"
     << "set(libs)\nforeach(lib IN LISTS SIMHUMAN_LIBRARIES)\n  list(APPEND libs simhuman::${lib})\nendforeach()\n";
  std::ofstream manifest(dir / "manifest.txt");
  int id = 0;
  for (const Snippet& s : snippets) {
    ++id;
    manifest << id << "|" << s.line << "|" << s.kind << "|" << (s.known_broken ? "known-broken" : "compiles") << "|"
             << manifest_safe(s.section) << "|" << manifest_safe(s.note) << "\n";
    if (s.kind == "skip") continue;
    write_snippet(s, id, readme, dir);
    cm << "add_executable(snippet_" << id << " snippet_" << id << ".cpp)\n"
       << "target_link_libraries(snippet_" << id << " PRIVATE ${libs})\n";
  }
  std::printf("readme_snippets: %d C++ block(s) in %s\n", id, readme.c_str());
  return 0;
}
