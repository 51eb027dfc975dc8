#pragma once
/// \file Stage 2, isotropic consolidation: the confining pressure ramped on the lateral
/// boundary from the stress the packing carries to p, the top platen servo-controlled to p x A,
/// the bottom one fixed, until pressure, top stress, unbalanced forces and the static closure
/// residual are all within their tolerances. A membrane scene consolidates in a servo cylinder
/// first and the membrane is put on at the consolidated radius, at p.
#include <limits>

namespace tx::sim::driver {

class Simulation;

struct ConsolidationState {
  double ramp_from = 0;        ///< Pa, pressure at the start of the ramp
  double membrane_radius = 0;  ///< m, stress-free radius of the membrane put on (0 = sample radius)
  // Platen faces (m) when the membrane was put on: its stress-free mesh spans them, so a resumed
  // run rebuilds that mesh, not one between the platens of its last frame. NaN = not recorded
  // (runs written before them: the platens of the last frame, as those runs did).
  double membrane_bottom_z = std::numeric_limits<double>::quiet_NaN();
  double membrane_top_z = std::numeric_limits<double>::quiet_NaN();
};

/// Confining pressure (Pa) of the ramp now.
double ramp_pressure(const Simulation& sim);
/// Top platen servo to p x A after a step (PFC wall servo); `top_force` is the axial force on it (N).
void servo_top_platen(Simulation& sim, double top_force);
/// Runs (or continues) the consolidation stage; on completion switches to shear.
void run_consolidation(Simulation& sim);

}  // namespace tx::sim::driver
