// The report's readers of a recorded run (bus.log, plant.csv): what they refuse, what they
// drop and count, and that each line they cannot read is named.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "sail/bench/from_log.hpp"
#include "sail/can/codec.hpp"
#include "sail/can/integrity.hpp"
#include "sail/firmware/firmware.hpp"
#include "test_support.hpp"

namespace sail::bench {
namespace {

std::string plant_error(const std::string& row) {
  std::istringstream in(std::string(plant_log_header()) + "\n" + row + "\n");
  try {
    read_plant_log(in, "plant.csv");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

// A plant.csv row with these t_s, v_mps and pilot_v_mps.
std::string row(const std::string& t, const std::string& v, const std::string& pilot = "25") {
  return t + ",70," + "0," + v + ",0,0,engaged,30,0,40," + "24," + pilot + ",40,";
}

TEST(BenchFromLog, PlantLogNumbersAreWholeFiniteAndInRange) {
  EXPECT_EQ(plant_error(row("0.1", "25")), "(no error)");
  EXPECT_EQ(plant_error(row("nan", "25")), "plant.csv:2: bad t_s \"nan\" (a finite number)");
  EXPECT_EQ(plant_error(row("inf", "25")), "plant.csv:2: bad t_s \"inf\" (a finite number)");
  EXPECT_EQ(plant_error(row("1e999", "25")), "plant.csv:2: bad t_s \"1e999\" (a finite number)");
  EXPECT_EQ(plant_error(row(" 0.1", "25")), "plant.csv:2: bad t_s \" 0.1\" (a finite number)");
  EXPECT_EQ(plant_error(row("-0.1", "25")), "plant.csv:2: bad t_s \"-0.1\" (seconds >= 0)");
  EXPECT_EQ(plant_error(row("0.1", "-1")), "plant.csv:2: bad v_mps \"-1\" (m/s >= 0)");
  EXPECT_EQ(plant_error(row("0.1", "25", "NaN")), "plant.csv:2: bad pilot_v_mps \"NaN\" (a finite number)");
}

const can::Codec& car() { return firmware::project_codec(); }

can::Frame speed_frame(std::int64_t t_ns, double kmh) {
  const can::CompiledMessage* m = car().find("SPEED");
  can::Frame f = car().encode(*m, {{"SPEED", kmh}}).frame;
  can::apply_checksum(f, *m);
  f.t_ns = t_ns;
  return f;
}

TEST(BenchFromLog, AGapOfMoreThanAnHourIsRefusedNotFilledWithSamples) {
  SampleBuilder b;
  b.add(speed_frame(0, 50.0));
  b.add(speed_frame(3'600'000'000'000, 50.0));  // an hour later: 36,000 samples, fine
  try {
    b.add(speed_frame(1'600'000'000'000'000'000, 50.0));
    ADD_FAILURE() << "a gap to epoch seconds was filled";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "a gap of 1.6e+09 s (from 3600.000000 s to this frame's 1600000000.000000 s): more than the 3600 s a "
                 "log may skip");
  }
  EXPECT_EQ(b.stats().frames, 3u);
}

TEST(BenchFromLog, FramesShorterThanTheirMessageAreCounted) {
  SampleBuilder b;
  can::Frame f = speed_frame(0, 50.0);
  b.add(f);
  f.len = 3;  // SPEED is 8 bytes: too short to decode
  f.data[2] = can::toyota_checksum(f);
  f.t_ns = 100'000'000;
  b.add(f);
  EXPECT_EQ(b.stats().bad_length, 1u);
  EXPECT_EQ(b.stats().speed_frames, 1u);
}

TEST(BenchFromLog, ABusLogLineThatCannotBeReadIsNamedAndTheReportRefused) {
  sail::test::TempDir d;
  {
    std::ofstream log(d / "bus.log");
    log << can::format_candump_line(speed_frame(1'000'000'000, 50.0)) << "\n"
        << "garbage\n"
        << can::format_candump_line(speed_frame(1'100'000'000, 50.0)) << "\n";
  }
  std::vector<std::string> warnings;
  ReportFromLogOptions o;
  o.warn = [&](const std::string& w) { warnings.push_back(w); };
  const std::string bus = d / "bus.log";
  try {
    report_from_log_dir(d.path, o);
    ADD_FAILURE() << "a bus.log with a garbage line was reported";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), bus + ": 1 unreadable line (the first: " + bus +
                                         ":2: expected '(seconds.micros) iface ID#DATA', the line must start with '(' and "
                                         "the timestamp, got 'g')");
  }
  EXPECT_EQ(warnings, std::vector<std::string>{bus + ":2: expected '(seconds.micros) iface ID#DATA', the line must "
                                                     "start with '(' and the timestamp, got 'g'"});
  EXPECT_FALSE(std::filesystem::exists(d.path / "report.json"));

  // A first frame stamped 0 and the rest at epoch seconds: refused at the line.
  {
    std::ofstream log(d / "bus.log");
    log << can::format_candump_line(speed_frame(0, 50.0)) << "\n"
        << can::format_candump_line(speed_frame(1'600'000'000'000'000'000, 50.0)) << "\n";
  }
  try {
    report_from_log_dir(d.path, o);
    ADD_FAILURE() << "a gap of 1.6e9 s was reported";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), bus + ":2: a gap of 1.6e+09 s (from 0.000000 s to this frame's 1600000000.000000 "
                                           "s): more than the 3600 s a log may skip");
  }
}

}  // namespace
}  // namespace sail::bench
