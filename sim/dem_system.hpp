#pragma once
/// \file The grain system of the DEM driver: structure-of-arrays grain storage, half Verlet
/// neighbour list built from cell lists, persistent Hertz-Mindlin tangential history per list
/// entry, rigid frictionless (or frictional) platens, velocity-Verlet with optional local
/// (Cundall) damping, OpenMP over grains with per-thread force buffers (race-free and
/// deterministic for a fixed thread count). Optionally periodic (orthogonal box) for the
/// benchmark scene of ../shared/reference/lammps/bench.lmp.
///
/// Step (velocity-Verlet, see sim/lateral_boundary.hpp for the interleaving with a boundary):
///   kick_drift(dt); [move platens, boundary]; compute_forces(dt); [boundary forces]; kick(dt)
#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/run.hpp"
#include "sim/contact/registry.hpp"

namespace tx::sim {

class DemSystem {
 public:
  struct Config {
    contact::ContactLaw grain_grain;   ///< the scene's law for grain pairs
    contact::ContactLaw grain_platen;  ///< the scene's law for grain-platen contacts
    double local_damping = 0;          ///< Cundall alpha in [0,1): F_k <- F_k (1 - alpha sgn(F_k v_k))
    double skin = 0;                   ///< m, Verlet skin (list cut-off r_i + r_j + skin)
    bool bottom_platen = true, top_platen = true;
    bool periodic = false;  ///< periodic orthogonal box [box_lo, box_hi] (bench only)
    Eigen::Vector3d box_lo = Eigen::Vector3d::Zero(), box_hi = Eigen::Vector3d::Zero();
  };

  /// Grain arrays (column i = grain i). SI: m, m/s, N, rad/s, N m, kg.
  Matrix3X position, velocity, force, angular_velocity, torque;
  Eigen::VectorXd radius, mass;
  /// Platens (axis z): faces at bottom_z (normal +z) and top_z (normal -z), m and m/s.
  double bottom_z = 0, top_z = 0, bottom_velocity = 0, top_velocity = 0;
  /// Force of the grains on the bottom / top platen from the last compute_forces (N).
  Eigen::Vector3d bottom_force = Eigen::Vector3d::Zero(), top_force = Eigen::Vector3d::Zero();

  /// Sets the grains (positions m, radii m, masses kg); zeroes velocities and history.
  void set_grains(const Matrix3X& pos, const Eigen::VectorXd& rad, const Eigen::VectorXd& m);
  void set_config(const Config& c);
  const Config& config() const { return cfg_; }
  std::size_t size() const { return static_cast<std::size_t>(position.cols()); }

  /// Half kick (damped force) and drift; updates the displacement since the last list build
  /// and the stability guard (largest speed, non-finite values).
  void kick_drift(double dt);
  /// Zeroes force/torque and adds grain-grain and grain-platen forces; rebuilds the
  /// neighbour list when a grain moved more than skin/2. With record = true the forces of
  /// every contact are kept for grain_grain_forces()/platen_grain_forces().
  void compute_forces(double dt, bool record = false);
  /// Second half kick (damped force).
  void kick(double dt);
  /// Platen drift: z += v dt.
  void move_platens(double dt);
  /// Periodic box only: sets the box height, remapping z affinely (LAMMPS `remap x`).
  void set_box_height(double lz);
  /// Forces the next compute_forces to rebuild the neighbour list (used at each output frame
  /// so that a resumed run follows the same arithmetic as an uninterrupted one).
  void request_rebuild() { rebuild_needed_ = true; }
  /// Rebuilds the neighbour list now (from the current positions).
  void rebuild_now() { rebuild(); }
  /// Changes the radii only (growth); masses and inertias stay. Rebuild is the caller's call.
  void set_radii(const Eigen::VectorXd& r) {
    radius = r;
    if (nb_j_.size()) update_pair_constants(start_, nb_j_);  // R* per list entry depends on the radii
  }
  /// Changes the masses (kg) keeping radii; inertias follow (solid spheres).
  void set_masses(const Eigen::VectorXd& m);
  /// Sum of the tangent normal stiffnesses S_n of the contacts on the bottom / top platen (N/m).
  double bottom_stiffness() const { return bottom_stiffness_; }
  double top_stiffness() const { return top_stiffness_; }
  /// Permutes the grains along cells (locality); returns perm with new k = old perm[k].
  std::vector<std::int64_t> spatial_sort();

  /// Guard: largest |v| (m/s) seen in the last kick_drift and its grain; -1 if none / a
  /// non-finite value was found at guard_index() (then max_speed() is NaN).
  double max_speed() const { return max_speed_; }
  std::int64_t max_speed_index() const { return max_speed_index_; }

