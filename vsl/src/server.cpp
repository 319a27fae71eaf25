#include "sail/vsl/server.hpp"

#include <httplib.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>
#include <zlib.h>

#include <array>
#include <cctype>
#include <cstdlib>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <cerrno>
#include <mutex>
#include <thread>

#include "json_text.hpp"
#include "sail/vsl/store.hpp"

namespace sail::vsl {

std::int64_t wall_clock_ns() {
  auto us = std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  return static_cast<std::int64_t>(us) * 1000;
}

namespace {

// Not "application/json" exactly: cpp-httplib compresses that type by itself (and
// prefers brotli), per request; we serve bytes compressed once per snapshot instead.
constexpr const char* kJsonType = "application/json; charset=utf-8";

std::string gzip(const std::string& in) {
  z_stream zs{};
  if (deflateInit2(&zs, Z_BEST_COMPRESSION, Z_DEFLATED, 15 + 16, 9, Z_DEFAULT_STRATEGY) != Z_OK)
    throw std::runtime_error("gzip: deflateInit2 failed");
  std::string out(deflateBound(&zs, static_cast<uLong>(in.size())), '\0');
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  zs.avail_in = static_cast<uInt>(in.size());
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(out.size());
  int rc = deflate(&zs, Z_FINISH);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  if (rc != Z_STREAM_END) throw std::runtime_error("gzip: deflate failed");
  return out;
}

// A strong ETag: the body's 64-bit FNV-1a hash (a different tag per encoding, as
// strong validators must be byte-exact).
std::string etag_of(const std::string& body, const char* suffix) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : body) h = (h ^ c) * 1099511628211ull;
  char buf[40];
  std::snprintf(buf, sizeof buf, "\"%016llx%s\"", static_cast<unsigned long long>(h), suffix);
  return buf;
}

// One representation of a document: identity and gzip bytes with their tags.
struct Representation {
  std::string body, body_gz, etag, etag_gz;
  static Representation of(std::string body) {
    Representation r;
    r.body_gz = gzip(body);
    r.etag = etag_of(body, "");
    r.etag_gz = etag_of(body, "-gz");
    r.body = std::move(body);
    return r;
  }
};

struct Cached {
  Snapshot snapshot;
  Representation json, rows;
  std::chrono::steady_clock::time_point built_at;
  double build_s = 0;
};

std::string error_json(const std::string& message) {
  std::string out = "{\"error\": ";
  detail::append_string(out, message);
  out += "}\n";
  return out;
}

void send_error(httplib::Response& res, int status, const std::string& message) {
  res.status = status;
  res.set_content(error_json(message), kJsonType);
}

std::string trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return std::string(s);
}

std::vector<std::string> split_list(const std::string& header) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start <= header.size()) {
    std::size_t comma = header.find(',', start);
    if (comma == std::string::npos) comma = header.size();
    std::string item = trim(std::string_view(header).substr(start, comma - start));
    if (!item.empty()) out.push_back(item);
    start = comma + 1;
  }
  return out;
}

// True when Accept-Encoding names gzip (or *) without q=0.
bool accepts_gzip(const std::string& header) {
  for (const auto& item : split_list(header)) {
    std::string coding = item.substr(0, item.find(';'));
    coding = trim(coding);
    for (auto& c : coding) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (coding != "gzip" && coding != "x-gzip" && coding != "*") continue;
    auto q = item.find("q=");
    if (q != std::string::npos && std::strtod(item.c_str() + q + 2, nullptr) <= 0) continue;
    return true;
  }
  return false;
}

// If-None-Match uses weak comparison (RFC 9110 13.1.2): W/ prefixes are ignored.
bool none_match_hits(const std::string& header, const Representation& r) {
  for (auto tag : split_list(header)) {
    if (tag == "*") return true;
    if (tag.rfind("W/", 0) == 0) tag = tag.substr(2);
    if (tag == r.etag || tag == r.etag_gz) return true;
  }
  return false;
}

bool equal_constant_time(const std::string& a, const std::string& b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  const std::string& x = a.size() == b.size() ? a : b;
  for (std::size_t i = 0; i < x.size(); ++i) diff |= static_cast<unsigned char>(x[i] ^ b[i]);
  return diff == 0;
}

