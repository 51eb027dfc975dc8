#pragma once
/// \file The cost of a scene before it runs (`simulate --dry-run`): the size of
/// sim/scene_estimate.hpp, the driver's dt, the steps of each stage and the time at a rate
/// measured in a short warm-up of the run itself (written to a temporary file, then removed).
#include <cstdint>
#include <string>

#include "sim/driver.hpp"
#include "sim/scene_estimate.hpp"

namespace tx::sim {

struct RunEstimate {
  SceneEstimate size;                    ///< grains, membrane nodes, memory
  double dt = 0, critical_timestep = 0;  ///< s
  std::string critical_pair;
  double generation_steps = 0;     ///< growth_steps + jam probe, unloading and settling (measured ~17,500)
  double ramp_steps = 0;           ///< loading.ramp_time / dt
  double consolidation_steps = 0;  ///< the ramp + the typical equilibrium length after it
  double shear_steps = 0;          ///< target strain x height / shear speed / dt
  std::int64_t warmup_steps = 0;   ///< steps of the warm-up (generation)
  double warmup_seconds = 0;       ///< wall time of those steps (setup not counted)
  double particle_steps_per_second = 0;
  int threads = 1;
  std::string threads_source;
  double total_steps() const { return generation_steps + consolidation_steps + shear_steps; }
  /// Wall seconds of the whole run at the warm-up's rate.
  double seconds() const;
  /// Several lines for the user, ending in a newline.
  std::string describe() const;
};

/// Estimates `scene` with `warmup_steps` steps of its own generation (options: threads, memory
/// limit; the output and the progress options are ignored). Throws as run_simulation.
RunEstimate estimate_run(const Scene& scene, const SimulationOptions& options, std::int64_t warmup_steps = 400);

}  // namespace tx::sim
