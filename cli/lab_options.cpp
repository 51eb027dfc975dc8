#include "cli/lab_options.hpp"

#include <fstream>

#include "core/error.hpp"
#include "core/units.hpp"

namespace tx::cli {

void add_lab_options(po::options_description& opts, LabArgs& a) {
  opts.add_options()("lab", po::value(&a.file), "lab test: CSV (with the mapping below) or a GDSLAB export")(
      "axial", po::value(&a.axial), "axial column as NAME:UNIT or INDEX:UNIT (1-based), e.g. 1:mm")(
      "axial-kind", po::value(&a.axial_kind)->default_value("displacement"), "displacement or strain")(
      "load", po::value(&a.load), "deviator load/stress column, e.g. 2:kN")(
      "load-kind", po::value(&a.load_kind)->default_value("force"), "force (piston load net of cell) or stress (q)")(
      "volume", po::value(&a.volume), "volume change column, e.g. 3:cm3 (absent: undrained)")(
      "volume-sign", po::value(&a.volume_sign)->default_value("contraction"),
      "contraction (positive = sample loses volume) or expansion")(
      "cell", po::value(&a.cell), "constant cell pressure, e.g. 100kPa")(
      "cell-column", po::value(&a.cell_column), "cell pressure column, e.g. 'Radial Pressure:kPa'")(
      "pore-column", po::value(&a.pore_column), "pore pressure column")(
      "height", po::value(&a.height), "sample height after consolidation, e.g. 200mm")(
      "diameter", po::value(&a.diameter), "sample diameter after consolidation, e.g. 100mm")(
      "no-header", po::bool_switch(&a.no_header), "the CSV has no header row")(
      "delimiter", po::value(&a.delimiter)->default_value(","), "field delimiter")(
      "gds-stage", po::value(&a.gds_stage)->default_value(-1), "GDSLAB shear stage number (-1 = last)");
}

namespace {

corrections::ColumnRef column_ref(const std::string& text, const std::string& option) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos)
    throw InputError("--" + option, "'" + text + "': expected NAME:UNIT or INDEX:UNIT (e.g. 2:kN)");
  corrections::ColumnRef c;
  const std::string left = text.substr(0, colon);
  c.unit = text.substr(colon + 1);
  if (!left.empty() && left.find_first_not_of("0123456789") == std::string::npos) {
    if (left.size() > 6) throw InputError("--" + option, "'" + text + "': column index " + left + " is too large");
    c.index = std::stoi(left);
  } else
    c.name = left;
  return c;
}

bool is_gdslab(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  for (int k = 0; k < 60 && std::getline(in, line); ++k)
    if (line.find("Start of Repeated Data") != std::string::npos) return true;
  return false;
}

}  // namespace

corrections::LabTest read_lab(const LabArgs& a) {
  if (a.file.empty()) throw InputError("--lab", "a lab test file is required");
  if (is_gdslab(a.file)) {
    corrections::GdsOptions o;
    o.stage = a.gds_stage;
    return corrections::read_gdslab(a.file, o);
  }
  corrections::LabCsvMapping m;
  if (a.axial.empty() || a.load.empty())
    throw InputError(a.file, "not a GDSLAB export: give the column mapping --axial and --load (see --help)");
  m.axial = column_ref(a.axial, "axial");
  m.load = column_ref(a.load, "load");
  if (a.axial_kind == "displacement") m.axial_kind = corrections::AxialKind::displacement;
  else if (a.axial_kind == "strain") m.axial_kind = corrections::AxialKind::strain;
  else throw InputError("--axial-kind", "'" + a.axial_kind + "': expected displacement or strain");
  if (a.load_kind == "force") m.load_kind = corrections::LoadKind::deviator_force;
  else if (a.load_kind == "stress") m.load_kind = corrections::LoadKind::deviator_stress;
  else throw InputError("--load-kind", "'" + a.load_kind + "': expected force or stress");
  if (!a.volume.empty()) m.volume = column_ref(a.volume, "volume");
  if (a.volume_sign == "contraction") m.volume_sign = corrections::VolumeSign::contraction_positive;
  else if (a.volume_sign == "expansion") m.volume_sign = corrections::VolumeSign::expansion_positive;
  else throw InputError("--volume-sign", "'" + a.volume_sign + "': expected contraction or expansion");
  if (!a.cell_column.empty()) m.cell_pressure = column_ref(a.cell_column, "cell-column");
  else if (!a.cell.empty()) {
    m.cell_pressure_value = parse_quantity(a.cell, Dim::pressure, "--cell", true);
    if (!(m.cell_pressure_value >= 0)) throw InputError("--cell", "'" + a.cell + "': must be >= 0");
  }
  else throw InputError("--cell", "give the cell pressure (--cell 100kPa or --cell-column)");
  if (!a.pore_column.empty()) m.pore_pressure = column_ref(a.pore_column, "pore-column");
  if (a.height.empty() || a.diameter.empty())
    throw InputError(a.file, "give the sample size after consolidation: --height and --diameter");
  m.height = parse_quantity(a.height, Dim::length, "--height", true);
  m.diameter = parse_quantity(a.diameter, Dim::length, "--diameter", true);
  if (!(m.height > 0)) throw InputError("--height", "'" + a.height + "': must be > 0");
  if (!(m.diameter > 0)) throw InputError("--diameter", "'" + a.diameter + "': must be > 0");
  m.has_header = !a.no_header;
  if (a.delimiter.size() != 1) throw InputError("--delimiter", "expected one character");
  m.delimiter = a.delimiter[0];
  return corrections::read_lab_csv(a.file, m);
}

}  // namespace tx::cli
