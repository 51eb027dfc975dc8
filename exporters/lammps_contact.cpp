#include "exporters/lammps_contact.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "core/error.hpp"
#include "sim/contact/hertz_mindlin.hpp"

namespace tx::exporters {

std::string num(double v) {
  // the shortest of 15-17 significant digits that reads back to v (0.2, not 0.20000000000000001)
  char buf[40];
  for (int digits = 15; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

double tsuji_alpha(double c) {
  // LAMMPS pair_granular.cpp / fix_wall_gran.cpp (29Sep2021)
  return 1.2728 - 4.2783 * c + 11.087 * c * c - 22.348 * c * c * c + 27.467 * std::pow(c, 4) - 18.022 * std::pow(c, 5) +
         4.8218 * std::pow(c, 6);
}

double tsuji_coefficient(double alpha) {
  // the polynomial decreases monotonically on [0, 1]: bisection to the last bit
  const double hi_alpha = tsuji_alpha(0), lo_alpha = tsuji_alpha(1);
  if (!(alpha <= hi_alpha && alpha >= lo_alpha))
    throw std::domain_error("alpha " + num(alpha) + " outside LAMMPS' Tsuji range [" + num(lo_alpha) + ", " +
                            num(hi_alpha) + "]");
  double lo = 0, hi = 1;
  for (int k = 0; k < 200 && hi - lo > 0; ++k) {
    const double mid = 0.5 * (lo + hi);
    if (mid == lo || mid == hi) break;
    (tsuji_alpha(mid) > alpha ? lo : hi) = mid;
  }
  return std::abs(tsuji_alpha(lo) - alpha) <= std::abs(tsuji_alpha(hi) - alpha) ? lo : hi;
}

namespace {
/// Restitution whose alpha = -sqrt(5) beta(e) equals `alpha` (inverse of beta for e in (0, 1)).
double restitution_of_alpha(double alpha) {
  const double beta = -alpha / std::sqrt(5.0);
  return std::exp(beta * M_PI / std::sqrt(1 - beta * beta));
}
}  // namespace

LammpsDamping lammps_damping(double restitution, const std::string& key, const std::string& location) {
  LammpsDamping d;
  if (restitution >= 1) {
    d.model = "velocity";
    return d;
  }
  d.model = "tsuji";
  d.alpha = -std::sqrt(5.0) * sim::restitution_beta(restitution);
  try {
    d.coefficient = tsuji_coefficient(d.alpha);
  } catch (const std::domain_error&) {
    char range[96];
    std::snprintf(range, sizeof range, "%.4f <= e <= %.4f or e = 1", restitution_of_alpha(tsuji_alpha(0)),
                  restitution_of_alpha(tsuji_alpha(1)));
    throw InputError(location, key + " = " + num(restitution) +
                                   ": LAMMPS' damping tsuji cannot give this restitution (its polynomial reaches " +
                                   range + "); the LAMMPS export cannot map it");
  }
  return d;
}

namespace {
std::string tangential_args(double g_star, double e_star, double friction) {
  if (!(friction > 0)) return "tangential linear_nohistory 0 0";
  return "tangential mindlin " + num(8 * g_star) + " " + num(std::sqrt(4 * g_star / e_star)) + " " + num(friction);
}
}  // namespace

std::string pair_coeff_args(const sim::ContactMaterial& g, const std::string& location) {
  const LammpsDamping d = lammps_damping(g.restitution, "materials.grain_grain.restitution", location);
  const double e_star = sim::effective_youngs(g.youngs_modulus, g.poisson_ratio, g.youngs_modulus, g.poisson_ratio);
  const double g_star = sim::effective_shear(g.youngs_modulus, g.poisson_ratio, g.youngs_modulus, g.poisson_ratio);
  return "hertz/material " + num(g.youngs_modulus) + " " + num(d.coefficient) + " " + num(g.poisson_ratio) + " " +
         tangential_args(g_star, e_star, g.friction) + " damping " + d.model + " limit_damping";
}

std::string wall_args(const sim::ContactMaterial& g, const sim::ContactMaterial& w, double stiffness_factor,
                      bool elastic, const std::string& key, const std::string& location) {
  const double e_star = sim::effective_youngs(g.youngs_modulus, g.poisson_ratio, w.youngs_modulus, w.poisson_ratio);
  const double g_star = sim::effective_shear(g.youngs_modulus, g.poisson_ratio, w.youngs_modulus, w.poisson_ratio);
  const LammpsDamping d = elastic ? LammpsDamping{"velocity", 0, 0} : lammps_damping(w.restitution, key, location);
  return "granular hertz " + num(4.0 / 3.0 * e_star * stiffness_factor) + " " + num(d.coefficient) + " " +
         tangential_args(g_star, e_star, elastic ? 0.0 : w.friction) + " damping " + d.model + " limit_damping";
}

CurvatureFactor cylinder_curvature_factor(double big_r, double r_min, double r_max) {
  // sqrt(R*/R_eff) = sqrt((2R - r) / (2 (R - r))) grows with r: the factor f whose relative
  // error f/need - 1 is equal and opposite at the two ends is their harmonic mean
  auto need = [&](double r) { return std::sqrt((2 * big_r - r) / (2 * (big_r - r))); };
  CurvatureFactor c;
  const double a = need(r_min), b = need(r_max);
  c.factor = 2 * a * b / (a + b);
  c.max_error = std::max(std::abs(c.factor / a - 1), std::abs(c.factor / b - 1));
  return c;
}

}  // namespace tx::exporters
