// tx_sim_bench: timed run of the DEM grain system on the peer benchmark scene
// (../shared/reference/lammps/bench.lmp and ../liggghts/bench.lig): a periodic packing
// pack_N*.data at 100 kPa, Hertz-Mindlin E = 70 GPa, nu = 0.2, mu = 0.2, e = 0.5, dt = 2e-7 s,
// skin 0.2 mm, 2000 untimed warm-up steps, then NSTEPS timed steps while the box is shortened
// along z at 0.05 1/s (x, y fixed, affine remap). Prints particle-timesteps/s per core and a
// profile (pair forces / integration / neighbour builds) for each thread count.
// Usage: tx_sim_bench [DATA] [NSTEPS] [THREADS...]      e.g. tx_sim_bench pack_N5000.data 5000 1 2
#include <omp.h>

#include <sys/resource.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "sim/dem_system.hpp"

namespace {
struct Packing {
  Eigen::Vector3d lo, hi;
  tx::Matrix3X x;
  Eigen::VectorXd r, m;
};

Packing read_data(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  Packing p;
  std::string line;
  long n = 0;
  bool atoms = false;
  std::vector<double> rows;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    if (!atoms) {
      if (line.find("atoms") != std::string::npos) s >> n;
      for (int d = 0; d < 3; ++d) {
        const char* tag[] = {"xlo", "ylo", "zlo"};
        if (line.find(tag[d]) != std::string::npos) s >> p.lo[d] >> p.hi[d];
      }
      if (line.rfind("Atoms", 0) == 0) atoms = true;
      continue;
    }
    double id, type, dia, rho, x, y, z;
    if (s >> id >> type >> dia >> rho >> x >> y >> z) {
      rows.insert(rows.end(), {dia, rho, x, y, z});
    }
  }
  if (static_cast<long>(rows.size()) != 5 * n)
    throw std::runtime_error(path + ": expected " + std::to_string(n) + " atoms");
  p.x.resize(3, n);
  p.r.resize(n);
  p.m.resize(n);
  for (long i = 0; i < n; ++i) {
    const double* q = &rows[5 * i];
    p.r[i] = q[0] / 2;
    p.m[i] = q[1] * M_PI / 6 * q[0] * q[0] * q[0];
    p.x.col(i) = Eigen::Vector3d(q[2], q[3], q[4]);
  }
  return p;
}

double cpu_seconds() {  // user+sys CPU of the process (robust against a busy machine)
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// FNV-1a of the grain state's bytes: equal hashes = bitwise equal runs (kernel changes that
// must not change results are checked with it, old and new binary on the same input)
std::uint64_t state_hash(const tx::sim::DemSystem& d) {
  std::uint64_t h = 1469598103934665603ull;
  auto add = [&](const double* p, Eigen::Index n) {
    const auto* b = reinterpret_cast<const unsigned char*>(p);
    for (Eigen::Index k = 0; k < n * static_cast<Eigen::Index>(sizeof(double)); ++k) h = (h ^ b[k]) * 1099511628211ull;
  };
  add(d.position.data(), d.position.size());
  add(d.velocity.data(), d.velocity.size());
  add(d.angular_velocity.data(), d.angular_velocity.size());
  const double e = d.dissipated_energy();
  add(&e, 1);
  return h;
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
}  // namespace

int main(int argc, char** argv) {
  const std::string data = argc > 1 ? argv[1] : std::string(TX_SHARED_DIR) + "/reference/lammps/data/pack_N5000.data";
  const long nsteps = argc > 2 ? std::atol(argv[2]) : 5000;
  std::vector<int> threads;
  for (int i = 3; i < argc; ++i) threads.push_back(std::atoi(argv[i]));
  if (threads.empty()) threads = {1, 2};
  const Packing p = read_data(data);
  const long n = p.x.cols();
  const double dt = 2e-7, erate = -0.05;
  double base = 0;
  std::printf("# tx_sim_bench %s N=%ld warmup=2000 timed=%ld dt=%g\n", data.c_str(), n, nsteps, dt);
  for (int nt : threads) {
    omp_set_num_threads(nt);
    tx::sim::DemSystem dem;
    tx::sim::DemSystem::Config c;
    c.grain_grain = tx::sim::contact::HertzMindlin::make(70e9, 0.2, 70e9, 0.2, 0.2, 0.5);
    c.skin = 2e-4;
    c.periodic = true;
    c.box_lo = p.lo;
    c.box_hi = p.hi;
    c.bottom_platen = c.top_platen = false;
    dem.set_config(c);
    dem.set_grains(p.x, p.r, p.m);
    // like LAMMPS' default atom sort: spatial order once at the start
    dem.spatial_sort();
    dem.compute_forces(dt);
    for (long s = 0; s < 2000; ++s) {
      dem.kick_drift(dt);
      dem.compute_forces(dt);
      dem.kick(dt);
    }
    const std::size_t rebuilds0 = dem.rebuild_count();
    const double lz0 = p.hi[2] - p.lo[2];
    double t_int = 0, t_pair = 0;
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpu_seconds();
    for (long s = 1; s <= nsteps; ++s) {
      const auto a = std::chrono::steady_clock::now();
      dem.set_box_height(lz0 * (1 + erate * dt * static_cast<double>(s)));
      dem.kick_drift(dt);
      const auto b = std::chrono::steady_clock::now();
      dem.compute_forces(dt, s == nsteps);
      const auto c2 = std::chrono::steady_clock::now();
      dem.kick(dt);
      t_int += std::chrono::duration<double>(b - a).count() + seconds_since(c2);
      t_pair += std::chrono::duration<double>(c2 - b).count();
    }
    const double wall = seconds_since(t0), cpu = cpu_seconds() - c0;
    // virial pressure, compression positive: -(1/3V) sum f . (x_j - x_i)
    tx::ForceSet g;
    dem.grain_grain_forces(g);
    double vir = 0;
    for (std::size_t k = 0; k < g.size(); ++k)
      vir += g.force.col(static_cast<Eigen::Index>(k)).dot(g.branch.col(static_cast<Eigen::Index>(k)));
    const double vol = (p.hi[0] - p.lo[0]) * (p.hi[1] - p.lo[1]) * lz0 * (1 + erate * dt * static_cast<double>(nsteps));
    const double pressure = -vir / (3 * vol);
    const double pss = static_cast<double>(n) * static_cast<double>(nsteps) / wall;
    if (nt == threads.front()) base = pss;
    std::printf(
        "threads %d cpu_s %.2f wall_s %.2f per_core_by_cpu %.4g steps_per_s %.1f particle_steps_per_s %.4g per_core "
        "%.4g speedup %.2f | pair %.1f%% integrate+box %.1f%% | rebuilds %zu | Z %.2f P %.2f kPa | neighbours/grain "
        "%.2f | state %016llx\n",
        nt, cpu, wall, static_cast<double>(n) * static_cast<double>(nsteps) / cpu, static_cast<double>(nsteps) / wall,
        pss, pss / nt, pss / base, 100 * t_pair / wall, 100 * t_int / wall, dem.rebuild_count() - rebuilds0,
        2.0 * static_cast<double>(g.size()) / static_cast<double>(n), pressure / 1e3,
        static_cast<double>(dem.neighbour_count()) / static_cast<double>(n),
        static_cast<unsigned long long>(state_hash(dem)));
    std::fflush(stdout);
  }
  return 0;
}
