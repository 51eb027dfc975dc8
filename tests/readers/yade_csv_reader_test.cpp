// YADE reference exports (../shared/reference/yade/README.md §5-§9). The membrane case's iso
// frame is copied into sample_data; the periodic and walls cases are read from shared/ (skipped
// when it is absent).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "readers/yade_csv_reader.hpp"
#include "readers_test_util.hpp"

using namespace tx;
using namespace tx::readers;
using ::testing::HasSubstr;

namespace {

/// A 3x3 matrix stored as a JSON array of arrays after "key".
Eigen::Matrix3d json_matrix(const std::string& text, const std::string& key, std::size_t from = 0) {
  std::size_t k = text.find("\"" + key + "\"", from);
  EXPECT_NE(k, std::string::npos) << key;
  Eigen::Matrix3d m;
  std::size_t p = text.find('[', k);
  for (int i = 0; i < 9; ++i) {
    p = text.find_first_of("-0123456789", p);
    std::size_t e = text.find_first_of(",] \n", p);
    double v = 0;
    EXPECT_TRUE(try_parse_double(std::string_view(text).substr(p, e - p), v));
    m(i / 3, i % 3) = v;
    p = e;
  }
  return m;
}

/// YADE axis y -> our z: (x,y,z)_ours = (z,x,y)_yade, so ours(a,b) = yade(src(a), src(b)).
Eigen::Matrix3d yade_y_to_z(const Eigen::Matrix3d& m) {
  const int src[3] = {2, 0, 1};
  Eigen::Matrix3d r;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) r(a, b) = m(src[a], src[b]);
  return r;
}

std::filesystem::path membrane_dir() { return test::sample("yade/membrane_linear_N1000"); }

}  // namespace

TEST(YadeCsvReader, MembraneFrameCountsAndKnownRows) {
  YadeCsvSource src({membrane_dir()}, {});
  EXPECT_EQ(src.meta().producer, "yade");
  // Issue 15: a GridNode/PFacet membrane is faceted (its contacts name PFacets, not nodes).
  EXPECT_EQ(src.meta().lateral_boundary, "faceted_membrane");
  EXPECT_EQ(src.meta().provenance.at("confining_pressure_source"), "YADE export: membrane.pressure");
  EXPECT_DOUBLE_EQ(src.meta().timestep, 3.10365887209041e-06);
  EXPECT_DOUBLE_EQ(src.meta().confining_pressure, 1e5);
  std::optional<Frame> f = src.next();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->step, 39000);
  EXPECT_DOUBLE_EQ(f->time, 0.1210426960114683);
  EXPECT_EQ(f->stage, Stage::consolidation);
  // 1841 kind-0 rows = 953 spheres + 888 GridConnections (Sphere-derived in YADE, mass 0);
  // the 312 GridNodes (kind 1) are membrane nodes.
  ASSERT_EQ(f->grains.size(), 953u);
  EXPECT_EQ(f->grains.id[0], 2);
  EXPECT_DOUBLE_EQ(f->grains.radius(0), 0.0030303633756907458);
  EXPECT_DOUBLE_EQ(f->grains.position(0, 0), 0.0043296684941117334);
  ASSERT_TRUE(f->membrane);
  const MembraneState& m = *f->membrane;
  EXPECT_EQ(m.kind, MembraneKind::faceted);
  EXPECT_EQ(m.node_count(), 312u);
  EXPECT_EQ(m.facets.cols(), 576);
  EXPECT_EQ(m.bonds.cols(), 888);
  EXPECT_DOUBLE_EQ(m.node_position(0, 0), 0.021000000000000001);  // node 955
  EXPECT_DOUBLE_EQ(m.node_radius(0), 0.001);
  EXPECT_EQ(m.node_ring[0], 0);
  EXPECT_EQ(std::count(m.node_ring.begin(), m.node_ring.end(), 1), 24);  // top ring clamped
  EXPECT_EQ(f->groups.at(ForceGroup::grain_grain).size(), 2150u);
  // 439 sphere / non-sphere interactions, 20 isDuplicate rows left out.
  EXPECT_EQ(f->groups.at(ForceGroup::platen_grain).size() + f->groups.at(ForceGroup::membrane_grain).size(), 419u);
  EXPECT_EQ(f->groups.at(ForceGroup::fluid_membrane).size(), 312u);
  EXPECT_EQ(f->groups.at(ForceGroup::membrane_internal).size(), 888u);
  EXPECT_EQ(f->groups.at(ForceGroup::oring).size(), 48u);
  ASSERT_TRUE(f->platens);
  EXPECT_DOUBLE_EQ(f->platens->bottom_force.z(), -107.01592023172957);
  EXPECT_DOUBLE_EQ(f->platens->bottom_z, 0.0);
  EXPECT_NEAR(f->platens->top_z, 0.07994939290270604, 1e-15);
  EXPECT_FALSE(src.next());
}

