#include "sim/lateral_boundaries.hpp"

#include "core/error.hpp"
#include "sim/rigid_cylinder.hpp"
#include "sim/scene.hpp"

namespace tx::sim {

namespace {

std::unique_ptr<LateralBoundary> make_rigid(const BoundarySetup& s) {
  RigidCylinderParams p;
  p.radius = s.scene.diameter / 2;
  p.servo_gain = s.scene.wall_servo_gain;
  p.max_velocity = s.scene.wall_max_velocity;
  return std::make_unique<RigidServoCylinder>(p, s.contact);
}
std::unique_ptr<LateralBoundary> make_faceted(const BoundarySetup& s) {
  return make_faceted_membrane(s.scene.membrane, s.geometry, s.contact);
}
std::unique_ptr<LateralBoundary> make_bonded(const BoundarySetup& s) {
  return make_bonded_membrane(s.scene.membrane, s.geometry, s.contact);
}

// ---- the registry: one row per lateral boundary ----
const LateralBoundaryModel kModels[] = {
    {"rigid_servo_cylinder", "rigid_servo_cylinder", false, make_rigid},
    {"faceted", "faceted_membrane", true, make_faceted},
    {"bonded", "bonded_membrane", true, make_bonded},
};
// ----

}  // namespace

std::span<const LateralBoundaryModel> lateral_boundary_models() { return kModels; }

const std::string& lateral_boundary_choices() {
  static const std::string choices = [] {
    std::string out;
    for (const LateralBoundaryModel& m : kModels) out += (out.empty() ? "" : "|") + std::string(m.scene_name);
    return out;
  }();
  return choices;
}

const LateralBoundaryModel& lateral_boundary_model(std::string_view scene_name, const std::string& location) {
  for (const LateralBoundaryModel& m : kModels)
    if (m.scene_name == scene_name) return m;
  throw InputError(location, "lateral.model = " + std::string(scene_name) +
                                 ": unknown lateral boundary; must be one of " + lateral_boundary_choices());
}

}  // namespace tx::sim
