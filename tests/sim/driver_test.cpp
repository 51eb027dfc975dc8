// The driver end to end on a tiny scene (a few seconds): stages, frames, groups, balance.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <sched.h>
#include <thread>
#include <vector>

#include "core/error.hpp"
#include "core/run_io.hpp"
#include "sim/driver.hpp"
#include "sim/run_estimate.hpp"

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
    if (acc >= 0.5 * total) {
      d50 = x;
      break;
    }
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
  const tx::sim::TimestepLimit lim =
      tx::sim::critical_timestep(s, rmin, 2650 * 4.0 / 3 * M_PI * rmin * rmin * rmin, nullptr);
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
  const tx::sim::Scene soft = tx::sim::load_scene(
      kTinyFaceted, {"materials.grain_membrane.youngs_modulus=0.1 MPa", "loading.confining_pressure=60 kPa"});
  const tx::sim::RunSummary s = tx::sim::run_simulation(soft, o);
  const double e_star = tx::sim::effective_youngs(soft.grain_grain.youngs_modulus, soft.grain_grain.poisson_ratio,
                                                  0.1e6, soft.grain_membrane.poisson_ratio);
  EXPECT_NEAR(s.membrane_overlap_ratio, std::pow(3 * M_PI * 60e3 / (4 * e_star), 2.0 / 3.0), 1e-12);
  EXPECT_GT(s.membrane_overlap_ratio, 1.0);  // the case that lost a grain (docs/results.md)
  bool warned = false;
  for (const auto& w : s.warnings)
    warned |= w.find("squeezed through") != std::string::npos &&
              w.find("materials.grain_membrane.youngs_modulus") != std::string::npos;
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

// Issue 24: a growth that jams before e0 (150 grains cannot reach e0 = 0.5 in this narrow
// container) is unloaded and handed to the consolidation, which reaches p: no endless
// relaxation of a packing that carries nothing.
TEST(Driver, GrowthThatJamsHandsOverToConsolidationAndReachesP) {
  const tx::sim::Scene s = tx::sim::load_scene(kTiny, {"grains.void_ratio=0.5", "loading.target_axial_strain=0.002"});
  tx::sim::SimulationOptions o;
  o.output = temp_run("jam");
  o.quiet = true;
  const tx::sim::RunSummary r = tx::sim::run_simulation(s, o);
  ASSERT_TRUE(r.finished);
  bool jam_warned = false;
  for (const auto& w : r.warnings)
    jam_warned |= w.find("instead of e0 = 0.5 (the packing jammed") != std::string::npos &&
                  w.find("grains.void_ratio") != std::string::npos;
  EXPECT_TRUE(jam_warned);
  EXPECT_GT(r.generation_steps, 0);
  EXPECT_LT(r.generation_steps, 40000);  // measured 13,426
  EXPECT_GT(r.generated_void_ratio, 0.6);
  EXPECT_LT(r.consolidated_pressure_error, 0.01);
  EXPECT_LT(r.consolidated_top_stress_error, 0.01);
  // the consolidation takes the jammed packing at about its void ratio
  tx::RunReader reader(o.output);
  double e_shear = 0;
  for (std::size_t k = 0; k < reader.frame_count() && e_shear == 0; ++k) {
    const tx::Frame f = reader.frame(k);
    if (f.stage == tx::Stage::shear) e_shear = f.scalars.at("void_ratio");
  }
  EXPECT_NEAR(e_shear, r.generated_void_ratio, 0.03);
  fs::remove(o.output);
}

