#include "sim/rigid_cylinder.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"

namespace tx::sim {

RigidServoCylinder::RigidServoCylinder(const RigidCylinderParams& params, const contact::ContactLaw& law)
    : params_(params), law_(law), radius_(params.radius) {
  contact::set_friction(law_, 0);
}

double RigidServoCylinder::critical_timestep(double min_grain_mass, double min_grain_radius) const {
  // single-contact limit 2/omega at a generous reference force (10 p (2r)^2)
  const double p = pressure_ > 0 ? pressure_ : 1e5;
  const double f = 10 * p * 4 * min_grain_radius * min_grain_radius;
  return 2.0 / std::visit([&](const auto& law) { return law.frequency(min_grain_radius, min_grain_mass, f); }, law_);
}

void RigidServoCylinder::advance_positions(double dt, const PlatensRef& platens) {
  dt_ = dt;
  height_ = platens.top_z - platens.bottom_z;
  // servo: move so that the radial contact force approaches p x 2 pi R H (PFC wall servo)
  const double target = pressure_ * 2 * M_PI * radius_ * height_;
  double v = stiffness_ > 0 ? params_.servo_gain * (radial_force_ - target) / (stiffness_ * dt)
                            : (target > 0 ? -params_.max_velocity : 0.0);
  velocity_ = std::clamp(v, -params_.max_velocity, params_.max_velocity);
  radius_ += velocity_ * dt;
  // Work on the grains (positive when moving inwards), trapezoidal in the force over the move:
  // the servo makes the wall chatter, and the start-of-move force alone left an error growing
  // with the number of steps (0.8 % of the shear work at timestep_safety 0.1).
  pending_dr_ = velocity_ * dt;
  work_ += -0.5 * radial_force_ * pending_dr_;
}

void RigidServoCylinder::compute_forces(GrainsRef g, const PlatensRef& platens) {
  height_ = platens.top_z - platens.bottom_z;
  std::visit([&](const auto& law) { contact_forces(law, g); }, law_);
  work_ += -0.5 * radial_force_ * pending_dr_;
  pending_dr_ = 0;
}

template <class Law>
void RigidServoCylinder::contact_forces(const Law& law, GrainsRef& g) {
  const Eigen::Index n = g.position.cols();
  double fsum = 0, ksum = 0, el = 0, diss = 0;
  double history[Law::history_size] = {};  // frictionless: no history to keep
  body_.clear();
  fr_.clear();
  pt_.clear();
  for (Eigen::Index i = 0; i < n; ++i) {
    const double x = g.position(0, i), y = g.position(1, i), r = g.radius[i];
    const double rxy = std::sqrt(x * x + y * y);
    const double delta = r + rxy - radius_;
    if (delta <= 0 || rxy == 0) continue;
    const double ux = x / rxy, uy = y / rxy;  // outward; the force on the grain is along n = -u
    // concave wall: 1/R* = 1/r - 1/R. GrainsRef carries no masses, so the wall contact is
    // elastic (m* = 0: no viscous term); the grains' local damping and grain-grain restitution
    // remove the energy instead.
    const contact::PairConstants pc = law.pair_constants(r * radius_ / (radius_ - r), 0.0);
    const contact::ContactGeometry geo{
        {-ux, -uy, 0.0},
        delta,
        {g.velocity(0, i) - velocity_ * ux, g.velocity(1, i) - velocity_ * uy, g.velocity(2, i)}};
    const contact::ContactForce cf = law.force(geo, pc, history, dt_, diss);
    const double fn = cf.normal;
    fsum += fn;
    ksum += cf.stiffness;
    el += Law::normal_energy(cf.elastic, delta);
    g.force(0, i) += fn * geo.n[0];
    g.force(1, i) += fn * geo.n[1];
    body_.push_back(i);
    fr_.push_back(fn * geo.n[0]);
    fr_.push_back(fn * geo.n[1]);
    fr_.push_back(0);
    const double lc = r - 0.5 * delta;
    pt_.push_back(x + lc * ux);
    pt_.push_back(y + lc * uy);
    pt_.push_back(g.position(2, i));
  }
  radial_force_ = fsum;
  stiffness_ = ksum;
  elastic_ = el;
  dissipated_ += diss;
}

void RigidServoCylinder::advance_velocities(double) {}

void RigidServoCylinder::record(Frame& frame) const {
  ForceSet& s = frame.groups[ForceGroup::membrane_grain];
  s.resize(body_.size(), false);
  s.force = Eigen::Map<const Matrix3X>(fr_.data(), 3, static_cast<Eigen::Index>(body_.size()));
  s.point = Eigen::Map<const Matrix3X>(pt_.data(), 3, static_cast<Eigen::Index>(body_.size()));
  s.body = body_;
  std::fill(s.other.begin(), s.other.end(), 0);  // the wall is body 0
}

void RigidServoCylinder::save_restart(std::map<std::string, Eigen::MatrixXd>& out) const {
  Eigen::MatrixXd s(1, 8);
  s << radius_, velocity_, pressure_, radial_force_, stiffness_, work_, dissipated_, elastic_;
  out["cylinder_state"] = s;
}

void RigidServoCylinder::load_restart(const std::map<std::string, Eigen::MatrixXd>& in) {
  auto it = in.find("cylinder_state");
  if (it == in.end() || it->second.size() != 8) throw InputError("", "restart: cylinder_state missing or malformed");
  const Eigen::MatrixXd& s = it->second;
  radius_ = s(0, 0);
  velocity_ = s(0, 1);
  pressure_ = s(0, 2);
  radial_force_ = s(0, 3);
  stiffness_ = s(0, 4);
  work_ = s(0, 5);
  dissipated_ = s(0, 6);
  elastic_ = s(0, 7);
}

void RigidServoCylinder::diagnostics(std::map<std::string, double>& scalars) const {
  scalars["wall_radius"] = radius_;
  scalars["wall_pressure"] = lateral_stress();
}

}  // namespace tx::sim
