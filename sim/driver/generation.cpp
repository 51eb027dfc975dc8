#include "sim/driver/generation.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <vector>

#include "core/error.hpp"
#include "sim/driver/simulation.hpp"

namespace tx::sim::driver {

namespace {

/// Grain count of the scene: given, or the number of PSD grains that fill the solid volume.
std::size_t grain_count(const Scene& sc, double solid_volume) {
  if (sc.count != 0) return static_cast<std::size_t>(sc.count);
  const auto [a, b] = psd_bounds(sc.d50, sc.cu);
  const double ed3 = b > a ? 2 * (b - a) / (1 / (a * a) - 1 / (b * b)) : a * a * a;  // E[d^3], number pdf ~ d^-3
  const std::size_t n = static_cast<std::size_t>(std::llround(solid_volume / (M_PI / 6 * ed3)));
  if (n < 2) throw InputError(sc.location("grains.d50"), "grains.d50: fewer than 2 grains fit the sample");
  return n;
}

/// Random sequential placement of spheres of radius 0.5 d f (sorted large first) in the
/// cylinder of radius R and height H, hashed on a grid of the largest placed size.
void place_at_random(const Scene& sc, const std::vector<double>& d, Matrix3X& pos, Eigen::VectorXd& rad) {
  const std::size_t n = d.size();
  const double f = sc.placement_scale, R = sc.diameter / 2, H = sc.height;
  const double cell = d.front() * f;
  const int nxy = std::max(1, static_cast<int>(2 * R / cell)), nz = std::max(1, static_cast<int>(H / cell));
  std::vector<std::vector<int>> grid(static_cast<std::size_t>(nxy) * nxy * nz);
  auto cell_of = [&](double x, double y, double z, int c[3]) {
    c[0] = std::clamp(static_cast<int>((x + R) / cell), 0, nxy - 1);
    c[1] = std::clamp(static_cast<int>((y + R) / cell), 0, nxy - 1);
    c[2] = std::clamp(static_cast<int>(z / cell), 0, nz - 1);
  };
  auto free_at = [&](double x, double y, double z, double r, const int c[3]) {
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int cx = c[0] + dx, cy = c[1] + dy, cz = c[2] + dz;
          if (cx < 0 || cy < 0 || cz < 0 || cx >= nxy || cy >= nxy || cz >= nz) continue;
          for (int j : grid[static_cast<std::size_t>(cx + nxy * (cy + nxy * cz))]) {
            const double rs = r + rad[j];
            const double ddx = x - pos(0, j), ddy = y - pos(1, j), ddz = z - pos(2, j);
            if (ddx * ddx + ddy * ddy + ddz * ddz < rs * rs) return false;
          }
        }
    return true;
  };
  std::mt19937_64 rng(sc.seed ^ 0x9e3779b97f4a7c15ULL);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  pos.resize(3, static_cast<Eigen::Index>(n));
  rad.resize(static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const double r = 0.5 * d[i] * f;
    bool placed = false;
    for (int attempt = 0; attempt < 20000 && !placed; ++attempt) {
      const double rr = (R - r) * std::sqrt(u(rng)), th = 2 * M_PI * u(rng);
      const double x = rr * std::cos(th), y = rr * std::sin(th), z = r + (H - 2 * r) * u(rng);
      int c[3];
      cell_of(x, y, z, c);
      if (!free_at(x, y, z, r, c)) continue;
      pos.col(static_cast<Eigen::Index>(i)) = Eigen::Vector3d(x, y, z);
      rad[static_cast<Eigen::Index>(i)] = r;
      grid[static_cast<std::size_t>(c[0] + nxy * (c[1] + nxy * c[2]))].push_back(static_cast<int>(i));
      placed = true;
    }
    if (!placed)
      throw InputError(sc.location("grains.placement_scale"),
                       "grains.placement_scale = " + fmt(f) + ": cannot place grain " + std::to_string(i) + " of " +
                           std::to_string(n) + " without overlap; use a smaller placement_scale");
  }
}

/// e0 not reached (jammed): the sizes reached become the final ones, masses follow the
/// density, and dt is retuned to them (smaller grains have a shorter critical time).
void keep_grown_sizes(Simulation& sim, double fac) {
  const Scene& sc = sim.scene;
  sim.final_radius *= fac;
  Eigen::VectorXd m(sim.final_radius.size());
  const double rho = sc.density * sc.mass_scaling;
  for (Eigen::Index i = 0; i < m.size(); ++i) m[i] = rho * 4.0 / 3.0 * M_PI * std::pow(sim.final_radius[i], 3);
  sim.dem.set_masses(m);
  sim.state.generation.growth_stopped = true;
  sim.rmin = sim.final_radius.minCoeff();
  sim.mmin = m.minCoeff();
  sim.limit = critical_timestep(sc, sim.rmin, sim.mmin, nullptr);
  if (sc.timestep == 0) sim.dt = sim.state.dt = sc.timestep_safety * sim.limit.critical;
  sim.speed_limit = 0.05 * sim.rmin / sim.dt;
  sim.generation->sizes_kept();
}

/// What the controller reads after a step (`recorded`: the step kept its contacts).
PackingSample sample_packing(const Simulation& sim, bool recorded) {
  PackingSample s;
  s.mean_stress = sim.mean_boundary_stress();
  s.void_ratio = sim.void_ratio();
  const double r = sim.boundary->mean_radius(), volume = M_PI * r * r * (sim.dem.top_z - sim.dem.bottom_z);
  double mv2 = 0;
  for (Eigen::Index i = 0; i < sim.dem.velocity.cols(); ++i)
    mv2 += sim.dem.mass[i] * sim.dem.velocity.col(i).squaredNorm();
  s.kinetic_stress = mv2 / (3 * volume);
  if (recorded) {
    s.coordination = 2.0 * static_cast<double>(sim.dem.contact_count()) / static_cast<double>(sim.dem.size());
    s.mechanical_coordination = mechanical_coordination(sim.dem, *sim.boundary);
  }
  return s;
}

/// The controller ended the generation: its statistics in the summary, a line on how it
/// ended, a warning if e0 was not reached (then the sizes reached are kept).
void end_generation(Simulation& sim, double fac) {
  RunSummary& sum = sim.summary;
  const GenerationControl& gen = *sim.generation;
  sum.generation_steps = sim.state.stage_step;
  sum.generation_seconds = sim.elapsed_seconds();
  sum.generated_void_ratio = gen.final_void_ratio();
  if (!sim.options.quiet && !sim.drawing())
    std::cerr << gen.end_note() << " (" << sum.generation_steps << " steps, " << fmt(sum.generation_seconds, 3)
              << " s)\n";
  if (const std::string w = gen.outcome_warning(sim.scene); !w.empty()) sim.warn(w, sim.drawing());
  if (fac < 1) keep_grown_sizes(sim, fac);
}

/// Generation done: the scene's lateral boundary (or, for a membrane scene, the servo
/// cylinder it consolidates in) takes over, the energy budget starts.
void begin_consolidation(Simulation& sim) {
  sim.begin_stage(Stage::consolidation);
  const bool membrane = sim.lateral.membrane;
  // the ramp starts at the stress the packing already carries (capped at p), so that a
  // membrane is not asked to hold a pre-stressed packing at zero pressure
  sim.state.consolidation.ramp_from = std::clamp(sim.mean_boundary_stress(), 0.0, sim.scene.confining_pressure);
  // the energy budget starts here: the growth did work on the grains that is not tracked
  sim.state.platen_work = 0;
  sim.dem.set_dissipated_energy(0);
  sim.install_boundary(membrane ? BoundaryPhase::consolidation_cylinder : BoundaryPhase::scene_boundary);
  sim.boundary->set_pressure(0);
}

}  // namespace

