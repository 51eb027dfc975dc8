#include "sim/driver/consolidation.hpp"

#include <algorithm>
#include <cmath>

#include "sim/driver/simulation.hpp"

namespace tx::sim::driver {

namespace {

/// Relative errors of the lateral pressure and of the top platen stress against p.
struct PressureErrors {
  double lateral = 0, top = 0;
};

PressureErrors pressure_errors(const Simulation& sim) {
  const double p = sim.scene.confining_pressure, r = sim.boundary->mean_radius();
  const double sig_top = (sim.dem.top_force.z() + sim.boundary->platen_force_z(1)) / (M_PI * r * r);
  return {std::abs(sim.boundary->lateral_stress() - p) / p, std::abs(sig_top - p) / p};
}

/// Consolidated in the servo cylinder: the membrane is put on at this radius, at p.
void put_membrane_on(Simulation& sim) {
  sim.state.consolidation.membrane_radius = sim.boundary->mean_radius();
  sim.state.consolidation.membrane_bottom_z = sim.dem.bottom_z;
  sim.state.consolidation.membrane_top_z = sim.dem.top_z;
  sim.install_boundary(BoundaryPhase::scene_boundary);
  sim.boundary->set_pressure(sim.scene.confining_pressure);
  sim.dem.request_rebuild();
}

/// Consolidation done: the shear starts from this state (its first frame).
void begin_shear(Simulation& sim) {
  sim.begin_stage(Stage::shear);
  sim.state.shear.h0 = sim.dem.top_z - sim.dem.bottom_z;
  sim.state.shear.next_strain = sim.scene.output_every_strain;
  sim.dem.top_velocity = 0;
  sim.dem.bottom_velocity = sim.scene.shear_velocity;
  sim.write_frame();  // the consolidated state, first frame of the shear
}

}  // namespace

double ramp_pressure(const Simulation& sim) {
  const ConsolidationState& c = sim.state.consolidation;
  const double p = sim.scene.confining_pressure;
  return c.ramp_from + (p - c.ramp_from) * std::min(1.0, sim.state.stage_time / sim.scene.ramp_time);
}

void servo_top_platen(Simulation& sim, double top_force) {
  // v = alpha (F - F_target) / (K dt)
  const double area = M_PI * sim.boundary->mean_radius() * sim.boundary->mean_radius();
  const double target = sim.pressure_now() * area;
  const double k = sim.dem.top_stiffness();
  const Scene& sc = sim.scene;
  double v = k > 0 ? sc.platen_servo_gain * (top_force - target) / (k * sim.dt) : -sc.platen_max_velocity;
  sim.dem.top_velocity = std::clamp(v, -sc.platen_max_velocity, sc.platen_max_velocity);
}

void run_consolidation(Simulation& sim) {
  const Scene& sc = sim.scene;
  DriverState& st = sim.state;
  sim.dem.bottom_velocity = 0;
  while (!sim.limit_hit()) {
    sim.boundary->set_pressure(sim.pressure_now());
    const bool check = st.stage_time >= sc.ramp_time && sim.check_step(), out = sim.periodic_output();
    sim.step(out || check);
    if (check) {
      const PressureErrors e = pressure_errors(sim);
      const bool at_p = e.lateral < sc.pressure_tolerance && e.top < sc.pressure_tolerance &&
                        sim.unbalanced_ratio() < sc.equilibrium_tolerance;
      if (at_p && st.boundary == BoundaryPhase::consolidation_cylinder) {
        put_membrane_on(sim);
        continue;
      }
      if (at_p && sim.resultant_ratio() < sc.resultant_tolerance) {
        sim.summary.consolidated_pressure_error = e.lateral;
        sim.summary.consolidated_top_stress_error = e.top;
        break;
      }
    }
    if (st.stage_step > sc.max_consolidation_steps)
      throw SimulationError(
          st.step, -1,
          "consolidation: no equilibrium at p within loading.max_consolidation_steps = " +
              std::to_string(sc.max_consolidation_steps) + " (unbalanced ratio " + fmt(sim.unbalanced_ratio()) +
              ", resultant ratio " + fmt(sim.resultant_ratio()) +
              "; loosen loading.equilibrium_tolerance / loading.resultant_tolerance or raise the damping)");
    if (out) sim.write_frame();
    sim.progress(std::min(1.0, st.stage_time / sc.ramp_time), 0);
  }
  if (!sim.limit_hit()) begin_shear(sim);
}

}  // namespace tx::sim::driver
