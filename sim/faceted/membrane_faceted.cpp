#include "sim/faceted/membrane_faceted.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/error.hpp"
#include "core/line_reader.hpp"
#include "sim/errors.hpp"
#include "sim/faceted/sphere_triangle.hpp"

namespace tx::sim::faceted {

namespace {

const std::string kLoc = "[membrane]";

void require(bool ok, const std::string& field, double value, const std::string& what) {
  if (!ok)
    throw ParameterError("membrane." + field, "membrane." + field + " = " + format_significant(value) + ": " + what);
}

void validate(const MembraneSceneParams& p, const MembraneGeometry& g) {
  require(std::isfinite(p.youngs_modulus) && p.youngs_modulus > 0, "youngs_modulus", p.youngs_modulus,
          "must be > 0 Pa (membrane modulus E_m)");
  require(std::isfinite(p.poisson_ratio) && p.poisson_ratio >= 0 && p.poisson_ratio < 0.5, "poisson_ratio",
          p.poisson_ratio, "must be in [0, 0.5) (plane-stress CST)");
  require(std::isfinite(p.thickness) && p.thickness > 0, "thickness", p.thickness,
          "must be > 0 m (membrane thickness t_m)");
  require(std::isfinite(p.density) && p.density > 0, "density", p.density, "must be > 0 kg/m3");
  require(std::isfinite(p.mass_scaling) && p.mass_scaling > 0, "mass_scaling", p.mass_scaling, "must be > 0");
  require(p.layers >= 1 || (p.layers == 0 && p.nodes_per_layer >= 3), "layers", p.layers,
          "must be >= 1 (facet layers on the free height), or 0 with nodes_per_layer given");
  require(p.nodes_per_layer == 0 || p.nodes_per_layer >= 3, "nodes_per_layer", p.nodes_per_layer,
          "must be 0 (derive) or >= 3");
  require(std::isfinite(p.local_damping) && p.local_damping >= 0 && p.local_damping < 1, "local_damping",
          p.local_damping, "must be in [0, 1)");
  if (!(std::isfinite(g.radius) && g.radius > 0))
    throw InputError(kLoc, "membrane geometry: radius = " + format_significant(g.radius) + " m: must be > 0");
  if (!(std::isfinite(g.bottom_z) && std::isfinite(g.top_z) && g.top_z > g.bottom_z))
    throw InputError(kLoc, "membrane geometry: top_z = " + format_significant(g.top_z) +
                               " m must be above bottom_z = " + format_significant(g.bottom_z) + " m");
}

double sign(double v) { return (v > 0) - (v < 0); }

}  // namespace

FacetedMembrane::FacetedMembrane(const MembraneSceneParams& params, const MembraneGeometry& geometry,
                                 const contact::ContactLaw& contact, const FacetedOptions& options)
    : params_(params), geometry_(geometry), contact_(contact), options_(options) {
  validate(params, geometry);
  contact::set_friction(contact_, 0);  // frictionless membrane
  material_.youngs_modulus = params.youngs_modulus;
  material_.poisson_ratio = params.poisson_ratio;
  material_.thickness = params.thickness;
  material_.wrinkling = options.wrinkling;
  material_.slack_residual = options.slack_residual;
  const double height = geometry.top_z - geometry.bottom_z;
  const int n = params.nodes_per_layer > 0 ? params.nodes_per_layer
                                           : derive_nodes_per_layer(geometry.radius, height, params.layers);
  // layers = 0: near-equilateral facets from the given nodes per layer.
  const int layers =
      params.layers > 0 ? params.layers
                        : std::max(1, static_cast<int>(std::lround(
                                          height / (std::sqrt(3.0) / 2 * 2 * std::numbers::pi * geometry.radius / n))));
  mesh_ = build_cylinder_mesh(geometry.radius, geometry.bottom_z, geometry.top_z, layers, n, options.end_layers);
  x_ref_ = mesh_.position;
  x_ = x_ref_;
  const Eigen::Index nn = x_.cols();
  const Eigen::Index nf = mesh_.facets.cols();
  v_ = Matrix3X::Zero(3, nn);
  mass_ = Eigen::VectorXd::Zero(nn);
  ref_.reserve(static_cast<std::size_t>(nf));
  for (Eigen::Index f = 0; f < nf; ++f) {
    const auto a = mesh_.facets(0, f), b = mesh_.facets(1, f), c = mesh_.facets(2, f);
    ref_.push_back(cst_reference(x_.col(a), x_.col(b), x_.col(c)));
    // Lumped mass m_a = sum_e rho t A_e / 3, times the documented mass scaling.
    const double m3 = params.density * params.thickness * ref_.back().area / 3 * params.mass_scaling;
    mass_[a] += m3, mass_[b] += m3, mass_[c] += m3;
  }
  for (Eigen::Index k = 0; k < nn; ++k)
    (mesh_.node_ring[static_cast<std::size_t>(k)] < 0 ? free_ : attached_).push_back(k);
  force_ = force_damped_ = pressure_node_ = pressure_node_old_ = dx_ = Matrix3X::Zero(3, nn);
  internal_ = Matrix3X::Zero(3, 3 * nf);
  pressure_facet_ = Matrix3X::Zero(3, nf);
  oring_ = Matrix3X::Zero(3, static_cast<Eigen::Index>(attached_.size()));
}

void FacetedMembrane::set_pressure(double pressure) {
  if (!std::isfinite(pressure))
    throw InputError(kLoc, "confining pressure = " + format_significant(pressure) + " Pa: not finite");
  pressure_ = pressure;
  max_pressure_ = std::max(max_pressure_, std::abs(pressure));
}

void FacetedMembrane::set_state(const Matrix3X& position, const Matrix3X& velocity) {
  if (position.cols() != x_.cols() || velocity.cols() != x_.cols())
    throw InternalError("FacetedMembrane::set_state: wrong node count");
  x_ = position;
  v_ = velocity;
  candidates_valid_ = false;
}

double FacetedMembrane::critical_timestep(double min_grain_mass, double min_grain_radius) const {
  if (min_grain_mass > 0 && min_grain_radius > 0)
    grain_density_ = min_grain_mass / (4.0 / 3.0 * std::numbers::pi * std::pow(min_grain_radius, 3));
  const double young = material_.youngs_modulus, nu = material_.poisson_ratio, t = material_.thickness;
  Eigen::Matrix3d d;  // plane-stress elasticity (Voigt)
  d << 1, nu, 0, nu, 1, 0, 0, 0, (1 - nu) / 2;
  d *= young / (1 - nu * nu);
  // Block Gershgorin bound: omega^2 <= max_a sum_b ||K_ab|| / sqrt(m_a m_b) (dem-physics.md sect. 2).
  Eigen::VectorXd row = Eigen::VectorXd::Zero(x_.cols());
  const double p = std::abs(pressure_);
  for (Eigen::Index f = 0; f < mesh_.facets.cols(); ++f) {
    const CstReference& ref = ref_[static_cast<std::size_t>(f)];
    const Eigen::Vector3d x1 = x_.col(mesh_.facets(0, f)), x2 = x_.col(mesh_.facets(1, f)),
                          x3 = x_.col(mesh_.facets(2, f));
    const CstResult r = cst_evaluate(ref, material_, x1, x2, x3);
    // SVK tangent grows with the stretch (F D F^T): scale by lambda_max^2 = 1 + 2 e1.
    const double stretch2 = std::max(1.0, 1 + 2 * r.max_principal_strain);
    const double s_abs = std::max(std::abs(r.stress(0, 0) + r.stress(1, 1)) / 2 +
                                      std::hypot((r.stress(0, 0) - r.stress(1, 1)) / 2, r.stress(0, 1)),
                                  0.0);
    Eigen::Matrix<double, 2, 3> g;  // reference shape-function gradients
    g.col(1) = ref.dm_inv.row(0).transpose();
    g.col(2) = ref.dm_inv.row(1).transpose();
    g.col(0) = -(g.col(1) + g.col(2));
    const double lmax = std::max({(x2 - x1).norm(), (x3 - x2).norm(), (x1 - x3).norm()});
    for (int a = 0; a < 3; ++a) {
      Eigen::Matrix<double, 3, 2> ba;
      ba << g(0, a), 0, 0, g(1, a), g(1, a), g(0, a);
      const auto na = mesh_.facets(a, f);
      for (int b = 0; b < 3; ++b) {
        Eigen::Matrix<double, 3, 2> bb;
        bb << g(0, b), 0, 0, g(1, b), g(1, b), g(0, b);
        const Eigen::Matrix2d kab = t * ref.area * ba.transpose() * d * bb;
        const double block = stretch2 * kab.norm() + t * ref.area * s_abs * g.col(a).norm() * g.col(b).norm() +
                             (mesh_.facet_loaded[static_cast<std::size_t>(f)] ? p * lmax / 6 : 0);
        const auto nb = mesh_.facets(b, f);
        row[na] += block / std::sqrt(mass_[na] * mass_[nb]) * mass_[na];  // stored as sum * m_a / sqrt(m_a m_b)
      }
    }
  }
  // Contact stiffness per node: the current contacts (row sums), and an estimate for contacts
  // to come: the Hertz tangent at the overlap a grain of the smallest radius reaches under twice
  // the pressure on its projected area (or 5 % of its radius before a pressure is set), from
  // each of the six facets around a node (every touched facet makes its own contact).
  double contact_k = max_contact_stiffness_;
  if (min_grain_radius > 0) {
    const double pref = std::max(p, max_pressure_);
    const double force = 2 * pref * std::numbers::pi * min_grain_radius * min_grain_radius;
    contact_k = std::max(contact_k, std::visit(
                                        [&](const auto& law) {
                                          return pref > 0 ? law.normal_stiffness_at_force(min_grain_radius, force)
                                                          : law.normal_stiffness_at_overlap(min_grain_radius,
                                                                                            0.05 * min_grain_radius);
                                        },
                                        contact_));
  }
  double omega2 = 0;
  for (const auto a : free_) {
    const double k_now = contact_k_.size() == row.size() ? 1.5 * contact_k_[a] : 0.0;
    omega2 = std::max(omega2, (row[a] + std::max(k_now, 6 * contact_k)) / mass_[a]);
  }
  const double dt =
      omega2 > 0 ? options_.timestep_safety * 2 / std::sqrt(omega2) : std::numeric_limits<double>::infinity();
  last_dt_crit_ = dt;
  return dt;
}

void FacetedMembrane::advance_positions(double dt, const PlatensRef& platens) {
  last_dt_ = dt;
  half_kick(dt);
  for (const auto a : free_) {
    dx_.col(a) = dt * v_.col(a);
    x_.col(a) += dx_.col(a);
  }
  // Attached rows are kinematic: rigidly translated with their platen along z.
  const double shift[2] = {platens.bottom_z - geometry_.bottom_z, platens.top_z - geometry_.top_z};
  const double vel[2] = {platens.bottom_velocity, platens.top_velocity};
  for (const auto a : attached_) {
    const int ring = mesh_.node_ring[static_cast<std::size_t>(a)];
    Eigen::Vector3d xn = x_ref_.col(a);
    xn.z() += shift[ring];
    dx_.col(a) = xn - x_.col(a);
    x_.col(a) = xn;
    v_.col(a) = Eigen::Vector3d(0, 0, vel[ring]);
  }
}

void FacetedMembrane::compute_forces(GrainsRef grains, const PlatensRef& /*platens*/) {
  force_.setZero();
  // Internal (CST) forces.
  elastic_energy_ = 0;
  max_strain_ = -std::numeric_limits<double>::infinity();
  min_strain_ = std::numeric_limits<double>::infinity();
  wrinkled_ = slack_ = 0;
  const Eigen::Index nf = mesh_.facets.cols();
  for (Eigen::Index f = 0; f < nf; ++f) {
    const auto a = mesh_.facets(0, f), b = mesh_.facets(1, f), c = mesh_.facets(2, f);
    const CstResult r = cst_evaluate(ref_[static_cast<std::size_t>(f)], material_, x_.col(a), x_.col(b), x_.col(c));
    internal_.middleCols<3>(3 * f) = r.node_force;
    force_.col(a) += r.node_force.col(0);
    force_.col(b) += r.node_force.col(1);
    force_.col(c) += r.node_force.col(2);
    elastic_energy_ += r.energy;
    if (mesh_.facet_loaded[static_cast<std::size_t>(f)]) {
      max_strain_ = std::max(max_strain_, r.max_principal_strain);
      min_strain_ = std::min(min_strain_, r.min_principal_strain);
      wrinkled_ += r.state == CstState::wrinkled;
      slack_ += r.state == CstState::slack;
    }
  }
  // Follower pressure on the current geometry: -p A_f n_f, 1/3 to each node (group 5).
  pressure_node_old_ = pressure_node_;
  pressure_node_.setZero();
  for (Eigen::Index f = 0; f < nf; ++f) {
    if (!mesh_.facet_loaded[static_cast<std::size_t>(f)]) continue;
    const auto a = mesh_.facets(0, f), b = mesh_.facets(1, f), c = mesh_.facets(2, f);
    const Eigen::Vector3d area_normal = 0.5 * (x_.col(b) - x_.col(a)).cross(x_.col(c) - x_.col(a));
    const Eigen::Vector3d fp = -pressure_ * area_normal;
    pressure_facet_.col(f) = fp;
    for (const auto k : {a, b, c}) pressure_node_.col(k) += fp / 3;
  }
  force_ += pressure_node_;
  // Cumulative fluid work, trapezoidal in the force over the last drift.
  if (pressure_valid_) fluid_work_ += 0.5 * ((pressure_node_old_ + pressure_node_).cwiseProduct(dx_)).sum();
  pressure_valid_ = true;
  dx_.setZero();

  contact_forces(grains);

  // O-rings: the platen supplies whatever keeps the attached nodes on their prescribed path.
  platen_force_[0] = platen_force_[1] = 0;
  for (std::size_t k = 0; k < attached_.size(); ++k) {
    const auto a = attached_[k];
    oring_.col(static_cast<Eigen::Index>(k)) = -force_.col(a);
    platen_force_[mesh_.node_ring[static_cast<std::size_t>(a)]] += force_(2, a);
    force_.col(a).setZero();
  }
  // Cundall local damping on the free nodes: F_k (1 - alpha sgn(F_k v_k)); its work is booked
  // in the kicks that apply it (half_kick).
  const double alpha = params_.local_damping;
  force_damped_.setZero();
  for (const auto a : free_) {
    for (int k = 0; k < 3; ++k) {
      const double fk = force_(k, a), vk = v_(k, a);
      force_damped_(k, a) = fk * (1 - alpha * sign(fk * vk));
    }
  }
  forces_valid_ = true;
}

bool FacetedMembrane::candidates_stale(const GrainsRef& grains) const {
  if (!candidates_valid_ || grains.position.cols() != grains_at_build_.cols()) return true;
  if (grains.position.cols() == 0) return false;
  const double dg = std::sqrt((grains.position - grains_at_build_).colwise().squaredNorm().maxCoeff());
  const double dn = std::sqrt((x_ - nodes_at_build_).colwise().squaredNorm().maxCoeff());
  return dg + dn > skin_;
}

void FacetedMembrane::rebuild_candidates(const GrainsRef& grains) {
  ++rebuilds_;
  candidates_.clear();
  grains_at_build_ = grains.position;
  nodes_at_build_ = x_;
  candidates_valid_ = true;
  const Eigen::Index ng = grains.position.cols();
  const Eigen::Index nf = mesh_.facets.cols();
  if (ng == 0) return;
  const double r_max = grains.radius.maxCoeff();
  skin_ = options_.skin_factor * r_max;
  Matrix3X lo(3, nf), hi(3, nf);
  double extent = 0;
  for (Eigen::Index f = 0; f < nf; ++f) {
    const Eigen::Vector3d a = x_.col(mesh_.facets(0, f)), b = x_.col(mesh_.facets(1, f)),
                          c = x_.col(mesh_.facets(2, f));
    lo.col(f) = a.cwiseMin(b).cwiseMin(c);
    hi.col(f) = a.cwiseMax(b).cwiseMax(c);
    extent = std::max(extent, (hi.col(f) - lo.col(f)).maxCoeff());
  }
  const Eigen::Vector3d box_lo = lo.rowwise().minCoeff(), box_hi = hi.rowwise().maxCoeff();
  // Uniform grid of facets; a facet is binned in every cell its box overlaps.
  double h = std::max(extent, 2 * (r_max + skin_));
  Eigen::Array3i dims;
  for (;;) {
    for (int k = 0; k < 3; ++k) dims[k] = std::max(1, static_cast<int>(std::ceil((box_hi[k] - box_lo[k]) / h)));
    if (static_cast<double>(dims.prod()) <= 2e5) break;
    h *= 2;  // a far-flung node must not blow the grid up
  }
  auto cell_of = [&](double v, int k) {
    return std::clamp(static_cast<int>(std::floor((v - box_lo[k]) / h)), 0, dims[k] - 1);
  };
  const int ncell = dims.prod();
  std::vector<int> start(static_cast<std::size_t>(ncell) + 1, 0), items;
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (Eigen::Index f = 0; f < nf; ++f) {
      const int i0 = cell_of(lo(0, f), 0), i1 = cell_of(hi(0, f), 0), j0 = cell_of(lo(1, f), 1),
                j1 = cell_of(hi(1, f), 1), k0 = cell_of(lo(2, f), 2), k1 = cell_of(hi(2, f), 2);
      for (int i = i0; i <= i1; ++i)
        for (int j = j0; j <= j1; ++j)
          for (int k = k0; k <= k1; ++k) {
            const int cell = (k * dims[1] + j) * dims[0] + i;
            if (pass == 0)
              ++start[static_cast<std::size_t>(cell) + 1];
            else
              items[static_cast<std::size_t>(fill[static_cast<std::size_t>(cell)]++)] = static_cast<int>(f);
          }
    }
    if (pass == 0) {
      for (int c = 0; c < ncell; ++c) start[static_cast<std::size_t>(c) + 1] += start[static_cast<std::size_t>(c)];
      items.resize(static_cast<std::size_t>(start.back()));
    }
  }
  std::vector<Eigen::Index> stamp(static_cast<std::size_t>(nf), -1);
  for (Eigen::Index g = 0; g < ng; ++g) {
    const double reach = grains.radius[g] + skin_;
    const Eigen::Vector3d p = grains.position.col(g);
    const Eigen::Vector3d glo = p.array() - reach, ghi = p.array() + reach;
    if ((ghi.array() < box_lo.array()).any() || (glo.array() > box_hi.array()).any()) continue;
    const int i0 = cell_of(glo[0], 0), i1 = cell_of(ghi[0], 0), j0 = cell_of(glo[1], 1), j1 = cell_of(ghi[1], 1),
              k0 = cell_of(glo[2], 2), k1 = cell_of(ghi[2], 2);
    for (int i = i0; i <= i1; ++i)
      for (int j = j0; j <= j1; ++j)
        for (int k = k0; k <= k1; ++k) {
          const int cell = (k * dims[1] + j) * dims[0] + i;
          for (int s = start[static_cast<std::size_t>(cell)]; s < start[static_cast<std::size_t>(cell) + 1]; ++s) {
            const int f = items[static_cast<std::size_t>(s)];
            if (stamp[static_cast<std::size_t>(f)] == g) continue;
            stamp[static_cast<std::size_t>(f)] = g;
            if ((ghi.array() < lo.col(f).array()).any() || (glo.array() > hi.col(f).array()).any()) continue;
            candidates_.emplace_back(g, f);
          }
        }
  }
}

