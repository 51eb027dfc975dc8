// Clump shape templates: the CGAL hull, the generator's recipe, the library file and its reader.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>

#include "core/error.hpp"
#include "sim/clump/clump_library.hpp"
#include "sim/clump/polyhedron_hull.hpp"

namespace {
using namespace tx::sim::clump;
using Eigen::Vector3d;

const std::string kLibrary = std::string(TX_SOURCE_DIR) + "/sample_data/clumps/templates.toml";

TEST(ClumpHull, UnitCubeVolumeAreaAndInnerDistance) {
  std::vector<Vector3d> pts;
  for (int i = 0; i < 8; ++i) pts.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  pts.emplace_back(0.5, 0.5, 0.5);  // interior: ignored
  const ConvexPolyhedron c = convex_hull(pts);
  EXPECT_NEAR(c.volume, 1.0, 1e-12);
  EXPECT_NEAR(c.area, 6.0, 1e-12);
  EXPECT_EQ(c.vertices.size(), 8u);
  EXPECT_NEAR(c.inner_distance(Vector3d(0.5, 0.5, 0.5)), 0.5, 1e-12);  // outward normals
  EXPECT_NEAR(c.inner_distance(Vector3d(0.2, 0.5, 0.9)), 0.1, 1e-12);
  EXPECT_LT(c.inner_distance(Vector3d(1.5, 0.5, 0.5)), 0);
  EXPECT_THROW(convex_hull({Vector3d(0, 0, 0), Vector3d(1, 0, 0), Vector3d(0, 1, 0), Vector3d(1, 1, 0)}),
               tx::InputError);
}

TEST(ClumpShape, GeneratorIsDeterministicAndFollowsItsRecipe) {
  ShapeRecipe r;
  r.elongation = 1.5;
  r.flakiness = 1.2;
  r.grid = 20;
  r.max_members = 12;
  r.min_radius_ratio = 0.3;
  r.seed = 7;
  const GeneratedShape a = generate_shape("a", r), b = generate_shape("b", r);
  ASSERT_EQ(a.shape.members.size(), b.shape.members.size());
  for (std::size_t k = 0; k < a.shape.members.size(); ++k)
    EXPECT_EQ(a.shape.members[k].centre, b.shape.members[k].centre);
  EXPECT_LE(a.stats.members, 12);
  EXPECT_GE(a.stats.members, 3);
  EXPECT_NEAR(a.shape.equivalent_diameter(), 1.0, 1e-12);  // scaled to d_eq = 1
  double rmax = 0;
  for (const Member& m : a.shape.members) rmax = std::max(rmax, m.radius);
  EXPECT_GE(a.shape.min_radius(), 0.3 * rmax - 1e-12);
  EXPECT_GT(a.stats.convexity, 0.4);
  EXPECT_LE(a.stats.convexity, 1.0);  // the members are inscribed in the hull
  EXPECT_GT(a.stats.elongation, 1.0);
  r.seed = 8;  // another seed, another shape
  EXPECT_NE(generate_shape("c", r).shape.members[0].centre, a.shape.members[0].centre);
  r.flakiness = 0.5;
  EXPECT_THROW(generate_shape("d", r), tx::InputError);
}

TEST(ClumpLibrary, SampleTemplatesHaveTheirStatedVolumeAndInertia) {
  ASSERT_LT(std::filesystem::file_size(kLibrary), 200u * 1024u);
  const std::vector<LibraryEntry> lib = read_clump_library(kLibrary);
  int sand = 0, ballast = 0;
  for (const LibraryEntry& e : lib) {
    const ClumpTemplate& t = e.shape;
    const int n = static_cast<int>(t.members.size());
    if (t.name.rfind("sand_", 0) == 0 && n >= 10 && n <= 40) ++sand;
    if (t.name.rfind("ballast_", 0) == 0 && n >= 80 && n <= 100) ++ballast;
    ASSERT_TRUE(e.has_stats && e.has_recipe) << t.name;
    EXPECT_EQ(e.stats.members, n) << t.name;
    EXPECT_LT(e.stats.quadrature_error, 2e-5) << t.name;
    EXPECT_NEAR(t.equivalent_diameter(), 1.0, 1e-12) << t.name;
    // recomputed independently of the file (another grid): the stated volume, the centre of
    // mass at the origin and a diagonal inertia tensor equal to the stated principal moments
    const VolumeMoments m = union_moments(t.members, 384);
    EXPECT_NEAR(m.volume, t.volume, 2e-5 * t.volume) << t.name;
    EXPECT_LT((m.first / m.volume).norm(), 2e-5) << t.name;
    EXPECT_LT((inertia_per_density(m) - Eigen::Matrix3d(t.inertia.asDiagonal())).norm(), 2e-5 * t.inertia.norm())
        << t.name;
    // the stated shape statistics are the template's
    const auto [el, fl] = extent_ratios(t);
    EXPECT_NEAR(el, e.stats.elongation, 1e-5) << t.name;
    EXPECT_NEAR(fl, e.stats.flakiness, 1e-5) << t.name;
  }
  EXPECT_EQ(sand, 8);
  EXPECT_EQ(ballast, 3);
}

TEST(ClumpLibrary, TheFileIsWhatItsRecipeMakes) {
  const std::vector<LibraryEntry> lib = read_clump_library(kLibrary);
  const LibraryEntry& e = lib.front();
  const GeneratedShape g = generate_shape(e.shape.name, e.recipe);
  ASSERT_EQ(g.shape.members.size(), e.shape.members.size());
  for (std::size_t k = 0; k < g.shape.members.size(); ++k) {
    EXPECT_LT((g.shape.members[k].centre - e.shape.members[k].centre).norm(), 1e-12) << k;
    EXPECT_NEAR(g.shape.members[k].radius, e.shape.members[k].radius, 1e-12) << k;
  }
}

TEST(ClumpLibrary, WriteReadRoundTripIsExact) {
  const ClumpTemplate t = make_template("pair", {{Vector3d(0, 0, 0), 0.4}, {Vector3d(0.3, 0.1, 0), 0.3}});
  std::ostringstream out;
  write_clump_library(out, {{t, false, false, {}, {}}}, "# test\n");
  const std::vector<LibraryEntry> back = parse_clump_library(out.str(), "rt.toml");
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].shape.volume, t.volume);
  EXPECT_EQ(back[0].shape.inertia, t.inertia);
  EXPECT_EQ(back[0].shape.members[1].centre, t.members[1].centre);
  EXPECT_FALSE(back[0].has_stats);
}

