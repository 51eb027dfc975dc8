#include "sim/bonded/membrane_bonded.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <utility>

#include "core/error.hpp"
#include "core/line_reader.hpp"

namespace tx::sim {

std::unique_ptr<LateralBoundary> make_bonded_membrane(const MembraneSceneParams& params,
                                                      const MembraneGeometry& geometry,
                                                      const contact::ContactLaw& contact) {
  bonded::CylinderLatticeSpec spec;
  spec.sample_radius = geometry.radius;
  spec.bottom_z = geometry.bottom_z;
  spec.top_z = geometry.top_z;
  spec.sphere_radius = params.sphere_radius;
  spec.per_ring = params.nodes_per_layer;
  spec.rings = params.rings;
  if (params.arrangement == "hexagonal") {
    spec.arrangement = bonded::LatticeArrangement::hexagonal;
  } else if (params.arrangement == "square") {
    spec.arrangement = bonded::LatticeArrangement::square;
  } else {
    throw ParameterError("membrane.arrangement",
                         "membrane.arrangement = '" + params.arrangement + "': expected 'hexagonal' or 'square'");
  }
  if (params.nodes_per_layer < 0)
    throw ParameterError("membrane.nodes_per_layer",
                         "membrane.nodes_per_layer = " + std::to_string(params.nodes_per_layer) + ": must be >= 0");
  if (params.rings < 0)
    throw ParameterError("membrane.rings", "membrane.rings = " + std::to_string(params.rings) + ": must be >= 0");
  return std::make_unique<bonded::BondedMembrane>(bonded::make_cylinder_lattice(spec), params, contact);
}

}  // namespace tx::sim

namespace tx::sim::bonded {
namespace {

// Dense cell grid over a set of points (linked lists per cell), queried by 3 x 3 x 3 blocks.
class CellGrid {
 public:
  void build(const Matrix3X& pts, double cell) {
    cell_ = cell;
    lo_ = pts.rowwise().minCoeff().array() - cell;
    const Eigen::Vector3d hi = pts.rowwise().maxCoeff().array() + cell;
    for (int k = 0; k < 3; ++k) dim_[k] = std::max(1, static_cast<int>(std::ceil((hi(k) - lo_(k)) / cell)));
    head_.assign(static_cast<std::size_t>(dim_[0]) * dim_[1] * dim_[2], -1);
    next_.assign(static_cast<std::size_t>(pts.cols()), -1);
    for (Eigen::Index i = 0; i < pts.cols(); ++i) {
      const std::size_t c = index(coord(pts.col(i)));
      next_[static_cast<std::size_t>(i)] = head_[c];
      head_[c] = i;
    }
  }
  template <class F>
  void for_each_near(const Eigen::Vector3d& p, F&& f) const {
    const std::array<int, 3> c = coord(p);
    std::array<int, 3> a{}, b{};
    for (int k = 0; k < 3; ++k) {
      a[k] = std::max(0, c[k] - 1);
      b[k] = std::min(dim_[k] - 1, c[k] + 1);
      if (a[k] > b[k]) return;  // far outside the grid
    }
    for (int ix = a[0]; ix <= b[0]; ++ix)
      for (int iy = a[1]; iy <= b[1]; ++iy)
        for (int iz = a[2]; iz <= b[2]; ++iz)
          for (Eigen::Index i = head_[index({ix, iy, iz})]; i >= 0; i = next_[static_cast<std::size_t>(i)]) f(i);
  }

