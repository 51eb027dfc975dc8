#include "core/units.hpp"

#include <array>
#include <cctype>
#include <charconv>
#include <cmath>

#include "core/error.hpp"

namespace tx {

std::string_view dim_name(Dim d) {
  switch (d) {
    case Dim::dimensionless: return "dimensionless";
    case Dim::length: return "length";
    case Dim::pressure: return "pressure";
    case Dim::time: return "time";
    case Dim::force: return "force";
    case Dim::mass: return "mass";
    case Dim::density: return "density";
    case Dim::velocity: return "velocity";
    case Dim::rate: return "rate";
    case Dim::area: return "area";
    case Dim::volume: return "volume";
    case Dim::stiffness: return "stiffness";
  }
  return "?";
}

std::string_view si_unit(Dim d) {
  switch (d) {
    case Dim::dimensionless: return "1";
    case Dim::length: return "m";
    case Dim::pressure: return "Pa";
    case Dim::time: return "s";
    case Dim::force: return "N";
    case Dim::mass: return "kg";
    case Dim::density: return "kg/m3";
    case Dim::velocity: return "m/s";
    case Dim::rate: return "1/s";
    case Dim::area: return "m2";
    case Dim::volume: return "m3";
    case Dim::stiffness: return "N/m";
  }
  return "?";
}

namespace {
struct UnitRow {
  std::string_view name;
  Dim dim;
  double factor;
};
constexpr std::array<UnitRow, 36> kUnits{{
    {"Pa", Dim::pressure, 1.0},      {"kPa", Dim::pressure, 1e3},    {"MPa", Dim::pressure, 1e6},
    {"GPa", Dim::pressure, 1e9},     {"m", Dim::length, 1.0},        {"cm", Dim::length, 1e-2},
    {"mm", Dim::length, 1e-3},       {"um", Dim::length, 1e-6},      {"s", Dim::time, 1.0},
    {"ms", Dim::time, 1e-3},         {"us", Dim::time, 1e-6},        {"ns", Dim::time, 1e-9},
    {"N", Dim::force, 1.0},          {"kN", Dim::force, 1e3},        {"kg", Dim::mass, 1.0},
    {"g", Dim::mass, 1e-3},          {"kg/m3", Dim::density, 1.0},   {"g/cm3", Dim::density, 1e3},
    {"m/s", Dim::velocity, 1.0},     {"mm/s", Dim::velocity, 1e-3},  {"mm/min", Dim::velocity, 1e-3 / 60},
    {"1/s", Dim::rate, 1.0},         {"%/s", Dim::rate, 1e-2},       {"%/min", Dim::rate, 1e-2 / 60},
    {"m2", Dim::area, 1.0},          {"cm2", Dim::area, 1e-4},       {"mm2", Dim::area, 1e-6},
    {"m3", Dim::volume, 1.0},        {"cm3", Dim::volume, 1e-6},     {"mm3", Dim::volume, 1e-9},
    {"%", Dim::dimensionless, 1e-2}, {"1", Dim::dimensionless, 1.0}, {"bar", Dim::pressure, 1e5},
    {"N/m", Dim::stiffness, 1.0},    {"kN/m", Dim::stiffness, 1e3},  {"MN/m", Dim::stiffness, 1e6},
}};
}  // namespace

double parse_quantity(std::string_view text, Dim dim, const std::string& location, bool require_unit) {
  auto trim = [](std::string_view s) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
    return s;
  };
  const std::string_view s = trim(text);
  double value = 0;
  const char* end = s.data() + s.size();
  auto [ptr, ec] = std::from_chars(s.data(), end, value);
  if (ec != std::errc() || ptr == s.data())
    throw InputError(location,
                     "'" + std::string(text) + "': " +
                         (dim == Dim::dimensionless ? std::string("expected a number (e.g. 0.5 or 50 %)")
                                                    : "expected a number with a unit of " + std::string(dim_name(dim)) +
                                                          " (e.g. 1.0 " + std::string(si_unit(dim)) + ")"));
  if (!std::isfinite(value)) throw InputError(location, "'" + std::string(text) + "': not a finite number");
  const std::string_view unit = trim(std::string_view(ptr, static_cast<size_t>(end - ptr)));
  if (unit.empty()) {
    if (require_unit && dim != Dim::dimensionless && value != 0)  // 0 is 0 in every unit
      throw InputError(location, "'" + std::string(text) + "': a unit of " + std::string(dim_name(dim)) +
                                     " is required (e.g. " + std::string(si_unit(dim)) + ")");
    return value;
  }
  for (const auto& row : kUnits) {
    if (row.name != unit) continue;
    if (row.dim != dim)
      throw InputError(location, "'" + std::string(text) + "': unit '" + std::string(unit) + "' is a " +
                                     std::string(dim_name(row.dim)) + ", expected a " + std::string(dim_name(dim)));
    return value * row.factor;
  }
  throw InputError(location, "'" + std::string(text) + "': unknown unit '" + std::string(unit) + "' (expected a " +
                                 std::string(dim_name(dim)) + " such as " + std::string(si_unit(dim)) + ")");
}

}  // namespace tx
