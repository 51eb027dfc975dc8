#include "sim/driver/state.hpp"

#include "core/error.hpp"

namespace tx::sim::driver {

Eigen::MatrixXd DriverState::pack() const {
  Eigen::MatrixXd m(1, 15);
  m << static_cast<double>(stage), static_cast<double>(step), time, static_cast<double>(stage_step), stage_time, shear.h0,
      shear.next_strain, platen_work, static_cast<double>(frames), static_cast<double>(boundary), static_cast<double>(threads), dt,
      generation.growth_stopped ? 1.0 : 0.0, consolidation.ramp_from, consolidation.membrane_radius;
  return m;
}

void DriverState::unpack(const Eigen::MatrixXd& m, const std::string& where) {
  if (m.size() != 15) throw InputError(where, "restart: driver_state has the wrong size");
  stage = static_cast<Stage>(static_cast<int>(m(0)));
  step = static_cast<std::int64_t>(m(1));
  time = m(2);
  stage_step = static_cast<std::int64_t>(m(3));
  stage_time = m(4);
  shear.h0 = m(5);
  shear.next_strain = m(6);
  platen_work = m(7);
  frames = static_cast<std::int64_t>(m(8));
  boundary = static_cast<BoundaryPhase>(static_cast<int>(m(9)));
  threads = static_cast<int>(m(10));
  dt = m(11);
  generation.growth_stopped = m(12) != 0;
  consolidation.ramp_from = m(13);
  consolidation.membrane_radius = m(14);
}

}  // namespace tx::sim::driver