void FacetedMembrane::contact_forces(GrainsRef& grains) {
  contacts_.clear();
  contact_energy_ = 0;
  max_contact_stiffness_ = 0;
  contact_k_.setZero(x_.cols());
  if (candidates_stale(grains)) rebuild_candidates(grains);
  update_facet_normals();
  double viscous = 0;
  std::vector<FacetContact> local;
  std::size_t s = 0;
  while (s < candidates_.size()) {
    const std::int64_t g = candidates_[s].first;
    local.clear();
    s = touched_facets(grains, s, local);
    // Every touched facet contributes its own closest-point contact (face, edge or vertex),
    // as YADE's Ig2_Sphere_Facet does. The contact energy is then a sum of per-facet contact
    // energies, continuous as a grain slides between faces, edges and vertices, so no energy
    // is pumped into the light membrane nodes. (Rules that keep one feature per shared edge or
    // vertex, or one contact per patch, make the force jump at region changes or chatter in
    // concave creases; both were tried and pump energy.) The price: a grain over a shared edge
    // or vertex of a flat patch is counted by each facet sharing it (docs/membrane-faceted.md).
    std::visit([&](const auto& law) { apply_contacts(law, grains, g, local, viscous); }, contact_);
  }
  dissipated_energy_ += viscous * last_dt_;
}

