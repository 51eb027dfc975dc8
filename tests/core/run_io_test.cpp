#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include "core/error.hpp"
#include "core/run_io.hpp"
#include "test_frames.hpp"

namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace tx {
namespace {

fs::path temp_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("tx_core_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

template <class A, class B>
bool same_bits(const A& a, const B& b) {
  if (a.size() != b.size() || a.rows() != b.rows()) return false;
  return a.size() == 0 || std::memcmp(a.data(), b.data(), sizeof(*a.data()) * static_cast<std::size_t>(a.size())) == 0;
}

void expect_frames_identical(const Frame& a, const Frame& b) {
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(std::memcmp(&a.time, &b.time, sizeof(double)), 0);
  EXPECT_EQ(a.stage, b.stage);
  EXPECT_TRUE(same_bits(a.grains.position, b.grains.position));
  EXPECT_TRUE(same_bits(a.grains.velocity, b.grains.velocity));
  EXPECT_TRUE(same_bits(a.grains.angular_velocity, b.grains.angular_velocity));
  EXPECT_TRUE(same_bits(a.grains.radius, b.grains.radius));
  EXPECT_TRUE(same_bits(a.grains.mass, b.grains.mass));
  EXPECT_EQ(a.grains.id, b.grains.id);
  ASSERT_EQ(a.grain_resultant.has_value(), b.grain_resultant.has_value());
  if (a.grain_resultant) {
    EXPECT_TRUE(same_bits(*a.grain_resultant, *b.grain_resultant));
  }
  ASSERT_EQ(a.groups.size(), b.groups.size());
  for (const auto& [g, fa] : a.groups) {
    const ForceSet* fb = b.group(g);
    ASSERT_NE(fb, nullptr) << group_name(g);
    EXPECT_TRUE(same_bits(fa.force, fb->force)) << group_name(g);
    EXPECT_TRUE(same_bits(fa.point, fb->point));
    EXPECT_TRUE(same_bits(fa.branch, fb->branch));
    EXPECT_EQ(fa.body, fb->body);
    EXPECT_EQ(fa.other, fb->other);
  }
  ASSERT_EQ(a.membrane.has_value(), b.membrane.has_value());
  if (a.membrane) {
    EXPECT_EQ(a.membrane->kind, b.membrane->kind);
    EXPECT_TRUE(same_bits(a.membrane->node_position, b.membrane->node_position));
    EXPECT_TRUE(same_bits(a.membrane->node_velocity, b.membrane->node_velocity));
    EXPECT_TRUE(same_bits(a.membrane->node_mass, b.membrane->node_mass));
    EXPECT_TRUE(same_bits(a.membrane->node_radius, b.membrane->node_radius));
    EXPECT_EQ(a.membrane->node_ring, b.membrane->node_ring);
    EXPECT_TRUE(a.membrane->facets == b.membrane->facets);
    EXPECT_TRUE(a.membrane->bonds == b.membrane->bonds);
  }
  ASSERT_EQ(a.membrane_resultant.has_value(), b.membrane_resultant.has_value());
  if (a.membrane_resultant) {
    EXPECT_TRUE(same_bits(*a.membrane_resultant, *b.membrane_resultant));
  }
  ASSERT_EQ(a.platens.has_value(), b.platens.has_value());
  if (a.platens) {
    EXPECT_EQ(a.platens->bottom_z, b.platens->bottom_z);
    EXPECT_EQ(a.platens->top_z, b.platens->top_z);
    EXPECT_EQ(a.platens->bottom_velocity, b.platens->bottom_velocity);
    EXPECT_EQ(a.platens->top_velocity, b.platens->top_velocity);
    EXPECT_TRUE(a.platens->bottom_force == b.platens->bottom_force);
    EXPECT_TRUE(a.platens->top_force == b.platens->top_force);
  }
  ASSERT_EQ(a.energy.has_value(), b.energy.has_value());
  if (a.energy) {
    EXPECT_EQ(a.energy->boundary_work, b.energy->boundary_work);
    EXPECT_EQ(a.energy->elastic, b.energy->elastic);
    EXPECT_EQ(a.energy->kinetic, b.energy->kinetic);
    EXPECT_EQ(a.energy->dissipated, b.energy->dissipated);
  }
  EXPECT_EQ(a.scalars, b.scalars);
  ASSERT_EQ(a.restart.size(), b.restart.size());
  for (const auto& [k, m] : a.restart) EXPECT_TRUE(same_bits(m, b.restart.at(k))) << k;
}

fs::path write_random_run(const fs::path& dir, int frames, std::vector<Frame>* out, int n_grains = 40) {
  std::mt19937 rng(42);
  const fs::path p = dir / "run.h5";
  RunWriter w(p, testing::full_meta());
  for (int k = 0; k < frames; ++k) {
    Frame f = testing::random_full_frame(rng, n_grains, 12, k);
    w.append(f);
    if (out) out->push_back(std::move(f));
  }
  w.finish();
  return p;
}

TEST(RunIo, EveryFieldRoundTripsBitIdentical) {
  const fs::path dir = temp_dir("roundtrip");
  std::vector<Frame> frames;
  const fs::path p = write_random_run(dir, 3, &frames);
  RunReader r(p);
  const RunMeta m0 = testing::full_meta();
  const RunMeta& m = r.meta();
  EXPECT_EQ(m.name, m0.name);
  EXPECT_EQ(m.producer, m0.producer);
  EXPECT_EQ(m.producer_version, m0.producer_version);
  EXPECT_EQ(m.scene_text, m0.scene_text);
  EXPECT_EQ(m.lateral_boundary, m0.lateral_boundary);
  EXPECT_EQ(m.initial_height, m0.initial_height);
  EXPECT_EQ(m.initial_diameter, m0.initial_diameter);
  EXPECT_EQ(m.confining_pressure, m0.confining_pressure);
  EXPECT_EQ(m.timestep, m0.timestep);
  ASSERT_TRUE(m.membrane);
  EXPECT_EQ(m.membrane->youngs_modulus, 1.4e6);
  EXPECT_EQ(m.membrane->thickness, 0.3e-3);
  EXPECT_EQ(m.membrane->poisson_ratio, 0.3);
  EXPECT_EQ(m.membrane->model, "faceted");
  ASSERT_TRUE(m.gravity);
  EXPECT_EQ((*m.gravity)[2], -9.81);
  EXPECT_EQ(m.provenance, m0.provenance);
  ASSERT_EQ(r.frame_count(), 3u);
  for (std::size_t k = 0; k < 3; ++k) expect_frames_identical(frames[k], r.frame(k));
  // Streaming interface gives the same frames, then ends.
  int n = 0;
  while (auto f = r.next()) expect_frames_identical(frames[static_cast<std::size_t>(n++)], *f);
  EXPECT_EQ(n, 3);
}

TEST(RunIo, CompressedLargeDatasetsRoundTrip) {
  const fs::path dir = temp_dir("large");
  std::vector<Frame> frames;
  const fs::path p = write_random_run(dir, 2, &frames, 5000);  // above the 4096-row deflate threshold
  RunReader r(p);
  for (std::size_t k = 0; k < 2; ++k) expect_frames_identical(frames[k], r.frame(k));
}

TEST(RunIo, AbsentPartsStayAbsent) {
  const fs::path dir = temp_dir("absent");
  RunMeta meta;
  meta.producer = "x";
  Frame f;
  f.grains.position = Matrix3X::Zero(3, 2);
  f.grains.radius = Eigen::VectorXd::Constant(2, 1e-3);
  ForceSet gg;
  gg.resize(1, true);
  gg.force.setZero();
  gg.point.setZero();
  gg.branch.setOnes();
  gg.body = {0};
  gg.other = {1};
  f.groups.emplace(ForceGroup::grain_grain, gg);
  {
    RunWriter w(dir / "a.h5", meta);
    w.append(f);
    w.finish();
  }
  RunReader r(dir / "a.h5");
  EXPECT_FALSE(r.meta().membrane);
  EXPECT_FALSE(r.meta().gravity);
  const Frame g = r.frame(0);
  EXPECT_EQ(g.groups.size(), 1u);
  EXPECT_TRUE(g.has(ForceGroup::grain_grain));
  EXPECT_FALSE(g.has(ForceGroup::platen_grain));
  EXPECT_FALSE(g.membrane);
  EXPECT_FALSE(g.platens);
  EXPECT_FALSE(g.energy);
  EXPECT_FALSE(g.grain_resultant);
  EXPECT_EQ(g.grains.velocity.cols(), 0);
}

TEST(RunIo, TruncatedFilesReadCompleteFramesOrFailClearly) {
  const fs::path dir = temp_dir("trunc");
  std::vector<Frame> frames;
  const fs::path p = write_random_run(dir, 4, &frames, 300);
  const auto size = fs::file_size(p);
  std::string bytes(size, '\0');
  {
    std::ifstream in(p, std::ios::binary);
    in.read(bytes.data(), static_cast<std::streamsize>(size));
  }
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::size_t> off(0, size - 1);
  std::vector<std::size_t> offsets{0, 1, 8, 100, 512, 2048, size / 2, size - 1};
  while (offsets.size() < 32) offsets.push_back(off(rng));
  int errors = 0, reads = 0;
  for (std::size_t o : offsets) {
    const fs::path t = dir / ("t" + std::to_string(o) + ".h5");
    {
      std::ofstream out(t, std::ios::binary);
      out.write(bytes.data(), static_cast<std::streamsize>(o));
    }
    try {
      RunReader r(t);
      for (std::size_t k = 0; k < r.frame_count(); ++k) expect_frames_identical(frames[k], r.frame(k));
      ++reads;
    } catch (const InputError& e) {
      ++errors;
      EXPECT_THAT(e.what(), HasSubstr(t.string())) << "error must name the file";
    }
  }
  EXPECT_EQ(errors + reads, static_cast<int>(offsets.size()));
  EXPECT_GT(errors, 0);
}

TEST(RunIo, WrongShapeNamesFileAndDataset) {
  const fs::path dir = temp_dir("shape");
  const fs::path p = write_random_run(dir, 2, nullptr);
  {  // replace /frames/1/groups/grain_grain/force by an (N,2) dataset
    hid_t f = H5Fopen(p.string().c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    ASSERT_GE(H5Ldelete(f, "/frames/1/groups/grain_grain/force", H5P_DEFAULT), 0);
    hsize_t dims[2] = {8, 2};
    hid_t s = H5Screate_simple(2, dims, nullptr);
    hid_t d =
        H5Dcreate2(f, "/frames/1/groups/grain_grain/force", H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    std::vector<double> zeros(16, 0.0);
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, zeros.data());
    H5Dclose(d);
    H5Sclose(s);
    H5Fclose(f);
  }
  RunReader r(p);
  EXPECT_NO_THROW(r.frame(0));
  try {
    r.frame(1);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              p.string() + ": /frames/1/groups/grain_grain/force: expected shape (N,3), got (8,2)");
  }
}

TEST(RunIo, NanInDatasetIsRejectedNamingTheField) {
  const fs::path dir = temp_dir("nan");
  const fs::path p = write_random_run(dir, 1, nullptr);
  {
    hid_t f = H5Fopen(p.string().c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    hid_t d = H5Dopen2(f, "/frames/0/grains/radius", H5P_DEFAULT);
    std::vector<double> r(40, 1e-3);
    r[17] = std::nan("");
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, r.data());
    H5Dclose(d);
    H5Fclose(f);
  }
  RunReader r(p);
  try {
    r.frame(0);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(p.string() + ": /frames/0: grains/radius"));
    EXPECT_THAT(e.what(), HasSubstr("not finite"));
  }
}

/// Replaces dataset `path` of run `p` by one of `type` holding `n` values `value`.
void replace_dataset(const fs::path& p, const char* path, hid_t type, hid_t mem, hsize_t n, const void* data) {
  hid_t f = H5Fopen(p.string().c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  ASSERT_GE(H5Ldelete(f, path, H5P_DEFAULT), 0);
  hid_t s = H5Screate_simple(1, &n, nullptr);
  hid_t d = H5Dcreate2(f, path, type, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (n) H5Dwrite(d, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
  H5Dclose(d);
  H5Sclose(s);
  H5Fclose(f);
}

std::string frame_error(const fs::path& p, std::size_t k) {
  try {
    RunReader r(p);
    (void)r.frame(k);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(RunIo, DatasetsOfTheWrongTypeAreRefusedNotConverted) {
  const fs::path dir = temp_dir("types");
  const fs::path p = write_random_run(dir, 1, nullptr);
  // integer radii: HDF5 would convert them silently (issue 16)
  const std::vector<long long> ints(40, 1);
  replace_dataset(p, "/frames/0/grains/radius", H5T_STD_I64LE, H5T_NATIVE_LLONG, 40, ints.data());
  EXPECT_EQ(frame_error(p, 0), p.string() +
                                   ": /frames/0/grains/radius: expected floating-point values (float64 in the "
                                   "run format), got a dataset of integer type");
  // positions as strings: named as such, not "truncated or corrupt"
  const fs::path q = write_random_run(temp_dir("strings"), 1, nullptr);
  {
    hid_t f = H5Fopen(q.string().c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    H5Ldelete(f, "/frames/0/grains/position", H5P_DEFAULT);
    hsize_t dims[2] = {40, 3};
    hid_t s = H5Screate_simple(2, dims, nullptr), t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, 8);
    const std::string text(40 * 3 * 8, '1');
    hid_t d = H5Dcreate2(f, "/frames/0/grains/position", t, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, text.data());
    H5Dclose(d);
    H5Tclose(t);
    H5Sclose(s);
    H5Fclose(f);
  }
  EXPECT_THAT(frame_error(q, 0), HasSubstr("/frames/0/grains/position: expected floating-point values"));
  EXPECT_THAT(frame_error(q, 0), HasSubstr("got a dataset of string type"));
}

TEST(RunIo, AFrameWithoutGrainsIsRefused) {
  const fs::path p = write_random_run(temp_dir("zero"), 1, nullptr);
  {
    hid_t f = H5Fopen(p.string().c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    H5Ldelete(f, "/frames/0/grains/position", H5P_DEFAULT);
    hsize_t dims[2] = {0, 3};
    hid_t s = H5Screate_simple(2, dims, nullptr);
    hid_t d = H5Dcreate2(f, "/frames/0/grains/position", H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dclose(d);
    H5Sclose(s);
    H5Fclose(f);
  }
  EXPECT_EQ(frame_error(p, 0),
            p.string() + ": /frames/0/grains/position: the frame has no grains (0 rows): nothing to analyse");
}

TEST(RunIo, NonFinitePlatenStateIsRejectedLikeEveryDataset) {
  std::mt19937 rng(3);
  Frame f = testing::random_full_frame(rng, 10, 4, 0);
  ASSERT_TRUE(f.platens);
  f.platens->top_force.x() = std::nan("");
  EXPECT_THAT(
      [&] { validate_frame(f, "run.h5: /frames/0"); },
      ::testing::ThrowsMessage<InputError>(HasSubstr("run.h5: /frames/0: platens/force: value nan at element 3")));
  f.platens->top_force.x() = 0;
  f.platens->bottom_z = INFINITY;
  EXPECT_THAT([&] { validate_frame(f, "x"); }, ::testing::ThrowsMessage<InputError>(HasSubstr("platens/z")));
}

TEST(RunIo, ALeftoverOfANonResumableWriterIsReplacedOnlyWhenAsked) {
  const fs::path dir = temp_dir("leftover");
  const fs::path q = dir / "c.h5";
  std::ofstream(dir / "c.h5.partial") << "leftover";
  RunWriterOptions o;
  o.resumable = false;
  EXPECT_THAT([&] { RunWriter w(q, testing::full_meta(), o); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("delete it, or replace it with --overwrite")));
  o.overwrite = true;
  {
    RunWriter w(q, testing::full_meta(), o);
    w.finish();
  }
  EXPECT_TRUE(fs::exists(q));
  EXPECT_FALSE(fs::exists(dir / "c.h5.partial"));
}

TEST(RunIo, RejectsWrongSchemaAndForeignFiles) {
  const fs::path dir = temp_dir("schema");
  const fs::path p = write_random_run(dir, 1, nullptr);
  {
    hid_t f = H5Fopen(p.string().c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    hid_t a = H5Aopen(f, "schema_version", H5P_DEFAULT);
    std::int64_t v = 99;
    H5Awrite(a, H5T_NATIVE_INT64, &v);
    H5Aclose(a);
    H5Fclose(f);
  }
  EXPECT_THAT([&] { RunReader r(p); }, ::testing::ThrowsMessage<InputError>(HasSubstr("schema_version 99")));
  const fs::path text = dir / "notes.h5";
  std::ofstream(text) << "hello";
  EXPECT_THAT([&] { RunReader r(text); }, ::testing::ThrowsMessage<InputError>(HasSubstr("not a readable HDF5")));
  EXPECT_THAT([&] { RunReader r(dir / "missing.h5"); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("no such file")));
}

TEST(RunIo, NeverOverwritesAnExistingRunOrPartial) {
  const fs::path dir = temp_dir("overwrite");
  const fs::path p = write_random_run(dir, 1, nullptr);
  const auto size = fs::file_size(p);
  EXPECT_THROW(RunWriter(p, testing::full_meta()), InputError);
  EXPECT_EQ(fs::file_size(p), size);
  const fs::path q = dir / "other.h5";
  { RunWriter w(q, testing::full_meta()); }  // abandoned: .partial stays
  EXPECT_TRUE(fs::exists(dir / "other.h5.partial"));
  EXPECT_FALSE(fs::exists(q));
  EXPECT_THAT([&] { RunWriter w(q, testing::full_meta()); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("--resume")));
}

TEST(RunIo, ResumeDropsIncompleteFrameAndContinues) {
  const fs::path dir = temp_dir("resume");
  const fs::path p = dir / "run.h5";
  std::mt19937 rng(3);
  std::vector<Frame> frames;
  for (int k = 0; k < 4; ++k) frames.push_back(testing::random_full_frame(rng, 20, 6, k));
  {
    RunWriter w(p, testing::full_meta());
    w.append(frames[0]);
    w.append(frames[1]);
  }
  {  // simulate a writer killed inside frame 2: a group without `complete`
    hid_t f = H5Fopen((p.string() + ".partial").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    hid_t g = H5Gcreate2(f, "/frames/2", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Gclose(g);
    H5Fclose(f);
  }
  {
    RunReader r(p.string() + ".partial");
    EXPECT_EQ(r.frame_count(), 2u);
  }
  auto w = RunWriter::resume(p);
  EXPECT_EQ(w->frame_count(), 2u);
  w->append(frames[2]);
  w->append(frames[3]);
  w->finish();
  RunReader r(p);
  ASSERT_EQ(r.frame_count(), 4u);
  for (std::size_t k = 0; k < 4; ++k) expect_frames_identical(frames[k], r.frame(k));
}

// A writer killed with SIGKILL at a random moment leaves a file whose complete frames all read.
TEST(RunIo, SigkilledWriterLeavesReadableFrames) {
  const fs::path dir = temp_dir("kill");
  // Kill times in units of the measured time per frame (this build may be slow: sanitizers).
  const auto t0 = std::chrono::steady_clock::now();
  std::uintmax_t header_bytes = 0;  // the file once the header is flushed, before any frame
  {
    std::mt19937 rng(42);
    RunWriter w(dir / "timing.h5", testing::full_meta());
    header_bytes = fs::file_size(dir / "timing.h5.partial");
    for (int k = 0; k < 3; ++k) w.append(testing::random_full_frame(rng, 2000, 200, k));
  }
  const double frame_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / 3;
  std::mt19937 delays(11);
  std::uniform_real_distribution<double> frames_before_kill(0.3, 6.0);
  int total_frames = 0;
  double stretch = 1;  // a loaded machine (ctest -j, CI) runs the child slower than the timing run
  int trial = 0;
  for (; trial < 6 || (total_frames == 0 && trial < 14); ++trial) {
    if (trial >= 6) stretch *= 2;  // no frame yet: kill later, until one trial gets past a frame
    const fs::path p = dir / ("run" + std::to_string(trial) + ".h5");
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      std::mt19937 rng(42);
      RunWriter w(p, testing::full_meta());
      for (int k = 0;; ++k) w.append(testing::random_full_frame(rng, 2000, 200, k));
    }
    std::this_thread::sleep_for(
        std::chrono::duration<double, std::milli>(stretch * frame_ms * frames_before_kill(delays)));
    ::kill(child, SIGKILL);
    int status = 0;
    ::waitpid(child, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status));
    const fs::path partial = p.string() + ".partial";
    if (!fs::exists(partial)) continue;  // killed before the file was created
    std::mt19937 rng(42);
    try {
      RunReader r(partial);
      for (std::size_t k = 0; k < r.frame_count(); ++k)
        expect_frames_identical(testing::random_full_frame(rng, 2000, 200, static_cast<int>(k)), r.frame(k));
      total_frames += static_cast<int>(r.frame_count());
    } catch (const InputError& e) {
      // Only acceptable if the kill hit before the header was flushed: no frame had been
      // written, so none is lost (the file is then at most the header's size).
      EXPECT_LE(fs::file_size(partial), header_bytes) << e.what();
    }
  }
  EXPECT_GT(total_frames, 0) << "no trial got past the first frame; lengthen the delays";
  std::printf("[sigkill] header %ju bytes, %d complete frames read over %d kills\n", header_bytes, total_frames, trial);
}

TEST(AnalysisTable, RoundTripsThroughRunFile) {
  const fs::path dir = temp_dir("analysis");
  const fs::path p = write_random_run(dir, 1, nullptr);
  Table t;
  t.add("eps_a", "1").values = {0.0, 0.01};
  t.add("sigma_zz_membrane", "Pa").values = {std::nan(""), std::nan("")};
  write_analysis_table(p, "decomposition", t);
  write_analysis_table(p, "decomposition", t);  // replacing works
  const Table u = read_analysis_table(p, "decomposition");
  ASSERT_EQ(u.columns().size(), 2u);
  EXPECT_EQ(u.columns()[0].name, "eps_a");
  EXPECT_EQ(u.columns()[1].unit, "Pa");
  EXPECT_EQ(u.columns()[0].values[1], 0.01);
  EXPECT_TRUE(std::isnan(u.columns()[1].values[0]));
}

}  // namespace
}  // namespace tx
