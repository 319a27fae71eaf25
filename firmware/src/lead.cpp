#include "sail/firmware/lead.hpp"

#include <algorithm>
#include <cmath>

#include "check.hpp"

namespace sail::firmware {

LeadSelector::LeadSelector(LeadConfig cfg) : cfg_(cfg) {
  detail::require_positive(cfg_.no_lead_distance_m, "lead.no_lead_distance_m");
  detail::require_non_negative(cfg_.match_tolerance_m, "lead.match_tolerance_m");
  detail::require_non_negative(cfg_.max_lateral_m, "lead.max_lateral_m");
  detail::require_positive(cfg_.track_stale_s, "lead.track_stale_s");
}

LeadOutputs LeadSelector::step(const LeadInputs& in, double /*dt_s*/) const {
  LeadOutputs out;
  if (!in.lead_distance_m || !std::isfinite(*in.lead_distance_m) || *in.lead_distance_m >= cfg_.no_lead_distance_m ||
      *in.lead_distance_m < 0.0)
    return out;
  const double d = *in.lead_distance_m;
  double best = INFINITY;
  if (in.tracks) {
    for (std::size_t i = 0; i < in.tracks->size(); ++i) {
      const RadarTrack& t = (*in.tracks)[i];
      if (!t.valid || !(t.age_s <= cfg_.track_stale_s) || std::abs(t.lat_dist_m) > cfg_.max_lateral_m) continue;
      // The track's distance when DSU_CRUISE measured d (a positive relative speed opens the
      // gap); ages past the staleness limit are not extrapolated further.
      const double dt =
          in.lead_age_s ? std::clamp(t.age_s - *in.lead_age_s, -cfg_.track_stale_s, cfg_.track_stale_s) : 0.0;
      const double err = std::abs(t.long_dist_m + t.rel_speed_mps * dt - d);
      if (err <= cfg_.match_tolerance_m && err < best) {
        best = err;
        out.track = static_cast<int>(i);
        out.rel_speed_mps = t.rel_speed_mps;
      }
    }
  }
  out.lead = Lead{d, in.ego_speed_mps + out.rel_speed_mps};
  return out;
}

}  // namespace sail::firmware
