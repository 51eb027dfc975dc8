#pragma once
/// \file The contact laws of a triaxkit scene written as LAMMPS `pair_style granular` and
/// `fix wall/gran/region granular` arguments (LAMMPS 29Sep2021 as packaged by Debian; see
/// docs/lammps-export.md for what maps exactly and what does not).
///
/// Normal force. triaxkit: F = 4/3 E* a delta - gamma_n v_n, a = sqrt(R* delta), clamped at 0,
/// gamma_n = D sqrt(S_n m*), S_n = 2 E* a, D = -2 sqrt(5/6) beta(e) (sim/contact/hertz_mindlin.hpp).
/// LAMMPS: F = k_n a delta - alpha sqrt(m* k_n a) v_n with `limit_damping` (clamped at 0) and
/// `damping tsuji`, whose coefficient c is turned into alpha by LAMMPS' polynomial. With
/// k_n = 4/3 E* the two agree for alpha = D sqrt(3/2) = -sqrt(5) beta(e).
/// Tangential force (Mindlin): k_t = 8 G* a both; LAMMPS' dashpot is x_gamma_t times the normal
/// one, triaxkit's gamma_n sqrt(4 G*/E*): x_gamma_t = sqrt(4 G*/E*). What a sliding spring
/// keeps differs (docs/lammps-export.md).
#include <string>

#include "sim/scene.hpp"

namespace tx::exporters {

/// LAMMPS' Tsuji polynomial: the damping prefactor alpha of coefficient c in [0, 1].
double tsuji_alpha(double c);
/// Inverse of tsuji_alpha on [0, 1] (alpha in [tsuji_alpha(1), tsuji_alpha(0)] = [3.0e-4, 1.2728]).
/// Throws std::domain_error outside that range.
double tsuji_coefficient(double alpha);

/// The LAMMPS damping of a triaxkit restitution e: "damping velocity" with coefficient 0 for
/// e = 1 (no damping), else "damping tsuji" with the coefficient that gives alpha = -sqrt(5) beta(e).
struct LammpsDamping {
  std::string model;       ///< "velocity" or "tsuji"
  double coefficient = 0;  ///< the number LAMMPS reads as the normal damping coefficient
  double alpha = 0;        ///< the prefactor it turns into
};
/// Throws InputError (at `location`, naming `key`) for a restitution LAMMPS cannot give:
/// e < 0.1136 (alpha above the polynomial's 1.2728) or 0.99958 < e < 1 (alpha below its 3.0e-4).
LammpsDamping lammps_damping(double restitution, const std::string& key, const std::string& location);

/// `pair_coeff * *` arguments of the grain-grain law: hertz/material E c nu, tangential mindlin
/// with k_t = 8 G* (the number, not NULL) and x_gamma_t, friction, damping, limit_damping.
/// A frictionless material (mu = 0) gets `tangential linear_nohistory 0 0` (no tangential force).
std::string pair_coeff_args(const sim::ContactMaterial& grains, const std::string& location);

/// `fix wall/gran/region granular` arguments (up to `region`) of a wall of material `wall`
/// against grains of material `grains`, with `hertz` k_n = 4/3 E* x `stiffness_factor` (the
/// number; LAMMPS' hertz/material for walls mixes as if both sides were the wall material).
/// `elastic` = true: no damping at all (triaxkit's rigid cylinder contact has none).
std::string wall_args(const sim::ContactMaterial& grains, const sim::ContactMaterial& wall, double stiffness_factor,
                      bool elastic, const std::string& key, const std::string& location);

/// LAMMPS' region wall contact radius of a cylinder of radius R seen from inside is -2R, so it
/// uses R_eff = 2 r R/(2R - r) where triaxkit (and Hertz) has R* = r R/(R - r). The force goes as
/// sqrt(R_eff): one factor on k_n for all grains can only be right on average. Returns the
/// factor f that minimises the largest relative error over grain radii in [r_min, r_max] and
/// that error (f sqrt(R_eff/R*) - 1, largest magnitude).
struct CurvatureFactor {
  double factor = 1;
  double max_error = 0;
};
CurvatureFactor cylinder_curvature_factor(double cylinder_radius, double r_min, double r_max);

/// Formats a number with the fewest of 15-17 significant digits that read back to it.
std::string num(double v);

}  // namespace tx::exporters
