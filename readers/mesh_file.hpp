#pragma once
/// \file Boundary mesh files of LIGGGHTS / LAMMPS runs (issue 15, `--mesh`): the wall or
/// membrane mesh that encloses the sample, as the codes read or write it.
///
/// Formats (told from the bytes, gzip allowed):
/// - STL, ASCII (`solid ... facet normal ... outer loop vertex x y z ...`, as `dump mesh/stl`
///   and the meshes LIGGGHTS reads) or binary (80-byte header, count, 50 bytes per triangle);
/// - legacy VTK POLYDATA, ASCII: the "DataFile Version 5.1" layout (POLYGONS n m + OFFSETS +
///   CONNECTIVITY) that LIGGGHTS 3.8 writes through VTK 9 (`dump mesh/vtk`), and the 4.2
///   layout (one "k i1 .. ik" row per polygon). Polygons of more than 3 vertices are fanned.
/// Parsing is ours (not CGAL's STL reader) for the file:line errors every triaxkit reader gives.
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/run.hpp"

namespace tx::readers {

/// Triangles of a mesh file: 3 columns per triangle (3t, 3t+1, 3t+2), in m (the file's length
/// unit times `length_unit`). Throws InputError naming the file, line and field.
Matrix3X read_mesh_triangles(const std::filesystem::path& path, double length_unit = 1.0);

/// The `--mesh` files of a run: one file (the same mesh for every frame: a fixed wall) or one
/// per frame, matched by the step number in the file name (the last digits of its stem, as
/// `dump mesh/stl 2000 mesh_*.stl` names them).
class MeshSeries {
 public:
  /// \param axial_axis the source's axis ("x", "y", "z" or ""): the mesh is rotated as the
  /// reader rotates the frames (readers/axis.hpp).
  MeshSeries(std::vector<std::filesystem::path> files, double length_unit, const std::string& axial_axis);
  /// The triangles for the frame of `step` (sample axis z). Throws InputError if no file has it.
  Matrix3X at_step(std::int64_t step) const;
  /// "--mesh FILE" or "--mesh N files (FIRST ... LAST)" for the stated sources.
  std::string label() const;

 private:
  Matrix3X rotated(Matrix3X m) const;
  std::vector<std::filesystem::path> files_;
  std::map<std::int64_t, std::filesystem::path> by_step_;
  Matrix3X single_;
  double length_unit_ = 1;
  std::string axis_;
};

}  // namespace tx::readers
