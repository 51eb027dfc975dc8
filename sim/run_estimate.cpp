#include "sim/run_estimate.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>

namespace tx::sim {
namespace {

/// Steps of generation beyond grains.growth_steps: the growth slowing near the jam, the jam
/// probe, unloading and settling (default scene 37,565 steps at growth_steps = 20,000; the
/// 6,000-grain scene 37,046; docs/scene-format.md).
constexpr double kGenerationExtraSteps = 17500;
/// Steps after the pressure ramp until the equilibrium checks pass (the servo cylinder, the
/// membrane put on, equilibrium on it): about 3,000-5,000 on the default scene.
constexpr double kEquilibriumSteps = 5000;
/// The warm-up (the first steps of generation: grains at the placement size, apart, no
/// membrane) runs faster per particle-step than the run: measured on the default scene, one
/// thread, in one period of the shared machine, 1.2e7 particle-steps/s in the warm-up against
/// 2.46e6 over consolidation and shear (docs/long-runs.md). The time divides the rate by this.
constexpr double kWarmupSpeedup = 5;

std::string count(double n) {
  char buf[32];
  std::snprintf(buf, sizeof buf, n < 1e6 ? "%.0f" : "%.3g", n);
  return buf;
}

std::string duration(double s) {
  char buf[64];
  if (s < 120)
    std::snprintf(buf, sizeof buf, "%.0f s", s);
  else if (s < 7200)
    std::snprintf(buf, sizeof buf, "%.0f s (%.1f min)", s, s / 60);
  else
    std::snprintf(buf, sizeof buf, "%.0f s (%.1f h)", s, s / 3600);
  return buf;
}

}  // namespace

double RunEstimate::seconds() const {
  return particle_steps_per_second > 0 ? total_steps() * size.grains / (particle_steps_per_second / kWarmupSpeedup)
                                       : -1;
}

std::string RunEstimate::describe() const {
  std::ostringstream o;
  o.precision(3);
  o << "grains: " << count(size.grains) << (size.derived ? " (derived from the volume)" : " (given)") << "\n";
  o << "membrane: " << (size.membrane_nodes > 0 ? count(size.membrane_nodes) + " nodes" : "none (rigid cylinder)")
    << "\n";
  o << "dt: " << dt << " s (critical " << critical_timestep << " s: " << critical_pair << ")\n";
  o << "steps: generation about " << count(generation_steps) << ", consolidation about " << count(consolidation_steps)
    << " (ramp " << count(ramp_steps) << " + equilibrium), shear " << count(shear_steps) << "; about "
    << count(total_steps()) << " in all\n";
  o << "memory: about " << (size.bytes >= 1e9 ? size.bytes / 1e9 : size.bytes / 1e6)
    << (size.bytes >= 1e9 ? " GB" : " MB") << "\n";
  o << "threads: " << threads << " (" << threads_source << ")\n";
  o << "rate: " << particle_steps_per_second << " particle-steps/s in a warm-up of " << warmup_steps
    << " generation steps (" << warmup_seconds << " s)\n";
  const double s = seconds();
  o << "time: about " << (s >= 0 ? duration(s) : std::string("unknown")) << " at a fifth of that rate"
    << " (the warm-up has no contacts and no membrane; the factor is measured on the default scene: "
       "docs/long-runs.md)\n";
  return o.str();
}

RunEstimate estimate_run(const Scene& scene, const SimulationOptions& options, std::int64_t warmup_steps) {
  RunEstimate e;
  e.size = estimate_scene(scene);
  const std::filesystem::path tmp =
      std::filesystem::temp_directory_path() / ("triaxkit_dry_run_" + std::to_string(::getpid()) + ".h5");
  SimulationOptions o;
  o.output = tmp;
  o.overwrite = true;
  o.quiet = true;
  o.threads = options.threads;
  o.max_memory_bytes = options.max_memory_bytes;
  o.max_steps = warmup_steps;
  // the clock starts at the first frame, written at the end of the setup (placement)
  std::optional<std::chrono::steady_clock::time_point> first;
  o.on_frame = [&](std::size_t) {
    if (!first) first = std::chrono::steady_clock::now();
  };
  RunSummary s;
  try {
    s = run_simulation(scene, o);
  } catch (...) {
    std::filesystem::remove(tmp.string() + ".partial");
    throw;
  }
  const auto end = std::chrono::steady_clock::now();
  std::filesystem::remove(tmp.string() + ".partial");
  std::filesystem::remove(tmp);
  e.dt = s.timestep;
  e.critical_timestep = s.critical_timestep;
  e.critical_pair = s.critical_pair;
  e.threads = s.threads;
  e.threads_source = s.threads_source;
  e.warmup_steps = s.steps_this_call;
  e.warmup_seconds = first ? std::chrono::duration<double>(end - *first).count() : s.wall_seconds;
  if (e.warmup_seconds > 0)
    e.particle_steps_per_second =
        static_cast<double>(e.warmup_steps) * static_cast<double>(s.grains) / e.warmup_seconds;
  e.size.grains = static_cast<double>(s.grains);
  e.generation_steps = static_cast<double>(scene.growth_steps) + kGenerationExtraSteps;
  e.ramp_steps = e.dt > 0 ? scene.ramp_time / e.dt : 0;
  e.consolidation_steps = e.ramp_steps + kEquilibriumSteps;
  e.shear_steps = e.dt > 0 ? scene.target_axial_strain * scene.height / scene.shear_velocity / e.dt : 0;
  return e;
}

}  // namespace tx::sim
