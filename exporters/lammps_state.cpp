#include "exporters/lammps_state.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <random>

#include "core/error.hpp"
#include "core/line_reader.hpp"
#include "core/run_io.hpp"
#include "exporters/lammps_contact.hpp"
#include "sim/bonded/bonded_lattice.hpp"
#include "sim/driver.hpp"
#include "sim/lateral_boundaries.hpp"
#include "sim/membrane_factory.hpp"
#include "sim/rigid_cylinder.hpp"

namespace tx::exporters {

namespace {

/// The scene's lateral boundary as the driver builds it (for its own critical timestep).
std::unique_ptr<sim::LateralBoundary> scene_boundary(const sim::Scene& s, double radius, double zb, double zt) {
  const sim::BoundarySetup setup{s, sim::MembraneGeometry{radius, zb, zt}, sim::scene_contact_law(s, s.grain_membrane)};
  return sim::lateral_boundary_model(s.lateral_model, s.location("lateral.model")).make(setup);
}

void set_timestep(const sim::Scene& s, ExportState& st) {
  const double rmin = st.radius.minCoeff(), mmin = st.mass.minCoeff();
  const auto boundary = scene_boundary(s, st.cylinder_radius, st.bottom_z, st.top_z);
  const sim::TimestepLimit lim = sim::critical_timestep(s, rmin, mmin, boundary.get());
  st.critical_timestep = lim.critical;
  st.critical_pair = lim.pair;
  if (s.timestep > 0) {
    if (s.timestep > lim.critical)
      throw InputError(s.location("numerics.timestep"),
                       "numerics.timestep = " + format_significant(s.timestep, 4) + " s: above the critical timestep " +
                           format_significant(lim.critical, 4) + " s set by " + lim.pair);
    st.timestep = s.timestep;
  } else {
    st.timestep = s.timestep_safety * lim.critical;
  }
}

MembraneExport new_lattice(const sim::Scene& s, double radius, double zb, double zt) {
  namespace b = sim::bonded;
  b::CylinderLatticeSpec spec;
  spec.sample_radius = radius;
  spec.bottom_z = zb;
  spec.top_z = zt;
  spec.sphere_radius = s.membrane.sphere_radius;
  spec.per_ring = s.membrane.nodes_per_layer;
  spec.rings = s.membrane.rings;
  spec.arrangement =
      s.membrane.arrangement == "square" ? b::LatticeArrangement::square : b::LatticeArrangement::hexagonal;
  const b::Lattice lat = b::make_cylinder_lattice(spec);
  const b::BondStiffness k =
      b::bond_stiffness(s.membrane.youngs_modulus, s.membrane.poisson_ratio, s.membrane.thickness, spec.arrangement);
  MembraneExport m;
  m.position = lat.position;
  m.velocity = Matrix3X::Zero(3, lat.position.cols());
  m.radius = lat.radius;
  m.mass = s.membrane.density * s.membrane.thickness * s.membrane.mass_scaling * lat.tributary_area;
  m.ring = lat.ring;
  m.bonds = lat.bonds;
  m.rest_length = lat.rest_length;
  m.triangles = lat.triangles;
  m.pressure_area = lat.tributary_area;
  m.centre_radius = lat.centre_radius;
  m.bottom_z = zb;
  m.top_z = zt;
  m.normal_stiffness = k.normal;
  m.shear_stiffness = k.shear;
  return m;
}

/// Tributary areas (a third of the adjacent triangle areas) of the spheres at positions x.
Eigen::VectorXd tributary_areas(const Matrix3X& x, const Eigen::Matrix<std::int64_t, 3, Eigen::Dynamic>& tri) {
  Eigen::VectorXd a = Eigen::VectorXd::Zero(x.cols());
  for (Eigen::Index t = 0; t < tri.cols(); ++t) {
    const Eigen::Vector3d p0 = x.col(tri(0, t)), p1 = x.col(tri(1, t)), p2 = x.col(tri(2, t));
    const double area = 0.5 * (p1 - p0).cross(p2 - p0).norm();
    for (int k = 0; k < 3; ++k) a[tri(k, t)] += area / 3;
  }
  return a;
}

}  // namespace

ExportState generated_state(const sim::Scene& s) {
  ExportState st;
  st.generate = true;
  st.source = "generation protocol (grains placed by triaxkit at grains.placement_scale, grown in LAMMPS)";
  const double big_r = s.diameter / 2, h = s.height;
  const double vol = M_PI * big_r * big_r * h, vsolid = vol / (1 + s.void_ratio);
  std::size_t n = static_cast<std::size_t>(s.count);
  if (n == 0) {  // the driver's count for a derived grains.count (number pdf ~ d^-3)
    const auto [a, b] = sim::psd_bounds(s.d50, s.cu);
    const double ed3 = b > a ? 2 * (b - a) / (1 / (a * a) - 1 / (b * b)) : a * a * a;
    n = static_cast<std::size_t>(std::llround(vsolid / (M_PI / 6 * ed3)));
    if (n < 2) throw InputError(s.location("grains.d50"), "grains.d50: fewer than 2 grains fit the sample");
  }
  std::vector<double> d = sim::sample_diameters(s.d50, s.cu, n, s.seed);
  double vs = 0;
  for (double x : d) vs += M_PI / 6 * x * x * x;
  const double scale = std::cbrt(vsolid / vs);
  for (double& x : d) x *= scale;
  std::sort(d.begin(), d.end(), std::greater<>());
  const double f = s.placement_scale;
  st.placement_factor = f;
  // random sequential placement at f x size, hashed on a grid of the largest placed diameter
  const double cell = d.front() * f;
  const int nxy = std::max(1, static_cast<int>(2 * big_r / cell)), nz = std::max(1, static_cast<int>(h / cell));
  std::vector<std::vector<std::int32_t>> grid(static_cast<std::size_t>(nxy) * nxy * nz);
  auto cell_index = [&](double x, double y, double z, int c[3]) {
    c[0] = std::clamp(static_cast<int>((x + big_r) / cell), 0, nxy - 1);
    c[1] = std::clamp(static_cast<int>((y + big_r) / cell), 0, nxy - 1);
    c[2] = std::clamp(static_cast<int>(z / cell), 0, nz - 1);
  };
  std::mt19937_64 rng(s.seed ^ 0x5bd1e995a5a5a5a5ULL);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  st.position.resize(3, static_cast<Eigen::Index>(n));
  st.radius.resize(static_cast<Eigen::Index>(n));
  st.mass.resize(static_cast<Eigen::Index>(n));
  const double rho = s.density * s.mass_scaling;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Index k = static_cast<Eigen::Index>(i);
    const double r = 0.5 * d[i] * f;
    bool placed = false;
    for (int attempt = 0; attempt < 20000 && !placed; ++attempt) {
      const double rr = (big_r - r) * std::sqrt(u(rng)), th = 2 * M_PI * u(rng);
      const Eigen::Vector3d x(rr * std::cos(th), rr * std::sin(th), r + (h - 2 * r) * u(rng));
      int c[3];
      cell_index(x[0], x[1], x[2], c);
      bool free = true;
      for (int dz = -1; dz <= 1 && free; ++dz)
        for (int dy = -1; dy <= 1 && free; ++dy)
          for (int dx = -1; dx <= 1 && free; ++dx) {
            const int cx = c[0] + dx, cy = c[1] + dy, cz = c[2] + dz;
            if (cx < 0 || cy < 0 || cz < 0 || cx >= nxy || cy >= nxy || cz >= nz) continue;
            for (std::int32_t j : grid[static_cast<std::size_t>(cx + nxy * (cy + nxy * cz))])
              if ((x - st.position.col(j)).squaredNorm() < std::pow(r + f * st.radius[j], 2)) {
                free = false;
                break;
              }
          }
      if (!free) continue;
      st.position.col(k) = x;
      st.radius[k] = 0.5 * d[i];
      st.mass[k] = rho * M_PI / 6 * d[i] * d[i] * d[i];
      grid[static_cast<std::size_t>(c[0] + nxy * (c[1] + nxy * c[2]))].push_back(static_cast<std::int32_t>(i));
      placed = true;
    }
    if (!placed)
      throw InputError(s.location("grains.placement_scale"), "grains.placement_scale = " + format_significant(f, 4) +
                                                                 ": cannot place grain " + std::to_string(i) + " of " +
                                                                 std::to_string(n) +
                                                                 " without overlap; use a smaller placement_scale");
  }
  st.velocity = Matrix3X::Zero(3, static_cast<Eigen::Index>(n));
  st.angular_velocity = Matrix3X::Zero(3, static_cast<Eigen::Index>(n));
  st.cylinder_radius = big_r;
  st.bottom_z = 0;
  st.top_z = h;
  st.stage = Stage::generation;
  set_timestep(s, st);
  if (s.lateral_model == "bonded") st.membrane = new_lattice(s, big_r, 0, h);
  return st;
}

