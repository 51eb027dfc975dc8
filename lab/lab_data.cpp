#include "lab/lab_data.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <set>

#include "core/error.hpp"
#include "core/line_reader.hpp"
#include "core/units.hpp"

namespace tx::corrections {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string lower(std::string_view v) {
  std::string s(v);
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

/// Strips a trailing "(unit)" or "[unit]" from a column name.
std::string strip_unit(std::string_view name) {
  std::string s(trim(name));
  if (!s.empty() && (s.back() == ')' || s.back() == ']')) {
    const char open = s.back() == ')' ? '(' : '[';
    const std::size_t pos = s.rfind(open);
    if (pos != std::string::npos && pos > 0) s = std::string(trim(std::string_view(s).substr(0, pos)));
  }
  return s;
}

/// Parses a number (whole field, finite; "1,5" with `decimal_comma`); false when it is not one.
bool parse_number(std::string_view text, bool decimal_comma, double& value) {
  std::string t(trim(text));
  if (decimal_comma) std::replace(t.begin(), t.end(), ',', '.');
  return try_parse_double(t, value);
}

/// The lines of a lab file (plain or gzip: core's line reader, as for DEM output).
LineReader open_lines(const std::filesystem::path& path) {
  if (std::filesystem::is_directory(path)) throw InputError(path.string(), "is a directory, expected a file");
  if (!std::ifstream(path, std::ios::binary)) throw InputError(path.string(), "cannot open the file");
  return LineReader(path);
}

/// Blank, or a comment ('#' first).
bool skipped(std::string_view line) {
  const std::string_view t = trim(line);
  return t.empty() || t.front() == '#';
}

// A resolved column of a CSV mapping.
struct Resolved {
  std::size_t index = 0;  // 0-based
  std::string label;      // for messages: the header name or "#3"
  double factor = 1;      // to SI
};

double unit_factor(const ColumnRef& ref, Dim dim, const std::string& label, const std::string& file) {
  const std::string loc = file + ": mapping";
  if (ref.unit.empty()) {
    if (dim == Dim::dimensionless) return 1;
    throw InputError(loc, "column '" + label + "': a unit of " + std::string(dim_name(dim)) + " is required");
  }
  return parse_quantity("1 " + ref.unit, dim, loc + ": column '" + label + "'", true);
}

Resolved resolve(const ColumnRef& ref, Dim dim, const std::vector<std::string>* header, const std::string& file,
                 const char* role, long header_line) {
  const std::string hloc = file + ":" + std::to_string(header_line);
  Resolved r;
  if (!ref.name.empty()) {
    r.label = ref.name;
    if (!header)
      throw InputError(file + ": mapping", std::string(role) + ": column '" + ref.name +
                                               "' given by name but the file has no header; use an index");
    const std::string want = lower(trim(ref.name));
    const std::string want_bare = lower(strip_unit(ref.name));
    bool found = false;
    for (std::size_t i = 0; i < header->size() && !found; ++i) {
      const std::string h = lower((*header)[i]);
      if (h == want || lower(strip_unit((*header)[i])) == want_bare) {
        r.index = i;
        found = true;
      }
    }
    if (!found) {
      std::string cols;
      for (const std::string& h : *header) cols += (cols.empty() ? "" : ", ") + h;
      throw InputError(hloc, "column '" + ref.name + "': not in the header (columns: " + cols + ")");
    }
  } else {
    if (ref.index < 1)
      throw InputError(file + ": mapping", std::string(role) + ": give a column name or a 1-based index");
    r.index = static_cast<std::size_t>(ref.index - 1);
    r.label = "#" + std::to_string(ref.index);
    if (header && r.index >= header->size())
      throw InputError(hloc,
                       "column '" + r.label + "': the header has only " + std::to_string(header->size()) + " columns");
  }
  r.factor = unit_factor(ref, dim, r.label, file);
  return r;
}

/// The mapped columns of a lab CSV, resolved against its header (or by index without one).
struct MappedColumns {
  std::vector<Resolved> cols;  // axial, load, [volume], [cell], [pore]
  int i_volume = -1, i_cell = -1, i_pore = -1;
};

MappedColumns resolve_mapping(const LabCsvMapping& map, const std::vector<std::string>* h, const std::string& file,
                              long lineno) {
  MappedColumns m;
  m.cols.push_back(resolve(map.axial, map.axial_kind == AxialKind::displacement ? Dim::length : Dim::dimensionless, h,
                           file, "axial", lineno));
  m.cols.push_back(resolve(map.load, map.load_kind == LoadKind::deviator_force ? Dim::force : Dim::pressure, h, file,
                           "load", lineno));
  if (map.volume) {
    m.i_volume = static_cast<int>(m.cols.size());
    m.cols.push_back(resolve(*map.volume,
                             map.volume_kind == VolumeKind::volume_change ? Dim::volume : Dim::dimensionless, h, file,
                             "volume", lineno));
  }
  if (map.cell_pressure) {
    m.i_cell = static_cast<int>(m.cols.size());
    m.cols.push_back(resolve(*map.cell_pressure, Dim::pressure, h, file, "cell_pressure", lineno));
  }
  if (map.pore_pressure) {
    m.i_pore = static_cast<int>(m.cols.size());
    m.cols.push_back(resolve(*map.pore_pressure, Dim::pressure, h, file, "pore_pressure", lineno));
  }
  return m;
}

/// The mapped values of every data row in SI (one vector per mapped column) and their lines.
struct RawRows {
  MappedColumns mapped;
  std::vector<std::vector<double>> values;
  std::vector<long> lines;
};

RawRows read_mapped_rows(const std::filesystem::path& path, const LabCsvMapping& map) {
  const std::string file = path.string();
  LineReader in = open_lines(path);
  RawRows rows;
  std::vector<std::string> header, fields;
  bool have_header = false;
  if (!map.has_header) rows.mapped = resolve_mapping(map, nullptr, file, 0);
  const std::vector<Resolved>& cols = rows.mapped.cols;
  std::size_t need_fields = 0;
  std::string_view line;
  while (in.next(line)) {
    if (skipped(line)) continue;
    split_quoted(line, map.delimiter, fields);
    if (map.has_header && !have_header) {
      header = fields;
      have_header = true;
      rows.mapped = resolve_mapping(map, &header, file, in.line_number());
      continue;
    }
    if (rows.values.empty()) {
      rows.values.resize(cols.size());
      for (const Resolved& c : cols) need_fields = std::max(need_fields, c.index + 1);
    }
    const std::string loc = in.location();
    if (have_header && fields.size() != header.size())
      throw InputError(loc, "expected " + std::to_string(header.size()) + " fields (as the header), got " +
                                std::to_string(fields.size()));
    if (fields.size() < need_fields)
      throw InputError(
          loc, "expected at least " + std::to_string(need_fields) + " fields, got " + std::to_string(fields.size()));
    for (std::size_t k = 0; k < cols.size(); ++k) {
      double v = 0;
      const std::string& text = fields[cols[k].index];
      if (!parse_number(text, map.decimal_comma, v))
        throw InputError(loc, "column '" + cols[k].label + "': expected a number, got '" + text + "'");
      rows.values[k].push_back(v * cols[k].factor);
    }
    rows.lines.push_back(in.line_number());
  }
  if (map.has_header && !have_header) throw InputError(file, "empty file: no header line");
  if (rows.lines.size() < 2)
    throw InputError(file, "needs at least 2 data rows, got " + std::to_string(rows.lines.size()));
  return rows;
}

/// The shear stage of the mapped rows, referenced to the first row (the consolidated state).
LabTest lab_test_of(const RawRows& rows, const std::filesystem::path& path, const LabCsvMapping& map) {
  const std::string file = path.string();
  const std::vector<std::vector<double>>& raw = rows.values;
  const MappedColumns& mc = rows.mapped;
  LabTest t;
  t.name = path.stem().string();
  t.source = file;
  t.height_c = map.height;
  t.diameter_c = map.diameter;
  t.line = rows.lines;
  const std::size_t n = rows.lines.size();
  const double area_c = std::numbers::pi * map.diameter * map.diameter / 4;
  const double volume_c = area_c * map.height;
  const bool rel = map.relative_to_first_row;
  t.eps_a.resize(n);
  t.eps_v.assign(n, 0.0);
  t.q.resize(n);
  t.area.resize(n);
  t.cell_pressure.resize(n);
  if (mc.i_pore >= 0) t.pore_pressure.emplace(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::string loc = file + ":" + std::to_string(rows.lines[i]);
    const double a = raw[0][i], a0 = rel ? raw[0][0] : 0.0;
    // Strains referenced to an earlier state are re-referenced to the first row exactly.
    t.eps_a[i] = map.axial_kind == AxialKind::displacement ? (a - a0) / map.height : (a - a0) / (1 - a0);
    if (mc.i_volume >= 0) {
      const double v = raw[static_cast<std::size_t>(mc.i_volume)][i];
      const double v0 = rel ? raw[static_cast<std::size_t>(mc.i_volume)][0] : 0.0;
      const double sign = map.volume_sign == VolumeSign::contraction_positive ? 1.0 : -1.0;
      t.eps_v[i] =
          map.volume_kind == VolumeKind::volume_change ? sign * (v - v0) / volume_c : sign * (v - v0) / (1 - sign * v0);
    }
    if (!(t.eps_a[i] < 1)) throw InputError(loc, "column '" + mc.cols[0].label + "': axial strain >= 1");
    if (!(t.eps_v[i] < 1)) throw InputError(loc, "volume: volumetric strain >= 1");
    if (map.load_kind == LoadKind::deviator_force) {
      t.area[i] = area_c * (1 - t.eps_v[i]) / (1 - t.eps_a[i]);  // = V/H
      t.q[i] = raw[1][i] / t.area[i];
    } else {
      t.area[i] = kNaN;
      t.q[i] = raw[1][i];
    }
    t.cell_pressure[i] = mc.i_cell >= 0 ? raw[static_cast<std::size_t>(mc.i_cell)][i] : map.cell_pressure_value;
    if (t.pore_pressure) (*t.pore_pressure)[i] = raw[static_cast<std::size_t>(mc.i_pore)][i];
  }
  return t;
}

}  // namespace

LabTest read_lab_csv(const std::filesystem::path& path, const LabCsvMapping& map) {
  const std::string file = path.string();
  if (!(map.height > 0)) throw InputError(file + ": mapping", "height: must be > 0 (H_c, m)");
  if (!(map.diameter > 0)) throw InputError(file + ": mapping", "diameter: must be > 0 (D_c, m)");
  if (map.decimal_comma && map.delimiter == ',')
    throw InputError(file + ": mapping", "decimal_comma needs a delimiter other than ','");
  return lab_test_of(read_mapped_rows(path, map), path, map);
}

std::size_t GdsTable::column(const std::string& name, const std::string& file) const {
  auto norm = [](std::string s) {
    s = lower(strip_unit(s));
    std::replace(s.begin(), s.end(), ',', '.');  // the Excel copy writes "Eff, Axial Stress"
    return s;
  };
  const std::string want = norm(name);
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (norm(columns[i]) == want) return i;
  throw InputError(file, "column '" + name + "': not in the GDS header");
}

GdsTable read_gds_table(const std::filesystem::path& path) {
  const std::string file = path.string();
  LineReader in = open_lines(path);
  GdsTable t;
  std::string_view line;
  std::vector<std::string> fields;
  bool in_header = true;
  bool have_columns = false;
  while (in.next(line)) {
    if (trim(line).empty()) continue;
    split_quoted(line, ',', fields);
    const std::string loc = in.location();
    const long lineno = in.line_number();
    if (in_header) {
      const std::string first = lower(fields[0]);
      if (first == "start of repeated data") {
        in_header = false;
        continue;
      }
      if (first != "stage number") {
        if (fields.size() > 2 && !(fields.size() == 3 && fields[2].empty()))
          throw InputError(loc, "header line: expected \"key\",\"value\", got " + std::to_string(fields.size()) +
                                    " fields before 'Start of Repeated Data'");
        t.header[fields[0]] = fields.size() > 1 ? fields[1] : "";
        continue;
      }
      in_header = false;  // exports without the separator line
    }
    if (!have_columns) {
      for (const std::string& f : fields) t.columns.push_back(strip_unit(f));
      have_columns = true;
      continue;
    }
    while (fields.size() > t.columns.size() && fields.back().empty()) fields.pop_back();
    if (fields.size() != t.columns.size())
      throw InputError(loc, "expected " + std::to_string(t.columns.size()) + " fields (as the column header), got " +
                                std::to_string(fields.size()));
    std::vector<double> row(fields.size(), kNaN);
    for (std::size_t k = 0; k < fields.size(); ++k) {
      if (fields[k].empty()) continue;
      // A field with a comma can only be a localised decimal (it was quoted).
      if (!parse_number(fields[k], true, row[k]))
        throw InputError(loc, "column '" + t.columns[k] + "': expected a number, got '" + fields[k] + "'");
    }
    t.rows.push_back(std::move(row));
    t.line.push_back(lineno);
  }
  if (!have_columns) throw InputError(file, "no column header ('Stage Number, ...') found: not a GDSLAB export");
  if (t.rows.empty()) throw InputError(file, "no readings after the column header");
  return t;
}

LabTest read_gdslab(const std::filesystem::path& path, const GdsOptions& opt) {
  const std::string file = path.string();
  const GdsTable g = read_gds_table(path);
  auto header_mm = [&](const std::string& key) {
    for (const auto& [k, v] : g.header)
      if (lower(k) == lower(key)) {
        double x = 0;
        if (!parse_number(v, true, x) || !(x > 0))
          throw InputError(file, "header '" + key + "': expected a positive number, got '" + v + "'");
        return x * 1e-3;
      }
    throw InputError(file, "header '" + key + "': missing");
  };
  const double h0 = header_mm("Initial Height (mm)");
  const double d0 = header_mm("Initial Diameter (mm)");
  const std::size_t c_stage = g.column("Stage Number", file);
  const std::size_t c_disp = g.column("Axial Displacement", file);
  const std::size_t c_load = g.column("Load Cell", file);
  const std::size_t c_cell = g.column("Radial Pressure", file);
  const std::size_t c_back = g.column("Back Volume", file);
  const std::size_t c_pore = g.column("Pore Pressure", file);

  std::set<int> stages;
  for (const auto& r : g.rows) stages.insert(static_cast<int>(std::lround(r[c_stage])));
  const int stage = opt.stage >= 0 ? opt.stage : *stages.rbegin();
  if (!stages.count(stage)) {
    std::string list;
    for (int s : stages) list += (list.empty() ? "" : ", ") + std::to_string(s);
    throw InputError(file, "stage " + std::to_string(stage) + ": not in the file (stages: " + list + ")");
  }

  LabTest t;
  t.name = path.stem().string();
  t.source = file;
  t.header = g.header;
  t.pore_pressure.emplace();
  const double v0 = std::numbers::pi * d0 * d0 / 4 * h0;
  double h_c = 0, v_c = 0;
  for (std::size_t i = 0; i < g.rows.size(); ++i) {
    const std::vector<double>& r = g.rows[i];
    if (static_cast<int>(std::lround(r[c_stage])) != stage) continue;
    const std::string loc = file + ":" + std::to_string(g.line[i]);
    for (std::size_t c : {c_disp, c_load, c_cell, c_back, c_pore})
      if (!std::isfinite(r[c])) throw InputError(loc, "column '" + g.columns[c] + "': empty");
    // GDS zeroes its channels at the start of the test: the displacement and the back volume
    // readings are changes since then (its own "Current Area" is (V0 + Vb)/(H0 - d)).
    const double h = h0 - r[c_disp] * 1e-3;
    const double v = v0 + r[c_back] * 1e-9;
    if (!(h > 0) || !(v > 0)) throw InputError(loc, "height or volume <= 0 from 'Axial Displacement'/'Back Volume'");
    if (t.line.empty()) {
      h_c = h;
      v_c = v;
    }
    const double area = v / h;
    t.eps_a.push_back(1 - h / h_c);
    t.eps_v.push_back(1 - v / v_c);
    t.area.push_back(area);
    t.q.push_back(r[c_load] * 1e3 / area);
    t.cell_pressure.push_back(r[c_cell] * 1e3);
    t.pore_pressure->push_back(r[c_pore] * 1e3);
    t.line.push_back(g.line[i]);
  }
  t.height_c = h_c;
  t.diameter_c = std::sqrt(4 * v_c / (std::numbers::pi * h_c));
  return t;
}

StressPath stress_path(const LabTest& t) {
  StressPath sp;
  sp.eps_a = t.eps_a;
  sp.eps_v = t.eps_v;
  sp.sigma_rad.resize(t.size());
  sp.sigma_ax.resize(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    const double u = t.pore_pressure ? (*t.pore_pressure)[i] : 0.0;
    sp.sigma_rad[i] = t.cell_pressure[i] - u;
    sp.sigma_ax[i] = sp.sigma_rad[i] + t.q[i];
  }
  return sp;
}

}  // namespace tx::corrections
