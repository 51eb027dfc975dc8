#include "readers/lammps_export_reader.hpp"

#include <array>
#include <cmath>
#include <fstream>
#include <sstream>
#include <map>
#include <optional>
#include <toml++/toml.h>

#include "core/error.hpp"
#include "readers/dump_frame.hpp"
#include "readers/lammps_dump_reader.hpp"
#include "core/line_reader.hpp"

namespace tx::readers {

namespace fs = std::filesystem;

bool is_lammps_export(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return fs::exists(path / kLammpsExportMeta, ec);
  return path.filename() == kLammpsExportMeta && fs::exists(path, ec);
}

namespace {

/// Frames of one dump series matched to a step (frames of other steps skipped).
class StepSeries {
 public:
  StepSeries() = default;
  explicit StepSeries(const fs::path& file) : reader_(std::make_unique<DumpReader>(std::vector<fs::path>{file})) {}
  explicit operator bool() const { return static_cast<bool>(reader_); }
  /// The frame of `step`, or nullptr if the series has none.
  const DumpFrame* at(std::int64_t step) {
    if (!reader_) return nullptr;
    for (;;) {
      if (!pending_) {
        if (!reader_->next(frame_)) return nullptr;
        pending_ = true;
      }
      if (frame_.step < step) {
        pending_ = false;
        continue;
      }
      if (frame_.step > step) return nullptr;
      pending_ = false;
      return &frame_;
    }
  }

 private:
  std::unique_ptr<DumpReader> reader_;
  DumpFrame frame_;
  bool pending_ = false;
};

int need_column(const DumpFrame& d, const std::string& name) {
  const int c = d.column(name);
  if (c < 0) throw InputError(d.header_location(), "missing column '" + name + "'");
  return c;
}

/// Middle of the overlap of a grain (centre x, radius r) with a wall whose closest point is w.
Eigen::Vector3d overlap_middle(const Eigen::Vector3d& x, double r, const Eigen::Vector3d& w) {
  const Eigen::Vector3d u = w - x;
  const double d = u.norm();
  return d > 0 ? Eigen::Vector3d(x + (0.5 * (r + d) / d) * u) : x;
}

}  // namespace

struct LammpsExportSource::Impl {
  fs::path dir;
  RunMeta meta;
  std::unique_ptr<LammpsDumpSource> grains;
  StepSeries walls, boundary, membrane, bonds, mempairs;
  std::int64_t servo[3] = {0, 0, 0};  // cylinder, bottom, top
  std::string wall_prefix[3] = {"f_wb", "f_wt", "f_wc"};
  bool bonded = false;
  std::int64_t mem_first = 0, mem_count = 0, ring_bottom = 0, ring_top = 0;
  Eigen::Matrix<std::int64_t, 3, Eigen::Dynamic> triangles;
  std::string meta_file;

