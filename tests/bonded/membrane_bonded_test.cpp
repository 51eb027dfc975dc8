// Bonded-sphere membrane as a LateralBoundary, driven by a small explicit loop of its own: the
// factory, the exact pressure identity on deformed lattices, the closed-end inflation test
// against the thin-shell solution (same set-up as tests/faceted), grain contacts, the
// recording identity behind Eq. 5, escapes through a coarse lattice, energy and restart.
#include "sim/bonded/membrane_bonded.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "core/error.hpp"

namespace {

using tx::Frame;
using tx::ForceGroup;
using tx::Matrix3X;
using tx::sim::GrainsRef;
using tx::sim::MembraneGeometry;
using tx::sim::MembraneSceneParams;
using tx::sim::PlatensRef;
using tx::sim::bonded::BondedMembrane;
using tx::sim::bonded::GrainEscaped;
using ::testing::HasSubstr;

MembraneSceneParams sand_params() {
  MembraneSceneParams p;
  p.model = "bonded";
  p.rings = 0;  // from the sphere radius
  p.sphere_radius = 0.8e-3;
  return p;
}
const MembraneGeometry kSand{0.019, 0.0, 0.076};

/// Grains (70 GPa, 0.2) against the membrane material, undamped.
tx::sim::contact::ContactLaw contact_params() {
  return tx::sim::contact::HertzMindlin::make(70e9, 0.2, 1.4e6, 0.3, 0, 1);
}

std::unique_ptr<BondedMembrane> make(const MembraneSceneParams& p, const MembraneGeometry& g) {
  std::unique_ptr<tx::sim::LateralBoundary> b = tx::sim::make_bonded_membrane(p, g, contact_params());
  return std::unique_ptr<BondedMembrane>(dynamic_cast<BondedMembrane*>(b.release()));
}

struct Grains {
  Matrix3X x, v, f;
  Eigen::VectorXd r;
  explicit Grains(Eigen::Index n = 0)
      : x(Matrix3X::Zero(3, n)), v(Matrix3X::Zero(3, n)), f(Matrix3X::Zero(3, n)), r(Eigen::VectorXd::Zero(n)) {}
  GrainsRef ref() { return GrainsRef{x, v, r, f}; }
};

// Love-Weber sum sum f (x) point of a force set (N m).
Eigen::Matrix3d moment_sum(const tx::ForceSet& s) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (Eigen::Index k = 0; k < s.force.cols(); ++k) m += s.force.col(k) * s.point.col(k).transpose();
  return m;
}

TEST(BondedMembrane, FactoryBuildsTheSandLatticeAndRejectsBadInput) {
  auto m = make(sand_params(), kSand);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->name(), "bonded_membrane");
  EXPECT_EQ(m->lattice().size(), 77u * 55u);
  // Masses: rho t A over the triangulated surface.
  double mass = 0;
  for (Eigen::Index i = 0; i < m->position().cols(); ++i) mass += m->node_mass(i);
  EXPECT_NEAR(mass / (1100 * 0.3e-3 * m->lattice().tributary_area.sum()), 1, 1e-12);
  // Mean radius: inner side of the spheres = the sample radius (up to the chord sag).
  EXPECT_NEAR(m->mean_radius(), 0.019, 1e-12);
  MembraneSceneParams p = sand_params();
  p.arrangement = "triangular";
  try {
    make(p, kSand);
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("[membrane]: membrane.arrangement = 'triangular': expected 'hexagonal' or 'square'"));
  }
  p = sand_params();
  p.local_damping = 1.5;
  EXPECT_THROW(make(p, kSand), tx::InputError);
  p = sand_params();
  p.poisson_ratio = 0.49;
  EXPECT_THROW(make(p, kSand), tx::InputError);
}

