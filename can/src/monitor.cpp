// The monitor table: latest values, counts, rates and ages, rendered as fixed columns.
#include "sail/can/monitor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace sail::can {

namespace {

std::string monitor_plural(std::uint64_t n, const char* one, const char* many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

// The first `width` code points of a UTF-8 line (0: all of it).
std::string monitor_clip(std::string line, std::size_t width) {
  if (width == 0) return line;
  std::size_t points = 0;
  for (std::size_t i = 0; i < line.size(); ++i) {
    if ((static_cast<unsigned char>(line[i]) & 0xC0) == 0x80) continue;  // continuation byte
    if (points++ == width) {
      line.resize(i);
      break;
    }
  }
  return line;
}

std::string monitor_id(bool extended, std::uint32_t id) {
  char buf[16];
  std::snprintf(buf, sizeof buf, extended ? "0x%08X" : "0x%03X", static_cast<unsigned>(id));
  return buf;
}

constexpr int kMonitorNameColumn = 28;

// The decimals that write x exactly, at most 9 (0.01 -> 2, 0.03125 -> 5, 2^-10 -> 9).
int monitor_decimals(double x) {
  double scaled = std::fabs(x);
  for (int d = 0; d < 9; ++d, scaled *= 10)
    if (std::fabs(scaled - std::round(scaled)) <= 1e-9 * std::max(1.0, scaled)) return d;
  return 9;
}

}  // namespace

std::string format_signal_value(const Signal& s, double value, std::int64_t raw, bool choices) {
  std::string raw_text = s.is_signed || raw >= 0 ? std::to_string(raw) : std::to_string(static_cast<std::uint64_t>(raw));
  if (!s.is_float()) {
    if (const std::string* label = s.choice(raw); label && choices) return *label + " (" + raw_text + ")";
  }
  std::string out;
  if (s.is_float()) {
    out = format_number(value);
  } else if (s.factor == 1.0 && s.offset == 0.0) {
    out = raw_text;
  } else {
    // To the signal's resolution: as many decimals as its factor and offset have (0.01 ->
    // 2), so 176.29 does not show as 176.29000000000002 and a column keeps its width.
    const int d = std::max(monitor_decimals(s.factor), monitor_decimals(s.offset));
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", d, value);
    out = buf;
    if (out.find_first_not_of("-0.") == std::string::npos && out[0] == '-') out.erase(0, 1);  // no "-0.00"
  }
  if (!s.unit.empty()) out.append(1, ' ').append(s.unit);
  return out;
}

MonitorTable::MonitorTable(const Codec& codec, MonitorOptions options) : codec_(&codec), options_(options) {}

void MonitorTable::Rate::add(double t, double window) {
  ++count;
  if (count == 1 || t > newest) newest = t;
  recent.push_back(t);
  while (!recent.empty() && recent.front() <= newest - window) recent.pop_front();
}

void MonitorTable::update(const Frame& f, double t_s) {
  ++frames_;
  if (f.error) {
    ++error_frames_;
    return;
  }
  const CompiledMessage* m = codec_->find(f);
  if (!m) {
    unknown_[{f.extended, f.id}].add(t_s, options_.rate_window_s);
    return;
  }
  MessageState& st = messages_[m->message->name];
  if (!st.message) {
    st.message = m;
    st.values.assign(m->size(), 0.0);
    st.raws.assign(m->size(), 0);
    st.seen.assign(m->size(), 0);
  }
  st.rate.add(t_s, options_.rate_window_s);
  if (scratch_values_.size() < m->size()) {
    scratch_values_.resize(m->size());
    scratch_active_.resize(m->size());
    scratch_raws_.resize(m->size());
  }
  if (f.rtr || codec_->decode(*m, f, scratch_values_.data(), scratch_active_.data(), scratch_raws_.data()) != DecodeStatus::ok) {
    ++st.short_frames;
    return;
  }
  for (std::size_t i = 0; i < m->size(); ++i) {
    if (!scratch_active_[i]) continue;  // a multiplexed signal keeps the value it last had
    st.values[i] = scratch_values_[i];
    st.raws[i] = scratch_raws_[i];
    st.seen[i] = 1;
  }
}

std::string MonitorTable::rate_columns(const Rate& r, double now_s) const {
  // The frames still inside the window at now_s (those older left it since the last frame).
  const double since = now_s - options_.rate_window_s;
  auto first = std::find_if(r.recent.begin(), r.recent.end(), [&](double t) { return t > since; });
  const auto n = static_cast<std::size_t>(r.recent.end() - first);
  char rate[32] = "-";
  if (n >= 2) {
    const auto [lo, hi] = std::minmax_element(first, r.recent.end());
    if (*hi > *lo) std::snprintf(rate, sizeof rate, "%.1f", static_cast<double>(n - 1) / (*hi - *lo));
  }
  char buf[96];
  std::snprintf(buf, sizeof buf, " %8llu %9s %9.3f", static_cast<unsigned long long>(r.count), rate,
                std::max(0.0, now_s - r.newest));
  return buf;
}

std::vector<std::string> MonitorTable::render(double now_s, std::size_t width) const {
  std::vector<std::string> lines;
  lines.push_back(monitor_plural(frames_, "frame", "frames") + ", " + monitor_plural(messages_.size(), "message", "messages") +
                  ", " + monitor_plural(unknown_.size(), "unknown id", "unknown ids") + ", " +
                  monitor_plural(error_frames_, "error frame", "error frames"));
  char buf[160];
  std::snprintf(buf, sizeof buf, "%-*s %-10s %8s %9s %9s", kMonitorNameColumn, "MESSAGE", "ID", "FRAMES", "RATE Hz", "AGE s");
  lines.emplace_back(buf);
  for (const auto& [name, st] : messages_) {
    const Message& msg = *st.message->message;
    std::snprintf(buf, sizeof buf, "%-*s %-10s", kMonitorNameColumn, name.c_str(), monitor_id(msg.extended, msg.id).c_str());
    std::string line = buf;
    line += rate_columns(st.rate, now_s);
    if (st.short_frames) line += "  (" + std::to_string(st.short_frames) + " shorter than " + std::to_string(msg.length) + " bytes)";
    lines.push_back(std::move(line));
    for (std::size_t i = 0; i < st.message->size(); ++i) {
      const Signal& s = st.message->signal(i);
      std::string row = "  " + s.name;
      row.resize(std::max<std::size_t>(row.size() + 1, kMonitorNameColumn + 1), ' ');
      row += st.seen[i] ? format_signal_value(s, st.values[i], st.raws[i], options_.choices) : std::string("-");
      lines.push_back(std::move(row));
    }
  }
  for (const auto& [key, rate] : unknown_) {
    std::snprintf(buf, sizeof buf, "%-*s %-10s", kMonitorNameColumn, "(unknown)", monitor_id(key.first, key.second).c_str());
    lines.push_back(buf + rate_columns(rate, now_s));
  }
  for (auto& l : lines) l = monitor_clip(std::move(l), width);
  return lines;
}

}  // namespace sail::can
