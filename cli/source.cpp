#include "cli/source.hpp"

#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include "core/error.hpp"
#include "core/run_io.hpp"
#include "core/units.hpp"
#include "readers/mesh_file.hpp"
#include "readers/registry.hpp"
#include "readers/triaxkit_run_reader.hpp"
#include "readers/unit_system.hpp"

namespace tx::cli {
namespace {

/// A source whose metadata carries the confining pressure the user gave.
class PressureSource : public FrameSource {
 public:
  PressureSource(std::unique_ptr<FrameSource> inner, double p, const std::string& text)
      : inner_(std::move(inner)), meta_(inner_->meta()) {
    const double own = meta_.confining_pressure;
    if (own > 0 && std::abs(own - p) > 1e-12 * own) {
      auto it = meta_.provenance.find("confining_pressure_source");
      std::cerr << "note: --confining-pressure " << text << " replaces the source's own p = " << own / 1e3 << " kPa ("
                << (it == meta_.provenance.end() ? std::string("run metadata") : it->second) << ")\n";
    }
    meta_.confining_pressure = p;
    meta_.provenance["confining_pressure_source"] = "--confining-pressure " + text;
  }
  const RunMeta& meta() const override { return meta_; }
  std::optional<Frame> next() override { return inner_->next(); }

 private:
  std::unique_ptr<FrameSource> inner_;
  RunMeta meta_;
};

}  // namespace

void add_reader_options(po::options_description& opts, readers::ReaderOptions& ro) {
  std::string formats;
  for (const auto& f : readers::known_formats()) formats += (formats.empty() ? "" : ", ") + std::string(f.name);
  // Options are checked as they are parsed, so that a bad value is named by its option.
  opts.add_options()("format", po::value(&ro.format)->notifier([formats](const std::string& f) {
    for (const auto& k : readers::known_formats())
      if (k.name == f) return;
    throw InputError("--format", "unknown format '" + f + "' (known formats: " + formats + ")");
  }),
                     ("input format (default: sniffed); one of " + formats).c_str())(
      "units", po::value(&ro.units)->default_value("si")->notifier([](const std::string& u) {
        try {
          (void)readers::lammps_units(u);
        } catch (const InputError&) {
          throw InputError("--units", "'" + u + "': unknown or unsupported units style (known: si, cgs, micro, nano)");
        }
      }),
      "LAMMPS/LIGGGHTS units style of the dumps: si, cgs, micro, nano")(
      "pairs", po::value(&ro.pair_files)->multitoken(), "dump local files with grain-grain contacts")(
      "walls", po::value(&ro.wall_files)->multitoken(), "dump local files with wall contacts (LIGGGHTS)")(
      "pair-columns", po::value(&ro.pair_columns),
      "roles of the pair local dump columns, blank-separated (docs/reanalysis.md; default: the format's layout)")(
      "wall-columns", po::value(&ro.wall_columns), "roles of the wall local dump columns (docs/reanalysis.md)")(
      "wall-roles", po::value(&ro.wall_roles)->default_value("bottom,lateral,top")->notifier([](const std::string& r) {
        std::stringstream ss(r);
        for (std::string role; std::getline(ss, role, ',');)
          if (role != "bottom" && role != "top" && role != "lateral" && role != "ignore")
            throw InputError("--wall-roles", "unknown role '" + role + "' (known: bottom, top, lateral, ignore)");
      }),
      "role of each LIGGGHTS mesh: bottom, top, lateral")(
      "source-timestep", po::value(&ro.timestep)->default_value(0)->notifier([](double v) {
        if (!(std::isfinite(v) && v >= 0))
          throw InputError("--source-timestep", std::to_string(v) + ": must be >= 0 (s)");
      }),
      "timestep of the source in s (0 = unknown)")(
      "length-unit", po::value(&ro.length_unit)->default_value(1.0)->notifier([](double v) {
        if (!(std::isfinite(v) && v > 0))
          throw InputError("--length-unit", std::to_string(v) + ": must be > 0 (metres per unit)");
      }),
      "metres per length unit (unitless CSV)")("axis", po::value(&ro.axial_axis)->notifier([](const std::string& a) {
    if (a != "x" && a != "y" && a != "z") throw InputError("--axis", "'" + a + "': expected x, y or z");
  }),
                                               "axial direction of the source: x, y or z (default: the source's own)")(
      "wall-normal-only", po::bool_switch(&ro.wall_normal_force_only),
      "use only the normal part of wall contact forces (LIGGGHTS local computes add a tangential damping term "
      "that frictionless walls never applied)");
}

void add_run_source_options(po::options_description& opts, RunSourceOptions& o, bool lab_clashes) {
  add_reader_options(opts, o.reader);
  const std::string pre = lab_clashes ? "run-" : "";
  opts.add_options()("confining-pressure", po::value(&o.confining_pressure),
                     "confining pressure of a run whose source does not carry it, e.g. 60kPa")(
      "radius", po::value(&o.radius),
      "sample radius of a run without its own sample geometry, e.g. 5.5mm: V = pi R^2 H "
      "per frame with H from the platens (or --height)")((pre + "diameter").c_str(), po::value(&o.diameter),
                                                         "sample diameter (instead of --radius), e.g. 11mm")(
      (pre + "volume").c_str(), po::value(&o.volume), "sample volume of every frame, e.g. 2.3cm3")(
      (pre + "height").c_str(), po::value(&o.height),
      "sample height of every frame (when the source has no platens), e.g. 24mm")(
      "mesh", po::value(&o.mesh)->multitoken(),
      "lateral wall or membrane mesh closed by the platens: one STL/VTK file, or one per frame (the step in the name, "
      "e.g. LIGGGHTS dump mesh/vtk mesh_*.vtk)")(
      "volume-from", po::value(&o.volume_from)->default_value("source"),
      "source (the run's or the user's geometry; an error if none) or hull (convex hull of the grain centres: a lower "
      "bound, marked in every output)")(
      "platens", po::value(&o.reader.platen_file),
      "table of platen positions per step (LIGGGHTS/LAMMPS fix print), columns in --platen-columns")(
      "platen-columns", po::value(&o.reader.platen_columns),
      "roles of the --platens columns: step zbot ztop fbx fby fbz ftx fty ftz - (default: step ztop fbx fby fbz ftx "
      "fty ftz - - -)");
}

bool RunSourceOptions::sample_given() const {
  return !radius.empty() || !diameter.empty() || !volume.empty() || !height.empty() || !confining_pressure.empty() ||
         !mesh.empty() || volume_from != "source" || !reader.platen_file.empty();
}

std::vector<std::filesystem::path> input_files(const std::vector<std::string>& paths, const RunSourceOptions& o) {
  std::vector<std::filesystem::path> v(paths.begin(), paths.end());
  v.insert(v.end(), o.reader.pair_files.begin(), o.reader.pair_files.end());
  v.insert(v.end(), o.reader.wall_files.begin(), o.reader.wall_files.end());
  v.insert(v.end(), o.mesh.begin(), o.mesh.end());
  if (!o.reader.platen_file.empty()) v.emplace_back(o.reader.platen_file);
  return v;
}

bool is_run_file(const std::filesystem::path& path) { return readers::is_hdf5_file(path); }

bool is_analysis_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string line;
  return std::getline(in, line) && line.rfind("step [1],", 0) == 0;
}

