#include "cli/source.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "core/run_io.hpp"
#include "readers/registry.hpp"
#include "readers/unit_system.hpp"

namespace tx::cli {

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
      "pair-columns", po::value(&ro.pair_columns), "roles of the pair local dump columns (see docs)")(
      "wall-columns", po::value(&ro.wall_columns), "roles of the wall local dump columns")(
      "wall-roles", po::value(&ro.wall_roles)->default_value("bottom,lateral,top")->notifier([](const std::string& r) {
        std::stringstream ss(r);
        for (std::string role; std::getline(ss, role, ',');)
          if (role != "bottom" && role != "top" && role != "lateral" && role != "ignore")
            throw InputError("--wall-roles", "unknown role '" + role + "' (known: bottom, top, lateral, ignore)");
      }),
      "role of each LIGGGHTS mesh: bottom, top, lateral")(
      "source-timestep", po::value(&ro.timestep)->default_value(0)->notifier([](double v) {
        if (!(std::isfinite(v) && v >= 0)) throw InputError("--source-timestep", std::to_string(v) + ": must be >= 0 (s)");
      }),
      "timestep of the source in s (0 = unknown)")(
      "length-unit", po::value(&ro.length_unit)->default_value(1.0)->notifier([](double v) {
        if (!(std::isfinite(v) && v > 0)) throw InputError("--length-unit", std::to_string(v) + ": must be > 0 (metres per unit)");
      }),
      "metres per length unit (unitless CSV)")(
      "axis", po::value(&ro.axial_axis)->notifier([](const std::string& a) {
        if (a != "x" && a != "y" && a != "z") throw InputError("--axis", "'" + a + "': expected x, y or z");
      }),
      "axial direction of the source: x, y or z (default: the source's own)")(
      "wall-normal-only", po::bool_switch(&ro.wall_normal_force_only),
      "use only the normal part of wall contact forces (LIGGGHTS local computes add a tangential damping term "
      "that frictionless walls never applied)");
}

bool is_run_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  return in.gcount() == 8 && std::string(sig, 8) == "\x89HDF\r\n\x1a\n";
}

std::unique_ptr<FrameSource> open_source(const std::vector<std::string>& paths, const readers::ReaderOptions& ro) {
  if (paths.empty()) throw InputError("", "no input given");
  if (paths.size() == 1 && ro.format.empty() && is_run_file(paths.front()))
    return std::make_unique<RunReader>(paths.front());
  std::vector<std::filesystem::path> p(paths.begin(), paths.end());
  return readers::open(p, ro);
}

}  // namespace tx::cli