  explicit Impl(const fs::path& path) {
    dir = fs::is_directory(path) ? path : path.parent_path();
    if (dir.empty()) dir = ".";
    meta_file = (dir / kLammpsExportMeta).string();
    toml::table t;
    try {
      t = toml::parse_file(meta_file);
    } catch (const toml::parse_error& e) {
      throw InputError(meta_file + ":" + std::to_string(e.source().begin.line), std::string(e.description()));
    }
    auto str = [&](const char* key) {
      auto v = t.at_path(key).value<std::string>();
      if (!v) throw InputError(meta_file, "missing '" + std::string(key) + "'");
      return *v;
    };
    auto number = [&](const char* key) {
      auto v = t.at_path(key).value<double>();
      if (!v) throw InputError(meta_file, "missing number '" + std::string(key) + "'");
      return *v;
    };
    if (str("format") != "triaxkit-lammps-export")
      throw InputError(meta_file, "format: expected \"triaxkit-lammps-export\"");
    if (number("version") != 1) throw InputError(meta_file, "version: this triaxkit reads version 1");
    auto file = [&](const char* key) {
      const fs::path p = dir / str(key);
      if (!fs::exists(p))
        throw InputError(p.string(), "no such file: has the LAMMPS deck been run? (cd " + dir.string() +
                                         " && mpirun -np 2 lmp -in in.triaxkit)");
      return p;
    };
    ReaderOptions ro;
    ro.format = "lammps_dump";
    ro.units = str("units");
    ro.timestep = number("timestep");
    ro.pair_files = {file("files.pairs")};
    ro.atom_force_columns = str("columns.atom_force");
    grains = std::make_unique<LammpsDumpSource>(std::vector<fs::path>{file("files.atoms")}, ro, DumpFlavor::lammps);
    walls = StepSeries(file("files.walls"));
    boundary = StepSeries(file("files.boundary"));
    servo[0] = static_cast<std::int64_t>(number("servo.cylinder"));
    servo[1] = static_cast<std::int64_t>(number("servo.bottom"));
    servo[2] = static_cast<std::int64_t>(number("servo.top"));
    wall_prefix[0] = str("walls.bottom");
    wall_prefix[1] = str("walls.top");
    wall_prefix[2] = str("walls.lateral");
    meta = grains->meta();
    meta.name = str("name");
    meta.producer = "lammps";
    meta.producer_version = "(deck written by triaxkit export lammps)";
    meta.lateral_boundary = str("lateral_boundary");
    meta.confining_pressure = number("confining_pressure");
    meta.initial_height = number("initial_height");
    meta.initial_diameter = number("initial_diameter");
    meta.timestep = ro.timestep;
    meta.provenance["source_format"] = "lammps_export";
    meta.provenance["export_folder"] = dir.string();
    meta.provenance["export_source"] = str("source");
    meta.provenance["confining_pressure_source"] = "the export's triaxkit-lammps.toml";
    meta.provenance["platen_positions"] = "the servo atoms of the LAMMPS deck (out/boundary.lammpstrj)";
    if (auto scene = t.at_path("scene").value<std::string>()) {
      std::ifstream in(dir / *scene);
      std::stringstream ss;
      ss << in.rdbuf();
      meta.scene_text = ss.str();
    }
    bonded = meta.lateral_boundary == "bonded_membrane";
    if (bonded) {
      membrane = StepSeries(file("files.membrane"));
      bonds = StepSeries(file("files.bonds"));
      mempairs = StepSeries(file("files.membrane_pairs"));
      mem_first = static_cast<std::int64_t>(number("membrane.first_id"));
      mem_count = static_cast<std::int64_t>(number("membrane.count"));
      ring_bottom = static_cast<std::int64_t>(number("membrane.bottom_ring"));
      ring_top = static_cast<std::int64_t>(number("membrane.top_ring"));
      meta.membrane = MembraneParams{"bonded", number("membrane.youngs_modulus"), number("membrane.poisson_ratio"),
                                     number("membrane.thickness")};
      read_topology(file("files.membrane_topology"));
    }
  }

  void read_topology(const fs::path& p) {
    LineReader lr(p);
    std::string_view line;
    std::vector<std::string_view> f;
    std::int64_t spheres = -1, tris = -1, k = 0;
    while (lr.next(line)) {
      const std::string_view s = trim(line);
      if (s.empty() || s.front() == '#') continue;
      split_blanks(s, f);
      if (f[0] == "spheres" && f.size() == 2) {
        spheres = parse_int(f[1], "spheres", lr.location());
      } else if (f[0] == "triangles" && f.size() == 2) {
        tris = parse_int(f[1], "triangles", lr.location());
        triangles.resize(3, tris);
      } else if (f.size() == 3 && tris >= 0 && k < tris) {
        for (int a = 0; a < 3; ++a) {
          const std::int64_t v = parse_int(f[static_cast<std::size_t>(a)], "vertex", lr.location());
          if (v < 0 || v >= spheres) throw InputError(lr.location(), "vertex " + std::to_string(v) + " out of range");
          triangles(a, k) = v;
        }
        ++k;
      } else {
        throw InputError(lr.location(), "unexpected line");
      }
    }
    if (spheres != mem_count || k != tris) throw InputError(p.string(), "sphere or triangle count does not match");
  }

