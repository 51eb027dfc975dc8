#include "lab/lab_data.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

#include "core/error.hpp"

namespace tc = tx::corrections;
namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace {
const fs::path kLab = fs::path(TX_SOURCE_DIR) / "sample_data" / "lab";

// The ffrancoa CD files: d (mm), dP (kN), burette Vb (cm3), no header; app defaults H 200 mm, D 100 mm.
tc::LabCsvMapping ffrancoa_cd(double cell_kpa) {
  tc::LabCsvMapping m;
  m.has_header = false;
  m.axial = {"", 1, "mm"};
  m.load = {"", 2, "kN"};
  m.volume = tc::ColumnRef{"", 3, "cm3"};
  m.volume_sign = tc::VolumeSign::expansion_positive;  // the app's volume lost is Vb0 - Vb
  m.cell_pressure_value = cell_kpa * 1e3;
  m.height = 0.2;
  m.diameter = 0.1;
  return m;
}

class LabFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("tx_lab_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }
  fs::path dir_;
};
}  // namespace

TEST(LabCsv, ReadsFfrancoaDrainedTest) {
  const tc::LabTest t = tc::read_lab_csv(kLab / "CD_100kPa.csv", ffrancoa_cd(100));
  ASSERT_EQ(t.size(), 28u);
  EXPECT_EQ(t.line.back(), 28);
  EXPECT_EQ(t.q.front(), 0.0);
  // Last row 30, 1.89, 26.66: eps_a = 30/200 = 0.15; dV = 60 - 26.66 = 33.34 cm3 over
  // V_c = pi 0.05^2 0.2 = 1.570796e-3 m3: eps_v = 0.0212249; A = A_c (1 - eps_v)/(1 - eps_a)
  // = 7.853982e-3 * 0.978775 / 0.85 = 9.043861e-3 m2; q = 1890 / 9.043861e-3 = 208981.5 Pa.
  EXPECT_NEAR(t.eps_a.back(), 0.15, 1e-12);
  EXPECT_NEAR(t.eps_v.back(), 0.0212249, 1e-7);
  EXPECT_NEAR(t.area.back(), 9.043861e-3, 1e-9);
  EXPECT_NEAR(t.q.back(), 208981.5, 0.1);
  EXPECT_EQ(t.cell_pressure.back(), 100e3);
  EXPECT_FALSE(t.pore_pressure.has_value());
}

TEST(LabCsv, StressPathUsesEffectiveStress) {
  tc::LabTest t = tc::read_lab_csv(kLab / "CD_100kPa.csv", ffrancoa_cd(100));
  t.pore_pressure = std::vector<double>(t.size(), 20e3);
  const tc::StressPath sp = tc::stress_path(t);
  // sigma'_rad = 100 - 20 = 80 kPa; sigma'_ax = 80 kPa + q.
  EXPECT_NEAR(sp.sigma_rad.back(), 80e3, 1e-9);
  EXPECT_NEAR(sp.sigma_ax.back(), 80e3 + 208981.5, 0.1);
}

TEST_F(LabFiles, HeaderMappingWithUnitsAndStrainColumns) {
  // Named columns with units in the header; strain in %, deviator stress in kPa, cell column in kPa.
  const fs::path p = write("named.csv",
                           "# a comment line\n"
                           "Axial Strain (%),q (kPa),eps_v (%),cell (kPa)\n"
                           "0,0,0,100\n"
                           "5,150,0.5,100\n"
                           "10,210,-1.0,101\n");
  tc::LabCsvMapping m;
  m.axial = {"Axial Strain", 0, "%"};
  m.axial_kind = tc::AxialKind::strain;
  m.load = {"q (kPa)", 0, "kPa"};
  m.load_kind = tc::LoadKind::deviator_stress;
  m.volume = tc::ColumnRef{"eps_v", 0, "%"};
  m.volume_kind = tc::VolumeKind::volumetric_strain;
  m.cell_pressure = tc::ColumnRef{"cell", 0, "kPa"};
  m.height = 0.076;
  m.diameter = 0.038;
  const tc::LabTest t = tc::read_lab_csv(p, m);
  ASSERT_EQ(t.size(), 3u);
  EXPECT_NEAR(t.eps_a[2], 0.10, 1e-15);
  EXPECT_NEAR(t.eps_v[2], -0.01, 1e-15);
  EXPECT_NEAR(t.q[1], 150e3, 1e-9);
  EXPECT_NEAR(t.cell_pressure[2], 101e3, 1e-9);
  EXPECT_TRUE(std::isnan(t.area[1]));
  EXPECT_EQ(t.line[0], 3);
}

