// Vector ASC logs: a "date"/"base" header, then one event a line, e.g.
//    0.002000 1  343             Rx   d 8 00 11 22 33 44 55 66 77
//    0.003000 CANFD   1 Rx        123      1 0 9 12 00 11 ... <duration> <length> <flags> ...
// Only frames are read; other events (statistics, chip status, error frames, markers)
// are skipped. The writer lays lines out column for column as can-utils log2asc does.
#include <cstring>

#include "log_internal.hpp"

namespace sail::can {

using namespace detail;

namespace {

constexpr const char* kAscExpected = "expected an ASC event '<time> <channel> <id>[x] Rx|Tx d <dlc> <bytes>'";

// Bits of the CANFD line's Flags field.
constexpr std::uint64_t kAscRtr = 0x10;
constexpr std::uint64_t kAscEdl = 0x1000;

class AscReader final : public TextLogReader {
 public:
  AscReader(std::unique_ptr<LineReader> in, const LogReadOptions& opts)
      : TextLogReader(std::move(in), opts, LogFormat::asc), buses_(opts.default_bus) {}

 protected:
  const char* expected() const override { return kAscExpected; }

  LineKind parse(std::string_view line, Frame& f) override {
    if (line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);
    auto s = trim(line);
    if (s.empty()) return LineKind::skip;
    if (is_digit(s[0]) || (s[0] == '-' && s.size() > 1 && is_digit(s[1]))) return parse_event(s, f);
    return parse_header(s);
  }

 private:
  LineKind parse_header(std::string_view s) {
    if (s.substr(0, 2) == "//") return LineKind::skip;
    Tokens tok(s);
    auto word = tok.next();
    if (iequals(word, "date")) return take_date(trim(tok.rest()), "date");
    if (iequals(word, "base")) {
      auto b = tok.next();
      if (!iequals(b, "hex") && !iequals(b, "dec")) {
        error_ = "expected 'base hex' or 'base dec', got " + quote(b);
        return LineKind::bad;
      }
      decimal_ = iequals(b, "dec");
      if (iequals(tok.next(), "timestamps")) relative_ = iequals(tok.next(), "relative");
      return LineKind::skip;
    }
    if (iequals(word, "begin") && iequals(tok.next(), "triggerblock")) {
      // The trigger block's date wins over the header's, as python-can reads it:
      // python-can's writer stamps the header with the time of writing and the
      // block with the first frame's time, which the offsets count from. A block
      // without a date keeps the header's.
      auto rest = trim(tok.rest());
      return rest.empty() ? LineKind::skip : take_date(rest, "Begin Triggerblock");
    }
    if (iequals(word, "end") || iequals(word, "internal") || iequals(word, "no")) return LineKind::skip;
    error_ = "not an ASC header ('date', 'base', 'Begin Triggerblock', '//') nor an event: " + quote(s);
    return LineKind::bad;
  }

  // A date the stamps count from; one that does not parse would leave them counting from
  // 1970 without a word, so it is a bad line.
  LineKind take_date(std::string_view text, const char* what) {
    if (auto d = parse_asc_date(text)) {
      base_ns_ = *d;
      return LineKind::skip;
    }
    error_ = std::string("bad date ") + quote(text) + " after '" + what +
             "': expected e.g. 'Fri Jul 10 06:17:32 2015' (years 1678-2261); the stamps would count from 1970";
    return LineKind::bad;
  }

  // Markers every measurement has ("Start of measurement", logging triggers): nothing
  // to check, so skipped like a header.
  static bool marker_word(std::string_view w) {
    for (const char* k : {"Start", "Stop", "Log", "Marker"})
      if (iequals(w, k)) return true;
    return false;
  }
  // Events with a stamp that hold no frame, by their first word after the time
  // ("CAN 1 Status:...", "SV: ...", other buses' records): counted as events.
  static bool known_event_word(std::string_view w) {
    for (const char* k : {"CAN", "SV:", "EV:", "TFS:", "LIN", "Li", "FR", "ETH", "MOST", "J1939TP"})
      if (iequals(w, k)) return true;
    return false;
  }
  // After a channel number: error frames and statistics.
  static bool known_channel_event(std::string_view w) {
    return iequals(w, "ErrorFrame") || istarts_with(w, "Statistic") || istarts_with(w, "Status") ||
           istarts_with(w, "ChipStat");
  }

