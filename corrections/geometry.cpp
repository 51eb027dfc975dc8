// One of the two translation units of triaxkit that include CGAL (mesh_volume.cpp is the other;
// each costs ~10 s or more to compile).
#include "corrections/geometry.hpp"

#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/convex_hull_3.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/error.hpp"
#include "core/line_reader.hpp"
#include "corrections/cgal_mesh.hpp"
#include "corrections/mesh_volume.hpp"

namespace tx::corrections {
namespace {

using cgal::Kernel;
using cgal::Mesh;
using cgal::Point;
namespace PMP = CGAL::Polygon_mesh_processing;

std::uint64_t edge_key(std::int64_t a, std::int64_t b) {
  return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint64_t>(b);
}

void check_indices(const TriangleIndex& tri, Eigen::Index n, const std::string& location) {
  for (Eigen::Index t = 0; t < tri.cols(); ++t)
    for (int k = 0; k < 3; ++k)
      if (tri(k, t) < 0 || tri(k, t) >= n)
        throw InputError(location, "membrane facets: facet " + std::to_string(t) + " references node " +
                                       std::to_string(tri(k, t)) + " of " + std::to_string(n));
}

}  // namespace

double FrameGeometry::radius_equivalent() const { return std::sqrt(volume / (std::numbers::pi * height)); }

ClosedSurface close_lateral_surface(const Matrix3X& nodes, const TriangleIndex& lateral, const std::string& location) {
  const Eigen::Index n = nodes.cols();
  if (n >= (Eigen::Index{1} << 31)) throw InputError(location, "membrane: too many nodes");
  check_indices(lateral, n, location);
  std::unordered_map<std::uint64_t, int> directed;
  directed.reserve(static_cast<std::size_t>(lateral.cols()) * 3);
  for (Eigen::Index t = 0; t < lateral.cols(); ++t)
    for (int k = 0; k < 3; ++k) ++directed[edge_key(lateral(k, t), lateral((k + 1) % 3, t))];
  // A border half-edge a->b has no twin b->a; the cap must use b->a.
  std::unordered_map<std::int64_t, std::int64_t> next;
  for (const auto& [key, count] : directed) {
    const auto a = static_cast<std::int64_t>(key >> 32), b = static_cast<std::int64_t>(key & 0xffffffffu);
    if (count > 1)
      throw InputError(location, "membrane facets: edge " + std::to_string(a) + "-" + std::to_string(b) +
                                     " used twice in the same direction (inconsistent orientation or duplicate facet)");
    if (directed.count(edge_key(b, a)) == 0) {
      if (!next.emplace(a, b).second)
        throw InputError(location, "membrane facets: node " + std::to_string(a) +
                                       " starts two border edges (non-manifold boundary)");
    }
  }
  std::vector<std::vector<std::int64_t>> loops;
  std::set<std::int64_t> seen;
  for (const auto& [start, unused] : next) {
    (void)unused;
    if (seen.count(start)) continue;
    std::vector<std::int64_t> loop;
    std::int64_t v = start;
    do {
      if (!seen.insert(v).second)
        throw InputError(location,
                         "membrane facets: border edges do not form simple loops (node " + std::to_string(v) + ")");
      loop.push_back(v);
      auto it = next.find(v);
      if (it == next.end())
        throw InputError(location, "membrane facets: open border chain at node " + std::to_string(v));
      v = it->second;
    } while (v != start);
    loops.push_back(std::move(loop));
  }
  if (loops.size() != 2)
    throw InputError(location, "membrane facets: the lateral surface has " + std::to_string(loops.size()) +
                                   " border loops, expected 2 (the bottom and top end rows)");
  auto mean_z = [&](const std::vector<std::int64_t>& loop) {
    double z = 0;
    for (std::int64_t v : loop) z += nodes(2, v);
    return z / static_cast<double>(loop.size());
  };
  if (mean_z(loops[0]) > mean_z(loops[1])) std::swap(loops[0], loops[1]);

  ClosedSurface out;
  out.lateral_count = lateral.cols();
  out.vertices.resize(3, n + 2);
  out.vertices.leftCols(n) = nodes;
  const Eigen::Index cap_tris = static_cast<Eigen::Index>(loops[0].size() + loops[1].size());
  out.triangles.resize(3, lateral.cols() + cap_tris);
  out.triangles.leftCols(lateral.cols()) = lateral;
  Eigen::Index t = lateral.cols();
  for (int e = 0; e < 2; ++e) {
    const auto& loop = loops[static_cast<std::size_t>(e)];
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (std::int64_t v : loop) centre += nodes.col(v);
    centre /= static_cast<double>(loop.size());
    const Eigen::Index c = n + e;
    out.vertices.col(c) = centre;
    double area_z = 0, moment_z = 0;
    for (std::size_t k = 0; k < loop.size(); ++k) {
      const std::int64_t a = loop[k], b = loop[(k + 1) % loop.size()];
      out.triangles.col(t++) << c, b, a;  // reverse of the border half-edge a->b
      const Eigen::Vector3d s = 0.5 * (nodes.col(b) - centre).cross(nodes.col(a) - centre);
      area_z += s.z();
      moment_z += s.z() * (centre.z() + nodes(2, a) + nodes(2, b)) / 3.0;
    }
    const double area = std::abs(area_z);
    const double zbar = area_z != 0 ? moment_z / area_z : centre.z();
    if (e == 0) {
      out.a_end_bottom = area;
      out.z_end_bottom = zbar;
    } else {
      out.a_end_top = area;
      out.z_end_top = zbar;
    }
  }
  return out;
}

double volume_divergence(const Matrix3X& v, const TriangleIndex& tri) {
  double six_v = 0;
  for (Eigen::Index t = 0; t < tri.cols(); ++t) {
    const Eigen::Vector3d a = v.col(tri(0, t)), b = v.col(tri(1, t)), c = v.col(tri(2, t));
    six_v += a.dot(b.cross(c));
  }
  return six_v / 6.0;
}

double volume_cgal(const Matrix3X& v, const TriangleIndex& tri, const std::string& location,
                   bool check_self_intersection, bool* self_intersects) {
  check_indices(tri, v.cols(), location);
  Mesh mesh;
  std::vector<Mesh::Vertex_index> vid(static_cast<std::size_t>(v.cols()));
  for (Eigen::Index i = 0; i < v.cols(); ++i)
    vid[static_cast<std::size_t>(i)] = mesh.add_vertex(Point(v(0, i), v(1, i), v(2, i)));
  for (Eigen::Index t = 0; t < tri.cols(); ++t) {
    const Mesh::Face_index f =
        mesh.add_face(vid[static_cast<std::size_t>(tri(0, t))], vid[static_cast<std::size_t>(tri(1, t))],
                      vid[static_cast<std::size_t>(tri(2, t))]);
    if (f == Mesh::null_face())
      throw InputError(location, "membrane surface: facet " + std::to_string(t) +
                                     " cannot be added (non-manifold edge, inconsistent orientation or degenerate)");
  }
  if (!CGAL::is_closed(mesh)) {
    std::size_t border = 0;
    for (auto h : mesh.halfedges())
      if (mesh.is_border(h)) ++border;
    throw InputError(location, "membrane surface is not closed: " + std::to_string(border) + " border edges");
  }
  if (check_self_intersection && PMP::does_self_intersect(mesh)) {
    if (!self_intersects)
      throw InputError(location,
                       "membrane surface self-intersects (interpenetrating facets: a broken mesh, or a "
                       "fold; triaxkit analyze --no-self-intersection-check takes the volume as is)");
    *self_intersects = true;
  }
  const double vol = CGAL::to_double(PMP::volume(mesh));
  if (!(vol > 0))
    throw InputError(location, "membrane surface encloses volume " + std::to_string(vol) +
                                   " m3: facet normals must point outward (right-hand rule)");
  return vol;
}

TriangleIndex lattice_triangles_from_bonds(const MembraneState& m) {
  const Eigen::Index n = m.node_position.cols();
  std::vector<std::vector<std::int64_t>> adj(static_cast<std::size_t>(n));
  for (Eigen::Index k = 0; k < m.bonds.cols(); ++k) {
    const std::int64_t a = m.bonds(0, k), b = m.bonds(1, k);
    if (a < 0 || b < 0 || a >= n || b >= n || a == b) continue;  // validate_frame reports these
    adj[static_cast<std::size_t>(a)].push_back(b);
    adj[static_cast<std::size_t>(b)].push_back(a);
  }
  for (auto& l : adj) {
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
  }
  Eigen::Vector2d axis = Eigen::Vector2d::Zero();
  if (n > 0) axis = m.node_position.topRows<2>().rowwise().mean();
  std::vector<std::array<std::int64_t, 3>> tris;
  for (std::int64_t a = 0; a < n; ++a)
    for (std::int64_t b : adj[static_cast<std::size_t>(a)]) {
      if (b <= a) continue;
      for (std::int64_t c : adj[static_cast<std::size_t>(b)]) {
        if (c <= b) continue;
        const auto& la = adj[static_cast<std::size_t>(a)];
        if (!std::binary_search(la.begin(), la.end(), c)) continue;
        const Eigen::Vector3d pa = m.node_position.col(a), pb = m.node_position.col(b), pc = m.node_position.col(c);
        const Eigen::Vector3d normal = (pb - pa).cross(pc - pa);
        const Eigen::Vector3d centroid = (pa + pb + pc) / 3.0;
        const Eigen::Vector3d radial(centroid.x() - axis.x(), centroid.y() - axis.y(), 0.0);
        if (normal.dot(radial) >= 0)
          tris.push_back({a, b, c});
        else
          tris.push_back({a, c, b});
      }
    }
  TriangleIndex out(3, static_cast<Eigen::Index>(tris.size()));
  for (std::size_t t = 0; t < tris.size(); ++t)
    out.col(static_cast<Eigen::Index>(t)) << tris[t][0], tris[t][1], tris[t][2];
  return out;
}

ForceSet fluid_pressure_forces(const Matrix3X& nodes, const TriangleIndex& facets, double pressure) {
  ForceSet fs;
  const auto n = static_cast<std::size_t>(facets.cols());
  fs.resize(n, false);
  for (Eigen::Index t = 0; t < facets.cols(); ++t) {
    const Eigen::Vector3d a = nodes.col(facets(0, t)), b = nodes.col(facets(1, t)), c = nodes.col(facets(2, t));
    const Eigen::Vector3d area_vector = 0.5 * (b - a).cross(c - a);  // A n, outward
    fs.force.col(t) = -pressure * area_vector;
    fs.point.col(t) = (a + b + c) / 3.0;
    fs.body[static_cast<std::size_t>(t)] = t;
    fs.other[static_cast<std::size_t>(t)] = -1;
  }
  return fs;
}

double section_area(const Matrix3X& nodes, const TriangleIndex& lateral, double z) {
  // Each crossing triangle gives one segment of the section; orienting it with the interior
  // on its left (seen from +z) makes the shoelace sum valid without ordering the segments.
  double twice_area = 0;
  for (Eigen::Index t = 0; t < lateral.cols(); ++t) {
    Eigen::Vector3d p[3];
    for (int k = 0; k < 3; ++k) p[k] = nodes.col(lateral(k, t));
    Eigen::Vector3d cut[2];
    int ncut = 0;
    for (int k = 0; k < 3 && ncut < 2; ++k) {
      const Eigen::Vector3d& a = p[k];
      const Eigen::Vector3d& b = p[(k + 1) % 3];
      // half-open rule: a vertex exactly on the plane counts for one edge only
      if ((a.z() < z) != (b.z() < z)) {
        const double s = (z - a.z()) / (b.z() - a.z());
        cut[ncut++] = a + s * (b - a);
      }
    }
    if (ncut != 2) continue;
    const Eigen::Vector3d normal = (p[1] - p[0]).cross(p[2] - p[0]);
    Eigen::Vector3d d = cut[1] - cut[0];
    // interior on the left of d means e_z x d points inwards, against the outward normal
    if (normal.dot(Eigen::Vector3d::UnitZ().cross(d)) > 0) std::swap(cut[0], cut[1]);
    twice_area += cut[0].x() * cut[1].y() - cut[0].y() * cut[1].x();
  }
  return 0.5 * twice_area;
}

namespace {

std::string provenance_or(const RunMeta& meta, const std::string& key, const std::string& fallback) {
  auto it = meta.provenance.find(key);
  return it == meta.provenance.end() || it->second.empty() ? fallback : it->second;
}

}  // namespace

std::string missing_volume_message() {
  return "no sample volume: the source carries no sample geometry; give --radius R or --diameter D (V = pi R^2 H with "
         "the platen height), --volume V, --mesh FILE (the lateral wall or membrane mesh, STL or VTK, closed by the "
         "platens) or --volume-from hull (convex hull of the grain centres, a lower bound)";
}

namespace {

/// The membrane's closed surface and the volume it encloses (by what method, from what source).
struct MembraneSurface {
  std::optional<ClosedSurface> closed;
  double volume = NAN;
  std::string method, source;
};

/// The membrane's surface: its volume, end areas and lateral area (into g).
MembraneSurface membrane_surface(const Frame& frame, const GeometryOptions& options, const std::string& location,
                                 FrameGeometry& g) {
  MembraneSurface s;
  std::optional<ClosedSurface>& closed = s.closed;
  TriangleIndex lateral;
  double& membrane_volume = s.volume;
  std::string& membrane_method = s.method;
  std::string& membrane_source = s.source;
  if (!frame.membrane) return s;
  const MembraneState& m = *frame.membrane;
  if (m.facets.cols() > 0) {
    lateral = m.facets;
    membrane_method = "membrane_facets";
    membrane_source = "membrane facets through the node positions closed by the end rows";
    // Facets whose three nodes are all attached lie beyond the platen faces (a faceted
    // membrane's end layers wrap the platen sides): not part of the sample's surface.
    if (m.node_ring.size() == m.node_count()) {
      std::vector<Eigen::Index> keep;
      for (Eigen::Index t = 0; t < m.facets.cols(); ++t) {
        bool free_node = false;
        for (int a = 0; a < 3; ++a) free_node = free_node || m.node_ring[static_cast<std::size_t>(m.facets(a, t))] < 0;
        if (free_node) keep.push_back(t);
      }
      if (!keep.empty() && static_cast<Eigen::Index>(keep.size()) < m.facets.cols()) {
        lateral.resize(3, static_cast<Eigen::Index>(keep.size()));
        for (std::size_t k = 0; k < keep.size(); ++k) lateral.col(static_cast<Eigen::Index>(k)) = m.facets.col(keep[k]);
        membrane_method = "membrane_facets_free_height";
        membrane_source += " (the facets beyond the platen faces left out)";
      }
    }
  } else if (m.kind == MembraneKind::bonded && m.bonds.cols() > 0) {
    lateral = lattice_triangles_from_bonds(m);
    membrane_method = "bonded_lattice";
    membrane_source = "surface through the bonded-sphere centres (3-cycles of the bonds) closed by the end rows";
    if (lateral.cols() == 0)
      throw InputError(location,
                       "membrane bonds: the bonded lattice has no triangles (square arrangement?): "
                       "the frame must give membrane facets for the volume");
  }
  if (lateral.cols() > 0) {
    closed = close_lateral_surface(m.node_position, lateral, location + ": " + membrane_method);
    membrane_volume =
        volume_cgal(closed->vertices, closed->triangles, location + ": " + membrane_method,
                    options.check_self_intersection, options.self_intersection_is_error ? nullptr : &g.self_intersects);
    g.pressure_volume = membrane_volume;
    g.lateral_area = 0;
    double radius_area = 0;  // sum_t r_t A_t (nodes with a radius)
    const bool radii = m.node_radius.size() == static_cast<Eigen::Index>(m.node_count());
    for (Eigen::Index t = 0; t < lateral.cols(); ++t) {
      const Eigen::Vector3d a = m.node_position.col(lateral(0, t)), b = m.node_position.col(lateral(1, t)),
                            c = m.node_position.col(lateral(2, t));
      const double area = 0.5 * (b - a).cross(c - a).norm();
      g.lateral_area += area;
      if (radii)
        radius_area +=
            area * (m.node_radius(lateral(0, t)) + m.node_radius(lateral(1, t)) + m.node_radius(lateral(2, t))) / 3.0;
    }
    if (membrane_method == "bonded_lattice" && options.subtract_node_radius && m.node_radius.size() > 0) {
      membrane_volume -= m.node_radius.mean() * g.lateral_area;
      membrane_method += "_minus_node_radius";
      membrane_source += " minus node radius x lateral area";
    } else if (m.kind == MembraneKind::faceted && m.facets.cols() > 0 && radii && radius_area > 0) {
      // Facets through the centres of nodes with a radius (YADE GridNode/PFacet): the grains
      // touch the surface offset inwards by the node radius.
      membrane_volume -= radius_area;
      membrane_method = "membrane_inner_surface";
      membrane_source =
          "membrane inner surface: facets through the node centres closed by the end rows minus "
          "node radius x facet area (the grains' side of a membrane of nodes with a radius)";
    }
    g.a_end_bottom = closed->a_end_bottom;
    g.a_end_top = closed->a_end_top;
    g.a_end = 0.5 * (closed->a_end_bottom + closed->a_end_top);
  }
  return s;
}

/// The sample height (into g): the user's, else the platens', a frame scalar, the membrane's end rows or the mesh.
void sample_height(const Frame& frame, const RunMeta& meta, const SampleGeometry& user,
                   const std::optional<ClosedSurface>& closed,
                   const std::optional<std::pair<double, double>>& mesh_planes, const std::string& location,
                   FrameGeometry& g) {
  if (frame.platens) {
    g.bottom_z = frame.platens->bottom_z;
    g.top_z = frame.platens->top_z;
  } else if (mesh_planes) {
    g.bottom_z = mesh_planes->first;
    g.top_z = mesh_planes->second;
  }
  if (user.height) {
    g.height = *user.height;
    g.height_method = "user_height";
    g.height_source = "H = " + format_significant(*user.height * 1e3) + " mm (" + user.height_label + ")";
    if (!std::isfinite(g.bottom_z)) g.bottom_z = 0;
    g.top_z = g.bottom_z + g.height;
  } else if (frame.platens) {
    g.height_method = "platens";
    g.height_source =
        "platen faces (top_z - bottom_z): " + provenance_or(meta, "platen_positions", "positions of the run");
  } else if (auto it = frame.scalars.find("sample_height"); it != frame.scalars.end()) {
    g.bottom_z = 0;
    g.top_z = it->second;
    g.height_method = "frame_scalar";
    g.height_source = provenance_or(meta, "sample_height_source", "the run's frame scalar sample_height");
  } else if (closed) {
    g.bottom_z = closed->z_end_bottom;
    g.top_z = closed->z_end_top;
    g.height_method = "membrane_end_rows";
    g.height_source = "mean z of the membrane's end rows";
  } else if (mesh_planes) {
    g.height_method = "mesh_platens";
    g.height_source = "the horizontal (platen) facets of the mesh (" + user.mesh_label + ")";
  } else {
    throw InputError(location,
                     "no sample height: the frame has no platen positions, no membrane and no periodic cell; "
                     "give --height H (or the platen positions: --platens FILE)");
  }
  if (g.height_method != "user_height") g.height = g.top_z - g.bottom_z;
  if (!(g.height > 0)) throw InputError(location, "sample height " + std::to_string(g.height) + " m: must be > 0");
}

/// The run's / source's own volume (the method empty when it has none).
struct SourceVolume {
  double volume = NAN;
  std::string method, text;
};

SourceVolume source_volume_of(const Frame& frame, const RunMeta& meta, const MembraneSurface& membrane,
                              const FrameGeometry& g) {
  SourceVolume s;
  double& source_volume = s.volume;
  std::string& source_method = s.method;
  std::string& source_text = s.text;
  const std::optional<ClosedSurface>& closed = membrane.closed;
  if (closed) {
    source_volume = membrane.volume;
    source_method = membrane.method;
    source_text = membrane.source;
  } else if (auto it = frame.scalars.find("sample_volume"); it != frame.scalars.end()) {
    source_volume = it->second;
    source_method = "frame_scalar";
    source_text = provenance_or(meta, "sample_volume_source", "the run's frame scalar sample_volume");
  } else if (auto r = frame.scalars.count("cylinder_radius") ? frame.scalars.find("cylinder_radius")
                                                             : frame.scalars.find("wall_radius");
             r != frame.scalars.end() || meta.lateral_boundary == "rigid_servo_cylinder") {
    // triaxkit's rigid cylinder: the servo wall of a rigid_servo_cylinder run, or the container
    // of any run before its membrane is put on (frame scalar wall_radius).
    const bool from_frame = r != frame.scalars.end();
    const double radius = from_frame ? r->second : 0.5 * meta.initial_diameter;
    source_volume = std::numbers::pi * radius * radius * g.height;
    source_method = "rigid_cylinder";
    // No per-frame number in the text: it is a legend entry of the table (one code per text),
    // and the servo wall moves every frame. The volume column carries the value.
    source_text = from_frame ? "rigid cylinder of the run: pi R^2 H with R the frame's wall radius (frame scalar " +
                                   r->first + ")"
                             : "rigid cylinder of the run: pi R^2 H with R = " + format_significant(radius * 1e3) +
                                   " mm (the scene's diameter)";
  }
  return s;
}

/// The sample volume (into g): the user's choice, else the source's; never guessed.
void sample_volume(const Frame& frame, const SampleGeometry& user, const SourceVolume& source,
                   const std::optional<ClosedSurface>& closed, const Matrix3X& mesh_triangles, bool planes_known,
                   const std::string& location, FrameGeometry& g) {
  if (user.convex_hull) {
    if (frame.grains.size() < 4) throw InputError(location, "--volume-from hull: fewer than 4 grains");
    std::vector<Point> pts;
    pts.reserve(frame.grains.size());
    for (Eigen::Index i = 0; i < frame.grains.position.cols(); ++i)
      pts.emplace_back(frame.grains.position(0, i), frame.grains.position(1, i), frame.grains.position(2, i));
    Mesh hull;
    CGAL::convex_hull_3(pts.begin(), pts.end(), hull);
    g.volume = CGAL::is_closed(hull) && hull.number_of_faces() > 0 ? CGAL::to_double(PMP::volume(hull)) : 0.0;
    g.volume_method = "grain_convex_hull";
    g.volume_source = "CONVEX HULL of the grain centres (--volume-from hull): a lower bound of the sample volume";
  } else if (user.volume) {
    g.volume = *user.volume;
    g.volume_method = "user_volume";
    g.volume_source = "V = " + format_significant(*user.volume * 1e6) + " cm3 (" + user.volume_label + ")";
  } else if (user.radius) {
    g.volume = std::numbers::pi * *user.radius * *user.radius * g.height;
    g.volume_method = "user_radius";
    g.volume_source = "pi R^2 H with R = " + format_significant(*user.radius * 1e3) + " mm (" + user.radius_label + ")";
  } else if (user.mesh) {
    if (!planes_known)
      throw InputError(location,
                       "--mesh: no platen positions to close the mesh (the frame has no platens and the mesh "
                       "no platen facets): give --platens FILE");
    const MeshSample ms = mesh_sample(mesh_triangles, g.bottom_z, g.top_z, location + ": " + user.mesh_label);
    g.volume = ms.volume;
    g.volume_method = "mesh";
    g.volume_source = "lateral mesh (" + user.mesh_label + ") closed by the platen planes";
    if (!closed) {
      g.lateral_area = ms.lateral_area;
      g.a_end_bottom = ms.a_end_bottom;
      g.a_end_top = ms.a_end_top;
      g.a_end = 0.5 * (ms.a_end_bottom + ms.a_end_top);
      g.radius_mid = ms.radius_mid;
    }
  } else if (!source.method.empty()) {
    g.volume = source.volume;
    g.volume_method = source.method;
    g.volume_source = source.text;
  } else {
    throw InputError(location, missing_volume_message());
  }
}

}  // namespace

FrameGeometry frame_geometry(const Frame& frame, const RunMeta& meta, const GeometryOptions& options,
                             const std::string& location) {
  FrameGeometry g;
  const SampleGeometry& user = options.sample;
  if ((user.convex_hull ? 1 : 0) + (user.volume ? 1 : 0) + (user.radius ? 1 : 0) + (user.mesh ? 1 : 0) > 1)
    throw InputError(location,
                     "sample volume: give only one of --radius/--diameter, --volume, --mesh, --volume-from hull");

  // 1. The membrane's surface: its volume, end areas and mid radius.
  const MembraneSurface membrane = membrane_surface(frame, options, location, g);
  const std::optional<ClosedSurface>& closed = membrane.closed;

  // 2. Height.
  std::optional<std::pair<double, double>> mesh_planes;
  Matrix3X mesh_triangles;
  if (user.mesh) {
    mesh_triangles = user.mesh(frame.step);
    mesh_planes = mesh_platen_planes(mesh_triangles);
  }
  const bool planes_known = frame.platens || mesh_planes;  // for closing a --mesh
  sample_height(frame, meta, user, closed, mesh_planes, location, g);

  // 3. Volume: the user's, else the run's / source's own; never guessed.
  const SourceVolume source = source_volume_of(frame, meta, membrane, g);
  sample_volume(frame, user, source, closed, mesh_triangles, planes_known, location, g);
  g.source_volume = source.volume;
  g.source_volume_method = source.method;
  if (!(g.volume > 0))
    throw InputError(location,
                     "sample volume " + std::to_string(g.volume) + " m3 (" + g.volume_method + "): must be > 0");
  if (closed) {
    const double zmid = 0.5 * (closed->z_end_bottom + closed->z_end_top);
    g.radius_mid = std::sqrt(
        std::abs(section_area(
            frame.membrane->node_position,
            frame.membrane->facets.cols() > 0 ? frame.membrane->facets : lattice_triangles_from_bonds(*frame.membrane),
            zmid)) /
        std::numbers::pi);
  }
  return g;
}

}  // namespace tx::corrections