void FacetedMembrane::update_facet_normals() {
  const Eigen::Index nf = mesh_.facets.cols();
  facet_normal_.resize(3, nf);
  facet_normal_len_.resize(nf);
  for (Eigen::Index f = 0; f < nf; ++f) {
    const Eigen::Vector3d a = x_.col(mesh_.facets(0, f)), b = x_.col(mesh_.facets(1, f)),
                          c = x_.col(mesh_.facets(2, f));
    const Eigen::Vector3d normal_out = (b - a).cross(c - a);
    const double len = normal_out.norm();
    facet_normal_len_[f] = len > 0 ? len : 0;
    facet_normal_.col(f) = len > 0 ? Eigen::Vector3d(normal_out / len) : Eigen::Vector3d::Zero();
  }
}

std::size_t FacetedMembrane::touched_facets(const GrainsRef& grains, std::size_t s,
                                            std::vector<FacetContact>& local) const {
  const std::int64_t g = candidates_[s].first;
  const double r = grains.radius[g];
  const Eigen::Vector3d p = grains.position.col(g);
  for (; s < candidates_.size() && candidates_[s].first == g; ++s) {
    const std::int64_t f = candidates_[s].second;
    const std::int64_t n[3] = {mesh_.facets(0, f), mesh_.facets(1, f), mesh_.facets(2, f)};
    if (!(facet_normal_len_[f] > 0)) continue;
    const Eigen::Vector3d a = x_.col(n[0]), b = x_.col(n[1]), c = x_.col(n[2]);
    const Eigen::Vector3d normal_out = facet_normal_.col(f);
    // Signed distance, > 0 outside the sample. Faces are one-sided (they push inwards, up to an
    // overlap of 2 r); edges and vertices are two-sided, so that an edge contact does not
    // appear or vanish with a jump when the centre crosses the plane's extension.
    const double d = (p - a).dot(normal_out);
    if (d >= r || d <= -r) continue;
    const ClosestPoint cp = closest_point_on_triangle(p, a, b, c);
    FacetContact cand{f, cp.region, cp.point, cp.bary, -normal_out, 0};
    if (cp.region == TriangleRegion::face) {
      // Also a centre beyond the plane (d >= 0, overlap > r) is pushed back in, so a grain
      // that overlaps a soft membrane by more than its radius is caught, not let through.
      cand.overlap = r + d;
    } else {
      const Eigen::Vector3d gap = p - cp.point;
      const double dist = gap.norm();
      if (!(dist < r) || !(dist > 0)) continue;
      cand.overlap = r - dist;
      cand.normal = gap / dist;
    }
    local.push_back(cand);
  }
  return s;
}

