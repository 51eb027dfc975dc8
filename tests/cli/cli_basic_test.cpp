// CLI tests: the command line itself (unknown commands, help, --dry-run) and the commands on one
// run: inspect, analyze, plot, the XDMF file, table, fit.
#include "tests/cli/cli_support.hpp"

namespace tx::cli {
namespace {

TEST(Cli, UnknownCommandAndOptionExitTwoWithOneLine) {
  const fs::path d = temp_dir("bad");
  Result r = run_cli("frobnicate", d);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("unknown command 'frobnicate'"));
  r = run_cli("inspect --bogus " + kSampleRun.string(), d);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("unrecognised option '--bogus'"));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  r = run_cli("inspect " + (d / "missing.h5").string(), d);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "error: " + (d / "missing.h5").string() + ": no such file\n");
  r = run_cli("--help", d);
  EXPECT_EQ(r.code, 0);
  EXPECT_THAT(r.out, HasSubstr("simulate"));
}

// Issue 22: --dry-run prints the estimate and writes nothing; --threads is checked and printed.
TEST(Cli, SimulateDryRunPrintsTheEstimateAndWritesNothing) {
  const fs::path d = temp_dir("dryrun");
  const fs::path scene = kSource / "sample_data/scenes/tiny_rigid.toml";
  const Result r = run_cli("simulate " + scene.string() + " -o run.h5 --dry-run --threads 1 --warmup-steps 300", d);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_FALSE(fs::exists(d / "run.h5"));
  EXPECT_FALSE(fs::exists(d / "run.h5.partial"));
  EXPECT_THAT(r.out, HasSubstr("dry run (nothing written)"));
  EXPECT_THAT(r.out, HasSubstr("grains: 150 (given)"));
  EXPECT_THAT(r.out, HasSubstr("threads: 1 (--threads)"));
  EXPECT_THAT(r.out, HasSubstr("particle-steps/s in a warm-up of 300 generation steps"));
  EXPECT_THAT(r.out, HasSubstr("time: about "));
  const Result bad = run_cli("simulate " + scene.string() + " -o run.h5 --threads 0", d);
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("--threads"));
  EXPECT_FALSE(fs::exists(d / "run.h5.partial"));
  fs::remove_all(d);
}

TEST(Cli, EverySubcommandHasHelpWithExamples) {
  const fs::path d = temp_dir("help");
  for (const char* c :
       {"simulate", "analyze", "fit", "table", "correct", "compare", "convert", "inspect", "plot", "demo", "xdmf"}) {
    const Result r = run_cli(std::string(c) + " --help", d);
    EXPECT_EQ(r.code, 0) << c << ": " << r.err;
    EXPECT_THAT(r.out, HasSubstr("usage: triaxkit " + std::string(c))) << c;
    EXPECT_THAT(r.out, HasSubstr("examples:")) << c;
  }
}

TEST(Cli, InspectListsPresentAndAbsentGroups) {
  const fs::path d = temp_dir("inspect");
  const Result r = run_cli("inspect " + kSampleRun.string(), d);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("frames:           4 complete"));
  EXPECT_THAT(r.out, HasSubstr("(3) grain_grain       present"));
  EXPECT_THAT(r.out, HasSubstr("(5) fluid_membrane    absent"));
  EXPECT_THAT(r.out, HasSubstr("membrane:         none (no membrane terms)"));
}

TEST(Cli, AnalyzeWritesTheLibraryTableWithAbsentFieldsEmpty) {
  const fs::path d = temp_dir("analyze");
  fs::copy_file(kSampleRun, d / "run.h5");
  const Result r = run_cli("analyze " + (d / "run.h5").string() + " --store -o " + (d / "a.csv").string(), d);
  ASSERT_EQ(r.code, 0) << r.err;
  const Table cli = Table::read_csv(d / "a.csv");
  RunReader reader(kSampleRun);
  corrections::AnalysisOptions ao;
  const Table lib = corrections::analyze_run(reader, ao);
  ASSERT_EQ(cli.rows(), 4u);
  ASSERT_EQ(cli.columns().size(), lib.columns().size());
  for (const char* name : {"eps_a", "q_int", "q_meas", "sigma_g1_ax", "eq4_res_frac"}) {
    const Column* a = cli.find(name);
    const Column* b = lib.find(name);
    ASSERT_TRUE(a && b) << name;
    for (std::size_t k = 0; k < 4; ++k) EXPECT_EQ(a->values[k], b->values[k]) << name << " row " << k;
  }
  // The sample lattice is in exact equilibrium under diag(p, p, p + q), q = 0, 20, 40, 60 kPa:
  // as measured (platen forces over A = V/H, sigma_rad = p) q is exact; the internal Eq. 3
  // stress from grain contacts alone is (n - 1)/n of the applied one per direction (the
  // boundary contacts' r-terms are not in it): q_int = 120 kPa * 5/6 - 60 kPa * 3/4 = 55 kPa.
  EXPECT_NEAR(cli.find("q_meas")->values[3], 60e3, 1e-9 * 60e3);
  EXPECT_NEAR(cli.find("q_int")->values[3], 55e3, 1e-9 * 60e3);
  // No membrane: its columns are empty fields, not zeros.
  EXPECT_TRUE(std::isnan(cli.find("sigma_g5_ax")->values[0]));
  const std::string text = read_file(d / "a.csv");
  EXPECT_THAT(text.substr(0, text.find('\n')), HasSubstr("q_int [Pa]"));
  // Also stored in the run (asked for with --store).
  const Table stored = read_analysis_table(d / "run.h5", "decomposition");
  EXPECT_EQ(stored.find("q_int")->values[3], cli.find("q_int")->values[3]);
  EXPECT_THAT(r.err, HasSubstr("eq4 closure residual"));
}

