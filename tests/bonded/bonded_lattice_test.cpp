// Bonded-sphere lattice: Eq. 1 stiffnesses, the cylinder lattice (counts, no initial overlap,
// closed volume), the gap measure, and the input errors.
#include "sim/bonded/bonded_lattice.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.hpp"

namespace {

using namespace tx::sim::bonded;
using ::testing::HasSubstr;

TEST(BondStiffness, HexagonalMatchesPaperEq1) {
  // E = 1.4 MPa, t = 0.3 mm, nu = 0.3: k_n = E t / (sqrt(3) 0.7), k_s = E t 0.1 / (sqrt(3) 0.91).
  const BondStiffness k = bond_stiffness(1.4e6, 0.3, 0.3e-3, LatticeArrangement::hexagonal);
  EXPECT_NEAR(k.normal, 420.0 / (std::sqrt(3.0) * 0.7), 1e-12);
  EXPECT_NEAR(k.shear, 420.0 * 0.1 / (std::sqrt(3.0) * 0.91), 1e-12);
  EXPECT_NEAR(k.normal, 346.41, 0.01);
  // Equivalent plane-stress constants (dem-physics.md sect. 4): t lam' = sqrt(3)/4 (k_n - k_s),
  // t mu = sqrt(3)/4 (k_n + k_s).
  const double e = 1.4e6, nu = 0.3, t = 0.3e-3;
  EXPECT_NEAR(std::sqrt(3.0) / 4 * (k.normal - k.shear), e * nu * t / (1 - nu * nu), 1e-9);
  EXPECT_NEAR(std::sqrt(3.0) / 4 * (k.normal + k.shear), e * t / (2 * (1 + nu)), 1e-9);
  // nu = 1/3 is the central-force lattice.
  EXPECT_NEAR(bond_stiffness(1.4e6, 1.0 / 3.0, 0.3e-3, LatticeArrangement::hexagonal).shear, 0, 1e-12);
  const BondStiffness sq = bond_stiffness(1.4e6, 0.3, 0.3e-3, LatticeArrangement::square);
  EXPECT_NEAR(sq.normal, 420.0, 1e-12);
  EXPECT_NEAR(sq.shear, 420.0 / 1.3, 1e-12);
}

TEST(BondStiffness, RejectsValuesEq1CannotRepresent) {
  try {
    bond_stiffness(1.4e6, 0.45, 0.3e-3, LatticeArrangement::hexagonal);
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("[membrane]: membrane.poisson_ratio = 0.45"));
    EXPECT_THAT(e.what(), HasSubstr("k_s < 0"));
  }
  EXPECT_THROW(bond_stiffness(-1, 0.3, 0.3e-3, LatticeArrangement::hexagonal), tx::InputError);
  try {
    bond_stiffness(1.4e6, 0.3, 0, LatticeArrangement::hexagonal);
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("thickness = 0 m: must be > 0"));
  }
}

CylinderLatticeSpec sand_spec() {
  CylinderLatticeSpec s;
  s.sample_radius = 0.019;
  s.bottom_z = 0;
  s.top_z = 0.076;
  s.sphere_radius = 0.8e-3;
  return s;
}

TEST(CylinderLattice, SandLatticeHasNoOverlapAndAttachedEndRings) {
  const Lattice l = make_cylinder_lattice(sand_spec());
  // Centres on R + r = 19.8 mm: floor(pi / asin(0.8/19.8)) = 77 per ring; rings 1.40 mm apart.
  EXPECT_EQ(l.per_ring, 77);
  EXPECT_EQ(l.rings, 55);
  EXPECT_EQ(l.size(), 77u * 55u);
  EXPECT_DOUBLE_EQ(l.centre_radius, 0.0198);
  // Every bond at least 2r (no initial overlap); at most 1.5 % longer (near-equilateral).
  EXPECT_GE(l.rest_length.minCoeff(), 1.6e-3 * (1 - 1e-9));
  EXPECT_LE(l.rest_length.maxCoeff(), 1.6e-3 * 1.015);
  // No pair of spheres overlaps at all (bonded or not).
  double dmin = 1;
  for (Eigen::Index i = 0; i < l.position.cols(); ++i)
    for (Eigen::Index j = i + 1; j < l.position.cols(); ++j)
      dmin = std::min(dmin, (l.position.col(i) - l.position.col(j)).norm());
  EXPECT_GE(dmin, 1.6e-3 * (1 - 1e-9));
  // End rings lie in the platen planes.
  int bottom = 0, top = 0;
  for (std::size_t i = 0; i < l.size(); ++i) {
    if (l.ring[i] == 0) {
      ++bottom;
      EXPECT_EQ(l.position(2, static_cast<Eigen::Index>(i)), 0.0);
    }
    if (l.ring[i] == 1) {
      ++top;
      EXPECT_EQ(l.position(2, static_cast<Eigen::Index>(i)), 0.076);
    }
  }
  EXPECT_EQ(bottom, 77);
  EXPECT_EQ(top, 77);
  // Hexagonal: 3 bonds per node minus the in-ring bonds of the two attached rings and the
  // missing row above the top ring: 77 * (3 * 55 - 2 - 2) bonds.
  EXPECT_EQ(l.bonds.cols(), 77 * (3 * 55 - 2 - 2));
  EXPECT_EQ(l.triangles.cols(), 2 * 77 * 54);
  // Tributary areas add up to the lateral area of the triangulated surface (~2 pi R_m H).
  EXPECT_NEAR(l.tributary_area.sum() / (2 * std::numbers::pi * 0.0198 * 0.076), 1, 2e-3);
}

