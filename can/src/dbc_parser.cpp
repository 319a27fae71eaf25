// A hand-written recursive-descent DBC reader. It works on the raw text with a cursor
// that tracks line and column, so every error can say exactly where it happened.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "sail/can/dbc.hpp"
#include "sail/text/file.hpp"

namespace sail::can {

std::string SourceLocation::str() const {
  return file + ":" + std::to_string(line) + ":" + std::to_string(column);
}

const std::string* Signal::choice(std::int64_t raw) const {
  auto it = choices.find(raw);
  return it == choices.end() ? nullptr : &it->second;
}

const Signal* Message::find_signal(std::string_view n) const {
  for (const auto& s : signals)
    if (s.name == n) return &s;
  return nullptr;
}

const Message* Database::find(std::uint32_t id, bool extended) const {
  for (const auto& m : messages)
    if (m.id == id && m.extended == extended) return &m;
  return nullptr;
}

const Message* Database::find(std::string_view n) const {
  for (const auto& m : messages)
    if (m.name == n) return &m;
  return nullptr;
}

namespace {

bool valid_utf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    auto c = static_cast<unsigned char>(s[i]);
    std::size_t n;
    if (c < 0x80) n = 0;
    else if ((c >> 5) == 6) n = 1;
    else if ((c >> 4) == 14) n = 2;
    else if ((c >> 3) == 30) n = 3;
    else return false;
    if (i + n >= s.size() && n > 0) return false;
    for (std::size_t k = 1; k <= n; ++k)
      if ((static_cast<unsigned char>(s[i + k]) >> 6) != 2) return false;
    i += n + 1;
  }
  return true;
}

// cp1252 bytes 0x80-0x9F map to these code points (0 = undefined, kept as U+FFFD).
constexpr char32_t kCp1252High[32] = {
    0x20AC, 0, 0x201A, 0x0192, 0x201E, 0x2026, 0x2020, 0x2021, 0x02C6, 0x2030, 0x0160,
    0x2039, 0x0152, 0,      0x017D, 0,      0,      0x2018, 0x2019, 0x201C, 0x201D, 0x2022,
    0x2013, 0x2014, 0x02DC, 0x2122, 0x0161, 0x203A, 0x0153, 0,      0x017E, 0x0178};

void append_utf8(std::string& out, char32_t cp) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

}  // namespace

std::string to_utf8(std::string_view bytes) {
  if (valid_utf8(bytes)) return std::string(bytes);
  std::string out;
  out.reserve(bytes.size() + bytes.size() / 8);
  for (char ch : bytes) {
    auto c = static_cast<unsigned char>(ch);
    if (c < 0x80) {
      out += ch;
    } else if (c < 0xA0) {
      char32_t cp = kCp1252High[c - 0x80];
      append_utf8(out, cp ? cp : 0xFFFD);
    } else {
      append_utf8(out, c);
    }
  }
  return out;
}

namespace {

const std::set<std::string_view> kSkippedKeywords = {
    "EV_",          "ENVVAR_DATA_", "SGTYPE_",        "SGTYPE_VAL_", "BA_DEF_SGTYPE_",
    "BA_SGTYPE_",   "SIG_TYPE_REF_", "SIG_GROUP_",    "SIGTYPE_VALTYPE_", "BA_DEF_REL_",
    "BA_REL_",      "BA_DEF_DEF_REL_", "BU_SG_REL_",  "BU_EV_REL_", "BU_BO_REL_",
    "CAT_DEF_",     "CAT_",         "FILTER",         "NS_DESC_",   "EV_DATA_",
    "ENVVAR_DATA_", "SIG_GROUP_"};

// The names of a list kept as a vector (BU_'s nodes), hashed for the duplicate check: open
// addressing over indices into the vector, so one probe is one flat slot and a long list
// does not pay a node-based table's allocation and cache miss per name.
class NameSet {
 public:
  // True when `name` is new; it is then recorded as names[index] (the caller appends it).
  bool insert(const std::vector<std::string>& names, std::string_view name, std::size_t index) {
    if ((count_ + 1) * 2 > slots_.size()) grow();
    const std::uint64_t tag = std::hash<std::string_view>{}(name) >> 32;
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t i = tag & mask;; i = (i + 1) & mask) {
      const std::uint64_t e = slots_[i];
      if (e == 0) {
        slots_[i] = tag << 32 | (static_cast<std::uint64_t>(index) + 1);
        ++count_;
        return true;
      }
      if ((e >> 32) == tag && names[(e & 0xFFFFFFFFu) - 1] == name) return false;
    }
  }

 private:
  void grow() {
    std::vector<std::uint64_t> old(std::max<std::size_t>(64, slots_.size() * 2), 0);
    old.swap(slots_);
    const std::size_t mask = slots_.size() - 1;
    for (std::uint64_t e : old) {
      if (e == 0) continue;
      std::size_t i = (e >> 32) & mask;
      while (slots_[i] != 0) i = (i + 1) & mask;
      slots_[i] = e;
    }
  }
  std::vector<std::uint64_t> slots_;  // 0: empty; else the hash's high 32 bits << 32 | index + 1
  std::size_t count_ = 0;
};

// What the parser of a file and the parsers of the files it imports share. Every lookup
// is hashed, so a file's size, not its longest list squared, bounds the parse.
struct ParseState {
  std::unordered_map<std::uint64_t, std::size_t> messages;  // message key -> index in Database::messages
  // message key -> signal name -> index in Message::signals, for messages of many signals
  // (Parser::signal_index keeps it up to date; a few signals are searched in place).
  std::unordered_map<std::uint64_t, std::unordered_map<std::string, std::size_t>> signals;
  NameSet nodes;  // over Database::nodes
  // The SG_MUL_VAL_ that last gave a signal its switch, and when (statement order).
  struct MuxSource {
    SourceLocation where;
    std::uint64_t order = 0;
  };
  std::map<std::pair<std::uint64_t, std::string>, MuxSource> mux_sources;
  std::uint64_t mux_statements = 0;
  // Messages holding signals that share a name (under different multiplexer values).
  std::unordered_set<std::uint64_t> twins;
};

class Parser {
 public:
  Parser(std::string_view text, std::string file, const DbcParseOptions& opts, Database& db,
         std::vector<std::string>& import_stack, ParseState& state)
      : text_(text), file_(std::move(file)), opts_(opts), db_(db), import_stack_(import_stack), st_(state) {}

