// Vector BLF (binary logging format), as python-can's BLFReader and BLFWriter exchange it:
// a file header ("LOGG": counts, start and stop time as SYSTEMTIME), then LOG_CONTAINER
// objects whose stored or zlib-compressed data holds the objects themselves ("LOBJ"
// headers), which may continue from one container into the next. The reader holds one
// container (and the start of an object its end cut) at a time; the writer one container.
// Layout facts from python-can 4.1 (can/io/blf.py, after Toby Lorenz' vector_blf).
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <vector>

#include "log_internal.hpp"

namespace sail::can {

using namespace detail;

namespace {

constexpr std::size_t kBlfFileHeaderSize = 144;  // what writers write (the fields, then zeros)
constexpr std::size_t kBlfFileHeaderFields = 72;  // signature ... stop time
constexpr std::size_t kBlfMaxFileHeader = 64 * 1024;
constexpr std::size_t kBlfObjBase = 16;       // "LOBJ", header size, header version, object size, type
constexpr std::size_t kBlfObjHeaderV1 = 32;   // base + flags, client index, object version, timestamp
constexpr std::size_t kBlfObjHeaderV2 = 40;   // base + flags, timestamp status, object version, timestamp, original
constexpr std::size_t kBlfContainerHeader = 16;  // compression method, uncompressed size

constexpr std::uint32_t kBlfCanMessage = 1;
constexpr std::uint32_t kBlfLogContainer = 10;
constexpr std::uint32_t kBlfCanErrorExt = 73;
constexpr std::uint32_t kBlfCanMessage2 = 86;
constexpr std::uint32_t kBlfCanFdMessage = 100;
constexpr std::uint32_t kBlfCanFdMessage64 = 101;

// Object bodies (after the object header).
constexpr std::size_t kBlfCanMsgBody = 16;    // channel, flags, dlc, id, 8 data bytes
constexpr std::size_t kBlfCanFdMsgBody = 84;  // ..., frame length, bit count, FD flags, valid bytes, 64 data bytes
constexpr std::size_t kBlfCanFd64Body = 40;   // then the valid data bytes
constexpr std::size_t kBlfErrorExtBody = 32;

constexpr std::uint32_t kBlfExtendedId = 0x80000000u;
constexpr std::uint8_t kBlfRemote = 0x80;     // CAN_MESSAGE and CAN_FD_MESSAGE flags
constexpr std::uint8_t kBlfFdEdl = 0x1, kBlfFdBrs = 0x2, kBlfFdEsi = 0x4;  // CAN_FD_MESSAGE FD flags
constexpr std::uint32_t kBlf64Rtr = 0x0010, kBlf64Edl = 0x1000, kBlf64Brs = 0x2000, kBlf64Esi = 0x4000;
constexpr std::uint32_t kBlfTimeTenMicros = 1, kBlfTimeOneNanos = 2;  // object header flags

constexpr std::uint16_t kBlfStored = 0, kBlfZlib = 2;
constexpr std::uint8_t kBlfSig[4] = {'L', 'O', 'B', 'J'};  // every object header starts so
constexpr std::size_t kBlfWriteContainer = 128 * 1024;  // uncompressed bytes a container we write holds
// Caps against hostile sizes: python-can and Vector write 128 KiB containers.
constexpr std::size_t kBlfMaxContainer = 4 * 1024 * 1024;
constexpr std::size_t kBlfMaxFrameObject = 4096;  // a frame object, header included

std::uint16_t blf_get16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | p[1] << 8); }
std::uint32_t blf_get32(const std::uint8_t* p) {
  return std::uint32_t{p[0]} | std::uint32_t{p[1]} << 8 | std::uint32_t{p[2]} << 16 | std::uint32_t{p[3]} << 24;
}
std::uint64_t blf_get64(const std::uint8_t* p) { return std::uint64_t{blf_get32(p)} | std::uint64_t{blf_get32(p + 4)} << 32; }
void blf_put16(std::uint8_t* p, std::uint64_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void blf_put32(std::uint8_t* p, std::uint64_t v) {
  blf_put16(p, v);
  blf_put16(p + 2, v >> 16);
}
void blf_put64(std::uint8_t* p, std::uint64_t v) {
  blf_put32(p, v);
  blf_put32(p + 4, v >> 32);
}

const char* blf_type_name(std::uint32_t type) {
  switch (type) {
    case kBlfCanMessage: return "CAN_MESSAGE";
    case kBlfCanErrorExt: return "CAN_ERROR_EXT";
    case kBlfCanMessage2: return "CAN_MESSAGE2";
    case kBlfCanFdMessage: return "CAN_FD_MESSAGE";
    case kBlfCanFdMessage64: return "CAN_FD_MESSAGE_64";
    default: return nullptr;
  }
}

std::size_t blf_body_size(std::uint32_t type) {
  switch (type) {
    case kBlfCanMessage:
    case kBlfCanMessage2: return kBlfCanMsgBody;
    case kBlfCanErrorExt: return kBlfErrorExtBody;
    case kBlfCanFdMessage: return kBlfCanFdMsgBody;
    default: return kBlfCanFd64Body;
  }
}

// SYSTEMTIME: year, month, day of week, day, hour, minute, second, milliseconds (UTC here).
struct BlfSystemTime {
  std::uint16_t v[8] = {};
};

BlfSystemTime blf_systemtime(std::int64_t ms) {
  using namespace std::chrono;
  const sys_time<milliseconds> t{milliseconds{ms}};
  const auto day = floor<days>(t);
  const year_month_day date{day};
  const hh_mm_ss<milliseconds> hms{t - day};
  BlfSystemTime s;
  s.v[0] = static_cast<std::uint16_t>(int{date.year()});
  s.v[1] = static_cast<std::uint16_t>(unsigned{date.month()});
  s.v[2] = static_cast<std::uint16_t>(weekday{day}.c_encoding());
  s.v[3] = static_cast<std::uint16_t>(unsigned{date.day()});
  s.v[4] = static_cast<std::uint16_t>(hms.hours().count());
  s.v[5] = static_cast<std::uint16_t>(hms.minutes().count());
  s.v[6] = static_cast<std::uint16_t>(hms.seconds().count());
  s.v[7] = static_cast<std::uint16_t>(hms.subseconds().count());
  return s;
}

// Nanoseconds since 1970 of a SYSTEMTIME; 0 for the all-zero "no time" python-can writes
// for stamps that are not Unix times; nullopt when it is not a date.
std::optional<std::int64_t> blf_systemtime_ns(const std::uint8_t* p) {
  std::uint16_t v[8];
  bool zero = true;
  for (int i = 0; i < 8; ++i) {
    v[i] = blf_get16(p + 2 * i);
    zero = zero && v[i] == 0;
  }
  if (zero) return 0;
  using namespace std::chrono;
  const year_month_day date{year{v[0]}, month{v[1]}, day{v[3]}};
  if (v[0] < 1601 || !date.ok() || v[4] > 23 || v[5] > 59 || v[6] > 59 || v[7] > 999) return std::nullopt;
  const std::int64_t d = sys_days{date}.time_since_epoch().count();
  const std::int64_t ms = ((d * 24 + v[4]) * 60 + v[5]) * 60'000 + std::int64_t{v[6]} * 1000 + v[7];
  std::int64_t ns = 0;
  // Nanoseconds since 1970 in an int64 reach 1677-09 to 2262-04.
  if (__builtin_mul_overflow(ms, 1'000'000, &ns)) return std::nullopt;
  return ns;
}

std::string blf_describe_systemtime(const std::uint8_t* p) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04u-%02u-%02u %02u:%02u:%02u.%03u", blf_get16(p), blf_get16(p + 2), blf_get16(p + 6),
                blf_get16(p + 8), blf_get16(p + 10), blf_get16(p + 12), blf_get16(p + 14));
  return buf;
}

