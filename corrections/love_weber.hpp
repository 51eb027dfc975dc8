#pragma once
/// \file Love-Weber sums of the seed paper (Eqs. 2-3), the building blocks of the stress
/// decomposition (corrections/decomp_frame.hpp).
///
/// All functions here return *raw* sums in N m, tension positive (the sum of f (x) x over the
/// forces acting on the bodies), not divided by a volume. A reported stress is
/// `to_stress(raw, V) = -raw / V` (compression positive, Pa). Index order: `raw(i, j) =
/// sum f_i x_j`, as in the paper.
#include <Eigen/Core>
#include <optional>

#include "core/run.hpp"

namespace tx::corrections {

/// Eq. 2 of one set of external forces, split as in the paper.
struct BoundarySum {
  Eigen::Matrix3d at_points = Eigen::Matrix3d::Zero();   ///< N m, sum f (x) x (application points)
  Eigen::Matrix3d at_centres = Eigen::Matrix3d::Zero();  ///< N m, sum f (x) x^G (body reference points)
  Eigen::Matrix3d r_term = Eigen::Matrix3d::Zero();      ///< N m, sum f (x) (x - x^G), Eq. 2 second term
};

/// Eq. 2 for forces applied at points: sum_k force_k (x) point_k [N m].
/// \param force 3 x N forces [N]; \param point 3 x N application points [m]
Eigen::Matrix3d boundary_sum(const Eigen::Ref<const Matrix3X>& force, const Eigen::Ref<const Matrix3X>& point);

/// Eq. 2 with the r-term: forces of `set` act on bodies `set.body[k]` whose reference points
/// (grain centres) are the columns of `centres`. at_points = at_centres + r_term exactly
/// (up to round-off). Throws InternalError if a body index is out of range (validate_frame
/// catches that for input).
BoundarySum boundary_sum(const ForceSet& set, const Eigen::Ref<const Matrix3X>& centres);

/// Eq. 3, first term: sum_k force_k (x) branch_k [N m] over a pair group (3 or 6). Each pair
/// must be listed once (force on `body` from `other`, branch = ref(other) - ref(body)); a
/// source that lists both directions would double the sum. Throws InternalError when the set
/// has no branch vectors.
Eigen::Matrix3d internal_sum(const ForceSet& set);

/// Eq. 3, second term: sum_p (F_p - m_p g) (x) x_p [N m] over bodies with resultant F_p at x_p.
/// \param mass kg per body; used only when gravity is given (may be empty otherwise)
/// \param gravity m/s^2; absent for runs without gravity (the paper's case)
Eigen::Matrix3d resultant_sum(const Eigen::Ref<const Matrix3X>& resultant, const Eigen::Ref<const Matrix3X>& position,
                              const Eigen::VectorXd& mass, const std::optional<Eigen::Vector3d>& gravity);

/// Compression-positive stress [Pa] from a raw tension-positive sum [N m] and a volume [m3].
inline Eigen::Matrix3d to_stress(const Eigen::Matrix3d& raw, double volume) { return -raw / volume; }

/// Largest absolute component of a tensor (the norm used for closure residuals) [same unit].
inline double max_abs(const Eigen::Matrix3d& t) { return t.cwiseAbs().maxCoeff(); }

}  // namespace tx::corrections
