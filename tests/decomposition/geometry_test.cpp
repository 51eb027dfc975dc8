// Sample geometry (issue 3 item 6) and the applied-pressure identity (item 5) on random
// deformed closed membrane meshes.
#include "corrections/geometry.hpp"
#include "corrections/mesh_volume.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "core/error.hpp"
#include "corrections/decomp_frame.hpp"
#include "test_frames.hpp"

namespace tx::corrections {
namespace {

double regular_polygon_area(int n, double r) { return 0.5 * n * r * r * std::sin(2 * std::numbers::pi / n); }

Frame membrane_frame(const MembraneState& m, double z0, double H, double p) {
  Frame f;
  f.membrane = m;
  PlatenState pl;
  pl.bottom_z = z0;
  pl.top_z = z0 + H;
  f.platens = pl;
  // Group (5) built here, independently of fluid_pressure_forces: -p A n at each centroid.
  ForceSet g5;
  for (Eigen::Index t = 0; t < m.facets.cols(); ++t) {
    const Eigen::Vector3d a = m.node_position.col(m.facets(0, t)), b = m.node_position.col(m.facets(1, t)),
                          c = m.node_position.col(m.facets(2, t));
    test::push(g5, -p * 0.5 * (b - a).cross(c - a), (a + b + c) / 3.0, t, -1);
  }
  f.groups[ForceGroup::fluid_membrane] = g5;
  return f;
}

TEST(Geometry, RandomDeformedMeshesAppliedPressureIdentityAndVolume) {
  std::mt19937 rng(20240613);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double p = 60e3;
  int cases = 0;
  double worst_identity = 0, worst_volume = 0;
  for (int c = 0; c < 120; ++c) {
    const int kind = c % 3;  // 0 bulged, 1 necked, 2 irregular
    const int n_theta = 12 + static_cast<int>(u(rng) * 40);
    const int n_rows = 5 + static_cast<int>(u(rng) * 20);
    const double r_end = 0.01 + 0.2 * u(rng);
    const double H = r_end * (1.0 + 3.0 * u(rng));
    const double z0 = (u(rng) - 0.5) * H, cx = (u(rng) - 0.5) * r_end, cy = (u(rng) - 0.5) * r_end;
    test::MeshShape shape;
    if (kind == 0) shape.bulge = 0.02 + 0.25 * u(rng);
    if (kind == 1) shape.bulge = -(0.02 + 0.25 * u(rng));
    if (kind == 2) {
      shape.bulge = 0.2 * (u(rng) - 0.5);
      for (int k = 0; k < 4; ++k)
        shape.modes.push_back({0.05 * u(rng), 1.0 + static_cast<int>(u(rng) * 4),
                               static_cast<double>(static_cast<int>(u(rng) * 5)), 2 * std::numbers::pi * u(rng)});
      shape.jitter = 0.2;
    }
    const MembraneState m = test::hex_tube(n_theta, n_rows, r_end, H, z0, cx, cy, shape, rng);
    const Frame f = membrane_frame(m, z0, H, p);
    RunMeta meta;
    meta.confining_pressure = p;
    const FrameGeometry geo = frame_geometry(f, meta, GeometryOptions{}, "case " + std::to_string(c));
    ASSERT_EQ(geo.volume_method, "membrane_facets");
    ASSERT_EQ(geo.height_method, "platens");
    EXPECT_DOUBLE_EQ(geo.height, H);
    const double a_end = regular_polygon_area(n_theta, r_end);
    EXPECT_NEAR(geo.a_end_bottom, a_end, 1e-12 * a_end);
    EXPECT_NEAR(geo.a_end_top, a_end, 1e-12 * a_end);

    // Divergence-theorem volume, computed here: lateral triangles + the two planar caps
    // (a cap at height z with outward normal +-e_z contributes +-z A / 3).
    double six_v = 0;
    for (Eigen::Index t = 0; t < m.facets.cols(); ++t) {
      const Eigen::Vector3d a = m.node_position.col(m.facets(0, t)), b = m.node_position.col(m.facets(1, t)),
                            cc = m.node_position.col(m.facets(2, t));
      six_v += a.dot(b.cross(cc));
    }
    const double v_div = six_v / 6.0 + a_end * ((z0 + H) - z0) / 3.0;
    EXPECT_NEAR(geo.volume, v_div, 1e-12 * v_div) << "case " << c;
    worst_volume = std::max(worst_volume, std::abs(geo.volume - v_div) / v_div);

    const FrameDecomposition d = decompose_frame(f, meta, geo);
    const Eigen::Matrix3d s5 = d.boundary.at(ForceGroup::fluid_membrane);
    const double zz_closed = p * (1.0 - H * a_end / geo.volume);
    EXPECT_NEAR(d.applied_zz_closed_form, zz_closed, 1e-12 * p);
    Eigen::Matrix3d expect = Eigen::Matrix3d::Zero();
    expect(0, 0) = p;
    expect(1, 1) = p;
    expect(2, 2) = zz_closed;
    const double err = test::rel(s5, expect, p);
    EXPECT_LT(err, 1e-10) << "case " << c << "\n" << s5;
    worst_identity = std::max(worst_identity, err);
    EXPECT_NEAR(d.applied_rad_over_p, 1.0, 1e-10);
    if (kind == 0) {
      EXPECT_GT(s5(2, 2), 0.0);  // bulged (V > H A_end): axial compression, physics notes
    }
    if (kind == 1) {
      EXPECT_LT(s5(2, 2), 0.0);  // necked: axial tension
    }
    ++cases;
  }
  EXPECT_EQ(cases, 120);
  RecordProperty("worst_identity_error", test::sci(worst_identity));
  RecordProperty("worst_volume_error", test::sci(worst_volume));
}

TEST(Geometry, UndeformedHexMeshHasSmallAxialPressureAsInPhysicsNotes) {
  // 40 nodes per row: sigma_zz^app,lat ~ 1e-3 p before any deformation (physics notes).
  std::mt19937 rng(1);
  const double p = 1.0;
  const MembraneState m = test::hex_tube(40, 15, 0.019, 0.076, 0.0, 0.0, 0.0, test::MeshShape{}, rng);
  const Frame f = membrane_frame(m, 0.0, 0.076, p);
  RunMeta meta;
  meta.confining_pressure = p;
  const FrameGeometry geo = frame_geometry(f, meta, GeometryOptions{}, "hex");
  const FrameDecomposition d = decompose_frame(f, meta, geo);
  const double zz = d.boundary.at(ForceGroup::fluid_membrane)(2, 2);
  RecordProperty("sigma_zz_over_p", test::sci(zz));
  EXPECT_GT(std::abs(zz), 1e-4);
  EXPECT_LT(std::abs(zz), 1e-2);
  EXPECT_NEAR(zz, d.applied_zz_closed_form, 1e-12);
}

TEST(Geometry, SectionAreaOfARowIsItsPolygon) {
  std::mt19937 rng(2);
  const int n = 24;
  const MembraneState m = test::hex_tube(n, 5, 0.5, 1.0, 0.0, 0.1, -0.2, test::MeshShape{}, rng);
  // z = 0.5 is exactly row 2; the section is that row's regular polygon.
  EXPECT_NEAR(section_area(m.node_position, m.facets, 0.5), regular_polygon_area(n, 0.5), 1e-14);
  // between rows: inside the circle of the nodes, outside the in-circle of the row polygons
  const double a = section_area(m.node_position, m.facets, 0.3);
  EXPECT_LT(a, std::numbers::pi * 0.25);
  EXPECT_GT(a, std::numbers::pi * std::pow(0.5 * std::cos(std::numbers::pi / n), 2));
}

TEST(Geometry, BondedLatticeSurfaceFromBondsEqualsFacetVolume) {
  std::mt19937 rng(3);
  test::MeshShape shape;
  shape.bulge = 0.1;
  const MembraneState faceted = test::hex_tube(30, 12, 0.02, 0.08, 0.0, 0.0, 0.0, shape, rng);
  MembraneState bonded = faceted;
  bonded.kind = MembraneKind::bonded;
  bonded.bonds = test::mesh_edges(faceted.facets);
  bonded.facets.resize(3, 0);
  bonded.node_radius = Eigen::VectorXd::Constant(bonded.node_position.cols(), 5e-4);
  Frame ff, fb;
  ff.membrane = faceted;
  fb.membrane = bonded;
  const FrameGeometry gf = frame_geometry(ff, RunMeta{}, GeometryOptions{}, "faceted");
  const FrameGeometry gb = frame_geometry(fb, RunMeta{}, GeometryOptions{}, "bonded");
  EXPECT_EQ(gb.volume_method, "bonded_lattice");
  EXPECT_EQ(gb.height_method, "membrane_end_rows");
  EXPECT_NEAR(gb.volume, gf.volume, 1e-14 * gf.volume);
  EXPECT_NEAR(gb.height, 0.08, 1e-15);
  EXPECT_NEAR(gb.radius_mid, gf.radius_mid, 1e-13 * gf.radius_mid);
  EXPECT_GT(gb.radius_mid, 0.02 * 1.05);  // bulged by 10 % at mid height (less on the chords)
  GeometryOptions inner;
  inner.subtract_node_radius = true;
  const FrameGeometry gi = frame_geometry(fb, RunMeta{}, inner, "bonded");
  EXPECT_NEAR(gi.volume, gb.volume - 5e-4 * gb.lateral_area, 1e-15);
}

TEST(Geometry, OpenMeshIsAnInputError) {
  std::mt19937 rng(4);
  MembraneState m = test::hex_tube(16, 6, 0.02, 0.08, 0.0, 0.0, 0.0, test::MeshShape{}, rng);
  // Remove one facet in the middle: a third border loop.
  TriangleIndex holed(3, m.facets.cols() - 1);
  holed << m.facets.leftCols(40), m.facets.rightCols(m.facets.cols() - 41);
  m.facets = holed;
  Frame f;
  f.membrane = m;
  try {
    frame_geometry(f, RunMeta{}, GeometryOptions{}, "run.h5: frame 3");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("run.h5: frame 3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("3 border loops"), std::string::npos) << e.what();
  }
  // CGAL directly on an open mesh.
  try {
    volume_cgal(m.node_position, m.facets, "mesh.h5: /membrane/facets");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not closed"), std::string::npos) << e.what();
  }
}

TEST(Geometry, SelfIntersectingAndInwardMeshesAreInputErrors) {
  std::mt19937 rng(5);
  MembraneState m = test::hex_tube(16, 8, 0.02, 0.08, 0.0, 0.0, 0.0, test::MeshShape{}, rng);
  Frame f;
  f.membrane = m;
  // Push one interior node through the axis to the far side of the tube.
  f.membrane->node_position.col(3 * 16 + 4).head<2>() *= -1.5;
  try {
    frame_geometry(f, RunMeta{}, GeometryOptions{}, "loc");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("self-intersects"), std::string::npos) << e.what();
  }
  Frame g;
  g.membrane = m;
  g.membrane->facets.row(1).swap(g.membrane->facets.row(2));  // inward normals
  try {
    frame_geometry(g, RunMeta{}, GeometryOptions{}, "loc");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("outward"), std::string::npos) << e.what();
  }
}

TEST(Geometry, FluidPressureForcesSumToZeroOnAClosedTubeWithCaps) {
  std::mt19937 rng(6);
  const MembraneState m = test::hex_tube(20, 9, 0.02, 0.08, 0.0, 0.0, 0.0, test::MeshShape{0.1, {}, 0.1}, rng);
  const ForceSet g5 = fluid_pressure_forces(m.node_position, m.facets, 1e5);
  // The lateral forces balance the two cap forces: total = p (A_bottom - A_top) e_z = 0.
  const Eigen::Vector3d total = g5.force.rowwise().sum();
  EXPECT_LT(total.norm(), 1e-9);
  EXPECT_EQ(g5.other.front(), -1);
  const ClosedSurface cs = close_lateral_surface(m.node_position, m.facets, "x");
  EXPECT_NEAR(volume_divergence(cs.vertices, cs.triangles), volume_cgal(cs.vertices, cs.triangles, "x"), 1e-18);
}

TEST(Geometry, FramesWithoutMembraneSayWhichVolumeTheyUse) {
  Frame f = test::cubic_lattice(3, 3, 3, 1e-3, 1, 1, 1);
  f.scalars["sample_volume"] = 2.5e-7;
  FrameGeometry g = frame_geometry(f, RunMeta{}, GeometryOptions{}, "x");
  EXPECT_EQ(g.volume_method, "frame_scalar");
  EXPECT_EQ(g.volume, 2.5e-7);
  EXPECT_TRUE(std::isnan(g.a_end));
  f.scalars.clear();
  RunMeta cyl;
  cyl.lateral_boundary = "rigid_servo_cylinder";
  cyl.initial_diameter = 0.01;
  g = frame_geometry(f, cyl, GeometryOptions{}, "x");
  EXPECT_EQ(g.volume_method, "rigid_cylinder");
  EXPECT_NEAR(g.volume, std::numbers::pi * 0.005 * 0.005 * 0.006, 1e-18);
  // Issue 15: no volume of its own is an error naming the options, never a guess (the convex
  // hull of the grain centres was the silent fallback before).
  try {
    frame_geometry(f, RunMeta{}, GeometryOptions{}, "x");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    for (const char* o : {"--radius", "--diameter", "--volume", "--mesh", "--volume-from hull"})
      EXPECT_NE(std::string(e.what()).find(o), std::string::npos) << e.what();
  }
  GeometryOptions hull;
  hull.sample.convex_hull = true;  // only when asked for, and then said
  g = frame_geometry(f, RunMeta{}, hull, "x");
  EXPECT_EQ(g.volume_method, "grain_convex_hull");
  EXPECT_NE(g.volume_source.find("lower bound"), std::string::npos);
  EXPECT_NEAR(g.volume, 0.004 * 0.004 * 0.004, 1e-18);  // hull of the 3x3x3 centres
}

TEST(Geometry, UserGeometryOverridesAndStatesItsSource) {
  Frame f = test::cubic_lattice(3, 3, 3, 1e-3, 1, 1, 1);  // platens at 0 and 6 mm
  f.scalars["sample_volume"] = 2.5e-7;
  GeometryOptions o;
  o.sample.radius = 5e-3;
  o.sample.radius_label = "--radius 5mm";
  FrameGeometry g = frame_geometry(f, RunMeta{}, o, "x");
  EXPECT_EQ(g.volume_method, "user_radius");
  EXPECT_NEAR(g.volume, std::numbers::pi * 25e-6 * 6e-3, 1e-18);  // pi R^2 H with H from the platens
  EXPECT_EQ(g.height_method, "platens");
  EXPECT_EQ(g.source_volume, 2.5e-7);  // the run's own, for the override note
  EXPECT_NE(g.volume_source.find("--radius 5mm"), std::string::npos);
  o.sample.height = 4e-3;
  o.sample.height_label = "--height 4mm";
  g = frame_geometry(f, RunMeta{}, o, "x");
  EXPECT_EQ(g.height_method, "user_height");
  EXPECT_NEAR(g.volume, std::numbers::pi * 25e-6 * 4e-3, 1e-18);
  o.sample = {};
  o.sample.volume = 3e-7;
  g = frame_geometry(f, RunMeta{}, o, "x");
  EXPECT_EQ(g.volume, 3e-7);
  o.sample.radius = 1e-3;  // two volumes: refused
  EXPECT_THROW(frame_geometry(f, RunMeta{}, o, "x"), InputError);
  // Without platens, membrane or periodic cell there is no height either.
  f.platens.reset();
  o.sample = {};
  try {
    frame_geometry(f, RunMeta{}, o, "x");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--height"), std::string::npos) << e.what();
  }
  f.scalars["sample_height"] = 6e-3;  // a periodic cell's length
  g = frame_geometry(f, RunMeta{}, o, "x");
  EXPECT_EQ(g.height_method, "frame_scalar");
  EXPECT_EQ(g.height, 6e-3);
}

TEST(Geometry, NodeRadiusOffsetsAFacetedMembraneInwards) {
  // A faceted membrane whose nodes have a radius (YADE GridNode/PFacet): the grains' side is
  // the node surface moved in by r, V = V(nodes) - sum r A (YADE's volume_used).
  std::mt19937 rng(7);
  test::MeshShape shape;
  shape.bulge = 0.05;
  MembraneState m = test::hex_tube(24, 13, 0.021, 0.08, 0.0, 0.0, 0.0, shape, rng);
  Frame f;
  f.membrane = m;
  const FrameGeometry centres = frame_geometry(f, RunMeta{}, GeometryOptions{}, "x");
  f.membrane->node_radius = Eigen::VectorXd::Constant(m.node_position.cols(), 1e-3);
  const FrameGeometry inner = frame_geometry(f, RunMeta{}, GeometryOptions{}, "x");
  EXPECT_EQ(inner.volume_method, "membrane_inner_surface");
  EXPECT_NEAR(inner.volume, centres.volume - 1e-3 * centres.lateral_area, 1e-15);
  EXPECT_EQ(inner.pressure_volume, centres.volume);  // the fluid acts on the node surface
  // For a cylinder of node radius 21 mm that is close to pi (R - r)^2 H (hexagonal chords aside).
  EXPECT_NEAR(inner.volume / centres.volume, std::pow(0.020 / 0.021, 2), 0.01);
}

/// A regular n-gon prism tube (radius r, z0..z0+h) as a soup of triangles (3 columns each),
/// inward normals, optionally with a horizontal platen fan at z0 and at z0 + h.
Matrix3X prism_soup(int n, double r, double z0, double h, bool platens) {
  std::vector<Eigen::Vector3d> v;
  auto p = [&](int k, double z) {
    const double t = 2 * std::numbers::pi * (k % n) / n;  // the seam closes exactly
    return Eigen::Vector3d(r * std::cos(t), r * std::sin(t), z);
  };
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d a = p(k, z0), b = p(k + 1, z0), c = p(k + 1, z0 + h), d = p(k, z0 + h);
    for (const Eigen::Vector3d& x : {a, c, b, a, d, c}) v.push_back(x);
    if (platens)
      for (const Eigen::Vector3d& x : {Eigen::Vector3d(0, 0, z0), a, b, Eigen::Vector3d(0, 0, z0 + h), c, d})
        v.push_back(x);
  }
  Matrix3X m(3, static_cast<Eigen::Index>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = v[i];
  return m;
}

TEST(MeshVolume, PrismTubeClosedByThePlatenPlanes) {
  const int n = 24;
  const double r = 0.0055, a_poly = 0.5 * n * r * r * std::sin(2 * std::numbers::pi / n);
  const Matrix3X tube = prism_soup(n, r, 0.0, 0.026, false);
  // Platens at the lower end and inside the tube (the LIGGGHTS cell: mesh 0..26 mm, top at 24.37 mm).
  MeshSample s = mesh_sample(tube, 0.0, 0.0243703, "cell");
  EXPECT_NEAR(s.volume, a_poly * 0.0243703, 1e-12 * s.volume);
  EXPECT_NEAR(s.lateral_area, n * 2 * r * std::sin(std::numbers::pi / n) * 0.0243703, 1e-12 * s.lateral_area);
  EXPECT_NEAR(s.a_end_bottom, a_poly, 1e-12 * a_poly);
  EXPECT_NEAR(s.a_end_top, a_poly, 1e-12 * a_poly);
  // Both planes inside; platen facets in the file (a LIGGGHTS mesh dump) are left out.
  const Matrix3X with_platens = prism_soup(n, r, -0.001, 0.03, true);
  s = mesh_sample(with_platens, 0.002, 0.012, "dump");
  EXPECT_NEAR(s.volume, a_poly * 0.010, 1e-12 * s.volume);
  const auto planes = mesh_platen_planes(with_platens);
  ASSERT_TRUE(planes);
  EXPECT_NEAR(planes->first, -0.001, 1e-15);
  EXPECT_NEAR(planes->second, 0.029, 1e-15);
  EXPECT_FALSE(mesh_platen_planes(tube));
  // A platen beyond the end of the mesh: the mesh does not enclose the sample there.
  try {
    mesh_sample(tube, 0.0, 0.03, "cell");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("above the upper end of the mesh"), std::string::npos) << e.what();
  }
  // Not a tube (one open strip): the two border loops are missing.
  EXPECT_THROW(mesh_sample(tube.leftCols(6 * 5), 0.0, 0.01, "strip"), InputError);
}

