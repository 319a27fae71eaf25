// The sail-vsl program as users run it: init/show/post/import/export/replay, serve as a
// child process (SIGTERM shutdown, curl-visible JSON), and the kill -9 durability test.
#include <gtest/gtest.h>

#include <atomic>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>

#include "vsl_test_util.hpp"

namespace sail::vsl {
namespace {

using nlohmann::json;
using sail::test::run;
using namespace test;

const std::string kVsl = bin("sail-vsl");

std::string write_file(const TempDir& d, const std::string& name, const std::string& text) {
  std::ofstream(d / name, std::ios::binary) << text;
  return d / name;
}

TEST(VslIntegrationCli, HelpTeachesEachCommandAndUsageErrorsExit2) {
  auto h = run(kVsl + " --help");
  EXPECT_EQ(h.status, 0);
  for (const char* c : {"init", "serve", "post", "show", "replay", "import-postings", "export-postings", "Exit codes"})
    EXPECT_NE(h.out.find(c), std::string::npos) << c;
  auto hs = run(kVsl + " serve --help");
  EXPECT_EQ(hs.status, 0);
  for (const char* o : {"--db", "--listen", "--token-file", "--snapshot-period", "--window", "/vsl/current.json"})
    EXPECT_NE(hs.out.find(o), std::string::npos) << o;
  EXPECT_EQ(run(kVsl + " --version").out, "sail-vsl 0.1.0\n");
  EXPECT_EQ(run(kVsl).status, 2);
  EXPECT_EQ(run(kVsl + " serve").status, 2);  // --db is required
  EXPECT_EQ(run(kVsl + " frobnicate").status, 2);
  TempDir d;
  auto listen = run(kVsl + " serve --db " + make_db(d) + " --listen localhost");
  EXPECT_EQ(listen.status, 2);
  EXPECT_EQ(listen.err, "sail-vsl: --listen: expected HOST:PORT, got \"localhost\"\n");
}

TEST(VslIntegrationCli, InitShowPostExportImport) {
  TempDir d;
  std::string db = d / "vsl.db";
  auto init = run(kVsl + " init --db " + db);
  ASSERT_EQ(init.status, 0) << init.err;
  EXPECT_EQ(init.err, "sail-vsl: initialised " + db + ": schema version 2, 67 gantries from " +
                          source("corridor/data/i24_corridor.json") + " (default 70 mph), 0 postings\n");
  auto post = run(kVsl + " post --db " + db + " --gantry 65 --mph 45 --operator desk-2");
  ASSERT_EQ(post.status, 0) << post.err;
  json p = json::parse(post.out);
  EXPECT_EQ(p["accepted"], 1);
  EXPECT_EQ(p["postings"][0]["gantry"], 65);
  auto bad = run(kVsl + " post --db " + db + " --gantry 65 --mph 42");
  EXPECT_EQ(bad.status, 2);
  EXPECT_EQ(bad.err, "sail-vsl: posting 1: mph must be 30..70 in steps of 5, got 42\n");
  auto unknown = run(kVsl + " post --db " + db + " --gantry 99 --mph 45");
  EXPECT_EQ(unknown.status, 2);
  EXPECT_EQ(unknown.err, "sail-vsl: posting 1: unknown gantry 99\n");

  auto show = run(kVsl + " show --db " + db + " --format json");
  ASSERT_EQ(show.status, 0) << show.err;
  json s = json::parse(show.out);
  EXPECT_EQ(s["gantries"].size(), 67u);
  int triggered = 0;
  for (const auto& g : s["gantries"]) triggered += g["triggered"].get<bool>();
  EXPECT_EQ(triggered, 1);
  auto table = run(kVsl + " show --db " + db);
  EXPECT_NE(table.out.find("  65   w   65.79      70     45       yes  20"), std::string::npos) << table.out;
  // Before the posting: the default.
  auto early = run(kVsl + " show --db " + db + " --format json --at 2000-01-01T00:00:00Z");
  EXPECT_EQ(early.out.find("\"triggered\": true"), std::string::npos);

  auto exported = run(kVsl + " export-postings --db " + db);
  ASSERT_EQ(exported.status, 0);
  EXPECT_EQ(exported.out.substr(0, 50), "id,gantry,mph,posted_at,source,operator\n1,65,45,20");
  EXPECT_NE(exported.out.find(",cli,desk-2\n"), std::string::npos);
  std::string csv = write_file(d, "in.csv",
                               "gantry,mph,posted_at,source,operator\n"
                               "41,50,2026-12-12T08:00:00Z,csv,\"ops, night\"\n"
                               "42,55,2026-12-12T08:00:01Z,csv,\n");
  auto imp = run(kVsl + " import-postings --db " + db + " " + csv);
  ASSERT_EQ(imp.status, 0) << imp.err;
  EXPECT_EQ(imp.err, "sail-vsl: imported 2 postings into " + db + "\n");
  auto all = Store(db).postings();
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[1], (Posting{2, 41, 50, parse_iso8601("2026-12-12T08:00:00Z"), "csv", "ops, night"}));
  std::string bad_csv = write_file(d, "bad.csv", "gantry,mph,posted_at,source,operator\n41,50,2026-12-12T08:00:00Z,csv,\n41,51,2026-12-12T08:00:00Z,csv,\n");
  auto refused = run(kVsl + " import-postings --db " + db + " " + bad_csv);
  EXPECT_EQ(refused.status, 2);
  EXPECT_EQ(refused.err, "sail-vsl: posting 2: mph must be 30..70 in steps of 5, got 51\n");
  EXPECT_EQ(Store(db).posting_count(), 3);  // all or none

