#include "sim/driver/simulation.hpp"
#include "sim/scene_estimate.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>

#include "core/error.hpp"
#include "sim/rigid_cylinder.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace tx::sim::driver {

std::string fmt(double v, int prec) {
  std::ostringstream o;
  o.precision(prec);
  o << v;
  return o.str();
}

namespace {

constexpr double kInertialLimit = 1e-3;

/// OMP_NUM_THREADS as a count (its first entry, as OpenMP reads a nested list); 0 if unset.
int omp_num_threads_env() {
  const char* v = std::getenv("OMP_NUM_THREADS");
  if (v == nullptr || *v == 0) return 0;
  char* end = nullptr;
  const long n = std::strtol(v, &end, 10);
  if (end == v || n < 1 || n > 1024 || (*end != 0 && *end != ','))
    throw InputError("OMP_NUM_THREADS",
                     std::string("OMP_NUM_THREADS = '") + v + "': not a thread count 1..1024 (unset it for all cores)");
  return static_cast<int>(n);
}

int cores() {
#ifdef _OPENMP
  return omp_get_num_procs();
#else
  return 1;
#endif
}

void set_threads(int t) {
#ifdef _OPENMP
  omp_set_num_threads(t);
#else
  (void)t;
#endif
}

std::string canonical_text(const Scene& s) {
  std::string out;
  for (const auto& [k, v] : s.canonical) out += k + " = " + v + "\n";
  return out;
}

/// The first difference between the canonical scene a run was started with and `s`, as
/// "key = old, now key = new"; empty if they agree. A key the run's text lacks (added to the
/// schema since) agrees when it is at its default, as that run ran with it.
std::string canonical_difference(const std::string& started, const Scene& s) {
  std::map<std::string, std::string> old;
  std::istringstream in(started);
  for (std::string line; std::getline(in, line);)
    if (const std::size_t eq = line.find(" = "); eq != std::string::npos) old[line.substr(0, eq)] = line.substr(eq + 3);
  for (const auto& [k, v] : s.canonical) {
    const auto it = old.find(k);
    if (it != old.end() && it->second != v) return k + " = " + it->second + ", now " + k + " = " + v;
    if (it == old.end() && canonical_default(k) != v)
      return "no " + k + " (a key added since: its default " + canonical_default(k).value_or("none") + "), now " + k +
             " = " + v;
  }
  for (const auto& [k, v] : old)
    if (!s.canonical.count(k)) return k + " = " + v + ", now no such key";
  return "";
}

}  // namespace

// --- boundaries and grain system ---------------------------------------------------------

Simulation::Simulation(const Scene& s, const SimulationOptions& o)
    : scene(s), lateral(lateral_boundary_model(s.lateral_model, s.location("lateral.model"))), options(o) {}

contact::ContactLaw Simulation::contact_law(const ContactMaterial& other) const {
  return scene_contact_law(scene, other);
}

std::unique_ptr<LateralBoundary> Simulation::make_container(bool servo) const {
  // A rigid cylinder of the platen material: fixed (servo off) while the grains are generated;
  // servo-controlled while a membrane scene consolidates, because a soft membrane cannot take
  // over a packing that is not yet in equilibrium at p (it is blown out and grains escape).
  // The membrane is then put on at the consolidated radius, like a lab membrane whose
  // reference is the diameter after consolidation D_c.
  RigidCylinderParams p;
  p.radius = scene.diameter / 2;
  p.servo_gain = scene.wall_servo_gain;
  p.max_velocity = servo ? scene.wall_max_velocity : 0;
  return std::make_unique<RigidServoCylinder>(p, contact_law(scene.grain_platen));
}

std::unique_ptr<LateralBoundary> Simulation::make_boundary() const {
  const double r = state.consolidation.membrane_radius;
  const double zb = state.consolidation.membrane_bottom_z, zt = state.consolidation.membrane_top_z;
  const bool put_on = std::isfinite(zb) && std::isfinite(zt);  // the faces it was put on at
  const BoundarySetup setup{
      scene, MembraneGeometry{r > 0 ? r : scene.diameter / 2, put_on ? zb : dem.bottom_z, put_on ? zt : dem.top_z},
      contact_law(scene.grain_membrane)};
  try {
    return lateral.make(setup);
  } catch (const ParameterError& e) {
    // a model's parameter: at the line the scene gave it (or the file, for a default)
    throw InputError(scene.location(e.key()), e.message() + " (lateral.model = " + scene.lateral_model + ")");
  } catch (const std::logic_error& e) {
    throw InputError(scene.location("lateral.model"), "lateral.model = " + scene.lateral_model + ": " + e.what());
  }
}