TEST(CylinderLattice, SquareLatticeVolumeIsTheExactPolygonPrism) {
  CylinderLatticeSpec s = sand_spec();
  s.arrangement = LatticeArrangement::square;
  s.bottom_z = 0.01;
  s.top_z = 0.086;
  const Lattice l = make_cylinder_lattice(s);
  // A square lattice of a cylinder is a right prism over the regular n-gon of the rings.
  const double n = l.per_ring, rm = l.centre_radius;
  const double polygon = 0.5 * n * rm * rm * std::sin(2 * std::numbers::pi / n);
  EXPECT_NEAR(ring_polygon_area(l, l.position, 0) / polygon, 1, 1e-13);
  EXPECT_NEAR(enclosed_volume(l, l.position) / (polygon * 0.076), 1, 1e-12);
  // The inner surface (offset by r along vertex normals) of a prism is the prism of radius
  // (rm - r / cos(pi/n)) circumscribing... with vertices moved radially by r.
  const double ri = rm - 0.8e-3;
  const double inner = 0.5 * n * ri * ri * std::sin(2 * std::numbers::pi / n) * 0.076;
  EXPECT_NEAR(enclosed_volume(l, inner_surface_points(l, l.position)) / inner, 1, 1e-12);
}

TEST(CylinderLattice, RejectsOverlappingOrDegenerateLattices) {
  CylinderLatticeSpec s = sand_spec();
  s.per_ring = 100;  // at most 77 fit
  try {
    make_cylinder_lattice(s);
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("nodes_per_layer = 100"));
    EXPECT_THAT(e.what(), HasSubstr("at most 77 fit"));
  }
  s = sand_spec();
  s.rings = 80;
  try {
    make_cylinder_lattice(s);
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("membrane.rings = 80"));
    EXPECT_THAT(e.what(), HasSubstr("at most 55 rings fit"));
  }
  s = sand_spec();
  s.rings = 2;
  EXPECT_THROW(make_cylinder_lattice(s), tx::InputError);
  s = sand_spec();
  s.sphere_radius = -1e-3;
  try {
    make_cylinder_lattice(s);
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("sphere_radius = -0.001 m: must be > 0"));
  }
}

TEST(TriangleGap, MatchesClosedFormsForAcuteRightAndObtuseTriangles) {
  const double r = 1.0;
  // Three touching spheres (equilateral, side 2r): circumradius 2r/sqrt(3), hole 0.155 x side.
  const Eigen::Vector3d a(0, 0, 0), b(2, 0, 0), c(1, std::sqrt(3.0), 0);
  EXPECT_NEAR(triangle_gap_diameter(a, b, c, r), 2 * (2 / std::sqrt(3.0) - 1), 1e-12);
  EXPECT_NEAR(triangle_gap_diameter(a, b, c, r) / 2, (2 / std::sqrt(3.0) - 1), 1e-12);
  EXPECT_NEAR(triangle_gap_diameter(a, b, c, r) / 2 / 2, 0.0773503, 1e-6);  // = 0.155 s / 2
  // Right triangle: the circumcentre is the hypotenuse midpoint.
  const Eigen::Vector3d d(3, 0, 0), e(0, 4, 0);
  EXPECT_NEAR(triangle_gap_diameter(a, d, e, r), 5 - 2 * r, 1e-12);
  // Obtuse (apex (2, 0.5) over the base 0..4): best point on the base 1.0625 from a and the apex.
  const Eigen::Vector3d f(4, 0, 0), g(2, 0.5, 0);
  EXPECT_NEAR(triangle_gap_diameter(a, f, g, 0.5), 2 * (1.0625 - 0.5), 1e-12);
}

}  // namespace
