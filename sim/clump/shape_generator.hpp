#pragma once
/// \file Angular clump shapes (issue 18 item 2), recipe (docs/clumps.md, section 4):
///  1. `hull_points` random points on an ellipsoid with semi-axes 1, 1/elongation and
///     1/(elongation flakiness) (directions uniform on the sphere, then stretched; a
///     SplitMix64 stream of the seed, so the shapes are the same on every platform);
///  2. their convex hull (CGAL, polyhedron_hull.cpp): a random convex polyhedron;
///  3. greedy filling: on a grid of `grid` points across the hull's longest extent, each
///     interior point's largest inscribed sphere (the distance to the nearest face); visiting
///     the points by decreasing radius, a point not yet inside a member becomes a member with
///     that radius, until the radius falls below min_radius_ratio x the first (largest) one
///     or max_members is reached; every member lies inside the polyhedron;
///  4. the union's mass properties (mass_properties.hpp, 512 cells), principal frame, scaled to a
///     volume-equivalent diameter of 1 (lengths in units of d_eq = (6 V / pi)^(1/3)).
/// Elongation = L/I and flakiness = I/S of the ellipsoid's axes L >= I >= S (>= 1 each);
/// the resulting clump's are measured and reported (ShapeStats), as its extents along the
/// principal axes.
#include <cstdint>
#include <string>

#include "sim/clump/clump_template.hpp"

namespace tx::sim::clump {

struct ShapeRecipe {
  double elongation = 1.3;        ///< L/I of the ellipsoid, >= 1
  double flakiness = 1.3;         ///< I/S of the ellipsoid, >= 1
  int hull_points = 24;           ///< >= 4
  double min_radius_ratio = 0.3;  ///< in (0, 1]
  int max_members = 40;           ///< >= 1
  int grid = 40;                  ///< grid points across the longest extent, >= 8
  std::uint64_t seed = 1;
};

struct ShapeStats {
  double elongation = 0, flakiness = 0;  ///< L/I, I/S of the clump's extents along its principal axes
  double convexity = 0;                  ///< V_clump / V_hull (<= 1: how well the spheres fill the polyhedron)
  double hull_sphericity = 0;            ///< Wadell's pi^(1/3) (6 V)^(2/3) / A of the polyhedron
  int members = 0;
  double quadrature_error = 0;  ///< largest relative change of V and J from 512 to 1024 cells (the 512 value is used)
};

struct GeneratedShape {
  ClumpTemplate shape;  ///< d_eq = 1
  ShapeStats stats;
  ShapeRecipe recipe;
};

/// Throws InputError("", ...) naming the recipe field that is out of range.
GeneratedShape generate_shape(const std::string& name, const ShapeRecipe& recipe);

/// The L/I and I/S ratios of a clump's extents along its body axes (L >= I >= S).
std::pair<double, double> extent_ratios(const ClumpTemplate& t);

}  // namespace tx::sim::clump
