#include "exporters/lammps_export.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "sim/contact/registry.hpp"
#include "core/run_io.hpp"
#include "exporters/lammps_contact.hpp"
#include "exporters/lammps_deck.hpp"
#include "exporters/lammps_state.hpp"

namespace tx::exporters {

namespace fs = std::filesystem;

namespace {

/// Every scene key the export maps (or knowingly leaves to LAMMPS). A key it does not know
/// (a newer scene, e.g. clumps) is refused rather than silently dropped.
const std::set<std::string>& known_keys() {
  static const std::set<std::string> k = {
      "name", "seed", "sample.height", "sample.diameter", "grains.count", "grains.void_ratio", "grains.d50",
      "grains.cu", "grains.density", "grains.mass_scaling", "grains.placement_scale", "grains.growth_steps",
      // the deck's own growth protocol does not use our generation control (docs/lammps-export.md)
      "grains.compaction_stress", "grains.handover_stress_ratio", "contact.law", "materials.grain_grain.youngs_modulus",
      "materials.grain_grain.poisson_ratio", "materials.grain_grain.friction", "materials.grain_grain.restitution",
      "materials.grain_platen.youngs_modulus", "materials.grain_platen.poisson_ratio",
      "materials.grain_platen.friction", "materials.grain_platen.restitution",
      "materials.grain_membrane.youngs_modulus", "materials.grain_membrane.poisson_ratio",
      "materials.grain_membrane.friction", "materials.grain_membrane.restitution", "damping.local", "lateral.model",
      "lateral.servo_gain", "lateral.max_velocity", "membrane.youngs_modulus", "membrane.poisson_ratio",
      "membrane.thickness", "membrane.density", "membrane.mass_scaling", "membrane.layers", "membrane.rings",
      "membrane.nodes_per_layer", "membrane.sphere_radius", "membrane.arrangement", "membrane.local_damping",
      "membrane.stop_on_escape", "loading.confining_pressure", "loading.ramp_time", "loading.equilibrium_tolerance",
      "loading.resultant_tolerance", "loading.pressure_tolerance", "loading.max_consolidation_steps",
      "loading.shear_velocity", "loading.target_axial_strain", "loading.platen_servo_gain",
      "loading.platen_max_velocity", "output.every_steps", "output.every_strain", "numerics.timestep_safety",
      "numerics.timestep", "numerics.skin", "numerics.threads", "numerics.check_every"};
  return k;
}

/// A key of a contact law's own (materials.<table>.<leaf>): unused by hertz_mindlin, the one law exported.
bool law_key(const std::string& key) {
  bool found = false;
  sim::contact::for_each_law([&](auto t) {
    for (const auto& lk : decltype(t)::type::keys)
      found = found || (key.rfind("materials.", 0) == 0 && key.size() > lk.leaf.size() &&
                        key.compare(key.size() - lk.leaf.size(), lk.leaf.size(), lk.leaf) == 0 &&
                        key[key.size() - lk.leaf.size() - 1] == '.');
  });
  return found;
}

void check_scene(const sim::Scene& s) {
  for (const auto& [key, value] : s.canonical)
    if (!known_keys().count(key) && !law_key(key))
      throw InputError(s.location(key), key +
                                            ": the LAMMPS export does not know this scene key, so it cannot map it "
                                            "(clumps, when they exist, would go to fix rigid/small; not exported yet)");
  if (s.contact_law != "hertz_mindlin")
    throw InputError(s.location("contact.law"), "contact.law = " + s.contact_law +
                                                    ": only hertz_mindlin is mapped to LAMMPS (pair_style granular "
                                                    "hertz/material + mindlin); use --set contact.law=hertz_mindlin");
  if (s.lateral_model == "faceted")
    throw InputError(s.location("lateral.model"),
                     "lateral.model = faceted: the faceted CST membrane (triangle elements with membrane stiffness and "
                     "a follower pressure) has no counterpart in LAMMPS 29Sep2021, so it is not exported; use --set "
                     "lateral.model=rigid_servo_cylinder");
  if (s.lateral_model == "bonded")
    throw InputError(
        s.location("lateral.model"),
        "lateral.model = bonded: not exported yet (harmonic bonds can express Eq. 1's normal springs, "
        "exactly only at membrane.poisson_ratio = 1/3 where its shear springs vanish, and that deck has not "
        "been checked against our bonded runs); use --set lateral.model=rigid_servo_cylinder");
  if (s.lateral_model != "rigid_servo_cylinder")
    throw InputError(s.location("lateral.model"), "lateral.model = " + s.lateral_model + ": not exported to LAMMPS");
}

/// Scene keys whose values differ between the scene given and the run's (from its provenance).
std::vector<std::string> scene_differences(const sim::Scene& s, const std::string& canonical) {
  std::vector<std::string> out;
  std::istringstream in(canonical);
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t eq = line.find(" = ");
    if (eq == std::string::npos) continue;
    const std::string key = line.substr(0, eq), value = line.substr(eq + 3);
    auto it = s.canonical.find(key);
    if (it != s.canonical.end() && it->second != value)
      out.push_back(key + " (run " + value + ", now " + it->second + ")");
  }
  return out;
}

std::string canonical_scene_toml(const sim::Scene& s) {
  // every key resolved, in SI (the numbers of Scene::canonical), grouped by table
  std::map<std::string, std::vector<std::pair<std::string, std::string>>> tables;
  for (const auto& [key, value] : s.canonical) {
    const std::size_t dot = key.rfind('.');
    tables[dot == std::string::npos ? "" : key.substr(0, dot)].emplace_back(
        dot == std::string::npos ? key : key.substr(dot + 1), value);
  }
  std::ostringstream o;
  o << "# The scene as exported (" << s.source << "), every key resolved, SI units.\n";
  auto quoted = [&](const std::string& table, const std::string& key, const std::string& v) {
    const std::string full = table.empty() ? key : table + "." + key;
    const bool text =
        full == "name" || full == "lateral.model" || full == "membrane.arrangement" || full == "contact.law";
    if (text) return "\"" + v + "\"";
    if (full == "membrane.stop_on_escape") return std::string(v == "1" ? "true" : "false");
    return v;
  };
  for (const auto& [k, v] : tables[""]) o << k << " = " << quoted("", k, v) << "\n";
  for (const auto& [table, kv] : tables) {
    if (table.empty()) continue;
    o << "\n[" << table << "]\n";
    for (const auto& [k, v] : kv) o << k << " = " << quoted(table, k, v) << "\n";
  }
  return o.str();
}

void write_file(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  if (!out) throw InputError(p.string(), "cannot write");
  out << text;
  if (!out) throw InputError(p.string(), "write failed");
}

std::string data_header(const std::string& comment, std::size_t atoms, int atom_types, const double box[6],
                        const std::string& extra) {
  std::ostringstream o;
  o << "# " << comment << "\n\n" << atoms << " atoms\n" << atom_types << " atom types\n" << extra << "\n";
  o << num(box[0]) << " " << num(box[1]) << " xlo xhi\n"
    << num(box[2]) << " " << num(box[3]) << " ylo yhi\n"
    << num(box[4]) << " " << num(box[5]) << " zlo zhi\n";
  return o.str();
}

/// One Atoms line: sphere "id type d rho x y z", hybrid sphere bond "id type x y z d rho mol".
std::string atom_line(bool hybrid, std::int64_t id, int type, double diameter, double density, const Eigen::Vector3d& x,
                      int molecule) {
  std::ostringstream o;
  if (hybrid)
    o << id << " " << type << " " << num(x[0]) << " " << num(x[1]) << " " << num(x[2]) << " " << num(diameter) << " "
      << num(density) << " " << molecule << "\n";
  else
    o << id << " " << type << " " << num(diameter) << " " << num(density) << " " << num(x[0]) << " " << num(x[1]) << " "
      << num(x[2]) << "\n";
  return o.str();
}

double sphere_density(double mass, double radius) { return mass / (4.0 / 3.0 * M_PI * radius * radius * radius); }

struct BondTypes {
  std::vector<int> type;           ///< per bond, 1-based
  std::vector<double> rest, h, v;  ///< per type
};

/// Bond types: one per distinct rest length (a lattice has a few; a state's recovered lengths
/// are grouped to 1e-12 m), with the horizontal and vertical extent at creation for scaling.
BondTypes bond_types(const MembraneExport& m) {
  BondTypes bt;
  std::map<std::pair<long long, long long>, int> index;
  for (Eigen::Index b = 0; b < m.bonds.cols(); ++b) {
    const Eigen::Vector3d dx = m.position.col(m.bonds(1, b)) - m.position.col(m.bonds(0, b));
    const double h = std::hypot(dx[0], dx[1]), v = std::abs(dx[2]);
    std::pair<long long, long long> key;
    if (m.on_at_start)
      key = {std::llround(m.rest_length[b] * 1e12), 0};
    else
      key = {std::llround(h * 1e12), std::llround(v * 1e12)};
    auto [it, added] = index.emplace(key, static_cast<int>(bt.rest.size()) + 1);
    if (added) {
      bt.rest.push_back(m.rest_length[b]);
      bt.h.push_back(h);
      bt.v.push_back(v);
    }
    bt.type.push_back(it->second);
  }
  return bt;
}

/// Spheres in membrane.data order: bottom ring, top ring, free.
std::vector<Eigen::Index> membrane_order(const MembraneExport& m) {
  std::vector<Eigen::Index> order;
  for (int pass = 0; pass < 3; ++pass)
    for (Eigen::Index i = 0; i < m.radius.size(); ++i) {
      const int r = m.ring[static_cast<std::size_t>(i)];
      if ((pass == 0 && r == 0) || (pass == 1 && r == 1) || (pass == 2 && r != 0 && r != 1)) order.push_back(i);
    }
  return order;
}

fs::path weak(const fs::path& p) {
  std::error_code ec;
  fs::path w = fs::weakly_canonical(fs::absolute(p), ec);
  return ec ? fs::absolute(p) : w;
}

bool inside(const fs::path& child, const fs::path& dir) {
  const fs::path c = weak(child), d = weak(dir);
  auto ci = c.begin(), di = d.begin();
  for (; di != d.end() && !di->empty(); ++di, ++ci)
    if (ci == c.end() || *ci != *di) return false;
  return true;
}

/// Refuses an output that would contain an input, or an existing folder without --overwrite.
void check_output(const fs::path& out, const LammpsExportOptions& opt) {
  if (out.empty()) throw InputError("-o", "an output folder is required");
  std::vector<fs::path> inputs = opt.inputs;
  if (opt.from_run) inputs.push_back(*opt.from_run);
  for (const fs::path& in : inputs)
    if (!in.empty() && inside(in, out))
      throw InputError(out.string(), "the output folder would contain (and replace) the input " + in.string() +
                                         "; choose another folder");
  if (fs::exists(out)) {
    if (!fs::is_directory(out)) throw InputError(out.string(), "exists and is not a folder");
    if (!fs::is_empty(out) && !opt.overwrite)
      throw InputError(out.string(), "exists and is not empty; give --overwrite to replace it");
  }
}

/// Notes of a --from export: scene keys that differ from the run's, the springs not carried.
void add_run_notes(const sim::Scene& s, const fs::path& run, std::vector<std::string>& notes) {
  RunReader reader(run);
  auto it = reader.meta().provenance.find("scene_canonical");
  if (it != reader.meta().provenance.end())
    for (const std::string& d : scene_differences(s, it->second)) notes.push_back("scene differs from the run's: " + d);
  notes.push_back(
      "LAMMPS data files carry no tangential contact springs: the state's springs start at zero "
      "and the deck consolidates again at p before the shear");
}

/// Ids, box, rim width, curvature factor and bond types of the export.
DeckLayout deck_layout(const sim::Scene& s, const ExportState& st, BondTypes& bt) {
  const Eigen::Index n = st.position.cols();
  DeckLayout L;
  L.grains = n;
  L.servo_cylinder = n + 1;
  L.servo_bottom = n + 2;
  L.servo_top = n + 3;
  const double rmax = st.radius.maxCoeff(), rmin = st.radius.minCoeff();
  const double half = 2 * st.cylinder_radius + 4 * rmax;
  L.box[0] = L.box[2] = -half;
  L.box[1] = L.box[3] = half;
  L.box[4] = std::min(st.bottom_z, st.position.row(2).minCoeff()) - 4 * rmax;
  L.box[5] = std::max(st.top_z, st.position.row(2).maxCoeff()) + 4 * rmax;
  L.rim_width = rmax + 0.25 * s.d50;
  L.curvature_factor = cylinder_curvature_factor(st.cylinder_radius, rmin, rmax).factor;
  if (st.membrane) {
    const MembraneExport& m = *st.membrane;
    L.membrane_first = n + 4;
    L.membrane_count = m.radius.size();
    bt = bond_types(m);
    L.bond_type_rest = bt.rest;
    L.bond_type_h = bt.h;
    L.bond_type_v = bt.v;
    L.membrane_ref_radius = m.centre_radius - (m.radius.size() ? m.radius[0] : 0.0);
    L.membrane_ref_bottom = m.bottom_z;
    L.membrane_ref_top = m.top_z;
  }
  return L;
}

std::string curvature_note(const ExportState& st) {
  const CurvatureFactor c = cylinder_curvature_factor(st.cylinder_radius, st.radius.minCoeff(), st.radius.maxCoeff());
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "lateral wall k_n x %.5f: LAMMPS takes a grain's contact radius inside a cylinder as 2rR/(2R - r), "
                "Hertz r R/(R - r); with this factor the wall force of every grain size present is within %.2f %% of "
                "triaxkit's",
                c.factor, 100 * c.max_error);
  return buf;
}