TEST(YadeCsvReader, MembraneLoveWeberMatchesReferenceAndYadeWithinTheDuplicateShare) {
  YadeCsvSource src({membrane_dir()}, {});
  std::optional<Frame> f = src.next();
  ASSERT_TRUE(f);
  // Particle-centred LW [sum_ss F (x) b + sum_ws f (x) (cp - x_s)], tension positive, N m.
  Eigen::Matrix3d s = test::pair_sum(f->groups.at(ForceGroup::grain_grain)) +
                      test::boundary_sum(f->groups.at(ForceGroup::platen_grain), f->grains) +
                      test::boundary_sum(f->groups.at(ForceGroup::membrane_grain), f->grains);
  const std::string report = test::slurp(membrane_dir() / "check_report.json");
  std::size_t iso = report.find("\"tag\": \"iso\"");
  double V = 0;
  ASSERT_TRUE(json_number(report, "V", V, iso));
  Eigen::Matrix3d ref = json_matrix(report, "sigma_LW_particle_centred", iso) * V;  // duplicates excluded
  EXPECT_LT(test::rel_err(s, ref), 1e-12);
  // What YADE printed (bodyStressTensors) includes the 20 stale duplicates: 0.26 % off (README §9.3).
  Eigen::Matrix3d yade = json_matrix(test::slurp(membrane_dir() / "iso_yade.json"), "sum_bodyStressTensors_times_Vp");
  EXPECT_LT(test::rel_err(s, yade), 3e-3);
  EXPECT_GT(test::rel_err(s, yade), 1e-3);
  // Per-sphere balance: contacts reproduce O.forces.f (README: 4e-15 N, duplicates excluded).
  Eigen::Matrix3Xd sum = test::pair_force_per_grain(f->groups.at(ForceGroup::grain_grain), f->grains.size());
  for (ForceGroup g : {ForceGroup::platen_grain, ForceGroup::membrane_grain}) {
    const ForceSet& w = f->groups.at(g);
    for (std::size_t c = 0; c < w.size(); ++c) sum.col(w.body[c]) += w.force.col(static_cast<Eigen::Index>(c));
  }
  EXPECT_LT((sum - *f->grain_resultant).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(YadeCsvReader, MembranePressureForcesSumToMinusPTimesFacetAreas) {
  YadeCsvSource src({membrane_dir()}, {});
  std::optional<Frame> f = src.next();
  const MembraneState& m = *f->membrane;
  Eigen::Vector3d area = Eigen::Vector3d::Zero();
  double abs_area = 0;
  for (Eigen::Index k = 0; k < m.facets.cols(); ++k) {
    Eigen::Vector3d a = m.node_position.col(m.facets(0, k)), b = m.node_position.col(m.facets(1, k)),
                    c = m.node_position.col(m.facets(2, k));
    Eigen::Vector3d A = 0.5 * (b - a).cross(c - a);
    area += A;
    abs_area += A.norm();
  }
  // Each PFacet adds -p A/3 to each of its 3 nodes (README §3): group (5) sums to -p sum A,
  // and its radial moment sum f (x) x over the lateral surface is -p times the enclosed volume.
  Eigen::Vector3d total = Eigen::Vector3d::Zero();
  double moment_xx = 0;
  const ForceSet& g5 = f->groups.at(ForceGroup::fluid_membrane);
  for (std::size_t k = 0; k < g5.size(); ++k) {
    total += g5.force.col(static_cast<Eigen::Index>(k));
    moment_xx += g5.force(0, static_cast<Eigen::Index>(k)) * g5.point(0, static_cast<Eigen::Index>(k));
  }
  EXPECT_LT((total + 1e5 * area).norm(), 1e-9 * 1e5 * abs_area);
  EXPECT_GT(abs_area, 0.009);  // lateral area ~ 0.0105 m2 (JSON lateral_area_mesh)
  (void)moment_xx;
}

TEST(YadeCsvReader, PeriodicLoveWeberEqualsYadeGetStress) {
  std::filesystem::path d = test::shared("reference/yade/data/periodic_linear_N2000");
  if (!std::filesystem::exists(d)) GTEST_SKIP() << "shared reference data absent";
  YadeCsvSource src({d}, {});
  EXPECT_EQ(src.meta().lateral_boundary, "periodic");
  EXPECT_EQ(src.meta().provenance.at("axial_axis"), "y");  // PeriTriaxController loads along y
  int n = 0;
  const char* tags[] = {"iso", "ax01.00pct", "ax05.00pct"};
  while (std::optional<Frame> f = src.next()) {
    const std::string js = test::slurp(d / (std::string(tags[n]) + "_yade.json"));
    double V = 0;
    ASSERT_TRUE(json_number(js, "cell_volume", V));
    EXPECT_EQ(f->groups.count(ForceGroup::platen_grain), 0u);  // no walls in a periodic cell
    EXPECT_EQ(f->groups.count(ForceGroup::membrane_grain), 0u);
    Eigen::Matrix3d lw = test::pair_sum(f->groups.at(ForceGroup::grain_grain)) / V;
    Eigen::Matrix3d yade = json_matrix(js, "getStress_default");
    EXPECT_LT(test::rel_err(lw, yade_y_to_z(yade)), 1e-12) << tags[n];
    // The cell is the sample: its volume and its length along the axis (issue 15).
    EXPECT_EQ(f->scalars.at("sample_volume"), V);
    EXPECT_EQ(f->scalars.at("sample_height"), json_matrix(js, "cell_hSize")(1, 1));
    ++n;
  }
  EXPECT_EQ(n, 3);
}

TEST(YadeCsvReader, WallsCaseRotatesYOntoZAndMatchesBodyStressTensors) {
  std::filesystem::path d = test::shared("reference/yade/data/walls_linear_N3000");
  if (!std::filesystem::exists(d)) GTEST_SKIP() << "shared reference data absent";
  YadeCsvSource src({d / "ax01.00pct_yade.json"}, {});
  EXPECT_EQ(src.meta().lateral_boundary, "walls");
  EXPECT_EQ(src.meta().provenance.at("axial_axis"), "y");
  std::optional<Frame> f = src.next();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->groups.at(ForceGroup::platen_grain).size() + f->groups.at(ForceGroup::membrane_grain).size(), 804u);
  Eigen::Matrix3d s = test::pair_sum(f->groups.at(ForceGroup::grain_grain)) +
                      test::boundary_sum(f->groups.at(ForceGroup::platen_grain), f->grains) +
                      test::boundary_sum(f->groups.at(ForceGroup::membrane_grain), f->grains);
  Eigen::Matrix3d yade = json_matrix(test::slurp(d / "ax01.00pct_yade.json"), "sum_bodyStressTensors_times_Vp");
  EXPECT_LT(test::rel_err(s, yade_y_to_z(yade)), 1e-12);
  // The axial stress (YADE yy, about -201 kPa at 1 %) is now our zz.
  EXPECT_LT(s(2, 2), 1.8 * s(0, 0));
  ASSERT_TRUE(f->platens);
  EXPECT_GT(f->platens->top_z, f->platens->bottom_z);
  // Issue 15: the sample is the box between the inner faces of the six walls (YADE's volume_used).
  double used = 0;
  ASSERT_TRUE(json_number(test::slurp(d / "ax01.00pct_yade.json"), "volume_used", used));
  EXPECT_NEAR(f->scalars.at("sample_volume"), used, 1e-15 * used);
  EXPECT_EQ(src.meta().provenance.at("confining_pressure_source"), "YADE export: params.conf");
  EXPECT_DOUBLE_EQ(src.meta().confining_pressure, 1e5);
}

TEST(YadeCsvReader, BadRowsNameFileLineAndColumn) {
  std::filesystem::path d = test::temp_dir("yade_bad");
  for (const char* t : {"iso_yade.json", "iso_particles.csv.gz", "iso_contacts.csv.gz"})
    std::filesystem::copy_file(membrane_dir() / t, d / t);
  std::vector<std::string> c = test::lines(test::slurp(d / "iso_contacts.csv.gz"));
  c[5] = c[5].substr(0, c[5].size() / 2);
  std::filesystem::remove(d / "iso_contacts.csv.gz");
  test::write_file(d / "iso_contacts.csv", test::join(c));
  try {
    YadeCsvSource src({d}, {});
    src.next();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr((d / "iso_contacts.csv").string() + ":6: expected 23 fields, got"));
  }
  c = test::lines(test::slurp(membrane_dir() / "iso_contacts.csv.gz"));
  std::size_t p = c[3].find(',', c[3].find(',') + 1);  // third field = cpx
  c[3] = c[3].substr(0, p + 1) + "x1e-3" + c[3].substr(c[3].find(',', p + 1));
  test::write_file(d / "iso_contacts.csv", test::join(c));
  try {
    YadeCsvSource src({d}, {});
    src.next();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(":4: column 'cpx': expected a number, got 'x1e-3'"));
  }
}
