#pragma once

namespace sail::firmware {

// u = min(u_nom, u_safe), clamped to the range the car accepts (panda safety) and
// rate-limited like openpilot's ACC command (PAPER_FACTS, CAN section).
struct AccelLimitsConfig {
  double u_min_mps2 = -3.5;
  double u_max_mps2 = 2.0;
  double jerk_max_mps3 = 4.0;  // |du/dt| limit, both directions
};

struct AccelLimitsInputs {
  double u_nom_mps2 = 0.0;
  double u_safe_mps2 = 0.0;  // +infinity = no constraint
};

struct AccelLimitsOutputs {
  double u_min_of_mps2 = 0.0;  // min(u_nom, u_safe), before limits
  double u_mps2 = 0.0;         // clamped and jerk-limited
  bool clamped = false;        // the range limit changed the value
  bool jerk_limited = false;   // the jerk limit changed the value
};

class AccelLimits {
 public:
  explicit AccelLimits(AccelLimitsConfig cfg = {});

  AccelLimitsOutputs step(const AccelLimitsInputs& in, double dt_s);
  // Sets the previous output (clamped into range), e.g. to what was really sent.
  void reset(double u_mps2 = 0.0);

  [[nodiscard]] double last() const noexcept { return last_; }
  [[nodiscard]] const AccelLimitsConfig& config() const noexcept { return cfg_; }

 private:
  AccelLimitsConfig cfg_;
  double last_ = 0.0;  // starts at zero: the car starts from a zero command
};

}  // namespace sail::firmware
