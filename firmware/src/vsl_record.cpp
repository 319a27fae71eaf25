#include "sail/firmware/vsl_record.hpp"
#include "sail/text/json_document.hpp"

#include <algorithm>
#include <cstdint>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace sail::firmware {

std::string vsl_record_line(const VslResponse& r, std::int64_t t_ns, VslBodyKind kind) {
  std::string line = "{\"t_ns\":" + std::to_string(t_ns) + ",\"id\":" + std::to_string(r.id) +
                     ",\"status\":" + std::to_string(r.http_status);
  if (!r.body.empty()) {
    if (kind == VslBodyKind::json || nlohmann::json::accept(r.body)) {
      line += ",\"snapshot\":";
      const std::size_t at = line.size();
      line += r.body;
      line.erase(std::remove(line.begin() + static_cast<std::ptrdiff_t>(at), line.end(), '\n'), line.end());
    } else {
      line += ",\"body\":" + nlohmann::json(r.body).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    }
  }
  if (!r.error.empty())
    line += ",\"error\":" + nlohmann::json(r.error).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  line += '}';
  return line;
}

namespace {

// The key's value as a whole number in [min, max]: not a float (1e30 would not fit), not
// beyond int64 (an unsigned 2^63), not a string.
std::int64_t integer(const nlohmann::json& j, const char* key, std::int64_t min, std::int64_t max, const char* what) {
  const nlohmann::json& v = j.at(key);
  bool ok = v.is_number_integer();
  if (ok && v.is_number_unsigned()) ok = v.get<std::uint64_t>() <= static_cast<std::uint64_t>(max);
  else if (ok) ok = v.get<std::int64_t>() >= min && v.get<std::int64_t>() <= max;
  if (!ok) throw std::invalid_argument(std::string(key) + ": expected " + what + ", got " + v.dump());
  return v.get<std::int64_t>();
}

}  // namespace

VslRecord parse_vsl_record_line(std::string_view line) {
  try {
    const auto j = sail::text::parse_json_document(line);
    if (!j.is_object())
      throw std::invalid_argument("expected an object {\"t_ns\", \"id\", \"status\", ...}, got " + std::string(j.type_name()));
    VslRecord r;
    r.t_ns = integer(j, "t_ns", 0, INT64_MAX, "an integer of nanoseconds >= 0");
    r.response.id = integer(j, "id", 0, INT64_MAX, "an integer >= 0");
    r.response.http_status = static_cast<int>(integer(j, "status", 0, 999, "an HTTP status 0-999 (0: the transport failed)"));
    r.response.not_modified = r.response.http_status == 304;
    if (j.contains("snapshot")) r.response.body = j.at("snapshot").dump();
    else if (j.contains("body")) r.response.body = j.at("body").get<std::string>();
    if (j.contains("error")) r.response.error = j.at("error").get<std::string>();
    return r;
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(e.what());
  }
}

}  // namespace sail::firmware
