#include "sim/faceted/faceted_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

namespace tx::sim::faceted {

std::int64_t FacetedMesh::node(int row, int i) const {
  const int n = nodes_per_row;
  return static_cast<std::int64_t>(row) * n + ((i % n) + n) % n;
}

int derive_nodes_per_layer(double radius, double height, int layers) {
  const double dz = height / layers;
  const double spacing = dz * 2 / std::sqrt(3.0);
  return std::max(6, static_cast<int>(std::lround(2 * std::numbers::pi * radius / spacing)));
}

FacetedMesh build_cylinder_mesh(double radius, double bottom_z, double top_z, int layers, int n, bool end_layers) {
  FacetedMesh m;
  m.nodes_per_row = n;
  const int extra = end_layers ? 1 : 0;
  m.rows = layers + 1 + 2 * extra;
  m.bottom_face_row = extra;
  m.top_face_row = extra + layers;
  const double dz = (top_z - bottom_z) / layers;
  m.position.resize(3, static_cast<Eigen::Index>(m.rows) * n);
  m.node_ring.assign(static_cast<std::size_t>(m.rows) * n, -1);
  for (int j = 0; j < m.rows; ++j) {
    // Face rows get the platen z exactly (no accumulated round-off), so caps are planar at the faces.
    const double z = j == m.bottom_face_row ? bottom_z
                     : j == m.top_face_row  ? top_z
                                            : bottom_z + (j - m.bottom_face_row) * dz;
    const std::int8_t ring = j <= m.bottom_face_row ? 0 : (j >= m.top_face_row ? 1 : -1);
    for (int i = 0; i < n; ++i) {
      const double theta = 2 * std::numbers::pi * (i + 0.5 * (j % 2)) / n;
      const auto k = m.node(j, i);
      m.position.col(k) = Eigen::Vector3d(radius * std::cos(theta), radius * std::sin(theta), z);
      m.node_ring[static_cast<std::size_t>(k)] = ring;
    }
  }
  const int n_facets = 2 * n * (m.rows - 1);
  m.facets.resize(3, n_facets);
  m.facet_loaded.assign(static_cast<std::size_t>(n_facets), false);
  int f = 0;
  for (int j = 0; j + 1 < m.rows; ++j) {
    const bool loaded = j >= m.bottom_face_row && j + 1 <= m.top_face_row;
    for (int i = 0; i < n; ++i) {
      std::int64_t t[2][3];
      if (j % 2 == 0) {  // row j at angles i, row j+1 at i + 1/2
        t[0][0] = m.node(j, i), t[0][1] = m.node(j, i + 1), t[0][2] = m.node(j + 1, i);
        t[1][0] = m.node(j + 1, i), t[1][1] = m.node(j, i + 1), t[1][2] = m.node(j + 1, i + 1);
      } else {  // row j at i + 1/2, row j+1 at i
        t[0][0] = m.node(j, i), t[0][1] = m.node(j + 1, i + 1), t[0][2] = m.node(j + 1, i);
        t[1][0] = m.node(j, i), t[1][1] = m.node(j, i + 1), t[1][2] = m.node(j + 1, i + 1);
      }
      for (auto& tri : t) {
        const Eigen::Vector3d a = m.position.col(tri[0]), b = m.position.col(tri[1]), c = m.position.col(tri[2]);
        const Eigen::Vector3d normal = (b - a).cross(c - a);
        const Eigen::Vector3d centroid = (a + b + c) / 3;
        if (normal.x() * centroid.x() + normal.y() * centroid.y() < 0) std::swap(tri[1], tri[2]);
        m.facets.col(f) << tri[0], tri[1], tri[2];
        m.facet_loaded[static_cast<std::size_t>(f)] = loaded;
        ++f;
      }
    }
  }
  return m;
}

}  // namespace tx::sim::faceted
