// A local VSL server (cpp-httplib) for the firmware's integration tests: serves a
// snapshot that the test changes, and can go down in the ways a real server does.
#pragma once

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <thread>

namespace sail::firmware::test {

class VslTestServer {
 public:
  enum class Mode { ok, error500, slow, truncated, malformed };

  VslTestServer() {
    server_.Get("/vsl/current.json", [this](const httplib::Request& req, httplib::Response& res) {
      ++requests_;
      Mode mode;
      std::string body, etag;
      {
        std::lock_guard<std::mutex> lock(mu_);
        mode = mode_;
        body = body_;
        etag = "\"v" + std::to_string(version_) + "\"";
        last_accept_encoding_ = req.get_header_value("Accept-Encoding");
        last_if_none_match_ = req.get_header_value("If-None-Match");
      }
      switch (mode) {
        case Mode::ok:
          if (req.get_header_value("If-None-Match") == etag) {
            ++not_modified_;
            res.status = 304;
            res.set_header("ETag", etag);
            return;
          }
          res.set_header("ETag", etag);
          res.set_content(body, "application/json");
          return;
        case Mode::error500:
          res.status = 500;
          res.set_content(R"({"error":"database locked"})", "application/json");
          return;
        case Mode::slow:
          // 10 s, in slices so the test can stop the server.
          for (int i = 0; i < 100 && !stopping_; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
          res.set_content(body, "application/json");
          return;
        case Mode::truncated:
          res.set_content(body.substr(0, body.size() / 2), "application/json");
          return;
        case Mode::malformed:
          res.set_content("<html>oops</html>", "text/html");
          return;
      }
    });
    port_ = server_.bind_to_any_port("127.0.0.1");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
    while (!server_.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ~VslTestServer() {
    stopping_ = true;
    server_.stop();
    thread_.join();
  }

  void set(Mode m) {
    std::lock_guard<std::mutex> lock(mu_);
    mode_ = m;
  }
  void set_body(std::string body) {
    std::lock_guard<std::mutex> lock(mu_);
    body_ = std::move(body);
    ++version_;
  }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_) + "/vsl/current.json"; }
  int port() const { return port_; }
  int requests() const { return requests_; }
  int not_modified() const { return not_modified_; }
  std::string last_accept_encoding() {
    std::lock_guard<std::mutex> lock(mu_);
    return last_accept_encoding_;
  }
  std::string last_if_none_match() {
    std::lock_guard<std::mutex> lock(mu_);
    return last_if_none_match_;
  }

 private:
  httplib::Server server_;
  std::thread thread_;
  int port_ = 0;
  std::mutex mu_;
  Mode mode_ = Mode::ok;
  std::string body_ = R"({"gantries":[]})";
  int version_ = 0;
  std::atomic<int> requests_{0}, not_modified_{0};
  std::atomic<bool> stopping_{false};
  std::string last_accept_encoding_, last_if_none_match_;
};

// A project-format snapshot with gantries 74 and 53 (westbound, mm 60.13 and 59.44).
inline std::string snapshot(int mph74, int mph53 = 70) {
  return R"({"generated_at": "2026-12-12T06:00:00Z", "window_s": 86400, "gantries": [)"
         R"({"id": 74, "direction": "w", "mile_marker": 60.13, "lat": 36.0392144, "lon": -86.6485294, "default_mph": 70, "posted_mph": )" +
         std::to_string(mph74) + R"(, "triggered": )" + (mph74 < 70 ? "true" : "false") +
         R"(, "posted_at": "2026-12-12T05:59:00Z"},)"
         R"({"id": 53, "direction": "w", "mile_marker": 59.44, "lat": 36.0450834, "lon": -86.658558, "default_mph": 70, "posted_mph": )" +
         std::to_string(mph53) + R"(, "triggered": false, "posted_at": null}]})";
}

}  // namespace sail::firmware::test
