#pragma once
/// \file Hexagonal triangulation of the lateral surface of a cylinder (axis z) for the faceted
/// membrane: rows of nodes on circles, odd rows offset by half a spacing, two triangles per
/// node and layer, plus one attached end layer beyond each platen face ("O-rings").
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/run.hpp"

namespace tx::sim::faceted {

struct FacetedMesh {
  Matrix3X position;                                      ///< m, node positions (reference)
  Eigen::Matrix<std::int64_t, 3, Eigen::Dynamic> facets;  ///< node indices, outward normal by right-hand rule
  std::vector<std::int8_t> node_ring;                     ///< -1 free, 0 bottom platen, 1 top platen
  std::vector<bool> facet_loaded;  ///< true for facets on the free height (carry the confining pressure)
  int nodes_per_row = 0;
  int rows = 0;             ///< layers + 3 with end layers (row 0 and rows+1 beyond the platen faces)
  int bottom_face_row = 0;  ///< row lying in the bottom platen face
  int top_face_row = 0;     ///< row lying in the top platen face
  /// Node index of (row, i); i taken modulo nodes_per_row.
  std::int64_t node(int row, int i) const;
};

/// Near-equilateral default: nodes per row such that the facet height H/layers matches
/// sqrt(3)/2 of the circumferential spacing, at least 6.
int derive_nodes_per_layer(double radius, double height, int layers);

/// Builds the mesh. `layers` facet layers span [bottom_z, top_z]; with `end_layers` one extra
/// layer of the same height lies beyond each face and both its rows are attached to that
/// platen; without, only the face rows are attached. Facets: 2 * nodes_per_layer per layer.
FacetedMesh build_cylinder_mesh(double radius, double bottom_z, double top_z, int layers, int nodes_per_layer,
                                bool end_layers = true);

}  // namespace tx::sim::faceted
