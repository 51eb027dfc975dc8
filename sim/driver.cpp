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

TimestepLimit critical_timestep(const Scene& s, double rmin, double mmin, const LateralBoundary* boundary) {
  const ContactMaterial& g = s.grain_grain;
  const double rho = s.density * s.mass_scaling;
  TimestepLimit out;
  const double tr = rayleigh_time(rmin, rho, g.youngs_modulus, g.poisson_ratio);
  out.critical = tr;
  out.pair = "grain-grain (Rayleigh time of the smallest grain, r = " + fmt(rmin * 1e3) + " mm)";
  const double fref = 1.0;  // the frequency ratio below does not depend on it
  const PairLaw gg = PairLaw::make(g.youngs_modulus, g.poisson_ratio, g.youngs_modulus, g.poisson_ratio, 0, 1);
  const double wgg = hertz_frequency(gg.e_star, rmin / 2, mmin / 2, fref);
  auto consider = [&](const ContactMaterial& m, const char* what) {
    const PairLaw l = PairLaw::make(g.youngs_modulus, g.poisson_ratio, m.youngs_modulus, m.poisson_ratio, 0, 1);
    const double w = hertz_frequency(l.e_star, rmin, mmin, fref);
    const double t = tr * wgg / w;
    if (t < out.critical) {
      out.critical = t;
      out.pair = std::string(what) + " (Hertz: E* = " + fmt(l.e_star / 1e9) + " GPa, smallest grain r = " + fmt(rmin * 1e3) + " mm)";
    }
  };
  consider(s.grain_platen, "grain-platen");
  if (s.lateral_model == "rigid_servo_cylinder") consider(s.grain_membrane, "grain-cylinder wall");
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
    throw SimulationError(step, i, "step " + std::to_string(step) + ": grain " + std::to_string(i) +
                                       ": position or velocity is NaN/Inf; likely cause: " + hint);
  }
  if (v > speed_limit) {
    const Eigen::Vector3d x = dem.position.col(i);
    throw SimulationError(step, i, "step " + std::to_string(step) + ": grain " + std::to_string(i) + " at (" +
                                       fmt(x[0]) + ", " + fmt(x[1]) + ", " + fmt(x[2]) + ") m moves at " + fmt(v) +
                                       " m/s, above the blow-up limit " + fmt(speed_limit) + " m/s (5 % of the smallest radius per step, dt = " +
                                       fmt(dt) + " s): kinetic energy blow-up; likely cause: " + hint);
  }
}

RunSummary run_simulation(const Scene& scene, const SimulationOptions& options) {
  driver::Simulation s(scene, options);
  return s.run();
}

}  // namespace tx::sim
