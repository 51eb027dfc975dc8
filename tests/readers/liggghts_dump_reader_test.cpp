// LIGGGHTS reference cell (../shared/reference/liggghts/README.md): 500 grains between two mesh
// platens in a rigid faceted cylinder; 5 frames (steps 76000..84000); walls.txt = the forces
// LIGGGHTS' fix mesh/surface/stress printed for each mesh (force BY the grains ON the mesh).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>

#include "core/error.hpp"
#include "readers/lammps_dump_reader.hpp"
#include "readers_test_util.hpp"

using namespace tx;
using namespace tx::readers;
using ::testing::HasSubstr;

namespace {

ReaderOptions cell_opts() {
  ReaderOptions o;
  o.pair_files = {test::sample("liggghts/pairs.local.gz")};
  o.wall_files = {test::sample("liggghts/walls.local.gz")};
  o.wall_normal_force_only = true;  // frictionless walls (README: use force_normal)
  o.timestep = 2e-7;
  return o;
}

std::vector<std::vector<double>> walls_txt() {
  std::vector<std::vector<double>> rows;
  for (const std::string& l : test::lines(test::slurp(test::sample("liggghts/walls.txt")))) {
    if (l.empty() || l[0] == '#') continue;
    std::istringstream s(l);
    std::vector<double> r;
    double v;
    while (s >> v) r.push_back(v);
    rows.push_back(r);
  }
  return rows;
}

Eigen::Vector3d sum_where(const ForceSet& s, std::int64_t other) {
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < s.size(); ++k)
    if (other < 0 || s.other[k] == other) t += s.force.col(static_cast<Eigen::Index>(k));
  return t;
}

}  // namespace

TEST(LiggghtsDumpReader, CountsAndValuesAtKnownRows) {
  LammpsDumpSource src({test::sample("liggghts/atoms.liggghts.gz")}, cell_opts(), DumpFlavor::liggghts);
  EXPECT_EQ(src.meta().producer, "liggghts");
  EXPECT_EQ(src.meta().lateral_boundary, "walls");
  EXPECT_EQ(src.meta().provenance.at("box_flags"), "ff ff ff");
  const std::vector<std::size_t> pairs{1018, 1035, 1035, 1032, 1033}, walls{248, 248, 249, 251, 250};
  std::size_t k = 0;
  while (std::optional<Frame> f = src.next()) {
    EXPECT_EQ(f->step, 76000 + 2000 * static_cast<std::int64_t>(k));
    ASSERT_EQ(f->grains.size(), 500u);
    EXPECT_EQ(f->groups.at(ForceGroup::grain_grain).size(), pairs[k]);
    EXPECT_EQ(f->groups.at(ForceGroup::platen_grain).size() + f->groups.at(ForceGroup::membrane_grain).size(),
              walls[k]);
    EXPECT_FALSE(f->has(ForceGroup::fluid_membrane));
    if (k == 0) {
      // First row (unsorted ids): "381 1 -0.00074342 -0.00458744 0.00080794 ... 0.00080798 5.85513e-06"
      EXPECT_EQ(f->grains.id[0], 381);
      EXPECT_DOUBLE_EQ(f->grains.position(0, 0), -0.00074342);
      EXPECT_DOUBLE_EQ(f->grains.angular_velocity(2, 0), 28.8152);
      EXPECT_DOUBLE_EQ(f->grains.radius(0), 0.00080798);
      EXPECT_DOUBLE_EQ(f->grains.mass(0), 5.85513e-06);
      // First pair row: 381 470, force on 381 = (-0.0929895 -0.160824 0.00359975).
      const ForceSet& c = f->groups.at(ForceGroup::grain_grain);
      EXPECT_EQ(f->grains.id[static_cast<std::size_t>(c.body[0])], 381);
      EXPECT_EQ(f->grains.id[static_cast<std::size_t>(c.other[0])], 470);
      EXPECT_DOUBLE_EQ(c.force(0, 0), -0.0929895);
      EXPECT_NEAR(c.branch(0, 0), 7.24641e-05 - -0.00074342, 1e-15);
      // LIGGGHTS' contact point c = x_i + r_i/(r_i+r_j) (x_j - x_i) (README, checked).
      const double ri = f->grains.radius(c.body[0]), rj = f->grains.radius(c.other[0]);
      Eigen::Vector3d cp = f->grains.position.col(c.body[0]) + ri / (ri + rj) * c.branch.col(0);
      EXPECT_LT((cp - c.point.col(0)).norm(), 2e-8);
    }
    ++k;
  }
  EXPECT_EQ(k, 5u);
}