  // Ids are hex or decimal as the header says; a trailing x marks 29 bits.
  bool parse_id(std::string_view t, Frame& f) {
    bool ext = !t.empty() && (t.back() == 'x' || t.back() == 'X');
    if (ext) t.remove_suffix(1);
    std::uint64_t id = 0;
    if (!(decimal_ ? parse_uint(t, id) : parse_hex_uint(t, id)) || id > (ext ? kMaxExtendedId : kMaxStandardId)) {
      error_ = "bad id " + quote(t) + (ext ? ": expected up to 1FFFFFFF then 'x'" : ": expected an 11-bit id up to 7FF");
      return false;
    }
    f.id = static_cast<std::uint32_t>(id);
    f.extended = ext;
    return true;
  }

  bool parse_number(std::string_view t, std::uint64_t& v, bool hex) {
    return hex ? parse_hex_uint(t, v) : parse_uint(t, v);
  }

  bool parse_bytes(Tokens& tok, Frame& f, std::size_t n, const char* after) {
    for (std::size_t i = 0; i < n; ++i) {
      auto b = tok.next();
      std::uint64_t v = 0;
      if (b.empty()) {
        error_ = "expected " + std::to_string(n) + " data bytes after " + after + ", got " + std::to_string(i);
        return false;
      }
      if (!parse_number(b, v, !decimal_) || v > 255) {
        error_ = "bad data byte " + quote(b) + (decimal_ ? ": expected 0-255" : ": expected two hex digits");
        return false;
      }
      f.data[i] = static_cast<std::uint8_t>(v);
    }
    f.len = static_cast<std::uint8_t>(n);
    return true;
  }

  LineKind parse_event(std::string_view s, Frame& f) {
    Tokens tok(s);
    auto ts = tok.next();
    std::int64_t t = 0;
    if (const char* why = parse_seconds(ts, t)) {
      error_ = "bad time " + quote(ts) + ": " + why;
      return LineKind::bad;
    }
    // Relative stamps count from the event before, whatever kind it was.
    std::int64_t at = 0;
    if (__builtin_add_overflow(relative_ && started_ ? last_ns_ : base_ns_, t, &at)) {
      error_ = "time out of range: " + quote(ts) + " from " + (relative_ && started_ ? "the event before" : "the date") +
               " falls outside the years 1677-2262";
      return LineKind::bad;
    }
    last_ns_ = at;
    started_ = true;
    f.t_ns = at;

    auto channel = tok.next();
    if (iequals(channel, "CANFD")) return parse_fd(tok, f);
    std::uint64_t ch = 0;
    if (!parse_uint(channel, ch)) {
      if (marker_word(channel)) return LineKind::skip;
      if (known_event_word(channel)) return LineKind::event;
      error_ = "bad channel " + quote(channel) + ": expected a channel number (or CANFD, or a known event)";
      return LineKind::bad;
    }
    auto id = tok.next();
    if (known_channel_event(id)) return LineKind::event;
    auto dir = tok.next();
    if (!iequals(dir, "Rx") && !iequals(dir, "Tx")) {
      error_ = "expected Rx or Tx after the id, got " + quote(dir);
      return LineKind::bad;
    }
    if (!parse_id(id, f)) return LineKind::bad;
    f.bus = buses_.name(ch > 0 ? ch - 1 : 0);

    auto kind = tok.next();
    if (kind == "d" || kind == "D") {
      auto dlc_text = tok.next();
      std::uint64_t dlc = 0;
      if (!parse_number(dlc_text, dlc, !decimal_) || dlc > 15) {
        error_ = "bad DLC " + quote(dlc_text) + " after 'd': expected 0-8";
        return LineKind::bad;
      }
      std::size_t n = dlc_to_len(static_cast<std::uint8_t>(dlc), false);
      return parse_bytes(tok, f, n, "'d <dlc>'") ? LineKind::frame : LineKind::bad;
    }
    if (kind == "r" || kind == "R") {
      f.rtr = true;
      Tokens ahead = tok;
      std::uint64_t dlc = 0;
      if (parse_number(ahead.next(), dlc, !decimal_) && dlc <= 15)
        f.len = static_cast<std::uint8_t>(dlc_to_len(static_cast<std::uint8_t>(dlc), false));
      return LineKind::frame;
    }
    error_ = "expected 'd <dlc> <bytes>' or 'r [<dlc>]' after the direction, got " + quote(kind);
    return LineKind::bad;
  }

