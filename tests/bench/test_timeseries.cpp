#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

#include "sail/bench/timeseries.hpp"
#include "synthetic.hpp"

namespace sail::bench {
namespace {

std::string csv_of(const std::vector<Sample>& samples) {
  std::ostringstream out;
  write_timeseries_csv(out, samples);
  return out.str();
}

std::vector<Sample> read_text(const std::string& text) {
  std::istringstream in(text);
  return read_timeseries_csv(in, "ts.csv");
}

std::string read_error(const std::string& text) {
  try {
    read_text(text);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

const std::string kHeader(timeseries_csv_header());

TEST(BenchTimeseries, HeaderHasTheIssueColumnsThenTheFlagsInFixedOrder) {
  EXPECT_EQ(kHeader,
            "t_s,mile_marker,v,v_gr,ramp,u_nom,u_safe,u_cmd,mode,gantry,lead_gap_m,lead_speed_mps,pilot_v,"
            "engaged,in_corridor,cbf_active,driver_intervened,collision,time_gap_s");
}

TEST(BenchTimeseries, WritesOneLineEachWithShortestNumbersAndEmptyNaN) {
  Sample s = test::active_sample(3, 25.5, 26.8224);
  s.lead_gap_m = 41.25;
  s.lead_speed_mps = 24.0;
  s.time_gap_s = 41.25 / 25.5;
  s.u_nom = s.u_cmd = 1.05792;
  s.mode = ControlMode::cbf;
  s.cbf_active = true;
  Sample idle;
  idle.t_s = 0.4;
  EXPECT_EQ(csv_of({s, idle}), kHeader +
                                   "\n0.3,69.997,25.5,26.8224,26.8224,1.05792,inf,1.05792,cbf,60,"
                                   "41.25,24,,1,1,1,0,0,1.6176470588235294\n"
                                   "0.4,,,,,,,,off,,,,,0,0,0,0,0,\n");
}

TEST(BenchTimeseries, RoundTripIsExactForAwkwardDoubles) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> any(-1e3, 1e3);
  const double awkward[] = {0.1 + 0.2, -0.0, 1e-310, 1.7976931348623157e308, -INFINITY, INFINITY, 1.0 / 3.0,
                            std::numeric_limits<double>::quiet_NaN(), 5e-324, 26.8224};
  std::vector<Sample> samples;
  for (int k = 0; k < 300; ++k) {
    Sample s;
    double* fields[] = {&s.mile_marker, &s.v,          &s.v_gr,           &s.ramp,    &s.u_nom,     &s.u_safe,
                        &s.u_cmd,       &s.lead_gap_m, &s.lead_speed_mps, &s.pilot_v, &s.time_gap_s};
    s.t_s = k / 10.0;
    for (double* f : fields) *f = (rng() % 3 == 0) ? awkward[rng() % std::size(awkward)] : any(rng);
    s.mode = static_cast<ControlMode>(rng() % 3);
    s.gantry = static_cast<int>(rng() % 80);
    s.engaged = rng() % 2;
    s.in_corridor = rng() % 2;
    s.cbf_active = rng() % 2;
    s.driver_intervened = rng() % 2;
    s.collision = rng() % 2;
    samples.push_back(s);
  }
  const std::string text = csv_of(samples);
  const std::vector<Sample> back = read_text(text);
  ASSERT_EQ(back.size(), samples.size());
  for (std::size_t k = 0; k < samples.size(); ++k) EXPECT_TRUE(same_sample(back[k], samples[k])) << "row " << k;
  EXPECT_EQ(csv_of(back), text);
}

TEST(BenchTimeseries, SameSampleTellsSignedZeroAndNaNApart) {
  Sample a, b;
  a.v = 0.0;
  b.v = -0.0;
  EXPECT_FALSE(same_sample(a, b));
  b.v = 0.0;
  EXPECT_TRUE(same_sample(a, b));  // both mile markers NaN
  b.mile_marker = 1.0;
  EXPECT_FALSE(same_sample(a, b));
}

TEST(BenchTimeseries, FileRoundTripAndUnopenablePath) {
  const std::vector<Sample> samples = test::linear_step(20.0, 22.2352, 5, 2.0, 40);
  const std::filesystem::path path = std::filesystem::temp_directory_path() / "sail-bench-ts-roundtrip.csv";
  write_timeseries_file(path, samples);
  const std::vector<Sample> back = read_timeseries_file(path);
  std::filesystem::remove(path);
  ASSERT_EQ(back.size(), samples.size());
  for (std::size_t k = 0; k < samples.size(); ++k) EXPECT_TRUE(same_sample(back[k], samples[k]));
  try {
    read_timeseries_file("/nonexistent/ts.csv");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/ts.csv: cannot open for reading");
  }
}

TEST(BenchTimeseries, AcceptsCrLfAndSkipsBlankLines) {
  const std::string row = "1,2,3,4,5,6,7,8,nominal,41,9,10,11,1,0,1,0,1,12";
  const std::vector<Sample> back = read_text(kHeader + "\r\n" + row + "\r\n\n");
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].gantry, 41);
  EXPECT_EQ(back[0].mode, ControlMode::nominal);
  EXPECT_TRUE(back[0].engaged);
  EXPECT_FALSE(back[0].in_corridor);
  EXPECT_TRUE(back[0].collision);
  EXPECT_EQ(back[0].time_gap_s, 12.0);
}

TEST(BenchTimeseries, ErrorsNameFileLineAndField) {
  EXPECT_EQ(read_error(""), "ts.csv:1: empty file, expected the header \"" + kHeader + "\"");
  EXPECT_EQ(read_error("t,v\n"), "ts.csv:1: expected the header \"" + kHeader + "\", got \"t,v\"");
  EXPECT_EQ(read_error(kHeader + "\n1,2,3\n"), "ts.csv:2: expected 19 fields, got 3");
  EXPECT_EQ(read_error(kHeader + "\n1,2,3,4,5,6,7,8,off,,,,,0,0,0,0,0,,\n"), "ts.csv:2: expected 19 fields, got more");
  EXPECT_EQ(read_error(kHeader + "\n0,,,,,,,,off,,,,,0,0,0,0,0,\n0.1,x,,,,,,,off,,,,,0,0,0,0,0,\n"),
            "ts.csv:3: column mile_marker: expected a number or an empty field, got \"x\"");
  EXPECT_EQ(read_error(kHeader + "\n0,1.5e,,,,,,,off,,,,,0,0,0,0,0,\n"),
            "ts.csv:2: column mile_marker: expected a number or an empty field, got \"1.5e\"");
  EXPECT_EQ(read_error(kHeader + "\n,,,,,,,,off,,,,,0,0,0,0,0,\n"),
            "ts.csv:2: column t_s: expected a number, got an empty field");
  EXPECT_EQ(read_error(kHeader + "\n0,,,,,,,,acc,,,,,0,0,0,0,0,\n"),
            "ts.csv:2: column mode: expected off, nominal, cbf or aeb, got \"acc\"");
  EXPECT_EQ(read_error(kHeader + "\n0,,,,,,,,off,0,,,,0,0,0,0,0,\n"),
            "ts.csv:2: column gantry: expected a gantry id >= 1 or an empty field, got \"0\"");
  EXPECT_EQ(read_error(kHeader + "\n0,,,,,,,,off,,,,,0,0,yes,0,0,\n"),
            "ts.csv:2: column cbf_active: expected 0 or 1, got \"yes\"");
}

// Only what the writer writes: "inf" and "-inf" (to_chars' infinities), never from_chars'
// other spellings; and time that moves forward.
TEST(BenchTimeseries, NonFiniteTextAndTimeThatDoesNotAdvanceAreRefused) {
  const std::vector<Sample> inf = read_text(kHeader + "\n0,,,,,,inf,-inf,off,,,,,0,0,0,0,0,\n");
  ASSERT_EQ(inf.size(), 1u);
  EXPECT_EQ(inf[0].u_safe, INFINITY);
  EXPECT_EQ(inf[0].u_cmd, -INFINITY);
  for (const char* text : {"nan", "NaN", "INF", "infinity", "+inf", "1e999", " 1"})
    EXPECT_EQ(read_error(kHeader + "\n0,," + text + ",,,,,,off,,,,,0,0,0,0,0,\n"),
              std::string("ts.csv:2: column v: expected a number or an empty field, got \"") + text + "\"");
  EXPECT_EQ(read_error(kHeader + "\ninf,,,,,,,,off,,,,,0,0,0,0,0,\n"), "ts.csv:2: column t_s: expected a finite time, got \"inf\"");
  EXPECT_EQ(read_error(kHeader + "\n0.3,,,,,,,,off,,,,,0,0,0,0,0,\n0.2,,,,,,,,off,,,,,0,0,0,0,0,\n"),
            "ts.csv:3: column t_s: expected a time after the row before's 0.3, got \"0.2\"");
  EXPECT_EQ(read_error(kHeader + "\n0.3,,,,,,,,off,,,,,0,0,0,0,0,\n0.3,,,,,,,,off,,,,,0,0,0,0,0,\n"),
            "ts.csv:3: column t_s: expected a time after the row before's 0.3, got \"0.3\"");
}

TEST(BenchTimeseries, ControlModeWords) {
  EXPECT_EQ(to_string(ControlMode::off), "off");
  EXPECT_EQ(to_string(ControlMode::nominal), "nominal");
  EXPECT_EQ(to_string(ControlMode::cbf), "cbf");
  EXPECT_EQ(parse_control_mode("cbf"), ControlMode::cbf);
  try {
    parse_control_mode("CBF");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "control mode \"CBF\": expected off, nominal, cbf or aeb");
  }
}

}  // namespace
}  // namespace sail::bench
