// sail-can's parts: each subcommand's arguments and run_* (one file each), and the
// helpers they share (common.cpp).
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <unistd.h>

#include "sail/can/bus.hpp"
#include "sail/can/dbc.hpp"
#include "sail/can/log.hpp"
#include "sail/cli/usage_error.hpp"

namespace sail::can_tool {

using namespace sail::can;
using sail::cli::UsageError;

// Progress on long work, only when stderr is a terminal: a frame count every 2^20 frames.
class Progress {
 public:
  explicit Progress(const char* what) : what_(what), tty_(isatty(STDERR_FILENO) == 1) {}
  ~Progress() {
    if (shown_) std::fputc('\n', stderr);
  }
  void tick() {
    if (++n_ & 0xFFFFF || !tty_) return;
    std::fprintf(stderr, "\rsail-can: %s %llu frames...", what_, static_cast<unsigned long long>(n_));
    shown_ = true;
  }

 private:
  const char* what_;
  bool tty_;
  bool shown_ = false;
  std::uint64_t n_ = 0;
};

// What loading a DBC reported: warnings (lenient mode's skipped errors) and the standard
// statements the parser does not model (SIG_GROUP_, EV_, ...), skipped with a note.
struct DbcLoad {
  std::uint64_t warnings = 0;
  std::uint64_t skipped_statements = 0;
};
Database load_dbc(const std::string& path, bool strict, DbcLoad* report = nullptr);
// Every --dbc as one database (combine_databases: an id or a message name defined twice
// is an error naming both definitions); the report sums the files'.
Database load_dbcs(const std::vector<std::string>& paths, bool strict, DbcLoad* report = nullptr);
// The --dbc files as messages name them: "a.dbc" or "a.dbc + b.dbc".
std::string dbc_names(const std::vector<std::string>& paths);
LogReadOptions read_options(bool strict, const std::string& format);
void report_read_stats(const LogReader& r, const std::string& path);

// candump's filter argument without the interface's own spelling: "[BUS,]F[,F...]", each F
// an ID:MASK or ID~MASK filter (parse_filter). "can0,343:7FF" passes can0's 0x343 only;
// "343:7FF,300~700" (no bus) applies to every bus. A frame passes a set of specs when some
// spec naming its bus, or naming none, has a filter that passes it (so with only specs that
// name buses, other buses' frames pass nothing, as candump hears only the buses it names).
// Error frames pass no filter.
struct FilterSpec {
  std::string bus;  // empty: every bus
  std::vector<IdFilter> filters;
};
FilterSpec parse_filter_spec(const std::string& text);
class FrameFilter {
 public:
  FrameFilter() = default;
  explicit FrameFilter(const std::vector<std::string>& specs);
  bool empty() const { return specs_.empty(); }
  bool passes(const Frame& f) const;
  // The filters for a bus's kernel (set_filters) when no spec names a bus; else empty.
  std::vector<IdFilter> bus_independent() const;

 private:
  std::vector<FilterSpec> specs_;
  bool names_a_bus_ = false;
};

// ---- decode -------------------------------------------------------------------------
struct DecodeArgs {
  std::vector<std::string> dbcs;
  std::string format = "jsonl", input = "-", input_format, output = "-";
  bool no_choices = false, strict = false, fill = false;
  bool labels = false, all_messages = false;  // csv: choice labels; every DBC message's columns
  double resample = 0;                        // csv: seconds between fixed-rate rows (0: per frame)
  std::vector<std::string> messages, signals, filters;
};
int run_decode(const DecodeArgs& a);

// ---- convert ------------------------------------------------------------------------
struct ConvertArgs {
  std::string in, out, from, to;
  std::vector<std::string> dbcs;
  bool strict = false;
};
int run_convert(const ConvertArgs& a);

// ---- info ---------------------------------------------------------------------------
int run_info(const std::vector<std::string>& dbcs, bool strict);

// ---- dump ---------------------------------------------------------------------------
// Each message (all, or those named): header, bit layout, signals, choices, multiplexing.
int run_dump(const std::vector<std::string>& dbcs, const std::vector<std::string>& messages, bool strict);

// ---- check --------------------------------------------------------------------------
struct CheckArgs {
  std::vector<std::string> dbcs;
  std::string log, input_format, checksum;
  bool strict = false;
  bool missing = false;          // list (and fail on) the DBC's messages the log lacks
  double cycle_tolerance = 0.5;  // a mean period further than this fraction from the DBC cycle fails
};
int run_check(const CheckArgs& a);

// The longest --duration (seconds, 100 years): its nanoseconds must fit an int64 clock.
inline constexpr double kMaxDurationS = 3'155'760'000.0;

// ---- record -------------------------------------------------------------------------
struct RecordArgs {
  std::string bus, output = "-", format;
  std::vector<std::string> filters;
  std::uint64_t count = 0;
  double duration = 0;
  bool fd = false;
};
int run_record(const RecordArgs& a);

// ---- replay -------------------------------------------------------------------------
struct ReplayArgs {
  std::string bus, input, input_format;
  std::vector<std::string> maps;  // canplayer's DEST=SRC: frames of log bus SRC go to DEST
  double speed = 1.0;
  int loop = 1;
  bool fd = false, strict = false;
};
int run_replay(const ReplayArgs& a);

// ---- send ---------------------------------------------------------------------------
int run_send(const std::string& bus_uri, const std::vector<std::string>& frames, bool fd);

// ---- gen ----------------------------------------------------------------------------
struct GenArgs {
  std::vector<std::string> dbcs;
  std::string bus, checksum, output, output_bus = "vcan0";
  std::vector<std::string> messages, sets;
  double duration = 0, default_cycle_ms = 100;
  std::uint64_t count = 0, seed = 1;
  bool strict = false;
};
int run_gen(const GenArgs& a);

// ---- monitor ------------------------------------------------------------------------
struct MonitorArgs {
  std::vector<std::string> dbcs;
  std::string source = "-", input_format;
  double window = 2.0;
  bool once = false, realtime = false, no_choices = false, strict = false;
};
int run_monitor(const MonitorArgs& a);

// ---- plot ---------------------------------------------------------------------------
struct PlotArgs {
  std::vector<std::string> dbcs;
  std::string log, output = "plot.html", input_format;
  std::vector<std::string> signals;
  bool strict = false;
};
int run_plot(const PlotArgs& a);

}  // namespace sail::can_tool
