#include "sail/vehicle_model/car_can.hpp"

#include "round_half_away.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "sail/can/integrity.hpp"
#include "sail/dbc/project_dbc.hpp"

namespace sail::vehicle_model {

namespace {
constexpr double kKmhPerMps = 3.6;

int must_index(const can::CompiledMessage& m, const char* name) {
  int i = m.index_of(name);
  if (i < 0) throw std::logic_error(m.message->name + " has no signal " + name + " in the project DBC");
  return i;
}
}  // namespace

std::shared_ptr<const can::Codec> project_codec() {
  static std::shared_ptr<const can::Codec> codec = [] {
    can::DbcParseOptions o;
    o.strict = true;
    return std::make_shared<const can::Codec>(can::parse_dbc_text(dbc::toyota_rav4_tss2_text(), dbc::kToyotaRav4Tss2Name, o));
  }();
  return codec;
}

// Per message, the index of each signal the car fills (-1: not in this message).
struct CarCanEmitter::Index {
  const can::Codec* codec;
  std::uint32_t speed, wheels, pcm, pcm2, brake, gas, dsu;
  int enc, spd, w[4], gas_rel, cr_act, acc_net, acc_brk, cr_state, brk, main_on, set_spd, acc_flt, brk_mod, gas_rel2, gas_pedal,
      dsu_main, dsu_cancel, dsu_set, dsu_res, dsu_set_spd, lead;
  int t_long, t_lat, t_rel, t_valid, t_new;
};

CarCanEmitter::CarCanEmitter(std::shared_ptr<const can::Codec> codec, std::int64_t start_ns) : codec_(std::move(codec)) {
  auto ix = std::make_shared<Index>();
  const can::Codec& c = *codec_;
  auto msg = [&](const char* name) -> const can::CompiledMessage& {
    const can::CompiledMessage* m = c.find(name);
    if (!m) throw std::logic_error(std::string("the project DBC has no message ") + name);
    return *m;
  };
  const auto& speed = msg("SPEED");
  ix->enc = must_index(speed, "ENCODER");
  ix->spd = must_index(speed, "SPEED");
  const auto& wheels = msg("WHEEL_SPEEDS");
  const char* wn[4] = {"WHEEL_SPEED_FL", "WHEEL_SPEED_FR", "WHEEL_SPEED_RL", "WHEEL_SPEED_RR"};
  for (int k = 0; k < 4; ++k) ix->w[k] = must_index(wheels, wn[k]);
  const auto& pcm = msg("PCM_CRUISE");
  ix->gas_rel = must_index(pcm, "GAS_RELEASED");
  ix->cr_act = must_index(pcm, "CRUISE_ACTIVE");
  ix->acc_net = must_index(pcm, "ACCEL_NET");
  ix->acc_brk = must_index(pcm, "ACC_BRAKING");
  ix->cr_state = must_index(pcm, "CRUISE_STATE");
  const auto& pcm2 = msg("PCM_CRUISE_2");
  ix->brk = must_index(pcm2, "BRAKE_PRESSED");
  ix->main_on = must_index(pcm2, "MAIN_ON");
  ix->set_spd = must_index(pcm2, "SET_SPEED");
  ix->acc_flt = must_index(pcm2, "ACC_FAULTED");
  ix->brk_mod = must_index(msg("BRAKE_MODULE"), "BRAKE_PRESSED");
  const auto& gas = msg("GAS_PEDAL");
  ix->gas_rel2 = must_index(gas, "GAS_RELEASED");
  ix->gas_pedal = must_index(gas, "GAS_PEDAL");
  const auto& dsu = msg("DSU_CRUISE");
  ix->dsu_main = must_index(dsu, "MAIN_ON");
  ix->dsu_cancel = must_index(dsu, "CANCEL_BTN");
  ix->dsu_set = must_index(dsu, "SET_BTN");
  ix->dsu_res = must_index(dsu, "RES_BTN");
  ix->dsu_set_spd = must_index(dsu, "SET_SPEED");
  ix->lead = must_index(dsu, "LEAD_DISTANCE");
  const auto& t0 = msg("TRACK_A_0");
  ix->t_long = must_index(t0, "LONG_DIST");
  ix->t_lat = must_index(t0, "LAT_DIST");
  ix->t_rel = must_index(t0, "REL_SPEED");
  ix->t_valid = must_index(t0, "VALID");
  ix->t_new = must_index(t0, "NEW_TRACK");
  ix_ = ix;

  std::size_t widest = 0;
  std::int64_t phase = 0;
  for (const auto& m : c.messages()) {
    if (m.message->name == "ACC_CONTROL") continue;  // the controller's, not the car's
    double cycle = m.message->cycle_time_s.value_or(0.1);
    Scheduled s;
    s.message = &m;
    s.period_ns = static_cast<std::int64_t>(cycle * 1e9 + 0.5);
    // Stagger first transmissions by 0.37 ms each so no two messages share a due time.
    phase += 370'000;
    next_ns_.push_back(start_ns + phase % s.period_ns);
    s.counter_index = m.index_of("COUNTER");
    std::string scheme = can::checksum_scheme_for(*m.message, "");
    if (!scheme.empty()) {
      s.checksum = can::ChecksumRegistry::builtin().find(scheme);
      s.checksum_index = m.index_of("CHECKSUM");
      s.toyota_checksum = scheme == "toyota";
      if (!s.checksum || s.checksum_index < 0) throw std::logic_error(m.message->name + ": no checksum scheme " + scheme);
    }
    const std::string& n = m.message->name;
    s.kind = n == "SPEED" ? Kind::speed
             : n == "WHEEL_SPEEDS" ? Kind::wheels
             : n == "PCM_CRUISE" ? Kind::pcm_cruise
             : n == "PCM_CRUISE_2" ? Kind::pcm_cruise_2
             : n == "BRAKE_MODULE" ? Kind::brake
             : n == "GAS_PEDAL" ? Kind::gas
             : n == "DSU_CRUISE" ? Kind::dsu
             : n.rfind("TRACK_A_", 0) == 0 ? Kind::track
                                          : Kind::other;
    s.track = s.kind == Kind::track ? m.message->id - 0x180 : 0;
    const auto in_word = [&](int i) { return i < 0 || m.plans[static_cast<std::size_t>(i)].word_shift >= 0; };
    s.word_path = m.word_only && m.message->length <= 8 && in_word(s.counter_index) &&
                  (!s.checksum || (s.toyota_checksum && in_word(s.checksum_index)));
    for (std::uint32_t id = m.message->id; id; id >>= 8) s.checksum_base += id & 0xFF;
    s.checksum_base += m.message->length;
    s.last_values.assign(m.size(), 0.0);
    schedule_.push_back(s);
    widest = std::max(widest, m.size());
  }
  values_.resize(widest);
  // Messages in order of their phase on the 10 ms grid the plant calls step() on: the
  // ones due in a call are then already in time order (all periods but 80 Hz's are whole
  // multiples of 10 ms), and the insertion sort at the end of step() has little to move.
  {
    std::vector<std::size_t> order(schedule_.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    auto grid_phase = [&](std::size_t i) { return ((next_ns_[i] - start_ns) % 10'000'000 + 10'000'000) % 10'000'000; };
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return grid_phase(a) < grid_phase(b); });
    std::vector<Scheduled> sorted;
    std::vector<std::int64_t> sorted_next;
    for (std::size_t i : order) {
      sorted.push_back(schedule_[i]);
      sorted_next.push_back(next_ns_[i]);
    }
    schedule_ = std::move(sorted);
    next_ns_ = std::move(sorted_next);
  }
  // The word path's template per message: the frame with every signal at 0 (what fill()
  // leaves in the signals the car does not set), and its payload word with the fields of
  // the signals the car sets cleared, so a frame is that word OR those signals' bits.
  for (auto& s : schedule_) {
    std::fill(values_.begin(), values_.end(), 0.0);
    codec_->encode(*s.message, values_.data(), s.last_frame);
    if (!s.word_path) continue;
    std::memcpy(&s.base_word, s.last_frame.data.data(), 8);
    SignalValue set[kMaxSetSignals]{};
    const int n = set_signals(s, CarBusState{}, set);
    for (int i = 0; i < n; ++i) s.set_index[static_cast<std::size_t>(i)] = set[i].index;
    for (int i = 0; i < n; ++i) {
      const can::SignalPlan& plan = s.message->plans[static_cast<std::size_t>(set[i].index)];
      if (plan.word_shift < 0) {
        s.word_path = false;  // a set signal outside bytes 0..7: the general path
        break;
      }
      const std::uint64_t field = plan.mask << plan.word_shift;
      s.base_word &= ~(plan.kind == can::SignalPlan::Kind::intel ? field : __builtin_bswap64(field));
      if (i > 0) {
        const can::SignalPlan& prev = s.message->plans[static_cast<std::size_t>(set[i - 1].index)];
        s.encodes_like_previous[static_cast<std::size_t>(i)] =
            plan.value_type == prev.value_type && plan.length == prev.length && plan.is_signed == prev.is_signed &&
            plan.mask == prev.mask && plan.factor == prev.factor && plan.offset == prev.offset &&
            plan.divisor == prev.divisor && plan.minimum == prev.minimum && plan.maximum == prev.maximum &&
            plan.raw_min == prev.raw_min && plan.raw_max == prev.raw_max;
      }
    }
  }
}

