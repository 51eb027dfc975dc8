#include "lab/eq7_fit.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/error.hpp"

namespace tc = tx::corrections;
using ::testing::HasSubstr;

TEST(LineFit, ThroughOriginHandExample) {
  // x = (1, 2), y = (1, 3): k = (1 + 6)/(1 + 4) = 1.4; residuals -0.4, 0.2, SSR = 0.2,
  // s^2 = 0.2/(2-1), se = sqrt(0.2/5) = 0.2; centred R^2 = 1 - 0.2/2 = 0.9.
  const std::vector<double> x{1, 2}, y{1, 3};
  const tc::LineFit f = tc::fit_through_origin(x, y);
  EXPECT_NEAR(f.slope, 1.4, 1e-12);
  EXPECT_NEAR(f.slope_stderr, 0.2, 1e-12);
  EXPECT_NEAR(f.r2, 0.9, 1e-12);
  EXPECT_NEAR(f.rmse, std::sqrt(0.1), 1e-12);
  EXPECT_EQ(f.n, 2u);
}

TEST(LineFit, WithInterceptHandExample) {
  // x = (1,2,3), y = (1,3,2): Sxy = 1, Sxx = 2, Syy = 2 -> slope 0.5, intercept 1, r = 0.5;
  // residuals (-0.5, 1, -0.5), SSR = 1.5, s^2 = 1.5/1, se(slope) = sqrt(1.5/2) = 0.866025; R^2 = 0.25.
  const std::vector<double> x{1, 2, 3}, y{1, 3, 2};
  const tc::LineFit f = tc::fit_line(x, y);
  EXPECT_NEAR(f.slope, 0.5, 1e-12);
  EXPECT_NEAR(f.intercept, 1.0, 1e-12);
  EXPECT_NEAR(f.pearson_r, 0.5, 1e-12);
  EXPECT_NEAR(f.slope_stderr, 0.8660254, 1e-7);
  EXPECT_NEAR(f.r2, 0.25, 1e-12);
}

TEST(LineFit, SkipsNaNAndRejectsTooFewPoints) {
  const std::vector<double> x{1, NAN, 2}, y{1, 5, 3};
  EXPECT_NEAR(tc::fit_through_origin(x, y).slope, 1.4, 1e-12);
  const std::vector<double> one{1};
  try {
    tc::fit_through_origin(one, one, "k fit");
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("k fit: needs at least 2 finite points, got 1"));
  }
}

namespace {
// A run whose sigma_zz^app,lat is exactly k p (-eps_r) for eps_r = 0, -0.01, ..., -0.10.
tc::Eq7Data synthetic_run(const std::string& name, double k, double p) {
  tc::Eq7Data r;
  r.name = name;
  for (int i = 0; i <= 10; ++i) {
    const double eps_r = -0.01 * i;
    r.eps_a.push_back(0.03 * i);
    r.eps_r.push_back(eps_r);
    r.p.push_back(p);
    r.sigma_zz_app_lat.push_back(k * p * (-eps_r));
    r.sigma_zz_total.push_back(10 * p);
  }
  return r;
}
}  // namespace

TEST(Eq7Fit, RecoversExactK) {
  const tc::Eq7Fit f = tc::fit_eq7(synthetic_run("s60", 1.8, 60e3));
  EXPECT_NEAR(f.k, 1.8, 1e-12);
  EXPECT_NEAR(f.k_stderr, 0.0, 1e-12);
  EXPECT_NEAR(f.r2, 1.0, 1e-12);
  EXPECT_EQ(f.n, 11u);
  EXPECT_NEAR(f.fit.max_abs, 0.0, 1e-8);
  EXPECT_NEAR(f.paper.max_abs, 0.0, 1e-8);
}

TEST(Eq7Fit, HandExampleWithRelativeErrors) {
  // x = p (-eps_r) = (1, 2) with p = 1; y = (1, 3): k = 1.4, se 0.2 (as LineFit above).
  // Largest residual 0.4 at eps_a = 0.01: 0.4/max|y| = 0.4/3 = 0.13333; 0.4/|total| = 0.4/10 = 0.04.
  tc::Eq7Data r;
  r.name = "hand";
  r.eps_a = {0.01, 0.02, 0.5};
  r.eps_r = {-1, -2, -3};
  r.p = {1, 1, 1};
  r.sigma_zz_app_lat = {1, 3, 1000};  // the third frame is outside the range
  r.sigma_zz_total = {10, 10, 10};
  const tc::Eq7Fit f = tc::fit_eq7(r, tc::StrainRange{0.0, 0.1});
  EXPECT_EQ(f.n, 2u);
  EXPECT_NEAR(f.k, 1.4, 1e-12);
  EXPECT_NEAR(f.k_stderr, 0.2, 1e-12);
  EXPECT_NEAR(f.fit.max_abs, 0.4, 1e-12);
  EXPECT_NEAR(f.fit.eps_a_at_max, 0.01, 1e-15);
  EXPECT_NEAR(f.fit.max_rel_app, 0.4 / 3, 1e-12);
  EXPECT_NEAR(f.fit.max_rel_total, 0.04, 1e-12);
  // Closed form at eps_r = -1, -2: 1 - 1/4 = 0.75 and 1 - 1/9 = 0.888889; residuals 0.25, 2.111111.
  EXPECT_NEAR(f.closed_form.max_abs, 2.1111111, 1e-7);
}

