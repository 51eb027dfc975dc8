#include "readers/mesh_file.hpp"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>

#include "core/error.hpp"
#include "readers/axis.hpp"
#include "core/line_reader.hpp"

namespace tx::readers {
namespace {

namespace fs = std::filesystem;

/// Blank-separated tokens over the lines of a file, with the line of the last token.
class Tokens {
 public:
  explicit Tokens(const fs::path& p) : lr_(p) {}
  bool next(std::string_view& tok) {
    while (k_ >= toks_.size()) {
      std::string_view line;
      if (!lr_.next(line)) return false;
      line_.assign(line);
      split_blanks(line_, toks_);
      k_ = 0;
    }
    tok = toks_[k_++];
    return true;
  }
  std::string_view need(const char* what) {
    std::string_view t;
    if (!next(t))
      throw InputError(lr_.name() + ":" + std::to_string(lr_.line_number()), std::string("file ends before ") + what);
    return t;
  }
  double number(const char* what) { return parse_double(need(what), what, location()); }
  std::int64_t integer(const char* what) { return parse_int(need(what), what, location()); }
  std::string location() const { return lr_.location(); }
  /// The rest of the current line as one string (header lines of VTK).
  std::string rest_of_line() {
    std::string s;
    for (; k_ < toks_.size(); ++k_) s += (s.empty() ? "" : " ") + std::string(toks_[k_]);
    return s;
  }
  bool next_line(std::string& out) {
    std::string_view line;
    if (!lr_.next(line)) return false;
    out.assign(line);
    toks_.clear();
    k_ = 0;
    return true;
  }

