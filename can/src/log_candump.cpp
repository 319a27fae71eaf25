// can-utils `candump -L` logs: "(1436509052.249713) vcan0 343#0011AABB".
// Parsing is by hand over the line's bytes: this is the format big logs come in.
#include <cstring>

#include "log_internal.hpp"

namespace sail::can {

using namespace detail;

namespace {

constexpr const char* kExpected = "expected '(seconds.micros) iface ID#DATA'";

// What may follow the data after a blank: nothing but blanks, or the " R"/" T" direction
// flag candump -x and asc2log write. Anything else (a blank inside the data, comments)
// would otherwise cut the frame short without a word. `p` is at the blank or the end.
inline bool trailer_ok(const char* p, const char* e, std::string& err) {
  while (p < e && is_blank(*p)) ++p;
  if (p == e) return true;
  const char* t = p;
  if (*p == 'R' || *p == 'T') {
    ++p;
    while (p < e && is_blank(*p)) ++p;
    if (p == e) return true;
  }
  const char* te = t;
  while (te < e && !is_blank(*te)) ++te;
  err = "unexpected " + quote({t, static_cast<std::size_t>(te - t)}) +
        " after the data: only a ' R' or ' T' direction may follow";
  return false;
}

// Parses one line into f; on failure sets err (without the kExpected prefix).
LineKind parse_line(std::string_view line, Frame& f, std::string& err) {
  const char* p = line.data();
  const char* e = p + line.size();
  while (p < e && is_blank(*p)) ++p;
  if (p == e) return LineKind::skip;
  if (*p != '(' && line.substr(0, 4) == "\xEF\xBB\xBF(") p = line.data() + 3;  // a BOM an editor added
  if (*p != '(') {
    err = "the line must start with '(' and the timestamp, got " + describe_char(*p);
    return LineKind::bad;
  }
  ++p;
  auto* close = static_cast<const char*>(std::memchr(p, ')', static_cast<std::size_t>(e - p)));
  if (close == nullptr) {
    err = "missing ')' after the timestamp";
    return LineKind::bad;
  }
  if (p < close && *p == '-') {
    err = std::string("bad timestamp ") + quote({p, static_cast<std::size_t>(close - p)}) +
          ": negative (time counts from 1970)";
    return LineKind::bad;
  }
  if (const char* why = parse_seconds({p, static_cast<std::size_t>(close - p)}, f.t_ns)) {
    err = std::string("bad timestamp ") + quote({p, static_cast<std::size_t>(close - p)}) + ": " + why;
    return LineKind::bad;
  }
  p = close + 1;
  if (p == e || !is_blank(*p)) {
    err = "expected a space and the interface name after the timestamp";
    return LineKind::bad;
  }
  while (p < e && is_blank(*p)) ++p;
  const char* iface = p;
  while (p < e && !is_blank(*p)) ++p;
  if (p == iface) {
    err = "missing the interface name and ID#DATA after the timestamp";
    return LineKind::bad;
  }
  if (static_cast<std::size_t>(p - iface) > BusName::kCapacity) {
    err = "interface name " + quote({iface, static_cast<std::size_t>(p - iface)}) + " is longer than 15 characters";
    return LineKind::bad;
  }
  f.bus.assign({iface, static_cast<std::size_t>(p - iface)});
  while (p < e && is_blank(*p)) ++p;
  if (p == e) {
    err = "missing ID#DATA after the interface name";
    return LineKind::bad;
  }

  const char* id_begin = p;
  std::uint32_t id = 0;
  for (; p < e && *p != '#'; ++p) {
    int h = hex_value(*p);
    if (h < 0) {
      err = is_blank(*p) ? "missing '#' after the id" : "bad hex digit " + describe_char(*p) + " in the id";
      return LineKind::bad;
    }
    id = id << 4 | static_cast<std::uint32_t>(h);
    if (p - id_begin >= 8) break;
  }
  auto digits = static_cast<std::size_t>(p - id_begin);
  if (p == e || *p != '#') {
    err = p < e ? "the id must be 3 (11-bit) or 8 (29-bit) hex digits, got more" : "missing '#' after the id";
    return LineKind::bad;
  }
  if (digits == 3) {
    if (id > kMaxStandardId) {
      err = "11-bit id " + quote({id_begin, 3}) + " is above 7FF";
      return LineKind::bad;
    }
  } else if (digits == 8) {
    if (id & 0x20000000u) {
      // candump prints error frames with CAN_ERR_FLAG in the id.
      f.error = true;
      id &= kMaxExtendedId;
    } else if (id > kMaxExtendedId) {
      err = "29-bit id " + quote({id_begin, 8}) + " is above 1FFFFFFF";
      return LineKind::bad;
    } else {
      f.extended = true;
    }
  } else {
    err = "the id must be 3 (11-bit) or 8 (29-bit) hex digits, got " + std::to_string(digits);
    return LineKind::bad;
  }
  f.id = id;
  ++p;

  if (p < e && *p == '#') {
    ++p;
    int flags = p < e ? hex_value(*p) : -1;
    if (flags < 0) {
      err = "expected the CAN FD flags nibble after '##'" + (p < e ? ", got " + describe_char(*p) : std::string());
      return LineKind::bad;
    }
    f.fd = true;
    f.brs = flags & 1;
    f.esi = flags & 2;
    ++p;
  } else if (p < e && (*p == 'R' || *p == 'r')) {
    f.rtr = true;
    ++p;
    if (p < e && !is_blank(*p)) {
      int l = hex_value(*p);
      if (l < 0 || l > 8 || (p + 1 < e && !is_blank(p[1]))) {
        err = "after 'R' expected one RTR length digit 0-8";
        return LineKind::bad;
      }
      f.len = static_cast<std::uint8_t>(l);
      ++p;
    }
    return trailer_ok(p, e, err) ? LineKind::frame : LineKind::bad;
  }

  const std::size_t cap = f.fd ? kMaxFdLen : kMaxClassicLen;
  std::uint8_t* out = f.data.data();
  std::size_t n = 0;
  while (p < e && !is_blank(*p)) {
    if (*p == '.') {  // canplayer accepts dots between bytes
      ++p;
      continue;
    }
    int hi = hex_value(*p);
    if (hi < 0) {
      err = "bad hex digit " + describe_char(*p) + " in data";
      return LineKind::bad;
    }
    if (p + 1 == e || is_blank(p[1])) {
      err = "odd number of hex digits in data";
      return LineKind::bad;
    }
    int lo = hex_value(p[1]);
    if (lo < 0) {
      err = "bad hex digit " + describe_char(p[1]) + " in data";
      return LineKind::bad;
    }
    if (n == cap) {
      err = f.fd ? "more than 64 data bytes" : "more than 8 data bytes in a classic frame (CAN FD is ID##<flags>DATA)";
      return LineKind::bad;
    }
    out[n++] = static_cast<std::uint8_t>(hi << 4 | lo);
    p += 2;
  }
  if (f.fd && !valid_length(n, true)) {
    err = std::to_string(n) + " data bytes is not a CAN FD length (0-8, 12, 16, 20, 24, 32, 48, 64)";
    return LineKind::bad;
  }
  f.len = static_cast<std::uint8_t>(n);
  if (p == e) return LineKind::frame;  // candump -L: the data ends the line
  return trailer_ok(p, e, err) ? LineKind::frame : LineKind::bad;
}

class CandumpReader final : public TextLogReader {
 public:
  CandumpReader(std::unique_ptr<LineReader> in, const LogReadOptions& opts)
      : TextLogReader(std::move(in), opts, LogFormat::candump) {}

