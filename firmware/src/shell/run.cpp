#include <pthread.h>
#include <sched.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "sail/can/bus.hpp"
#include "sail/can/clock.hpp"
#include "sail/firmware/shell.hpp"
#include "sail/firmware/vsl_record.hpp"
#include "sail/text/file.hpp"

namespace sail::firmware {

Corridor load_corridor(const FirmwareConfig& config) {
  if (config.corridor_file.empty()) return Corridor::embedded();
  sail::text::FileText f = sail::text::read_file_capped(config.corridor_file);
  if (f.open_failed) throw std::runtime_error("corridor: cannot read " + config.corridor_file + ": " + f.problem);
  if (!f) throw std::runtime_error("corridor: " + config.corridor_file + ": " + f.problem);
  return Corridor::from_text(f.text, config.corridor_file);
}

int run_firmware(const ShellOptions& options, const FirmwareConfig& config, const std::atomic<bool>& stop,
                 std::ostream& log) {
  Firmware fw(config, load_corridor(config));
  std::unique_ptr<can::Bus> bus = can::open_bus(options.bus_uri);
  can::Clock& clock = bus->clock();
  GpsReader gps(options.gps_uri, config.gps_baud);
  std::unique_ptr<VslClient> vsl;
  if (!options.vsl_url.empty() && options.vsl_url != "none")
    vsl = std::make_unique<VslClient>(options.vsl_url,
                                      VslClientOptions{config.vsl_connect_timeout_s, config.vsl_total_timeout_s});
  TelemetrySink sink(options.telemetry_log, options.telemetry_udp);
  // The VSL responses, as the core gets them: with bus.log and the GPS log, the inputs
  // `sail-bench replay` needs to replay a drive. Flushed per line, like the telemetry.
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> vsl_log(nullptr, &std::fclose);
  if (!options.vsl_log.empty()) {
    vsl_log.reset(std::fopen(options.vsl_log.c_str(), "a"));
    if (!vsl_log) throw std::runtime_error("vsl log: cannot open " + options.vsl_log + ": " + std::strerror(errno));
  }
  std::uint64_t vsl_log_errors = 0;
  auto give_vsl = [&](const VslResponse& r, std::int64_t now) {
    if (vsl_log) {
      const std::string line = vsl_record_line(r, now, VslBodyKind::unchecked) + "\n";
      if (std::fwrite(line.data(), 1, line.size(), vsl_log.get()) != line.size() || std::fflush(vsl_log.get()) != 0)
        ++vsl_log_errors;
    }
    fw.on_vsl_response(r, now);
  };
  if (config.realtime_priority > 0) {
    // The control loop only (the VSL client's thread keeps the normal policy): a loaded
    // machine otherwise delays ACC_CONTROL by whole scheduler slices.
    sched_param sp{};
    sp.sched_priority = config.realtime_priority;
    if (const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp); rc != 0)
      log << "sail-firmware: cannot use SCHED_FIFO priority " << config.realtime_priority << " (" << std::strerror(rc)
          << "); running at normal priority\n";
  }
  log << "sail-firmware: bus " << bus->uri() << ", gps " << options.gps_uri << ", vsl "
      << (vsl ? options.vsl_url : std::string("none")) << (config.telemetry_can ? ", telemetry frames on the bus" : "")
      << "\n";

  std::uint64_t send_errors = 0;
  FirmwareOutputs out;
  std::vector<std::string> lines;
  auto handle = [&](std::int64_t now) {
    for (const can::Frame& f : out.frames) {
      try {
        bus->send(f);
      } catch (const std::exception& e) {
        if (send_errors++ == 0) log << "sail-firmware: send failed (counted from now on): " << e.what() << "\n";
      }
    }
    if (out.fetch) {
      if (vsl) vsl->submit(*out.fetch);
      else give_vsl(VslResponse{out.fetch->id, 0, {}, "no VSL URL configured", false}, now);
    }
    if (out.telemetry) sink.write(out.telemetry->line());
    for (const auto& l : out.log) log << "sail-firmware: " << l << "\n";
  };

  const std::int64_t start = clock.now_ns();
  const std::int64_t end =
      options.duration_s > 0 ? start + static_cast<std::int64_t>(std::llround(options.duration_s * 1e9)) : INT64_MAX;
  fw.step(start, out);
  handle(start);
  while (!stop.load(std::memory_order_relaxed)) {
    const std::int64_t deadline = std::min(fw.next_deadline_ns(), end);
    // Frames as they come until the next deadline (the core's schedule), never later.
    while (auto f = bus->receive(deadline)) {
      fw.on_frame(*f, clock.now_ns());
      if (clock.now_ns() >= deadline) break;
    }
    std::int64_t now = clock.now_ns();
    if (now >= end) break;
    gps.poll(now, lines);
    for (const auto& l : lines) fw.on_nmea(l, now);
    lines.clear();
    if (vsl)
      while (auto r = vsl->poll()) give_vsl(*r, now);
    now = clock.now_ns();
    fw.step(now, out);
    handle(now);
  }

  // Clean shutdown: zero and cancel first, at the ACC rate, so the car hands back at once.
  const double acc_ns = config.acc_period_s * 1e9;
  const int n = std::max(1, static_cast<int>(std::ceil(config.shutdown_cancel_s / config.acc_period_s)));
  std::int64_t t = clock.now_ns();
  for (int i = 0; i < n; ++i) {
    try {
      bus->send(fw.shutdown_frame(t));
    } catch (const std::exception& e) {
      ++send_errors;
    }
    if (i + 1 < n) {
      t += static_cast<std::int64_t>(acc_ns);
      clock.sleep_until(t);
    }
  }
  log << "sail-firmware: stopped after sending " << n << " zero/cancel frame" << (n == 1 ? "" : "s") << "; counters:";
  for (const auto& [name, value] : fw.counters().items()) log << " " << name << "=" << value;
  const GpsReaderStats& g = gps.stats();
  log << " gps_bytes=" << g.bytes << " gps_overlong=" << g.overlong_lines << " gps_read_errors=" << g.read_errors
      << " gps_reconnects=" << g.reconnects << " gps_json=" << g.json_lines
      << " send_errors=" << send_errors << " telemetry_udp_errors=" << sink.udp_errors()
      << " vsl_log_errors=" << vsl_log_errors << " bus_received=" << bus->stats().received
      << " bus_dropped=" << bus->stats().dropped << " bus_user_stamped=" << bus->stats().user_stamped << "\n";
  return 0;
}

}  // namespace sail::firmware