std::string blf_quote_bytes(const std::uint8_t* p, std::size_t n) {
  return quote(std::string_view(reinterpret_cast<const char*>(p), n));
}

class BlfReader final : public LogReader {
 public:
  BlfReader(std::unique_ptr<LineReader> in, const LogReadOptions& opts)
      : opts_(opts), in_(std::move(in)), buses_(opts.default_bus) {}
  ~BlfReader() override {
    if (zinit_) inflateEnd(&zs_);
  }
  BlfReader(const BlfReader&) = delete;
  BlfReader& operator=(const BlfReader&) = delete;

  const LogReadStats& stats() const override { return stats_; }
  LogFormat format() const override { return LogFormat::blf; }

  std::optional<Frame> next() override {
    if (!started_) {
      started_ = true;
      read_file_header();
    }
    while (!ended_) {
      Frame f;
      switch (parse_object(f)) {
        case Step::frame:
          ++stats_.frames;
          return f;
        case Step::again: continue;
        case Step::more: break;
      }
      if (!load_container()) {
        ended_ = true;
        check_end();
      }
    }
    return std::nullopt;
  }

 private:
  enum class Step { frame, again, more };

  void report(std::uint64_t at, std::string message) {
    LogError e{in_->source(), at, std::move(message), true};
    if (opts_.strict) throw LogFormatError(std::move(e));
    ++stats_.bad_lines;
    if (opts_.on_error) opts_.on_error(e);
  }

  std::size_t read(void* dst, std::size_t n) {
    std::size_t got = in_->read_bytes(static_cast<char*>(dst), n);
    offset_ += got;
    return got;
  }
  // Skips n bytes; false when the input ends first.
  bool discard(std::uint64_t n) {
    char buf[4096];
    while (n > 0) {
      std::size_t k = static_cast<std::size_t>(std::min<std::uint64_t>(n, sizeof buf));
      std::size_t got = read(buf, k);
      n -= got;
      if (got < k) return false;
    }
    return true;
  }