// A loose target (e0 = 0.9, looser than the jam): e0 is reached with the grains apart, and
// generation ends as soon as the stress of the growth rate has gone (nothing to equilibrate);
// the consolidation compresses it to p.
TEST(Driver, LooseE0IsReachedAndTheConsolidationCompressesItToP) {
  const tx::sim::Scene s = tx::sim::load_scene(kTiny, {"grains.void_ratio=0.9", "loading.target_axial_strain=0.002"});
  tx::sim::SimulationOptions o;
  o.output = temp_run("loose");
  o.quiet = true;
  const tx::sim::RunSummary r = tx::sim::run_simulation(s, o);
  ASSERT_TRUE(r.finished);
  for (const auto& w : r.warnings) EXPECT_EQ(w.find("generation"), std::string::npos) << w;
  EXPECT_NEAR(r.generated_void_ratio, 0.9, 1e-9);
  EXPECT_LE(r.generation_steps, s.growth_steps + 5000);  // the full growth rate, a settling window at most
  EXPECT_LT(r.consolidated_pressure_error, 0.01);
  tx::RunReader reader(o.output);
  const tx::Frame last = reader.frame(reader.frame_count() - 1);
  EXPECT_LT(last.scalars.at("void_ratio"), 0.88);  // compacted under p (friction on)
  fs::remove(o.output);
}