// Deforms the free spheres (bulge + noise), moves the platens, and checks the identity.
void check_pressure_identity(MembraneSceneParams p, double bottom, double top) {
  auto m = make(p, kSand);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  Matrix3X x = m->position();
  const double h0 = 0.076;
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    const int ring = m->lattice().ring[static_cast<std::size_t>(i)];
    if (ring >= 0) {
      x(2, i) = ring == 0 ? bottom : top;
      continue;
    }
    const double s = x(2, i) / h0;
    const double bulge = 1 + 0.08 * std::sin(std::numbers::pi * s) + 0.02 * std::sin(3 * std::atan2(x(1, i), x(0, i)));
    x(0, i) *= bulge;
    x(1, i) *= bulge;
    x(2, i) = bottom + s * (top - bottom);
    for (int c = 0; c < 3; ++c) x(c, i) += 0.3e-3 * u(rng);
  }
  m->set_state(x, Matrix3X::Zero(3, x.cols()));
  const double pressure = 60e3;
  m->set_pressure(pressure);
  Grains none;
  const PlatensRef pl{bottom, top, 0, 0};
  m->compute_forces(none.ref(), pl);
  Frame f;
  m->record(f);
  ASSERT_TRUE(f.has(ForceGroup::fluid_membrane));
  const tx::ForceSet& g5 = *f.group(ForceGroup::fluid_membrane);
  ASSERT_EQ(g5.size(), m->lattice().size());
  // Volume from the recorded facets alone (divergence theorem), closed by the end-ring planes.
  const tx::MembraneState& ms = *f.membrane;
  double v6 = 0;
  for (Eigen::Index t = 0; t < ms.facets.cols(); ++t)
    v6 += ms.node_position.col(ms.facets(0, t))
              .dot(ms.node_position.col(ms.facets(1, t)).cross(ms.node_position.col(ms.facets(2, t))));
  const double ab = m->end_area(0), at = m->end_area(1);
  const double vol = v6 / 6 + (top * at - bottom * ab) / 3;
  EXPECT_NEAR(vol / m->enclosed_volume(), 1, 1e-13);
  // Applied stress, compression positive: -(1/V) sum f (x) x.
  const Eigen::Matrix3d sig = -moment_sum(g5) / vol;
  EXPECT_NEAR(sig(0, 0) / pressure, 1, 1e-12);
  EXPECT_NEAR(sig(1, 1) / pressure, 1, 1e-12);
  for (int r = 0; r < 2; ++r)
    for (int c = 0; c < 3; ++c) {
      if (r != c) {
        EXPECT_LT(std::abs(sig(r, c)) / pressure, 1e-12);
      }
    }
  const double szz = pressure * (1 - (top * at - bottom * ab) / vol);
  EXPECT_NEAR(sig(2, 2) / pressure, szz / pressure, 1e-12);
  std::printf(
      "[pressure identity] sigma_xx/p - 1 = %.2e, sigma_yy/p - 1 = %.2e, sigma_zz/p = %.6f (closed form %.6f)\n",
      sig(0, 0) / pressure - 1, sig(1, 1) / pressure - 1, sig(2, 2) / pressure, szz / pressure);
}

TEST(BondedMembrane, AppliedRadialStressEqualsPressureOnDeformedLattices) {
  check_pressure_identity(sand_params(), 0.0, 0.076);
  check_pressure_identity(sand_params(), 0.004, 0.061);  // platens moved (20 % axial strain)
  MembraneSceneParams sq = sand_params();
  sq.arrangement = "square";
  check_pressure_identity(sq, 0.002, 0.07);
}

struct InflationResult {
  double mid_radius = 0, axial_stretch = 0, dt = 0;
  int steps = 0;
};