// Calls set(index, value) for each signal the car sets in s's message. Every case sets the
// same signals in the same order whatever the state: the word path relies on it.
template <typename Set>
void CarCanEmitter::visit_signals(const Scheduled& s, const CarBusState& st, Set&& set) const {
  const Index& ix = *ix_;
  auto b = [](bool x) { return x ? 1.0 : 0.0; };
  switch (s.kind) {
    case Kind::speed:
      set(ix.spd, st.speed_mps * kKmhPerMps);
      set(ix.enc, static_cast<double>(s.counter & 0xFF));  // a rolling encoder count
      break;
    case Kind::wheels:
      for (int k = 0; k < 4; ++k) set(ix.w[k], st.wheel_speed_mps[static_cast<std::size_t>(k)] * kKmhPerMps);
      break;
    case Kind::pcm_cruise:
      set(ix.gas_rel, b(st.gas_released));
      set(ix.cr_act, b(st.cruise_active));
      set(ix.acc_net, st.accel_net_mps2);
      set(ix.acc_brk, b(st.acc_braking));
      set(ix.cr_state, st.cruise_state);
      break;
    case Kind::pcm_cruise_2:
      set(ix.brk, b(st.brake_pressed));
      set(ix.main_on, b(st.main_on));
      set(ix.set_spd, round_half_away(st.set_speed_mps * kKmhPerMps));
      set(ix.acc_flt, b(st.acc_faulted));
      break;
    case Kind::brake:
      set(ix.brk_mod, b(st.brake_pressed));
      break;
    case Kind::gas:
      set(ix.gas_rel2, b(st.gas_released));
      set(ix.gas_pedal, st.gas_pedal_pct);
      break;
    case Kind::dsu:
      set(ix.dsu_main, b(st.main_on));
      set(ix.dsu_cancel, b(st.cancel_button));
      set(ix.dsu_set, b(st.set_button));
      set(ix.dsu_res, b(st.resume_button));
      set(ix.dsu_set_spd, round_half_away(st.set_speed_mps * kKmhPerMps));
      set(ix.lead, st.lead_distance_m ? std::min(round_half_away(*st.lead_distance_m), 251.0) : kNoLeadDistance);
      break;
    case Kind::track: {
      const auto& t = st.tracks[s.track];
      set(ix.t_valid, b(t.valid));
      set(ix.t_new, b(t.new_track));
      set(ix.t_long, t.valid ? t.long_dist_m : 0);
      set(ix.t_lat, t.valid ? t.lat_dist_m : 0);
      set(ix.t_rel, t.valid ? t.rel_speed_mps : 0);
      break;
    }
    case Kind::other:
      break;
  }
}

