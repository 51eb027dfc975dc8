#pragma once
/// \file Love-Weber stress decomposition of one frame (seed paper Eqs. 2-6; issue 3).
///
/// Every tensor is a compression-positive stress [Pa] = -(raw sum)/V with V the frame's
/// sample volume (FrameGeometry). A tensor whose force group (or resultant) the frame does
/// not have is std::nullopt, never zero; `notes` says what was left out and why.
///
/// Sums (raw, N m, tension positive; see love_weber.hpp). For a grain group g in {1, 2},
/// forces act on grains at contact points x, grain centres x^G:
///   X_g = sum f (x) x^G,  r_g = sum f (x) (x - x^G),  B_g = X_g + r_g  (Eq. 2).
/// For groups 4 and 5 (acting on membrane nodes / facets / spheres at their reference
/// points) B_g = sum f (x) x. Pair groups: I_3, I_6 = sum f (x) l (Eq. 3, each pair once).
/// Resultants: R_p = sum (F_p - m g) (x) x_p, R_m likewise (gravity only if the run has it).
/// The transfer term of group 2 is L_2 = sum f (x) l^(2), l^(2) = (membrane-side reference of
/// the contact) - (grain centre): the point where the membrane receives the reaction. For a
/// faceted membrane that is the contact point on the facet (L_2 = r_2, physics notes); for a
/// bonded-spheres membrane the reaction acts at the membrane sphere's centre, so by default
/// (TransferReference::automatic) l^(2) = x_sphere(other) - x^G. Eqs. 5-6 close exactly only
/// with the reference the producer really used: for a faceted membrane the automatic reference
/// is the contact point projected onto the plane through the facet's three nodes (where the
/// facet hands the reaction to its nodes). Checked on YADE's PFacet membrane: its contact points
/// lie about a node radius off that plane, and taken as they are they leave 11 % of p in the
/// Eq. 6 residual; projected, 1e-4 p.
///
/// With these definitions the paper's equations are exact identities of a frame whose
/// resultants are the true sums of the forces (paper's x^(1), x^(2) read as grain centres):
///   Eq. 4:  X_1 + X_2             = I_3 + R_p
///   Eq. 5:  X_1 + B_4 + B_5       = I_3 + I_6 + L_2 + R_p + R_m
///   Eq. 6:  X_2 - B_5             = B_4 - I_6 - L_2 - R_m
/// (Eq. 6 = Eq. 4 - Eq. 5). Each side is computed independently and residual = left - right
/// (in Pa, compression positive) is the closure error of the frame. The r-terms r_1, r_2 of
/// Eq. 2 are reported separately (boundary_r_term); with DecompositionOptions::
/// boundary_at_contact_points the left sides of Eqs. 4-5 use B_1, B_2 instead (the paper's
/// literal form), and the residuals then contain those r-terms.
///
/// Membrane stress (Eq. 6, compression positive): applied lateral (5) minus transmitted (2):
///   sigma_mem = sigma^(5) - sigma^(2,centres) = oring + internal + transfer + unbalanced
/// with oring = B_4/V, internal = -I_6/V, transfer = -L_2/V, unbalanced = -R_m/V
/// (= (X_2 - B_5)/V: Eq. 6 divided by +V, so eq6.residual = eq5.residual - eq4.residual).
/// A membrane in hoop tension (I_6 > 0 radially) makes sigma_mem_rad < 0: the grains then
/// feel more than p.
#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/run.hpp"
#include "corrections/geometry.hpp"

