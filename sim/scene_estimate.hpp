#pragma once
/// \file What a scene will cost, known before anything is allocated: the grain count (given,
/// or derived from the void ratio, d50 and the sample volume), the size of the membrane and
/// the peak memory of the run. The driver refuses a scene whose estimate exceeds the memory
/// the machine has free (or a limit the user gives) instead of growing until it is killed.
/// (A time estimate at a measured rate belongs here too; see issue 22.)
#include <cstdint>
#include <string>

#include "sim/scene.hpp"

namespace tx::sim {

struct SceneEstimate {
  double grains = 0;                  ///< number of grains (double: a derived count may not fit an integer)
  bool derived = false;               ///< grains.count = 0: derived from the volume
  double d50_scaled = 0;              ///< m, d50 after the PSD is scaled so that `grains` reach e0
  double membrane_nodes = 0;          ///< faceted nodes or bonded spheres (0 for the rigid cylinder)
  double bytes = 0;                   ///< peak memory of the run, bytes
  double growth_and_shear_steps = 0;  ///< steps of growth + ramp + shear at the automatic dt (a lower bound)
  /// One line for the log: "2000 grains (given), membrane 2,880 nodes, memory about 9 MB".
  std::string describe() const;
};

/// The estimate of a validated scene (no allocation proportional to the scene).
SceneEstimate estimate_scene(const Scene& scene);

/// Memory the machine can give a new process now (bytes): MemAvailable of /proc/meminfo, or
/// the cgroup limit minus usage if that is lower; 0 if unknown.
double available_memory_bytes();

/// Refuses (InputError naming the key that sets the size) a scene that cannot run: grains
/// scaled larger than the sample allows (too few grains), more grains than the driver
/// indexes, or an estimated peak memory above `max_bytes` (0 = the machine's available
/// memory). The message carries the estimate.
void check_scene_estimate(const Scene& scene, const SceneEstimate& estimate, double max_bytes = 0);

}  // namespace tx::sim
