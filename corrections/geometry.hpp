#pragma once
/// \file Sample geometry per frame (issue 3, item 6; issue 15): height from the platens, volume
/// enclosed by the membrane surface and the platen faces, end area A_end, mid-height radius.
///
/// The sample volume is never guessed (issue 15). It comes, in this order, from
///   1. the user, when given (SampleGeometry: CLI --radius / --diameter, --volume, --mesh,
///      --height, or --volume-from hull), which overrides what the source has (stated);
///   2. the run or the source's own boundary geometry:
///      - "membrane_facets": the membrane's triangles (faceted: its elements; bonded: the
///        frame's documented surface triangulation) closed by two planar caps, each a fan of
///        triangles from the mean of a boundary loop (the end row of nodes attached to a platen)
///        to its edges. CGAL Surface_mesh + Polygon_mesh_processing::volume; an open,
///        non-manifold or self-intersecting surface is an InputError.
///      - "membrane_inner_surface": a faceted membrane whose nodes have a radius (YADE's
///        GridNode/PFacet membrane): the facets run through the node centres and the grains
///        touch the surface offset by the node radius, so V = V(facets) - sum_t r_t A_t
///        (r_t: mean node radius of facet t), exactly YADE's `volume_used`.
///      - "bonded_lattice": a bonded-spheres membrane without facets: the surface through the
///        sphere centres whose triangles are the 3-cycles of the bond graph (a hexagonal
///        lattice; a square lattice has none and is an InputError), oriented away from the axis,
///        closed as above. This surface runs through the sphere centres: the grains' side of the
///        membrane is about node_radius inwards (GeometryOptions::subtract_node_radius removes
///        r * A_lat).
///      - "frame_scalar": the producer's frame scalar "sample_volume" (m3): a YADE walls box
///        between the inner faces, a periodic cell, a triaxkit sample run; the run's provenance
///        "sample_volume_source" says which.
///      - "rigid_cylinder": pi R^2 H with R from the frame scalar "cylinder_radius" or
///        "wall_radius" (m; triaxkit's rigid cylinder, also the container before a membrane is
///        put on) or, for a rigid_servo_cylinder run without them, D0/2 of the run metadata.
///   3. otherwise an InputError naming the options (the CLI exits 2).
/// User geometry: "user_radius" (pi R^2 H per frame, H from the height below), "user_volume"
/// (V every frame), "mesh" (the lateral wall or membrane mesh of a LIGGGHTS/LAMMPS run closed
/// by the platen planes, corrections/mesh_volume.hpp) and "grain_convex_hull" (only when asked
/// for: a lower bound, marked as such in every output).
///
/// Height: the user's --height; the platen faces (top_z - bottom_z) when the frame has
/// platens; the frame scalar "sample_height" (a periodic cell's axial length); the mean z of
/// the two end loops of a membrane; otherwise an InputError naming --height.
///
/// FrameGeometry::volume_source / height_source say, in words, where each came from.
#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <optional>
#include <string>

#include "core/run.hpp"