 private:
  LineReader lr_;
  std::string line_;
  std::vector<std::string_view> toks_;
  std::size_t k_ = 0;
};

std::string lower(std::string_view s) {
  std::string o(s);
  for (char& c : o) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return o;
}

Matrix3X to_matrix(const std::vector<double>& xyz, double unit) {
  Matrix3X m(3, static_cast<Eigen::Index>(xyz.size() / 3));
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    for (int a = 0; a < 3; ++a) m(a, c) = xyz[static_cast<std::size_t>(3 * c + a)] * unit;
  return m;
}

Matrix3X read_stl_ascii(const fs::path& p, double unit) {
  Tokens t(p);
  std::vector<double> xyz;
  std::string_view tok;
  int in_loop = -1;  // vertices seen in the current loop, -1 outside
  while (t.next(tok)) {
    const std::string w = lower(tok);
    if (w == "outer") {
      if (lower(t.need("'loop'")) != "loop") throw InputError(t.location(), "STL: expected 'outer loop'");
      in_loop = 0;
    } else if (w == "vertex") {
      if (in_loop < 0) throw InputError(t.location(), "STL: 'vertex' outside an 'outer loop'");
      for (const char* c : {"vertex x", "vertex y", "vertex z"}) xyz.push_back(t.number(c));
      ++in_loop;
    } else if (w == "endloop") {
      if (in_loop != 3)
        throw InputError(t.location(), "STL: a facet loop has " + std::to_string(in_loop) + " vertices, expected 3");
      in_loop = -1;
    }
  }
  if (in_loop >= 0) throw InputError(t.location(), "STL: file ends inside a facet (cut file?)");
  if (xyz.empty()) throw InputError(p.string(), "STL: no facets");
  return to_matrix(xyz, unit);
}

Matrix3X read_stl_binary(const fs::path& p, double unit) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw InputError(p.string(), "cannot open for reading");
  char header[80];
  std::uint32_t n = 0;
  in.read(header, 80);
  in.read(reinterpret_cast<char*>(&n), 4);
  const auto size = fs::file_size(p);
  if (!in || size != 84 + 50ull * n)
    throw InputError(p.string(), "binary STL: " + std::to_string(size) + " bytes for " + std::to_string(n) +
                                     " triangles (expected 84 + 50 x count; cut file?)");
  std::vector<double> xyz;
  xyz.reserve(9ull * n);
  char rec[50];
  for (std::uint32_t t = 0; t < n; ++t) {
    in.read(rec, 50);
    for (int v = 0; v < 9; ++v) {
      float f;
      std::memcpy(&f, rec + 12 + 4 * v, 4);
      if (!std::isfinite(f))
        throw InputError(p.string(), "binary STL: triangle " + std::to_string(t) + ": not a finite coordinate");
      xyz.push_back(f);
    }
  }
  return to_matrix(xyz, unit);
}

Matrix3X read_vtk(const fs::path& p, double unit) {
  Tokens t(p);
  std::string line;
  t.next_line(line);  // "# vtk DataFile Version X.Y"
  const bool v5 = line.find("Version 5") != std::string::npos;
  t.next_line(line);  // title
  if (!t.next_line(line) || lower(std::string(trim(line))) != "ascii")
    throw InputError(t.location(), "VTK: only ASCII legacy files are read (got '" + line + "')");
  std::vector<double> pts;
  std::vector<std::int64_t> offsets, conn;
  std::string_view tok;
  while (t.next(tok)) {
    const std::string w = lower(tok);
    if (w == "dataset") {
      const std::string kind = lower(t.need("dataset type"));
      if (kind != "polydata") throw InputError(t.location(), "VTK: DATASET " + kind + ": expected POLYDATA");
    } else if (w == "points") {
      const std::int64_t n = t.integer("POINTS count");
      t.need("POINTS type");
      pts.reserve(static_cast<std::size_t>(3 * n));
      for (std::int64_t k = 0; k < 3 * n; ++k) pts.push_back(t.number("point coordinate"));
    } else if (w == "polygons") {
      const std::int64_t a = t.integer("POLYGONS count"), b = t.integer("POLYGONS size");
      if (v5) {
        // OFFSETS <type> a numbers, CONNECTIVITY <type> b numbers
        if (lower(t.need("OFFSETS")) != "offsets")
          throw InputError(t.location(), "VTK 5.1: expected OFFSETS after POLYGONS");
        t.need("OFFSETS type");
        for (std::int64_t k = 0; k < a; ++k) offsets.push_back(t.integer("offset"));
        if (lower(t.need("CONNECTIVITY")) != "connectivity")
          throw InputError(t.location(), "VTK 5.1: expected CONNECTIVITY");
        t.need("CONNECTIVITY type");
        for (std::int64_t k = 0; k < b; ++k) conn.push_back(t.integer("connectivity"));
      } else {
        offsets.push_back(0);
        std::int64_t used = 0;
        for (std::int64_t c = 0; c < a; ++c) {
          const std::int64_t k = t.integer("polygon size");
          for (std::int64_t i = 0; i < k; ++i) conn.push_back(t.integer("polygon vertex"));
          used += k + 1;
          offsets.push_back(static_cast<std::int64_t>(conn.size()));
        }
        if (used != b)
          throw InputError(t.location(),
                           "VTK: POLYGONS size " + std::to_string(b) + " but the rows hold " + std::to_string(used));
      }
      break;  // cell and point data follow: not needed
    }
  }
  if (pts.empty()) throw InputError(p.string(), "VTK: no POINTS");
  if (offsets.size() < 2) throw InputError(p.string(), "VTK: no POLYGONS");
  const auto npts = static_cast<std::int64_t>(pts.size() / 3);
  std::vector<double> xyz;
  for (std::size_t c = 0; c + 1 < offsets.size(); ++c) {
    const std::int64_t lo = offsets[c], hi = offsets[c + 1];
    if (lo < 0 || hi > static_cast<std::int64_t>(conn.size()) || hi - lo < 3)
      throw InputError(p.string(), "VTK: polygon " + std::to_string(c) + ": bad offsets " + std::to_string(lo) + ".." +
                                       std::to_string(hi));
    for (std::int64_t k = lo + 1; k + 1 < hi; ++k)  // fan
      for (std::int64_t v : {conn[static_cast<std::size_t>(lo)], conn[static_cast<std::size_t>(k)],
                             conn[static_cast<std::size_t>(k + 1)]}) {
        if (v < 0 || v >= npts)
          throw InputError(p.string(), "VTK: polygon " + std::to_string(c) + " uses point " + std::to_string(v) +
                                           " of " + std::to_string(npts));
        for (int a = 0; a < 3; ++a) xyz.push_back(pts[static_cast<std::size_t>(3 * v + a)]);
      }
  }
  return to_matrix(xyz, unit);
}

/// The last run of digits in a file name's stem (mesh_76000.vtk -> 76000), or -1.
std::int64_t step_in_name(const fs::path& p) {
  std::string s = p.filename().string();
  for (const char* ext : {".gz", ".stl", ".STL", ".vtk", ".VTK"})
    if (s.size() > std::strlen(ext) && s.compare(s.size() - std::strlen(ext), std::strlen(ext), ext) == 0)
      s.resize(s.size() - std::strlen(ext));
  std::size_t e = s.find_last_of("0123456789");
  if (e == std::string::npos) return -1;
  std::size_t b = e;
  while (b > 0 && std::isdigit(static_cast<unsigned char>(s[b - 1]))) --b;
  return std::stoll(s.substr(b, e - b + 1));
}

}  // namespace

