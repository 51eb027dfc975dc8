#pragma once
/// \file Scene files of the DEM driver (TOML, docs/scene-format.md). Every key is declared in
/// a schema with its dimension (unit), range, default (or "required") and doc; unknown keys
/// (with "did you mean"), duplicates, missing required keys, values of the wrong dimension
/// and out-of-range values are tx::InputError with "file:line". `--set key=value` overrides
/// a file entry; its errors name `--set`.
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sim/contact/law_config.hpp"
#include "sim/membrane_factory.hpp"

namespace tx::sim {

/// A fully validated scene, SI units.
struct Scene {
  std::string source;  ///< file name (or "<string>")
  std::string text;    ///< the scene file as given
  std::string name;
  std::uint64_t seed = 1;
  // [sample]
  double height = 0, diameter = 0;  ///< m
  // [grains]
  std::int64_t count = 0;              ///< 0 = derived from void ratio, d50 and the volume
  double void_ratio = 0;               ///< target e0 after growth
  double d50 = 0;                      ///< m (mass-based median)
  double cu = 1;                       ///< d60/d10
  double density = 0;                  ///< kg/m3 (true density; used for I)
  double mass_scaling = 1;             ///< factor on grain masses and inertias (dt grows as sqrt)
  double placement_scale = 0.7;        ///< radius factor at placement before growth
  std::int64_t growth_steps = 0;       ///< steps of the radius growth at its full rate (grains apart)
  double compaction_stress = 6e6;      ///< Pa, growth servo: mean stress the growth compacts to (at least p)
  double handover_stress_ratio = 0.1;  ///< a jammed packing is unloaded to this, x p, before the consolidation
  // [contact], [materials.*]
  std::string contact_law = "hertz_mindlin";  ///< key of a law in sim/contact/registry.hpp
  ContactMaterial grain_grain, grain_platen, grain_membrane;
  // [damping]
  double local_damping = 0;  ///< Cundall alpha on grains
  // [lateral], [membrane]
  std::string lateral_model;  ///< a name of sim/lateral_boundaries.cpp: "rigid_servo_cylinder" | "faceted" | "bonded"
  double wall_servo_gain = 0.5, wall_max_velocity = 0.05;
  MembraneSceneParams membrane;
  // [loading]
  double confining_pressure = 0;     ///< Pa
  double ramp_time = 0;              ///< s, consolidation ramp
  double equilibrium_tolerance = 0;  ///< unbalanced-force ratio that ends consolidation
  double pressure_tolerance = 0.01;  ///< relative
  /// |sum F_res (x) x| / V relative to p, grains and membrane nodes each (the static closure
  /// residual the analysis quotes): a coherent slow mode (the sample breathing on a soft
  /// membrane) passes the mean unbalanced-force test long before it has died out
  double resultant_tolerance = 0.005;
  std::int64_t max_consolidation_steps = 0;
  double shear_velocity = 0;  ///< m/s, bottom platen moving up
  double target_axial_strain = 0;
  double platen_servo_gain = 0.05, platen_max_velocity = 0.05;
  // [output]
  std::int64_t output_every_steps = 0;  ///< frames during generation/consolidation (and shear if no strain increment)
  double output_every_strain = 0;       ///< frames during shear every this axial strain (0 = use steps)
  // [numerics]
  double timestep_safety = 0.25;   ///< dt = safety x critical
  double timestep = 0;             ///< s; 0 = automatic; above critical is refused
  double skin = 0;                 ///< m; 0 = 0.15 d50
  std::int64_t threads = 0;        ///< 0 = OpenMP default
  std::int64_t check_every = 100;  ///< steps between equilibrium checks

  /// "file:line" of a key as given (or "--set", or the file name for a default).
  std::map<std::string, std::string> locations;
  /// Every key's value in a canonical form (numbers in SI, "%.17g"): two scenes with equal
  /// maps run identically, however their files spell the values ("0.06 m/s" vs "60 mm/s").
  std::map<std::string, std::string> canonical;
  std::string location(const std::string& key) const;
};

/// Reads and validates a scene file; `overrides` are "key=value" strings from --set.
Scene load_scene(const std::filesystem::path& path, const std::vector<std::string>& overrides = {});
/// Same from text; `source` names it in messages.
Scene parse_scene(std::string_view text, const std::string& source, const std::vector<std::string>& overrides = {});
/// The schema with units, ranges, defaults and docs (for `triaxkit simulate --print-schema`).
std::string scene_schema_text();
/// The canonical form (Scene::canonical) of a key's default; nullopt for a required or unknown
/// key. (A run started before a key existed ran at its default.)
std::optional<std::string> canonical_default(const std::string& key);

}  // namespace tx::sim
