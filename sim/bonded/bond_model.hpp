#pragma once
/// \file Linear elastic bonds between membrane spheres (paper Eq. 1 stiffnesses).
///
/// Bond b joins spheres i and j, n = (x_j - x_i)/L. The force on i by j is
///   f_i = k_n (L - L0) n + k_s s,        f_j = -f_i,
/// applied at the bond midpoint, so both spheres get the torque (L/2) n x (k_s s) and the pair
/// exerts no net moment. The shear displacement s (3-vector, perpendicular to n) is incremental:
/// each step it is rotated into the current bond plane (projected and rescaled, keeping |s|) and
/// increased by v_t dt, with the relative velocity of the two sides of the midpoint
///   v_rel = v_j - v_i - (w_i + w_j) x (L/2) n.
/// A rigid rotation of the pair (spheres spinning with it) gives v_rel = 0: the shear spring is
/// objective; the power of the bond forces and torques is exactly -d/dt of its energy.
#include <Eigen/Core>
#include <cstdint>

#include "core/run.hpp"
#include "sim/bonded/bonded_lattice.hpp"

namespace tx::sim::bonded {

class BondModel {
 public:
  BondModel() = default;
  /// \param bonds node pairs; \param rest_length L0 per bond (m); \param stiffness k_n, k_s (N/m)
  BondModel(Eigen::Matrix<std::int64_t, 2, Eigen::Dynamic> bonds, Eigen::VectorXd rest_length, BondStiffness stiffness);

  /// Advances the shear displacements by one step dt (s) with the (half-step) velocities v (m/s)
  /// and angular velocities w (rad/s) at positions x (m).
  void update_shear(const Matrix3X& x, const Matrix3X& v, const Matrix3X& w, double dt);
  /// Adds the bond forces (N) and torques (N m) into force and torque; stores the force on i
  /// of every bond (bond_force()) and the stored elastic energy (elastic_energy()).
  void add_forces(const Matrix3X& x, Matrix3X& force, Matrix3X& torque);
  /// update_shear (if dt > 0) and add_forces in one pass over the bonds (same results).
  void update_and_add(const Matrix3X& x, const Matrix3X& v, const Matrix3X& w, double dt, Matrix3X& force,
                      Matrix3X& torque);

  std::size_t size() const { return static_cast<std::size_t>(bonds_.cols()); }
  const Eigen::Matrix<std::int64_t, 2, Eigen::Dynamic>& bonds() const { return bonds_; }
  const Eigen::VectorXd& rest_length() const { return rest_length_; }
  BondStiffness stiffness() const { return stiffness_; }
  /// Force on sphere i by sphere j of each bond (N, 3 x B), from the last add_forces.
  const Matrix3X& bond_force() const { return bond_force_; }
  /// Shear displacement per bond (m, 3 x B); settable for restarts.
  const Matrix3X& shear() const { return shear_; }
  void set_shear(const Matrix3X& s) { shear_ = s; }
  /// Elastic energy (J) 0.5 k_n (L - L0)^2 + 0.5 k_s |s|^2 summed, from the last add_forces.
  double elastic_energy() const { return energy_; }

 private:
  Eigen::Matrix<std::int64_t, 2, Eigen::Dynamic> bonds_;
  Eigen::VectorXd rest_length_;
  BondStiffness stiffness_;
  Matrix3X shear_;
  Matrix3X bond_force_;
  double energy_ = 0;
};

}  // namespace tx::sim::bonded
