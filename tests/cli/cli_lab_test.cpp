// CLI tests of the lab commands: correct and compare, with their outputs, figures and the
// bad-input paths.
#include "tests/cli/cli_support.hpp"

namespace tx::cli {
namespace {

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