  auto missing = run(kVsl + " show --db " + (d / "nope.db"));
  EXPECT_EQ(missing.status, 1);
  EXPECT_EQ(missing.err, "sail-vsl: no database at " + (d / "nope.db") + " (create it with sail-vsl init --db " + (d / "nope.db") + ")\n");
}

TEST(VslIntegrationCli, ReplayPostsAScheduleInRealTime) {
  TempDir d;
  std::string db = make_db(d);
  std::string sched = write_file(d, "s.json", R"({"vsl": {"mode": "schedule", "schedule": [
      {"t_s": 0, "gantry": 71, "mph": 65}, {"t_s": 0, "gantry": 70, "mph": 65}, {"t_s": 0.4, "gantry": 71, "mph": 55}]}})");
  auto t0 = std::chrono::steady_clock::now();
  auto r = run(kVsl + " replay --db " + db + " --schedule " + sched);
  double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_GE(took, 0.4);  // real time: the last posting waited for its t_s
  auto p = Store(db).postings();
  ASSERT_EQ(p.size(), 3u);
  EXPECT_EQ(p[0].gantry, 71);
  EXPECT_EQ(p[0].source, "replay");
  EXPECT_EQ(p[2].mph, 55);
  EXPECT_GE(p[2].posted_at_ns - p[0].posted_at_ns, 350'000'000);
  EXPECT_NE(r.err.find("sail-vsl: replaying 3 postings from " + sched + "\n"), std::string::npos);
  auto rule = run(kVsl + " replay --db " + db + " --schedule " + source("vehicle_model/scenarios/i24_morning.json"));
  EXPECT_EQ(rule.status, 2);
  EXPECT_EQ(rule.err, "sail-vsl: vsl: mode is \"rule\", not \"schedule\": nothing to replay\n");
}

