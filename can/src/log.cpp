// Format names, detection and the reader/writer factories, plus the helpers the format
// files share (log_internal.hpp).
#include <chrono>
#include <cstdio>
#include <stdexcept>

#include "log_internal.hpp"

namespace sail::can {

using namespace detail;

std::string_view to_string(LogFormat f) {
  switch (f) {
    case LogFormat::candump: return "candump";
    case LogFormat::libpanda: return "libpanda";
    case LogFormat::asc: return "asc";
    case LogFormat::blf: return "blf";
    case LogFormat::csv: return "csv";
  }
  return "unknown";
}

LogFormat parse_log_format(std::string_view name) {
  for (auto f : {LogFormat::candump, LogFormat::libpanda, LogFormat::asc, LogFormat::blf, LogFormat::csv})
    if (iequals(name, to_string(f))) return f;
  throw std::invalid_argument("unknown log format '" + std::string(name) +
                              "': expected one of candump, libpanda, asc, blf, csv");
}

std::optional<LogFormat> format_from_extension(std::string_view path) {
  auto slash = path.find_last_of('/');
  auto name = slash == std::string_view::npos ? path : path.substr(slash + 1);
  auto dot = name.find_last_of('.');
  if (dot == std::string_view::npos || dot == 0) return std::nullopt;
  auto ext = name.substr(dot + 1);
  if (iequals(ext, "log")) return LogFormat::candump;
  if (iequals(ext, "csv")) return LogFormat::libpanda;
  if (iequals(ext, "asc")) return LogFormat::asc;
  if (iequals(ext, "blf")) return LogFormat::blf;
  return std::nullopt;
}

std::optional<LogFormat> detect_format(std::string_view head) {
  if (head.substr(0, 4) == "LOGG") return LogFormat::blf;  // the BLF file header's signature
  if (head.substr(0, 3) == "\xEF\xBB\xBF") head.remove_prefix(3);  // spreadsheets add a BOM
  while (!head.empty() && (is_blank(head.front()) || head.front() == '\r' || head.front() == '\n'))
    head.remove_prefix(1);
  if (head.empty()) return std::nullopt;
  if (head.front() == '(') return LogFormat::candump;
  if (istarts_with(head, "time,bus") || istarts_with(head, "\"time\",\"bus\"")) return LogFormat::libpanda;
  // libpanda's other column orders (panda's Python loggers put Bus first).
  auto first_line = head.substr(0, head.find('\n'));
  for (std::size_t i = 0; i + 10 <= first_line.size(); ++i)
    if (iequals(first_line.substr(i, 10), "messageid,")) return LogFormat::libpanda;
  if (istarts_with(head, "date ") || istarts_with(head, "base ") || head.substr(0, 2) == "//" ||
      istarts_with(head, "begin triggerblock"))
    return LogFormat::asc;
  return std::nullopt;
}

std::unique_ptr<LogReader> open_log_reader(const std::string& path, const LogReadOptions& opts) {
  if (opts.format == LogFormat::csv)
    throw std::invalid_argument("reading the decoded CSV format is not supported: it is an output of "
                                "sail-can convert --dbc; read the raw log (candump, libpanda, asc or blf) instead");
  auto in = LineReader::open(path);
  LogFormat format = LogFormat::candump;
  if (opts.format) {
    format = *opts.format;
  } else {
    auto head = in->peek(4096);
    auto by_ext = format_from_extension(path);
    if (auto found = detect_format(head)) {
      format = *found;
    } else if (trim(head).find_first_not_of("\r\n") == std::string_view::npos) {
      // Nothing to read, so any format reads it correctly as empty.
      format = by_ext && *by_ext != LogFormat::csv ? *by_ext : LogFormat::candump;
    } else if (by_ext == LogFormat::candump || by_ext == LogFormat::asc || by_ext == LogFormat::blf) {
      // The name is a hint and a damaged first line should not hide the good ones: the
      // reader reports the bad lines one by one.
      format = *by_ext;
    } else {
      throw std::runtime_error("cannot tell the log format of '" + path +
                               "' from its first line " + quote(head.substr(0, head.find('\n'))) +
                               ": expected '(' of candump -L, a 'Time,Bus,MessageID,Message,MessageLength' "
                               "libpanda header, an ASC 'date'/'base' header or a BLF 'LOGG' file header; name the format explicitly");
    }
  }
  switch (format) {
    case LogFormat::candump: return make_candump_reader(std::move(in), opts);
    case LogFormat::libpanda: return make_libpanda_reader(std::move(in), opts);
    case LogFormat::asc: return make_asc_reader(std::move(in), opts);
    case LogFormat::blf: return make_blf_reader(std::move(in), opts);
    case LogFormat::csv: break;
  }
  throw std::invalid_argument("reading the decoded CSV format is not supported");
}

std::unique_ptr<LogWriter> open_log_writer(const std::string& path, LogFormat format) {
  if (format == LogFormat::csv)
    throw std::invalid_argument("the decoded CSV format needs a DBC to decode frames into signals: use "
                                "sail-can convert --dbc FILE (make_decoded_csv_writer in codec.hpp)");
  // BLF patches its file header on close, so it opens (and checks) a seekable file itself.
  if (format == LogFormat::blf) return make_blf_writer(path);
  auto out = OutFile::open(path);
  switch (format) {
    case LogFormat::candump: return make_candump_writer(std::move(out));
    case LogFormat::libpanda: return make_libpanda_writer(std::move(out));
    case LogFormat::asc: return make_asc_writer(std::move(out));
    case LogFormat::blf:
    case LogFormat::csv: break;
  }
  throw std::invalid_argument("unknown log format");
}

std::string describe_repairs(const LogReadStats& s) {
  std::string out;
  for (const auto& [kind, n] : s.repairs) {
    if (!out.empty()) out += ", ";
    out += std::to_string(n) + " " + kind;
  }
  return out;
}

namespace detail {

std::string describe_char(char c) {
  auto u = static_cast<unsigned char>(c);
  if (u >= 0x20 && u < 0x7F) return std::string("'") + c + "'";
  char buf[16];
  std::snprintf(buf, sizeof buf, "byte 0x%02X", u);
  return buf;
}

std::string quote(std::string_view s, std::size_t max) {
  std::string out = "'";
  for (std::size_t i = 0; i < s.size() && i < max; ++i) {
    auto u = static_cast<unsigned char>(s[i]);
    if (u >= 0x20 && u < 0x7F) {
      out += s[i];
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", u);
      out += buf;
    }
  }
  if (s.size() > max) out += "...";
  out += "'";
  return out;
}

namespace {
constexpr std::uint64_t kPow10[] = {1,      10,      100,      1000,      10000,
                                    100000, 1000000, 10000000, 100000000, 1000000000};
// The largest whole second count whose nanoseconds still fit an int64.
constexpr std::uint64_t kMaxSeconds = 9223372035;
}  // namespace

const char* parse_seconds(std::string_view s, std::int64_t& ns) {
  std::size_t i = 0;
  bool negative = false;
  if (i < s.size() && s[i] == '-') {
    negative = true;
    ++i;
  }
  if (i == s.size() || !is_digit(s[i])) return "expected seconds, digits";
  std::uint64_t sec = 0;
  for (; i < s.size() && is_digit(s[i]); ++i) {
    sec = sec * 10 + static_cast<std::uint64_t>(s[i] - '0');
    if (sec > kMaxSeconds) return "seconds out of range";
  }
  std::uint64_t frac = 0;
  int decimals = 0;
  if (i < s.size() && s[i] == '.') {
    ++i;
    if (i == s.size() || !is_digit(s[i])) return "expected digits after the decimal point";
    for (; i < s.size() && is_digit(s[i]); ++i) {
      if (decimals < 9) {
        frac = frac * 10 + static_cast<std::uint64_t>(s[i] - '0');
        ++decimals;
      }
    }
  }
  if (i != s.size()) return "seconds must be digits with an optional decimal point";
  auto v = static_cast<std::int64_t>(sec * 1000000000u + frac * kPow10[9 - decimals]);
  ns = negative ? -v : v;
  return nullptr;
}

bool parse_uint(std::string_view s, std::uint64_t& v) {
  if (s.empty() || s.size() > 19) return false;
  std::uint64_t r = 0;
  for (char c : s) {
    if (!is_digit(c)) return false;
    r = r * 10 + static_cast<std::uint64_t>(c - '0');
  }
  v = r;
  return true;
}

bool parse_hex_uint(std::string_view s, std::uint64_t& v) {
  if (s.empty() || s.size() > 16) return false;
  std::uint64_t r = 0;
  for (char c : s) {
    int h = hex_value(c);
    if (h < 0) return false;
    r = r << 4 | static_cast<std::uint64_t>(h);
  }
  v = r;
  return true;
}

char* put_uint_padded(char* p, std::uint64_t v, int width, char pad) {
  char tmp[20];
  int n = 0;
  do {
    tmp[n++] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v != 0);
  for (int i = n; i < width; ++i) *p++ = pad;
  while (n > 0) *p++ = tmp[--n];
  return p;
}

char* put_uint(char* p, std::uint64_t v) { return put_uint_padded(p, v, 0, ' '); }

char* put_seconds(char* p, std::int64_t ns, int decimals, int width, char pad) {
  bool negative = ns < 0;
  std::uint64_t mag = negative ? 0 - static_cast<std::uint64_t>(ns) : static_cast<std::uint64_t>(ns);
  std::uint64_t sec = mag / 1000000000u;
  std::uint64_t frac = (mag % 1000000000u) / kPow10[9 - decimals];
  if (negative) {
    // The sign goes before the padding zeros, as printf("%0*lld") places it.
    char tmp[24];
    char* e = put_uint(tmp, sec);
    int digits = static_cast<int>(e - tmp);
    if (pad == '0') {
      *p++ = '-';
      for (int i = digits + 1; i < width; ++i) *p++ = '0';
    } else {
      for (int i = digits + 1; i < width; ++i) *p++ = ' ';
      *p++ = '-';
    }
    for (char* q = tmp; q < e; ++q) *p++ = *q;
  } else {
    p = put_uint_padded(p, sec, width, pad);
  }
  *p++ = '.';
  return put_uint_padded(p, frac, decimals, '0');
}

BusNumbering::BusNumbering(std::string_view default_bus) {
  std::size_t digits = 0;
  while (digits < default_bus.size() && digits < 18 && is_digit(default_bus[default_bus.size() - 1 - digits]))
    ++digits;
  prefix_ = std::string(default_bus.substr(0, default_bus.size() - digits));
  if (digits > 0) parse_uint(default_bus.substr(default_bus.size() - digits), base_);
}

const BusName& BusNumbering::name(std::uint64_t index) {
  auto make = [&](BusName& out) {
    char buf[24];
    char* e = put_uint(buf, base_ + index);
    std::string s = prefix_;
    s.append(buf, e);
    out.assign(s);
  };
  if (index < cache_.size()) {
    if (!cached_[index]) {
      make(cache_[index]);
      cached_[index] = true;
    }
    return cache_[index];
  }
  make(scratch_);
  return scratch_;
}

std::optional<std::uint64_t> bus_number(const BusName& bus) {
  auto v = bus.view();
  std::size_t digits = 0;
  while (digits < v.size() && digits < 18 && is_digit(v[v.size() - 1 - digits])) ++digits;
  if (digits == 0) return std::nullopt;
  std::uint64_t n = 0;
  parse_uint(v.substr(v.size() - digits), n);
  return n;
}

namespace {
constexpr const char* kMonths[] = {"Jan", "Feb", "Mar", "Apr", "May", "Jun",
                                   "Jul", "Aug", "Sep", "Oct", "Nov", "Dec"};
constexpr const char* kWeekdays[] = {"Sun", "Mon", "Tue", "Wed", "Thu", "Fri", "Sat"};

// 1..12 for English or German month names (CANoe writes the machine's locale), else 0.
unsigned month_number(std::string_view t) {
  if (t.size() < 3) return 0;
  if (istarts_with(t, "m\xC3\xA4r") || istarts_with(t, "m\xE4r") || istarts_with(t, "mrz")) return 3;
  auto p = t.substr(0, 3);
  for (unsigned i = 0; i < 12; ++i)
    if (iequals(p, kMonths[i])) return i + 1;
  if (iequals(p, "mai")) return 5;
  if (iequals(p, "okt")) return 10;
  if (iequals(p, "dez")) return 12;
  return 0;
}
}  // namespace

std::optional<std::int64_t> parse_asc_date(std::string_view text) {
  Tokens tok(text);
  auto t = tok.next();
  unsigned month = month_number(t);
  if (month == 0) month = month_number(tok.next());  // the first was the weekday
  if (month == 0) return std::nullopt;
  std::uint64_t day = 0;
  if (!parse_uint(tok.next(), day) || day < 1 || day > 31) return std::nullopt;
  auto clock = tok.next();
  if (clock.size() < 8 || clock[2] != ':' || clock[5] != ':') return std::nullopt;
  std::uint64_t hh = 0, mm = 0;
  std::int64_t ss_ns = 0;
  if (!parse_uint(clock.substr(0, 2), hh) || !parse_uint(clock.substr(3, 2), mm) ||
      parse_seconds(clock.substr(6), ss_ns) != nullptr || hh > 23 || mm > 59 || ss_ns >= 61'000'000'000)
    return std::nullopt;
  auto next = tok.next();
  if (iequals(next, "am") || iequals(next, "pm")) {
    if (hh < 1 || hh > 12) return std::nullopt;
    hh = hh % 12 + (iequals(next, "pm") ? 12 : 0);
    next = tok.next();
  }
  std::uint64_t year = 0;
  // Nanoseconds since 1970 in an int64 reach 1677-09 to 2262-04: refuse years beyond.
  if (!parse_uint(next, year) || year < 1678 || year > 2261) return std::nullopt;
  // Day 29 to 31 of a shorter month counts on into the next one: sys_days of y/m/1 plus the days.
  const std::chrono::year_month_day date{std::chrono::year{static_cast<int>(year)}, std::chrono::month{month},
                                         std::chrono::day{static_cast<unsigned>(day)}};
  const std::int64_t days = std::chrono::sys_days{date}.time_since_epoch().count();
  std::int64_t secs = days * 86400 + static_cast<std::int64_t>(hh * 3600 + mm * 60);
  return secs * 1'000'000'000 + ss_ns;
}

std::string format_asc_date(std::int64_t seconds) {
  const std::chrono::sys_seconds t{std::chrono::seconds{seconds}};
  const auto day = std::chrono::floor<std::chrono::days>(t);
  const std::chrono::year_month_day date{day};
  const std::chrono::hh_mm_ss hms{t - day};
  char buf[64];
  std::snprintf(buf, sizeof buf, "%s %s %2u %02d:%02d:%02d %lld", kWeekdays[std::chrono::weekday{day}.c_encoding()],
                kMonths[unsigned{date.month()} - 1], unsigned{date.day()}, static_cast<int>(hms.hours().count()),
                static_cast<int>(hms.minutes().count()), static_cast<int>(hms.seconds().count()),
                static_cast<long long>(int{date.year()}));
  return buf;
}

TextLogReader::TextLogReader(std::unique_ptr<LineReader> in, const LogReadOptions& opts, LogFormat format)
    : opts_(opts), in_(std::move(in)), format_(format) {}

void TextLogReader::report(std::string message) {
  LogError e{in_->source(), in_->line_number(), std::move(message)};
  if (opts_.strict) throw LogFormatError(std::move(e));
  ++stats_.bad_lines;
  if (opts_.on_error) opts_.on_error(e);
}

void TextLogReader::warn_repaired(const char* kind, std::string message) {
  ++stats_.repaired;
  ++stats_.repairs[kind];
  if (opts_.on_warning) opts_.on_warning(LogError{in_->source(), in_->line_number(), std::move(message)});
}

std::optional<Frame> TextLogReader::next() {
  std::string_view line;
  for (;;) {
    auto r = in_->next(line);
    if (r == LineReader::Result::end) return std::nullopt;
    ++stats_.lines;
    if (r == LineReader::Result::too_long) {
      report(std::string(expected()) + ", line longer than " + std::to_string(in_->max_line()) +
             " bytes (skipped unread)");
      continue;
    }
    Frame f;
    switch (parse(line, f)) {
      case LineKind::frame:
        ++stats_.frames;
        return f;
      case LineKind::skip:
        ++stats_.skipped;
        break;
      case LineKind::event:
        ++stats_.skipped;
        ++stats_.events_skipped;
        break;
      case LineKind::bad:
        report(std::string(expected()) + ", " + error_);
        break;
    }
  }
}

void check_writable(const Frame& f) {
  if (f.len > (f.fd ? kMaxFdLen : kMaxClassicLen))
    throw std::invalid_argument("cannot write a frame of " + std::to_string(f.len) + " bytes: " +
                                (f.fd ? "CAN FD holds at most 64" : "classic CAN holds at most 8"));
  // Error frames keep their class bits in the id, which may exceed 11 bits.
  if (f.error ? f.id > kMaxExtendedId : (f.extended ? f.id > kMaxExtendedId : f.id > kMaxStandardId))
    throw std::invalid_argument("cannot write " + std::string(f.extended || f.error ? "29" : "11") +
                                "-bit id " + std::to_string(f.id) + ": out of range");
  if (f.fd && f.rtr) throw std::invalid_argument("cannot write a CAN FD frame with RTR: CAN FD has no remote frames");
}

}  // namespace detail
}  // namespace sail::can