namespace tx::corrections {

using OptTensor = std::optional<Eigen::Matrix3d>;

/// Cylindrical components and invariants (physics notes): sigma_ax = zz,
/// sigma_rad = (xx + yy)/2, q = ax - rad, p = (ax + 2 rad)/3,
/// phi = asin((s1 - s3)/(s1 + s3)) with s1, s3 the larger / smaller of ax and rad.
struct Invariants {
  double sigma_ax = NAN;   ///< Pa
  double sigma_rad = NAN;  ///< Pa
  double q = NAN;          ///< Pa
  double p = NAN;          ///< Pa
  double q_over_p = NAN;   ///< 1
  double phi = NAN;        ///< rad, mobilised friction angle
};
Invariants invariants_from(double sigma_ax, double sigma_rad);
Invariants invariants_from(const Eigen::Matrix3d& sigma);

/// Left, right and residual of one identity (compression positive, Pa).
struct Closure {
  OptTensor left, right, residual;
  double residual_norm = NAN;      ///< Pa, max |component| of residual
  double residual_fraction = NAN;  ///< residual_norm / confining pressure p (NaN if p is unknown, p = 0)
};

enum class TransferReference {
  automatic,      ///< bonded: sphere centre of `other`; faceted: contact point projected onto the plane
                  ///< of facet `other`; no membrane: the contact point
  contact_point,  ///< always the contact point (group 2 `point`)
};

struct DecompositionOptions {
  TransferReference transfer_reference = TransferReference::automatic;
  /// Left sides of Eqs. 4-5 at contact points (paper's literal form) instead of grain centres.
  bool boundary_at_contact_points = false;
};

struct FrameDecomposition {
  double volume = NAN;            ///< V used for every tensor, m3
  double confining_pressure = 0;  ///< p of the run, Pa
  /// Eq. 2 of groups 1, 2, 4, 5 at application points: sigma^(g) = -B_g / V.
  std::map<ForceGroup, Eigen::Matrix3d> boundary;
  /// Groups 1, 2: -X_g / V (grain centres) and -r_g / V (Eq. 2 second term).
  std::map<ForceGroup, Eigen::Matrix3d> boundary_centres, boundary_r_term;
  /// Eq. 3 first term of groups 3, 6: -I_g / V.
  std::map<ForceGroup, Eigen::Matrix3d> internal;
  OptTensor grain_resultant;     ///< -R_p / V
  OptTensor membrane_resultant;  ///< -R_m / V
  Closure eq4, eq5, eq6;
  /// The same identities as static equilibrium: the resultant (unbalanced-force) terms taken
  /// as zero. With measured resultants eq4..eq6 close to round-off by construction (they check
  /// the bookkeeping); these residuals say how far the frame is from static equilibrium, the
  /// closure residual to quote for a quasi-static run (physics notes).
  Closure eq4_static, eq5_static, eq6_static;
  /// Eq. 6 membrane stress and its breakdown (see the file comment).
  OptTensor membrane_stress, mem_oring, mem_internal, mem_transfer, mem_unbalanced;
  /// Item 5: applied lateral pressure tensor (= boundary[5]); closed form of its zz component
  /// p (V_p - H A_end) / V (= p (1 - H A_end / V) when the fluid acts on the sample's own surface;
  /// V_p = FrameGeometry::pressure_volume) and its radial component over p (= V_p / V exactly).
  double applied_zz_closed_form = NAN;  ///< Pa
  double applied_rad_over_p = NAN;      ///< 1
  /// Eq. 3 stress of the grains: -(I_3 + R_p)/V (I_3 alone if the resultants are absent).
  OptTensor sigma_internal;
  /// Particle-centred Love-Weber stress over all contacts of the grains: -(I_3 + r_1 + r_2)/V
  /// (the r-terms of the boundary groups present); what YADE's bodyStressTensors sum to.
  OptTensor sigma_lw;
  Invariants internal_inv;  ///< from sigma_internal
  /// "As measured in experiments": sigma_ax = (F_top + F_bot)/(2A), A = V/H, from the platen
  /// contact forces on grains (group 1, by platen) or, without group 1, the platen forces;
  /// sigma_rad = p (NaN with q, p, phi when the run's p is unknown: RunMeta::confining_pressure 0).
  Invariants measured_inv;
  double delta_q = NAN;  ///< q_int - q_meas, Pa
  double delta_p = NAN;  ///< p_int - p_meas, Pa
  /// Membrane-side reference used for l^(2): "contact_point", "facet_plane" or "membrane_sphere_centre".
  std::string transfer_reference;
  std::vector<std::string> notes;  ///< what was absent and why (one line each)
};

/// Decomposition of `frame` with its geometry (from frame_geometry).
FrameDecomposition decompose_frame(const Frame& frame, const RunMeta& meta, const FrameGeometry& geometry,
                                   const DecompositionOptions& options = {});

}  // namespace tx::corrections
