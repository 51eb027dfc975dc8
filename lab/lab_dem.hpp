#pragma once
/// \file A lab test against DEM runs, as a lab engineer looks at them: the DEM axial stress
/// "as a lab would measure it", the consistency of the two tests (cell pressure, sample size
/// and slenderness, drainage, strain range, membrane), the peak and critical state of a curve
/// within the strain range two tests share, and the calibration of a scene key against a lab
/// test (objective, bracketing + golden-section search, the value's scatter between samples).
/// SI, compression positive; angles in rad.
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "core/run.hpp"
#include "core/table.hpp"
#include "lab/compare.hpp"
#include "lab/lab_corrections.hpp"

namespace tx::corrections {

struct LabTest;  // lab_data.hpp

// ------------------------------------------------------------------ DEM as a lab measures it

/// The DEM stress path as a lab would measure it: sigma_ax = p + F_dev / A with A = V/H, where
/// the piston load F_dev is the load on the caps (grains, group 1 at the contact points, and
/// the membrane attached to them, group 4) less the cell pressure on the cap. That is the
/// platen stress plus the geometric term p (1 - H A_end / V) (physics notes), i.e. the Eq. 5
/// boundary stress of grains + membrane: sigma_g1_ax + sigma_g4_ax + sigma_g5_ax (columns of
/// corrections/analysis.hpp); sigma_rad = sigma_rad_meas (the cell pressure). A run without a
/// membrane has neither (4) nor (5): the platen stress alone. Without group (1) by contact
/// points, sigma_ax_meas stands in for it. Every substitution is appended to `notes`.
/// \throws InputError("<what>: column '<name>': not in the table") without eps_a, eps_v, a
/// platen stress or sigma_rad_meas.
StressPath lab_like_stress_path(const Table& table, std::vector<std::string>* notes = nullptr,
                                const std::string& what = "table");

// ------------------------------------------------------------------ consistency of two tests

/// What the consistency checks need to know of one test.
struct TestDescription {
  std::string name;                                                 ///< "lab CD_100kPa", "DEM faceted"
  double cell_pressure = std::numeric_limits<double>::quiet_NaN();  ///< effective sigma_3 at the start of shear [Pa]
  double height = std::numeric_limits<double>::quiet_NaN();         ///< at the start of shear [m]
  double diameter = std::numeric_limits<double>::quiet_NaN();       ///< [m]
  bool drained = true;                                              ///< the sample's volume can change
  std::string drainage_evidence;  ///< why drained / undrained, e.g. "eps_v = 0 on every reading"
  double eps_a_max = std::numeric_limits<double>::quiet_NaN();   ///< end of the strain range [1]
  bool has_membrane = true;                                      ///< false: rigid or periodic lateral boundary (DEM)
  std::string lateral_boundary;                                  ///< the run's, e.g. "rigid_servo_cylinder"
  double membrane_e = std::numeric_limits<double>::quiet_NaN();  ///< E_m [Pa]; NaN = not known
  double membrane_t = std::numeric_limits<double>::quiet_NaN();  ///< t_m [m]; NaN = not known
};
/// A lab test: sigma_3c, H_c, D_c and the strain range of `t`; undrained when eps_v is zero on
/// every reading (no volume measured) or stays below 1e-4 with the pore pressure recorded.
/// \param membrane_e, membrane_t the lab membrane (NaN = not given)
TestDescription describe_lab(const LabTest& t, double membrane_e, double membrane_t);
/// A DEM run: meta's confining pressure, H0, D0 and membrane; the strain range of `curves`.
TestDescription describe_run(const std::string& name, const RunMeta& meta, const TestCurves& curves);

/// When two tests differ enough to warn.
struct ConsistencyTolerances {
  double cell_pressure = 0.05;  ///< relative difference of sigma_3c
  double size = 1.5;            ///< ratio of the diameters
  double slenderness = 0.1;     ///< relative difference of H/D
  double strain_range = 0.1;    ///< relative difference of the strain ranges' ends
  double membrane = 0.25;       ///< relative difference of E_m t_m / D (the membrane's share of the stress)
};
/// One warning: the check ("cell pressure", "sample size", "slenderness", "drainage", "strain
/// range", "membrane") and a one-line message naming both values and what it means for the
/// comparison.
struct ConsistencyWarning {
  std::string check, message;
};
std::vector<ConsistencyWarning> check_consistency(const TestDescription& lab, const TestDescription& dem,
                                                  const ConsistencyTolerances& tol = {});
/// True if the cell pressures differ beyond the tolerance (then q is compared normalised).
bool cell_pressures_differ(double a, double b, const ConsistencyTolerances& tol = {});

// ------------------------------------------------------------------ states in a common range

/// Peak, critical state and end-of-test dilatancy of a curve cut at eps_a <= eps_max.
struct CurveStates {
  PeakAndCritical states;  ///< peak = largest phi; critical state = means over the last window
  double eps_v_slope = std::numeric_limits<double>::quiet_NaN();  ///< d eps_v / d eps_a over the window (dilation < 0)
  double phi_cs_spread = std::numeric_limits<double>::quiet_NaN();  ///< std of phi over the window [rad]
  std::size_t cs_rows = 0;                                          ///< rows in the window
  double cs_from = std::numeric_limits<double>::quiet_NaN(),
         cs_to = std::numeric_limits<double>::quiet_NaN();  ///< the window's eps_a
};
/// The rows of a curve at eps_a <= eps_max (the strain range two tests share).
TestCurves cut_curves(const TestCurves& c, double eps_max);
/// \throws InputError when no row lies at or below eps_max.
CurveStates states_up_to(const TestCurves& c, double eps_max, const StateOptions& opt = {});

// ------------------------------------------------------------------ calibration

/// What the calibration matches, and how the terms are weighted (all in degrees).
struct ObjectiveOptions {
  bool peak = true, critical = true;  ///< match phi at peak and at critical state
  bool dilatancy = false;             ///< also match the eps_v slope of the critical-state window
  double dilatancy_weight_deg = 10;   ///< degrees per unit of eps_v slope difference
};
/// Root mean square of the matched differences, in degrees: (phi_peak, phi_cs in deg,
/// weight x slope). \throws InputError when no term is selected.
double calibration_objective(const CurveStates& dem, const CurveStates& lab, const ObjectiveOptions& opt = {});

/// Minimisation of an expensive, noisy objective of one variable on [lo, hi] with few
/// evaluations: a uniform grid of `grid` points (one batch, run in parallel) brackets the
/// minimum by its best point and neighbours; then golden-section steps (one point each: the
/// golden point of the larger side of the best point) narrow the bracket until it is narrower
/// than `tol`, or `max_evaluations` points were used. A best point at an end of the range
/// is narrowed towards that end.
class BracketSearch {
 public:
  /// \throws InputError for lo >= hi, grid < 3 or tol <= 0.
  BracketSearch(double lo, double hi, int grid, double tol, int max_evaluations = 40);
  /// The points to evaluate next: the grid, then one point per step; empty when done.
  std::vector<double> next() const;
  /// The objective at the points of next(), in the same order.
  void tell(std::span<const double> f);
  /// Ends the search (e.g. the caller found the target out of reach at a bound).
  void stop() { stopped_ = true; }
  bool done() const { return next().empty(); }
  double best_x() const { return best_x_; }
  double best_f() const { return best_f_; }
  double bracket_lo() const { return a_; }
  double bracket_hi() const { return b_; }
  bool best_at_bound() const { return best_x_ == lo_ || best_x_ == hi_; }
  double lo() const { return lo_; }
  double hi() const { return hi_; }
  std::size_t evaluations() const { return xs_.size(); }

