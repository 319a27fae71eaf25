// sail-can monitor's table without a terminal: the exact lines for a known sequence of
// frames, the rate over its window, the age, unknown ids, short and error frames.
#include <gtest/gtest.h>

#include "sail/can/monitor.hpp"

using namespace sail::can;

namespace {

const char* kMonitorDbc = R"(VERSION ""
BO_ 256 ENGINE: 4 ECU
 SG_ RPM : 0|16@1+ (0.25,0) [0|16383.75] "rpm" X
 SG_ GEAR : 16|3@1+ (1,0) [0|7] "" X
 SG_ COOLANT : 24|8@1+ (1,-40) [-40|215] "degC" X
BO_ 512 BRAKE: 2 ECU
 SG_ PRESSURE : 0|12@1+ (0.1,0) [0|409.5] "bar" X
BO_ 2147487744 BODY: 1 ECU
 SG_ DOOR : 0|1@1+ (1,0) [0|1] "" X
VAL_ 256 GEAR 0 "P" 1 "R" 2 "N" 3 "D" ;
)";

// ENGINE at 10 Hz from 0.0 to 0.9 s (RPM 1000 + 250 k, the last 3250 rpm, GEAR D, 90 degC),
// BRAKE once with 123.4 bar and once too short, an unknown id twice.
MonitorTable monitor_sequence(const Codec& codec) {
  MonitorTable table(codec);
  for (int k = 0; k < 10; ++k) {
    const int raw = (1000 + 250 * k) * 4;
    Frame f = make_frame(256, "00000382");
    f.data[0] = static_cast<std::uint8_t>(raw & 0xFF);
    f.data[1] = static_cast<std::uint8_t>(raw >> 8);
    table.update(f, k / 10.0);
    if (k == 2 || k == 4) table.update(make_frame(0x7FF, "01"), k / 10.0);
    if (k == 5) table.update(make_frame(512, "D204"), 0.5);
    if (k == 6) table.update(make_frame(512, "D2"), 0.6);
  }
  return table;
}

}  // namespace

TEST(MonitorTable, RendersTheLatestValuesRateAndAgeOfEachMessage) {
  Codec codec(parse_dbc_text(kMonitorDbc, "monitor.dbc"));
  MonitorTable table = monitor_sequence(codec);
  EXPECT_EQ(table.frames(), 14u);
  const std::vector<std::string> expected{
      "14 frames, 2 messages, 1 unknown id, 0 error frames",
      "MESSAGE                      ID           FRAMES   RATE Hz     AGE s",
      "BRAKE                        0x200             2      10.0     0.400  (1 shorter than 2 bytes)",
      "  PRESSURE                   123.4 bar",
      "ENGINE                       0x100            10      10.0     0.100",
      "  RPM                        3250.00 rpm",
      "  GEAR                       D (3)",
      "  COOLANT                    90 degC",
      "(unknown)                    0x7FF             2       5.0     0.600",
  };
  EXPECT_EQ(table.render(1.0), expected);
}

TEST(MonitorTable, TheRateCountsOnlyTheWindowAndTheAgeKeepsGrowing) {
  Codec codec(parse_dbc_text(kMonitorDbc, "monitor.dbc"));
  MonitorTable table = monitor_sequence(codec);
  // 2.6 s after ENGINE's last frame (2.9 s after BRAKE's): none of their frames is in the 2 s window.
  auto lines = table.render(3.5);
  EXPECT_EQ(lines[4], "ENGINE                       0x100            10         -     2.600");
  EXPECT_EQ(lines[2], "BRAKE                        0x200             2         -     2.900  (1 shorter than 2 bytes)");

  // A steady 50 Hz message for 5 s reads 50.0 over the last 2 s, whatever came before.
  MonitorTable fast(codec, {.rate_window_s = 2.0, .choices = true});
  for (int k = 0; k < 100; ++k) fast.update(make_frame(256, "00000382"), k * 0.1);           // 10 Hz for 10 s
  for (int k = 0; k <= 250; ++k) fast.update(make_frame(256, "00000382"), 10.0 + k * 0.02);  // then 50 Hz
  EXPECT_EQ(fast.render(15.0)[2], "ENGINE                       0x100           351      50.0     0.000");
  EXPECT_EQ(fast.render(15.25)[2], "ENGINE                       0x100           351      50.0     0.250");
}

TEST(MonitorTable, ChoicesAsNumbersWidthsExtendedIdsAndErrorFrames) {
  Codec codec(parse_dbc_text(kMonitorDbc, "monitor.dbc"));
  MonitorTable table(codec, {.rate_window_s = 2.0, .choices = false});
  table.update(make_frame(256, "A00F0128"), 0.0);
  Frame door = make_frame(0x1000, "01", true);
  table.update(door, 0.25);
  Frame err = make_frame(0x004, "0000000000000000");
  err.error = true;
  table.update(err, 0.5);
  const std::vector<std::string> expected{
      "3 frames, 2 messages, 0 unknown ids, 1 error frame",
      "MESSAGE                      ID           FRAMES   RATE Hz     AGE s",
      "BODY                         0x00001000        1         -     0.250",
      "  DOOR                       1",
      "ENGINE                       0x100             1         -     0.500",
      "  RPM                        1000.00 rpm",
      "  GEAR                       1",
      "  COOLANT                    0 degC",
  };
  EXPECT_EQ(table.render(0.5), expected);
  for (const auto& line : table.render(0.5, 12)) EXPECT_LE(line.size(), 12u) << line;
  EXPECT_EQ(table.render(0.5, 12)[2], "BODY        ");
}

TEST(MonitorTable, FormatsValuesToTheSignalsResolution) {
  Signal s;
  s.factor = 0.01;
  s.offset = -67.67;
  s.unit = "km/h";
  EXPECT_EQ(format_signal_value(s, 176.29000000000002, 24396, true), "176.29 km/h");
  s.offset = 0;
  EXPECT_EQ(format_signal_value(s, -0.0, 0, true), "0.00 km/h");
  s.factor = 1;
  s.unit = "";
  s.is_signed = true;
  s.choices = {{-1, "invalid"}};
  EXPECT_EQ(format_signal_value(s, -1, -1, true), "invalid (-1)");
  EXPECT_EQ(format_signal_value(s, -1, -1, false), "-1");
  s.value_type = ValueType::float32;
  EXPECT_EQ(format_signal_value(s, 0.1f, 0, true), "0.10000000149011612");
}
