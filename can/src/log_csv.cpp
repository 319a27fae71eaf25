// Decoded wide CSV: one column per signal so pandas or PlotJuggler read a log directly.
#include <cerrno>
#include <cstdio>
#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "log_internal.hpp"
#include "sail/can/codec.hpp"

namespace sail::can {

namespace {

// CSV cells that hold a comma, quote or newline are quoted (labels may).
void append_cell(std::string& out, std::string_view text) {
  if (text.find_first_of(",\"\n\r") == std::string_view::npos) {
    out.append(text);
    return;
  }
  out += '"';
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
}

class DecodedCsvWriter final : public LogWriter {
 public:
  DecodedCsvWriter(const std::string& path, const Codec& codec, DecodedCsvOptions options)
      : codec_(codec), options_(std::move(options)) {
    if (options_.resample_ns < 0) throw std::invalid_argument("decoded CSV: the resampling period must be positive");
    if (options_.resample_ns > 0) options_.fill = true;
    layout_.resize(codec.messages().size());
    std::vector<bool> pattern_used(options_.signals.size(), false);
    std::string header = "t";
    auto add = [&](std::size_t idx) {
      const CompiledMessage& m = codec.messages()[idx];
      MessageColumns& mc = layout_[idx];
      if (mc.first >= 0) return;  // named twice
      std::vector<std::string> names;  // this message's columns, by signal name
      for (std::size_t i = 0; i < m.size(); ++i) {
        const Signal& sig = m.signal(i);
        if (!options_.signals.empty()) {
          bool any = false;
          for (std::size_t p = 0; p < options_.signals.size(); ++p)
            if (signal_pattern_matches(options_.signals[p], m.message->name, sig.name)) any = pattern_used[p] = true;
          if (!any) continue;
        }
        auto it = std::find(names.begin(), names.end(), sig.name);
        std::size_t j = static_cast<std::size_t>(it - names.begin());
        if (it == names.end()) {
          names.push_back(sig.name);
          mc.slots.emplace_back();
          header += ',';
          std::string title = m.message->name + "." + sig.name;
          if (options_.units && !sig.unit.empty()) title += " [" + sig.unit + "]";
          append_cell(header, title);
        }
        mc.slots[j].push_back(static_cast<std::uint32_t>(i));
      }
      if (mc.slots.empty()) return;
      mc.identity = mc.slots.size() == m.size();  // then slot j holds signal j alone
      mc.first = static_cast<int>(columns_);
      columns_ += mc.slots.size();
    };
    if (options_.messages.empty()) {
      for (std::size_t i = 0; i < codec.messages().size(); ++i) add(i);
    } else {
      for (const auto& name : options_.messages) {
        const CompiledMessage* m = codec.find(name);
        if (!m) throw std::invalid_argument("decoded CSV: no message named " + name + " in the DBC");
        add(static_cast<std::size_t>(m - codec.messages().data()));
      }
    }
    for (std::size_t p = 0; p < options_.signals.size(); ++p)
      if (!pattern_used[p])
        throw std::invalid_argument("decoded CSV: no signal matches '" + options_.signals[p] + "'" +
                                    (options_.messages.empty() ? std::string(" in the DBC") : " in the chosen messages"));
    for (const auto& m : codec.messages())
      for (const auto& sig : m.message->signals)
        for (const auto& [_, label] : sig.choices) max_cell_ = std::max(max_cell_, 2 * label.size() + 2);
    if (file_ == nullptr) open(path);
    header += '\n';
    std::fwrite(header.data(), 1, header.size(), file_);
    cells_.assign(columns_, std::string());
    values_.resize(256);
    active_.resize(256);
    raws_.resize(256);
  }
  ~DecodedCsvWriter() override {
    if (!closed_) finish();
    if (owned_) std::fclose(file_);
  }

