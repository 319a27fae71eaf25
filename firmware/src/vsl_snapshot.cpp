#include "sail/firmware/vsl_snapshot.hpp"
#include "sail/text/json_document.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <system_error>

#include <nlohmann/json.hpp>

namespace sail::firmware {

std::string_view to_string(VslFormat f) noexcept {
  switch (f) {
    case VslFormat::project: return "project";
    case VslFormat::rows: return "rows";
  }
  return "unknown";
}

const VslRow* VslSnapshot::find(int gantry_id) const noexcept {
  auto it = std::lower_bound(rows.begin(), rows.end(), gantry_id,
                             [](const VslRow& r, int id) { return r.gantry_id < id; });
  return it != rows.end() && it->gantry_id == gantry_id ? &*it : nullptr;
}

const VslRejectedRow* VslSnapshot::rejection(int gantry_id) const noexcept {
  for (const auto& r : rejected)
    if (r.gantry_id && *r.gantry_id == gantry_id) return &r;
  return nullptr;
}

namespace {

using nlohmann::json;

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// A short rendering of a JSON value for messages.
std::string shown(const json& v) {
  std::string s = v.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

// A gantry id: an integer (or an integer in a string, as the original feed may give it).
std::optional<int> as_id(const json& v) {
  if (v.is_number_integer()) {
    const auto x = v.get<long long>();
    if (x > 0 && x < 100000) return static_cast<int>(x);
    return std::nullopt;
  }
  if (v.is_number_float()) {
    const double x = v.get<double>();
    if (x > 0 && x < 100000 && x == std::floor(x)) return static_cast<int>(x);
    return std::nullopt;
  }
  if (v.is_string()) {
    const auto& s = v.get_ref<const std::string&>();
    int x = 0;
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), x);
    if (ec == std::errc() && p == s.data() + s.size() && x > 0) return x;
  }
  return std::nullopt;
}

std::optional<double> as_number(const json& v) {
  if (v.is_number()) return v.get<double>();
  if (v.is_string()) {
    const auto& s = v.get_ref<const std::string&>();
    double x = 0;
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), x);
    if (ec == std::errc() && p == s.data() + s.size() && !s.empty() && std::isfinite(x)) return x;
  }
  return std::nullopt;
}

struct Builder {
  const VslParseLimits& limits;
  VslSnapshot snap;

  void reject(std::size_t index, std::optional<int> id, const std::string& where, const std::string& why) {
    std::string reason = where;
    if (id) reason += " (id " + std::to_string(*id) + ")";
    reason += ": " + why;
    snap.rejected.push_back({index, id, std::move(reason)});
  }
  bool plausible(double mph) const { return mph >= limits.min_mph && mph <= limits.max_mph; }
  std::string range() const { return fmt(limits.min_mph) + ".." + fmt(limits.max_mph) + " mph"; }

  void add(std::size_t index, const std::string& where, VslRow row) {
    if (std::any_of(snap.rows.begin(), snap.rows.end(), [&](const VslRow& r) { return r.gantry_id == row.gantry_id; })) {
      reject(index, row.gantry_id, where, "gantry listed twice (the first row is used)");
      return;
    }
    snap.rows.push_back(row);
  }
  void finish() {
    std::sort(snap.rows.begin(), snap.rows.end(),
              [](const VslRow& a, const VslRow& b) { return a.gantry_id < b.gantry_id; });
  }
};

