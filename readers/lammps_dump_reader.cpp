#include "readers/lammps_dump_reader.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <sstream>
#include <unordered_map>

#include "core/error.hpp"
#include "readers/axis.hpp"
#include "core/line_reader.hpp"
#include "readers/unit_system.hpp"

namespace tx::readers {
namespace {

const std::vector<std::string>& known_roles() {
  static const std::vector<std::string> k{"-",  "id1",  "id2",   "x1",       "y1",   "z1",    "x2",  "y2",  "z2",
                                          "fx", "fy",   "fz",    "fnx",      "fny",  "fnz",   "ftx", "fty", "ftz",
                                          "rx", "ry",   "rz",    "cpx",      "cpy",  "cpz",   "wx",  "wy",  "wz",
                                          "id", "mesh", "facet", "periodic", "dist", "delta", "fn",  "ft",  "area"};
  return k;
}

/// Role -> column index of a local dump.
struct Layout {
  std::map<std::string, int> col;
  int operator[](const std::string& role) const {
    auto it = col.find(role);
    return it == col.end() ? -1 : it->second;
  }
  bool has(const std::string& role) const { return col.count(role) != 0; }
  bool has3(const std::string& p) const { return has(p + "x") && has(p + "y") && has(p + "z"); }
  bool has_xyz(const std::string& s) const { return has("x" + s) && has("y" + s) && has("z" + s); }
};

Layout parse_layout(const std::string& spec, const DumpFrame& d, const std::string& option) {
  std::vector<std::string_view> roles;
  split_blanks(spec, roles);
  const std::string loc = d.header_location();
  if (roles.size() != d.columns.size())
    throw InputError(loc, option + ": the layout '" + spec + "' has " + std::to_string(roles.size()) +
                              " roles, the dump has " + std::to_string(d.columns.size()) + " columns (give " + option +
                              " for this dump)");
  Layout l;
  for (std::size_t k = 0; k < roles.size(); ++k) {
    std::string r(roles[k]);
    const std::vector<std::string>& kn = known_roles();
    if (std::find(kn.begin(), kn.end(), r) == kn.end()) {
      std::string list;
      for (const std::string& s : kn) list += (list.empty() ? "" : " ") + s;
      throw InputError(loc, option + ": unknown role '" + r + "' (known: " + list + ")");
    }
    if (r == "-") continue;
    if (l.has(r)) throw InputError(loc, option + ": role '" + r + "' given twice");
    l.col[r] = static_cast<int>(k);
  }
  return l;
}

/// atom id -> index in the frame.
class IdIndex {
 public:
  void build(const IndexVector& ids, const std::string& loc_prefix) {
    dense_.clear();
    sparse_.clear();
    std::int64_t mx = 0;
    bool ok = true;
    for (std::int64_t id : ids) {
      if (id < 0) ok = false;
      mx = std::max(mx, id);
    }
    if (ok && mx < 4 * static_cast<std::int64_t>(ids.size()) + 1024) {
      dense_.assign(static_cast<std::size_t>(mx) + 1, -1);
      for (std::size_t k = 0; k < ids.size(); ++k) {
        std::int64_t& slot = dense_[static_cast<std::size_t>(ids[k])];
        if (slot >= 0)
          throw InputError(loc_prefix,
                           "column 'id': atom id " + std::to_string(ids[k]) + " appears twice in one frame");
        slot = static_cast<std::int64_t>(k);
      }
    } else {
      for (std::size_t k = 0; k < ids.size(); ++k)
        if (!sparse_.emplace(ids[k], static_cast<std::int64_t>(k)).second)
          throw InputError(loc_prefix,
                           "column 'id': atom id " + std::to_string(ids[k]) + " appears twice in one frame");
    }
  }
  std::int64_t find(std::int64_t id) const {
    if (!dense_.empty() || sparse_.empty()) {
      if (id < 0 || static_cast<std::size_t>(id) >= dense_.size()) return -1;
      return dense_[static_cast<std::size_t>(id)];
    }
    auto it = sparse_.find(id);
    return it == sparse_.end() ? -1 : it->second;
  }

