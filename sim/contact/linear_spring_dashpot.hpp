#pragma once
/// \file Linear spring-dashpot contact law with Cundall-Strack friction (LAMMPS `pair granular
/// hooke ... tangential linear_history`, PFC's linear model; reference/dem-physics.md
/// sections 1.3 and 2):
///   F_ne = k_n delta;  gamma_n = -2 beta sqrt(k_n m*) (restitution e of a linear oscillator)
///   F_n = max(0, F_ne - gamma_n v_n);  k_t = ratio k_n, gamma_t = gamma_n sqrt(k_t/k_n), |F_t| <= mu F_n
/// Scene keys of its own, in every [materials.*] table: normal_stiffness (N/m, required with
/// this law), tangential_stiffness_ratio (k_t/k_n, default 2/7 as LAMMPS `hooke`).
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <string_view>

#include "sim/contact/cundall_strack.hpp"
#include "sim/contact/geometry.hpp"
#include "sim/contact/hertz_mindlin.hpp"
#include "sim/contact/law_config.hpp"
#include "sim/errors.hpp"

namespace tx::sim::contact {

struct LinearSpringDashpot {
  static constexpr std::string_view key = "linear_spring_dashpot";
  static constexpr std::string_view summary = "linear normal spring and dashpot, tangential spring with Coulomb cap";
  static constexpr std::array<LawKey, 2> keys{{
      {"normal_stiffness", Dim::stiffness, 0, std::numeric_limits<double>::infinity(), false, false, "0",
       "linear_spring_dashpot: normal contact stiffness k_n (required with this law; 0 = not given)"},
      {"tangential_stiffness_ratio", Dim::dimensionless, 0, 100, true, false, "0.2857142857142857",
       "linear_spring_dashpot: tangential stiffness k_t / k_n (LAMMPS hooke: 2/7)"},
  }};
  static constexpr int history_size = kCundallStrackHistory;

  double normal_stiffness = 0;      ///< N/m, k_n
  double tangential_stiffness = 0;  ///< N/m, k_t
  double friction = 0;              ///< Coulomb mu (0 = frictionless, no tangential spring)
  double beta = 0;                  ///< ln(e)/sqrt(ln(e)^2 + pi^2) <= 0 of the restitution e

  static LinearSpringDashpot make(double k_n, double k_t_over_k_n, double friction, double restitution) {
    LinearSpringDashpot l;
    l.normal_stiffness = k_n;
    l.tangential_stiffness = k_t_over_k_n * k_n;
    l.friction = friction;
    l.beta = restitution_beta(restitution);
    return l;
  }
  static LinearSpringDashpot from_config(const ContactMaterial& /*grain*/, const ContactMaterial& other) {
    const double kn = other.value("normal_stiffness");
    if (!(kn > 0))
      throw ParameterError(other.key("normal_stiffness"),
                           other.key("normal_stiffness") +
                               ": required by contact.law = linear_spring_dashpot (the normal stiffness k_n, N/m)");
    return make(kn, other.value("tangential_stiffness_ratio"), other.friction, other.restitution);
  }

  PairConstants pair_constants(double r_star, double m_star) const noexcept {
    return {r_star, -2 * beta * std::sqrt(normal_stiffness * m_star)};
  }

  ContactForce force(const ContactGeometry& g, const PairConstants& pc, double* h, double dt,
                     double& dissipated) const noexcept {
    return force(g, pc, h, dt, dissipated, dissipated);
  }
  /// The same with the normal and the tangential dissipation in two accumulators (see HertzMindlin).
  ContactForce force(const ContactGeometry& g, const PairConstants& pc, double* h, double dt, double& diss_normal,
                     double& diss_tangential) const noexcept {
    ContactForce out;
    const double delta = g.overlap;
    const double vn = g.v[0] * g.n[0] + g.v[1] * g.n[1] + g.v[2] * g.n[2];
    const double gn = pc.damping;
    const double fne = normal_stiffness * delta;
    double fn = fne - gn * vn;
    if (fn < 0) fn = 0;  // no attraction
    diss_normal += (fne - fn) * vn * dt;
    out.normal = fn;
    out.elastic = fne;
    out.stiffness = normal_stiffness;
    const double gt = gn * std::sqrt(tangential_stiffness / normal_stiffness);
    frictional_part(g, vn, tangential_stiffness, gt, friction, fn, h, dt, diss_tangential, out.t);
    return out;
  }
  static void release(double* h, double& dissipated) noexcept { cundall_strack_release(h, dissipated); }
  /// Whether a release would change h or dissipate (false: it keeps h and adds +0).
  static bool release_acts(const double* h) noexcept { return cundall_strack_has_spring(h); }

  void add_stored_energy(double /*r_star*/, double overlap, const double* h, double& e) const noexcept {
    e += 0.5 * normal_stiffness * overlap * overlap;
    cundall_strack_energy(tangential_stiffness, h, e);
  }
  static double normal_energy(double elastic_force, double overlap) noexcept { return 0.5 * elastic_force * overlap; }
  double tangential_stiffness_at(double /*r_star*/, double /*overlap*/) const noexcept { return tangential_stiffness; }
  double normal_stiffness_at_overlap(double /*r_star*/, double /*overlap*/) const noexcept { return normal_stiffness; }
  double normal_stiffness_at_force(double /*r_star*/, double /*force*/) const noexcept { return normal_stiffness; }
  double overlap_at_force(double /*r_star*/, double force) const noexcept { return force / normal_stiffness; }
  static constexpr std::string_view stiffness_key = "normal_stiffness";

  double frequency(double /*r_star*/, double m_star, double /*force*/) const {
    return std::sqrt(normal_stiffness / m_star);
  }
  /// 2/omega of a pair of smallest grains (m* = m/2): the single-contact stability limit; the
  /// scene's timestep_safety covers the coordination (dem-physics section 2, stiffness-based).
  double critical_time(const SmallestGrain& g) const { return 2.0 / frequency(g.radius / 2, g.mass / 2, 1.0); }
  static std::string critical_time_note() { return "2/omega of a pair of smallest grains"; }
  std::string describe() const {
    std::ostringstream o;
    o.precision(4);
    o << "linear: k_n = " << normal_stiffness << " N/m";
    return o.str();
  }
};

}  // namespace tx::sim::contact
