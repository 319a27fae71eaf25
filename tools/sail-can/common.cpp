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
    std::fprintf(stderr, "sail-can: %s:%llu: %s (line skipped)\n", e.source.c_str(),
                 static_cast<unsigned long long>(e.line), e.message.c_str());
  };
  o.on_warning = [](const LogError& e) {
    std::fprintf(stderr, "sail-can: warning: %s:%llu: %s\n", e.source.c_str(), static_cast<unsigned long long>(e.line),
                 e.message.c_str());
  };
  return o;
}

void report_read_stats(const LogReader& r, const std::string& path) {
  const auto& s = r.stats();
  if (s.bad_lines || s.repaired || s.events_skipped)
    std::fprintf(stderr,
                 "sail-can: %s: %llu frames read, %llu bad line(s) skipped, %llu repaired, %llu non-frame event(s) "
                 "skipped\n",
                 path.c_str(), static_cast<unsigned long long>(s.frames), static_cast<unsigned long long>(s.bad_lines),
                 static_cast<unsigned long long>(s.repaired), static_cast<unsigned long long>(s.events_skipped));
}

}  // namespace sail::can_tool
