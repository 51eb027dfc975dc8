#include "lab/lab_dem.hpp"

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

namespace {

constexpr double kDeg = std::numbers::pi / 180;

tc::LabTest cd100() {
  tc::LabCsvMapping m;
  m.has_header = false;
  m.axial = {"", 1, "mm"};
  m.load = {"", 2, "kN"};
  m.volume = tc::ColumnRef{"", 3, "cm3"};
  m.volume_sign = tc::VolumeSign::expansion_positive;
  m.cell_pressure_value = 100e3;
  m.height = 0.2;
  m.diameter = 0.1;
  return tc::read_lab_csv(fs::path(TX_SOURCE_DIR) / "sample_data/lab/CD_100kPa.csv", m);
}

const tc::ConsistencyWarning* find(const std::vector<tc::ConsistencyWarning>& w, const std::string& check) {
  for (const auto& x : w)
    if (x.check == check) return &x;
  return nullptr;
}

}  // namespace

TEST(LabDem, LabLikeStressIsPlatensPlusMembranePlusGeometricTerm) {
  tx::Table t;
  t.add("eps_a", "1").values = {0, 0.05};
  t.add("eps_v", "1").values = {0, -0.01};
  t.add("sigma_rad_meas", "Pa").values = {60e3, 60e3};
  t.add("sigma_g1_ax", "Pa").values = {60e3, 150e3};
  t.add("sigma_g4_ax", "Pa").values = {0, 4e3};
  // geometric term p (1 - H A_end / V): 0 for the right cylinder, 5578 Pa at eps_r = -5 %
  t.add("sigma_g5_ax", "Pa").values = {0, 5578.231};
  std::vector<std::string> notes;
  const tc::StressPath sp = tc::lab_like_stress_path(t, &notes, "run");
  EXPECT_NEAR(sp.sigma_ax[1], 150e3 + 4e3 + 5578.231, 1e-9);
  EXPECT_EQ(sp.sigma_rad[1], 60e3);
  EXPECT_TRUE(notes.empty());
  // A rigid-wall run: no groups 4 and 5, the platen stress alone, and a note saying so.
  tx::Table r;
  r.add("eps_a", "1").values = {0, 0.05};
  r.add("eps_v", "1").values = {0, -0.01};
  r.add("sigma_rad_meas", "Pa").values = {60e3, 60e3};
  r.add("sigma_ax_meas", "Pa").values = {61e3, 140e3};
  const tc::StressPath rp = tc::lab_like_stress_path(r, &notes, "rigid");
  EXPECT_EQ(rp.sigma_ax[1], 140e3);
  ASSERT_EQ(notes.size(), 2u);
  EXPECT_THAT(notes[0], HasSubstr("group 1"));
  EXPECT_THAT(notes[1], HasSubstr("groups 4 and 5"));
  tx::Table none;
  none.add("eps_a", "1").values = {0};
  EXPECT_THROW(tc::lab_like_stress_path(none, nullptr, "x"), tx::InputError);
}

TEST(LabDem, ConsistencyWarningsNameBothValues) {
  const tc::LabTest lab = cd100();
  const tc::TestDescription l = tc::describe_lab(lab, 1.4e6, 0.3e-3);
  EXPECT_TRUE(l.drained);
  EXPECT_NEAR(l.cell_pressure, 100e3, 1e-9);
  EXPECT_NEAR(l.eps_a_max, 0.15, 1e-12);  // 30 mm of 200 mm
  tx::RunMeta meta;
  meta.confining_pressure = 60e3;
  meta.initial_height = 32.6e-3;
  meta.initial_diameter = 16.3e-3;
  meta.membrane = tx::MembraneParams{"faceted", 1.4e6, 0.3, 0.3e-3};
  tc::TestCurves c;
  c.eps_a = {0, 0.05, 0.10};
  c.eps_v = {0, 0.004, -0.01};
  const tc::TestDescription d = tc::describe_run("faceted", meta, c);
  const auto w = tc::check_consistency(l, d);
  const auto* cell = find(w, "cell pressure");
  ASSERT_NE(cell, nullptr);
  EXPECT_THAT(cell->message, HasSubstr("100 kPa vs 60 kPa"));
  EXPECT_THAT(cell->message, HasSubstr("normalised"));
  const auto* size = find(w, "sample size");
  ASSERT_NE(size, nullptr);
  EXPECT_THAT(size->message, HasSubstr("100 mm x 200 mm vs 16.3 mm x 32.6 mm"));
  EXPECT_THAT(size->message, HasSubstr("6.13x"));
  EXPECT_EQ(find(w, "slenderness"), nullptr);  // both H/D = 2
  EXPECT_EQ(find(w, "drainage"), nullptr);     // both drained
  const auto* range = find(w, "strain range");
  ASSERT_NE(range, nullptr);
  EXPECT_THAT(range->message, HasSubstr("15 % vs 10 %"));
  // Same membrane, but E t / D 4.2 kPa against 25.77 kPa: 6.13x.
  const auto* mem = find(w, "membrane");
  ASSERT_NE(mem, nullptr);
  EXPECT_THAT(mem->message, HasSubstr("E_m t_m / D 4.2 kPa vs"));
  EXPECT_THAT(mem->message, HasSubstr("25.77 kPa"));

  // The same test described twice: nothing to warn about.
  tc::TestDescription same = l;
  same.name = "DEM copy";
  EXPECT_TRUE(tc::check_consistency(l, same).empty());
  // Undrained lab (no volume column) against a drained run; slender lab sample.
  tc::LabTest cu = lab;
  std::fill(cu.eps_v.begin(), cu.eps_v.end(), 0.0);
  cu.height_c = 0.3;
  const auto wu = tc::check_consistency(tc::describe_lab(cu, NAN, NAN), d);
  ASSERT_NE(find(wu, "drainage"), nullptr);
  EXPECT_THAT(find(wu, "drainage")->message, HasSubstr("undrained (eps_v = 0 on every reading"));
  ASSERT_NE(find(wu, "slenderness"), nullptr);
  EXPECT_THAT(find(wu, "slenderness")->message, HasSubstr("H/D 3 vs 2"));
  EXPECT_THAT(find(wu, "membrane")->message, HasSubstr("lab membrane not given"));
}

