// Faceted membrane as a LateralBoundary, driven by a small explicit loop of its own (no DEM
// driver): mesh and factory, the pressure identity on deformed meshes, the closed-end
// inflation test against the thin-shell solution, grain-facet contacts, record and restart.
#include "sim/faceted/membrane_faceted.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "core/error.hpp"

namespace {

using tx::sim::contact::ContactLaw;
using tx::sim::contact::HertzMindlin;
using tx::sim::GrainsRef;
using tx::sim::MembraneGeometry;
using tx::sim::MembraneSceneParams;
using tx::sim::PlatensRef;
using tx::sim::faceted::FacetedMembrane;
using tx::sim::faceted::FacetedOptions;

MembraneSceneParams sand_params() {
  MembraneSceneParams p;
  p.layers = 12;
  p.nodes_per_layer = 20;  // the paper's 480 facets in 12 layers
  return p;
}
const MembraneGeometry kSand{0.019, 0.0, 0.076};

/// Grains (70 GPa, 0.2) against the membrane's contact material; restitution 1: undamped.
ContactLaw contact_params(double youngs = 1.4e6, double poisson = 0.3, double restitution = 1) {
  return HertzMindlin::make(70e9, 0.2, youngs, poisson, 0, restitution);
}
/// The restitution whose membrane contact damping gamma_n = 2 zeta sqrt(S_n m*), zeta = -beta(e),
/// has the damping ratio zeta.
double restitution_of_damping_ratio(double zeta) {
  const double beta = -zeta;
  return std::exp(beta * std::numbers::pi / std::sqrt(1 - beta * beta));
}

struct NoGrains {
  tx::Matrix3X x = tx::Matrix3X(3, 0), v = tx::Matrix3X(3, 0), f = tx::Matrix3X(3, 0);
  Eigen::VectorXd r = Eigen::VectorXd(0);
  GrainsRef ref() { return GrainsRef{x, v, r, f}; }
};

TEST(FacetedMembrane, FactoryBuildsThePaperSandMesh) {
  auto b = tx::sim::make_faceted_membrane(sand_params(), kSand, contact_params());
  ASSERT_EQ(b->name(), "faceted_membrane");
  const auto& m = dynamic_cast<const FacetedMembrane&>(*b);
  // 12 free layers + 2 attached end layers, 20 nodes per row: 15 rows, 560 facets.
  EXPECT_EQ(m.mesh().rows, 15);
  EXPECT_EQ(m.mesh().facets.cols(), 14 * 40);
  EXPECT_EQ(std::count(m.mesh().facet_loaded.begin(), m.mesh().facet_loaded.end(), true), 480);
  EXPECT_EQ(std::count(m.mesh().node_ring.begin(), m.mesh().node_ring.end(), -1), 11 * 20);
  // Lumped masses add up to rho t A of the whole mesh (lateral area of a 20-gon prism).
  // Each triangle: chord base s, apex half a spacing round at radius R, layer height dz.
  const double side = 2 * 0.019 * std::sin(std::numbers::pi / 20), dz = 0.076 / 12;
  const double height = std::hypot(dz, 0.019 * (1 - std::cos(std::numbers::pi / 20)));
  const double area = 14 * 40 * 0.5 * side * height;
  EXPECT_NEAR(m.node_mass().sum(), 1100 * 0.3e-3 * area, 1e-12);
  // Every facet normal points outwards.
  EXPECT_EQ(m.inverted_facets(), 0);
  // Volume of the prism-like polyhedron: close to pi R^2 H, below it.
  const double v_cyl = std::numbers::pi * 0.019 * 0.019 * 0.076;
  EXPECT_LT(m.enclosed_volume(), v_cyl);
  EXPECT_GT(m.enclosed_volume(), 0.95 * v_cyl);
}

TEST(FacetedMembrane, RejectsBadParametersNamingTheField) {
  MembraneSceneParams p = sand_params();
  p.thickness = -0.5e-3;
  try {
    FacetedMembrane m(p, kSand, contact_params());
    FAIL() << "no InputError";
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr("membrane.thickness = -0.0005"));
    EXPECT_THAT(e.what(), testing::HasSubstr("must be > 0"));
  }
  p = sand_params();
  p.poisson_ratio = 0.5;
  EXPECT_THROW(FacetedMembrane(p, kSand, contact_params()), tx::InputError);
  EXPECT_THROW(FacetedMembrane(sand_params(), MembraneGeometry{0.019, 0.05, 0.05}, contact_params()), tx::InputError);
}

