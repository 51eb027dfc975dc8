#pragma once
/// \file The sample enclosed by a lateral boundary mesh (issue 15): the wall or membrane mesh of
/// a LIGGGHTS / LAMMPS run (`--mesh`, STL or VTK as LIGGGHTS writes them) closed by the two
/// platen planes. CGAL (Polygon_mesh_processing: polygon soup repair and orientation, clip,
/// volume) in mesh_volume.cpp, the second and last translation unit with CGAL.
#include <optional>
#include <string>
#include <utility>

#include "core/run.hpp"

namespace tx::corrections {

struct MeshSample {
  double volume = 0;            ///< m3, between the planes
  double lateral_area = 0;      ///< m2, of the lateral surface between the planes
  double a_end_bottom = 0;      ///< m2, section of the tube at the bottom plane
  double a_end_top = 0;         ///< m2
  double radius_mid = 0;        ///< m, sqrt(section / pi) half way between the planes
  double z_min = 0, z_max = 0;  ///< m, extent of the lateral surface
};

/// \param triangles 3 vertices per triangle (columns 3t, 3t+1, 3t+2) [m], sample axis z.
/// Horizontal triangles (all three vertices at one z: the platen facets of a LIGGGHTS mesh
/// dump) are left out; the others must form one tube (two border loops) after the vertices
/// that coincide are merged; any orientation (made consistent and outward here).
/// \param z_bottom, z_top the platen planes [m]; a plane within 1e-9 of the tube's height of
/// its end is taken as that end. Throws InputError(location, ...) if the tube does not reach
/// a plane, is not a tube, or self-intersects.
MeshSample mesh_sample(const Matrix3X& triangles, double z_bottom, double z_top, const std::string& location);

/// The platen planes (lowest, highest z) of the horizontal triangles of a mesh dump (LIGGGHTS
/// `dump mesh/stl|vtk` writes the platen meshes with the lateral one); nullopt unless there are
/// horizontal triangles at two different heights.
std::optional<std::pair<double, double>> mesh_platen_planes(const Matrix3X& triangles);

}  // namespace tx::corrections
