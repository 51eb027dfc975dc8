// Each literature formula against a value computed by hand (the arithmetic is in the comment).
// Sand set-up of the seed paper unless stated: E_m = 1.4 MPa, t_m = 0.3 mm, D_c = 38 mm.
#include "lab/formulas.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.hpp"
#include "lab/eq7_fit.hpp"

namespace tc = tx::corrections;
using ::testing::HasSubstr;

namespace {
constexpr double kE = 1.4e6, kT = 0.3e-3, kD = 0.038;
}

TEST(Formulas, AstmDeltaQMatchesHandValue) {
  // 4 * 1.4e6 * 0.3e-3 * 0.10 / 0.038 = 168 / 0.038 = 4421.0526 Pa (literature.md: 4.4 kPa at 10 %)
  EXPECT_NEAR(tc::astm_delta_q(kE, kT, 0.10, kD), 4421.0526, 1e-3);
  // Linear in eps_a: 30 % gives 13.263 kPa.
  EXPECT_NEAR(tc::astm_delta_q(kE, kT, 0.30, kD), 13263.158, 1e-3);
}

TEST(Formulas, AstmRejectsNonPositiveThickness) {
  try {
    tc::astm_delta_q(kE, -1e-3, 0.1, kD);
    FAIL() << "no throw";
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("thickness"));
    EXPECT_THAT(e.what(), HasSubstr("must be > 0"));
  }
}

TEST(Formulas, CompressionShellForceOverAreaIsAstm) {
  // F = pi D t E eps_a = pi * 0.038 * 0.3e-3 * 1.4e6 * 0.1 = pi * 1.596 = 5.01398 N
  const double f = tc::compression_shell_axial_force(kE, kT, 0.1, kD);
  EXPECT_NEAR(f, 5.01398, 1e-5);
  // F / (pi D^2 / 4) = 4421.05 Pa: the ASTM formula is Henkel & Gilbert's shell.
  EXPECT_NEAR(f / (std::numbers::pi * kD * kD / 4), 4421.0526, 1e-3);
}

TEST(Formulas, RadialStrainOfVolumeEquivalentCylinder) {
  // eps_a = 0.1, eps_v = 0: 1 - sqrt(1/0.9) = -0.0540926
  EXPECT_NEAR(tc::radial_strain(0.1, 0.0), -0.0540926, 1e-7);
  // dilation eps_v = -0.05: 1 - sqrt(1.05/0.9) = -0.0801234
  EXPECT_NEAR(tc::radial_strain(0.1, -0.05), -0.0801234, 1e-7);
  EXPECT_THROW(tc::radial_strain(1.0, 0.0), tx::InputError);
}

TEST(Formulas, AreaCorrections) {
  // Circle of pi 0.019^2 has D = 0.038.
  EXPECT_NEAR(tc::diameter_from_area(std::numbers::pi * 0.019 * 0.019), 0.038, 1e-12);
  // 1e-3 / (1 - 0.2) = 1.25e-3
  EXPECT_NEAR(tc::area_undrained(1e-3, 0.2), 1.25e-3, 1e-15);
  // 1e-3 * 0.95 / 0.8 = 1.1875e-3
  EXPECT_NEAR(tc::area_right_cylinder(1e-3, 0.2, 0.05), 1.1875e-3, 1e-15);
}

