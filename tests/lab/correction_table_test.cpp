#include <unistd.h>
#include "lab/correction_table.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "core/error.hpp"

namespace tc = tx::corrections;
namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace {
// Sand membrane and sample of the seed paper, 60 and 300 kPa, a dilating path
// eps_a 0 -> 0.3 with eps_v 0 -> -0.06 (linear), tabulated at eps_a = 0.1 and 0.2.
tc::CorrectionTableSpec sand() {
  tc::CorrectionTableSpec s;
  s.youngs_modulus = 1.4e6;
  s.thickness = 0.3e-3;
  s.diameter = 0.038;
  s.height = 0.076;
  s.cell_pressures = {60e3, 300e3};
  s.eps_a_steps = {0.1, 0.2};
  return s;
}
const std::vector<double> kEpsA{0.0, 0.3}, kEpsV{0.0, -0.06};

double at(const tx::Table& t, const char* col, std::size_t row) { return t.find(col)->values.at(row); }
}  // namespace

TEST(CorrectionTable, TabulatesEveryCorrection) {
  const tx::Table t = tc::correction_table(sand(), kEpsA, kEpsV);
  ASSERT_EQ(t.rows(), 4u);                         // 2 pressures x 2 steps
  EXPECT_EQ(t.find("d_q_filter_paper"), nullptr);  // not asked for: absent, not zero
  // Row 0: p = 60 kPa, eps_a = 0.1, eps_v interpolated = -0.02.
  EXPECT_EQ(at(t, "cell_pressure", 0), 60e3);
  EXPECT_NEAR(at(t, "eps_v", 0), -0.02, 1e-15);
  // eps_r = 1 - sqrt(1.02/0.9) = -0.0645813
  EXPECT_NEAR(at(t, "eps_r", 0), -0.0645813, 1e-7);
  // ASTM 4 * 1.4e6 * 0.3e-3 * 0.1 / 0.038 = 4421.05 Pa; thin shell gives the same Delta q.
  EXPECT_NEAR(at(t, "d_q_astm", 0), 4421.0526, 1e-3);
  EXPECT_NEAR(at(t, "d_q_thin_shell", 0), -4421.0526, 1e-3);
  // Eq. 7: 1.8 * 60e3 * 0.0645813 = 6974.78 Pa; closed form 60e3 (1 - 1/1.0645813^2) = 7058.82 Pa.
  EXPECT_NEAR(at(t, "sigma_zz_eq7", 0), 6974.780, 1e-3);
  EXPECT_NEAR(at(t, "sigma_zz_closed_form", 0), 7058.824, 1e-3);
  // Area V/H = A_c 1.02/0.9 with A_c = pi 0.019^2 = 1.1341149e-3: 1.2853302e-3 m2.
  EXPECT_NEAR(at(t, "area_right_cylinder", 0), 1.2853302e-3, 1e-10);
  // Relative to the cell: 4421.05/60e3 = 0.073684; at 300 kPa (row 2): 0.014737.
  EXPECT_NEAR(at(t, "d_q_astm_rel_cell", 0), 0.0736842, 1e-7);
  EXPECT_NEAR(at(t, "d_q_astm_rel_cell", 2), 0.0147368, 1e-7);
  // The membrane terms do not depend on the cell pressure, the curvature terms scale with it.
  EXPECT_EQ(at(t, "d_q_astm", 2), at(t, "d_q_astm", 0));
  EXPECT_NEAR(at(t, "sigma_zz_eq7", 2), 5 * at(t, "sigma_zz_eq7", 0), 1e-9);
}

TEST(CorrectionTable, FilterPaperColumnWhenGiven) {
  tc::CorrectionTableSpec s = sand();
  s.filter_load_per_perimeter = 200;  // N/m
  s.filter_covered_perimeter = 0.05;  // m
  const tx::Table t = tc::correction_table(s, kEpsA, kEpsV);
  // 200 * 0.05 / 1.1341149e-3 = 8817.448 Pa beyond 2 % strain.
  EXPECT_NEAR(at(t, "d_q_filter_paper", 0), 8817.448, 1e-3);
}