// One connection's socket as httplib's Stream: reads buffered (httplib's request-line
// reader asks for one byte at a time), each read and write bounded by its timeout.
class ConnectionStream final : public httplib::Stream {
 public:
  ConnectionStream(int sock, int read_timeout_ms, int write_timeout_ms)
      : sock_(sock), read_ms_(read_timeout_ms), write_ms_(write_timeout_ms) {}
  bool is_readable() const override { return buffered() > 0 || wait(POLLIN, read_ms_); }
  bool is_writable() const override { return wait(POLLOUT, write_ms_); }
  ssize_t read(char* ptr, std::size_t size) override {
    if (buffered() == 0) {
      if (!wait(POLLIN, read_ms_)) return -1;
      ssize_t n;
      do n = ::recv(sock_, buf_, sizeof buf_, 0);
      while (n < 0 && errno == EINTR);
      if (n <= 0) return n;
      begin_ = 0;
      end_ = static_cast<std::size_t>(n);
    }
    if (in_head_ && head_bytes_ >= kMaxHeadBytes) {
      head_too_long_ = true;
      return -1;
    }
    std::size_t n = std::min(size, buffered());
    if (in_head_) n = std::min(n, kMaxHeadBytes - head_bytes_);
    std::memcpy(ptr, buf_ + begin_, n);
    begin_ += n;
    if (in_head_) {
      head_bytes_ += n;
      for (std::size_t i = 0; i < n && in_head_; ++i) {
        tail_ = (tail_ << 8) | static_cast<unsigned char>(ptr[i]);
        if ((tail_ & 0xffffffffu) == 0x0d0a0d0au) in_head_ = false;  // the blank line after the headers
      }
    }
    return static_cast<ssize_t>(n);
  }
  // httplib 0.11 reads a request line or header line of any length into memory; the
  // stream refuses to deliver more than kMaxHeadBytes before a request's blank line.
  static constexpr std::size_t kMaxHeadBytes = 32 * 1024;
  void start_request() {
    in_head_ = true;
    head_bytes_ = 0;
    tail_ = 0;
  }
  bool head_too_long() const { return head_too_long_; }
  ssize_t write(const char* ptr, std::size_t size) override {
    if (!wait(POLLOUT, write_ms_)) return -1;
    ssize_t n;
    do n = ::send(sock_, ptr, size, MSG_NOSIGNAL);
    while (n < 0 && errno == EINTR);
    return n;
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override { address(true, ip, port); }
  void get_local_ip_and_port(std::string& ip, int& port) const override { address(false, ip, port); }
  socket_t socket() const override { return sock_; }
  std::size_t buffered() const { return end_ - begin_; }
  // Waits up to timeout_ms for the next request's first bytes (false: idle or closed).
  bool wait_request(int timeout_ms, const std::atomic<socket_t>& listening) const {
    if (buffered() > 0) return true;
    auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (listening != INVALID_SOCKET) {
      pollfd p{sock_, POLLIN, 0};
      int rc = ::poll(&p, 1, 50);  // wakes to notice the server stopping
      if (rc > 0) return true;
      if (rc < 0 && errno != EINTR) return false;
      if (std::chrono::steady_clock::now() >= end) return false;
    }
    return false;
  }

 private:
  bool wait(short events, int timeout_ms) const {
    pollfd p{sock_, events, 0};
    int rc;
    do rc = ::poll(&p, 1, timeout_ms);
    while (rc < 0 && errno == EINTR);
    return rc > 0 && !(p.revents & (POLLERR | POLLNVAL)) && (p.revents & (events | POLLHUP));
  }
  void address(bool peer, std::string& ip, int& port) const {
    sockaddr_storage a{};
    socklen_t len = sizeof a;
    int rc = peer ? getpeername(sock_, reinterpret_cast<sockaddr*>(&a), &len) : getsockname(sock_, reinterpret_cast<sockaddr*>(&a), &len);
    if (rc != 0) return;
    char host[NI_MAXHOST], serv[NI_MAXSERV];
    if (getnameinfo(reinterpret_cast<sockaddr*>(&a), len, host, sizeof host, serv, sizeof serv, NI_NUMERICHOST | NI_NUMERICSERV) != 0) return;
    ip = host;
    port = std::atoi(serv);
  }
  int sock_;
  int read_ms_, write_ms_;
  char buf_[4096];
  std::size_t begin_ = 0, end_ = 0;
  bool in_head_ = true, head_too_long_ = false;
  std::size_t head_bytes_ = 0;
  std::uint32_t tail_ = 0;  // the last four bytes of the head
};

// httplib's server with its keep-alive loop replaced by ours, for one thing the library
// cannot do: close a connection after a response without reading the rest of the
// request. A POST refused before its body (401, 403, 413) answers and closes, rather
// than drain a body of any size or read it as the next request.
class HttpServer final : public httplib::Server {
 public:
  // Set by a handler on the worker thread that runs the connection.
  static void close_after_response() { close_after_response_ = true; }

