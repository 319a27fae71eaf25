// The helpers every subcommand shares: the DBC and log readers with sail-can's warnings.
#include <cstdio>
#include <map>
#include <string>

#include "sail_can.hpp"

namespace sail::can_tool {

Database load_dbc(const std::string& path, bool strict, DbcLoad* report) {
  DbcParseOptions o;
  o.strict = strict;
  std::uint64_t warnings = 0;
  // Standard statements the parser does not model, one note per keyword: how many and
  // where the first is (a DBC may hold thousands of SIG_GROUP_ lines).
  struct Skipped {
    std::uint64_t n = 0;
    std::string first;
  };
  std::map<std::string, Skipped> skipped;
  o.on_warning = [&](const Diagnostic& d) {
    ++warnings;
    std::fprintf(stderr, "sail-can: warning: %s\n", d.str().c_str());
  };
  o.on_skipped = [&](const Diagnostic& d, std::string_view keyword) {
    auto& k = skipped[std::string(keyword)];
    if (k.n++ == 0) k.first = d.where.str();
  };
  Database db = parse_dbc_file(path, o);
  std::uint64_t total = 0;
  for (const auto& [kw, k] : skipped) {
    total += k.n;
    std::fprintf(stderr, "sail-can: note: %s: %llu %s statement(s) skipped (not supported), the first at %s\n",
                 path.c_str(), static_cast<unsigned long long>(k.n), kw.c_str(), k.first.c_str());
  }
  if (report) *report = DbcLoad{warnings, total};
  return db;
}

Database load_dbcs(const std::vector<std::string>& paths, bool strict, DbcLoad* report) {
  std::vector<Database> parts;
  DbcLoad total;
  for (const auto& p : paths) {
    DbcLoad one;
    parts.push_back(load_dbc(p, strict, &one));
    total.warnings += one.warnings;
    total.skipped_statements += one.skipped_statements;
  }
  if (report) *report = total;
  return combine_databases(std::move(parts));
}

std::string dbc_names(const std::vector<std::string>& paths) {
  std::string s;
  for (const auto& p : paths) s += (s.empty() ? "" : " + ") + p;
  return s;
}

LogReadOptions read_options(bool strict, const std::string& format) {
  LogReadOptions o;
  o.strict = strict;
  if (!format.empty()) o.format = parse_log_format(format);
  o.on_error = [](const LogError& e) {
    std::fprintf(stderr, "sail-can: %s: %s (%s)\n", error_position(e).c_str(), e.message.c_str(),
                 e.byte_offset ? "skipped" : "line skipped");
  };
  o.on_warning = [](const LogError& e) {
    std::fprintf(stderr, "sail-can: warning: %s: %s\n", error_position(e).c_str(), e.message.c_str());
  };
  return o;
}

void report_read_stats(const LogReader& r, const std::string& path) {
  const auto& s = r.stats();
  if (s.bad_lines || s.repaired || s.events_skipped) {
    std::string repaired = std::to_string(s.repaired) + " repaired";
    if (s.repaired) repaired += " (" + describe_repairs(s) + ", each line named above)";
    std::fprintf(stderr, "sail-can: %s: %llu frames read, %llu bad line(s) skipped, %s, %llu non-frame event(s) skipped\n",
                 path.c_str(), static_cast<unsigned long long>(s.frames), static_cast<unsigned long long>(s.bad_lines),
                 repaired.c_str(), static_cast<unsigned long long>(s.events_skipped));
  }
}

FilterSpec parse_filter_spec(const std::string& text) {
  FilterSpec spec;
  std::size_t pos = 0;
  bool first = true;
  while (pos <= text.size()) {
    std::size_t comma = text.find(',', pos);
    if (comma == std::string::npos) comma = text.size();
    std::string part = text.substr(pos, comma - pos);
    pos = comma + 1;
    if (part.empty()) throw UsageError("--filter '" + text + "': an empty filter between commas");
    // candump's first item is the interface; a filter always holds ':' or '~'.
    if (first && part.find_first_of(":~#") == std::string::npos) {
      spec.bus = part;
    } else {
      if (part.find_first_of("jJ") != std::string::npos && part.find_first_of(":~") == std::string::npos)
        throw UsageError("--filter '" + text + "': candump's 'j' (join filters with AND) is not supported");
      try {
        spec.filters.push_back(parse_filter(part));
      } catch (const std::invalid_argument& e) {
        throw UsageError("--filter '" + text + "': " + e.what());
      }
    }
    first = false;
    if (comma == text.size()) break;
  }
  if (spec.filters.empty()) throw UsageError("--filter '" + text + "': no ID:MASK or ID~MASK filter after the bus name");
  return spec;
}

FrameFilter::FrameFilter(const std::vector<std::string>& specs) {
  for (const auto& s : specs) {
    specs_.push_back(parse_filter_spec(s));
    if (!specs_.back().bus.empty()) names_a_bus_ = true;
  }
}

bool FrameFilter::passes(const Frame& f) const {
  if (specs_.empty()) return true;
  for (const auto& s : specs_)
    if ((s.bus.empty() || s.bus == f.bus.view()) && passes_filters(s.filters, f, false)) return true;
  return false;
}

std::vector<IdFilter> FrameFilter::bus_independent() const {
  std::vector<IdFilter> out;
  if (names_a_bus_) return out;
  for (const auto& s : specs_) out.insert(out.end(), s.filters.begin(), s.filters.end());
  return out;
}

}  // namespace sail::can_tool
