#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "sail/firmware/shell.hpp"

namespace sail::firmware {

TelemetrySink::TelemetrySink(const std::string& log_path, const std::string& udp) {
  if (!log_path.empty()) {
    file_ = std::fopen(log_path.c_str(), "a");
    if (!file_) throw std::runtime_error("telemetry: cannot open " + log_path + ": " + std::strerror(errno));
  }
  if (!udp.empty()) {
    const auto colon = udp.rfind(':');
    std::string host = colon == std::string::npos ? "" : udp.substr(0, colon);
    if (host == "localhost" || host.empty()) host = "127.0.0.1";
    int port = 0;
    try {
      port = colon == std::string::npos ? 0 : std::stoi(udp.substr(colon + 1));
    } catch (const std::exception&) {
      port = 0;
    }
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    if (port <= 0 || port > 65535 || ::inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1) {
      if (file_) std::fclose(file_);
      throw std::invalid_argument("telemetry: --telemetry-udp " + udp + ": expected IPv4-HOST:PORT");
    }
    sock_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (sock_ < 0 || ::connect(sock_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      if (file_) std::fclose(file_);
      if (sock_ >= 0) ::close(sock_);
      throw std::runtime_error("telemetry: cannot open UDP to " + udp + ": " + std::strerror(errno));
    }
  }
}

TelemetrySink::~TelemetrySink() {
  if (file_) std::fclose(file_);
  if (sock_ >= 0) ::close(sock_);
}

void TelemetrySink::write(const std::string& line) {
  if (file_) {
    std::fputs(line.c_str(), file_);
    std::fputc('\n', file_);
    std::fflush(file_);
  }
  // One datagram per line; a full buffer or no listener (ECONNREFUSED) is counted, not fatal.
  if (sock_ >= 0 && ::send(sock_, line.data(), line.size(), 0) < 0) ++udp_errors_;
}

}  // namespace sail::firmware
