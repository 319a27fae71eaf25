// Helpers for the firmware tests: car frames through the project DBC, NMEA sentences,
// and a scripted car that feeds a Firmware in simulated time.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "sail/can/codec.hpp"
#include "sail/can/integrity.hpp"
#include "sail/firmware/firmware.hpp"

namespace sail::firmware::test {

inline constexpr std::int64_t kMs = 1000000;
inline constexpr std::int64_t kS = 1000000000;

// Encodes a project-DBC message with its Toyota checksum (when it has one).
inline can::Frame car_frame(const std::string& name, const std::map<std::string, can::SignalInput>& values) {
  const can::Codec& c = project_codec();
  can::EncodeResult r = c.encode(name, values);
  const can::CompiledMessage* m = c.find(name);
  can::apply_checksum(r.frame, *m);
  return r.frame;
}

inline std::string nmea_frame(const std::string& body) {
  unsigned x = 0;
  for (char ch : body) x ^= static_cast<unsigned char>(ch);
  char tail[8];
  std::snprintf(tail, sizeof tail, "*%02X", x);
  return "$" + body + tail;
}

inline std::string nmea_angle(double deg, bool lat) {
  const double a = std::abs(deg);
  const int d = static_cast<int>(a);
  const double m = (a - d) * 60.0;
  char buf[32];
  std::snprintf(buf, sizeof buf, lat ? "%02d%07.4f" : "%03d%07.4f", d, m);
  return buf;
}

// RMC with status A at (lat, lon).
inline std::string rmc(double lat, double lon, double speed_mps = 25.0, double course = 270.0) {
  char body[160];
  std::snprintf(body, sizeof body, "GPRMC,120000.00,A,%s,%c,%s,%c,%.2f,%.2f,121226,,,A", nmea_angle(lat, true).c_str(),
                lat < 0 ? 'S' : 'N', nmea_angle(lon, false).c_str(), lon < 0 ? 'W' : 'E', speed_mps / (1852.0 / 3600.0),
                course);
  return nmea_frame(body);
}

inline std::string gga(double lat, double lon, int quality = 1) {
  char body[160];
  std::snprintf(body, sizeof body, "GPGGA,120000.00,%s,%c,%s,%c,%d,10,0.9,180.0,M,-30.0,M,,", nmea_angle(lat, true).c_str(),
                lat < 0 ? 'S' : 'N', nmea_angle(lon, false).c_str(), lon < 0 ? 'W' : 'E', quality);
  return nmea_frame(body);
}

// The car's side of the bus, as the firmware needs it: engaged cruise at speed v.
struct ScriptedCar {
  double v_mps = 25.0;
  double set_speed_kph = 110.0;
  int cruise_state = 8;
  bool gas_released = true;
  bool brake_pressed = false;
  double lead_distance_m = 252.0;  // none
  double track_long_m = 0.0, track_lat_m = 0.0, track_rel_mps = 0.0;
  bool track_valid = false;

  std::int64_t next_speed = 0, next_pcm = 0, next_dsu = 0, next_track = 0;

  // Frames due up to t (SPEED 50 Hz, PCM_CRUISE(_2) 33 Hz, DSU_CRUISE 5 Hz, TRACK_A_0 20 Hz).
  std::vector<can::Frame> frames_until(std::int64_t t) {
    std::vector<can::Frame> out;
    while (next_speed <= t) {
      auto f = car_frame("SPEED", {{"SPEED", v_mps * 3.6}});
      f.t_ns = next_speed;
      out.push_back(f);
      next_speed += 20 * kMs;
    }
    while (next_pcm <= t) {
      auto f = car_frame("PCM_CRUISE", {{"CRUISE_STATE", double(cruise_state)}, {"GAS_RELEASED", gas_released ? 1.0 : 0.0},
                                        {"CRUISE_ACTIVE", cruise_state >= 8 ? 1.0 : 0.0}});
      f.t_ns = next_pcm;
      out.push_back(f);
      auto f2 = car_frame("PCM_CRUISE_2", {{"SET_SPEED", set_speed_kph}, {"MAIN_ON", 1.0},
                                           {"BRAKE_PRESSED", brake_pressed ? 1.0 : 0.0}});
      f2.t_ns = next_pcm;
      out.push_back(f2);
      next_pcm += 30 * kMs;
    }
    while (next_dsu <= t) {
      auto f = car_frame("DSU_CRUISE", {{"LEAD_DISTANCE", lead_distance_m}, {"MAIN_ON", 1.0}});
      f.t_ns = next_dsu;
      out.push_back(f);
      next_dsu += 200 * kMs;
    }
    while (next_track <= t) {
      auto f = car_frame("TRACK_A_0", {{"LONG_DIST", track_long_m}, {"LAT_DIST", track_lat_m},
                                       {"REL_SPEED", track_rel_mps}, {"VALID", track_valid ? 1.0 : 0.0}});
      f.t_ns = next_track;
      out.push_back(f);
      next_track += 50 * kMs;
    }
    return out;
  }
};

// Decodes ACC_CONTROL into signal name -> value.
inline std::map<std::string, double> decode(const can::Frame& f, const can::Codec& c = project_codec()) {
  std::map<std::string, double> out;
  for (const auto& s : c.decode(f)) out[s.signal->name] = s.value;
  return out;
}

}  // namespace sail::firmware::test
