// Slow tests (label slow, not in CI): the default scene, SIGKILL mid-run and --resume.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>

#include "core/run_io.hpp"
#include "sim/driver.hpp"

namespace {
namespace fs = std::filesystem;
const std::string kScenes = std::string(TX_SOURCE_DIR) + "/sample_data/scenes/";

fs::path temp_run(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("tx_slow_" + name + "_" + std::to_string(::getpid()) + ".h5");
  fs::remove(p);
  fs::remove(p.string() + ".partial");
  return p;
}

int run(const std::string& args) {
  const int st = std::system((std::string(TX_SIM_RUNNER) + " " + args + " > /dev/null").c_str());
  if (WIFSIGNALED(st)) return 128 + WTERMSIG(st);
  return WEXITSTATUS(st) >= 128 ? WEXITSTATUS(st) : WEXITSTATUS(st);
}

TEST(SimSlow, DefaultSceneConsolidatesWithinOnePercentAndShearsToTenPercent) {
  // rigid cylinder until the faceted membrane lands (the default is switchable by --set)
  const tx::sim::Scene s = tx::sim::load_scene(kScenes + "default_sand.toml", {"lateral.model=rigid_servo_cylinder"});
  tx::sim::SimulationOptions o;
  o.output = temp_run("default");
  o.quiet = true;
  const tx::sim::RunSummary r = tx::sim::run_simulation(s, o);
  ASSERT_TRUE(r.finished);
  EXPECT_LT(r.consolidated_pressure_error, 0.01);
  EXPECT_LT(r.consolidated_top_stress_error, 0.01);
  EXPECT_GE(r.final_axial_strain, 0.10);
  EXPECT_LT(r.max_inertial_number, 1e-3);
  tx::RunReader reader(o.output);
  EXPECT_EQ(reader.frame_count(), r.frames);
  fs::remove(o.output);
}

TEST(SimSlow, SigkillThenResumeEqualsUninterruptedRun) {
  const std::string scene = kScenes + "tiny_rigid.toml";
  const fs::path a = temp_run("a"), b = temp_run("b");
  ASSERT_EQ(run(scene + " " + a.string()), 0);
  // killed with SIGKILL right after its 6th frame (during consolidation)
  ASSERT_EQ(run(scene + " " + b.string() + " --kill-after-frames 6"), 128 + SIGKILL);
  ASSERT_FALSE(fs::exists(b));
  {
    tx::RunReader partial(b.string() + ".partial");  // every frame written so far reads
    ASSERT_EQ(partial.frame_count(), 6u);
    for (std::size_t k = 0; k < partial.frame_count(); ++k) EXPECT_NO_THROW(partial.frame(k));
  }
  ASSERT_EQ(run(scene + " " + b.string() + " --resume"), 0);
  tx::RunReader ra(a), rb(b);
  ASSERT_EQ(ra.frame_count(), rb.frame_count());
  for (std::size_t k = 0; k < ra.frame_count(); ++k) {
    const tx::Frame fa = ra.frame(k), fb = rb.frame(k);
    ASSERT_EQ(fa.step, fb.step) << k;
    // deterministic for a fixed thread count: bit-identical states
    EXPECT_EQ((fa.grains.position - fb.grains.position).cwiseAbs().maxCoeff(), 0.0) << "frame " << k;
    EXPECT_EQ((fa.grains.velocity - fb.grains.velocity).cwiseAbs().maxCoeff(), 0.0) << "frame " << k;
    EXPECT_EQ(fa.platens->top_force.z(), fb.platens->top_force.z()) << "frame " << k;
  }
  fs::remove(a);
  fs::remove(b);
}

}  // namespace