  // The bytes of an object that starts at data_[p] came from this file offset's container.
  std::uint64_t origin(std::size_t p) const { return p < boundary_ ? prev_at_ : cur_at_; }
  std::string object_name(std::uint64_t index, std::uint32_t type) const {
    const char* name = blf_type_name(type);
    return "object " + std::to_string(index) + " (" + (name ? name : "type " + std::to_string(type)) + ")";
  }

  void read_file_header() {
    std::uint8_t h[kBlfFileHeaderFields];
    std::size_t got = read(h, sizeof h);
    if (got == 0) {
      ended_ = true;  // nothing to read: an empty log
      return;
    }
    if (got < sizeof h) {
      report(0, "truncated file header: the file ends after " + std::to_string(got) + " of its " +
                    std::to_string(kBlfFileHeaderSize) + " bytes");
      ended_ = true;
      return;
    }
    if (std::memcmp(h, "LOGG", 4) != 0) {
      report(0, "not a BLF file: expected the signature 'LOGG', got " + blf_quote_bytes(h, 4) +
                    " (searching for the first object)");
      quiet_resync_ = true;
      return;
    }
    const std::uint32_t size = blf_get32(h + 4);
    if (size < kBlfFileHeaderFields || size > kBlfMaxFileHeader) {
      report(0, "file header size " + std::to_string(size) + ": expected " + std::to_string(kBlfFileHeaderFields) +
                    " to " + std::to_string(kBlfMaxFileHeader) + " (writers write " +
                    std::to_string(kBlfFileHeaderSize) + "); searching for the first object");
      quiet_resync_ = true;
      return;
    }
    if (auto t = blf_systemtime_ns(h + 40)) {
      base_ns_ = *t;
    } else {
      report(0, "bad start time " + blf_describe_systemtime(h + 40) +
                    " in the file header (expected a date of the years 1678-2261): the stamps count from 1970");
    }
    if (!discard(size - kBlfFileHeaderFields)) {
      report(0, "truncated file header: the file ends before the " + std::to_string(size) + " bytes it declares");
      ended_ = true;
    }
  }

  // win[0, 16) read at `at` does not start an object: finds the next "LOBJ" and reads the
  // 16-byte header there into win. False when the input ends first.
  bool find_signature(std::uint8_t* win, std::uint64_t& at) {
    std::size_t have = kBlfObjBase, from = 1;
    for (;;) {
      const std::uint8_t* e = win + have;
      const std::uint8_t* hit = std::search(static_cast<const std::uint8_t*>(win + from), e, kBlfSig, kBlfSig + 4);
      if (hit != e) {
        std::size_t k = static_cast<std::size_t>(hit - win);
        std::memmove(win, hit, have - k);
        have -= k;
        at += k;
        std::size_t need = kBlfObjBase - have;
        return read(win + have, need) == need;
      }
      // Keep the last three bytes: they may begin the signature.
      std::size_t keep = std::min<std::size_t>(have, 3);
      std::memmove(win, win + have - keep, keep);
      at += have - keep;
      have = keep;
      std::size_t got = read(win + have, kBlfObjBase - have);
      if (got == 0) return false;
      have += got;
      from = 0;
    }
  }

  // Drops what is held of the current containers: the next object is the first "LOBJ" found.
  void drop_data() {
    data_.clear();
    pos_ = boundary_ = 0;
    skip_ = 0;
    resync_ = true;
  }

