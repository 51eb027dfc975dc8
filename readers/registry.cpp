#include "readers/registry.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <functional>
#include <memory>

#include "core/error.hpp"
#include "readers/generic_csv_reader.hpp"
#include "readers/lammps_dump_reader.hpp"
#include "readers/lammps_export_reader.hpp"
#include "core/line_reader.hpp"
#include "readers/triaxkit_run_reader.hpp"
#include "readers/yade_csv_reader.hpp"

namespace tx::readers {
namespace {

namespace fs = std::filesystem;

bool contains(std::string_view s, std::string_view p) { return s.find(p) != std::string_view::npos; }
bool ends_with(std::string_view s, std::string_view e) {
  return s.size() >= e.size() && s.substr(s.size() - e.size()) == e;
}

std::string_view first_line(std::string_view head) {
  std::size_t k = head.find('\n');
  std::string_view l = k == std::string_view::npos ? head : head.substr(0, k);
  if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
  return l;
}

/// A LAMMPS-style dump: the first item is TIMESTEP (or UNITS/TIME, which LAMMPS writes first).
bool is_dump(std::string_view head) {
  std::string_view l = trim(first_line(head));
  return l == "ITEM: TIMESTEP" || l == "ITEM: UNITS" || l == "ITEM: TIME";
}

/// LIGGGHTS 3.8 ends its column lines with a blank; LAMMPS does not (reference READMEs).
bool liggghts_columns(std::string_view head) {
  for (std::string_view tag : {"\nITEM: ATOMS ", "\nITEM: ENTRIES "}) {
    std::size_t k = head.find(tag);
    if (k == std::string_view::npos) continue;
    std::size_t e = head.find('\n', k + 1);
    if (e == std::string_view::npos) return false;
    std::string_view line = head.substr(k + 1, e - k - 1);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return !line.empty() && line.back() == ' ';
  }
  return false;
}

bool sniff_lammps(const fs::path& p) {
  if (fs::is_directory(p)) return false;
  std::string h = head_bytes(p);
  return is_dump(h) && !liggghts_columns(h);
}
bool sniff_liggghts(const fs::path& p) {
  if (fs::is_directory(p)) return false;
  std::string h = head_bytes(p);
  return is_dump(h) && liggghts_columns(h);
}
bool sniff_yade(const fs::path& p) {
  if (fs::is_directory(p)) {
    for (const fs::directory_entry& e : fs::directory_iterator(p))
      if (ends_with(e.path().filename().string(), "_yade.json")) return true;
    return false;
  }
  std::string n = p.filename().string();
  if (ends_with(n, "_yade.json")) return true;
  return ends_with(n, "_particles.csv.gz") || ends_with(n, "_particles.csv")
             ? first_line(head_bytes(p)).substr(0, 16) == "id,kind,radius,m"
             : false;
}
bool sniff_generic(const fs::path& p) {
  if (fs::is_directory(p)) return fs::exists(p / "grains.csv") || fs::exists(p / "grains.csv.gz");
  std::string h = head_bytes(p);
  std::string_view l = first_line(h);
  while (!l.empty() && l.front() == '#') {  // comment lines before the header
    h = h.substr(std::min(h.size(), l.size() + 1));
    l = first_line(h);
  }
  return contains(l, "step") && contains(l, "radius") && contains(l, ",");
}

bool sniff_lammps_export(const fs::path& p) { return is_lammps_export(p); }
std::unique_ptr<FrameSource> open_lammps_export(const std::vector<fs::path>& p, const ReaderOptions&) {
  if (p.size() != 1) throw InputError(p.front().string(), "a LAMMPS export folder is read on its own (one path)");
  return std::make_unique<LammpsExportSource>(p.front());
}
std::unique_ptr<FrameSource> open_lammps(const std::vector<fs::path>& p, const ReaderOptions& o) {
  return std::make_unique<LammpsDumpSource>(p, o, DumpFlavor::lammps);
}
std::unique_ptr<FrameSource> open_liggghts(const std::vector<fs::path>& p, const ReaderOptions& o) {
  return std::make_unique<LammpsDumpSource>(p, o, DumpFlavor::liggghts);
}
std::unique_ptr<FrameSource> open_yade(const std::vector<fs::path>& p, const ReaderOptions& o) {
  return std::make_unique<YadeCsvSource>(p, o);
}
std::unique_ptr<FrameSource> open_generic(const std::vector<fs::path>& p, const ReaderOptions& o) {
  return std::make_unique<GenericCsvSource>(p, o);
}

/// The reader options a user can set, by their command-line names, and whether `o` sets each
/// (differs from the default). A format that does not read an option refuses it rather than
/// ignoring it silently.
std::vector<std::pair<std::string_view, bool>> options_set(const ReaderOptions& o) {
  const ReaderOptions d;
  return {{"--units", o.units != d.units},
          {"--length-unit", o.length_unit != d.length_unit},
          {"--source-timestep", o.timestep != d.timestep},
          {"--pairs", !o.pair_files.empty()},
          {"--walls", !o.wall_files.empty()},
          {"--pair-columns", !o.pair_columns.empty()},
          {"--wall-columns", !o.wall_columns.empty()},
          {"--wall-roles", o.wall_roles != d.wall_roles},
          {"--wall-normal-only", o.wall_normal_force_only != d.wall_normal_force_only},
          {"--platens", !o.platen_file.empty()},
          {"--platen-columns", !o.platen_columns.empty()},
          {"atom_force_columns", !o.atom_force_columns.empty()},
          {"--axis", o.axial_axis != d.axial_axis}};
}

const std::vector<std::string_view> kDumpOptions{
    "--units",      "--source-timestep",  "--pairs",   "--walls",          "--pair-columns",     "--wall-columns",
    "--wall-roles", "--wall-normal-only", "--platens", "--platen-columns", "atom_force_columns", "--axis"};

struct Entry {
  FormatInfo info;
  bool (*sniff)(const fs::path&);
  std::unique_ptr<FrameSource> (*open)(const std::vector<fs::path>&, const ReaderOptions&);
  std::vector<std::string_view> reads;  ///< the options of options_set() this format uses
  std::string_view why_not = "";        ///< why the others mean nothing to it
};

/// Refuses an option the format would ignore, naming it and the format.
void check_options_used(const Entry& e, const ReaderOptions& o) {
  for (const auto& [name, set] : options_set(o)) {
    if (!set || std::find(e.reads.begin(), e.reads.end(), name) != e.reads.end()) continue;
    throw InputError(std::string(name), "not used by the " + std::string(e.info.name) + " format" +
                                            (e.why_not.empty() ? "" : " (" + std::string(e.why_not) + ")") +
                                            "; leave it out");
  }
}

// One row per format (explicit table: no self-registering statics).
const std::vector<Entry>& registry() {
  static const std::vector<Entry> r{
      {{"lammps_export", "a `triaxkit export lammps` folder after its LAMMPS run (triaxkit-lammps.toml + out/ dumps)"},
       sniff_lammps_export,
       open_lammps_export,
       {},
       "the export folder's triaxkit-lammps.toml says how to read its dumps"},
      {{"lammps_dump", "LAMMPS dump custom atoms (+ dump local contacts via pair_files), plain or gzip"},
       sniff_lammps,
       open_lammps,
       kDumpOptions,
       "LAMMPS dumps carry their units style (--units)"},
      {{"liggghts_dump", "LIGGGHTS dump custom atoms (+ pair/gran/local, wall/gran/local dumps), plain or gzip"},
       sniff_liggghts,
       open_liggghts,
       kDumpOptions,
       "LIGGGHTS dumps carry their units style (--units)"},
      {{"yade_csv", "YADE CSV export (<tag>_yade.json + <tag>_*.csv.gz; a case directory)"},
       sniff_yade,
       open_yade,
       {"--source-timestep", "--axis"},
       "a YADE export is in SI units and carries its contacts and walls"},
      {{"generic_csv", "generic CSV tables grains.csv (+ contacts.csv), docs/generic-csv.md"},
       sniff_generic,
       open_generic,
       {"--source-timestep", "--length-unit"},
       "its contacts are contacts.csv beside grains.csv, docs/generic-csv.md"},
      {{"triaxkit_run", "a triaxkit HDF5 run (simulate / convert output, docs/run-format.md)"},
       is_hdf5_file,
       open_triaxkit_run,
       {},
       "a triaxkit HDF5 run carries its contacts, walls, units, axis and timestep"},
  };
  return r;
}

std::string format_list() {
  std::string s;
  for (const Entry& e : registry()) s += (s.empty() ? "" : ", ") + std::string(e.info.name);
  return s;
}

}  // namespace

std::vector<FormatInfo> known_formats() {
  std::vector<FormatInfo> v;
  for (const Entry& e : registry()) v.push_back(e.info);
  return v;
}

/// Exists and can be read: the reason named before any sniffer reads it.
static void require_readable(const fs::path& path) {
  if (path.empty()) throw InputError("input", "an empty file name");
  if (!fs::exists(path)) throw InputError(path.string(), "no such file or directory");
  if (::access(path.c_str(), fs::is_directory(path) ? R_OK | X_OK : R_OK) != 0)
    throw InputError(path.string(), std::string("cannot read: ") + std::strerror(errno));
}

std::string sniff_format(const fs::path& path) {
  require_readable(path);
  if (fs::is_regular_file(path) && fs::file_size(path) == 0) throw InputError(path.string(), "empty file");
  for (const Entry& e : registry())
    if (e.sniff(path)) return std::string(e.info.name);
  if (fs::is_directory(path))
    throw InputError(path.string(),
                     "a folder without a known export (grains.csv: generic_csv; <tag>_yade.json: yade_csv)");
  throw InputError(path.string(), "cannot tell the format from the header (known formats: " + format_list() +
                                      "); give the format (--format)");
}

std::unique_ptr<FrameSource> open(const std::vector<fs::path>& paths, const ReaderOptions& opts) {
  if (paths.empty()) throw InputError("", "no input paths given");
  std::string fmt = opts.format.empty() ? sniff_format(paths.front()) : opts.format;
  for (const Entry& e : registry())
    if (e.info.name == fmt) {
      for (const fs::path& p : paths) require_readable(p);
      for (const fs::path& p : opts.pair_files) require_readable(p);
      for (const fs::path& p : opts.wall_files) require_readable(p);
      check_options_used(e, opts);
      return e.open(paths, opts);
    }
  throw InputError("format", "unknown format '" + fmt + "' (known formats: " + format_list() + ")");
}

std::size_t convert(FrameSource& src, const fs::path& out, const RunWriterOptions& wopts) {
  RunWriterOptions o = wopts;
  o.resumable = false;  // a conversion is redone, not continued
  RunWriter sink(out, o);
  return copy_frames(src, sink);  // a failed conversion leaves nothing behind (no .partial)
}

}  // namespace tx::readers
