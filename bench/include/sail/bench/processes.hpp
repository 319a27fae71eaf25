// Processes mode (and the guest side of vm mode): the real programs as separate processes
// in real time, as on the bench: sail-vsl serve (HTTP on loopback), sail-plant --realtime
// and sail-firmware, talking CAN over a bus and NMEA over a pty.
//
// Topology (a udp:// endpoint has exactly one peer, cannelloni-style, so the loopback bus
// is a pair and nothing else can listen in):
//   udp       sail-plant udp://127.0.0.1:A?peer=127.0.0.1:B  <->  sail-firmware udp://B?peer=A.
//             The plant records the bus (--record bus.log): every frame it sends at its
//             send time and every frame it receives (ACC_CONTROL, the firmware's telemetry)
//             at its receive time: the whole bus, as the pair is the whole bus. A third
//             listener (sail-can record) would need a hub that udp:// does not have.
//   socketcan:IFACE (vm mode, a real vcan0): plant and firmware both on IFACE, the bus
//             recorded by can-utils `candump -L IFACE` into bus.log, kernel time stamps.
//   GPS       sail-plant --gps pty:RUN/gps (the plant makes the pty and the link);
//             sail-firmware --gps RUN/gps once the link exists. The plant also writes every
//             sentence to gps.nmea (--gps-log).
//   VSL       sail-vsl init (a fresh database of the corridor's gantries), then sail-vsl
//             serve --listen 127.0.0.1:0 with a random bearer token (file mode 600); the
//             port is read from its "serving http://..." line. The plant POSTs the traffic
//             operations' postings itself (sail-plant --vsl-url --vsl-token-file), and the
//             firmware fetches http://127.0.0.1:PORT/vsl/current.json.
// Each child has its own process group (a Ctrl-C reaches the bench, which stops them in
// order: see ProcessesOptions::stop_requested) and gets SIGTERM if the bench dies.
// Start order: vsl (ready when it prints its URL), [candump], plant, firmware (when the
// GPS link exists). The run ends when the plant ends its scenario; then the firmware, the
// recorder and the server get SIGINT, and SIGKILL after stop_grace_s. A process that ended
// before it was told to (other than the plant finishing), or that did not exit 0 (the plant:
// 0, or 3 after a collision), is reported with its status and its last stderr lines.
//
// hil (external_controller): the controller is not started here: it is whatever runs on
// the other end of the bus (a Raspberry Pi with sail-firmware). The bench PC side is the
// same but for the firmware: sail-vsl serve listens where the Pi can reach it (vsl_listen),
// sail-plant sends the GPS to the Pi (gps_out, e.g. serial:/dev/ttyUSB0?baud=9600) and
// holds its scenario clock until the controller's first ACC_CONTROL is on the bus
// (sail-plant --wait-for-controller controller_timeout_s; none in time: the run fails
// with that reason). bus: socketcan:IFACE (candump -L records) or a udp:// URI of the
// plant's end of a cannelloni-style pair (the plant records, as the pair is the bus).
// telemetry.log stays on the Pi; the report reads the firmware's telemetry frames.
//
// Outputs in DIR: bus.log, plant.csv (sail-plant --log), gps.nmea, postings.jsonl,
// telemetry.log (sail-firmware's state lines), logs/<program>.stderr, then timeseries.csv,
// report.json, report.html rebuilt from bus.log and plant.csv (from_log.hpp). vsl.jsonl is
// not written in this mode: the snapshots travel over HTTP inside sail-firmware.
#pragma once

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <condition_variable>
#include <string>
#include <thread>
#include <vector>

#include "sail/bench/from_log.hpp"

namespace sail::bench {

// One child process: argv[0] is the program's path (no PATH search unless it has no '/'),
// stdin /dev/null, stdout to `stdout_path` ("" = /dev/null), stderr through a pipe that a
// thread drains into `stderr_log` (the whole text) and a buffer of the last lines.
class ChildProcess {
 public:
  ChildProcess(std::string name, std::vector<std::string> argv, const std::filesystem::path& stderr_log,
               const std::string& stdout_path = "");
  // SIGKILLs the child if it still runs, and reaps it.
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  [[nodiscard]] pid_t pid() const noexcept { return pid_; }
  // Reaps without blocking; true when the child has ended.
  bool poll();
  // Waits until the child ends or `timeout` passes; true when it ended.
  bool wait_for(std::chrono::milliseconds timeout);
  void send_signal(int sig);
  // SIGINT, up to `grace` for it to end, then SIGKILL. True when SIGINT was enough.
  bool stop(std::chrono::milliseconds grace);
  // Waits for a stderr line containing `needle`: the line, or nullopt when the child ended
  // or `timeout` passed first.
  std::optional<std::string> wait_for_line(const std::string& needle, std::chrono::milliseconds timeout);
  // The last stderr lines (at most 20), oldest first; complete once the child has ended.
  [[nodiscard]] std::vector<std::string> last_lines() const;

