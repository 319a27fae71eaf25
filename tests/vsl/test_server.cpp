// The real VSL server, in process on an ephemeral loopback port, used over HTTP with
// libcurl. A test clock drives posted_at and the window, so expiry needs no sleeping;
// snapshots rebuild every 50 ms and tests poll for the result with generous deadlines.
#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>

#include "sail/vsl/server.hpp"
#include "vsl_test_util.hpp"

namespace sail::vsl {
namespace {

using nlohmann::json;
using namespace test;
constexpr std::int64_t kS = kNsPerSecond;
constexpr std::int64_t kT0 = 1797066000 * kS;  // 2026-12-12T09:00:00Z
const std::string kToken = "s3cret-token";
const std::string kAuth = "Authorization: Bearer " + kToken;

class VslIntegrationServer : public ::testing::Test {
 protected:
  TempDir dir;
  std::string db = make_db(dir);
  std::atomic<std::int64_t> now{kT0};
  std::unique_ptr<Server> server;
  std::mutex log_mutex;
  std::vector<std::string> logs;

  ServerConfig config() {
    ServerConfig c;
    c.db_path = db;
    c.port = 0;
    c.token = kToken;
    c.snapshot_period_s = 0.05;
    c.window_ns = 3600 * kS;
    c.read_timeout_s = 1;
    c.write_timeout_s = 1;
    c.keep_alive_timeout_s = 1;
    c.threads = 16;
    c.clock = [this] { return now.load(); };
    c.log = [this](const std::string& l) {
      std::lock_guard lk(log_mutex);
      logs.push_back(l);
    };
    return c;
  }
  void start(ServerConfig c) {
    server = std::make_unique<Server>(std::move(c));
    server->start();
  }
  void start() { start(config()); }
  std::string url(const std::string& path) const { return "http://127.0.0.1:" + std::to_string(server->port()) + path; }
  json current(const std::string& query = "") {
    auto r = http("GET", url("/vsl/current.json" + query));
    EXPECT_EQ(r.status, 200) << r.body;
    return json::parse(r.body);
  }
  const json* gantry(const json& snap, int id) {
    for (const auto& g : snap["gantries"])
      if (g["id"] == id) return &g;
    return nullptr;
  }
  // Waits until gantry `id` shows `mph` in the served snapshot.
  bool shows(int id, int mph) {
    return wait_until([&] {
      json s = current();
      const json* g = gantry(s, id);
      return g && (*g)["posted_mph"] == mph;
    });
  }
  HttpResult post(const std::string& body, const std::vector<std::string>& headers = {kAuth}) {
    return http("POST", url("/vsl/postings"), headers, body);
  }
};

TEST_F(VslIntegrationServer, ServesTheSnapshotOfAllGantriesBeforeAnyPosting) {
  start();
  auto r = http("GET", url("/vsl/current.json"));
  ASSERT_EQ(r.status, 200) << r.error;
  EXPECT_EQ(r.header("content-type"), "application/json; charset=utf-8");
  EXPECT_EQ(r.header("cache-control"), "no-cache");
  EXPECT_EQ(r.header("vary"), "Accept-Encoding");
  EXPECT_EQ(r.header("content-encoding"), "");
  json s = json::parse(r.body);
  EXPECT_EQ(s["generated_at"], "2026-12-12T09:00:00Z");
  EXPECT_EQ(s["window_s"], 3600);
  ASSERT_EQ(s["gantries"].size(), 67u);
  for (const auto& g : s["gantries"]) {
    EXPECT_EQ(g["default_mph"], 70);
    EXPECT_EQ(g["posted_mph"], 70);
    EXPECT_EQ(g["triggered"], false);
    EXPECT_TRUE(g["posted_at"].is_null());
  }
  // Exactly the core's serialisation of the store's snapshot.
  Store st(db);
  EXPECT_EQ(r.body, to_json(st.snapshot(kT0, 3600 * kS)));
}

TEST_F(VslIntegrationServer, SnapshotShowsPostingsAfterTheNextBuild) {
  start();
  auto r = post(R"([{"gantry": 65, "mph": 45, "operator": "tmc-1"}, {"gantry": 66, "mph": 70}])");
  ASSERT_EQ(r.status, 201) << r.body;
  EXPECT_EQ(r.body,
            "{\"accepted\": 2, \"postings\": [{\"id\": 1, \"gantry\": 65, \"mph\": 45, \"posted_at\": \"2026-12-12T09:00:00Z\", "
            "\"source\": \"http\", \"operator\": \"tmc-1\"}, {\"id\": 2, \"gantry\": 66, \"mph\": 70, \"posted_at\": "
            "\"2026-12-12T09:00:00Z\", \"source\": \"http\", \"operator\": \"\"}]}\n");
  ASSERT_TRUE(shows(65, 45));
  json s = current();
  EXPECT_EQ(*gantry(s, 65), json::parse(R"({"id": 65, "direction": "w", "mile_marker": 65.79, "lat": 35.9811484,
      "lon": -86.5769411, "default_mph": 70, "posted_mph": 45, "triggered": true, "posted_at": "2026-12-12T09:00:00Z"})"))
      << gantry(s, 65)->dump();
  EXPECT_EQ((*gantry(s, 66))["triggered"], false);  // posted at the default
  EXPECT_EQ((*gantry(s, 66))["posted_at"], "2026-12-12T09:00:00Z");
  // A later posting supersedes.
  now = kT0 + 30 * kS;
  ASSERT_EQ(post(R"({"gantry": 65, "mph": 55})").status, 201);
  ASSERT_TRUE(shows(65, 55));
  EXPECT_EQ((*gantry(current(), 65))["posted_at"], "2026-12-12T09:00:30Z");
  Store st(db);
  EXPECT_EQ(st.posting_count(), 3);
}

TEST_F(VslIntegrationServer, PostingsOlderThanTheWindowFallBackToTheDefault) {
  start();
  ASSERT_EQ(post(R"({"gantry": 50, "mph": 40})").status, 201);
  ASSERT_TRUE(shows(50, 40));
  now = kT0 + 3600 * kS - 1;  // one ns inside the 1 h window
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ((*gantry(current(), 50))["posted_mph"], 40);
  now = kT0 + 3600 * kS;  // exactly one window old: expired
  ASSERT_TRUE(shows(50, 70));
  json g = *gantry(current(), 50);
  EXPECT_EQ(g["triggered"], false);
  EXPECT_TRUE(g["posted_at"].is_null());
}

TEST_F(VslIntegrationServer, EtagAndIfNoneMatchGive304UntilTheSnapshotChanges) {
  start();
  auto a = http("GET", url("/vsl/current.json"));
  ASSERT_EQ(a.status, 200);
  const std::string tag = a.header("etag");
  ASSERT_EQ(tag.size(), 18u) << tag;  // "16 hex digits"
  EXPECT_EQ(tag.front(), '"');
  // The clock is frozen, so rebuilds give the same bytes and the same tag.
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  auto b = http("GET", url("/vsl/current.json"), {"If-None-Match: " + tag});
  EXPECT_EQ(b.status, 304);
  EXPECT_EQ(b.body, "");
  EXPECT_EQ(b.header("etag"), tag);
  EXPECT_EQ(http("GET", url("/vsl/current.json"), {"If-None-Match: \"other\", W/" + tag}).status, 304);
  EXPECT_EQ(http("GET", url("/vsl/current.json"), {"If-None-Match: \"other\""}).status, 200);
  ASSERT_EQ(post(R"({"gantry": 60, "mph": 50})").status, 201);
  ASSERT_TRUE(shows(60, 50));
  auto c = http("GET", url("/vsl/current.json"), {"If-None-Match: " + tag});
  EXPECT_EQ(c.status, 200);
  EXPECT_NE(c.header("etag"), tag);
  EXPECT_EQ(http("GET", url("/vsl/current.json"), {"If-None-Match: " + c.header("etag")}).status, 304);
}

TEST_F(VslIntegrationServer, GzipWhenAskedAndOnlyThen) {
  start();
  auto plain = http("GET", url("/vsl/current.json"));
  auto gz = http("GET", url("/vsl/current.json"), {"Accept-Encoding: gzip, deflate, br"});
  ASSERT_EQ(gz.status, 200);
  EXPECT_EQ(gz.header("content-encoding"), "gzip");
  EXPECT_LT(gz.body.size(), plain.body.size() / 4);
  EXPECT_EQ(gunzip(gz.body), plain.body);
  // Distinct strong tags per encoding; either revalidates.
  EXPECT_EQ(gz.header("etag"), plain.header("etag").substr(0, 17) + "-gz\"");
  EXPECT_EQ(http("GET", url("/vsl/current.json"), {"Accept-Encoding: gzip", "If-None-Match: " + plain.header("etag")}).status, 304);
  auto refused = http("GET", url("/vsl/current.json"), {"Accept-Encoding: gzip;q=0, br"});
  EXPECT_EQ(refused.header("content-encoding"), "");
  EXPECT_EQ(refused.body, plain.body);
  auto rows = http("GET", url("/vsl/current_vsl_speeds.json"), {"Accept-Encoding: gzip"});
  EXPECT_EQ(rows.header("content-encoding"), "gzip");
  EXPECT_EQ(gunzip(rows.body), http("GET", url("/vsl/current_vsl_speeds.json")).body);
}

TEST_F(VslIntegrationServer, SubsetsByDirectionAndMileMarker) {
  start();
  std::set<int> want_w, want_range;
  for (const auto& g : corridor_gantries()) {
    if (g.direction == 'w') want_w.insert(g.id);
    if (g.direction == 'w' && g.mile_marker >= 60 && g.mile_marker <= 65) want_range.insert(g.id);
  }
  auto ids = [](const json& s) {
    std::set<int> out;
    for (const auto& g : s["gantries"]) out.insert(g["id"].get<int>());
    return out;
  };
  EXPECT_EQ(ids(current("?direction=w")), want_w);
  EXPECT_EQ(want_w.size(), 34u);
  json sub = current("?direction=w&mm_min=60&mm_max=65");
  EXPECT_EQ(ids(sub), want_range);
  EXPECT_FALSE(want_range.empty());
  EXPECT_EQ(sub["generated_at"], "2026-12-12T09:00:00Z");
  auto r = http("GET", url("/vsl/current.json?direction=north"));
  EXPECT_EQ(r.status, 400);
  EXPECT_EQ(r.body, "{\"error\": \"direction must be \\\"e\\\" or \\\"w\\\", got \\\"north\\\"\"}\n");
  EXPECT_EQ(http("GET", url("/vsl/current.json?mm_min=70&mm_max=60")).body, "{\"error\": \"mm_min 70 is above mm_max 60\"}\n");
  auto a = http("GET", url("/vsl/current.json?direction=e"));
  EXPECT_EQ(http("GET", url("/vsl/current.json?direction=e"), {"If-None-Match: " + a.header("etag")}).status, 304);
}

TEST_F(VslIntegrationServer, OriginalRowsPutGantryAtIndex2AndMphAtIndex9) {
  start();
  ASSERT_EQ(post(R"([{"gantry": 70, "mph": 35}, {"gantry": 5, "mph": 60}])").status, 201);
  ASSERT_TRUE(shows(70, 35));
  auto r = http("GET", url("/vsl/current_vsl_speeds.json"));
  ASSERT_EQ(r.status, 200);
  json rows = json::parse(r.body);
  ASSERT_EQ(rows.size(), 67u);
  std::map<int, int> speed;  // gps2vsl's {i[2]: i[9] for i in mySpeeds}
  for (const auto& row : rows) {
    ASSERT_EQ(row.size(), 10u);
    speed[row[2].get<int>()] = row[9].get<int>();
  }
  EXPECT_EQ(speed.at(70), 35);
  EXPECT_EQ(speed.at(5), 60);
  EXPECT_EQ(speed.at(41), 70);
  EXPECT_EQ(http("GET", url("/vsl/current_vsl_speeds.json?direction=e")).body.find("\"w\""), std::string::npos);
}

TEST_F(VslIntegrationServer, WritesNeedTheBearerTokenAndNothingChangesWithout) {
  start();
  const std::string before = http("GET", url("/vsl/current.json")).body;
  auto none = post(R"({"gantry": 65, "mph": 45})", {});
  EXPECT_EQ(none.status, 401);
  EXPECT_EQ(none.body, "{\"error\": \"missing bearer token (Authorization: Bearer <token>)\"}\n");
  EXPECT_EQ(none.header("www-authenticate"), "Bearer realm=\"sail-vsl\"");
  auto wrong = post(R"({"gantry": 65, "mph": 45})", {"Authorization: Bearer s3cret-tokem"});
  EXPECT_EQ(wrong.status, 401);
  EXPECT_EQ(wrong.body, "{\"error\": \"wrong bearer token\"}\n");
  EXPECT_EQ(post(R"({"gantry": 65, "mph": 45})", {"Authorization: Bearer " + kToken + "x"}).status, 401);
  EXPECT_EQ(post(R"({"gantry": 65, "mph": 45})", {"Authorization: Basic " + kToken}).status, 401);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(Store(db).posting_count(), 0);
  EXPECT_EQ(http("GET", url("/vsl/current.json")).body, before);
}

TEST_F(VslIntegrationServer, WithoutATokenWritesAreDisabled) {
  ServerConfig c = config();
  c.token.reset();
  start(c);
  auto r = post(R"({"gantry": 65, "mph": 45})");
  EXPECT_EQ(r.status, 403);
  EXPECT_EQ(r.body, "{\"error\": \"writes are disabled: the server was started without --token-file\"}\n");
  EXPECT_EQ(Store(db).posting_count(), 0);
}

TEST_F(VslIntegrationServer, BadBodiesAreRefusedWithAMessageAndStoreNothing) {
  ServerConfig c = config();
  c.max_body_bytes = 1024;
  start(c);
  auto expect = [&](const std::string& body, long status, const std::string& error) {
    auto r = post(body);
    EXPECT_EQ(r.status, status) << body;
    EXPECT_EQ(r.header("content-type"), "application/json; charset=utf-8");
    EXPECT_EQ(json::parse(r.body), (json{{"error", error}})) << r.body;
  };
  expect("{\"gantry\": 65, ", 400, "body is not valid JSON (at byte 16)");
  expect("", 400, "body is not valid JSON (at byte 1)");
  expect(R"({"gantry": 65, "mph": 42})", 400, "posting 1: mph must be 30..70 in steps of 5, got 42");
  expect(R"({"gantry": 65, "mph": 80})", 400, "posting 1: mph must be 30..70 in steps of 5, got 80");
  expect(R"([{"gantry": 65, "mph": 45}, {"gantry": 99, "mph": 45}])", 400, "posting 2: unknown gantry 99");
  expect(R"({"gantry": 65, "speed": 45})", 400, "posting 1: unknown key \"speed\" (known: gantry, mph, source, operator)");
  expect("[" + std::string(2000, ' ') + "]", 413, "request body larger than 1024 bytes");
  EXPECT_EQ(Store(db).posting_count(), 0);  // the valid first posting of the refused list too
  // The server still works after all that.
  EXPECT_EQ(post(R"({"gantry": 65, "mph": 45})").status, 201);
  auto nf = http("GET", url("/vsl/nothing"));
  EXPECT_EQ(nf.status, 404);
  EXPECT_EQ(nf.body, "{\"error\": \"no such endpoint: GET /vsl/nothing\"}\n");
}

TEST_F(VslIntegrationServer, SqlTextInFieldsIsStoredVerbatim) {
  start();
  const std::string evil = "x'); DROP TABLE postings; --";
  ASSERT_EQ(post(json{{"gantry", 65}, {"mph", 45}, {"operator", evil}}.dump()).status, 201);
  auto p = Store(db).postings();
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].operator_name, evil);
}