TEST(Formulas, ParabolicBulgeAreaAtMidHeight) {
  // No deformation: s = 1, x = (-1 + sqrt(25))/4 = 1.
  EXPECT_NEAR(tc::parabolic_radius_ratio(0, 0), 1.0, 1e-15);
  // eps_a = 0.1, eps_v = 0: s = 1/0.9 = 1.11111, 30 s - 5 = 28.3333, sqrt = 5.32291,
  // x = 4.32291/4 = 1.080727, x^2 = 1.167970; check 8x^2 + 4x + 3 = 16.6667 = 15 s.
  const double x = tc::parabolic_radius_ratio(0.1, 0.0);
  EXPECT_NEAR(x, 1.0807266, 1e-7);
  EXPECT_NEAR(8 * x * x + 4 * x + 3, 15 / 0.9, 1e-12);
  EXPECT_NEAR(tc::area_parabolic_mid(1e-3, 0.1, 0.0), 1.1679700e-3, 1e-10);
  // Larger than the mean area V/H = 1.1111e-3 of the right cylinder.
  EXPECT_GT(tc::area_parabolic_mid(1e-3, 0.1, 0.0), tc::area_right_cylinder(1e-3, 0.1, 0.0));
  EXPECT_THROW(tc::parabolic_radius_ratio(0.0, 0.9), tx::InputError);  // s = 0.1 < 1/6
}

TEST(Formulas, SlipPlaneArea) {
  // R = 19 mm, 5 mm shortening on a 60 deg plane: s = 5/tan 60 = 2.886751 mm,
  // s/2R = 0.0759671, acos = 1.494756; 2 R^2 acos = 1.079214e-3 m2;
  // (s/2) sqrt(4R^2 - s^2) = 1.443376e-3 * 0.0378899 = 5.46894e-5; A = 1.024525e-3 m2.
  EXPECT_NEAR(tc::area_slip_plane(0.019, 0.005, std::numbers::pi / 3), 1.024524e-3, 2e-9);
  // No slip: the full circle pi R^2.
  EXPECT_NEAR(tc::area_slip_plane(0.019, 0.0, std::numbers::pi / 3), std::numbers::pi * 0.019 * 0.019, 1e-15);
  EXPECT_THROW(tc::area_slip_plane(0.019, 0.1, std::numbers::pi / 3), tx::InputError);  // s > 2R
}

TEST(Formulas, HoopTensionOfBuckledMembrane) {
  // D = 40 mm on a 38 mm membrane: eps_theta = 40/38 - 1 = 0.0526316;
  // 2 * 1.4e6 * 0.3e-3 * 0.0526316 / 0.040 = 44.2105 / 0.04 = 1105.263 Pa
  EXPECT_NEAR(tc::hoop_tension_delta_sigma_r(kE, kT, 0.040, kD), 1105.263, 1e-3);
  // Slack membrane (D < D_m0): no hoop force.
  EXPECT_EQ(tc::hoop_tension_delta_sigma_r(kE, kT, 0.037, kD), 0.0);
}

TEST(Formulas, ThinShellMembraneTerms) {
  // nu = 0.5, eps_a = 0.1, eps_r = -0.06: E/(1-nu^2) = 1.866667e6;
  // sigma_z = 1.866667e6 (-0.1 + 0.5*0.06) = -130666.7 Pa; sigma_theta = 1.866667e6 (0.06 - 0.05) = 18666.7 Pa;
  // d_sigma_a = 4 * 0.3e-3 * 130666.7 / 0.038 = 4126.316 Pa; d_sigma_r = 2 * 0.3e-3 * 18666.7 / 0.038 = 294.737 Pa
  const tc::ThinShellMembrane m = tc::thin_shell_membrane(kE, kT, 0.5, kD, 0.1, -0.06);
  EXPECT_NEAR(m.sigma_z, -130666.67, 1e-2);
  EXPECT_NEAR(m.sigma_theta, 18666.667, 1e-3);
  EXPECT_NEAR(m.delta_sigma_a, 4126.316, 1e-3);
  EXPECT_NEAR(m.delta_sigma_r, 294.737, 1e-3);
  // For nu = 1/2 the q correction d_sigma_a + d_sigma_r equals ASTM's 4421.05 for any eps_r.
  for (double eps_r : {-0.2, -0.06, 0.0, 0.03}) {
    const tc::ThinShellMembrane s = tc::thin_shell_membrane(kE, kT, 0.5, kD, 0.1, eps_r);
    EXPECT_NEAR(s.delta_sigma_a + s.delta_sigma_r, tc::astm_delta_q(kE, kT, 0.1, kD), 1e-9);
  }
  // Small-strain check against literature.md: d_sigma_r = -(4 E t / 3D) eps_v with
  // eps_v = eps_a + 2 eps_r = -0.02: 14736.84 * 0.02 = 294.737 Pa (same as above).
  EXPECT_NEAR(-(4 * kE * kT / (3 * kD)) * (0.1 + 2 * -0.06), m.delta_sigma_r, 1e-9);
  EXPECT_THROW(tc::thin_shell_membrane(kE, kT, 0.6, kD, 0.1, 0), tx::InputError);
}

