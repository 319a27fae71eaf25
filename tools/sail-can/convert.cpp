// sail-can convert: a log from one format to another (or to decoded CSV).
#include <cstdio>
#include <memory>

#include "sail/can/codec.hpp"

#include "sail_can.hpp"

namespace sail::can_tool {

int run_convert(const ConvertArgs& a) {
  LogFormat to;
  if (!a.to.empty()) to = parse_log_format(a.to);
  else if (auto f = format_from_extension(a.out)) to = *f;
  else throw UsageError("cannot tell the output format from '" + a.out + "': give --to candump|libpanda|asc|blf|csv");
  auto reader = open_log_reader(a.in, read_options(a.strict, a.from));
  std::unique_ptr<LogWriter> writer;
  std::unique_ptr<Codec> codec;
  if (to == LogFormat::csv) {
    if (a.dbcs.empty()) throw UsageError("the decoded CSV needs a DBC: add --dbc FILE (or use --to libpanda for raw CSV)");
    codec = std::make_unique<Codec>(load_dbcs(a.dbcs, a.strict));
    writer = make_decoded_csv_writer(a.out, *codec);
  } else {
    writer = open_log_writer(a.out, to);
  }
  std::uint64_t n = 0;
  Progress progress("converted");
  while (auto f = reader->next()) {
    progress.tick();
    writer->write(*f);
    ++n;
  }
  writer->close();
  report_read_stats(*reader, a.in);
  auto u = [](std::uint64_t v) { return static_cast<unsigned long long>(v); };
  const std::uint64_t dropped = writer->dropped();
  if (dropped) {
    std::string why = writer->dropped_reasons();
    std::fprintf(stderr, "sail-can: %llu frame(s) could not be written in %s format%s%s\n", u(dropped),
                 std::string(to_string(to)).c_str(), why.empty() ? "" : ": ", why.c_str());
    std::fprintf(stderr, "sail-can: converted %llu of %llu frames (%llu left out)\n", u(n - dropped), u(n), u(dropped));
  } else {
    std::fprintf(stderr, "sail-can: converted %llu frames\n", u(n));
  }
  return 0;
}

}  // namespace sail::can_tool
