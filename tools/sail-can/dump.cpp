// sail-can dump: what `cantools dump` shows, per message: its header (id, length, cycle
// time, senders, checksum scheme, comment), a bit layout of its bytes, its signals in the
// DBC's own notation with their choice tables, and the multiplexing tree.
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "sail/can/codec.hpp"
#include "sail/can/integrity.hpp"

#include "sail_can.hpp"

namespace sail::can_tool {

namespace {

// The bits a signal occupies, as byte * 8 + bit (bit 0 the least significant of its byte),
// from its least significant bit (Intel) or its most significant one (Motorola, whose
// bits run down a byte and on into the next byte's bit 7).
std::vector<std::uint32_t> signal_bits(const Signal& s) {
  std::vector<std::uint32_t> bits;
  std::uint32_t b = s.start_bit;
  for (std::uint32_t i = 0; i < s.length; ++i) {
    if (s.byte_order == ByteOrder::little_endian) {
      bits.push_back(s.start_bit + i);
    } else {
      bits.push_back(b);
      b = b % 8 == 0 ? b + 15 : b - 1;
    }
  }
  return bits;
}

char letter(std::size_t i) {
  static constexpr char kLetters[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789";
  return i < sizeof kLetters - 1 ? kLetters[i] : '#';
}

std::string ranges_text(const std::vector<MuxRange>& ranges) {
  std::string t;
  for (const auto& r : ranges) {
    if (!t.empty()) t += ",";
    t += std::to_string(r.low);
    if (r.high != r.low) t += "-" + std::to_string(r.high);
  }
  return t;
}

// "0|2@1+ (1,0) [0|3] \"\"": the SG_ line's own notation, which DBC users read at a glance.
std::string dbc_notation(const Signal& s) {
  return std::to_string(s.start_bit) + "|" + std::to_string(s.length) + "@" +
         (s.byte_order == ByteOrder::little_endian ? "1" : "0") + (s.is_signed ? "-" : "+") + " (" +
         format_number(s.factor) + "," + format_number(s.offset) + ") [" + format_number(s.minimum) + "|" +
         format_number(s.maximum) + "] \"" + s.unit + "\"";
}

void dump_message(const Message& m) {
  std::printf("%s\n", m.name.c_str());
  std::printf("  id         0x%0*X (%u), %s\n", m.extended ? 8 : 3, static_cast<unsigned>(m.id), static_cast<unsigned>(m.id),
              m.extended ? "extended" : "standard");
  std::printf("  length     %u bytes%s\n", static_cast<unsigned>(m.length), m.fd ? ", CAN FD" : "");
  std::printf("  cycle      %s\n", m.cycle_time_s ? (format_number(*m.cycle_time_s * 1000) + " ms").c_str() : "- (no GenMsgCycleTime)");
  std::string senders = m.sender.empty() ? "-" : m.sender;
  for (const auto& s : m.extra_senders) senders += ", " + s;
  std::printf("  senders    %s\n", senders.c_str());
  const std::string scheme = checksum_scheme_for(m, "");
  std::printf("  checksum   %s\n", scheme.empty() ? "none" : (scheme + " (signal CHECKSUM, attribute SailChecksum)").c_str());
  if (!m.comment.empty()) std::printf("  comment    %s\n", m.comment.c_str());

  // Which signal owns each bit: one letter per signal, '*' where multiplexed signals share.
  std::vector<char> owner(static_cast<std::size_t>(m.length) * 8, '.');
  for (std::size_t i = 0; i < m.signals.size(); ++i)
    for (std::uint32_t b : signal_bits(m.signals[i]))
      if (b < owner.size()) owner[b] = owner[b] == '.' ? letter(i) : '*';
  std::printf("  layout     bit 7 to 0 of each byte; a letter per signal below, '.' unused, '*' shared by multiplexed signals\n");
  std::printf("             ");
  for (int bit = 7; bit >= 0; --bit) std::printf(" %d", bit);
  std::printf("\n");
  for (std::uint32_t byte = 0; byte < m.length; ++byte) {
    std::printf("    byte %-3u ", static_cast<unsigned>(byte));
    for (int bit = 7; bit >= 0; --bit) std::printf(" %c", owner[byte * 8 + static_cast<std::uint32_t>(bit)]);
    std::printf("\n");
  }

  std::printf("  signals\n");
  for (std::size_t i = 0; i < m.signals.size(); ++i) {
    const Signal& s = m.signals[i];
    std::string role;
    if (s.is_multiplexer) role += " multiplexer";
    if (!s.multiplexer_signal.empty()) role += " when " + s.multiplexer_signal + " = " + ranges_text(s.mux_ranges);
    const char* type = s.value_type == ValueType::float32 ? "float32" : s.value_type == ValueType::float64 ? "float64" : s.is_signed ? "signed" : "unsigned";
    std::printf("    %c %-28s %s %s%s\n", letter(i), s.name.c_str(), dbc_notation(s).c_str(), type, role.c_str());
    if (!s.choices.empty()) {
      std::string c;
      for (const auto& [raw, label] : s.choices) c += (c.empty() ? "" : ", ") + std::to_string(raw) + " " + label;
      std::printf("        choices  %s\n", c.c_str());
    }
    if (!s.comment.empty()) std::printf("        comment  %s\n", s.comment.c_str());
  }

  // The multiplexing tree: each switch, the signals each of its values selects.
  bool any = false;
  for (const auto& sw : m.signals) {
    if (!sw.is_multiplexer) continue;
    if (!any) std::printf("  multiplexing\n");
    any = true;
    std::printf("    %s%s\n", sw.name.c_str(), sw.multiplexer_signal.empty() ? "" : (" (itself when " + sw.multiplexer_signal + " = " + ranges_text(sw.mux_ranges) + ")").c_str());
    std::map<std::string, std::vector<std::string>> by_values;
    std::vector<std::string> order;
    for (const auto& s : m.signals) {
      if (s.multiplexer_signal != sw.name) continue;
      const std::string v = ranges_text(s.mux_ranges);
      if (!by_values.count(v)) order.push_back(v);
      by_values[v].push_back(s.name);
    }
    for (const auto& v : order) {
      std::string names;
      for (const auto& n : by_values[v]) names += (names.empty() ? "" : ", ") + n;
      std::printf("      = %-10s %s\n", v.c_str(), names.c_str());
    }
  }
  if (any) {
    std::string always;
    for (const auto& s : m.signals)
      if (!s.is_multiplexer && s.multiplexer_signal.empty()) always += (always.empty() ? "" : ", ") + s.name;
    if (!always.empty()) std::printf("    always     %s\n", always.c_str());
  }
}

}  // namespace

int run_dump(const std::vector<std::string>& dbcs, const std::vector<std::string>& messages, bool strict) {
  const Database db = load_dbcs(dbcs, strict);
  std::vector<const Message*> chosen;
  for (const auto& n : messages) {
    const Message* m = db.find(n);
    if (!m) throw UsageError("no message named " + n + " in " + dbc_names(dbcs));
    chosen.push_back(m);
  }
  if (messages.empty())
    for (const auto& m : db.messages) chosen.push_back(&m);
  for (std::size_t i = 0; i < chosen.size(); ++i) {
    if (i) std::printf("\n");
    dump_message(*chosen[i]);
  }
  return 0;
}

}  // namespace sail::can_tool
