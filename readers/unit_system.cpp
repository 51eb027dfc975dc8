#include "readers/unit_system.hpp"

#include "core/error.hpp"

namespace tx::readers {

UnitSystem lammps_units(std::string_view name, const std::string& location) {
  // LAMMPS `units` doc: cgs = cm g s dyne; micro = um pg us (force pg um/us^2 = 1e-9 N);
  // nano = nm ag ns (force ag nm/ns^2 = 1e-12 N).
  if (name == "si") return {"si", 1, 1, 1, 1};
  if (name == "cgs") return {"cgs", 1e-2, 1e-3, 1, 1e-5};
  if (name == "micro") return {"micro", 1e-6, 1e-15, 1e-6, 1e-9};
  if (name == "nano") return {"nano", 1e-9, 1e-21, 1e-9, 1e-12};
  throw InputError(location,
                   "units: unknown or unsupported style '" + std::string(name) + "' (known: si, cgs, micro, nano)");
}

}  // namespace tx::readers
