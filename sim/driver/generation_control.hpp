#pragma once
/// \file Control of sample generation (issue 24). Grains placed at a reduced size grow inside a
/// fixed rigid container, frictionless, towards the target void ratio e0 (radius factor 1):
///   1. growing: the growth rate is servo-controlled on the measured mean stress of the
///      packing: the full rate (grains.growth_steps) while the grains are apart, slower as
///      collisions and contacts carry stress, none at the compaction stress sigma_c =
///      grains.compaction_stress and shrinking above it. Under sigma_c the grains
///      rearrange quickly (the time of a rearrangement goes as d sqrt(rho / sigma)), so the
///      packing densifies towards its jam without the dynamic overshoot of a fixed rate;
///   2. probing: when the packing carries about sigma_c and hardly densifies, the growth
///      pauses; a jammed packing keeps its stress and is isostatic (mechanical coordination
///      >= 6 without rattlers, the frictionless jamming point), a packing whose stress came
///      from the growth rate relaxes. Window averages only: a transient peak cannot end the
///      growth;
///   3. decompressing: a jammed packing (or one at e0 under more than sigma_h) is unloaded,
///      still frictionless, by a slow servo on the radii to the hand-over stress
///      sigma_h = grains.handover_stress_ratio x p;
///   4. settling: radii fixed until equilibrium (unbalanced force ratio), or at once if the
///      packing carries nothing (e0 reached on a loose packing: the consolidation compresses
///      it to p), or after a bounded time. The consolidation then ramps from the stress the
///      packing carries.
/// The driver (sim/driver/generation.cpp) owns the grains and the container; it applies
/// radius_factor() to the final radii before each step and calls update() after it.
#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace tx::sim {

class DemSystem;
class LateralBoundary;
struct Scene;

/// Densest void ratio a random packing of frictionless spheres of this PSD reaches by this
/// generation in a rigid cylinder (d x h): the bulk random close packing of the PSD, loosened
/// by the wall layers of the lateral wall and the platens. An estimate (fitted to this
/// driver's jams, docs/scene-format.md), for the warning before a run.
struct DensestPackingEstimate {
  double void_ratio = 0;       ///< estimated densest e in the container
  double bulk_void_ratio = 0;  ///< same PSD away from walls
  double diameter_ratio = 0;   ///< d / d50
};
DensestPackingEstimate densest_random_packing(double d50, double cu, double diameter, double height);
/// The same for a scene's grains (d50 as scaled by grains.count, if given).
DensestPackingEstimate densest_random_packing(const Scene& scene);
/// Before the run: a warning when e0 is denser than densest_random_packing() (empty if not).
std::string densest_packing_warning(const Scene& scene);

struct GenerationSettings {
  double placement_scale = 0.7;            ///< radius factor at placement
  std::int64_t growth_steps = 20000;       ///< steps of growth at the full rate (free grains)
  double compaction_stress = 0;            ///< Pa, sigma_c: the growth servo's stress
  double handover_stress = 0;              ///< Pa, sigma_h: a jammed packing is unloaded to it
  double void_ratio = 0;                   ///< e0 (at radius factor 1)
  std::int64_t window_steps = 5000;        ///< averaging window of the jam test (steps)
  std::int64_t probe_steps = 2500;         ///< growth paused this long to tell a jam from a rate-driven stress
  std::int64_t settle_steps = 20000;       ///< longest settling after the growth ends (steps)
  std::int64_t max_growth_steps = 400000;  ///< growth (with probes) that has not jammed ends here
  double equilibrium_tolerance = 0.01;
  static GenerationSettings from_scene(const Scene& scene);
};