void Simulation::install_boundary(BoundaryPhase phase) {
  state.boundary = phase;
  boundary = phase == BoundaryPhase::scene_boundary ? make_boundary()
                                                    : make_container(phase == BoundaryPhase::consolidation_cylinder);
  limit = critical_timestep(scene, rmin, mmin, boundary.get());
  if (limit.critical < dt)
    throw InputError(scene.location("lateral.model"),
                     "lateral.model = " + scene.lateral_model + ": the boundary's critical timestep " +
                         fmt(limit.critical) + " s is below dt = " + fmt(dt) + " s (set by " + limit.pair + ")");
}

void Simulation::setup_dem() {
  DemSystem::Config c;
  c.grain_grain = contact_law(scene.grain_grain);
  c.grain_platen = contact_law(scene.grain_platen);
  c.local_damping = scene.local_damping;
  c.skin = scene.skin;
  dem.set_config(c);
  rmin = final_radius.minCoeff();
  mmin = dem.mass.minCoeff();
}

double Simulation::pressure_now() const {
  if (state.stage == Stage::consolidation) return ramp_pressure(*this);
  if (state.stage == Stage::shear) return scene.confining_pressure;
  return 0;
}

double Simulation::mean_boundary_stress() const {
  const double r = boundary->mean_radius(), a = M_PI * r * r;
  return (2 * boundary->lateral_stress() + (dem.top_force.z() - dem.bottom_force.z()) / (2 * a)) / 3;
}

double Simulation::void_ratio() const {
  const double r = boundary->mean_radius();
  const double vs = (4.0 / 3.0 * M_PI * dem.radius.array().cube()).sum();
  return M_PI * r * r * (dem.top_z - dem.bottom_z) / vs - 1;
}

void Simulation::begin_stage(Stage stage) {
  state.stage = stage;
  state.stage_step = 0;
  state.stage_time = 0;
}

// --- the step -------------------------------------------------------------------------------

void Simulation::step(bool record) {
  dem.kick_drift(dt);
  dem.move_platens(dt);
  boundary->advance_positions(dt, platens());
  dem.compute_forces(dt, record);
  boundary->compute_forces(GrainsRef{dem.position, dem.velocity, dem.radius, dem.force}, platens());
  dem.kick(dt);
  boundary->advance_velocities(dt);
  // work of the platens on the system (grains and boundary)
  const double fb = dem.bottom_force.z() + boundary->platen_force_z(0);
  const double ft = dem.top_force.z() + boundary->platen_force_z(1);
  state.platen_work += -(fb * dem.bottom_velocity + ft * dem.top_velocity) * dt;
  if (state.stage == Stage::consolidation) servo_top_platen(*this, ft);
  state.step += 1;
  state.stage_step += 1;
  state.time += dt;
  state.stage_time += dt;
  ++steps_call_;
  guard();
}

