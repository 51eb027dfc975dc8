#pragma once
/// \file A clump template: member spheres in the body frame (origin at the centre of mass of
/// the union, axes its principal axes), the union's volume and principal moments per unit
/// density. A body of the template at density rho has mass rho V and principal inertia
/// rho J; scaling lengths by s scales V by s^3 and J by s^5.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "sim/clump/mass_properties.hpp"

namespace tx::sim::clump {

struct ClumpTemplate {
  std::string name;
  std::vector<Member> members;                        ///< body frame (m)
  double volume = 0;                                  ///< m3, the union (overlaps once)
  Eigen::Vector3d inertia = Eigen::Vector3d::Zero();  ///< m5, principal moments per unit density, ascending

  double min_radius() const;
  /// Volume-equivalent diameter (6 V / pi)^(1/3) (m).
  double equivalent_diameter() const;
  /// The template with all lengths times `factor` (> 0).
  ClumpTemplate scaled(double factor) const;
};

/// The rigid map from the members' input frame to the body frame: p_body = axes^T (p - centre).
struct TemplateFrame {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  ///< columns: principal axes in the input frame
};

/// Builds the template of a union of spheres given in any frame: union_moments (exact for one
/// or two members, the line quadrature with `cells` otherwise), principal axes, members moved
/// into the body frame (contained members dropped). `frame`, if given, receives the map.
ClumpTemplate make_template(std::string name, const std::vector<Member>& members, int cells = kDefaultCells,
                            TemplateFrame* frame = nullptr);

}  // namespace tx::sim::clump
