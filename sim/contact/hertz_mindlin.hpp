#pragma once
/// \file Hertz-Mindlin contact law with Cundall-Strack friction and restitution damping
/// (reference: ../shared/reference/dem-physics.md sections 1.1-1.4 and 2; LIGGGHTS
/// `model hertz tangential history`, LAMMPS `granular hertz/material ... mindlin NULL`):
///   F_ne = 4/3 E* a delta, a = sqrt(R* delta);  S_n = 2 E* a;  gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*)
///   F_n = max(0, F_ne - gamma_n v_n);  k_t = 8 G* a, gamma_t = gamma_n sqrt(S_t/S_n), |F_t| <= mu F_n
/// A value type: parameters, from_config, the force kernel, its history and critical time.
#include <array>
#include <cmath>
#include <sstream>
#include <string>
#include <string_view>

#include "sim/contact/cundall_strack.hpp"
#include "sim/contact/geometry.hpp"
#include "sim/contact/law_config.hpp"

namespace tx::sim {

/// 1/E* = (1-nu_i^2)/E_i + (1-nu_j^2)/E_j  (Pa). dem-physics 1.1.
inline double effective_youngs(double e_i, double nu_i, double e_j, double nu_j) {
  return 1.0 / ((1 - nu_i * nu_i) / e_i + (1 - nu_j * nu_j) / e_j);
}
/// 1/G* = 2(2-nu_i)(1+nu_i)/E_i + 2(2-nu_j)(1+nu_j)/E_j  (Pa). dem-physics 1.1.
inline double effective_shear(double e_i, double nu_i, double e_j, double nu_j) {
  return 1.0 / (2 * (2 - nu_i) * (1 + nu_i) / e_i + 2 * (2 - nu_j) * (1 + nu_j) / e_j);
}
/// Hertz elastic normal force F = 4/3 E* sqrt(R*) delta^1.5 (N); 0 for delta <= 0.
inline double hertz_normal_force(double e_star, double r_star, double overlap) {
  return overlap > 0 ? 4.0 / 3.0 * e_star * std::sqrt(r_star) * overlap * std::sqrt(overlap) : 0.0;
}
/// beta = ln(e)/sqrt(ln(e)^2 + pi^2) (<= 0); restitution e in (0, 1], e = 1 gives 0.
inline double restitution_beta(double restitution) {
  if (restitution >= 1) return 0;
  const double l = std::log(restitution);
  return l / std::sqrt(l * l + M_PI * M_PI);
}
/// Rayleigh time T_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766) (s) of a grain of radius R (m),
/// density rho, shear modulus G = E/(2(1+nu)). dem-physics section 2.
inline double rayleigh_time(double radius, double density, double youngs, double poisson) {
  const double shear = youngs / (2 * (1 + poisson));
  return M_PI * radius * std::sqrt(density / shear) / (0.1631 * poisson + 0.8766);
}
/// Angular frequency (rad/s) of a Hertz contact of the given law, effective radius and
/// effective mass loaded to the force `force` (N): omega = sqrt(S_n/m*), S_n = 2 E* a.
inline double hertz_frequency(double e_star, double r_star, double m_star, double force) {
  const double overlap = std::cbrt(std::pow(force / (4.0 / 3.0 * e_star * std::sqrt(r_star)), 2));
  return std::sqrt(2 * e_star * std::sqrt(r_star * overlap) / m_star);
}

namespace contact {

struct HertzMindlin {
  static constexpr std::string_view key = "hertz_mindlin";
  static constexpr std::string_view summary =
      "Hertz normal force, Mindlin tangential spring with Coulomb cap, restitution damping";
  /// Scene keys of its own: none (it takes youngs_modulus, poisson_ratio, friction, restitution).
  static constexpr std::array<LawKey, 0> keys{};
  static constexpr int history_size = kCundallStrackHistory;

  double e_star = 0;    ///< Pa, effective Young's modulus E*
  double g_star = 0;    ///< Pa, effective shear modulus G*
  double friction = 0;  ///< Coulomb coefficient mu (0 = frictionless, no tangential spring)
  /// -2 sqrt(5/6) beta (>= 0): gamma_n = damping * sqrt(S_n m*), S_n = 2 E* a.
  double damping = 0;
  /// gamma_t / gamma_n = sqrt(S_t/S_n) = sqrt(4 G*/E*).
  double tangential_damping_ratio = 0;
  /// 2 zeta, zeta = -beta (>= 0): the membranes' grain contacts (force_on_facet, force_on_sphere)
  /// are damped by gamma_n = 2 zeta sqrt(S_n m*), the fraction-of-critical form they had before
  /// the seam: 1/sqrt(5/6) = 1.095 times the `damping` of the other contacts for the same
  /// restitution. A known inconsistency, kept so that results stay the same (for a later issue).
  double membrane_damping = 0;
  double grain_youngs = 0, grain_poisson = 0;  ///< the grains' E (Pa), nu: Rayleigh time

