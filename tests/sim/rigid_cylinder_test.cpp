// The rigid servo cylinder: Hertz force against a concave wall, servo to the confining pressure.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/rigid_cylinder.hpp"

namespace {
using namespace tx::sim;

// grains (70 GPa, 0.2) against a steel wall (210 GPa, 0.3); friction and damping are ignored by the wall
contact::ContactLaw steel() { return contact::HertzMindlin::make(70e9, 0.2, 210e9, 0.3, 0.4, 0.5); }

TEST(RigidServoCylinder, WallForceIsHertzWithConcaveRadius) {
  RigidCylinderParams p;
  p.radius = 5e-3;
  p.max_velocity = 0;
  RigidServoCylinder wall(p, steel());
  const double r = 1e-3, overlap = 2e-6;
  tx::Matrix3X x(3, 1), v = tx::Matrix3X::Zero(3, 1), f = tx::Matrix3X::Zero(3, 1);
  x.col(0) = Eigen::Vector3d(0, 5e-3 - r + overlap, 1e-3);  // touching the wall along +y
  Eigen::VectorXd rad(1);
  rad << r;
  wall.compute_forces(GrainsRef{x, v, rad, f}, PlatensRef{0, 0.01, 0, 0});
  const double estar = effective_youngs(70e9, 0.2, 210e9, 0.3);
  const double rstar = r * 5e-3 / (5e-3 - r);
  const double expected = 4.0 / 3.0 * estar * std::sqrt(rstar) * std::pow(overlap, 1.5);
  EXPECT_NEAR(f(1, 0), -expected, expected * 1e-9);  // pushed inwards
  EXPECT_NEAR(f(0, 0), 0.0, 1e-12 * expected);
  EXPECT_NEAR(wall.radial_force(), expected, expected * 1e-9);
  tx::Frame fr;
  wall.record(fr);
  ASSERT_TRUE(fr.has(tx::ForceGroup::membrane_grain));
  EXPECT_FALSE(fr.has(tx::ForceGroup::oring));  // a wall has no membrane groups
  EXPECT_NEAR(fr.group(tx::ForceGroup::membrane_grain)->point(1, 0), 5e-3 + overlap / 2, 1e-12);  // mid-overlap
}

TEST(RigidServoCylinder, ServoHoldsThePressure) {
  RigidCylinderParams p;
  p.radius = 5.02e-3;
  p.max_velocity = 0.05;
  RigidServoCylinder wall(p, steel());
  const double pressure = 60e3, h = 0.01;
  wall.set_pressure(pressure);
  // a ring of 12 fixed grains of radius 1 mm at 4 mm from the axis
  const int n = 12;
  tx::Matrix3X x(3, n), v = tx::Matrix3X::Zero(3, n), f(3, n);
  Eigen::VectorXd rad = Eigen::VectorXd::Constant(n, 1e-3);
  for (int i = 0; i < n; ++i)
    x.col(i) = Eigen::Vector3d(4e-3 * std::cos(2 * M_PI * i / n), 4e-3 * std::sin(2 * M_PI * i / n), 5e-3);
  const PlatensRef pl{0, h, 0, 0};
  for (int s = 0; s < 20000; ++s) {
    wall.advance_positions(1e-7, pl);
    f.setZero();
    wall.compute_forces(GrainsRef{x, v, rad, f}, pl);
  }
  const double target = pressure * 2 * M_PI * wall.mean_radius() * h;
  EXPECT_NEAR(wall.radial_force(), target, 1e-6 * target);
  EXPECT_LT(wall.mean_radius(), 5e-3);  // it closed the gap and now overlaps the grains
  // the work done by the wall equals the stored elastic energy of the quasi-static squeeze
  EXPECT_NEAR(wall.fluid_work(), wall.elastic_energy(), 0.02 * wall.elastic_energy());
}

}  // namespace