template <class Law>
void FacetedMembrane::apply_contacts(const Law& law, GrainsRef& grains, std::int64_t g,
                                     const std::vector<FacetContact>& local, double& viscous) {
  const double r = grains.radius[g];
  // grain mass from the density critical_timestep saw (the driver keeps the masses)
  const double inv_mg = grain_density_ > 0 ? 1 / (grain_density_ * 4.0 / 3.0 * std::numbers::pi * r * r * r) : 0;
  double history[Law::history_size] = {};  // frictionless: nothing to keep
  for (const FacetContact& c : local) {
    const std::int64_t n[3] = {mesh_.facets(0, c.facet), mesh_.facets(1, c.facet), mesh_.facets(2, c.facet)};
    // the facet at the contact point: velocity sum l_a v_a, effective mass 1/m = sum l_a^2 / m_a
    Eigen::Vector3d vq = Eigen::Vector3d::Zero();
    double inv_mf = 0;
    for (int k = 0; k < 3; ++k) {
      vq += c.bary[k] * v_.col(n[k]);
      if (mesh_.node_ring[static_cast<std::size_t>(n[k])] < 0) inv_mf += c.bary[k] * c.bary[k] / mass_[n[k]];
    }
    const double inv_m = inv_mf + inv_mg;
    const Eigen::Vector3d vrel = grains.velocity.col(g) - vq;
    const contact::ContactGeometry geo{
        {c.normal.x(), c.normal.y(), c.normal.z()}, c.overlap, {vrel.x(), vrel.y(), vrel.z()}};
    // a flat facet: R* = r; no damping without a mass. dt = 1: the sum of (F_ne - F_n) v_n
    // is multiplied by the step once (frictionless, so the kernel uses dt for nothing else)
    const contact::ContactForce cf = contact::facet_force(law, geo, r, inv_m, history, 1.0, viscous);
    max_contact_stiffness_ = std::max(max_contact_stiffness_, cf.stiffness);
    contact_energy_ += Law::normal_energy(cf.elastic, c.overlap);
    const Eigen::Vector3d fg = cf.normal * c.normal;
    grains.force.col(g) += fg;
    for (int k = 0; k < 3; ++k) {
      force_.col(n[k]) -= c.bary[k] * fg;
      contact_k_[n[k]] += c.bary[k] * cf.stiffness;  // Gershgorin row sum of this contact's stiffness
    }
    contacts_.push_back({g, c.facet, fg, c.point});
  }
}

