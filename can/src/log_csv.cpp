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
    if (path == "-") {
      file_ = stdout;
    } else {
      file_ = std::fopen(path.c_str(), "wb");
      if (!file_) throw std::runtime_error(path + ": cannot open for writing: " + std::strerror(errno));
      owned_ = true;
    }
    std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);
    column_of_.assign(codec.messages().size(), -1);
    std::string header = "t";
    auto add = [&](std::size_t idx) {
      const CompiledMessage& m = codec.messages()[idx];
      column_of_[idx] = static_cast<int>(columns_);
      for (const auto& s : m.message->signals) {
        header += ',';
        append_cell(header, m.message->name + "." + s.name);
      }
      columns_ += m.size();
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
    for (const auto& m : codec.messages())
      for (const auto& sig : m.message->signals)
        for (const auto& [_, label] : sig.choices) max_cell_ = std::max(max_cell_, 2 * label.size() + 2);
    header += '\n';
    std::fwrite(header.data(), 1, header.size(), file_);
    cells_.assign(columns_, std::string());
    values_.resize(256);
    active_.resize(256);
    raws_.resize(256);
  }
  ~DecodedCsvWriter() override {
    flush();
    if (owned_) std::fclose(file_);
  }

  void write(const Frame& f) override {
    const CompiledMessage* m = codec_.find(f);
    if (!m) {
      ++not_in_dbc_;
      return;
    }
    int col = column_of_[static_cast<std::size_t>(m - codec_.messages().data())];
    if (col < 0) {
      ++not_selected_;
      return;
    }
    std::size_t n = m->size();
    if (values_.size() < n) values_.resize(n), active_.resize(n), raws_.resize(n);
    if (codec_.decode(*m, f, values_.data(), active_.data(), raws_.data()) != DecodeStatus::ok) {
      ++undecodable_;
      return;
    }
    // One row in a flat buffer: the hot path of `sail-can decode --format csv`.
    if (!options_.fill) {
      std::size_t need = 32 + columns_ + n * max_cell_;
      if (row_.size() < need) row_.resize(need);
      char* p = row_.data();
      p = detail::put_seconds(p, f.t_ns, 6, 0, ' ');
      std::memset(p, ',', static_cast<std::size_t>(col));  // empty cells of other messages
      p += col;
      for (std::size_t i = 0; i < n; ++i) {
        *p++ = ',';
        if (active_[i]) p = put_value(p, *m, i);
      }
      std::size_t rest = columns_ - static_cast<std::size_t>(col) - n;
      std::memset(p, ',', rest);
      p += rest;
      *p++ = '\n';
      std::fwrite(row_.data(), 1, static_cast<std::size_t>(p - row_.data()), file_);
      return;
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (!active_[i]) continue;
      std::string& cell = cells_[static_cast<std::size_t>(col) + i];
      char buf[64];
      cell.assign(buf, static_cast<std::size_t>(put_value(buf, *m, i) - buf));
    }
    std::string row;
    char tbuf[40];
    row.append(tbuf, static_cast<std::size_t>(detail::put_seconds(tbuf, f.t_ns, 6, 0, ' ') - tbuf));
    for (const auto& c : cells_) {
      row += ',';
      row += c;
    }
    row += '\n';
    std::fwrite(row.data(), 1, row.size(), file_);
  }

  void flush() override { std::fflush(file_); }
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
  // Writes one cell: at most max_cell_ bytes.
  char* put_value(char* p, const CompiledMessage& m, std::size_t i) {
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
  bool owned_ = false;
  std::vector<int> column_of_;
  std::size_t columns_ = 0;
  std::size_t max_cell_ = 40;  // a number; labels can be longer (quoted, quotes doubled)
  std::vector<std::string> cells_;
  std::vector<char> row_;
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
