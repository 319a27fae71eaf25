// sail-can decode: a log through a DBC to JSON lines, wide CSV or text.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <algorithm>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>

#include "sail/can/codec.hpp"
#include "sail/text/json.hpp"

#include "sail_can.hpp"

namespace sail::can_tool {

namespace {

// Exact decimal seconds from integer nanoseconds (microseconds when that is exact).
std::size_t append_seconds(char* out, std::int64_t t_ns) {
  char* p = out;
  if (t_ns < 0) *p++ = '-';
  std::uint64_t mag = t_ns < 0 ? 0 - static_cast<std::uint64_t>(t_ns) : static_cast<std::uint64_t>(t_ns);
  std::uint64_t s = mag / 1000000000u, ns = mag % 1000000000u;
  char digits[24];
  int n = 0;
  do digits[n++] = static_cast<char>('0' + s % 10), s /= 10;
  while (s);
  while (n) *p++ = digits[--n];
  *p++ = '.';
  int decimals = ns % 1000 == 0 ? 6 : 9;
  if (decimals == 6) ns /= 1000;
  for (int i = decimals - 1; i >= 0; --i) p[i] = static_cast<char>('0' + ns % 10), ns /= 10;
  return static_cast<std::size_t>(p + decimals - out);
}

using sail::text::append_json_string;

// A signal's value as text: its label, the exact raw integer when the scaling is the
// identity (so 64-bit values survive), else the shortest round-trip double.
void append_value(std::string& out, const Signal& s, double value, std::int64_t raw, bool choices, bool json) {
  if (choices && !s.is_float()) {
    if (const std::string* label = s.choice(raw)) {
      if (json) append_json_string(out, *label);
      else out += *label;
      return;
    }
  }
  if (!s.is_float() && s.factor == 1.0 && s.offset == 0.0) {
    char buf[32];
    int n = s.is_signed || raw >= 0
                ? std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(raw))
                : std::snprintf(buf, sizeof buf, "%llu", static_cast<unsigned long long>(raw));
    out.append(buf, static_cast<std::size_t>(n));
    return;
  }
  if (json && !std::isfinite(value)) {
    out += "null";
    return;
  }
  char buf[32];
  out.append(buf, append_number(buf, value));
}

class Output {
 public:
  explicit Output(const std::string& path) {
    if (path.empty() || path == "-") {
      f_ = stdout;
    } else {
      f_ = std::fopen(path.c_str(), "wb");
      if (!f_) throw std::runtime_error(path + ": cannot open for writing: " + std::strerror(errno));
      owned_ = true;
    }
    std::setvbuf(f_, nullptr, _IOFBF, 1 << 20);
  }
  ~Output() {
    if (owned_) std::fclose(f_);
    else std::fflush(f_);
  }
  void write(const std::string& s) { std::fwrite(s.data(), 1, s.size(), f_); }

 private:
  std::FILE* f_ = nullptr;
  bool owned_ = false;
};

// Frames held on disk between decode --format csv's two passes (the first learns which
// messages the log carries, for the header): constant memory whatever the log's length.
// A record: t_ns (8), id (4), flags (1), len (1), bus index (2), data (len).
class FrameSpool {
 public:
  FrameSpool() : f_(std::tmpfile()) {
    if (!f_) throw std::runtime_error(std::string("cannot create a temporary file: ") + std::strerror(errno));
    buf_.resize(kBuffer);
  }
  ~FrameSpool() { std::fclose(f_); }
  FrameSpool(const FrameSpool&) = delete;
  FrameSpool& operator=(const FrameSpool&) = delete;

