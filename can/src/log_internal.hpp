// Pieces the log format readers and writers share: the line-driven reader base,
// exact decimal time parsing and printing, hex tables, bus naming, and the factories.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

#include "line_reader.hpp"
#include "sail/can/log.hpp"

namespace sail::can::detail {

// ---- characters ------------------------------------------------------------------------

inline constexpr std::array<std::int8_t, 256> kHexValue = [] {
  std::array<std::int8_t, 256> t{};
  for (auto& v : t) v = -1;
  for (int c = '0'; c <= '9'; ++c) t[static_cast<std::size_t>(c)] = static_cast<std::int8_t>(c - '0');
  for (int c = 'a'; c <= 'f'; ++c) t[static_cast<std::size_t>(c)] = static_cast<std::int8_t>(c - 'a' + 10);
  for (int c = 'A'; c <= 'F'; ++c) t[static_cast<std::size_t>(c)] = static_cast<std::int8_t>(c - 'A' + 10);
  return t;
}();

inline int hex_value(char c) { return kHexValue[static_cast<unsigned char>(c)]; }
inline bool is_digit(char c) { return c >= '0' && c <= '9'; }
inline bool is_blank(char c) { return c == ' ' || c == '\t'; }

inline constexpr char kHexUpper[] = "0123456789ABCDEF";
inline constexpr char kHexLower[] = "0123456789abcdef";

// A character for an error message: 'G', or byte 0x01 when it would not print.
std::string describe_char(char c);
// A field for an error message, cut short and with unprintable bytes escaped.
std::string quote(std::string_view s, std::size_t max = 40);

inline std::string_view trim(std::string_view s) {
  while (!s.empty() && (is_blank(s.front()) || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (is_blank(s.back()) || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

// Whitespace-separated tokens of one line, taken in order.
class Tokens {
 public:
  explicit Tokens(std::string_view s) : p_(s.data()), end_(s.data() + s.size()) {}
  std::string_view next() {
    while (p_ < end_ && is_blank(*p_)) ++p_;
    const char* b = p_;
    while (p_ < end_ && !is_blank(*p_)) ++p_;
    return {b, static_cast<std::size_t>(p_ - b)};
  }
  std::string_view rest() const { return {p_, static_cast<std::size_t>(end_ - p_)}; }

 private:
  const char* p_;
  const char* end_;
};

inline bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}
inline bool istarts_with(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && iequals(s.substr(0, prefix.size()), prefix);
}

// ---- numbers and time ------------------------------------------------------------------

// Parses "[-]seconds[.fraction]" exactly into nanoseconds (digits past the ninth
// decimal are dropped). Returns nullptr or what is wrong.
const char* parse_seconds(std::string_view s, std::int64_t& ns);
// Decimal unsigned integer, the whole view; false on anything else or overflow.
bool parse_uint(std::string_view s, std::uint64_t& v);
bool parse_hex_uint(std::string_view s, std::uint64_t& v);

char* put_uint(char* p, std::uint64_t v);
// v right-aligned in `width` columns, padded with `pad`.
char* put_uint_padded(char* p, std::uint64_t v, int width, char pad);
// ns as "[-]S.F" with `decimals` (1..9) fraction digits, truncated; the seconds part
// (sign included) right-aligned in `width` columns, padded with `pad`.
char* put_seconds(char* p, std::int64_t ns, int decimals, int width, char pad);

// ---- bus names --------------------------------------------------------------------------

// Maps the bus numbers of libpanda and ASC to names and back (see LogReadOptions).
class BusNumbering {
 public:
  explicit BusNumbering(std::string_view default_bus);
  const BusName& name(std::uint64_t index);

 private:
  std::string prefix_;
  std::uint64_t base_ = 0;
  std::array<BusName, 32> cache_{};
  std::array<bool, 32> cached_{};
  BusName scratch_;
};
// The decimal number that ends the bus name, if any.
std::optional<std::uint64_t> bus_number(const BusName& bus);

// ---- ASC dates ---------------------------------------------------------------------------

// "Fri Jul 10 06:17:32 2015", "Jul 10 06:17:32.249 am 2015", German month names too,
// read as UTC; nullopt when not a date.
std::optional<std::int64_t> parse_asc_date(std::string_view text);
// ctime style, UTC: "Fri Jul 10 06:17:32 2015".
std::string format_asc_date(std::int64_t seconds);

// ---- readers -------------------------------------------------------------------------------

// skip: nothing to read (blank, comment, header); event: a stamped record that holds no
// frame (counted in LogReadStats::events_skipped too).
enum class LineKind { frame, skip, event, bad };

// Drives a line parser: counts, skips, and reports bad lines as the options say.
class TextLogReader : public LogReader {
 public:
  TextLogReader(std::unique_ptr<LineReader> in, const LogReadOptions& opts, LogFormat format);
  std::optional<Frame> next() final;
  const LogReadStats& stats() const final { return stats_; }
  LogFormat format() const final { return format_; }

 protected:
  // Fills `f` from one line (no terminator). For bad lines, sets error_ to what was
  // expected and what was wrong.
  virtual LineKind parse(std::string_view line, Frame& f) = 0;
  // Prefix of every error message: what a good line looks like.
  virtual const char* expected() const = 0;

  // Names a line read but repaired (counted in stats_.repaired) through on_warning.
  // A frame read from a damaged line: counted under `kind`, `message` to on_warning.
  void warn_repaired(const char* kind, std::string message);

  std::string error_;
  LogReadStats stats_;
  const LogReadOptions opts_;

 private:
  void report(std::string message);

  std::unique_ptr<LineReader> in_;
  LogFormat format_;
};

std::unique_ptr<LogReader> make_candump_reader(std::unique_ptr<LineReader> in, const LogReadOptions& opts);
std::unique_ptr<LogReader> make_libpanda_reader(std::unique_ptr<LineReader> in, const LogReadOptions& opts);
std::unique_ptr<LogReader> make_asc_reader(std::unique_ptr<LineReader> in, const LogReadOptions& opts);
// Binary: reads `in` with LineReader::read_bytes (the bytes peeked for detection included).
std::unique_ptr<LogReader> make_blf_reader(std::unique_ptr<LineReader> in, const LogReadOptions& opts);

// ---- writers -------------------------------------------------------------------------------

// Throws std::invalid_argument when no format could hold the frame's payload.
void check_writable(const Frame& f);

// Owns the output of a text log writer: flush(), close(), and the checks every write()
// starts with.
class TextLogWriter : public LogWriter {
 public:
  explicit TextLogWriter(std::unique_ptr<OutFile> out) : out_(std::move(out)) {}
  void flush() final {
    if (out_) out_->flush();
  }
  void close() final {
    if (!out_) return;
    finish();
    out_->flush();
    out_.reset();
  }

 protected:
  // Throws for a frame no format can hold (check_writable) and after close().
  void check_write(const Frame& f) const {
    check_writable(f);
    if (!out_) throw std::logic_error("write after close");
  }
  // What ends the log, written by the first close(). A writer that has one calls close()
  // from its own destructor (this class's destructor cannot reach finish()).
  virtual void finish() {}

  std::unique_ptr<OutFile> out_;
};

std::unique_ptr<LogWriter> make_candump_writer(std::unique_ptr<OutFile> out);
std::unique_ptr<LogWriter> make_libpanda_writer(std::unique_ptr<OutFile> out);
std::unique_ptr<LogWriter> make_asc_writer(std::unique_ptr<OutFile> out);
// Opens `path` ("-" = stdout) itself: the file header is patched on close, so the output
// must be seekable; throws std::runtime_error for a pipe.
std::unique_ptr<LogWriter> make_blf_writer(const std::string& path);

}  // namespace sail::can::detail