  /// From the two materials (E, nu of each side; i = the grains), friction and restitution e.
  static HertzMindlin make(double e_i, double nu_i, double e_j, double nu_j, double friction, double restitution) {
    HertzMindlin p;
    p.e_star = effective_youngs(e_i, nu_i, e_j, nu_j);
    p.g_star = effective_shear(e_i, nu_i, e_j, nu_j);
    p.friction = friction;
    p.damping = -2.0 * std::sqrt(5.0 / 6.0) * restitution_beta(restitution);
    p.tangential_damping_ratio = std::sqrt(4.0 * p.g_star / p.e_star);
    p.membrane_damping = 2 * -restitution_beta(restitution);
    p.grain_youngs = e_i;
    p.grain_poisson = nu_i;
    return p;
  }
  /// From the grains' table and the other side's (grain-grain: the same table twice).
  static HertzMindlin from_config(const ContactMaterial& grain, const ContactMaterial& other) {
    return make(grain.youngs_modulus, grain.poisson_ratio, other.youngs_modulus, other.poisson_ratio, other.friction,
                other.restitution);
  }

  /// Constants of a pair of effective radius R* (m) and mass m* (kg; 0 = no viscous damping).
  PairConstants pair_constants(double r_star, double m_star) const noexcept {
    return {r_star, damping * std::sqrt(2 * e_star) * std::sqrt(m_star)};
  }

  /// The normal part of one contact as its site computes it: contact radius a = sqrt(R* delta)
  /// (m), elastic force F_ne (N), tangent stiffness S_n (N/m), damping coefficient gamma_n (N s/m).
  struct Normal {
    double a, elastic, stiffness, damping;
  };
  /// Grain pairs and the rigid cylinder: gamma_n = damping sqrt(2 E*) sqrt(m*) sqrt(a).
  Normal normal(const PairConstants& pc, double delta) const noexcept {
    const double a = std::sqrt(pc.r_star * delta);
    return {a, 4.0 / 3.0 * e_star * a * delta, 2 * e_star * a, pc.damping * std::sqrt(a)};
  }

  /// The force kernel: forces of one contact (normal, tangential), its history h updated,
  /// the energy it dissipated this step (damping, slip, spring bookkeeping) added to `dissipated`.
  ContactForce force(const ContactGeometry& g, const PairConstants& pc, double* h, double dt,
                     double& dissipated) const noexcept {
    return resolve(g, normal(pc, g.overlap), h, dt, dissipated, dissipated);
  }
  /// The same with the normal dashpot's and the tangential spring's dissipation added to two
  /// accumulators (the vectorised grain-pair loop adds them to its sum later, in list order).
  ContactForce force(const ContactGeometry& g, const PairConstants& pc, double* h, double dt, double& diss_normal,
                     double& diss_tangential) const noexcept {
    return resolve(g, normal(pc, g.overlap), h, dt, diss_normal, diss_tangential);
  }

  // The other sites (sim/contact/sites.hpp) with the operation orders each had before the
  // seam, so that results stayed bit for bit: the same formulas, rounded differently.
  /// A grain of radius R and mass m on a platen (R* = R, m* = m).
  ContactForce force_on_plane(const ContactGeometry& g, double radius, double mass, double* h, double dt,
                              double& dissipated) const noexcept {
    const double a = std::sqrt(radius * g.overlap);
    const Normal nn{a, 4.0 / 3.0 * e_star * a * g.overlap, 2 * e_star * a, damping * std::sqrt(2 * e_star * a * mass)};
    return resolve<SlipReset::divide>(g, nn, h, dt, dissipated);
  }
  /// A grain of radius R on a membrane facet of effective mass 1/inv_mass at the contact point
  /// (inv_mass = 1/m_grain + sum l_a^2 / m_a; 0: no damping). The membranes' damping.
  ContactForce force_on_facet(const ContactGeometry& g, double radius, double inv_mass, double* h, double dt,
                              double& dissipated) const noexcept {
    const double delta = g.overlap;
    const double fe = 4.0 / 3.0 * e_star * std::sqrt(radius) * delta * std::sqrt(delta);
    const double kn = 2 * e_star * std::sqrt(radius * delta);
    const double gn = membrane_damping > 0 && inv_mass > 0 ? membrane_damping * std::sqrt(kn / inv_mass) : 0.0;
    return resolve(g, {std::sqrt(radius * delta), fe, kn, gn}, h, dt, dissipated);
  }
  /// A body on a membrane sphere (grain or another sphere): effective radius R*, damping mass
  /// m (the sphere's, or m* of two spheres). The membranes' damping.
  ContactForce force_on_sphere(const ContactGeometry& g, double r_star, double mass, double* h, double dt,
                               double& dissipated) const noexcept {
    const double delta = g.overlap;
    const double fe = 4.0 / 3.0 * e_star * std::sqrt(r_star) * std::pow(delta, 1.5);
    const double sn = 2 * e_star * std::sqrt(r_star * delta);
    return resolve(g, {std::sqrt(r_star * delta), fe, sn, membrane_damping * std::sqrt(sn * mass)}, h, dt, dissipated);
  }

