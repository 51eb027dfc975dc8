// The LAMMPS export without LAMMPS (label unit): the contact-law mapping against the matched
// parameters of ../shared/reference/lammps/README.md, the cylinder curvature factor, the folder
// it writes, and the refusals (exit 2, one line naming what LAMMPS cannot express).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "tests/support/process.hpp"
#include "core/error.hpp"
#include "exporters/lammps_contact.hpp"
#include "sim/contact/hertz_mindlin.hpp"
#include "sim/scene.hpp"

namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace {

const fs::path kSource = TX_SOURCE_DIR;
const fs::path kScenes = kSource / "sample_data/scenes";
using tx::test::Result;
using tx::test::run_cli;
using tx::test::slurp;
fs::path temp_dir(const std::string& name) { return tx::test::temp_dir("tx_export_", name); }

TEST(LammpsContact, TsujiCoefficientOfRestitutionHalfIsTheReferenceDecksNumber) {
  // the reference deck (shared/reference/lammps/README.md) uses 0.36665 for e = 0.5, alpha = 0.4818
  const tx::exporters::LammpsDamping d = tx::exporters::lammps_damping(0.5, "k", "here");
  EXPECT_EQ(d.model, "tsuji");
  EXPECT_NEAR(d.coefficient, 0.36665, 5e-5);
  EXPECT_NEAR(d.alpha, 0.4818, 5e-5);
  EXPECT_NEAR(d.alpha, -std::sqrt(5.0) * tx::sim::restitution_beta(0.5), 1e-15);
  // the inverse reproduces the polynomial to round-off over the whole range
  for (double c : {0.0, 0.01, 0.2, 0.36665, 0.7, 0.99, 1.0})
    EXPECT_NEAR(tx::exporters::tsuji_coefficient(tx::exporters::tsuji_alpha(c)), c, 1e-12) << c;
}

TEST(LammpsContact, RestitutionOutsideTsujiRangeIsRefusedAndOneIsUndamped) {
  EXPECT_EQ(tx::exporters::lammps_damping(1.0, "k", "here").model, "velocity");
  EXPECT_EQ(tx::exporters::lammps_damping(1.0, "k", "here").coefficient, 0.0);
  try {
    tx::exporters::lammps_damping(0.05, "materials.grain_grain.restitution", "scene.toml:12");
    FAIL() << "e = 0.05 is below what damping tsuji reaches";
  } catch (const tx::InputError& e) {
    EXPECT_THAT(std::string(e.what()), HasSubstr("materials.grain_grain.restitution"));
    EXPECT_THAT(std::string(e.what()), HasSubstr("cannot map"));
  }
  EXPECT_THROW(tx::exporters::lammps_damping(0.9999, "k", "here"), tx::InputError);
  EXPECT_NO_THROW(tx::exporters::lammps_damping(0.12, "k", "here"));
  EXPECT_NO_THROW(tx::exporters::lammps_damping(0.9995, "k", "here"));
}

TEST(LammpsContact, PairCoeffCarriesTheMatchedParameters) {
  tx::sim::ContactMaterial g;
  g.youngs_modulus = 70e9, g.poisson_ratio = 0.2, g.friction = 0.2, g.restitution = 0.5;
  const std::string a = tx::exporters::pair_coeff_args(g, "here");
  // hertz/material E c nu; mindlin k_t = 8 G*, x_gamma_t = sqrt(4 G*/E*) = 0.9428 (reference README)
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      a, m,
      std::regex(
          R"(^hertz/material 70000000000 (\S+) 0.2 tangential mindlin (\S+) (\S+) 0.2 damping tsuji limit_damping$)")))
      << a;
  EXPECT_NEAR(std::stod(m[1]), 0.36665, 5e-5);
  const double gs = tx::sim::effective_shear(70e9, 0.2, 70e9, 0.2),
               es = tx::sim::effective_youngs(70e9, 0.2, 70e9, 0.2);
  EXPECT_DOUBLE_EQ(std::stod(m[2]), 8 * gs);
  EXPECT_NEAR(std::stod(m[3]), 0.9428, 5e-5);
  EXPECT_NEAR(es, 36.46e9, 0.01e9);
  g.friction = 0;
  EXPECT_THAT(tx::exporters::pair_coeff_args(g, "here"), HasSubstr("tangential linear_nohistory 0 0"));
}

