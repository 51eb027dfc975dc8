#include "cli/lab_options.hpp"

#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "core/units.hpp"

namespace tx::cli {

void add_lab_options(po::options_description& opts, LabArgs& a) {
  opts.add_options()(
      "lab", po::value(&a.files)->composing(),
      "lab test: CSV (with the mapping below) or a GDSLAB export (repeat --lab for several tests where the "
      "command takes them)")("axial", po::value(&a.axial),
                             "axial column as NAME:UNIT or INDEX:UNIT (1-based), e.g. 1:mm")(
      "axial-kind", po::value(&a.axial_kind)->default_value("displacement"), "displacement or strain")(
      "load", po::value(&a.load), "deviator load/stress column, e.g. 2:kN")(
      "load-kind", po::value(&a.load_kind)->default_value("force"), "force (piston load net of cell) or stress (q)")(
      "volume", po::value(&a.volume), "volume change column, e.g. 3:cm3 (absent: undrained)")(
      "volume-sign", po::value(&a.volume_sign)->default_value("contraction"),
      "contraction (positive = sample loses volume) or expansion")(
      "cell", po::value(&a.cell),
      "constant cell pressure, e.g. 100kPa (several --lab: one for all CSVs, or a list 100kPa,200kPa; '-' for a GDSLAB "
      "export, which records its own)")("cell-column", po::value(&a.cell_column),
                                        "cell pressure column, e.g. 'Radial Pressure:kPa'")(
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

namespace {

/// `cell` is this file's --cell value ("" or "-" = none); `shared` = it is one value given for
/// several files, which a GDSLAB export among them ignores (it records its own).
corrections::LabTest read_one(const LabArgs& a, const std::string& file, std::string cell, bool shared = false) {
  if (cell == "-") cell.clear();
  if (!a.cell.empty() && !a.cell_column.empty())
    throw InputError("--cell", "'" + a.cell + "' contradicts --cell-column '" + a.cell_column +
                                   "': give the cell pressure as a constant or as a column, not both");
  if (is_gdslab(file)) {
    if (!cell.empty() && !shared)
      throw InputError("--cell",
                       "'" + cell + "' contradicts the GDSLAB export " + file +
                           ", which records its cell pressure (Radial Pressure): leave it out (or '-' in a list)");
    corrections::GdsOptions o;
    o.stage = a.gds_stage;
    return corrections::read_gdslab(file, o);
  }
  corrections::LabCsvMapping m;
  if (a.axial.empty() || a.load.empty())
    throw InputError(file, "not a GDSLAB export: give the column mapping --axial and --load (see --help)");
  m.axial = column_ref(a.axial, "axial");
  m.load = column_ref(a.load, "load");
  if (a.axial_kind == "displacement")
    m.axial_kind = corrections::AxialKind::displacement;
  else if (a.axial_kind == "strain")
    m.axial_kind = corrections::AxialKind::strain;
  else
    throw InputError("--axial-kind", "'" + a.axial_kind + "': expected displacement or strain");
  if (a.load_kind == "force")
    m.load_kind = corrections::LoadKind::deviator_force;
  else if (a.load_kind == "stress")
    m.load_kind = corrections::LoadKind::deviator_stress;
  else
    throw InputError("--load-kind", "'" + a.load_kind + "': expected force or stress");
  if (!a.volume.empty()) m.volume = column_ref(a.volume, "volume");
  if (a.volume_sign == "contraction")
    m.volume_sign = corrections::VolumeSign::contraction_positive;
  else if (a.volume_sign == "expansion")
    m.volume_sign = corrections::VolumeSign::expansion_positive;
  else
    throw InputError("--volume-sign", "'" + a.volume_sign + "': expected contraction or expansion");
  if (!a.cell_column.empty())
    m.cell_pressure = column_ref(a.cell_column, "cell-column");
  else if (!cell.empty()) {
    m.cell_pressure_value = parse_quantity(cell, Dim::pressure, "--cell", true);
    if (!(m.cell_pressure_value >= 0)) throw InputError("--cell", "'" + cell + "': must be >= 0");
  } else
    throw InputError("--cell", "give the cell pressure (--cell 100kPa or --cell-column)");
  if (!a.pore_column.empty()) m.pore_pressure = column_ref(a.pore_column, "pore-column");
  if (a.height.empty() || a.diameter.empty())
    throw InputError(file, "give the sample size after consolidation: --height and --diameter");
  m.height = parse_quantity(a.height, Dim::length, "--height", true);
  m.diameter = parse_quantity(a.diameter, Dim::length, "--diameter", true);
  if (!(m.height > 0)) throw InputError("--height", "'" + a.height + "': must be > 0");
  if (!(m.diameter > 0)) throw InputError("--diameter", "'" + a.diameter + "': must be > 0");
  m.has_header = !a.no_header;
  if (a.delimiter.size() != 1) throw InputError("--delimiter", "expected one character");
  m.delimiter = a.delimiter[0];
  return corrections::read_lab_csv(file, m);
}

}  // namespace

corrections::LabTest read_lab(const LabArgs& a) {
  if (a.files.empty()) throw InputError("--lab", "a lab test file is required");
  if (a.files.size() > 1)
    throw InputError("--lab", "given " + std::to_string(a.files.size()) + " times: this command takes one lab test");
  return read_one(a, a.files.front(), a.cell);
}

std::vector<corrections::LabTest> read_labs(const LabArgs& a) {
  if (a.files.empty()) throw InputError("--lab", "a lab test file is required");
  std::vector<std::string> cells;
  {
    std::stringstream ss(a.cell);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
  }
  if (cells.size() > 1 && cells.size() != a.files.size())
    throw InputError("--cell", "'" + a.cell + "': " + std::to_string(cells.size()) + " pressures for " +
                                   std::to_string(a.files.size()) + " --lab files (give one for all, or one per file)");
  std::vector<corrections::LabTest> out;
  for (std::size_t k = 0; k < a.files.size(); ++k)
    out.push_back(
        read_one(a, a.files[k], cells.size() > 1 ? cells[k] : a.cell, cells.size() == 1 && a.files.size() > 1));
  return out;
}

}  // namespace tx::cli