// Love-Weber sum -(1/V) sum f (x) x of one group, compression positive.
Eigen::Matrix3d group_stress(const tx::ForceSet& g, double volume) {
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
  for (Eigen::Index k = 0; k < g.force.cols(); ++k) s -= g.force.col(k) * g.point.col(k).transpose();
  return s / volume;
}

TEST(FacetedMembrane, AppliedPressureStressIsExactOnDeformedMeshes) {
  // physics-notes.md: sigma_xx = sigma_yy = p and sigma_zz = p (1 - H A_end / V), any shape.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 5; ++trial) {
    FacetedMembrane m(sand_params(), kSand, contact_params());
    const double p = 60e3 * (1 + trial);
    m.set_pressure(p);
    // Platens moved (axial strain), free nodes displaced randomly (bulging + noise).
    const PlatensRef platens{0.002 * trial, 0.076 - 0.003 * trial, 0, 0};
    NoGrains none;
    m.advance_positions(1e-9, platens);
    tx::Matrix3X x = m.node_position();
    for (Eigen::Index k = 0; k < x.cols(); ++k) {
      if (m.mesh().node_ring[static_cast<std::size_t>(k)] >= 0) continue;
      const double bulge = 1 + 0.1 * trial * std::sin(std::numbers::pi * x(2, k) / 0.076);
      x(0, k) = x(0, k) * bulge + 1e-3 * u(rng);
      x(1, k) = x(1, k) * bulge + 1e-3 * u(rng);
      x(2, k) += 1e-3 * u(rng);
    }
    m.set_state(x, m.node_velocity());
    m.compute_forces(none.ref(), platens);
    tx::Frame frame;
    m.record(frame);
    tx::validate_frame(frame, "test");
    ASSERT_TRUE(frame.has(tx::ForceGroup::fluid_membrane));
    const double v = m.enclosed_volume(), h = platens.top_z - platens.bottom_z;
    EXPECT_NEAR(m.end_area(0), m.end_area(1), 1e-15);
    const Eigen::Matrix3d s = group_stress(*frame.group(tx::ForceGroup::fluid_membrane), v);
    EXPECT_NEAR(s(0, 0) / p, 1, 1e-9) << trial;
    EXPECT_NEAR(s(1, 1) / p, 1, 1e-9) << trial;
    EXPECT_NEAR(s(2, 2) / p, 1 - h * m.end_area(0) / v, 1e-9) << trial;
    EXPECT_NEAR(s(0, 1) / p, 0, 1e-9);
    EXPECT_NEAR(s(0, 2) / p, 0, 1e-9);
    // The group-5 forces total p times the lateral area and have zero resultant with the caps.
    Eigen::Vector3d total = Eigen::Vector3d::Zero();
    for (Eigen::Index k = 0; k < frame.group(tx::ForceGroup::fluid_membrane)->force.cols(); ++k)
      total += frame.group(tx::ForceGroup::fluid_membrane)->force.col(k);
    EXPECT_LT(total.head<2>().norm(), 1e-9 * p * m.end_area(0));
    EXPECT_NEAR(total.z(), 0, 1e-9 * p * m.end_area(0));  // the two caps cancel (same area)
  }
}