TEST(LammpsContact, CylinderCurvatureFactorIsMinimaxOverTheGrainSizes) {
  const double big_r = 3.7e-3, rmin = 0.7e-3, rmax = 0.95e-3;
  const tx::exporters::CurvatureFactor c = tx::exporters::cylinder_curvature_factor(big_r, rmin, rmax);
  auto err = [&](double r) {  // relative error of f sqrt(R_eff) against sqrt(R*)
    const double r_eff = 2 * r * big_r / (2 * big_r - r), r_star = r * big_r / (big_r - r);
    return c.factor * std::sqrt(r_eff / r_star) - 1;
  };
  // equal and opposite at the two ends, smaller inside
  EXPECT_NEAR(err(rmin), -err(rmax), 1e-12);
  EXPECT_NEAR(std::max(std::abs(err(rmin)), std::abs(err(rmax))), c.max_error, 1e-12);
  for (double r = rmin; r <= rmax; r += 0.01e-3) EXPECT_LE(std::abs(err(r)), c.max_error + 1e-12) << r;
  EXPECT_GT(c.factor, 1.0);
}

// A run's metadata holds its first timestep; after a jammed generation the driver runs on with a
// smaller one, which the frames carry (scalar dt). The deck takes the frame's.
TEST(LammpsExportCli, FromARunTheDeckTakesTheFramesTimestepNotTheRunsFirst) {
  const fs::path d = temp_dir("dt");
  Result r = run_cli("simulate " + (kScenes / "tiny_rigid.toml").string() + " -o tiny.h5 -q", d);
  ASSERT_EQ(r.code, 0) << r.err;
  double first = 0;
  {  // make the run's first timestep differ from the frames' (as after a jam)
    const hid_t f = H5Fopen((d / "tiny.h5").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    const hid_t meta = H5Oopen(f, "/meta", H5P_DEFAULT);
    ASSERT_GE(meta, 0);
    const hid_t a = H5Aopen(meta, "timestep", H5P_DEFAULT);
    ASSERT_GE(a, 0);
    ASSERT_GE(H5Aread(a, H5T_NATIVE_DOUBLE, &first), 0);
    const double coarser = 1.25 * first;
    ASSERT_GE(H5Awrite(a, H5T_NATIVE_DOUBLE, &coarser), 0);
    H5Aclose(a);
    H5Oclose(meta);
    H5Fclose(f);
  }
  r = run_cli("export lammps " + (kScenes / "tiny_rigid.toml").string() + " --from tiny.h5 --frame 2 -o lmp", d);
  ASSERT_EQ(r.code, 0) << r.err;
  std::smatch m;
  const std::string deck = slurp(d / "lmp/in.triaxkit");
  ASSERT_TRUE(std::regex_search(deck, m, std::regex("\nvariable dt +equal ([0-9.eE+-]+)")));
  EXPECT_NEAR(std::stod(m[1]), first, 1e-12 * first);  // the frames' dt, not 1.25 x
  fs::remove_all(d);
}

TEST(LammpsExportCli, TinyRigidFolderHasDeckDataReadmeAndMetadata) {
  const fs::path d = temp_dir("tiny");
  Result r = run_cli("export lammps " + (kScenes / "tiny_rigid.toml").string() + " -o lmp", d);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"in.triaxkit", "grains.data", "README.md", "scene.toml", "triaxkit-lammps.toml"})
    EXPECT_TRUE(fs::exists(d / "lmp" / f)) << f;
  EXPECT_TRUE(fs::is_directory(d / "lmp/out"));
  const std::string data = slurp(d / "lmp/grains.data");
  EXPECT_THAT(data, HasSubstr("\n153 atoms\n"));  // 150 grains + 3 servo atoms
  const std::string deck = slurp(d / "lmp/in.triaxkit");
  EXPECT_THAT(deck, HasSubstr("pair_style      granular"));
  EXPECT_THAT(deck, HasSubstr("wall/gran/region"));
  EXPECT_THAT(deck, HasSubstr("TRIAXKIT_DONE"));
  EXPECT_THAT(slurp(d / "lmp/README.md"), HasSubstr("mpirun -np 2 lmp -in in.triaxkit"));
  // the scene as exported parses back to the same canonical scene
  const tx::sim::Scene a = tx::sim::load_scene(kScenes / "tiny_rigid.toml"),
                       b = tx::sim::load_scene(d / "lmp/scene.toml");
  EXPECT_EQ(a.canonical, b.canonical);
  // an existing folder is not replaced without --overwrite, and stays intact
  const std::string before = slurp(d / "lmp/in.triaxkit");
  r = run_cli(
      "export lammps " + (kScenes / "tiny_rigid.toml").string() + " -o lmp --set loading.confining_pressure=100kPa", d);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("--overwrite"));
  EXPECT_EQ(slurp(d / "lmp/in.triaxkit"), before);
  r = run_cli("export lammps " + (kScenes / "tiny_rigid.toml").string() +
                  " -o lmp --overwrite --set loading.confining_pressure=100kPa",
              d);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::regex_search(slurp(d / "lmp/in.triaxkit"), std::regex("\nvariable p +equal 100000 ")));
  fs::remove_all(d);
}

