// The size of a scene before anything is allocated (issue 16): the grain count (given or
// derived), too few grains for the sample, and the memory limit, each refused naming the key.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "core/error.hpp"
#include "sim/driver.hpp"
#include "sim/scene.hpp"
#include "sim/scene_estimate.hpp"

namespace {
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

const std::string kTiny = std::string(TX_SOURCE_DIR) + "/sample_data/scenes/tiny_rigid.toml";

TEST(SceneEstimate, DerivedCountIsTheSolidVolumeOverTheMeanGrainVolume) {
  const tx::sim::Scene s = tx::sim::load_scene(kTiny, {"grains.count=0"});
  const tx::sim::SceneEstimate e = tx::sim::estimate_scene(s);
  EXPECT_TRUE(e.derived);
  // closed form: V / (1 + e0) / (pi/6 E[d^3]), E[d^3] = 2 (b - a) / (a^-2 - b^-2) for number pdf ~ d^-3
  const auto [a, b] = tx::sim::psd_bounds(s.d50, s.cu);
  const double ed3 = 2 * (b - a) / (1 / (a * a) - 1 / (b * b));
  const double v = M_PI * s.diameter * s.diameter / 4 * s.height / (1 + s.void_ratio);
  EXPECT_EQ(e.grains, std::round(v / (M_PI / 6 * ed3)));
  EXPECT_DOUBLE_EQ(e.d50_scaled, s.d50 * std::cbrt(v / (M_PI / 6 * ed3) / e.grains));
  EXPECT_EQ(e.membrane_nodes, 0);  // rigid cylinder
  EXPECT_THAT(e.describe(), HasSubstr("grains (derived from the volume)"));
}

TEST(SceneEstimate, GivenCountScalesTheGrainsAndTooFewAreRefused) {
  const tx::sim::Scene s = tx::sim::load_scene(kTiny, {"grains.count=1"});
  const tx::sim::SceneEstimate e = tx::sim::estimate_scene(s);
  EXPECT_FALSE(e.derived);
  EXPECT_EQ(e.grains, 1);
  EXPECT_GT(e.d50_scaled, s.diameter / 1.7);
  // the least count that fits: n_derived (d50 / room)^3
  EXPECT_THAT([&] { tx::sim::check_scene_estimate(s, e, 1e12); },
              ThrowsMessage<tx::InputError>(HasSubstr("--set: grains.count = 1: so few grains must be scaled")));
  const tx::sim::Scene ok = tx::sim::load_scene(kTiny);
  EXPECT_NO_THROW(tx::sim::check_scene_estimate(ok, tx::sim::estimate_scene(ok), 1e12));
}

TEST(SceneEstimate, TheMemoryLimitAppliesToGivenAndDerivedCounts) {
  const tx::sim::Scene big = tx::sim::load_scene(kTiny, {"grains.count=100000000"});
  const tx::sim::SceneEstimate e = tx::sim::estimate_scene(big);
  EXPECT_GT(e.bytes, 1e11);  // about 2 kB a grain
  EXPECT_THAT([&] { tx::sim::check_scene_estimate(big, e, 8e9); },
              ThrowsMessage<tx::InputError>(
                  HasSubstr("grains.count: the run needs about 200 GB, more than the 8 GB of --max-memory")));
  const tx::sim::Scene fine = tx::sim::load_scene(kTiny, {"grains.count=0", "grains.d50=5um"});
  EXPECT_THAT(
      [&] { tx::sim::check_scene_estimate(fine, tx::sim::estimate_scene(fine), 1e15); },
      ThrowsMessage<tx::InputError>(HasSubstr("--set: grains.d50: 6.28e+09 grains, above the 1e+08 the driver takes")));
  EXPECT_GT(tx::sim::available_memory_bytes(), 0);  // /proc/meminfo on Linux
}

TEST(SceneEstimate, TheDriverRefusesBeforeAllocatingAndWritesNothing) {
  const std::filesystem::path out = std::filesystem::temp_directory_path() / "tx_estimate_refused.h5";
  std::filesystem::remove(out.string() + ".partial");
  tx::sim::SimulationOptions o;
  o.output = out;
  o.quiet = true;
  o.max_memory_bytes = 1e6;  // below any scene
  EXPECT_THAT([&] { tx::sim::run_simulation(tx::sim::load_scene(kTiny), o); },
              ThrowsMessage<tx::InputError>(HasSubstr("of --max-memory")));
  EXPECT_FALSE(std::filesystem::exists(out.string() + ".partial"));
}

}  // namespace