  // Energies (J)
  double kinetic_energy() const;
  /// Stored elastic energy: sum (2/5) F_ne delta + k_t |xi|^2 / 2 over grain-grain and platen contacts.
  double elastic_energy() const;
  /// Cumulative dissipation: viscous damping, Coulomb slip, local damping, and the energy
  /// change 1/2 |xi|^2 dk_t of the tangential springs from their stiffness following the
  /// overlap (not the work of any force; booked here so that the energy budget closes).
  double dissipated_energy() const { return dissipated_; }
  void set_dissipated_energy(double d) { dissipated_ = d; }

  /// Recorded contact forces (after compute_forces(dt, true)).
  void grain_grain_forces(ForceSet& out) const;   ///< group (3): force on body from other
  void platen_grain_forces(ForceSet& out) const;  ///< group (1): other = 0 bottom, 1 top
  /// Mean magnitude of the recorded contact forces (N; 0 without contacts).
  double mean_contact_force() const;
  std::size_t contact_count() const;  ///< grain-grain pairs in contact (last step)
  std::size_t neighbour_count() const { return nb_j_.size(); }
  std::size_t rebuild_count() const { return rebuilds_; }

  /// History for --resume: pairs, springs, platen springs, torques.
  void save_restart(std::map<std::string, Eigen::MatrixXd>& out) const;
  void load_restart(const std::map<std::string, Eigen::MatrixXd>& in);

 private:
  /// Thread tid's share of the pair loop (grains [split_[tid], split_[tid + 1])); called
  /// inside compute_forces' parallel region.
  template <class Law, bool Periodic, bool Record>
  void pair_forces(const Law& law, double dt, int tid);
  /// split_: grain ranges of nt threads with about equal numbers of list entries.
  void split_list(int nt);
  /// Sums of the platen contacts over the threads (grains on the bottom / top platen).
  struct PlatenSums {
    double fb[3] = {0, 0, 0}, ft[3] = {0, 0, 0}, diss = 0, kb = 0, kt = 0;
  };
  /// Adds the per-thread buffers into force/torque and the platen contacts into ps (the
  /// force on the platens, their stiffness and the energy the contacts dissipated). Called by
  /// every thread of compute_forces' region (a worksharing loop).
  template <class Law>
  void reduce_and_platen_forces(const Law& law, double dt, bool record, int nt, PlatenSums& ps);
  struct CellList;
  CellList cell_list();  ///< bins the grains (wraps them into a periodic box first)
  /// Per grain i, the j > i (and periodic image) within the cut-off: j | image << 32, sorted.
  std::vector<std::vector<std::int64_t>> candidate_pairs(const CellList& cells) const;
  void rebuild();
  void update_pair_constants(const std::vector<std::int32_t>& start, const std::vector<std::int32_t>& nbj);
  void ensure_buffers(int threads);
  Eigen::Vector3d entry_branch(Eigen::Index i, std::int32_t k) const;  ///< x_i - x_j (m) of list entry k, image applied
  double entry_overlap(Eigen::Index i, std::int32_t k) const;          ///< overlap (m) of list entry k of grain i now
  double restored_kt(Eigen::Index i, std::int32_t k) const;            ///< k_t of entry k at the current overlap

  Config cfg_;
  Eigen::VectorXd inv_mass_, inv_inertia_;
  // half neighbour list (CSR): entries k in [start_[i], start_[i+1]) have j = nb_j_[k] > i
  std::vector<std::int32_t> start_, nb_j_;
  std::vector<std::int32_t> nb_i_;   ///< owner grain i of each entry (the pair loop's gather)
  std::vector<std::int8_t> nb_img_;  ///< periodic image code (sx+1) + 3 (sy+1) + 9 (sz+1)
  std::vector<double>
      hist_;  ///< kHistory per entry: the law's history (Cundall-Strack: xi (m), k_t of its last step (N/m))
  std::vector<contact::PairConstants>
      pair_const_;                 ///< per entry: the law's R* and damping (radii change only with a rebuild)
  std::vector<double> rec_force_;  ///< 3 per entry when recording; NaN-free
  std::vector<std::uint8_t> touching_;
  Eigen::Matrix<double, 6, Eigen::Dynamic> plat_hist_;  ///< 6 x N: bottom and top tangential springs (x, y, k_t)
  Matrix3X rec_bottom_, rec_top_;                       ///< recorded platen->grain forces (3 x N)
  std::vector<std::uint8_t> plat_touch_;                ///< bit 0 bottom, bit 1 top
  Matrix3X x_ref_;
  bool rebuild_needed_ = true;
  double max_disp2_ = 0;
  std::size_t rebuilds_ = 0;
  double dissipated_ = 0;
  double max_speed_ = 0;
  std::int64_t max_speed_index_ = -1;
  double box_len_[3] = {0, 0, 0};
  double bottom_stiffness_ = 0, top_stiffness_ = 0;
  std::vector<Matrix3X> tforce_, ttorque_;  ///< per-thread accumulators (thread >= 1)
  std::vector<double> tdiss_;
  std::vector<Eigen::Index> split_;  ///< nt + 1 grain bounds of the threads' shares of the list
};

}  // namespace tx::sim
