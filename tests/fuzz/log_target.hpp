// One log reader on arbitrary bytes, lenient and strict (fuzz_candump, fuzz_libpanda,
// fuzz_asc, fuzz_blf). Invariants: lenient reading never throws and reports every bad line
// it skips (file:line, counted; BLF's positions are byte offsets, 0 the file header); strict reading throws only LogFormatError naming a line; frames
// have a legal length; what was read, written back in the same format and read again,
// reads back to the same frames, and that text is a fixed point of write -> read -> write
// (the first pass may round times to the format's precision).
#pragma once

#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <string>
#include <vector>

#include "sail/can/log.hpp"

namespace sail::can::fuzz {

// An anonymous file holding `bytes`, named by its /proc path; closed on destruction.
class MemFile {
 public:
  MemFile() : fd_(memfd_create("fuzz-log", 0)) {}
  ~MemFile() {
    if (fd_ >= 0) close(fd_);
  }
  MemFile(const MemFile&) = delete;
  MemFile& operator=(const MemFile&) = delete;
  bool ok() const { return fd_ >= 0; }
  bool write_all(const void* data, std::size_t size) {
    return size == 0 || write(fd_, data, size) == static_cast<ssize_t>(size);
  }
  std::string path() const { return "/proc/self/fd/" + std::to_string(fd_); }
  std::string read_all() const {
    std::string out;
    char buf[4096];
    for (off_t at = 0;;) {
      ssize_t n = pread(fd_, buf, sizeof buf, at);
      if (n <= 0) break;
      out.append(buf, static_cast<std::size_t>(n));
      at += n;
    }
    return out;
  }

 private:
  int fd_;
};

inline std::vector<Frame> read_frames(const std::string& path, LogFormat format, bool strict) {
  LogReadOptions o;
  o.strict = strict;
  o.format = format;
  std::uint64_t errors = 0;
  const bool offsets = format == LogFormat::blf;  // positions are byte offsets from 0
  o.on_error = [&](const LogError& e) {
    if ((e.line == 0 && !offsets) || e.message.empty()) __builtin_trap();  // a skipped line is named and explained
    ++errors;
  };
  auto r = open_log_reader(path, o);
  std::vector<Frame> frames;
  while (auto f = r->next()) {
    if (!valid_length(f->len, f->fd)) __builtin_trap();
    frames.push_back(*f);
  }
  const LogReadStats& st = r->stats();
  if (frames.size() != st.frames) __builtin_trap();
  if (!strict && errors != st.bad_lines) __builtin_trap();  // every skipped line reported
  return frames;
}

// Writes `frames` (those the format cannot carry are dropped and counted) and reads them back.
inline std::string write_frames(const std::vector<Frame>& frames, LogFormat format, std::vector<Frame>& back) {
  MemFile out;
  if (!out.ok()) __builtin_trap();
  std::uint64_t dropped = 0;
  {
    auto w = open_log_writer(out.path(), format);
    for (const auto& f : frames) w->write(f);
    w->close();
    dropped = w->dropped();
  }
  std::string text = out.read_all();
  back = read_frames(out.path(), format, true);  // what we write is strictly readable
  if (back.size() + dropped != frames.size()) __builtin_trap();
  return text;
}

inline int fuzz_log(LogFormat format, const std::uint8_t* data, std::size_t size) {
  MemFile in;
  if (!in.ok() || !in.write_all(data, size)) return 0;
  std::vector<Frame> lenient;
  for (bool strict : {false, true}) {
    try {
      auto frames = read_frames(in.path(), format, strict);
      if (!strict) lenient = std::move(frames);
      else if (frames.size() != lenient.size()) __builtin_trap();  // strict passed: nothing was skipped
    } catch (const LogFormatError& e) {
      // Lenient readers skip; strict names the line (BLF: any byte offset, 0 the header).
      if (!strict || (e.error.line == 0 && format != LogFormat::blf) || e.error.message.empty()) __builtin_trap();
    }
  }
  if (lenient.empty()) return 0;
  std::vector<Frame> once_back, twice_back;
  std::string once = write_frames(lenient, format, once_back);
  std::string twice = write_frames(once_back, format, twice_back);
  if (twice != once || !(twice_back == once_back)) __builtin_trap();
  return 0;
}

}  // namespace sail::can::fuzz
