#pragma once
/// \file The seam between clump bodies and the sphere pair loop (issue 18 coupling, next step):
/// member spheres are ordinary grains of the DemSystem arrays whose positions and velocities
/// follow their body, and whose forces and torques are summed back onto it.
///   members of body b: x_m = X_b + R_b p_m, v_m = V_b + w_b x (x_m - X_b), w_m = w_b;
///   body loads: F_b = sum f_m, T_b = sum ((x_m - X_b) x f_m + t_m).
/// The reduction is exact in power: sum f_m . v_m + t_m . w_m = F_b . V_b + T_b . w_b.
#include <cstdint>
#include <vector>

#include "core/run.hpp"
#include "sim/clump/rigid_body.hpp"

namespace tx::sim::clump {

/// Member spheres of a set of bodies, structure of arrays (member k).
struct ClumpMembers {
  std::vector<std::int32_t> body;  ///< index of the member's body
  Matrix3X local;                  ///< m, centre in the body frame
  Eigen::VectorXd radius;          ///< m
  std::size_t size() const { return body.size(); }
};

/// The members of bodies made from templates (body i uses templates[body_template[i]]),
/// body after body in template order.
ClumpMembers members_of(const std::vector<ClumpTemplate>& templates, const std::vector<int>& body_template);

/// World positions, velocities and angular velocities of the members (columns resized).
void place_members(const std::vector<RigidBody>& bodies, const ClumpMembers& members, Matrix3X& position,
                   Matrix3X& velocity, Matrix3X& angular_velocity);

/// Sums member forces (N) and torques about the member centres (N m) into world forces and
/// torques about the bodies' centres of mass (3 x bodies, resized and zeroed).
void reduce_member_loads(const std::vector<RigidBody>& bodies, const ClumpMembers& members, const Matrix3X& position,
                         const Matrix3X& force, const Matrix3X& torque, Matrix3X& body_force, Matrix3X& body_torque);

}  // namespace tx::sim::clump
