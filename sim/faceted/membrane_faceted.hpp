#pragma once
/// \file The faceted CST membrane (issue 5): the paper's continuum membrane of triangular
/// facets (Sect. 2.1), a tx::sim::LateralBoundary. Design and numbers: docs/membrane-faceted.md.
///
/// - Mesh: hexagonal rows (faceted_mesh.hpp); `layers` facet layers on the free height plus one
///   attached end layer per platen (both its rows follow the platen: "O-rings").
/// - Elements: total-Lagrangian CST, St Venant-Kirchhoff plane stress (exact for rigid-body
///   rotations of any size), tension-field wrinkling (cst_element.hpp).
/// - Loads: follower pressure -p A_f n_f per loaded facet on its current geometry, split 1/3 to
///   its nodes (group 5 at the centroid); Hertz sphere-triangle contacts with face/edge/vertex
///   regions, reaction split by barycentric coordinates (group 2).
/// - Integration: velocity Verlet (lateral_boundary.hpp protocol), Cundall local damping on the
///   free nodes; the attached rows are kinematic (z follows the platen, x, y fixed).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "sim/faceted/cst_element.hpp"
#include "sim/faceted/faceted_mesh.hpp"
#include "sim/faceted/sphere_triangle.hpp"
#include "sim/membrane_factory.hpp"

namespace tx::sim::faceted {

/// Numerical options not exposed in the scene (defaults are the documented ones).
struct FacetedOptions {
  bool wrinkling = true;         ///< tension-field relaxation of compressed facets
  double slack_residual = 1e-3;  ///< stress fraction kept in wrinkled/slack facets
  double skin_factor = 0.3;      ///< broad-phase skin = skin_factor * largest grain radius
  double timestep_safety = 0.5;  ///< dt = safety * 2 / omega_max (Gershgorin bound)
  bool end_layers = true;        ///< one attached facet layer beyond each platen face
};

class FacetedMembrane final : public LateralBoundary {
 public:
  /// Throws tx::InputError for invalid parameters (location "[membrane]").
  /// `contact`: the law of the grain-facet contacts (frictionless: its friction is ignored).
  FacetedMembrane(const MembraneSceneParams& params, const MembraneGeometry& geometry,
                  const contact::ContactLaw& contact, const FacetedOptions& options = {});

  std::string_view name() const override { return "faceted_membrane"; }
  /// Confining pressure p (Pa) acting from outside; a negative value is a net internal pressure
  /// (inflation tests).
  void set_pressure(double pressure) override;
  double critical_timestep(double min_grain_mass, double min_grain_radius) const override;
  void advance_positions(double dt, const PlatensRef& platens) override;
  void compute_forces(GrainsRef grains, const PlatensRef& platens) override;
  void advance_velocities(double dt) override;
  double platen_force_z(int platen) const override;
  void record(Frame& frame) const override;
  /// CST strain energy plus the Hertz energy of the grain-facet contacts.
  double elastic_energy() const override { return elastic_energy_ + contact_energy_; }
  double fluid_work() const override { return fluid_work_; }
  double dissipated_energy() const override { return dissipated_energy_; }
  double kinetic_energy() const override;
  double mean_radius() const override;
  /// The confining pressure applied (Pa).
  double lateral_stress() const override { return pressure_; }
  void save_restart(std::map<std::string, Eigen::MatrixXd>& out) const override;
  void load_restart(const std::map<std::string, Eigen::MatrixXd>& in) override;
  /// Scalars: membrane_volume, membrane_end_area, membrane_max_strain, membrane_min_strain,
  /// membrane_wrinkled_fraction, membrane_slack_fraction, membrane_inverted_facets,
  /// membrane_contacts, membrane_dt_crit.
  void diagnostics(std::map<std::string, double>& scalars) const override;

