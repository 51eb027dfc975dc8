#pragma once
/// \file Figures of lab tests against DEM runs (`compare`, `correct`, `calibrate`): q (or
/// q / sigma_3c), q/p, phi and eps_v against eps_a, each with a second panel of differences.
/// Lab tests as measured and corrected, DEM runs as a lab would measure them and internal
/// (Love-Weber); the corrections and the DEM's membrane/end effects shaded; peak and critical
/// state marked within the strain range all curves share.
#include <filesystem>
#include <string>
#include <vector>

#include "cli/plots.hpp"
#include "lab/compare.hpp"
#include "lab/lab_corrections.hpp"
#include "lab/lab_dem.hpp"

namespace tx::cli {

/// A lab test with its corrected variants (first = the one compared with DEM internal).
struct LabCurveSet {
  corrections::TestCurves measured;
  std::vector<std::pair<std::string, corrections::TestCurves>> corrected;  ///< ("thin shell", curves), ...
};
/// A DEM run as a lab would measure it and internal (the latter may be empty).
struct DemCurveSet {
  std::string name;
  corrections::TestCurves lab_like, internal;
};

struct LabFigureOptions {
  std::string prefix = "compare";  ///< file stems <prefix>_q, <prefix>_q_over_p, ...
  bool normalise_q = false;        ///< q / sigma_3c instead of q in kPa
  double eps_max = 1;              ///< peak and critical state within eps_a <= eps_max
  corrections::StateOptions states;
};

/// Writes the four figures into `dir` (PNG, SVG, CSV, .gp each); returns the PNGs.
std::vector<std::filesystem::path> lab_figures(const std::vector<LabCurveSet>& labs,
                                               const std::vector<DemCurveSet>& runs, const LabFigureOptions& opt,
                                               const std::filesystem::path& dir);

/// A lab test's corrected variants for membrane E_m, t_m (Pa, m): ASTM (q only) and thin
/// shell (sigma_ax and sigma_rad), the thin shell first; with `curvature` != none also the
/// thin shell plus that geometric term.
LabCurveSet lab_curve_set(const corrections::LabTest& t, double membrane_e, double membrane_t, double membrane_nu,
                          corrections::CurvatureTerm curvature = corrections::CurvatureTerm::none);

/// The curves of a stress path of `run` (one value per table row) on the run's monotonic shear
/// path (shear_path_rows); sigma_3c = the run's confining pressure when known.
corrections::TestCurves shear_curves(const AnalysedRun& run, const corrections::StressPath& path);

/// Runs that share a name (runs of one scene, e.g. a calibration's seeds) get the scene keys
/// they differ in appended, "default_sand friction=0.6 seed=2" (the last part of each key; the
/// stored scene of each run), or their file name where the scenes are the same or unknown.
void tell_apart(std::vector<AnalysedRun>& runs, const std::vector<std::string>& paths);

/// A DEM run's curves on its monotonic shear path (shear_path_rows): as a lab would measure
/// it (corrections::lab_like_stress_path) and internal (sigma_*_int, if the run has them);
/// sigma_3c = the run's confining pressure when known. Notes of substitutions go to `notes`.
DemCurveSet dem_curve_set(const AnalysedRun& run, std::vector<std::string>* notes = nullptr);

}  // namespace tx::cli
