#include "sail/firmware/vsl_record.hpp"
#include "sail/text/json_document.hpp"

#include <algorithm>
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

VslRecord parse_vsl_record_line(std::string_view line) {
  try {
    const auto j = sail::text::parse_json_document(line);
    VslRecord r;
    r.t_ns = j.at("t_ns").get<std::int64_t>();
    r.response.id = j.at("id").get<std::int64_t>();
    r.response.http_status = j.at("status").get<int>();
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
