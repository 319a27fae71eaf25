// sail-can plot: chosen signals of a log as one self-contained HTML page of SVG charts, one
// per unit (sail/can/plot.hpp draws it; this file reads the log and writes the page).
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "sail/can/codec.hpp"
#include "sail/can/plot.hpp"

#include "sail_can.hpp"

namespace sail::can_tool {

int run_plot(const PlotArgs& a) {
  Codec codec(load_dbcs(a.dbcs, a.strict));
  std::vector<PlotSignal> chosen;
  try {
    chosen = select_signals(codec, a.signals);
  } catch (const std::invalid_argument& e) {
    throw UsageError(std::string(e.what()) + " in " + dbc_names(a.dbcs));
  }
  PlotBuilder builder(codec, std::move(chosen));
  auto reader = open_log_reader(a.log, read_options(a.strict, a.input_format));
  {
    Progress progress("read");
    while (auto f = reader->next()) {
      progress.tick();
      builder.add(*f);
    }
  }
  report_read_stats(*reader, a.log);
  const std::string log_name = a.log == "-" ? "stdin" : a.log;
  if (builder.frames() == 0) throw std::runtime_error(log_name + ": no frames to plot");
  // Signals named on the command line that the log never carries: in the legend as
  // "(no samples)" and named here. Without SIGNAL arguments they are left out.
  const bool named = !a.signals.empty();
  if (named)
    for (std::size_t i = 0; i < builder.signals().size(); ++i)
      if (builder.series(i).empty())
        std::fprintf(stderr, "sail-can: %s: no sample in %s\n", builder.signals()[i].name.c_str(), log_name.c_str());
  const PlotPage page = builder.page(log_name, named);
  const std::string html = make_plot_html(page);
  if (a.output == "-") {
    std::fwrite(html.data(), 1, html.size(), stdout);
    if (std::fflush(stdout) != 0) throw std::runtime_error(std::string("stdout: cannot write: ") + std::strerror(errno));
    return 0;
  }
  std::FILE* f = std::fopen(a.output.c_str(), "wb");
  if (!f) throw std::runtime_error(a.output + ": cannot open for writing: " + std::strerror(errno));
  const bool ok = std::fwrite(html.data(), 1, html.size(), f) == html.size();
  if (std::fclose(f) != 0 || !ok) throw std::runtime_error(a.output + ": cannot write: " + std::strerror(errno));
  std::fprintf(stderr, "sail-can: wrote %s: %zu chart(s), one per unit; %s\n", a.output.c_str(), page.charts.size(),
               page.summary.c_str());
  return 0;
}

}  // namespace sail::can_tool
