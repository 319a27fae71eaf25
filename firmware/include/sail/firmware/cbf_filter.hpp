#pragma once

#include <optional>

namespace sail::firmware {

// The CBF safety filter (PAPER_FACTS "Controllers"):
//   u_safe = (k / t_min) (s - (t_min v + s_min)) + (v_l - v) / t_min
// and, optionally, the second barrier of the authors' code
//   u_safe2 = (k1 + k2) (v_l - v) + k1 k2 (s - d_min), taking the minimum of both.
struct CbfFilterConfig {
  double k_cbf = 0.1;         // barrier gain k_CBF, 1/s
  double t_min_s = 2.0;       // minimum time gap
  double s_min_m = 15.0;      // standstill spacing
  bool second_barrier = false;
  double k1_per_s = 0.5;      // second barrier gains
  double k2_per_s = 0.5;
  double d_min_m = 6.0;       // second barrier minimum distance
};

struct Lead {
  double spacing_m = 0.0;      // s, bumper to bumper
  double lead_speed_mps = 0.0;  // v_l
};

struct CbfFilterInputs {
  double v_mps = 0.0;        // ego speed
  std::optional<Lead> lead;  // nullopt: no lead, no constraint
  double u_nom_mps2 = 0.0;   // to report whether the filter is active
};

struct CbfFilterOutputs {
  // +infinity when there is no lead (no constraint), so min(u_nom, u_safe) == u_nom.
  double u_safe_mps2 = 0.0;
  double u_barrier1_mps2 = 0.0;  // the paper's barrier (+inf without a lead)
  double u_barrier2_mps2 = 0.0;  // the second barrier (+inf when off or without a lead)
  bool has_lead = false;
  bool active = false;  // u_safe < u_nom: the filter overrides the nominal controller
};

class CbfFilter {
 public:
  explicit CbfFilter(CbfFilterConfig cfg = {});

  // Stateless; dt is accepted for the uniform stage interface and unused.
  CbfFilterOutputs step(const CbfFilterInputs& in, double dt_s = 0.0) const;

  [[nodiscard]] const CbfFilterConfig& config() const noexcept { return cfg_; }

 private:
  CbfFilterConfig cfg_;
};

}  // namespace sail::firmware