/// grains.data: the grains (type 1) and the three servo atoms (type 2).
std::string grains_data(const sim::Scene& s, const ExportState& st, const DeckLayout& L, const BondTypes& bt) {
  const Eigen::Index n = st.position.cols();
  const bool hybrid = st.membrane.has_value();
  std::string extra;
  if (st.membrane)
    extra = std::to_string(bt.rest.size()) + " bond types\n6 extra bond per atom\n12 extra special per atom\n";
  std::ostringstream o;
  o << data_header("triaxkit export of '" + s.name + "': " + std::to_string(n) + " grains (type 1, final diameters" +
                       (st.generate ? ", grown from f0 x size in the deck" : "") + ") and 3 servo atoms (type 2)" +
                       (hybrid ? "; membrane spheres in membrane.data (type 3)" : ""),
                   static_cast<std::size_t>(n) + 3, hybrid ? 3 : 2, L.box, extra);
  o << "\nAtoms # " << (hybrid ? "hybrid" : "sphere") << "\n\n";
  for (Eigen::Index i = 0; i < n; ++i)
    o << atom_line(hybrid, i + 1, 1, 2 * st.radius[i], sphere_density(st.mass[i], st.radius[i]), st.position.col(i), 0);
  const double servo_d = 1e-3 * st.radius.minCoeff();
  const bool parked = st.membrane && st.membrane->on_at_start;  // no rigid wall when the membrane is on
  const double rx = parked ? 0.95 * L.box[1] : st.cylinder_radius;
  o << atom_line(hybrid, n + 1, 2, servo_d, 1000, Eigen::Vector3d(rx, 0, 0.5 * (st.bottom_z + st.top_z)), 0);
  o << atom_line(hybrid, n + 2, 2, servo_d, 1000, Eigen::Vector3d(0, 0, st.bottom_z), 0);
  o << atom_line(hybrid, n + 3, 2, servo_d, 1000, Eigen::Vector3d(0, 0, st.top_z), 0);
  o << "\nVelocities\n\n";
  for (Eigen::Index i = 0; i < n; ++i)
    o << i + 1 << " " << num(st.velocity(0, i)) << " " << num(st.velocity(1, i)) << " " << num(st.velocity(2, i)) << " "
      << num(st.angular_velocity(0, i)) << " " << num(st.angular_velocity(1, i)) << " "
      << num(st.angular_velocity(2, i)) << "\n";
  for (Eigen::Index i = n + 1; i <= n + 3; ++i) o << i << " 0 0 0 0 0 0\n";
  return o.str();
}