TEST_F(LabFiles, RejectsNonNumericField) {
  const fs::path p = write("bad.csv", "0,0,60\n0.1,abc,59\n");
  try {
    tc::read_lab_csv(p, ffrancoa_cd(100));
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("bad.csv:2: column '#2': expected a number, got 'abc'"));
  }
}

TEST_F(LabFiles, RejectsShortRowAndMissingColumn) {
  const fs::path p = write("short.csv", "0,0,60\n0.1,0.2\n");
  try {
    tc::read_lab_csv(p, ffrancoa_cd(100));
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("short.csv:2: expected at least 3 fields, got 2"));
  }
  const fs::path h = write("hdr.csv", "d (mm),dP (kN)\n0,0\n1,2\n3\n");
  tc::LabCsvMapping m;
  m.axial = {"d", 0, "mm"};
  m.load = {"dP", 0, "kN"};
  m.height = 0.2;
  m.diameter = 0.1;
  try {
    tc::read_lab_csv(h, m);
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("hdr.csv:4: expected 2 fields (as the header), got 1"));
  }
  m.volume = tc::ColumnRef{"Vb", 0, "cm3"};
  try {
    tc::read_lab_csv(h, m);
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("hdr.csv:1: column 'Vb': not in the header (columns: d (mm), dP (kN))"));
  }
}

TEST(LabCsv, RejectsBadMapping) {
  tc::LabCsvMapping m = ffrancoa_cd(100);
  m.load.unit = "furlong";
  try {
    tc::read_lab_csv(kLab / "CD_100kPa.csv", m);
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("column '#2'"));
    EXPECT_THAT(e.what(), HasSubstr("unknown unit 'furlong'"));
  }
  m = ffrancoa_cd(100);
  m.load.unit = "kPa";  // a pressure where a force is expected
  EXPECT_THROW(tc::read_lab_csv(kLab / "CD_100kPa.csv", m), tx::InputError);
  m = ffrancoa_cd(100);
  m.height = 0;
  EXPECT_THROW(tc::read_lab_csv(kLab / "CD_100kPa.csv", m), tx::InputError);
  EXPECT_THROW(tc::read_lab_csv(kLab / "no_such_file.csv", ffrancoa_cd(100)), tx::InputError);
}

TEST(Gdslab, ReadsHeaderAndColumns) {
  const tc::GdsTable g = tc::read_gds_table(kLab / "TRIAX10m_Rawdata.csv");
  EXPECT_EQ(g.columns.size(), 57u);
  EXPECT_EQ(g.rows.size(), 1268u);
  EXPECT_EQ(g.header.at("Initial Height (mm)"), "100");
  EXPECT_EQ(g.header.at("Initial Diameter (mm)"), "50");
  EXPECT_EQ(g.line.front(), 28);
  // The Excel copy's "Eff, Axial Stress" is found as "Eff. Axial Stress".
  EXPECT_EQ(g.column("Eff. Axial Stress", "f"), 34u);
}

