#include "sail/firmware/cbf_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "check.hpp"

namespace sail::firmware {

CbfFilter::CbfFilter(CbfFilterConfig cfg) : cfg_(cfg) {
  detail::require_positive(cfg_.k_cbf, "cbf.k_cbf");
  detail::require_positive(cfg_.t_min_s, "cbf.t_min_s");
  detail::require_non_negative(cfg_.s_min_m, "cbf.s_min_m");
  detail::require_positive(cfg_.k1_per_s, "cbf.k1_per_s");
  detail::require_positive(cfg_.k2_per_s, "cbf.k2_per_s");
  detail::require_non_negative(cfg_.d_min_m, "cbf.d_min_m");
}

CbfFilterOutputs CbfFilter::step(const CbfFilterInputs& in, double /*dt_s*/) const {
  constexpr double inf = std::numeric_limits<double>::infinity();
  CbfFilterOutputs out;
  out.u_safe_mps2 = inf;
  out.u_barrier1_mps2 = inf;
  out.u_barrier2_mps2 = inf;
  const bool lead_ok = in.lead.has_value() && std::isfinite(in.lead->spacing_m) &&
                       std::isfinite(in.lead->lead_speed_mps) && std::isfinite(in.v_mps);
  if (!lead_ok) {
    return out;
  }
  const double s = in.lead->spacing_m;
  const double v_l = in.lead->lead_speed_mps;
  const double v = in.v_mps;
  out.has_lead = true;
  out.u_barrier1_mps2 =
      (cfg_.k_cbf / cfg_.t_min_s) * (s - (cfg_.t_min_s * v + cfg_.s_min_m)) + (v_l - v) / cfg_.t_min_s;
  out.u_safe_mps2 = out.u_barrier1_mps2;
  if (cfg_.second_barrier) {
    out.u_barrier2_mps2 =
        (cfg_.k1_per_s + cfg_.k2_per_s) * (v_l - v) + cfg_.k1_per_s * cfg_.k2_per_s * (s - cfg_.d_min_m);
    out.u_safe_mps2 = std::min(out.u_barrier1_mps2, out.u_barrier2_mps2);
  }
  out.active = out.u_safe_mps2 < in.u_nom_mps2;
  return out;
}

}  // namespace sail::firmware