void place_grains(Simulation& sim) {
  const Scene& sc = sim.scene;
  const double vol = M_PI * sc.diameter * sc.diameter / 4 * sc.height;
  const double vsolid = vol / (1 + sc.void_ratio);
  const std::size_t n = grain_count(sc, vsolid);
  std::vector<double> d = sample_diameters(sc.d50, sc.cu, n, sc.seed);
  double vs = 0;
  for (double x : d) vs += M_PI / 6 * x * x * x;
  const double scale = std::cbrt(vsolid / vs);  // hit e0 exactly
  for (double& x : d) x *= scale;
  std::sort(d.begin(), d.end(), std::greater<>());  // place the big ones first
  Matrix3X pos;
  Eigen::VectorXd rad;
  place_at_random(sc, d, pos, rad);
  Eigen::VectorXd mass(static_cast<Eigen::Index>(n));
  sim.final_radius.resize(static_cast<Eigen::Index>(n));
  const double rho = sc.density * sc.mass_scaling;
  for (std::size_t i = 0; i < n; ++i) {
    sim.final_radius[static_cast<Eigen::Index>(i)] = 0.5 * d[i];
    mass[static_cast<Eigen::Index>(i)] = rho * M_PI / 6 * d[i] * d[i] * d[i];
  }
  // set up with the final radii (masses, inertias), then shrink to the placement size
  sim.dem.set_grains(pos, sim.final_radius, mass);
  sim.setup_dem();
  std::vector<std::int64_t> perm = sim.dem.spatial_sort();
  Eigen::VectorXd fr(sim.final_radius.size());
  for (Eigen::Index k = 0; k < fr.size(); ++k) fr[k] = sim.final_radius[perm[k]];
  sim.final_radius = fr;
  sim.dem.set_radii(sim.final_radius * sc.placement_scale);
  sim.dem.bottom_z = 0;
  sim.dem.top_z = sc.height;
}