 private:
  std::vector<std::int64_t> dense_;
  std::unordered_map<std::int64_t, std::int64_t> sparse_;
};

UnitSystem units_for(const DumpFrame& d, const ReaderOptions& opts) {
  if (!d.units.empty() && d.units != opts.units && opts.units != "si")
    throw InputError(d.header_location(),
                     "ITEM: UNITS says '" + d.units + "', but units = '" + opts.units + "' was given");
  return lammps_units(d.units.empty() ? opts.units : d.units, d.header_location());
}

int require(const DumpFrame& d, std::initializer_list<const char*> names, const char* what) {
  for (const char* n : names) {
    int c = d.column(n);
    if (c >= 0) return c;
  }
  std::string list;
  for (const char* n : names) list += (list.empty() ? "'" : ", '") + std::string(n) + "'";
  throw InputError(d.header_location(), std::string("ITEM: ATOMS: missing column ") + list + " (" + what + ")");
}

/// Columns of a vector quantity (all three or none).
bool vector_columns(const DumpFrame& d, const char* a, const char* b, const char* c, int out[3]) {
  out[0] = d.column(a);
  out[1] = d.column(b);
  out[2] = d.column(c);
  int n = (out[0] >= 0) + (out[1] >= 0) + (out[2] >= 0);
  if (n == 0) return false;
  if (n != 3)
    throw InputError(d.header_location(),
                     std::string("ITEM: ATOMS: has some of '") + a + "', '" + b + "', '" + c + "' but not all three");
  return true;
}

/// Platen positions and forces per step from a `fix print` table (ReaderOptions::platen_file).
struct PlatenRow {
  double zbot = NAN, ztop = NAN;
  Eigen::Vector3d fbot = Eigen::Vector3d::Constant(NAN), ftop = Eigen::Vector3d::Constant(NAN);
};

std::map<std::int64_t, PlatenRow> read_platen_table(const std::filesystem::path& path, const std::string& spec_in,
                                                    std::string& spec_used) {
  spec_used = spec_in.empty() ? kPlatenColumns : spec_in;
  std::vector<std::string_view> roles;
  split_blanks(spec_used, roles);
  static const char* const known[] = {"-", "step", "zbot", "ztop", "fbx", "fby", "fbz", "ftx", "fty", "ftz"};
  std::map<std::string, int> col;
  for (std::size_t k = 0; k < roles.size(); ++k) {
    const std::string r(roles[k]);
    if (std::find(std::begin(known), std::end(known), r) == std::end(known))
      throw InputError("--platen-columns",
                       "unknown role '" + r + "' (known: step zbot ztop fbx fby fbz ftx fty ftz -)");
    if (r == "-") continue;
    if (!col.emplace(r, static_cast<int>(k)).second)
      throw InputError("--platen-columns", "role '" + r + "' given twice");
  }
  if (!col.count("step")) throw InputError("--platen-columns", "the role step is required");
  if (!col.count("zbot") && !col.count("ztop")) throw InputError("--platen-columns", "needs zbot or ztop");
  LineReader lr(path);
  std::map<std::int64_t, PlatenRow> rows;
  std::string_view line;
  std::vector<std::string_view> f;
  auto get = [&](const char* role, double& out) {
    auto it = col.find(role);
    if (it != col.end()) out = parse_double(f[static_cast<std::size_t>(it->second)], role, lr.location());
  };
  while (lr.next(line)) {
    const std::string_view t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    split_blanks(t, f);
    if (f.size() != roles.size())
      throw InputError(lr.location(), "expected " + std::to_string(roles.size()) + " columns (--platen-columns '" +
                                          spec_used + "'), got " + std::to_string(f.size()));
    PlatenRow r;
    const std::int64_t step = parse_int(f[static_cast<std::size_t>(col.at("step"))], "step", lr.location());
    get("zbot", r.zbot);
    get("ztop", r.ztop);
    const char* fb[3] = {"fbx", "fby", "fbz"};
    const char* ft[3] = {"ftx", "fty", "ftz"};
    for (int a = 0; a < 3; ++a) {
      get(fb[a], r.fbot(a));
      get(ft[a], r.ftop(a));
    }
    if (!rows.emplace(step, r).second) throw InputError(lr.location(), "step " + std::to_string(step) + " given twice");
  }
  if (rows.empty()) throw InputError(path.string(), "no rows (platen table)");
  return rows;
}

double min_image(double dx, double len, bool periodic) {
  if (!periodic || len <= 0) return dx;
  return dx - len * std::round(dx / len);
}

}  // namespace

void atoms_to_frame(const DumpFrame& d, const ReaderOptions& opts, Frame& out) {
  if (d.local)
    throw InputError(d.header_location(), "expected an atom dump (ITEM: ATOMS), got a local dump (ITEM: ENTRIES)");
  const UnitSystem u = units_for(d, opts);
  const std::size_t n = d.rows;
  if (n == 0) throw InputError(d.header_location(), "ITEM: NUMBER OF ATOMS is 0: a frame without grains");
  const int cid = require(d, {"id"}, "atom ids");
  int cx[3];
  double scale_lo[3] = {0, 0, 0}, scale_len[3] = {1, 1, 1};
  bool scaled = false;
  if (!vector_columns(d, "x", "y", "z", cx) && !vector_columns(d, "xu", "yu", "zu", cx)) {
    if (!vector_columns(d, "xs", "ys", "zs", cx) && !vector_columns(d, "xsu", "ysu", "zsu", cx))
      throw InputError(d.header_location(), "ITEM: ATOMS: missing position columns 'x y z' (or xu/xs/xsu)");
    if (d.tilt) throw InputError(d.header_location(), "scaled positions (xs) in a triclinic box are not supported");
    scaled = true;
    for (int k = 0; k < 3; ++k) {
      scale_lo[k] = d.box[2 * k];
      scale_len[k] = d.box[2 * k + 1] - d.box[2 * k];
    }
  }
  int cr = d.column("radius");
  double rfac = 1.0;
  if (cr < 0) {
    cr = require(d, {"radius", "diameter"}, "grain size");
    rfac = 0.5;
  }
  int cv[3], cf[3], cw[3];
  bool has_v = vector_columns(d, "vx", "vy", "vz", cv);
  bool has_f;
  if (opts.atom_force_columns.empty()) {
    has_f = vector_columns(d, "fx", "fy", "fz", cf);
  } else {
    std::vector<std::string_view> names;
    split_blanks(opts.atom_force_columns, names);
    if (names.size() != 3)
      throw InputError("atom_force_columns", "'" + opts.atom_force_columns + "': expected three column names");
    for (int a = 0; a < 3; ++a) {
      cf[a] = d.column(names[static_cast<std::size_t>(a)]);
      if (cf[a] < 0)
        throw InputError(d.header_location(), "ITEM: ATOMS: missing column '" +
                                                  std::string(names[static_cast<std::size_t>(a)]) +
                                                  "' (atom_force_columns)");
    }
    has_f = true;
  }
  bool has_w = vector_columns(d, "omegax", "omegay", "omegaz", cw);
  int cm = d.column("mass");

  GrainState& g = out.grains;
  g.position.resize(3, static_cast<Eigen::Index>(n));
  g.velocity.resize(3, has_v ? static_cast<Eigen::Index>(n) : 0);
  g.angular_velocity.resize(3, has_w ? static_cast<Eigen::Index>(n) : 0);
  g.radius.resize(static_cast<Eigen::Index>(n));
  g.mass.resize(cm >= 0 ? static_cast<Eigen::Index>(n) : 0);
  g.id.resize(n);
  Matrix3X resultant(3, has_f ? static_cast<Eigen::Index>(n) : 0);
  for (std::size_t r = 0; r < n; ++r) {
    const Eigen::Index k = static_cast<Eigen::Index>(r);
    double idv = d.at(r, static_cast<std::size_t>(cid));
    if (idv != std::floor(idv) || std::fabs(idv) > 9e15)
      throw InputError(d.row_location(r), "column 'id': expected an integer");
    g.id[r] = static_cast<std::int64_t>(idv);
    for (int a = 0; a < 3; ++a) {
      double x = d.at(r, static_cast<std::size_t>(cx[a]));
      if (scaled) x = scale_lo[a] + x * scale_len[a];
      g.position(a, k) = x * u.length;
      if (has_v) g.velocity(a, k) = d.at(r, static_cast<std::size_t>(cv[a])) * u.velocity();
      if (has_f) resultant(a, k) = d.at(r, static_cast<std::size_t>(cf[a])) * u.force;
      if (has_w) g.angular_velocity(a, k) = d.at(r, static_cast<std::size_t>(cw[a])) * u.angular_velocity();
    }
    double rad = d.at(r, static_cast<std::size_t>(cr)) * rfac * u.length;
    if (!(rad > 0))
      throw InputError(d.row_location(r), "column '" + d.columns[static_cast<std::size_t>(cr)] + "': must be > 0");
    g.radius(k) = rad;
    if (cm >= 0) {
      double m = d.at(r, static_cast<std::size_t>(cm)) * u.mass;
      if (!(m > 0)) throw InputError(d.row_location(r), "column 'mass': must be > 0");
      g.mass(k) = m;
    }
  }
  if (has_f)
    out.grain_resultant = std::move(resultant);
  else
    out.grain_resultant.reset();
  out.step = d.step;
  out.time = d.time ? *d.time * u.time : out.step * opts.timestep;
  static const char* kBox[6] = {"box_xlo", "box_xhi", "box_ylo", "box_yhi", "box_zlo", "box_zhi"};
  for (int k = 0; k < 6; ++k) out.scalars[kBox[k]] = d.box[k] * u.length;
}

struct LammpsDumpSource::Impl {
  struct Series {
    std::unique_ptr<DumpReader> reader;
    DumpFrame pending;
    bool has_pending = false;
    bool started = false;
    std::int64_t last_step = 0;
    Layout layout;
    std::string layout_spec;
    /// The local frame of `step`, or nullptr if the series has none (frames of other steps skipped).
    const DumpFrame* at_step(std::int64_t step, const std::string& option) {
      if (!reader) return nullptr;
      for (;;) {
        if (!has_pending) {
          if (!reader->next(pending)) return nullptr;
          if (started && pending.step <= last_step)
            throw InputError(pending.header_location(), "step " + std::to_string(pending.step) + " after step " +
                                                            std::to_string(last_step) + ": frames out of order");
          if (!pending.local)
            throw InputError(pending.header_location(),
                             option + ": expected a local dump (ITEM: ENTRIES), got an atom dump");
          if (!started) {
            layout = parse_layout(layout_spec, pending, option);
            first_step = pending.step;
          } else if (pending.columns.size() != static_cast<std::size_t>(layout_cols))
            throw InputError(pending.header_location(), option + ": the column count changed between frames");
          started = true;
          last_step = pending.step;
          has_pending = true;
        }
        if (pending.step < step) {
          has_pending = false;
          continue;
        }
        if (pending.step > step) return nullptr;
        has_pending = false;
        ++matched;
        return &pending;
      }
    }
    int layout_cols = 0;
    std::size_t matched = 0;  ///< frames that met an atom frame of their step
    /// At the end of the atom frames: a series given but never used is an error, not silence.
    void require_used(const char* option) const {
      if (!reader || matched > 0) return;
      const std::string where = reader->files().empty() ? std::string(option) : reader->files().front().string();
      if (!started) throw InputError(where, std::string(option) + ": no frame (empty file?)");
      throw InputError(where, std::string(option) +
                                  ": no frame has the step of an atom dump frame (first local frame: step " +
                                  std::to_string(first_step) + "); were the dumps written by the same run?");
    }
    std::int64_t first_step = 0;
  };