TEST_F(VslIntegrationServer, ASlowLorisClientIsDroppedWithoutBlockingOthers) {
  start();
  std::vector<std::unique_ptr<RawSocket>> slow;
  for (int i = 0; i < 8; ++i) {
    slow.push_back(std::make_unique<RawSocket>(server->port()));
    ASSERT_GE(slow.back()->fd, 0);
    ASSERT_TRUE(slow.back()->send_text("GET /vsl/current.json HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: "));
  }
  // Others are served while the slow clients hold their connections.
  auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 5; ++i) EXPECT_EQ(http("GET", url("/vsl/current.json")).status, 200);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  // The stalled ones are dropped after the 1 s read timeout.
  for (auto& s : slow) EXPECT_TRUE(s->closed_by_peer_within(15));
}

TEST_F(VslIntegrationServer, ServesTheLastGoodSnapshotWhileBuildsFailAndReportsItsAge) {
  start();
  ASSERT_EQ(post(R"({"gantry": 65, "mph": 45})").status, 201);
  ASSERT_TRUE(shows(65, 45));
  const std::string good = http("GET", url("/vsl/current.json")).body;
  auto h = http("GET", url("/healthz"));
  EXPECT_EQ(h.status, 200);
  EXPECT_EQ(json::parse(h.body)["status"], "ok");

  RawDb raw(db);  // a corrupt row behind the server's back
  ASSERT_EQ(raw.exec("PRAGMA ignore_check_constraints = ON; UPDATE gantries SET direction = 'x' WHERE id = 41"), "");
  ASSERT_TRUE(wait_until([&] { return http("GET", url("/metrics")).body.find("sail_vsl_snapshot_builds_total{result=\"failed\"} 0") == std::string::npos; }));
  now = kT0 + 10 * kS;  // a good build now would say 09:00:10
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(http("GET", url("/vsl/current.json")).body, good);
  // After 3 periods + 1 s without a good build the feed reports itself stale.
  ASSERT_TRUE(wait_until([&] { return http("GET", url("/healthz")).status == 503; }));
  h = http("GET", url("/healthz"));
  json hj = json::parse(h.body);
  EXPECT_EQ(hj["status"], "stale");
  EXPECT_EQ(hj["last_build_error"], "gantries row 41: direction must be \"e\" or \"w\", got \"x\"");
  EXPECT_GT(hj["snapshot_age_s"].get<double>(), 1.0);
  EXPECT_EQ(hj["error"].get<std::string>().find("snapshot is "), 0u);
  EXPECT_NE(hj["error"].get<std::string>().find("s old; last build failed: gantries row 41"), std::string::npos);
  EXPECT_EQ(http("GET", url("/vsl/current.json")).body, good);
  {
    std::lock_guard lk(log_mutex);
    ASSERT_FALSE(logs.empty());
    EXPECT_EQ(logs[0], "snapshot build failed, serving the last good one: gantries row 41: direction must be \"e\" or \"w\", got \"x\"");
  }
  // Repaired: the next build succeeds and the feed is fresh again.
  ASSERT_EQ(raw.exec("UPDATE gantries SET direction = 'w' WHERE id = 41"), "");
  ASSERT_TRUE(wait_until([&] { return http("GET", url("/healthz")).status == 200; }));
  EXPECT_EQ(json::parse(http("GET", url("/vsl/current.json")).body)["generated_at"], "2026-12-12T09:00:10Z");
}

