#pragma once
/// \file The LAMMPS input script of an export (internal to tx::exporters). Stages: generation
/// (growth at fixed container, then relaxation; only for the generation protocol),
/// consolidation (pressure ramp, servo top platen and lateral wall, LAMMPS' own end test with
/// the scene's tolerances), for bonded scenes the membrane put on and a second consolidation,
/// then strain-controlled shear. Every frame is a step on which all dumps write.
#include <cstdint>
#include <string>
#include <vector>

#include "exporters/lammps_state.hpp"
#include "sim/scene.hpp"

namespace tx::exporters {

/// Ids, types and file names the deck and the metadata share.
struct DeckLayout {
  std::int64_t grains = 0;          ///< grain ids 1..grains (type 1)
  std::int64_t servo_cylinder = 0;  ///< id of the atom whose x is the rigid wall radius (type 2)
  std::int64_t servo_bottom = 0;    ///< id of the atom whose z is the bottom platen face
  std::int64_t servo_top = 0;       ///< id of the atom whose z is the top platen face
  std::int64_t membrane_first = 0;  ///< first membrane sphere id after `read_data add append` (type 3); 0 = none
  std::int64_t membrane_count = 0;
  double box[6] = {0, 0, 0, 0, 0, 0};
  double rim_width = 0;                ///< m, grains this close to a wall are summed for its servo
  double curvature_factor = 1;         ///< on the cylinder wall's k_n (lammps_contact.hpp)
  std::vector<double> bond_type_rest;  ///< L0 (m) per bond type (1-based in LAMMPS)
  std::vector<double> bond_type_h,
      bond_type_v;                 ///< horizontal / vertical extent (m) of each type's bonds (scaled at put-on)
  double membrane_ref_radius = 0;  ///< m, sample radius the data file's lattice was built for
  double membrane_ref_bottom = 0, membrane_ref_top = 0;  ///< m, its platen planes
};

/// The deck text. `notes` receives what is approximated.
std::string lammps_deck(const sim::Scene& scene, const ExportState& state, const DeckLayout& layout,
                        std::vector<std::string>& notes);

}  // namespace tx::exporters