/// membrane.data (spheres, bonds, pressure areas) and membrane_topology.txt (triangles for the reader).
void write_membrane(const sim::Scene& s, const MembraneExport& m, const DeckLayout& L, const BondTypes& bt,
                    const fs::path& stage) {
  const std::vector<Eigen::Index> order = membrane_order(m);
  std::vector<std::int64_t> pos_of(static_cast<std::size_t>(m.radius.size()));
  for (std::size_t k = 0; k < order.size(); ++k)
    pos_of[static_cast<std::size_t>(order[k])] = static_cast<std::int64_t>(k);
  std::ostringstream o;
  const std::string extra =
      std::to_string(m.bonds.cols()) + " bonds\n" + std::to_string(bt.rest.size()) + " bond types\n";
  o << data_header("triaxkit export of '" + s.name + "': bonded membrane, bottom ring, top ring, free spheres (type 3)",
                   order.size(), 3, L.box, extra);
  o << "\nAtoms # hybrid\n\n";
  for (std::size_t k = 0; k < order.size(); ++k) {
    const Eigen::Index i = order[k];
    o << atom_line(true, static_cast<std::int64_t>(k) + 1, 3, 2 * m.radius[i], sphere_density(m.mass[i], m.radius[i]),
                   m.position.col(i), 1);
  }
  o << "\nVelocities\n\n";
  for (std::size_t k = 0; k < order.size(); ++k) {
    const Eigen::Index i = order[k];
    o << k + 1 << " " << num(m.velocity(0, i)) << " " << num(m.velocity(1, i)) << " " << num(m.velocity(2, i))
      << " 0 0 0\n";
  }
  o << "\nBonds\n\n";
  for (Eigen::Index b = 0; b < m.bonds.cols(); ++b)
    o << b + 1 << " " << bt.type[static_cast<std::size_t>(b)] << " "
      << pos_of[static_cast<std::size_t>(m.bonds(0, b))] + 1 << " "
      << pos_of[static_cast<std::size_t>(m.bonds(1, b))] + 1 << "\n";
  o << "\nPressureAreas\n\n";
  for (std::size_t k = 0; k < order.size(); ++k) {
    const Eigen::Index i = order[k];
    const double rho0 = std::hypot(m.position(0, i), m.position(1, i));
    o << k + 1 << " " << num(m.pressure_area[i] / rho0) << "\n";
  }
  write_file(stage / "membrane.data", o.str());
  // topology for the reader: triangles and bonds in membrane.data order (0-based)
  std::ostringstream t;
  t << "# triaxkit membrane topology: sphere k (0-based, membrane.data order) has LAMMPS id " << L.membrane_first
    << " + k\nspheres " << order.size() << "\ntriangles " << m.triangles.cols() << "\n";
  for (Eigen::Index c = 0; c < m.triangles.cols(); ++c)
    t << pos_of[static_cast<std::size_t>(m.triangles(0, c))] << " "
      << pos_of[static_cast<std::size_t>(m.triangles(1, c))] << " "
      << pos_of[static_cast<std::size_t>(m.triangles(2, c))] << "\n";
  write_file(stage / "membrane_topology.txt", t.str());
}