int CarCanEmitter::set_signals(const Scheduled& s, const CarBusState& st, SignalValue* out) const {
  int n = 0;
  visit_signals(s, st, [&](int index, double value) { out[n++] = SignalValue{index, value}; });
  return n;
}

void CarCanEmitter::fill(const Scheduled& s, const CarBusState& st, double* v) const {
  std::fill(v, v + s.message->size(), 0.0);
  SignalValue set[kMaxSetSignals]{};
  const int n = set_signals(s, st, set);
  for (int i = 0; i < n; ++i) v[set[i].index] = set[i].value;
}

void CarCanEmitter::step(std::int64_t t_ns, const CarBusState& state, std::vector<can::Frame>& out) {
  std::size_t first = out.size();
  // Which messages are due, 64 at a time, as a bit mask built without branches: only a
  // few of the messages are due in any step, and testing each in turn mispredicted.
  due_.clear();
  for (std::size_t base = 0; base < schedule_.size(); base += 64) {
    const std::size_t n_chunk = std::min<std::size_t>(64, schedule_.size() - base);
    std::uint64_t due = 0;
    for (std::size_t i = 0; i < n_chunk; ++i) due |= static_cast<std::uint64_t>(next_ns_[base + i] <= t_ns) << i;
    for (; due; due &= due - 1) due_.push_back(static_cast<std::uint32_t>(base) + static_cast<std::uint32_t>(std::countr_zero(due)));
  }
  for (std::uint32_t i : due_) emit_due(i, t_ns, state, out);
  // Schedule order is phase order on the 10 ms grid (see the constructor), so frames come
  // out nearly in time order: insertion sort, one compare per frame when they are, and a
  // frame out of order is lifted out once and the later ones moved up behind it (a swap
  // per position copied the 104-byte frames three times each).
  can::Frame* const f = out.data();
  const std::size_t n = out.size();
  for (std::size_t i = first + 1; i < n; ++i) {
    if (!(f[i].t_ns < f[i - 1].t_ns)) continue;
    const can::Frame lifted = f[i];
    std::size_t j = i;
    for (; j > first && lifted.t_ns < f[j - 1].t_ns; --j) f[j] = f[j - 1];
    f[j] = lifted;
  }
}

