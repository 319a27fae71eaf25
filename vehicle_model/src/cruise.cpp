#include "sail/vehicle_model/cruise.hpp"

#include "round_half_away.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace sail::vehicle_model {

namespace {
// PCM_CRUISE_2 SET_SPEED: whole km/h, 0..255 (NaN: 0).
int set_speed_kph(double mps) {
  const double kph = round_half_away(mps * kMpsToKph);
  if (!(kph > 0.0)) return 0;
  return kph >= 255.0 ? 255 : static_cast<int>(kph);
}
}  // namespace

namespace {

constexpr double kTimeAllowanceS = 1e-9;   // 1000 steps of 1 ms are 1.0 s
constexpr double kRangeAllowance = 1e-9;   // ACCEL_CMD at the limit is in range

// Shortest form with at least one decimal: 2.6, -3.5, 2.0, 1.0, 0.001.
std::string fmt(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", x);
  std::string s = buf;
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s;
}

}  // namespace

std::string_view to_string(CruiseMode m) {
  switch (m) {
    case CruiseMode::off: return "off";
    case CruiseMode::main_on: return "main_on";
    case CruiseMode::engaged: return "engaged";
    case CruiseMode::faulted: return "faulted";
  }
  return "?";
}

std::string_view to_string(CruiseFault f) {
  switch (f) {
    case CruiseFault::none: return "none";
    case CruiseFault::acc_control_missing: return "acc_control_missing";
    case CruiseFault::accel_cmd_out_of_range: return "accel_cmd_out_of_range";
    case CruiseFault::bad_checksum: return "bad_checksum";
  }
  return "?";
}

std::string_view to_string(CruiseEvent e) {
  switch (e) {
    case CruiseEvent::none: return "none";
    case CruiseEvent::main_on: return "main_on";
    case CruiseEvent::main_off: return "main_off";
    case CruiseEvent::engaged: return "engaged";
    case CruiseEvent::resumed: return "resumed";
    case CruiseEvent::set_speed: return "set_speed";
    case CruiseEvent::cancelled: return "cancelled";
    case CruiseEvent::braked: return "braked";
    case CruiseEvent::cancel_request: return "cancel_request";
    case CruiseEvent::faulted: return "faulted";
  }
  return "?";
}

AccCommandInput acc_command_input(const AccControlStatus& status, std::int64_t now_ns,
                                  std::uint64_t bad_checksums_before) {
  AccCommandInput in;
  if (status.last_valid_ns) {
    in.age_s = std::max(0.0, static_cast<double>(now_ns - *status.last_valid_ns) * 1e-9);
    in.accel_cmd_mps2 = status.accel_cmd_mps2;
    in.cancel_request = status.cancel_request;
  }
  in.checksum_ok = status.bad_checksum == bad_checksums_before;
  return in;
}

CruiseConfig CruiseConfig::from(const VehicleParams& p) {
  CruiseConfig c;
  c.accel_cmd_min_mps2 = p.accel_cmd_min_mps2;
  c.accel_cmd_max_mps2 = p.accel_cmd_max_mps2;
  c.acc_control_timeout_s = p.acc_control_timeout_s;
  c.min_engage_speed_mps = p.cruise_min_engage_speed_mps;
  return c;
}

CruiseControl::CruiseControl(CruiseConfig config) : config_(config) {}

void CruiseControl::fault(CruiseFault f, std::string reason) {
  mode_ = CruiseMode::faulted;
  fault_ = f;
  fault_reason_ = std::move(reason);
}

