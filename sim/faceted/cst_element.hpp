#pragma once
/// \file Constant-strain-triangle (CST) membrane element: total Lagrangian, Green-Lagrange
/// strain with a St Venant-Kirchhoff plane-stress law, so that rigid-body motions of any
/// size produce exactly zero strain and force (no corotational frame is needed), plus an
/// optional tension-field (wrinkling) relaxation for compressed facets. No bending.
/// Formulas: reference/dem-physics.md section 3; docs/membrane-faceted.md.
#include <Eigen/Core>

namespace tx::sim::faceted {

/// Membrane material of one element. SI units.
struct CstMaterial {
  double youngs_modulus = 1.4e6;  ///< E_m, Pa, > 0
  double poisson_ratio = 0.3;     ///< nu_m, in [0, 0.5)
  double thickness = 0.3e-3;      ///< reference thickness t_m, m, > 0
  /// Tension-field relaxation: a facet with a compressive principal stress carries uniaxial
  /// tension only (wrinkled) or nothing (slack), so compressed facets without bending stiffness
  /// cannot crumple. false = plain St Venant-Kirchhoff in compression too.
  bool wrinkling = true;
  /// Fraction of the full SVK stress kept in wrinkled/slack facets (keeps a small in-plane
  /// stiffness so slack nodes have no zero-energy drift); 0..1.
  double slack_residual = 1e-3;
};

/// State of a facet after the tension-field test.
enum class CstState : int { taut = 0, wrinkled = 1, slack = 2 };

/// Reference (stress-free) geometry of one facet.
struct CstReference {
  Eigen::Matrix2d dm_inv = Eigen::Matrix2d::Identity();  ///< inverse of [X2-X1, X3-X1] in the local frame
  Eigen::Matrix<double, 3, 2> frame = Eigen::Matrix<double, 3, 2>::Zero();  ///< local orthonormal axes e1, e2 (3-D)
  double area = 0;                                                          ///< reference area A0, m^2
};

/// Result of evaluating one facet.
struct CstResult {
  Eigen::Matrix3d node_force = Eigen::Matrix3d::Zero();    ///< N; column a = internal force on vertex a
  Eigen::Matrix2d green_strain = Eigen::Matrix2d::Zero();  ///< Green-Lagrange E in the local reference frame
  Eigen::Matrix2d stress = Eigen::Matrix2d::Zero();        ///< 2nd Piola-Kirchhoff S actually used, Pa
  double energy = 0;                                       ///< strain energy, J
  double max_principal_strain = 0;                         ///< largest eigenvalue of E
  double min_principal_strain = 0;                         ///< smallest eigenvalue of E
  CstState state = CstState::taut;
};

/// Builds the reference geometry; throws tx::InternalError for a degenerate triangle.
CstReference cst_reference(const Eigen::Vector3d& x1, const Eigen::Vector3d& x2, const Eigen::Vector3d& x3);

/// Plane-stress SVK law S = lambda' tr(E) I + 2 mu E, lambda' = E nu/(1-nu^2), mu = E/(2(1+nu)).
Eigen::Matrix2d svk_plane_stress(const Eigen::Matrix2d& green_strain, double youngs_modulus, double poisson_ratio);

/// Internal forces (f_a = -dW/dx_a), strain, stress and energy of a facet in its current
/// position. W = A0 t0 psi(E); with `wrinkling` the mixed stress/strain tension-field criterion
/// is applied (taut: both principal SVK stresses >= 0; wrinkled: max principal strain > 0,
/// S = E_m e1 v1 v1^T; slack otherwise).
CstResult cst_evaluate(const CstReference& ref, const CstMaterial& material, const Eigen::Vector3d& x1,
                       const Eigen::Vector3d& x2, const Eigen::Vector3d& x3);

}  // namespace tx::sim::faceted
