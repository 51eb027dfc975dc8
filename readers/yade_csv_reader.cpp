#include "readers/yade_csv_reader.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include "core/error.hpp"
#include "readers/axis.hpp"
#include "readers/csv_table.hpp"

namespace tx::readers {

bool json_number(const std::string& text, const std::string& key, double& value, std::size_t from, std::size_t* pos) {
  std::size_t k = text.find("\"" + key + "\"", from);
  if (k == std::string::npos) return false;
  std::size_t c = text.find(':', k + key.size() + 2);
  if (c == std::string::npos) return false;
  std::size_t s = text.find_first_not_of(" \t\r\n", c + 1);
  if (s == std::string::npos) return false;
  std::size_t e = text.find_first_of(",}] \t\r\n", s);
  std::string_view num(text.data() + s, (e == std::string::npos ? text.size() : e) - s);
  if (pos) *pos = s;
  if (num == "true") return value = 1, true;
  if (num == "false") return value = 0, true;
  return try_parse_double(num, value);
}

namespace {

namespace fs = std::filesystem;

/// A number under `key`, or false if the key is absent; the key with any other value is an error
/// (a quoted or cut value must not become "unknown" silently).
bool json_number_checked(const std::string& text, const std::string& key, double& value, const std::string& file) {
  if (json_number(text, key, value)) return true;
  if (text.find("\"" + key + "\"") != std::string::npos)
    throw InputError(file, "key \"" + key + "\": expected a number");
  return false;
}

struct FrameFiles {
  fs::path dir;
  std::string tag;
  std::string json;
  double iter = 0;
};

std::string read_text(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  if (!f) throw InputError(p.string(), "cannot open file for reading");
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

bool ends_with(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

/// The table file of a frame, .csv.gz or .csv; empty path if neither exists.
fs::path table_path(const FrameFiles& ff, const std::string& table) {
  fs::path gz = ff.dir / (ff.tag + "_" + table + ".csv.gz");
  if (fs::exists(gz)) return gz;
  fs::path plain = ff.dir / (ff.tag + "_" + table + ".csv");
  if (fs::exists(plain)) return plain;
  return {};
}

std::int64_t find_id(const std::unordered_map<std::int64_t, std::int64_t>& m, std::int64_t id) {
  auto it = m.find(id);
  return it == m.end() ? -1 : it->second;
}

ForceSet make_set(std::size_t n, bool branch) {
  ForceSet s;
  const Eigen::Index m = static_cast<Eigen::Index>(n);
  s.force.resize(3, m);
  s.point.resize(3, m);
  s.branch.resize(3, branch ? m : 0);
  s.body.resize(n);
  s.other.resize(n);
  return s;
}

/// Appends column `k` of a growing set.
void push(std::vector<double>& f, std::vector<double>& p, std::vector<double>& b, const Eigen::Vector3d& fv,
          const Eigen::Vector3d& pv, const Eigen::Vector3d* bv) {
  for (int a = 0; a < 3; ++a) {
    f.push_back(fv(a));
    p.push_back(pv(a));
    if (bv) b.push_back((*bv)(a));
  }
}

struct SetBuilder {
  std::vector<double> f, p, b;
  IndexVector body, other;
  bool branch = false;
  void add(std::int64_t i, std::int64_t j, const Eigen::Vector3d& fv, const Eigen::Vector3d& pv,
           const Eigen::Vector3d* bv = nullptr) {
    push(f, p, b, fv, pv, bv);
    body.push_back(i);
    other.push_back(j);
  }
  ForceSet build() const {
    ForceSet s = make_set(body.size(), branch);
    const Eigen::Index m = static_cast<Eigen::Index>(body.size());
    if (m > 0) {
      s.force = Eigen::Map<const Eigen::Matrix3Xd>(f.data(), 3, m);
      s.point = Eigen::Map<const Eigen::Matrix3Xd>(p.data(), 3, m);
      if (branch) s.branch = Eigen::Map<const Eigen::Matrix3Xd>(b.data(), 3, m);
    }
    s.body = body;
    s.other = other;
    return s;
  }
};

Eigen::Vector3d vec(const CsvTable& t, const int c[3]) { return {t.number(c[0]), t.number(c[1]), t.number(c[2])}; }

void cols3(const CsvTable& t, const std::string& a, const std::string& b, const std::string& c, int out[3]) {
  out[0] = t.require(a);
  out[1] = t.require(b);
  out[2] = t.require(c);
}

/// The body-id maps one frame's tables share.
struct FrameIds {
  std::unordered_map<std::int64_t, std::int64_t> grain_of, node_row;  // body id -> grain column / node row
  std::vector<double> node_rad, node_mass;                            // by node row (particles table)
  std::unordered_map<std::int64_t, std::int64_t> box_row;             // walls table
  std::unordered_map<std::int64_t, std::int64_t> node_of, pfacet_of;  // membrane tables
};

/// The grain column of the sphere named in column `c`; a body that is not a sphere is an error.
std::int64_t grain_column(const FrameIds& ids, const CsvTable& t, int c) {
  std::int64_t id = t.integer(c);
  std::int64_t k = find_id(ids.grain_of, id);
  if (k < 0)
    throw InputError(t.location(), "column '" + t.names()[static_cast<std::size_t>(c)] + "': body " +
                                       std::to_string(id) + " is not a sphere of the particles table");
  return k;
}

std::string json_path(const FrameFiles& ff) { return (ff.dir / (ff.tag + "_yade.json")).string(); }

}  // namespace

struct YadeCsvSource::Impl {
  ReaderOptions opts;
  RunMeta meta;
  std::vector<FrameFiles> frames;
  std::size_t next_frame = 0;
  AxisPermutation axis;
  double bottom_id = -1, top_id = -1;

  Impl(const std::vector<fs::path>& paths, const ReaderOptions& o) : opts(o) {
    if (paths.empty()) throw InputError("", "yade_csv: no input paths given");
    collect_frames(paths);
    read_run_meta();
  }

  void add_frame(const fs::path& dir, const std::string& tag) {
    FrameFiles ff;
    ff.dir = dir;
    ff.tag = tag;
    fs::path js = dir / (tag + "_yade.json");
    if (!fs::exists(js)) throw InputError(js.string(), "missing the frame's JSON (iter, time, dt, platen ids)");
    ff.json = read_text(js);
    const std::size_t a = ff.json.find_first_not_of(" \t\r\n"), b = ff.json.find_last_not_of(" \t\r\n");
    if (a == std::string::npos || ff.json[a] != '{' || ff.json[b] != '}')
      throw InputError(js.string(), "not a JSON object (empty, cut or not JSON)");
    if (!json_number_checked(ff.json, "iter", ff.iter, js.string())) throw InputError(js.string(), "no \"iter\" key");
    frames.push_back(std::move(ff));
  }

  /// The frames named by the paths (case directories or one file of a frame), sorted by iteration.
  void collect_frames(const std::vector<fs::path>& paths) {
    for (const fs::path& p : paths) {
      if (fs::is_directory(p)) {
        std::vector<fs::path> js;
        for (const fs::directory_entry& e : fs::directory_iterator(p))
          if (ends_with(e.path().filename().string(), "_yade.json")) js.push_back(e.path());
        if (js.empty()) throw InputError(p.string(), "no <tag>_yade.json frame files in this directory");
        for (const fs::path& j : js) {
          std::string n = j.filename().string();
          add_frame(p, n.substr(0, n.size() - 10));
        }
      } else {
        std::string n = p.filename().string();
        fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
        if (ends_with(n, "_yade.json"))
          add_frame(dir, n.substr(0, n.size() - 10));
        else if (ends_with(n, "_particles.csv.gz"))
          add_frame(dir, n.substr(0, n.size() - 17));
        else if (ends_with(n, "_particles.csv"))
          add_frame(dir, n.substr(0, n.size() - 14));
        else
          throw InputError(p.string(),
                           "yade_csv: expected a case directory, <tag>_yade.json or <tag>_particles.csv[.gz]");
      }
    }
    std::stable_sort(frames.begin(), frames.end(),
                     [](const FrameFiles& a, const FrameFiles& b) { return a.iter < b.iter; });
    for (std::size_t k = 1; k < frames.size(); ++k)
      if (frames[k].iter == frames[k - 1].iter)
        throw InputError(json_path(frames[k]), "iter " + std::to_string(static_cast<long long>(frames[k].iter)) +
                                                   " also in frame '" + frames[k - 1].tag + "'");
  }

  /// The run's metadata from the first frame's JSON.
  void read_run_meta() {
    const std::string& j = frames.front().json;
    const std::string jname = json_path(frames.front());
    double periodic = 0, v = 0;
    json_number(j, "periodic", periodic);
    const bool has_tsc = j.find("\"tsc\"") != std::string::npos;
    if (j.find("\"platen_ids\"") != std::string::npos) {
      std::size_t base = j.find("\"platen_ids\"");
      json_number(j, "bottom", bottom_id, base);
      json_number(j, "top", top_id, base);
    } else if (j.find("\"wall_ids\"") != std::string::npos) {
      std::size_t base = j.find("\"wall_ids\"");
      json_number(j, "bottom", bottom_id, base);  // TSC: bottom/top = y-/y+ (the axial walls)
      json_number(j, "top", top_id, base);
    }
    // The reference scripts load along y (TSC walls and PeriTriaxController: stressMask 5).
    const bool peri_triax = j.find("\"peri_triax\"") != std::string::npos;
    axis = AxisPermutation(opts.axial_axis.empty() ? (has_tsc || peri_triax ? "y" : "z") : opts.axial_axis);
    const bool membrane = j.find("\"membrane\"") != std::string::npos;
    meta.producer = "yade";
    meta.name = frames.front().dir.filename().string();
    if (json_number_checked(j, "dt", v, jname)) meta.timestep = v;
    // A GridNode/GridConnection/PFacet membrane is faceted: its PFacets are the facets
    // (contacts name them), the GridConnections its links (group 6).
    meta.lateral_boundary = periodic != 0 ? "periodic" : membrane ? "faceted_membrane" : has_tsc ? "walls" : "unknown";
    std::string p_source;
    if (std::size_t mb = j.find("\"membrane\"");
        mb != std::string::npos && json_number(j, "pressure", v, mb) && v > 0) {
      meta.confining_pressure = v;
      p_source = "YADE export: membrane.pressure";
    } else if (std::size_t pb = j.find("\"params\"");
               pb != std::string::npos && json_number(j, "conf", v, pb) && v != 0) {
      meta.confining_pressure = std::fabs(v);
      p_source = "YADE export: params.conf";
    }
    if (membrane) {
      MembraneParams mp;
      mp.model = "yade_gridnode_pfacet";
      if (json_number(j, "Em", v)) mp.youngs_modulus = v;
      meta.membrane = mp;
      if (json_number(j, "H", v)) meta.initial_height = v;
      if (json_number(j, "Rc", v)) meta.initial_diameter = 2 * v;
    }
    write_provenance(p_source, periodic != 0, has_tsc);
  }

  void write_provenance(const std::string& p_source, bool periodic, bool has_tsc) {
    const std::string& j = frames.front().json;
    std::map<std::string, std::string>& pv = meta.provenance;
    pv["source_format"] = "yade_csv";
    std::string files, tags;
    for (const FrameFiles& ff : frames) {
      files += (files.empty() ? "" : ";") + (ff.dir / ff.tag).string();
      tags += (tags.empty() ? "" : " ") + ff.tag;
    }
    pv["source_files"] = files;
    pv["frames"] = tags;
    pv["units"] = "si (YADE)";
    pv["axial_axis"] = std::string(1, axis.axis_name());
    pv["timestep_s"] = format_number(meta.timestep);
    pv["wall_contacts"] = "isDuplicate==1 rows left out (not applied by YADE)";
    if (!p_source.empty()) pv["confining_pressure_source"] = p_source;
    if (periodic) {
      pv["sample_volume_source"] = "YADE periodic cell volume (cell_volume of each frame)";
      pv["sample_height_source"] = "YADE periodic cell length along the axis (diagonal of cell_hSize)";
    } else if (has_tsc) {
      pv["sample_volume_source"] =
          "YADE walls: the box between the inner faces of the six Box walls (= TSC width x height x depth = YADE's "
          "volume_used)";
    }
    if (bottom_id >= 0)
      pv["platen_positions"] = "YADE: the inner faces of the bottom / top Box walls (centre +- half extent)";
    if (bottom_id >= 0)
      pv["platen_ids"] = std::to_string(static_cast<long>(bottom_id)) + " " + std::to_string(static_cast<long>(top_id));
    if (periodic) {
      std::size_t base = j.find("\"cell_hSize\"");
      if (base != std::string::npos) {
        // Nine numbers of the 3x3 array after the key (pretty-printed JSON).
        std::string h;
        std::size_t p = j.find('[', base);
        for (int k = 0; k < 9 && p != std::string::npos; ++k) {
          p = j.find_first_of("-0123456789", p);
          if (p == std::string::npos) break;
          std::size_t e = j.find_first_of(",] \n", p);
          h += (h.empty() ? "" : " ") + j.substr(p, e - p);
          p = e;
        }
        pv["cell_hSize_m"] = h;
      }
    }
  }

  std::optional<Frame> next() {
    if (next_frame >= frames.size()) return std::nullopt;
    const FrameFiles& ff = frames[next_frame++];
    Frame f;
    read_frame_scalars(ff, f);
    FrameIds ids;
    read_particles(ff, f, ids);      // 1. grains and membrane nodes
    read_contacts(ff, f, ids);       // 2. sphere-sphere contacts -> group (3)
    read_walls(ff, f, ids);          // 3. Box walls -> platen state
    read_membrane(ff, f, ids);       // 4. membrane nodes, links, PFacets
    read_wall_contacts(ff, f, ids);  // 5. sphere - non-sphere contacts -> groups (1) and (2)
    rotate_to_z(f);                  // 6. the sample axis onto z
    return f;
  }

  void read_frame_scalars(const FrameFiles& ff, Frame& f) const {
    f.step = static_cast<std::int64_t>(ff.iter);
    double v = 0;
    if (json_number_checked(ff.json, "time", v, json_path(ff))) f.time = v;
    f.stage = ff.tag == "iso" ? Stage::consolidation : ff.tag.rfind("ax", 0) == 0 ? Stage::shear : Stage::unknown;
    if (json_number(ff.json, "axial_strain_eng", v)) f.scalars["axial_strain_eng"] = v;
    if (json_number(ff.json, "unbalancedForce", v)) f.scalars["unbalanced_force_ratio"] = v;
    if (meta.lateral_boundary == "periodic") {
      if (json_number(ff.json, "cell_volume", v)) f.scalars["sample_volume"] = v;
      if (const std::size_t at = ff.json.find("\"cell_hSize\""); at != std::string::npos) {
        // 3x3 array of arrays: the diagonal entry of the axial direction.
        const int d = axis.src(2);
        std::size_t pos = ff.json.find('[', at);
        double h = NAN;
        for (int k = 0; k <= 4 * d && pos != std::string::npos; ++k) {
          pos = ff.json.find_first_of("-0123456789", pos + (k ? 1 : 0));
          if (pos == std::string::npos) break;
          std::size_t e = ff.json.find_first_of(",] \n", pos);
          if (k == 4 * d && !try_parse_double(std::string_view(ff.json).substr(pos, e - pos), h)) h = NAN;
          pos = e;
        }
        if (std::isfinite(h) && h > 0) f.scalars["sample_height"] = h;
      }
    }
  }

  /// Particles: grains and membrane nodes.
  static void read_particles(const FrameFiles& ff, Frame& f, FrameIds& ids) {
    fs::path pp = table_path(ff, "particles");
    if (pp.empty())
      throw InputError((ff.dir / (ff.tag + "_particles.csv.gz")).string(), "missing the frame's particles table");
    // GridConnections derive from Sphere in YADE, so the particles table lists them (kind 0,
    // mass 0); they are membrane bodies, not grains: take their ids from otherbodies / links.
    std::unordered_map<std::int64_t, std::int64_t> not_grain;
    if (fs::path op = table_path(ff, "otherbodies"); !op.empty()) {
      CsvTable t(op);
      const int cid = t.require("id");
      while (t.next()) not_grain[t.integer(cid)] = 1;
    }
    if (fs::path lp = table_path(ff, "membrane_links"); !lp.empty()) {
      CsvTable t(lp);
      const int cid = t.require("conn_id");
      while (t.next()) not_grain[t.integer(cid)] = 1;
    }
    std::vector<double> pos, vel, ang, res, rad, mass;
    IndexVector body_ids;
    CsvTable t(pp);
    const int cid = t.require("id"), ck = t.require("kind"), cr = t.require("radius"), cm = t.require("mass");
    int cx[3], cv[3], cw[3], cf[3];
    cols3(t, "x", "y", "z", cx);
    cols3(t, "vx", "vy", "vz", cv);
    cols3(t, "wx", "wy", "wz", cw);
    cols3(t, "fx", "fy", "fz", cf);
    std::int64_t nodes = 0;
    while (t.next()) {
      std::int64_t id = t.integer(cid), kind = t.integer(ck);
      double r = t.number(cr), m = t.number(cm);
      if (!(r > 0)) throw InputError(t.location(), "column 'radius': must be > 0");
      if (kind == 1) {
        ids.node_row[id] = nodes++;
        ids.node_rad.push_back(r);
        ids.node_mass.push_back(m);
        continue;
      }
      if (not_grain.count(id)) continue;
      if (kind != 0)
        throw InputError(t.location(),
                         "column 'kind': expected 0 (sphere) or 1 (GridNode), got " + std::to_string(kind));
      if (!ids.grain_of.emplace(id, static_cast<std::int64_t>(body_ids.size())).second)
        throw InputError(t.location(), "column 'id': body id " + std::to_string(id) + " appears twice");
      body_ids.push_back(id);
      for (int a = 0; a < 3; ++a) {
        pos.push_back(t.number(cx[a]));
        vel.push_back(t.number(cv[a]));
        ang.push_back(t.number(cw[a]));
        res.push_back(t.number(cf[a]));
      }
      rad.push_back(r);
      mass.push_back(m);
    }
    const Eigen::Index n = static_cast<Eigen::Index>(body_ids.size());
    f.grains.position = Eigen::Map<Eigen::Matrix3Xd>(pos.data(), 3, n);
    f.grains.velocity = Eigen::Map<Eigen::Matrix3Xd>(vel.data(), 3, n);
    f.grains.angular_velocity = Eigen::Map<Eigen::Matrix3Xd>(ang.data(), 3, n);
    f.grains.radius = Eigen::Map<Eigen::VectorXd>(rad.data(), n);
    f.grains.mass = Eigen::Map<Eigen::VectorXd>(mass.data(), n);
    f.grains.id = body_ids;
    f.grain_resultant = Eigen::Map<Eigen::Matrix3Xd>(res.data(), 3, n);
  }

  /// Sphere-sphere contacts -> group (3).
  static void read_contacts(const FrameFiles& ff, Frame& f, const FrameIds& ids) {
    fs::path cp = table_path(ff, "contacts");
    if (cp.empty()) return;
    CsvTable t(cp);
    const int c1 = t.require("id1"), c2 = t.require("id2");
    int ccp[3], cfn[3], cfs[3], cb[3];
    cols3(t, "cpx", "cpy", "cpz", ccp);
    cols3(t, "fnx", "fny", "fnz", cfn);
    cols3(t, "fsx", "fsy", "fsz", cfs);
    cols3(t, "bx", "by", "bz", cb);
    SetBuilder sb;
    sb.branch = true;
    while (t.next()) {
      std::int64_t i = grain_column(ids, t, c1), jj = grain_column(ids, t, c2);
      Eigen::Vector3d force = -(vec(t, cfn) + vec(t, cfs));  // on id1
      Eigen::Vector3d b = vec(t, cb);
      sb.add(i, jj, force, vec(t, ccp), &b);
    }
    f.groups[ForceGroup::grain_grain] = sb.build();
  }

  /// Walls (Box bodies) -> platen state and, for the six walls of a TSC box, the sample volume.
  void read_walls(const FrameFiles& ff, Frame& f, FrameIds& ids) const {
    fs::path wp = table_path(ff, "walls");
    if (wp.empty()) return;
    CsvTable t(wp);
    const int cid = t.require("id");
    int cx[3], ch[3], cv[3], cf[3];
    cols3(t, "x", "y", "z", cx);
    cols3(t, "hx", "hy", "hz", ch);
    cols3(t, "vx", "vy", "vz", cv);
    cols3(t, "fx", "fy", "fz", cf);
    PlatenState ps;
    int found = 0;
    const int ax = axis.src(2);
    // Inner faces per axis of the thin direction of each Box (the six walls of a TSC box).
    std::vector<std::pair<double, double>> faces[3];  // (centre, half thickness)
    while (t.next()) {
      std::int64_t id = t.integer(cid);
      ids.box_row[id] = static_cast<std::int64_t>(ids.box_row.size());
      {
        const Eigen::Vector3d he = vec(t, ch);
        int thin = 0;
        he.minCoeff(&thin);
        faces[thin].emplace_back(t.number(cx[thin]), he(thin));
      }
      if (id != static_cast<std::int64_t>(bottom_id) && id != static_cast<std::int64_t>(top_id)) continue;
      Eigen::Matrix3Xd fv(3, 1);
      fv.col(0) = vec(t, cf);
      axis.apply(fv);
      double c = t.number(cx[ax]), h = t.number(ch[ax]), vv = t.number(cv[ax]);
      if (id == static_cast<std::int64_t>(bottom_id)) {
        ps.bottom_z = c + h;  // inner face
        ps.bottom_velocity = vv;
        ps.bottom_force = fv.col(0);
      } else {
        ps.top_z = c - h;
        ps.top_velocity = vv;
        ps.top_force = fv.col(0);
      }
      ++found;
    }
    if (found == 2) f.platens = ps;
    if (meta.lateral_boundary == "walls" && faces[0].size() == 2 && faces[1].size() == 2 && faces[2].size() == 2) {
      double vol = 1;
      for (auto& fa : faces) {
        std::sort(fa.begin(), fa.end());
        vol *= (fa[1].first - fa[1].second) - (fa[0].first + fa[0].second);
      }
      if (vol > 0) f.scalars["sample_volume"] = vol;
    }
  }

  /// Membrane: nodes (groups 4 and 5 from their pressure and clamp forces), links, PFacets.
  static void read_membrane(const FrameFiles& ff, Frame& f, FrameIds& ids) {
    fs::path np = table_path(ff, "membrane_nodes");
    if (np.empty()) return;
    MembraneState ms;
    ms.kind = MembraneKind::faceted;
    read_membrane_nodes(np, f, ms, ids);
    if (fs::path lp = table_path(ff, "membrane_links"); !lp.empty()) read_membrane_links(lp, f, ms, ids);
    if (fs::path fp = table_path(ff, "membrane_pfacets"); !fp.empty()) read_membrane_pfacets(fp, ms, ids);
    f.membrane = std::move(ms);
  }

  static void read_membrane_nodes(const fs::path& np, Frame& f, MembraneState& ms, FrameIds& ids) {
    std::vector<double> npos, nvel, nrad, nmass, ftot, fpr;
    std::vector<std::int64_t> rings;
    std::vector<int> dyn;
    CsvTable t(np);
    const int cid = t.require("id"), cring = t.require("ring"), cdyn = t.require("dynamic");
    int cx[3], cv[3], ct[3], cpr[3];
    cols3(t, "x", "y", "z", cx);
    cols3(t, "vx", "vy", "vz", cv);
    cols3(t, "fx_total", "fy_total", "fz_total", ct);
    cols3(t, "fx_pressure", "fy_pressure", "fz_pressure", cpr);
    std::int64_t max_ring = 0;
    while (t.next()) {
      std::int64_t id = t.integer(cid);
      if (!ids.node_of.emplace(id, static_cast<std::int64_t>(rings.size())).second)
        throw InputError(t.location(), "column 'id': node " + std::to_string(id) + " appears twice");
      std::int64_t nr = find_id(ids.node_row, id);
      nrad.push_back(nr >= 0 ? ids.node_rad[static_cast<std::size_t>(nr)] : 0.0);
      nmass.push_back(nr >= 0 ? ids.node_mass[static_cast<std::size_t>(nr)] : 0.0);
      rings.push_back(t.integer(cring));
      max_ring = std::max(max_ring, rings.back());
      dyn.push_back(static_cast<int>(t.integer(cdyn)));
      for (int a = 0; a < 3; ++a) {
        npos.push_back(t.number(cx[a]));
        nvel.push_back(t.number(cv[a]));
        ftot.push_back(t.number(ct[a]));
        fpr.push_back(t.number(cpr[a]));
      }
    }
    const Eigen::Index n = static_cast<Eigen::Index>(rings.size());
    ms.node_position = Eigen::Map<Eigen::Matrix3Xd>(npos.data(), 3, n);
    ms.node_velocity = Eigen::Map<Eigen::Matrix3Xd>(nvel.data(), 3, n);
    ms.node_radius = Eigen::Map<Eigen::VectorXd>(nrad.data(), n);
    ms.node_mass = Eigen::Map<Eigen::VectorXd>(nmass.data(), n);
    ms.node_ring.resize(rings.size());
    SetBuilder fluid, oring;
    Matrix3X mres(3, n);
    for (Eigen::Index k = 0; k < n; ++k) {
      const std::size_t u = static_cast<std::size_t>(k);
      const bool clamped = dyn[u] == 0 && (rings[u] == 0 || rings[u] == max_ring);
      ms.node_ring[u] = clamped ? static_cast<std::int8_t>(rings[u] == 0 ? 0 : 1) : static_cast<std::int8_t>(-1);
      Eigen::Vector3d ft(ftot[3 * u], ftot[3 * u + 1], ftot[3 * u + 2]);
      Eigen::Vector3d fp(fpr[3 * u], fpr[3 * u + 1], fpr[3 * u + 2]);
      fluid.add(k, -1, fp, ms.node_position.col(k));
      if (clamped) {
        // The clamp holds the node: its reaction balances every other force on the node.
        oring.add(k, ms.node_ring[u], -ft, ms.node_position.col(k));
        mres.col(k).setZero();
      } else {
        mres.col(k) = ft;
      }
    }
    f.groups[ForceGroup::fluid_membrane] = fluid.build();
    f.groups[ForceGroup::oring] = oring.build();
    f.membrane_resultant = mres;
  }

  static void read_membrane_links(const fs::path& lp, Frame& f, MembraneState& ms, const FrameIds& ids) {
    CsvTable lt(lp);
    const int c1 = lt.require("id1"), c2 = lt.require("id2");
    int cfn[3], cfs[3];
    cols3(lt, "fnx", "fny", "fnz", cfn);
    cols3(lt, "fsx", "fsy", "fsz", cfs);
    SetBuilder internal;
    internal.branch = true;
    std::vector<std::int64_t> bonds;
    while (lt.next()) {
      std::int64_t a = find_id(ids.node_of, lt.integer(c1)), b = find_id(ids.node_of, lt.integer(c2));
      if (a < 0 || b < 0) throw InputError(lt.location(), "link between ids that are not membrane nodes");
      Eigen::Vector3d br = ms.node_position.col(a) - ms.node_position.col(b);  // x_other - x_body, body = id2
      internal.add(b, a, vec(lt, cfn) + vec(lt, cfs), ms.node_position.col(b), &br);
      bonds.push_back(a);
      bonds.push_back(b);
    }
    f.groups[ForceGroup::membrane_internal] = internal.build();
    ms.bonds = Eigen::Map<Eigen::Matrix<std::int64_t, 2, Eigen::Dynamic>>(bonds.data(), 2,
                                                                          static_cast<Eigen::Index>(bonds.size() / 2));
  }

  static void read_membrane_pfacets(const fs::path& fp, MembraneState& ms, FrameIds& ids) {
    CsvTable ft(fp);
    const int cid = ft.require("pfacet_id"), c1 = ft.require("node1"), c2 = ft.require("node2"),
              c3 = ft.require("node3");
    std::vector<std::int64_t> tri;
    while (ft.next()) {
      ids.pfacet_of[ft.integer(cid)] = static_cast<std::int64_t>(tri.size() / 3);
      for (int c : {c1, c2, c3}) {
        std::int64_t k = find_id(ids.node_of, ft.integer(c));
        if (k < 0)
          throw InputError(ft.location(),
                           "column '" + ft.names()[static_cast<std::size_t>(c)] + "': not a membrane node");
        tri.push_back(k);
      }
    }
    ms.facets = Eigen::Map<Eigen::Matrix<std::int64_t, 3, Eigen::Dynamic>>(tri.data(), 3,
                                                                           static_cast<Eigen::Index>(tri.size() / 3));
  }

  /// Sphere - non-sphere contacts -> groups (1) and (2).
  void read_wall_contacts(const FrameFiles& ff, Frame& f, const FrameIds& ids) const {
    fs::path wc = table_path(ff, "wallcontacts");
    if (wc.empty()) return;
    CsvTable t(wc);
    const int cw = t.require("wall_id"), cs = t.require("sphere_id"), cd = t.require("isDuplicate");
    int ccp[3], cf[3];
    cols3(t, "cpx", "cpy", "cpz", ccp);
    cols3(t, "f_on_sphere_x", "f_on_sphere_y", "f_on_sphere_z", cf);
    SetBuilder platen, lateral;
    bool any_lateral_body = !ids.box_row.empty() && ids.box_row.size() > 2;
    while (t.next()) {
      if (t.integer(cd) == 1) continue;  // stale, not applied by YADE (README §9.3)
      std::int64_t w = t.integer(cw);
      std::int64_t s = grain_column(ids, t, cs);
      Eigen::Vector3d fv = vec(t, cf), pv = vec(t, ccp);
      if (w == static_cast<std::int64_t>(bottom_id) || w == static_cast<std::int64_t>(top_id)) {
        platen.add(s, w == static_cast<std::int64_t>(bottom_id) ? 0 : 1, fv, pv);
      } else {
        std::int64_t facet = find_id(ids.pfacet_of, w);
        if (facet < 0 && ids.box_row.count(w) == 0 && !ids.pfacet_of.empty())
          throw InputError(t.location(), "column 'wall_id': body " + std::to_string(w) +
                                             " is neither a platen, a Box wall nor a PFacet");
        lateral.add(s, facet >= 0 ? facet : w, fv, pv);
      }
    }
    if (bottom_id >= 0 || !platen.body.empty()) f.groups[ForceGroup::platen_grain] = platen.build();
    if (any_lateral_body || f.membrane || !lateral.body.empty()) f.groups[ForceGroup::membrane_grain] = lateral.build();
  }

  /// Rotates the sample axis onto z.
  void rotate_to_z(Frame& f) const {
    if (axis.identity()) return;
    axis.apply(f.grains.position);
    axis.apply(f.grains.velocity);
    axis.apply(f.grains.angular_velocity);
    if (f.grain_resultant) axis.apply(*f.grain_resultant);
    if (f.membrane_resultant) axis.apply(*f.membrane_resultant);
    if (f.membrane) {
      axis.apply(f.membrane->node_position);
      axis.apply(f.membrane->node_velocity);
    }
    for (auto& [g, s] : f.groups) {
      axis.apply(s.force);
      axis.apply(s.point);
      axis.apply(s.branch);
    }
  }
};

YadeCsvSource::YadeCsvSource(const std::vector<fs::path>& paths, const ReaderOptions& opts)
    : impl_(std::make_unique<Impl>(paths, opts)) {}
YadeCsvSource::~YadeCsvSource() = default;
const RunMeta& YadeCsvSource::meta() const { return impl_->meta; }
std::optional<Frame> YadeCsvSource::next() { return impl_->next(); }

}  // namespace tx::readers
