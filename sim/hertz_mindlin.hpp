#pragma once
/// \file Hertz-Mindlin contact law with Coulomb friction and restitution damping, as free
/// functions and a small parameter struct (reference: ../shared/reference/dem-physics.md
/// sections 1.1-1.4; LIGGGHTS `model hertz tangential history`).
#include <cmath>

namespace tx::sim {

/// 1/E* = (1-nu_i^2)/E_i + (1-nu_j^2)/E_j  (Pa). dem-physics 1.1.
inline double effective_youngs(double e_i, double nu_i, double e_j, double nu_j) {
  return 1.0 / ((1 - nu_i * nu_i) / e_i + (1 - nu_j * nu_j) / e_j);
}
/// 1/G* = 2(2-nu_i)(1+nu_i)/E_i + 2(2-nu_j)(1+nu_j)/E_j  (Pa). dem-physics 1.1.
inline double effective_shear(double e_i, double nu_i, double e_j, double nu_j) {
  return 1.0 / (2 * (2 - nu_i) * (1 + nu_i) / e_i + 2 * (2 - nu_j) * (1 + nu_j) / e_j);
}
/// Hertz elastic normal force F = 4/3 E* sqrt(R*) delta^1.5 (N); 0 for delta <= 0.
inline double hertz_normal_force(double e_star, double r_star, double overlap) {
  return overlap > 0 ? 4.0 / 3.0 * e_star * std::sqrt(r_star) * overlap * std::sqrt(overlap) : 0.0;
}
/// beta = ln(e)/sqrt(ln(e)^2 + pi^2) (<= 0); restitution e in (0, 1], e = 1 gives 0.
inline double restitution_beta(double restitution) {
  if (restitution >= 1) return 0;
  const double l = std::log(restitution);
  return l / std::sqrt(l * l + M_PI * M_PI);
}

/// Parameters of one contact type (grain-grain, grain-platen, grain-boundary). SI.
struct PairLaw {
  double e_star = 0;    ///< Pa, effective Young's modulus E*
  double g_star = 0;    ///< Pa, effective shear modulus G*
  double friction = 0;  ///< Coulomb coefficient mu (0 = frictionless, no tangential spring)
  /// -2 sqrt(5/6) beta (>= 0): gamma_n = damping * sqrt(S_n m*), S_n = 2 E* a.
  double damping = 0;
  /// gamma_t / gamma_n = sqrt(S_t/S_n) = sqrt(4 G*/E*).
  double tangential_damping_ratio = 0;

  /// From the two materials (E, nu of each side), friction and restitution e.
  static PairLaw make(double e_i, double nu_i, double e_j, double nu_j, double friction, double restitution) {
    PairLaw p;
    p.e_star = effective_youngs(e_i, nu_i, e_j, nu_j);
    p.g_star = effective_shear(e_i, nu_i, e_j, nu_j);
    p.friction = friction;
    p.damping = -2.0 * std::sqrt(5.0 / 6.0) * restitution_beta(restitution);
    p.tangential_damping_ratio = std::sqrt(4.0 * p.g_star / p.e_star);
    return p;
  }
};

/// Rayleigh time T_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766) (s) of a grain of radius R (m),
/// density rho, shear modulus G = E/(2(1+nu)). dem-physics section 2.
inline double rayleigh_time(double radius, double density, double youngs, double poisson) {
  const double shear = youngs / (2 * (1 + poisson));
  return M_PI * radius * std::sqrt(density / shear) / (0.1631 * poisson + 0.8766);
}

/// Angular frequency (rad/s) of a Hertz contact of the given law, effective radius and
/// effective mass loaded to the force `force` (N): omega = sqrt(S_n/m*), S_n = 2 E* a.
inline double hertz_frequency(double e_star, double r_star, double m_star, double force) {
  const double overlap = std::cbrt(std::pow(force / (4.0 / 3.0 * e_star * std::sqrt(r_star)), 2));
  return std::sqrt(2 * e_star * std::sqrt(r_star * overlap) / m_star);
}

}  // namespace tx::sim