void Simulation::guard() {
  if (!(dem.max_speed() <= speed_limit))  // the message is built only on failure
    check_stability(dem, state.step, dt, speed_limit,
                    "timestep too large for the contact stiffness (dt = " + fmt(dt) + " s, critical " +
                        fmt(limit.critical) + " s set by " + limit.pair +
                        "), or grains starting with large overlaps, or a boundary pushing too fast");
  if (state.step % scene.check_every != 0) return;
  const double rb = boundary->mean_radius(), dmax = 2 * final_radius.maxCoeff();
  for (Eigen::Index i = 0; i < dem.position.cols(); ++i) {
    const double x = dem.position(0, i), y = dem.position(1, i), z = dem.position(2, i);
    const double rxy = std::sqrt(x * x + y * y);
    if (z < dem.bottom_z - dmax || z > dem.top_z + dmax || rxy > 1.5 * rb + dmax) {
      // A soft membrane under a high pressure: the Hertz overlap of a grain pressed into the
      // membrane (E_m) approaches the grain radius, and grains are squeezed through.
      const double ratio = lateral.membrane ? scene.confining_pressure / scene.membrane.youngs_modulus : 0;
      const std::string soft =
          ratio > 0.2 ? "; the confining pressure is " + fmt(ratio) +
                            " x the membrane's E_m, beyond the range of the grain-membrane Hertz contact "
                            "(use a stiffer grain-membrane contact, materials.grain_membrane.youngs_modulus, "
                            "a stiffer membrane or a lower pressure)"
                      : "";
      throw SimulationError(state.step, i,
                            "step " + fmt(static_cast<double>(state.step), 12) + ": grain " + std::to_string(i) +
                                " left the sample at (" + fmt(x) + ", " + fmt(y) + ", " + fmt(z) + ") m (platens at " +
                                fmt(dem.bottom_z) + ", " + fmt(dem.top_z) + " m, lateral radius " + fmt(rb) +
                                " m); likely cause: a gap or hole in the lateral boundary '" +
                                std::string(boundary->name()) + "', or a timestep too large for the boundary contact" +
                                soft);
    }
  }
}

double Simulation::unbalanced_ratio() const {
  const double fc = dem.mean_contact_force();
  if (fc <= 0) return 1;
  double s = 0;
  for (Eigen::Index i = 0; i < dem.force.cols(); ++i) s += dem.force.col(i).norm();
  return s / static_cast<double>(dem.force.cols()) / fc;
}

double Simulation::resultant_ratio() const {
  // |sum F_res (x) x| / V of the grains and, separately, of the boundary's nodes: the static
  // closure residuals of Eqs. 4 and 6 the analysis quotes, in the frame's own coordinates
  const double p = scene.confining_pressure, r = boundary->mean_radius();
  const double v = M_PI * r * r * (dem.top_z - dem.bottom_z);
  if (!(p > 0) || !(v > 0)) return 0;
  // largest component, as the analysis' residual norm (a sideways rocking of the sample on
  // its membrane shows in the off-diagonal terms only)
  auto ratio = [&](const Eigen::Matrix3d& m) { return m.cwiseAbs().maxCoeff() / v / p; };
  double out = ratio(dem.force * dem.position.transpose());
  Frame f;
  boundary->record(f);
  if (f.membrane_resultant && f.membrane)
    out = std::max(out, ratio(*f.membrane_resultant * f.membrane->node_position.transpose()));
  return out;
}

// --- frames ---------------------------------------------------------------------------------

RunMeta Simulation::meta() const {
  RunMeta m;
  m.name = scene.name;
  m.producer = "triaxkit";
  m.producer_version = "0.1.0";
  m.scene_text = scene.text;
  m.lateral_boundary = lateral.run_name;
  m.initial_height = scene.height;
  m.initial_diameter = scene.diameter;
  m.confining_pressure = scene.confining_pressure;
  m.timestep = dt;
  if (lateral.membrane)
    m.membrane = MembraneParams{scene.membrane.model, scene.membrane.youngs_modulus, scene.membrane.poisson_ratio,
                                scene.membrane.thickness};
  m.provenance["scene_source"] = scene.source;
  m.provenance["scene_canonical"] = canonical_text(scene);
  m.provenance["grains"] = std::to_string(dem.size());
  m.provenance["seed"] = std::to_string(scene.seed);
  m.provenance["threads"] = std::to_string(state.threads);
  m.provenance["critical_timestep"] = fmt(limit.critical, 10);
  m.provenance["critical_pair"] = limit.pair;
  m.provenance["mass_scaling"] = fmt(scene.mass_scaling);
  m.provenance["psd"] =
      "linear mass-passing curve, d_min " + fmt(2 * rmin) + " m, d_max " + fmt(2 * final_radius.maxCoeff()) + " m";
  m.provenance["h0_note"] =
      "initial_height is the generation height; strains of the shear use the height at its start (frame scalar "
      "shear_h0)";
  return m;
}