// Interrupted during the growth servo and resumed: the same arithmetic as one run.
TEST(Driver, ResumeDuringGenerationContinuesTheSameGrowth) {
  const tx::sim::Scene s = tx::sim::load_scene(kTiny, {"grains.void_ratio=0.5", "output.every_steps=1000"});
  tx::sim::SimulationOptions o;
  o.quiet = true;
  o.max_steps = 9000;  // past the jam probe, into the unloading (jam at 7,500 steps)
  o.output = temp_run("gen_whole");
  (void)tx::sim::run_simulation(s, o);
  tx::sim::SimulationOptions a = o;
  a.output = temp_run("gen_parts");
  a.max_steps = 6500;  // during the probe: resumes from the frame of step 6000
  (void)tx::sim::run_simulation(s, a);
  a.resume = true;
  a.max_steps = 9000;
  (void)tx::sim::run_simulation(s, a);
  tx::RunReader whole(o.output.string() + ".partial"), parts(a.output.string() + ".partial");
  const tx::Frame fw = whole.frame(whole.frame_count() - 1), fp = parts.frame(parts.frame_count() - 1);
  ASSERT_EQ(fw.step, fp.step);
  EXPECT_EQ(fw.stage, tx::Stage::generation);
  EXPECT_EQ((fw.grains.position - fp.grains.position).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((fw.grains.radius - fp.grains.radius).cwiseAbs().maxCoeff(), 0.0);
  fs::remove(o.output.string() + ".partial");
  fs::remove(a.output.string() + ".partial");
}

// A log file gets progress lines: stage, step, strain, rate, elapsed, ETA; one at once in
// each new stage, then every progress_line_seconds (throttled to 2 per second).
TEST(Driver, ProgressLinesWhenStderrIsNotATerminal) {
  if (isatty(2)) GTEST_SKIP() << "stderr is a terminal: the bar is drawn instead";
  tx::sim::SimulationOptions o;
  o.output = temp_run("lines");
  o.progress_line_seconds = 0;  // every progress call instead of every 30 s
  ::testing::internal::CaptureStderr();
  const tx::sim::RunSummary s =
      tx::sim::run_simulation(tx::sim::load_scene(kTiny, {"loading.target_axial_strain=0.002"}), o);
  const std::string err = ::testing::internal::GetCapturedStderr();
  ASSERT_TRUE(s.finished);
  for (const std::string stage : {"generation", "consolidation", "shear"}) {
    const std::size_t at = err.find("progress: " + stage + " step ");
    ASSERT_NE(at, std::string::npos) << stage << " has no progress line:\n" << err;
    const std::string line = err.substr(at, err.find('\n', at) - at);
    EXPECT_THAT(line, HasSubstr(" eps_a ")) << line;
    EXPECT_THAT(line, HasSubstr(" particle-steps/s elapsed ")) << line;
    EXPECT_THAT(line, HasSubstr(" void ratio ")) << line;
  }
  // the shear knows its length: an exact ETA, and its rate is measured (not 0)
  const std::size_t last = err.rfind("progress: shear step ");
  const std::string line = err.substr(last, err.find('\n', last) - last);
  EXPECT_THAT(line, HasSubstr(" ETA ")) << line;
  EXPECT_THAT(line, HasSubstr(" I_max ")) << line;
  EXPECT_THAT(line, ::testing::Not(HasSubstr(" rate 0 "))) << line;
  fs::remove(o.output);
  fs::remove(o.output.string() + ".partial");
}

// The dry run's estimate: the shear's steps are the strain target over the speed and dt, the
// ramp's its time over dt; the warm-up measures a rate and leaves no file behind.
TEST(Driver, RunEstimateCountsTheStagesAndMeasuresARate) {
  const tx::sim::Scene s = tx::sim::load_scene(kTiny);
  tx::sim::SimulationOptions o;
  o.threads = 1;
  const tx::sim::RunEstimate e = tx::sim::estimate_run(s, o, 300);
  EXPECT_EQ(e.warmup_steps, 300);
  EXPECT_GT(e.particle_steps_per_second, 0);
  EXPECT_EQ(e.threads, 1);
  EXPECT_NEAR(e.shear_steps, s.target_axial_strain * s.height / s.shear_velocity / e.dt, 1e-9 * e.shear_steps);
  EXPECT_NEAR(e.ramp_steps, s.ramp_time / e.dt, 1e-9 * e.ramp_steps);
  EXPECT_GT(e.consolidation_steps, e.ramp_steps);
  EXPECT_GT(e.generation_steps, static_cast<double>(s.growth_steps));
  EXPECT_NEAR(e.seconds(), 5 * e.total_steps() * 150 / e.particle_steps_per_second, 1e-9 * e.seconds());
  const fs::path tmp = fs::temp_directory_path() / ("triaxkit_dry_run_" + std::to_string(::getpid()) + ".h5");
  EXPECT_FALSE(fs::exists(tmp.string() + ".partial"));
  EXPECT_FALSE(fs::exists(tmp));
}

/// OMP_NUM_THREADS unset for a test's scope (restored after).
struct NoOmpEnv {
  std::string saved;
  bool had = false;
  NoOmpEnv() {
    if (const char* v = std::getenv("OMP_NUM_THREADS")) {
      had = true;
      saved = v;
    }
    ::unsetenv("OMP_NUM_THREADS");
  }
  ~NoOmpEnv() {
    if (had)
      ::setenv("OMP_NUM_THREADS", saved.c_str(), 1);
    else
      ::unsetenv("OMP_NUM_THREADS");
  }
};

int cores_of_this_process() {
  cpu_set_t set;
  CPU_ZERO(&set);
  return sched_getaffinity(0, sizeof set, &set) == 0 ? CPU_COUNT(&set) : 1;
}

std::string run_and_capture(const tx::sim::Scene& scene, const tx::sim::SimulationOptions& o, tx::sim::RunSummary& s) {
  ::testing::internal::CaptureStderr();
  s = tx::sim::run_simulation(scene, o);
  return ::testing::internal::GetCapturedStderr();
}

// Issue 22: a run started while the machine is busy takes all the cores (the default) and says
// so; it used to count the runnable processes once at start and run serially for hours.
TEST(Driver, RunOnABusyMachineUsesAllCoresAndPrintsTheCount) {
  NoOmpEnv env;
  const int cores = cores_of_this_process();
  std::atomic<bool> stop{false};
  std::vector<std::thread> busy;
  for (int k = 0; k < cores; ++k)
    busy.emplace_back([&stop] {
      volatile double x = 1;
      while (!stop.load(std::memory_order_relaxed)) x = x * 1.0000001 + 1e-9;
    });
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the busy loops are running
  tx::sim::SimulationOptions o;
  o.output = temp_run("busy");
  o.max_steps = 30;
  tx::sim::RunSummary s;
  const std::string err = run_and_capture(tx::sim::load_scene(kTiny), o, s);
  stop = true;
  for (auto& t : busy) t.join();
#ifdef _OPENMP
  EXPECT_EQ(s.threads, cores);
#endif
  EXPECT_EQ(s.threads_source, "all cores");
  EXPECT_THAT(err, HasSubstr("threads: " + std::to_string(s.threads) + " (all cores)\n"));
  fs::remove(o.output.string() + ".partial");
}

#ifdef _OPENMP
// The count's sources in order (--threads, numerics.threads, OMP_NUM_THREADS); a resumed run
// keeps its count, and --threads on resume changes it with a note.
TEST(Driver, ThreadsComeFromTheOptionTheSceneOrTheEnvironmentAndAreKeptOnResume) {
  NoOmpEnv env;
  const tx::sim::Scene scene = tx::sim::load_scene(kTiny);
  tx::sim::SimulationOptions o;
  o.output = temp_run("threads");
  o.max_steps = 20;
  tx::sim::RunSummary s;
  ::setenv("OMP_NUM_THREADS", "3", 1);
  EXPECT_THAT(run_and_capture(scene, o, s), HasSubstr("threads: 3 (OMP_NUM_THREADS)"));
  EXPECT_EQ(s.threads, 3);
  fs::remove(o.output.string() + ".partial");
  EXPECT_THAT(run_and_capture(tx::sim::load_scene(kTiny, {"numerics.threads=2"}), o, s),
              HasSubstr("threads: 2 (numerics.threads)"));
  fs::remove(o.output.string() + ".partial");
  o.threads = 1;
  EXPECT_THAT(run_and_capture(scene, o, s), HasSubstr("threads: 1 (--threads)"));
  ::setenv("OMP_NUM_THREADS", "not-a-count", 1);
  // resumed: the stored count wins over the environment (not even read)
  tx::sim::SimulationOptions r = o;
  r.threads = 0;
  r.resume = true;
  r.max_steps = 40;
  EXPECT_THAT(run_and_capture(scene, r, s), HasSubstr("threads: 1 (kept from the run's start: the same arithmetic)"));
  EXPECT_EQ(s.threads, 1);
  r.threads = 2;
  r.max_steps = 60;
  const std::string err = run_and_capture(scene, r, s);
  EXPECT_THAT(err, HasSubstr("threads: 2 (--threads); the run was started with 1: the force sums change order"));
  EXPECT_EQ(s.threads, 2);
  // a count that is not one is bad input naming the variable
  fs::remove(o.output.string() + ".partial");
  o.threads = 0;
  try {
    (void)tx::sim::run_simulation(scene, o);
    ADD_FAILURE() << "OMP_NUM_THREADS = not-a-count accepted";
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("OMP_NUM_THREADS"));
  }
  fs::remove(o.output.string() + ".partial");
}
#endif

}  // namespace

