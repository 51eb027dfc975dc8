#pragma once
/// \file `triaxkit export lammps`: a scene (and optionally a state of one of our runs) written
/// as a complete LAMMPS input folder (issue 21; docs/lammps-export.md):
///
///   DIR/in.triaxkit        the deck: contact law, platens and lateral boundary as granular
///                          walls, servo controls, consolidation then strain-controlled shear,
///                          the dumps our readers take
///   DIR/grains.data        the grains (and three "servo atoms" that carry the boundary state)
///   DIR/membrane.data      bonded membrane spheres and bonds (bonded scenes only)
///   DIR/scene.toml         the scene as exported (every key resolved)
///   DIR/triaxkit-lammps.toml  what `triaxkit analyze DIR` needs: files, columns, p, geometry
///   DIR/README.md          the command, and what is mapped exactly / approximated
///   DIR/out/               where the deck writes its dumps
///
/// Models LAMMPS cannot express are refused with an InputError that says why (the faceted
/// CST membrane; a shear-stage state, whose tangential springs a data file cannot carry; any
/// scene key the exporter does not know).
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "sim/scene.hpp"

namespace tx::exporters {

struct LammpsExportOptions {
  std::filesystem::path out_dir;
  /// Start from a frame of this run (its grains, platens and boundary) instead of generating
  /// the sample in LAMMPS.
  std::optional<std::filesystem::path> from_run;
  /// Frame index in from_run; default: the consolidated state (the first shear frame), else
  /// the last frame.
  std::optional<std::size_t> frame;
  /// Replace an existing non-empty out_dir (written beside it first, then swapped in).
  bool overwrite = false;
  /// The command line, recorded in the README and the metadata.
  std::string command_line;
  /// Input files that must never be overwritten (the scene file; from_run is added).
  std::vector<std::filesystem::path> inputs;
};

struct LammpsExportSummary {
  std::filesystem::path out_dir;
  std::size_t grains = 0;
  std::size_t membrane_spheres = 0;
  std::string source;              ///< "generation protocol" or "<run> frame k (step s)"
  std::string run_command;         ///< e.g. "cd DIR && mpirun -np 2 lmp -in in.triaxkit"
  std::vector<std::string> notes;  ///< what is approximated (also in README.md)
};

/// Name of the metadata file `triaxkit analyze DIR` reads (readers/lammps_export_reader.*).
inline constexpr const char* kLammpsMetaFile = "triaxkit-lammps.toml";

/// Writes the folder. Throws InputError for a scene or state the export cannot map, or an
/// output that would overwrite an input or an existing folder without `overwrite`.
LammpsExportSummary export_lammps(const sim::Scene& scene, const LammpsExportOptions& options);

}  // namespace tx::exporters