Frame Simulation::make_frame() {
  Frame f;
  f.step = state.step;
  f.time = state.time;
  f.stage = state.stage;
  const Eigen::Index n = dem.position.cols();
  f.grains.position = dem.position;
  f.grains.velocity = dem.velocity;
  f.grains.angular_velocity = dem.angular_velocity;
  f.grains.radius = dem.radius;
  f.grains.mass = dem.mass;
  f.grains.id.resize(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) f.grains.id[static_cast<std::size_t>(i)] = i;
  PlatenState p;
  p.bottom_z = dem.bottom_z;
  p.top_z = dem.top_z;
  p.bottom_velocity = dem.bottom_velocity;
  p.top_velocity = dem.top_velocity;
  p.bottom_force = dem.bottom_force + Eigen::Vector3d(0, 0, boundary->platen_force_z(0));
  p.top_force = dem.top_force + Eigen::Vector3d(0, 0, boundary->platen_force_z(1));
  f.platens = p;
  dem.platen_grain_forces(f.groups[ForceGroup::platen_grain]);
  dem.grain_grain_forces(f.groups[ForceGroup::grain_grain]);
  boundary->record(f);
  f.grain_resultant = dem.force;
  if (f.stage != Stage::generation) {  // no budget while the grains grow (their growth does untracked work)
    EnergyBudget e;
    e.boundary_work = state.platen_work + boundary->fluid_work();
    e.elastic = dem.elastic_energy() + boundary->elastic_energy();
    e.kinetic = dem.kinetic_energy() + boundary->kinetic_energy();
    e.dissipated = dem.dissipated_energy() + boundary->dissipated_energy();
    f.energy = e;
  }
  const double h = dem.top_z - dem.bottom_z;
  const double rho = scene.density * scene.mass_scaling;
  const double rate = std::abs(dem.bottom_velocity - dem.top_velocity) / h;
  const double p_ref = std::max(pressure_now(), 1e-12);
  const double inertial = rate * scene.d50 * std::sqrt(rho / p_ref);
  f.scalars["inertial_number"] = inertial;
  f.scalars["unbalanced_ratio"] = unbalanced_ratio();
  f.scalars["dt"] = dt;
  f.scalars["confining_pressure"] = pressure_now();
  f.scalars["lateral_mean_radius"] = boundary->mean_radius();
  f.scalars["void_ratio"] = void_ratio();
  f.scalars["coordination"] = 2.0 * static_cast<double>(dem.contact_count()) / static_cast<double>(n);
  if (state.shear.h0 > 0) {
    f.scalars["shear_h0"] = state.shear.h0;
    f.scalars["axial_strain"] = 1 - h / state.shear.h0;
  }
  boundary->diagnostics(f.scalars);
  if (f.stage == Stage::shear) {
    summary.max_inertial_number = std::max(summary.max_inertial_number, inertial);
    if (inertial > kInertialLimit) {
      const std::string w = "step " + std::to_string(f.step) + ": inertial number I = " + fmt(inertial) +
                            " > 1e-3: the shear is not quasi-static (lower loading.shear_velocity)";
      if (summary.warnings.size() < 20) summary.warnings.push_back(w);
      if (!options.quiet) std::cerr << "\nwarning: " << w << "\n";
    }
  }
  // restart state
  dem.save_restart(f.restart);
  std::map<std::string, Eigen::MatrixXd> b;
  boundary->save_restart(b);
  for (auto& [k, v] : b) f.restart["boundary_" + k] = v;
  f.restart["final_radius"] = final_radius.transpose();
  state.frames += 1;
  state.save(f.restart_attributes);
  if (generation && f.stage == Stage::generation) generation->save(f.restart_attributes);
  return f;
}

void Simulation::write_frame() {
  Frame f = make_frame();
  writer_->append(f);
  ++summary.frames;
  // rebuild now, so that a run resumed from this frame follows the same arithmetic
  dem.rebuild_now();
  if (options.on_frame) options.on_frame(writer_->frame_count());
}