void project_row(Builder& b, std::size_t i, const json& g) {
  const std::string where = "gantries[" + std::to_string(i) + "]";
  if (!g.is_object()) return b.reject(i, std::nullopt, where, "expected an object, got " + shown(g));
  auto id_it = g.find("id");
  if (id_it == g.end()) return b.reject(i, std::nullopt, where, "missing field \"id\"");
  const auto id = id_it->is_number_integer() ? as_id(*id_it) : std::nullopt;
  if (!id) return b.reject(i, std::nullopt, where, "id: expected a positive integer, got " + shown(*id_it));
  VslRow row;
  row.gantry_id = *id;
  if (auto d = g.find("direction"); d != g.end()) {
    if (*d == "w") row.direction = Direction::west;
    else if (*d == "e") row.direction = Direction::east;
    else return b.reject(i, id, where, "direction: expected \"w\" or \"e\", got " + shown(*d));
  }
  auto def = g.find("default_mph");
  if (def != g.end() && !def->is_null()) {
    if (!def->is_number()) return b.reject(i, id, where, "default_mph: expected a number, got " + shown(*def));
    row.default_mph = def->get<double>();
  }
  auto posted = g.find("posted_mph");
  if (posted == g.end()) return b.reject(i, id, where, "missing field \"posted_mph\"");
  if (posted->is_null()) {
    // Nothing posted in the window: the gantry shows its default.
    if (!row.default_mph) return b.reject(i, id, where, "posted_mph is null and default_mph is missing");
    row.speed_mph = *row.default_mph;
    if (!b.plausible(row.speed_mph))
      return b.reject(i, id, where, "default_mph " + fmt(row.speed_mph) + " outside " + b.range());
  } else {
    if (!posted->is_number()) return b.reject(i, id, where, "posted_mph: expected a number, got " + shown(*posted));
    row.speed_mph = posted->get<double>();
    if (!b.plausible(row.speed_mph))
      return b.reject(i, id, where, "posted_mph " + fmt(row.speed_mph) + " outside " + b.range());
  }
  if (auto t = g.find("triggered"); t != g.end() && !t->is_null()) {
    if (!t->is_boolean()) return b.reject(i, id, where, "triggered: expected true or false, got " + shown(*t));
    row.triggered = t->get<bool>();
  }
  b.add(i, where, row);
}

void array_row(Builder& b, std::size_t i, const json& r) {
  const std::string where = "row " + std::to_string(i);
  if (!r.is_array()) return b.reject(i, std::nullopt, where, "expected an array, got " + shown(r));
  if (r.size() < 10)
    return b.reject(i, std::nullopt, where, "expected at least 10 elements (id at 2, mph at 9), got " + std::to_string(r.size()));
  const auto id = as_id(r[2]);
  if (!id) return b.reject(i, std::nullopt, where, "element 2 (gantry id): expected a positive integer, got " + shown(r[2]));
  const auto mph = as_number(r[9]);
  if (!mph) return b.reject(i, id, where, "element 9 (mph): expected a number, got " + shown(r[9]));
  if (!b.plausible(*mph)) return b.reject(i, id, where, "mph " + fmt(*mph) + " outside " + b.range());
  VslRow row;
  row.gantry_id = *id;
  row.speed_mph = *mph;
  b.add(i, where, row);
}

// The fast path for the common case: this project's snapshot with every row usable, read
// through the JSON library's SAX interface, so no document is built (building it was most
// of a lockstep run's parsing). It gives up (false) at the first thing it does not read
// exactly as the document path below does: a repeated field, a row that would be
// rejected, a value of an unexpected type, a top-level array. The document path then
// parses the body again and says what is wrong, with every message it always gave. The
// values are the library's own, so what the fast path accepts reads to the same snapshot.
class SaxSnapshot {
 public:
  using string_t = json::string_t;
  SaxSnapshot(VslSnapshot& snap, const VslParseLimits& limits) : snap_(snap), limits_(limits) {}

  bool complete() const { return seen_gantries_ && done_; }

