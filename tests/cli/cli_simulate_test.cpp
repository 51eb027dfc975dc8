// CLI tests of simulate, convert and demo, and of fit / analyze / the lab-like stress on a small
// faceted-membrane run.
#include <set>

#include "tests/cli/cli_support.hpp"

namespace tx::cli {
namespace {

TEST(Cli, SimulateWritesARunAndRefusesBadScenes) {
  const fs::path d = temp_dir("simulate");
  const fs::path scene = kSource / "sample_data/scenes/tiny_rigid.toml";
  const Result r = run_cli("simulate " + scene.string() + " -o " + (d / "tiny.h5").string() + " -q", d);
  ASSERT_EQ(r.code, 0) << r.err;
  RunReader reader(d / "tiny.h5");
  EXPECT_GT(reader.frame_count(), 3u);
  EXPECT_EQ(reader.meta().producer, "triaxkit");
  EXPECT_NEAR(reader.meta().confining_pressure, 60e3, 1e-9);
  EXPECT_TRUE(fs::exists(d / "tiny.xdmf"));
  // The servo wall moves every frame, yet the volume legend names the source once (it once
  // grew one code per frame, each with that frame's radius, in the CSV header).
  const Result ana = run_cli("analyze " + (d / "tiny.h5").string() + " -o " + (d / "tiny.csv").string(), d);
  ASSERT_EQ(ana.code, 0) << ana.err;
  const Table t = Table::read_csv(d / "tiny.csv");
  const std::string vlegend = t.find("volume_source")->unit;
  EXPECT_THAT(vlegend, HasSubstr("the frame's wall radius"));
  EXPECT_THAT(vlegend, Not(HasSubstr("2 = ")));
  std::set<double> codes(t.find("volume_source")->values.begin(), t.find("volume_source")->values.end());
  EXPECT_EQ(codes.size(), 1u);
  // An existing run is never overwritten without --overwrite.
  const Result again = run_cli("simulate " + scene.string() + " -o " + (d / "tiny.h5").string() + " -q", d);
  EXPECT_EQ(again.code, 2);
  EXPECT_THAT(again.err, HasSubstr("output exists"));
  // A scene key that does not exist: file:line and "did you mean".
  std::ofstream(d / "bad.toml") << read_file(scene) << "\n[grains2]\ncount = 3\n";
  const Result bad = run_cli("simulate " + (d / "bad.toml").string() + " -o " + (d / "b.h5").string(), d);
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr((d / "bad.toml").string() + ":"));
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
  const Result unit = run_cli(
      "simulate " + scene.string() + " -o " + (d / "u.h5").string() + " --set loading.confining_pressure=60mm", d);
  EXPECT_EQ(unit.code, 2);
  EXPECT_THAT(unit.err, HasSubstr("--set"));
  EXPECT_THAT(unit.err, HasSubstr("expected a pressure"));
}

TEST(Cli, ConvertALammpsDumpAndAnalyseItLikeTheLibrary) {
  const fs::path d = temp_dir("convert");
  const fs::path atoms = kSource / "sample_data/readers/lammps/atoms_2frames.lammpstrj.gz";
  const fs::path pairs = kSource / "sample_data/readers/lammps/contacts_2frames.local.gz";
  const Result r =
      run_cli("convert " + atoms.string() + " --pairs " + pairs.string() + " -o " + (d / "pack.h5").string(), d);
  ASSERT_EQ(r.code, 0) << r.err;
  RunReader reader(d / "pack.h5");
  ASSERT_EQ(reader.frame_count(), 2u);
  const Frame f = reader.frame(0);
  EXPECT_EQ(f.grains.size(), 500u);
  EXPECT_TRUE(f.has(ForceGroup::grain_grain));
  EXPECT_FALSE(f.has(ForceGroup::platen_grain));  // a periodic packing has no platens
  const Result bad = run_cli("convert " + atoms.string() + " --format nope -o " + (d / "x.h5").string(), d);
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("lammps_dump"));  // the error lists the known formats
}

// A small faceted-membrane run, made once for the tests below (about 5 s).
class CliMembraneRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(temp_dir("membrane_run"));
    const Result r = run_cli(
        "simulate " + (kSource / "sample_data/faceted/tiny_faceted.toml").string() + " -o tiny_faceted.h5 -q", *dir_);
    ASSERT_EQ(r.code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path* dir_;
};
fs::path* CliMembraneRun::dir_ = nullptr;

