#pragma once
/// \file The DEM triaxial driver: sample generation (PSD from d50 and Cu, random placement at
/// a reduced size, growth to e0, relaxation), isotropic consolidation (pressure ramped on the
/// lateral boundary and the servo-controlled top platen, bottom fixed) and shear (bottom
/// platen up at constant speed, top fixed) to the target axial strain, writing the HDF5 run
/// format frame by frame (every force group the scene has, energy budget, restart state).
/// The stages are in sim/driver/ (generation.cpp, consolidation.cpp, shear.cpp), the run they
/// share in sim/driver/simulation.cpp.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "sim/dem_system.hpp"
#include "sim/errors.hpp"
#include "sim/lateral_boundary.hpp"
#include "sim/scene.hpp"

namespace tx::sim {

/// Progress report (also drawn as a bar on stderr when it is a terminal and not quiet).
struct Progress {
  Stage stage = Stage::unknown;
  std::int64_t step = 0;
  double fraction = 0;  ///< of the current stage, 0..1 (consolidation: of the ramp)
  double axial_strain = 0;
  double eta_seconds = -1;  ///< -1 if unknown
};

struct SimulationOptions {
  std::filesystem::path output;                      ///< run file (.h5); written as <output>.partial until done
  bool resume = false;                               ///< continue <output>.partial from its last complete frame
  bool overwrite = false;                            ///< replace an existing finished run
  bool quiet = false;                                ///< no progress bar, no warnings on stderr
  std::function<void(const Progress&)> progress;     ///< optional
  std::function<void(std::size_t frames)> on_frame;  ///< after each appended frame (tests)
  std::int64_t max_steps = -1;  ///< stop (without finishing the file) after this step; -1 = no limit
  double progress_line_seconds =
      29;  ///< stderr not a terminal (and not quiet): a line this often (29: checks every 0.5 s keep gaps <= 30 s)
  double max_memory_bytes = 0;  ///< refuse a scene estimated above this (0 = the machine's free memory)
  /// OpenMP threads (--threads); 0 = numerics.threads, else OMP_NUM_THREADS, else all cores.
  /// A resumed run keeps the count it was started with unless this is given.
  int threads = 0;
};

struct RunSummary {
  std::size_t grains = 0;
  int threads = 1;             ///< OpenMP threads used
  std::string threads_source;  ///< why that count: "all cores", "--threads", "OMP_NUM_THREADS", ...
  std::int64_t steps = 0;      ///< total steps of the run (including resumed part)
  std::int64_t steps_this_call = 0;
  std::size_t frames = 0;
  double timestep = 0, critical_timestep = 0;  ///< s
  std::string critical_pair;                   ///< what sets the critical timestep
  double wall_seconds = 0;
  double particle_steps_per_second = 0;      ///< grains x steps / wall time of this call
  double consolidated_pressure_error = 0;    ///< relative, at the end of consolidation
  double consolidated_top_stress_error = 0;  ///< relative
  double final_axial_strain = 0;
  /// Generation (this call; 0 if it resumed past it): steps, wall time, void ratio at its end
  std::int64_t generation_steps = 0;
  double generation_seconds = 0;
  double generated_void_ratio = 0;
  double max_inertial_number = 0;
  /// Membrane scenes: Hertz overlap / radius of a grain pressed into the membrane by p over
  /// its cross-section, (3 pi p / (4 E*))^(2/3); a warning above 0.5 (0 without a membrane)
  double membrane_overlap_ratio = 0;
  bool finished = false;
  std::vector<std::string> warnings;
};

/// The scene's contact law (contact.law) between the grains and the other side of a
/// [materials.*] table; a law parameter missing or out of range is an InputError at its key.
contact::ContactLaw scene_contact_law(const Scene& scene, const ContactMaterial& other);

/// Critical timestep and what sets it.
struct TimestepLimit {
  double critical = 0;  ///< s
  std::string pair;     ///< e.g. "grain-grain (Rayleigh time of the smallest grain, r = 0.62 mm)"
};
/// The grain-grain law's critical time of the smallest grain (Hertz: its Rayleigh time); for
/// grain-platen and grain-wall contacts that time scaled by the frequency ratio of their law
/// to the grain-grain one at equal force; and the boundary's own limit. The minimum wins.
TimestepLimit critical_timestep(const Scene& scene, double min_radius, double min_mass,
                                const LateralBoundary* boundary);

/// Particle size distribution (documented in docs/scene-format.md): the mass-passing curve is
/// linear in d between d_min and d_max, d50 = (d_min + d_max)/2, Cu = d60/d10; number density
/// ~ d^-3. Returns `count` diameters (m) drawn with the seed, unscaled.
std::vector<double> sample_diameters(double d50, double cu, std::size_t count, std::uint64_t seed);
/// d_min and d_max of that distribution.
std::pair<double, double> psd_bounds(double d50, double cu);

/// Checks the stability guard after a step: throws SimulationError naming the step, the grain
/// and the likely cause when a value is NaN/Inf or a grain moves faster than
/// `speed_limit` (m/s).
void check_stability(const DemSystem& dem, std::int64_t step, double dt, double speed_limit, const std::string& hint);

/// Runs (or resumes) the scene. Throws InputError for bad input (also a scene too large for
/// the memory, checked before anything is allocated: sim/scene_estimate.hpp), SimulationError
/// when the run becomes unstable.
RunSummary run_simulation(const Scene& scene, const SimulationOptions& options);

}  // namespace tx::sim
