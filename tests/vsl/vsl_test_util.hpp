// Helpers for the VSL feed's integration tests: HTTP over libcurl, a fresh database with
// the project's gantries, child processes, raw sockets, waiting with a deadline.
#pragma once

#include <arpa/inet.h>
#include <curl/curl.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <chrono>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "test_support.hpp"
#include "sail/vsl/snapshot.hpp"
#include "sail/vsl/store.hpp"

namespace sail::vsl::test {

// One second and the tests' epoch, 2026-12-12T09:00:00Z, in the feed's nanoseconds.
inline constexpr std::int64_t kS = kNsPerSecond;
inline constexpr std::int64_t kT0 = 1797066000 * kS;

using sail::test::bin;
using sail::test::slurp;
using sail::test::source;
using sail::test::TempDir;

struct HttpResult {
  long status = 0;  // 0: no response (connection failed)
  std::string error;
  std::map<std::string, std::string> headers;  // names lower-cased
  std::string body;                            // as received (not decoded)
  std::string header(const std::string& name) const {
    auto it = headers.find(name);
    return it == headers.end() ? "" : it->second;
  }
};

namespace detail {
inline std::size_t on_body(char* p, std::size_t size, std::size_t n, void* user) {
  static_cast<std::string*>(user)->append(p, size * n);
  return size * n;
}
inline std::size_t on_header(char* p, std::size_t size, std::size_t n, void* user) {
  std::string line(p, size * n);
  auto colon = line.find(':');
  if (colon != std::string::npos) {
    std::string name = line.substr(0, colon);
    for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    std::string value = line.substr(colon + 1);
    while (!value.empty() && (value.front() == ' ')) value.erase(value.begin());
    while (!value.empty() && (value.back() == '\r' || value.back() == '\n' || value.back() == ' ')) value.pop_back();
    (*static_cast<std::map<std::string, std::string>*>(user))[name] = value;
  }
  return size * n;
}
}  // namespace detail

// One request; `headers` as "Name: value". Generous timeouts: the machine is shared.
inline HttpResult http(const std::string& method, const std::string& url, const std::vector<std::string>& headers = {},
                       const std::string& body = "", long timeout_ms = 20000) {
  HttpResult r;
  CURL* c = curl_easy_init();
  curl_slist* list = nullptr;
  for (const auto& h : headers) list = curl_slist_append(list, h.c_str());
  if (method == "POST") list = curl_slist_append(list, "Expect:");  // no 100-continue round trip
  curl_easy_setopt(c, CURLOPT_URL, url.c_str());
  curl_easy_setopt(c, CURLOPT_HTTPHEADER, list);
  curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, detail::on_body);
  curl_easy_setopt(c, CURLOPT_WRITEDATA, &r.body);
  curl_easy_setopt(c, CURLOPT_HEADERFUNCTION, detail::on_header);
  curl_easy_setopt(c, CURLOPT_HEADERDATA, &r.headers);
  curl_easy_setopt(c, CURLOPT_TIMEOUT_MS, timeout_ms);
  curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
  if (method == "POST") {
    curl_easy_setopt(c, CURLOPT_POST, 1L);
    curl_easy_setopt(c, CURLOPT_POSTFIELDS, body.data());
    curl_easy_setopt(c, CURLOPT_POSTFIELDSIZE, static_cast<long>(body.size()));
  } else if (method != "GET") {
    curl_easy_setopt(c, CURLOPT_CUSTOMREQUEST, method.c_str());
  }
  CURLcode rc = curl_easy_perform(c);
  if (rc == CURLE_OK) curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &r.status);
  else r.error = curl_easy_strerror(rc);
  curl_slist_free_all(list);
  curl_easy_cleanup(c);
  return r;
}

inline std::string gunzip(const std::string& in) {
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 16) != Z_OK) throw std::runtime_error("inflateInit2");
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data()));
  zs.avail_in = static_cast<uInt>(in.size());
  std::string out;
  char buf[16384];
  int rc;
  do {
    zs.next_out = reinterpret_cast<Bytef*>(buf);
    zs.avail_out = sizeof buf;
    rc = inflate(&zs, Z_NO_FLUSH);
    if (rc != Z_OK && rc != Z_STREAM_END) {
      inflateEnd(&zs);
      throw std::runtime_error("not gzip data");
    }
    out.append(buf, sizeof buf - zs.avail_out);
  } while (rc != Z_STREAM_END);
  inflateEnd(&zs);
  return out;
}

// Polls `pred` until true or the deadline; returns its last value.
inline bool wait_until(const std::function<bool()>& pred, double timeout_s = 20) {
  auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return pred();
}

// This process's resident set (VmRSS of /proc/self/status), in kB.
inline long rss_kb() {
  std::string s = slurp("/proc/self/status");
  auto at = s.find("VmRSS:");
  return at == std::string::npos ? -1 : std::strtol(s.c_str() + at + 6, nullptr, 10);
}

inline std::vector<Gantry> corridor_gantries() {
  return parse_corridor_json(slurp(source("corridor/data/i24_corridor.json")));
}

