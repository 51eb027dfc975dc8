#pragma once
/// \file The in-memory data model of a DEM triaxial run: metadata plus a sequence of frames.
/// SI units throughout; vector fields are 3 x N (column k = item k), matching the (N,3)
/// C-order datasets of the HDF5 run format (docs/run-format.md), so Eigen::Map works without a copy.
///
/// "Leave out what a source does not have": every optional part is std::optional (or an
/// absent map entry) and stays absent; it is never zero-filled.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tx {

using Matrix3X = Eigen::Matrix3Xd;
using IndexVector = std::vector<std::int64_t>;

/// The paper's force groups (Figs. 3-4, Eqs. 4-6); the numbers are the paper's.
enum class ForceGroup : int {
  platen_grain = 1,       ///< (1) platen -> grain
  membrane_grain = 2,     ///< (2) membrane -> grain
  grain_grain = 3,        ///< (3) grain <-> grain
  oring = 4,              ///< (4) platen -> membrane (attached end rows, "O-rings")
  fluid_membrane = 5,     ///< (5) confining fluid -> membrane
  membrane_internal = 6,  ///< (6) membrane internal (facet centroid <-> vertex, or bonds)
};
inline constexpr std::array<ForceGroup, 6> kAllGroups{ForceGroup::platen_grain,   ForceGroup::membrane_grain,
                                                      ForceGroup::grain_grain,    ForceGroup::oring,
                                                      ForceGroup::fluid_membrane, ForceGroup::membrane_internal};
/// snake_case name, also the HDF5 group name: "platen_grain", ...
std::string_view group_name(ForceGroup g);
/// Inverse of group_name; throws InputError for an unknown name.
ForceGroup group_from_name(std::string_view name);

/// The forces of one group in one frame (one column per force).
///
/// Semantics (per group, see docs/run-format.md for the full table):
/// - `force[:,k]` acts on body `body[k]` (a grain index for groups 1-3, a membrane node /
///   sphere index for 4 and 6, a facet or membrane-sphere index for 5).
/// - `point[:,k]` is the application point (contact point, node position, facet centroid).
/// - `other[k]` is the body exerting the force (grain j, platen 0 = bottom / 1 = top, facet),
///   -1 where there is none (fluid).
/// - `branch[:,k]` (pair groups 3 and 6 only; 0 columns otherwise) is the reference point of
///   `other` minus that of `body` (x_j - x_i, or facet centroid - vertex), so that the
///   internal Love-Weber sum is sum_k force_k (x) branch_k (tension positive).
struct ForceSet {
  Matrix3X force;   ///< N
  Matrix3X point;   ///< m
  Matrix3X branch;  ///< m; empty (0 columns) for groups without a branch vector
  IndexVector body;
  IndexVector other;
  std::size_t size() const { return static_cast<std::size_t>(force.cols()); }
  /// Resizes every field to n items (branch only when with_branch).
  void resize(std::size_t n, bool with_branch);
};

/// Grain state in a frame.
struct GrainState {
  Matrix3X position;          ///< m, grain centre
  Matrix3X velocity;          ///< m/s
  Matrix3X angular_velocity;  ///< rad/s; may be empty (0 columns) if the source lacks it
  Eigen::VectorXd radius;     ///< m
  Eigen::VectorXd mass;       ///< kg
  IndexVector id;             ///< ids as in the source (may be sparse)
  std::size_t size() const { return static_cast<std::size_t>(position.cols()); }
};

enum class MembraneKind { faceted, bonded };
std::string_view membrane_kind_name(MembraneKind k);

/// Membrane state in a frame (faceted CST mesh or bonded-sphere lattice).
struct MembraneState {
  MembraneKind kind = MembraneKind::faceted;
  Matrix3X node_position;       ///< m (faceted: vertices; bonded: sphere centres)
  Matrix3X node_velocity;       ///< m/s; may be empty
  Eigen::VectorXd node_mass;    ///< kg; may be empty
  Eigen::VectorXd node_radius;  ///< m; bonded spheres only (empty for faceted)
  /// Attachment: -1 free, 0 attached to the bottom platen, 1 to the top platen.
  std::vector<std::int8_t> node_ring;
  /// Triangles (node indices), outward normal by right-hand rule. Faceted: the elements;
  /// bonded: the documented surface triangulation through the lattice (may be empty).
  Eigen::Matrix<std::int64_t, 3, Eigen::Dynamic> facets;
  /// Bonded lattice bonds (node index pairs); empty for faceted.
  Eigen::Matrix<std::int64_t, 2, Eigen::Dynamic> bonds;
  std::size_t node_count() const { return static_cast<std::size_t>(node_position.cols()); }
};