// Volume by a different decomposition: tetrahedra from the axis point at mid-height.
TEST(FacetedMembrane, EnclosedVolumeMatchesTetrahedronSum) {
  FacetedMembrane m(sand_params(), kSand, contact_params());
  tx::Matrix3X x = m.node_position();
  for (Eigen::Index k = 0; k < x.cols(); ++k)
    if (m.mesh().node_ring[static_cast<std::size_t>(k)] < 0) x.col(k).head<2>() *= 1 + 0.01 * (k % 7);
  m.set_state(x, m.node_velocity());
  const Eigen::Vector3d o(0.001, -0.002, 0.03);
  double v = 0;
  for (Eigen::Index f = 0; f < m.mesh().facets.cols(); ++f) {
    if (!m.mesh().facet_loaded[static_cast<std::size_t>(f)]) continue;
    const Eigen::Vector3d a = x.col(m.mesh().facets(0, f)) - o, b = x.col(m.mesh().facets(1, f)) - o,
                          c = x.col(m.mesh().facets(2, f)) - o;
    v += a.dot(b.cross(c)) / 6;
  }
  v += m.end_area(0) * o.z() / 3 + m.end_area(1) * (0.076 - o.z()) / 3;  // caps: cones of height |z - o_z|
  EXPECT_NEAR(m.enclosed_volume(), v, 1e-12 * v);
}

