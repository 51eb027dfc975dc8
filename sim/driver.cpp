#include "sim/driver.hpp"

#include <cmath>
#include <random>

#include "sim/driver/simulation.hpp"

namespace tx::sim {

using driver::fmt;

// --- particle size distribution ------------------------------------------------------------

std::pair<double, double> psd_bounds(double d50, double cu) {
  // linear mass-passing curve d(P) = a + P (b - a):  Cu (a + 0.1 D) = a + 0.6 D
  const double ratio = (cu - 1) / (0.6 - 0.1 * cu);  // D / a
  const double a = d50 / (1 + 0.5 * ratio);
  return {a, a * (1 + ratio)};
}

std::vector<double> sample_diameters(double d50, double cu, std::size_t count, std::uint64_t seed) {
  const auto [a, b] = psd_bounds(d50, cu);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> d(count);
  // uniform mass density in d <=> number density ~ d^-3: inverse CDF of F ~ a^-2 - d^-2
  const double ia = 1 / (a * a), ib = 1 / (b * b);
  for (double& x : d) x = b > a ? 1.0 / std::sqrt(ia - u(rng) * (ia - ib)) : a;
  return d;
}

contact::ContactLaw scene_contact_law(const Scene& s, const ContactMaterial& other) {
  try {
    return contact::make_contact_law(s.contact_law, s.grain_grain, other);
  } catch (const ParameterError& e) {
    throw InputError(s.location(e.key()), e.message());
  }
}

TimestepLimit critical_timestep(const Scene& s, double rmin, double mmin, const LateralBoundary* boundary) {
  const double rho = s.density * s.mass_scaling;
  const contact::ContactLaw gg = scene_contact_law(s, s.grain_grain);
  TimestepLimit out;
  std::visit(
      [&](const auto& law) {
        out.critical = law.critical_time(contact::SmallestGrain{rmin, mmin, rho});
        out.pair = "grain-grain (" + law.critical_time_note() + ", r = " + fmt(rmin * 1e3) + " mm)";
      },
      gg);
  const double tr = out.critical;
  // the other contacts: that time scaled by the frequency ratio at equal force (it does not
  // depend on the force for Hertz: omega ~ sqrt(E*^(2/3) R*^(1/3) / m*))
  const double fref = 1.0;
  const double wgg = std::visit([&](const auto& law) { return law.frequency(rmin / 2, mmin / 2, fref); }, gg);
  auto consider = [&](const ContactMaterial& m, const char* what) {
    std::visit(
        [&](const auto& law) {
          const double t = tr * wgg / law.frequency(rmin, mmin, fref);
          if (t < out.critical) {
            out.critical = t;
            out.pair = std::string(what) + " (" + law.describe() + ", smallest grain r = " + fmt(rmin * 1e3) + " mm)";
          }
        },
        scene_contact_law(s, m));
  };
  consider(s.grain_platen, "grain-platen");
  if (!lateral_boundary_model(s.lateral_model, s.location("lateral.model")).membrane)
    consider(s.grain_membrane, "grain-cylinder wall");
  if (boundary) {
    const double t = boundary->critical_timestep(mmin, rmin);
    if (t < out.critical) {
      out.critical = t;
      out.pair = "lateral boundary '" + std::string(boundary->name()) + "' (its own limit)";
    }
  }
  return out;
}

void check_stability(const DemSystem& dem, std::int64_t step, double dt, double speed_limit, const std::string& hint) {
  const double v = dem.max_speed();
  const std::int64_t i = dem.max_speed_index();
  if (std::isnan(v)) {
    throw SimulationError(step, i,
                          "step " + std::to_string(step) + ": grain " + std::to_string(i) +
                              ": position or velocity is NaN/Inf; likely cause: " + hint);
  }
  if (v > speed_limit) {
    const Eigen::Vector3d x = dem.position.col(i);
    throw SimulationError(step, i,
                          "step " + std::to_string(step) + ": grain " + std::to_string(i) + " at (" + fmt(x[0]) + ", " +
                              fmt(x[1]) + ", " + fmt(x[2]) + ") m moves at " + fmt(v) +
                              " m/s, above the blow-up limit " + fmt(speed_limit) +
                              " m/s (5 % of the smallest radius per step, dt = " + fmt(dt) +
                              " s): kinetic energy blow-up; likely cause: " + hint);
  }
}

RunSummary run_simulation(const Scene& scene, const SimulationOptions& options) {
  driver::Simulation s(scene, options);
  return s.run();
}

}  // namespace tx::sim
