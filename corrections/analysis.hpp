#pragma once
/// \file Per-run time series of the stress decomposition (issue 3, item 8): one row per frame
/// with every quantity of decomp_frame.hpp and geometry.hpp, units in the header.
///
/// Columns (compression-positive stresses in Pa; a tensor T gives T_ax = T_zz and
/// T_rad = (T_xx + T_yy)/2):
///   step [1], time [s], stage [1], height [m], volume [m3], a_end [m2], radius_mid [m],
///   radius_eq [m] (sqrt(V/(pi H))), lateral_area [m2];
///   volume_source, height_source: a code per frame whose meaning is the column's "unit", e.g.
///   "volume_source [1 = user_radius: pi R^2 H with R = 5.5 mm (--radius 5.5mm)]" (issue 15:
///   the CSV alone says where V and H came from); confining_pressure [Pa; <its source>] (empty
///   when the run's p is unknown); eps_a, eps_v, eps_r [1];
///   sigma_g1, sigma_g2, sigma_g4, sigma_g5 (Eq. 2 at application points), sigma_g1_rterm,
///   sigma_g2_rterm (Eq. 2 second term), sigma_g3, sigma_g6 (Eq. 3 pair terms),
///   sigma_res_p, sigma_res_m (resultant terms): _ax, _rad;
///   eq4/eq5/eq6 _left, _right, _res: _ax, _rad; eqN_res_norm [Pa] (max |component|),
///   eqN_res_frac [1] (over p); eqN_static_res_ax/_rad, eqN_static_res_norm [Pa],
///   eqN_static_res_frac [1]: the same residuals with the resultant terms taken as zero (static
///   equilibrium), the closure residual to quote for quasi-static frames; mem_oring, mem_internal, mem_transfer, mem_unbalanced:
///   _ax, _rad (Eq. 6 breakdown of eq6_left = membrane stress);
///   app_zz_closed [Pa] = p (V_p - H A_end) / V (V_p = V unless the membrane nodes have a radius,
///   see decomp_frame.hpp), app_rad_over_p [1] (= V_p / V);
///   sigma_int_xx .. _yz [Pa] (Eq. 3 of the grains); sigma_lw_xx, _xy, ... _zz [Pa] (the nine
///   components of the particle-centred Love-Weber stress over all contacts, not symmetrised);
///   sigma_ax, sigma_rad, q, p [Pa], q_over_p [1], phi [deg] with suffix _int and _meas;
///   delta_q, delta_p [Pa] (internal minus measured).
/// A quantity whose inputs a frame lacks is NaN (an empty CSV field), never zero.
#include <filesystem>
#include <string>
#include <vector>

#include "core/frame_source.hpp"
#include "core/table.hpp"
#include "corrections/decomp_frame.hpp"
#include "corrections/geometry.hpp"

namespace tx::corrections {

/// Reference state of the strains eps_a = 1 - H/H0, eps_v = 1 - V/V0, eps_r = 1 - R/R0.
enum class StrainReference {
  first_shear_frame,  ///< first frame with stage == shear (the first frame if there is none)
  first_frame,        ///< first frame of the run
  run_meta,           ///< H0 and D0 of the run metadata (V0 = pi D0^2 H0 / 4)
};

struct AnalysisOptions {
  GeometryOptions geometry;
  DecompositionOptions decomposition;
  StrainReference strain_reference = StrainReference::first_shear_frame;
  /// The CGAL self-intersection check of the closed membrane surface costs ~10 ms per frame
  /// of 2400 facets (5x the rest of the decomposition): it runs on the first frame and then
  /// every `self_intersection_every` frames (1 = every frame, 0 = first frame only), when
  /// geometry.check_self_intersection is on. Closedness and orientation are checked always.
  int self_intersection_every = 10;
  std::string source_name;  ///< prefix of error locations (e.g. the run path)
};

struct AnalysisReport {
  Table table;
  /// What was absent and why, with the number of frames concerned, e.g.
  /// "group (5) fluid_membrane absent: ... (12 of 12 frames)"; also the volume definition.
  std::vector<std::string> notes;
  /// "<method>: <in words>" of every volume / height definition used (in frame order), and the
  /// confining pressure with its source, or why it is unknown: the summary lines.
  std::vector<std::string> volume_sources, height_sources;
  std::string pressure_source;
};

/// `s` with the characters a CSV header field of write_csv cannot hold (, [ ] newline) replaced.
std::string csv_safe(std::string s);

/// Analyses every frame of `source` (streaming; one frame in memory at a time).
/// Throws InputError for bad frames (location: source_name + frame number and step).
AnalysisReport analyze_run_report(FrameSource& source, const AnalysisOptions& options);
/// Same, table only.
Table analyze_run(FrameSource& source, const AnalysisOptions& options);

/// Writes `table` as CSV to `csv_path` (if not empty) and as /analysis/<name> into the run
/// file `run_path` (if not empty).
void write_analysis(const Table& table, const std::filesystem::path& csv_path, const std::filesystem::path& run_path,
                    const std::string& name = "decomposition");

}  // namespace tx::corrections
