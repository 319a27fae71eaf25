// The VSL responses a firmware received, one JSON line each (vsl.jsonl): what the bench
// records beside bus.log and gps.nmea, and what `sail-bench replay` feeds back to the
// firmware core on its recorded timing. The same format whoever records it: the lockstep
// bench, or sail-firmware on the real bench (--vsl-log).
//
//   {"t_ns":N,"id":N,"status":200,"snapshot":{...}}       a body that is JSON, inline
//   {"t_ns":N,"id":N,"status":304}                        not modified, no body
//   {"t_ns":N,"id":N,"status":200,"body":"<html>..."}     a body that is not JSON, as a string
//   {"t_ns":N,"id":N,"status":0,"error":"timeout ..."}    the transport failed
//
// t_ns is when the firmware core was handed the response (its clock: the bus's).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "sail/firmware/firmware.hpp"

namespace sail::firmware {

// Whether the caller knows the body is JSON (the lockstep feed's own text) or it must be
// checked (a real server's answer may be anything).
enum class VslBodyKind { json, unchecked };

// One line, without the line break. A JSON body goes inline with its line breaks
// removed (JSON holds them only as whitespace); any other body as a JSON string
// (invalid UTF-8 replaced), so the line is always one JSON object.
std::string vsl_record_line(const VslResponse& response, std::int64_t t_ns, VslBodyKind kind);

struct VslRecord {
  std::int64_t t_ns = 0;
  VslResponse response;  // not_modified when status is 304
};

// Parses one line back. t_ns, id and status must be whole numbers in range (t_ns and id
// >= 0, status 0-999): std::invalid_argument "t_ns: expected an integer of nanoseconds
// >= 0, got 1e+30"; for a line that is not such an object otherwise (a missing key, a
// wrong type, not JSON) nlohmann-json's message.
VslRecord parse_vsl_record_line(std::string_view line);

}  // namespace sail::firmware
