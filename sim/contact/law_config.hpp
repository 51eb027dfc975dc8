#pragma once
/// \file What a contact law reads its parameters from, and how it declares the scene keys it
/// adds. A law is built for one pair type from the grains' material and the other side's
/// (scene tables [materials.grain_grain] and [materials.grain_platen] / [materials.grain_membrane];
/// grain-grain: both the same), see sim/contact/registry.hpp.
#include <map>
#include <string>
#include <string_view>

#include "core/error.hpp"
#include "core/units.hpp"

namespace tx::sim {

/// One [materials.<pair>] table of the scene, SI units: the keys every law shares
/// (youngs_modulus and poisson_ratio of the non-grain side, friction, restitution) and every
/// law's own keys in `values` (leaf name -> value; all of them, defaults included).
struct ContactMaterial {
  double youngs_modulus = 0;  ///< Pa, of the non-grain side (grain_grain: of the grains)
  double poisson_ratio = 0;
  double friction = 0;                                ///< Coulomb mu
  double restitution = 1;                             ///< e in (0,1]; 1 = no viscous damping
  std::string table;                                  ///< scene key prefix, e.g. "materials.grain_platen" (messages)
  std::map<std::string, double, std::less<>> values;  ///< law keys by leaf name, SI

  /// A law key's value; InternalError if the table does not have it (a key not declared by the law).
  double value(std::string_view leaf) const {
    const auto it = values.find(leaf);
    if (it == values.end()) throw InternalError(table + "." + std::string(leaf) + ": not a key of the table");
    return it->second;
  }
  /// "materials.grain_platen.<leaf>": the scene key of a law parameter (for ParameterError).
  std::string key(std::string_view leaf) const { return table + "." + std::string(leaf); }
};

/// A scene key a law adds to every [materials.<pair>] table (a quantity with its unit and range).
struct LawKey {
  std::string_view leaf;  ///< e.g. "normal_stiffness"
  Dim dim;
  double lo, hi;  ///< allowed range (inclusive unless *_open)
  bool lo_open, hi_open;
  std::string_view def;  ///< default, parsed like a file value
  std::string_view doc;
};

}  // namespace tx::sim
