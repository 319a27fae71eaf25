// DBC forms real files use that a strict reading of the grammar would drop: Vector's long
// names (CANdb++ cuts names past 32 characters on the BO_/SG_ line and keeps them whole in
// SystemMessageLongSymbol / SystemSignalLongSymbol) and one signal name under several
// values of a message's multiplexer.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "sail/can/codec.hpp"
#include "sail/can/dbc.hpp"

namespace sail::can {
namespace {

constexpr const char* kPagedDbc = R"(VERSION ""
BU_: BMS
BO_ 1024 BATTERY_CELL_VOLTAGES_PER_PAGE_X: 8 BMS
 SG_ PAGE M : 0|8@1+ (1,0) [0|255] "" BMS
 SG_ CELL_V m0 : 8|16@1+ (0.001,0) [0|5] "V" BMS
 SG_ CELL_V m1 : 24|16@1+ (0.001,0) [0|5] "V" BMS
 SG_ PACK_TEMPERATURE_OF_MODULE_THR : 40|8@1- (1,0) [-40|85] "degC" BMS
BA_DEF_ BO_ "SystemMessageLongSymbol" STRING ;
BA_DEF_ SG_ "SystemSignalLongSymbol" STRING ;
BA_DEF_ SG_ "GenSigStartValue" INT 0 65535;
BA_ "SystemMessageLongSymbol" BO_ 1024 "BATTERY_CELL_VOLTAGES_PER_PAGE_X_OF_THE_PACK";
BA_ "SystemSignalLongSymbol" SG_ 1024 PACK_TEMPERATURE_OF_MODULE_THR "PACK_TEMPERATURE_OF_MODULE_THREE";
BA_ "GenSigStartValue" SG_ 1024 CELL_V 3000;
CM_ SG_ 1024 CELL_V "the page's cell";
VAL_ 1024 CELL_V 0 "no reading";
)";

Frame frame_of(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  Frame f;
  f.id = id;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (auto b : bytes) f.data[i++] = b;
  return f;
}

TEST(DbcRealWorld, LongNamesReplaceTheCutOnes) {
  Database db = parse_dbc_text(kPagedDbc, "paged.dbc");
  ASSERT_EQ(db.messages.size(), 1u);
  const Message& m = db.messages[0];
  EXPECT_EQ(m.name, "BATTERY_CELL_VOLTAGES_PER_PAGE_X_OF_THE_PACK");
  ASSERT_EQ(m.signals.size(), 4u);
  EXPECT_EQ(m.signals[3].name, "PACK_TEMPERATURE_OF_MODULE_THREE");
  Codec codec(std::move(db));
  EXPECT_NE(codec.find("BATTERY_CELL_VOLTAGES_PER_PAGE_X_OF_THE_PACK"), nullptr);
  EXPECT_EQ(codec.find("BATTERY_CELL_VOLTAGES_PER_PAGE_X"), nullptr);
  auto r = codec.encode("BATTERY_CELL_VOLTAGES_PER_PAGE_X_OF_THE_PACK", {{"PACK_TEMPERATURE_OF_MODULE_THREE", -5.0}},
                        EncodeOptions{true});
  EXPECT_EQ(r.frame.data[5], 0xFB);
}

TEST(DbcRealWorld, ALongNamedSwitchStillSelects) {
  Database db = parse_dbc_text(R"(VERSION ""
BO_ 5 M: 2 X
 SG_ SW M : 0|8@1+ (1,0) [0|0] "" X
 SG_ A m1 : 8|8@1+ (1,0) [0|0] "" X
BA_DEF_ SG_ "SystemSignalLongSymbol" STRING ;
BA_ "SystemSignalLongSymbol" SG_ 5 SW "THE_SWITCH_WITH_A_NAME_PAST_32_CHARS";
)",
                               "sw.dbc");
  EXPECT_EQ(db.messages[0].signals[1].multiplexer_signal, "THE_SWITCH_WITH_A_NAME_PAST_32_CHARS");
  Codec codec(std::move(db));
  std::vector<double> v(2);
  std::vector<std::uint8_t> active(2);
  ASSERT_EQ(codec.decode(*codec.find("M"), frame_of(5, {1, 42}), v.data(), active.data()), DecodeStatus::ok);
  EXPECT_EQ(active[1], 1);
  EXPECT_EQ(v[1], 42.0);
}

