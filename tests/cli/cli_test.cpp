// CLI tests: each subcommand on sample_data/, its outputs checked against the library calls,
// plus the bad-input paths with their exit codes and one-line messages.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <fstream>
#include <regex>
#include <sstream>

#include "cli/commands.hpp"
#include "tests/support/process.hpp"
#include "core/error.hpp"
#include "core/run_io.hpp"
#include "core/table.hpp"
#include "corrections/analysis.hpp"
#include "lab/formulas.hpp"
#include "lab/lab_dem.hpp"

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

namespace tx::cli {
namespace {

const fs::path kSource = TX_SOURCE_DIR;
const fs::path kSampleRun = kSource / "sample_data/sample_run.h5";
using test::Result;
using test::run_cli;
fs::path temp_dir(const std::string& name) { return test::temp_dir("tx_cli_", name); }
std::string read_file(const fs::path& p) { return test::slurp(p); }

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

/// A figure's CSV: quoted labels, one x/y (x/low/high for a band) column per series; empty
/// fields (shorter series, absent values) are skipped.
std::vector<std::pair<std::string, std::vector<double>>> figure_csv(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  std::vector<std::pair<std::string, std::vector<double>>> cols;
  for (std::size_t a = line.find('"'); a != std::string::npos; a = line.find('"', line.find('"', a + 1) + 1))
    cols.push_back({line.substr(a + 1, line.find('"', a + 1) - a - 1), {}});
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    for (std::size_t k = 0; std::getline(ss, cell, ','); ++k)
      if (!cell.empty() && k < cols.size()) cols[k].second.push_back(std::stod(cell));
  }
  return cols;
}

const std::string kLabArgs = "--lab " + (kSource / "sample_data/lab/CD_100kPa.csv").string() +
                             " --no-header --axial 1:mm --load 2:kN --volume 3:cm3 --volume-sign expansion --cell "
                             "100kPa --height 200mm --diameter 100mm";

TEST(Cli, CorrectAppliesTheMembraneCorrection) {
  const fs::path d = temp_dir("correct");
  const Result r = run_cli(
      "correct " + kLabArgs + " --model astm --membrane-E 1.4MPa --membrane-t 0.3mm -o " + (d / "c.csv").string(), d);
  ASSERT_EQ(r.code, 0) << r.err;
  const Table t = Table::read_csv(d / "c.csv");
  ASSERT_GT(t.rows(), 3u);
  const auto& ea = t.find("eps_a")->values;
  const auto& dq = t.find("delta_q")->values;
  const std::size_t k = t.rows() - 1;
  // ASTM only changes sigma_ax: Delta q = -4 E t eps_a / D_c.
  EXPECT_NEAR(dq[k], -corrections::astm_delta_q(1.4e6, 0.3e-3, ea[k], 0.1), 1e-6);
  EXPECT_THAT(r.out, HasSubstr("peak:"));
  const Result bad = run_cli("correct --lab " + (kSource / "sample_data/lab/CD_100kPa.csv").string() +
                                 " --no-header --axial 9:mm --load 2:kN --cell 100kPa --height 200mm --diameter 100mm "
                                 "--model none",
                             d);
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("CD_100kPa.csv"));
}

