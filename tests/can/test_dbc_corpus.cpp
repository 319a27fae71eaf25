// Every third-party DBC in ../shared/data/dbc parses (lenient and, where the file is
// clean, strict); the files meant to fail fail with a message naming the place.
#include <gtest/gtest.h>

#include <filesystem>

#include "sail/can/dbc.hpp"

namespace fs = std::filesystem;
using namespace sail::can;

namespace {
std::vector<fs::path> corpus() {
  std::vector<fs::path> out;
  fs::path root = fs::path(SAIL_SHARED_DIR) / "data" / "dbc";
  if (!fs::exists(root)) return out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    auto ext = e.path().extension().string();
    if (ext == ".dbc" || ext == ".DBC") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}
}  // namespace

TEST(DbcCorpus, EveryFileParsesOrFailsClearly) {
  auto files = corpus();
  if (files.empty()) GTEST_SKIP() << "../shared/data/dbc is absent: third-party DBC corpus not available";
  int parsed = 0;
  for (const auto& f : files) {
    SCOPED_TRACE(f.string());
    if (f.filename() == "bad_message_length.dbc") {
      try {
        parse_dbc_file(f.string());
        ADD_FAILURE() << "bad_message_length.dbc parsed";
      } catch (const DbcError& e) {
        EXPECT_EQ(e.diagnostic.where.line, 40u);
        EXPECT_NE(std::string(e.what()).find("signal Signal1 (start bit 8, 1 bits, Intel) does not fit in message Message1 of 1 byte(s)"),
                  std::string::npos)
            << e.what();
      }
      continue;
    }
    try {
      Database db = parse_dbc_file(f.string());
      ++parsed;
      for (const auto& w : db.warnings) std::cout << "  warning: " << w.str() << "\n";
    } catch (const std::exception& e) {
      ADD_FAILURE() << e.what();
    }
  }
  EXPECT_GE(parsed, 86);
}

TEST(DbcCorpus, OpendbcImportsResolve) {
  fs::path p = fs::path(SAIL_SHARED_DIR) / "data/dbc/opendbc/toyota_nodsu_pt.dbc";
  if (!fs::exists(p)) GTEST_SKIP() << p << " is absent";
  Database db = parse_dbc_file(p.string(), DbcParseOptions{.strict = true, .resolve_imports = true, .on_warning = {}, .on_skipped = {}});
  ASSERT_EQ(db.files.size(), 3u);
  const Message* acc = db.find(835, false);
  ASSERT_NE(acc, nullptr);
  EXPECT_EQ(acc->name, "ACC_CONTROL");
  const Signal* cmd = acc->find_signal("ACCEL_CMD");
  ASSERT_NE(cmd, nullptr);
  EXPECT_EQ(cmd->start_bit, 7u);
  EXPECT_EQ(cmd->length, 16u);
  EXPECT_EQ(cmd->byte_order, ByteOrder::big_endian);
  EXPECT_TRUE(cmd->is_signed);
  EXPECT_DOUBLE_EQ(cmd->factor, 0.001);
  EXPECT_EQ(cmd->unit, "m/s^2");
  ASSERT_NE(db.find(550, false), nullptr);  // BRAKE_MODULE from the importing file itself
  EXPECT_EQ(db.find("BRAKE_MODULE")->find_signal("BRAKE_PRESSED")->start_bit, 37u);
}

TEST(DbcCorpus, Cp1252IsReadAsUtf8) {
  fs::path p = fs::path(SAIL_SHARED_DIR) / "data/dbc/cantools/cp1252.dbc";
  if (!fs::exists(p)) GTEST_SKIP() << p << " is absent";
  Database db = parse_dbc_file(p.string());
  bool found_non_ascii = false;
  for (const auto& m : db.messages)
    for (const auto& s : m.signals) {
      for (unsigned char c : s.unit) found_non_ascii |= c >= 0x80;
      for (const auto& [_, label] : s.choices)
        for (unsigned char c : label) found_non_ascii |= c >= 0x80;
    }
  for (const auto& [_, c] : db.node_comments)
    if (c.find("\xE2\x82\xAC") != std::string::npos) found_non_ascii = true;  // 0x80 is the euro sign
  EXPECT_TRUE(found_non_ascii);
}

#include "sail/can/codec.hpp"

TEST(DbcCorpus, CascadedExtendedMultiplexing) {
  fs::path p = fs::path(SAIL_SHARED_DIR) / "data/dbc/cantools/issue_184_extended_mux_cascaded.dbc";
  if (!fs::exists(p)) GTEST_SKIP() << p << " is absent";
  Codec codec(parse_dbc_file(p.string()));
  auto active = [&](const std::string& hex) {
    std::string out;
    for (const auto& v : codec.decode(make_frame(1, hex, true))) out += v.signal->name + "=" + std::to_string(v.raw) + " ";
    return out;
  };
  EXPECT_EQ(active("02010A0B00000000"), "muxed_B_1=11 muxed_A_2_MUX_B=1 MUX_A=2 ");
  EXPECT_EQ(active("02000A0B00000000"), "muxed_B_0=10 muxed_A_2_MUX_B=0 MUX_A=2 ");
  EXPECT_EQ(active("01FF0A0B00000000"), "muxed_A_1=-1 MUX_A=1 ");
  EXPECT_EQ(active("03FF0A0B00000000"), "MUX_A=3 ");
}

TEST(DbcCorpus, FrameFormatsFromVFrameFormat) {
  fs::path p = fs::path(SAIL_SHARED_DIR) / "data/dbc/cantools/fd_test.dbc";
  if (!fs::exists(p)) GTEST_SKIP() << p << " is absent";
  Database db = parse_dbc_file(p.string());
  EXPECT_TRUE(db.find("TestMsg_FDStd")->fd);
  EXPECT_FALSE(db.find("TestMsg_FDStd")->extended);
  EXPECT_TRUE(db.find("TestMsg_FDEx")->fd);
  EXPECT_TRUE(db.find("TestMsg_FDEx")->extended);
  EXPECT_EQ(db.find("TestMsg_FDEx")->id, 0u);
  EXPECT_FALSE(db.find("TestMsg_Ex")->fd);
  EXPECT_TRUE(db.find("TestMsg_Ex")->extended);
  EXPECT_EQ(db.find("TestMsg_Ex")->id, 3u);
  EXPECT_FALSE(db.find("TestMsg_Std")->fd);
  Codec codec(std::move(db));
  Frame f = codec.encode("TestMsg_FDStd", {{"TestSig_Copy_2", -3.0}}).frame;
  EXPECT_TRUE(f.fd);
  EXPECT_EQ(to_cansend(f), "001##4FD00000000000000");
}
