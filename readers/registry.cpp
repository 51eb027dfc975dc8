#include "readers/registry.hpp"

#include <unistd.h>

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

struct Entry {
  FormatInfo info;
  bool (*sniff)(const fs::path&);
  std::unique_ptr<FrameSource> (*open)(const std::vector<fs::path>&, const ReaderOptions&);
};

// One row per format (explicit table: no self-registering statics).
const std::vector<Entry>& registry() {
  static const std::vector<Entry> r{
      {{"lammps_export", "a `triaxkit export lammps` folder after its LAMMPS run (triaxkit-lammps.toml + out/ dumps)"},
       sniff_lammps_export,
       open_lammps_export},
      {{"lammps_dump", "LAMMPS dump custom atoms (+ dump local contacts via pair_files), plain or gzip"},
       sniff_lammps,
       open_lammps},
      {{"liggghts_dump", "LIGGGHTS dump custom atoms (+ pair/gran/local, wall/gran/local dumps), plain or gzip"},
       sniff_liggghts,
       open_liggghts},
      {{"yade_csv", "YADE CSV export (<tag>_yade.json + <tag>_*.csv.gz; a case directory)"}, sniff_yade, open_yade},
      {{"generic_csv", "generic CSV tables grains.csv (+ contacts.csv), docs/generic-csv.md"},
       sniff_generic,
       open_generic},
      {{"triaxkit_run", "a triaxkit HDF5 run (simulate / convert output, docs/run-format.md)"},
       is_hdf5_file,
       open_triaxkit_run},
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