void FacetedMembrane::advance_velocities(double dt) { half_kick(dt); }

void FacetedMembrane::half_kick(double dt) {
  // The nodes are light: their velocity changes a lot within a half step, so the damping force
  // is booked against the mean velocity of the kick, which is exactly its share of the change
  // of kinetic energy (booking it against the start velocity left the budget 3-27 % open).
  double damping_work = 0;
  for (const auto a : free_) {
    const Eigen::Vector3d v0 = v_.col(a);
    v_.col(a) += 0.5 * dt / mass_[a] * force_damped_.col(a);
    damping_work += (force_damped_.col(a) - force_.col(a)).dot(v0 + v_.col(a));
  }
  dissipated_energy_ -= 0.25 * dt * damping_work;
}

double FacetedMembrane::platen_force_z(int platen) const {
  if (platen != 0 && platen != 1) throw InternalError("platen_force_z: platen must be 0 or 1");
  return platen_force_[platen];
}

double FacetedMembrane::kinetic_energy() const {
  return 0.5 * (v_.colwise().squaredNorm().transpose().cwiseProduct(mass_)).sum();
}

double FacetedMembrane::mean_radius() const {
  double sum = 0;
  int count = 0;
  for (int j = mesh_.bottom_face_row; j <= mesh_.top_face_row; ++j)
    for (int i = 0; i < mesh_.nodes_per_row; ++i) {
      const auto k = mesh_.node(j, i);
      sum += std::hypot(x_(0, k), x_(1, k));
      ++count;
    }
  return sum / count;
}