void Simulation::restore(const Frame& f) {
  const std::string where = options.output.string() + ".partial";
  auto get = [&](const std::string& k) -> const Eigen::MatrixXd& {
    auto it = f.restart.find(k);
    if (it == f.restart.end()) throw InputError(where, "resume: frame has no restart/" + k);
    return it->second;
  };
  state.load(f, where);
  final_radius = get("final_radius").transpose();
  dem.set_grains(f.grains.position, final_radius, f.grains.mass);
  setup_dem();
  dem.set_radii(f.grains.radius);
  dem.velocity = f.grains.velocity;
  dem.angular_velocity = f.grains.angular_velocity;
  dem.force = *f.grain_resultant;
  dem.bottom_z = f.platens->bottom_z;
  dem.top_z = f.platens->top_z;
  dem.bottom_velocity = f.platens->bottom_velocity;
  dem.top_velocity = f.platens->top_velocity;
  dem.load_restart(f.restart);  // torques, springs, dissipation; rebuilds the list
  std::map<std::string, Eigen::MatrixXd> b;
  for (const auto& [k, v] : f.restart)
    if (k.rfind("boundary_", 0) == 0) b[k.substr(9)] = v;
  boundary = state.boundary == BoundaryPhase::generation_container     ? make_container()
             : state.boundary == BoundaryPhase::consolidation_cylinder ? make_container(true)
                                                                       : make_boundary();
  boundary->load_restart(b);
  if (state.stage == Stage::generation) {
    generation = std::make_unique<GenerationControl>(GenerationSettings::from_scene(scene));
    // a run written before the controller: only the growth factor and whether it stopped
    if (!generation->load(f.restart_attributes, where))
      generation->restore_legacy(f.grains.radius[0] / final_radius[0], state.generation.growth_stopped);
  }
}

void Simulation::warn(const std::string& w, bool newline) {
  summary.warnings.push_back(w);
  if (!options.quiet) std::cerr << (newline ? "\nwarning: " : "warning: ") << w << "\n";
}

void Simulation::progress(double fraction, double eps) {
  const auto now = std::chrono::steady_clock::now();
  const bool new_stage = !draw_ && !options.quiet && state.stage != line_stage_;
  if (!new_stage && now - last_draw_ < std::chrono::milliseconds(500)) return;
  last_draw_ = now;
  // step rate over the current window, restarted every 10 s (the first from the start of this call)
  const double window = std::chrono::duration<double>(now - rate_t_).count();
  if (window >= 0.5 && steps_call_ > rate_steps_) step_rate_ = static_cast<double>(steps_call_ - rate_steps_) / window;
  if (window >= 10) {
    rate_t_ = now;
    rate_steps_ = steps_call_;
  }
  Progress p;
  p.stage = state.stage;
  p.step = state.step;
  p.fraction = std::clamp(fraction, 0.0, 1.0);
  p.axial_strain = eps;
  const double el = std::chrono::duration<double>(now - t0_).count();
  // Time left from the steps left at the measured step rate: exact in the shear (its length
  // is the strain target over the speed); before it, a lower bound (the rest of the ramp and
  // the shear; the generation's and the equilibrium's lengths are not known in advance).
  const double h = dem.top_z - dem.bottom_z;
  const double h0 = state.shear.h0 > 0 ? state.shear.h0 : h;
  const double shear_left = std::max(0.0, (scene.target_axial_strain - eps) * h0 / scene.shear_velocity / dt);
  double steps_left = shear_left;
  if (state.stage == Stage::consolidation) steps_left += std::max(0.0, (scene.ramp_time - state.stage_time) / dt);
  const bool exact = state.stage == Stage::shear;
  p.eta_seconds = step_rate_ > 0 ? steps_left / step_rate_ : -1;
  if (options.progress) options.progress(p);
  const std::string eta =
      p.eta_seconds < 0 ? ""
                        : (exact ? "ETA " : "ETA >= ") + std::to_string(static_cast<long long>(p.eta_seconds)) + " s";
  if (draw_) {
    const int w = 30, full = static_cast<int>(p.fraction * w);
    std::string bar(static_cast<std::size_t>(full), '#');
    bar.resize(w, '-');
    std::fprintf(stderr, "\r%-13s [%s] %5.1f%% step %lld eps_a %.2f%% %s   ", std::string(stage_name(p.stage)).c_str(),
                 bar.c_str(), 100 * p.fraction, static_cast<long long>(p.step), 100 * eps, eta.c_str());
    std::fflush(stderr);
  } else if (!options.quiet &&
             (new_stage || now - last_line_ >= std::chrono::duration<double>(options.progress_line_seconds))) {
    // a log file gets a line every progress_line_seconds (29 s, so at most 30 s apart): enough to tell slow from hung
    const double interval = std::chrono::duration<double>(now - last_line_).count();
    const double rate =
        interval > 0 ? static_cast<double>(steps_call_ - line_steps_) * static_cast<double>(dem.size()) / interval : 0;
    last_line_ = now;
    line_steps_ = steps_call_;
    line_stage_ = state.stage;
    std::string inertial;
    if (state.stage == Stage::shear) inertial = " I_max " + fmt(summary.max_inertial_number, 2);
    std::fprintf(stderr,
                 "progress: %s step %lld (%.1f %% of the stage) t %.4g s eps_a %.3f %% rate %.3g particle-steps/s "
                 "elapsed %.0f s%s%s "
                 "void ratio %.4f mean stress %.3g Pa%s\n",
                 std::string(stage_name(p.stage)).c_str(), static_cast<long long>(p.step), 100 * p.fraction, state.time,
                 100 * eps, rate, el, eta.empty() ? "" : " ", eta.c_str(), void_ratio(), mean_boundary_stress(),
                 inertial.c_str());
    std::fflush(stderr);
  }
}