 private:
  static int ms(time_t s, time_t us) { return static_cast<int>(s * 1000 + us / 1000); }
  bool process_and_close_socket(socket_t sock) override {
    ConnectionStream strm(sock, ms(read_timeout_sec_, read_timeout_usec_), ms(write_timeout_sec_, write_timeout_usec_));
    bool ret = false;
    std::size_t count = keep_alive_max_count_;
    while (svr_sock_ != INVALID_SOCKET && count > 0 && strm.wait_request(ms(keep_alive_timeout_sec_, 0), svr_sock_)) {
      close_after_response_ = false;
      strm.start_request();
      bool connection_closed = false;
      ret = process_request(strm, count == 1, connection_closed, nullptr);
      if (strm.head_too_long()) close_after_response_ = true;
      if (!ret || connection_closed || close_after_response_) break;
      --count;
    }
    if (close_after_response_) linger(sock);
    close_after_response_ = false;
    ::shutdown(sock, SHUT_RDWR);
    ::close(sock);
    return ret;
  }
  // After a refusal: send our FIN, then read and discard what the client still sends,
  // for a bounded time and byte count, so a client busy sending its body reads the
  // answer before the close (closing on unread data sends a RST, which may make the
  // client's kernel discard the answer). Nothing is kept.
  static void linger(int sock) {
    ::shutdown(sock, SHUT_WR);
    auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(kLingerMs);
    std::size_t discarded = 0;
    char buf[4096];
    while (discarded < kLingerBytes) {
      auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now()).count();
      if (left <= 0) break;
      pollfd p{sock, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left)) <= 0) break;
      ssize_t n = ::recv(sock, buf, sizeof buf, 0);
      if (n <= 0) break;
      discarded += static_cast<std::size_t>(n);
    }
  }
  static constexpr int kLingerMs = 1000;
  static constexpr std::size_t kLingerBytes = 256 * 1024;
  static inline thread_local bool close_after_response_ = false;
};

enum Endpoint { kCurrent, kRows, kPostings, kHealthz, kMetrics, kOther, kEndpoints };
constexpr const char* kEndpointNames[] = {"current", "rows", "postings", "healthz", "metrics", "other"};
constexpr int kCodes[] = {200, 201, 304, 400, 401, 403, 404, 405, 413, 414, 415, 500, 503};
constexpr std::size_t kCodeSlots = std::size(kCodes) + 1;  // + "other"

Endpoint endpoint_of(const std::string& path) {
  if (path == "/vsl/current.json") return kCurrent;
  if (path == "/vsl/current_vsl_speeds.json") return kRows;
  if (path == "/vsl/postings") return kPostings;
  if (path == "/healthz") return kHealthz;
  if (path == "/metrics") return kMetrics;
  return kOther;
}

std::size_t code_slot(int status) {
  for (std::size_t i = 0; i < std::size(kCodes); ++i)
    if (kCodes[i] == status) return i;
  return std::size(kCodes);
}

std::string seconds_text(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", s);
  return buf;
}

}  // namespace