/// What the driver measured after a step.
struct PackingSample {
  double mean_stress = 0;     ///< Pa, container_mean_stress
  double void_ratio = 0;      ///< at the current radii
  double kinetic_stress = 0;  ///< Pa, sum m v^2 / (3 V): the stress of the grains' motion
  double coordination = -1;   ///< 2 grain-grain contacts / grains if contacts were recorded this step, else -1
  /// Mechanical coordination: 2 (grain-grain and wall contacts) / grains, rattlers (grains
  /// with fewer than 4 contacts, removed until none is left) excluded. A jammed packing of
  /// frictionless spheres is isostatic, 6. -1 if not recorded this step.
  double mechanical_coordination = -1;
};

/// mechanical_coordination of PackingSample from the contacts of the last recorded step.
double mechanical_coordination(const DemSystem& dem, const LateralBoundary& boundary);

class GenerationControl {
 public:
  enum class Phase { growing, probing, decompressing, settling, done };
  enum class Event { none, jammed, reached_void_ratio, done };

  explicit GenerationControl(const GenerationSettings& settings);
  /// Radius factor to apply to the final radii for the next step.
  double radius_factor() const { return factor_; }
  /// The driver made the present sizes the final ones (e0 not reached): the factor is 1 now.
  void sizes_kept() { factor_ = 1; }
  Phase phase() const { return phase_; }
  bool jammed() const { return jammed_; }
  /// Advances the controller after a step. `unbalanced_ratio` is read on steps that recorded
  /// contacts (sample.coordination >= 0); pass a negative value otherwise.
  Event update(const PackingSample& sample, double unbalanced_ratio);
  /// Void ratio, stress held and mechanical coordination when the jam was declared.
  double jam_void_ratio() const { return jam_e_; }
  double jam_mean_stress() const { return jam_stress_; }
  double jam_coordination() const { return jam_zm_; }
  /// Mean stress (Pa) averaged over the last 50 steps.
  double mean_stress() const { return fast_stress_; }
  /// One line on how the generation ended (for the log).
  std::string end_note() const { return end_note_; }
  /// A line for the log when the jam is declared.
  std::string jam_note() const;
  /// When generation is done: a warning if e0 was not reached (the void ratio kept, why, and
  /// what to change), else empty.
  std::string outcome_warning(const Scene& scene) const;
  /// Void ratio when the generation ended.
  double final_void_ratio() const { return final_e_; }

  /// Restart state as named attributes ("generation.phase", "generation.radius_factor", ...):
  /// a resumed run continues the same arithmetic.
  void save(std::map<std::string, double>& attributes) const;
  /// Reads them back; false if the frame has none (a run written before this controller).
  /// `where` names the file in an error.
  bool load(const std::map<std::string, double>& attributes, const std::string& where);
  /// A run saved before this controller existed: only the growth factor and whether its
  /// growth had stopped are known.
  void restore_legacy(double factor, bool growth_stopped);

 private:
  /// The restart fields: attribute name, read, write (generation_control.cpp).
  struct Field {
    const char* name;
    double (*get)(const GenerationControl&);
    void (*set)(GenerationControl&, double);
  };
  static const std::vector<Field>& fields();

  void grow();
  void decompress(const PackingSample& s);
  void end_window(const PackingSample& s);
  void end_probe(const PackingSample& s);
  void declare_jam(const PackingSample& s, double held);
  void settle(const PackingSample& s, double unbalanced_ratio);
  void start_window(const PackingSample& s);

  GenerationSettings set_;
  double rate_max_ = 0;  ///< radius factor per step at the full rate
  Phase phase_ = Phase::growing;
  bool jammed_ = false, unloaded_ = false;
  double factor_ = 0;
  double fast_stress_ = 0;  ///< exponential average of the mean stress over ~50 steps (control)
  std::int64_t step_ = 0, window_start_ = 0, phase_start_ = 0;
  double window_e0_ = -1, sum_stress_ = 0, sum_kinetic_ = 0, samples_ = 0;
  double probe_stress_ = 0, probe_samples_ = 0;
  double last_z_ = 0, last_zm_ = 0;
  double jam_e_ = 0, jam_stress_ = 0, jam_zm_ = 0, final_e_ = 0;
  std::string end_note_;
};

}  // namespace tx::sim