// Closed-end cylinder under internal pressure p (as tests/faceted): bottom platen fixed, top
// platen free, pushed up by p A_end and held by the membrane; Cundall damping until static.
InflationResult inflate(double p, double r_centres, double height) {
  MembraneSceneParams par = sand_params();
  par.local_damping = 0.7;
  // Sample radius chosen so that the sphere centres (the pressure surface) lie on r_centres.
  auto m = make(par, MembraneGeometry{r_centres - par.sphere_radius, 0, height});
  m->set_pressure(-p);
  InflationResult out;
  out.dt = m->critical_timestep(0, 0);
  const double dt = out.dt;
  double mass = 0;
  for (Eigen::Index i = 0; i < m->position().cols(); ++i) mass += m->node_mass(i);
  const double platen_mass = 0.1 * mass, a_end = m->end_area(1);
  double z = height, vz = 0, fz = 0;
  Grains none;
  const int rings = m->lattice().rings, n = m->lattice().per_ring;
  auto mid_radius = [&] {
    // mean over the two rings closest to mid-height (odd and even)
    double s = 0;
    for (int j = rings / 2 - 1; j <= rings / 2; ++j)
      for (int i = 0; i < n; ++i) s += m->position().col(j * n + i).head<2>().norm();
    return s / (2 * n);
  };
  double last = 0;
  for (int step = 1; step <= 60000; ++step) {
    vz += 0.5 * dt * fz / platen_mass;
    z += dt * vz;
    const PlatensRef pl{0, z, 0, vz};
    m->advance_positions(dt, pl);
    m->compute_forces(none.ref(), pl);
    fz = p * a_end + m->platen_force_z(1);
    fz *= 1 - 0.7 * ((fz * vz > 0) - (fz * vz < 0));
    vz += 0.5 * dt * fz / platen_mass;
    m->advance_velocities(dt);
    if (step % 500 == 0) {
      const double now = mid_radius();
      out.steps = step;
      if (std::abs(now - last) < 1e-8 * r_centres && std::abs(vz) * 500 * dt < 1e-8 * height) break;
      last = now;
    }
  }
  out.mid_radius = mid_radius();
  out.axial_stretch = z / height;
  return out;
}

TEST(BondedMembrane, InflationSmallStrainMatchesClosedEndThinShell) {
  // Same shell and pressure as the faceted test: R = 19 mm (here the centre surface), H = 4 R,
  // p = 1e-3 E t / R; closed ends: u_r = p R^2 / (E t) (1 - nu/2), eps_z = p R / (E t) (1/2 - nu).
  const double e = 1.4e6, t = 0.3e-3, nu = 0.3, r0 = 0.019;
  const double p = 1e-3 * e * t / r0;
  const InflationResult res = inflate(p, r0, 4 * r0);
  // Chord polygon of the rings: the unloaded mid-ring radius is the centre radius.
  const double u = res.mid_radius - r0;
  const double u_shell = p * r0 * r0 / (e * t) * (1 - nu / 2);
  const double ez_shell = p * r0 / (e * t) * (0.5 - nu);
  std::printf(
      "[inflation small, bonded] p = %.4g Pa, u_r = %.6g m, thin shell %.6g m, ratio %.5f, eps_z = %.4g "
      "(shell %.4g), dt = %.3g s, %d steps\n",
      p, u, u_shell, u / u_shell, res.axial_stretch - 1, ez_shell, res.dt, res.steps);
  EXPECT_NEAR(u / u_shell, 1, 0.05);
  EXPECT_NEAR((res.axial_stretch - 1) / ez_shell, 1, 0.25);
}

