#include "lab/lab_corrections.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.hpp"
#include "lab/formulas.hpp"

namespace tc = tx::corrections;
using ::testing::HasSubstr;

namespace {
constexpr double kE = 1.4e6, kT = 0.3e-3, kD = 0.038;

tc::CorrectionOptions sand(tc::MembraneModel m, tc::CurvatureTerm c = tc::CurvatureTerm::none) {
  tc::CorrectionOptions o;
  o.membrane = m;
  o.curvature = c;
  o.youngs_modulus = kE;
  o.thickness = kT;
  o.diameter_c = kD;
  return o;
}

// Three rows: start, contraction, dilation (eps_r given so that eps_v = eps_a + 2 eps_r exactly).
tc::StressPath path() {
  tc::StressPath p;
  p.eps_a = {0.0, 0.05, 0.10};
  p.eps_v = {0.0, 0.01, -0.02};
  p.eps_r = {0.0, -0.02, -0.06};
  p.sigma_ax = {60e3, 180e3, 200e3};
  p.sigma_rad = {60e3, 60e3, 60e3};
  return p;
}
}  // namespace

TEST(LabCorrections, InvariantsOfColumns) {
  const std::vector<double> ax{300e3}, rad{100e3};
  const tc::InvariantSeries inv = tc::invariants(ax, rad);
  EXPECT_DOUBLE_EQ(inv.q[0], 200e3);
  EXPECT_NEAR(inv.p[0], 166666.667, 1e-3);
  EXPECT_NEAR(inv.phi[0], std::numbers::pi / 6, 1e-12);
}

TEST(LabCorrections, AstmCorrectsAxialOnly) {
  const tc::CorrectedPath c = tc::correct_stress_path(path(), {}, sand(tc::MembraneModel::astm));
  // Row 2: d_sigma_ax = 4 E t 0.1 / D = 4421.05 Pa; q and p drop by 4421.05 and 4421.05/3 = 1473.68.
  EXPECT_NEAR(c.d_sigma_ax_membrane[2], 4421.0526, 1e-3);
  EXPECT_EQ(c.d_sigma_rad_membrane[2], 0.0);
  EXPECT_NEAR(c.delta_q[2], -4421.0526, 1e-3);
  EXPECT_NEAR(c.delta_p[2], -1473.6842, 1e-3);
  EXPECT_NEAR(c.sigma_rad[2], 60e3, 1e-9);
  // phi: measured asin(140/260) = 32.5790 deg; corrected asin(135.579/255.579) = 32.0377 deg.
  EXPECT_NEAR(c.measured.phi[2] * 180 / std::numbers::pi, 32.5790, 1e-3);
  EXPECT_NEAR(c.corrected.phi[2] * 180 / std::numbers::pi, 32.0377, 1e-3);
}

TEST(LabCorrections, ThinShellCorrectsQLikeAstmAndPWithVolume) {
  const tc::CorrectedPath c = tc::correct_stress_path(path(), {}, sand(tc::MembraneModel::thin_shell));
  // Row 2 (dilating, eps_v = -0.02): d_sigma_ax = 4126.316, d_sigma_rad = +294.737 Pa (compressive).
  EXPECT_NEAR(c.d_sigma_ax_membrane[2], 4126.316, 1e-3);
  EXPECT_NEAR(c.d_sigma_rad_membrane[2], 294.737, 1e-3);
  // Row 1 (contracted, eps_v = +0.01): d_sigma_rad = -(4 E t / 3D) 0.01 = -147.368 Pa (tensile).
  EXPECT_NEAR(c.d_sigma_rad_membrane[1], -147.368, 1e-3);
  for (std::size_t i = 0; i < 3; ++i) {
    // Delta q = -4 E t eps_a / D for any eps_v (nu = 1/2), Delta p = -(4 E t/3D)(eps_a + eps_v).
    const double eps_a = path().eps_a[i], eps_v = path().eps_v[i];
    EXPECT_NEAR(c.delta_q[i], -tc::astm_delta_q(kE, kT, eps_a, kD), 1e-9);
    EXPECT_NEAR(c.delta_p[i], -(4 * kE * kT / (3 * kD)) * (eps_a + eps_v), 1e-9);
  }
}