void CarCanEmitter::emit_due(std::size_t index, std::int64_t t_ns, const CarBusState& state, std::vector<can::Frame>& out) {
  Scheduled& s = schedule_[index];
  std::int64_t& next_ns = next_ns_[index];
  {
    while (next_ns <= t_ns) {
      if (s.word_path) {
        // Only the signals the car sets are converted (a TRACK_A or PCM_CRUISE frame has
        // twice as many that stay 0), straight into the payload word.
        // Half of the frames repeat the last values (buttons, states, invalid tracks): then
        // the last word is reused.
        // The new values go straight over the last ones while they are compared, each an
        // 8-byte store read back by an 8-byte load (a pair array read back 16 bytes at a
        // time defeated store forwarding and stalled on every frame).
        std::uint64_t changed = s.cached ? 0 : 1;
        std::size_t n_set = 0;
        visit_signals(s, state, [&](int, double value) {
          changed |= std::bit_cast<std::uint64_t>(value) ^ std::bit_cast<std::uint64_t>(s.set_values[n_set]);
          s.set_values[n_set++] = value;
        });
        if (changed) {
          std::uint64_t le = 0, be = 0, raw = 0;
          for (std::size_t i = 0; i < n_set; ++i) {
            const can::SignalPlan& plan = s.message->plans[static_cast<std::size_t>(s.set_index[i])];
            const double value = s.set_values[i];
            if (!(s.encodes_like_previous[i] &&
                  std::bit_cast<std::uint64_t>(value) == std::bit_cast<std::uint64_t>(s.set_values[i - 1]))) {
              bool sat = false;
              raw = plan.value_type == can::ValueType::integer && plan.length <= 52
                        ? can::integer_raw_bits(plan, value, sat)
                        : can::Codec::to_raw_bits(plan, value, nullptr);
            }
            if (plan.kind == can::SignalPlan::Kind::intel) le |= raw << plan.word_shift;
            else be |= raw << plan.word_shift;
          }
          s.last_word = s.base_word | le | __builtin_bswap64(be);
          s.cached = true;
        }
        std::uint64_t w = s.last_word;
        can::Frame& f = out.emplace_back(s.last_frame);  // the template: id, length, bytes 8.. zero
        if (s.counter_index >= 0) {
          const auto& plan = s.message->plans[static_cast<std::size_t>(s.counter_index)];
          w = can::with_signal_bits(w, plan, s.counter);
        }
        if (s.checksum) {
          // Toyota: (id bytes + length + every data byte but the last) & 0xFF, in the last byte
          // (can::toyota_checksum on the bytes; the word holds them in order).
          // The byte sum in SWAR: pairs of bytes into four 16-bit lanes, then the lanes
          // added by one multiply into the top lane (at most 7 x 255, no overflow).
          const unsigned n_sum = f.len > 0 ? f.len - 1u : 0u;
          const std::uint64_t bytes = n_sum >= 8 ? w : (w & ((std::uint64_t{1} << (8 * n_sum)) - 1));
          const std::uint64_t lanes = (bytes & 0x00FF00FF00FF00FFull) + ((bytes >> 8) & 0x00FF00FF00FF00FFull);
          const unsigned sum = s.checksum_base + static_cast<unsigned>((lanes * 0x0001000100010001ull) >> 48);
          w = can::with_signal_bits(w, s.message->plans[static_cast<std::size_t>(s.checksum_index)], sum & 0xFFu);
        }
        std::memcpy(f.data.data(), &w, 8);
        f.t_ns = next_ns;
        ++s.counter;
        next_ns += s.period_ns;
        continue;
      }
      fill(s, state, values_.data());
      const std::size_t n = s.message->size();
      // Bitwise equality is enough to reuse the encoding (equal bits, equal values) and
      // is a plain memcmp, without the unordered-compare branches of comparing doubles.
      if (!s.cached || std::memcmp(values_.data(), s.last_values.data(), n * sizeof(double)) != 0) {
        codec_->encode(*s.message, values_.data(), s.last_frame);
        std::memcpy(s.last_values.data(), values_.data(), n * sizeof(double));
        s.cached = true;
      }
      can::Frame& f = out.emplace_back(s.last_frame);  // a copy, no zeroing first
      {
        if (s.counter_index >= 0) {
          const auto& plan = s.message->plans[static_cast<std::size_t>(s.counter_index)];
          can::insert_bits(plan, s.counter & plan.mask, f.data.data());
        }
        if (s.checksum) {
          const auto& plan = s.message->plans[static_cast<std::size_t>(s.checksum_index)];
          const std::uint64_t sum =
              s.toyota_checksum ? can::toyota_checksum(f) : (*s.checksum)(f, *s.message, s.checksum_index);
          can::insert_bits(plan, sum, f.data.data());
        }
      }
      f.t_ns = next_ns;
      ++s.counter;
      next_ns += s.period_ns;
    }
  }
}

