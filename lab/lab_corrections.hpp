#pragma once
/// \file The seed paper's recommendation made concrete: separate corrections of sigma_ax and
/// sigma_rad (hence of p as well as q), the membrane tension term as a function of the measured
/// volumetric / radial strain, and the geometric curvature term (Eq. 7 or its exact closed form);
/// "true" invariants beside "as measured", Delta q, Delta p, Delta phi, at peak and critical state.
///
/// Everything works on columns (one value per frame or reading), so the same calls serve a DEM
/// analysis table and a lab test. Mapping from a DEM analysis table (tx::Table) by column name:
///   eps_a, eps_v, eps_r [1]; sigma_ax_meas / sigma_rad_meas (as measured: platen forces / A and
///   the cell pressure) or q_meas, p_meas; sigma_ax_int / sigma_rad_int (from contacts, Eq. 3) or
///   q_int, p_int (corrections/analysis.hpp); the group (5) axial stress sigma_g5_ax is Eq. 7's
///   sigma_zz^app,lat and eq6_left_rad the membrane radial stress (Fig. 10). See
///   stress_path_from_table().
/// SI, compression positive; the effective stresses are used for phi (pass sigma - u).
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "core/table.hpp"
#include "lab/eq7_fit.hpp"

namespace tx::corrections {

/// Axial and radial stress along a test, with its strains (all columns the same length).
struct StressPath {
  std::vector<double> eps_a;      ///< [1]
  std::vector<double> eps_v;      ///< [1]
  std::vector<double> eps_r;      ///< [1]; empty = derived as radial_strain(eps_a, eps_v)
  std::vector<double> sigma_ax;   ///< [Pa]
  std::vector<double> sigma_rad;  ///< [Pa]
  std::size_t size() const { return eps_a.size(); }
};

/// q, p [Pa] and mobilised friction angle phi [rad] per row.
struct InvariantSeries {
  std::vector<double> q, p, phi;
};
/// Invariants of each row: q = sigma_ax - sigma_rad, p = (sigma_ax + 2 sigma_rad)/3,
/// phi = asin((s1 - s3)/(s1 + s3)).  \throws InputError when the lengths differ.
InvariantSeries invariants(std::span<const double> sigma_ax, std::span<const double> sigma_rad);

/// Which membrane tension model corrects the stresses.
enum class MembraneModel {
  none,          ///< no membrane tension term
  astm,          ///< ASTM D4767/D7181: Delta sigma_ax = 4 E t eps_a / D_c, sigma_rad untouched
  thin_shell,    ///< thin-shell membrane (literature.md 1.2(e)): both directions, from eps_a and eps_r
  hoop_tension,  ///< Henkel & Gilbert buckled membrane: hoop tension on sigma_rad only
  /// The paper's recommendation: sigma_rad term from the membrane radial stress fitted against
  /// eps_v on a DEM run (fit_membrane_radial_stress: a + b eps_v), transferred to this membrane
  /// by the thin-shell scaling (E t / D) / (E t / D)_run; axial term of the thin shell.
  dem_fit
};
/// Which geometric (curvature) term is added to the axial stress. Use it only where the
/// measured axial stress lacks it: DEM platen forces over A (it is missing), or a lab area
/// other than V/H; with A = V/H the lab value p + F_piston/A already contains it.
enum class CurvatureTerm {
  none,        ///< nothing added
  eq7,         ///< k p (-eps_r) (seed paper Eq. 7)
  closed_form  ///< p (1 - (1 - eps_r)^-2) (physics notes, fixed ends of area pi R0^2)
};

/// Options of correct_stress_path().
struct CorrectionOptions {
  MembraneModel membrane = MembraneModel::thin_shell;
  CurvatureTerm curvature = CurvatureTerm::none;
  double youngs_modulus = 0;        ///< E_m [Pa]
  double thickness = 0;             ///< t_m [m]
  double poisson_ratio = 0.5;       ///< nu_m (thin shell)
  double diameter_c = 0;            ///< D_c [m], after consolidation
  double unstretched_diameter = 0;  ///< D_m0 [m] (hoop tension); 0 = D_c
  bool current_diameter = false;    ///< use D = D_c (1 - eps_r) in the membrane terms instead of D_c
  double k = 1.8;                   ///< Eq. 7 constant (CurvatureTerm::eq7)
  double fit_intercept = 0;         ///< a [Pa] of the DEM fit (MembraneModel::dem_fit)
  double fit_slope_eps_v = 0;       ///< b [Pa] of the DEM fit
  double fit_reference_etd = 0;     ///< E_m t_m / D_c of the DEM run [Pa]; 0 = no scaling
};

/// A corrected stress path: the individual terms, the corrected stresses and the invariants.
struct CorrectedPath {
  std::vector<double> d_sigma_ax_membrane;   ///< [Pa], subtracted from sigma_ax
  std::vector<double> d_sigma_rad_membrane;  ///< [Pa], added to sigma_rad
  std::vector<double> d_sigma_ax_curvature;  ///< [Pa], added to sigma_ax
  std::vector<double> sigma_ax, sigma_rad;   ///< corrected ("true") [Pa]
  InvariantSeries measured, corrected;
  std::vector<double> delta_q, delta_p, delta_phi;  ///< corrected - measured [Pa, Pa, rad]
};

/// Corrects a measured path:
///   sigma_ax,true  = sigma_ax,meas - Delta sigma_ax,membrane + Delta sigma_ax,curvature
///   sigma_rad,true = sigma_rad,meas + Delta sigma_rad,membrane
/// \param cell_pressure p per row [Pa] (curvature term); may be empty when curvature = none.
/// \throws InputError for columns of different lengths or bad membrane parameters.
CorrectedPath correct_stress_path(const StressPath& measured, std::span<const double> cell_pressure,
                                  const CorrectionOptions& opt);

/// A point of a test curve.
struct StatePoint {
  std::size_t index = 0;                    ///< row (peak) or first row of the critical-state window
  double eps_a = 0, q = 0, p = 0, phi = 0;  ///< [1, Pa, Pa, rad]
};
/// How peak and critical state are picked.
struct StateOptions {
  /// Critical state = mean over the rows with eps_a >= max(eps_a) - cs_window (default: the
  /// last 5 % of axial strain).
  double cs_window = 0.05;
};
/// Peak (row of maximum phi; q and p at that row) and critical state (window means).
struct PeakAndCritical {
  StatePoint peak, critical;
};
/// \throws InputError when the columns differ in length or are empty.
PeakAndCritical peak_and_critical(std::span<const double> eps_a, const InvariantSeries& inv,
                                  const StateOptions& opt = {});

/// Measured vs corrected at peak and at critical state.
struct CorrectionSummary {
  PeakAndCritical measured, corrected;
  /// corrected - measured on the row of the measured peak (the corrected curve's own peak,
  /// possibly on another row, is in `corrected.peak`)
  double delta_q_peak = 0, delta_p_peak = 0, delta_phi_peak = 0;
  /// corrected - measured of the critical-state means (the same rows for both)
  double delta_q_cs = 0, delta_p_cs = 0, delta_phi_cs = 0;
};
CorrectionSummary summarise(std::span<const double> eps_a, const CorrectedPath& path, const StateOptions& opt = {});

/// The membrane radial stress against the strains measured in DEM (the paper's Fig. 10):
/// line fits sigma_rad,membrane = a + b eps_v and = a + b eps_r, their correlation coefficients,
/// and the thin-shell slope -(4 E t / 3 D) against eps_v for comparison.
struct MembraneStrainRelation {
  LineFit vs_eps_v, vs_eps_r;
  double thin_shell_slope_eps_v = 0;  ///< -(4 E_m t_m / 3 D) [Pa]; NaN when E_m, t_m or D is 0
};
/// \param sigma_rad_membrane radial stress carried by the membrane and O-rings [Pa]
///        (groups (4)+(6), or sigma_rad,applied - sigma_rad,transmitted by Eq. 6)
MembraneStrainRelation fit_membrane_radial_stress(std::span<const double> eps_a, std::span<const double> eps_v,
                                                  std::span<const double> eps_r,
                                                  std::span<const double> sigma_rad_membrane,
                                                  const StrainRange& range = {}, double youngs_modulus = 0,
                                                  double thickness = 0, double diameter = 0);

/// fit_membrane_radial_stress() on a DEM analysis table (corrections/analysis.hpp): columns
/// eps_a, eps_v, eps_r and the membrane radial stress eq6_left_rad (Eq. 6 left-hand side:
/// transmitted minus applied, compression positive). Rows with NaN are skipped.
/// \throws InputError("<what>: column '<name>': not in the table").
MembraneStrainRelation membrane_relation_from_table(const Table& table, const StrainRange& range = {},
                                                    double youngs_modulus = 0, double thickness = 0,
                                                    double diameter = 0, const std::string& what = "table");

/// Builds a StressPath from a DEM analysis table: eps_a, eps_v (eps_r if present) and
/// sigma_ax_<suffix>, sigma_rad_<suffix>, or, failing those, q_<suffix>, p_<suffix>
/// (suffix "meas" or "int", as in corrections/analysis.hpp). \throws InputError("<what>: column '<name>': not in the table").
StressPath stress_path_from_table(const Table& table, const std::string& suffix, const std::string& what = "table");

}  // namespace tx::corrections