TEST(Gdslab, ShearStageMatchesGdsComputedColumns) {
  const fs::path file = kLab / "TRIAX10m_Rawdata.csv";
  const tc::LabTest t = tc::read_gdslab(file);
  ASSERT_EQ(t.size(), 648u);  // stage 3
  // H_c = 100 - 2.0518 mm = 97.9482 mm (K0 consolidation shortened the sample).
  EXPECT_NEAR(t.height_c, 0.0979482, 1e-10);
  // Last reading: d = 14.9936 mm: eps_a = 1 - 85.0064/97.9482 = 0.132129.
  EXPECT_NEAR(t.eps_a.back(), 0.1321290, 1e-6);
  EXPECT_NEAR(t.eps_v.back(), 0.0, 1e-12);  // undrained: back volume constant in stage 3
  EXPECT_NEAR(t.cell_pressure.back(), 137.2e3, 1e-6);
  EXPECT_NEAR((*t.pore_pressure).back(), 123.493e3, 1e-6);
  // Our area V/H and q = load / area against GDS's own "Current Area" and "Deviator Stress"
  // on every reading (GDS rounds to 3-4 decimals: 0.0025 mm2, 0.025 kPa at most).
  const tc::GdsTable g = tc::read_gds_table(file);
  const std::size_t ca = g.column("Current Area", ""), dq = g.column("Deviator Stress", "");
  std::size_t k = 0;
  for (std::size_t i = 0; i < g.rows.size(); ++i) {
    if (g.rows[i][0] != 3) continue;
    EXPECT_NEAR(t.area[k] * 1e6, g.rows[i][ca], 0.003) << "line " << g.line[i];
    EXPECT_NEAR(t.q[k] * 1e-3, g.rows[i][dq], 0.03) << "line " << g.line[i];
    ++k;
  }
  EXPECT_EQ(k, 648u);
}

TEST(Gdslab, SelectsStageAndRejectsMissingStage) {
  const fs::path file = kLab / "TRIAX10m_Rawdata.csv";
  EXPECT_EQ(tc::read_gdslab(file, {2}).size(), 500u);
  try {
    tc::read_gdslab(file, {7});
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("stage 7: not in the file (stages: 1, 2, 3)"));
  }
}

TEST_F(LabFiles, GdslabRejectsTruncatedRowAndBadNumber) {
  const std::string head =
      "\"Initial Height (mm)\",\"100\"\n\"Initial Diameter (mm)\",\"50\"\nStart of Repeated Data\n"
      "\"Stage Number\",\"Axial Displacement (mm)\",\"Load Cell (kN)\",\"Radial Pressure (kPa)\","
      "\"Back Volume (mm\xb3)\",\"Pore Pressure (kPa)\"\n";
  const fs::path ok =
      write("ok.gds", head + "\"3\",\"0\",\"0\",\"100\",\"0\",\"50\"\n\"3\",\"1,5\",\"0.1\",\"100\",\"0\",\"60\"\n");
  const tc::LabTest t = tc::read_gdslab(ok);
  // Decimal comma "1,5" mm: eps_a = 1.5/100.
  EXPECT_NEAR(t.eps_a.back(), 0.015, 1e-12);
  const fs::path trunc = write("trunc.gds", head + "\"3\",\"0\",\"0\",\"100\",\"0\"\n");
  try {
    tc::read_gdslab(trunc);
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("trunc.gds:5: expected 6 fields (as the column header), got 5"));
  }
  const fs::path bad = write("bad.gds", head + "\"3\",\"0\",\"x1\",\"100\",\"0\",\"50\"\n");
  try {
    tc::read_gdslab(bad);
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("bad.gds:5: column 'Load Cell': expected a number, got 'x1'"));
  }
}

TEST_F(LabFiles, MissingColumnNamesTheHeaderLine) {
  // The header is on line 3 (after a comment and an empty line).
  const fs::path p = write("late.csv", "# exported by hand\n\nd (mm),dP (kN)\n0,0\n1,2\n");
  tc::LabCsvMapping m;
  m.axial = {"d", 0, "mm"};
  m.load = {"load", 0, "kN"};
  m.height = 0.2;
  m.diameter = 0.1;
  try {
    tc::read_lab_csv(p, m);
    FAIL();
  } catch (const tx::InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("late.csv:3: column 'load': not in the header"));
  }
}
