// The driver end to end on a tiny scene (a few seconds): stages, frames, groups, balance.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iostream>

#include "core/error.hpp"
#include "core/run_io.hpp"
#include "sim/driver.hpp"

namespace {
using ::testing::HasSubstr;
namespace fs = std::filesystem;

const std::string kTiny = std::string(TX_SOURCE_DIR) + "/sample_data/scenes/tiny_rigid.toml";

fs::path temp_run(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("tx_sim_" + name + "_" + std::to_string(::getpid()) + ".h5");
  fs::remove(p);
  fs::remove(p.string() + ".partial");
  return p;
}

TEST(Driver, PsdHasRequestedD50AndCu) {
  const auto [a, b] = tx::sim::psd_bounds(1.7e-3, 1.34);
  EXPECT_NEAR(0.5 * (a + b), 1.7e-3, 1e-15);
  EXPECT_NEAR((a + 0.6 * (b - a)) / (a + 0.1 * (b - a)), 1.34, 1e-12);
  // mass-weighted median of a large sample is d50 (within sampling noise)
  std::vector<double> d = tx::sim::sample_diameters(1.7e-3, 1.34, 200000, 3);
  std::sort(d.begin(), d.end());
  double total = 0, acc = 0;
  for (double x : d) total += x * x * x;
  double d50 = 0;
  for (double x : d) {
    acc += x * x * x;
    if (acc >= 0.5 * total) { d50 = x; break; }
  }
  EXPECT_NEAR(d50, 1.7e-3, 0.005 * 1.7e-3);
  EXPECT_GE(d.front(), a);
  EXPECT_LE(d.back(), b);
}

TEST(Driver, TimestepAboveCriticalIsRefused) {
  const tx::sim::Scene s = tx::sim::load_scene(kTiny, {"numerics.timestep=5e-6 s"});
  tx::sim::SimulationOptions o;
  o.output = temp_run("dt");
  o.quiet = true;
  try {
    tx::sim::run_simulation(s, o);
    FAIL() << "timestep accepted";
  } catch (const tx::InputError& e) {
    const std::string m = e.what();
    EXPECT_THAT(m, HasSubstr("--set: numerics.timestep = 5e-06 s: above the critical timestep"));
    EXPECT_THAT(m, HasSubstr("set by grain-grain (Rayleigh time of the smallest grain"));
  }
  EXPECT_FALSE(fs::exists(o.output));
  // the critical timestep itself: Rayleigh time of the smallest grain for these materials
  const double rmin = tx::sim::psd_bounds(1.7e-3, 1.34).first / 2;
  const tx::sim::TimestepLimit lim = tx::sim::critical_timestep(s, rmin, 2650 * 4.0 / 3 * M_PI * rmin * rmin * rmin, nullptr);
  EXPECT_NEAR(lim.critical, tx::sim::rayleigh_time(rmin, 2650, 70e9, 0.2), 1e-20);
}

TEST(Driver, TinySceneConsolidatesShearsAndWritesConsistentFrames) {
  const tx::sim::Scene s = tx::sim::load_scene(kTiny);
  tx::sim::SimulationOptions o;
  o.output = temp_run("tiny");
  o.quiet = true;
  const tx::sim::RunSummary r = tx::sim::run_simulation(s, o);
  ASSERT_TRUE(r.finished);
  EXPECT_EQ(r.grains, 150u);
  EXPECT_LT(r.consolidated_pressure_error, 0.01);
  EXPECT_LT(r.consolidated_top_stress_error, 0.01);
  EXPECT_GE(r.final_axial_strain, 0.01);
  EXPECT_LT(r.max_inertial_number, 1e-3);
  tx::RunReader reader(o.output);
  ASSERT_EQ(reader.frame_count(), r.frames);
  EXPECT_EQ(reader.meta().lateral_boundary, "rigid_servo_cylinder");
  EXPECT_FALSE(reader.meta().membrane.has_value());
  int shear_frames = 0;
  for (std::size_t k = 0; k < reader.frame_count(); ++k) {
    const tx::Frame f = reader.frame(k);
    if (f.stage == tx::Stage::shear) ++shear_frames;
    EXPECT_TRUE(f.has(tx::ForceGroup::platen_grain));
    EXPECT_TRUE(f.has(tx::ForceGroup::grain_grain));
    EXPECT_TRUE(f.has(tx::ForceGroup::membrane_grain));
    EXPECT_FALSE(f.has(tx::ForceGroup::oring));  // left out: a wall has no membrane
    EXPECT_FALSE(f.has(tx::ForceGroup::fluid_membrane));
    ASSERT_EQ(f.energy.has_value(), f.stage != tx::Stage::generation);
    ASSERT_TRUE(f.grain_resultant.has_value());
    // every grain's resultant is the sum of the recorded forces on it (groups 1-3)
    tx::Matrix3X sum = tx::Matrix3X::Zero(3, static_cast<Eigen::Index>(f.grains.size()));
    for (const auto& [g, set] : f.groups)
      for (std::size_t c = 0; c < set.size(); ++c) {
        sum.col(set.body[c]) += set.force.col(static_cast<Eigen::Index>(c));
        if (g == tx::ForceGroup::grain_grain) sum.col(set.other[c]) -= set.force.col(static_cast<Eigen::Index>(c));
      }
    const tx::ForceSet& g3 = f.groups.at(tx::ForceGroup::grain_grain);
    const double scale = g3.size() ? g3.force.colwise().norm().maxCoeff() : 1.0;
    EXPECT_LE((sum - *f.grain_resultant).cwiseAbs().maxCoeff(), 1e-9 * scale) << "frame " << k;
  }
  EXPECT_GE(shear_frames, 5);  // every 0.2 % to 1 %
  const tx::Frame last = reader.frame(reader.frame_count() - 1);
  EXPECT_EQ(last.stage, tx::Stage::shear);
  EXPECT_GE(last.scalars.at("axial_strain"), 0.01);
  // energy audit from the start of consolidation: W = dE_el + dE_kin + D (measured 4e-4 of W)
  tx::Frame first;
  for (std::size_t k = 0; k < reader.frame_count(); ++k)
    if ((first = reader.frame(k)).stage == tx::Stage::consolidation) break;
  const tx::EnergyBudget& e0 = *first.energy;
  const tx::EnergyBudget& e1 = *last.energy;
  const double lhs = e1.boundary_work - e0.boundary_work;
  const double rhs = (e1.elastic - e0.elastic) + (e1.kinetic - e0.kinetic) + (e1.dissipated - e0.dissipated);
  std::cout << "energy audit: W " << lhs << " J, dE_el + dE_kin + D " << rhs << " J\n";
  EXPECT_NEAR(lhs, rhs, 0.01 * std::abs(lhs));
  // the shear stage alone, where friction does most of the work: W goes to dissipation
  // (measured 3.8e-4 of W; 17 % before the springs' work was booked as velocity-Verlet does it)
  tx::Frame shear0;
  for (std::size_t k = 0; k < reader.frame_count(); ++k)
    if ((shear0 = reader.frame(k)).stage == tx::Stage::shear) break;
  const tx::EnergyBudget& s0 = *shear0.energy;
  const double w_shear = e1.boundary_work - s0.boundary_work;
  const double rhs_shear = (e1.elastic - s0.elastic) + (e1.kinetic - s0.kinetic) + (e1.dissipated - s0.dissipated);
  std::cout << "shear-stage energy audit: W " << w_shear << " J, dE_el + dE_kin + D " << rhs_shear << " J\n";
  EXPECT_GT(e1.dissipated - s0.dissipated, 0.5 * w_shear);
  EXPECT_NEAR(w_shear, rhs_shear, 0.005 * std::abs(w_shear));
  // platen force recorded equals the sum of group (1) forces on that platen
  double top = 0;
  const tx::ForceSet& g1 = last.groups.at(tx::ForceGroup::platen_grain);
  for (std::size_t c = 0; c < g1.size(); ++c)
    if (g1.other[c] == 1) top -= g1.force(2, static_cast<Eigen::Index>(c));
  EXPECT_NEAR(last.platens->top_force.z(), top, 1e-9 * std::abs(top));
  fs::remove(o.output);
}

}  // namespace

