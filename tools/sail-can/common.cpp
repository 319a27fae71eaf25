// The helpers every subcommand shares: the DBC and log readers with sail-can's warnings.
#include <cstdio>

#include "sail_can.hpp"

namespace sail::can_tool {

Database load_dbc(const std::string& path, bool strict) {
  DbcParseOptions o;
  o.strict = strict;
  o.on_warning = [](const Diagnostic& d) { std::fprintf(stderr, "sail-can: warning: %s\n", d.str().c_str()); };
  return parse_dbc_file(path, o);
}

LogReadOptions read_options(bool strict, const std::string& format) {
  LogReadOptions o;
  o.strict = strict;
  if (!format.empty()) o.format = parse_log_format(format);
  o.on_error = [](const LogError& e) {
    std::fprintf(stderr, "sail-can: %s:%llu: %s (line skipped)\n", e.source.c_str(),
                 static_cast<unsigned long long>(e.line), e.message.c_str());
  };
  return o;
}

void report_read_stats(const LogReader& r, const std::string& path) {
  const auto& s = r.stats();
  if (s.bad_lines || s.repaired)
    std::fprintf(stderr, "sail-can: %s: %llu frames read, %llu bad line(s) skipped, %llu repaired\n",
                 path.c_str(), static_cast<unsigned long long>(s.frames),
                 static_cast<unsigned long long>(s.bad_lines), static_cast<unsigned long long>(s.repaired));
}

}  // namespace sail::can_tool
