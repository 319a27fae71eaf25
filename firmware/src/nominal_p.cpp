#include "sail/firmware/nominal_p.hpp"

#include <stdexcept>

#include "check.hpp"

namespace sail::firmware {

NominalP::NominalP(NominalPConfig cfg) : cfg_(cfg) {
  detail::require_non_negative(cfg_.k_p_per_s, "nominal.k_p_per_s");
  if (std::isnan(cfg_.u_min_mps2) || std::isnan(cfg_.u_max_mps2) || !(cfg_.u_min_mps2 <= 0.0 && 0.0 <= cfg_.u_max_mps2))
    throw std::invalid_argument("sail::firmware config: nominal.u_min_mps2 <= 0 <= nominal.u_max_mps2 is required");
}

NominalPOutputs NominalP::step(const NominalPInputs& in, double /*dt_s*/) const {
  double u = cfg_.k_p_per_s * (in.v_ref_mps - in.v_mps);
  if (u < cfg_.u_min_mps2) u = cfg_.u_min_mps2;
  if (u > cfg_.u_max_mps2) u = cfg_.u_max_mps2;
  return NominalPOutputs{u};
}

}  // namespace sail::firmware