TEST(FacetedMembrane, RigidRotationAboutTheAxisGivesNoInternalForce) {
  FacetedMembrane m(sand_params(), kSand, contact_params());
  const Eigen::Matrix3d q = Eigen::AngleAxisd(0.9, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const tx::Matrix3X x = q * m.node_position();
  m.set_state(x, m.node_velocity());
  NoGrains none;
  m.compute_forces(none.ref(), PlatensRef{0, 0.076, 0, 0});
  tx::Frame frame;
  m.record(frame);
  // Round-off only, relative to E t l (the force of a unit strain on a 6 mm facet).
  EXPECT_LT(frame.group(tx::ForceGroup::membrane_internal)->force.norm(), 1e-12 * 1.4e6 * 0.3e-3 * 0.006);
  EXPECT_LT(m.elastic_energy(), 1e-20);
}

struct InflationResult {
  double mid_radius = 0;         // m, mean radius of the mid-height row
  double axial_stretch = 0;      // H / H0
  double mid_axial_stretch = 0;  // stretch of the middle half of the height (away from the O-rings)
  double dt = 0;
  int steps = 0;
};

// Closed-end cylinder under internal pressure p: bottom platen fixed, top platen free, pushed
// up by p A_end and held by the membrane. Explicit loop with Cundall damping until static.
InflationResult inflate(double p, int n_per_row, int layers, double height) {
  MembraneSceneParams par;
  par.nodes_per_layer = n_per_row;
  par.layers = layers;
  par.local_damping = 0.7;
  const double r0 = 0.019;
  FacetedMembrane m(par, MembraneGeometry{r0, 0, height}, contact_params());
  m.set_pressure(-p);  // net internal pressure
  InflationResult out;
  out.dt = m.critical_timestep(0, 0);
  const double dt = out.dt;
  const double platen_mass = 0.1 * m.node_mass().sum();
  const double a_end = m.end_area(1);
  double z = height, vz = 0, fz = 0;
  NoGrains none;
  const int mid = (m.mesh().bottom_face_row + m.mesh().top_face_row) / 2;
  auto mid_radius = [&] {
    double s = 0;
    for (int i = 0; i < m.mesh().nodes_per_row; ++i) s += m.node_position().col(m.mesh().node(mid, i)).head<2>().norm();
    return s / m.mesh().nodes_per_row;
  };
  double last = 0;
  for (int step = 1; step <= 60000; ++step) {
    vz += 0.5 * dt * fz / platen_mass;
    z += dt * vz;
    const PlatensRef pl{0, z, 0, vz};
    m.advance_positions(dt, pl);
    m.compute_forces(none.ref(), pl);
    fz = p * a_end + m.platen_force_z(1);
    fz *= 1 - 0.7 * ((fz * vz > 0) - (fz * vz < 0));
    vz += 0.5 * dt * fz / platen_mass;
    m.advance_velocities(dt);
    if (step % 1000 == 0) {
      const double now = mid_radius();
      out.steps = step;
      if (std::abs(now - last) < 1e-9 * r0 && std::abs(vz) * 1000 * dt < 1e-9 * height) break;
      last = now;
    }
  }
  out.mid_radius = mid_radius();
  out.axial_stretch = z / height;
  const int quarter = (m.mesh().top_face_row - m.mesh().bottom_face_row) / 4;
  auto row_z = [&](int row) {
    double s = 0;
    for (int i = 0; i < m.mesh().nodes_per_row; ++i) s += m.node_position()(2, m.mesh().node(row, i));
    return s / m.mesh().nodes_per_row;
  };
  const double dz0 = 2 * quarter * height / (m.mesh().top_face_row - m.mesh().bottom_face_row);
  out.mid_axial_stretch = (row_z(mid + quarter) - row_z(mid - quarter)) / dz0;
  EXPECT_EQ(m.inverted_facets(), 0);
  return out;
}

TEST(FacetedMembrane, InflationSmallStrainMatchesClosedEndThinShell) {
  // Closed ends (axial load p pi r^2 from the free top cap): u_r = p R^2 / (E t) (1 - nu/2),
  // at mid-height of a cylinder 4 R long (the attached rows stay at R0; their effect decays
  // within ~R/6 at this pressure).
  const double e = 1.4e6, t = 0.3e-3, nu = 0.3, r0 = 0.019;
  const double p = 1e-3 * e * t / r0;  // hoop strain ~ 0.85e-3
  const InflationResult res = inflate(p, 40, 30, 4 * r0);
  const double u_shell = p * r0 * r0 / (e * t) * (1 - nu / 2);
  const double u = res.mid_radius - r0;
  const double ez_shell = p * r0 / (e * t) * (0.5 - nu);
  std::printf(
      "[inflation small] p = %.4g Pa, u_r = %.6g m, thin shell %.6g m, ratio %.5f; mid-height eps_z = "
      "%.4g (shell %.4g), overall H/H0 - 1 = %.4g; dt = %.3g s, %d steps\n",
      p, u, u_shell, u / u_shell, res.mid_axial_stretch - 1, ez_shell, res.axial_stretch - 1, res.dt, res.steps);
  EXPECT_NEAR(u / u_shell, 1, 0.01);
  EXPECT_NEAR((res.mid_axial_stretch - 1) / ez_shell, 1, 0.02);
}

// Exact SVK membrane solution of the closed-end cylinder for a given hoop stretch: the
// pressure and the axial stretch (t0 S_th = p R l_z, t0 S_z = p R l_th^2 / (2 l_z)).
void svk_closed_end(double lth, double e, double nu, double t, double r0, double& p, double& lz) {
  const double d = e / (1 - nu * nu), eth = 0.5 * (lth * lth - 1);
  auto g = [&](double l) {  // S_z / S_th - l_th^2 / (2 l_z^2) = 0
    const double ez = 0.5 * (l * l - 1);
    return (ez + nu * eth) / (eth + nu * ez) - lth * lth / (2 * l * l);
  };
  double lo = 0.9, hi = 1.5;
  for (int k = 0; k < 200; ++k) {
    const double mid = 0.5 * (lo + hi);
    (g(lo) * g(mid) <= 0 ? hi : lo) = mid;
  }
  lz = 0.5 * (lo + hi);
  p = t * d * (eth + nu * 0.5 * (lz * lz - 1)) / (r0 * lz);
}

TEST(FacetedMembrane, InflationLargeStrainMatchesSvkClosedEndSolution) {
  const double e = 1.4e6, t = 0.3e-3, nu = 0.3, r0 = 0.019;
  double p = 0, lz = 0;
  svk_closed_end(1.10, e, nu, t, r0, p, lz);
  const InflationResult res = inflate(p, 40, 30, 4 * r0);
  const double hoop = res.mid_radius / r0 - 1;
  const double linear = p * r0 / (e * t) * (1 - nu / 2);
  std::printf(
      "[inflation 10%%] p = %.5g Pa: hoop strain %.5f (SVK exact 0.10000, linear shell %.5f), "
      "mid-height axial stretch %.5f (SVK exact %.5f), overall H/H0 %.5f, %d steps\n",
      p, hoop, linear, res.mid_axial_stretch, lz, res.axial_stretch, res.steps);
  EXPECT_NEAR(hoop / 0.10, 1, 0.01);
  EXPECT_NEAR(res.mid_axial_stretch, lz, 0.002);
}

// A grain pressed on the membrane from inside at a given position; returns the membrane after
// one force evaluation.
struct OneGrain {
  tx::Matrix3X x = tx::Matrix3X(3, 1), v = tx::Matrix3X::Zero(3, 1), f = tx::Matrix3X::Zero(3, 1);
  Eigen::VectorXd r = Eigen::VectorXd::Constant(1, 0.5e-3);
  GrainsRef ref() { return GrainsRef{x, v, r, f}; }
};

TEST(FacetedMembrane, FaceContactIsHertzAndReactionKeepsForceAndMoment) {
  FacetedMembrane m(sand_params(), kSand, contact_params());
  // Facet 2*20*6 (a loaded facet); grain on its inner normal through the centroid.
  const Eigen::Index f = 2 * 20 * 6;
  const auto& fa = m.mesh().facets;
  const Eigen::Vector3d a = m.node_position().col(fa(0, f)), b = m.node_position().col(fa(1, f)),
                        c = m.node_position().col(fa(2, f));
  const Eigen::Vector3d n_out = (b - a).cross(c - a).normalized();
  const Eigen::Vector3d centroid = (a + b + c) / 3;
  OneGrain g;
  const double overlap = 0.04e-3;
  g.x.col(0) = centroid - (g.r[0] - overlap) * n_out;
  m.compute_forces(g.ref(), PlatensRef{0, 0.076, 0, 0});
  tx::Frame frame;
  m.record(frame);
  const tx::ForceSet& g2 = *frame.group(tx::ForceGroup::membrane_grain);
  ASSERT_EQ(g2.size(), 1u);
  const double es = 1 / (0.91 / 1.4e6 + 0.96 / 70e9);
  const double want = 4.0 / 3.0 * es * std::sqrt(0.5e-3) * std::pow(overlap, 1.5);
  EXPECT_NEAR(g2.force.col(0).norm(), want, 1e-9 * want);
  EXPECT_LT((g2.force.col(0).normalized() + n_out).norm(), 1e-12);  // pushes the grain inwards
  EXPECT_LT((g2.point.col(0) - centroid).norm(), 1e-12);
  EXPECT_EQ(g2.other[0], f);
  EXPECT_LT((g.f.col(0) - g2.force.col(0)).norm(), 1e-15);
  // Node reactions: -F in total, split 1/3 each at the centroid, same moment about the origin.
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), moment = Eigen::Vector3d::Zero();
  for (Eigen::Index k = 0; k < m.node_resultant().cols(); ++k) {
    sum += m.node_resultant().col(k);
    moment += m.node_position().col(k).cross(m.node_resultant().col(k));
  }
  EXPECT_LT((sum + g2.force.col(0)).norm(), 1e-12 * want);
  EXPECT_LT((moment + centroid.cross(g2.force.col(0))).norm(), 1e-12 * want * 0.02);
  EXPECT_NEAR(m.node_resultant().col(fa(0, f)).norm(), want / 3, 1e-9 * want);
}

