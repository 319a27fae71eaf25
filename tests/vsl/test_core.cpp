// The VSL feed's pure core: snapshot join and window, JSON shapes, subsets, validation,
// parsers. No I/O beyond reading the project's corridor table and scenarios.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "test_support.hpp"
#include "sail/vsl/snapshot.hpp"
#include "vsl_test_util.hpp"

namespace sail::vsl {
namespace {

using nlohmann::json;
using test::kS;
using test::kT0;

std::vector<Gantry> three_gantries() {
  return {{41, 'w', 53.19, 36.1161374, -86.7252193, 70},
          {42, 'w', 53.72, 36.1092218, -86.7214117, 70},
          {1, 'e', 53.17, 36.1164151, -86.7253281, 70}};
}

TEST(VslCoreTime, FormatsAndParsesIso8601Exactly) {
  EXPECT_EQ(format_iso8601(kT0), "2026-12-12T09:00:00Z");
  EXPECT_EQ(format_iso8601(kT0 + 250'000'000), "2026-12-12T09:00:00.250Z");
  EXPECT_EQ(format_iso8601(kT0 + 1'000), "2026-12-12T09:00:00.000001Z");
  EXPECT_EQ(format_iso8601(kT0 + 7), "2026-12-12T09:00:00.000000007Z");
  EXPECT_EQ(format_iso8601(0), "1970-01-01T00:00:00Z");
  EXPECT_EQ(format_iso8601(-1 * kS), "1969-12-31T23:59:59Z");
  EXPECT_EQ(format_iso8601(951782400 * kS), "2000-02-29T00:00:00Z");
  EXPECT_EQ(parse_iso8601("2026-12-12T09:00:00Z"), kT0);
  EXPECT_EQ(parse_iso8601("2026-12-12T09:00:00.25+00:00"), kT0 + 250'000'000);
  EXPECT_EQ(parse_iso8601("2000-02-29T00:00:00Z"), 951782400 * kS);
  for (std::int64_t t : {kT0, kT0 + 1, kT0 + 123'456'789, std::int64_t{0}, 4102444799 * kS})
    EXPECT_EQ(parse_iso8601(format_iso8601(t)), t);
}

TEST(VslCoreTime, RefusesBadTimesWithTheExpectedForm) {
  for (const char* bad : {"2026-12-12 09:00:00Z", "2026-12-12T09:00:00", "2026-13-12T09:00:00Z", "2026-02-29T00:00:00Z",
                          "2026-12-12T09:00:00.Z", "2026-12-12T09:00:00+01:00", ""}) {
    try {
      parse_iso8601(bad);
      FAIL() << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()),
                std::string("bad time \"") + bad + "\" (expected ISO-8601 UTC like 2026-12-12T09:00:00Z)");
    }
  }
}

TEST(VslCoreSnapshot, JoinsEachGantryWithItsLatestPostingInTheWindow) {
  PostingIndex idx;
  idx.add(41, 50, kT0 - 100 * kS, 1);
  idx.add(41, 45, kT0 - 10 * kS, 2);   // latest for 41
  idx.add(41, 30, kT0 + 10 * kS, 3);   // in the future: not visible yet
  idx.add(42, 70, kT0 - 5 * kS, 4);    // posted at the default: not triggered
  Snapshot s = build_snapshot(three_gantries(), idx, kT0);
  EXPECT_EQ(s.generated_at_ns, kT0);
  EXPECT_EQ(s.window_ns, 86400 * kS);
  ASSERT_EQ(s.gantries.size(), 3u);
  EXPECT_EQ(s.gantries[0].gantry.id, 41);
  EXPECT_EQ(s.gantries[0].posted_mph, 45);
  EXPECT_TRUE(s.gantries[0].triggered);
  EXPECT_EQ(s.gantries[0].posted_at_ns, kT0 - 10 * kS);
  EXPECT_EQ(s.gantries[1].posted_mph, 70);
  EXPECT_FALSE(s.gantries[1].triggered);
  EXPECT_EQ(s.gantries[1].posted_at_ns, kT0 - 5 * kS);
  EXPECT_EQ(s.gantries[2].posted_mph, 70);
  EXPECT_FALSE(s.gantries[2].triggered);
  EXPECT_EQ(s.gantries[2].posted_at_ns, std::nullopt);
  // Once now passes the future posting, it wins.
  EXPECT_EQ(build_snapshot(three_gantries(), idx, kT0 + 10 * kS).gantries[0].posted_mph, 30);
}

TEST(VslCoreSnapshot, PostingsOlderThanTheWindowFallBackToTheDefault) {
  PostingIndex idx;
  idx.add(41, 40, kT0, 1);
  const std::int64_t window = 86400 * kS;
  EXPECT_EQ(build_snapshot(three_gantries(), idx, kT0 + window - 1, window).gantries[0].posted_mph, 40);
  // Exactly one window old: expired.
  auto expired = build_snapshot(three_gantries(), idx, kT0 + window, window).gantries[0];
  EXPECT_EQ(expired.posted_mph, 70);
  EXPECT_FALSE(expired.triggered);
  EXPECT_EQ(expired.posted_at_ns, std::nullopt);
  // An older posting never resurfaces when the newer one expires.
  idx.add(41, 55, kT0 - 10 * kS, 2);
  EXPECT_EQ(build_snapshot(three_gantries(), idx, kT0 + window, window).gantries[0].posted_mph, 70);
  // A small window, as the tests of the server use.
  EXPECT_EQ(build_snapshot(three_gantries(), idx, kT0 + 2 * kS, 1 * kS).gantries[0].posted_mph, 70);
}

TEST(VslCoreSnapshot, TiesInTimeGoToTheLaterPostingWhateverTheInsertionOrder) {
  PostingIndex idx;
  idx.add(41, 35, kT0, 9);
  idx.add(41, 60, kT0, 3);
  idx.add(41, 50, kT0 - kS, 12);
  EXPECT_EQ(idx.size(), 3u);
  auto hit = idx.latest(41, kT0, kDefaultWindowNs);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->mph, 35);
  EXPECT_EQ(hit->id, 9);
  EXPECT_EQ(idx.latest(99, kT0, kDefaultWindowNs), std::nullopt);
  // The bulk build agrees, whatever the order.
  PostingIndex bulk({{12, 41, 50, kT0 - kS, "", ""}, {3, 41, 60, kT0, "", ""}, {9, 41, 35, kT0, "", ""}});
  EXPECT_EQ(bulk.size(), 3u);
  EXPECT_EQ(bulk.latest(41, kT0, kDefaultWindowNs)->id, 9);
  EXPECT_EQ(bulk.latest(41, kT0 - 1, kDefaultWindowNs)->id, 12);
}

TEST(VslCoreJson, SnapshotJsonHasTheDocumentedShapeExactly) {
  PostingIndex idx;
  idx.add(41, 45, kT0 - 30 * kS, 1);
  std::vector<Gantry> g = three_gantries();
  g.resize(2);
  Snapshot s = build_snapshot(g, idx, kT0);
  EXPECT_EQ(to_json(s),
            "{\"generated_at\": \"2026-12-12T09:00:00Z\", \"window_s\": 86400, \"gantries\": [\n"
            "  {\"id\": 41, \"direction\": \"w\", \"mile_marker\": 53.19, \"lat\": 36.1161374, \"lon\": -86.7252193, "
            "\"default_mph\": 70, \"posted_mph\": 45, \"triggered\": true, \"posted_at\": \"2026-12-12T08:59:30Z\"},\n"
            "  {\"id\": 42, \"direction\": \"w\", \"mile_marker\": 53.72, \"lat\": 36.1092218, \"lon\": -86.7214117, "
            "\"default_mph\": 70, \"posted_mph\": 70, \"triggered\": false, \"posted_at\": null}\n"
            "]}\n");
  EXPECT_EQ(to_json(Snapshot{kT0, 60 * kS, {}}), "{\"generated_at\": \"2026-12-12T09:00:00Z\", \"window_s\": 60, \"gantries\": []}\n");
  EXPECT_EQ(to_json(Snapshot{kT0, 1500 * 1'000'000, {}}),
            "{\"generated_at\": \"2026-12-12T09:00:00Z\", \"window_s\": 1.5, \"gantries\": []}\n");
}

TEST(VslCoreJson, RowsPutTheGantryIdAtIndex2AndTheMphAtIndex9) {
  PostingIndex idx;
  idx.add(42, 55, kT0 - kS, 1);
  Snapshot s = build_snapshot(three_gantries(), idx, kT0);
  std::string rows = to_rows_json(s);
  EXPECT_EQ(rows,
            "[\n"
            "[\"I-24\", \"w\", 41, 53.19, 36.1161374, -86.7252193, 70, false, null, 70],\n"
            "[\"I-24\", \"w\", 42, 53.72, 36.1092218, -86.7214117, 70, true, \"2026-12-12T08:59:59Z\", 55],\n"
            "[\"I-24\", \"e\", 1, 53.17, 36.1164151, -86.7253281, 70, false, null, 70]\n"
            "]\n");
  // The original client's lookup: {row[2]: row[9] for row in rows}.
  json j = json::parse(rows);
  std::map<int, int> speed;
  for (const auto& row : j) speed[row[kRowGantryIndex].get<int>()] = row[kRowMphIndex].get<int>();
  EXPECT_EQ(speed, (std::map<int, int>{{1, 70}, {41, 70}, {42, 55}}));
  EXPECT_EQ(to_rows_json(Snapshot{}), "[]\n");
}

TEST(VslCoreJson, SnapshotOfTheRealCorridorParsesBackAndIsAbout15kB) {
  auto gantries = parse_corridor_json(test::slurp(test::source("corridor/data/i24_corridor.json")));
  ASSERT_EQ(gantries.size(), 67u);
  PostingIndex idx;
  for (const auto& g : gantries) idx.add(g.id, 45, kT0 - kS, g.id);
  std::string text = to_json(build_snapshot(gantries, idx, kT0));
  EXPECT_GT(text.size(), 12'000u);
  EXPECT_LT(text.size(), 18'000u);
  json j = json::parse(text);
  ASSERT_EQ(j["gantries"].size(), 67u);
  for (std::size_t i = 0; i < gantries.size(); ++i) {
    const auto& row = j["gantries"][i];
    EXPECT_EQ(row["id"], gantries[i].id);
    EXPECT_EQ(row["lat"].get<double>(), gantries[i].lat);
    EXPECT_EQ(row["mile_marker"].get<double>(), gantries[i].mile_marker);
    EXPECT_EQ(row["posted_at"], "2026-12-12T08:59:59Z");
  }
}

TEST(VslCoreCorridor, ReadsTheProjectsCorridorTable) {
  auto g = parse_corridor_json(test::slurp(test::source("corridor/data/i24_corridor.json")), 65);
  ASSERT_EQ(g.size(), 67u);
  EXPECT_EQ(g[0], (Gantry{41, 'w', 53.19, 36.1161374, -86.7252193, 65}));
  int east = 0;
  for (const auto& x : g) east += x.direction == 'e';
  EXPECT_EQ(east, 33);  // ids 1-33 eastbound, 41-74 westbound
}

TEST(VslCoreCorridor, ErrorsNameTheOrigin) {
  try {
    parse_corridor_json(R"({"format": "other/1"})", kDefaultMph, "c.json");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "c.json: corridor: format: expected \"sail.i24_corridor/1\", got \"other/1\"");
  }
}

TEST(VslCoreSubset, FiltersByDirectionAndInclusiveMileMarkerRange) {
  Snapshot s = build_snapshot(three_gantries(), PostingIndex{}, kT0);
  auto ids = [](const Snapshot& x) {
    std::vector<int> v;
    for (const auto& g : x.gantries) v.push_back(g.gantry.id);
    return v;
  };
  EXPECT_EQ(ids(filter_snapshot(s, parse_subset_filter({{"direction", "w"}}))), (std::vector<int>{41, 42}));
  EXPECT_EQ(ids(filter_snapshot(s, parse_subset_filter({{"direction", "e"}}))), (std::vector<int>{1}));
  EXPECT_EQ(ids(filter_snapshot(s, parse_subset_filter({{"mm_min", "53.19"}, {"mm_max", "53.5"}}))), (std::vector<int>{41}));
  EXPECT_EQ(ids(filter_snapshot(s, parse_subset_filter({{"direction", "w"}, {"mm_min", "53.5"}}))), (std::vector<int>{42}));
  EXPECT_EQ(ids(filter_snapshot(s, parse_subset_filter({{"mm_max", "53.17"}}))), (std::vector<int>{1}));
  EXPECT_EQ(ids(filter_snapshot(s, parse_subset_filter({}))), (std::vector<int>{41, 42, 1}));
  EXPECT_EQ(filter_snapshot(s, SubsetFilter{}).generated_at_ns, kT0);
}

TEST(VslCoreSubset, RefusesBadParametersWithExactMessages) {
  auto err = [](std::vector<std::pair<std::string, std::string>> p) {
    try {
      parse_subset_filter(p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(err({{"direction", "x"}}), "direction must be \"e\" or \"w\", got \"x\"");
  EXPECT_EQ(err({{"mm_min", "abc"}}), "mm_min must be a number, got \"abc\"");
  EXPECT_EQ(err({{"mm_max", ""}}), "mm_max must be a number, got \"\"");
  EXPECT_EQ(err({{"mm_min", "60"}, {"mm_max", "55"}}), "mm_min 60 is above mm_max 55");
  EXPECT_EQ(err({{"foo", "1"}}), "unknown query parameter \"foo\" (known: direction, mm_min, mm_max)");
}

TEST(VslCoreValidation, KnownGantryAnd30To70In5MphSteps) {
  GantryTable t(three_gantries());
  EXPECT_EQ(validate_posting({41, 45, "", ""}, t), "");
  EXPECT_EQ(validate_posting({41, 30, "", ""}, t), "");
  EXPECT_EQ(validate_posting({41, 70, "", ""}, t), "");
  EXPECT_EQ(validate_posting({99, 45, "", ""}, t), "unknown gantry 99");
  EXPECT_EQ(validate_posting({41, 42, "", ""}, t), "mph must be 30..70 in steps of 5, got 42");
  EXPECT_EQ(validate_posting({41, 25, "", ""}, t), "mph must be 30..70 in steps of 5, got 25");
  EXPECT_EQ(validate_posting({41, 75, "", ""}, t), "mph must be 30..70 in steps of 5, got 75");
  PostingRules metric{20, 80, 10};
  EXPECT_EQ(validate_posting({41, 80, "", ""}, t, metric), "");
  EXPECT_EQ(validate_posting({41, 45, "", ""}, t, metric), "mph must be 20..80 in steps of 10, got 45");
}

TEST(VslCoreBody, ParsesOneOrAListOfPostings) {
  auto one = parse_postings_json(R"({"gantry": 41, "mph": 45, "operator": "tmc-1"})");
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].gantry, 41);
  EXPECT_EQ(one[0].mph, 45);
  EXPECT_EQ(one[0].source, "http");
  EXPECT_EQ(one[0].operator_name, "tmc-1");
  auto list = parse_postings_json(R"([{"gantry": 41, "mph": 45}, {"gantry": 42, "mph": 50, "source": "replay"}])");
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[1].source, "replay");
}

namespace {
// What parse_postings_json refuses `body` with.
std::string body_error(const std::string& body) {
  return sail::test::error_of([&] { parse_postings_json(body); });
}
}  // namespace

TEST(VslCoreBody, RefusesBadBodiesWithExactMessages) {
  const auto err = body_error;
  EXPECT_EQ(err("{\"gantry\": 41,"), "body is not valid JSON (at byte 15)");
  EXPECT_EQ(err(""), "body is not valid JSON (at byte 1)");
  EXPECT_EQ(err("42"), "expected a posting object or a list of them, got 42");
  EXPECT_EQ(err("[]"), "no postings in the body");
  EXPECT_EQ(err(R"({"mph": 45})"), "posting 1: missing \"gantry\" (a gantry id)");
  EXPECT_EQ(err(R"([{"gantry": 41, "mph": 45}, {"gantry": 41}])"), "posting 2: missing \"mph\" (the speed to show)");
  EXPECT_EQ(err(R"({"gantry": 41, "mph": 45.5})"), "posting 1: \"mph\" must be a whole number, got 45.5");
  EXPECT_EQ(err(R"({"gantry": "41", "mph": 45})"), "posting 1: \"gantry\" must be a whole number, got the string \"41\"");
  EXPECT_EQ(err(R"({"gantry": 41, "mph": 45, "speed": 1})"),
            "posting 1: unknown key \"speed\" (known: gantry, mph, source, operator)");
  EXPECT_EQ(err(R"({"gantry": 41, "mph": 45, "operator": 7})"), "posting 1: \"operator\" must be a string, got 7");
  EXPECT_EQ(err(R"([{"gantry": 41, "mph": 45}, 3])"), "posting 2: expected an object, got 3");
  EXPECT_EQ(err(R"({"gantry": 41, "mph": 45, "source": ")" + std::string(101, 'x') + "\"}"),
            "posting 1: \"source\" is longer than 100 characters");
}

TEST(VslCoreBody, NumbersOutOfRangeNameTheirPostingAndField) {
  const auto err = body_error;
  // Beyond a double: the JSON library refuses these while parsing.
  EXPECT_EQ(err(R"({"gantry": 41, "mph": 1e400})"), "posting 1: \"mph\": number 1e400 is out of range");
  EXPECT_EQ(err(R"({"gantry": 41, "mph": -1e400})"), "posting 1: \"mph\": number -1e400 is out of range");
  EXPECT_EQ(err(R"([{"gantry": 41, "mph": 45}, {"gantry": 1e400, "mph": 45}])"), "posting 2: \"gantry\": number 1e400 is out of range");
  EXPECT_EQ(err(R"({"gantry": 41, "mph": 45, "operator": [1e309]})"), "posting 1: \"operator\": number 1e309 is out of range");
  EXPECT_EQ(err(R"([{"gantry": 41, "mph": 45}, 1e400])"), "posting 2: number 1e400 is out of range");
  EXPECT_EQ(err("1e400"), "body: number 1e400 is out of range");
  // Doubles, and integers too big for 64 bits (read as doubles).
  EXPECT_EQ(err(R"({"gantry": 41, "mph": 1e30})"), "posting 1: \"mph\" must be a whole number, got 1e+30");
  EXPECT_EQ(err(R"({"gantry": 41, "mph": 99999999999999999999})"), "posting 1: \"mph\" must be a whole number, got 1e+20");
  // Whole numbers beyond an int.
  EXPECT_EQ(err(R"({"gantry": 18446744073709551615, "mph": 45})"), "posting 1: \"gantry\" is out of range, got 18446744073709551615");
  EXPECT_EQ(err(R"({"gantry": 41, "mph": -9223372036854775808})"), "posting 1: \"mph\" is out of range, got -9223372036854775808");
  EXPECT_EQ(err(R"({"gantry": 41, "mph": 4294967341})"), "posting 1: \"mph\" is out of range, got 4294967341");
}

TEST(VslCoreBody, RefusesNestingDeeperThan256Levels) {
  const auto err = body_error;
  EXPECT_EQ(err(std::string(256, '[') + std::string(256, ']')), "posting 1: expected an object, got a list");
  EXPECT_EQ(err(std::string(257, '[') + std::string(257, ']')), "body nested deeper than 256 levels");
  EXPECT_EQ(err(std::string(100000, '[')), "body nested deeper than 256 levels");
  std::string objects;
  for (int i = 0; i < 100000; ++i) objects += "{\"a\": ";
  EXPECT_EQ(err(objects), "body nested deeper than 256 levels");
}

TEST(VslCorePostingLog, AppendsAllOrNoneAndSnapshotsOnTheSimulatedClock) {
  PostingLog log(three_gantries());
  auto added = log.append({{41, 45, "bench", "ops"}, {42, 50, "bench", "ops"}}, 10 * kS);
  ASSERT_EQ(added.size(), 2u);
  EXPECT_EQ(added[0], (Posting{1, 41, 45, 10 * kS, "bench", "ops"}));
  EXPECT_EQ(added[1].id, 2);
  try {
    log.append({{41, 55, "", ""}, {42, 43, "", ""}}, 20 * kS);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "posting 2: mph must be 30..70 in steps of 5, got 43");
  }
  EXPECT_EQ(log.postings().size(), 2u);  // nothing of the refused batch
  try {
    log.append(PostingRequest{7, 55, "", ""}, 20 * kS);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "unknown gantry 7");
  }
  EXPECT_EQ(log.append(PostingRequest{41, 35, "bench", ""}, 30 * kS).id, 3);
  Snapshot before = log.snapshot(29 * kS, 60 * kS);
  EXPECT_EQ(before.gantries[0].posted_mph, 45);
  Snapshot after = log.snapshot(30 * kS, 60 * kS);
  EXPECT_EQ(after.gantries[0].posted_mph, 35);
  EXPECT_EQ(after.gantries[1].posted_mph, 50);
  EXPECT_EQ(log.snapshot(70 * kS, 60 * kS).gantries[1].posted_mph, 70);  // 60 s window passed
  EXPECT_EQ(to_json(after).substr(0, 57), "{\"generated_at\": \"1970-01-01T00:00:30Z\", \"window_s\": 60, ");
}