  // Reads top-level objects up to the next usable container; false at the end of input.
  bool load_container() {
    for (;;) {
      std::uint8_t h[kBlfObjBase];
      std::uint64_t at = offset_;
      std::size_t got = read(h, sizeof h);
      if (got == 0) return false;
      if (got < sizeof h) {
        report(at, "truncated object header: the file ends after " + std::to_string(got) + " of its " +
                       std::to_string(kBlfObjBase) + " bytes");
        return false;
      }
      if (std::memcmp(h, "LOBJ", 4) != 0) {
        if (!quiet_resync_)
          report(at, "expected an object signature 'LOBJ', got " + blf_quote_bytes(h, 4) +
                         " (searching for the next object)");
        quiet_resync_ = false;
        if (!find_signature(h, at)) return false;
        drop_data();
      }
      quiet_resync_ = false;
      const std::uint32_t size = blf_get32(h + 8);
      const std::uint32_t type = blf_get32(h + 12);
      const std::uint64_t padded = std::uint64_t{size} + size % 4;  // Vector pads by size % 4
      if (size < kBlfObjBase) {
        report(at, "object size " + std::to_string(size) + " is smaller than the object header's " +
                       std::to_string(kBlfObjBase) + " bytes (searching for the next object)");
        quiet_resync_ = true;
        drop_data();
        continue;
      }
      if (type != kBlfLogContainer) {
        // Top-level objects other than containers hold nothing python-can reads either.
        ++objects_;
        ++stats_.lines;
        ++stats_.skipped;
        ++stats_.events_skipped;
        if (!discard(padded - kBlfObjBase) && offset_ < at + size) {
          report(at, object_name(objects_, type) + " of " + std::to_string(size) + " bytes: the file ends after " +
                         std::to_string(offset_ - at));
          return false;
        }
        continue;
      }
      const std::size_t body = size - kBlfObjBase;
      if (body < kBlfContainerHeader || body - kBlfContainerHeader > compressBound(kBlfMaxContainer)) {
        report(at, "container of " + std::to_string(size) + " bytes: expected " +
                       std::to_string(kBlfObjBase + kBlfContainerHeader) + " to " +
                       std::to_string(kBlfObjBase + kBlfContainerHeader + compressBound(kBlfMaxContainer)) +
                       " (a container holds at most 4 MiB; python-can writes 128 KiB)");
        drop_data();
        if (!discard(padded - kBlfObjBase)) return false;
        continue;
      }
      packed_.resize(body);
      got = read(packed_.data(), body);
      if (got < body) {
        report(at, "truncated container: its " + std::to_string(size) + " bytes end the file after " +
                       std::to_string(offset_ - at));
        drop_data();
        return false;
      }
      discard(size % 4);  // padding; a file may end without it
      const std::uint16_t method = blf_get16(packed_.data());
      const std::uint32_t declared = blf_get32(packed_.data() + 8);
      const std::uint8_t* z = packed_.data() + kBlfContainerHeader;
      const std::size_t zn = body - kBlfContainerHeader;

      // Keep the start of an object the last container cut, then append this one's data.
      const std::size_t tail = data_.size() - pos_;
      if (tail > 0) std::memmove(data_.data(), data_.data() + pos_, tail);
      data_.resize(tail);
      pos_ = 0;
      boundary_ = tail;
      prev_at_ = cur_at_;
      cur_at_ = at;
      if (method == kBlfStored) {
        if (zn > kBlfMaxContainer) {
          report(at, "stored container of " + std::to_string(zn) + " bytes: a container holds at most 4 MiB");
          drop_data();
          continue;
        }
        data_.insert(data_.end(), z, z + zn);
        return true;
      }
      if (method != kBlfZlib) {
        report(at, "unknown compression method " + std::to_string(method) + " (expected 0, stored, or 2, zlib)");
        drop_data();
        continue;
      }
      if (declared > kBlfMaxContainer) {
        report(at, "container declares " + std::to_string(declared) +
                       " uncompressed bytes: a container holds at most 4 MiB (python-can writes 128 KiB)");
        drop_data();
        continue;
      }
      if (const char* why = inflate_into(z, zn, tail, declared)) {
        report(at, why);
        drop_data();
        continue;
      }
      return true;
    }
  }

  // Inflates the container's data after data_[0, tail); nullptr or what is wrong.
  const char* inflate_into(const std::uint8_t* z, std::size_t zn, std::size_t tail, std::uint32_t declared) {
    if (!zinit_) {
      if (inflateInit(&zs_) != Z_OK) throw std::runtime_error("zlib: cannot initialise inflate");
      zinit_ = true;
    } else {
      inflateReset(&zs_);
    }
    // One byte more than declared, to tell "more than declared" from "exactly".
    data_.resize(tail + declared + 1);
    zs_.next_in = const_cast<Bytef*>(z);
    zs_.avail_in = static_cast<uInt>(zn);
    zs_.next_out = data_.data() + tail;
    zs_.avail_out = declared + 1;
    const int rc = inflate(&zs_, Z_FINISH);
    const std::size_t produced = declared + 1 - zs_.avail_out;
    data_.resize(tail + std::min<std::size_t>(produced, declared));
    if (rc == Z_STREAM_END && produced <= declared) return nullptr;
    if (produced > declared) {
      error_ = "zlib data inflates to more than the " + std::to_string(declared) + " bytes the container declares";
    } else if (rc == Z_BUF_ERROR || rc == Z_OK) {
      error_ = "zlib data ends early: truncated or corrupt container";
    } else {
      error_ = std::string("corrupt zlib data: ") + (zs_.msg ? zs_.msg : "error " + std::to_string(rc));
    }
    return error_.c_str();
  }