namespace {

/// Rewrites the run `from` (a .partial) as a run written before the named restart attributes:
/// the driver state as the positional 1 x 15 dataset restart/driver_state of commit fe6445b.
void write_as_positional_restart(const fs::path& from, const fs::path& to) {
  tx::RunReader r(from);
  tx::RunMeta meta = r.meta();
  // nor the scene keys added since (at their defaults in this scene)
  std::istringstream in(meta.provenance.at("scene_canonical"));
  std::string canonical;
  for (std::string line; std::getline(in, line);)
    if (line.rfind("contact.law = ", 0) != 0 && line.find(".normal_stiffness = ") == std::string::npos &&
        line.find(".tangential_stiffness_ratio = ") == std::string::npos)
      canonical += line + "\n";
  meta.provenance["scene_canonical"] = canonical;
  tx::RunWriter w(to, meta);
  for (std::size_t k = 0; k < r.frame_count(); ++k) {
    tx::Frame f = r.frame(k);
    const auto& a = f.restart_attributes;
    Eigen::MatrixXd m(1, 15);
    m << a.at("driver.stage"), a.at("driver.step"), a.at("driver.time"), a.at("driver.stage_step"),
        a.at("driver.stage_time"), a.at("shear.h0"), a.at("shear.next_strain"), a.at("driver.platen_work"),
        a.at("driver.frames"), a.at("driver.boundary"), a.at("driver.threads"), a.at("driver.dt"),
        a.at("generation.growth_stopped"), a.at("consolidation.ramp_from"), a.at("consolidation.membrane_radius");
    f.restart["driver_state"] = m;
    f.restart_attributes.clear();
    w.append(f);
  }
}

TEST(Driver, RestartStateIsNamedAndOldPositionalRestartsStillResume) {
  // Stop the membrane scene in consolidation after the membrane was put on (boundary phase,
  // ramp and the membrane's stress-free radius all in play): generation ends at about step
  // 19,100, the membrane goes on at about 24,000, consolidation ends at about 56,000
  const tx::sim::Scene s = tx::sim::load_scene(kTinyFaceted);
  tx::sim::SimulationOptions o;
  o.quiet = true;
  o.output = temp_run("named");
  o.max_steps = 28500;
  (void)tx::sim::run_simulation(s, o);
  const fs::path named = o.output.string() + ".partial";
  std::size_t frames = 0;
  {
    tx::RunReader r(named);
    frames = r.frame_count();
    ASSERT_GE(frames, 2u);
    const tx::Frame last = r.frame(frames - 1);
    EXPECT_EQ(last.restart.count("driver_state"), 0u);  // no positional state any more
    EXPECT_EQ(last.restart_attributes.at("driver.step"), static_cast<double>(last.step));
    EXPECT_EQ(last.restart_attributes.at("driver.stage"), static_cast<double>(last.stage));
    EXPECT_EQ(last.restart_attributes.at("driver.frames"), static_cast<double>(frames));
    EXPECT_EQ(last.restart_attributes.at("driver.dt"), last.scalars.at("dt"));
    ASSERT_EQ(last.stage, tx::Stage::consolidation);
    ASSERT_TRUE(last.membrane.has_value());
    EXPECT_GT(last.restart_attributes.at("consolidation.membrane_radius"), 0.0);
  }
  // the same run as an old file: positional driver_state, no attributes
  tx::sim::SimulationOptions old = o;
  old.output = temp_run("positional");
  write_as_positional_restart(named, old.output);
  // both resume to the same step; the old file does not know the platen faces the membrane was
  // put on at, so it rebuilds the membrane's stress-free mesh between the platens of its last
  // frame (as runs of that layout did): close, not bitwise, to the named run
  o.resume = old.resume = true;
  o.max_steps = old.max_steps = 30500;
  const tx::sim::RunSummary a = tx::sim::run_simulation(s, o);
  const tx::sim::RunSummary b = tx::sim::run_simulation(s, old);
  EXPECT_EQ(a.steps, 30500);
  EXPECT_EQ(b.steps, a.steps);
  tx::RunReader ra(named), rb(old.output.string() + ".partial");
  ASSERT_GT(ra.frame_count(), frames);
  ASSERT_EQ(rb.frame_count(), ra.frame_count());
  const tx::Frame fa = ra.frame(ra.frame_count() - 1), fb = rb.frame(rb.frame_count() - 1);
  EXPECT_EQ(fa.step, fb.step);
  EXPECT_EQ(fa.stage, fb.stage);
  EXPECT_LT((fa.grains.position - fb.grains.position).cwiseAbs().maxCoeff(), 1e-7);  // m, of a 14 mm sample
  ASSERT_TRUE(fa.membrane.has_value() && fb.membrane.has_value());
  EXPECT_EQ(fa.membrane->node_position.cols(), fb.membrane->node_position.cols());
  EXPECT_LT((fa.membrane->node_position - fb.membrane->node_position).cwiseAbs().maxCoeff(), 2e-6);  // 0.5 um measured
  EXPECT_EQ(fa.restart_attributes.at("driver.boundary"), fb.restart_attributes.at("driver.boundary"));
  EXPECT_EQ(fa.restart_attributes.at("driver.step"), fb.restart_attributes.at("driver.step"));
  EXPECT_EQ(fb.restart_attributes.count("driver.stage"), 1u);  // frames appended after the resume are named
  EXPECT_EQ(fb.restart_attributes.count("consolidation.membrane_top_z"), 0u);  // unknown to the old layout
  EXPECT_GT(fa.restart_attributes.at("consolidation.membrane_top_z"),
            fa.restart_attributes.at("consolidation.membrane_bottom_z"));
  fs::remove(named);
  fs::remove(old.output.string() + ".partial");
}

TEST(Driver, FacetedRunResumedInTheShearRebuildsTheMembraneItWasPutOnWith) {
  // The membrane's stress-free mesh spans the platen faces at put-on; a resume in the shear
  // (platens moved) must rebuild that mesh, not one between the current platens (which gave
  // other membrane forces from the first step after the resume).
  const tx::sim::Scene s = tx::sim::load_scene(kTinyFaceted, {"numerics.threads=1"});
  tx::sim::SimulationOptions full;
  full.quiet = true;
  full.output = temp_run("shear_full");
  full.max_steps = 62000;
  (void)tx::sim::run_simulation(s, full);
  tx::sim::SimulationOptions part = full;
  part.output = temp_run("shear_part");
  part.max_steps = 60000;
  (void)tx::sim::run_simulation(s, part);
  {
    tx::RunReader r(part.output.string() + ".partial");
    ASSERT_EQ(r.frame(r.frame_count() - 1).stage, tx::Stage::shear);  // stopped in the shear
  }
  part.resume = true;
  part.max_steps = 62000;
  (void)tx::sim::run_simulation(s, part);
  tx::RunReader a(full.output.string() + ".partial"), b(part.output.string() + ".partial");
  const tx::Frame fa = a.frame(a.frame_count() - 1), fb = b.frame(b.frame_count() - 1);
  ASSERT_EQ(fa.step, fb.step);
  ASSERT_TRUE(fa.membrane.has_value() && fb.membrane.has_value());
  EXPECT_EQ((fa.membrane->node_position - fb.membrane->node_position).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((fa.grains.position - fb.grains.position).cwiseAbs().maxCoeff(), 0.0);
  fs::remove(full.output.string() + ".partial");
  fs::remove(part.output.string() + ".partial");
}

TEST(Driver, ResumeFromAFrameWithoutDriverStateNamesTheFile) {
  tx::sim::SimulationOptions o;
  o.quiet = true;
  o.output = temp_run("nostate");
  o.max_steps = 10;
  (void)tx::sim::run_simulation(tx::sim::load_scene(kTiny), o);
  const fs::path partial = o.output.string() + ".partial";
  const fs::path stripped = temp_run("nostate_stripped");
  {
    tx::RunReader r(partial);
    tx::RunWriter w(stripped, r.meta());
    tx::Frame f = r.frame(0);
    f.restart_attributes.clear();
    w.append(f);
  }
  tx::sim::SimulationOptions again = o;
  again.output = stripped;
  again.resume = true;
  try {
    (void)tx::sim::run_simulation(tx::sim::load_scene(kTiny), again);
    FAIL() << "resumed without a driver state";
  } catch (const tx::InputError& e) {
    EXPECT_THAT(std::string(e.what()),
                HasSubstr(stripped.string() + ".partial: resume: the last frame has no driver restart state"));
  }
  fs::remove(partial);
  fs::remove(stripped.string() + ".partial");
}

}  // namespace

namespace {
TEST(Driver, ResumeAcceptsKeysAddedSinceAtTheirDefaultOnly) {
  tx::sim::SimulationOptions o;
  o.quiet = true;
  o.output = temp_run("added_keys");
  o.max_steps = 20;
  const tx::sim::Scene s = tx::sim::load_scene(kTiny);
  (void)tx::sim::run_simulation(s, o);
  // the run as if started before contact.law (at its default here) and loading.ramp_time
  // (not at its default: the scene gives 0.5 ms) existed
  auto rewrite = [&](const std::vector<std::string>& drop, const std::string& name) {
    const fs::path to = temp_run(name);
    tx::RunReader r(o.output.string() + ".partial");
    tx::RunMeta meta = r.meta();
    std::istringstream in(meta.provenance.at("scene_canonical"));
    std::string canonical;
    for (std::string line; std::getline(in, line);) {
      bool keep = true;
      for (const std::string& k : drop) keep &= line.rfind(k + " = ", 0) != 0;
      if (keep) canonical += line + "\n";
    }
    meta.provenance["scene_canonical"] = canonical;
    tx::RunWriter w(to, meta);
    for (std::size_t k = 0; k < r.frame_count(); ++k) w.append(r.frame(k));
    return to;
  };
  tx::sim::SimulationOptions a = o, b = o;
  a.output = rewrite({"contact.law"}, "added_default");
  b.output = rewrite({"contact.law", "loading.ramp_time"}, "added_other");
  a.resume = b.resume = true;
  a.max_steps = b.max_steps = 40;
  EXPECT_EQ(tx::sim::run_simulation(s, a).steps, 40);
  try {
    (void)tx::sim::run_simulation(s, b);
    FAIL() << "resumed a run started without loading.ramp_time although the scene sets it";
  } catch (const tx::InputError& e) {
    EXPECT_THAT(
        std::string(e.what()),
        HasSubstr("resume: the run was started with no loading.ramp_time (a key added since: its default 0.002"));
    EXPECT_THAT(std::string(e.what()), HasSubstr("now loading.ramp_time = 0.00050000000000000001"));
  }
  for (const fs::path& p : {o.output, a.output, b.output}) fs::remove(p.string() + ".partial");
}
}  // namespace

namespace {
TEST(Driver, ContactLawIsSelectedByKeyAndItsKeysAreRequired) {
  tx::sim::SimulationOptions o;
  o.quiet = true;
  o.output = temp_run("linear_law");
  o.max_steps = 300;
  try {
    (void)tx::sim::run_simulation(tx::sim::load_scene(kTiny, {"contact.law=linear_spring_dashpot"}), o);
    FAIL() << "linear law without its stiffness accepted";
  } catch (const tx::InputError& e) {
    // the first table the run builds a law for: the grains' (the scene's size and timestep
    // estimate, made before anything is allocated)
    EXPECT_THAT(std::string(e.what()),
                ::testing::StartsWith(kTiny + ": materials.grain_grain.normal_stiffness: required by contact.law = "
                                              "linear_spring_dashpot"));
  }
  EXPECT_THAT(std::string([&] {
                try {
                  (void)tx::sim::load_scene(kTiny, {"contact.law=hooke"});
                } catch (const tx::InputError& e) {
                  return std::string(e.what());
                }
                return std::string("no error");
              }()),
              HasSubstr("--set: contact.law = hooke: must be one of hertz_mindlin|linear_spring_dashpot"));
  const tx::sim::Scene s = tx::sim::load_scene(
      kTiny, {"contact.law=linear_spring_dashpot", "materials.grain_grain.normal_stiffness=1MN/m",
              "materials.grain_platen.normal_stiffness=1.5MN/m", "materials.grain_membrane.normal_stiffness=1.5MN/m"});
  const tx::sim::RunSummary r = tx::sim::run_simulation(s, o);
  EXPECT_EQ(r.steps, 300);
  EXPECT_THAT(r.critical_pair, HasSubstr("2/omega of a pair of smallest grains"));
  // the critical time 2/omega, omega = sqrt(k_n / m*), m* = m_min / 2, or a shorter one
  tx::RunReader reader(o.output.string() + ".partial");
  const tx::Frame f = reader.frame(0);
  const double mmin = f.grains.mass.minCoeff();
  EXPECT_LE(r.critical_timestep, 2 / std::sqrt(1e6 / (mmin / 2)) * (1 + 1e-12));
  EXPECT_NEAR(r.timestep, 0.25 * r.critical_timestep, 1e-12 * r.timestep);
  fs::remove(o.output.string() + ".partial");
}
}  // namespace
