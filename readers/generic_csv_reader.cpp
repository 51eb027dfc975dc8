#include "readers/generic_csv_reader.hpp"

#include <cmath>
#include <unordered_map>

#include "core/error.hpp"
#include "core/units.hpp"
#include "readers/csv_table.hpp"

namespace tx::readers {
namespace {

namespace fs = std::filesystem;

fs::path existing(const fs::path& base) {
  if (fs::exists(base)) return base;
  fs::path gz = base.string() + ".gz";
  if (fs::exists(gz)) return gz;
  return {};
}

/// SI factor of column k of t (its "[unit]" or the default for its dimension).
double factor(const CsvTable& t, int k, Dim dim, double dflt) {
  if (k < 0) return dflt;
  const std::string& u = t.unit(k);
  if (u.empty()) return dflt;
  if (dim == Dim::rate && u == "rad/s") return 1.0;
  return parse_quantity("1 " + u, dim, t.file() + ":1: column '" + t.names()[static_cast<std::size_t>(k)] + "'", true);
}

struct Vec3Cols {
  int c[3] = {-1, -1, -1};
  double f = 1;
  bool present() const { return c[0] >= 0; }
};

Vec3Cols vec_cols(const CsvTable& t, const char* a, const char* b, const char* c, Dim dim, double dflt, bool required) {
  Vec3Cols v;
  v.c[0] = t.column(a);
  v.c[1] = t.column(b);
  v.c[2] = t.column(c);
  int n = (v.c[0] >= 0) + (v.c[1] >= 0) + (v.c[2] >= 0);
  if (n == 0 && !required) return v;
  if (n != 3)
    throw InputError(t.file() + ":1", std::string("header: columns '") + a + "', '" + b + "', '" + c +
                                          "' must all be present" + (required ? "" : " or all absent"));
  v.f = factor(t, v.c[0], dim, dflt);
  for (int k = 1; k < 3; ++k)
    if (factor(t, v.c[k], dim, dflt) != v.f)
      throw InputError(t.file() + ":1",
                       std::string("header: columns '") + a + "', '" + b + "', '" + c + "' have different units");
  return v;
}

}  // namespace

struct GenericCsvSource::Impl {
  ReaderOptions opts;
  RunMeta meta;
  std::unique_ptr<CsvTable> grains, contacts;
  bool g_row = false, c_row = false;
  std::int64_t last_step = 0;
  bool started = false;
  // grains columns
  int c_step = -1, c_time = -1, c_id = -1, c_r = -1, c_m = -1;
  double f_time = 1, f_r = 1, f_m = 1;
  Vec3Cols x, v, w, res;
  // contacts columns
  int k_step = -1, k_group = -1, k_body = -1, k_other = -1;
  Vec3Cols kf, kp, kb;

  void init() {
    CsvTable& t = *grains;
    const double L = opts.length_unit;
    if (!(L > 0)) throw InputError("length_unit", "must be > 0");
    c_step = t.require("step", "frame of each row");
    c_id = t.require("id", "grain id");
    c_r = t.require("radius", "grain radius");
    c_time = t.column("time");
    c_m = t.column("mass");
    f_time = factor(t, c_time, Dim::time, 1);
    f_r = factor(t, c_r, Dim::length, L);
    f_m = factor(t, c_m, Dim::mass, 1);
    x = vec_cols(t, "x", "y", "z", Dim::length, L, true);
    v = vec_cols(t, "vx", "vy", "vz", Dim::velocity, L, false);
    w = vec_cols(t, "wx", "wy", "wz", Dim::rate, 1, false);
    res = vec_cols(t, "fx", "fy", "fz", Dim::force, 1, false);
    g_row = t.next();
    if (!g_row) throw InputError(t.file(), "no data rows");
    if (contacts) {
      CsvTable& c = *contacts;
      k_step = c.require("step");
      k_group = c.require("group", "force group 1-3 or its name");
      k_body = c.require("body", "grain id the force acts on");
      k_other = c.require("other", "grain id (group 3) or platen 0/1 (group 1) exerting it");
      kf = vec_cols(c, "fx", "fy", "fz", Dim::force, 1, true);
      kp = vec_cols(c, "px", "py", "pz", Dim::length, L, true);
      kb = vec_cols(c, "bx", "by", "bz", Dim::length, L, false);
      c_row = c.next();
    }
    meta.producer = "generic_csv";
    meta.lateral_boundary = "unknown";
    meta.timestep = opts.timestep;
    std::string cols;
    for (const std::string& n : t.names()) cols += (cols.empty() ? "" : " ") + n;
    meta.provenance["source_format"] = "generic_csv";
    meta.provenance["grain_columns"] = cols;
    meta.provenance["length_unit_m"] = format_number(L);
    meta.provenance["source_files"] = t.file() + (contacts ? ";" + contacts->file() : "");
  }