  // The next object in data_[pos_, end); more when it needs the next container.
  Step parse_object(Frame& f) {
    const std::size_t size = data_.size();
    if (skip_ > 0) {
      std::size_t k = static_cast<std::size_t>(std::min<std::uint64_t>(skip_, size - pos_));
      pos_ += k;
      skip_ -= k;
      if (skip_ > 0) return Step::more;
    }
    if (pos_ == size) return Step::more;
    const std::uint8_t* d = data_.data();
    std::size_t p = 0;
    if (resync_) {
      const std::uint8_t* hit = std::search(d + pos_, d + size, kBlfSig, kBlfSig + 4);
      if (hit == d + size) {
        pos_ = std::max(pos_, size >= 3 ? size - 3 : 0);
        return Step::more;
      }
      p = static_cast<std::size_t>(hit - d);
      resync_ = false;
    } else {
      // The next object starts within 8 bytes, after the previous one's padding.
      const std::size_t window = std::min(size, pos_ + 8);
      const std::uint8_t* hit = std::search(d + pos_, d + window, kBlfSig, kBlfSig + 4);
      if (hit == d + window) {
        if (pos_ + 8 > size) return Step::more;
        report(origin(pos_), "object " + std::to_string(objects_ + 1) + ": expected the object signature 'LOBJ', got " +
                                 blf_quote_bytes(d + pos_, 4) + " (searching for the next object)");
        resync_ = true;
        ++pos_;
        return Step::again;
      }
      p = static_cast<std::size_t>(hit - d);
    }
    pos_ = p;
    if (size - p < kBlfObjBase) return Step::more;
    const std::uint16_t version = blf_get16(d + p + 6);
    const std::uint32_t osize = blf_get32(d + p + 8);
    const std::uint32_t type = blf_get32(d + p + 12);
    const std::uint64_t index = objects_ + 1;
    if (osize < kBlfObjBase) {
      report(origin(p), object_name(index, type) + ": size " + std::to_string(osize) +
                            " is smaller than the object header's 16 bytes (searching for the next object)");
      ++objects_;
      resync_ = true;
      pos_ = p + 4;
      return Step::again;
    }
    if (!blf_type_name(type)) {
      // Not a frame: skipped whatever its size, also when it continues in later containers.
      ++objects_;
      ++stats_.lines;
      ++stats_.skipped;
      ++stats_.events_skipped;
      if (osize <= size - p) {
        pos_ = p + osize;
      } else {
        skip_ = osize - (size - p);
        pos_ = size;
      }
      return Step::again;
    }
    if (osize > kBlfMaxFrameObject) {
      report(origin(p), object_name(index, type) + ": size " + std::to_string(osize) + " is beyond the " +
                            std::to_string(kBlfMaxFrameObject) +
                            " bytes a frame object may take (searching for the next object)");
      ++objects_;
      resync_ = true;
      pos_ = p + 4;
      return Step::again;
    }
    if (osize > size - p) return Step::more;  // continues in the next container
    ++objects_;
    ++stats_.lines;
    pos_ = p + osize;
    std::size_t header = 0;
    if (version == 1) header = kBlfObjHeaderV1;
    else if (version == 2) header = kBlfObjHeaderV2;
    else {
      report(origin(p), object_name(index, type) + ": unknown object header version " + std::to_string(version) +
                            " (expected 1 or 2)");
      return Step::again;
    }
    const std::size_t body = blf_body_size(type);
    if (osize < header + body) {
      report(origin(p), object_name(index, type) + ": size " + std::to_string(osize) + " is smaller than its " +
                            std::to_string(header) + "-byte header and " + std::to_string(body) + "-byte body");
      return Step::again;
    }
    const std::uint8_t* o = d + p;
    const std::uint32_t time_flags = blf_get32(o + 16);
    const std::uint64_t stamp = blf_get64(o + 24);  // same place in both header versions
    const unsigned unit = time_flags == kBlfTimeTenMicros ? 10'000 : 1;  // else 1 ns (python-can's rule)
    const __int128 at_ns = static_cast<__int128>(base_ns_) + static_cast<__int128>(stamp) * unit;
    if (at_ns > INT64_MAX || at_ns < INT64_MIN) {
      report(origin(p), object_name(index, type) + ": time stamp " + std::to_string(stamp) +
                            (unit == 1 ? " ns" : " x 10 us") + " from the start falls outside the years 1677-2262");
      return Step::again;
    }
    f.t_ns = static_cast<std::int64_t>(at_ns);
    if (const char* why = decode_body(type, o + header, osize - header, f)) {
      report(origin(p), object_name(index, type) + ": " + why);
      return Step::again;
    }
    return Step::frame;
  }

  // Fills f from an object's body of n bytes; nullptr or what is wrong.
  const char* decode_body(std::uint32_t type, const std::uint8_t* b, std::size_t n, Frame& f) {
    std::uint32_t channel = 0, id = 0;
    std::size_t dlc = 0, valid = 0;
    const std::uint8_t* data = nullptr;
    switch (type) {
      case kBlfCanMessage:
      case kBlfCanMessage2:
        channel = blf_get16(b);
        f.rtr = b[2] & kBlfRemote;
        dlc = b[3];
        id = blf_get32(b + 4);
        data = b + 8;
        valid = 8;
        break;
      case kBlfCanFdMessage:
        channel = blf_get16(b);
        f.rtr = b[2] & kBlfRemote;
        dlc = b[3];
        id = blf_get32(b + 4);
        f.fd = b[13] & kBlfFdEdl;
        f.brs = f.fd && (b[13] & kBlfFdBrs);
        f.esi = f.fd && (b[13] & kBlfFdEsi);
        valid = std::min<std::size_t>(b[14], kMaxFdLen);
        data = b + 20;
        break;
      case kBlfCanFdMessage64: {
        channel = b[0];
        dlc = b[1];
        valid = b[2];
        id = blf_get32(b + 4);
        const std::uint32_t flags = blf_get32(b + 12);
        f.rtr = flags & kBlf64Rtr;
        f.fd = flags & kBlf64Edl;
        f.brs = f.fd && (flags & kBlf64Brs);
        f.esi = f.fd && (flags & kBlf64Esi);
        if (valid > kMaxFdLen || n < kBlfCanFd64Body + valid) {
          error_ = std::to_string(valid) + " valid data bytes do not fit the object's " +
                   std::to_string(n - kBlfCanFd64Body) + " bytes of data";
          return error_.c_str();
        }
        data = b + kBlfCanFd64Body;
        break;
      }
      default: {  // CAN_ERROR_EXT: channel, length, flags, ecc, position, dlc, frame length, id, ext flags, data
        channel = blf_get16(b);
        f.error = true;
        f.extended = b[19] & 0x80;
        f.id = blf_get32(b + 16) & kMaxExtendedId;
        f.len = static_cast<std::uint8_t>(std::min<std::size_t>(b[10], kMaxClassicLen));
        std::memcpy(f.data.data(), b + 24, f.len);
        f.bus = buses_.name(channel > 0 ? channel - 1 : 0);
        return nullptr;
      }
    }
    f.extended = id & kBlfExtendedId;
    f.id = id & kMaxExtendedId;
    if (!f.extended && f.id > kMaxStandardId) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "11-bit id 0x%X is above 0x7FF (no 29-bit flag)", f.id);
      error_ = buf;
      return error_.c_str();
    }
    if (dlc > 15) {
      error_ = "DLC " + std::to_string(dlc) + ": expected 0-15";
      return error_.c_str();
    }
    if (f.fd && f.rtr) return "a CAN FD frame with the remote (RTR) flag: CAN FD has no remote frames";
    f.len = static_cast<std::uint8_t>(dlc_to_len(static_cast<std::uint8_t>(dlc), f.fd));
    if (!f.rtr) std::memcpy(f.data.data(), data, std::min<std::size_t>(valid, f.len));
    f.bus = buses_.name(channel > 0 ? channel - 1 : 0);
    return nullptr;
  }

  // At the end of input: what is left of the containers must be padding.
  void check_end() {
    if (skip_ > 0) {
      report(cur_at_, "the file ends inside object " + std::to_string(objects_) + ", " + std::to_string(skip_) +
                          " bytes short");
      return;
    }
    if (resync_) return;
    const std::uint8_t* d = data_.data();
    std::size_t p = pos_;
    while (p < data_.size() && d[p] == 0) ++p;
    if (p == data_.size()) return;
    if (data_.size() - p >= kBlfObjBase && std::memcmp(d + p, "LOBJ", 4) == 0) {
      report(origin(p), object_name(objects_ + 1, blf_get32(d + p + 12)) + " of " + std::to_string(blf_get32(d + p + 8)) +
                            " bytes is cut short: the file ends after " + std::to_string(data_.size() - p) +
                            " of them");
    } else {
      report(origin(p), "the file ends inside the header of object " + std::to_string(objects_ + 1) + " (" +
                            std::to_string(data_.size() - p) + " bytes)");
    }
  }

  const LogReadOptions opts_;
  std::unique_ptr<LineReader> in_;
  BusNumbering buses_;
  LogReadStats stats_;
  std::string error_;

  bool started_ = false;
  bool ended_ = false;
  bool quiet_resync_ = false;  // the next signature mismatch was reported already
  bool resync_ = false;        // the next object is the first "LOBJ" in data_
  std::int64_t base_ns_ = 0;
  std::uint64_t offset_ = 0;   // bytes read from the file
  std::uint64_t objects_ = 0;  // objects met so far (containers not counted)
  std::uint64_t skip_ = 0;     // bytes of a skipped object still to come

  std::vector<std::uint8_t> packed_;  // one container as stored
  std::vector<std::uint8_t> data_;    // its data, after what the last one cut
  std::size_t pos_ = 0;
  std::size_t boundary_ = 0;  // data_[0, boundary_) came from the container before
  std::uint64_t prev_at_ = 0, cur_at_ = 0;
  z_stream zs_{};
  bool zinit_ = false;
};