std::filesystem::path analysis_csv_beside(const std::filesystem::path& input) {
  return input.parent_path() / (input.stem().string() + "_analysis.csv");
}

std::optional<Table> stored_analysis(const std::filesystem::path& run, std::size_t frame_count) {
  const std::filesystem::path csv = analysis_csv_beside(run);
  std::error_code ec_csv, ec_run;
  const auto t_csv = std::filesystem::last_write_time(csv, ec_csv),
             t_run = std::filesystem::last_write_time(run, ec_run);
  // An older CSV is the analysis of an earlier run of the same name: not this run's table.
  if (!ec_csv && !ec_run && t_csv >= t_run && is_analysis_csv(csv)) {
    try {
      Table t = Table::read_csv(csv);
      if (t.rows() == frame_count) return t;
    } catch (const InputError&) {
      // not a table analyze wrote: the run's own table, or a fresh analysis
    }
  }
  try {
    return read_analysis_table(run, "decomposition");
  } catch (const InputError&) {
    return std::nullopt;  // not analysed yet
  }
}

std::unique_ptr<FrameSource> open_source(const std::vector<std::string>& paths, const readers::ReaderOptions& ro) {
  if (paths.empty()) throw InputError("", "no input given");
  std::vector<std::filesystem::path> p(paths.begin(), paths.end());
  return readers::open(p, ro);
}

