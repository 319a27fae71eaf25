// Postings: validation, the POST body, the in-memory log, and the text formats around
// them (the feed's gantries from the corridor table, scenario schedule, CSV).
#include <algorithm>
#include <charconv>
#include <nlohmann/json.hpp>

#include "json_text.hpp"
#include "sail/vsl/snapshot.hpp"

namespace sail::vsl {

using nlohmann::json;

GantryTable::GantryTable(const std::vector<Gantry>& gantries) : list_(gantries) {
  for (std::size_t i = 0; i < list_.size(); ++i) by_id_.emplace(list_[i].id, i);
}

const Gantry* GantryTable::find(int id) const {
  auto it = by_id_.find(id);
  return it == by_id_.end() ? nullptr : &list_[it->second];
}

std::string validate_posting(const PostingRequest& p, const GantryTable& gantries, const PostingRules& rules) {
  if (!gantries.find(p.gantry)) return "unknown gantry " + std::to_string(p.gantry);
  const int step = rules.step_mph > 0 ? rules.step_mph : 1;
  if (p.mph < rules.min_mph || p.mph > rules.max_mph || (p.mph - rules.min_mph) % step != 0)
    return "mph must be " + std::to_string(rules.min_mph) + ".." + std::to_string(rules.max_mph) + " in steps of " +
           std::to_string(step) + ", got " + std::to_string(p.mph);
  return "";
}

namespace {

constexpr std::size_t kMaxTextField = 100;

std::string describe(const json& v) {
  if (v.is_string()) return "the string " + v.dump();
  if (v.is_array()) return "a list";
  if (v.is_object()) return "an object";
  return v.dump();
}

// A whole number that fits an int comfortably (ids and mph), else nullopt.
std::optional<int> small_int(const json& v) {
  if (!v.is_number_integer()) return std::nullopt;
  if (v.is_number_unsigned()) {
    auto u = v.get<std::uint64_t>();
    if (u > 1'000'000) return std::nullopt;
    return static_cast<int>(u);
  }
  auto i = v.get<std::int64_t>();
  if (i < -1'000'000 || i > 1'000'000) return std::nullopt;
  return static_cast<int>(i);
}

// small_int or a message naming the field: `posting 1: "mph" must be a whole number, got
// 45.5`, `... "gantry" is out of range, got 18446744073709551615`.
int checked_int(const json& v, const char* key, const std::string& where) {
  if (auto i = small_int(v)) return *i;
  if (v.is_number_integer()) throw std::invalid_argument(where + ": \"" + key + "\" is out of range, got " + v.dump());
  throw std::invalid_argument(where + ": \"" + key + "\" must be a whole number, got " + describe(v));
}

PostingRequest parse_one_posting(const json& j, const std::string& where, const std::string& default_source) {
  if (!j.is_object()) throw std::invalid_argument(where + ": expected an object, got " + describe(j));
  PostingRequest p;
  p.source = default_source;
  for (const auto& [k, _] : j.items())
    if (k != "gantry" && k != "mph" && k != "source" && k != "operator")
      throw std::invalid_argument(where + ": unknown key \"" + k + "\" (known: gantry, mph, source, operator)");
  auto whole = [&](const char* key, const char* what) {
    if (!j.contains(key)) throw std::invalid_argument(where + ": missing \"" + key + "\" (" + what + ")");
    return checked_int(j.at(key), key, where);
  };
  auto text = [&](const char* key, std::string& out) {
    if (!j.contains(key)) return;
    const json& v = j.at(key);
    if (!v.is_string()) throw std::invalid_argument(where + ": \"" + key + "\" must be a string, got " + describe(v));
    out = v.get<std::string>();
    if (out.size() > kMaxTextField)
      throw std::invalid_argument(where + ": \"" + key + "\" is longer than " + std::to_string(kMaxTextField) + " characters");
  };
  p.gantry = whole("gantry", "a gantry id");
  p.mph = whole("mph", "the speed to show");
  text("source", p.source);
  text("operator", p.operator_name);
  return p;
}

}  // namespace

namespace {

constexpr int kMaxBodyDepth = 256;

// Parses a POST body into a document through nlohmann's SAX interface, so that a
// failure can say where it happened: a number out of range (1e400, which the DOM parser
// reports as an internal out_of_range error) names its posting and field, and nesting
// deeper than kMaxBodyDepth is refused before anything is built.
class BodySax {
 public:
  explicit BodySax(json& root) : dom_(root, true) {}