namespace {

/// The frame to export: `frame`, else the consolidated state (the first shear frame), else the last.
std::size_t pick_frame(RunReader& reader, const std::string& run_path, std::optional<std::size_t> frame) {
  const std::size_t count = reader.frame_count();
  if (count == 0) throw InputError(run_path, "--from: the run has no complete frame");
  if (frame) {
    if (*frame >= count)
      throw InputError("--frame", std::to_string(*frame) + ": the run has " + std::to_string(count) + " frames (0 to " +
                                      std::to_string(count - 1) + ")");
    return *frame;
  }
  for (std::size_t i = 0; i < count; ++i)
    if (reader.frame(i).stage == Stage::shear) return i;
  return count - 1;
}

/// Refuses a frame the export cannot map: sheared, faceted without the rigid cylinder, no platens.
void check_frame(const sim::Scene& s, const Frame& f, const std::string& where) {
  if (f.stage == Stage::shear) {
    auto it = f.scalars.find("axial_strain");
    if (it != f.scalars.end() && it->second > 1e-6)
      throw InputError(where,
                       "a sheared state (eps_a = " + format_significant(it->second, 4) +
                           "): a LAMMPS data file cannot carry the tangential contact springs, and dropping them "
                           "would release the shear stress they carry; export the consolidated state (the run's "
                           "first shear frame, the default without --frame) or a consolidation frame");
  }
  if (f.membrane && f.membrane->kind == MembraneKind::faceted && s.lateral_model != "rigid_servo_cylinder")
    throw InputError(where,
                     "the frame has a faceted CST membrane, which LAMMPS cannot express; export the run's state "
                     "with --set lateral.model=rigid_servo_cylinder");
  if (!f.platens) throw InputError(where, "the frame has no platen positions");
}

/// Grains and platens of the frame.
void take_grains(const Frame& f, const std::string& where, ExportState& st) {
  const GrainState& g = f.grains;
  st.position = g.position;
  st.velocity = g.velocity.cols() == g.position.cols() ? g.velocity : Matrix3X::Zero(3, g.position.cols());
  st.angular_velocity =
      g.angular_velocity.cols() == g.position.cols() ? g.angular_velocity : Matrix3X::Zero(3, g.position.cols());
  st.radius = g.radius;
  if (g.mass.size() != g.radius.size()) throw InputError(where, "the frame has no grain masses");
  st.mass = g.mass;
  st.bottom_z = f.platens->bottom_z;
  st.top_z = f.platens->top_z;
}

std::optional<double> frame_scalar(const Frame& f, const char* key) {
  auto it = f.scalars.find(key);
  return it == f.scalars.end() ? std::nullopt : std::optional<double>(it->second);
}

/// The rigid wall's radius: the frame's wall or lateral radius; for a faceted run the outermost grain.
void take_lateral_radius(const sim::Scene& s, const Frame& f, ExportState& st) {
  if (auto r = frame_scalar(f, "wall_radius"))
    st.cylinder_radius = *r;
  else if (auto m = frame_scalar(f, "lateral_mean_radius"))
    st.cylinder_radius = *m;
  else
    st.cylinder_radius = s.diameter / 2;
  if (f.membrane && f.membrane->kind == MembraneKind::faceted) {
    // a faceted run's grains in a rigid cylinder: the wall goes where the outermost grain touches
    const GrainState& g = f.grains;
    double rmax = 0;
    for (Eigen::Index i = 0; i < g.position.cols(); ++i)
      rmax = std::max(rmax, std::hypot(g.position(0, i), g.position(1, i)) + g.radius[i]);
    st.cylinder_radius = rmax;
    st.notes.push_back("the frame's faceted membrane is replaced by a rigid cylinder at the outermost grain (R = " +
                       format_significant(rmax * 1e3, 4) + " mm)");
  }
}

/// The frame's timestep (the driver shrinks dt after a jammed generation, so the run's first
/// timestep in its metadata can be coarser), else the run's, else ours for the scene; and the
/// critical timestep of the frame's grains.
void take_timestep(const sim::Scene& s, const Frame& f, const RunMeta& meta, ExportState& st) {
  st.timestep = frame_scalar(f, "dt").value_or(0.0);
  if (!(st.timestep > 0)) st.timestep = meta.timestep;
  const double rmin = st.radius.minCoeff(), mmin = st.mass.minCoeff();
  const sim::TimestepLimit lim = sim::critical_timestep(s, rmin, mmin, nullptr);
  st.critical_timestep = lim.critical;
  st.critical_pair = lim.pair;
  if (!(st.timestep > 0)) set_timestep(s, st);
}

/// The frame's bonded membrane, with each bond's rest length recovered from its force.
MembraneExport frame_membrane(const sim::Scene& s, const Frame& f, const std::string& where, const ExportState& st) {
  const MembraneState& m = *f.membrane;
  const ForceSet* g6 = f.group(ForceGroup::membrane_internal);
  if (!g6 || g6->size() < static_cast<std::size_t>(m.bonds.cols()))
    throw InputError(where,
                     "the frame's bonded membrane has no bond forces (group 6): the rest lengths cannot be recovered");
  namespace b = sim::bonded;
  const auto arr =
      s.membrane.arrangement == "square" ? b::LatticeArrangement::square : b::LatticeArrangement::hexagonal;
  const b::BondStiffness kb =
      b::bond_stiffness(s.membrane.youngs_modulus, s.membrane.poisson_ratio, s.membrane.thickness, arr);
  MembraneExport me;
  me.position = m.node_position;
  me.velocity =
      m.node_velocity.cols() == m.node_position.cols() ? m.node_velocity : Matrix3X::Zero(3, m.node_position.cols());
  me.radius = m.node_radius;
  me.mass = m.node_mass;
  me.ring = m.node_ring;
  me.bonds = m.bonds;
  me.triangles = m.facets;
  me.normal_stiffness = kb.normal;
  me.shear_stiffness = kb.shear;
  // rest length from the bond force: f . n = k_n (L - L0) (the shear part is normal to n)
  me.rest_length.resize(m.bonds.cols());
  for (Eigen::Index bnd = 0; bnd < m.bonds.cols(); ++bnd) {
    const Eigen::Vector3d dx = m.node_position.col(m.bonds(1, bnd)) - m.node_position.col(m.bonds(0, bnd));
    const double len = dx.norm();
    me.rest_length[bnd] = len - g6->force.col(bnd).dot(dx / len) / kb.normal;
  }
  me.pressure_area = tributary_areas(m.node_position, m.facets);
  double rc = 0;
  for (Eigen::Index i = 0; i < m.node_position.cols(); ++i)
    rc += std::hypot(m.node_position(0, i), m.node_position(1, i));
  me.centre_radius = rc / static_cast<double>(m.node_position.cols());
  me.bottom_z = st.bottom_z;
  me.top_z = st.top_z;
  me.on_at_start = true;
  return me;
}

}  // namespace

ExportState frame_state(const sim::Scene& s, const std::string& run_path, std::optional<std::size_t> frame) {
  RunReader reader(run_path);
  const std::size_t k = pick_frame(reader, run_path, frame);
  const Frame f = reader.frame(k);
  const std::string where = run_path + ": frame " + std::to_string(k) + " (step " + std::to_string(f.step) + ")";
  check_frame(s, f, where);
  ExportState st;
  st.source = run_path + " frame " + std::to_string(k) + " (step " + std::to_string(f.step) + ", " +
              std::string(stage_name(f.stage)) + ")";
  st.stage = f.stage;
  take_grains(f, where, st);
  take_lateral_radius(s, f, st);
  take_timestep(s, f, reader.meta(), st);
  if (s.lateral_model == "bonded") {
    if (f.membrane && f.membrane->kind == MembraneKind::bonded)
      st.membrane = frame_membrane(s, f, where, st);
    else
      st.membrane = new_lattice(s, st.cylinder_radius, st.bottom_z, st.top_z);
  }
  return st;
}

}  // namespace tx::exporters
