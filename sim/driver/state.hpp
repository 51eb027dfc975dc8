#pragma once
/// \file The driver's typed state: what, besides the grains, platens and the boundary's own
/// state, a run needs to continue from a frame (--resume). Each stage owns its part
/// (sim/driver/generation.hpp, consolidation.hpp, shear.hpp).
#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>

#include "core/run.hpp"
#include "sim/driver/consolidation.hpp"
#include "sim/driver/generation.hpp"
#include "sim/driver/shear.hpp"

namespace tx::sim::driver {

/// Which lateral boundary is installed (a resumed run rebuilds the same one).
enum class BoundaryPhase : int {
  generation_container = 0,    ///< fixed rigid cylinder of the platen material, while grains grow
  scene_boundary = 1,          ///< the scene's lateral boundary
  consolidation_cylinder = 2,  ///< servo cylinder consolidating a membrane scene before put-on
};

struct DriverState {
  Stage stage = Stage::generation;
  std::int64_t step = 0;        ///< steps of the run
  std::int64_t stage_step = 0;  ///< steps of the current stage
  double time = 0;              ///< s, of the run
  double stage_time = 0;        ///< s, of the current stage
  double platen_work = 0;       ///< J, work of the platens on grains and boundary since consolidation began
  std::int64_t frames = 0;      ///< frames written, this one included
  BoundaryPhase boundary = BoundaryPhase::generation_container;
  int threads = 1;  ///< OpenMP threads (a resumed run uses the same: same arithmetic)
  double dt = 0;    ///< s
  GenerationState generation;
  ConsolidationState consolidation;
  ShearState shear;

  /// Writes the state as named restart attributes ("driver.step", "shear.h0", ...).
  void save(std::map<std::string, double>& attributes) const;
  /// Reads it back from a frame: the named attributes, or the positional 1 x 15 dataset
  /// `driver_state` of runs written before them. `where` names the file in an error.
  void load(const Frame& frame, const std::string& where);

 private:
  void load_positional(const Eigen::MatrixXd& m, const std::string& where);
};

}  // namespace tx::sim::driver