namespace tx::corrections {

using TriangleIndex = Eigen::Matrix<std::int64_t, 3, Eigen::Dynamic>;

/// A lateral tube surface closed by two fan caps.
struct ClosedSurface {
  Matrix3X vertices;               ///< m; the input nodes, then the bottom and top cap centres
  TriangleIndex triangles;         ///< lateral triangles first, then the cap triangles
  Eigen::Index lateral_count = 0;  ///< number of lateral triangles
  double a_end_bottom = 0;         ///< m2, area of the bottom end-loop polygon projected on xy
  double a_end_top = 0;            ///< m2
  double z_end_bottom = 0;         ///< m, area-weighted mean z of the bottom cap
  double z_end_top = 0;            ///< m
};

/// Closes a tube of outward-oriented triangles by two caps through its two boundary loops.
/// Throws InputError(location, ...) if the boundary is not exactly two simple loops or the
/// triangles reference missing nodes.
ClosedSurface close_lateral_surface(const Matrix3X& nodes, const TriangleIndex& lateral, const std::string& location);

/// Divergence-theorem volume (1/6) sum_t a . (b x c) of a closed, outward-oriented triangle
/// mesh [m3]; no checks (the reference for volume_cgal in tests).
double volume_divergence(const Matrix3X& vertices, const TriangleIndex& triangles);

/// CGAL volume of a closed triangle mesh [m3]. Throws InputError(location, ...) when a face
/// cannot be added (non-manifold), the mesh is not closed (border edges), it self-intersects
/// (only if check_self_intersection, and only when `self_intersects` is null: else the flag is
/// set and the volume, the divergence-theorem integral, returned) or its volume is not
/// positive (inward normals).
double volume_cgal(const Matrix3X& vertices, const TriangleIndex& triangles, const std::string& location,
                   bool check_self_intersection = true, bool* self_intersects = nullptr);

/// Triangles of a bonded lattice: the 3-cycles of the bond graph, oriented so the normal
/// points away from the z axis through the mean node position. May be empty.
TriangleIndex lattice_triangles_from_bonds(const MembraneState& membrane);

/// Group (5) for a uniform pressure p [Pa] on outward triangles: per facet k the force
/// -p A_k n_k [N] at its centroid [m]; body = facet index, other = -1 (the fluid).
ForceSet fluid_pressure_forces(const Matrix3X& nodes, const TriangleIndex& facets, double pressure);

/// Area [m2] of the section of a closed-at-the-ends tube by the plane z = const (from the
/// lateral triangles crossing the plane; consistent orientation, so any section shape).
double section_area(const Matrix3X& nodes, const TriangleIndex& lateral, double z);

/// Sample geometry given by the user for a source that carries none, or to override it (SI).
struct SampleGeometry {
  std::optional<double> radius;  ///< m: V = pi R^2 H per frame
  std::optional<double> volume;  ///< m3: the same V for every frame
  std::optional<double> height;  ///< m: the same H for every frame
  /// The lateral wall or membrane mesh of the frame with this step (3 vertices per triangle,
  /// columns 3t..3t+2, m, sample axis z); empty function = no mesh given.
  std::function<Matrix3X(std::int64_t step)> mesh;
  bool convex_hull = false;  ///< --volume-from hull
  /// How the user gave each, for the stated sources: e.g. "--radius 5.5mm", "--mesh membrane.stl".
  std::string radius_label, volume_label, height_label, mesh_label;
  bool any() const { return radius || volume || height || mesh || convex_hull; }
};

struct GeometryOptions {
  /// Check the closed membrane surface for self-intersections (CGAL, O(n log n)).
  bool check_self_intersection = true;
  /// A self-intersecting surface is an InputError (a broken mesh); when false it is flagged in
  /// FrameGeometry::self_intersects instead (a membrane without self-contact folding into
  /// itself at large strain: the volume then counts the folded part with its sign).
  bool self_intersection_is_error = true;
  /// Bonded lattice: subtract node_radius * lateral area from the centre-surface volume.
  bool subtract_node_radius = false;
  /// What the user said about the sample (overrides the source's own geometry).
  SampleGeometry sample;
};

/// Geometry of one frame.
struct FrameGeometry {
  double height = 0;                   ///< H, m
  double volume = 0;                   ///< V, m3
  std::string volume_method;           ///< key, see the file comment
  std::string height_method;           ///< "user_height", "platens", "frame_scalar", "membrane_end_rows"
  std::string volume_source;           ///< in words, e.g. "pi R^2 H with R = 5.5 mm (--radius 5.5mm)"
  std::string height_source;           ///< in words, e.g. "platen faces (top_z - bottom_z)"
  double a_end = NAN;                  ///< m2, mean of the two end-loop areas (NaN without membrane surface)
  double a_end_bottom = NAN;           ///< m2
  double a_end_top = NAN;              ///< m2
  double radius_mid = NAN;             ///< m, sqrt(A_section/pi) at mid height (NaN without membrane surface)
  double lateral_area = NAN;           ///< m2, membrane surface area (NaN without membrane surface)
  double bottom_z = NAN, top_z = NAN;  ///< m, the ends used for H
  bool self_intersects = false;        ///< the membrane surface was checked and self-intersects
  /// Volume enclosed by the membrane surface the confining fluid acts on (its node surface closed
  /// by the end rows, before any node-radius offset), m3; NaN without membrane surface. The
  /// exact identity of the applied pressure holds for this surface (physics notes).
  double pressure_volume = NAN;
  /// The run's / source's own volume when the user's overrides it (NaN if it has none), m3.
  double source_volume = NAN;
  std::string source_volume_method;
  /// Volume-equivalent radius sqrt(V / (pi H)) [m] (physics notes, eps_r).
  double radius_equivalent() const;
};

/// Geometry of `frame` (see the file comment for the definitions). `location` prefixes
/// error messages (e.g. "run.h5: frame 12"). No volume or no height: InputError naming the
/// options that give them.
FrameGeometry frame_geometry(const Frame& frame, const RunMeta& meta, const GeometryOptions& options,
                             const std::string& location);

/// The one-line message of a source without sample volume (names the options that give one).
std::string missing_volume_message();

}  // namespace tx::corrections
