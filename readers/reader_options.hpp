#pragma once
/// \file Options every reader takes. Units are converted at the boundary: a reader returns SI.
#include <filesystem>
#include <string>
#include <vector>

namespace tx::readers {

struct ReaderOptions {
  /// Registry key ("lammps_dump", "liggghts_dump", "yade_csv", "generic_csv"); empty = sniff
  /// the header of the first path.
  std::string format;
  /// LAMMPS/LIGGGHTS `units` style of the dumps: "si", "cgs", "micro" or "nano" (LAMMPS
  /// dumps do not say, unless they carry `ITEM: UNITS`, which then must agree).
  std::string units = "si";
  /// Length of one source length unit in m, for unitless sources (generic CSV columns without
  /// a "[unit]" in their header); 1 = SI.
  double length_unit = 1.0;
  /// Timestep of the source in s (its own units style converted); frame time = step x dt when
  /// the dump has no `ITEM: TIME`. 0 = unknown (time left 0 unless the source has it).
  double timestep = 0;
  /// `dump local` files with grain-grain contacts (one or many per frame series).
  std::vector<std::filesystem::path> pair_files;
  /// `dump local` files with wall contacts (LIGGGHTS `compute wall/gran/local`).
  std::vector<std::filesystem::path> wall_files;
  /// Role of each column of the pair / wall local dumps, blank-separated ("-" = unused); see
  /// readers/local_columns.hpp for the roles. Empty = the format's default layout.
  std::string pair_columns;
  std::string wall_columns;
  /// Role of each LIGGGHTS mesh index (order of `fix wall/gran ... meshes`), comma-separated:
  /// "bottom" / "top" platen -> group (1), "lateral" -> group (2).
  std::string wall_roles = "bottom,lateral,top";
  /// Use only the normal part of wall contact forces (LIGGGHTS local computes add a tangential
  /// damping term that frictionless walls never applied; see the LIGGGHTS reference README).
  bool wall_normal_force_only = false;
  /// Platen positions per step for dumps that have none (LIGGGHTS / LAMMPS `fix print` of the
  /// platen mesh positions and forces): a blank-separated table, `#` lines skipped, one row per
  /// step; the role of each column in platen_columns. Empty = none.
  std::filesystem::path platen_file;
  /// Roles of the platen_file columns, blank-separated: step, zbot, ztop (axial position of the
  /// bottom / top platen face, length units of the dumps), fbx fby fbz, ftx fty ftz (force of the
  /// grains on the bottom / top platen, force units), "-" ignored. Empty = the layout of the
  /// reference LIGGGHTS cell (docs/reanalysis.md): "step ztop fbx fby fbz ftx fty ftz - - -".
  std::string platen_columns;
  /// Names of the three atom-dump columns that hold the unbalanced force of each grain, blank-
  /// separated (e.g. "f_fc[1] f_fc[2] f_fc[3]": a `fix store/force` taken before a damping fix
  /// adds its force); empty = "fx fy fz".
  std::string atom_force_columns;
  /// Axis of the sample in the source ("x", "y", "z", or "" = the source's own, e.g. YADE
  /// walls: y). Vectors are rotated by a cyclic permutation so that the axis becomes z.
  std::string axial_axis;
};

}  // namespace tx::readers