struct Server::Impl {
  ServerConfig cfg;
  Store writer;
  Store reader;
  std::mutex writer_mutex;
  HttpServer http;
  std::thread listener, builder;
  int bound_port = -1;
  std::atomic<bool> listener_done{false};

  // The served snapshot. Swapped under a mutex with a generation counter; each worker
  // thread keeps its own copy of the pointer and re-reads it only when the generation
  // moved, so the hot path is one relaxed atomic load. (std::atomic<shared_ptr> spins
  // on a lock bit in libstdc++ 12: with 64 busy workers on 2 cores a preempted holder
  // made others spin for whole time slices, hundreds of ms at p99.)
  const std::uint64_t server_id = next_server_id++;
  std::mutex current_mutex;
  std::shared_ptr<const Cached> current_ptr;
  std::atomic<std::uint64_t> generation{0};
  static inline std::atomic<std::uint64_t> next_server_id{1};

  // Valid until this thread's next call (the thread-local copy keeps it alive).
  const Cached& load_current() {
    struct Seen {
      std::uint64_t server = 0, generation = 0;
      std::shared_ptr<const Cached> snapshot;
    };
    thread_local Seen seen;
    const std::uint64_t g = generation.load(std::memory_order_acquire);
    if (seen.server != server_id || seen.generation != g || !seen.snapshot) {
      std::lock_guard lk(current_mutex);
      seen.snapshot = current_ptr;
      seen.generation = generation.load(std::memory_order_relaxed);
      seen.server = server_id;
    }
    return *seen.snapshot;
  }
  void store_current(std::shared_ptr<const Cached> c) {
    std::lock_guard lk(current_mutex);
    current_ptr = std::move(c);
    generation.fetch_add(1, std::memory_order_release);
  }
  std::mutex state_mutex;  // last_error, stop flags
  std::condition_variable state_cv;
  bool stopping = false, stopped = false, started = false;
  std::string last_error;
  std::atomic<std::uint64_t> builds_ok{0}, builds_failed{0}, postings_accepted{0};
  std::array<std::array<std::atomic<std::uint64_t>, kCodeSlots>, kEndpoints> requests{};

  explicit Impl(ServerConfig c)
      : cfg(std::move(c)), writer(cfg.db_path, StoreOptions{false, cfg.busy_timeout_ms}), reader(cfg.db_path, StoreOptions{false, 1000}) {
    if (!cfg.clock) cfg.clock = wall_clock_ns;
    if (!cfg.log) cfg.log = [](const std::string& line) { std::fprintf(stderr, "sail-vsl: %s\n", line.c_str()); };
    rebuild(true);
    routes();
  }

  // Builds, serialises and compresses a snapshot and swaps it in. On failure the last
  // good snapshot stays (its age grows; /healthz and /metrics say so).
  void rebuild(bool first) {
    auto t0 = std::chrono::steady_clock::now();
    try {
      auto c = std::make_shared<Cached>();
      c->snapshot = reader.snapshot(cfg.clock(), cfg.window_ns);
      c->json = Representation::of(to_json(c->snapshot));
      c->rows = Representation::of(to_rows_json(c->snapshot));
      c->built_at = std::chrono::steady_clock::now();
      c->build_s = std::chrono::duration<double>(c->built_at - t0).count();
      store_current(std::move(c));
      ++builds_ok;
      std::lock_guard lk(state_mutex);
      if (!last_error.empty()) cfg.log("snapshot build recovered");
      last_error.clear();
    } catch (const std::exception& e) {
      if (first) throw;
      ++builds_failed;
      std::lock_guard lk(state_mutex);
      last_error = e.what();
      cfg.log(std::string("snapshot build failed, serving the last good one: ") + e.what());
    }
  }

  void build_loop() {
    auto period = std::chrono::duration<double>(cfg.snapshot_period_s);
    auto next = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::unique_lock lk(state_mutex);
    while (!stopping) {
      if (state_cv.wait_until(lk, next, [&] { return stopping; })) break;
      lk.unlock();
      rebuild(false);
      next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      auto now = std::chrono::steady_clock::now();
      if (next < now) next = now;  // a slow build does not cause a burst of catch-up builds
      lk.lock();
    }
  }