  std::optional<Frame> next() {
    if (!g_row) {
      if (c_row)
        throw InputError(contacts->location(), "contacts of step " + std::to_string(contacts->integer(k_step)) +
                                                   " after the last grain frame");
      return std::nullopt;
    }
    Frame f;
    std::unordered_map<std::int64_t, std::int64_t> index;  // grain id -> column
    read_grains(f, index);
    if (contacts) read_contacts(f, index);
    return f;
  }

  /// The grain rows of the next step.
  void read_grains(Frame& f, std::unordered_map<std::int64_t, std::int64_t>& index) {
    CsvTable& t = *grains;
    f.step = t.integer(c_step);
    if (started && f.step <= last_step)
      throw InputError(t.location(), "column 'step': " + std::to_string(f.step) + " after " +
                                         std::to_string(last_step) + " (rows must be sorted by step)");
    started = true;
    last_step = f.step;
    f.time = c_time >= 0 ? t.number(c_time) * f_time : f.step * opts.timestep;
    std::vector<double> pos, vel, ang, rf, rad, mass;
    IndexVector ids;
    while (g_row && t.integer(c_step) == f.step) {
      std::int64_t id = t.integer(c_id);
      if (!index.emplace(id, static_cast<std::int64_t>(ids.size())).second)
        throw InputError(t.location(),
                         "column 'id': grain " + std::to_string(id) + " twice in step " + std::to_string(f.step));
      ids.push_back(id);
      for (int a = 0; a < 3; ++a) {
        pos.push_back(t.number(x.c[a]) * x.f);
        if (v.present()) vel.push_back(t.number(v.c[a]) * v.f);
        if (w.present()) ang.push_back(t.number(w.c[a]) * w.f);
        if (res.present()) rf.push_back(t.number(res.c[a]) * res.f);
      }
      double r = t.number(c_r) * f_r;
      if (!(r > 0)) throw InputError(t.location(), "column 'radius': must be > 0");
      rad.push_back(r);
      if (c_m >= 0) {
        double m = t.number(c_m) * f_m;
        if (!(m > 0)) throw InputError(t.location(), "column 'mass': must be > 0");
        mass.push_back(m);
      }
      if (c_time >= 0 && t.number(c_time) * f_time != f.time)
        throw InputError(t.location(), "column 'time': differs from the first row of step " + std::to_string(f.step));
      g_row = t.next();
    }
    const Eigen::Index n = static_cast<Eigen::Index>(ids.size());
    GrainState& g = f.grains;
    g.position = Eigen::Map<Eigen::Matrix3Xd>(pos.data(), 3, n);
    g.velocity = Eigen::Map<Eigen::Matrix3Xd>(vel.data(), 3, v.present() ? n : 0);
    g.angular_velocity = Eigen::Map<Eigen::Matrix3Xd>(ang.data(), 3, w.present() ? n : 0);
    g.radius = Eigen::Map<Eigen::VectorXd>(rad.data(), n);
    g.mass = Eigen::Map<Eigen::VectorXd>(mass.data(), c_m >= 0 ? n : 0);
    g.id = ids;
    if (res.present()) f.grain_resultant = Eigen::Map<Eigen::Matrix3Xd>(rf.data(), 3, n);
  }

  /// The force group of the current contact row: 1-3 or a group's name.
  ForceGroup contact_group() const {
    const CsvTable& c = *contacts;
    std::string_view gt = c.text(k_group);
    ForceGroup grp;
    double gv;
    if (try_parse_double(gt, gv)) {
      if (gv != 1 && gv != 2 && gv != 3)
        throw InputError(c.location(), "column 'group': expected 1, 2 or 3, got '" + std::string(gt) + "'");
      grp = static_cast<ForceGroup>(static_cast<int>(gv));
    } else {
      try {
        grp = group_from_name(gt);
      } catch (const InputError& e) {
        throw InputError(c.location(), "column 'group': " + e.message());
      }
      if (static_cast<int>(grp) > 3)
        throw InputError(c.location(), "column 'group': only groups 1-3 in the generic layout");
    }
    return grp;
  }