 private:
  std::array<int, 3> coord(const Eigen::Vector3d& p) const {
    std::array<int, 3> c{};
    for (int k = 0; k < 3; ++k) {
      const double u = std::floor((p(k) - lo_(k)) / cell_);
      // Clamp far points just outside the grid so that for_each_near sees nothing.
      c[k] = static_cast<int>(std::clamp(u, -2.0, static_cast<double>(dim_[k]) + 1));
    }
    return c;
  }
  std::size_t index(const std::array<int, 3>& c) const {
    const int x = std::clamp(c[0], 0, dim_[0] - 1), y = std::clamp(c[1], 0, dim_[1] - 1),
              z = std::clamp(c[2], 0, dim_[2] - 1);
    return (static_cast<std::size_t>(z) * dim_[1] + y) * dim_[0] + x;
  }
  double cell_ = 1;
  Eigen::Vector3d lo_ = Eigen::Vector3d::Zero();
  std::array<int, 3> dim_{1, 1, 1};
  std::vector<Eigen::Index> head_, next_;
};

double max_displacement(const Matrix3X& now, const Matrix3X& then) {
  double m2 = 0;
  for (Eigen::Index i = 0; i < now.cols(); ++i) m2 = std::max(m2, (now.col(i) - then.col(i)).squaredNorm());
  return std::sqrt(m2);
}

// Segment o -> p against triangle (a, b, c) (Moller-Trumbore): true if it crosses the interior.
bool segment_crosses(const Eigen::Vector3d& o, const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                     const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d d = p - o, e1 = b - a, e2 = c - a;
  const Eigen::Vector3d h = d.cross(e2);
  const double det = e1.dot(h);
  if (std::abs(det) < 1e-300) return false;
  const Eigen::Vector3d s = o - a;
  const double u = s.dot(h) / det;
  if (u < 0 || u > 1) return false;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = d.dot(q) / det;
  if (v < 0 || u + v > 1) return false;
  const double t = e2.dot(q) / det;
  return t > 0 && t < 1;
}

}  // namespace

std::string EscapeEvent::describe() const {
  std::ostringstream s;
  s.precision(6);
  s << "grain " << grain << " escaped the bonded membrane at (" << position.x() << ", " << position.y() << ", "
    << position.z() << ") m (theta = " << theta * 180 / std::numbers::pi << " deg, nearest membrane sphere "
    << nearest_sphere << ") at membrane step " << step << ", t = " << time << " s";
  return s.str();
}

BondedMembrane::BondedMembrane(Lattice lattice, const MembraneSceneParams& params, const contact::ContactLaw& contact)
    : lattice_(std::move(lattice)),
      params_(params),
      contact_(contact),
      self_(contact::HertzMindlin::make(params.youngs_modulus, params.poisson_ratio, params.youngs_modulus,
                                        params.poisson_ratio, 0, params.self_restitution)) {
  const BondStiffness k =
      bond_stiffness(params.youngs_modulus, params.poisson_ratio, params.thickness, lattice_.arrangement);
  if (!(params.density > 0))
    throw ParameterError("membrane.density",
                         "membrane.density = " + format_significant(params.density) + " kg/m3: must be > 0");
  if (!(params.mass_scaling > 0))
    throw ParameterError("membrane.mass_scaling",
                         "membrane.mass_scaling = " + format_significant(params.mass_scaling) + ": must be > 0");
  if (!(params.local_damping >= 0 && params.local_damping < 1))
    throw ParameterError(
        "membrane.local_damping",
        "membrane.local_damping = " + format_significant(params.local_damping) + ": must be in [0, 1)");
  if (!(params.self_restitution > 0 && params.self_restitution <= 1))
    throw ParameterError("materials.grain_membrane.restitution",
                         "materials.grain_membrane.restitution = " + format_significant(params.self_restitution) +
                             ": must be in (0, 1]");
  contact::set_friction(contact_, 0);  // frictionless membrane
  bonds_ = BondModel(lattice_.bonds, lattice_.rest_length, k);
  const Eigen::Index n = lattice_.position.cols();
  // Nodal masses from the membrane's own areal density (rho t A), not the sphere volume.
  mass_ = params.density * params.thickness * params.mass_scaling * lattice_.tributary_area;
  inertia_ = 0.4 * mass_.array() * lattice_.radius.array().square();
  x_ = lattice_.position;
  x_prev_ = x_;
  v_ = Matrix3X::Zero(3, n);
  w_ = Matrix3X::Zero(3, n);
  force_ = Matrix3X::Zero(3, n);
  torque_ = Matrix3X::Zero(3, n);
  resultant_ = Matrix3X::Zero(3, n);
  pressure_force_ = Matrix3X::Zero(3, n);
  oring_force_ = Matrix3X::Zero(3, n);
  bonded_to_.assign(static_cast<std::size_t>(n), {});
  for (Eigen::Index b = 0; b < lattice_.bonds.cols(); ++b) {
    bonded_to_[static_cast<std::size_t>(lattice_.bonds(0, b))].push_back(lattice_.bonds(1, b));
    bonded_to_[static_cast<std::size_t>(lattice_.bonds(1, b))].push_back(lattice_.bonds(0, b));
  }
  sphere_skin_ = 0.5 * lattice_.radius.minCoeff();
}

void BondedMembrane::set_state(const Matrix3X& position, const Matrix3X& velocity) {
  if (position.cols() != x_.cols() || velocity.cols() != x_.cols())
    throw InternalError("BondedMembrane::set_state: wrong number of spheres");
  x_ = position;
  x_prev_ = position;
  v_ = velocity;
  grain_list_valid_ = sphere_list_valid_ = false;
}

void BondedMembrane::snap_attached(const PlatensRef& platens) {
  for (Eigen::Index i = 0; i < x_.cols(); ++i) {
    const int ring = lattice_.ring[static_cast<std::size_t>(i)];
    if (ring < 0) continue;
    x_(0, i) = lattice_.position(0, i);
    x_(1, i) = lattice_.position(1, i);
    x_(2, i) = ring == 0 ? platens.bottom_z : platens.top_z;
    v_.col(i) = Eigen::Vector3d(0, 0, ring == 0 ? platens.bottom_velocity : platens.top_velocity);
    w_.col(i).setZero();
  }
}

void BondedMembrane::half_kick(double dt) {
  const double alpha = params_.local_damping;
  double dissipated = 0;
  for (Eigen::Index i = 0; i < x_.cols(); ++i) {
    if (lattice_.ring[static_cast<std::size_t>(i)] >= 0) continue;
    for (int k = 0; k < 3; ++k) {
      // Cundall local damping: opposes the force component when it does work on the sphere.
      double f = force_(k, i), t = torque_(k, i);
      double fd = 0, td = 0;
      if (alpha > 0) {
        fd = alpha * std::abs(f) * (v_(k, i) > 0 ? 1.0 : (v_(k, i) < 0 ? -1.0 : 0.0));
        td = alpha * std::abs(t) * (w_(k, i) > 0 ? 1.0 : (w_(k, i) < 0 ? -1.0 : 0.0));
        f -= fd;
        t -= td;
      }
      const double v0 = v_(k, i), w0 = w_(k, i);
      v_(k, i) += 0.5 * dt * f / mass_(i);
      w_(k, i) += 0.5 * dt * t / inertia_(i);
      // booked against the kick's mean velocity: exactly the damping's share of the change of
      // kinetic energy (the light spheres' velocity changes a lot within a half step)
      dissipated += (fd * (v0 + v_(k, i)) + td * (w0 + w_(k, i))) * 0.25 * dt;
    }
  }
  dissipated_ += dissipated;
}

void BondedMembrane::advance_positions(double dt, const PlatensRef& platens) {
  half_kick(dt);
  x_prev_ = x_;
  for (Eigen::Index i = 0; i < x_.cols(); ++i)
    if (lattice_.ring[static_cast<std::size_t>(i)] < 0) x_.col(i) += dt * v_.col(i);
  snap_attached(platens);
  pending_dt_ = dt;
  last_dt_ = dt;
  ++step_;
  time_ += dt;
}

void BondedMembrane::advance_velocities(double dt) { half_kick(dt); }

void BondedMembrane::rebuild_sphere_list() {
  const double r = lattice_.radius.maxCoeff();
  const double cut = 2 * r + sphere_skin_;
  CellGrid grid;
  grid.build(x_, cut);
  sphere_pairs_.clear();
  for (Eigen::Index i = 0; i < x_.cols(); ++i) {
    const auto& nb = bonded_to_[static_cast<std::size_t>(i)];
    const bool ai = lattice_.ring[static_cast<std::size_t>(i)] >= 0;
    grid.for_each_near(x_.col(i), [&](Eigen::Index j) {
      if (j <= i) return;
      if (ai && lattice_.ring[static_cast<std::size_t>(j)] >= 0) return;  // two fixed spheres
      if (std::find(nb.begin(), nb.end(), j) != nb.end()) return;
      const double c = lattice_.radius(i) + lattice_.radius(j) + sphere_skin_;
      if ((x_.col(i) - x_.col(j)).squaredNorm() < c * c) sphere_pairs_.emplace_back(i, j);
    });
  }
  spheres_at_build_self_ = x_;
  sphere_list_valid_ = true;
}

void BondedMembrane::rebuild_grain_list(const GrainsRef& grains) {
  const Eigen::Index ng = grains.position.cols();
  grain_pairs_.clear();
  grains_at_build_ = grains.position;
  spheres_at_build_grain_ = x_;
  grain_list_valid_ = true;
  if (ng == 0) return;
  min_grain_radius_ = grains.radius.minCoeff();
  const double rg_max = grains.radius.maxCoeff();
  const double r = lattice_.radius.maxCoeff();
  grain_skin_ = 0.5 * std::min(lattice_.radius.minCoeff(), min_grain_radius_);
  CellGrid grid;
  grid.build(x_, rg_max + r + grain_skin_);
  double rho_min = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < x_.cols(); ++i) rho_min = std::min(rho_min, x_.col(i).head<2>().norm());
  for (Eigen::Index g = 0; g < ng; ++g) {
    const Eigen::Vector3d xg = grains.position.col(g);
    const double reach = grains.radius(g) + r + grain_skin_;
    // Distance to any sphere is at least rho_min - rho_g: most grains are skipped here.
    if (rho_min - xg.head<2>().norm() > reach) continue;
    grid.for_each_near(xg, [&](Eigen::Index s) {
      const double c = grains.radius(g) + lattice_.radius(s) + grain_skin_;
      if ((xg - x_.col(s)).squaredNorm() < c * c) grain_pairs_.emplace_back(g, s);
    });
  }
}

