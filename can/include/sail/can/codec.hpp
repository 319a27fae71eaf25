// The DBC codec: each message is compiled once into per-signal extraction plans, so
// decoding a frame is shifts and masks with no string work.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <variant>
#include <vector>

#include "sail/can/dbc.hpp"
#include "sail/can/frame.hpp"
#include "sail/can/internal/codec.hpp"
#include "sail/can/log.hpp"

namespace sail::can {

// How one signal's raw bits are found and scaled, compiled once per signal by the codec
// (its fields: internal/codec.hpp). The word fast paths below read it directly.
using SignalPlan = internal::SignalPlan;

struct CompiledMessage {
  const Message* message = nullptr;
  std::vector<SignalPlan> plans;      // same order as message->signals
  std::vector<MuxRange> mux_ranges;
  bool multiplexed = false;
  // Classic frame of at most 8 bytes, no multiplexing, every signal in bytes 0..7 and no two
  // signals sharing a bit: encode builds the payload in one 64-bit word.
  bool word_only = false;
  std::size_t size() const { return plans.size(); }
  const Signal& signal(std::size_t i) const { return message->signals[i]; }
  // Index of a signal by name, or -1.
  int index_of(std::string_view name) const;
};

enum class DecodeStatus { ok, short_frame, unknown_message };

// One decoded signal, for the convenience API.
struct SignalValue {
  const Signal* signal = nullptr;
  double value = 0;          // physical value: raw * factor + offset (raw / k when factor = 1/k)
  std::int64_t raw = 0;      // raw integer (two's complement sign-extended when signed)
  const std::string* label = nullptr;  // choice label, when the raw value has one
};

using SignalInput = std::variant<double, std::string>;  // a number or a choice label

struct EncodeOptions {
  // Strict: out-of-range values, unknown names and labels, and inputs for signals the
  // multiplexer does not select are errors instead of being saturated or ignored.
  bool strict = false;
};

struct EncodeResult {
  Frame frame;
  std::vector<std::string> saturated;  // signals clamped to their range
  std::vector<std::string> ignored;    // inputs for inactive or unknown signals
};

class EncodeError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

class Codec {
 public:
  explicit Codec(std::shared_ptr<const Database> db);
  explicit Codec(Database db);

  const Database& database() const { return *db_; }
  const std::vector<CompiledMessage>& messages() const { return compiled_; }
  const CompiledMessage* find(std::uint32_t id, bool extended) const {
    if (!extended) {
      auto i = id < standard_.size() ? standard_[id] : -1;
      return i < 0 ? nullptr : &compiled_[static_cast<std::size_t>(i)];
    }
    auto it = extended_.find(id);
    return it == extended_.end() ? nullptr : &compiled_[it->second];
  }
  const CompiledMessage* find(const Frame& f) const { return find(f.id, f.extended); }
  const CompiledMessage* find(std::string_view name) const;

  // The hot path. Writes every signal's physical value into `values` (m.size() slots)
  // and, when non-null, 1/0 into `active` (whether the multiplexer selects it) and the
  // raw integer into `raw`. A frame shorter than the message is `short_frame` and
  // nothing is written.
  DecodeStatus decode(const CompiledMessage& m, const Frame& f, double* values,
                      std::uint8_t* active = nullptr, std::int64_t* raw = nullptr) const;

  // Convenience: the active signals of a frame, with labels. Empty when unknown/short.
  std::vector<SignalValue> decode(const Frame& f, DecodeStatus* status = nullptr) const;

  // Encodes named inputs; signals not given get their GenSigStartValue (raw) or 0.
  // Multiplexer-aware: only the signals the given switch values select are written.
  EncodeResult encode(const CompiledMessage& m, const std::map<std::string, SignalInput>& values,
                      const EncodeOptions& options = {}) const;
  EncodeResult encode(std::string_view message_name, const std::map<std::string, SignalInput>& values,
                      const EncodeOptions& options = {}) const;
  // Fast path: physical values by signal index (m.size() slots), saturated to range.
  // Returns the number of saturated signals.
  int encode(const CompiledMessage& m, const double* values, Frame& out) const;

