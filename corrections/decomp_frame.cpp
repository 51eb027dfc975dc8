#include "corrections/decomp_frame.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.hpp"
#include "corrections/love_weber.hpp"

namespace tx::corrections {
namespace {

std::string group_label(ForceGroup g) {
  return "group (" + std::to_string(static_cast<int>(g)) + ") " + std::string(group_name(g));
}

Closure make_closure(const std::optional<Eigen::Matrix3d>& left, const std::optional<Eigen::Matrix3d>& right,
                     double pressure) {
  Closure c;
  c.left = left;
  c.right = right;
  if (left && right) {
    const Eigen::Matrix3d res = *left - *right;
    c.residual = res;
    c.residual_norm = max_abs(res);
    c.residual_fraction = pressure > 0 ? c.residual_norm / pressure : NAN;
  }
  return c;
}

}  // namespace

Invariants invariants_from(double sigma_ax, double sigma_rad) {
  Invariants v;
  if (std::isnan(sigma_ax) || std::isnan(sigma_rad)) {  // e.g. sigma_rad = p of a run without p
    v.sigma_ax = sigma_ax;
    v.sigma_rad = sigma_rad;
    return v;
  }
  v.sigma_ax = sigma_ax;
  v.sigma_rad = sigma_rad;
  v.q = sigma_ax - sigma_rad;
  v.p = (sigma_ax + 2.0 * sigma_rad) / 3.0;
  v.q_over_p = v.p != 0 ? v.q / v.p : NAN;
  const double s1 = std::max(sigma_ax, sigma_rad), s3 = std::min(sigma_ax, sigma_rad);
  v.phi = s1 + s3 > 0 ? std::asin(std::clamp((s1 - s3) / (s1 + s3), -1.0, 1.0)) : NAN;
  return v;
}

Invariants invariants_from(const Eigen::Matrix3d& s) { return invariants_from(s(2, 2), 0.5 * (s(0, 0) + s(1, 1))); }

namespace {

using G = ForceGroup;

/// The raw sums of a frame (N m, tension positive); an absent group stays absent.
struct RawSums {
  std::map<ForceGroup, BoundarySum> grain_side;  // groups (1) and (2)
  std::map<ForceGroup, Eigen::Matrix3d> raw_b, raw_i;
  std::optional<Eigen::Matrix3d> Rp, Rm;  // grain and membrane resultant terms
};

RawSums raw_sums(const Frame& frame, const RunMeta& meta, const std::string& where, std::vector<std::string>& notes) {
  RawSums r;
  for (ForceGroup g : {ForceGroup::platen_grain, ForceGroup::membrane_grain}) {
    if (const ForceSet* fs = frame.group(g)) {
      for (std::int64_t b : fs->body)
        if (b < 0 || static_cast<std::size_t>(b) >= frame.grains.size())
          throw InputError(where, group_label(g) + ": body " + std::to_string(b) + " is not a grain index (" +
                                      std::to_string(frame.grains.size()) + " grains)");
      r.grain_side[g] = boundary_sum(*fs, frame.grains.position);
      r.raw_b[g] = r.grain_side[g].at_points;
    }
  }
  for (ForceGroup g : {ForceGroup::oring, ForceGroup::fluid_membrane})
    if (const ForceSet* fs = frame.group(g)) r.raw_b[g] = boundary_sum(fs->force, fs->point);
  for (ForceGroup g : {ForceGroup::grain_grain, ForceGroup::membrane_internal})
    if (const ForceSet* fs = frame.group(g)) {
      if (fs->branch.cols() != fs->force.cols())
        throw InputError(where, group_label(g) + ": branch vectors missing (" + std::to_string(fs->branch.cols()) +
                                    " for " + std::to_string(fs->force.cols()) + " forces)");
      r.raw_i[g] = internal_sum(*fs);
    }

  if (frame.grain_resultant) {
    if (static_cast<std::size_t>(frame.grain_resultant->cols()) != frame.grains.size())
      throw InputError(where, "grain_resultant: " + std::to_string(frame.grain_resultant->cols()) + " columns for " +
                                  std::to_string(frame.grains.size()) + " grains");
    if (meta.gravity && frame.grains.mass.size() != static_cast<Eigen::Index>(frame.grains.size()))
      throw InputError(where, "grains.mass: needed for the weight term of Eq. 3 (the run has gravity)");
    r.Rp = resultant_sum(*frame.grain_resultant, frame.grains.position, frame.grains.mass, meta.gravity);
  } else {
    notes.push_back(
        "grain resultants absent: Eq. 3 resultant term left out of sigma_internal; Eqs. 4-5 right side not computed");
  }
  if (frame.membrane_resultant) {
    if (!frame.membrane || frame.membrane_resultant->cols() != frame.membrane->node_position.cols())
      throw InputError(where, "membrane_resultant: " + std::to_string(frame.membrane_resultant->cols()) +
                                  " columns, expected one per membrane node");
    std::optional<Eigen::Vector3d> g = meta.gravity;
    if (g && frame.membrane->node_mass.size() != frame.membrane->node_position.cols()) {
      notes.push_back("membrane node masses absent: membrane weight left out of the membrane resultant term");
      g.reset();
    }
    r.Rm = resultant_sum(*frame.membrane_resultant, frame.membrane->node_position, frame.membrane->node_mass, g);
  } else if (frame.membrane) {
    notes.push_back("membrane resultants absent: Eq. 5 right side, Eq. 6 right side not computed");
  }
  return r;
}

/// A note per absent group naming what it leaves out.
void note_absent_groups(const Frame& frame, std::vector<std::string>& notes) {
  for (ForceGroup g : kAllGroups)
    if (!frame.has(g)) {
      switch (g) {
        case ForceGroup::platen_grain:
          notes.push_back(group_label(g) + " absent: Eqs. 4-5 left side not computed");
          break;
        case ForceGroup::membrane_grain: notes.push_back(group_label(g) + " absent: Eqs. 4-6 not computed"); break;
        case ForceGroup::grain_grain:
          notes.push_back(group_label(g) + " absent: internal stress (Eq. 3), Eqs. 4-5 right side not computed");
          break;
        case ForceGroup::oring: notes.push_back(group_label(g) + " absent: Eqs. 5-6 not computed"); break;
        case ForceGroup::fluid_membrane:
          notes.push_back(group_label(g) + " absent: Eqs. 5-6 and the applied lateral pressure tensor not computed");
          break;
        case ForceGroup::membrane_internal: notes.push_back(group_label(g) + " absent: Eqs. 5-6 not computed"); break;
      }
    }
}

/// Transfer term L_2 (see the header): contact point, the bonded sphere's centre, or the
/// contact point projected onto the plane of the facet's nodes.
Eigen::Matrix3d transfer_term(const Frame& frame, const RawSums& r, const DecompositionOptions& options,
                              const std::string& where, FrameDecomposition& d) {
  Eigen::Matrix3d L2 = Eigen::Matrix3d::Zero();
  const ForceSet* g2 = frame.group(G::membrane_grain);
  if (!g2) return L2;
  L2 = r.grain_side.at(G::membrane_grain).r_term;
  d.transfer_reference = "contact_point";
  const bool automatic = options.transfer_reference == TransferReference::automatic && frame.membrane;
  if (automatic && frame.membrane->kind == MembraneKind::bonded) {
    const Eigen::Index nn = frame.membrane->node_position.cols();
    if (!std::all_of(g2->other.begin(), g2->other.end(), [&](std::int64_t o) { return o >= 0 && o < nn; }))
      throw InputError(where, group_label(G::membrane_grain) +
                                  ": other must be the membrane sphere index for a bonded membrane (a faceted "
                                  "membrane's facet index: set the membrane kind to faceted)");
    L2.setZero();
    for (std::size_t k = 0; k < g2->size(); ++k) {
      const auto c = static_cast<Eigen::Index>(k);
      const Eigen::Vector3d l =
          frame.membrane->node_position.col(g2->other[k]) - frame.grains.position.col(g2->body[k]);
      L2.noalias() += g2->force.col(c) * l.transpose();
    }
    d.transfer_reference = "membrane_sphere_centre";
  } else if (automatic && frame.membrane->kind == MembraneKind::faceted && frame.membrane->facets.cols() > 0) {
    // The facet hands the reaction to its nodes in the plane through them (YADE's PFacet
    // contact points sit ~ a node radius off it; triaxkit's lie in it already).
    const MembraneState& m = *frame.membrane;
    const Eigen::Index nf = m.facets.cols();
    if (!std::all_of(g2->other.begin(), g2->other.end(), [&](std::int64_t o) { return o >= 0 && o < nf; }))
      throw InputError(where, group_label(G::membrane_grain) + ": other must be the facet index (0.." +
                                  std::to_string(nf - 1) + ") for a faceted membrane");
    L2.setZero();
    for (std::size_t k = 0; k < g2->size(); ++k) {
      const auto c = static_cast<Eigen::Index>(k);
      const auto t = static_cast<Eigen::Index>(g2->other[k]);
      const Eigen::Vector3d a = m.node_position.col(m.facets(0, t)), b = m.node_position.col(m.facets(1, t)),
                            cc = m.node_position.col(m.facets(2, t));
      const Eigen::Vector3d n = (b - a).cross(cc - a).normalized();
      const Eigen::Vector3d x = g2->point.col(c);
      const Eigen::Vector3d l = x - n.dot(x - a) * n - frame.grains.position.col(g2->body[k]);
      L2.noalias() += g2->force.col(c) * l.transpose();
    }
    d.transfer_reference = "facet_plane";
  }
  return L2;
}

/// Eqs. 4-6 and their static forms.
void closures(const Frame& frame, const RawSums& r, const Eigen::Matrix3d& L2, const DecompositionOptions& options,
              double V, double p, FrameDecomposition& d) {
  auto has = [&](ForceGroup g) { return frame.has(g); };
  const auto& raw_b = r.raw_b;
  const auto& raw_i = r.raw_i;
  const auto& Rp = r.Rp;
  const auto& Rm = r.Rm;
  auto X = [&](G g) -> Eigen::Matrix3d {
    return options.boundary_at_contact_points ? r.grain_side.at(g).at_points : r.grain_side.at(g).at_centres;
  };
  // Eq. 4
  {
    OptTensor left, right;
    if (has(G::platen_grain) && has(G::membrane_grain)) left = to_stress(X(G::platen_grain) + X(G::membrane_grain), V);
    if (has(G::grain_grain) && Rp) right = to_stress(raw_i.at(G::grain_grain) + *Rp, V);
    d.eq4 = make_closure(left, right, p);
    OptTensor right_static;
    if (has(G::grain_grain)) right_static = to_stress(raw_i.at(G::grain_grain), V);
    d.eq4_static = make_closure(left, right_static, p);
  }
  // Eq. 5
  const bool membrane_groups =
      has(G::oring) && has(G::fluid_membrane) && has(G::membrane_internal) && has(G::membrane_grain);
  {
    OptTensor left, right;
    if (has(G::platen_grain) && has(G::oring) && has(G::fluid_membrane))
      left = to_stress(X(G::platen_grain) + raw_b.at(G::oring) + raw_b.at(G::fluid_membrane), V);
    if (has(G::grain_grain) && has(G::membrane_internal) && has(G::membrane_grain) && Rp && Rm)
      right = to_stress(raw_i.at(G::grain_grain) + raw_i.at(G::membrane_internal) + L2 + *Rp + *Rm, V);
    d.eq5 = make_closure(left, right, p);
    OptTensor right_static;
    if (has(G::grain_grain) && has(G::membrane_internal) && has(G::membrane_grain))
      right_static = to_stress(raw_i.at(G::grain_grain) + raw_i.at(G::membrane_internal) + L2, V);
    d.eq5_static = make_closure(left, right_static, p);
  }
  // Eq. 6: left = sigma_mem = sigma^(5) - sigma^(2, centres); right = its breakdown.
  if (has(G::membrane_grain) && has(G::fluid_membrane)) {
    const Eigen::Matrix3d mem = (r.grain_side.at(G::membrane_grain).at_centres - raw_b.at(G::fluid_membrane)) / V;
    d.membrane_stress = mem;
  }
  if (has(G::oring)) d.mem_oring = Eigen::Matrix3d(raw_b.at(G::oring) / V);
  if (has(G::membrane_internal)) d.mem_internal = to_stress(raw_i.at(G::membrane_internal), V);
  if (has(G::membrane_grain)) d.mem_transfer = to_stress(L2, V);
  if (Rm) d.mem_unbalanced = to_stress(*Rm, V);
  {
    OptTensor right;
    if (membrane_groups && Rm)
      right = Eigen::Matrix3d(*d.mem_oring + *d.mem_internal + *d.mem_transfer + *d.mem_unbalanced);
    d.eq6 = make_closure(d.membrane_stress, right, p);
    OptTensor right_static;
    if (membrane_groups) right_static = Eigen::Matrix3d(*d.mem_oring + *d.mem_internal + *d.mem_transfer);
    d.eq6_static = make_closure(d.membrane_stress, right_static, p);
  }
}

/// Item 5 (applied lateral pressure vs the closed form) and item 7 (the internal stresses).
void applied_and_internal(const Frame& frame, const RawSums& r, const FrameGeometry& geometry, double V, double p,
                          FrameDecomposition& d) {
  // The identity holds on the surface the fluid acts on (volume V_p; = V unless the membrane's
  // nodes have a radius): sum f (x) x = -p V_p delta over it, its caps carry p A_end H in zz.
  if (std::isfinite(geometry.a_end) && p > 0) {
    const double Vp = std::isfinite(geometry.pressure_volume) ? geometry.pressure_volume : V;
    d.applied_zz_closed_form = p * (Vp - geometry.height * geometry.a_end) / V;
  }
  if (frame.has(G::fluid_membrane) && p > 0) {
    const Eigen::Matrix3d& s5 = d.boundary.at(G::fluid_membrane);
    d.applied_rad_over_p = 0.5 * (s5(0, 0) + s5(1, 1)) / p;
  }

  // Item 7: internal (Eq. 3) and "as measured".
  if (frame.has(G::grain_grain)) {
    Eigen::Matrix3d raw = r.raw_i.at(G::grain_grain);
    if (r.Rp) raw += *r.Rp;
    d.sigma_internal = to_stress(raw, V);
    d.internal_inv = invariants_from(*d.sigma_internal);
  }
  // Particle-centred Love-Weber stress of the grains over all their contacts (grain-grain
  // branch vectors plus the contact-point minus centre arms of the boundary contacts).
  if (frame.has(G::grain_grain)) {
    Eigen::Matrix3d raw = r.raw_i.at(G::grain_grain);
    for (const auto& [g, s] : r.grain_side) raw += s.r_term;
    d.sigma_lw = to_stress(raw, V);
  }
}

/// The invariants as measured: the axial stress from the platen forces, sigma_rad the cell pressure.
void measured_invariants(const Frame& frame, const FrameGeometry& geometry, double V, double p, FrameDecomposition& d) {
  auto& notes = d.notes;
  double f_top = NAN, f_bot = NAN;
  if (const ForceSet* g1 = frame.group(G::platen_grain)) {
    const bool by_platen =
        std::all_of(g1->other.begin(), g1->other.end(), [](std::int64_t o) { return o == 0 || o == 1; });
    if (by_platen) {
      f_top = 0;
      f_bot = 0;
      for (std::size_t k = 0; k < g1->size(); ++k) {
        // The top platen pushes grains down (-z), the bottom one up: both compressive.
        if (g1->other[k] == 1)
          f_top -= g1->force(2, static_cast<Eigen::Index>(k));
        else
          f_bot += g1->force(2, static_cast<Eigen::Index>(k));
      }
    }
  }
  if (!std::isfinite(f_top) && frame.platens) {
    f_top = frame.platens->top_force.z();
    f_bot = -frame.platens->bottom_force.z();
    notes.push_back(
        "axial stress as measured from the platen forces (grains + membrane): group (1) absent or without platen ids");
  }
  if (std::isfinite(f_top)) {
    const double area = V / geometry.height;
    // sigma_rad as measured is the cell pressure: unknown p leaves it (and q, p, phi) empty.
    d.measured_inv = invariants_from(0.5 * (f_top + f_bot) / area, p > 0 ? p : NAN);
    if (d.sigma_internal && p > 0) {
      d.delta_q = d.internal_inv.q - d.measured_inv.q;
      d.delta_p = d.internal_inv.p - d.measured_inv.p;
    }
  } else {
    notes.push_back("no platen forces: invariants as measured not computed");
  }
}

}  // namespace

FrameDecomposition decompose_frame(const Frame& frame, const RunMeta& meta, const FrameGeometry& geometry,
                                   const DecompositionOptions& options) {
  FrameDecomposition d;
  const double V = geometry.volume;
  if (!(V > 0)) throw InternalError("decompose_frame: geometry volume must be > 0");
  d.volume = V;
  d.confining_pressure = meta.confining_pressure;
  const double p = meta.confining_pressure;
  const std::string where = "frame step " + std::to_string(frame.step);

  const RawSums r = raw_sums(frame, meta, where, d.notes);
  note_absent_groups(frame, d.notes);

  // Stresses (compression positive).
  for (const auto& [g, raw] : r.raw_b) d.boundary[g] = to_stress(raw, V);
  for (const auto& [g, s] : r.grain_side) {
    d.boundary_centres[g] = to_stress(s.at_centres, V);
    d.boundary_r_term[g] = to_stress(s.r_term, V);
  }
  for (const auto& [g, raw] : r.raw_i) d.internal[g] = to_stress(raw, V);
  if (r.Rp) d.grain_resultant = to_stress(*r.Rp, V);
  if (r.Rm) d.membrane_resultant = to_stress(*r.Rm, V);

  const Eigen::Matrix3d L2 = transfer_term(frame, r, options, where, d);
  closures(frame, r, L2, options, V, p, d);
  applied_and_internal(frame, r, geometry, V, p, d);
  if (!(p > 0))
    d.notes.push_back(
        "confining pressure unknown (the source does not carry it and none was given): sigma_rad_meas, "
        "q_meas, p_meas, q_over_p_meas, phi_meas, delta_q, delta_p, app_zz_closed, app_rad_over_p and the "
        "closure fractions eqN_res_frac are left empty; give --confining-pressure");
  measured_invariants(frame, geometry, V, p, d);
  return d;
}

}  // namespace tx::corrections