[[noreturn]] void blf_throw_errno(const char* what, const std::string& name, int err) {
  throw std::runtime_error(std::string("cannot ") + what + " '" + name + "': " + std::strerror(err));
}

std::int64_t blf_floor_ms(std::int64_t ns) { return ns >= 0 ? ns / 1'000'000 : -((-(ns + 1)) / 1'000'000) - 1; }

class BlfWriter final : public LogWriter {
 public:
  BlfWriter(int fd, bool owns_fd, std::string target, off_t origin)
      : fd_(fd), owns_fd_(owns_fd), target_(std::move(target)), origin_(origin) {
    buf_.reserve(kBlfWriteContainer);
    try {
      write_all(header().data(), kBlfFileHeaderSize);
    } catch (...) {
      if (owns_fd_) ::close(fd_);
      throw;
    }
  }
  ~BlfWriter() override {
    try {
      close();
    } catch (...) {
      // Reported only through an explicit close().
    }
  }
  BlfWriter(const BlfWriter&) = delete;
  BlfWriter& operator=(const BlfWriter&) = delete;

  void write(const Frame& f) override {
    check_writable(f);
    if (closed_) throw std::logic_error("write after close");
    if (f.error && (f.fd || f.len > kMaxClassicLen)) {
      ++dropped_errors_;
      return;
    }
    const std::uint64_t channel = bus_number(f.bus).value_or(0) + 1;
    const bool fd64 = f.fd && !f.error;
    if (channel > (fd64 ? 0xFFu : 0xFFFFu)) {
      ++dropped_channels_;
      return;
    }
    if (!started_) {
      started_ = true;
      // Stamps count from the first frame's millisecond, which the header's SYSTEMTIME holds.
      start_ms_ = blf_floor_ms(f.t_ns);
      // The earliest millisecond has no whole start in an int64 of ns: take the next.
      if (start_ms_ < INT64_MIN / 1'000'000) ++start_ms_;
      stop_ns_ = f.t_ns;
    }
    stop_ns_ = std::max(stop_ns_, f.t_ns);
    const std::int64_t start_ns = start_ms_ * 1'000'000;
    const std::uint64_t stamp =
        f.t_ns > start_ns ? static_cast<std::uint64_t>(f.t_ns) - static_cast<std::uint64_t>(start_ns) : 0;

    std::uint8_t o[kBlfObjHeaderV1 + kBlfCanFd64Body + kMaxFdLen + 4] = {};
    std::uint8_t* b = o + kBlfObjHeaderV1;
    std::size_t body = 0;
    std::uint32_t type = 0;
    const std::uint32_t id = f.id | (f.extended ? kBlfExtendedId : 0);
    if (f.error) {
      type = kBlfCanErrorExt;
      body = kBlfErrorExtBody;
      blf_put16(b, channel);
      b[10] = f.len;
      blf_put32(b + 16, id);
      std::memcpy(b + 24, f.data.data(), f.len);
    } else if (f.fd) {
      type = kBlfCanFdMessage64;
      body = kBlfCanFd64Body + f.len;
      b[0] = static_cast<std::uint8_t>(channel);
      b[1] = len_to_dlc(f.len);
      b[2] = f.len;
      blf_put32(b + 4, id);
      blf_put32(b + 12, kBlf64Edl | (f.brs ? kBlf64Brs : 0) | (f.esi ? kBlf64Esi : 0));
      std::memcpy(b + kBlfCanFd64Body, f.data.data(), f.len);
    } else {
      type = kBlfCanMessage;
      body = kBlfCanMsgBody;
      blf_put16(b, channel);
      b[2] = f.rtr ? kBlfRemote : 0;
      b[3] = f.len;
      blf_put32(b + 4, id);
      if (!f.rtr) std::memcpy(b + 8, f.data.data(), f.len);
    }
    const std::size_t size = kBlfObjHeaderV1 + body;
    std::memcpy(o, "LOBJ", 4);
    blf_put16(o + 4, kBlfObjHeaderV1);
    blf_put16(o + 6, 1);
    blf_put32(o + 8, size);
    blf_put32(o + 12, type);
    blf_put32(o + 16, kBlfTimeOneNanos);
    blf_put64(o + 24, stamp);
    const std::size_t padded = size + size % 4;  // zeros, as Vector pads
    if (buf_.size() + padded > kBlfWriteContainer) write_container();
    buf_.insert(buf_.end(), o, o + padded);
    ++objects_;
  }

