#include "sim/scene_estimate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include "core/error.hpp"
#include "sim/driver.hpp"

namespace tx::sim {
namespace {

constexpr double kPi = std::numbers::pi;
/// The largest count the driver takes: the schema's limit on grains.count, for derived counts too.
constexpr double kMaxGrains = 1e8;
// Peak bytes per grain and per membrane node, counted from the driver's arrays (grain state
// ~300 B, a Verlet list of ~5 entries of 78 B, one frame with its contacts and restart copies
// ~1 KB while it is written) and checked against the peak RSS of runs (docs/scene-format.md).
constexpr double kBytesPerGrain = 2000;
constexpr double kBytesPerNode = 1500;
constexpr double kBaseBytes = 30e6;      ///< code, HDF5 and the C++ runtime (a 150-grain run peaks at 22 MB)
constexpr double kBytesPerFrame = 25e3;  ///< HDF5 keeps the metadata of every frame written (measured, 950 frames)

std::string fmt_bytes(double b) {
  char buf[32];
  if (b >= 1e9)
    std::snprintf(buf, sizeof buf, "%.3g GB", b / 1e9);
  else
    std::snprintf(buf, sizeof buf, "%.3g MB", b / 1e6);
  return buf;
}

std::string fmt_count(double n) {
  char buf[32];
  if (n < 1e6)
    std::snprintf(buf, sizeof buf, "%.0f", n);
  else
    std::snprintf(buf, sizeof buf, "%.3g", n);
  return buf;
}

/// Grains of diameter d50 that reach the void ratio in the sample (E[d^3] of the PSD).
double derived_count(const Scene& s) {
  const double vsolid = kPi * s.diameter * s.diameter / 4 * s.height / (1 + s.void_ratio);
  const auto [a, b] = psd_bounds(s.d50, s.cu);
  const double ed3 = b > a ? 2 * (b - a) / (1 / (a * a) - 1 / (b * b)) : a * a * a;  // number pdf ~ d^-3
  return vsolid / (kPi / 6 * ed3);
}

double membrane_nodes(const Scene& s) {
  const double r = s.diameter / 2, h = s.height;
  const MembraneSceneParams& m = s.membrane;
  if (s.lateral_model == "rigid_servo_cylinder") return 0;
  if (s.lateral_model == "bonded") {
    const double rm = r + m.sphere_radius;
    const double n =
        m.nodes_per_layer > 0 ? m.nodes_per_layer : std::floor(kPi / std::asin(std::min(1.0, m.sphere_radius / rm)));
    const double rings = m.layers > 0 ? m.layers : h / (2 * m.sphere_radius) + 1;
    return n * rings;
  }
  const double layers = m.layers > 0 ? m.layers : 12;
  const double n =
      m.nodes_per_layer > 0 ? m.nodes_per_layer : std::max(6.0, 2 * kPi * r / (h / layers * 2 / std::sqrt(3.0)));
  return n * (layers + 3);
}

}  // namespace

std::string SceneEstimate::describe() const {
  std::ostringstream o;
  o << fmt_count(grains) << " grains (" << (derived ? "derived from the volume" : "given") << ")";
  if (membrane_nodes > 0) o << ", membrane " << fmt_count(membrane_nodes) << " nodes";
  o << ", memory about " << fmt_bytes(bytes) << ", at least " << fmt_count(growth_and_shear_steps) << " steps";
  return o.str();
}

SceneEstimate estimate_scene(const Scene& s) {
  SceneEstimate e;
  const double n_derived = derived_count(s);
  e.derived = s.count == 0;
  e.grains = e.derived ? std::round(n_derived) : static_cast<double>(s.count);
  e.d50_scaled = s.d50 * std::cbrt(n_derived / std::max(e.grains, 1.0));
  e.membrane_nodes = membrane_nodes(s);
  // Steps: growth, the pressure ramp and the shear at the automatic dt of the smallest grain
  // (consolidation usually takes as long again; a lower bound, not a time estimate).
  const double scale = e.d50_scaled / s.d50;
  const double rmin = psd_bounds(s.d50, s.cu).first * scale / 2;
  const double mmin = s.density * s.mass_scaling * 4.0 / 3.0 * kPi * rmin * rmin * rmin;
  double shear_steps = 0;
  if (rmin > 0 && std::isfinite(rmin)) {
    const double dt =
        s.timestep > 0 ? s.timestep : s.timestep_safety * critical_timestep(s, rmin, mmin, nullptr).critical;
    if (dt > 0) {
      shear_steps = s.target_axial_strain * s.height / std::max(s.shear_velocity, 1e-300) / dt;
      e.growth_and_shear_steps = static_cast<double>(s.growth_steps) + s.ramp_time / dt + shear_steps;
    }
  }
  const double every = static_cast<double>(std::max<std::int64_t>(s.output_every_steps, 1));
  const double frames =
      2 + (e.growth_and_shear_steps - shear_steps) / every +
      (s.output_every_strain > 0 ? s.target_axial_strain / s.output_every_strain : shear_steps / every);
  e.bytes = kBaseBytes + kBytesPerGrain * e.grains + kBytesPerNode * e.membrane_nodes + kBytesPerFrame * frames;
  return e;
}

double available_memory_bytes() {
  double avail = 0;
  {
    std::ifstream in("/proc/meminfo");
    std::string key, unit;
    double kb = 0;
    while (in >> key >> kb >> unit)
      if (key == "MemAvailable:") {
        avail = kb * 1024;
        break;
      }
  }
  // A container's limit (cgroup v2) is what the kernel enforces on us.
  std::ifstream max_in("/sys/fs/cgroup/memory.max"), cur_in("/sys/fs/cgroup/memory.current");
  std::string max_text;
  double cur = 0;
  if (max_in >> max_text && max_text != "max" && cur_in >> cur) {
    const double room = std::stod(max_text) - cur;
    if (room > 0 && (avail == 0 || room < avail)) avail = room;
  }
  return avail;
}

void check_scene_estimate(const Scene& s, const SceneEstimate& e, double max_bytes) {
  const std::string count_key = e.derived ? "grains.d50" : "grains.count";
  const std::string at = s.location(count_key);
  const double room = std::min(s.diameter, s.height) / 1.7;  // as the d50 check of the scene
  if (!e.derived && e.d50_scaled > room) {
    const double n_derived = derived_count(s);
    // d50_scaled(n) = d50 (n_derived / n)^(1/3) <= room  <=>  n >= n_derived (d50 / room)^3
    const double need = std::ceil(n_derived * std::pow(s.d50 / room, 3));
    char buf[64], lim[64];
    std::snprintf(buf, sizeof buf, "%.3g mm", e.d50_scaled * 1e3);
    std::snprintf(lim, sizeof lim, "%.3g mm", room * 1e3);
    throw InputError(at, "grains.count = " + fmt_count(e.grains) + ": so few grains must be scaled to d50 = " + buf +
                             " to reach grains.void_ratio, more than the sample allows (" + lim +
                             " = the smaller of diameter and height / 1.7); give at least " + fmt_count(need) +
                             " grains, or 0 to derive the count (about " + fmt_count(std::round(n_derived)) + ")");
  }
  if (e.grains > kMaxGrains)
    throw InputError(at, count_key + ": " + fmt_count(e.grains) + " grains, above the " + fmt_count(kMaxGrains) +
                             " the driver takes (" + e.describe() + ")");
  const double limit = max_bytes > 0 ? max_bytes : available_memory_bytes();
  // name what makes the run big: the grains, or the membrane
  std::string key = count_key;
  if (kBytesPerNode * e.membrane_nodes > kBytesPerGrain * e.grains)
    key = s.membrane.nodes_per_layer > 0 ? "membrane.nodes_per_layer"
          : s.lateral_model == "bonded"  ? "membrane.rings"
                                         : "membrane.layers";
  if (limit > 0 && e.bytes > limit)
    throw InputError(s.location(key),
                     key + ": the run needs about " + fmt_bytes(e.bytes) + ", more than the " + fmt_bytes(limit) +
                         (max_bytes > 0 ? " of --max-memory" : " of memory free on this machine") + " (" +
                         e.describe() + ")" +
                         (key == count_key ? "; use fewer or larger grains" : "; use fewer membrane nodes"));
}

}  // namespace tx::sim