std::unique_ptr<FrameSource> open_source(const std::vector<std::string>& paths, const RunSourceOptions& o) {
  std::unique_ptr<FrameSource> src = open_source(paths, o.reader);
  if (o.confining_pressure.empty()) return src;
  const double p = parse_quantity(o.confining_pressure, Dim::pressure, "--confining-pressure", true);
  if (!(p > 0)) throw InputError("--confining-pressure", "'" + o.confining_pressure + "': must be > 0");
  return std::make_unique<PressureSource>(std::move(src), p, o.confining_pressure);
}

corrections::SampleGeometry sample_geometry(const RunSourceOptions& o) {
  corrections::SampleGeometry g;
  auto length = [](const std::string& text, const char* option) {
    const double v = parse_quantity(text, Dim::length, option, true);
    if (!(v > 0)) throw InputError(option, "'" + text + "': must be > 0");
    return v;
  };
  if (!o.radius.empty() && !o.diameter.empty()) throw InputError("--radius", "give --radius or --diameter, not both");
  if (!o.radius.empty()) {
    g.radius = length(o.radius, "--radius");
    g.radius_label = "--radius " + o.radius;
  } else if (!o.diameter.empty()) {
    g.radius = 0.5 * length(o.diameter, "--diameter");
    g.radius_label = "--diameter " + o.diameter;
  }
  if (!o.volume.empty()) {
    g.volume = parse_quantity(o.volume, Dim::volume, "--volume", true);
    if (!(*g.volume > 0)) throw InputError("--volume", "'" + o.volume + "': must be > 0");
    g.volume_label = "--volume " + o.volume;
  }
  if (!o.height.empty()) {
    g.height = length(o.height, "--height");
    g.height_label = "--height " + o.height;
  }
  if (o.volume_from == "hull")
    g.convex_hull = true;
  else if (o.volume_from != "source")
    throw InputError("--volume-from", "'" + o.volume_from + "': expected source or hull");
  if (!o.mesh.empty()) {
    const double unit = readers::lammps_units(o.reader.units, "--units").length * o.reader.length_unit;
    auto series = std::make_shared<readers::MeshSeries>(
        std::vector<std::filesystem::path>(o.mesh.begin(), o.mesh.end()), unit, o.reader.axial_axis);
    g.mesh = [series](std::int64_t step) { return series->at_step(step); };
    g.mesh_label = series->label();
  }
  const int volumes = (g.radius ? 1 : 0) + (g.volume ? 1 : 0) + (g.mesh ? 1 : 0) + (g.convex_hull ? 1 : 0);
  if (volumes > 1)
    throw InputError("--volume-from",
                     "give one sample volume: --radius/--diameter, --volume, --mesh or --volume-from hull");
  return g;
}

corrections::AnalysisOptions analysis_options(const RunSourceOptions& o, const std::string& source_name) {
  corrections::AnalysisOptions ao;
  ao.geometry.sample = sample_geometry(o);
  ao.source_name = source_name;
  return ao;
}

std::vector<std::string> source_summary(const corrections::AnalysisReport& rep) {
  std::vector<std::string> out;
  for (const std::string& v : rep.volume_sources) out.push_back("sample volume: " + v);
  for (const std::string& h : rep.height_sources) out.push_back("sample height: " + h);
  out.push_back("confining pressure: " + rep.pressure_source);
  return out;
}

}  // namespace tx::cli
