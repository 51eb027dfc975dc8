// Reader throughput: generates a synthetic LIGGGHTS-style `dump custom` series (default 25,000
// atoms x 100 frames, one file per frame, `%g` columns as in the reference cell), then times
//   1. `cat` of the same files to /dev/null (page cache warm: the I/O-bound goal),
//   2. DumpReader alone (tokenise + parse every value),
//   3. the full frame source (Frames with grains and resultants, what analysis consumes),
// and prints MB/s and the peak resident memory. Memory must not grow with the frame count:
// compare `--frames 10` and `--frames 100` (e.g. under /usr/bin/time -v).
//
// Sample runs:
//   tx_bench_readers --dir /tmp/tx_bench_dumps --atoms 25000 --frames 100
//   tx_bench_readers --dir /tmp/tx_bench_dumps --atoms 25000 --frames 100 --skip-generate
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "readers/dump_frame.hpp"
#include "readers/lammps_dump_reader.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

std::vector<fs::path> generate(const fs::path& dir, int atoms, int frames, bool skip) {
  fs::create_directories(dir);
  std::vector<fs::path> files;
  std::mt19937_64 rng(4711);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<char> line(512);
  for (int k = 0; k < frames; ++k) {
    fs::path p = dir / ("atoms." + std::to_string(1000 * k) + ".liggghts");
    files.push_back(p);
    if (skip && fs::exists(p)) continue;
    std::FILE* f = std::fopen(p.c_str(), "w");
    if (!f) {
      std::perror(p.c_str());
      std::exit(1);
    }
    std::fprintf(f, "ITEM: TIMESTEP\n%d\nITEM: NUMBER OF ATOMS\n%d\nITEM: BOX BOUNDS ff ff ff\n", 1000 * k, atoms);
    std::fprintf(f,
                 "-0.02 0.02\n-0.02 0.02\n0 0.08\nITEM: ATOMS id type x y z vx vy vz fx fy fz omegax omegay omegaz "
                 "radius mass \n");
    for (int i = 0; i < atoms; ++i) {
      std::fprintf(f, "%d 1 %g %g %g %g %g %g %g %g %g %g %g %g %g %g \n", i + 1, 0.02 * u(rng), 0.02 * u(rng),
                   0.04 + 0.04 * u(rng), 0.01 * u(rng), 0.01 * u(rng), 0.01 * u(rng), 1e-3 * u(rng), 1e-3 * u(rng),
                   1e-3 * u(rng), 30 * u(rng), 30 * u(rng), 30 * u(rng), 0.00085 * (1 + 0.1 * u(rng)),
                   6e-6 * (1 + 0.2 * u(rng)));
    }
    std::fclose(f);
  }
  return files;
}

double seconds(Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); }

/// CPU seconds (user + sys) of this process, or of its waited-for children.
double cpu_seconds(int who) {
  rusage r{};
  getrusage(who, &r);
  return static_cast<double>(r.ru_utime.tv_sec + r.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(r.ru_utime.tv_usec + r.ru_stime.tv_usec);
}

long peak_rss_mb() {
  rusage r{};
  getrusage(RUSAGE_SELF, &r);
  return r.ru_maxrss / 1024;
}

}  // namespace

int main(int argc, char** argv) {
  fs::path dir = "/tmp/tx_bench_dumps";
  int atoms = 25000, frames = 100;
  bool skip = false;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--dir" && i + 1 < argc)
      dir = argv[++i];
    else if (a == "--atoms" && i + 1 < argc)
      atoms = std::atoi(argv[++i]);
    else if (a == "--frames" && i + 1 < argc)
      frames = std::atoi(argv[++i]);
    else if (a == "--skip-generate")
      skip = true;
    else {
      std::fprintf(stderr, "usage: %s [--dir D] [--atoms N] [--frames F] [--skip-generate]\n", argv[0]);
      return 2;
    }
  }
  // 0. Generate (or reuse) the series.
  std::vector<fs::path> files = generate(dir, atoms, frames, skip);
  double mb = 0;
  for (const fs::path& p : files) mb += static_cast<double>(fs::file_size(p)) / 1e6;
  std::printf("series: %d atoms x %d frames, %zu files, %.1f MB in %s\n", atoms, frames, files.size(), mb, dir.c_str());

  // 1. cat (warm the page cache first so both read from memory).
  std::string cmd = "cat";
  for (const fs::path& p : files) cmd += " '" + p.string() + "'";
  cmd += " > /dev/null";
  if (std::system(cmd.c_str()) != 0) return 1;
  double c0 = cpu_seconds(RUSAGE_CHILDREN);
  Clock::time_point t0 = Clock::now();
  if (std::system(cmd.c_str()) != 0) return 1;
  double t_cat = seconds(t0);
  double c_cat = cpu_seconds(RUSAGE_CHILDREN) - c0;

  // 2. Tokenise + parse only.
  c0 = cpu_seconds(RUSAGE_SELF);
  t0 = Clock::now();
  std::size_t rows = 0;
  {
    tx::readers::DumpReader r(files);
    tx::readers::DumpFrame f;
    while (r.next(f)) rows += f.rows;
  }
  double t_parse = seconds(t0);
  double c_parse = cpu_seconds(RUSAGE_SELF) - c0;
  c0 = cpu_seconds(RUSAGE_SELF);

  // 3. Full frame source.
  t0 = Clock::now();
  std::size_t n = 0;
  double check = 0;
  {
    tx::readers::LammpsDumpSource src(files, {}, tx::readers::DumpFlavor::liggghts);
    while (std::optional<tx::Frame> f = src.next()) {
      ++n;
      check += f->grains.position(2, 0);
    }
  }
  double t_frames = seconds(t0);
  double c_frames = cpu_seconds(RUSAGE_SELF) - c0;
  // Wall-clock MB/s depend on what else runs on the machine; MB per CPU-second do less.
  std::printf("                 wall [s]  wall MB/s   CPU [s]  MB/CPU-s\n");
  std::printf("cat            : %8.3f %10.1f %9.3f %9.1f\n", t_cat, mb / t_cat, c_cat, mb / c_cat);
  std::printf("DumpReader     : %8.3f %10.1f %9.3f %9.1f  (%zu rows)\n", t_parse, mb / t_parse, c_parse, mb / c_parse,
              rows);
  std::printf("frame source   : %8.3f %10.1f %9.3f %9.1f  (%zu frames; check %.3g)\n", t_frames, mb / t_frames,
              c_frames, mb / c_frames, n, check);
  std::printf("frame source vs cat: %.1fx the wall time, %.1fx the CPU time\n", t_frames / t_cat, c_frames / c_cat);
  std::printf("peak RSS       : %ld MB\n", peak_rss_mb());
  return 0;
}