namespace {
const std::string kTinyFaceted = std::string(TX_SOURCE_DIR) + "/sample_data/faceted/tiny_faceted.toml";

TEST(Driver, SoftGrainMembraneContactIsWarnedBeforeTheRun) {
  tx::sim::SimulationOptions o;
  o.output = temp_run("soft_contact");
  o.quiet = true;
  o.max_steps = 1;
  const tx::sim::Scene soft =
      tx::sim::load_scene(kTinyFaceted, {"materials.grain_membrane.youngs_modulus=0.1 MPa", "loading.confining_pressure=60 kPa"});
  const tx::sim::RunSummary s = tx::sim::run_simulation(soft, o);
  const double e_star = tx::sim::effective_youngs(soft.grain_grain.youngs_modulus, soft.grain_grain.poisson_ratio, 0.1e6,
                                                  soft.grain_membrane.poisson_ratio);
  EXPECT_NEAR(s.membrane_overlap_ratio, std::pow(3 * M_PI * 60e3 / (4 * e_star), 2.0 / 3.0), 1e-12);
  EXPECT_GT(s.membrane_overlap_ratio, 1.0);  // the case that lost a grain (docs/results.md)
  bool warned = false;
  for (const auto& w : s.warnings)
    warned |= w.find("squeezed through") != std::string::npos && w.find("materials.grain_membrane.youngs_modulus") != std::string::npos;
  EXPECT_TRUE(warned);
  // the bundled membrane (1.4 MPa at 60 kPa): about 20 % of the radius, no warning
  fs::remove(o.output.string() + ".partial");
  const tx::sim::RunSummary d = tx::sim::run_simulation(tx::sim::load_scene(kTinyFaceted), o);
  EXPECT_GT(d.membrane_overlap_ratio, 0.1);
  EXPECT_LT(d.membrane_overlap_ratio, 0.5);
  for (const auto& w : d.warnings) EXPECT_EQ(w.find("squeezed through"), std::string::npos) << w;
  fs::remove(o.output.string() + ".partial");
}

TEST(Driver, ResumeWithOtherOverridesIsRefusedNamingTheKey) {
  tx::sim::SimulationOptions o;
  o.output = temp_run("resume_sets");
  o.quiet = true;
  o.max_steps = 50;
  (void)tx::sim::run_simulation(tx::sim::load_scene(kTiny), o);
  ASSERT_TRUE(fs::exists(o.output.string() + ".partial"));
  o.resume = true;
  o.max_steps = 100;
  try {
    tx::sim::run_simulation(tx::sim::load_scene(kTiny, {"loading.shear_velocity=0.123 m/s"}), o);
    FAIL() << "resume with another shear velocity accepted";
  } catch (const tx::InputError& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("loading.shear_velocity = "));
    EXPECT_THAT(std::string(e.what()), HasSubstr("0.123"));
  }
  // the same overrides (none) resume
  EXPECT_NO_THROW(tx::sim::run_simulation(tx::sim::load_scene(kTiny), o));
  fs::remove(o.output.string() + ".partial");
}
}  // namespace