 protected:
  LineKind parse(std::string_view line, Frame& f) override { return parse_line(line, f, error_); }
  const char* expected() const override { return kExpected; }
};

// Room for the longest line: timestamp, 15-char bus, 8-digit id, "##F", 128 hex digits.
constexpr std::size_t kMaxLine = 200;

// One line as candump -L prints it: lib.c's sprint_canframe after "(%010lu.%06lu) %s ".
char* put_line(char* p, const Frame& f) {
  *p++ = '(';
  p = put_seconds(p, f.t_ns, 6, 10, '0');
  *p++ = ')';
  *p++ = ' ';
  auto bus = f.bus.empty() ? std::string_view("can0") : f.bus.view();
  std::memcpy(p, bus.data(), bus.size());
  p += bus.size();
  *p++ = ' ';
  std::uint32_t id = f.error ? (f.id | 0x20000000u) : f.id;
  int digits = f.error || f.extended ? 8 : 3;
  for (int i = digits - 1; i >= 0; --i) *p++ = kHexUpper[(id >> (4 * i)) & 0xF];
  *p++ = '#';
  if (f.fd) {
    *p++ = '#';
    // FDF (4) is set the way current kernels hand CAN FD frames to candump.
    *p++ = kHexUpper[(f.brs ? 1 : 0) | (f.esi ? 2 : 0) | 4];
  } else if (f.rtr) {
    *p++ = 'R';
    if (f.len > 0) *p++ = kHexUpper[f.len & 0xF];
    return p;
  }
  for (std::size_t i = 0; i < f.len; ++i) {
    *p++ = kHexUpper[f.data[i] >> 4];
    *p++ = kHexUpper[f.data[i] & 0xF];
  }
  return p;
}

class CandumpWriter final : public TextLogWriter {
 public:
  using TextLogWriter::TextLogWriter;
  void write(const Frame& f) override {
    check_write(f);
    char* p = put_line(out_->reserve(kMaxLine), f);
    *p++ = '\n';
    out_->commit(p);
  }
};

}  // namespace

std::string format_candump_line(const Frame& f) {
  check_writable(f);
  char buf[kMaxLine];
  return {buf, put_line(buf, f)};
}

std::optional<Frame> parse_candump_line(std::string_view line, std::string* error) {
  Frame f;
  std::string err;
  switch (parse_line(line, f, err)) {
    case LineKind::frame: return f;
    case LineKind::skip:
    case LineKind::event: err = "empty line"; break;
    case LineKind::bad: break;
  }
  if (error) *error = std::string(kExpected) + ", " + err;
  return std::nullopt;
}

namespace detail {
std::unique_ptr<LogReader> make_candump_reader(std::unique_ptr<LineReader> in, const LogReadOptions& opts) {
  return std::make_unique<CandumpReader>(std::move(in), opts);
}
std::unique_ptr<LogWriter> make_candump_writer(std::unique_ptr<OutFile> out) {
  return std::make_unique<CandumpWriter>(std::move(out));
}
}  // namespace detail

}  // namespace sail::can