  ReaderOptions opts;
  DumpFlavor flavor;
  RunMeta meta;
  std::unique_ptr<DumpReader> atoms_reader;
  DumpReader& atoms;
  DumpFrame atom_frame;
  bool have_atom_frame = false;
  bool atoms_started = false;
  std::int64_t last_step = 0;
  Series pairs, walls;
  std::vector<std::string> wall_roles;
  AxisPermutation axis;
  IdIndex index;
  std::map<std::int64_t, PlatenRow> platen_table;
  std::string platen_file;
  /// Per frame: sum, min, max of the wall points' axial coordinate of each platen (0 bottom, 1 top).
  struct PlaneStats {
    double sum = 0, lo = INFINITY, hi = -INFINITY;
    std::size_t n = 0;
  } plane[2];

  static std::unique_ptr<DumpReader> series(std::vector<std::filesystem::path> p) {
    if (p.empty()) return nullptr;
    natural_sort(p);
    return std::make_unique<DumpReader>(std::move(p));
  }

  Impl(std::vector<std::filesystem::path> files, const ReaderOptions& o, DumpFlavor f)
      : Impl(series(std::move(files)), series(o.pair_files), series(o.wall_files), o, f) {}

  Impl(std::unique_ptr<DumpReader> a, std::unique_ptr<DumpReader> p, std::unique_ptr<DumpReader> w,
       const ReaderOptions& o, DumpFlavor f)
      : opts(o),
        flavor(f),
        atoms_reader(a ? std::move(a) : throw InputError("", "no atom dump files given")),
        atoms(*atoms_reader),
        axis(o.axial_axis) {
    const std::string first = atoms.files().empty() ? std::string("input") : atoms.files().front().string();
    // Read the first atom frame now: the metadata (box, units) comes from its header.
    if (!atoms.next(atom_frame)) throw InputError(first, "no frame in the atom dump (empty file?)");
    have_atom_frame = true;
    const UnitSystem u = units_for(atom_frame, opts);
    auto setup = [&](Series& s, std::unique_ptr<DumpReader> r, const std::string& spec, const char* dflt) {
      if (!r) return;
      s.reader = std::move(r);
      s.layout_spec = spec.empty() ? dflt : spec;
      std::vector<std::string_view> roles;
      split_blanks(s.layout_spec, roles);
      s.layout_cols = static_cast<int>(roles.size());
    };
    setup(pairs, std::move(p), opts.pair_columns,
          flavor == DumpFlavor::liggghts ? kLiggghtsPairColumns : kLammpsPairColumns);
    if (w && flavor == DumpFlavor::lammps && opts.wall_columns.empty())
      throw InputError("wall_columns",
                       "LAMMPS has no standard wall contact dump: give wall_columns for the wall files");
    setup(walls, std::move(w), opts.wall_columns, kLiggghtsWallColumns);
    {
      std::vector<std::string_view> r;
      split_char(opts.wall_roles, ',', r);
      for (std::string_view s : r) {
        if (s != "bottom" && s != "top" && s != "lateral" && s != "ignore")
          throw InputError("wall_roles", "unknown role '" + std::string(s) + "' (known: bottom, top, lateral, ignore)");
        wall_roles.emplace_back(s);
      }
    }
    meta.producer = flavor == DumpFlavor::liggghts ? "liggghts" : "lammps";
    meta.name = atoms.files().empty() ? std::string("input") : atoms.files().front().stem().string();
    meta.timestep = opts.timestep;
    bool all_periodic = atom_frame.periodic(0) && atom_frame.periodic(1) && atom_frame.periodic(2);
    meta.lateral_boundary = all_periodic ? "periodic" : (walls.reader ? "walls" : "unknown");
    auto join = [](const std::vector<std::filesystem::path>& v) {
      std::string s;
      for (const auto& p : v) s += (s.empty() ? "" : ";") + p.string();
      return s;
    };
    std::map<std::string, std::string>& pv = meta.provenance;
    pv["source_format"] = flavor == DumpFlavor::liggghts ? "liggghts_dump" : "lammps_dump";
    pv["source_files"] = join(atoms.files());
    if (pairs.reader) pv["pair_files"] = join(pairs.reader->files()), pv["pair_columns"] = pairs.layout_spec;
    if (walls.reader) {
      pv["wall_files"] = join(walls.reader->files());
      pv["wall_columns"] = walls.layout_spec;
      pv["wall_roles"] = opts.wall_roles;
      pv["wall_force"] = opts.wall_normal_force_only ? "normal part only" : "total";
    }
    pv["units"] = u.name + (atom_frame.units.empty() ? " (given)" : " (ITEM: UNITS)");
    pv["box_flags"] = atom_frame.box_flags;
    std::string box;
    for (int k = 0; k < 6; ++k) box += (k ? " " : "") + format_number(atom_frame.box[k] * u.length);
    pv["box_first_frame_m"] = box;
    std::string cols;
    for (const std::string& c : atom_frame.columns) cols += (cols.empty() ? "" : " ") + c;
    pv["atom_columns"] = cols;
    pv["axial_axis"] = std::string(1, axis.axis_name());
    pv["timestep_s"] = opts.timestep > 0 ? format_number(opts.timestep) : "unknown";
    if (all_periodic) {
      pv["sample_volume_source"] = "the periodic box of the dump (lx ly lz)";
      pv["sample_height_source"] = "the periodic box length along the axis";
    }
    if (!opts.platen_file.empty()) {
      std::string used;
      platen_table = read_platen_table(opts.platen_file, opts.platen_columns, used);
      platen_file = opts.platen_file.string();
      pv["platen_file"] = platen_file;
      pv["platen_columns"] = used;
    }
    const bool planes = walls.reader && Layout_has_wall_point();
    if (!platen_table.empty())
      pv["platen_positions"] = "the platen table " + platen_file +
                               (planes ? " (positions it lacks: the plane of the platen wall points)" : "");
    else if (planes)
      pv["platen_positions"] =
          "the plane of the wall points (closest points on the facets; 6 digits as LIGGGHTS prints them) "
          "of each platen's contacts in the wall dump";
  }