  /// The contact rows of step f.step, into groups 1-3.
  void read_contacts(Frame& f, const std::unordered_map<std::int64_t, std::int64_t>& index) {
    CsvTable& c = *contacts;
    const GrainState& g = f.grains;
    struct Acc {
      std::vector<double> f, p, b;
      IndexVector body, other;
    };
    std::map<ForceGroup, Acc> acc;
    // The file's groups are present in every frame that has grains (possibly empty).
    acc[ForceGroup::grain_grain];
    while (c_row) {
      std::int64_t s = c.integer(k_step);
      if (s < f.step)
        throw InputError(c.location(), "column 'step': contacts of step " + std::to_string(s) +
                                           " have no grain frame (or rows not sorted)");
      if (s > f.step) break;
      const ForceGroup grp = contact_group();
      Acc& a = acc[grp];
      std::int64_t bid = c.integer(k_body), oid = c.integer(k_other);
      auto it = index.find(bid);
      if (it == index.end())
        throw InputError(c.location(),
                         "column 'body': grain " + std::to_string(bid) + " not in step " + std::to_string(f.step));
      std::int64_t bi = it->second, oi = oid;
      if (grp == ForceGroup::grain_grain) {
        auto jt = index.find(oid);
        if (jt == index.end())
          throw InputError(c.location(),
                           "column 'other': grain " + std::to_string(oid) + " not in step " + std::to_string(f.step));
        if (oid == bid)
          throw InputError(c.location(), "column 'other': contact of grain " + std::to_string(bid) + " with itself");
        oi = jt->second;
      } else if (grp == ForceGroup::platen_grain && oid != 0 && oid != 1) {
        throw InputError(c.location(),
                         "column 'other': platen must be 0 (bottom) or 1 (top), got " + std::to_string(oid));
      }
      a.body.push_back(bi);
      a.other.push_back(oi);
      for (int k = 0; k < 3; ++k) {
        a.f.push_back(c.number(kf.c[k]) * kf.f);
        a.p.push_back(c.number(kp.c[k]) * kp.f);
        if (grp == ForceGroup::grain_grain)
          a.b.push_back(kb.present() ? c.number(kb.c[k]) * kb.f : g.position(k, oi) - g.position(k, bi));
      }
      c_row = c.next();
    }
    for (auto& [grp, a] : acc) {
      ForceSet s;
      const Eigen::Index m = static_cast<Eigen::Index>(a.body.size());
      s.force = Eigen::Map<Eigen::Matrix3Xd>(a.f.data(), 3, m);
      s.point = Eigen::Map<Eigen::Matrix3Xd>(a.p.data(), 3, m);
      s.branch = Eigen::Map<Eigen::Matrix3Xd>(a.b.data(), 3, grp == ForceGroup::grain_grain ? m : 0);
      s.body = a.body;
      s.other = a.other;
      f.groups[grp] = std::move(s);
    }
  }
};

GenericCsvSource::GenericCsvSource(const std::vector<fs::path>& paths, const ReaderOptions& opts)
    : impl_(std::make_unique<Impl>()) {
  impl_->opts = opts;
  fs::path g, c;
  if (paths.size() == 1 && fs::is_directory(paths[0])) {
    g = existing(paths[0] / "grains.csv");
    c = existing(paths[0] / "contacts.csv");
    if (g.empty()) throw InputError(paths[0].string(), "generic_csv: no grains.csv[.gz] in this directory");
  } else if (paths.size() == 1) {
    g = paths[0];
    std::string n = g.filename().string();
    std::size_t k = n.find("grains");
    if (k != std::string::npos) {
      fs::path cand = g.parent_path() / (n.substr(0, k) + "contacts" + n.substr(k + 6));
      if (fs::exists(cand)) c = cand;
    }
  } else if (paths.size() == 2) {
    g = paths[0];
    c = paths[1];
  } else {
    throw InputError("", "generic_csv: give a directory, a grains file, or a grains and a contacts file");
  }
  impl_->grains = std::make_unique<CsvTable>(g);
  if (!c.empty()) impl_->contacts = std::make_unique<CsvTable>(c);
  impl_->meta.name = g.parent_path().filename().string();
  impl_->init();
}

GenericCsvSource::GenericCsvSource(std::unique_ptr<LineReader> grains, std::unique_ptr<LineReader> contacts,
                                   const ReaderOptions& opts)
    : impl_(std::make_unique<Impl>()) {
  impl_->opts = opts;
  impl_->grains = std::make_unique<CsvTable>(std::move(grains));
  if (contacts) impl_->contacts = std::make_unique<CsvTable>(std::move(contacts));
  impl_->init();
}

GenericCsvSource::~GenericCsvSource() = default;
const RunMeta& GenericCsvSource::meta() const { return impl_->meta; }
std::optional<Frame> GenericCsvSource::next() { return impl_->next(); }

}  // namespace tx::readers
