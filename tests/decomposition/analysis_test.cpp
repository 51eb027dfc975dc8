// Per-run time series (issue 3 item 8): rows, strains, absent groups as empty CSV fields,
// the analysis group in the HDF5 run.
#include "corrections/analysis.hpp"

#include <algorithm>
#include <gtest/gtest.h>

#include <filesystem>
#include <random>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include "core/error.hpp"
#include "core/run_io.hpp"
#include "test_frames.hpp"

namespace tx::corrections {
namespace {

class VectorSource : public FrameSource {
 public:
  VectorSource(RunMeta meta, std::vector<Frame> frames) : meta_(std::move(meta)), frames_(std::move(frames)) {}
  const RunMeta& meta() const override { return meta_; }
  std::optional<Frame> next() override {
    if (k_ >= frames_.size()) return std::nullopt;
    return frames_[k_++];
  }

 private:
  RunMeta meta_;
  std::vector<Frame> frames_;
  std::size_t k_ = 0;
};

constexpr double kR = 1e-3;

/// Two lattice frames (no membrane: groups 4-6 absent), the second one shortened and wider.
VectorSource lattice_run() {
  RunMeta meta;
  meta.name = "lattice";
  meta.confining_pressure = 50e3;
  std::vector<Frame> frames;
  for (int k = 0; k < 3; ++k) {
    Frame f = test::cubic_lattice(4, 4, 8, kR, 50e3, 50e3, 100e3 + 50e3 * k);
    f.step = 1000 * k;
    f.time = 0.01 * k;
    f.stage = k == 0 ? Stage::consolidation : Stage::shear;
    const double h = 16 * kR * (1.0 - 0.01 * k);  // platen moves down 1 % per frame
    f.platens->top_z = h;
    f.scalars["sample_volume"] = 64 * kR * kR * h * (1.0 + 0.005 * k);
    frames.push_back(f);
  }
  return VectorSource(meta, frames);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

TEST(AnalyzeRun, OneRowPerFrameWithStrainsAndUnits) {
  VectorSource src = lattice_run();
  const AnalysisReport rep = analyze_run_report(src, AnalysisOptions{});
  const Table& t = rep.table;
  ASSERT_EQ(t.rows(), 3u);
  // Strain reference: the first shear frame (frame 1).
  const double h1 = 16 * kR * 0.99, h2 = 16 * kR * 0.98;
  const double v1 = 64 * kR * kR * h1 * 1.005, v2 = 64 * kR * kR * h2 * 1.010;
  EXPECT_NEAR(t.find("eps_a")->values[2], 1 - h2 / h1, 1e-15);
  EXPECT_NEAR(t.find("eps_v")->values[2], 1 - v2 / v1, 1e-15);
  EXPECT_NEAR(t.find("eps_r")->values[2], 1 - std::sqrt((v2 / h2) / (v1 / h1)), 1e-15);
  EXPECT_EQ(t.find("eps_a")->values[1], 0.0);
  EXPECT_LT(t.find("eps_a")->values[0], 0.0);  // before the reference: longer
  EXPECT_EQ(t.find("eps_a")->unit, "1");
  EXPECT_EQ(t.find("sigma_g1_ax")->unit, "Pa");
  EXPECT_EQ(t.find("volume")->unit, "m3");
  EXPECT_EQ(t.find("phi_int")->unit, "deg");
  // Eq. 2 at contact points of the platens: sz * A_lattice / (V/H)
  EXPECT_NEAR(t.find("sigma_g1_ax")->values[2], 200e3 / (0.98 * 1.010), 1e-6);
  EXPECT_LT(t.find("eq4_res_norm")->values[2], 1e-7);
  EXPECT_EQ(t.find("step")->values[2], 2000.0);
  for (const char* absent : {"sigma_g5_ax", "eq5_left_ax", "eq6_res_norm", "mem_oring_rad", "app_rad_over_p", "a_end"})
    for (double v : t.find(absent)->values) EXPECT_TRUE(std::isnan(v)) << absent;
  // Notes name the absent groups and count frames.
  bool found = false;
  for (const std::string& n : rep.notes)
    if (n.find("group (5) fluid_membrane absent") != std::string::npos &&
        n.find("(3 of 3 frames)") != std::string::npos)
      found = true;
  EXPECT_TRUE(found);
  EXPECT_NE(rep.notes.front().find("volume: frame_scalar"), std::string::npos) << rep.notes.front();
}

TEST(AnalyzeRun, AbsentGroupsAreEmptyCsvFieldsAndTheTableGoesIntoTheRun) {
  VectorSource src = lattice_run();
  const Table t = analyze_run(src, AnalysisOptions{});
  const auto tmp = std::filesystem::temp_directory_path() / ("tx_decomp_analysis_" + std::to_string(::getpid()));
  std::filesystem::create_directories(tmp);
  const auto csv = tmp / "decomposition.csv";
  write_analysis(t, csv, {});
  std::ifstream in(csv);
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  const std::vector<std::string> h = split(header), r = split(row);
  ASSERT_EQ(h.size(), r.size());
  auto col = [&](const std::string& name) {
    for (std::size_t k = 0; k < h.size(); ++k)
      if (h[k] == name) return k;
    ADD_FAILURE() << "no column " << name;
    return std::size_t{0};
  };
  EXPECT_EQ(r[col("sigma_g5_ax [Pa]")], "");
  EXPECT_EQ(r[col("eq6_res_norm [Pa]")], "");
  EXPECT_EQ(r[col("sigma_g4_rad [Pa]")], "");
  EXPECT_NE(r[col("sigma_g3_ax [Pa]")], "");
  EXPECT_NEAR(std::stod(r[col("sigma_g1_ax [Pa]")]), 100e3, 1e-6);
  // into an HDF5 run as /analysis/decomposition
  RunMeta meta;
  meta.name = "lattice";
  const auto run = tmp / "run.h5";
  std::filesystem::remove(run);
  {
    RunWriter w(run, meta);
    w.append(test::cubic_lattice(2, 2, 2, kR, 1, 1, 1));
    w.finish();
  }
  write_analysis(t, {}, run);
  const Table back = read_analysis_table(run, "decomposition");
  ASSERT_EQ(back.rows(), 3u);
  EXPECT_EQ(back.find("sigma_g1_ax")->values[0], t.find("sigma_g1_ax")->values[0]);
  EXPECT_EQ(back.find("sigma_g1_ax")->unit, "Pa");
  EXPECT_TRUE(std::isnan(back.find("sigma_g5_ax")->values[1]));
  std::filesystem::remove_all(tmp);
}

/// Membrane-only frames (a tube under pressure p; group (5) alone) for the membrane columns.
std::vector<Frame> tube_frames(int n, bool fold_second) {
  std::vector<Frame> out;
  std::mt19937 rng(11);
  for (int k = 0; k < n; ++k) {
    test::MeshShape shape;
    shape.bulge = 0.02 * k;
    Frame f;
    f.step = k;
    f.membrane = test::hex_tube(24, 9, 0.019, 0.076, 0.0, 0.0, 0.0, shape, rng);
    if (fold_second && k == 1) f.membrane->node_position.col(3 * 24 + 5).head<2>() *= -1.5;
    f.groups[ForceGroup::fluid_membrane] = fluid_pressure_forces(f.membrane->node_position, f.membrane->facets, 60e3);
    PlatenState pl;
    pl.top_z = 0.076;
    f.platens = pl;
    out.push_back(f);
  }
  return out;
}

TEST(AnalyzeRun, MembraneColumnsAndSampledSelfIntersectionCheck) {
  RunMeta meta;
  meta.confining_pressure = 60e3;
  VectorSource src(meta, tube_frames(3, false));
  AnalysisOptions opt;
  opt.strain_reference = StrainReference::first_frame;
  const Table t = analyze_run(src, opt);
  ASSERT_EQ(t.rows(), 3u);
  for (std::size_t r = 0; r < 3; ++r) {
    EXPECT_NEAR(t.find("sigma_g5_ax")->values[r], t.find("app_zz_closed")->values[r], 1e-10 * 60e3);
    EXPECT_NEAR(t.find("app_rad_over_p")->values[r], 1.0, 1e-12);
    EXPECT_TRUE(std::isnan(t.find("eq6_left_ax")->values[r]));  // group (2) absent
  }
  // Bulging: eps_r < 0, eps_v < 0 at constant height, and the axial pressure term grows.
  EXPECT_EQ(t.find("eps_a")->values[2], 0.0);
  EXPECT_LT(t.find("eps_r")->values[2], 0.0);
  EXPECT_LT(t.find("eps_v")->values[2], 0.0);
  EXPECT_NEAR(t.find("eps_v")->values[2], 1 - std::pow(1 - t.find("eps_r")->values[2], 2), 1e-14);
  EXPECT_GT(t.find("sigma_g5_ax")->values[2], t.find("sigma_g5_ax")->values[0]);
  EXPECT_GT(t.find("radius_mid")->values[2], t.find("radius_mid")->values[0]);
  // A fold in frame 1: found when every frame is checked, not with the default sampling. A
  // fold is a state of a membrane without self-contact: noted with its first frame, and the
  // run is analysed (the volume counts the folded part with its sign).
  {
    VectorSource folded(meta, tube_frames(3, true));
    AnalysisOptions every;
    every.self_intersection_every = 1;
    every.source_name = "fold.h5";
    const AnalysisReport rep = analyze_run_report(folded, every);
    EXPECT_EQ(rep.table.rows(), 3u);
    const auto fold = std::find_if(rep.notes.begin(), rep.notes.end(),
                                   [](const std::string& n) { return n.find("self-intersects") != std::string::npos; });
    ASSERT_NE(fold, rep.notes.end());
    EXPECT_NE(fold->find("first in fold.h5: frame 1 (step 1)"), std::string::npos) << *fold;
    EXPECT_NE(fold->find("(1 of 3 frames)"), std::string::npos) << *fold;
  }
  VectorSource folded(meta, tube_frames(3, true));
  const AnalysisReport sampled = analyze_run_report(folded, AnalysisOptions{});
  EXPECT_EQ(sampled.table.rows(), 3u);
  for (const auto& n : sampled.notes) EXPECT_EQ(n.find("self-intersects"), std::string::npos) << n;
}

TEST(AnalyzeRun, BadFramesAreInputErrorsWithTheirLocation) {
  RunMeta meta;
  Frame f;  // no platens, membrane or grains: no height
  VectorSource src(meta, {f});
  AnalysisOptions opt;
  opt.source_name = "run.h5";
  try {
    analyze_run(src, opt);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("run.h5: frame 0 (step 0)"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tx::corrections
