#pragma once
/// \file Stage 3, shear: the bottom platen moves up at the shear velocity, the top one is
/// fixed, the confining pressure stays at p; frames every output strain increment until the
/// target axial strain (from the height at the start of the shear).
namespace tx::sim::driver {

class Simulation;

struct ShearState {
  double h0 = 0;           ///< m, sample height at the start of the shear (strain reference)
  double next_strain = 0;  ///< axial strain of the next frame
};

/// Runs (or continues) the shear stage to the target axial strain.
void run_shear(Simulation& sim);

}  // namespace tx::sim::driver
