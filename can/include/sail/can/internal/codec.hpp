// The codec's compiled form of a signal and the inline word paths over it: visible to
// includers of sail/can/codec.hpp because the encoders and decoders that run every frame
// (the car's emitter, the firmware's readers) inline them; not part of the documented API.
#pragma once

#include <cmath>
#include <cstdint>

#include "sail/can/dbc.hpp"

namespace sail::can::internal {

// How one signal's raw bits are found: a 64-bit window at `byte_offset`, shifted.
struct SignalPlan {
  enum class Kind : std::uint8_t { intel, motorola, intel_wide, motorola_wide };
  Kind kind = Kind::intel;
  std::uint8_t length = 0;
  std::uint8_t shift = 0;        // intel: right shift of the LE window; motorola: MSB offset
  bool is_signed = false;
  ValueType value_type = ValueType::integer;
  std::uint16_t byte_offset = 0;
  std::uint64_t mask = 0;
  double factor = 1, offset = 0;
  // When the factor is 1/k for an integer k (0.01, 0.001, 0.1...), raw / k is used
  // instead of raw * factor: it is the correctly rounded decimal (12.54, not
  // 12.540000000000001). 0 when the factor is not such a reciprocal.
  double divisor = 0;
  double minimum = 0, maximum = 0;
  std::int64_t raw_min = 0, raw_max = 0;  // the field's integer range (fields up to 52 bits)
  std::int32_t mux_switch = -1;  // index of the selecting switch signal, -1: always present
  std::uint32_t mux_first = 0, mux_count = 0;  // into CompiledMessage::mux_ranges
  std::uint32_t required_bytes = 0;            // frame bytes this signal needs
  // When the signal lies wholly in bytes 0..7: its bits sit at this right shift of the
  // little-endian (intel) or big-endian (motorola) 64-bit word of those bytes; else -1.
  std::int8_t word_shift = -1;
};

// NaN to the range's low end (or the offset), then into the DBC range. A DBC range of
// [0|0] (or min >= max) means "not given": only the bit width limits.
inline double clamp_physical(const SignalPlan& p, double physical, bool& sat) {
  if (std::isnan(physical)) {
    physical = p.minimum < p.maximum ? p.minimum : p.offset;
    sat = true;
  }
  if (p.minimum < p.maximum) {
    if (physical < p.minimum) physical = p.minimum, sat = true;
    if (physical > p.maximum) physical = p.maximum, sat = true;
  }
  return physical;
}

// Range handling, scaling and rounding of an integer field of up to 52 bits: the common
// case, inlined into the encode loops.
inline std::uint64_t integer_raw_bits(const SignalPlan& p, double physical, bool& sat) {
  physical = clamp_physical(p, physical, sat);
  // Plain double arithmetic is exact here and avoids long double on the encode path.
  const double r = p.divisor != 0 ? (physical - p.offset) * p.divisor : (physical - p.offset) / p.factor;
  std::int64_t ri;
  if (std::isnan(r)) {  // factor 0 (every raw value reads as the offset): 0 / 0 at the offset
    ri = 0;
  } else if (r >= 4.5e15) {
    ri = p.raw_max, sat = true;
  } else if (r <= -4.5e15) {
    ri = p.raw_min, sat = true;
  } else {
    ri = static_cast<std::int64_t>(r + (r >= 0 ? 0.5 : -0.5));  // half away from zero
    if (ri < p.raw_min) ri = p.raw_min, sat = true;
    if (ri > p.raw_max) ri = p.raw_max, sat = true;
  }
  return static_cast<std::uint64_t>(ri) & p.mask;
}

// Whether integer_word_physical reads the signal: an integer field wholly in bytes 0..7.
inline bool word_decodable(const SignalPlan& p) {
  return p.word_shift >= 0 && p.value_type == ValueType::integer &&
         (p.kind == SignalPlan::Kind::intel || p.kind == SignalPlan::Kind::motorola);
}

// The physical value of such a signal, cut from the little- and big-endian words of bytes
// 0..7, inline: the same bits as extract_bits and the same arithmetic as
// Codec::to_physical, for readers that take a few signals from every frame.
inline double integer_word_physical(const SignalPlan& p, std::uint64_t le_word, std::uint64_t be_word) {
  const std::uint64_t bits = ((p.kind == SignalPlan::Kind::intel ? le_word : be_word) >> p.word_shift) & p.mask;
  double raw;
  if (p.is_signed) {
    raw = static_cast<double>(p.length >= 64 ? static_cast<std::int64_t>(bits)
                                             : static_cast<std::int64_t>((bits ^ (1ull << (p.length - 1))) -
                                                                         (1ull << (p.length - 1))));
  } else {
    raw = static_cast<double>(bits);
  }
  return (p.divisor != 0 ? raw / p.divisor : raw * p.factor) + p.offset;
}

// For a signal in bytes 0..7 (p.word_shift >= 0): the little-endian word of those bytes
// with the signal's bits replaced. Emitters that stamp COUNTER and CHECKSUM into every
// frame work on the word in a register instead of the bytes.
inline std::uint64_t with_signal_bits(std::uint64_t le_word, const SignalPlan& p, std::uint64_t bits) {
  const std::uint64_t field = p.mask << p.word_shift;
  const std::uint64_t value = (bits & p.mask) << p.word_shift;
  if (p.kind == SignalPlan::Kind::intel) return (le_word & ~field) | value;
  return __builtin_bswap64((__builtin_bswap64(le_word) & ~field) | value);
}

}  // namespace sail::can::internal
