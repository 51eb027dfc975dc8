#pragma once
/// \file A LAMMPS run of a `triaxkit export lammps` folder as a stream of frames: the folder's
/// `triaxkit-lammps.toml` names the dumps and their columns, so `triaxkit analyze DIR` needs no
/// option (docs/lammps-export.md).
///
/// Per frame (one step on which every dump of the deck wrote):
/// - grains, pair contacts (group 3) and the grain resultants (the `fix store/force` taken
///   before the local damping) from the atom and pair dumps (LammpsDumpSource);
/// - platens and the lateral wall from the three servo atoms of `out/boundary.lammpstrj`: the
///   platen faces (z of two of them), the wall radius (x of the third; frame scalar
///   `wall_radius`, the rigid cylinder's V = pi R^2 H of the analysis), the stage, the pressure
///   applied (frame scalar `confining_pressure`) and the forces of the grains on the platens;
/// - groups (1) and (2) from the wall contacts of `out/walls.lammpstrj` (one row per grain
///   touching a wall: flag, force on the grain, closest wall point of each wall), each at the
///   middle of its overlap (the convention of triaxkit's own walls);
/// - bonded membrane frames (when the deck has a membrane): sphere state, triangulation, bonds
///   (group 6 with membrane-membrane contacts), grain-membrane contacts (2), the pressure
///   forces (5), the O-ring forces of the attached rings (4) and the membrane resultants.
#include <filesystem>
#include <memory>

#include "core/frame_source.hpp"

namespace tx::readers {

/// The metadata file of an export folder.
inline constexpr const char* kLammpsExportMeta = "triaxkit-lammps.toml";

/// True if `path` is an export folder (holds kLammpsExportMeta) or that file itself.
bool is_lammps_export(const std::filesystem::path& path);

class LammpsExportSource : public FrameSource {
 public:
  /// \param path the export folder or its metadata file. Throws InputError for a missing or
  /// malformed metadata file, or dumps that are missing (the deck has not been run).
  explicit LammpsExportSource(const std::filesystem::path& path);
  ~LammpsExportSource() override;
  const RunMeta& meta() const override;
  std::optional<Frame> next() override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tx::readers