TEST(FacetedMembrane, ContactTakesTheGrainMembraneMaterialNotTheSheetModulus) {
  // materials.grain_membrane (contact E, nu) may differ from the sheet's E_m: the Hertz
  // force follows the contact material (it was silently the sheet's before)
  FacetedMembrane m(sand_params(), kSand, contact_params(20e6, 0.25));
  const Eigen::Index f = 2 * 20 * 6;
  const auto& fa = m.mesh().facets;
  const Eigen::Vector3d a = m.node_position().col(fa(0, f)), b = m.node_position().col(fa(1, f)),
                        c = m.node_position().col(fa(2, f));
  const Eigen::Vector3d n_out = (b - a).cross(c - a).normalized();
  OneGrain g;
  const double overlap = 0.04e-3;
  g.x.col(0) = (a + b + c) / 3 - (g.r[0] - overlap) * n_out;
  m.compute_forces(g.ref(), PlatensRef{0, 0.076, 0, 0});
  const double es = 1 / ((1 - 0.25 * 0.25) / 20e6 + 0.96 / 70e9);
  const double want = 4.0 / 3.0 * es * std::sqrt(0.5e-3) * std::pow(overlap, 1.5);
  EXPECT_NEAR(g.f.col(0).norm(), want, 1e-9 * want);
}