  double age_s(const Cached& c) const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - c.built_at).count();
  }
  bool stale(const Cached& c) const { return age_s(c) > 3 * cfg.snapshot_period_s + 1; }

  void serve_document(const httplib::Request& req, httplib::Response& res, bool rows) {
    const Cached* c = &load_current();
    res.set_header("Cache-Control", "no-cache");  // revalidate every time: a speed limit must not be served stale
    res.set_header("Vary", "Accept-Encoding");
    res.set_header("X-Snapshot-Age-S", seconds_text(age_s(*c)));
    Representation subset;
    const Representation* rep = rows ? &c->rows : &c->json;
    if (!req.params.empty()) {
      std::vector<std::pair<std::string, std::string>> params(req.params.begin(), req.params.end());
      SubsetFilter f;
      try {
        f = parse_subset_filter(params);
      } catch (const std::invalid_argument& e) {
        return send_error(res, 400, e.what());
      }
      Snapshot s = filter_snapshot(c->snapshot, f);
      subset = Representation::of(rows ? to_rows_json(s) : to_json(s));
      rep = &subset;
    }
    bool gz = accepts_gzip(req.get_header_value("Accept-Encoding"));
    res.set_header("ETag", gz ? rep->etag_gz : rep->etag);
    if (req.has_header("If-None-Match") && none_match_hits(req.get_header_value("If-None-Match"), *rep)) {
      res.status = 304;
      return;
    }
    if (gz) res.set_header("Content-Encoding", "gzip");
    res.set_content(gz ? rep->body_gz : rep->body, kJsonType);
  }

  // Answers `status` and closes the connection without reading the rest of the body.
  void refuse(httplib::Response& res, int status, const std::string& message) {
    HttpServer::close_after_response();
    res.set_header("Connection", "close");
    send_error(res, status, message);
  }

  std::string body_too_large() const { return "request body larger than " + std::to_string(cfg.max_body_bytes) + " bytes"; }

  // The token check, on the headers alone (before any of the body is read).
  bool authorised(const httplib::Request& req, httplib::Response& res) {
    if (!cfg.token) {
      refuse(res, 403, "writes are disabled: the server was started without --token-file");
      return false;
    }
    const std::string auth = req.get_header_value("Authorization");
    if (auth.rfind("Bearer ", 0) != 0) {
      res.set_header("WWW-Authenticate", "Bearer realm=\"sail-vsl\"");
      refuse(res, 401, "missing bearer token (Authorization: Bearer <token>)");
      return false;
    }
    if (!equal_constant_time(trim(auth.substr(7)), *cfg.token)) {
      res.set_header("WWW-Authenticate", "Bearer realm=\"sail-vsl\", error=\"invalid_token\"");
      refuse(res, 401, "wrong bearer token");
      return false;
    }
    return true;
  }

  // Reads the body as it streams (Content-Length, chunked, or until EOF; decoded when
  // Content-Encoding says gzip), never holding more than max_body_bytes of it.
  std::optional<std::string> read_body(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader& reader) {
    const std::size_t max = cfg.max_body_bytes;
    if (req.has_header("Content-Length")) {
      const std::string v = req.get_header_value("Content-Length");
      char* end = nullptr;
      errno = 0;
      unsigned long long len = std::strtoull(v.c_str(), &end, 10);
      if (v.empty() || *end != '\0' || v[0] == '-' || errno == ERANGE) {
        refuse(res, 400, "bad Content-Length \"" + v + "\"");
        return std::nullopt;
      }
      if (len > max) {
        refuse(res, 413, body_too_large());
        return std::nullopt;
      }
    }
    // httplib would hand a multipart body to a form parser we do not give it.
    if (req.is_multipart_form_data()) {
      refuse(res, 415, "expected a JSON body, got Content-Type \"" + req.get_header_value("Content-Type") + "\"");
      return std::nullopt;
    }
    std::string body;
    bool too_large = false;
    bool ok = reader([&](const char* data, std::size_t n) {
      if (n > max - body.size()) {
        too_large = true;
        return false;
      }
      body.append(data, n);
      return true;
    });
    if (too_large) {
      refuse(res, 413, body_too_large());
      return std::nullopt;
    }
    if (!ok) {
      if (res.status == 415) refuse(res, 415, "unsupported Content-Encoding \"" + req.get_header_value("Content-Encoding") + "\"");
      else refuse(res, 400, "could not read the request body (bad chunked encoding, or the client stopped sending)");
      return std::nullopt;
    }
    return body;
  }

  void post_postings(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader& reader) {
    if (!authorised(req, res)) return;
    auto body = read_body(req, res, reader);
    if (!body) return;
    std::vector<Posting> added;
    try {
      auto requests = parse_postings_json(*body);
      std::lock_guard lk(writer_mutex);
      added = writer.append_postings(requests, cfg.clock(), cfg.rules);
    } catch (const std::invalid_argument& e) {
      return send_error(res, 400, e.what());
    } catch (const StoreError& e) {
      return send_error(res, 503, std::string("store unavailable: ") + e.what());
    }
    postings_accepted += added.size();
    std::string out = "{\"accepted\": " + std::to_string(added.size()) + ", \"postings\": [";
    for (std::size_t i = 0; i < added.size(); ++i) {
      const auto& p = added[i];
      out += i ? ", " : "";
      out += "{\"id\": " + std::to_string(p.id) + ", \"gantry\": " + std::to_string(p.gantry) +
             ", \"mph\": " + std::to_string(p.mph) + ", \"posted_at\": ";
      detail::append_string(out, format_iso8601(p.posted_at_ns));
      out += ", \"source\": ";
      detail::append_string(out, p.source);
      out += ", \"operator\": ";
      detail::append_string(out, p.operator_name);
      out += "}";
    }
    out += "]}\n";
    res.status = 201;
    res.set_content(out, kJsonType);
  }

  void healthz(httplib::Response& res) {
    const Cached* c = &load_current();
    std::string err;
    {
      std::lock_guard lk(state_mutex);
      err = last_error;
    }
    const double age = age_s(*c);
    const bool is_stale = stale(*c);
    std::string out = "{";
    if (is_stale) {
      out += "\"error\": ";
      detail::append_string(out, "snapshot is " + seconds_text(age) + " s old" + (err.empty() ? "" : "; last build failed: " + err));
      out += ", ";
    }
    out += "\"status\": ";
    out += is_stale ? "\"stale\"" : "\"ok\"";
    out += ", \"generated_at\": ";
    detail::append_string(out, format_iso8601(c->snapshot.generated_at_ns));
    out += ", \"snapshot_age_s\": " + seconds_text(age);
    out += ", \"gantries\": " + std::to_string(c->snapshot.gantries.size());
    out += ", \"last_build_error\": ";
    if (err.empty()) out += "null";
    else detail::append_string(out, err);
    out += "}\n";
    res.status = is_stale ? 503 : 200;
    res.set_header("Cache-Control", "no-store");
    res.set_content(out, kJsonType);
  }

  void metrics(httplib::Response& res) {
    const Cached* c = &load_current();
    std::string out;
    out += "# HELP sail_vsl_requests_total HTTP requests answered, by endpoint and status code.\n";
    out += "# TYPE sail_vsl_requests_total counter\n";
    for (int e = 0; e < kEndpoints; ++e)
      for (std::size_t k = 0; k < kCodeSlots; ++k) {
        auto n = requests[e][k].load();
        if (!n) continue;
        out += "sail_vsl_requests_total{endpoint=\"" + std::string(kEndpointNames[e]) + "\",code=\"" +
               (k < std::size(kCodes) ? std::to_string(kCodes[k]) : std::string("other")) + "\"} " + std::to_string(n) + "\n";
      }
    out += "# HELP sail_vsl_snapshot_age_seconds Age of the snapshot being served.\n";
    out += "# TYPE sail_vsl_snapshot_age_seconds gauge\n";
    out += "sail_vsl_snapshot_age_seconds " + seconds_text(age_s(*c)) + "\n";
    out += "# HELP sail_vsl_snapshot_build_seconds Time the served snapshot took to build, serialise and compress.\n";
    out += "# TYPE sail_vsl_snapshot_build_seconds gauge\n";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6f", c->build_s);
    out += std::string("sail_vsl_snapshot_build_seconds ") + buf + "\n";
    out += "# HELP sail_vsl_snapshot_builds_total Snapshot builds, by result.\n";
    out += "# TYPE sail_vsl_snapshot_builds_total counter\n";
    out += "sail_vsl_snapshot_builds_total{result=\"ok\"} " + std::to_string(builds_ok.load()) + "\n";
    out += "sail_vsl_snapshot_builds_total{result=\"failed\"} " + std::to_string(builds_failed.load()) + "\n";
    out += "# HELP sail_vsl_snapshot_bytes Size of the served snapshot, by encoding.\n";
    out += "# TYPE sail_vsl_snapshot_bytes gauge\n";
    out += "sail_vsl_snapshot_bytes{encoding=\"identity\"} " + std::to_string(c->json.body.size()) + "\n";
    out += "sail_vsl_snapshot_bytes{encoding=\"gzip\"} " + std::to_string(c->json.body_gz.size()) + "\n";
    out += "# HELP sail_vsl_snapshot_gantries Gantries in the served snapshot.\n";
    out += "# TYPE sail_vsl_snapshot_gantries gauge\n";
    out += "sail_vsl_snapshot_gantries " + std::to_string(c->snapshot.gantries.size()) + "\n";
    out += "# HELP sail_vsl_postings_accepted_total Postings accepted over HTTP since start.\n";
    out += "# TYPE sail_vsl_postings_accepted_total counter\n";
    out += "sail_vsl_postings_accepted_total " + std::to_string(postings_accepted.load()) + "\n";
    res.set_header("Cache-Control", "no-store");
    res.set_content(out, "text/plain; version=0.0.4");
  }

  void routes() {
    auto to_us = [](double s) { return std::pair<time_t, time_t>(static_cast<time_t>(s), static_cast<time_t>((s - static_cast<time_t>(s)) * 1e6)); };
    auto [rs, rus] = to_us(cfg.read_timeout_s);
    auto [ws, wus] = to_us(cfg.write_timeout_s);
    http.set_read_timeout(rs, rus);
    http.set_write_timeout(ws, wus);
    http.set_keep_alive_timeout(std::max<time_t>(1, static_cast<time_t>(cfg.keep_alive_timeout_s)));
    http.set_keep_alive_max_count(100000);
    http.set_payload_max_length(cfg.max_body_bytes);
    http.set_tcp_nodelay(true);
    // SO_REUSEADDR only: httplib's default adds SO_REUSEPORT, which lets a second server
    // bind the same port and silently share its traffic.
    http.set_socket_options([](int sock) {
      int yes = 1;
      setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    });
    const int threads = std::max(2, cfg.threads);
    http.new_task_queue = [threads] { return new httplib::ThreadPool(static_cast<std::size_t>(threads)); };

    http.Get("/vsl/current.json", [this](const httplib::Request& q, httplib::Response& r) { serve_document(q, r, false); });
    http.Get("/vsl/current_vsl_speeds.json", [this](const httplib::Request& q, httplib::Response& r) { serve_document(q, r, true); });
    // With a content reader, so the handler runs on the headers and reads the body itself.
    http.Post("/vsl/postings", [this](const httplib::Request& q, httplib::Response& r, const httplib::ContentReader& reader) {
      post_postings(q, r, reader);
    });
    http.Get("/healthz", [this](const httplib::Request&, httplib::Response& r) { healthz(r); });
    http.Get("/metrics", [this](const httplib::Request&, httplib::Response& r) { metrics(r); });
    // httplib reads the whole body of any request that may have one (POST, PUT, PATCH,
    // DELETE: chunked without limit) before it finds there is no route for it. Only POST
    // /vsl/postings takes a body; every other such request is answered on its headers.
    http.set_pre_routing_handler([this](const httplib::Request& q, httplib::Response& r) {
      if (q.method == "POST" && q.path == "/vsl/postings") return httplib::Server::HandlerResponse::Unhandled;
      const bool body = q.has_header("Transfer-Encoding") || (q.has_header("Content-Length") && q.get_header_value("Content-Length") != "0");
      if (q.method == "GET" || q.method == "HEAD" || q.method == "OPTIONS") {
        if (!body) return httplib::Server::HandlerResponse::Unhandled;
        refuse(r, 400, q.method + " requests take no body");
        return httplib::Server::HandlerResponse::Handled;
      }
      refuse(r, 404, "no such endpoint: " + q.method + " " + q.path);
      return httplib::Server::HandlerResponse::Handled;
    });
    // "Expect: 100-continue": refuse with the final status instead of inviting the body.
    http.set_expect_100_continue_handler([this](const httplib::Request& q, httplib::Response& r) {
      if (q.method != "POST" || q.path != "/vsl/postings") return 100;
      if (!authorised(q, r)) return r.status;
      if (q.has_header("Content-Length") && std::strtoull(q.get_header_value("Content-Length").c_str(), nullptr, 10) > cfg.max_body_bytes) {
        refuse(r, 413, body_too_large());
        return 413;
      }
      return 100;
    });
    const std::size_t max_body = cfg.max_body_bytes;
    // Errors the library answers itself (no route, body too large, bad request) get the
    // same JSON body as ours.
    http.set_error_handler([max_body](const httplib::Request& q, httplib::Response& r) {
      if (!r.body.empty()) return;
      std::string m;
      switch (r.status) {
        case 404: m = "no such endpoint: " + q.method + " " + q.path; break;
        case 413: m = "request body larger than " + std::to_string(max_body) + " bytes"; break;
        case 414: m = "request target too long"; break;
        case 400: m = "bad request"; break;
        default: m = "HTTP status " + std::to_string(r.status);
      }
      r.set_content(error_json(m), kJsonType);
    });
    http.set_exception_handler([this](const httplib::Request&, httplib::Response& r, std::exception_ptr ep) {
      std::string m = "internal error";
      try {
        if (ep) std::rethrow_exception(ep);
      } catch (const std::exception& e) {
        m = std::string("internal error: ") + e.what();
      } catch (...) {
      }
      cfg.log(m);
      send_error(r, 500, m);
    });
    // Counted before the response is written (the logger runs after), so a client that
    // reads /metrics right after an answer sees that answer counted.
    http.set_post_routing_handler([this](const httplib::Request& q, httplib::Response& r) {
      ++requests[endpoint_of(q.path)][code_slot(r.status)];
    });
  }
};