  // Writes what is buffered as a container and patches the header, so a recording that is
  // killed later still reads to here with the right counts.
  void flush() override {
    if (closed_) return;
    write_container();
    patch_header();
  }

  void close() override {
    if (closed_) return;
    closed_ = true;
    try {
      write_container();
      patch_header();
    } catch (...) {
      close_fd();
      throw;
    }
    if (owns_fd_ && ::close(fd_) != 0) {
      owns_fd_ = false;
      blf_throw_errno("write", target_, errno);
    }
    owns_fd_ = false;
  }

  std::uint64_t dropped() const override { return dropped_errors_ + dropped_channels_; }
  std::string dropped_reasons() const override {
    std::string s;
    if (dropped_errors_)
      s += std::to_string(dropped_errors_) +
           " error frame(s) marked CAN FD or longer than 8 bytes (CAN_ERROR_EXT holds 8)";
    if (dropped_channels_) {
      if (!s.empty()) s += ", ";
      s += std::to_string(dropped_channels_) +
           " frame(s) on a bus numbered beyond BLF's channels (CAN FD: up to 254, classic: up to 65534)";
    }
    return s;
  }

 private:
  void close_fd() {
    if (owns_fd_) ::close(fd_);
    owns_fd_ = false;
  }

  void write_all(const std::uint8_t* p, std::size_t n) {
    while (n > 0) {
      ssize_t r = ::write(fd_, p, n);
      if (r < 0) {
        if (errno == EINTR) continue;
        blf_throw_errno("write", target_, errno);
      }
      p += r;
      n -= static_cast<std::size_t>(r);
    }
  }

