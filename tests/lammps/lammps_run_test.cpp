// Issue 21 with the real LAMMPS (label lammps; skipped when lmp is absent): the exported contact
// law on two spheres against our kernel (static Hertz force, restitution of a head-on collision),
// the platen wall law against Hertz, and tiny_rigid exported, run on 1 and 2 MPI ranks and
// analysed back by `triaxkit analyze DIR` with no options.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <vector>

#include "tests/support/process.hpp"
#include "core/run_io.hpp"
#include "exporters/lammps_contact.hpp"
#include "sim/dem_system.hpp"
#include "sim/contact/hertz_mindlin.hpp"
#include "sim/scene.hpp"

namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace {

const fs::path kSource = TX_SOURCE_DIR;
const std::string kLmp = TX_LMP, kMpirun = TX_MPIRUN;

bool have_lmp() { return !kLmp.empty() && fs::exists(kLmp); }
using tx::test::slurp;
fs::path temp_dir(const std::string& name) { return tx::test::temp_dir("tx_lammps_", name); }

int sh(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// `lmp` on `ranks` MPI ranks in `dir` (root needs --allow-run-as-root; the 2 cores are shared: oversubscribe).
int run_lammps(const fs::path& dir, const std::string& deck, int ranks, const std::string& log) {
  std::string cmd = "cd " + dir.string() + " && ";
  if (ranks > 1) {
    cmd += kMpirun + " --oversubscribe " + (::geteuid() == 0 ? "--allow-run-as-root " : "") + "-np " +
           std::to_string(ranks) + " ";
  }
  cmd += kLmp + " -in " + deck + " -log " + log + " -screen none >/dev/null 2>&1";
  return sh(cmd);
}

/// The number printed after `tag` in a LAMMPS log (`print "TAG value"`).
double logged(const std::string& log, const std::string& tag) {
  std::smatch m;
  // the printed line, not the echo of the print command
  if (!std::regex_search(log, m, std::regex("(^|\\n)" + tag + " ([-+0-9.eE]+)"))) return NAN;
  return std::stod(m[2]);
}

constexpr double kR = 0.85e-3, kRho = 2650;

/// Two equal spheres (radius kR) on the x axis, the grain-grain law of `g`.
std::string two_sphere_deck(const tx::sim::ContactMaterial& g, double distance, double speed, double dt, long steps) {
  std::ostringstream o;
  o << "units si\natom_style sphere\natom_modify map array\nboundary f f f\nnewton off\ncomm_modify vel yes\n"
    << "region box block -0.01 0.01 -0.01 0.01 -0.01 0.01\ncreate_box 1 box\n"
    << "create_atoms 1 single 0 0 0 units box\ncreate_atoms 1 single " << tx::exporters::num(distance)
    << " 0 0 units box\n"
    << "set atom * diameter " << tx::exporters::num(2 * kR) << "\nset atom * density " << kRho << "\n"
    << "pair_style granular\npair_coeff * * " << tx::exporters::pair_coeff_args(g, "test") << "\n"
    << "neighbor 0.0002 bin\nfix 1 all nve/sphere\ntimestep " << tx::exporters::num(dt) << "\n"
    << "velocity all set NULL 0 0 units box\nset atom 1 vx " << tx::exporters::num(speed / 2) << "\nset atom 2 vx "
    << tx::exporters::num(-speed / 2) << "\n"
    << "run 0\nprint \"STATIC_F $(fx[2]:%.17g)\"\n"
    << "run " << steps << "\nprint \"VX1 $(vx[1]:%.17g)\"\nprint \"VX2 $(vx[2]:%.17g)\"\n";
  return o.str();
}

TEST(LammpsLaw, TwoSphereHertzForceAndRestitutionMatchOurKernel) {
  if (!have_lmp()) GTEST_SKIP() << "lmp not installed";
  const fs::path d = temp_dir("law");
  tx::sim::ContactMaterial g;
  g.youngs_modulus = 70e9, g.poisson_ratio = 0.2, g.friction = 0.2, g.restitution = 0.5;
  // static: overlap 1e-6 m (reference/lammps/README: F = 1.00214 N for 1.7 mm spheres)
  const double overlap = 1e-6;
  std::ofstream(d / "static.lmp") << two_sphere_deck(g, 2 * kR - overlap, 0, 1e-9, 0);
  ASSERT_EQ(run_lammps(d, "static.lmp", 1, "static.log"), 0) << slurp(d / "static.log");
  const double e_star = tx::sim::effective_youngs(70e9, 0.2, 70e9, 0.2);
  const double f_ours = tx::sim::hertz_normal_force(e_star, kR / 2, overlap);
  const double f_lmp = logged(slurp(d / "static.log"), "STATIC_F");
  EXPECT_NEAR(f_lmp, f_ours, 1e-12 * f_ours);
  EXPECT_NEAR(f_ours, 1.00214, 5e-6);
  // head-on collision at 0.2 m/s from a gap of 1e-5 m, dt 2e-9 s (contact ~ 6 us)
  const double speed = 0.2, dt = 2e-9, gap = 1e-5;
  const long steps = 60000;
  std::ofstream(d / "collide.lmp") << two_sphere_deck(g, 2 * kR + gap, speed, dt, steps);
  ASSERT_EQ(run_lammps(d, "collide.lmp", 1, "collide.log"), 0) << slurp(d / "collide.log");
  const std::string log = slurp(d / "collide.log");
  const double e_lmp = (logged(log, "VX2") - logged(log, "VX1")) / speed;
  // our kernel, same law, masses, gap and timestep
  tx::sim::DemSystem sys;
  tx::sim::DemSystem::Config c;
  c.grain_grain = c.grain_platen = tx::sim::contact::HertzMindlin::make(70e9, 0.2, 70e9, 0.2, 0.2, 0.5);
  c.skin = 2e-4;
  c.bottom_platen = c.top_platen = false;
  sys.set_config(c);
  tx::Matrix3X x(3, 2);
  x.col(0) = Eigen::Vector3d(0, 0, 0);
  x.col(1) = Eigen::Vector3d(2 * kR + gap, 0, 0);
  Eigen::VectorXd rad(2), m(2);
  rad << kR, kR;
  m.setConstant(kRho * 4.0 / 3.0 * M_PI * kR * kR * kR);
  sys.set_grains(x, rad, m);
  sys.velocity(0, 0) = speed / 2;
  sys.velocity(0, 1) = -speed / 2;
  sys.compute_forces(dt);
  for (long s = 0; s < steps; ++s) {
    sys.kick_drift(dt);
    sys.compute_forces(dt);
    sys.kick(dt);
  }
  const double e_ours = (sys.velocity(0, 1) - sys.velocity(0, 0)) / speed;
  EXPECT_GT(e_ours, 0.5);  // the no-attraction clamp: a bit above e (dem_system_test)
  EXPECT_LT(e_ours, 0.6);
  std::printf("static F: LAMMPS %.12g N, triaxkit %.12g N; restitution: LAMMPS %.6f, triaxkit %.6f\n", f_lmp, f_ours,
              e_lmp, e_ours);
  EXPECT_NEAR(e_lmp, e_ours, 2e-4) << "LAMMPS e = " << e_lmp << ", triaxkit e = " << e_ours;
  fs::remove_all(d);
}

TEST(LammpsLaw, PlatenWallForceIsHertzOfTheGrainPlatenPair) {
  if (!have_lmp()) GTEST_SKIP() << "lmp not installed";
  const fs::path d = temp_dir("wall");
  tx::sim::ContactMaterial g, platen;
  g.youngs_modulus = 70e9, g.poisson_ratio = 0.2, g.friction = 0.2, g.restitution = 0.5;
  platen.youngs_modulus = 210e9, platen.poisson_ratio = 0.3, platen.friction = 0.0, platen.restitution = 0.5;
  const double overlap = 2e-6;
  std::ofstream(d / "wall.lmp")
      << "units si\natom_style sphere\natom_modify map array\nboundary f f f\nnewton off\ncomm_modify vel yes\n"
      << "region box block -0.01 0.01 -0.01 0.01 -0.01 0.01\ncreate_box 1 box\n"
      << "create_atoms 1 single 0 0 " << tx::exporters::num(kR - overlap) << " units box\n"
      << "set atom * diameter " << tx::exporters::num(2 * kR) << "\nset atom * density " << kRho << "\n"
      << "pair_style granular\npair_coeff * * " << tx::exporters::pair_coeff_args(g, "test") << "\n"
      << "fix 1 all nve/sphere\ntimestep 1e-9\nregion rbot plane 0 0 0 0 0 1 side in\n"
      << "fix wb all wall/gran/region " << tx::exporters::wall_args(g, platen, 1.0, false, "k", "test")
      << " region rbot contacts\nrun 0\nprint \"WALL_F $(fz[1]:%.17g)\"\n";
  ASSERT_EQ(run_lammps(d, "wall.lmp", 1, "wall.log"), 0) << slurp(d / "wall.log");
  const double e_star = tx::sim::effective_youngs(70e9, 0.2, 210e9, 0.3);
  const double f_ours = tx::sim::hertz_normal_force(e_star, kR, overlap);
  EXPECT_NEAR(logged(slurp(d / "wall.log"), "WALL_F"), f_ours, 1e-12 * f_ours);
  fs::remove_all(d);
}

/// Column values of an analysis CSV (header names up to the first " [").
struct Csv {
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;
  std::size_t col(const std::string& n) const {
    for (std::size_t k = 0; k < names.size(); ++k)
      if (names[k] == n) return k;
    ADD_FAILURE() << "no column " << n;
    return 0;
  }
};

Csv read_csv(const fs::path& p) {
  Csv c;
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  // split on commas outside brackets (source columns have commas inside [...])
  std::string cur;
  int depth = 0;
  for (char ch : line + ",") {
    if (ch == '[') ++depth;
    if (ch == ']') --depth;
    if (ch == ',' && depth == 0) {
      c.names.push_back(cur.substr(0, cur.find(" [")));
      cur.clear();
    } else {
      cur += ch;
    }
  }
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream s(line);
    std::string f;
    while (std::getline(s, f, ',')) row.push_back(f.empty() ? NAN : std::strtod(f.c_str(), nullptr));
    c.rows.push_back(row);
  }
  return c;
}

struct RankRun {
  double wall_pressure_err = 0, eps_a_end = 0, q_end = 0, max_static_res = 0;
  int shear_frames = 0;
  std::string done_line;
};

/// Runs an exported folder on `ranks` ranks, analyses it, and summarises the shear frames.
RankRun run_and_analyse(const fs::path& dir, int ranks, double p) {
  RankRun r;
  EXPECT_EQ(run_lammps(dir, "in.triaxkit", ranks, "log.lammps"), 0) << slurp(dir / "log.lammps").substr(0, 4000);
  const std::string log = slurp(dir / "log.lammps");
  std::smatch m;
  if (std::regex_search(log, m, std::regex("TRIAXKIT_DONE[^\\n]*"))) r.done_line = m[0];
  const int code = sh("cd " + dir.string() + " && " + std::string(TX_CLI_BINARY) +
                      " analyze . -o analysis.csv >analyze.out 2>analyze.err");
  EXPECT_EQ(code, 0) << slurp(dir / "analyze.err");
  const Csv c = read_csv(dir / "analysis.csv");
  const std::size_t stage = c.col("stage"), eps = c.col("eps_a"), pc = c.col("confining_pressure"),
                    g2 = c.col("sigma_g2_rad"), q = c.col("q_meas"), res = c.col("eq4_static_res_frac");
  for (const auto& row : c.rows) {
    if (row.size() != c.names.size() || row[stage] != 3) continue;
    ++r.shear_frames;
    EXPECT_DOUBLE_EQ(row[pc], p);
    // the lateral stress the grains put on the wall (group 2, our analysis) is the servo's p
    r.wall_pressure_err = std::max(r.wall_pressure_err, std::abs(std::abs(row[g2]) - p) / p);
    r.max_static_res = std::max(r.max_static_res, std::abs(row[res]));
    r.eps_a_end = row[eps];
    r.q_end = row[q];
  }
  return r;
}

TEST(LammpsRun, TinyRigidExportedRunOnOneAndTwoRanksAndAnalysedWithNoOptions) {
  if (!have_lmp()) GTEST_SKIP() << "lmp not installed";
  if (kMpirun.empty()) GTEST_SKIP() << "mpirun not installed";
  const fs::path d = temp_dir("tiny");
  // our own run of tiny_rigid (about 1 s of CPU), whose consolidated state is exported; the
  // generation protocol in LAMMPS is minutes even for 150 grains (its relaxation), so it is
  // exported (tx_exporter_tests) but not run here
  const std::string scene = (kSource / "sample_data/scenes/tiny_rigid.toml").string();
  ASSERT_EQ(sh("cd " + d.string() + " && " + TX_CLI_BINARY + " simulate " + scene +
               " -o run.h5 -q --set loading.target_axial_strain=0.002 2>/dev/null >/dev/null"),
            0);
  // a sheared frame (the last) cannot be exported (its tangential springs): exit 2, one line saying why
  const std::size_t last = tx::RunReader(d / "run.h5").frame_count() - 1;
  ASSERT_EQ(sh("cd " + d.string() + " && " + TX_CLI_BINARY + " export lammps " + scene + " --from run.h5 --frame " +
               std::to_string(last) + " -o sheared 2>sheared.err >/dev/null"),
            2);
  EXPECT_THAT(slurp(d / "sheared.err"), HasSubstr("cannot carry the tangential contact springs"));
  EXPECT_FALSE(fs::exists(d / "sheared"));
  // the consolidated state (the default frame), sheared to 0.2 % in LAMMPS (frames every 0.1 %) to
  // keep the test short
  const std::string set = " --set loading.target_axial_strain=0.002 --set output.every_strain=0.001";
  for (const char* name : {"np1", "np2"})
    ASSERT_EQ(sh("cd " + d.string() + " && " + TX_CLI_BINARY + " export lammps " + scene + " --from run.h5" + set +
                 " -o " + name + " 2>/dev/null >/dev/null"),
              0);
  const tx::sim::Scene s =
      tx::sim::load_scene(scene, {"loading.target_axial_strain=0.002", "output.every_strain=0.001"});
  const RankRun one = run_and_analyse(d / "np1", 1, s.confining_pressure);
  const RankRun two = run_and_analyse(d / "np2", 2, s.confining_pressure);
  for (const RankRun* r : {&one, &two}) {
    EXPECT_THAT(r->done_line, HasSubstr("TRIAXKIT_DONE"));
    EXPECT_GE(r->shear_frames, 3);
    EXPECT_NEAR(r->eps_a_end, 0.002, 1e-4);
    std::printf(
        "%s: %d shear frames, eps_a %.5f, q %.1f Pa, wall pressure within %.2f %% of p, static residual <= %.2f %% of "
        "p\n",
        r == &one ? "1 rank" : "2 ranks", r->shear_frames, r->eps_a_end, r->q_end, 100 * r->wall_pressure_err,
        100 * r->max_static_res);
    EXPECT_LT(r->wall_pressure_err, 0.03);            // servo on the wall force, frames between servo updates
    EXPECT_GT(r->q_end, 0.1 * s.confining_pressure);  // the sample carries a deviator
    EXPECT_LT(r->max_static_res, 0.05);
  }
  // the two decompositions give the same test (to the chaos of a different summation order)
  EXPECT_NEAR(one.q_end, two.q_end, 0.02 * std::abs(one.q_end));
  fs::remove_all(d);
}

}  // namespace