TEST(MeshVolume, BulgedMembraneMeshBetweenPlanesMatchesTheClosedSurface) {
  // A bulged hexagonal membrane tube (vertices shared by facets, given as a soup): between its
  // own end rows the clip-free volume equals the closed-surface volume of frame_geometry.
  std::mt19937 rng(11);
  test::MeshShape shape;
  shape.bulge = 0.08;
  const MembraneState m = test::hex_tube(30, 15, 0.019, 0.076, 0.0, 0.0, 0.0, shape, rng);
  Matrix3X soup(3, 3 * m.facets.cols());
  for (Eigen::Index t = 0; t < m.facets.cols(); ++t)
    for (int k = 0; k < 3; ++k) soup.col(3 * t + k) = m.node_position.col(m.facets(k, t));
  Frame f;
  f.membrane = m;
  const FrameGeometry g = frame_geometry(f, RunMeta{}, GeometryOptions{}, "hex");
  const MeshSample s = mesh_sample(soup, 0.0, 0.076, "hex");
  EXPECT_NEAR(s.volume, g.volume, 1e-12 * g.volume);
  EXPECT_NEAR(s.lateral_area, g.lateral_area, 1e-12 * g.lateral_area);
  // Cut at mid height: the lower half of a mirror-symmetric bulge holds about half.
  const MeshSample half = mesh_sample(soup, 0.0, 0.038, "hex");
  EXPECT_NEAR(half.volume / s.volume, 0.5, 0.02);
  // frame_geometry with --mesh and platens takes the same volume.
  Frame grains = test::cubic_lattice(2, 2, 2, 1e-3, 1, 1, 1);
  grains.platens->bottom_z = 0.0;
  grains.platens->top_z = 0.038;
  GeometryOptions o;
  o.sample.mesh = [&](std::int64_t) { return soup; };
  o.sample.mesh_label = "--mesh hex.stl";
  const FrameGeometry gm = frame_geometry(grains, RunMeta{}, o, "x");
  EXPECT_EQ(gm.volume_method, "mesh");
  EXPECT_NEAR(gm.volume, half.volume, 1e-15);
  EXPECT_NE(gm.volume_source.find("--mesh hex.stl"), std::string::npos);
}

}  // namespace
}  // namespace tx::corrections
