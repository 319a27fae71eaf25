// Where the plant's NMEA sentences go, chosen by a URI:
//   pty:               a new pseudo-terminal; uri() names its slave ("pty:/dev/pts/7"),
//                      the device the firmware opens; while no reader has it open the
//                      sentences are dropped (counted), so a late reader gets fresh ones
//   pty:/tmp/gps0      the same plus a symlink /tmp/gps0 -> slave (replaces an old
//                      symlink, refuses any other file; removed on close)
//   serial:/dev/ttyUSB0?baud=115200   a serial port, raw 8N1, baud 4800, 9600, 19200,
//                      38400, 57600 or 115200 (default 115200; RMC + GGA at 10 Hz need
//                      about 1.4 kB/s, more than 9600 baud carries)
//   tcp://127.0.0.1:PORT   a listening TCP server (PORT 0: any free port, see uri());
//                      every connected client gets every sentence
//   file:PATH          appends the raw sentences to PATH
//   -                  standard output
// write() never blocks for long: descriptors are non-blocking (stdout is polled first, its
// flags are shared with other processes and left alone); when a device or client cannot
// take the data it is dropped and counted, never half-written (a partial write's rest is
// kept and sent before anything new).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace sail::vehicle_model {

struct GpsOutputStats {
  std::uint64_t writes = 0;          // write() calls
  std::uint64_t bytes_written = 0;   // bytes handed to the kernel (summed over clients)
  std::uint64_t dropped_writes = 0;  // write() data not sent (to a client or the device)
  std::uint64_t dropped_bytes = 0;
  std::uint64_t pending_bytes = 0;  // rest of a partial write, sent before anything new
  // tcp: connected clients; pty: 1 while a reader has the slave open (as of the last
  // write); serial, file, stdout: 1 until a write fails for good.
  std::uint64_t clients = 0;
};

class GpsOutput {
 public:
  virtual ~GpsOutput() = default;
  // Sends whole sentences (one or more, each ending in CR LF).
  virtual void write(std::string_view sentences) = 0;
  // The URI with resolved values: "pty:/dev/pts/7", "tcp://127.0.0.1:40123", ...
  virtual std::string uri() const = 0;
  // What a reader opens: the pty slave (or its symlink), the serial or file path,
  // "127.0.0.1:PORT", or "-".
  virtual std::string reader_path() const = 0;
  virtual GpsOutputStats stats() const = 0;
  // tcp: accepts waiting clients (write() does it too); others: nothing.
  virtual void poll() {}
};

enum class GpsOutputKind { pty, serial, tcp, file, standard_output };

struct GpsOutputUri {
  GpsOutputKind kind = GpsOutputKind::standard_output;
  std::string path;      // pty symlink (may be empty), serial device, file
  int baud = 115200;     // serial
  std::string host;      // tcp: dotted IPv4 ("localhost" is 127.0.0.1)
  std::uint16_t port = 0;
};

// Throws std::invalid_argument naming the URI and what was expected.
GpsOutputUri parse_gps_output_uri(std::string_view uri);
// Opens it; throws std::invalid_argument for a bad URI and std::runtime_error (with the
// path and errno text) when the device, file or socket cannot be opened.
std::unique_ptr<GpsOutput> open_gps_output(std::string_view uri);

}  // namespace sail::vehicle_model