/// triaxkit-lammps.toml: what `triaxkit analyze DIR` reads.
std::string meta_toml(const sim::Scene& s, const ExportState& st, const DeckLayout& L) {
  std::ostringstream o;
  o << "# Written by `triaxkit export lammps`; read by `triaxkit analyze DIR` (docs/lammps-export.md).\n";
  o << "format = \"triaxkit-lammps-export\"\nversion = 1\n";
  o << "name = \"" << s.name << "\"\nscene = \"scene.toml\"\n";
  o << "source = \"" << st.source << "\"\n";
  o << "lateral_boundary = \"" << (st.membrane ? "bonded_membrane" : "rigid_servo_cylinder") << "\"\n";
  o << "confining_pressure = " << num(s.confining_pressure) << "   # Pa\n";
  o << "initial_height = " << num(st.top_z - st.bottom_z) << "   # m, at the start of the deck\n";
  o << "initial_diameter = " << num(2 * st.cylinder_radius) << "   # m\n";
  o << "timestep = " << num(st.timestep) << "   # s (the deck's dt; after a jammed generation it is smaller)\n";
  o << "units = \"si\"\n";
  o << "\n[files]\natoms = \"out/atoms.lammpstrj\"\npairs = \"out/pairs.local\"\nwalls = \"out/walls.lammpstrj\"\n"
       "boundary = \"out/boundary.lammpstrj\"\n";
  if (st.membrane)
    o << "membrane = \"out/membrane.lammpstrj\"\nbonds = \"out/bonds.local\"\nmembrane_pairs = "
         "\"out/mempairs.local\"\n"
         "membrane_topology = \"membrane_topology.txt\"\n";
  o << "\n[columns]\natom_force = \"f_fc[1] f_fc[2] f_fc[3]\"   # contact forces before the local damping\n";
  o << "\n[servo]   # atom ids whose coordinates are the boundary: x = wall radius, z = platen faces\n";
  o << "cylinder = " << L.servo_cylinder << "\nbottom = " << L.servo_bottom << "\ntop = " << L.servo_top << "\n";
  o << "\n[walls]   # per-atom contact arrays (flag fx fy fz wall-point x y z) in out/walls.lammpstrj\n"
       "bottom = \"f_wb\"\ntop = \"f_wt\"\nlateral = \"f_wc\"\n";
  if (st.membrane) {
    std::int64_t nb = 0, nt = 0;
    for (std::int8_t r : st.membrane->ring) (r == 0 ? nb : (r == 1 ? nt : nb)) += (r == 0 || r == 1) ? 1 : 0;
    o << "\n[membrane]   # ids first_id.. : bottom ring, top ring, free spheres\nfirst_id = " << L.membrane_first
      << "\ncount = " << L.membrane_count << "\nbottom_ring = " << nb << "\ntop_ring = " << nt << "\n";
    o << "youngs_modulus = " << num(s.membrane.youngs_modulus) << "\npoisson_ratio = " << num(s.membrane.poisson_ratio)
      << "\nthickness = " << num(s.membrane.thickness) << "\n";
  }
  return o.str();
}

