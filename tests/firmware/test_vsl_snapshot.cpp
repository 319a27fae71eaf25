#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "sail/firmware/vsl_snapshot.hpp"

namespace sail::firmware {
namespace {

const char* kProject = R"({"generated_at": "2026-12-12T06:00:00Z", "window_s": 86400, "gantries": [
  {"id": 52, "direction": "w", "mile_marker": 58.96, "lat": 36.0491722, "lon": -86.6656115,
   "default_mph": 70, "posted_mph": 45, "triggered": true, "posted_at": "2026-12-12T05:59:00Z"},
  {"id": 41, "direction": "w", "mile_marker": 53.19, "lat": 36.1161374, "lon": -86.7252193,
   "default_mph": 70, "posted_mph": null, "triggered": false, "posted_at": null}]})";

TEST(FwVslSnapshot, ProjectFormat) {
  const VslParseResult r = parse_vsl_snapshot(kProject);
  ASSERT_TRUE(r.snapshot) << r.error;
  EXPECT_EQ(r.snapshot->format, VslFormat::project);
  EXPECT_EQ(r.snapshot->generated_at, "2026-12-12T06:00:00Z");
  ASSERT_EQ(r.snapshot->rows.size(), 2u);
  EXPECT_EQ(r.snapshot->rows[0].gantry_id, 41);  // sorted by id
  const VslRow* g52 = r.snapshot->find(52);
  ASSERT_NE(g52, nullptr);
  EXPECT_DOUBLE_EQ(g52->speed_mph, 45.0);
  EXPECT_EQ(g52->triggered, true);
  EXPECT_EQ(g52->direction, Direction::west);
  EXPECT_DOUBLE_EQ(r.snapshot->find(41)->speed_mph, 70.0);  // nothing posted: the default
  EXPECT_EQ(r.snapshot->find(42), nullptr);
  EXPECT_TRUE(r.snapshot->rejected.empty());
}

TEST(FwVslSnapshot, OriginalRowFormat) {
  // The original feed: the gantry id at index 2, the posted mph at index 9.
  const VslParseResult r = parse_vsl_snapshot(
      R"([[1, "I-24", 52, "w", 58.9, 36.04, -86.66, "x", 70, 45, "t"],
          [2, "I-24", "53", "w", 59.4, 36.04, -86.65, "x", 70, "50"]])");
  ASSERT_TRUE(r.snapshot) << r.error;
  EXPECT_EQ(r.snapshot->format, VslFormat::rows);
  ASSERT_EQ(r.snapshot->rows.size(), 2u);
  EXPECT_DOUBLE_EQ(r.snapshot->find(52)->speed_mph, 45.0);
  EXPECT_DOUBLE_EQ(r.snapshot->find(53)->speed_mph, 50.0);
}

TEST(FwVslSnapshot, AbsurdSpeedsAreRejectedRowsWithReasons) {
  const VslParseResult r = parse_vsl_snapshot(
      R"({"gantries": [{"id": 52, "posted_mph": 0, "default_mph": 70}, {"id": 53, "posted_mph": 200, "default_mph": 70},
                       {"id": 54, "posted_mph": 55, "default_mph": 70}]})");
  ASSERT_TRUE(r.snapshot) << r.error;
  ASSERT_EQ(r.snapshot->rows.size(), 1u);
  EXPECT_EQ(r.snapshot->rows[0].gantry_id, 54);
  ASSERT_EQ(r.snapshot->rejected.size(), 2u);
  EXPECT_EQ(r.snapshot->rejected[0].reason, "gantries[0] (id 52): posted_mph 0 outside 10..85 mph");
  EXPECT_EQ(r.snapshot->rejected[1].reason, "gantries[1] (id 53): posted_mph 200 outside 10..85 mph");
  EXPECT_EQ(r.snapshot->rejection(53)->gantry_id, 53);
  const VslParseResult rows = parse_vsl_snapshot(R"([[0, 0, 52, 0, 0, 0, 0, 0, 0, 200]])");
  ASSERT_TRUE(rows.snapshot);
  EXPECT_EQ(rows.snapshot->rejected.at(0).reason, "row 0 (id 52): mph 200 outside 10..85 mph");
}

