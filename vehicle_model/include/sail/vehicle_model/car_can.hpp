// The RAV4's side of the CAN bus: every message of the project DBC at its cycle time,
// with rolling counters and Toyota checksums, encoded through the DBC codec; and the
// reader of what the controller sends (ACC_CONTROL).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sail/can/codec.hpp"
#include "sail/can/frame.hpp"
#include "sail/can/integrity.hpp"

namespace sail::vehicle_model {

// The project DBC (dbc/toyota_rav4_tss2.dbc, compiled in), parsed once.
std::shared_ptr<const can::Codec> project_codec();

// What the car puts on the bus at one instant, in SI units (converted to the DBC's
// km/h and whole metres at encoding).
struct CarBusState {
  double speed_mps = 0;
  std::array<double, 4> wheel_speed_mps{};  // FL, FR, RL, RR
  bool gas_released = true;
  bool cruise_active = false;
  int cruise_state = 0;            // PCM_CRUISE CRUISE_STATE: 8 = adaptive engaged
  double accel_net_mps2 = 0;
  bool acc_braking = false;        // PCM_CRUISE ACC_BRAKING: the ACC is using the brakes
  bool brake_pressed = false;
  bool main_on = false;
  double set_speed_mps = 0;        // driver's set speed (PCM_CRUISE_2 SET_SPEED, km/h)
  bool acc_faulted = false;
  double gas_pedal_pct = 0;
  std::optional<double> lead_distance_m;  // none -> LEAD_DISTANCE 252
  bool set_button = false, resume_button = false, cancel_button = false;
  struct Track {
    bool valid = false;
    double long_dist_m = 0, lat_dist_m = 0, rel_speed_mps = 0;
    bool new_track = false;
  };
  std::array<Track, 16> tracks{};
};

inline constexpr int kNoLeadDistance = 252;

// Emits frames on the messages' own schedules. Messages start at staggered phases so
// the bus load is spread as on the car.
class CarCanEmitter {
 public:
  explicit CarCanEmitter(std::shared_ptr<const can::Codec> codec = project_codec(), std::int64_t start_ns = 0);
  // Appends, in time order, every frame due in (previous call, t_ns], stamped with its
  // due time and encoding `state` (the state at t_ns: the plant steps faster than the
  // fastest message, so this is the state of that step).
  void step(std::int64_t t_ns, const CarBusState& state, std::vector<can::Frame>& out);
  // How many messages the car sends (every DBC message but ACC_CONTROL).
  std::size_t messages() const { return schedule_.size(); }

 private:
  // Which CarBusState fields a message carries, decided once from its name.
  enum class Kind : std::uint8_t { speed, wheels, pcm_cruise, pcm_cruise_2, brake, gas, dsu, track, other };
  struct SignalValue {
    int index;
    double value;
  };
  static constexpr int kMaxSetSignals = 8;
  struct Scheduled {
    const can::CompiledMessage* message;
    std::int64_t period_ns;
    std::uint64_t counter = 0;
    int counter_index = -1;
    Kind kind = Kind::other;
    std::size_t track = 0;                           // TRACK_A_n: n
    const can::ChecksumFunction* checksum = nullptr;  // resolved once: no lookup per frame
    int checksum_index = -1;
    bool toyota_checksum = false;  // the common scheme, computed inline
    // Word path (message encodable in one word, COUNTER and CHECKSUM in bytes 0..7):
    // counter and Toyota checksum are stamped on the payload word in a register.
    bool word_path = false;
    std::uint64_t base_word = 0;  // word path: the payload with the set signals' fields cleared
    unsigned checksum_base = 0;  // Toyota: the id bytes plus the length
    // Most signals hold still between frames: the last encoding (COUNTER and CHECKSUM
    // left 0) is reused while the values are the same.
    std::vector<double> last_values;
    can::Frame last_frame;
    bool cached = false;
    // Word path: the signals the car sets (indexes), their last values, and their word.
    std::array<int, kMaxSetSignals> set_index{};
    std::array<double, kMaxSetSignals> set_values{};
    // Set signal i converts a value to raw bits exactly like signal i - 1 (the four wheel
    // speeds): an equal value reuses that signal's raw bits instead of converting again.
    std::array<bool, kMaxSetSignals> encodes_like_previous{};
    std::uint64_t last_word = 0;
  };
  // The signals the car sets in a message (always the same ones for a kind) and their values.
  int set_signals(const Scheduled& s, const CarBusState& st, SignalValue* out) const;
  template <typename Set>
  void visit_signals(const Scheduled& s, const CarBusState& st, Set&& set) const;
  // All of a message's values: those signals, the rest 0 (the general path).
  void fill(const Scheduled& s, const CarBusState& st, double* values) const;
  void emit_due(std::size_t index, std::int64_t t_ns, const CarBusState& state, std::vector<can::Frame>& out);

  std::shared_ptr<const can::Codec> codec_;
  std::vector<Scheduled> schedule_;
  std::vector<std::int64_t> next_ns_;  // per message, when it is next due (apart: scanned every step)
  std::vector<std::uint32_t> due_;     // this call's due messages
  std::vector<double> values_;
  // Signal indexes, looked up once.
  struct Index;
  std::shared_ptr<const Index> ix_;
};

// What the car knows about the controller's last ACC_CONTROL.
struct AccControlStatus {
  std::optional<std::int64_t> last_valid_ns;  // last frame with a good checksum and length
  double accel_cmd_mps2 = 0;                  // from that frame
  bool permit_braking = false;
  bool cancel_request = false;
  bool release_standstill = false;
  std::uint64_t frames = 0, bad_checksum = 0, bad_length = 0;
  // Why the latest frame was refused ("bad checksum", "length 7, expected 8"), empty if
  // the latest was good.
  std::string last_problem;
};

class AccControlReader {
 public:
  explicit AccControlReader(std::shared_ptr<const can::Codec> codec = project_codec());
  // Every frame the bus delivers goes here; frames other than ACC_CONTROL are ignored.
  void on_frame(const can::Frame& f);
  const AccControlStatus& status() const { return status_; }

 private:
  static constexpr std::size_t kMaxSignals = 32;
  std::shared_ptr<const can::Codec> codec_;
  const can::CompiledMessage* acc_;
  int i_cmd_, i_permit_, i_cancel_, i_release_;
  AccControlStatus status_;
};

}  // namespace sail::vehicle_model