TEST(FacetedMembrane, VertexAndEdgeContactsOnAnInwardFoldComeFromEachTouchedFacet) {
  for (int case_ = 0; case_ < 2; ++case_) {
    FacetedMembrane m(sand_params(), kSand, contact_params());
    tx::Matrix3X x = m.node_position();
    const auto na = m.mesh().node(7, 3), nb = m.mesh().node(7, 4);
    // Push one node (vertex case) or two neighbours (edge case) 2 mm towards the axis.
    x.col(na).head<2>() *= 0.017 / 0.019;
    if (case_ == 1) x.col(nb).head<2>() *= 0.017 / 0.019;
    m.set_state(x, m.node_velocity());
    const Eigen::Vector3d apex =
        case_ == 0 ? Eigen::Vector3d(x.col(na)) : Eigen::Vector3d(0.5 * (x.col(na) + x.col(nb)));
    const Eigen::Vector3d radial = Eigen::Vector3d(apex.x(), apex.y(), 0).normalized();
    OneGrain g;
    const double overlap = 0.03e-3;
    g.x.col(0) = apex - (g.r[0] - overlap) * radial;
    m.compute_forces(g.ref(), PlatensRef{0, 0.076, 0, 0});
    tx::Frame frame;
    m.record(frame);
    const tx::ForceSet& g2 = *frame.group(tx::ForceGroup::membrane_grain);
    // Each facet touching the apex makes its own vertex/edge contact there (6 facets share a
    // node, 2 an edge): the documented per-facet rule, which keeps the contact energy continuous.
    ASSERT_EQ(g2.size(), case_ == 0 ? 6u : 2u) << (case_ == 0 ? "vertex" : "edge");
    const double es = 1 / (0.91 / 1.4e6 + 0.96 / 70e9);
    const double want = 4.0 / 3.0 * es * std::sqrt(0.5e-3) * std::pow(overlap, 1.5);
    Eigen::Vector3d total = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < g2.size(); ++k) {
      const auto kk = static_cast<Eigen::Index>(k);
      EXPECT_NEAR(g2.force.col(kk).norm(), want, 1e-6 * want);
      EXPECT_LT((g2.force.col(kk).normalized() + radial).norm(), 1e-9);
      EXPECT_LT((g2.point.col(kk) - apex).norm(), 1e-12);
      total += g2.force.col(kk);
    }
    // The reaction goes to the apex node(s) only, shared by barycentric weights.
    tx::Matrix3X contact_part = m.node_resultant();
    NoGrains none;
    m.compute_forces(none.ref(), PlatensRef{0, 0.076, 0, 0});
    contact_part -= m.node_resultant();
    if (case_ == 0) {
      EXPECT_LT((contact_part.col(na) + total).norm(), 1e-9 * want);
    } else {
      EXPECT_LT((contact_part.col(na) + 0.5 * total).norm(), 1e-9 * want);
      EXPECT_LT((contact_part.col(nb) + 0.5 * total).norm(), 1e-9 * want);
    }
    EXPECT_LT(contact_part.norm() - contact_part.col(na).norm() - contact_part.col(nb).norm(), 1e-9 * want);
  }
}