  /// Platens, stage, wall radius and pressure from the servo atoms.
  void add_boundary(const DumpFrame& b, Frame& f) {
    const int cid = need_column(b, "id"), cx = need_column(b, "x"), cz = need_column(b, "z"),
              cvx = need_column(b, "vx"), cvz = need_column(b, "vz"), cst = need_column(b, "v_b_stage"),
              cp = need_column(b, "v_b_p");
    const char* fcols[6] = {"v_b_fbx", "v_b_fby", "v_b_fbz", "v_b_ftx", "v_b_fty", "v_b_ftz"};
    int cf[6];
    for (int k = 0; k < 6; ++k) cf[k] = need_column(b, fcols[k]);
    std::optional<std::size_t> row[3];
    for (std::size_t r = 0; r < b.rows; ++r)
      for (int k = 0; k < 3; ++k)
        if (b.at(r, static_cast<std::size_t>(cid)) == static_cast<double>(servo[k])) row[k] = r;
    for (int k = 0; k < 3; ++k)
      if (!row[k]) throw InputError(b.header_location(), "servo atom " + std::to_string(servo[k]) + " missing");
    PlatenState p;
    p.bottom_z = b.at(*row[1], static_cast<std::size_t>(cz));
    p.top_z = b.at(*row[2], static_cast<std::size_t>(cz));
    p.bottom_velocity = b.at(*row[1], static_cast<std::size_t>(cvz));
    p.top_velocity = b.at(*row[2], static_cast<std::size_t>(cvz));
    for (int a = 0; a < 3; ++a) {
      p.bottom_force[a] = b.at(*row[0], static_cast<std::size_t>(cf[a]));
      p.top_force[a] = b.at(*row[0], static_cast<std::size_t>(cf[3 + a]));
    }
    f.platens = p;
    const double stage = b.at(*row[0], static_cast<std::size_t>(cst));
    if (stage == 1)
      f.stage = Stage::generation;
    else if (stage == 2)
      f.stage = Stage::consolidation;
    else if (stage == 3)
      f.stage = Stage::shear;
    else
      throw InputError(b.row_location(*row[0]), "column 'v_b_stage': expected 1, 2 or 3");
    f.scalars["confining_pressure"] = b.at(*row[0], static_cast<std::size_t>(cp));
    f.scalars["wall_velocity"] = b.at(*row[0], static_cast<std::size_t>(cvx));
    if (!f.membrane) {
      const double radius = b.at(*row[0], static_cast<std::size_t>(cx));
      f.scalars["wall_radius"] = radius;
      f.scalars["lateral_mean_radius"] = radius;
    }
  }

  /// Groups (1) and (2) from the per-grain wall contact arrays.
  void add_walls(const DumpFrame& w, Frame& f, std::map<std::int64_t, std::int64_t>& index) {
    const int cid = need_column(w, "id"), crad = need_column(w, "radius");
    int col[3][7];
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 7; ++c) col[k][c] = need_column(w, wall_prefix[k] + "[" + std::to_string(c + 1) + "]");
    struct Row {
      std::int64_t body, other;
      Eigen::Vector3d force, point;
    };
    std::vector<Row> platen, lateral;
    for (std::size_t r = 0; r < w.rows; ++r) {
      const double idv = w.at(r, static_cast<std::size_t>(cid));
      auto it = index.find(static_cast<std::int64_t>(idv));
      if (it == index.end())
        throw InputError(w.row_location(r), "atom id " + std::to_string(static_cast<std::int64_t>(idv)) +
                                                " is not in the atom dump of step " + std::to_string(w.step));
      const Eigen::Vector3d x = f.grains.position.col(it->second);
      const double rad = w.at(r, static_cast<std::size_t>(crad));
      for (int k = 0; k < 3; ++k) {
        if (w.at(r, static_cast<std::size_t>(col[k][0])) < 0.5) continue;
        Row row;
        row.body = it->second;
        row.other = k == 2 ? 0 : k;  // platen 0 bottom / 1 top; the lateral wall is body 0
        Eigen::Vector3d wp;
        for (int a = 0; a < 3; ++a) {
          row.force[a] = w.at(r, static_cast<std::size_t>(col[k][1 + a]));
          wp[a] = w.at(r, static_cast<std::size_t>(col[k][4 + a]));
        }
        row.point = overlap_middle(x, rad, wp);
        (k == 2 ? lateral : platen).push_back(row);
      }
    }
    auto to_set = [](const std::vector<Row>& rows) {
      ForceSet s;
      s.resize(rows.size(), false);
      for (std::size_t k = 0; k < rows.size(); ++k) {
        s.force.col(static_cast<Eigen::Index>(k)) = rows[k].force;
        s.point.col(static_cast<Eigen::Index>(k)) = rows[k].point;
        s.body[k] = rows[k].body;
        s.other[k] = rows[k].other;
      }
      return s;
    };
    f.groups[ForceGroup::platen_grain] = to_set(platen);
    if (!f.membrane) f.groups[ForceGroup::membrane_grain] = to_set(lateral);
  }

