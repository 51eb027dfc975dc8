#pragma once
/// \file A rigid body (a clump) with the full inertia tensor: centre-of-mass translation by
/// velocity Verlet and rotation by NO_SQUISH (Miller, Eleftheriou, Pattnaik, Ndirango, Newns &
/// Martyna, J. Chem. Phys. 116, 8649 (2002)): the orientation is a unit quaternion, the
/// angular momentum is kept in the principal body frame, and the torque-free rotation of a
/// drift is split symmetrically into exact free rotations about the principal axes,
///   R3(dt/2) R2(dt/2) R1(dt) R2(dt/2) R3(dt/2),
/// each of which rotates the orientation by phi_k = L_k dt_k / I_k about body axis k and the
/// body-frame angular momentum by -phi_k (the world angular momentum is untouched). The scheme
/// is symplectic and time-reversible: |L| (world) is conserved to round-off and the energy
/// error stays bounded, O((omega dt)^2) (measured in tests/sim/clump_rotation_test.cpp).
///
/// Step, as DemSystem does for spheres (sim/dem_system.hpp):
///   half_kick(b, F, tau, dt); drift(b, dt); [forces at the new positions]; half_kick(b, F, tau, dt)
/// The half kick takes the world force and torque; with Cundall local damping alpha it damps
/// each component of the force (world axes) and of the torque (principal body axes, where the
/// angular velocity components are L_k / I_k): F_k (1 - alpha sgn(F_k v_k)).
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sim/clump/clump_template.hpp"
#include "sim/contact/geometry.hpp"

namespace tx::sim::clump {

struct RigidBody {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();               ///< m, centre of mass (world)
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();               ///< m/s (world)
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  ///< body -> world, unit
  Eigen::Vector3d angular_momentum = Eigen::Vector3d::Zero();       ///< N m s, in the body frame
  double mass = 0;                                                  ///< kg
  Eigen::Vector3d inertia = Eigen::Vector3d::Ones();                ///< kg m2, principal moments (> 0)

  /// A body of a template at a density (kg/m3), at rest, orientation q.
  static RigidBody of_template(const ClumpTemplate& t, double density, const Eigen::Vector3d& position,
                               const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity());

  Eigen::Vector3d angular_velocity_body() const { return angular_momentum.cwiseQuotient(inertia); }
  Eigen::Vector3d angular_velocity_world() const { return orientation * angular_velocity_body(); }
  Eigen::Vector3d angular_momentum_world() const { return orientation * angular_momentum; }
  /// Sets the angular momentum from a world angular velocity (rad/s).
  void set_angular_velocity_world(const Eigen::Vector3d& w);
  double translational_energy() const { return 0.5 * mass * velocity.squaredNorm(); }
  double rotational_energy() const { return 0.5 * angular_momentum.cwiseAbs2().cwiseQuotient(inertia).sum(); }
  double kinetic_energy() const { return translational_energy() + rotational_energy(); }
};

/// Half kick: v += dt/2 F/m, L_body += dt/2 R^T tau (world force N, torque N m), with Cundall
/// damping alpha in [0,1). Returns the energy the damping took (J; 0 without damping), its
/// force against the mean velocity of the kick, as DemSystem books it.
double half_kick(RigidBody& b, const Eigen::Vector3d& force, const Eigen::Vector3d& torque, double dt,
                 double alpha = 0);
/// Drift: x += v dt and the NO_SQUISH free rotation over dt; renormalises the quaternion.
void drift(RigidBody& b, double dt);
/// Exact free rotation about principal axis k (0, 1, 2) over time t (one NO_SQUISH factor).
void free_rotation(RigidBody& b, int k, double t);

/// What the critical timestep of clumps sees (sim/driver.hpp critical_timestep): the smallest
/// member radius of the scaled templates and, as the mass, the smallest effective mass a
/// contact normal n at a member's surface point c + r n sees, (1/m + (c x n) . J^-1 (c x n))^-1,
/// bounded below by m_eff = 1 / (1/m + |c|^2 / I_min) (c: member centre in the body frame;
/// equal to m for a sphere at the centre of mass). With `body_mass_only` the body's mass is used
/// as is (the "smallest member sphere and the body's mass"); m_eff is the safer choice
/// for elongated clumps, whose end members are driven by a fraction of the body's mass.
contact::SmallestGrain clump_smallest_grain(const std::vector<ClumpTemplate>& scaled_templates, double density,
                                            bool body_mass_only = false);

}  // namespace tx::sim::clump