  /// The kernel on a site's normal part: clamped normal force, damping work, Cundall-Strack.
  template <SlipReset kReset = SlipReset::reciprocal>
  ContactForce resolve(const ContactGeometry& g, const Normal& nn, double* h, double dt,
                       double& dissipated) const noexcept {
    return resolve<kReset>(g, nn, h, dt, dissipated, dissipated);
  }
  /// The kernel with the normal and the tangential dissipation booked in two accumulators
  /// (the same one twice: the order of the one-accumulator form).
  template <SlipReset kReset = SlipReset::reciprocal>
  ContactForce resolve(const ContactGeometry& g, const Normal& nn, double* h, double dt, double& diss_normal,
                       double& diss_tangential) const noexcept {
    ContactForce out;
    const double vn = g.v[0] * g.n[0] + g.v[1] * g.n[1] + g.v[2] * g.n[2];
    const double fne = nn.elastic;
    double fn = fne - nn.damping * vn;
    if (fn < 0) fn = 0;                   // no attraction (LIGGGHTS limitForce)
    diss_normal += (fne - fn) * vn * dt;  // work of the (clamped) damping force
    out.normal = fn;
    out.elastic = fne;
    out.stiffness = nn.stiffness;
    frictional_part<kReset>(g, vn, 8 * g_star * nn.a, nn.damping * tangential_damping_ratio, friction, fn, h, dt,
                            diss_tangential, out.t);
    return out;
  }
  /// The contact opened: history released (the spring's energy booked as dissipated).
  static void release(double* h, double& dissipated) noexcept { cundall_strack_release(h, dissipated); }
  /// Whether a release would change h or dissipate (false: it keeps h and adds +0).
  static bool release_acts(const double* h) noexcept { return cundall_strack_has_spring(h); }

  /// Energy (J) stored in a contact of effective radius R* (m) at the overlap (m), with its
  /// history h (tangential spring), added to `e`.
  void add_stored_energy(double r_star, double overlap, const double* h, double& e) const noexcept {
    e += 0.4 * hertz_normal_force(e_star, r_star, overlap) * overlap;
    cundall_strack_energy(tangential_stiffness_at(r_star, overlap), h, e);
  }
  /// Normal elastic energy (J) of a contact whose elastic force is F_ne at the overlap: 2/5 F_ne delta.
  static double normal_energy(double elastic_force, double overlap) noexcept { return 0.4 * elastic_force * overlap; }
  /// Tangential spring stiffness k_t = 8 G* a (N/m) at the overlap (restarts written without it).
  double tangential_stiffness_at(double r_star, double overlap) const noexcept {
    return 8 * g_star * std::sqrt(r_star * overlap);
  }
  /// Normal tangent stiffness S_n = 2 E* sqrt(R* delta) (N/m) at the overlap (timestep bounds).
  double normal_stiffness_at_overlap(double r_star, double overlap) const noexcept {
    return overlap > 0 ? 2 * e_star * std::sqrt(r_star * overlap) : 0.0;
  }
  /// Overlap (m) at which the elastic normal force is `force` (N): (3 F / (4 E* sqrt(R*)))^(2/3).
  double overlap_at_force(double r_star, double force) const noexcept {
    return std::pow(3 * force / (4 * e_star * std::sqrt(r_star)), 2.0 / 3.0);
  }
  /// Normal tangent stiffness (N/m) of a contact carrying the elastic force `force` (N).
  double normal_stiffness_at_force(double r_star, double force) const noexcept {
    return normal_stiffness_at_overlap(r_star, overlap_at_force(r_star, force));
  }
  /// The [materials.*] key that sets the normal stiffness (advice in messages).
  static constexpr std::string_view stiffness_key = "youngs_modulus";

  /// Angular frequency (rad/s) of one contact loaded to `force` (N): sqrt(S_n/m*).
  double frequency(double r_star, double m_star, double force) const {
    return hertz_frequency(e_star, r_star, m_star, force);
  }
  /// Critical time (s) of the grain-grain contacts: the Rayleigh time of the smallest grain.
  double critical_time(const SmallestGrain& g) const {
    return rayleigh_time(g.radius, g.density, grain_youngs, grain_poisson);
  }
  /// What sets the critical time (messages).
  static std::string critical_time_note() { return "Rayleigh time of the smallest grain"; }
  /// The law's stiffness in a few words (messages): "Hertz: E* = 36.46 GPa".
  std::string describe() const {
    std::ostringstream o;
    o.precision(4);
    o << "Hertz: E* = " << e_star / 1e9 << " GPa";
    return o.str();
  }
};

}  // namespace contact
}  // namespace tx::sim
