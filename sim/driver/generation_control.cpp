#include "sim/driver/generation_control.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

#include "core/error.hpp"
#include "core/run.hpp"
#include "sim/dem_system.hpp"
#include "sim/driver.hpp"
#include "sim/lateral_boundary.hpp"
#include "sim/scene.hpp"

namespace tx::sim {

namespace {
std::string fmt(double v, int prec = 4) {  // as the driver's messages
  char b[32];
  std::snprintf(b, sizeof b, "%.*g", prec, v);
  return b;
}
// Stress averaging of the growth servo, in steps: long enough to smooth single collisions on
// the wall, short against the response of the packing.
constexpr double kControlSteps = 50;
// A window (window_steps) in which the void ratio fell by less than this at about sigma_c
// starts a jam probe.
constexpr double kProbeDensification = 2e-3;
// The probe declares a jam when the paused packing keeps this fraction of sigma_c ...
constexpr double kHeldFraction = 0.3;
// ... and is isostatic: frictionless spheres jam at a mechanical coordination of 2 x 3
constexpr double kIsostatic = 6, kIsostaticTolerance = 0.1;
// unloading rate, x the full growth rate
constexpr double kUnloadRate = 0.05;
// a final void ratio within this of e0 counts as reached
constexpr double kReachedTolerance = 0.005;
constexpr std::int64_t kUnloadSteps = 10;  // longest unloading, x settle_steps
}  // namespace

namespace {
// E[d], E[d^2], E[d^3] of the PSD's number distribution, pdf c d^-3 on [d_min, d_max]
struct PsdMoments {
  double m1, m2, m3;
};
PsdMoments psd_moments(double d50, double cu) {
  const auto [a, b] = psd_bounds(d50, cu);
  if (!(b > a)) return {a, a * a, a * a * a};
  const double c = 2 / (1 / (a * a) - 1 / (b * b));
  return {c * (1 / a - 1 / b), c * std::log(b / a), c * (b - a)};
}
}  // namespace

DensestPackingEstimate densest_random_packing(double d50, double cu, double diameter, double height) {
  // Bulk: random close packing of frictionless polydisperse spheres, phi = 0.634 + 0.0658 delta
  // (delta = std / mean of the diameters by number; Desmond & Weeks, PRE 90, 022204, 2014).
  const PsdMoments m = psd_moments(d50, cu);
  const double phi_bulk = 0.634 + 0.0658 * std::sqrt(std::max(0.0, m.m2 - m.m1 * m.m1)) / m.m1;
  // Walls: a layer of about half a grain at every wall is looser than the bulk. The deficit
  // is (wall area) x kWallLayer x mean diameter; kWallLayer fitted to this driver's jams
  // (docs/scene-format.md, "Generation").
  constexpr double kWallLayer = 0.13;
  const double r = diameter / 2;
  const double surface_per_volume = 2 / r + 2 / height;
  const double phi = phi_bulk * std::max(0.5, 1 - kWallLayer * m.m1 * surface_per_volume);
  DensestPackingEstimate e;
  e.bulk_void_ratio = 1 / phi_bulk - 1;
  e.void_ratio = 1 / phi - 1;
  e.diameter_ratio = diameter / d50;
  return e;
}

DensestPackingEstimate densest_random_packing(const Scene& s) {
  double d50 = s.d50;
  if (s.count > 0) {  // the PSD is scaled so that `count` grains fill V / (1 + e0)
    const double solid = M_PI * s.diameter * s.diameter / 4 * s.height / (1 + s.void_ratio);
    d50 *= std::cbrt(solid / (static_cast<double>(s.count) * M_PI / 6 * psd_moments(s.d50, s.cu).m3));
  }
  return densest_random_packing(d50, s.cu, s.diameter, s.height);
}

namespace {
std::string what_to_change(const DensestPackingEstimate& est) {
  return "a random packing of these frictionless spheres is about this dense at D/d50 = " + fmt(est.diameter_ratio, 3) +
         " (bulk estimate e = " + fmt(est.bulk_void_ratio, 3) +
         "; the wall layers of the container make it looser)"
         ". To reach e0: set grains.void_ratio at or above the e reached, or widen the sample (larger sample.diameter "
         "/ d50), "
         "or widen the grading (larger grains.cu)" +
         ", or compact harder (larger grains.compaction_stress: a little denser)";
}
}  // namespace

std::string densest_packing_warning(const Scene& s) {
  const DensestPackingEstimate est = densest_random_packing(s);
  if (s.void_ratio >= est.void_ratio - 0.005) return {};
  return "generation: grains.void_ratio = " + fmt(s.void_ratio) +
         " is denser than a random packing of frictionless spheres of this "
         "grading reaches in this container (estimate e = " +
         fmt(est.void_ratio, 3) + " +- 0.01); the growth will stop at the jam. " + what_to_change(est);
}

double mechanical_coordination(const DemSystem& dem, const LateralBoundary& boundary) {
  const std::size_t n = dem.size();
  ForceSet gg, platens;
  dem.grain_grain_forces(gg);
  dem.platen_grain_forces(platens);
  Frame f;
  boundary.record(f);
  std::vector<std::int64_t> wall_body(platens.body.begin(), platens.body.end());
  if (auto it = f.groups.find(ForceGroup::membrane_grain); it != f.groups.end())
    wall_body.insert(wall_body.end(), it->second.body.begin(), it->second.body.end());
  std::vector<int> count(n, 0);
  std::vector<std::vector<std::int64_t>> partners(n);
  for (std::size_t c = 0; c < gg.size(); ++c) {
    const auto i = static_cast<std::size_t>(gg.body[c]), j = static_cast<std::size_t>(gg.other[c]);
    ++count[i], ++count[j];
    partners[i].push_back(gg.other[c]);
    partners[j].push_back(gg.body[c]);
  }
  for (std::int64_t i : wall_body) ++count[static_cast<std::size_t>(i)];
  // remove rattlers until every grain left has at least 4 contacts (d + 1: stable without friction)
  std::vector<char> removed(n, 0);
  std::vector<std::size_t> queue;
  for (std::size_t i = 0; i < n; ++i)
    if (count[i] < 4) queue.push_back(i), removed[i] = 1;
  while (!queue.empty()) {
    const std::size_t i = queue.back();
    queue.pop_back();
    for (std::int64_t j : partners[i]) {
      const auto k = static_cast<std::size_t>(j);
      if (!removed[k] && --count[k] < 4) queue.push_back(k), removed[k] = 1;
    }
  }
  // each contact of a kept grain is one constraint: count[] has grain-grain contacts at both
  // ends and wall contacts once, so 2 x constraints = sum count + wall contacts
  double ends = 0, kept = 0, walls = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (!removed[i]) kept += 1, ends += count[i];
  for (std::int64_t i : wall_body) walls += !removed[static_cast<std::size_t>(i)];
  return kept > 0 ? (ends + walls) / kept : 0;
}

GenerationSettings GenerationSettings::from_scene(const Scene& s) {
  GenerationSettings g;
  g.placement_scale = s.placement_scale;
  g.growth_steps = s.growth_steps;
  g.compaction_stress = std::max(s.compaction_stress, s.confining_pressure);
  g.handover_stress = s.handover_stress_ratio * s.confining_pressure;
  g.void_ratio = s.void_ratio;
  g.window_steps = std::max<std::int64_t>(10 * s.check_every, 5000);
  g.probe_steps = g.window_steps / 2;
  g.settle_steps = g.window_steps;
  g.max_growth_steps = std::max<std::int64_t>(80 * g.window_steps, 20 * s.growth_steps);
  g.equilibrium_tolerance = s.equilibrium_tolerance;
  return g;
}

GenerationControl::GenerationControl(const GenerationSettings& s) : set_(s) {
  rate_max_ = (1 - s.placement_scale) / static_cast<double>(std::max<std::int64_t>(1, s.growth_steps));
  factor_ = s.placement_scale;
}

GenerationControl::Event GenerationControl::update(const PackingSample& s, double unbalanced_ratio) {
  ++step_;
  fast_stress_ += (s.mean_stress - fast_stress_) / kControlSteps;
  sum_stress_ += s.mean_stress;
  sum_kinetic_ += s.kinetic_stress;
  samples_ += 1;
  if (s.coordination >= 0) last_z_ = s.coordination;
  if (s.mechanical_coordination >= 0) last_zm_ = s.mechanical_coordination;
  if (window_e0_ < 0) window_e0_ = s.void_ratio;
  const Phase before = phase_;
  switch (phase_) {
    case Phase::growing:
      grow();
      if (factor_ >= 1) {  // e0 reached (settle() unloads it if it is jammed under stress)
        phase_ = Phase::settling;
        phase_start_ = step_;
        return Event::reached_void_ratio;
      }
      if (step_ - window_start_ >= set_.window_steps) end_window(s);
      break;
    case Phase::probing:
      if (step_ - phase_start_ > set_.probe_steps / 2) {  // the second half, after the relaxation
        probe_stress_ += s.mean_stress;
        probe_samples_ += 1;
      }
      if (step_ - phase_start_ >= set_.probe_steps) end_probe(s);
      break;
    case Phase::decompressing: decompress(s); break;
    case Phase::settling: settle(s, unbalanced_ratio); break;
    case Phase::done: break;
  }
  if (jammed_ && before != Phase::decompressing && phase_ == Phase::decompressing) return Event::jammed;
  if (phase_ == Phase::done && before != Phase::done) return Event::done;
  return Event::none;
}

void GenerationControl::grow() {
  // servo on the mean stress: full rate while nothing carries stress, none at sigma_c,
  // shrinking above it (a packing pushed past its jam by the growth relaxes back)
  const double target = set_.compaction_stress;
  const double g = target > 0 ? std::clamp(1 - fast_stress_ / target, -1.0, 1.0) : 1.0;
  factor_ = std::clamp(factor_ + rate_max_ * g, set_.placement_scale, 1.0);
}

void GenerationControl::decompress(const PackingSample& s) {
  // unload a jammed packing to sigma_h slowly (a few thousand steps: the unloading is
  // elastic, a fast one would throw grains off their contacts), slower near sigma_h; ends on
  // the first sample at or below it (the average lags behind)
  const double target = set_.handover_stress;
  const double g = fast_stress_ > target ? 1 - target / fast_stress_ : 0.0;
  factor_ = std::clamp(factor_ - kUnloadRate * rate_max_ * g, set_.placement_scale, 1.0);
  if (s.mean_stress <= target || step_ - phase_start_ >= kUnloadSteps * set_.settle_steps) {
    phase_ = Phase::settling;
    phase_start_ = step_;
    unloaded_ = true;
  }
}

void GenerationControl::settle(const PackingSample& s, double unbalanced_ratio) {
  const std::int64_t settled = step_ - phase_start_;
  const double scale = jammed_ || unloaded_ ? set_.handover_stress : set_.compaction_stress;
  final_e_ = s.void_ratio;
  if (!unloaded_ && settled >= set_.probe_steps && fast_stress_ > 2 * set_.handover_stress &&
      last_zm_ >= kIsostatic - kIsostaticTolerance) {
    // e0 reached, and the packing is jammed under more than sigma_h (a stress of the growth
    // rate would have relaxed by now): unloaded like a jammed packing
    phase_ = Phase::decompressing;
    phase_start_ = step_;
    jam_e_ = s.void_ratio;
    jam_stress_ = fast_stress_;
    jam_zm_ = last_zm_;
    return;
  }
  const bool stressed = !unloaded_ && fast_stress_ > 2 * set_.handover_stress;  // may still need unloading
  if (fast_stress_ < 0.01 * scale) {
    // no contact network to equilibrate; the consolidation compresses it to p
    end_note_ = "generation: e = " + fmt(s.void_ratio) + (factor_ >= 1 ? " (e0)" : "") +
                " on a packing that carries no stress (" + fmt(fast_stress_) + " Pa); handed to the consolidation";
    phase_ = Phase::done;
  } else if (unbalanced_ratio >= 0 && unbalanced_ratio < set_.equilibrium_tolerance &&
             !(stressed && settled < set_.probe_steps)) {
    end_note_ = "generation: e = " + fmt(s.void_ratio) + ", equilibrium at mean stress " + fmt(fast_stress_) +
                " Pa (unbalanced ratio " + fmt(unbalanced_ratio) + ") after " + std::to_string(settled) +
                " steps of settling";
    phase_ = Phase::done;
  } else if (settled >= set_.settle_steps) {
    end_note_ = "generation: e = " + fmt(s.void_ratio) + ", settled for " + std::to_string(settled) +
                " steps at mean stress " + fmt(fast_stress_) +
                " Pa; handed to the consolidation, which brings it to equilibrium at p";
    phase_ = Phase::done;
  }
}

void GenerationControl::start_window(const PackingSample& s) {
  window_start_ = step_;
  window_e0_ = s.void_ratio;
  sum_stress_ = sum_kinetic_ = samples_ = 0;
}

void GenerationControl::end_window(const PackingSample& s) {
  const double stress = samples_ > 0 ? sum_stress_ / samples_ : 0;
  const double densified = window_e0_ - s.void_ratio;
  start_window(s);
  if (step_ >= set_.max_growth_steps) {
    // still densifying slowly under sigma_c: the densest state this budget reaches
    declare_jam(s, stress);
    return;
  }
  // The servo holds about sigma_c and the packing hardly densifies (or is isostatic already):
  // either it is jammed (its contacts carry sigma_c statically) or the growth drives the
  // stress (grains pushed faster than they rearrange); the probe tells the two apart.
  if (stress >= 0.5 * set_.compaction_stress && (densified < kProbeDensification || last_zm_ >= kIsostatic)) {
    phase_ = Phase::probing;
    phase_start_ = step_;
    probe_stress_ = probe_samples_ = 0;
  }
}

void GenerationControl::end_probe(const PackingSample& s) {
  // growth paused for probe_steps: a jammed packing keeps its stress and its isostatic contact
  // network; one whose stress came from the growth rate relaxes and loses contacts
  const double held = probe_samples_ > 0 ? probe_stress_ / probe_samples_ : 0;
  const double kinetic = samples_ > 0 ? sum_kinetic_ / samples_ : 0;
  start_window(s);
  if (held >= kHeldFraction * set_.compaction_stress && last_zm_ >= kIsostatic - kIsostaticTolerance &&
      kinetic < 0.1 * held)
    declare_jam(s, held);
  else
    phase_ = Phase::growing;
}

void GenerationControl::declare_jam(const PackingSample& s, double held) {
  jammed_ = true;
  phase_ = Phase::decompressing;
  phase_start_ = step_;
  jam_e_ = s.void_ratio;
  jam_stress_ = held;
  jam_zm_ = last_zm_;
}

std::string GenerationControl::jam_note() const {
  const bool budget = step_ >= set_.max_growth_steps;
  return "generation: " +
         std::string(budget ? "still densifying slowly after " + std::to_string(step_) + " steps, stopped" : "jammed") +
         " at void ratio " + fmt(jam_e_) + " under the compaction stress (mean stress held " + fmt(jam_stress_) +
         " Pa, mechanical coordination " + fmt(jam_zm_, 3) + "); unloading to " + fmt(set_.handover_stress) + " Pa";
}

std::string GenerationControl::outcome_warning(const Scene& s) const {
  if (phase_ != Phase::done || final_e_ <= s.void_ratio + kReachedTolerance) return {};
  const DensestPackingEstimate est = densest_random_packing(s);
  const std::string how = jammed_ ? "the packing jammed at e = " + fmt(jam_e_) + " under " + fmt(jam_stress_) + " Pa"
                                  : "e0 was reached only jammed under " + fmt(jam_stress_) + " Pa";
  return "generation: void ratio " + fmt(final_e_) + " instead of e0 = " + fmt(s.void_ratio) + " (" + how +
         ", frictionless, and was unloaded to " + fmt(set_.handover_stress) + " Pa; mechanical coordination " +
         fmt(jam_zm_, 3) + "): the sample keeps e = " + fmt(final_e_) + ". " + what_to_change(est);
}

const std::vector<GenerationControl::Field>& GenerationControl::fields() {
  // Integers, enums and flags are stored as float64 (exact below 2^53).
  using G = GenerationControl;
  static const std::vector<Field> f = {
      {"generation.phase", [](const G& g) { return static_cast<double>(g.phase_); },
       [](G& g, double v) { g.phase_ = static_cast<Phase>(static_cast<int>(v)); }},
      {"generation.jammed", [](const G& g) { return g.jammed_ ? 1.0 : 0.0; },
       [](G& g, double v) { g.jammed_ = v != 0; }},
      {"generation.unloaded", [](const G& g) { return g.unloaded_ ? 1.0 : 0.0; },
       [](G& g, double v) { g.unloaded_ = v != 0; }},
      {"generation.radius_factor", [](const G& g) { return g.factor_; }, [](G& g, double v) { g.factor_ = v; }},
      {"generation.control_stress", [](const G& g) { return g.fast_stress_; },
       [](G& g, double v) { g.fast_stress_ = v; }},
      {"generation.step", [](const G& g) { return static_cast<double>(g.step_); },
       [](G& g, double v) { g.step_ = static_cast<std::int64_t>(v); }},
      {"generation.window_start", [](const G& g) { return static_cast<double>(g.window_start_); },
       [](G& g, double v) { g.window_start_ = static_cast<std::int64_t>(v); }},
      {"generation.phase_start", [](const G& g) { return static_cast<double>(g.phase_start_); },
       [](G& g, double v) { g.phase_start_ = static_cast<std::int64_t>(v); }},
      {"generation.window_void_ratio", [](const G& g) { return g.window_e0_; },
       [](G& g, double v) { g.window_e0_ = v; }},
      {"generation.window_stress_sum", [](const G& g) { return g.sum_stress_; },
       [](G& g, double v) { g.sum_stress_ = v; }},
      {"generation.window_kinetic_sum", [](const G& g) { return g.sum_kinetic_; },
       [](G& g, double v) { g.sum_kinetic_ = v; }},
      {"generation.window_samples", [](const G& g) { return g.samples_; }, [](G& g, double v) { g.samples_ = v; }},
      {"generation.probe_stress_sum", [](const G& g) { return g.probe_stress_; },
       [](G& g, double v) { g.probe_stress_ = v; }},
      {"generation.probe_samples", [](const G& g) { return g.probe_samples_; },
       [](G& g, double v) { g.probe_samples_ = v; }},
      {"generation.coordination", [](const G& g) { return g.last_z_; }, [](G& g, double v) { g.last_z_ = v; }},
      {"generation.mechanical_coordination", [](const G& g) { return g.last_zm_; },
       [](G& g, double v) { g.last_zm_ = v; }},
      {"generation.jam_void_ratio", [](const G& g) { return g.jam_e_; }, [](G& g, double v) { g.jam_e_ = v; }},
      {"generation.jam_stress", [](const G& g) { return g.jam_stress_; }, [](G& g, double v) { g.jam_stress_ = v; }},
      {"generation.jam_mechanical_coordination", [](const G& g) { return g.jam_zm_; },
       [](G& g, double v) { g.jam_zm_ = v; }},
      {"generation.final_void_ratio", [](const G& g) { return g.final_e_; }, [](G& g, double v) { g.final_e_ = v; }},
  };
  return f;
}

void GenerationControl::save(std::map<std::string, double>& attributes) const {
  for (const Field& f : fields()) attributes[f.name] = f.get(*this);
}

bool GenerationControl::load(const std::map<std::string, double>& attributes, const std::string& where) {
  if (!attributes.count("generation.phase")) return false;
  for (const Field& f : fields()) {
    const auto it = attributes.find(f.name);
    if (it == attributes.end())
      throw InputError(where, std::string("resume: the last frame's restart state has no attribute ") + f.name);
    f.set(*this, it->second);
  }
  const int phase = static_cast<int>(phase_);
  if (phase < 0 || phase > static_cast<int>(Phase::done) || !(factor_ >= set_.placement_scale && factor_ <= 1) ||
      step_ < 0)
    throw InputError(where, "resume: the last frame's generation restart state is out of range (corrupt?)");
  return true;
}

void GenerationControl::restore_legacy(double factor, bool growth_stopped) {
  factor_ = std::clamp(factor, set_.placement_scale, 1.0);
  if (growth_stopped || factor_ >= 1) {
    phase_ = Phase::settling;
    jammed_ = growth_stopped;
  }
}

}  // namespace tx::sim