  bool null() { return scalar(Value{Kind::null}); }
  bool boolean(bool b) { return scalar(Value{b ? Kind::yes : Kind::no}); }
  bool number_integer(json::number_integer_t v) { return scalar(Value{Kind::negative, static_cast<double>(v)}); }
  bool number_unsigned(json::number_unsigned_t v) {
    return scalar(Value{Kind::unsigned_int, static_cast<double>(v), v});
  }
  bool number_float(json::number_float_t v, const string_t&) { return scalar(Value{Kind::real, v}); }
  bool string(string_t& v) {
    Value value{Kind::text};
    value.text = &v;
    return scalar(value);
  }
  bool binary(json::binary_t&) { return false; }
  bool start_object(std::size_t) {
    if (skip_ > 0) return open_skipped();
    if (depth_ == 0) {
      depth_ = 1;  // the snapshot
      return true;
    }
    if (depth_ == 1 && in_gantries_) {
      depth_ = 2;  // a row
      row_ = RowState{};
      return true;
    }
    return container_value();
  }
  bool end_object() {
    if (skip_ > 0) return close_skipped();
    if (depth_ == 2) {
      depth_ = 1;
      return finish_row();
    }
    depth_ = 0;
    done_ = true;
    return true;
  }
  bool start_array(std::size_t) {
    if (skip_ > 0) return open_skipped();
    if (depth_ == 0 || in_gantries_) return false;  // a top-level array, or a row that is one
    if (depth_ == 1 && key_ == "gantries") {
      seen_gantries_ = in_gantries_ = true;
      return true;
    }
    return container_value();
  }
  bool end_array() {
    if (skip_ > 0) return close_skipped();
    in_gantries_ = false;
    return true;
  }
  bool key(string_t& k) {
    if (skip_ > 0) return true;
    key_ = k;
    bool* seen = nullptr;
    if (depth_ == 1) {
      seen = k == "gantries" ? &key_gantries_ : k == "generated_at" ? &seen_generated_ : nullptr;
    } else {
      seen = k == "id"            ? &row_.has_id
             : k == "direction"   ? &row_.has_direction
             : k == "default_mph" ? &row_.has_default
             : k == "posted_mph"  ? &row_.has_posted
             : k == "triggered"   ? &row_.has_triggered
                                  : nullptr;
    }
    if (!seen) return true;
    if (*seen) return false;  // a field given twice
    *seen = true;
    return true;
  }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) { return false; }

 private:
  enum class Kind { null, yes, no, negative, unsigned_int, real, text };
  struct Value {
    Kind kind;
    double number = 0;
    std::uint64_t unsigned_value = 0;
    const string_t* text = nullptr;
  };
  struct RowState {
    bool has_id = false, has_direction = false, has_default = false, has_posted = false, has_triggered = false;
    int id = 0;
    std::optional<double> default_mph, posted_mph;
    VslRow row;
  };

  bool open_skipped() {
    ++skip_;
    return true;
  }
  // An object or array as a field's value: skipped for fields the snapshot does not use,
  // the document path's business for the ones it does.
  bool container_value() {
    if (depth_ == 1 && (key_ == "gantries" || key_ == "generated_at")) return false;
    if (depth_ == 2 && (key_ == "id" || key_ == "direction" || key_ == "default_mph" || key_ == "posted_mph" ||
                        key_ == "triggered"))
      return false;
    return open_skipped();
  }
  bool close_skipped() {
    --skip_;
    return true;
  }
  static bool is_number(const Value& v) { return v.kind == Kind::negative || v.kind == Kind::unsigned_int || v.kind == Kind::real; }

  bool scalar(const Value& v) {
    if (skip_ > 0) return true;
    if (depth_ == 0) return false;  // a bare value: the document path reads those
    if (depth_ == 1) {
      if (in_gantries_) return false;        // a row that is not an object
      if (key_ == "gantries") return false;  // not an array
      if (key_ == "generated_at") {
        if (v.kind != Kind::text) return false;
        snap_.generated_at = *v.text;
      }
      return true;
    }
    // depth 2: a field of a row
    if (key_ == "id") {
      if (v.kind != Kind::unsigned_int || v.unsigned_value == 0 || v.unsigned_value >= 100000) return false;
      row_.id = static_cast<int>(v.unsigned_value);
    } else if (key_ == "direction") {
      if (v.kind != Kind::text) return false;
      if (*v.text == "w") row_.row.direction = Direction::west;
      else if (*v.text == "e") row_.row.direction = Direction::east;
      else return false;
    } else if (key_ == "default_mph" || key_ == "posted_mph") {
      if (v.kind == Kind::null) return true;
      if (!is_number(v) || !std::isfinite(v.number)) return false;
      (key_ == "posted_mph" ? row_.posted_mph : row_.default_mph) = v.number;
    } else if (key_ == "triggered") {
      if (v.kind == Kind::yes) row_.row.triggered = true;
      else if (v.kind == Kind::no) row_.row.triggered = false;
      else if (v.kind != Kind::null) return false;
    }
    return true;
  }

  bool finish_row() {
    RowState& st = row_;
    if (!st.has_id || !st.has_posted) return false;
    VslRow r = st.row;
    r.gantry_id = st.id;
    r.default_mph = st.default_mph;
    if (st.posted_mph) r.speed_mph = *st.posted_mph;
    else if (st.default_mph) r.speed_mph = *st.default_mph;
    else return false;
    if (!(r.speed_mph >= limits_.min_mph && r.speed_mph <= limits_.max_mph)) return false;
    for (const auto& other : snap_.rows)
      if (other.gantry_id == r.gantry_id) return false;
    snap_.rows.push_back(r);
    return true;
  }

  VslSnapshot& snap_;
  const VslParseLimits& limits_;
  int depth_ = 0;   // 1: the top-level object, 2: a row
  int skip_ = 0;    // nesting inside a value the snapshot does not use
  bool in_gantries_ = false, seen_gantries_ = false, key_gantries_ = false, seen_generated_ = false, done_ = false;
  string_t key_;
  RowState row_;
};

}  // namespace