TEST(LabCorrections, HoopTensionOnRadialStressOnly) {
  const tc::CorrectedPath c = tc::correct_stress_path(path(), {}, sand(tc::MembraneModel::hoop_tension));
  // Row 2: D = 38 mm * 1.06 = 40.28 mm, eps_theta = 0.06: 2 * 420 * 0.06 / 0.04028 = 1251.241 Pa.
  EXPECT_NEAR(c.d_sigma_rad_membrane[2], 1251.241, 1e-3);
  EXPECT_EQ(c.d_sigma_ax_membrane[2], 0.0);
  // q loses it, p gains 2/3 of it.
  EXPECT_NEAR(c.delta_q[2], -1251.241, 1e-3);
  EXPECT_NEAR(c.delta_p[2], 834.161, 1e-3);
}

TEST(LabCorrections, CurvatureTermAddsToAxialStress) {
  const std::vector<double> cell{60e3, 60e3, 60e3};
  const tc::CorrectedPath e =
      tc::correct_stress_path(path(), cell, sand(tc::MembraneModel::none, tc::CurvatureTerm::eq7));
  // Row 2: 1.8 * 60 kPa * 0.06 = 6480 Pa, all of it into q, a third into p.
  EXPECT_NEAR(e.d_sigma_ax_curvature[2], 6480, 1e-9);
  EXPECT_NEAR(e.delta_q[2], 6480, 1e-9);
  EXPECT_NEAR(e.delta_p[2], 2160, 1e-9);
  // Row 1 (eps_r = -0.02): 60e3 (1 - 1/1.02^2) = 60e3 * 0.0388312 = 2329.873 Pa.
  const tc::CorrectedPath f =
      tc::correct_stress_path(path(), cell, sand(tc::MembraneModel::none, tc::CurvatureTerm::closed_form));
  EXPECT_NEAR(f.d_sigma_ax_curvature[1], 2329.873, 1e-3);
}

TEST(LabCorrections, RejectsMismatchedColumns) {
  tc::StressPath p = path();
  p.sigma_rad.pop_back();
  try {
    tc::correct_stress_path(p, {}, sand(tc::MembraneModel::astm));
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("column 'sigma_rad': 2 values, expected 3"));
  }
  tc::CorrectionOptions bad = sand(tc::MembraneModel::astm);
  bad.thickness = 0;
  EXPECT_THROW(tc::correct_stress_path(path(), {}, bad), tx::InputError);
  // A curvature term needs the cell pressure.
  EXPECT_THROW(tc::correct_stress_path(path(), {}, sand(tc::MembraneModel::none, tc::CurvatureTerm::eq7)),
               tx::InputError);
}

TEST(LabCorrections, PeakAndCriticalState) {
  // eps_a = 0, 0.01, ..., 0.30; phi rises to 40 deg at 0.10, then 30 deg from 0.20 on.
  std::vector<double> eps_a;
  tc::InvariantSeries inv;
  for (int i = 0; i <= 30; ++i) {
    eps_a.push_back(0.01 * i);
    const double deg = i <= 10 ? 4.0 * i : (i < 20 ? 40 - (i - 10) : 30);
    inv.phi.push_back(deg * std::numbers::pi / 180);
    inv.q.push_back(1000.0 * i);
    inv.p.push_back(100.0 * i);
  }
  tc::StateOptions opt;
  opt.cs_window = 0.045;  // rows 26..30
  const tc::PeakAndCritical s = tc::peak_and_critical(eps_a, inv, opt);
  EXPECT_EQ(s.peak.index, 10u);
  EXPECT_NEAR(s.peak.q, 10000, 1e-9);
  EXPECT_NEAR(s.peak.phi * 180 / std::numbers::pi, 40, 1e-9);
  // Critical state = mean over rows 26..30: q = 28000, p = 2800, phi = 30 deg, eps_a = 0.28.
  EXPECT_EQ(s.critical.index, 26u);
  EXPECT_NEAR(s.critical.q, 28000, 1e-9);
  EXPECT_NEAR(s.critical.p, 2800, 1e-9);
  EXPECT_NEAR(s.critical.eps_a, 0.28, 1e-12);
  EXPECT_NEAR(s.critical.phi * 180 / std::numbers::pi, 30, 1e-9);
}