TEST_F(VslIntegrationServer, ALockedDatabaseRefusesWritesWith503AndReadsGoOn) {
  ServerConfig c = config();
  c.busy_timeout_ms = 200;
  start(c);
  RawDb raw(db);
  ASSERT_EQ(raw.exec("BEGIN IMMEDIATE"), "");  // another writer holds the write lock
  auto r = post(R"({"gantry": 65, "mph": 45})");
  EXPECT_EQ(r.status, 503);
  EXPECT_EQ(json::parse(r.body)["error"], "store unavailable: begin transaction: database is locked");
  EXPECT_EQ(http("GET", url("/vsl/current.json")).status, 200);  // WAL: readers are not blocked
  EXPECT_EQ(http("GET", url("/healthz")).status, 200);
  ASSERT_EQ(raw.exec("COMMIT"), "");
  EXPECT_EQ(post(R"({"gantry": 65, "mph": 45})").status, 201);
  EXPECT_EQ(Store(db).posting_count(), 1);
}

TEST_F(VslIntegrationServer, MetricsCountRequestsAndReportSnapshotAgeAndBuildTime) {
  start();
  http("GET", url("/vsl/current.json"));
  http("GET", url("/vsl/current.json"));
  post(R"({"gantry": 65, "mph": 45})", {});
  std::string m = http("GET", url("/metrics")).body;
  EXPECT_NE(m.find("sail_vsl_requests_total{endpoint=\"current\",code=\"200\"} 2\n"), std::string::npos) << m;
  EXPECT_NE(m.find("sail_vsl_requests_total{endpoint=\"postings\",code=\"401\"} 1\n"), std::string::npos) << m;
  EXPECT_NE(m.find("# TYPE sail_vsl_snapshot_age_seconds gauge\nsail_vsl_snapshot_age_seconds "), std::string::npos);
  EXPECT_NE(m.find("# TYPE sail_vsl_snapshot_build_seconds gauge\nsail_vsl_snapshot_build_seconds 0."), std::string::npos);
  EXPECT_NE(m.find("sail_vsl_snapshot_gantries 67\n"), std::string::npos);
}

TEST_F(VslIntegrationServer, RefusesToStartOnABusyPortAndWithoutADatabase) {
  start();
  ServerConfig c = config();
  c.port = server->port();
  Server second(c);
  try {
    second.start();
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "cannot listen on 127.0.0.1:" + std::to_string(server->port()));
  }
  ServerConfig missing = config();
  missing.db_path = dir / "absent.db";
  try {
    Server s(missing);
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_EQ(std::string(e.what()), "no database at " + missing.db_path + " (create it with sail-vsl init --db " + missing.db_path + ")");
  }
}

}  // namespace
}  // namespace sail::vsl
