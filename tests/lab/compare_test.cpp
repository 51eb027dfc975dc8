#include "lab/compare.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

#include "core/error.hpp"
#include "lab/lab_data.hpp"

namespace tc = tx::corrections;
namespace fs = std::filesystem;
using ::testing::HasSubstr;

TEST(Compare, InterpolatesLinearly) {
  const std::vector<double> x{0, 1, 2}, y{0, 10, 40};
  EXPECT_NEAR(tc::interpolate(x, y, 1.5), 25, 1e-12);  // halfway between 10 and 40
  EXPECT_EQ(tc::interpolate(x, y, 2), 40);
  EXPECT_TRUE(std::isnan(tc::interpolate(x, y, 2.1)));  // no extrapolation
  const std::vector<double> bad{0, 2, 1};
  EXPECT_THROW(tc::interpolate(bad, y, 0.5), tx::InputError);
}

TEST(Compare, CurveDifferenceHandExample) {
  // a: y = x at x = 0..3; b: y = 2x on x = 0, 2, 4. At a's x: b - a = 0, 1, 2, 3:
  // RMSE = sqrt((0 + 1 + 4 + 9)/4) = sqrt(3.5) = 1.870829, max 3 at x = 3, mean 1.5.
  const std::vector<double> xa{0, 1, 2, 3}, ya{0, 1, 2, 3}, xb{0, 2, 4}, yb{0, 4, 8};
  const tc::CurveDiff d = tc::compare_curves(xa, ya, xb, yb);
  EXPECT_EQ(d.n, 4u);
  EXPECT_NEAR(d.rmse, 1.870829, 1e-6);
  EXPECT_NEAR(d.max_abs, 3, 1e-12);
  EXPECT_NEAR(d.x_at_max, 3, 1e-12);
  EXPECT_NEAR(d.mean, 1.5, 1e-12);
  // Only the overlap counts: b on [0, 1.5] covers a's x = 0, 1.
  const std::vector<double> xc{0, 1.5}, yc{0, 3};
  EXPECT_EQ(tc::compare_curves(xa, ya, xc, yc).n, 2u);
  const std::vector<double> far{10, 11};
  EXPECT_THROW(tc::compare_curves(xa, ya, far, yc, "lab vs dem"), tx::InputError);
}

TEST(Compare, LabCsvAgainstDemTableEndToEnd) {
  // Lab: the ffrancoa CD test at 100 kPa (H 200 mm, D 100 mm; sample_data/lab/PROVENANCE.md).
  tc::LabCsvMapping m;
  m.has_header = false;
  m.axial = {"", 1, "mm"};
  m.load = {"", 2, "kN"};
  m.volume = tc::ColumnRef{"", 3, "cm3"};
  m.volume_sign = tc::VolumeSign::expansion_positive;  // volume lost = Vb0 - Vb
  m.cell_pressure_value = 100e3;
  m.height = 0.2;
  m.diameter = 0.1;
  const tc::LabTest lab = tc::read_lab_csv(fs::path(TX_SOURCE_DIR) / "sample_data/lab/CD_100kPa.csv", m);
  const tc::TestCurves lc = tc::curves_from_lab(lab);

  // A "DEM run" analysis table on the same eps_a grid: q 5 kPa above the lab curve, eps_v
  // 0.002 below, so the differences are known exactly.
  tx::Table t;
  std::vector<double> ea, ev, q, p;
  for (std::size_t i = 0; i < lab.size(); ++i) {
    ea.push_back(lc.eps_a[i]);
    ev.push_back(lc.eps_v[i] - 0.002);
    q.push_back(lc.q[i] + 5e3);
    p.push_back(100e3 + (lc.q[i] + 5e3) / 3);
  }
  t.add("eps_a", "1").values = ea;
  t.add("eps_v", "1").values = ev;
  t.add("q_int", "Pa").values = q;
  t.add("p_int", "Pa").values = p;
  const tc::TestCurves dem = tc::curves_from_path("dem", tc::stress_path_from_table(t, "int"));
  const tc::TestComparison c = tc::compare_tests(lc, dem);
  EXPECT_EQ(c.q.n, 28u);
  EXPECT_NEAR(c.q.rmse, 5e3, 1e-6);
  EXPECT_NEAR(c.q.max_abs, 5e3, 1e-6);
  EXPECT_NEAR(c.eps_v.rmse, 0.002, 1e-12);
  EXPECT_NEAR(c.eps_v.mean, -0.002, 1e-12);
  // Peak phi of the lab test at the last row: q = 208981.5 Pa over sigma_3 = 100 kPa:
  // asin(208.98/408.98) = 30.729 deg, eps_a = 0.15.
  EXPECT_NEAR(c.reference_states.peak.eps_a, 0.15, 1e-12);
  EXPECT_NEAR(c.reference_states.peak.phi * 180 / std::numbers::pi, 30.729, 1e-3);
  // The DEM curve has the higher phi everywhere after the start.
  EXPECT_GT(c.other_states.peak.phi, c.reference_states.peak.phi);
  // Table output: one row, q_rmse in Pa, phi in degrees.
  const std::vector<tc::TestComparison> rows{c};
  const tx::Table out = tc::comparison_table(rows);
  EXPECT_EQ(out.rows(), 1u);
  EXPECT_NEAR(out.find("q_rmse")->values[0], 5e3, 1e-6);
  EXPECT_EQ(out.find("phi_rmse")->unit, "deg");
}

TEST(Compare, RejectsDecreasingStrain) {
  tc::TestCurves a{"lab", {0, 0.1, 0.05}, {0, 1, 2}, {1, 1, 1}, {0, 0, 0}, {0, 0.1, 0.2}};
  tc::TestCurves b{"dem", {0, 0.1, 0.2}, {0, 1, 2}, {1, 1, 1}, {0, 0, 0}, {0, 0.1, 0.2}};
  try {
    tc::compare_tests(a, b);
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("lab vs dem: q: reference"));
    EXPECT_THAT(e.what(), HasSubstr("eps_a decreases at row 2"));
  }
}