void run_generation(Simulation& sim) {
  const Scene& sc = sim.scene;
  DriverState& st = sim.state;
  if (!sim.generation) {  // a new run (restore() rebuilds the controller of a resumed one)
    sim.generation = std::make_unique<GenerationControl>(GenerationSettings::from_scene(sc));
    if (const std::string w = densest_packing_warning(sc); !w.empty()) sim.warn(w, sim.drawing());
  }
  GenerationControl& gen = *sim.generation;
  // growth servo-controlled on the mean stress, jam probe, unloading, settling (all in
  // sim/driver/generation_control.hpp): frictionless grains, extra local damping
  DemSystem::Config c = sim.dem.config();
  const double mu = contact::friction_of(c.grain_grain), alpha = c.local_damping;
  contact::set_friction(c.grain_grain, 0);
  c.local_damping = std::max(alpha, 0.3);
  sim.dem.set_config(c);
  const double f0 = sc.placement_scale;
  double grown_since = 0, last_factor = -1;
  while (!sim.limit_hit() && gen.phase() != GenerationControl::Phase::done) {
    const double fac = gen.radius_factor();
    if (fac != last_factor) {
      if (last_factor > 0) grown_since += std::abs(fac - last_factor) * sim.final_radius.maxCoeff();
      sim.dem.set_radii(sim.final_radius * fac);
      last_factor = fac;
      if (grown_since > 0.25 * sc.skin) {
        sim.dem.request_rebuild();
        grown_since = 0;
      }
    }
    const bool record = sim.check_step() || sim.periodic_output(), out = sim.periodic_output();
    sim.step(record);  // recorded on check steps: the controller reads the contacts
    const auto ev = gen.update(sample_packing(sim, record), record ? sim.unbalanced_ratio() : -1);
    if (ev == GenerationControl::Event::jammed && !sim.options.quiet && !sim.drawing())
      std::cerr << gen.jam_note() << "\n";
    if (ev == GenerationControl::Event::done) end_generation(sim, fac);
    if (out) {
      sim.write_frame();
      grown_since = 0;  // the frame rebuilt the list
    }
    if (st.stage_step > sc.growth_steps + sc.max_consolidation_steps)
      throw SimulationError(st.step, -1,
                            "generation: no equilibrium after " + fmt(static_cast<double>(st.stage_step), 12) +
                                " steps (unbalanced ratio " + fmt(sim.unbalanced_ratio()) +
                                "); raise loading.max_consolidation_steps or the void ratio");
    sim.progress((fac - f0) / (1 - f0), 0);
  }
  contact::set_friction(c.grain_grain, mu);
  c.local_damping = alpha;
  sim.dem.set_config(c);
  if (!sim.limit_hit()) {
    sim.generation.reset();
    begin_consolidation(sim);
  }
}

}  // namespace tx::sim::driver
