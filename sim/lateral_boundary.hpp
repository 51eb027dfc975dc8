#pragma once
/// \file The seam between the DEM driver and its lateral boundary (rigid servo cylinder,
/// faceted CST membrane, bonded-sphere membrane). The driver owns the grains and the platens;
/// a boundary owns its own degrees of freedom (membrane nodes) and adds its forces on grains.
///
/// Time integration is velocity-Verlet, split so boundary and grains stay in step:
///   1. driver: grains kick half a step and drift;  boundary.advance_positions(dt, platens)
///   2. driver: grain forces zeroed, grain-grain and platen forces computed;
///      boundary.compute_forces(grains, platens) adds its forces on grains into grains.force
///      and computes the forces on its own nodes (contact reaction, pressure, internal)
///   3. driver: grains kick the second half;        boundary.advance_velocities(dt)
/// Local (Cundall) damping, if the boundary uses it, is the boundary's own business.
#include <Eigen/Core>
#include <map>
#include <string>
#include <string_view>

#include "core/run.hpp"

namespace tx::sim {

/// Grain arrays the boundary may read, plus the force accumulator it adds into.
struct GrainsRef {
  const Matrix3X& position;       ///< m
  const Matrix3X& velocity;       ///< m/s
  const Eigen::VectorXd& radius;  ///< m
  Matrix3X& force;                ///< N; the boundary *adds* its force on each grain
};

/// Platen state during a step (axis z).
struct PlatensRef {
  double bottom_z = 0, top_z = 0;                ///< m, faces touching the sample
  double bottom_velocity = 0, top_velocity = 0;  ///< m/s along +z
};

class LateralBoundary {
 public:
  virtual ~LateralBoundary() = default;
  /// Run name of its row in sim/lateral_boundaries.cpp: "rigid_servo_cylinder", "faceted_membrane", "bonded_membrane".
  virtual std::string_view name() const = 0;
  /// Confining pressure p (Pa) applied now (ramped by the driver during consolidation).
  virtual void set_pressure(double pressure) = 0;
  /// Largest stable timestep (s) of the boundary's own dynamics and its contacts with grains
  /// of the given smallest mass/radius; the driver takes the minimum with its own estimate.
  virtual double critical_timestep(double min_grain_mass, double min_grain_radius) const = 0;
  /// Step 1: half kick + drift of own nodes; attached rows follow the platens.
  virtual void advance_positions(double dt, const PlatensRef& platens) = 0;
  /// Step 2: forces. Adds boundary->grain forces into grains.force.
  virtual void compute_forces(GrainsRef grains, const PlatensRef& platens) = 0;
  /// Step 3: second half kick of own nodes.
  virtual void advance_velocities(double dt) = 0;
  /// Axial force (N, along +z) the boundary exerts on the bottom / top platen (O-ring
  /// reactions); zero for a boundary not attached to the platens.
  virtual double platen_force_z(int platen) const = 0;
  /// Fills frame.membrane, the groups it has (2, 4, 5, 6) and frame.membrane_resultant.
  /// A boundary without membrane (rigid cylinder) records only group (2) (wall -> grain).
  virtual void record(Frame& frame) const = 0;
  /// Energies (J): elastic energy stored in the boundary now, cumulative work of the fluid
  /// on it, cumulative dissipation inside it, kinetic energy of its nodes.
  virtual double elastic_energy() const = 0;
  virtual double fluid_work() const = 0;
  virtual double dissipated_energy() const { return 0; }
  virtual double kinetic_energy() const = 0;
  /// Mean radius (m) of the lateral boundary now (for strains and the grain-escape check).
  virtual double mean_radius() const = 0;
  /// Confining stress (Pa) the boundary applies to the sample now: a rigid wall's radial
  /// contact force over its area; a membrane's fluid pressure (its own tension is a
  /// correction the analysis quantifies, not part of this).
  virtual double lateral_stress() const = 0;
  /// Restart state for --resume (stored in the frame's restart map) and its inverse.
  virtual void save_restart(std::map<std::string, Eigen::MatrixXd>& out) const = 0;
  virtual void load_restart(const std::map<std::string, Eigen::MatrixXd>& in) = 0;
  /// Boundary-specific diagnostics for the frame's scalars (e.g. "bond_stretch_max").
  virtual void diagnostics(std::map<std::string, double>& /*scalars*/) const {}
};

}  // namespace tx::sim
