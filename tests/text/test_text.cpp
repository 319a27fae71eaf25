// sail_text: the JSON string escaper must give what a JSON parser reads back as the same
// bytes, for every byte value; trimmed_fixed gives the short figures messages and tables use.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "sail/text/json.hpp"
#include "sail/text/number.hpp"

namespace sail::text {
namespace {

std::string as_json_string(std::string_view s) {
  std::string out;
  append_json_string(out, s);
  return out;
}

TEST(TextJson, EscapesQuotesBackslashesAndControlCharacters) {
  EXPECT_EQ(as_json_string(""), R"("")");
  EXPECT_EQ(as_json_string("ACC_CONTROL"), R"("ACC_CONTROL")");
  EXPECT_EQ(as_json_string("a\"b\\c"), R"("a\"b\\c")");
  EXPECT_EQ(as_json_string(std::string("\n\t\x01\x1f", 4)), R"("\u000a\u0009\u0001\u001f")");
  EXPECT_EQ(as_json_string(std::string("x\0y", 3)), R"("x\u0000y")");
  // UTF-8 and DEL stand as they are.
  EXPECT_EQ(as_json_string("km/h \xc2\xb0 \x7f"), "\"km/h \xc2\xb0 \x7f\"");
}

TEST(TextJson, AppendsToWhatIsThere) {
  std::string out = "{\"name\":";
  append_json_string(out, "SPEED");
  EXPECT_EQ(out, R"({"name":"SPEED")");
}

TEST(TextJson, EveryByteStringRoundTripsThroughAJsonParser) {
  // Random strings of ASCII and control bytes (the parser refuses invalid UTF-8, which the
  // escaper copies as it is by design), mixed lengths, 2,000 seeds.
  for (unsigned seed = 0; seed < 2000; ++seed) {
    std::mt19937 rng(seed);
    std::string s(rng() % 40, '\0');
    for (auto& c : s) c = static_cast<char>(rng() % 0x80);
    const auto back = nlohmann::json::parse(as_json_string(s)).get<std::string>();
    ASSERT_EQ(back, s) << "seed " << seed;
  }
}

TEST(TextNumber, TrimsTrailingZerosAndTheBarePoint) {
  EXPECT_EQ(trimmed_fixed(12.5, 3), "12.5");
  EXPECT_EQ(trimmed_fixed(3.0, 2), "3");
  EXPECT_EQ(trimmed_fixed(4.3471, 3), "4.347");
  EXPECT_EQ(trimmed_fixed(100.0, 0), "100");  // no point: the zeros of the integer stay
  EXPECT_EQ(trimmed_fixed(0.0004, 3), "0");
  EXPECT_EQ(trimmed_fixed(-0.0004, 3), "0");  // never "-0"
  EXPECT_EQ(trimmed_fixed(-2.25, 1), "-2.2");  // printf's rounding (to even here)
  EXPECT_EQ(trimmed_fixed(std::numeric_limits<double>::infinity(), 2), "inf");
  EXPECT_EQ(trimmed_fixed(-std::numeric_limits<double>::infinity(), 2), "-inf");
}

}  // namespace
}  // namespace sail::text
