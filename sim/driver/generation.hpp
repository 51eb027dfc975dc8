#pragma once
/// \file Stage 1, sample generation: the grains drawn from the PSD, placed at random at a
/// reduced size in a fixed rigid container and grown, frictionless with extra local damping,
/// towards the target void ratio e0 under the control of sim/driver/generation_control.hpp (growth
/// servo on the mean stress, jam probe on window averages and the isostatic coordination,
/// unloading of a jammed packing to the hand-over stress, settling), then handed to the
/// consolidation. Its restart state: generation.* attributes of the frame.
namespace tx::sim::driver {

class Simulation;

struct GenerationState {
  /// e0 was not reached: Simulation::final_radius holds the sizes reached (the controller's
  /// own state is Simulation::generation).
  bool growth_stopped = false;
};

/// Draws and places the grains (a new run); sets up the grain system with them.
void place_grains(Simulation& sim);
/// Runs (or continues) the generation stage; on completion switches to consolidation.
void run_generation(Simulation& sim);

}  // namespace tx::sim::driver