std::string error_of(const std::string& text) {
  try {
    parse_clump_library(text, "bad.toml");
  } catch (const tx::InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(ClumpLibrary, BadInputNamesFileLineAndField) {
  const std::string head =
      "format = \"triaxkit-clumps\"\nversion = 1\nlength_unit = \"d_eq\"\n[[template]]\nname = \"x\"\n";
  const std::string ok = "volume = 0.5\ninertia = [0.04, 0.05, 0.06]\n";
  EXPECT_EQ(error_of(head + ok + "members = [\n [0, 0, 0, 0.5],\n [0.1, 0, 0, -0.2],\n]\n"),
            "bad.toml:10: template[0] 'x'.members[1]: radius must be > 0, all finite (r = -0.200000)");
  EXPECT_NE(error_of(head + ok + "members = [[0, 0, 0, 0.5]]\ncolour = 1\n").find("bad.toml:9: unknown key 'colour'"),
            std::string::npos);
  EXPECT_NE(error_of(head + "volume = 0.5\nmembers = [[0, 0, 0, 0.5]]\n").find("missing 'inertia'"), std::string::npos);
  EXPECT_NE(error_of(head + "volume = 0.5\ninertia = [0.06, 0.05, 0.04]\nmembers = [[0, 0, 0, 0.5]]\n")
                .find("bad.toml:7: template[0] 'x'.inertia: must be positive and ascending"),
            std::string::npos);
  EXPECT_NE(error_of("format = \"triaxkit-clumps\"\nversion = 2\n").find("bad.toml:2: version"), std::string::npos);
  EXPECT_NE(error_of("format = [\n").find("bad.toml:"), std::string::npos);
  EXPECT_THROW(read_clump_library("/nonexistent/clumps.toml"), tx::InputError);
}

}  // namespace