TEST(VslCoreSchedule, ReadsAScenariosScheduleSortedByTime) {
  auto s = parse_schedule_json(test::slurp(test::source("vehicle_model/scenarios/step_down.json")));
  ASSERT_FALSE(s.empty());
  EXPECT_EQ(s[0], (ScheduledPosting{60, 71, 65}));
  for (std::size_t i = 1; i < s.size(); ++i) EXPECT_LE(s[i - 1].t_s, s[i].t_s);
  EXPECT_EQ(parse_schedule_json(R"([{"t_s": 5, "gantry": 1, "mph": 40}, {"t_s": 1.5, "gantry": 2, "mph": 45}])"),
            (std::vector<ScheduledPosting>{{1.5, 2, 45}, {5, 1, 40}}));
  EXPECT_EQ(parse_schedule_json(R"({"mode": "schedule", "schedule": [{"t_s": 0, "gantry": 3, "mph": 50}]})"),
            (std::vector<ScheduledPosting>{{0, 3, 50}}));
  try {
    parse_schedule_json(test::slurp(test::source("vehicle_model/scenarios/i24_morning.json")));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "vsl: mode is \"rule\", not \"schedule\": nothing to replay");
  }
  try {
    parse_schedule_json(R"([{"t_s": 5, "mph": 40}])");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "schedule[0]: missing \"gantry\"");
  }
  try {
    parse_schedule_json(R"([{"t_s": 1e400, "gantry": 1, "mph": 40}])");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "schedule: a number is out of range (beyond a double)");
  }
  try {
    parse_schedule_json(R"([{"t_s": 1, "gantry": 1, "mph": 18446744073709551615}])");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "schedule[0]: \"mph\" is out of range, got 18446744073709551615");
  }
}