  void write(const Frame& f) override {
    if (closed_) throw std::runtime_error("decoded CSV: write after close");
    const CompiledMessage* m = codec_.find(f);
    if (!m) {
      ++not_in_dbc_;
      return;
    }
    const MessageColumns& mc = layout_[static_cast<std::size_t>(m - codec_.messages().data())];
    if (mc.first < 0) {
      ++not_selected_;
      return;
    }
    std::size_t n = m->size();
    if (values_.size() < n) values_.resize(n), active_.resize(n), raws_.resize(n);
    if (codec_.decode(*m, f, values_.data(), active_.data(), raws_.data()) != DecodeStatus::ok) {
      ++undecodable_;
      return;
    }
    std::size_t col = static_cast<std::size_t>(mc.first), k = mc.slots.size();
    // One row in a flat buffer: the hot path of `sail-can decode --format csv`.
    if (!options_.fill) {
      std::size_t need = 32 + columns_ + k * max_cell_;
      if (row_.size() < need) row_.resize(need);
      char* p = put_row_time(row_.data(), f.t_ns);
      std::memset(p, ',', col);  // empty cells of other messages
      p += col;
      if (mc.identity) {
        // Every signal its own column, in order: the common case, without the slot lists.
        for (std::size_t i = 0; i < k; ++i) {
          *p++ = ',';
          if (active_[i]) p = put_value(p, *m, i);
        }
      } else {
        for (const auto& slot : mc.slots) {
          *p++ = ',';
          for (std::uint32_t i : slot)
            if (active_[i]) {
              p = put_value(p, *m, i);
              break;
            }
        }
      }
      std::size_t rest = columns_ - col - k;
      std::memset(p, ',', rest);
      p += rest;
      *p++ = '\n';
      std::fwrite(row_.data(), 1, static_cast<std::size_t>(p - row_.data()), file_);
      return;
    }
    if (options_.resample_ns > 0) {
      if (!started_) next_row_ns_ = f.t_ns, started_ = true;
      // Rows strictly before this frame hold what came before it.
      while (next_row_ns_ < f.t_ns) emit_row(next_row_ns_), next_row_ns_ += options_.resample_ns;
      last_ns_ = std::max(last_ns_, f.t_ns);
    }
    for (std::size_t j = 0; j < k; ++j)
      for (std::uint32_t i : mc.slots[j])
        if (active_[i]) {
          const Signal& sig = m->signal(i);
          if (options_.choices && !sig.is_float() && sig.choice(raws_[i])) {
            cells_[col + j] = label_cell(*m, i);  // labels can be longer than any number
          } else {
            char buf[64];
            cells_[col + j].assign(buf, static_cast<std::size_t>(put_value(buf, *m, i) - buf));
          }
          break;
        }
    if (options_.resample_ns == 0) emit_row(f.t_ns);
  }

  void flush() override { std::fflush(file_); }
  void close() override {
    if (closed_) return;
    finish();
    if (std::ferror(file_)) throw std::runtime_error("decoded CSV: cannot write the output");
  }
  std::uint64_t dropped() const override { return not_in_dbc_ + not_selected_ + undecodable_; }
  std::string dropped_reasons() const override {
    std::string s;
    auto add = [&](std::uint64_t n, const char* what) {
      if (!n) return;
      if (!s.empty()) s += ", ";
      s += std::to_string(n) + " " + what;
    };
    add(not_in_dbc_, "not in the DBC");
    add(not_selected_, "not among the selected messages");
    add(undecodable_, "shorter than its message");
    return s;
  }

 private:
  // The columns of one message: the first one's index (-1: none chosen) and, per column,
  // the signals that write it (several when a name repeats under different mux values).
  struct MessageColumns {
    int first = -1;
    bool identity = false;  // column first + i is signal i, for every signal
    std::vector<std::vector<std::uint32_t>> slots;
  };

  void open(const std::string& path) {
    if (path == "-") {
      file_ = stdout;
    } else {
      file_ = std::fopen(path.c_str(), "wb");
      if (!file_) throw std::runtime_error(path + ": cannot open for writing: " + std::strerror(errno));
      owned_ = true;
    }
    std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);
  }

  // The last resampled rows (up to the last frame's time), then the buffer out.
  void finish() {
    closed_ = true;
    if (options_.resample_ns > 0 && started_)
      while (next_row_ns_ <= last_ns_) emit_row(next_row_ns_), next_row_ns_ += options_.resample_ns;
    std::fflush(file_);
  }