void BondedMembrane::check_escapes(const GrainsRef& grains) {
  if (lattice_.rings < 2) return;
  const Eigen::Index ng = grains.position.cols();
  if (escaped_.size() < static_cast<std::size_t>(ng)) escaped_.resize(static_cast<std::size_t>(ng), 0);
  const double pi = std::numbers::pi;
  const Eigen::Index top0 = static_cast<Eigen::Index>(lattice_.rings - 1) * lattice_.per_ring;
  const double zb = x_(2, 0), zt = x_(2, top0);
  double rho_min = std::numeric_limits<double>::infinity(), edge_max = 0;
  for (Eigen::Index i = 0; i < x_.cols(); ++i) rho_min = std::min(rho_min, x_.col(i).head<2>().norm());
  for (Eigen::Index b = 0; b < lattice_.bonds.cols(); ++b)
    edge_max = std::max(edge_max, (x_.col(lattice_.bonds(1, b)) - x_.col(lattice_.bonds(0, b))).norm());
  // Grains not farther from the axis than every triangle point cannot be outside.
  const double rho_test = rho_min - edge_max;
  std::vector<Eigen::Index> candidates;
  for (Eigen::Index g = 0; g < ng; ++g) {
    if (escaped_[static_cast<std::size_t>(g)]) continue;
    const Eigen::Vector3d xg = grains.position.col(g);
    if (xg.z() <= zb || xg.z() >= zt || xg.head<2>().norm() <= rho_test) continue;
    candidates.push_back(g);
  }
  if (candidates.empty()) return;
  // Bin the triangles by azimuth and height so each grain tests only a few.
  const int nth = std::max(4, lattice_.per_ring), nz = std::max(1, lattice_.rings - 1);
  const double dth = 2 * pi / nth, dzb = (zt - zb) / nz;
  std::vector<std::vector<Eigen::Index>> bins(static_cast<std::size_t>(nth) * nz);
  auto zbin = [&](double z) { return std::clamp(static_cast<int>(std::floor((z - zb) / dzb)), 0, nz - 1); };
  auto tbin = [&](double th) { return ((static_cast<int>(std::floor((th + pi) / dth)) % nth) + nth) % nth; };
  for (Eigen::Index t = 0; t < lattice_.triangles.cols(); ++t) {
    const Eigen::Vector3d a = x_.col(lattice_.triangles(0, t));
    const double t0 = std::atan2(a.y(), a.x());
    double lo = t0, hi = t0, zlo = a.z(), zhi = a.z();
    for (int k = 1; k < 3; ++k) {
      const Eigen::Vector3d p = x_.col(lattice_.triangles(k, t));
      const double th = t0 + std::remainder(std::atan2(p.y(), p.x()) - t0, 2 * pi);
      lo = std::min(lo, th);
      hi = std::max(hi, th);
      zlo = std::min(zlo, p.z());
      zhi = std::max(zhi, p.z());
    }
    if (hi - lo > pi) continue;  // degenerate (spans the axis)
    const int b0 = static_cast<int>(std::floor((lo + pi) / dth)), b1 = static_cast<int>(std::floor((hi + pi) / dth));
    for (int bt = b0 - 1; bt <= b1 + 1; ++bt)
      for (int bz = zbin(zlo) - 1; bz <= zbin(zhi) + 1; ++bz) {
        if (bz < 0 || bz >= nz) continue;
        bins[static_cast<std::size_t>(bz) * nth + static_cast<std::size_t>(((bt % nth) + nth) % nth)].push_back(t);
      }
  }
  const double h = zt - zb;
  for (const Eigen::Index g : candidates) {
    const Eigen::Vector3d xg = grains.position.col(g);
    // Segment from (just off) the axis to the grain centre: an odd number of crossings = outside.
    // The tiny offsets keep the segment off shared edges and vertices.
    const Eigen::Vector3d o(1.3e-9 * h, 0.7e-9 * h, xg.z() + 1.1e-7 * h);
    const double th = std::atan2(xg.y(), xg.x());
    const auto& bin = bins[static_cast<std::size_t>(zbin(xg.z())) * nth + static_cast<std::size_t>(tbin(th))];
    int crossings = 0;
    for (const Eigen::Index t : bin)
      if (segment_crosses(o, xg, x_.col(lattice_.triangles(0, t)), x_.col(lattice_.triangles(1, t)),
                          x_.col(lattice_.triangles(2, t))))
        ++crossings;
    if (crossings % 2 == 0) continue;
    escaped_[static_cast<std::size_t>(g)] = 1;
    EscapeEvent e;
    e.grain = g;
    e.position = xg;
    e.theta = th;
    Eigen::Index best = 0;
    (x_.colwise() - xg).colwise().squaredNorm().minCoeff(&best);
    e.nearest_sphere = best;
    e.step = step_;
    e.time = time_;
    escapes_.push_back(e);
    if (params_.stop_on_escape) throw GrainEscaped(e);
  }
}