/// The two rigid platens (axis z; bottom face at z = bottom_z, top face at z = top_z).
struct PlatenState {
  double bottom_z = 0;                                     ///< m, z of the bottom platen's face touching the sample
  double top_z = 0;                                        ///< m
  double bottom_velocity = 0;                              ///< m/s along +z
  double top_velocity = 0;                                 ///< m/s along +z
  Eigen::Vector3d bottom_force = Eigen::Vector3d::Zero();  ///< N, force of grains+membrane on the bottom platen
  Eigen::Vector3d top_force = Eigen::Vector3d::Zero();     ///< N, on the top platen
};

/// Energy budget of a frame (J), cumulative from the start of the run.
struct EnergyBudget {
  double boundary_work = 0;  ///< work done by platens and confining fluid on the system
  double elastic = 0;        ///< stored in contacts and membrane
  double kinetic = 0;        ///< translational + rotational
  double dissipated = 0;     ///< friction + damping
};

enum class Stage : int { unknown = 0, generation = 1, consolidation = 2, shear = 3 };
std::string_view stage_name(Stage s);

/// One output frame.
struct Frame {
  std::int64_t step = 0;
  double time = 0;  ///< s
  Stage stage = Stage::unknown;
  GrainState grains;
  std::optional<MembraneState> membrane;
  std::optional<PlatenState> platens;
  /// Force groups the source has; a group it does not have is absent from the map.
  std::map<ForceGroup, ForceSet> groups;
  std::optional<Matrix3X> grain_resultant;     ///< N, unbalanced force per grain
  std::optional<Matrix3X> membrane_resultant;  ///< N, unbalanced force per membrane node
  std::optional<EnergyBudget> energy;
  /// Scalars a producer reports per frame (e.g. "inertial_number", "unbalanced_ratio").
  std::map<std::string, double> scalars;
  /// Opaque restart state of the producer (e.g. tangential springs), stored under
  /// /frames/k/restart/<name> as a 2-D dataset of shape (cols, rows).
  std::map<std::string, Eigen::MatrixXd> restart;
  /// Named scalars of the restart state (e.g. the driver's "driver.stage"), stored as float64
  /// attributes of /frames/k/restart.
  std::map<std::string, double> restart_attributes;

  bool has(ForceGroup g) const { return groups.count(g) != 0; }
  const ForceSet* group(ForceGroup g) const {
    auto it = groups.find(g);
    return it == groups.end() ? nullptr : &it->second;
  }
};

/// Membrane material as given to the producer.
struct MembraneParams {
  std::string model;          ///< "faceted" or "bonded" (or a peer's name)
  double youngs_modulus = 0;  ///< E_m, Pa
  double poisson_ratio = 0;   ///< nu_m
  double thickness = 0;       ///< t_m, m
};

/// Run metadata: scene parameters and provenance.
struct RunMeta {
  static constexpr int kSchemaVersion = 1;
  std::string name;      ///< run name (figure titles)
  std::string producer;  ///< "triaxkit", "liggghts", "lammps", "yade", ...
  std::string producer_version;
  std::string scene_text;  ///< the scene file as given (may be empty)
  std::string
      lateral_boundary;  ///< "faceted_membrane", "bonded_membrane", "rigid_servo_cylinder", "walls", "periodic", "unknown"
  double initial_height = 0;      ///< H0, m
  double initial_diameter = 0;    ///< D0, m
  double confining_pressure = 0;  ///< p, Pa
  double timestep = 0;            ///< s (0 if unknown)
  std::optional<MembraneParams> membrane;
  std::optional<Eigen::Vector3d> gravity;  ///< m/s^2; absent for runs without gravity
  /// Further provenance key/values (source files, box, units mode of the source, ...).
  std::map<std::string, std::string> provenance;
};

/// Checks the internal consistency of a frame (sizes agree, indices in range, values finite)
/// and throws InputError(location, "<field>: ...") naming the first field that is wrong.
void validate_frame(const Frame& f, const std::string& location);

}  // namespace tx