  // Records go through our own buffer: a stdio call per field costs more than the decode.
  void put(const Frame& fr) {
    if (len_ + kRecordMax > buf_.size()) spill();
    unsigned char* rec = buf_.data() + len_;
    std::uint16_t bus = bus_index(fr.bus);
    std::memcpy(rec, &fr.t_ns, 8);
    std::memcpy(rec + 8, &fr.id, 4);
    rec[12] = static_cast<unsigned char>(fr.extended | fr.rtr << 1 | fr.error << 2 | fr.fd << 3 | fr.brs << 4 | fr.esi << 5);
    rec[13] = fr.len;
    std::memcpy(rec + 14, &bus, 2);
    std::memcpy(rec + 16, fr.data.data(), fr.len);
    len_ += 16u + fr.len;
  }
  void rewind() {
    spill();
    if (std::fflush(f_) != 0 || std::fseek(f_, 0, SEEK_SET) != 0)
      throw std::runtime_error(std::string("cannot read back the temporary file: ") + std::strerror(errno));
    pos_ = len_ = 0;
  }
  // The next frame into `fr`, reused from call to call (a fresh Frame per record would
  // clear 64 data bytes each time); false at the end.
  bool next(Frame& fr) {
    if (len_ - pos_ < kRecordMax && !eof_) refill();
    if (pos_ == len_) return false;
    const unsigned char* rec = buf_.data() + pos_;
    if (len_ - pos_ < 16) damaged();
    const std::uint8_t before = fr.len;
    std::uint16_t bus = 0;
    std::memcpy(&fr.t_ns, rec, 8);
    std::memcpy(&fr.id, rec + 8, 4);
    fr.extended = rec[12] & 1, fr.rtr = rec[12] & 2, fr.error = rec[12] & 4;
    fr.fd = rec[12] & 8, fr.brs = rec[12] & 16, fr.esi = rec[12] & 32;
    fr.len = rec[13];
    std::memcpy(&bus, rec + 14, 2);
    if (fr.len > kMaxFdLen || bus >= buses_.size() || len_ - pos_ < 16u + fr.len) damaged();
    std::memcpy(fr.data.data(), rec + 16, fr.len);
    if (before > fr.len) std::memset(fr.data.data() + fr.len, 0, before - fr.len);  // as a fresh frame
    if (bus != bus_out_) fr.bus = buses_[bus], bus_out_ = bus;
    pos_ += 16u + fr.len;
    return true;
  }

 private:
  static constexpr std::size_t kBuffer = 1 << 20, kRecordMax = 16 + kMaxFdLen;
  [[noreturn]] static void damaged() { throw std::runtime_error("the temporary file of frames is damaged"); }
  void spill() {
    if (len_ && std::fwrite(buf_.data(), 1, len_, f_) != len_)
      throw std::runtime_error(std::string("cannot write the temporary file: ") + std::strerror(errno));
    len_ = 0;
  }
  void refill() {
    std::memmove(buf_.data(), buf_.data() + pos_, len_ - pos_);
    len_ -= pos_;
    pos_ = 0;
    std::size_t got = std::fread(buf_.data() + len_, 1, buf_.size() - len_, f_);
    if (got == 0) eof_ = true;
    len_ += got;
  }
  std::uint16_t bus_index(const BusName& b) {
    if (!buses_.empty() && buses_[last_] == b) return last_;
    for (std::size_t i = 0; i < buses_.size(); ++i)
      if (buses_[i] == b) return last_ = static_cast<std::uint16_t>(i);
    if (buses_.size() == 0xFFFF) throw std::runtime_error("more than 65535 bus names in one log");
    buses_.push_back(b);
    return last_ = static_cast<std::uint16_t>(buses_.size() - 1);
  }
  std::FILE* f_;
  std::vector<unsigned char> buf_;
  std::size_t len_ = 0, pos_ = 0;  // writing: bytes held; reading: the window [pos_, len_)
  bool eof_ = false;
  std::vector<BusName> buses_;
  std::uint16_t last_ = 0;
  std::uint32_t bus_out_ = 0x10000;  // the bus index next() last set (none yet)
};

}  // namespace

