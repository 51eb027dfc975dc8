#include "sim/driver/shear.hpp"

#include "sim/driver/simulation.hpp"

namespace tx::sim::driver {

void run_shear(Simulation& sim) {
  const Scene& sc = sim.scene;
  ShearState& sh = sim.state.shear;
  DemSystem& dem = sim.dem;
  dem.top_velocity = 0;
  dem.bottom_velocity = sc.shear_velocity;
  sim.boundary->set_pressure(sc.confining_pressure);
  const double h0 = sh.h0;
  while (!sim.limit_hit()) {
    // eps after this step's drift is known in advance: platens move at constant speed
    const double eps_next = 1 - (dem.top_z - dem.bottom_z - sc.shear_velocity * sim.dt) / h0;
    const bool by_strain = sc.output_every_strain > 0 && eps_next >= sh.next_strain;
    const bool last = eps_next >= sc.target_axial_strain;
    const bool out = by_strain || last || (sc.output_every_strain == 0 && sim.periodic_output());
    sim.step(out);
    const double eps = 1 - (dem.top_z - dem.bottom_z) / h0;
    if (out) {
      while (sc.output_every_strain > 0 && sh.next_strain <= eps) sh.next_strain += sc.output_every_strain;
      sim.write_frame();
    }
    sim.progress(eps / sc.target_axial_strain, eps);
    sim.summary.final_axial_strain = eps;
    if (last) {
      sim.summary.finished = true;
      break;
    }
  }
}

}  // namespace tx::sim::driver