TEST(FwVslSnapshot, MissingAndMistypedFields) {
  const VslParseResult r = parse_vsl_snapshot(
      R"({"gantries": [{"posted_mph": 50}, {"id": 52}, {"id": "x", "posted_mph": 50}, {"id": 53, "posted_mph": "fast"},
                       {"id": 54, "posted_mph": null}, {"id": 55, "posted_mph": 50, "direction": "n"}, 7,
                       {"id": 56, "posted_mph": 50, "triggered": "yes"}, {"id": 57, "posted_mph": 50},
                       {"id": 57, "posted_mph": 60}]})");
  ASSERT_TRUE(r.snapshot) << r.error;
  ASSERT_EQ(r.snapshot->rows.size(), 1u);
  EXPECT_DOUBLE_EQ(r.snapshot->find(57)->speed_mph, 50.0);
  std::vector<std::string> reasons;
  for (const auto& x : r.snapshot->rejected) reasons.push_back(x.reason);
  EXPECT_EQ(reasons, (std::vector<std::string>{
                         "gantries[0]: missing field \"id\"",
                         "gantries[1] (id 52): missing field \"posted_mph\"",
                         "gantries[2]: id: expected a positive integer, got \"x\"",
                         "gantries[3] (id 53): posted_mph: expected a number, got \"fast\"",
                         "gantries[4] (id 54): posted_mph is null and default_mph is missing",
                         "gantries[5] (id 55): direction: expected \"w\" or \"e\", got \"n\"",
                         "gantries[6]: expected an object, got 7",
                         "gantries[7] (id 56): triggered: expected true or false, got \"yes\"",
                         "gantries[9] (id 57): gantry listed twice (the first row is used)",
                     }));
  const VslParseResult rows = parse_vsl_snapshot(R"([[1, 2, 52], [1, 2, null, 4, 5, 6, 7, 8, 9, 50], "x"])");
  ASSERT_TRUE(rows.snapshot);
  ASSERT_EQ(rows.snapshot->rejected.size(), 3u);
  EXPECT_EQ(rows.snapshot->rejected[0].reason, "row 0: expected at least 10 elements (id at 2, mph at 9), got 3");
  EXPECT_EQ(rows.snapshot->rejected[1].reason, "row 1: element 2 (gantry id): expected a positive integer, got null");
  EXPECT_EQ(rows.snapshot->rejected[2].reason, "row 2: expected an array, got \"x\"");
}

TEST(FwVslSnapshot, WholeDocumentErrors) {
  const std::string full = kProject;
  EXPECT_EQ(parse_vsl_snapshot(full.substr(0, 120)).error,
            "truncated JSON: the body ends after 120 bytes inside a value");
  EXPECT_FALSE(parse_vsl_snapshot(full.substr(0, 120)).snapshot);
  EXPECT_EQ(parse_vsl_snapshot("").error, "empty body");
  EXPECT_EQ(parse_vsl_snapshot("<html>500</html>").error.rfind("malformed JSON at byte 1: ", 0), 0u)
      << parse_vsl_snapshot("<html>500</html>").error;
  EXPECT_EQ(parse_vsl_snapshot(R"({"generated_at": "x"})").error, "snapshot: missing field \"gantries\"");
  EXPECT_EQ(parse_vsl_snapshot(R"({"gantries": {}})").error, "snapshot: \"gantries\": expected an array, got {}");
  EXPECT_EQ(parse_vsl_snapshot(R"({"gantries": [], "generated_at": 5})").error,
            "snapshot: \"generated_at\": expected an ISO-8601 string, got 5");
  EXPECT_EQ(parse_vsl_snapshot("42").error, "expected an object with \"gantries\" or an array of rows, got 42");
  // A number beyond double range is the library's out_of_range, not a parse error: it
  // must come back as a rejected body, not escape as an exception.
  const VslParseResult huge = parse_vsl_snapshot(R"({"gantries": [{"id": 41, "posted_mph": 1e999}]})");
  EXPECT_FALSE(huge.snapshot);
  EXPECT_EQ(huge.error, "malformed JSON: [json.exception.out_of_range.406] number overflow parsing '1e999'");
}

TEST(FwVslSnapshot, LimitsAreConfigurable) {
  VslParseLimits lim;
  lim.min_mph = 30;
  lim.max_mph = 70;
  const VslParseResult r = parse_vsl_snapshot(R"({"gantries": [{"id": 52, "posted_mph": 25}]})", lim);
  ASSERT_TRUE(r.snapshot);
  EXPECT_EQ(r.snapshot->rejected.at(0).reason, "gantries[0] (id 52): posted_mph 25 outside 30..70 mph");
}