/// README.md: the command, the files, what is approximated.
std::string readme(const sim::Scene& s, const ExportState& st, const LammpsExportOptions& opt,
                   const LammpsExportSummary& sum) {
  const fs::path& out = opt.out_dir;
  std::ostringstream o;
  o << "# LAMMPS export of the scene `" << s.name << "`\n\n";
  o << "Written by `" << (opt.command_line.empty() ? std::string("triaxkit export lammps") : opt.command_line)
    << "`.\n";
  o << "Start: " << st.source << "; " << st.position.cols() << " grains";
  if (st.membrane) o << ", " << st.membrane->radius.size() << " membrane spheres";
  o << "; dt = " << num(st.timestep) << " s.\n\n";
  o << "## Run\n\n```\ncd " << out.string()
    << "\nmpirun -np 2 lmp -in in.triaxkit        # or: lmp -in in.triaxkit (one rank)\n"
    << "triaxkit analyze .                        # no options: V, H and p come from triaxkit-lammps.toml\n```\n\n";
  o << "On a cluster: the same deck, more ranks (`mpirun -np 64 lmp -in in.triaxkit`, or `srun lmp -in "
       "in.triaxkit`);\n"
       "LAMMPS splits the box into one brick per rank. Dumps are written by rank 0 into `out/`.\n\n";
  o << "## Files\n\n"
       "| file | what |\n|---|---|\n"
       "| `in.triaxkit` | the deck: stages 1 generation (only without --from), 2 consolidation, 3 shear |\n"
       "| `grains.data` | the grains and the three servo atoms |\n";
  if (st.membrane) o << "| `membrane.data`, `membrane_topology.txt` | the bonded membrane and its triangulation |\n";
  o << "| `scene.toml` | the scene, every key resolved (SI) |\n"
       "| `triaxkit-lammps.toml` | what `triaxkit analyze` reads |\n"
       "| `out/` | dumps: atoms, pair contacts, wall contacts, boundary state per frame |\n\n";
  o << "## What is approximated (everything else maps exactly; docs/lammps-export.md)\n\n";
  for (const std::string& note : sum.notes) o << "- " << note << "\n";
  return o.str();
}