TEST(Formulas, FilterPaperCorrection) {
  // K_fp = 200 N/m, P_fp = 0.05 m, A_c = 1e-3 m2: full = 200 * 0.05 / 1e-3 = 10 kPa beyond 2 %,
  // 50 * 0.01 * 10 kPa = 5 kPa at 1 %.
  EXPECT_NEAR(tc::filter_paper_delta_q(200, 0.05, 1e-3, 0.05), 10000, 1e-9);
  EXPECT_NEAR(tc::filter_paper_delta_q(200, 0.05, 1e-3, 0.01), 5000, 1e-9);
}

TEST(Formulas, MembraneModulusFromExtension) {
  // 1 N on a 15 mm loop of 0.3 mm: A_m = 2 * 0.3e-3 * 0.015 = 9e-6 m2, stress 111111 Pa,
  // strain 0.01/0.1 = 0.1: E_m = 1.11111e6 Pa.
  EXPECT_NEAR(tc::membrane_modulus_from_extension(1.0, 0.3e-3, 0.015, 0.01, 0.1), 1.111111e6, 1e-0);
}

TEST(Formulas, InvariantsAndFrictionAngle) {
  // 300/100 kPa: q = 200, p = 500/3 = 166.667, phi = asin(200/400) = 30 deg.
  EXPECT_DOUBLE_EQ(tc::deviator(300e3, 100e3), 200e3);
  EXPECT_NEAR(tc::mean_stress(300e3, 100e3), 166666.667, 1e-3);
  EXPECT_NEAR(tc::friction_angle(300e3, 100e3), std::numbers::pi / 6, 1e-12);
  // Extension (sigma_rad > sigma_ax) uses the larger as sigma_1: same 30 deg.
  EXPECT_NEAR(tc::friction_angle(100e3, 300e3), std::numbers::pi / 6, 1e-12);
  EXPECT_TRUE(std::isnan(tc::friction_angle(-1, -1)));
}

TEST(Formulas, Eq7AndClosedForm) {
  // Eq. 7: 1.8 * 60 kPa * 0.05 = 5400 Pa.
  EXPECT_NEAR(tc::eq7_sigma_zz(1.8, 60e3, -0.05), 5400, 1e-9);
  // Closed form, eps_r = -0.05: 60e3 (1 - 1/1.05^2) = 60e3 * 0.0929705 = 5578.231 Pa, effective k 1.8594.
  EXPECT_NEAR(tc::closed_form_sigma_zz_eps_r(60e3, -0.05), 5578.231, 1e-3);
  // Geometric form: V = 1.2 H A_end gives p (1 - 1/1.2) = 60e3/6 = 10000 Pa.
  const double h = 0.076, a = std::numbers::pi * 0.019 * 0.019;
  EXPECT_NEAR(tc::closed_form_sigma_zz(60e3, h, a, 1.2 * h * a), 10000, 1e-9);
  // Both forms agree when V = pi R^2 H with R = R0 (1 - eps_r) and A_end = pi R0^2.
  const double r = 0.019 * 1.05;
  EXPECT_NEAR(tc::closed_form_sigma_zz(60e3, h, a, std::numbers::pi * r * r * h), 5578.231, 1e-3);
}
