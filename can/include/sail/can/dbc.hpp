// The DBC database model and parser.
//
// Reads the parts of the Vector DBC format that CAN tooling meets in the wild: VERSION,
// NS_, BS_, BU_, VAL_TABLE_, BO_ (bit 31 marks extended ids), SG_ (Intel @1 and Motorola
// @0, signed/unsigned, factor/offset, min/max, unit, receivers, simple and extended
// multiplexing), BO_TX_BU_, CM_, BA_DEF_/BA_DEF_DEF_/BA_, VAL_, SIG_VALTYPE_ and
// SG_MUL_VAL_, plus opendbc's `CM_ "IMPORT other.dbc";`. Files may be UTF-8 or cp1252.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace sail::can {

enum class ByteOrder { little_endian /* Intel, @1 */, big_endian /* Motorola, @0 */ };
enum class ValueType { integer, float32, float64 };

// A place in a DBC file, for messages that point at it.
struct SourceLocation {
  std::string file;
  std::uint32_t line = 0;
  std::uint32_t column = 0;
  std::string str() const;  // "file:line:column"
};

struct Diagnostic {
  SourceLocation where;
  std::string message;
  std::string str() const { return where.str() + ": " + message; }
};

class DbcError : public std::runtime_error {
 public:
  explicit DbcError(Diagnostic d) : std::runtime_error(d.str()), diagnostic(std::move(d)) {}
  Diagnostic diagnostic;
};

using AttributeValue = std::variant<std::int64_t, double, std::string>;

struct AttributeDefinition {
  enum class Kind { integer, hex, floating, string, enumeration };
  enum class Object { network, node, message, signal, env_var };
  std::string name;
  Object object = Object::network;
  Kind kind = Kind::integer;
  double minimum = 0, maximum = 0;
  std::vector<std::string> enum_values;
  std::optional<AttributeValue> default_value;
};

// Inclusive range of multiplexer values that selects a signal (SG_MUL_VAL_ or mN).
struct MuxRange {
  std::uint64_t low = 0, high = 0;
  bool contains(std::uint64_t v) const { return v >= low && v <= high; }
};

struct Signal {
  std::string name;
  std::uint32_t start_bit = 0;  // as written in the DBC (Motorola: the MSB's sawtooth index)
  std::uint32_t length = 0;
  ByteOrder byte_order = ByteOrder::little_endian;
  bool is_signed = false;
  ValueType value_type = ValueType::integer;
  double factor = 1, offset = 0;
  double minimum = 0, maximum = 0;
  std::string unit;
  std::vector<std::string> receivers;
  std::string comment;
  std::map<std::int64_t, std::string> choices;  // VAL_
  std::map<std::string, AttributeValue> attributes;

  bool is_multiplexer = false;        // M (or mNM for extended multiplexing)
  std::string multiplexer_signal;     // the switch that selects this signal; empty: always present
  std::vector<MuxRange> mux_ranges;   // values of that switch that select it

  SourceLocation where;

  bool is_float() const { return value_type != ValueType::integer; }
  // The choice label for a raw value, or nullptr.
  const std::string* choice(std::int64_t raw) const;
};

struct Message {
  std::uint32_t id = 0;         // without the extended-id bit
  bool extended = false;
  std::string name;
  std::uint32_t length = 0;     // bytes
  std::string sender;
  std::vector<std::string> extra_senders;  // BO_TX_BU_
  std::vector<Signal> signals;
  std::string comment;
  std::map<std::string, AttributeValue> attributes;
  std::optional<double> cycle_time_s;  // GenMsgCycleTime (ms in the file), > 0 only
  bool fd = false;                     // VFrameFormat says CAN FD, or length > 8
  SourceLocation where;

  const Signal* find_signal(std::string_view name) const;
  std::uint32_t dbc_id() const { return extended ? (id | 0x80000000u) : id; }
};

struct Database {
  std::string version;
  std::vector<std::string> nodes;
  std::map<std::string, std::string> node_comments;
  std::vector<Message> messages;
  std::map<std::string, std::map<std::int64_t, std::string>> value_tables;
  std::map<std::string, AttributeDefinition> attribute_definitions;
  std::map<std::string, AttributeValue> attributes;  // network-level BA_
  std::string comment;                               // network-level CM_
  std::vector<std::string> files;                    // the file and every file it imported
  std::vector<Diagnostic> warnings;                  // what lenient parsing skipped

  const Message* find(std::uint32_t id, bool extended) const;
  const Message* find(std::string_view name) const;
};

struct DbcParseOptions {
  // Strict: whatever lenient mode skips with a warning (unknown keywords, a signal that
  // does not fit its message, references to unknown messages/signals, duplicates) is an error.
  bool strict = false;
  // Resolve opendbc's `CM_ "IMPORT file.dbc";` relative to the including file.
  bool resolve_imports = true;
  std::function<void(const Diagnostic&)> on_warning;
  // Called per standard statement the database does not model (EV_, SIG_GROUP_,
  // SGTYPE_, BA_DEF_REL_, ...: read past in both modes), with its keyword.
  std::function<void(const Diagnostic&, std::string_view keyword)> on_skipped;
};

// Parses a DBC file; throws DbcError naming file:line:column and what was expected, or
// std::runtime_error when the file cannot be read.
Database parse_dbc_file(const std::string& path, const DbcParseOptions& options = {});
// Parses DBC text; `source_name` is used in messages and to resolve imports.
Database parse_dbc_text(std::string_view text, const std::string& source_name,
                        const DbcParseOptions& options = {});

// Several databases as one (sail-can --dbc A --dbc B): the messages of each, in order, and
// their nodes, tables, attribute definitions and files. Throws DbcError at the later
// definition when two define the same id or the same message name, naming both
// ("id 0x343 is defined twice: ACC_CONTROL (id 0x343) here and X (id 0x343) at B:12:1").
// Network-level attributes and tables of the same name: the first database's are kept.
Database combine_databases(std::vector<Database> parts);

// Decodes cp1252 to UTF-8 unless the bytes are already valid UTF-8.
std::string to_utf8(std::string_view bytes);

}  // namespace sail::can
