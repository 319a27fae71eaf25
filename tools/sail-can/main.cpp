// sail-can: CAN logs and buses from the command line, in the spirit of can-utils and
// cantools: decode, convert, info, check, record, replay, send, gen, monitor, plot. This file is the command
// line; each subcommand is a file of its own (decode.cpp, ...).
#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "sail/cli/exit.hpp"
#include "sail/cli/numbers.hpp"
#include "sail_can.hpp"

using namespace sail::can_tool;

int main(int argc, char** argv) {
  CLI::App app{
      "sail-can: decode, convert, check, dump, monitor, plot, record, replay, send and generate CAN traffic.\n"
      "Logs: candump -L (.log), libpanda CSV (.csv), Vector ASC (.asc), Vector BLF (.blf); '-' is stdin/stdout.\n"
      "Buses: socketcan:IFACE, udp://HOST:PORT?peer=HOST:PORT (cannelloni format), sim:NAME.\n"
      "Examples:\n"
      "  sail-can decode --dbc dbc/toyota_rav4_tss2.dbc drive.csv\n"
      "  sail-can decode --dbc dbc/toyota_rav4_tss2.dbc --dbc dbc/sail_firmware.dbc bench-out/i24_morning/bus.log\n"
      "  sail-can convert drive.csv drive.log\n"
      "  sail-can convert bus.log bus.blf\n"
      "  sail-can check --dbc dbc/toyota_rav4_tss2.dbc --checksum toyota drive.log\n"
      "  sail-can dump --dbc dbc/toyota_rav4_tss2.dbc ACC_CONTROL\n"
      "  sail-can record --bus socketcan:can0 -o drive.log --filter 343:7FF\n"
      "  candump -L can0 | sail-can monitor --dbc dbc/toyota_rav4_tss2.dbc\n"
      "  sail-can plot --dbc dbc/toyota_rav4_tss2.dbc drive.log 'SPEED.*' -o speed.html",
      "sail-can"};
  app.set_version_flag("--version", std::string("sail-can ") + SAIL_VERSION);
  app.require_subcommand(1);
  app.fallthrough();

  DecodeArgs dec;
  auto* c_decode = app.add_subcommand("decode", "Decode a log with a DBC to JSON lines, wide CSV or text");
  c_decode->add_option("--dbc", dec.dbcs, "DBC file (repeatable: --dbc A --dbc B decodes with both; an id or message name defined twice is an error)")->required()->allow_extra_args(false)->check(CLI::ExistingFile);
  c_decode->add_option("--format", dec.format, "jsonl (one object per frame), csv (wide: t + one \"MESSAGE.SIGNAL [unit]\" column per signal of the messages the log carries) or text")
      ->capture_default_str();
  c_decode->add_flag("--no-choices", dec.no_choices, "jsonl, text: print choice values as numbers, not labels");
  c_decode->add_flag("--labels", dec.labels, "csv: write choice labels, not numbers (csv writes numbers by default)");
  c_decode->add_flag("--strict", dec.strict, "Refuse DBC and log problems that lenient mode skips with a warning");
  c_decode->add_option("--messages", dec.messages, "Only these messages (names, comma separated)")->delimiter(',')->allow_extra_args(false);
  c_decode->add_option("--signals", dec.signals,
                       "Only these signals: MESSAGE.SIGNAL or SIGNAL, globs allowed (comma separated; e.g. 'SPEED.*,*GAS*')")
      ->delimiter(',')->allow_extra_args(false);
  c_decode->add_option("--filter", dec.filters,
                       "candump filter: [BUS,]ID:MASK or ID~MASK (inverted), several comma separated, hex "
                       "(e.g. can0,343:7FF or 2E4:7FF,300~700); repeatable, a frame passes when any filter of a "
                       "--filter naming its bus (or none) passes")
      ->allow_extra_args(false);
  c_decode->add_flag("--fill", dec.fill, "csv: repeat each signal's last value in every row");
  c_decode->add_option("--resample", dec.resample,
                       "csv: one row every SECONDS from the first frame, holding each signal's latest value")
      ->check(sail::cli::finite_above(0, 3600));
  c_decode->add_flag("--all-messages", dec.all_messages,
                     "csv: a column for every signal of the DBC, even of messages the log lacks (streams: no "
                     "first pass; the same header for every log)");
  c_decode->add_option("--input-format", dec.input_format, "candump|libpanda|asc|blf (default: detected from content)");
  c_decode->add_option("-o,--output", dec.output, "Output file (default: stdout)");
  c_decode->add_option("LOG", dec.input, "Log file, or - for stdin")->capture_default_str();

  ConvertArgs conv;
  auto* c_convert = app.add_subcommand("convert", "Convert a log between candump, libpanda CSV, ASC, BLF and decoded CSV");
  c_convert->add_option("IN", conv.in, "Input log (- for stdin)")->required();
  c_convert->add_option("OUT", conv.out, "Output log (- for stdout)")->required();
  c_convert->add_option("--from", conv.from, "Input format (default: detected)");
  c_convert->add_option("--to", conv.to, "Output format: candump|libpanda|asc|blf|csv (default: from OUT's extension; blf needs a seekable OUT, not a pipe)");
  c_convert->add_option("--dbc", conv.dbcs, "DBC for --to csv (decoded wide CSV; repeatable)")->allow_extra_args(false)->check(CLI::ExistingFile);
  c_convert->add_flag("--strict", conv.strict, "Stop at the first bad line instead of skipping it");

  std::vector<std::string> info_dbcs;
  bool info_strict = false;
  auto* c_info = app.add_subcommand("info", "List a DBC's messages, signals and cycle times");
  c_info->add_option("--dbc", info_dbcs, "DBC file (repeatable: --dbc A --dbc B decodes with both; an id or message name defined twice is an error)")->required()->allow_extra_args(false)->check(CLI::ExistingFile);
  c_info->add_flag("--strict", info_strict, "Refuse what lenient parsing skips");

  std::vector<std::string> dump_dbcs, dump_messages;
  bool dump_strict = false;
  auto* c_dump = app.add_subcommand(
      "dump", "Each message's id, length, cycle, senders, checksum, bit layout, signals, choices and multiplexing");
  c_dump->add_option("--dbc", dump_dbcs, "DBC file (repeatable)")->required()->allow_extra_args(false)->check(CLI::ExistingFile);
  c_dump->add_flag("--strict", dump_strict, "Refuse what lenient parsing skips");
  c_dump->add_option("MESSAGE", dump_messages, "Only these messages (names; default: all)");

  CheckArgs chk;
  auto* c_check = app.add_subcommand(
      "check", "Per message: count, rate, period jitter, checksum/counter failures, length mismatches (exit 1 if any)");
  c_check->add_option("--dbc", chk.dbcs, "DBC file (repeatable: --dbc A --dbc B decodes with both; an id or message name defined twice is an error)")->required()->allow_extra_args(false)->check(CLI::ExistingFile);
  c_check->add_option("--checksum", chk.checksum,
                      "Checksum scheme for messages with a CHECKSUM signal: toyota or none (default: only messages "
                      "whose SailChecksum attribute names one)");
  c_check->add_option("--input-format", chk.input_format, "candump|libpanda|asc|blf (default: detected)");
  c_check->add_flag("--strict", chk.strict, "Stop at the first bad line");
  c_check->add_flag("--missing", chk.missing, "List the DBC's messages the log never carries, and fail on them");
  c_check->add_option("--cycle-tolerance", chk.cycle_tolerance,
                      "Fail a message whose mean period is further than this fraction from its DBC cycle time "
                      "(GenMsgCycleTime; 0.5 = 50%)")
      ->capture_default_str()->check(sail::cli::finite_above(0, 100));
  c_check->add_option("LOG", chk.log, "Log file, or - for stdin")->required();

  RecordArgs rec;
  auto* c_record = app.add_subcommand("record", "Record a bus to a log (candump -L format by default) until Ctrl-C");
  c_record->add_option("--bus", rec.bus, "Bus URI")->required();
  c_record->add_option("-o,--output", rec.output, "Output log (default: stdout)");
  c_record->add_option("--format", rec.format, "candump|libpanda|asc|blf (default: from the extension, else candump)");
  c_record->add_option("--filter", rec.filters,
                       "candump filter: [BUS,]ID:MASK or ID~MASK (inverted), several comma separated, hex "
                       "(e.g. 343:7FF, can0,343:7FF,2E4:7FF, 300~700); repeatable")
      ->allow_extra_args(false);
  c_record->add_option("--count", rec.count, "Stop after N frames");
  c_record->add_option("--duration", rec.duration, "Stop after S seconds")->check(sail::cli::finite_in(0, sail::cli::kMaxSeconds));
  c_record->add_flag("--fd", rec.fd, "Receive CAN FD frames too (socketcan)");

  ReplayArgs rep;
  auto* c_replay = app.add_subcommand("replay", "Send a log's frames with their recorded timing");
  c_replay->add_option("--bus", rep.bus, "Bus URI for every frame (or for the frames no --map routes)");
  c_replay->add_option("--map", rep.maps,
                       "canplayer's DEST=SRC: frames the log has on bus SRC go to DEST (an interface name, "
                       "as socketcan:DEST, or a bus URI); repeatable. With --map and no --bus, unmapped "
                       "buses' frames are skipped and counted")
      ->allow_extra_args(false);
  c_replay->add_option("--speed", rep.speed, "Time scale: 2 = twice as fast")->capture_default_str()->check(sail::cli::finite_above(0, 1e6));
  c_replay->add_option("--loop", rep.loop, "Passes over the log (0 = forever)")->capture_default_str()->check(CLI::Range(0, 1'000'000));
  c_replay->add_flag("--fd", rep.fd, "Enable CAN FD on the socket (socketcan)");
  c_replay->add_option("--input-format", rep.input_format, "candump|libpanda|asc|blf (default: detected)");
  c_replay->add_option("LOG", rep.input, "Log file, or - for stdin")->required();

  std::string send_bus;
  std::vector<std::string> send_frames;
  bool send_fd = false;
  auto* c_send = app.add_subcommand("send", "Send frames given in cansend syntax (123#DEAD, 1ABCDEF0#00, 123#R, 123##1DEAD)");
  c_send->add_option("--bus", send_bus, "Bus URI")->required();
  c_send->add_flag("--fd", send_fd, "Enable CAN FD on the socket");
  c_send->add_option("FRAME", send_frames, "Frames to send")->required();

  GenArgs gen;
  auto* c_gen = app.add_subcommand(
      "gen", "Send each DBC message at its cycle time with random or given values (to a bus, or to a log in simulated time)");
  c_gen->add_option("--dbc", gen.dbcs, "DBC file (repeatable: --dbc A --dbc B decodes with both; an id or message name defined twice is an error)")->required()->allow_extra_args(false)->check(CLI::ExistingFile);
  c_gen->add_option("--bus", gen.bus, "Bus URI (real time)");
  c_gen->add_option("-o,--output", gen.output, "Write a log instead, in simulated time starting at 1436509052 s");
  c_gen->add_option("--log-bus", gen.output_bus, "Bus name written into the log with -o")->capture_default_str();
  c_gen->add_option("--messages", gen.messages, "Only these messages (names, comma separated)")->delimiter(',')->allow_extra_args(false);
  c_gen->add_option("--set", gen.sets, "MESSAGE.SIGNAL=VALUE, a number or a choice label (repeatable)");
  c_gen->add_option("--duration", gen.duration, "Stop after S seconds");  // gen.cpp checks it
  c_gen->add_option("--count", gen.count, "Stop after N frames");
  c_gen->add_option("--seed", gen.seed, "Random seed")->capture_default_str();
  c_gen->add_option("--default-cycle-ms", gen.default_cycle_ms, "Cycle for messages without GenMsgCycleTime")
      ->capture_default_str();
  c_gen->add_option("--checksum", gen.checksum, "Write checksums with this scheme (toyota) into CHECKSUM signals");

  MonitorArgs mon;
  auto* c_monitor = app.add_subcommand(
      "monitor", "Live table of each message's latest signal values, rate and age (like cantools monitor)");
  c_monitor->footer(
      "SOURCE is a bus URI (socketcan:can0, udp://HOST:PORT, sim:NAME) or a log file; '-' or none is stdin.\n"
      "On a terminal the table redraws up to 10 times a second until q or Ctrl-C; otherwise, or with\n"
      "--once, it is printed once at the end of input. Rates count the last --window seconds; ages are\n"
      "seconds since a message's newest frame; ids the DBC lacks get one line each.\n"
      "Examples:\n"
      "  candump -L can0 | sail-can monitor --dbc dbc/toyota_rav4_tss2.dbc\n"
      "  sail-can monitor --dbc dbc/toyota_rav4_tss2.dbc socketcan:can0\n"
      "  sail-can monitor --dbc dbc/toyota_rav4_tss2.dbc --realtime traffic.log     # paced: looks live\n"
      "  sail-can monitor --dbc dbc/toyota_rav4_tss2.dbc --once tests/fuzz/seeds/sample.log\n");
  c_monitor->add_option("--dbc", mon.dbcs, "DBC file (repeatable)")->required()->allow_extra_args(false)->check(CLI::ExistingFile);
  c_monitor->add_flag("--once", mon.once, "Print the table once at the end of input (a bus: at Ctrl-C), even on a terminal");
  c_monitor->add_flag("--realtime", mon.realtime, "A log: deliver its frames at their recorded pace (default: as fast as read)");
  c_monitor->add_option("--window", mon.window, "Seconds of frames the rate counts")->capture_default_str();
  c_monitor->add_flag("--no-choices", mon.no_choices, "Choice values as numbers alone, not 'label (number)'");
  c_monitor->add_option("--input-format", mon.input_format, "candump|libpanda|asc|blf (default: detected)");
  c_monitor->add_flag("--strict", mon.strict, "Refuse DBC and log problems that lenient mode skips with a warning");
  c_monitor->add_option("SOURCE", mon.source, "Bus URI, log file, or - for stdin")->capture_default_str();

  PlotArgs plt;
  auto* c_plot = app.add_subcommand(
      "plot", "Signals of a log as one self-contained HTML page of SVG charts, one per unit (like cantools plot)");
  c_plot->footer(
      "SIGNAL is MESSAGE.SIGNAL or a signal's name, with glob patterns (* any run, ? one character):\n"
      "'SPEED.*' is every signal of SPEED, '*WHEEL*' every signal whose name holds WHEEL. A pattern\n"
      "matching no signal of the DBC is an error; no SIGNAL plots every signal the log carries.\n"
      "Time runs in seconds from the log's first frame; long logs keep each pixel column's min and max.\n"
      "Examples:\n"
      "  sail-can gen --dbc dbc/toyota_rav4_tss2.dbc --duration 10 -o traffic.log\n"
      "  sail-can plot --dbc dbc/toyota_rav4_tss2.dbc traffic.log 'SPEED.*' '*WHEEL*' -o speeds.html\n"
      "  sail-can plot --dbc dbc/toyota_rav4_tss2.dbc --dbc dbc/sail_firmware.dbc bench-out/i24_morning/bus.log ACC_CONTROL.ACCEL_CMD\n");
  c_plot->add_option("--dbc", plt.dbcs, "DBC file (repeatable)")->required()->allow_extra_args(false)->check(CLI::ExistingFile);
  c_plot->add_option("-o,--output", plt.output, "HTML file, or - for stdout")->capture_default_str();
  c_plot->add_option("--input-format", plt.input_format, "candump|libpanda|asc|blf (default: detected)");
  c_plot->add_flag("--strict", plt.strict, "Refuse DBC and log problems that lenient mode skips with a warning");
  c_plot->add_option("LOG", plt.log, "Log file, or - for stdin")->required();
  c_plot->add_option("SIGNAL", plt.signals, "MESSAGE.SIGNAL or SIGNAL glob patterns (default: every signal in the log)");

  if (auto rc = sail::cli::parse(app, argc, argv)) return *rc;
  return sail::cli::run("sail-can", [&] {
    if (c_decode->parsed()) return run_decode(dec);
    if (c_convert->parsed()) return run_convert(conv);
    if (c_info->parsed()) return run_info(info_dbcs, info_strict);
    if (c_dump->parsed()) return run_dump(dump_dbcs, dump_messages, dump_strict);
    if (c_check->parsed()) return run_check(chk);
    if (c_record->parsed()) return run_record(rec);
    if (c_replay->parsed()) return run_replay(rep);
    if (c_send->parsed()) return run_send(send_bus, send_frames, send_fd);
    if (c_gen->parsed()) return run_gen(gen);
    if (c_monitor->parsed()) return run_monitor(mon);
    if (c_plot->parsed()) return run_plot(plt);
    return 0;
  });
}