// The deck's cheap control: the servo evaluated once per time constant of the faster servo
// (1/gain steps), the damping kicked once per critical timestep, at most N alpha < 1 per kick.
TEST(LammpsExportCli, DeckUpdatesServoOncePerTimeConstantAndDampsOncePerCriticalTimestep) {
  const fs::path d = temp_dir("intervals");
  const Result r = run_cli("export lammps " + (kScenes / "tiny_rigid.toml").string() +
                               " -o lmp --set loading.platen_servo_gain=0.05 --set lateral.servo_gain=0.25"
                               " --set numerics.timestep_safety=0.2",
                           d);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string deck = slurp(d / "lmp/in.triaxkit");
  EXPECT_TRUE(std::regex_search(deck, std::regex("\nvariable servo_every +index 4 ")));  // 1/0.25, the faster servo
  EXPECT_TRUE(std::regex_search(deck, std::regex("\nvariable damp_every +index 5 ")));   // 1/0.2 steps per t_crit
  EXPECT_THAT(deck, HasSubstr("fix             sv all store/state ${servo_every} v_sv_w v_sv_t"));
  EXPECT_THAT(deck, HasSubstr("variable gN_p           equal $(1-(1-v_gain_p)^v_servo_every)"));
  // generation (alpha 0.3): at most 3 steps per kick; consolidation and shear (alpha 0.1): at most 9
  const std::size_t growth = deck.find("run             ${growth_steps}");
  ASSERT_NE(growth, std::string::npos);
  EXPECT_THAT(deck.substr(0, growth), HasSubstr("(v_damp_every<=3)"));
  EXPECT_THAT(deck.substr(growth), HasSubstr("(v_damp_every<=9)"));
  EXPECT_THAT(deck, HasSubstr("addforce v_dfx v_dfy v_dfz every ${dmp_n}"));
  EXPECT_THAT(deck, HasSubstr("variable        dfx atom -v_alpha*v_dmp_n*abs(fx)*((vx>0)-(vx<0))"));
  EXPECT_THAT(slurp(d / "lmp/README.md"), HasSubstr("servo velocities updated every 4 steps"));
  fs::remove_all(d);
}

TEST(LammpsExportCli, FacetedMembraneIsRefusedWithOneLineSayingWhy) {
  const fs::path d = temp_dir("faceted");
  const Result r = run_cli("export lammps " + (kScenes / "default_sand.toml").string() + " -o lmp", d);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("faceted"));
  EXPECT_THAT(r.err, HasSubstr("no counterpart in LAMMPS"));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(d / "lmp"));
  fs::remove_all(d);
}

TEST(LammpsExportCli, BondedMembraneIsRefusedUntilValidated) {
  const fs::path d = temp_dir("bonded");
  const Result r =
      run_cli("export lammps " + (kScenes / "default_sand.toml").string() + " --set lateral.model=bonded -o lmp", d);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("lateral.model = bonded: not exported yet"));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(d / "lmp"));
  fs::remove_all(d);
}

TEST(LammpsExportCli, BadTargetAndMissingOutputAreBadInput) {
  const fs::path d = temp_dir("bad");
  Result r = run_cli("export yade " + (kScenes / "tiny_rigid.toml").string() + " -o x", d);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("unknown target 'yade'"));
  r = run_cli("export lammps " + (kScenes / "tiny_rigid.toml").string(), d);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("-o DIR"));
  r = run_cli("export lammps " + (kScenes / "tiny_rigid.toml").string() + " --frame 2 -o x", d);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("needs --from"));
  fs::remove_all(d);
}

}  // namespace