  void run() {
    // A UTF-8 byte order mark is not part of the first keyword.
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3, col_ = 1;
    while (true) {
      skip_ws();
      if (at_end()) break;
      auto start = here();
      std::string kw = identifier("a DBC keyword (VERSION, NS_, BS_, BU_, BO_, SG_, CM_, BA_DEF_, BA_, VAL_, ...)");
      statement(kw, start);
    }
    finish();
  }

 private:
  // ---- cursor -------------------------------------------------------------------
  bool at_end() const { return pos_ >= text_.size(); }
  char peek(std::size_t ahead = 0) const { return pos_ + ahead < text_.size() ? text_[pos_ + ahead] : '\0'; }
  void advance() {
    if (text_[pos_] == '\n') {
      ++line_;
      col_ = 1;
    } else {
      ++col_;
    }
    ++pos_;
  }
  SourceLocation here() const { return {file_, line_, col_}; }
  // A place as two numbers, made a SourceLocation (which copies the file name) only for a message.
  struct Pos {
    std::uint32_t line, column;
  };
  Pos pos() const { return {line_, col_}; }
  SourceLocation at(Pos p) const { return {file_, p.line, p.column}; }
  // Where the next token starts.
  SourceLocation next_token() {
    skip_ws();
    return here();
  }

  [[noreturn]] void fail(const std::string& what, SourceLocation where) { throw DbcError({std::move(where), what}); }
  [[noreturn]] void fail(const std::string& what) { fail(what, here()); }

  std::string found() const {
    if (at_end()) return "end of file";
    char c = peek();
    if (c == '\n' || c == '\r') return "end of line";
    std::size_t n = 0;
    while (pos_ + n < text_.size() && n < 20 && !std::isspace(static_cast<unsigned char>(text_[pos_ + n]))) ++n;
    return "'" + std::string(text_.substr(pos_, n ? n : 1)) + "'";
  }
  [[noreturn]] void expected(const std::string& what) { fail("expected " + what + ", found " + found()); }

  void warn(const std::string& what, SourceLocation where) {
    if (opts_.strict) fail(what + " (strict mode)", where);
    Diagnostic d{std::move(where), what};
    if (opts_.on_warning) opts_.on_warning(d);
    db_.warnings.push_back(std::move(d));
  }

