// An angular clump pressed between two platens without gravity: the seam of clump_bodies.hpp
// (members follow the body, member-platen contacts through the scene's contact-law kernel, each
// with its own history, loads reduced to the body) driven by the NO_SQUISH integrator with
// Cundall damping, until the clump rests and carries the applied load.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "sim/clump/clump_bodies.hpp"
#include "sim/clump/clump_library.hpp"
#include "sim/contact/hertz_mindlin.hpp"
#include "sim/contact/registry.hpp"

namespace {
using namespace tx::sim;
using namespace tx::sim::clump;
using Eigen::Vector3d;

struct Press {
  contact::HertzMindlin law = contact::HertzMindlin::make(70e9, 0.2, 210e9, 0.3, 0.5, 0.5);
  std::vector<RigidBody> body;
  ClumpMembers members;
  double bottom_z = 0, top_z = 0, top_v = 0, top_mass = 0, load = 0, alpha = 0.7, dt = 0;
  std::vector<std::array<double, contact::kMaxHistory>> hist[2];  // per platen, per member
  std::array<int, 2> touching{0, 0};
  Vector3d plate_force[2];  // force of the clump on each platen
  tx::Matrix3X bf, bt;

  /// Member-platen forces (platen p: 0 bottom, normal +z; 1 top, normal -z), reduced to the body.
  void forces() {
    tx::Matrix3X x, v, w;
    place_members(body, members, x, v, w);
    tx::Matrix3X f = tx::Matrix3X::Zero(3, x.cols()), t = tx::Matrix3X::Zero(3, x.cols());
    double diss = 0;
    touching = {0, 0};
    for (int p = 0; p < 2; ++p) {
      plate_force[p].setZero();
      const Vector3d n(0, 0, p == 0 ? 1.0 : -1.0);
      const Vector3d plate_v(0, 0, p == 0 ? 0.0 : top_v);
      for (Eigen::Index k = 0; k < x.cols(); ++k) {
        const double r = members.radius[k];
        const double overlap = p == 0 ? r - (x(2, k) - bottom_z) : r - (top_z - x(2, k));
        double* h = hist[p][static_cast<std::size_t>(k)].data();
        if (overlap <= 0) {
          law.release(h, diss);
          continue;
        }
        ++touching[static_cast<std::size_t>(p)];
        const Vector3d arm = -r * n;  // member centre -> contact point
        const Vector3d vc = Vector3d(v.col(k)) + Vector3d(w.col(k)).cross(arm) - plate_v;
        contact::ContactGeometry g{{n[0], n[1], n[2]}, overlap, {vc[0], vc[1], vc[2]}};
        const contact::ContactForce c = contact::plane_force(law, g, r, body[0].mass, h, dt, diss);
        const Vector3d fc = c.normal * n + Vector3d(c.t[0], c.t[1], c.t[2]);
        f.col(k) += fc;
        t.col(k) += arm.cross(fc);
        plate_force[p] -= fc;
      }
    }
    reduce_member_loads(body, members, x, f, t, bf, bt);
  }
  double top_kick(double v) const {  // damped half kick of the top platen (applied load downwards)
    const double fz = plate_force[1][2] - load;
    const double fd = v * fz > 0 ? alpha * fz : (v * fz < 0 ? -alpha * fz : 0);
    return v + 0.5 * dt * (fz - fd) / top_mass;
  }
  void step() {
    half_kick(body[0], bf.col(0), bt.col(0), dt, alpha);
    top_v = top_kick(top_v);
    drift(body[0], dt);
    top_z += dt * top_v;
    forces();
    half_kick(body[0], bf.col(0), bt.col(0), dt, alpha);
    top_v = top_kick(top_v);
  }
};

/// sand_04 (flaky), d_eq = 2 mm, tilted, just clear of both platens, load 1 N on the top one.
Press pressed_clump(double friction) {
  const std::vector<LibraryEntry> lib =
      read_clump_library(std::string(TX_SOURCE_DIR) + "/sample_data/clumps/templates.toml");
  const ClumpTemplate t = lib[3].shape.scaled(2e-3);
  const double rho = 2650;
  Press s;
  s.law = contact::HertzMindlin::make(70e9, 0.2, 210e9, 0.3, friction, 0.5);
  s.body = {RigidBody::of_template(t, rho, Vector3d(0, 0, 0),
                                   Eigen::Quaterniond(Eigen::AngleAxisd(0.9, Vector3d(1, 0.3, 0.2).normalized())))};
  s.members = members_of({t}, {0});
  s.hist[0].assign(s.members.size(), {});
  s.hist[1].assign(s.members.size(), {});
  tx::Matrix3X x, v, w;
  place_members(s.body, s.members, x, v, w);
  double lo = INFINITY, hi = -INFINITY;
  for (Eigen::Index k = 0; k < x.cols(); ++k) {
    lo = std::min(lo, x(2, k) - s.members.radius[k]);
    hi = std::max(hi, x(2, k) + s.members.radius[k]);
  }
  s.bottom_z = lo - 1e-7;
  s.top_z = hi + 1e-7;
  s.top_mass = s.body[0].mass;
  s.load = 1.0;  // N
  const contact::SmallestGrain g = clump_smallest_grain({t}, rho);
  s.dt = 0.2 * rayleigh_time(g.radius, rho, 70e9, 0.2);
  s.forces();
  for (int i = 0; i < 150000; ++i) s.step();  // 5 ms
  return s;
}

void expect_balanced(const Press& s) {
  EXPECT_NEAR(-s.plate_force[0][2], s.load, 1e-4 * s.load);  // the load passes through the clump
  EXPECT_NEAR(s.plate_force[1][2], s.load, 1e-4 * s.load);
  EXPECT_LT(s.bf.col(0).norm(), 1e-4 * s.load);
  EXPECT_LT(s.bt.col(0).norm(), 1e-4 * s.load * 2e-3);
}

TEST(ClumpPlaten, FrictionlessFlakyClumpTopplesToLieFlat) {
  const Press s = pressed_clump(0.0);
  expect_balanced(s);  // (pinched by one member and frictionless, it may still spin about it)
  // the thinnest a clump can be is its largest member's diameter; this flaky one gets there
  double rmax = 0;
  for (Eigen::Index k = 0; k < s.members.radius.size(); ++k) rmax = std::max(rmax, s.members.radius[k]);
  EXPECT_NEAR(s.top_z - s.bottom_z, 2 * rmax, 5e-3 * rmax);  // less two overlaps of ~0.7 um under 1 N
  EXPECT_LT(s.top_z - s.bottom_z, 0.6 * 2.18e-3);            // it started at 2.18 mm
}

TEST(ClumpPlaten, FrictionalClumpComesToRestWithinTheFrictionCone) {
  const Press s = pressed_clump(0.5);
  expect_balanced(s);
  EXPECT_LT(s.body[0].velocity.norm(), 1e-6);
  EXPECT_LT(s.body[0].angular_velocity_world().norm(), 1e-3);
  EXPECT_GE(s.touching[0] + s.touching[1], 2);  // held by friction on two members, not aligned (tipping couple)
  // each platen's resultant lies within the friction cone: |F_t| <= mu F_n
  for (int p = 0; p < 2; ++p) EXPECT_LE(s.plate_force[p].head<2>().norm(), 0.5 * std::abs(s.plate_force[p][2]) + 1e-12);
}

}  // namespace