  void write_container() {
    if (buf_.empty()) return;
    const std::size_t head = kBlfObjBase + kBlfContainerHeader;
    uLongf zn = compressBound(static_cast<uLong>(buf_.size()));
    packed_.assign(head + zn + 3, 0);
    if (compress2(packed_.data() + head, &zn, buf_.data(), static_cast<uLong>(buf_.size()), Z_DEFAULT_COMPRESSION) !=
        Z_OK)
      throw std::runtime_error("cannot write '" + target_ + "': zlib failed to compress a container");
    const std::size_t size = head + zn;
    std::uint8_t* h = packed_.data();
    std::memcpy(h, "LOBJ", 4);
    blf_put16(h + 4, kBlfObjBase);
    blf_put16(h + 6, 1);
    blf_put32(h + 8, size);
    blf_put32(h + 12, kBlfLogContainer);
    blf_put16(h + 16, kBlfZlib);
    blf_put32(h + 24, buf_.size());
    const std::size_t padded = size + size % 4;  // packed_ was zeroed: the padding is
    const std::size_t raw = buf_.size();
    buf_.clear();
    write_all(packed_.data(), padded);
    file_size_ += padded;
    uncompressed_ += head + raw;
  }

  std::array<std::uint8_t, kBlfFileHeaderSize> header() const {
    std::array<std::uint8_t, kBlfFileHeaderSize> h{};
    std::memcpy(h.data(), "LOGG", 4);
    blf_put32(h.data() + 4, kBlfFileHeaderSize);
    // Application 0 (unknown) 0.0.0; the BLF version python-can writes, 2.6.8.1.
    h[12] = 2;
    h[13] = 6;
    h[14] = 8;
    h[15] = 1;
    blf_put64(h.data() + 16, file_size_);
    blf_put64(h.data() + 24, uncompressed_);
    blf_put32(h.data() + 32, objects_);
    if (started_) {
      BlfSystemTime a = blf_systemtime(start_ms_), z = blf_systemtime(std::max(start_ms_, blf_floor_ms(stop_ns_)));
      for (int i = 0; i < 8; ++i) {
        blf_put16(h.data() + 40 + 2 * i, a.v[i]);
        blf_put16(h.data() + 56 + 2 * i, z.v[i]);
      }
    }
    return h;
  }

  void patch_header() {
    auto h = header();
    std::size_t done = 0;
    while (done < h.size()) {
      ssize_t r = ::pwrite(fd_, h.data() + done, h.size() - done, origin_ + static_cast<off_t>(done));
      if (r < 0) {
        if (errno == EINTR) continue;
        blf_throw_errno("write", target_, errno);
      }
      done += static_cast<std::size_t>(r);
    }
  }

  int fd_;
  bool owns_fd_;
  std::string target_;
  off_t origin_;
  bool closed_ = false;
  bool started_ = false;
  std::int64_t start_ms_ = 0;
  std::int64_t stop_ns_ = 0;
  std::uint64_t objects_ = 0;
  std::uint64_t file_size_ = kBlfFileHeaderSize;
  std::uint64_t uncompressed_ = kBlfFileHeaderSize;
  std::uint64_t dropped_errors_ = 0;
  std::uint64_t dropped_channels_ = 0;
  std::vector<std::uint8_t> buf_;     // the objects of the next container
  std::vector<std::uint8_t> packed_;  // that container as written
};

}  // namespace

namespace detail {

std::unique_ptr<LogReader> make_blf_reader(std::unique_ptr<LineReader> in, const LogReadOptions& opts) {
  return std::make_unique<BlfReader>(std::move(in), opts);
}

std::unique_ptr<LogWriter> make_blf_writer(const std::string& path) {
  const bool stdout_ = path == "-";
  int fd = 1;
  struct stat st {};
  // A named pipe would block open() until a reader came, and then not seek.
  const bool fifo = !stdout_ && ::stat(path.c_str(), &st) == 0 && (S_ISFIFO(st.st_mode) || S_ISSOCK(st.st_mode));
  if (!stdout_ && !fifo) {
    fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (fd < 0) blf_throw_errno("create", path, errno);
  }
  const off_t origin = fifo ? -1 : ::lseek(fd, 0, SEEK_CUR);
  const int fl = fifo ? 0 : ::fcntl(fd, F_GETFL);
  if (origin < 0 || (fl >= 0 && (fl & O_APPEND))) {
    if (!stdout_ && !fifo) ::close(fd);
    throw std::runtime_error(
        "cannot write BLF to '" + path + "': " + (stdout_ ? "standard output" : std::string("it")) +
        (origin < 0 ? " is not seekable (a pipe or terminal)" : " is open for appending") +
        ", and BLF's file header is patched with the object count and times when the log is closed; "
        "write to a file instead" +
        (stdout_ ? " (name one, or redirect stdout with '>')" : ""));
  }
  return std::make_unique<BlfWriter>(fd, !stdout_, path, origin);
}

}  // namespace detail

}  // namespace sail::can