  // <channel> <dir> <id>[x] [<name>] <brs> <esi> <dlc> <length> <bytes> <duration>
  // <bit count> <flags> <crc> <bit timings...>
  LineKind parse_fd(Tokens& tok, Frame& f) {
    auto channel = tok.next();
    std::uint64_t ch = 0;
    if (!parse_uint(channel, ch)) {
      error_ = "expected the channel number after CANFD, got " + quote(channel);
      return LineKind::bad;
    }
    auto dir = tok.next();
    if (!iequals(dir, "Rx") && !iequals(dir, "Tx")) {
      error_ = "expected Rx or Tx after the CAN FD channel, got " + quote(dir);
      return LineKind::bad;
    }
    auto id = tok.next();
    if (iequals(id, "ErrorFrame")) return LineKind::event;
    if (!parse_id(id, f)) return LineKind::bad;
    f.bus = buses_.name(ch > 0 ? ch - 1 : 0);
    auto brs = tok.next();
    if (brs != "0" && brs != "1") brs = tok.next();  // that was the symbolic name
    auto esi = tok.next();
    auto dlc_text = tok.next();
    auto len_text = tok.next();
    std::uint64_t dlc = 0, len = 0;
    if ((brs != "0" && brs != "1") || (esi != "0" && esi != "1")) {
      error_ = "expected BRS and ESI as 0 or 1 after the CAN FD id, got " + quote(brs) + " " + quote(esi);
      return LineKind::bad;
    }
    if (!parse_hex_uint(dlc_text, dlc) || dlc > 15 || !parse_uint(len_text, len) || len > kMaxFdLen) {
      error_ = "expected the DLC (hex 0-f) and the data length (0-64), got " + quote(dlc_text) + " " + quote(len_text);
      return LineKind::bad;
    }
    if (!parse_bytes(tok, f, len, "the CAN FD data length")) return LineKind::bad;
    tok.next();  // message duration
    tok.next();  // bit count
    std::uint64_t flags = 0;
    bool have_flags = parse_hex_uint(tok.next(), flags);
    // Without the Flags field there is nothing to say the line holds a classic frame.
    f.fd = !have_flags || (flags & kAscEdl);
    if (f.fd) {
      f.brs = brs == "1";
      f.esi = esi == "1";
      if (!valid_length(f.len, true)) {
        error_ = std::to_string(f.len) + " data bytes is not a CAN FD length (0-8, 12, 16, 20, 24, 32, 48, 64)";
        return LineKind::bad;
      }
    } else if (flags & kAscRtr) {
      f.rtr = true;
      f.len = static_cast<std::uint8_t>(dlc_to_len(static_cast<std::uint8_t>(dlc), false));
    } else if (f.len > kMaxClassicLen) {
      error_ = "classic frame (no EDL flag) with " + std::to_string(f.len) + " data bytes";
      return LineKind::bad;
    }
    return LineKind::frame;
  }

  BusNumbering buses_;
  std::int64_t base_ns_ = 0;
  std::int64_t last_ns_ = 0;
  bool started_ = false;  // an event was seen, so relative stamps count from last_ns_
  bool relative_ = false;
  bool decimal_ = false;
};

constexpr std::size_t kAscMaxLine = 512;

char* put_spaces(char* p, int n) {
  for (int i = 0; i < n; ++i) *p++ = ' ';
  return p;
}

char* put_hex_id(char* p, const Frame& f) {
  char tmp[8];
  int n = 0;
  std::uint32_t id = f.id;
  do {
    tmp[n++] = kHexUpper[id & 0xF];
    id >>= 4;
  } while (id != 0);
  while (n > 0) *p++ = tmp[--n];
  return p;
}

class AscWriter final : public TextLogWriter {
 public:
  using TextLogWriter::TextLogWriter;
  ~AscWriter() override {
    try {
      close();
    } catch (...) {
      // Reported only through an explicit close().
    }
  }

