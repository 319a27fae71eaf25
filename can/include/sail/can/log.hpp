// CAN log formats, read and written as streams in constant memory.
//   candump  can-utils `candump -L`: "(1436509052.249713) vcan0 343#0011..." (FD "##", RTR);
//            after the data only a " R"/" T" direction (candump -x, asc2log) may follow
//   libpanda libpanda CSV: "Time,Bus,MessageID,Message,MessageLength" (id decimal, hex data)
//   asc      Vector ASC, classic frames, absolute or relative time
//   blf      Vector BLF (binary logging format, as python-can's BLFReader/BLFWriter exchange it)
//   csv      decoded wide CSV (time plus one column per signal; write only, needs a DBC)
//
// What each format keeps (everything else a Frame holds is lost on the way through):
//   candump  all fields; time to the microsecond (6 decimals, as candump writes). FD flags
//            are written with the FDF bit set ("##5" = BRS), as current kernels deliver
//            them to candump; any nibble is read, bit 0 = BRS, bit 1 = ESI.
//   libpanda time (to the ns), bus number, id, data. No RTR or error frames (the writer
//            drops them, see LogWriter::dropped), no BRS/ESI; ids above 0x7FF read as
//            29-bit, lengths above 8 as CAN FD. Bus N reads as the name of bus N (see
//            LogReadOptions::default_bus: "can<N>"); writing takes the decimal number
//            that ends the bus name ("can1" -> 1, "vcan3" -> 3) and 0 for names without.
//            A payload of decimal digits only that is shorter than MessageLength lost its
//            leading zeros to a spreadsheet; they are restored, counted as repaired and
//            named through LogReadOptions::on_warning.
//   asc      classic and CAN FD frames, time to the microsecond; error frames are written
//            as "ErrorFrame" events and skipped on reading, counted with the other
//            non-frame events (Statistic, Status, SV:) in LogReadStats::events_skipped;
//            a line that looks like a frame but cannot be read is a bad line. Channel N reads as bus N-1
//            ("can0" is channel 1). Dates are written and read as UTC; offsets count
//            from the "Begin Triggerblock" date when it has one, else from the "date"
//            line (python-can stamps "date" with the time of writing).
//   blf      classic and CAN FD frames (BRS, ESI), 29-bit ids, RTR, error frames (id and up to
//            8 data bytes), time to the ns; not the Rx/Tx direction (a Frame has none).
//            Channel N reads as bus N-1 as in ASC; writing takes the bus name's number plus
//            1 (frames whose channel would not fit, above 255 for CAN FD and 65535 for
//            classic, are dropped). Read: the file header's start time (SYSTEMTIME,
//            read and written as UTC; python-can and Vector's tools write the local time, so
//            run python-can with TZ=UTC to match) plus each object's offset (10 us or 1 ns
//            units); LOG_CONTAINER objects stored or zlib-compressed (at most 4 MiB each,
//            read one at a time), object headers v1 and v2, CAN_MESSAGE, CAN_MESSAGE2,
//            CAN_FD_MESSAGE, CAN_FD_MESSAGE_64 and CAN_ERROR_EXT; other objects are skipped
//            and counted in LogReadStats::events_skipped; lines counts objects. The position
//            of a LogError (LogError::line) is the byte offset in the file of the container
//            or top-level object where the problem is (0: the file header); a message about
//            an object inside a container names it by its index in the file ("object 17").
//            Lenient reading skips a bad object, drops a bad container and goes on with the
//            next, finds the next object after garbage, and stops at a truncated end.
//            Written: the header (object count, start and stop times patched in by close()
//            and by every flush(), so the output must be seekable: '-' works only when
//            stdout is a file, and a pipe is refused), zlib containers of 128 KiB,
//            CAN_MESSAGE for classic frames, CAN_FD_MESSAGE_64 for CAN FD (as CANoe does;
//            python-can 4.1 writes CAN_FD_MESSAGE, both read), CAN_ERROR_EXT for error frames; stamps count in ns from the first frame's millisecond, so they
//            read back exactly (a frame stamped before the first is written at its time).
#pragma once

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "sail/can/frame.hpp"

