// sail-vsl: the I-24 SMART Corridor's variable-speed-limit feed as a service: a SQLite
// store of gantries and postings, an HTTP server of the 15 s snapshot, and the tools
// around it (init, post, show, replay a scenario's schedule, CSV import/export).
#include <CLI/CLI.hpp>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <cctype>
#include <memory>
#include <optional>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include <sys/stat.h>

#include "sail/cli/exit.hpp"
#include "sail/cli/numbers.hpp"
#include "sail/cli/signals.hpp"
#include "sail/vsl/server.hpp"
#include "sail/vsl/snapshot.hpp"
#include "sail/vsl/store.hpp"

using namespace sail::vsl;

namespace {

using sail::cli::UsageError;

void install_signal_handlers() {
  sail::cli::stop_on_signals({.ignore_sigpipe = true});  // a client hanging up must not kill the server
}

void log(const std::string& line) { std::fprintf(stderr, "sail-vsl: %s\n", line.c_str()); }

std::string read_file(const std::string& path) {
  if (path == "-") {
    std::stringstream ss;
    ss << std::cin.rdbuf();
    return ss.str();
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string read_token(const std::string& path) {
  std::string t = read_file(path);
  while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back()))) t.pop_back();
  while (!t.empty() && std::isspace(static_cast<unsigned char>(t.front()))) t.erase(t.begin());
  if (t.empty()) throw UsageError("token file " + path + " is empty");
  struct stat st {};
  if (stat(path.c_str(), &st) == 0 && (st.st_mode & 0077))
    log("warning: token file " + path + " is readable by others (chmod 600 it)");
  return t;
}

std::pair<std::string, int> parse_listen(const std::string& s) {
  std::string host;
  std::string port;
  if (!s.empty() && s[0] == '[') {
    auto close = s.find(']');
    if (close == std::string::npos || close + 1 >= s.size() || s[close + 1] != ':')
      throw UsageError("--listen: expected HOST:PORT or [IPV6]:PORT, got \"" + s + "\"");
    host = s.substr(1, close - 1);
    port = s.substr(close + 2);
  } else {
    auto colon = s.rfind(':');
    if (colon == std::string::npos) throw UsageError("--listen: expected HOST:PORT, got \"" + s + "\"");
    host = s.substr(0, colon);
    port = s.substr(colon + 1);
  }
  char* end = nullptr;
  long p = std::strtol(port.c_str(), &end, 10);
  if (host.empty() || port.empty() || *end || p < 0 || p > 65535)
    throw UsageError("--listen: expected HOST:PORT with a port 0..65535, got \"" + s + "\"");
  return {host, static_cast<int>(p)};
}

std::int64_t seconds_to_ns(double s) { return static_cast<std::int64_t>(s * 1e9 + 0.5); }

struct Rules {
  int min = 30, max = 70, step = 5;
  PostingRules get() const { return {min, max, step}; }
};

void add_rules(CLI::App* c, Rules& r) {
  c->add_option("--min-mph", r.min, "Lowest speed a posting may set")->capture_default_str()->check(CLI::Range(0, 200));
  c->add_option("--max-mph", r.max, "Highest speed a posting may set")->capture_default_str()->check(CLI::Range(0, 200));
  c->add_option("--step-mph", r.step, "Postings must be min-mph plus a multiple of this")->capture_default_str()->check(CLI::Range(1, 200));
}

// ---- init -------------------------------------------------------------------------
struct InitArgs {
  std::string db;
  std::string corridor = SAIL_VSL_CORRIDOR;
  int default_mph = kDefaultMph;
};

int run_init(const InitArgs& a) {
  auto gantries = parse_corridor_json(read_file(a.corridor), a.default_mph);
  Store store(a.db, StoreOptions{true, 5000});
  store.upsert_gantries(gantries);
  log("initialised " + a.db + ": schema version " + std::to_string(store.schema_version()) + ", " +
      std::to_string(gantries.size()) + " gantries from " + a.corridor + " (default " + std::to_string(a.default_mph) +
      " mph), " + std::to_string(store.posting_count()) + " postings");
  return 0;
}