TEST(LabCorrections, SummaryAtPeakAndCriticalState) {
  const tc::CorrectedPath c = tc::correct_stress_path(path(), {}, sand(tc::MembraneModel::astm));
  tc::StateOptions opt;
  opt.cs_window = 0.01;  // the last row only
  const tc::CorrectionSummary s = tc::summarise(path().eps_a, c, opt);
  // The peak is the last row here (phi grows along the path): Delta q = -4421.05 at both.
  EXPECT_EQ(s.measured.peak.index, 2u);
  EXPECT_NEAR(s.delta_q_peak, -4421.0526, 1e-3);
  EXPECT_NEAR(s.delta_q_cs, -4421.0526, 1e-3);
  EXPECT_NEAR(s.delta_phi_cs * 180 / std::numbers::pi, 32.0377 - 32.5790, 1e-3);
}

TEST(LabCorrections, MembraneRadialStressRelation) {
  // sigma_rad,membrane = 50 - 2000 eps_v exactly: slope -2000, intercept 50, r = -1.
  std::vector<double> eps_a, eps_v, eps_r, s;
  for (int i = 0; i <= 10; ++i) {
    eps_a.push_back(0.02 * i);
    eps_v.push_back(0.01 - 0.005 * i);
    eps_r.push_back(-0.015 * i);
    s.push_back(50 - 2000 * eps_v.back());
  }
  const tc::MembraneStrainRelation rel = tc::fit_membrane_radial_stress(eps_a, eps_v, eps_r, s, {}, kE, kT, kD);
  EXPECT_NEAR(rel.vs_eps_v.slope, -2000, 1e-8);
  EXPECT_NEAR(rel.vs_eps_v.intercept, 50, 1e-9);
  EXPECT_NEAR(rel.vs_eps_v.pearson_r, -1, 1e-12);
  // eps_r falls with i while the stress rises: correlation -1.
  EXPECT_NEAR(rel.vs_eps_r.pearson_r, -1, 1e-12);
  // Thin-shell slope -(4 * 1.4e6 * 0.3e-3)/(3 * 0.038) = -1680/0.114 = -14736.84 Pa.
  EXPECT_NEAR(rel.thin_shell_slope_eps_v, -14736.842, 1e-3);
}

TEST(LabCorrections, StressPathFromTable) {
  tx::Table t;
  t.add("eps_a", "1").values = {0.0, 0.1};
  t.add("eps_v", "1").values = {0.0, -0.01};
  t.add("q_int", "Pa").values = {0.0, 200e3};
  t.add("p_int", "Pa").values = {100e3, 500e3 / 3};
  const tc::StressPath sp = tc::stress_path_from_table(t, "int");
  // q = 200, p = 166.667 -> sigma_rad = p - q/3 = 100 kPa, sigma_ax = 300 kPa.
  EXPECT_NEAR(sp.sigma_ax[1], 300e3, 1e-6);
  EXPECT_NEAR(sp.sigma_rad[1], 100e3, 1e-6);
  try {
    tc::stress_path_from_table(t, "meas", "s60.h5");
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("s60.h5: column 'q_meas': not in the table"));
  }
}