  bool Layout_has_wall_point() const {
    std::vector<std::string_view> roles;
    split_blanks(walls.layout_spec, roles);
    int n = 0;
    for (std::string_view r : roles) n += r == "wx" || r == "wy" || r == "wz";
    return n == 3;
  }

  void add_pairs(const DumpFrame& p, Frame& f) {
    const Layout& L = pairs.layout;
    const UnitSystem u = units_for(p, opts);
    const bool has_f = L.has3("f"), has_fn = L.has3("fn"), has_ft = L.has3("ft");
    if (!L.has("id1") || !L.has("id2"))
      throw InputError(p.header_location(), "pair_columns: roles id1 and id2 are required");
    if (!has_f && !has_fn) throw InputError(p.header_location(), "pair_columns: needs fx fy fz or fnx fny fnz");
    const bool has_r = L.has3("r"), has_x12 = L.has_xyz("1") && L.has_xyz("2"), has_cp = L.has3("cp");
    double len[3];
    bool per[3];
    for (int k = 0; k < 3; ++k) {
      len[k] = (atom_frame.box[2 * k + 1] - atom_frame.box[2 * k]) * u.length;
      per[k] = atom_frame.periodic(k);
    }
    if (atom_frame.tilt && !has_r && (per[0] || per[1] || per[2]))
      throw InputError(p.header_location(),
                       "pair_columns: a triclinic periodic box needs the branch columns rx ry rz "
                       "(minimum image x1 - x2, e.g. pair granular p10 p11 p12)");
    ForceSet s;
    const Eigen::Index m = static_cast<Eigen::Index>(p.rows);
    s.force.resize(3, m);
    s.point.resize(3, m);
    s.branch.resize(3, m);
    s.body.resize(p.rows);
    s.other.resize(p.rows);
    const GrainState& g = f.grains;
    // Column of each role component, resolved once per frame (not per row).
    auto cols = [&](const std::string& pre, const std::string& post, bool present, int out[3]) {
      static const char* kAx[3] = {"x", "y", "z"};
      for (int a = 0; a < 3; ++a) out[a] = present ? L[pre + kAx[a] + post] : -1;
    };
    int cf[3], cfn[3], cft[3], cr[3], cx1[3], cx2[3], ccp[3];
    cols("f", "", has_f, cf);
    cols("fn", "", has_fn, cfn);
    cols("ft", "", has_ft, cft);
    cols("r", "", has_r, cr);
    cols("", "1", has_x12, cx1);
    cols("", "2", has_x12, cx2);
    cols("cp", "", has_cp, ccp);
    const std::size_t cid[2] = {static_cast<std::size_t>(L["id1"]), static_cast<std::size_t>(L["id2"])};
    auto at = [&](std::size_t r, int c) { return p.at(r, static_cast<std::size_t>(c)); };
    for (std::size_t r = 0; r < p.rows; ++r) {
      const Eigen::Index k = static_cast<Eigen::Index>(r);
      std::int64_t ij[2];
      for (int e = 0; e < 2; ++e) {
        const char* role = e == 0 ? "id1" : "id2";
        double v = p.at(r, cid[e]);
        const std::string& cname = p.columns[cid[e]];
        if (v != std::floor(v) || std::fabs(v) > 9e15)
          throw InputError(p.row_location(r), "column '" + cname + "' (" + role + "): expected an integer atom id");
        ij[e] = index.find(static_cast<std::int64_t>(v));
        if (ij[e] < 0)
          throw InputError(p.row_location(r), "column '" + cname + "' (" + role + "): atom id " +
                                                  std::to_string(static_cast<std::int64_t>(v)) +
                                                  " is not in the atom dump of step " + std::to_string(p.step));
      }
      if (ij[0] == ij[1])
        throw InputError(p.row_location(r),
                         "contact of atom " + std::to_string(g.id[static_cast<std::size_t>(ij[0])]) + " with itself");
      s.body[r] = ij[0];
      s.other[r] = ij[1];
      Eigen::Vector3d b;
      for (int a = 0; a < 3; ++a) {
        double fa = has_f ? at(r, cf[a]) : at(r, cfn[a]) + (has_ft ? at(r, cft[a]) : 0.0);
        s.force(a, k) = fa * u.force;
        if (has_r)
          b(a) = -at(r, cr[a]) * u.length;
        else if (has_x12)
          b(a) = min_image((at(r, cx2[a]) - at(r, cx1[a])) * u.length, len[a], per[a]);
        else
          b(a) = min_image(g.position(a, ij[1]) - g.position(a, ij[0]), len[a], per[a]);
      }
      s.branch.col(k) = b;
      bool cp_filled = false;
      if (has_cp) {
        Eigen::Vector3d c;
        for (int a = 0; a < 3; ++a) c(a) = at(r, ccp[a]) * u.length;
        if (c.squaredNorm() > 0) {
          s.point.col(k) = c;
          cp_filled = true;
        }
      }
      if (!cp_filled) {
        // Middle of the overlap lens on the line of centres (spheres).
        const double d = b.norm();
        const double ri = g.radius(ij[0]), rj = g.radius(ij[1]);
        const double delta = ri + rj - d;
        const Eigen::Vector3d xi = g.position.col(ij[0]);
        s.point.col(k) = d > 0 ? Eigen::Vector3d(xi + (ri - 0.5 * delta) / d * b) : xi;
      }
    }
    f.groups[ForceGroup::grain_grain] = std::move(s);
  }

