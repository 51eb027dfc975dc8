#pragma once
/// \file Correction tables a user can apply to lab tests: for a membrane (E_m, t_m, nu_m), a
/// sample (D_c, H_c), cell pressures and a strain path (measured eps_a, eps_v, or a DEM run),
/// every correction of formulas.hpp and eq7_fit.hpp at chosen strain steps; CSV via tx::Table
/// and a Markdown writer.
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "core/table.hpp"

namespace tx::corrections {

/// Inputs of correction_table().
struct CorrectionTableSpec {
  double youngs_modulus = 0;           ///< E_m [Pa] > 0
  double thickness = 0;                ///< t_m [m] > 0
  double poisson_ratio = 0.5;          ///< nu_m (thin shell), in [0, 0.5]
  double diameter = 0;                 ///< D_c [m] > 0
  double height = 0;                   ///< H_c [m] > 0
  std::vector<double> cell_pressures;  ///< [Pa], one block of rows per pressure (>= 1 value)
  /// eps_a values to tabulate; eps_v is interpolated linearly on the path. Empty = every row.
  std::vector<double> eps_a_steps;
  double k = 1.8;                        ///< Eq. 7 constant
  double filter_load_per_perimeter = 0;  ///< K_fp [N/m]; 0 = no filter-paper columns
  double filter_covered_perimeter = 0;   ///< P_fp [m]
};

/// One row per (cell pressure, strain step). Columns (SI; "Pa" unless noted):
///   cell_pressure, eps_a [1], eps_v [1], eps_r [1] (volume-equivalent cylinder),
///   height [m], area_right_cylinder [m2] (= V/H), area_parabolic_mid [m2], diameter [m],
///   d_q_astm (ASTM D4767/D7181, subtract from q),
///   d_sigma_ax_thin_shell, d_sigma_rad_thin_shell, d_q_thin_shell, d_p_thin_shell
///     (true = measured - d_sigma_ax / + d_sigma_rad; d_q, d_p = true - measured),
///   d_sigma_rad_hoop, d_q_hoop, d_p_hoop (Henkel & Gilbert buckled membrane, D_m0 = D_c),
///   sigma_zz_eq7 (k p (-eps_r)), sigma_zz_closed_form (p (1 - (1 - eps_r)^-2)),
///   d_q_filter_paper (only with filter_load_per_perimeter > 0),
///   d_q_astm_rel_cell [1] (d_q_astm / cell pressure).
/// \throws InputError for bad spec values, eps_a/eps_v of different lengths, a decreasing
///         eps_a, or a step outside the path.
Table correction_table(const CorrectionTableSpec& spec, std::span<const double> eps_a, std::span<const double> eps_v);

/// The standard and literature corrections beside what a DEM run measured, row by row, on a
/// DEM analysis table (corrections/analysis.hpp column names). Uses spec.youngs_modulus,
/// thickness, poisson_ratio, diameter (D_c), k and cell_pressures.front() (the run's p).
/// Columns: eps_a, eps_v, eps_r [1]; delta_q_dem = q_int - q_meas, delta_p_dem = p_int - p_meas
/// (the "measured" correction, Pa); d_q_astm (the magnitude ASTM subtracts), d_q_thin_shell,
/// d_p_thin_shell, d_sigma_rad_thin_shell; membrane_rad = eq6_left_rad (if present);
/// sigma_zz_app_lat = sigma_g5_ax (if present), sigma_zz_eq7 (k p (-eps_r)),
/// sigma_zz_closed_form = app_zz_closed (if present, else p (1 - (1 - eps_r)^-2)).
/// Rows with a NaN strain give NaN corrections. \throws InputError naming a missing column.
Table dem_vs_standard_table(const Table& analysis, const CorrectionTableSpec& spec, const std::string& what = "run");

/// Options of the Markdown writer.
struct MarkdownOptions {
  bool pa_as_kpa = true;  ///< show "Pa" columns in kPa, "m" in mm, "m2" in mm2
  int significant = 4;    ///< significant digits
};
/// A GitHub-flavoured Markdown table: header "name [unit]", one line per row, empty cell for NaN.
std::string to_markdown(const Table& table, const MarkdownOptions& opt = {});
/// Writes to_markdown() to a file (via a temporary name, renamed at the end).
void write_markdown(const Table& table, const std::filesystem::path& path, const MarkdownOptions& opt = {});

}  // namespace tx::corrections