Matrix3X read_mesh_triangles(const fs::path& path, double length_unit) {
  if (!fs::exists(path)) throw InputError(path.string(), "no such file");
  const std::string head = head_bytes(path, 512);
  std::string first = head.substr(0, head.find('\n'));
  if (first.rfind("# vtk DataFile", 0) == 0) return read_vtk(path, length_unit);
  const std::string low = lower(head);
  if (low.rfind("solid", 0) == 0 && low.find("facet") != std::string::npos) return read_stl_ascii(path, length_unit);
  if (!is_gzip(path) && fs::file_size(path) >= 84) return read_stl_binary(path, length_unit);
  throw InputError(path.string(),
                   "not a mesh file this version reads (ASCII or binary STL, legacy ASCII VTK POLYDATA)");
}

MeshSeries::MeshSeries(std::vector<fs::path> files, double length_unit, const std::string& axial_axis)
    : files_(std::move(files)), length_unit_(length_unit), axis_(axial_axis) {
  if (files_.empty()) throw InputError("--mesh", "no mesh file given");
  AxisPermutation(axis_, "--axis");  // validates
  if (files_.size() == 1) {
    single_ = rotated(read_mesh_triangles(files_.front(), length_unit_));
    return;
  }
  for (const fs::path& f : files_) {
    const std::int64_t step = step_in_name(f);
    if (step < 0)
      throw InputError(
          f.string(), "--mesh: several files are matched to frames by the step in their names; this one has no digits");
    if (!by_step_.emplace(step, f).second)
      throw InputError(f.string(), "--mesh: step " + std::to_string(step) + " also in " + by_step_.at(step).string());
    if (!fs::exists(f)) throw InputError(f.string(), "no such file");
  }
}

Matrix3X MeshSeries::rotated(Matrix3X m) const {
  AxisPermutation(axis_, "--axis").apply(m);
  return m;
}

Matrix3X MeshSeries::at_step(std::int64_t step) const {
  if (by_step_.empty()) return single_;
  auto it = by_step_.find(step);
  if (it == by_step_.end())
    throw InputError("--mesh", "no mesh file for step " + std::to_string(step) + " (the " +
                                   std::to_string(by_step_.size()) + " files cover steps " +
                                   std::to_string(by_step_.begin()->first) + " to " +
                                   std::to_string(by_step_.rbegin()->first) + ")");
  return rotated(read_mesh_triangles(it->second, length_unit_));
}

std::string MeshSeries::label() const {
  if (files_.size() == 1) return "--mesh " + files_.front().string();
  return "--mesh " + std::to_string(files_.size()) + " files " + files_.front().filename().string() + " ... " +
         files_.back().filename().string();
}

}  // namespace tx::readers