  // Raw <-> physical for one signal.
  static double to_physical(const SignalPlan& p, std::uint64_t bits, std::int64_t* raw_out = nullptr);
  // Physical -> raw bits, saturated to the DBC range and to the bit width; `saturated`
  // is set when clamping happened.
  static std::uint64_t to_raw_bits(const SignalPlan& p, double physical, bool* saturated);

 private:
  void compile();
  std::shared_ptr<const Database> db_;
  std::vector<CompiledMessage> compiled_;
  std::vector<std::int32_t> standard_;
  std::unordered_map<std::uint32_t, std::size_t> extended_;
};

// Extracts a signal's raw bits from a frame's 64-byte data array.
std::uint64_t extract_bits(const SignalPlan& p, const std::uint8_t* data64);
// Writes a signal's raw bits into a frame's 64-byte data array.
void insert_bits(const SignalPlan& p, std::uint64_t bits, std::uint8_t* data64);
// Range handling, scaling and rounding of an integer field of up to 52 bits to its raw bits
// (the DBC range, then half away from zero, then the field's integer range; `sat` set when
// clamped), inline for the encode loops.
using internal::integer_raw_bits;
// Whether integer_word_physical reads the signal: an integer field wholly in bytes 0..7.
using internal::word_decodable;
// The physical value of such a signal from the little- and big-endian words of bytes 0..7,
// inline: the same value as extract_bits then Codec::to_physical.
using internal::integer_word_physical;
// For a signal in bytes 0..7 (p.word_shift >= 0): the little-endian word of those bytes
// with the signal's bits replaced, inline.
using internal::with_signal_bits;

// Formats a double so it reads back to the same value (shortest round trip).
std::string format_number(double v);
// Appends the shortest round-trip form to `out`; returns chars written.
std::size_t append_number(char* out, double v);

// Shell-style glob: `*` any run of characters (also none), `?` any one character, every
// other character itself (case-sensitive, as DBC names are).
bool glob_match(std::string_view pattern, std::string_view text);
// Whether a signal pattern (sail-can's --signals, plot's SIGNAL) names `signal` of
// `message`: a pattern with a '.' is matched against "MESSAGE.SIGNAL" ("SPEED.*",
// "*.CHECKSUM"), one without against the signal's name alone ("SPEED" in any message).
bool signal_pattern_matches(std::string_view pattern, std::string_view message, std::string_view signal);

// Decoded wide CSV for pandas and PlotJuggler: "t" (seconds) then one column per signal
// of the chosen messages, headed "MESSAGE.SIGNAL [unit]" ("MESSAGE.SIGNAL" when the DBC
// gives no unit). Signals of one message that share a name (the same name under different
// multiplexer values) share one column. One row per decoded frame with that message's
// active signals filled, or with `resample_ns` one row every resample_ns from the first
// frame's time holding each column's latest value.
struct DecodedCsvOptions {
  std::vector<std::string> messages;  // empty: every message of the database
  // Only the signals these patterns match (signal_pattern_matches: "MESSAGE.SIGNAL" or
  // "SIGNAL", globs). Empty: every signal. A pattern that matches no signal of the chosen
  // messages is refused (std::invalid_argument).
  std::vector<std::string> signals;
  bool choices = false;               // write choice labels instead of numbers
  bool units = true;                  // " [unit]" in the headers
  bool fill = false;                  // repeat each column's last value in later rows
  std::int64_t resample_ns = 0;       // > 0: fixed-rate rows of the latest values
};
std::unique_ptr<LogWriter> make_decoded_csv_writer(const std::string& path, const Codec& codec,
                                                   const DecodedCsvOptions& options = {});

}  // namespace sail::can
