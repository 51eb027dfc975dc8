#pragma once
/// \file The CGAL types of the two translation units that use CGAL (geometry.cpp,
/// mesh_volume.cpp); include it nowhere else (CGAL headers cost seconds per unit to compile).
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>

namespace tx::corrections::cgal {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;

}  // namespace tx::corrections::cgal
