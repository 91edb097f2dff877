// VRML97 syntax: statements, nodes, field values, PROTO/EXTERNPROTO interfaces,
// ROUTEs. Produces the generic tree of vrml_ast.hpp; the meaning of nodes is
// applied by vrml_reader.cpp.
#include <cstdint>
#include <limits>
#include <utility>

#include "io/vrml_ast.hpp"

namespace simhuman::io::vrml_detail {

const Field* Node::find(std::string_view name) const noexcept {
  for (auto it = fields.rbegin(); it != fields.rend(); ++it)
    if (it->name == name) return &*it;
  return nullptr;
}

const Field* ProtoDecl::find(std::string_view name) const noexcept {
  for (auto it = defaults.rbegin(); it != defaults.rend(); ++it)
    if (it->name == name) return &*it;
  return nullptr;
}

namespace {

bool is_punct(std::string_view t) noexcept { return t == "{" || t == "}" || t == "[" || t == "]"; }
bool is_string(std::string_view t) noexcept { return !t.empty() && t[0] == '"'; }
bool is_word(std::string_view t) noexcept { return !t.empty() && !is_punct(t) && !is_string(t); }
bool is_bool(std::string_view t) noexcept { return t == "TRUE" || t == "FALSE"; }

class Parser {
 public:
  explicit Parser(TextScanner& sc) : sc_(sc) {}

  Document run() {
    if (sc_.text().size() >= std::numeric_limits<std::uint32_t>::max())
      sc_.fail(0, "input too large: expected less than 4 GiB of VRML text");
    check_header();
    for (;;) {
      Token t = sc_.next();
      if (t.empty()) break;
      if (statement_keyword(t)) continue;
      if (!is_word(t.text)) sc_.fail_expected(t, "a node, PROTO, EXTERNPROTO or ROUTE statement");
      NodePtr n = parse_node(t, "the top level");
      if (n) doc_.roots.push_back(std::move(n));
    }
    return std::move(doc_);
  }

 private:
  void check_header() {
    std::string_view rest = sc_.text().substr(sc_.offset());
    std::size_t at = sc_.offset();
    if (rest.size() >= 2 && static_cast<unsigned char>(rest[0]) == 0x1f && static_cast<unsigned char>(rest[1]) == 0x8b)
      sc_.fail(at, "expected the header '#VRML V2.0 utf8', found gzip-compressed data (gunzip the file first)");
    constexpr std::string_view header = "#VRML V2.0 utf8";
    if (rest.substr(0, header.size()) == header) return;
    std::size_t eol = rest.find('\n');
    Token first{rest.substr(0, eol == std::string_view::npos ? rest.size() : eol), at};
    while (!first.text.empty() && (first.text.back() == '\r' || first.text.back() == ' ')) first.text.remove_suffix(1);
    if (rest.substr(0, 10) == "#VRML V1.0")
      sc_.fail(at, "expected the header '#VRML V2.0 utf8' (VRML97), found " + sc_.describe(first) +
                       " (VRML 1.0 is not supported)");
    sc_.fail_expected(first, "the header '#VRML V2.0 utf8' on the first line");
  }

  void enter(std::size_t offset) {
    if (++depth_ > max_nesting)
      sc_.fail(offset, "expected at most " + std::to_string(max_nesting) +
                           " levels of nested nodes and lists, found deeper nesting");
  }
  void leave() { --depth_; }

  Token expect_word(std::string_view what) {
    Token t = sc_.next();
    if (!is_word(t.text)) sc_.fail_expected(t, what);
    return t;
  }

  void expect_punct(std::string_view p, std::string_view what) {
    Token t = sc_.next();
    if (t.text != p) sc_.fail_expected(t, what);
  }

  // PROTO, EXTERNPROTO, ROUTE. Returns false for anything else.
  bool statement_keyword(const Token& t) {
    if (t.text == "PROTO") {
      parse_proto(false);
      return true;
    }
    if (t.text == "EXTERNPROTO") {
      parse_proto(true);
      return true;
    }
    if (t.text == "ROUTE") {
      expect_word("a 'node.event' name after ROUTE");
      Token to = sc_.next();
      if (to.text != "TO") sc_.fail_expected(to, "'TO' in ROUTE statement");
      expect_word("a 'node.event' name after TO");
      return true;
    }
    return false;
  }