TEST(Cli, CompareLabWithADemRun) {
  const fs::path d = temp_dir("compare");
  const Result r = run_cli("compare " + kLabArgs + " " + kSampleRun.string() + " -o " + (d / "cmp.csv").string(), d);
  ASSERT_EQ(r.code, 0) << r.err;
  const Table t = Table::read_csv(d / "cmp.csv");
  EXPECT_EQ(t.rows(), 1u);
  // The lab ran at 100 kPa, the run at 60 kPa: q is compared normalised, and the output says so.
  EXPECT_THAT(r.out, HasSubstr("q/sigma_3c RMSE"));
  EXPECT_THAT(r.err, HasSubstr("warning: lab CD_100kPa vs DEM sample_lattice: cell pressure 100 kPa vs 60 kPa"));
  EXPECT_THAT(r.err, HasSubstr("note: q is compared as q / sigma_3c (the cell pressures differ"));
  const Result raw = run_cli("compare " + kLabArgs + " " + kSampleRun.string() + " --normalise off --no-figures -o " +
                                 (d / "raw.csv").string(),
                             d);
  ASSERT_EQ(raw.code, 0) << raw.err;
  EXPECT_THAT(raw.out, HasSubstr("q RMSE"));
  EXPECT_FALSE(fs::exists(d / "raw_figures"));
  // --strict: the warnings are errors, one line naming the check and both values.
  const Result strict =
      run_cli("compare " + kLabArgs + " " + kSampleRun.string() + " --strict -o " + (d / "s.csv").string(), d);
  EXPECT_EQ(strict.code, 2);
  EXPECT_EQ(std::count(strict.err.begin(), strict.err.end(), '\n'), 1) << strict.err;
  EXPECT_THAT(strict.err, HasSubstr("error: --strict: "));
  EXPECT_THAT(strict.err, HasSubstr("cell pressure 100 kPa vs 60 kPa"));
  EXPECT_FALSE(fs::exists(d / "s.csv"));
}

TEST(Cli, CompareDrawsSeveralLabTestsAgainstARun) {
  const fs::path d = temp_dir("compare_fig");
  const std::string labs = "--lab " + (kSource / "sample_data/lab/CD_100kPa.csv").string() + " --lab " +
                           (kSource / "sample_data/lab/CD_400kPa.csv").string() +
                           " --no-header --axial 1:mm --load 2:kN --volume 3:cm3 --volume-sign expansion "
                           "--cell 100kPa,400kPa --height 200mm --diameter 100mm";
  const Result r =
      run_cli("compare " + labs + " --membrane-E 1.4MPa --membrane-t 0.3mm " + kSampleRun.string() + " -o cmp.csv", d);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Table::read_csv(d / "cmp.csv").rows(), 2u);  // one row per lab test and run
  for (const char* f : {"compare_q", "compare_q_over_p", "compare_phi", "compare_eps_v"}) {
    EXPECT_GT(fs::file_size(d / "cmp_figures" / (std::string(f) + ".png")), 5000u) << f;
    EXPECT_TRUE(fs::exists(d / "cmp_figures" / (std::string(f) + ".svg"))) << f;
  }
  const std::string csv = read_file(d / "cmp_figures/compare_phi.csv");
  const std::string header = csv.substr(0, csv.find('\n'));
  for (const char* s : {"CD_100kPa: as measured (y)", "CD_400kPa: thin shell (y)", "CD_400kPa: ASTM (y)",
                        "CD_100kPa: thin shell correction (shaded) (high)", "sample_lattice: as a lab measures it (y)",
                        "sample_lattice: internal (Love-Weber) (y)", "sample_lattice - CD_400kPa: as measured (y)"})
    EXPECT_THAT(header, HasSubstr(s));
  const std::string gp = read_file(d / "cmp_figures/compare_q.gp");
  EXPECT_THAT(gp, HasSubstr("set multiplot"));
  EXPECT_THAT(gp, HasSubstr("q / sigma_3c [-] (normalised: the cell pressures differ)"));
  EXPECT_THAT(gp, HasSubstr("filledcurves"));
  const Result bad = run_cli("compare " + labs.substr(0, labs.find("--cell")) +
                                 "--cell 100kPa,200kPa,400kPa --height 200mm "
                                 "--diameter 100mm " +
                                 kSampleRun.string(),
                             d);
  EXPECT_EQ(bad.code, 2);
  EXPECT_THAT(bad.err, HasSubstr("--cell: '100kPa,200kPa,400kPa': 3 pressures for 2 --lab files"));
}

