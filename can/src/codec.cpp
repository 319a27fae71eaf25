#include "sail/can/codec.hpp"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <string_view>
#include <unordered_map>

namespace sail::can {

static_assert(std::endian::native == std::endian::little, "the codec's window loads assume a little-endian host");

namespace {

inline std::uint64_t load_le64(const std::uint8_t* p) {
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}
inline std::uint64_t load_be64(const std::uint8_t* p) { return __builtin_bswap64(load_le64(p)); }
inline void store_le64(std::uint8_t* p, std::uint64_t v) { std::memcpy(p, &v, 8); }
inline void store_be64(std::uint8_t* p, std::uint64_t v) { store_le64(p, __builtin_bswap64(v)); }

inline std::uint64_t low_mask(std::uint32_t n) { return n >= 64 ? ~0ull : (1ull << n) - 1; }

// Windows start no later than byte 56 so an 8-byte load never leaves the 64-byte array.
constexpr std::uint32_t kLastWindow = 56;

SignalPlan plan_for(const Signal& s) {
  SignalPlan p;
  p.length = static_cast<std::uint8_t>(s.length);
  p.is_signed = s.is_signed;
  p.value_type = s.value_type;
  p.mask = low_mask(s.length);
  p.factor = s.factor;
  p.offset = s.offset;
  if (s.length <= 52) {
    p.raw_min = s.is_signed ? -(std::int64_t{1} << (s.length - 1)) : 0;
    p.raw_max = s.is_signed ? (std::int64_t{1} << (s.length - 1)) - 1 : (std::int64_t{1} << s.length) - 1;
  }
  if (s.factor > 0 && s.factor < 1) {
    double k = std::round(1.0 / s.factor);
    if (k <= 1e15 && std::fabs(k * s.factor - 1.0) < 1e-12) p.divisor = k;
  }
  p.minimum = s.minimum;
  p.maximum = s.maximum;
  if (s.byte_order == ByteOrder::little_endian) {
    std::uint32_t bo = std::min(s.start_bit / 8, kLastWindow);
    std::uint32_t shift = s.start_bit - bo * 8;
    p.kind = shift + s.length <= 64 ? SignalPlan::Kind::intel : SignalPlan::Kind::intel_wide;
    p.byte_offset = static_cast<std::uint16_t>(bo);
    p.shift = static_cast<std::uint8_t>(shift);
    p.required_bytes = (s.start_bit + s.length + 7) / 8;
    if (s.length >= 1 && s.start_bit + s.length <= 64) p.word_shift = static_cast<std::int8_t>(s.start_bit);
  } else {
    // Motorola start bits count the MSB in the "sawtooth" numbering; convert it to a
    // linear position where bit 0 is the MSB of byte 0.
    std::uint32_t pos = (s.start_bit / 8) * 8 + (7 - s.start_bit % 8);
    std::uint32_t bo = std::min(pos / 8, kLastWindow);
    std::uint32_t off = pos - bo * 8;
    p.kind = off + s.length <= 64 ? SignalPlan::Kind::motorola : SignalPlan::Kind::motorola_wide;
    p.byte_offset = static_cast<std::uint16_t>(bo);
    p.shift = static_cast<std::uint8_t>(off);
    p.required_bytes = (pos + s.length + 7) / 8;
    if (s.length >= 1 && pos + s.length <= 64) p.word_shift = static_cast<std::int8_t>(64 - pos - s.length);
  }
  return p;
}

}  // namespace

std::uint64_t extract_bits(const SignalPlan& p, const std::uint8_t* d) {
  const std::uint8_t* w = d + p.byte_offset;
  switch (p.kind) {
    case SignalPlan::Kind::intel:
      return (load_le64(w) >> p.shift) & p.mask;
    case SignalPlan::Kind::motorola:
      return (load_be64(w) >> (64 - p.shift - p.length)) & p.mask;
    case SignalPlan::Kind::intel_wide:
      return ((load_le64(w) >> p.shift) | (static_cast<std::uint64_t>(w[8]) << (64 - p.shift))) & p.mask;
    case SignalPlan::Kind::motorola_wide:
      return ((load_be64(w) << p.shift) | (static_cast<std::uint64_t>(w[8]) >> (8 - p.shift))) >> (64 - p.length);
  }
  return 0;
}

void insert_bits(const SignalPlan& p, std::uint64_t bits, std::uint8_t* d) {
  std::uint8_t* w = d + p.byte_offset;
  bits &= p.mask;
  switch (p.kind) {
    case SignalPlan::Kind::intel: {
      std::uint64_t v = load_le64(w);
      v = (v & ~(p.mask << p.shift)) | (bits << p.shift);
      store_le64(w, v);
      return;
    }
    case SignalPlan::Kind::motorola: {
      unsigned s = 64u - p.shift - p.length;
      std::uint64_t v = load_be64(w);
      v = (v & ~(p.mask << s)) | (bits << s);
      store_be64(w, v);
      return;
    }
    case SignalPlan::Kind::intel_wide: {
      std::uint64_t v = load_le64(w);
      v = (v & low_mask(p.shift)) | (bits << p.shift);
      store_le64(w, v);
      unsigned rest = p.shift + p.length - 64u;  // bits in byte 8
      std::uint8_t m = static_cast<std::uint8_t>(low_mask(rest));
      w[8] = static_cast<std::uint8_t>((w[8] & ~m) | ((bits >> (64 - p.shift)) & m));
      return;
    }
    case SignalPlan::Kind::motorola_wide: {
      unsigned rest = p.shift + p.length - 64u;  // bits in the top of byte 8
      std::uint64_t v = load_be64(w);
      v = (v & ~low_mask(64u - p.shift)) | (bits >> rest);
      store_be64(w, v);
      std::uint8_t keep = static_cast<std::uint8_t>(low_mask(8u - rest));
      w[8] = static_cast<std::uint8_t>((w[8] & keep) | ((bits & low_mask(rest)) << (8u - rest)));
      return;
    }
  }
}

namespace {
inline double scale(const SignalPlan& p, double raw) {
  return (p.divisor != 0 ? raw / p.divisor : raw * p.factor) + p.offset;
}
}  // namespace

double Codec::to_physical(const SignalPlan& p, std::uint64_t bits, std::int64_t* raw_out) {
  switch (p.value_type) {
    case ValueType::float32: {
      float f = std::bit_cast<float>(static_cast<std::uint32_t>(bits));
      if (raw_out) *raw_out = static_cast<std::int64_t>(bits);
      return static_cast<double>(f) * p.factor + p.offset;
    }
    case ValueType::float64: {
      double f = std::bit_cast<double>(bits);
      if (raw_out) *raw_out = static_cast<std::int64_t>(bits);
      return f * p.factor + p.offset;
    }
    case ValueType::integer:
      break;
  }
  if (p.is_signed) {
    std::int64_t r = p.length >= 64 ? static_cast<std::int64_t>(bits)
                                     : static_cast<std::int64_t>((bits ^ (1ull << (p.length - 1))) - (1ull << (p.length - 1)));
    if (raw_out) *raw_out = r;
    return scale(p, static_cast<double>(r));
  }
  if (raw_out) *raw_out = static_cast<std::int64_t>(bits);
  return scale(p, static_cast<double>(bits));
}


std::uint64_t Codec::to_raw_bits(const SignalPlan& p, double physical, bool* saturated) {
  bool sat = false;
  if (p.value_type == ValueType::integer && p.length <= 52) {
    const std::uint64_t bits = integer_raw_bits(p, physical, sat);
    if (saturated) *saturated = sat;
    return bits;
  }
  physical = internal::clamp_physical(p, physical, sat);
  std::uint64_t bits = 0;
  if (p.value_type == ValueType::float32) {
    bits = std::bit_cast<std::uint32_t>(static_cast<float>((physical - p.offset) / p.factor));
  } else if (p.value_type == ValueType::float64) {
    bits = std::bit_cast<std::uint64_t>((physical - p.offset) / p.factor);
  } else {
    long double r = p.divisor != 0 ? std::round((static_cast<long double>(physical) - p.offset) * p.divisor)
                                   : std::round((static_cast<long double>(physical) - p.offset) / p.factor);
    if (std::isnan(r)) r = 0;  // factor 0: 0 / 0 at the offset (every raw value reads as the offset)
    if (p.is_signed) {
      long double lo = -std::ldexp(1.0L, p.length - 1), hi = std::ldexp(1.0L, p.length - 1) - 1;
      if (r < lo) r = lo, sat = true;
      if (r > hi) r = hi, sat = true;
      bits = static_cast<std::uint64_t>(static_cast<std::int64_t>(r)) & p.mask;
    } else {
      long double hi = std::ldexp(1.0L, p.length) - 1;
      if (r < 0) r = 0, sat = true;
      if (r > hi) r = hi, sat = true;
      bits = static_cast<std::uint64_t>(r) & p.mask;
    }
  }
  if (saturated) *saturated = sat;
  return bits;
}

int CompiledMessage::index_of(std::string_view name) const {
  for (std::size_t i = 0; i < message->signals.size(); ++i)
    if (message->signals[i].name == name) return static_cast<int>(i);
  return -1;
}

Codec::Codec(std::shared_ptr<const Database> db) : db_(std::move(db)) { compile(); }
Codec::Codec(Database db) : db_(std::make_shared<const Database>(std::move(db))) { compile(); }

void Codec::compile() {
  standard_.assign(kMaxStandardId + 1, -1);
  compiled_.reserve(db_->messages.size());
  for (const auto& m : db_->messages) {
    CompiledMessage cm;
    cm.message = &m;
    for (const auto& s : m.signals) cm.plans.push_back(plan_for(s));
    // Switches by name: hashed in a message of many signals, so compiling stays linear.
    std::unordered_map<std::string_view, int> by_name;
    if (m.signals.size() > 32)
      for (std::size_t i = 0; i < m.signals.size(); ++i) by_name.emplace(m.signals[i].name, static_cast<int>(i));
    for (std::size_t i = 0; i < m.signals.size(); ++i) {
      const auto& s = m.signals[i];
      if (s.multiplexer_signal.empty()) continue;
      int sw = -1;
      if (by_name.empty()) {
        sw = cm.index_of(s.multiplexer_signal);
      } else if (auto it = by_name.find(s.multiplexer_signal); it != by_name.end()) {
        sw = it->second;
      }
      if (sw < 0 || static_cast<std::size_t>(sw) == i) continue;
      cm.multiplexed = true;
      auto& p = cm.plans[i];
      p.mux_switch = sw;
      p.mux_first = static_cast<std::uint32_t>(cm.mux_ranges.size());
      p.mux_count = static_cast<std::uint32_t>(s.mux_ranges.size());
      cm.mux_ranges.insert(cm.mux_ranges.end(), s.mux_ranges.begin(), s.mux_ranges.end());
    }
    // The one-word encode needs every signal in bytes 0..7 of a classic frame and no
    // overlaps (where signals overlap, the later one's bits win, as insert_bits does).
    if (!cm.multiplexed && !m.fd && m.length <= 8) {
      bool ok = true;
      std::uint64_t used = 0;  // bit set in little-endian byte order
      for (const auto& p : cm.plans) {
        if (p.word_shift < 0) {
          ok = false;
          break;
        }
        std::uint64_t at = p.mask << p.word_shift;
        if (p.kind == SignalPlan::Kind::motorola) at = __builtin_bswap64(at);
        if (used & at) {
          ok = false;
          break;
        }
        used |= at;
      }
      cm.word_only = ok;
    }
    std::size_t idx = compiled_.size();
    compiled_.push_back(std::move(cm));
    if (m.extended) extended_[m.id] = idx;
    else if (m.id <= kMaxStandardId) standard_[m.id] = static_cast<std::int32_t>(idx);
  }
}

const CompiledMessage* Codec::find(std::string_view name) const {
  for (const auto& cm : compiled_)
    if (cm.message->name == name) return &cm;
  return nullptr;
}

namespace {
// Whether signal i is selected, following cascaded switches (depth-limited against
// cycles a malformed file could contain).
bool is_active(const CompiledMessage& m, std::size_t i, const std::int64_t* raws, int depth = 0) {
  const auto& p = m.plans[i];
  if (p.mux_switch < 0) return true;
  if (depth > 16) return false;
  auto sw = static_cast<std::size_t>(p.mux_switch);
  if (!is_active(m, sw, raws, depth + 1)) return false;
  auto v = static_cast<std::uint64_t>(raws[sw]);
  for (std::uint32_t k = 0; k < p.mux_count; ++k)
    if (m.mux_ranges[p.mux_first + k].contains(v)) return true;
  return false;
}
}  // namespace

DecodeStatus Codec::decode(const CompiledMessage& m, const Frame& f, double* values, std::uint8_t* active,
                           std::int64_t* raw) const {
  if (f.len < m.message->length) return DecodeStatus::short_frame;
  const std::uint8_t* d = f.data.data();
  const std::size_t n = m.plans.size();
  if (!m.multiplexed) {
    for (std::size_t i = 0; i < n; ++i) {
      const auto& p = m.plans[i];
      values[i] = to_physical(p, extract_bits(p, d), raw ? raw + i : nullptr);
    }
    if (active) std::memset(active, 1, n);
    return DecodeStatus::ok;
  }
  // Multiplexed: raw values are needed to resolve the switches.
  std::int64_t local[256];
  std::vector<std::int64_t> heap;
  std::int64_t* raws = raw;
  if (!raws) {
    if (n <= 256) raws = local;
    else heap.resize(n), raws = heap.data();
  }
  for (std::size_t i = 0; i < n; ++i) {
    const auto& p = m.plans[i];
    values[i] = to_physical(p, extract_bits(p, d), raws + i);
  }
  if (active)
    for (std::size_t i = 0; i < n; ++i) active[i] = is_active(m, i, raws) ? 1 : 0;
  return DecodeStatus::ok;
}

std::vector<SignalValue> Codec::decode(const Frame& f, DecodeStatus* status) const {
  std::vector<SignalValue> out;
  const CompiledMessage* m = find(f);
  if (!m) {
    if (status) *status = DecodeStatus::unknown_message;
    return out;
  }
  std::vector<double> values(m->size());
  std::vector<std::uint8_t> active(m->size());
  std::vector<std::int64_t> raws(m->size());
  auto st = decode(*m, f, values.data(), active.data(), raws.data());
  if (status) *status = st;
  if (st != DecodeStatus::ok) return out;
  for (std::size_t i = 0; i < m->size(); ++i) {
    if (!active[i]) continue;
    const Signal& s = m->signal(i);
    out.push_back({&s, values[i], raws[i], s.is_float() ? nullptr : s.choice(raws[i])});
  }
  return out;
}

namespace {
std::uint64_t start_value_bits(const Database& db, const Signal& s, const SignalPlan& p) {
  const AttributeValue* v = nullptr;
  auto it = s.attributes.find("GenSigStartValue");
  if (it != s.attributes.end()) {
    v = &it->second;
  } else {
    auto d = db.attribute_definitions.find("GenSigStartValue");
    if (d != db.attribute_definitions.end() && d->second.default_value) v = &*d->second.default_value;
  }
  if (!v) return 0;
  // GenSigStartValue is a raw value.
  if (auto* i = std::get_if<std::int64_t>(v)) return static_cast<std::uint64_t>(*i) & p.mask;
  if (auto* d = std::get_if<double>(v)) return static_cast<std::uint64_t>(static_cast<std::int64_t>(*d)) & p.mask;
  return 0;
}
}  // namespace

EncodeResult Codec::encode(const CompiledMessage& m, const std::map<std::string, SignalInput>& inputs,
                           const EncodeOptions& options) const {
  const Message& msg = *m.message;
  EncodeResult r;
  Frame& f = r.frame;
  f.id = msg.id;
  f.extended = msg.extended;
  f.fd = msg.fd;
  f.len = static_cast<std::uint8_t>(msg.fd ? fd_round_up(msg.length) : msg.length);
  const std::size_t n = m.size();
  std::vector<std::uint64_t> bits(n);
  std::vector<std::int64_t> raws(n);
  for (const auto& [name, _] : inputs)
    if (m.index_of(name) < 0) {
      if (options.strict) throw EncodeError(msg.name + " has no signal " + name);
      r.ignored.push_back(name);
    }
  for (std::size_t i = 0; i < n; ++i) {
    const Signal& s = msg.signals[i];
    const SignalPlan& p = m.plans[i];
    auto it = inputs.find(s.name);
    if (it == inputs.end()) {
      bits[i] = start_value_bits(*db_, s, p);
    } else if (auto* label = std::get_if<std::string>(&it->second)) {
      bool found = false;
      for (const auto& [raw, text] : s.choices)
        if (text == *label) {
          bits[i] = static_cast<std::uint64_t>(raw) & p.mask;
          found = true;
          break;
        }
      if (!found) {
        // A numeric string is a value, not a label.
        double v = 0;
        auto [ptr, ec] = std::from_chars(label->data(), label->data() + label->size(), v);
        if (ec != std::errc() || ptr != label->data() + label->size())
          throw EncodeError(msg.name + "." + s.name + ": '" + *label + "' is neither a number nor one of its choices");
        bool sat = false;
        bits[i] = to_raw_bits(p, v, &sat);
        if (sat) {
          if (options.strict) throw EncodeError(msg.name + "." + s.name + ": " + *label + " is out of range [" + format_number(s.minimum) + ", " + format_number(s.maximum) + "]");
          r.saturated.push_back(s.name);
        }
      }
    } else {
      double v = std::get<double>(it->second);
      bool sat = false;
      bits[i] = to_raw_bits(p, v, &sat);
      if (sat) {
        if (options.strict)
          throw EncodeError(msg.name + "." + s.name + ": " + format_number(v) + " is out of range [" +
                            format_number(s.minimum) + ", " + format_number(s.maximum) + "] or its " +
                            std::to_string(s.length) + "-bit field");
        r.saturated.push_back(s.name);
      }
    }
    to_physical(p, bits[i], &raws[i]);
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!is_active(m, i, raws.data())) {
      // A name the message's multiplexed twins share is given to whichever is selected.
      auto twin_selected = [&] {
        for (std::size_t j = 0; j < n; ++j)
          if (j != i && msg.signals[j].name == msg.signals[i].name && is_active(m, j, raws.data())) return true;
        return false;
      };
      if (inputs.count(msg.signals[i].name) && !twin_selected()) {
        if (options.strict) throw EncodeError(msg.name + "." + msg.signals[i].name + " is not selected by the multiplexer value given");
        r.ignored.push_back(msg.signals[i].name);
      }
      continue;
    }
    insert_bits(m.plans[i], bits[i], f.data.data());
  }
  return r;
}