  void write(const Frame& f) override {
    check_write(f);
    if (!header_) write_header(f.t_ns);
    std::uint64_t channel = bus_number(f.bus).value_or(0) + 1;
    char* const start = out_->reserve(kAscMaxLine);
    char* p = put_seconds(start, f.t_ns - base_ns_, 6, 4, ' ');
    *p++ = ' ';
    if (f.fd) {
      std::memcpy(p, "CANFD ", 6);
      p = put_uint_padded(p + 6, channel, 3, ' ');
      std::memcpy(p, " Rx   ", 6);
      p += 6;
      char id[12];
      char* e = put_hex_id(id, f);
      p = put_spaces(p, 8 - static_cast<int>(e - id));
      std::memcpy(p, id, static_cast<std::size_t>(e - id));
      p += e - id;
      *p++ = f.extended ? 'x' : ' ';
      p = put_spaces(p, 34);  // where a symbolic name would go
      *p++ = f.brs ? '1' : '0';
      *p++ = ' ';
      *p++ = f.esi ? '1' : '0';
      *p++ = ' ';
      *p++ = kHexLower[len_to_dlc(f.len)];
      *p++ = ' ';
      p = put_uint_padded(p, f.len, 2, ' ');
      p = put_data(p, f);
      // log2asc's placeholder duration and bit count, then the flags: EDL, BRS, ESI.
      std::memcpy(p, "   130000  130 ", 15);
      p += 15;
      std::uint32_t flags = 0x1000u | (f.brs ? 0x2000u : 0u) | (f.esi ? 0x4000u : 0u);
      char fl[8];
      int n = 0;
      do {
        fl[n++] = kHexUpper[flags & 0xF];
        flags >>= 4;
      } while (flags != 0);
      p = put_spaces(p, 8 - n);
      while (n > 0) *p++ = fl[--n];
      std::memcpy(p, " 0 0 0 0 0", 10);
      p += 10;
    } else {
      char* col = p;
      p = put_uint(p, channel);
      p = put_spaces(p, 2 - static_cast<int>(p - col));
      *p++ = ' ';
      if (f.error) {
        std::memcpy(p, "ErrorFrame", 10);
        p += 10;
      } else {
        col = p;
        p = put_hex_id(p, f);
        if (f.extended) *p++ = 'x';
        p = put_spaces(p, 15 - static_cast<int>(p - col));
        std::memcpy(p, " Rx   ", 6);
        p += 6;
        *p++ = f.rtr ? 'r' : 'd';
        *p++ = ' ';
        p = put_uint(p, f.len);
        if (!f.rtr) p = put_data(p, f);
      }
    }
    *p++ = '\n';
    out_->commit(p);
  }

 private:
  void finish() override {
    if (!header_) write_header(0);
    out_->write("End TriggerBlock\n");
  }

  static char* put_data(char* p, const Frame& f) {
    for (std::size_t i = 0; i < f.len; ++i) {
      *p++ = ' ';
      *p++ = kHexUpper[f.data[i] >> 4];
      *p++ = kHexUpper[f.data[i] & 0xF];
    }
    return p;
  }

  // Offsets count from the first frame's whole second, so the date line plus each
  // offset gives the exact time back.
  void write_header(std::int64_t first_ns) {
    std::int64_t sec = first_ns >= 0 ? first_ns / 1'000'000'000 : -((-first_ns + 999'999'999) / 1'000'000'000);
    base_ns_ = sec * 1'000'000'000;
    std::string date = format_asc_date(sec);
    out_->write("date " + date + "\nbase hex  timestamps absolute\nno internal events logged\nBegin Triggerblock " +
                date + "\n");
    header_ = true;
  }

  bool header_ = false;
  std::int64_t base_ns_ = 0;
};

}  // namespace

namespace detail {
std::unique_ptr<LogReader> make_asc_reader(std::unique_ptr<LineReader> in, const LogReadOptions& opts) {
  return std::make_unique<AscReader>(std::move(in), opts);
}
std::unique_ptr<LogWriter> make_asc_writer(std::unique_ptr<OutFile> out) {
  return std::make_unique<AscWriter>(std::move(out));
}
}  // namespace detail

}  // namespace sail::can
