#pragma once

// The imperative shell of sail-firmware (library sail_firmware): the adapters around the
// pure Firmware core and the real-time loop that drives it.
//   GpsReader     NMEA from a serial device (termios raw 8N1, 9600-115200 baud), a pty,
//                 TCP, gpsd (libgps) or a file; non-blocking; lines split, overlong ones
//                 dropped (counted)
//   VslClient     libcurl on its own thread (connect timeout 1 s, total 2 s, keep-alive,
//                 gzip, ETag / If-None-Match); submit() and poll() never block
//   TelemetrySink the 10 Hz state line to a log file and optionally a UDP port
//   run_firmware  the loop: bus frames -> core, GPS lines -> core, VSL answers -> core,
//                 step at the core's deadlines, frames -> bus; on stop, zero + cancel first

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <thread>

#include "sail/firmware/firmware.hpp"

namespace sail::firmware {

struct GpsReaderStats {
  std::uint64_t bytes = 0;
  std::uint64_t lines = 0;
  std::uint64_t overlong_lines = 0;  // longer than 164 characters: garbage, dropped
  std::uint64_t read_errors = 0;
  std::uint64_t reconnects = 0;      // tcp, gpsd: failed connects and lost connections
  std::uint64_t json_lines = 0;      // gpsd: its JSON reports (VERSION, DEVICES, WATCH, ...), skipped
  std::uint64_t other_lines = 0;     // gpsd: lines that are neither JSON nor a '$'/'!' sentence, skipped
};

// GPS sources by URI:
//   serial:/dev/ttyACM0?baud=9600   a serial device, raw 8N1 (baud 9600, 19200, 38400,
//                                   57600 or 115200; default shell.gps_baud)
//   /dev/ttyUSB0, /dev/pts/7, pty:/dev/pts/7, pty:/tmp/gps   a tty or pty slave (raw, no echo)
//   tcp://HOST:PORT                 connects (and reconnects) to a TCP NMEA server
//   gpsd://HOST[:PORT]              a gpsd through libgps (port 2947; gpsd:// alone is
//                                   127.0.0.1:2947), watched with NMEA: gpsd relays an NMEA
//                                   receiver's sentences byte for byte (and drops those with
//                                   a bad checksum), makes NMEA for a binary one; its JSON
//                                   lines are skipped (counted); connects and reconnects
//                                   like tcp://
//   file:PATH                       reads the file's lines once (replay, tests)
//   none                            no GPS (the controller stays out of VSL mode)
class GpsReader {
 public:
  // Throws std::invalid_argument for a bad URI and std::runtime_error when a device
  // cannot be opened (tcp, gpsd: no connection here; poll() connects, at most once a second).
  explicit GpsReader(const std::string& uri, int default_baud = 9600);
  ~GpsReader();
  GpsReader(const GpsReader&) = delete;
  GpsReader& operator=(const GpsReader&) = delete;

  // Reads what is available (never waits for data) and appends the complete lines to `out`.
  // tcp, gpsd: when not connected, connects if the last attempt is a second old by `now_ns`
  // (the caller's clock). The connect itself blocks, which on loopback or the LAN is quick,
  // and is refused at once when nothing listens (gpsd: HOST may be a name, resolved at each
  // attempt).
  void poll(std::int64_t now_ns, std::vector<std::string>& out);
  [[nodiscard]] const GpsReaderStats& stats() const noexcept { return stats_; }
  // The descriptor to wait on, -1 while tcp or gpsd is not connected.
  [[nodiscard]] int fd() const noexcept { return fd_; }

 private:
  struct Gpsd;  // the libgps connection (gps.h stays out of this header)
  void open_source();
  void split(std::vector<std::string>& out);
  bool connect_gpsd();
  void close_gpsd();
  void poll_gpsd(std::int64_t now_ns, std::vector<std::string>& out);
  enum class Kind { tty, tcp, gpsd, file, none };
  Kind kind_ = Kind::none;
  std::string path_, host_;
  int port_ = 0;
  int baud_ = 9600;
  int fd_ = -1;
  std::int64_t next_connect_ns_ = 0;
  std::string buf_;
  bool skipping_ = false;
  GpsReaderStats stats_;
  std::unique_ptr<Gpsd> gpsd_;
};

struct VslClientOptions {
  double connect_timeout_s = 1.0;
  double total_timeout_s = 2.0;
};

// Fetches the snapshot URL on its own thread. A 304 answer carries the last 200's body
// again (http_status 304), so the core parses what is current either way.
class VslClient {
 public:
  VslClient(std::string url, VslClientOptions options = {});
  ~VslClient();  // stops the thread (waits at most the running request's timeout)
  VslClient(const VslClient&) = delete;
  VslClient& operator=(const VslClient&) = delete;

  // Queues a request (a newer one replaces a queued one that has not started).
  void submit(const VslRequest& request);
  // A finished request, if any.
  std::optional<VslResponse> poll();
  // Blocks until a response arrives or `timeout_s` passes (tests and tools only).
  std::optional<VslResponse> wait(double timeout_s);
  [[nodiscard]] const std::string& url() const noexcept { return url_; }

 private:
  void loop();
  VslResponse fetch(std::int64_t id);

  std::string url_;
  VslClientOptions options_;
  void* curl_ = nullptr;  // CURL*, used by the worker thread only
  std::string etag_, cached_body_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::optional<VslRequest> queued_;
  std::deque<VslResponse> done_;
  bool stop_ = false;
  std::thread thread_;
};

// The 10 Hz state line: appended to a file (flushed per line) and sent as one UDP
// datagram per line to HOST:PORT when given. Failures are counted, never fatal.
class TelemetrySink {
 public:
  // Empty path / empty udp: that output is off. Throws std::runtime_error when the file
  // cannot be opened and std::invalid_argument for a bad HOST:PORT.
  TelemetrySink(const std::string& log_path, const std::string& udp_host_port);
  ~TelemetrySink();
  TelemetrySink(const TelemetrySink&) = delete;
  TelemetrySink& operator=(const TelemetrySink&) = delete;
  void write(const std::string& line);
  [[nodiscard]] std::uint64_t udp_errors() const noexcept { return udp_errors_; }

 private:
  std::FILE* file_ = nullptr;
  int sock_ = -1;
  std::uint64_t udp_errors_ = 0;
};

struct ShellOptions {
  std::string bus_uri;           // sail::can::open_bus URI
  std::string gps_uri = "none";  // GpsReader URI
  std::string vsl_url;           // "" or "none": no VSL (the mux falls back)
  std::string telemetry_log;     // "" = off
  std::string telemetry_udp;     // HOST:PORT, "" = off
  std::string vsl_log;           // append every VSL response the core gets (vsl.jsonl), "" = off
  double duration_s = 0.0;       // stop after this long (0 = until stopped)
};

// Runs until `stop` becomes true (SIGINT/SIGTERM in the program) or duration_s passes,
// then sends zero + CANCEL_REQ for config.shutdown_cancel_s (at the ACC rate) and
// returns 0. Logs to `log` (stderr in the program): start-up, the core's messages, the
// counters at exit. Throws on start-up errors (bus, GPS, files).
int run_firmware(const ShellOptions& options, const FirmwareConfig& config, const std::atomic<bool>& stop,
                 std::ostream& log);

// The corridor the config names (shell.corridor_file), or the compiled-in one.
Corridor load_corridor(const FirmwareConfig& config);

}  // namespace sail::firmware