double Simulation::elapsed_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

int Simulation::choose_threads() {
  // All cores unless the user says otherwise, as LAMMPS and LIGGGHTS users expect. No
  // reduction for a busy machine: one sample of the load at start fixed a multi-hour run at
  // one thread (issue 22); a user sharing the machine gives --threads.
  int t = 0;
  if (options.threads > 0) {
    t = options.threads;
    threads_source_ = "--threads";
  } else if (scene.threads > 0) {
    t = static_cast<int>(scene.threads);
    threads_source_ = "numerics.threads";
  } else if (const int env = omp_num_threads_env(); env > 0) {
    t = env;
    threads_source_ = "OMP_NUM_THREADS";
  } else {
    t = cores();
    threads_source_ = "all cores";
  }
#ifndef _OPENMP
  t = 1;
  threads_source_ = "built without OpenMP";
#endif
  set_threads(t);
  return t;
}

void Simulation::resume_threads() {
  const int stored = state.threads;
  if (options.threads > 0 && options.threads != stored) {
    state.threads = options.threads;
    threads_source_ = "--threads";
    threads_note_ = "; the run was started with " + std::to_string(stored) +
                    ": the force sums change order, so the continuation agrees with an uninterrupted run to round-off, "
                    "not bit for bit";
  } else {
    threads_source_ = "kept from the run's start: the same arithmetic";
  }
#ifndef _OPENMP
  state.threads = 1;
#endif
  set_threads(state.threads);
}

// --- the run --------------------------------------------------------------------------------

void Simulation::resume() {
  const std::filesystem::path partial = options.output.string() + ".partial";
  {
    RunReader reader(partial);
    if (reader.frame_count() == 0) throw InputError(partial.string(), "resume: the run has no complete frame");
    if (reader.meta().scene_text != scene.text)
      throw InputError(scene.source, "resume: the scene differs from the one the run was started with");
    // --set overrides are not in the scene text: compare every resolved value
    const auto& prov = reader.meta().provenance;
    if (auto it = prov.find("scene_canonical"); it != prov.end() && it->second != canonical_text(scene)) {
      const std::string diff = canonical_difference(it->second, scene);
      if (!diff.empty())
        throw InputError(scene.source, "resume: the run was started with " + diff +
                                           " (give the same --set overrides as the first call)");
    }
    Frame last = reader.frame(reader.frame_count() - 1);
    summary.frames = reader.frame_count();
    restore(last);
    dt = state.dt;
    limit = critical_timestep(scene, rmin, mmin,
                              state.boundary == BoundaryPhase::generation_container ? nullptr : boundary.get());
  }  // the reader closes the file before the writer reopens it
  writer_ = RunWriter::resume(options.output);
  resume_threads();
}

