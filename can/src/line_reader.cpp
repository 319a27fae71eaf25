#include "line_reader.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace sail::can::detail {

namespace {
[[noreturn]] void throw_errno(const char* what, const std::string& name, int err) {
  throw std::runtime_error(std::string("cannot ") + what + " '" + name + "': " + std::strerror(err));
}
}  // namespace

LineReader::LineReader(int fd, bool owns_fd, std::string source, std::size_t buffer_size,
                       std::size_t max_line)
    : fd_(fd),
      owns_fd_(owns_fd),
      source_(std::move(source)),
      buf_(new char[buffer_size]),
      cap_(buffer_size),
      max_line_(std::min(max_line, buffer_size / 2)) {}

LineReader::~LineReader() {
  if (owns_fd_) ::close(fd_);
}

std::unique_ptr<LineReader> LineReader::open(const std::string& path) {
  if (path == "-") return std::make_unique<LineReader>(0, false, "-");
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw_errno("open", path, errno);
  struct stat st {};
  if (::fstat(fd, &st) == 0 && S_ISDIR(st.st_mode)) {
    ::close(fd);
    throw_errno("read", path, EISDIR);
  }
  ::posix_fadvise(fd, 0, 0, POSIX_FADV_SEQUENTIAL);
  return std::make_unique<LineReader>(fd, true, path);
}

bool LineReader::fill() {
  for (;;) {
    ssize_t r = ::read(fd_, buf_.get() + end_, cap_ - end_);
    if (r > 0) {
      end_ += static_cast<std::size_t>(r);
      return true;
    }
    if (r == 0) return false;
    if (errno != EINTR) throw_errno("read", source_, errno);
  }
}

void LineReader::compact() {
  if (begin_ == 0) return;
  std::memmove(buf_.get(), buf_.get() + begin_, end_ - begin_);
  scan_ -= begin_;
  end_ -= begin_;
  begin_ = 0;
}

LineReader::Result LineReader::discard_rest_of_line() {
  ++line_no_;
  begin_ = scan_ = end_ = 0;
  while (!eof_) {
    if (!fill()) {
      eof_ = true;
      break;
    }
    if (auto* nl = static_cast<char*>(std::memchr(buf_.get(), '\n', end_))) {
      begin_ = scan_ = static_cast<std::size_t>(nl - buf_.get()) + 1;
      return Result::too_long;
    }
    end_ = 0;
  }
  begin_ = scan_ = end_ = 0;
  return Result::too_long;
}

LineReader::Result LineReader::next(std::string_view& line) {
  for (;;) {
    if (scan_ < end_) {
      if (auto* nl = static_cast<char*>(std::memchr(buf_.get() + scan_, '\n', end_ - scan_))) {
        const char* s = buf_.get() + begin_;
        std::size_t len = static_cast<std::size_t>(nl - s);
        begin_ = scan_ = static_cast<std::size_t>(nl - buf_.get()) + 1;
        ++line_no_;
        if (len > 0 && s[len - 1] == '\r') --len;
        if (len > max_line_) {
          line = {};
          return Result::too_long;
        }
        line = {s, len};
        return Result::line;
      }
      scan_ = end_;
    }
    if (eof_) {
      if (begin_ == end_) {
        line = {};
        return Result::end;
      }
      const char* s = buf_.get() + begin_;
      std::size_t len = end_ - begin_;
      begin_ = scan_ = end_;
      ++line_no_;
      if (s[len - 1] == '\r') --len;
      line = {s, len};
      return len > max_line_ ? (line = {}, Result::too_long) : Result::line;
    }
    if (end_ - begin_ > max_line_) return discard_rest_of_line();
    // Moving the partial line to the front only when less than half the buffer is free
    // keeps the read() calls large and the copying rare.
    if (cap_ - end_ < cap_ / 2) compact();
    if (!fill()) eof_ = true;
  }
}

std::string_view LineReader::peek(std::size_t n) {
  n = std::min(n, cap_ / 2);
  // Stopping at the first complete non-blank line keeps a live pipe (candump -L | ...)
  // from waiting for n bytes before the first frame is seen.
  auto has_first_line = [&] {
    const char* p = buf_.get() + begin_;
    const char* e = buf_.get() + end_;
    while (p < e && (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n')) ++p;
    return p < e && std::memchr(p, '\n', static_cast<std::size_t>(e - p)) != nullptr;
  };
  while (end_ - begin_ < n && !eof_ && !has_first_line()) {
    if (cap_ - end_ < n) compact();
    if (!fill()) eof_ = true;
  }
  return {buf_.get() + begin_, std::min(n, end_ - begin_)};
}

std::size_t LineReader::read_bytes(char* dst, std::size_t n) {
  std::size_t got = 0;
  while (got < n) {
    if (begin_ < end_) {
      std::size_t k = std::min(n - got, end_ - begin_);
      std::memcpy(dst + got, buf_.get() + begin_, k);
      begin_ += k;
      scan_ = std::max(scan_, begin_);
      got += k;
      continue;
    }
    if (eof_) break;
    begin_ = scan_ = end_ = 0;
    if (n - got >= cap_ / 2) {
      // Large reads go straight to the caller's memory.
      ssize_t r = ::read(fd_, dst + got, n - got);
      if (r > 0) got += static_cast<std::size_t>(r);
      else if (r == 0) eof_ = true;
      else if (errno != EINTR) throw_errno("read", source_, errno);
    } else if (!fill()) {
      eof_ = true;
    }
  }
  return got;
}

OutFile::OutFile(int fd, bool owns_fd, std::string target, std::size_t buffer_size)
    : fd_(fd), owns_fd_(owns_fd), target_(std::move(target)), buf_(new char[buffer_size]), cap_(buffer_size) {}

OutFile::~OutFile() {
  try {
    flush();
  } catch (...) {
    // A destructor cannot report; callers that care call flush() or close() first.
  }
  if (owns_fd_) ::close(fd_);
}

std::unique_ptr<OutFile> OutFile::open(const std::string& path) {
  if (path == "-") return std::make_unique<OutFile>(1, false, "-");
  int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) throw_errno("create", path, errno);
  return std::make_unique<OutFile>(fd, true, path);
}

void OutFile::write(std::string_view s) {
  if (s.size() > cap_ - len_) flush();
  if (s.size() > cap_) {
    // Larger than the whole buffer: hand it to the kernel directly.
    std::size_t off = 0;
    while (off < s.size()) {
      ssize_t r = ::write(fd_, s.data() + off, s.size() - off);
      if (r < 0) {
        if (errno == EINTR) continue;
        throw_errno("write", target_, errno);
      }
      off += static_cast<std::size_t>(r);
    }
    return;
  }
  std::memcpy(buf_.get() + len_, s.data(), s.size());
  len_ += s.size();
}

void OutFile::flush() {
  std::size_t off = 0;
  while (off < len_) {
    ssize_t r = ::write(fd_, buf_.get() + off, len_ - off);
    if (r < 0) {
      if (errno == EINTR) continue;
      int err = errno;
      len_ = 0;  // dropped, so the destructor does not fail the same way again
      throw_errno("write", target_, err);
    }
    off += static_cast<std::size_t>(r);
  }
  len_ = 0;
}

}  // namespace sail::can::detail