double FacetedMembrane::row_polygon_area(int row) const {
  double twice = 0;
  for (int i = 0; i < mesh_.nodes_per_row; ++i) {
    const auto a = mesh_.node(row, i), b = mesh_.node(row, i + 1);
    twice += x_(0, a) * x_(1, b) - x_(0, b) * x_(1, a);
  }
  return 0.5 * twice;
}

double FacetedMembrane::end_area(int platen) const {
  return row_polygon_area(platen == 0 ? mesh_.bottom_face_row : mesh_.top_face_row);
}

double FacetedMembrane::enclosed_volume() const {
  // V = (1/3) closed-surface integral of x.n: (1/6) x_a.(x_b x x_c) per lateral facet, plus the
  // planar caps (1/3) z A n_z.
  double six_v = 0;
  for (Eigen::Index f = 0; f < mesh_.facets.cols(); ++f) {
    if (!mesh_.facet_loaded[static_cast<std::size_t>(f)]) continue;
    const Eigen::Vector3d a = x_.col(mesh_.facets(0, f)), b = x_.col(mesh_.facets(1, f)),
                          c = x_.col(mesh_.facets(2, f));
    six_v += a.dot(b.cross(c));
  }
  const double zb = x_(2, mesh_.node(mesh_.bottom_face_row, 0)), zt = x_(2, mesh_.node(mesh_.top_face_row, 0));
  return six_v / 6 + (zt * end_area(1) - zb * end_area(0)) / 3;
}