  /// Contacts and bonds of group (6): pairs of membrane spheres, force on the first by the second.
  struct InternalForces {
    std::vector<std::array<std::int64_t, 2>> pairs;
    std::vector<Eigen::Vector3d> force, point, branch;
    void add(std::int64_t i, std::int64_t j, const Eigen::Vector3d& f, const Eigen::Vector3d& p,
             const Eigen::Vector3d& b) {
      pairs.push_back({i, j});
      force.push_back(f);
      point.push_back(p);
      branch.push_back(b);
    }
  };

  /// The membrane spheres of a frame; `total` receives their pre-damping forces, `pressure` the
  /// deck's pressure force on each.
  MembraneState membrane_spheres(const DumpFrame& m, Matrix3X& total, Matrix3X& pressure) const {
    const int cid = need_column(m, "id"), cx = need_column(m, "x"), cvx = need_column(m, "vx"),
              cr = need_column(m, "radius"), cm = need_column(m, "mass"), cf = need_column(m, "f_fcm[1]"),
              cpx = need_column(m, "v_pfx");
    if (static_cast<std::int64_t>(m.rows) != mem_count)
      throw InputError(m.header_location(),
                       std::to_string(m.rows) + " membrane spheres, expected " + std::to_string(mem_count));
    MembraneState s;
    s.kind = MembraneKind::bonded;
    const Eigen::Index n = static_cast<Eigen::Index>(mem_count);
    s.node_position.resize(3, n);
    s.node_velocity.resize(3, n);
    s.node_radius.resize(n);
    s.node_mass.resize(n);
    s.node_ring.assign(static_cast<std::size_t>(n), -1);
    total.resize(3, n);
    pressure.resize(3, n);
    for (std::size_t r = 0; r < m.rows; ++r) {
      const std::int64_t k = static_cast<std::int64_t>(m.at(r, static_cast<std::size_t>(cid))) - mem_first;
      if (k < 0 || k >= n) throw InputError(m.row_location(r), "membrane atom id out of range");
      for (int a = 0; a < 3; ++a) {
        s.node_position(a, k) = m.at(r, static_cast<std::size_t>(cx + a));
        s.node_velocity(a, k) = m.at(r, static_cast<std::size_t>(cvx + a));
        total(a, k) = m.at(r, static_cast<std::size_t>(cf + a));
      }
      pressure(0, k) = m.at(r, static_cast<std::size_t>(cpx));
      pressure(1, k) = m.at(r, static_cast<std::size_t>(cpx + 1));
      pressure(2, k) = 0;
      s.node_radius[k] = m.at(r, static_cast<std::size_t>(cr));
      s.node_mass[k] = m.at(r, static_cast<std::size_t>(cm));
      s.node_ring[static_cast<std::size_t>(k)] = k < ring_bottom ? 0 : (k < ring_bottom + ring_top ? 1 : -1);
    }
    s.facets = triangles;
    return s;
  }

  /// The bonds of the frame (out/bonds.local) into s.bonds and group (6).
  void add_bonds(std::int64_t step, MembraneState& s, InternalForces& g6) {
    const DumpFrame* b = bonds.at(step);
    if (!b) return;
    const Eigen::Index n = static_cast<Eigen::Index>(mem_count);
    const int c1 = need_column(*b, "c_bp[1]"), c2 = need_column(*b, "c_bp[2]"), cfx = need_column(*b, "c_bl[3]");
    s.bonds.resize(2, static_cast<Eigen::Index>(b->rows));
    for (std::size_t r = 0; r < b->rows; ++r) {
      const std::int64_t i = static_cast<std::int64_t>(b->at(r, static_cast<std::size_t>(c1))) - mem_first,
                         j = static_cast<std::int64_t>(b->at(r, static_cast<std::size_t>(c2))) - mem_first;
      if (i < 0 || j < 0 || i >= n || j >= n) throw InputError(b->row_location(r), "bond atom id out of range");
      s.bonds(0, static_cast<Eigen::Index>(r)) = i;
      s.bonds(1, static_cast<Eigen::Index>(r)) = j;
      Eigen::Vector3d fij;
      for (int a = 0; a < 3; ++a) fij[a] = b->at(r, static_cast<std::size_t>(cfx + a));
      g6.add(i, j, fij, 0.5 * (s.node_position.col(i) + s.node_position.col(j)),
             s.node_position.col(j) - s.node_position.col(i));
    }
  }

