#include "corrections/love_weber.hpp"

#include <string>

#include "core/error.hpp"

namespace tx::corrections {

Eigen::Matrix3d boundary_sum(const Eigen::Ref<const Matrix3X>& force, const Eigen::Ref<const Matrix3X>& point) {
  if (force.cols() != point.cols())
    throw InternalError("boundary_sum: " + std::to_string(force.cols()) + " forces but " +
                        std::to_string(point.cols()) + " points");
  // One 3 x N by N x 3 product: Eigen blocks it, and it is exact in the index order f_i x_j.
  Eigen::Matrix3d s = force * point.transpose();
  return s;
}

BoundarySum boundary_sum(const ForceSet& set, const Eigen::Ref<const Matrix3X>& centres) {
  BoundarySum out;
  const Eigen::Index n = set.force.cols();
  if (set.point.cols() != n || static_cast<Eigen::Index>(set.body.size()) != n)
    throw InternalError("boundary_sum: force, point and body sizes differ");
  const Eigen::Index nb = centres.cols();
  Eigen::Matrix3d at_points = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d r_term = Eigen::Matrix3d::Zero();
  for (Eigen::Index k = 0; k < n; ++k) {
    const std::int64_t b = set.body[static_cast<std::size_t>(k)];
    if (b < 0 || b >= nb) throw InternalError("boundary_sum: body index " + std::to_string(b) + " out of range");
    const Eigen::Vector3d f = set.force.col(k);
    const Eigen::Vector3d x = set.point.col(k);
    const Eigen::Vector3d r = x - centres.col(b);
    at_points.noalias() += f * x.transpose();
    r_term.noalias() += f * r.transpose();
  }
  out.at_points = at_points;
  out.r_term = r_term;
  // at_centres summed directly (not as a difference) so that it is as accurate as at_points.
  Eigen::Matrix3d at_centres = Eigen::Matrix3d::Zero();
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Vector3d f = set.force.col(k);
    at_centres.noalias() += f * centres.col(set.body[static_cast<std::size_t>(k)]).transpose();
  }
  out.at_centres = at_centres;
  return out;
}

Eigen::Matrix3d internal_sum(const ForceSet& set) {
  if (set.branch.cols() != set.force.cols())
    throw InternalError("internal_sum: the force set has " + std::to_string(set.branch.cols()) +
                        " branch vectors for " + std::to_string(set.force.cols()) + " forces");
  Eigen::Matrix3d s = set.force * set.branch.transpose();
  return s;
}

Eigen::Matrix3d resultant_sum(const Eigen::Ref<const Matrix3X>& resultant, const Eigen::Ref<const Matrix3X>& position,
                              const Eigen::VectorXd& mass, const std::optional<Eigen::Vector3d>& gravity) {
  if (resultant.cols() != position.cols())
    throw InternalError("resultant_sum: " + std::to_string(resultant.cols()) + " resultants for " +
                        std::to_string(position.cols()) + " bodies");
  Eigen::Matrix3d s = resultant * position.transpose();
  if (gravity) {
    if (mass.size() != position.cols()) throw InternalError("resultant_sum: gravity given but masses missing");
    // sum_p m_p g (x) x_p = g (x) (sum_p m_p x_p)
    const Eigen::Vector3d first_moment = position * mass;
    s.noalias() -= *gravity * first_moment.transpose();
  }
  return s;
}

}  // namespace tx::corrections
