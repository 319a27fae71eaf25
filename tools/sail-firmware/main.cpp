// sail-firmware: the VSL-following controller that runs on the Pi (and on the bench).
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "sail/cli/exit.hpp"
#include "sail/cli/numbers.hpp"
#include "sail/cli/signals.hpp"
#include "sail/firmware/shell.hpp"
#include "sail/text/file.hpp"

namespace {

const char* kDescription = R"(sail-firmware: the production VSL-following controller (SAILing CAVs).

Reads the car's CAN (SPEED, PCM_CRUISE, PCM_CRUISE_2, DSU_CRUISE, TRACK_A, BRAKE_MODULE),
NMEA RMC/GGA from a GPS and the I-24 VSL snapshot over HTTP, and writes ACC_CONTROL at
30 Hz (control step 100 Hz): gps2vsl -> posted speed -> setpoint mux -> ramp -> P
controller -> CBF filter -> limits -> libpanda engagement rules. Telemetry frames
(dbc/sail_firmware.dbc, ids 0x6F0-0x6F2) go on the bus at 10 Hz unless the config says
"telemetry": {"can": false}.

Examples:
  sail-firmware --bus socketcan:can0 --gps serial:/dev/ttyACM0?baud=9600 \
      --vsl-url http://127.0.0.1:8080/vsl/current.json --telemetry-log state.log --vsl-log vsl.jsonl
  sail-firmware --bus "udp://127.0.0.1:20001?peer=127.0.0.1:20000" --gps pty:/tmp/gps \
      --vsl-url http://127.0.0.1:8080/vsl/current.json --config fw.json
  sail-firmware --print-config > fw.json      # every parameter with its default

Stops cleanly on SIGINT/SIGTERM, sending zero + CANCEL_REQ first.
Exit codes: 0 success, 1 runtime failure (bus, GPS, config file), 2 usage error.)";

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{kDescription, "sail-firmware"};
  sail::firmware::ShellOptions o;
  std::string config_path;
  bool print_config = false;
  app.add_option("--bus", o.bus_uri, "CAN bus URI: socketcan:IFACE, udp://HOST:PORT?peer=HOST:PORT, sim:NAME");
  app.add_option("--gps", o.gps_uri,
                 "GPS: serial:/dev/ttyX?baud=N (9600-115200), a tty/pty path or pty:PATH, tcp://HOST:PORT, "
                 "gpsd://HOST[:PORT] (a gpsd's NMEA; port 2947, gpsd:// alone is 127.0.0.1), file:PATH, none")
      ->default_val("none");
  app.add_option("--vsl-url", o.vsl_url, "VSL snapshot URL (sail-vsl: http://HOST:PORT/vsl/current.json), or none");
  app.add_option("--config", config_path, "JSON config file (any subset of --print-config's keys)");
  app.add_flag("--print-config", print_config, "print the effective config (defaults merged with --config) and exit");
  app.add_option("--telemetry-log", o.telemetry_log, "append the 10 Hz state line to this file");
  app.add_option("--vsl-log", o.vsl_log,
                 "append every VSL response received, one JSON line each (vsl.jsonl: what sail-bench replay reads)");
  app.add_option("--telemetry-udp", o.telemetry_udp, "also send each state line as a UDP datagram to HOST:PORT");
  app.add_option("--duration", o.duration_s, "stop after this many seconds (0: run until SIGINT/SIGTERM)")
      ->default_val(0.0)
      ->check(sail::cli::finite_in(0, sail::cli::kMaxSeconds));
  app.set_version_flag("--version", std::string("sail-firmware ") + SAIL_VERSION);
  if (auto rc = sail::cli::parse(app, argc, argv)) return *rc;

  sail::firmware::FirmwareConfig config;
  if (!config_path.empty()) {
    sail::text::FileText f = sail::text::read_file_capped(config_path);
    if (!f) {
      std::cerr << "sail-firmware: " << (f.open_failed ? "cannot read config " + config_path + ": " : config_path + ": ")
                << f.problem << "\n";
      return 1;
    }
    try {
      config = sail::firmware::FirmwareConfig::from_text(f.text);
    } catch (const std::exception& e) {
      std::cerr << "sail-firmware: " << config_path << ": " << e.what() << "\n";
      return 1;
    }
  }
  if (print_config) {
    std::cout << config.to_json().dump(2) << "\n";
    return 0;
  }
  if (o.bus_uri.empty()) {
    std::cerr << "sail-firmware: --bus is required (see --help)\n";
    return 2;
  }
  if (o.vsl_url.empty()) {
    std::cerr << "sail-firmware: --vsl-url is required (a URL, or none; see --help)\n";
    return 2;
  }
  sail::cli::stop_on_signals();
  return sail::cli::run("sail-firmware",
                        [&] { return sail::firmware::run_firmware(o, config, sail::cli::stop_requested(), std::cerr); });
}
