#pragma once
/// \file The bonded-sphere membrane (issue 6): a lattice of equal spheres around the sample,
/// bonded to their lattice neighbours (paper Eq. 1), the two end rings attached to the platens
/// (O-rings, group (4)), the confining pressure applied on the triangulated surface of sphere
/// centres (group (5)), Hertz contacts with grains (group (2)) and between non-bonded spheres.
/// Design and the exact pressure identity: docs/membrane-bonded.md.
#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "sim/bonded/bond_model.hpp"
#include "sim/bonded/bonded_lattice.hpp"
#include "sim/errors.hpp"
#include "sim/lateral_boundary.hpp"
#include "sim/membrane_factory.hpp"

namespace tx::sim::bonded {

/// A grain whose centre left the closed surface of sphere centres.
struct EscapeEvent {
  std::int64_t grain = -1;            ///< index in the driver's grain arrays
  Eigen::Vector3d position{0, 0, 0};  ///< m, grain centre when detected
  double theta = 0;                   ///< rad, azimuth of the place
  std::int64_t nearest_sphere = -1;   ///< membrane sphere closest to the grain
  std::int64_t step = 0;              ///< membrane steps (advance_positions calls) when detected
  double time = 0;                    ///< s, membrane time when detected
  std::string describe() const;       ///< "grain 12 escaped the bonded membrane at (x, y, z) m ..."
};

/// Thrown from compute_forces when a grain escapes and the scene asked to stop
/// (MembraneSceneParams::stop_on_escape). Not an InputError: the input was valid, the model
/// failed; a SimulationError, so the driver stops as for any instability and keeps its frames.
class GrainEscaped : public SimulationError {
 public:
  explicit GrainEscaped(EscapeEvent e) : SimulationError(e.step, e.grain, e.describe()), event_(std::move(e)) {}
  const EscapeEvent& event() const noexcept { return event_; }

 private:
  EscapeEvent event_;
};

/// Bond stretch and gap statistics of the current state.
struct LatticeStats {
  double stretch_min = 0, stretch_max = 0, stretch_mean = 0;  ///< (L - L0)/L0 over bonds
  double bond_force_max = 0;                                  ///< N, largest |bond force|
  double gap_max = 0;                                         ///< m, largest free-passage diameter over the triangles
  std::int64_t gaps_over_min_grain = 0;                       ///< triangles passing the smallest grain seen
};

class BondedMembrane final : public LateralBoundary {
 public:
  /// `contact`: the law of the grain-sphere contacts (frictionless: its friction is ignored);
  /// non-bonded spheres touch by Hertz with the membrane's E, nu (params.self_restitution).
  BondedMembrane(Lattice lattice, const MembraneSceneParams& params, const contact::ContactLaw& contact);

  std::string_view name() const override { return "bonded_membrane"; }
  void set_pressure(double pressure) override { pressure_ = pressure; }
  double critical_timestep(double min_grain_mass, double min_grain_radius) const override;
  void advance_positions(double dt, const PlatensRef& platens) override;
  void compute_forces(GrainsRef grains, const PlatensRef& platens) override;
  void advance_velocities(double dt) override;
  double platen_force_z(int platen) const override;
  void record(Frame& frame) const override;
  double elastic_energy() const override { return bonds_.elastic_energy() + contact_energy_; }
  double fluid_work() const override { return fluid_work_; }
  double dissipated_energy() const override { return dissipated_; }
  double kinetic_energy() const override;
  double mean_radius() const override;
  /// The confining pressure applied (Pa).
  double lateral_stress() const override { return pressure_; }
  void save_restart(std::map<std::string, Eigen::MatrixXd>& out) const override;
  void load_restart(const std::map<std::string, Eigen::MatrixXd>& in) override;
  /// Scalars: bond_stretch_{min,max,mean}, bond_force_max, gap_max, gap_max_over_min_grain,
  /// gaps_over_min_grain, escaped_grains, escape.<k>.{grain,x,y,z,step} (first 20 escapes),
  /// membrane_volume (centre surface), membrane_inner_volume (offset inwards by r).
  void diagnostics(std::map<std::string, double>& scalars) const override;