namespace sail::can {

enum class LogFormat { candump, libpanda, asc, blf, csv };

std::string_view to_string(LogFormat f);
// "candump", "libpanda", "asc", "blf", "csv"; throws std::invalid_argument naming the choices.
LogFormat parse_log_format(std::string_view name);
// From a file name's extension (.log -> candump, .csv -> libpanda, .asc -> asc, .blf -> blf); nullopt
// when the extension says nothing.
std::optional<LogFormat> format_from_extension(std::string_view path);
// From the first bytes of the content (BLF: the "LOGG" signature); nullopt when unrecognised.
std::optional<LogFormat> detect_format(std::string_view head);

// A line that could not be read: where and why.
struct LogError {
  std::string source;   // file name or "-"
  std::uint64_t line = 0;  // BLF: a byte offset (see the table above)
  std::string message;
  bool byte_offset = false;  // line is a byte offset (BLF), not a line number
};

// "file:LINE" for a text log, "file: at byte N" for a binary one.
inline std::string error_position(const LogError& e) {
  return e.byte_offset ? e.source + ": at byte " + std::to_string(e.line) : e.source + ":" + std::to_string(e.line);
}

struct LogReadStats {
  std::uint64_t lines = 0;        // BLF: objects (containers not counted)
  std::uint64_t frames = 0;
  std::uint64_t bad_lines = 0;    // skipped in lenient mode
  std::uint64_t skipped = 0;      // comments, headers, blank lines, non-frame events
  std::uint64_t events_skipped = 0;  // of skipped: stamped events that hold no frame
                                     // (ASC ErrorFrame, Statistic, Status, SV:, ...;
                                     // BLF objects of other types)
  std::uint64_t repaired = 0;     // frames read from a damaged but recoverable line, each
                                  // passed to LogReadOptions::on_warning
  // Of repaired, how many of each kind of repair ("payload's dropped leading zeros restored").
  std::map<std::string, std::uint64_t> repairs;
};

// "3 repaired (3 payload's dropped leading zeros restored)"-style summary of the repairs:
// "N kind, M kind"; empty when none.
std::string describe_repairs(const LogReadStats& s);

class LogReader {
 public:
  virtual ~LogReader() = default;
  // The next frame, or nullopt at end of input. Lenient mode: bad lines are skipped,
  // counted and passed to the error handler. Strict mode: throws LogFormatError.
  virtual std::optional<Frame> next() = 0;
  virtual const LogReadStats& stats() const = 0;
  virtual LogFormat format() const = 0;
};

class LogFormatError : public std::runtime_error {
 public:
  LogFormatError(LogError e)
      : std::runtime_error(error_position(e) + ": " + e.message),
        error(std::move(e)) {}
  LogError error;
};

struct LogReadOptions {
  bool strict = false;
  std::optional<LogFormat> format;                    // nullopt: detect from content
  std::function<void(const LogError&)> on_error;      // lenient mode: called per bad line
  // Called per line read but repaired (libpanda: leading zeros a spreadsheet dropped), in
  // both modes: the frame is returned and counted in LogReadStats::repaired.
  std::function<void(const LogError&)> on_warning;
  // For formats that carry a bus number (libpanda, asc, blf): bus N is named by this name's
  // prefix and its trailing number plus N ("can0": 0 -> can0, 2 -> can2; "vcan1":
  // 0 -> vcan1).
  std::string default_bus = "can0";
};

// Opens `path` ("-" = stdin) for reading; throws std::runtime_error when it cannot.
std::unique_ptr<LogReader> open_log_reader(const std::string& path, const LogReadOptions& opts = {});

class LogWriter {
 public:
  // Closes the log; errors at that point are lost: call close() to see them.
  virtual ~LogWriter() = default;
  // Throws std::invalid_argument for a frame no format can hold (length above 64, or
  // above 8 for a classic frame).
  virtual void write(const Frame& f) = 0;
  virtual void flush() = 0;
  // Writes what ends the log (ASC: "End TriggerBlock"; BLF: the last container and the
  // file header's counts) and flushes; throws
  // std::runtime_error when the output cannot be written. Later writes are errors.
  virtual void close() { flush(); }
  // Frames that write() accepted but the format cannot carry, so were left out.
  virtual std::uint64_t dropped() const { return 0; }
  // What dropped() counts, by kind ("3 RTR or error frame(s)"); empty when none.
  virtual std::string dropped_reasons() const { return {}; }
};

// Opens `path` ("-" = stdout) for writing, creating or truncating it; throws
// std::runtime_error when it cannot (BLF: also when it is a pipe, see the table above). The csv (decoded) format needs a Codec: use
// make_decoded_csv_writer in codec.hpp instead (this throws std::invalid_argument).
std::unique_ptr<LogWriter> open_log_writer(const std::string& path, LogFormat format);

// One candump -L line for `f` without the newline, byte for byte as candump writes it:
// "(1436509052.249713) vcan0 343#0011AABB".
std::string format_candump_line(const Frame& f);
// Parses one candump -L line. nullopt when it is not one; `error` then says what was
// expected and what was wrong.
std::optional<Frame> parse_candump_line(std::string_view line, std::string* error = nullptr);

}  // namespace sail::can