void BondedMembrane::compute_forces(GrainsRef grains, const PlatensRef& platens) {
  snap_attached(platens);
  force_.setZero();
  torque_.setZero();
  bonds_.update_and_add(x_, v_, w_, pending_dt_, force_, torque_);

  // (5) Pressure: each triangle's -p A n split in thirds to its vertices (docs: exact identity).
  const Matrix3X area = triangle_area_vectors(lattice_, x_);
  Matrix3X pf = Matrix3X::Zero(3, x_.cols());
  for (Eigen::Index t = 0; t < lattice_.triangles.cols(); ++t)
    for (int a = 0; a < 3; ++a) pf.col(lattice_.triangles(a, t)) -= (pressure_ / 3) * area.col(t);
  if (pending_dt_ > 0) {
    // Trapezoidal work of the fluid over the last drift.
    fluid_work_ += 0.5 * ((pf + pressure_force_).cwiseProduct(x_ - x_prev_)).sum();
  }
  pressure_force_ = pf;
  force_ += pf;

  contact_energy_ = 0;
  double viscous = 0;
  self_contact_forces(viscous);
  // (2) Grain - membrane sphere: the scene's contact law, frictionless.
  grain_contacts_.clear();
  const Eigen::Index ng = grains.position.cols();
  bool rebuilt = false;
  if (!grain_list_valid_ || grains_at_build_.cols() != ng ||
      (ng > 0 && max_displacement(grains.position, grains_at_build_) + max_displacement(x_, spheres_at_build_grain_) >
                     grain_skin_)) {
    rebuild_grain_list(grains);
    rebuilt = true;
  }
  std::visit([&](const auto& law) { grain_contact_forces(law, grains, viscous); }, contact_);
  if (pending_dt_ > 0) dissipated_ += viscous;

  // (4) O-rings: the platen holds each attached sphere against everything else acting on it.
  platen_fz_[0] = platen_fz_[1] = 0;
  resultant_ = force_;
  oring_force_.setZero();
  for (Eigen::Index i = 0; i < x_.cols(); ++i) {
    const int ring = lattice_.ring[static_cast<std::size_t>(i)];
    if (ring < 0) continue;
    oring_force_.col(i) = -force_.col(i);
    platen_fz_[ring] += force_(2, i);
    resultant_.col(i).setZero();
  }
  pending_dt_ = 0;
  if (rebuilt) check_escapes(grains);
}

