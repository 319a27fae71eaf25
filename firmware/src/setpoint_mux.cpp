#include "sail/firmware/setpoint_mux.hpp"

#include <cmath>

namespace sail::firmware {

std::string_view to_string(SetpointSource s) noexcept {
  switch (s) {
    case SetpointSource::measured: return "measured";
    case SetpointSource::vsl: return "vsl";
    case SetpointSource::driver_set: return "driver_set";
  }
  return "unknown";
}

std::string_view to_string(MuxReason r) noexcept {
  switch (r) {
    case MuxReason::controls_not_allowed: return "controls_not_allowed";
    case MuxReason::vsl: return "vsl";
    case MuxReason::vsl_capped: return "vsl_capped";
    case MuxReason::outside_corridor: return "outside_corridor";
    case MuxReason::vsl_missing: return "vsl_missing";
    case MuxReason::vsl_stale: return "vsl_stale";
  }
  return "unknown";
}

SetpointMuxOutputs SetpointMux::step(const SetpointMuxInputs& in, double /*dt_s*/) const {
  SetpointMuxOutputs out;
  if (!in.controls_allowed) {
    out.v_gr_mps = in.measured_speed_mps;
    out.source = SetpointSource::measured;
    out.why = MuxReason::controls_not_allowed;
    return out;
  }
  const bool have_vsl = in.vsl_speed_mps.has_value() && std::isfinite(*in.vsl_speed_mps);
  if (in.in_corridor && have_vsl && in.vsl_fresh) {
    out.source = SetpointSource::vsl;
    out.v_gr_mps = *in.vsl_speed_mps;
    out.why = MuxReason::vsl;
    if (cfg_.cap_vsl_at_set_speed && in.driver_set_speed_mps < out.v_gr_mps) {
      out.v_gr_mps = in.driver_set_speed_mps;
      out.why = MuxReason::vsl_capped;
    }
    return out;
  }
  out.source = SetpointSource::driver_set;
  out.v_gr_mps = in.driver_set_speed_mps;
  if (!in.in_corridor) {
    out.why = MuxReason::outside_corridor;
  } else if (!have_vsl) {
    out.why = MuxReason::vsl_missing;
  } else {
    out.why = MuxReason::vsl_stale;
  }
  return out;
}

}  // namespace sail::firmware
