// The table `sail-can monitor` shows (as `cantools monitor` does): per message the latest
// decoded value of each of its signals, how many frames came, their rate over a sliding
// window and the age of the newest; one line per id the database does not know. A value
// type fed frames and asked for its lines: no terminal, no clock of its own (times are
// seconds on whatever clock the caller keeps), so it is tested line for line.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "sail/can/codec.hpp"
#include "sail/can/frame.hpp"

namespace sail::can {

struct MonitorOptions {
  // Rate: the frames of the last `rate_window_s` seconds, (n - 1) / (newest - oldest), so a
  // steady 50 Hz message reads 50.0 from its second frame on, and "-" once fewer than two
  // frames are that recent.
  double rate_window_s = 2.0;
  bool choices = true;  // choice values as "label (raw)"; false: the number alone
};

class MonitorTable {
 public:
  // The codec must outlive the table.
  explicit MonitorTable(const Codec& codec, MonitorOptions options = {});

  // One frame received at t_s. Times are expected in order (a frame earlier than the
  // message's newest counts, but does not move its age back).
  void update(const Frame& f, double t_s);

  // The table at now_s, each line at most `width` characters (UTF-8 code points; 0: no
  // limit). A header line, a column header, then per message seen (by name) its line and
  // one indented line per signal; then one line per unknown id (by id); e.g.
  //   12 frames: 2 messages, 1 unknown id, 0 error frames
  //   MESSAGE                    ID       FRAMES   RATE Hz     AGE s
  //   ACC_CONTROL                0x343        10      33.3     0.010
  //     ACCEL_CMD                -0.5 m/s^2
  //     ACC_TYPE                 ok (1)
  //   (unknown)                  0x1ABCDEF0    2         -     1.250
  std::vector<std::string> render(double now_s, std::size_t width = 0) const;

  std::uint64_t frames() const { return frames_; }

 private:
  struct Rate {
    std::uint64_t count = 0;
    double newest = 0;
    std::deque<double> recent;  // frame times within the window of the newest
    void add(double t, double window);
  };
  struct MessageState {
    const CompiledMessage* message = nullptr;
    Rate rate;
    std::uint64_t short_frames = 0;
    std::vector<double> values;
    std::vector<std::int64_t> raws;
    std::vector<std::uint8_t> seen;  // the signal was active in some frame
  };
  std::string rate_columns(const Rate& r, double now_s) const;

  const Codec* codec_;
  MonitorOptions options_;
  std::uint64_t frames_ = 0, error_frames_ = 0;
  std::map<std::string, MessageState> messages_;                  // by name
  std::map<std::pair<bool, std::uint32_t>, Rate> unknown_;        // (extended, id)
  std::vector<double> scratch_values_;
  std::vector<std::uint8_t> scratch_active_;
  std::vector<std::int64_t> scratch_raws_;
};

// A decoded value as people read it: the exact integer when the scaling is the identity,
// a float signal's shortest round-trip text, else fixed to the decimals of its factor and
// offset (factor 0.01: "176.29", "14.00"); the unit after a space; a choice as
// "label (raw)" when `choices`.
std::string format_signal_value(const Signal& s, double value, std::int64_t raw, bool choices);

}  // namespace sail::can
