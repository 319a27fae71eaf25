// The report's readers of a recorded run (bus.log, plant.csv): what they refuse, what they
// drop and count, and that each line they cannot read is named.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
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

// The firmware's telemetry at one instant: engaged in the corridor, following v_gr_mps for
// the given setpoint reason (SAIL_FW_STATE.WHY_SETPOINT).
void telemetry_at(SampleBuilder& b, std::int64_t t_ns, firmware::MuxReason why, double v_gr_mps) {
  const can::Codec& tel = firmware::telemetry_codec();
  auto send = [&](const char* name, const std::map<std::string, can::SignalInput>& values) {
    const can::CompiledMessage* m = tel.find(name);
    can::Frame f = tel.encode(*m, values).frame;
    can::apply_checksum(f, *m);
    f.t_ns = t_ns;
    b.add(f);
  };
  send("SAIL_FW_STATE", {{"MODE", 2.0},
                         {"CONTROLS_ALLOWED", 1.0},
                         {"IN_CORRIDOR", 1.0},
                         {"GANTRY_ID", 73.0},
                         {"WHY_SETPOINT", static_cast<double>(why)}});
  send("SAIL_FW_SPEED", {{"V", 18.3}, {"V_GR", v_gr_mps}, {"RAMP", v_gr_mps}});
}

// Before the first posting the firmware follows the driver's set speed; the time series'
// v_gr is the posted limit, so it is empty there, and the first posting only sets the
// reference: a VM run whose feed came 0.3 s late counted it as a 1 s fall.
TEST(BenchFromLog, TheDriversSetSpeedIsNotAPostedLimit) {
  SampleBuilder b;
  for (int i = 0; i < 30; ++i) {
    const std::int64_t t = i * 100'000'000LL;
    b.add(speed_frame(t, 18.3 * 3.6));
    const bool posted = i >= 10;
    telemetry_at(b, t, posted ? firmware::MuxReason::vsl : firmware::MuxReason::vsl_missing, posted ? 17.88 : 19.5);
  }
  const std::vector<Sample> samples = b.finish(nullptr);
  ASSERT_GE(samples.size(), 25u);
  for (const Sample& s : samples) {
    if (s.t_s < 0.95) {
      EXPECT_TRUE(std::isnan(s.v_gr)) << "t=" << s.t_s << " v_gr=" << s.v_gr;
    } else if (s.t_s > 1.05) {
      EXPECT_NEAR(s.v_gr, 17.88, 0.006) << "t=" << s.t_s;
    }
  }
  EXPECT_TRUE(find_events(samples, AnalysisConfig{}).empty());
}

}  // namespace
}  // namespace sail::bench