  void parse_proto(bool external) {
    const char* kw = external ? "EXTERNPROTO" : "PROTO";
    Token name = expect_word(std::string("a name after ") + kw);
    ProtoDecl decl;
    decl.name = std::string(name.text);
    decl.external = external;
    decl.offset = name.offset;
    expect_punct("[", std::string("'[' to start the interface of ") + kw + " '" + decl.name + "'");
    enter(name.offset);
    for (;;) {
      Token t = sc_.next();
      if (t.text == "]") break;
      bool with_value = t.text == "field" || t.text == "exposedField" || t.text == "initializeOnly" ||
                        t.text == "inputOutput";
      bool event = t.text == "eventIn" || t.text == "eventOut" || t.text == "inputOnly" || t.text == "outputOnly";
      if (!with_value && !event)
        sc_.fail_expected(t, "field, exposedField, eventIn, eventOut or ']' in the interface of " + std::string(kw) +
                                 " '" + decl.name + "'");
      expect_word("a field type (e.g. SFVec3f)");
      Token fname = expect_word("a field name");
      if (with_value && !external) {
        Field f;
        f.name = std::string(fname.text);
        f.offset = fname.offset;
        f.value = parse_value(fname.text);
        decl.defaults.push_back(std::move(f));
      }
    }
    leave();
    if (external) {
      parse_value("url");  // the URL list; not followed
    } else {
      Token open = sc_.next();
      if (open.text != "{") sc_.fail_expected(open, "'{' to start the body of PROTO '" + decl.name + "'");
      // The body is skipped: instances are interpreted by type name.
      long long level = 1;
      while (level > 0) {
        Token t = sc_.next();
        if (t.empty())
          sc_.fail_expected(t, "'}' to close the body of PROTO '" + decl.name + "' opened at line " +
                                   std::to_string(sc_.pos_at(open.offset).line));
        if (t.text == "{")
          ++level;
        else if (t.text == "}")
          --level;
      }
    }
    doc_.protos[decl.name] = std::move(decl);
  }

  // t is DEF, USE, NULL or a node type name.
  NodePtr parse_node(const Token& t, std::string_view where) {
    if (t.text == "NULL") return nullptr;
    if (t.text == "USE") {
      Token name = expect_word("a name after USE");
      auto it = defs_.find(name.text);
      if (it == defs_.end())
        sc_.fail(name.offset,
                 "expected a name defined earlier with DEF after USE, found undefined name " + sc_.describe(name));
      return it->second;
    }
    std::string def_name;
    std::size_t start = t.offset;
    Token type = t;
    if (t.text == "DEF") {
      Token name = expect_word("a name after DEF");
      def_name = std::string(name.text);
      type = sc_.next();
    }
    if (!is_word(type.text) || looks_numeric(type.text) || is_bool(type.text))
      sc_.fail_expected(type, "a node type name in " + std::string(where));
    auto node = std::make_shared<Node>();
    node->type = std::string(type.text);
    node->def_name = def_name;
    node->offset = start;
    Token open = sc_.next();
    if (open.text != "{") sc_.fail_expected(open, "'{' after node type '" + node->type + "'");
    enter(open.offset);
    parse_body(*node, open.offset);
    leave();
    NodePtr done = node;
    if (!def_name.empty()) defs_[def_name] = done;
    return done;
  }

  void parse_body(Node& node, std::size_t open_offset) {
    for (;;) {
      Token t = sc_.next();
      if (t.text == "}") return;
      if (t.empty())
        sc_.fail_expected(t, "'}' to close the " + node.type + " node opened at line " +
                                 std::to_string(sc_.pos_at(open_offset).line));
      if (statement_keyword(t)) continue;
      bool with_value = t.text == "field" || t.text == "exposedField" || t.text == "initializeOnly" ||
                        t.text == "inputOutput";
      bool event = t.text == "eventIn" || t.text == "eventOut" || t.text == "inputOnly" || t.text == "outputOnly";
      if (with_value || event) {  // Script interface declaration
        expect_word("a field type (e.g. SFVec3f)");
        Token fname = expect_word("a field name");
        if (with_value) {
          Field f;
          f.name = std::string(fname.text);
          f.offset = fname.offset;
          f.value = parse_value(fname.text);
          node.fields.push_back(std::move(f));
        } else if (sc_.peek().text == "IS") {
          sc_.next();
          expect_word("a PROTO field name after IS");
        }
        continue;
      }
      if (!is_word(t.text) || looks_numeric(t.text))
        sc_.fail_expected(t, "a field name or '}' in the " + node.type + " node");
      Field f;
      f.name = std::string(t.text);
      f.offset = t.offset;
      f.value = parse_value(t.text);
      node.fields.push_back(std::move(f));
    }
  }

