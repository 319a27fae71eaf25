// libpanda CSV logs: "Time,Bus,MessageID,Message,MessageLength", e.g.
// "1580765128,0,180,00000000dd057e1c,8": id in decimal, the payload as one hex string.
#include <algorithm>
#include <cstring>

#include "log_internal.hpp"

namespace sail::can {

using namespace detail;

namespace {

constexpr const char* kPandaExpected =
    "expected 'Time,Bus,MessageID,Message,MessageLength' (e.g. 1580765128.5,0,180,00000000dd057e1c,8)";

enum Column { kTime, kBus, kId, kMessage, kLength, kColumns };
constexpr const char* kColumnNames[kColumns] = {"Time", "Bus", "MessageID", "Message", "MessageLength"};

std::string_view unquote(std::string_view s) {
  s = trim(s);
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
  return s;
}

class LibpandaReader final : public TextLogReader {
 public:
  LibpandaReader(std::unique_ptr<LineReader> in, const LogReadOptions& opts)
      : TextLogReader(std::move(in), opts, LogFormat::libpanda), buses_(opts.default_bus) {
    for (int c = 0; c < kColumns; ++c) index_[c] = c;
  }

 protected:
  const char* expected() const override { return kPandaExpected; }

  LineKind parse(std::string_view line, Frame& f) override {
    if (line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);
    if (trim(line).empty()) return LineKind::skip;

    constexpr std::size_t kMaxFields = 16;
    std::string_view fields[kMaxFields];
    std::size_t n = 0;
    for (std::size_t pos = 0;;) {
      auto comma = line.find(',', pos);
      auto field = line.substr(pos, comma == std::string_view::npos ? std::string_view::npos : comma - pos);
      if (n < kMaxFields) fields[n++] = field;
      if (comma == std::string_view::npos) break;
      pos = comma + 1;
    }
    if (is_header(fields, n)) return LineKind::skip;
    if (n < needed_) {
      error_ = std::to_string(needed_) + " fields, got " + std::to_string(n);
      return LineKind::bad;
    }
    auto field = [&](Column c) { return index_[c] < 0 ? std::string_view() : unquote(fields[index_[c]]); };

    auto time = field(kTime);
    if (index_[kTime] >= 0) {
      if (const char* why = parse_seconds(time, f.t_ns)) {
        error_ = "bad Time " + quote(time) + ": " + why;
        return LineKind::bad;
      }
      if (f.t_ns < 0) {
        error_ = "bad Time " + quote(time) + ": negative (time counts from 1970)";
        return LineKind::bad;
      }
    }
    std::uint64_t bus = 0;
    auto bus_text = field(kBus);
    if (index_[kBus] >= 0 && !parse_uint(bus_text, bus)) {
      error_ = "bad Bus " + quote(bus_text) + ": expected a bus number";
      return LineKind::bad;
    }
    std::uint64_t id = 0;
    auto id_text = field(kId);
    bool id_ok = id_text.size() > 2 && (id_text.substr(0, 2) == "0x" || id_text.substr(0, 2) == "0X")
                     ? parse_hex_uint(id_text.substr(2), id)  // panda's Python loggers write hex ids
                     : parse_uint(id_text, id);
    if (!id_ok || id > kMaxExtendedId) {
      error_ = "bad MessageID " + quote(id_text) + ": expected a decimal CAN id up to 536870911";
      return LineKind::bad;
    }

    auto hex = field(kMessage);
    if (hex.size() >= 2 && (hex.substr(0, 2) == "0x" || hex.substr(0, 2) == "0X")) hex.remove_prefix(2);
    bool all_decimal = true;
    for (char c : hex) {
      if (hex_value(c) < 0) {
        error_ = "bad hex digit " + describe_char(c) + " in Message " + quote(field(kMessage));
        if (c == '.' || c == '+' || c == 'E')
          error_ += " (a spreadsheet turned the hex payload into a number)";
        return LineKind::bad;
      }
      all_decimal = all_decimal && is_digit(c);
    }
    std::uint64_t len = hex.size() / 2;
    auto len_text = field(kLength);
    if (index_[kLength] >= 0) {
      if (!parse_uint(len_text, len) || len > kMaxFdLen) {
        error_ = "bad MessageLength " + quote(len_text) + ": expected a byte count 0-64";
        return LineKind::bad;
      }
    }
    if (!valid_length(len, len > kMaxClassicLen)) {
      error_ = "MessageLength " + std::to_string(len) + " is not a CAN length (0-8, or CAN FD 12, 16, 20, 24, 32, 48, 64)";
      return LineKind::bad;
    }
    std::size_t want = 2 * len;
    if (hex.size() != want) {
      // A spreadsheet that took an all-digit payload for a number dropped its leading
      // zeros; nothing else shortens a hex string, so only that is restored.
      if (!(hex.size() < want && all_decimal && !hex.empty())) {
        error_ = "Message " + quote(field(kMessage)) + " has " + std::to_string(hex.size()) +
                 " hex digits but MessageLength " + std::to_string(len) + " needs " + std::to_string(want);
        return LineKind::bad;
      }
      std::string restored(want - hex.size(), '0');
      restored.append(hex);
      warn_repaired("libpanda payload(s) given leading zeros a spreadsheet dropped", "Message " + quote(field(kMessage)) + " repaired: " + std::to_string(hex.size()) +
                    " hex digits for MessageLength " + std::to_string(len) + ", read as " + restored +
                    " (a spreadsheet dropped its leading zeros)");
    }
    std::size_t pad = want - hex.size();
    for (std::size_t i = 0; i < len; ++i) {
      std::size_t a = 2 * i, b = 2 * i + 1;
      int hi = a < pad ? 0 : hex_value(hex[a - pad]);
      int lo = b < pad ? 0 : hex_value(hex[b - pad]);
      f.data[i] = static_cast<std::uint8_t>(hi << 4 | lo);
    }
    f.len = static_cast<std::uint8_t>(len);
    f.fd = len > kMaxClassicLen;
    f.id = static_cast<std::uint32_t>(id);
    f.extended = id > kMaxStandardId;
    f.bus = buses_.name(bus);
    return LineKind::frame;
  }