TEST(LiggghtsDumpReader, PlatenAndMeshForcesMatchWhatLiggghtsPrinted) {
  std::vector<std::vector<double>> w = walls_txt();
  LammpsDumpSource src({test::sample("liggghts/atoms.liggghts.gz")}, cell_opts(), DumpFlavor::liggghts);
  std::size_t k = 0;
  while (std::optional<Frame> f = src.next()) {
    const std::vector<double>& r = w.at(k++);
    ASSERT_EQ(static_cast<double>(f->step), r[0]);
    // Force on the grains = - force of the grains on the mesh.
    Eigen::Vector3d bot = -sum_where(f->groups.at(ForceGroup::platen_grain), 0);
    Eigen::Vector3d top = -sum_where(f->groups.at(ForceGroup::platen_grain), 1);
    Eigen::Vector3d mem = -sum_where(f->groups.at(ForceGroup::membrane_grain), -1);
    EXPECT_NEAR(bot.z(), r[4], 2e-5 * std::fabs(r[4])) << "step " << r[0];
    EXPECT_NEAR(top.z(), r[7], 2e-5 * std::fabs(r[7])) << "step " << r[0];
    EXPECT_NEAR(bot.x(), r[2], 1e-6);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(mem(a), r[8 + a], 2e-4) << "step " << r[0] << " axis " << a;
    // Per-grain balance: pairs + wall normal forces = atom f (README: median 1e-5 N, up to
    // 0.015 N; the raw files give up to 0.112 N at step 78000, checked with numpy).
    Eigen::Matrix3Xd sum = test::pair_force_per_grain(f->groups.at(ForceGroup::grain_grain), f->grains.size());
    for (ForceGroup g : {ForceGroup::platen_grain, ForceGroup::membrane_grain}) {
      const ForceSet& s = f->groups.at(g);
      for (std::size_t c = 0; c < s.size(); ++c) sum.col(s.body[c]) += s.force.col(static_cast<Eigen::Index>(c));
    }
    std::vector<double> res;
    for (Eigen::Index i = 0; i < sum.cols(); ++i) res.push_back((sum.col(i) - f->grain_resultant->col(i)).norm());
    std::nth_element(res.begin(), res.begin() + res.size() / 2, res.end());
    EXPECT_LT(res[res.size() / 2], 5e-5);
    EXPECT_LT(*std::max_element(res.begin(), res.end()), 0.12);
  }
  EXPECT_EQ(k, 5u);
}

TEST(LiggghtsDumpReader, TotalWallForceKeepsTheUnappliedDampingTerm) {
  ReaderOptions o = cell_opts();
  o.wall_normal_force_only = false;
  LammpsDumpSource total({test::sample("liggghts/atoms.liggghts.gz")}, o, DumpFlavor::liggghts);
  LammpsDumpSource normal({test::sample("liggghts/atoms.liggghts.gz")}, cell_opts(), DumpFlavor::liggghts);
  std::optional<Frame> a = total.next(), b = normal.next();
  const ForceSet& ta = a->groups.at(ForceGroup::membrane_grain);
  const ForceSet& tb = b->groups.at(ForceGroup::membrane_grain);
  ASSERT_EQ(ta.size(), tb.size());
  // Normal part along the wall normal is shared; the difference is tangential only.
  double diff = (ta.force - tb.force).cwiseAbs().maxCoeff();
  EXPECT_GT(diff, 0.0);
  // With the total wall force the per-grain balance is off by ~3e-3 N (median), with the
  // normal part by ~1e-5 N: the damping term of the local compute was never applied.
  auto median_residual = [](const Frame& f) {
    Eigen::Matrix3Xd sum = test::pair_force_per_grain(f.groups.at(ForceGroup::grain_grain), f.grains.size());
    for (ForceGroup g : {ForceGroup::platen_grain, ForceGroup::membrane_grain}) {
      const ForceSet& s = f.groups.at(g);
      for (std::size_t c = 0; c < s.size(); ++c) sum.col(s.body[c]) += s.force.col(static_cast<Eigen::Index>(c));
    }
    std::vector<double> r;
    for (Eigen::Index i = 0; i < sum.cols(); ++i) r.push_back((sum.col(i) - f.grain_resultant->col(i)).norm());
    std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
    return r[r.size() / 2];
  };
  EXPECT_GT(median_residual(*a), 100 * median_residual(*b));
  EXPECT_EQ(total.meta().provenance.at("wall_force"), "total");
}