  bool null() { return value() && dom_.null(); }
  bool boolean(bool v) { return value() && dom_.boolean(v); }
  bool number_integer(json::number_integer_t v) { return value() && dom_.number_integer(v); }
  bool number_unsigned(json::number_unsigned_t v) { return value() && dom_.number_unsigned(v); }
  bool number_float(json::number_float_t v, const std::string& s) { return value() && dom_.number_float(v, s); }
  bool string(std::string& v) { return value() && dom_.string(v); }
  bool binary(json::binary_t& v) { return value() && dom_.binary(v); }
  bool start_object(std::size_t n) { return open(false) && dom_.start_object(n); }
  bool start_array(std::size_t n) { return open(true) && dom_.start_array(n); }
  bool end_object() { return close() && dom_.end_object(); }
  bool end_array() { return close() && dom_.end_array(); }
  bool key(std::string& k) {
    if (!levels_.empty()) levels_.back().key = k;
    return dom_.key(k);
  }
  bool parse_error(std::size_t position, const std::string& token, const nlohmann::detail::exception& ex) {
    if (ex.id == 406) {  // number overflow: 1e400, -1e400
      error_ = where() + "number " + token + " is out of range";
    } else {
      error_ = "body is not valid JSON (at byte " + std::to_string(position) + ")";
    }
    return false;
  }
  const std::string& error() const { return error_; }

 private:
  struct Level {
    bool array;
    std::size_t count = 0;  // elements begun so far (arrays)
    std::string key;        // the latest key (objects)
  };
  // Counts the value as an element of an enclosing array.
  bool value() {
    if (!levels_.empty() && levels_.back().array) ++levels_.back().count;
    return true;
  }
  bool open(bool array) {
    value();
    if (static_cast<int>(levels_.size()) >= kMaxBodyDepth) {
      error_ = "body nested deeper than " + std::to_string(kMaxBodyDepth) + " levels";
      return false;
    }
    levels_.push_back(Level{array, 0, {}});
    return true;
  }
  bool close() {
    if (!levels_.empty()) levels_.pop_back();
    return true;
  }
  // "posting 2: \"mph\": " for a value inside a posting, as the checks word it.
  std::string where() const {
    if (levels_.empty()) return "body: ";
    std::size_t posting_level = 0;
    std::string out = "posting 1: ";
    if (levels_[0].array) {
      // A number directly in the top-level list has not been counted yet.
      out = "posting " + std::to_string(levels_[0].count + (levels_.size() == 1 ? 1 : 0)) + ": ";
      posting_level = 1;
    }
    if (posting_level < levels_.size() && !levels_[posting_level].array)
      out += "\"" + levels_[posting_level].key + "\": ";
    return out;
  }