 private:
  // A header names the columns; later lines are read in its order.
  bool is_header(const std::string_view* fields, std::size_t n) {
    bool header = false;
    for (std::size_t i = 0; i < n && !header; ++i) header = iequals(unquote(fields[i]), "MessageID");
    if (!header) return false;
    for (int c = 0; c < kColumns; ++c) index_[c] = -1;
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < kColumns; ++c)
        if (index_[c] < 0 && iequals(unquote(fields[i]), kColumnNames[c])) index_[c] = static_cast<int>(i);
    needed_ = 0;
    for (int c = 0; c < kColumns; ++c)
      if (index_[c] >= 0) needed_ = std::max(needed_, static_cast<std::size_t>(index_[c]) + 1);
    return true;
  }

  BusNumbering buses_;
  int index_[kColumns];
  std::size_t needed_ = kColumns;
};

constexpr std::size_t kPandaMaxLine = 200;

class LibpandaWriter final : public TextLogWriter {
 public:
  explicit LibpandaWriter(std::unique_ptr<OutFile> out) : TextLogWriter(std::move(out)) {
    out_->write("Time,Bus,MessageID,Message,MessageLength\n");
  }
  void write(const Frame& f) override {
    check_write(f);
    if (f.rtr || f.error) {
      ++(f.error ? dropped_error_ : dropped_rtr_);
      return;
    }
    char* p = out_->reserve(kPandaMaxLine);
    // Microseconds are what loggers give; nanoseconds only when the time has them.
    p = put_seconds(p, f.t_ns, f.t_ns % 1000 == 0 ? 6 : 9, 1, ' ');
    *p++ = ',';
    p = put_uint(p, bus_number(f.bus).value_or(0));
    *p++ = ',';
    p = put_uint(p, f.id);
    *p++ = ',';
    for (std::size_t i = 0; i < f.len; ++i) {
      *p++ = kHexLower[f.data[i] >> 4];
      *p++ = kHexLower[f.data[i] & 0xF];
    }
    *p++ = ',';
    p = put_uint(p, f.len);
    *p++ = '\n';
    out_->commit(p);
  }
  std::uint64_t dropped() const override { return dropped_rtr_ + dropped_error_; }
  std::string dropped_reasons() const override {
    std::string s;
    if (dropped_rtr_) s = std::to_string(dropped_rtr_) + " RTR frame(s)";
    if (dropped_error_) s += (s.empty() ? "" : ", ") + std::to_string(dropped_error_) + " error frame(s)";
    return s;
  }

 private:
  std::uint64_t dropped_rtr_ = 0, dropped_error_ = 0;
};

}  // namespace

namespace detail {
std::unique_ptr<LogReader> make_libpanda_reader(std::unique_ptr<LineReader> in, const LogReadOptions& opts) {
  return std::make_unique<LibpandaReader>(std::move(in), opts);
}
std::unique_ptr<LogWriter> make_libpanda_writer(std::unique_ptr<OutFile> out) {
  return std::make_unique<LibpandaWriter>(std::move(out));
}
}  // namespace detail

}  // namespace sail::can
