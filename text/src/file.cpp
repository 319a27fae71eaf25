#include "sail/text/file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace sail::text {

std::string byte_size_text(std::size_t bytes) {
  if (bytes >= (std::size_t{1} << 20) && bytes % (std::size_t{1} << 20) == 0) return std::to_string(bytes >> 20) + " MiB";
  if (bytes >= 1024 && bytes % 1024 == 0) return std::to_string(bytes >> 10) + " KiB";
  return std::to_string(bytes) + " bytes";
}

namespace {
std::string too_large(std::size_t max_bytes) {
  return "is larger than " + byte_size_text(max_bytes) + ", the most read from one file";
}
}  // namespace

FileText read_file_capped(const std::string& path, std::size_t max_bytes) {
  FileText r;
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    r.problem = std::strerror(errno);
    r.open_failed = true;
    return r;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    r.problem = std::strerror(errno);
    r.open_failed = true;
    ::close(fd);
    return r;
  }
  if (S_ISDIR(st.st_mode)) {
    r.problem = "is a directory";
    ::close(fd);
    return r;
  }
  if (S_ISREG(st.st_mode) && static_cast<std::uintmax_t>(st.st_size) > max_bytes) {
    r.problem = too_large(max_bytes);
    ::close(fd);
    return r;
  }
  // A regular file's size is only a hint (it may grow, and /proc's files say 0), so the cap
  // holds on what is read, not on what stat said.
  if (S_ISREG(st.st_mode)) r.text.reserve(static_cast<std::size_t>(st.st_size));
  char buf[65536];
  for (;;) {
    ssize_t n = ::read(fd, buf, sizeof buf);
    if (n < 0) {
      if (errno == EINTR) continue;
      r.problem = std::string("read failed: ") + std::strerror(errno);
      r.text.clear();
      break;
    }
    if (n == 0) break;
    if (r.text.size() + static_cast<std::size_t>(n) > max_bytes) {
      r.problem = too_large(max_bytes);
      r.text.clear();
      r.text.shrink_to_fit();
      break;
    }
    r.text.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return r;
}

LineRead read_line_capped(std::istream& in, std::string& line, std::size_t max_bytes) {
  line.clear();
  std::streambuf* sb = in.rdbuf();
  bool any = false;
  for (;;) {
    int c = sb->sbumpc();
    if (c == std::char_traits<char>::eof()) {
      in.setstate(std::ios::eofbit);
      return any ? LineRead::line : LineRead::end;
    }
    any = true;
    if (c == '\n') return LineRead::line;
    if (line.size() >= max_bytes) return LineRead::too_long;
    line += static_cast<char>(c);
  }
}

}  // namespace sail::text
