#pragma once
/// \file LAMMPS and LIGGGHTS text dumps as a stream of frames: a `dump custom` atom series
/// (any column order the header declares) plus, optionally, `dump local` series of
/// grain-grain contacts (group 3) and wall contacts (LIGGGHTS `wall/gran/local`: groups 1, 2).
/// Frames of the local series are matched to atom frames by timestep.
///
/// Sample geometry (issue 15): a periodic box gives the frame scalars "sample_volume" (box
/// volume) and "sample_height" (its length along the axis). Platens: with wall contacts whose
/// layout has the wall point (wx wy wz: LIGGGHTS' closest point on the facet), the plane of the
/// points of each platen's contacts (as printed, %g: 6 digits) when both platens have contacts
/// and each one's points lie in one horizontal plane; ReaderOptions::platen_file (a `fix print`
/// table) overrides the positions it has and gives the platen forces.
///
/// Local dumps name their columns generically (c_pl[1] ...), so the meaning of each column is a
/// layout of roles (ReaderOptions::pair_columns / wall_columns; defaults below):
///
/// | role | meaning |
/// |---|---|
/// | id1 id2 | atom ids of the pair (force acts on id1) |
/// | x1 y1 z1, x2 y2 z2 | positions of the two atoms |
/// | fx fy fz | total contact force on id1 (or on the grain, for walls) |
/// | fnx fny fnz, ftx fty ftz | its normal and tangential parts (total = sum when fx is absent) |
/// | rx ry rz | x1 - x2 (LAMMPS pair granular p10-p12, minimum image) |
/// | cpx cpy cpz | contact point (all-zero rows: not filled, as LIGGGHTS walls) |
/// | periodic | 1 if the contact crosses a periodic boundary |
/// | id, mesh, facet, wx wy wz | walls: grain id, mesh index, facet index, closest point on the wall |
/// | dist delta fn ft area | informational; "-" = ignored column |
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/frame_source.hpp"
#include "readers/dump_frame.hpp"
#include "readers/reader_options.hpp"

namespace tx::readers {

enum class DumpFlavor { lammps, liggghts };

/// LIGGGHTS 3.8 `compute pair/gran/local pos id force force_normal force_tangential torque
/// contactArea delta contactPoint` (26 columns; LIGGGHTS fixes the order).
inline constexpr const char* kLiggghtsPairColumns =
    "x1 y1 z1 x2 y2 z2 id1 id2 periodic fx fy fz fnx fny fnz ftx fty ftz - - - area delta cpx cpy cpz";
/// LIGGGHTS 3.8 `compute wall/gran/local` with the same keywords (26 columns).
inline constexpr const char* kLiggghtsWallColumns =
    "wx wy wz x2 y2 z2 mesh facet id fx fy fz fnx fny fnz ftx fty ftz - - - area delta cpx cpy cpz";
/// LAMMPS `compute property/local patom1 patom2` + `compute pair/local dist force fx fy fz p1 p2
/// p3 p4 p10 p11 p12` with pair granular (14 columns).
inline constexpr const char* kLammpsPairColumns = "id1 id2 dist fn fnx fny fnz ftx fty ftz ft rx ry rz";
/// The platen table of the reference LIGGGHTS cell (`fix print` of step, top platen z, the
/// forces on the bottom, top and lateral meshes; docs/reanalysis.md).
inline constexpr const char* kPlatenColumns = "step ztop fbx fby fbz ftx fty ftz - - -";

class LammpsDumpSource : public FrameSource {
 public:
  /// \param atom_files the `dump custom` series (one or many files, sorted naturally)
  LammpsDumpSource(std::vector<std::filesystem::path> atom_files, const ReaderOptions& opts, DumpFlavor flavor);
  /// From readers already open (in-memory inputs for fuzzing); `pairs` / `walls` may be null.
  LammpsDumpSource(std::unique_ptr<DumpReader> atoms, std::unique_ptr<DumpReader> pairs,
                   std::unique_ptr<DumpReader> walls, const ReaderOptions& opts, DumpFlavor flavor);
  ~LammpsDumpSource() override;
  const RunMeta& meta() const override;
  std::optional<Frame> next() override;
  /// Decompressed bytes read so far over all series.
  std::uint64_t bytes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Builds the grain part of a frame from an atom dump frame (exposed for fuzzing and tests).
/// Throws InputError naming the row/column for missing columns or bad values.
void atoms_to_frame(const DumpFrame& d, const ReaderOptions& opts, Frame& out);

}  // namespace tx::readers
