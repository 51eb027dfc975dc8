#include "sim/driver.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <random>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <thread>

#include "core/error.hpp"
#include "core/run_io.hpp"
#include "sim/membrane_factory.hpp"
#include "sim/rigid_cylinder.hpp"
#include "sim/scene_estimate.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace tx::sim {

namespace {
std::string fmt(double v, int prec = 4) {
  std::ostringstream o;
  o.precision(prec);
  o << v;
  return o.str();
}
}  // namespace

// --- sample generation -------------------------------------------------------------------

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

// --- the run -------------------------------------------------------------------------------

/// Runnable tasks besides this process: median of a few samples of /proc/stat procs_running
/// (an instantaneous count); 0 where it cannot be read.
[[maybe_unused]] static int other_runnable_tasks() {
  std::vector<int> samples;
  for (int k = 0; k < 5; ++k) {
    std::ifstream in("/proc/stat");
    std::string key;
    long v = 0;
    while (in >> key) {
      if (key == "procs_running" && in >> v) {
        samples.push_back(static_cast<int>(v) - 1);
        break;
      }
      in.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
    }
    if (k < 4) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (samples.empty()) return 0;
  std::sort(samples.begin(), samples.end());
  return std::max(0, samples[samples.size() / 2]);
}

static std::string canonical_text(const Scene& s) {
  std::string out;
  for (const auto& [k, v] : s.canonical) out += k + " = " + v + "\n";
  return out;
}

namespace {

constexpr double kInertialLimit = 1e-3;

struct DriverState {  // everything besides grains/platens/boundary needed to resume
  double stage = 0, step = 0, time = 0, stage_step = 0, stage_time = 0;
  double shear_h0 = 0, next_strain = 0, platen_work = 0, frames = 0;
  // 0 generation container, 1 scene boundary, 2 servo cylinder consolidating a membrane scene
  double boundary_kind = 0;
  double threads = 1;        // OpenMP threads (a resumed run uses the same: same arithmetic)
  double dt = 0, growth_done = 0, ramp_from = 0;
  double membrane_radius = 0;  // m, stress-free radius of the membrane (0 = sample radius)
  Eigen::MatrixXd pack() const {
    Eigen::MatrixXd m(1, 15);
    m << stage, step, time, stage_step, stage_time, shear_h0, next_strain, platen_work, frames, boundary_kind, threads, dt,
        growth_done, ramp_from, membrane_radius;
    return m;
  }
  void unpack(const Eigen::MatrixXd& m) {
    if (m.size() != 15) throw InputError("", "restart: driver_state has the wrong size");
    ramp_from = m(13);
    membrane_radius = m(14);
    stage = m(0); step = m(1); time = m(2); stage_step = m(3); stage_time = m(4);
    shear_h0 = m(5); next_strain = m(6); platen_work = m(7); frames = m(8); boundary_kind = m(9); threads = m(10);
    dt = m(11); growth_done = m(12);
  }
};

class Simulation {
 public:
  Simulation(const Scene& s, const SimulationOptions& o) : sc_(s), opt_(o) {}
  RunSummary run();

 private:
  void generate();
  void setup_dem();
  std::unique_ptr<LateralBoundary> make_container(bool servo = false) const;
  std::unique_ptr<LateralBoundary> make_boundary() const;
  void step(bool record);
  double unbalanced_ratio() const;
  double resultant_ratio() const;
  Frame make_frame();
  void write_frame();
  void restore(const Frame& f);
  void progress(double fraction, double eps);
  void guard();
  RunMeta meta() const;
  int choose_threads() const;
  PlatensRef platens() const {
    return {dem_.bottom_z, dem_.top_z, dem_.bottom_velocity, dem_.top_velocity};
  }
  double pressure_now() const;

  const Scene& sc_;
  SimulationOptions opt_;
  DemSystem dem_;
  std::unique_ptr<LateralBoundary> boundary_;
  std::unique_ptr<RunWriter> writer_;
  Eigen::VectorXd final_radius_;
  DriverState st_;
  double dt_ = 0, rmin_ = 0, mmin_ = 0, speed_limit_ = 0;
  TimestepLimit limit_;
  RunSummary sum_;
  std::chrono::steady_clock::time_point t0_, last_draw_;
  bool draw_ = false;
  std::int64_t steps_call_ = 0;
};

std::unique_ptr<LateralBoundary> Simulation::make_container(bool servo) const {
  // A rigid cylinder of the platen material: fixed (servo off) while the grains are generated;
  // servo-controlled while a membrane scene consolidates, because a soft membrane cannot take
  // over a packing that is not yet in equilibrium at p (it is blown out and grains escape).
  // The membrane is then put on at the consolidated radius, like a lab membrane whose
  // reference is the diameter after consolidation D_c.
  BoundaryContactParams c;
  c.youngs_modulus = sc_.grain_platen.youngs_modulus;
  c.poisson_ratio = sc_.grain_platen.poisson_ratio;
  c.grain_youngs_modulus = sc_.grain_grain.youngs_modulus;
  c.grain_poisson_ratio = sc_.grain_grain.poisson_ratio;
  RigidCylinderParams p;
  p.radius = sc_.diameter / 2;
  p.servo_gain = sc_.wall_servo_gain;
  p.max_velocity = servo ? sc_.wall_max_velocity : 0;
  return std::make_unique<RigidServoCylinder>(p, c);
}

std::unique_ptr<LateralBoundary> Simulation::make_boundary() const {
  BoundaryContactParams c;
  c.youngs_modulus = sc_.grain_membrane.youngs_modulus;
  c.poisson_ratio = sc_.grain_membrane.poisson_ratio;
  c.grain_youngs_modulus = sc_.grain_grain.youngs_modulus;
  c.grain_poisson_ratio = sc_.grain_grain.poisson_ratio;
  // restitution -> fraction of critical damping zeta = -beta (small-damping equivalence)
  c.damping_ratio = -restitution_beta(sc_.grain_membrane.restitution);
  if (sc_.lateral_model == "rigid_servo_cylinder") {
    RigidCylinderParams p;
    p.radius = sc_.diameter / 2;
    p.servo_gain = sc_.wall_servo_gain;
    p.max_velocity = sc_.wall_max_velocity;
    return std::make_unique<RigidServoCylinder>(p, c);
  }
  MembraneGeometry g{st_.membrane_radius > 0 ? st_.membrane_radius : sc_.diameter / 2, dem_.bottom_z, dem_.top_z};
  try {
    if (sc_.lateral_model == "faceted") return make_faceted_membrane(sc_.membrane, g, c);
    return make_bonded_membrane(sc_.membrane, g, c);
  } catch (const std::logic_error& e) {
    throw InputError(sc_.location("lateral.model"), "lateral.model = " + sc_.lateral_model + ": " + e.what());
  }
}

void Simulation::generate() {
  const double vol = M_PI * sc_.diameter * sc_.diameter / 4 * sc_.height;
  const double vsolid = vol / (1 + sc_.void_ratio);
  std::size_t n = static_cast<std::size_t>(sc_.count);
  if (n == 0) {
    const auto [a, b] = psd_bounds(sc_.d50, sc_.cu);
    const double ed3 = b > a ? 2 * (b - a) / (1 / (a * a) - 1 / (b * b)) : a * a * a;  // E[d^3], number pdf ~ d^-3
    n = static_cast<std::size_t>(std::llround(vsolid / (M_PI / 6 * ed3)));
    if (n < 2) throw InputError(sc_.location("grains.d50"), "grains.d50: fewer than 2 grains fit the sample");
  }
  std::vector<double> d = sample_diameters(sc_.d50, sc_.cu, n, sc_.seed);
  double vs = 0;
  for (double x : d) vs += M_PI / 6 * x * x * x;
  const double scale = std::cbrt(vsolid / vs);  // hit e0 exactly
  for (double& x : d) x *= scale;
  std::sort(d.begin(), d.end(), std::greater<>());  // place the big ones first
  // random sequential placement at the reduced size, hashed on a grid
  const double f = sc_.placement_scale, R = sc_.diameter / 2, H = sc_.height;
  const double cell = d.front() * f;
  const int nxy = std::max(1, static_cast<int>(2 * R / cell)), nz = std::max(1, static_cast<int>(H / cell));
  std::vector<std::vector<int>> grid(static_cast<std::size_t>(nxy) * nxy * nz);
  auto cell_of = [&](double x, double y, double z, int c[3]) {
    c[0] = std::clamp(static_cast<int>((x + R) / cell), 0, nxy - 1);
    c[1] = std::clamp(static_cast<int>((y + R) / cell), 0, nxy - 1);
    c[2] = std::clamp(static_cast<int>(z / cell), 0, nz - 1);
  };
  std::mt19937_64 rng(sc_.seed ^ 0x9e3779b97f4a7c15ULL);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Matrix3X pos(3, static_cast<Eigen::Index>(n));
  Eigen::VectorXd rad(static_cast<Eigen::Index>(n)), mass(static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const double r = 0.5 * d[i] * f;
    bool placed = false;
    for (int attempt = 0; attempt < 20000 && !placed; ++attempt) {
      const double rr = (R - r) * std::sqrt(u(rng)), th = 2 * M_PI * u(rng);
      const double x = rr * std::cos(th), y = rr * std::sin(th), z = r + (H - 2 * r) * u(rng);
      int c[3];
      cell_of(x, y, z, c);
      bool ok = true;
      for (int dz = -1; dz <= 1 && ok; ++dz)
        for (int dy = -1; dy <= 1 && ok; ++dy)
          for (int dx = -1; dx <= 1 && ok; ++dx) {
            const int cx = c[0] + dx, cy = c[1] + dy, cz = c[2] + dz;
            if (cx < 0 || cy < 0 || cz < 0 || cx >= nxy || cy >= nxy || cz >= nz) continue;
            for (int j : grid[static_cast<std::size_t>(cx + nxy * (cy + nxy * cz))]) {
              const double rs = r + rad[j];
              const double ddx = x - pos(0, j), ddy = y - pos(1, j), ddz = z - pos(2, j);
              if (ddx * ddx + ddy * ddy + ddz * ddz < rs * rs) { ok = false; break; }
            }
          }
      if (!ok) continue;
      pos.col(static_cast<Eigen::Index>(i)) = Eigen::Vector3d(x, y, z);
      rad[static_cast<Eigen::Index>(i)] = r;
      grid[static_cast<std::size_t>(c[0] + nxy * (c[1] + nxy * c[2]))].push_back(static_cast<int>(i));
      placed = true;
    }
    if (!placed)
      throw InputError(sc_.location("grains.placement_scale"),
                       "grains.placement_scale = " + fmt(f) + ": cannot place grain " + std::to_string(i) + " of " +
                           std::to_string(n) + " without overlap; use a smaller placement_scale");
  }
  final_radius_.resize(static_cast<Eigen::Index>(n));
  const double rho = sc_.density * sc_.mass_scaling;
  for (std::size_t i = 0; i < n; ++i) {
    final_radius_[static_cast<Eigen::Index>(i)] = 0.5 * d[i];
    mass[static_cast<Eigen::Index>(i)] = rho * M_PI / 6 * d[i] * d[i] * d[i];
  }
  // set up with the final radii (masses, inertias), then shrink to the placement size
  dem_.set_grains(pos, final_radius_, mass);
  setup_dem();
  std::vector<std::int64_t> perm = dem_.spatial_sort();
  Eigen::VectorXd fr(final_radius_.size());
  for (Eigen::Index k = 0; k < fr.size(); ++k) fr[k] = final_radius_[perm[k]];
  final_radius_ = fr;
  dem_.set_radii(final_radius_ * f);
  dem_.bottom_z = 0;
  dem_.top_z = H;
}

void Simulation::setup_dem() {
  DemSystem::Config c;
  const ContactMaterial& g = sc_.grain_grain;
  c.grain_grain = PairLaw::make(g.youngs_modulus, g.poisson_ratio, g.youngs_modulus, g.poisson_ratio, g.friction, g.restitution);
  const ContactMaterial& p = sc_.grain_platen;
  c.grain_platen = PairLaw::make(g.youngs_modulus, g.poisson_ratio, p.youngs_modulus, p.poisson_ratio, p.friction, p.restitution);
  c.local_damping = sc_.local_damping;
  c.skin = sc_.skin;
  dem_.set_config(c);
  rmin_ = final_radius_.minCoeff();
  mmin_ = dem_.mass.minCoeff();
}

double Simulation::pressure_now() const {
  if (st_.stage == static_cast<double>(Stage::consolidation))
    return st_.ramp_from + (sc_.confining_pressure - st_.ramp_from) * std::min(1.0, st_.stage_time / sc_.ramp_time);
  if (st_.stage == static_cast<double>(Stage::shear)) return sc_.confining_pressure;
  return 0;
}

void Simulation::step(bool record) {
  dem_.kick_drift(dt_);
  dem_.move_platens(dt_);
  boundary_->advance_positions(dt_, platens());
  dem_.compute_forces(dt_, record);
  boundary_->compute_forces(GrainsRef{dem_.position, dem_.velocity, dem_.radius, dem_.force}, platens());
  dem_.kick(dt_);
  boundary_->advance_velocities(dt_);
  // work of the platens on the system (grains and boundary)
  const double fb = dem_.bottom_force.z() + boundary_->platen_force_z(0);
  const double ft = dem_.top_force.z() + boundary_->platen_force_z(1);
  st_.platen_work += -(fb * dem_.bottom_velocity + ft * dem_.top_velocity) * dt_;
  if (st_.stage == static_cast<double>(Stage::consolidation)) {
    // top platen servo to p x A (PFC wall servo): v = alpha (F - F_target) / (K dt)
    const double area = M_PI * boundary_->mean_radius() * boundary_->mean_radius();
    const double target = pressure_now() * area;
    const double k = dem_.top_stiffness();
    double v = k > 0 ? sc_.platen_servo_gain * (ft - target) / (k * dt_) : -sc_.platen_max_velocity;
    dem_.top_velocity = std::clamp(v, -sc_.platen_max_velocity, sc_.platen_max_velocity);
  }
  st_.step += 1;
  st_.stage_step += 1;
  st_.time += dt_;
  st_.stage_time += dt_;
  ++steps_call_;
  guard();
}

void Simulation::guard() {
  if (!(dem_.max_speed() <= speed_limit_))  // the message is built only on failure
    check_stability(dem_, static_cast<std::int64_t>(st_.step), dt_, speed_limit_,
                    "timestep too large for the contact stiffness (dt = " + fmt(dt_) + " s, critical " +
                        fmt(limit_.critical) + " s set by " + limit_.pair +
                        "), or grains starting with large overlaps, or a boundary pushing too fast");
  if (static_cast<std::int64_t>(st_.step) % sc_.check_every != 0) return;
  const double rb = boundary_->mean_radius(), dmax = 2 * final_radius_.maxCoeff();
  for (Eigen::Index i = 0; i < dem_.position.cols(); ++i) {
    const double x = dem_.position(0, i), y = dem_.position(1, i), z = dem_.position(2, i);
    const double rxy = std::sqrt(x * x + y * y);
    if (z < dem_.bottom_z - dmax || z > dem_.top_z + dmax || rxy > 1.5 * rb + dmax) {
      // A soft membrane under a high pressure: the Hertz overlap of a grain pressed into the
      // membrane (E_m) approaches the grain radius, and grains are squeezed through.
      const double ratio = sc_.lateral_model == "rigid_servo_cylinder" ? 0 : sc_.confining_pressure / sc_.membrane.youngs_modulus;
      const std::string soft = ratio > 0.2 ? "; the confining pressure is " + fmt(ratio) +
                                                 " x the membrane's E_m, beyond the range of the grain-membrane Hertz contact "
                                                 "(use a stiffer grain-membrane contact, materials.grain_membrane.youngs_modulus, "
                                                 "a stiffer membrane or a lower pressure)"
                                           : "";
      throw SimulationError(static_cast<std::int64_t>(st_.step), i,
                            "step " + fmt(st_.step, 12) + ": grain " + std::to_string(i) + " left the sample at (" + fmt(x) +
                                ", " + fmt(y) + ", " + fmt(z) + ") m (platens at " + fmt(dem_.bottom_z) + ", " + fmt(dem_.top_z) +
                                " m, lateral radius " + fmt(rb) + " m); likely cause: a gap or hole in the lateral boundary '" +
                                std::string(boundary_->name()) + "', or a timestep too large for the boundary contact" + soft);
    }
  }
}

double Simulation::unbalanced_ratio() const {
  const double fc = dem_.mean_contact_force();
  if (fc <= 0) return 1;
  double s = 0;
  for (Eigen::Index i = 0; i < dem_.force.cols(); ++i) s += dem_.force.col(i).norm();
  return s / static_cast<double>(dem_.force.cols()) / fc;
}

double Simulation::resultant_ratio() const {
  // |sum F_res (x) x| / V of the grains and, separately, of the boundary's nodes: the static
  // closure residuals of Eqs. 4 and 6 the analysis quotes, in the frame's own coordinates
  const double p = sc_.confining_pressure, r = boundary_->mean_radius();
  const double v = M_PI * r * r * (dem_.top_z - dem_.bottom_z);
  if (!(p > 0) || !(v > 0)) return 0;
  // largest component, as the analysis' residual norm (a sideways rocking of the sample on
  // its membrane shows in the off-diagonal terms only)
  auto ratio = [&](const Eigen::Matrix3d& m) { return m.cwiseAbs().maxCoeff() / v / p; };
  double out = ratio(dem_.force * dem_.position.transpose());
  Frame f;
  boundary_->record(f);
  if (f.membrane_resultant && f.membrane) out = std::max(out, ratio(*f.membrane_resultant * f.membrane->node_position.transpose()));
  return out;
}

RunMeta Simulation::meta() const {
  RunMeta m;
  m.name = sc_.name;
  m.producer = "triaxkit";
  m.producer_version = "0.1.0";
  m.scene_text = sc_.text;
  m.lateral_boundary = sc_.lateral_model == "rigid_servo_cylinder" ? "rigid_servo_cylinder"
                       : sc_.lateral_model == "faceted"            ? "faceted_membrane"
                                                                   : "bonded_membrane";
  m.initial_height = sc_.height;
  m.initial_diameter = sc_.diameter;
  m.confining_pressure = sc_.confining_pressure;
  m.timestep = dt_;
  if (sc_.lateral_model != "rigid_servo_cylinder")
    m.membrane = MembraneParams{sc_.membrane.model, sc_.membrane.youngs_modulus, sc_.membrane.poisson_ratio, sc_.membrane.thickness};
  m.provenance["scene_source"] = sc_.source;
  m.provenance["scene_canonical"] = canonical_text(sc_);
  m.provenance["grains"] = std::to_string(dem_.size());
  m.provenance["seed"] = std::to_string(sc_.seed);
  m.provenance["threads"] = std::to_string(static_cast<int>(st_.threads));
  m.provenance["critical_timestep"] = fmt(limit_.critical, 10);
  m.provenance["critical_pair"] = limit_.pair;
  m.provenance["mass_scaling"] = fmt(sc_.mass_scaling);
  m.provenance["psd"] = "linear mass-passing curve, d_min " + fmt(2 * rmin_) + " m, d_max " + fmt(2 * final_radius_.maxCoeff()) + " m";
  m.provenance["h0_note"] = "initial_height is the generation height; strains of the shear use the height at its start (frame scalar shear_h0)";
  return m;
}

Frame Simulation::make_frame() {
  Frame f;
  f.step = static_cast<std::int64_t>(st_.step);
  f.time = st_.time;
  f.stage = static_cast<Stage>(static_cast<int>(st_.stage));
  const Eigen::Index n = dem_.position.cols();
  f.grains.position = dem_.position;
  f.grains.velocity = dem_.velocity;
  f.grains.angular_velocity = dem_.angular_velocity;
  f.grains.radius = dem_.radius;
  f.grains.mass = dem_.mass;
  f.grains.id.resize(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) f.grains.id[static_cast<std::size_t>(i)] = i;
  PlatenState p;
  p.bottom_z = dem_.bottom_z;
  p.top_z = dem_.top_z;
  p.bottom_velocity = dem_.bottom_velocity;
  p.top_velocity = dem_.top_velocity;
  p.bottom_force = dem_.bottom_force + Eigen::Vector3d(0, 0, boundary_->platen_force_z(0));
  p.top_force = dem_.top_force + Eigen::Vector3d(0, 0, boundary_->platen_force_z(1));
  f.platens = p;
  dem_.platen_grain_forces(f.groups[ForceGroup::platen_grain]);
  dem_.grain_grain_forces(f.groups[ForceGroup::grain_grain]);
  boundary_->record(f);
  f.grain_resultant = dem_.force;
  if (f.stage != Stage::generation) {  // no budget while the grains grow (see above)
  EnergyBudget e;
  e.boundary_work = st_.platen_work + boundary_->fluid_work();
  e.elastic = dem_.elastic_energy() + boundary_->elastic_energy();
  e.kinetic = dem_.kinetic_energy() + boundary_->kinetic_energy();
  e.dissipated = dem_.dissipated_energy() + boundary_->dissipated_energy();
  f.energy = e;
  }
  const double h = dem_.top_z - dem_.bottom_z;
  const double rho = sc_.density * sc_.mass_scaling;
  const double rate = std::abs(dem_.bottom_velocity - dem_.top_velocity) / h;
  const double p_ref = std::max(pressure_now(), 1e-12);
  const double inertial = rate * sc_.d50 * std::sqrt(rho / p_ref);
  f.scalars["inertial_number"] = inertial;
  f.scalars["unbalanced_ratio"] = unbalanced_ratio();
  f.scalars["dt"] = dt_;
  f.scalars["confining_pressure"] = pressure_now();
  f.scalars["lateral_mean_radius"] = boundary_->mean_radius();
  {
    const double vs = (4.0 / 3.0 * M_PI * dem_.radius.array().cube()).sum();
    f.scalars["void_ratio"] = M_PI * boundary_->mean_radius() * boundary_->mean_radius() * h / vs - 1;
  }
  f.scalars["coordination"] = 2.0 * static_cast<double>(dem_.contact_count()) / static_cast<double>(n);
  if (st_.shear_h0 > 0) {
    f.scalars["shear_h0"] = st_.shear_h0;
    f.scalars["axial_strain"] = 1 - h / st_.shear_h0;
  }
  boundary_->diagnostics(f.scalars);
  if (f.stage == Stage::shear) {
    sum_.max_inertial_number = std::max(sum_.max_inertial_number, inertial);
    if (inertial > kInertialLimit) {
      const std::string w = "step " + std::to_string(f.step) + ": inertial number I = " + fmt(inertial) +
                            " > 1e-3: the shear is not quasi-static (lower loading.shear_velocity)";
      if (sum_.warnings.size() < 20) sum_.warnings.push_back(w);
      if (!opt_.quiet) std::cerr << "\nwarning: " << w << "\n";
    }
  }
  // restart state
  dem_.save_restart(f.restart);
  std::map<std::string, Eigen::MatrixXd> b;
  boundary_->save_restart(b);
  for (auto& [k, v] : b) f.restart["boundary_" + k] = v;
  f.restart["final_radius"] = final_radius_.transpose();
  st_.frames += 1;
  f.restart["driver_state"] = st_.pack();
  return f;
}

void Simulation::write_frame() {
  Frame f = make_frame();
  writer_->append(f);
  ++sum_.frames;
  // rebuild now, so that a run resumed from this frame follows the same arithmetic
  dem_.rebuild_now();
  if (opt_.on_frame) opt_.on_frame(writer_->frame_count());
}

void Simulation::restore(const Frame& f) {
  auto get = [&](const std::string& k) -> const Eigen::MatrixXd& {
    auto it = f.restart.find(k);
    if (it == f.restart.end()) throw InputError(opt_.output.string() + ".partial", "resume: frame has no restart/" + k);
    return it->second;
  };
  st_.unpack(get("driver_state"));
  final_radius_ = get("final_radius").transpose();
  dem_.set_grains(f.grains.position, final_radius_, f.grains.mass);
  setup_dem();
  dem_.set_radii(f.grains.radius);
  dem_.velocity = f.grains.velocity;
  dem_.angular_velocity = f.grains.angular_velocity;
  dem_.force = *f.grain_resultant;
  dem_.bottom_z = f.platens->bottom_z;
  dem_.top_z = f.platens->top_z;
  dem_.bottom_velocity = f.platens->bottom_velocity;
  dem_.top_velocity = f.platens->top_velocity;
  dem_.load_restart(f.restart);  // torques, springs, dissipation; rebuilds the list
  std::map<std::string, Eigen::MatrixXd> b;
  for (const auto& [k, v] : f.restart)
    if (k.rfind("boundary_", 0) == 0) b[k.substr(9)] = v;
  boundary_ = st_.boundary_kind == 0 ? make_container() : st_.boundary_kind == 2 ? make_container(true) : make_boundary();
  boundary_->load_restart(b);
}

void Simulation::progress(double fraction, double eps) {
  const auto now = std::chrono::steady_clock::now();
  if (now - last_draw_ < std::chrono::milliseconds(500)) return;
  last_draw_ = now;
  Progress p;
  p.stage = static_cast<Stage>(static_cast<int>(st_.stage));
  p.step = static_cast<std::int64_t>(st_.step);
  p.fraction = std::clamp(fraction, 0.0, 1.0);
  p.axial_strain = eps;
  const double el = std::chrono::duration<double>(now - t0_).count();
  // the shear dominates: ETA from its fraction only
  p.eta_seconds = (p.stage == Stage::shear && p.fraction > 1e-3) ? el * (1 - p.fraction) / p.fraction : -1;
  if (opt_.progress) opt_.progress(p);
  if (draw_) {
    const int w = 30, full = static_cast<int>(p.fraction * w);
    std::string bar(static_cast<std::size_t>(full), '#');
    bar.resize(w, '-');
    std::fprintf(stderr, "\r%-13s [%s] %5.1f%% step %lld eps_a %.2f%% %s   ", std::string(stage_name(p.stage)).c_str(), bar.c_str(),
                 100 * p.fraction, static_cast<long long>(p.step), 100 * eps,
                 p.eta_seconds >= 0 ? ("ETA " + std::to_string(static_cast<long long>(p.eta_seconds)) + " s").c_str() : "");
    std::fflush(stderr);
  }
}

int Simulation::choose_threads() const {
#ifdef _OPENMP
  int t = sc_.threads > 0 ? static_cast<int>(sc_.threads) : omp_get_max_threads();
  if (sc_.threads == 0) {
    // Fine-grained OpenMP loses far more at every barrier than it gains when the cores are
    // busy with other processes: take the cores nobody else is running on (an explicit
    // numerics.threads wins). Counted now from /proc/stat, not from the load average, which
    // still carries the previous run of a study for a minute and made every later run serial.
    const int others = other_runnable_tasks();
    if (others > 0) t = std::clamp(omp_get_num_procs() - others, 1, t);
  }
  omp_set_num_threads(t);
  return t;
#else
  return 1;
#endif
}

RunSummary Simulation::run() {
  t0_ = std::chrono::steady_clock::now();
  draw_ = !opt_.quiet && isatty(2);
  const std::filesystem::path partial = opt_.output.string() + ".partial";
  if (opt_.resume) {
    {
    RunReader reader(partial);
    if (reader.frame_count() == 0) throw InputError(partial.string(), "resume: the run has no complete frame");
    if (reader.meta().scene_text != sc_.text)
      throw InputError(sc_.source, "resume: the scene differs from the one the run was started with");
    // --set overrides are not in the scene text: compare every resolved value
    const auto& prov = reader.meta().provenance;
    const std::string now = canonical_text(sc_);
    if (auto it = prov.find("scene_canonical"); it != prov.end() && it->second != now) {
      std::istringstream a(it->second), b(now);
      std::string la, lb;
      while (std::getline(a, la) && std::getline(b, lb) && la == lb) {}
      throw InputError(sc_.source, "resume: the run was started with " + la + ", now " + lb +
                                       " (give the same --set overrides as the first call)");
    }
    Frame last = reader.frame(reader.frame_count() - 1);
    sum_.frames = reader.frame_count();
    restore(last);
    dt_ = st_.dt;
    limit_ = critical_timestep(sc_, rmin_, mmin_, st_.boundary_kind == 0 ? nullptr : boundary_.get());
    }  // the reader closes the file before the writer reopens it
    writer_ = RunWriter::resume(opt_.output);
#ifdef _OPENMP
    omp_set_num_threads(static_cast<int>(st_.threads));
#endif
  } else {
    // the scene's size before anything proportional to it is allocated
    const SceneEstimate estimate = estimate_scene(sc_);
    check_scene_estimate(sc_, estimate, opt_.max_memory_bytes);
    st_.threads = static_cast<double>(choose_threads());
    // fail fast on a boundary that cannot be built (e.g. a membrane not compiled in)
    dem_.bottom_z = 0;
    dem_.top_z = sc_.height;
    (void)make_boundary();
    generate();
    boundary_ = make_container();
    limit_ = critical_timestep(sc_, rmin_, mmin_, nullptr);
    if (sc_.timestep > 0) {
      if (sc_.timestep > limit_.critical)
        throw InputError(sc_.location("numerics.timestep"), "numerics.timestep = " + fmt(sc_.timestep) +
                                                                " s: above the critical timestep " + fmt(limit_.critical) +
                                                                " s set by " + limit_.pair);
      dt_ = sc_.timestep;
    } else {
      dt_ = sc_.timestep_safety * limit_.critical;
    }
    st_.stage = static_cast<double>(Stage::generation);
    st_.dt = dt_;
    // after the last check of the scene, so that a refused scene prints its one error line
    if (!opt_.quiet) std::cerr << sc_.source << ": " << estimate.describe() << "\n";
    RunWriterOptions wo;
    wo.overwrite = opt_.overwrite;
    writer_ = std::make_unique<RunWriter>(opt_.output, meta(), wo);
    dem_.compute_forces(dt_, true);
    boundary_->compute_forces(GrainsRef{dem_.position, dem_.velocity, dem_.radius, dem_.force}, platens());
    write_frame();
  }
  speed_limit_ = 0.05 * rmin_ * sc_.placement_scale / dt_;
  if (sc_.lateral_model != "rigid_servo_cylinder" && !opt_.resume) {
    // A grain of radius r pressed into the membrane by p over its cross-section pi r^2:
    // Hertz gives delta / r = (3 pi p / (4 E*))^(2/3), the same for every grain size.
    // Near 1 the grain passes through the membrane (measured: escapes at 1.2 and 1.3, none at 0.36).
    const ContactMaterial& g = sc_.grain_grain;
    const ContactMaterial& m = sc_.grain_membrane;
    const double e_star = effective_youngs(g.youngs_modulus, g.poisson_ratio, m.youngs_modulus, m.poisson_ratio);
    const double ratio = std::pow(3 * M_PI * sc_.confining_pressure / (4 * e_star), 2.0 / 3.0);
    sum_.membrane_overlap_ratio = ratio;
    if (ratio > 0.5) {
      const std::string w = "grain-membrane contact: under p = " + fmt(sc_.confining_pressure) +
                            " Pa the Hertz overlap of a grain pressed into the membrane is about " + fmt(100 * ratio, 3) +
                            " % of its radius (E* = " + fmt(e_star) +
                            " Pa); grains may be squeezed through. Raise materials.grain_membrane.youngs_modulus";
      sum_.warnings.push_back(w);
      if (!opt_.quiet) std::cerr << "warning: " << w << "\n";
    }
  }
  sum_.grains = dem_.size();
  sum_.threads = static_cast<int>(st_.threads);
  sum_.timestep = dt_;
  sum_.critical_timestep = limit_.critical;
  sum_.critical_pair = limit_.pair;
  const double f0 = sc_.placement_scale;
  auto limit_hit = [&] { return opt_.max_steps >= 0 && st_.step >= static_cast<double>(opt_.max_steps); };
  auto periodic_output = [&] { return static_cast<std::int64_t>(st_.stage_step + 1) % sc_.output_every_steps == 0; };
  auto check_step = [&] { return static_cast<std::int64_t>(st_.stage_step + 1) % sc_.check_every == 0; };

  // 1. generation: growth, then relaxation (frictionless grains, extra local damping)
  if (st_.stage == static_cast<double>(Stage::generation)) {
    DemSystem::Config c = dem_.config();
    const double mu = c.grain_grain.friction, alpha = c.local_damping;
    c.grain_grain.friction = 0;
    c.local_damping = std::max(alpha, 0.3);
    dem_.set_config(c);
    double grown_since = 0, last_factor = -1;
    while (!limit_hit()) {
      double fac = std::min(1.0, f0 + (1 - f0) * (st_.stage_step + 1) / static_cast<double>(sc_.growth_steps));
      if (st_.growth_done != 0) fac = 1;  // growth stopped (jammed): final_radius_ holds the sizes reached
      if (fac != last_factor) {
        if (last_factor > 0) grown_since += (fac - last_factor) * final_radius_.maxCoeff();
        dem_.set_radii(final_radius_ * fac);
        last_factor = fac;
        if (grown_since > 0.25 * sc_.skin) { dem_.request_rebuild(); grown_since = 0; }
      }
      const bool jam_check = st_.growth_done == 0 && fac < 1 && check_step() && st_.stage_step > 0;
      if (jam_check && 2.0 * static_cast<double>(dem_.contact_count()) / static_cast<double>(dem_.size()) >= 4) {
        // jammed before e0: the packing carries more than p already, growing further only
        // builds overlaps. Stop here, keep the sizes reached (masses follow the density).
        std::map<std::string, double> diag;
        boundary_->diagnostics(diag);
        const double r = boundary_->mean_radius(), a = M_PI * r * r;
        const double sig = (2 * diag["wall_pressure"] + (dem_.top_force.z() - dem_.bottom_force.z()) / (2 * a)) / 3;
        if (sig > sc_.confining_pressure) {
          final_radius_ *= fac;
          Eigen::VectorXd m(final_radius_.size());
          const double rho = sc_.density * sc_.mass_scaling;
          for (Eigen::Index i = 0; i < m.size(); ++i) m[i] = rho * 4.0 / 3.0 * M_PI * std::pow(final_radius_[i], 3);
          dem_.set_masses(m);
          st_.growth_done = 1;
          rmin_ = final_radius_.minCoeff();
          mmin_ = m.minCoeff();
          limit_ = critical_timestep(sc_, rmin_, mmin_, nullptr);
          if (sc_.timestep == 0) dt_ = st_.dt = sc_.timestep_safety * limit_.critical;
          speed_limit_ = 0.05 * rmin_ / dt_;
          const double vs = (4.0 / 3.0 * M_PI * final_radius_.array().cube()).sum();
          const std::string w = "generation: jammed at mean stress " + fmt(sig) + " Pa > p before e0 = " + fmt(sc_.void_ratio) +
                                "; growth stopped at void ratio " + fmt(M_PI * sc_.diameter * sc_.diameter / 4 * sc_.height / vs - 1) +
                                " (radius factor " + fmt(fac) + ")";
          sum_.warnings.push_back(w);
          if (!opt_.quiet) std::cerr << "\nwarning: " << w << "\n";
          continue;
        }
      }
      const bool grown = st_.growth_done != 0 || st_.stage_step + 1 >= static_cast<double>(sc_.growth_steps);
      // record on every check step: the jam test needs the contact count
      const bool check = grown && check_step(), out = periodic_output();
      step(out || check_step());
      if (check && unbalanced_ratio() < sc_.equilibrium_tolerance) break;
      if (st_.stage_step > static_cast<double>(sc_.growth_steps + sc_.max_consolidation_steps))
        throw SimulationError(static_cast<std::int64_t>(st_.step), -1,
                              "generation: no equilibrium after " + fmt(st_.stage_step, 12) + " steps (unbalanced ratio " +
                                  fmt(unbalanced_ratio()) + "); raise loading.max_consolidation_steps or the void ratio");
      if (out) write_frame();
      progress(std::min(1.0, st_.stage_step / static_cast<double>(sc_.growth_steps)), 0);
    }
    c.grain_grain.friction = mu;
    c.local_damping = alpha;
    dem_.set_config(c);
    if (!limit_hit()) {
      st_.stage = static_cast<double>(Stage::consolidation);
      st_.stage_step = 0;
      st_.stage_time = 0;
      const bool membrane = sc_.lateral_model != "rigid_servo_cylinder";
      st_.boundary_kind = membrane ? 2 : 1;
      {
        // the ramp starts at the stress the packing already carries (capped at p), so that a
        // membrane is not asked to hold a pre-stressed packing at zero pressure
        std::map<std::string, double> diag;
        boundary_->diagnostics(diag);
        const double r = boundary_->mean_radius(), a = M_PI * r * r;
        const double sig = (2 * diag["wall_pressure"] + (dem_.top_force.z() - dem_.bottom_force.z()) / (2 * a)) / 3;
        st_.ramp_from = std::clamp(sig, 0.0, sc_.confining_pressure);
      }
      // the energy budget starts here: the growth did work on the grains that is not tracked
      st_.platen_work = 0;
      dem_.set_dissipated_energy(0);
      boundary_ = membrane ? make_container(true) : make_boundary();
      limit_ = critical_timestep(sc_, rmin_, mmin_, boundary_.get());
      if (limit_.critical < dt_)
        throw InputError(sc_.location("lateral.model"), "lateral.model = " + sc_.lateral_model + ": the boundary's critical timestep " +
                                                            fmt(limit_.critical) + " s is below dt = " + fmt(dt_) + " s (set by " + limit_.pair + ")");
      boundary_->set_pressure(0);
    }
  }
  // 2. consolidation: ramp p on the boundary and the top platen, bottom fixed
  if (st_.stage == static_cast<double>(Stage::consolidation)) {
    dem_.bottom_velocity = 0;
    while (!limit_hit()) {
      boundary_->set_pressure(pressure_now());
      const bool check = st_.stage_time >= sc_.ramp_time && check_step(), out = periodic_output();
      step(out || check);
      if (check) {
        const double p = sc_.confining_pressure, r = boundary_->mean_radius();
        const double sig_top = (dem_.top_force.z() + boundary_->platen_force_z(1)) / (M_PI * r * r);
        std::map<std::string, double> diag;
        boundary_->diagnostics(diag);
        const double pw = diag.count("wall_pressure") ? diag["wall_pressure"] : p;
        const double ep = std::abs(pw - p) / p, et = std::abs(sig_top - p) / p;
        if (ep < sc_.pressure_tolerance && et < sc_.pressure_tolerance && unbalanced_ratio() < sc_.equilibrium_tolerance &&
            st_.boundary_kind == 2) {
          // consolidated in the servo cylinder: put the membrane on at this radius, at p
          st_.membrane_radius = boundary_->mean_radius();
          st_.boundary_kind = 1;
          boundary_ = make_boundary();
          limit_ = critical_timestep(sc_, rmin_, mmin_, boundary_.get());
          if (limit_.critical < dt_)
            throw InputError(sc_.location("lateral.model"), "lateral.model = " + sc_.lateral_model +
                                                                ": the boundary's critical timestep " + fmt(limit_.critical) +
                                                                " s is below dt = " + fmt(dt_) + " s (set by " + limit_.pair + ")");
          boundary_->set_pressure(sc_.confining_pressure);
          dem_.request_rebuild();
          continue;
        }
        if (ep < sc_.pressure_tolerance && et < sc_.pressure_tolerance && unbalanced_ratio() < sc_.equilibrium_tolerance &&
            resultant_ratio() < sc_.resultant_tolerance) {
          sum_.consolidated_pressure_error = ep;
          sum_.consolidated_top_stress_error = et;
          break;
        }
      }
      if (st_.stage_step > static_cast<double>(sc_.max_consolidation_steps))
        throw SimulationError(static_cast<std::int64_t>(st_.step), -1,
                              "consolidation: no equilibrium at p within loading.max_consolidation_steps = " +
                                  std::to_string(sc_.max_consolidation_steps) + " (unbalanced ratio " + fmt(unbalanced_ratio()) +
                                  ", resultant ratio " + fmt(resultant_ratio()) + "; loosen loading.equilibrium_tolerance / "
                                  "loading.resultant_tolerance or raise the damping)");
      if (out) write_frame();
      progress(std::min(1.0, st_.stage_time / sc_.ramp_time), 0);
    }
    if (!limit_hit()) {
      st_.stage = static_cast<double>(Stage::shear);
      st_.stage_step = 0;
      st_.stage_time = 0;
      st_.shear_h0 = dem_.top_z - dem_.bottom_z;
      st_.next_strain = sc_.output_every_strain;
      dem_.top_velocity = 0;
      dem_.bottom_velocity = sc_.shear_velocity;
      write_frame();  // the consolidated state, first frame of the shear
    }
  }
  // 3. shear: bottom platen up at constant speed, top fixed
  if (st_.stage == static_cast<double>(Stage::shear)) {
    dem_.top_velocity = 0;
    dem_.bottom_velocity = sc_.shear_velocity;
    boundary_->set_pressure(sc_.confining_pressure);
    const double h0 = st_.shear_h0;
    while (!limit_hit()) {
      // eps after this step's drift is known in advance: platens move at constant speed
      const double eps_next = 1 - (dem_.top_z - dem_.bottom_z - sc_.shear_velocity * dt_) / h0;
      const bool by_strain = sc_.output_every_strain > 0 && eps_next >= st_.next_strain;
      const bool last = eps_next >= sc_.target_axial_strain;
      const bool out = by_strain || last || (sc_.output_every_strain == 0 && periodic_output());
      step(out);
      const double eps = 1 - (dem_.top_z - dem_.bottom_z) / h0;
      if (out) {
        while (sc_.output_every_strain > 0 && st_.next_strain <= eps) st_.next_strain += sc_.output_every_strain;
        write_frame();
      }
      progress(eps / sc_.target_axial_strain, eps);
      sum_.final_axial_strain = eps;
      if (last) {
        sum_.finished = true;
        break;
      }
    }
  }
  if (draw_) std::fprintf(stderr, "\n");
  sum_.steps = static_cast<std::int64_t>(st_.step);
  sum_.steps_this_call = steps_call_;
  sum_.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  sum_.particle_steps_per_second = sum_.wall_seconds > 0 ? static_cast<double>(steps_call_) * static_cast<double>(dem_.size()) / sum_.wall_seconds : 0;
  if (sum_.finished) writer_->finish();
  return sum_;
}

}  // namespace

RunSummary run_simulation(const Scene& scene, const SimulationOptions& options) {
  Simulation s(scene, options);
  return s.run();
}

}  // namespace tx::sim