  void skip_ws() {
    while (!at_end()) {
      char c = peek();
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v') {
        advance();
      } else if (c == '/' && peek(1) == '/') {  // comment lines appear in hand-written files
        while (!at_end() && peek() != '\n') advance();
      } else {
        break;
      }
    }
  }
  // Skips blanks but not line ends: for statements whose extent is one line.
  void skip_blanks() {
    while (!at_end() && (peek() == ' ' || peek() == '\t' || peek() == '\r')) advance();
  }
  bool at_line_end() {
    skip_blanks();
    return at_end() || peek() == '\n';
  }

  static bool ident_start(char c) { return std::isalpha(static_cast<unsigned char>(c)) || c == '_'; }
  static bool ident_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

  std::string identifier(const std::string& what) {
    skip_ws();
    if (!ident_start(peek())) expected(what);
    std::size_t b = pos_;
    while (!at_end() && ident_char(peek())) advance();
    return std::string(text_.substr(b, pos_ - b));
  }
  bool peek_identifier() {
    skip_ws();
    return ident_start(peek());
  }

  void expect(char c, const std::string& what) {
    skip_ws();
    if (peek() != c) expected("'" + std::string(1, c) + "' " + what);
    advance();
  }
  bool accept(char c) {
    skip_ws();
    if (peek() != c) return false;
    advance();
    return true;
  }

  std::string_view number_text(const std::string& what) {
    skip_ws();
    std::size_t b = pos_;
    if (peek() == '-' || peek() == '+') advance();
    bool digits = false;
    if (peek() == '0' && (peek(1) == 'x' || peek(1) == 'X')) {
      advance();
      advance();
      while (std::isxdigit(static_cast<unsigned char>(peek()))) advance(), digits = true;
      if (!digits) expected(what);
      return text_.substr(b, pos_ - b);
    }
    while (std::isdigit(static_cast<unsigned char>(peek()))) advance(), digits = true;
    if (peek() == '.') {
      advance();
      while (std::isdigit(static_cast<unsigned char>(peek()))) advance(), digits = true;
    }
    if (digits && (peek() == 'e' || peek() == 'E') &&
        (std::isdigit(static_cast<unsigned char>(peek(1))) ||
         ((peek(1) == '-' || peek(1) == '+') && std::isdigit(static_cast<unsigned char>(peek(2)))))) {
      advance();
      if (peek() == '-' || peek() == '+') advance();
      while (std::isdigit(static_cast<unsigned char>(peek()))) advance();
    }
    if (!digits) {
      pos_ = b;  // report at the start of what was found
      expected(what);
    }
    return text_.substr(b, pos_ - b);
  }

  // A token as error messages show it: a huge token is cut short.
  static std::string shown(std::string_view t) {
    if (t.size() <= 40) return std::string(t);
    return std::string(t.substr(0, 32)) + "... (" + std::to_string(t.size()) + " characters)";
  }
  static bool is_hex(std::string_view t) {
    if (!t.empty() && (t[0] == '-' || t[0] == '+')) t.remove_prefix(1);
    return t.size() > 2 && t[0] == '0' && (t[1] == 'x' || t[1] == 'X');
  }

  static constexpr const char* kInt64Range = "-9223372036854775808..9223372036854775807";
  static constexpr const char* kUint64Range = "0..18446744073709551615";

  [[noreturn]] void out_of_range(const std::string& what, std::string_view t, const std::string& range,
                                 Pos where) {
    fail("expected " + what + ", found '" + shown(t) + "' (out of range " + range + ")", at(where));
  }

  // An integer as number_text() lexed it: sign and magnitude. Decimal or 0x-hex digits,
  // or an exact integral real such as 1.0 (some files write integers so).
  enum class IntStatus { ok, not_integer, out_of_range };
  static IntStatus integer_value(std::string_view t, bool& neg, std::uint64_t& mag) {
    std::string_view s = t;
    neg = false;
    if (!s.empty() && (s[0] == '-' || s[0] == '+')) neg = s[0] == '-', s.remove_prefix(1);
    int base = 10;
    if (is_hex(s)) base = 16, s.remove_prefix(2);
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), mag, base);
    if (p == s.data() + s.size() && !s.empty()) {
      if (ec == std::errc()) return IntStatus::ok;
      if (ec == std::errc::result_out_of_range) return IntStatus::out_of_range;
    }
    if (base == 16) return IntStatus::not_integer;
    std::string full(t);
    char* end = nullptr;
    double d = std::strtod(full.c_str(), &end);
    if (end != full.c_str() + full.size() || !std::isfinite(d) || d != std::floor(d)) {
      // 1e999 is integral but overflows a double: out of range, not malformed.
      if (end == full.c_str() + full.size() && std::isinf(d)) return IntStatus::out_of_range;
      return IntStatus::not_integer;
    }
    neg = d < 0;
    double a = std::fabs(d);
    if (a >= 0x1p64) return IntStatus::out_of_range;
    mag = static_cast<std::uint64_t>(a);
    return IntStatus::ok;
  }

  double real_value(std::string_view t, const std::string& what, Pos where) {
    if (is_hex(t)) {
      bool neg = false;
      std::uint64_t mag = 0;
      auto st = integer_value(t, neg, mag);
      if (st == IntStatus::out_of_range) out_of_range(what, t, "-0xFFFFFFFFFFFFFFFF..0xFFFFFFFFFFFFFFFF", where);
      if (st != IntStatus::ok) fail("expected " + what + ", found '" + shown(t) + "'", at(where));
      return neg ? -static_cast<double>(mag) : static_cast<double>(mag);
    }
    std::string s(t);
    char* end = nullptr;
    double v = std::strtod(s.c_str(), &end);
    if (end != s.c_str() + s.size()) fail("expected " + what + ", found '" + shown(t) + "'", at(where));
    if (std::isinf(v)) out_of_range(what, t, "-1.8e308..1.8e308", where);
    return v;
  }

  double real(const std::string& what) {
    skip_ws();
    const Pos where = pos();
    return real_value(number_text(what), what, where);
  }

  std::int64_t integer_from(std::string_view t, const std::string& what, Pos where) {
    bool neg = false;
    std::uint64_t u = 0;
    auto st = integer_value(t, neg, u);
    if (st == IntStatus::not_integer) fail("expected " + what + ", found '" + shown(t) + "'", at(where));
    constexpr std::uint64_t kMaxPos = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
    if (st == IntStatus::out_of_range || u > kMaxPos + (neg ? 1 : 0)) out_of_range(what, t, kInt64Range, where);
    if (!neg) return static_cast<std::int64_t>(u);
    return u == kMaxPos + 1 ? std::numeric_limits<std::int64_t>::min() : -static_cast<std::int64_t>(u);
  }

  std::int64_t integer(const std::string& what) {
    skip_ws();
    const Pos where = pos();
    return integer_from(number_text(what), what, where);
  }

  std::uint64_t unsigned_integer(const std::string& what) {
    skip_ws();
    const Pos where = pos();
    auto t = number_text(what);
    bool neg = false;
    std::uint64_t u = 0;
    auto st = integer_value(t, neg, u);
    if (st == IntStatus::not_integer) fail("expected " + what + ", found '" + shown(t) + "'", at(where));
    if (st == IntStatus::out_of_range) out_of_range(what, t, kUint64Range, where);
    if (neg && u != 0) fail("expected " + what + " (not negative), found " + shown(t), at(where));
    return u;
  }

  // Unsigned decimal digits at the cursor (a multiplexer value in mN or SG_MUL_VAL_'s
  // LOW-HIGH, where '-' is a separator): false when there are none; out of range is an error.
  bool mux_digits(std::uint64_t& v, const std::string& what) {
    const Pos where = pos();
    std::size_t b = pos_;
    while (std::isdigit(static_cast<unsigned char>(peek()))) advance();
    if (pos_ == b) return false;
    std::string_view t = text_.substr(b, pos_ - b);
    auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || p != t.data() + t.size()) out_of_range(what, t, kUint64Range, where);
    return true;
  }

  std::string quoted(const std::string& what) {
    skip_ws();
    if (peek() != '"') expected(what + " (a quoted string)");
    auto start = here();
    advance();
    std::string out;
    while (true) {
      if (at_end()) fail("unterminated string (opened here)", start);
      char c = peek();
      if (c == '\\' && (peek(1) == '"' || peek(1) == '\\')) {
        advance();
        out += peek();
        advance();
        continue;
      }
      if (c == '"') {
        advance();
        break;
      }
      out += c;
      advance();
    }
    return to_utf8(out);
  }

  // Skips to the end of a ';'-terminated statement, honouring strings.
  void skip_statement() {
    while (!at_end()) {
      char c = peek();
      if (c == '"') {
        quoted("a string");
        continue;
      }
      advance();
      if (c == ';') return;
    }
  }
  // In a ';'-terminated list: skips separating commas; true (and ';' consumed) at its end.
  bool list_end() {
    skip_ws();
    while (peek() == ',') advance(), skip_ws();
    if (peek() != ';') return false;
    advance();
    return true;
  }
  void skip_line() {
    while (!at_end() && peek() != '\n') advance();
  }
  void end_statement(const std::string& what) {
    skip_ws();
    if (peek() == ';') return advance();
    // Real files (strym's, opendbc's radar DBC) forget the ';' before the next keyword
    // or the end of the file; anything else is a real syntax error.
    if (at_end() || (ident_start(peek()) && col_ == 1)) {
      warn("missing ';' ending the " + what + " statement", here());
      return;
    }
    expected("';' ending the " + what + " statement");
  }

  // ---- statements -------------------------------------------------------------------
  void statement(const std::string& kw, const SourceLocation& start) {
    if (kw == "VERSION") {
      db_.version = quoted("the version string after VERSION");
    } else if (kw == "NS_") {
      ns_section();
    } else if (kw == "BS_") {
      expect(':', "after BS_");
      skip_line();  // baud rate and BTR registers: obsolete, never used by tools
    } else if (kw == "BU_") {
      expect(':', "after BU_");
      while (!at_line_end()) {
        std::uint32_t line = line_, col = col_;
        std::string n = identifier("a node name in BU_");
        if (db_.nodes.size() >= 0xFFFFFFFFu) fail("more than 4294967294 nodes in BU_", SourceLocation{file_, line, col});
        if (st_.nodes.insert(db_.nodes, n, db_.nodes.size())) db_.nodes.push_back(std::move(n));
        else warn("duplicate node " + n + " in BU_; listed once", SourceLocation{file_, line, col});
      }
    } else if (kw == "VAL_TABLE_") {
      std::string name = identifier("a value table name after VAL_TABLE_");
      db_.value_tables[name] = choices("VAL_TABLE_");
    } else if (kw == "BO_") {
      message(start);
    } else if (kw == "SG_") {
      if (current_ == nullptr) fail("SG_ outside a message: expected a BO_ line before it", start);
      signal(start);
      return;  // keep current_ for the next SG_
    } else if (kw == "BO_TX_BU_") {
      tx_bu(start);
    } else if (kw == "CM_") {
      comment(start);
    } else if (kw == "BA_DEF_") {
      attribute_definition();
    } else if (kw == "BA_DEF_DEF_") {
      attribute_default(start);
    } else if (kw == "BA_") {
      attribute(start);
    } else if (kw == "VAL_") {
      value_descriptions(start);
    } else if (kw == "SIG_VALTYPE_") {
      signal_value_type(start);
    } else if (kw == "SG_MUL_VAL_") {
      mux_values(start);
    } else if (kStatementsWithSemicolon(kw)) {
      // Standard statements the database does not model: read past, named (not a warning:
      // the file is well-formed, so --strict reads past them too).
      if (opts_.on_skipped) opts_.on_skipped(Diagnostic{start, kw + " statement skipped (not supported)"}, kw);
      skip_statement();
    } else {
      warn("unknown keyword '" + kw + "' skipped to the end of its line", start);
      skip_line();
    }
    if (kw != "SG_") current_ = kw == "BO_" ? current_ : nullptr;
  }

  static bool kStatementsWithSemicolon(const std::string& kw) { return kSkippedKeywords.count(kw) > 0; }

  void ns_section() {
    expect(':', "after NS_");
    // The new-symbols list: indented keyword names, ended by the first line that starts
    // in column 1 (in practice BS_:).
    while (true) {
      skip_ws();
      if (at_end()) return;
      if (col_ == 1) return;
      identifier("a symbol name in the NS_ list");
    }
  }

  std::map<std::int64_t, std::string> choices(const std::string& stmt) {
    std::map<std::int64_t, std::string> out;
    while (true) {
      skip_ws();
      if (peek() == ';') {
        advance();
        return out;
      }
      std::int64_t v = integer("a value or ';' in " + stmt);
      out[v] = quoted("the description of value " + std::to_string(v) + " in " + stmt);
    }
  }

  // The key of ParseState's tables for a message id as the DBC writes it (bit 31: extended).
  static std::uint64_t key_of(std::uint64_t dbc_id) {
    bool ext = dbc_id & 0x80000000u;
    auto id = static_cast<std::uint32_t>(dbc_id & 0x1FFFFFFFu);
    return static_cast<std::uint64_t>(id) | (ext ? 1ull << 32 : 0);
  }
  static constexpr std::uint64_t kScratchKey = ~0ull;  // VECTOR__INDEPENDENT_SIG_MSG

  Message* message_by_dbc_id(std::uint64_t dbc_id) {
    auto it = st_.messages.find(key_of(dbc_id));
    return it == st_.messages.end() ? nullptr : &db_.messages[it->second];
  }

  void message(const SourceLocation& start) {
    auto id_where = next_token();
    std::uint64_t raw_id = unsigned_integer("a message id after BO_");
    Message m;
    m.where = start;
    m.extended = raw_id & 0x80000000u;
    m.id = static_cast<std::uint32_t>(raw_id & 0x7FFFFFFFu);
    if (raw_id == 0xC0000000u) {
      // VECTOR__INDEPENDENT_SIG_MSG holds signals not sent by any message: parse, don't keep.
      scratch_ = Message{};
      scratch_.length = 64;
      current_ = &scratch_;
      current_key_ = kScratchKey;
      st_.signals[kScratchKey].clear();
      identifier("a message name");
      expect(':', "after the message name");
      integer("the message length");
      if (!at_line_end()) identifier("the sending node");
      return;
    }
    if (raw_id > 0xFFFFFFFFu || (m.extended ? m.id > 0x1FFFFFFF : m.id > 0x7FF)) {
      if (raw_id <= 0xFFFFFFFFu) {
        // Seen in the wild: ids with bit 30/29 set or 0xFFFFFFFF. Keep the 29 id bits.
        std::uint32_t id29 = static_cast<std::uint32_t>(raw_id) & 0x1FFFFFFFu;
        warn("message id " + std::to_string(raw_id) + " is not a valid 11-bit id or 29-bit id with bit 31 set; read as 29-bit id " +
                 std::to_string(id29),
             id_where);
        m.extended = true;
        m.id = id29;
      } else {
        fail("message id " + std::to_string(raw_id) + " is out of range (11-bit ids up to 2047, 29-bit ids with bit 31 set)", id_where);
      }
    }
    m.id &= 0x1FFFFFFFu;
    m.name = identifier("a message name after the id in BO_");
    expect(':', "after the message name " + m.name);
    auto len_where = next_token();
    std::int64_t len = integer("the message length in bytes");
    if (len < 0 || len > 64) fail("message " + m.name + ": length " + std::to_string(len) + " is out of range 0..64", len_where);
    m.length = static_cast<std::uint32_t>(len);
    if (!at_line_end()) m.sender = identifier("the sending node of " + m.name);
    m.fd = m.length > 8;
    std::uint64_t key = static_cast<std::uint64_t>(m.id) | (m.extended ? 1ull << 32 : 0);
    current_key_ = key;
    if (auto it = st_.messages.find(key); it != st_.messages.end()) {
      warn("duplicate message id " + std::to_string(m.dbc_id()) + " (" + m.name + "); the later definition wins", start);
      db_.messages[it->second] = std::move(m);
      current_ = &db_.messages[it->second];
      current_->signals.clear();
      st_.signals[key].clear();
      st_.mux_sources.erase(st_.mux_sources.lower_bound({key, std::string()}),
                            st_.mux_sources.lower_bound({key + 1, std::string()}));
      return;
    }
    st_.messages.emplace(key, db_.messages.size());
    db_.messages.push_back(std::move(m));
    current_ = &db_.messages.back();
  }

  void signal(const SourceLocation& start) {
    Signal s;
    s.where = start;
    s.name = identifier("a signal name after SG_");
    skip_ws();
    // Multiplexer indicator: M, mN, or mNM.
    if (peek() == 'M' && !ident_char(peek(1))) {
      advance();
      s.is_multiplexer = true;
    } else if (peek() == 'm' && std::isdigit(static_cast<unsigned char>(peek(1)))) {
      advance();
      std::uint64_t v = 0;
      mux_digits(v, "the multiplexer value of " + s.name);
      s.mux_ranges.push_back({v, v});
      s.multiplexer_signal = "\x01";  // placeholder: resolved to the message's M signal later
      if (peek() == 'M') advance(), s.is_multiplexer = true;
    }
    expect(':', "after the signal name " + s.name);
    auto bits_where = next_token();
    std::int64_t start_bit = integer("the start bit of " + s.name);
    expect('|', "between start bit and length of " + s.name);
    std::int64_t length = integer("the bit length of " + s.name);
    expect('@', "before the byte order of " + s.name);
    skip_ws();
    if (peek() == '0') s.byte_order = ByteOrder::big_endian;
    else if (peek() == '1') s.byte_order = ByteOrder::little_endian;
    else expected("byte order 0 (Motorola) or 1 (Intel) after '@'");
    advance();
    if (peek() == '+') s.is_signed = false;
    else if (peek() == '-') s.is_signed = true;
    else expected("'+' (unsigned) or '-' (signed) after the byte order");
    advance();
    if (start_bit < 0 || start_bit > 511) fail("signal " + s.name + ": start bit " + std::to_string(start_bit) + " is out of range 0..511", bits_where);
    if (length < 1 || length > 64) fail("signal " + s.name + ": length " + std::to_string(length) + " is out of range 1..64", bits_where);
    s.start_bit = static_cast<std::uint32_t>(start_bit);
    s.length = static_cast<std::uint32_t>(length);
    expect('(', "before factor,offset of " + s.name);
    s.factor = real("the factor of " + s.name);
    expect(',', "between factor and offset of " + s.name);
    s.offset = real("the offset of " + s.name);
    expect(')', "after factor,offset of " + s.name);
    expect('[', "before min|max of " + s.name);
    s.minimum = real("the minimum of " + s.name);
    expect('|', "between minimum and maximum of " + s.name);
    s.maximum = real("the maximum of " + s.name);
    expect(']', "after min|max of " + s.name);
    s.unit = quoted("the unit of " + s.name);
    // Receivers: comma- or space-separated node names up to the end of the line.
    while (!at_line_end()) {
      if (peek() == ',') {
        advance();
        continue;
      }
      s.receivers.push_back(identifier("a receiving node name of " + s.name));
    }
    if (s.factor == 0) warn("signal " + s.name + ": factor 0 makes every value equal its offset", bits_where);
    check_fits(*current_, s, bits_where);
    if (std::size_t first = signal_index(current_key_, *current_, s.name); first != kNoSignal) {
      // The same name under different values of the message's switch (m1 NAME, m2 NAME)
      // is how several real DBCs spell one quantity laid out per page: each is kept.
      auto plain_mux = [](const Signal& x) { return !x.is_multiplexer && x.multiplexer_signal == "\x01"; };
      bool twin = plain_mux(s);
      for (std::size_t i = first; twin && i < current_->signals.size(); ++i) {
        const Signal& o = current_->signals[i];
        if (o.name != s.name) continue;
        twin = plain_mux(o) && o.mux_ranges.front().low != s.mux_ranges.front().low;
      }
      if (!twin) {
        warn("duplicate signal " + s.name + " in message " + current_->name +
                 (plain_mux(s) ? " under the same multiplexer value" : "") + "; the later definition is ignored",
             start);
        return;
      }
      st_.twins.insert(current_key_);
    }
    current_->signals.push_back(std::move(s));
  }

  // Every bit of the signal must lie inside the message's declared length.
  void check_fits(const Message& m, const Signal& s, const SourceLocation& where) {
    std::int64_t lo, hi;  // in linear bit positions of the matching order
    if (s.byte_order == ByteOrder::little_endian) {
      lo = s.start_bit;
      hi = lo + s.length - 1;
      if (hi >= static_cast<std::int64_t>(m.length) * 8) {
        fail_or_warn_fit(m, s, where);
      }
    } else {
      std::int64_t msb = (s.start_bit / 8) * 8 + (7 - s.start_bit % 8);
      lo = msb;
      hi = msb + s.length - 1;
      if (hi >= static_cast<std::int64_t>(m.length) * 8) fail_or_warn_fit(m, s, where);
    }
  }
  void fail_or_warn_fit(const Message& m, const Signal& s, const SourceLocation& where) {
    std::string what = "signal " + s.name + " (start bit " + std::to_string(s.start_bit) + ", " +
                       std::to_string(s.length) + " bits, " +
                       (s.byte_order == ByteOrder::big_endian ? "Motorola" : "Intel") +
                       ") does not fit in message " + m.name + " of " + std::to_string(m.length) + " byte(s)";
    fail(what, where);
  }

  void tx_bu(const SourceLocation& start) {
    std::uint64_t id = unsigned_integer("a message id after BO_TX_BU_");
    expect(':', "after the message id in BO_TX_BU_");
    std::vector<std::string> senders;
    while (!list_end()) senders.push_back(identifier("a node name or ';' in BO_TX_BU_"));
    Message* m = message_by_dbc_id(id);
    if (!m) return warn("BO_TX_BU_ names unknown message id " + std::to_string(id), start);
    m->extra_senders = std::move(senders);
  }

  void comment(const SourceLocation& start) {
    skip_ws();
    if (peek() == '"') {
      std::string text = quoted("the comment text");
      end_statement("CM_");
      if (text.rfind("IMPORT ", 0) == 0 && opts_.resolve_imports) return import(text.substr(7), start);
      db_.comment = text;
      return;
    }
    std::string kind = identifier("BU_, BO_, SG_, EV_ or a quoted string after CM_");
    if (kind == "BU_") {
      std::string node = identifier("a node name after CM_ BU_");
      db_.node_comments[node] = quoted("the comment text");
    } else if (kind == "BO_") {
      std::uint64_t id = unsigned_integer("a message id after CM_ BO_");
      std::string text = quoted("the comment text");
      if (Message* m = message_by_dbc_id(id)) m->comment = text;
      else warn("CM_ BO_ names unknown message id " + std::to_string(id), start);
    } else if (kind == "SG_") {
      std::uint64_t id = unsigned_integer("a message id after CM_ SG_");
      std::string sig = identifier("a signal name after the message id");
      std::string text = quoted("the comment text");
      auto all = find_signals(id, sig);
      for (Signal* s : all) s->comment = text;
      if (all.empty()) warn("CM_ SG_ names unknown signal " + std::to_string(id) + " " + sig, start);
    } else if (kind == "EV_") {
      identifier("an environment variable name");
      quoted("the comment text");
    } else {
      fail("expected BU_, BO_, SG_, EV_ or a quoted string after CM_, found '" + kind + "'", start);
    }
    end_statement("CM_");
  }

  void import(std::string name, const SourceLocation& start) {
    while (!name.empty() && (name.back() == ' ' || name.back() == '\t')) name.pop_back();
    namespace fs = std::filesystem;
    fs::path base = fs::path(file_).parent_path();
    fs::path target = (base / name).lexically_normal();
    std::string t = target.string();
    if (std::find(import_stack_.begin(), import_stack_.end(), t) != import_stack_.end())
      fail("IMPORT cycle: " + t + " is already being read", start);
    sail::text::FileText f = sail::text::read_file_capped(t);
    if (f.open_failed) fail("IMPORT: cannot open " + t + " (resolved next to " + file_ + ")", start);
    if (!f) fail("IMPORT: " + t + " " + f.problem, start);
    std::string body = std::move(f.text);
    import_stack_.push_back(t);
    db_.files.push_back(t);
    Database& db = db_;
    Parser sub(body, t, opts_, db, import_stack_, st_);
    sub.run_without_finish();
    import_stack_.pop_back();
  }

 public:
  void run_without_finish() {
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;
    while (true) {
      skip_ws();
      if (at_end()) break;
      auto start = here();
      std::string kw = identifier("a DBC keyword (VERSION, NS_, BS_, BU_, BO_, SG_, CM_, BA_DEF_, BA_, VAL_, ...)");
      statement(kw, start);
    }
  }

 private:
  Signal* find_signal(std::uint64_t id, const std::string& name) {
    Message* m = message_by_dbc_id(id);
    if (!m) return nullptr;
    std::size_t i = signal_index(key_of(id), *m, name);
    return i == kNoSignal ? nullptr : &m->signals[i];
  }
  // Every signal of that name: one, or the twins that share it under different
  // multiplexer values (a statement naming them applies to each).
  std::vector<Signal*> find_signals(std::uint64_t id, const std::string& name) {
    std::vector<Signal*> out;
    Message* m = message_by_dbc_id(id);
    if (!m) return out;
    std::size_t i = signal_index(key_of(id), *m, name);
    if (i == kNoSignal) return out;
    out.push_back(&m->signals[i]);
    if (st_.twins.count(key_of(id)))
      for (std::size_t j = i + 1; j < m->signals.size(); ++j)
        if (m->signals[j].name == name) out.push_back(&m->signals[j]);
    return out;
  }

  // The index of signal `name` in m (whose key is `key`), or kNoSignal. Messages of a few
  // signals are searched in place; past that a hash index, brought up to date here with
  // the signals added since (names are unique: signal() refuses duplicates), keeps long
  // messages linear to read.
  static constexpr std::size_t kNoSignal = std::numeric_limits<std::size_t>::max();
  std::size_t signal_index(std::uint64_t key, const Message& m, const std::string& name) {
    constexpr std::size_t kSearched = 32;
    const std::size_t n = m.signals.size();
    if (n <= kSearched) {
      for (std::size_t i = 0; i < n; ++i)
        if (m.signals[i].name == name) return i;
      return kNoSignal;
    }
    auto& index = st_.signals[key];
    for (std::size_t i = index.size(); i < n; ++i) index.emplace(m.signals[i].name, i);
    auto it = index.find(name);
    return it == index.end() ? kNoSignal : it->second;
  }

  void attribute_definition() {
    AttributeDefinition def;
    skip_ws();
    if (peek_identifier()) {
      auto where = here();
      std::string obj = identifier("BU_, BO_, SG_ or EV_");
      if (obj == "BU_") def.object = AttributeDefinition::Object::node;
      else if (obj == "BO_") def.object = AttributeDefinition::Object::message;
      else if (obj == "SG_") def.object = AttributeDefinition::Object::signal;
      else if (obj == "EV_") def.object = AttributeDefinition::Object::env_var;
      else fail("expected BU_, BO_, SG_, EV_ or the quoted attribute name after BA_DEF_, found '" + obj + "'", where);
    }
    def.name = quoted("the attribute name");
    auto where = next_token();
    std::string type = identifier("the attribute type INT, HEX, FLOAT, STRING or ENUM");
    if (type == "INT" || type == "HEX" || type == "FLOAT") {
      def.kind = type == "INT" ? AttributeDefinition::Kind::integer
                 : type == "HEX" ? AttributeDefinition::Kind::hex
                                 : AttributeDefinition::Kind::floating;
      skip_ws();
      if (peek() != ';') {
        def.minimum = real("the minimum of attribute " + def.name);
        def.maximum = real("the maximum of attribute " + def.name);
      }
    } else if (type == "STRING") {
      def.kind = AttributeDefinition::Kind::string;
    } else if (type == "ENUM") {
      def.kind = AttributeDefinition::Kind::enumeration;
      while (true) {
        skip_ws();
        if (peek() == ';') break;
        if (peek() == ',') {
          advance();
          continue;
        }
        def.enum_values.push_back(quoted("an enumeration value of attribute " + def.name));
      }
    } else {
      fail("expected the attribute type INT, HEX, FLOAT, STRING or ENUM, found '" + type + "'", where);
    }
    end_statement("BA_DEF_");
    db_.attribute_definitions[def.name] = std::move(def);
  }

  AttributeValue attribute_value(const AttributeDefinition* def, const std::string& name) {
    skip_ws();
    if (peek() == '"') {
      std::string s = quoted("the value of attribute " + name);
      return s;
    }
    const Pos where = pos();
    std::string what = "the value of attribute " + name;
    auto t = number_text(what);
    if (def && def->kind == AttributeDefinition::Kind::floating) return real_value(t, what, where);
    if (!is_hex(t) && t.find_first_of(".eE") != std::string_view::npos) return real_value(t, what, where);
    return integer_from(t, what, where);
  }

  void attribute_default(const SourceLocation& start) {
    std::string name = quoted("the attribute name after BA_DEF_DEF_");
    auto it = db_.attribute_definitions.find(name);
    AttributeValue v = attribute_value(it == db_.attribute_definitions.end() ? nullptr : &it->second, name);
    end_statement("BA_DEF_DEF_");
    if (it == db_.attribute_definitions.end()) return warn("BA_DEF_DEF_ for undefined attribute \"" + name + "\"", start);
    it->second.default_value = v;
  }

  void attribute(const SourceLocation& start) {
    std::string name = quoted("the attribute name after BA_");
    auto it = db_.attribute_definitions.find(name);
    const AttributeDefinition* def = it == db_.attribute_definitions.end() ? nullptr : &it->second;
    skip_ws();
    std::map<std::string, AttributeValue>* target = &db_.attributes;
    std::vector<std::map<std::string, AttributeValue>*> also;  // the twins of a signal target
    Message* msg = nullptr;
    bool unknown_target = false;
    if (peek_identifier()) {
      auto where = here();
      std::string obj = identifier("BU_, BO_, SG_, EV_ or the value");
      if (obj == "BU_") {
        identifier("a node name");
        target = &node_attrs_;
      } else if (obj == "BO_") {
        std::uint64_t id = unsigned_integer("a message id");
        msg = message_by_dbc_id(id);
        if (msg) target = &msg->attributes;
        else unknown_target = true;
      } else if (obj == "SG_") {
        std::uint64_t id = unsigned_integer("a message id");
        std::string sig = identifier("a signal name");
        auto all = find_signals(id, sig);
        if (all.empty()) unknown_target = true;
        for (std::size_t i = 0; i < all.size(); ++i) (i == 0 ? target : also.emplace_back()) = &all[i]->attributes;
      } else if (obj == "EV_") {
        identifier("an environment variable name");
        target = &node_attrs_;
      } else {
        fail("expected BU_, BO_, SG_, EV_ or a value after the attribute name, found '" + obj + "'", where);
      }
    }
    AttributeValue v = attribute_value(def, name);
    end_statement("BA_");
    if (unknown_target) return warn("BA_ \"" + name + "\" names an unknown message or signal", start);
    if (!def) warn("BA_ for undefined attribute \"" + name + "\"", start);
    (*target)[name] = v;
    for (auto* t : also) (*t)[name] = v;
  }

  void value_descriptions(const SourceLocation& start) {
    skip_ws();
    if (!std::isdigit(static_cast<unsigned char>(peek()))) {
      // VAL_ for an environment variable: name then pairs.
      identifier("a message id or environment variable name after VAL_");
      choices("VAL_");
      return;
    }
    std::uint64_t id = unsigned_integer("a message id after VAL_");
    std::string sig = identifier("a signal name after the message id in VAL_");
    auto c = choices("VAL_");
    auto all = find_signals(id, sig);
    for (Signal* s : all) s->choices = c;
    if (all.empty()) warn("VAL_ names unknown signal " + std::to_string(id) + " " + sig, start);
  }

  void signal_value_type(const SourceLocation& start) {
    std::uint64_t id = unsigned_integer("a message id after SIG_VALTYPE_");
    std::string sig = identifier("a signal name");
    accept(':');
    auto where = next_token();
    std::int64_t t = integer("the value type 0 (integer), 1 (float) or 2 (double)");
    end_statement("SIG_VALTYPE_");
    if (t < 0 || t > 3) fail("expected value type 0, 1 or 2, found " + std::to_string(t), where);
    auto all = find_signals(id, sig);
    if (all.empty()) return warn("SIG_VALTYPE_ names unknown signal " + std::to_string(id) + " " + sig, start);
    for (Signal* s : all) {
    if (t == 1 && s->length != 32) fail("signal " + sig + ": float (SIG_VALTYPE_ 1) needs 32 bits, has " + std::to_string(s->length), where);
    if (t == 2 && s->length != 64) fail("signal " + sig + ": double (SIG_VALTYPE_ 2) needs 64 bits, has " + std::to_string(s->length), where);
    s->value_type = t == 1 ? ValueType::float32 : t == 2 ? ValueType::float64 : ValueType::integer;
    }
  }

  void mux_values(const SourceLocation& start) {
    std::uint64_t id = unsigned_integer("a message id after SG_MUL_VAL_");
    std::string sig = identifier("the multiplexed signal's name");
    std::string sw = identifier("the multiplexer switch's name");
    std::vector<MuxRange> ranges;
    while (!list_end()) {
      // "lo-hi" is lexed by hand: the '-' is a separator, not a sign.
      auto where = here();
      std::uint64_t lo = 0, hi = 0;
      bool any = mux_digits(lo, "the LOW of a range LOW-HIGH in SG_MUL_VAL_");
      if (!any || peek() != '-') fail("expected a range LOW-HIGH in SG_MUL_VAL_, found " + found(), where);
      advance();
      any = mux_digits(hi, "the HIGH of a range LOW-HIGH in SG_MUL_VAL_");
      if (!any || hi < lo) fail("expected a range LOW-HIGH with LOW <= HIGH in SG_MUL_VAL_", where);
      ranges.push_back({lo, hi});
    }
    Signal* s = find_signal(id, sig);
    if (!s) return warn("SG_MUL_VAL_ names unknown signal " + std::to_string(id) + " " + sig, start);
    Message* m = message_by_dbc_id(id);
    if (find_signals(id, sig).size() > 1)
      return warn("SG_MUL_VAL_ names " + sig + ", which several signals of " + m->name +
                      " share under different multiplexer values; it cannot say which: ignored",
                  start);
    if (!find_signal(id, sw)) return warn("SG_MUL_VAL_ names unknown multiplexer " + sw + " in " + m->name, start);
    // The first SG_MUL_VAL_ for a signal replaces what its mN said; later ones add ranges.
    auto [source, first] = st_.mux_sources.try_emplace(std::pair<std::uint64_t, std::string>(key_of(id), sig));
    if (first) s->mux_ranges.clear();
    source->second = {start, ++st_.mux_statements};
    s->multiplexer_signal = sw;
    s->mux_ranges.insert(s->mux_ranges.end(), ranges.begin(), ranges.end());
  }

  // Resolves what depends on the whole file: simple multiplexing, cycle times, FD.
  void finish() {
    for (auto& m : db_.messages) {
      const std::uint64_t key = static_cast<std::uint64_t>(m.id) | (m.extended ? 1ull << 32 : 0);
      std::vector<const Signal*> switches;
      for (const auto& s : m.signals)
        if (s.is_multiplexer) switches.push_back(&s);
      for (auto& s : m.signals) {
        if (s.multiplexer_signal != "\x01") continue;
        // An mNM signal is a switch itself but is selected by another one.
        const Signal* first = nullptr;
        const Signal* root = nullptr;  // the first switch not itself multiplexed (an M)
        std::size_t others = 0;
        for (const Signal* w : switches) {
          if (w == &s) continue;
          ++others;
          if (!first) first = w;
          if (!root && w->multiplexer_signal.empty()) root = w;
        }
        if (others == 1) {
          s.multiplexer_signal = first->name;
        } else if (others == 0) {
          warn("signal " + s.name + " of " + m.name + " is multiplexed (m" + std::to_string(s.mux_ranges.front().low) +
                   ") but the message has no multiplexer (M) signal; treated as always present",
               s.where);
          s.multiplexer_signal.clear();
          s.mux_ranges.clear();
        } else {
          // Extended multiplexing without SG_MUL_VAL_ for this signal: ambiguous. The
          // top-level switch (M, not itself multiplexed), if there is one, is the likely one.
          const Signal* pick = root ? root : first;
          warn("signal " + s.name + " of " + m.name + " has several possible multiplexers and no SG_MUL_VAL_; using " +
                   pick->name,
               s.where);
          s.multiplexer_signal = pick->name;
        }
      }
      check_mux_cycles(key, m);
      use_long_names(m);
      m.cycle_time_s.reset();
      if (auto v = attr(m, "GenMsgCycleTime")) {
        double ms = std::holds_alternative<std::int64_t>(*v) ? static_cast<double>(std::get<std::int64_t>(*v))
                    : std::holds_alternative<double>(*v)      ? std::get<double>(*v)
                                                              : 0.0;
        if (ms > 0) m.cycle_time_s = ms / 1000.0;
      }
      if (auto v = attr(m, "VFrameFormat")) {
        std::string name;
        if (std::holds_alternative<std::string>(*v)) {
          name = std::get<std::string>(*v);
        } else if (std::holds_alternative<std::int64_t>(*v)) {
          auto it = db_.attribute_definitions.find("VFrameFormat");
          auto idx = std::get<std::int64_t>(*v);
          if (it != db_.attribute_definitions.end() && idx >= 0 &&
              idx < static_cast<std::int64_t>(it->second.enum_values.size()))
            name = it->second.enum_values[static_cast<std::size_t>(idx)];
        }
        if (name.find("FD") != std::string::npos) m.fd = true;
      }
    }
  }

  // Vector's long names: CANdb++ writes a name past 32 characters cut short on the BO_ or
  // SG_ line and whole in SystemMessageLongSymbol / SystemSignalLongSymbol, and shows (as
  // cantools does) the whole one. Run last: switches are named by their long names after.
  void use_long_names(Message& m) {
    auto long_name = [](const std::map<std::string, AttributeValue>& attrs, const char* key) -> const std::string* {
      auto it = attrs.find(key);
      if (it == attrs.end()) return nullptr;
      const auto* text = std::get_if<std::string>(&it->second);
      return text && !text->empty() ? text : nullptr;
    };
    if (const std::string* n = long_name(m.attributes, "SystemMessageLongSymbol")) m.name = *n;
    std::map<std::string, std::string> renamed;
    for (auto& sig : m.signals)
      if (const std::string* n = long_name(sig.attributes, "SystemSignalLongSymbol")) {
        renamed[sig.name] = *n;
        sig.name = *n;
      }
    if (renamed.empty()) return;
    for (auto& sig : m.signals)
      if (auto it = renamed.find(sig.multiplexer_signal); it != renamed.end()) sig.multiplexer_signal = it->second;
    st_.signals.erase(key_of_message(m));  // the name index is stale
  }
  static std::uint64_t key_of_message(const Message& m) {
    return static_cast<std::uint64_t>(m.id) | (m.extended ? 1ull << 32 : 0);
  }

  // A signal selected, through its switches, by itself can never be decoded: an error at
  // the SG_MUL_VAL_ (or the SG_ line's mN) read last among the cycle's links.
  void check_mux_cycles(std::uint64_t key, const Message& m) {
    const std::size_t n = m.signals.size();
    if (std::none_of(m.signals.begin(), m.signals.end(), [](const Signal& s) { return !s.multiplexer_signal.empty(); }))
      return;
    constexpr std::size_t kNone = kNoSignal;
    std::vector<std::size_t> next(n, kNone);
    for (std::size_t i = 0; i < n; ++i)
      if (!m.signals[i].multiplexer_signal.empty()) next[i] = signal_index(key, m, m.signals[i].multiplexer_signal);
    // Each signal is visited once: 0 unseen, 1 on the current path, 2 done.
    std::vector<std::uint8_t> state(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
      std::size_t j = i;
      while (j != kNone && state[j] == 0) state[j] = 1, j = next[j];
      if (j != kNone && state[j] == 1) report_mux_cycle(key, m, next, j);
      for (std::size_t k = i; k != kNone && state[k] == 1; k = next[k]) state[k] = 2;
    }
  }
  [[noreturn]] void report_mux_cycle(std::uint64_t key, const Message& m, const std::vector<std::size_t>& next,
                                     std::size_t on_cycle) {
    // The link read last closes the cycle; mN links (SG_ lines) come before any SG_MUL_VAL_.
    std::size_t closing = on_cycle;
    std::uint64_t latest = 0;
    SourceLocation where = m.signals[on_cycle].where;
    std::size_t k = on_cycle;
    do {
      auto it = st_.mux_sources.find(std::pair<std::uint64_t, std::string>(key, m.signals[k].name));
      std::uint64_t order = it == st_.mux_sources.end() ? 0 : it->second.order;
      if (order > latest || (latest == 0 && order == 0 && k > closing)) {
        latest = order;
        closing = k;
        where = it == st_.mux_sources.end() ? m.signals[k].where : it->second.where;
      }
      k = next[k];
    } while (k != on_cycle);
    std::string chain = m.signals[closing].name + " is multiplexed by " + m.signals[next[closing]].name;
    for (k = next[closing]; k != closing; k = next[k]) chain += ", " + m.signals[k].name + " by " + m.signals[next[k]].name;
    fail("multiplexer cycle in message " + m.name + ": " + chain + "; none of these signals can ever be decoded", where);
  }

  // A message's attribute value, falling back to the definition's default.
  std::optional<AttributeValue> attr(const Message& m, const std::string& name) {
    auto it = m.attributes.find(name);
    if (it != m.attributes.end()) return it->second;
    auto d = db_.attribute_definitions.find(name);
    if (d != db_.attribute_definitions.end() && d->second.default_value) {
      auto v = *d->second.default_value;
      // Enum defaults are written as the label.
      return v;
    }
    return std::nullopt;
  }

  std::string_view text_;
  std::string file_;
  std::size_t pos_ = 0;
  std::uint32_t line_ = 1, col_ = 1;
  const DbcParseOptions& opts_;
  Database& db_;
  std::vector<std::string>& import_stack_;
  Message* current_ = nullptr;
  Message scratch_;
  ParseState& st_;
  std::uint64_t current_key_ = 0;
  std::map<std::string, AttributeValue> node_attrs_;
};

}  // namespace

Database parse_dbc_text(std::string_view text, const std::string& source_name, const DbcParseOptions& options) {
  Database db;
  db.files.push_back(source_name);
  std::vector<std::string> stack{source_name};
  ParseState state;
  Parser p(text, source_name, options, db, stack, state);
  p.run();
  return db;
}

Database parse_dbc_file(const std::string& path, const DbcParseOptions& options) {
  sail::text::FileText f = sail::text::read_file_capped(path);
  if (f.open_failed) throw std::runtime_error(path + ": cannot open DBC file");
  if (!f) throw std::runtime_error(path + ": " + f.problem);
  return parse_dbc_text(f.text, path, options);
}

}  // namespace sail::can
