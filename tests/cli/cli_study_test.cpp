// CLI tests of the commands that run a scene many times: study and calibrate.
#include "tests/cli/cli_support.hpp"

namespace tx::cli {
namespace {

TEST(Cli, StudyTabulatesTimesAndErrorsAgainstTheReference) {
  const fs::path d = temp_dir("study");
  const Result r = run_cli("study " + (kSource / "sample_data/scenes/tiny_rigid.toml").string() +
                               " -o st --vary numerics.timestep_safety=0.1,0.3 --seeds 2",
                           d);
  ASSERT_EQ(r.code, 0) << r.err;
  const Table t = Table::read_csv(d / "st/study.csv");
  // 2 settings + the scene's seed (7) and the next
  ASSERT_EQ(t.rows(), 4u);
  auto at = [&](const char* c, std::size_t i) { return t.find(c)->values[i]; };
  EXPECT_EQ(at("q_deviation", 0), 0.0);  // the reference against itself
  EXPECT_GT(at("q_deviation", 1), 0.0);
  EXPECT_GT(at("wall_time", 0), 0.0);
  EXPECT_NEAR(at("timestep", 1) / at("timestep", 0), 3.0, 1e-9);
  // The shear-stage energy budget of the rigid scene closes (docs/accuracy.md).
  EXPECT_LT(at("energy_error", 0), 5e-3);
  EXPECT_LT(at("energy_error", 1), 5e-3);
  // The other seed is a sample, not a setting: its deviation is the scatter, it has no
  // combined error and is off the front; a setting's combined error counts only the part of
  // its deviation above that scatter, and never less than its energy error.
  EXPECT_GT(at("q_deviation", 3), 0.0);
  EXPECT_TRUE(std::isnan(at("combined_error", 3)));
  EXPECT_EQ(at("pareto", 3), 0.0);
  EXPECT_GE(at("combined_error", 1), std::max(at("q_deviation", 1) - at("q_deviation", 3), at("energy_error", 1)));
  EXPECT_TRUE(fs::exists(d / "st/study_error_vs_time.png"));
  EXPECT_THAT(read_file(d / "st/study.md"), HasSubstr("Sample scatter (1 other seed at the scene's settings"));
  // The front time of the scene's own settings is the median over its seeds (here the mean
  // of two); every key has a front of its own.
  EXPECT_NEAR(at("front_time", 2), 0.5 * (at("wall_time", 2) + at("wall_time", 3)), 1e-9 * at("wall_time", 2));
  EXPECT_EQ(at("front_time", 0), at("wall_time", 0));
  EXPECT_GE(at("pareto", 0) + at("pareto", 1), 1.0);
  // --resume keeps the complete runs of the same scene and settings, with their times ...
  const Result again = run_cli("study " + (kSource / "sample_data/scenes/tiny_rigid.toml").string() +
                                   " -o st --vary numerics.timestep_safety=0.1,0.3 --seeds 2 --resume",
                               d);
  ASSERT_EQ(again.code, 0) << again.err;
  const Table u = Table::read_csv(d / "st/study.csv");
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(u.find("wall_time")->values[i], at("wall_time", i)) << i;
    EXPECT_EQ(u.find("q_deviation")->values[i], at("q_deviation", i)) << i;
  }
  EXPECT_THAT(again.err, HasSubstr("[4/4] seed = 8: "));
  EXPECT_THAT(again.err, HasSubstr("kept from the earlier study"));
  // ... and runs again what another --set changed
  const Result other = run_cli("study " + (kSource / "sample_data/scenes/tiny_rigid.toml").string() +
                                   " -o st --vary numerics.timestep_safety=0.3 --set damping.local=0.2 --resume",
                               d);
  ASSERT_EQ(other.code, 0) << other.err;
  EXPECT_THAT(other.err, Not(HasSubstr("kept from the earlier study")));
  const Result bad =
      run_cli("study " + (kSource / "sample_data/scenes/tiny_rigid.toml").string() + " --vary numerics.nope=1,2", d);
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("numerics.nope"));
}

TEST(Cli, StudyWithSeedsAloneMeasuresTheSampleScatter) {
  const fs::path d = temp_dir("study_seeds");
  const Result r =
      run_cli("study " + (kSource / "sample_data/scenes/tiny_rigid.toml").string() + " -o ss --seeds 2", d);
  ASSERT_EQ(r.code, 0) << r.err;
  const Table t = Table::read_csv(d / "ss/study.csv");
  ASSERT_EQ(t.rows(), 2u);  // the scene's seed (7) and the next, nothing else
  EXPECT_EQ(t.find("q_deviation")->values[0], 0.0);
  EXPECT_GT(t.find("q_deviation")->values[1], 0.0);  // another sample of the same settings
  const std::string md = read_file(d / "ss/study.md");
  EXPECT_THAT(md, HasSubstr("Sample scatter (1 other seed at the scene's settings"));
  // the rigid scene has no membrane: its scatter is absent, not 0 %
  EXPECT_THAT(md, HasSubstr("membrane absent (no membrane)"));
  EXPECT_THAT(md, Not(HasSubstr("membrane 0 %")));
}

TEST(Cli, CalibrateRunsAtTheLabPressureAndResumes) {
  const fs::path d = temp_dir("calibrate");
  const std::string cmd = "calibrate " + (kSource / "sample_data/scenes/tiny_rigid.toml").string() + " -o cal " +
                          kLabArgs +
                          " --vary materials.grain_grain.friction=0.1:0.5 --grid 3 --max-points 3 --seeds 2 --jobs 2 "
                          "--no-verify";
  const Result r = run_cli(cmd, d);
  ASSERT_EQ(r.code, 0) << r.err;
  const Table t = Table::read_csv(d / "cal/calibration.csv");
  ASSERT_EQ(t.rows(), 6u);  // 3 values x 2 seeds
  EXPECT_NEAR(t.find("value")->values[2], 0.3, 1e-12);
  EXPECT_EQ(t.find("seed")->values[1], 8.0);  // the scene's seed 7 and the next
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(t.find("ok")->values[i], 1.0) << i;
    // every run at the lab's cell pressure
    EXPECT_NEAR(RunReader(d / ("cal/run_" + std::to_string(i) + ".h5")).meta().confining_pressure, 100e3, 1e-6) << i;
  }
  const std::string md = read_file(d / "cal/calibration.md");
  EXPECT_THAT(md, HasSubstr("**materials.grain_grain.friction = "));
  EXPECT_THAT(md, HasSubstr("one sample's scatter"));
  EXPECT_THAT(md, HasSubstr("6 runs (6 run now, 0 kept"));
  EXPECT_TRUE(fs::exists(d / "cal/calibration_materials.grain_grain.friction.png"));
  EXPECT_THAT(r.err, HasSubstr("note: the scene runs at the lab's cell pressure, 100 kPa"));
  const Result again = run_cli(cmd + " --resume", d);
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_THAT(read_file(d / "cal/calibration.md"), HasSubstr("6 runs (0 run now, 6 kept"));
  EXPECT_EQ(read_file(d / "cal/calibration.md").substr(0, md.find("## Cost")), md.substr(0, md.find("## Cost")));
  const Result bad = run_cli("calibrate " + (kSource / "sample_data/scenes/tiny_rigid.toml").string() + " " + kLabArgs +
                                 " --vary materials.grain_grain.friction=0.5:0.1",
                             d);
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("--vary: 'materials.grain_grain.friction=0.5:0.1': expected lo < hi"));
}

}  // namespace
}  // namespace tx::cli
