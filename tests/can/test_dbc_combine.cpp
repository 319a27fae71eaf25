// Several DBCs as one database (sail-can --dbc A --dbc B): a bench bus.log carries the
// car's messages and the firmware's telemetry, each in its own DBC.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "sail/can/codec.hpp"
#include "sail/can/dbc.hpp"

namespace sail::can {
namespace {

constexpr const char* kCarDbc = R"(VERSION ""
BU_: CAR
BO_ 180 SPEED: 8 CAR
 SG_ SPEED : 47|16@0+ (0.01,0) [0|250] "km/h" Vector__XXX
BO_ 835 ACC_CONTROL: 8 CAR
 SG_ ACCEL_CMD : 7|16@0- (0.001,0) [-20|20] "m/s^2" Vector__XXX
)";

constexpr const char* kTelemetryDbc = R"(VERSION ""
BU_: PI
BO_ 1776 FW_STATE: 8 PI
 SG_ MODE : 0|2@1+ (1,0) [0|3] "" Vector__XXX
VAL_ 1776 MODE 0 "off" 1 "driver" 2 "vsl" ;
)";

std::string combine_error(const std::vector<std::pair<std::string, std::string>>& files) {
  std::vector<Database> parts;
  for (const auto& [name, text] : files) parts.push_back(parse_dbc_text(text, name));
  try {
    combine_databases(std::move(parts));
  } catch (const DbcError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(DbcCombine, TwoDatabasesDecodeTheirOwnMessages) {
  std::vector<Database> parts;
  parts.push_back(parse_dbc_text(kCarDbc, "car.dbc"));
  parts.push_back(parse_dbc_text(kTelemetryDbc, "fw.dbc"));
  const Database db = combine_databases(std::move(parts));
  ASSERT_EQ(db.messages.size(), 3u);
  EXPECT_EQ(db.messages[0].name, "SPEED");
  EXPECT_EQ(db.messages[2].name, "FW_STATE");
  EXPECT_EQ(db.messages[2].where.file, "fw.dbc");
  EXPECT_EQ(db.nodes, (std::vector<std::string>{"CAR", "PI"}));
  EXPECT_EQ(db.files, (std::vector<std::string>{"car.dbc", "fw.dbc"}));

  const Codec codec(db);
  Frame speed;
  speed.id = 180;
  speed.len = 8;
  speed.data[5] = 0x27;  // SPEED raw 10000 at bits 47..32 (Motorola): 100.00 km/h
  speed.data[6] = 0x10;
  const CompiledMessage* m = codec.find(speed);
  ASSERT_NE(m, nullptr);
  double v[4];
  ASSERT_EQ(codec.decode(*m, speed, v, nullptr, nullptr), DecodeStatus::ok);
  EXPECT_DOUBLE_EQ(v[0], 100.0);
  Frame state;
  state.id = 1776;
  state.len = 8;
  state.data[0] = 2;
  m = codec.find(state);
  ASSERT_NE(m, nullptr);
  ASSERT_EQ(codec.decode(*m, state, v, nullptr, nullptr), DecodeStatus::ok);
  EXPECT_DOUBLE_EQ(v[0], 2.0);
  EXPECT_EQ(m->message->name, "FW_STATE");
}

TEST(DbcCombine, AnIdOrANameDefinedTwiceNamesBothDefinitions) {
  EXPECT_EQ(combine_error({{"car.dbc", kCarDbc}, {"again.dbc", "VERSION \"\"\nBO_ 835 OTHER: 8 X\n"}}),
            "again.dbc:2:1: id 0x343 is defined twice: OTHER (id 0x343) here and ACC_CONTROL (id 0x343) at car.dbc:5:1");
  EXPECT_EQ(combine_error({{"car.dbc", kCarDbc}, {"name.dbc", "VERSION \"\"\n\nBO_ 836 SPEED: 8 X\n"}}),
            "name.dbc:3:1: message name SPEED is defined twice: SPEED (id 0x344) here and SPEED (id 0x0B4) at car.dbc:3:1");
  // Extended and standard ids are different ids.
  EXPECT_EQ(combine_error({{"car.dbc", kCarDbc}, {"ext.dbc", "VERSION \"\"\nBO_ 2147484483 EXT: 8 X\n"}}), "(no error)");
  EXPECT_EQ(combine_error({{"car.dbc", kCarDbc}}), "(no error)");
}

}  // namespace
}  // namespace sail::can
