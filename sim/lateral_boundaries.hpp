#pragma once
/// \file The lateral boundaries of the driver, one row each: the name a scene gives in
/// `lateral.model`, the name the run records (/meta lateral_boundary, LateralBoundary::name()),
/// whether it is a membrane (consolidated in a servo cylinder first, then put on, with a
/// [membrane] table and membrane parameters in the run), and how it is built.
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "sim/contact/registry.hpp"
#include "sim/lateral_boundary.hpp"
#include "sim/membrane_factory.hpp"

namespace tx::sim {

struct Scene;

/// What a lateral boundary is built from.
struct BoundarySetup {
  const Scene& scene;
  MembraneGeometry geometry;    ///< stress-free radius (m) and the platen faces now
  contact::ContactLaw contact;  ///< grain-boundary contacts: the scene's law for materials.grain_membrane
};

struct LateralBoundaryModel {
  std::string_view scene_name;  ///< lateral.model
  std::string_view run_name;    ///< LateralBoundary::name(), /meta lateral_boundary
  bool membrane;                ///< a membrane (put on after consolidation in a servo cylinder)
  std::unique_ptr<LateralBoundary> (*make)(const BoundarySetup& setup);
};

/// Every lateral boundary, in registry order.
std::span<const LateralBoundaryModel> lateral_boundary_models();
/// "rigid_servo_cylinder|faceted|bonded" (the scene's choices for lateral.model).
const std::string& lateral_boundary_choices();
/// The row of a scene name; an unknown name is an InputError at `location` ("file:line")
/// naming the choices.
const LateralBoundaryModel& lateral_boundary_model(std::string_view scene_name, const std::string& location);

}  // namespace tx::sim