TEST(DbcRealWorld, OneNameUnderSeveralMultiplexerValuesIsKeptForEach) {
  Database db = parse_dbc_text(kPagedDbc, "paged.dbc");
  const Message& m = db.messages[0];
  ASSERT_EQ(m.signals.size(), 4u);
  const Signal& page0 = m.signals[1];
  const Signal& page1 = m.signals[2];
  EXPECT_EQ(page0.name, "CELL_V");
  EXPECT_EQ(page1.name, "CELL_V");
  EXPECT_EQ(page0.start_bit, 8u);
  EXPECT_EQ(page1.start_bit, 24u);
  EXPECT_EQ(page0.multiplexer_signal, "PAGE");
  EXPECT_EQ(page1.multiplexer_signal, "PAGE");
  EXPECT_EQ(page0.mux_ranges.front().low, 0u);
  EXPECT_EQ(page1.mux_ranges.front().low, 1u);
  // CM_, VAL_ and BA_ naming CELL_V speak of both.
  for (const Signal* s : {&page0, &page1}) {
    EXPECT_EQ(s->comment, "the page's cell");
    ASSERT_EQ(s->choices.size(), 1u);
    EXPECT_EQ(s->choices.at(0), "no reading");
    EXPECT_EQ(std::get<std::int64_t>(s->attributes.at("GenSigStartValue")), 3000);
  }

  Codec codec(std::move(db));
  const CompiledMessage& cm = *codec.find(std::uint32_t{1024}, false);
  std::vector<double> v(4);
  std::vector<std::uint8_t> active(4);
  // Page 0 holds its cell at bits 8..23, page 1 at 24..39: each page decodes its own.
  ASSERT_EQ(codec.decode(cm, frame_of(1024, {0, 0xE8, 0x0C, 0, 0, 0, 0, 0}), v.data(), active.data()), DecodeStatus::ok);
  EXPECT_EQ(active[1], 1);
  EXPECT_EQ(active[2], 0);
  EXPECT_DOUBLE_EQ(v[1], 3.304);
  ASSERT_EQ(codec.decode(cm, frame_of(1024, {1, 0, 0, 0xD0, 0x0C, 0, 0, 0}), v.data(), active.data()), DecodeStatus::ok);
  EXPECT_EQ(active[1], 0);
  EXPECT_EQ(active[2], 1);
  EXPECT_DOUBLE_EQ(v[2], 3.28);

  // Encoding by the shared name fills whichever the page selects, strict mode included.
  auto r = codec.encode(cm, {{"PAGE", 1.0}, {"CELL_V", 3.28}}, EncodeOptions{true});
  EXPECT_TRUE(r.ignored.empty());
  EXPECT_EQ(r.frame.data[0], 1);
  EXPECT_EQ(r.frame.data[1], 0);
  EXPECT_EQ(r.frame.data[3], 0xD0);
  EXPECT_EQ(r.frame.data[4], 0x0C);
}

TEST(DbcRealWorld, ANameTwiceUnderOneValueIsStillADuplicate) {
  const char* dbc = R"(VERSION ""
BO_ 7 M: 4 X
 SG_ SW M : 0|8@1+ (1,0) [0|0] "" X
 SG_ A m1 : 8|8@1+ (1,0) [0|0] "" X
 SG_ A m1 : 16|8@1+ (1,0) [0|0] "" X
 SG_ B : 24|4@1+ (1,0) [0|0] "" X
 SG_ B : 28|4@1+ (1,0) [0|0] "" X
)";
  DbcParseOptions strict;
  strict.strict = true;
  try {
    parse_dbc_text(dbc, "dup.dbc", strict);
    FAIL() << "no error";
  } catch (const DbcError& e) {
    EXPECT_STREQ(e.what(),
                 "dup.dbc:5:2: duplicate signal A in message M under the same multiplexer value; the later definition "
                 "is ignored (strict mode)");
  }
  Database db = parse_dbc_text(dbc, "dup.dbc");
  ASSERT_EQ(db.messages[0].signals.size(), 3u);
  EXPECT_EQ(db.messages[0].signals[1].start_bit, 8u);
  EXPECT_EQ(db.messages[0].signals[2].name, "B");
  EXPECT_EQ(db.messages[0].signals[2].start_bit, 24u);
}

// In the decoded CSV the pages' CELL_V share one column: a row holds the cell its page has.
TEST(DbcRealWorld, TwinsShareOneCsvColumn) {
  Codec codec(parse_dbc_text(kPagedDbc, "paged.dbc"));
  const std::string path =
      (std::filesystem::temp_directory_path() / ("sail_twins_" + std::to_string(::getpid()) + ".csv")).string();
  DecodedCsvOptions o;
  o.signals = {"CELL_V", "*THREE"};
  auto w = make_decoded_csv_writer(path, codec, o);
  w->write(frame_of(1024, {0, 0xE8, 0x0C, 0, 0, 0xFB, 0, 0}));
  w->write(frame_of(1024, {1, 0, 0, 0xD0, 0x0C, 0x14, 0, 0}));
  w->close();
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text,
            "t,BATTERY_CELL_VOLTAGES_PER_PAGE_X_OF_THE_PACK.CELL_V [V],"
            "BATTERY_CELL_VOLTAGES_PER_PAGE_X_OF_THE_PACK.PACK_TEMPERATURE_OF_MODULE_THREE [degC]\n"
            "0.000000,3.304,-5\n"
            "0.000000,3.28,20\n");
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace sail::can