int FacetedMembrane::inverted_facets() const {
  int count = 0;
  for (Eigen::Index f = 0; f < mesh_.facets.cols(); ++f) {
    if (!mesh_.facet_loaded[static_cast<std::size_t>(f)]) continue;
    const Eigen::Vector3d a = x_.col(mesh_.facets(0, f)), b = x_.col(mesh_.facets(1, f)),
                          c = x_.col(mesh_.facets(2, f));
    const Eigen::Vector3d normal = (b - a).cross(c - a);
    const Eigen::Vector3d centroid = (a + b + c) / 3;
    count += normal.x() * centroid.x() + normal.y() * centroid.y() < 0;
  }
  return count;
}

void FacetedMembrane::record(Frame& frame) const {
  MembraneState ms;
  ms.kind = MembraneKind::faceted;
  ms.node_position = x_;
  ms.node_velocity = v_;
  ms.node_mass = mass_;
  ms.node_ring = mesh_.node_ring;
  ms.facets = mesh_.facets;
  frame.membrane = std::move(ms);
  if (!forces_valid_) return;  // no forces computed yet: the groups are absent, not zero

  ForceSet g2;
  const auto nc = static_cast<Eigen::Index>(contacts_.size());
  g2.force.resize(3, nc), g2.point.resize(3, nc), g2.branch.resize(3, 0);
  for (Eigen::Index k = 0; k < nc; ++k) {
    const Contact& c = contacts_[static_cast<std::size_t>(k)];
    g2.force.col(k) = c.force;
    g2.point.col(k) = c.point;
    g2.body.push_back(c.grain);
    g2.other.push_back(c.facet);
  }
  frame.groups[ForceGroup::membrane_grain] = std::move(g2);

  ForceSet g4;
  const auto na = static_cast<Eigen::Index>(attached_.size());
  g4.force = oring_;
  g4.point.resize(3, na), g4.branch.resize(3, 0);
  for (Eigen::Index k = 0; k < na; ++k) {
    const auto a = attached_[static_cast<std::size_t>(k)];
    g4.point.col(k) = x_.col(a);
    g4.body.push_back(a);
    g4.other.push_back(mesh_.node_ring[static_cast<std::size_t>(a)]);
  }
  frame.groups[ForceGroup::oring] = std::move(g4);

  ForceSet g5, g6;
  const Eigen::Index nf = mesh_.facets.cols();
  const auto nl = static_cast<Eigen::Index>(std::count(mesh_.facet_loaded.begin(), mesh_.facet_loaded.end(), true));
  g5.force.resize(3, nl), g5.point.resize(3, nl), g5.branch.resize(3, 0);
  g6.force = internal_;
  g6.point.resize(3, 3 * nf), g6.branch.resize(3, 3 * nf);
  Eigen::Index k5 = 0;
  for (Eigen::Index f = 0; f < nf; ++f) {
    const std::int64_t n[3] = {mesh_.facets(0, f), mesh_.facets(1, f), mesh_.facets(2, f)};
    const Eigen::Vector3d centroid = (x_.col(n[0]) + x_.col(n[1]) + x_.col(n[2])) / 3;
    if (mesh_.facet_loaded[static_cast<std::size_t>(f)]) {
      g5.force.col(k5) = pressure_facet_.col(f);
      g5.point.col(k5) = centroid;
      g5.body.push_back(f);
      g5.other.push_back(-1);
      ++k5;
    }
    for (int a = 0; a < 3; ++a) {
      g6.point.col(3 * f + a) = x_.col(n[a]);
      g6.branch.col(3 * f + a) = centroid - x_.col(n[a]);
      g6.body.push_back(n[a]);
      g6.other.push_back(f);
    }
  }
  frame.groups[ForceGroup::fluid_membrane] = std::move(g5);
  frame.groups[ForceGroup::membrane_internal] = std::move(g6);
  frame.membrane_resultant = force_;
}