EncodeResult Codec::encode(std::string_view message_name, const std::map<std::string, SignalInput>& values,
                           const EncodeOptions& options) const {
  const CompiledMessage* m = find(message_name);
  if (!m) throw EncodeError("no message named " + std::string(message_name) + " in the database");
  return encode(*m, values, options);
}

int Codec::encode(const CompiledMessage& m, const double* values, Frame& f) const {
  const Message& msg = *m.message;
  f.id = msg.id;
  f.extended = msg.extended;
  f.fd = msg.fd;
  f.rtr = f.error = false;
  f.len = static_cast<std::uint8_t>(msg.fd ? fd_round_up(msg.length) : msg.length);
  int saturated = 0;
  const std::size_t n = m.size();
  if (m.word_only) {
    // The whole payload in registers: no per-signal read-modify-write of the frame.
    std::uint64_t le = 0, be = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const SignalPlan& p = m.plans[i];
      bool sat = false;
      const std::uint64_t raw = p.value_type == ValueType::integer && p.length <= 52 ? integer_raw_bits(p, values[i], sat)
                                                                                  : to_raw_bits(p, values[i], &sat);
      saturated += sat;
      if (p.kind == SignalPlan::Kind::intel) le |= raw << p.word_shift;
      else be |= raw << p.word_shift;
    }
    store_le64(f.data.data(), le | __builtin_bswap64(be));
    std::memset(f.data.data() + 8, 0, f.data.size() - 8);
    return saturated;
  }
  std::memset(f.data.data(), 0, f.data.size());
  std::int64_t local[256];
  std::vector<std::int64_t> heap;
  std::int64_t* raws = local;
  if (n > 256) heap.resize(n), raws = heap.data();
  std::uint64_t bits_local[256];
  std::vector<std::uint64_t> bits_heap;
  std::uint64_t* bits = bits_local;
  if (n > 256) bits_heap.resize(n), bits = bits_heap.data();
  for (std::size_t i = 0; i < n; ++i) {
    bool sat = false;
    bits[i] = to_raw_bits(m.plans[i], values[i], &sat);
    saturated += sat;
    if (m.multiplexed) to_physical(m.plans[i], bits[i], &raws[i]);
  }
  for (std::size_t i = 0; i < n; ++i)
    if (!m.multiplexed || is_active(m, i, raws)) insert_bits(m.plans[i], bits[i], f.data.data());
  return saturated;
}

std::size_t append_number(char* out, double v) {
  if (std::isnan(v)) return std::memcpy(out, "nan", 3), 3;
  if (std::isinf(v)) {
    if (v < 0) return std::memcpy(out, "-inf", 4), 4;
    return std::memcpy(out, "inf", 3), 3;
  }
  auto res = std::to_chars(out, out + 32, v);
  return static_cast<std::size_t>(res.ptr - out);
}

std::string format_number(double v) {
  char buf[32];
  return std::string(buf, append_number(buf, v));
}

}  // namespace sail::can