  void add_walls(const DumpFrame& w, Frame& f) {
    const Layout& L = walls.layout;
    const UnitSystem u = units_for(w, opts);
    if (!L.has("id")) throw InputError(w.header_location(), "wall_columns: role id (grain id) is required");
    const bool use_fn = opts.wall_normal_force_only || !L.has3("f");
    if (use_fn && !L.has3("fn")) throw InputError(w.header_location(), "wall_columns: needs fx fy fz or fnx fny fnz");
    const bool has_cp = L.has3("cp"), has_w = L.has3("w");
    if (!has_cp && !has_w)
      throw InputError(w.header_location(), "wall_columns: needs a point: cpx cpy cpz or wx wy wz");
    struct Row {
      std::int64_t body, other;
      Eigen::Vector3d force, point;
    };
    std::vector<Row> platen, lateral;
    bool any_platen = false, any_lateral = false;
    for (const std::string& r : wall_roles) {
      any_platen |= r == "bottom" || r == "top";
      any_lateral |= r == "lateral";
    }
    static const char* kAx[3] = {"x", "y", "z"};
    for (std::size_t r = 0; r < w.rows; ++r) {
      double idv = w.at(r, static_cast<std::size_t>(L["id"]));
      if (idv != std::floor(idv))
        throw InputError(w.row_location(r), "column '" + w.columns[static_cast<std::size_t>(L["id"])] +
                                                "' (id): expected an integer atom id");
      std::int64_t i = index.find(static_cast<std::int64_t>(idv));
      if (i < 0)
        throw InputError(w.row_location(r), "column '" + w.columns[static_cast<std::size_t>(L["id"])] +
                                                "' (id): atom id " + std::to_string(static_cast<std::int64_t>(idv)) +
                                                " is not in the atom dump of step " + std::to_string(w.step));
      std::size_t mesh = 0;
      if (L.has("mesh")) {
        double mv = w.at(r, static_cast<std::size_t>(L["mesh"]));
        if (mv < 0 || mv != std::floor(mv) || mv >= static_cast<double>(wall_roles.size()))
          throw InputError(w.row_location(r), "column '" + w.columns[static_cast<std::size_t>(L["mesh"])] +
                                                  "' (mesh): mesh index " + format_number(mv) +
                                                  " has no role in wall_roles '" + opts.wall_roles + "'");
        mesh = static_cast<std::size_t>(mv);
      }
      const std::string& role = wall_roles.at(mesh);
      if (role == "ignore") continue;
      Row row;
      row.body = i;
      for (int a = 0; a < 3; ++a) {
        const std::string ax = kAx[a];
        row.force(a) = w.at(r, static_cast<std::size_t>(L[(use_fn ? "fn" : "f") + ax])) * u.force;
      }
      bool cp_filled = false;
      if (has_cp) {
        for (int a = 0; a < 3; ++a)
          row.point(a) = w.at(r, static_cast<std::size_t>(L[std::string("cp") + kAx[a]])) * u.length;
        cp_filled = row.point.squaredNorm() > 0;  // LIGGGHTS 3.8 leaves it 0 for walls
      }
      if (!cp_filled) {
        if (!has_w)
          throw InputError(w.row_location(r), "contact point not filled and no wall point (wx wy wz) in wall_columns");
        for (int a = 0; a < 3; ++a)
          row.point(a) = w.at(r, static_cast<std::size_t>(L[std::string("w") + kAx[a]])) * u.length;
      }
      if (has_w && (role == "bottom" || role == "top")) {
        // The wall point is on the platen's facet: its axial coordinate is the platen plane.
        const double z = w.at(r, static_cast<std::size_t>(L[std::string("w") + kAx[axis.src(2)]])) * u.length;
        PlaneStats& ps = plane[role == "bottom" ? 0 : 1];
        ps.sum += z;
        ps.lo = std::min(ps.lo, z);
        ps.hi = std::max(ps.hi, z);
        ++ps.n;
      }
      if (role == "lateral") {
        double fv = L.has("facet") ? w.at(r, static_cast<std::size_t>(L["facet"])) : -1.0;
        row.other = static_cast<std::int64_t>(fv);
        lateral.push_back(row);
      } else {
        row.other = role == "bottom" ? 0 : 1;
        platen.push_back(row);
      }
    }
    auto to_set = [](const std::vector<Row>& rows) {
      ForceSet s;
      const Eigen::Index m = static_cast<Eigen::Index>(rows.size());
      s.force.resize(3, m);
      s.point.resize(3, m);
      s.branch.resize(3, 0);
      s.body.resize(rows.size());
      s.other.resize(rows.size());
      for (std::size_t k = 0; k < rows.size(); ++k) {
        s.force.col(static_cast<Eigen::Index>(k)) = rows[k].force;
        s.point.col(static_cast<Eigen::Index>(k)) = rows[k].point;
        s.body[k] = rows[k].body;
        s.other[k] = rows[k].other;
      }
      return s;
    };
    if (any_platen) f.groups[ForceGroup::platen_grain] = to_set(platen);
    if (any_lateral) f.groups[ForceGroup::membrane_grain] = to_set(lateral);
  }