// `sail-vsl serve` as a child: what curl sees, posting through --url, window expiry on
// the real clock with a small --window, and a clean exit on SIGTERM.
TEST(VslIntegrationCli, ServeAnswersCurlAndStopsCleanlyOnSigterm) {
  TempDir d;
  std::string db = make_db(d);
  std::string token = write_file(d, "token", "t0ken\n");
  chmod(token.c_str(), 0600);
  Child srv({kVsl, "serve", "--db", db, "--listen", "127.0.0.1:0", "--token-file", token, "--snapshot-period", "0.1",
             "--window", "3"},
            d, "serve");
  int port = srv.wait_for_port();
  ASSERT_GT(port, 0) << srv.err();
  const std::string base = "http://127.0.0.1:" + std::to_string(port);
  auto curl = run("curl -s " + base + "/vsl/current.json");
  ASSERT_EQ(curl.status, 0);
  json s = json::parse(curl.out);
  EXPECT_EQ(s["window_s"], 3);
  EXPECT_EQ(s["gantries"].size(), 67u);
  auto post = run(kVsl + " post --url " + base + " --token-file " + token + " --gantry 52 --mph 40");
  ASSERT_EQ(post.status, 0) << post.err;
  EXPECT_EQ(json::parse(post.out)["postings"][0]["source"], "cli");
  auto mph52 = [&] {
    json snap = json::parse(http("GET", base + "/vsl/current.json?direction=w&mm_min=58.5&mm_max=59").body);
    for (const auto& g : snap["gantries"])
      if (g["id"] == 52) return g["posted_mph"].get<int>();
    return -1;
  };
  ASSERT_TRUE(wait_until([&] { return mph52() == 40; })) << srv.err();
  ASSERT_TRUE(wait_until([&] { return mph52() == 70; }));  // 3 s later the window has passed
  auto bad = run(kVsl + " post --url " + base + " --token-file " + token + " --gantry 52 --mph 41");
  EXPECT_EQ(bad.status, 2);
  EXPECT_EQ(bad.err, "sail-vsl: server refused the posting: {\"error\": \"posting 1: mph must be 30..70 in steps of 5, got 41\"}\n\n");
  kill(srv.pid, SIGTERM);
  EXPECT_EQ(srv.wait(), 0);
  EXPECT_NE(srv.err().find("sail-vsl: stopping\nsail-vsl: stopped\n"), std::string::npos) << srv.err();
}

// post says when the feed shows a posting (the server's next snapshot build), and --wait
// waits until the served snapshot does, or fails after --wait-timeout.
TEST(VslIntegrationCli, PostWaitsUntilTheServedSnapshotShowsThePosting) {
  TempDir d;
  std::string db = make_db(d);
  std::string token = write_file(d, "token", "t0ken\n");
  chmod(token.c_str(), 0600);
  const std::string msg_prefix = "{\"accepted\": 1, ";
  auto direct = run(kVsl + " post --db " + db + " --gantry 52 --mph 45");
  ASSERT_EQ(direct.status, 0) << direct.err;
  EXPECT_EQ(direct.err,
            "sail-vsl: posted: the feed (GET /vsl/current.json) shows it from the server's next snapshot build, up to "
            "its --snapshot-period (15 s by default) from now; --wait waits until it does\n");
  auto no_url = run(kVsl + " post --db " + db + " --gantry 52 --mph 45 --wait");
  EXPECT_EQ(no_url.status, 2);
  EXPECT_EQ(no_url.err, "sail-vsl: --wait needs --url: it polls the server's GET /vsl/current.json until the posting shows\n");

  {
    Child srv({kVsl, "serve", "--db", db, "--listen", "127.0.0.1:0", "--token-file", token, "--snapshot-period", "1"}, d,
              "serve");
    const int port = srv.wait_for_port();
    ASSERT_GT(port, 0) << srv.err();
    const std::string base = "http://127.0.0.1:" + std::to_string(port);
    auto post = run(kVsl + " post --url " + base + " --token-file " + token + " --gantry 52 --mph 40 --wait");
    ASSERT_EQ(post.status, 0) << post.err;
    EXPECT_EQ(post.out.rfind(msg_prefix, 0), 0u) << post.out;
    const std::string shown = "sail-vsl: gantry 52 shows 40 mph in " + base + "/vsl/current.json after ";
    EXPECT_EQ(post.err.rfind(shown, 0), 0u) << post.err;
    // Right after it returns, the feed has it.
    json snap = json::parse(http("GET", base + "/vsl/current.json").body);
    int shows = -1;
    for (const auto& g : snap["gantries"])
      if (g["id"] == 52) shows = g["posted_mph"].get<int>();
    EXPECT_EQ(shows, 40);
    kill(srv.pid, SIGTERM);
    EXPECT_EQ(srv.wait(), 0);
  }
  {
    // A server that builds its snapshot once a minute: a 1 s wait fails, naming what it saw.
    Child srv({kVsl, "serve", "--db", db, "--listen", "127.0.0.1:0", "--token-file", token, "--snapshot-period", "60"}, d,
              "serve_slow");
    const int port = srv.wait_for_port();
    ASSERT_GT(port, 0) << srv.err();
    const std::string base = "http://127.0.0.1:" + std::to_string(port);
    auto post = run(kVsl + " post --url " + base + " --token-file " + token + " --gantry 52 --mph 35 --wait --wait-timeout 1");
    EXPECT_EQ(post.status, 1);
    EXPECT_EQ(post.out.rfind(msg_prefix, 0), 0u) << post.out;  // it was posted all the same
    EXPECT_EQ(post.err.rfind("sail-vsl: --wait: the posting (gantry 52, 35 mph, posted_at 20", 0), 0u) << post.err;
    const std::string tail = ") is not in " + base + "/vsl/current.json after 1 s; it shows 40 mph (posted_at 20";
    EXPECT_NE(post.err.find(tail), std::string::npos) << post.err;
    const std::string end = "): is the server building snapshots (its --snapshot-period, its log)?\n";
    EXPECT_EQ(post.err.substr(post.err.size() - end.size()), end) << post.err;
    kill(srv.pid, SIGTERM);
    EXPECT_EQ(srv.wait(), 0);
  }
}