TEST(Cli, CompareTellsRunsOfOneNameApart) {
  // Two runs named alike (here one file twice, no stored scene to tell them apart): each
  // legend entry and data column must name its own file, not "sample_lattice" twice.
  const fs::path d = temp_dir("cmp_same_name");
  fs::copy_file(kSampleRun, d / "a.h5");
  fs::copy_file(kSampleRun, d / "b.h5");
  const Result r =
      run_cli("compare " + kLabArgs + " " + (d / "a.h5").string() + " " + (d / "b.h5").string() + " -o out/cmp.csv",
              d);  // out/ made
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("sample_lattice (a.h5) vs CD_100kPa"));
  EXPECT_THAT(r.out, HasSubstr("sample_lattice (b.h5) vs CD_100kPa"));
  const std::string csv = read_file(d / "out/cmp_figures/compare_phi.csv");
  const std::string header = csv.substr(0, csv.find('\n'));
  // one lab test: the lower panel's axis names it, its legend only the run
  for (const char* s :
       {"sample_lattice (a.h5): as a lab measures it (y)", "sample_lattice (b.h5): internal (Love-Weber) (y)",
        "DEM: membrane and end effects (shaded) (high)", "sample_lattice (b.h5): as measured (y)"})
    EXPECT_THAT(header, HasSubstr(s));
  EXPECT_THAT(read_file(d / "out/cmp_figures/compare_phi.gp"), HasSubstr("DEM - CD_100kPa: phi [deg]"));
}

TEST(Cli, ContradictoryOptionsExitTwoNamingBoth) {
  const fs::path d = temp_dir("contradict");
  // issue 16 item 7: the column silently won (phi 30.7 -> 53.4 deg).
  const Result c =
      run_cli("correct " + kLabArgs + " --cell-column 3:kPa --membrane-E 1.4MPa --membrane-t 0.3mm -o c.csv", d);
  EXPECT_EQ(c.code, 2);
  EXPECT_EQ(std::count(c.err.begin(), c.err.end(), '\n'), 1) << c.err;
  EXPECT_THAT(c.err, HasSubstr("--cell: '100kPa' contradicts --cell-column '3:kPa'"));
  EXPECT_FALSE(fs::exists(d / "c.csv"));
  const Result t = run_cli("table --membrane-E 1.4MPa --membrane-t 0.3mm --cells 60kPa --run " + kSampleRun.string() +
                               " " + kLabArgs + " -o t.csv",
                           d);
  EXPECT_EQ(t.code, 2);
  EXPECT_EQ(std::count(t.err.begin(), t.err.end(), '\n'), 1) << t.err;
  EXPECT_THAT(t.err, HasSubstr("--run: '" + kSampleRun.string() + "' contradicts --lab"));
  EXPECT_FALSE(fs::exists(d / "t.csv"));
  // A GDSLAB export records its cell pressure: a --cell beside it is a contradiction too.
  const Result g = run_cli("correct --lab " + (kSource / "sample_data/lab/TRIAX10m_Rawdata.csv").string() +
                               " --cell 100kPa --model none -o g.csv",
                           d);
  EXPECT_EQ(g.code, 2);
  EXPECT_THAT(g.err, HasSubstr("--cell: '100kPa' contradicts the GDSLAB export"));
  const Result m = run_cli("correct " + kLabArgs + " --membrane-E 1.4MPa -o m.csv", d);
  EXPECT_EQ(m.code, 2);
  EXPECT_THAT(m.err, HasSubstr("--membrane-E: given without --membrane-t"));
}

TEST(Cli, CorrectDrawsMeasuredAndCorrectedCurves) {
  const fs::path d = temp_dir("correct_fig");
  const Result r = run_cli("correct " + kLabArgs + " --membrane-E 1.4MPa --membrane-t 0.3mm -o c.csv", d);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("already contains the geometric term"));
  // The lower panel's thin shell - measured in q is -4 E t eps_a / D_c (kPa; the q correction
  // of the thin shell is ASTM's for any eps_v, literature.md 1.2(e)).
  const auto cols = figure_csv(d / "c_figures/correct_q.csv");
  std::size_t k = 0;
  while (k < cols.size() && cols[k].first != "CD_100kPa: thin shell - measured (y)") ++k;
  ASSERT_LT(k, cols.size());
  const std::vector<double>&dq = cols[k].second, &ea = cols[k - 1].second;
  ASSERT_GT(dq.size(), 10u);
  for (std::size_t i = 0; i < dq.size(); ++i)
    EXPECT_NEAR(dq[i], -1e-3 * corrections::astm_delta_q(1.4e6, 0.3e-3, ea[i] / 100, 0.1), 1e-9) << i;
}

}  // namespace
}  // namespace tx::cli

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

}  // namespace
}  // namespace tx::cli