CruiseOutputs CruiseControl::step(const CruiseInputs& in, double dt) {
  CruiseEvent event = CruiseEvent::none;
  if (!in.main_switch) {
    if (mode_ != CruiseMode::off) event = CruiseEvent::main_off;
    mode_ = CruiseMode::off;
    fault_ = CruiseFault::none;
    fault_reason_.clear();
    set_speed_mps_.reset();
    engaged_s_ = 0.0;
    return outputs(in, event);
  }
  if (mode_ == CruiseMode::off) {
    mode_ = CruiseMode::main_on;
    event = CruiseEvent::main_on;
  }
  if (mode_ == CruiseMode::faulted) return outputs(in, event);
  if (mode_ == CruiseMode::engaged && dt > 0.0) engaged_s_ += dt;

  const double timeout = config_.acc_control_timeout_s;
  const bool current = in.acc.age_s < timeout - kTimeAllowanceS;
  const double cmd = in.acc.accel_cmd_mps2;
  if (!in.acc.checksum_ok) {
    fault(CruiseFault::bad_checksum, "bad checksum on ACC_CONTROL");
    return outputs(in, CruiseEvent::faulted);
  }
  if (current && !(cmd >= config_.accel_cmd_min_mps2 - kRangeAllowance &&
                   cmd <= config_.accel_cmd_max_mps2 + kRangeAllowance)) {
    fault(CruiseFault::accel_cmd_out_of_range, "ACCEL_CMD " + fmt(cmd) + " out of range " +
                                                   fmt(config_.accel_cmd_min_mps2) + ".." +
                                                   fmt(config_.accel_cmd_max_mps2));
    return outputs(in, CruiseEvent::faulted);
  }
  if (mode_ == CruiseMode::engaged && std::min(in.acc.age_s, engaged_s_) >= timeout - kTimeAllowanceS) {
    fault(CruiseFault::acc_control_missing, "ACC_CONTROL missing for " + fmt(timeout) + " s");
    return outputs(in, CruiseEvent::faulted);
  }

  const double v = in.speed_mps;
  if (mode_ == CruiseMode::engaged) {
    if (in.buttons.cancel) {
      mode_ = CruiseMode::main_on;
      event = CruiseEvent::cancelled;
    } else if (in.brake_pressed) {
      mode_ = CruiseMode::main_on;
      event = CruiseEvent::braked;
    } else if (current && in.acc.cancel_request) {
      mode_ = CruiseMode::main_on;
      event = CruiseEvent::cancel_request;
    } else if (in.buttons.set) {
      set_speed_mps_ = v;
      event = CruiseEvent::set_speed;
    }
  } else if (mode_ == CruiseMode::main_on) {
    const bool can_engage = !in.brake_pressed && v >= config_.min_engage_speed_mps;
    if (in.buttons.set && can_engage) {
      set_speed_mps_ = v;
      mode_ = CruiseMode::engaged;
      engaged_s_ = 0.0;
      event = CruiseEvent::engaged;
    } else if (in.buttons.resume && can_engage && set_speed_mps_) {
      mode_ = CruiseMode::engaged;
      engaged_s_ = 0.0;
      event = CruiseEvent::resumed;
    }
  }
  return outputs(in, event);
}

CruiseOutputs CruiseControl::outputs(const CruiseInputs& in, CruiseEvent event) const {
  CruiseOutputs o;
  o.mode = mode_;
  const bool engaged = mode_ == CruiseMode::engaged;
  o.cruise_state = engaged ? kCruiseStateEngaged : kCruiseStateOff;
  o.cruise_active = engaged;
  o.main_on = mode_ == CruiseMode::main_on || engaged;
  o.acc_faulted = mode_ == CruiseMode::faulted;
  o.gas_released = !in.gas_pressed;
  o.set_speed_mps = set_speed_mps_.value_or(0.0);
  o.set_speed_kph = set_speed_kph(o.set_speed_mps);
  if (engaged && !in.gas_pressed) {
    const bool current = in.acc.age_s < config_.acc_control_timeout_s - kTimeAllowanceS;
    o.accel_cmd_mps2 = current ? in.acc.accel_cmd_mps2 : 0.0;
  }
  o.fault = fault_;
  o.fault_reason = fault_reason_;
  o.event = event;
  return o;
}

}  // namespace sail::vehicle_model