// ---- serve ------------------------------------------------------------------------
struct ServeArgs {
  std::string db;
  std::string listen = "127.0.0.1:8080";
  std::string token_file;
  double period_s = 15;
  double window_s = 86400;
  std::size_t max_body = 64 * 1024;
  double read_timeout_s = 5;
  int threads = 128;
  Rules rules;
};

int run_serve(const ServeArgs& a) {
  if (!(a.period_s > 0)) throw UsageError("--snapshot-period must be above 0");
  if (!(a.window_s > 0)) throw UsageError("--window must be above 0");
  auto [host, port] = parse_listen(a.listen);
  ServerConfig cfg;
  cfg.db_path = a.db;
  cfg.host = host;
  cfg.port = port;
  if (!a.token_file.empty()) cfg.token = read_token(a.token_file);
  cfg.snapshot_period_s = a.period_s;
  cfg.window_ns = seconds_to_ns(a.window_s);
  cfg.rules = a.rules.get();
  cfg.max_body_bytes = a.max_body;
  cfg.read_timeout_s = a.read_timeout_s;
  cfg.write_timeout_s = a.read_timeout_s;
  cfg.threads = a.threads;
  install_signal_handlers();
  Server server(cfg);
  server.start();
  std::ostringstream period, window;
  period << a.period_s;
  window << a.window_s;
  log("serving http://" + (host.find(':') != std::string::npos ? "[" + host + "]" : host) + ":" +
      std::to_string(server.port()) + "/vsl/current.json from " + a.db + " (snapshot every " + period.str() +
      " s, window " + window.str() + " s, writes " + (cfg.token ? "need the bearer token" : "disabled: no --token-file") + ")");
  while (!sail::cli::stop_requested()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  log("stopping");
  server.stop();
  log("stopped");
  return 0;
}

// ---- post, replay: to the store or to a server ------------------------------------
struct Target {
  std::string db, url, token_file;
  Rules rules;
};

class Poster {
 public:
  explicit Poster(const Target& t) : t_(t) {
    if (t.db.empty() == t.url.empty()) throw UsageError("give either --db or --url");
    if (!t.db.empty()) store_ = std::make_unique<Store>(t.db);
    else {
      if (t.token_file.empty()) throw UsageError("--url needs --token-file (the server's bearer token)");
      token_ = read_token(t.token_file);
      client_ = std::make_unique<httplib::Client>(t.url);
      client_->set_connection_timeout(5, 0);
      client_->set_read_timeout(10, 0);
      client_->set_write_timeout(10, 0);
    }
  }

  // Returns the accepted postings as the JSON the server answers (or the same shape).
  std::string post(const std::vector<PostingRequest>& requests) {
    if (store_) {
      auto added = store_->append_postings(requests, wall_clock_ns(), t_.rules.get());
      std::string out = "{\"accepted\": " + std::to_string(added.size()) + ", \"postings\": [";
      for (std::size_t i = 0; i < added.size(); ++i)
        out += (i ? ", " : "") + std::string("{\"id\": ") + std::to_string(added[i].id) + ", \"gantry\": " +
               std::to_string(added[i].gantry) + ", \"mph\": " + std::to_string(added[i].mph) + ", \"posted_at\": \"" +
               format_iso8601(added[i].posted_at_ns) + "\"}";
      return out + "]}\n";
    }
    std::string body = "[";
    for (std::size_t i = 0; i < requests.size(); ++i) {
      const auto& r = requests[i];
      nlohmann_like_append(body, i, r);
    }
    body += "]";
    httplib::Headers h{{"Authorization", "Bearer " + token_}};
    auto res = client_->Post("/vsl/postings", h, body, "application/json");
    if (!res) throw std::runtime_error("POST " + t_.url + "/vsl/postings: " + httplib::to_string(res.error()));
    if (res->status == 400) throw std::invalid_argument("server refused the posting: " + res->body);
    if (res->status != 201)
      throw std::runtime_error("POST " + t_.url + "/vsl/postings: HTTP " + std::to_string(res->status) + ": " + res->body);
    return res->body;
  }

 private:
  static void nlohmann_like_append(std::string& body, std::size_t i, const PostingRequest& r) {
    auto quote = [](const std::string& s) {
      std::string o = "\"";
      for (char c : s) {
        if (c == '"' || c == '\\') o += '\\';
        if (static_cast<unsigned char>(c) < 0x20) continue;
        o += c;
      }
      return o + "\"";
    };
    body += (i ? ", " : "") + std::string("{\"gantry\": ") + std::to_string(r.gantry) + ", \"mph\": " + std::to_string(r.mph) +
            ", \"source\": " + quote(r.source) + ", \"operator\": " + quote(r.operator_name) + "}";
  }

  const Target& t_;
  std::unique_ptr<Store> store_;
  std::unique_ptr<httplib::Client> client_;
  std::string token_;
};

struct PostArgs {
  Target target;
  int gantry = 0, mph = 0;
  std::string operator_name;
  std::string source = "cli";
  bool wait = false;
  double wait_timeout_s = 60;
};

// What the served snapshot shows for one gantry: posted_mph and posted_at ("" when null).
struct Shown {
  int mph = -1;
  std::string posted_at;
};

std::optional<Shown> shown_in_feed(httplib::Client& client, int gantry) {
  auto res = client.Get("/vsl/current.json");
  if (!res || res->status != 200) return std::nullopt;  // not up yet, or a build failing: ask again
  const auto doc = nlohmann::json::parse(res->body, nullptr, false);
  if (doc.is_discarded() || !doc.contains("gantries") || !doc["gantries"].is_array()) return std::nullopt;
  for (const auto& g : doc["gantries"])
    if (g.value("id", -1) == gantry) {
      Shown s;
      s.mph = g.value("posted_mph", -1);
      if (g.contains("posted_at") && g["posted_at"].is_string()) s.posted_at = g["posted_at"].get<std::string>();
      return s;
    }
  return std::nullopt;
}

int run_post(const PostArgs& a) {
  if (a.wait && a.target.url.empty())
    throw UsageError("--wait needs --url: it polls the server's GET /vsl/current.json until the posting shows");
  Poster poster(a.target);
  const std::string accepted = poster.post({{a.gantry, a.mph, a.source, a.operator_name}});
  std::fputs(accepted.c_str(), stdout);
  std::fflush(stdout);
  if (!a.wait) {
    log("posted: the feed (GET /vsl/current.json) shows it from the server's next snapshot build, up to its "
        "--snapshot-period (15 s by default) from now; --wait waits until it does");
    return 0;
  }
  // The posting as the server stored it: the snapshot shows it when it carries this posted_at.
  const auto doc = nlohmann::json::parse(accepted, nullptr, false);
  std::string posted_at;
  if (!doc.is_discarded() && doc.contains("postings") && doc["postings"].is_array() && !doc["postings"].empty() &&
      doc["postings"][0].contains("posted_at") && doc["postings"][0]["posted_at"].is_string())
    posted_at = doc["postings"][0]["posted_at"].get<std::string>();
  if (posted_at.empty()) throw std::runtime_error("--wait: the server's answer names no posted_at: " + accepted);
  httplib::Client client(a.target.url);
  client.set_connection_timeout(5, 0);
  client.set_read_timeout(10, 0);
  const auto t0 = std::chrono::steady_clock::now();
  const auto waited = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  std::optional<Shown> last;
  while (true) {
    if (auto s = shown_in_feed(client, a.gantry)) {
      last = s;
      if (s->mph == a.mph && s->posted_at == posted_at) {
        char b[64];
        std::snprintf(b, sizeof b, "%.1f", waited());
        log("gantry " + std::to_string(a.gantry) + " shows " + std::to_string(a.mph) + " mph in " + a.target.url +
            "/vsl/current.json after " + b + " s");
        return 0;
      }
    }
    if (waited() >= a.wait_timeout_s || sail::cli::stop_requested()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::ostringstream timeout;
  timeout << a.wait_timeout_s;
  const std::string shows = last ? std::to_string(last->mph) + " mph (posted_at " +
                                       (last->posted_at.empty() ? std::string("null") : last->posted_at) + ")"
                                 : std::string("no answer with that gantry");
  throw std::runtime_error("--wait: the posting (gantry " + std::to_string(a.gantry) + ", " + std::to_string(a.mph) +
                           " mph, posted_at " + posted_at + ") is not in " + a.target.url + "/vsl/current.json after " +
                           timeout.str() + " s; it shows " + shows +
                           ": is the server building snapshots (its --snapshot-period, its log)?");
}

struct ReplayArgs {
  Target target;
  std::string schedule;
  double speed = 1;
  std::string operator_name = "replay";
};

int run_replay(const ReplayArgs& a) {
  if (!(a.speed > 0)) throw UsageError("--speed must be above 0");
  auto schedule = parse_schedule_json(read_file(a.schedule));
  Poster poster(a.target);
  install_signal_handlers();
  log("replaying " + std::to_string(schedule.size()) + " postings from " + a.schedule);
  const auto start = std::chrono::steady_clock::now();
  std::size_t i = 0, sent = 0;
  while (i < schedule.size()) {
    // Postings due at the same instant go in one request (one transaction).
    const double t = schedule[i].t_s;
    std::vector<PostingRequest> batch;
    for (; i < schedule.size() && schedule[i].t_s == t; ++i)
      batch.push_back({schedule[i].gantry, schedule[i].mph, "replay", a.operator_name});
    const auto due = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(t / a.speed));
    while (!sail::cli::stop_requested() && std::chrono::steady_clock::now() < due) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (sail::cli::stop_requested()) {
      log("interrupted after " + std::to_string(sent) + " of " + std::to_string(schedule.size()) + " postings");
      return 1;
    }
    poster.post(batch);
    sent += batch.size();
    std::ostringstream ts;
    ts << t;
    log("t=" + ts.str() + " s: posted " + std::to_string(batch.size()) + " (" + std::to_string(sent) + "/" +
        std::to_string(schedule.size()) + ")");
  }
  return 0;
}

// ---- show, import, export ---------------------------------------------------------
struct ShowArgs {
  std::string db;
  std::string format = "table";
  double window_s = 86400;
  std::string at;
};

int run_show(const ShowArgs& a) {
  Store store(a.db);
  const std::int64_t now = a.at.empty() ? wall_clock_ns() : parse_iso8601(a.at);
  Snapshot s = store.snapshot(now, seconds_to_ns(a.window_s));
  if (a.format == "json") {
    std::fputs(to_json(s).c_str(), stdout);
  } else if (a.format == "rows") {
    std::fputs(to_rows_json(s).c_str(), stdout);
  } else if (a.format == "table") {
    std::printf("snapshot at %s, window %g s, %zu gantries, %lld postings in the store\n", format_iso8601(now).c_str(),
                a.window_s, s.gantries.size(), static_cast<long long>(store.posting_count()));
    std::printf("%4s %3s %7s %7s %6s %9s  %s\n", "id", "dir", "mm", "default", "posted", "triggered", "posted_at");
    for (const auto& g : s.gantries)
      std::printf("%4d %3c %7.2f %7d %6d %9s  %s\n", g.gantry.id, g.gantry.direction, g.gantry.mile_marker, g.gantry.default_mph,
                  g.posted_mph, g.triggered ? "yes" : "no", g.posted_at_ns ? format_iso8601(*g.posted_at_ns).c_str() : "-");
  } else {
    throw UsageError("--format must be table, json or rows, got \"" + a.format + "\"");
  }
  return 0;
}

int run_import(const std::string& db, const std::string& csv, const Rules& rules) {
  auto postings = parse_postings_csv(read_file(csv));
  Store store(db);
  std::size_t n = store.import_postings(postings, rules.get());
  log("imported " + std::to_string(n) + " postings into " + db);
  return 0;
}

int run_export(const std::string& db, const std::string& out) {
  Store store(db);
  auto postings = store.postings();
  std::string csv = postings_to_csv(postings);
  if (out.empty() || out == "-") {
    std::fwrite(csv.data(), 1, csv.size(), stdout);
  } else {
    std::ofstream f(out, std::ios::binary);
    if (!(f << csv)) throw std::runtime_error("cannot write " + out);
  }
  log("exported " + std::to_string(postings.size()) + " postings");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "sail-vsl: the I-24 SMART Corridor's variable speed limit feed.\n"
      "A SQLite store (WAL) of the 67 gantries and an append-only log of postings; every 15 s a\n"
      "snapshot joins each gantry's default (70 mph) with its latest posting of the last 24 h\n"
      "and is served over HTTP (GET /vsl/current.json, /vsl/current_vsl_speeds.json for the\n"
      "original gps2vsl client, POST /vsl/postings with a bearer token, /healthz, /metrics).\n"
      "Examples:\n"
      "  sail-vsl init  --db vsl.db                      # schema + gantries from the corridor table\n"
      "  head -c 32 /dev/urandom | base64 > token; chmod 600 token\n"
      "  sail-vsl serve --db vsl.db --token-file token   # http://127.0.0.1:8080\n"
      "  sail-vsl post  --url http://127.0.0.1:8080 --token-file token --gantry 65 --mph 45 --wait\n"
      "  curl -s http://127.0.0.1:8080/vsl/current.json?direction=w\n"
      "  sail-vsl show  --db vsl.db\n"
      "  sail-vsl replay --db vsl.db --schedule vehicle_model/scenarios/step_down.json\n"
      "Exit codes: 0 success, 1 a runtime failure (database, network, server), 2 a usage error\n"
      "(bad option, bad input file, a posting the rules refuse).",
      "sail-vsl"};
  app.set_version_flag("--version", std::string("sail-vsl ") + SAIL_VERSION);
  app.require_subcommand(1);
  app.fallthrough();

  InitArgs init;
  auto* c_init = app.add_subcommand("init",
                                    "Create or migrate the database and load the gantries from the corridor table "
                                    "(re-running updates them; postings are kept)");
  c_init->add_option("--db", init.db, "SQLite database file (created when missing)")->required();
  c_init->add_option("--corridor", init.corridor, "Corridor table, format sail.i24_corridor/1")->capture_default_str()->check(CLI::ExistingFile);
  c_init->add_option("--default-mph", init.default_mph, "Each gantry's default limit")->capture_default_str();

  ServeArgs serve;
  auto* c_serve = app.add_subcommand(
      "serve",
      "Serve the snapshot over HTTP until SIGINT/SIGTERM. GET /vsl/current.json[?direction=e|w&mm_min=X&mm_max=Y] "
      "(ETag/If-None-Match, gzip), GET /vsl/current_vsl_speeds.json (rows: [2] gantry id, [9] mph), "
      "POST /vsl/postings (Authorization: Bearer TOKEN; body {\"gantry\": 65, \"mph\": 45} or a list), "
      "GET /healthz, GET /metrics");
  c_serve->add_option("--db", serve.db, "SQLite database file (made by sail-vsl init)")->required();
  c_serve->add_option("--listen", serve.listen, "HOST:PORT to bind (port 0: any free port, printed on stderr)")->capture_default_str();
  c_serve->add_option("--token-file", serve.token_file, "File holding the bearer token for POST (without it, writes are refused)");
  c_serve->add_option("--snapshot-period", serve.period_s, "Seconds between snapshot builds")
      ->capture_default_str()
      ->check(sail::cli::finite_above(0, 86400));
  c_serve->add_option("--window", serve.window_s, "Seconds a posting stays in force (the paper's T)")
      ->capture_default_str()
      ->check(sail::cli::finite_above(0, sail::cli::kMaxSeconds));
  c_serve->add_option("--max-body", serve.max_body, "Largest POST body in bytes (413 above)")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t{1}, std::size_t{1} << 30));
  c_serve->add_option("--read-timeout", serve.read_timeout_s, "Seconds a client may stall mid-request before it is dropped")
      ->capture_default_str()
      ->check(sail::cli::finite_above(0, 3600));
  c_serve->add_option("--threads", serve.threads, "Worker threads (one per open connection)")->capture_default_str()->check(CLI::Range(1, 4096));
  add_rules(c_serve, serve.rules);

  PostArgs post;
  auto* c_post = app.add_subcommand("post", "Post one speed to one gantry, into the database or through a running server");
  c_post->add_option("--db", post.target.db, "Write straight into this database");
  c_post->add_option("--url", post.target.url, "Or POST to this server (http://HOST:PORT)");
  c_post->add_option("--token-file", post.target.token_file, "Bearer token file (with --url)");
  c_post->add_option("--gantry", post.gantry, "Gantry id (eastbound 1-33, westbound 41-74)")->required();
  c_post->add_option("--mph", post.mph, "Speed to show, 30-70 in steps of 5")->required();
  c_post->add_option("--operator", post.operator_name, "Who posts it (recorded with the posting)");
  c_post->add_option("--source", post.source, "Source recorded with the posting")->capture_default_str();
  c_post->add_flag("--wait", post.wait,
                   "With --url: wait until the served snapshot (GET /vsl/current.json) shows the posting. Without it\n"
                   "post returns at once, and the feed shows the posting from the server's next snapshot build,\n"
                   "up to its --snapshot-period (15 s by default) later");
  c_post->add_option("--wait-timeout", post.wait_timeout_s, "Seconds --wait waits before it fails (exit 1)")
      ->capture_default_str()
      ->check(sail::cli::finite_above(0, 3600));
  add_rules(c_post, post.target.rules);

  ShowArgs show;
  auto* c_show = app.add_subcommand("show", "Print the snapshot the server would build now (or --at a time)");
  c_show->add_option("--db", show.db, "SQLite database file")->required();
  c_show->add_option("--format", show.format, "table, json (the served snapshot) or rows (the original shape)")->capture_default_str();
  c_show->add_option("--window", show.window_s, "Seconds a posting stays in force")
      ->capture_default_str()
      ->check(sail::cli::finite_above(0, sail::cli::kMaxSeconds));
  c_show->add_option("--at", show.at, "Snapshot time, ISO-8601 UTC (default: now)");

  ReplayArgs replay;
  auto* c_replay = app.add_subcommand(
      "replay", "Post a scenario's VSL schedule in real time (its vsl.schedule [{t_s, gantry, mph}], t_s from start)");
  c_replay->add_option("--db", replay.target.db, "Write straight into this database");
  c_replay->add_option("--url", replay.target.url, "Or POST to this server (http://HOST:PORT)");
  c_replay->add_option("--token-file", replay.target.token_file, "Bearer token file (with --url)");
  c_replay->add_option("--schedule", replay.schedule, "Scenario JSON (vehicle_model/scenarios/*.json) or a bare list")->required()->check(CLI::ExistingFile);
  c_replay->add_option("--speed", replay.speed, "Time scale: 10 = ten times faster")
      ->capture_default_str()
      ->check(sail::cli::finite_above(0, 1e6));
  c_replay->add_option("--operator", replay.operator_name, "Operator recorded with the postings")->capture_default_str();
  add_rules(c_replay, replay.target.rules);

  std::string imp_db, imp_csv;
  Rules imp_rules;
  auto* c_import = app.add_subcommand("import-postings",
                                      "Append postings from CSV (id,gantry,mph,posted_at,source,operator; id may be empty), "
                                      "all or none");
  c_import->add_option("--db", imp_db, "SQLite database file")->required();
  c_import->add_option("CSV", imp_csv, "CSV file, or - for stdin")->required();
  add_rules(c_import, imp_rules);

  std::string exp_db, exp_out;
  auto* c_export = app.add_subcommand("export-postings", "Write every posting as CSV, in id order");
  c_export->add_option("--db", exp_db, "SQLite database file")->required();
  c_export->add_option("-o,--output", exp_out, "Output file (default: stdout)");

  if (auto rc = sail::cli::parse(app, argc, argv)) return *rc;
  return sail::cli::run("sail-vsl", [&] {
    if (c_init->parsed()) return run_init(init);
    if (c_serve->parsed()) return run_serve(serve);
    if (c_post->parsed()) return run_post(post);
    if (c_show->parsed()) return run_show(show);
    if (c_replay->parsed()) return run_replay(replay);
    if (c_import->parsed()) return run_import(imp_db, imp_csv, imp_rules);
    if (c_export->parsed()) return run_export(exp_db, exp_out);
    return 2;
  });
}
