// Whole files and lines read from outside with a bound: a path may name /dev/zero, a FIFO
// that never closes or a file of many gigabytes, and a reader that trusts it grows until
// the machine runs out of memory.
#pragma once

#include <cstddef>
#include <istream>
#include <string>

namespace sail::text {

// The most any reader of a whole document (DBC, JSON config, scenario, params, bands,
// matrix, corridor table) takes from one file. The largest real DBCs are a few MB.
inline constexpr std::size_t kMaxDocumentBytes = std::size_t{64} << 20;
// The longest line a line reader (CSV traces, logs) takes.
inline constexpr std::size_t kMaxLineBytes = std::size_t{1} << 20;

struct FileText {
  std::string text;
  // Why the file could not be read ("" when it was): strerror's text when it could not be
  // opened (open_failed), "is a directory", or "is larger than 64 MiB, the most read from
  // one file". Callers put their own words and the path in front.
  std::string problem;
  bool open_failed = false;
  explicit operator bool() const { return problem.empty(); }
};

// Reads all of path. A regular file larger than max_bytes is refused before it is read;
// a character device, FIFO or socket (a pipe from the shell's <(...) is one) is read until
// it ends or passes max_bytes.
FileText read_file_capped(const std::string& path, std::size_t max_bytes = kMaxDocumentBytes);

// "64 MiB", "1 MiB", "512 KiB", "100 bytes".
std::string byte_size_text(std::size_t bytes);

enum class LineRead { line, end, too_long };
// std::getline with a bound: reads one line (without its '\n') of at most max_bytes. On
// too_long the stream stays inside that line (a line of /dev/zero never ends, so there is
// nothing to skip to): the caller refuses the file, naming the line.
LineRead read_line_capped(std::istream& in, std::string& line, std::size_t max_bytes = kMaxLineBytes);

}  // namespace sail::text
