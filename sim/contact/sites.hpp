#pragma once
/// \file The contact sites beside grain pairs (platens, membrane facets, membrane spheres), for
/// any law. A law may write a site's arithmetic its own way: Hertz-Mindlin keeps the operation
/// orders (and, on the membranes, the damping form) each site had before the contact-law seam,
/// so that results stayed bit for bit. A law without them (a new law needs only `force`) gets
/// its pair kernel with the site's R* and m*.
#include "sim/contact/geometry.hpp"

namespace tx::sim::contact {

/// A grain of radius R (m) and mass m (kg) on a platen: R* = R, m* = m.
template <class Law>
ContactForce plane_force(const Law& law, const ContactGeometry& g, double radius, double mass, double* h, double dt,
                         double& dissipated) noexcept {
  if constexpr (requires { law.force_on_plane(g, radius, mass, h, dt, dissipated); })
    return law.force_on_plane(g, radius, mass, h, dt, dissipated);
  else
    return law.force(g, law.pair_constants(radius, mass), h, dt, dissipated);
}

/// A grain of radius R (m) on a membrane facet: R* = R, m* = 1/inv_mass (1/kg; 0 = no damping).
template <class Law>
ContactForce facet_force(const Law& law, const ContactGeometry& g, double radius, double inv_mass, double* h, double dt,
                         double& dissipated) noexcept {
  if constexpr (requires { law.force_on_facet(g, radius, inv_mass, h, dt, dissipated); })
    return law.force_on_facet(g, radius, inv_mass, h, dt, dissipated);
  else
    return law.force(g, law.pair_constants(radius, inv_mass > 0 ? 1 / inv_mass : 0.0), h, dt, dissipated);
}

/// A body on a membrane sphere: effective radius R* (m), damping mass m (kg).
template <class Law>
ContactForce sphere_force(const Law& law, const ContactGeometry& g, double r_star, double mass, double* h, double dt,
                          double& dissipated) noexcept {
  if constexpr (requires { law.force_on_sphere(g, r_star, mass, h, dt, dissipated); })
    return law.force_on_sphere(g, r_star, mass, h, dt, dissipated);
  else
    return law.force(g, law.pair_constants(r_star, mass), h, dt, dissipated);
}

}  // namespace tx::sim::contact
