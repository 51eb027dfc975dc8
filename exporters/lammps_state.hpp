#pragma once
/// \file What a LAMMPS export starts from (internal to tx::exporters): the grains, the platens
/// and the lateral boundary, either generated here (the generation protocol: grains placed at a
/// reduced size, grown in LAMMPS) or taken from a frame of one of our runs, and the bonded
/// membrane lattice when the scene has one.
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/run.hpp"
#include "sim/scene.hpp"

namespace tx::exporters {

/// Bonded membrane spheres and bonds as LAMMPS atoms (type 3) and harmonic bonds.
struct MembraneExport {
  Matrix3X position;              ///< m
  Matrix3X velocity;              ///< m/s (zero for a new lattice)
  Eigen::VectorXd radius, mass;   ///< m, kg
  std::vector<std::int8_t> ring;  ///< -1 free, 0 bottom, 1 top
  Eigen::Matrix<std::int64_t, 2, Eigen::Dynamic> bonds;
  Eigen::VectorXd rest_length;  ///< m per bond
  Eigen::Matrix<std::int64_t, 3, Eigen::Dynamic> triangles;
  Eigen::VectorXd pressure_area;   ///< m^2 per sphere: tributary area A0 (pressure p A0 on it)
  double centre_radius = 0;        ///< m, radius of the centre cylinder at creation
  double bottom_z = 0, top_z = 0;  ///< m, platen planes at creation
  double normal_stiffness = 0;     ///< k_n (N/m) of Eq. 1
  double shear_stiffness = 0;      ///< k_s (N/m) of Eq. 1 (not in LAMMPS' harmonic bonds)
  bool on_at_start = false;        ///< true: taken from a frame (already on); false: put on after consolidation
};

struct ExportState {
  Matrix3X position, velocity, angular_velocity;  ///< grains, m, m/s, rad/s
  Eigen::VectorXd radius, mass;                   ///< final radii (m) and masses (kg)
  bool generate = false;  ///< run the generation stage in LAMMPS (radii start at placement_factor x radius)
  double placement_factor = 1;
  double cylinder_radius = 0;      ///< m, lateral rigid wall (container, servo cylinder) at the start
  double bottom_z = 0, top_z = 0;  ///< m
  double timestep = 0;             ///< s
  double critical_timestep = 0;    ///< s
  std::string critical_pair;
  std::string source;               ///< "generation protocol" or "RUN frame k (step s, stage)"
  Stage stage = Stage::generation;  ///< stage of the state (generation protocol: generation)
  std::optional<MembraneExport> membrane;
  std::vector<std::string> notes;
};

/// The generation protocol: the scene's PSD (scaled to e0 exactly), placed at random without
/// overlap at grains.placement_scale x size in the cylinder (largest first, the scene's seed).
ExportState generated_state(const sim::Scene& scene);
/// A frame of a run (InputError for a state the export cannot start from).
ExportState frame_state(const sim::Scene& scene, const std::string& run_path, std::optional<std::size_t> frame);

}  // namespace tx::exporters