  // --- richer API (tests, driver messages) ---
  const Lattice& lattice() const { return lattice_; }
  const Matrix3X& position() const { return x_; }
  const Matrix3X& velocity() const { return v_; }
  /// Total force on each sphere (N) from the last compute_forces, without damping; zero on
  /// attached spheres (the O-ring force balances them).
  const Matrix3X& resultant() const { return resultant_; }
  /// Replaces positions and velocities (tests; restarts use load_restart).
  void set_state(const Matrix3X& position, const Matrix3X& velocity);
  double pressure() const { return pressure_; }
  double node_mass(Eigen::Index i) const { return mass_(i); }
  const BondModel& bonds() const { return bonds_; }
  /// Volume (m^3) inside the centre surface closed by the end-ring planes (the recorded facets).
  double enclosed_volume() const;
  /// Volume (m^3) inside the centre surface offset inwards by one sphere radius.
  double inner_volume() const;
  /// Area (m^2) of the polygon through the attached ring of platen 0 (bottom) or 1 (top).
  double end_area(int platen) const { return ring_polygon_area(lattice_, x_, platen == 0 ? 0 : lattice_.rings - 1); }
  LatticeStats lattice_stats() const;
  const std::vector<EscapeEvent>& escape_events() const { return escapes_; }
  std::size_t grain_contact_count() const { return grain_contacts_.size(); }

 private:
  struct GrainContact {
    std::int64_t grain, sphere;
    Eigen::Vector3d force;  // on the grain
    Eigen::Vector3d point;
  };
  struct SphereContact {
    std::int64_t i, j;
    Eigen::Vector3d force;  // on i by j
  };
  void snap_attached(const PlatensRef& platens);
  void rebuild_grain_list(const GrainsRef& grains);
  void rebuild_sphere_list();
  void check_escapes(const GrainsRef& grains);
  void half_kick(double dt);
  void self_contact_forces(double& viscous);
  template <class Law>
  void grain_contact_forces(const Law& law, GrainsRef& grains, double& viscous);

  Lattice lattice_;
  MembraneSceneParams params_;
  contact::ContactLaw contact_;
  contact::HertzMindlin self_;  ///< contacts between non-bonded spheres
  BondModel bonds_;
  Eigen::VectorXd mass_, inertia_;
  Matrix3X x_, v_, w_;       // positions, velocities, angular velocities
  Matrix3X x_prev_;          // before the last drift (fluid work)
  Matrix3X force_, torque_;  // total (undamped) from the last compute_forces
  Matrix3X resultant_;
  Matrix3X pressure_force_;  // group (5), per sphere
  Matrix3X oring_force_;     // group (4): platen on attached sphere
  std::vector<GrainContact> grain_contacts_;
  std::vector<SphereContact> sphere_contacts_;
  std::vector<std::vector<std::int64_t>> bonded_to_;  // adjacency for excluding bonded pairs
  double pressure_ = 0;
  double fluid_work_ = 0, dissipated_ = 0, contact_energy_ = 0;
  double pending_dt_ = 0, last_dt_ = 0;
  std::int64_t step_ = 0;
  double time_ = 0;
  double platen_fz_[2] = {0, 0};
  // Broad phase: candidate pairs within the skin, rebuilt when anything moved by skin/2.
  std::vector<std::pair<std::int64_t, std::int64_t>> grain_pairs_, sphere_pairs_;
  Matrix3X grains_at_build_, spheres_at_build_grain_, spheres_at_build_self_;
  double grain_skin_ = 0, sphere_skin_ = 0;
  bool grain_list_valid_ = false, sphere_list_valid_ = false;
  double min_grain_radius_ = 0;
  std::vector<char> escaped_;
  std::vector<EscapeEvent> escapes_;
};

}  // namespace tx::sim::bonded