namespace tx::cli {
namespace {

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

// ---- Issue 15: re-analysis of other codes' runs never guesses the sample ---------------------
namespace tx::cli {
namespace {

const fs::path kReaders = kSource / "sample_data/readers";
const fs::path kShared = TX_SHARED_DIR;

/// The 9 numbers of `key` in the entry of check_report.json whose "tag" is `tag`.
Eigen::Matrix3d report_tensor(const std::string& text, const std::string& tag, const std::string& key) {
  const std::size_t at = text.find("\"tag\": \"" + tag + "\"");
  std::size_t p = text.find("\"" + key + "\"", at);
  Eigen::Matrix3d m;
  for (int i = 0; i < 9; ++i) {
    p = text.find_first_of("-0123456789", text.find_first_of("[,", p + (i ? 0 : key.size() + 2)) + 1);
    std::size_t e = text.find_first_of(",]", p);
    m(i / 3, i % 3) = std::stod(text.substr(p, e - p));
    p = e;
  }
  return m;
}
double report_number(const std::string& text, const std::string& tag, const std::string& key) {
  const std::size_t at = text.find("\"tag\": \"" + tag + "\"");
  const std::size_t p = text.find(':', text.find("\"" + key + "\"", at)) + 1;
  return std::stod(text.substr(p));
}
Eigen::Matrix3d lw_of(const Table& t, std::size_t row) {
  static const char* c9[9] = {"xx", "xy", "xz", "yx", "yy", "yz", "zx", "zy", "zz"};
  Eigen::Matrix3d m;
  for (int c = 0; c < 9; ++c) m(c / 3, c % 3) = t.find(std::string("sigma_lw_") + c9[c])->values[row];
  return m;
}
double rel(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

TEST(CliReanalysis, YadeExportsGiveTheirOwnVolumeAndStressWithNoOption) {
  const fs::path d = temp_dir("reanalysis_yade");
  struct Case {
    fs::path dir;
    bool rotate;
    const char* volume;
  };
  std::vector<Case> cases{{kReaders / "yade/membrane_linear_N1000", false, "membrane_inner_surface"}};
  for (const char* c : {"walls_linear_N3000", "periodic_linear_N2000", "membrane_linear_N1000"})
    if (fs::exists(kShared / "reference/yade/data" / c))
      cases.push_back({kShared / "reference/yade/data" / c, std::string(c) != "membrane_linear_N1000",
                       std::string(c) == "membrane_linear_N1000" ? "membrane_inner_surface" : "frame_scalar"});
  const int src[3] = {2, 0, 1};  // YADE axis y -> our z
  for (const Case& c : cases) {
    const Result r = run_cli("analyze " + c.dir.string() + " -o " + (d / "a.csv").string(), d);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_THAT(r.err, HasSubstr("sample volume: " + std::string(c.volume)));
    EXPECT_THAT(r.err, HasSubstr("confining pressure: 100 kPa (YADE export"));
    const Table t = Table::read_csv(d / "a.csv");
    EXPECT_THAT(t.find("volume_source")->unit, HasSubstr(c.volume));  // the CSV alone says
    const std::string report = read_file(c.dir / "check_report.json");
    std::vector<std::string> tags;
    for (const auto& e : fs::directory_iterator(c.dir)) {
      const std::string n = e.path().filename().string();
      if (n.size() > 10 && n.substr(n.size() - 10) == "_yade.json") tags.push_back(n.substr(0, n.size() - 10));
    }
    std::sort(tags.begin(), tags.end(), [](const std::string& a, const std::string& b) {
      return (a == "iso" ? "" : a) < (b == "iso" ? "" : b);  // iso first, then by strain
    });
    ASSERT_EQ(t.rows(), tags.size()) << c.dir;
    for (std::size_t k = 0; k < tags.size(); ++k) {
      const double V = report_number(report, tags[k], "V");
      EXPECT_NEAR(t.find("volume")->values[k], V, 1e-9 * V) << c.dir << " " << tags[k];
      Eigen::Matrix3d ref = -report_tensor(report, tags[k], "sigma_LW_particle_centred");
      if (c.rotate) {
        Eigen::Matrix3d rr;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) rr(a, b) = ref(src[a], src[b]);
        ref = rr;
      }
      const double err = rel(lw_of(t, k), ref);
      RecordProperty(c.dir.filename().string() + "_" + tags[k] + "_lw_rel", std::to_string(err));
      EXPECT_LT(err, 1e-9) << c.dir << " " << tags[k];
      EXPECT_EQ(t.find("confining_pressure")->values[k], 1e5);
    }
    if (std::string(c.volume) == "membrane_inner_surface") {
      // Eqs. 4-6 end to end: the residuals with the measured resultants (see docs/reanalysis.md)
      for (std::size_t k = 0; k < t.rows(); ++k) {
        EXPECT_LT(t.find("eq4_res_frac")->values[k], 1e-12);
        EXPECT_LT(t.find("eq6_res_frac")->values[k], 1e-3);
        EXPECT_NEAR(t.find("app_zz_closed")->values[k], t.find("sigma_g5_ax")->values[k], 1e-9 * 1e5);
      }
      // the contact points as YADE gives them (mid-overlap, off the node plane): ~12 % of p
      const Result rc =
          run_cli("analyze " + c.dir.string() + " --transfer-point contact -o " + (d / "c.csv").string(), d);
      ASSERT_EQ(rc.code, 0) << rc.err;
      EXPECT_GT(Table::read_csv(d / "c.csv").find("eq6_res_frac")->values[0], 0.1);
    }
  }
}

class CliLiggghtsCell : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = temp_dir("reanalysis_lig");
    base_ = (kReaders / "liggghts/atoms.liggghts.gz").string() + " --pairs " +
            (kReaders / "liggghts/pairs.local.gz").string() + " --walls " +
            (kReaders / "liggghts/walls.local.gz").string();
    for (const std::string& l : [&] {
           std::vector<std::string> v;
           std::istringstream s(read_file(kReaders / "liggghts/walls.txt"));
           std::string x;
           while (std::getline(s, x)) v.push_back(x);
           return v;
         }())
      if (!l.empty() && l[0] != '#') z_top_.push_back(std::stod(l.substr(l.find(' ') + 1)));
  }
  Table analyze(const std::string& opts, Result* out = nullptr) {
    const Result r = run_cli("analyze " + base_ + " " + opts + " -o " + (dir_ / "a.csv").string(), dir_);
    if (out) *out = r;
    EXPECT_EQ(r.code, 0) << r.err;
    return r.code == 0 ? Table::read_csv(dir_ / "a.csv") : Table{};
  }
  fs::path dir_;
  std::string base_;
  std::vector<double> z_top_;
};

TEST_F(CliLiggghtsCell, WithoutGeometryExitsTwoNamingTheOptions) {
  const Result r = run_cli("analyze " + base_ + " -o " + (dir_ / "a.csv").string(), dir_);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  for (const char* o : {"--radius", "--diameter", "--volume", "--mesh", "--volume-from hull"})
    EXPECT_THAT(r.err, HasSubstr(o));
  EXPECT_FALSE(fs::exists(dir_ / "a.csv"));
}

TEST_F(CliLiggghtsCell, RadiusAndPressureGivePiR2HPerFrameAndEveryColumn) {
  const double R = 5.5e-3;
  Result r;
  Table t =
      analyze("--radius 5.5mm --confining-pressure 60kPa --platens " + (kReaders / "liggghts/walls.txt").string(), &r);
  ASSERT_EQ(t.rows(), 5u);
  EXPECT_THAT(r.err, HasSubstr("sample volume: user_radius: pi R^2 H with R = 5.5 mm (--radius 5.5mm)"));
  EXPECT_THAT(r.err, HasSubstr("confining pressure: 60 kPa (--confining-pressure 60kPa)"));
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_NEAR(t.find("volume")->values[k], std::numbers::pi * R * R * z_top_[k], 1e-14 * 2.3e-6);  // bottom at z = 0
    EXPECT_EQ(t.find("height")->values[k], z_top_[k]);
  }
  // every p-dependent column filled, none silently 0 or 90 deg
  for (const char* c : {"sigma_rad_meas", "q_meas", "p_meas", "q_over_p_meas", "phi_meas", "delta_q", "delta_p"})
    for (double v : t.find(c)->values) {
      EXPECT_TRUE(std::isfinite(v) && v != 0) << c;
      if (std::string(c) == "phi_meas") {
        EXPECT_LT(v, 60) << c;
      }
    }
  EXPECT_EQ(t.find("sigma_rad_meas")->values[0], 60e3);
  EXPECT_THAT(t.find("height_source")->unit, HasSubstr("walls.txt"));
  // Without --platens the height comes from the wall points of the platen contacts (6 digits).
  t = analyze("--radius 5.5mm --confining-pressure 60kPa");
  for (std::size_t k = 0; k < 5; ++k)
    EXPECT_NEAR(t.find("volume")->values[k], std::numbers::pi * R * R * z_top_[k], 3e-6 * 2.3e-6);
  // The cell's own lateral mesh (a 24-gon): the prism between the platens.
  const double a24 = 12 * R * R * std::sin(2 * std::numbers::pi / 24);
  t = analyze("--mesh " + (kReaders / "liggghts/membrane.stl.gz").string() + " --confining-pressure 60kPa --platens " +
              (kReaders / "liggghts/walls.txt").string());
  for (std::size_t k = 0; k < 5; ++k) EXPECT_NEAR(t.find("volume")->values[k], a24 * z_top_[k], 1e-9 * 2.3e-6);
  EXPECT_NEAR(t.find("a_end")->values[0], a24, 1e-9 * a24);  // the STL prints 10 digits
  EXPECT_THAT(t.find("volume_source")->unit, HasSubstr("membrane.stl.gz"));
}

TEST_F(CliLiggghtsCell, WithoutPressureThePressureColumnsAreEmptyAndTheSummarySaysWhy) {
  Result r;
  const Table t = analyze("--radius 5.5mm", &r);
  EXPECT_THAT(r.err, HasSubstr("confining pressure: unknown"));
  EXPECT_THAT(r.err, HasSubstr("give --confining-pressure"));
  for (const char* c : {"sigma_rad_meas", "q_meas", "p_meas", "q_over_p_meas", "phi_meas", "delta_q", "delta_p",
                        "confining_pressure", "eq4_res_frac"})
    for (double v : t.find(c)->values) EXPECT_TRUE(std::isnan(v)) << c;
  for (double v : t.find("sigma_ax_meas")->values) EXPECT_GT(v, 1e4);  // needs no p
  for (double v : t.find("phi_int")->values) EXPECT_TRUE(std::isfinite(v));
}

TEST_F(CliLiggghtsCell, HullOnlyWhenAskedAndMarkedInTableAndFigures) {
  Result r;
  const Table t = analyze("--volume-from hull --confining-pressure 60kPa", &r);
  EXPECT_THAT(t.find("volume_source")->unit, HasSubstr("CONVEX HULL"));
  EXPECT_THAT(r.err, HasSubstr("sample volume: grain_convex_hull"));
  const Result p =
      run_cli("plot " + base_ + " --volume-from hull --confining-pressure 60kPa -o " + (dir_ / "fig").string(), dir_);
  ASSERT_EQ(p.code, 0) << p.err;
  EXPECT_THAT(read_file(dir_ / "fig/fig08_stress_strain.gp"), HasSubstr("convex hull"));
  const Result both = run_cli("analyze " + base_ + " --volume-from hull --radius 5mm -o x.csv", dir_);
  EXPECT_EQ(both.code, 2);
}

TEST_F(CliLiggghtsCell, PlotFitConvertOfTheReanalysedRun) {
  const std::string opts = " --radius 5.5mm --confining-pressure 60kPa";
  const Result p = run_cli("plot " + base_ + opts + " -o " + (dir_ / "fig").string(), dir_);
  ASSERT_EQ(p.code, 0) << p.err;
  EXPECT_TRUE(fs::exists(dir_ / "fig/fig14_vertical_components.png"));
  for (const char* f : {"fig08_stress_strain", "fig16_q_p_internal_vs_measured", "fig18_phi_and_components"}) {
    EXPECT_TRUE(fs::exists(dir_ / "fig" / (std::string(f) + ".png"))) << f;
    // the measured series (they need p) are drawn
    EXPECT_THAT(read_file(dir_ / "fig" / (std::string(f) + ".gp")), HasSubstr("measured")) << f;
  }
  // no membrane: Eq. 7 cannot be fitted, and fit says so (exit 2)
  const Result fit = run_cli("fit " + base_ + opts, dir_);
  EXPECT_EQ(fit.code, 2);
  EXPECT_THAT(fit.err, HasSubstr("group (5) fluid_membrane is absent"));
  // convert stores V and p: the run file then needs no options
  const Result c = run_cli("convert " + base_ + opts + " -o " + (dir_ / "cell.h5").string(), dir_);
  ASSERT_EQ(c.code, 0) << c.err;
  const Result a = run_cli("analyze " + (dir_ / "cell.h5").string() + " -o " + (dir_ / "h5.csv").string(), dir_);
  ASSERT_EQ(a.code, 0) << a.err;
  EXPECT_THAT(a.err, HasSubstr("--radius 5.5mm"));
  EXPECT_THAT(a.err, HasSubstr("confining pressure: 60 kPa (--confining-pressure 60kPa)"));
  const Table direct = analyze(opts), stored = Table::read_csv(dir_ / "h5.csv");
  for (const char* col : {"volume", "q_meas", "sigma_lw_zz"})
    for (std::size_t k = 0; k < 5; ++k)
      EXPECT_DOUBLE_EQ(stored.find(col)->values[k], direct.find(col)->values[k]) << col;
  // an analysis table cannot take sample options
  const Result bad = run_cli("plot " + (dir_ / "h5.csv").string() + " --radius 5mm -o " + (dir_ / "f2").string(), dir_);
  EXPECT_EQ(bad.code, 2);
}

TEST(CliReanalysis, YadeMembraneFitAndPlotEndToEnd) {
  const fs::path m = kShared / "reference/yade/data/membrane_linear_N1000";
  if (!fs::exists(m)) GTEST_SKIP() << "shared reference data absent";
  const fs::path d = temp_dir("reanalysis_yade_fit");
  const Result p = run_cli("plot " + m.string() + " -o " + (d / "fig").string(), d);
  ASSERT_EQ(p.code, 0) << p.err;
  for (const char* f :
       {"fig08_stress_strain", "fig09_membrane_radial_stress", "fig15_eq7_fit", "fig16_q_p_internal_vs_measured"})
    EXPECT_TRUE(fs::exists(d / "fig" / (std::string(f) + ".png"))) << f << "\n" << p.err;
  const Result f = run_cli("fit " + m.string() + " -o " + (d / "fit.csv").string(), d);
  ASSERT_EQ(f.code, 0) << f.err;
  const Table t = Table::read_csv(d / "fit.csv");
  EXPECT_EQ(t.find("confining_pressure")->values[0], 1e5);
  EXPECT_TRUE(std::isfinite(t.find("k")->values[0]));
}

}  // namespace
}  // namespace tx::cli