// A database as `sail-vsl init` makes it: schema and the 67 gantries.
inline std::string make_db(const TempDir& dir, const std::string& name = "vsl.db") {
  std::string path = dir / name;
  Store s(path, StoreOptions{true, 5000});
  s.upsert_gantries(corridor_gantries());
  return path;
}

// Runs SQL on its own connection (to corrupt, lock or inspect the database behind the
// server's back). Returns "" or SQLite's error.
inline std::string raw_sql(sqlite3* db, const std::string& sql) {
  char* err = nullptr;
  int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  std::string m = rc == SQLITE_OK ? "" : (err ? err : "error");
  sqlite3_free(err);
  return m;
}

struct RawDb {
  sqlite3* db = nullptr;
  explicit RawDb(const std::string& path) {
    sqlite3_open(path.c_str(), &db);
    sqlite3_busy_timeout(db, 5000);
  }
  ~RawDb() { sqlite3_close(db); }
  std::string exec(const std::string& sql) { return raw_sql(db, sql); }
  std::int64_t scalar(const std::string& sql) {
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr);
    std::int64_t v = sqlite3_step(st) == SQLITE_ROW ? sqlite3_column_int64(st, 0) : -1;
    sqlite3_finalize(st);
    return v;
  }
  std::string text(const std::string& sql) {
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr);
    std::string v;
    if (sqlite3_step(st) == SQLITE_ROW && sqlite3_column_text(st, 0))
      v = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
    sqlite3_finalize(st);
    return v;
  }
};

// A child process with stdout/stderr in files; killed (SIGKILL) if still running at the end.
struct Child {
  pid_t pid = -1;
  std::string out_path, err_path;
  Child(const std::vector<std::string>& argv, const TempDir& dir, const std::string& tag) {
    out_path = dir / (tag + ".out");
    err_path = dir / (tag + ".err");
    pid = fork();
    if (pid == 0) {
      int o = open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      int e = open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      int n = open("/dev/null", O_RDONLY);
      dup2(n, 0);
      dup2(o, 1);
      dup2(e, 2);
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
  }
  ~Child() {
    if (pid > 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
  }
  std::string err() const { return slurp(err_path); }
  // Waits for exit; returns the exit code, 128+signal, or -1 on timeout.
  int wait(double timeout_s = 20) {
    int status = 0;
    bool done = wait_until([&] { return waitpid(pid, &status, WNOHANG) == pid; }, timeout_s);
    if (!done) return -1;
    pid = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  // The port from `sail-vsl serve`'s "serving http://HOST:PORT/..." line, or -1.
  int wait_for_port(double timeout_s = 20) {
    int port = -1;
    wait_until(
        [&] {
          std::string e = err();
          auto at = e.find("serving http://127.0.0.1:");
          if (at == std::string::npos) return false;
          port = std::atoi(e.c_str() + at + std::string("serving http://127.0.0.1:").size());
          return port > 0;
        },
        timeout_s);
    return port;
  }
};

// A TCP connection to loopback:port, for requests curl will not make (slow loris).
struct RawSocket {
  int fd = -1;
  std::string pending;  // read past the last response
  explicit RawSocket(int port) {
    fd = socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      close(fd);
      fd = -1;
    }
  }
  ~RawSocket() {
    if (fd >= 0) close(fd);
  }
  bool send_text(const std::string& s) { return ::send(fd, s.data(), s.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(s.size()); }
  // Reads one response (status line, headers, a Content-Length body) within timeout_s;
  // returns what arrived (possibly partial: "" when nothing did). `in`: what was read of
  // it already. Bytes past the response (a pipelined next one) start the next call's.
  std::string read_response(double timeout_s, std::string in = "") {
    in = std::exchange(pending, "") + in;
    auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    char buf[4096];
    for (;;) {
      auto head_end = in.find("\r\n\r\n");
      if (head_end != std::string::npos) {
        std::string head = in.substr(0, head_end);
        for (auto& c : head) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        auto cl = head.find("\r\ncontent-length:");
        std::size_t len = cl == std::string::npos ? 0 : std::strtoull(head.c_str() + cl + 17, nullptr, 10);
        if (in.size() >= head_end + 4 + len) {
          pending = in.substr(head_end + 4 + len);
          return in.substr(0, head_end + 4 + len);
        }
      }
      auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now()).count();
      if (left <= 0) return in;
      pollfd p{fd, POLLIN, 0};
      if (poll(&p, 1, static_cast<int>(left)) <= 0) return in;
      ssize_t n = recv(fd, buf, sizeof buf, 0);
      if (n <= 0) return in;
      in.append(buf, static_cast<std::size_t>(n));
    }
  }
  // True when the server has closed the connection (recv returns 0 or an error) within timeout.
  bool closed_by_peer_within(double timeout_s) {
    timeval tv{static_cast<time_t>(timeout_s), static_cast<suseconds_t>((timeout_s - static_cast<time_t>(timeout_s)) * 1e6)};
    setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    char buf[4096];
    for (;;) {
      ssize_t n = recv(fd, buf, sizeof buf, 0);
      if (n == 0) return true;
      if (n < 0) return errno != EAGAIN && errno != EWOULDBLOCK;
      // A response (e.g. 408/400) before the close is fine; keep reading.
    }
  }
};

}  // namespace sail::vsl::test
