// sail-can decode: a log through a DBC to JSON lines, wide CSV or text.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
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
  auto wanted = [&](const Frame& f) -> const CompiledMessage* {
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

  if (a.format == "csv") {
    DecodedCsvOptions o;
    o.messages = a.messages;
    o.choices = !a.no_choices;
    o.fill = a.fill;
    auto w = make_decoded_csv_writer(a.output, codec, o);
    Progress progress("decoded");
    while (auto f = reader->next()) {
      progress.tick();
      const CompiledMessage* m = wanted(*f);
      if (!m) continue;
      if (f->len < m->message->length) {
        ++short_frames;
        continue;
      }
      ++decoded;
      w->write(*f);
    }
    w->close();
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
      if (!m) continue;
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
          if (!active[i]) continue;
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
          if (!active[i]) continue;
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
  return 0;
}

}  // namespace sail::can_tool
