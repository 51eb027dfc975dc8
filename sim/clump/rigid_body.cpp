#include "sim/clump/rigid_body.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace tx::sim::clump {

RigidBody RigidBody::of_template(const ClumpTemplate& t, double density, const Eigen::Vector3d& position,
                                 const Eigen::Quaterniond& q) {
  RigidBody b;
  b.position = position;
  b.orientation = q.normalized();
  b.mass = density * t.volume;
  b.inertia = density * t.inertia;
  return b;
}

void RigidBody::set_angular_velocity_world(const Eigen::Vector3d& w) {
  angular_momentum = inertia.cwiseProduct(orientation.conjugate() * w);
}

namespace {
/// One component of a damped half kick: x += h (f - alpha sgn(f u) f), u the matching
/// velocity (u = x / c). Returns the damping's energy over the half step of length dt/2.
double damped_component(double& x, double f, double h, double c, double alpha, double dt) {
  if (!(alpha > 0)) {
    x += h * f;
    return 0;
  }
  const double u0 = x / c, p = f * u0;
  const double fd = alpha * (p > 0 ? f : (p < 0 ? -f : 0));
  x += h * (f - fd);
  return fd * (u0 + x / c) * 0.25 * dt;
}
}  // namespace

double half_kick(RigidBody& b, const Eigen::Vector3d& force, const Eigen::Vector3d& torque, double dt, double alpha) {
  const Eigen::Vector3d tau_body = b.orientation.conjugate() * torque;
  double diss = 0;
  for (int k = 0; k < 3; ++k) {
    // v = p/m with p = m v: kick v by dt/2 F/m (c = 1, h = dt/2m); L by dt/2 tau (c = I, h = dt/2)
    diss += damped_component(b.velocity[k], force[k], 0.5 * dt / b.mass, 1.0, alpha, dt);
    diss += damped_component(b.angular_momentum[k], tau_body[k], 0.5 * dt, b.inertia[k], alpha, dt);
  }
  return diss;
}

void free_rotation(RigidBody& b, int k, double t) {
  const double phi = b.angular_momentum[k] / b.inertia[k] * t;
  const double c = std::cos(phi), s = std::sin(phi);
  Eigen::Quaterniond dq(std::cos(0.5 * phi), 0, 0, 0);
  dq.vec()[k] = std::sin(0.5 * phi);
  b.orientation = b.orientation * dq;
  // body-frame L rotated by -phi about axis k (the world L is unchanged)
  const int i = (k + 1) % 3, j = (k + 2) % 3;
  const double li = b.angular_momentum[i], lj = b.angular_momentum[j];
  b.angular_momentum[i] = c * li + s * lj;
  b.angular_momentum[j] = -s * li + c * lj;
}

void drift(RigidBody& b, double dt) {
  b.position += dt * b.velocity;
  free_rotation(b, 2, 0.5 * dt);
  free_rotation(b, 1, 0.5 * dt);
  free_rotation(b, 0, dt);
  free_rotation(b, 1, 0.5 * dt);
  free_rotation(b, 2, 0.5 * dt);
  b.orientation.normalize();
}

contact::SmallestGrain clump_smallest_grain(const std::vector<ClumpTemplate>& templates, double density,
                                            bool body_mass_only) {
  if (templates.empty()) throw InternalError("clump_smallest_grain: no templates");
  contact::SmallestGrain g{INFINITY, INFINITY, density};
  for (const ClumpTemplate& t : templates) {
    const double m = density * t.volume, imin = density * t.inertia.minCoeff();
    double l = 0;
    for (const Member& s : t.members) l = std::max(l, s.centre.norm());  // |(c + r n) x n| = |c x n| <= |c|
    g.radius = std::min(g.radius, t.min_radius());
    g.mass = std::min(g.mass, body_mass_only ? m : 1 / (1 / m + l * l / imin));
  }
  return g;
}

}  // namespace tx::sim::clump