TEST(BondedMembrane, GrainContactIsHertzWithTheMembraneModulusAndRecordedAsGroup2) {
  auto m = make(sand_params(), kSand);
  const int n = m->lattice().per_ring;
  const Eigen::Index s = 20 * n + 5;  // a free sphere
  const Eigen::Vector3d xs = m->position().col(s);
  const Eigen::Vector3d er(xs.x(), xs.y(), 0);
  const double rg = 0.85e-3, rs = 0.8e-3, overlap = 0.05e-3;
  Grains g(2);
  g.r << rg, rg;
  g.x.col(0) = xs - (rs + rg - overlap) * er.normalized();
  g.x.col(1) = Eigen::Vector3d(0, 0, 0.03);  // far inside, no contact
  m->compute_forces(g.ref(), PlatensRef{0, 0.076, 0, 0});
  const double estar = 1 / ((1 - 0.09) / 1.4e6 + (1 - 0.04) / 70e9);
  const double rstar = rg * rs / (rg + rs);
  const double hertz = 4.0 / 3.0 * estar * std::sqrt(rstar) * std::pow(overlap, 1.5);
  EXPECT_NEAR(g.f.col(0).norm() / hertz, 1, 1e-12);
  EXPECT_LT(g.f.col(0).dot(er), 0);  // pushed inwards
  EXPECT_EQ(g.f.col(1).norm(), 0);
  EXPECT_NEAR((m->resultant().col(s) + g.f.col(0)).norm(), 0, 1e-12 * hertz);  // lattice at rest: only the reaction
  Frame f;
  m->record(f);
  const tx::ForceSet& g2 = *f.group(ForceGroup::membrane_grain);
  ASSERT_EQ(g2.size(), 1u);
  EXPECT_EQ(g2.body[0], 0);
  EXPECT_EQ(g2.other[0], s);
  EXPECT_NEAR((g2.force.col(0) - g.f.col(0)).norm(), 0, 1e-15);
  // Contact point on the line of centres, rg - overlap/2 from the grain centre.
  EXPECT_NEAR((g2.point.col(0) - g.x.col(0)).norm(), rg - overlap / 2, 1e-15);
  EXPECT_TRUE(m->escape_events().empty());
}

TEST(BondedMembrane, RecordedGroupsCloseTheMembraneEquilibriumIdentity) {
  // For every sphere: groups (4) + (5) + reactions of (2) + internal (6) = resultant, so
  // sum ext (x) x - sum res (x) x = sum_(6) f (x) branch exactly (the membrane part of Eq. 5).
  auto m = make(sand_params(), kSand);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  Matrix3X x = m->position();
  for (Eigen::Index i = 0; i < x.cols(); ++i) {
    if (m->lattice().ring[static_cast<std::size_t>(i)] >= 0) continue;
    // Axial squeeze to 55 %: spheres two rings apart (not bonded) now touch.
    x(2, i) = 0.038 + 0.55 * (x(2, i) - 0.038);
    for (int c = 0; c < 3; ++c) x(c, i) += 0.05e-3 * u(rng);
  }
  m->set_state(x, Matrix3X::Zero(3, x.cols()));
  m->set_pressure(60e3);
  Grains g(300);
  for (Eigen::Index k = 0; k < 300; ++k) {
    const double th = 2 * std::numbers::pi * (k + 0.5) / 300;
    g.r(k) = 0.85e-3;
    g.x.col(k) = Eigen::Vector3d((0.019 - 0.8e-3 + 0.05e-3 * (k % 3)) * std::cos(th), (0.019 - 0.8e-3) * std::sin(th),
                                 0.005 + 0.066 * k / 300.0);
  }
  m->compute_forces(g.ref(), PlatensRef{0, 0.076, 0, 0});
  Frame f;
  m->record(f);
  ASSERT_GT(m->grain_contact_count(), 10u);
  const tx::ForceSet& g6 = *f.group(ForceGroup::membrane_internal);
  ASSERT_GT(g6.size(), m->lattice().bonds.cols());  // bonds + non-bonded sphere contacts
  Eigen::Matrix3d internal = Eigen::Matrix3d::Zero();
  for (Eigen::Index k = 0; k < g6.force.cols(); ++k) internal += g6.force.col(k) * g6.branch.col(k).transpose();
  Eigen::Matrix3d ext = moment_sum(*f.group(ForceGroup::oring)) + moment_sum(*f.group(ForceGroup::fluid_membrane));
  const tx::ForceSet& g2 = *f.group(ForceGroup::membrane_grain);
  for (Eigen::Index k = 0; k < g2.force.cols(); ++k)
    ext -= g2.force.col(k) * f.membrane->node_position.col(g2.other[static_cast<std::size_t>(k)]).transpose();
  Eigen::Matrix3d res = Eigen::Matrix3d::Zero();
  for (Eigen::Index i = 0; i < x.cols(); ++i)
    res += f.membrane_resultant->col(i) * f.membrane->node_position.col(i).transpose();
  const double scale = internal.norm();
  EXPECT_LT((ext - res - internal).norm(), 1e-10 * scale);
  // Branch vectors are x_j - x_i; O-ring entries name their platen.
  EXPECT_NEAR((g6.branch.col(0) - (x.col(g6.other[0]) - x.col(g6.body[0]))).norm(), 0, 1e-18);
  const tx::ForceSet& g4 = *f.group(ForceGroup::oring);
  EXPECT_EQ(g4.size(), 2u * 77u);
  double fz_bottom = 0;
  for (std::size_t k = 0; k < g4.size(); ++k)
    if (g4.other[k] == 0) fz_bottom -= g4.force(2, static_cast<Eigen::Index>(k));
  EXPECT_NEAR(fz_bottom, m->platen_force_z(0), 1e-12);
}