  /// (2) grain-membrane contacts (returned) and (6) membrane-membrane contacts from the typed pair dump.
  ForceSet membrane_contacts(std::int64_t step, const MembraneState& s, const Frame& f,
                             const std::map<std::int64_t, std::int64_t>& grain_index, InternalForces& g6) {
    const Eigen::Index n = static_cast<Eigen::Index>(mem_count);
    std::vector<std::int64_t> b2, o2;
    std::vector<Eigen::Vector3d> f2, p2;
    if (const DumpFrame* q = mempairs.at(step)) {
      const int ci = need_column(*q, "c_ppm[1]"), cj = need_column(*q, "c_ppm[2]"), cti = need_column(*q, "c_ppm[3]"),
                ctj = need_column(*q, "c_ppm[4]"), cfx = need_column(*q, "c_plm[3]");
      for (std::size_t r = 0; r < q->rows; ++r) {
        const int ti = static_cast<int>(q->at(r, static_cast<std::size_t>(cti))),
                  tj = static_cast<int>(q->at(r, static_cast<std::size_t>(ctj)));
        if (ti != 3 && tj != 3) continue;
        const std::int64_t ii = static_cast<std::int64_t>(q->at(r, static_cast<std::size_t>(ci))),
                           jj = static_cast<std::int64_t>(q->at(r, static_cast<std::size_t>(cj)));
        Eigen::Vector3d fi;  // on ii by jj
        for (int a = 0; a < 3; ++a) fi[a] = q->at(r, static_cast<std::size_t>(cfx + a));
        if (ti == 3 && tj == 3) {
          const std::int64_t i = ii - mem_first, j = jj - mem_first;
          const Eigen::Vector3d xi = s.node_position.col(i), xj = s.node_position.col(j);
          const double d = (xj - xi).norm(), delta = s.node_radius[i] + s.node_radius[j] - d;
          g6.add(i, j, fi, xi + (s.node_radius[i] - 0.5 * delta) / d * (xj - xi), xj - xi);
          continue;
        }
        const bool grain_first = ti == 1;
        const std::int64_t gid = grain_first ? ii : jj, sid = (grain_first ? jj : ii) - mem_first;
        auto it = grain_index.find(gid);
        if (it == grain_index.end() || sid < 0 || sid >= n)
          throw InputError(q->row_location(r), "contact atom id out of range");
        const Eigen::Vector3d xg = f.grains.position.col(it->second), xs = s.node_position.col(sid);
        const double rg = f.grains.radius[it->second], d = (xs - xg).norm(), delta = rg + s.node_radius[sid] - d;
        b2.push_back(it->second);
        o2.push_back(sid);
        f2.push_back(grain_first ? fi : Eigen::Vector3d(-fi));
        p2.push_back(xg + (rg - 0.5 * delta) / d * (xs - xg));
      }
    }
    ForceSet g2;
    g2.resize(b2.size(), false);
    for (std::size_t k = 0; k < b2.size(); ++k) {
      g2.force.col(static_cast<Eigen::Index>(k)) = f2[k];
      g2.point.col(static_cast<Eigen::Index>(k)) = p2[k];
      g2.body[k] = b2[k];
      g2.other[k] = o2[k];
    }
    return g2;
  }

