// Speed of the Love-Weber decomposition (issue 3): a synthetic frame of 25,000 grains and
// ~75,000 grain contacts with a faceted membrane of 2400 facets and all six force groups,
//   1. decompose_frame alone (geometry given),
//   2. frame_geometry (CGAL volume, with and without the self-intersection check),
//   3. both together ("full decomposition", target < 5 ms per frame on one core),
// then frames/s of analyze_run over a 100-frame HDF5 run including the read (RunReader).
//
// Sample runs:
//   tx_bench_decomposition                        # per-frame figures + 100-frame run in /tmp
//   tx_bench_decomposition --frames 20 --repeat 50 --dir /tmp/tx_bench_decomp
#include <Eigen/Geometry>
#include <algorithm>
#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "core/run_io.hpp"
#include "corrections/analysis.hpp"
#include "corrections/decomp_frame.hpp"
#include "corrections/geometry.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using namespace tx;

namespace {

void fill(ForceSet& s, std::size_t n, bool branch) { s.resize(n, branch); }

// Step 1: the synthetic frame (sand sample size: R = 19 mm, H = 76 mm).
Frame synthetic_frame(int grains, int contacts, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0), s(-1.0, 1.0);
  const double R = 0.019, H = 0.076;
  Frame f;
  f.step = seed;
  f.stage = Stage::shear;
  f.grains.position.resize(3, grains);
  f.grains.velocity = Matrix3X::Zero(3, grains);
  f.grains.radius = Eigen::VectorXd::Constant(grains, 0.85e-3);
  f.grains.mass = Eigen::VectorXd::Constant(grains, 6.8e-6);
  for (int i = 0; i < grains; ++i) {
    const double r = R * std::sqrt(u(rng)) * 0.95, t = 2 * std::numbers::pi * u(rng);
    f.grains.position.col(i) << r * std::cos(t), r * std::sin(t), H * u(rng);
    f.grains.id.push_back(i);
  }
  ForceSet& g3 = f.groups[ForceGroup::grain_grain];
  fill(g3, static_cast<std::size_t>(contacts), true);
  for (int c = 0; c < contacts; ++c) {
    const int i = static_cast<int>(u(rng) * grains) % grains, j = (i + 1 + c % 7) % grains;
    g3.body[static_cast<std::size_t>(c)] = i;
    g3.other[static_cast<std::size_t>(c)] = j;
    g3.force.col(c) << s(rng), s(rng), 3 * s(rng);
    g3.branch.col(c) = f.grains.position.col(j) - f.grains.position.col(i);
    g3.point.col(c) = f.grains.position.col(i) + 0.5 * g3.branch.col(c);
  }
  auto boundary = [&](ForceGroup g, int n) {
    ForceSet& b = f.groups[g];
    fill(b, static_cast<std::size_t>(n), false);
    for (int k = 0; k < n; ++k) {
      const int i = static_cast<int>(u(rng) * grains) % grains;
      b.body[static_cast<std::size_t>(k)] = i;
      b.other[static_cast<std::size_t>(k)] = g == ForceGroup::platen_grain ? k % 2 : -1;
      b.force.col(k) << s(rng), s(rng), s(rng);
      b.point.col(k) = f.grains.position.col(i) + 0.8e-3 * Eigen::Vector3d(s(rng), s(rng), s(rng));
    }
  };
  boundary(ForceGroup::platen_grain, 1200);
  boundary(ForceGroup::membrane_grain, 3000);
  f.grain_resultant = Matrix3X::Random(3, grains);
  // Faceted membrane: 40 nodes per row, 31 rows (2400 facets), slightly bulged.
  const int nt = 40, rows = 31;
  MembraneState m;
  m.node_position.resize(3, nt * rows);
  for (int k = 0; k < rows; ++k)
    for (int i = 0; i < nt; ++i) {
      const double z = H * k / (rows - 1), t = std::numbers::pi * (2 * i + (k % 2)) / nt;
      const double r = (R + 0.3e-3) * (1 + 0.05 * std::sin(std::numbers::pi * z / H));
      m.node_position.col(k * nt + i) << r * std::cos(t), r * std::sin(t), z;
      m.node_ring.push_back(k == 0 ? 0 : (k == rows - 1 ? 1 : -1));
    }
  auto id = [&](int k, int i) { return static_cast<std::int64_t>(k * nt + (i % nt)); };
  m.facets.resize(3, 2 * nt * (rows - 1));
  Eigen::Index t = 0;
  for (int k = 0; k + 1 < rows; ++k)
    for (int i = 0; i < nt; ++i) {
      if (k % 2 == 0) {
        m.facets.col(t++) << id(k, i), id(k, i + 1), id(k + 1, i);
        m.facets.col(t++) << id(k, i + 1), id(k + 1, i + 1), id(k + 1, i);
      } else {
        m.facets.col(t++) << id(k, i), id(k + 1, i + 1), id(k + 1, i);
        m.facets.col(t++) << id(k, i), id(k, i + 1), id(k + 1, i + 1);
      }
    }
  f.groups[ForceGroup::fluid_membrane] = corrections::fluid_pressure_forces(m.node_position, m.facets, 60e3);
  ForceSet& g6 = f.groups[ForceGroup::membrane_internal];
  fill(g6, static_cast<std::size_t>(3 * m.facets.cols()), true);
  for (Eigen::Index k = 0; k < 3 * m.facets.cols(); ++k) {
    const std::int64_t v = m.facets(k % 3, k / 3);
    g6.body[static_cast<std::size_t>(k)] = v;
    g6.other[static_cast<std::size_t>(k)] = -1;
    g6.force.col(k) << s(rng), s(rng), s(rng);
    g6.point.col(k) = m.node_position.col(v);
    g6.branch.col(k) = f.groups[ForceGroup::fluid_membrane].point.col(k / 3) - m.node_position.col(v);
  }
  ForceSet& g4 = f.groups[ForceGroup::oring];
  fill(g4, 2 * nt, false);
  for (int k = 0; k < 2 * nt; ++k) {
    const std::int64_t v = k < nt ? k : (rows - 1) * nt + (k - nt);
    g4.body[static_cast<std::size_t>(k)] = v;
    g4.other[static_cast<std::size_t>(k)] = k < nt ? 0 : 1;
    g4.force.col(k) << s(rng), s(rng), s(rng);
    g4.point.col(k) = m.node_position.col(v);
  }
  f.membrane_resultant = Matrix3X::Random(3, m.node_position.cols());
  m.node_velocity = Matrix3X::Zero(3, m.node_position.cols());
  f.membrane = m;
  PlatenState pl;
  pl.top_z = H;
  f.platens = pl;
  return f;
}

double cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

// Median wall time and median CPU time of this thread [ms]: the host is shared, so the CPU
// time is the figure for "one core".
template <class F>
std::pair<double, double> time_ms(int repeat, F&& fn) {
  std::vector<double> t, c;
  for (int r = 0; r < repeat; ++r) {
    const auto a = Clock::now();
    const double c0 = cpu_ms();
    fn();
    c.push_back(cpu_ms() - c0);
    t.push_back(std::chrono::duration<double, std::milli>(Clock::now() - a).count());
  }
  std::sort(t.begin(), t.end());
  std::sort(c.begin(), c.end());
  return {t[t.size() / 2], c[c.size() / 2]};
}

/// Steps 2-3: per-frame timings (median and min of `repeat`); returns a sum that keeps the work.
double time_frames(const Frame& f, const RunMeta& meta, int repeat) {
  corrections::GeometryOptions with_si, no_si;
  no_si.check_self_intersection = false;
  corrections::FrameGeometry geo = corrections::frame_geometry(f, meta, with_si, "bench");
  double sink = 0;
  auto [d_med, d_min] = time_ms(repeat, [&] { sink += corrections::decompose_frame(f, meta, geo).volume; });
  auto [g_med, g_min] = time_ms(repeat, [&] { sink += corrections::frame_geometry(f, meta, with_si, "bench").volume; });
  auto [n_med, n_min] = time_ms(repeat, [&] { sink += corrections::frame_geometry(f, meta, no_si, "bench").volume; });
  auto [t_med, t_min] = time_ms(repeat, [&] {
    const corrections::FrameGeometry g = corrections::frame_geometry(f, meta, with_si, "bench");
    sink += corrections::decompose_frame(f, meta, g).volume;
  });
  std::printf("decompose_frame:                 %7.3f ms wall, %7.3f ms CPU (medians)\n", d_med, d_min);
  std::printf("frame_geometry (self-intersect): %7.3f ms wall, %7.3f ms CPU (medians)\n", g_med, g_min);
  std::printf("frame_geometry (no SI check):    %7.3f ms wall, %7.3f ms CPU (medians)\n", n_med, n_min);
  auto [u_med, u_min] = time_ms(repeat, [&] {
    const corrections::FrameGeometry g = corrections::frame_geometry(f, meta, no_si, "bench");
    sink += corrections::decompose_frame(f, meta, g).volume;
  });
  std::printf("full decomposition, SI check:    %7.3f ms wall, %7.3f ms CPU (medians)\n", t_med, t_min);
  std::printf("full decomposition, no SI check: %7.3f ms wall, %7.3f ms CPU (medians)  (target < 5 ms)\n", u_med,
              u_min);
  return sink;
}