  nlohmann::detail::json_sax_dom_parser<json> dom_;
  std::vector<Level> levels_;
  std::string error_;
};

}  // namespace

std::vector<PostingRequest> parse_postings_json(std::string_view body, const std::string& default_source) {
  json j;
  BodySax sax(j);
  bool ok = false;
  try {
    ok = json::sax_parse(body.begin(), body.end(), &sax);
  } catch (const json::exception&) {
    ok = false;
  }
  if (!ok) throw std::invalid_argument(sax.error().empty() ? "body is not valid JSON" : sax.error());
  std::vector<PostingRequest> out;
  if (j.is_object()) {
    out.push_back(parse_one_posting(j, "posting 1", default_source));
  } else if (j.is_array()) {
    if (j.empty()) throw std::invalid_argument("no postings in the body");
    for (std::size_t i = 0; i < j.size(); ++i)
      out.push_back(parse_one_posting(j[i], "posting " + std::to_string(i + 1), default_source));
  } else {
    throw std::invalid_argument("expected a posting object or a list of them, got " + describe(j));
  }
  return out;
}

PostingLog::PostingLog(std::vector<Gantry> gantries, PostingRules rules) : table_(gantries), rules_(rules) {}

std::vector<Posting> PostingLog::append(const std::vector<PostingRequest>& requests, std::int64_t posted_at_ns) {
  for (std::size_t i = 0; i < requests.size(); ++i) {
    std::string err = validate_posting(requests[i], table_, rules_);
    if (!err.empty()) throw std::invalid_argument("posting " + std::to_string(i + 1) + ": " + err);
  }
  std::vector<Posting> added;
  added.reserve(requests.size());
  for (const auto& r : requests) {
    Posting p{static_cast<std::int64_t>(postings_.size()) + 1, r.gantry, r.mph, posted_at_ns, r.source, r.operator_name};
    index_.add(p);
    postings_.push_back(p);
    added.push_back(std::move(p));
  }
  return added;
}

Posting PostingLog::append(const PostingRequest& request, std::int64_t posted_at_ns) {
  std::string err = validate_posting(request, table_, rules_);
  if (!err.empty()) throw std::invalid_argument(err);
  return append(std::vector<PostingRequest>{request}, posted_at_ns).front();
}

Snapshot PostingLog::snapshot(std::int64_t now_ns, std::int64_t window_ns) const {
  return build_snapshot(table_.all(), index_, now_ns, window_ns);
}

namespace {

json parse_document(std::string_view text, const std::string& what) {
  try {
    return json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    throw std::invalid_argument(what + ": not valid JSON (at byte " + std::to_string(e.byte) + ")");
  } catch (const json::out_of_range&) {
    throw std::invalid_argument(what + ": a number is out of range (beyond a double)");
  }
}

const json& field(const json& obj, const char* key, const std::string& where) {
  if (!obj.contains(key)) throw std::invalid_argument(where + ": missing \"" + key + "\"");
  return obj.at(key);
}

double number_field(const json& obj, const char* key, const std::string& where) {
  const json& v = field(obj, key, where);
  if (!v.is_number()) throw std::invalid_argument(where + ": \"" + key + "\" must be a number, got " + describe(v));
  return v.get<double>();
}

int int_field(const json& obj, const char* key, const std::string& where) {
  return checked_int(field(obj, key, where), key, where);
}

}  // namespace

Gantry feed_gantry(const corridor::Gantry& g, int default_mph) {
  return Gantry{g.id, corridor::code(g.direction), g.mile_marker, g.lat_deg, g.lon_deg, default_mph};
}

std::vector<Gantry> feed_gantries(const corridor::Table& table, int default_mph) {
  std::vector<Gantry> out;
  out.reserve(table.gantries.size());
  for (const auto& g : table.gantries) out.push_back(feed_gantry(g, default_mph));
  return out;
}

std::vector<Gantry> parse_corridor_json(std::string_view text, int default_mph, std::string_view origin) {
  return feed_gantries(corridor::parse(text, origin), default_mph);
}

std::vector<ScheduledPosting> parse_schedule_json(std::string_view text) {
  json j = parse_document(text, "schedule");
  const json* list = &j;
  std::string where = "schedule";
  if (j.is_object() && j.contains("vsl")) {
    where = "vsl";
    list = &j.at("vsl");
  }
  if (list->is_object()) {
    const json& sect = *list;
    if (sect.contains("mode") && sect.at("mode") != "schedule")
      throw std::invalid_argument(where + ": mode is " + sect.at("mode").dump() + ", not \"schedule\": nothing to replay");
    list = &field(sect, "schedule", where);
    where += ".schedule";
  }
  if (!list->is_array()) throw std::invalid_argument(where + ": expected a list of postings, got " + describe(*list));
  std::vector<ScheduledPosting> out;
  for (std::size_t i = 0; i < list->size(); ++i) {
    const std::string at = where + "[" + std::to_string(i) + "]";
    const json& p = (*list)[i];
    if (!p.is_object()) throw std::invalid_argument(at + ": expected an object, got " + describe(p));
    ScheduledPosting s;
    s.t_s = number_field(p, "t_s", at);
    if (!(s.t_s >= 0 && s.t_s <= 86400 * 7.0)) throw std::invalid_argument(at + ": \"t_s\" must be 0..604800, got " + p.at("t_s").dump());
    s.gantry = int_field(p, "gantry", at);
    s.mph = int_field(p, "mph", at);
    out.push_back(s);
  }
  std::stable_sort(out.begin(), out.end(), [](const ScheduledPosting& a, const ScheduledPosting& b) { return a.t_s < b.t_s; });
  return out;
}

namespace {

void append_csv_field(std::string& out, const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) {
    out += s;
    return;
  }
  out += '"';
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
}

// Splits CSV text into records of fields (RFC 4180 quoting), with each record's line.
struct CsvRecord {
  std::size_t line;
  std::vector<std::string> fields;
};

std::vector<CsvRecord> split_csv(std::string_view text) {
  std::vector<CsvRecord> out;
  std::size_t line = 1, i = 0;
  while (i < text.size()) {
    CsvRecord rec{line, {}};
    std::string fieldv;
    bool in_quotes = false, quoted = false;
    for (; i < text.size(); ++i) {
      char c = text[i];
      if (in_quotes) {
        if (c == '"') {
          if (i + 1 < text.size() && text[i + 1] == '"') fieldv += '"', ++i;
          else in_quotes = false;
        } else {
          if (c == '\n') ++line;
          fieldv += c;
        }
      } else if (c == '"' && fieldv.empty() && !quoted) {
        in_quotes = quoted = true;
      } else if (c == ',') {
        rec.fields.push_back(std::move(fieldv));
        fieldv.clear();
        quoted = false;
      } else if (c == '\n' || c == '\r') {
        if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
        ++i;
        ++line;
        break;
      } else {
        fieldv += c;
      }
    }
    if (in_quotes) throw std::invalid_argument("line " + std::to_string(rec.line) + ": unterminated quoted field");
    rec.fields.push_back(std::move(fieldv));
    if (!(rec.fields.size() == 1 && rec.fields[0].empty())) out.push_back(std::move(rec));
  }
  return out;
}

std::int64_t parse_int_field(const std::string& s, const std::string& where, const char* name) {
  std::int64_t v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || p != s.data() + s.size())
    throw std::invalid_argument(where + ": " + name + " must be a whole number, got \"" + s + "\"");
  return v;
}

}  // namespace

