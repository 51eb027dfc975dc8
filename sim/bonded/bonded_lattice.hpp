#pragma once
/// \file Geometry of a bonded-sphere membrane: the lattice of equal spheres on the lateral
/// surface of the sample (or on a flat sheet, for calibration tests), its bonds, and the
/// triangulation of the sphere centres that carries the confining pressure and bounds the
/// analysis volume. See docs/membrane-bonded.md.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/run.hpp"

namespace tx::sim::bonded {

enum class LatticeArrangement { hexagonal, square };

/// Normal and shear bond stiffness (N/m).
struct BondStiffness {
  double normal = 0;  ///< k_n, N/m
  double shear = 0;   ///< k_s, N/m
};

/// Bond stiffnesses equivalent in strain energy to an isotropic plane-stress sheet.
/// Hexagonal: paper Eq. 1, k_n = E t / (sqrt(3)(1 - nu)), k_s = E t (1 - 3 nu) / (sqrt(3)(1 - nu^2)),
/// independent of the bond length; needs nu <= 1/3 (k_s >= 0).
/// Square (bonds along the two lattice axes only; anisotropic, Poisson's ratio 0): k_n = E t
/// (Young's modulus along the axes), k_s = E t / (1 + nu) (shear modulus G t = k_s / 2).
/// \param youngs_modulus E > 0 (Pa); \param poisson_ratio nu; \param thickness t > 0 (m).
/// Throws InputError (location "[membrane]") for values the lattice cannot represent.
BondStiffness bond_stiffness(double youngs_modulus, double poisson_ratio, double thickness,
                             LatticeArrangement arrangement);

/// A lattice of equal spheres with bonds and a surface triangulation.
struct Lattice {
  Matrix3X position;                                         ///< m, sphere centres at creation
  Eigen::VectorXd radius;                                    ///< m, sphere radius (all equal)
  std::vector<std::int8_t> ring;                             ///< -1 free, 0 attached to the bottom platen, 1 to the top
  Eigen::Matrix<std::int64_t, 2, Eigen::Dynamic> bonds;      ///< node pairs (i < j not implied)
  Eigen::VectorXd rest_length;                               ///< m, per bond (= initial centre distance)
  Eigen::Matrix<std::int64_t, 3, Eigen::Dynamic> triangles;  ///< outward normal by right-hand rule
  Eigen::VectorXd tributary_area;                            ///< m^2, one third of the adjacent triangle areas
  int per_ring = 0;          ///< cylinder: spheres per ring; node (i, ring j) = j * per_ring + i
  int rings = 0;             ///< cylinder: rings including the two attached ones; 0 = sheet
  double centre_radius = 0;  ///< m, radius of the cylinder of sphere centres (cylinder only)
  LatticeArrangement arrangement = LatticeArrangement::hexagonal;
  std::size_t size() const { return static_cast<std::size_t>(position.cols()); }
};

/// Cylinder lattice parameters (SI).
struct CylinderLatticeSpec {
  double sample_radius = 0;  ///< m, radius the inner side of the spheres touches (centres at R + r)
  double bottom_z = 0;       ///< m, bottom platen face: the bottom attached ring lies in this plane
  double top_z = 0;          ///< m, top platen face: the top attached ring lies in this plane
  double sphere_radius = 0;  ///< m
  int per_ring = 0;          ///< spheres per ring; 0 = as many as fit without overlap
  int rings = 0;             ///< rings including the two attached; 0 = as many as fit without overlap
  LatticeArrangement arrangement = LatticeArrangement::hexagonal;
};

/// Builds the lattice on the cylinder of centres of radius R + r from bottom_z to top_z.
/// Hexagonal: odd rings are rotated by half a spacing; the ring spacing is stretched (never
/// shrunk) to fit the height, so no two spheres overlap initially. Throws InputError when the
/// requested per_ring / rings would make spheres overlap or leave fewer than 3 rings.
Lattice make_cylinder_lattice(const CylinderLatticeSpec& spec);

/// A flat hexagonal sheet in the plane z = 0 for calibration: nx spheres per row along x, ny rows
/// along y (row spacing spacing * sqrt(3)/2, odd rows shifted by spacing / 2), all nodes free.
Lattice make_flat_hex_sheet(int nx, int ny, double spacing, double sphere_radius);

/// Area vectors 0.5 (x2 - x1) x (x3 - x1) of the triangles (m^2, 3 x T) at positions x.
Matrix3X triangle_area_vectors(const Lattice& lattice, const Matrix3X& x);

/// Volume (m^3) enclosed by the triangulated lateral surface through the points x (same
/// connectivity as the lattice) closed by the two planar polygons of the end rings (cylinder
/// lattices only; the end rings must each lie in a plane z = const). Divergence theorem:
/// V = sum_tri x1 . (x2 x x3) / 6 + (z_top A_top - z_bottom A_bottom) / 3.
double enclosed_volume(const Lattice& lattice, const Matrix3X& x);

/// Area (m^2) of the polygon through ring `ring` (0 = bottom, rings - 1 = top) projected on xy.
double ring_polygon_area(const Lattice& lattice, const Matrix3X& x, int ring);

/// The centre surface offset inwards by one sphere radius along the area-weighted vertex
/// normals; the attached rings move along the in-plane normals of their polygons, so they stay
/// in the platen planes.
Matrix3X inner_surface_points(const Lattice& lattice, const Matrix3X& x);

/// Diameter (m) of the largest grain that passes through the hole between the three spheres of
/// a triangle: 2 (rho* - r), rho* = largest distance from a point of the triangle to its nearest
/// vertex (the circumradius for an acute triangle). Negative when the spheres overlap the hole shut.
double triangle_gap_diameter(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                             double sphere_radius);

}  // namespace tx::sim::bonded