// A grain pushed radially outwards (prescribed motion) through the middle of a lattice hole.
struct PushResult {
  std::vector<tx::sim::bonded::EscapeEvent> events;
  std::map<std::string, double> diag;
  Eigen::Vector3d hole{0, 0, 0};
};
PushResult push_through(MembraneSceneParams p, double grain_radius, double travel) {
  auto m = make(p, kSand);
  const auto& l = m->lattice();
  // Centroid of a free triangle near mid-height.
  const Eigen::Index t = l.triangles.cols() / 2 + 1;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int a = 0; a < 3; ++a) c += l.position.col(l.triangles(a, t)) / 3;
  Grains g(2);
  g.r << 0.5e-3, grain_radius;
  g.x.col(0) = Eigen::Vector3d(0, 0, 0.03);  // a bystander at the centre
  const Eigen::Vector3d dir = Eigen::Vector3d(c.x(), c.y(), 0).normalized();
  g.x.col(1) = Eigen::Vector3d(0, 0, c.z()) + (0.019 - 2e-3) * dir;
  const double speed = 1.0, dt = std::min(m->critical_timestep(1e-6, grain_radius), 2e-6);
  g.v.col(1) = speed * dir;
  const int steps = static_cast<int>(travel / (speed * dt));
  PushResult out;
  out.hole = c;
  for (int step = 0; step < steps; ++step) {
    const PlatensRef pl{0, 0.076, 0, 0};
    m->advance_positions(dt, pl);
    g.x.col(1) += dt * g.v.col(1);
    g.f.setZero();
    m->compute_forces(g.ref(), pl);
    m->advance_velocities(dt);
  }
  out.events = m->escape_events();
  m->diagnostics(out.diag);
  return out;
}

TEST(BondedMembrane, CoarseLatticeReportsTheEscapingGrain) {
  // Spheres of 3 mm: the hole between three passes grains up to ~0.155 x 6 mm = 0.93 mm across.
  MembraneSceneParams coarse = sand_params();
  coarse.sphere_radius = 3e-3;
  const PushResult res = push_through(coarse, 0.3e-3, 5e-3);  // from 2 mm inside to 3 mm beyond the inner side
  ASSERT_EQ(res.events.size(), 1u);
  const auto& e = res.events[0];
  EXPECT_EQ(e.grain, 1);
  // Reported where it crossed the centre surface (R + r = 22 mm), within one rebuild's travel.
  EXPECT_NEAR(e.position.head<2>().norm(), 0.022, 0.5e-3);
  EXPECT_NEAR(e.position.z(), res.hole.z(), 1e-12);
  EXPECT_GT(e.step, 0);
  EXPECT_THAT(e.describe(), HasSubstr("grain 1 escaped the bonded membrane at ("));
  EXPECT_EQ(res.diag.at("escaped_grains"), 1);
  EXPECT_EQ(res.diag.at("escape.0.grain"), 1);
  EXPECT_EQ(res.diag.at("escape.0.step"), static_cast<double>(e.step));
  // The gap diagnostics flag the coarse lattice: holes larger than the smallest grain (0.6 mm).
  EXPECT_GT(res.diag.at("gap_max"), 0.155 * 6e-3 * 0.99);
  EXPECT_GT(res.diag.at("gap_max_over_min_grain"), 1);
  EXPECT_GT(res.diag.at("gaps_over_min_grain"), 100);
  // With stop_on_escape the run stops at the escape with a message naming grain and place.
  coarse.stop_on_escape = true;
  try {
    push_through(coarse, 0.3e-3, 5e-3);
    FAIL();
  } catch (const GrainEscaped& ex) {
    EXPECT_EQ(ex.event().grain, 1);
    EXPECT_EQ(ex.grain(), 1);
    EXPECT_THAT(ex.what(), HasSubstr("grain 1 escaped the bonded membrane"));
  }
}

