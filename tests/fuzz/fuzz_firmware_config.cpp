// The firmware config parser (FirmwareConfig::from_text) on arbitrary bytes. Invariants:
// refused with std::invalid_argument naming the config ("firmware config: ..."), nothing
// else thrown; an accepted config builds a Firmware (the stages accept what the parser
// accepted) and its to_json() reads back to the same config.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "sail/firmware/firmware.hpp"

using namespace sail::firmware;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  FirmwareConfig c;
  try {
    c = FirmwareConfig::from_text(text);
  } catch (const std::invalid_argument& e) {
    if (std::string_view(e.what()).rfind("firmware config: ", 0) != 0) __builtin_trap();
    return 0;
  }
  const nlohmann::json j = c.to_json();
  if (FirmwareConfig::from_json(j).to_json() != j) __builtin_trap();
  Firmware fw(c);  // throws (uncaught: a crash) if a stage refuses what the parser accepted
  return 0;
}