TEST(CorrectionTable, RejectsStepOutsideThePath) {
  tc::CorrectionTableSpec s = sand();
  s.eps_a_steps = {0.1, 0.4};
  try {
    tc::correction_table(s, kEpsA, kEpsV);
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("eps_a_steps: 0.400000 is outside the strain path"));
  }
  s = sand();
  s.thickness = 0;
  EXPECT_THROW(tc::correction_table(s, kEpsA, kEpsV), tx::InputError);
}

TEST(CorrectionTable, MarkdownAndCsv) {
  const tx::Table t = tc::correction_table(sand(), kEpsA, kEpsV);
  const std::string md = tc::to_markdown(t);
  EXPECT_THAT(md, HasSubstr("| cell_pressure [kPa] | eps_a [1] |"));
  EXPECT_THAT(md, HasSubstr("| d_q_astm [kPa] |"));
  // First data row starts "| 60 | 0.1 | -0.02 |" and shows 4421.05 Pa as 4.421 kPa.
  EXPECT_THAT(md, HasSubstr("\n| 60 | 0.1 | -0.02 | -0.06458 |"));
  EXPECT_THAT(md, HasSubstr("| 4.421 |"));
  // 2 header lines + 4 rows.
  EXPECT_EQ(std::count(md.begin(), md.end(), '\n'), 6);
  // CSV round trip through tx::Table.
  const fs::path p = fs::temp_directory_path() / ("tx_lab_correction_table_" + std::to_string(::getpid()) + ".csv");
  t.write_csv(p);
  const tx::Table back = tx::Table::read_csv(p);
  fs::remove(p);
  EXPECT_NEAR(back.find("d_q_astm")->values[0], 4421.0526, 1e-3);
  EXPECT_EQ(back.find("d_q_astm")->unit, "Pa");
}

TEST(CorrectionTable, DemVsStandardBesideTheRun) {
  // A two-row analysis table (corrections/analysis.hpp names), p = 60 kPa, no group (5) column.
  tx::Table a;
  a.add("eps_a", "1").values = {0.0, 0.1};
  a.add("eps_v", "1").values = {0.0, -0.02};
  a.add("eps_r", "1").values = {0.0, -0.06};
  a.add("q_int", "Pa").values = {0.0, 150e3};
  a.add("q_meas", "Pa").values = {0.0, 140e3};
  a.add("p_int", "Pa").values = {60e3, 112e3};
  a.add("p_meas", "Pa").values = {60e3, 106e3};
  a.add("eq6_left_rad", "Pa").values = {-50, 300};
  const tx::Table t = tc::dem_vs_standard_table(a, sand(), "s60");
  EXPECT_EQ(t.find("sigma_zz_app_lat"), nullptr);  // absent in the run: absent here
  // Measured correction 10 kPa against ASTM's 4.421 kPa at 10 % (the paper: the standard underestimates).
  EXPECT_NEAR(at(t, "delta_q_dem", 1), 10e3, 1e-9);
  EXPECT_NEAR(at(t, "delta_p_dem", 1), 6e3, 1e-9);
  EXPECT_NEAR(at(t, "d_q_astm", 1), 4421.0526, 1e-3);
  // Thin shell with the run's eps_r = -0.06: d_sigma_rad = 294.737 Pa (formulas_test), Eq. 7 1.8 * 60e3 * 0.06.
  EXPECT_NEAR(at(t, "d_sigma_rad_thin_shell", 1), 294.737, 1e-3);
  EXPECT_NEAR(at(t, "sigma_zz_eq7", 1), 6480, 1e-9);
  EXPECT_NEAR(at(t, "membrane_rad", 1), 300, 1e-12);
  tx::Table bad;
  bad.add("eps_a", "1").values = {0.0};
  try {
    tc::dem_vs_standard_table(bad, sand(), "s60");
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("s60: column 'eps_v': not in the table"));
  }
}
