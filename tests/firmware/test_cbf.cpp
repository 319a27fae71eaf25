#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>

#include "sail/firmware/cbf_filter.hpp"

namespace sail::firmware {
namespace {

CbfFilterInputs at(double s, double v, double v_l, double u_nom = 0.0) {
  return CbfFilterInputs{v, Lead{s, v_l}, u_nom};
}

TEST(FwCbf, DefaultsAreThePapers) {
  const CbfFilterConfig c;
  EXPECT_DOUBLE_EQ(c.k_cbf, 0.1);
  EXPECT_DOUBLE_EQ(c.t_min_s, 2.0);
  EXPECT_DOUBLE_EQ(c.s_min_m, 15.0);
  EXPECT_FALSE(c.second_barrier);
  EXPECT_DOUBLE_EQ(c.k1_per_s, 0.5);
  EXPECT_DOUBLE_EQ(c.k2_per_s, 0.5);
  EXPECT_DOUBLE_EQ(c.d_min_m, 6.0);
}

TEST(FwCbf, FormulaAgainstHandComputedValues) {
  const CbfFilter f;
  // s = 50, v = 25, v_l = 20: (0.1/2)(50 - 65) + (-5)/2 = -0.75 - 2.5.
  EXPECT_NEAR(f.step(at(50.0, 25.0, 20.0)).u_safe_mps2, -3.25, 1e-12);
  // s = 100, v = 20, v_l = 22: 0.05 * 45 + 1.
  EXPECT_NEAR(f.step(at(100.0, 20.0, 22.0)).u_safe_mps2, 3.25, 1e-12);
  // On the barrier with equal speeds: zero.
  EXPECT_NEAR(f.step(at(65.0, 25.0, 25.0)).u_safe_mps2, 0.0, 1e-12);
  // Standstill behind a stopped car at s_min: zero.
  EXPECT_NEAR(f.step(at(15.0, 0.0, 0.0)).u_safe_mps2, 0.0, 1e-12);
}

TEST(FwCbf, InactiveWithoutALead) {
  const CbfFilter f;
  const CbfFilterOutputs o = f.step(CbfFilterInputs{25.0, std::nullopt, 1.0});
  EXPECT_TRUE(std::isinf(o.u_safe_mps2));
  EXPECT_GT(o.u_safe_mps2, 0.0);
  EXPECT_FALSE(o.has_lead);
  EXPECT_FALSE(o.active);
  // A lead with non-finite values counts as none.
  const CbfFilterOutputs bad = f.step(at(std::numeric_limits<double>::quiet_NaN(), 25.0, 20.0, 1.0));
  EXPECT_TRUE(std::isinf(bad.u_safe_mps2));
  EXPECT_FALSE(bad.active);
}

TEST(FwCbf, ActiveWhenSafeIsBelowNominal) {
  const CbfFilter f;
  EXPECT_TRUE(f.step(at(50.0, 25.0, 20.0, -3.0)).active);     // -3.25 < -3
  EXPECT_FALSE(f.step(at(50.0, 25.0, 20.0, -3.5)).active);    // -3.25 > -3.5
  EXPECT_FALSE(f.step(at(50.0, 25.0, 20.0, -3.25)).active);   // equal: nominal decides
}

TEST(FwCbf, SecondBarrierTakesTheMinimum) {
  CbfFilterConfig cfg;
  cfg.second_barrier = true;
  const CbfFilter f(cfg);
  // s = 50, v = 25, v_l = 20: barrier 2 = 1.0 * (-5) + 0.25 * 44 = 6; barrier 1 binds.
  const CbfFilterOutputs a = f.step(at(50.0, 25.0, 20.0));
  EXPECT_NEAR(a.u_barrier1_mps2, -3.25, 1e-12);
  EXPECT_NEAR(a.u_barrier2_mps2, 6.0, 1e-12);
  EXPECT_NEAR(a.u_safe_mps2, -3.25, 1e-12);
  // s = 10, v = 10, v_l = 5: barrier 1 = 0.05 * (-25) - 2.5 = -3.75; barrier 2 = -5 + 1 = -4.
  const CbfFilterOutputs b = f.step(at(10.0, 10.0, 5.0));
  EXPECT_NEAR(b.u_barrier1_mps2, -3.75, 1e-12);
  EXPECT_NEAR(b.u_barrier2_mps2, -4.0, 1e-12);
  EXPECT_NEAR(b.u_safe_mps2, -4.0, 1e-12);
  // Off by default: barrier 2 reported as no constraint.
  EXPECT_TRUE(std::isinf(CbfFilter().step(at(10.0, 10.0, 5.0)).u_barrier2_mps2));
}

TEST(FwCbf, ParametersAreConfigAndChecked) {
  CbfFilterConfig cfg;
  cfg.k_cbf = 0.2;
  cfg.t_min_s = 1.0;
  cfg.s_min_m = 5.0;
  // (0.2/1)(40 - (20 + 5)) + (18 - 20)/1 = 3 - 2.
  EXPECT_NEAR(CbfFilter(cfg).step(at(40.0, 20.0, 18.0)).u_safe_mps2, 1.0, 1e-12);
  cfg.t_min_s = 0.0;
  EXPECT_THROW(CbfFilter{cfg}, std::invalid_argument);
}

}  // namespace
}  // namespace sail::firmware
