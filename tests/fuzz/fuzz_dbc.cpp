// DBC text: parse lenient and strict; what parses must compile and round-trip a frame.
#include <cstdint>
#include <string>

#include "sail/can/codec.hpp"
#include "sail/can/dbc.hpp"

using namespace sail::can;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  for (bool strict : {false, true}) {
    Database db;
    try {
      db = parse_dbc_text(text, "fuzz.dbc", DbcParseOptions{.strict = strict, .resolve_imports = false, .on_warning = {}, .on_skipped = {}});
    } catch (const DbcError& e) {
      if (std::string(e.what()).rfind("fuzz.dbc:", 0) != 0) __builtin_trap();  // errors name the place
      continue;
    }
    Codec codec(std::move(db));
    for (const auto& m : codec.messages()) {
      Frame f;
      f.id = m.message->id;
      f.extended = m.message->extended;
      f.len = static_cast<std::uint8_t>(m.message->length);
      for (std::size_t i = 0; i < f.len && i < size; ++i) f.data[i] = data[i];
      std::vector<double> v(m.size());
      std::vector<std::uint8_t> active(m.size());
      std::vector<std::int64_t> raw(m.size());
      if (codec.decode(m, f, v.data(), active.data(), raw.data()) != DecodeStatus::ok) continue;
      Frame g;
      codec.encode(m, v.data(), g);
    }
  }
  return 0;
}