  /// Platen positions from the wall points and the platen table; forces from the table or
  /// from group (1) (the force of the grains on a platen = minus the platen's force on them).
  void set_platens(Frame& f) const {
    std::optional<PlatenState> ps;
    const double extent = plane[1].n && plane[0].n ? std::abs(plane[1].hi - plane[0].lo) : 0;
    auto planar = [&](const PlaneStats& p) { return p.n > 0 && p.hi - p.lo <= 1e-6 * extent; };
    if (extent > 0 && planar(plane[0]) && planar(plane[1])) {
      ps.emplace();
      ps->bottom_z = plane[0].sum / static_cast<double>(plane[0].n);
      ps->top_z = plane[1].sum / static_cast<double>(plane[1].n);
    }
    bool forces_from_table = false;
    if (!platen_table.empty()) {
      auto it = platen_table.find(f.step);
      if (it == platen_table.end())
        throw InputError(platen_file, "no row for step " + std::to_string(f.step) + " (platen table)");
      const PlatenRow& r = it->second;
      const UnitSystem u = units_for(atom_frame, opts);
      if (!ps && (std::isnan(r.zbot) || std::isnan(r.ztop)))
        throw InputError(platen_file, "step " + std::to_string(f.step) +
                                          ": the table gives only one platen and the wall "
                                          "dump has no plane for the other (add a zbot or ztop column)");
      if (!ps) ps.emplace();
      if (!std::isnan(r.zbot)) ps->bottom_z = r.zbot * u.length;
      if (!std::isnan(r.ztop)) ps->top_z = r.ztop * u.length;
      if (!r.fbot.hasNaN() && !r.ftop.hasNaN()) {
        for (int k = 0; k < 3; ++k) {
          ps->bottom_force(k) = r.fbot(axis.src(k)) * u.force;
          ps->top_force(k) = r.ftop(axis.src(k)) * u.force;
        }
        forces_from_table = true;
      }
    }
    if (!ps) return;
    if (!forces_from_table) {
      ps->bottom_force.setZero();
      ps->top_force.setZero();
      if (const ForceSet* g1 = f.group(ForceGroup::platen_grain))
        for (std::size_t k = 0; k < g1->size(); ++k)
          (g1->other[k] == 0 ? ps->bottom_force : ps->top_force) -= g1->force.col(static_cast<Eigen::Index>(k));
    }
    f.platens = ps;
  }