TEST(VslCoreCsv, RoundTripsPostingsWithQuoting) {
  std::vector<Posting> p{{1, 41, 45, kT0, "http", "tmc, desk 2"}, {2, 42, 50, kT0 + 1'500'000, "csv", "say \"hi\""}};
  std::string csv = postings_to_csv(p);
  EXPECT_EQ(csv,
            "id,gantry,mph,posted_at,source,operator\n"
            "1,41,45,2026-12-12T09:00:00Z,http,\"tmc, desk 2\"\n"
            "2,42,50,2026-12-12T09:00:00.001500Z,csv,\"say \"\"hi\"\"\"\n");
  EXPECT_EQ(parse_postings_csv(csv), p);
  auto no_id = parse_postings_csv("gantry,mph,posted_at,source,operator\r\n41,45,2026-12-12T09:00:00Z,csv,\r\n");
  ASSERT_EQ(no_id.size(), 1u);
  EXPECT_EQ(no_id[0], (Posting{0, 41, 45, kT0, "csv", ""}));
}

TEST(VslCoreCsv, NamesTheLineOfABadRecord) {
  auto err = [](const std::string& text) {
    try {
      parse_postings_csv(text);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(err("gantry,speed\n"), "line 1: expected the header id,gantry,mph,posted_at,source,operator");
  EXPECT_EQ(err("gantry,mph,posted_at,source,operator\n41,45,2026-12-12T09:00:00Z\n"), "line 2: expected 5 fields, got 3");
  EXPECT_EQ(err("gantry,mph,posted_at,source,operator\n41,fast,2026-12-12T09:00:00Z,a,b\n"),
            "line 2: mph must be a whole number, got \"fast\"");
  EXPECT_EQ(err("gantry,mph,posted_at,source,operator\n41,45,yesterday,a,b\n"),
            "line 2: bad time \"yesterday\" (expected ISO-8601 UTC like 2026-12-12T09:00:00Z)");
  EXPECT_EQ(err("gantry,mph,posted_at,source,operator\n41,45,2026-12-12T09:00:00Z,\"a,b\n"), "line 2: unterminated quoted field");
}

}  // namespace
}  // namespace sail::vsl
