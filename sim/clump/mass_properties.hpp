#pragma once
/// \file Mass properties of a clump: the union of overlapping spheres, each point counted once.
///
/// The geometry is kept as volume moments about the frame's origin (V = int dV, M = int x dV,
/// S = int x x^T dV); union moments add and subtract exactly, and a density turns them into
/// mass, centre of mass and inertia tensor about it: J = rho (tr(S_c) 1 - S_c), S_c = S - V c c^T.
///
///  - one sphere and two spheres: closed form. The union of two spheres is both spheres minus
///    their lens, and the lens is two spherical caps cut by the radical plane at distance
///    a = (d^2 + r1^2 - r2^2) / (2 d) from centre 1 (e.g. Weisstein, "Sphere-Sphere
///    Intersection", MathWorld). Each cap's moments are polynomial integrals over the discs
///    of radius^2 R^2 - t^2 along the axis (docs/clumps.md, section 2); the limits d = 0
///    (concentric: the larger sphere), d <= |r1 - r2| (one inside the other) and d >= r1 + r2
///    (disjoint: the parallel-axis theorem) are exact.
///  - three or more spheres: a deterministic line quadrature. A square grid of n x n columns
///    covers the bounding box in x-y; along the z line through each column centre the union of
///    the members' chords is merged and integrated exactly (1, z, z^2); the x-y integral is the
///    midpoint rule (with the exact h^2/12 of x^2, y^2 over a cell), and cells crossed by a
///    member's silhouette circle are sampled 8 x 8. The remaining error comes from the
///    square-root edge of the chord length at the silhouette and is very regular, ~ C h^1.5,
///    so the result is the Richardson extrapolation of n and 2n cells,
///    (2^1.5 Q_2n - Q_n) / (2^1.5 - 1).
///    Measured (tests/sim/clump_mass_test.cpp, docs/clumps.md; error = the largest of the
///    relative volume error, the relative Frobenius error of the inertia tensor and the centre
///    of mass error over V^(1/3)), against the closed form for one and two spheres and against
///    n = 2048 for a five-sphere union: n = 32: 1e-4 to 8e-4, 64: 1e-5 to 1.5e-4, 128: 4e-6 to
///    2e-5, 256 (kDefaultCells): 1.2e-6 to 2e-6, 512: 4e-7 to 8e-7.
/// Spheres fully inside another member are dropped first (they add nothing to the union).
#include <Eigen/Core>
#include <vector>

namespace tx::sim::clump {

/// One member sphere: centre (m, in the frame of the template) and radius (m, > 0).
struct Member {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 0;
};

/// Volume moments about the frame's origin: V (m3), int x dV (m4), int x x^T dV (m5).
struct VolumeMoments {
  double volume = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();
  VolumeMoments& operator+=(const VolumeMoments& o);
  VolumeMoments& operator-=(const VolumeMoments& o);
};

/// Mass (kg), centre of mass (m) and inertia tensor about the centre of mass (kg m2, axes of
/// the input frame).
struct MassProperties {
  double mass = 0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
};

/// Principal moments (ascending, kg m2 or m5) and axes (columns, unit, right-handed: det = +1).
struct PrincipalAxes {
  Eigen::Vector3d moments = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
};

constexpr int kDefaultCells = 256;

/// Exact moments of one sphere.
VolumeMoments sphere_moments(const Member& s);
/// Exact moments of the union of two spheres (any distance, including d = 0).
VolumeMoments two_sphere_union_moments(const Member& a, const Member& b);
/// Line quadrature of the union on one grid (see the file comment); `cells` >= 4 columns across
/// the larger of the x and y extents. Error ~ cells^-1.5.
VolumeMoments union_moments_grid(const std::vector<Member>& members, int cells);
/// The Richardson extrapolation of union_moments_grid at cells and 2 cells (the quadrature used).
VolumeMoments union_moments_quadrature(const std::vector<Member>& members, int cells);
/// The union's moments: exact for one or two (non-contained) members, the quadrature otherwise.
/// Throws InputError("", ...) naming the member for a non-positive or non-finite radius/centre.
VolumeMoments union_moments(const std::vector<Member>& members, int cells = kDefaultCells);
/// The members that are not inside another one (ties: the first of equal spheres is kept).
std::vector<Member> drop_contained(const std::vector<Member>& members);

/// Mass properties at a density (kg/m3).
MassProperties mass_properties(const VolumeMoments& m, double density);
/// Inertia tensor about the centroid per unit density (m5): tr(S_c) 1 - S_c.
Eigen::Matrix3d inertia_per_density(const VolumeMoments& m);
/// Principal moments and axes of a symmetric tensor (Eigen SelfAdjointEigenSolver).
PrincipalAxes principal_axes(const Eigen::Matrix3d& inertia);

}  // namespace tx::sim::clump
