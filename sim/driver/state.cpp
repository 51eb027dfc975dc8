#include "sim/driver/state.hpp"

#include <cmath>

#include "core/error.hpp"

namespace tx::sim::driver {

namespace {

/// One named field of the restart state: its attribute name and how to read/write it.
struct Field {
  const char* name;
  double (*get)(const DriverState&);
  void (*set)(DriverState&, double);
};

// Integers, enums and flags are stored as float64 (exact below 2^53).
const Field kFields[] = {
    {"driver.stage", [](const DriverState& s) { return static_cast<double>(s.stage); },
     [](DriverState& s, double v) { s.stage = static_cast<Stage>(static_cast<int>(v)); }},
    {"driver.step", [](const DriverState& s) { return static_cast<double>(s.step); },
     [](DriverState& s, double v) { s.step = static_cast<std::int64_t>(v); }},
    {"driver.stage_step", [](const DriverState& s) { return static_cast<double>(s.stage_step); },
     [](DriverState& s, double v) { s.stage_step = static_cast<std::int64_t>(v); }},
    {"driver.time", [](const DriverState& s) { return s.time; }, [](DriverState& s, double v) { s.time = v; }},
    {"driver.stage_time", [](const DriverState& s) { return s.stage_time; },
     [](DriverState& s, double v) { s.stage_time = v; }},
    {"driver.platen_work", [](const DriverState& s) { return s.platen_work; },
     [](DriverState& s, double v) { s.platen_work = v; }},
    {"driver.frames", [](const DriverState& s) { return static_cast<double>(s.frames); },
     [](DriverState& s, double v) { s.frames = static_cast<std::int64_t>(v); }},
    {"driver.boundary", [](const DriverState& s) { return static_cast<double>(s.boundary); },
     [](DriverState& s, double v) { s.boundary = static_cast<BoundaryPhase>(static_cast<int>(v)); }},
    {"driver.threads", [](const DriverState& s) { return static_cast<double>(s.threads); },
     [](DriverState& s, double v) { s.threads = static_cast<int>(v); }},
    {"driver.dt", [](const DriverState& s) { return s.dt; }, [](DriverState& s, double v) { s.dt = v; }},
    {"generation.growth_stopped", [](const DriverState& s) { return s.generation.growth_stopped ? 1.0 : 0.0; },
     [](DriverState& s, double v) { s.generation.growth_stopped = v != 0; }},
    {"consolidation.ramp_from", [](const DriverState& s) { return s.consolidation.ramp_from; },
     [](DriverState& s, double v) { s.consolidation.ramp_from = v; }},
    {"consolidation.membrane_radius", [](const DriverState& s) { return s.consolidation.membrane_radius; },
     [](DriverState& s, double v) { s.consolidation.membrane_radius = v; }},
    {"shear.h0", [](const DriverState& s) { return s.shear.h0; }, [](DriverState& s, double v) { s.shear.h0 = v; }},
    {"shear.next_strain", [](const DriverState& s) { return s.shear.next_strain; },
     [](DriverState& s, double v) { s.shear.next_strain = v; }},
};

// Added after the named attributes first shipped: absent in older runs (then NaN, see ConsolidationState).
const Field kOptionalFields[] = {
    {"consolidation.membrane_bottom_z", [](const DriverState& s) { return s.consolidation.membrane_bottom_z; },
     [](DriverState& s, double v) { s.consolidation.membrane_bottom_z = v; }},
    {"consolidation.membrane_top_z", [](const DriverState& s) { return s.consolidation.membrane_top_z; },
     [](DriverState& s, double v) { s.consolidation.membrane_top_z = v; }},
};

bool valid(const DriverState& s) {
  const int stage = static_cast<int>(s.stage), boundary = static_cast<int>(s.boundary);
  return stage >= static_cast<int>(Stage::generation) && stage <= static_cast<int>(Stage::shear) && boundary >= 0 &&
         boundary <= 2 && s.step >= 0 && s.stage_step >= 0 && s.threads >= 1 && std::isfinite(s.dt) && s.dt > 0;
}

}  // namespace

void DriverState::save(std::map<std::string, double>& attributes) const {
  for (const Field& f : kFields) attributes[f.name] = f.get(*this);
  for (const Field& f : kOptionalFields)
    if (std::isfinite(f.get(*this))) attributes[f.name] = f.get(*this);
}

void DriverState::load(const Frame& frame, const std::string& where) {
  const auto& a = frame.restart_attributes;
  if (a.count("driver.stage")) {
    for (const Field& f : kFields) {
      const auto it = a.find(f.name);
      if (it == a.end())
        throw InputError(where, std::string("resume: the last frame's restart state has no attribute ") + f.name);
      f.set(*this, it->second);
    }
    for (const Field& f : kOptionalFields)
      if (const auto it = a.find(f.name); it != a.end()) f.set(*this, it->second);
  } else if (const auto it = frame.restart.find("driver_state"); it != frame.restart.end()) {
    load_positional(it->second, where);  // a run written before the named attributes
  } else {
    throw InputError(where,
                     "resume: the last frame has no driver restart state (restart@driver.* or restart/driver_state)");
  }
  if (!valid(*this))
    throw InputError(where, "resume: the last frame's driver restart state is out of range (corrupt?)");
}

void DriverState::load_positional(const Eigen::MatrixXd& m, const std::string& where) {
  // the layout before the named attributes: stage, step, time, stage_step, stage_time, shear_h0,
  // next_strain, platen_work, frames, boundary, threads, dt, growth_done, ramp_from, membrane_radius
  if (m.size() != 15)
    throw InputError(where, "resume: restart/driver_state has " + std::to_string(m.size()) + " values, expected 15");
  stage = static_cast<Stage>(static_cast<int>(m(0)));
  step = static_cast<std::int64_t>(m(1));
  time = m(2);
  stage_step = static_cast<std::int64_t>(m(3));
  stage_time = m(4);
  shear.h0 = m(5);
  shear.next_strain = m(6);
  platen_work = m(7);
  frames = static_cast<std::int64_t>(m(8));
  boundary = static_cast<BoundaryPhase>(static_cast<int>(m(9)));
  threads = static_cast<int>(m(10));
  dt = m(11);
  generation.growth_stopped = m(12) != 0;
  consolidation.ramp_from = m(13);
  consolidation.membrane_radius = m(14);
}

}  // namespace tx::sim::driver
