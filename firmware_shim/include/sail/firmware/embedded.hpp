// Data compiled into the firmware so it needs no install path (cmake/embed_text.cmake).
#pragma once

namespace sail::dbc {
// dbc/sail_firmware.dbc: the firmware's telemetry messages (target sail_firmware_dbc).
const char* sail_firmware_text();
inline constexpr const char* kSailFirmwareName = "sail_firmware.dbc";
}  // namespace sail::dbc

namespace sail::fw {
// vehicle_model/data/i24_corridor.json (format sail.i24_corridor/1), the default corridor.
const char* i24_corridor_text();
}  // namespace sail::fw