std::string postings_to_csv(const std::vector<Posting>& postings) {
  std::string out = "id,gantry,mph,posted_at,source,operator\n";
  for (const auto& p : postings) {
    out += std::to_string(p.id);
    out += ',';
    out += std::to_string(p.gantry);
    out += ',';
    out += std::to_string(p.mph);
    out += ',';
    out += format_iso8601(p.posted_at_ns);
    out += ',';
    append_csv_field(out, p.source);
    out += ',';
    append_csv_field(out, p.operator_name);
    out += '\n';
  }
  return out;
}

std::vector<Posting> parse_postings_csv(std::string_view text) {
  auto records = split_csv(text);
  if (records.empty()) throw std::invalid_argument("line 1: missing header (id,gantry,mph,posted_at,source,operator)");
  const auto& header = records.front().fields;
  const std::vector<std::string> with_id{"id", "gantry", "mph", "posted_at", "source", "operator"};
  const std::vector<std::string> without_id{"gantry", "mph", "posted_at", "source", "operator"};
  bool has_id = header == with_id;
  if (!has_id && header != without_id)
    throw std::invalid_argument("line " + std::to_string(records.front().line) +
                                ": expected the header id,gantry,mph,posted_at,source,operator");
  std::vector<Posting> out;
  for (std::size_t r = 1; r < records.size(); ++r) {
    const auto& rec = records[r];
    const std::string where = "line " + std::to_string(rec.line);
    const std::size_t want = has_id ? 6 : 5;
    if (rec.fields.size() != want)
      throw std::invalid_argument(where + ": expected " + std::to_string(want) + " fields, got " + std::to_string(rec.fields.size()));
    std::size_t k = 0;
    Posting p;
    if (has_id) {
      const std::string& id = rec.fields[k++];
      p.id = id.empty() ? 0 : parse_int_field(id, where, "id");
    }
    p.gantry = static_cast<int>(parse_int_field(rec.fields[k++], where, "gantry"));
    p.mph = static_cast<int>(parse_int_field(rec.fields[k++], where, "mph"));
    try {
      p.posted_at_ns = parse_iso8601(rec.fields[k++]);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where + ": " + e.what());
    }
    p.source = rec.fields[k++];
    p.operator_name = rec.fields[k++];
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace sail::vsl
