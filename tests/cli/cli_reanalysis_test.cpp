// CLI tests of issue 15: re-analysis of other codes' runs never guesses the sample.
#include "tests/cli/cli_support.hpp"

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