// Energy budget of the membrane alone: a heavy grain driven along a prescribed path pushes a
// locally and viscously damped membrane out and lets it spring back. The work of
// the grain's driver must equal the change of CST + contact energy + kinetic
// energy + the dissipation. (Local damping booked against the start velocity of a kick left
// this budget 10-30 % open on light nodes; the contact energy and viscous work were missing.)
TEST(FacetedMembrane, EnergyBudgetClosesWithDampingAndADrivenGrain) {
  MembraneSceneParams par = sand_params();
  par.local_damping = 0.1;
  FacetedMembrane m(par, kSand, contact_params(1.4e6, 0.3, restitution_of_damping_ratio(0.3)));
  OneGrain g;
  g.r[0] = 2e-3;
  const double grain_mass = 2650 * 4.0 / 3.0 * std::numbers::pi * std::pow(g.r[0], 3);
  const double dt = m.critical_timestep(grain_mass, g.r[0]);
  const Eigen::Index f = 2 * 20 * 6;
  const auto& fa = m.mesh().facets;
  const Eigen::Vector3d a = m.node_position().col(fa(0, f)), b = m.node_position().col(fa(1, f)),
                        c = m.node_position().col(fa(2, f));
  const Eigen::Vector3d n_out = (b - a).cross(c - a).normalized();
  g.x.col(0) = (a + b + c) / 3 - (g.r[0] + 0.1e-3) * n_out;  // 0.1 mm inside, not touching
  const PlatensRef pl{0, 0.076, 0, 0};
  NoGrains none;
  m.compute_forces(g.ref(), pl);
  const double w_fluid0 = m.fluid_work(), e0 = m.elastic_energy(), k0 = m.kinetic_energy(), d0 = m.dissipated_energy();
  const int steps = 8000;
  const double speed = 1.2e-3 / (0.5 * steps * dt);  // out 1.1 mm beyond first touch, then back
  double w_grain = 0, peak_force = 0;
  for (int step = 0; step < steps; ++step) {
    g.v.col(0) = (step < steps / 2 ? speed : -speed) * n_out;
    const Eigen::Vector3d f_old = g.f.col(0);
    const Eigen::Vector3d dx = dt * g.v.col(0);
    m.advance_positions(dt, pl);
    g.x.col(0) += dx;
    g.f.setZero();
    m.compute_forces(g.ref(), pl);
    m.advance_velocities(dt);
    w_grain -= 0.5 * (f_old + g.f.col(0)).dot(dx);  // the driver holds the grain against the contact
    peak_force = std::max(peak_force, g.f.col(0).norm());
  }
  const double w = (m.fluid_work() - w_fluid0) + w_grain;  // no pressure: the grain's work
  const double de = m.elastic_energy() - e0, dk = m.kinetic_energy() - k0, dd = m.dissipated_energy() - d0;
  std::printf(
      "[energy] dt %.3g s, peak contact %.4g N: W %.6g J (grain %.6g), dE %.4g, dK %.3g, D %.6g; "
      "error %.3g of W\n",
      dt, peak_force, w, w_grain, de, dk, dd, std::abs(w - de - dk - dd) / std::abs(w));
  ASSERT_GT(peak_force, 1e-3);  // the grain did press the membrane
  EXPECT_GT(dd, 0.2 * w);       // and the damping took a good share: the test sees its booking
  EXPECT_LT(std::abs(w - de - dk - dd), 5e-3 * std::abs(w));
  (void)none;
}

