#pragma once
/// \file Stage 1, sample generation: the grains drawn from the PSD, placed at random at a
/// reduced size in a fixed rigid container and grown to the target void ratio e0 (stopped
/// early if the packing jams at the confining pressure), then relaxed frictionless with extra
/// local damping until the unbalanced-force ratio is below the tolerance.
namespace tx::sim::driver {

class Simulation;

struct GenerationState {
  /// The packing jammed before e0: growth stopped, Simulation::final_radius holds the sizes reached.
  bool growth_stopped = false;
};

/// Draws and places the grains (a new run); sets up the grain system with them.
void place_grains(Simulation& sim);
/// Runs (or continues) the generation stage; on completion switches to consolidation.
void run_generation(Simulation& sim);

}  // namespace tx::sim::driver
