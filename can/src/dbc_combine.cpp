// Several DBCs as one database: what a bench bus.log needs (the car's DBC and the
// firmware's telemetry DBC), and what cantools' `--database A --database B` gives.
#include <algorithm>
#include <cstdio>
#include <map>
#include <string>
#include <utility>

#include "sail/can/dbc.hpp"

namespace sail::can {

namespace {

std::string id_text(const Message& m) {
  char b[24];
  std::snprintf(b, sizeof b, m.extended ? "0x%08X" : "0x%03X", static_cast<unsigned>(m.id));
  return b;
}

[[noreturn]] void twice(const Message& later, const Message& earlier, const std::string& what) {
  throw DbcError(Diagnostic{later.where, what + " is defined twice: " + later.name + " (id " + id_text(later) +
                                             ") here and " + earlier.name + " (id " + id_text(earlier) + ") at " +
                                             earlier.where.str()});
}

}  // namespace

Database combine_databases(std::vector<Database> parts) {
  if (parts.empty()) return {};
  Database out = std::move(parts.front());
  std::map<std::uint32_t, std::size_t> by_id;
  std::map<std::string, std::size_t> by_name;
  for (std::size_t i = 0; i < out.messages.size(); ++i) {
    by_id.emplace(out.messages[i].dbc_id(), i);
    by_name.emplace(out.messages[i].name, i);
  }
  for (std::size_t p = 1; p < parts.size(); ++p) {
    Database& db = parts[p];
    for (Message& m : db.messages) {
      // A frame must decode one way, and --messages NAME must mean one message.
      if (auto it = by_id.find(m.dbc_id()); it != by_id.end()) twice(m, out.messages[it->second], "id " + id_text(m));
      if (auto it = by_name.find(m.name); it != by_name.end()) twice(m, out.messages[it->second], "message name " + m.name);
      by_id.emplace(m.dbc_id(), out.messages.size());
      by_name.emplace(m.name, out.messages.size());
      out.messages.push_back(std::move(m));
    }
    for (auto& n : db.nodes)
      if (std::find(out.nodes.begin(), out.nodes.end(), n) == out.nodes.end()) out.nodes.push_back(std::move(n));
    out.node_comments.merge(db.node_comments);
    out.value_tables.merge(db.value_tables);
    out.attribute_definitions.merge(db.attribute_definitions);
    out.attributes.merge(db.attributes);
    if (!db.comment.empty()) out.comment += (out.comment.empty() ? "" : "\n") + db.comment;
    for (auto& f : db.files) out.files.push_back(std::move(f));
    for (auto& w : db.warnings) out.warnings.push_back(std::move(w));
  }
  return out;
}

}  // namespace sail::can
