// Internal to simhuman::io: the generic VRML97 syntax tree. The parser does not
// know node field types; it keeps each field value as a list of number tokens,
// strings, booleans or nodes, and the reader converts them with the type each
// field needs (so a float field is converted straight from its text to float).
#pragma once
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "io/text_scanner.hpp"

namespace simhuman::io::vrml_detail {

struct Node;
using NodePtr = std::shared_ptr<const Node>;

/// Location of one number token in the text.
struct NumberToken {
  std::uint32_t offset = 0;
  std::uint32_t length = 0;
};

struct FieldValue {
  enum class Kind { empty, numbers, strings, boolean, nodes };
  Kind kind = Kind::empty;
  std::size_t offset = 0;  ///< where the value starts
  std::vector<NumberToken> numbers;
  std::vector<std::string> strings;
  bool boolean = false;
  std::vector<NodePtr> nodes;  ///< NULL is a nullptr entry
};

struct Field {
  std::string name;
  std::size_t offset = 0;  ///< where the field name starts
  FieldValue value;
};

struct Node {
  std::string type;
  std::string def_name;    ///< empty when not DEF'd
  std::size_t offset = 0;  ///< where the node (its DEF, or its type name) starts
  std::vector<Field> fields;
  /// The field as written in this node (the last one if repeated), or nullptr.
  const Field* find(std::string_view name) const noexcept;
};

struct ProtoDecl {
  std::string name;
  bool external = false;
  std::size_t offset = 0;
  std::vector<Field> defaults;  ///< interface fields with their default values
  const Field* find(std::string_view name) const noexcept;
};

struct Document {
  std::vector<NodePtr> roots;
  std::map<std::string, ProtoDecl, std::less<>> protos;
};

/// Largest nesting of nodes and brackets the parser accepts.
inline constexpr int max_nesting = 256;

/// Parses the text after checking the "#VRML V2.0 utf8" header. Throws ParseError.
Document parse_document(TextScanner& scanner);

}  // namespace simhuman::io::vrml_detail
