// extract_drive: which stretches count, what they hold, what is dropped.
#include <gtest/gtest.h>

#include <fstream>
#include <stdexcept>

#include "sail/calibration/drive.hpp"
#include "sail/can/integrity.hpp"
#include "sail/can/log.hpp"
#include "sail/vehicle_model/car_can.hpp"
#include "test_support.hpp"

namespace sail::calibration {
namespace {

// A frame of the project DBC's message `name` at t seconds, with its checksum.
can::Frame frame(const char* name, double t, const std::map<std::string, can::SignalInput>& values) {
  const auto codec = vehicle_model::project_codec();
  const can::CompiledMessage* m = codec->find(name);
  EXPECT_NE(m, nullptr) << name;
  can::Frame f = codec->encode(*m, values).frame;
  can::apply_checksum(f, *m);
  f.t_ns = static_cast<std::int64_t>(t * 1e9 + 0.5);
  return f;
}

can::Frame pcm(double t, bool active, bool gas_released = true) {
  return frame("PCM_CRUISE", t, {{"CRUISE_ACTIVE", active ? 1.0 : 0.0}, {"GAS_RELEASED", gas_released ? 1.0 : 0.0}});
}
can::Frame brake(double t, bool pressed) { return frame("BRAKE_MODULE", t, {{"BRAKE_PRESSED", pressed ? 1.0 : 0.0}}); }
can::Frame acc(double t, double accel) { return frame("ACC_CONTROL", t, {{"ACCEL_CMD", accel}}); }
can::Frame speed(double t, double kmh) { return frame("SPEED", t, {{"SPEED", kmh}}); }

// 0..60 s: engaged from 5 s, the gas pressed at 30-31 s, the brake at 50 s.
std::vector<can::Frame> drive_frames() {
  std::vector<can::Frame> f;
  for (int k = 0; k <= 600; ++k) {
    const double t = k * 0.1;
    f.push_back(speed(t, 72.0 + 0.01 * k));
    if (k % 3 == 0) f.push_back(acc(t, k < 100 ? -0.25 : 0.5));
    f.push_back(pcm(t, k >= 50, !(k >= 300 && k < 310)));
    f.push_back(brake(t, k >= 500));
  }
  return f;
}

TEST(CalDrive, EngagedStretchesEndAtGasAndBrakeAndStartAfterTheTrim) {
  const Drive d = extract_drive(drive_frames());
  ASSERT_EQ(d.segments.size(), 2u);
  const DriveSegment& a = d.segments[0];
  EXPECT_DOUBLE_EQ(a.engaged_s, 5.0);
  EXPECT_DOUBLE_EQ(a.start_s, 6.0);  // trim_start_s = 1
  EXPECT_DOUBLE_EQ(a.end_s, 30.0);   // the gas press
  // The command in force at the engagement (the 4.8 s frame), then every frame from 5.1 s
  // (every 0.3 s) to the end: 5.1, 5.4, ..., 30.0.
  ASSERT_EQ(a.commands.size(), 1u + 84u);
  EXPECT_DOUBLE_EQ(a.commands[0].t_s, 5.0);
  EXPECT_DOUBLE_EQ(a.commands[0].accel_mps2, -0.25);
  EXPECT_NEAR(a.commands[1].t_s, 5.1, 1e-9);
  EXPECT_NEAR(a.commands[4].t_s, 6.0, 1e-9);
  EXPECT_DOUBLE_EQ(a.commands[17].accel_mps2, -0.25);  // 9.9 s
  EXPECT_NEAR(a.commands[18].t_s, 10.2, 1e-9);
  EXPECT_DOUBLE_EQ(a.commands[18].accel_mps2, 0.5);  // 0.5 from 10 s on
  EXPECT_NEAR(a.commands.back().t_s, 30.0, 1e-9);
  // Speeds from 6.0 to 30.0 s, km/h -> m/s.
  ASSERT_EQ(a.speeds.size(), 241u);
  EXPECT_NEAR(a.speeds.front().t_s, 6.0, 1e-9);
  EXPECT_NEAR(a.speeds.front().v_mps, (72.0 + 0.6) / 3.6, 1e-9);
  EXPECT_NEAR(a.speeds.back().t_s, 30.0, 1e-9);
  const DriveSegment& b = d.segments[1];
  EXPECT_NEAR(b.engaged_s, 31.0, 1e-9);  // the gas released again
  EXPECT_NEAR(b.end_s, 50.0, 1e-9);      // the brake
  EXPECT_NEAR(d.stats.engaged_s, 24.0 + 18.0, 1e-9);
  EXPECT_EQ(d.stats.speed_frames, 601u);
  EXPECT_EQ(d.stats.acc_frames, 201u);
  EXPECT_EQ(d.stats.bad_checksum, 0u);
}

TEST(CalDrive, ShortStretchesAreDroppedAndBadChecksumsCounted) {
  std::vector<can::Frame> f = drive_frames();
  DriveOptions o;
  o.min_segment_s = 20.0;  // the second stretch (18 s) is too short
  EXPECT_EQ(extract_drive(f, o).segments.size(), 1u);
  // A SPEED frame with a wrong checksum is dropped, like the car drops it.
  for (auto& x : f)
    if (x.id == 0xB4 && x.t_ns == 10'000'000'000) x.data[x.len - 1] ^= 0xFF;
  const Drive d = extract_drive(f);
  EXPECT_EQ(d.stats.bad_checksum, 1u);
  EXPECT_EQ(d.stats.speed_frames, 600u);
  EXPECT_EQ(d.segments[0].speeds.size(), 240u);
}

TEST(CalDrive, FramesTooShortToDecodeAreCounted) {
  std::vector<can::Frame> f = drive_frames();
  for (auto& x : f)
    if (x.id == 0xB4 && x.t_ns == 10'000'000'000) {
      x.len = 3;  // SPEED is 8 bytes
      x.data[2] = can::toyota_checksum(x);
    }
  const Drive d = extract_drive(f);
  EXPECT_EQ(d.stats.bad_length, 1u);
  EXPECT_EQ(d.stats.bad_checksum, 0u);
  EXPECT_EQ(d.stats.speed_frames, 600u);
}

// A line of the log the reader cannot read is named to the caller and the drive refused:
// a fit to a log with holes is not a fit to the log.
TEST(CalDrive, AnUnreadableLineIsNamedAndTheDriveRefused) {
  sail::test::TempDir d;
  const std::string path = d / "drive.log";
  {
    std::ofstream log(path);
    const auto frames = drive_frames();
    for (std::size_t i = 0; i < frames.size(); ++i) {
      log << can::format_candump_line(frames[i]) << "\n";
      if (i == 1) log << "not a frame\n";
    }
  }
  std::vector<std::string> warnings;
  try {
    read_drive(path, {}, [&](const std::string& w) { warnings.push_back(w); });
    ADD_FAILURE() << "a log with a bad line was read";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), path + ": 1 unreadable line (the first: " + path +
                                         ":3: expected '(seconds.micros) iface ID#DATA', the line must start with '(' "
                                         "and the timestamp, got 'n')");
  }
  EXPECT_EQ(warnings, std::vector<std::string>{path + ":3: expected '(seconds.micros) iface ID#DATA', the line must "
                                                      "start with '(' and the timestamp, got 'n'"});
}

TEST(CalDrive, NeverEngagedGivesNoStretchAndTimeMustNotGoBack) {
  std::vector<can::Frame> f;
  for (int k = 0; k < 300; ++k) f.push_back(speed(k * 0.1, 50.0)), f.push_back(pcm(k * 0.1, false));
  EXPECT_TRUE(extract_drive(f).segments.empty());
  std::swap(f[10], f[20]);
  try {
    extract_drive(f);
    ADD_FAILURE() << "a frame back in time was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "frame 11 goes back in time");
  }
}

}  // namespace
}  // namespace sail::calibration
