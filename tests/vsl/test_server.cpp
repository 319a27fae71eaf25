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
const std::string kToken = "s3cret-token";
const std::string kAuth = "Authorization: Bearer " + kToken;

class VslIntegrationServer : public ::testing::Test {
 protected:
  TempDir dir;
  std::string db = make_db(dir);
  std::atomic<std::int64_t> now{kT0};
  std::mutex log_mutex;
  std::vector<std::string> logs;
  // Last, so it is destroyed first: its threads (the snapshot builder, the workers) log
  // into `logs` and read `now` until the server's destructor has joined them.
  std::unique_ptr<Server> server;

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

// The status line, a header's value (lower-cased name) and the body of a raw response.
struct RawAnswer {
  std::string status_line, body;
  std::map<std::string, std::string> headers;
  explicit RawAnswer(const std::string& r) {
    auto head_end = r.find("\r\n\r\n");
    std::string head = r.substr(0, head_end);
    body = head_end == std::string::npos ? "" : r.substr(head_end + 4);
    std::size_t at = head.find("\r\n");
    status_line = head.substr(0, at);
    while (at != std::string::npos && at < head.size()) {
      std::size_t next = head.find("\r\n", at + 2);
      std::string line = head.substr(at + 2, next == std::string::npos ? std::string::npos : next - at - 2);
      auto colon = line.find(':');
      if (colon != std::string::npos) {
        std::string name = line.substr(0, colon);
        for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        headers[name] = line.substr(line.find_first_not_of(' ', colon + 1));
      }
      at = next;
    }
  }
};

// The server's error body: {"error": "..."} and a newline.
std::string error_body(const std::string& message) { return "{\"error\": " + json(message).dump() + "}\n"; }

const std::string kChunkedPost =
    "POST /vsl/postings HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nTransfer-Encoding: chunked\r\n";

TEST_F(VslIntegrationServer, AChunkedPostWithoutTheTokenIsAnswered401BeforeItsBodyAndClosed) {
  start();
  struct Case {
    std::string auth, body, www;
  };
  for (const Case& c : {Case{"", "{\"error\": \"missing bearer token (Authorization: Bearer <token>)\"}\n", "Bearer realm=\"sail-vsl\""},
                        Case{"Authorization: Bearer s3cret-tokem\r\n", "{\"error\": \"wrong bearer token\"}\n",
                             "Bearer realm=\"sail-vsl\", error=\"invalid_token\""}}) {
    RawSocket s(server->port());
    ASSERT_GE(s.fd, 0);
    // The headers and one 4 KiB chunk of a body that never ends: no terminating 0-chunk
    // is ever sent, so an answer proves the server did not wait for the body.
    ASSERT_TRUE(s.send_text(kChunkedPost + c.auth + "\r\n"));
    ASSERT_TRUE(s.send_text("1000\r\n" + std::string(4096, '[') + "\r\n"));
    RawAnswer a(s.read_response(10));
    EXPECT_EQ(a.status_line, "HTTP/1.1 401 Unauthorized") << c.auth;
    EXPECT_EQ(a.body, c.body);
    EXPECT_EQ(a.headers["connection"], "close");
    EXPECT_EQ(a.headers["www-authenticate"], c.www);
    EXPECT_TRUE(s.closed_by_peer_within(10));
  }
  // Without --token-file: 403, the same way.
  server.reset();
  ServerConfig no_token = config();
  no_token.token.reset();
  start(no_token);
  RawSocket s(server->port());
  ASSERT_TRUE(s.send_text(kChunkedPost + kAuth + "\r\n\r\n1000\r\n" + std::string(4096, '[') + "\r\n"));
  RawAnswer a(s.read_response(10));
  EXPECT_EQ(a.status_line, "HTTP/1.1 403 Forbidden");
  EXPECT_EQ(a.body, "{\"error\": \"writes are disabled: the server was started without --token-file\"}\n");
  EXPECT_TRUE(s.closed_by_peer_within(10));
  EXPECT_EQ(Store(db).posting_count(), 0);
}

// How much VmRSS may grow while the server refuses a stream. Under ThreadSanitizer a pool
// thread's first connection also brings the sanitizer's per-thread state and shadow
// (16 MB seen); a server that buffered the stream would still grow by its 30-50 MB and
// their shadow memory.
#if defined(__SANITIZE_THREAD__)
constexpr long kFlatRssKb = 32 * 1024;
#else
constexpr long kFlatRssKb = 8 * 1024;
#endif

// Streams up to `total` bytes of 16 KiB chunks after `head`, collecting whatever the
// server answers meanwhile; stops when the server has closed (a send fails).
std::string stream_bytes(RawSocket& s, const std::string& head, const std::string& chunk, std::size_t total, std::size_t& sent) {
  timeval tv{10, 0};  // a server that stopped reading without closing fails the test, not hangs it
  setsockopt(s.fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  std::string got;
  sent = 0;
  if (!s.send_text(head)) return got;
  char buf[4096];
  while (sent < total) {
    if (!s.send_text(chunk)) break;
    sent += 0x4000;
    ssize_t n;
    while ((n = recv(s.fd, buf, sizeof buf, MSG_DONTWAIT)) > 0) got.append(buf, static_cast<std::size_t>(n));
  }
  return s.read_response(10, got);
}

std::string stream_chunks(RawSocket& s, const std::string& head, std::size_t total, std::size_t& sent) {
  return stream_bytes(s, head, "4000\r\n" + std::string(0x4000, ' ') + "\r\n", total, sent);
}

TEST_F(VslIntegrationServer, AChunkedBodyIsCutOffAtMaxBodyAsItStreamsAndMemoryStaysFlat) {
  start();  // --max-body 65536 (the default)
  constexpr std::size_t k50MB = 50u << 20;
  struct Case {
    std::string auth, status_line, body;
  };
  for (const Case& c : {Case{kAuth + "\r\n", "HTTP/1.1 413 Payload Too Large", "{\"error\": \"request body larger than 65536 bytes\"}\n"},
                        Case{"", "HTTP/1.1 401 Unauthorized", "{\"error\": \"missing bearer token (Authorization: Bearer <token>)\"}\n"}}) {
    const long before = rss_kb();
    RawSocket s(server->port());
    ASSERT_GE(s.fd, 0);
    std::size_t sent = 0;
    RawAnswer a(stream_chunks(s, kChunkedPost + c.auth + "\r\n", k50MB, sent));
    const long after = rss_kb();
    EXPECT_EQ(a.status_line, c.status_line);
    EXPECT_EQ(a.body, c.body);
    EXPECT_EQ(a.headers["connection"], "close");
    EXPECT_LT(sent, k50MB) << "the server read the whole 50 MB";
    EXPECT_TRUE(s.closed_by_peer_within(10));
    // Before: the server buffered every chunk (about 50 MB more resident per connection).
    EXPECT_LT(after - before, kFlatRssKb) << "VmRSS grew from " << before << " kB to " << after << " kB";
  }
  EXPECT_EQ(Store(db).posting_count(), 0);
  // The server still takes a posting, chunked too, on a fresh connection.
  RawSocket s(server->port());
  const std::string body = R"({"gantry": 65, "mph": 45})";
  char len[16];
  std::snprintf(len, sizeof len, "%zx", body.size());
  ASSERT_TRUE(s.send_text(kChunkedPost + kAuth + "\r\n\r\n" + len + "\r\n" + body + "\r\n0\r\n\r\n"));
  RawAnswer ok(s.read_response(10));
  EXPECT_EQ(ok.status_line, "HTTP/1.1 201 Created");
  EXPECT_EQ(Store(db).posting_count(), 1);
}

TEST_F(VslIntegrationServer, EndlessHeadsAndBodiesWhereNoneBelongAreCutOffAndMemoryStaysFlat) {
  start();
  constexpr std::size_t k30MB = 30u << 20;
  struct Case {
    std::string name, head, chunk, status_line, body;
  };
  const std::string chunk = "4000\r\n" + std::string(0x4000, 'a') + "\r\n";
  for (const Case& c : {
           // httplib 0.11 reads a request line or a header line of any length into memory.
           Case{"request line", "GET /", std::string(0x4000, 'a'), "", ""},
           Case{"header line", "GET /healthz HTTP/1.1\r\nX-Long: ", std::string(0x4000, 'a'), "", ""},
           // It reads any POST's (PUT's, ...) body before finding there is no route for it.
           Case{"POST elsewhere", "POST /vsl/current.json HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n", chunk,
                "HTTP/1.1 404 Not Found", error_body("no such endpoint: POST /vsl/current.json")},
           Case{"PUT", "PUT /vsl/postings HTTP/1.1\r\n" + kAuth + "\r\nTransfer-Encoding: chunked\r\n\r\n", chunk,
                "HTTP/1.1 404 Not Found", error_body("no such endpoint: PUT /vsl/postings")},
           Case{"GET with a body", "GET /healthz HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n", chunk, "HTTP/1.1 400 Bad Request",
                error_body("GET requests take no body")},
       }) {
    const long before = rss_kb();
    RawSocket s(server->port());
    ASSERT_GE(s.fd, 0);
    std::size_t sent = 0;
    RawAnswer a(stream_bytes(s, c.head, c.chunk, k30MB, sent));
    const long after = rss_kb();
    if (!c.status_line.empty()) {
      EXPECT_EQ(a.status_line, c.status_line) << c.name;
      EXPECT_EQ(a.body, c.body) << c.name;
    }
    EXPECT_LT(sent, k30MB) << c.name << ": the server read all of it";
    EXPECT_TRUE(s.closed_by_peer_within(10)) << c.name;
    EXPECT_LT(after - before, kFlatRssKb) << c.name << ": VmRSS grew from " << before << " kB to " << after << " kB";
  }
  // Ordinary requests are unaffected: a request with many headers, a POST elsewhere
  // without a body (the 404 it always was).
  std::vector<std::string> many;
  for (int i = 0; i < 50; ++i) many.push_back("X-Header-" + std::to_string(i) + ": " + std::string(100, 'v'));
  EXPECT_EQ(http("GET", url("/healthz"), many).status, 200);
  auto nf = http("POST", url("/nothing"), {}, "");
  EXPECT_EQ(nf.status, 404);
  EXPECT_EQ(nf.body, error_body("no such endpoint: POST /nothing"));
}

TEST_F(VslIntegrationServer, AContentLengthAboveMaxBodyIsAnswered413WithoutReadingTheBody) {
  start();
  RawSocket s(server->port());
  ASSERT_TRUE(s.send_text("POST /vsl/postings HTTP/1.1\r\nHost: 127.0.0.1\r\n" + kAuth + "\r\nContent-Length: 100000000\r\n\r\n{"));
  RawAnswer a(s.read_response(10));
  EXPECT_EQ(a.status_line, "HTTP/1.1 413 Payload Too Large");
  EXPECT_EQ(a.body, "{\"error\": \"request body larger than 65536 bytes\"}\n");
  EXPECT_TRUE(s.closed_by_peer_within(10));
  // A body curl sends as a form (its default Content-Type) is read as JSON up to
  // --max-body (httplib's own reading refused form bodies above 8 kB with a 413).
  const std::string padded = R"({"gantry": 65, "mph": 45, "operator": ")" + std::string(90, 'x') + "\"}" + std::string(20000, ' ');
  auto form = post(padded, {kAuth, "Content-Type: application/x-www-form-urlencoded"});
  EXPECT_EQ(form.status, 201) << form.body;
  auto multipart = post("--b\r\n\r\n{}\r\n--b--\r\n", {kAuth, "Content-Type: multipart/form-data; boundary=b"});
  EXPECT_EQ(multipart.status, 415);
  EXPECT_EQ(multipart.body, error_body("expected a JSON body, got Content-Type \"multipart/form-data; boundary=b\""));
  // With Expect: 100-continue the refusal comes instead of the invitation to send.
  RawSocket e(server->port());
  ASSERT_TRUE(e.send_text("POST /vsl/postings HTTP/1.1\r\nHost: 127.0.0.1\r\nExpect: 100-continue\r\nContent-Length: 20\r\n\r\n"));
  RawAnswer b(e.read_response(10));
  EXPECT_EQ(b.status_line, "HTTP/1.1 401 Unauthorized");
  EXPECT_EQ(b.body, "{\"error\": \"missing bearer token (Authorization: Bearer <token>)\"}\n");
  EXPECT_TRUE(e.closed_by_peer_within(10));
}

TEST_F(VslIntegrationServer, AKeptAliveConnectionServesRequestAfterRequest) {
  start();
  RawSocket s(server->port());
  ASSERT_GE(s.fd, 0);
  const std::string body = R"({"gantry": 65, "mph": 45})";
  const std::string post_head = "POST /vsl/postings HTTP/1.1\r\nHost: 127.0.0.1\r\n" + kAuth +
                                "\r\nContent-Type: application/json\r\nContent-Length: " + std::to_string(body.size()) + "\r\n";
  ASSERT_TRUE(s.send_text("GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"));
  EXPECT_EQ(RawAnswer(s.read_response(10)).status_line, "HTTP/1.1 200 OK");
  ASSERT_TRUE(s.send_text(post_head + "\r\n" + body));
  RawAnswer created(s.read_response(10));
  EXPECT_EQ(created.status_line, "HTTP/1.1 201 Created");
  EXPECT_EQ(created.headers.count("connection"), 0u);
  // Expect: 100-continue with the token: invited, then served.
  ASSERT_TRUE(s.send_text(post_head + "Expect: 100-continue\r\n\r\n"));
  std::string cont = s.read_response(10);
  EXPECT_EQ(cont.substr(0, cont.find("\r\n")), "HTTP/1.1 100 Continue");
  ASSERT_TRUE(s.send_text(body));
  EXPECT_EQ(RawAnswer(s.read_response(10, cont.substr(cont.find("\r\n\r\n") + 4))).status_line, "HTTP/1.1 201 Created");
  // Two requests in one write (pipelined): both answered, in order.
  ASSERT_TRUE(s.send_text("GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\nGET /nothing HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"));
  std::string first = s.read_response(10);
  EXPECT_EQ(RawAnswer(first).status_line, "HTTP/1.1 200 OK");
  std::string rest = s.read_response(10);
  RawAnswer second(rest);
  EXPECT_EQ(second.status_line, "HTTP/1.1 404 Not Found") << first << "|" << rest;
  EXPECT_EQ(second.body, "{\"error\": \"no such endpoint: GET /nothing\"}\n");
  EXPECT_EQ(Store(db).posting_count(), 2);
}

TEST_F(VslIntegrationServer, NumbersOutOfRangeAreA400NamingTheField) {
  start();
  auto expect = [&](const std::string& body, const std::string& error) {
    auto r = post(body);
    EXPECT_EQ(r.status, 400) << body;
    EXPECT_EQ(r.body, error_body(error)) << body;
  };
  expect(R"({"gantry": 65, "mph": 1e400})", "posting 1: \"mph\": number 1e400 is out of range");
  expect(R"({"gantry": 65, "mph": -1e400})", "posting 1: \"mph\": number -1e400 is out of range");
  expect(R"([{"gantry": 65, "mph": 45}, {"gantry": 1e400, "mph": 45}])", "posting 2: \"gantry\": number 1e400 is out of range");
  expect(R"({"gantry": 65, "mph": 1e30})", "posting 1: \"mph\" must be a whole number, got 1e+30");
  expect(R"({"gantry": 65, "mph": 99999999999999999999})", "posting 1: \"mph\" must be a whole number, got 1e+20");
  expect(R"({"gantry": 18446744073709551615, "mph": 45})", "posting 1: \"gantry\" is out of range, got 18446744073709551615");
  expect(R"({"gantry": 65, "mph": -9223372036854775808})", "posting 1: \"mph\" is out of range, got -9223372036854775808");
  // The query parameters the server parses (mm_min, mm_max) refuse them too.
  for (const std::string v : {"1e400", "-1e400", "inf", "nan", "1e30x"}) {
    auto r = http("GET", url("/vsl/current.json?mm_min=" + v));
    EXPECT_EQ(r.status, 400) << v;
    EXPECT_EQ(r.body, error_body("mm_min must be a number, got \"" + v + "\""));
  }
  EXPECT_EQ(http("GET", url("/vsl/current_vsl_speeds.json?mm_max=1e400")).body, "{\"error\": \"mm_max must be a number, got \\\"1e400\\\"\"}\n");
  EXPECT_EQ(Store(db).posting_count(), 0);
}

TEST_F(VslIntegrationServer, BodiesNestedDeeperThan256LevelsAreA400) {
  ServerConfig c = config();
  c.max_body_bytes = 10'000'000;
  start(c);
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  auto r = post(deep);
  EXPECT_EQ(r.status, 400);
  EXPECT_EQ(r.body, "{\"error\": \"body nested deeper than 256 levels\"}\n");
  std::string objects;
  for (int i = 0; i < 100000; ++i) objects += "{\"gantry\": ";
  EXPECT_EQ(post(objects).body, "{\"error\": \"body nested deeper than 256 levels\"}\n");
  EXPECT_EQ(post(std::string(256, '[') + std::string(256, ']')).body, "{\"error\": \"posting 1: expected an object, got a list\"}\n");
  // Under the default --max-body 65536, 30,000 levels fit and are refused the same way.
  server.reset();
  start();
  EXPECT_EQ(post(std::string(30000, '[') + std::string(30000, ']')).body, "{\"error\": \"body nested deeper than 256 levels\"}\n");
  EXPECT_EQ(post(R"({"gantry": 65, "mph": 45})").status, 201);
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
