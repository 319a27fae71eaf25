// The VSL feed over HTTP (the paper's pipeline stage 3): a snapshot rebuilt from the
// store every period on its own thread, serialised and gzip-compressed once, kept in
// memory and swapped atomically, so a GET is a pointer copy and a write of ready bytes.
//
//   GET  /vsl/current.json            the snapshot (?direction=w&mm_min=..&mm_max=..)
//   GET  /vsl/current_vsl_speeds.json the original array-of-rows shape (same filters)
//   POST /vsl/postings                one posting or a list (bearer token)
//   GET  /healthz                     {"status": "ok"|"stale", snapshot age, last error}
//   GET  /metrics                     Prometheus text: requests, snapshot age, build time
//
// Every error is a JSON body {"error": "..."}.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "sail/vsl/snapshot.hpp"

namespace sail::vsl {

struct ServerConfig {
  std::string db_path;
  std::string host = "127.0.0.1";  // loopback unless told otherwise
  int port = 8080;                 // 0: an ephemeral port (read it back with Server::port())
  std::optional<std::string> token;  // bearer token for POST; without one, writes are refused
  double snapshot_period_s = 15;
  std::int64_t window_ns = kDefaultWindowNs;
  PostingRules rules;
  std::size_t max_body_bytes = 64 * 1024;
  // Per-read/per-write socket timeouts: a client that stops sending mid-request (slow
  // loris) is dropped after read_timeout_s; idle keep-alive connections after
  // keep_alive_timeout_s.
  double read_timeout_s = 5;
  double write_timeout_s = 5;
  double keep_alive_timeout_s = 5;
  // Worker threads: cpp-httplib gives each connection a worker while it lives, so this
  // bounds concurrent connections (64 benchmark connections and a few slow clients).
  int threads = 128;
  // How long a POST waits for another writer's lock before answering 503.
  int busy_timeout_ms = 5000;
  // Wall clock (ns since the Unix epoch); tests may replace it.
  std::function<std::int64_t()> clock;
  // Where log lines go (default: stderr, "sail-vsl: " prefixed).
  std::function<void(const std::string&)> log;
};

class Server {
 public:
  // Opens the store (two connections: writer and snapshot reader) and builds the first
  // snapshot; throws StoreError when that fails (there would be nothing to serve).
  explicit Server(ServerConfig config);
  ~Server();  // stop()s
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  // Binds and serves on background threads; throws std::runtime_error
  // `cannot listen on 127.0.0.1:8080` when the address is taken or bad.
  void start();
  int port() const;
  // Stops accepting, finishes in-flight requests, joins the threads. Idempotent.
  void stop();
  // Blocks until stop() has been called (from another thread or a signal watcher).
  void wait();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The wall clock the server uses by default, ns since the Unix epoch, truncated to
// microseconds so posted_at prints with at most 6 fraction digits.
std::int64_t wall_clock_ns();

}  // namespace sail::vsl
