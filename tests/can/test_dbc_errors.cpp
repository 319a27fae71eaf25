// Malformed DBC input: a clear error naming file:line:column, never a crash or a hang.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <unistd.h>

#include "sail/can/dbc.hpp"

using namespace sail::can;

namespace {
std::string dbc_error_of(const std::string& text, bool strict = false) {
  try {
    parse_dbc_text(text, "in.dbc", DbcParseOptions{.strict = strict, .resolve_imports = true, .on_warning = {}, .on_skipped = {}});
  } catch (const DbcError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(DbcErrors, NameThePlaceAndWhatWasExpected) {
  EXPECT_EQ(dbc_error_of("BO_ 12 M: 8 X\n SG_ A : 0|8@2+ (1,0) [0|0] \"\" X\n"),
            "in.dbc:2:14: expected byte order 0 (Motorola) or 1 (Intel) after '@', found '2+'");
  EXPECT_EQ(dbc_error_of("BO_ 12 M: 8 X\n SG_ A : 0|8@1+ (1,0 [0|0] \"\" X\n"),
            "in.dbc:2:22: expected ')' after factor,offset of A, found '[0|0]'");
  EXPECT_EQ(dbc_error_of("BO_ 12 M 8 X\n"), "in.dbc:1:10: expected ':' after the message name M, found '8'");
  EXPECT_EQ(dbc_error_of("BO_ 12 M: 9 X\n"), "no error");  // FD length 9 is odd but allowed
  EXPECT_EQ(dbc_error_of("BO_ 12 M: 65 X\n"), "in.dbc:1:11: message M: length 65 is out of range 0..64");
  EXPECT_EQ(dbc_error_of("BO_ 12 M: 8 X\n SG_ A : 60|8@1+ (1,0) [0|0] \"\" X\n"),
            "in.dbc:2:10: signal A (start bit 60, 8 bits, Intel) does not fit in message M of 8 byte(s)");
  EXPECT_EQ(dbc_error_of(" SG_ A : 0|8@1+ (1,0) [0|0] \"\" X\n"),
            "in.dbc:1:2: SG_ outside a message: expected a BO_ line before it");
  EXPECT_EQ(dbc_error_of("CM_ \"never closed\n\n"), "in.dbc:1:5: unterminated string (opened here)");
  EXPECT_EQ(dbc_error_of("VAL_ 12 A 1 \"x\" 2;\n"), "in.dbc:1:18: expected the description of value 2 in VAL_ (a quoted string), found ';'");
  EXPECT_EQ(dbc_error_of("BO_ 12 M: 8 X\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" X\nSIG_VALTYPE_ 12 A : 1;\n"),
            "in.dbc:3:21: signal A: float (SIG_VALTYPE_ 1) needs 32 bits, has 8");
  EXPECT_EQ(dbc_error_of("\x01\x02garbage"), "in.dbc:1:1: expected a DBC keyword (VERSION, NS_, BS_, BU_, BO_, SG_, CM_, BA_DEF_, BA_, VAL_, ...), found '\x01\x02garbage'");
}

TEST(DbcErrors, StrictRefusesWhatLenientSkips) {
  std::string text = "BO_ 12 M: 8 X\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" X\nFOO_ bar baz\nVAL_ 13 B 1 \"x\";\n";
  std::vector<std::string> warnings;
  Database db = parse_dbc_text(text, "in.dbc", DbcParseOptions{.strict = false, .resolve_imports = true,
                                                               .on_warning = [&](const Diagnostic& d) { warnings.push_back(d.str()); },
                                                               .on_skipped = {}});
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_EQ(warnings[0], "in.dbc:3:1: unknown keyword 'FOO_' skipped to the end of its line");
  EXPECT_EQ(warnings[1], "in.dbc:4:1: VAL_ names unknown signal 13 B");
  EXPECT_EQ(db.messages.size(), 1u);
  EXPECT_EQ(dbc_error_of(text, true), "in.dbc:3:1: unknown keyword 'FOO_' skipped to the end of its line (strict mode)");
}

TEST(DbcErrors, ImportsResolveNextToTheFileAndCyclesAreRefused) {
  EXPECT_EQ(dbc_error_of("CM_ \"IMPORT missing.dbc\";\n"), "in.dbc:1:1: IMPORT: cannot open missing.dbc (resolved next to in.dbc)");
}

// A device or FIFO given as a DBC, directly or through IMPORT, is read up to the cap of one
// document and refused, not read until memory runs out (it grew to 4 GB before).
TEST(DbcErrors, ADeviceIsReadUpToTheCapAndRefused) {
  EXPECT_EQ(dbc_error_of("CM_ \"IMPORT /dev/zero\";\n"), "in.dbc:1:1: IMPORT: /dev/zero is larger than 64 MiB, the most read from one file");
  try {
    parse_dbc_file("/dev/zero");
    ADD_FAILURE() << "parsed /dev/zero";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "/dev/zero: is larger than 64 MiB, the most read from one file");
  }
}

TEST(DbcErrors, HugeLinesAndGarbageNeverCrash) {
  std::string huge = "CM_ \"" + std::string(10 * 1024 * 1024, 'x') + "\";\n";
  EXPECT_EQ(dbc_error_of(huge), "no error");
  std::string huge_bad = "BO_ 1 " + std::string(10 * 1024 * 1024, '7') + "\n";
  EXPECT_NE(dbc_error_of(huge_bad).find("in.dbc:1:"), std::string::npos);
  std::mt19937 rng(1);
  const std::string alphabet = "BO_SG_CMVAL \"|@+-()[]:;,0123456789\n\t xyzM";
  for (int trial = 0; trial < 2000; ++trial) {
    std::string s = "BO_ 1 M: 8 X\n SG_ ";
    int n = static_cast<int>(rng() % 80);
    for (int i = 0; i < n; ++i) s += alphabet[rng() % alphabet.size()];
    try {
      parse_dbc_text(s, "fuzz.dbc");
    } catch (const DbcError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("fuzz.dbc:", 0), 0u) << e.what();
    }
  }
}

namespace {
const std::string kMsg = "BO_ 100 M: 8 X\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" X\n";
const std::string kCycleTime = "BA_DEF_ BO_ \"GenMsgCycleTime\" INT 0 65535;\n";
}  // namespace

// Every integer is range-checked before use: past 64 bits is an error naming the place,
// what was expected and the range (it was an uncaught `stoll`, or a silent wrap).
TEST(DbcErrors, NumbersPast64BitsAreOutOfRange) {
  EXPECT_EQ(dbc_error_of(kCycleTime + kMsg + "BA_ \"GenMsgCycleTime\" BO_ 100 99999999999999999999999;\n"),
            "in.dbc:4:31: expected the value of attribute GenMsgCycleTime, found '99999999999999999999999' "
            "(out of range -9223372036854775808..9223372036854775807)");
  EXPECT_EQ(dbc_error_of(kCycleTime + "BA_DEF_DEF_ \"GenMsgCycleTime\" 99999999999999999999999;\n"),
            "in.dbc:2:31: expected the value of attribute GenMsgCycleTime, found '99999999999999999999999' "
            "(out of range -9223372036854775808..9223372036854775807)");
  EXPECT_EQ(dbc_error_of(kCycleTime + kMsg + "BA_ \"GenMsgCycleTime\" BO_ 100 0x10000000000000000;\n"),
            "in.dbc:4:31: expected the value of attribute GenMsgCycleTime, found '0x10000000000000000' "
            "(out of range -9223372036854775808..9223372036854775807)");
  EXPECT_EQ(dbc_error_of(kCycleTime + kMsg + "BA_ \"GenMsgCycleTime\" BO_ 100 -9223372036854775809;\n"),
            "in.dbc:4:31: expected the value of attribute GenMsgCycleTime, found '-9223372036854775809' "
            "(out of range -9223372036854775808..9223372036854775807)");
  EXPECT_EQ(dbc_error_of("BA_DEF_ BO_ \"H\" HEX 0 0x1FFFFFFFFFFFFFFFFF;\n"),
            "in.dbc:1:23: expected the maximum of attribute H, found '0x1FFFFFFFFFFFFFFFFF' "
            "(out of range -0xFFFFFFFFFFFFFFFF..0xFFFFFFFFFFFFFFFF)");
  EXPECT_EQ(dbc_error_of("BA_DEF_ BO_ \"F\" FLOAT 0 1e999;\n"),
            "in.dbc:1:25: expected the maximum of attribute F, found '1e999' (out of range -1.8e308..1.8e308)");
  EXPECT_EQ(dbc_error_of("BO_ 99999999999999999999 M: 8 X\n"),
            "in.dbc:1:5: expected a message id after BO_, found '99999999999999999999' (out of range 0..18446744073709551615)");
  // 2^64-1 fits the 64 bits, then is not a CAN id (it was read as -1: "not negative").
  EXPECT_EQ(dbc_error_of("BO_ 18446744073709551615 M: 8 X\n"),
            "in.dbc:1:5: message id 18446744073709551615 is out of range (11-bit ids up to 2047, 29-bit ids with bit 31 set)");
  // 2^64+1 wrapped to start bit 1 and was accepted.
  EXPECT_EQ(dbc_error_of("BO_ 100 M: 8 X\n SG_ A : 18446744073709551617|8@1+ (1,0) [0|0] \"\" X\n"),
            "in.dbc:2:10: expected the start bit of A, found '18446744073709551617' "
            "(out of range -9223372036854775808..9223372036854775807)");
  EXPECT_EQ(dbc_error_of(kMsg + "VAL_ 100 A 99999999999999999999 \"x\";\n"),
            "in.dbc:3:12: expected a value or ';' in VAL_, found '99999999999999999999' "
            "(out of range -9223372036854775808..9223372036854775807)");
  EXPECT_EQ(dbc_error_of("BO_ 100 M: 8 X\n SG_ A : 0|8@1+ (1e999,0) [0|0] \"\" X\n"),
            "in.dbc:2:18: expected the factor of A, found '1e999' (out of range -1.8e308..1.8e308)");
  EXPECT_EQ(dbc_error_of("BO_ 100 M: 8 X\n SG_ A : 0|8@1+ (1,0) [0|1e400] \"\" X\n"),
            "in.dbc:2:26: expected the maximum of A, found '1e400' (out of range -1.8e308..1.8e308)");
  // A huge token is cut short in the message.
  EXPECT_EQ(dbc_error_of(kMsg + "VAL_ 100 A " + std::string(100, '9') + " \"x\";\n"),
            "in.dbc:3:12: expected a value or ';' in VAL_, found '99999999999999999999999999999999... (100 characters)' "
            "(out of range -9223372036854775808..9223372036854775807)");
}

TEST(DbcErrors, NumbersAtTheEdgesOf64BitsAreRead) {
  Database db = parse_dbc_text(kCycleTime + "BA_DEF_ BO_ \"H\" HEX 0 0xFFFFFFFFFFFFFFFF;\n" + kMsg +
                                   "BA_ \"GenMsgCycleTime\" BO_ 100 010;\n"
                                   "BA_ \"H\" BO_ 100 0x7FFFFFFFFFFFFFFF;\n"
                                   "VAL_ 100 A -9223372036854775808 \"min\" 9223372036854775807 \"max\";\n",
                               "in.dbc");
  ASSERT_EQ(db.messages.size(), 1u);
  const Message& m = db.messages[0];
  EXPECT_EQ(std::get<std::int64_t>(m.attributes.at("GenMsgCycleTime")), 10);  // decimal, not octal
  EXPECT_EQ(std::get<std::int64_t>(m.attributes.at("H")), INT64_MAX);
  EXPECT_EQ(db.attribute_definitions.at("H").maximum, 18446744073709551615.0);
  EXPECT_EQ(*m.signals[0].choice(INT64_MIN), "min");
  EXPECT_EQ(*m.signals[0].choice(INT64_MAX), "max");
}

TEST(DbcErrors, MultiplexerValuesPast64BitsAreOutOfRange) {
  const std::string mux = "BO_ 100 M: 8 X\n SG_ S M : 0|8@1+ (1,0) [0|0] \"\" X\n";
  EXPECT_EQ(dbc_error_of(mux + " SG_ A m99999999999999999999 : 8|8@1+ (1,0) [0|0] \"\" X\n"),
            "in.dbc:3:9: expected the multiplexer value of A, found '99999999999999999999' (out of range 0..18446744073709551615)");
  const std::string a = mux + " SG_ A m1 : 8|8@1+ (1,0) [0|0] \"\" X\n";
  EXPECT_EQ(dbc_error_of(a + "SG_MUL_VAL_ 100 A S 0-99999999999999999999;\n"),
            "in.dbc:4:23: expected the HIGH of a range LOW-HIGH in SG_MUL_VAL_, found '99999999999999999999' "
            "(out of range 0..18446744073709551615)");
  EXPECT_EQ(dbc_error_of(a + "SG_MUL_VAL_ 100 A S 99999999999999999999-99999999999999999999;\n"),
            "in.dbc:4:21: expected the LOW of a range LOW-HIGH in SG_MUL_VAL_, found '99999999999999999999' "
            "(out of range 0..18446744073709551615)");
  Database db = parse_dbc_text(mux + " SG_ A m18446744073709551615 : 8|8@1+ (1,0) [0|0] \"\" X\n"
                                     " SG_ B m0 : 8|8@1+ (1,0) [0|0] \"\" X\n"
                                     "SG_MUL_VAL_ 100 B S 1-18446744073709551615;\n",
                               "in.dbc");
  const auto& sigs = db.messages.at(0).signals;
  ASSERT_EQ(sigs.size(), 3u);
  EXPECT_EQ(sigs[1].mux_ranges.at(0).low, UINT64_MAX);
  ASSERT_EQ(sigs[2].mux_ranges.size(), 1u);
  EXPECT_EQ(sigs[2].mux_ranges[0].low, 1u);
  EXPECT_EQ(sigs[2].mux_ranges[0].high, UINT64_MAX);
}

// A signal selected, through its switches, by itself could never be decoded: an error at
// the SG_MUL_VAL_ that closes the cycle, in lenient mode too.
TEST(DbcErrors, MultiplexerCyclesAreRefused) {
  const std::string ab = "BO_ 100 M: 8 X\n SG_ A m1M : 0|8@1+ (1,0) [0|0] \"\" X\n SG_ B m2M : 8|8@1+ (1,0) [0|0] \"\" X\n";
  EXPECT_EQ(dbc_error_of(ab + "SG_MUL_VAL_ 100 A B 1-1;\nSG_MUL_VAL_ 100 B A 2-2;\n"),
            "in.dbc:5:1: multiplexer cycle in message M: B is multiplexed by A, A by B; none of these signals can ever be decoded");
  EXPECT_EQ(dbc_error_of(ab + "SG_MUL_VAL_ 100 B A 2-2;\nSG_MUL_VAL_ 100 A B 1-1;\n"),
            "in.dbc:5:1: multiplexer cycle in message M: A is multiplexed by B, B by A; none of these signals can ever be decoded");
  EXPECT_EQ(dbc_error_of("BO_ 100 M: 8 X\n SG_ A m1M : 0|8@1+ (1,0) [0|0] \"\" X\nSG_MUL_VAL_ 100 A A 1-1;\n"),
            "in.dbc:3:1: multiplexer cycle in message M: A is multiplexed by A; none of these signals can ever be decoded");
  // A longer cycle below a good top-level switch; the other signals do not matter.
  const std::string abc = "BO_ 7 N: 8 X\n SG_ S M : 0|8@1+ (1,0) [0|0] \"\" X\n SG_ T m0 : 8|8@1+ (1,0) [0|0] \"\" X\n" +
                          ab + " SG_ C m3M : 16|8@1+ (1,0) [0|0] \"\" X\n SG_ D m4 : 24|8@1+ (1,0) [0|0] \"\" X\n"
                          " SG_ S M : 32|8@1+ (1,0) [0|0] \"\" X\n";
  EXPECT_EQ(dbc_error_of(abc + "SG_MUL_VAL_ 100 D C 4-4;\nSG_MUL_VAL_ 100 A C 1-1;\nSG_MUL_VAL_ 100 C B 3-3;\n"
                           "SG_MUL_VAL_ 100 B A 2-2;\n"),
            "in.dbc:13:1: multiplexer cycle in message M: B is multiplexed by A, A by C, C by B; none of these signals can ever be decoded");
  // Two mNM switches and no M: each can only be selected by the other.
  EXPECT_EQ(dbc_error_of(ab), "in.dbc:3:2: multiplexer cycle in message M: B is multiplexed by A, A by B; none of these signals can ever be decoded");
  // A chain is not a cycle: D by C, C by B, B by A, A (m1M, no SG_MUL_VAL_) by the top-level S.
  Database chain = parse_dbc_text(abc + "SG_MUL_VAL_ 100 D C 4-4;\nSG_MUL_VAL_ 100 C B 3-3;\nSG_MUL_VAL_ 100 B A 2-2;\n", "in.dbc");
  EXPECT_EQ(chain.messages.at(1).signals.at(0).multiplexer_signal, "S");
  ASSERT_EQ(chain.warnings.size(), 1u);
  EXPECT_EQ(chain.warnings[0].str(), "in.dbc:5:2: signal A of M has several possible multiplexers and no SG_MUL_VAL_; using S");
  // An mNM signal is selected by the message's one M, never by itself (it was when it came
  // first: A "m1M" before S "M" made A multiplexed by A, with a warning).
  Database db = parse_dbc_text("BO_ 100 M: 8 X\n SG_ A m1M : 0|8@1+ (1,0) [0|0] \"\" X\n SG_ S M : 8|8@1+ (1,0) [0|0] \"\" X\n"
                               " SG_ B m2 : 16|8@1+ (1,0) [0|0] \"\" X\nSG_MUL_VAL_ 100 B A 2-2;\n",
                               "in.dbc");
  EXPECT_EQ(db.messages.at(0).signals.at(0).multiplexer_signal, "S");
  EXPECT_TRUE(db.warnings.empty());
  // Across an IMPORT: the cycle is closed in the importing file.
  auto dir = std::filesystem::temp_directory_path() / ("sail_dbc_mux_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "sub.dbc") << ab << "SG_MUL_VAL_ 100 A B 1-1;\n";
  std::ofstream(dir / "main.dbc") << "CM_ \"IMPORT sub.dbc\";\nSG_MUL_VAL_ 100 B A 2-2;\n";
  try {
    parse_dbc_file((dir / "main.dbc").string());
    ADD_FAILURE() << "no error";
  } catch (const DbcError& e) {
    EXPECT_EQ(e.what(), (dir / "main.dbc").string() +
                            ":2:1: multiplexer cycle in message M: B is multiplexed by A, A by B; none of these signals can ever be decoded");
  }
  std::filesystem::remove_all(dir);
  // Several candidates and no SG_MUL_VAL_: still a warning; the top-level M is preferred.
  db = parse_dbc_text(ab + " SG_ S M : 16|8@1+ (1,0) [0|0] \"\" X\nSG_MUL_VAL_ 100 B S 2-2;\n", "in.dbc");
  EXPECT_EQ(db.messages.at(0).signals.at(0).multiplexer_signal, "S");
  ASSERT_EQ(db.warnings.size(), 1u);
  EXPECT_EQ(db.warnings[0].str(), "in.dbc:2:2: signal A of M has several possible multiplexers and no SG_MUL_VAL_; using S");
}

// Long lists are read whole (the parser is linear; speed is BM_ParseDbcLongBU's business).
TEST(DbcErrors, LongListsAreReadWhole) {
  std::string bu = "BU_:";
  for (int i = 0; i < 200'000; ++i) bu += " N" + std::to_string(i);
  Database db = parse_dbc_text(bu + " N7\n", "in.dbc");
  ASSERT_EQ(db.nodes.size(), 200'000u);
  EXPECT_EQ(db.nodes.front(), "N0");
  EXPECT_EQ(db.nodes.back(), "N199999");
  ASSERT_EQ(db.warnings.size(), 1u);
  EXPECT_EQ(db.warnings[0].str(), "in.dbc:1:1488896: duplicate node N7 in BU_; listed once");
  EXPECT_EQ(dbc_error_of("BU_: X Y X\n", true), "in.dbc:1:10: duplicate node X in BU_; listed once (strict mode)");

  const int n = 20'000;
  std::ostringstream text, val, tx, rx;
  text << "BO_ 100 M: 64 X\n SG_ S M : 0|8@1+ (1,0) [0|0] \"\" X\n";
  for (int i = 0; i < n; ++i) text << " SG_ G" << i << " m" << i << " : 8|8@1+ (1,0) [0|0] \"\" X\n";
  val << "VAL_ 100 S";
  tx << "BO_TX_BU_ 100 :";
  rx << "BO_ 200 R: 8 X\n SG_ R : 0|8@1+ (1,0) [0|0] \"\"";
  for (int i = 0; i < n; ++i) {
    text << "CM_ SG_ 100 G" << i << " \"c" << i << "\";\n";
    text << "SG_MUL_VAL_ 100 G" << i << " S " << i << "-" << i + 1 << ";\n";
    val << " " << i << " \"v" << i << "\"";
    tx << (i ? "," : " ") << "T" << i;
    rx << (i ? "," : " ") << "R" << i;
  }
  db = parse_dbc_text(text.str() + val.str() + ";\n" + tx.str() + ";\n" + rx.str() + "\n", "in.dbc");
  EXPECT_TRUE(db.warnings.empty());
  ASSERT_EQ(db.messages.size(), 2u);
  const Message& m = db.messages[0];
  ASSERT_EQ(m.signals.size(), static_cast<std::size_t>(n) + 1);
  EXPECT_EQ(m.signals[n].comment, "c19999");
  EXPECT_EQ(m.signals[n].multiplexer_signal, "S");
  ASSERT_EQ(m.signals[n].mux_ranges.size(), 1u);
  EXPECT_EQ(m.signals[n].mux_ranges[0].high, static_cast<std::uint64_t>(n));
  EXPECT_EQ(m.signals[0].choices.size(), static_cast<std::size_t>(n));
  EXPECT_EQ(m.extra_senders.size(), static_cast<std::size_t>(n));
  EXPECT_EQ(m.extra_senders.back(), "T19999");
  EXPECT_EQ(db.messages[1].signals.at(0).receivers.size(), static_cast<std::size_t>(n));
  // Past the few signals searched in place, duplicates are still found.
  std::string dup = "BO_ 1 D: 8 X\n";
  for (int i = 0; i < 40; ++i) dup += " SG_ D" + std::to_string(i) + " : 0|8@1+ (1,0) [0|0] \"\" X\n";
  EXPECT_EQ(dbc_error_of(dup + " SG_ D3 : 0|8@1+ (1,0) [0|0] \"\" X\n", true),
            "in.dbc:42:2: duplicate signal D3 in message D; the later definition is ignored (strict mode)");
}

TEST(DbcErrors, UnsupportedStandardStatementsAreNamedNotFailed) {
  // SIG_GROUP_, EV_ and the like were read past with no word; they are now passed to
  // on_skipped with their place and keyword, in both modes, and are not warnings.
  const std::string text =
      "BO_ 12 M: 8 X\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" X\n"
      "SIG_GROUP_ 12 G 1 : A;\n"
      "EV_ V: 0 [0|1] \"\" 0 1 DUMMY_NODE_VECTOR0 X;\n";
  for (bool strict : {false, true}) {
    std::vector<std::string> seen;
    DbcParseOptions o;
    o.strict = strict;
    o.on_skipped = [&](const Diagnostic& d, std::string_view kw) { seen.push_back(d.str() + " [" + std::string(kw) + "]"); };
    Database db = parse_dbc_text(text, "in.dbc", o);
    EXPECT_TRUE(db.warnings.empty());
    ASSERT_EQ(seen.size(), 2u) << strict;
    EXPECT_EQ(seen[0], "in.dbc:3:1: SIG_GROUP_ statement skipped (not supported) [SIG_GROUP_]");
    EXPECT_EQ(seen[1], "in.dbc:4:1: EV_ statement skipped (not supported) [EV_]");
  }
}