  void permute(Frame& f) const {
    if (axis.identity()) return;
    axis.apply(f.grains.position);
    axis.apply(f.grains.velocity);
    axis.apply(f.grains.angular_velocity);
    if (f.grain_resultant) axis.apply(*f.grain_resultant);
    for (auto& [g, s] : f.groups) {
      axis.apply(s.force);
      axis.apply(s.point);
      axis.apply(s.branch);
    }
    double lo[3], hi[3];
    static const char* kAx = "xyz";
    for (int k = 0; k < 3; ++k) {
      lo[k] = f.scalars[std::string("box_") + kAx[k] + "lo"];
      hi[k] = f.scalars[std::string("box_") + kAx[k] + "hi"];
    }
    for (int k = 0; k < 3; ++k) {
      f.scalars[std::string("box_") + kAx[k] + "lo"] = lo[axis.src(k)];
      f.scalars[std::string("box_") + kAx[k] + "hi"] = hi[axis.src(k)];
    }
  }

  std::optional<Frame> next() {
    if (!have_atom_frame) {
      if (!atoms.next(atom_frame)) {
        pairs.require_used("pair dump");
        walls.require_used("wall dump");
        return std::nullopt;
      }
    }
    have_atom_frame = false;
    if (atoms_started && atom_frame.step <= last_step)
      throw InputError(atom_frame.header_location(), "step " + std::to_string(atom_frame.step) + " after step " +
                                                         std::to_string(last_step) +
                                                         ": frames out of order (files not in order?)");
    atoms_started = true;
    last_step = atom_frame.step;
    Frame f;
    atoms_to_frame(atom_frame, opts, f);
    index.build(f.grains.id, atom_frame.header_location());
    plane[0] = plane[1] = PlaneStats{};
    if (const DumpFrame* p = pairs.at_step(atom_frame.step, "pair_columns")) add_pairs(*p, f);
    if (const DumpFrame* w = walls.at_step(atom_frame.step, "wall_columns")) add_walls(*w, f);
    permute(f);
    if (atom_frame.periodic(0) && atom_frame.periodic(1) && atom_frame.periodic(2)) {
      const double lx = f.scalars["box_xhi"] - f.scalars["box_xlo"], ly = f.scalars["box_yhi"] - f.scalars["box_ylo"],
                   lz = f.scalars["box_zhi"] - f.scalars["box_zlo"];
      f.scalars["sample_volume"] = lx * ly * lz;  // also triclinic: tilt keeps the volume
      f.scalars["sample_height"] = lz;
    }
    set_platens(f);
    return f;
  }
};

LammpsDumpSource::LammpsDumpSource(std::vector<std::filesystem::path> atom_files, const ReaderOptions& opts,
                                   DumpFlavor flavor)
    : impl_(std::make_unique<Impl>(std::move(atom_files), opts, flavor)) {}
LammpsDumpSource::LammpsDumpSource(std::unique_ptr<DumpReader> atoms, std::unique_ptr<DumpReader> pairs,
                                   std::unique_ptr<DumpReader> walls, const ReaderOptions& opts, DumpFlavor flavor)
    : impl_(std::make_unique<Impl>(std::move(atoms), std::move(pairs), std::move(walls), opts, flavor)) {}
LammpsDumpSource::~LammpsDumpSource() = default;
const RunMeta& LammpsDumpSource::meta() const { return impl_->meta; }
std::optional<Frame> LammpsDumpSource::next() { return impl_->next(); }
std::uint64_t LammpsDumpSource::bytes() const {
  return impl_->atoms.bytes() + (impl_->pairs.reader ? impl_->pairs.reader->bytes() : 0) +
         (impl_->walls.reader ? impl_->walls.reader->bytes() : 0);
}

}  // namespace tx::readers
