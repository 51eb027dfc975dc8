#include "sim/bonded/bond_model.hpp"

#include <Eigen/Geometry>
#include <utility>

namespace tx::sim::bonded {

BondModel::BondModel(Eigen::Matrix<std::int64_t, 2, Eigen::Dynamic> bonds, Eigen::VectorXd rest_length,
                     BondStiffness stiffness)
    : bonds_(std::move(bonds)),
      rest_length_(std::move(rest_length)),
      stiffness_(stiffness),
      shear_(Matrix3X::Zero(3, bonds_.cols())),
      bond_force_(Matrix3X::Zero(3, bonds_.cols())) {}

void BondModel::update_shear(const Matrix3X& x, const Matrix3X& v, const Matrix3X& w, double dt) {
  if (stiffness_.shear == 0) return;
  for (Eigen::Index b = 0; b < bonds_.cols(); ++b) {
    const Eigen::Index i = bonds_(0, b), j = bonds_(1, b);
    const Eigen::Vector3d d = x.col(j) - x.col(i);
    const double len = d.norm();
    const Eigen::Vector3d n = d / len;
    Eigen::Vector3d s = shear_.col(b);
    const double old = s.norm();
    if (old > 0) {
      s -= s.dot(n) * n;  // rotate into the current bond plane, keep the magnitude
      const double now = s.norm();
      s = now > 0 ? Eigen::Vector3d(s * (old / now)) : Eigen::Vector3d::Zero();
    }
    const Eigen::Vector3d wsum = w.col(i) + w.col(j);
    const Eigen::Vector3d vrel = v.col(j) - v.col(i) - wsum.cross(0.5 * len * n);
    s += (vrel - vrel.dot(n) * n) * dt;
    shear_.col(b) = s;
  }
}

void BondModel::add_forces(const Matrix3X& x, Matrix3X& force, Matrix3X& torque) {
  energy_ = 0;
  for (Eigen::Index b = 0; b < bonds_.cols(); ++b) {
    const Eigen::Index i = bonds_(0, b), j = bonds_(1, b);
    const Eigen::Vector3d d = x.col(j) - x.col(i);
    const double len = d.norm();
    const Eigen::Vector3d n = d / len;
    const double stretch = len - rest_length_(b);
    const Eigen::Vector3d fs = stiffness_.shear * shear_.col(b);
    const Eigen::Vector3d f = stiffness_.normal * stretch * n + fs;
    const Eigen::Vector3d tq = (0.5 * len * n).cross(fs);
    force.col(i) += f;
    force.col(j) -= f;
    torque.col(i) += tq;
    torque.col(j) += tq;
    bond_force_.col(b) = f;
    energy_ += 0.5 * stiffness_.normal * stretch * stretch + 0.5 * stiffness_.shear * shear_.col(b).squaredNorm();
  }
}

void BondModel::update_and_add(const Matrix3X& x, const Matrix3X& v, const Matrix3X& w, double dt, Matrix3X& force,
                               Matrix3X& torque) {
  energy_ = 0;
  const bool shear = stiffness_.shear != 0 && dt > 0;
  for (Eigen::Index b = 0; b < bonds_.cols(); ++b) {
    const Eigen::Index i = bonds_(0, b), j = bonds_(1, b);
    const Eigen::Vector3d d = x.col(j) - x.col(i);
    const double len = d.norm();
    const Eigen::Vector3d n = d / len;
    Eigen::Vector3d s = shear_.col(b);
    if (shear) {
      const double old = s.norm();
      if (old > 0) {
        s -= s.dot(n) * n;
        const double now = s.norm();
        s = now > 0 ? Eigen::Vector3d(s * (old / now)) : Eigen::Vector3d::Zero();
      }
      const Eigen::Vector3d wsum = w.col(i) + w.col(j);
      const Eigen::Vector3d vrel = v.col(j) - v.col(i) - wsum.cross(0.5 * len * n);
      s += (vrel - vrel.dot(n) * n) * dt;
      shear_.col(b) = s;
    }
    const double stretch = len - rest_length_(b);
    const Eigen::Vector3d fs = stiffness_.shear * s;
    const Eigen::Vector3d f = stiffness_.normal * stretch * n + fs;
    const Eigen::Vector3d tq = (0.5 * len * n).cross(fs);
    force.col(i) += f;
    force.col(j) -= f;
    torque.col(i) += tq;
    torque.col(j) += tq;
    bond_force_.col(b) = f;
    energy_ += 0.5 * stiffness_.normal * stretch * stretch + 0.5 * stiffness_.shear * s.squaredNorm();
  }
}

}  // namespace tx::sim::bonded
