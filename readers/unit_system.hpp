#pragma once
/// \file LAMMPS `units` styles usable for granular runs, as factors to SI.
#include <string>
#include <string_view>

namespace tx::readers {

/// Factors that multiply a source value to give SI.
struct UnitSystem {
  std::string name;   ///< "si", "cgs", "micro", "nano"
  double length = 1;  ///< m per source length unit
  double mass = 1;    ///< kg
  double time = 1;    ///< s
  double force = 1;   ///< N
  double velocity() const { return length / time; }
  double angular_velocity() const { return 1.0 / time; }
  double torque() const { return force * length; }
  double stress_volume() const { return force * length; }  ///< Pa m3 (N m)
};

/// The LAMMPS style `name`; throws InputError(location, "units: unknown style ... (known: ...)").
UnitSystem lammps_units(std::string_view name, const std::string& location = "");

}  // namespace tx::readers
