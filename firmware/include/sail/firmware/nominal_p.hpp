#pragma once

#include <cmath>

namespace sail::firmware {

// The nominal controller (PAPER_FACTS "Controllers"): u_nom = k_p (v_ref - v), clamped to
// [u_min_mps2, u_max_mps2] (unbounded by default; the deployed velocity_controller
// saturates its output to [-3, 1.5] m/s^2).
struct NominalPConfig {
  double k_p_per_s = 0.8;  // proportional gain, (m/s^2) per (m/s)
  double u_min_mps2 = -INFINITY;
  double u_max_mps2 = INFINITY;
};

struct NominalPInputs {
  double v_ref_mps = 0.0;  // the ramp output
  double v_mps = 0.0;      // measured speed
};

struct NominalPOutputs {
  double u_nom_mps2 = 0.0;
};

class NominalP {
 public:
  explicit NominalP(NominalPConfig cfg = {});

  // Stateless; dt is accepted for the uniform stage interface and unused.
  NominalPOutputs step(const NominalPInputs& in, double dt_s = 0.0) const;

  [[nodiscard]] const NominalPConfig& config() const noexcept { return cfg_; }

 private:
  NominalPConfig cfg_;
};

}  // namespace sail::firmware
