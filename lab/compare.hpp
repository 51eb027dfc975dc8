#pragma once
/// \file Comparison of test curves (lab vs DEM, or corrected vs measured) on q(eps_a),
/// eps_v(eps_a) and phi(eps_a): the other curve is interpolated linearly on the reference's
/// eps_a within the overlap of the two strain ranges; RMSE, largest difference, and the peak and
/// critical-state values of each curve.
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "core/table.hpp"
#include "lab/lab_corrections.hpp"

namespace tx::corrections {

struct LabTest;  // lab_data.hpp

/// Linear interpolation of y(x) at xq; x must be non-decreasing. Outside [x.front(), x.back()]
/// it returns NaN (no extrapolation). \throws InputError when x is not non-decreasing.
double interpolate(std::span<const double> x, std::span<const double> y, double xq);

/// Difference of two curves, b - a, at a's abscissae inside the common range.
struct CurveDiff {
  std::size_t n = 0;            ///< points compared
  double x_min = 0, x_max = 0;  ///< common range used
  double rmse = 0;              ///< sqrt(mean (b - a)^2)
  double max_abs = 0;           ///< max |b - a|
  double x_at_max = 0;          ///< abscissa of max_abs
  double mean = 0;              ///< mean (b - a) (bias)
};
/// \throws InputError when the curves do not overlap (no point of a inside b's range).
CurveDiff compare_curves(std::span<const double> xa, std::span<const double> ya, std::span<const double> xb,
                         std::span<const double> yb, const std::string& what = "curves");

/// The curves of one test (SI; phi in rad).
struct TestCurves {
  std::string name;
  std::vector<double> eps_a, q, p, eps_v, phi;
  /// Effective radial stress at the start of shear [Pa], the scale of q / sigma_3c
  /// (curves_from_path: sigma_rad of the first row).
  double sigma_3c = std::numeric_limits<double>::quiet_NaN();
};
/// From a lab test: q, p and phi from stress_path(t) (effective stresses when u is recorded).
TestCurves curves_from_lab(const LabTest& t);
/// From a stress path (e.g. a DEM analysis table, or a corrected path).
TestCurves curves_from_path(const std::string& name, const StressPath& path);

/// Comparison of one test against a reference.
struct TestComparison {
  std::string reference, other;
  CurveDiff q, eps_v, phi;
  CurveDiff q_over_p;  ///< q / p
  CurveDiff qn;        ///< q / sigma_3c of each curve (n = 0 when a sigma_3c is unknown)
  PeakAndCritical reference_states, other_states;
};
/// Rows of `other` outside the reference's strain range are ignored. The reference's and the
/// other's eps_a must be non-decreasing (sort or trim a series before).
TestComparison compare_tests(const TestCurves& reference, const TestCurves& other, const StateOptions& opt = {});

/// One row per comparison, units in the column names' units (Pa, rad as degrees "deg").
Table comparison_table(std::span<const TestComparison> rows);

}  // namespace tx::corrections
