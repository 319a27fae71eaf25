#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "sail/firmware/nominal_p.hpp"

namespace sail::firmware {
namespace {

TEST(FwNominal, DefaultGainIsThePapers) { EXPECT_DOUBLE_EQ(NominalPConfig{}.k_p_per_s, 0.8); }

TEST(FwNominal, ProportionalToTheSpeedError) {
  const NominalP p;
  EXPECT_DOUBLE_EQ(p.step(NominalPInputs{25.0, 20.0}).u_nom_mps2, 4.0);
  EXPECT_DOUBLE_EQ(p.step(NominalPInputs{20.0, 25.0}).u_nom_mps2, -4.0);
  EXPECT_DOUBLE_EQ(p.step(NominalPInputs{22.0, 22.0}).u_nom_mps2, 0.0);
  EXPECT_NEAR(p.step(NominalPInputs{26.8224, 24.5872}).u_nom_mps2, 0.8 * 2.2352, 1e-12);
}

TEST(FwNominal, GainIsConfigAndChecked) {
  const NominalP p(NominalPConfig{0.5});
  EXPECT_DOUBLE_EQ(p.step(NominalPInputs{10.0, 6.0}).u_nom_mps2, 2.0);
  EXPECT_THROW(NominalP(NominalPConfig{-0.1}), std::invalid_argument);
}

TEST(FwNominal, OutputClampIsConfigUnboundedByDefault) {
  EXPECT_EQ(NominalPConfig{}.u_min_mps2, -INFINITY);
  EXPECT_EQ(NominalPConfig{}.u_max_mps2, INFINITY);
  EXPECT_DOUBLE_EQ(NominalP().step(NominalPInputs{0.0, 30.0}).u_nom_mps2, -24.0);
  // The deployed velocity_controller's saturation.
  const NominalP p(NominalPConfig{0.8, -3.0, 1.5});
  EXPECT_DOUBLE_EQ(p.step(NominalPInputs{25.0, 20.0}).u_nom_mps2, 1.5);
  EXPECT_DOUBLE_EQ(p.step(NominalPInputs{20.0, 25.0}).u_nom_mps2, -3.0);
  EXPECT_DOUBLE_EQ(p.step(NominalPInputs{20.0, 21.0}).u_nom_mps2, -0.8);
  EXPECT_THROW(NominalP(NominalPConfig{0.8, 0.5, 1.5}), std::invalid_argument);
  EXPECT_THROW(NominalP(NominalPConfig{0.8, -3.0, -0.5}), std::invalid_argument);
  EXPECT_THROW(NominalP(NominalPConfig{0.8, NAN, 1.5}), std::invalid_argument);
}

}  // namespace
}  // namespace sail::firmware
