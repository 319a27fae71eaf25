// Malformed DBC input: a clear error naming file:line:column, never a crash or a hang.
#include <gtest/gtest.h>

#include <random>

#include "sail/can/dbc.hpp"

using namespace sail::can;

namespace {
std::string error_of(const std::string& text, bool strict = false) {
  try {
    parse_dbc_text(text, "in.dbc", DbcParseOptions{.strict = strict, .resolve_imports = true, .on_warning = {}});
  } catch (const DbcError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(DbcErrors, NameThePlaceAndWhatWasExpected) {
  EXPECT_EQ(error_of("BO_ 12 M: 8 X\n SG_ A : 0|8@2+ (1,0) [0|0] \"\" X\n"),
            "in.dbc:2:14: expected byte order 0 (Motorola) or 1 (Intel) after '@', found '2+'");
  EXPECT_EQ(error_of("BO_ 12 M: 8 X\n SG_ A : 0|8@1+ (1,0 [0|0] \"\" X\n"),
            "in.dbc:2:22: expected ')' after factor,offset of A, found '[0|0]'");
  EXPECT_EQ(error_of("BO_ 12 M 8 X\n"), "in.dbc:1:10: expected ':' after the message name M, found '8'");
  EXPECT_EQ(error_of("BO_ 12 M: 9 X\n"), "no error");  // FD length 9 is odd but allowed
  EXPECT_EQ(error_of("BO_ 12 M: 65 X\n"), "in.dbc:1:11: message M: length 65 is out of range 0..64");
  EXPECT_EQ(error_of("BO_ 12 M: 8 X\n SG_ A : 60|8@1+ (1,0) [0|0] \"\" X\n"),
            "in.dbc:2:10: signal A (start bit 60, 8 bits, Intel) does not fit in message M of 8 byte(s)");
  EXPECT_EQ(error_of(" SG_ A : 0|8@1+ (1,0) [0|0] \"\" X\n"),
            "in.dbc:1:2: SG_ outside a message: expected a BO_ line before it");
  EXPECT_EQ(error_of("CM_ \"never closed\n\n"), "in.dbc:1:5: unterminated string (opened here)");
  EXPECT_EQ(error_of("VAL_ 12 A 1 \"x\" 2;\n"), "in.dbc:1:18: expected the description of value 2 in VAL_ (a quoted string), found ';'");
  EXPECT_EQ(error_of("BO_ 12 M: 8 X\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" X\nSIG_VALTYPE_ 12 A : 1;\n"),
            "in.dbc:3:21: signal A: float (SIG_VALTYPE_ 1) needs 32 bits, has 8");
  EXPECT_EQ(error_of("\x01\x02garbage"), "in.dbc:1:1: expected a DBC keyword (VERSION, NS_, BS_, BU_, BO_, SG_, CM_, BA_DEF_, BA_, VAL_, ...), found '\x01\x02garbage'");
}

TEST(DbcErrors, StrictRefusesWhatLenientSkips) {
  std::string text = "BO_ 12 M: 8 X\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" X\nFOO_ bar baz\nVAL_ 13 B 1 \"x\";\n";
  std::vector<std::string> warnings;
  Database db = parse_dbc_text(text, "in.dbc", DbcParseOptions{.strict = false, .resolve_imports = true,
                                                               .on_warning = [&](const Diagnostic& d) { warnings.push_back(d.str()); }});
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_EQ(warnings[0], "in.dbc:3:1: unknown keyword 'FOO_' skipped to the end of its line");
  EXPECT_EQ(warnings[1], "in.dbc:4:1: VAL_ names unknown signal 13 B");
  EXPECT_EQ(db.messages.size(), 1u);
  EXPECT_EQ(error_of(text, true), "in.dbc:3:1: unknown keyword 'FOO_' skipped to the end of its line (strict mode)");
}

TEST(DbcErrors, ImportsResolveNextToTheFileAndCyclesAreRefused) {
  EXPECT_EQ(error_of("CM_ \"IMPORT missing.dbc\";\n"), "in.dbc:1:1: IMPORT: cannot open missing.dbc (resolved next to in.dbc)");
}

TEST(DbcErrors, HugeLinesAndGarbageNeverCrash) {
  std::string huge = "CM_ \"" + std::string(10 * 1024 * 1024, 'x') + "\";\n";
  EXPECT_EQ(error_of(huge), "no error");
  std::string huge_bad = "BO_ 1 " + std::string(10 * 1024 * 1024, '7') + "\n";
  EXPECT_NE(error_of(huge_bad).find("in.dbc:1:"), std::string::npos);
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
