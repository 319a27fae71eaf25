// The Vector BLF reader on arbitrary bytes (invariants: log_target.hpp).
#include <cstdint>
#include <string_view>

#include "log_target.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return sail::can::fuzz::fuzz_log(sail::can::LogFormat::blf, data, size);
}