void Simulation::start() {
  // the scene's size before anything proportional to it is allocated
  const SceneEstimate estimate = estimate_scene(scene);
  check_scene_estimate(scene, estimate, options.max_memory_bytes);
  state.threads = choose_threads();
  // fail fast on a boundary that cannot be built (e.g. a membrane not compiled in)
  dem.bottom_z = 0;
  dem.top_z = scene.height;
  (void)make_boundary();
  place_grains(*this);
  boundary = make_container();
  limit = critical_timestep(scene, rmin, mmin, nullptr);
  if (scene.timestep > 0) {
    if (scene.timestep > limit.critical)
      throw InputError(scene.location("numerics.timestep"), "numerics.timestep = " + fmt(scene.timestep) +
                                                                " s: above the critical timestep " +
                                                                fmt(limit.critical) + " s set by " + limit.pair);
    dt = scene.timestep;
  } else {
    dt = scene.timestep_safety * limit.critical;
  }
  state.stage = Stage::generation;
  state.dt = dt;
  // after the last check of the scene, so that a refused scene prints its one error line
  if (!options.quiet) std::cerr << scene.source << ": " << estimate.describe() << "\n";
  RunWriterOptions wo;
  wo.overwrite = options.overwrite;
  writer_ = std::make_unique<RunWriter>(options.output, meta(), wo);
  dem.compute_forces(dt, true);
  boundary->compute_forces(GrainsRef{dem.position, dem.velocity, dem.radius, dem.force}, platens());
  write_frame();
}

void Simulation::warn_soft_membrane_contact() {
  // A grain of radius r pressed into the membrane by p over its cross-section pi r^2: Hertz
  // gives delta / r = (3 pi p / (4 E*))^(2/3), the same for every grain size (a linear spring:
  // p pi r / k_n, largest for the largest grain). Near 1 the grain passes through the membrane
  // (measured: escapes at 1.2 and 1.3, none at 0.36).
  const double r = final_radius.maxCoeff(), p = scene.confining_pressure;
  std::visit(
      [&](const auto& law) {
        const double ratio = law.overlap_at_force(r, p * M_PI * r * r) / r;
        summary.membrane_overlap_ratio = ratio;
        if (ratio > 0.5)
          warn("grain-membrane contact: under p = " + fmt(p) +
                   " Pa the overlap of a grain pressed into the membrane is about " + fmt(100 * ratio, 3) +
                   " % of its radius (" + law.describe() +
                   "); grains may be squeezed through. Raise materials.grain_membrane." +
                   std::string(law.stiffness_key),
               false);
      },
      contact_law(scene.grain_membrane));
}

RunSummary Simulation::run() {
  t0_ = last_line_ = rate_t_ = std::chrono::steady_clock::now();
  draw_ = !options.quiet && isatty(2);
  if (options.resume)
    resume();
  else
    start();
  speed_limit = 0.05 * rmin * scene.placement_scale / dt;
  if (lateral.membrane && !options.resume) warn_soft_membrane_contact();
  summary.grains = dem.size();
  summary.threads = state.threads;
  summary.threads_source = threads_source_;
  if (!options.quiet)
    std::cerr << "threads: " << state.threads << " (" << threads_source_ << ")" << threads_note_ << "\n";
  if (state.stage == Stage::generation) run_generation(*this);
  if (state.stage == Stage::consolidation) run_consolidation(*this);
  if (state.stage == Stage::shear) run_shear(*this);
  if (draw_) std::fprintf(stderr, "\n");
  // A jammed generation ends with the sizes reached and a smaller dt: report the one run on.
  summary.timestep = dt;
  summary.critical_timestep = limit.critical;
  summary.critical_pair = limit.pair;
  summary.steps = state.step;
  summary.steps_this_call = steps_call_;
  summary.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  summary.particle_steps_per_second =
      summary.wall_seconds > 0
          ? static_cast<double>(steps_call_) * static_cast<double>(dem.size()) / summary.wall_seconds
          : 0;
  if (summary.finished) writer_->finish();
  return summary;
}

}  // namespace tx::sim::driver
