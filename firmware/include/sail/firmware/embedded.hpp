// Data compiled into the firmware so it needs no install path (cmake/embed_text.cmake); the
// default corridor table is sail_corridor's (sail/corridor/corridor.hpp).
#pragma once

namespace sail::dbc {
// dbc/sail_firmware.dbc: the firmware's telemetry messages (target sail_firmware_dbc).
const char* sail_firmware_text();
inline constexpr const char* kSailFirmwareName = "sail_firmware.dbc";
}  // namespace sail::dbc