TEST(Cli, PlotWritesFiguresWithDataAndSkipsMembraneFiguresWithoutMembrane) {
  const fs::path d = temp_dir("plot");
  // A relative output folder (as in the README) must work too: run from inside `d`.
  const Result r = run_cli("plot " + kSampleRun.string() + " -o figs_rel", d);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(d / "figs_rel/fig08_stress_strain.png"));
  fs::rename(d / "figs_rel", d / "figs");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"fig08_stress_strain", "fig14_vertical_components", "fig16_q_p_internal_vs_measured"}) {
    EXPECT_TRUE(fs::exists(d / "figs" / (std::string(f) + ".png"))) << f;
    EXPECT_TRUE(fs::exists(d / "figs" / (std::string(f) + ".svg"))) << f;
    EXPECT_GT(fs::file_size(d / "figs" / (std::string(f) + ".png")), 5000u) << f;
    const std::string gp = read_file(d / "figs" / (std::string(f) + ".gp"));
    EXPECT_THAT(gp, HasSubstr("set xlabel \"axial strain eps_a [%]\" offset 0,0.6"));
    EXPECT_THAT(gp, HasSubstr("sample_lattice"));  // run name in the title
  }
  const std::string csv = read_file(d / "figs/fig08_stress_strain.csv");
  EXPECT_THAT(csv.substr(0, csv.find('\n')), HasSubstr("q internal (Love-Weber) (y)"));
  EXPECT_FALSE(fs::exists(d / "figs/fig09_membrane_radial_stress.png"));
  EXPECT_THAT(r.err, HasSubstr("skipped fig09_membrane_radial_stress: no membrane"));
}

// Every HDF5 path referenced by the XDMF file resolves to a dataset of the stated dimensions.
TEST(Cli, XdmfDatasetPathsResolve) {
  const fs::path d = temp_dir("xdmf");
  fs::copy_file(kSampleRun, d / "run.h5");
  const Result r = run_cli("xdmf " + (d / "run.h5").string(), d);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string x = read_file(d / "run.xdmf");
  EXPECT_THAT(x, HasSubstr("CollectionType=\"Temporal\""));
  const std::regex item("Dimensions=\"([0-9 ]+)\">([^:<]+):([^<]+)</DataItem>");
  hid_t f = H5Fopen((d / "run.h5").string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  int n = 0;
  for (auto it = std::sregex_iterator(x.begin(), x.end(), item); it != std::sregex_iterator(); ++it, ++n) {
    EXPECT_EQ((*it)[2].str(), "run.h5");
    const std::string path = (*it)[3];
    hid_t ds = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
    ASSERT_GE(ds, 0) << path;
    hid_t sp = H5Dget_space(ds);
    hsize_t dims[2] = {0, 0};
    const int rank = H5Sget_simple_extent_dims(sp, dims, nullptr);
    std::ostringstream want;
    want << dims[0];
    if (rank == 2) want << " " << dims[1];
    EXPECT_EQ((*it)[1].str(), want.str()) << path;
    H5Sclose(sp);
    H5Dclose(ds);
  }
  H5Fclose(f);
  EXPECT_EQ(n, 4 * 4);  // 4 frames x (position, radius, velocity, resultant); no membrane
}

TEST(Cli, TableGivesTheAstmCorrectionAndMarkdown) {
  const fs::path d = temp_dir("table");
  const Result r = run_cli(
      "table --membrane-E 1.4MPa --membrane-t 0.3mm --diameter 38mm --height 76mm --cells 60kPa,300kPa "
      "--steps 0,5%,10% -o " +
          (d / "t.csv").string(),
      d);
  ASSERT_EQ(r.code, 0) << r.err;
  const Table t = Table::read_csv(d / "t.csv");
  ASSERT_EQ(t.rows(), 6u);  // 2 pressures x 3 steps
  // ASTM: 4 E t eps_a / D = 4 * 1.4e6 * 0.3e-3 * 0.1 / 0.038 = 4421.05 Pa at 10 %.
  EXPECT_NEAR(t.find("d_q_astm")->values[2], 4 * 1.4e6 * 0.3e-3 * 0.1 / 0.038, 1e-6);
  EXPECT_TRUE(fs::exists(d / "t.md"));
  EXPECT_THAT(read_file(d / "t.md"), HasSubstr("|"));
  const Result bad =
      run_cli("table --membrane-E 1.4mm --membrane-t 0.3mm --diameter 38mm --height 76mm --cells 60kPa", d);
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("--membrane-E: '1.4mm': unit 'mm' is a length, expected a pressure"));
}

TEST(Cli, FitRefusesARunWithoutMembrane) {
  const fs::path d = temp_dir("fit");
  const Result r = run_cli("fit " + kSampleRun.string(), d);
  EXPECT_EQ(r.code, 2);
  EXPECT_THAT(r.err, HasSubstr("group (5) fluid_membrane is absent"));
}

}  // namespace
}  // namespace tx::cli