/// analyze_run on an in-memory source (no I/O), default options (SI check 1 frame in 10).
void time_in_memory_analysis(const Frame& f, const RunMeta& meta, int frames) {
  struct Repeat : FrameSource {
    const RunMeta& m;
    const Frame& fr;
    int left;
    Repeat(const RunMeta& mm, const Frame& ff, int n) : m(mm), fr(ff), left(n) {}
    const RunMeta& meta() const override { return m; }
    std::optional<Frame> next() override {
      if (left-- <= 0) return std::nullopt;
      return fr;
    }
  } src(meta, f, frames);
  const auto a0 = Clock::now();
  const double c0 = cpu_ms();
  const Table t0 = corrections::analyze_run(src, corrections::AnalysisOptions{});
  const double cpu0 = (cpu_ms() - c0) / static_cast<double>(t0.rows());
  const double s0 = std::chrono::duration<double>(Clock::now() - a0).count();
  std::printf("analyze_run, %d in-memory frames (frame copy included): %.1f ms/frame wall, %.1f ms/frame CPU\n", frames,
              1e3 * s0 / static_cast<double>(t0.rows()), cpu0);
}

/// Step 4: a run of `frames` frames, then read + analyse it.
void time_run_file(const Frame& f, const RunMeta& meta, int frames, const fs::path& dir) {
  fs::create_directories(dir);
  const fs::path run = dir / "bench_run.h5";
  fs::remove(run);
  {
    RunWriterOptions wo;
    wo.deflate_level = 0;
    wo.overwrite = true;
    RunWriter w(run, meta, wo);
    for (int k = 0; k < frames; ++k) {
      Frame fk = f;
      fk.step = k;
      w.append(fk);
    }
    w.finish();
  }
  const double mb = static_cast<double>(fs::file_size(run)) / 1e6;
  const auto a = Clock::now();
  const double ca = cpu_ms();
  RunReader reader(run);
  corrections::AnalysisOptions opt;
  opt.source_name = run.string();
  const Table t = corrections::analyze_run(reader, opt);
  const double s = std::chrono::duration<double>(Clock::now() - a).count();
  const double cs = (cpu_ms() - ca) * 1e-3;
  const auto b = Clock::now();
  const double cb = cpu_ms();
  RunReader reader2(run);
  std::size_t n = 0;
  while (auto fr = reader2.next()) n += fr->grains.size() > 0;
  const double s_read = std::chrono::duration<double>(Clock::now() - b).count();
  const double cs_read = (cpu_ms() - cb) * 1e-3;
  std::printf(
      "%d-frame run (%.0f MB, page cache warm): read + analyse %.2f s wall (%.1f frames/s), %.2f s CPU (%.1f "
      "frames/s)\n",
      frames, mb, s, static_cast<double>(t.rows()) / s, cs, static_cast<double>(t.rows()) / cs);
  std::printf("  read alone: %.2f s wall (%.1f frames/s), %.2f s CPU (%.1f frames/s)\n", s_read,
              static_cast<double>(n) / s_read, cs_read, static_cast<double>(n) / cs_read);
  fs::remove_all(dir);
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 100, repeat = 30, grains = 25000, contacts = 75000;
  fs::path dir = fs::temp_directory_path() / "tx_bench_decomposition";
  for (int a = 1; a + 1 < argc; a += 2) {
    const std::string k = argv[a];
    if (k == "--frames")
      frames = std::atoi(argv[a + 1]);
    else if (k == "--repeat")
      repeat = std::atoi(argv[a + 1]);
    else if (k == "--grains")
      grains = std::atoi(argv[a + 1]);
    else if (k == "--contacts")
      contacts = std::atoi(argv[a + 1]);
    else if (k == "--dir")
      dir = argv[a + 1];
    else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 2;
    }
  }
  RunMeta meta;
  meta.name = "bench";
  meta.confining_pressure = 60e3;
  meta.initial_height = 0.076;
  meta.initial_diameter = 0.038;
  meta.lateral_boundary = "faceted_membrane";
  const Frame f = synthetic_frame(grains, contacts, 1);
  std::printf("frame: %d grains, %d contacts, %zu membrane->grain, %ld facets, %zu membrane internal\n", grains,
              contacts, f.groups.at(ForceGroup::membrane_grain).size(), static_cast<long>(f.membrane->facets.cols()),
              f.groups.at(ForceGroup::membrane_internal).size());

  // Steps 2-3: per-frame timings (median and min of `repeat`).
  const double sink = time_frames(f, meta, repeat);
  time_in_memory_analysis(f, meta, frames);

  // Step 4: a run of `frames` frames, then read + analyse it.
  time_run_file(f, meta, frames, dir);
  return sink > 0 ? 0 : 1;
}