  void emit_row(std::int64_t t_ns) {
    row_text_.clear();
    char tbuf[40];
    row_text_.append(tbuf, static_cast<std::size_t>(detail::put_seconds(tbuf, t_ns, options_.resample_ns > 0 && options_.resample_ns % 1000 ? 9 : 6, 0, ' ') - tbuf));
    for (const auto& c : cells_) {
      row_text_ += ',';
      row_text_ += c;
    }
    row_text_ += '\n';
    std::fwrite(row_text_.data(), 1, row_text_.size(), file_);
  }

  std::string label_cell(const CompiledMessage& m, std::size_t i) {
    std::string cell;
    if (const std::string* label = m.signal(i).choice(raws_[i])) append_cell(cell, *label);
    return cell;
  }

  // The row's time as put_seconds(t, 6 decimals) writes it, the whole seconds' digits kept
  // from the row before: consecutive frames mostly share them.
  char* put_row_time(char* p, std::int64_t t_ns) {
    if (t_ns < 0) return detail::put_seconds(p, t_ns, 6, 0, ' ');
    const auto mag = static_cast<std::uint64_t>(t_ns);
    const std::uint64_t sec = mag / 1000000000u;
    if (sec != cached_sec_ || cached_len_ == 0) {
      char* e = detail::put_uint(sec_text_, sec);
      *e++ = '.';
      cached_len_ = static_cast<std::size_t>(e - sec_text_);
      cached_sec_ = sec;
    }
    std::memcpy(p, sec_text_, cached_len_);
    p += cached_len_;
    auto us = static_cast<std::uint32_t>((mag % 1000000000u) / 1000u);
    for (int i = 5; i >= 0; --i) p[i] = static_cast<char>('0' + us % 10), us /= 10;
    return p + 6;
  }

  // Writes one cell: at most max_cell_ bytes. Inline: the hot loop of write() calls it.
  [[gnu::always_inline]] inline char* put_value(char* p, const CompiledMessage& m, std::size_t i) {
    const Signal& s = m.signal(i);
    if (options_.choices && !s.choices.empty() && !s.is_float()) {
      if (const std::string* label = s.choice(raws_[i])) {
        std::string cell;
        append_cell(cell, *label);
        std::memcpy(p, cell.data(), cell.size());
        return p + cell.size();
      }
    }
    // Identity-scaled integers are written exactly (and faster than via double).
    if (!s.is_float() && s.factor == 1.0 && s.offset == 0.0) {
      std::int64_t r = raws_[i];
      if (r < 0 && s.is_signed) {
        *p++ = '-';
        return detail::put_uint(p, 0 - static_cast<std::uint64_t>(r));
      }
      return detail::put_uint(p, static_cast<std::uint64_t>(r));
    }
    return p + append_number(p, values_[i]);
  }

  const Codec& codec_;
  DecodedCsvOptions options_;
  std::uint64_t not_in_dbc_ = 0, not_selected_ = 0, undecodable_ = 0;  // frames dropped() counts
  std::FILE* file_ = nullptr;
  bool owned_ = false, closed_ = false;
  std::vector<MessageColumns> layout_;
  std::size_t columns_ = 0;
  std::size_t max_cell_ = 40;  // a number; labels can be longer (quoted, quotes doubled)
  std::vector<std::string> cells_;
  std::string row_text_;
  bool started_ = false;
  std::int64_t next_row_ns_ = 0, last_ns_ = 0;
  std::vector<char> row_;
  char sec_text_[24] = {};  // put_row_time's "SECONDS." of cached_sec_
  std::size_t cached_len_ = 0;
  std::uint64_t cached_sec_ = 0;
  std::vector<double> values_;
  std::vector<std::uint8_t> active_;
  std::vector<std::int64_t> raws_;
};

}  // namespace

std::unique_ptr<LogWriter> make_decoded_csv_writer(const std::string& path, const Codec& codec,
                                                   const DecodedCsvOptions& options) {
  return std::make_unique<DecodedCsvWriter>(path, codec, options);
}

}  // namespace sail::can