TEST(BondedMembrane, FineLatticeHoldsTheSameGrain) {
  // The paper's sand lattice (0.8 mm spheres): the hole passes 0.25 mm, the 0.6 mm grain does
  // not get through in the same push: pushed until its centre reaches the undeformed centre
  // surface, it carries the spheres along (the membrane stretches) and stays inside.
  const PushResult res = push_through(sand_params(), 0.3e-3, 2.8e-3);
  EXPECT_TRUE(res.events.empty());
  EXPECT_EQ(res.diag.at("escaped_grains"), 0);
  EXPECT_LT(res.diag.at("gap_max_over_min_grain"), 1);
  EXPECT_GT(res.diag.at("bond_stretch_max"), 0);
}

TEST(BondedMembrane, SettlesUnderPressureOnFixedGrainsWithoutEscapes) {
  // A short sand-like sample (R = 19 mm, H = 19 mm): a fixed layer of touching grains
  // (r_g = 0.85 mm) inside; p ramped to 60 kPa and held; the lattice must come to rest on the
  // grains (no buckling blow-up, no escape), pressed in by the Hertz overlap.
  MembraneSceneParams par = sand_params();
  par.local_damping = 0.3;
  const MembraneGeometry geo{0.019, 0.0, 0.019};
  auto m = make(par, geo);
  const double rg = 0.85e-3, rc = 0.019 - rg, pi = std::numbers::pi;
  const int per = static_cast<int>(std::floor(pi / std::asin(rg / rc)));
  const double dz = 2 * rg * std::sqrt(3.0) / 2;
  const int rings = static_cast<int>(std::floor((0.019 - 2 * rg) / dz)) + 1;
  Grains g(static_cast<Eigen::Index>(per) * rings);
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < per; ++i) {
      const double th = 2 * pi * (i + 0.5 * (j % 2)) / per;
      g.x.col(j * per + i) = Eigen::Vector3d(rc * std::cos(th), rc * std::sin(th), rg + j * dz);
    }
  g.r.setConstant(rg);
  const double p = 60e3, dt = m->critical_timestep(1e-5, rg);
  const PlatensRef pl{0, 0.019, 0, 0};
  const int ramp = 2000, total = 6000;
  for (int step = 0; step < total; ++step) {
    m->set_pressure(p * std::min(1.0, static_cast<double>(step) / ramp));
    m->advance_positions(dt, pl);
    g.f.setZero();
    m->compute_forces(g.ref(), pl);
    m->advance_velocities(dt);
  }
  // Static: the largest unbalanced force is a small fraction of one sphere's pressure load.
  const double load = p * m->lattice().tributary_area.maxCoeff();
  double res = 0;
  for (Eigen::Index i = 0; i < m->resultant().cols(); ++i) res = std::max(res, m->resultant().col(i).norm());
  std::map<std::string, double> d;
  m->diagnostics(d);
  std::printf(
      "[settle] %zu grain contacts, max |res| / (p A_i) = %.2e, stretch min/mean/max %.4f/%.4f/%.4f, "
      "gap_max %.3g m, mean radius %.5f m\n",
      m->grain_contact_count(), res / load, d["bond_stretch_min"], d["bond_stretch_mean"], d["bond_stretch_max"],
      d["gap_max"], m->mean_radius());
  EXPECT_LT(res / load, 2e-2);
  EXPECT_GT(m->grain_contact_count(), static_cast<std::size_t>(per * (rings - 2)));
  EXPECT_EQ(d.at("escaped_grains"), 0);
  EXPECT_LT(d.at("gaps_over_min_grain"), 1);
  // Pressed in (inner side below the grains' outer radius R), by less than one sphere radius.
  EXPECT_LT(m->mean_radius(), 0.019);
  EXPECT_GT(m->mean_radius(), 0.019 - 0.8e-3);
  // The soft lattice (p R / (E t) = 2.7) sags into the pores between grains: bonds stretch,
  // but boundedly.
  EXPECT_LT(d.at("bond_stretch_max"), 0.5);
  EXPECT_GT(d.at("bond_stretch_min"), -0.3);
}