int run_decode(const DecodeArgs& a) {
  Codec codec(load_dbcs(a.dbcs, a.strict));
  auto reader = open_log_reader(a.input, read_options(a.strict, a.input_format));
  std::uint64_t unknown = 0, short_frames = 0, decoded = 0;
  std::set<std::string> only(a.messages.begin(), a.messages.end());
  for (const auto& n : only)
    if (!codec.find(n)) throw UsageError("--messages: no message named " + n + " in " + dbc_names(a.dbcs));
  std::map<std::string, std::uint64_t> frames_of;  // --messages: the frames of each in the log

  // The frame's message when the DBC has it and --messages (if given) names it; frames the
  // DBC lacks are counted.
  const FrameFilter filter(a.filters);
  std::uint64_t filtered = 0;
  auto wanted = [&](const Frame& f) -> const CompiledMessage* {
    if (!filter.passes(f)) {
      ++filtered;
      return nullptr;
    }
    const CompiledMessage* m = codec.find(f);
    if (!m) {
      ++unknown;
      return nullptr;
    }
    if (only.empty()) return m;
    if (!only.count(m->message->name)) return nullptr;
    ++frames_of[m->message->name];
    return m;
  };

  if (a.resample < 0 || !std::isfinite(a.resample) || (a.resample > 0 && a.resample < 1e-6) || a.resample > 3600)
    throw UsageError("--resample must be between 0.000001 and 3600 seconds, got " + format_number(a.resample));
  if (a.format != "csv" && (a.resample > 0 || a.fill || a.labels || a.all_messages))
    throw UsageError("--resample, --fill, --labels and --all-messages are for --format csv");
  // --signals: which signals of each message are written (empty: all).
  std::vector<std::vector<std::uint8_t>> chosen;
  if (!a.signals.empty()) {
    std::vector<bool> used(a.signals.size(), false);
    chosen.resize(codec.messages().size());
    for (std::size_t mi = 0; mi < codec.messages().size(); ++mi) {
      const CompiledMessage& m = codec.messages()[mi];
      if (!only.empty() && !only.count(m.message->name)) continue;
      chosen[mi].assign(m.size(), 0);
      for (std::size_t i = 0; i < m.size(); ++i)
        for (std::size_t p = 0; p < a.signals.size(); ++p)
          if (signal_pattern_matches(a.signals[p], m.message->name, m.signal(i).name)) chosen[mi][i] = 1, used[p] = true;
    }
    for (std::size_t p = 0; p < a.signals.size(); ++p)
      if (!used[p])
        throw UsageError("--signals: no signal matches '" + a.signals[p] + "' in " +
                         (only.empty() ? dbc_names(a.dbcs) : std::string("the --messages chosen")));
  }
  auto chosen_in = [&](const CompiledMessage& m) -> const std::vector<std::uint8_t>* {
    if (chosen.empty()) return nullptr;
    return &chosen[static_cast<std::size_t>(&m - codec.messages().data())];
  };
  auto any_chosen = [&](const CompiledMessage& m) {
    const auto* c = chosen_in(m);
    return !c || std::find(c->begin(), c->end(), 1) != c->end();
  };

  if (a.format == "csv") {
    DecodedCsvOptions o;
    o.signals = a.signals;
    o.choices = a.labels;
    o.fill = a.fill;
    o.resample_ns = static_cast<std::int64_t>(std::llround(a.resample * 1e9));
    auto decodable = [&](const Frame& f, const CompiledMessage* m) {
      if (f.len >= m->message->length) return true;
      ++short_frames;
      return false;
    };
    if (!a.messages.empty() || a.all_messages) {
      // The columns are known before the first frame: one streaming pass.
      o.messages = a.messages;
      auto w = make_decoded_csv_writer(a.output, codec, o);
      Progress progress("decoded");
      while (auto f = reader->next()) {
        progress.tick();
        const CompiledMessage* m = wanted(*f);
        if (!m || !decodable(*f, m)) continue;
        ++decoded;
        w->write(*f);
      }
      w->close();
    } else {
      // Only the messages the log carries get columns: a first pass finds them, holding
      // their frames in a temporary file; the second writes the CSV from it.
      FrameSpool spool;
      std::vector<std::uint8_t> seen(codec.messages().size(), 0);
      Progress progress("read");
      while (auto f = reader->next()) {
        progress.tick();
        const CompiledMessage* m = wanted(*f);
        if (!m || !decodable(*f, m) || !any_chosen(*m)) continue;
        seen[static_cast<std::size_t>(m - codec.messages().data())] = 1;
        spool.put(*f);
      }
      for (std::size_t i = 0; i < seen.size(); ++i)
        if (seen[i]) o.messages.push_back(codec.messages()[i].message->name);
      // Patterns matched signals of the DBC (checked above); of messages the log lacks,
      // the writer would call them unmatched.
      std::vector<std::string> kept;
      for (const auto& pat : o.signals)
        for (const auto& name : o.messages) {
          const CompiledMessage& m = *codec.find(name);
          bool hit = false;
          for (std::size_t i = 0; i < m.size() && !hit; ++i) hit = signal_pattern_matches(pat, name, m.signal(i).name);
          if (hit) {
            kept.push_back(pat);
            break;
          }
        }
      for (const auto& pat : o.signals)
        if (std::find(kept.begin(), kept.end(), pat) == kept.end())
          std::fprintf(stderr, "sail-can: --signals %s: no frame of a message with such a signal in %s\n", pat.c_str(),
                       a.input == "-" ? "stdin" : a.input.c_str());
      o.signals = kept;
      std::unique_ptr<LogWriter> w;
      if (o.messages.empty() || (!a.signals.empty() && kept.empty())) {
        // Nothing decodable, or nothing selected, occurs: a header of the time column alone
        // (no messages would mean every message to the writer).
        Output out(a.output);
        out.write("t\n");
      } else {
        w = make_decoded_csv_writer(a.output, codec, o);
        spool.rewind();
        Frame f;
        while (spool.next(f)) {
          ++decoded;
          w->write(f);
        }
        w->close();
      }
    }
  } else if (a.format == "jsonl" || a.format == "text") {
    bool json = a.format == "jsonl";
    Output out(a.output);
    std::string line;
    std::vector<double> values(64);
    std::vector<std::uint8_t> active(64);
    std::vector<std::int64_t> raws(64);
    Progress progress("decoded");
    while (auto f = reader->next()) {
      progress.tick();
      const CompiledMessage* m = wanted(*f);
      if (!m || !any_chosen(*m)) continue;
      const std::vector<std::uint8_t>* pick = chosen_in(*m);
      if (values.size() < m->size()) values.resize(m->size()), active.resize(m->size()), raws.resize(m->size());
      if (codec.decode(*m, *f, values.data(), active.data(), raws.data()) != DecodeStatus::ok) {
        ++short_frames;
        continue;
      }
      ++decoded;
      char buf[48];
      line.clear();
      if (json) {
        line += "{\"t\": ";
        line.append(buf, append_seconds(buf, f->t_ns));
        line += ", \"bus\": ";
        append_json_string(line, f->bus.view());
        line += ", \"id\": ";
        line += std::to_string(f->id);
        line += ", \"name\": ";
        append_json_string(line, m->message->name);
        line += ", \"signals\": {";
        bool first = true;
        for (std::size_t i = 0; i < m->size(); ++i) {
          if (!active[i] || (pick && !(*pick)[i])) continue;
          if (!first) line += ", ";
          first = false;
          append_json_string(line, m->signal(i).name);
          line += ": ";
          append_value(line, m->signal(i), values[i], raws[i], !a.no_choices, true);
        }
        line += "}}\n";
      } else {
        line.append(buf, append_seconds(buf, f->t_ns));
        line += ' ';
        line += f->bus.view();
        line += ' ';
        line += m->message->name;
        std::snprintf(buf, sizeof buf, f->extended ? "(0x%08X):" : "(0x%03X):", f->id);
        line += buf;
        for (std::size_t i = 0; i < m->size(); ++i) {
          if (!active[i] || (pick && !(*pick)[i])) continue;
          const Signal& s = m->signal(i);
          line += ' ';
          line += s.name;
          line += '=';
          append_value(line, s, values[i], raws[i], !a.no_choices, false);
          if (!s.unit.empty() && !(s.choice(raws[i]) && !a.no_choices)) {
            line += ' ';
            line += s.unit;
          }
        }
        line += '\n';
      }
      out.write(line);
    }
  } else {
    throw UsageError("--format must be jsonl, csv or text, got '" + a.format + "'");
  }
  report_read_stats(*reader, a.input);
  // A --messages name the log never carries decodes to nothing: say so, not an empty output.
  for (const auto& n : only)
    if (!frames_of.count(n)) {
      const Message& m = *codec.find(n)->message;
      std::fprintf(stderr, "sail-can: --messages %s: no frame of it (id 0x%X) in %s\n", n.c_str(),
                   static_cast<unsigned>(m.id), a.input == "-" ? "stdin" : a.input.c_str());
    }
  if (unknown || short_frames)
    std::fprintf(stderr, "sail-can: decoded %llu frames; skipped %llu not in the DBC, %llu shorter than their message\n",
                 static_cast<unsigned long long>(decoded), static_cast<unsigned long long>(unknown),
                 static_cast<unsigned long long>(short_frames));
  if (filtered)
    std::fprintf(stderr, "sail-can: --filter left out %llu frames\n", static_cast<unsigned long long>(filtered));
  return 0;
}

}  // namespace sail::can_tool
