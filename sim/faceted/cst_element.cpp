#include "sim/faceted/cst_element.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "core/error.hpp"

namespace tx::sim::faceted {

CstReference cst_reference(const Eigen::Vector3d& x1, const Eigen::Vector3d& x2, const Eigen::Vector3d& x3) {
  const Eigen::Vector3d a = x2 - x1;
  const Eigen::Vector3d b = x3 - x1;
  const Eigen::Vector3d n = a.cross(b);
  const double twice_area = n.norm();
  if (!(twice_area > 1e-14 * a.squaredNorm()) || !(a.norm() > 0))
    throw InternalError("cst_reference: degenerate reference triangle");
  CstReference ref;
  const Eigen::Vector3d e1 = a / a.norm();
  const Eigen::Vector3d e2 = (n / twice_area).cross(e1);
  ref.frame.col(0) = e1;
  ref.frame.col(1) = e2;
  Eigen::Matrix2d dm;
  dm << e1.dot(a), e1.dot(b), e2.dot(a), e2.dot(b);
  ref.dm_inv = dm.inverse();
  ref.area = 0.5 * twice_area;
  return ref;
}

Eigen::Matrix2d svk_plane_stress(const Eigen::Matrix2d& green_strain, double youngs_modulus, double poisson_ratio) {
  const double lambda = youngs_modulus * poisson_ratio / (1 - poisson_ratio * poisson_ratio);
  const double mu = youngs_modulus / (2 * (1 + poisson_ratio));
  return lambda * green_strain.trace() * Eigen::Matrix2d::Identity() + 2 * mu * green_strain;
}

CstResult cst_evaluate(const CstReference& ref, const CstMaterial& mat, const Eigen::Vector3d& x1,
                       const Eigen::Vector3d& x2, const Eigen::Vector3d& x3) {
  CstResult r;
  Eigen::Matrix<double, 3, 2> ds;
  ds.col(0) = x2 - x1;
  ds.col(1) = x3 - x1;
  const Eigen::Matrix<double, 3, 2> f = ds * ref.dm_inv;  // deformation gradient (3x2)
  r.green_strain = 0.5 * (f.transpose() * f - Eigen::Matrix2d::Identity());
  const Eigen::Matrix2d& e = r.green_strain;

  // Principal strains of the symmetric 2x2 E (closed form, no iteration).
  const double mean = 0.5 * (e(0, 0) + e(1, 1));
  const double half_diff = 0.5 * (e(0, 0) - e(1, 1));
  const double radius = std::hypot(half_diff, e(0, 1));
  const double e1 = mean + radius, e2 = mean - radius;
  r.max_principal_strain = e1;
  r.min_principal_strain = e2;

  const double young = mat.youngs_modulus, nu = mat.poisson_ratio;
  const double lambda = young * nu / (1 - nu * nu);
  const double mu = young / (2 * (1 + nu));
  const double vol = ref.area * mat.thickness;
  const Eigen::Matrix2d s_full = svk_plane_stress(e, young, nu);
  const double w_full = vol * (0.5 * lambda * e.trace() * e.trace() + mu * (e.array() * e.array()).sum());

  const double s_min = lambda * (e1 + e2) + 2 * mu * e2;  // smaller principal SVK stress
  if (!mat.wrinkling || s_min >= 0) {
    r.state = CstState::taut;
    r.stress = s_full;
    r.energy = w_full;
  } else {
    // Tension field: uniaxial tension along the major strain direction (continuous with the
    // taut law where s_min = 0, because then e2 = -nu e1 and S1 = E e1).
    Eigen::Matrix2d s_tf = Eigen::Matrix2d::Zero();
    double w_tf = 0;
    if (e1 > 0) {
      r.state = CstState::wrinkled;
      const double angle = 0.5 * std::atan2(2 * e(0, 1), e(0, 0) - e(1, 1));
      const Eigen::Vector2d v1(std::cos(angle), std::sin(angle));
      s_tf = young * e1 * v1 * v1.transpose();
      w_tf = 0.5 * vol * young * e1 * e1;
    } else {
      r.state = CstState::slack;
    }
    r.stress = s_tf + mat.slack_residual * (s_full - s_tf);
    r.energy = w_tf + mat.slack_residual * (w_full - w_tf);
  }

  // f = -dW/dx: dW/dDs = A0 t0 F S Dm^-T.
  const Eigen::Matrix<double, 3, 2> h = -vol * (f * r.stress) * ref.dm_inv.transpose();
  r.node_force.col(1) = h.col(0);
  r.node_force.col(2) = h.col(1);
  r.node_force.col(0) = -(h.col(0) + h.col(1));
  return r;
}

}  // namespace tx::sim::faceted