  static ForceSet internal_set(const InternalForces& in) {
    ForceSet g6;
    g6.resize(in.pairs.size(), true);
    for (std::size_t k = 0; k < in.pairs.size(); ++k) {
      g6.force.col(static_cast<Eigen::Index>(k)) = in.force[k];
      g6.point.col(static_cast<Eigen::Index>(k)) = in.point[k];
      g6.branch.col(static_cast<Eigen::Index>(k)) = in.branch[k];
      g6.body[k] = in.pairs[k][0];
      g6.other[k] = in.pairs[k][1];
    }
    return g6;
  }

  /// (5) pressure on the free spheres; (4) the platens hold the attached ones: minus their total
  /// force; the membrane resultant is the total force of the free spheres.
  static void add_pressure_and_rings(const MembraneState& s, const Matrix3X& total, const Matrix3X& pressure,
                                     Frame& f) {
    ForceSet g4, g5;
    std::vector<Eigen::Index> att, fr;
    for (Eigen::Index k = 0; k < s.node_position.cols(); ++k)
      (s.node_ring[static_cast<std::size_t>(k)] >= 0 ? att : fr).push_back(k);
    g5.resize(fr.size(), false);
    for (std::size_t k = 0; k < fr.size(); ++k) {
      g5.force.col(static_cast<Eigen::Index>(k)) = pressure.col(fr[k]);
      g5.point.col(static_cast<Eigen::Index>(k)) = s.node_position.col(fr[k]);
      g5.body[k] = fr[k];
      g5.other[k] = -1;
    }
    g4.resize(att.size(), false);
    Matrix3X resultant = total;
    for (std::size_t k = 0; k < att.size(); ++k) {
      g4.force.col(static_cast<Eigen::Index>(k)) = -total.col(att[k]);
      g4.point.col(static_cast<Eigen::Index>(k)) = s.node_position.col(att[k]);
      g4.body[k] = att[k];
      g4.other[k] = s.node_ring[static_cast<std::size_t>(att[k])];
      resultant.col(att[k]).setZero();
    }
    f.groups[ForceGroup::fluid_membrane] = std::move(g5);
    f.groups[ForceGroup::oring] = std::move(g4);
    f.membrane_resultant = resultant;
  }

  /// The bonded membrane: state, (2), (4), (5), (6), membrane resultants.
  void add_membrane(const DumpFrame& m, Frame& f, std::map<std::int64_t, std::int64_t>& grain_index) {
    Matrix3X total, pressure;
    MembraneState s = membrane_spheres(m, total, pressure);
    InternalForces g6;  // bonds first, then membrane-membrane contacts
    add_bonds(m.step, s, g6);
    f.groups[ForceGroup::membrane_grain] = membrane_contacts(m.step, s, f, grain_index, g6);
    f.groups[ForceGroup::membrane_internal] = internal_set(g6);
    add_pressure_and_rings(s, total, pressure, f);
    f.membrane = std::move(s);
  }

  std::optional<Frame> next() {
    std::optional<Frame> f = grains->next();
    if (!f) return std::nullopt;
    std::map<std::int64_t, std::int64_t> index;
    for (std::size_t k = 0; k < f->grains.id.size(); ++k) index[f->grains.id[k]] = static_cast<std::int64_t>(k);
    if (bonded)
      if (const DumpFrame* m = membrane.at(f->step)) add_membrane(*m, *f, index);
    const DumpFrame* b = boundary.at(f->step);
    if (!b) throw InputError(meta_file, "out/boundary.lammpstrj has no frame for step " + std::to_string(f->step));
    add_boundary(*b, *f);
    const DumpFrame* w = walls.at(f->step);
    if (!w) throw InputError(meta_file, "out/walls.lammpstrj has no frame for step " + std::to_string(f->step));
    add_walls(*w, *f, index);
    // the grain resultant is the pre-damping force (fix store/force); box scalars of a fixed box mean nothing here
    for (const char* k : {"box_xlo", "box_xhi", "box_ylo", "box_yhi", "box_zlo", "box_zhi"}) f->scalars.erase(k);
    return f;
  }
};

LammpsExportSource::LammpsExportSource(const fs::path& path) : impl_(std::make_unique<Impl>(path)) {}
LammpsExportSource::~LammpsExportSource() = default;
const RunMeta& LammpsExportSource::meta() const { return impl_->meta; }
std::optional<Frame> LammpsExportSource::next() { return impl_->next(); }

}  // namespace tx::readers
