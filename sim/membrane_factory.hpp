#pragma once
/// \file Construction of the membrane boundaries from scene parameters. The scene parser
/// (sim/scene.*) fills MembraneSceneParams from the scene's [membrane] table; the faceted
/// (sim/faceted/) and bonded (sim/bonded/) membranes implement the factories, registered in
/// sim/lateral_boundaries.cpp. Invalid parameters are tx::sim::ParameterError naming the
/// scene key (sim/errors.hpp).
#include <memory>
#include <string>

#include "sim/contact/registry.hpp"
#include "sim/lateral_boundary.hpp"

namespace tx::sim {

/// Scene parameters of a membrane ([membrane] in the scene file). SI units.
struct MembraneSceneParams {
  std::string model = "faceted";  ///< "faceted" or "bonded"
  double youngs_modulus = 1.4e6;  ///< E_m, Pa (paper: 1.4 MPa)
  double poisson_ratio = 0.3;     ///< nu_m
  double thickness = 0.3e-3;      ///< t_m, m (paper: 0.3 mm sand, 4 mm ballast)
  double density = 1100;          ///< kg/m3 (latex ~ 930-1100); nodal masses from rho * t * area
  double mass_scaling = 1;        ///< factor on membrane nodal masses (documented effect on dt)
  int layers = 12;                ///< faceted: facet layers on the free height (membrane.layers)
  int rings = 0;            ///< bonded: sphere rings incl. the two attached ones (membrane.rings; 0 = as many as fit)
  int nodes_per_layer = 0;  ///< nodes (faceted) or spheres (bonded) per ring; 0 = derive from layers
  double sphere_radius = 0.8e-3;          ///< bonded: lattice sphere radius, m
  std::string arrangement = "hexagonal";  ///< bonded: "hexagonal" or "square"
  double local_damping = 0.1;             ///< Cundall local damping on membrane nodes (0..1)
  bool stop_on_escape = false;            ///< bonded: stop the run when a grain escapes
  double self_restitution =
      1;  ///< bonded: restitution of contacts between non-bonded spheres (materials.grain_membrane.restitution)
};

/// Geometry of the membrane at creation: a cylinder of radius `radius` (m) about the z axis
/// from the bottom platen face to the top platen face.
struct MembraneGeometry {
  double radius = 0;
  double bottom_z = 0;
  double top_z = 0;
};

/// `contact`: the law of the grain-membrane contacts (the scene's, for materials.grain_membrane).
std::unique_ptr<LateralBoundary> make_faceted_membrane(const MembraneSceneParams& params,
                                                       const MembraneGeometry& geometry,
                                                       const contact::ContactLaw& contact);
std::unique_ptr<LateralBoundary> make_bonded_membrane(const MembraneSceneParams& params,
                                                      const MembraneGeometry& geometry,
                                                      const contact::ContactLaw& contact);

}  // namespace tx::sim