/// Moves the staged folder to `out` (an existing one is renamed away first, then removed).
void swap_in(const fs::path& stage, const fs::path& abs_out) {
  if (fs::exists(abs_out)) {
    const fs::path old = abs_out.parent_path() / (abs_out.filename().string() + ".old-" + std::to_string(::getpid()));
    fs::remove_all(old);
    fs::rename(abs_out, old);
    fs::rename(stage, abs_out);
    fs::remove_all(old);
  } else {
    fs::rename(stage, abs_out);
  }
}

}  // namespace

LammpsExportSummary export_lammps(const sim::Scene& s, const LammpsExportOptions& opt) {
  check_scene(s);
  const fs::path out = opt.out_dir;
  check_output(out, opt);

  ExportState st = opt.from_run ? frame_state(s, opt.from_run->string(), opt.frame) : generated_state(s);
  LammpsExportSummary sum;
  sum.out_dir = out;
  sum.source = st.source;
  sum.notes = st.notes;
  if (opt.from_run) add_run_notes(s, *opt.from_run, sum.notes);

  BondTypes bt;
  const DeckLayout L = deck_layout(s, st, bt);
  sum.grains = static_cast<std::size_t>(st.position.cols());
  if (st.membrane) sum.membrane_spheres = static_cast<std::size_t>(st.membrane->radius.size());
  std::vector<std::string> deck_notes;
  const std::string deck = lammps_deck(s, st, L, deck_notes);
  sum.notes.insert(sum.notes.end(), deck_notes.begin(), deck_notes.end());
  sum.notes.push_back(curvature_note(st));
  sum.run_command = "cd " + out.string() + " && mpirun -np 2 lmp -in in.triaxkit";

  // staging folder beside the output, swapped in at the end (an existing folder is never half-overwritten)
  const fs::path abs_out = fs::absolute(out);
  const fs::path stage = abs_out.parent_path() / (abs_out.filename().string() + ".tmp-" + std::to_string(::getpid()));
  fs::remove_all(stage);
  fs::create_directories(stage / "out");
  try {
    write_file(stage / "grains.data", grains_data(s, st, L, bt));
    if (st.membrane) write_membrane(s, *st.membrane, L, bt, stage);
    write_file(stage / "in.triaxkit", deck);
    write_file(stage / "scene.toml", canonical_scene_toml(s));
    write_file(stage / kLammpsMetaFile, meta_toml(s, st, L));
    write_file(stage / "README.md", readme(s, st, opt, sum));
  } catch (...) {
    fs::remove_all(stage);
    throw;
  }
  swap_in(stage, abs_out);
  return sum;
}

}  // namespace tx::exporters
