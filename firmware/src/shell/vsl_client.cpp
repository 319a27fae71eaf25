#include <curl/curl.h>

#include <chrono>
#include <cctype>
#include <cmath>
#include <mutex>
#include <stdexcept>

#include "sail/firmware/shell.hpp"

namespace sail::firmware {

namespace {

std::once_flag g_curl_once;

std::size_t on_body(char* data, std::size_t size, std::size_t n, void* user) {
  auto* body = static_cast<std::string*>(user);
  // The snapshot is about 15 kB; far more is not a snapshot.
  if (body->size() + size * n > (8u << 20)) return 0;
  body->append(data, size * n);
  return size * n;
}

struct Headers {
  std::string etag;
};

std::size_t on_header(char* data, std::size_t size, std::size_t n, void* user) {
  auto* h = static_cast<Headers*>(user);
  std::string line(data, size * n);
  const auto colon = line.find(':');
  if (colon != std::string::npos) {
    std::string name = line.substr(0, colon);
    for (auto& c : name) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (name == "etag") {
      std::string v = line.substr(colon + 1);
      while (!v.empty() && (v.front() == ' ' || v.front() == '\t')) v.erase(0, 1);
      while (!v.empty() && (v.back() == '\r' || v.back() == '\n' || v.back() == ' ')) v.pop_back();
      h->etag = v;
    }
  }
  return size * n;
}

}  // namespace

VslClient::VslClient(std::string url, VslClientOptions options) : url_(std::move(url)), options_(options) {
  std::call_once(g_curl_once, [] { curl_global_init(CURL_GLOBAL_DEFAULT); });
  CURL* c = curl_easy_init();
  if (!c) throw std::runtime_error("vsl client: curl_easy_init failed");
  curl_ = c;
  thread_ = std::thread([this] { loop(); });
}

VslClient::~VslClient() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  curl_easy_cleanup(static_cast<CURL*>(curl_));
}

void VslClient::submit(const VslRequest& request) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queued_ = request;
  }
  cv_.notify_all();
}

std::optional<VslResponse> VslClient::poll() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (done_.empty()) return std::nullopt;
  VslResponse r = std::move(done_.front());
  done_.pop_front();
  return r;
}

std::optional<VslResponse> VslClient::wait(double timeout_s) {
  std::unique_lock<std::mutex> lock(mutex_);
  cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return !done_.empty(); });
  if (done_.empty()) return std::nullopt;
  VslResponse r = std::move(done_.front());
  done_.pop_front();
  return r;
}

void VslClient::loop() {
  for (;;) {
    VslRequest req;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [&] { return stop_ || queued_.has_value(); });
      if (stop_) return;
      req = *queued_;
      queued_.reset();
    }
    VslResponse r = fetch(req.id);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_.push_back(std::move(r));
    }
    cv_.notify_all();
  }
}

VslResponse VslClient::fetch(std::int64_t id) {
  CURL* c = static_cast<CURL*>(curl_);
  VslResponse r;
  r.id = id;
  std::string body;
  Headers headers;
  curl_slist* extra = nullptr;
  if (!etag_.empty()) extra = curl_slist_append(extra, ("If-None-Match: " + etag_).c_str());
  // The same handle for every request: libcurl keeps the connection alive between them.
  curl_easy_setopt(c, CURLOPT_URL, url_.c_str());
  curl_easy_setopt(c, CURLOPT_HTTPGET, 1L);
  curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
  curl_easy_setopt(c, CURLOPT_CONNECTTIMEOUT_MS, static_cast<long>(std::lround(options_.connect_timeout_s * 1000)));
  curl_easy_setopt(c, CURLOPT_TIMEOUT_MS, static_cast<long>(std::lround(options_.total_timeout_s * 1000)));
  curl_easy_setopt(c, CURLOPT_ACCEPT_ENCODING, "");  // gzip (and whatever libcurl decodes)
  curl_easy_setopt(c, CURLOPT_TCP_KEEPALIVE, 1L);
  curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, on_body);
  curl_easy_setopt(c, CURLOPT_WRITEDATA, &body);
  curl_easy_setopt(c, CURLOPT_HEADERFUNCTION, on_header);
  curl_easy_setopt(c, CURLOPT_HEADERDATA, &headers);
  curl_easy_setopt(c, CURLOPT_HTTPHEADER, extra);
  curl_easy_setopt(c, CURLOPT_USERAGENT, "sail-firmware");
  const CURLcode rc = curl_easy_perform(c);
  curl_easy_setopt(c, CURLOPT_HTTPHEADER, nullptr);
  curl_slist_free_all(extra);
  if (rc != CURLE_OK) {
    r.http_status = 0;
    r.error = curl_easy_strerror(rc);
    if (rc == CURLE_OPERATION_TIMEDOUT) r.error = "timeout after " + std::to_string(options_.total_timeout_s).substr(0, 3) + " s";
    return r;
  }
  long status = 0;
  curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &status);
  r.http_status = static_cast<int>(status);
  if (status == 304) {
    r.not_modified = true;
    r.body = cached_body_;
    return r;
  }
  if (status == 200) {
    etag_ = headers.etag;
    cached_body_ = etag_.empty() ? std::string() : body;
  }
  r.body = std::move(body);
  return r;
}

}  // namespace sail::firmware