TEST(FacetedMembrane, RecordFillsGroupsAndRestartRoundTrips) {
  FacetedMembrane m(sand_params(), kSand, contact_params());
  tx::Frame empty;
  m.record(empty);
  EXPECT_TRUE(empty.membrane.has_value());
  EXPECT_TRUE(empty.groups.empty());  // no forces computed yet: groups absent, not zero
  m.set_pressure(60e3);
  NoGrains none;
  const PlatensRef pl{0.001, 0.075, 0.01, 0};
  const double dt = m.critical_timestep(0, 0);
  for (int k = 0; k < 50; ++k) {
    m.advance_positions(dt, pl);
    m.compute_forces(none.ref(), pl);
    m.advance_velocities(dt);
  }
  tx::Frame frame;
  m.record(frame);
  tx::validate_frame(frame, "test");
  EXPECT_EQ(frame.group(tx::ForceGroup::oring)->size(), 4u * 20);
  EXPECT_EQ(frame.group(tx::ForceGroup::fluid_membrane)->size(), 480u);
  EXPECT_EQ(frame.group(tx::ForceGroup::membrane_internal)->size(), 3u * 560);
  EXPECT_FALSE(frame.has(tx::ForceGroup::platen_grain));
  // Each node's resultant = sum of its group (4), (5)/3, (6) forces (no grains here).
  tx::Matrix3X sum = tx::Matrix3X::Zero(3, m.node_position().cols());
  const auto& g4 = *frame.group(tx::ForceGroup::oring);
  for (std::size_t k = 0; k < g4.size(); ++k) sum.col(g4.body[k]) += g4.force.col(static_cast<Eigen::Index>(k));
  const auto& g5 = *frame.group(tx::ForceGroup::fluid_membrane);
  for (std::size_t k = 0; k < g5.size(); ++k)
    for (int a = 0; a < 3; ++a)
      sum.col(m.mesh().facets(a, g5.body[k])) += g5.force.col(static_cast<Eigen::Index>(k)) / 3;
  const auto& g6 = *frame.group(tx::ForceGroup::membrane_internal);
  for (std::size_t k = 0; k < g6.size(); ++k) sum.col(g6.body[k]) += g6.force.col(static_cast<Eigen::Index>(k));
  EXPECT_LT((sum - *frame.membrane_resultant).norm(), 1e-12 * 60e3 * 1e-4);
  // Platen force = - sum of the O-ring reactions of that platen (z).
  double oring_top = 0;
  for (std::size_t k = 0; k < g4.size(); ++k)
    if (g4.other[k] == 1) oring_top += g4.force(2, static_cast<Eigen::Index>(k));
  EXPECT_NEAR(m.platen_force_z(1), -oring_top, 1e-15);

  std::map<std::string, Eigen::MatrixXd> state;
  m.save_restart(state);
  FacetedMembrane r(sand_params(), kSand, contact_params());
  r.load_restart(state);
  EXPECT_EQ((r.node_position() - m.node_position()).norm(), 0);
  EXPECT_EQ(r.fluid_work(), m.fluid_work());
  // The restored membrane continues exactly as the original, its energy books included (the
  // damping share of the first kick needs the undamped force, the fluid work the last pressure
  // forces: both were lost on a resume before).
  for (int k = 0; k < 20; ++k)
    for (FacetedMembrane* x : {&m, &r}) {
      x->advance_positions(dt, pl);
      x->compute_forces(none.ref(), pl);
      x->advance_velocities(dt);
    }
  EXPECT_EQ((r.node_position() - m.node_position()).norm(), 0);
  EXPECT_EQ(r.dissipated_energy(), m.dissipated_energy());
  EXPECT_EQ(r.fluid_work(), m.fluid_work());
  state["faceted_velocity"].resize(3, 5);
  try {
    r.load_restart(state);
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), testing::HasSubstr("faceted_velocity: expected 3 x 300"));
  }
}

}  // namespace
