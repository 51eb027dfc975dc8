#include "lab/formulas.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "core/error.hpp"

namespace tx::corrections {

namespace {
void require(bool ok, const char* field, const char* what, double value) {
  if (!ok) throw InputError("", std::string(field) + " = " + std::to_string(value) + ": " + what);
}
void require_positive(double v, const char* field) { require(std::isfinite(v) && v > 0, field, "must be > 0", v); }
void require_strain(double v, const char* field) { require(std::isfinite(v) && v < 1, field, "must be < 1", v); }
}  // namespace

double radial_strain(double eps_a, double eps_v) {
  require_strain(eps_a, "eps_a");
  require_strain(eps_v, "eps_v");
  return 1 - std::sqrt((1 - eps_v) / (1 - eps_a));
}

double diameter_from_area(double area) {
  require_positive(area, "area");
  return std::sqrt(4 * area / std::numbers::pi);
}

double area_undrained(double area_c, double eps_a) {
  require_positive(area_c, "area_c");
  require_strain(eps_a, "eps_a");
  return area_c / (1 - eps_a);
}

double area_right_cylinder(double area_c, double eps_a, double eps_v) {
  require_positive(area_c, "area_c");
  require_strain(eps_a, "eps_a");
  require_strain(eps_v, "eps_v");
  return area_c * (1 - eps_v) / (1 - eps_a);
}

double parabolic_radius_ratio(double eps_a, double eps_v) {
  require_strain(eps_a, "eps_a");
  require_strain(eps_v, "eps_v");
  const double s = (1 - eps_v) / (1 - eps_a);
  require(30 * s - 5 >= 0, "(1 - eps_v)/(1 - eps_a)", "must be >= 1/6 for a parabolic profile", s);
  return (-1 + std::sqrt(30 * s - 5)) / 4;
}

double area_parabolic_mid(double area_c, double eps_a, double eps_v) {
  require_positive(area_c, "area_c");
  const double x = parabolic_radius_ratio(eps_a, eps_v);
  return area_c * x * x;
}

double area_slip_plane(double radius, double delta_post, double plane_angle) {
  require_positive(radius, "radius");
  require(std::isfinite(delta_post) && delta_post >= 0, "delta_post", "must be >= 0", delta_post);
  require(plane_angle > 0 && plane_angle < std::numbers::pi / 2, "plane_angle", "must be in (0, pi/2) rad",
          plane_angle);
  const double s = delta_post / std::tan(plane_angle);
  require(s <= 2 * radius, "delta_post", "slip exceeds the sample diameter", delta_post);
  return 2 * radius * radius * std::acos(s / (2 * radius)) - 0.5 * s * std::sqrt(4 * radius * radius - s * s);
}

double astm_delta_q(double youngs_modulus, double thickness, double eps_a, double diameter_c) {
  require_positive(youngs_modulus, "youngs_modulus");
  require_positive(thickness, "thickness");
  require_positive(diameter_c, "diameter_c");
  return 4 * youngs_modulus * thickness * eps_a / diameter_c;
}

double compression_shell_axial_force(double youngs_modulus, double thickness, double eps_a, double diameter) {
  require_positive(youngs_modulus, "youngs_modulus");
  require_positive(thickness, "thickness");
  require_positive(diameter, "diameter");
  return std::numbers::pi * diameter * thickness * youngs_modulus * eps_a;
}

double hoop_tension_delta_sigma_r(double youngs_modulus, double thickness, double diameter,
                                  double unstretched_diameter) {
  require_positive(youngs_modulus, "youngs_modulus");
  require_positive(thickness, "thickness");
  require_positive(diameter, "diameter");
  require_positive(unstretched_diameter, "unstretched_diameter");
  const double eps_theta = diameter / unstretched_diameter - 1;
  // A rubber sleeve cannot push inwards when slack: it wrinkles instead.
  if (eps_theta <= 0) return 0;
  return 2 * youngs_modulus * thickness * eps_theta / diameter;
}

ThinShellMembrane thin_shell_membrane(double youngs_modulus, double thickness, double poisson_ratio, double diameter,
                                      double eps_a, double eps_r) {
  require_positive(youngs_modulus, "youngs_modulus");
  require_positive(thickness, "thickness");
  require_positive(diameter, "diameter");
  require(poisson_ratio >= 0 && poisson_ratio <= 0.5, "poisson_ratio", "must be in [0, 0.5]", poisson_ratio);
  // The membrane follows the specimen surface; its strains are tension positive.
  const double eps_z = -eps_a;
  const double eps_theta = -eps_r;
  const double c = youngs_modulus / (1 - poisson_ratio * poisson_ratio);
  ThinShellMembrane m;
  m.sigma_z = c * (eps_z + poisson_ratio * eps_theta);
  m.sigma_theta = c * (eps_theta + poisson_ratio * eps_z);
  m.delta_sigma_a = 4 * thickness * (-m.sigma_z) / diameter;
  m.delta_sigma_r = 2 * thickness * m.sigma_theta / diameter;
  return m;
}

double filter_paper_delta_q(double load_per_perimeter, double covered_perimeter, double area_c, double eps_a) {
  require(std::isfinite(load_per_perimeter) && load_per_perimeter >= 0, "load_per_perimeter", "must be >= 0",
          load_per_perimeter);
  require(std::isfinite(covered_perimeter) && covered_perimeter >= 0, "covered_perimeter", "must be >= 0",
          covered_perimeter);
  require_positive(area_c, "area_c");
  const double full = load_per_perimeter * covered_perimeter / area_c;
  // The strips are taken to mobilise their load linearly over the first 2 % of strain.
  return eps_a > 0.02 ? full : 50 * eps_a * full;
}

double membrane_modulus_from_extension(double force, double thickness, double strip_width, double extension,
                                       double length) {
  require_positive(force, "force");
  require_positive(thickness, "thickness");
  require_positive(strip_width, "strip_width");
  require_positive(extension, "extension");
  require_positive(length, "length");
  const double area = 2 * thickness * strip_width;  // the loop has two layers
  return (force / area) / (extension / length);
}

double friction_angle(double sigma_ax, double sigma_rad) {
  const double s1 = std::max(sigma_ax, sigma_rad);
  const double s3 = std::min(sigma_ax, sigma_rad);
  if (!(s1 + s3 > 0)) return std::numeric_limits<double>::quiet_NaN();
  return std::asin((s1 - s3) / (s1 + s3));
}

}  // namespace tx::corrections
