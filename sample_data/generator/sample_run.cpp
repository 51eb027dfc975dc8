#include "sample_data/generator/sample_run.hpp"

#include <cmath>

namespace tx::sample {
namespace {
// Hertz overlap of two equal spheres carrying force f: f = 4/3 E* sqrt(R*) delta^1.5.
double hertz_overlap(const LatticeSpec& s, double f) {
  const double e_star = s.youngs_modulus / (2 * (1 - s.poisson_ratio * s.poisson_ratio));
  const double r_star = s.radius / 2;
  return std::pow(f / (4.0 / 3.0 * e_star * std::sqrt(r_star)), 2.0 / 3.0);
}
}  // namespace

RunMeta lattice_meta(const LatticeSpec& s) {
  RunMeta m;
  m.name = "sample_lattice";
  m.producer = "triaxkit sample_data/generator";
  m.producer_version = "1";
  m.lateral_boundary = "walls";
  const double d = 2 * s.radius;
  m.initial_height = s.nz * d;
  // Diameter of the circle with the lattice's cross-section area (square section nx d x ny d).
  m.initial_diameter = std::sqrt(4 * (s.nx * d) * (s.ny * d) / M_PI);
  m.confining_pressure = s.pressure;
  m.provenance["description"] =
      "simple cubic lattice in exact static equilibrium under diag(p, p, p + q); lateral rigid walls give group "
      "membrane_grain";
  m.provenance["lateral_section"] = "square";
  return m;
}

Frame lattice_frame(const LatticeSpec& s, int k) {
  const double d = 2 * s.radius;
  const double sigma_lat = s.pressure;
  const double sigma_ax = s.pressure + s.deviator.at(static_cast<std::size_t>(k));
  // Contact forces from the stress: each grain carries the stress over a d x d section.
  // Each grain carries the stress over its cell (dx by dz laterally, dx by dx axially); the
  // spacings depend on the forces through the overlaps, so iterate to a fixed point.
  double dx = d, dz = d, f_lat = 0, f_ax = 0;
  for (int it = 0; it < 60; ++it) {
    f_lat = sigma_lat * dx * dz;
    f_ax = sigma_ax * dx * dx;
    dx = d - hertz_overlap(s, f_lat);
    dz = d - hertz_overlap(s, f_ax);
  }
  const int n = s.nx * s.ny * s.nz;
  auto idx = [&](int i, int j, int l) { return (l * s.ny + j) * s.nx + i; };
  Frame f;
  f.step = 1000 * k;
  f.time = 1e-4 * k;
  f.stage = k == 0 ? Stage::consolidation : Stage::shear;
  GrainState& g = f.grains;
  g.position.resize(3, n);
  g.velocity = Matrix3X::Zero(3, n);
  g.radius = Eigen::VectorXd::Constant(n, s.radius);
  g.mass = Eigen::VectorXd::Constant(n, s.density * 4.0 / 3.0 * M_PI * std::pow(s.radius, 3));
  const double x0 = -0.5 * (s.nx - 1) * dx, y0 = -0.5 * (s.ny - 1) * dx;
  const double zb = 0.0, z0 = zb + s.radius - 0.5 * hertz_overlap(s, f_ax);  // platen overlap shares the same law
  for (int l = 0; l < s.nz; ++l)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) {
        const int p = idx(i, j, l);
        g.position.col(p) << x0 + i * dx, y0 + j * dx, z0 + l * dz;
        g.id.push_back(p + 1);
      }
  const double top_z = g.position(2, idx(0, 0, s.nz - 1)) + (z0 - zb);
  ForceSet gg, pl, wall;
  std::vector<std::array<double, 9>> rows;  // force, point, branch
  auto add_pair = [&](int a, int b, const Eigen::Vector3d& force_on_a) {
    const Eigen::Vector3d xa = g.position.col(a), xb = g.position.col(b);
    const Eigen::Vector3d c = 0.5 * (xa + xb);
    const auto m = gg.size();
    gg.force.conservativeResize(3, static_cast<Eigen::Index>(m + 1));
    gg.point.conservativeResize(3, static_cast<Eigen::Index>(m + 1));
    gg.branch.conservativeResize(3, static_cast<Eigen::Index>(m + 1));
    gg.force.col(static_cast<Eigen::Index>(m)) = force_on_a;
    gg.point.col(static_cast<Eigen::Index>(m)) = c;
    gg.branch.col(static_cast<Eigen::Index>(m)) = xb - xa;
    gg.body.push_back(a);
    gg.other.push_back(b);
  };
  auto add_ext = [&](ForceSet& fs, int a, const Eigen::Vector3d& force, const Eigen::Vector3d& point, int other) {
    const auto m = static_cast<Eigen::Index>(fs.size());
    fs.force.conservativeResize(3, m + 1);
    fs.point.conservativeResize(3, m + 1);
    fs.force.col(m) = force;
    fs.point.col(m) = point;
    fs.body.push_back(a);
    fs.other.push_back(other);
  };
  for (int l = 0; l < s.nz; ++l)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) {
        const int p = idx(i, j, l);
        const Eigen::Vector3d x = g.position.col(p);
        // Repulsive contact: the force on p points away from its neighbour.
        if (i + 1 < s.nx) add_pair(p, idx(i + 1, j, l), Eigen::Vector3d(-f_lat, 0, 0));
        if (j + 1 < s.ny) add_pair(p, idx(i, j + 1, l), Eigen::Vector3d(0, -f_lat, 0));
        if (l + 1 < s.nz) add_pair(p, idx(i, j, l + 1), Eigen::Vector3d(0, 0, -f_ax));
        const double hx = 0.5 * dx;  // contact point half a spacing out (where a neighbour's would be)
        if (i == 0) add_ext(wall, p, {f_lat, 0, 0}, x - Eigen::Vector3d(hx, 0, 0), 0);
        if (i == s.nx - 1) add_ext(wall, p, {-f_lat, 0, 0}, x + Eigen::Vector3d(hx, 0, 0), 1);
        if (j == 0) add_ext(wall, p, {0, f_lat, 0}, x - Eigen::Vector3d(0, hx, 0), 2);
        if (j == s.ny - 1) add_ext(wall, p, {0, -f_lat, 0}, x + Eigen::Vector3d(0, hx, 0), 3);
        if (l == 0) add_ext(pl, p, {0, 0, f_ax}, Eigen::Vector3d(x[0], x[1], zb), 0);
        if (l == s.nz - 1) add_ext(pl, p, {0, 0, -f_ax}, Eigen::Vector3d(x[0], x[1], top_z), 1);
      }
  // Each contact is listed once (force on `body`); the grain resultants are exactly zero.
  f.groups.emplace(ForceGroup::grain_grain, std::move(gg));
  f.groups.emplace(ForceGroup::platen_grain, std::move(pl));
  f.groups.emplace(ForceGroup::membrane_grain, std::move(wall));
  f.grain_resultant = Matrix3X::Zero(3, n);
  PlatenState ps;
  ps.bottom_z = zb;
  ps.top_z = top_z;
  const double f_platen = f_ax * s.nx * s.ny;
  ps.bottom_force = Eigen::Vector3d(0, 0, -f_platen);  // grains push the bottom platen down
  ps.top_force = Eigen::Vector3d(0, 0, f_platen);
  f.platens = ps;
  // Box through the external contact points: the volume the applied stress acts on.
  f.scalars["sample_volume"] = (s.nx * dx) * (s.ny * dx) * (top_z - zb);
  f.scalars["sigma_ax_exact"] = sigma_ax;
  f.scalars["sigma_lat_exact"] = sigma_lat;
  return f;
}

}  // namespace tx::sample