 private:
  double lo_, hi_, tol_;
  int grid_, max_;
  bool stopped_ = false;
  std::vector<double> xs_, fs_;
  double a_, b_, best_x_ = std::numeric_limits<double>::quiet_NaN(), best_f_ = std::numeric_limits<double>::infinity();
};

/// The states of one calibration point: one entry per seed.
struct CalibrationPoint {
  double x = 0;
  std::vector<CurveStates> seeds;
};
/// The calibrated value from a local linear model of phi_peak(x), phi_cs(x) (and the slope)
/// through the points given (those around the best point): x* minimises the objective of the
/// model, and its sample scatter is the pooled seed scatter of each matched quantity carried
/// through the model, sqrt(sum w^4 b_k^2 s_k^2) / sum w^2 b_k^2 (b_k the model's slope, s_k the
/// scatter of one sample): how far the value moves from one sample of the scene to another.
struct CalibrationFit {
  double x = std::numeric_limits<double>::quiet_NaN();                 ///< clamped to [lo, hi]
  double x_unclamped = std::numeric_limits<double>::quiet_NaN();       ///< where the model meets the lab
  double x_scatter = std::numeric_limits<double>::quiet_NaN();         ///< one sample's scatter of the value
  double x_stderr = std::numeric_limits<double>::quiet_NaN();          ///< of the mean over the seeds used
  double phi_peak_scatter = std::numeric_limits<double>::quiet_NaN();  ///< pooled std over seeds [rad]
  double phi_cs_scatter = std::numeric_limits<double>::quiet_NaN();
  double slope_scatter = std::numeric_limits<double>::quiet_NaN();
  double dphi_peak_dx = std::numeric_limits<double>::quiet_NaN();  ///< model slopes [rad per unit x]
  double dphi_cs_dx = std::numeric_limits<double>::quiet_NaN();
  double phi_peak_at_x = std::numeric_limits<double>::quiet_NaN();  ///< model at x [rad]
  double phi_cs_at_x = std::numeric_limits<double>::quiet_NaN();
  bool clamped = false;  ///< the model meets the lab outside [lo, hi]
};
/// \throws InputError with fewer than 2 distinct x or when the matched quantities do not
/// change with x (the model has no slope).
CalibrationFit fit_calibration(std::span<const CalibrationPoint> points, const CurveStates& lab,
                               const ObjectiveOptions& opt, double lo, double hi);

}  // namespace tx::corrections
