// sail-can info: a DBC's messages, signals and cycle times.
#include <algorithm>
#include <cstdio>

#include "sail/can/codec.hpp"

#include "sail_can.hpp"

namespace sail::can_tool {

int run_info(const std::vector<std::string>& dbcs, bool strict) {
  Database db = load_dbcs(dbcs, strict);
  const std::size_t imported = db.files.size() - std::min(db.files.size(), dbcs.size());
  std::printf("%s: %zu messages, %zu nodes%s\n", dbc_names(dbcs).c_str(), db.messages.size(), db.nodes.size(),
              imported > 0 ? (", " + std::to_string(imported) + " imported file(s)").c_str() : "");
  for (const auto& m : db.messages) {
    std::string cycle = m.cycle_time_s ? format_number(*m.cycle_time_s * 1000) + " ms" : "-";
    std::printf("%s 0x%0*X (%u) %s: %u bytes%s, cycle %s, sender %s\n", m.extended ? "ext" : "std",
                m.extended ? 8 : 3, m.id, m.id, m.name.c_str(), m.length, m.fd ? " FD" : "", cycle.c_str(),
                m.sender.empty() ? "-" : m.sender.c_str());
    for (const auto& s : m.signals) {
      std::string mux;
      if (s.is_multiplexer) mux += " [multiplexer]";
      if (!s.multiplexer_signal.empty()) {
        mux += " [when " + s.multiplexer_signal + " in";
        for (const auto& r : s.mux_ranges) {
          mux.append(" ").append(std::to_string(r.low));
          if (r.high != r.low) mux.append("-").append(std::to_string(r.high));
        }
        mux += "]";
      }
      const char* type = s.value_type == ValueType::float32 ? "float32" : s.value_type == ValueType::float64 ? "float64" : s.is_signed ? "signed" : "unsigned";
      std::string unit;
      if (!s.unit.empty()) unit.append(1, '"').append(s.unit).append(1, '"');
      std::string nchoices;
      if (!s.choices.empty()) nchoices.append(" ").append(std::to_string(s.choices.size())).append(" choices");
      std::printf("    %-28s %3u|%-2u %-8s %-8s x%s %+g [%s..%s] %s%s%s\n", s.name.c_str(), s.start_bit, s.length,
                  s.byte_order == ByteOrder::big_endian ? "motorola" : "intel", type, format_number(s.factor).c_str(),
                  s.offset, format_number(s.minimum).c_str(), format_number(s.maximum).c_str(), unit.c_str(),
                  nchoices.c_str(), mux.c_str());
    }
  }
  return 0;
}

}  // namespace sail::can_tool
