// The second translation unit of triaxkit with CGAL (geometry.cpp is the first): the clip of a
// closed tube by the platen planes (corefinement, heavy to compile) is kept out of geometry.cpp.
#include "corrections/mesh_volume.hpp"

#include <CGAL/Polygon_mesh_processing/clip.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/triangulate_faces.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "core/error.hpp"
#include "core/line_reader.hpp"
#include "corrections/cgal_mesh.hpp"
#include "corrections/geometry.hpp"

namespace tx::corrections {
namespace {

using cgal::Kernel;
using cgal::Mesh;
using cgal::Point;
namespace PMP = CGAL::Polygon_mesh_processing;

bool horizontal(const Eigen::Ref<const Matrix3X>& c, double tol) {
  return c.row(2).maxCoeff() - c.row(2).minCoeff() <= tol;
}

double z_tolerance(const Matrix3X& tri) {
  return 1e-9 * std::max(tri.row(2).maxCoeff() - tri.row(2).minCoeff(), 1e-300);
}

}  // namespace

std::optional<std::pair<double, double>> mesh_platen_planes(const Matrix3X& tri) {
  if (tri.cols() < 3 || tri.cols() % 3 != 0) return std::nullopt;
  const double tol = z_tolerance(tri);
  double lo = INFINITY, hi = -INFINITY;
  for (Eigen::Index t = 0; t < tri.cols() / 3; ++t) {
    const auto c = tri.middleCols<3>(3 * t);
    if (!horizontal(c, tol)) continue;
    lo = std::min(lo, c.row(2).mean());
    hi = std::max(hi, c.row(2).mean());
  }
  if (!(hi - lo > tol)) return std::nullopt;
  return std::pair{lo, hi};
}

MeshSample mesh_sample(const Matrix3X& tri, double z_bottom, double z_top, const std::string& location) {
  if (tri.cols() % 3 != 0 || tri.cols() == 0)
    throw InputError(location,
                     "mesh: expected 3 vertices per triangle, got " + std::to_string(tri.cols()) + " vertices");
  const double tol = z_tolerance(tri);
  // Lateral triangles only: a platen facet has its three vertices at one z.
  std::vector<Point> points;
  std::vector<std::array<std::size_t, 3>> polygons;
  for (Eigen::Index t = 0; t < tri.cols() / 3; ++t) {
    const auto c = tri.middleCols<3>(3 * t);
    if (horizontal(c, tol)) continue;
    std::array<std::size_t, 3> p{};
    for (int k = 0; k < 3; ++k) {
      p[static_cast<std::size_t>(k)] = points.size();
      points.emplace_back(c(0, k), c(1, k), c(2, k));
    }
    polygons.push_back(p);
  }
  if (polygons.empty()) throw InputError(location, "mesh: no lateral (non-horizontal) triangles");
  // Vertices repeated per facet (STL, LIGGGHTS VTK) are merged; orientation made consistent.
  PMP::repair_polygon_soup(points, polygons);
  if (!PMP::orient_polygon_soup(points, polygons))
    throw InputError(location, "mesh: the lateral triangles cannot be oriented consistently (non-manifold mesh)");
  Matrix3X nodes(3, static_cast<Eigen::Index>(points.size()));
  for (std::size_t i = 0; i < points.size(); ++i)
    nodes.col(static_cast<Eigen::Index>(i)) << points[i].x(), points[i].y(), points[i].z();
  TriangleIndex lateral(3, static_cast<Eigen::Index>(polygons.size()));
  for (std::size_t t = 0; t < polygons.size(); ++t)
    for (int k = 0; k < 3; ++k)
      lateral(k, static_cast<Eigen::Index>(t)) = static_cast<std::int64_t>(polygons[t][static_cast<std::size_t>(k)]);
  ClosedSurface closed = close_lateral_surface(nodes, lateral, location + ": mesh");
  if (volume_divergence(closed.vertices, closed.triangles) < 0) {  // inward normals (as LIGGGHTS walls face the grains)
    lateral.row(1).swap(lateral.row(2));
    closed = close_lateral_surface(nodes, lateral, location + ": mesh");
  }
  MeshSample out;
  out.z_min = closed.z_end_bottom;
  out.z_max = closed.z_end_top;
  const double etol = 1e-9 * (out.z_max - out.z_min);
  if (z_bottom < out.z_min - etol)
    throw InputError(location, "mesh: the bottom platen at z = " + format_significant(z_bottom, 9) +
                                   " m is below the lower end of the mesh (z = " + format_significant(out.z_min, 9) +
                                   " m): the mesh does not enclose the sample there");
  if (z_top > out.z_max + etol)
    throw InputError(location, "mesh: the top platen at z = " + format_significant(z_top, 9) +
                                   " m is above the upper end of the mesh (z = " + format_significant(out.z_max, 9) +
                                   " m): the mesh does not enclose the sample there");
  if (!(z_top > z_bottom))
    throw InputError(location, "mesh: platen planes z = " + format_significant(z_bottom, 9) + ", " +
                                   format_significant(z_top, 9) + " m: top not above bottom");

  Mesh mesh;
  std::vector<Mesh::Vertex_index> vid;
  for (Eigen::Index i = 0; i < closed.vertices.cols(); ++i)
    vid.push_back(mesh.add_vertex(Point(closed.vertices(0, i), closed.vertices(1, i), closed.vertices(2, i))));
  for (Eigen::Index t = 0; t < closed.triangles.cols(); ++t)
    if (mesh.add_face(vid[static_cast<std::size_t>(closed.triangles(0, t))],
                      vid[static_cast<std::size_t>(closed.triangles(1, t))],
                      vid[static_cast<std::size_t>(closed.triangles(2, t))]) == Mesh::null_face())
      throw InputError(location, "mesh: triangle " + std::to_string(t) + " cannot be added (non-manifold)");
  if (!CGAL::is_closed(mesh)) throw InputError(location, "mesh: the closed tube has border edges");
  if (PMP::does_self_intersect(mesh)) throw InputError(location, "mesh: the lateral surface self-intersects");
  const bool cut_bottom = z_bottom > out.z_min + etol, cut_top = z_top < out.z_max - etol;
  if (cut_bottom || cut_top) {
    const CGAL::Bbox_3 bb = PMP::bbox(mesh);
    const double pad = 1.0 + (bb.xmax() - bb.xmin()) + (bb.ymax() - bb.ymin()) + (bb.zmax() - bb.zmin());
    const Kernel::Iso_cuboid_3 slab(Point(bb.xmin() - pad, bb.ymin() - pad, cut_bottom ? z_bottom : bb.zmin() - pad),
                                    Point(bb.xmax() + pad, bb.ymax() + pad, cut_top ? z_top : bb.zmax() + pad));
    PMP::clip(mesh, slab, CGAL::parameters::clip_volume(true));
    PMP::triangulate_faces(mesh);
    if (!CGAL::is_closed(mesh) || mesh.number_of_faces() == 0)
      throw InputError(location, "mesh: clipping by the platen planes did not leave a closed surface");
  }
  out.volume = CGAL::to_double(PMP::volume(mesh));
  if (!(out.volume > 0))
    throw InputError(location,
                     "mesh: enclosed volume " + format_significant(out.volume, 9) + " m3 between the platens");
  // Lateral area: every face that is not in a platen plane.
  const double zb = cut_bottom ? z_bottom : out.z_min, zt = cut_top ? z_top : out.z_max;
  for (Mesh::Face_index f : mesh.faces()) {
    double zmin = INFINITY, zmax = -INFINITY;
    for (Mesh::Vertex_index v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) {
      zmin = std::min(zmin, mesh.point(v).z());
      zmax = std::max(zmax, mesh.point(v).z());
    }
    const bool cap = zmax - zmin <= etol && (std::abs(zmin - zb) <= etol || std::abs(zmin - zt) <= etol);
    if (!cap) out.lateral_area += CGAL::to_double(PMP::face_area(f, mesh));
  }
  out.a_end_bottom = cut_bottom ? std::abs(section_area(nodes, lateral, z_bottom)) : closed.a_end_bottom;
  out.a_end_top = cut_top ? std::abs(section_area(nodes, lateral, z_top)) : closed.a_end_top;
  out.radius_mid = std::sqrt(std::abs(section_area(nodes, lateral, 0.5 * (zb + zt))) / std::numbers::pi);
  return out;
}

}  // namespace tx::corrections