void BondedMembrane::self_contact_forces(double& viscous) {
  // Non-bonded membrane spheres: compressive Hertz with the membrane's E, nu.
  if (!sphere_list_valid_ || max_displacement(x_, spheres_at_build_self_) > 0.5 * sphere_skin_) rebuild_sphere_list();
  sphere_contacts_.clear();
  double history[contact::HertzMindlin::history_size] = {};  // frictionless
  for (const auto& [i, j] : sphere_pairs_) {
    const Eigen::Vector3d d = x_.col(i) - x_.col(j);
    const double dist = d.norm();
    const double overlap = lattice_.radius(i) + lattice_.radius(j) - dist;
    if (overlap <= 0) continue;
    const Eigen::Vector3d n = d / dist;
    const Eigen::Vector3d vrel = v_.col(i) - v_.col(j);
    const contact::ContactForce cf =
        self_.force_on_sphere({{n.x(), n.y(), n.z()}, overlap, {vrel.x(), vrel.y(), vrel.z()}},
                              lattice_.radius(i) * lattice_.radius(j) / (lattice_.radius(i) + lattice_.radius(j)),
                              mass_(i) * mass_(j) / (mass_(i) + mass_(j)), history, last_dt_, viscous);
    force_.col(i) += cf.normal * n;
    force_.col(j) -= cf.normal * n;
    sphere_contacts_.push_back({i, j, cf.normal * n});
    contact_energy_ += contact::HertzMindlin::normal_energy(cf.elastic, overlap);
  }
}

template <class Law>
void BondedMembrane::grain_contact_forces(const Law& law, GrainsRef& grains, double& viscous) {
  double history[Law::history_size] = {};  // frictionless
  for (const auto& [g, s] : grain_pairs_) {
    const Eigen::Vector3d d = grains.position.col(g) - x_.col(s);
    const double dist = d.norm();
    const double rg = grains.radius(g), rs = lattice_.radius(s);
    const double overlap = rg + rs - dist;
    if (overlap <= 0) continue;
    const Eigen::Vector3d n = d / dist;  // sphere -> grain
    const Eigen::Vector3d vrel = grains.velocity.col(g) - v_.col(s);
    // Damping mass: the membrane sphere (grains are far heavier, and the driver keeps their masses).
    const contact::ContactForce cf =
        contact::sphere_force(law, {{n.x(), n.y(), n.z()}, overlap, {vrel.x(), vrel.y(), vrel.z()}},
                              rg * rs / (rg + rs), mass_(s), history, last_dt_, viscous);
    const Eigen::Vector3d f = cf.normal * n;
    grains.force.col(g) += f;
    force_.col(s) -= f;
    grain_contacts_.push_back({g, s, f, Eigen::Vector3d(grains.position.col(g) - (rg - 0.5 * overlap) * n)});
    contact_energy_ += Law::normal_energy(cf.elastic, overlap);
  }
}