  [[noreturn]] void fail_non_finite(const Token& t, std::string_view field) {
    sc_.fail(t.offset, "expected a finite number in field '" + std::string(field) + "', found " + sc_.describe(t) +
                           " (NaN and infinity are not allowed)");
  }

  NumberToken number_token(const Token& t) {
    return NumberToken{static_cast<std::uint32_t>(t.offset), static_cast<std::uint32_t>(t.text.size())};
  }

  FieldValue parse_value(std::string_view field) {
    FieldValue v;
    Token t = sc_.peek();
    v.offset = t.offset;
    std::string what = "a value for field '" + std::string(field) + "'";
    if (t.empty() || t.text == "]" || t.text == "{" || t.text == "}") sc_.fail_expected(t, what);
    if (t.text == "[") {
      sc_.next();
      enter(t.offset);
      parse_list(v, field, t.offset);
      leave();
      return v;
    }
    if (looks_numeric(t.text)) {
      v.kind = FieldValue::Kind::numbers;
      while (looks_numeric(sc_.peek().text)) v.numbers.push_back(number_token(sc_.next()));
      Token after = sc_.peek();
      if (is_non_finite_word(after.text)) fail_non_finite(after, field);
      return v;
    }
    sc_.next();
    if (is_string(t.text)) {
      v.kind = FieldValue::Kind::strings;
      v.strings.push_back(TextScanner::unquote(t.text));
      return v;
    }
    if (is_bool(t.text)) {
      v.kind = FieldValue::Kind::boolean;
      v.boolean = t.text == "TRUE";
      return v;
    }
    if (t.text == "IS") {  // only meaningful inside PROTO bodies, which are skipped
      expect_word("a PROTO field name after IS");
      return v;
    }
    if (is_non_finite_word(t.text)) fail_non_finite(t, field);
    v.kind = FieldValue::Kind::nodes;
    v.nodes.push_back(parse_node(t, "field '" + std::string(field) + "'"));
    return v;
  }

  void parse_list(FieldValue& v, std::string_view field, std::size_t open_offset) {
    auto close_msg = [&] {
      return "']' to close the list of field '" + std::string(field) + "' opened at line " +
             std::to_string(sc_.pos_at(open_offset).line);
    };
    Token first = sc_.peek();
    if (first.text == "]") {
      sc_.next();
      return;
    }
    if (first.empty()) sc_.fail_expected(first, close_msg());
    if (looks_numeric(first.text) || is_non_finite_word(first.text)) {
      v.kind = FieldValue::Kind::numbers;
      for (;;) {
        Token t = sc_.next();
        if (t.text == "]") return;
        if (t.empty()) sc_.fail_expected(t, close_msg());
        if (is_non_finite_word(t.text)) fail_non_finite(t, field);
        if (!looks_numeric(t.text)) sc_.fail_expected(t, "a number or ']' in field '" + std::string(field) + "'");
        v.numbers.push_back(number_token(t));
      }
    }
    if (is_string(first.text)) {
      v.kind = FieldValue::Kind::strings;
      for (;;) {
        Token t = sc_.next();
        if (t.text == "]") return;
        if (t.empty()) sc_.fail_expected(t, close_msg());
        if (!is_string(t.text)) sc_.fail_expected(t, "a string or ']' in field '" + std::string(field) + "'");
        v.strings.push_back(TextScanner::unquote(t.text));
      }
    }
    if (is_bool(first.text)) {
      v.kind = FieldValue::Kind::boolean;
      v.boolean = first.text == "TRUE";
      for (;;) {
        Token t = sc_.next();
        if (t.text == "]") return;
        if (t.empty()) sc_.fail_expected(t, close_msg());
        if (!is_bool(t.text)) sc_.fail_expected(t, "TRUE, FALSE or ']' in field '" + std::string(field) + "'");
      }
    }
    v.kind = FieldValue::Kind::nodes;
    for (;;) {
      Token t = sc_.next();
      if (t.text == "]") return;
      if (t.empty()) sc_.fail_expected(t, close_msg());
      if (!is_word(t.text) || looks_numeric(t.text))
        sc_.fail_expected(t, "a node or ']' in field '" + std::string(field) + "'");
      v.nodes.push_back(parse_node(t, "field '" + std::string(field) + "'"));
    }
  }

  TextScanner& sc_;
  Document doc_;
  std::map<std::string, NodePtr, std::less<>> defs_;
  int depth_ = 0;
};

}  // namespace

Document parse_document(TextScanner& scanner) { return Parser(scanner).run(); }

}  // namespace simhuman::io::vrml_detail