TEST(LiggghtsDumpReader, UnknownMeshIndexNamesTheRowAndTheRoles) {
  ReaderOptions o = cell_opts();
  o.wall_roles = "bottom,lateral";  // mesh 2 (top) has no role
  try {
    LammpsDumpSource src({test::sample("liggghts/atoms.liggghts.gz")}, o, DumpFlavor::liggghts);
    src.next();
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("walls.local.gz:234: column 'c_wgl[7]' (mesh): mesh index 2"));
  }
}

// Issue 15: the platen planes of the cell (for the sample height) from the wall points of the
// platen contacts, and with --platens from LIGGGHTS' own fix print table (walls.txt).
TEST(LiggghtsDumpReader, PlatenPlanesFromWallPointsAndFromThePlatenTable) {
  const std::vector<std::vector<double>> rows = walls_txt();
  {
    LammpsDumpSource src({test::sample("liggghts/atoms.liggghts.gz")}, cell_opts(), DumpFlavor::liggghts);
    EXPECT_THAT(src.meta().provenance.at("platen_positions"), HasSubstr("wall points"));
    std::size_t k = 0;
    while (std::optional<Frame> f = src.next()) {
      ASSERT_TRUE(f->platens) << "step " << f->step;
      EXPECT_NEAR(f->platens->bottom_z, 0.0, 1e-18);
      // the wall points are printed with 6 digits (%g); walls.txt's z_top with 15
      EXPECT_NEAR(f->platens->top_z, rows[k][1], 3e-6 * rows[k][1]) << "step " << f->step;
      // force of the grains on the top platen = minus the group (1) forces of that platen
      EXPECT_NEAR(f->platens->top_force.z(), -sum_where(f->groups.at(ForceGroup::platen_grain), 1).z(), 1e-12);
      ++k;
    }
    EXPECT_EQ(k, 5u);
  }
  ReaderOptions o = cell_opts();
  o.platen_file = test::sample("liggghts/walls.txt");
  LammpsDumpSource src({test::sample("liggghts/atoms.liggghts.gz")}, o, DumpFlavor::liggghts);
  EXPECT_EQ(src.meta().provenance.at("platen_columns"), kPlatenColumns);
  std::size_t k = 0;
  while (std::optional<Frame> f = src.next()) {
    ASSERT_TRUE(f->platens);
    EXPECT_EQ(f->platens->top_z, rows[k][1]);       // from the table, all 15 digits
    EXPECT_NEAR(f->platens->bottom_z, 0.0, 1e-18);  // the table has no zbot: the wall points
    EXPECT_EQ(f->platens->bottom_force.z(), rows[k][4]);
    EXPECT_EQ(f->platens->top_force.z(), rows[k][7]);
    ++k;
  }
  // A table without the frame's step, or with the wrong column count, names the file and step.
  const auto d = test::temp_dir("platens");
  test::write_file(d / "short.txt", "# step z_top\n76000 0.0243703057428123\n");
  o.platen_file = d / "short.txt";
  o.platen_columns = "step ztop";
  LammpsDumpSource s2({test::sample("liggghts/atoms.liggghts.gz")}, o, DumpFlavor::liggghts);
  EXPECT_TRUE(s2.next());
  try {
    s2.next();
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no row for step 78000"));
  }
  o.platen_columns = "step ztop fbz";
  try {
    LammpsDumpSource s3({test::sample("liggghts/atoms.liggghts.gz")}, o, DumpFlavor::liggghts);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("short.txt:2: expected 3 columns"));
  }
  o.platen_columns = "step ztop nonsense";
  EXPECT_THROW(LammpsDumpSource({test::sample("liggghts/atoms.liggghts.gz")}, o, DumpFlavor::liggghts), InputError);
}