double BondedMembrane::platen_force_z(int platen) const { return platen == 0 ? platen_fz_[0] : platen_fz_[1]; }

void BondedMembrane::record(Frame& frame) const {
  MembraneState ms;
  ms.kind = MembraneKind::bonded;
  ms.node_position = x_;
  ms.node_velocity = v_;
  ms.node_mass = mass_;
  ms.node_radius = lattice_.radius;
  ms.node_ring = lattice_.ring;
  ms.facets = lattice_.triangles;
  ms.bonds = lattice_.bonds;
  frame.membrane = std::move(ms);

  const Eigen::Index n = x_.cols();
  {
    ForceSet g2;
    const Eigen::Index m = static_cast<Eigen::Index>(grain_contacts_.size());
    g2.force.resize(3, m);
    g2.point.resize(3, m);
    g2.branch.resize(3, 0);
    for (Eigen::Index k = 0; k < m; ++k) {
      const GrainContact& c = grain_contacts_[static_cast<std::size_t>(k)];
      g2.force.col(k) = c.force;
      g2.point.col(k) = c.point;
      g2.body.push_back(c.grain);
      g2.other.push_back(c.sphere);
    }
    frame.groups[ForceGroup::membrane_grain] = std::move(g2);
  }
  {
    ForceSet g4;
    std::vector<Eigen::Index> att;
    for (Eigen::Index i = 0; i < n; ++i)
      if (lattice_.ring[static_cast<std::size_t>(i)] >= 0) att.push_back(i);
    const Eigen::Index m = static_cast<Eigen::Index>(att.size());
    g4.force.resize(3, m);
    g4.point.resize(3, m);
    g4.branch.resize(3, 0);
    for (Eigen::Index k = 0; k < m; ++k) {
      const Eigen::Index i = att[static_cast<std::size_t>(k)];
      g4.force.col(k) = oring_force_.col(i);
      g4.point.col(k) = x_.col(i);
      g4.body.push_back(i);
      g4.other.push_back(lattice_.ring[static_cast<std::size_t>(i)]);
    }
    frame.groups[ForceGroup::oring] = std::move(g4);
  }
  {
    ForceSet g5;
    g5.force = pressure_force_;
    g5.point = x_;
    g5.branch.resize(3, 0);
    for (Eigen::Index i = 0; i < n; ++i) {
      g5.body.push_back(i);
      g5.other.push_back(-1);
    }
    frame.groups[ForceGroup::fluid_membrane] = std::move(g5);
  }
  {
    // Bonds first (same order as MembraneState::bonds), then non-bonded sphere contacts.
    ForceSet g6;
    const Eigen::Index nb = lattice_.bonds.cols();
    const Eigen::Index m = nb + static_cast<Eigen::Index>(sphere_contacts_.size());
    g6.force.resize(3, m);
    g6.point.resize(3, m);
    g6.branch.resize(3, m);
    for (Eigen::Index k = 0; k < m; ++k) {
      Eigen::Index i = 0, j = 0;
      if (k < nb) {
        i = lattice_.bonds(0, k);
        j = lattice_.bonds(1, k);
        g6.force.col(k) = bonds_.bond_force().col(k);
      } else {
        const SphereContact& c = sphere_contacts_[static_cast<std::size_t>(k - nb)];
        i = c.i;
        j = c.j;
        g6.force.col(k) = c.force;
      }
      g6.point.col(k) = 0.5 * (x_.col(i) + x_.col(j));
      g6.branch.col(k) = x_.col(j) - x_.col(i);
      g6.body.push_back(i);
      g6.other.push_back(j);
    }
    frame.groups[ForceGroup::membrane_internal] = std::move(g6);
  }
  frame.membrane_resultant = resultant_;
}

double BondedMembrane::kinetic_energy() const {
  return 0.5 * (mass_.transpose() * v_.colwise().squaredNorm().transpose())(0) +
         0.5 * (inertia_.transpose() * w_.colwise().squaredNorm().transpose())(0);
}

double BondedMembrane::mean_radius() const {
  // Inner side of the spheres (the surface the grains see).
  double sum = 0;
  for (Eigen::Index i = 0; i < x_.cols(); ++i) sum += x_.col(i).head<2>().norm() - lattice_.radius(i);
  return sum / static_cast<double>(x_.cols());
}

