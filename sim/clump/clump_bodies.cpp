#include "sim/clump/clump_bodies.hpp"

#include <string>

#include "core/error.hpp"

namespace tx::sim::clump {

ClumpMembers members_of(const std::vector<ClumpTemplate>& templates, const std::vector<int>& body_template) {
  std::size_t n = 0;
  for (const int t : body_template) {
    if (t < 0 || static_cast<std::size_t>(t) >= templates.size())
      throw InputError("", "clump body uses template " + std::to_string(t) + " of " + std::to_string(templates.size()));
    n += templates[static_cast<std::size_t>(t)].members.size();
  }
  ClumpMembers m;
  m.body.reserve(n);
  m.local.resize(3, static_cast<Eigen::Index>(n));
  m.radius.resize(static_cast<Eigen::Index>(n));
  Eigen::Index k = 0;
  for (std::size_t b = 0; b < body_template.size(); ++b) {
    for (const Member& s : templates[static_cast<std::size_t>(body_template[b])].members) {
      m.body.push_back(static_cast<std::int32_t>(b));
      m.local.col(k) = s.centre;
      m.radius[k++] = s.radius;
    }
  }
  return m;
}

void place_members(const std::vector<RigidBody>& bodies, const ClumpMembers& members, Matrix3X& position,
                   Matrix3X& velocity, Matrix3X& angular_velocity) {
  const auto n = static_cast<Eigen::Index>(members.size());
  position.resize(3, n);
  velocity.resize(3, n);
  angular_velocity.resize(3, n);
  for (Eigen::Index k = 0; k < n; ++k) {
    const RigidBody& b = bodies[static_cast<std::size_t>(members.body[static_cast<std::size_t>(k)])];
    const Eigen::Vector3d arm = b.orientation * Eigen::Vector3d(members.local.col(k));
    const Eigen::Vector3d w = b.angular_velocity_world();
    position.col(k) = b.position + arm;
    velocity.col(k) = b.velocity + w.cross(arm);
    angular_velocity.col(k) = w;
  }
}

void reduce_member_loads(const std::vector<RigidBody>& bodies, const ClumpMembers& members, const Matrix3X& position,
                         const Matrix3X& force, const Matrix3X& torque, Matrix3X& body_force, Matrix3X& body_torque) {
  const auto nb = static_cast<Eigen::Index>(bodies.size());
  body_force.setZero(3, nb);
  body_torque.setZero(3, nb);
  for (Eigen::Index k = 0; k < static_cast<Eigen::Index>(members.size()); ++k) {
    const std::int32_t b = members.body[static_cast<std::size_t>(k)];
    const Eigen::Vector3d arm = Eigen::Vector3d(position.col(k)) - bodies[static_cast<std::size_t>(b)].position;
    const Eigen::Vector3d f = force.col(k);
    body_force.col(b) += f;
    body_torque.col(b) += arm.cross(f) + Eigen::Vector3d(torque.col(k));
  }
}

}  // namespace tx::sim::clump