Server::Server(ServerConfig config) : impl_(std::make_unique<Impl>(std::move(config))) {}

Server::~Server() { stop(); }

void Server::start() {
  Impl& m = *impl_;
  if (m.started) return;
  if (m.cfg.port == 0) {
    m.bound_port = m.http.bind_to_any_port(m.cfg.host);
  } else {
    m.bound_port = m.http.bind_to_port(m.cfg.host, m.cfg.port) ? m.cfg.port : -1;
  }
  if (m.bound_port < 0) throw std::runtime_error("cannot listen on " + m.cfg.host + ":" + std::to_string(m.cfg.port));
  m.started = true;
  m.listener = std::thread([&m] {
    m.http.listen_after_bind();
    m.listener_done = true;
  });
  m.builder = std::thread([&m] { m.build_loop(); });
  // httplib's stop() does nothing until the listener runs: wait, so stop() always works.
  while (!m.http.is_running() && !m.listener_done) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

int Server::port() const { return impl_->bound_port; }

void Server::stop() {
  Impl& m = *impl_;
  {
    std::lock_guard lk(m.state_mutex);
    if (m.stopped) return;
    m.stopping = true;
  }
  m.state_cv.notify_all();
  if (m.started) {
    m.http.stop();
    if (m.listener.joinable()) m.listener.join();
    if (m.builder.joinable()) m.builder.join();
  }
  {
    std::lock_guard lk(m.state_mutex);
    m.stopped = true;
  }
  m.state_cv.notify_all();
}

void Server::wait() {
  Impl& m = *impl_;
  std::unique_lock lk(m.state_mutex);
  m.state_cv.wait(lk, [&] { return m.stopped; });
}

}  // namespace sail::vsl
