#pragma once
/// \file The run of one scene, internal to the driver: the context the three stages share
/// (sim/driver/generation.cpp, consolidation.cpp, shear.cpp) and what they have in common:
/// the velocity-Verlet step with the boundary, frames, the stability guard, progress and
/// restarts (simulation.cpp).
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "core/run_io.hpp"
#include "sim/dem_system.hpp"
#include "sim/driver.hpp"
#include "sim/driver/state.hpp"
#include "sim/driver/generation_control.hpp"
#include "sim/lateral_boundaries.hpp"
#include "sim/lateral_boundary.hpp"
#include "sim/scene.hpp"

namespace tx::sim::driver {

/// Formats a number for messages (default 4 significant digits).
std::string fmt(double v, int prec = 4);

class Simulation {
 public:
  Simulation(const Scene& s, const SimulationOptions& o);
  RunSummary run();

  // --- the context of the stages ---
  const Scene& scene;
  const LateralBoundaryModel& lateral;  ///< the scene's row of sim/lateral_boundaries.cpp
  SimulationOptions options;
  DemSystem dem;
  std::unique_ptr<LateralBoundary> boundary;
  Eigen::VectorXd final_radius;  ///< m, grain radii the growth aims at (sorted as the grains)
  DriverState state;
  double dt = 0;              ///< s
  double rmin = 0, mmin = 0;  ///< m, kg: smallest grain
  double speed_limit = 0;     ///< m/s, blow-up guard
  TimestepLimit limit;
  RunSummary summary;
  std::unique_ptr<GenerationControl> generation;  ///< while generating (its restart state: generation.*)

  /// One velocity-Verlet step of grains, platens and boundary; with record = true the contact
  /// forces are kept for a frame or an equilibrium check.
  void step(bool record);
  /// Appends a frame of the current state (and its restart state).
  void write_frame();
  /// Reports progress (fraction of the stage, axial strain) at most twice a second; on a
  /// stderr that is not a terminal, one line every options.progress_line_seconds.
  void progress(double fraction, double eps);
  /// A progress bar is being drawn on stderr (a message starts on a new line).
  bool drawing() const { return draw_; }
  /// Wall seconds since this call of run() began.
  double elapsed_seconds() const;
  /// Records a warning for the summary and prints it (unless quiet); `newline` first when a
  /// progress bar may be on the line.
  void warn(const std::string& w, bool newline);
  /// Mean |F| of the grains over the mean contact force (1 without contacts).
  double unbalanced_ratio() const;
  /// Static closure residual of grains and boundary nodes relative to p.
  double resultant_ratio() const;
  /// Confining pressure (Pa) applied now.
  double pressure_now() const;
  /// Mean stress (Pa) the packing exerts on the boundary and platens (the generation servo).
  double mean_boundary_stress() const;
  /// Void ratio of the grains within the boundary's mean radius between the platens.
  double void_ratio() const;
  /// The scene's contact law between the grains and the other side of a [materials.*] table.
  contact::ContactLaw contact_law(const ContactMaterial& other) const;
  /// The rigid cylinder of the platen material: fixed, or servo-controlled (servo = true).
  std::unique_ptr<LateralBoundary> make_container(bool servo = false) const;
  /// The scene's lateral boundary at the current platens.
  std::unique_ptr<LateralBoundary> make_boundary() const;
  /// Installs the boundary of the given phase and checks its critical timestep against dt.
  void install_boundary(BoundaryPhase phase);
  /// Grain-system configuration of the scene (contact laws, damping, skin); sets rmin, mmin.
  void setup_dem();
  /// Sets the stage and zeroes its step and time counters.
  void begin_stage(Stage stage);

  bool limit_hit() const { return options.max_steps >= 0 && state.step >= options.max_steps; }
  /// This step (the stage's next) is an output step / an equilibrium check step.
  bool periodic_output() const { return (state.stage_step + 1) % scene.output_every_steps == 0; }
  bool check_step() const { return (state.stage_step + 1) % scene.check_every == 0; }
  PlatensRef platens() const { return {dem.bottom_z, dem.top_z, dem.bottom_velocity, dem.top_velocity}; }

 private:
  void start();
  void resume();
  void warn_soft_membrane_contact();
  Frame make_frame();
  void restore(const Frame& f);
  void guard();
  RunMeta meta() const;
  /// The thread count of a new run and why (threads_source_); sets it for OpenMP.
  int choose_threads();
  /// Sets the resumed run's count: the stored one, or --threads with a note.
  void resume_threads();

  std::chrono::steady_clock::time_point t0_, last_draw_, last_line_;
  bool draw_ = false;
  std::string threads_source_;  ///< "all cores", "--threads", ...
  std::string threads_note_;    ///< printed after the count (a resumed run's change)
  std::int64_t line_steps_ = 0;
  Stage line_stage_ = Stage::
      unknown;  ///< stage of the last progress line (a new stage gets one at once)  ///< steps_call_ at the last progress line
  std::chrono::steady_clock::time_point rate_t_;  ///< start of the window of the step rate
  std::int64_t rate_steps_ = 0;                   ///< steps_call_ at rate_t_
  double step_rate_ = 0;                          ///< steps/s over the last window (0 until measured)
  std::int64_t steps_call_ = 0;
  std::unique_ptr<RunWriter> writer_;
};

}  // namespace tx::sim::driver