// The parser reads the usual snapshot without building a JSON document and hands anything
// unusual to the document path: both must give the same rows. Each body below holds one
// thing the fast reading does not take (an escape, an exponent, a repeated field, a row to
// reject, nesting in ignored fields); the values read must still be the document's.
TEST(FwVslSnapshot, UnusualButValidBodiesReadTheSame) {
  auto one = [](const std::string& body) {
    const VslParseResult r = parse_vsl_snapshot(body);
    EXPECT_TRUE(r.snapshot) << body << ": " << r.error;
    return r;
  };
  // Escapes in strings: the document unescapes them.
  EXPECT_EQ(one(R"({"generated_at": "2026\u002d12-12", "gantries": []})").snapshot->generated_at, "2026-12-12");
  // An exponent, a fraction, a negative zero default and a repeated field (the last wins).
  const VslParseResult e = one(
      R"({"gantries": [{"id": 52, "posted_mph": 5.5e1}, {"id": 53, "posted_mph": 52.25, "default_mph": -0},
                       {"id": 54, "posted_mph": 40, "posted_mph": 60}]})");
  ASSERT_EQ(e.snapshot->rows.size(), 3u);
  EXPECT_EQ(e.snapshot->find(52)->speed_mph, 55.0);
  EXPECT_EQ(e.snapshot->find(53)->speed_mph, 52.25);
  ASSERT_TRUE(e.snapshot->find(53)->default_mph);
  EXPECT_EQ(*e.snapshot->find(53)->default_mph, 0.0);
  EXPECT_FALSE(std::signbit(*e.snapshot->find(53)->default_mph));
  EXPECT_EQ(e.snapshot->find(54)->speed_mph, 60.0);
  // Ignored fields of any shape, white space of every kind, an empty object and array.
  const VslParseResult n = one(
      "{\"extra\": {\"a\": [1, 2.5, true, false, null, \"x\", {}, []]},\r\n\t\"gantries\": [ {\"id\": 7, "
      "\"posted_at\": null, \"mile_marker\": -53.19, \"triggered\": null, \"direction\": \"e\", "
      "\"default_mph\": 65, \"posted_mph\": null} ] , \"window_s\": 0}\n");
  ASSERT_EQ(n.snapshot->rows.size(), 1u);
  EXPECT_EQ(n.snapshot->rows[0].gantry_id, 7);
  EXPECT_EQ(n.snapshot->rows[0].speed_mph, 65.0);
  EXPECT_EQ(n.snapshot->rows[0].direction, Direction::east);
  EXPECT_FALSE(n.snapshot->rows[0].triggered);
  EXPECT_TRUE(n.snapshot->rejected.empty());
  // A row to reject next to good ones: the good ones are kept, sorted, the bad one says why.
  const VslParseResult j = one(R"({"gantries": [{"id": 9, "posted_mph": 50}, {"id": 8, "posted_mph": 45},
                                                {"id": 9, "posted_mph": 60}]})");
  ASSERT_EQ(j.snapshot->rows.size(), 2u);
  EXPECT_EQ(j.snapshot->rows[0].gantry_id, 8);
  EXPECT_EQ(j.snapshot->find(9)->speed_mph, 50.0);
  ASSERT_EQ(j.snapshot->rejected.size(), 1u);
  EXPECT_EQ(j.snapshot->rejected[0].reason, "gantries[2] (id 9): gantry listed twice (the first row is used)");
}

TEST(FwVslSnapshot, MalformedAfterAGoodStartIsStillMalformed) {
  // The fast reading gives up part way; the error is the document parser's.
  const std::string good = R"({"gantries": [{"id": 52, "posted_mph": 45}]})";
  EXPECT_TRUE(parse_vsl_snapshot(good).snapshot);
  EXPECT_EQ(parse_vsl_snapshot(good + " x ").error.rfind("malformed JSON at byte 46: ", 0), 0u)
      << parse_vsl_snapshot(good + " x ").error;
  EXPECT_EQ(parse_vsl_snapshot(R"({"gantries": [{"id": 52, "posted_mph": 045}]})").error.rfind("malformed JSON", 0), 0u)
      << parse_vsl_snapshot(R"({"gantries": [{"id": 52, "posted_mph": 045}]})").error;
  EXPECT_EQ(parse_vsl_snapshot(good.substr(0, 30)).error, "truncated JSON: the body ends after 30 bytes inside a value");
}

TEST(FwVslSnapshot, NestingPastWhatASnapshotHasIsRefusedBeforeTheDocumentIsBuilt) {
  // A body from the network nested 100,000 deep: refused with its place, not followed.
  // (append, not operator+: GCC 12 warns falsely of array bounds on the latter here.)
  std::string deep = "{\"gantries\": ";
  deep.append(100000, '[').append(100000, ']').append("}");
  EXPECT_EQ(parse_vsl_snapshot(deep).error, "malformed JSON at byte 269: nested deeper than 256 levels");
  std::string fine = "{\"gantries\": [], \"x\": ";
  fine.append(200, '[').append(200, ']').append("}");
  EXPECT_TRUE(parse_vsl_snapshot(fine).snapshot) << parse_vsl_snapshot(fine).error;
}

}  // namespace
}  // namespace sail::firmware
