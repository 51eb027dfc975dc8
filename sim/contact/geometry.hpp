#pragma once
/// \file What a contact law's force kernel sees of one contact, and what it returns. The
/// caller (grain pairs, platens, the rigid cylinder, the membranes) computes the geometry;
/// the law turns it into forces. Conventions (reference/dem-physics.md): the unit normal n
/// points from the other body to this one, the overlap delta > 0, v is the velocity of this
/// body relative to the other at the contact point, v = v_i - v_j - (l_i w_i + l_j w_j) x n.
namespace tx::sim::contact {

struct ContactGeometry {
  double n[3];     ///< unit normal, other -> this
  double overlap;  ///< m, > 0
  double v[3];     ///< m/s, relative velocity at the contact point
};

/// Per-pair constants a law precomputes once per neighbour-list entry (radii and masses
/// change only with a rebuild): the effective radius and the law's damping coefficient.
struct PairConstants {
  double r_star = 0;   ///< m, R* = R_i R_j / (R_i + R_j) (wall: R_i; concave wall: R_i R / (R - R_i))
  double damping = 0;  ///< the law's normal damping coefficient of this pair (law units; 0 = none)
};

/// The force on this body (the other body takes minus it).
struct ContactForce {
  double normal = 0;        ///< N, F_n >= 0 along n (elastic and viscous, no attraction)
  double elastic = 0;       ///< N, elastic part F_ne of the normal force
  double stiffness = 0;     ///< N/m, normal tangent stiffness dF_ne/ddelta (servo, timestep bounds)
  double t[3] = {0, 0, 0};  ///< N, tangential force
};

/// The smallest grain of a scene (critical timestep).
struct SmallestGrain {
  double radius = 0;   ///< m
  double mass = 0;     ///< kg
  double density = 0;  ///< kg/m3 (scaled)
};

}  // namespace tx::sim::contact