TEST_F(CliMembraneRun, FitGivesKAndTheExactClosedForm) {
  const Result r = run_cli("fit tiny_faceted.h5 -o fit.csv", *dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  const Table t = Table::read_csv(*dir_ / "fit.csv");
  ASSERT_EQ(t.rows(), 1u);
  // Group (5) equals p (1 - H A_end / V) on every frame (physics notes), so the closed form
  // leaves no residual and its least-squares k is the fitted k.
  EXPECT_LT(t.find("closed_form_rms_residual")->values[0], 1e-6);
  EXPECT_NEAR(t.find("k_closed_form")->values[0], t.find("k")->values[0], 1e-9);
  EXPECT_GT(t.find("frames")->values[0], 3);
  EXPECT_THAT(r.out, HasSubstr("tiny_faceted"));
}

TEST_F(CliMembraneRun, AnalyzeFindsThePressureIdentityOnEveryFrame) {
  const Result r = run_cli("analyze tiny_faceted.h5 -o a.csv --no-store", *dir_);
  ASSERT_EQ(r.code, 0) << r.err;
  const Table t = Table::read_csv(*dir_ / "a.csv");
  const auto& rad = t.find("app_rad_over_p")->values;
  const auto& g5 = t.find("sigma_g5_ax")->values;
  const auto& cf = t.find("app_zz_closed")->values;
  int n = 0;
  for (std::size_t i = 0; i < rad.size(); ++i) {
    if (std::isnan(rad[i])) continue;  // frames before the membrane was put on
    EXPECT_NEAR(rad[i], 1.0, 1e-9);
    EXPECT_NEAR(g5[i], cf[i], 1e-9 * 60e3);
    ++n;
  }
  EXPECT_GT(n, 5);
}

TEST_F(CliMembraneRun, LabLikeStressIsWhatALabComputesFromThePistonLoad) {
  // A lab computes sigma_ax = p + F_dev / A, A = V/H, with F_dev the piston load net of the
  // cell pressure on the cap: F_top (grains + membrane on the top platen) - p A_end.
  // lab_like_stress_path builds it from the force groups (1) + (4) + (5) instead; the two agree
  // to the frames' equilibrium (measured: 0.07 % of p at most).
  RunReader reader(*dir_ / "tiny_faceted.h5");
  const double p = reader.meta().confining_pressure;
  corrections::AnalysisOptions ao;
  const Table t = corrections::analyze_run(reader, ao);
  const corrections::StressPath sp = corrections::lab_like_stress_path(t);
  const auto &h = t.find("height")->values, &v = t.find("volume")->values, &a = t.find("a_end")->values,
             &stage = t.find("stage")->values, &res = t.find("eq5_static_res_frac")->values;
  int n = 0;
  double worst = 0;
  for (std::size_t k = 0; k < reader.frame_count(); ++k) {
    if (stage[k] != static_cast<double>(Stage::shear)) continue;
    const Frame f = reader.frame(k);
    ASSERT_TRUE(f.platens);
    const double lab = p + (f.platens->top_force.z() - p * a[k]) * h[k] / v[k];
    const double err = std::abs(sp.sigma_ax[k] - lab) / p;
    worst = std::max(worst, err);
    EXPECT_LT(err, 5e-3) << "frame " << k << ", Eq. 5 residual " << res[k];
    ++n;
  }
  EXPECT_GT(n, 5);
  std::cerr << "lab-like vs p + F_dev/A: largest difference " << 100 * worst << " % of p over " << n
            << " shear frames\n";
}

TEST(Cli, DemoOnATinySceneLeavesEveryFigure) {
  const fs::path d = temp_dir("demo");
  const Result r =
      run_cli("demo --scene " + (kSource / "sample_data/faceted/tiny_faceted.toml").string() + " --out demo -q", d);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f :
       {"fig08_stress_strain", "fig09_membrane_radial_stress", "fig10_volumetric_vs_membrane", "fig12_membrane_models",
        "fig14_vertical_components", "fig15_eq7_fit", "fig16_q_p_internal_vs_measured", "fig18_phi_and_components"}) {
    EXPECT_TRUE(fs::exists(d / "demo/figures" / (std::string(f) + ".png"))) << f;
    EXPECT_TRUE(fs::exists(d / "demo/figures" / (std::string(f) + ".csv"))) << f;
  }
  EXPECT_TRUE(fs::exists(d / "demo/faceted.xdmf"));
  EXPECT_TRUE(fs::exists(d / "demo/corrections.md"));
  const std::string summary = read_file(d / "demo/summary.md");
  EXPECT_THAT(summary, HasSubstr("Eq. 7 fit"));
  EXPECT_THAT(r.out, HasSubstr("All outputs are in demo/"));
}

}  // namespace
}  // namespace tx::cli