  // --- inspection (tests, analysis) ---
  const FacetedMesh& mesh() const { return mesh_; }
  const Matrix3X& node_position() const { return x_; }
  const Matrix3X& node_velocity() const { return v_; }
  const Eigen::VectorXd& node_mass() const { return mass_; }
  /// Net force on each node from the last compute_forces (attached nodes: 0, reaction included).
  const Matrix3X& node_resultant() const { return force_; }
  /// Overrides node positions/velocities (tests, restart); invalidates the contact lists.
  void set_state(const Matrix3X& position, const Matrix3X& velocity);
  /// Volume (m^3) enclosed by the loaded facets and the two planar polygons through the face rows.
  double enclosed_volume() const;
  /// Area (m^2) of the polygon through the bottom (0) or top (1) face row.
  double end_area(int platen) const;
  /// Number of loaded facets whose normal points towards the axis (inverted).
  int inverted_facets() const;

 private:
  struct Contact {
    std::int64_t grain = 0, facet = 0;
    Eigen::Vector3d force = Eigen::Vector3d::Zero();  ///< on the grain, N
    Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< contact point on the facet
  };
  /// A grain touching a facet: its closest point, region and normal (facet -> grain).
  struct FacetContact {
    std::int64_t facet;
    TriangleRegion region;
    Eigen::Vector3d point, bary, normal;
    double overlap;
  };
  void rebuild_candidates(const GrainsRef& grains);
  bool candidates_stale(const GrainsRef& grains) const;
  void contact_forces(GrainsRef& grains);
  /// The facets touched by the grain of candidates_[s] (its candidates from s on); returns
  /// the index of the next grain's first candidate.
  std::size_t touched_facets(const GrainsRef& grains, std::size_t s, std::vector<FacetContact>& local) const;
  void update_facet_normals();
  template <class Law>
  void apply_contacts(const Law& law, GrainsRef& grains, std::int64_t g, const std::vector<FacetContact>& local,
                      double& viscous);
  /// v += dt/2 F_damped / m on the free nodes; books the work of the damping part exactly.
  void half_kick(double dt);
  double row_polygon_area(int row) const;

  MembraneSceneParams params_;
  MembraneGeometry geometry_;
  contact::ContactLaw contact_;
  FacetedOptions options_;
  CstMaterial material_;
  FacetedMesh mesh_;
  std::vector<CstReference> ref_;
  std::vector<std::int64_t> attached_;  ///< node indices of the attached rows
  std::vector<std::int64_t> free_;      ///< node indices of the free nodes

  Matrix3X x_, v_, x_ref_;
  Eigen::VectorXd mass_;
  Matrix3X force_;         ///< net (undamped) force per node, attached nodes zeroed
  Matrix3X force_damped_;  ///< force used in the kicks (Cundall-damped)
  Matrix3X pressure_node_, pressure_node_old_, dx_;
  Matrix3X internal_;        ///< 3 columns per facet: internal force on its vertices
  Matrix3X oring_;           ///< one column per attached node (order of attached_): platen -> node
  Matrix3X pressure_facet_;  ///< group (5) force per facet (zero for unloaded facets)
  /// Outward unit normal of each facet and the length it was divided by (0: degenerate facet),
  /// computed once per step for touched_facets (one facet has several candidate grains).
  Matrix3X facet_normal_;
  Eigen::VectorXd facet_normal_len_;
  std::vector<Contact> contacts_;
  double pressure_ = 0;
  double max_pressure_ = 0;
  double platen_force_[2] = {0, 0};
  double elastic_energy_ = 0, contact_energy_ = 0, fluid_work_ = 0, dissipated_energy_ = 0;
  double last_dt_ = 0;
  double max_contact_stiffness_ = 0;
  Eigen::VectorXd contact_k_;         ///< N/m, per node: sum of barycentric shares of contact stiffness
  mutable double grain_density_ = 0;  ///< kg/m^3 proxy from critical_timestep (for contact damping)
  mutable double last_dt_crit_ = 0;
  double max_strain_ = 0, min_strain_ = 0;
  int wrinkled_ = 0, slack_ = 0;
  bool forces_valid_ = false;
  bool pressure_valid_ = false;  ///< pressure_node_ holds the last evaluation's forces

  // Broad phase: candidate (grain, facet) pairs within r + skin at the last build.
  std::vector<std::pair<std::int64_t, std::int64_t>> candidates_;
  Matrix3X grains_at_build_, nodes_at_build_;
  double skin_ = 0;
  bool candidates_valid_ = false;
  long rebuilds_ = 0;
};

}  // namespace tx::sim::faceted