TEST(BondedMembrane, UndampedMotionConservesEnergyAtTheCriticalTimestep) {
  MembraneSceneParams p = sand_params();
  p.local_damping = 0;
  auto m = make(p, kSand);
  std::mt19937 rng(5);
  std::normal_distribution<double> nd(0, 1);
  Matrix3X v = Matrix3X::Zero(3, m->position().cols());
  for (Eigen::Index i = 0; i < v.cols(); ++i)
    if (m->lattice().ring[static_cast<std::size_t>(i)] < 0)
      v.col(i) = 0.01 * Eigen::Vector3d(nd(rng), nd(rng), nd(rng));
  m->set_state(m->position(), v);
  m->set_pressure(-200);  // internal: the lattice inflates and oscillates
  const double dt = m->critical_timestep(0, 0);
  Grains none;
  const PlatensRef pl{0, 0.076, 0, 0};
  m->compute_forces(none.ref(), pl);
  const double e0 = m->kinetic_energy() + m->elastic_energy() - m->fluid_work();
  double scale = 0, drift = 0;
  for (int step = 0; step < 1500; ++step) {
    m->advance_positions(dt, pl);
    m->compute_forces(none.ref(), pl);
    m->advance_velocities(dt);
    const double e = m->kinetic_energy() + m->elastic_energy() - m->fluid_work();
    scale = std::max(scale, m->kinetic_energy() + m->elastic_energy());
    drift = std::max(drift, std::abs(e - e0));
  }
  std::printf("[energy] dt = %.3g s, max |E - E0| / max(K + U) = %.2e, fluid work %.3g J\n", dt, drift / scale,
              m->fluid_work());
  EXPECT_GT(m->fluid_work(), 0);
  EXPECT_LT(drift / scale, 0.01);
  EXPECT_EQ(m->dissipated_energy(), 0);
}

TEST(BondedMembrane, RestartReproducesTheContinuedRun) {
  MembraneSceneParams p = sand_params();
  auto a = make(p, kSand);
  a->set_pressure(-300);
  Grains none;
  const PlatensRef pl{0, 0.076, 0, 0};
  const double dt = a->critical_timestep(0, 0);
  auto run = [&](BondedMembrane& m, int steps) {
    for (int s = 0; s < steps; ++s) {
      m.advance_positions(dt, pl);
      m.compute_forces(none.ref(), pl);
      m.advance_velocities(dt);
    }
  };
  run(*a, 200);
  std::map<std::string, Eigen::MatrixXd> saved;
  a->save_restart(saved);
  run(*a, 200);
  auto b = make(p, kSand);
  b->load_restart(saved);
  EXPECT_EQ(b->pressure(), -300);
  run(*b, 200);
  EXPECT_LT((a->position() - b->position()).norm(), 1e-15);
  EXPECT_NEAR(a->fluid_work(), b->fluid_work(), 1e-15);
  saved.erase("bonded_membrane.shear");
  try {
    b->load_restart(saved);
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("restart: bonded_membrane.shear: missing"));
  }
}

}  // namespace