void FacetedMembrane::save_restart(std::map<std::string, Eigen::MatrixXd>& out) const {
  out["faceted_position"] = x_;
  out["faceted_velocity"] = v_;
  out["faceted_force"] = force_damped_;
  out["faceted_force_undamped"] = force_;          // the damping share of the next kick
  out["faceted_pressure_force"] = pressure_node_;  // the fluid work of the next drift (trapezoid)
  Eigen::MatrixXd s(1, 4);
  s << pressure_, max_pressure_, fluid_work_, dissipated_energy_;
  out["faceted_scalars"] = s;
}

void FacetedMembrane::load_restart(const std::map<std::string, Eigen::MatrixXd>& in) {
  auto get = [&](const std::string& key, Eigen::Index rows, Eigen::Index cols) -> const Eigen::MatrixXd& {
    const auto it = in.find(key);
    if (it == in.end()) throw InputError("restart", key + ": missing (faceted membrane restart state)");
    if (it->second.rows() != rows || it->second.cols() != cols)
      throw InputError("restart", key + ": expected " + std::to_string(rows) + " x " + std::to_string(cols) + ", got " +
                                      std::to_string(it->second.rows()) + " x " + std::to_string(it->second.cols()) +
                                      " (different membrane mesh?)");
    if (!it->second.allFinite()) throw InputError("restart", key + ": non-finite value");
    return it->second;
  };
  const Eigen::Index nn = x_.cols();
  const Eigen::MatrixXd& x = get("faceted_position", 3, nn);
  const Eigen::MatrixXd& v = get("faceted_velocity", 3, nn);
  const Eigen::MatrixXd& f = get("faceted_force", 3, nn);
  const Eigen::MatrixXd& s = get("faceted_scalars", 1, 4);
  x_ = x;
  v_ = v;
  force_damped_ = f;
  // Restarts written before these two keys: the first kick books no damping share and the
  // first drift no fluid work (a one-step gap in the energy budget).
  force_ = in.count("faceted_force_undamped") ? get("faceted_force_undamped", 3, nn) : f;
  pressure_valid_ = in.count("faceted_pressure_force") > 0;
  if (pressure_valid_) pressure_node_ = get("faceted_pressure_force", 3, nn);
  pressure_ = s(0, 0), max_pressure_ = s(0, 1), fluid_work_ = s(0, 2), dissipated_energy_ = s(0, 3);
  candidates_valid_ = false;
  forces_valid_ = false;
}

void FacetedMembrane::diagnostics(std::map<std::string, double>& scalars) const {
  const auto nl = static_cast<double>(std::count(mesh_.facet_loaded.begin(), mesh_.facet_loaded.end(), true));
  scalars["membrane_volume"] = enclosed_volume();
  scalars["membrane_end_area"] = 0.5 * (end_area(0) + end_area(1));
  scalars["membrane_inverted_facets"] = inverted_facets();
  scalars["membrane_contacts"] = static_cast<double>(contacts_.size());
  if (forces_valid_) {
    scalars["membrane_max_strain"] = max_strain_;
    scalars["membrane_min_strain"] = min_strain_;
    scalars["membrane_wrinkled_fraction"] = wrinkled_ / nl;
    scalars["membrane_slack_fraction"] = slack_ / nl;
  }
  if (last_dt_crit_ > 0) scalars["membrane_dt_crit"] = last_dt_crit_;
}

}  // namespace tx::sim::faceted

namespace tx::sim {

std::unique_ptr<LateralBoundary> make_faceted_membrane(const MembraneSceneParams& params,
                                                       const MembraneGeometry& geometry,
                                                       const contact::ContactLaw& contact) {
  return std::make_unique<faceted::FacetedMembrane>(params, geometry, contact);
}

}  // namespace tx::sim