  [[nodiscard]] bool ended() const noexcept { return ended_; }
  [[nodiscard]] int exit_code() const noexcept { return exit_code_; }      // -1 when signalled
  [[nodiscard]] int term_signal() const noexcept { return term_signal_; }  // 0 when exited
  // "exit 0", "exit 3", "killed by SIGKILL", "running".
  [[nodiscard]] std::string status_text() const;

 private:
  void drain(int fd, const std::filesystem::path& log_path);
  void record_status(int status);
  std::string name_;
  pid_t pid_ = -1;
  bool ended_ = false;
  int exit_code_ = -1, term_signal_ = 0;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::string> lines_;
  bool stderr_closed_ = false;
  std::thread drainer_;
};

struct ProcessesOptions {
  std::string scenario_path;
  std::optional<std::uint64_t> seed;    // written into a copy of the scenario
  std::optional<double> duration_s;     // sail-plant --duration
  std::string params_path;              // sail-plant --params
  std::string firmware_config_path;     // sail-firmware --config
  std::string bin_dir;                  // sail-plant, sail-firmware, sail-vsl; "" = next to this program
  std::string bus = "udp";              // "udp" (loopback pair) or "socketcan:IFACE" (candump records);
                                        // hil: also udp://LOCAL?peer=REMOTE (the plant's end)
  std::string mode = "processes";       // report.json's mode
  bool external_controller = false;     // hil: start no firmware, wait for the one on the bus
  std::string gps_out;                  // hil: sail-plant --gps (serial:DEV?baud=N, pty:LINK, tcp://...)
  std::string vsl_listen = "127.0.0.1:0";  // sail-vsl serve --listen (hil: where the Pi reaches it)
  double controller_timeout_s = 60.0;   // hil: how long the plant waits for ACC_CONTROL
  double snapshot_period_s = 15.0;      // sail-vsl serve --snapshot-period (the feed's 15 s)
  double startup_timeout_s = 15.0;      // for the server's URL and the GPS link
  double stop_grace_s = 5.0;            // SIGINT to SIGKILL
  AnalysisConfig analysis;
  bool progress = true;                 // one line per step on stderr
  // Called about every 50 ms while the scenario runs: the seconds since its clock started
  // (hil: since the controller's first ACC_CONTROL) and the scenario's duration (the shell's
  // progress line on a terminal).
  std::function<void(double elapsed_s, double duration_s)> on_tick;
  // Where the progress lines ("sail-bench: started ...") go; unset: stderr. The shell
  // clears its progress line before each.
  std::function<void(const std::string&)> on_message;
  // Set (by a signal handler) to end the run early: everything is stopped in order and
  // the report built from what was recorded; the result says "stopped by a signal".
  const std::atomic<bool>* stop_requested = nullptr;
};

struct ProcessOutcome {
  std::string name;
  std::string status;                      // ChildProcess::status_text()
  bool ok = false;                         // ended as it should (see the file comment)
  bool ended_early = false;                // ended before the run asked it to
  bool needed_sigkill = false;
  std::vector<std::string> stderr_tail;    // last lines, for a report of what went wrong
};

struct ProcessesResult {
  ReportFromLog report;                    // rebuilt from bus.log (empty when there is none)
  bool have_report = false;
  std::vector<ProcessOutcome> processes;   // in start order
  bool all_ok = false;
  std::string problem;                     // why the run failed, "" when all_ok
  double wall_s = 0;
};

// The directory of the running program (/proc/self/exe), where its sibling programs are.
std::filesystem::path own_bin_dir();

// Runs the scenario as processes and writes the outputs into dir (created). Throws
// std::runtime_error for a missing program or a bad option; a process that fails is
// reported in the result, not thrown.
ProcessesResult run_processes_to_dir(const ProcessesOptions& options, const std::filesystem::path& dir);

}  // namespace sail::bench