TEST(LabCorrections, PeakDeltaIsTakenOnTheMeasuredPeakRow) {
  // Measured phi peaks on row 1 (300/100 kPa: 30 deg; row 2: 298/100 kPa: 29.9 deg). The Eq. 7
  // term (k 1.8, p 100 kPa) adds 1.8 kPa on row 1 (eps_r -0.01) and 36 kPa on row 2 (eps_r -0.2),
  // so the corrected peak moves to row 2; Delta q at peak is row 1's 1.8 kPa, not 336 - 300.
  tc::StressPath p;
  p.eps_a = {0.0, 0.05, 0.25};
  p.eps_v = {0.0, 0.0, 0.0};
  p.eps_r = {0.0, -0.01, -0.2};
  p.sigma_ax = {100e3, 300e3, 298e3};
  p.sigma_rad = {100e3, 100e3, 100e3};
  const std::vector<double> cell(3, 100e3);
  const tc::CorrectedPath c = tc::correct_stress_path(p, cell, sand(tc::MembraneModel::none, tc::CurvatureTerm::eq7));
  tc::StateOptions opt;
  opt.cs_window = 0.01;
  const tc::CorrectionSummary s = tc::summarise(p.eps_a, c, opt);
  EXPECT_EQ(s.measured.peak.index, 1u);
  EXPECT_EQ(s.corrected.peak.index, 2u);
  EXPECT_NEAR(s.delta_q_peak, 1800, 1e-9);
  EXPECT_NEAR(s.delta_p_peak, 600, 1e-9);
  EXPECT_NEAR(s.delta_q_cs, 36000, 1e-9);
}

TEST(LabCorrections, MembraneRelationFromAnalysisTable) {
  // eq6_left_rad = 100 - 5000 eps_v on 4 rows plus a row with NaN (an absent group): slope -5000.
  tx::Table t;
  t.add("eps_a", "1").values = {0.0, 0.05, 0.1, 0.15, 0.2};
  t.add("eps_v", "1").values = {0.0, 0.01, 0.0, -0.02, -0.03};
  t.add("eps_r", "1").values = {0.0, -0.02, -0.05, -0.085, -0.115};
  t.add("eq6_left_rad", "Pa").values = {100, 50, 100, 200, NAN};
  const tc::MembraneStrainRelation rel = tc::membrane_relation_from_table(t);
  EXPECT_EQ(rel.vs_eps_v.n, 4u);
  EXPECT_NEAR(rel.vs_eps_v.slope, -5000, 1e-8);
  EXPECT_NEAR(rel.vs_eps_v.intercept, 100, 1e-9);
  EXPECT_NEAR(rel.vs_eps_v.pearson_r, -1, 1e-12);
  EXPECT_TRUE(std::isnan(rel.thin_shell_slope_eps_v));  // no membrane parameters given
  tx::Table bad;
  bad.add("eps_a", "1").values = {0.0};
  EXPECT_THROW(tc::membrane_relation_from_table(bad, {}, 0, 0, 0, "s60"), tx::InputError);
}

TEST(LabCorrections, DemFitRadialTermWithStiffnessScaling) {
  // sigma_rad,membrane = 50 - 2000 eps_v from a DEM run; row 2 has eps_v = -0.02: 50 + 40 = 90 Pa.
  tc::CorrectionOptions o = sand(tc::MembraneModel::dem_fit);
  o.fit_intercept = 50;
  o.fit_slope_eps_v = -2000;
  const tc::CorrectedPath c = tc::correct_stress_path(path(), {}, o);
  EXPECT_NEAR(c.d_sigma_rad_membrane[2], 90, 1e-9);
  EXPECT_NEAR(c.d_sigma_ax_membrane[2], 4126.316, 1e-3);  // thin-shell axial term
  // A run membrane twice as stiff (E t / D = 2 * 1.4e6 * 0.3e-3 / 0.038): the term halves, 45 Pa.
  o.fit_reference_etd = 2 * kE * kT / kD;
  EXPECT_NEAR(tc::correct_stress_path(path(), {}, o).d_sigma_rad_membrane[2], 45, 1e-9);
}