double BondedMembrane::enclosed_volume() const { return bonded::enclosed_volume(lattice_, x_); }

double BondedMembrane::inner_volume() const {
  return bonded::enclosed_volume(lattice_, inner_surface_points(lattice_, x_));
}

LatticeStats BondedMembrane::lattice_stats() const {
  LatticeStats st;
  const Eigen::Index nb = lattice_.bonds.cols();
  if (nb > 0) {
    st.stretch_min = std::numeric_limits<double>::infinity();
    st.stretch_max = -std::numeric_limits<double>::infinity();
    double sum = 0;
    for (Eigen::Index b = 0; b < nb; ++b) {
      const double len = (x_.col(lattice_.bonds(1, b)) - x_.col(lattice_.bonds(0, b))).norm();
      const double s = len / lattice_.rest_length(b) - 1;
      st.stretch_min = std::min(st.stretch_min, s);
      st.stretch_max = std::max(st.stretch_max, s);
      sum += s;
      st.bond_force_max = std::max(st.bond_force_max, bonds_.bond_force().col(b).norm());
    }
    st.stretch_mean = sum / static_cast<double>(nb);
  }
  for (Eigen::Index t = 0; t < lattice_.triangles.cols(); ++t) {
    const Eigen::Index a = lattice_.triangles(0, t), b = lattice_.triangles(1, t), c = lattice_.triangles(2, t);
    const double r = std::max({lattice_.radius(a), lattice_.radius(b), lattice_.radius(c)});
    const double gap = triangle_gap_diameter(x_.col(a), x_.col(b), x_.col(c), r);
    st.gap_max = std::max(st.gap_max, gap);
    if (min_grain_radius_ > 0 && gap > 2 * min_grain_radius_) ++st.gaps_over_min_grain;
  }
  return st;
}

void BondedMembrane::diagnostics(std::map<std::string, double>& scalars) const {
  const LatticeStats st = lattice_stats();
  scalars["bond_stretch_min"] = st.stretch_min;
  scalars["bond_stretch_max"] = st.stretch_max;
  scalars["bond_stretch_mean"] = st.stretch_mean;
  scalars["bond_force_max"] = st.bond_force_max;
  scalars["gap_max"] = st.gap_max;
  if (min_grain_radius_ > 0) {
    scalars["gap_max_over_min_grain"] = st.gap_max / (2 * min_grain_radius_);
    scalars["gaps_over_min_grain"] = static_cast<double>(st.gaps_over_min_grain);
  }
  scalars["escaped_grains"] = static_cast<double>(escapes_.size());
  for (std::size_t k = 0; k < std::min<std::size_t>(escapes_.size(), 20); ++k) {
    const EscapeEvent& e = escapes_[k];
    const std::string p = "escape." + std::to_string(k) + ".";
    scalars[p + "grain"] = static_cast<double>(e.grain);
    scalars[p + "x"] = e.position.x();
    scalars[p + "y"] = e.position.y();
    scalars[p + "z"] = e.position.z();
    scalars[p + "step"] = static_cast<double>(e.step);
  }
  if (lattice_.rings >= 2) {
    scalars["membrane_volume"] = enclosed_volume();
    scalars["membrane_inner_volume"] = inner_volume();
  }
}

double BondedMembrane::critical_timestep(double min_grain_mass, double min_grain_radius) const {
  // Gershgorin bound on the mass-normalised stiffness (translations and rotations), with the
  // grain contacts at a reference overlap of 10 % of the smaller radius; safety factor 0.5.
  const BondStiffness k = bonds_.stiffness();
  const double block_t = std::sqrt(3.0) * std::abs(k.normal - k.shear) + k.shear;
  const Eigen::Index n = x_.cols();
  Eigen::VectorXd row_t = Eigen::VectorXd::Zero(n), row_r = Eigen::VectorXd::Zero(n);
  for (Eigen::Index b = 0; b < lattice_.bonds.cols(); ++b) {
    const Eigen::Index i = lattice_.bonds(0, b), j = lattice_.bonds(1, b);
    const double arm = 0.5 * lattice_.rest_length(b);
    for (const auto& [p, q] : {std::pair{i, j}, std::pair{j, i}}) {
      const double mp = mass_(p), mq = mass_(q), ip = inertia_(p), iq = inertia_(q);
      row_t(p) += block_t / mp + block_t / std::sqrt(mp * mq) + 2 * k.shear * arm / std::sqrt(mp * ip) +
                  2 * k.shear * arm / std::sqrt(mp * iq);
      row_r(p) += 2 * k.shear * arm * arm / ip + 2 * k.shear * arm * arm / std::sqrt(ip * iq) +
                  2 * k.shear * arm / std::sqrt(ip * mp) + 2 * k.shear * arm / std::sqrt(ip * mq);
    }
  }
  const double rs = lattice_.radius.minCoeff();
  double s_grain = 0;
  if (min_grain_radius > 0) {
    const double rstar = rs * min_grain_radius / (rs + min_grain_radius);
    // at an overlap of 0.1 of the smaller radius; the arguments grouped as (R* 0.1) (min r), the
    // product R* delta in the order this bound had before the seam (bit for bit; Hertz depends
    // on R* delta only, a linear law on neither)
    s_grain = std::visit(
        [&](const auto& law) { return law.normal_stiffness_at_overlap(rstar * 0.1, std::min(rs, min_grain_radius)); },
        contact_);
  }
  const double s_self = self_.normal_stiffness_at_overlap(0.5 * rs * 0.1, rs);  // R* = rs/2, delta = 0.1 rs (as above)
  double omega2 = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (lattice_.ring[static_cast<std::size_t>(i)] >= 0) continue;
    double t = row_t(i) + 2 * (2 * s_self / mass_(i));  // up to two non-bonded neighbours
    if (s_grain > 0) {
      const double mg = min_grain_mass > 0 ? min_grain_mass : mass_(i);
      t += 3 * (s_grain / mass_(i) + s_grain / std::sqrt(mass_(i) * mg));  // up to three grains
    }
    omega2 = std::max({omega2, t, row_r(i)});
  }
  if (omega2 <= 0) return std::numeric_limits<double>::infinity();
  return 0.5 * 2 / std::sqrt(omega2);
}

