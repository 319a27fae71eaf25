// Buffered line input and output over file descriptors for the log formats. Both keep
// one fixed buffer, so reading or writing a log of any size uses constant memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace sail::can::detail {

class LineReader {
 public:
  static constexpr std::size_t kDefaultBuffer = std::size_t{1} << 20;
  // No CAN log line comes near this (an ASC CAN FD line is ~400 bytes); the cap only
  // bounds what garbage input can make us hold.
  static constexpr std::size_t kDefaultMaxLine = std::size_t{64} << 10;

  enum class Result { line, too_long, end };

  // Reads from `fd`; closes it on destruction when `owns_fd`. max_line must be smaller
  // than the buffer.
  LineReader(int fd, bool owns_fd, std::string source, std::size_t buffer_size = kDefaultBuffer,
             std::size_t max_line = kDefaultMaxLine);
  // "-" is stdin. Throws std::runtime_error naming the file and the reason.
  static std::unique_ptr<LineReader> open(const std::string& path);
  ~LineReader();
  LineReader(const LineReader&) = delete;
  LineReader& operator=(const LineReader&) = delete;

  // The next line without its LF or CRLF, valid until the next call. A last line
  // without a newline is still a line. A line longer than max_line is consumed without
  // being held and reported as too_long (the view is then empty).
  Result next(std::string_view& line);
  // 1-based number of the line last returned by next().
  std::uint64_t line_number() const { return line_no_; }
  // Up to n bytes ahead of the read position, without consuming them; reads no further
  // than the first non-blank line's end.
  std::string_view peek(std::size_t n);
  const std::string& source() const { return source_; }
  std::size_t max_line() const { return max_line_; }
  // Binary formats (BLF): up to n raw bytes into dst, those buffered (peeked) first;
  // fewer only at end of input. Not to be mixed with next().
  std::size_t read_bytes(char* dst, std::size_t n);

 private:
  // Appends what one read() gives to the buffer; false at end of input.
  bool fill();
  void compact();
  Result discard_rest_of_line();

  int fd_;
  bool owns_fd_;
  std::string source_;
  std::unique_ptr<char[]> buf_;
  std::size_t cap_;
  std::size_t max_line_;
  std::size_t begin_ = 0;  // start of the unread data
  std::size_t scan_ = 0;   // [begin_, scan_) holds no '\n'
  std::size_t end_ = 0;    // end of the data read
  bool eof_ = false;
  std::uint64_t line_no_ = 0;
};

// Buffered output that writes whole buffers with write(2). Formatters reserve room and
// print straight into the buffer, so no line is built in a std::string.
class OutFile {
 public:
  static constexpr std::size_t kDefaultBuffer = std::size_t{1} << 20;
  OutFile(int fd, bool owns_fd, std::string target, std::size_t buffer_size = kDefaultBuffer);
  // "-" is stdout. Creates or truncates; throws std::runtime_error naming the reason.
  static std::unique_ptr<OutFile> open(const std::string& path);
  ~OutFile();  // flushes, swallowing errors: call flush() to see them
  OutFile(const OutFile&) = delete;
  OutFile& operator=(const OutFile&) = delete;

  // Room for at least n bytes (n <= buffer size); write there, then commit(end).
  char* reserve(std::size_t n) {
    if (cap_ - len_ < n) flush();
    return buf_.get() + len_;
  }
  void commit(char* end) { len_ = static_cast<std::size_t>(end - buf_.get()); }
  void write(std::string_view s);
  // Throws std::runtime_error when the data cannot be written.
  void flush();
  const std::string& target() const { return target_; }

 private:
  int fd_;
  bool owns_fd_;
  std::string target_;
  std::unique_ptr<char[]> buf_;
  std::size_t cap_;
  std::size_t len_ = 0;
};

}  // namespace sail::can::detail
