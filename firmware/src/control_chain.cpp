#include "sail/firmware/control_chain.hpp"

#include <algorithm>

namespace sail::firmware {

std::string_view to_string(ControlMode m) noexcept {
  switch (m) {
    case ControlMode::nominal: return "nominal";
    case ControlMode::cbf: return "cbf";
    case ControlMode::aeb: return "aeb";
  }
  return "unknown";
}

ControlChain::ControlChain(ControlChainConfig cfg)
    : cfg_(cfg),
      mux_(cfg.mux),
      ramp_(cfg.ramp),
      nominal_(cfg.nominal),
      cbf_(cfg.cbf),
      aeb_(cfg.aeb),
      limits_(cfg.limits),
      engagement_(cfg.engagement) {}

ChainOutputs ControlChain::step(const ChainInputs& in, double dt_s) {
  ChainOutputs out;

  EngagementInputs eng_in;
  eng_in.cruise_state = in.cruise_state;
  eng_in.gas_released = in.gas_released;
  eng_in.brake_pressed = in.brake_pressed;
  eng_in.speed_age_s = in.speed_age_s;
  eng_in.lead_age_s = in.lead_age_s;
  eng_in.cruise_age_s = in.cruise_age_s;
  eng_in.cancel_request = in.cancel_request;

  // Switch 1 needs libpanda's controls_allowed of this very step.
  SetpointMuxInputs mux_in;
  mux_in.controls_allowed = engagement_.controls_allowed(eng_in);
  mux_in.measured_speed_mps = in.v_mps;
  mux_in.driver_set_speed_mps = in.driver_set_speed_mps;
  mux_in.in_corridor = in.in_corridor;
  mux_in.vsl_speed_mps = in.vsl_speed_mps;
  mux_in.vsl_fresh = in.vsl_fresh;
  const SetpointMuxOutputs mux = mux_.step(mux_in, dt_s);
  out.v_gr_mps = mux.v_gr_mps;
  out.source = mux.source;
  out.mux_why = mux.why;

  // Switch 1: while controls are not allowed the ramp sits on the measured speed itself
  // (not rate-limited towards it), so engaging starts from the car's speed, never from a
  // stale or initial value. The reset comes after this step's dt: it sets the value as of
  // now, so the first move after engaging is limited by the time since then (reset before
  // the step, a sample-and-hold ramp counted this step's dt twice: fuzz_firmware_core).
  out.ramp_mps = ramp_.step(RampInputs{mux.v_gr_mps}, dt_s).value_mps;
  if (!mux_in.controls_allowed) {
    ramp_.reset(in.v_mps);
    out.ramp_mps = ramp_.value();
  }
  out.u_nom_mps2 = nominal_.step(NominalPInputs{out.ramp_mps, in.v_mps}, dt_s).u_nom_mps2;

  const CbfFilterOutputs cbf = cbf_.step(CbfFilterInputs{in.v_mps, in.lead, out.u_nom_mps2}, dt_s);
  out.u_safe_mps2 = cbf.u_safe_mps2;
  // The reserve for a harder lead brake than the AEB can answer in time, with the
  // command the ego carries into the lag (what the jerk limit last let out). It is a
  // second barrier: while it decides the mode is cbf (a barrier holds the car back), but
  // u_safe stays the paper's law, so telemetry's U_SAFE is what the paper computes and a
  // controller fit sees these samples as limited (U_CMD != min(U_NOM, U_SAFE)).
  const ReserveLimit reserve = reserve_limit(cfg_.aeb, in.v_mps, in.lead, limits_.last());
  out.u_reserve_mps2 = reserve.u_mps2;
  out.reserve_active = reserve.u_mps2 < std::min(out.u_nom_mps2, cbf.u_safe_mps2);
  const double u_barrier = std::min(cbf.u_safe_mps2, reserve.u_mps2);
  out.mode = u_barrier < out.u_nom_mps2 ? ControlMode::cbf : ControlMode::nominal;

  EmergencyBrakeInputs aeb_in;
  aeb_in.v_mps = in.v_mps;
  aeb_in.lead = in.lead;
  aeb_in.lead_track = in.lead_track;
  aeb_in.ego_accel_mps2 = limits_.last();
  aeb_in.armed = mux_in.controls_allowed;
  const EmergencyBrakeOutputs aeb = aeb_.step(aeb_in, dt_s);
  out.aeb_active = aeb.active;
  out.aeb_fired = aeb.fired;
  out.aeb_predicted_gap_m = aeb.predicted_gap_m;
  out.lead_accel_mps2 = aeb.lead_accel_mps2;

  const AccelLimitsOutputs lim = limits_.step(AccelLimitsInputs{out.u_nom_mps2, u_barrier}, dt_s);
  out.u_min_mps2 = lim.u_min_of_mps2;
  out.u_limited_mps2 = lim.u_mps2;
  if (aeb.active) {
    // A safety override is not slowed by the comfort jerk limit: the car's full braking at
    // once, and the jerk limit carries on from there once it releases.
    out.mode = ControlMode::aeb;
    out.u_min_mps2 = std::min(out.u_min_mps2, aeb.u_mps2);
    limits_.reset(cfg_.limits.u_min_mps2);
    out.u_limited_mps2 = limits_.last();
  }

  eng_in.u_cmd_mps2 = out.u_limited_mps2;
  const EngagementOutputs eng = engagement_.step(eng_in, dt_s);
  out.u_cmd_mps2 = eng.u_send_mps2;
  out.allowed = eng.allowed;
  out.cancel = eng.cancel;
  out.why = eng.why;
  // While the engagement rules force zero, the jerk limit starts again from what was sent,
  // so the first real command after the hold rises from zero at the jerk limit.
  if (eng.zeroed) {
    limits_.reset(0.0);
  }
  return out;
}

}  // namespace sail::firmware