TEST(LabDem, StatesUpToACommonStrain) {
  // phi rises to 30 deg at 4 %, falls to 26 deg at 8 % and stays; eps_v = 0.01 - 0.2 (eps_a - 0.05)
  // beyond 5 % (slope -0.2). Cut at 10 %: the row at 12 % (phi 40 deg) must not count.
  tc::TestCurves c;
  c.name = "synthetic";
  for (int k = 0; k <= 12; ++k) {
    const double e = k / 100.0;
    double phi = k <= 4 ? 30.0 * k / 4 : (k <= 8 ? 30 - (k - 4) : 26);
    if (k == 12) phi = 40;
    c.eps_a.push_back(e);
    c.phi.push_back(phi * kDeg);
    c.q.push_back(phi);
    c.p.push_back(1);
    c.eps_v.push_back(e <= 0.05 ? 0.01 : 0.01 - 0.2 * (e - 0.05));
  }
  const tc::CurveStates s = tc::states_up_to(c, 0.10);
  EXPECT_NEAR(s.states.peak.phi, 30 * kDeg, 1e-12);
  EXPECT_NEAR(s.states.peak.eps_a, 0.04, 1e-12);
  // window [5 %, 10 %]: phi 29, 28, 27, 26, 26, 26 deg -> mean 27 deg; 6 rows
  EXPECT_EQ(s.cs_rows, 6u);
  EXPECT_NEAR(s.states.critical.phi, 27 * kDeg, 1e-12);
  EXPECT_NEAR(s.eps_v_slope, -0.2, 1e-12);
  EXPECT_NEAR(s.phi_cs_spread, std::sqrt(1.6) * kDeg, 1e-12);  // sample std of 29..26,26,26
  EXPECT_THROW(tc::states_up_to(c, -0.01), tx::InputError);
}

TEST(LabDem, ObjectiveIsTheRmsOfTheMatchedDifferencesInDegrees) {
  tc::CurveStates lab, dem;
  lab.states.peak.phi = 32 * kDeg;
  lab.states.critical.phi = 30 * kDeg;
  lab.eps_v_slope = -0.3;
  dem.states.peak.phi = 29 * kDeg;
  dem.states.critical.phi = 26 * kDeg;
  dem.eps_v_slope = -0.1;
  EXPECT_NEAR(tc::calibration_objective(dem, lab), std::sqrt((9.0 + 16.0) / 2), 1e-12);
  tc::ObjectiveOptions o;
  o.dilatancy = true;  // 0.2 x 10 deg = 2 deg
  EXPECT_NEAR(tc::calibration_objective(dem, lab, o), std::sqrt((9.0 + 16.0 + 4.0) / 3), 1e-12);
  o = {};
  o.peak = o.critical = false;
  EXPECT_THROW(tc::calibration_objective(dem, lab, o), tx::InputError);
}