VslParseResult parse_vsl_snapshot(std::string_view body, const VslParseLimits& limits) {
  VslParseResult result;
  {
    VslSnapshot snap;
    SaxSnapshot sax(snap, limits);
    if (json::sax_parse(body.begin(), body.end(), &sax) && sax.complete()) {
      std::sort(snap.rows.begin(), snap.rows.end(),
                [](const VslRow& a, const VslRow& b) { return a.gantry_id < b.gantry_id; });
      result.snapshot = std::move(snap);
      return result;
    }
  }
  // The DOM below follows any nesting: refuse what no snapshot has before building it.
  constexpr int kMaxDepth = 256;
  if (std::size_t at = sail::text::too_deep_offset(body, kMaxDepth); at < body.size()) {
    result.error = "malformed JSON at byte " + std::to_string(at + 1) + ": nested deeper than " +
                   std::to_string(kMaxDepth) + " levels";
    return result;
  }
  json j;
  try {
    j = json::parse(body.begin(), body.end());
  } catch (const json::parse_error& e) {
    if (body.find_first_not_of(" \t\r\n") == std::string_view::npos) {
      result.error = "empty body";
    } else if (e.byte >= body.size()) {
      result.error = "truncated JSON: the body ends after " + std::to_string(body.size()) + " bytes inside a value";
    } else {
      result.error = "malformed JSON at byte " + std::to_string(e.byte) + ": " + e.what();
    }
    return result;
  } catch (const json::exception& e) {  // a number beyond double range (out_of_range.406)
    result.error = std::string("malformed JSON: ") + e.what();
    return result;
  }
  Builder b{limits, {}};
  if (j.is_object()) {
    auto g = j.find("gantries");
    if (g == j.end()) {
      result.error = "snapshot: missing field \"gantries\"";
      return result;
    }
    if (!g->is_array()) {
      result.error = "snapshot: \"gantries\": expected an array, got " + shown(*g);
      return result;
    }
    b.snap.format = VslFormat::project;
    if (auto ga = j.find("generated_at"); ga != j.end()) {
      if (!ga->is_string()) {
        result.error = "snapshot: \"generated_at\": expected an ISO-8601 string, got " + shown(*ga);
        return result;
      }
      b.snap.generated_at = ga->get<std::string>();
    }
    for (std::size_t i = 0; i < g->size(); ++i) project_row(b, i, (*g)[i]);
  } else if (j.is_array()) {
    b.snap.format = VslFormat::rows;
    for (std::size_t i = 0; i < j.size(); ++i) array_row(b, i, j[i]);
  } else {
    result.error = "expected an object with \"gantries\" or an array of rows, got " + shown(j);
    return result;
  }
  b.finish();
  result.snapshot = std::move(b.snap);
  return result;
}

}  // namespace sail::firmware
