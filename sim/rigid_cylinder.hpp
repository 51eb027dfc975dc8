#pragma once
/// \file `rigid_servo_cylinder`: a rigid frictionless cylindrical wall about the z axis whose
/// radius is servo-controlled so that the radial contact force equals p x (lateral area),
/// the classic baseline lateral boundary. It has no membrane, so it records only group (2)
/// (wall -> grain). Its contacts use the scene's contact law, frictionless and (the grain
/// masses are not known here) undamped.
#include <vector>

#include "sim/contact/registry.hpp"
#include "sim/lateral_boundary.hpp"

namespace tx::sim {

struct RigidCylinderParams {
  double radius = 0;          ///< m, initial radius
  double servo_gain = 0.5;    ///< alpha in v = alpha (F - F_target) / (K dt), (0, 1]
  double max_velocity = 0.1;  ///< m/s, clamp on the radial wall speed
};

class RigidServoCylinder final : public LateralBoundary {
 public:
  /// `law`: the contact law of grain-wall contacts (its friction is ignored: the wall is frictionless).
  RigidServoCylinder(const RigidCylinderParams& params, const contact::ContactLaw& law);
  std::string_view name() const override { return "rigid_servo_cylinder"; }
  void set_pressure(double pressure) override { pressure_ = pressure; }
  double critical_timestep(double min_grain_mass, double min_grain_radius) const override;
  void advance_positions(double dt, const PlatensRef& platens) override;
  void compute_forces(GrainsRef grains, const PlatensRef& platens) override;
  void advance_velocities(double dt) override;
  double platen_force_z(int) const override { return 0; }
  void record(Frame& frame) const override;
  double elastic_energy() const override { return elastic_; }
  double fluid_work() const override { return work_; }
  double dissipated_energy() const override { return dissipated_; }
  double kinetic_energy() const override { return 0; }
  double mean_radius() const override { return radius_; }
  /// Radial contact force over the wall area 2 pi R H (0 before the first force evaluation).
  double lateral_stress() const override { return height_ > 0 ? radial_force_ / (2 * M_PI * radius_ * height_) : 0.0; }
  void save_restart(std::map<std::string, Eigen::MatrixXd>& out) const override;
  void load_restart(const std::map<std::string, Eigen::MatrixXd>& in) override;
  void diagnostics(std::map<std::string, double>& scalars) const override;

  double radial_force() const { return radial_force_; }  ///< N, sum of wall contact forces
  double wall_velocity() const { return velocity_; }     ///< m/s, radial (+ outward)

 private:
  RigidCylinderParams params_;
  contact::ContactLaw law_;
  double radius_, velocity_ = 0, pressure_ = 0;
  double radial_force_ = 0, stiffness_ = 0, height_ = 0, dt_ = 0;
  double elastic_ = 0, work_ = 0, dissipated_ = 0;
  double pending_dr_ = 0;  ///< wall displacement of the last move whose end force is not booked yet
  // last computed contacts (for record)
  std::vector<std::int64_t> body_;
  std::vector<double> fr_, pt_;  ///< 3 per contact: force on the grain, contact point
  template <class Law>
  void contact_forces(const Law& law, GrainsRef& g);
};

}  // namespace tx::sim
