#pragma once
/// \file Quantities with units at the edges (scene files, CLI): SI inside.
/// Sign convention of every reported stress and strain: compression positive (see
/// docs/run-format.md and the physics notes).
#include <string>
#include <string_view>

namespace tx {

enum class Dim { dimensionless, length, pressure, time, force, mass, density, velocity, rate, area, volume, stiffness };

/// Name of a dimension for messages ("pressure").
std::string_view dim_name(Dim d);
/// The SI unit of a dimension ("Pa").
std::string_view si_unit(Dim d);

/// Parses "60kPa", "0.3 mm", "1.4e6 Pa", "2650 kg/m3" or a bare number (taken as SI unless
/// `require_unit`: then a bare number other than 0 of a quantity with a dimension throws).
/// Units come from a closed table; a unit of another dimension or an unknown unit throws
/// InputError(location, ...). Returns the value in SI.
double parse_quantity(std::string_view text, Dim dim, const std::string& location = "", bool require_unit = false);

}  // namespace tx