TEST(LabDem, BracketSearchFindsAnInteriorMinimumAtTheGoldenRate) {
  tc::BracketSearch s(0.1, 0.6, 4, 1e-3);
  const auto grid = s.next();
  ASSERT_EQ(grid.size(), 4u);
  EXPECT_NEAR(grid[1], 0.1 + 0.5 / 3, 1e-15);
  auto f = [](double x) { return (x - 0.37) * (x - 0.37); };
  std::size_t steps = 0;
  while (!s.done()) {
    std::vector<double> v;
    for (double x : s.next()) v.push_back(f(x));
    s.tell(v);
    ++steps;
  }
  EXPECT_NEAR(s.best_x(), 0.37, 1e-3);
  EXPECT_LT(s.bracket_hi() - s.bracket_lo(), 1e-3);
  EXPECT_LE(s.bracket_lo(), 0.37);
  EXPECT_GE(s.bracket_hi(), 0.37);
  // Grid bracket 1/3 wide; the golden section shrinks it by 0.618 per point after the first
  // two: log(3e-3) / log(0.618) = 12.1, so at most 15 points after the grid.
  EXPECT_LE(s.evaluations(), 4u + 15u);
  EXPECT_FALSE(s.best_at_bound());
}

TEST(LabDem, BracketSearchNarrowsTowardsABound) {
  tc::BracketSearch s(0.1, 0.6, 4, 0.01);
  while (!s.done()) {
    std::vector<double> v;
    for (double x : s.next()) v.push_back(-x);  // best at the upper end
    s.tell(v);
  }
  EXPECT_EQ(s.best_x(), 0.6);
  EXPECT_TRUE(s.best_at_bound());
  EXPECT_GT(s.bracket_lo(), 0.59);
  tc::BracketSearch t(0.1, 0.6, 4, 0.01);
  t.tell(std::vector<double>{3, 2, 1, 0});
  t.stop();
  EXPECT_TRUE(t.done());
  EXPECT_THROW(tc::BracketSearch(0.6, 0.1, 4, 0.01), tx::InputError);
  EXPECT_THROW(tc::BracketSearch(0.1, 0.6, 2, 0.01), tx::InputError);
}

TEST(LabDem, CalibrationFitCarriesTheSeedScatterThroughTheModel) {
  // phi_peak = 20 + 20 x deg, phi_cs = 18 + 10 x deg; two seeds at +-0.5 deg (peak) and
  // +-0.25 deg (cs) around the model, at x = 0.2, 0.3, 0.4.
  std::vector<tc::CalibrationPoint> pts;
  for (double x : {0.2, 0.3, 0.4}) {
    tc::CalibrationPoint p;
    p.x = x;
    for (double sgn : {1.0, -1.0}) {
      tc::CurveStates s;
      s.states.peak.phi = (20 + 20 * x + 0.5 * sgn) * kDeg;
      s.states.critical.phi = (18 + 10 * x + 0.25 * sgn) * kDeg;
      p.seeds.push_back(s);
    }
    pts.push_back(p);
  }
  tc::CurveStates lab;
  lab.states.peak.phi = 26 * kDeg;        // model: x = 0.3
  lab.states.critical.phi = 21.5 * kDeg;  // model: x = 0.35
  tc::ObjectiveOptions peak_only;
  peak_only.critical = false;
  const tc::CalibrationFit a = tc::fit_calibration(pts, lab, peak_only, 0.1, 0.6);
  EXPECT_NEAR(a.x, 0.3, 1e-12);
  // one sample's scatter: pooled std sqrt(2 * 0.25 / 1) = 0.7071 deg over 20 deg per unit
  EXPECT_NEAR(a.phi_peak_scatter, std::sqrt(0.5) * kDeg, 1e-12);
  EXPECT_NEAR(a.x_scatter, std::sqrt(0.5) / 20, 1e-12);
  EXPECT_NEAR(a.x_stderr, std::sqrt(0.5) / 20 / std::sqrt(2.0), 1e-12);
  // Both: x* = (20 (26 - 20) + 10 (21.5 - 18)) / (400 + 100) = 155 / 500 = 0.31;
  // scatter sqrt(400 * 0.5 + 100 * 0.125) / 500 = sqrt(212.5) / 500.
  const tc::CalibrationFit b = tc::fit_calibration(pts, lab, {}, 0.1, 0.6);
  EXPECT_NEAR(b.x, 0.31, 1e-12);
  EXPECT_NEAR(b.x_scatter, std::sqrt(212.5) / 500, 1e-12);
  EXPECT_NEAR(b.phi_cs_at_x, (18 + 10 * 0.31) * kDeg, 1e-12);
  EXPECT_FALSE(b.clamped);
  // Out of reach: a lab at 40 deg is met at x = 1 by the model, clamped to 0.6.
  lab.states.peak.phi = 40 * kDeg;
  const tc::CalibrationFit c = tc::fit_calibration(pts, lab, peak_only, 0.1, 0.6);
  EXPECT_TRUE(c.clamped);
  EXPECT_EQ(c.x, 0.6);
  EXPECT_NEAR(c.x_unclamped, 1.0, 1e-12);
  std::vector<tc::CalibrationPoint> one{pts[0]};
  EXPECT_THROW(tc::fit_calibration(one, lab, {}, 0.1, 0.6), tx::InputError);
}
