// The only translation unit of sim/clump that includes CGAL (~10 s to compile).
#include "sim/clump/polyhedron_hull.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.hpp"

namespace tx::sim::clump {

namespace {
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;
}  // namespace

double ConvexPolyhedron::inner_distance(const Eigen::Vector3d& x) const {
  double d = INFINITY;
  for (std::size_t f = 0; f < normals.size(); ++f) d = std::min(d, offsets[f] - normals[f].dot(x));
  return d;
}

ConvexPolyhedron convex_hull(const std::vector<Eigen::Vector3d>& points) {
  if (points.size() < 4) throw InputError("", "convex hull: " + std::to_string(points.size()) + " points (need >= 4)");
  std::vector<Point> pts;
  pts.reserve(points.size());
  for (const Eigen::Vector3d& p : points) pts.emplace_back(p[0], p[1], p[2]);
  Mesh hull;
  CGAL::convex_hull_3(pts.begin(), pts.end(), hull);
  if (!CGAL::is_closed(hull) || hull.number_of_faces() < 4)
    throw InputError("", "convex hull: the points are coplanar");
  ConvexPolyhedron p;
  p.volume = CGAL::to_double(PMP::volume(hull));
  p.area = CGAL::to_double(PMP::area(hull));
  for (const Mesh::Vertex_index v : hull.vertices()) {
    const Point& q = hull.point(v);
    p.vertices.emplace_back(q.x(), q.y(), q.z());
  }
  for (const Mesh::Face_index f : hull.faces()) {
    Eigen::Vector3d tri[3];
    int k = 0;
    for (const Mesh::Vertex_index v : CGAL::vertices_around_face(hull.halfedge(f), hull)) {
      const Point& q = hull.point(v);
      if (k < 3) tri[k] = Eigen::Vector3d(q.x(), q.y(), q.z());
      ++k;
    }
    const Eigen::Vector3d n = (tri[1] - tri[0]).cross(tri[2] - tri[0]);  // outward: CGAL faces are counter-clockwise
    if (!(n.norm() > 0)) continue;
    p.normals.push_back(n.normalized());
    p.offsets.push_back(p.normals.back().dot(tri[0]));
  }
  if (!(p.volume > 0)) throw InputError("", "convex hull: zero volume");
  return p;
}

}  // namespace tx::sim::clump
