#include <unistd.h>
// Slow (about 20 s): the tiny faceted-membrane scene through the DEM driver, consolidated at
// 60 kPa and sheared to 2 % axial strain; checks on every recorded frame: the group-5 identity
// (sigma_rad = p, sigma_zz = p (1 - H A_end / V)), the exact membrane free-body balance, the
// Eq. 5 closure without the resultant on shear frames (< 2 % of p), no inverted facet.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/run_io.hpp"
#include "sim/driver.hpp"

namespace {

Eigen::Matrix3d virial(const tx::ForceSet& g, bool use_branch) {
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
  for (Eigen::Index k = 0; k < g.force.cols(); ++k)
    s += g.force.col(k) * (use_branch ? g.branch.col(k) : g.point.col(k)).transpose();
  return s;
}
double radial(const Eigen::Matrix3d& s) { return 0.5 * (s(0, 0) + s(1, 1)); }

TEST(FacetedScene, ConsolidatesAndShearsWithExactPressureIdentityAndClosure) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("tx_faceted_scene_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path out = dir / "tiny_faceted.h5";
  std::filesystem::remove(out);
  std::filesystem::remove(out.string() + ".partial");
  const tx::sim::Scene scene =
      tx::sim::load_scene(std::string(TX_SOURCE_DIR) + "/sample_data/faceted/tiny_faceted.toml");
  tx::sim::SimulationOptions opt;
  opt.output = out;
  opt.quiet = true;
  const tx::sim::RunSummary sum = tx::sim::run_simulation(scene, opt);
  ASSERT_TRUE(sum.finished);
  EXPECT_NEAR(sum.final_axial_strain, 0.02, 1e-3);

  tx::RunReader run(out);
  int checked = 0, shear = 0;
  double worst_id = 0, worst_exact = 0, worst_qs = 0;
  for (std::size_t k = 0; k < run.frame_count(); ++k) {
    const tx::Frame f = run.frame(k);
    if (!f.membrane || !f.has(tx::ForceGroup::fluid_membrane)) continue;
    const tx::ForceSet& g5 = *f.group(tx::ForceGroup::fluid_membrane);
    const double p = f.scalars.at("confining_pressure");
    if (!(p > 0)) continue;
    const double v = f.scalars.at("membrane_volume"), a_end = f.scalars.at("membrane_end_area");
    const double h = f.platens->top_z - f.platens->bottom_z;
    const Eigen::Matrix3d w5 = virial(g5, false);
    // p applied now may differ from the scene's during the ramp: take it from the forces' sum
    // over the facet areas.
    double area = 0, force = 0;
    for (Eigen::Index c = 0; c < g5.force.cols(); ++c) {
      const auto fi = g5.body[static_cast<std::size_t>(c)];
      const Eigen::Vector3d a = f.membrane->node_position.col(f.membrane->facets(0, fi)),
                            b = f.membrane->node_position.col(f.membrane->facets(1, fi)),
                            cc = f.membrane->node_position.col(f.membrane->facets(2, fi));
      area += 0.5 * (b - a).cross(cc - a).norm();
      force += g5.force.col(c).norm();
    }
    const double p_now = force / area;
    worst_id = std::max(
        {worst_id, std::abs(-radial(w5) / v / p_now - 1), std::abs(-w5(2, 2) / v / p_now - (1 - h * a_end / v))});
    const Eigen::Matrix3d balance = w5 - virial(*f.group(tx::ForceGroup::membrane_grain), false) +
                                    virial(*f.group(tx::ForceGroup::oring), false) -
                                    virial(*f.group(tx::ForceGroup::membrane_internal), true);
    Eigen::Matrix3d wres = Eigen::Matrix3d::Zero();
    for (Eigen::Index c = 0; c < f.membrane_resultant->cols(); ++c)
      wres += f.membrane_resultant->col(c) * f.membrane->node_position.col(c).transpose();
    worst_exact = std::max(worst_exact, (balance - wres).norm() / (p_now * v));
    if (f.stage == tx::Stage::shear) {
      worst_qs = std::max(worst_qs, std::abs(radial(balance)) / (p_now * v));
      ++shear;
    }
    EXPECT_EQ(f.scalars.at("membrane_inverted_facets"), 0) << "frame " << k;
    ++checked;
  }
  std::printf(
      "[faceted scene] %d frames (%d shear): group-5 identity %.1e, exact balance %.1e, Eq. 5 closure "
      "without resultant on shear frames %.2e p; dt %.3g s, membrane dt_crit %.3g s, %.3g s wall\n",
      checked, shear, worst_id, worst_exact, worst_qs, sum.timestep,
      run.frame(run.frame_count() - 1).scalars.at("membrane_dt_crit"), sum.wall_seconds);
  EXPECT_GT(shear, 3);
  EXPECT_LT(worst_id, 1e-9);
  EXPECT_LT(worst_exact, 1e-9);
  EXPECT_LT(worst_qs, 0.02);
  std::filesystem::remove_all(dir);
}

}  // namespace
