#pragma once
/// \file Laboratory triaxial records: a CSV with a column mapping, and the GDSLAB export.
///
/// Both readers give a LabTest: the shear stage referenced to its first row (the state after
/// consolidation, subscript c), SI, compression positive:
///   eps_a = 1 - H/H_c, eps_v = 1 - V/V_c, q = F_dev / A with the right-cylinder area A = V/H
///   (or the deviator stress as recorded), sigma_rad = the cell pressure (total).
/// Malformed input throws tx::InputError "file:line: column 'x': what is wrong".
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "lab/lab_corrections.hpp"

namespace tx::corrections {

/// One mapped CSV column: by header name (when the file has a header) or by 1-based index.
struct ColumnRef {
  std::string name;  ///< header text, compared after trimming and ignoring case; or empty
  int index = 0;     ///< 1-based column number, used when name is empty
  std::string unit;  ///< unit of the values ("mm", "kN", "kPa", "cm3", "%", "1", ...)
};

enum class AxialKind { displacement, strain };            ///< axial column: shortening [length] or eps_a
enum class LoadKind { deviator_force, deviator_stress };  ///< piston load net of cell pressure, or q
enum class VolumeKind { volume_change, volumetric_strain };
/// Sign of the volume column's increments: contraction_positive = the value grows when the
/// sample loses volume (water expelled into a burette or controller, a contraction-positive
/// eps_v); expansion_positive = the value grows with the sample volume (GDS back volume; the
/// ffrancoa burette column, whose app takes Vb0 - Vb as the volume lost).
enum class VolumeSign { contraction_positive, expansion_positive };

/// How to read a lab CSV.
struct LabCsvMapping {
  bool has_header = true;  ///< first non-comment line names the columns
  char delimiter = ',';
  bool decimal_comma = false;  ///< numbers written as 1,5 (then the delimiter must not be ',')
  ColumnRef axial;             ///< required
  AxialKind axial_kind = AxialKind::displacement;
  ColumnRef load;  ///< required
  LoadKind load_kind = LoadKind::deviator_force;
  std::optional<ColumnRef> volume;  ///< absent = undrained / constant volume
  VolumeKind volume_kind = VolumeKind::volume_change;
  VolumeSign volume_sign = VolumeSign::contraction_positive;
  std::optional<ColumnRef> cell_pressure;  ///< a column, or the constant below
  double cell_pressure_value = 0;          ///< [Pa], used without a cell_pressure column
  std::optional<ColumnRef> pore_pressure;  ///< absent = drained with zero back pressure
  double height = 0;                       ///< H_c [m] at the first data row (after consolidation), > 0
  double diameter = 0;                     ///< D_c [m] at the first data row, > 0
  /// Displacement and volume readings are offsets from the first row (true) or already
  /// changes from the consolidated state (false).
  bool relative_to_first_row = true;
};

/// A lab shear stage in SI.
struct LabTest {
  std::string name;                                  ///< file stem
  std::string source;                                ///< file path
  double height_c = 0, diameter_c = 0;               ///< [m]
  std::vector<double> eps_a, eps_v;                  ///< [1]
  std::vector<double> q;                             ///< deviator stress as measured [Pa]
  std::vector<double> area;                          ///< area used for q [m^2] (NaN when q was given directly)
  std::vector<double> cell_pressure;                 ///< total radial stress [Pa]
  std::optional<std::vector<double>> pore_pressure;  ///< [Pa], when recorded
  std::vector<long> line;                            ///< source line of each row
  std::map<std::string, std::string> header;         ///< key/value header (GDSLAB), else empty
  std::size_t size() const { return eps_a.size(); }
};

/// Reads a lab CSV with a column mapping. Empty lines and lines starting with '#' are skipped.
/// \throws InputError "file:line: column 'x': expected a number, got 'abc'", "file:line:
/// expected N fields, got M", "file:1: column 'x': not in the header (columns: ...)", or for
/// a bad mapping (unknown unit, non-positive height).
LabTest read_lab_csv(const std::filesystem::path& path, const LabCsvMapping& mapping);

/// A GDSLAB export as text: key/value header, then "Start of Repeated Data", a header row
/// and the readings (literature.md Sec. 2.3; fields may be quoted, ISO-8859-1 units ignored).
struct GdsTable {
  std::map<std::string, std::string> header;  ///< keys as written (trimmed, trailing ':' kept)
  std::vector<std::string> columns;           ///< column names, units stripped ("Axial Displacement")
  std::vector<std::vector<double>> rows;      ///< one vector per reading (NaN for empty fields)
  std::vector<long> line;                     ///< source line of each reading
  /// Index of a column by name (case-insensitive, ignoring a trailing "(unit)" and ',' vs '.').
  /// \throws InputError "file: column 'x': not in the GDS header".
  std::size_t column(const std::string& name, const std::string& file) const;
};
GdsTable read_gds_table(const std::filesystem::path& path);

/// Options for read_gdslab().
struct GdsOptions {
  int stage = -1;  ///< stage number of the shear stage; -1 = the last stage in the file
};
/// Reads the shear stage of a GDSLAB export. Uses the raw channels with GDS native units:
/// "Axial Displacement" (mm), "Load Cell" (kN, the deviator load, ram diameter 0),
/// "Radial Pressure" (kPa), "Back Volume" (mm3, grows when water enters the sample),
/// "Pore Pressure" (kPa), and the header's "Initial Height (mm)", "Initial Diameter (mm)".
/// GDS zeroes its channels at the start of the test, so H = H0 - d and V = V0 + Vb on every
/// reading (GDS's own "Current Area" is (V0 + Vb)/(H0 - d); tests/lab checks ours against it).
/// The state after consolidation is the first reading of the stage (H_c, V_c, D_c = volume-
/// equivalent diameter). A non-zero "Ram Diameter" is not corrected for (the load cell is
/// taken as the deviator load).
LabTest read_gdslab(const std::filesystem::path& path, const GdsOptions& opt = {});

/// The lab test as a stress path for correct_stress_path(): sigma_rad = cell - u and
/// sigma_ax = sigma_rad + q (effective when pore pressure is recorded, else total).
StressPath stress_path(const LabTest& t);

}  // namespace tx::corrections