TEST(Eq7Fit, ClosedFormGivesKNearThePapers) {
  // Frames that follow the exact closed form p (1 - (1-eps_r)^-2) for eps_r in [-0.10, 0]:
  // least-squares k = sum x y / sum x^2 = 1.78802 (computed by hand/python), close to the paper's 1.8.
  tc::Eq7Data r = synthetic_run("cf", 1.8, 300e3);
  for (std::size_t i = 0; i < r.eps_r.size(); ++i)
    r.sigma_zz_app_lat[i] = tc::closed_form_sigma_zz_eps_r(r.p[i], r.eps_r[i]);
  const tc::Eq7Fit f = tc::fit_eq7(r);
  EXPECT_NEAR(f.k, 1.788016, 1e-6);
  EXPECT_NEAR(f.k_closed_form, 1.788016, 1e-6);
  EXPECT_NEAR(f.closed_form.max_abs, 0.0, 1e-8);
  EXPECT_GT(f.k_stderr, 0.0);
  EXPECT_LT(f.k_stderr, 0.02);
}

TEST(Eq7Fit, PooledOverRuns) {
  // Same x in both runs (same eps_r, same p): pooled k = (1.7 Sxx + 1.9 Sxx)/(2 Sxx) = 1.8.
  const std::vector<tc::Eq7Data> runs{synthetic_run("a", 1.7, 60e3), synthetic_run("b", 1.9, 60e3)};
  const tc::Eq7Fit f = tc::fit_eq7_pooled(runs);
  EXPECT_EQ(f.n, 22u);
  EXPECT_NEAR(f.k, 1.8, 1e-12);
  EXPECT_GT(f.k_stderr, 0.0);
  // Different pressures: the run at 300 kPa dominates the pooled sum (x scales with p).
  const std::vector<tc::Eq7Data> mixed{synthetic_run("a", 1.7, 60e3), synthetic_run("b", 1.9, 300e3)};
  // k = (1.7 * 60^2 + 1.9 * 300^2)/(60^2 + 300^2) = (6120 + 171000)/93600 = 1.892308
  EXPECT_NEAR(tc::fit_eq7_pooled(mixed).k, 1.892308, 1e-6);
}

TEST(Eq7Fit, GeometryColumnsUseExactClosedForm) {
  tc::Eq7Data r = synthetic_run("geo", 1.8, 60e3);
  const double h = 0.076, a = 1e-3;
  for (double eps_r : r.eps_r) {
    const double rr = 1 - eps_r;  // R/R0
    r.height.push_back(h);
    r.end_area.push_back(a);
    r.volume.push_back(a * rr * rr * h);
  }
  const tc::Eq7Frames fr = tc::eq7_frames(r, 1.8, {});
  ASSERT_EQ(fr.closed_form.size(), 11u);
  // eps_r = -0.05 (row 5): 60e3 (1 - 1/1.05^2) = 5578.231 Pa, residual of Eq. 7 = 5400 - 5578.231.
  EXPECT_NEAR(fr.closed_form[5], 5578.231, 1e-3);
  EXPECT_NEAR(fr.residual_closed_form[5], 5400 - 5578.231, 1e-3);
  EXPECT_NEAR(fr.residual_fit[5], 0.0, 1e-9);
  // A frame without membrane geometry (NaN volume) has no closed form; the fit still uses it.
  r.volume[3] = NAN;
  const tc::Eq7Fit f = tc::fit_eq7(r);
  EXPECT_EQ(f.n, 11u);
  EXPECT_NEAR(f.k, 1.8, 1e-12);
  EXPECT_TRUE(std::isfinite(f.closed_form.rms));
  EXPECT_TRUE(std::isnan(tc::eq7_frames(r, 1.8, {}).closed_form[3]));
}

TEST(Eq7Fit, RejectsColumnOfWrongLength) {
  tc::Eq7Data r = synthetic_run("s300", 1.8, 300e3);
  r.p.pop_back();
  try {
    tc::fit_eq7(r);
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("s300: column 'p': 10 values, expected 11"));
  }
  tc::Eq7Data g = synthetic_run("g", 1.8, 300e3);
  g.height.assign(11, 0.076);
  EXPECT_THROW(tc::fit_eq7(g), tx::InputError);  // height without end_area and volume
}