void BondedMembrane::save_restart(std::map<std::string, Eigen::MatrixXd>& out) const {
  out["bonded_membrane.position"] = x_;
  out["bonded_membrane.velocity"] = v_;
  out["bonded_membrane.angular_velocity"] = w_;
  out["bonded_membrane.force"] = force_;
  out["bonded_membrane.torque"] = torque_;
  out["bonded_membrane.shear"] = bonds_.shear();
  out["bonded_membrane.pressure_force"] = pressure_force_;
  Eigen::MatrixXd s(1, 5);
  s << pressure_, fluid_work_, dissipated_, static_cast<double>(step_), time_;
  out["bonded_membrane.scalars"] = s;
  Eigen::MatrixXd esc(1, static_cast<Eigen::Index>(escapes_.size()));
  for (std::size_t k = 0; k < escapes_.size(); ++k)
    esc(0, static_cast<Eigen::Index>(k)) = static_cast<double>(escapes_[k].grain);
  out["bonded_membrane.escaped"] = esc;
}

void BondedMembrane::load_restart(const std::map<std::string, Eigen::MatrixXd>& in) {
  auto get = [&in](const std::string& key, Eigen::Index rows, Eigen::Index cols) -> const Eigen::MatrixXd& {
    const auto it = in.find(key);
    if (it == in.end()) throw InputError("restart", key + ": missing (not a bonded-membrane restart?)");
    if ((rows >= 0 && it->second.rows() != rows) || (cols >= 0 && it->second.cols() != cols))
      throw InputError("restart", key + ": shape (" + std::to_string(it->second.rows()) + ", " +
                                      std::to_string(it->second.cols()) + "), expected (" + std::to_string(rows) +
                                      ", " + std::to_string(cols) + ")");
    return it->second;
  };
  const Eigen::Index n = x_.cols(), nb = lattice_.bonds.cols();
  x_ = get("bonded_membrane.position", 3, n);
  x_prev_ = x_;
  v_ = get("bonded_membrane.velocity", 3, n);
  w_ = get("bonded_membrane.angular_velocity", 3, n);
  force_ = get("bonded_membrane.force", 3, n);
  torque_ = get("bonded_membrane.torque", 3, n);
  bonds_.set_shear(get("bonded_membrane.shear", 3, nb));
  pressure_force_ = get("bonded_membrane.pressure_force", 3, n);
  const Eigen::MatrixXd& s = get("bonded_membrane.scalars", 1, 5);
  pressure_ = s(0, 0);
  fluid_work_ = s(0, 1);
  dissipated_ = s(0, 2);
  step_ = static_cast<std::int64_t>(s(0, 3));
  time_ = s(0, 4);
  const Eigen::MatrixXd& esc = get("bonded_membrane.escaped", 1, -1);
  escapes_.clear();
  escaped_.clear();
  for (Eigen::Index k = 0; k < esc.cols(); ++k) {
    EscapeEvent e;
    e.grain = static_cast<std::int64_t>(esc(0, k));
    escapes_.push_back(e);
    if (escaped_.size() <= static_cast<std::size_t>(e.grain)) escaped_.resize(static_cast<std::size_t>(e.grain) + 1, 0);
    escaped_[static_cast<std::size_t>(e.grain)] = 1;
  }
  pending_dt_ = 0;
  grain_list_valid_ = sphere_list_valid_ = false;
}

}  // namespace tx::sim::bonded
