// A recorded drive as the plant fit sees it: per engaged stretch, the ACCEL_CMD the car
// received (ACC_CONTROL) and the speed it reported (SPEED), read from a bus log.
//
// Only what the car did under the ACC counts: a stretch runs while PCM_CRUISE says the
// cruise is active with the gas released and BRAKE_MODULE says the brake is not pressed.
// Frames of a message with a CHECKSUM signal whose Toyota checksum is wrong are dropped
// (counted), like the car drops them, and so are frames shorter than their message.
// Times are the log's, in seconds from its first frame.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "sail/can/frame.hpp"

namespace sail::calibration {

struct CommandPoint {
  double t_s = 0;
  double accel_mps2 = 0;            // ACCEL_CMD as received
  bool release_standstill = true;   // ACC_CONTROL RELEASE_STANDSTILL
};

// What the PCM said it applied (PCM_CRUISE), for comparing the fitted plant's own.
struct PcmPoint {
  double t_s = 0;
  double accel_net_mps2 = 0;  // ACCEL_NET
  bool acc_braking = false;   // ACC_BRAKING
};

struct SpeedPoint {
  double t_s = 0;
  double v_mps = 0;  // SPEED, converted from km/h
};

// One engaged stretch: engaged from engaged_s, speeds fitted over [start_s, end_s].
// commands starts with the command in force at the engagement (the last ACC_CONTROL
// before it, stamped at engaged_s), so the stretch is self-contained.
struct DriveSegment {
  double engaged_s = 0, start_s = 0, end_s = 0;
  std::vector<CommandPoint> commands;
  std::vector<SpeedPoint> speeds;
  std::vector<PcmPoint> pcm;
};

struct DriveStats {
  std::uint64_t frames = 0;
  std::uint64_t acc_frames = 0;
  std::uint64_t speed_frames = 0;
  std::uint64_t bad_checksum = 0;  // dropped
  std::uint64_t bad_length = 0;    // SPEED/PCM_CRUISE/BRAKE_MODULE/ACC_CONTROL shorter than the DBC's: dropped
  double engaged_s = 0;            // total length of the kept stretches
};

struct Drive {
  std::vector<DriveSegment> segments;
  DriveStats stats;
};

struct DriveOptions {
  // Stretches shorter than this (after trimming) are dropped: too short to say anything.
  double min_segment_s = 10.0;
  // Speeds are fitted from this long after the engagement on: the car's status frames
  // (33 Hz) lag it, and the delayed commands of the first second reach back to before it,
  // when the driver had the car. Commands are kept from the engagement on.
  double trim_start_s = 1.0;
};

// Builds a Drive frame by frame, so a log of any length is read without holding its
// frames. Frames in log order: one earlier than the frame before it is an error
// (std::invalid_argument "frame N goes back in time", N from 0).
class DriveBuilder {
 public:
  explicit DriveBuilder(DriveOptions options = {});
  void add(const can::Frame& f);
  // Closes a stretch still engaged at the last frame's time; the builder starts afresh.
  Drive finish();

 private:
  void close(double t_end);

  DriveOptions options_;
  Drive drive_;
  std::array<double, 256> values_{};  // decoded signals of one frame
  bool active_ = false, gas_released_ = false, brake_pressed_ = false;
  std::optional<double> last_cmd_;  // the car holds the last valid ACCEL_CMD
  bool last_release_ = true;
  std::optional<DriveSegment> open_;
  std::int64_t t0_ns_ = 0, last_ns_ = 0;
  double last_t_ = 0;
};

// The same over frames in memory.
Drive extract_drive(const std::vector<can::Frame>& frames, const DriveOptions& options = {});

// Reads any log format can::open_log_reader detects (candump -L, libpanda CSV, ASC).
// Each line the reader cannot read goes to `warn` as "FILE:LINE: why"; a log with any is
// refused once read ("FILE: N unreadable lines (the first: FILE:LINE: why)"). Throws
// std::runtime_error naming the file when it cannot be read or holds no SPEED or no
// ACC_CONTROL frame.
Drive read_drive(const std::string& path, const DriveOptions& options = {},
                 const std::function<void(const std::string&)>& warn = {});

}  // namespace sail::calibration