AccControlReader::AccControlReader(std::shared_ptr<const can::Codec> codec) : codec_(std::move(codec)) {
  acc_ = codec_->find("ACC_CONTROL");
  if (!acc_) throw std::logic_error("the project DBC has no ACC_CONTROL");
  i_cmd_ = must_index(*acc_, "ACCEL_CMD");
  i_permit_ = must_index(*acc_, "PERMIT_BRAKING");
  i_cancel_ = must_index(*acc_, "CANCEL_REQ");
  i_release_ = must_index(*acc_, "RELEASE_STANDSTILL");
  if (acc_->size() > kMaxSignals) throw std::logic_error("ACC_CONTROL has more signals than the reader holds");
}

void AccControlReader::on_frame(const can::Frame& f) {
  if (f.extended || f.id != acc_->message->id || f.rtr || f.error) return;
  ++status_.frames;
  if (f.len != acc_->message->length) {
    ++status_.bad_length;
    status_.last_problem = "length " + std::to_string(f.len) + ", expected " + std::to_string(acc_->message->length);
    return;
  }
  if (can::toyota_checksum(f) != f.data[f.len - 1]) {
    ++status_.bad_checksum;
    status_.last_problem = "bad checksum";
    return;
  }
  double values[kMaxSignals];
  codec_->decode(*acc_, f, values);
  status_.last_valid_ns = f.t_ns;
  status_.accel_cmd_mps2 = values[i_cmd_];
  status_.permit_braking = values[i_permit_] != 0;
  status_.cancel_request = values[i_cancel_] != 0;
  status_.release_standstill = values[i_release_] != 0;
  status_.last_problem.clear();
}

}  // namespace sail::vehicle_model