// Postings acknowledged (201) before a SIGKILL are all in the database afterwards.
TEST(VslIntegrationDurability, EveryAcknowledgedPostingSurvivesKill9) {
  TempDir d;
  std::string db = make_db(d);
  std::string token = write_file(d, "token", "k9\n");
  chmod(token.c_str(), 0600);
  auto srv = std::make_unique<Child>(
      std::vector<std::string>{kVsl, "serve", "--db", db, "--listen", "127.0.0.1:0", "--token-file", token, "--snapshot-period", "0.2"},
      d, "serve1");
  int port = srv->wait_for_port();
  ASSERT_GT(port, 0) << srv->err();
  const std::string url = "http://127.0.0.1:" + std::to_string(port) + "/vsl/postings";

  struct Ack {
    std::int64_t id;
    int gantry, mph;
    std::string posted_at;
  };
  std::mutex m;
  std::vector<Ack> acked;
  std::atomic<bool> killed{false};
  std::atomic<int> failures_after_kill{0};
  auto poster = [&](int worker) {
    const int mphs[] = {30, 35, 40, 45, 50, 55, 60, 65, 70};
    for (int i = 0; !killed || failures_after_kill < 20; ++i) {
      const int gantry = 41 + (worker * 7 + i) % 34;
      const int mph = mphs[(worker + i) % 9];
      auto r = http("POST", url, {"Authorization: Bearer k9"}, json{{"gantry", gantry}, {"mph", mph}}.dump(), 5000);
      if (r.status == 201) {
        json j = json::parse(r.body);
        std::lock_guard lk(m);
        acked.push_back({j["postings"][0]["id"].get<std::int64_t>(), gantry, mph, j["postings"][0]["posted_at"]});
      } else if (killed) {
        ++failures_after_kill;
      }
      if (i > 100000) break;
    }
  };
  std::vector<std::thread> workers;
  for (int w = 0; w < 4; ++w) workers.emplace_back(poster, w);
  ASSERT_TRUE(wait_until([&] {
    std::lock_guard lk(m);
    return acked.size() >= 150;
  }, 60));
  kill(srv->pid, SIGKILL);  // mid-stream: the workers are still posting
  killed = true;
  EXPECT_EQ(srv->wait(), 128 + SIGKILL);
  for (auto& t : workers) t.join();

  // Restart on the same file: the server recovers the WAL and serves.
  Child again({kVsl, "serve", "--db", db, "--listen", "127.0.0.1:0", "--snapshot-period", "0.2"}, d, "serve2");
  int port2 = again.wait_for_port();
  ASSERT_GT(port2, 0) << again.err();
  EXPECT_EQ(http("GET", "http://127.0.0.1:" + std::to_string(port2) + "/healthz").status, 200);

  Store store(db);
  std::map<std::int64_t, Posting> stored;
  for (const auto& p : store.postings()) stored[p.id] = p;
  ASSERT_GE(acked.size(), 150u);
  EXPECT_GE(stored.size(), acked.size());  // postings committed but not yet acknowledged may be there too
  for (const auto& a : acked) {
    auto it = stored.find(a.id);
    ASSERT_NE(it, stored.end()) << "acknowledged posting " << a.id << " lost";
    EXPECT_EQ(it->second.gantry, a.gantry);
    EXPECT_EQ(it->second.mph, a.mph);
    EXPECT_EQ(format_iso8601(it->second.posted_at_ns), a.posted_at);
  }
  kill(again.pid, SIGTERM);
  EXPECT_EQ(again.wait(), 0);
}

}  // namespace
}  // namespace sail::vsl
