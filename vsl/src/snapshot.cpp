#include "sail/vsl/snapshot.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>

#include "json_text.hpp"

namespace sail::vsl {

PostingIndex::PostingIndex(const std::vector<Posting>& postings) {
  for (const auto& p : postings) by_gantry_[p.gantry].push_back(Entry{p.posted_at_ns, p.id, p.mph});
  for (auto& [_, list] : by_gantry_)
    std::sort(list.begin(), list.end(), [](const Entry& a, const Entry& b) { return a.t_ns < b.t_ns || (a.t_ns == b.t_ns && a.id < b.id); });
  size_ = postings.size();
}

void PostingIndex::add(const Posting& p) { add(p.gantry, p.mph, p.posted_at_ns, p.id); }

void PostingIndex::add(int gantry, int mph, std::int64_t posted_at_ns, std::int64_t id) {
  auto& list = by_gantry_[gantry];
  Entry e{posted_at_ns, id, mph};
  auto before = [](const Entry& a, const Entry& b) { return a.t_ns < b.t_ns || (a.t_ns == b.t_ns && a.id < b.id); };
  // Postings mostly arrive in time order: appending is the common, O(1) case.
  if (list.empty() || !before(e, list.back())) list.push_back(e);
  else list.insert(std::upper_bound(list.begin(), list.end(), e, before), e);
  ++size_;
}

std::optional<PostingIndex::Hit> PostingIndex::latest(int gantry, std::int64_t now_ns, std::int64_t window_ns) const {
  auto it = by_gantry_.find(gantry);
  if (it == by_gantry_.end()) return std::nullopt;
  const auto& list = it->second;
  // The first entry after now; the one before it is the latest visible posting.
  auto after = std::upper_bound(list.begin(), list.end(), now_ns, [](std::int64_t t, const Entry& e) { return t < e.t_ns; });
  if (after == list.begin()) return std::nullopt;
  const Entry& e = *std::prev(after);
  if (now_ns - e.t_ns >= window_ns) return std::nullopt;
  return Hit{e.mph, e.t_ns, e.id};
}

void PostingIndex::clear() {
  by_gantry_.clear();
  size_ = 0;
}

Snapshot build_snapshot(const std::vector<Gantry>& gantries, const PostingIndex& postings, std::int64_t now_ns,
                        std::int64_t window_ns) {
  Snapshot s;
  s.generated_at_ns = now_ns;
  s.window_ns = window_ns;
  s.gantries.reserve(gantries.size());
  for (const Gantry& g : gantries) {
    GantryState st;
    st.gantry = g;
    st.posted_mph = g.default_mph;
    if (auto hit = postings.latest(g.id, now_ns, window_ns)) {
      st.posted_mph = hit->mph;
      st.posted_at_ns = hit->posted_at_ns;
    }
    st.triggered = st.posted_mph < g.default_mph;
    s.gantries.push_back(std::move(st));
  }
  return s;
}

Snapshot filter_snapshot(const Snapshot& s, const SubsetFilter& f) {
  Snapshot out;
  out.generated_at_ns = s.generated_at_ns;
  out.window_ns = s.window_ns;
  for (const auto& g : s.gantries) {
    if (f.direction && g.gantry.direction != *f.direction) continue;
    if (f.mm_min && g.gantry.mile_marker < *f.mm_min) continue;
    if (f.mm_max && g.gantry.mile_marker > *f.mm_max) continue;
    out.gantries.push_back(g);
  }
  return out;
}

namespace {

double parse_mm(const std::string& name, const std::string& value) {
  double d = 0;
  auto [p, ec] = std::from_chars(value.data(), value.data() + value.size(), d);
  if (value.empty() || ec != std::errc() || p != value.data() + value.size() || !std::isfinite(d))
    throw std::invalid_argument(name + " must be a number, got \"" + value + "\"");
  return d;
}

}  // namespace

SubsetFilter parse_subset_filter(const std::vector<std::pair<std::string, std::string>>& params) {
  SubsetFilter f;
  for (const auto& [k, v] : params) {
    if (k == "direction") {
      if (v != "e" && v != "w") throw std::invalid_argument("direction must be \"e\" or \"w\", got \"" + v + "\"");
      f.direction = v[0];
    } else if (k == "mm_min") {
      f.mm_min = parse_mm(k, v);
    } else if (k == "mm_max") {
      f.mm_max = parse_mm(k, v);
    } else {
      throw std::invalid_argument("unknown query parameter \"" + k + "\" (known: direction, mm_min, mm_max)");
    }
  }
  if (f.mm_min && f.mm_max && *f.mm_min > *f.mm_max)
    throw std::invalid_argument("mm_min " + detail::number_text(*f.mm_min) + " is above mm_max " +
                                detail::number_text(*f.mm_max));
  return f;
}

namespace {

void append_window(std::string& out, std::int64_t window_ns) {
  if (window_ns % kNsPerSecond == 0) out += std::to_string(window_ns / kNsPerSecond);
  else detail::append_number(out, static_cast<double>(window_ns) / kNsPerSecond);
}

}  // namespace

std::string to_json(const Snapshot& s) {
  std::string out;
  out.reserve(64 + s.gantries.size() * 220);
  out += "{\"generated_at\": ";
  detail::append_string(out, format_iso8601(s.generated_at_ns));
  out += ", \"window_s\": ";
  append_window(out, s.window_ns);
  out += ", \"gantries\": [";
  bool first = true;
  for (const auto& g : s.gantries) {
    out += first ? "\n  " : ",\n  ";
    first = false;
    out += "{\"id\": ";
    out += std::to_string(g.gantry.id);
    out += ", \"direction\": \"";
    out += g.gantry.direction;
    out += "\", \"mile_marker\": ";
    detail::append_number(out, g.gantry.mile_marker);
    out += ", \"lat\": ";
    detail::append_number(out, g.gantry.lat);
    out += ", \"lon\": ";
    detail::append_number(out, g.gantry.lon);
    out += ", \"default_mph\": ";
    out += std::to_string(g.gantry.default_mph);
    out += ", \"posted_mph\": ";
    out += std::to_string(g.posted_mph);
    out += ", \"triggered\": ";
    out += g.triggered ? "true" : "false";
    out += ", \"posted_at\": ";
    if (g.posted_at_ns) detail::append_string(out, format_iso8601(*g.posted_at_ns));
    else out += "null";
    out += '}';
  }
  out += first ? "]}\n" : "\n]}\n";
  return out;
}

std::string to_rows_json(const Snapshot& s) {
  std::string out;
  out.reserve(16 + s.gantries.size() * 120);
  out += '[';
  bool first = true;
  for (const auto& g : s.gantries) {
    out += first ? "\n" : ",\n";
    first = false;
    out += "[\"I-24\", \"";
    out += g.gantry.direction;
    out += "\", ";
    out += std::to_string(g.gantry.id);
    out += ", ";
    detail::append_number(out, g.gantry.mile_marker);
    out += ", ";
    detail::append_number(out, g.gantry.lat);
    out += ", ";
    detail::append_number(out, g.gantry.lon);
    out += ", ";
    out += std::to_string(g.gantry.default_mph);
    out += ", ";
    out += g.triggered ? "true" : "false";
    out += ", ";
    if (g.posted_at_ns) detail::append_string(out, format_iso8601(*g.posted_at_ns));
    else out += "null";
    out += ", ";
    out += std::to_string(g.posted_mph);
    out += ']';
  }
  out += first ? "]\n" : "\n]\n";
  return out;
}

}  // namespace sail::vsl
